//! Unit-testing components in isolation: one component ([`Harness`]) or a few wired from a TOML snippet
//! ([`GraphHarness`]), inputs fed with timed samples, run at their rates, what they published read back
//! by port name — no graph file, the same stepping code as a real run.
//!
//! ```
//! use myoflow_engine::{
//!     BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Harness, Input,
//!     Output, Rate, Span, StepContext, Time,
//! };
//!
//! /// Doubles its input.
//! struct Double { ports: DoublePorts }
//! #[derive(Clone, Copy)]
//! struct DoublePorts { input: Input, out: Output }
//! #[derive(serde::Deserialize, schemars::JsonSchema)]
//! #[serde(deny_unknown_fields)]
//! struct NoParams {}
//!
//! impl Component for Double {
//!     fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
//!         let x = ctx.scalar(self.ports.input);
//!         ctx.write_scalar(self.ports.out, 2.0 * x);
//!         Ok(())
//!     }
//! }
//! impl ComponentKind for Double {
//!     type Params = NoParams;
//!     type Ports = DoublePorts;
//!     const KIND: &'static str = "math.double";
//!     const DOC: &'static str = "Doubles its input.";
//!     fn declare(_: &NoParams, cx: &mut DeclareContext<'_>) -> Result<DoublePorts, BuildError> {
//!         Ok(DoublePorts { input: cx.input("in", 1, "x"), out: cx.output("out", 1, "2x") })
//!     }
//!     fn build(_: &NoParams, ports: DoublePorts, _: &BuildEnv) -> Result<Self, BuildError> {
//!         Ok(Double { ports })
//!     }
//! }
//!
//! let rate = Rate::hz(100).unwrap();
//! let mut h = Harness::new::<Double>(NoParams {}, rate).unwrap();
//! h.feed_series("in", rate, &[1.0, 2.0, 3.0]).unwrap();
//! h.run_for(Span::from_millis(30)).unwrap();
//! assert_eq!(h.output_channel("out", 0).unwrap(), vec![2.0, 4.0, 6.0]);
//! assert_eq!(h.output("out").unwrap()[1].0, Time(10_000_000));
//! assert!(h.feed("typo", Time::ZERO, &[1.0]).is_err());
//! ```

mod rig;
mod subgraph;

pub use rig::Channel;
pub use subgraph::GraphHarness;

use thiserror::Error;

use crate::component::guard::{self, catch};
use crate::component::{BuildEnv, BuildError, ComponentKind, DeclareContext};
use crate::registry::{parse_params, KindError, ParamError};
use crate::runtime::partition::Partition;
use crate::runtime::RunError;
use crate::signal::Resample;
use crate::time::{Rate, Span, Time};
use rig::Rig;

/// How a harness input is fed: the producer rate it pretends to, its policy and `max_age`.
#[derive(Clone, Copy, Debug)]
pub struct InputLink {
    pub producer_rate: Rate,
    pub policy: Option<Resample>,
    pub max_age: Option<Span>,
}

/// What a harness was asked that the component(s) under test cannot do.
#[derive(Debug, Error)]
pub enum HarnessError {
    #[error("no input `{name}` to feed; the inputs are {available:?}")]
    UnknownInput {
        name: String,
        available: Vec<String>,
    },
    #[error("no output `{name}`; the outputs are {available:?}")]
    UnknownOutput {
        name: String,
        available: Vec<String>,
    },
    #[error("output `{output}` has no channel `{channel}`; its channels are {available}")]
    UnknownChannel {
        output: String,
        channel: String,
        available: String,
    },
    #[error("input `{input}` has {expected} channel(s), but a sample of {got} was fed")]
    Width {
        input: String,
        expected: usize,
        got: usize,
    },
    #[error(
        "input `{input}` was fed after the run started; feed every sample before the first run"
    )]
    FedAfterStart { input: String },
}

/// One component, its inputs fed from scripts, its outputs recorded. Ports are named as the component
/// declares them (`"in"`, `"out"`).
pub struct Harness {
    rig: Rig,
    rate: Rate,
}

impl Harness {
    /// Builds `K` from typed params at `rate` (seed 0), checking them as a graph's load would.
    pub fn new<K: ComponentKind>(params: K::Params, rate: Rate) -> Result<Harness, BuildError> {
        Harness::with_env::<K>(params, BuildEnv::standalone(K::KIND, rate, 0))
    }

    /// Builds `K` from typed params in a given environment (seed, base directory).
    pub fn with_env<K: ComponentKind>(
        params: K::Params,
        env: BuildEnv,
    ) -> Result<Harness, BuildError> {
        let mut cx = DeclareContext::standalone(&env.id, env.rate, &env.base_dir);
        let handles = K::declare(&params, &mut cx)?;
        let ports = cx.finish()?;
        let component = K::build(&params, handles, &env)?;
        let mut partition = Partition::new(None);
        partition.add_node(
            env.id.clone(),
            K::KIND.into(),
            env.rate,
            guard::boxed(component),
            &ports,
        );
        let mut rig = Rig::new(partition);
        for (i, spec) in ports.inputs.iter().enumerate() {
            rig.expose_input(spec.name.clone(), 0, i, spec.clone());
        }
        for (o, spec) in ports.outputs.iter().enumerate() {
            rig.record_output(spec.name.clone(), 0, o, spec.clone());
        }
        Ok(Harness {
            rig,
            rate: env.rate,
        })
    }

