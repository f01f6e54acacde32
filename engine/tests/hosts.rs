//! `[hosts.NAME]` and `host = "NAME"`: load-time checks, and what `Runtime::build_for_host` asks of
//! the network (through a fake one that records it, so no zenoh is involved).

mod support;

use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use myoflow_engine::transport::{
    HostNetwork, Inbound, NetworkError, Outbound, ScriptFeed, Start, Tap, Topic,
};
use myoflow_engine::{
    load_str, ClockMode, Graph, GraphError, Plan, RunOptions, Runtime, Span, Time,
};

const SPLIT: &str = r#"[graph]
name = "demo"
duration = "50 ms"

[hosts.pc1]
listen = ["tcp/0.0.0.0:7447"]

[hosts.pc2]
connect = ["tcp/192.168.1.10:7447"]
mode = "client"
config = "zenoh/pc2.json5"

[components.src]
kind = "test.ramp"
rate = "100 Hz"
host = "pc1"

[components.f]
kind = "test.pass"
rate = "100 Hz"
host = "pc2"
inputs.in = "src.out"
"#;

fn load(text: &str) -> Result<Graph, Vec<GraphError>> {
    load_str(text, Path::new("graphs/demo.toml"), &support::registry()).map_err(|e| e.0)
}

fn only_error(text: &str) -> String {
    let errs = load(text).expect_err("the graph was refused");
    assert_eq!(errs.len(), 1, "{errs:#?}");
    errs[0].to_string()
}

#[test]
fn hosts_load_in_file_order_with_their_settings_as_written() {
    let g = load(SPLIT).unwrap();
    let names: Vec<&str> = g.hosts.iter().map(|h| h.name.as_str()).collect();
    assert_eq!(names, ["pc1", "pc2"]);
    assert_eq!(
        g.hosts[1].settings.get("mode").and_then(|m| m.as_str()),
        Some("client")
    );
    assert_eq!(g.components[1].host.as_deref(), Some("pc2"));
}

/// zenoh reads and checks the hosts' settings (`myoflow check` and `run` call it after loading).
#[cfg(feature = "zenoh")]
mod zenoh_settings {
    use super::*;
    use myoflow_engine::transport::zenoh::{check_hosts, HostMode, HostSettings};

    fn only_zenoh_error(text: &str) -> String {
        let g = load(text).expect("the graph itself loads");
        let errs = check_hosts(&g).expect_err("zenoh refused the hosts").0;
        assert_eq!(errs.len(), 1, "{errs:#?}");
        errs[0].to_string()
    }

    #[test]
    fn a_hosts_settings_are_read_relative_to_the_graph_file() {
        let g = load(SPLIT).unwrap();
        assert!(check_hosts(&g).is_ok());
        let pc1 = HostSettings::of(&g.hosts[0], &g.source).unwrap();
        assert_eq!(pc1.listen, ["tcp/0.0.0.0:7447"]);
        assert_eq!(pc1.mode, None);
        let pc2 = HostSettings::of(&g.hosts[1], &g.source).unwrap();
        assert_eq!(pc2.connect, ["tcp/192.168.1.10:7447"]);
        assert_eq!(pc2.mode, Some(HostMode::Client));
        assert_eq!(
            pc2.config.as_deref(),
            Some(Path::new("graphs/zenoh/pc2.json5"))
        );
    }

    #[test]
    fn bad_endpoints_modes_and_names_are_refused_where_they_are_written() {
        let msg = only_zenoh_error(&SPLIT.replace("tcp/0.0.0.0:7447", "0.0.0.0:7447"));
        assert!(msg.starts_with("graphs/demo.toml:6:11:"), "{msg}");
        assert!(msg.contains("host `pc1`: endpoint `0.0.0.0:7447`"), "{msg}");
        let msg = only_zenoh_error(&SPLIT.replace("\"client\"", "\"router\""));
        assert!(msg.starts_with("graphs/demo.toml:10:"), "{msg}");
        assert!(msg.contains("unknown variant `router`"), "{msg}");
        let msg = only_zenoh_error(
            &SPLIT
                .replace("connect = [\"tcp/192.168.1.10:7447\"]\n", "")
                .replace("config = \"zenoh/pc2.json5\"\n", ""),
        );
        assert!(msg.contains("a client needs a zenoh router"), "{msg}");
        let msg = only_zenoh_error(&SPLIT.replace("listen = ", "lisen = "));
        assert!(msg.contains("unknown field `lisen`"), "{msg}");
        let msg = only_zenoh_error(&SPLIT.replace("[components.f]", "[components.\"f*\"]"));
        assert!(
            msg.contains("component id `f*` cannot be part of a zenoh key"),
            "{msg}"
        );
    }

