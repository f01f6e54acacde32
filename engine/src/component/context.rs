//! What a component sees: at load time the [`DeclareContext`] it declares its ports in, before the first
//! tick the [`StartContext`], and every tick the [`StepContext`] its handles read and write through.

use std::path::{Path, PathBuf};

use super::error::BuildError;
use crate::port::{
    BoolInput, BoolOutput, ElemType, Input, InputMode, InputPort, InputSpec, Output, OutputPort,
    OutputSpec, PortList, PortType, WindowInput, MAX_WIDTH,
};
use crate::signal::{InputState, OutputState};
use crate::time::{Rate, Span, TickClock, Time};

/// Where a component's params are checked and its ports declared: its id, its rate, the graph's folder.
///
/// Each declaring method returns the handle `step` later reaches the port by. Port names are the ones a
/// graph links (`inputs.emg = "subject.emg"`): letters, digits and `_`, unique among the component's
/// inputs and among its outputs; widths are 1 to [`MAX_WIDTH`] channels. A declaration that breaks
/// these fails the component's load with a message naming the port.
pub struct DeclareContext<'a> {
    id: &'a str,
    rate: Rate,
    base_dir: &'a Path,
    ports: PortList,
    /// Whether the component is part of a graph file, whose outputs are confined
    /// ([`DeclareContext::resolve_output`]); a component tested alone writes where its params say.
    in_graph: bool,
}

impl<'a> DeclareContext<'a> {
    pub(crate) fn new(id: &'a str, rate: Rate, base_dir: &'a Path) -> DeclareContext<'a> {
        DeclareContext {
            id,
            rate,
            base_dir,
            ports: PortList::default(),
            in_graph: true,
        }
    }
    /// A context for a component built alone (the test harness), outside any graph file.
    pub(crate) fn standalone(id: &'a str, rate: Rate, base_dir: &'a Path) -> DeclareContext<'a> {
        DeclareContext {
            in_graph: false,
            ..DeclareContext::new(id, rate, base_dir)
        }
    }
    /// The component's id in the graph.
    pub fn id(&self) -> &str {
        self.id
    }
    /// The component's tick rate.
    pub fn rate(&self) -> Rate {
        self.rate
    }
    /// The folder relative paths in params are resolved against (the graph file's).
    pub fn base_dir(&self) -> &Path {
        self.base_dir
    }
    /// Resolves a path given in params against the graph file's folder.
    pub fn resolve(&self, path: &Path) -> PathBuf {
        super::resolve(self.base_dir, path)
    }
    /// Resolves a path the component will write (param `param`); in a graph file it is refused
    /// unless it lies under the graph file's folder or the current directory (or the user allowed any
    /// path).
    pub fn resolve_output(&self, param: &str, path: &Path) -> Result<PathBuf, BuildError> {
        let resolved = self.resolve(path);
        if self.in_graph {
            super::outputs::check_output(&resolved, self.base_dir)
                .map_err(|message| BuildError::param(param, message))?;
            super::outputs::declare_output(&resolved);
        }
        Ok(resolved)
    }

    fn push_input(&mut self, name: &str, elem: ElemType, width: usize, doc: &str) -> usize {
        self.ports.inputs.push(InputSpec {
            name: name.into(),
            ty: PortType { elem, width },
            required: true,
            mode: InputMode::Value,
            doc: doc.into(),
        });
        self.ports.inputs.len() - 1
    }
    fn push_output(&mut self, name: &str, elem: ElemType, width: usize, doc: &str) -> usize {
        self.ports.outputs.push(OutputSpec {
            name: name.into(),
            ty: PortType { elem, width },
            doc: doc.into(),
            channels: Vec::new(),
            unit: String::new(),
        });
        self.ports.outputs.len() - 1
    }

    /// Names the channels of `output` and states their unit (either may be empty), for recordings
    /// and tools: `cx.describe(emg, &["biceps", "triceps"], "V")`. A list of names must have one per
    /// channel.
    pub fn describe(&mut self, output: impl OutputPort, channels: &[&str], unit: &str) {
        let spec = &mut self.ports.outputs[output.index()];
        if channels.is_empty() || channels.len() == spec.ty.width {
            spec.channels = channels.iter().map(|c| c.to_string()).collect();
        }
        spec.unit = unit.to_string();
    }

    /// A required `f64` input of `width` channels, resampled to one value per tick.
    pub fn input(&mut self, name: &str, width: usize, doc: &str) -> Input {
        Input(self.push_input(name, ElemType::F64, width, doc))
    }
    /// An `f64` input that may be left unconnected (it then reads as never received).
    pub fn optional_input(&mut self, name: &str, width: usize, doc: &str) -> Input {
        let i = self.push_input(name, ElemType::F64, width, doc);
        self.ports.inputs[i].required = false;
        Input(i)
    }
    /// A required `bool` input.
    pub fn bool_input(&mut self, name: &str, width: usize, doc: &str) -> BoolInput {
        BoolInput(self.push_input(name, ElemType::Bool, width, doc))
    }
    /// A `bool` input that may be left unconnected (every channel then reads false).
    pub fn optional_bool_input(&mut self, name: &str, width: usize, doc: &str) -> BoolInput {
        let i = self.push_input(name, ElemType::Bool, width, doc);
        self.ports.inputs[i].required = false;
        BoolInput(i)
    }
    /// A required `f64` input that receives every sample since the previous tick as a block.
    pub fn window_input(&mut self, name: &str, width: usize, doc: &str) -> WindowInput {
        let i = self.push_input(name, ElemType::F64, width, doc);
        self.ports.inputs[i].mode = InputMode::Window;
        WindowInput(i)
    }
    /// An `f64` output of `width` channels.
    pub fn output(&mut self, name: &str, width: usize, doc: &str) -> Output {
        Output(self.push_output(name, ElemType::F64, width, doc))
    }
    /// An `f64` output whose channels have names (a row of results, read by column name).
    pub fn named_output(&mut self, name: &str, channels: &[&str], doc: &str) -> Output {
        let o = self.push_output(name, ElemType::F64, channels.len(), doc);
        self.ports.outputs[o].channels = channels.iter().map(|c| c.to_string()).collect();
        Output(o)
    }
    /// A `bool` output of `width` channels.
    pub fn bool_output(&mut self, name: &str, width: usize, doc: &str) -> BoolOutput {
        BoolOutput(self.push_output(name, ElemType::Bool, width, doc))
    }

    /// The ports declared, once they are known to be well-formed.
    pub(crate) fn finish(self) -> Result<PortList, BuildError> {
        let ports = self.ports;
        let inputs = ports.inputs.iter().map(|p| ("input", &p.name, p.ty.width));
        let outputs = ports
            .outputs
            .iter()
            .map(|p| ("output", &p.name, p.ty.width));
        let mut seen = std::collections::HashSet::new();
        for (role, name, width) in inputs.chain(outputs) {
            let problem = if !valid_port_name(name) {
                Some("a port name is letters, digits and `_`".to_string())
            } else if width == 0 {
                Some("it would have no channels; check the params that set its width".into())
            } else if width > MAX_WIDTH {
                Some(format!(
                    "it would have {width} channels, more than the {MAX_WIDTH} a port may have"
                ))
            } else if !seen.insert((role, name)) {
                Some(format!("the component declares two {role}s of that name"))
            } else {
                None
            };
            if let Some(reason) = problem {
                return Err(BuildError::Port {
                    role,
                    port: name.clone(),
                    reason,
                });
            }
        }
        Ok(ports)
    }
}

