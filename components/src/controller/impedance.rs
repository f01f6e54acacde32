//! `controller.impedance`: Hayashi, Kiguchi & Dubey's EMG-based impedance control (section 3, eqs.
//! 3–7) — the wearer's joint torques to a hand force, a desired hand motion and the motor torques that
//! realise it, with the assist rate κ.

use myoflow_engine::{
    BoolOutput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};
use nalgebra::{Vector3, Vector6};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::checks::{wearer_lengths, within};
use crate::shared::kinematics::exo7::anthropometry::{
    arm_bodies, DEFAULT_BODY_MASS_KG, DEFAULT_STATURE_M,
};
use crate::shared::kinematics::exo7::robot::{robot_and_arm_chain, robot_bodies, ARMATURE_KGM2};
use crate::shared::kinematics::exo7::{Exo7, Joints};

mod fuzzy_gains;
pub mod intention;
mod law;
mod reference;

pub use fuzzy_gains::FuzzyGains;
pub use intention::IntentionSettings;
pub use law::{ImpedanceLaw, LawOutput, LawSettings, WrenchAverage};
pub use reference::ReferenceLimits;

/// The most samples eq. 4 averages over.
pub const MAX_AVERAGE_SAMPLES: usize = 10_000;

/// Eqs. 3–7, each control tick, from the wearer's joint torques τ (`controller.mode_switch`'s blend
/// of the EMG and F/T estimates):
///
/// 1. **Eq. 3**, F_end = J^{+T}τ: J the 6×7 hand Jacobian (`exo7`, `pose.hand_jacobian()`: rows
///    [v; ω] of the hand point in Σ₀) at the encoder angles, J^{+T} = (JJᵀ)⁻¹J its pseudo-inverse's
///    transpose as the paper notes under eq. 5 (`exo7`'s `hand_wrench_from_torques`), damped to
///    (JJᵀ + λ²I)⁻¹J with λ = `pinv_damping_m` (1 mm; 0 gives the exact pseudo-inverse) so the
///    straight-elbow singularity, which the stoppers allow, leaves F_end finite. F_end = [f; n],
///    force (N) at the hand point and moment (N·m), in Σ₀.
/// 2. **Eq. 4**, F_avg: the mean of the last N_f = `average_samples` F_end (over the samples so far
///    until N_f have come).
/// 3. **Eq. 5**, Ẍ_d = M⁻¹F_avg: M "the inertia matrix of the user's upper-limb and the robot" at the
///    hand, the task-space inertia Λ = (J M_q⁻¹ Jᵀ)⁻¹ (`shared::dynamics`' `task_space_inertia`) of
///    the robot with the arm's segments merged into its links (`exo7::robot::robot_and_arm_chain`,
///    de Leva 1996 segments for `stature_m`, `body_mass_kg`). Ẍ_d = Λ⁻¹F_avg = J M_q⁻¹ Jᵀ F_avg is
///    evaluated without inverting Λ (it is defined at singular postures, where Λ is not).
/// 4. **X_d, Ẋ_d** from Ẍ_d: a leaky double integration towards the measured hand with time constant
///    `reference_time_constant_s`, bounded in error and speed, reset on the first tick and after a
///    hold (`impedance/reference.rs` has the equations and why).
/// 5. **Eq. 6**, F = MẌ_d + B(Ẋ_d − Ẋ) + K(X_d − X): MẌ_d = F_avg exactly (the same M as eq. 5);
///    Ẋ = J q̇ from the encoder rates; X − X_d as (p_d − p, φ), φ the rotation vector of R_d Rᵀ
///    (position in m, orientation in rad — the dimension problem of a 6-vector X resolved as a pose
///    and its twist, see `reference.rs`); K = diag(K_t, K_t, K_t, K_r, K_r, K_r) and B likewise, the
///    translational blocks scaled by s_t and the rotational by s_r from fuzzy reasoning on the
///    posture (`impedance/fuzzy_gains.rs`: rules on elbow and wrist flexion that keep the
///    hand's response alike as its inertia changes; `fuzzy_gains = false` for fixed B, K).
/// 6. **Eq. 7**, τ_motor = κ Jᵀ F, κ = `assist_rate` (1.4, the paper's), plus — the paper is silent
///    on it — the gravity torques of what the motors must carry (`gravity_compensation`): `robot`
///    (default: the exoskeleton's own links, `exo7::robot`, so the weak wearer is not made to carry
///    4.35 kg of frame), `robot_and_arm` (the arm's weight too) or `none` (eq. 7 alone).
/// 7. **Section 4** (`redundancy = "intention"`; the default `pseudo_inverse` is eq. 3, the paper's
///    conventional method): the elbow and wrist intention of eqs. 9–16 from the same τ, their costs
///    E_e, E_w and gradients in the seven angles, η of eq. 17 with k_e = `elbow_weight`, k_w =
///    `wrist_weight` (default 1 − k_e), C_e = `elbow_cost_nm_rad`, C_w = `wrist_cost_nm_rad`, and
///    τ_motor = κ(JᵀF + (I₇ − J⁺J)η) — eq. 8 made type-consistent in joint torques
///    (`impedance/intention.rs` has the derivation, M_e, M_w and the measured accelerations, q̈ from the
///    encoder rates low-passed with `acceleration_time_constant_s`).
///
/// The defaults (paper silent): N_f = 10 (10 ms at 1 kHz; the EMG RMS of eq. 1 already averages
/// 200 ms), K_t = 100 N/m, B_t = 20 N·s/m, K_r = 2 N·m/rad, B_r = 0.2 N·m·s/rad — for the default
/// wearer, whose hand presents about 0.7 kg in the directions the wrist can move it and 2.5–6 kg
/// along the forearm (elbow 60–140°), a natural frequency of 0.65–1.9 Hz and a damping ratio of
/// 0.4–1.2; rotationally (about 0.005 kg·m²) 3.2 Hz and 1.0 — T = 0.1 s, e_max = 5 cm,
/// φ_max = 0.3 rad, v_max = 1 m/s, ω_max = 3 rad/s.
///
/// Holding: while `angles` or `velocity` is stale or not finite, `torque` is zero (the driver's safe
/// state), the average is cleared and the reference restarts when they return; a stale or
/// non-finite `torque` input (the wearer's) counts as zero torque — never as its last value.
///
/// Ports:
/// - in `torque` (f64 × 7, N·m): the wearer's joint torques τ;
/// - in `angles` (f64 × 7, rad), `velocity` (f64 × 7, rad/s): the encoders;
/// - out `torque` (f64 × 7, N·m): the motor torques, for `controller.safety_monitor`;
/// - out `hand_force` (f64 × 6: fx, fy, fz N, nx, ny, nz N·m): F_avg of eq. 4, Σ₀;
/// - out `desired_acceleration` (f64 × 6: m/s², rad/s²): Ẍ_d of eq. 5;
/// - out `reference_error` (f64 × 6: m, rad): X_d − X;
/// - out `gains` (f64 × 2: translational, rotational): the fuzzy scales s_t, s_r;
/// - out `holding` (bool × 1): the controller held this tick;
/// - out `null_space` (f64 × 9: cost_elbow, cost_wrist N·m·rad; elbow_desired, elbow_measured,
///   elbow_error — |Ẍ_{e,d}|, |Ẍ_e|, |Ẍ_{e,d} − Ẍ_e| —; the same three for the wrist; eta_norm |η|
///   N·m): the section 4 term, published only with `redundancy = "intention"`;
/// - out `null_torque` (f64 × 7, N·m): (I₇ − J⁺J)η (before κ), likewise.
pub struct Impedance {
    ports: ImpedancePorts,
    law: ImpedanceLaw,
}