    /// SPLIT with both hosts on mutual TLS, naming their certificates; `ops.lab` reads pc2.
    fn authenticated() -> String {
        let mtls = r#"zenoh = { "transport/link/tls/enable_mtls" = true }"#;
        SPLIT
            .replace(
                "listen = [\"tcp/0.0.0.0:7447\"]\n",
                &format!("listen = [\"tls/pc1.lab:7447\"]\nidentity = \"pc1.lab\"\n{mtls}\n"),
            )
            .replace(
                "connect = [\"tcp/192.168.1.10:7447\"]\nmode = \"client\"\nconfig = \"zenoh/pc2.json5\"\n",
                &format!("connect = [\"tls/pc1.lab:7447\"]\nidentity = \"pc2.lab\"\nreaders = [\"ops.lab\"]\n{mtls}\n"),
            )
    }

    #[test]
    fn an_authenticated_graph_names_every_hosts_certificate_and_links_over_mutual_tls_only() {
        let g = load(&authenticated()).unwrap();
        assert!(check_hosts(&g).is_ok());

        let msg = only_zenoh_error(&authenticated().replace("identity = \"pc2.lab\"\n", ""));
        assert!(
            msg.contains("host `pc2`: host `pc1` names its `identity`"),
            "{msg}"
        );
        let msg = only_zenoh_error(&authenticated().replace("\"pc2.lab\"", "\"pc1.lab\""));
        assert!(
            msg.contains("host `pc2`: host `pc1` has the same identity"),
            "{msg}"
        );
        let msg = only_zenoh_error(&authenticated().replace(
            "tls/pc1.lab:7447\"]\nidentity = \"pc2",
            "tcp/pc1.lab:7447\"]\nidentity = \"pc2",
        ));
        assert!(
            msg.contains("host `pc2`: an authenticated host links over mutual TLS only"),
            "{msg}"
        );
        let msg = only_zenoh_error(&authenticated().replacen(
            "enable_mtls\" = true",
            "enable_mtls\" = false",
            1,
        ));
        assert!(
            msg.contains("host `pc1`: an authenticated host links over mutual TLS only"),
            "{msg}"
        );
        let msg = only_zenoh_error(&authenticated().replace("\"ops.lab\"", "\"ops\\u001b[2J\""));
        assert!(msg.contains("cannot contain control characters"), "{msg}");
    }

    /// Rules of `acl` that allow `message` in `flow` for `subject`, as their key expressions.
    fn allowed(acl: &serde_json::Value, subject: &str, flow: &str, message: &str) -> Vec<String> {
        let policies = acl["policies"].as_array().unwrap();
        let rules = acl["rules"].as_array().unwrap();
        let mut keys = Vec::new();
        for p in policies.iter().filter(|p| p["subjects"][0] == subject) {
            let rule = rules.iter().find(|r| r["id"] == p["rules"][0]).unwrap();
            let messages = rule["messages"].as_array().unwrap();
            if rule["flows"][0] == flow && messages.iter().any(|m| m == message) {
                let exprs = rule["key_exprs"].as_array().unwrap();
                keys.extend(exprs.iter().map(|k| k.as_str().unwrap().to_string()));
            }
        }
        keys.sort();
        keys
    }

