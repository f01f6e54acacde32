//! `sink.reach_scorer`: measures every reach of a teleoperation session and prints the experiment table.

use crate::shared::report::{next_trial, only_targets, Labels, Report, Rows, TrialScorerParams};

use myoflow_engine::{
    BoolInput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};

use table::{format_table, TrialRow};

/// Scores the hand estimates against the true hand, trial by trial, from the protocol labels the
/// session publishes (trial, target, speed, phase — 1 reach, 2 hold at the target).
///
/// Per trial: the RMS Cartesian distance between estimate and true hand over the reach phase, for the
/// ARMAX-only estimate and the corrected one; the final error, the distance at the last tick of the
/// reach (the moment the hand arrives); whether the grasp command rose during the hold at the target
/// and how long after arrival; and how many times it rose during the reach (false grasps).
///
/// Ports: inputs `protocol` (f64 × 4), `true_hand`, `armax_hand`, `corrected_hand` (f64 × 2, m, one
/// frame), `grasp` (bool × 1), optional `true_line_hand` (f64 × 2, m: the hand corrected with the true
/// line, scored like the others); output `trial` (f64 × 11, published on the tick a trial ends, its
/// channels named by [`TRIAL_COLUMNS`]: `trial`, `target`, `speed`, `reach_s` (reach duration, s),
/// `rms_armax_m`, `rms_corrected_m`, `final_armax_m`, `final_corrected_m`, `grasp_delay_s` (from
/// arrival to the first grasp, s, or −1 for none), `grasps_during_reach`, `rms_true_line_m` (or −1
/// when `true_line_hand` is not connected)).
///
/// At `stop` it formats the table (Markdown, see the `table` module) and writes it to `table_path`
/// (relative to the graph's directory) and, with `print = true`, to standard output — this sink is the
/// experiment's report, so writing it there is its job.
///
/// With `only_targets`, trials to other targets are not scored (a graph can score a target outside
/// a known set on its own table).
///
/// Choices: a trial ends when the trial label changes (or at `stop`); trials are kept in a list
/// allocated at build time for `max_trials` (at most [`MAX_TRIALS`](crate::shared::report::MAX_TRIALS)),
/// beyond which further trials are not kept (and counted in the log at `stop`); a `table_path` that is
/// a directory is refused when the graph loads.
pub struct ReachScorer {
    ports: ReachScorerPorts,
    rows: Rows<TrialRow>,
    current: Option<Accumulator>,
    report: Report,
    /// Targets whose trials are scored (all when empty).
    only_targets: Vec<u32>,
}

#[derive(Clone, Copy, Debug, Default)]
struct Accumulator {
    row: TrialRow,
    reach_ticks: u64,
    sum_armax: f64,
    sum_corrected: f64,
    sum_true_line: Option<f64>,
    arrived_at: Option<f64>,
    last_grasp: bool,
}

/// The names of the `trial` output's channels, in order (the values of `TrialRow::to_output`).
pub const TRIAL_COLUMNS: [&str; 11] = [
    "trial",
    "target",
    "speed",
    "reach_s",
    "rms_armax_m",
    "rms_corrected_m",
    "final_armax_m",
    "final_corrected_m",
    "grasp_delay_s",
    "grasps_during_reach",
    "rms_true_line_m",
];

pub type ReachScorerParams = TrialScorerParams;

#[derive(Clone, Copy, Debug)]
pub struct ReachScorerPorts {
    protocol: Input,
    true_hand: Input,
    armax_hand: Input,
    corrected_hand: Input,
    grasp: BoolInput,
    true_line_hand: Input,
    trial: Output,
}

/// One tick's hand points, m: the true hand and the estimates scored against it.
struct Hands<'a> {
    truth: &'a [f64],
    armax: &'a [f64],
    corrected: &'a [f64],
    /// The hand corrected with the true line, once that input has a sample.
    true_line: Option<&'a [f64]>,
}

