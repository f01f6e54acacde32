use thiserror::Error;

use crate::component::ComponentError;
use crate::time::Time;

/// Why a run stopped early. Every component's `stop` has been called by the time this is returned.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("component `{component}` ({kind}) failed to start: {source}")]
    Start {
        component: String,
        kind: String,
        source: ComponentError,
    },
    #[error("component `{component}` ({kind}) failed at {at}: {source}")]
    Step {
        component: String,
        kind: String,
        at: Time,
        source: ComponentError,
    },
    #[error("component `{component}` ({kind}) failed to stop cleanly: {source}")]
    Stop {
        component: String,
        kind: String,
        source: ComponentError,
    },
    #[error("component `{component}` ({kind}) panicked at {at}: {message}; the graph was stopped")]
    Panicked {
        component: String,
        kind: String,
        at: Time,
        message: String,
    },
    #[error("myoflow failed on scheduler thread `{thread}`: {message}; every thread was stopped (please report this)")]
    Internal { thread: String, message: String },
    #[error("the run was aborted because another scheduler thread stopped")]
    Aborted,
    #[error("cannot start a scheduler thread: {0}")]
    Spawn(String),
    /// `--realtime` was asked for and the system refused it.
    #[error("{0}")]
    Realtime(String),
    #[error("unknown port `{0}` to tap; name it as `component.output`")]
    UnknownTap(String),
    #[error("the hosts of the split graph could not start together: {0}")]
    Network(#[from] crate::transport::NetworkError),
}
