//! The biomimetic inverse kinematics' graphs (issue 13) as the README runs them, shortened:
//! `graphs/biomimetic_ik.toml` (the biomimetic CLIK's joints follow the human's, the classic one's do
//! not, both reach every pose to 1 mm / 1°), `graphs/biomimetic_generate.toml` (the generated motion
//! and its figure) and `graphs/biomimetic_ik_two_host.toml` (the same table over zenoh).

mod zenoh_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use zenoh_support::*;

/// `graph` from `graphs/` with its model path made absolute and its outputs put in `out`.
fn relocate(graph: &str, out: &Path, port: Option<u16>) -> PathBuf {
    let graphs = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs");
    let text = std::fs::read_to_string(graphs.join(graph)).expect("the graph exists");
    let mut text = text
        .replace(
            "model = \"models/",
            &format!("model = \"{}/models/", graphs.display()),
        )
        .replace("{out}", &out.display().to_string());
    if let Some(port) = port {
        text = text.replace("127.0.0.1:7448", &format!("127.0.0.1:{port}"));
    }
    let path = out.join(graph);
    std::fs::write(&path, text).expect("write the graph");
    path
}

/// The table's row of `segment` and `method`, its numbers.
fn row(table: &str, segment: &str, method: &str) -> Vec<f64> {
    let prefix = format!("| {segment} | {method} |");
    let line = table
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no row {prefix} in\n{table}"));
    line[prefix.len()..]
        .split('|')
        .filter_map(|c| c.trim().trim_end_matches(" %").parse().ok())
        .collect()
}

#[test]
fn the_biomimetic_robot_follows_the_humans_joints_and_the_classic_one_does_not() {
    let dir = test_dir("biomimetic-ik");
    let graph = relocate("biomimetic_ik.toml", &dir, None);
    // 2 s of the first subject, scored from 0.5 s (debug-mode time; the README's table is the whole
    // graph in release, seeds 1–4).
    let graph = graph.to_string_lossy().into_owned();
    let args = [
        "run",
        &graph,
        "--duration",
        "2 s",
        "--set",
        "scorer.settle_s=0.5",
    ];
    let mut p = Proc::spawn(&args);
    p.finish_ok(Duration::from_secs(300));
    let table = std::fs::read_to_string(dir.join("table.md")).expect("the table");
    let (bio, classic) = (row(&table, "1", "biomimetic"), row(&table, "1", "classic"));
    // Columns: q1 … q5 RMS, mean, loops/pose, converged %, position RMS, roll RMS, within %.
    assert!(
        bio[5] < 0.6 * classic[5],
        "mean RMS joint distance\n{table}"
    );
    for joint in [0, 2, 4] {
        assert!(bio[joint] < classic[joint], "q{}\n{table}", joint + 1);
    }
    // The elbow angle is fixed by the wrist's distance: the same for both.
    assert!((bio[3] - classic[3]).abs() < 1.0, "{table}");
    for r in [&bio, &classic] {
        assert!(r[7] > 95.0, "poses converged\n{table}");
        assert!(r[6] > 1.0 && r[6] < 100.0, "loops per pose\n{table}");
    }
    let svg = std::fs::read_to_string(dir.join("fig7_1.svg")).expect("Fig. 7");
    assert!(svg.contains("<svg"));
    let csv = std::fs::read_to_string(dir.join("fig7_1.csv")).unwrap();
    assert!(csv.starts_with("time_s,human_q1_deg"));
    assert!(csv.lines().count() > 100, "2 s at 60 Hz");
}

