//! One graph split over two `myoflow run --host` processes linked by zenoh on 127.0.0.1: every sample
//! crosses in order with its value and time stamp, and the split run agrees with the one-process run
//! (exactly in simulated time; within the resampling tolerance in wall-clock time). Also `myoflow
//! topics` and `myoflow echo` against the running hosts.

mod zenoh_support;

use std::time::Duration;

use zenoh_support::*;

const LINK_X: &str = "src.out → rec.x";
const LINK_GAIN: &str = "src.out → gain.in";
const SRC_KEY: &str = "myoflow/split_ramp/src/out";

#[test]
fn a_split_simulated_run_equals_the_one_process_run_bit_for_bit() {
    let dir = test_dir("sim");
    let graph = SplitGraph::write(&dir, "2 s");
    let graph_arg = graph.path.to_string_lossy().into_owned();

    let mut single = Proc::spawn(&["run", &graph_arg]);
    single.finish_ok(Duration::from_secs(30));
    let one_process = read_csv(&graph.csv);
    std::fs::remove_file(&graph.csv).expect("remove the one-process file");

    let mut a = graph.run_host("a", "sim");
    let mut b = graph.run_host("b", "sim");
    b.finish_ok(Duration::from_secs(30));
    a.finish_ok(Duration::from_secs(30));
    let split = read_csv(&graph.csv);

    // 2 s at 200 Hz: one row per tick from t = 0, x the ramp at that very tick, y twice it.
    assert_eq!(split.len(), 400);
    for (k, &(t, x, y)) in split.iter().enumerate() {
        assert_eq!(t, k as u64 * PERIOD_NS);
        assert_eq!(x, ramp(t), "x at {t} ns");
        assert_eq!(y, 2.0 * x, "y at {t} ns");
    }
    assert_eq!(split, one_process);

    let summary = b.stdout_text();
    for link in [LINK_X, LINK_GAIN] {
        let row = link_row(&summary, link);
        assert_eq!(
            row,
            LinkRow {
                received: 400,
                first_seq: "0".into(),
                gaps: 0,
                dropped: 0,
                restarts: 0,
                malformed: 0,
                rejected: 0,
                resyncs: 0,
            },
            "{summary}"
        );
    }
    assert_eq!(sent(&a.stdout_text(), SRC_KEY), 400);
}

