//! The EMG teleoperation experiment split over its two hosts (`graphs/emg_teleop_two_host.toml`:
//! acquisition and estimation on one, inverse kinematics, PA-10 and gripper on the other) over zenoh on
//! 127.0.0.1, in simulated time: it measures exactly what the one-process graph measures (both tables,
//! and again with its subject replayed from the acquisition host's recording),
//! and every command the acquisition host sends reaches the robot host.

mod zenoh_support;

use std::path::Path;
use std::time::Duration;

use zenoh_support::*;

/// `graph` with its relative model and output paths made absolute (models from `graphs/`, outputs in
/// `out`) and the acquisition host's port replaced by `port`, written into `out`.
fn relocate(graph: &str, out: &Path, port: u16) -> std::path::PathBuf {
    let graphs = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs");
    let name = Path::new(graph).file_name().unwrap().to_owned();
    let text = std::fs::read_to_string(graphs.join(&name)).expect("the graph exists");
    let text = text
        .replace(
            "model = \"models/",
            &format!("model = \"{}/models/", graphs.display()),
        )
        .replace("{out}", &out.display().to_string())
        .replace("tcp/127.0.0.1:7447", &format!("tcp/127.0.0.1:{port}"));
    let path = out.join(&name);
    std::fs::write(&path, text).expect("write the graph");
    path
}

#[test]
fn the_split_experiment_measures_what_the_one_process_experiment_measures() {
    let dir = test_dir("emg-teleop");
    let (one, split) = (dir.join("one"), dir.join("split"));
    std::fs::create_dir_all(&one).unwrap();
    std::fs::create_dir_all(&split).unwrap();
    let single = relocate("emg_teleop.toml", &one, 0);
    let two_host = relocate("emg_teleop_two_host.toml", &split, free_port());
    let (single, two_host) = (
        single.to_string_lossy().into_owned(),
        two_host.to_string_lossy().into_owned(),
    );

    let mut p = Proc::spawn(&["run", &single]);
    p.finish_ok(Duration::from_secs(60));

    // Each host records what it runs, for the replay below.
    let recording = |host: &str| split.join(format!("{host}.mcap"));
    let run_split = |graph: &str, record: bool| {
        let host = |name: &str| {
            let rec = recording(name).to_string_lossy().into_owned();
            let mut args = vec!["run", graph, "--host", name, "--start-timeout", "30 s"];
            if record {
                args.extend(["--record", &rec]);
            }
            Proc::spawn(&args)
        };
        let (mut robot, mut acquisition) = (host("robot"), host("acquisition"));
        let timeout = Duration::from_secs(120);
        acquisition.finish_ok(timeout);
        robot.finish_ok(timeout);
        robot
    };
    let robot = run_split(&two_host, true);

    // Both tables: the human side's (on the acquisition host) and the robot's (on the robot host).
    for file in ["table.md", "robot.md"] {
        let table = |dir: &Path| std::fs::read_to_string(dir.join(file)).expect(file);
        let (one_table, split_table) = (table(&one), table(&split));
        assert!(one_table.contains("| T5 | fast |"), "{one_table}");
        assert_eq!(split_table, one_table, "{file}");
    }

    // The split graph with its subject replayed from the acquisition host's recording measures
    // exactly the same, on both hosts.
    let replayed_dir = dir.join("replayed");
    std::fs::create_dir_all(&replayed_dir).unwrap();
    let text = std::fs::read_to_string(&two_host).unwrap();
    let live = "kind = \"source.simulated_arm_subject\"\nrate = \"1 kHz\"\nparams = { session = \"teleop\", protocol = { mvc_block = false } }";
    assert!(text.contains(live));
    let replay = format!(
        "kind = \"source.replay\"\nrate = \"1 kHz\"\nparams = {{ path = \"{}\" }}",
        recording("acquisition").display()
    );
    let text = text
        .replace(
            &split.display().to_string(),
            &replayed_dir.display().to_string(),
        )
        .replace(live, &replay);
    let replayed = replayed_dir.join("emg_teleop_two_host.toml");
    std::fs::write(&replayed, text).unwrap();
    run_split(&replayed.to_string_lossy(), false);
    for file in ["table.md", "robot.md"] {
        let table = |dir: &Path| std::fs::read(dir.join(file)).expect(file);
        assert!(
            table(&replayed_dir) == table(&split),
            "{file} differs when replayed"
        );
    }

    // The robot host got every sample in order, none lost, none malformed; the acquisition host's
    // last 1 kHz sample comes after the 400 Hz robot's last tick, which need not wait for it.
    let summary = robot.stdout_text();
    for link in [
        "subject.protocol → robot_scorer.protocol",
        "hand_corrected.hand → ik.hand",
        "human_joints.out → ik.human_joints",
        "grasp.grasp → gripper.command",
    ] {
        let row = link_row(&summary, link);
        assert!(row.received >= 76_999, "{link}: {row:?}\n{summary}");
        assert_eq!(
            (row.gaps, row.dropped, row.malformed),
            (0, 0, 0),
            "{link}\n{summary}"
        );
    }
}

