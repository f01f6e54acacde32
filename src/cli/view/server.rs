//! The live view's WebSocket server: a thread running a small tokio runtime that accepts Foxglove
//! clients, and a dispatcher thread that takes the samples a [`Feed`] queues, encodes each once as
//! `{"values":[…]}` and hands a Message Data frame to every client subscribed to its channel.
//!
//! Everything a client controls is bounded: at most [`Limits::max_clients`] connections (more are
//! refused with HTTP 503, and beyond twice as many closed at once), messages of at most [`Limits::max_message_bytes`] (a larger one closes
//! the connection), one subscription per channel (so at most as many as there are channels), a
//! handshake within [`Limits::handshake_timeout`], and a queue of [`Limits::client_queue`] frames
//! per client: a client that reads slower than the graph publishes loses frames (counted) rather
//! than slowing anyone, and one that stops reading for [`Limits::write_timeout`] is disconnected.

use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError};
use futures_util::{SinkExt, StreamExt};
use myoflow_components::shared::recording::format::{encode_sample, SCHEMA_BOOL, SCHEMA_F64};
use myoflow_engine::port::ElemType;
use tokio::net::TcpStream;
use tokio::sync::{mpsc, watch};
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::{self, HeaderValue};
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;
use tokio_tungstenite::tungstenite::Message;

use super::feed::{Feed, Slot};
use super::protocol::{
    self, AdvertisedChannel, ClientMessage, ServerMessage, StatusLevel, SUBPROTOCOL,
};

/// What clients may cost the server.
#[derive(Clone, Debug)]
pub struct Limits {
    pub max_clients: usize,
    pub max_message_bytes: usize,
    pub client_queue: usize,
    pub handshake_timeout: Duration,
    pub write_timeout: Duration,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_clients: 16,
            max_message_bytes: 64 * 1024,
            client_queue: 4096,
            handshake_timeout: Duration::from_secs(5),
            write_timeout: Duration::from_secs(10),
        }
    }
}

/// The most subscriptions (or subscription ids) one client message may carry; one subscription
/// per channel is all a client can hold.
const MAX_ENTRIES_PER_MESSAGE: usize = 4096;

/// Called with a channel when its first subscriber arrives (`true`) or its last leaves (`false`).
pub type OnInterest = Box<dyn Fn(u32, bool) + Send + Sync>;

/// Who the server says it is.
pub struct Identity {
    pub name: String,
    pub metadata: BTreeMap<String, String>,
}

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("live view: cannot listen on {addr}: {source} (is another viewer running there? pick another address with --view ADDR)")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("live view: cannot start its threads: {0}")]
    Start(std::io::Error),
}

/// What the live view did, for the line printed after a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ViewSummary {
    pub clients: u64,
    pub frames_sent: u64,
    /// Samples a producer could not queue: the server fell behind.
    pub dropped_at_source: u64,
    /// Frames a slow client did not take.
    pub dropped_for_clients: u64,
}

impl std::fmt::Display for ViewSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "live view: {} client(s), {} messages sent",
            self.clients, self.frames_sent
        )?;
        let dropped = self.dropped_at_source + self.dropped_for_clients;
        if dropped > 0 {
            write!(
                f,
                "; {dropped} dropped because a viewer fell behind ({} before the server, {} queued for slow clients); the run did not wait for it",
                self.dropped_at_source, self.dropped_for_clients
            )?;
        }
        Ok(())
    }
}

/// A connected client as the dispatcher sees it.
struct ClientEntry {
    frames: mpsc::Sender<Message>,
    /// Channel → the client's subscription id for it.
    by_channel: HashMap<u32, u32>,
}

/// What the server's threads share.
struct Shared {
    feed: Arc<Feed>,
    info_json: String,
    advertise_json: String,
    limits: Limits,
    on_interest: Option<OnInterest>,
    clients: Mutex<HashMap<u64, ClientEntry>>,
    next_client: AtomicU64,
    connected: AtomicUsize,
    served_clients: AtomicU64,
    frames_sent: AtomicU64,
    dropped_for_clients: AtomicU64,
}

/// A running live view; [`ViewServer::finish`] stops it.
pub struct ViewServer {
    addr: SocketAddr,
    shared: Arc<Shared>,
    stop: Arc<AtomicBool>,
    shutdown: watch::Sender<bool>,
    dispatcher: Option<JoinHandle<()>>,
    server: Option<JoinHandle<()>>,
}

