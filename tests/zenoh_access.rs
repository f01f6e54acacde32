//! An authenticated split graph on 127.0.0.1: every host names the certificate it presents over
//! mutual TLS, and each host's zenoh access control (built from the graph) lets only the host that
//! owns a component publish its keys, only a host pose as itself, and only the graph's hosts and
//! the named readers read. The certificates are made here (rcgen), signed by a throw-away lab CA.

mod zenoh_support;

use std::net::{IpAddr, Ipv4Addr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use myoflow_engine::port::ElemType;
use myoflow_engine::transport::zenoh::zenoh_crate::sample::Locality;
use myoflow_engine::transport::zenoh::zenoh_crate::{Session, Wait};
use myoflow_engine::transport::zenoh::{tools, wire, Endpoints};
use myoflow_engine::Time;
use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    SanType,
};
use zenoh_support::*;

const SRC_KEY: &str = "myoflow/split_ramp/src/out";
const GAIN_KEY: &str = "myoflow/split_ramp/gain/out";
const LINK_X: &str = "src.out → rec.x";

/// A lab CA and certificates for `a.lab`, `b.lab` (the hosts), `op.lab` (a reader of host `b`) and
/// `mallory.lab` (signed by the same CA, so it can link, but named nowhere in the graph).
struct Lab {
    dir: PathBuf,
}

impl Lab {
    fn new(dir: &Path) -> Lab {
        let ca_key = KeyPair::generate().expect("a CA key");
        let mut ca = CertificateParams::new(Vec::<String>::new()).expect("CA params");
        ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
        ca.distinguished_name.push(DnType::CommonName, "lab-ca");
        let ca_cert = ca.self_signed(&ca_key).expect("the CA certificate");
        std::fs::write(dir.join("ca.pem"), ca_cert.pem()).expect("write ca.pem");
        let issuer = Issuer::new(ca, ca_key);
        for name in ["a", "b", "op", "mallory"] {
            let key = KeyPair::generate().expect("a key");
            let mut p = CertificateParams::new(vec!["localhost".to_string()]).expect("params");
            p.subject_alt_names
                .push(SanType::IpAddress(IpAddr::V4(Ipv4Addr::LOCALHOST)));
            p.distinguished_name
                .push(DnType::CommonName, format!("{name}.lab"));
            p.extended_key_usages = vec![
                ExtendedKeyUsagePurpose::ServerAuth,
                ExtendedKeyUsagePurpose::ClientAuth,
            ];
            let cert = p.signed_by(&key, &issuer).expect("a signed certificate");
            std::fs::write(dir.join(format!("{name}.pem")), cert.pem()).expect("write cert");
            std::fs::write(dir.join(format!("{name}.key")), key.serialize_pem()).expect("key");
        }
        Lab {
            dir: dir.to_path_buf(),
        }
    }

    /// A host table's `zenoh` settings for mutual TLS with `name`'s certificate.
    fn tls_settings(&self, name: &str) -> String {
        let tls = "transport/link/tls";
        format!(
            r#"{{ "{tls}/root_ca_certificate" = "ca.pem", "{tls}/enable_mtls" = true, "{tls}/listen_private_key" = "{name}.key", "{tls}/listen_certificate" = "{name}.pem", "{tls}/connect_private_key" = "{name}.key", "{tls}/connect_certificate" = "{name}.pem" }}"#
        )
    }

    /// A zenoh session with `name`'s certificate, connected to `endpoints`, listening nowhere.
    fn session(&self, name: &str, endpoints: &[String]) -> Session {
        let d = self.dir.display();
        let config = self.dir.join(format!("{name}-tool.json5"));
        let text = format!(
            r#"{{ mode: "peer", listen: {{ endpoints: [] }}, connect: {{ endpoints: {endpoints:?} }},
                scouting: {{ multicast: {{ enabled: false }} }},
                transport: {{ link: {{ tls: {{ root_ca_certificate: "{d}/ca.pem", enable_mtls: true,
                  connect_private_key: "{d}/{name}.key", connect_certificate: "{d}/{name}.pem" }} }} }} }}"#
        );
        std::fs::write(&config, text).expect("write the tool's config");
        tools::open(&Endpoints {
            config: Some(config),
            ..Endpoints::default()
        })
        .expect("a zenoh session")
    }
}

/// The tests' split ramp graph (see `zenoh_support`), authenticated: TLS endpoints, identities,
/// and `op.lab` as a reader of host `b`.
fn authenticated_graph(dir: &Path, duration: &str) -> SplitGraph {
    let lab = Lab::new(dir);
    let graph = SplitGraph::write(dir, duration);
    let (pa, pb) = (graph.port_a, graph.port_b);
    let text = std::fs::read_to_string(&graph.path).expect("the graph");
    let text = text
        .replace(
            &format!("[hosts.a]\nlisten = [\"tcp/127.0.0.1:{pa}\"]\n"),
            &format!(
                "[hosts.a]\nlisten = [\"tls/127.0.0.1:{pa}\"]\nidentity = \"a.lab\"\nzenoh = {}\n",
                lab.tls_settings("a")
            ),
        )
        .replace(
            &format!("[hosts.b]\nlisten = [\"tcp/127.0.0.1:{pb}\"]\nconnect = [\"tcp/127.0.0.1:{pa}\"]\n"),
            &format!(
                "[hosts.b]\nlisten = [\"tls/127.0.0.1:{pb}\"]\nconnect = [\"tls/127.0.0.1:{pa}\"]\nidentity = \"b.lab\"\nreaders = [\"op.lab\"]\nzenoh = {}\n",
                lab.tls_settings("b")
            ),
        );
    assert!(text.contains("identity = \"b.lab\""), "{text}");
    std::fs::write(&graph.path, text).expect("write the graph");
    graph
}

