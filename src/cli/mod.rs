//! The subcommands, one file each.

mod check;
mod describe;
mod dot;
mod list;
mod run;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "myoflow",
    version,
    about = "Run data-flow graphs of biosignal and robot components"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a graph and print a per-component summary.
    Run(run::RunArgs),
    /// Validate graphs without running them.
    Check {
        #[arg(required = true)]
        graphs: Vec<PathBuf>,
    },
    /// Print a graph as Graphviz DOT, with each component's rate and the resampler on every link.
    Graph { graph: PathBuf },
    /// List the component kinds available.
    List,
    /// Describe one kind: its ports and params with defaults.
    Describe { kind: String },
}

pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Check { graphs } => check::check(&graphs),
        Command::Graph { graph } => dot::print(&graph),
        Command::List => list::list(),
        Command::Describe { kind } => describe::describe(&kind),
    }
}

/// The registry `myoflow` works with: every built-in kind.
pub fn registry() -> myoflow_engine::Registry {
    myoflow_components::builtin_registry()
}

/// Loads and validates a graph, turning its errors into one message.
pub fn load(
    path: &std::path::Path,
    registry: &myoflow_engine::Registry,
) -> anyhow::Result<myoflow_engine::Graph> {
    myoflow_engine::load_file(path, registry).map_err(|e| anyhow::anyhow!("{e}"))
}
