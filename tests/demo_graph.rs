//! The demo graph, end to end through the real built-in components.

use std::path::Path;

use myoflow_engine::{load_file, ClockMode, Plan, RunOptions, Runtime, Span};

/// Runs graphs/demo.toml for 2 s of simulated time and returns the bits of every envelope, RMS and arm
/// command sample, plus the run's report table.
fn run_demo(seed: Option<u64>) -> (Vec<u64>, String) {
    let registry = myoflow_components::builtin_registry();
    let graph = load_file(Path::new("graphs/demo.toml"), &registry).unwrap();
    let plan = Plan::from_graph(&graph).unwrap();
    let mut rt = Runtime::build(&graph, &plan, seed).unwrap();
    let taps = ["envelope.out", "rms.out", "arm_command.out"].map(|p| rt.tap(p).unwrap());
    let report = rt
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: Some(Span::from_secs(2)),
        })
        .unwrap();
    let bits = taps
        .iter()
        .flat_map(|t| t.samples())
        .map(|(_, v)| v[0].to_bits())
        .collect();
    (bits, report.table())
}

#[test]
fn the_demo_graph_is_deterministic_for_a_seed() {
    let (a, table) = run_demo(None);
    let (b, _) = run_demo(None);
    assert_eq!(a.len(), 800 + 800 + 800, "2 s at 400 Hz on three outputs");
    assert!(a == b, "two runs with the same seed differ");
    let (c, _) = run_demo(Some(99));
    assert!(a != c, "another seed gives other noise");
    assert!(
        table.contains("emg_noise") && table.contains("1 kHz"),
        "{table}"
    );
}

#[test]
fn every_example_graph_validates() {
    let registry = myoflow_components::builtin_registry();
    let mut checked = 0;
    for entry in std::fs::read_dir("graphs").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            // Graphs that load plugins, span hosts or run Python (which needs the `python` build) are
            // validated by their own tests.
            if text.contains("[plugins]")
                || text.contains("[hosts")
                || text.contains("\"python.component\"")
            {
                continue;
            }
            let graph = load_file(&path, &registry).unwrap_or_else(|e| panic!("{e}"));
            Plan::from_graph(&graph).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            checked += 1;
        }
    }
    assert!(checked >= 1);
}
