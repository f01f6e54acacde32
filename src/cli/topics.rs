//! `myoflow topics`: lists the topics the running hosts of split graphs publish.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Args;
use myoflow_engine::runtime::text_table;
use myoflow_engine::transport::zenoh::{tools, Endpoints};
use myoflow_engine::Span;

/// How a tool joins the zenoh network of running hosts.
#[derive(Debug, Args)]
pub struct NetArgs {
    /// A zenoh endpoint to connect to: a host's `listen` endpoint or a zenoh router, e.g.
    /// `tcp/127.0.0.1:7447`. Repeatable. Without any, zenoh scouts the LAN by multicast.
    #[arg(long = "connect", short = 'e', value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// A zenoh endpoint to listen on. Repeatable.
    #[arg(long = "listen", short = 'l', value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// A zenoh configuration file (JSON5), e.g. for TLS.
    #[arg(long = "zenoh-config", value_name = "FILE")]
    pub config: Option<PathBuf>,
}

impl NetArgs {
    pub fn endpoints(&self) -> Endpoints {
        Endpoints {
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            config: self.config.clone(),
        }
    }
}

#[derive(Debug, Args)]
pub struct TopicsArgs {
    #[command(flatten)]
    pub net: NetArgs,
    /// Only this graph's topics.
    #[arg(long = "graph-name", value_name = "NAME")]
    pub graph: Option<String>,
    /// How long to wait for the hosts' answers.
    #[arg(long, default_value = "2 s", value_name = "SPAN")]
    pub wait: Span,
}

pub fn topics(args: TopicsArgs, as_json: bool) -> anyhow::Result<()> {
    let session = tools::open(&args.net.endpoints())?;
    // Let the session reach its peers (the first one, then those it learns of from it) before
    // asking them: wait until the number of peers has not grown for a while.
    let deadline = Instant::now() + args.wait.as_std();
    let (mut peers, mut since) = (0, Instant::now());
    while Instant::now() < deadline {
        let now = tools::peers(&session);
        if now != peers {
            (peers, since) = (now, Instant::now());
        } else if peers > 0 && since.elapsed() > Duration::from_millis(300) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let left = deadline.saturating_duration_since(Instant::now());
    let list = tools::topics(
        &session,
        args.graph.as_deref(),
        left.max(Duration::from_millis(500)),
    )?;
    if list.is_empty() {
        anyhow::bail!("no myoflow topics found: is a graph running with `myoflow run GRAPH --host NAME`, and reachable through --connect?");
    }
    if as_json {
        super::json::print(&serde_json::to_value(&list)?);
        return Ok(());
    }
    let rows = list.iter().map(|t| {
        let unit = if t.unit.is_empty() {
            String::new()
        } else {
            format!(" ({})", t.unit)
        };
        vec![
            t.key.clone(),
            t.ty.clone(),
            t.host.clone(),
            format!("{}{unit}", t.channels.join(", ")),
            format!("{} Hz", t.rate_hz),
        ]
    });
    let header = ["key", "type", "host", "channels", "rate"];
    print!("{}", text_table(&header, rows, 4));
    Ok(())
}
