use super::*;
use crate::shared::bayes::learn::{learn, LearnOptions};
use crate::shared::scratch::ScratchDir;

/// q1 ← q3 → q2: q3 is the root and the only parent.
const VALID: &str = r#"
format = "myoflow.biomimetic"
version = 1
angle_unit = "deg"
joints = ["q1", "q2", "q3"]
root = "q3"

[[pairs]]
child = "q1"
parent = "q3"
weights = [0.6, 0.4]
means = [[10.0, 40.0], [30.0, 60.0]]
covariances = [[90.0, 20.0, 50.0], [40.0, -5.0, 30.0]]

[[pairs]]
child = "q2"
parent = "q3"
weights = [1.0]
means = [[0.0, 45.0]]
covariances = [[25.0, 3.0, 100.0]]

[[marginals]]
joint = "q3"
weights = [1.0]
means = [45.0]
variances = [120.0]
"#;

fn load(text: &str) -> Result<BiomimeticModel, ModelFileError> {
    BiomimeticModel::from_toml_str(text, Path::new("arm.toml"))
}

fn error(text: &str) -> String {
    load(text).unwrap_err().to_string()
}

#[test]
fn a_hand_written_model_loads_with_its_tree() {
    let m = load(VALID).unwrap();
    assert_eq!(m.tree().parents(), &[Some(2), Some(2), None]);
    assert_eq!(m.pair(0).unwrap().len(), 2);
    assert_eq!(m.marginal(2).unwrap().len(), 1);
    assert!(m.marginal(0).is_none() && m.learning.is_none());
    assert_eq!(m.factorisation(), "p(q2 | q3) p(q1 | q3) p(q3)");
}

#[test]
fn a_learned_model_survives_the_file() {
    let (names, cols) =
        crate::shared::bayes::fixtures::columns(crate::shared::bayes::fixtures::JOINTS_5D_CSV);
    let refs: Vec<&[f64]> = cols.iter().map(|c| &c[..1200]).collect();
    let options = LearnOptions {
        max_components: 2,
        ..LearnOptions::default()
    };
    let model = learn(&names, &refs, &options, &mut |_| {}).unwrap();
    let dir = ScratchDir::new("biomimetic-model-file");
    let path = dir.path().join("models").join("arm.toml");
    model.save(&path).unwrap();
    let back = BiomimeticModel::load(&path).unwrap();
    assert_eq!(back.joints(), model.joints());
    assert_eq!(back.tree(), model.tree());
    // The learning time is printed, not written: a regenerated file does not differ by it.
    assert!(!std::fs::read_to_string(&path).unwrap().contains("elapsed"));
    let untimed = model.learning.clone().map(|mut l| {
        l.elapsed_s = 0.0;
        l
    });
    assert_eq!(back.learning, untimed);
    for j in 0..5 {
        let (a, b) = (model.pair(j), back.pair(j));
        assert_eq!(a.is_some(), b.is_some());
        if let (Some(a), Some(b)) = (a, b) {
            for x in [[0.0, 0.0], [20.0, 40.0], [-10.0, 70.0]] {
                assert!((a.log_density(&x) - b.log_density(&x)).abs() < 1e-12);
            }
        }
        if let (Some(a), Some(b)) = (model.marginal(j), back.marginal(j)) {
            assert!((a.log_density(&[30.0]) - b.log_density(&[30.0])).abs() < 1e-12);
        }
    }
}

#[test]
fn the_wrong_kind_of_file_says_so() {
    assert!(error("format = \"myoflow.armax\"\nversion = 1")
        .contains("is not a biomimetic model file (format = \"myoflow.armax\""));
    assert!(error(&VALID.replace("version = 1", "version = 2"))
        .contains("is biomimetic model file version 2; this myoflow reads version 1"));
    assert!(
        error(&VALID.replace("root = \"q3\"", "root = \"q3\"\ncolour = 1"))
            .contains("unknown field `colour`")
    );
    assert!(error("not toml [").contains("is not a valid biomimetic model file"));
    assert!(
        error(&VALID.replace("angle_unit = \"deg\"", "angle_unit = \"rad\""))
            .contains("`angle_unit`: is \"rad\"")
    );
}

