//! `sink.robot_scorer`: how the simulated robot followed its commands, trial by trial — the robot half
//! of the teleoperation experiment's report.

use crate::shared::report::{next_trial, only_targets, Labels, Report, Rows, TrialScorerParams};
use std::fmt::Write as _;

use myoflow_engine::{
    BoolInput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};

use crate::shared::report::speed_name;

/// Scores the robot side of each trial from the protocol labels (trial, target, speed, phase — 1
/// reach, 2 hold at the target, 3 return): over the reach and the hold, the RMS planar distance between
/// the flange (`hand`, x and y of the driver's base frame) and the point the inverse kinematics aimed
/// it at (`target`, X and Y of the same frame), and that distance at the end of the hold (the robot at
/// rest where the operator held); the ticks the target was out of reach and the driver held instead
/// of following; and the commands the driver clamped to its joint limits or refused as non-finite
/// during the trial (the growth of its counters).
///
/// Ports: inputs `protocol` (f64 × 4), `target` (f64 × 3: X, Y, Q, m, m, rad), `hand` (f64 × 3: x, y,
/// z, m), `reachable` and `holding` (bool × 1), `clamped` and `rejected` (f64 × 1, the driver's running
/// counts); output `trial` (f64 × 9, on the tick a trial ends, its channels named by
/// [`TRIAL_COLUMNS`]: `trial`, `target`, `speed`, `rms_tracking_m`, `final_tracking_m`,
/// `unreachable_ticks`, `holding_ticks`, `clamped_commands`, `rejected_commands`).
///
/// At `stop` it formats the table (Markdown) and writes it to `table_path` (relative to the graph's
/// directory) and, with `print = true`, to standard output. Choices: as `sink.reach_scorer` (a trial
/// ends when its label changes; at most `max_trials` are kept, allocated at build time, at most
/// [`MAX_TRIALS`](crate::shared::report::MAX_TRIALS); a `table_path` that is a directory is refused;
/// with `only_targets` the other targets' trials are not scored);
/// ticks before the first target and hand samples are not scored.
pub struct RobotScorer {
    ports: RobotScorerPorts,
    rows: Rows<RobotRow>,
    current: Option<Trial>,
    report: Report,
    /// Targets whose trials are scored (all when empty).
    only_targets: Vec<u32>,
    /// Ticks the driver held, in trials or not (a host lost between trials still makes it hold).
    held_in_run: u64,
}

/// What one trial measured on the robot. Distances in m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotRow {
    pub trial: u32,
    pub target: u32,
    pub speed: u32,
    pub rms_tracking_m: f64,
    pub final_tracking_m: f64,
    pub unreachable_ticks: u64,
    pub holding_ticks: u64,
    pub clamped: f64,
    pub rejected: f64,
}

