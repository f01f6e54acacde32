//! Missing values in a recording ([`super`], `source.csv_replay`): which cells are missing, and how a
//! column's gaps are filled.

use myoflow_engine::Time;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// What a column does with a missing cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MissingPolicy {
    /// The file is refused, naming the line and column (the default).
    #[default]
    Error,
    /// The column's previous value is repeated (zero-order hold).
    Hold,
    /// The value is interpolated linearly in time between the column's values around the gap.
    Linear,
    /// The whole row is left out, as if it were not in the file.
    Skip,
}

impl MissingPolicy {
    pub fn name(self) -> &'static str {
        match self {
            MissingPolicy::Error => "error",
            MissingPolicy::Hold => "hold",
            MissingPolicy::Linear => "linear",
            MissingPolicy::Skip => "skip",
        }
    }
}

/// The spellings of a missing value besides those `f64` parses as NaN (`NaN`, `nan`, `-nan` …),
/// compared without regard to case, after spaces are trimmed: an empty cell, SQL's and R's `NULL`
/// and `NA`, spreadsheets' `#N/A`, `N/A`, Python's `None`.
pub const MISSING_SPELLINGS: [&str; 6] = ["", "null", "na", "n/a", "#n/a", "none"];

/// Whether `text` (a trimmed cell) is a missing value. `inf` and numbers too large for an `f64`
/// (`1e309`) are not missing: they are values no signal has, and are refused as such.
pub fn is_missing(text: &str) -> bool {
    MISSING_SPELLINGS
        .iter()
        .any(|s| text.eq_ignore_ascii_case(s))
        || text.parse::<f64>().is_ok_and(f64::is_nan)
}

/// How the gaps of one column were filled.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ColumnFill {
    /// Samples filled.
    pub samples: u64,
    /// The longest run of consecutive missing rows.
    pub longest_gap_rows: u64,
    /// Index of the first filled row, if any.
    pub first_row: Option<usize>,
}

/// The column has no value at all: nothing to fill it from.
#[derive(Debug)]
pub struct NoValue;

/// Fills the NaN (missing) cells of column `col` of the row-major `values` (rows of `width`, row `k`
/// at `times[k]`) by `policy` (`Hold` or `Linear`). Where there is no value before a gap (the file
/// starts with it) both use the first value after it, and where there is none after (the file ends
/// with it) `Linear` holds the last one: there is nothing to interpolate towards.
pub fn fill_column(
    values: &mut [f64],
    width: usize,
    col: usize,
    times: &[Time],
    policy: MissingPolicy,
) -> Result<ColumnFill, NoValue> {
    let rows = times.len();
    let at = |k: usize| k * width + col;
    let mut fill = ColumnFill::default();
    let mut k = 0;
    while k < rows {
        if !values[at(k)].is_nan() {
            k += 1;
            continue;
        }
        let start = k;
        while k < rows && values[at(k)].is_nan() {
            k += 1;
        }
        let before = start.checked_sub(1).map(|b| (times[b], values[at(b)]));
        let after = (k < rows).then(|| (times[k], values[at(k)]));
        for j in start..k {
            values[at(j)] = filled_value(before, after, times[j], policy).ok_or(NoValue)?;
        }
        let gap = (k - start) as u64;
        fill.samples += gap;
        fill.longest_gap_rows = fill.longest_gap_rows.max(gap);
        fill.first_row.get_or_insert(start);
    }
    Ok(fill)
}

/// The value at `t` in a gap between the samples `before` and `after` (time, value), either missing.
fn filled_value(
    before: Option<(Time, f64)>,
    after: Option<(Time, f64)>,
    t: Time,
    policy: MissingPolicy,
) -> Option<f64> {
    match (before, after) {
        (Some((t0, v0)), Some((t1, v1))) if policy == MissingPolicy::Linear => {
            let span = (t1.as_nanos() - t0.as_nanos()) as f64;
            let frac = (t.as_nanos() - t0.as_nanos()) as f64 / span;
            Some(v0 + (v1 - v0) * frac)
        }
        (Some((_, v0)), _) => Some(v0),
        (None, Some((_, v1))) => Some(v1),
        (None, None) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_values_are_the_usual_spellings_and_nan_in_any_case() {
        for text in [
            "", "NULL", "null", "NA", "N/A", "#N/A", "None", "NaN", "nan", "-nan", "NAN",
        ] {
            assert!(is_missing(text), "{text:?}");
        }
        for text in ["0", "-0", "1e308", "inf", "-Infinity", "1e309", "one", "N"] {
            assert!(!is_missing(text), "{text:?}");
        }
    }

    fn ms(k: u64) -> Time {
        Time(k * 1_000_000)
    }

    #[test]
    fn hold_repeats_the_previous_value_and_linear_interpolates_in_time() {
        let nan = f64::NAN;
        // Rows at 0, 1, 2, 4, 5 ms (a missing row at 3 ms); column 1 has a gap of two rows.
        let times = [ms(0), ms(1), ms(2), ms(4), ms(5)];
        let values = [0.0, 10.0, 1.0, nan, 2.0, nan, 3.0, 40.0, 4.0, 50.0];
        let mut held = values;
        let fill = fill_column(&mut held, 2, 1, &times, MissingPolicy::Hold).unwrap();
        assert_eq!(
            held[1..].iter().step_by(2).copied().collect::<Vec<_>>(),
            [10.0, 10.0, 10.0, 40.0, 50.0]
        );
        assert_eq!(
            fill,
            ColumnFill {
                samples: 2,
                longest_gap_rows: 2,
                first_row: Some(1)
            }
        );
        let mut linear = values;
        fill_column(&mut linear, 2, 1, &times, MissingPolicy::Linear).unwrap();
        // From 10 at 0 ms to 40 at 4 ms: 17.5 at 1 ms, 25 at 2 ms.
        assert_eq!(
            linear[1..].iter().step_by(2).copied().collect::<Vec<_>>(),
            [10.0, 17.5, 25.0, 40.0, 50.0]
        );
    }

    #[test]
    fn gaps_at_the_ends_take_the_nearest_value_and_an_empty_column_has_none() {
        let nan = f64::NAN;
        let times = [ms(0), ms(1), ms(2), ms(3)];
        for policy in [MissingPolicy::Hold, MissingPolicy::Linear] {
            let mut v = [nan, 2.0, 3.0, nan];
            let fill = fill_column(&mut v, 1, 0, &times, policy).unwrap();
            assert_eq!(v, [2.0, 2.0, 3.0, 3.0], "{policy:?}");
            assert_eq!((fill.samples, fill.longest_gap_rows), (2, 1));
            let mut empty = [nan; 4];
            assert!(fill_column(&mut empty, 1, 0, &times, policy).is_err());
        }
    }
}
