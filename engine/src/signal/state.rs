//! Per-port state a component's [`crate::StepContext`] reads and writes, allocated once at build time.
//! A port's values live in its partition's array of input or output values, at `at`.

use crate::port::{ElemType, InputMode, InputSpec, OutputSpec};
use crate::time::{Span, Time};

/// One input of a running component: where its current resampled value lies, its stamp, and the block
/// for window inputs.
#[derive(Clone, Debug)]
pub struct InputState {
    /// The index of channel 0 in the partition's input values.
    pub(crate) at: usize,
    pub(crate) width: usize,
    pub(crate) stamp: Option<Time>,
    pub(crate) max_age: Option<Span>,
    pub(crate) connected: bool,
    /// Whether its producer writes it directly (otherwise a connected input is read from a ring).
    pub(crate) direct: bool,
    pub(crate) new_samples: u32,
    /// Samples a direct producer wrote since the last tick read this input.
    pub(crate) pending: u32,
    /// A window input's block (boxed, so that the states a tick walks stay one cache line or so).
    pub(crate) window: Option<Box<Block>>,
}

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
            at,
            width,
            stamp: None,
            max_age,
            connected: false,
            direct: false,
            new_samples: 0,
            pending: 0,
            window,
        }
    }
}

/// One output of a running component: where the values written this tick lie, whether to publish
/// them, and what the tick loop needs to publish them (the rest of where they go is the partition's
/// route for this output, off the path a tick walks).
#[derive(Clone, Debug)]
pub struct OutputState {
    /// The index of channel 0 in the partition's output values.
    pub(crate) at: usize,
    pub(crate) width: usize,
    /// The inputs it writes directly: a range of the partition's direct targets.
    pub(crate) direct: (u32, u32),
    pub(crate) elem: ElemType,
    pub(crate) publish: bool,
    /// Whether it also goes to rings or outbound links (its route's sinks).
    pub(crate) has_sinks: bool,
}

impl OutputState {
    pub(crate) fn new(spec: &OutputSpec, at: usize) -> OutputState {
        OutputState {
            at,
            width: spec.ty.width,
            direct: (0, 0),
            elem: spec.ty.elem,
            publish: true,
            has_sinks: false,
        }
    }
}
