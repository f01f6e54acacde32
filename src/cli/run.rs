use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use myoflow_engine::transport::zenoh::{HostOptions, ZenohHost};
use myoflow_engine::{ClockMode, Plan, RunOptions, RunReport, Runtime, Span, WallLimits};

use super::progress::ProgressLine;
use super::written::Snapshot;
use super::{json, signals};

/// The exit status of a wall-clock run that fell behind its `--max-overruns` or `--max-lateness`.
pub const EXIT_MISSED_DEADLINES: u8 = 3;
/// The exit status of a host of a split graph that lost another host or refused frames.
pub const EXIT_NETWORK_ALARM: u8 = 4;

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
    /// Run only this host's components of a split graph (`[hosts.NAME]`), linked to the other hosts
    /// over zenoh. Without it the whole graph runs in this process, with no network.
    #[arg(long, value_name = "NAME")]
    pub host: Option<String>,
    /// With --host: how long to wait for the other hosts to start.
    #[arg(long, default_value = "60 s", value_name = "SPAN")]
    pub start_timeout: Span,
    #[command(flatten)]
    pub overrides: super::Overrides,
    /// Wall clock: the share of any component's steps, in percent, that may overrun their period
    /// before the run is called late (exit status 3).
    #[arg(long, default_value_t = 1.0, value_name = "PERCENT", value_parser = percent)]
    pub max_overruns: f64,
    /// Wall clock: the largest lateness of any tick before the run is called late (exit status 3).
    #[arg(long, default_value = "10 ms", value_name = "SPAN")]
    pub max_lateness: Span,
    /// Record every output port of the components this process runs to an MCAP file, each sample
    /// with its exact stamp (`source.replay` plays it back; `myoflow inspect` summarises it).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Wall clock: run the scheduler threads with SCHED_FIFO at this priority (1–99), each pinned to
    /// a CPU, memory locked, waiting by absolute-time sleeps instead of spinning. Needs root,
    /// CAP_SYS_NICE + CAP_IPC_LOCK, or rtprio/memlock limits (the run says so when refused).
    #[arg(long, value_name = "PRIORITY", value_parser = clap::value_parser!(i32).range(1..=99))]
    pub realtime: Option<i32>,
    /// Serve the output ports of the components this process runs live to Foxglove (its WebSocket
    /// protocol) on ADDR while the graph runs (default 127.0.0.1:8765; put it after the graph, or
    /// write `--view=ADDR`). A slow viewer loses samples, counted; it never slows the run.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = super::view::DEFAULT_ADDR)]
    pub view: Option<std::net::SocketAddr>,
    /// With --record: only these components or ports (`subject`, `subject.emg`), comma-separated.
    #[arg(long, value_name = "LIST", value_delimiter = ',', requires = "record")]
    pub record_only: Vec<String>,
}

fn percent(s: &str) -> Result<f64, String> {
    match s.trim().trim_end_matches('%').trim().parse::<f64>() {
        Ok(p) if (0.0..=100.0).contains(&p) => Ok(p),
        _ => Err(format!("`{s}` is not a percentage from 0 to 100")),
    }
}

/// Opens host `name`'s zenoh session and builds its part of the graph.
fn build_host(
    graph: &myoflow_engine::Graph,
    plan: &Plan,
    args: &RunArgs,
    name: &str,
) -> anyhow::Result<(Runtime, ZenohHost)> {
    if graph.host(name).is_none() {
        let hosts: Vec<String> = graph
            .hosts
            .iter()
            .map(|h| format!("`{}`", h.name))
            .collect();
        anyhow::bail!(
            "{}: the graph has no host `{name}`; its hosts are {}",
            args.graph.display(),
            if hosts.is_empty() {
                "none (it has no `[hosts.NAME]` tables)".into()
            } else {
                hosts.join(", ")
            }
        );
    }
    let options = HostOptions {
        start_timeout: args.start_timeout.as_std(),
        ..HostOptions::default()
    };
    let host = ZenohHost::open(graph, name, options)?;
    let runtime = Runtime::build_for_host(graph, plan, args.seed, name, Box::new(host.clone()))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((runtime, host))
}

