use super::table::{hand_distance, Accumulator, PHASE_COLUMNS};
use super::*;
use crate::shared::scratch::ScratchDir;
use myoflow_engine::{Harness, Rate};

fn params(max_trials: usize) -> ExoScorerParams {
    ExoScorerParams {
        table_path: None,
        print: false,
        max_trials,
    }
}

/// One tick: (phase, hand offset along x m, features level, ch. 12 level, α, motor torque on joint 4,
/// driver clamped count, monitor velocity hits, on a stopper).
type Tick = (f64, f64, f64, f64, f64, f64, f64, f64, bool);

fn run(ticks: &[Tick]) -> Harness {
    run_with(ticks, None)
}

fn run_with(ticks: &[Tick], table_path: Option<std::path::PathBuf>) -> Harness {
    run_full(ticks, table_path, None)
}

/// As [`run_with`], with `emg_stale` fed tick by tick when given.
fn run_full(
    ticks: &[Tick],
    table_path: Option<std::path::PathBuf>,
    stale: Option<&[bool]>,
) -> Harness {
    let r = Rate::hz(1000).unwrap();
    let p = ExoScorerParams {
        table_path,
        ..params(8)
    };
    let mut env = BuildEnv::standalone("scorer", r, 0);
    env.base_dir = std::env::temp_dir();
    let mut h = Harness::with_env::<ExoScorer>(p, env).unwrap();
    let frame = |x: f64| {
        let mut f = [0.0; 12];
        f[0] = 0.3 + x;
        f[1] = -0.2;
        f
    };
    for (k, &(phase, dx, level, ch12, alpha, tau, clamped, hits, stopper)) in
        ticks.iter().enumerate()
    {
        let t = r.tick_time(k as u64);
        let mut features = [level; 16];
        features[11] = ch12;
        h.feed("phase", t, &[phase, ((phase + 1.0) / 2.0).floor()])
            .unwrap();
        h.feed("intended_hand", t, &frame(0.0)).unwrap();
        h.feed("hand", t, &frame(dx)).unwrap();
        h.feed("features", t, &features).unwrap();
        h.feed("emg_share", t, &[alpha]).unwrap();
        h.feed("motor_torque", t, &[0.0, 0.0, 0.0, tau, 0.0, 0.0, 0.0])
            .unwrap();
        h.feed("driver_safety", t, &[0.0, 0.0, clamped, 0.0])
            .unwrap();
        h.feed("monitor_counts", t, &[0.0, hits, 0.0, 0.0]).unwrap();
        let mut stop = [0.0; 7];
        stop[2] = if stopper { 1.0 } else { 0.0 };
        h.feed("at_stopper", t, &stop).unwrap();
        if let Some(stale) = stale {
            h.feed("emg_stale", t, &[f64::from(u8::from(stale[k]))])
                .unwrap();
        }
    }
    h.run_ticks(ticks.len() as u64).unwrap();
    h
}

#[test]
fn each_phase_scores_path_effort_mode_and_the_growth_of_the_safety_counts() {
    let h = run(&[
        (0.0, 0.0, 0.05, 0.05, 0.0, 0.0, 2.0, 0.0, false), // rest
        (0.0, 0.0, 0.05, 0.05, 0.0, 0.0, 2.0, 0.0, false),
        (1.0, 0.003, 0.1, 0.3, 0.0, 3.0, 2.0, 0.0, false), // move to 1
        (1.0, 0.004, 0.2, 0.5, 0.5, 4.0, 3.0, 1.0, true),
        (1.0, 0.0, 0.3, 0.1, 1.0, 0.0, 5.0, 1.0, false),
        (2.0, 0.1, 0.0, 0.0, 1.0, 0.0, 5.0, 1.0, false), // hold at 1: still under way at the end
    ]);
    let rows = h.output("phase").unwrap();
    assert_eq!(
        rows.len(),
        2,
        "rest and the move are published when they end"
    );
    let v = |row: usize, name: &str| h.output_channel("phase", name).unwrap()[row];
    assert_eq!(
        [v(0, "phase"), v(0, "start_s"), v(0, "duration_s")],
        [0.0, 0.0, 0.002]
    );
    assert_eq!([v(1, "phase"), v(1, "index")], [1.0, 1.0]);
    assert_eq!(v(1, "start_s"), 0.002);
    assert!((v(1, "duration_s") - 0.003).abs() < 1e-15);
    let rms = ((0.003f64.powi(2) + 0.004f64.powi(2)) / 3.0).sqrt();
    assert!((v(1, "rms_path_m") - rms).abs() < 1e-15);
    assert!((v(1, "max_path_m") - 0.004).abs() < 1e-15);
    // Mean over the 16 channels of (15 × level + ch. 12) / 16, then over the three ticks.
    let mean = |l: f64, c: f64| (15.0 * l + c) / 16.0;
    let emg = (mean(0.1, 0.3) + mean(0.2, 0.5) + mean(0.3, 0.1)) / 3.0;
    assert!((v(1, "mean_emg") - emg).abs() < 1e-15);
    assert!((v(1, "mean_ch12") - 0.3).abs() < 1e-15);
    assert_eq!(
        [v(1, "emg_mode_share"), v(1, "ft_mode_share")],
        [1.0 / 3.0, 1.0 / 3.0]
    );
    assert!((v(1, "rms_motor_nm") - (25.0f64 / 3.0).sqrt()).abs() < 1e-15);
    // The counts grew from (2, 0) at the move's first tick to (5, 1) at its last.
    assert_eq!(
        [v(1, "driver_clamped"), v(1, "velocity_limit_hits")],
        [3.0, 1.0]
    );
    assert_eq!(
        [v(1, "stopper_ticks"), v(1, "non_finite_samples")],
        [1.0, 0.0]
    );
    // The first phase counts from the start of the run: the 2 clamped commands before it are its.
    assert_eq!([v(0, "driver_clamped"), v(0, "stopper_ticks")], [2.0, 0.0]);
}

