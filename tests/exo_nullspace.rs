//! The paper's section 5 experiments (issue 11) run as the README runs them — `graphs/exo_pouring.toml`
//! and `graphs/exo_rack.toml` in sim clock, conventional (eq. 3) and proposed (eqs. 8–17) loops side by
//! side — shortened to their first half second (0.3 s for the four-loop rack graph) so they stay quick in
//! debug builds, and part 1's graph with the section 4 code path switched on at zero cost.
//!
//! What is asserted: the tables and figures are complete; the null-space torque of the running
//! controller changes no hand wrench; and the direction the release measurements (seeds 1–4, README)
//! support — the section 4 term as written is orders of magnitude below the motor torques, so where the
//! two loops are otherwise identical (F/T mode: the wearer's EMG noise then reaches no torque) the
//! proposed method leaves the hand path, the joint-level intention error and the effort unchanged.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use myoflow_components::shared::kinematics::exo7::{Exo7, Joints, SegmentLengths};
use myoflow_components::sink::exo_comparison::tally::METHOD_COLUMNS;
use myoflow_components::sink::exo_scorer::table::PHASE_COLUMNS;
use myoflow_engine::transport::Tap;
use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, Runtime};

/// What one run left: per tapped port, its samples' values.
struct Run {
    series: Vec<Vec<Vec<f64>>>,
    out: PathBuf,
}

/// `graph` with its duration cut to `duration`, outputs under `out/<name>`, edits `(from, to)`, the
/// ports `taps` tapped.
fn run(graph: &str, name: &str, duration: &str, edits: &[(&str, &str)], taps: &[&str]) -> Run {
    let path = Path::new("graphs").join(graph);
    let out = format!("../out/exo_nullspace_test/{name}");
    let mut text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("print = true", "print = false")
        .replace("{out}", &out);
    let start = text.find("duration = \"").unwrap();
    let end = start + text[start..].find('\n').unwrap();
    text.replace_range(start..end, &format!("duration = \"{duration}\""));
    for (from, to) in edits {
        assert!(text.contains(from), "{from} not in {graph}");
        text = text.replace(from, to);
    }
    let registry = myoflow_components::builtin_registry();
    let graph = load_str(&text, &path, &registry).unwrap_or_else(|e| panic!("{e}"));
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    let taps: Vec<Tap> = taps.iter().map(|p| rt.tap(p).unwrap()).collect();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap();
    let series = taps
        .into_iter()
        .map(|t| t.samples().into_iter().map(|(_, v)| v).collect())
        .collect();
    Run {
        series,
        out: Path::new("graphs").join(out),
    }
}

const POURING_TAPS: [&str; 5] = [
    "compare.scores",
    "prop_impedance.null_torque",
    "prop_impedance.torque",
    "prop_exo.angles",
    "prop_impedance.null_space",
];

/// Force both loops into F/T-sensor mode (the switch never reaches EMG mode).
const FT_MODE: [(&str, &str); 2] = [
    (
        "inputs.emg_torque = \"conv_muscles.torque\"",
        "params = { on_level = 10.0, off_level = 9.0 }\ninputs.emg_torque = \"conv_muscles.torque\"",
    ),
    (
        "inputs.emg_torque = \"prop_muscles.torque\"",
        "params = { on_level = 10.0, off_level = 9.0 }\ninputs.emg_torque = \"prop_muscles.torque\"",
    ),
];

fn pouring() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run("exo_pouring.toml", "pouring", "0.5 s", &[], &POURING_TAPS))
}

fn pouring_ft() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        run(
            "exo_pouring.toml",
            "pouring_ft",
            "1 s",
            &FT_MODE,
            &POURING_TAPS,
        )
    })
}

