//! The zenoh access-control list of one host of an authenticated graph, built from the graph.
//!
//! Every host of an authenticated graph names the common name of its certificate (`identity`) and
//! links over mutual TLS, so both ends of every link know who the other is (zenoh matches the
//! certificate's CN against the list's subjects). Host `H`'s list denies by default and allows:
//!
//! | from / to | what | keys |
//! |---|---|---|
//! | another host `X` → H | publish | `myoflow/<g>/<c>/*` for the components `c` on `X` only |
//! | X → H | presence | liveliness tokens `@host/X`, `@done/X` only (no host can pose as another) |
//! | X → H | subscribe, watch presence, ask the start, answer it | `myoflow/<g>/*/*`, `@host/*`, `@done/*`, `@start`, `@topics/X` |
//! | a reader of H → H | subscribe, list topics | `myoflow/<g>/**`, `@topics/*`, `@host/*`, `@done/*` |
//! | H → other hosts and H's readers | what H publishes, declares and answers | H's component keys, `@host/H`, `@done/H`, `@topics/H`, `@start` |
//!
//! Anything else — a peer with no certificate of the lab's CA (it cannot link at all), a
//! certificate that names no host or reader, a host publishing a key it does not own, a forged
//! presence token — is denied and logged by zenoh. The ACL applies on peer-to-peer links; through a
//! zenoh router the router's own access control must do the same.

use serde_json::{json, Value};

use super::settings::HostSettings;
use crate::graph::Graph;

/// The `access_control` configuration of host `host`, or `None` when the graph is not
/// authenticated (no host names an identity). `settings` holds every host's checked settings.
pub fn access_control(
    graph: &Graph,
    host: &str,
    settings: &[(String, HostSettings)],
) -> Option<Value> {
    let identity = |h: &str| {
        settings
            .iter()
            .find(|(n, _)| n == h)
            .and_then(|(_, s)| s.identity.clone())
    };
    identity(host)?;
    let g = &graph.name;
    let keys_of = |h: &str| -> Vec<String> {
        graph
            .components
            .iter()
            .filter(|c| c.host.as_deref() == Some(h))
            .map(|c| format!("myoflow/{g}/{}/*", c.id))
            .collect()
    };
    let presence = |h: &str| {
        vec![
            format!("myoflow/{g}/@host/{h}"),
            format!("myoflow/{g}/@done/{h}"),
        ]
    };
    let watch = vec![
        format!("myoflow/{g}/@host/*"),
        format!("myoflow/{g}/@done/*"),
    ];
    let start = format!("myoflow/{g}/@start");
    let topics_of = |h: &str| format!("myoflow/{g}/@topics/{h}");
    let all_topics = format!("myoflow/{g}/@topics/*");

    let mut acl = Acl::default();
    let readers: Vec<String> = settings
        .iter()
        .find(|(n, _)| n == host)
        .map(|(_, s)| s.readers.clone())
        .unwrap_or_default();
    let mut everyone = Vec::new();
    for (other, s) in settings.iter().filter(|(n, _)| n != host) {
        let Some(cn) = &s.identity else { continue };
        let subject = acl.subject(&format!("host {other}"), cn);
        everyone.push(subject.clone());
        acl.allow(&subject, "ingress", &["put"], keys_of(other));
        acl.allow(&subject, "ingress", &["liveliness_token"], presence(other));
        acl.allow(
            &subject,
            "ingress",
            &["declare_subscriber"],
            vec![format!("myoflow/{g}/*/*")],
        );
        acl.allow(
            &subject,
            "ingress",
            &["declare_liveliness_subscriber", "liveliness_query"],
            watch.clone(),
        );
        acl.allow(&subject, "ingress", &["query"], vec![start.clone()]);
        acl.allow(
            &subject,
            "ingress",
            &["declare_queryable", "reply"],
            vec![start.clone(), topics_of(other)],
        );
    }
    if !readers.is_empty() {
        let subject = acl.subjects_of("readers", &readers);
        everyone.push(subject.clone());
        acl.allow(
            &subject,
            "ingress",
            &["declare_subscriber"],
            vec![format!("myoflow/{g}/**")],
        );
        acl.allow(
            &subject,
            "ingress",
            &["query"],
            vec![all_topics.clone(), topics_of(host)],
        );
        acl.allow(
            &subject,
            "ingress",
            &["declare_liveliness_subscriber", "liveliness_query"],
            watch.clone(),
        );
    }
    for subject in &everyone {
        acl.allow(subject, "egress", &["put"], keys_of(host));
        acl.allow(subject, "egress", &["liveliness_token"], presence(host));
        acl.allow(
            subject,
            "egress",
            &["declare_subscriber"],
            vec![format!("myoflow/{g}/*/*")],
        );
        acl.allow(
            subject,
            "egress",
            &["declare_liveliness_subscriber", "liveliness_query"],
            watch.clone(),
        );
        acl.allow(subject, "egress", &["query"], vec![start.clone()]);
        acl.allow(
            subject,
            "egress",
            &["declare_queryable", "reply"],
            vec![start.clone(), topics_of(host)],
        );
    }
    Some(acl.into_json())
}

/// An access-control list under construction: one rule per (subject, flow, messages) entry.
#[derive(Default)]
struct Acl {
    rules: Vec<Value>,
    subjects: Vec<Value>,
    policies: Vec<Value>,
}

impl Acl {
    /// Declares subject `id` for the certificate named `cn`; returns its id.
    fn subject(&mut self, id: &str, cn: &str) -> String {
        self.subjects_of(id, &[cn.to_string()])
    }

    /// Declares subject `id` for any of the certificates named `cns`; returns its id.
    fn subjects_of(&mut self, id: &str, cns: &[String]) -> String {
        self.subjects
            .push(json!({ "id": id, "cert_common_names": cns }));
        id.to_string()
    }

    /// Allows `messages` on `keys` in `flow` for `subject`.
    fn allow(&mut self, subject: &str, flow: &str, messages: &[&str], keys: Vec<String>) {
        if keys.is_empty() {
            return;
        }
        let id = format!("r{}", self.rules.len());
        self.rules.push(json!({
            "id": id,
            "permission": "allow",
            "flows": [flow],
            "messages": messages,
            "key_exprs": keys,
        }));
        self.policies
            .push(json!({ "id": format!("p{}", self.policies.len()), "rules": [id], "subjects": [subject] }));
    }

    fn into_json(self) -> Value {
        json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": self.rules,
            "subjects": self.subjects,
            "policies": self.policies,
        })
    }
}
