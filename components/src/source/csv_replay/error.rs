//! Why a CSV file cannot be replayed ([`super`], `source.csv_replay`).

use std::path::PathBuf;

use myoflow_engine::BuildError;
use thiserror::Error;

/// Why a CSV file cannot be replayed. Lines are counted from 1, the header being line 1, whatever the
/// file's line endings (`\n`, `\r\n` or `\r`).
#[derive(Debug, Error)]
pub enum CsvFileError {
    #[error("cannot open `{path}`: {source}")]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("`{path}` has no column `{column}` (named in `{param}`); its columns are {available}")]
    MissingColumn {
        path: PathBuf,
        column: String,
        param: String,
        available: String,
    },
    #[error("`{path}` line {line}, column `{column}`: `{text}` is not a finite number")]
    BadNumber {
        path: PathBuf,
        line: u64,
        column: String,
        text: String,
    },
    #[error("`{path}` line {line}: time {time_s} s is negative; the graph timeline starts at 0")]
    NegativeTime {
        path: PathBuf,
        line: u64,
        time_s: f64,
    },
    #[error(
        "`{path}` line {line}: time {time_s:e} s is beyond the {max_s:e} s (about 31 years) a \
         replay's timeline holds"
    )]
    TimeTooLate {
        path: PathBuf,
        line: u64,
        time_s: f64,
        max_s: f64,
    },
    #[error(
        "`{path}` line {line}: time {time_s} s is not after the previous row's {previous_s} s; \
         rows must be in strictly increasing time"
    )]
    NonMonotonicTime {
        path: PathBuf,
        line: u64,
        time_s: f64,
        previous_s: f64,
    },
    #[error(
        "`{path}` line {line} has {fields} fields, but `column_names` names {expected} columns"
    )]
    FieldCount {
        path: PathBuf,
        line: u64,
        fields: usize,
        expected: usize,
    },
    #[error("`{path}` has no data rows")]
    NoRows { path: PathBuf },
    #[error(
        "`{path}`: every row was skipped for a missing value (`missing = \"skip\"`); the first was \
         line {first_line}"
    )]
    AllRowsSkipped { path: PathBuf, first_line: u64 },
    #[error(
        "`{path}`: column `{column}` has no value in any row, so there is nothing to fill its \
         missing values (`{policy}`) with"
    )]
    NoValues {
        path: PathBuf,
        column: String,
        policy: &'static str,
    },
    #[error(
        "`{path}` line {line}: the row at {time_s} s falls in the same tick (at {tick_s} s) as the \
         row on line {next_line}, and only one row can be published per tick \
         (`unplaced_rows = \"error\"`); {hint}"
    )]
    SharedTick {
        path: PathBuf,
        line: u64,
        time_s: f64,
        tick_s: f64,
        next_line: u64,
        hint: String,
    },
    #[error("`{path}`: {source}")]
    Csv {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
}

impl From<CsvFileError> for BuildError {
    fn from(e: CsvFileError) -> BuildError {
        match e {
            CsvFileError::Open { path, source } => BuildError::Io { path, source },
            other => BuildError::source(other),
        }
    }
}