#[test]
fn generation_by_tree_inference_drives_the_robot_and_draws_fig10() {
    let dir = test_dir("biomimetic-generate");
    let graph = relocate("biomimetic_generate.toml", &dir, None);
    let mut p = Proc::spawn(&["run", &graph.to_string_lossy(), "--duration", "3.5 s"]);
    p.finish_ok(Duration::from_secs(300));
    let csv = std::fs::read_to_string(dir.join("fig10.csv")).expect("Fig. 10's data");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 200);
    // The root (q1 in the shipped model) ramps up over the first 6 s, monotonically.
    let root: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    assert!(root.windows(2).all(|w| w[1] >= w[0]), "the ramp rises");
    assert!(root[root.len() - 1] > root[0] + 10.0);
    // The PA-10 follows: within a few degrees after the first second.
    let last = &rows[rows.len() - 1];
    for j in 0..5 {
        assert!(
            (last[1 + j] - last[6 + j]).abs() < 10.0,
            "q{}: {last:?}",
            j + 1
        );
    }
    assert!(std::fs::read_to_string(dir.join("fig10.svg"))
        .unwrap()
        .contains("<svg"));
}

#[test]
fn split_over_two_hosts_the_comparison_is_the_same() {
    let dir = test_dir("biomimetic-ik-split");
    let (one, split) = (dir.join("one"), dir.join("split"));
    std::fs::create_dir_all(&one).unwrap();
    std::fs::create_dir_all(&split).unwrap();
    let single = relocate("biomimetic_ik.toml", &one, None);
    let two = relocate("biomimetic_ik_two_host.toml", &split, Some(free_port()));
    let (single, two) = (
        single.to_string_lossy().into_owned(),
        two.to_string_lossy().into_owned(),
    );
    let mut p = Proc::spawn(&["run", &single, "--duration", "1.5 s"]);
    p.finish_ok(Duration::from_secs(300));
    let host = |name: &str| {
        Proc::spawn(&[
            "run",
            &two,
            "--host",
            name,
            "--duration",
            "1.5 s",
            "--start-timeout",
            "30 s",
        ])
    };
    let mut robot = host("robot");
    let mut trackers = host("trackers");
    trackers.finish_ok(Duration::from_secs(300));
    robot.finish_ok(Duration::from_secs(300));
    let table = |d: &Path| std::fs::read_to_string(d.join("table.md")).expect("table");
    assert_eq!(table(&split), table(&one));
}

/// The trackers host killed mid-run and restarted: from 100 ms after its last target the CLIK
/// commands nothing and the PA-10 holds (both read back from the robot host's recording), and once
/// the restarted host has joined, the commands come back.
#[test]
fn when_the_trackers_host_dies_the_robot_holds_and_follows_again_after_its_restart() {
    use myoflow_components::shared::recording::Recording;
    let dir = test_dir("biomimetic-ik-restart");
    let two = relocate("biomimetic_ik_two_host.toml", &dir, Some(free_port()));
    let two = two.to_string_lossy().into_owned();
    let recording = dir.join("robot.mcap");
    let host = |name: &str, record: bool| {
        let mut args = vec![
            "run",
            &two,
            "--host",
            name,
            "--clock",
            "wall",
            "--duration",
            "10 s",
            "--start-timeout",
            "30 s",
            "--max-overruns",
            "100",
            "--max-lateness",
            "1 h",
        ];
        let rec = recording.to_string_lossy().into_owned();
        if record {
            args.extend([
                "--record",
                &rec,
                "--record-only",
                "bio.velocity,robot_bio.holding",
            ]);
        }
        Proc::spawn(&args)
    };
    let mut robot = host("robot", true);
    let mut trackers = host("trackers", false);
    let present = robot.wait_stderr("host `trackers` is present", Duration::from_secs(60));
    assert!(present.is_some(), "{}", robot.stderr_text());
    std::thread::sleep(Duration::from_millis(2500));
    trackers.kill();
    let lost = robot.wait_stderr("host `trackers` was lost", Duration::from_secs(30));
    assert!(lost.is_some(), "{}", robot.stderr_text());
    // Long enough for the hold to show (its bound is 100 ms + 10 ms of graph time).
    std::thread::sleep(Duration::from_millis(500));
    let mut again = host("trackers", false);
    let joined = again.wait_stderr("joins a run under way", Duration::from_secs(60));
    assert!(joined.is_some(), "{}", again.stderr_text());
    again.finish_ok(Duration::from_secs(120));
    assert_eq!(robot.finish(Duration::from_secs(120)).code(), Some(4));

    let lost_at = graph_time_of(&robot.stderr_text(), "host `trackers` was lost");
    let joined_at = graph_time_of(&again.stderr_text(), "joins a run under way");
    let rec = Recording::read(&recording, None).expect("the robot host's recording");
    let velocity = rec.port("bio", "velocity").expect("bio.velocity recorded");
    let holding = rec
        .port("robot_bio", "holding")
        .expect("robot_bio.holding recorded");
    let s = |ns: u64| ns as f64 * 1e-9;
    let (from, to) = (lost_at + 0.15, joined_at);
    assert!(from < to, "lost at {lost_at} s, rejoined at {joined_at} s");
    let commanded = velocity
        .times
        .iter()
        .filter(|&&t| s(t) > from && s(t) < to)
        .count();
    assert_eq!(
        commanded, 0,
        "commands from a stale target between {from} s and {to} s"
    );
    let held = (0..holding.len())
        .filter(|&k| s(holding.times[k]) > from && s(holding.times[k]) < to)
        .filter(|&k| holding.sample(k)[0] == 1.0)
        .count();
    assert!(
        held > 0,
        "the PA-10 did not hold between {from} s and {to} s"
    );
    assert!(
        velocity.times.iter().any(|&t| s(t) > joined_at),
        "no command after the trackers host rejoined at {joined_at} s"
    );
}

