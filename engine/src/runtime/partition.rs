//! One scheduler thread: its components in execution order, the links into them, and the tick loop.

use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::component::guard::panic_message;
use crate::component::{Component, StartContext, StepContext};
use crate::port::{ElemType, InputSpec, PortList};
use crate::runtime::clock::WallClock;
use crate::runtime::error::RunError;
use crate::runtime::gate::StartGate;
use crate::runtime::stats::NodeStats;
use crate::signal::{copy_values, InputState, LinkBuffer, OutputState, Reader};
use crate::time::{ClockMode, Rate, Span, TickClock, Time};
use crate::transport::{Inbound, Outbound};

/// In simulated time, the step time of one tick in this many is measured for the run summary.
pub(crate) const SIM_TIMING_EVERY: u64 = 8;

/// Where an input's samples come from.
pub(crate) enum Feed {
    /// Nothing: an optional input left unconnected.
    Unconnected,
    /// Its producer, on this thread, writes each valid sample straight into the input as it publishes
    /// (a `hold` link within one partition). Every sample such a producer publishes is stamped at or
    /// before the consumer's current instant, so the newest one is exactly what `hold` would take from
    /// a ring; the ring and its reader are skipped.
    Direct,
    /// A ring of this partition's, read with the link's policy.
    Ring(RingFeed),
}

/// A link read from a ring of samples.
pub(crate) struct RingFeed {
    /// Index into the partition's buffers.
    pub buffer: usize,
    pub reader: Reader,
    /// Index into the partition's inbound links, when the producer is on another thread or host.
    pub inbound: Option<usize>,
    pub feedback: bool,
}

/// Where an output's samples go.
pub(crate) enum Sink {
    /// A buffer of this partition (producer and consumer on the same thread).
    Local(usize),
    /// An input of this partition, by index into its `inputs` ([`Feed::Direct`]).
    Direct(usize),
    /// Another thread, another host, or a tap.
    Out(Box<dyn Outbound>),
}

/// What the executor knows of one output besides the values the component writes.
pub(crate) struct Route {
    pub name: String,
    pub elem: ElemType,
    /// Whether a rejected sample has been logged already.
    pub warned: bool,
    pub sinks: Vec<Sink>,
}

pub(crate) struct Node {
    pub id: String,
    pub kind: String,
    pub rate: Rate,
    pub component: Box<dyn Component>,
    /// The next tick to run and its time.
    pub clock: TickClock,
    /// Where the states its context reads lie in the partition's `inputs`, one per input, beside
    /// where each input's samples come from.
    pub inputs: Range<usize>,
    pub feeds: Vec<Feed>,
    /// What the component's context writes, one per output, beside where each output's samples go.
    pub outputs: Vec<OutputState>,
    pub routes: Vec<Route>,
    pub stats: NodeStats,
}

pub(crate) struct Partition {
    pub name: Option<String>,
    /// In execution order.
    pub nodes: Vec<Node>,
    /// Every node's input states, node after node in execution order (so that a tick walks them
    /// front to back), each node's in declaration order.
    pub inputs: Vec<InputState>,
    pub buffers: Vec<LinkBuffer>,
    pub inbound: Vec<Box<dyn Inbound>>,
    /// Times steps from the CPU's time-stamp counter.
    pub timer: quanta::Clock,
    /// The graph time of the instant the loop is at, in ns, for progress reports from other threads.
    pub reached: Arc<AtomicU64>,
    /// Wall clock: the largest lateness of any step so far, ns (for progress reports), and the
    /// value last stored there.
    pub late_max: Arc<AtomicU64>,
    late_seen: u64,
}

impl Partition {
    pub(crate) fn new(name: Option<String>) -> Partition {
        Partition {
            name,
            nodes: Vec::new(),
            inputs: Vec::new(),
            buffers: Vec::new(),
            inbound: Vec::new(),
            timer: quanta::Clock::new(),
            reached: Arc::new(AtomicU64::new(0)),
            late_max: Arc::new(AtomicU64::new(0)),
            late_seen: 0,
        }
    }

