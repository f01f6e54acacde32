//! `driver.pa10_sim`: a simulated PA-10 joint position servo (the paper's robot PC runs the PA-10
//! position loop at 400 Hz over ARCNET, section III.A), or joint velocity servo (the biomimetic
//! inverse kinematics' PC sends joint velocities at 500 Hz, Artemiadis, Katsiaris & Kyriakopoulos,
//! section 3.1).

use myoflow_engine::{
    BoolOutput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::kinematics::pa10::{
    forward, planar_joints, JOINT_LIMITS_RAD, JOINT_SPEED_LIMITS_RAD_S,
};

/// Seven joints, each a critically damped second-order position servo with angle and speed limits.
///
/// Model (the paper gives none): per joint, with reference r, q̈ = ω²(r − q) − 2ω q̇ and ω = 2π ·
/// `natural_frequency_hz`, integrated exactly over one tick (zero-order hold on r):
/// (e, v)(t + Δt) = e^{−ωΔt} · [[1 + ωΔt, Δt], [−ω²Δt, 1 − ωΔt]] · (e, v)(t), e = q − r.
/// Then the speed limit: a joint that would move more than `speed_limits_rad_s`·Δt in the tick moves
/// exactly that much (its velocity is that limit), and |q̇| never exceeds the limit; and the angle
/// limit: q is clamped into ±`joint_limits_rad` (velocity zeroed at the stop). A step from rest in r
/// thus gives q(t) = r + (q0 − r)(1 + ωt)e^{−ωt} while the speed limit is not reached.
///
/// With `command_mode = "velocity"` the command is instead the joint velocities, rad/s (the PA-10's
/// servo amplifiers take velocity references over ARCNET): each tick the velocity is clamped to
/// ±`speed_limits_rad_s` (a command beyond it is counted in `clamped_commands`), the joint moves by
/// velocity·Δt (ideal velocity tracking, the paper gives no servo model) and stops at its angle limit
/// (velocity zeroed there). A stale command is zero velocity; a rejected one keeps the previous.
///
/// Each tick first reads the command, then publishes the state at the tick's time, then integrates to
/// the next tick (the measurement is what the encoders read now; a command acts from this tick on).
///
/// Ports:
/// - in `command` (f64 × 7, rad, or rad/s in velocity mode): joint position (velocity) references
///   q_R1…q_R7; give the link a `max_age`;
/// - out `measured` (f64 × 7, rad): joint angles; `velocity` (f64 × 7, rad/s);
/// - out `hand` (f64 × 3, m): the flange position by the full DH chain (eq. 28) in the base frame;
/// - out `holding` (bool × 1): the servo is not following the command input this tick (it is stale,
///   or this tick's command was rejected);
/// - out `rejected_commands` (f64 × 1): how many command samples were refused (a non-finite joint);
///   the servo keeps its previous reference;
/// - out `clamped_commands` (f64 × 1): how many command samples had a joint outside
///   ±`joint_limits_rad` (a huge value included); those joints are clamped to the limit and followed.
///
/// Defence (the engine already drops non-finite samples; the driver still checks): a command is
/// counted once, on the tick its sample arrives; it keeps being held or clamped on later ticks.
/// A stale command (`is_stale`: never received, or older than the link's `max_age`) makes the servo
/// hold the position it had when the command went stale, with zero velocity as the target; a fresh
/// command resumes tracking at once. Before any command the robot holds `initial_rad`.
///
/// Params are refused when they would make no servo or overflow its arithmetic: a natural frequency
/// that is not positive or above [`MAX_NATURAL_FREQUENCY_HZ`], a joint limit above
/// [`MAX_JOINT_LIMIT_RAD`] or a speed limit above [`MAX_JOINT_SPEED_RAD_S`] (or not positive), an
/// initial angle outside its limit.
pub struct Pa10Sim {
    ports: Pa10SimPorts,
    limits: [f64; 7],
    speed: [f64; 7],
    /// e^{AΔt} of the servo's error dynamics, row-major.
    phi: [[f64; 2]; 2],
    dt: f64,
    q: [f64; 7],
    v: [f64; 7],
    reference: [f64; 7],
    mode: CommandMode,
    was_stale: bool,
    rejected: u64,
    clamped: u64,
}

#[derive(Clone, Copy, Debug)]
pub struct Pa10SimPorts {
    command: Input,
    measured: Output,
    velocity: Output,
    hand: Output,
    holding: BoolOutput,
    rejected_commands: Output,
    clamped_commands: Output,
}

/// The highest `natural_frequency_hz` accepted, Hz: far above any servo, it keeps ω²Δt finite.
pub const MAX_NATURAL_FREQUENCY_HZ: f64 = 1e6;
/// The widest `joint_limits_rad` accepted, rad (about 160 turns): far beyond any revolute joint, it
/// keeps the servo's arithmetic finite whatever is commanded.
pub const MAX_JOINT_LIMIT_RAD: f64 = 1e3;
/// The highest `speed_limits_rad_s` accepted, rad/s.
pub const MAX_JOINT_SPEED_RAD_S: f64 = 1e3;

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Pa10SimParams {
    /// ω/2π of every joint's critically damped servo, Hz (the paper gives none; 8 Hz settles a step
    /// to 1 % in about 0.13 s, well inside the human's 0.75–1.6 s reaches). At most 1 MHz.
    #[serde(default = "default_natural_frequency")]
    pub natural_frequency_hz: f64,
    /// Joint-angle limits ±θ_max, rad (default: the PA10-7C figures ±177°, ±94°, ±174°, ±137°, ±255°,
    /// ±165°, ±255°). Each positive, at most 1000 rad.
    #[serde(default = "default_limits")]
    pub joint_limits_rad: [f64; 7],
    /// Joint speed limits, rad/s (default: the PA10-7C figures 1, 1, 2, 2, 2π, 2π, 2π). Each positive,
    /// at most 1000 rad/s.
    #[serde(default = "default_speeds")]
    pub speed_limits_rad_s: [f64; 7],
    /// The joints at start, rad (default: the planar form of eq. 22 with q_R1 = −π/4, q_R4 = π/2,
    /// q_R6 = −π/4, the flange at (0.728, 0.021, 0.317) m pointing along X). Each within its limit.
    #[serde(default = "default_initial")]
    pub initial_rad: [f64; 7],
    /// What `command` holds: "position" (default; rad) or "velocity" (rad/s).
    #[serde(default)]
    pub command_mode: CommandMode,
}

/// What the command input holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum CommandMode {
    /// Joint position references, rad.
    #[default]
    Position,
    /// Joint velocity references, rad/s.
    Velocity,
}

