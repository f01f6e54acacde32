//! Reading a recording ([`super`], `source.csv_replay`): the chosen columns of every row, each cell
//! checked, missing values skipped or filled by their column's policy.

use std::path::Path;

use myoflow_engine::{Rate, Time};

use super::error::CsvFileError;
use super::grid::RowCount;
use super::missing::{fill_column, is_missing, ColumnFill, MissingPolicy};
use super::newlines::UnixNewlines;
use crate::shared::files::{some_names, BoundedLines};

/// The latest row time accepted, s (about 31.7 years): far beyond any recording, well inside the
/// `u64` nanoseconds of the timeline (584 years), so tick arithmetic cannot overflow.
pub const MAX_TIME_S: f64 = 1e9;

/// Rows of a CSV file: strictly increasing times, the chosen columns row-major, and the line each
/// row is on.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedTable {
    pub times: Vec<Time>,
    pub width: usize,
    pub values: Vec<f64>,
    pub lines: Vec<u64>,
}

/// Where the rows' times come from.
#[derive(Clone, Copy, Debug)]
pub enum RowTimes<'a> {
    /// A column of the file, in seconds.
    Column(&'a str),
    /// The row's index: row `k` at tick `k` of this rate.
    Rate(Rate),
}

/// [`RowTimes`] with the time column found in the header.
#[derive(Clone, Copy)]
enum TimeSource {
    Column(usize),
    Rate(Rate),
}

/// A column to keep: its name, the param that names it (for errors), what its missing cells do.
#[derive(Clone, Debug)]
pub struct ChosenColumn {
    pub name: String,
    pub param: String,
    pub missing: MissingPolicy,
}

/// What to read from a file.
#[derive(Clone, Debug)]
pub struct TableSpec<'a> {
    pub times: RowTimes<'a>,
    /// The columns kept, in output order.
    pub columns: Vec<ChosenColumn>,
    /// The names of the file's columns when it has no header line (every line is then a row).
    pub header: Option<&'a [String]>,
}

/// What reading a file did besides keeping its rows.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// Data rows in the file.
    pub rows_read: u64,
    /// Rows left out for a missing cell in a `skip` column.
    pub skipped: RowCount,
    /// Per chosen column, how its missing cells were filled.
    pub filled: Vec<ColumnFill>,
}

/// `t` in seconds as the file would write it (`0.3`, not `0.30000000000000004`).
pub fn secs(t: Time) -> f64 {
    t.as_nanos() as f64 / 1e9
}

impl RecordedTable {
    pub fn row(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }

    /// Reads `path` by `spec`, checking every cell, then skips and fills missing values.
    pub fn load(
        path: &Path,
        spec: &TableSpec<'_>,
    ) -> Result<(RecordedTable, LoadReport), CsvFileError> {
        let mut reader = open_csv(path, spec.header.is_none())?;
        let header = CsvHeader::read(path, &mut reader, spec.header)?;
        let times = match spec.times {
            RowTimes::Column(name) => TimeSource::Column(header.column(name, "time_column")?),
            RowTimes::Rate(rate) => TimeSource::Rate(rate),
        };
        let chosen = spec
            .columns
            .iter()
            .map(|c| Ok((header.column(&c.name, &c.param)?, c.missing)))
            .collect::<Result<Vec<_>, CsvFileError>>()?;
        let mut table = RecordedTable {
            times: Vec::new(),
            width: chosen.len(),
            values: Vec::new(),
            lines: Vec::new(),
        };
        for record in reader.records() {
            let record = record.map_err(|source| csv_error(path, source))?;
            let row = header.row(&record)?;
            let time = match times {
                TimeSource::Column(index) => row.time(index, table.times.last().copied())?,
                TimeSource::Rate(rate) => rate.tick_time(table.times.len() as u64),
            };
            table.push_row(&row, time, &chosen)?;
        }
        let rows_read = table.times.len() as u64;
        if rows_read == 0 {
            return Err(CsvFileError::NoRows { path: path.into() });
        }
        let skipped = table.skip_rows(&chosen);
        if table.times.is_empty() {
            let first_line = skipped.first_line.unwrap_or(0);
            return Err(CsvFileError::AllRowsSkipped {
                path: path.into(),
                first_line,
            });
        }
        let filled = table.fill(path, &spec.columns)?;
        let report = LoadReport {
            rows_read,
            skipped,
            filled,
        };
        Ok((table, report))
    }

    /// Appends the row at `time` with its cells in the `chosen` columns (missing ones as NaN where
    /// their policy allows them).
    fn push_row(
        &mut self,
        row: &CsvRow<'_>,
        time: Time,
        chosen: &[(usize, MissingPolicy)],
    ) -> Result<(), CsvFileError> {
        self.times.push(time);
        self.lines.push(row.line);
        for &(index, missing) in chosen {
            self.values.push(row.number(index, missing)?);
        }
        Ok(())
    }

    /// Removes the rows with a missing cell in a `skip` column and counts them.
    fn skip_rows(&mut self, chosen: &[(usize, MissingPolicy)]) -> RowCount {
        let mut skipped = RowCount::default();
        let skip_cols: Vec<usize> = (0..chosen.len())
            .filter(|&c| chosen[c].1 == MissingPolicy::Skip)
            .collect();
        if skip_cols.is_empty() {
            return skipped;
        }
        let mut kept = 0;
        for k in 0..self.times.len() {
            if skip_cols
                .iter()
                .any(|&c| self.values[k * self.width + c].is_nan())
            {
                skipped.add(self.lines[k]);
            } else {
                self.move_row(k, kept);
                kept += 1;
            }
        }
        self.truncate(kept);
        skipped
    }

