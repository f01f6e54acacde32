//! The subcommands, one file each.

mod check;
mod describe;
mod dot;
mod echo;
mod fit;
mod hz;
mod inspect;
mod json;
mod list;
mod progress;
mod record;
mod run;
mod signals;
mod sweep;
mod topics;
mod view;
mod written;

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
    /// Let graphs write files anywhere, not only under the graph file's directory and the current
    /// directory (for graphs you trust).
    #[arg(long, global = true)]
    pub allow_any_output_path: bool,
    /// The output directory a graph's `{out}/…` paths (its tables, figures, files) go to; default
    /// `out/<graph file's stem>` in the current directory.
    #[arg(long, global = true, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print one JSON document on standard output instead of text (`run`, `check`, `list`,
    /// `describe`, `topics`, `inspect`); messages and errors stay on standard error.
    #[arg(long, global = true)]
    pub json: bool,
}

/// `--out`, as given.
static OUT: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();

/// Whether `--out DIR` was given.
pub fn out_given() -> bool {
    OUT.get().is_some_and(|o| o.is_some())
}

/// The output directory for `graph`: `--out DIR`, or `out/<stem>`.
pub fn output_dir_for(graph: &std::path::Path) -> PathBuf {
    match OUT.get().cloned().flatten() {
        Some(dir) => dir,
        None => {
            let stem = graph.file_stem().unwrap_or_default();
            PathBuf::from("out").join(stem)
        }
    }
}

/// `--set component.param=value`, repeatable: a param replaced for this run (checked as in the file).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct Overrides {
    /// Replace a component's param, e.g. `--set lp.cutoff_hz=8.0` or `--set subject.tracker.rate_hz=60`
    /// (the value in TOML syntax; a bare word is a string). Repeatable.
    #[arg(long = "set", value_name = "COMPONENT.PARAM=VALUE")]
    pub set: Vec<myoflow_engine::graph::ParamOverride>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a graph and print a per-component summary.
    Run(run::RunArgs),
    /// Run a graph's variants (`--vary`) and seeds (`--seeds 1..8`) on all cores and gather their
    /// tables into one, with mean and spread per column (`sweep.md`, `sweep.csv`).
    Sweep(sweep::SweepArgs),
    /// Validate graphs without running them.
    Check {
        #[arg(required = true)]
        graphs: Vec<PathBuf>,
        #[command(flatten)]
        overrides: Overrides,
        /// Load the plugins the graphs name (native code that runs when loaded; without this flag a
        /// graph with a `[plugins]` section is refused).
        #[arg(long)]
        plugins: bool,
    },
    /// Print a graph as Graphviz DOT, with each component's rate and the resampler on every link.
    Graph {
        graph: PathBuf,
        /// Load the plugins the graph names (native code that runs when loaded).
        #[arg(long)]
        plugins: bool,
    },
    /// List the component kinds available (built-in, and from the plugins named).
    List(PluginArgs),
    /// Describe one kind: its ports and params with defaults.
    Describe {
        kind: String,
        #[command(flatten)]
        plugins: PluginArgs,
    },
    /// Print the samples of a myoflow topic live (time stamp, sequence number, values).
    Echo(echo::EchoArgs),
    /// List the topics the running hosts of split graphs publish.
    Topics(topics::TopicsArgs),
    /// Identify a model from a recording: `myoflow fit armax RECORDING.csv …`.
    Fit(fit::FitArgs),
    /// Summarise a recording (`run --record`): per port, samples, rate, start, end and gaps.
    Inspect(inspect::InspectArgs),
    /// How often topics publish: rate from their stamps, arrival jitter, gaps (like `ros2 topic hz`).
    Hz(hz::HzArgs),
    /// Serve a split graph's topics, received over zenoh, live to Foxglove (its WebSocket protocol).
    View(view::ViewArgs),
    /// Print a shell completion script: `myoflow completions bash > ~/.local/share/bash-completion/completions/myoflow`.
    Completions { shell: clap_complete::Shell },
}

