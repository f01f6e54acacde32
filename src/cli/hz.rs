//! `myoflow hz KEY`: how often a topic publishes, like `ros2 topic hz` — from the samples' own
//! stamps (the graph's timeline, exact) and from their arrival here (what the network adds).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::Args;
use myoflow_engine::transport::zenoh::tools;
use myoflow_engine::transport::zenoh::wire::Kind;
use myoflow_engine::Span;

use super::topics::NetArgs;

#[derive(Debug, Args)]
pub struct HzArgs {
    /// A topic key, `myoflow/<graph>/<component>/<port>`, or a key expression (`myoflow/teleop/**`).
    pub key: String,
    #[command(flatten)]
    pub net: NetArgs,
    /// How long to listen before printing and exiting, e.g. "5 s".
    #[arg(long, value_name = "SPAN", default_value = "5 s")]
    pub duration: Span,
}

/// What arrived on one key.
#[derive(Debug, Default)]
struct Arrivals {
    /// (stamp ns, seq, arrival instant) of every sample, in arrival order.
    samples: Vec<(u64, u64, Instant)>,
}

/// The statistics of one key's samples.
#[derive(Debug, PartialEq)]
pub struct HzLine {
    pub samples: usize,
    /// The producer's rate: sequence numbers over the stamp span between the first and last sample
    /// (exact, whatever this subscriber missed), Hz.
    pub rate_hz: Option<f64>,
    /// Standard deviation of the intervals between arrivals, s.
    pub arrival_jitter_s: Option<f64>,
    /// Missing sequence numbers between the first and last sample.
    pub gaps: u64,
}

/// The statistics of `samples`: (stamp ns, seq, arrival offset s) each.
pub fn stats(samples: &[(u64, u64, f64)]) -> HzLine {
    let n = samples.len();
    let rate_hz = match (samples.first(), samples.last()) {
        (Some(a), Some(b)) if b.0 > a.0 && b.1 > a.1 => {
            Some((b.1 - a.1) as f64 * 1e9 / (b.0 - a.0) as f64)
        }
        _ => None,
    };
    let intervals: Vec<f64> = samples.windows(2).map(|w| w[1].2 - w[0].2).collect();
    let arrival_jitter_s = (intervals.len() > 1).then(|| {
        let mean = intervals.iter().sum::<f64>() / intervals.len() as f64;
        let var =
            intervals.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / intervals.len() as f64;
        var.sqrt()
    });
    let gaps = match (samples.first(), samples.last()) {
        (Some(a), Some(b)) if b.1 >= a.1 => (b.1 - a.1 + 1).saturating_sub(n as u64),
        _ => 0,
    };
    HzLine {
        samples: n,
        rate_hz,
        arrival_jitter_s,
        gaps,
    }
}

/// At most this many samples are kept per key (the oldest are dropped beyond it).
const MAX_SAMPLES: usize = 1_000_000;

pub fn hz(args: HzArgs) -> anyhow::Result<()> {
    let session = tools::open(&args.net.endpoints())?;
    let seen: Arc<Mutex<BTreeMap<String, Arrivals>>> = Arc::default();
    let sink = seen.clone();
    let _subscriber = tools::subscribe(&session, &args.key, move |key, frame| {
        let Ok(f) = frame else { return };
        if f.kind != Kind::Sample {
            return;
        }
        if let Ok(mut seen) = sink.lock() {
            let a = seen.entry(key.to_string()).or_default();
            if a.samples.len() < MAX_SAMPLES {
                a.samples.push((f.stamp.as_nanos(), f.seq, Instant::now()));
            }
        }
    })?;
    eprintln!("listening on {} for {}", args.key, args.duration);
    let began = Instant::now();
    std::thread::sleep(args.duration.as_std().min(Duration::from_secs(24 * 3600)));
    let seen = seen
        .lock()
        .map_err(|_| anyhow::anyhow!("the subscriber panicked"))?;
    if seen.is_empty() {
        println!("no samples on {} in {}", args.key, args.duration);
    }
    println!(
        "{:<50} {:>9} {:>12} {:>14} {:>6}",
        "key", "samples", "rate", "jitter", "gaps"
    );
    for (key, a) in seen.iter() {
        let s: Vec<(u64, u64, f64)> = a
            .samples
            .iter()
            .map(|&(t, q, at)| (t, q, at.saturating_duration_since(began).as_secs_f64()))
            .collect();
        let l = stats(&s);
        println!(
            "{key:<50} {:>9} {:>12} {:>14} {:>6}",
            l.samples,
            l.rate_hz.map_or("-".into(), |r| format!("{r:.1} Hz")),
            l.arrival_jitter_s
                .map_or("-".into(), |j| format!("{:.3} ms", j * 1e3)),
            l.gaps
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_comes_from_the_stamps_and_gaps_from_the_sequence_numbers() {
        // 200 Hz, sample 3 missing, arrivals uneven.
        let s = [
            (0, 0, 0.0),
            (5_000_000, 1, 0.010),
            (10_000_000, 2, 0.011),
            (20_000_000, 4, 0.030),
        ];
        let l = stats(&s);
        assert_eq!(l.samples, 4);
        assert_eq!(l.rate_hz, Some(200.0)); // 4 sequence steps over 20 ms, the missing one included
        assert_eq!(l.gaps, 1);
        assert!(l.arrival_jitter_s.unwrap() > 0.0);
        assert_eq!(stats(&[]).rate_hz, None);
    }
}
