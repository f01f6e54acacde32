//! Closed-loop inverse kinematics of the PA-10's first five joints with a secondary task in the
//! Jacobian's null space (Artemiadis, Katsiaris & Kyriakopoulos, section 2.3.2, eqs. 13–16; Sciavicco
//! & Siciliano, *Modeling and control of robot manipulators*, 1996, section 3.7):
//!
//! q̇ = J†(q) K e + (I₅ − J⁺(q) J(q)) q̇_d,  e = p_d − p(q),  q̇_d = k_a ∂G/∂q  (eqs. 14–16)
//!
//! with ṗ_d = 0 as the paper sets it, K = diag(k₁ … k₄) (eq. 16) and G the objective of
//! [`objective`]. One call of [`Clik::velocity`] is one loop; [`Clik::solve`] integrates
//! q ← q + Δt q̇ (the textbook discrete CLIK) until the pose is reached.
//!
//! Choices where the paper is silent:
//! - **Damping.** J† is the damped least-squares inverse Σ σᵢ/(σᵢ² + λ²) vᵢuᵢᵀ from the SVD
//!   J = U Σ Vᵀ, with the variable damping of Nakamura & Hanafusa (1986), as Chiaverini writes it:
//!   λ² = 0 while the smallest singular value σ_min ≥ ε, λ² = (1 − (σ_min/ε)²) λ²_max below it
//!   (defaults ε = 0.02, λ_max = 0.05, in the pose's mixed units m and rad). Away from
//!   singularities J† is eq. 12's Jᵀ(JJᵀ)⁻¹ exactly.
//! - **Null space.** The projector is I₅ − V_r V_rᵀ from the same SVD (V_r the right singular
//!   vectors of the non-zero singular values, those above 1e-12 · σ_max): the exact orthogonal
//!   projector onto J's null space, so J (I − J⁺J) q̇_d = 0 to machine precision even where the
//!   task part is damped (eq. 13 with the damped J† in the projector would let the secondary task
//!   move the hand near a singularity).
//! - **Limits.** The task part J†Ke is scaled as a whole (its direction kept) so that no joint
//!   exceeds its speed limit, then the null-space part by the largest factor in [0, 1] that keeps
//!   the sum within the limits (the task keeps its priority: far from the human data ∇ ln p is
//!   large, and scaling the sum would starve the task); then each joint is stopped short of its angle limit less a margin (that joint's
//!   velocity is cut to what reaches the margin in one loop; the closed loop corrects the task
//!   error this leaves).
//! - **Error clamping** (Buss & Kim 2005): a loop asks at most `max_step_m` (default 5 mm) of
//!   each position axis and `max_step_rad` (default 0.02 rad) of the roll, Kₖeₖ Δt being clamped to
//!   them. The roll of eq. 36 is singular where the forearm frame's x axis is vertical (r₃₂ = r₃₃ = 0;
//!   human forearms pass there), and near it a full step of the linearised roll lands far from the
//!   prediction: unclamped, the loop locks into a two-loop cycle there. Clamped, it still loses the
//!   roll for a while when a self-motion crosses that set (the roll is not defined on it): a limit
//!   of the paper's task vector, not of the loop.
//! - **Null-space speed.** ‖(I − J⁺J) q̇_d‖ is capped at `max_null_space_rad_s` (default
//!   0.5 rad/s): far from the human data ∇ ln p is steep, and a fast self-motion drifts the task at
//!   second order faster than the loop corrects it.
//! - **Convergence.** The paper's footnote 5: |eₓ|, |e_y|, |e_z| ≤ 1 mm and |e_r| ≤ 1°; the roll
//!   error is wrapped into (−π, π].

pub mod objective;

use nalgebra::{Matrix5, SMatrix, Vector4, Vector5, SVD};

use crate::shared::kinematics::pa10_arm5::{pose_and_jacobian, Jacobian4x5, Joints5, Pose4};
use crate::shared::kinematics::wrap_angle;
use objective::Objective;

