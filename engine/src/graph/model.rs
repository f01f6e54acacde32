//! The validated graph: every kind known, every param typed, every link type-checked.

use std::sync::Arc;

use crate::graph::source::{Location, SourceFile};
use crate::plan::Resample;
use crate::port::Ports;
use crate::time::{Rate, Span};

#[derive(Debug)]
pub struct Graph {
    pub name: String,
    pub description: Option<String>,
    /// How long `run` runs when no `--duration` is given; `None` means until stopped.
    pub duration: Option<Span>,
    pub seed: u64,
    pub source: Arc<SourceFile>,
    /// In file order.
    pub components: Vec<ComponentDecl>,
    pub links: Vec<Link>,
    /// The processes of a split graph (`[hosts.NAME]`), in file order; empty for a one-process graph.
    pub hosts: Vec<HostDecl>,
}

/// One process of a split graph: where it joins the zenoh network.
#[derive(Clone, Debug)]
pub struct HostDecl {
    pub name: String,
    /// zenoh endpoints to listen on (`"tcp/0.0.0.0:7447"`, `"tls/…"`).
    pub listen: Vec<String>,
    /// zenoh endpoints to connect to: other hosts' `listen` endpoints or a zenoh router.
    pub connect: Vec<String>,
    /// A zenoh configuration file (JSON5), resolved against the graph file's folder.
    pub config: Option<std::path::PathBuf>,
    /// `None`: what the config file says, else peer.
    pub mode: Option<HostMode>,
    /// zenoh configuration settings as (path, JSON value), applied last.
    pub zenoh: Vec<(String, String)>,
    pub at: Location,
}

/// How a host joins the zenoh network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HostMode {
    /// A zenoh peer inside the `myoflow` process: nothing else to install or run.
    #[default]
    Peer,
    /// A zenoh client of a router (`zenohd`) named in `connect`.
    Client,
}

#[derive(Clone, Debug)]
pub struct ComponentDecl {
    pub id: String,
    pub kind: String,
    pub rate: Rate,
    pub params: toml::Table,
    pub ports: Ports,
    /// The scheduler thread group, `None` for the main scheduler thread.
    pub group: Option<String>,
    /// The host (process) this component runs in, when the graph is split.
    pub host: Option<String>,
    /// The graph's own note on this component (`doc = "…"`).
    pub doc: Option<String>,
    pub at: Location,
}

/// One output port → one input port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PortRef {
    pub component: usize,
    pub port: usize,
}

#[derive(Clone, Debug)]
pub struct Link {
    pub from: PortRef,
    pub to: PortRef,
    /// The policy named in the graph, if any (the plan picks a default otherwise).
    pub resample: Option<Resample>,
    pub max_age: Option<Span>,
    pub feedback: bool,
    pub at: Location,
}

impl Graph {
    pub fn host(&self, name: &str) -> Option<&HostDecl> {
        self.hosts.iter().find(|h| h.name == name)
    }
    pub fn component(&self, id: &str) -> Option<usize> {
        self.components.iter().position(|c| c.id == id)
    }
    /// `component.port` of a link's producer side.
    pub fn output_name(&self, r: PortRef) -> String {
        let c = &self.components[r.component];
        format!("{}.{}", c.id, c.ports.outputs[r.port].name)
    }
    /// `component.port` of a link's consumer side.
    pub fn input_name(&self, r: PortRef) -> String {
        let c = &self.components[r.component];
        format!("{}.{}", c.id, c.ports.inputs[r.port].name)
    }
}
