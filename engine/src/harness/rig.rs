//! What both harnesses are: one scheduler partition stepped in simulated time, some inputs fed from
//! scripts, every output recorded — the executor's own stepping code, with no thread and no graph file.

use std::sync::atomic::AtomicBool;

use super::{HarnessError, InputLink};
use crate::port::{InputSpec, OutputSpec};
use crate::runtime::partition::{Feed, Partition, RingFeed, Sink};
use crate::runtime::{RunError, WallClock};
use crate::signal::{LinkBuffer, Reader, Resample};
use crate::time::{ClockMode, Rate, Span, Time};
use crate::transport::{Inbound, ScriptFeed, Tap};

/// An input the harness feeds.
struct FedInput {
    name: String,
    node: usize,
    port: usize,
    spec: InputSpec,
    /// The consuming component's rate.
    rate: Rate,
    script: Option<ScriptFeed>,
    link: Option<InputLink>,
}

/// An output the harness records.
struct RecordedOutput {
    name: String,
    spec: OutputSpec,
    tap: Tap,
}

pub(crate) struct Rig {
    partition: Partition,
    inputs: Vec<FedInput>,
    outputs: Vec<RecordedOutput>,
    wired: bool,
    started: bool,
    stopped: bool,
    now: Time,
    abort: AtomicBool,
}

impl Rig {
    pub fn new(partition: Partition) -> Rig {
        Rig {
            partition,
            inputs: Vec::new(),
            outputs: Vec::new(),
            wired: false,
            started: false,
            stopped: false,
            now: Time::ZERO,
            abort: AtomicBool::new(false),
        }
    }

    /// Lets the harness feed input `port` of node `node` under `name`.
    pub fn expose_input(&mut self, name: String, node: usize, port: usize, spec: InputSpec) {
        let rate = self.partition.nodes[node].clock.rate();
        self.inputs.push(FedInput {
            name,
            node,
            port,
            spec,
            rate,
            script: None,
            link: None,
        });
    }

    /// Records every sample output `port` of node `node` publishes, under `name`.
    pub fn record_output(&mut self, name: String, node: usize, port: usize, spec: OutputSpec) {
        let tap = Tap::new();
        self.partition
            .add_sink(node, port, Sink::Out(Box::new(tap.outbound())));
        self.outputs.push(RecordedOutput { name, spec, tap });
    }

    pub fn node_clock_tick(&self, node: usize) -> u64 {
        self.partition.nodes[node].clock.tick()
    }

    pub fn now(&self) -> Time {
        self.now
    }

    fn input(&mut self, name: &str) -> Result<&mut FedInput, HarnessError> {
        let names = || self.inputs.iter().map(|i| i.name.clone()).collect();
        match self.inputs.iter().position(|i| i.name == name) {
            Some(i) => Ok(&mut self.inputs[i]),
            None => Err(HarnessError::UnknownInput {
                name: name.into(),
                available: names(),
            }),
        }
    }

    pub fn link(&mut self, input: &str, link: InputLink) -> Result<(), HarnessError> {
        let i = self.input(input)?;
        i.link = Some(link);
        i.script.get_or_insert_with(ScriptFeed::new);
        Ok(())
    }

    pub fn feed(&mut self, input: &str, t: Time, values: &[f64]) -> Result<(), HarnessError> {
        if self.wired {
            return Err(HarnessError::FedAfterStart {
                input: input.into(),
            });
        }
        let i = self.input(input)?;
        if values.len() != i.spec.ty.width {
            return Err(HarnessError::Width {
                input: input.into(),
                expected: i.spec.ty.width,
                got: values.len(),
            });
        }
        i.script
            .get_or_insert_with(ScriptFeed::new)
            .push(t, values.to_vec());
        Ok(())
    }

