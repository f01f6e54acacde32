//! What importing a recording did, for the log ([`super`], `source.csv_replay`).

use std::fmt;
use std::path::PathBuf;

use super::grid::{GridReport, RowCount};
use super::missing::{ColumnFill, MissingPolicy};
use super::table::{ChosenColumn, LoadReport};

/// Counts of everything the import did besides publishing rows as they are: filled samples per
/// column, skipped, dropped and late rows.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportSummary {
    pub path: PathBuf,
    pub load: LoadReport,
    pub grid: GridReport,
    /// The chosen columns (names and policies), as `load.filled`.
    pub columns: Vec<(String, MissingPolicy)>,
    /// The tick tolerance used, s.
    pub tolerance_s: f64,
    /// Rows published, one tick each.
    pub rows_published: u64,
}

impl ImportSummary {
    pub fn new(
        path: PathBuf,
        load: LoadReport,
        grid: GridReport,
        columns: &[ChosenColumn],
        tolerance_s: f64,
        rows_published: u64,
    ) -> ImportSummary {
        ImportSummary {
            path,
            load,
            grid,
            columns: columns
                .iter()
                .map(|c| (c.name.clone(), c.missing))
                .collect(),
            tolerance_s,
            rows_published,
        }
    }

    /// Samples filled, over every column.
    pub fn filled(&self) -> u64 {
        self.load.filled.iter().map(|f| f.samples).sum()
    }

    /// Whether anything in the file was changed or left out (filled, skipped or dropped).
    pub fn altered(&self) -> bool {
        self.filled() > 0 || self.load.skipped.rows > 0 || self.grid.dropped.rows > 0
    }
}

/// One line: `` `data.csv`: 500 rows read, 498 published; 3 samples filled (`a`: 3 by hold, longest
/// gap 2 rows); 1 row skipped for a missing value (first at line 7); 1 row dropped … ``.
impl fmt::Display for ImportSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "`{}`: {} rows read, {} published",
            self.path.display(),
            self.load.rows_read,
            self.rows_published
        )?;
        write!(f, "; {} samples filled", self.filled())?;
        let filled: Vec<String> = self
            .columns
            .iter()
            .zip(&self.load.filled)
            .filter(|(_, fill)| fill.samples > 0)
            .map(|((name, policy), fill)| column_fill(name, *policy, fill))
            .collect();
        if !filled.is_empty() {
            write!(f, " ({})", filled.join(", "))?;
        }
        write_rows(f, "skipped for a missing value", self.load.skipped)?;
        write_rows(
            f,
            "dropped because a later row has the same tick",
            self.grid.dropped,
        )?;
        write_rows(
            f,
            &format!(
                "farther than {} s from every tick, published at the next one",
                self.tolerance_s
            ),
            self.grid.late,
        )?;
        if self.grid.late.rows > 0 {
            write!(f, ", {} s late at most", self.grid.max_late.as_secs_f64())?;
        }
        Ok(())
    }
}

fn column_fill(name: &str, policy: MissingPolicy, fill: &ColumnFill) -> String {
    format!(
        "`{}`: {} by {}, longest gap {} rows",
        myoflow_engine::graph::names::excerpt(name),
        fill.samples,
        policy.name(),
        fill.longest_gap_rows
    )
}

fn write_rows(f: &mut fmt::Formatter<'_>, what: &str, count: RowCount) -> fmt::Result {
    write!(f, "; {} rows {what}", count.rows)?;
    if let Some(line) = count.first_line {
        write!(f, " (first at line {line})")?;
    }
    Ok(())
}
