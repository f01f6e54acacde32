//! Why a component could not be declared or built, and why it failed while running.

use std::path::PathBuf;

use thiserror::Error;

/// Why a component's params were refused, or the component could not be built from them.
#[derive(Debug, Error)]
pub enum BuildError {
    /// A param (by its dotted path, `tracker.rate_hz`, `gains[2]`) that makes no sense; the loader
    /// points at its key in the graph file.
    #[error("param `{param}` {reason}")]
    InvalidParam { param: String, reason: String },
    /// A port the component declared cannot exist (its width, its name).
    #[error("{role} `{port}`: {reason}")]
    Port {
        role: &'static str,
        port: String,
        reason: String,
    },
    #[error("cannot open `{path}`: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Invalid(String),
    /// A typed error from the component's own domain (a data file, a model), kept as the source.
    #[error(transparent)]
    Source(Box<dyn std::error::Error + Send + Sync>),
}

impl BuildError {
    /// Wraps a component's own typed error, keeping it inspectable (`downcast_ref`).
    pub fn source(e: impl std::error::Error + Send + Sync + 'static) -> BuildError {
        BuildError::Source(Box::new(e))
    }
    /// The param at dotted path `param` is refused, because `reason` (a sentence fragment that reads
    /// after the param's name: "must be positive").
    pub fn param(param: &str, reason: impl std::fmt::Display) -> BuildError {
        BuildError::InvalidParam {
            param: param.into(),
            reason: reason.to_string(),
        }
    }
}

/// Why a component failed while running.
///
/// One pointer wide, so that the `Result<(), ComponentError>` every step returns comes back in a
/// register (an error is rare; the step that succeeds should not pay for its size).
#[derive(Debug, Error)]
#[error(transparent)]
pub struct ComponentError(Box<ComponentFailure>);

/// What a [`ComponentError`] holds.
#[derive(Debug, Error)]
pub enum ComponentFailure {
    #[error("{0}")]
    Failed(String),
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
}

impl From<std::io::Error> for ComponentError {
    fn from(e: std::io::Error) -> ComponentError {
        ComponentError(Box::new(ComponentFailure::Io(e)))
    }
}

impl ComponentError {
    pub fn failed(msg: impl std::fmt::Display) -> ComponentError {
        ComponentError(Box::new(ComponentFailure::Failed(msg.to_string())))
    }
    /// What failed.
    pub fn failure(&self) -> &ComponentFailure {
        &self.0
    }
}
