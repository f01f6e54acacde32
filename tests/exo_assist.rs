//! The power-assist experiment (issue 10, item 10) run as the README runs it — `graphs/exo_assist.toml`
//! in sim clock — with the task shortened to one lift and one move with the 0.5 kg bottle (0.5 s), and
//! the assist off (κ = 0) and on (κ = 1.4). The assertions are on the table's structure and on what
//! must hold whatever the tuning: every phase scored once and in order, nothing non-finite, the
//! safety events adding up to the driver's and the monitor's own counts, the figures' data complete,
//! and with the assist off the motors carrying the robot's weight and nothing else. Not on the size
//! of the assist's effect (the README reports it from the full graph).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use myoflow_components::shared::kinematics::exo7::robot::{robot_bodies, ARMATURE_KGM2};
use myoflow_components::shared::kinematics::exo7::{Exo7, Joints, SegmentLengths};
use myoflow_components::sink::exo_scorer::table::PHASE_COLUMNS;
use myoflow_engine::transport::Tap;
use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, Runtime};
use nalgebra::Vector3;

/// A start, one lift with the bottle and one move with it: phases 0 (rest), 1, 2 (to and at
/// waypoint 1), 3, 4 (to and at waypoint 2).
const TASK: &str = r#"params = { internal_model = "arm", task = { rest_s = 0.1, waypoints = [
    { joints_rad = [0.2, 0.0, 0.05, 1.5, 0.0, 0.0, 0.0], move_s = 0.2, hold_s = 0.05, payload_kg = 0.5 },
    { joints_rad = [0.3, 0.05, 0.05, 1.45, 0.0, 0.0, 0.0], move_s = 0.1, hold_s = 0.05, payload_kg = 0.5 },
] } }"#;
const DURATION_S: f64 = 0.5;

/// What one run left: the scorer's phase rows and the series the checks need, per tick.
struct Run {
    rows: Vec<Vec<f64>>,
    driver_safety: Vec<f64>,
    monitor_counts: Vec<f64>,
    angles: Vec<Vec<f64>>,
    /// The impedance controller's torques and those the motors applied (after the monitor).
    command: Vec<Vec<f64>>,
    motor: Vec<Vec<f64>>,
    out: PathBuf,
}

impl Run {
    fn column(&self, name: &str) -> Vec<f64> {
        let i = PHASE_COLUMNS.iter().position(|c| *c == name).unwrap();
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// The shipped graph with the short task, `assist_rate` κ, `gravity` the impedance controller's
/// compensation, its files under `out/exo_assist_test/<name>`.
fn run(name: &str, kappa: f64, gravity: &str) -> Run {
    let path = Path::new("graphs/exo_assist.toml");
    let out = format!("../out/exo_assist_test/{name}");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("print = true", "print = false")
        .replace("{out}", &out)
        .replace(r#"params = { internal_model = "arm" }"#, TASK)
        .replace(
            "duration = \"9.5 s\"",
            &format!("duration = \"{DURATION_S} s\""),
        )
        .replace(
            "params = { assist_rate = 1.4 }",
            &format!(
                "params = {{ assist_rate = {kappa:?}, gravity_compensation = \"{gravity}\" }}"
            ),
        );
    let registry = myoflow_components::builtin_registry();
    let graph = load_str(&text, path, &registry).unwrap_or_else(|e| panic!("{e}"));
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    let tap = |rt: &mut Runtime, port: &str| rt.tap(port).unwrap();
    let taps: Vec<Tap> = [
        "scorer.phase",
        "exo.safety",
        "monitor.counts",
        "exo.angles",
        "impedance.torque",
        "exo.motor_torque",
    ]
    .iter()
    .map(|p| tap(&mut rt, p))
    .collect();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap();
    let mut series = taps
        .into_iter()
        .map(|t| t.samples().into_iter().map(|(_, v)| v).collect::<Vec<_>>());
    let mut next = || series.next().unwrap();
    let (rows, safety, counts, angles) = (next(), next(), next(), next());
    let (command, motor) = (next(), next());
    Run {
        rows,
        driver_safety: safety.last().unwrap().clone(),
        monitor_counts: counts.last().unwrap().clone(),
        angles,
        command,
        motor,
        out: Path::new("graphs").join(out),
    }
}

fn off() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run("off", 0.0, "robot"))
}

fn on() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run("on", 1.4, "robot"))
}

#[test]
fn every_phase_is_scored_once_in_order_and_covers_the_run() {
    for r in [off(), on()] {
        // The phase under way at the end is kept by the table at stop, not published.
        assert_eq!(
            r.column("phase"),
            [0.0, 1.0, 2.0, 3.0],
            "the last, 4, ends with the run"
        );
        assert_eq!(r.column("index"), [0.0, 1.0, 1.0, 2.0]);
        let (start, duration) = (r.column("start_s"), r.column("duration_s"));
        assert_eq!(start[0], 0.0);
        for k in 1..start.len() {
            assert!(
                (start[k] - (start[k - 1] + duration[k - 1])).abs() < 1e-9,
                "contiguous at {k}"
            );
        }
        let expected = [0.1, 0.2, 0.05, 0.1];
        for (d, e) in duration.iter().zip(expected) {
            assert!((d - e).abs() < 1.5e-3, "{duration:?}");
        }
        let table = std::fs::read_to_string(r.out.join("table.md")).unwrap();
        for name in [
            "| rest |",
            "| move to 1 |",
            "| hold at 1 |",
            "| move to 2 |",
            "| hold at 2 |",
        ] {
            assert_eq!(table.matches(name).count(), 1, "{name} once in\n{table}");
        }
    }
}

