//! The power-assist experiment split over its two hosts (`graphs/exo_assist_two_host.toml`: EMG
//! acquisition and eq. 2 on one; the switch, impedance control, safety monitor, exoskeleton and the
//! wearer's body on the other) over zenoh on 127.0.0.1: in simulated time it measures exactly what the
//! one-process graph measures; when the acquisition host dies mid-run the robot host drops to
//! force/torque-sensor control, keeps its limits, finishes, and its table says so.

mod zenoh_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use zenoh_support::*;

/// One lift with the bottle (as tests/exo_assist.rs): phases rest, move to 1, hold at 1.
const TASK: &str = r#"params = { internal_model = "arm", task = { rest_s = 0.1, waypoints = [
    { joints_rad = [0.2, 0.0, 0.05, 1.5, 0.0, 0.0, 0.0], move_s = 0.2, hold_s = 0.1, payload_kg = 0.5 },
] } }"#;

/// `graph` with the short task, `duration`, its model path absolute, outputs in `out` and the
/// acquisition host's port replaced by `port`, written into `out`.
fn relocate(graph: &str, out: &Path, port: u16, duration: &str) -> PathBuf {
    let graphs = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs");
    let text = std::fs::read_to_string(graphs.join(graph)).expect("the graph exists");
    let text = text
        .replace(
            "model = \"models/",
            &format!("model = \"{}/models/", graphs.display()),
        )
        .replace("{out}", &out.display().to_string())
        .replace("tcp/127.0.0.1:7448", &format!("tcp/127.0.0.1:{port}"))
        .replace(r#"params = { internal_model = "arm" }"#, TASK)
        .replace(
            "duration = \"9.5 s\"",
            &format!("duration = \"{duration}\""),
        );
    let path = out.join(graph);
    std::fs::write(&path, text).expect("write the graph");
    path
}

fn spawn_host(graph: &Path, host: &str, extra: &[&str]) -> Proc {
    let graph = graph.to_string_lossy().into_owned();
    let mut args = vec!["run", &graph, "--host", host, "--start-timeout", "30 s"];
    args.extend_from_slice(extra);
    Proc::spawn(&args)
}

#[test]
fn the_split_experiment_measures_what_the_one_process_experiment_measures() {
    let dir = test_dir("exo-assist");
    let (one, split) = (dir.join("one"), dir.join("split"));
    std::fs::create_dir_all(&one).unwrap();
    std::fs::create_dir_all(&split).unwrap();
    let single = relocate("exo_assist.toml", &one, 0, "0.4 s");
    let two_host = relocate("exo_assist_two_host.toml", &split, free_port(), "0.4 s");
    let mut p = Proc::spawn(&["run", &single.to_string_lossy()]);
    p.finish_ok(Duration::from_secs(120));
    let mut robot = spawn_host(&two_host, "robot", &[]);
    let mut acquisition = spawn_host(&two_host, "acquisition", &[]);
    let timeout = Duration::from_secs(180);
    acquisition.finish_ok(timeout);
    robot.finish_ok(timeout);

    let one_table = std::fs::read_to_string(one.join("table.md")).unwrap();
    let split_table = std::fs::read_to_string(split.join("table.md")).unwrap();
    assert!(one_table.contains("| move to 1 |"), "{one_table}");
    // The same table, and one more paragraph: the EMG side was stale only on the first tick, before
    // the acquisition host's first sample.
    let (same, staleness) = split_table.split_at(one_table.len());
    assert_eq!(same, one_table);
    assert!(
        staleness.contains("stale on 1 tick (rest 1)"),
        "{staleness}"
    );
    for file in [
        "fig_a_hand.csv",
        "fig_b_emg.csv",
        "fig_c_motor.csv",
        "torques.csv",
    ] {
        let read = |d: &Path| std::fs::read(d.join(file)).unwrap();
        assert_eq!(read(&split), read(&one), "{file}");
    }
    let summary = robot.stdout_text();
    for link in [
        "muscles.torque → switch.emg_torque",
        "normalize.out → switch.features",
    ] {
        let row = link_row(&summary, link);
        assert_eq!(
            (row.gaps, row.dropped, row.malformed),
            (0, 0, 0),
            "{link}\n{summary}"
        );
    }
}

/// The number before " tick" in the table's staleness paragraph.
/// The ticks the robot's table says the EMG side was stale (0 when it says "never stale").
fn stale_ticks(table: &str) -> u64 {
    if table.contains("never stale") {
        return 0;
    }
    let (_, after) = table
        .split_once("stale on ")
        .unwrap_or_else(|| panic!("{table}"));
    after.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn when_the_acquisition_host_dies_the_robot_runs_on_the_force_sensors_and_says_so() {
    let dir = test_dir("exo-assist-lost");
    let graph = relocate("exo_assist_two_host.toml", &dir, free_port(), "3 s");
    let wall = [
        "--clock",
        "wall",
        "--max-overruns",
        "100",
        "--max-lateness",
        "1 h",
    ];
    let mut robot = spawn_host(&graph, "robot", &wall);
    let acquisition = spawn_host(&graph, "acquisition", &wall);
    assert!(
        robot
            .wait_stderr("host `acquisition` is present", Duration::from_secs(30))
            .is_some(),
        "{}",
        robot.stderr_text()
    );
    std::thread::sleep(Duration::from_millis(1200));
    acquisition.signal("KILL");
    let status = robot.finish(Duration::from_secs(120));
    assert_eq!(status.code(), Some(4), "{}", robot.stderr_text());
    assert!(robot.stderr_text().contains("host `acquisition` was lost"));
    let table = std::fs::read_to_string(dir.join("table.md")).expect("the robot's table");
    // Stale from the kill to the end: hundreds of ticks (how many depends on when the kill landed),
    // the controller in F/T mode for them, and nothing non-finite reached the motors.
    assert!(stale_ticks(&table) > 100, "{table}");
    assert!(table.contains("force mode"), "{table}");
    assert!(!table.contains("monitor non-finite refused"), "{table}");
    assert!(!table.contains("non-finite hand"), "{table}");
}

const WALL: [&str; 6] = [
    "--clock",
    "wall",
    "--max-overruns",
    "100",
    "--max-lateness",
    "1 h",
];

/// The acquisition host killed and restarted: the robot runs on the F/T sensors while the EMG side
/// is stale, and takes the EMG side back once the restarted host publishes again — it is stale for
/// less than the whole time since the loss.
#[test]
#[ignore = "needs a release build: in debug the acquisition host cannot run 16 channels at 2 kHz in real time, so the EMG side is stale from the start; run with `cargo test --release --test exo_assist_two_host -- --ignored`"]
fn when_the_acquisition_host_restarts_the_robot_takes_its_emg_back() {
    let dir = test_dir("exo-assist-restart-acquisition");
    let graph = relocate("exo_assist_two_host.toml", &dir, free_port(), "6 s");
    // The task's hold lasts the whole run, so every tick is scored.
    let text = std::fs::read_to_string(&graph).unwrap();
    std::fs::write(&graph, text.replace("hold_s = 0.1", "hold_s = 8.0")).unwrap();
    let mut robot = spawn_host(&graph, "robot", &WALL);
    let mut acquisition = spawn_host(&graph, "acquisition", &WALL);
    let present = robot.wait_stderr("host `acquisition` is present", Duration::from_secs(30));
    assert!(present.is_some(), "{}", robot.stderr_text());
    std::thread::sleep(Duration::from_millis(1200));
    acquisition.kill();
    let lost = robot.wait_stderr("host `acquisition` was lost", Duration::from_secs(30));
    assert!(lost.is_some(), "{}", robot.stderr_text());
    let mut again = spawn_host(&graph, "acquisition", &WALL);
    again.finish_ok(Duration::from_secs(120));
    assert_eq!(robot.finish(Duration::from_secs(120)).code(), Some(4));
    assert!(robot.stderr_text().contains("host `acquisition` is back"));

    let lost_at = graph_time_of(&robot.stderr_text(), "was lost");
    let joined_at = graph_time_of(&again.stderr_text(), "joins a run under way");
    let table = std::fs::read_to_string(dir.join("table.md")).expect("the robot's table");
    let stale = stale_ticks(&table) as f64;
    let since_loss = (6.0 - lost_at) * 1000.0;
    let after_rejoin = (6.0 - joined_at) * 1000.0;
    assert!(
        stale < since_loss - 0.5 * after_rejoin,
        "stale on {stale} of the {since_loss} ticks since the loss at {lost_at} s; rejoined at \
         {joined_at} s:\n{table}"
    );
    assert!(!table.contains("monitor non-finite refused"), "{table}");
}

/// The robot host (the wearer, the exoskeleton, the controller) killed and restarted: it joins the
/// run under way and runs to the end, its EMG side fed by the acquisition host that kept running,
/// with nothing non-finite reaching the motors.
#[test]
#[ignore = "needs a release build: in debug the acquisition host cannot run 16 channels at 2 kHz in real time, so the EMG side is stale from the start; run with `cargo test --release --test exo_assist_two_host -- --ignored`"]
fn when_the_robot_host_restarts_it_joins_the_run_and_assists_again() {
    let dir = test_dir("exo-assist-restart-robot");
    let graph = relocate("exo_assist_two_host.toml", &dir, free_port(), "5 s");
    let mut robot = spawn_host(&graph, "robot", &WALL);
    let mut acquisition = spawn_host(&graph, "acquisition", &WALL);
    let present = acquisition.wait_stderr("host `robot` is present", Duration::from_secs(30));
    assert!(present.is_some(), "{}", acquisition.stderr_text());
    std::thread::sleep(Duration::from_millis(1200));
    robot.kill();
    let lost = acquisition.wait_stderr("host `robot` was lost", Duration::from_secs(30));
    assert!(lost.is_some(), "{}", acquisition.stderr_text());
    let mut again = spawn_host(&graph, "robot", &WALL);
    again.finish_ok(Duration::from_secs(120));
    assert_eq!(acquisition.finish(Duration::from_secs(120)).code(), Some(4));
    assert!(acquisition.stderr_text().contains("host `robot` is back"));
    let joined_at = graph_time_of(&again.stderr_text(), "joins a run under way");
    let table = std::fs::read_to_string(dir.join("table.md")).expect("the restarted robot's table");
    let its_ticks = (5.0 - joined_at) * 1000.0;
    assert!(
        (stale_ticks(&table) as f64) < 0.5 * its_ticks,
        "the EMG side was stale for most of the restarted robot's {its_ticks} ticks:\n{table}"
    );
    assert!(!table.contains("monitor non-finite refused"), "{table}");
    assert!(!table.contains("non-finite hand"), "{table}");
}
