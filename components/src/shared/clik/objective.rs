//! The objectives G(q) whose gradient drives the null-space motion of eq. 14, q̇_d = k_a ∂G/∂q:
//!
//! - [`BiomimeticObjective`], the learned model of human arm motion (eqs. 6, 9, 17). Eq. 17 writes
//!   G = [g₁ … g₅]ᵀ, a vector, where eq. 14 needs a scalar (its gradient must be a joint velocity).
//!   The default here is **G = ln p(q) = Σᵢ ln gᵢ**, the logarithm of eq. 6's joint density:
//!   (1) it is maximised exactly where eq. 6's p is, the configurations the tree of eq. 5 holds most
//!   human — the paper's footnote 3 asks for configurations that "maximize G" and its section 2.3.1
//!   for ones that maximise every gᵢ, which for a product is the same as maximising the product;
//!   (2) every factor enters on an equal footing whatever its scale, while in Σ gᵢ a sharp factor
//!   (a density of 0.05/deg) drowns a broad one (0.005/deg); (3) its gradient Σₖ rₖ ∇ ln 𝒩ₖ stays
//!   finite far from the data, where each gᵢ — a ratio of two separately fitted mixtures, so not
//!   bounded by 1 as section 2.3.1 says — over- or underflows (on the shipped model at 1146° on every
//!   joint Σ gᵢ is +∞; a test). `SumG` (G = Σ gᵢ, eq. 17's entries added) is kept to compare: on
//!   `graphs/biomimetic_ik.toml` (seeds 1, 2) its mean RMS distance to the human joints is 55.6° and
//!   42.0° against ln p's 23.9° and 21.4° — no better than no secondary task at all (48.2°, 68.2°).
//!   The model is in degrees (its angles were rounded to whole degrees); q is in radians, so
//!   ∂G/∂q_rad = (180/π) ∂G/∂q_deg. Robot joint i is the model's joint i (q_R = q, see
//!   [`crate::shared::kinematics::pa10_arm5`]).
//! - [`ClassicObjective`], the "traditional" CLIK the paper compares with (section 3.2.2, after
//!   Sciavicco & Siciliano section 3.7.1): G = w_M(q) + c·w_JL(q), the manipulability
//!   w_M = √det(JJᵀ) (their eq. 3.56) keeping the arm away from singularities and the distance from
//!   the joint limits w_JL = −(1/2n) Σᵢ ((qᵢ − q̄ᵢ)/(q_iM − q_im))² (their eq. 3.57, q̄ the range's
//!   middle). ∂w_JL/∂q is analytic; ∂w_M/∂q is by central differences (h = 1e-6 rad; ten Jacobians),
//!   as the textbook's gradient projection is usually implemented.

use crate::shared::bayes::density::{DensityEvaluation, TreeDensity};
use crate::shared::bayes::model::BiomimeticModel;
use crate::shared::kinematics::pa10_arm5::{manipulability, Joints5};

/// G(q) and ∂G/∂q (per rad) at q (rad).
pub trait Objective {
    fn evaluate(&mut self, q: &Joints5, grad: &mut Joints5) -> f64;
}

/// No secondary task: q̇_d = 0 (eq. 12's minimum-norm solution).
pub struct NoObjective;

impl Objective for NoObjective {
    fn evaluate(&mut self, _q: &Joints5, grad: &mut Joints5) -> f64 {
        *grad = [0.0; 5];
        0.0
    }
}

/// Which scalar of the model is G.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BiomimeticScalar {
    /// ln p(q) = Σ ln gᵢ (eq. 6's logarithm; the default).
    LogDensity,
    /// Σ gᵢ (eq. 17's entries added).
    SumG,
}

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// G from the learned tree of Gaussian mixtures.
#[derive(Clone, Debug)]
pub struct BiomimeticObjective {
    density: TreeDensity,
    evaluation: DensityEvaluation,
    scalar: BiomimeticScalar,
}

/// A model that does not have the five joints of the arm.
#[derive(Clone, Copy, Debug, thiserror::Error, PartialEq, Eq)]
#[error("the model has {0} joints; the PA-10's inverse kinematics needs five (q1 … q5)")]
pub struct NotFiveJoints(pub usize);

impl BiomimeticObjective {
    pub fn new(
        model: &BiomimeticModel,
        scalar: BiomimeticScalar,
    ) -> Result<BiomimeticObjective, NotFiveJoints> {
        if model.len() != 5 {
            return Err(NotFiveJoints(model.len()));
        }
        let density = TreeDensity::new(model);
        Ok(BiomimeticObjective {
            evaluation: density.evaluation(),
            density,
            scalar,
        })
    }
}

impl Objective for BiomimeticObjective {
    fn evaluate(&mut self, q: &Joints5, grad: &mut Joints5) -> f64 {
        let q_deg = q.map(|v| v * DEG_PER_RAD);
        if self.density.evaluate(&q_deg, &mut self.evaluation).is_err() {
            // Checked at construction: the model has five joints.
            *grad = [0.0; 5];
            return f64::NAN;
        }
        let e = &self.evaluation;
        match self.scalar {
            BiomimeticScalar::LogDensity => {
                for (g, d) in grad.iter_mut().zip(&e.grad_log_density) {
                    *g = DEG_PER_RAD * d;
                }
                e.log_density
            }
            BiomimeticScalar::SumG => {
                for (j, g) in grad.iter_mut().enumerate() {
                    *g = DEG_PER_RAD * (0..5).map(|i| e.dg_dq[i * 5 + j]).sum::<f64>();
                }
                e.g.iter().sum()
            }
        }
    }
}

/// G = w_M + c·w_JL (Sciavicco & Siciliano).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassicObjective {
    /// c, the weight of the joint-limit term against the manipulability.
    pub joint_limit_weight: f64,
    /// ±limits of joints 1…5, rad (q̄ = 0, q_M − q_m = 2 × limit).
    pub joint_limits_rad: [f64; 5],
}

/// The central-difference step of ∂w_M/∂q, rad.
const MANIPULABILITY_STEP: f64 = 1e-6;

impl ClassicObjective {
    /// w_JL and its gradient.
    fn joint_limits(&self, q: &Joints5, grad: &mut Joints5) -> f64 {
        let n = 5.0;
        let mut w = 0.0;
        for i in 0..5 {
            let range = 2.0 * self.joint_limits_rad[i];
            w -= (q[i] / range).powi(2) / (2.0 * n);
            grad[i] = -q[i] / (n * range * range);
        }
        w
    }
}

impl Objective for ClassicObjective {
    fn evaluate(&mut self, q: &Joints5, grad: &mut Joints5) -> f64 {
        let mut jl = [0.0; 5];
        let w_jl = self.joint_limits(q, &mut jl);
        let h = MANIPULABILITY_STEP;
        for i in 0..5 {
            let (mut qp, mut qm) = (*q, *q);
            qp[i] += h;
            qm[i] -= h;
            let d = (manipulability(&qp) - manipulability(&qm)) / (2.0 * h);
            grad[i] = d + self.joint_limit_weight * jl[i];
        }
        manipulability(q) + self.joint_limit_weight * w_jl
    }
}
