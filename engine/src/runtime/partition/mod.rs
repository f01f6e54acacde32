//! One scheduler thread: its components in execution order, the signals between them, and the tick
//! loop.

mod node;
mod prefetch;
mod signals;
mod step_times;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::component::{Component, StartContext};
use crate::port::{InputSpec, PortList};
use crate::runtime::clock::WallClock;
use crate::runtime::error::RunError;
use crate::runtime::gate::StartGate;
use crate::time::{ClockMode, Rate, Span, Time};

use step_times::StepTimes;

pub(crate) use node::{About, Node, SIM_TIMING_MEAN_GAP};
pub(crate) use signals::{Feed, RingFeed, Signals, Sink};

/// How many nodes ahead of the one stepping the tick loop asks for a component's memory (read from
/// that node as the loop passes: the nodes lie in one array, which the CPU streams in by itself).
const PREFETCH_AHEAD: usize = 16;

pub(crate) struct Partition {
    pub name: Option<String>,
    /// In execution order.
    pub nodes: Vec<Node>,
    /// Beside `nodes`: what only reports, logs and errors need.
    pub about: Vec<About>,
    pub signals: Signals,
    /// Times steps from the CPU's time-stamp counter.
    pub timer: quanta::Clock,
    /// The graph time of the instant the loop is at, in ns, for progress reports from other threads.
    pub reached: Arc<AtomicU64>,
    /// Wall clock: the largest lateness of any step so far, ns (for progress reports), and the
    /// value last stored there.
    pub late_max: Arc<AtomicU64>,
    late_seen: u64,
    /// How long its tick loop last ran, from its first tick to its last.
    pub loop_wall: Duration,
}

