//! `python.component`: a component written as a Python class, stepped by the embedded interpreter.

mod arrays;
mod class;
mod error;
mod interpreter;
mod ports;

use std::path::PathBuf;
use std::sync::Arc;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, StartContext,
    StepContext,
};
use pyo3::prelude::*;
use pyo3::types::PyBool;
use schemars::JsonSchema;
use serde::Deserialize;

use arrays::PortArrays;
pub use error::PythonError;
use ports::PortHandles;

/// A component whose ports and `step` are a Python class's, over numpy arrays:
///
/// ```python
/// class Gain:
///     @staticmethod
///     def ports(params, rate_hz):            # or a plain dict
///         n = params["channels"]
///         return {"inputs": {"x": n}, "outputs": {"y": {"width": n, "unit": "V"}}}
///     def __init__(self, params, rate_hz):   # params: the graph's `params.params`, a dict
///         self.k = params["gain"]
///     def start(self): ...                   # optional, before the first tick
///     def step(self, t, inputs, outputs):    # t: graph time in s; name -> numpy array
///         outputs["y"][:] = self.k * inputs["x"]
///     def stop(self): ...                    # optional, after the last tick
/// ```
///
/// Port specs: a width, or `{"width", "type": "f64"|"bool", "optional", "window", "doc"}` for inputs
/// (`"window": True`: `inputs[name]` is every sample since the last tick as an (n, width) array and
/// `inputs[name + ".t"]` their stamps in s, new arrays each tick; f64 and required only) and
/// `{"width" or "channels": [names], "type", "unit", "doc"}` for outputs. The engine checks and
/// resamples them as any component's ports, and drops (and counts) a non-finite output value.
///
/// Choices:
/// - The arrays are allocated once (float64, or bool for `bool` ports) and are the same objects every
///   tick: write into outputs (`[:] =`), never rebind them; the mappings holding them are read-only,
///   and so are the input arrays. Outputs keep their last values until overwritten.
/// - `step` is first called on the first tick at which every required input has had a sample; until
///   then nothing is published (as `filter.butterworth` does). An optional input without a sample reads
///   NaN (false for `bool`): the engine never passes NaN between components, so NaN means "none yet".
/// - `step` returning `False` publishes nothing that tick; any other value (None) publishes every
///   output.
/// - An exception is the component's error, with the Python traceback: in `ports` or `__init__` the
///   graph does not load, in `start`/`step`/`stop` the run stops as for any failing component.
/// - A component of this kind runs on a scheduler thread of its own (group `own:<id>`) unless the graph
///   gives it a `group`: a slow `step` then only makes its own ticks late (counted as overruns in wall
///   clock); the threads of Rust components hold no Python lock. Every Python component shares the one
///   interpreter and its GIL, so two of them on different threads take turns.
/// - Loading the graph runs the Python file (its top level and `ports`): a graph with a Python
///   component is code, like one with plugins.
pub struct PythonComponent {
    label: String,
    arrays: PortArrays,
    step: Py<PyAny>,
    start: Option<Py<PyAny>>,
    stop: Option<Py<PyAny>>,
    /// `(t, inputs, outputs)` minus `t`: the read-only mappings of the port arrays.
    views: (Py<PyAny>, Py<PyAny>),
    /// Kept alive for its bound methods.
    _instance: Py<PyAny>,
    /// True once every required input has had a sample.
    ready: bool,
}

#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PythonParams {
    /// The Python file defining the class, relative to the graph file.
    pub file: PathBuf,
    /// The class's name in that file.
    pub class: String,
    /// The class's own params, handed to `ports` and `__init__` as a dict.
    #[serde(default)]
    pub params: serde_json::Map<String, serde_json::Value>,
}

/// The class, loaded once when the graph is, and the ports it declared.
#[derive(Clone)]
pub struct PythonPorts {
    class: Arc<Py<PyAny>>,
    handles: PortHandles,
    /// `Envelope (graphs/python/envelope.py)`, for messages.
    label: String,
}

impl ComponentKind for PythonComponent {
    type Params = PythonParams;
    type Ports = PythonPorts;
    const KIND: &'static str = super::KIND;
    const DOC: &'static str =
        "A component written as a Python class: ports it declares, step over numpy arrays.";
    const OWN_THREAD: bool = true;

    fn declare(p: &PythonParams, cx: &mut DeclareContext<'_>) -> Result<PythonPorts, BuildError> {
        class::load(p, cx).map_err(PythonError::into_build)
    }

    fn build(p: &PythonParams, ports: PythonPorts, env: &BuildEnv) -> Result<Self, BuildError> {
        class::instantiate(p, ports, env.rate.as_hz_f64()).map_err(PythonError::into_build)
    }
}

impl PythonComponent {
    fn call_hook(&self, hook: &Option<Py<PyAny>>, name: &str) -> Result<(), ComponentError> {
        let Some(hook) = hook else { return Ok(()) };
        Python::attach(|py| {
            hook.call0(py)
                .map(|_| ())
                .map_err(|e| self.raised(py, name, &e))
        })
    }

    /// What the class's method `name` raised, with the traceback, as the component's error.
    fn raised(&self, py: Python<'_>, name: &str, e: &PyErr) -> ComponentError {
        let traceback = interpreter::traceback(py, e);
        ComponentError::failed(format!(
            "Python `{}.{name}` raised:\n{traceback}",
            self.label
        ))
    }
}

impl Component for PythonComponent {
    fn start(&mut self, _: &mut StartContext<'_>) -> Result<(), ComponentError> {
        self.call_hook(&self.start, "start")
    }

    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        if !self.ready {
            self.ready = self.arrays.inputs_ready(ctx);
            if !self.ready {
                self.arrays.skip_outputs(ctx);
                return Ok(());
            }
        }
        Python::attach(|py| {
            self.arrays
                .fill_inputs(py, ctx)
                .map_err(|e| self.raised(py, "step", &e))?;
            let t = ctx.now().as_secs_f64();
            let (inputs, outputs) = (self.views.0.bind(py), self.views.1.bind(py));
            let returned = self
                .step
                .call1(py, (t, inputs, outputs))
                .map_err(|e| self.raised(py, "step", &e))?;
            let publish = returned
                .bind(py)
                .cast::<PyBool>()
                .map_or(true, |b| b.is_true());
            if !publish {
                self.arrays.skip_outputs(ctx);
                return Ok(());
            }
            self.arrays
                .publish_outputs(py, ctx)
                .map_err(|m| ComponentError::failed(format!("Python `{}.step`: {m}", self.label)))
        })
    }

    fn stop(&mut self) -> Result<(), ComponentError> {
        self.call_hook(&self.stop, "stop")
    }
}

#[cfg(test)]
mod tests;
