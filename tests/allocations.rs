//! Hot loops allocate nothing: once a graph has run for a while, its ticks allocate nothing until it
//! stops (a test without the harness: `harness = false` in the root `Cargo.toml`). The binary counts the heap allocations of the whole process while a probe component,
//! the graph's first, says so: from its first step at or after `arm_after_s` until its `stop` — which
//! comes before every other component's, so what sinks allocate to write their reports at the end is not
//! counted, nor is what a run allocates to start.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use myoflow_engine::{
    load_str, BuildEnv, BuildError, ClockMode, Component, ComponentError, ComponentKind,
    DeclareContext, Plan, RunOptions, Runtime, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

struct Counting;

static ARMED: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Arms the counter at its first step at or after `arm_after_s`, disarms it when it stops.
struct AllocationProbe {
    arm_after_s: f64,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct AllocationProbeParams {
    arm_after_s: f64,
}

impl ComponentKind for AllocationProbe {
    type Params = AllocationProbeParams;
    type Ports = ();
    const KIND: &'static str = "test.allocation_probe";
    const DOC: &'static str = "Counts the process's allocations from arm_after_s until it stops.";

    fn declare(p: &AllocationProbeParams, _cx: &mut DeclareContext<'_>) -> Result<(), BuildError> {
        if !p.arm_after_s.is_finite() {
            return Err(BuildError::param("arm_after_s", "must be finite"));
        }
        Ok(())
    }
    fn build(p: &AllocationProbeParams, _: (), _env: &BuildEnv) -> Result<Self, BuildError> {
        Ok(AllocationProbe {
            arm_after_s: p.arm_after_s,
        })
    }
}

impl Component for AllocationProbe {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        if ctx.now().as_secs_f64() >= self.arm_after_s {
            ARMED.store(true, Ordering::Relaxed);
        }
        Ok(())
    }
    fn stop(&mut self) -> Result<(), ComponentError> {
        ARMED.store(false, Ordering::Relaxed);
        Ok(())
    }
}

/// The allocations of the ticks of `graph` (a file of `graphs/`, with `edit` applied) after
/// `arm_after_s`, run in simulated time for its own duration.
fn allocations_after(graph: &str, edit: impl Fn(&str) -> String, arm_after_s: f64) -> u64 {
    let path = Path::new("graphs").join(graph);
    let text = edit(&std::fs::read_to_string(&path).expect("the graph exists"));
    allocations_of(&text, &path, arm_after_s)
}

/// The allocations of the ticks of the graph `text` (as if the file `path`) after `arm_after_s`.
fn allocations_of(text: &str, path: &Path, arm_after_s: f64) -> u64 {
    let first = text.find("[components.").expect("a component");
    let text = format!(
        "{}[components.probe]\nkind = \"test.allocation_probe\"\nrate = \"1 kHz\"\nparams = {{ arm_after_s = {arm_after_s} }}\n\n{}",
        &text[..first],
        &text[first..]
    );
    let mut registry = myoflow_components::builtin_registry();
    registry.register::<AllocationProbe>().unwrap();
    let graph = load_str(&text, path, &registry).unwrap_or_else(|e| panic!("{e}"));
    let plan = Plan::from_graph(&graph).unwrap();
    let rt = Runtime::build(&graph, &plan, None).unwrap_or_else(|e| panic!("{e}"));
    ALLOCATIONS.store(0, Ordering::Relaxed);
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(!ARMED.load(Ordering::Relaxed), "the probe stopped");
    ALLOCATIONS.load(Ordering::Relaxed)
}

/// The checks, one after the other in a plain `main` (no test harness, whose threads allocate as they
/// report): the demo (10 s: 1 kHz, 400 Hz and 30 Hz components, every resampling policy, a thread
/// group), then the EMG teleoperation experiment (77 s, 15 trials scored, figures drawn at the end,
/// not printing).
fn main() {
    let demo = allocations_after("demo.toml", |t| t.to_string(), 1.0);
    assert_eq!(demo, 0, "allocations in the demo's ticks after 1 s");
    let teleop = allocations_after(
        "emg_teleop.toml",
        |t| t.replace("print = true", "print = false"),
        1.0,
    );
    assert_eq!(teleop, 0, "allocations in the experiment's ticks after 1 s");
    let clik = allocations_after(
        "biomimetic_ik.toml",
        |t| {
            t.replace("print = true", "print = false")
                .replace("duration = \"48 s\"", "duration = \"2 s\"")
        },
        1.0,
    );
    assert_eq!(
        clik, 0,
        "allocations in the biomimetic CLIK's ticks after 1 s"
    );
    let recording = allocations_after(
        "emg_recording.toml",
        |t| t.replace("{out}", "../out/emg_recording_allocations"),
        0.5,
    );
    assert_eq!(
        recording, 0,
        "allocations in the real recording's ticks after 0.5 s"
    );
    let exo = exo_controller_allocations();
    assert_eq!(
        exo, 0,
        "allocations in the exoskeleton controller's ticks after 0.3 s"
    );
    println!("allocations: the demo's, the teleoperation experiment's and the biomimetic CLIK's ticks after 1 s, the real recording's after 0.5 s, and the exoskeleton controller's after 0.3 s, allocate nothing");
}

