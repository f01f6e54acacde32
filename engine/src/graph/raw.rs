//! The graph as written: TOML deserialized with spans, before any checking.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGraph {
    pub graph: Spanned<RawHeader>,
    #[serde(default)]
    pub components: BTreeMap<Spanned<String>, Spanned<RawComponent>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHeader {
    pub name: String,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub duration: Option<Spanned<String>>,
    #[serde(default)]
    pub seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawComponent {
    pub kind: Spanned<String>,
    pub rate: Spanned<String>,
    #[serde(default)]
    pub params: BTreeMap<Spanned<String>, toml::Value>,
    #[serde(default)]
    pub inputs: BTreeMap<Spanned<String>, Spanned<toml::Value>>,
    /// Components sharing a group name run on their own scheduler thread.
    #[serde(default)]
    pub group: Option<Spanned<String>>,
    #[serde(default)]
    pub doc: Option<String>,
}

/// The long form of an input: `{ from = "a.out", resample = "linear", max_age = "100 ms" }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInput {
    pub from: Spanned<String>,
    #[serde(default)]
    pub resample: Option<Spanned<String>>,
    #[serde(default)]
    pub max_age: Option<Spanned<String>>,
    /// Delivers the producer's previous value: the link that breaks an algebraic loop.
    #[serde(default)]
    pub feedback: bool,
}
