use super::*;
use crate::shared::report::MAX_TRIALS;
use myoflow_engine::{Harness, Rate};

fn params() -> RobotScorerParams {
    RobotScorerParams {
        table_path: None,
        print: false,
        max_trials: 4,
        only_targets: Vec::new(),
    }
}

/// One tick per row: (protocol, flange offset from the target along x, reachable, holding, clamped
/// count, refused count).
type Tick = ([f64; 4], f64, bool, bool, f64, f64);

fn run(ticks: &[Tick]) -> Harness {
    let mut h = Harness::new::<RobotScorer>(params(), Rate::hz(400).unwrap()).unwrap();
    let r = Rate::hz(400).unwrap();
    let b = |v: bool| [if v { 1.0 } else { 0.0 }];
    for (k, (prot, dx, reachable, holding, clamped, rejected)) in ticks.iter().enumerate() {
        let t = r.tick_time(k as u64);
        h.feed("protocol", t, prot).unwrap();
        h.feed("target", t, &[0.6, -0.1, 0.3]).unwrap();
        h.feed("hand", t, &[0.6 + dx, -0.1, 0.4]).unwrap();
        h.feed("reachable", t, &b(*reachable)).unwrap();
        h.feed("holding", t, &b(*holding)).unwrap();
        h.feed("clamped", t, &[*clamped]).unwrap();
        h.feed("rejected", t, &[*rejected]).unwrap();
    }
    h.run_ticks(ticks.len() as u64).unwrap();
    h
}

#[test]
fn a_trial_scores_the_reach_and_the_hold_and_the_counters_growth() {
    let p = |trial: f64, phase: f64| [trial, 4.0, 2.0, phase];
    let h = run(&[
        (p(0.0, 0.0), 0.5, true, false, 3.0, 1.0), // before the trial: not scored
        (p(1.0, 0.0), 0.5, true, false, 3.0, 1.0), // rest: not scored
        (p(1.0, 1.0), 0.003, false, false, 3.0, 1.0),
        (p(1.0, 1.0), 0.004, true, true, 5.0, 1.0),
        (p(1.0, 2.0), 0.0, true, false, 5.0, 2.0),
        (p(1.0, 3.0), 0.9, true, false, 5.0, 2.0), // return: not scored
        (p(2.0, 0.0), 0.0, true, false, 5.0, 2.0),
    ]);
    assert_eq!(h.output("trial").unwrap().len(), 1);
    let v = |name: &str| {
        let column = h.output_channel("trial", name).unwrap();
        assert_eq!(column.len(), 1, "{name}: one trial published");
        column[0]
    };
    let rms = ((0.003f64.powi(2) + 0.004f64.powi(2)) / 3.0).sqrt();
    assert_eq!([v("trial"), v("target"), v("speed")], [1.0, 4.0, 2.0]);
    assert!(
        (v("rms_tracking_m") - rms).abs() < 1e-15,
        "{}",
        v("rms_tracking_m")
    );
    assert_eq!(
        [
            v("final_tracking_m"),
            v("unreachable_ticks"),
            v("holding_ticks"),
            v("clamped_commands"),
            v("rejected_commands"),
        ],
        [0.0, 1.0, 1.0, 2.0, 1.0]
    );
}

#[test]
fn the_trial_columns_name_the_row_fields_in_order() {
    let row = RobotRow {
        trial: 1,
        target: 2,
        speed: 3,
        rms_tracking_m: 4.0,
        final_tracking_m: 5.0,
        unreachable_ticks: 6,
        holding_ticks: 7,
        clamped: 8.0,
        rejected: 9.0,
    };
    let named: Vec<(&str, f64)> = TRIAL_COLUMNS.into_iter().zip(row.to_output()).collect();
    assert_eq!(
        named,
        [
            ("trial", 1.0),
            ("target", 2.0),
            ("speed", 3.0),
            ("rms_tracking_m", 4.0),
            ("final_tracking_m", 5.0),
            ("unreachable_ticks", 6.0),
            ("holding_ticks", 7.0),
            ("clamped_commands", 8.0),
            ("rejected_commands", 9.0),
        ]
    );
}

#[test]
fn max_trials_above_the_cap_is_refused() {
    let err =
        Harness::from_toml::<RobotScorer>("max_trials = 100000000000", Rate::hz(400).unwrap())
            .err()
            .unwrap();
    assert_eq!(
        err.to_string(),
        "param `max_trials` must be at most 100000 (the trials are allocated when the graph is built), not 100000000000"
    );
    let at_cap = format!("max_trials = {MAX_TRIALS}");
    assert!(Harness::from_toml::<RobotScorer>(&at_cap, Rate::hz(400).unwrap()).is_ok());
}

#[test]
fn the_table_has_a_row_per_trial_and_a_summary() {
    let row = |target, speed, rms| RobotRow {
        trial: target,
        target,
        speed,
        rms_tracking_m: rms,
        final_tracking_m: 0.002,
        unreachable_ticks: 0,
        holding_ticks: 3,
        clamped: 0.0,
        rejected: 0.0,
    };
    let table = format_table(&[row(2, 1, 0.004), row(1, 1, 0.002)], 0);
    let lines: Vec<&str> = table.lines().filter(|l| l.starts_with("| T")).collect();
    assert_eq!(
        lines,
        [
            "| T1 | speed 1 | 2.0 | 2.0 | 0 | 3 | 0 | 0 |",
            "| T2 | speed 1 | 4.0 | 2.0 | 0 | 3 | 0 | 0 |"
        ]
    );
    assert!(table.contains("Mean RMS tracking over 2 trials 3.0 mm; at most 2.0 mm off at the end of a hold; 0 unreachable and 6 holding ticks; 0 commands clamped, 0 refused."), "{table}");
}

#[test]
fn holding_outside_any_trial_is_reported_for_the_whole_run() {
    let row = RobotRow {
        trial: 1,
        target: 1,
        speed: 1,
        ..RobotRow::default()
    };
    let table = format_table(&[row], 40);
    assert!(
        table.ends_with(
            "The driver held (stale or refused commands) on 40 ticks of the whole run.\n"
        ),
        "{table}"
    );
    assert!(!format_table(&[row], 0).contains("whole run"));
}