    /// Appends a node (the last in execution order) with every input unconnected and every output
    /// going nowhere yet; its index.
    pub(crate) fn add_node(
        &mut self,
        id: String,
        kind: String,
        rate: Rate,
        component: Box<dyn Component>,
        ports: &PortList,
    ) -> usize {
        let start = self.inputs.len();
        self.inputs.extend(
            ports
                .inputs
                .iter()
                .map(|spec| InputState::new(spec, None, 1)),
        );
        self.nodes.push(Node {
            id,
            kind,
            rate,
            component,
            clock: TickClock::new(rate),
            inputs: start..self.inputs.len(),
            feeds: ports.inputs.iter().map(|_| Feed::Unconnected).collect(),
            outputs: ports.outputs.iter().map(OutputState::new).collect(),
            routes: ports
                .outputs
                .iter()
                .map(|spec| Route {
                    name: spec.name.clone(),
                    elem: spec.ty.elem,
                    warned: false,
                    sinks: Vec::new(),
                })
                .collect(),
            stats: NodeStats::default(),
        });
        self.nodes.len() - 1
    }

    /// The index in `inputs` of input `i` of node `node`.
    pub(crate) fn input_slot(&self, node: usize, i: usize) -> usize {
        self.nodes[node].inputs.start + i
    }

    /// Feeds input `i` (declared as `spec`) of node `node` from `feed`, with the link's `max_age` and
    /// a window block of `capacity`.
    pub(crate) fn connect(
        &mut self,
        node: usize,
        i: usize,
        spec: &InputSpec,
        feed: Feed,
        max_age: Option<Span>,
        capacity: usize,
    ) {
        let mut state = InputState::new(spec, max_age, capacity);
        state.connected = true;
        let slot = self.input_slot(node, i);
        self.inputs[slot] = state;
        self.nodes[node].feeds[i] = feed;
    }

    /// Starts every component, waits until every other partition has started its own (`all_started`,
    /// when there are others), runs every tick with time before `end`, then stops every component (also
    /// after an error, here or in another partition).
    pub(crate) fn run(
        &mut self,
        end: Time,
        mode: ClockMode,
        clock: WallClock,
        abort: &AtomicBool,
        all_started: Option<&StartGate>,
    ) -> Result<(), RunError> {
        if mode == ClockMode::Wall {
            for node in &mut self.nodes {
                node.stats.lateness_ns.get_or_insert_with(Default::default);
            }
        }
        let started = self.start(mode);
        if started.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        // No partition ticks before every component of the graph has started: a start that fails
        // stops the graph before its first tick, and start-up work never overlaps the run.
        if let Some(gate) = all_started {
            gate.arrive_and_wait(abort);
        }
        let result = started.and_then(|()| self.ticks(end, mode, clock, abort));
        if result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        let stopped = self.stop();
        result.and(stopped)
    }

    pub(crate) fn start(&mut self, clock: ClockMode) -> Result<(), RunError> {
        for node in &mut self.nodes {
            let mut ctx = StartContext {
                id: &node.id,
                rate: node.rate,
                clock,
            };
            match catch_unwind(AssertUnwindSafe(|| node.component.start(&mut ctx))) {
                Ok(Ok(())) => {}
                Ok(Err(source)) => {
                    return Err(RunError::Start {
                        component: node.id.clone(),
                        kind: node.kind.clone(),
                        source,
                    })
                }
                Err(p) => return Err(node.panicked(Time::ZERO, &*p)),
            }
        }
        Ok(())
    }

    pub(crate) fn stop(&mut self) -> Result<(), RunError> {
        let mut first_err = None;
        for node in &mut self.nodes {
            for sink in node.routes.iter_mut().flat_map(|r| r.sinks.iter_mut()) {
                if let Sink::Out(out) = sink {
                    out.watermark(Time(u64::MAX));
                }
            }
            let err = match catch_unwind(AssertUnwindSafe(|| node.component.stop())) {
                Ok(Ok(())) => None,
                Ok(Err(source)) => Some(RunError::Stop {
                    component: node.id.clone(),
                    kind: node.kind.clone(),
                    source,
                }),
                Err(p) => Some(node.panicked(node.clock.time(), &*p)),
            };
            first_err = first_err.or(err);
        }
        first_err.map_or(Ok(()), Err)
    }