/// How the loop runs: gains, step, tolerances, damping and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClikSettings {
    /// K of eq. 16: k₁, k₂, k₃ (position, 1/s) and k₄ (roll, 1/s).
    pub gains_per_s: [f64; 4],
    /// k_a of eq. 14 (> 0; its unit is rad² per second per unit of G).
    pub null_space_gain: f64,
    /// The loop's period, s (the paper's 500 Hz: 0.002).
    pub dt_s: f64,
    /// Convergence: per position axis, m (footnote 5: 0.001).
    pub tolerance_m: f64,
    /// Convergence: roll, rad (footnote 5: 1°).
    pub tolerance_rad: f64,
    /// The most one loop asks of the position, m (Kₖeₖ Δt is clamped to it; error clamping).
    pub max_step_m: f64,
    /// The most one loop asks of the roll, rad.
    pub max_step_rad: f64,
    /// The largest null-space velocity ‖(I − J⁺J) q̇_d‖, rad/s (larger ones are scaled down to it).
    pub max_null_space_rad_s: f64,
    /// ε: below this smallest singular value the pseudo-inverse is damped.
    pub singular_threshold: f64,
    /// λ_max: the damping at a singularity.
    pub max_damping: f64,
    /// ±limits of joints 1…5, rad.
    pub joint_limits_rad: [f64; 5],
    /// Speed limits of joints 1…5, rad/s.
    pub speed_limits_rad_s: [f64; 5],
    /// How far inside its angle limit a joint is stopped, rad.
    pub limit_margin_rad: f64,
}

/// One loop's outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loop {
    /// q̇ of eq. 15 after the limits, rad/s.
    pub velocity: Joints5,
    /// e = p_d − p(q) before this loop's motion: m, m, m, rad.
    pub error: Pose4,
    /// e was within the tolerance.
    pub converged: bool,
    /// G(q).
    pub objective: f64,
    /// The null-space part (I − J⁺J) q̇_d, rad/s (before the limits).
    pub null_space: Joints5,
    /// The factor the speed limits scaled the task part by (1 when no limit was reached).
    pub speed_scale: f64,
}

/// The outcome of [`Clik::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    pub q: Joints5,
    /// The loops (velocity steps) taken before the error was within the tolerance.
    pub loops: u32,
    pub converged: bool,
}

/// The inverse kinematics' loop, over any [`Objective`].
#[derive(Clone, Debug)]
pub struct Clik {
    pub settings: ClikSettings,
}

/// The SVD's iteration cap (a 4 × 5 SVD converges in a few tens).
const SVD_MAX_ITERATIONS: usize = 200;

impl Clik {
    pub fn new(settings: ClikSettings) -> Clik {
        Clik { settings }
    }

    /// e within footnote 5's tolerance.
    pub fn within_tolerance(&self, e: &Pose4) -> bool {
        let s = &self.settings;
        e[..3].iter().all(|v| v.abs() <= s.tolerance_m) && e[3].abs() <= s.tolerance_rad
    }

    /// One loop at q towards `target` (eq. 15 with the limits). `None` when q or the target is not
    /// finite or the SVD does not converge.
    pub fn velocity<O: Objective>(
        &self,
        q: &Joints5,
        target: &Pose4,
        objective: &mut O,
    ) -> Option<Loop> {
        if !q.iter().chain(target).all(|v| v.is_finite()) {
            return None;
        }
        let (p, j) = pose_and_jacobian(q);
        let error = [
            target[0] - p[0],
            target[1] - p[1],
            target[2] - p[2],
            wrap_angle(target[3] - p[3]),
        ];
        let mut grad = [0.0; 5];
        let g = objective.evaluate(q, &mut grad);
        let s = &self.settings;
        let ke = Vector4::from_fn(|i, _| {
            let most = if i < 3 { s.max_step_m } else { s.max_step_rad } / s.dt_s;
            (s.gains_per_s[i] * error[i]).clamp(-most, most)
        });
        let qd = Vector5::from_fn(|i, _| s.null_space_gain * grad[i]);
        let (task, projector) = self.task_and_projector(&j, &ke)?;
        let mut null = projector * qd;
        let n = null.norm();
        if n > s.max_null_space_rad_s {
            null *= s.max_null_space_rad_s / n;
        }
        if !task.iter().chain(null.iter()).all(|x| x.is_finite()) {
            return None;
        }
        let (v, speed_scale) = self.limit(q, &task, &null);
        Some(Loop {
            velocity: v.into(),
            error,
            converged: self.within_tolerance(&error),
            objective: g,
            null_space: null.into(),
            speed_scale,
        })
    }

