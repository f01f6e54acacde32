//! The registry: kind names → how to read params, declare ports and build a component.

use std::any::Any;
use std::collections::BTreeMap;
use std::sync::Arc;

use thiserror::Error;

use crate::component::{BuildEnv, BuildError, Component, ComponentKind};
use crate::port::Ports;

/// A param table that did not deserialize into a kind's typed params.
#[derive(Debug, Error)]
#[error("{message}")]
pub struct ParamError {
    /// The dotted path to the offending param (`cutoff_hz`, `gains[2]`), empty for the table itself.
    pub path: String,
    /// serde's sentence: "unknown field `ordr`, expected one of `order`, `cutoff_hz`", …
    pub message: String,
}

/// Why building a component from the registry failed.
#[derive(Debug, Error)]
pub enum KindError {
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error(transparent)]
    Build(#[from] BuildError),
}

type PortsFn = fn(&toml::Table) -> Result<Ports, KindError>;
type BuildFn = fn(&toml::Table, &BuildEnv) -> Result<Box<dyn Component>, KindError>;

/// Everything the registry knows about one kind.
#[derive(Clone)]
pub struct KindEntry {
    pub kind: String,
    pub doc: String,
    /// The JSON schema of the params (field names, types, defaults, doc comments).
    pub params_schema: serde_json::Value,
    ports: PortsFn,
    build: BuildFn,
    /// Keeps whatever the kind's code lives in (a plugin library) loaded while this entry or any
    /// component built from it exists.
    pub(crate) keep_alive: Option<Arc<dyn Any + Send + Sync>>,
    /// Where the kind came from, for messages ("built-in", a plugin path).
    pub origin: String,
}

impl std::fmt::Debug for KindEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KindEntry")
            .field("kind", &self.kind)
            .field("origin", &self.origin)
            .finish()
    }
}

impl KindEntry {
    /// The ports of an instance with these params.
    pub fn ports(&self, params: &toml::Table) -> Result<Ports, KindError> {
        (self.ports)(params)
    }
    /// The ports of an instance with default params, if every param has a default.
    pub fn default_ports(&self) -> Option<Ports> {
        (self.ports)(&toml::Table::new()).ok()
    }
    /// Builds an instance.
    pub fn build(
        &self,
        params: &toml::Table,
        env: &BuildEnv,
    ) -> Result<Box<dyn Component>, KindError> {
        let component = (self.build)(params, env)?;
        Ok(match &self.keep_alive {
            None => component,
            Some(lib) => Box::new(KeepAlive {
                component,
                _lib: lib.clone(),
            }),
        })
    }
}

/// A component whose code lives in a library that must outlive it. Field order matters: the
/// component is dropped before the library handle.
struct KeepAlive {
    component: Box<dyn Component>,
    _lib: Arc<dyn Any + Send + Sync>,
}

impl Component for KeepAlive {
    fn start(&mut self, ctx: &mut crate::StartContext<'_>) -> Result<(), crate::ComponentError> {
        self.component.start(ctx)
    }
    fn step(&mut self, ctx: &mut crate::StepContext<'_>) -> Result<(), crate::ComponentError> {
        self.component.step(ctx)
    }
    fn stop(&mut self) -> Result<(), crate::ComponentError> {
        self.component.stop()
    }
}

#[derive(Debug, Error)]
pub enum RegistryError {
    #[error("kind `{kind}` from {new_origin} clashes with `{kind}` from {existing_origin}; rename one of them")]
    Duplicate {
        kind: String,
        existing_origin: String,
        new_origin: String,
    },
    #[error("kind name `{0}` must be `group.name` in lowercase letters, digits and underscores")]
    BadName(String),
}

/// Kind names → entries. Built-ins are registered by `myoflow_components::register_all`; plugins add
/// theirs when a graph loads them.
#[derive(Clone, Debug, Default)]
pub struct Registry {
    kinds: BTreeMap<String, KindEntry>,
    /// The origin given to kinds registered from now on.
    origin: Option<String>,
    keep_alive: Option<Arc<dyn Any + Send + Sync>>,
}

