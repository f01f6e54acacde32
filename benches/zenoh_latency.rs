//! One-way latency of a myoflow cross-host link against raw zenoh publish/subscribe, between the same
//! two processes, with the same payload size and publisher QoS, interleaved in one run.
//!
//! `cargo bench --bench zenoh_latency [-- --width 8 --samples 5000 --rate-hz 1000 --express 0]`
//!
//! Both publishers drop on congestion, as a wall-clock myoflow host does, and batch only under
//! back-pressure (`--express 1`: never batch), myoflow's default.
//!
//! This process publishes; it starts a copy of itself (`--subscriber PORT`) that subscribes. Every
//! tick it sends one raw zenoh sample (a `Vec<u8>` of the myoflow payload's length, the send time in
//! its bytes 32..40, `put` on a publisher) and one sample through a myoflow link (`ZenohOutbound::send`:
//! encode the header and values, `put`), alternating which goes first. The subscriber records, for
//! each, the time from the send to its callback having the sample — raw: read the send time; myoflow:
//! decode and check the whole payload, count the sequence number, queue the sample for the consumer's
//! tick. Both processes run on this machine, so their clocks agree. Prints p50/p99 of both and the
//! ratio of the p50s.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use myoflow_engine::signal::LinkBuffer;
use myoflow_engine::transport::zenoh::zenoh_crate::qos::CongestionControl;
use myoflow_engine::transport::zenoh::zenoh_crate::Wait;
use myoflow_engine::transport::zenoh::{
    declare_inbound, tools, unix_now_ns, wire, Endpoints, TopicOut, ZenohOutbound,
};
use myoflow_engine::transport::{Inbound, Outbound, Topic};
use myoflow_engine::{ElemType, PortType, Rate, Time};
use myoflow_engine::{Histogram, Percentiles};

const RAW_KEY: &str = "bench/raw";
const LINK_KEY: &str = "myoflow/bench/src/out";

fn arg(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn topic(width: usize) -> Topic {
    Topic {
        key: LINK_KEY.into(),
        component: "src".into(),
        port: "out".into(),
        ty: PortType {
            elem: ElemType::F64,
            width,
        },
        rate: Rate::hz(1000).unwrap(),
        channels: Vec::new(),
        unit: String::new(),
        linked: true,
    }
}

fn histogram() -> Histogram {
    Histogram::new()
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1000.0
}

/// The subscribing process: prints `ready`, then on `report` its two latency summaries.
fn subscriber(port: u16, width: usize) {
    let session = tools::open(&Endpoints {
        listen: vec![format!("tcp/127.0.0.1:{port}")],
        ..Endpoints::default()
    })
    .expect("subscriber session");
    let raw = Arc::new(Mutex::new(histogram()));
    let r = raw.clone();
    let _raw_sub = session
        .declare_subscriber(RAW_KEY)
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            let sent = u64::from_le_bytes(bytes[32..40].try_into().expect("8 bytes"));
            let latency = unix_now_ns().saturating_sub(sent);
            if let Ok(mut h) = r.lock() {
                h.record(latency);
            }
        })
        .wait()
        .expect("raw subscriber");
    let present = Arc::new(AtomicBool::new(true));
    let (mut inbound, stats) =
        declare_inbound(&session, &topic(width), "bench", "publisher", present).expect("link");
    // The consumer's tick loop: drain the link every millisecond, as a 1 kHz component would.
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let drain = std::thread::spawn(move || {
        let mut buf = LinkBuffer::new(width, 128);
        while !s.load(std::sync::atomic::Ordering::Relaxed) {
            let _ = inbound.sync(&mut buf, Time(u64::MAX), false, &AtomicBool::new(false));
            std::thread::sleep(Duration::from_millis(1));
        }
    });
    println!("ready");
    let mut line = String::new();
    let _ = std::io::stdin().read_line(&mut line);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = drain.join();
    let raw = Percentiles::of(&raw.lock().expect("raw"));
    let link = stats.lock().expect("link stats");
    let myoflow = Percentiles::of(&link.latency_ns);
    println!("raw {} {} {}", raw.p50, raw.p99, raw.max);
    println!("myoflow {} {} {}", myoflow.p50, myoflow.p99, myoflow.max);
    println!(
        "myoflow-counts {} {} {}",
        link.received, link.gaps, link.malformed
    );
}

