//! One scheduler thread: its components in execution order, the signals between them, and the tick
//! loop.

mod prefetch;
mod signals;

use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::component::guard::panic_message;
use crate::component::{Component, StartContext, StepContext};
use crate::port::{InputSpec, PortList};
use crate::runtime::clock::WallClock;
use crate::runtime::error::RunError;
use crate::runtime::gate::StartGate;
use crate::runtime::stats::NodeStats;
use crate::time::{ClockMode, Rate, Span, TickClock, Time};

pub(crate) use signals::{Feed, RingFeed, Route, Signals, Sink};

/// In simulated time, the step time of one tick in this many is measured for the run summary.
pub(crate) const SIM_TIMING_EVERY: u64 = 8;

/// How many nodes ahead of the one stepping the tick loop asks for a component's memory.
const PREFETCH_AHEAD: usize = 8;

pub(crate) struct Node {
    pub id: String,
    pub kind: String,
    pub rate: Rate,
    pub component: Box<dyn Component>,
    /// The next tick to run and its time.
    pub clock: TickClock,
    /// Where its inputs (their states and feeds) lie in the partition's signals.
    pub inputs: Range<usize>,
    /// Where its outputs (their states and routes) lie in the partition's signals.
    pub outputs: Range<usize>,
    pub stats: NodeStats,
}

pub(crate) struct Partition {
    pub name: Option<String>,
    /// In execution order.
    pub nodes: Vec<Node>,
    pub signals: Signals,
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
            signals: Signals::default(),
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
        let (inputs, outputs) = self.signals.add_ports(ports);
        self.nodes.push(Node {
            id,
            kind,
            rate,
            component,
            clock: TickClock::new(rate),
            inputs,
            outputs,
            stats: NodeStats::default(),
        });
        self.nodes.len() - 1
    }

    /// The index in the signals of input `i` of node `node`.
    pub(crate) fn input_slot(&self, node: usize, i: usize) -> usize {
        self.nodes[node].inputs.start + i
    }

    /// The index in the signals of output `o` of node `node`.
    pub(crate) fn output_slot(&self, node: usize, o: usize) -> usize {
        self.nodes[node].outputs.start + o
    }

    /// Where output `o` of node `node` goes.
    pub(crate) fn route_mut(&mut self, node: usize, o: usize) -> &mut Route {
        let slot = self.output_slot(node, o);
        &mut self.signals.routes[slot]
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
        let slot = self.input_slot(node, i);
        self.signals.connect(slot, spec, feed, max_age, capacity);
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
            node.stats.step_ns.get_or_insert_with(Box::default);
        }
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
            let routes = &mut self.signals.routes[node.outputs.clone()];
            for sink in routes.iter_mut().flat_map(|r| r.sinks.iter_mut()) {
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
                if let Some(ahead) = self.nodes.get(k + PREFETCH_AHEAD) {
                    prefetch::prefetch(&*ahead.component);
                }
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
        let node = &mut self.nodes[k];
        let signals = &mut self.signals;
        signals.read_inputs(node.inputs.clone(), now, !WALL, abort)?;
        let finished = node.step::<WALL>(signals, now, clock, &self.timer)?;
        if WALL {
            if let Some(late) = node.stats.lateness_ns.as_ref().map(|h| h.max()) {
                if late > self.late_seen {
                    self.late_seen = late;
                    self.late_max.store(late, Ordering::Relaxed);
                }
            }
        }
        node.clock.advance();
        let next = node.clock.time();
        if WALL && finished.is_some_and(|f| f > clock.instant_of(next)) {
            node.stats.overruns += 1;
        }
        node.stats.rejected += signals.publish(node.outputs.clone(), &node.id, now, next)?;
        Ok(())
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

    /// Runs the component's step, caught and (when measured) timed; in wall clock returns when it
    /// finished.
    ///
    /// Step time comes from the TSC (a few ns per read); the wall clock's own time only where lateness
    /// needs it. Wall clock times every step (lateness and overruns need it); sim clock samples every
    /// [`SIM_TIMING_EVERY`]-th tick so that timing does not dominate the cost of small steps.
    #[inline]
    fn step<const WALL: bool>(
        &mut self,
        signals: &mut Signals,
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
            inputs: &signals.inputs[self.inputs.clone()],
            input_values: &signals.input_values,
            outputs: &mut signals.outputs[self.outputs.clone()],
            output_values: &mut signals.output_values,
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
}