    #[test]
    fn each_host_accepts_a_key_only_from_the_host_that_owns_it() {
        use myoflow_engine::transport::zenoh::access_control;
        let g = load(&authenticated()).unwrap();
        let settings: Vec<_> = g
            .hosts
            .iter()
            .map(|h| (h.name.clone(), HostSettings::of(h, &g.source).unwrap()))
            .collect();
        let acl = access_control(&g, "pc2", &settings).expect("an authenticated host has an ACL");
        assert_eq!(acl["default_permission"], "deny");
        let subjects = acl["subjects"].as_array().unwrap();
        assert_eq!(subjects[0]["cert_common_names"][0], "pc1.lab");
        assert_eq!(subjects[1]["cert_common_names"][0], "ops.lab");
        // pc2 takes `src` (on pc1) only from pc1, and only pc1's presence from pc1.
        assert_eq!(
            allowed(&acl, "host pc1", "ingress", "put"),
            ["myoflow/demo/src/*"]
        );
        assert_eq!(
            allowed(&acl, "host pc1", "ingress", "liveliness_token"),
            ["myoflow/demo/@done/pc1", "myoflow/demo/@host/pc1"]
        );
        // Its reader may subscribe and list topics, never publish or pose as a host.
        assert!(allowed(&acl, "readers", "ingress", "put").is_empty());
        assert!(allowed(&acl, "readers", "ingress", "liveliness_token").is_empty());
        assert_eq!(
            allowed(&acl, "readers", "ingress", "declare_subscriber"),
            ["myoflow/demo/**"]
        );
        // What pc2 sends, to pc1 and its reader alike: its own keys and presence only.
        for subject in ["host pc1", "readers"] {
            assert_eq!(
                allowed(&acl, subject, "egress", "put"),
                ["myoflow/demo/f/*"]
            );
        }
        // pc1 has no reader: only pc2 is a subject there; a graph without identities has no ACL.
        let acl1 = access_control(&g, "pc1", &settings).unwrap();
        assert_eq!(acl1["subjects"].as_array().unwrap().len(), 1);
        assert_eq!(
            allowed(&acl1, "host pc2", "ingress", "put"),
            ["myoflow/demo/f/*"]
        );
        let open = load(SPLIT).unwrap();
        let plain: Vec<_> = open
            .hosts
            .iter()
            .map(|h| (h.name.clone(), HostSettings::of(h, &open.source).unwrap()))
            .collect();
        assert!(access_control(&open, "pc1", &plain).is_none());
        // zenoh accepts it as its configuration.
        let mut config = myoflow_engine::transport::zenoh::zenoh_crate::Config::default();
        config
            .insert_json5("access_control", &acl.to_string())
            .unwrap();
    }
}

#[test]
fn a_component_on_an_unknown_host_is_refused_with_a_suggestion() {
    let msg = only_error(&SPLIT.replace("host = \"pc2\"", "host = \"pc3\""));
    assert!(msg.starts_with("graphs/demo.toml:21:"), "{msg}");
    assert!(
        msg.contains("unknown host `pc3` (did you mean `pc1`, `pc2`?)"),
        "{msg}"
    );
}

#[test]
fn in_a_split_graph_every_component_names_its_host() {
    let msg = only_error(&SPLIT.replace("host = \"pc2\"\n", ""));
    assert!(msg.contains("component `f` names no host"), "{msg}");
    assert!(msg.contains("`pc1`, `pc2`"), "{msg}");
}

/// A network that records what the runtime asks of it, feeds scripted samples and taps publications.
#[derive(Clone, Default)]
struct FakeNetwork {
    log: Arc<Mutex<Vec<String>>>,
    taps: Arc<Mutex<HashMap<String, Tap>>>,
    feed: Vec<(Time, Vec<f64>)>,
    join_at: Time,
}

impl FakeNetwork {
    fn log(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }
    fn published(&self, key: &str) -> Vec<(Time, Vec<f64>)> {
        self.taps.lock().unwrap()[key].samples()
    }
}

