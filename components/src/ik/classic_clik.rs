//! `ik.classic_clik`: the "traditional" closed-loop inverse kinematics the biomimetic one is compared
//! with (Artemiadis, Katsiaris & Kyriakopoulos, section 3.2.2; Sciavicco & Siciliano 1996, 3.7).

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::biomimetic_clik::runner::{self, ClikParams, ClikPorts, ClikRunner};
use crate::shared::clik::objective::ClassicObjective;

/// The same loop as `ik.biomimetic_clik` (eq. 15, same ports, same damping, limits and threshold),
/// with the secondary task the paper's "traditional" method uses — away from the joint limits and
/// from singular configurations: G = w_M(q) + c·w_JL(q), the manipulability √det(JJᵀ) and the
/// joint-limit distance −(1/2n) Σ ((qᵢ − q̄ᵢ)/(q_iM − q_im))² (Sciavicco & Siciliano eqs. 3.56–3.57;
/// see [`crate::shared::clik::objective::ClassicObjective`]).
///
/// Ports: as `ik.biomimetic_clik` (`target` in; `velocity`, `joints`, `error`, `converged`, `stats`
/// out).
///
/// Choices (the paper gives none): c = `joint_limit_weight` = 1; k_a = 2 rad²/s, which with
/// ∂w_M/∂q of order 0.1–1 per rad gives null-space speeds of the order of the biomimetic loop's.
pub struct ClassicClik {
    runner: ClikRunner,
    objective: ClassicObjective,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ClassicClikParams {
    /// k_a of eq. 14, rad²/s (0 to 1e6). Default 2.
    #[serde(default = "default_gain")]
    pub null_space_gain: f64,
    /// c, the joint-limit term's weight against the manipulability (0 to 1e6). Default 1.
    #[serde(default = "one")]
    pub joint_limit_weight: f64,
    /// The loop: gains, thresholds, damping, limits, initial joints.
    #[serde(default)]
    pub clik: ClikParams,
}

fn default_gain() -> f64 {
    2.0
}
fn one() -> f64 {
    1.0
}

impl ComponentKind for ClassicClik {
    type Params = ClassicClikParams;
    type Ports = ClikPorts;
    const KIND: &'static str = "ik.classic_clik";
    const DOC: &'static str =
        "Classic CLIK of the PA-10's 5 joints: eq. 15 with manipulability and joint-limit avoidance in the null space.";

    fn declare(
        p: &ClassicClikParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ClikPorts, BuildError> {
        p.clik.check(p.null_space_gain, cx.rate().as_hz_f64())?;
        if !(p.joint_limit_weight >= 0.0 && p.joint_limit_weight <= 1e6) {
            return Err(BuildError::param(
                "joint_limit_weight",
                format!("must be from 0 to 1e6, not {:?}", p.joint_limit_weight),
            ));
        }
        Ok(runner::declare(cx))
    }

    fn build(p: &ClassicClikParams, ports: ClikPorts, env: &BuildEnv) -> Result<Self, BuildError> {
        Ok(ClassicClik {
            runner: ClikRunner::new(ports, &p.clik, p.null_space_gain, env.rate.as_hz_f64()),
            objective: ClassicObjective {
                joint_limit_weight: p.joint_limit_weight,
                joint_limits_rad: p.clik.joint_limits_rad,
            },
        })
    }
}

impl Component for ClassicClik {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        self.runner.step(ctx, &mut self.objective)
    }
}