#[test]
fn the_phase_under_way_at_the_end_is_kept_and_the_table_names_every_phase() {
    let dir = ScratchDir::new("exo_scorer_table");
    let table = dir.path().join("table.md");
    let ticks: [Tick; 3] = [
        (0.0, 0.0, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, false),
        (1.0, 0.01, 0.1, 0.1, 0.0, 1.0, 0.0, 0.0, false),
        (2.0, 0.02, 0.1, 0.1, 0.0, 1.0, 0.0, 0.0, false),
    ];
    let mut h = run_with(&ticks, Some(table.clone()));
    assert_eq!(h.output("phase").unwrap().len(), 2);
    h.finish().unwrap();
    let text = std::fs::read_to_string(&table).unwrap();
    for name in [
        "| rest |",
        "| move to 1 |",
        "| hold at 1 |",
        "No safety event",
    ] {
        assert!(text.contains(name), "{name} missing from\n{text}");
    }
    assert!(
        text.contains("| hold at 1 | 0.00"),
        "the hold is 1 tick long:\n{text}"
    );
}

#[test]
fn a_non_finite_sample_is_counted_not_averaged() {
    let mut a = Accumulator::new(1.0, 1.0, 0.0, [0.0; 8]);
    a.add(0.01, &[0.2; 16], 1.0, &[1.0; 7], false);
    a.add(f64::NAN, &[0.2; 16], 1.0, &[1.0; 7], false);
    a.add(0.01, &[f64::INFINITY; 16], 1.0, &[1.0; 7], false);
    let row = a.finish(0.003, [0.0; 8]);
    assert_eq!(row.non_finite_samples, 2);
    assert_eq!(row.rms_path_m, 0.01);
    assert!((row.mean_emg - 0.2).abs() < 1e-15, "{}", row.mean_emg);
    assert_eq!(row.to_output().len(), PHASE_COLUMNS.len());
    assert!(row.to_output().iter().all(|v| v.is_finite()));
}

#[test]
fn the_hand_distance_is_between_the_hand_points() {
    let a = [1.0, 2.0, 3.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0];
    let b = [4.0, 6.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(hand_distance(&a, &b), 5.0);
}

#[test]
fn too_many_phases_to_keep_is_refused_at_max_trials() {
    let r = Rate::hz(1000).unwrap();
    let err = Harness::new::<ExoScorer>(params(crate::shared::report::MAX_TRIALS + 1), r)
        .err()
        .expect("refused");
    assert!(err.to_string().contains("max_trials"), "{err}");
}

#[test]
fn with_emg_stale_connected_the_table_says_when_the_emg_side_was_stale() {
    let dir = ScratchDir::new("exo_scorer_stale");
    let table = dir.path().join("table.md");
    let tick = |phase: f64| (phase, 0.0, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0, false);
    let ticks = [tick(0.0), tick(0.0), tick(1.0), tick(1.0), tick(1.0)];
    let stale = [true, false, false, true, true];
    let mut h = run_full(&ticks, Some(table.clone()), Some(&stale));
    h.finish().unwrap();
    let text = std::fs::read_to_string(&table).unwrap();
    assert!(
        text.contains("stale on 3 ticks (rest 1, move to 1 2)") && text.contains("force mode"),
        "{text}"
    );
    // Unconnected, the table is part 1's, without the paragraph.
    let mut h = run_full(&ticks, Some(table.clone()), None);
    h.finish().unwrap();
    assert!(!std::fs::read_to_string(&table)
        .unwrap()
        .contains("EMG side"));
}
