//! An identified ARMAX model and its file: polynomials, names, rate, offsets and fit metrics.
//!
//! The file is TOML, written by `myoflow fit armax` and read by `estimator.armax`:
//!
//! ```toml
//! format = "myoflow.armax"
//! version = 1
//! output = "elbow"                      # the output's name in the recording
//! inputs = ["biceps_u", "triceps_u"]    # one B polynomial per input, in this order
//! sample_rate_hz = 1000.0               # the rate the model was identified at (one sample = one q⁻¹)
//! na = 2                                # A(q) = 1 + a1 q⁻¹ + … + a_na q⁻ⁿᵃ, `a` has na + 1 values
//! nb = 2                                # Bᵢ(q) = bᵢ1 + … + bᵢ_nb q⁻⁽ⁿᵇ⁻¹⁾, each `b` row has nb values
//! nc = 1                                # C(q) = 1 + c1 q⁻¹ + … + c_nc q⁻ⁿᶜ, `c` has nc + 1 values
//! nk = 1                                # input delay in samples
//! a = [1.0, -1.2, 0.5]
//! b = [[0.8, 0.3], [-0.4, 0.6]]
//! c = [1.0, 0.5]
//!
//! [offsets]                             # the model relates deviations from these values
//! output = 0.0
//! inputs = [0.0, 0.0]
//!
//! [fit]                                 # optional: how the model was obtained, see FitMetrics
//! ```
//!
//! With offsets ȳ and ūᵢ the model reads A(q)(y − ȳ) = Σ Bᵢ(q)(uᵢ − ūᵢ)(t−nk) + C(q) e: the fit
//! removes the identification data's means (unless asked not to) and stores them here, so a model
//! of a joint whose angle never passes through zero needs no constant term.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::armax::{Armax, Orders};

/// The `format` value of an ARMAX model file.
pub const FORMAT: &str = "myoflow.armax";
/// The file version this code reads and writes.
pub const VERSION: u32 = 1;

/// An ARMAX model ready to run: polynomials plus what they mean.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmaxModel {
    pub armax: Armax,
    pub output: String,
    pub inputs: Vec<String>,
    pub sample_rate_hz: f64,
    pub offsets: Offsets,
    pub fit: Option<FitMetrics>,
}

/// The operating point the model's deviations are taken from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Offsets {
    pub output: f64,
    pub inputs: Vec<f64>,
}

/// How well the model fitted, as written by `myoflow fit armax`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitMetrics {
    /// V: mean squared one-step prediction error on the estimation part, in output units².
    pub cost: f64,
    /// V of the Hannan–Rissanen start the iteration began from.
    pub start_cost: f64,
    /// Accepted Levenberg–Marquardt steps (of the prediction stage).
    pub iterations: usize,
    /// Why the last stage's iteration stopped.
    pub stop: String,
    /// What the fit optimised: `prediction` (one-step error, PEM proper) or `simulation`.
    pub focus: String,
    /// With focus `simulation`: the mean squared free-run error on the estimation part, in output
    /// units², and the accepted steps of that stage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation_cost: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation_iterations: Option<usize>,
    /// Wall-clock time of the fit in seconds: printed on the terminal, never written (a regenerated
    /// model file must not differ by its timing); files that still carry it load.
    #[serde(default, skip_serializing)]
    pub elapsed_s: f64,
    /// Samples the model was estimated on (the start of the data).
    pub estimation_samples: usize,
    /// Samples held back for validation (the end of the data).
    pub validation_samples: usize,
    /// NRMSE fit in percent of the free-run simulation on the estimation part.
    pub estimation_free_run_fit_percent: f64,
    /// NRMSE fit in percent of the one-step prediction on the validation part.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_one_step_fit_percent: Option<f64>,
    /// NRMSE fit in percent of the free-run simulation on the validation part.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation_free_run_fit_percent: Option<f64>,
    /// The largest root modulus of A (free-run stable below 1).
    pub a_max_root_modulus: f64,
    /// The largest root modulus of C (predictor stable below 1).
    pub c_max_root_modulus: f64,
    /// Where the data came from (file and time window), free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

/// The file as written; [`ArmaxModel`] is its validated form.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    output: String,
    inputs: Vec<String>,
    sample_rate_hz: f64,
    na: usize,
    nb: usize,
    nc: usize,
    nk: usize,
    a: Vec<f64>,
    b: Vec<Vec<f64>>,
    c: Vec<f64>,
    offsets: Offsets,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fit: Option<FitMetrics>,
}

