//! A host's `[hosts.NAME]` table as zenoh reads it, checked with every problem located in the file.
//!
//! ```toml
//! [hosts.robot]
//! listen = ["tcp/0.0.0.0:7447"]            # zenoh endpoints to listen on
//! connect = ["tcp/192.168.1.10:7447"]      # other hosts' `listen` endpoints, or a zenoh router
//! config = "zenoh/robot.json5"             # a zenoh configuration file, relative to the graph file
//! mode = "peer"                            # or "client" (of a router named in `connect`)
//! zenoh = { "transport/link/tls/root_ca_certificate" = "certs/ca.pem" }   # any zenoh setting
//! identity = "robot-pc.lab"                # the common name of the certificate it presents (mTLS)
//! readers = ["operator-pc.lab"]            # certificates that may read its topics (`myoflow echo`)
//! ```
//!
//! A graph whose hosts name their `identity` is *authenticated*: every host must name one, link over
//! mutual TLS only, and gets a zenoh access-control list built from the graph ([`super::access`]).
//!
//! A graph with hosts also puts its name, its component ids and their port names into zenoh keys
//! (`myoflow/<graph>/<component>/<port>`), so [`check_hosts`] checks those too.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;

use crate::graph::{Graph, GraphError, GraphErrors, HostDecl, KeyPath, SourceFile};
use crate::registry::parse_params;
use crate::transport::key_chunk_problem;

/// How a host joins the zenoh network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HostMode {
    /// A zenoh peer inside the `myoflow` process: nothing else to install or run.
    #[default]
    Peer,
    /// A zenoh client of a router (`zenohd`) named in `connect`.
    Client,
}

/// The table as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSettings {
    #[serde(default)]
    listen: Vec<String>,
    #[serde(default)]
    connect: Vec<String>,
    #[serde(default)]
    config: Option<PathBuf>,
    #[serde(default)]
    mode: Option<HostMode>,
    #[serde(default)]
    zenoh: toml::Table,
    #[serde(default)]
    identity: Option<String>,
    #[serde(default)]
    readers: Vec<String>,
}

/// One host's zenoh settings, checked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HostSettings {
    /// zenoh endpoints to listen on (`"tcp/0.0.0.0:7447"`, `"tls/…"`).
    pub listen: Vec<String>,
    /// zenoh endpoints to connect to: other hosts' `listen` endpoints or a zenoh router.
    pub connect: Vec<String>,
    /// A zenoh configuration file (JSON5), resolved against the graph file's folder.
    pub config: Option<PathBuf>,
    /// `None`: what the config file says, else peer.
    pub mode: Option<HostMode>,
    /// zenoh configuration settings as (path, JSON value), applied last.
    pub zenoh: Vec<(String, String)>,
    /// The common name of the certificate this host presents on its mutual-TLS links: who the
    /// other hosts' access control lets publish this host's keys.
    pub identity: Option<String>,
    /// Common names of certificates (operator PCs, `myoflow echo`) that may read this host's topics.
    pub readers: Vec<String>,
}

/// The longest certificate common name accepted (X.509's `ub-common-name` is 64 characters; some
/// CAs allow more).
pub const MAX_IDENTITY_LEN: usize = 256;

/// At most this many readers per host.
pub const MAX_READERS: usize = 64;

/// Why `name` cannot be a certificate common name in an access-control list, if it cannot.
fn identity_problem(name: &str) -> Option<String> {
    if name.is_empty() {
        Some("a certificate common name cannot be empty".into())
    } else if name.len() > MAX_IDENTITY_LEN {
        Some(format!(
            "a certificate common name is at most {MAX_IDENTITY_LEN} bytes"
        ))
    } else if name.chars().any(char::is_control) {
        Some("a certificate common name cannot contain control characters".into())
    } else {
        None
    }
}

impl HostSettings {
    /// Whether every link of this host is mutual TLS: its endpoints all `tls/` or `quic/`, and
    /// `transport/link/tls/enable_mtls = true` (or a `config` file, which is the user's to judge).
    pub fn mutual_tls(&self) -> bool {
        if self.config.is_some() {
            return true;
        }
        let endpoints: Vec<&String> = self.listen.iter().chain(&self.connect).collect();
        let all_tls = !endpoints.is_empty()
            && endpoints
                .iter()
                .all(|e| e.starts_with("tls/") || e.starts_with("quic/"));
        let mtls = self
            .zenoh
            .iter()
            .any(|(path, json)| path == "transport/link/tls/enable_mtls" && json == "true");
        all_tls && mtls
    }
}

