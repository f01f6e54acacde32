use super::*;
use crate::shared::scratch::ScratchDir;
use myoflow_engine::{Harness, Rate};

fn params(extra: &str) -> ExoComparisonParams {
    toml::from_str(extra).unwrap()
}

/// Feeds `n` ticks: method a's hand 30 mm off along x and joint 7 off by `q7_a` rad, ch. 12 at 0.2;
/// method b on the intended path and angles, ch. 12 at 0.1; everything else at 0.05.
fn run(p: ExoComparisonParams, n: u64, q7_a: f64) -> Harness {
    let r = Rate::hz(1000).unwrap();
    let mut env = BuildEnv::standalone("compare", r, 0);
    env.base_dir = std::env::temp_dir();
    let mut h = Harness::with_env::<ExoComparison>(p, env).unwrap();
    let frame = |x: f64| {
        let mut f = [0.0; 12];
        (f[0], f[1]) = (0.3 + x, -0.2);
        f
    };
    let intended = [0.2, 0.1, 0.0, 1.2, 0.0, 0.0, 0.1];
    for k in 0..n {
        let t = r.tick_time(k);
        for (m, dx, q7, ch12, clamped) in [("a", 0.03, q7_a, 0.2, 3.0), ("b", 0.0, 0.0, 0.1, 0.0)] {
            let port = |name: &str| format!("{name}_{m}");
            let mut q = intended;
            q[6] += q7;
            let mut features = [0.05; 16];
            features[11] = ch12;
            h.feed(&port("hand"), t, &frame(dx)).unwrap();
            h.feed(&port("intended_hand"), t, &frame(0.0)).unwrap();
            h.feed(&port("q"), t, &q).unwrap();
            h.feed(&port("intended_q"), t, &intended).unwrap();
            h.feed(&port("features"), t, &features).unwrap();
            h.feed(&port("driver"), t, &[0.0, 0.0, clamped, 0.0])
                .unwrap();
            h.feed(&port("monitor"), t, &[1.0, 0.0, 0.0, 0.0]).unwrap();
            h.feed(&port("at_stopper"), t, &[0.0; 7]).unwrap();
        }
    }
    h.run_ticks(n).unwrap();
    h
}

#[test]
fn both_methods_are_scored_at_the_hand_the_joints_and_the_muscles() {
    let h = run(params(""), 20, 0.1);
    let last = |name: &str| *h.output_channel("scores", name).unwrap().last().unwrap();
    assert!((last("a_path_rms_m") - 0.03).abs() < 1e-12);
    assert_eq!(last("b_path_rms_m"), 0.0);
    assert!((last("a_q7_rms_rad") - 0.1).abs() < 1e-12);
    assert_eq!(last("a_q1_rms_rad"), 0.0);
    // The wrist's three joints together: √(0.1²/3).
    assert!((last("a_wrist_rms_rad") - (0.01f64 / 3.0).sqrt()).abs() < 1e-12);
    assert_eq!(last("a_elbow_rms_rad"), 0.0);
    assert!((last("a_mean_ch12") - 0.2).abs() < 1e-12 && (last("b_mean_ch12") - 0.1).abs() < 1e-12);
    assert!((last("b_mean_emg") - (15.0 * 0.05 + 0.1) / 16.0).abs() < 1e-12);
    assert_eq!(
        (last("a_safety_events"), last("b_safety_events")),
        (4.0, 1.0)
    );
    assert!((last("difference_rms_m") - 0.03).abs() < 1e-12);
    assert!((last("difference_max_m") - 0.03).abs() < 1e-12);
}

#[test]
fn the_table_has_a_row_per_method_the_change_and_the_difference() {
    let dir = ScratchDir::new("exo_comparison_table");
    let path = dir.path().join("table.md");
    let p = ExoComparisonParams {
        table_path: Some(path.clone()),
        title: "Pouring".into(),
        ..params("named_joints = [7]")
    };
    let mut h = run(p, 10, 0.1);
    h.finish().unwrap();
    let table = std::fs::read_to_string(&path).unwrap();
    assert!(
        table.contains("Pouring: conventional vs proposed"),
        "{table}"
    );
    assert!(table.contains("| conventional | 30.0 |"), "{table}");
    assert!(table.contains("| proposed | 0.0 |"), "{table}");
    // q7: 0.1 rad = 5.73°, the named joint too; ch. 12 halves.
    assert!(
        table.contains("| 5.73 | 0.00 | 3.31 | 5.73 | 0.2000 |"),
        "{table}"
    );
    assert!(table.contains("| change | -100.0 % |"), "{table}");
    assert!(table.contains("-50.0 %"), "{table}");
    assert!(table.contains("Hand-path difference between the methods: RMS 30.0 mm, max 30.0 mm."));
}

#[test]
fn nothing_is_scored_before_from_s() {
    let h = run(params("from_s = 0.015"), 20, 0.1);
    assert_eq!(h.output("scores").unwrap().len(), 5);
}

#[test]
fn refused_params_are_named() {
    let r = Rate::hz(1000).unwrap();
    for (text, key) in [
        ("named_joints = [0]", "named_joints"),
        ("named_joints = [8]", "named_joints"),
        ("named_joints = []", "named_joints"),
        ("from_s = -1.0", "from_s"),
        ("from_s = nan", "from_s"),
        ("labels = [\"\", \"b\"]", "labels[0]"),
    ] {
        let e = Harness::from_toml::<ExoComparison>(text, r)
            .err()
            .unwrap_or_else(|| panic!("{text} accepted"));
        assert!(e.to_string().contains(key), "{text}: {e}");
    }
}
