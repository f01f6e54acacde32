//! A host's zenoh configuration, from its `[hosts.NAME]` table.
//!
//! Order of application, later wins:
//! 1. the `config` file (JSON5, zenoh's own format) if given, else zenoh's defaults plus myoflow's
//!    ([`EMBEDDED_DEFAULTS`]: a 1 s lease so a lost host is noticed within a second, quick reconnects);
//! 2. `mode`, `listen` and `connect` from the table; with endpoints and no config file, multicast
//!    scouting is turned off (the endpoints are the topology) and a host listens only on its own
//!    `listen` endpoints — none when it only connects (zenoh would otherwise open a plain-TCP listener
//!    on every interface);
//! 3. the table's `zenoh` settings, one zenoh configuration path each — the way to pass TLS,
//!    authentication or any other zenoh setting without a file.

use std::path::Path;

use zenoh::Config;

use super::settings::{HostMode, HostSettings};

/// Settings myoflow applies on top of zenoh's defaults when a host names no config file.
pub const EMBEDDED_DEFAULTS: &[(&str, &str)] = &[
    // A host that vanishes without closing its links (power cut, cable) is declared lost after 1 s.
    ("transport/link/tx/lease", "1000"),
    ("transport/link/tx/keep_alive", "4"),
    // A host started before the one it connects to, or restarted, finds it within a second.
    (
        "connect/retry",
        r#"{"period_init_ms": 100, "period_max_ms": 1000, "period_increase_factor": 2}"#,
    ),
];

fn set(config: &mut Config, path: &str, json: &str) -> Result<(), String> {
    config
        .insert_json5(path, json)
        .map_err(|e| format!("zenoh setting `{path}` = {json}: {e}"))
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".into())
}

/// Options of a tool (`myoflow echo`, `myoflow topics`) that joins a graph's zenoh network.
#[derive(Clone, Debug, Default)]
pub struct Endpoints {
    pub listen: Vec<String>,
    pub connect: Vec<String>,
    pub config: Option<std::path::PathBuf>,
}

/// The configuration of a host with these settings.
pub fn host_config(host: &HostSettings) -> Result<Config, String> {
    let mut config = base(host.config.as_deref())?;
    if let Some(mode) = host.mode {
        let mode = match mode {
            HostMode::Peer => "\"peer\"",
            HostMode::Client => "\"client\"",
        };
        set(&mut config, "mode", mode)?;
    }
    endpoints(
        &mut config,
        &host.listen,
        &host.connect,
        host.config.is_none(),
    )?;
    for (path, json) in &host.zenoh {
        set(&mut config, path, json)?;
    }
    Ok(config)
}

