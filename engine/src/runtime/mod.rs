//! Stage 3: build the components of a [`Plan`] and run them on a clock.

pub(crate) mod assemble;
mod clock;
mod error;
mod gate;
mod hosts;
pub(crate) mod partition;
mod realtime;
mod report;
mod stats;
mod stop;

pub use assemble::component_seed;
pub(crate) use clock::WallClock;
pub use error::RunError;
pub use realtime::{lock_memory, Realtime};
pub use report::{text_table, ComponentReport, RunReport, WallLimits};
pub use stop::StopHandle;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

use crate::graph::{Graph, GraphError, GraphErrors};
use crate::plan::Plan;
use crate::runtime::assemble::{Assembly, Threads};
use crate::runtime::gate::StartGate;
use crate::runtime::partition::{Partition, Sink};
use crate::time::{ClockMode, Span, Time};
use crate::transport::{HostNetwork, Outbound, Tap};

/// How far a run has come: the graph time every scheduler thread has reached.
#[derive(Clone, Debug)]
pub struct Progress {
    reached: Vec<Arc<std::sync::atomic::AtomicU64>>,
    late_max: Vec<Arc<std::sync::atomic::AtomicU64>>,
}

impl Progress {
    /// The graph time the slowest scheduler thread is at.
    pub fn reached(&self) -> Time {
        let ns = self
            .reached
            .iter()
            .map(|r| r.load(std::sync::atomic::Ordering::Relaxed))
            .min()
            .unwrap_or(0);
        Time(ns)
    }

    /// Wall clock: the largest lateness of any step so far.
    pub fn max_lateness(&self) -> Span {
        let ns = self
            .late_max
            .iter()
            .map(|r| r.load(std::sync::atomic::Ordering::Relaxed))
            .max()
            .unwrap_or(0);
        Span(ns)
    }
}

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
    /// Set (before `abort`) when a stop is requested through a [`StopHandle`].
    stop: Arc<AtomicBool>,
    /// The links to the other hosts, when this runtime runs one host of a split graph.
    network: Option<Box<dyn HostNetwork>>,
    /// Real-time scheduling for the scheduler threads, when asked for.
    realtime: Option<Realtime>,
}

impl Runtime {
    /// Builds every component of `graph` (with `seed` overriding the graph's) and wires the links, all
    /// in this process (a graph's `[hosts]` are ignored: no network).
    pub fn build(graph: &Graph, plan: &Plan, seed: Option<u64>) -> Result<Runtime, GraphErrors> {
        let abort = Arc::new(AtomicBool::new(false));
        let seed = seed.unwrap_or(graph.seed);
        let mut assembly =
            Assembly::build(graph, plan, seed, None, Threads::AsPlanned, abort.clone())?;
        assembly.wire(None)?;
        Ok(Runtime::new(graph, assembly.partitions, abort, None))
    }

    /// Builds the components `graph` places on `host` only. Their links to components of other hosts
    /// go through `network`: every output gets a publisher, every input fed from another host a
    /// subscriber; `run` first waits for the other hosts and starts on the timeline they agree on.
    pub fn build_for_host(
        graph: &Graph,
        plan: &Plan,
        seed: Option<u64>,
        host: &str,
        mut network: Box<dyn HostNetwork>,
    ) -> Result<Runtime, GraphErrors> {
        check_host(graph, host)?;
        let abort = Arc::new(AtomicBool::new(false));
        let seed = seed.unwrap_or(graph.seed);
        let mut assembly = Assembly::build(
            graph,
            plan,
            seed,
            Some(host),
            Threads::AsPlanned,
            abort.clone(),
        )?;
        assembly.wire(Some(network.as_mut()))?;
        Ok(Runtime::new(
            graph,
            assembly.partitions,
            abort,
            Some(network),
        ))
    }

    fn new(
        graph: &Graph,
        partitions: Vec<Partition>,
        abort: Arc<AtomicBool>,
        network: Option<Box<dyn HostNetwork>>,
    ) -> Runtime {
        Runtime {
            graph_name: graph.name.clone(),
            duration: graph.duration,
            partitions,
            abort,
            stop: Arc::new(AtomicBool::new(false)),
            network,
            realtime: None,
        }
    }