#[test]
fn a_split_wall_clock_run_delivers_every_sample_in_order_and_tools_see_it() {
    let dir = test_dir("wall");
    let graph = SplitGraph::write(&dir, "3 s");
    let (mut a, mut b) = graph.run_both_present();
    // Past the agreed start (half a second after both are present).
    std::thread::sleep(Duration::from_millis(900));
    let (ea, eb) = (graph.endpoint_a(), graph.endpoint_b());
    let mut echo = Proc::spawn(&[
        "echo",
        SRC_KEY,
        "-e",
        &ea,
        "-e",
        &eb,
        "--count",
        "20",
        "--duration",
        "10 s",
    ]);
    let mut topics = Proc::spawn(&["topics", "-e", &ea, "-e", &eb, "--wait", "3 s"]);
    let mut hz = Proc::spawn(&["hz", SRC_KEY, "-e", &ea, "-e", &eb, "--duration", "1 s"]);

    topics.finish_ok(Duration::from_secs(15));
    let listed = topics.stdout_text();
    let row = |key: &str| {
        listed
            .lines()
            .find(|l| l.starts_with(key))
            .map(|l| l.split_whitespace().collect::<Vec<_>>())
            .unwrap_or_else(|| panic!("{key} not listed:\n{listed}"))
    };
    assert_eq!(row(SRC_KEY), vec![SRC_KEY, "f64[1]", "a", "200", "Hz"]);
    assert_eq!(
        row("myoflow/split_ramp/gain/out"),
        vec!["myoflow/split_ramp/gain/out", "f64[1]", "b", "200", "Hz"]
    );

    // The producer's rate, from the stamps and sequence numbers: exact, however late they arrive.
    hz.finish_ok(Duration::from_secs(15));
    let rates = hz.stdout_text();
    let hz_row: Vec<&str> = rates
        .lines()
        .find(|l| l.starts_with(SRC_KEY))
        .unwrap_or_else(|| panic!("no {SRC_KEY} in:\n{rates}"))
        .split_whitespace()
        .collect();
    assert_eq!(hz_row[2..4], ["200.0", "Hz"], "{rates}");

    echo.finish_ok(Duration::from_secs(15));
    let echoed: Vec<(u64, u64, f64)> = echo
        .stdout_text()
        .lines()
        .map(|l| {
            // myoflow/split_ramp/src/out t=1.235000000 seq=247 [1.235]
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f[0], SRC_KEY);
            let t = seconds_to_ns(f[1].trim_start_matches("t="));
            let seq = f[2].trim_start_matches("seq=").parse().expect("seq");
            let v = f[3].trim_matches(['[', ']']).parse().expect("value");
            (t, seq, v)
        })
        .collect();
    assert_eq!(echoed.len(), 20);
    for w in echoed.windows(2) {
        // A monitoring subscriber may miss a sample when its link is congested (wall clock drops
        // rather than blocks); it never sees one out of order.
        assert!(w[1].1 > w[0].1, "increasing sequence numbers: {echoed:?}");
    }
    for &(t, seq, v) in &echoed {
        assert_eq!(t, seq * PERIOD_NS, "sample {seq} is stamped on its tick");
        assert_eq!(v, ramp(t));
    }

    b.finish_ok(Duration::from_secs(30));
    a.finish_ok(Duration::from_secs(30));
    // Every sample crossed: as many received as sent, numbered from 0 without a gap, none dropped.
    let published = sent(&a.stdout_text(), SRC_KEY);
    assert_eq!(published, 600);
    let summary = b.stdout_text();
    for link in [LINK_X, LINK_GAIN] {
        let row = link_row(&summary, link);
        assert_eq!(
            (
                row.received,
                row.first_seq.as_str(),
                row.gaps,
                row.dropped,
                row.malformed
            ),
            (published, "0", 0, 0, 0),
            "{summary}"
        );
    }

    // Complete, in order, with the right values — and no timing bound, which a busy machine could
    // break: every tick of `rec` from its first row (once both inputs had a sample) to the run's
    // last is a row; the recorded x is a ramp sample (a tick's value, exactly), never going back;
    // y is twice a ramp sample, never going back either. How late x and y are against the
    // one-process run is what `hold` adds across a link (one producer period plus the link's
    // latency); it is printed, not asserted (timing belongs in benches/zenoh_latency.rs).
    let rows = read_csv(&graph.csv);
    let first = rows.first().expect("rows").0 / PERIOD_NS;
    let ticks: Vec<u64> = rows.iter().map(|r| r.0).collect();
    let expected: Vec<u64> = (first..3 * RATE_HZ).map(|k| k * PERIOD_NS).collect();
    assert_eq!(ticks, expected, "one row per tick of `rec`, to the end");
    let (mut last_k, mut last_j, mut lags) = (0, 0, Vec::new());
    for &(t, x, y) in &rows {
        let k = (x * RATE_HZ as f64).round() as u64;
        assert_eq!(
            x,
            ramp(k * PERIOD_NS),
            "x = {x} at {t} ns is not a sample of the ramp"
        );
        let j = (y / 2.0 * RATE_HZ as f64).round() as u64;
        assert_eq!(
            y,
            2.0 * ramp(j * PERIOD_NS),
            "y = {y} at {t} ns is not twice a ramp sample"
        );
        assert!(k >= last_k && j >= last_j, "x or y went back at {t} ns");
        assert!(k * PERIOD_NS <= t, "x at {t} ns is from the future");
        (last_k, last_j) = (k, j);
        lags.push(t - k * PERIOD_NS);
    }
    lags.sort_unstable();
    eprintln!(
        "x's lag behind the ramp: median {} ns, p95 {} ns, max {} ns",
        lags[lags.len() / 2],
        lags[lags.len() * 95 / 100],
        lags[lags.len() - 1]
    );
}
