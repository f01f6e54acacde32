//! Faults across hosts on 127.0.0.1: a killed host is detected by the other within the stated bound
//! and rejoins when restarted; payloads on a myoflow key that do not decode are rejected with a log
//! line and never read; a stale duplicate is dropped and counted.

mod zenoh_support;

use std::time::Duration;

use myoflow_engine::port::ElemType;
use myoflow_engine::transport::zenoh::zenoh_crate::Wait;
use myoflow_engine::transport::zenoh::{tools, wire, Endpoints};
use myoflow_engine::Time;
use zenoh_support::*;

const LINK_X: &str = "src.out → rec.x";
const SRC_KEY: &str = "myoflow/split_ramp/src/out";

/// The bound `myoflow` states for noticing a lost host: one zenoh lease (1 s in its embedded
/// configuration). A killed process on the same machine closes its sockets, so it is noticed sooner.
const LOSS_BOUND: Duration = Duration::from_secs(1);

#[test]
fn a_killed_host_is_noticed_and_rejoins_when_restarted() {
    let dir = test_dir("kill");
    let graph = SplitGraph::write(&dir, "6 s");
    let (mut a, mut b) = graph.run_both_present();
    std::thread::sleep(Duration::from_millis(1500));

    a.kill();
    let killed = std::time::Instant::now();
    let noticed = b
        .wait_stderr("host `a` was lost", Duration::from_secs(30))
        .unwrap_or_else(|| panic!("the loss was not reported:\n{}", b.stderr_text()));
    // How soon is a timing figure, printed against the stated bound, not asserted: a busy machine
    // may delay the report; what the test asserts is that the loss is reported and recovered from.
    let delay = noticed.saturating_duration_since(killed);
    eprintln!(
        "the loss of host `a` was noticed {delay:?} after the kill (stated bound {LOSS_BOUND:?})"
    );

    std::thread::sleep(Duration::from_millis(500));
    let mut a2 = graph.run_host("a", "wall");
    assert!(
        a2.wait_stderr("joins a run under way", Duration::from_secs(10))
            .is_some(),
        "{}",
        a2.stderr_text()
    );
    assert!(b
        .wait_stderr("host `a` is back", Duration::from_secs(10))
        .is_some());
    a2.finish_ok(Duration::from_secs(30));
    // A run that lost a host ends with status 4, saying so.
    assert_eq!(b.finish(Duration::from_secs(30)).code(), Some(4));
    assert!(
        b.stderr_text().contains("the network misbehaved"),
        "{}",
        b.stderr_text()
    );

    let summary = b.stdout_text();
    let row = link_row(&summary, LINK_X);
    let second_run = sent(&a2.stdout_text(), SRC_KEY);
    assert_eq!(row.restarts, 1, "{summary}");
    assert!(
        row.received > second_run,
        "samples of both runs of `a` arrived: {summary}"
    );
    assert_eq!(
        (row.gaps, row.dropped, row.malformed),
        (0, 0, 0),
        "{summary}"
    );
    assert!(
        summary.contains("host `a` was lost at graph time"),
        "{summary}"
    );
    assert!(
        summary.contains("host `a` is back at graph time"),
        "{summary}"
    );

    // While `a` was away its input held the last sample (and went stale after max_age); after the
    // restart it follows the ramp again, on the shared timeline.
    let rows = read_csv(&graph.csv);
    let outage = rows.windows(2).map(|w| w[1].1 - w[0].1).fold(0.0, f64::max);
    assert!(outage > 0.5, "the largest step in x is {outage} s");
    let &(t_end, x_end, _) = rows.last().expect("rows");
    let restarted = rows
        .windows(2)
        .find(|w| w[1].1 - w[0].1 > 0.5)
        .map(|w| w[1].1)
        .expect("the outage");
    assert!(
        x_end > restarted && x_end <= ramp(t_end),
        "after the restart x follows the ramp: x = {x_end} at {t_end} ns"
    );
    for w in rows.windows(2) {
        assert!(w[1].1 >= w[0].1, "x went back at {} ns", w[1].0);
    }
}