impl Accumulator {
    /// Adds one tick of protocol phase `phase` at time `now` (s; ticks of `dt` s) to the running trial:
    /// during the reach (1) the squared errors, the reach time, the final errors and the grasp command's
    /// rising edges; during the hold (2) the time from arrival to the first grasp command.
    fn add_tick(&mut self, phase: u32, now: f64, dt: f64, grasp: bool, hands: &Hands<'_>) {
        let rising = grasp && !self.last_grasp;
        self.last_grasp = grasp;
        match phase {
            1 => {
                let (a, c) = (
                    distance(hands.armax, hands.truth),
                    distance(hands.corrected, hands.truth),
                );
                self.sum_armax += a * a;
                self.sum_corrected += c * c;
                if let Some(hand) = hands.true_line {
                    let l = distance(hand, hands.truth);
                    *self.sum_true_line.get_or_insert(0.0) += l * l;
                }
                self.reach_ticks += 1;
                self.row.reach_s = self.reach_ticks as f64 * dt;
                self.row.final_armax_m = a;
                self.row.final_corrected_m = c;
                if rising {
                    self.row.grasps_during_reach += 1;
                }
            }
            2 => {
                let arrived = *self.arrived_at.get_or_insert(now);
                if grasp && self.row.grasp_after_s.is_none() {
                    self.row.grasp_after_s = Some(now - arrived);
                }
            }
            _ => {}
        }
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl ReachScorer {
    /// The trials measured so far.
    pub fn rows(&self) -> &[TrialRow] {
        self.rows.as_slice()
    }

    /// Scores a finished trial and keeps its row; `None` for a trial without a reach.
    fn finish_trial(&mut self, acc: Accumulator) -> Option<TrialRow> {
        let mut row = acc.row;
        if acc.reach_ticks == 0 {
            return None;
        }
        let n = acc.reach_ticks as f64;
        row.rms_armax_m = (acc.sum_armax / n).sqrt();
        row.rms_corrected_m = (acc.sum_corrected / n).sqrt();
        row.rms_true_line_m = acc.sum_true_line.map(|sum| (sum / n).sqrt());
        self.rows.push(row);
        Some(row)
    }
}

impl ComponentKind for ReachScorer {
    type Params = ReachScorerParams;
    type Ports = ReachScorerPorts;
    const KIND: &'static str = "sink.reach_scorer";
    const DOC: &'static str =
        "Scores each reach (RMS and final hand error, ARMAX vs corrected; grasp timing) and prints the table.";

    fn declare(
        p: &ReachScorerParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ReachScorerPorts, BuildError> {
        p.check(cx)?;
        Ok(ReachScorerPorts {
            protocol: cx.input("protocol", 4, "trial, target, speed, phase"),
            true_hand: cx.input("true_hand", 2, "true hand point, m"),
            armax_hand: cx.input(
                "armax_hand",
                2,
                "hand point from the ARMAX estimate alone, m",
            ),
            corrected_hand: cx.input(
                "corrected_hand",
                2,
                "hand point from the corrected estimate, m",
            ),
            grasp: cx.bool_input("grasp", 1, "gripper command"),
            true_line_hand: cx.optional_input(
                "true_line_hand",
                2,
                "hand point corrected with the true reach line (the method's ceiling), m",
            ),
            trial: cx.named_output("trial", &TRIAL_COLUMNS, "one trial's scores (see the doc)"),
        })
    }

    fn build(
        p: &ReachScorerParams,
        ports: ReachScorerPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(ReachScorer {
            ports,
            rows: p.rows(),
            current: None,
            report: p.report(env),
            only_targets: p.only_targets.clone(),
        })
    }
}

impl Component for ReachScorer {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        let scored = [
            ports.protocol,
            ports.true_hand,
            ports.armax_hand,
            ports.corrected_hand,
        ];
        if scored.iter().any(|&input| ctx.stamp(input).is_none()) {
            ctx.skip(ports.trial);
            return Ok(());
        }
        let now = ctx.now().as_secs_f64();
        let dt = ctx.dt();
        let labels = only_targets(Labels::of(ctx.read(ports.protocol)), &self.only_targets);
        let phase = labels.phase;
        let ended = next_trial(
            &mut self.current,
            |a| a.row.trial,
            labels,
            |l| Accumulator {
                row: TrialRow {
                    trial: l.trial,
                    target: l.target,
                    speed: l.speed,
                    ..TrialRow::default()
                },
                ..Accumulator::default()
            },
        );
        let finished = ended.and_then(|acc| self.finish_trial(acc));
        if let Some(acc) = self.current.as_mut() {
            let hands = Hands {
                truth: ctx.read(ports.true_hand),
                armax: ctx.read(ports.armax_hand),
                corrected: ctx.read(ports.corrected_hand),
                true_line: ctx.read_if_any(ports.true_line_hand),
            };
            acc.add_tick(phase, now, dt, ctx.read_bool(ports.grasp, 0), &hands);
        }
        match finished {
            Some(row) => ctx.write(ports.trial, &row.to_output()),
            None => ctx.skip(ports.trial),
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        if let Some(acc) = self.current.take() {
            self.finish_trial(acc);
        }
        let table = format_table(self.rows.as_slice());
        Ok(self.report.finish(&self.rows, &table)?)
    }
}

#[cfg(test)]
mod tests;

mod table;