impl RobotRow {
    /// The values of the `trial` output, in the order of [`TRIAL_COLUMNS`].
    pub fn to_output(self) -> [f64; TRIAL_COLUMNS.len()] {
        [
            self.trial as f64,
            self.target as f64,
            self.speed as f64,
            self.rms_tracking_m,
            self.final_tracking_m,
            self.unreachable_ticks as f64,
            self.holding_ticks as f64,
            self.clamped,
            self.rejected,
        ]
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Trial {
    row: RobotRow,
    ticks: u64,
    sum_sq: f64,
    /// The driver's counters when the trial began.
    clamped_at_start: f64,
    rejected_at_start: f64,
}

pub type RobotScorerParams = TrialScorerParams;

/// The names of the `trial` output's channels, in order (the values of [`RobotRow::to_output`]).
pub const TRIAL_COLUMNS: [&str; 9] = [
    "trial",
    "target",
    "speed",
    "rms_tracking_m",
    "final_tracking_m",
    "unreachable_ticks",
    "holding_ticks",
    "clamped_commands",
    "rejected_commands",
];

#[derive(Clone, Copy, Debug)]
pub struct RobotScorerPorts {
    protocol: Input,
    target: Input,
    hand: Input,
    reachable: BoolInput,
    holding: BoolInput,
    clamped: Input,
    rejected: Input,
    trial: Output,
}

impl ComponentKind for RobotScorer {
    type Params = RobotScorerParams;
    type Ports = RobotScorerPorts;
    const KIND: &'static str = "sink.robot_scorer";
    const DOC: &'static str =
        "Scores how the robot followed its commands in each trial (tracking, reach, holds, clamps) and prints the table.";

    fn declare(
        p: &RobotScorerParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<RobotScorerPorts, BuildError> {
        p.check(cx)?;
        Ok(RobotScorerPorts {
            protocol: cx.input("protocol", 4, "trial, target, speed, phase"),
            target: cx.input(
                "target",
                3,
                "(X, Y, Q) the inverse kinematics aimed at, m, m, rad",
            ),
            hand: cx.input(
                "hand",
                3,
                "the robot's flange (x, y, z) in the same frame, m",
            ),
            reachable: cx.bool_input("reachable", 1, "the target was reachable"),
            holding: cx.bool_input("holding", 1, "the driver held instead of following"),
            clamped: cx.input("clamped", 1, "the driver's count of clamped commands"),
            rejected: cx.input("rejected", 1, "the driver's count of refused commands"),
            trial: cx.named_output("trial", &TRIAL_COLUMNS, "one trial's scores (see the doc)"),
        })
    }

    fn build(
        p: &RobotScorerParams,
        ports: RobotScorerPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(RobotScorer {
            ports,
            rows: p.rows(),
            current: None,
            report: p.report(env),
            only_targets: p.only_targets.clone(),
            held_in_run: 0,
        })
    }
}

impl RobotScorer {
    /// The trials measured so far.
    pub fn rows(&self) -> &[RobotRow] {
        self.rows.as_slice()
    }

    /// Scores a finished trial and keeps its row; `None` for a trial with nothing scored.
    fn finish_trial(&mut self, trial: Trial) -> Option<RobotRow> {
        if trial.ticks == 0 {
            return None;
        }
        let mut row = trial.row;
        row.rms_tracking_m = (trial.sum_sq / trial.ticks as f64).sqrt();
        self.rows.push(row);
        Some(row)
    }
}

impl Component for RobotScorer {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        if [ports.protocol, ports.target, ports.hand]
            .iter()
            .any(|&input| ctx.stamp(input).is_none())
        {
            ctx.skip(ports.trial);
            return Ok(());
        }
        if ctx.read_bool(ports.holding, 0) {
            self.held_in_run += 1;
        }
        let labels = only_targets(Labels::of(ctx.read(ports.protocol)), &self.only_targets);
        let phase = labels.phase;
        let (clamped, rejected) = (ctx.scalar(ports.clamped), ctx.scalar(ports.rejected));
        let ended = next_trial(
            &mut self.current,
            |t| t.row.trial,
            labels,
            |l| Trial {
                row: RobotRow {
                    trial: l.trial,
                    target: l.target,
                    speed: l.speed,
                    ..RobotRow::default()
                },
                clamped_at_start: clamped,
                rejected_at_start: rejected,
                ..Trial::default()
            },
        );
        let finished = ended.and_then(|t| self.finish_trial(t));
        if let Some(t) = self.current.as_mut() {
            if phase == 1 || phase == 2 {
                let (target, hand) = (ctx.read(ports.target), ctx.read(ports.hand));
                let d = ((hand[0] - target[0]).powi(2) + (hand[1] - target[1]).powi(2)).sqrt();
                t.sum_sq += d * d;
                t.ticks += 1;
                t.row.final_tracking_m = d;
                if !ctx.read_bool(ports.reachable, 0) {
                    t.row.unreachable_ticks += 1;
                }
                if ctx.read_bool(ports.holding, 0) {
                    t.row.holding_ticks += 1;
                }
            }
            t.row.clamped = clamped - t.clamped_at_start;
            t.row.rejected = rejected - t.rejected_at_start;
        }
        match finished {
            Some(row) => ctx.write(ports.trial, &row.to_output()),
            None => ctx.skip(ports.trial),
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if let Some(t) = self.current.take() {
            self.finish_trial(t);
        }
        let table = format_table(self.rows.as_slice(), self.held_in_run);
        Ok(self.report.finish(&self.rows, &table)?)
    }
}

/// The table as Markdown, rows ordered by target then speed, with a closing summary; a last line
/// says how many ticks of the whole run the driver held, when it held on any.
pub fn format_table(rows: &[RobotRow], held_in_run: u64) -> String {
    let mut sorted = rows.to_vec();
    sorted.sort_by_key(|r| (r.target, r.speed, r.trial));
    let speeds = rows.iter().map(|r| r.speed).max().unwrap_or(0);
    let mut s = String::from(
        "\nRobot: the PA-10's flange against the inverse kinematics' target during each reach and hold\n\n\
         | target | speed | RMS tracking (mm) | at the end of the hold (mm) | unreachable ticks | holding ticks | clamped | refused |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for r in &sorted {
        let _ = writeln!(
            s,
            "| T{} | {} | {:.1} | {:.1} | {} | {} | {} | {} |",
            r.target,
            speed_name(r.speed, speeds),
            1000.0 * r.rms_tracking_m,
            1000.0 * r.final_tracking_m,
            r.unreachable_ticks,
            r.holding_ticks,
            r.clamped,
            r.rejected,
        );
    }
    let n = rows.len().max(1) as f64;
    let mean = rows.iter().map(|r| r.rms_tracking_m).sum::<f64>() / n;
    let worst_final = rows.iter().map(|r| r.final_tracking_m).fold(0.0, f64::max);
    let _ = writeln!(
        s,
        "\nMean RMS tracking over {} trials {:.1} mm; at most {:.1} mm off at the end of a hold; {} unreachable and {} holding ticks; {} commands clamped, {} refused.",
        rows.len(),
        1000.0 * mean,
        1000.0 * worst_final,
        rows.iter().map(|r| r.unreachable_ticks).sum::<u64>(),
        rows.iter().map(|r| r.holding_ticks).sum::<u64>(),
        rows.iter().map(|r| r.clamped).sum::<f64>(),
        rows.iter().map(|r| r.rejected).sum::<f64>(),
    );
    if held_in_run > 0 {
        let _ = writeln!(
            s,
            "The driver held (stale or refused commands) on {held_in_run} ticks of the whole run."
        );
    }
    s
}

#[cfg(test)]
mod tests;
