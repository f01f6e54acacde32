//! What `ik.biomimetic_clik` and `ik.classic_clik` share: the loop's params (checked once, when the
//! graph loads), its ports, and the tick: one loop of [`crate::shared::clik`] per tick, the joints
//! integrated, the joint velocities sent, the loops each pose took counted.

use myoflow_engine::{
    BoolOutput, BuildError, ComponentError, DeclareContext, Input, Output, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::clik::objective::Objective;
use crate::shared::clik::{Clik, ClikSettings};
use crate::shared::kinematics::pa10::{JOINT_LIMITS_RAD, JOINT_SPEED_LIMITS_RAD_S};
use crate::shared::kinematics::pa10_arm5::{Joints5, Pose4};

/// The loop's params (a `clik` sub-table; every field has a default).
#[derive(Clone, Debug, Deserialize, Serialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ClikParams {
    /// K of eq. 16: k₁ … k₃ (position) and k₄ (roll), 1/s (positive, at most 0.9 × the rate so a
    /// loop never overshoots; the paper gives none). Default 250 each: e halves in one 500 Hz loop.
    pub gains_per_s: [f64; 4],
    /// Footnote 5's convergence threshold per position axis, mm. Default 1.
    pub tolerance_mm: f64,
    /// Footnote 5's roll threshold, degrees. Default 1.
    pub tolerance_deg: f64,
    /// ε of the variable damping (the smallest singular value below which J† is damped). Default 0.02.
    pub singular_threshold: f64,
    /// λ_max, the damping at a singularity. Default 0.05.
    pub max_damping: f64,
    /// Error clamping: the most one loop asks of each position axis, m. Default 0.005.
    pub max_step_m: f64,
    /// Error clamping: the most one loop asks of the roll, rad. Default 0.02.
    pub max_step_rad: f64,
    /// The largest null-space joint velocity, rad/s. Default 0.5.
    pub max_null_space_rad_s: f64,
    /// ±limits of joints 1…5, rad (default: the PA10-7C's, as `driver.pa10_sim`).
    pub joint_limits_rad: [f64; 5],
    /// Speed limits of joints 1…5, rad/s (default: the PA10-7C's).
    pub speed_limits_rad_s: [f64; 5],
    /// How far inside its limit a joint is stopped, rad. Default 0.02.
    pub limit_margin_rad: f64,
    /// The joints at start, rad: give the PA-10 driver the same (its `initial_rad`, joints 6 and 7
    /// at 0). Default [0, 0.6, 0, 1.4, 0].
    pub initial_rad: [f64; 5],
}

impl Default for ClikParams {
    fn default() -> ClikParams {
        let mut limits = [0.0; 5];
        limits.copy_from_slice(&JOINT_LIMITS_RAD[..5]);
        let mut speeds = [0.0; 5];
        speeds.copy_from_slice(&JOINT_SPEED_LIMITS_RAD_S[..5]);
        ClikParams {
            gains_per_s: [250.0; 4],
            tolerance_mm: 1.0,
            tolerance_deg: 1.0,
            singular_threshold: 0.02,
            max_damping: 0.05,
            max_step_m: 0.005,
            max_step_rad: 0.02,
            max_null_space_rad_s: 0.5,
            joint_limits_rad: limits,
            speed_limits_rad_s: speeds,
            limit_margin_rad: 0.02,
            initial_rad: [0.0, 0.6, 0.0, 1.4, 0.0],
        }
    }
}

/// The widest joint limit and the highest speed accepted (those of `driver.pa10_sim`).
const MAX_LIMIT_RAD: f64 = 1e3;
const MAX_SPEED_RAD_S: f64 = 1e3;

fn positive_at_most(key: &str, v: f64, max: f64) -> Result<(), BuildError> {
    if v > 0.0 && v <= max {
        Ok(())
    } else {
        Err(BuildError::param(
            key,
            format!("must be positive and at most {max}, not {v:?}"),
        ))
    }
}

impl ClikParams {
    /// Refuses, at its key, what would make no loop or an unstable one.
    pub fn check(&self, null_space_gain: f64, rate_hz: f64) -> Result<(), BuildError> {
        for (i, k) in self.gains_per_s.iter().enumerate() {
            positive_at_most(&format!("clik.gains_per_s[{i}]"), *k, 0.9 * rate_hz)?;
        }
        if !(null_space_gain >= 0.0 && null_space_gain <= 1e6) {
            return Err(BuildError::param(
                "null_space_gain",
                format!("must be from 0 to 1e6, not {null_space_gain:?}"),
            ));
        }
        positive_at_most("clik.tolerance_mm", self.tolerance_mm, 1e3)?;
        positive_at_most("clik.tolerance_deg", self.tolerance_deg, 180.0)?;
        positive_at_most("clik.singular_threshold", self.singular_threshold, 1e3)?;
        positive_at_most("clik.max_damping", self.max_damping, 1e3)?;
        positive_at_most("clik.max_step_m", self.max_step_m, 10.0)?;
        positive_at_most("clik.max_step_rad", self.max_step_rad, 10.0)?;
        positive_at_most("clik.max_null_space_rad_s", self.max_null_space_rad_s, 1e3)?;
        for i in 0..5 {
            let limit = self.joint_limits_rad[i];
            positive_at_most(&format!("clik.joint_limits_rad[{i}]"), limit, MAX_LIMIT_RAD)?;
            let speed = self.speed_limits_rad_s[i];
            positive_at_most(&format!("clik.speed_limits_rad_s[{i}]"), speed, MAX_SPEED_RAD_S)?;
            let q = self.initial_rad[i];
            if !(q.abs() <= limit) {
                return Err(BuildError::param(
                    &format!("clik.initial_rad[{i}]"),
                    format!("joint {} is {q:?} rad, outside its limit ±{limit}", i + 1),
                ));
            }
        }
        if !(self.limit_margin_rad >= 0.0 && self.limit_margin_rad <= 1.0) {
            return Err(BuildError::param(
                "clik.limit_margin_rad",
                "must be from 0 to 1 rad",
            ));
        }
        Ok(())
    }