impl HostNetwork for FakeNetwork {
    fn publisher(&mut self, topic: &Topic) -> Result<Box<dyn Outbound>, NetworkError> {
        self.log.lock().unwrap().push(format!(
            "publish {} {} at {} linked={}",
            topic.key, topic.ty, topic.rate, topic.linked
        ));
        let tap = Tap::new();
        let out = tap.outbound();
        self.taps.lock().unwrap().insert(topic.key.clone(), tap);
        Ok(Box::new(out))
    }
    fn subscriber(
        &mut self,
        topic: &Topic,
        link: &str,
        producer_host: &str,
    ) -> Result<Box<dyn Inbound>, NetworkError> {
        self.log.lock().unwrap().push(format!(
            "subscribe {} for {link} from {producer_host}",
            topic.key
        ));
        let mut feed = ScriptFeed::new();
        for (t, v) in &self.feed {
            feed.push(*t, v.clone());
        }
        Ok(Box::new(feed))
    }
    fn start(&mut self, clock: ClockMode, _abort: &AtomicBool) -> Result<Start, NetworkError> {
        self.log.lock().unwrap().push(format!("start {clock:?}"));
        Ok(Start {
            origin: Instant::now(),
            join_at: self.join_at,
        })
    }
    fn finish(&mut self) {
        self.log.lock().unwrap().push("finish".into());
    }
}

const SIM: RunOptions = RunOptions {
    clock: ClockMode::Sim,
    duration: None,
};

fn build(g: &Graph, host: &str, net: &FakeNetwork) -> Result<Runtime, String> {
    let plan = Plan::from_graph(g).unwrap();
    Runtime::build_for_host(g, &plan, None, host, Box::new(net.clone())).map_err(|e| e.to_string())
}

#[test]
fn a_consumer_host_subscribes_to_its_producers_and_resamples_their_stamps() {
    let g = load(SPLIT).unwrap();
    let net = FakeNetwork {
        feed: vec![(Time(0), vec![7.0]), (Time(20_000_000), vec![9.0])],
        ..FakeNetwork::default()
    };
    let mut rt = build(&g, "pc2", &net).unwrap();
    let f = rt.tap("f.out").unwrap();
    let report = rt.run(SIM).unwrap();
    assert_eq!(report.components.len(), 1, "only pc2's component runs");
    assert_eq!(
        net.log(),
        [
            "publish myoflow/demo/f/out f64[1] at 100 Hz linked=false",
            "subscribe myoflow/demo/src/out for src.out → f.in from pc1",
            "start Sim",
            "finish",
        ]
    );
    // `hold` of the producer's samples at its own stamps: 7 from 0 ms, 9 from 20 ms.
    assert_eq!(f.channel(0), [7.0, 7.0, 9.0, 9.0, 9.0]);
    assert_eq!(net.published("myoflow/demo/f/out").len(), 5);
}

#[test]
fn a_producer_host_publishes_every_output_and_a_late_joiner_skips_the_ticks_it_missed() {
    let g = load(SPLIT).unwrap();
    let net = FakeNetwork {
        join_at: Time(25_000_000),
        ..FakeNetwork::default()
    };
    build(&g, "pc1", &net).unwrap().run(SIM).unwrap();
    assert_eq!(
        net.log(),
        [
            "publish myoflow/demo/src/out f64[1] at 100 Hz linked=true",
            "start Sim",
            "finish"
        ]
    );
    let stamps: Vec<u64> = net
        .published("myoflow/demo/src/out")
        .iter()
        .map(|(t, _)| t.as_nanos() / 1_000_000)
        .collect();
    assert_eq!(
        stamps,
        [30, 40],
        "first tick at or after 25 ms, until 50 ms"
    );
}

#[test]
fn building_for_a_host_without_components_or_not_in_the_graph_is_an_error() {
    let g = load(&SPLIT.replace("[components.src]", "[hosts.spare]\n\n[components.src]")).unwrap();
    let net = FakeNetwork::default();
    let msg = build(&g, "spare", &net).err().expect("refused");
    assert!(
        msg.contains("host `spare`: no component runs on it"),
        "{msg}"
    );
    let msg = build(&g, "pc9", &net).err().expect("refused");
    assert!(msg.contains("the graph has no host `pc9`"), "{msg}");
}

#[test]
fn without_a_host_a_split_graph_runs_whole_in_one_process() {
    let g = load(SPLIT).unwrap();
    let plan = Plan::from_graph(&g).unwrap();
    let mut rt = Runtime::build(&g, &plan, None).unwrap();
    let f = rt.tap("f.out").unwrap();
    let report = rt
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: Some(Span::from_millis(30)),
        })
        .unwrap();
    assert_eq!(report.components.len(), 2);
    assert_eq!(f.channel(0), [0.0, 0.01, 0.02]);
}