/// What is wrong with a model's contents.
#[derive(Debug, Error, PartialEq)]
pub enum ModelProblem {
    #[error("the model has no inputs")]
    NoInputs,
    #[error("nb is 0: every input needs at least one B coefficient")]
    NoInputCoefficients,
    #[error("`{poly}` has {len} coefficients but {order} = {value} needs {expected}")]
    OrderMismatch {
        poly: String,
        len: usize,
        order: &'static str,
        value: usize,
        expected: usize,
    },
    #[error("`{poly}` must be monic (start with 1.0) but starts with {first}")]
    NotMonic { poly: &'static str, first: f64 },
    #[error("{names} input names but {polys} B polynomials; give one `b` row per input")]
    InputCount { names: usize, polys: usize },
    #[error("{offsets} input offsets for {inputs} inputs")]
    OffsetCount { offsets: usize, inputs: usize },
    #[error("input `{0}` is listed twice")]
    DuplicateInput(String),
    #[error("`{0}` is not a finite number")]
    NonFinite(String),
    #[error("sample_rate_hz = {0} must be a positive finite number")]
    SampleRate(f64),
    #[error("{order} = {value} is above the {max} this myoflow accepts")]
    OrderTooLarge {
        order: &'static str,
        value: usize,
        max: usize,
    },
}

/// The largest input delay `nk`, in samples: 100 s at 1 kHz (the delay line is allocated at build).
pub const MAX_DELAY_SAMPLES: usize = 100_000;
/// The largest polynomial order `na`, `nb`, `nc`.
pub const MAX_ORDER: usize = 1_000;
/// The largest model file read, bytes.
pub const MAX_MODEL_FILE_BYTES: u64 = 16 << 20;

/// Why a model file could not be read or written.
#[derive(Debug, Error)]
pub enum ModelFileError {
    #[error("cannot read ARMAX model `{path}`: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write ARMAX model `{path}`: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("`{path}` is not a valid ARMAX model file: {message}")]
    Syntax { path: PathBuf, message: String },
    #[error("`{path}` is not an ARMAX model file (format = \"{found}\", expected \"{FORMAT}\")")]
    Format { path: PathBuf, found: String },
    #[error("`{path}` is ARMAX model file version {found}; this myoflow reads version {VERSION}")]
    Version { path: PathBuf, found: u32 },
    #[error("ARMAX model `{path}`: {problem}")]
    Invalid {
        path: PathBuf,
        #[source]
        problem: ModelProblem,
    },
}

impl ArmaxModel {
    /// Checks what the type cannot: counts agree with each other, numbers are finite.
    pub fn validate(&self) -> Result<(), ModelProblem> {
        check_structure(
            &self.armax.a,
            &self.armax.b,
            &self.armax.c,
            self.armax.orders(),
            &self.inputs,
            &self.offsets,
        )?;
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(ModelProblem::SampleRate(self.sample_rate_hz));
        }
        Ok(())
    }

    /// Reads and validates a model file.
    pub fn load(path: &Path) -> Result<ArmaxModel, ModelFileError> {
        let read = |source| ModelFileError::Read {
            path: path.into(),
            source,
        };
        let size = std::fs::metadata(path).map_err(read)?.len();
        if size > MAX_MODEL_FILE_BYTES {
            return Err(read(std::io::Error::other(format!(
                "{size} bytes, more than the {} MiB a model file may have",
                MAX_MODEL_FILE_BYTES >> 20
            ))));
        }
        let text = std::fs::read_to_string(path).map_err(read)?;
        ArmaxModel::from_toml_str(&text, path)
    }

