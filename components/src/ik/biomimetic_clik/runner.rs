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
    /// "per_tick" (default): one loop per tick, its q̇ sent to the robot — the loop runs in real
    /// time through the robot's speed limits. "per_pose": on each new target the loop runs to
    /// convergence at once (at most `max_loops_per_pose` loops, warm-started from the previous
    /// solution: the paper's "loops to converge"), and the robot is sent velocities that track
    /// the solution, (q_sol − q_sent)·`tracking_gain_per_s` within the speed limits.
    pub mode: ClikMode,
    /// per_pose: the most loops one pose may take (1 to 100 000). Default 1000.
    pub max_loops_per_pose: u32,
    /// per_pose: the robot's tracking gain, 1/s (positive, at most 0.9 × the rate). Default 50.
    pub tracking_gain_per_s: f64,
}

/// How the loop meets the robot's rate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ClikMode {
    /// One loop per tick.
    #[default]
    PerTick,
    /// Every pose solved to convergence when it arrives.
    PerPose,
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
            mode: ClikMode::PerTick,
            max_loops_per_pose: 1000,
            tracking_gain_per_s: 50.0,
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
        if !(0.0..=1e6).contains(&null_space_gain) {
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
            positive_at_most(
                &format!("clik.speed_limits_rad_s[{i}]"),
                speed,
                MAX_SPEED_RAD_S,
            )?;
            let q = self.initial_rad[i];
            if q.is_nan() || q.abs() > limit {
                return Err(BuildError::param(
                    &format!("clik.initial_rad[{i}]"),
                    format!("joint {} is {q:?} rad, outside its limit ±{limit}", i + 1),
                ));
            }
        }
        if !(1..=100_000).contains(&self.max_loops_per_pose) {
            return Err(BuildError::param(
                "clik.max_loops_per_pose",
                "must be from 1 to 100000",
            ));
        }
        positive_at_most(
            "clik.tracking_gain_per_s",
            self.tracking_gain_per_s,
            0.9 * rate_hz,
        )?;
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
    /// per_pose: the joints sent to the robot so far (what its encoders read).
    sent: Joints5,
    mode: ClikMode,
    max_loops: u32,
    tracking_gain: f64,
    /// per_pose: the current solution's error, convergence and G.
    solved: Option<(Pose4, bool, f64)>,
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
            sent: p.initial_rad,
            mode: p.mode,
            max_loops: p.max_loops_per_pose,
            tracking_gain: p.tracking_gain_per_s,
            pending: None,
            solved: None,
            poses: 0,
            converged_poses: 0,
            loops: 0,
        }
    }

    /// One tick: one loop (per_tick) or a pose solved and tracked (per_pose).
    pub fn step<O: Objective>(
        &mut self,
        ctx: &mut StepContext<'_>,
        objective: &mut O,
    ) -> Result<(), ComponentError> {
        if ctx.stamp(self.ports.target).is_some() && ctx.is_stale(self.ports.target) {
            // The target went stale (its host lost, frozen or restarting, when the link has a
            // `max_age`): command nothing, so the robot's own `max_age` holds it; the solution is
            // kept for when targets come back.
            let p = self.ports;
            ctx.skip(p.velocity);
            ctx.skip(p.joints);
            ctx.skip(p.error);
            ctx.skip(p.converged);
            ctx.skip(p.stats);
            return Ok(());
        }
        match self.mode {
            ClikMode::PerTick => self.step_per_tick(ctx, objective),
            ClikMode::PerPose => self.step_per_pose(ctx, objective),
        }
    }

    /// per_pose: a new target is solved to convergence from the previous solution; the robot is
    /// sent the velocity that tracks the solution.
    fn step_per_pose<O: Objective>(
        &mut self,
        ctx: &mut StepContext<'_>,
        objective: &mut O,
    ) -> Result<(), ComponentError> {
        let ports = self.ports;
        if ctx.stamp(ports.target).is_some() {
            let t = ctx.read(ports.target);
            let target: Pose4 = [t[0], t[1], t[2], t[3]];
            if ctx.has_new(ports.target) && target.iter().all(|v| v.is_finite()) {
                self.poses += 1;
                let sol = self.clik.solve(&self.q, &target, objective, self.max_loops);
                self.q = sol.q;
                if sol.converged {
                    self.converged_poses += 1;
                    self.loops += u64::from(sol.loops);
                }
                // The solution holds until the next pose: its error and G are computed once.
                if let Some(l) = self.clik.velocity(&self.q, &target, objective) {
                    self.solved = Some((l.error, l.converged, l.objective));
                }
            }
            if let Some((error, converged, objective)) = self.solved {
                ctx.write(ports.error, &error);
                ctx.write_bool(ports.converged, 0, converged);
                let stats = [self.poses, self.converged_poses, self.loops].map(|v| v as f64);
                ctx.write(ports.stats, &[stats[0], stats[1], stats[2], objective]);
            }
        }
        let s = &self.clik.settings;
        let mut velocity = [0.0; 7];
        for (i, out) in velocity.iter_mut().take(5).enumerate() {
            let v = (self.q[i] - self.sent[i]) * self.tracking_gain;
            *out = v.clamp(-s.speed_limits_rad_s[i], s.speed_limits_rad_s[i]);
        }
        ctx.write(ports.velocity, &velocity);
        ctx.write(ports.joints, &self.q);
        for (q, v) in self.sent.iter_mut().zip(&velocity) {
            *q += s.dt_s * v;
        }
        Ok(())
    }

    /// per_tick: one loop towards the newest target (none before the first), q integrated.
    fn step_per_tick<O: Objective>(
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
