//! `myoflow sweep GRAPH --vary comp.param=[a, b] --seeds 1..8`: every variant × seed run on all
//! cores (each a `myoflow run` of its own, writing under its own output directory), their tables
//! gathered into one table with mean and spread per column.

mod aggregate;
mod report;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::Context;
use myoflow_engine::graph::ParamOverride;
use myoflow_engine::Span;

use super::written::markdown_tables;
use aggregate::{RunResult, RunTable};

/// The most runs one sweep may ask for.
const MAX_RUNS: usize = 10_000;

#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The graph file.
    pub graph: PathBuf,
    /// A param given every variant, as for `run --set`. Repeatable.
    #[arg(long = "set", value_name = "COMPONENT.PARAM=VALUE")]
    pub set: Vec<ParamOverride>,
    /// A param to vary, its values as a TOML array: `--vary 'envelope.cutoff_hz=[4.0, 6.0]'`.
    /// Repeatable; the variants are every combination.
    #[arg(long = "vary", value_name = "COMPONENT.PARAM=[V1, V2, …]")]
    pub vary: Vec<ParamOverride>,
    /// The seeds each variant runs with: `1..8` (both ends included) or `1,3,5`.
    #[arg(long, default_value = "1", value_parser = seeds)]
    pub seeds: Seeds,
    /// How long each run lasts (default: the graph's `duration`).
    #[arg(long)]
    pub duration: Option<Span>,
    /// Runs at once (default: the number of CPUs).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// The seeds of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Seeds(pub Vec<u64>);

fn seeds(text: &str) -> Result<Seeds, String> {
    let bad = || format!("`{text}` is not seeds like `1..8` or `1,3,5`");
    let list: Vec<u64> = match text.split_once("..") {
        Some((a, b)) => {
            let (a, b): (u64, u64) = (
                a.trim().parse().map_err(|_| bad())?,
                b.trim().parse().map_err(|_| bad())?,
            );
            if b < a || b - a >= MAX_RUNS as u64 {
                return Err(format!("`{text}`: give a range of 1 to {MAX_RUNS} seeds"));
            }
            (a..=b).collect()
        }
        None => text
            .split(',')
            .map(|s| s.trim().parse().map_err(|_| bad()))
            .collect::<Result<_, _>>()?,
    };
    Ok(Seeds(list))
}

/// One variant: the `--set` arguments that make it, and how the table names it.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    pub sets: Vec<String>,
    pub label: String,
}

/// Every combination of the values of `vary` (one variant, unlabelled, without any).
fn variants(vary: &[ParamOverride]) -> anyhow::Result<Vec<Variant>> {
    let mut out = vec![Variant {
        sets: Vec::new(),
        label: String::new(),
    }];
    for v in vary {
        let toml::Value::Array(values) = &v.value else {
            anyhow::bail!(
                "--vary `{}`: give the values as a TOML array, `{}.{}=[1.0, 2.0]`",
                v.text,
                v.component,
                v.param
            );
        };
        if values.is_empty() {
            anyhow::bail!("--vary `{}` gives no values", v.text);
        }
        let mut next = Vec::with_capacity(out.len() * values.len());
        for base in &out {
            for value in values {
                let set = format!("{}.{}={}", v.component, v.param, value);
                let mut sets = base.sets.clone();
                sets.push(set.clone());
                let label = if base.label.is_empty() {
                    set
                } else {
                    format!("{}, {set}", base.label)
                };
                next.push(Variant { sets, label });
            }
        }
        if next.len() > MAX_RUNS {
            anyhow::bail!("--vary makes more than {MAX_RUNS} variants");
        }
        out = next;
    }
    Ok(out)
}

/// One run to do.
struct Job {
    variant: usize,
    seed: u64,
    out: PathBuf,
}

pub fn sweep(args: &SweepArgs, as_json: bool) -> anyhow::Result<()> {
    let variants = variants(&args.vary)?;
    let runs = variants.len() * args.seeds.0.len();
    if runs > MAX_RUNS {
        anyhow::bail!("{runs} runs asked for; a sweep does at most {MAX_RUNS}");
    }
    // Refuse a graph that does not load (with its location) before starting any run.
    let mut registry = super::registry();
    let sets: Vec<ParamOverride> = args.set.clone();
    super::load_graph(&args.graph, &mut registry, true, &sets)?;
    let dir = sweep_dir(&args.graph);
    let mut jobs = Vec::with_capacity(runs);
    for (k, _) in variants.iter().enumerate() {
        for &seed in &args.seeds.0 {
            let out = dir
                .join(format!("variant-{k}"))
                .join(format!("seed-{seed}"));
            jobs.push(Job {
                variant: k,
                seed,
                out,
            });
        }
    }
    let workers = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 64);
    let (results, failures) = run_all(args, &variants, &jobs, workers)?;
    let stats = aggregate::gather(&results);
    report::write(&dir, &variants, &stats, &failures, as_json)?;
    if !failures.is_empty() {
        anyhow::bail!("{} of {runs} runs failed (see above)", failures.len());
    }
    Ok(())
}

