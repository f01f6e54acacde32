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
//! Start: every host waits until it sees every host of the graph. The first host by name (the leader)
//! then fixes the start [`START_MARGIN`] ahead of its clock; the others learn it by querying `@start`,
//! which every host that knows it answers. A host that finds a start already in the past (it joined
//! late, or was restarted) starts at the present graph time instead of zero. All hosts map the same
//! absolute start to their own monotonic clock, so they share one timeline (to the accuracy of their
//! clock synchronisation, e.g. NTP or PTP, when on different machines).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::query::Queryable;
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

use super::config::host_config;
use super::link::{declare_inbound, unix_now_ns, LinkStats, TopicOut, ZenohOutbound};
use crate::graph::Graph;
use crate::runtime::ClockMode;
use crate::time::Time;
use crate::transport::{HostNetwork, Inbound, NetworkError, Outbound, Start, Topic};

/// How far ahead of the leader's clock the start is fixed, so every host learns it in time.
pub const START_MARGIN: Duration = Duration::from_millis(500);
const POLL: Duration = Duration::from_millis(20);
const QUERY_TIMEOUT: Duration = Duration::from_millis(500);

/// How long a host waits for the others.
#[derive(Clone, Copy, Debug)]
pub struct HostOptions {
    /// For every host to be present before the start.
    pub start_timeout: Duration,
    /// For the other hosts to finish after this one has (so samples in flight arrive).
    pub finish_timeout: Duration,
    /// Publish without zenoh's batching (lower latency at high rates).
    pub express: bool,
}

impl Default for HostOptions {
    fn default() -> HostOptions {
        HostOptions {
            start_timeout: Duration::from_secs(60),
            finish_timeout: Duration::from_secs(5),
            express: true,
        }
    }
}

#[derive(Debug)]
struct Peer {
    present: Arc<AtomicBool>,
    done: bool,
    lost: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Agreement {
    start_unix_ns: u64,
    sim: bool,
}

impl Agreement {
    fn to_bytes(self) -> [u8; 9] {
        let mut b = [0; 9];
        b[..8].copy_from_slice(&self.start_unix_ns.to_le_bytes());
        b[8] = u8::from(self.sim);
        b
    }
    fn from_bytes(b: &[u8]) -> Option<Agreement> {
        let start = u64::from_le_bytes(b.get(..8)?.try_into().ok()?);
        let sim = match b.get(8)? {
            0 => false,
            1 => true,
            _ => return None,
        };
        (b.len() == 9).then_some(Agreement {
            start_unix_ns: start,
            sim,
        })
    }
}

/// State the zenoh callbacks share with the host.
#[derive(Debug)]
struct Shared {
    peers: Mutex<BTreeMap<String, Peer>>,
    agreed: Mutex<Option<Agreement>>,
    origin: OnceLock<Instant>,
    events: Mutex<Vec<String>>,
    topics: Mutex<Vec<Topic>>,
}

impl Shared {
    /// "at graph time 1.234 s", once the timeline has started.
    fn when(&self) -> String {
        match self.origin.get() {
            Some(o) => format!(
                " at graph time {:.3} s",
                Instant::now().saturating_duration_since(*o).as_secs_f64()
            ),
            None => " before the start".into(),
        }
    }

    fn on_host_token(&self, host: &str, kind: SampleKind) {
        let Ok(mut peers) = self.peers.lock() else {
            return;
        };
        let Some(peer) = peers.get_mut(host) else {
            return;
        };
        match kind {
            SampleKind::Put => {
                peer.present.store(true, Ordering::Relaxed);
                if peer.lost > 0 {
                    let e = format!("host `{host}` is back{}", self.when());
                    tracing::warn!("{e}");
                    self.record(e);
                } else {
                    tracing::info!("host `{host}` is present");
                }
            }
            SampleKind::Delete => {
                peer.present.store(false, Ordering::Relaxed);
                if peer.done {
                    tracing::info!("host `{host}` finished");
                } else {
                    peer.lost += 1;
                    let e = format!("host `{host}` was lost{}", self.when());
                    tracing::warn!("{e}; the inputs it feeds go stale after their max_age");
                    self.record(e);
                }
            }
        }
    }

