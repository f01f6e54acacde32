//! Recording throughput: the exoskeleton's 16 EMG channels at 2 kHz (60 s of samples) written to
//! MCAP by the recorder `myoflow run --record` uses, against the same samples written as CSV rows
//! (time + 16 values, shortest round-trip decimals, as `sink.csv_recorder` writes them). Prints a
//! table:
//!
//!     cargo bench --bench recording
//!
//! "samples/s" counts port samples (one sample = 16 values); MB/s is the file's size over the time.
//! The MCAP time is from the first sample handed over to the file closed and renamed (the writer
//! thread encodes JSON and compresses lz4 chunks while the producer runs); the CSV time is from the
//! first row to the file flushed. Median of 3 runs each.

use std::collections::BTreeMap;
use std::io::Write;
use std::time::Instant;

use myoflow_components::shared::recording::{Pace, PortInfo, Recorder};
use myoflow_engine::port::ElemType;
use myoflow_engine::Time;

const CHANNELS: usize = 16;
const RATE_HZ: u64 = 2000;
const SECONDS: u64 = 60;

/// The value of channel `ch` at sample `k`: EMG-like, a different decimal every time.
fn value(k: u64, ch: usize) -> f64 {
    let t = k as f64 / RATE_HZ as f64;
    0.05 * (t * (40.0 + ch as f64 * 7.3)).sin() * (1.0 + 0.3 * (t * 1.7).cos())
}

fn mcap_once(dir: &std::path::Path) -> (f64, u64) {
    let path = dir.join("bench.mcap");
    let port = PortInfo {
        component: "person".into(),
        kind: "source.exo_wearer".into(),
        port: "emg".into(),
        elem: ElemType::F64,
        width: CHANNELS,
        rate: (RATE_HZ, 1),
        channels: (1..=CHANNELS).map(|c| format!("ch{c}")).collect(),
        unit: "V".into(),
        doc: "raw EMG".into(),
    };
    let began = Instant::now();
    let recorder = Recorder::start(&path, BTreeMap::new(), &[], vec![port], Pace::Wait).unwrap();
    let mut sink = recorder.port_sink(0);
    let mut row = [0.0; CHANNELS];
    for k in 0..RATE_HZ * SECONDS {
        for (ch, v) in row.iter_mut().enumerate() {
            *v = value(k, ch);
        }
        sink.send(Time(k * 1_000_000_000 / RATE_HZ), &row).unwrap();
    }
    sink.watermark(Time(u64::MAX));
    drop(sink);
    let summary = recorder.finish().unwrap();
    (began.elapsed().as_secs_f64(), summary.bytes)
}

fn csv_once(dir: &std::path::Path) -> (f64, u64) {
    let path = dir.join("bench.csv");
    let began = Instant::now();
    let mut out = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    write!(out, "time_s").unwrap();
    for c in 1..=CHANNELS {
        write!(out, ",ch{c}").unwrap();
    }
    writeln!(out).unwrap();
    for k in 0..RATE_HZ * SECONDS {
        write!(out, "{}", k as f64 / RATE_HZ as f64).unwrap();
        for ch in 0..CHANNELS {
            write!(out, ",{}", value(k, ch)).unwrap();
        }
        writeln!(out).unwrap();
    }
    out.flush().unwrap();
    drop(out);
    (
        began.elapsed().as_secs_f64(),
        std::fs::metadata(&path).unwrap().len(),
    )
}

fn median(mut runs: Vec<(f64, u64)>) -> (f64, u64) {
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    runs[runs.len() / 2]
}

fn main() {
    let dir = std::env::temp_dir().join(format!("myoflow-bench-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let samples = (RATE_HZ * SECONDS) as f64;
    println!("{SECONDS} s of {CHANNELS} channels at {RATE_HZ} Hz ({samples} samples), median of 3");
    println!(
        "{:<28} {:>9} {:>14} {:>9} {:>9}",
        "writer", "time s", "samples/s", "MB", "MB/s"
    );
    for (name, run) in [
        (
            "MCAP (JSON, lz4 chunks)",
            mcap_once as fn(&std::path::Path) -> (f64, u64),
        ),
        ("CSV (BufWriter)", csv_once),
    ] {
        let (secs, bytes) = median((0..3).map(|_| run(&dir)).collect());
        let mb = bytes as f64 / 1e6;
        println!(
            "{name:<28} {secs:>9.3} {:>14.0} {mb:>9.1} {:>9.1}",
            samples / secs,
            mb / secs
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