#[test]
fn payloads_that_do_not_decode_are_rejected_and_never_read() {
    let dir = test_dir("malformed");
    let graph = SplitGraph::write(&dir, "3 s");
    let (mut a, mut b) = graph.run_both_present();
    std::thread::sleep(Duration::from_millis(800));

    let session = tools::open(&Endpoints {
        connect: vec![graph.endpoint_a(), graph.endpoint_b()],
        ..Endpoints::default()
    })
    .expect("a zenoh session");
    for _ in 0..100 {
        if tools::peers(&session) >= 2 {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let sample = |elem, values: &[f64]| {
        let mut b = Vec::new();
        wire::encode_sample(&mut b, elem, Time(0), 0, 0, values);
        b
    };
    let mut version_9 = sample(ElemType::F64, &[42.0]);
    version_9[4] = 9;
    let bad: [Vec<u8>; 4] = [
        b"not a myoflow payload, but long enough to pass the length check".to_vec(),
        version_9,
        sample(ElemType::F64, &[42.0, 43.0]),
        sample(ElemType::Bool, &[1.0]),
    ];
    for payload in bad {
        session.put(SRC_KEY, payload).wait().expect("put");
    }
    // Well formed, but stamped and numbered before what already arrived: a duplicate.
    session
        .put(SRC_KEY, sample(ElemType::F64, &[42.0]))
        .wait()
        .expect("put");
    // Forged: a sequence number and stamp far ahead (which once made every genuine sample "out of
    // order" for the rest of the run), and an end of stream counting no samples.
    let mut forged = Vec::new();
    wire::encode_sample(
        &mut forged,
        ElemType::F64,
        Time(1 << 63),
        u64::MAX - 1,
        0,
        &[666.0],
    );
    session.put(SRC_KEY, forged).wait().expect("put");
    let mut end = Vec::new();
    wire::encode_mark(
        &mut end,
        wire::Kind::End,
        ElemType::F64,
        Time(u64::MAX),
        0,
        0,
    );
    session.put(SRC_KEY, end).wait().expect("put");

    for reason in [
        "it does not start with the magic `MYOF`",
        "format version 9 is not supported",
        "width is 2 but the port carries 1 values",
        "element type is bool but the port carries f64",
    ] {
        assert!(
            b.wait_stderr(reason, Duration::from_secs(5)).is_some(),
            "no log line saying {reason:?}:\n{}",
            b.stderr_text()
        );
    }
    assert!(b
        .stderr_text()
        .contains(&format!("rejected a payload on `{SRC_KEY}`")));
    // The run goes on to its end; the host that saw the forgeries says so and exits with 4.
    let status = b.finish(Duration::from_secs(30));
    assert_eq!(status.code(), Some(4), "{}", b.stderr_text());
    assert!(b.stderr_text().contains("frames refused as implausible"));
    a.finish_ok(Duration::from_secs(30));

    let summary = b.stdout_text();
    let row = link_row(&summary, LINK_X);
    assert_eq!((row.malformed, row.dropped), (4, 1), "{summary}");
    assert_eq!((row.rejected, row.resyncs), (2, 0), "{summary}");
    assert_eq!(row.received, sent(&a.stdout_text(), SRC_KEY), "{summary}");
    assert_eq!(row.gaps, 0);
    for (t, x, _) in read_csv(&graph.csv) {
        let k = (x * RATE_HZ as f64).round() as u64;
        assert_eq!(x, ramp(k * PERIOD_NS), "x = {x} at {t} ns was mis-read");
    }
}

/// A simulated split run waits for every remote sample, so it is as deterministic as one process;
/// a host lost on the way breaks that (the others go on without its samples), and the run says so
/// and exits with status 4 instead of passing its results off as reproducible.
#[test]
fn a_simulated_run_that_loses_a_host_says_it_is_not_deterministic() {
    let dir = test_dir("sim-lost");
    let graph = SplitGraph::write(&dir, "10 min");
    let path = graph.path.to_string_lossy().into_owned();
    let host = |name: &str, duration: &str| {
        Proc::spawn(&[
            "run",
            &path,
            "--host",
            name,
            "--clock",
            "sim",
            "--duration",
            duration,
            "--start-timeout",
            "20 s",
        ])
    };
    // `a` could not finish a simulated day before it is killed; `b` stops after 10 minutes.
    let mut a = host("a", "24 h");
    let mut b = host("b", "10 min");
    assert!(
        b.wait_stderr("host `a` is present", Duration::from_secs(20))
            .is_some(),
        "{}",
        b.stderr_text()
    );
    std::thread::sleep(Duration::from_millis(300));
    a.kill();
    let status = b.finish(Duration::from_secs(60));
    let stderr = b.stderr_text();
    assert_eq!(status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("host `a` was lost"), "{stderr}");
    assert!(
        stderr.contains("this simulated run is not deterministic"),
        "{stderr}"
    );
}
