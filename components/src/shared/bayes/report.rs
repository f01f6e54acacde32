//! How a model was learned, as `myoflow fit biomimetic` prints it and the model file keeps it
//! (its `[learning]` table): the data, the options, the mutual information, every mixture's sweep
//! over k, and per-subject structures.

use serde::{Deserialize, Serialize};

use super::chow_liu::MAX_JOINTS;
use super::gmm::MAX_COMPONENTS;

/// The most recordings, subjects or sources a report lists.
pub const MAX_LISTED: usize = 1024;

/// The learning of one model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearningReport {
    /// Samples (rows) the model was learned from.
    pub samples: usize,
    /// Wall-clock time of the learning (tree and every mixture), seconds: printed on the terminal,
    /// never written (a regenerated model file must not differ by its timing); files that still
    /// carry it load.
    #[serde(default, skip_serializing)]
    pub elapsed_s: f64,
    /// Threads the mixtures were fitted on.
    pub threads: usize,
    /// `aic` or `bic`: what chose each mixture's number of components.
    pub criterion: String,
    /// How the root was chosen: `most connected` or `given`.
    pub root_rule: String,
    /// k was swept over 1 … this.
    pub max_components: usize,
    /// EM's covariance regularisation λ, deg².
    pub reg_covar: f64,
    /// EM's tolerance on the mean log-likelihood per sample, nats.
    pub tol: f64,
    pub max_iterations: usize,
    pub restarts: usize,
    pub screening_steps: usize,
    pub seed: u64,
    /// Where the data came from (recordings, subjects), free text.
    #[serde(default)]
    pub sources: Vec<String>,
    /// Eq. 4 between every pair of joints (entropies on the diagonal), nats.
    pub mutual_information_nats: Vec<Vec<f64>>,
    /// Every fitted mixture's sweep.
    pub mixtures: Vec<MixtureRecord>,
    /// The per-subject models, when the data named subjects.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub subjects: Vec<SubjectRecord>,
}

/// One mixture's sweep over k, column by column.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixtureRecord {
    /// The joint (the child of a 2-D mixture, or the marginal's joint).
    pub joint: String,
    /// The parent of a 2-D mixture; absent for a marginal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// Distinct whole-degree values (pairs) EM ran on.
    pub distinct_points: usize,
    pub k: Vec<usize>,
    /// Total log-likelihood of each k, nats summed over samples.
    pub log_likelihood: Vec<f64>,
    pub aic: Vec<f64>,
    pub bic: Vec<f64>,
    /// EM steps of each k's kept run.
    pub steps: Vec<usize>,
    pub converged: Vec<bool>,
    /// The k the criterion chose.
    pub chosen_k: usize,
}

/// One subject's own model, compared with the global one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubjectRecord {
    pub label: String,
    pub samples: usize,
    /// The root of the subject's tree.
    pub root: String,
    /// The subject's tree, undirected, as `"q1 – q3"`.
    pub edges: Vec<String>,
    /// Whether its undirected tree is the global model's.
    pub same_structure: bool,
    /// Whether its directed tree (with its own root) is the global model's.
    pub same_directed_tree: bool,
    /// The subject's model file, if one was written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_file: Option<String>,
}

impl LearningReport {
    /// What is wrong with a report read from a file, as (key, problem), if anything.
    pub fn problem(&self, joints: usize) -> Option<(String, String)> {
        let bad = |key: &str, what: &str| Some((key.to_string(), what.to_string()));
        if !(self.elapsed_s >= 0.0 && self.elapsed_s.is_finite()) {
            return bad("elapsed_s", "must be a finite number ≥ 0");
        }
        if !(self.reg_covar > 0.0 && self.reg_covar.is_finite()) {
            return bad("reg_covar", "must be a finite number > 0");
        }
        if !(self.tol >= 0.0 && self.tol.is_finite()) {
            return bad("tol", "must be a finite number ≥ 0");
        }
        if self.sources.len() > MAX_LISTED || self.subjects.len() > MAX_LISTED {
            return bad("sources", "lists more than 1024 entries");
        }
        let mi = &self.mutual_information_nats;
        if mi.len() != joints || mi.iter().any(|row| row.len() != joints) {
            return bad(
                "mutual_information_nats",
                &format!("must be a {joints} × {joints} matrix, one row and column per joint"),
            );
        }
        if mi.iter().flatten().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return bad(
                "mutual_information_nats",
                "holds a value that is not finite or < 0",
            );
        }
        if self.mixtures.len() > 2 * MAX_JOINTS {
            return bad("mixtures", "lists more mixtures than a model has");
        }
        for (i, m) in self.mixtures.iter().enumerate() {
            if let Some(what) = m.problem() {
                return bad(&format!("mixtures[{i}]"), &what);
            }
        }
        None
    }
}

impl MixtureRecord {
    fn problem(&self) -> Option<String> {
        let n = self.k.len();
        if n > MAX_COMPONENTS {
            return Some(format!("lists more than {MAX_COMPONENTS} values of k"));
        }
        let lengths = [
            self.log_likelihood.len(),
            self.aic.len(),
            self.bic.len(),
            self.steps.len(),
            self.converged.len(),
        ];
        if lengths.iter().any(|&l| l != n) {
            return Some("k, log_likelihood, aic, bic, steps and converged must be as long".into());
        }
        if !self.k.contains(&self.chosen_k) {
            return Some(format!("chosen_k = {} is not one of k", self.chosen_k));
        }
        let numbers = self.log_likelihood.iter().chain(&self.aic).chain(&self.bic);
        if numbers.clone().any(|v| !v.is_finite()) {
            return Some("holds a log-likelihood, AIC or BIC that is not finite".into());
        }
        None
    }
}
