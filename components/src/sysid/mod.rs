//! System identification shared by the estimators: the ARMAX model of the EMG → joint-angle
//! estimators (Artemiadis & Kyriakopoulos, eqs. 1 and 5), its prediction-error fit, its model file,
//! and the recordings it is fitted on.
//!
//! - [`armax`]: the structure A(q) y = Σ Bᵢ(q) uᵢ(t−nk) + C(q) e and what it computes on data.
//! - [`poly`]: polynomial roots (companion-matrix eigenvalues), stability, reflection.
//! - [`fit`]: the prediction-error method (Hannan–Rissanen start, Levenberg–Marquardt).
//! - [`model`]: an identified model with names, rate, offsets and fit metrics, and its TOML file.
//! - [`recording`]: CSV recordings (a time column and named signals) to identify from.
//! - [`synthetic`]: seeded data from known systems, for tests and benchmarks.

pub mod armax;
pub mod fit;
mod lsq;
pub mod model;
pub mod poly;
pub mod recording;
pub mod synthetic;

#[cfg(test)]
mod tests;

pub use armax::{nrmse_fit_percent, Armax, Orders};
pub use fit::{pem, FitError, FitProgress, PemEstimate, PemOptions, StopReason};
pub use model::{ArmaxModel, FitMetrics, ModelFileError, ModelProblem, Offsets};