#[derive(Clone, Copy, Debug)]
pub struct ImpedancePorts {
    torque: Input,
    angles: Input,
    velocity: Input,
    motor: Output,
    hand_force: Output,
    desired_acceleration: Output,
    reference_error: Output,
    gains: Output,
    holding: BoolOutput,
    null_space: Output,
    null_torque: Output,
}

/// How the controller uses the redundancy of the 7 joints for the 6-D hand wrench.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Redundancy {
    /// Eq. 3 alone: no torque in the null space (the paper's conventional method).
    #[default]
    PseudoInverse,
    /// Section 4: the null space filled from the elbow and wrist intention (eqs. 8–17).
    Intention,
}

/// What the motors' gravity compensation carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GravityCompensation {
    Robot,
    RobotAndArm,
    None,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceParams {
    /// κ of eq. 7. Default 1.4 (the paper's experiments); 0 to 10.
    #[serde(default = "default_kappa")]
    pub assist_rate: f64,
    /// N_f of eq. 4, control ticks. Default 10; 1 to 10000.
    #[serde(default = "default_average")]
    pub average_samples: usize,
    /// K_t, N/m. Default 100; 0 to 1e5.
    #[serde(default = "default_k_t")]
    pub stiffness_n_m: f64,
    /// K_r, N·m/rad. Default 2; 0 to 1e4.
    #[serde(default = "default_k_r")]
    pub stiffness_nm_rad: f64,
    /// B_t, N·s/m. Default 20; 0 to 1e4.
    #[serde(default = "default_b_t")]
    pub damping_ns_m: f64,
    /// B_r, N·m·s/rad. Default 0.2; 0 to 1e3.
    #[serde(default = "default_b_r")]
    pub damping_nms_rad: f64,
    /// Scale B and K with the posture by fuzzy reasoning. Default true.
    #[serde(default = "default_true")]
    pub fuzzy_gains: bool,
    /// T of the reference's leak towards the hand, s. Default 0.1; 0.005 to 100.
    #[serde(default = "default_t")]
    pub reference_time_constant_s: f64,
    /// e_max, m. Default 0.05; 0 to 1.
    #[serde(default = "default_e")]
    pub max_position_error_m: f64,
    /// φ_max, rad. Default 0.3; 0 to π.
    #[serde(default = "default_phi")]
    pub max_orientation_error_rad: f64,
    /// v_max of the reference, m/s. Default 1; 0 to 10.
    #[serde(default = "default_v")]
    pub max_speed_m_s: f64,
    /// ω_max of the reference, rad/s. Default 3; 0 to 50.
    #[serde(default = "default_w")]
    pub max_angular_speed_rad_s: f64,
    /// λ of eq. 3's damped pseudo-inverse, m. Default 0.001; 0 to 1.
    #[serde(default = "default_lambda")]
    pub pinv_damping_m: f64,
    /// `robot` (default), `robot_and_arm` or `none`.
    #[serde(default = "default_gravity_compensation")]
    pub gravity_compensation: GravityCompensation,
    /// The wearer's stature, m. Default 1.70; 0.5 to 2.5.
    #[serde(default = "default_stature")]
    pub stature_m: f64,
    /// The wearer's body mass, kg. Default 69.6; 10 to 300.
    #[serde(default = "default_body_mass")]
    pub body_mass_kg: f64,
    /// [upper arm, forearm, hand] lengths, m, instead of the stature's; each 0.01 to 1.
    #[serde(default)]
    pub segment_lengths_m: Option<[f64; 3]>,
    /// Gravity in Σ₀, m/s². Default [0, −9.81, 0]; each component at most 100 in size.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: [f64; 3],
    /// `pseudo_inverse` (default, eq. 3: the conventional method) or `intention` (section 4).
    #[serde(default)]
    pub redundancy: Redundancy,
    /// k_e of eq. 17. Default 0.5; 0 to 10 (the paper uses 0 to 1).
    #[serde(default = "default_half")]
    pub elbow_weight: f64,
    /// k_w of eq. 17. Default 1 − k_e (the paper's choice); 0 to 10.
    #[serde(default)]
    pub wrist_weight: Option<f64>,
    /// C_e of eq. 11, N·m·rad (η's scale, paper silent). Default 1; 0 to 1000.
    #[serde(default = "default_cost")]
    pub elbow_cost_nm_rad: f64,
    /// C_w of eq. 15, N·m·rad. Default 1; 0 to 1000.
    #[serde(default = "default_cost")]
    pub wrist_cost_nm_rad: f64,
    /// The time constant of the joint-acceleration estimate, s. Default 0.02; 0.001 to 10.
    #[serde(default = "default_acceleration_t")]
    pub acceleration_time_constant_s: f64,
    /// The τ of eqs. 9 and 13: `estimated` (default: eq. 2's, as the paper writes) or
    /// `less_arm_gravity` (less the arm's own gravity torques — a variant, not the paper's).
    #[serde(default)]
    pub intention_torque: IntentionTorque,
}