    /// Connects every fed input to its script, with the link it was given or one from a producer at
    /// the consumer's own rate with the engine's default policy.
    fn wire(&mut self) {
        if std::mem::replace(&mut self.wired, true) {
            return;
        }
        let p = &mut self.partition;
        for input in &mut self.inputs {
            let Some(script) = input.script.take() else {
                continue;
            };
            let link = input.link.unwrap_or(InputLink {
                producer_rate: input.rate,
                policy: None,
                max_age: None,
            });
            let (ty, mode) = (input.spec.ty, input.spec.mode);
            let policy = link
                .policy
                .unwrap_or_else(|| Resample::default_for(link.producer_rate, input.rate, ty, mode));
            let capacity = link.producer_rate.max_ticks_per_period_of(input.rate) + 4;
            let signals = &mut p.signals;
            signals.buffers.push(LinkBuffer::new(ty.width, capacity));
            signals.inbound.push(Box::new(script) as Box<dyn Inbound>);
            let feed = Feed::Ring(RingFeed {
                buffer: signals.buffers.len() - 1,
                reader: Reader::new(policy, link.producer_rate.period()),
                inbound: Some(signals.inbound.len() - 1),
                feedback: false,
            });
            p.connect(
                input.node,
                input.port,
                &input.spec,
                feed,
                link.max_age,
                capacity,
            );
        }
    }

    /// Starts the timeline at `t` instead of zero, as a host joining a run under way does: every
    /// component's first tick is its first at or after `t`. Before the first run only.
    pub fn join_at(&mut self, t: Time) {
        if self.started {
            return;
        }
        for node in &mut self.partition.nodes {
            let rate = node.clock.rate();
            node.clock = crate::time::TickClock::at_tick(rate, rate.ticks_before(t));
        }
        self.now = t;
    }

    /// Runs every tick in the next `span` of time (calls `start` first the first time).
    pub fn run_for(&mut self, span: Span) -> Result<(), RunError> {
        self.wire();
        if !std::mem::replace(&mut self.started, true) {
            self.partition.start(ClockMode::Sim)?;
        }
        let end = self.now + span;
        self.partition
            .ticks(end, ClockMode::Sim, WallClock::starting_now(), &self.abort)?;
        self.now = end;
        Ok(())
    }

    /// Calls every component's `stop` (also done when the harness is dropped).
    pub fn finish(&mut self) -> Result<(), RunError> {
        if self.started && !std::mem::replace(&mut self.stopped, true) {
            return self.partition.stop();
        }
        Ok(())
    }

    fn recorded(&self, name: &str) -> Result<&RecordedOutput, HarnessError> {
        self.outputs
            .iter()
            .find(|o| o.name == name)
            .ok_or_else(|| HarnessError::UnknownOutput {
                name: name.into(),
                available: self.outputs.iter().map(|o| o.name.clone()).collect(),
            })
    }

    pub fn output(&self, name: &str) -> Result<Vec<(Time, Vec<f64>)>, HarnessError> {
        Ok(self.recorded(name)?.tap.samples())
    }

    /// The index of channel `channel` of output `name`: a number, or a name the output gives it.
    pub fn channel(&self, name: &str, channel: Channel<'_>) -> Result<usize, HarnessError> {
        let out = self.recorded(name)?;
        let index = match channel {
            Channel::Index(i) => Some(i).filter(|&i| i < out.spec.ty.width),
            Channel::Named(c) => out.spec.channel(c),
        };
        index.ok_or_else(|| HarnessError::UnknownChannel {
            output: name.into(),
            channel: match channel {
                Channel::Index(i) => i.to_string(),
                Channel::Named(c) => c.into(),
            },
            available: if out.spec.channels.is_empty() {
                format!("0 to {}", out.spec.ty.width.saturating_sub(1))
            } else {
                out.spec.channels.join(", ")
            },
        })
    }

    pub fn rejected(&self) -> u64 {
        self.partition.about.iter().map(|a| a.stats.rejected).sum()
    }
}

/// A channel of an output: by number, or by the name the output gives it.
#[derive(Clone, Copy, Debug)]
pub enum Channel<'a> {
    Index(usize),
    Named(&'a str),
}

impl From<usize> for Channel<'_> {
    fn from(i: usize) -> Self {
        Channel::Index(i)
    }
}

impl<'a> From<&'a str> for Channel<'a> {
    fn from(name: &'a str) -> Self {
        Channel::Named(name)
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