/// The robot host killed mid-run and restarted: it joins the run under way, and its CLIK commands
/// the PA-10 again from the targets the trackers host keeps sending.
#[test]
fn when_the_robot_host_restarts_it_joins_the_run_and_commands_the_robot_again() {
    use myoflow_components::shared::recording::Recording;
    let dir = test_dir("biomimetic-ik-restart-robot");
    let two = relocate("biomimetic_ik_two_host.toml", &dir, Some(free_port()));
    let two = two.to_string_lossy().into_owned();
    let recording = dir.join("robot.mcap");
    let rec = recording.to_string_lossy().into_owned();
    let host = |name: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            &two,
            "--host",
            name,
            "--clock",
            "wall",
            "--duration",
            "8 s",
            "--start-timeout",
            "30 s",
            "--max-overruns",
            "100",
            "--max-lateness",
            "1 h",
        ];
        args.extend_from_slice(extra);
        Proc::spawn(&args)
    };
    let mut robot = host("robot", &[]);
    let mut trackers = host("trackers", &[]);
    let present = trackers.wait_stderr("host `robot` is present", Duration::from_secs(60));
    assert!(present.is_some(), "{}", trackers.stderr_text());
    std::thread::sleep(Duration::from_millis(2000));
    robot.kill();
    let lost = trackers.wait_stderr("host `robot` was lost", Duration::from_secs(30));
    assert!(lost.is_some(), "{}", trackers.stderr_text());
    let mut again = host(
        "robot",
        &["--record", &rec, "--record-only", "bio.velocity"],
    );
    again.finish_ok(Duration::from_secs(120));
    assert_eq!(trackers.finish(Duration::from_secs(120)).code(), Some(4));
    assert!(trackers.stderr_text().contains("host `robot` is back"));

    let joined_at = graph_time_of(&again.stderr_text(), "joins a run under way");
    let rec = Recording::read(&recording, None).expect("the restarted robot's recording");
    let velocity = rec.port("bio", "velocity").expect("bio.velocity recorded");
    let first = velocity.times.first().map(|&t| t as f64 * 1e-9);
    assert!(
        first.is_some_and(|t| t >= joined_at - 0.01),
        "first command at {first:?}, joined at {joined_at} s"
    );
    assert!(
        velocity.len() > 100,
        "{} commands after the restart",
        velocity.len()
    );
}