    /// A handle that stops this runtime's run at the next tick boundary, from any thread (a signal
    /// handler's, for Ctrl-C): every component's `stop` runs as at the end of the duration (drivers
    /// reach their safe state, sinks flush and write their files), and the run returns its report
    /// with [`RunReport::stopped_early`] set.
    pub fn stop_handle(&self) -> StopHandle {
        StopHandle::new(self.stop.clone(), self.abort.clone())
    }

    /// A handle that tells, from any thread, how far the run has come (for a progress line).
    pub fn progress(&self) -> Progress {
        Progress {
            reached: self.partitions.iter().map(|p| p.reached.clone()).collect(),
            late_max: self.partitions.iter().map(|p| p.late_max.clone()).collect(),
        }
    }

    /// Runs every scheduler thread with real-time scheduling (SCHED_FIFO, pinned) and a wall-clock
    /// wait that sleeps to each deadline instead of spinning; see [`Realtime`]. A run whose threads
    /// cannot get it fails before its first tick, saying why.
    pub fn set_realtime(&mut self, realtime: Realtime) {
        self.realtime = Some(realtime);
    }

    /// Records every sample output `component.port` publishes. Call before [`Runtime::run`].
    pub fn tap(&mut self, port: &str) -> Result<Tap, RunError> {
        let tap = Tap::new();
        self.attach(port, Box::new(tap.outbound()))?;
        Ok(tap)
    }

    /// Hands every sample output `component.port` publishes to `sink`, with its stamp, and every
    /// watermark (`Time(u64::MAX)` when the component stops): how a recorder sees the run. `sink`
    /// runs on the component's scheduler thread, inside its tick, so it must not block for long
    /// (unless in simulated time, where blocking only slows the run) nor allocate per sample. Call
    /// before [`Runtime::run`].
    pub fn attach(&mut self, port: &str, sink: Box<dyn Outbound>) -> Result<(), RunError> {
        let unknown = || RunError::UnknownTap(port.to_string());
        let (id, out) = port.split_once('.').ok_or_else(unknown)?;
        let partition = self
            .partitions
            .iter_mut()
            .find(|p| p.about.iter().any(|a| a.id == id))
            .ok_or_else(unknown)?;
        let node = partition
            .about
            .iter()
            .position(|a| a.id == id)
            .ok_or_else(unknown)?;
        let outputs = partition.nodes[node].outputs();
        let port = partition.signals.routes[outputs]
            .iter()
            .position(|r| r.name == out)
            .ok_or_else(unknown)?;
        partition.add_sink(node, port, Sink::Out(sink));
        Ok(())
    }

    /// The components this runtime runs, as `(id, kind)`, in partition order.
    pub fn components(&self) -> Vec<(String, String)> {
        self.partitions
            .iter()
            .flat_map(|p| p.about.iter())
            .map(|a| (a.id.clone(), a.kind.clone()))
            .collect()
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
            stop,
            mut network,
            realtime,
            ..
        } = self;
        let mut clock = match network.as_deref_mut() {
            Some(net) => hosts::start(net, options.clock, &abort, &mut partitions)?,
            None => WallClock::starting_now(),
        };
        clock.sleep_only = realtime.is_some();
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
        let results = run_partitions(&mut partitions, end, options.clock, clock, &abort, realtime);
        let wall = wall_start.elapsed();
        if let Some(net) = network.as_deref_mut() {
            net.finish();
        }
        let stopped_early = stop.load(std::sync::atomic::Ordering::SeqCst);
        first_error(results, stopped_early)?;
        let simulated = partitions
            .iter()
            .flat_map(|p| p.nodes.iter())
            .map(|n| n.clock.time())
            .max()
            .unwrap_or(Time::ZERO)
            .min(end);
        let mut report = RunReport::collect(
            graph_name,
            options.clock,
            Span(simulated.as_nanos()),
            wall,
            &partitions,
        );
        report.stopped_early = stopped_early && simulated < end;
        Ok(report)
    }
}

