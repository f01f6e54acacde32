//! Stage 1 of a graph's life: TOML as written → validated [`Graph`].

mod error;
mod load;
mod model;
pub mod order;
mod plugins;
mod raw;
mod source;

pub use error::{GraphError, GraphErrors};
pub use load::{load_file, load_str};
pub use plugins::{load_file_with_plugins, load_graph_plugins, load_str_with_plugins};
pub use model::{ComponentDecl, Graph, Link, PortRef};
pub use source::{Location, SourceFile};