/// What τ_e and τ_w of eqs. 9 and 13 are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum IntentionTorque {
    /// Eq. 2's torques (the controller's τ), whole.
    #[default]
    Estimated,
    /// τ less the arm's gravity torques (de Leva segments of `stature_m`, `body_mass_kg`).
    LessArmGravity,
}

fn default_half() -> f64 {
    0.5
}
fn default_cost() -> f64 {
    1.0
}
fn default_acceleration_t() -> f64 {
    0.02
}

fn default_kappa() -> f64 {
    1.4
}
fn default_average() -> usize {
    10
}
fn default_k_t() -> f64 {
    100.0
}
fn default_k_r() -> f64 {
    2.0
}
fn default_b_t() -> f64 {
    20.0
}
fn default_b_r() -> f64 {
    0.2
}
fn default_true() -> bool {
    true
}
fn default_t() -> f64 {
    0.1
}
fn default_e() -> f64 {
    0.05
}
fn default_phi() -> f64 {
    0.3
}
fn default_v() -> f64 {
    1.0
}
fn default_w() -> f64 {
    3.0
}
fn default_lambda() -> f64 {
    1e-3
}
fn default_gravity_compensation() -> GravityCompensation {
    GravityCompensation::Robot
}
fn default_stature() -> f64 {
    DEFAULT_STATURE_M
}
fn default_body_mass() -> f64 {
    (DEFAULT_BODY_MASS_KG * 10.0).round() / 10.0
}
fn default_gravity() -> [f64; 3] {
    [0.0, -9.81, 0.0]
}

