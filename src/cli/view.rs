//! The live view: a graph's output ports served to Foxglove over its WebSocket protocol while the
//! graph runs — `myoflow run GRAPH --view [ADDR]` for the ports of the components this process runs,
//! `myoflow view GRAPH` for a split graph's topics received over zenoh. One channel per port, topic
//! `/<component>/<port>`, JSON messages `{"values":[…]}` with the recordings' JSON Schemas, log time
//! = the sample's graph time: a Foxglove layout made on a recording works live, and back.
//! [`feed`] carries samples off the hot path, [`server`] serves them, [`protocol`] is the wire.

mod feed;
mod protocol;
mod server;

use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Args;
use myoflow_engine::transport::zenoh::tools;
use myoflow_engine::transport::zenoh::wire::Kind;
use myoflow_engine::transport::Topic;
use myoflow_engine::{ClockMode, Graph, Runtime, Span};

use self::feed::{ChannelInfo, Feed};
pub use self::server::ViewServer;
use self::server::{Identity, Limits};
use super::topics::NetArgs;

/// Where the live view listens unless told otherwise (Foxglove's default WebSocket address).
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The graph file of the split graph running on the hosts: its components' outputs are the
    /// channels offered (a channel's samples are received only while a client subscribes to it).
    pub graph: PathBuf,
    /// The address to serve Foxglove on; open `ws://ADDR` in Foxglove ("Open connection" →
    /// "Foxglove WebSocket"). Anything but a loopback address exposes the graph's data.
    #[arg(long, default_value = DEFAULT_ADDR, value_name = "ADDR")]
    pub addr: SocketAddr,
    /// Offer only this host's components (`[hosts.NAME]`).
    #[arg(long, value_name = "NAME")]
    pub host: Option<String>,
    #[command(flatten)]
    pub net: NetArgs,
    /// Load the plugins the graph names, to learn their components' ports (native code that runs
    /// when loaded).
    #[arg(long)]
    pub plugins: bool,
    /// Stop after this long, e.g. "60 s" (default: until interrupted).
    #[arg(long, value_name = "SPAN")]
    pub duration: Option<Span>,
}

/// One served port: its component, port and channel description.
struct Port {
    component: String,
    port: String,
    channel: ChannelInfo,
}

/// The output ports of `graph`'s components that `keep` selects, in graph order.
fn ports_of(
    graph: &Graph,
    keep: impl Fn(&myoflow_engine::graph::ComponentDecl) -> bool,
) -> Vec<Port> {
    graph
        .components
        .iter()
        .filter(|c| keep(c))
        .flat_map(|c| {
            c.ports().outputs.iter().map(move |o| Port {
                component: c.id.clone(),
                port: o.name.clone(),
                channel: ChannelInfo {
                    topic: format!("/{}/{}", c.id, o.name),
                    elem: o.ty.elem,
                    width: o.ty.width,
                },
            })
        })
        .collect()
}

fn identity(graph: &Graph, source: &str, host: Option<&str>, clock: Option<ClockMode>) -> Identity {
    let mut metadata = BTreeMap::new();
    metadata.insert("graph".to_string(), graph.name.clone());
    metadata.insert("source".to_string(), source.to_string());
    metadata.insert("host".to_string(), host.unwrap_or("").to_string());
    if let Some(clock) = clock {
        metadata.insert("clock".to_string(), format!("{clock:?}").to_lowercase());
    }
    Identity {
        name: format!("myoflow {}", graph.name),
        metadata,
    }
}

/// `run --view ADDR`: attaches a tap to every output port of the components `runtime` runs and
/// serves them on `addr` while it runs; [`ViewServer::finish`] after the run.
pub fn serve_run(
    addr: SocketAddr,
    graph: &Graph,
    runtime: &mut Runtime,
    host: Option<&str>,
    clock: ClockMode,
) -> anyhow::Result<ViewServer> {
    let running: Vec<String> = runtime.components().into_iter().map(|(id, _)| id).collect();
    let ports = ports_of(graph, |c| running.contains(&c.id));
    let (feed, queued) = Feed::new(ports.iter().map(|p| p.channel.clone()).collect());
    for (p, channel) in ports.iter().zip(0u32..) {
        runtime.attach(&format!("{}.{}", p.component, p.port), feed.tap(channel))?;
    }
    let id = identity(graph, "run", host, Some(clock));
    let server = ViewServer::start(addr, &id, feed, queued, None, Limits::default())?;
    announce(&server, ports.len());
    if clock == ClockMode::Sim {
        eprintln!("live view: a simulated run goes as fast as it can and the view drops what it cannot carry; use --clock wall to watch it in real time");
    }
    Ok(server)
}

