//! The EMG teleoperation experiment beyond the paper (issue 19): `graphs/emg_teleop_beyond.toml` — the
//! tracker filtered (`estimator.tracker_kalman`), the reach line from the known targets
//! (`corrector.target_prior`), and a reach to a target outside that set — against the paper's graph.
//!
//! Both graphs run shortened to one speed (the medium 1.1 s reaches) so that the debug suite stays
//! fast: T1–T5, then the unknown T6, 32 s of session.

use std::path::Path;
use std::sync::OnceLock;

use myoflow_components::sink::reach_scorer;
use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, Runtime, Time};

/// One speed instead of three: the listed trials are 1–5 (T1–T5), the unknown target's is 6.
const ONE_SPEED: &str = "protocol = { reach_durations_s = [1.1], mvc_block = false";
const DURATION: &str = "duration = \"32 s\"";

type Samples = Vec<(Time, Vec<f64>)>;

/// What a run of a graph published on the tapped outputs, by tap.
struct Run {
    taps: Vec<Samples>,
}

/// Runs the graph at `path`, shortened, and returns the samples of `taps`.
fn run_graph(path: &str, taps: &[&str]) -> Run {
    let path = Path::new(path);
    let text = std::fs::read_to_string(path).expect("the graph exists");
    let text = text
        .replace("print = true", "print = false")
        .replace("protocol = { mvc_block = false", ONE_SPEED)
        .replace("duration = \"77 s\"", DURATION)
        .replace("duration = \"92 s\"", DURATION)
        .replace("{out}", "../out/emg_teleop_beyond_test");
    assert!(text.contains(ONE_SPEED) && text.contains(DURATION));
    let registry = myoflow_components::builtin_registry();
    let graph = load_str(&text, path, &registry).unwrap_or_else(|e| panic!("{e}"));
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    let tapped: Vec<_> = taps.iter().map(|t| rt.tap(t).unwrap()).collect();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap();
    Run {
        taps: tapped.into_iter().map(|t| t.samples()).collect(),
    }
}

const BEYOND_TAPS: [&str; 6] = [
    "scorer.trial",
    "unknown_scorer.trial",
    "content.rms_m",
    "prior.target",
    "prior.line",
    "subject.protocol",
];

fn beyond() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run_graph("graphs/emg_teleop_beyond.toml", &BEYOND_TAPS))
}

fn paper() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run_graph("graphs/emg_teleop.toml", &["scorer.trial"]))
}

