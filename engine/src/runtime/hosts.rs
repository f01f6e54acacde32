//! What building and starting a runtime adds when it runs one host of a split graph: a publisher on
//! every output, a subscriber on every input fed from another host, and the agreed start.

use std::sync::atomic::AtomicBool;

use crate::graph::{Graph, GraphError, GraphErrors, PortRef};
use crate::runtime::clock::WallClock;
use crate::runtime::error::RunError;
use crate::runtime::partition::{Partition, Sink};
use crate::time::{ClockMode, TickClock, Time};
use crate::transport::{HostNetwork, Inbound, NetworkError, Topic};

/// The topic of output `r` as seen from `host`.
fn topic(graph: &Graph, r: PortRef, host: &str) -> Result<Topic, NetworkError> {
    let c = &graph.components[r.component];
    let spec = &c.ports().outputs[r.port];
    Ok(Topic {
        key: Topic::key_of(&graph.name, &c.id, &spec.name)?,
        component: c.id.clone(),
        port: spec.name.clone(),
        ty: spec.ty,
        rate: c.rate,
        channels: spec.channels.clone(),
        unit: spec.unit.clone(),
        linked: graph
            .links
            .iter()
            .any(|l| l.from == r && graph.components[l.to.component].host.as_deref() != Some(host)),
    })
}

/// Adds a publisher sink to every output of this host's components (placed at `place`).
pub(super) fn publish_outputs(
    graph: &Graph,
    host: &str,
    place: &[Option<(usize, usize)>],
    partitions: &mut [Partition],
    net: &mut dyn HostNetwork,
) -> Result<(), GraphErrors> {
    let mut errors = Vec::new();
    for (ci, at) in place.iter().enumerate() {
        let Some((g, s)) = *at else { continue };
        let decl = &graph.components[ci];
        for o in 0..decl.ports().outputs.len() {
            let r = PortRef {
                component: ci,
                port: o,
            };
            match topic(graph, r, host).and_then(|t| net.publisher(&t)) {
                Ok(out) => partitions[g].add_sink(s, o, Sink::Out(out)),
                Err(e) => errors.push(GraphError::Network {
                    at: decl.at.clone(),
                    host: host.into(),
                    message: e.to_string(),
                }),
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(GraphErrors(errors))
    }
}

/// The subscriber feeding graph link `link`, whose producer runs on another host.
pub(super) fn subscribe(
    graph: &Graph,
    host: &str,
    link: usize,
    net: &mut dyn HostNetwork,
) -> Result<Box<dyn Inbound>, GraphErrors> {
    let l = &graph.links[link];
    let label = format!("{} → {}", graph.output_name(l.from), graph.input_name(l.to));
    let producer_host = graph.components[l.from.component]
        .host
        .as_deref()
        .unwrap_or_default();
    topic(graph, l.from, host)
        .and_then(|t| net.subscriber(&t, &label, producer_host))
        .map_err(|e| {
            GraphError::Network {
                at: l.at.clone(),
                host: host.into(),
                message: e.to_string(),
            }
            .into()
        })
}

/// Waits for the other hosts; a host joining a run under way skips the ticks it missed.
pub(super) fn start(
    net: &mut dyn HostNetwork,
    clock: ClockMode,
    abort: &AtomicBool,
    partitions: &mut [Partition],
) -> Result<WallClock, RunError> {
    let start = net.start(clock, abort)?;
    if start.join_at > Time::ZERO {
        for n in partitions.iter_mut().flat_map(|p| p.nodes.iter_mut()) {
            let rate = n.clock.rate();
            n.clock = TickClock::at_tick(rate, rate.ticks_before(start.join_at));
        }
    }
    Ok(WallClock::starting_at(start.origin))
}
