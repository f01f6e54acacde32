//! Unit-testing one component in isolation: build it from params, feed timed samples to its inputs, run
//! it at its rate, read what it published — no TOML, no graph, the same stepping code as a real run.
//!
//! ```
//! use myoflow_engine::{Harness, Ports, Component, ComponentKind, StepContext, ComponentError,
//!     BuildEnv, BuildError, Rate, Span, Time};
//!
//! /// Doubles its input.
//! struct Double;
//! #[derive(serde::Deserialize, schemars::JsonSchema)]
//! #[serde(deny_unknown_fields)]
//! struct NoParams {}
//! impl Component for Double {
//!     fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
//!         let x = ctx.input_scalar(0);
//!         ctx.set_scalar(0, 2.0 * x);
//!         Ok(())
//!     }
//! }
//! impl ComponentKind for Double {
//!     type Params = NoParams;
//!     const KIND: &'static str = "math.double";
//!     const DOC: &'static str = "Doubles its input.";
//!     fn ports(_: &NoParams) -> Result<Ports, BuildError> {
//!         Ok(Ports::new().input("in", 1, "x").output("out", 1, "2x"))
//!     }
//!     fn build(_: NoParams, _: &BuildEnv) -> Result<Self, BuildError> { Ok(Double) }
//! }
//!
//! let mut h = Harness::new::<Double>(NoParams {}, Rate::hz(100)).unwrap();
//! h.feed_series("in", Rate::hz(100), &[1.0, 2.0, 3.0]);
//! h.run_for(Span::from_millis(30)).unwrap();
//! assert_eq!(h.output_channel("out", 0), vec![2.0, 4.0, 6.0]);
//! assert_eq!(h.output("out")[1].0, Time(10_000_000));
//! ```

use std::sync::atomic::AtomicBool;

use crate::component::{BuildEnv, BuildError, ComponentKind};
use crate::plan::Resample;
use crate::port::Ports;
use crate::registry::{parse_params, KindError};
use crate::runtime::io::{InputState, OutputState};
use crate::runtime::partition::{Feed, Node, Partition, Sink};
use crate::runtime::{ClockMode, LinkBuffer, Reader, RunError, WallClock};
use crate::time::{Rate, Span, Time};
use crate::transport::{Inbound, ScriptFeed, Tap};

/// How a harness input is fed: the producer rate it pretends to, its policy and `max_age`.
#[derive(Clone, Copy, Debug)]
pub struct InputLink {
    pub producer_rate: Rate,
    pub policy: Option<Resample>,
    pub max_age: Option<Span>,
}

/// One component, its inputs fed from scripts, its outputs recorded.
pub struct Harness {
    partition: Partition,
    ports: Ports,
    rate: Rate,
    scripts: Vec<Option<ScriptFeed>>,
    links: Vec<Option<InputLink>>,
    taps: Vec<Tap>,
    wired: bool,
    started: bool,
    stopped: bool,
    now: Time,
    abort: AtomicBool,
}

impl Harness {
    /// Builds `K` from typed params at `rate` (seed 0).
    pub fn new<K: ComponentKind>(params: K::Params, rate: Rate) -> Result<Harness, BuildError> {
        Harness::with_env::<K>(params, BuildEnv::standalone(K::KIND, rate, 0))
    }

    /// Builds `K` from typed params in a given environment (seed, base directory).
    pub fn with_env<K: ComponentKind>(
        params: K::Params,
        env: BuildEnv,
    ) -> Result<Harness, BuildError> {
        let ports = K::ports(&params)?;
        let component = K::build(params, &env)?;
        let mut node = Node::new(
            env.id.clone(),
            K::KIND.into(),
            env.rate,
            Box::new(component),
        );
        for spec in &ports.inputs {
            node.inputs.push(InputState::new(spec, None, 1));
            node.feeds.push(None);
        }
        let mut taps = Vec::new();
        for spec in &ports.outputs {
            node.outputs.push(OutputState::new(spec));
            node.output_names.push(spec.name.clone());
            node.output_elems.push(spec.ty.elem);
            node.warned.push(false);
            let tap = Tap::new();
            node.sinks.push(vec![Sink::Out(Box::new(tap.outbound()))]);
            taps.push(tap);
        }
        let n_in = ports.inputs.len();
        Ok(Harness {
            partition: Partition {
                nodes: vec![node],
                ..Partition::default()
            },
            ports,
            rate: env.rate,
            scripts: (0..n_in).map(|_| None).collect(),
            links: vec![None; n_in],
            taps,
            wired: false,
            started: false,
            stopped: false,
            now: Time::ZERO,
            abort: AtomicBool::new(false),
        })
    }

    /// Builds `K` from params written as TOML (`"order = 2\ncutoff_hz = 5.0"`), as a graph would give them.
    pub fn from_toml<K: ComponentKind>(params: &str, rate: Rate) -> Result<Harness, KindError> {
        let table: toml::Table =
            toml::from_str(params).map_err(|e| crate::registry::ParamError {
                path: String::new(),
                message: e.message().to_string(),
            })?;
        let p: K::Params = parse_params(&table)?;
        Ok(Harness::new::<K>(p, rate)?)
    }