fn default_natural_frequency() -> f64 {
    8.0
}
fn default_limits() -> [f64; 7] {
    JOINT_LIMITS_RAD
}
fn default_speeds() -> [f64; 7] {
    JOINT_SPEED_LIMITS_RAD_S
}
fn default_initial() -> [f64; 7] {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    planar_joints([-FRAC_PI_4, FRAC_PI_2, -FRAC_PI_4])
}

impl ComponentKind for Pa10Sim {
    type Params = Pa10SimParams;
    type Ports = Pa10SimPorts;
    const KIND: &'static str = "driver.pa10_sim";
    const DOC: &'static str =
        "Simulated PA-10: 7 critically damped joint position servos with angle and speed limits.";

    fn declare(p: &Pa10SimParams, cx: &mut DeclareContext<'_>) -> Result<Pa10SimPorts, BuildError> {
        check(p)?;
        Ok(Pa10SimPorts {
            command: cx.input("command", 7, "joint position references q_R1…q_R7, rad"),
            measured: cx.output("measured", 7, "joint angles, rad"),
            velocity: cx.output("velocity", 7, "joint velocities, rad/s"),
            hand: cx.output("hand", 3, "flange position in the base frame (eq. 28), m"),
            holding: cx.bool_output(
                "holding",
                1,
                "not following the command (stale or rejected)",
            ),
            rejected_commands: cx.output(
                "rejected_commands",
                1,
                "command samples refused (non-finite)",
            ),
            clamped_commands: cx.output(
                "clamped_commands",
                1,
                "command samples clamped to the joint limits",
            ),
        })
    }

