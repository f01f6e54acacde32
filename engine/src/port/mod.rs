//! Typed, fixed-width ports: what a component reads and writes, and the handles it reaches them by.

mod handle;

use std::fmt;

use serde::{Deserialize, Serialize};

pub use handle::{BoolInput, BoolOutput, Input, InputPort, Output, OutputPort, WindowInput};

/// The widest port the engine accepts, in channels. Widths usually come from params (`channels`), so
/// this bounds what a graph can make the engine allocate per link.
pub const MAX_WIDTH: usize = 4096;

/// The element type of a port. Values travel as `f64` inside the engine (a `Bool` port carries exactly
/// 0.0 or 1.0, enforced by [`crate::StepContext::write_bool`]); the type is checked at load time so a bool
/// event can never be linked to a continuous input, and decides which resampling policies are allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElemType {
    /// A continuous real value (an angle, a voltage, a position).
    F64,
    /// A discrete event or state (grasp detected, gripper closed).
    Bool,
}

impl fmt::Display for ElemType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ElemType::F64 => "f64",
            ElemType::Bool => "bool",
        })
    }
}

/// The type of a port: element type and a fixed number of channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PortType {
    pub elem: ElemType,
    pub width: usize,
}

impl fmt::Display for PortType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}[{}]", self.elem, self.width)
    }
}

/// How an input wants its samples delivered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputMode {
    /// One value per tick, resampled by the engine with the link's policy.
    Value,
    /// Every sample since the last tick, as a block with time stamps (the `window` policy).
    Window,
}

/// One declared input.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSpec {
    pub name: String,
    pub ty: PortType,
    /// An unconnected required input is a load error; an optional one reads as never received.
    pub required: bool,
    pub mode: InputMode,
    pub doc: String,
}

/// One declared output.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    pub name: String,
    pub ty: PortType,
    pub doc: String,
    /// The name of every channel, when the component names them (a results row's columns, the
    /// muscles of an EMG port); else empty.
    pub channels: Vec<String>,
    /// The unit of every channel (`rad`, `V`, `N·m`), when the component states one; else empty.
    pub unit: String,
}

impl OutputSpec {
    /// The index of the channel called `name`, when the output names its channels.
    pub fn channel(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c == name)
    }
}

/// The ports of one component instance, in declaration order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PortList {
    pub inputs: Vec<InputSpec>,
    pub outputs: Vec<OutputSpec>,
}

impl PortList {
    pub fn input(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|p| p.name == name)
    }
    pub fn output(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|p| p.name == name)
    }
    pub fn input_names(&self) -> Vec<String> {
        self.inputs.iter().map(|p| p.name.clone()).collect()
    }
    pub fn output_names(&self) -> Vec<String> {
        self.outputs.iter().map(|p| p.name.clone()).collect()
    }
}
