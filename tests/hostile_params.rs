//! Every built-in kind with hostile but parseable params — zero, negative, huge, NaN and infinite
//! numbers in every numeric param, one at a time — must be refused with an error when the graph loads,
//! or build and run cleanly: never a panic, never an abort.
//!
//! The starting params are each component's in the shipped graphs (`graphs/*.toml`) with every param
//! they leave out written out at its default (from the kind's params schema), and every kind's defaults
//! alone besides; each numeric value in them, nested or in a list, is replaced in turn. A component that loads is built and run for a few ticks with its inputs unfed (a
//! sub-graph harness of one component), writing any files it writes into a scratch directory.

use std::path::{Path, PathBuf};

use myoflow_engine::{GraphHarness, Rate, Registry, RunError, Span};

/// What replaces an integer, and what replaces a float.
const INTEGERS: [i64; 5] = [0, -1, 1_000_000_000, i64::MAX, i64::MIN];
const FLOATS: [f64; 9] = [
    0.0,
    -1.0,
    1e-300,
    1e308,
    -1e308,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e18,
];

/// Ticks each component that loads is run for.
const TICKS: u64 = 5;

/// A component of a shipped graph: where its params start from.
struct Base {
    graph: PathBuf,
    kind: String,
    rate: String,
    params: toml::Table,
}

/// Every param of a kind that has a default, at its default (from its params schema).
fn defaults(registry: &Registry, kind: &str) -> toml::Table {
    let schema = &registry.get(kind).expect("a registered kind").params_schema;
    let Some(props) = schema.get("properties").and_then(|p| p.as_object()) else {
        return toml::Table::new();
    };
    props
        .iter()
        .filter_map(|(name, p)| {
            let default = p.get("default").filter(|d| !d.is_null())?;
            let value = toml::Value::try_from(default.clone()).ok()?;
            Some((name.clone(), value))
        })
        .collect()
}

/// `given` over `defaults`, key by key.
fn over(defaults: &toml::Table, given: &toml::Table) -> toml::Table {
    let mut all = defaults.clone();
    all.extend(given.clone());
    all
}