fn announce(server: &ViewServer, channels: usize) {
    eprintln!(
        "live view: ws://{} ({channels} channels; in Foxglove: Open connection → Foxglove WebSocket)",
        server.addr()
    );
}

/// A change of interest in a channel, from the server to the thread that owns the zenoh session.
type Interest = (u32, bool);

/// `myoflow view GRAPH`: serves the topics of a split graph's running hosts.
pub fn view(args: ViewArgs) -> anyhow::Result<()> {
    // The graph is read for its ports only: none of its components is built, so none writes a
    // file, wherever its params point (`myoflow view` may run from any directory).
    myoflow_engine::component::outputs::allow_outputs_anywhere(true);
    let mut registry = super::registry();
    let (graph, _plugins) = super::load_graph(&args.graph, &mut registry, args.plugins, &[])?;
    if let Some(host) = &args.host {
        if graph.host(host).is_none() {
            anyhow::bail!("{}: the graph has no host `{host}`", args.graph.display());
        }
    }
    let ports = ports_of(&graph, |c| {
        args.host.is_none() || c.host.as_deref() == args.host.as_deref()
    });
    if ports.is_empty() {
        anyhow::bail!("{}: no output ports to serve", args.graph.display());
    }
    let mut keys = Vec::with_capacity(ports.len());
    for p in &ports {
        keys.push(Topic::key_of(&graph.name, &p.component, &p.port)?);
    }
    let session = tools::open(&args.net.endpoints())?;
    let (feed, queued) = Feed::new(ports.iter().map(|p| p.channel.clone()).collect());
    let (interest_tx, interest_rx) = crossbeam_channel::unbounded::<Interest>();
    let on_interest: server::OnInterest = Box::new(move |channel, more| {
        let _ = interest_tx.send((channel, more));
    });
    let id = identity(&graph, "zenoh", args.host.as_deref(), None);
    let server = ViewServer::start(
        args.addr,
        &id,
        feed.clone(),
        queued,
        Some(on_interest),
        Limits::default(),
    )?;
    announce(&server, ports.len());
    let until = args.duration.map(|d| Instant::now() + d.as_std());
    let interrupted = interrupted()?;
    let mut subscribers = HashMap::new();
    loop {
        let left = until.map_or(Duration::from_secs(3600), |u| {
            u.saturating_duration_since(Instant::now())
        });
        if left.is_zero() || interrupted.load(std::sync::atomic::Ordering::Relaxed) {
            break;
        }
        let (channel, more) = match interest_rx.recv_timeout(left.min(Duration::from_millis(200))) {
            Ok(change) => change,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => continue,
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => break,
        };
        if !more {
            subscribers.remove(&channel);
            continue;
        }
        let k = channel as usize;
        let (feed, width, elem) = (feed.clone(), ports[k].channel.width, ports[k].channel.elem);
        let subscriber = tools::subscribe(&session, &keys[k], move |key, frame| {
            match frame {
            Ok(f) if f.kind == Kind::Sample && f.width() == width && f.elem == elem => {
                feed.offer(channel, f.stamp.as_nanos(), |out| out.extend(f.values()));
            }
            Ok(f) if f.kind == Kind::Sample => tracing::warn!(
                "live view: ignored a sample on {key}: {} {}, where the graph declares {elem}[{width}]",
                f.elem,
                f.width()
            ),
            Ok(_) => {} // watermarks, end of stream
            Err(e) => tracing::warn!("live view: rejected a payload on {key}: {e}"),
        }
        })?;
        subscribers.insert(channel, subscriber);
    }
    drop(subscribers);
    println!("{}", server.finish());
    Ok(())
}

/// Set once SIGINT or SIGTERM arrives, so that `myoflow view` closes its connections and prints
/// what it served.
fn interrupted() -> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    #[cfg(unix)]
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, flag.clone())?;
    }
    Ok(flag)
}