/// The channels of `feed` as advertised: ids are the feed's channel numbers.
fn advertised(feed: &Feed) -> Vec<AdvertisedChannel> {
    feed.channels
        .iter()
        .zip(0u32..)
        .map(|(c, id)| {
            let (schema_name, schema) = match c.elem {
                ElemType::F64 => ("myoflow.f64", SCHEMA_F64),
                ElemType::Bool => ("myoflow.bool", SCHEMA_BOOL),
            };
            AdvertisedChannel {
                id,
                topic: c.topic.clone(),
                encoding: "json",
                schema_name,
                schema,
                schema_encoding: "jsonschema",
            }
        })
        .collect()
}

impl ViewServer {
    /// Listens on `addr` (the socket is bound before this returns, so a busy port is an error
    /// here) and serves `feed`'s channels from `queued`.
    pub fn start(
        addr: SocketAddr,
        identity: &Identity,
        feed: Arc<Feed>,
        queued: Receiver<Slot>,
        on_interest: Option<OnInterest>,
        limits: Limits,
    ) -> Result<ViewServer, ViewError> {
        let listener =
            std::net::TcpListener::bind(addr).map_err(|source| ViewError::Bind { addr, source })?;
        let bound = listener
            .local_addr()
            .and_then(|a| listener.set_nonblocking(true).map(|()| a))
            .map_err(|source| ViewError::Bind { addr, source })?;
        let session_id = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos())
            .to_string();
        let info_json = ServerMessage::ServerInfo {
            name: &identity.name,
            capabilities: [],
            metadata: &identity.metadata,
            session_id: &session_id,
        }
        .to_json();
        let channels = advertised(&feed);
        let advertise_json = ServerMessage::Advertise {
            channels: &channels,
        }
        .to_json();
        let shared = Arc::new(Shared {
            feed,
            info_json,
            advertise_json,
            limits,
            on_interest,
            clients: Mutex::default(),
            next_client: AtomicU64::new(0),
            connected: AtomicUsize::new(0),
            served_clients: AtomicU64::new(0),
            frames_sent: AtomicU64::new(0),
            dropped_for_clients: AtomicU64::new(0),
        });
        let stop = Arc::new(AtomicBool::new(false));
        let (shutdown, shutdown_rx) = watch::channel(false);
        let dispatcher = {
            let (shared, stop) = (shared.clone(), stop.clone());
            std::thread::Builder::new()
                .name("myoflow-view-dispatch".into())
                .spawn(move || {
                    yield_to_the_graph();
                    dispatch(&shared, &queued, &stop)
                })
                .map_err(ViewError::Start)?
        };
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .enable_time()
            .build()
            .map_err(ViewError::Start)?;
        let server = {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("myoflow-view".into())
                .spawn(move || {
                    yield_to_the_graph();
                    runtime.block_on(accept_loop(listener, shared, shutdown_rx))
                })
                .map_err(ViewError::Start)?
        };
        Ok(ViewServer {
            addr: bound,
            shared,
            stop,
            shutdown,
            dispatcher: Some(dispatcher),
            server: Some(server),
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Sends what is still queued, closes every connection and stops the threads.
    pub fn finish(mut self) -> ViewSummary {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(d) = self.dispatcher.take() {
            let _ = d.join();
        }
        // Dropping the clients' frame queues makes each connection close once it has sent them.
        if let Ok(mut clients) = self.shared.clients.lock() {
            clients.clear();
        }
        let _ = self.shutdown.send(true);
        if let Some(s) = self.server.take() {
            let _ = s.join();
        }
        ViewSummary {
            clients: self.shared.served_clients.load(Ordering::Relaxed),
            frames_sent: self.shared.frames_sent.load(Ordering::Relaxed),
            dropped_at_source: self.shared.feed.dropped(),
            dropped_for_clients: self.shared.dropped_for_clients.load(Ordering::Relaxed),
        }
    }
}

/// Lowers the calling thread's priority (nice 10), so that on a busy machine the graph's scheduler
/// threads get the CPU before the viewer's: a viewer then loses samples rather than delays ticks.
fn yield_to_the_graph() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority on this thread's own id (Linux threads have their own nice value); it
    // only fails (harmlessly) where lowering priority is refused, which it never is.
    unsafe {
        let tid = libc::gettid();
        libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, 10);
    }
}

