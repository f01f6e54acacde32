//! What a `python.component` step costs, and the share of a core it takes, at 1 kHz and 2 kHz:
//!
//!     source target/pyenv/bin/activate   # numpy and scipy (`.ci/run` makes this environment)
//!     cargo bench -p myoflow-components-python --features python --bench python_overhead
//!
//! Each case is a graph of 4 s: a `source.signal` sine of C channels on the main scheduler thread
//! feeding both a Python component (on its own thread, as by default) and, beside it, the built-in
//! `math.gain` of the same width. It runs twice. In sim clock (as fast as it goes; the engine times every
//! 8th step) the table gives the Python step's median, p99 and mean — everything `step` costs: taking
//! the GIL, copying the inputs into the numpy arrays, the call, copying the outputs back — the share of
//! one core that is at the rate (p50 × rate: an unloaded core; mean × rate: this run's, preemptions
//! included), and `math.gain`'s mean for scale. In wall clock (real
//! time, every step timed) it gives the Python component's overruns (steps that ended after the next
//! tick was due) and the p99 lateness of both components' ticks: on a loaded machine these show the
//! machine as much as Python. Cases: an empty `step` (1 channel in and out, `pass`);
//! 16 channels through numpy (`np.multiply(x, k, out=y)`); 16 channels through scipy's `sosfilt` with
//! its state kept (a 2nd-order Butterworth low-pass: the graphs/python/envelope.py design).

use std::path::{Path, PathBuf};

use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, RunReport, Runtime, Span};

const SECONDS: u64 = 4;

struct Case {
    name: &'static str,
    channels: usize,
    class: &'static str,
}

const CASES: &[Case] = &[
    Case {
        name: "empty step (1 ch)",
        channels: 1,
        class: "Empty",
    },
    Case {
        name: "16 ch, numpy multiply",
        channels: 16,
        class: "Gain",
    },
    Case {
        name: "16 ch, scipy sosfilt",
        channels: 16,
        class: "Sosfilt",
    },
];

const CLASSES: &str = r#"
import numpy as np
from scipy import signal

def _ports(params, rate_hz):
    n = params["channels"]
    return {"inputs": {"x": n}, "outputs": {"y": n}}

class Empty:
    ports = staticmethod(_ports)
    def __init__(self, params, rate_hz):
        pass
    def step(self, t, inputs, outputs):
        pass

class Gain:
    ports = staticmethod(_ports)
    def __init__(self, params, rate_hz):
        self.k = 2.0
    def step(self, t, inputs, outputs):
        np.multiply(inputs["x"], self.k, out=outputs["y"])

class Sosfilt:
    ports = staticmethod(_ports)
    def __init__(self, params, rate_hz):
        self.sos = signal.butter(2, 5.0, fs=rate_hz, output="sos")
        self.zi = np.zeros((self.sos.shape[0], 2, params["channels"]))
        self.block = np.zeros((1, params["channels"]))
    def step(self, t, inputs, outputs):
        self.block[0] = inputs["x"]
        y, self.zi = signal.sosfilt(self.sos, self.block, axis=0, zi=self.zi)
        outputs["y"][:] = y[0]
"#;

fn graph(case: &Case, rate_hz: u64) -> String {
    let c = case.channels;
    format!(
        r#"[graph]
name = "python_overhead"
duration = "{SECONDS} s"

[components.src]
kind = "source.signal"
rate = "{rate_hz} Hz"
params = {{ waveform = "sine", channels = {c}, amplitude = 1.0, frequency_hz = 10.0 }}

[components.py]
kind = "python.component"
rate = "{rate_hz} Hz"
params = {{ file = "classes.py", class = "{class}", params = {{ channels = {c} }} }}
inputs.x = "src.out"

[components.rust]
kind = "math.gain"
rate = "{rate_hz} Hz"
params = {{ channels = {c}, gain = 2.0 }}
inputs.in = "src.out"
"#,
        class = case.class
    )
}

fn dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("python_overhead");
    std::fs::create_dir_all(&dir).expect("create the bench folder");
    std::fs::write(dir.join("classes.py"), CLASSES).expect("write the classes");
    dir
}

fn run(rt: Runtime, clock: ClockMode) -> RunReport {
    rt.run(RunOptions {
        clock,
        duration: Some(Span::from_secs(SECONDS)),
    })
    .unwrap_or_else(|e| panic!("{e}"))
}

fn main() {
    let dir = dir();
    let mut registry = myoflow_components::builtin_registry();
    myoflow_components_python::register(&mut registry).expect("register python.component");
    println!(
        "| case | rate | Python step p50 / p99 / mean (µs) | share of a core at p50 / mean | `math.gain` mean (µs) | wall clock: Python overruns, late p99 Python / Rust (µs) |"
    );
    println!("|---|---|---|---|---|---|");
    for case in CASES {
        for rate_hz in [1000, 2000] {
            let text = graph(case, rate_hz);
            let graph = load_str(&text, &dir.join("bench.toml"), &registry)
                .unwrap_or_else(|e| panic!("{e}"));
            let plan = Plan::from_graph(&graph).expect("plan");
            let build = || Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
            let sim = run(build(), ClockMode::Sim);
            let wall = run(build(), ClockMode::Wall);
            let of = |r: &RunReport, id: &str| {
                r.components.iter().find(|c| c.id == id).expect(id).clone()
            };
            let (py, rust) = (of(&sim, "py"), of(&sim, "rust"));
            let (wall_py, wall_rust) = (of(&wall, "py"), of(&wall, "rust"));
            let us = |ns: f64| ns / 1000.0;
            println!(
                "| {} | {} kHz | {:.1} / {:.1} / {:.1} | {:.1} % / {:.1} % | {:.2} | {} of {}, {:.0} / {:.0} |",
                case.name,
                rate_hz / 1000,
                us(py.step_ns.p50 as f64),
                us(py.step_ns.p99 as f64),
                us(py.step_ns.mean),
                100.0 * py.step_ns.p50 as f64 * 1e-9 * rate_hz as f64,
                100.0 * py.step_ns.mean * 1e-9 * rate_hz as f64,
                us(rust.step_ns.mean),
                wall_py.overruns,
                wall_py.steps,
                us(wall_py.lateness_ns.p99 as f64),
                us(wall_rust.lateness_ns.p99 as f64),
            );
        }
    }
}
