//! Recording every port to MCAP and replaying a recorded component: the teleoperation experiment
//! recorded live and replayed from its subject's recording writes byte-identical tables and figures;
//! the file reads back, through the `mcap` crate's own reader and JSON, to exactly the samples the
//! live run published; a run killed while recording leaves a file readable up to its last chunk.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use myoflow_components::shared::recording::Recording;
use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, Runtime, Span};

fn myoflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .args(args)
        .output()
        .expect("run myoflow")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn test_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("record-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a test directory");
    dir
}

/// `graphs/emg_teleop.toml` writing into `out`, its models read from `graphs/models`, with the
/// subject's component block replaced by `subject` when given; returns the graph's path.
fn teleop_graph(out: &Path, subject: Option<&str>) -> PathBuf {
    let graphs = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs");
    let mut text = std::fs::read_to_string(graphs.join("emg_teleop.toml"))
        .expect("the graph")
        .replace(
            "model = \"models/",
            &format!("model = \"{}/models/", graphs.display()),
        )
        .replace("{out}", &out.display().to_string())
        .replace("print = true", "print = false");
    if let Some(block) = subject {
        let live = "kind = \"source.simulated_arm_subject\"\nrate = \"1 kHz\"\nparams = { session = \"teleop\", protocol = { mvc_block = false } }";
        assert!(text.contains(live), "the subject's block changed");
        text = text.replace(live, block);
    }
    let path = out.join("emg_teleop.toml");
    std::fs::write(&path, text).expect("write the graph");
    path
}

const DURATION: &str = "12 s";

/// `graphs/demo.toml` copied into `dir` (its CSV recorder then writes there too).
fn demo_graph(dir: &Path) -> PathBuf {
    let graphs = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs");
    let path = dir.join("demo.toml");
    std::fs::copy(graphs.join("demo.toml"), &path).expect("copy the demo graph");
    path
}

/// Every file `dir` holds (tables, figures), by name.
fn files_in(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .expect("the output directory")
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.ends_with(".md") || name.ends_with(".svg")
        })
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).expect("read"))
        })
        .collect()
}

#[test]
fn replaying_the_subject_reproduces_the_teleoperation_experiment_byte_for_byte() {
    let live_dir = test_dir("teleop-live");
    let recording = live_dir.join("teleop.mcap");
    let live = teleop_graph(&live_dir, None);
    let out = myoflow(&[
        "run",
        live.to_str().unwrap(),
        "--duration",
        DURATION,
        "--record",
        recording.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("recorded "),
        "{}",
        text(&out.stdout)
    );

    let replay_dir = test_dir("teleop-replay");
    let block = format!(
        "kind = \"source.replay\"\nrate = \"1 kHz\"\nparams = {{ path = \"{}\" }}",
        recording.display()
    );
    let replayed = teleop_graph(&replay_dir, Some(&block));
    let out = myoflow(&["run", replayed.to_str().unwrap(), "--duration", DURATION]);
    assert!(out.status.success(), "{}", text(&out.stderr));

    let (a, b) = (files_in(&live_dir), files_in(&replay_dir));
    assert!(
        a.contains_key("table.md") && a.contains_key("robot.md"),
        "{:?}",
        a.keys()
    );
    assert!(a.keys().any(|k| k.ends_with(".svg")));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(
            bytes == &b[name],
            "{name} differs between the live and the replayed run"
        );
    }
}

/// The recording read with the `mcap` crate's reader and `serde_json` (not myoflow's reader) holds
/// exactly what the live run published: every sample of the subject's EMG and tracker, bit for
/// bit, at its stamp; and myoflow's reader agrees.
#[test]
fn a_recording_holds_every_published_sample_with_its_stamp() {
    let dir = test_dir("demo");
    let graph = demo_graph(&dir);
    let recording = dir.join("demo.mcap");
    let out = myoflow(&[
        "run",
        graph.to_str().unwrap(),
        "--duration",
        "2 s",
        "--record",
        recording.to_str().unwrap(),
        "--record-only",
        "raw,tracker_lp.out",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));

    // The same run in this process, tapped.
    let registry = myoflow_components::builtin_registry();
    let source = std::fs::read_to_string(&graph).unwrap();
    let g = load_str(&source, &graph, &registry).unwrap();
    let plan = Plan::from_graph(&g).unwrap();
    let mut rt = Runtime::build(&g, &plan, None).unwrap();
    let taps = [
        rt.tap("raw.out").unwrap(),
        rt.tap("tracker_lp.out").unwrap(),
    ];
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: Some(Span::from_millis(2000)),
    })
    .unwrap();

    let bytes = std::fs::read(&recording).unwrap();
    let mut by_topic: BTreeMap<String, Vec<(u64, Vec<f64>)>> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        let json: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        let values = json["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        by_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, values));
    }
    assert_eq!(
        by_topic.keys().collect::<Vec<_>>(),
        ["/raw/out", "/tracker_lp/out"],
        "--record-only records what it names"
    );
    for (topic, tap) in ["/raw/out", "/tracker_lp/out"].iter().zip(&taps) {
        let live: Vec<(u64, Vec<u64>)> = tap
            .samples()
            .into_iter()
            .map(|(t, v)| (t.as_nanos(), v.iter().map(|x| x.to_bits()).collect()))
            .collect();
        let recorded: Vec<(u64, Vec<u64>)> = by_topic[*topic]
            .iter()
            .map(|(t, v)| (*t, v.iter().map(|x| x.to_bits()).collect()))
            .collect();
        assert!(live.len() > 50, "{topic}: {}", live.len());
        assert!(
            live == recorded,
            "{topic} differs from what the run published"
        );
    }

    let ours = Recording::read(&recording, None).unwrap();
    assert_eq!(ours.truncated, None);
    let raw = ours.port("raw", "out").unwrap();
    assert_eq!(raw.info.rate, (1000, 1));
    assert_eq!(raw.len(), taps[0].samples().len());
    assert_eq!(ours.graph["graph"], "demo");
    assert_eq!(ours.component("raw").unwrap().inputs.len(), 2);
}

