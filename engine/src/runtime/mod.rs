//! Stage 3: build the components of a [`Plan`] and run them on a clock.

mod clock;
mod error;
mod hosts;
pub(crate) mod io;
mod link;
pub(crate) mod partition;
mod report;
mod stats;

pub use clock::{ClockMode, WallClock};
pub use error::RunError;
pub use link::{LinkBuffer, Reader};
pub use report::{ComponentReport, RunReport};
pub use stats::{NodeStats, Percentiles};

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use crate::component::BuildEnv;
use crate::graph::{Graph, GraphError, GraphErrors};
use crate::plan::{Plan, PlannedLink};
use crate::registry::Registry;
use crate::runtime::io::{InputState, OutputState};
use crate::runtime::partition::{Feed, Node, Partition, Sink};
use crate::time::{Span, Time};
use crate::transport::{channel_pair, HostNetwork, Tap};

/// How a run goes.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    pub clock: ClockMode,
    /// Ticks with time before this run; `None` takes the graph's `duration`.
    pub duration: Option<Span>,
}

/// A graph whose components are built and wired, ready to run once.
pub struct Runtime {
    graph_name: String,
    duration: Option<Span>,
    partitions: Vec<Partition>,
    abort: Arc<AtomicBool>,
    /// The links to the other hosts, when this runtime runs one host of a split graph.
    network: Option<Box<dyn HostNetwork>>,
}

/// Extra ring slots on links from another host, whose samples may arrive in bursts.
const CROSS_HOST_SLACK: usize = 64;

