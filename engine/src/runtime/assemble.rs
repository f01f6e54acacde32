//! A plan → partitions ready to run: every component of this process built in its scheduler thread's
//! partition, every link into one of them given a buffer and the transport that fills it.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::component::{BuildEnv, InputSource};
use crate::graph::{Graph, GraphError, GraphErrors};
use crate::plan::{Plan, PlannedLink};
use crate::runtime::hosts;
use crate::runtime::partition::{Feed, Partition, RingFeed, Sink};
use crate::signal::{LinkBuffer, Reader, Resample};
use crate::transport::{channel_pair, HostNetwork};

/// Extra ring slots on links from another host, whose samples may arrive in bursts.
const CROSS_HOST_SLACK: usize = 64;

/// How the components are spread over scheduler threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Threads {
    /// One thread per group of the plan.
    AsPlanned,
    /// Every component on one thread, in execution order (a harness stepping a sub-graph).
    One,
}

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

/// A built component, or why it could not be built.
type Built = Result<Box<dyn crate::Component>, Box<GraphError>>;

/// The links into each component of a graph (indices into its `links`), made once so that building
/// every component reads each link once, not once per component.
pub(crate) struct LinksInto(Vec<Vec<usize>>);

impl LinksInto {
    pub(crate) fn of(graph: &Graph) -> LinksInto {
        let mut into = vec![Vec::new(); graph.components.len()];
        for (li, l) in graph.links.iter().enumerate() {
            into[l.to.component].push(li);
        }
        LinksInto(into)
    }
}

/// Component `ci` of `graph`, built with its seed from `graph_seed` (`into`: the graph's links into
/// each component).
pub(crate) fn build_component(
    graph: &Graph,
    ci: usize,
    graph_seed: u64,
    into: &LinksInto,
) -> Built {
    let decl = &graph.components[ci];
    let env = BuildEnv {
        id: decl.id.clone(),
        rate: decl.rate,
        seed: component_seed(graph_seed, &decl.id),
        base_dir: graph.source.dir().to_path_buf(),
        graph: graph.name.clone(),
        sources: input_sources(graph, ci, into),
    };
    decl.declared.build(&env).map_err(|e| {
        Box::new(GraphError::Build {
            at: decl.at.clone(),
            component: decl.id.clone(),
            kind: decl.kind.clone(),
            message: e.to_string(),
        })
    })
}

/// Builds components `members` in execution order, all of them before the engine makes any node of
/// its own. A tick walks the components in that order, so what they allocate should lie together
/// in that order: they are built on a new thread, whose allocations come from memory nobody has
/// used yet (glibc gives each new thread an arena of its own, mimalloc a heap of its own) instead
/// of the holes that loading the graph left in the main thread's heap. In a 20 000-component chain
/// this made a step 1.6 times faster (docs/engine_overhead.md). When no thread can be started
/// they are built here; a panic that escapes a build is raised again here.
fn build_components(
    graph: &Graph,
    members: &[usize],
    seed: u64,
    into: &LinksInto,
) -> Vec<(usize, Built)> {
    let build = || {
        members
            .iter()
            .map(|&ci| (ci, build_component(graph, ci, seed, into)))
            .collect()
    };
    std::thread::scope(|s| {
        let builder = std::thread::Builder::new()
            .name("myoflow-build".into())
            .stack_size(BUILD_STACK_BYTES)
            .spawn_scoped(s, build);
        match builder {
            Ok(handle) => handle
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            Err(_) => build(),
        }
    })
}

/// The stack of the thread that builds components: the size of a main thread's.
const BUILD_STACK_BYTES: usize = 8 << 20;

/// What feeds each linked input of component `ci`, in the graph's link order.
fn input_sources(graph: &Graph, ci: usize, into: &LinksInto) -> Vec<InputSource> {
    let decl = &graph.components[ci];
    into.0[ci]
        .iter()
        .map(|&li| {
            let l = &graph.links[li];
            let from = &graph.components[l.from.component];
            InputSource {
                input: decl.ports().inputs[l.to.port].name.clone(),
                component: from.id.clone(),
                kind: from.kind.clone(),
                rate: from.rate,
                output: from.ports().outputs[l.from.port].clone(),
                ports: from.ports().clone(),
            }
        })
        .collect()
}

pub(crate) struct Assembly<'a> {
    graph: &'a Graph,
    plan: &'a Plan,
    /// The host this process runs, when the graph is split.
    host: Option<&'a str>,
    threads: Threads,
    abort: Arc<AtomicBool>,
    /// Which partition and slot each component of this process landed in.
    pub place: Vec<Option<(usize, usize)>>,
    pub partitions: Vec<Partition>,
}

