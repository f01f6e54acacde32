//! Every port's state and every link's samples of one partition, in flat arrays laid out node after
//! node in execution order, so that a tick walks each array front to back: the input states (and
//! where each input's samples come from), the output states (and where each output's samples go),
//! the values of both, the rings, and the inbound links.

use std::ops::Range;
use std::sync::atomic::AtomicBool;

use crate::port::{ElemType, InputSpec, PortList};
use crate::runtime::error::RunError;
use crate::signal::{DirectTarget, InputState, LinkBuffer, OutputState, Reader};
use crate::time::{Span, Time};
use crate::transport::{Inbound, Outbound};

/// Where an input's samples come from.
pub(crate) enum Feed {
    /// Nothing: an optional input left unconnected.
    Unconnected,
    /// Its producer, on this thread, writes each valid sample straight into the input as it publishes
    /// (a `hold` link within one partition). Every sample such a producer publishes is stamped at or
    /// before the consumer's current instant, so the newest one is exactly what `hold` would take from
    /// a ring; the ring and its reader are skipped.
    Direct {
        /// Whether the producer steps after the consumer (a feedback link).
        feedback: bool,
    },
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

/// Where an output's samples go besides the inputs it writes directly.
pub(crate) enum Sink {
    /// A buffer of this partition (producer and consumer on the same thread).
    Local(usize),
    /// Another thread, another host, or a tap.
    Out(Box<dyn Outbound>),
}

/// Where one output's samples go besides the inputs it writes directly, and what only a refused
/// sample needs: off the path a tick walks (its [`OutputState`] holds what a tick needs).
pub(crate) struct Route {
    pub name: String,
    /// Whether a rejected sample has been logged already.
    pub warned: bool,
    pub sinks: Vec<Sink>,
}

/// A run stopped while a sample was on its way (another thread or host ended it).
#[derive(Debug)]
pub(crate) struct Aborted;

impl From<Aborted> for RunError {
    fn from(_: Aborted) -> RunError {
        RunError::Aborted
    }
}

#[derive(Default)]
pub(crate) struct Signals {
    pub inputs: Vec<InputState>,
    /// One per input, beside `inputs`.
    pub feeds: Vec<Feed>,
    pub input_values: Vec<f64>,
    pub outputs: Vec<OutputState>,
    /// One per output, beside `outputs`.
    pub routes: Vec<Route>,
    pub output_values: Vec<f64>,
    /// The inputs each output writes directly besides its first (which its state holds), each
    /// output's together.
    pub direct: Vec<DirectTarget>,
    pub buffers: Vec<LinkBuffer>,
    pub inbound: Vec<Box<dyn Inbound>>,
}

impl Signals {
    /// Appends the ports of a node, every input unconnected and every output going nowhere yet; where
    /// its inputs and its outputs lie.
    pub(crate) fn add_ports(&mut self, ports: &PortList) -> (Range<usize>, Range<usize>) {
        let first_input = self.inputs.len();
        for spec in &ports.inputs {
            let at = self.input_values.len();
            self.input_values.resize(at + spec.ty.width, 0.0);
            self.inputs.push(InputState::new(spec, None, 1, at));
            self.feeds.push(Feed::Unconnected);
        }
        let first_output = self.outputs.len();
        for spec in &ports.outputs {
            let at = self.output_values.len();
            self.output_values.resize(at + spec.ty.width, 0.0);
            self.outputs.push(OutputState::new(spec, at));
            self.routes.push(Route {
                name: spec.name.clone(),
                warned: false,
                sinks: Vec::new(),
            });
        }
        (
            first_input..self.inputs.len(),
            first_output..self.outputs.len(),
        )
    }

