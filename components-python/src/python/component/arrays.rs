//! The numpy arrays a Python component's `step` reads and writes: one per port, allocated once when
//! the component is built and the same objects every tick (so the class may keep references), filled
//! from the engine's inputs before `step` and copied to its outputs after. float64 for `f64` ports,
//! bool for `bool` ports; input arrays are read-only to Python. A window input is the exception: its
//! block has as many rows as samples arrived since the last tick, so every tick it is a new read-only
//! (n, width) array under the port's name and a new (n,) array of their stamps (s) under `name.t`.

use myoflow_engine::StepContext;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{IntoPyDict, PyDict};

use super::ports::{Declared, InputHandle, OutputHandle, PortHandles};

/// One port's array.
pub enum Array {
    F64(Py<PyArray1<f64>>),
    Bool(Py<PyArray1<bool>>),
    /// A window input's block and stamps, made anew every tick under these keys.
    Window {
        values_key: Py<PyAny>,
        times_key: Py<PyAny>,
    },
}

/// Every port's array, in declaration order, with the handles they copy through.
pub struct PortArrays {
    inputs: Vec<(Declared<InputHandle>, Array)>,
    outputs: Vec<(Declared<OutputHandle>, Array)>,
    /// The inputs' dict, behind the read-only mapping `step` receives (window blocks go in it).
    in_dict: Py<PyDict>,
}

