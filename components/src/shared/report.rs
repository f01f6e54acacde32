//! What the experiment's scoring sinks share: their params (checked once, when the graph loads), the
//! trials they keep (allocated once, at build time) and the table they write and print when the run
//! stops.

use std::path::PathBuf;

use myoflow_engine::{BuildEnv, BuildError, DeclareContext};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The most trials a scoring sink keeps (`max_trials`), all allocated when it is built: a few MB, far
/// more than any session runs (the experiment has 15).
pub const MAX_TRIALS: usize = 100_000;

/// The params of a scoring sink.
#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScorerParams {
    /// Where to write the table, relative to the graph's directory; none by default.
    #[serde(default)]
    pub table_path: Option<PathBuf>,
    /// Also print the table on standard output at the end of the run.
    #[serde(default)]
    pub print: bool,
    /// How many trials to keep (allocated at build time, at most 100 000); later ones are counted,
    /// not kept.
    #[serde(default = "max_trials")]
    pub max_trials: usize,
}

impl ScorerParams {
    /// Refuses a `max_trials` above [`MAX_TRIALS`] and a `table_path` that is a directory.
    pub fn check(&self, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
        if self.max_trials > MAX_TRIALS {
            return Err(BuildError::param(
                "max_trials",
                format!(
                    "must be at most {MAX_TRIALS} (the trials are allocated when the graph is built), not {}",
                    self.max_trials
                ),
            ));
        }
        if let Some(t) = &self.table_path {
            let path = cx.resolve_output("table_path", t)?;
            if path.is_dir() {
                return Err(BuildError::param(
                    "table_path",
                    format!("`{}` is a directory; name a file in it", path.display()),
                ));
            }
        }
        Ok(())
    }

    /// The list the trials are kept in, allocated for `max_trials`.
    pub fn rows<R>(&self) -> Rows<R> {
        Rows::with_capacity(self.max_trials)
    }

    /// Where the table goes at `stop`, the path resolved against the graph's directory.
    pub fn report(&self, env: &BuildEnv) -> Report {
        Report {
            path: self.table_path.as_ref().map(|t| env.resolve(t)),
            print: self.print,
        }
    }
}

fn max_trials() -> usize {
    64
}

/// The params of a scoring sink that follows a teleoperation session's trials: those of
/// [`ScorerParams`] and which targets' trials to score.
#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrialScorerParams {
    /// Where to write the table, relative to the graph's directory; none by default.
    #[serde(default)]
    pub table_path: Option<PathBuf>,
    /// Also print the table on standard output at the end of the run.
    #[serde(default)]
    pub print: bool,
    /// How many trials to keep (allocated at build time, at most 100 000); later ones are counted,
    /// not kept.
    #[serde(default = "max_trials")]
    pub max_trials: usize,
    /// Score only the trials to these targets (labels from 1); every trial when empty (the default).
    #[serde(default)]
    pub only_targets: Vec<u32>,
}

impl TrialScorerParams {
    fn common(&self) -> ScorerParams {
        ScorerParams {
            table_path: self.table_path.clone(),
            print: self.print,
            max_trials: self.max_trials,
        }
    }

    /// [`ScorerParams::check`].
    pub fn check(&self, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
        self.common().check(cx)
    }

    /// [`ScorerParams::rows`].
    pub fn rows<R>(&self) -> Rows<R> {
        self.common().rows()
    }

    /// [`ScorerParams::report`].
    pub fn report(&self, env: &BuildEnv) -> Report {
        self.common().report(env)
    }
}

/// `labels` with its trial taken for outside the trials (0) when its target is not in `only` (and
/// `only` is not empty): what a scorer of [`TrialScorerParams::only_targets`] sees.
pub fn only_targets(labels: Labels, only: &[u32]) -> Labels {
    if only.is_empty() || only.contains(&labels.target) {
        labels
    } else {
        Labels { trial: 0, ..labels }
    }
}

/// A tick's protocol labels (the `protocol` output of `source.simulated_arm_subject`, or a recording's
/// log): trial (from 1; 0 outside trials), target, speed, phase (1 reach, 2 hold, 3 return).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Labels {
    pub trial: u32,
    pub target: u32,
    pub speed: u32,
    pub phase: u32,
}

impl Labels {
    pub fn of(protocol: &[f64]) -> Labels {
        Labels {
            trial: protocol[0] as u32,
            target: protocol[1] as u32,
            speed: protocol[2] as u32,
            phase: protocol[3] as u32,
        }
    }
}

