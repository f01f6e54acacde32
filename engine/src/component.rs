//! The component API: what a component implements and what it sees while it runs.
//!
//! A component is constructed from its typed params ([`ComponentKind::build`]), declares its ports from the
//! same params ([`ComponentKind::ports`]), and is stepped once per tick of its own rate with a
//! [`StepContext`]. Inputs arrive already resampled to the component's rate; outputs written in `step` are
//! published with the tick's time stamp. `start` and `stop` default to doing nothing.

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::de::DeserializeOwned;
use thiserror::Error;

use crate::port::Ports;
use crate::runtime::io::{InputState, OutputState};
use crate::time::{Rate, Span, Time};

/// A running component. Only `step` is required.
pub trait Component: Send + 'static {
    /// Called once before the first tick (open devices, allocate buffers).
    fn start(&mut self, _ctx: &mut StartContext<'_>) -> Result<(), ComponentError> {
        Ok(())
    }
    /// Called once per tick of the component's rate. Must not allocate, lock or do I/O on a fast loop.
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError>;
    /// Called once after the last tick, also when the graph stops on an error (flush, bring to rest).
    fn stop(&mut self) -> Result<(), ComponentError> {
        Ok(())
    }
}

/// A component type the registry can build from a graph: its kind name, params and ports.
pub trait ComponentKind: Component + Sized {
    /// Typed parameters, deserialized by the engine from the graph's `params` table. Derive
    /// `Deserialize` with `#[serde(deny_unknown_fields)]` and `JsonSchema`; doc comments on the
    /// fields become the parameter docs of `myoflow describe`.
    type Params: DeserializeOwned + JsonSchema;
    /// The name a graph uses, `group.name`, e.g. `filter.butterworth`.
    const KIND: &'static str;
    /// One line saying what the component computes.
    const DOC: &'static str;
    /// The ports an instance with these params has. Reject params that make no sense here.
    fn ports(params: &Self::Params) -> Result<Ports, BuildError>;
    /// Constructs the component.
    fn build(params: Self::Params, env: &BuildEnv) -> Result<Self, BuildError>;
}

/// What a component is told about its place in the graph when it is built.
#[derive(Clone, Debug)]
pub struct BuildEnv {
    /// The component's id in the graph.
    pub id: String,
    /// The component's tick rate.
    pub rate: Rate,
    /// A seed for this component's random numbers, derived from the graph seed and the id.
    pub seed: u64,
    /// The directory relative paths in params are resolved against (the graph file's directory).
    pub base_dir: PathBuf,
}

impl BuildEnv {
    /// An environment for building a component outside any graph (tests, tools).
    pub fn standalone(id: &str, rate: Rate, seed: u64) -> BuildEnv {
        BuildEnv {
            id: id.into(),
            rate,
            seed,
            base_dir: PathBuf::from("."),
        }
    }
    /// Resolves a path given in params against the graph file's directory.
    pub fn resolve(&self, path: &std::path::Path) -> PathBuf {
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.base_dir.join(path)
        }
    }
}

/// Why a component could not be built from its params.
#[derive(Debug, Error)]
pub enum BuildError {
    #[error("param `{param}` {reason}")]
    InvalidParam { param: String, reason: String },
    #[error("cannot open `{path}`: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Invalid(String),
    /// A typed error from the component's own domain (a data file, a model), kept as the source.
    #[error(transparent)]
    Source(Box<dyn std::error::Error + Send + Sync>),
}

impl BuildError {
    /// Wraps a component's own typed error, keeping it inspectable (`downcast_ref`).
    pub fn source(e: impl std::error::Error + Send + Sync + 'static) -> BuildError {
        BuildError::Source(Box::new(e))
    }
    pub fn param(param: &str, reason: impl std::fmt::Display) -> BuildError {
        BuildError::InvalidParam {
            param: param.into(),
            reason: reason.to_string(),
        }
    }
}

/// Why a component failed while running.
#[derive(Debug, Error)]
pub enum ComponentError {
    #[error("{0}")]
    Failed(String),
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
}

impl ComponentError {
    pub fn failed(msg: impl std::fmt::Display) -> ComponentError {
        ComponentError::Failed(msg.to_string())
    }
}

/// What `start` sees.
pub struct StartContext<'a> {
    pub(crate) id: &'a str,
    pub(crate) rate: Rate,
}

impl StartContext<'_> {
    pub fn id(&self) -> &str {
        self.id
    }
    pub fn rate(&self) -> Rate {
        self.rate
    }
}

/// What `step` sees: the tick's time, the resampled inputs and the outputs to write.
///
/// Ports are addressed by index, in the order [`ComponentKind::ports`] declared them. Reading and writing
/// never allocates.
pub struct StepContext<'a> {
    pub(crate) now: Time,
    pub(crate) tick: u64,
    pub(crate) rate: Rate,
    pub(crate) inputs: &'a [InputState],
    pub(crate) outputs: &'a mut [OutputState],
}