/// The dispatcher: until stopped and drained, each queued sample to its subscribers.
fn dispatch(shared: &Shared, queued: &Receiver<Slot>, stop: &AtomicBool) {
    let mut text = String::with_capacity(256);
    loop {
        let slot = match queued.recv_timeout(Duration::from_millis(50)) {
            Ok(slot) => slot,
            Err(RecvTimeoutError::Timeout) if stop.load(Ordering::SeqCst) => return,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => return,
        };
        let (channel, stamp) = (slot.channel, slot.stamp_ns);
        encode_sample(
            &mut text,
            shared.feed.channels[channel as usize].elem,
            &slot.values,
        );
        shared.feed.give_back(slot);
        let Ok(clients) = shared.clients.lock() else {
            return;
        };
        for client in clients.values() {
            let Some(&subscription) = client.by_channel.get(&channel) else {
                continue;
            };
            let mut frame = Vec::new();
            protocol::message_data(&mut frame, subscription, stamp, text.as_bytes());
            match client.frames.try_send(Message::Binary(frame.into())) {
                Ok(()) => {
                    shared.frames_sent.fetch_add(1, Ordering::Relaxed);
                }
                Err(mpsc::error::TrySendError::Full(_)) => {
                    shared.dropped_for_clients.fetch_add(1, Ordering::Relaxed);
                }
                Err(mpsc::error::TrySendError::Closed(_)) => {}
            }
        }
    }
}

async fn accept_loop(
    listener: std::net::TcpListener,
    shared: Arc<Shared>,
    mut shutdown: watch::Receiver<bool>,
) {
    let listener = match tokio::net::TcpListener::from_std(listener) {
        Ok(l) => l,
        Err(e) => {
            tracing::error!("live view: cannot listen: {e}");
            return;
        }
    };
    let mut connections = tokio::task::JoinSet::new();
    loop {
        tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _peer)) => {
                    connections.spawn(serve_client(stream, shared.clone()));
                }
                Err(e) => tracing::warn!("live view: accept failed: {e}"),
            },
            _ = shutdown.changed() => break,
        }
    }
    // Connections end once their queues are sent; a client that does not read is not waited for.
    let _ = tokio::time::timeout(Duration::from_secs(2), async {
        while connections.join_next().await.is_some() {}
    })
    .await;
}

/// A connection slot, given back when the connection ends.
struct Reservation<'a>(&'a AtomicUsize);

impl Drop for Reservation<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

fn refusal(status: u16, why: &str) -> ErrorResponse {
    let mut r = http::Response::new(Some(why.to_string()));
    *r.status_mut() = http::StatusCode::from_u16(status).unwrap_or(http::StatusCode::BAD_REQUEST);
    r
}

/// Whether the handshake request offers the Foxglove subprotocol.
fn offers_foxglove(req: &Request) -> bool {
    req.headers()
        .get_all(http::header::SEC_WEBSOCKET_PROTOCOL)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == SUBPROTOCOL)
}

async fn serve_client(stream: TcpStream, shared: Arc<Shared>) {
    let limits = shared.limits.clone();
    let before = shared.connected.fetch_add(1, Ordering::SeqCst);
    let _slot = Reservation(&shared.connected);
    if before >= 2 * limits.max_clients {
        return; // a flood of connections: closed without a word
    }
    let admitted = before < limits.max_clients;
    let max_clients = limits.max_clients;
    let check = move |req: &Request, mut resp: Response| {
        if !admitted {
            return Err(refusal(
                503,
                &format!("the live view serves at most {max_clients} clients at once"),
            ));
        }
        if !offers_foxglove(req) {
            return Err(refusal(
                400,
                &format!("a Foxglove WebSocket server: offer the subprotocol {SUBPROTOCOL}"),
            ));
        }
        resp.headers_mut().insert(
            http::header::SEC_WEBSOCKET_PROTOCOL,
            HeaderValue::from_static(SUBPROTOCOL),
        );
        Ok(resp)
    };
    let config = WebSocketConfig::default()
        .max_message_size(Some(limits.max_message_bytes))
        .max_frame_size(Some(limits.max_message_bytes));
    let handshake = tokio_tungstenite::accept_hdr_async_with_config(stream, check, Some(config));
    let Ok(Ok(ws)) = tokio::time::timeout(limits.handshake_timeout, handshake).await else {
        return;
    };
    shared.served_clients.fetch_add(1, Ordering::Relaxed);
    let (mut sink, mut source) = ws.split();
    let (frames, mut queue) = mpsc::channel(limits.client_queue);
    let id = shared.next_client.fetch_add(1, Ordering::Relaxed);
    if let Ok(mut clients) = shared.clients.lock() {
        clients.insert(
            id,
            ClientEntry {
                frames,
                by_channel: HashMap::new(),
            },
        );
    }
    let wait = limits.write_timeout;
    let mut open = put(&mut sink, Message::text(shared.info_json.clone()), wait).await
        && put(
            &mut sink,
            Message::text(shared.advertise_json.clone()),
            wait,
        )
        .await;
    while open {
        tokio::select! {
            incoming = source.next() => match incoming {
                Some(Ok(Message::Text(text))) => {
                    let replies = shared.handle(id, text.as_str());
                    if !replies.is_empty() {
                        // What was queued before this message goes first: after an answer, no
                        // frame of a subscription the message ended follows.
                        while let Ok(m) = queue.try_recv() {
                            open &= put(&mut sink, m, wait).await;
                        }
                    }
                    for status in replies {
                        open &= put(&mut sink, Message::text(status.to_json()), wait).await;
                    }
                }
                Some(Ok(Message::Binary(_))) => {
                    let status = ServerMessage::Status {
                        level: StatusLevel::Error,
                        message: "this server accepts no binary client messages (it declares no capabilities)".into(),
                    };
                    open &= put(&mut sink, Message::text(status.to_json()), wait).await;
                }
                Some(Ok(Message::Close(_)) | Err(_)) | None => open = false,
                Some(Ok(_)) => {} // ping, pong: tungstenite answers pings itself
            },
            frame = queue.recv() => match frame {
                Some(m) => open &= put(&mut sink, m, wait).await,
                None => {
                    put(&mut sink, Message::Close(None), wait).await;
                    open = false;
                }
            },
        }
    }
    shared.remove(id);
}