fn tap(run: &'static Run, name: &str) -> &'static Samples {
    let i = BEYOND_TAPS.iter().position(|t| *t == name);
    &run.taps[i.unwrap_or_else(|| panic!("`{name}` is not tapped"))]
}

/// Column `name` of a reach scorer's row.
fn col(row: &[f64], name: &str) -> f64 {
    let i = reach_scorer::TRIAL_COLUMNS.iter().position(|c| *c == name);
    row[i.unwrap_or_else(|| panic!("no column `{name}`"))]
}

/// Runs of equal (phase, chosen target, line flag) in `ticks`, with their lengths: a readable summary.
fn runs(ticks: &[(f64, f64, f64)]) -> Vec<(f64, f64, f64, usize)> {
    let mut out: Vec<(f64, f64, f64, usize)> = Vec::new();
    for &(p, c, l) in ticks {
        match out.last_mut() {
            Some(r) if (r.0, r.1, r.2) == (p, c, l) => r.3 += 1,
            _ => out.push((p, c, l, 1)),
        }
    }
    out
}

/// The prior's `target` and `line` flag at each tick of trial `trial`, with the protocol phase.
fn prior_during(trial: f64) -> Vec<(f64, f64, f64)> {
    let (protocol, target, line) = (
        tap(beyond(), "subject.protocol"),
        tap(beyond(), "prior.target"),
        tap(beyond(), "prior.line"),
    );
    // All three are published at every 1 kHz tick once the prior has its inputs; align by time.
    let first = protocol
        .iter()
        .position(|(t, _)| *t == target[0].0)
        .unwrap();
    assert_eq!(target.len(), line.len());
    assert_eq!(protocol.len() - first, target.len());
    protocol[first..]
        .iter()
        .zip(target)
        .zip(line)
        .inspect(|(((tp, _), (tc, _)), (tl, _))| {
            assert!(tp == tc && tc == tl, "{tp:?} {tc:?} {tl:?}")
        })
        .filter(|(((_, p), _), _)| p[0] == trial)
        .map(|(((_, p), (_, c)), (_, l))| (p[3], c[0], l[1]))
        .collect()
}

#[test]
fn the_listed_trials_are_those_of_the_papers_graph() {
    // The unknown target's trials come after the paper's, so T1–T5 are the same samples: the ARMAX
    // estimate alone and the grasp detection score exactly as in graphs/emg_teleop.toml.
    let (b, p) = (tap(beyond(), "scorer.trial"), &paper().taps[0]);
    assert_eq!(b.len(), 5);
    assert_eq!(p.len(), 5);
    for ((_, b), (_, p)) in b.iter().zip(p) {
        for c in [
            "trial",
            "target",
            "rms_armax_m",
            "final_armax_m",
            "grasp_delay_s",
        ] {
            assert_eq!(col(b, c), col(p, c), "{c} of trial {}", col(p, "trial"));
        }
    }
}

#[test]
fn the_prior_gives_four_of_the_five_listed_reaches_their_line_and_t4_a_wrong_one() {
    // What the prior does on this run (seed 1, medium speed), from each reach on: the direction of
    // the ARMAX hand estimate decides late (T1 and T4 are 16° apart from the start, the estimate is
    // ~20 mm off). T2 and T5 get their line during the reach, T1 18 ms and T3 0.63 s into the hold;
    // T4's reach gets T2's line (the estimate's direction error) until the return.
    for target in 1..=5 {
        let ticks: Vec<_> = prior_during(target as f64)
            .into_iter()
            .filter(|(phase, _, _)| *phase >= 1.0)
            .collect();
        let summary = runs(&ticks);
        let until_return = |t: f64| {
            ticks
                .iter()
                .filter(|(phase, _, _)| *phase <= 2.0)
                .any(|(_, c, l)| *c == t && *l == 1.0)
        };
        if target == 4 {
            assert!(until_return(2.0) && !until_return(4.0), "T4: {summary:?}");
        } else {
            assert!(until_return(target as f64), "T{target}: {summary:?}");
            assert!(
                ticks
                    .iter()
                    .all(|(_, c, _)| *c == 0.0 || *c == target as f64),
                "T{target}: {summary:?}"
            );
        }
    }
}

#[test]
fn on_the_unknown_target_the_prior_holds_back_and_the_paper_s_law_runs() {
    // From its reach on (at its rest the law still holds T5's line of the trial before, until the
    // tracker says the arm is at rest).
    let ticks: Vec<_> = prior_during(6.0)
        .into_iter()
        .filter(|(phase, _, _)| *phase >= 1.0)
        .collect();
    assert!(
        ticks.len() > 3000,
        "the T6 trial ran: {} ticks",
        ticks.len()
    );
    assert!(
        ticks.iter().all(|(_, c, l)| *c == 0.0 && *l == 0.0),
        "{:?}",
        runs(&ticks)
    );
    let unknown = tap(beyond(), "unknown_scorer.trial");
    assert_eq!(unknown.len(), 1);
    assert_eq!(col(&unknown[0].1, "target"), 6.0);
}

#[test]
fn the_filter_removes_most_of_the_content_the_tracker_adds() {
    // content.rms_m: true_hand, armax_alone, armax_filtered_shoulder, armax_true_shoulder, …
    let rms = &tap(beyond(), "content.rms_m").last().unwrap().1;
    let (truth, raw, filtered, perfect) = (rms[0], rms[1], rms[2], rms[3]);
    assert!(truth < 0.1e-3, "{rms:?}");
    // The tracker's share (in quadrature over the ARMAX elbow's own) falls by more than half.
    let share = |v: f64| (v * v - perfect * perfect).max(0.0).sqrt();
    assert!(share(filtered) < 0.5 * share(raw), "{rms:?}");
}

#[test]
fn with_the_true_line_the_filtered_shoulder_lowers_the_ceiling() {
    // The true-line column of both graphs: the same correction, the shoulder filtered or raw.
    let (b, p) = (tap(beyond(), "scorer.trial"), &paper().taps[0]);
    let mean = |rows: &Samples| {
        rows.iter()
            .map(|(_, r)| col(r, "rms_true_line_m"))
            .sum::<f64>()
            / rows.len() as f64
    };
    assert!(mean(b) < mean(p), "{} vs {}", mean(b), mean(p));
}