    /// Parses and validates a model file's text; `path` only names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<ArmaxModel, ModelFileError> {
        let invalid = |problem| ModelFileError::Invalid {
            path: path.into(),
            problem,
        };
        // Check the format first so a wrong file gets "not an ARMAX model file", not a missing field.
        let table: toml::Table = toml::from_str(text).map_err(|e| ModelFileError::Syntax {
            path: path.into(),
            message: e.to_string(),
        })?;
        match table.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            found => {
                return Err(ModelFileError::Format {
                    path: path.into(),
                    found: found.unwrap_or("").into(),
                })
            }
        }
        let f: ModelFile = toml::from_str(text).map_err(|e| ModelFileError::Syntax {
            path: path.into(),
            message: e.to_string(),
        })?;
        if f.version != VERSION {
            return Err(ModelFileError::Version {
                path: path.into(),
                found: f.version,
            });
        }
        let orders = Orders {
            na: f.na,
            nb: f.nb,
            nc: f.nc,
            nk: f.nk,
        };
        check_structure(&f.a, &f.b, &f.c, orders, &f.inputs, &f.offsets).map_err(invalid)?;
        let armax = Armax::new(f.a, f.b, f.c, f.nk).ok_or(invalid(ModelProblem::NoInputs))?;
        let model = ArmaxModel {
            armax,
            output: f.output,
            inputs: f.inputs,
            sample_rate_hz: f.sample_rate_hz,
            offsets: f.offsets,
            fit: f.fit,
        };
        model.validate().map_err(invalid)?;
        Ok(model)
    }

    /// The file text: a comment stating the convention, then the TOML.
    pub fn to_toml_string(&self) -> String {
        let o = self.armax.orders();
        let file = ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            output: self.output.clone(),
            inputs: self.inputs.clone(),
            sample_rate_hz: self.sample_rate_hz,
            na: o.na,
            nb: o.nb,
            nc: o.nc,
            nk: o.nk,
            a: self.armax.a.clone(),
            b: self.armax.b.clone(),
            c: self.armax.c.clone(),
            offsets: self.offsets.clone(),
            fit: self.fit.clone(),
        };
        let body = toml::to_string(&file).expect("a model file is plain TOML data");
        format!(
            "# ARMAX model: A(q)(y − ȳ) = Σ Bᵢ(q)(uᵢ − ūᵢ)(t − nk) + C(q) e(t), q⁻¹ = one sample.\n\
             # A, C monic; `a`, `c` list [1, x1, …] in ascending powers of q⁻¹, `b` one row per input.\n\
             {body}"
        )
    }

    /// Validates and writes the model file atomically, creating its directory.
    pub fn save(&self, path: &Path) -> Result<(), ModelFileError> {
        self.validate().map_err(|problem| ModelFileError::Invalid {
            path: path.into(),
            problem,
        })?;
        let write = |source| ModelFileError::Write {
            path: path.into(),
            source,
        };
        crate::shared::files::write_atomically(path, self.to_toml_string().as_bytes())
            .map_err(write)
    }
}

fn check_structure(
    a: &[f64],
    b: &[Vec<f64>],
    c: &[f64],
    o: Orders,
    inputs: &[String],
    offsets: &Offsets,
) -> Result<(), ModelProblem> {
    if inputs.is_empty() {
        return Err(ModelProblem::NoInputs);
    }
    for (order, value, max) in [
        ("na", o.na, MAX_ORDER),
        ("nb", o.nb, MAX_ORDER),
        ("nc", o.nc, MAX_ORDER),
        ("nk", o.nk, MAX_DELAY_SAMPLES),
    ] {
        if value > max {
            return Err(ModelProblem::OrderTooLarge { order, value, max });
        }
    }
    if o.nb == 0 {
        return Err(ModelProblem::NoInputCoefficients);
    }
    if b.len() != inputs.len() {
        return Err(ModelProblem::InputCount {
            names: inputs.len(),
            polys: b.len(),
        });
    }
    if offsets.inputs.len() != inputs.len() {
        return Err(ModelProblem::OffsetCount {
            offsets: offsets.inputs.len(),
            inputs: inputs.len(),
        });
    }
    if let Some(dup) = inputs
        .iter()
        .enumerate()
        .find(|(i, n)| inputs[..*i].contains(n))
    {
        return Err(ModelProblem::DuplicateInput(dup.1.clone()));
    }
    let mismatch = |poly: String, len, order, value, expected| ModelProblem::OrderMismatch {
        poly,
        len,
        order,
        value,
        expected,
    };
    if a.len() != o.na + 1 {
        return Err(mismatch("a".into(), a.len(), "na", o.na, o.na + 1));
    }
    if c.len() != o.nc + 1 {
        return Err(mismatch("c".into(), c.len(), "nc", o.nc, o.nc + 1));
    }
    for (i, bi) in b.iter().enumerate() {
        if bi.len() != o.nb {
            return Err(mismatch(format!("b[{i}]"), bi.len(), "nb", o.nb, o.nb));
        }
    }
    let all = a.iter().map(|v| ("a", v)).chain(c.iter().map(|v| ("c", v)));
    let all = all
        .chain(b.iter().flatten().map(|v| ("b", v)))
        .chain(offsets.inputs.iter().map(|v| ("offsets.inputs", v)))
        .chain(std::iter::once(("offsets.output", &offsets.output)));
    if let Some((name, _)) = all.into_iter().find(|(_, v)| !v.is_finite()) {
        return Err(ModelProblem::NonFinite(name.into()));
    }
    for (poly, p) in [("a", a), ("c", c)] {
        if p[0] != 1.0 {
            return Err(ModelProblem::NotMonic { poly, first: p[0] });
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "model_tests.rs"]
mod tests;