/// Follows the trials of a session through `current`, the running trial's accumulator: when the trial
/// label changes, takes the finished trial's accumulator out and returns it; when a trial is on and
/// none runs, starts one with `start(labels)`.
pub fn next_trial<A>(
    current: &mut Option<A>,
    trial_of: impl Fn(&A) -> u32,
    labels: Labels,
    start: impl FnOnce(Labels) -> A,
) -> Option<A> {
    let finished = current
        .as_ref()
        .is_some_and(|a| trial_of(a) != labels.trial)
        .then(|| current.take())
        .flatten();
    if labels.trial > 0 && current.is_none() {
        *current = Some(start(labels));
    }
    finished
}

/// Up to `max` rows, allocated at build time; rows beyond are counted, not kept.
#[derive(Debug)]
pub struct Rows<R> {
    rows: Vec<R>,
    max: usize,
    dropped: usize,
}

impl<R> Rows<R> {
    pub fn with_capacity(max: usize) -> Rows<R> {
        Rows {
            rows: Vec::with_capacity(max),
            max,
            dropped: 0,
        }
    }

    /// Keeps `row` if there is room, else counts it.
    pub fn push(&mut self, row: R) {
        if self.rows.len() < self.max {
            self.rows.push(row);
        } else {
            self.dropped += 1;
        }
    }

    pub fn as_slice(&self) -> &[R] {
        &self.rows
    }
}

/// Where a sink's table goes when the run stops.
#[derive(Debug)]
pub struct Report {
    /// Resolved against the graph's directory.
    pub path: Option<PathBuf>,
    pub print: bool,
}

impl Report {
    /// Writes `table` to the file atomically (creating its directory) and, when asked, to standard output; logs
    /// how many rows `rows` could not keep.
    pub fn finish<R>(&self, rows: &Rows<R>, table: &str) -> std::io::Result<()> {
        if rows.dropped > 0 {
            tracing::warn!(
                "{} trials beyond max_trials = {} were not kept",
                rows.dropped,
                rows.max
            );
        }
        if let Some(path) = &self.path {
            crate::shared::files::write_atomically(path, table.as_bytes())?;
        }
        if self.print {
            myoflow_engine::component::outputs::print_result(table)?;
        }
        Ok(())
    }
}

/// How the table names speed `speed` of `speeds`: slow, medium, fast when there are three.
pub fn speed_name(speed: u32, speeds: u32) -> String {
    match (speeds, speed) {
        (3, 1) => "slow".into(),
        (3, 2) => "medium".into(),
        (3, 3) => "fast".into(),
        _ => format!("speed {speed}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::scratch::ScratchDir;

    #[test]
    fn a_trial_ends_when_its_label_changes_and_the_next_starts_at_once() {
        let labels = |trial| Labels::of(&[trial as f64, 2.0, 1.0, 1.0]);
        let mut current: Option<u32> = None;
        let mut next = |trial| next_trial(&mut current, |a| *a, labels(trial), |l| l.trial);
        assert_eq!(next(0), None, "outside trials nothing starts");
        assert_eq!(next(1), None, "trial 1 starts");
        assert_eq!(next(1), None);
        assert_eq!(next(2), Some(1), "trial 1 ends as trial 2 starts");
        assert_eq!(next(0), Some(2));
        assert_eq!(current, None);
    }

    #[test]
    fn a_trial_to_a_target_not_scored_is_outside_the_trials() {
        let labels = Labels::of(&[7.0, 6.0, 2.0, 1.0]);
        assert_eq!(only_targets(labels, &[]), labels);
        assert_eq!(only_targets(labels, &[6]), labels);
        assert_eq!(only_targets(labels, &[1, 2, 3]).trial, 0);
    }

    #[test]
    fn rows_beyond_the_capacity_are_counted_not_kept() {
        let mut rows = Rows::with_capacity(2);
        for r in 0..5 {
            rows.push(r);
        }
        assert_eq!((rows.as_slice(), rows.dropped), (&[0, 1][..], 3));
    }

    #[test]
    fn the_table_is_written_into_a_directory_made_for_it() {
        let dir = ScratchDir::new("report_table");
        let path = dir.path().join("deep").join("table.md");
        let report = Report {
            path: Some(path.clone()),
            print: false,
        };
        report
            .finish(&Rows::<u8>::with_capacity(1), "| a |\n")
            .unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "| a |\n");
    }
}
