//! Typed, fixed-width ports: what a component reads and writes.

use std::fmt;

use serde::{Deserialize, Serialize};

/// The element type of a port. Values travel as `f64` inside the engine (a `Bool` port carries exactly
/// 0.0 or 1.0, enforced by [`crate::StepContext::set_bool`]); the type is checked at load time so a bool
/// event can never be linked to a continuous input, and decides which resampling policies are allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElemType {
    /// A continuous real value (an angle, a voltage, a position).
    F64,
    /// A discrete event or state (grasp detected, gripper closed).
    Bool,
}

impl ElemType {
    /// The code of this type in the wire format header.
    pub fn code(self) -> u8 {
        match self {
            ElemType::F64 => 1,
            ElemType::Bool => 2,
        }
    }
    pub fn from_code(code: u8) -> Option<ElemType> {
        match code {
            1 => Some(ElemType::F64),
            2 => Some(ElemType::Bool),
            _ => None,
        }
    }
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

#[derive(Clone, Debug, PartialEq)]
pub struct InputSpec {
    pub name: String,
    pub ty: PortType,
    /// An unconnected required input is a load error; an optional one reads as never received.
    pub required: bool,
    pub mode: InputMode,
    pub doc: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    pub name: String,
    pub ty: PortType,
    pub doc: String,
}

/// The ports of one component instance, in index order: input `i` is `inputs[i]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ports {
    pub inputs: Vec<InputSpec>,
    pub outputs: Vec<OutputSpec>,
}

impl Ports {
    pub fn new() -> Ports {
        Ports::default()
    }
    /// Adds a required `f64` input of `width` channels, resampled to one value per tick.
    pub fn input(mut self, name: &str, width: usize, doc: &str) -> Ports {
        self.inputs.push(InputSpec {
            name: name.into(),
            ty: PortType {
                elem: ElemType::F64,
                width,
            },
            required: true,
            mode: InputMode::Value,
            doc: doc.into(),
        });
        self
    }
    /// Adds an input that may be left unconnected.
    pub fn optional_input(mut self, name: &str, width: usize, doc: &str) -> Ports {
        self = self.input(name, width, doc);
        self.inputs.last_mut().expect("just pushed").required = false;
        self
    }
    /// Adds a required `bool` input.
    pub fn bool_input(mut self, name: &str, width: usize, doc: &str) -> Ports {
        self = self.input(name, width, doc);
        self.inputs.last_mut().expect("just pushed").ty.elem = ElemType::Bool;
        self
    }
    /// Adds a required `f64` input that receives every sample since the last tick as a block.
    pub fn window_input(mut self, name: &str, width: usize, doc: &str) -> Ports {
        self = self.input(name, width, doc);
        self.inputs.last_mut().expect("just pushed").mode = InputMode::Window;
        self
    }
    /// Adds an `f64` output of `width` channels.
    pub fn output(mut self, name: &str, width: usize, doc: &str) -> Ports {
        self.outputs.push(OutputSpec {
            name: name.into(),
            ty: PortType {
                elem: ElemType::F64,
                width,
            },
            doc: doc.into(),
        });
        self
    }
    /// Adds a `bool` output of `width` channels.
    pub fn bool_output(mut self, name: &str, width: usize, doc: &str) -> Ports {
        self = self.output(name, width, doc);
        self.outputs.last_mut().expect("just pushed").ty.elem = ElemType::Bool;
        self
    }
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|p| p.name == name)
    }
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|p| p.name == name)
    }
}