/// `<protocol>/<address>`, e.g. `tcp/127.0.0.1:7447`: why `text` is not a zenoh endpoint, if it is not.
fn endpoint_problem(text: &str) -> Option<&'static str> {
    match text.split_once('/') {
        Some((proto, addr))
            if !proto.is_empty()
                && proto.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
                && !addr.is_empty() =>
        {
            None
        }
        _ => Some("a zenoh endpoint is `<protocol>/<address>`, e.g. `tcp/127.0.0.1:7447`"),
    }
}

/// zenoh settings that name files (TLS keys and certificates, password dictionaries, known keys).
const FILE_SETTING_SUFFIXES: [&str; 3] = ["_certificate", "_private_key", "_file"];

/// A relative path in a file setting is taken relative to the graph file, like `config`.
fn resolve_file_setting(path: &str, value: &mut toml::Value, dir: &Path) {
    let names_file = FILE_SETTING_SUFFIXES.iter().any(|s| path.ends_with(s));
    if let toml::Value::String(file) = value {
        if names_file && Path::new(file.as_str()).is_relative() {
            *file = dir.join(file.as_str()).to_string_lossy().into_owned();
        }
    }
}

impl HostSettings {
    /// The settings of `host`, or every problem with them, located in `source`.
    pub fn of(host: &HostDecl, source: &Arc<SourceFile>) -> Result<HostSettings, Vec<GraphError>> {
        let locate = |path: &[KeyPath<'_>]| {
            let mut steps = vec![KeyPath::Key("hosts"), KeyPath::Key(&host.name)];
            steps.extend_from_slice(path);
            source.locate(&steps, &host.at)
        };
        let bad = |path: &[KeyPath<'_>], message: String| GraphError::BadHost {
            at: locate(path),
            host: host.name.clone(),
            message,
        };
        let raw: RawSettings = parse_params(host.settings.clone()).map_err(|e| {
            let steps = KeyPath::parse_dotted(&e.path);
            vec![bad(&steps, e.message)]
        })?;
        let mut errors = Vec::new();
        for (key, list) in [("listen", &raw.listen), ("connect", &raw.connect)] {
            for (i, ep) in list.iter().enumerate() {
                if let Some(reason) = endpoint_problem(ep) {
                    let at = [KeyPath::Key(key), KeyPath::Index(i)];
                    errors.push(bad(&at, format!("endpoint `{ep}`: {reason}")));
                }
            }
        }
        if raw.mode == Some(HostMode::Client) && raw.connect.is_empty() && raw.config.is_none() {
            errors.push(bad(
                &[KeyPath::Key("mode")],
                "a client needs a zenoh router to `connect` to (or a `config` file naming one)"
                    .into(),
            ));
        }
        let mut zenoh = Vec::new();
        for (path, mut value) in raw.zenoh {
            resolve_file_setting(&path, &mut value, source.dir());
            match serde_json::to_string(&value) {
                Ok(json) => zenoh.push((path, json)),
                Err(e) => errors.push(bad(
                    &[KeyPath::Key("zenoh"), KeyPath::Key(&path)],
                    format!("zenoh setting `{path}`: {e}"),
                )),
            }
        }
        let named = raw.identity.iter().map(|n| (KeyPath::Key("identity"), n));
        let readers = raw
            .readers
            .iter()
            .enumerate()
            .map(|(i, n)| (KeyPath::Index(i), n));
        for (step, name) in named.chain(readers) {
            if let Some(reason) = identity_problem(name) {
                let at = match step {
                    KeyPath::Index(_) => vec![KeyPath::Key("readers"), step],
                    _ => vec![step],
                };
                errors.push(bad(&at, reason));
            }
        }
        if raw.readers.len() > MAX_READERS {
            errors.push(bad(
                &[KeyPath::Key("readers")],
                format!("at most {MAX_READERS} readers per host"),
            ));
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        Ok(HostSettings {
            listen: raw.listen,
            connect: raw.connect,
            config: raw.config.map(|c| source.dir().join(c)),
            mode: raw.mode,
            zenoh,
            identity: raw.identity,
            readers: raw.readers,
        })
    }
}

/// Checks a split graph for zenoh: every host's settings, and every name that becomes a chunk of a
/// zenoh key (the graph's name, component ids, output names). A graph without hosts passes.
pub fn check_hosts(graph: &Graph) -> Result<(), GraphErrors> {
    if graph.hosts.is_empty() {
        return Ok(());
    }
    let mut errors = Vec::new();
    for host in &graph.hosts {
        if let Some(reason) = key_chunk_problem(&host.name) {
            errors.push(GraphError::BadHost {
                at: host.at.clone(),
                host: host.name.clone(),
                message: format!("the name cannot be part of a zenoh key: {reason}"),
            });
        }
        if let Err(e) = HostSettings::of(host, &graph.source) {
            errors.extend(e);
        }
    }
    if errors.is_empty() {
        errors.extend(authentication_problems(graph));
    }
    let not_key_safe = |at: &crate::graph::Location, what: &str, name: &str| {
        key_chunk_problem(name).map(|reason| GraphError::NotKeySafe {
            at: at.clone(),
            transport: "zenoh",
            what: what.into(),
            name: name.into(),
            reason: reason.into(),
        })
    };
    let graph_at = graph
        .source
        .locate(&[KeyPath::Key("graph")], &graph.source.whole());
    errors.extend(not_key_safe(&graph_at, "graph name", &graph.name));
    for c in &graph.components {
        errors.extend(not_key_safe(&c.at, "component id", &c.id));
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(GraphErrors(errors))
    }
}

/// In a graph where any host names its `identity`, every host must, and link over mutual TLS only:
/// the access control that keeps others out keys on certificate names, which only mutual TLS gives
/// both ends of a link (zenoh's user/password authentication tells only the listening side who
/// connected, so it cannot be what the connecting side's access control trusts).
fn authentication_problems(graph: &Graph) -> Vec<GraphError> {
    let settings: Vec<(&HostDecl, HostSettings)> = graph
        .hosts
        .iter()
        .filter_map(|h| Some((h, HostSettings::of(h, &graph.source).ok()?)))
        .collect();
    let Some((named, _)) = settings.iter().find(|(_, s)| s.identity.is_some()) else {
        return Vec::new();
    };
    let mut errors = Vec::new();
    for (k, (host, s)) in settings.iter().enumerate() {
        let shared = settings[..k]
            .iter()
            .find(|(_, o)| o.identity.is_some() && o.identity == s.identity);
        let message = if let Some((other, _)) = shared {
            format!(
                "host `{}` has the same identity: the access control could not tell them apart; \
                 give each host its own certificate",
                other.name
            )
        } else if s.identity.is_none() {
            format!(
                "host `{}` names its `identity`, so this graph is authenticated and every host \
                 must name the common name of its certificate: add `identity = \"...\"`",
                named.name
            )
        } else if !s.mutual_tls() {
            "an authenticated host links over mutual TLS only: make every `listen` and `connect` \
             endpoint `tls/...` and set `\"transport/link/tls/enable_mtls\" = true` in its `zenoh` \
             settings (docs/zenoh.md, \"A lab set-up\")"
                .to_string()
        } else {
            continue;
        };
        errors.push(GraphError::BadHost {
            at: host.at.clone(),
            host: host.name.clone(),
            message,
        });
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_settings_are_relative_to_the_graph_file() {
        let dir = Path::new("/lab/graphs");
        let mut ca = toml::Value::String("certs/ca.pem".into());
        resolve_file_setting("transport/link/tls/root_ca_certificate", &mut ca, dir);
        assert_eq!(ca.as_str(), Some("/lab/graphs/certs/ca.pem"));
        let mut absolute = toml::Value::String("/etc/ca.pem".into());
        resolve_file_setting("transport/link/tls/root_ca_certificate", &mut absolute, dir);
        assert_eq!(absolute.as_str(), Some("/etc/ca.pem"));
        let mut user = toml::Value::String("operator".into());
        resolve_file_setting("transport/auth/usrpwd/user", &mut user, dir);
        assert_eq!(user.as_str(), Some("operator"));
    }

    #[test]
    fn endpoints_name_a_protocol_and_an_address() {
        assert_eq!(endpoint_problem("tcp/127.0.0.1:7447"), None);
        assert_eq!(endpoint_problem("tls/lab-pc-2.local:7447"), None);
        assert_eq!(endpoint_problem("quic/[::1]:7447"), None);
        assert!(endpoint_problem("127.0.0.1:7447").is_some());
        assert!(endpoint_problem("tcp/").is_some());
        assert!(endpoint_problem("/127.0.0.1:7447").is_some());
    }
}
