use std::path::{Path, PathBuf};

use myoflow_engine::graph::ParamOverride;
use myoflow_engine::transport::zenoh::check_hosts;
use myoflow_engine::{runtime, Graph, Plan};

/// Validates every graph, reporting all errors before failing: loading checks the format, every
/// component's params at its rate (each kind's own checks) and every link; the hosts are checked for
/// zenoh; the plan sizes every link. Then every component is built once (and dropped, never started)
/// for what only construction can tell — a missing or malformed model or data file — without
/// assembling a runtime.
pub fn check(
    graphs: &[PathBuf],
    plugins: bool,
    overrides: &[ParamOverride],
    as_json: bool,
) -> anyhow::Result<()> {
    let mut failed = 0;
    let mut results = Vec::new();
    for path in graphs {
        match check_one(path, plugins, overrides) {
            Ok((g, p)) => {
                let threads = p.groups.len();
                if !as_json {
                    println!(
                        "{}: ok ({} components, {} links, {threads} scheduler thread{})",
                        path.display(),
                        g.components.len(),
                        g.links.len(),
                        if threads == 1 { "" } else { "s" }
                    );
                }
                results.push(serde_json::json!({
                    "graph": path, "ok": true, "name": g.name,
                    "components": g.components.len(), "links": g.links.len(), "threads": threads,
                }));
            }
            Err(e) => {
                failed += 1;
                eprintln!("{e}");
                results.push(
                    serde_json::json!({ "graph": path, "ok": false, "error": e.to_string() }),
                );
            }
        }
    }
    if as_json {
        super::json::print(&serde_json::Value::Array(results));
    }
    if failed > 0 {
        anyhow::bail!("{failed} of {} graph(s) failed validation", graphs.len());
    }
    Ok(())
}

fn check_one(
    path: &Path,
    plugins: bool,
    overrides: &[ParamOverride],
) -> anyhow::Result<(Graph, Plan)> {
    // A registry per graph: plugins one graph loads are not visible to the next.
    let mut registry = super::registry();
    let (graph, _plugins) = super::load_graph(path, &mut registry, plugins, overrides)?;
    hosts(&graph)?;
    let plan = Plan::from_graph(&graph)?;
    runtime::build_each_component(&graph).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((graph, plan))
}

/// The checks `run` and `check` share beyond loading: the hosts, for zenoh.
pub fn hosts(graph: &Graph) -> anyhow::Result<()> {
    check_hosts(graph).map_err(|e| anyhow::anyhow!("{e}"))
}