/// Why host `name` with these settings can be reached and driven by anyone on the network, if it can:
/// no TLS endpoint and no user/password authentication, and an endpoint that is not loopback (or
/// none at all: multicast scouting on the LAN). A config file is the user's own choice: not judged.
pub fn exposure(name: &str, host: &HostSettings) -> Option<String> {
    if host.config.is_some() {
        return None;
    }
    let endpoints: Vec<&String> = host.listen.iter().chain(&host.connect).collect();
    let secured = endpoints
        .iter()
        .any(|e| e.starts_with("tls/") || e.starts_with("quic/"))
        || host
            .zenoh
            .iter()
            .any(|(path, _)| path.starts_with("transport/auth/usrpwd"));
    let loopback = |e: &&String| {
        let address = e.split_once('/').map_or(e.as_str(), |(_, a)| a);
        ["127.", "localhost:", "[::1]:"]
            .iter()
            .any(|p| address.starts_with(p))
    };
    if secured || (!endpoints.is_empty() && endpoints.iter().all(loopback)) {
        return None;
    }
    Some(format!(
        "host `{name}` runs without authentication on {}: anyone who can reach it can publish its \
         inputs or read its topics. On a lab network use TLS endpoints with certificates \
         (docs/zenoh.md, \"A lab set-up\")",
        if endpoints.is_empty() {
            "the LAN (multicast scouting)".to_string()
        } else {
            endpoints
                .iter()
                .map(|e| format!("`{e}`"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    ))
}

/// The configuration of a tool joining as a zenoh peer. Unlike a host it listens on nothing unless
/// told to: it only reaches out to the hosts.
pub fn tool_config(e: &Endpoints) -> Result<Config, String> {
    let mut config = base(e.config.as_deref())?;
    endpoints(&mut config, &e.listen, &e.connect, e.config.is_none())?;
    if e.listen.is_empty() && e.config.is_none() {
        set(&mut config, "listen/endpoints", "[]")?;
    }
    Ok(config)
}

fn base(file: Option<&Path>) -> Result<Config, String> {
    match file {
        Some(path) => Config::from_file(path)
            .map_err(|e| format!("zenoh config file {}: {e}", path.display())),
        None => {
            let mut config = Config::default();
            for (path, json) in EMBEDDED_DEFAULTS {
                set(&mut config, path, json)?;
            }
            Ok(config)
        }
    }
}

fn endpoints(
    config: &mut Config,
    listen: &[String],
    connect: &[String],
    embedded: bool,
) -> Result<(), String> {
    if !listen.is_empty() {
        set(config, "listen/endpoints", &json_list(listen))?;
    }
    if !connect.is_empty() {
        set(config, "connect/endpoints", &json_list(connect))?;
    }
    if embedded && !(listen.is_empty() && connect.is_empty()) {
        set(config, "scouting/multicast/enabled", "false")?;
        if listen.is_empty() {
            // A host that only connects listens nowhere: without this zenoh opens a plain-TCP
            // listener on every interface, which anyone on the network can reach (and which
            // bypasses TLS set on the other hosts' endpoints).
            set(config, "listen/endpoints", "[]")?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn host(listen: &[&str], connect: &[&str]) -> HostSettings {
        HostSettings {
            listen: listen.iter().map(|s| s.to_string()).collect(),
            connect: connect.iter().map(|s| s.to_string()).collect(),
            config: None,
            mode: None,
            zenoh: vec![(
                "transport/link/tls/root_ca_certificate".into(),
                "\"ca.pem\"".into(),
            )],
            identity: None,
            readers: Vec::new(),
        }
    }

    #[test]
    fn endpoints_turn_multicast_off_and_settings_pass_through() {
        let c = host_config(&host(&["tcp/127.0.0.1:7447"], &["tcp/127.0.0.1:7448"])).unwrap();
        assert_eq!(
            c.get_json("listen/endpoints").unwrap(),
            r#"["tcp/127.0.0.1:7447"]"#
        );
        assert_eq!(
            c.get_json("connect/endpoints").unwrap(),
            r#"["tcp/127.0.0.1:7448"]"#
        );
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert_eq!(c.get_json("transport/link/tx/lease").unwrap(), "1000");
        assert_eq!(
            c.get_json("transport/link/tls/root_ca_certificate")
                .unwrap(),
            r#""ca.pem""#
        );
    }

    #[test]
    fn a_host_open_beyond_loopback_without_authentication_is_named() {
        let mut h = host(&["tcp/0.0.0.0:7447"], &[]);
        h.zenoh.clear();
        let warning = exposure("robot", &h).unwrap();
        assert!(warning.contains("host `robot` runs without authentication on `tcp/0.0.0.0:7447`"));
        assert!(exposure("robot", &host(&["tcp/127.0.0.1:7447"], &[])).is_none());
        assert!(exposure("robot", &host(&["tls/robot.lab:7447"], &[])).is_none());
        let mut scouting = host(&[], &[]);
        scouting.zenoh.clear();
        assert!(exposure("robot", &scouting)
            .unwrap()
            .contains("multicast scouting"));
    }

    #[test]
    fn a_host_that_only_connects_listens_nowhere() {
        let c = host_config(&host(&[], &["tls/robot.lab:7447"])).unwrap();
        assert_eq!(c.get_json("listen/endpoints").unwrap(), "[]");
    }

    #[test]
    fn without_endpoints_zenoh_scouts_the_lan() {
        let c = host_config(&host(&[], &[])).unwrap();
        // Unset: zenoh's own default, multicast scouting on.
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "null");
    }

    #[test]
    fn an_unknown_zenoh_setting_is_an_error_naming_it() {
        let mut h = host(&[], &[]);
        h.zenoh = vec![("transport/no_such_thing".into(), "1".into())];
        let e = host_config(&h).unwrap_err();
        assert!(e.contains("transport/no_such_thing"), "{e}");
    }
}
