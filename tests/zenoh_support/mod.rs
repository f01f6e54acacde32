//! What the zenoh integration tests share: a small split graph, `myoflow` processes that are killed
//! when dropped, and readers of their output. Everything stays on 127.0.0.1 with explicit endpoints
//! (so multicast scouting is off) and every wait is bounded.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub const MYOFLOW: &str = env!("CARGO_BIN_EXE_myoflow");

/// A TCP port free on 127.0.0.1 right now (the OS picks it; the tests use it moments later).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

/// A fresh directory for one test's files.
pub fn test_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("zenoh-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create the test directory");
    dir
}

/// The split graph of the tests: on host `a` a 200 Hz ramp `src` (value = graph time in seconds);
/// on host `b` `gain` (×2) of it and a recorder of the ramp as received (`x`) and of the gain (`y`).
pub struct SplitGraph {
    pub path: PathBuf,
    pub csv: PathBuf,
    pub port_a: u16,
    pub port_b: u16,
}

pub const GRAPH_NAME: &str = "split_ramp";
pub const RATE_HZ: u64 = 200;
pub const PERIOD_NS: u64 = 1_000_000_000 / RATE_HZ;

impl SplitGraph {
    pub fn write(dir: &Path, duration: &str) -> SplitGraph {
        let (port_a, port_b) = (free_port(), free_port());
        let text = format!(
            r#"[graph]
name = "{GRAPH_NAME}"
duration = "{duration}"

[hosts.a]
listen = ["tcp/127.0.0.1:{port_a}"]

[hosts.b]
listen = ["tcp/127.0.0.1:{port_b}"]
connect = ["tcp/127.0.0.1:{port_a}"]

[components.src]
kind = "source.signal"
rate = "{RATE_HZ} Hz"
host = "a"
params = {{ waveform = "ramp", slope = 1.0 }}

[components.gain]
kind = "math.gain"
rate = "{RATE_HZ} Hz"
host = "b"
params = {{ gain = 2.0 }}
inputs.in = {{ from = "src.out", max_age = "50 ms" }}

[components.rec]
kind = "sink.csv_recorder"
rate = "{RATE_HZ} Hz"
host = "b"
params = {{ path = "out.csv", inputs = [{{ name = "x", columns = ["x"] }}, {{ name = "y", columns = ["y"] }}] }}
inputs.x = "src.out"
inputs.y = "gain.out"
"#
        );
        let path = dir.join("split.toml");
        std::fs::write(&path, text).expect("write the graph");
        SplitGraph {
            path,
            csv: dir.join("out.csv"),
            port_a,
            port_b,
        }
    }

    pub fn endpoint_a(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port_a)
    }
    pub fn endpoint_b(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port_b)
    }

    /// `myoflow run GRAPH --host NAME --clock CLOCK`.
    /// Host `host` in `clock` time. A busy machine may make a wall-clock run late; these tests check
    /// what arrives, not timing, so no lateness fails the run.
    pub fn run_host(&self, host: &str, clock: &str) -> Proc {
        let graph = self.path.to_string_lossy().into_owned();
        Proc::spawn(&[
            "run",
            &graph,
            "--host",
            host,
            "--clock",
            clock,
            "--start-timeout",
            "20 s",
            "--max-overruns",
            "100",
            "--max-lateness",
            "1 h",
        ])
    }

    /// Both hosts in wall-clock time, returned once `b` has seen `a` (at most 20 s).
    pub fn run_both_present(&self) -> (Proc, Proc) {
        let (a, b) = (self.run_host("a", "wall"), self.run_host("b", "wall"));
        assert!(
            b.wait_stderr("host `a` is present", Duration::from_secs(20))
                .is_some(),
            "{}",
            b.stderr_text()
        );
        (a, b)
    }
}

/// One row of the recorder's file: graph time in ns (exact), then the values.
pub fn read_csv(path: &Path) -> Vec<(u64, f64, f64)> {
    let text = std::fs::read_to_string(path).expect("the recorder's file");
    text.lines()
        .skip(1)
        .map(|line| {
            let cols: Vec<&str> = line.split(',').collect();
            (
                seconds_to_ns(cols[0]),
                cols[1].parse().expect("x"),
                cols[2].parse().expect("y"),
            )
        })
        .collect()
}

/// "0.035" → 35 000 000, exactly.
pub fn seconds_to_ns(s: &str) -> u64 {
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    let frac = format!("{frac:0<9}");
    int.parse::<u64>().expect("seconds") * 1_000_000_000 + frac[..9].parse::<u64>().expect("ns")
}

/// The ramp's value at graph time `ns`, as `source.signal` computes it (whole ns / 1e9).
pub fn ramp(ns: u64) -> f64 {
    ns as f64 / 1e9
}

/// Lines a process printed, each with when it was read.
type Lines = Arc<Mutex<Vec<(Instant, String)>>>;

/// A `myoflow` process, killed when dropped.
pub struct Proc {
    child: Child,
    pub stdout: Lines,
    pub stderr: Lines,
}