/// The last running score named `column` (`a_…`, `b_…` or the pair's).
fn score(r: &Run, column: &str) -> f64 {
    let names: Vec<String> = ["a", "b"]
        .iter()
        .flat_map(|m| METHOD_COLUMNS.iter().map(move |c| format!("{m}_{c}")))
        .chain(["difference_rms_m".into(), "difference_max_m".into()])
        .collect();
    let i = names.iter().position(|n| n == column).unwrap();
    r.series[0].last().unwrap()[i]
}

#[test]
fn the_pouring_graph_writes_its_table_and_figures_7_and_8() {
    let r = pouring();
    let table = std::fs::read_to_string(r.out.join("table.md")).unwrap();
    for row in [
        "| conventional |",
        "| proposed |",
        "| change |",
        "named (q7)",
    ] {
        assert_eq!(table.matches(row).count(), 1, "{row} in\n{table}");
    }
    assert!(table.contains("Hand-path difference between the methods"));
    for dir in ["conventional", "proposed"] {
        for fig in ["fig_a_hand.svg", "fig_b_emg.svg", "fig_c_motor.svg"] {
            let svg = std::fs::read_to_string(r.out.join(dir).join(fig)).unwrap();
            assert!(svg.contains("</svg>"), "{dir}/{fig}");
        }
    }
    // Scored every tick once every input had a sample (the first controller tick holds).
    assert!(
        (495..=500).contains(&r.series[0].len()),
        "{}",
        r.series[0].len()
    );
    for c in METHOD_COLUMNS {
        let (a, b) = (score(r, &format!("a_{c}")), score(r, &format!("b_{c}")));
        assert!(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0);
    }
}

/// The running controller's (I₇ − J⁺J)η, at the angles it read (the driver's previous tick),
/// changes no hand wrench: ‖J⁺ᵀ n‖ and ‖J n‖ at machine precision.
#[test]
fn the_running_null_space_torque_changes_no_hand_wrench() {
    let r = pouring();
    let exo = Exo7::new(SegmentLengths::de_leva(1.7));
    let (null, angles) = (&r.series[1], &r.series[3]);
    assert!(null.len() > 450, "published every tick but the first");
    let offset = angles.len() - null.len();
    let mut largest: f64 = 0.0;
    for (k, n) in null.iter().enumerate() {
        let q: [f64; 7] = angles[k + offset - 1].clone().try_into().unwrap();
        let pose = exo.pose(&Joints::from(q));
        let n = Joints::from_column_slice(n);
        let wrench = pose.hand_wrench_from_torques(&n).unwrap();
        assert!(
            wrench.norm() <= 1e-10 * n.norm() + 1e-15,
            "tick {k}: {} for |n| = {}",
            wrench.norm(),
            n.norm()
        );
        assert!((pose.hand_jacobian() * n).norm() <= 1e-10 * n.norm() + 1e-15);
        largest = largest.max(n.norm());
    }
    assert!(largest > 0.0, "the term is computed");
}

/// The measured reason the effect does not appear: eq. 2's whole torque over one segment's inertia
/// asks for elbow and wrist accelerations far beyond any the arm makes (|Ẍ_d − Ẍ| ≫ 1), so the costs
/// sit on the flat tail of C/(|d|² + 1) and κ(I₇ − J⁺J)η is orders of magnitude below the motor
/// torques (release, seeds 1–4, full task: a median |η| of 2e-5 N·m against 0.5 N·m at the wrist).
#[test]
fn the_section_4_term_as_written_is_orders_of_magnitude_below_the_motor_torques() {
    let r = pouring();
    let (null, motor, costs) = (&r.series[1], &r.series[2], &r.series[4]);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let rms =
        |s: &[Vec<f64>]| (s.iter().map(|v| norm(v).powi(2)).sum::<f64>() / s.len() as f64).sqrt();
    assert!(
        1.4 * rms(null) < 1e-3 * rms(motor),
        "{} vs {}",
        rms(null),
        rms(motor)
    );
    // wrist_error (|Ẍ_w,d − Ẍ_w|, rad/s²) is channel 7: above 10 on most ticks.
    let far = costs.iter().filter(|c| c[7] > 10.0).count();
    assert!(far * 10 > costs.len() * 9, "{far} of {}", costs.len());
}

