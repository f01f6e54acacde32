//! The params of [`super`] (`source.csv_replay`) and their checks, each refused at its key.

use std::collections::{BTreeMap, HashSet};
use std::ops::Range;
use std::path::PathBuf;

use myoflow_engine::port::MAX_WIDTH;
use myoflow_engine::{BuildError, Rate};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::grid::{default_tolerance_s, secs_of, UnplacedRows};
use super::missing::MissingPolicy;
use super::table::{ChosenColumn, RowTimes, TableSpec};

/// The most names `column_names` may give (the columns of a file without a header line).
pub const MAX_FILE_COLUMNS: usize = 65_536;

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CsvReplayParams {
    /// The file to read, relative to the graph file's directory.
    pub path: PathBuf,
    /// The column with the row times, in seconds. Default `time_s`.
    #[serde(default = "time_s")]
    pub time_column: String,
    /// The columns of the single output `out`, in channel order (1 to 4096). Give this or `outputs`.
    #[serde(default)]
    pub columns: Vec<String>,
    /// Several outputs, each `{ name = "emg", columns = ["emg0", "emg1"] }`, 4096 columns in all at
    /// most. Give this or `columns`.
    #[serde(default)]
    pub outputs: Vec<ReplayedOutput>,
    /// What happens after the last row: `hold` it, or `stop_publishing`.
    #[serde(default)]
    pub at_end: AtEnd,
    /// What a missing cell (empty, `NaN`, `NULL`, `NA` …) of a chosen column does: `error` (the
    /// default), `hold`, `linear` or `skip`.
    #[serde(default)]
    pub missing: MissingPolicy,
    /// Per-column exceptions to `missing`, e.g. `{ emg3 = "linear" }`; keys are chosen columns.
    #[serde(default)]
    pub missing_by_column: BTreeMap<String, MissingPolicy>,
    /// How far a row's time may be from a tick and still be that tick's row, s: at least 0, below
    /// half the tick period. Default 1e-6 (at most a quarter period).
    #[serde(default)]
    pub tick_tolerance_s: Option<f64>,
    /// What becomes of a row that shares its tick with a later one: `drop` it (counted and logged,
    /// the default) or `error`.
    #[serde(default)]
    pub unplaced_rows: UnplacedRows,
    /// For a file without a header line: the names of its columns, in file order (at most 65 536).
    #[serde(default)]
    pub column_names: Vec<String>,
    /// For a file without a time column: its sample rate, Hz (row k is at tick k of this rate).
    #[serde(default)]
    pub row_rate_hz: Option<u64>,
}

/// One output port: its name and the columns of its channels, in order.
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReplayedOutput {
    pub name: String,
    pub columns: Vec<String>,
}

/// Behaviour after the last row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AtEnd {
    #[default]
    Hold,
    StopPublishing,
}

fn time_s() -> String {
    "time_s".into()
}

impl Default for CsvReplayParams {
    /// The defaults of every param, with an empty path and no columns.
    fn default() -> CsvReplayParams {
        CsvReplayParams {
            path: PathBuf::new(),
            time_column: time_s(),
            columns: Vec::new(),
            outputs: Vec::new(),
            at_end: AtEnd::Hold,
            missing: MissingPolicy::Error,
            missing_by_column: BTreeMap::new(),
            tick_tolerance_s: None,
            unplaced_rows: UnplacedRows::Drop,
            column_names: Vec::new(),
            row_rate_hz: None,
        }
    }
}

impl CsvReplayParams {
    /// The output ports, in order: `out` with `columns`, or `outputs`.
    pub fn ports(&self) -> Vec<ReplayedOutput> {
        if self.outputs.is_empty() {
            vec![ReplayedOutput {
                name: "out".into(),
                columns: self.columns.clone(),
            }]
        } else {
            self.outputs.clone()
        }
    }

    /// Each port's channels within a row.
    pub fn ranges(&self) -> Vec<Range<usize>> {
        let mut start = 0;
        self.ports()
            .iter()
            .map(|p| {
                start += p.columns.len();
                start - p.columns.len()..start
            })
            .collect()
    }

