//! `python.component` through the engine's harness, with small classes written to a scratch folder.
//! Needs numpy in the embedded interpreter (the virtual environment `.ci/run` makes, active).

use std::path::{Path, PathBuf};

use myoflow_engine::{BuildEnv, Harness, InputLink, KindError, Rate, Time};

use super::PythonComponent;

/// A fresh folder holding `file` with `code`.
fn scratch(test: &str, file: &str, code: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("myoflow-python-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(file), code).unwrap();
    dir
}

fn harness_in(dir: &Path, params: &str, hz: u64) -> Result<Harness, KindError> {
    let mut env = BuildEnv::standalone("py", Rate::hz(hz).unwrap(), 0);
    env.base_dir = dir.to_path_buf();
    Harness::from_toml_in::<PythonComponent>(params, env)
}

const GAIN: &str = r#"
import numpy as np

class Gain:
    ports = {"inputs": {"x": 2}, "outputs": {"y": {"channels": ["left", "right"], "unit": "V"}}}

    def __init__(self, params, rate_hz):
        self.k = params["gain"]

    def step(self, t, inputs, outputs):
        outputs["y"][:] = self.k * inputs["x"]
"#;

#[test]
fn a_class_steps_over_numpy_arrays_of_its_declared_ports() {
    let dir = scratch("gain", "gain.py", GAIN);
    let mut h = harness_in(
        &dir,
        "file = \"gain.py\"\nclass = \"Gain\"\nparams = { gain = 2.5 }",
        100,
    )
    .unwrap();
    let rate = Rate::hz(100).unwrap();
    h.feed_rows("x", rate, &[[1.0, -2.0], [0.5, 4.0], [0.0, 1e-3]])
        .unwrap();
    h.run_ticks(3).unwrap();
    let y = h.output("y").unwrap();
    assert_eq!(
        y,
        vec![
            (Time::ZERO, vec![2.5, -5.0]),
            (rate.tick_time(1), vec![1.25, 10.0]),
            (rate.tick_time(2), vec![0.0, 2.5e-3]),
        ]
    );
}

#[test]
fn ports_may_depend_on_the_params_and_the_rate_and_be_typed_bool() {
    let code = r#"
class Threshold:
    @staticmethod
    def ports(params, rate_hz):
        n = params["channels"]
        return {"inputs": {"x": n},
                "outputs": {"above": {"width": n, "type": "bool"}, "rate": 1}}

    def __init__(self, params, rate_hz):
        self.level, self.rate_hz = params["level"], rate_hz

    def step(self, t, inputs, outputs):
        outputs["above"][:] = inputs["x"] > self.level
        outputs["rate"][0] = self.rate_hz
"#;
    let dir = scratch("threshold", "threshold.py", code);
    let mut h = harness_in(
        &dir,
        "file = \"threshold.py\"\nclass = \"Threshold\"\nparams = { channels = 3, level = 0.5 }",
        250,
    )
    .unwrap();
    h.feed("x", Time::ZERO, &[0.2, 0.7, 0.5]).unwrap();
    h.run_ticks(1).unwrap();
    assert_eq!(h.last("above").unwrap().unwrap(), vec![0.0, 1.0, 0.0]);
    assert_eq!(h.last("rate").unwrap().unwrap(), vec![250.0]);
}

#[test]
fn step_waits_for_the_inputs_first_sample_and_false_publishes_nothing() {
    let code = r#"
class EveryOther:
    ports = {"inputs": {"x": 1, "aux": {"width": 1, "optional": True}}, "outputs": {"y": 2}}

    def __init__(self, params, rate_hz):
        self.calls = 0

    def step(self, t, inputs, outputs):
        self.calls += 1
        outputs["y"][0] = self.calls
        outputs["y"][1] = 1.0 if inputs["aux"][0] != inputs["aux"][0] else 0.0  # NaN: none yet
        return self.calls % 2 == 1
"#;
    let dir = scratch("every_other", "every_other.py", code);
    let mut h = harness_in(
        &dir,
        "file = \"every_other.py\"\nclass = \"EveryOther\"",
        10,
    )
    .unwrap();
    let rate = Rate::hz(10).unwrap();
    h.feed("x", rate.tick_time(2), &[1.0]).unwrap();
    h.run_ticks(6).unwrap();
    // Ticks 0–1: no sample yet, step not called; from tick 2 on every other call publishes.
    assert_eq!(
        h.output("y").unwrap(),
        vec![
            (rate.tick_time(2), vec![1.0, 1.0]),
            (rate.tick_time(4), vec![3.0, 1.0]),
        ]
    );
}

#[test]
fn a_non_finite_output_is_dropped_and_counted_by_the_engine() {
    let code = r#"
class Nan:
    ports = {"outputs": {"y": 1}}
    def __init__(self, params, rate_hz):
        self.n = 0
    def step(self, t, inputs, outputs):
        self.n += 1
        outputs["y"][0] = float("nan") if self.n == 2 else self.n
"#;
    let dir = scratch("nan", "nan.py", code);
    let mut h = harness_in(&dir, "file = \"nan.py\"\nclass = \"Nan\"", 10).unwrap();
    h.run_ticks(3).unwrap();
    let y: Vec<f64> = h.output("y").unwrap().iter().map(|(_, v)| v[0]).collect();
    assert_eq!(y, vec![1.0, 3.0]);
    assert_eq!(h.rejected(), 1);
}

#[test]
fn an_exception_in_step_is_the_components_error_with_the_python_traceback() {
    let code = "class Boom:\n    ports = {'outputs': {'y': 1}}\n    def __init__(self, params, rate_hz):\n        pass\n    def step(self, t, inputs, outputs):\n        outputs['y'][0] = 1 / 0\n";
    let dir = scratch("boom", "boom.py", code);
    let mut h = harness_in(&dir, "file = \"boom.py\"\nclass = \"Boom\"", 10).unwrap();
    let err = h.run_ticks(1).unwrap_err().to_string();
    let file = dir.join("boom.py");
    assert!(
        err.contains("Python `Boom (boom.py).step` raised:\nTraceback (most recent call last):"),
        "{err}"
    );
    assert!(
        err.contains(&format!("File \"{}\", line 6, in step", file.display())),
        "{err}"
    );
    assert!(
        err.ends_with("ZeroDivisionError: division by zero"),
        "{err}"
    );
    assert!(
        !err.contains("myoflow python.component"),
        "no frames of myoflow's own: {err}"
    );
}

#[test]
fn an_exception_in_init_refuses_the_component_with_the_traceback() {
    let code = "class Picky:\n    ports = {}\n    def __init__(self, params, rate_hz):\n        raise ValueError(f'gain {params[\"gain\"]} is too large')\n    def step(self, t, inputs, outputs):\n        pass\n";
    let dir = scratch("picky", "picky.py", code);
    let err = harness_in(
        &dir,
        "file = \"picky.py\"\nclass = \"Picky\"\nparams = { gain = 9 }",
        10,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        err.starts_with(
            "Python raised while building `Picky (picky.py)` (its `__init__`):\nTraceback"
        ),
        "{err}"
    );
    assert!(err.contains("line 4, in __init__"), "{err}");
    assert!(err.ends_with("ValueError: gain 9 is too large"), "{err}");
}

#[test]
fn a_missing_file_or_class_is_refused_at_its_param() {
    let dir = scratch("missing", "gain.py", GAIN);
    let err = harness_in(&dir, "file = \"nope.py\"\nclass = \"Gain\"", 10)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.starts_with(&format!(
            "param `file` names `{}`, which cannot be read:",
            dir.join("nope.py").display()
        )),
        "{err}"
    );
    let err = harness_in(&dir, "file = \"gain.py\"\nclass = \"Gian\"", 10)
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        err,
        format!(
            "param `class` is `Gian`, which `{}` does not define; it defines the classes `Gain`",
            dir.join("gain.py").display()
        )
    );
}