/// Deserializes a kind's typed params from a TOML table, naming the failing field.
pub fn parse_params<P: serde::de::DeserializeOwned>(table: &toml::Table) -> Result<P, ParamError> {
    let value = toml::Value::Table(table.clone());
    serde_path_to_error::deserialize(value).map_err(|e| ParamError {
        path: e.path().to_string().trim_start_matches('.').to_string(),
        message: e.into_inner().to_string(),
    })
}

fn ports_of<K: ComponentKind>(params: &toml::Table) -> Result<Ports, KindError> {
    let p: K::Params = parse_params(params)?;
    Ok(K::ports(&p)?)
}

fn build_of<K: ComponentKind>(
    params: &toml::Table,
    env: &BuildEnv,
) -> Result<Box<dyn Component>, KindError> {
    let p: K::Params = parse_params(params)?;
    Ok(Box::new(K::build(p, env)?))
}

fn valid_kind_name(name: &str) -> bool {
    let ok_part = |s: &str| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    };
    let parts: Vec<&str> = name.split('.').collect();
    parts.len() >= 2 && parts.iter().all(|p| ok_part(p))
}

impl Registry {
    pub fn new() -> Registry {
        Registry::default()
    }

    /// Registers kind `K`.
    pub fn register<K: ComponentKind>(&mut self) -> Result<(), RegistryError> {
        let schema = schemars::schema_for!(K::Params);
        let (ports, build): (PortsFn, BuildFn) = if crate::plugin::inside_plugin() {
            // This copy of the engine lives in a plugin library: contain the kind's panics here.
            (
                crate::plugin::guarded_ports::<K>,
                crate::plugin::guarded_build::<K>,
            )
        } else {
            (ports_of::<K>, build_of::<K>)
        };
        let entry = KindEntry {
            kind: K::KIND.to_string(),
            doc: K::DOC.to_string(),
            params_schema: serde_json::to_value(&schema).unwrap_or_default(),
            ports,
            build,
            keep_alive: self.keep_alive.clone(),
            origin: self.origin.clone().unwrap_or_else(|| "built-in".into()),
        };
        self.insert(entry)
    }

    pub(crate) fn insert(&mut self, entry: KindEntry) -> Result<(), RegistryError> {
        if !valid_kind_name(&entry.kind) {
            return Err(RegistryError::BadName(entry.kind));
        }
        if let Some(existing) = self.kinds.get(&entry.kind) {
            return Err(RegistryError::Duplicate {
                kind: entry.kind.clone(),
                existing_origin: existing.origin.clone(),
                new_origin: entry.origin.clone(),
            });
        }
        self.kinds.insert(entry.kind.clone(), entry);
        Ok(())
    }

    /// Runs `f` with every kind it registers marked as coming from `origin` and holding `keep_alive`.
    pub fn with_origin<R>(
        &mut self,
        origin: &str,
        keep_alive: Option<Arc<dyn Any + Send + Sync>>,
        f: impl FnOnce(&mut Registry) -> R,
    ) -> R {
        let saved = (self.origin.take(), self.keep_alive.take());
        self.origin = Some(origin.to_string());
        self.keep_alive = keep_alive;
        let r = f(self);
        (self.origin, self.keep_alive) = saved;
        r
    }

    pub fn get(&self, kind: &str) -> Option<&KindEntry> {
        self.kinds.get(kind)
    }

    pub fn kinds(&self) -> impl Iterator<Item = &KindEntry> {
        self.kinds.values()
    }

    /// Kind names close to `kind`, for "did you mean" hints.
    pub fn similar(&self, kind: &str) -> Vec<&str> {
        let tail = kind.rsplit('.').next().unwrap_or(kind);
        self.kinds
            .keys()
            .filter(|k| {
                let ktail = k.rsplit('.').next().unwrap_or(k);
                ktail == tail
                    || k.contains(tail)
                    || kind.contains(ktail)
                    || edit_distance(k, kind) <= 3
            })
            .map(|k| k.as_str())
            .collect()
    }
}

/// Levenshtein distance, for suggestions.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}