impl<'a> StepContext<'a> {
    /// The time of this tick on the graph timeline.
    pub fn now(&self) -> Time {
        self.now
    }
    /// The index of this tick (0 for the first).
    pub fn tick(&self) -> u64 {
        self.tick
    }
    pub fn rate(&self) -> Rate {
        self.rate
    }
    /// The nominal period in seconds.
    pub fn dt(&self) -> f64 {
        1.0 / self.rate.as_hz_f64()
    }
    /// The current value of input `i` (all channels), as resampled by the engine. Before the first
    /// sample arrives (and for an unconnected optional input) every channel reads 0.0 and
    /// [`StepContext::input_stamp`] is `None`.
    pub fn input(&self, i: usize) -> &[f64] {
        &self.inputs[i].values
    }
    /// The current value of input `i` once it has a sample; `None` before the first sample and for an
    /// unconnected optional input (the usual way to read an optional input).
    pub fn input_if_any(&self, i: usize) -> Option<&[f64]> {
        self.inputs[i]
            .stamp
            .map(|_| self.inputs[i].values.as_slice())
    }
    /// Channel 0 of input `i`.
    pub fn input_scalar(&self, i: usize) -> f64 {
        self.inputs[i].values[0]
    }
    /// Channel `ch` of bool input `i`.
    pub fn input_bool(&self, i: usize, ch: usize) -> bool {
        self.inputs[i].values[ch] != 0.0
    }
    /// The time stamp of the newest producer sample behind input `i`'s value.
    pub fn input_stamp(&self, i: usize) -> Option<Time> {
        self.inputs[i].stamp
    }
    /// How old input `i`'s newest sample is at this tick.
    pub fn input_age(&self, i: usize) -> Option<Span> {
        self.inputs[i].stamp.map(|s| self.now.saturating_since(s))
    }
    /// True when input `i` has never received a sample, or its newest sample is older than the
    /// link's `max_age` (never true on age alone for a link without `max_age`).
    pub fn is_stale(&self, i: usize) -> bool {
        let input = &self.inputs[i];
        match (input.stamp, input.max_age) {
            (None, _) => true,
            (Some(s), Some(max)) => self.now.saturating_since(s) > max,
            (Some(_), None) => false,
        }
    }
    /// True when at least one new producer sample reached input `i` since the previous tick.
    pub fn has_new(&self, i: usize) -> bool {
        self.inputs[i].new_samples > 0
    }
    /// Whether input `i` is connected in the graph.
    pub fn is_connected(&self, i: usize) -> bool {
        self.inputs[i].connected
    }
    /// The block of samples that reached window input `i` since the previous tick, oldest first.
    pub fn window(&self, i: usize) -> Window<'_> {
        let input = &self.inputs[i];
        let n = input.window_len;
        Window {
            width: input.values.len(),
            times: &input.window_times[..n],
            values: &input.window_values[..n * input.values.len()],
        }
    }
    /// The values of output `i`, to be written. They keep last tick's values until overwritten.
    pub fn output(&mut self, i: usize) -> &mut [f64] {
        self.outputs[i].publish = true;
        &mut self.outputs[i].values
    }
    /// Writes all channels of output `i`.
    pub fn set_output(&mut self, i: usize, values: &[f64]) {
        self.output(i).copy_from_slice(values);
    }
    /// Writes channel 0 of output `i`.
    pub fn set_scalar(&mut self, i: usize, value: f64) {
        self.output(i)[0] = value;
    }
    /// Writes channel `ch` of bool output `i`.
    pub fn set_bool(&mut self, i: usize, ch: usize, value: bool) {
        self.output(i)[ch] = if value { 1.0 } else { 0.0 };
    }
    /// Writes `f(ch, input[ch])` to channel `ch` of `output` for every channel — the shape of every
    /// element-wise filter. Before `input` has received its first sample nothing is published (consumers
    /// see no placeholder zeros) and it returns false. `input` and `output` must have the same width.
    pub fn map_channels(
        &mut self,
        input: usize,
        output: usize,
        mut f: impl FnMut(usize, f64) -> f64,
    ) -> bool {
        if self.inputs[input].stamp.is_none() {
            self.skip_output(output);
            return false;
        }
        let out = &mut self.outputs[output];
        out.publish = true;
        for (ch, (y, &x)) in out
            .values
            .iter_mut()
            .zip(&self.inputs[input].values)
            .enumerate()
        {
            *y = f(ch, x);
        }
        true
    }
    /// Publishes nothing on output `i` this tick (consumers keep what they had).
    pub fn skip_output(&mut self, i: usize) {
        self.outputs[i].publish = false;
    }
}

/// A block of timed samples delivered to a window input.
#[derive(Clone, Copy, Debug)]
pub struct Window<'a> {
    width: usize,
    times: &'a [Time],
    values: &'a [f64],
}

impl<'a> Window<'a> {
    pub fn len(&self) -> usize {
        self.times.len()
    }
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
    /// Sample `k` (0 = oldest): its time stamp and channels.
    pub fn get(&self, k: usize) -> (Time, &'a [f64]) {
        (
            self.times[k],
            &self.values[k * self.width..(k + 1) * self.width],
        )
    }
    pub fn iter(&self) -> impl Iterator<Item = (Time, &'a [f64])> + 'a {
        let (width, values) = (self.width, self.values);
        self.times
            .iter()
            .enumerate()
            .map(move |(k, t)| (*t, &values[k * width..(k + 1) * width]))
    }
}