/// Every component of every shipped graph that loads without plugins, and every kind at its defaults.
fn bases(registry: &Registry) -> Vec<Base> {
    let mut bases = Vec::new();
    let mut graphs: Vec<PathBuf> = std::fs::read_dir("graphs")
        .expect("graphs/ exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    graphs.sort();
    for graph in graphs {
        let text = std::fs::read_to_string(&graph).expect("a readable graph");
        let doc: toml::Table = toml::from_str(&text).expect("shipped graphs are TOML");
        let Some(components) = doc.get("components").and_then(|c| c.as_table()) else {
            continue;
        };
        for c in components.values() {
            let kind = c["kind"].as_str().expect("a kind").to_string();
            if registry.get(&kind).is_none() {
                continue; // a plugin's kind
            }
            bases.push(Base {
                graph: graph.clone(),
                kind,
                rate: c["rate"].as_str().expect("a rate").to_string(),
                params: c
                    .get("params")
                    .and_then(|p| p.as_table())
                    .cloned()
                    .unwrap_or_default(),
            });
        }
    }
    for entry in registry.kinds() {
        bases.push(Base {
            graph: PathBuf::from("graphs/defaults.toml"),
            kind: entry.kind.clone(),
            rate: "1 kHz".into(),
            params: defaults(registry, &entry.kind),
        });
    }
    bases
}

/// The paths to every number in `value` (keys and list indices), depth first.
fn numbers(value: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match value {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(path.clone()),
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(k.clone());
                numbers(v, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(format!("[{i}]"));
                numbers(v, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn at_mut<'a>(value: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
    path.iter()
        .fold(value, |v, step| match step.strip_prefix('[') {
            Some(i) => &mut v[i.trim_end_matches(']').parse::<usize>().expect("an index")],
            None => &mut v[step.as_str()],
        })
}

/// Kinds whose `path` is a file they read, not one they write.
const READS_PATH: [&str; 1] = ["source.csv_replay"];

/// The params of a `kind` with their output files moved into `scratch` and nothing printed.
fn quiet(kind: &str, params: &toml::Table, scratch: &Path) -> toml::Table {
    let mut p = params.clone();
    for (key, file) in [("path", "out.csv"), ("table_path", "table.md"), ("dir", "")] {
        if key == "path" && READS_PATH.contains(&kind) {
            continue;
        }
        if p.contains_key(key) {
            let to = scratch.join(file).to_string_lossy().into_owned();
            p.insert(key.into(), toml::Value::String(to));
        }
    }
    if p.contains_key("print") {
        p.insert("print".into(), toml::Value::Boolean(false));
    }
    p
}

/// The hostile variants of `params`: (a description, the params).
fn variants(params: &toml::Table) -> Vec<(String, toml::Table)> {
    let root = toml::Value::Table(params.clone());
    let mut paths = Vec::new();
    numbers(&root, &mut Vec::new(), &mut paths);
    let mut out = Vec::new();
    for path in paths {
        let mut replace = |new: toml::Value| {
            let mut v = root.clone();
            let label = format!("{} = {new}", path.join(".").replace(".[", "["));
            *at_mut(&mut v, &path) = new;
            if let toml::Value::Table(t) = v {
                out.push((label, t));
            }
        };
        if at_mut(&mut root.clone(), &path).is_integer() {
            INTEGERS
                .iter()
                .for_each(|&i| replace(toml::Value::Integer(i)));
        }
        FLOATS.iter().for_each(|&f| replace(toml::Value::Float(f)));
    }
    out
}

/// How one case went.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// Refused when loading or building, with this message.
    Refused(String),
    /// Built and ran (its run may have stopped with an error of its own).
    Ran,
}

/// Loads, builds and runs one component; `Err` says how it went wrong (a panic, contained or not).
fn try_one(base: &Base, params: &toml::Table, registry: &Registry) -> Result<Outcome, String> {
    // One inline table: nested tables and lists of tables stay inside the component's params.
    let inline = toml::Value::Table(params.clone()).to_string();
    let snippet = format!(
        "[components.x]\nkind = \"{}\"\nrate = \"{}\"\nparams = {inline}\n",
        base.kind, base.rate
    );
    let file = base.graph.with_file_name("hostile.toml");
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut h = match GraphHarness::from_toml_at(&snippet, &file, registry) {
            Ok(h) => h,
            Err(e) => return Ok(Outcome::Refused(e.to_string())),
        };
        let rate: Rate = base.rate.parse().expect("the base's rate loaded");
        match h
            .run_for(Span(rate.tick_time(TICKS).as_nanos()))
            .and_then(|()| h.finish())
        {
            Err(RunError::Panicked { message, .. }) => Err(format!("panicked: {message}")),
            _ => Ok(Outcome::Ran),
        }
    }));
    outcome.unwrap_or_else(|_| Err("a panic escaped the engine".into()))
}

#[test]
fn no_kind_panics_on_hostile_params() {
    let registry = myoflow_components::builtin_registry();
    // The components load as if in their shipped graph's directory (so model files resolve), and
    // write into a scratch directory outside it: allowed here, as `--allow-any-output-path` would.
    myoflow_engine::component::outputs::allow_outputs_anywhere(true);
    let scratch = std::env::temp_dir().join(format!("myoflow-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("a scratch directory");
    let (mut failures, mut cases, mut ran) = (Vec::new(), 0, 0);
    for mut base in bases(&registry) {
        if !base.graph.ends_with("defaults.toml") {
            // The shipped params load and run, also with every default written out (else the cases
            // start from the shipped params alone): each case changes one value of a valid start.
            let ran = |p: &toml::Table| try_one(&base, &quiet(&base.kind, p, &scratch), &registry);
            let full = over(&defaults(&registry, &base.kind), &base.params);
            assert_eq!(
                ran(&base.params),
                Ok(Outcome::Ran),
                "{} in {}",
                base.kind,
                base.graph.display()
            );
            if ran(&full) == Ok(Outcome::Ran) {
                base.params = full;
            }
        }
        for (label, params) in variants(&base.params) {
            cases += 1;
            match try_one(&base, &quiet(&base.kind, &params, &scratch), &registry) {
                Ok(Outcome::Ran) => ran += 1,
                Ok(Outcome::Refused(_)) => {}
                Err(why) => failures.push(format!(
                    "{} ({}): {label}: {why}",
                    base.kind,
                    base.graph.display()
                )),
            }
        }
    }
    std::fs::remove_dir_all(&scratch).ok();
    eprintln!("{cases} hostile cases, {ran} ran, the others refused");
    assert!(cases > 500, "only {cases} hostile cases were tried");
    // Many hostile values are harmless (a zero offset, a huge threshold): some cases must have run.
    assert!(ran > cases / 10, "only {ran} of {cases} cases ran");
    assert!(
        failures.is_empty(),
        "{} of {cases} cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