#[test]
fn a_port_spec_it_cannot_read_is_refused_at_the_line_that_declares_it() {
    let code = "import numpy\n\nclass Typo:\n    @staticmethod\n    def ports(params, rate_hz):\n        return {'inputs': {'x': {'widht': 2}}}\n    def step(self, t, inputs, outputs):\n        pass\n";
    let dir = scratch("typo", "typo.py", code);
    let err = harness_in(&dir, "file = \"typo.py\"\nclass = \"Typo\"", 10)
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        err,
        format!(
            "{}:4: `Typo.ports` input `x`: unknown field `widht`, expected one of `width`, `type`, \
             `optional`, `window`, `doc`",
            dir.join("typo.py").display()
        )
    );
    let code = "class NoStep:\n    ports = {'outputs': {'y': 1}}\n    def __init__(self, params, rate_hz):\n        pass\n";
    let dir = scratch("nostep", "nostep.py", code);
    let err = harness_in(&dir, "file = \"nostep.py\"\nclass = \"NoStep\"", 10)
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        err,
        format!(
            "{}:1: `NoStep.step` has no `step(self, t, inputs, outputs)` method",
            dir.join("nostep.py").display()
        )
    );
}

#[test]
fn start_and_stop_run_once_around_the_ticks() {
    let code = r#"
class Life:
    ports = {"outputs": {"y": 1}}
    def __init__(self, params, rate_hz):
        self.log, self.path = [], params["log"]
    def start(self):
        self.log.append("start")
    def step(self, t, inputs, outputs):
        self.log.append(f"step {t:.1f}")
    def stop(self):
        self.log.append("stop")
        with open(self.path, "w") as f:
            f.write(",".join(self.log))
"#;
    let dir = scratch("life", "life.py", code);
    let log = dir.join("log.txt");
    let params = format!(
        "file = \"life.py\"\nclass = \"Life\"\nparams = {{ log = {:?} }}",
        log.display().to_string()
    );
    let mut h = harness_in(&dir, &params, 10).unwrap();
    h.run_ticks(2).unwrap();
    h.finish().unwrap();
    assert_eq!(
        std::fs::read_to_string(log).unwrap(),
        "start,step 0.0,step 0.1,stop"
    );
}