fn check(p: &ImpedanceParams) -> Result<(), BuildError> {
    within("assist_rate", p.assist_rate, 0.0, 10.0)?;
    if p.average_samples == 0 || p.average_samples > MAX_AVERAGE_SAMPLES {
        return Err(BuildError::param(
            "average_samples",
            format!(
                "must be from 1 to {MAX_AVERAGE_SAMPLES}, not {}",
                p.average_samples
            ),
        ));
    }
    within("stiffness_n_m", p.stiffness_n_m, 0.0, 1e5)?;
    within("stiffness_nm_rad", p.stiffness_nm_rad, 0.0, 1e4)?;
    within("damping_ns_m", p.damping_ns_m, 0.0, 1e4)?;
    within("damping_nms_rad", p.damping_nms_rad, 0.0, 1e3)?;
    within(
        "reference_time_constant_s",
        p.reference_time_constant_s,
        0.005,
        100.0,
    )?;
    within("max_position_error_m", p.max_position_error_m, 0.0, 1.0)?;
    within(
        "max_orientation_error_rad",
        p.max_orientation_error_rad,
        0.0,
        std::f64::consts::PI,
    )?;
    within("max_speed_m_s", p.max_speed_m_s, 0.0, 10.0)?;
    within(
        "max_angular_speed_rad_s",
        p.max_angular_speed_rad_s,
        0.0,
        50.0,
    )?;
    within("pinv_damping_m", p.pinv_damping_m, 0.0, 1.0)?;
    for (i, g) in p.gravity_m_s2.iter().enumerate() {
        within(&format!("gravity_m_s2[{i}]"), *g, -100.0, 100.0)?;
    }
    within("elbow_weight", p.elbow_weight, 0.0, 10.0)?;
    if let Some(k) = p.wrist_weight {
        within("wrist_weight", k, 0.0, 10.0)?;
    }
    within("elbow_cost_nm_rad", p.elbow_cost_nm_rad, 0.0, 1000.0)?;
    within("wrist_cost_nm_rad", p.wrist_cost_nm_rad, 0.0, 1000.0)?;
    within(
        "acceleration_time_constant_s",
        p.acceleration_time_constant_s,
        0.001,
        10.0,
    )?;
    wearer_lengths(p.stature_m, p.body_mass_kg, p.segment_lengths_m).map(|_| ())
}

