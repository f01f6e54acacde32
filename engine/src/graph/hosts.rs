//! `[hosts.NAME]` tables and `host = "NAME"` on components: where the processes of a split graph run.
//!
//! A graph without `[hosts]` runs in one process. A graph with them says, for every component, which
//! host runs it; `myoflow run GRAPH --host NAME` then runs only that host's components and zenoh carries
//! every link that crosses between hosts. Host names, component ids and the graph name become chunks of
//! zenoh key expressions (`myoflow/<graph>/<component>/<port>`), so they are checked here, at load time.

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::Arc;

use toml::Spanned;

use crate::graph::error::GraphError;
use crate::graph::model::{HostDecl, HostMode};
use crate::graph::raw::{RawComponent, RawHost};
use crate::graph::source::SourceFile;
use crate::registry::edit_distance;

/// Why `text` cannot be one chunk of a zenoh key expression, if it cannot.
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
fn resolve_file_setting(path: &str, value: &mut toml::Value, dir: &std::path::Path) {
    let names_file = FILE_SETTING_SUFFIXES.iter().any(|s| path.ends_with(s));
    if let toml::Value::String(file) = value {
        if names_file && std::path::Path::new(file.as_str()).is_relative() {
            *file = dir.join(file.as_str()).to_string_lossy().into_owned();
        }
    }
}

/// Validates the `[hosts.NAME]` tables, in file order.
pub(crate) fn load_hosts(
    raw: BTreeMap<Spanned<String>, Spanned<RawHost>>,
    source: &Arc<SourceFile>,
    errors: &mut Vec<GraphError>,
) -> Vec<HostDecl> {
    let mut tables: Vec<_> = raw.into_iter().collect();
    tables.sort_by_key(|(name, _)| name.span().start);
    let mut hosts = Vec::new();
    for (name, table) in tables {
        let at = source.location(name.span());
        let name = name.into_inner();
        let table = table.into_inner();
        let mut bad = |span: Range<usize>, message: String| {
            let at = if span.is_empty() {
                at.clone()
            } else {
                source.location(span)
            };
            errors.push(GraphError::BadHost {
                at,
                host: name.clone(),
                message,
            });
        };
        if let Some(reason) = key_chunk_problem(&name) {
            bad(
                0..0,
                format!("the name cannot be part of a zenoh key: {reason}"),
            );
        }
        for ep in table.listen.iter().chain(&table.connect) {
            if let Some(reason) = endpoint_problem(ep.get_ref()) {
                bad(ep.span(), format!("endpoint `{}`: {reason}", ep.get_ref()));
            }
        }
        let mode = match table.mode.as_ref().map(|m| m.get_ref().as_str()) {
            None => None,
            Some("peer") => Some(HostMode::Peer),
            Some("client") => Some(HostMode::Client),
            Some(other) => {
                let span = table.mode.as_ref().map_or(0..0, |m| m.span());
                bad(
                    span,
                    format!("unknown mode `{other}`; use \"peer\" (the default) or \"client\""),
                );
                None
            }
        };
        if mode == Some(HostMode::Client) && table.connect.is_empty() && table.config.is_none() {
            bad(
                0..0,
                "a client needs a zenoh router to `connect` to (or a `config` file naming one)"
                    .into(),
            );
        }
        let mut zenoh = Vec::new();
        for (path, mut value) in table.zenoh {
            resolve_file_setting(&path, &mut value, source.dir());
            match serde_json::to_string(&value) {
                Ok(json) => zenoh.push((path, json)),
                Err(e) => bad(0..0, format!("zenoh setting `{path}`: {e}")),
            }
        }
        hosts.push(HostDecl {
            listen: table.listen.into_iter().map(Spanned::into_inner).collect(),
            connect: table.connect.into_iter().map(Spanned::into_inner).collect(),
            config: table.config.map(|c| source.dir().join(c.into_inner())),
            mode,
            zenoh,
            at,
            name,
        });
    }
    hosts
}

/// Checks that, in a graph with hosts, every component names a declared host and every name that
/// becomes a key chunk is one.
pub(crate) fn check_placement(
    graph_name: &str,
    graph_span: Range<usize>,
    comps: &[(Spanned<String>, Spanned<RawComponent>)],
    hosts: &[HostDecl],
    source: &Arc<SourceFile>,
    errors: &mut Vec<GraphError>,
) {
    let names: Vec<String> = hosts.iter().map(|h| h.name.clone()).collect();
    if !hosts.is_empty() {
        if let Some(reason) = key_chunk_problem(graph_name) {
            errors.push(GraphError::NotKeySafe {
                at: source.location(graph_span),
                what: "graph name".into(),
                name: graph_name.into(),
                reason: reason.into(),
            });
        }
    }
    for (id, comp) in comps {
        let at = source.location(id.span());
        match &comp.get_ref().host {
            Some(host) if !names.contains(host.get_ref()) => {
                errors.push(GraphError::UnknownHost {
                    at: source.location(host.span()),
                    component: id.get_ref().clone(),
                    host: host.get_ref().clone(),
                    suggestions: names
                        .iter()
                        .filter(|n| edit_distance(n, host.get_ref()) <= 2)
                        .cloned()
                        .collect(),
                    available: names.clone(),
                });
            }
            None if !hosts.is_empty() => errors.push(GraphError::MissingHost {
                at,
                component: id.get_ref().clone(),
                available: names.clone(),
            }),
            _ => {}
        }
        if !hosts.is_empty() {
            if let Some(reason) = key_chunk_problem(id.get_ref()) {
                errors.push(GraphError::NotKeySafe {
                    at: source.location(id.span()),
                    what: "component id".into(),
                    name: id.get_ref().clone(),
                    reason: reason.into(),
                });
            }
        }
    }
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

    #[test]
    fn file_settings_are_relative_to_the_graph_file() {
        let dir = std::path::Path::new("/lab/graphs");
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