const BLOCK_MEAN: &str = r#"
class BlockMean:
    ports = {"inputs": {"x": {"width": 2, "window": True}}, "outputs": {"mean": 2, "n": 1, "last_t": 1}}

    def __init__(self, params, rate_hz):
        pass

    def step(self, t, inputs, outputs):
        block, stamps = inputs["x"], inputs["x.t"]
        assert block.shape == (len(stamps), 2), block.shape
        assert not block.flags.writeable and not stamps.flags.writeable
        outputs["n"][0] = len(stamps)
        if len(stamps):
            outputs["mean"][:] = block.mean(axis=0)
            outputs["last_t"][0] = stamps[-1]
"#;

#[test]
fn a_window_input_hands_step_every_sample_since_the_last_tick_with_its_stamps() {
    let dir = scratch("window", "block.py", BLOCK_MEAN);
    let mut h = harness_in(&dir, "file = \"block.py\"\nclass = \"BlockMean\"", 100).unwrap();
    let fast = Rate::hz(1000).unwrap();
    // The link's producer rate sizes the block, as the engine does for a graph's link.
    let link = InputLink {
        producer_rate: fast,
        policy: None,
        max_age: None,
    };
    h.link("x", link).unwrap();
    let rows: Vec<[f64; 2]> = (0..30).map(|k| [k as f64, -2.0 * k as f64]).collect();
    h.feed_rows("x", fast, &rows).unwrap();
    h.run_ticks(3).unwrap();
    let values = |port: &str| -> Vec<Vec<f64>> {
        h.output(port)
            .unwrap()
            .into_iter()
            .map(|(_, v)| v)
            .collect()
    };
    // Tick 0 (t = 0) sees the sample stamped 0; ticks 1 and 2 the ten after each.
    assert_eq!(values("n"), [[1.0], [10.0], [10.0]]);
    assert_eq!(values("mean"), [[0.0, 0.0], [5.5, -11.0], [15.5, -31.0]]);
    let last: Vec<f64> = values("last_t").into_iter().map(|v| v[0]).collect();
    assert_eq!(
        last,
        [
            0.0,
            fast.tick_time(10).as_secs_f64(),
            fast.tick_time(20).as_secs_f64()
        ]
    );
}

#[test]
fn a_window_input_is_f64_and_required() {
    for (spec, expected) in [
        (
            "{'width': 1, 'window': True, 'type': 'bool'}",
            "input `x`: a window input carries f64 samples; drop `window` or `type`",
        ),
        (
            "{'width': 1, 'window': True, 'optional': True}",
            "input `x`: a window input is required; drop `window` or `optional`",
        ),
    ] {
        let code = format!(
            "class W:\n    ports = {{'inputs': {{'x': {spec}}}, 'outputs': {{'y': 1}}}}\n    def __init__(self, params, rate_hz):\n        pass\n    def step(self, t, inputs, outputs):\n        pass\n"
        );
        let dir = scratch("window-refused", "w.py", &code);
        let err = harness_in(&dir, "file = \"w.py\"\nclass = \"W\"", 10)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains(expected), "{err}");
    }
}