    fn record(&self, event: String) {
        if let Ok(mut ev) = self.events.lock() {
            ev.push(event);
        }
    }
}

/// The last chunk of a key expression (a host name in `…/@host/<name>`).
fn last_chunk(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or(key)
}

struct Inner {
    session: Session,
    graph: String,
    name: String,
    /// Every host that runs a component, this one included, sorted (the first is the leader).
    hosts: Vec<String>,
    options: HostOptions,
    shared: Arc<Shared>,
    outs: Mutex<Vec<Arc<TopicOut>>>,
    links: Mutex<Vec<Arc<Mutex<LinkStats>>>>,
    tokens: Mutex<Vec<LivelinessToken>>,
    _watchers: Vec<Subscriber<()>>,
    _queryables: Vec<Queryable<()>>,
}

/// A host's zenoh side; cheap to clone (the runtime holds one, `myoflow run` another for the summary).
#[derive(Clone)]
pub struct ZenohHost {
    inner: Arc<Inner>,
}

fn open_err(host: &str, e: impl std::fmt::Display) -> NetworkError {
    NetworkError::Open {
        host: host.into(),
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
        let decl = graph
            .host(host)
            .ok_or_else(|| open_err(host, "the graph declares no such host"))?;
        let config = host_config(decl).map_err(|e| open_err(host, e))?;
        let session = zenoh::open(config).wait().map_err(|e| open_err(host, e))?;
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
        let peers = hosts
            .iter()
            .filter(|h| *h != host)
            .map(|h| {
                let peer = Peer {
                    present: Arc::new(AtomicBool::new(false)),
                    done: false,
                    lost: 0,
                };
                (h.clone(), peer)
            })
            .collect();
        let shared = Arc::new(Shared {
            peers: Mutex::new(peers),
            agreed: Mutex::new(None),
            origin: OnceLock::new(),
            events: Mutex::new(Vec::new()),
            topics: Mutex::new(Vec::new()),
        });
        let g = &graph.name;
        let declare_err = |key: &str, e: zenoh::Error| NetworkError::Declare {
            key: key.into(),
            message: e.to_string(),
        };
        let mut watchers = Vec::new();
        let key = format!("myoflow/{g}/@host/*");
        let s = shared.clone();
        watchers.push(
            session
                .liveliness()
                .declare_subscriber(&key)
                .history(true)
                .callback(move |sample| {
                    s.on_host_token(last_chunk(sample.key_expr().as_str()), sample.kind())
                })
                .wait()
                .map_err(|e| declare_err(&key, e))?,
        );
        let key = format!("myoflow/{g}/@done/*");
        let s = shared.clone();
        watchers.push(
            session
                .liveliness()
                .declare_subscriber(&key)
                .history(true)
                .callback(move |sample| {
                    if sample.kind() == SampleKind::Put {
                        if let Ok(mut peers) = s.peers.lock() {
                            if let Some(p) = peers.get_mut(last_chunk(sample.key_expr().as_str())) {
                                p.done = true;
                            }
                        }
                    }
                })
                .wait()
                .map_err(|e| declare_err(&key, e))?,
        );
        let mut queryables = Vec::new();
        let key = format!("myoflow/{g}/@start");
        let (s, k) = (shared.clone(), key.clone());
        queryables.push(
            session
                .declare_queryable(&key)
                .callback(move |query| {
                    let agreed = s.agreed.lock().ok().and_then(|a| *a);
                    if let Some(a) = agreed {
                        let _ = query.reply(k.clone(), a.to_bytes().to_vec()).wait();
                    }
                })
                .wait()
                .map_err(|e| declare_err(&key, e))?,
        );
        let key = format!("myoflow/{g}/@topics/{host}");
        let (s, k, h, gn) = (shared.clone(), key.clone(), host.to_string(), g.clone());
        queryables.push(
            session
                .declare_queryable(&key)
                .callback(move |query| {
                    let list = s.topics.lock().map(|t| t.clone()).unwrap_or_default();
                    let json = super::tools::topics_json(&gn, &h, &list);
                    let _ = query.reply(k.clone(), json).wait();
                })
                .wait()
                .map_err(|e| declare_err(&key, e))?,
        );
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
    fn missing(&self) -> Vec<String> {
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

    fn declare_token(&self, kind: &str) -> Result<(), NetworkError> {
        let key = format!("myoflow/{}/@{kind}/{}", self.inner.graph, self.inner.name);
        let token = self
            .inner
            .session
            .liveliness()
            .declare_token(&key)
            .wait()
            .map_err(|e| NetworkError::Declare {
                key: key.clone(),
                message: e.to_string(),
            })?;
        if let Ok(mut t) = self.inner.tokens.lock() {
            t.push(token);
        }
        Ok(())
    }

    /// Whether another process runs this host (its token stays live for longer than a lease, the
    /// time a killed predecessor's token may linger).
    fn already_running(&self) -> bool {
        let key = format!("myoflow/{}/@host/{}", self.inner.graph, self.inner.name);
        let until = Instant::now() + Duration::from_millis(1500);
        loop {
            let Ok(replies) = self
                .inner
                .session
                .liveliness()
                .get(&key)
                .timeout(QUERY_TIMEOUT)
                .wait()
            else {
                return false;
            };
            let found = replies.recv().is_ok_and(|r| r.result().is_ok());
            if !found || Instant::now() > until {
                return found;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// The start some host already knows, if any.
    fn query_start(&self) -> Option<Agreement> {
        let key = format!("myoflow/{}/@start", self.inner.graph);
        let replies = self
            .inner
            .session
            .get(&key)
            .timeout(QUERY_TIMEOUT)
            .wait()
            .ok()?;
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                if let Some(a) = Agreement::from_bytes(&sample.payload().to_bytes()) {
                    return Some(a);
                }
            }
        }
        None
    }

    fn linked_unmatched(&self) -> Vec<String> {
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
        let (inbound, stats) =
            declare_inbound(&self.inner.session, topic, link, producer_host, present)?;
        if let Ok(mut l) = self.inner.links.lock() {
            l.push(stats);
        }
        Ok(Box::new(inbound))
    }

    fn start(&mut self, clock: ClockMode, abort: &AtomicBool) -> Result<Start, NetworkError> {
        let sim = clock == ClockMode::Sim;
        let inner = &self.inner;
        if self.already_running() {
            return Err(open_err(
                &inner.name,
                "another process already runs this host of the graph",
            ));
        }
        let outs: Vec<Arc<TopicOut>> = inner.outs.lock().map(|o| o.clone()).unwrap_or_default();
        for out in &outs {
            out.declare(&inner.session, sim, inner.options.express)?;
        }
        self.declare_token("host")?;
        let began = Instant::now();
        let deadline = began + inner.options.start_timeout;
        let timeout = |missing: Vec<String>| NetworkError::StartTimeout {
            waited_s: began.elapsed().as_secs_f64(),
            missing: missing
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", "),
        };
        let leader = inner.hosts.first() == Some(&inner.name);
        let (agreement, late) = loop {
            if abort.load(Ordering::Relaxed) {
                return Err(NetworkError::Aborted);
            }
            if let Some(a) = self.query_start() {
                break (a, a.start_unix_ns < unix_now_ns());
            }
            if leader && self.missing().is_empty() {
                let a = Agreement {
                    start_unix_ns: unix_now_ns() + START_MARGIN.as_nanos() as u64,
                    sim,
                };
                break (a, false);
            }
            if Instant::now() > deadline {
                return Err(timeout(self.missing()));
            }
            std::thread::sleep(POLL);
        };
        if agreement.sim != sim {
            return Err(open_err(
                &inner.name,
                format!(
                    "the other hosts run with `--clock {}` and this one with `--clock {}`; give every host the same clock",
                    if agreement.sim { "sim" } else { "wall" },
                    if sim { "sim" } else { "wall" }
                ),
            ));
        }
        if let Ok(mut a) = inner.shared.agreed.lock() {
            *a = Some(agreement);
        }
        // Before the first sample: every host here and every cross-host link connected. A host
        // joining late waits only briefly (the hosts missing now may never come back).
        let ready_by = if late {
            Instant::now() + Duration::from_secs(1)
        } else {
            deadline
        };
        while !(self.missing().is_empty() && self.linked_unmatched().is_empty()) {
            if abort.load(Ordering::Relaxed) {
                return Err(NetworkError::Aborted);
            }
            if Instant::now() > ready_by {
                if late {
                    break;
                }
                let mut m = self.missing();
                m.extend(
                    self.linked_unmatched()
                        .into_iter()
                        .map(|k| format!("subscriber of {k}")),
                );
                return Err(timeout(m));
            }
            std::thread::sleep(POLL);
        }
        let now_unix = unix_now_ns();
        let now = Instant::now();
        let origin = if agreement.start_unix_ns >= now_unix {
            now + Duration::from_nanos(agreement.start_unix_ns - now_unix)
        } else {
            now.checked_sub(Duration::from_nanos(now_unix - agreement.start_unix_ns))
                .unwrap_or(now)
        };
        let _ = inner.shared.origin.set(origin);
        let join_at = if late && !sim {
            let t = Time(now_unix.saturating_sub(agreement.start_unix_ns));
            tracing::warn!(
                "host `{}` joins a run under way at graph time {t}",
                inner.name
            );
            t
        } else {
            Time::ZERO
        };
        Ok(Start { origin, join_at })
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