    /// Builds `K` from params written as TOML (`"order = 2\ncutoff_hz = 5.0"`), as a graph would give
    /// them; a panic while checking or building is an error, as in a graph.
    pub fn from_toml<K: ComponentKind>(params: &str, rate: Rate) -> Result<Harness, KindError> {
        Harness::from_toml_in::<K>(params, BuildEnv::standalone(K::KIND, rate, 0))
    }

    /// As [`Harness::from_toml`], in a given environment (seed, base directory).
    pub fn from_toml_in<K: ComponentKind>(
        params: &str,
        env: BuildEnv,
    ) -> Result<Harness, KindError> {
        let table: toml::Table = toml::from_str(params).map_err(|e| ParamError {
            path: String::new(),
            message: e.message().to_string(),
        })?;
        let p: K::Params = parse_params(table)?;
        match catch(|| Harness::with_env::<K>(p, env)) {
            Ok(built) => Ok(built?),
            Err(message) => Err(KindError::Panicked {
                during: "checking its params or building",
                message,
            }),
        }
    }

    /// Sets how `input` is fed. Without this an input behaves as a link from a producer at the
    /// component's own rate with the engine's default policy.
    pub fn link(&mut self, input: &str, link: InputLink) -> Result<&mut Harness, HarnessError> {
        self.rig.link(input, link)?;
        Ok(self)
    }

    /// Queues one sample for `input`, delivered once the component's tick reaches time `t`.
    pub fn feed(
        &mut self,
        input: &str,
        t: Time,
        values: &[f64],
    ) -> Result<&mut Harness, HarnessError> {
        self.rig.feed(input, t, values)?;
        Ok(self)
    }

    /// Queues a one-channel series for `input`, sample `k` at tick `k` of `rate`.
    pub fn feed_series(
        &mut self,
        input: &str,
        rate: Rate,
        values: &[f64],
    ) -> Result<&mut Harness, HarnessError> {
        for (k, v) in values.iter().enumerate() {
            self.rig.feed(input, rate.tick_time(k as u64), &[*v])?;
        }
        Ok(self)
    }

    /// Queues a series of multi-channel samples for `input`, row `k` at tick `k` of `rate`.
    pub fn feed_rows<R: AsRef<[f64]>>(
        &mut self,
        input: &str,
        rate: Rate,
        rows: &[R],
    ) -> Result<&mut Harness, HarnessError> {
        for (k, row) in rows.iter().enumerate() {
            self.rig
                .feed(input, rate.tick_time(k as u64), row.as_ref())?;
        }
        Ok(self)
    }

    /// Starts the component's timeline at `t`, as on a host that joins a run under way (restarted):
    /// its first tick is its first at or after `t`. Call before the first run.
    pub fn join_at(&mut self, t: Time) -> &mut Harness {
        self.rig.join_at(t);
        self
    }

    /// Runs every tick in the next `span` of time (calls `start` first the first time).
    pub fn run_for(&mut self, span: Span) -> Result<(), RunError> {
        self.rig.run_for(span)
    }

    /// Runs exactly `n` more ticks.
    pub fn run_ticks(&mut self, n: u64) -> Result<(), RunError> {
        if n == 0 {
            return Ok(());
        }
        let done = self.rig.node_clock_tick(0);
        let end = self.rate.tick_time(done + n - 1) + Span(1);
        self.rig.run_for(end.saturating_since(self.rig.now()))
    }

    /// Calls the component's `stop` (also done when the harness is dropped).
    pub fn finish(&mut self) -> Result<(), RunError> {
        self.rig.finish()
    }

    /// Every sample output `name` published: its time stamp and channels.
    pub fn output(&self, name: &str) -> Result<Vec<(Time, Vec<f64>)>, HarnessError> {
        self.rig.output(name)
    }

    /// One channel of every sample output `name` published: by number, or by the name the output
    /// gives it (`h.output_channel("trial", "rms_m")`).
    pub fn output_channel<'a>(
        &self,
        name: &str,
        channel: impl Into<Channel<'a>>,
    ) -> Result<Vec<f64>, HarnessError> {
        let ch = self.rig.channel(name, channel.into())?;
        Ok(self.rig.output(name)?.iter().map(|(_, v)| v[ch]).collect())
    }

    /// The newest sample output `name` published.
    pub fn last(&self, name: &str) -> Result<Option<Vec<f64>>, HarnessError> {
        Ok(self.rig.output(name)?.pop().map(|(_, v)| v))
    }

    /// Samples the component produced that the engine refused (NaN, infinite, or a bool neither 0 nor 1).
    pub fn rejected(&self) -> u64 {
        self.rig.rejected()
    }
}
