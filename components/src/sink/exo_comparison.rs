//! `sink.exo_comparison`: the paper's section 5 comparison of two runs of the same task side by side —
//! the conventional controller (eq. 3) and the proposed one (eqs. 8–17) — at the hand and at the
//! joints (Hayashi, Kiguchi & Dubey, Figs. 7–8 and 10–11; issue 11's table).

use std::path::PathBuf;

use myoflow_engine::{
    BoolInput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::report::{Report, Rows};
use tally::{
    format_table, point_distance, MethodSample, MethodTally, PairTally, TableText, METHOD_COLUMNS,
    PAIR_COLUMNS,
};

pub mod tally;

/// Scores two closed loops of wearer and exoskeleton performing the same task, method `a` and method
/// `b` (by default labelled conventional and proposed), over the whole run from `from_s`:
/// - **hand path**: each hand point's distance from its wearer's intended one, RMS, m (mm in the
///   table); and the **difference between the methods**, the distance between the two hand points,
///   RMS and largest (the paper: "the hand motions are almost the same");
/// - **joint-level intention error**: the RMS of each arm joint angle against the intended one
///   (`q` the arm's true angles, `intended_q` the wearer's), per joint and together for the elbow's
///   joints (q1–q3, the elbow's position from the shoulder, eq. 9's τ_e) and the wrist's (q5–q7, the
///   hand's orientation from the elbow, eq. 13's τ_w), and for `named_joints`, the joints the paper's
///   text names for the experiment (motor 7 in the pouring task; motors 1 and 4 in the rack task);
/// - **effort**: the time mean of eq. 1's normalised features (fraction of MVC), ch. 12 (extensor
///   carpi ulnaris, Fig. 8's channel) and the mean over the 16 channels;
/// - **safety events**: the driver's `safety` and the monitor's `counts` at the end (running counts)
///   and the ticks a robot joint pressed on a stopper.
///
/// Ports (each `_a` input has a `_b` twin for the other method; all at the scorer's rate):
/// - in `hand_a`, `intended_hand_a` (f64 × 12: x, y, z m, r11…r33): hand frame and intended hand frame;
/// - in `q_a`, `intended_q_a` (f64 × 7, rad): the arm's true and intended joint angles;
/// - in `features_a` (f64 × 16, fractions of MVC): eq. 1's features;
/// - in `driver_a` (f64 × 4), `monitor_a` (f64 × 4): `driver.exo_sim`'s `safety` and
///   `controller.safety_monitor`'s `counts`;
/// - in `at_stopper_a` (bool × 7): `driver.exo_sim`'s stopper contacts;
/// - out `scores` (f64 × 28): the running scores, `a_…` and `b_…` ([`tally::METHOD_COLUMNS`]) then
///   the pair's ([`tally::PAIR_COLUMNS`]), every tick once every input has a sample.
///
/// At `stop` the table goes to `table_path` (relative to the graph's directory, written atomically)
/// and, with `print = true`, to standard output. A tick with a non-finite distance, angle or feature is
/// counted (`non-finite ticks`) instead of poisoning the means.
pub struct ExoComparison {
    ports: ExoComparisonPorts,
    methods: [MethodTally; 2],
    pair: PairTally,
    report: Report,
    title: String,
    labels: [String; 2],
    named_joints: Vec<usize>,
    from_s: f64,
    last_s: f64,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExoComparisonParams {
    /// The table's heading, e.g. "Pouring water (Fig. 6)". At most 200 characters.
    #[serde(default = "title")]
    pub title: String,
    /// The names of methods a and b. Each 1 to 60 characters.
    #[serde(default = "labels")]
    pub labels: [String; 2],
    /// The joints the paper names for this experiment, 1 to 7 each; 1 to 7 of them. Default [7].
    #[serde(default = "named")]
    pub named_joints: Vec<usize>,
    /// Score from this time on, s (0 to a day). Default 0.
    #[serde(default)]
    pub from_s: f64,
    /// Where to write the table, relative to the graph's directory; none by default.
    #[serde(default)]
    pub table_path: Option<PathBuf>,
    /// Also print the table on standard output at the end of the run.
    #[serde(default)]
    pub print: bool,
}

fn title() -> String {
    "Conventional vs proposed".into()
}
fn labels() -> [String; 2] {
    ["conventional".into(), "proposed".into()]
}
fn named() -> Vec<usize> {
    vec![7]
}

#[derive(Clone, Copy, Debug)]
pub struct MethodPorts {
    hand: Input,
    intended_hand: Input,
    q: Input,
    intended_q: Input,
    features: Input,
    driver: Input,
    monitor: Input,
    at_stopper: BoolInput,
}

#[derive(Clone, Copy, Debug)]
pub struct ExoComparisonPorts {
    methods: [MethodPorts; 2],
    scores: Output,
}

fn check(p: &ExoComparisonParams, cx: &DeclareContext<'_>) -> Result<(), BuildError> {
    if p.title.chars().count() > 200 {
        return Err(BuildError::param("title", "must be at most 200 characters"));
    }
    for (i, l) in p.labels.iter().enumerate() {
        if l.is_empty() || l.chars().count() > 60 {
            return Err(BuildError::param(
                &format!("labels[{i}]"),
                "must be 1 to 60 characters",
            ));
        }
    }
    if p.named_joints.is_empty()
        || p.named_joints.len() > 7
        || p.named_joints.iter().any(|j| !(1..=7).contains(j))
    {
        return Err(BuildError::param(
            "named_joints",
            "must list 1 to 7 joint numbers, each from 1 to 7",
        ));
    }
    if !(p.from_s >= 0.0 && p.from_s <= 86_400.0) {
        return Err(BuildError::param("from_s", "must be from 0 to 86400 s"));
    }
    if let Some(t) = &p.table_path {
        cx.resolve_output("table_path", t)?;
    }
    Ok(())
}

fn declare_method(cx: &mut DeclareContext<'_>, m: &str) -> MethodPorts {
    let name = |port: &str| format!("{port}_{m}");
    MethodPorts {
        hand: cx.input(&name("hand"), 12, "hand frame (x, y, z m, R)"),
        intended_hand: cx.input(&name("intended_hand"), 12, "intended hand frame"),
        q: cx.input(&name("q"), 7, "the arm's true joint angles, rad"),
        intended_q: cx.input(&name("intended_q"), 7, "intended joint angles, rad"),
        features: cx.input(&name("features"), 16, "eq. 1's features, fraction of MVC"),
        driver: cx.input(&name("driver"), 4, "the driver's safety counts"),
        monitor: cx.input(&name("monitor"), 4, "the safety monitor's counts"),
        at_stopper: cx.bool_input(&name("at_stopper"), 7, "robot joints on a stopper"),
    }
}

impl ComponentKind for ExoComparison {
    type Params = ExoComparisonParams;
    type Ports = ExoComparisonPorts;
    const KIND: &'static str = "sink.exo_comparison";
    const DOC: &'static str = "Compares two runs of the exoskeleton task (conventional vs proposed): \
        hand path and its difference, joint-level intention error, EMG effort, safety; prints the table.";

    fn declare(
        p: &ExoComparisonParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ExoComparisonPorts, BuildError> {
        check(p, cx)?;
        let methods = [declare_method(cx, "a"), declare_method(cx, "b")];
        let columns: Vec<String> = ["a", "b"]
            .iter()
            .flat_map(|m| METHOD_COLUMNS.iter().map(move |c| format!("{m}_{c}")))
            .chain(PAIR_COLUMNS.iter().map(|c| c.to_string()))
            .collect();
        let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
        let scores = cx.named_output("scores", &columns, "the running scores");
        Ok(ExoComparisonPorts { methods, scores })
    }

    fn build(
        p: &ExoComparisonParams,
        ports: ExoComparisonPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(ExoComparison {
            ports,
            methods: [MethodTally::default(); 2],
            pair: PairTally::default(),
            report: Report {
                path: p.table_path.as_ref().map(|t| env.resolve(t)),
                print: p.print,
            },
            title: p.title.clone(),
            labels: p.labels.clone(),
            named_joints: p.named_joints.clone(),
            from_s: p.from_s,
            last_s: p.from_s,
        })
    }
}

impl ExoComparison {
    /// The scores so far, method a then b.
    pub fn tallies(&self) -> &[MethodTally; 2] {
        &self.methods
    }
}

fn has_all(ctx: &StepContext<'_>, m: &MethodPorts) -> bool {
    let inputs = [
        m.hand,
        m.intended_hand,
        m.q,
        m.intended_q,
        m.features,
        m.driver,
        m.monitor,
    ];
    inputs.iter().all(|&i| ctx.stamp(i).is_some()) && ctx.stamp(m.at_stopper).is_some()
}

fn sample<'a>(ctx: &'a StepContext<'_>, m: &MethodPorts) -> MethodSample<'a> {
    let (d, c) = (ctx.read(m.driver), ctx.read(m.monitor));
    MethodSample {
        hand: ctx.read(m.hand),
        intended_hand: ctx.read(m.intended_hand),
        q: ctx.read(m.q),
        intended_q: ctx.read(m.intended_q),
        features: ctx.read(m.features),
        counts: [d[0], d[1], d[2], d[3], c[0], c[1], c[2], c[3]],
        at_stopper: (0..7).any(|j| ctx.read_bool(m.at_stopper, j)),
    }
}

impl Component for ExoComparison {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let [a, b] = self.ports.methods;
        let now_s = ctx.now().as_secs_f64();
        if now_s < self.from_s || !(has_all(ctx, &a) && has_all(ctx, &b)) {
            ctx.skip(self.ports.scores);
            return Ok(());
        }
        self.methods[0].add(&sample(ctx, &a));
        self.methods[1].add(&sample(ctx, &b));
        self.pair
            .add(point_distance(ctx.read(a.hand), ctx.read(b.hand)));
        self.last_s = now_s + ctx.dt();
        let out = ctx.output(self.ports.scores);
        out[..13].copy_from_slice(&self.methods[0].scores());
        out[13..26].copy_from_slice(&self.methods[1].scores());
        out[26] = self.pair.rms();
        out[27] = self.pair.max;
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        let text = format_table(
            &TableText {
                title: &self.title,
                labels: &self.labels,
                named_joints: &self.named_joints,
                from_s: self.from_s,
                to_s: self.last_s,
            },
            &self.methods,
            &self.pair,
        );
        let rows: Rows<()> = Rows::with_capacity(0);
        Ok(self.report.finish(&rows, &text)?)
    }
}

#[cfg(test)]
mod tests;
