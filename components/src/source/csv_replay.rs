//! `source.csv_replay`: plays back named columns of a CSV file against its time column.

use std::ops::Range;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Output, Span,
    StepContext,
};

pub mod error;
pub mod grid;
pub mod missing;
mod newlines;
pub mod params;
pub mod summary;
pub mod table;

pub use error::CsvFileError;
pub use grid::UnplacedRows;
pub use missing::MissingPolicy;
pub use params::{AtEnd, CsvReplayParams, ReplayedOutput};
pub use summary::ImportSummary;
pub use table::RecordedTable;

use grid::place_on_ticks;

/// Replays a recorded file: at each tick it publishes the row whose tick it is, or else the latest
/// row before (zero-order hold between rows), the chosen columns in the order given.
///
/// Ports: `out` (f64 × `columns.len()`, the file's units) with `columns`, or one output per entry of
/// `outputs`, named and sized by it, in that order. No inputs.
///
/// Choices:
/// - The whole file is read and checked when the component is built, so `step` does no I/O and a bad
///   file stops the graph before it starts, with the line at fault: a missing file, a missing column,
///   a cell that is not a finite number (where its column's policy refuses missing values), a time
///   that is negative, beyond 10⁹ s or not strictly after the previous row's, a row with the wrong
///   number of fields, a file without rows. Lines are counted from 1 (the header) whatever the line
///   endings (`\n`, `\r\n`, `\r`); lines are at most 1 MiB ([`crate::shared::files::MAX_LINE_BYTES`]).
/// - Columns are found by header name; spaces around names and cells are ignored. A file without a
///   header line names its columns in `column_names`; a file without a time column gives its
///   `row_rate_hz` (row k at tick k of that rate, exactly on the grid of a component at that rate).
/// - The time column is in seconds on the graph timeline (0 = graph start), rounded to whole
///   nanoseconds; a file written by `sink.csv_recorder` replays bit for bit. Samples are stamped with
///   the tick time, not the row time.
/// - Missing values: a cell that is empty, `NULL`, `NA`, `N/A`, `#N/A`, `None` (any case) or that
///   parses as NaN (`NaN`, `nan`, `-nan`) is missing ([`missing::is_missing`]). Per column
///   (`missing`, `missing_by_column`): `error` refuses the file (the default, as before); `hold`
///   repeats the column's previous value; `linear` interpolates in time between the values around
///   the gap; `skip` leaves the whole row out, as if it were not in the file. A gap at the start of
///   the file takes the first value after it, one at the end (for `linear`) the last before it; a
///   column with no value at all is refused. Skipping is done before filling. `±inf` and numbers
///   beyond `f64` (`1e309`) are not missing values but errors; a missing time is an error.
/// - Ticks: a row whose time is within `tick_tolerance_s` (default 1 µs, at most a quarter period;
///   set below half a period) of a tick, before or after it, is that tick's row — so `k/30` s written
///   with rounding lands on its 30 Hz tick. Any other row is published at the first tick after it.
///   Only one row is published per tick: when several rows fall to one tick the latest is published
///   and the earlier ones are dropped, counted and logged (`unplaced_rows = "drop"`, the default), or
///   the file is refused naming the first (`"error"`). No row is lost silently.
/// - Counts: what the import did (rows read and published, samples filled per column, rows skipped,
///   dropped, and published late) is one log line ([`ImportSummary`]): a warning when the graph is
///   built if any sample was filled or any row skipped or dropped (`info` otherwise), and again
///   (`info`) when the replay stops.
/// - Before the first row's tick nothing is published.
/// - After the last row, `at_end = "hold"` (default) keeps publishing it at every tick;
///   `at_end = "stop_publishing"` publishes it once, at its tick, and then nothing more (consumers
///   keep the last value and can see it age through `max_age`).
/// - `columns` (or `outputs`) is required, 1 to 4096 columns in all (the ports are declared from
///   params alone, when the graph is loaded, before the file is read); `column_names` at most 65 536.
pub struct CsvReplay {
    ports: CsvReplayPorts,
    /// Rows with their times replaced by the times of the ticks that publish them.
    table: RecordedTable,
    /// Each port's channels within a row.
    ranges: Vec<Range<usize>>,
    at_end: AtEnd,
    /// Rows with tick time ≤ the last tick's time.
    passed: usize,
    last_published: bool,
    id: String,
    summary: ImportSummary,
}

/// The output ports, in the order of the params.
#[derive(Clone, Debug)]
pub struct CsvReplayPorts {
    outputs: Vec<Output>,
}

impl CsvReplay {
    /// What the import did.
    pub fn summary(&self) -> &ImportSummary {
        &self.summary
    }

    /// Reads the file of `p` and places its rows on the ticks of `env.rate`.
    pub fn import(
        p: &CsvReplayParams,
        env: &BuildEnv,
    ) -> Result<(RecordedTable, ImportSummary), BuildError> {
        let path = env.resolve(&p.path);
        let spec = p.spec();
        let (mut table, load) = RecordedTable::load(&path, &spec)?;
        let tolerance_s = p.tolerance_s(env.rate);
        let tolerance = Span::from_secs_f64(tolerance_s);
        let grid = place_on_ticks(&mut table, env.rate, tolerance, p.unplaced_rows, &path)?;
        let rows = table.times.len() as u64;
        let summary = ImportSummary::new(path, load, grid, &spec.columns, tolerance_s, rows);
        Ok((table, summary))
    }
}

impl ComponentKind for CsvReplay {
    type Params = CsvReplayParams;
    type Ports = CsvReplayPorts;
    const KIND: &'static str = "source.csv_replay";
    const DOC: &'static str =
        "Plays named columns of a CSV file, one row per tick, holding the latest row between rows.";

    fn declare(
        p: &CsvReplayParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<CsvReplayPorts, BuildError> {
        p.check(cx.rate())?;
        let outputs = p
            .ports()
            .iter()
            .map(|o| {
                cx.output(
                    &o.name,
                    o.columns.len(),
                    "the chosen columns of the current row",
                )
            })
            .collect();
        Ok(CsvReplayPorts { outputs })
    }

    fn build(
        p: &CsvReplayParams,
        ports: CsvReplayPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let (table, summary) = CsvReplay::import(p, env)?;
        if summary.altered() {
            tracing::warn!("source.csv_replay `{}`: {summary}", env.id);
        } else {
            tracing::info!("source.csv_replay `{}`: {summary}", env.id);
        }
        Ok(CsvReplay {
            ports,
            table,
            ranges: p.ranges(),
            at_end: p.at_end,
            passed: 0,
            last_published: false,
            id: env.id.clone(),
            summary,
        })
    }
}

impl Component for CsvReplay {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let now = ctx.now();
        let rows = self.table.times.len();
        while self.passed < rows && self.table.times[self.passed] <= now {
            self.passed += 1;
        }
        let stopped = self.at_end == AtEnd::StopPublishing && self.last_published;
        if self.passed == 0 || stopped {
            for &out in &self.ports.outputs {
                ctx.skip(out);
            }
            return Ok(());
        }
        let row = self.table.row(self.passed - 1);
        for (&out, range) in self.ports.outputs.iter().zip(&self.ranges) {
            ctx.write(out, &row[range.clone()]);
        }
        self.last_published = self.passed == rows;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        tracing::info!("source.csv_replay `{}`: {}", self.id, self.summary);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_import;
