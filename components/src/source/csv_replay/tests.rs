//! Unit tests of `source.csv_replay`, through the harness, and the recorder → replay round trip.

use super::*;
use crate::shared::scratch::ScratchDir;
use crate::sink::csv_recorder::{CsvRecorder, CsvRecorderParams, RecordedInput};
use myoflow_engine::{Harness, Rate, Span};

fn env_in(dir: &ScratchDir, rate: Rate) -> BuildEnv {
    let mut env = BuildEnv::standalone("replay", rate, 0);
    env.base_dir = dir.path().to_path_buf();
    env
}

fn params(path: &str, columns: &[&str]) -> CsvReplayParams {
    CsvReplayParams {
        path: path.into(),
        time_column: "time_s".into(),
        columns: columns.iter().map(|c| c.to_string()).collect(),
        at_end: AtEnd::Hold,
        ..CsvReplayParams::default()
    }
}

fn replay(dir: &ScratchDir, p: CsvReplayParams, rate: Rate) -> Result<Harness, BuildError> {
    Harness::with_env::<CsvReplay>(p, env_in(dir, rate))
}

/// The error building a replay of `text` gives.
fn refusal(text: &str, p: CsvReplayParams) -> String {
    let dir = ScratchDir::new(&format!("replay_refusal_{:x}", hash(text)));
    dir.write("data.csv", text);
    let err = replay(&dir, p, Rate::hz(10).unwrap())
        .err()
        .unwrap()
        .to_string();
    err.replace(&dir.path().display().to_string(), "DIR")
}

fn hash(text: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

const FILE: &str = "time_s, a, b\n0, 1.0, 10\n0.25, 2.0, 20\n0.6, 3.5, -30\n";

#[test]
fn publishes_the_latest_row_at_or_before_each_tick() {
    let dir = ScratchDir::new("replay_hold");
    dir.write("data.csv", FILE);
    let rate = Rate::hz(10).unwrap();
    let mut h = replay(&dir, params("data.csv", &["a"]), rate).unwrap();
    h.run_ticks(8).unwrap();
    // Ticks at 0, 0.1, …, 0.7 s; rows at 0, 0.25 and 0.6 s; the last row is held.
    assert_eq!(
        h.output_channel("out", 0).unwrap(),
        vec![1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.5, 3.5]
    );
    assert_eq!(h.output("out").unwrap()[3].0, rate.tick_time(3));
}

#[test]
fn columns_come_out_in_the_order_the_params_name_them() {
    let dir = ScratchDir::new("replay_order");
    dir.write("data.csv", FILE);
    let mut h = replay(
        &dir,
        params("data.csv", &["b", "a", "b"]),
        Rate::hz(4).unwrap(),
    )
    .unwrap();
    h.run_ticks(1).unwrap();
    assert_eq!(h.last("out").unwrap(), Some(vec![10.0, 1.0, 10.0]));
}

#[test]
fn nothing_is_published_before_the_first_row() {
    let dir = ScratchDir::new("replay_before");
    dir.write("late.csv", "time_s,x\n0.15,7\n");
    let rate = Rate::hz(10).unwrap();
    let mut h = replay(&dir, params("late.csv", &["x"]), rate).unwrap();
    h.run_ticks(3).unwrap();
    assert_eq!(
        h.output("out").unwrap(),
        vec![(rate.tick_time(2), vec![7.0])]
    );
}

#[test]
fn stop_publishing_publishes_the_last_row_once() {
    let dir = ScratchDir::new("replay_stop");
    dir.write("data.csv", FILE);
    let mut p = params("data.csv", &["a"]);
    p.at_end = AtEnd::StopPublishing;
    let rate = Rate::hz(10).unwrap();
    let mut h = replay(&dir, p, rate).unwrap();
    h.run_for(Span::from_secs(1)).unwrap();
    let out = h.output("out").unwrap();
    assert_eq!(out.len(), 7, "ticks 0.0–0.6 s, then nothing");
    assert_eq!(out[6], (rate.tick_time(6), vec![3.5]));
}

#[test]
fn at_end_is_read_from_params() {
    let h = Harness::from_toml::<CsvReplay>(
        "path = \"nowhere.csv\"\ncolumns = [\"a\"]\nat_end = \"stop\"",
        Rate::hz(10).unwrap(),
    );
    let err = h.err().unwrap().to_string();
    assert!(
        err.contains("unknown variant `stop`, expected `hold` or `stop_publishing`"),
        "{err}"
    );
}

#[test]
fn a_missing_file_is_an_io_error_naming_the_path() {
    let dir = ScratchDir::new("replay_missing");
    let err = replay(&dir, params("absent.csv", &["a"]), Rate::hz(10).unwrap())
        .err()
        .unwrap();
    assert!(
        matches!(&err, BuildError::Io { path, .. } if path.ends_with("absent.csv")),
        "{err}"
    );
    assert!(err.to_string().starts_with("cannot open `"), "{err}");
}

#[test]
fn bad_files_are_refused_with_the_line_at_fault() {
    let cases = [
        (
            "time_s,a\n0,1\n",
            params("data.csv", &["a", "c"]),
            "`DIR/data.csv` has no column `c` (named in `columns`); its columns are `time_s`, `a`",
        ),
        (
            "t,a\n0,1\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` has no column `time_s` (named in `time_column`); its columns are `t`, `a`",
        ),
        (
            "time_s,a\n0,1\n0.1,one\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` line 3, column `a`: `one` is not a finite number",
        ),
        (
            "time_s,a\n0,1\n0.1,\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` line 3, column `a`: `` is not a finite number",
        ),
        (
            "time_s,a\n0,NaN\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` line 2, column `a`: `NaN` is not a finite number",
        ),
        (
            "time_s,a\n0,1\n0.5,2\n0.5,3\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` line 4: time 0.5 s is not after the previous row's 0.5 s; rows must be in strictly increasing time",
        ),
        (
            "time_s,a\n0.2,1\n0.1,2\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` line 3: time 0.1 s is not after the previous row's 0.2 s; rows must be in strictly increasing time",
        ),
        (
            "time_s,a\n-1,1\n",
            params("data.csv", &["a"]),
            "`DIR/data.csv` line 2: time -1 s is negative; the graph timeline starts at 0",
        ),
        ("time_s,a\n", params("data.csv", &["a"]), "`DIR/data.csv` has no data rows"),
    ];
    for (text, p, message) in cases {
        assert_eq!(refusal(text, p), message, "{text:?}");
    }
    let ragged = refusal("time_s,a\n0,1\n0.1,2,3\n", params("data.csv", &["a"]));
    assert!(
        ragged.starts_with("`DIR/data.csv`: CSV error: record 2 (line: 3"),
        "{ragged}"
    );
    let none =
        Harness::from_toml::<CsvReplay>("path = \"x.csv\"\ncolumns = []", Rate::hz(10).unwrap());
    assert_eq!(
        none.err().unwrap().to_string(),
        "param `columns` must name at least one column"
    );
}

#[test]
fn more_columns_than_a_port_may_carry_are_refused_before_the_file_is_read() {
    let columns: Vec<String> = (0..4097).map(|k| format!("\"c{k}\"")).collect();
    let params = format!("path = \"absent.csv\"\ncolumns = [{}]", columns.join(", "));
    let err = Harness::from_toml::<CsvReplay>(&params, Rate::hz(10).unwrap())
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "param `columns` names 4097 columns, more than the 4096 channels a port may have"
    );
}

