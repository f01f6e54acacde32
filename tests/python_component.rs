//! `graphs/python_component.toml` as the README runs it (built with `--features python`, in the
//! virtual environment `.ci/run` makes): the Python envelope (scipy `butter(output="sos")` and `sosfilt`
//! with its state kept across steps) agrees with `filter.butterworth` on the same rectified EMG to
//! 1e-12, sample for sample, and runs on a scheduler thread of its own.

use std::path::Path;

use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, Runtime};

/// The largest difference the two envelopes may show, in counts (the envelopes reach about 10²).
const AGREEMENT: f64 = 1e-12;

fn registry() -> myoflow_engine::Registry {
    let mut registry = myoflow_components::builtin_registry();
    myoflow_components_python::register(&mut registry).unwrap();
    registry
}

fn graph() -> myoflow_engine::Graph {
    let path = Path::new("graphs/python_component.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("{out}", "../out/python_component_test");
    load_str(&text, path, &registry()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_python_envelope_agrees_with_filter_butterworth_to_1e_12() {
    let graph = graph();
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    let rust = rt.tap("envelope.out").unwrap();
    let python = rt.tap("envelope_py.out").unwrap();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let (rust, python) = (rust.samples(), python.samples());
    assert_eq!(rust.len(), 500, "2.5 s at 200 Hz");
    assert_eq!(python.len(), rust.len());
    let mut worst: (f64, usize) = (0.0, 0);
    let mut peak: f64 = 0.0;
    for (k, ((tr, r), (tp, p))) in rust.iter().zip(&python).enumerate() {
        assert_eq!(tr, tp, "sample {k}: the same stamps");
        for (a, b) in r.iter().zip(p) {
            peak = peak.max(a.abs());
            if (a - b).abs() > worst.0 {
                worst = ((a - b).abs(), k);
            }
        }
    }
    println!(
        "largest |python - rust| = {:e} counts at sample {} (envelope peak {peak:.1} counts)",
        worst.0, worst.1
    );
    assert!(peak > 1.0, "the envelope is not trivially zero: {peak}");
    assert!(
        worst.0 <= AGREEMENT,
        "the envelopes differ by {:e} at sample {}",
        worst.0,
        worst.1
    );
}

#[test]
fn the_python_component_runs_on_a_thread_of_its_own() {
    let plan = Plan::from_graph(&graph()).unwrap();
    let groups: Vec<Option<&str>> = plan.groups.iter().map(|g| g.name.as_deref()).collect();
    assert_eq!(groups, [None, Some("own:envelope_py")]);
}
