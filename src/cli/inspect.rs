//! `myoflow inspect FILE.mcap`: one line per recorded port — samples, rate, start and end, gaps.

use std::path::PathBuf;

use myoflow_components::shared::recording::{RecordedPort, Recording};
use serde::Serialize;

#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The recording (`myoflow run --record`).
    pub recording: PathBuf,
}

/// What `inspect` says of one port.
#[derive(Debug, Serialize)]
struct PortLine {
    topic: String,
    kind: String,
    elem: String,
    width: usize,
    /// The recorded component's rate, Hz.
    component_rate_hz: f64,
    samples: usize,
    start_s: Option<f64>,
    end_s: Option<f64>,
    /// The port's own publishing rate: 1 / the median interval between samples.
    rate_hz: Option<f64>,
    /// Intervals longer than 1.5 × the median interval.
    gaps: usize,
    /// The longest interval, s.
    longest_gap_s: Option<f64>,
    channels: Vec<String>,
    unit: String,
}

fn line(p: &RecordedPort) -> PortLine {
    let s = |ns: u64| ns as f64 * 1e-9;
    let mut intervals: Vec<u64> = p
        .times
        .windows(2)
        .map(|w| w[1].saturating_sub(w[0]))
        .collect();
    let longest = intervals.iter().copied().max();
    intervals.sort_unstable();
    let median = intervals.get(intervals.len() / 2).copied();
    let gaps = median.map_or(0, |m| {
        intervals
            .iter()
            .filter(|&&d| d as f64 > 1.5 * m as f64)
            .count()
    });
    let (n, d) = p.info.rate;
    PortLine {
        topic: p.info.topic(),
        kind: p.info.kind.clone(),
        elem: p.info.elem.to_string(),
        width: p.info.width,
        component_rate_hz: n as f64 / d as f64,
        samples: p.len(),
        start_s: p.times.first().map(|&t| s(t)),
        end_s: p.times.last().map(|&t| s(t)),
        rate_hz: median.filter(|&m| m > 0).map(|m| 1e9 / m as f64),
        gaps,
        longest_gap_s: longest.map(s),
        channels: p.info.channels.clone(),
        unit: p.info.unit.clone(),
    }
}

/// Prints the summary; with `json`, one object: the graph's record and one entry per port.
pub fn inspect(args: &InspectArgs, json: bool) -> anyhow::Result<()> {
    let rec = Recording::read_stamps(&args.recording)?;
    let lines: Vec<PortLine> = rec.ports.iter().map(line).collect();
    if json {
        let doc = serde_json::json!({
            "graph": rec.graph,
            "truncated": rec.truncated,
            "ports": lines,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    let graph = |k: &str| rec.graph.get(k).map_or("?", String::as_str);
    println!(
        "recording of graph `{}` (host `{}`, seed {}, {} clock): {} ports",
        graph("graph"),
        graph("host"),
        graph("seed"),
        graph("clock"),
        lines.len()
    );
    let opt = |v: Option<f64>, p: usize| v.map_or("-".to_string(), |v| format!("{v:.p$}"));
    let rows = lines.iter().map(|l| {
        vec![
            l.topic.clone(),
            l.samples.to_string(),
            l.rate_hz.map_or("-".into(), |r| format!("{r:.1} Hz")),
            opt(l.start_s, 3),
            opt(l.end_s, 3),
            l.gaps.to_string(),
            opt(l.longest_gap_s, 4),
            format!("{}[{}] {}", l.elem, l.width, l.unit)
                .trim_end()
                .to_string(),
        ]
    });
    let header = [
        "topic",
        "samples",
        "rate",
        "start s",
        "end s",
        "gaps",
        "longest s",
        "type",
    ];
    print!("{}", myoflow_engine::runtime::text_table(&header, rows, 1));
    if let Some(why) = &rec.truncated {
        println!("the file ends early (a run killed while recording?): read up to its last complete chunk ({why})");
    }
    Ok(())
}
