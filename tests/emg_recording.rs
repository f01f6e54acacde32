//! The real-recording example (issue 16, item 3) run as the README runs it — `graphs/emg_recording.toml`
//! in sim clock, its files under `out/emg_recording_test/` — and every stage checked against a direct
//! computation from the CSV file, read here with nothing of the replay's: the replayed rows are the
//! file's, the high-pass and the linear envelope are `sosfilt` of them (scipy's, to which
//! `shared::dsp::sos` is tested), the moving RMS is the RMS of the last 40 samples summed afresh, and
//! the statistics table is the features of those series.

use std::path::Path;

use myoflow_components::shared::dsp::sos::{butterworth, sosfilt, PassBand};
use myoflow_engine::{load_str, ClockMode, Plan, Rate, RunOptions, Runtime};

const FILE: &str = "graphs/data/libemg-myo/emg_data_myo.csv";

/// The file's rows, split by hand: CRLF lines of 8 integers, no header.
fn file_rows() -> Vec<Vec<f64>> {
    std::fs::read_to_string(FILE)
        .unwrap()
        .lines()
        .map(|l| {
            l.trim_end_matches('\r')
                .split(',')
                .map(|c| c.parse().unwrap())
                .collect()
        })
        .collect()
}

/// Column `ch` of `rows`.
fn column(rows: &[Vec<f64>], ch: usize) -> Vec<f64> {
    rows.iter().map(|r| r[ch]).collect()
}

struct Run {
    emg: Vec<(myoflow_engine::Time, Vec<f64>)>,
    highpass: Vec<Vec<f64>>,
    envelope: Vec<Vec<f64>>,
    rms: Vec<Vec<f64>>,
    table: String,
}

fn run() -> Run {
    let path = Path::new("graphs/emg_recording.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("{out}", "../out/emg_recording_test");
    let registry = myoflow_components::builtin_registry();
    let graph = load_str(&text, path, &registry).unwrap_or_else(|e| panic!("{e}"));
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    let taps: Vec<_> = ["myo.emg", "highpass.out", "envelope.out", "rms.out"]
        .iter()
        .map(|p| rt.tap(p).unwrap())
        .collect();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap();
    let values = |k: usize| taps[k].samples().into_iter().map(|(_, v)| v).collect();
    Run {
        emg: taps[0].samples(),
        highpass: values(1),
        envelope: values(2),
        rms: values(3),
        table: std::fs::read_to_string("out/emg_recording_test/channel_stats.csv").unwrap(),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

#[test]
fn the_recording_is_conditioned_and_summarised_as_a_direct_computation_gives() {
    let rows = file_rows();
    assert_eq!((rows.len(), rows[0].len()), (500, 8));
    let r = run();
    // Every row once, at k/200 s, exactly as written; nothing after the last.
    let rate = Rate::hz(200).unwrap();
    assert_eq!(r.emg.len(), 500);
    for (k, (t, v)) in r.emg.iter().enumerate() {
        assert_eq!((*t, v), (rate.tick_time(k as u64), &rows[k]));
    }
    let high = butterworth(4, 20.0, 200.0, PassBand::High).unwrap();
    let low = butterworth(2, 5.0, 200.0, PassBand::Low).unwrap();
    let table: Vec<Vec<&str>> = r
        .table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(table.len(), 8);
    for (ch, row) in table.iter().enumerate() {
        let raw = column(&rows, ch);
        let x = sosfilt(&high, &raw);
        let rectified: Vec<f64> = x.iter().map(|v| v.abs()).collect();
        let envelope = sosfilt(&low, &rectified);
        assert_eq!(column(&r.highpass, ch), x, "ch{}", ch + 1);
        assert_eq!(column(&r.envelope, ch), envelope, "ch{}", ch + 1);
        let rms: Vec<f64> = (0..500usize)
            .map(|k| {
                let w = &x[k.saturating_sub(39)..=k];
                (w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64).sqrt()
            })
            .collect();
        for (k, (got, want)) in column(&r.rms, ch).iter().zip(&rms).enumerate() {
            assert!(
                close(*got, *want),
                "ch{} rms at {k}: {got} vs {want}",
                ch + 1
            );
        }
        check_row(row, ch, &raw, &x, &envelope, &rms);
    }
}

/// The table's row `row` for channel `ch` against the features of the direct series.
fn check_row(row: &[&str], ch: usize, raw: &[f64], x: &[f64], envelope: &[f64], rms: &[f64]) {
    let n = x.len() as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max);
    let peak_k = (0..rms.len()).fold(0, |b, k| if rms[k] > rms[b] { k } else { b });
    let want = [
        mean(raw),
        raw.iter().copied().fold(f64::MAX, f64::min),
        max(raw),
        (x.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
        x.iter().map(|v| v.abs()).sum::<f64>() / n,
        x.windows(2).map(|w| (w[1] - w[0]).abs()).sum(),
        x.windows(2).filter(|w| w[0] * w[1] < 0.0).count() as f64,
        mean(envelope),
        max(envelope),
        mean(rms),
        max(rms),
        peak_k as f64 * 0.005,
    ];
    assert_eq!((row[0], row[1]), (format!("ch{}", ch + 1).as_str(), "500"));
    for (j, (got, want)) in row[2..].iter().zip(want).enumerate() {
        let got: f64 = got.parse().unwrap();
        assert!(
            close(got, want),
            "ch{} column {}: {got} vs {want}",
            ch + 1,
            j + 2
        );
    }
}