/// The section 4 constants for `exo` with the robot-and-arm `chain`, or `None` for eq. 3 alone.
fn intention_settings(
    p: &ImpedanceParams,
    exo: &Exo7,
    chain: &crate::shared::dynamics::SerialChain<7>,
) -> Option<IntentionSettings> {
    if p.redundancy == Redundancy::PseudoInverse {
        return None;
    }
    let bodies = std::array::from_fn(|j| chain.links[j].body);
    let (upper_arm_inertia, hand_inertia) = IntentionSettings::segments(exo, &bodies);
    Some(IntentionSettings {
        elbow_weight: p.elbow_weight,
        wrist_weight: p.wrist_weight.unwrap_or((1.0 - p.elbow_weight).max(0.0)),
        elbow_cost: p.elbow_cost_nm_rad,
        wrist_cost: p.wrist_cost_nm_rad,
        upper_arm_inertia,
        hand_inertia,
        upper_arm_m: exo.lengths.upper_arm_m,
        acceleration_time_constant_s: p.acceleration_time_constant_s,
        less_gravity: match p.intention_torque {
            IntentionTorque::Estimated => None,
            IntentionTorque::LessArmGravity => Some(exo.chain(
                &arm_bodies(&exo.lengths, p.body_mass_kg),
                &[0.0; 7],
                chain.gravity,
            )),
        },
    })
}

/// The law's settings for checked params at the control period `dt` (s).
pub fn settings(p: &ImpedanceParams, dt: f64) -> Result<LawSettings, BuildError> {
    let lengths = wearer_lengths(p.stature_m, p.body_mass_kg, p.segment_lengths_m)?;
    let exo = Exo7::new(lengths);
    let g = Vector3::from(p.gravity_m_s2);
    let inertia_chain = robot_and_arm_chain(&lengths, p.body_mass_kg, g);
    let gravity_chain = match p.gravity_compensation {
        GravityCompensation::Robot => Some(exo.chain(&robot_bodies(&lengths), &ARMATURE_KGM2, g)),
        GravityCompensation::RobotAndArm => Some(inertia_chain),
        GravityCompensation::None => None,
    };
    let (kt, kr, bt, br) = (
        p.stiffness_n_m,
        p.stiffness_nm_rad,
        p.damping_ns_m,
        p.damping_nms_rad,
    );
    Ok(LawSettings {
        intention: intention_settings(p, &exo, &inertia_chain),
        fuzzy: match p.fuzzy_gains {
            true => FuzzyGains::for_chain(&inertia_chain, &exo),
            false => FuzzyGains::unity(),
        },
        exo,
        inertia_chain,
        gravity_chain,
        assist_rate: p.assist_rate,
        average_samples: p.average_samples,
        stiffness: Vector6::new(kt, kt, kt, kr, kr, kr),
        damping: Vector6::new(bt, bt, bt, br, br, br),
        reference: ReferenceLimits {
            time_constant_s: p.reference_time_constant_s,
            max_position_error_m: p.max_position_error_m,
            max_orientation_error_rad: p.max_orientation_error_rad,
            max_speed_m_s: p.max_speed_m_s,
            max_angular_speed_rad_s: p.max_angular_speed_rad_s,
        },
        pinv_damping: p.pinv_damping_m,
        dt,
    })
}

impl ComponentKind for Impedance {
    type Params = ImpedanceParams;
    type Ports = ImpedancePorts;
    const KIND: &'static str = "controller.impedance";
    const DOC: &'static str = "EMG-based impedance control of the 7-DoF exoskeleton (eqs. 3–7): \
        wearer torques → hand force → desired motion → motor torques, with assist rate κ.";