    fn build(p: &Pa10SimParams, ports: Pa10SimPorts, env: &BuildEnv) -> Result<Self, BuildError> {
        let dt = 1.0 / env.rate.as_hz_f64();
        let w = std::f64::consts::TAU * p.natural_frequency_hz;
        let decay = (-w * dt).exp();
        Ok(Pa10Sim {
            ports,
            limits: p.joint_limits_rad,
            speed: p.speed_limits_rad_s,
            phi: [
                [decay * (1.0 + w * dt), decay * dt],
                [-decay * w * w * dt, decay * (1.0 - w * dt)],
            ],
            dt,
            q: p.initial_rad,
            v: [0.0; 7],
            reference: p.initial_rad,
            mode: p.command_mode,
            was_stale: true,
            rejected: 0,
            clamped: 0,
        })
    }
}

fn check(p: &Pa10SimParams) -> Result<(), BuildError> {
    let f = p.natural_frequency_hz;
    if !(f > 0.0 && f <= MAX_NATURAL_FREQUENCY_HZ) {
        return Err(BuildError::param(
            "natural_frequency_hz",
            format!("must be positive and at most {MAX_NATURAL_FREQUENCY_HZ} Hz, not {f:?}"),
        ));
    }
    each_positive_up_to(
        "joint_limits_rad",
        &p.joint_limits_rad,
        MAX_JOINT_LIMIT_RAD,
        "rad (the joint moves within ±limit)",
    )?;
    each_positive_up_to(
        "speed_limits_rad_s",
        &p.speed_limits_rad_s,
        MAX_JOINT_SPEED_RAD_S,
        "rad/s",
    )?;
    for (i, (q, max)) in p.initial_rad.iter().zip(p.joint_limits_rad).enumerate() {
        if !(q.is_finite() && q.abs() <= max) {
            return Err(BuildError::param(
                &format!("initial_rad[{i}]"),
                format!(
                    "joint {} is {q:?} rad, outside its limit ±{max:.4} rad",
                    i + 1
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses, at its index, a value of `values` that is not in (0, `max`] (NaN included).
fn each_positive_up_to(name: &str, values: &[f64], max: f64, unit: &str) -> Result<(), BuildError> {
    match values.iter().position(|v| !(*v > 0.0 && *v <= max)) {
        Some(i) => Err(BuildError::param(
            &format!("{name}[{i}]"),
            format!(
                "must be positive and at most {max} {unit}, not {:?}",
                values[i]
            ),
        )),
        None => Ok(()),
    }
}

/// What became of one command sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Admission {
    Accepted,
    Clamped,
    Rejected,
}

impl Pa10Sim {
    /// Velocity mode: takes a command as the velocity (clamped to the speed limits) unless it is not
    /// finite.
    fn admit_velocity(&mut self, command: &[f64]) -> Admission {
        if !command.iter().all(|v| v.is_finite()) {
            return Admission::Rejected;
        }
        let mut admission = Admission::Accepted;
        for (i, c) in command.iter().enumerate() {
            let max = self.speed[i];
            if c.abs() > max {
                admission = Admission::Clamped;
            }
            let v = c.clamp(-max, max);
            // At a stop, a velocity further into it is zero.
            let at_stop = self.q[i].abs() >= self.limits[i] && v * self.q[i] > 0.0;
            self.v[i] = if at_stop { 0.0 } else { v };
        }
        admission
    }

    /// Velocity mode: moves every joint by its velocity over one tick, stopping at the limits.
    fn integrate_velocity(&mut self) {
        for i in 0..7 {
            let (max, q) = (self.limits[i], self.q[i] + self.v[i] * self.dt);
            if q.abs() >= max {
                self.q[i] = max.copysign(q);
                self.v[i] = 0.0;
            } else {
                self.q[i] = q;
            }
        }
    }

    /// Checks a command against the limits and, unless it is rejected, makes it the reference.
    fn admit(&mut self, command: &[f64]) -> Admission {
        if !command.iter().all(|v| v.is_finite()) {
            return Admission::Rejected;
        }
        let mut admission = Admission::Accepted;
        for (i, c) in command.iter().enumerate() {
            let max = self.limits[i];
            if c.abs() > max {
                admission = Admission::Clamped;
            }
            self.reference[i] = c.clamp(-max, max);
        }
        admission
    }

    /// Advances every joint by one tick towards the reference.
    fn integrate(&mut self) {
        let [[p00, p01], [p10, p11]] = self.phi;
        for i in 0..7 {
            let e = self.q[i] - self.reference[i];
            let q_next = self.reference[i] + p00 * e + p01 * self.v[i];
            let mut v_next = p10 * e + p11 * self.v[i];
            let step_max = self.speed[i] * self.dt;
            let mut dq = q_next - self.q[i];
            if dq.abs() > step_max {
                dq = step_max.copysign(dq);
                v_next = self.speed[i].copysign(dq);
            }
            v_next = v_next.clamp(-self.speed[i], self.speed[i]);
            let (max, q) = (self.limits[i], self.q[i] + dq);
            if q.abs() >= max {
                self.q[i] = max.copysign(q);
                v_next = 0.0;
            } else {
                self.q[i] = q;
            }
            self.v[i] = v_next;
        }
    }
}

impl Component for Pa10Sim {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        if self.mode == CommandMode::Velocity {
            return self.step_velocity(ctx);
        }
        let stale = ctx.is_stale(ports.command);
        let mut holding = stale;
        if stale {
            if !self.was_stale {
                self.reference = self.q;
            }
        } else {
            let admission = self.admit(ctx.read(ports.command));
            if ctx.has_new(ports.command) {
                match admission {
                    Admission::Rejected => self.rejected += 1,
                    Admission::Clamped => self.clamped += 1,
                    Admission::Accepted => {}
                }
            }
            holding = admission == Admission::Rejected;
        }
        self.was_stale = stale;

        self.publish(ctx, holding);
        self.integrate();
        Ok(())
    }
}

impl Pa10Sim {
    /// The velocity-mode tick: read, publish, integrate.
    fn step_velocity(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        let stale = ctx.is_stale(ports.command);
        let mut holding = stale;
        if stale {
            self.v = [0.0; 7];
        } else {
            let admission = self.admit_velocity(ctx.read(ports.command));
            if ctx.has_new(ports.command) {
                match admission {
                    Admission::Rejected => self.rejected += 1,
                    Admission::Clamped => self.clamped += 1,
                    Admission::Accepted => {}
                }
            }
            holding = admission == Admission::Rejected;
        }
        self.publish(ctx, holding);
        self.integrate_velocity();
        Ok(())
    }

    fn publish(&self, ctx: &mut StepContext<'_>, holding: bool) {
        let ports = self.ports;
        let pose = forward(&self.q);
        ctx.write(ports.measured, &self.q);
        ctx.write(ports.velocity, &self.v);
        ctx.write(ports.hand, &[pose[(0, 3)], pose[(1, 3)], pose[(2, 3)]]);
        ctx.write_bool(ports.holding, 0, holding);
        ctx.write_scalar(ports.rejected_commands, self.rejected as f64);
        ctx.write_scalar(ports.clamped_commands, self.clamped as f64);
    }
}

#[cfg(test)]
mod tests;