/// Runs the graph; the exit status says how it ended: 0 done, 3 a wall-clock run that missed its
/// deadlines, 4 a host of a split graph that lost another host or refused frames, 128 + the signal's number when stopped by Ctrl-C (130) or SIGTERM (143) — after every
/// file is written and the summary printed.
pub fn run(args: RunArgs, as_json: bool) -> anyhow::Result<ExitCode> {
    myoflow_engine::component::outputs::set_results_on_stdout(!as_json);
    let mut registry = super::registry();
    let (graph, _plugins) =
        super::load_graph(&args.graph, &mut registry, true, &args.overrides.set)?;
    if args.duration.is_none() && graph.duration.is_none() && args.clock == ClockMode::Sim {
        anyhow::bail!(
            "{}: the graph sets no `duration` and a simulated run would never end; pass --duration \"10 s\"",
            args.graph.display()
        );
    }
    super::check::hosts(&graph)?;
    let plan = Plan::from_graph(&graph)?;
    let (runtime, host) = match &args.host {
        Some(name) => {
            let (runtime, host) = build_host(&graph, &plan, &args, name)?;
            (runtime, Some(host))
        }
        None => {
            let runtime =
                Runtime::build(&graph, &plan, args.seed).map_err(|e| anyhow::anyhow!("{e}"))?;
            (runtime, None)
        }
    };
    let mut runtime = runtime;
    if let Some(priority) = args.realtime {
        myoflow_engine::runtime::lock_memory().map_err(|e| anyhow::anyhow!("--realtime: {e}"))?;
        runtime.set_realtime(myoflow_engine::runtime::Realtime {
            priority,
            pin: true,
        });
    }
    let recorder = match &args.record {
        Some(path) => Some(super::record::start(
            path,
            &graph,
            &mut runtime,
            args.host.as_deref(),
            args.clock,
            args.seed.unwrap_or(graph.seed),
            &args.record_only,
        )?),
        None => None,
    };
    let before = Snapshot::of_outputs(&args.record.iter().cloned().collect::<Vec<_>>());
    let viewer = match args.view {
        Some(addr) => Some(super::view::serve_run(
            addr,
            &graph,
            &mut runtime,
            args.host.as_deref(),
            args.clock,
        )?),
        None => None,
    };
    let received = signals::watch(runtime.stop_handle())?;
    let line = ProgressLine::start(
        runtime.progress(),
        args.duration.or(graph.duration),
        args.clock == ClockMode::Wall,
        !as_json,
    );
    let report = runtime
        .run(RunOptions {
            clock: args.clock,
            duration: args.duration,
        })
        // As text now: an error from a plugin component must not outlive the plugin's library.
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| format!("running {}", args.graph.display()));
    drop(line);
    let report = report?;
    let recording = recorder.map(|r| r.finish()).transpose()?;
    let after = Snapshot::of_outputs(&args.record.iter().cloned().collect::<Vec<_>>());
    let files = before.changed_in(&after);
    if !as_json {
        print!("{}", report.table());
        if let Some(r) = &recording {
            println!(
                "recorded {} samples to {} ({:.1} MB){}",
                r.samples,
                r.path.display(),
                r.bytes as f64 / 1e6,
                if r.dropped > 0 {
                    format!("; {} samples dropped: the disk did not keep up", r.dropped)
                } else {
                    String::new()
                }
            );
        }
        print_files(&files);
    }
    let served = viewer.map(|v| v.finish());
    if let Some(served) = served.as_ref().filter(|_| !as_json) {
        println!("{served}");
    }
    let alarms = host.map(|host| {
        if !as_json {
            print!("{}", host.summary());
        }
        host.alarms()
    });
    let code = verdict(&report, &args, received.signal());
    if as_json {
        let mut doc = json::report(&report);
        doc["files"] = serde_json::json!(files);
        doc["tables"] = json::tables(&files);
        doc["recording"] = match &recording {
            Some(r) => serde_json::json!({
                "path": r.path, "samples": r.samples, "dropped": r.dropped, "bytes": r.bytes,
            }),
            None => serde_json::Value::Null,
        };
        doc["alarms"] = serde_json::json!(alarms.clone().unwrap_or_default());
        doc["live_view"] = serde_json::json!(served.as_ref().map(|s| s.to_string()));
        json::print(&doc);
    }
    match alarms.filter(|a| !a.is_empty()) {
        Some(alarms) if code == ExitCode::SUCCESS => {
            for alarm in &alarms {
                eprintln!("{}: {alarm}", args.graph.display());
            }
            eprintln!(
                "{}: the network misbehaved during the run (see above)",
                args.graph.display()
            );
            if args.clock == ClockMode::Sim {
                // A sim-clock link whose producer is lost (or whose frames were refused) goes on
                // without the samples it would have waited for.
                eprintln!(
                    "{}: this simulated run is not deterministic: its results may differ from a one-process run of the same graph and seed",
                    args.graph.display()
                );
            }
            Ok(ExitCode::from(EXIT_NETWORK_ALARM))
        }
        _ => Ok(code),
    }
}

/// The exit status of a finished run, with what went wrong on stderr.
fn verdict(report: &RunReport, args: &RunArgs, signal: Option<i32>) -> ExitCode {
    if let Some(sig) = signal.filter(|_| report.stopped_early) {
        eprintln!(
            "{}: stopped by signal {sig} before the end; every component was stopped and its files written",
            args.graph.display()
        );
        return ExitCode::from(signals::exit_code(sig));
    }
    let limits = WallLimits {
        max_overrun_share: args.max_overruns / 100.0,
        max_lateness: args.max_lateness,
    };
    let missed = report.missed(&limits);
    for line in &missed {
        eprintln!("{}: {line}", args.graph.display());
    }
    if missed.is_empty() {
        ExitCode::SUCCESS
    } else {
        eprintln!("{}: the wall-clock run fell behind real time (see above; --max-overruns and --max-lateness set the limits)", args.graph.display());
        ExitCode::from(EXIT_MISSED_DEADLINES)
    }
}

/// The files the run wrote, one per line under a count.
fn print_files(files: &[std::path::PathBuf]) {
    if files.is_empty() {
        return;
    }
    println!(
        "wrote {} file{}:",
        files.len(),
        if files.len() == 1 { "" } else { "s" }
    );
    let here = std::env::current_dir().unwrap_or_default();
    for f in files {
        println!("  {}", f.strip_prefix(&here).unwrap_or(f).display());
    }
}
