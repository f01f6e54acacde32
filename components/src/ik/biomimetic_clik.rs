//! `ik.biomimetic_clik`: the biomimetic closed-loop inverse kinematics of Artemiadis, Katsiaris &
//! Kyriakopoulos (section 2.3.2, eqs. 13–17) for the PA-10's first five joints.

use std::path::PathBuf;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::bayes::model::BiomimeticModel;
use crate::shared::clik::objective::{BiomimeticObjective, BiomimeticScalar};
use runner::{ClikParams, ClikPorts, ClikRunner};

pub mod runner;

/// One loop of eq. 15 per tick (run it at 500 Hz, the paper's ARCNET rate):
/// q̇ = J†K e + (I₅ − J⁺J) k_a ∂G/∂q, e = p_d − p(q), with p = [x y z r] and J the 4 × 5 Jacobian of
/// eq. 11 ([`crate::shared::kinematics::pa10_arm5`]) and G the learned model of human arm motion
/// ([`crate::shared::clik::objective`]: by default G = ln p(q), the logarithm of eq. 6's joint
/// density, the scalar eq. 14 needs where eq. 17 writes the vector [g₁ … g₅]; `objective = "sum_g"`
/// takes Σ gᵢ instead). The loop's q is integrated, q ← q + Δt q̇ (the textbook discrete CLIK), and
/// q̇ is sent to the PA-10 in velocity mode; give `driver.pa10_sim` the same initial joints. Damping,
/// limits, error clamping and convergence are those of [`crate::shared::clik`].
///
/// Ports:
/// - in `target` (f64 × 4): p_d, the wrist x, y, z from the shoulder (m, the human shoulder frame's
///   coordinates, which are the robot's: see `pa10_arm5`) and the roll r_d (rad) — the equivalent
///   point of `estimator.equivalent_points`;
/// - out `velocity` (f64 × 7, rad/s): q̇ for the PA-10's joints 1…7 (6 and 7 held at 0);
/// - out `joints` (f64 × 5, rad): the loop's q (this tick's, before the step);
/// - out `error` (f64 × 4): e (m, m, m, rad); `converged` (bool): e within 1 mm per axis and 1°;
/// - out `stats` (named `poses`, `converged_poses`, `loops`, `objective`): the poses received so
///   far, how many converged before the next arrived, the loops those took in total (a pose's loops
///   are counted from the tick it arrives to the first tick its error is within the threshold), G(q).
///
/// Choices: robot joint i is the model's joint i (q_R = q, `pa10_arm5`); the model's angles are
/// degrees, so ∂G/∂q_rad = (180/π) ∂G/∂q_deg and k_a is per rad². The default k_a = 0.5 rad²/s
/// gives a null-space time constant of about 0.1 s on a mixture component 15° wide (the paper gives
/// no value). Before the first target, and on a tick whose loop cannot be computed (a target that
/// is not finite), it sends zero velocity.
pub struct BiomimeticClik {
    runner: ClikRunner,
    objective: BiomimeticObjective,
}

/// Which scalar of the model drives the null space.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveChoice {
    /// G = ln p(q) = Σ ln gᵢ (eq. 6's logarithm).
    #[default]
    LogDensity,
    /// G = Σ gᵢ (eq. 17's entries added).
    SumG,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BiomimeticClikParams {
    /// The model file of `myoflow fit biomimetic` (five joints q1 … q5), relative to the graph.
    pub model: PathBuf,
    /// The scalar G: "log_density" (default) or "sum_g".
    #[serde(default)]
    pub objective: ObjectiveChoice,
    /// k_a of eq. 14, rad²/s per unit of G (0 to 1e6). Default 0.5.
    #[serde(default = "default_gain")]
    pub null_space_gain: f64,
    /// The loop: gains, thresholds, damping, limits, initial joints.
    #[serde(default)]
    pub clik: ClikParams,
}

fn default_gain() -> f64 {
    0.5
}

impl ComponentKind for BiomimeticClik {
    type Params = BiomimeticClikParams;
    type Ports = ClikPorts;
    const KIND: &'static str = "ik.biomimetic_clik";
    const DOC: &'static str =
        "Biomimetic CLIK of the PA-10's 5 joints: eq. 15 with the learned arm-motion model's ln p in the null space.";

    fn declare(
        p: &BiomimeticClikParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ClikPorts, BuildError> {
        p.clik.check(p.null_space_gain, cx.rate().as_hz_f64())?;
        Ok(runner::declare(cx))
    }

    fn build(
        p: &BiomimeticClikParams,
        ports: ClikPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let path = env.resolve(&p.model);
        let model = BiomimeticModel::load(&path).map_err(|e| BuildError::param("model", e))?;
        let scalar = match p.objective {
            ObjectiveChoice::LogDensity => BiomimeticScalar::LogDensity,
            ObjectiveChoice::SumG => BiomimeticScalar::SumG,
        };
        let objective = BiomimeticObjective::new(&model, scalar)
            .map_err(|e| BuildError::param("model", format!("`{}`: {e}", path.display())))?;
        Ok(BiomimeticClik {
            runner: ClikRunner::new(ports, &p.clik, p.null_space_gain, env.rate.as_hz_f64()),
            objective,
        })
    }
}

impl Component for BiomimeticClik {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.runner.step(ctx, &mut self.objective)
    }
}

#[cfg(test)]
#[path = "biomimetic_clik/tests.rs"]
mod tests;
