//! Every port's state and every link's samples of one partition, in flat arrays laid out node after
//! node in execution order, so that a tick walks each array front to back: the input states (and
//! where each input's samples come from), the output states (and where each output's samples go),
//! the values of both, the rings, and the inbound links.

use std::ops::Range;
use std::sync::atomic::AtomicBool;

use crate::port::{ElemType, InputSpec, PortList};
use crate::runtime::error::RunError;
use crate::signal::{copy_values, InputState, LinkBuffer, OutputState, Reader};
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

/// Where an output's samples go besides the inputs it writes directly.
pub(crate) enum Sink {
    /// A buffer of this partition (producer and consumer on the same thread).
    Local(usize),
    /// Another thread, another host, or a tap.
    Out(Box<dyn Outbound>),
}

/// What the executor knows of one output besides the values the component writes.
pub(crate) struct Route {
    pub name: String,
    pub elem: ElemType,
    /// Whether a rejected sample has been logged already.
    pub warned: bool,
    /// The inputs it writes directly ([`Feed::Direct`]): a range of the partition's `direct`.
    pub direct: Range<usize>,
    pub sinks: Vec<Sink>,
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
    /// Indices into `inputs`, each route's together.
    pub direct: Vec<usize>,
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
                elem: spec.ty.elem,
                warned: false,
                direct: 0..0,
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
        let mut state = InputState::new(spec, max_age, capacity, self.inputs[slot].at);
        state.connected = true;
        state.direct = matches!(feed, Feed::Direct);
        self.inputs[slot] = state;
        self.feeds[slot] = feed;
    }

    /// Makes each `(output, input)` pair a direct link: the output writes the input as it publishes.
    /// Called once, with every pair of the partition.
    pub(crate) fn set_direct(&mut self, mut pairs: Vec<(usize, usize)>) {
        pairs.sort_by_key(|&(output, _)| output);
        self.direct = pairs.iter().map(|&(_, input)| input).collect();
        let mut k = 0;
        for (o, route) in self.routes.iter_mut().enumerate() {
            let start = k;
            while k < pairs.len() && pairs[k].0 == o {
                k += 1;
            }
            route.direct = start..k;
        }
        for &(_, input) in &pairs {
            self.feeds[input] = Feed::Direct;
            self.inputs[input].direct = true;
        }
    }

    /// Brings the values of `inputs` up to `now`: a direct input has been written by its producer
    /// already; otherwise samples arrived from other threads or hosts are moved into their buffers,
    /// then each buffer is read with its link's policy (`sim`: in simulated time).
    #[inline]
    pub(crate) fn read_inputs(
        &mut self,
        inputs: Range<usize>,
        now: Time,
        sim: bool,
        abort: &AtomicBool,
    ) -> Result<(), RunError> {
        for i in inputs {
            let input = &mut self.inputs[i];
            if input.direct {
                input.new_samples = std::mem::take(&mut input.pending);
            } else if input.connected {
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
    ) -> Result<(), RunError> {
        let Feed::Ring(feed) = &mut self.feeds[i] else {
            return Ok(());
        };
        let buf = &mut self.buffers[feed.buffer];
        if let Some(j) = feed.inbound {
            // All samples stamped at or before `now` (before `now` on a feedback link).
            let until = if feed.feedback { now } else { Time(now.0 + 1) };
            self.inbound[j]
                .sync(buf, until, sim, abort)
                .map_err(|_| RunError::Aborted)?;
        }
        let input = &mut self.inputs[i];
        let values = &mut self.input_values[input.at..input.at + input.width];
        feed.reader.read(buf, now, input, values);
        Ok(())
    }

    /// Publishes what a step wrote on `outputs`: valid samples to every input written directly and
    /// every sink, a watermark to every outbound one; the number of samples refused.
    #[inline]
    pub(crate) fn publish(
        &mut self,
        outputs: Range<usize>,
        id: &str,
        now: Time,
        next: Time,
    ) -> Result<u64, RunError> {
        let mut rejected = 0;
        for o in outputs {
            let out = &mut self.outputs[o];
            let publish = std::mem::replace(&mut out.publish, true);
            let route = &self.routes[o];
            let values = &self.output_values[out.at..out.at + out.width];
            let valid = publish && valid(route.elem, values);
            if valid {
                for &j in &self.direct[route.direct.clone()] {
                    let input = &mut self.inputs[j];
                    let to = &mut self.input_values[input.at..input.at + input.width];
                    copy_values(to, values);
                    input.stamp = Some(now);
                    input.pending = input.pending.saturating_add(1);
                }
            }
            let has_sinks = !route.sinks.is_empty();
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

    /// Logs the first sample output `o` had refused.
    #[cold]
    fn refused(&mut self, o: usize, id: &str, now: Time) {
        let (out, route) = (&self.outputs[o], &mut self.routes[o]);
        if !std::mem::replace(&mut route.warned, true) {
            let values = &self.output_values[out.at..out.at + out.width];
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
    fn send(&mut self, o: usize, valid: bool, now: Time, next: Time) -> Result<(), RunError> {
        let out = &self.outputs[o];
        let values = &self.output_values[out.at..out.at + out.width];
        for sink in &mut self.routes[o].sinks {
            match sink {
                Sink::Local(b) => {
                    if valid {
                        self.buffers[*b].push(now, values);
                    }
                }
                Sink::Out(tx) => {
                    if valid {
                        tx.send(now, values).map_err(|_| RunError::Aborted)?;
                    }
                    tx.watermark(next);
                }
            }
        }
        Ok(())
    }
}

/// Whether values may be published on a port of element type `elem`: finite numbers, and for a bool
/// port exactly 0 or 1.
fn valid(elem: ElemType, values: &[f64]) -> bool {
    match elem {
        ElemType::F64 => values.iter().all(|v| v.is_finite()),
        ElemType::Bool => values.iter().all(|v| *v == 0.0 || *v == 1.0),
    }
}
