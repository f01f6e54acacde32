//! The neuro-fuzzy model file, written by `myoflow fit neurofuzzy` and read by
//! `estimator.muscle_torque`: the matrix W the modifier was trained on, its premise and consequents,
//! and how the fit went.
//!
//! ```toml
//! format = "myoflow.neurofuzzy"
//! version = 1
//! weights = [ … 7 rows of 16 … ]          # eq. 2's W, N·m per unit of normalised RMS
//! consequents = [ … one row of 112 per rule … ]   # v_r,ij row-major over W (i joint, j channel)
//!
//! [[inputs]]                               # one per posture input, in rule-digit order
//! joint = 1                                # 1…7
//! centres_rad = [-1.047, 1.047, 3.142]     # Gaussian centres a_k, strictly increasing
//! widths_rad = [0.889, 0.889, 0.889]       # Gaussian widths b_k, positive
//!
//! [fit]                                    # optional: how it was trained (FitSummary)
//! ```
//!
//! The modifier multiplies *this* W: a model is only meaningful with the matrix it was fitted to, so
//! the file carries it. Every value is checked on reading and a problem is reported at its line and
//! column.

use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::{FuzzyInput, Modifier, MAX_INPUTS, MAX_RULES, MAX_SETS, WEIGHTS};
use crate::shared::model_file::{self, invalid, ModelFileError};
use crate::shared::muscle_model::file::{matrix_from_spanned, matrix_to_toml, SpannedMatrix};
use crate::shared::muscle_model::{MuscleMatrix, JOINTS};

/// The `format` of a model file.
pub const FORMAT: &str = "myoflow.neurofuzzy";
/// The version this code reads and writes.
pub const VERSION: u32 = 1;

/// A trained modifier with the matrix it modifies.
#[derive(Clone, Debug, PartialEq)]
pub struct NeuroFuzzyModel {
    pub weights: MuscleMatrix,
    pub modifier: Modifier,
    pub fit: Option<FitSummary>,
}

/// How a model was fitted, as `myoflow fit neurofuzzy` reports it. Torque errors are RMS over
/// samples and joints, N·m; "fixed" is eq. 2 with W alone, "modified" with the modifier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSummary {
    /// The recording and time window, free text.
    pub source: String,
    /// The rate the samples were taken at after decimation, Hz.
    pub sample_rate_hz: f64,
    pub estimation_samples: usize,
    pub validation_samples: usize,
    /// Gradient-descent epochs run, and the epoch of each joint's kept (best validation) consequents.
    pub epochs: usize,
    pub best_epoch_per_joint: Vec<usize>,
    /// ρ of the penalty ρ·mean(τ_i²)·Σ(v − 1)² per joint.
    pub regularization: f64,
    /// Wall-clock time of the training, s: printed on the terminal, never written (a regenerated
    /// model file must not differ by its timing); files that still carry it load.
    #[serde(default, skip_serializing)]
    pub elapsed_s: f64,
    pub fixed_estimation_rms_nm: f64,
    pub modified_estimation_rms_nm: f64,
    pub fixed_validation_rms_nm: f64,
    pub modified_validation_rms_nm: f64,
    pub fixed_validation_rms_per_joint_nm: Vec<f64>,
    pub modified_validation_rms_per_joint_nm: Vec<f64>,
}

type SpannedRows = Spanned<Vec<Spanned<Vec<Spanned<f64>>>>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    version: u32,
    weights: SpannedMatrix,
    consequents: SpannedRows,
    inputs: Spanned<Vec<Spanned<RawInput>>>,
    #[serde(default)]
    fit: Option<FitSummary>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInput {
    joint: Spanned<i64>,
    centres_rad: Spanned<Vec<Spanned<f64>>>,
    widths_rad: Spanned<Vec<Spanned<f64>>>,
}

impl NeuroFuzzyModel {
    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<NeuroFuzzyModel, ModelFileError> {
        let text = model_file::read_bounded(path)?;
        NeuroFuzzyModel::parse(&text, path)
    }

