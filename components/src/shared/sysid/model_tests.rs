//! Model files: round trips, and a clear error for every way a file can be wrong.

use super::*;

fn reference_model() -> ArmaxModel {
    ArmaxModel {
        armax: Armax::new(
            vec![1.0, -1.2, 0.5],
            vec![vec![0.8, 0.3], vec![-0.4, 0.6]],
            vec![1.0, 0.5],
            1,
        )
        .unwrap(),
        output: "elbow".into(),
        inputs: vec!["biceps_u".into(), "triceps_u".into()],
        sample_rate_hz: 1000.0,
        offsets: Offsets {
            output: 0.75,
            inputs: vec![0.1, 0.2],
        },
        fit: Some(FitMetrics {
            cost: 0.0101,
            start_cost: 0.0125,
            iterations: 6,
            stop: "converged".into(),
            focus: "simulation".into(),
            simulation_cost: Some(0.5),
            simulation_iterations: Some(12),
            elapsed_s: 0.0,
            estimation_samples: 2800,
            validation_samples: 1200,
            estimation_free_run_fit_percent: 91.5,
            validation_one_step_fit_percent: Some(97.25),
            validation_free_run_fit_percent: Some(91.0),
            a_max_root_modulus: 0.5f64.sqrt(),
            c_max_root_modulus: 0.5,
            source: Some("session.csv, 0–4 s".into()),
        }),
    }
}

const GOOD: &str = r#"
format = "myoflow.armax"
version = 1
output = "elbow"
inputs = ["biceps_u", "triceps_u"]
sample_rate_hz = 1000.0
na = 2
nb = 2
nc = 1
nk = 1
a = [1.0, -1.2, 0.5]
b = [[0.8, 0.3], [-0.4, 0.6]]
c = [1.0, 0.5]

[offsets]
output = 0.0
inputs = [0.0, 0.0]
"#;

fn load_text(text: &str) -> Result<ArmaxModel, ModelFileError> {
    ArmaxModel::from_toml_str(text, Path::new("elbow.toml"))
}

fn error_of(text: &str) -> String {
    load_text(text).unwrap_err().to_string()
}

#[test]
fn a_model_survives_a_round_trip_through_its_file_exactly() {
    let model = reference_model();
    let text = model.to_toml_string();
    assert!(text.starts_with("# ARMAX model"), "{text}");
    assert_eq!(load_text(&text).unwrap(), model);
}

/// A regenerated model file must not differ by how long its fit took: the timing is printed, not
/// written, and a file written before that still loads.
#[test]
fn a_model_file_carries_no_wall_clock_timing() {
    let mut model = reference_model();
    model.fit.as_mut().unwrap().elapsed_s = 12.5;
    let text = model.to_toml_string();
    assert!(!text.contains("elapsed"), "{text}");
    let old = text.replace(
        "estimation_samples =",
        "elapsed_s = 0.004\nestimation_samples =",
    );
    assert_ne!(old, text);
    assert_eq!(load_text(&text).unwrap(), reference_model());
    let loaded = load_text(&old).unwrap();
    assert_eq!(
        loaded.fit.as_ref().unwrap().elapsed_s,
        0.004,
        "an older file still loads"
    );
}