impl PortArrays {
    /// Zeroed arrays for every port, and the `{name: array}` dicts of the inputs and the outputs.
    pub fn new<'py>(
        py: Python<'py>,
        ports: &PortHandles,
    ) -> PyResult<(PortArrays, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let (in_dict, out_dict) = (PyDict::new(py), PyDict::new(py));
        let mut inputs = Vec::new();
        for port in &ports.inputs {
            let array = match port.handle {
                InputHandle::F64(_) => Array::F64(zeros(py, port.width, &in_dict, &port.name)?),
                InputHandle::Bool(_) => Array::Bool(zeros(py, port.width, &in_dict, &port.name)?),
                InputHandle::Window(_) => {
                    let (values_key, times_key) = window_keys(py, &port.name);
                    let values = PyArray2::<f64>::zeros(py, [0, port.width], false);
                    in_dict.set_item(&values_key, values)?;
                    in_dict.set_item(&times_key, PyArray1::<f64>::zeros(py, 0, false))?;
                    Array::Window {
                        values_key,
                        times_key,
                    }
                }
            };
            inputs.push((port.clone(), array));
        }
        let mut outputs = Vec::new();
        for port in &ports.outputs {
            let array = match port.handle {
                OutputHandle::F64(_) => Array::F64(zeros(py, port.width, &out_dict, &port.name)?),
                OutputHandle::Bool(_) => Array::Bool(zeros(py, port.width, &out_dict, &port.name)?),
            };
            outputs.push((port.clone(), array));
        }
        let arrays = PortArrays {
            inputs,
            outputs,
            in_dict: in_dict.clone().unbind(),
        };
        Ok((arrays, in_dict, out_dict))
    }

    /// Whether every required input has had a sample (before that `step` is not called).
    pub fn inputs_ready(&self, ctx: &StepContext<'_>) -> bool {
        self.inputs.iter().all(|(port, _)| {
            port.optional
                || match port.handle {
                    InputHandle::F64(h) => ctx.stamp(h).is_some(),
                    InputHandle::Bool(h) => ctx.stamp(h).is_some(),
                    InputHandle::Window(h) => ctx.stamp(h).is_some(),
                }
        })
    }

    /// Copies this tick's input values into the input arrays: an optional input that has had no
    /// sample (or is unconnected) reads NaN, or false; a window input's block and stamps are new
    /// arrays.
    pub fn fill_inputs(&self, py: Python<'_>, ctx: &StepContext<'_>) -> PyResult<()> {
        for (port, array) in &self.inputs {
            match (port.handle, array) {
                (InputHandle::F64(h), Array::F64(a)) => {
                    // SAFETY: the array is ours, contiguous, of the port's width, and no Rust
                    // reference to it is alive; Python code does not run while the GIL is held here.
                    let dst = unsafe { a.bind(py).as_slice_mut() }.unwrap_or(&mut []);
                    match ctx.read_if_any(h) {
                        Some(src) if src.len() == dst.len() => dst.copy_from_slice(src),
                        _ => dst.fill(f64::NAN),
                    }
                }
                (InputHandle::Bool(h), Array::Bool(a)) => {
                    // SAFETY: as above.
                    let dst = unsafe { a.bind(py).as_slice_mut() }.unwrap_or(&mut []);
                    for (ch, v) in dst.iter_mut().enumerate() {
                        *v = ctx.read_bool(h, ch);
                    }
                }
                (
                    InputHandle::Window(h),
                    Array::Window {
                        values_key,
                        times_key,
                    },
                ) => {
                    let (values, times) = window_arrays(py, ctx, h, port.width)?;
                    let dict = self.in_dict.bind(py);
                    dict.set_item(values_key.bind(py), values)?;
                    dict.set_item(times_key.bind(py), times)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Copies the output arrays to the outputs, all published this tick; refuses an array Python
    /// changed the size of, naming its output.
    pub fn publish_outputs(&self, py: Python<'_>, ctx: &mut StepContext<'_>) -> Result<(), String> {
        for (port, array) in &self.outputs {
            let changed = || {
                format!(
                    "output `{}` is no longer an array of {} values: write into it \
                     (`outputs[\"{}\"][:] = …`), do not resize it",
                    port.name, port.width, port.name
                )
            };
            match (port.handle, array) {
                (OutputHandle::F64(h), Array::F64(a)) => {
                    // SAFETY: as in `fill_inputs`; read only.
                    let src = unsafe { a.bind(py).as_slice() }.map_err(|_| changed())?;
                    let dst = ctx.output(h);
                    if src.len() != dst.len() {
                        return Err(changed());
                    }
                    dst.copy_from_slice(src);
                }
                (OutputHandle::Bool(h), Array::Bool(a)) => {
                    // SAFETY: as in `fill_inputs`; read only.
                    let src = unsafe { a.bind(py).as_slice() }.map_err(|_| changed())?;
                    if src.len() != port.width {
                        return Err(changed());
                    }
                    for (ch, &v) in src.iter().enumerate() {
                        ctx.write_bool(h, ch, v);
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Publishes nothing this tick (before the inputs are ready, or when `step` returned False).
    pub fn skip_outputs(&self, ctx: &mut StepContext<'_>) {
        for (port, _) in &self.outputs {
            match port.handle {
                OutputHandle::F64(h) => ctx.skip(h),
                OutputHandle::Bool(h) => ctx.skip(h),
            }
        }
    }
}

fn zeros<T: numpy::Element>(
    py: Python<'_>,
    width: usize,
    dict: &Bound<'_, PyDict>,
    name: &str,
) -> PyResult<Py<PyArray1<T>>> {
    let array = PyArray1::<T>::zeros(py, width, false);
    dict.set_item(name, &array)?;
    Ok(array.unbind())
}

/// The dict keys of a window input's block (its name) and stamps (`name.t`), made once.
fn window_keys(py: Python<'_>, name: &str) -> (Py<PyAny>, Py<PyAny>) {
    let key = |s: String| pyo3::types::PyString::new(py, &s).into_any().unbind();
    (key(name.to_string()), key(format!("{name}.t")))
}

/// A window input's block, (n, width), and its stamps, (n,).
type WindowArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// This tick's block of window input `h` as a read-only (n, width) float64 array, and its stamps in
/// seconds as a read-only (n,) one.
fn window_arrays<'py>(
    py: Python<'py>,
    ctx: &StepContext<'_>,
    h: myoflow_engine::WindowInput,
    width: usize,
) -> PyResult<WindowArrays<'py>> {
    let window = ctx.window(h);
    let values = PyArray2::<f64>::zeros(py, [window.len(), width], false);
    let times = PyArray1::<f64>::zeros(py, window.len(), false);
    {
        // SAFETY: both arrays were just made here, are contiguous and not yet shared with Python.
        let (v, t) = unsafe { (values.as_slice_mut()?, times.as_slice_mut()?) };
        for (k, (stamp, sample)) in window.iter().enumerate() {
            t[k] = stamp.as_secs_f64();
            v[k * width..(k + 1) * width].copy_from_slice(sample);
        }
    }
    let read_only = [("write", false)].into_py_dict(py)?;
    values.call_method("setflags", (), Some(&read_only))?;
    times.call_method("setflags", (), Some(&read_only))?;
    Ok((values, times))
}