    /// Parses and checks a model file's text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<NeuroFuzzyModel, ModelFileError> {
        model_file::check_header(text, path, FORMAT, VERSION)?;
        let raw: RawModel = toml::from_str(text).map_err(|e| model_file::syntax(path, e))?;
        let at = |span: &Range<usize>, m: String| invalid(path, text, span, m);
        let weights = matrix_from_spanned(text, path, "weights", &raw.weights)?;
        let inputs = parse_inputs(&raw.inputs, &at)?;
        let rules: usize = inputs.iter().map(|i| i.centres_rad.len()).product();
        if rules > MAX_RULES {
            let m = format!("{rules} rules, more than the {MAX_RULES} allowed");
            return Err(at(&raw.inputs.span(), m));
        }
        let consequents = parse_consequents(&raw.consequents, rules, &at)?;
        let modifier = Modifier::new(inputs, consequents)
            .map_err(|e| at(&raw.inputs.span(), e.to_string()))?;
        Ok(NeuroFuzzyModel {
            weights,
            modifier,
            fit: raw.fit,
        })
    }

    /// The file's text.
    pub fn to_toml(&self) -> String {
        let mut s = format!(
            "# Neuro-fuzzy muscle-model modifier (Hayashi, Kiguchi & Dubey, Fig. 4):\n\
             # τ_i = Σ_j c_ij(q) w_ij ch_j, c_ij = Σ_r φ̄_r(q) v_r,ij, φ_r = Π_s exp(−½((q_s − a)/b)²).\n\
             format = \"{FORMAT}\"\nversion = {VERSION}\n"
        );
        s += &matrix_to_toml("weights", &self.weights);
        s += "# one row per rule (the first input's set varying fastest), 112 values row-major over W\n";
        s += "consequents = [\n";
        for rule in self.modifier.consequents().chunks(WEIGHTS) {
            s += &format!("    [{}],\n", join(rule));
        }
        s += "]\n";
        for input in self.modifier.inputs() {
            s += &format!(
                "\n[[inputs]]\njoint = {}\ncentres_rad = [{}]\nwidths_rad = [{}]\n",
                input.joint + 1,
                join(&input.centres_rad),
                join(&input.widths_rad)
            );
        }
        if let Some(fit) = &self.fit {
            #[derive(Serialize)]
            struct Fit<'a> {
                fit: &'a FitSummary,
            }
            // Plain numbers, strings and lists of numbers: serialisation cannot fail.
            s += &format!("\n{}", toml::to_string(&Fit { fit }).unwrap_or_default());
        }
        s
    }

    /// Writes the model file, creating its folder.
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        model_file::write_text(path, &self.to_toml())
    }
}

fn join(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    parts.join(", ")
}

fn parse_inputs(
    raw: &Spanned<Vec<Spanned<RawInput>>>,
    at: &impl Fn(&Range<usize>, String) -> ModelFileError,
) -> Result<Vec<FuzzyInput>, ModelFileError> {
    let list = raw.get_ref();
    if list.is_empty() || list.len() > MAX_INPUTS {
        let m = format!("{} inputs; a model has 1 to {MAX_INPUTS}", list.len());
        return Err(at(&raw.span(), m));
    }
    let mut inputs: Vec<FuzzyInput> = Vec::with_capacity(list.len());
    for (s, input) in list.iter().enumerate() {
        let input = input.get_ref();
        let joint = *input.joint.get_ref();
        if !(1..=JOINTS as i64).contains(&joint) {
            return Err(at(
                &input.joint.span(),
                format!("`inputs[{s}].joint` must be 1 to 7, not {joint}"),
            ));
        }
        let joint = joint as usize - 1;
        if inputs.iter().any(|i| i.joint == joint) {
            return Err(at(
                &input.joint.span(),
                format!("joint {} is an input twice", joint + 1),
            ));
        }
        let centres = values(&input.centres_rad, &format!("inputs[{s}].centres_rad"), at)?;
        let widths = values(&input.widths_rad, &format!("inputs[{s}].widths_rad"), at)?;
        if centres.is_empty() || centres.len() > MAX_SETS {
            let m = format!(
                "`inputs[{s}].centres_rad` has {} sets; give 1 to {MAX_SETS}",
                centres.len()
            );
            return Err(at(&input.centres_rad.span(), m));
        }
        if widths.len() != centres.len() {
            let m = format!(
                "`inputs[{s}].widths_rad` has {} values for {} centres",
                widths.len(),
                centres.len()
            );
            return Err(at(&input.widths_rad.span(), m));
        }
        if let Some(k) = (1..centres.len()).find(|&k| centres[k] <= centres[k - 1]) {
            let m = format!("`inputs[{s}].centres_rad[{k}]` must be above the centre before it");
            return Err(at(&input.centres_rad.get_ref()[k].span(), m));
        }
        if let Some(k) = widths.iter().position(|b| b.is_nan() || *b <= 0.0) {
            let m = format!("`inputs[{s}].widths_rad[{k}]` must be positive");
            return Err(at(&input.widths_rad.get_ref()[k].span(), m));
        }
        inputs.push(FuzzyInput {
            joint,
            centres_rad: centres,
            widths_rad: widths,
        });
    }
    Ok(inputs)
}

/// A list of finite numbers.
fn values(
    raw: &Spanned<Vec<Spanned<f64>>>,
    key: &str,
    at: &impl Fn(&Range<usize>, String) -> ModelFileError,
) -> Result<Vec<f64>, ModelFileError> {
    raw.get_ref()
        .iter()
        .enumerate()
        .map(|(k, v)| match v.get_ref() {
            x if x.is_finite() => Ok(*x),
            _ => Err(at(
                &v.span(),
                format!("`{key}[{k}]` must be a finite number"),
            )),
        })
        .collect()
}

