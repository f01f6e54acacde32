//! myoflow's runtime. A graph's life, in the order data flows:
//!
//! 1. [`graph`]: TOML as written → a validated [`Graph`] (kinds known, params typed, ports type-checked,
//!    no algebraic loops), with every error located in the file.
//! 2. [`plan`]: a graph → a [`Plan`]: execution order, a resampler on every link, scheduler threads.
//! 3. [`runtime`]: build the components and run them on a [`ClockMode::Sim`] or [`ClockMode::Wall`] clock;
//!    [`transport`] carries links between threads (and processes).
//!
//! Components implement [`Component`] and [`ComponentKind`] and are found through the [`Registry`];
//! [`Harness`] unit-tests one in isolation; [`plugin`] loads more kinds from libraries at run time.

pub mod component;
pub mod graph;
pub mod harness;
pub mod plan;
pub mod plugin;
pub mod port;
pub mod registry;
pub mod runtime;
pub mod time;
pub mod transport;

pub use component::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, StartContext, StepContext,
    Window,
};
pub use graph::{load_file, load_str, Graph, GraphError, GraphErrors};
pub use harness::{Harness, InputLink};
pub use plan::{Plan, Resample};
pub use plugin::{load_plugin, LoadedPlugin, PluginError, PluginRef, PluginSearch};
pub use port::{ElemType, InputMode, InputSpec, OutputSpec, PortType, Ports};
pub use registry::{KindEntry, ParamError, Registry, RegistryError};
pub use runtime::{ClockMode, RunError, RunOptions, RunReport, Runtime};
pub use time::{Rate, Span, Time};

/// Re-exported so components and plugins derive their params with the engine's versions.
pub use schemars;
pub use serde;
