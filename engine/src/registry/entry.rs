//! One kind as the registry holds it — type-erased functions that parse and check params, declare
//! ports and build — and [`Declared`], what checking a component's params yields and the graph keeps.

use std::any::Any;
use std::path::Path;
use std::sync::Arc;

use thiserror::Error;

use crate::component::guard::{self, catch};
use crate::component::{BuildEnv, BuildError, Component, ComponentKind, DeclareContext};
use crate::port::PortList;
use crate::time::Rate;

/// A param table that did not deserialize into a kind's typed params.
#[derive(Debug, Error)]
#[error("{message}")]
pub struct ParamError {
    /// The dotted path to the offending param (`cutoff_hz`, `gains[2]`), empty for the table itself.
    pub path: String,
    /// serde's sentence: "unknown field `ordr`, expected one of `order`, `cutoff_hz`", …
    pub message: String,
}

/// Why a kind refused a component's params or could not build it.
#[derive(Debug, Error)]
pub enum KindError {
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The kind's own code panicked; the panic was contained.
    #[error("the kind's code panicked while {during}: {message}")]
    Panicked {
        during: &'static str,
        message: String,
    },
}

/// Deserializes a kind's typed params from a TOML table, naming the failing field.
pub fn parse_params<P: serde::de::DeserializeOwned>(table: toml::Table) -> Result<P, ParamError> {
    let value = toml::Value::Table(table);
    serde_path_to_error::deserialize(value).map_err(|e| ParamError {
        path: e.path().to_string().trim_start_matches('.').to_string(),
        message: e.into_inner().to_string(),
    })
}

/// The typed params a kind checked, with the handles of the ports it declared.
struct Checked<K: ComponentKind> {
    params: K::Params,
    ports: K::Ports,
}

type DeclareFn =
    fn(toml::Table, &str, Rate, &Path) -> Result<(PortList, Arc<dyn Any + Send + Sync>), KindError>;
type BuildFn = fn(&(dyn Any + Send + Sync), &BuildEnv) -> Result<Box<dyn Component>, KindError>;

/// `K`'s params parsed, checked and its ports declared, in the copy of the engine that holds `K`'s code
/// (so a panic there is caught by the runtime that raised it).
fn declare_of<K: ComponentKind>(
    table: toml::Table,
    id: &str,
    rate: Rate,
    base_dir: &Path,
) -> Result<(PortList, Arc<dyn Any + Send + Sync>), KindError> {
    catch(|| {
        let params: K::Params = parse_params(table)?;
        let mut cx = DeclareContext::new(id, rate, base_dir);
        let ports = K::declare(&params, &mut cx)?;
        let list = cx.finish()?;
        let checked: Arc<dyn Any + Send + Sync> = Arc::new(Checked::<K> { params, ports });
        Ok((list, checked))
    })
    .unwrap_or_else(|message| {
        Err(KindError::Panicked {
            during: "checking its params",
            message,
        })
    })
}

fn build_of<K: ComponentKind>(
    checked: &(dyn Any + Send + Sync),
    env: &BuildEnv,
) -> Result<Box<dyn Component>, KindError> {
    let Some(checked) = checked.downcast_ref::<Checked<K>>() else {
        return Err(KindError::Build(BuildError::Invalid(format!(
            "params checked by another kind were handed to `{}`",
            K::KIND
        ))));
    };
    match catch(|| K::build(&checked.params, checked.ports.clone(), env)) {
        Ok(Ok(component)) => Ok(guard::boxed(component)),
        Ok(Err(e)) => Err(KindError::Build(e)),
        Err(message) => Err(KindError::Panicked {
            during: "building the component",
            message,
        }),
    }
}

/// Everything the registry knows about one kind.
pub struct KindEntry {
    pub kind: String,
    pub doc: String,
    /// The JSON schema of the params (field names, types, defaults, doc comments).
    pub params_schema: serde_json::Value,
    /// Where the kind came from, for messages ("built-in", a plugin path).
    pub origin: String,
    /// [`ComponentKind::OWN_THREAD`]: an ungrouped component of this kind gets a thread of its own.
    pub own_thread: bool,
    declare: DeclareFn,
    build: BuildFn,
    /// Keeps whatever the kind's code lives in (a plugin library) loaded while this entry or anything
    /// made by its code (checked params, components) exists.
    pub(crate) keep_alive: Option<Arc<dyn Any + Send + Sync>>,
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
    pub(crate) fn of<K: ComponentKind>(
        origin: String,
        keep_alive: Option<Arc<dyn Any + Send + Sync>>,
    ) -> KindEntry {
        let schema = schemars::schema_for!(K::Params);
        KindEntry {
            kind: K::KIND.to_string(),
            doc: K::DOC.to_string(),
            params_schema: serde_json::to_value(&schema).unwrap_or_default(),
            origin,
            own_thread: K::OWN_THREAD,
            declare: declare_of::<K>,
            build: build_of::<K>,
            keep_alive,
        }
    }

    /// Parses and checks the params of component `id` running at `rate` in a graph in `base_dir`, and
    /// declares its ports.
    pub fn declare(
        self: &Arc<Self>,
        params: toml::Table,
        id: &str,
        rate: Rate,
        base_dir: &Path,
    ) -> Result<Declared, KindError> {
        let (ports, value) = (self.declare)(params, id, rate, base_dir)?;
        Ok(Declared {
            value,
            ports,
            entry: self.clone(),
        })
    }

    /// The ports of an instance with default params at 1 kHz, if every param has a default.
    pub fn default_ports(self: &Arc<Self>) -> Option<PortList> {
        let rate = Rate::hz(1000).ok()?;
        let declared = self.declare(toml::Table::new(), "default", rate, Path::new("."));
        declared.ok().map(|d| d.ports)
    }
}

/// A component's params as its kind parsed and checked them, with the ports it declared: what a loaded
/// graph keeps of each component, and what builds it.
#[derive(Clone)]
pub struct Declared {
    // Field order matters: the value (whose code may live in a plugin) is dropped before the entry
    // that keeps the plugin loaded.
    value: Arc<dyn Any + Send + Sync>,
    ports: PortList,
    entry: Arc<KindEntry>,
}

impl std::fmt::Debug for Declared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Declared")
            .field("kind", &self.entry.kind)
            .field("ports", &self.ports)
            .finish()
    }
}

impl Declared {
    /// The ports the kind declared for these params.
    pub fn ports(&self) -> &PortList {
        &self.ports
    }
    /// The kind that checked the params.
    pub fn kind(&self) -> &Arc<KindEntry> {
        &self.entry
    }
    /// Builds the component.
    pub fn build(&self, env: &BuildEnv) -> Result<Box<dyn Component>, KindError> {
        let component = (self.entry.build)(&*self.value, env)?;
        Ok(match &self.entry.keep_alive {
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
