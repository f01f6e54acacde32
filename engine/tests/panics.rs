//! A panic in one scheduler thread stops every thread: the others end at their next tick, every
//! component's `stop` still runs (drivers reach their safe state), and the run is an error naming
//! the component that panicked.

mod support;

use std::path::Path;

use myoflow_engine::{load_str, ClockMode, Plan, RunError, RunOptions, Runtime};

/// A day of simulated time: the other threads could not reach its end before the panic stops them.
fn graph(panic_in: &str, probe: &str) -> String {
    format!(
        r#"
[graph]
name = "panics"
duration = "24 h"

[components.boom]
kind = "test.panicky"
rate = "100 Hz"
group = "acquisition"
params = {{ panic_in = "{panic_in}" }}

[components.driver]
kind = "test.stop_probe"
rate = "1 kHz"
group = "robot"
params = {{ probe = "{probe}" }}

[components.logger]
kind = "test.stop_probe"
rate = "1 kHz"
params = {{ probe = "{probe}-main" }}
"#
    )
}

fn run(text: &str) -> Result<(), RunError> {
    let reg = support::registry();
    let g = load_str(text, Path::new("panics.toml"), &reg).unwrap();
    let plan = Plan::from_graph(&g).unwrap();
    assert_eq!(plan.groups.len(), 3, "main, acquisition and robot threads");
    let rt = Runtime::build(&g, &plan, None).unwrap();
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .map(|_| ())
}

fn assert_every_other_thread_stopped_early(probe: &str) {
    let day_at_1khz = 24 * 3600 * 1000;
    for name in [probe.to_string(), format!("{probe}-main")] {
        let ticks = support::probe_stopped(&name)
            .unwrap_or_else(|| panic!("`{name}`'s stop did not run after the panic"));
        assert!(
            ticks < day_at_1khz,
            "`{name}` ran to the end: {ticks} ticks"
        );
    }
}

#[test]
fn a_panic_in_a_step_stops_every_thread_and_names_the_component() {
    let err = run(&graph("step", "after-step-panic")).unwrap_err();
    assert!(matches!(err, RunError::Panicked { .. }), "{err}");
    assert_eq!(
        err.to_string(),
        "component `boom` (test.panicky) panicked at 0.000000 s: test.panicky panics in step; the graph was stopped"
    );
    assert_every_other_thread_stopped_early("after-step-panic");
}

#[test]
fn a_panic_in_a_start_stops_every_thread_before_it_runs() {
    let err = run(&graph("start", "after-start-panic")).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("test.panicky panics in start; the graph was stopped"),
        "{err}"
    );
    assert_every_other_thread_stopped_early("after-start-panic");
}

#[test]
fn a_panic_in_a_stop_still_lets_every_other_component_stop() {
    // The panic comes at the very end (24 h of simulated time would take too long at 1 kHz), so
    // this graph is a short one.
    let text = graph("stop", "after-stop-panic").replace("24 h", "50 ms");
    let err = run(&text).unwrap_err();
    assert!(
        err.to_string().contains("test.panicky panics in stop"),
        "{err}"
    );
    for name in ["after-stop-panic", "after-stop-panic-main"] {
        assert_eq!(support::probe_stopped(name), Some(50), "{name}");
    }
}
