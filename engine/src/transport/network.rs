//! What the runtime needs from a transport that links the hosts of a split graph.
//!
//! [`crate::Runtime::build_for_host`] builds one host's components and asks its [`HostNetwork`] for a
//! publisher per output and a subscriber per input whose producer runs on another host; `run` asks it
//! to agree on a start with the other hosts before the first tick and to say goodbye after the last.
//! The zenoh implementation is [`crate::transport::zenoh::ZenohHost`] (feature `zenoh`); the engine
//! itself knows nothing of zenoh, so plugins and the component library never link it.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use thiserror::Error;

use super::{Inbound, Outbound};
use crate::port::PortType;
use crate::time::{ClockMode, Rate, Time};

/// Why `text` cannot be one chunk of a topic key (`myoflow/<graph>/<component>/<port>`), if it cannot:
/// the rules of zenoh key expressions, which any pub/sub transport's keys would follow too.
pub fn key_chunk_problem(text: &str) -> Option<&'static str> {
    if text.is_empty() {
        Some("it is empty")
    } else if text.contains('/') {
        Some("it contains `/`, which separates key chunks")
    } else if text.contains(['*', '$', '?', '#']) {
        Some("it contains one of `* $ ? #`, which zenoh reserves for wildcards and selectors")
    } else if text.starts_with('@') {
        Some("it starts with `@`, which zenoh reserves for verbatim chunks")
    } else if text.chars().any(char::is_whitespace) {
        Some("it contains white space")
    } else {
        None
    }
}

/// One output port as the network sees it: `myoflow/<graph>/<component>/<port>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Topic {
    pub key: String,
    pub component: String,
    pub port: String,
    pub ty: PortType,
    /// The producing component's rate.
    pub rate: Rate,
    /// The output's channel names (empty when it names none) and unit.
    pub channels: Vec<String>,
    pub unit: String,
    /// A component on another host reads this output (so it must reach it from the first sample).
    pub linked: bool,
}

impl Topic {
    /// The key of `component.port` in `graph`, or why one of them cannot be a key chunk.
    pub fn key_of(graph: &str, component: &str, port: &str) -> Result<String, NetworkError> {
        for (what, name) in [
            ("graph name", graph),
            ("component", component),
            ("port", port),
        ] {
            if let Some(reason) = key_chunk_problem(name) {
                return Err(NetworkError::BadKey {
                    what,
                    name: name.into(),
                    reason,
                });
            }
        }
        Ok(format!("myoflow/{graph}/{component}/{port}"))
    }
}

/// The instant every host of a run agreed to start at.
#[derive(Clone, Copy, Debug)]
pub struct Start {
    /// This machine's monotonic instant of graph time zero (wall clock; every host maps its own
    /// instant to the same absolute start, so they share one timeline).
    pub origin: Instant,
    /// Graph time this host starts ticking at: zero, or later when it joins a run already under way.
    pub join_at: Time,
}

#[derive(Debug, Error)]
pub enum NetworkError {
    #[error("{what} `{name}` cannot be part of a topic key: {reason}")]
    BadKey {
        what: &'static str,
        name: String,
        reason: &'static str,
    },
    #[error("cannot open the zenoh session of host `{host}`: {message}")]
    Open { host: String, message: String },
    #[error("cannot declare `{key}` on zenoh: {message}")]
    Declare { key: String, message: String },
    #[error("gave up after {waited_s:.1} s waiting for host(s) {missing} to join; start them with `myoflow run GRAPH --host NAME` (and check that `listen`/`connect` endpoints reach each other)")]
    StartTimeout { waited_s: f64, missing: String },
    #[error("the run was aborted while waiting for the other hosts")]
    Aborted,
}

/// The links of one host to the other hosts of its graph.
pub trait HostNetwork: Send {
    /// The publisher of one of this host's outputs (every output is published, for `myoflow echo`).
    fn publisher(&mut self, topic: &Topic) -> Result<Box<dyn Outbound>, NetworkError>;
    /// The subscriber feeding one input from `topic`, published by `producer_host`. `link` names the
    /// link in reports (`producer.port → consumer.port`).
    fn subscriber(
        &mut self,
        topic: &Topic,
        link: &str,
        producer_host: &str,
    ) -> Result<Box<dyn Inbound>, NetworkError>;
    /// Blocks until every host of the graph is present and they agree on a start.
    fn start(&mut self, clock: ClockMode, abort: &AtomicBool) -> Result<Start, NetworkError>;
    /// Tells the other hosts this one has finished, and waits (bounded) until they have too, so the
    /// last samples in flight reach them.
    fn finish(&mut self);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_chunks_refuse_separators_wildcards_and_verbatim_marks() {
        assert_eq!(key_chunk_problem("emg_rms"), None);
        assert_eq!(key_chunk_problem("pa10-arm.v2"), None);
        assert!(key_chunk_problem("").is_some());
        assert!(key_chunk_problem("a/b").unwrap().contains('/'));
        assert!(key_chunk_problem("a*").is_some());
        assert!(key_chunk_problem("what?").is_some());
        assert!(key_chunk_problem("@admin").unwrap().contains('@'));
        assert!(key_chunk_problem("two words").is_some());
    }
}