fn parse_consequents(
    raw: &SpannedRows,
    rules: usize,
    at: &impl Fn(&Range<usize>, String) -> ModelFileError,
) -> Result<Vec<f64>, ModelFileError> {
    let rows = raw.get_ref();
    if rows.len() != rules {
        let m = format!(
            "`consequents` has {} rows; the inputs make {rules} rules",
            rows.len()
        );
        return Err(at(&raw.span(), m));
    }
    let mut out = Vec::with_capacity(rules * WEIGHTS);
    for (r, row) in rows.iter().enumerate() {
        if row.get_ref().len() != WEIGHTS {
            let m = format!(
                "`consequents[{r}]` has {} values; a rule has {WEIGHTS}",
                row.get_ref().len()
            );
            return Err(at(&row.span(), m));
        }
        out.extend(values(row, &format!("consequents[{r}]"), at)?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::kinematics::exo7::anthropometry::JOINT_RANGES_RAD;
    use crate::shared::muscle_model::anatomy::anatomical_weights;

    fn model() -> NeuroFuzzyModel {
        let mut modifier = Modifier::grid(&[0, 3], &[2, 3], &JOINT_RANGES_RAD).unwrap();
        for (k, v) in modifier.consequents_mut().iter_mut().enumerate() {
            *v = 1.0 + 1e-3 * (k % 17) as f64 - 0.3 / 7.0;
        }
        NeuroFuzzyModel {
            weights: anatomical_weights(),
            modifier,
            fit: None,
        }
    }

    #[test]
    fn a_model_round_trips_exactly() {
        let m = model();
        let back = NeuroFuzzyModel::parse(&m.to_toml(), Path::new("m.toml")).unwrap();
        assert_eq!(back, m);
    }

    /// A regenerated model file does not differ by how long its training took.
    #[test]
    fn the_fit_summary_is_written_without_its_wall_clock_time() {
        let fit = FitSummary {
            source: "calibration.csv".into(),
            sample_rate_hz: 100.0,
            estimation_samples: 30,
            validation_samples: 10,
            epochs: 5,
            best_epoch_per_joint: vec![5, 4],
            regularization: 1e-4,
            elapsed_s: 10.5,
            fixed_estimation_rms_nm: 1.0,
            modified_estimation_rms_nm: 0.5,
            fixed_validation_rms_nm: 1.1,
            modified_validation_rms_nm: 0.6,
            fixed_validation_rms_per_joint_nm: vec![1.1, 1.0],
            modified_validation_rms_per_joint_nm: vec![0.6, 0.5],
        };
        let m = NeuroFuzzyModel {
            fit: Some(fit.clone()),
            ..model()
        };
        let text = m.to_toml();
        assert!(
            text.contains("epochs = 5") && !text.contains("elapsed"),
            "{text}"
        );
        let back = NeuroFuzzyModel::parse(&text, Path::new("m.toml")).unwrap();
        assert_eq!(
            back.fit,
            Some(FitSummary {
                elapsed_s: 0.0,
                ..fit
            })
        );
    }

    #[test]
    fn problems_are_reported_where_they_are() {
        let text = model().to_toml();
        let line_of = |needle: &str| text[..text.find(needle).unwrap()].matches('\n').count() + 1;
        let cases = [
            (
                text.replacen("joint = 4", "joint = 9", 1),
                line_of("joint = 4"),
                "`inputs[1].joint` must be 1 to 7, not 9",
            ),
            (
                text.replacen("joint = 4", "joint = 1", 1),
                line_of("joint = 4"),
                "joint 1 is an input twice",
            ),
            (
                text.replacen("widths_rad = [", "widths_rad = [-1.0, ", 1),
                line_of("widths_rad"),
                "`inputs[0].widths_rad` has 3 values for 2 centres",
            ),
        ];
        for (bad, line, message) in cases {
            let err = NeuroFuzzyModel::parse(&bad, Path::new("m.toml")).unwrap_err();
            match &err {
                ModelFileError::Invalid {
                    location,
                    message: m,
                    ..
                } => {
                    assert_eq!((location.line, m.as_str()), (line, message), "{err}")
                }
                other => panic!("{other}"),
            }
        }
    }

    #[test]
    fn a_rule_row_short_or_not_finite_is_located() {
        let text = model().to_toml();
        let first_rule = text.find("consequents = [\n").unwrap() + "consequents = [\n    [".len();
        let mut nan = text.clone();
        let comma = first_rule + text[first_rule..].find(',').unwrap();
        nan.replace_range(first_rule..comma, "nan");
        let err = NeuroFuzzyModel::parse(&nan, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.ends_with("`consequents[0][0]` must be a finite number"),
            "{err}"
        );
        let missing_row = text.replacen("consequents = [\n", "consequents = [\n    [1.0],\n", 1);
        let err = NeuroFuzzyModel::parse(&missing_row, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`consequents` has 7 rows; the inputs make 6 rules"),
            "{err}"
        );
    }
}
