//! Output for scripts: `--json` documents that parse back, `--out DIR` for a graph's files, and
//! the list of files a run wrote.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn myoflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .args(args)
        .output()
        .expect("myoflow runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn json_of(o: &Output) -> Value {
    assert!(o.status.success(), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("not one JSON document ({e}): {}", text(&o.stdout)))
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scriptable-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn run_json_holds_the_summary_the_science_tables_and_the_files_written_under_out() {
    let out = scratch("teleop");
    let o = myoflow(&[
        "run",
        "graphs/emg_teleop.toml",
        "--duration",
        "4 s",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let doc = json_of(&o);
    assert_eq!(doc["graph"], "emg_teleop");
    assert_eq!(doc["clock"], "sim");
    assert_eq!(doc["simulated_s"], 4.0);
    // The tick loop is a part of the run.
    let (wall, in_loop) = (
        doc["wall_s"].as_f64().unwrap(),
        doc["loop_wall_s"].as_f64().unwrap(),
    );
    assert!(in_loop > 0.0 && in_loop <= wall, "{in_loop} of {wall}");
    let components = doc["components"].as_array().unwrap();
    let subject = components.iter().find(|c| c["id"] == "subject").unwrap();
    assert_eq!(subject["steps"], 4000);
    assert_eq!(subject["rate_hz"], 1000.0);

    let files: Vec<PathBuf> = doc["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| PathBuf::from(f.as_str().unwrap()))
        .collect();
    for name in ["table.md", "robot.md", "fig5_T1.svg"] {
        assert!(files.contains(&out.join(name)), "{name} not in {files:?}");
    }
    assert!(
        files.iter().all(|f| f.starts_with(&out) && f.is_file()),
        "{files:?}"
    );

    let tables = doc["tables"].as_array().unwrap();
    let table = tables
        .iter()
        .find(|t| t["file"].as_str().unwrap().ends_with("table.md"))
        .unwrap();
    assert_eq!(table["header"][0], "target");
    assert_eq!(table["rows"][0][0], "T1");
    // The same numbers as the file the scorer wrote.
    let md = std::fs::read_to_string(out.join("table.md")).unwrap();
    let first_row = table["rows"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect::<Vec<_>>()
        .join(" | ");
    assert!(md.contains(&format!("| {first_row} |")), "{md}");
}

#[test]
fn a_text_run_prints_the_science_tables_first_then_the_timing_then_the_files_it_wrote() {
    let out = scratch("teleop-text");
    let o = myoflow(&[
        "run",
        "graphs/emg_teleop.toml",
        "--duration",
        "4 s",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    let science = s.find("RMS ARMAX").expect("the paper's table");
    let timing = s.find("step mean").expect("the timing table");
    let files = s.find("wrote ").expect("the files written");
    assert!(science < timing && timing < files, "{s}");
    // Each file on a line of its own (relative to the current directory when under it).
    assert!(
        s.lines()
            .any(|l| l.starts_with("  ") && l.ends_with("scriptable-teleop-text/table.md")),
        "{s}"
    );
    assert!(
        !text(&o.stderr).contains('\r'),
        "no progress line when not a terminal"
    );
}

#[test]
fn check_list_and_describe_print_json_that_parses_back() {
    let doc = json_of(&myoflow(&["check", "graphs/demo.toml", "--json"]));
    assert_eq!(doc[0]["ok"], true);
    assert_eq!(doc[0]["name"], "demo");
    assert!(doc[0]["components"].as_u64().unwrap() > 5);

    let bad = scratch("bad");
    std::fs::create_dir_all(&bad).unwrap();
    let file = bad.join("bad.toml");
    std::fs::write(
        &file,
        "[graph]\nname = \"bad\"\n[components.a]\nkind = \"filter.nothing\"\nrate = \"1 kHz\"\n",
    )
    .unwrap();
    let o = myoflow(&["check", file.to_str().unwrap(), "--json"]);
    assert!(!o.status.success());
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc[0]["ok"], false);
    assert!(
        doc[0]["error"].as_str().unwrap().contains("bad.toml:4"),
        "{doc}"
    );

    let doc = json_of(&myoflow(&["list", "--json"]));
    let kinds: Vec<&str> = doc
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["kind"].as_str().unwrap())
        .collect();
    assert!(kinds.contains(&"filter.butterworth") && kinds.contains(&"sink.record"));

    let doc = json_of(&myoflow(&[
        "describe",
        "source.simulated_arm_subject",
        "--json",
    ]));
    assert_eq!(doc["kind"], "source.simulated_arm_subject");
    let emg = doc["ports"]["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["name"] == "emg")
        .unwrap();
    assert_eq!(emg["type"], "f64[4]");
    assert_eq!(emg["unit"], "V");
    assert_eq!(emg["channels"][0], "biceps");
    assert!(doc["params"]["properties"].is_object());
}
