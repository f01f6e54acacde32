//! The numpy arrays a Python component's `step` reads and writes: one per port, allocated once when
//! the component is built and the same objects every tick (so the class may keep references), filled
//! from the engine's inputs before `step` and copied to its outputs after. float64 for `f64` ports,
//! bool for `bool` ports; input arrays are read-only to Python.

use myoflow_engine::StepContext;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::ports::{Declared, InputHandle, OutputHandle, PortHandles};

/// One port's array.
pub enum Array {
    F64(Py<PyArray1<f64>>),
    Bool(Py<PyArray1<bool>>),
}

/// Every port's array, in declaration order, with the handles they copy through.
pub struct PortArrays {
    inputs: Vec<(Declared<InputHandle>, Array)>,
    outputs: Vec<(Declared<OutputHandle>, Array)>,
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
        Ok((PortArrays { inputs, outputs }, in_dict, out_dict))
    }

    /// Whether every required input has had a sample (before that `step` is not called).
    pub fn inputs_ready(&self, ctx: &StepContext<'_>) -> bool {
        self.inputs.iter().all(|(port, _)| {
            port.optional
                || match port.handle {
                    InputHandle::F64(h) => ctx.stamp(h).is_some(),
                    InputHandle::Bool(h) => ctx.stamp(h).is_some(),
                }
        })
    }

    /// Copies this tick's input values into the input arrays: an optional input that has had no
    /// sample (or is unconnected) reads NaN, or false.
    pub fn fill_inputs(&self, py: Python<'_>, ctx: &StepContext<'_>) {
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
                _ => {}
            }
        }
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
