//! The one embedded interpreter of a myoflow process: started on first use, with the user's virtual
//! environment put first on `sys.path`, and myoflow's helper module (`bootstrap.py`) loaded in it.
//!
//! Which Python: the one pyo3 linked when myoflow was built (`PYO3_PYTHON`, else `python3` on `PATH`).
//! Which packages: its own site-packages, `PYTHONPATH`, and — first — those of the virtual environment
//! named by `VIRTUAL_ENV` (what `source ENV/bin/activate` sets), which must have been made with the same
//! Python version; the graph file's Python file's folder is importable too. Python's signal handlers
//! are not installed (Ctrl-C stays myoflow's: the run stops cleanly).

use std::ffi::CString;
use std::sync::OnceLock;

use pyo3::prelude::*;
use pyo3::types::PyModule;

use super::error::PythonError;

const BOOTSTRAP: &str = include_str!("bootstrap.py");
const BOOTSTRAP_FILE: &std::ffi::CStr = c"<myoflow python.component>";

static STARTED: OnceLock<Result<Py<PyModule>, String>> = OnceLock::new();

/// myoflow's helper module in the (started) interpreter, or why the interpreter could not start.
pub fn bootstrap(py: Python<'_>) -> Result<Bound<'_, PyModule>, PythonError> {
    match started() {
        Ok(module) => Ok(module.bind(py).clone()),
        Err(message) => Err(PythonError::Interpreter(message.clone())),
    }
}

/// Starts the interpreter (once per process); call before [`Python::attach`].
pub fn start() -> Result<(), PythonError> {
    started()
        .as_ref()
        .map(|_| ())
        .map_err(|m| PythonError::Interpreter(m.clone()))
}

fn started() -> &'static Result<Py<PyModule>, String> {
    STARTED.get_or_init(|| {
        Python::initialize();
        Python::attach(|py| {
            let code = CString::new(BOOTSTRAP).map_err(|e| e.to_string())?;
            let module = PyModule::from_code(py, &code, BOOTSTRAP_FILE, c"myoflow_embedded")
                .map_err(|e| e.to_string())?;
            match module.call_method0("use_virtual_env") {
                Ok(venv) => {
                    let venv: Option<String> = venv.extract().unwrap_or(None);
                    tracing::info!(
                        virtual_env = venv.as_deref().unwrap_or("(none)"),
                        version = Python::version_str(),
                        "embedded Python started"
                    );
                    Ok(module.unbind())
                }
                Err(e) => Err(e.value(py).to_string()),
            }
        })
    })
}

/// The traceback of `error` (myoflow's own frames left out), as Python prints it.
pub fn traceback(py: Python<'_>, error: &PyErr) -> String {
    let formatted = bootstrap(py).and_then(|b| {
        b.call_method1("format_error", (error.value(py), error.traceback(py)))
            .and_then(|s| s.extract::<String>())
            .map_err(|e| PythonError::Interpreter(e.to_string()))
    });
    formatted.unwrap_or_else(|_| error.to_string())
}

/// `error` raised while `during`, with its traceback.
pub fn raised(py: Python<'_>, during: impl Into<String>, error: &PyErr) -> PythonError {
    PythonError::Raised {
        during: during.into(),
        traceback: traceback(py, error),
    }
}
