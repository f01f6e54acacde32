//! A Python class's ports as its `ports` declares them, checked and declared to the engine.
//!
//! `ports` maps `inputs` and `outputs` to port name → width, or → a spec dict:
//! `{"width": 8, "type": "f64" | "bool", "optional": False, "window": False, "doc": "…"}` for an
//! input (`window`: every sample since the last tick as a block, f64 and required only),
//! `{"width": 8, "type": …, "channels": ["biceps", …], "unit": "V", "doc": "…"}` for an output
//! (`channels` may stand for `width`). The engine then checks them as any component's: names, widths,
//! the types of the links to them, and resamples every input to the component's rate.

use myoflow_engine::{BoolInput, BoolOutput, DeclareContext, Input, Output, WindowInput};
use serde::Deserialize;

/// A port's element type, as `ports` writes it.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Elem {
    #[default]
    F64,
    Bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct InputSpec {
    width: usize,
    #[serde(rename = "type", default)]
    elem: Elem,
    #[serde(default)]
    optional: bool,
    #[serde(default)]
    window: bool,
    #[serde(default)]
    doc: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputSpec {
    width: Option<usize>,
    #[serde(rename = "type", default)]
    elem: Elem,
    #[serde(default)]
    channels: Vec<String>,
    #[serde(default)]
    unit: String,
    #[serde(default)]
    doc: String,
}

/// What `bootstrap.declare` returns: every port in the order the class wrote them.
#[derive(Debug, Deserialize)]
struct Listed {
    inputs: Vec<(String, serde_json::Value)>,
    outputs: Vec<(String, serde_json::Value)>,
}

/// One declared input: its handle, as its type has it.
#[derive(Clone, Copy, Debug)]
pub enum InputHandle {
    F64(Input),
    Bool(BoolInput),
    /// Every sample since the previous tick, with its stamp.
    Window(WindowInput),
}

#[derive(Clone, Copy, Debug)]
pub enum OutputHandle {
    F64(Output),
    Bool(BoolOutput),
}

/// A declared port: its name, width and handle.
#[derive(Clone, Debug)]
pub struct Declared<H> {
    pub name: String,
    pub width: usize,
    pub handle: H,
    /// Inputs only: may be unconnected (it then reads NaN, or false for a bool).
    pub optional: bool,
}

/// Every port of one Python component.
#[derive(Clone, Debug, Default)]
pub struct PortHandles {
    pub inputs: Vec<Declared<InputHandle>>,
    pub outputs: Vec<Declared<OutputHandle>>,
}

/// Checks `ports` (the JSON `bootstrap.declare` made of it) and declares every port in `cx`; the error
/// is a sentence naming the port and the field to change.
pub fn declare(json: &str, cx: &mut DeclareContext<'_>) -> Result<PortHandles, String> {
    let listed: Listed = serde_json::from_str(json).map_err(|e| e.to_string())?;
    let mut handles = PortHandles::default();
    for (name, value) in listed.inputs {
        let spec: InputSpec = parse("input", &name, value)?;
        let (w, doc) = (spec.width, spec.doc.as_str());
        let handle = match (spec.elem, spec.optional, spec.window) {
            (Elem::F64, false, false) => InputHandle::F64(cx.input(&name, w, doc)),
            (Elem::F64, true, false) => InputHandle::F64(cx.optional_input(&name, w, doc)),
            (Elem::Bool, false, false) => InputHandle::Bool(cx.bool_input(&name, w, doc)),
            (Elem::Bool, true, false) => InputHandle::Bool(cx.optional_bool_input(&name, w, doc)),
            (Elem::F64, false, true) => InputHandle::Window(cx.window_input(&name, w, doc)),
            (Elem::Bool, _, true) => {
                return Err(format!(
                    "input `{name}`: a window input carries f64 samples; drop `window` or `type`"
                ))
            }
            (Elem::F64, true, true) => {
                return Err(format!(
                    "input `{name}`: a window input is required; drop `window` or `optional`"
                ))
            }
        };
        handles.inputs.push(Declared {
            name,
            width: w,
            handle,
            optional: spec.optional,
        });
    }
    for (name, value) in listed.outputs {
        let spec: OutputSpec = parse("output", &name, value)?;
        let width = output_width(&name, &spec)?;
        let handle = match spec.elem {
            Elem::F64 => OutputHandle::F64(cx.output(&name, width, &spec.doc)),
            Elem::Bool => OutputHandle::Bool(cx.bool_output(&name, width, &spec.doc)),
        };
        let channels: Vec<&str> = spec.channels.iter().map(String::as_str).collect();
        match handle {
            OutputHandle::F64(o) => cx.describe(o, &channels, &spec.unit),
            OutputHandle::Bool(o) => cx.describe(o, &channels, &spec.unit),
        }
        handles.outputs.push(Declared {
            name,
            width,
            handle,
            optional: false,
        });
    }
    Ok(handles)
}

fn parse<T: serde::de::DeserializeOwned>(
    role: &str,
    name: &str,
    value: serde_json::Value,
) -> Result<T, String> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let (path, message) = (e.path().to_string(), e.into_inner().to_string());
        // The path is worth saying only when the message does not name the field already.
        let at = if path == "." || message.contains(&format!("`{path}`")) {
            String::new()
        } else {
            format!(" `{path}`")
        };
        format!("{role} `{name}`{at}: {message}")
    })
}

fn output_width(name: &str, spec: &OutputSpec) -> Result<usize, String> {
    let named = spec.channels.len();
    match spec.width {
        Some(w) if named > 0 && named != w => Err(format!(
            "output `{name}` has width {w} but names {named} channels; give one name per channel"
        )),
        Some(w) => Ok(w),
        None if named > 0 => Ok(named),
        None => Err(format!(
            "output `{name}` needs a `width` (or `channels`, one name per channel)"
        )),
    }
}