    pub fn settings(&self, null_space_gain: f64, rate_hz: f64) -> ClikSettings {
        ClikSettings {
            gains_per_s: self.gains_per_s,
            null_space_gain,
            dt_s: 1.0 / rate_hz,
            tolerance_m: self.tolerance_mm / 1000.0,
            tolerance_rad: self.tolerance_deg.to_radians(),
            max_step_m: self.max_step_m,
            max_step_rad: self.max_step_rad,
            max_null_space_rad_s: self.max_null_space_rad_s,
            singular_threshold: self.singular_threshold,
            max_damping: self.max_damping,
            joint_limits_rad: self.joint_limits_rad,
            speed_limits_rad_s: self.speed_limits_rad_s,
            limit_margin_rad: self.limit_margin_rad,
        }
    }
}

/// The ports both kinds declare, in this order.
#[derive(Clone, Copy, Debug)]
pub struct ClikPorts {
    target: Input,
    velocity: Output,
    joints: Output,
    error: Output,
    converged: BoolOutput,
    stats: Output,
}

/// The names of the `stats` channels.
pub const STATS: [&str; 4] = ["poses", "converged_poses", "loops", "objective"];

pub fn declare(cx: &mut DeclareContext<'_>) -> ClikPorts {
    ClikPorts {
        target: cx.input(
            "target",
            4,
            "p_d: wrist x, y, z from the shoulder (m) and roll (rad)",
        ),
        velocity: cx.output(
            "velocity",
            7,
            "q̇ of eq. 15 for PA-10 joints 1…7 (6, 7 at 0), rad/s",
        ),
        joints: cx.output("joints", 5, "the loop's q_R1…q_R5, rad"),
        error: cx.output("error", 4, "e = p_d − p(q): m, m, m, rad"),
        converged: cx.bool_output("converged", 1, "e within footnote 5's threshold"),
        stats: cx.named_output(
            "stats",
            &STATS,
            "poses received, poses converged before the next, their loops summed, G(q)",
        ),
    }
}

/// The running loop.
pub struct ClikRunner {
    ports: ClikPorts,
    clik: Clik,
    q: Joints5,
    /// Loops since the current pose arrived, while it has not converged.
    pending: Option<u64>,
    poses: u64,
    converged_poses: u64,
    loops: u64,
}

impl ClikRunner {
    pub fn new(ports: ClikPorts, p: &ClikParams, null_space_gain: f64, rate_hz: f64) -> Self {
        ClikRunner {
            ports,
            clik: Clik::new(p.settings(null_space_gain, rate_hz)),
            q: p.initial_rad,
            pending: None,
            poses: 0,
            converged_poses: 0,
            loops: 0,
        }
    }

    /// One tick: one loop towards the newest target (none before the first), q integrated.
    pub fn step<O: Objective>(
        &mut self,
        ctx: &mut StepContext<'_>,
        objective: &mut O,
    ) -> Result<(), ComponentError> {
        let ports = self.ports;
        let mut velocity = [0.0; 7];
        if ctx.stamp(ports.target).is_some() {
            if ctx.has_new(ports.target) {
                self.poses += 1;
                self.pending = Some(0);
            }
            let t = ctx.read(ports.target);
            let target: Pose4 = [t[0], t[1], t[2], t[3]];
            if let Some(l) = self.clik.velocity(&self.q, &target, objective) {
                if let (true, Some(n)) = (l.converged, self.pending) {
                    self.converged_poses += 1;
                    self.loops += n;
                    self.pending = None;
                }
                if let Some(n) = self.pending.as_mut() {
                    *n += 1;
                }
                velocity[..5].copy_from_slice(&l.velocity);
                ctx.write(ports.error, &l.error);
                ctx.write_bool(ports.converged, 0, l.converged);
                ctx.write(
                    ports.stats,
                    &[
                        self.poses as f64,
                        self.converged_poses as f64,
                        self.loops as f64,
                        l.objective,
                    ],
                );
            }
        }
        ctx.write(ports.velocity, &velocity);
        ctx.write(ports.joints, &self.q);
        let dt = self.clik.settings.dt_s;
        for (q, v) in self.q.iter_mut().zip(&velocity) {
            *q += dt * v;
        }
        Ok(())
    }
}
