//! Stage 1 of a graph's life: TOML as written → validated [`Graph`].

mod error;
mod hosts;
mod load;
mod model;
pub mod order;
mod plugins;
mod raw;
mod source;

pub use error::{GraphError, GraphErrors};
pub use hosts::key_chunk_problem;
pub use load::{load_file, load_str};
pub use model::{ComponentDecl, Graph, HostDecl, HostMode, Link, PortRef};
pub use plugins::{load_file_with_plugins, load_graph_plugins, load_str_with_plugins};
pub use source::{Location, SourceFile};