fn collect(stream: impl std::io::Read + Send + 'static, lines: Lines) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            if let Ok(mut l) = lines.lock() {
                l.push((Instant::now(), line));
            }
        }
    });
}

impl Proc {
    pub fn spawn(args: &[&str]) -> Proc {
        let mut child = Command::new(MYOFLOW)
            .args(args)
            .env("MYOFLOW_LOG", "warn,myoflow_engine=info")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start myoflow");
        let (stdout, stderr) = (Lines::default(), Lines::default());
        collect(child.stdout.take().expect("piped"), stdout.clone());
        collect(child.stderr.take().expect("piped"), stderr.clone());
        Proc {
            child,
            stdout,
            stderr,
        }
    }

    /// When a line of stderr containing `text` was read, waiting at most `timeout` for it.
    pub fn wait_stderr(&self, text: &str, timeout: Duration) -> Option<Instant> {
        wait_line(&self.stderr, text, timeout)
    }
    pub fn wait_stdout(&self, text: &str, timeout: Duration) -> Option<Instant> {
        wait_line(&self.stdout, text, timeout)
    }

    /// Waits for the process to exit (at most `timeout`, then kills it).
    pub fn finish(&mut self, timeout: Duration) -> ExitStatus {
        let until = Instant::now() + timeout;
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                // Let the readers drain the pipes.
                std::thread::sleep(Duration::from_millis(100));
                return status;
            }
            if Instant::now() > until {
                let _ = self.child.kill();
                panic!(
                    "myoflow did not finish within {timeout:?}; stderr:\n{}",
                    self.stderr_text()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits for the process to exit (at most `timeout`) and asserts that it succeeded, showing its
    /// stderr when it did not.
    pub fn finish_ok(&mut self, timeout: Duration) {
        let status = self.finish(timeout);
        assert!(
            status.success(),
            "myoflow exited with {status}:\n{}",
            self.stderr_text()
        );
    }

    /// Sends signal `sig` (`INT`, `TERM`, `KILL`) to the process.
    pub fn signal(&self, sig: &str) {
        let sent = Command::new("kill")
            .args([format!("-{sig}"), self.child.id().to_string()])
            .status()
            .expect("run kill");
        assert!(sent.success(), "kill -{sig} failed");
    }

    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    pub fn stdout_text(&self) -> String {
        text(&self.stdout)
    }
    pub fn stderr_text(&self) -> String {
        text(&self.stderr)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn text(lines: &Lines) -> String {
    lines
        .lock()
        .map(|l| {
            l.iter()
                .map(|(_, s)| s.as_str())
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default()
}

fn wait_line(lines: &Lines, text: &str, timeout: Duration) -> Option<Instant> {
    let until = Instant::now() + timeout;
    loop {
        if let Ok(l) = lines.lock() {
            if let Some((at, _)) = l.iter().find(|(_, s)| s.contains(text)) {
                return Some(*at);
            }
        }
        if Instant::now() > until {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A link's row of the `cross-host links` table in `run`'s summary.
#[derive(Debug, PartialEq)]
pub struct LinkRow {
    pub received: u64,
    pub first_seq: String,
    pub gaps: u64,
    pub dropped: u64,
    pub restarts: u64,
    pub malformed: u64,
    pub rejected: u64,
    pub resyncs: u64,
}

/// The row of link `link` (e.g. `src.out → rec.x`) in a summary.
pub fn link_row(summary: &str, link: &str) -> LinkRow {
    let line = summary
        .lines()
        .find(|l| l.starts_with(link))
        .unwrap_or_else(|| panic!("no row for {link} in:\n{summary}"));
    let cols: Vec<&str> = line[link.len()..].split_whitespace().collect();
    let n = |i: usize| cols[i].parse::<u64>().expect("a count");
    LinkRow {
        received: n(1),
        first_seq: cols[2].to_string(),
        gaps: n(3),
        dropped: n(4),
        restarts: n(5),
        malformed: n(6),
        rejected: n(7),
        resyncs: n(8),
    }
}

/// The `sent` count of `key` in a host's `topics published` table.
pub fn sent(summary: &str, key: &str) -> u64 {
    let line = summary
        .lines()
        .find(|l| l.split_whitespace().next() == Some(key))
        .unwrap_or_else(|| panic!("no row for {key} in:\n{summary}"));
    line.split_whitespace()
        .nth(1)
        .and_then(|n| n.parse().ok())
        .expect("a count")
}

/// The graph time, in seconds, at which `log` says `what` (`host `robot` was lost at graph time
/// 2.345 s`, `joins a run under way at graph time 2.5 s`).
pub fn graph_time_of(log: &str, what: &str) -> f64 {
    let line = log
        .lines()
        .find(|l| l.contains(what))
        .unwrap_or_else(|| panic!("no `{what}` in:\n{log}"));
    let (_, after) = line.split_once("graph time ").expect("a graph time");
    let number: String = after
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    number.parse().expect("seconds")
}