/// Sends `m`, waiting at most `limit` for the client to take it; whether it was sent.
async fn put<S>(sink: &mut S, m: Message, limit: Duration) -> bool
where
    S: futures_util::Sink<Message> + Unpin,
{
    matches!(tokio::time::timeout(limit, sink.send(m)).await, Ok(Ok(())))
}

impl Shared {
    /// Acts on one text message of client `id`; the status messages to answer it with.
    fn handle(&self, id: u64, text: &str) -> Vec<ServerMessage<'static>> {
        let error = |message: String| ServerMessage::Status {
            level: StatusLevel::Error,
            message,
        };
        let channels = self.feed.channels.len();
        let message = match protocol::parse_client_message(text, MAX_ENTRIES_PER_MESSAGE) {
            Ok(m) => m,
            Err(e) => return vec![error(e)],
        };
        let Ok(mut clients) = self.clients.lock() else {
            return Vec::new();
        };
        let Some(client) = clients.get_mut(&id) else {
            return Vec::new();
        };
        let mut replies = Vec::new();
        match message {
            ClientMessage::Subscribe(subs) => {
                for s in subs {
                    if s.channel_id as usize >= channels {
                        replies.push(error(format!(
                            "no channel {} (channels are 0 … {})",
                            s.channel_id,
                            channels.saturating_sub(1)
                        )));
                    } else if let Some(sub) = client.by_channel.get(&s.channel_id) {
                        replies.push(error(format!(
                            "channel {} is already subscribed to, as subscription {sub}",
                            s.channel_id
                        )));
                    } else if client.by_channel.values().any(|&sub| sub == s.id) {
                        replies.push(error(format!("subscription id {} is in use", s.id)));
                    } else {
                        client.by_channel.insert(s.channel_id, s.id);
                        self.interest(s.channel_id, true);
                    }
                }
            }
            ClientMessage::Unsubscribe(ids) => {
                for sub in ids {
                    let channel = client
                        .by_channel
                        .iter()
                        .find(|(_, &s)| s == sub)
                        .map(|(&c, _)| c);
                    match channel {
                        Some(c) => {
                            client.by_channel.remove(&c);
                            self.interest(c, false);
                        }
                        None => replies.push(error(format!("no subscription {sub}"))),
                    }
                }
            }
            ClientMessage::Unsupported(op) => replies.push(error(format!(
                "`{op}` is not supported: this server only streams (subscribe, unsubscribe)"
            ))),
        }
        replies
    }

    /// One more or one fewer subscription of `channel`.
    fn interest(&self, channel: u32, more: bool) {
        if self.feed.watch(channel, more) {
            if let Some(on) = &self.on_interest {
                on(channel, more);
            }
        }
    }

    /// Forgets client `id` and its subscriptions.
    fn remove(&self, id: u64) {
        let entry = self.clients.lock().ok().and_then(|mut c| c.remove(&id));
        for channel in entry.map(|e| e.by_channel).unwrap_or_default().into_keys() {
            self.interest(channel, false);
        }
    }
}