/// The exoskeleton's controller chain (issue 10) on `driver.exo_sim`: 16 EMG channels at 2 kHz
/// through eq. 1, eq. 2 with a neuro-fuzzy model, the F/T estimate, the mode switch, impedance
/// control and the safety monitor, 0.8 s of simulated time.
fn exo_controller_allocations() -> u64 {
    use myoflow_components::shared::kinematics::exo7::anthropometry::JOINT_RANGES_RAD;
    use myoflow_components::shared::muscle_model::anatomy::anatomical_weights;
    use myoflow_components::shared::neurofuzzy::file::NeuroFuzzyModel;
    use myoflow_components::shared::neurofuzzy::Modifier;
    let dir = std::env::temp_dir().join(format!("myoflow-allocations-{}", std::process::id()));
    let model = dir.join("neurofuzzy.toml");
    NeuroFuzzyModel {
        weights: anatomical_weights(),
        modifier: Modifier::grid(&[0, 1, 3, 4, 5], &[3, 2, 3, 2, 2], &JOINT_RANGES_RAD).unwrap(),
        fit: None,
    }
    .save(&model)
    .unwrap();
    let text = format!(
        r#"[graph]
name = "exo_controller"
duration = "0.8 s"

[components.emg]
kind = "source.signal"
rate = "2 kHz"
params = {{ waveform = "noise", channels = 16, mean = 0.0, std = 0.05 }}

[components.wearer]
kind = "source.signal"
rate = "1 kHz"
params = {{ waveform = "sine", channels = 7, amplitude = 0.5, frequency_hz = 1.0 }}

[components.rms]
kind = "filter.moving_rms"
rate = "1 kHz"
params = {{ window_samples = 400, channels = 16 }}
inputs.in = "emg.out"

[components.normalise]
kind = "filter.emg_normalize"
rate = "1 kHz"
params = {{ channels = 16, mvc = 0.3 }}
inputs.in = "rms.out"

[components.muscles]
kind = "estimator.muscle_torque"
rate = "1 kHz"
params = {{ model = {model:?} }}
inputs.features = "normalise.out"
inputs.posture = {{ from = "exo.angles", feedback = true }}

[components.sensed]
kind = "estimator.ft_torque"
rate = "1 kHz"
inputs.ft_forearm = {{ from = "exo.ft_forearm", feedback = true }}
inputs.ft_wrist = {{ from = "exo.ft_wrist", feedback = true }}
inputs.angles = {{ from = "exo.angles", feedback = true }}

[components.switch]
kind = "controller.mode_switch"
rate = "1 kHz"
inputs.features = "normalise.out"
inputs.emg_torque = "muscles.torque"
inputs.ft_torque = "sensed.torque"

[components.impedance]
kind = "controller.impedance"
rate = "1 kHz"
inputs.torque = "switch.torque"
inputs.angles = {{ from = "exo.angles", feedback = true }}
inputs.velocity = {{ from = "exo.velocity", feedback = true }}

[components.monitor]
kind = "controller.safety_monitor"
rate = "1 kHz"
inputs.command = "impedance.torque"
inputs.velocity = {{ from = "exo.velocity", feedback = true }}

[components.exo]
kind = "driver.exo_sim"
rate = "1 kHz"
inputs.torque = {{ from = "monitor.torque", max_age = "5 ms" }}
inputs.wearer_torque = "wearer.out"
"#,
        model = model.to_str().unwrap()
    );
    let n = allocations_of(&text, &dir.join("exo_controller.toml"), 0.3);
    let _ = std::fs::remove_dir_all(&dir);
    n
}
