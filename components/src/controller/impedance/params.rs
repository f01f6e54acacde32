//! `controller.impedance`'s params, their defaults and checks, and the law's settings built from
//! them (what `declare` refuses and `build` hands to [`super::ImpedanceLaw`]).

use myoflow_engine::BuildError;
use nalgebra::{Vector3, Vector6};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{FuzzyGains, IntentionSettings, LawSettings, ReferenceLimits, MAX_AVERAGE_SAMPLES};
use crate::shared::checks::{wearer_lengths, within};
use crate::shared::dynamics::SerialChain;
use crate::shared::kinematics::exo7::anthropometry::{
    arm_bodies, DEFAULT_BODY_MASS_KG, DEFAULT_STATURE_M,
};
use crate::shared::kinematics::exo7::robot::{robot_and_arm_chain, robot_bodies, ARMATURE_KGM2};
use crate::shared::kinematics::exo7::Exo7;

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

pub(super) fn check(p: &ImpedanceParams) -> Result<(), BuildError> {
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
    chain: &SerialChain<7>,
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