    /// Feeds input `slot` (declared as `spec`) from `feed`, with the link's `max_age` and a window
    /// block of `capacity`.
    pub(crate) fn connect(
        &mut self,
        slot: usize,
        spec: &InputSpec,
        feed: Feed,
        max_age: Option<Span>,
        capacity: usize,
    ) {
        let mut state = InputState::new(spec, max_age, capacity, self.inputs[slot].at());
        state.connected = true;
        if let Feed::Direct { feedback } = feed {
            state.direct = true;
            state.feedback = feedback;
        }
        self.inputs[slot] = state;
        self.feeds[slot] = feed;
    }

    /// Sends output `slot`'s samples to `sink` as well.
    pub(crate) fn add_sink(&mut self, slot: usize, sink: Sink) {
        self.routes[slot].sinks.push(sink);
        self.outputs[slot].has_sinks = true;
    }

    /// Makes each `(output, input)` pair a direct link: the output writes the input as it publishes.
    /// Called once, with every pair of the partition.
    pub(crate) fn set_direct(&mut self, mut pairs: Vec<(usize, usize)>) {
        pairs.sort_by_key(|&(output, _)| output);
        self.direct.clear();
        let mut pairs = pairs.iter().peekable();
        for (o, out) in self.outputs.iter_mut().enumerate() {
            let start = self.direct.len();
            while let Some(&(_, input)) = pairs.next_if(|&&(output, _)| output == o) {
                let to = &self.inputs[input];
                assert_eq!(
                    out.width(),
                    to.width(),
                    "a direct link joins ports of one width"
                );
                debug_assert!(to.direct, "connected as a direct feed");
                let target = DirectTarget {
                    input: slot32(input),
                    at: slot32(to.at()),
                };
                if out.first == DirectTarget::NONE {
                    out.first = target;
                } else {
                    self.direct.push(target);
                }
            }
            out.more = (slot32(start), slot32(self.direct.len()));
        }
    }

    /// Brings the values of `inputs` up to `now`: a direct input has been written by its producer
    /// already; for every other, samples arrived from other threads or hosts are moved into their
    /// buffers, then each buffer is read with its link's policy (`sim`: in simulated time). Called only
    /// for a node with a ring-fed input.
    #[inline]
    pub(crate) fn read_inputs(
        &mut self,
        inputs: Range<usize>,
        now: Time,
        sim: bool,
        abort: &AtomicBool,
    ) -> Result<(), Aborted> {
        for i in inputs {
            let input = &self.inputs[i];
            if input.connected && !input.direct {
                self.read_ring(i, now, sim, abort)?;
            }
        }
        Ok(())
    }

    /// Reads input `i` from its ring (kept out of line: the direct path is the common one).
    #[inline(never)]
    fn read_ring(
        &mut self,
        i: usize,
        now: Time,
        sim: bool,
        abort: &AtomicBool,
    ) -> Result<(), Aborted> {
        let Feed::Ring(feed) = &mut self.feeds[i] else {
            return Ok(());
        };
        let buf = &mut self.buffers[feed.buffer];
        if let Some(j) = feed.inbound {
            // All samples stamped at or before `now` (before `now` on a feedback link).
            let until = if feed.feedback { now } else { Time(now.0 + 1) };
            self.inbound[j]
                .sync(buf, until, sim, abort)
                .map_err(|_| Aborted)?;
        }
        let input = &mut self.inputs[i];
        let values = &mut self.input_values[input.values()];
        feed.reader.read(buf, now, input, values);
        Ok(())
    }

    /// Publishes what a step wrote on `outputs`: valid samples to every input written directly and
    /// every sink, a watermark to every outbound one; the number of samples refused (`id`: whose
    /// outputs, for the log).
    #[inline(always)]
    pub(crate) fn publish(
        &mut self,
        outputs: Range<usize>,
        id: &str,
        now: Time,
        next: Time,
    ) -> Result<u64, Aborted> {
        let mut rejected = 0;
        for o in outputs {
            let out = &mut self.outputs[o];
            let (publish, has_sinks) = (out.publish, out.has_sinks);
            if !publish {
                out.publish = true;
            }
            let valid = publish && self.write_direct(o, now);
            if publish && !valid {
                rejected += 1;
                self.refused(o, id, now);
            }
            if has_sinks {
                self.send(o, valid, now, next)?;
            }
        }
        Ok(rejected)
    }

