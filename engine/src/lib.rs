//! myoflow's runtime. A graph's life, in the order data flows:
//!
//! 1. [`graph`]: TOML as written → a validated [`Graph`]: kinds known, every component's params parsed
//!    and checked by its kind at its rate ([`ComponentKind::declare`]), ports type-checked, no algebraic
//!    loops, every error located in the file.
//! 2. [`plan`]: a graph → a [`Plan`]: a resampler and buffer on every link, scheduler threads.
//! 3. [`runtime`]: build the components and run them on a [`ClockMode::Sim`] or [`ClockMode::Wall`]
//!    clock; [`transport`] carries links between threads and hosts, [`plugin`] adds kinds from
//!    libraries.
//!
//! Below every stage: [`time`] (exact rates and times), [`port`] (port types and handles) and
//! [`signal`] (link buffers and the resampling policies).
//!
//! # What each user needs
//!
//! - **A component** implements [`Component`] and [`ComponentKind`]: typed params, a `declare` that
//!   checks them and declares named ports in a [`DeclareContext`] (receiving [`Input`], [`Output`] …
//!   handles), a `build`, and a `step` that reads and writes a [`StepContext`] through the handles. See
//!   [`component`] for a complete small one.
//! - **A test** builds one component with [`Harness`], or a few wired from a TOML snippet with
//!   [`GraphHarness`], feeds their inputs and reads their outputs by name.
//! - **A plugin** registers kinds in a [`Registry`] and exports them with [`export_plugin!`].
//! - **A tool** loads a graph ([`load_file`], or [`load_file_with_plugins`] for one with a `[plugins]`
//!   section), plans it ([`Plan::from_graph`]) and builds a [`Runtime`] to run or [`Runtime::tap`].

pub mod component;
pub mod graph;
pub mod harness;
pub mod plan;
pub mod plugin;
pub mod port;
pub mod registry;
pub mod runtime;
pub mod signal;
mod stats;
pub mod time;
pub mod transport;

pub use component::{
    BuildEnv, BuildError, Component, ComponentError, ComponentFailure, ComponentKind,
    DeclareContext, InputSource, StartContext, StepContext, Window,
};
pub use graph::{load_file, load_str, Graph, GraphError, GraphErrors};
pub use harness::{Channel, GraphHarness, Harness, HarnessError, InputLink};
pub use plan::Plan;
pub use plugin::{
    load_file_with_plugins, load_plugin, load_str_with_plugins, LoadedPlugin, PluginError,
    PluginRef, PluginSearch,
};
pub use port::{
    BoolInput, BoolOutput, ElemType, Input, InputMode, InputPort, InputSpec, Output, OutputPort,
    OutputSpec, PortList, PortType, WindowInput,
};
pub use registry::{KindEntry, KindError, ParamError, Registry, RegistryError};
pub use runtime::{RunError, RunOptions, RunReport, Runtime, StopHandle, WallLimits};
pub use signal::Resample;
pub use stats::{Histogram, Percentiles};
pub use time::{ClockMode, Rate, Span, Time};

/// Re-exported so components and plugins derive their params with the engine's versions.
pub use schemars;
pub use serde;
