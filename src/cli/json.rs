//! `--json`: what the commands print for scripts, one JSON document on standard output.

use std::path::PathBuf;

use myoflow_engine::runtime::ComponentReport;
use myoflow_engine::{ClockMode, Percentiles, RunReport};
use serde_json::{json, Value};

use super::written::markdown_tables;

/// Prints `value` as the command's one JSON document.
pub fn print(value: &Value) {
    println!(
        "{}",
        serde_json::to_string_pretty(value).unwrap_or_else(|_| "null".into())
    );
}

fn percentiles(p: &Percentiles) -> Value {
    json!({ "mean": p.mean, "p50": p.p50, "p99": p.p99, "max": p.max })
}

fn component(c: &ComponentReport, wall: bool) -> Value {
    let mut v = json!({
        "id": c.id,
        "kind": c.kind,
        "rate_hz": c.rate.as_hz_f64(),
        "thread": c.thread,
        "steps": c.steps,
        "step_ns": percentiles(&c.step_ns),
        "rejected": c.rejected,
        "lost": c.lost,
        "out_of_order": c.out_of_order,
    });
    if wall {
        v["lateness_ns"] = percentiles(&c.lateness_ns);
        v["overruns"] = json!(c.overruns);
    }
    v
}

/// The run's summary: timing per component.
pub fn report(r: &RunReport) -> Value {
    let wall = r.clock == ClockMode::Wall;
    json!({
        "graph": r.graph,
        "clock": if wall { "wall" } else { "sim" },
        "simulated_s": r.simulated.as_secs_f64(),
        "wall_s": r.wall.as_secs_f64(),
        "loop_wall_s": r.loop_wall.as_secs_f64(),
        "speedup": r.speedup(),
        "stopped_early": r.stopped_early,
        "components": r.components.iter().map(|c| component(c, wall)).collect::<Vec<_>>(),
    })
}

/// The Markdown tables in the written `files` (`.md`), each with its file.
pub fn tables(files: &[PathBuf]) -> Value {
    let mut out = Vec::new();
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "md"))
    {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for t in markdown_tables(&text) {
            out.push(json!({ "file": f, "header": t.header, "rows": t.rows }));
        }
    }
    Value::Array(out)
}