/// Runs the command; its exit status when it did not fail.
pub fn dispatch(cli: Cli) -> anyhow::Result<std::process::ExitCode> {
    let done = std::process::ExitCode::SUCCESS;
    myoflow_engine::component::outputs::allow_outputs_anywhere(cli.allow_any_output_path);
    let _ = OUT.set(cli.out.clone());
    match cli.command {
        Command::Run(args) => return run::run(args, cli.json),
        Command::Sweep(args) => sweep::sweep(&args, cli.json),
        Command::Check {
            graphs,
            plugins,
            overrides,
        } => check::check(&graphs, plugins, &overrides.set, cli.json),
        Command::Graph { graph, plugins } => dot::print(&graph, plugins),
        Command::List(plugins) => list::list(&plugins, cli.json),
        Command::Describe { kind, plugins } => describe::describe(&kind, &plugins, cli.json),
        Command::Echo(args) => echo::echo(args),
        Command::Topics(args) => topics::topics(args, cli.json),
        Command::Fit(args) => fit::fit(args),
        Command::Inspect(args) => inspect::inspect(&args, cli.json),
        Command::Hz(args) => hz::hz(args),
        Command::View(args) => view::view(args),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            clap_complete::generate(shell, &mut cmd, "myoflow", &mut std::io::stdout());
            Ok(())
        }
    }
    .map(|()| done)
}

/// Plugin libraries to load for `list` and `describe`.
#[derive(Debug, clap::Args)]
pub struct PluginArgs {
    /// A plugin library: a path (`target/debug/libnotch.so`) or a name (`notch`, searched in
    /// MYOFLOW_PLUGIN_PATH, then the workspace's target/release and target/debug). Repeatable.
    #[arg(long = "plugin", value_name = "PATH|NAME")]
    pub plugins: Vec<String>,
    /// Also load the plugins named in this graph's `[plugins]` section.
    #[arg(long, value_name = "GRAPH")]
    pub graph: Option<PathBuf>,
}

/// The built-in registry plus the plugins `args` names. The plugins stay loaded while the registry
/// (or a component built from it) lives.
pub fn registry_with(
    args: &PluginArgs,
) -> anyhow::Result<(myoflow_engine::Registry, Vec<myoflow_engine::LoadedPlugin>)> {
    use myoflow_engine::{load_plugin, PluginRef, PluginSearch};
    let mut registry = registry();
    let mut loaded = Vec::new();
    let here = std::env::current_dir()?;
    let search = PluginSearch::from_env(&here);
    for arg in &args.plugins {
        let file = search.resolve(&PluginRef::from_arg(arg), &here)?;
        loaded.push(load_plugin(&file, &mut registry)?);
    }
    if let Some(graph) = &args.graph {
        let more = myoflow_engine::plugin::load_graph_plugins(graph, &mut registry)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        loaded.extend(more);
    }
    Ok((registry, loaded))
}

/// Validates the graph with `overrides` applied, loading the plugins it names into `registry` first
/// when `plugins` is set; without it a graph that names plugins is refused (a graph with plugins is
/// code).
pub fn load_graph(
    path: &std::path::Path,
    registry: &mut myoflow_engine::Registry,
    plugins: bool,
    overrides: &[myoflow_engine::graph::ParamOverride],
) -> anyhow::Result<(myoflow_engine::Graph, Vec<myoflow_engine::LoadedPlugin>)> {
    myoflow_engine::component::outputs::set_output_dir(&output_dir_for(path));
    myoflow_engine::plugin::load_file_as_asked(path, registry, plugins, overrides)
        .map_err(|e| anyhow::anyhow!("{e}"))
}

/// The registry `myoflow` works with: every built-in kind, and `python.component` (which, in a build
/// without the `python` feature, refuses saying how to get it).
pub fn registry() -> myoflow_engine::Registry {
    let mut registry = myoflow_components::builtin_registry();
    myoflow_components_python::register(&mut registry)
        .expect("`python.component` is a valid kind name that no built-in kind has");
    registry
}