/// The directory a sweep writes under: `--out DIR`, or `out/<stem>-sweep`.
fn sweep_dir(graph: &Path) -> PathBuf {
    let dir = super::output_dir_for(graph);
    if super::out_given() {
        dir
    } else {
        let mut name = dir.file_name().unwrap_or_default().to_os_string();
        name.push("-sweep");
        dir.with_file_name(name)
    }
}

/// Runs `jobs` on `workers` threads; the results in job order, and the failures as text.
fn run_all(
    args: &SweepArgs,
    variants: &[Variant],
    jobs: &[Job],
    workers: usize,
) -> anyhow::Result<(Vec<RunResult>, Vec<String>)> {
    let exe = std::env::current_exe().context("finding the myoflow executable")?;
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, Result<RunResult, String>)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers.min(jobs.len()) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let result = run_one(&exe, args, &variants[job.variant], job);
                done.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((k, result));
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_by_key(|(k, _)| *k);
    let mut results = Vec::new();
    let mut failures = Vec::new();
    for (_, r) in done {
        match r {
            Ok(r) => results.push(r),
            Err(e) => {
                eprintln!("{e}");
                failures.push(e);
            }
        }
    }
    Ok((results, failures))
}

/// One `myoflow run` of the sweep, its tables read back from its JSON.
fn run_one(
    exe: &Path,
    args: &SweepArgs,
    variant: &Variant,
    job: &Job,
) -> Result<RunResult, String> {
    let mut cmd = Command::new(exe);
    cmd.arg("run").arg(&args.graph).arg("--json");
    cmd.arg("--seed").arg(job.seed.to_string());
    cmd.arg("--out").arg(&job.out);
    if let Some(d) = args.duration {
        cmd.arg("--duration").arg(format!("{} ns", d.as_nanos()));
    }
    for s in args
        .set
        .iter()
        .map(|s| s.text.clone())
        .chain(variant.sets.clone())
    {
        cmd.arg("--set").arg(s);
    }
    let what = format!(
        "variant {}{} seed {}",
        job.variant,
        if variant.label.is_empty() {
            String::new()
        } else {
            format!(" ({})", variant.label)
        },
        job.seed
    );
    let out = cmd
        .output()
        .map_err(|e| format!("{what}: cannot start: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last: Vec<&str> = err.lines().rev().take(4).collect();
        return Err(format!(
            "{what} failed ({}): {}",
            out.status,
            last.into_iter().rev().collect::<Vec<_>>().join(" / ")
        ));
    }
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("{what}: its --json output does not parse: {e}"))?;
    Ok(RunResult {
        variant: job.variant,
        seed: job.seed,
        tables: tables_of(&doc),
    })
}

/// The tables of a run's JSON, each with its file's name and index.
fn tables_of(doc: &serde_json::Value) -> Vec<RunTable> {
    let mut out: Vec<RunTable> = Vec::new();
    for f in doc["files"].as_array().into_iter().flatten() {
        let Some(path) = f.as_str().filter(|p| p.ends_with(".md")) else {
            continue;
        };
        let Ok(text) = std::fs::read_to_string(path) else {
            continue;
        };
        let file = Path::new(path)
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        for (index, table) in markdown_tables(&text).into_iter().enumerate() {
            out.push(RunTable {
                file: file.clone(),
                index,
                table,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_ranges_with_both_ends_or_lists() {
        assert_eq!(seeds("1..4").unwrap(), Seeds(vec![1, 2, 3, 4]));
        assert_eq!(seeds("3, 5,8").unwrap(), Seeds(vec![3, 5, 8]));
        assert!(seeds("4..1").is_err());
        assert!(seeds("1..100000").unwrap_err().contains("1 to 10000"));
        assert!(seeds("a").is_err());
    }

    #[test]
    fn variants_are_every_combination_of_the_varied_values() {
        let vary: Vec<ParamOverride> = ["lp.cutoff_hz=[4.0, 6.0]", "lp.order=[2, 4]"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let v = variants(&vary).unwrap();
        assert_eq!(v.len(), 4);
        assert_eq!(v[0].sets, ["lp.cutoff_hz=4.0", "lp.order=2"]);
        assert_eq!(v[3].label, "lp.cutoff_hz=6.0, lp.order=4");
        let not_a_list: ParamOverride = "lp.order=2".parse().unwrap();
        assert!(variants(&[not_a_list])
            .unwrap_err()
            .to_string()
            .contains("TOML array"));
        assert_eq!(variants(&[]).unwrap().len(), 1);
    }
}