fn main() {
    let width = arg("--width", 8) as usize;
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--subscriber") {
        let port = args
            .get(i + 1)
            .and_then(|p| p.parse().ok())
            .expect("a port");
        subscriber(port, width);
        return;
    }
    let samples = arg("--samples", 5000);
    let express = arg("--express", 0) == 1;
    let rate_hz = arg("--rate-hz", 1000);
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port");
    let mut child = Command::new(std::env::current_exe().expect("this program"))
        .args([
            "--subscriber",
            &port.to_string(),
            "--width",
            &width.to_string(),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the subscriber");
    let mut out = BufReader::new(child.stdout.take().expect("piped"));
    let mut line = String::new();
    out.read_line(&mut line).expect("ready");
    assert_eq!(line.trim(), "ready");

    let session = tools::open(&Endpoints {
        connect: vec![format!("tcp/127.0.0.1:{port}")],
        ..Endpoints::default()
    })
    .expect("publisher session");
    let raw_pub = session
        .declare_publisher(RAW_KEY)
        .congestion_control(CongestionControl::Drop)
        .express(express)
        .wait()
        .expect("raw publisher");
    let shared = TopicOut::new(topic(width));
    shared
        .declare(&session, false, express)
        .expect("myoflow publisher");
    let mut link = ZenohOutbound::new(shared.clone());
    let deadline = Instant::now() + Duration::from_secs(10);
    while !(shared.is_matched() && raw_pub.matching_status().wait().is_ok_and(|s| s.matching())) {
        assert!(Instant::now() < deadline, "the subscriber never matched");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(200));

    let len = wire::sample_len(width);
    let values: Vec<f64> = (0..width).map(|c| c as f64 * 0.5).collect();
    let period = Duration::from_nanos(1_000_000_000 / rate_hz);
    let start = Instant::now();
    let send_raw = || {
        let mut payload = vec![0u8; len];
        payload[32..40].copy_from_slice(&unix_now_ns().to_le_bytes());
        raw_pub.put(payload).wait().expect("raw put");
    };
    for k in 0..samples {
        let t = Time(k * period.as_nanos() as u64);
        if k % 2 == 0 {
            send_raw();
            link.send(t, &values).expect("myoflow send");
        } else {
            link.send(t, &values).expect("myoflow send");
            send_raw();
        }
        let next = start + period * (k as u32 + 1);
        while Instant::now() < next {
            std::thread::sleep(next.saturating_duration_since(Instant::now()).min(period));
        }
    }
    std::thread::sleep(Duration::from_millis(300));
    let mut stdin = child.stdin.take().expect("piped");
    writeln!(stdin, "report").expect("ask for the report");
    let mut report = String::new();
    for _ in 0..3 {
        line.clear();
        out.read_line(&mut line).expect("report line");
        report.push_str(&line);
    }
    let _ = child.wait();
    let field = |name: &str, i: usize| -> u64 {
        report
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .and_then(|l| l.split_whitespace().nth(i))
            .and_then(|v| v.parse().ok())
            .expect("a report field")
    };
    let (raw50, raw99, my50, my99) = (
        field("raw", 1),
        field("raw", 2),
        field("myoflow", 1),
        field("myoflow", 2),
    );
    println!(
        "one-way latency, {samples} samples at {rate_hz} Hz, payload {len} bytes ({width} f64 + 40-byte header), express = {express}:"
    );
    println!(
        "  raw zenoh pub/sub   p50 {:8.1} us   p99 {:8.1} us",
        us(raw50),
        us(raw99)
    );
    println!(
        "  myoflow link        p50 {:8.1} us   p99 {:8.1} us",
        us(my50),
        us(my99)
    );
    println!(
        "  myoflow / raw       p50 {:.3}   p99 {:.3}   (link received {}, gaps {}, malformed {})",
        my50 as f64 / raw50 as f64,
        my99 as f64 / raw99 as f64,
        field("myoflow-counts", 1),
        field("myoflow-counts", 2),
        field("myoflow-counts", 3)
    );
}
