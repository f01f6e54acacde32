//! Loading a Python component's class: running its file, reading its `ports`, building its instance
//! — each failure a typed [`PythonError`] at the file (and line) to fix.

use std::sync::Arc;

use myoflow_engine::DeclareContext;
use pyo3::prelude::*;
use pyo3::types::PyModule;

use super::arrays::PortArrays;
use super::error::{self, PythonError};
use super::{interpreter, ports, PythonComponent, PythonParams, PythonPorts};

/// Runs the file, finds the class and declares its ports.
pub(super) fn load(
    p: &PythonParams,
    cx: &mut DeclareContext<'_>,
) -> Result<PythonPorts, PythonError> {
    let path = cx.resolve(&p.file);
    std::fs::metadata(&path).map_err(|source| PythonError::Read {
        path: path.clone(),
        source,
    })?;
    interpreter::start()?;
    let label = format!("{} ({})", p.class, p.file.display());
    let params = serde_json::Value::Object(p.params.clone()).to_string();
    Python::attach(|py| {
        let boot = interpreter::bootstrap(py)?;
        boot.call_method0("require_numpy")
            .map_err(|e| PythonError::Interpreter(e.value(py).to_string()))?;
        let running = format!("running `{}`", path.display());
        let (class, defined): (Py<PyAny>, Vec<String>) = boot
            .call_method1("load_class", (&path, &p.class, module_name(cx.id())))
            .and_then(|r| r.extract())
            .map_err(|e| interpreter::raised(py, running, &e))?;
        if class.is_none(py) {
            return Err(PythonError::NoClass {
                path: path.clone(),
                class: p.class.clone(),
                defined: error::list_classes(&defined),
            });
        }
        let declared = boot.call_method1("declare", (&class, params, cx.rate().as_hz_f64()));
        let (json, file, line): (String, String, usize) = match declared.and_then(|r| r.extract()) {
            Ok(v) => v,
            Err(e) => return Err(class_error(py, &boot, &class, "ports", &p.class, e)),
        };
        let handles = ports::declare(&json, cx).map_err(|message| PythonError::Class {
            path: file,
            line,
            class: p.class.clone(),
            what: "ports",
            message,
        })?;
        Ok(PythonPorts {
            class: Arc::new(class),
            handles,
            label,
        })
    })
}

/// `cls(params, rate_hz)`, its methods and its port arrays.
pub(super) fn instantiate(
    p: &PythonParams,
    ports: PythonPorts,
    rate_hz: f64,
) -> Result<PythonComponent, PythonError> {
    interpreter::start()?;
    let params = serde_json::Value::Object(p.params.clone()).to_string();
    Python::attach(|py| {
        let boot = interpreter::bootstrap(py)?;
        let during = format!("building `{}` (its `__init__`)", ports.label);
        let (arrays, inputs, outputs) = PortArrays::new(py, &ports.handles)
            .map_err(|e| interpreter::raised(py, &during, &e))?;
        let class = ports.class.bind(py);
        let made = boot
            .call_method1("make", (class, params, rate_hz, inputs, outputs))
            .and_then(|r| {
                r.extract::<(
                    Py<PyAny>,
                    Py<PyAny>,
                    Option<Py<PyAny>>,
                    Option<Py<PyAny>>,
                    Py<PyAny>,
                    Py<PyAny>,
                )>()
            });
        let (instance, step, start, stop, in_view, out_view) = match made {
            Ok(v) => v,
            Err(e) if is_ports_error(py, &boot, &e) => {
                return Err(class_error(
                    py,
                    &boot,
                    class.as_unbound(),
                    "step",
                    &p.class,
                    e,
                ))
            }
            Err(e) => return Err(interpreter::raised(py, during, &e)),
        };
        Ok(PythonComponent {
            label: ports.label.clone(),
            arrays,
            step,
            start,
            stop,
            views: (in_view, out_view),
            _instance: instance,
            ready: false,
        })
    })
}

/// A refusal of the class (`PortsError`, at the file and line of `what`), or what it raised.
fn class_error(
    py: Python<'_>,
    boot: &Bound<'_, PyModule>,
    class: &Py<PyAny>,
    what: &'static str,
    class_name: &str,
    e: PyErr,
) -> PythonError {
    if !is_ports_error(py, boot, &e) {
        return interpreter::raised(py, format!("running `{class_name}.{what}`"), &e);
    }
    let (path, line) = boot
        .call_method1("where", (class,))
        .and_then(|w| w.extract::<(String, usize)>())
        .unwrap_or_else(|_| ("?".into(), 0));
    let (path, line) = if what == "ports" {
        boot.getattr("where")
            .and_then(|f| f.call1((class.bind(py).getattr("ports")?,)))
            .and_then(|w| w.extract::<(String, usize)>())
            .unwrap_or((path, line))
    } else {
        (path, line)
    };
    PythonError::Class {
        path,
        line,
        class: class_name.into(),
        what,
        message: e.value(py).to_string(),
    }
}

fn is_ports_error(py: Python<'_>, boot: &Bound<'_, PyModule>, e: &PyErr) -> bool {
    boot.getattr("PortsError")
        .map(|t| e.is_instance(py, &t))
        .unwrap_or(false)
}

/// The module name the file runs as: `myoflow_<id>`, letters, digits and `_`.
fn module_name(id: &str) -> String {
    let safe: String = id
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("myoflow_{safe}")
}
