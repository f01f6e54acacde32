//! Per-port state a component's [`crate::StepContext`] reads and writes, allocated once at build time.

use crate::port::{InputMode, InputSpec, OutputSpec};
use crate::time::{Span, Time};

/// One input of a running component: its current resampled value and the block for window inputs.
#[derive(Clone, Debug)]
pub struct InputState {
    pub(crate) values: Vec<f64>,
    pub(crate) stamp: Option<Time>,
    pub(crate) max_age: Option<Span>,
    pub(crate) connected: bool,
    pub(crate) new_samples: usize,
    /// Samples a direct producer wrote since the last tick read this input.
    pub(crate) pending: usize,
    pub(crate) window_times: Vec<Time>,
    pub(crate) window_values: Vec<f64>,
    pub(crate) window_len: usize,
}

impl InputState {
    pub(crate) fn new(
        spec: &InputSpec,
        max_age: Option<Span>,
        window_capacity: usize,
    ) -> InputState {
        let width = spec.ty.width;
        // Only a window input keeps a block of samples.
        let window_capacity = match spec.mode {
            InputMode::Window => window_capacity,
            InputMode::Value => 0,
        };
        InputState {
            values: vec![0.0; width],
            stamp: None,
            max_age,
            connected: false,
            new_samples: 0,
            pending: 0,
            window_times: vec![Time::ZERO; window_capacity],
            window_values: vec![0.0; window_capacity * width],
            window_len: 0,
        }
    }
}

/// One output of a running component: the values written this tick and whether to publish them.
#[derive(Clone, Debug)]
pub struct OutputState {
    pub(crate) values: Vec<f64>,
    pub(crate) publish: bool,
}

impl OutputState {
    pub(crate) fn new(spec: &OutputSpec) -> OutputState {
        OutputState {
            values: vec![0.0; spec.ty.width],
            publish: true,
        }
    }
}