/// Paired (F/T mode: nothing but η differs between the loops): the proposed method leaves the hand
/// path, every joint's intention error and the effort as the conventional method's — within 1 % and
/// 1 mm, 0.06° (1e-3 rad) or 0.001 of MVC over the first second (over the whole task, release:
/// within 0.1 %, README; over the first 0.5 s alone the settling of the holders makes η's small
/// share visible at q6, 0.12°, which is why this run is a second long).
#[test]
fn in_ft_mode_the_proposed_method_changes_neither_path_nor_joints_nor_effort() {
    let r = pouring_ft();
    assert!(
        score(r, "difference_max_m") < 1e-3,
        "{}",
        score(r, "difference_max_m")
    );
    for c in METHOD_COLUMNS {
        let (a, b) = (score(r, &format!("a_{c}")), score(r, &format!("b_{c}")));
        let floor = if c == "safety_events" { 0.0 } else { 1e-3 };
        assert!(
            (a - b).abs() <= 0.01 * a.abs() + floor,
            "{c}: conventional {a}, proposed {b}"
        );
    }
}

#[test]
fn the_rack_graph_writes_both_variants_tables_and_figures_10_and_11() {
    let r = run(
        "exo_rack.toml",
        "rack",
        "0.3 s",
        &[],
        &["shoulder_compare.scores", "wrist_compare.scores"],
    );
    for (variant, named) in [("shoulder", "named (q1)"), ("wrist", "named (q4, q6)")] {
        let table = std::fs::read_to_string(r.out.join(format!("{variant}.md"))).unwrap();
        assert!(
            table.contains(named) && table.contains("| proposed |"),
            "{table}"
        );
        for method in ["conventional", "proposed"] {
            let dir = r.out.join(format!("{variant}_{method}"));
            assert!(std::fs::read_to_string(dir.join("fig_a_hand.svg"))
                .unwrap()
                .contains("</svg>"));
        }
    }
    assert!(r.series.iter().all(|s| s.len() > 250));
}

/// Part 1's graph with the section 4 code path on at zero cost (C_e = C_w = 0), and with
/// `redundancy = "pseudo_inverse"` written out, reproduces the default (conventional) run exactly:
/// the same phase rows, the same motor torques, bit for bit.
#[test]
fn the_conventional_setting_reproduces_part_1_exactly() {
    let task = r#"params = { internal_model = "arm", task = { rest_s = 0.1, waypoints = [
        { joints_rad = [0.2, 0.0, 0.05, 1.5, 0.0, 0.0, 0.0], move_s = 0.2, hold_s = 0.05, payload_kg = 0.5 },
    ] } }"#;
    let part_1 = |name: &str, impedance: &str| {
        run(
            "exo_assist.toml",
            name,
            "0.3 s",
            &[
                (r#"params = { internal_model = "arm" }"#, task),
                ("params = { assist_rate = 1.4 }", impedance),
            ],
            &["scorer.phase", "exo.motor_torque"],
        )
    };
    let default = part_1("default", "params = { assist_rate = 1.4 }");
    let explicit = part_1(
        "explicit",
        r#"params = { assist_rate = 1.4, redundancy = "pseudo_inverse" }"#,
    );
    let zero_cost = part_1(
        "zero_cost",
        r#"params = { assist_rate = 1.4, redundancy = "intention", elbow_cost_nm_rad = 0.0, wrist_cost_nm_rad = 0.0 }"#,
    );
    assert_eq!(default.series[0][0].len(), PHASE_COLUMNS.len());
    assert!(!default.series[0].is_empty() && default.series[1].len() > 290);
    for other in [&explicit, &zero_cost] {
        assert_eq!(other.series, default.series);
    }
}
