use super::*;
use crate::shared::report::MAX_TRIALS;
use crate::shared::scratch::ScratchDir;
use myoflow_engine::{Harness, Rate};

fn params() -> ReachScorerParams {
    ReachScorerParams {
        table_path: None,
        print: false,
        max_trials: 4,
        only_targets: Vec::new(),
    }
}

/// Feeds one tick per row: (protocol phase, ARMAX error along x, corrected error along x, grasp).
fn run(rows: &[(f64, [f64; 4], f64, f64, bool)]) -> Harness {
    let mut h = Harness::new::<ReachScorer>(params(), Rate::hz(100).unwrap()).unwrap();
    let r = Rate::hz(100).unwrap();
    for (k, (_, prot, ea, ec, g)) in rows.iter().enumerate() {
        let t = r.tick_time(k as u64);
        h.feed("protocol", t, prot).unwrap();
        h.feed("true_hand", t, &[0.5, 0.2]).unwrap();
        h.feed("armax_hand", t, &[0.5 + ea, 0.2]).unwrap();
        h.feed("corrected_hand", t, &[0.5 + ec, 0.2]).unwrap();
        h.feed("grasp", t, &[if *g { 1.0 } else { 0.0 }]).unwrap();
    }
    h.run_ticks(rows.len() as u64).unwrap();
    h
}

/// The one trial row `h` published: column `name` of it.
fn only_row(h: &Harness) -> impl Fn(&str) -> f64 + '_ {
    move |name: &str| {
        let column = h.output_channel("trial", name).unwrap();
        assert_eq!(column.len(), 1, "{name}: one trial published");
        column[0]
    }
}

#[test]
fn a_trial_is_scored_when_its_label_changes() {
    let p = |trial: f64, phase: f64| [trial, 2.0, 3.0, phase];
    let rows = [
        (0.0, p(1.0, 0.0), 0.5, 0.5, false),
        (0.0, p(1.0, 1.0), 0.03, 0.01, false),
        (0.0, p(1.0, 1.0), 0.04, 0.02, false),
        (0.0, p(1.0, 1.0), 0.00, 0.00, false),
        (0.0, p(1.0, 2.0), 0.5, 0.5, false),
        (0.0, p(1.0, 2.0), 0.5, 0.5, false),
        (0.0, p(1.0, 2.0), 0.5, 0.5, true),
        (0.0, p(1.0, 3.0), 0.5, 0.5, false),
        (0.0, p(0.0, 0.0), 0.5, 0.5, false),
    ];
    let h = run(&rows);
    assert_eq!(h.output("trial").unwrap().len(), 1);
    let v = only_row(&h);
    assert_eq!([v("trial"), v("target"), v("speed")], [1.0, 2.0, 3.0]);
    assert!((v("reach_s") - 0.03).abs() < 1e-12, "reach lasted 3 ticks");
    assert!((v("rms_armax_m") - ((0.03f64.powi(2) + 0.04f64.powi(2)) / 3.0).sqrt()).abs() < 1e-12);
    assert!(
        (v("rms_corrected_m") - ((0.01f64.powi(2) + 0.02f64.powi(2)) / 3.0).sqrt()).abs() < 1e-12
    );
    assert_eq!(
        (v("final_armax_m"), v("final_corrected_m")),
        (0.0, 0.0),
        "final error at the last reach tick"
    );
    assert!(
        (v("grasp_delay_s") - 0.02).abs() < 1e-9,
        "grasp 2 ticks after arrival: {}",
        v("grasp_delay_s")
    );
    assert_eq!(v("grasps_during_reach"), 0.0);
    assert_eq!(v("rms_true_line_m"), -1.0, "true_line_hand not connected");
}

#[test]
fn a_grasp_during_the_reach_is_counted_and_a_missing_one_reported() {
    let p = |phase: f64| [1.0, 1.0, 1.0, phase];
    let rows = [
        (0.0, p(1.0), 0.01, 0.01, true),
        (0.0, p(1.0), 0.01, 0.01, false),
        (0.0, p(2.0), 0.01, 0.01, false),
        (0.0, [0.0; 4], 0.0, 0.0, false),
    ];
    let h = run(&rows);
    let v = only_row(&h);
    assert_eq!(v("grasp_delay_s"), -1.0);
    assert_eq!(v("grasps_during_reach"), 1.0);
}

#[test]
fn the_trial_columns_name_the_row_fields_in_order() {
    let row = TrialRow {
        trial: 1,
        target: 2,
        speed: 3,
        reach_s: 4.0,
        rms_armax_m: 5.0,
        rms_corrected_m: 6.0,
        final_armax_m: 7.0,
        final_corrected_m: 8.0,
        grasp_after_s: Some(9.0),
        grasps_during_reach: 10,
        rms_true_line_m: Some(11.0),
    };
    let named: Vec<(&str, f64)> = TRIAL_COLUMNS.into_iter().zip(row.to_output()).collect();
    assert_eq!(
        named,
        [
            ("trial", 1.0),
            ("target", 2.0),
            ("speed", 3.0),
            ("reach_s", 4.0),
            ("rms_armax_m", 5.0),
            ("rms_corrected_m", 6.0),
            ("final_armax_m", 7.0),
            ("final_corrected_m", 8.0),
            ("grasp_delay_s", 9.0),
            ("grasps_during_reach", 10.0),
            ("rms_true_line_m", 11.0),
        ]
    );
}

#[test]
fn max_trials_above_the_cap_is_refused_before_anything_is_allocated() {
    for max_trials in [MAX_TRIALS + 1, 100_000_000_000, usize::MAX] {
        let p = ReachScorerParams {
            max_trials,
            ..params()
        };
        let err = Harness::new::<ReachScorer>(p, Rate::hz(100).unwrap())
            .err()
            .unwrap();
        assert_eq!(
            err.to_string(),
            format!(
                "param `max_trials` must be at most 100000 (the trials are allocated when the graph is built), not {max_trials}"
            )
        );
    }
    let at_cap = ReachScorerParams {
        max_trials: MAX_TRIALS,
        ..params()
    };
    assert!(Harness::new::<ReachScorer>(at_cap, Rate::hz(100).unwrap()).is_ok());
}

#[test]
fn a_table_path_that_is_a_directory_is_refused() {
    let dir = ScratchDir::new("reach_scorer_table_dir");
    let p = ReachScorerParams {
        table_path: Some(dir.path().to_path_buf()),
        ..params()
    };
    let err = Harness::new::<ReachScorer>(p, Rate::hz(100).unwrap())
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        err,
        format!(
            "param `table_path` `{}` is a directory; name a file in it",
            dir.path().display()
        )
    );
}