    /// Whether output `o`'s values may be published; if so, writes them with stamp `now` into every
    /// input it writes directly.
    #[inline(always)]
    fn write_direct(&mut self, o: usize, now: Time) -> bool {
        let out = &self.outputs[o];
        let Signals {
            inputs,
            input_values,
            output_values,
            direct,
            ..
        } = self;
        let values = &output_values[out.values()];
        if !valid(out.elem, values) {
            return false;
        }
        let first = out.first;
        if first == DirectTarget::NONE {
            return true;
        }
        let more = &direct[out.more.0 as usize..out.more.1 as usize];
        if let [value] = values {
            input_values[first.at as usize] = *value;
            inputs[first.input as usize].set_stamp(now);
            for d in more {
                input_values[d.at as usize] = *value;
                inputs[d.input as usize].set_stamp(now);
            }
        } else {
            write_wide(first, more, values, inputs, input_values, now);
        }
        true
    }

    /// Logs the first sample output `o` had refused.
    #[cold]
    fn refused(&mut self, o: usize, id: &str, now: Time) {
        let (out, route) = (&self.outputs[o], &mut self.routes[o]);
        if !std::mem::replace(&mut route.warned, true) {
            let values = &self.output_values[out.values()];
            tracing::warn!(
                component = %id,
                "output `{}` produced {values:?} at {now}; the sample is dropped (consumers keep the previous value) and further ones are counted in the run summary",
                route.name,
            );
        }
    }

    /// Hands output `o`'s sample (when `valid`) to its rings and outbound links, and a watermark to
    /// the outbound ones (kept out of line: most outputs only write inputs directly).
    #[inline(never)]
    fn send(&mut self, o: usize, valid: bool, now: Time, next: Time) -> Result<(), Aborted> {
        let out = &self.outputs[o];
        let values = &self.output_values[out.values()];
        for sink in &mut self.routes[o].sinks {
            match sink {
                Sink::Local(b) => {
                    if valid {
                        self.buffers[*b].push(now, values);
                    }
                }
                Sink::Out(tx) => {
                    if valid {
                        tx.send(now, values).map_err(|_| Aborted)?;
                    }
                    tx.watermark(next);
                }
            }
        }
        Ok(())
    }
}

/// Writes the channels of a wide output into the inputs `first` and `more` (off the one-channel
/// path, which is inlined into the tick: a loop of copies would spill its registers around it).
#[inline(never)]
fn write_wide(
    first: DirectTarget,
    more: &[DirectTarget],
    values: &[f64],
    inputs: &mut [InputState],
    input_values: &mut [f64],
    now: Time,
) {
    for d in std::iter::once(&first).chain(more) {
        let at = d.at as usize;
        input_values[at..at + values.len()].copy_from_slice(values);
        inputs[d.input as usize].set_stamp(now);
    }
}

/// Whether values may be published on a port of element type `elem`: finite numbers, and for a bool
/// port exactly 0 or 1.
#[inline(always)]
fn valid(elem: ElemType, values: &[f64]) -> bool {
    match (elem, values) {
        (ElemType::F64, [v]) => v.is_finite(),
        (ElemType::F64, _) => values.iter().all(|v| v.is_finite()),
        (ElemType::Bool, _) => values.iter().all(|v| *v == 0.0 || *v == 1.0),
    }
}

/// A slot index as the partition's tables hold it. A partition's ports are bounded far below `u32`
/// by the loader's limits on a graph.
pub(crate) fn slot32(i: usize) -> u32 {
    u32::try_from(i).expect("fewer than 2^32 ports in a partition")
}
