//! One scheduler thread: its components in execution order, the links into them, and the tick loop.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::component::{Component, StartContext, StepContext};
use crate::port::ElemType;
use crate::runtime::clock::{ClockMode, WallClock};
use crate::runtime::error::RunError;
use crate::runtime::io::{InputState, OutputState};
use crate::runtime::link::{LinkBuffer, Reader};
use crate::runtime::stats::NodeStats;
use crate::time::{Rate, TickClock, Time};
use crate::transport::{Inbound, Outbound};

/// In simulated time, the step time of one tick in this many is measured for the run summary.
pub(crate) const SIM_TIMING_EVERY: u64 = 8;

/// Where an input's samples come from.
pub(crate) struct Feed {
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
    /// Another thread, another host, or a tap.
    Out(Box<dyn Outbound>),
}

pub(crate) struct Node {
    pub id: String,
    pub kind: String,
    pub rate: Rate,
    pub component: Box<dyn Component>,
    /// The next tick to run and its time.
    pub clock: TickClock,
    pub inputs: Vec<InputState>,
    pub feeds: Vec<Option<Feed>>,
    pub outputs: Vec<OutputState>,
    pub output_names: Vec<String>,
    pub output_elems: Vec<ElemType>,
    /// Whether a rejected sample on each output has been logged already.
    pub warned: Vec<bool>,
    pub sinks: Vec<Vec<Sink>>,
    pub stats: NodeStats,
}

impl Node {
    pub(crate) fn new(id: String, kind: String, rate: Rate, component: Box<dyn Component>) -> Node {
        Node {
            id,
            kind,
            rate,
            component,
            clock: TickClock::new(rate),
            inputs: Vec::new(),
            feeds: Vec::new(),
            outputs: Vec::new(),
            output_names: Vec::new(),
            output_elems: Vec::new(),
            warned: Vec::new(),
            sinks: Vec::new(),
            stats: NodeStats::default(),
        }
    }
}

pub(crate) struct Partition {
    pub name: Option<String>,
    /// In execution order.
    pub nodes: Vec<Node>,
    pub buffers: Vec<LinkBuffer>,
    pub inbound: Vec<Box<dyn Inbound>>,
    /// Times steps from the CPU's time-stamp counter.
    pub timer: quanta::Clock,
}

impl Default for Partition {
    fn default() -> Self {
        Partition {
            name: None,
            nodes: Vec::new(),
            buffers: Vec::new(),
            inbound: Vec::new(),
            timer: quanta::Clock::new(),
        }
    }
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic with a non-text payload".into()
    }
}

impl Partition {
    /// Runs every tick with time before `end`, then stops every component (also after an error).
    pub(crate) fn run(
        &mut self,
        end: Time,
        mode: ClockMode,
        clock: WallClock,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        let result = self
            .start()
            .and_then(|()| self.ticks(end, mode, clock, abort));
        if result.is_err() {
            abort.store(true, Ordering::Relaxed);
        }
        let stopped = self.stop();
        result.and(stopped)
    }

    pub(crate) fn start(&mut self) -> Result<(), RunError> {
        for node in &mut self.nodes {
            let mut ctx = StartContext {
                id: &node.id,
                rate: node.rate,
            };
            let r = catch_unwind(AssertUnwindSafe(|| node.component.start(&mut ctx)));
            match r {
                Ok(Ok(())) => {}
                Ok(Err(source)) => {
                    return Err(RunError::Start {
                        component: node.id.clone(),
                        kind: node.kind.clone(),
                        source,
                    })
                }
                Err(p) => {
                    return Err(RunError::Panicked {
                        component: node.id.clone(),
                        kind: node.kind.clone(),
                        at: Time::ZERO,
                        message: panic_message(p),
                    })
                }
            }
        }
        Ok(())
    }

    pub(crate) fn stop(&mut self) -> Result<(), RunError> {
        let mut first_err = None;
        for node in &mut self.nodes {
            for sinks in &mut node.sinks {
                for sink in sinks {
                    if let Sink::Out(out) = sink {
                        out.watermark(Time(u64::MAX));
                    }
                }
            }
            let r = catch_unwind(AssertUnwindSafe(|| node.component.stop()));
            let err = match r {
                Ok(Ok(())) => None,
                Ok(Err(source)) => Some(RunError::Stop {
                    component: node.id.clone(),
                    kind: node.kind.clone(),
                    source,
                }),
                Err(p) => Some(RunError::Panicked {
                    component: node.id.clone(),
                    kind: node.kind.clone(),
                    at: node.clock.time(),
                    message: panic_message(p),
                }),
            };
            if first_err.is_none() {
                first_err = err;
            }
        }
        first_err.map_or(Ok(()), Err)
    }

