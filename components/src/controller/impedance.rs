//! `controller.impedance`: Hayashi, Kiguchi & Dubey's EMG-based impedance control (section 3, eqs.
//! 3–7) — the wearer's joint torques to a hand force, a desired hand motion and the motor torques that
//! realise it, with the assist rate κ.

use myoflow_engine::{
    BoolOutput, BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext,
    Input, Output, StepContext,
};

use crate::shared::kinematics::exo7::Joints;

mod fuzzy_gains;
pub mod intention;
mod law;
mod params;
mod reference;

pub use fuzzy_gains::FuzzyGains;
pub use intention::IntentionSettings;
pub use law::{ImpedanceLaw, LawOutput, LawSettings, WrenchAverage};
pub use params::{settings, GravityCompensation, ImpedanceParams, IntentionTorque, Redundancy};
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
        params::check(p)?;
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
