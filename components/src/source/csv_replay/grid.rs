//! Rows on the tick grid ([`super`], `source.csv_replay`): which tick publishes each row, and what
//! becomes of rows that share a tick.

use std::path::Path;

use myoflow_engine::{Rate, Span, Time};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::error::CsvFileError;
use super::table::{secs, RecordedTable};

/// The default tolerance between a row's time and its tick: 1 µs — far above the rounding of a time
/// written in full (`k/fs` printed with 17 digits lands within 1 ns of its tick) or to the
/// microsecond — but never more than a quarter of the tick period.
pub const DEFAULT_TOLERANCE_S: f64 = 1e-6;

/// What becomes of a row that shares its tick with a later row (only one row is published per tick).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum UnplacedRows {
    /// The later row is published; the earlier ones are dropped, counted and logged (the default).
    #[default]
    Drop,
    /// The file is refused, naming the first such row.
    Error,
}

/// Rows counted for the summary: how many, and the line of the first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RowCount {
    pub rows: u64,
    pub first_line: Option<u64>,
}

impl RowCount {
    pub fn add(&mut self, line: u64) {
        self.rows += 1;
        self.first_line.get_or_insert(line);
    }
}

/// What placing the rows on the grid did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GridReport {
    /// Rows dropped because a later row shares their tick.
    pub dropped: RowCount,
    /// Rows farther than the tolerance from every tick, published at the next tick.
    pub late: RowCount,
    /// The most a late row waited for its tick.
    pub max_late: Span,
}

/// `span` in seconds, as a file would write it (`1e-6`, not `1.0000000000000001e-6`).
pub fn secs_of(span: Span) -> f64 {
    span.as_nanos() as f64 / 1e9
}

/// The default tolerance at `rate`, s: [`DEFAULT_TOLERANCE_S`], at most a quarter period.
pub fn default_tolerance_s(rate: Rate) -> f64 {
    DEFAULT_TOLERANCE_S.min(secs_of(rate.period()) / 4.0)
}

/// The tick of a row at `t`: the first tick at or after `t − tolerance`. A row within the tolerance
/// of a tick (before or after it) is that tick's row; any other row waits for the next tick.
pub fn tick_of(t: Time, rate: Rate, tolerance: Span) -> Time {
    rate.tick_time(rate.ticks_before(t.saturating_sub(tolerance)))
}

/// Replaces every row's time in `table` by the time of the tick that publishes it ([`tick_of`]) and
/// removes the rows a later row shares a tick with (or refuses them, by `unplaced`).
pub fn place_on_ticks(
    table: &mut RecordedTable,
    rate: Rate,
    tolerance: Span,
    unplaced: UnplacedRows,
    path: &Path,
) -> Result<GridReport, CsvFileError> {
    let mut report = GridReport::default();
    let rows = table.times.len();
    let mut kept = 0;
    for k in 0..rows {
        let time = table.times[k];
        let tick = tick_of(time, rate, tolerance);
        let wait = tick.saturating_since(time);
        if wait > tolerance {
            report.late.add(table.lines[k]);
            report.max_late = report.max_late.max(wait);
        }
        let next_shares = k + 1 < rows && tick_of(table.times[k + 1], rate, tolerance) == tick;
        if next_shares {
            if unplaced == UnplacedRows::Error {
                return Err(shared_tick(table, k, tick, rate, path));
            }
            report.dropped.add(table.lines[k]);
            continue;
        }
        table.move_row(k, kept);
        table.times[kept] = tick;
        kept += 1;
    }
    table.truncate(kept);
    Ok(report)
}

/// The error for row `k`, which shares `tick` with row `k + 1` (the rows before it placed, none
/// dropped), with what would place it.
fn shared_tick(
    table: &RecordedTable,
    k: usize,
    tick: Time,
    rate: Rate,
    path: &Path,
) -> CsvFileError {
    let time = table.times[k];
    let half_period = secs_of(rate.period()) / 2.0;
    let previous_tick = rate.tick_time(rate.ticks_before(tick).saturating_sub(1));
    let needed_s = time.saturating_since(previous_tick).as_secs_f64();
    // Rows before `k` already hold their ticks: the tick before must be free for the hint to help.
    let previous_free = k == 0 || table.times[k - 1] < previous_tick;
    let hint = if tick > Time::ZERO && needed_s < half_period && previous_free {
        format!(
            "if the file's times are rounded, `tick_tolerance_s = {:e}` (or more, below half \
             the period) places it on the tick before",
            (needed_s * 1e9).ceil() / 1e9
        )
    } else {
        format!(
            "the file has rows closer together than the replay's period ({} s): run the replay at \
             the file's rate, or leave `unplaced_rows` at `drop`",
            secs_of(rate.period())
        )
    };
    CsvFileError::SharedTick {
        path: path.into(),
        line: table.lines[k],
        time_s: secs(time),
        tick_s: secs(tick),
        next_line: table.lines[k + 1],
        hint,
    }
}
