//! Per-port state a component's [`crate::StepContext`] reads and writes, allocated once at build time.
//! A port's values live in its partition's array of input or output values, at `at`.

use crate::port::{ElemType, InputMode, InputSpec, OutputSpec};
use crate::time::{Span, Time};

/// One input of a running component: where its current resampled value lies, its stamp, and the block
/// for window inputs. Kept to 48 bytes (indices as `u32`, times as ns with a sentinel for none): a tick
/// walks one per input, and a direct write touches one per link.
#[derive(Clone, Debug)]
pub struct InputState {
    /// The index of channel 0 in the partition's input values.
    at: u32,
    width: u32,
    /// The newest sample's stamp in ns, [`NONE`] before the first.
    stamp_ns: u64,
    /// The link's `max_age` in ns, [`NONE`] for a link without one.
    max_age_ns: u64,
    /// Read from a ring: how many new samples the last read found (a direct input has no count: see
    /// [`InputState::has_new`]).
    pub(crate) new_samples: u32,
    pub(crate) connected: bool,
    /// Whether its producer writes it directly (otherwise a connected input is read from a ring).
    pub(crate) direct: bool,
    /// A direct input whose producer steps after its consumer at an instant (a feedback link).
    pub(crate) feedback: bool,
    /// A window input's block (boxed, so that the states a tick walks stay small).
    pub(crate) window: Option<Box<Block>>,
}

/// No stamp, no `max_age`. No sample is stamped at `u64::MAX` ns: that is the end of every run.
const NONE: u64 = u64::MAX;

/// The samples a window input received since the previous tick: `len` of them, oldest first, in room
/// for the link's capacity.
#[derive(Clone, Debug)]
pub(crate) struct Block {
    pub(crate) times: Vec<Time>,
    pub(crate) values: Vec<f64>,
    pub(crate) len: usize,
}

impl InputState {
    pub(crate) fn new(
        spec: &InputSpec,
        max_age: Option<Span>,
        window_capacity: usize,
        at: usize,
    ) -> InputState {
        let width = spec.ty.width;
        // Only a window input keeps a block of samples.
        let window = match spec.mode {
            InputMode::Window => Some(Box::new(Block {
                times: vec![Time::ZERO; window_capacity],
                values: vec![0.0; window_capacity * width],
                len: 0,
            })),
            InputMode::Value => None,
        };
        InputState {
            at: index32(at),
            width: index32(width),
            stamp_ns: NONE,
            max_age_ns: max_age.map_or(NONE, |m| m.as_nanos()),
            new_samples: 0,
            connected: false,
            direct: false,
            feedback: false,
            window,
        }
    }
    /// The index of channel 0 in the partition's input values.
    #[inline(always)]
    pub(crate) fn at(&self) -> usize {
        self.at as usize
    }
    #[inline(always)]
    pub(crate) fn width(&self) -> usize {
        self.width as usize
    }
    /// Where its channels lie in the partition's input values.
    #[inline(always)]
    pub(crate) fn values(&self) -> std::ops::Range<usize> {
        self.at()..self.at() + self.width()
    }
    /// The stamp of its newest sample, `None` before the first.
    #[inline(always)]
    pub(crate) fn stamp(&self) -> Option<Time> {
        (self.stamp_ns != NONE).then_some(Time(self.stamp_ns))
    }
    /// Whether it has had a sample.
    #[inline(always)]
    pub(crate) fn has_stamp(&self) -> bool {
        self.stamp_ns != NONE
    }
    #[inline(always)]
    pub(crate) fn set_stamp(&mut self, t: Time) {
        debug_assert_ne!(
            t.as_nanos(),
            NONE,
            "no sample is stamped at the end of time"
        );
        self.stamp_ns = t.as_nanos();
    }
    /// Whether a new sample reached it since its consumer's previous tick (`previous`; `None` before
    /// the first).
    ///
    /// A ring-fed input counts them as it is read. A direct input is written by its producer as the
    /// producer publishes, each valid sample stamped with the producer's instant, so its stamp says it:
    /// a forward link's producer publishes at an instant before its consumer reads, so the samples
    /// since the previous tick are those stamped after it; a feedback link's producer publishes after
    /// its consumer, so they are those stamped at it or later (and before the current tick, as every
    /// stamp is). Before the first tick every stamp is new.
    #[inline]
    pub(crate) fn has_new(&self, previous: Option<Time>) -> bool {
        if !self.direct {
            return self.new_samples > 0;
        }
        match (self.stamp(), previous) {
            (None, _) => false,
            (Some(_), None) => true,
            (Some(s), Some(p)) => s > p || (self.feedback && s == p),
        }
    }
    pub(crate) fn max_age(&self) -> Option<Span> {
        (self.max_age_ns != NONE).then_some(Span(self.max_age_ns))
    }
}

/// An index into a partition's values as a port's state holds it. A partition's channels are bounded
/// far below `u32` (2^32 of them would be 32 GiB of values).
fn index32(i: usize) -> u32 {
    u32::try_from(i).expect("fewer than 2^32 channels in a partition")
}

/// One output of a running component: where the values written this tick lie, whether to publish
/// them, and what the tick loop needs to publish them (the rest of where they go is the partition's
/// route for this output, off the path a tick walks).
#[derive(Clone, Debug)]
pub struct OutputState {
    /// The index of channel 0 in the partition's output values.
    at: u32,
    width: u32,
    /// The first input it writes directly, held here so that the tick of an output with one such
    /// input (most of them) reads no other memory to write it; [`DirectTarget::NONE`] for none.
    pub(crate) first: DirectTarget,
    /// The other inputs it writes directly: a range of the partition's direct targets.
    pub(crate) more: (u32, u32),
    pub(crate) elem: ElemType,
    pub(crate) publish: bool,
    /// Whether it also goes to rings or outbound links (its route's sinks).
    pub(crate) has_sinks: bool,
}

impl OutputState {
    pub(crate) fn new(spec: &OutputSpec, at: usize) -> OutputState {
        OutputState {
            at: index32(at),
            width: index32(spec.ty.width),
            first: DirectTarget::NONE,
            more: (0, 0),
            elem: spec.ty.elem,
            publish: true,
            has_sinks: false,
        }
    }
    #[inline(always)]
    pub(crate) fn width(&self) -> usize {
        self.width as usize
    }
    /// Where its channels lie in the partition's output values.
    #[inline(always)]
    pub(crate) fn values(&self) -> std::ops::Range<usize> {
        self.at as usize..self.at as usize + self.width()
    }
}

/// An input an output writes directly: its slot, and where its values lie (it has the output's width:
/// the loader checks that a link's ends have the same type).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct DirectTarget {
    pub(crate) input: u32,
    pub(crate) at: u32,
}

impl DirectTarget {
    /// No input (no partition has `u32::MAX` inputs: the loader's limits keep them far fewer).
    pub(crate) const NONE: DirectTarget = DirectTarget {
        input: u32::MAX,
        at: u32::MAX,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_port_state_is_small() {
        assert_eq!(std::mem::size_of::<InputState>(), 40);
        assert_eq!(std::mem::size_of::<OutputState>(), 28);
    }
}
