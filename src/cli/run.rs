use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use myoflow_engine::{ClockMode, Plan, RunOptions, Runtime, Span};

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The graph file.
    pub graph: PathBuf,
    /// `sim`: as fast as possible, deterministic; `wall`: real time.
    #[arg(long, default_value = "sim")]
    pub clock: ClockMode,
    /// How long to run, e.g. "10 s" (default: the graph's `duration`).
    #[arg(long)]
    pub duration: Option<Span>,
    /// Seed for every random source (default: the graph's `seed`, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
}

pub fn run(args: RunArgs) -> anyhow::Result<()> {
    let mut registry = super::registry();
    let (graph, _plugins) = super::load_with_plugins(&args.graph, &mut registry)?;
    if args.duration.is_none() && graph.duration.is_none() && args.clock == ClockMode::Sim {
        anyhow::bail!(
            "{}: the graph sets no `duration` and a simulated run would never end; pass --duration \"10 s\"",
            args.graph.display()
        );
    }
    let plan = Plan::from_graph(&graph)?;
    let runtime =
        Runtime::build(&graph, &plan, &registry, args.seed).map_err(|e| anyhow::anyhow!("{e}"))?;
    let report = runtime
        .run(RunOptions {
            clock: args.clock,
            duration: args.duration,
        })
        // As text now: an error from a plugin component must not outlive the plugin's library.
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| format!("running {}", args.graph.display()))?;
    print!("{}", report.table());
    Ok(())
}