#[test]
fn the_tree_is_checked_at_the_key_that_breaks_it() {
    let e = error(&VALID.replace("root = \"q3\"", "root = \"q9\""));
    assert!(
        e.ends_with("`root`: `q9` is not one of `joints` [\"q1\", \"q2\", \"q3\"]"),
        "{e}"
    );
    let e = error(&VALID.replace("child = \"q2\"", "child = \"elbow\""));
    assert!(
        e.contains("`pairs[1].child`: `elbow` is not one of `joints`"),
        "{e}"
    );
    let e = error(&VALID.replace("child = \"q2\"", "child = \"q3\""));
    assert!(
        e.contains("`pairs[1].child`: `q3` is the root, which has no parent"),
        "{e}"
    );
    let e = error(&VALID.replace("child = \"q2\"", "child = \"q1\""));
    assert!(
        e.contains("`pairs[1].child`: `q1` already has a pair above"),
        "{e}"
    );
    let only_one = &VALID[..VALID.find("[[pairs]]\nchild = \"q2\"").unwrap()];
    let e = error(&format!("{only_one}[[marginals]]\njoint = \"q3\"\nweights = [1.0]\nmeans = [45.0]\nvariances = [120.0]\n"));
    assert!(e.contains("`pairs`: joint `q2` has no pair"), "{e}");
    // q1 ← q2 ← q1: not connected to the root.
    let cycle = VALID
        .replace(
            "child = \"q1\"\nparent = \"q3\"",
            "child = \"q1\"\nparent = \"q2\"",
        )
        .replace(
            "child = \"q2\"\nparent = \"q3\"",
            "child = \"q2\"\nparent = \"q1\"",
        );
    assert!(
        error(&cycle).contains("`pairs`: joint 0 is not connected to the root"),
        "{}",
        error(&cycle)
    );
}

#[test]
fn marginals_must_be_those_of_the_parents() {
    let e = error(&VALID.replace("joint = \"q3\"", "joint = \"q1\""));
    assert!(
        e.contains("`joints`: joint `q1` is no joint's parent"),
        "{e}"
    );
    let no_marginal = &VALID[..VALID.find("[[marginals]]").unwrap()];
    let e = error(no_marginal);
    assert!(
        e.contains("joint `q3` is a parent but has no marginal mixture"),
        "{e}"
    );
}

#[test]
fn every_mixture_value_is_checked_at_its_index() {
    let e = error(&VALID.replace("weights = [0.6, 0.4]", "weights = [0.6, 0.5]"));
    assert!(
        e.contains("`pairs[0].weights`: the weights sum to 1.1"),
        "{e}"
    );
    let e = error(&VALID.replace("weights = [0.6, 0.4]", "weights = [1.0, 0.0]"));
    assert!(
        e.contains("`pairs[0].weights[1]`: weights[1] = 0 must be a finite number > 0"),
        "{e}"
    );
    let e = error(&VALID.replace("[40.0, -5.0, 30.0]", "[40.0, 50.0, 30.0]"));
    assert!(
        e.contains("`pairs[0].covariances[1]`: the covariance is not positive definite"),
        "{e}"
    );
    let e = error(&VALID.replace("variances = [120.0]", "variances = [-1.0]"));
    assert!(
        e.contains("`marginals[0].variances[0]`: the covariance is not positive definite"),
        "{e}"
    );
    let e = error(&VALID.replace("means = [45.0]", "means = [nan]"));
    assert!(e.contains("`marginals[0].means[0]`"), "{e}");
    let e = error(&VALID.replace("means = [[0.0, 45.0]]", "means = [[0.0, 45.0], [1.0, 2.0]]"));
    assert!(
        e.contains("`pairs[1]`: has 1 weights, 2 means and 1 covariances"),
        "{e}"
    );
    let many = format!("weights = [{}]", vec!["0.01"; 100].join(", "));
    let e = error(&VALID.replace(
        "weights = [1.0]\nmeans = [45.0]",
        &format!("{many}\nmeans = [45.0]"),
    ));
    assert!(e.contains("`marginals[0]`"), "{e}");
}

#[test]
fn names_and_sizes_are_bounded() {
    let e = error(&VALID.replace(
        "joints = [\"q1\", \"q2\", \"q3\"]",
        "joints = [\"q1\", \"q1\", \"q3\"]",
    ));
    assert!(e.ends_with("`joints`: joint `q1` is named twice"), "{e}");
    let names: Vec<String> = (0..17).map(|i| format!("\"j{i}\"")).collect();
    let e = error(&format!("format = \"myoflow.biomimetic\"\nversion = 1\nangle_unit = \"deg\"\njoints = [{}]\nroot = \"j0\"\n", names.join(", ")));
    assert!(
        e.ends_with("`joints`: 17 joints: a model has 2 to 16"),
        "{e}"
    );
    let dir = ScratchDir::new("biomimetic-model-large");
    let path = dir.path().join("huge.toml");
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(MAX_FILE_BYTES + 1).unwrap();
    let e = BiomimeticModel::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("more than the 16777216 a model file may have"),
        "{e}"
    );
    let e = BiomimeticModel::load(&dir.path().join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cannot read biomimetic model"), "{e}");
}