fn tls(port: u16) -> String {
    format!("tls/127.0.0.1:{port}")
}

/// Counts the samples `session` receives on `key` from other sessions (not its own puts).
fn count_samples(
    session: &Session,
    key: &str,
) -> (
    Arc<AtomicU64>,
    myoflow_engine::transport::zenoh::zenoh_crate::pubsub::Subscriber<()>,
) {
    let n = Arc::new(AtomicU64::new(0));
    let seen = n.clone();
    let sub = session
        .declare_subscriber(key)
        .allowed_origin(Locality::Remote)
        .callback(move |_| {
            seen.fetch_add(1, Ordering::Relaxed);
        })
        .wait()
        .expect("a subscriber");
    (n, sub)
}

/// Frames that would change host `b`'s link table if they reached it: one that does not decode
/// (counted as malformed) and a well-formed one far ahead (counted as rejected).
fn forge(session: &Session) {
    session
        .put(
            SRC_KEY,
            b"forged, and long enough to pass the length check".to_vec(),
        )
        .wait()
        .expect("put");
    let mut forged = Vec::new();
    wire::encode_sample(
        &mut forged,
        ElemType::F64,
        Time(1 << 62),
        1 << 62,
        0,
        &[666.0],
    );
    session.put(SRC_KEY, forged).wait().expect("put");
}

/// Waits for `p` to end: successfully, or with status 4 only because zenoh's TLS link dropped (zenoh
/// 1.10.2 reads and writes one rustls connection from two tasks at once, which now and then fails a
/// write with "handshake not complete" and closes the link; it reconnects within tens of
/// milliseconds unless the run ends first, and myoflow reports the loss). Frames that did not
/// decode or were refused would also give status 4: those fail the test.
fn finish_despite_tls_reconnects(p: &mut Proc) {
    let status = p.finish(Duration::from_secs(30));
    let stderr = p.stderr_text();
    let only_losses = ["did not decode", "refused", "resynchronisations"]
        .iter()
        .all(|alarm| !stderr.contains(alarm));
    let link_dropped = status.code() == Some(4) && stderr.contains("was lost") && only_losses;
    assert!(status.success() || link_dropped, "{status}:\n{stderr}");
}

fn wait_until(what: &str, timeout: Duration, done: impl Fn() -> bool) {
    let began = Instant::now();
    while !done() {
        assert!(began.elapsed() < timeout, "{what} within {timeout:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn only_the_owner_publishes_a_key_and_only_the_graph_and_its_readers_read() {
    let dir = test_dir("access-keys");
    let graph = authenticated_graph(&dir, "4 s");
    let (mut a, mut b) = graph.run_both_present();
    let lab = Lab { dir: dir.clone() };
    let everywhere = [tls(graph.port_a), tls(graph.port_b)];
    let op = lab.session("op", &everywhere);
    let mallory = lab.session("mallory", &everywhere);
    let (op_seen, _op_sub) = count_samples(&op, GAIN_KEY);
    let (mallory_seen, _m_sub) = count_samples(&mallory, GAIN_KEY);
    let (mallory_src, _m_src) = count_samples(&mallory, SRC_KEY);
    wait_until(
        "the reader receives host b's topic",
        Duration::from_secs(20),
        || op_seen.load(Ordering::Relaxed) > 0,
    );
    // Neither the reader (who may only read) nor an unknown certificate may publish `src`'s key.
    forge(&op);
    forge(&mallory);

    for p in [&mut a, &mut b] {
        finish_despite_tls_reconnects(p);
    }
    let summary = b.stdout_text();
    let row = link_row(&summary, LINK_X);
    assert_eq!(
        (row.malformed, row.rejected),
        (0, 0),
        "a forged frame reached host b:\n{summary}"
    );
    assert!(row.received > 0, "{summary}");
    for (t, x, _) in read_csv(&graph.csv) {
        assert_ne!(x, 666.0, "a forged value was recorded at {t} ns");
    }
    assert_eq!(
        (
            mallory_seen.load(Ordering::Relaxed),
            mallory_src.load(Ordering::Relaxed)
        ),
        (0, 0),
        "a certificate named nowhere in the graph read its topics"
    );
}

#[test]
fn a_presence_token_from_another_certificate_does_not_make_a_host_present() {
    let dir = test_dir("access-presence");
    let graph = authenticated_graph(&dir, "2 s");
    let lab = Lab { dir: dir.clone() };
    let b_args = [
        "run",
        graph.path.to_str().expect("a UTF-8 path"),
        "--host",
        "b",
        "--clock",
        "sim",
        "--start-timeout",
        "4 s",
    ];
    let mut b = Proc::spawn(&b_args);
    // Two certificates of the lab's CA pose as host `a`: a reader and one named nowhere.
    let op = lab.session("op", &[tls(graph.port_b)]);
    let mallory = lab.session("mallory", &[tls(graph.port_b)]);
    let key = "myoflow/split_ramp/@host/a";
    let _tokens = [&op, &mallory].map(|s| {
        s.liveliness()
            .declare_token(key)
            .wait()
            .expect("a liveliness token")
    });
    let status = b.finish(Duration::from_secs(30));
    let stderr = b.stderr_text();
    assert!(
        !status.success(),
        "host b started without host a:\n{stderr}"
    );
    assert!(
        !stderr.contains("host `a` is present"),
        "an impostor's token was taken for host a:\n{stderr}"
    );
    assert!(
        stderr.contains("waiting for host(s) `a` to join"),
        "{stderr}"
    );
}
