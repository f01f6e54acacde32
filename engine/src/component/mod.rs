//! The component API: what a component implements and what it sees while it runs.
//!
//! A kind's params are deserialized by the engine, then checked once, at load time, by
//! [`ComponentKind::declare`], which sees the component's rate and the graph's folder and declares the
//! ports — by name, once — receiving a typed handle for each. The checked params and the handles are
//! kept and handed to [`ComponentKind::build`], which constructs the component (opening the files it
//! needs) without checking again. The component is then stepped once per tick of its own rate with a
//! [`StepContext`], reading and writing its ports through the handles: inputs arrive already resampled
//! to its rate; outputs written in `step` are published with the tick's time stamp. `start` and `stop`
//! default to doing nothing.
//!
//! ```
//! use myoflow_engine::{
//!     BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input,
//!     Output, StepContext,
//! };
//!
//! /// `math.scale`: out = factor · in.
//! pub struct Scale {
//!     ports: ScalePorts,
//!     factor: f64,
//! }
//!
//! #[derive(serde::Deserialize, schemars::JsonSchema)]
//! #[serde(deny_unknown_fields)]
//! pub struct ScaleParams {
//!     /// The factor, finite.
//!     pub factor: f64,
//! }
//!
//! #[derive(Clone, Copy)]
//! pub struct ScalePorts {
//!     input: Input,
//!     out: Output,
//! }
//!
//! impl ComponentKind for Scale {
//!     type Params = ScaleParams;
//!     type Ports = ScalePorts;
//!     const KIND: &'static str = "math.scale";
//!     const DOC: &'static str = "out = factor · in";
//!
//!     fn declare(p: &ScaleParams, cx: &mut DeclareContext<'_>) -> Result<ScalePorts, BuildError> {
//!         if !p.factor.is_finite() {
//!             return Err(BuildError::param("factor", "must be a finite number"));
//!         }
//!         Ok(ScalePorts {
//!             input: cx.input("in", 1, "x"),
//!             out: cx.output("out", 1, "factor · x"),
//!         })
//!     }
//!
//!     fn build(p: &ScaleParams, ports: ScalePorts, _: &BuildEnv) -> Result<Scale, BuildError> {
//!         Ok(Scale { ports, factor: p.factor })
//!     }
//! }
//!
//! impl Component for Scale {
//!     fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
//!         let x = ctx.scalar(self.ports.input);
//!         ctx.write_scalar(self.ports.out, self.factor * x);
//!         Ok(())
//!     }
//! }
//! ```

mod context;
mod error;
pub(crate) mod guard;
pub mod outputs;

use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::de::DeserializeOwned;

pub use context::{DeclareContext, StartContext, StepContext, Window};
pub use error::{BuildError, ComponentError, ComponentFailure};

use crate::time::Rate;

/// A running component. Only `step` is required.
pub trait Component: Send + 'static {
    /// Called once before the first tick (open devices, allocate buffers).
    fn start(&mut self, _ctx: &mut StartContext<'_>) -> Result<(), ComponentError> {
        Ok(())
    }
    /// Called once per tick of the component's rate. Must not allocate, lock or do I/O on a fast loop.
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError>;
    /// Called once after the last tick, also when the graph stops on an error (flush, bring to rest).
    fn stop(&mut self) -> Result<(), ComponentError> {
        Ok(())
    }
}

/// A component type the registry can build from a graph: its kind name, params, ports and constructor.
pub trait ComponentKind: Component + Sized {
    /// Typed parameters, deserialized by the engine from the graph's `params` table. Derive
    /// `Deserialize` with `#[serde(deny_unknown_fields)]` and `JsonSchema`; doc comments on the
    /// fields become the parameter docs of `myoflow describe`.
    type Params: DeserializeOwned + JsonSchema + Send + Sync + 'static;
    /// The handles of the ports [`ComponentKind::declare`] declares (a struct of [`crate::Input`],
    /// [`crate::Output`] … fields, or a `Vec` of them for a param-sized list of ports).
    type Ports: Clone + Send + Sync + 'static;
    /// The name a graph uses, `group.name`, e.g. `filter.butterworth`.
    const KIND: &'static str;
    /// One line saying what the component computes.
    const DOC: &'static str;
    /// Whether a component of this kind that the graph gives no `group` runs on a scheduler thread
    /// of its own (group `own:<id>`) instead of the main one: for kinds whose step may hold a lock
    /// shared with other code (an embedded interpreter's) and so must not share a thread with a fast
    /// loop. A `group` written in the graph always wins.
    const OWN_THREAD: bool = false;
    /// Checks the params, which the component's rate and folder may enter into, and declares the
    /// ports. Runs once, when the graph is loaded; a param it refuses is reported at its key in the
    /// graph file ([`BuildError::param`] with the param's dotted path, `tracker.rate_hz`).
    fn declare(
        params: &Self::Params,
        cx: &mut DeclareContext<'_>,
    ) -> Result<Self::Ports, BuildError>;
    /// Constructs the component from the params `declare` accepted and the handles it returned.
    /// Open files and allocate here; the params need not be checked again.
    fn build(params: &Self::Params, ports: Self::Ports, env: &BuildEnv)
        -> Result<Self, BuildError>;
}

/// What a component is told about its place in the graph when it is built.
#[derive(Clone, Debug)]
pub struct BuildEnv {
    /// The component's id in the graph.
    pub id: String,
    /// The component's tick rate.
    pub rate: Rate,
    /// A seed for this component's random numbers, derived from the graph seed and the id.
    pub seed: u64,
    /// The directory relative paths in params are resolved against (the graph file's directory).
    pub base_dir: PathBuf,
    /// The graph's name (empty for a component built alone).
    pub graph: String,
    /// What feeds each of the component's linked inputs, in link order (empty for a component
    /// built alone): for components that describe their inputs' origin, such as a recorder.
    pub sources: Vec<InputSource>,
}

/// The output that feeds one input of a component, as the graph declared it.
#[derive(Clone, Debug)]
pub struct InputSource {
    /// The input's name.
    pub input: String,
    /// The producing component's id, kind and rate.
    pub component: String,
    pub kind: String,
    pub rate: Rate,
    /// The producing output (its name, type, channel names and unit).
    pub output: crate::port::OutputSpec,
    /// Every port of the producing component.
    pub ports: crate::port::PortList,
}

impl BuildEnv {
    /// An environment for building a component outside any graph (tests, tools).
    pub fn standalone(id: &str, rate: Rate, seed: u64) -> BuildEnv {
        BuildEnv {
            id: id.into(),
            rate,
            seed,
            base_dir: PathBuf::from("."),
            graph: String::new(),
            sources: Vec::new(),
        }
    }
    /// Resolves a path given in params against the graph file's directory.
    pub fn resolve(&self, path: &Path) -> PathBuf {
        resolve(&self.base_dir, path)
    }
}

/// `path` from params: `{out}/…` under the run's output directory ([`outputs::output_dir`]),
/// a relative path against `base_dir`, an absolute one as it is.
pub(crate) fn resolve(base_dir: &Path, path: &Path) -> PathBuf {
    if let Some(rest) = outputs::strip_out(path) {
        outputs::output_dir().join(rest)
    } else if path.is_absolute() {
        path.to_path_buf()
    } else {
        base_dir.join(path)
    }
}