    /// Runs every tick with time before `end`. A panic in a component's step stops the loop; it is
    /// caught once here, around the whole loop (not around every step), and reported for the node
    /// that was stepping.
    pub(crate) fn ticks(
        &mut self,
        end: Time,
        mode: ClockMode,
        clock: WallClock,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        let mut stepping = (0, Time::ZERO);
        // The loop is compiled once per clock mode, so that simulated time carries no wall-clock test.
        let run = catch_unwind(AssertUnwindSafe(|| match mode {
            ClockMode::Wall => self.tick_loop::<true>(end, clock, abort, &mut stepping),
            ClockMode::Sim => self.tick_loop::<false>(end, clock, abort, &mut stepping),
        }));
        run.unwrap_or_else(|payload| {
            let (k, at) = stepping;
            Err(self.nodes[k].panicked(at, &*payload))
        })
    }

    /// The tick loop (`WALL`: in wall-clock time); `stepping` says which node and instant it is at.
    fn tick_loop<const WALL: bool>(
        &mut self,
        end: Time,
        mut clock: WallClock,
        abort: &AtomicBool,
        stepping: &mut (usize, Time),
    ) -> Result<(), RunError> {
        let Some(mut now) = self.nodes.iter().map(|n| n.clock.time()).min() else {
            return Ok(());
        };
        while now < end {
            if abort.load(Ordering::Relaxed) {
                return Err(RunError::Aborted);
            }
            self.reached.store(now.as_nanos(), Ordering::Relaxed);
            if WALL {
                clock.wait_until(now);
            }
            // One pass steps the components due now and finds the next instant.
            let mut next = Time(u64::MAX);
            for k in 0..self.nodes.len() {
                if self.nodes[k].clock.time() == now {
                    *stepping = (k, now);
                    self.step_node::<WALL>(k, now, clock, abort)?;
                }
                next = next.min(self.nodes[k].clock.time());
            }
            now = next;
        }
        Ok(())
    }

    /// One tick of node `k`: its inputs read, its step run, its outputs published.
    #[inline]
    fn step_node<const WALL: bool>(
        &mut self,
        k: usize,
        now: Time,
        clock: WallClock,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        let Partition {
            nodes,
            inputs,
            buffers,
            inbound,
            timer,
            late_max,
            late_seen,
            ..
        } = self;
        let node = &mut nodes[k];
        node.read_inputs::<WALL>(inputs, buffers, inbound, now, abort)?;
        let finished = node.step::<WALL>(inputs, now, clock, timer)?;
        if WALL {
            if let Some(late) = node.stats.lateness_ns.as_ref().map(|h| h.max()) {
                if late > *late_seen {
                    *late_seen = late;
                    late_max.store(late, Ordering::Relaxed);
                }
            }
        }
        node.clock.advance();
        let next = node.clock.time();
        if WALL && finished.is_some_and(|f| f > clock.instant_of(next)) {
            node.stats.overruns += 1;
        }
        node.publish(inputs, buffers, now, next)
    }
}

impl Node {
    fn panicked(&self, at: Time, payload: &(dyn std::any::Any + Send)) -> RunError {
        RunError::Panicked {
            component: self.id.clone(),
            kind: self.kind.clone(),
            at,
            message: panic_message(payload),
        }
    }

    /// Brings every input's value up to `now`: a direct input has been written by its producer
    /// already; otherwise samples arrived from other threads or hosts are moved into their buffers,
    /// then each buffer is read with its link's policy.
    #[inline]
    fn read_inputs<const WALL: bool>(
        &mut self,
        inputs: &mut [InputState],
        buffers: &mut [LinkBuffer],
        inbound: &mut [Box<dyn Inbound>],
        now: Time,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        let states = &mut inputs[self.inputs.clone()];
        for (input, feed) in states.iter_mut().zip(self.feeds.iter_mut()) {
            match feed {
                Feed::Unconnected => {}
                Feed::Direct => input.new_samples = std::mem::take(&mut input.pending),
                Feed::Ring(feed) => {
                    let buf = &mut buffers[feed.buffer];
                    if let Some(j) = feed.inbound {
                        // All samples stamped at or before `now` (before `now` on a feedback link).
                        let until = if feed.feedback { now } else { Time(now.0 + 1) };
                        inbound[j]
                            .sync(buf, until, !WALL, abort)
                            .map_err(|_| RunError::Aborted)?;
                    }
                    feed.reader.read(buf, now, input);
                }
            }
        }
        Ok(())
    }

