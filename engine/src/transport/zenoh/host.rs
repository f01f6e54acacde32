//! One host of a split graph on zenoh: its session, its presence (a liveliness token), what it knows of
//! the other hosts, and the start every host agrees on.
//!
//! Keys besides the topics (verbatim `@` chunks, which `myoflow/**` does not match):
//! - `myoflow/<graph>/@host/<name>`: liveliness token of a running host (declared after its
//!   subscribers, so a host that sees it can already reach them);
//! - `myoflow/<graph>/@done/<name>`: liveliness token of a host that finished its run normally;
//! - `myoflow/<graph>/@start`: queryable answering the agreed start (8 bytes: UNIX ns, little-endian;
//!   1 byte: 1 simulated, 0 wall clock) once a host knows it;
//! - `myoflow/<graph>/@topics/<name>`: queryable answering the host's topics as JSON.
//!
//! How the hosts agree on a start is in [`super::start`].

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::query::Queryable;
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

use super::config::host_config;
use super::peers::{last_chunk, Peer, Shared};
use super::publish::{TopicOut, ZenohOutbound};
use super::settings::HostSettings;
use super::subscribe::{LinkStats, TopicSubscription};
use crate::graph::Graph;
use crate::time::ClockMode;
use crate::transport::{HostNetwork, Inbound, NetworkError, Outbound, Start, Topic};

/// How often a host waiting for the others looks again.
pub(super) const POLL: Duration = Duration::from_millis(20);

/// How long a host waits for the others.
#[derive(Clone, Copy, Debug)]
pub struct HostOptions {
    /// For every host to be present before the start.
    pub start_timeout: Duration,
    /// For the other hosts to finish after this one has (so samples in flight arrive).
    pub finish_timeout: Duration,
    /// Publish every sample in a batch of its own. Off by default: zenoh batches only under
    /// back-pressure, so latency is the same when the link keeps up, and a stalled sender queues
    /// samples in batches instead of dropping them when its few batch slots are full.
    pub express: bool,
}

impl Default for HostOptions {
    fn default() -> HostOptions {
        HostOptions {
            start_timeout: Duration::from_secs(60),
            finish_timeout: Duration::from_secs(5),
            express: false,
        }
    }
}

pub(super) struct Inner {
    pub session: Session,
    pub graph: String,
    pub name: String,
    /// Every host that runs a component, this one included, sorted (the first is the leader).
    pub hosts: Vec<String>,
    pub options: HostOptions,
    pub shared: Arc<Shared>,
    pub outs: Mutex<Vec<Arc<TopicOut>>>,
    links: Mutex<Vec<Arc<Mutex<LinkStats>>>>,
    /// One subscription per topic this host reads, shared by the links reading it.
    subscriptions: Mutex<HashMap<String, Arc<TopicSubscription>>>,
    tokens: Mutex<Vec<LivelinessToken>>,
    _watchers: Vec<Subscriber<()>>,
    _queryables: Vec<Queryable<()>>,
}

/// A host's zenoh side; cheap to clone (the runtime holds one, `myoflow run` another for the summary).
#[derive(Clone)]
pub struct ZenohHost {
    pub(super) inner: Arc<Inner>,
}

pub(super) fn open_err(host: &str, e: impl std::fmt::Display) -> NetworkError {
    NetworkError::Open {
        host: host.into(),
        message: e.to_string(),
    }
}

/// Zenoh refused to declare `key`.
fn declare_err(key: &str, e: zenoh::Error) -> NetworkError {
    NetworkError::Declare {
        key: key.into(),
        message: e.to_string(),
    }
}

impl ZenohHost {
    /// Opens host `host`'s zenoh session as its `[hosts.NAME]` table says and starts watching the
    /// other hosts of `graph`.
    pub fn open(
        graph: &Graph,
        host: &str,
        options: HostOptions,
    ) -> Result<ZenohHost, NetworkError> {
        let session = open_session(graph, host)?;
        let hosts = hosts_running_components(graph);
        let shared = shared_state(&hosts, host);
        let g = &graph.name;
        let watchers = vec![
            watch_tokens(&session, g, "@host", &shared, Shared::on_host_token)?,
            watch_tokens(&session, g, "@done", &shared, Shared::on_done_token)?,
        ];
        let queryables = vec![
            answer_start(&session, g, &shared)?,
            answer_topics(&session, g, host, &shared)?,
        ];
        Ok(ZenohHost {
            inner: Arc::new(Inner {
                session,
                graph: g.clone(),
                name: host.into(),
                hosts,
                options,
                shared,
                outs: Mutex::new(Vec::new()),
                links: Mutex::new(Vec::new()),
                subscriptions: Mutex::new(HashMap::new()),
                tokens: Mutex::new(Vec::new()),
                _watchers: watchers,
                _queryables: queryables,
            }),
        })
    }

    pub fn name(&self) -> &str {
        &self.inner.name
    }