#[test]
fn save_then_load_gives_the_same_model() {
    let dir = std::env::temp_dir().join(format!("myoflow-armax-{}", std::process::id()));
    let path = dir.join("models").join("elbow.toml");
    let model = reference_model();
    model.save(&path).unwrap();
    assert_eq!(ArmaxModel::load(&path).unwrap(), model);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_documented_example_file_loads() {
    let m = load_text(GOOD).unwrap();
    assert_eq!(
        m.armax.orders().to_string(),
        "na = 2, nb = 2, nc = 1, nk = 1"
    );
    assert_eq!(m.inputs, vec!["biceps_u", "triceps_u"]);
    assert_eq!(m.fit, None);
}

#[test]
fn a_missing_file_names_the_path() {
    let err = ArmaxModel::load(Path::new("/nonexistent/elbow.toml")).unwrap_err();
    assert!(matches!(err, ModelFileError::Read { .. }));
    assert!(err
        .to_string()
        .starts_with("cannot read ARMAX model `/nonexistent/elbow.toml`"));
}

#[test]
fn another_kind_of_file_is_recognised_as_such() {
    assert_eq!(
        error_of("format = \"myoflow.graph\"\n"),
        "`elbow.toml` is not an ARMAX model file (format = \"myoflow.graph\", expected \"myoflow.armax\")"
    );
    assert!(matches!(
        load_text("[graph]\nrate = 1\n"),
        Err(ModelFileError::Format { .. })
    ));
}

#[test]
fn a_newer_version_is_refused() {
    let err = error_of(&GOOD.replace("version = 1", "version = 2"));
    assert_eq!(
        err,
        "`elbow.toml` is ARMAX model file version 2; this myoflow reads version 1"
    );
}

#[test]
fn syntax_errors_and_unknown_fields_are_located() {
    let err = error_of(&GOOD.replace("nk = 1", "nk = "));
    assert!(
        err.starts_with("`elbow.toml` is not a valid ARMAX model file:"),
        "{err}"
    );
    assert!(err.contains("line 10"), "{err}");
    let err = error_of(&GOOD.replace("nk = 1", "nk = 1\ndelay = 3"));
    assert!(err.contains("unknown field `delay`"), "{err}");
}

#[test]
fn coefficient_counts_must_match_the_orders() {
    assert_eq!(
        error_of(&GOOD.replace("na = 2", "na = 3")),
        "ARMAX model `elbow.toml`: `a` has 3 coefficients but na = 3 needs 4"
    );
    assert_eq!(
        error_of(&GOOD.replace("[-0.4, 0.6]", "[-0.4]")),
        "ARMAX model `elbow.toml`: `b[1]` has 1 coefficients but nb = 2 needs 2"
    );
    assert_eq!(
        error_of(&GOOD.replace("c = [1.0, 0.5]", "c = [1.0]")),
        "ARMAX model `elbow.toml`: `c` has 1 coefficients but nc = 1 needs 2"
    );
}

#[test]
fn a_and_c_must_be_monic() {
    let err = load_text(&GOOD.replace("c = [1.0, 0.5]", "c = [2.0, 0.5]")).unwrap_err();
    assert!(matches!(
        err,
        ModelFileError::Invalid {
            problem: ModelProblem::NotMonic {
                poly: "c",
                first: 2.0
            },
            ..
        }
    ));
    assert_eq!(
        error_of(&GOOD.replace("a = [1.0,", "a = [0.5,")),
        "ARMAX model `elbow.toml`: `a` must be monic (start with 1.0) but starts with 0.5"
    );
}

#[test]
fn inputs_names_polynomials_and_offsets_must_agree() {
    assert_eq!(
        error_of(&GOOD.replace("[\"biceps_u\", \"triceps_u\"]", "[\"biceps_u\"]")),
        "ARMAX model `elbow.toml`: 1 input names but 2 B polynomials; give one `b` row per input"
    );
    assert_eq!(
        error_of(&GOOD.replace("inputs = [0.0, 0.0]", "inputs = [0.0]")),
        "ARMAX model `elbow.toml`: 1 input offsets for 2 inputs"
    );
    assert_eq!(
        error_of(&GOOD.replace("\"triceps_u\"]", "\"biceps_u\"]")),
        "ARMAX model `elbow.toml`: input `biceps_u` is listed twice"
    );
    let no_inputs = GOOD
        .replace("[\"biceps_u\", \"triceps_u\"]", "[]")
        .replace("[[0.8, 0.3], [-0.4, 0.6]]", "[]")
        .replace("inputs = [0.0, 0.0]", "inputs = []");
    assert_eq!(
        error_of(&no_inputs),
        "ARMAX model `elbow.toml`: the model has no inputs"
    );
}

#[test]
fn numbers_must_be_finite_and_the_rate_positive() {
    assert_eq!(
        error_of(&GOOD.replace("0.3]", "nan]")),
        "ARMAX model `elbow.toml`: `b` is not a finite number"
    );
    assert_eq!(
        error_of(&GOOD.replace("sample_rate_hz = 1000.0", "sample_rate_hz = 0.0")),
        "ARMAX model `elbow.toml`: sample_rate_hz = 0 must be a positive finite number"
    );
}

#[test]
fn orders_and_delays_beyond_the_bounds_are_refused_before_anything_is_allocated() {
    assert_eq!(
        error_of(&GOOD.replace("nk = 1", "nk = 1000000000")),
        "ARMAX model `elbow.toml`: nk = 1000000000 is above the 100000 this myoflow accepts"
    );
    assert_eq!(
        error_of(&GOOD.replace("nc = 1", "nc = 5000")),
        "ARMAX model `elbow.toml`: nc = 5000 is above the 1000 this myoflow accepts"
    );
}