impl Partition {
    pub(crate) fn new(name: Option<String>) -> Partition {
        Partition {
            name,
            nodes: Vec::new(),
            about: Vec::new(),
            signals: Signals::default(),
            timer: quanta::Clock::new(),
            reached: Arc::new(AtomicU64::new(0)),
            late_max: Arc::new(AtomicU64::new(0)),
            late_seen: 0,
            loop_wall: Duration::ZERO,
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
        self.nodes
            .push(Node::new(&id, component, rate, inputs, outputs));
        self.about.push(About::new(id, kind));
        self.nodes.len() - 1
    }

    /// The index in the signals of input `i` of node `node`.
    pub(crate) fn input_slot(&self, node: usize, i: usize) -> usize {
        self.nodes[node].inputs().start + i
    }

    /// The index in the signals of output `o` of node `node`.
    pub(crate) fn output_slot(&self, node: usize, o: usize) -> usize {
        self.nodes[node].outputs().start + o
    }

    /// Sends output `o` of node `node` to `sink` as well.
    pub(crate) fn add_sink(&mut self, node: usize, o: usize, sink: Sink) {
        let slot = self.output_slot(node, o);
        self.signals.add_sink(slot, sink);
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
        self.nodes[node].reads_rings |= matches!(feed, Feed::Ring(_));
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
            for about in &mut self.about {
                about.stats.lateness_ns.get_or_insert_with(Default::default);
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
        for about in &mut self.about {
            about.stats.step_ns.get_or_insert_with(Box::default);
        }
        for (node, about) in self.nodes.iter_mut().zip(&mut self.about) {
            about.first_tick = node.clock.tick();
            let mut ctx = StartContext {
                id: &about.id,
                rate: node.clock.rate(),
                clock,
            };
            match catch_unwind(AssertUnwindSafe(|| node.component.start(&mut ctx))) {
                Ok(Ok(())) => {}
                Ok(Err(source)) => {
                    return Err(RunError::Start {
                        component: about.id.clone(),
                        kind: about.kind.clone(),
                        source,
                    })
                }
                Err(p) => return Err(about.panicked(Time::ZERO, &*p)),
            }
        }
        Ok(())
    }

    pub(crate) fn stop(&mut self) -> Result<(), RunError> {
        let mut first_err = None;
        for (node, about) in self.nodes.iter_mut().zip(&self.about) {
            let routes = &mut self.signals.routes[node.outputs()];
            for sink in routes.iter_mut().flat_map(|r| r.sinks.iter_mut()) {
                if let Sink::Out(out) = sink {
                    out.watermark(Time(u64::MAX));
                }
            }
            let err = match catch_unwind(AssertUnwindSafe(|| node.component.stop())) {
                Ok(Ok(())) => None,
                Ok(Err(source)) => Some(RunError::Stop {
                    component: about.id.clone(),
                    kind: about.kind.clone(),
                    source,
                }),
                Err(p) => Some(about.panicked(node.clock.time(), &*p)),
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
        let mut stepping = 0;
        // The loop is compiled once per clock mode, so that simulated time carries no wall-clock test.
        let mut times = StepTimes::with_room_for(self.nodes.len());
        let started = Instant::now();
        let run = catch_unwind(AssertUnwindSafe(|| match mode {
            ClockMode::Wall => self.tick_loop::<true>(end, clock, abort, &mut stepping, &mut times),
            ClockMode::Sim => self.tick_loop::<false>(end, clock, abort, &mut stepping, &mut times),
        }));
        // What was measured is kept however the loop ended.
        times.fold(&mut self.about);
        self.loop_wall = started.elapsed();
        run.unwrap_or_else(|payload| {
            // A component panics in its step, before its clock moves on: the clock is at the tick.
            let k = stepping;
            Err(self.about[k].panicked(self.nodes[k].clock.time(), &*payload))
        })
    }

    /// The tick loop (`WALL`: in wall-clock time); `stepping` says which node it is at.
    fn tick_loop<const WALL: bool>(
        &mut self,
        end: Time,
        mut clock: WallClock,
        abort: &AtomicBool,
        stepping: &mut usize,
        times: &mut StepTimes,
    ) -> Result<(), RunError> {
        let Partition {
            nodes,
            about: abouts,
            signals,
            timer,
            reached,
            late_max,
            late_seen,
            ..
        } = self;
        let Some(mut now) = nodes.iter().map(|n| n.clock.time()).min() else {
            return Ok(());
        };
        while now < end {
            if abort.load(Ordering::Relaxed) {
                return Err(RunError::Aborted);
            }
            reached.store(now.as_nanos(), Ordering::Relaxed);
            if WALL {
                clock.wait_until(now);
            }
            let mut run = Run {
                clock,
                abort,
                timer,
                times,
            };
            // One pass steps the components due now and finds the next instant.
            let mut next = Time(u64::MAX);
            for k in 0..nodes.len() {
                if let Some(later) = nodes.get(k + PREFETCH_AHEAD) {
                    prefetch::prefetch(&*later.component);
                }
                let (node, about) = (&mut nodes[k], &mut abouts[k]);
                if node.clock.time() == now {
                    *stepping = k;
                    step_node::<WALL>(k, node, about, signals, now, &mut run)?;
                    if WALL {
                        report_lateness(about, late_seen, late_max);
                    }
                }
                next = next.min(node.clock.time());
            }
            run.times.pass_done(abouts);
            now = next;
        }
        Ok(())
    }
}

/// What a tick of any node needs besides the node and the signals, the same for a whole pass.
struct Run<'a> {
    clock: WallClock,
    abort: &'a AtomicBool,
    timer: &'a quanta::Clock,
    times: &'a mut StepTimes,
}

/// One tick of `node`: its inputs read, its step run, its outputs published.
#[inline]
fn step_node<const WALL: bool>(
    k: usize,
    node: &mut Node,
    about: &mut About,
    signals: &mut Signals,
    now: Time,
    run: &mut Run<'_>,
) -> Result<(), RunError> {
    if node.reads_rings {
        signals.read_inputs(node.inputs(), now, !WALL, run.abort)?;
    }
    let finished = node.step::<WALL>(k, about, signals, now, run.clock, run.timer, run.times)?;
    node.clock.advance();
    let next = node.clock.time();
    if WALL && finished.is_some_and(|f| f > run.clock.instant_of(next)) {
        about.stats.overruns += 1;
    }
    let rejected = signals.publish(node.outputs(), &about.id, now, next)?;
    if rejected > 0 {
        about.stats.rejected += rejected;
    }
    Ok(())
}

/// Wall clock: makes a new largest lateness of any step seen by progress reports.
fn report_lateness(about: &About, seen: &mut u64, max: &AtomicU64) {
    if let Some(late) = about.stats.lateness_ns.as_ref().map(|h| h.max()) {
        if late > *seen {
            *seen = late;
            max.store(late, Ordering::Relaxed);
        }
    }
}
