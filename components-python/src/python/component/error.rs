//! Why a Python component could not be declared, built or run: typed, each naming the file (and line)
//! the user must fix, Python's own errors carrying their traceback.

use std::path::PathBuf;

use myoflow_engine::BuildError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum PythonError {
    /// The embedded interpreter could not start, or refused the virtual environment.
    #[error("the embedded Python cannot start: {0}")]
    Interpreter(String),
    #[error("cannot read the Python file `{}`: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The user's code raised, while `during` ("running graphs/envelope.py", "Envelope.__init__").
    #[error("Python raised while {during}:\n{traceback}")]
    Raised { during: String, traceback: String },
    #[error("`{}` has no class `{class}`; it defines {defined}", path.display())]
    NoClass {
        path: PathBuf,
        class: String,
        defined: String,
    },
    /// The class's `ports` (or its `step`) cannot be used as written.
    #[error("{path}:{line}: `{class}.{what}` {message}")]
    Class {
        path: String,
        line: usize,
        class: String,
        what: &'static str,
        message: String,
    },
}

impl PythonError {
    /// The error as the engine reports a refused component: at the param a user would change when
    /// that is the fix (`file`, `class`), else the component.
    pub fn into_build(self) -> BuildError {
        match self {
            PythonError::Read { path, source } => BuildError::param(
                "file",
                format!("names `{}`, which cannot be read: {source}", path.display()),
            ),
            PythonError::NoClass {
                path,
                class,
                defined,
            } => BuildError::param(
                "class",
                format!(
                    "is `{class}`, which `{}` does not define; it defines {defined}",
                    path.display()
                ),
            ),
            other => BuildError::source(other),
        }
    }
}

/// The classes a file defines, for [`PythonError::NoClass`]: "`A`, `B`" or "no class".
pub fn list_classes(defined: &[String]) -> String {
    if defined.is_empty() {
        "no class".into()
    } else {
        let names: Vec<String> = defined.iter().map(|c| format!("`{c}`")).collect();
        format!("the classes {}", names.join(", "))
    }
}