fn valid_port_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// What `start` sees.
pub struct StartContext<'a> {
    pub(crate) id: &'a str,
    pub(crate) rate: Rate,
    pub(crate) clock: crate::time::ClockMode,
}

impl StartContext<'_> {
    /// Whether the run is in simulated time (as fast as it goes; a component may wait on its own
    /// work) or in wall-clock time (a component that waits makes the graph late).
    pub fn clock(&self) -> crate::time::ClockMode {
        self.clock
    }
    pub fn id(&self) -> &str {
        self.id
    }
    pub fn rate(&self) -> Rate {
        self.rate
    }
}

/// What `step` sees: the tick's time, the resampled inputs and the outputs to write, each reached
/// through the handle its declaration returned. Reading and writing never allocates.
pub struct StepContext<'a> {
    /// The component's clock (and rate), at this tick.
    pub(crate) clock: &'a TickClock,
    /// The component's inputs, and the partition's input values they point into.
    pub(crate) inputs: &'a [InputState],
    pub(crate) input_values: &'a [f64],
    /// The component's outputs, and the partition's output values they point into.
    pub(crate) outputs: &'a mut [OutputState],
    pub(crate) output_values: &'a mut [f64],
}

impl<'a> StepContext<'a> {
    /// The time of this tick on the graph timeline.
    #[inline]
    pub fn now(&self) -> Time {
        self.clock.time()
    }
    /// The index of this tick (0 for the first).
    #[inline]
    pub fn tick(&self) -> u64 {
        self.clock.tick()
    }
    pub fn rate(&self) -> Rate {
        self.clock.rate()
    }
    /// The nominal period in seconds.
    pub fn dt(&self) -> f64 {
        1.0 / self.clock.rate().as_hz_f64()
    }