    /// The hosts not present now.
    pub(super) fn missing(&self) -> Vec<String> {
        let peers = self.inner.shared.peers.lock();
        peers
            .map(|p| {
                p.iter()
                    .filter(|(_, peer)| !peer.present.load(Ordering::Relaxed))
                    .map(|(n, _)| n.clone())
                    .collect()
            })
            .unwrap_or_default()
    }

    pub(super) fn declare_token(&self, kind: &str) -> Result<(), NetworkError> {
        let key = format!("myoflow/{}/@{kind}/{}", self.inner.graph, self.inner.name);
        let token = self
            .inner
            .session
            .liveliness()
            .declare_token(&key)
            .wait()
            .map_err(|e| declare_err(&key, e))?;
        if let Ok(mut t) = self.inner.tokens.lock() {
            t.push(token);
        }
        Ok(())
    }

    pub(super) fn linked_unmatched(&self) -> Vec<String> {
        let outs = self.inner.outs.lock();
        outs.map(|o| {
            o.iter()
                .filter(|t| t.topic.linked && !t.is_matched())
                .map(|t| t.topic.key.clone())
                .collect()
        })
        .unwrap_or_default()
    }

    /// The statistics of every link into this host, so far.
    pub fn links(&self) -> Vec<LinkStats> {
        let links = self.inner.links.lock();
        links
            .map(|l| {
                l.iter()
                    .filter_map(|s| s.lock().ok().map(|s| s.clone()))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// (key, samples sent) of every topic this host publishes.
    pub fn published(&self) -> Vec<(String, u64)> {
        let outs = self.inner.outs.lock();
        outs.map(|o| {
            o.iter()
                .map(|t| (t.topic.key.clone(), t.sent.load(Ordering::Relaxed)))
                .collect()
        })
        .unwrap_or_default()
    }

    /// Hosts lost and back during the run.
    pub fn events(&self) -> Vec<String> {
        self.inner
            .shared
            .events
            .lock()
            .map(|e| e.clone())
            .unwrap_or_default()
    }

    /// What went wrong on the network during the run, one line each: hosts lost, payloads that did
    /// not decode, frames refused as implausible, links that resynchronised. Empty when nothing did.
    pub fn alarms(&self) -> Vec<String> {
        let mut alarms: Vec<String> = self
            .events()
            .into_iter()
            .filter(|e| e.contains("was lost"))
            .collect();
        for l in self.links() {
            for (n, what) in [
                (l.malformed, "payloads that did not decode"),
                (
                    l.rejected,
                    "frames refused as implausible (forged, or a confused producer)",
                ),
                (l.resyncs, "resynchronisations after refused frames"),
            ] {
                if n > 0 {
                    alarms.push(format!("link {}: {n} {what}", l.link));
                }
            }
        }
        alarms
    }

    /// The summary `myoflow run --host` prints after the component table.
    pub fn summary(&self) -> String {
        super::report::summary(
            &self.inner.name,
            &self.links(),
            &self.published(),
            &self.events(),
        )
    }
}

/// Opens the zenoh session of `graph`'s host `host` with the settings of its `[hosts.NAME]` table.
fn open_session(graph: &Graph, host: &str) -> Result<Session, NetworkError> {
    let decl = graph
        .host(host)
        .ok_or_else(|| open_err(host, "the graph declares no such host"))?;
    let settings = HostSettings::of(decl, &graph.source).map_err(|errors| {
        let text: Vec<String> = errors.iter().map(|e| e.to_string()).collect();
        open_err(host, text.join("; "))
    })?;
    if let Some(warning) = super::config::exposure(host, &settings) {
        tracing::warn!("{warning}");
    }
    let mut config = host_config(&settings).map_err(|e| open_err(host, e))?;
    let every_host: Vec<(String, HostSettings)> = graph
        .hosts
        .iter()
        .filter_map(|h| Some((h.name.clone(), HostSettings::of(h, &graph.source).ok()?)))
        .collect();
    if let Some(acl) = super::access::access_control(graph, host, &every_host) {
        config
            .insert_json5("access_control", &acl.to_string())
            .map_err(|e| open_err(host, format!("its access control: {e}")))?;
        tracing::info!(
            "host `{host}`: access control on, keyed on certificate names ({} subjects)",
            acl["subjects"].as_array().map_or(0, Vec::len)
        );
    }
    zenoh::open(config).wait().map_err(|e| open_err(host, e))
}

/// Every host of `graph` that runs a component, sorted (the first is the leader).
fn hosts_running_components(graph: &Graph) -> Vec<String> {
    let mut hosts: Vec<String> = graph
        .hosts
        .iter()
        .filter(|h| {
            graph
                .components
                .iter()
                .any(|c| c.host.as_ref() == Some(&h.name))
        })
        .map(|h| h.name.clone())
        .collect();
    hosts.sort();
    hosts
}

/// The state host `host` shares with its callbacks, before any of the other `hosts` is seen.
fn shared_state(hosts: &[String], host: &str) -> Arc<Shared> {
    let peers = hosts
        .iter()
        .filter(|h| *h != host)
        .map(|h| (h.clone(), Peer::new()))
        .collect();
    Arc::new(Shared {
        peers: Mutex::new(peers),
        agreed: Mutex::new(None),
        origin: OnceLock::new(),
        wall_origin_unix_ns: Arc::default(),
        events: Mutex::new(Vec::new()),
        topics: Mutex::new(Vec::new()),
    })
}

/// Watches the liveliness tokens `myoflow/<graph>/<chunk>/*`, present ones included, handing each
/// change to `on_token` with the host it names.
fn watch_tokens(
    session: &Session,
    graph: &str,
    chunk: &str,
    shared: &Arc<Shared>,
    on_token: fn(&Shared, &str, SampleKind),
) -> Result<Subscriber<()>, NetworkError> {
    let key = format!("myoflow/{graph}/{chunk}/*");
    let s = shared.clone();
    session
        .liveliness()
        .declare_subscriber(&key)
        .history(true)
        .callback(move |sample| on_token(&s, last_chunk(sample.key_expr().as_str()), sample.kind()))
        .wait()
        .map_err(|e| declare_err(&key, e))
}

/// Answers `myoflow/<graph>/@start` with the agreed start, once this host knows it.
fn answer_start(
    session: &Session,
    graph: &str,
    shared: &Arc<Shared>,
) -> Result<Queryable<()>, NetworkError> {
    let key = format!("myoflow/{graph}/@start");
    let (s, k) = (shared.clone(), key.clone());
    session
        .declare_queryable(&key)
        .callback(move |query| {
            let agreed = s.agreed.lock().ok().and_then(|a| *a);
            if let Some(a) = agreed {
                let _ = query.reply(k.clone(), a.to_bytes().to_vec()).wait();
            }
        })
        .wait()
        .map_err(|e| declare_err(&key, e))
}

/// Answers `myoflow/<graph>/@topics/<host>` with host `host`'s topics as JSON.
fn answer_topics(
    session: &Session,
    graph: &str,
    host: &str,
    shared: &Arc<Shared>,
) -> Result<Queryable<()>, NetworkError> {
    let key = format!("myoflow/{graph}/@topics/{host}");
    let (s, k) = (shared.clone(), key.clone());
    let (g, h) = (graph.to_string(), host.to_string());
    session
        .declare_queryable(&key)
        .callback(move |query| {
            let list = s.topics.lock().map(|t| t.clone()).unwrap_or_default();
            let json = super::tools::topics_json(&g, &h, &list);
            let _ = query.reply(k.clone(), json).wait();
        })
        .wait()
        .map_err(|e| declare_err(&key, e))
}

impl HostNetwork for ZenohHost {
    fn publisher(&mut self, topic: &Topic) -> Result<Box<dyn Outbound>, NetworkError> {
        let out = TopicOut::new(topic.clone());
        if let Ok(mut outs) = self.inner.outs.lock() {
            outs.push(out.clone());
        }
        if let Ok(mut t) = self.inner.shared.topics.lock() {
            t.push(topic.clone());
        }
        Ok(Box::new(ZenohOutbound::new(out)))
    }

    fn subscriber(
        &mut self,
        topic: &Topic,
        link: &str,
        producer_host: &str,
    ) -> Result<Box<dyn Inbound>, NetworkError> {
        let present = self
            .inner
            .shared
            .peers
            .lock()
            .ok()
            .and_then(|p| p.get(producer_host).map(|peer| peer.present.clone()))
            .unwrap_or_else(|| Arc::new(AtomicBool::new(false)));
        let subscription = {
            let mut subs = self
                .inner
                .subscriptions
                .lock()
                .map_err(|_| NetworkError::Declare {
                    key: topic.key.clone(),
                    message: "the host's subscriptions are poisoned".into(),
                })?;
            match subs.get(&topic.key) {
                Some(s) => s.clone(),
                None => {
                    let origin = self.inner.shared.wall_origin_unix_ns.clone();
                    let s = TopicSubscription::declare(&self.inner.session, topic, origin)?;
                    subs.insert(topic.key.clone(), s.clone());
                    s
                }
            }
        };
        let (inbound, stats) = subscription.add_link(link, producer_host, present);
        if let Ok(mut l) = self.inner.links.lock() {
            l.push(stats);
        }
        Ok(Box::new(inbound))
    }

    fn start(&mut self, clock: ClockMode, abort: &AtomicBool) -> Result<Start, NetworkError> {
        self.agree(clock, abort)
    }

    fn finish(&mut self) {
        if let Err(e) = self.declare_token("done") {
            tracing::warn!("could not tell the other hosts this one finished: {e}");
        }
        let until = Instant::now() + self.inner.options.finish_timeout;
        loop {
            let waiting = self.inner.shared.peers.lock().is_ok_and(|p| {
                p.values()
                    .any(|peer| peer.present.load(Ordering::Relaxed) && !peer.done)
            });
            if !waiting || Instant::now() > until {
                return;
            }
            std::thread::sleep(POLL);
        }
    }
}
