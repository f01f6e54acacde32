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

/// The shipped graph's text, writing under `out`, a folder of the test's own (tests run at once).
fn graph_text(out: &str) -> String {
    std::fs::read_to_string("graphs/python_component.toml")
        .unwrap()
        .replace("{out}", &format!("../out/{out}"))
}

fn graph() -> myoflow_engine::Graph {
    let path = Path::new("graphs/python_component.toml");
    load_str(&graph_text("python_component_test"), path, &registry())
        .unwrap_or_else(|e| panic!("{e}"))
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

/// A component of `BlockEnvelope` (graphs/python/envelope.py) at 20 Hz, fed the same 200 Hz samples
/// through a window input.
const BLOCK_ENVELOPE: &str = r#"
[components.envelope_block]
kind = "python.component"
rate = "20 Hz"
inputs = { in = "rectified.out" }
[components.envelope_block.params]
file = "python/envelope.py"
class = "BlockEnvelope"
params = { order = 2, cutoff_hz = 5.0, channels = 8, input_rate_hz = 200.0 }
"#;

#[test]
fn a_python_block_filter_on_a_window_input_sees_every_sample_in_order() {
    let path = Path::new("graphs/python_component.toml");
    let text = graph_text("python_component_block_test") + BLOCK_ENVELOPE;
    let graph = load_str(&text, path, &registry()).unwrap_or_else(|e| panic!("{e}"));
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    let rust = rt.tap("envelope.out").unwrap();
    let block = rt.tap("envelope_block.out").unwrap();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let (rust, block) = (rust.samples(), block.samples());
    assert_eq!(block.len(), 50, "2.5 s at 20 Hz");
    let mut worst: f64 = 0.0;
    for (t, b) in &block {
        // Each block ends at its tick's own stamp, so its last value is the per-sample filter's there.
        let (_, r) = rust
            .iter()
            .find(|(tr, _)| tr == t)
            .unwrap_or_else(|| panic!("filter.butterworth published nothing at {t}"));
        for (x, y) in r.iter().zip(b) {
            worst = worst.max((x - y).abs());
        }
    }
    println!(
        "largest |block - rust| = {worst:e} counts over {} blocks",
        block.len()
    );
    assert!(
        worst <= AGREEMENT,
        "the block filter differs by {worst:e} from filter.butterworth"
    );
}