/// The ticks the robot table says the driver held in the whole run (0 when it says nothing).
fn holding_ticks(table: &str) -> u64 {
    let Some((before, _)) = table.split_once(" ticks of the whole run") else {
        return 0;
    };
    before
        .rsplit(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no holding count in:\n{table}"))
}

/// Starts host `name` of `graph` in wall-clock time for `duration`.
fn run_host(graph: &str, name: &str, duration: &str) -> Proc {
    Proc::spawn(&[
        "run",
        graph,
        "--host",
        name,
        "--clock",
        "wall",
        "--duration",
        duration,
        "--start-timeout",
        "30 s",
        "--max-overruns",
        "100",
        "--max-lateness",
        "1 h",
    ])
}

const ROBOT_HZ: f64 = 400.0;
const RESTART_RUN_S: f64 = 10.0;

#[test]
fn when_the_acquisition_host_restarts_the_robot_follows_the_arm_again() {
    let dir = test_dir("emg-teleop-restart-acquisition");
    let graph = relocate("emg_teleop_two_host.toml", &dir, free_port());
    let graph = graph.to_string_lossy().into_owned();
    let mut robot = run_host(&graph, "robot", "10 s");
    let mut acquisition = run_host(&graph, "acquisition", "10 s");
    let present = robot.wait_stderr("host `acquisition` is present", Duration::from_secs(30));
    assert!(present.is_some(), "{}", robot.stderr_text());
    std::thread::sleep(Duration::from_millis(2000));
    acquisition.kill();
    let lost = robot.wait_stderr("host `acquisition` was lost", Duration::from_secs(30));
    assert!(lost.is_some(), "{}", robot.stderr_text());
    let mut again = run_host(&graph, "acquisition", "10 s");
    assert!(
        again
            .wait_stderr("joins a run under way", Duration::from_secs(30))
            .is_some(),
        "{}",
        again.stderr_text()
    );
    again.finish_ok(Duration::from_secs(60));
    assert_eq!(robot.finish(Duration::from_secs(60)).code(), Some(4));
    let log = robot.stderr_text();
    assert!(log.contains("host `acquisition` is back"), "{log}");

    // The restarted host's streams start over (counted), the hand reaches ik again, and from then
    // on the robot follows it: it held (if the gap outlasted ik's 100 ms and pa10's 50 ms) for
    // less than the whole time since the loss.
    let summary = robot.stdout_text();
    let hand = link_row(&summary, "hand_corrected.hand → ik.hand");
    assert!(hand.restarts >= 1, "{summary}");
    let lost_at = graph_time_of(&log, "was lost");
    let joined_at = graph_time_of(&again.stderr_text(), "joins a run under way");
    let table = std::fs::read_to_string(dir.join("robot.md")).expect("the robot's table");
    let held = holding_ticks(&table) as f64;
    let since_loss = (RESTART_RUN_S - lost_at) * ROBOT_HZ;
    let after_rejoin = (RESTART_RUN_S - joined_at) * ROBOT_HZ;
    assert!(
        held < since_loss - 0.5 * after_rejoin,
        "held {held} of the {since_loss} ticks since the loss at {lost_at} s, though the host \
         rejoined at {joined_at} s:\n{table}"
    );
}

#[test]
fn when_the_robot_host_restarts_it_joins_the_run_and_follows_the_arm() {
    let dir = test_dir("emg-teleop-restart-robot");
    let graph = relocate("emg_teleop_two_host.toml", &dir, free_port());
    let graph = graph.to_string_lossy().into_owned();
    let mut robot = run_host(&graph, "robot", "10 s");
    let mut acquisition = run_host(&graph, "acquisition", "10 s");
    let present = robot.wait_stderr("host `acquisition` is present", Duration::from_secs(30));
    assert!(present.is_some(), "{}", robot.stderr_text());
    std::thread::sleep(Duration::from_millis(2000));
    robot.kill();
    let lost = acquisition.wait_stderr("host `robot` was lost", Duration::from_secs(30));
    assert!(lost.is_some(), "{}", acquisition.stderr_text());
    let mut again = run_host(&graph, "robot", "10 s");
    assert_eq!(acquisition.finish(Duration::from_secs(60)).code(), Some(4));
    assert!(acquisition.stderr_text().contains("host `robot` is back"));
    let status = again.finish(Duration::from_secs(60));
    assert!(status.success(), "{}", again.stderr_text());

    // The restarted robot starts at the present graph time and follows the hand from there: every
    // link from the acquisition host delivers, and it holds for only part of its run.
    let joined_at = graph_time_of(&again.stderr_text(), "joins a run under way");
    let summary = again.stdout_text();
    let hand = link_row(&summary, "hand_corrected.hand → ik.hand");
    assert!(hand.received > 0, "{summary}");
    let table = std::fs::read_to_string(dir.join("robot.md")).expect("the robot's table");
    let its_ticks = (RESTART_RUN_S - joined_at) * ROBOT_HZ;
    assert!(
        (holding_ticks(&table) as f64) < 0.5 * its_ticks,
        "the restarted robot held most of its {its_ticks} ticks:\n{table}"
    );
}

#[test]
fn when_the_acquisition_host_dies_the_robot_holds_and_the_run_says_so() {
    let dir = test_dir("emg-teleop-lost");
    let graph = relocate("emg_teleop_two_host.toml", &dir, free_port());
    let graph = graph.to_string_lossy().into_owned();
    let host = |name: &str| run_host(&graph, name, "6 s");
    let mut robot = host("robot");
    let acquisition = host("acquisition");
    assert!(
        robot
            .wait_stderr("host `acquisition` is present", Duration::from_secs(30))
            .is_some(),
        "{}",
        robot.stderr_text()
    );
    std::thread::sleep(Duration::from_millis(2500));
    acquisition.signal("KILL");
    let status = robot.finish(Duration::from_secs(60));
    assert_eq!(status.code(), Some(4), "{}", robot.stderr_text());
    assert!(robot.stderr_text().contains("host `acquisition` was lost"));
    // ik's hand goes stale 100 ms after the last sample, pa10's command 50 ms later: from then on
    // every robot tick holds (how many depends on when the kill landed; some certainly do).
    let table = std::fs::read_to_string(dir.join("robot.md")).expect("the robot's table");
    assert!(holding_ticks(&table) > 0, "{table}");
}