    fn declare(
        p: &ImpedanceParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<ImpedancePorts, BuildError> {
        check(p)?;
        let six = |cx: &mut DeclareContext<'_>, name, channels: &[&str], doc| {
            cx.named_output(name, channels, doc)
        };
        Ok(ImpedancePorts {
            torque: cx.input("torque", 7, "the wearer's joint torques, N·m"),
            angles: cx.input("angles", 7, "encoder angles, rad"),
            velocity: cx.input("velocity", 7, "encoder rates, rad/s"),
            motor: cx.output("torque", 7, "motor torques, N·m"),
            hand_force: six(
                cx,
                "hand_force",
                &["fx", "fy", "fz", "nx", "ny", "nz"],
                "F_avg, N, N·m",
            ),
            desired_acceleration: six(
                cx,
                "desired_acceleration",
                &["ax", "ay", "az", "alpha_x", "alpha_y", "alpha_z"],
                "Ẍ_d, m/s², rad/s²",
            ),
            reference_error: six(
                cx,
                "reference_error",
                &["x", "y", "z", "phi_x", "phi_y", "phi_z"],
                "X_d − X, m, rad",
            ),
            gains: cx.named_output(
                "gains",
                &["translational", "rotational"],
                "fuzzy scales of B, K",
            ),
            holding: cx.bool_output("holding", 1, "held: stale or non-finite encoders"),
            null_space: cx.named_output(
                "null_space",
                &NULL_SPACE_COLUMNS,
                "section 4: E_e, E_w, |Ẍ_d|, |Ẍ|, |Ẍ_d − Ẍ| of elbow and wrist, |η|",
            ),
            null_torque: cx.output("null_torque", 7, "(I₇ − J⁺J)η, N·m, before κ"),
        })
    }

    fn build(
        p: &ImpedanceParams,
        ports: ImpedancePorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(Impedance {
            ports,
            law: ImpedanceLaw::new(settings(p, 1.0 / env.rate.as_hz_f64())?),
        })
    }
}

impl Component for Impedance {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        let usable = |i: Input| !ctx.is_stale(i) && ctx.read(i).iter().all(|v| v.is_finite());
        if !(usable(ports.angles) && usable(ports.velocity)) {
            self.law.hold();
            ctx.write(ports.motor, &[0.0; 7]);
            ctx.write_bool(ports.holding, 0, true);
            for o in [
                ports.hand_force,
                ports.desired_acceleration,
                ports.reference_error,
                ports.gains,
                ports.null_space,
                ports.null_torque,
            ] {
                ctx.skip(o);
            }
            return Ok(());
        }
        let q = Joints::from_column_slice(ctx.read(ports.angles));
        let qd = Joints::from_column_slice(ctx.read(ports.velocity));
        let tau = match usable(ports.torque) {
            true => Joints::from_column_slice(ctx.read(ports.torque)),
            false => Joints::zeros(),
        };
        let out = self.law.step(&q, &qd, &tau);
        ctx.write(ports.motor, out.motor.as_slice());
        ctx.write(ports.hand_force, out.average_force.as_slice());
        ctx.write(
            ports.desired_acceleration,
            out.desired_acceleration.as_slice(),
        );
        ctx.write(ports.reference_error, out.pose_error.as_slice());
        ctx.write(ports.gains, &out.scales);
        ctx.write_bool(ports.holding, 0, false);
        match &out.null_space {
            Some(n) => {
                ctx.write(ports.null_space, &null_space_row(n));
                ctx.write(ports.null_torque, n.torque.as_slice());
            }
            None => {
                ctx.skip(ports.null_space);
                ctx.skip(ports.null_torque);
            }
        }
        Ok(())
    }
}

/// The channels of the `null_space` output.
pub const NULL_SPACE_COLUMNS: [&str; 9] = [
    "cost_elbow",
    "cost_wrist",
    "elbow_desired",
    "elbow_measured",
    "elbow_error",
    "wrist_desired",
    "wrist_measured",
    "wrist_error",
    "eta_norm",
];

fn null_space_row(n: &intention::NullSpaceOutput) -> [f64; 9] {
    let (e, w) = (&n.elbow, &n.wrist);
    [
        e.value,
        w.value,
        e.desired.norm(),
        e.measured.norm(),
        (e.desired - e.measured).norm(),
        w.desired.norm(),
        w.measured.norm(),
        (w.desired - w.measured).norm(),
        n.eta.norm(),
    ]
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_intention;