    /// J†K e (damped) and I − V_r V_rᵀ, from one SVD of J.
    fn task_and_projector(
        &self,
        j: &Jacobian4x5,
        ke: &Vector4<f64>,
    ) -> Option<(Vector5<f64>, Matrix5<f64>)> {
        let svd = SVD::try_new(*j, true, true, f64::EPSILON, SVD_MAX_ITERATIONS)?;
        let (u, vt) = (svd.u?, svd.v_t?);
        let sv = svd.singular_values;
        let s_max = sv.max();
        let s_min = sv.min();
        let (eps, lmax) = (self.settings.singular_threshold, self.settings.max_damping);
        let lambda2 = if s_min >= eps {
            0.0
        } else {
            (1.0 - (s_min / eps).powi(2)) * lmax * lmax
        };
        let mut task = Vector5::zeros();
        let mut range = Matrix5::zeros();
        for i in 0..4 {
            let si = sv[i];
            let vi: SMatrix<f64, 5, 1> = vt.row(i).transpose();
            if si > 1e-12 * s_max {
                range += vi * vi.transpose();
            }
            let denom = si * si + lambda2;
            if denom > 0.0 {
                let ui_e = u.column(i).dot(ke);
                task += vi * (si / denom * ui_e);
            }
        }
        Some((task, Matrix5::identity() - range))
    }

    /// Applies the speed and angle limits to `task + null` at `q`, the task first: the task part is
    /// scaled as a whole to fit the speed limits, then the null-space part by the largest factor in
    /// [0, 1] that keeps the sum within them; then the angle limits. Returns the task's scale.
    fn limit(&self, q: &Joints5, task: &Vector5<f64>, null: &Vector5<f64>) -> (Vector5<f64>, f64) {
        let s = &self.settings;
        let speed = &s.speed_limits_rad_s;
        let mut scale: f64 = 1.0;
        for i in 0..5 {
            let over = task[i].abs() / speed[i];
            if over > 1.0 {
                scale = scale.min(1.0 / over);
            }
        }
        let task = task * scale;
        let mut share: f64 = 1.0;
        for i in 0..5 {
            let (t, n) = (task[i], null[i]);
            if n.abs() > 0.0 {
                let room = if n > 0.0 { speed[i] - t } else { speed[i] + t };
                share = share.min((room / n.abs()).max(0.0));
            }
        }
        let mut v = task + null * share;
        for i in 0..5 {
            let bound = (s.joint_limits_rad[i] - s.limit_margin_rad).max(0.0);
            let lo = (-bound - q[i]) / s.dt_s;
            let hi = (bound - q[i]) / s.dt_s;
            v[i] = v[i].max(lo).min(hi);
        }
        (v, scale)
    }

    /// Integrates q ← q + Δt q̇ from `q0` until the pose is within the tolerance or `max_loops`
    /// loops have run.
    pub fn solve<O: Objective>(
        &self,
        q0: &Joints5,
        target: &Pose4,
        objective: &mut O,
        max_loops: u32,
    ) -> Solution {
        let mut q = *q0;
        for loops in 0..=max_loops {
            let Some(step) = self.velocity(&q, target, objective) else {
                break;
            };
            if step.converged {
                return Solution {
                    q,
                    loops,
                    converged: true,
                };
            }
            if loops == max_loops {
                break;
            }
            for (qi, vi) in q.iter_mut().zip(step.velocity) {
                *qi += self.settings.dt_s * vi;
            }
        }
        Solution {
            q,
            loops: max_loops,
            converged: false,
        }
    }
}

#[cfg(test)]
mod tests;