    /// Runs the component's step, caught and (when measured) timed; in wall clock returns when it
    /// finished.
    ///
    /// Step time comes from the TSC (a few ns per read); the wall clock's own time only where lateness
    /// needs it. Wall clock times every step (lateness and overruns need it); sim clock samples every
    /// [`SIM_TIMING_EVERY`]-th tick so that timing does not dominate the cost of small steps.
    #[inline]
    fn step<const WALL: bool>(
        &mut self,
        inputs: &[InputState],
        now: Time,
        clock: WallClock,
        timer: &quanta::Clock,
    ) -> Result<Option<Instant>, RunError> {
        let started = WALL.then(Instant::now);
        if let (Some(started), Some(lateness)) = (started, &mut self.stats.lateness_ns) {
            lateness.record(clock.lateness_ns(now, started));
        }
        let tick = self.clock.tick();
        let timed = WALL || tick.is_multiple_of(SIM_TIMING_EVERY);
        let mut ctx = StepContext {
            now,
            tick,
            rate: self.rate,
            inputs: &inputs[self.inputs.clone()],
            outputs: &mut self.outputs,
        };
        let t0 = if timed { timer.raw() } else { 0 };
        let result = self.component.step(&mut ctx);
        self.stats.steps += 1;
        let mut finished = None;
        if timed {
            let ns = timer.delta_as_nanos(t0, timer.raw());
            self.stats.record_step(ns);
            finished = started.map(|s| s + std::time::Duration::from_nanos(ns));
        }
        match result {
            Ok(()) => Ok(finished),
            Err(source) => Err(self.step_failed(now, source)),
        }
    }

    #[cold]
    fn step_failed(&self, at: Time, source: crate::ComponentError) -> RunError {
        RunError::Step {
            component: self.id.clone(),
            kind: self.kind.clone(),
            at,
            source,
        }
    }

    /// Publishes what the step wrote: valid samples to every sink, a watermark to every outbound one.
    #[inline]
    fn publish(
        &mut self,
        inputs: &mut [InputState],
        buffers: &mut [LinkBuffer],
        now: Time,
        next: Time,
    ) -> Result<(), RunError> {
        for (out, route) in self.outputs.iter_mut().zip(self.routes.iter_mut()) {
            let publish = std::mem::replace(&mut out.publish, true);
            let valid = publish && valid(route.elem, &out.values);
            if publish && !valid {
                self.stats.rejected += 1;
                if !route.warned {
                    route.warned = true;
                    warn_rejected(&self.id, &route.name, now, &out.values);
                }
            }
            for sink in &mut route.sinks {
                match sink {
                    Sink::Direct(j) if valid => {
                        let input = &mut inputs[*j];
                        copy_values(&mut input.values, &out.values);
                        input.stamp = Some(now);
                        input.pending += 1;
                    }
                    Sink::Local(b) if valid => {
                        buffers[*b].push(now, &out.values);
                    }
                    Sink::Out(tx) => {
                        if valid {
                            tx.send(now, &out.values).map_err(|_| RunError::Aborted)?;
                        }
                        tx.watermark(next);
                    }
                    Sink::Direct(_) | Sink::Local(_) => {}
                }
            }
        }
        Ok(())
    }
}

#[cold]
fn warn_rejected(id: &str, output: &str, now: Time, values: &[f64]) {
    tracing::warn!(
        component = %id,
        "output `{output}` produced {values:?} at {now}; the sample is dropped (consumers keep the previous value) and further ones are counted in the run summary",
    );
}

/// Whether values may be published on a port of element type `elem`: finite numbers, and for a bool
/// port exactly 0 or 1.
fn valid(elem: ElemType, values: &[f64]) -> bool {
    match elem {
        ElemType::F64 => values.iter().all(|v| v.is_finite()),
        ElemType::Bool => values.iter().all(|v| *v == 0.0 || *v == 1.0),
    }
}