    /// Fills the missing cells of the `hold` and `linear` columns, counting them per column.
    fn fill(
        &mut self,
        path: &Path,
        columns: &[ChosenColumn],
    ) -> Result<Vec<ColumnFill>, CsvFileError> {
        let mut fills = Vec::with_capacity(columns.len());
        for (c, column) in columns.iter().enumerate() {
            let fill = match column.missing {
                MissingPolicy::Hold | MissingPolicy::Linear => {
                    fill_column(&mut self.values, self.width, c, &self.times, column.missing)
                        .map_err(|_| CsvFileError::NoValues {
                            path: path.into(),
                            column: column.name.clone(),
                            policy: column.missing.name(),
                        })?
                }
                MissingPolicy::Error | MissingPolicy::Skip => ColumnFill::default(),
            };
            fills.push(fill);
        }
        Ok(fills)
    }

    /// Moves row `from` to row `to` (`to ≤ from`), overwriting it.
    pub fn move_row(&mut self, from: usize, to: usize) {
        if from != to {
            self.times[to] = self.times[from];
            self.lines[to] = self.lines[from];
            let w = self.width;
            self.values.copy_within(from * w..(from + 1) * w, to * w);
        }
    }

    /// Keeps the first `rows` rows.
    pub fn truncate(&mut self, rows: usize) {
        self.times.truncate(rows);
        self.lines.truncate(rows);
        self.values.truncate(rows * self.width);
    }
}

/// The file as [`open_csv`] reads it: line endings made `\n`, lines bounded in length.
type Bounded = BoundedLines<UnixNewlines<std::fs::File>>;

/// A reader of `path` that trims spaces around names and cells.
fn open_csv(path: &Path, has_header: bool) -> Result<csv::Reader<Bounded>, CsvFileError> {
    let file = std::fs::File::open(path).map_err(|source| CsvFileError::Open {
        path: path.into(),
        source,
    })?;
    Ok(csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .has_headers(has_header)
        .flexible(!has_header)
        .from_reader(BoundedLines::new(UnixNewlines::new(file))))
}

/// A CSV syntax or shape error in the file at `path`.
fn csv_error(path: &Path, source: csv::Error) -> CsvFileError {
    CsvFileError::Csv {
        path: path.into(),
        source,
    }
}

/// The header of the file at `path` (its first line, or the names given for a file without one):
/// finds columns by name, and names them in errors.
struct CsvHeader<'a> {
    path: &'a Path,
    names: csv::StringRecord,
    /// The number of fields every row must have, for a file without a header line.
    given: Option<usize>,
}

impl<'a> CsvHeader<'a> {
    /// The header of `reader`, which reads the file at `path`, or the `given` names.
    fn read(
        path: &'a Path,
        reader: &mut csv::Reader<Bounded>,
        given: Option<&[String]>,
    ) -> Result<CsvHeader<'a>, CsvFileError> {
        let names = match given {
            Some(names) => csv::StringRecord::from(names.to_vec()),
            None => reader
                .headers()
                .map_err(|source| csv_error(path, source))?
                .clone(),
        };
        Ok(CsvHeader {
            path,
            names,
            given: given.map(<[String]>::len),
        })
    }

    /// The index of column `name`, which param `param` names.
    fn column(&self, name: &str, param: &str) -> Result<usize, CsvFileError> {
        self.names
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| CsvFileError::MissingColumn {
                path: self.path.into(),
                column: name.into(),
                param: param.into(),
                available: some_names(self.names.iter(), 40),
            })
    }

    /// The data row `record` of the file, with as many fields as the given names.
    fn row<'r>(&'r self, record: &'r csv::StringRecord) -> Result<CsvRow<'r>, CsvFileError> {
        let line = record.position().map_or(0, |p| p.line());
        match self.given {
            Some(expected) if record.len() != expected => Err(CsvFileError::FieldCount {
                path: self.path.into(),
                line,
                fields: record.len(),
                expected,
            }),
            _ => Ok(CsvRow {
                header: self,
                record,
                line,
            }),
        }
    }
}

/// A data row of the file, and the line it is on.
struct CsvRow<'a> {
    header: &'a CsvHeader<'a>,
    record: &'a csv::StringRecord,
    line: u64,
}

impl CsvRow<'_> {
    /// The cell in column `index`: a finite number, or NaN for a missing value when `missing`
    /// is not `error`.
    fn number(&self, index: usize, missing: MissingPolicy) -> Result<f64, CsvFileError> {
        let text = self.record.get(index).unwrap_or("");
        if missing != MissingPolicy::Error && is_missing(text) {
            return Ok(f64::NAN);
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(CsvFileError::BadNumber {
                path: self.header.path.into(),
                line: self.line,
                column: self.header.names.get(index).unwrap_or("").into(),
                text: myoflow_engine::graph::names::excerpt(text),
            }),
        }
    }

    /// The row's time, in column `index`: not negative, not beyond [`MAX_TIME_S`], and after the
    /// `previous` row's.
    fn time(&self, index: usize, previous: Option<Time>) -> Result<Time, CsvFileError> {
        let time_s = self.number(index, MissingPolicy::Error)?;
        let (path, line) = (self.header.path.into(), self.line);
        if time_s < 0.0 {
            return Err(CsvFileError::NegativeTime { path, line, time_s });
        }
        if time_s > MAX_TIME_S {
            let max_s = MAX_TIME_S;
            return Err(CsvFileError::TimeTooLate {
                path,
                line,
                time_s,
                max_s,
            });
        }
        let time = Time::from_secs_f64(time_s);
        match previous {
            Some(previous) if time <= previous => Err(CsvFileError::NonMonotonicTime {
                path,
                line,
                time_s,
                previous_s: secs(previous),
            }),
            _ => Ok(time),
        }
    }
}
