//! `myoflow run --record FILE.mcap`: every output port of the components this process runs (or the
//! ones `--record-only` names) recorded with its exact stamps (`components::shared::recording`).

use std::collections::BTreeMap;
use std::path::Path;

use myoflow_components::shared::recording::{ComponentInfo, Pace, PortInfo, Recorder};
use myoflow_engine::{ClockMode, Graph, Runtime};

/// Whether component `id`'s output `port` is one `only` selects (`component` or `component.port`;
/// everything when `only` is empty).
fn selected(only: &[String], id: &str, port: &str) -> bool {
    only.is_empty()
        || only.iter().any(|s| match s.split_once('.') {
            Some((c, p)) => c == id && p == port,
            None => s == id,
        })
}

/// Starts recording to `path` the outputs of `runtime`'s components that `only` selects, and
/// attaches each to its output. An entry of `only` that names nothing is an error.
pub fn start(
    path: &Path,
    graph: &Graph,
    runtime: &mut Runtime,
    host: Option<&str>,
    clock: ClockMode,
    seed: u64,
    only: &[String],
) -> anyhow::Result<Recorder> {
    let running: Vec<String> = runtime.components().into_iter().map(|(id, _)| id).collect();
    let mut components = Vec::new();
    let mut ports = Vec::new();
    for c in graph.components.iter().filter(|c| running.contains(&c.id)) {
        let outputs: Vec<_> = c
            .ports()
            .outputs
            .iter()
            .filter(|o| selected(only, &c.id, &o.name))
            .collect();
        if outputs.is_empty() {
            continue;
        }
        components.push(ComponentInfo::of(&c.id, &c.kind, c.rate, c.ports()));
        ports.extend(
            outputs
                .into_iter()
                .map(|o| PortInfo::of(&c.id, &c.kind, c.rate, o)),
        );
    }
    for s in only {
        let (c, p) = s
            .split_once('.')
            .map_or((s.as_str(), None), |(c, p)| (c, Some(p)));
        if !ports
            .iter()
            .any(|q| q.component == c && p.is_none_or(|p| q.port == p))
        {
            anyhow::bail!("--record-only `{s}` names no output of a component this process runs");
        }
    }
    let mut meta = BTreeMap::new();
    meta.insert("graph".to_string(), graph.name.clone());
    meta.insert("host".to_string(), host.unwrap_or("").to_string());
    meta.insert("seed".to_string(), seed.to_string());
    meta.insert("clock".to_string(), format!("{clock:?}").to_lowercase());
    meta.insert("started_unix_ns".to_string(), unix_now_ns().to_string());
    let pace = match clock {
        ClockMode::Sim => Pace::Wait,
        ClockMode::Wall => Pace::Drop,
    };
    let recorder = Recorder::start(path, meta, &components, ports, pace)?;
    for (k, p) in recorder.ports().iter().enumerate() {
        runtime.attach(
            &format!("{}.{}", p.component, p.port),
            recorder.port_sink(k),
        )?;
    }
    Ok(recorder)
}

fn unix_now_ns() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos())
}