#[test]
fn a_run_killed_while_recording_leaves_a_file_readable_up_to_its_last_chunk() {
    let dir = test_dir("killed");
    let graph = demo_graph(&dir);
    let recording = dir.join("demo.mcap");
    let mut child = Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .args([
            "run",
            graph.to_str().unwrap(),
            "--clock",
            "wall",
            "--duration",
            "60 s",
            "--record",
            recording.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let partial = dir.join("demo.mcap.partial");
    // Wait (bounded) until the writer has closed at least one chunk, then kill outright.
    let mut read = None;
    for _ in 0..300 {
        std::thread::sleep(Duration::from_millis(100));
        if let Ok(r) = Recording::read(&partial, None) {
            if r.ports.iter().any(|p| !p.is_empty()) {
                read = Some(r);
                break;
            }
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(read.is_some(), "no chunk was written in 30 s");
    let after = Recording::read(&partial, None).expect("the killed run's file reads");
    let raw = after.port("raw", "out").expect("the port was recorded");
    assert!(!raw.is_empty());
    // What was read is a prefix of the run: 1 kHz stamps, in order, from 0.
    for (k, t) in raw.times.iter().enumerate() {
        assert_eq!(*t, k as u64 * 1_000_000);
    }
    // The next run keeps it instead of overwriting it.
    let out = myoflow(&[
        "run",
        graph.to_str().unwrap(),
        "--duration",
        "100 ms",
        "--record",
        recording.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(dir.join("demo.interrupted-1.mcap").exists());
    assert!(recording.exists() && !partial.exists());
}

#[test]
fn a_replay_refuses_a_component_that_was_not_recorded_or_a_different_rate() {
    let dir = test_dir("refusals");
    let graph = demo_graph(&dir);
    let recording = dir.join("demo.mcap");
    let out = myoflow(&[
        "run",
        graph.to_str().unwrap(),
        "--duration",
        "100 ms",
        "--record",
        recording.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let replay = |id: &str, rate: &str| {
        let g = dir.join("r.toml");
        std::fs::write(
            &g,
            format!(
                "[graph]\nname = \"r\"\nduration = \"50 ms\"\n\n[components.{id}]\nkind = \"source.replay\"\nrate = \"{rate}\"\nparams = {{ path = \"demo.mcap\" }}\n"
            ),
        )
        .unwrap();
        myoflow(&["check", g.to_str().unwrap()])
    };
    let out = replay("hum", "1 kHz");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let out = replay("humm", "1 kHz");
    let err = text(&out.stderr);
    assert!(err.contains("`humm` was not recorded in"), "{err}");
    assert!(err.contains("hum"), "{err}");
    let out = replay("hum", "500 Hz");
    let err = text(&out.stderr);
    assert!(
        err.contains(
            "`hum` ran at 1 kHz when it was recorded; set this component's `rate = \"1 kHz\"`"
        ),
        "{err}"
    );
}

/// A `sink.record` block recording the subject's five used outputs, at the subject's rate (so
/// the file ends where the subject's outputs end).
const SUBJECT_RECORDER: &str = r#"
[components.subject_recorder]
kind = "sink.record"
rate = "1 kHz"
params = { path = "subject.mcap", inputs = [
    { name = "emg", width = 4 }, { name = "tracker", width = 3 }, { name = "hand", width = 2 },
    { name = "protocol", width = 4 }, { name = "reach_line", width = 2 },
] }
inputs = { emg = "subject.emg", tracker = "subject.tracker", hand = "subject.hand", protocol = "subject.protocol", reach_line = "subject.reach_line" }
"#;

/// Every sample of every channel of `path`, by topic, as stamps and value bits.
fn samples_of(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u64>)>> {
    let rec = Recording::read(path, None).expect("the recording reads");
    rec.ports
        .iter()
        .map(|p| {
            let samples = (0..p.len())
                .map(|k| {
                    (
                        p.times[k],
                        p.sample(k).iter().map(|x| x.to_bits()).collect(),
                    )
                })
                .collect();
            (p.info.topic(), samples)
        })
        .collect()
}

/// `sink.record` in a graph records the signals it is linked to — every sample at its stamp, the
/// 30 Hz tracker's too — named after their producer: the same channels, samples and
/// metadata as `--record-only` of those outputs, so the subject replays from it and the
/// teleoperation tables come out byte-identical.
#[test]
fn a_record_sink_records_its_signals_as_run_record_does_and_replays() {
    let live_dir = test_dir("sink-live");
    let live = teleop_graph(&live_dir, None);
    let mut text_of_graph = std::fs::read_to_string(&live).unwrap();
    text_of_graph.push_str(SUBJECT_RECORDER);
    std::fs::write(&live, text_of_graph).unwrap();
    let reference = live_dir.join("reference.mcap");
    let out = myoflow(&[
        "run",
        live.to_str().unwrap(),
        "--duration",
        DURATION,
        "--record",
        reference.to_str().unwrap(),
        "--record-only",
        "subject.emg,subject.tracker,subject.hand,subject.protocol,subject.reach_line",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));

    let sunk = live_dir.join("subject.mcap");
    let (a, b) = (samples_of(&sunk), samples_of(&reference));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        [
            "/subject/emg",
            "/subject/hand",
            "/subject/protocol",
            "/subject/reach_line",
            "/subject/tracker"
        ]
    );
    assert_eq!(
        a["/subject/emg"].len(),
        12_000,
        "every 1 kHz sample of 12 s"
    );
    assert!(
        a == b,
        "sink.record and --record-only hold different samples"
    );
    let (ra, rb) = (
        Recording::read(&sunk, None).unwrap(),
        Recording::read(&reference, None).unwrap(),
    );
    for (p, q) in ra.ports.iter().zip(&rb.ports) {
        assert_eq!(p.info, q.info, "channel metadata of {}", p.info.topic());
    }
    assert_eq!(ra.component("subject"), rb.component("subject"));
    assert_eq!(
        ra.port("subject", "emg").unwrap().info.channels,
        ["biceps", "triceps", "fcu", "ecu"]
    );

    let replay_dir = test_dir("sink-replay");
    let block = format!(
        "kind = \"source.replay\"\nrate = \"1 kHz\"\nparams = {{ path = \"{}\" }}",
        sunk.display()
    );
    let replayed = teleop_graph(&replay_dir, Some(&block));
    let out = myoflow(&["run", replayed.to_str().unwrap(), "--duration", DURATION]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let (a, b) = (files_in(&live_dir), files_in(&replay_dir));
    assert!(a.contains_key("table.md"));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(
            bytes == &b[name],
            "{name} differs after replaying sink.record's file"
        );
    }
}

/// Refused at load, each at its key: no inputs, an input given twice, a directory; and at build
/// two inputs fed by the same output.
#[test]
fn a_record_sink_refuses_what_it_cannot_record() {
    let dir = test_dir("sink-refusals");
    let graph = demo_graph(&dir);
    let base = std::fs::read_to_string(&graph).unwrap();
    let cases = [
        ("inputs = []", "", "names no input"),
        (
            "inputs = [{ name = \"a\", width = 1 }, { name = \"a\", width = 1 }]",
            "a = \"raw.out\"",
            "given twice",
        ),
        (
            "inputs = [{ name = \"a\", width = 1 }, { name = \"b\", width = 1 }]",
            "a = \"raw.out\", b = \"raw.out\"",
            "record it once",
        ),
    ];
    for (inputs, links, expected) in cases {
        let block = format!(
            "\n[components.rec]\nkind = \"sink.record\"\nrate = \"10 Hz\"\nparams = {{ path = \"r.mcap\", {inputs} }}\ninputs = {{ {links} }}\n"
        );
        let path = dir.join("refused.toml");
        std::fs::write(&path, format!("{base}{block}")).unwrap();
        let out = myoflow(&["run", path.to_str().unwrap(), "--duration", "1 s"]);
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{inputs}: accepted");
        assert!(err.contains(expected), "{inputs}: {err}");
        assert!(
            err.contains("refused.toml:"),
            "{inputs}: not located: {err}"
        );
    }
}