/// Builds every component of `graph` once and drops it, never started: what only construction can
/// tell (a model or data file that is missing or malformed) is reported, every error with its
/// component, without assembling a runtime. Loading has already checked every param.
pub fn build_each_component(graph: &Graph) -> Result<(), GraphErrors> {
    let into = assemble::LinksInto::of(graph);
    let errors: Vec<GraphError> = (0..graph.components.len())
        .filter_map(|ci| assemble::build_component(graph, ci, graph.seed, &into).err())
        .map(|e| *e)
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(GraphErrors(errors))
    }
}

/// Why `graph` cannot run host `host`'s part, if it cannot.
fn check_host(graph: &Graph, host: &str) -> Result<(), GraphErrors> {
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
    Ok(())
}

/// Runs every partition to `end`, each on a scheduler thread of its own when there are several.
fn run_partitions(
    partitions: &mut [Partition],
    end: Time,
    mode: ClockMode,
    clock: WallClock,
    abort: &AtomicBool,
    realtime: Option<Realtime>,
) -> Vec<Result<(), RunError>> {
    let enter = |index: usize| match &realtime {
        Some(rt) => realtime::enter(rt, index).map_err(RunError::Realtime),
        None => Ok(()),
    };
    if let [only] = partitions {
        return vec![enter(0).and_then(|()| run_guarded(only, end, mode, clock, abort, None))];
    }
    let all_started = StartGate::new(partitions.len());
    std::thread::scope(|s| {
        let handles: Vec<_> = partitions
            .iter_mut()
            .enumerate()
            .map(|(index, p)| {
                let name = p.name.clone().unwrap_or_else(|| "main".into());
                let all_started = &all_started;
                let spawned = std::thread::Builder::new()
                    .name(format!("myoflow-{name}"))
                    .spawn_scoped(s, move || match enter(index) {
                        Ok(()) => run_guarded(p, end, mode, clock, abort, Some(all_started)),
                        Err(e) => {
                            // The others must not wait for this one at the start gate.
                            abort.store(true, std::sync::atomic::Ordering::SeqCst);
                            Err(e)
                        }
                    });
                if spawned.is_err() {
                    // The others must not wait for it at the start gate.
                    abort.store(true, std::sync::atomic::Ordering::Relaxed);
                }
                spawned
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h.join().unwrap_or(Err(RunError::Aborted)),
                Err(e) => Err(RunError::Spawn(e.to_string())),
            })
            .collect()
    })
}

/// Runs partition `p`; a panic outside a component's step (in the engine itself, where none is
/// expected) stops every other thread too, still stops this thread's components, and is reported as
/// an error instead of unwinding through the run.
fn run_guarded(
    p: &mut Partition,
    end: Time,
    mode: ClockMode,
    clock: WallClock,
    abort: &AtomicBool,
    all_started: Option<&StartGate>,
) -> Result<(), RunError> {
    let thread = p.name.clone().unwrap_or_else(|| "main".into());
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        p.run(end, mode, clock, abort, all_started)
    }));
    run.unwrap_or_else(|payload| {
        abort.store(true, std::sync::atomic::Ordering::SeqCst);
        // Drivers still get their stop, to reach their safe state (the gate and every wait poll
        // `abort`, so no other thread waits for this one).
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| p.stop()));
        Err(RunError::Internal {
            thread,
            message: crate::component::guard::panic_message(&*payload),
        })
    })
}

/// The error that caused the stop, not the aborts it triggered elsewhere; with `stop_requested`, the
/// aborts are the requested stop and not an error.
fn first_error(results: Vec<Result<(), RunError>>, stop_requested: bool) -> Result<(), RunError> {
    let mut aborted = None;
    for r in results {
        match r {
            Err(RunError::Aborted) if stop_requested => {}
            Err(RunError::Aborted) => aborted = Some(RunError::Aborted),
            Err(e) => return Err(e),
            Ok(()) => {}
        }
    }
    aborted.map_or(Ok(()), Err)
}