#[test]
fn nothing_is_non_finite_and_shares_and_distances_are_in_range() {
    for r in [off(), on()] {
        assert!(r.rows.iter().flatten().all(|v| v.is_finite()));
        assert!(r.column("non_finite_samples").iter().all(|n| *n == 0.0));
        for (emg, ft) in r
            .column("emg_mode_share")
            .iter()
            .zip(r.column("ft_mode_share"))
        {
            assert!(
                (0.0..=1.0).contains(emg) && (0.0..=1.0).contains(&ft) && emg + ft <= 1.0 + 1e-12
            );
        }
        for (rms, max) in r.column("rms_path_m").iter().zip(r.column("max_path_m")) {
            assert!(
                *rms >= 0.0 && rms <= &(max + 1e-12),
                "RMS {rms} above max {max}"
            );
        }
        for (all, ch12) in r.column("mean_emg").iter().zip(r.column("mean_ch12")) {
            assert!(
                *all > 0.0 && ch12 > 0.0,
                "the co-contraction keeps every muscle active"
            );
        }
    }
}

#[test]
fn the_safety_events_of_the_phases_add_up_to_the_running_counts() {
    for r in [off(), on()] {
        let table = std::fs::read_to_string(r.out.join("table.md")).unwrap();
        let sum = |name: &str| r.column(name).iter().sum::<f64>();
        let published = [
            ("driver_stale_ticks", r.driver_safety[0]),
            ("driver_refused", r.driver_safety[1]),
            ("driver_clamped", r.driver_safety[2]),
            ("estop_presses", r.driver_safety[3]),
            ("torque_limit_hits", r.monitor_counts[0]),
            ("velocity_limit_hits", r.monitor_counts[1]),
            ("non_finite_refused", r.monitor_counts[2]),
            ("monitor_stale_ticks", r.monitor_counts[3]),
        ];
        for (name, total) in published {
            // The published rows leave out the last phase: their sum is at most the run's count.
            assert!(sum(name) <= total, "{name}: {} > {total}", sum(name));
        }
        let total: f64 = published.iter().map(|(_, t)| t).sum();
        assert_eq!(
            total == 0.0,
            table.contains("No safety event in any phase."),
            "{table}"
        );
    }
}

#[test]
fn with_the_assist_off_the_motors_carry_the_robots_weight_and_nothing_else() {
    let r = off();
    let lengths = SegmentLengths::de_leva(1.7);
    let robot = Exo7::new(lengths).chain(
        &robot_bodies(&lengths),
        &ARMATURE_KGM2,
        Vector3::new(0.0, -9.81, 0.0),
    );
    // The controller sees the encoders of the driver's previous tick (a feedback link); its first
    // tick has none and holds.
    assert_eq!(r.command.len(), r.angles.len());
    for k in 1..r.command.len() {
        let q: [f64; 7] = r.angles[k - 1].clone().try_into().unwrap();
        let g = robot.gravity_torques(&robot.kinematics(&Joints::from(q)));
        for j in 0..7 {
            let c = r.command[k][j];
            assert!(
                (c - g[j]).abs() < 1e-9,
                "tick {k} joint {j}: {c} vs {}",
                g[j]
            );
        }
    }
    // The motors apply that command, or less where the monitor limited it: never more.
    for (m, c) in r.motor.iter().zip(&r.command) {
        for j in 0..7 {
            assert!(
                m[j].abs() <= c[j].abs() + 1e-9 || m[j].signum() != c[j].signum(),
                "{m:?} {c:?}"
            );
        }
    }
}

#[test]
fn the_figures_data_cover_the_run_every_10_ms() {
    for r in [off(), on()] {
        for (name, header) in [
            (
                "fig_a_hand.csv",
                "time_s,x_m,y_m,z_m,intended_x_m,intended_y_m,intended_z_m",
            ),
            ("fig_b_emg.csv", "time_s,ch1_rms_mvc,"),
            ("fig_c_motor.csv", "time_s,tau1_nm,"),
        ] {
            let csv = std::fs::read_to_string(r.out.join(name)).unwrap();
            assert!(csv.starts_with(header), "{name}");
            let rows = csv.lines().count() - 1;
            assert!(
                (49..=51).contains(&rows),
                "{name}: {rows} rows for 0.5 s at 10 ms"
            );
        }
        for name in ["fig_a_hand.svg", "fig_b_emg.svg", "fig_c_motor.svg"] {
            assert!(std::fs::read_to_string(r.out.join(name))
                .unwrap()
                .contains("</svg>"));
        }
    }
}