impl<'a> Assembly<'a> {
    /// Builds every component of this process (all, or `host`'s), seeded from `seed`.
    pub fn build(
        graph: &'a Graph,
        plan: &'a Plan,
        seed: u64,
        host: Option<&'a str>,
        threads: Threads,
        abort: Arc<AtomicBool>,
    ) -> Result<Assembly<'a>, GraphErrors> {
        let mut assembly = Assembly {
            graph,
            plan,
            host,
            threads,
            abort,
            place: vec![None; graph.components.len()],
            partitions: Vec::new(),
        };
        let mut errors = Vec::new();
        let into = LinksInto::of(graph);
        let groups: Vec<(Option<String>, Vec<usize>)> = match threads {
            Threads::AsPlanned => plan
                .groups
                .iter()
                .map(|g| (g.name.clone(), g.members.clone()))
                .collect(),
            Threads::One => vec![(None, graph.order.clone())],
        };
        for (name, members) in groups {
            let members: Vec<usize> = members.into_iter().filter(|&c| assembly.here(c)).collect();
            if members.is_empty() {
                continue;
            }
            let gi = assembly.partitions.len();
            let mut partition = Partition::new(name);
            for (ci, component) in build_components(graph, &members, seed, &into) {
                let decl = &graph.components[ci];
                match component {
                    Ok(component) => {
                        let slot = partition.add_node(
                            decl.id.clone(),
                            decl.kind.clone(),
                            decl.rate,
                            component,
                            decl.ports(),
                        );
                        assembly.place[ci] = Some((gi, slot));
                    }
                    Err(e) => errors.push(*e),
                }
            }
            assembly.partitions.push(partition);
        }
        if errors.is_empty() {
            Ok(assembly)
        } else {
            Err(GraphErrors(errors))
        }
    }

    fn here(&self, ci: usize) -> bool {
        self.host.is_none() || self.graph.components[ci].host.as_deref() == self.host
    }

    fn cross_thread(&self, pl: &PlannedLink) -> bool {
        pl.cross_thread && self.threads == Threads::AsPlanned
    }

    /// The ring size of a link into this process.
    fn capacity(&self, pl: &PlannedLink) -> usize {
        let from_elsewhere = !self.here(self.graph.links[pl.link].from.component);
        if from_elsewhere && !self.cross_thread(pl) {
            pl.capacity + CROSS_HOST_SLACK
        } else {
            pl.capacity
        }
    }

    /// Gives every link into a component of this process a buffer and what fills it: the producer
    /// directly (same thread), a channel (another thread), or `network` (another host). With a
    /// network, every output of this host is published too.
    pub fn wire(&mut self, mut network: Option<&mut dyn HostNetwork>) -> Result<(), GraphErrors> {
        if let (Some(host), Some(net)) = (self.host, network.as_deref_mut()) {
            hosts::publish_outputs(self.graph, host, &self.place, &mut self.partitions, net)?;
        }
        // Per partition, the (output, input) pairs written directly.
        let mut direct = vec![Vec::new(); self.partitions.len()];
        for pl in &self.plan.links {
            let link = &self.graph.links[pl.link];
            // A link into another host is carried by its producer's publisher.
            let Some((cg, cs)) = self.place[link.to.component] else {
                continue;
            };
            let ports = self.graph.components[link.to.component].ports();
            let width = ports.inputs[link.to.port].ty.width;
            let capacity = self.capacity(pl);
            let spec = &ports.inputs[link.to.port];
            let feed = match self.place[link.from.component] {
                Some((pg, ps))
                    if pg == cg && !self.cross_thread(pl) && pl.policy == Resample::Hold =>
                {
                    let p = &self.partitions[cg];
                    direct[cg].push((
                        p.output_slot(ps, link.from.port),
                        p.input_slot(cs, link.to.port),
                    ));
                    Feed::Direct {
                        feedback: link.feedback,
                    }
                }
                from => Feed::Ring(self.ring(pl, from, width, capacity, &mut network)?),
            };
            self.partitions[cg].connect(cs, link.to.port, spec, feed, link.max_age, capacity);
        }
        for (partition, pairs) in self.partitions.iter_mut().zip(direct) {
            partition.signals.set_direct(pairs);
        }
        Ok(())
    }

    /// A ring for link `pl` into this process, from the producer at `from` (partition, slot; `None`
    /// off this host), and what fills it.
    fn ring<'n>(
        &mut self,
        pl: &PlannedLink,
        from: Option<(usize, usize)>,
        width: usize,
        capacity: usize,
        network: &mut Option<&'n mut (dyn HostNetwork + 'n)>,
    ) -> Result<RingFeed, GraphErrors> {
        let link = &self.graph.links[pl.link];
        let (cg, _) = self.place[link.to.component].expect("a link into this process");
        let consumer = &mut self.partitions[cg].signals;
        consumer.buffers.push(LinkBuffer::new(width, capacity));
        let buffer = consumer.buffers.len() - 1;
        let inbound = match from {
            Some((pg, ps)) if self.cross_thread(pl) => {
                let (tx, rx) = channel_pair(pl.capacity * 16, self.abort.clone());
                let inbound = &mut self.partitions[cg].signals.inbound;
                inbound.push(Box::new(rx));
                let at = inbound.len() - 1;
                self.partitions[pg].add_sink(ps, link.from.port, Sink::Out(Box::new(tx)));
                Some(at)
            }
            Some((pg, ps)) => {
                self.partitions[pg].add_sink(ps, link.from.port, Sink::Local(buffer));
                None
            }
            None => {
                let net = network
                    .as_deref_mut()
                    .expect("a producer off this host implies a split build");
                let host = self.host.unwrap_or_default();
                let rx = hosts::subscribe(self.graph, host, pl.link, net)?;
                let inbound = &mut self.partitions[cg].signals.inbound;
                inbound.push(rx);
                Some(inbound.len() - 1)
            }
        };
        Ok(RingFeed {
            buffer,
            reader: Reader::new(pl.policy, pl.producer_period),
            inbound,
            feedback: link.feedback,
        })
    }
}