    /// What to read from the file (after [`Self::check`]).
    pub fn spec(&self) -> TableSpec<'_> {
        let param = |i: usize, j: usize| match self.outputs.is_empty() {
            true => "columns".to_string(),
            false => format!("outputs[{i}].columns[{j}]"),
        };
        let columns = self
            .ports()
            .iter()
            .enumerate()
            .flat_map(|(i, p)| {
                p.columns
                    .iter()
                    .enumerate()
                    .map(move |(j, c)| (i, j, c.clone()))
            })
            .map(|(i, j, name)| ChosenColumn {
                missing: self
                    .missing_by_column
                    .get(&name)
                    .copied()
                    .unwrap_or(self.missing),
                param: param(i, j),
                name,
            })
            .collect();
        let times = match self.row_rate_hz.map(Rate::hz) {
            Some(Ok(rate)) => RowTimes::Rate(rate),
            _ => RowTimes::Column(&self.time_column),
        };
        TableSpec {
            times,
            columns,
            header: (!self.column_names.is_empty()).then_some(&self.column_names[..]),
        }
    }

    /// The tolerance at `rate`, s: the param, or the default.
    pub fn tolerance_s(&self, rate: Rate) -> f64 {
        self.tick_tolerance_s
            .unwrap_or_else(|| default_tolerance_s(rate))
    }

    /// Refuses, at its key, params that name no column, too many, an invalid port, or give a
    /// tolerance, rate or header that cannot be used.
    pub fn check(&self, rate: Rate) -> Result<(), BuildError> {
        self.check_ports()?;
        self.check_missing()?;
        self.check_file_shape()?;
        let tolerance_s = self.tolerance_s(rate);
        let half_period_s = secs_of(rate.period()) / 2.0;
        if !(tolerance_s >= 0.0 && tolerance_s < half_period_s) {
            return Err(BuildError::param(
                "tick_tolerance_s",
                format!(
                    "must be at least 0 and below half the tick period ({half_period_s} s at \
                     {rate}), so that a row is near one tick at most; not {tolerance_s:?}"
                ),
            ));
        }
        Ok(())
    }

    fn check_ports(&self) -> Result<(), BuildError> {
        match (self.columns.is_empty(), self.outputs.is_empty()) {
            (true, true) => {
                return Err(BuildError::param(
                    "columns",
                    "must name at least one column",
                ))
            }
            (false, false) => {
                return Err(BuildError::param(
                    "outputs",
                    "cannot be given together with `columns`; use one of them",
                ))
            }
            _ => {}
        }
        let total: usize = self.ports().iter().map(|p| p.columns.len()).sum();
        if total > MAX_WIDTH {
            let key = if self.outputs.is_empty() {
                "columns"
            } else {
                "outputs"
            };
            return Err(BuildError::param(
                key,
                format!(
                    "names {total} columns, more than the {MAX_WIDTH} channels a port may have"
                ),
            ));
        }
        for (i, output) in self.outputs.iter().enumerate() {
            let valid = !output.name.is_empty()
                && output
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_');
            if !valid || self.outputs[..i].iter().any(|o| o.name == output.name) {
                return Err(BuildError::param(
                    &format!("outputs[{i}].name"),
                    format!(
                        "output name `{}` must be unique and made of letters, digits and `_`",
                        myoflow_engine::graph::names::excerpt(&output.name)
                    ),
                ));
            }
            if output.columns.is_empty() {
                return Err(BuildError::param(
                    &format!("outputs[{i}].columns"),
                    format!("output `{}` names no columns", output.name),
                ));
            }
        }
        Ok(())
    }

    /// Every key of `missing_by_column` must be a chosen column.
    fn check_missing(&self) -> Result<(), BuildError> {
        let chosen: HashSet<&str> = self
            .columns
            .iter()
            .chain(self.outputs.iter().flat_map(|o| &o.columns))
            .map(String::as_str)
            .collect();
        match self
            .missing_by_column
            .keys()
            .find(|k| !chosen.contains(k.as_str()))
        {
            Some(key) => Err(BuildError::param(
                &format!("missing_by_column.{key}"),
                "is not one of the columns the replay publishes",
            )),
            None => Ok(()),
        }
    }

    /// `column_names` bounded, without empty or repeated names; a valid `row_rate_hz`, not with a
    /// `time_column`.
    fn check_file_shape(&self) -> Result<(), BuildError> {
        if self.column_names.len() > MAX_FILE_COLUMNS {
            return Err(BuildError::param(
                "column_names",
                format!(
                    "names {} columns, more than the {MAX_FILE_COLUMNS} accepted",
                    self.column_names.len()
                ),
            ));
        }
        let mut seen = HashSet::new();
        if let Some(j) = self
            .column_names
            .iter()
            .position(|n| n.is_empty() || !seen.insert(n.as_str()))
        {
            return Err(BuildError::param(
                &format!("column_names[{j}]"),
                "is empty or appears twice",
            ));
        }
        if let Some(hz) = self.row_rate_hz {
            if let Err(e) = Rate::hz(hz) {
                return Err(BuildError::param("row_rate_hz", format!("{e} ({hz})")));
            }
            if self.time_column != time_s() {
                return Err(BuildError::param(
                    "row_rate_hz",
                    "cannot be given together with `time_column`; a file has one or the other",
                ));
            }
        }
        Ok(())
    }
}
