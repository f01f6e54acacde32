//! The `myoflow` command line as a user meets it.

use std::process::{Command, Output};

fn myoflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .args(args)
        .output()
        .expect("myoflow runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn run_prints_a_per_component_summary() {
    let o = myoflow(&["run", "graphs/demo.toml", "--duration", "1 s"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("graph `demo`: 1.000 s simulated"), "{out}");
    assert!(
        out.contains("step mean") && out.contains("envelope") && out.contains("400 Hz"),
        "{out}"
    );
}

#[test]
fn check_reports_errors_with_file_and_line_and_fails() {
    let dir = std::env::temp_dir().join(format!("myoflow-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[graph]\nname = \"bad\"\n[components.a]\nkind = \"filter.butterworth\"\nrate = \"1 kHz\"\nparams = { order = 2, cutof_hz = 5.0 }\ninputs = { in = \"nowhere.out\" }\n").unwrap();
    let o = myoflow(&["check", "graphs/demo.toml", bad.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!o.status.success());
    assert!(
        stdout(&o).contains("graphs/demo.toml: ok"),
        "{}",
        stdout(&o)
    );
    let err = stderr(&o);
    assert!(err.contains("bad.toml:6:"), "{err}");
    assert!(err.contains("unknown field `cutof_hz`"), "{err}");
    assert!(err.contains("1 of 2 graph(s) failed validation"), "{err}");
}

#[test]
fn graph_prints_dot_with_rates_and_resamplers() {
    let o = myoflow(&["graph", "graphs/demo.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dot = stdout(&o);
    assert!(dot.starts_with("digraph \"demo\""), "{dot}");
    assert!(dot.contains("tracker_lp|filter.butterworth|30 Hz"), "{dot}");
    assert!(dot.contains("linear\\nmax_age 100 ms"), "{dot}");
    assert!(dot.contains("mean (default)"), "{dot}");
}

#[test]
fn graph_draws_each_host_as_a_box_and_marks_the_links_between_them() {
    let o = myoflow(&["graph", "graphs/emg_teleop_two_host.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dot = stdout(&o);
    let robot = dot.find("subgraph \"cluster_robot\"").expect("a robot box");
    let ik = dot.find("\"ik\" [label").expect("the ik node");
    let subject = dot.find("\"subject\" [label").expect("the subject node");
    assert!(subject < robot && robot < ik, "{dot}");
    assert!(
        dot.contains("\"grasp\" -> \"gripper\" [label=\"grasp → command\\nhold (default)\\nzenoh\", style=bold]"),
        "{dot}"
    );
    assert!(
        dot.contains("\"rectify\" -> \"envelope\" [label=\"out → in\\nhold (default)\"];"),
        "{dot}"
    );
}

#[test]
fn list_and_describe_show_the_registry() {
    let o = myoflow(&["list"]);
    assert!(stdout(&o).contains("filter.butterworth"), "{}", stdout(&o));
    let o = myoflow(&["describe", "math.gain"]);
    let text = stdout(&o);
    assert!(
        text.contains("channels") && text.contains("default 1"),
        "{text}"
    );
    assert!(
        text.contains("in   in") && text.contains("f64[1]"),
        "{text}"
    );
    let o = myoflow(&["describe", "filter.butterwort"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("did you mean filter.butterworth"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_simulated_run_without_any_duration_is_refused() {
    let dir = std::env::temp_dir().join(format!("myoflow-cli-nodur-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let g = dir.join("g.toml");
    std::fs::write(&g, "[graph]\nname = \"g\"\n[components.s]\nkind = \"source.signal\"\nrate = \"1 kHz\"\nparams = { waveform = \"ramp\" }\n").unwrap();
    let o = myoflow(&["run", g.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("pass --duration"), "{}", stderr(&o));
}

#[test]
fn a_wall_clock_run_that_falls_behind_its_limits_says_so_and_exits_3() {
    // No tick starts exactly on its instant (the wait returns once the instant has passed), so a
    // lateness limit of zero is always exceeded: the verdict, not the machine's speed, is tested.
    let o = myoflow(&[
        "run",
        "graphs/demo.toml",
        "--clock",
        "wall",
        "--duration",
        "50 ms",
        "--max-lateness",
        "0 s",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("missed its deadlines"), "{err}");
    assert!(err.contains("fell behind real time"), "{err}");
    assert!(
        stdout(&o).contains("late max"),
        "the summary is printed too"
    );
}

#[test]
fn a_graph_writing_outside_its_directory_and_the_current_one_is_refused_unless_allowed() {
    let dir = std::env::temp_dir().join(format!("myoflow-cli-escape-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let graph = dir.join("escape.toml");
    std::fs::write(
        &graph,
        "[graph]\nname = \"escape\"\nduration = \"1 s\"\n[components.src]\nkind = \"source.signal\"\nrate = \"10 Hz\"\nparams = { waveform = \"ramp\" }\n[components.rec]\nkind = \"sink.csv_recorder\"\nrate = \"10 Hz\"\nparams = { path = \"../../../../../../../../home/x/.bashrc\", columns = [\"x\"] }\ninputs.in = \"src.out\"\n",
    )
    .unwrap();
    let refused = myoflow(&["check", graph.to_str().unwrap()]);
    let err = stderr(&refused);
    assert!(!refused.status.success());
    assert!(err.contains("escape.toml:11:"), "{err}");
    assert!(
        err.contains("param `path` writes to `/home/x/.bashrc`, outside the graph's directory"),
        "{err}"
    );
    assert!(err.contains("--allow-any-output-path"), "{err}");
    let allowed = myoflow(&["check", "--allow-any-output-path", graph.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(allowed.status.success(), "{}", stderr(&allowed));
}

#[test]
fn a_closed_output_pipe_ends_the_command_quietly_not_with_a_panic() {
    use std::io::{BufRead, BufReader};
    // A DOT drawing of 3000 components is far more than a pipe holds, so `graph` is still writing
    // when the reader goes away.
    let dir = std::env::temp_dir().join(format!("myoflow-cli-pipe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut text = String::from("[graph]\nname = \"wide\"\n");
    for k in 0..3000 {
        text += &format!("[components.s{k}]\nkind = \"source.signal\"\nrate = \"1 kHz\"\nparams = {{ waveform = \"ramp\" }}\n");
    }
    let graph = dir.join("wide.toml");
    std::fs::write(&graph, text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .args(["graph", graph.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("myoflow runs");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    // The reading end is closed here, as `myoflow graph … | head -1` closes it.
    let out = child.wait_with_output().unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(first.starts_with("digraph"), "{first}");
    assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
}

#[test]
fn set_replaces_a_param_for_one_run_and_an_error_in_it_names_the_flag() {
    let dir = std::env::temp_dir().join(format!("myoflow-cli-set-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let graph = dir.join("scaled.toml");
    std::fs::write(
        &graph,
        "[graph]\nname = \"scaled\"\nduration = \"30 ms\"\n[components.src]\nkind = \"source.signal\"\nrate = \"100 Hz\"\nparams = { waveform = \"ramp\", slope = 0.0, offset = [1.0] }\n[components.gain]\nkind = \"math.gain\"\nrate = \"100 Hz\"\nparams = { gain = 2.0 }\ninputs.in = \"src.out\"\n[components.rec]\nkind = \"sink.csv_recorder\"\nrate = \"100 Hz\"\nparams = { path = \"out.csv\", columns = [\"y\"] }\ninputs.in = \"gain.out\"\n",
    )
    .unwrap();
    let path = graph.to_str().unwrap();
    let o = myoflow(&[
        "run",
        path,
        "--set",
        "gain.gain=3.5",
        "--set",
        "gain.offset=0.25",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("out.csv")).unwrap();
    assert_eq!(csv, "time_s,y\n0,3.75\n0.01,3.75\n0.02,3.75\n");

    let o = myoflow(&["check", path, "--set", "gain.gain=nan"]);
    let err = stderr(&o);
    assert!(
        err.starts_with("error: --set gain.gain=nan: component `gain` (math.gain)"),
        "{err}"
    );
    let o = myoflow(&["check", path, "--set", "gian.gain=1"]);
    assert!(stderr(&o).contains("--set gian.gain=1: the graph has no component `gian`"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn completions_are_generated_for_every_subcommand() {
    let out = myoflow(&["completions", "bash"]);
    assert!(out.status.success());
    let script = String::from_utf8_lossy(&out.stdout);
    assert!(script.contains("_myoflow()"), "{script}");
    for sub in ["run", "check", "inspect", "hz", "echo", "topics", "fit"] {
        assert!(script.contains(sub), "no `{sub}` in the bash completions");
    }
    let out = myoflow(&["completions", "zsh"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("#compdef myoflow"));
}