    pub(crate) fn ticks(
        &mut self,
        end: Time,
        mode: ClockMode,
        mut clock: WallClock,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        let Some(mut now) = self.nodes.iter().map(|n| n.clock.time()).min() else {
            return Ok(());
        };
        while now < end {
            if abort.load(Ordering::Relaxed) {
                return Err(RunError::Aborted);
            }
            if mode == ClockMode::Wall {
                clock.wait_until(now);
            }
            // One pass steps the components due now and finds the next instant.
            let mut next = Time(u64::MAX);
            for k in 0..self.nodes.len() {
                if self.nodes[k].clock.time() == now {
                    self.step_node(k, now, mode, clock, abort)?;
                }
                next = next.min(self.nodes[k].clock.time());
            }
            now = next;
        }
        Ok(())
    }

    fn step_node(
        &mut self,
        k: usize,
        now: Time,
        mode: ClockMode,
        clock: WallClock,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        let Partition {
            nodes,
            buffers,
            inbound,
            timer,
            ..
        } = self;
        let node = &mut nodes[k];
        for (input, feed) in node.inputs.iter_mut().zip(node.feeds.iter_mut()) {
            let Some(feed) = feed else { continue };
            let buf = &mut buffers[feed.buffer];
            if let Some(j) = feed.inbound {
                // All samples stamped at or before `now` (before `now` on a feedback link).
                let until = if feed.feedback { now } else { Time(now.0 + 1) };
                inbound[j]
                    .sync(buf, until, mode == ClockMode::Sim, abort)
                    .map_err(|_| RunError::Aborted)?;
            }
            feed.reader.read(buf, now, input);
        }
        // Step time from the TSC (a few ns per read); the wall clock's own time only where lateness needs it.
        let started = if mode == ClockMode::Wall {
            Some(Instant::now())
        } else {
            None
        };
        if let Some(started) = started {
            node.stats
                .lateness_ns
                .saturating_record(clock.lateness_ns(now, started).max(1));
        }
        let mut ctx = StepContext {
            now,
            tick: node.clock.tick(),
            rate: node.rate,
            inputs: &node.inputs,
            outputs: &mut node.outputs,
        };
        let component = &mut node.component;
        // Wall clock times every step (lateness and overruns need it); sim clock samples every
        // SIM_TIMING_EVERY-th tick so that timing does not dominate the cost of small steps.
        let timed = started.is_some() || node.clock.tick() % SIM_TIMING_EVERY == 0;
        let t0 = if timed { timer.raw() } else { 0 };
        let result = catch_unwind(AssertUnwindSafe(|| component.step(&mut ctx)));
        let step_ns = if timed {
            timer.delta_as_nanos(t0, timer.raw())
        } else {
            0
        };
        node.stats.steps += 1;
        if timed {
            node.stats.record_step(step_ns);
        }
        match result {
            Ok(Ok(())) => {}
            Ok(Err(source)) => {
                return Err(RunError::Step {
                    component: node.id.clone(),
                    kind: node.kind.clone(),
                    at: now,
                    source,
                })
            }
            Err(p) => {
                return Err(RunError::Panicked {
                    component: node.id.clone(),
                    kind: node.kind.clone(),
                    at: now,
                    message: panic_message(p),
                })
            }
        }
        node.clock.advance();
        let next_time = node.clock.time();
        let finished = started.map(|s| s + std::time::Duration::from_nanos(step_ns));
        if finished.is_some_and(|f| f > clock.instant_of(next_time)) {
            node.stats.overruns += 1;
        }
        for o in 0..node.outputs.len() {
            let out = &mut node.outputs[o];
            let publish = std::mem::replace(&mut out.publish, true);
            if publish {
                let valid = match node.output_elems[o] {
                    ElemType::F64 => out.values.iter().all(|v| v.is_finite()),
                    ElemType::Bool => out.values.iter().all(|v| *v == 0.0 || *v == 1.0),
                };
                if !valid {
                    node.stats.rejected += 1;
                    if !node.warned[o] {
                        node.warned[o] = true;
                        tracing::warn!(
                            component = %node.id,
                            "output `{}` produced {:?} at {now}; the sample is dropped (consumers keep the previous value) and further ones are counted in the run summary",
                            node.output_names[o],
                            out.values
                        );
                    }
                }
                for sink in &mut node.sinks[o] {
                    match sink {
                        Sink::Local(b) if valid => {
                            buffers[*b].push(now, &out.values);
                        }
                        Sink::Out(tx) if valid => {
                            tx.send(now, &out.values).map_err(|_| RunError::Aborted)?;
                            tx.watermark(next_time);
                        }
                        Sink::Out(tx) => tx.watermark(next_time),
                        Sink::Local(_) => {}
                    }
                }
            } else {
                for sink in &mut node.sinks[o] {
                    if let Sink::Out(tx) = sink {
                        tx.watermark(next_time);
                    }
                }
            }
        }
        Ok(())
    }
}
