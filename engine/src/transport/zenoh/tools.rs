//! What the `myoflow echo` and `myoflow topics` commands do on zenoh: join a graph's network as a
//! plain peer, decode the samples of any myoflow topic, and ask the running hosts what they publish.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use zenoh::pubsub::Subscriber;
pub use zenoh::Session;
use zenoh::Wait;

use super::config::{tool_config, Endpoints};
use super::wire::{self, Frame, WireError};
use crate::transport::{NetworkError, Topic};

/// One topic a running host publishes, as `myoflow topics` lists it.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct TopicInfo {
    pub graph: String,
    pub host: String,
    pub key: String,
    pub component: String,
    pub port: String,
    /// `f64[3]`, `bool[1]`.
    #[serde(rename = "type")]
    pub ty: String,
    /// The producing component's rate in Hz.
    pub rate_hz: f64,
    /// The output's channel names (empty when it names none).
    #[serde(default)]
    pub channels: Vec<String>,
    #[serde(default)]
    pub unit: String,
}

/// The JSON a host's `@topics` queryable answers.
pub fn topics_json(graph: &str, host: &str, topics: &[Topic]) -> String {
    let list: Vec<TopicInfo> = topics
        .iter()
        .map(|t| TopicInfo {
            graph: graph.into(),
            host: host.into(),
            key: t.key.clone(),
            component: t.component.clone(),
            port: t.port.clone(),
            ty: t.ty.to_string(),
            rate_hz: t.rate.as_hz_f64(),
            channels: t.channels.clone(),
            unit: t.unit.clone(),
        })
        .collect();
    serde_json::to_string(&list).unwrap_or_else(|_| "[]".into())
}

/// Opens a zenoh session for a tool, listening on and connecting to `endpoints`.
pub fn open(endpoints: &Endpoints) -> Result<Session, NetworkError> {
    let err = |e: String| NetworkError::Open {
        host: "(tool)".into(),
        message: e,
    };
    let config = tool_config(endpoints).map_err(err)?;
    zenoh::open(config).wait().map_err(|e| err(e.to_string()))
}

/// Calls `on_frame(key, decoded)` for every payload published on a key matching `key_expr`.
pub fn subscribe<F>(
    session: &Session,
    key_expr: &str,
    on_frame: F,
) -> Result<Subscriber<()>, NetworkError>
where
    F: Fn(&str, Result<Frame<'_>, WireError>) + Send + Sync + 'static,
{
    session
        .declare_subscriber(key_expr.to_string())
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            on_frame(sample.key_expr().as_str(), wire::decode(&bytes, None));
        })
        .wait()
        .map_err(|e| NetworkError::Declare {
            key: key_expr.into(),
            message: e.to_string(),
        })
}

/// Asks every running host of every graph (or of `graph`) for its topics.
pub fn topics(
    session: &Session,
    graph: Option<&str>,
    wait: Duration,
) -> Result<Vec<TopicInfo>, NetworkError> {
    let key = format!("myoflow/{}/@topics/*", graph.unwrap_or("*"));
    let replies = session
        .get(&key)
        .timeout(wait)
        .wait()
        .map_err(|e| NetworkError::Declare {
            key: key.clone(),
            message: e.to_string(),
        })?;
    let mut all = Vec::new();
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            let bytes = sample.payload().to_bytes();
            match serde_json::from_slice::<Vec<TopicInfo>>(&bytes) {
                Ok(list) => all.extend(list),
                Err(e) => {
                    tracing::warn!(key = %sample.key_expr(), "ignored a topic list that does not parse: {e}")
                }
            }
        }
    }
    all.sort_by(|a, b| a.key.cmp(&b.key));
    all.dedup_by(|a, b| a.key == b.key);
    Ok(all)
}

/// How many zenoh peers and routers `session` is connected to.
pub fn peers(session: &Session) -> usize {
    let info = session.info();
    info.peers_zid().wait().count() + info.routers_zid().wait().count()
}