    #[inline]
    fn state(&self, input: impl InputPort) -> &InputState {
        &self.inputs[input.index()]
    }
    /// The channels of input `i`.
    #[inline]
    fn values_of(&self, i: usize) -> &'a [f64] {
        let (inputs, values): (&'a [InputState], &'a [f64]) = (self.inputs, self.input_values);
        let state = &inputs[i];
        &values[state.values()]
    }
    /// The channels of output `o`, marked to be published.
    #[inline]
    fn output_of(&mut self, o: usize) -> &mut [f64] {
        let state = &mut self.outputs[o];
        // Written only when it changes, so that a tick leaves the output states' memory clean.
        if !state.publish {
            state.publish = true;
        }
        &mut self.output_values[state.values()]
    }

    /// The current value of `input` (all channels), as resampled by the engine. Before the first
    /// sample arrives (and for an unconnected optional input) every channel reads 0.0 and
    /// [`StepContext::stamp`] is `None`.
    #[inline]
    pub fn read(&self, input: Input) -> &'a [f64] {
        self.values_of(input.0)
    }
    /// The current value of `input` once it has a sample; `None` before the first sample and for an
    /// unconnected optional input (the usual way to read an optional input).
    #[inline]
    pub fn read_if_any(&self, input: Input) -> Option<&'a [f64]> {
        self.inputs[input.0]
            .has_stamp()
            .then(|| self.values_of(input.0))
    }
    /// Channel 0 of `input`.
    #[inline]
    pub fn scalar(&self, input: Input) -> f64 {
        self.values_of(input.0)[0]
    }
    /// Channel `ch` of a bool input (false before its first sample).
    pub fn read_bool(&self, input: BoolInput, ch: usize) -> bool {
        self.values_of(input.0)[ch] != 0.0
    }
    /// The block of samples that reached a window input since the previous tick, oldest first.
    pub fn window(&self, input: WindowInput) -> Window<'_> {
        let state = &self.inputs[input.0];
        match state.window.as_deref() {
            Some(block) => Window {
                width: state.width(),
                times: &block.times[..block.len],
                values: &block.values[..block.len * state.width()],
            },
            None => Window {
                width: state.width(),
                times: &[],
                values: &[],
            },
        }
    }
    /// The time stamp of the newest producer sample behind `input`'s value.
    #[inline]
    pub fn stamp(&self, input: impl InputPort) -> Option<Time> {
        self.state(input).stamp()
    }
    /// How old `input`'s newest sample is at this tick.
    pub fn age(&self, input: impl InputPort) -> Option<Span> {
        self.state(input)
            .stamp()
            .map(|s| self.now().saturating_since(s))
    }
    /// True when `input` has never received a sample, or its newest sample is older than the link's
    /// `max_age` (never true on age alone for a link without `max_age`).
    pub fn is_stale(&self, input: impl InputPort) -> bool {
        let state = self.state(input);
        match (state.stamp(), state.max_age()) {
            (None, _) => true,
            (Some(s), Some(max)) => self.now().saturating_since(s) > max,
            (Some(_), None) => false,
        }
    }
    /// True when at least one new producer sample reached `input` since the previous tick.
    pub fn has_new(&self, input: impl InputPort) -> bool {
        self.state(input).has_new(self.clock.previous())
    }
    /// Whether `input` is connected in the graph.
    #[inline]
    pub fn is_connected(&self, input: impl InputPort) -> bool {
        self.state(input).connected
    }

    /// The values of `output`, to be written. They keep last tick's values until overwritten.
    #[inline]
    pub fn output(&mut self, output: Output) -> &mut [f64] {
        self.output_of(output.0)
    }
    /// Writes all channels of `output`.
    #[inline]
    pub fn write(&mut self, output: Output, values: &[f64]) {
        self.output(output).copy_from_slice(values);
    }
    /// Writes channel 0 of `output`.
    #[inline]
    pub fn write_scalar(&mut self, output: Output, value: f64) {
        self.output(output)[0] = value;
    }
    /// Writes channel `ch` of a bool output.
    pub fn write_bool(&mut self, output: BoolOutput, ch: usize, value: bool) {
        self.output_of(output.0)[ch] = if value { 1.0 } else { 0.0 };
    }
    /// Publishes nothing on `output` this tick (consumers keep what they had).
    #[inline]
    pub fn skip(&mut self, output: impl OutputPort) {
        self.outputs[output.index()].publish = false;
    }
    /// Writes `f(ch, input[ch])` to channel `ch` of `output` for every channel — the shape of every
    /// element-wise filter. Before `input` has received its first sample nothing is published (consumers
    /// see no placeholder zeros) and it returns false. `input` and `output` must have the same width.
    pub fn map_channels(
        &mut self,
        input: Input,
        output: Output,
        mut f: impl FnMut(usize, f64) -> f64,
    ) -> bool {
        if !self.inputs[input.0].has_stamp() {
            self.outputs[output.0].publish = false;
            return false;
        }
        let x = self.values_of(input.0);
        for (ch, (y, &x)) in self.output_of(output.0).iter_mut().zip(x).enumerate() {
            *y = f(ch, x);
        }
        true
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
