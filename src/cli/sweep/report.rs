//! A sweep's summary: `sweep.md` (a table per table of the graph, `mean ± sd` per column and
//! variant) and `sweep.csv` (one line per variant, table, row and column: n, mean, sd, min, max,
//! and the values per seed).

use std::fmt::Write as _;
use std::path::Path;

use super::aggregate::Stat;
use super::Variant;

/// Writes the summary files into `dir` and prints the Markdown (or, with `as_json`, the stats).
pub fn write(
    dir: &Path,
    variants: &[Variant],
    stats: &[Stat],
    failures: &[String],
    as_json: bool,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let md = markdown(variants, stats, failures);
    let csv = csv(variants, stats)?;
    write_file(&dir.join("sweep.md"), md.as_bytes())?;
    write_file(&dir.join("sweep.csv"), &csv)?;
    if as_json {
        super::super::json::print(&json(variants, stats, failures, dir));
    } else {
        print!("{md}");
        println!(
            "wrote {} and {}",
            dir.join("sweep.md").display(),
            dir.join("sweep.csv").display()
        );
    }
    Ok(())
}

fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    myoflow_components::shared::files::write_atomically(path, bytes)
        .map_err(|e| anyhow::anyhow!("writing `{}`: {e}", path.display()))
}

fn label(variants: &[Variant], k: usize) -> String {
    match variants.get(k) {
        Some(v) if !v.label.is_empty() => v.label.clone(),
        _ => "(as in the graph)".into(),
    }
}

/// Significant enough for a table, whatever the magnitude.
fn num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.4}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v:.4e}")
    }
}

/// The Markdown summary: one table per (file, table), rows = variant × row key, columns the
/// numeric columns as `mean ± sd (n)`.
fn markdown(variants: &[Variant], stats: &[Stat], failures: &[String]) -> String {
    let mut s = String::from("# Sweep: mean ± sample standard deviation over the seeds (n runs)\n");
    let mut groups: Vec<(&str, usize)> = stats.iter().map(|t| (t.file.as_str(), t.index)).collect();
    groups.sort();
    groups.dedup();
    for (file, index) in groups {
        let of: Vec<&Stat> = stats
            .iter()
            .filter(|t| t.file == file && t.index == index)
            .collect();
        let mut columns: Vec<&str> = Vec::new();
        for t in &of {
            if !columns.contains(&t.column.as_str()) {
                columns.push(&t.column);
            }
        }
        let _ = writeln!(s, "\n## {file}, table {}\n", index + 1);
        let _ = writeln!(s, "| variant | row | {} |", columns.join(" | "));
        let _ = writeln!(s, "|---|---|{}", "---|".repeat(columns.len()));
        let mut rows: Vec<(usize, &Vec<String>)> = of.iter().map(|t| (t.variant, &t.key)).collect();
        rows.dedup();
        for (variant, key) in rows {
            let cells: Vec<String> = columns
                .iter()
                .map(|c| {
                    of.iter()
                        .find(|t| t.variant == variant && &t.key == key && t.column == *c)
                        .map_or("–".into(), |t| {
                            format!("{} ± {} ({})", num(t.mean()), num(t.sd()), t.n())
                        })
                })
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                label(variants, variant),
                key.join(" "),
                cells.join(" | ")
            );
        }
    }
    if !failures.is_empty() {
        let _ = writeln!(s, "\n{} runs failed:\n", failures.len());
        for f in failures {
            let _ = writeln!(s, "- {f}");
        }
    }
    s
}

fn csv(variants: &[Variant], stats: &[Stat]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "variant",
        "settings",
        "file",
        "table",
        "row",
        "column",
        "n",
        "mean",
        "sd",
        "min",
        "max",
        "seed:value",
    ])?;
    for t in stats {
        let values: Vec<String> = t
            .seeds
            .iter()
            .zip(&t.values)
            .map(|(seed, v)| format!("{seed}:{v}"))
            .collect();
        w.write_record([
            t.variant.to_string(),
            label(variants, t.variant),
            t.file.clone(),
            (t.index + 1).to_string(),
            t.key.join(" "),
            t.column.clone(),
            t.n().to_string(),
            t.mean().to_string(),
            t.sd().to_string(),
            t.min().to_string(),
            t.max().to_string(),
            values.join(" "),
        ])?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

fn json(
    variants: &[Variant],
    stats: &[Stat],
    failures: &[String],
    dir: &Path,
) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = stats
        .iter()
        .map(|t| {
            serde_json::json!({
                "variant": t.variant, "settings": variants.get(t.variant).map(|v| v.sets.clone()),
                "file": t.file, "table": t.index + 1, "row": t.key, "column": t.column,
                "n": t.n(), "mean": t.mean(), "sd": t.sd(), "min": t.min(), "max": t.max(),
                "values": t.values, "seeds": t.seeds,
            })
        })
        .collect();
    serde_json::json!({
        "stats": rows, "failures": failures,
        "files": [dir.join("sweep.md"), dir.join("sweep.csv")],
    })
}