/// A per-component seed: the graph seed mixed with the component id (FNV-1a, then SplitMix64).
pub fn component_seed(graph_seed: u64, id: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ graph_seed;
    for b in id.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let mut z = h.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Runtime {
    /// Builds every component of `graph` (with `seed` overriding the graph's) and wires the links, all
    /// in this process (a graph's `[hosts]` are ignored: no network).
    pub fn build(
        graph: &Graph,
        plan: &Plan,
        registry: &Registry,
        seed: Option<u64>,
    ) -> Result<Runtime, GraphErrors> {
        Runtime::assemble(graph, plan, registry, seed, None)
    }

    /// Builds the components `graph` places on `host` only. Their links to components of other hosts
    /// go through `network`: every output gets a publisher, every input fed from another host a
    /// subscriber; `run` first waits for the other hosts and starts on the timeline they agree on.
    pub fn build_for_host(
        graph: &Graph,
        plan: &Plan,
        registry: &Registry,
        seed: Option<u64>,
        host: &str,
        mut network: Box<dyn HostNetwork>,
    ) -> Result<Runtime, GraphErrors> {
        let Some(decl) = graph.host(host) else {
            return Err(GraphError::NoSuchHost {
                at: graph.source.whole(),
                host: host.into(),
                available: graph.hosts.iter().map(|h| h.name.clone()).collect(),
            }
            .into());
        };
        if !graph
            .components
            .iter()
            .any(|c| c.host.as_deref() == Some(host))
        {
            return Err(GraphError::BadHost {
                at: decl.at.clone(),
                host: host.into(),
                message: format!("no component runs on it; give components `host = \"{host}\"`"),
            }
            .into());
        }
        let mut runtime =
            Runtime::assemble(graph, plan, registry, seed, Some((host, network.as_mut())))?;
        runtime.network = Some(network);
        Ok(runtime)
    }

    fn assemble(
        graph: &Graph,
        plan: &Plan,
        registry: &Registry,
        seed: Option<u64>,
        host: Option<(&str, &mut dyn HostNetwork)>,
    ) -> Result<Runtime, GraphErrors> {
        let seed = seed.unwrap_or(graph.seed);
        let abort = Arc::new(AtomicBool::new(false));
        let mut errors = Vec::new();
        let (host, mut network) = match host {
            Some((h, n)) => (Some(h), Some(n)),
            None => (None, None),
        };
        let here = |ci: usize| host.is_none() || graph.components[ci].host.as_deref() == host;
        let capacity = |pl: &PlannedLink| {
            let l = &graph.links[pl.link];
            if !here(l.from.component) && !pl.cross_thread {
                pl.capacity + CROSS_HOST_SLACK
            } else {
                pl.capacity
            }
        };
        // Which partition and slot each component of this host lands in.
        let mut place: Vec<Option<(usize, usize)>> = vec![None; graph.components.len()];
        let mut partitions: Vec<Partition> = Vec::new();
        for group in &plan.groups {
            let members: Vec<usize> = group.members.iter().copied().filter(|&c| here(c)).collect();
            if members.is_empty() {
                continue;
            }
            let gi = partitions.len();
            let mut p = Partition {
                name: group.name.clone(),
                ..Partition::default()
            };
            for (slot, &ci) in members.iter().enumerate() {
                place[ci] = Some((gi, slot));
                let decl = &graph.components[ci];
                let env = BuildEnv {
                    id: decl.id.clone(),
                    rate: decl.rate,
                    seed: component_seed(seed, &decl.id),
                    base_dir: graph.source.dir().to_path_buf(),
                };
                // A graph validated against another registry may name a kind this one lacks.
                let Some(entry) = registry.get(&decl.kind) else {
                    errors.push(GraphError::UnknownKind {
                        at: decl.at.clone(),
                        component: decl.id.clone(),
                        kind: decl.kind.clone(),
                        suggestions: registry
                            .similar(&decl.kind)
                            .into_iter()
                            .map(String::from)
                            .collect(),
                    });
                    continue;
                };
                let component = match entry.build(&decl.params, &env) {
                    Ok(c) => c,
                    Err(e) => {
                        errors.push(GraphError::Build {
                            at: decl.at.clone(),
                            component: decl.id.clone(),
                            kind: decl.kind.clone(),
                            message: e.to_string(),
                        });
                        continue;
                    }
                };
                let mut node = Node::new(decl.id.clone(), decl.kind.clone(), decl.rate, component);
                for (ii, spec) in decl.ports.inputs.iter().enumerate() {
                    let planned = plan.link_into(graph, ci, ii);
                    let max_age = planned.and_then(|pl| graph.links[pl.link].max_age);
                    let window_cap = planned.map_or(1, capacity);
                    let mut state = InputState::new(spec, max_age, window_cap);
                    state.connected = planned.is_some();
                    node.inputs.push(state);
                    node.feeds.push(None);
                }
                for spec in &decl.ports.outputs {
                    node.outputs.push(OutputState::new(spec));
                    node.output_names.push(spec.name.clone());
                    node.output_elems.push(spec.ty.elem);
                    node.warned.push(false);
                    node.sinks.push(Vec::new());
                }
                p.nodes.push(node);
            }
            partitions.push(p);
        }
        if !errors.is_empty() {
            return Err(GraphErrors(errors));
        }
        if let (Some(host), Some(net)) = (host, network.as_deref_mut()) {
            hosts::publish_outputs(graph, host, &place, &mut partitions, net)?;
        }
        for pl in &plan.links {
            let link = &graph.links[pl.link];
            // A link into another host is carried by its producer's publisher.
            let Some((cg, cs)) = place[link.to.component] else {
                continue;
            };
            let width = graph.components[link.to.component].ports.inputs[link.to.port]
                .ty
                .width;
            let consumer = &mut partitions[cg];
            consumer.buffers.push(LinkBuffer::new(width, capacity(pl)));
            let buffer = consumer.buffers.len() - 1;
            let inbound = match place[link.from.component] {
                Some((pg, ps)) if pl.cross_thread => {
                    let (tx, rx) = channel_pair(pl.capacity * 16, abort.clone());
                    consumer.inbound.push(Box::new(rx));
                    partitions[pg].nodes[ps].sinks[link.from.port].push(Sink::Out(Box::new(tx)));
                    Some(partitions[cg].inbound.len() - 1)
                }
                Some((pg, ps)) => {
                    partitions[pg].nodes[ps].sinks[link.from.port].push(Sink::Local(buffer));
                    None
                }
                None => {
                    let net = network
                        .as_deref_mut()
                        .expect("a producer off this host implies a split build");
                    let rx = hosts::subscribe(graph, host.unwrap_or_default(), pl.link, net)?;
                    partitions[cg].inbound.push(rx);
                    Some(partitions[cg].inbound.len() - 1)
                }
            };
            partitions[cg].nodes[cs].feeds[link.to.port] = Some(Feed {
                buffer,
                reader: Reader::new(pl.policy, pl.producer_period),
                inbound,
                feedback: link.feedback,
            });
        }
        Ok(Runtime {
            graph_name: graph.name.clone(),
            duration: graph.duration,
            partitions,
            abort,
            network: None,
        })
    }

    /// Records every sample output `component.port` publishes. Call before [`Runtime::run`].
    pub fn tap(&mut self, port: &str) -> Result<Tap, RunError> {
        let unknown = || RunError::UnknownTap(port.to_string());
        let (id, out) = port.split_once('.').ok_or_else(unknown)?;
        for p in &mut self.partitions {
            if let Some(node) = p.nodes.iter_mut().find(|n| n.id == id) {
                let o = node
                    .output_names
                    .iter()
                    .position(|n| n == out)
                    .ok_or_else(unknown)?;
                let tap = Tap::new();
                node.sinks[o].push(Sink::Out(Box::new(tap.outbound())));
                return Ok(tap);
            }
        }
        Err(unknown())
    }

    /// Runs until the duration ends (or forever when neither the options nor the graph set one).
    pub fn run(self, options: RunOptions) -> Result<RunReport, RunError> {
        let end = options
            .duration
            .or(self.duration)
            .map_or(Time(u64::MAX), |d| Time(d.as_nanos()));
        let Runtime {
            graph_name,
            mut partitions,
            abort,
            mut network,
            ..
        } = self;
        let clock = match network.as_deref_mut() {
            Some(net) => hosts::start(net, options.clock, &abort, &mut partitions)?,
            None => WallClock::starting_now(),
        };
        // A wall-clock run starts at the first tick's instant (the agreed start of a split graph).
        let first = partitions
            .iter()
            .flat_map(|p| p.nodes.iter())
            .map(|n| n.clock.time())
            .min()
            .unwrap_or(Time::ZERO);
        let wall_start = match options.clock {
            ClockMode::Wall => Instant::now().max(clock.instant_of(first)),
            ClockMode::Sim => Instant::now(),
        };
        let results: Vec<Result<(), RunError>> = if partitions.len() == 1 {
            vec![partitions[0].run(end, options.clock, clock, &abort)]
        } else {
            std::thread::scope(|s| {
                let handles: Vec<_> = partitions
                    .iter_mut()
                    .map(|p| {
                        let abort = &abort;
                        let name = p.name.clone().unwrap_or_else(|| "main".into());
                        std::thread::Builder::new()
                            .name(format!("myoflow-{name}"))
                            .spawn_scoped(s, move || p.run(end, options.clock, clock, abort))
                            .expect("spawning a scheduler thread")
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or(Err(RunError::Aborted)))
                    .collect()
            })
        };
        let wall = wall_start.elapsed();
        if let Some(net) = network.as_deref_mut() {
            net.finish();
        }
        // Report the error that caused the stop, not the aborts it triggered elsewhere.
        if let Some(e) = results
            .iter()
            .position(|r| matches!(r, Err(e) if !matches!(e, RunError::Aborted)))
        {
            return Err(results
                .into_iter()
                .nth(e)
                .expect("index exists")
                .expect_err("is an error"));
        }
        if let Some(Err(e)) = results.into_iter().find(|r| r.is_err()) {
            return Err(e);
        }
        let simulated = partitions
            .iter()
            .flat_map(|p| p.nodes.iter())
            .map(|n| n.clock.time())
            .max()
            .unwrap_or(Time::ZERO)
            .min(end);
        Ok(RunReport::collect(
            graph_name,
            options.clock,
            Span(simulated.as_nanos()),
            wall,
            &partitions,
        ))
    }
}