    fn input_index(&self, input: &str) -> usize {
        self.ports.input_index(input).unwrap_or_else(|| {
            let names: Vec<&str> = self.ports.inputs.iter().map(|p| p.name.as_str()).collect();
            panic!("the component has no input `{input}`; its inputs are {names:?}")
        })
    }

    /// Sets how `input` is fed. Without this an input fed by [`Harness::feed`] behaves as a link from a
    /// producer at the component's own rate with the engine's default policy.
    pub fn link(&mut self, input: &str, link: InputLink) -> &mut Harness {
        let i = self.input_index(input);
        self.links[i] = Some(link);
        self.scripts[i].get_or_insert_with(ScriptFeed::new);
        self
    }

    /// Queues one sample for `input`, delivered once the component's tick reaches time `t`.
    pub fn feed(&mut self, input: &str, t: Time, values: &[f64]) -> &mut Harness {
        let i = self.input_index(input);
        assert_eq!(
            values.len(),
            self.ports.inputs[i].ty.width,
            "width of input `{input}`"
        );
        self.scripts[i]
            .get_or_insert_with(ScriptFeed::new)
            .push(t, values.to_vec());
        self
    }

    /// Queues a scalar series for `input`, sample `k` at tick `k` of `rate`.
    pub fn feed_series(&mut self, input: &str, rate: Rate, values: &[f64]) -> &mut Harness {
        for (k, v) in values.iter().enumerate() {
            self.feed(input, rate.tick_time(k as u64), &[*v]);
        }
        self
    }

    fn wire(&mut self) {
        if self.wired {
            return;
        }
        self.wired = true;
        let p = &mut self.partition;
        for (i, script) in self.scripts.iter_mut().enumerate() {
            let Some(script) = script.take() else {
                continue;
            };
            let spec = &self.ports.inputs[i];
            let link = self.links[i].unwrap_or(InputLink {
                producer_rate: self.rate,
                policy: None,
                max_age: None,
            });
            let policy = link.policy.unwrap_or_else(|| {
                Resample::default_for(link.producer_rate, self.rate, spec.ty, spec.mode)
            });
            let capacity = link.producer_rate.max_ticks_per_period_of(self.rate) + 4;
            p.buffers.push(LinkBuffer::new(spec.ty.width, capacity));
            p.inbound.push(Box::new(script) as Box<dyn Inbound>);
            let node = &mut p.nodes[0];
            let mut state = InputState::new(spec, link.max_age, capacity);
            state.connected = true;
            node.inputs[i] = state;
            node.feeds[i] = Some(Feed {
                buffer: p.buffers.len() - 1,
                reader: Reader::new(policy, link.producer_rate.period()),
                inbound: Some(p.inbound.len() - 1),
                feedback: false,
            });
        }
    }

    /// Runs every tick in the next `span` of time (calls `start` first the first time).
    pub fn run_for(&mut self, span: Span) -> Result<(), RunError> {
        self.wire();
        if !self.started {
            self.started = true;
            self.partition.start()?;
        }
        let end = self.now + span;
        self.partition
            .ticks(end, ClockMode::Sim, WallClock::starting_now(), &self.abort)?;
        self.now = end;
        Ok(())
    }

    /// Runs exactly `n` more ticks.
    pub fn run_ticks(&mut self, n: u64) -> Result<(), RunError> {
        let done = self.partition.nodes[0].clock.tick();
        let end = self.rate.tick_time(done + n - 1) + Span(1);
        self.run_for(end.saturating_since(self.now))
    }

    /// Calls the component's `stop` (also done when the harness is dropped).
    pub fn finish(&mut self) -> Result<(), RunError> {
        if self.started && !self.stopped {
            self.stopped = true;
            return self.partition.stop();
        }
        Ok(())
    }

    /// Every sample output `name` published: its time stamp and channels.
    pub fn output(&self, name: &str) -> Vec<(Time, Vec<f64>)> {
        self.tap(name).samples()
    }

    /// Channel `ch` of every sample output `name` published.
    pub fn output_channel(&self, name: &str, ch: usize) -> Vec<f64> {
        self.tap(name).channel(ch)
    }

    /// The newest sample output `name` published.
    pub fn last(&self, name: &str) -> Option<Vec<f64>> {
        self.tap(name).samples().pop().map(|(_, v)| v)
    }

    /// Samples the component produced that the engine refused (NaN, infinite, or a bool neither 0 nor 1).
    pub fn rejected(&self) -> u64 {
        self.partition.nodes[0].stats.rejected
    }

    fn tap(&self, name: &str) -> &Tap {
        let o = self.ports.output_index(name).unwrap_or_else(|| {
            let names: Vec<&str> = self.ports.outputs.iter().map(|p| p.name.as_str()).collect();
            panic!("the component has no output `{name}`; its outputs are {names:?}")
        });
        &self.taps[o]
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