#[test]
fn a_recording_replays_bit_for_bit() {
    let dir = ScratchDir::new("replay_round_trip");
    let rate = Rate::hz(30).unwrap();
    let rec = CsvRecorderParams {
        path: "take.csv".into(),
        columns: Vec::new(),
        inputs: vec![
            RecordedInput {
                name: "emg".into(),
                columns: vec!["emg0".into(), "emg1".into()],
            },
            RecordedInput {
                name: "angle".into(),
                columns: vec!["elbow_rad".into()],
            },
        ],
        time_column: "time_s".into(),
    };
    let mut env = env_in(&dir, rate);
    env.id = "rec".into();
    let mut recorder = Harness::with_env::<CsvRecorder>(rec, env).unwrap();
    let awkward = [
        0.1,
        -1e-300,
        123456.789,
        std::f64::consts::PI,
        1e20,
        -0.0,
        5e-324,
    ];
    let mut sent = Vec::new();
    for k in 0..60u64 {
        let t = rate.tick_time(k);
        let a = awkward[k as usize % awkward.len()];
        let row = vec![
            a * (k as f64 + 1.0),
            1.0 / (k as f64 + 3.0),
            (k as f64).sqrt() - a,
        ];
        recorder
            .feed("emg", t, &row[..2])
            .unwrap()
            .feed("angle", t, &row[2..])
            .unwrap();
        sent.push((t, row));
    }
    recorder.run_ticks(60).unwrap();
    recorder.finish().unwrap();

    let p = params("take.csv", &["emg0", "emg1", "elbow_rad"]);
    let mut replayed = replay(&dir, p, rate).unwrap();
    replayed.run_ticks(60).unwrap();
    let got = replayed.output("out").unwrap();
    assert_eq!(got.len(), sent.len());
    for ((t_got, v_got), (t_sent, v_sent)) in got.iter().zip(&sent) {
        assert_eq!(t_got, t_sent);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(v_got), bits(v_sent), "at {t_got}");
    }
}
