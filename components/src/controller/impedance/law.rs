//! Eqs. 3–7 for one control tick, apart from the engine: joint torques of the wearer in, motor
//! torques out (the maths `controller.impedance` runs, and the benchmark times).

use nalgebra::{Cholesky, Matrix3, Matrix6, Vector6};

use super::fuzzy_gains::FuzzyGains;
use super::intention::{IntentionSettings, IntentionTerm, NullSpaceOutput};
use super::reference::{Reference, ReferenceLimits};
use crate::shared::dynamics::SerialChain;
use crate::shared::kinematics::exo7::jacobians::Jacobian;
use crate::shared::kinematics::exo7::{ArmPose, Exo7, Joints};

/// The running mean of the last N_f hand wrenches (eq. 4), over the samples so far until N_f have
/// come; the sum is recomputed from the ring every N_f pushes so rounding cannot accumulate.
#[derive(Clone, Debug)]
pub struct WrenchAverage {
    ring: Vec<Vector6<f64>>,
    next: usize,
    filled: usize,
    sum: Vector6<f64>,
    since_exact: usize,
}

impl WrenchAverage {
    pub fn new(samples: usize) -> WrenchAverage {
        WrenchAverage {
            ring: vec![Vector6::zeros(); samples.max(1)],
            next: 0,
            filled: 0,
            sum: Vector6::zeros(),
            since_exact: 0,
        }
    }

    pub fn clear(&mut self) {
        self.ring.iter_mut().for_each(|w| *w = Vector6::zeros());
        (self.next, self.filled, self.sum, self.since_exact) = (0, 0, Vector6::zeros(), 0);
    }

    /// Pushes `w` and returns the mean of the window.
    pub fn push(&mut self, w: Vector6<f64>) -> Vector6<f64> {
        let n = self.ring.len();
        self.sum += w - self.ring[self.next];
        self.ring[self.next] = w;
        self.next = (self.next + 1) % n;
        self.filled = (self.filled + 1).min(n);
        self.since_exact += 1;
        if self.since_exact >= n {
            self.sum = self.ring.iter().sum();
            self.since_exact = 0;
        }
        self.sum / self.filled as f64
    }
}

/// The law's constants (checked params).
#[derive(Clone, Debug)]
pub struct LawSettings {
    pub exo: Exo7,
    /// Robot and arm: eq. 5's M.
    pub inertia_chain: SerialChain<7>,
    /// Whose gravity torques the motors add (none for eq. 7 alone).
    pub gravity_chain: Option<SerialChain<7>>,
    pub assist_rate: f64,
    pub average_samples: usize,
    /// diag(K): translational N/m, rotational N·m/rad.
    pub stiffness: Vector6<f64>,
    /// diag(B): N·s/m, N·m·s/rad.
    pub damping: Vector6<f64>,
    pub fuzzy: FuzzyGains,
    pub reference: ReferenceLimits,
    /// λ of the damped pseudo-inverse (JJᵀ + λ²I)⁻¹J, m.
    pub pinv_damping: f64,
    pub dt: f64,
    /// The null-space term of section 4 (eqs. 8–17); `None` is eq. 3's plain pseudo-inverse.
    pub intention: Option<IntentionSettings>,
}

/// What one tick computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawOutput {
    /// τ_motor of eq. 7 plus the gravity compensation, N·m.
    pub motor: Joints,
    /// F_end of eq. 3 this tick, [f N; n N·m] at the hand point in Σ₀.
    pub hand_force: Vector6<f64>,
    /// F_avg of eq. 4.
    pub average_force: Vector6<f64>,
    /// Ẍ_d of eq. 5, [m/s²; rad/s²].
    pub desired_acceleration: Vector6<f64>,
    /// X_d − X, [m; rad].
    pub pose_error: Vector6<f64>,
    /// (s_t, s_r) of the fuzzy gains.
    pub scales: [f64; 2],
    /// The null-space term's costs, η and (I₇ − J⁺J)η, when it is on.
    pub null_space: Option<NullSpaceOutput>,
}

/// The controller's state across ticks.
#[derive(Clone, Debug)]
pub struct ImpedanceLaw {
    s: LawSettings,
    average: WrenchAverage,
    reference: Reference,
    intention: Option<IntentionTerm>,
}

impl ImpedanceLaw {
    pub fn new(settings: LawSettings) -> ImpedanceLaw {
        ImpedanceLaw {
            average: WrenchAverage::new(settings.average_samples),
            reference: Reference::new(settings.reference),
            intention: settings
                .intention
                .clone()
                .map(|i| IntentionTerm::new(i, settings.average_samples)),
            s: settings,
        }
    }

    /// Forgets the average and restarts the reference from the hand at the next tick.
    pub fn hold(&mut self) {
        self.average.clear();
        self.reference.reset();
        if let Some(term) = &mut self.intention {
            term.hold();
        }
    }

    /// Eq. 3: F_end = J^{+T}τ = (JJᵀ + λ²I)⁻¹Jτ — with λ = 0 exo7's `hand_wrench_from_torques`
    /// — zero where that has no Cholesky factor.
    pub fn hand_wrench(&self, pose: &ArmPose, j: &Jacobian, tau: &Joints) -> Vector6<f64> {
        if self.s.pinv_damping == 0.0 {
            return pose
                .hand_wrench_from_torques(tau)
                .unwrap_or_else(Vector6::zeros);
        }
        let lambda2 = self.s.pinv_damping * self.s.pinv_damping;
        let jjt: Matrix6<f64> = j * j.transpose() + Matrix6::identity() * lambda2;
        Cholesky::new(jjt).map_or(Vector6::zeros(), |c| c.solve(&(j * tau)))
    }

    /// One tick at angles `q`, rates `qd` (rad, rad/s) with the wearer's joint torques `tau`.
    pub fn step(&mut self, q: &Joints, qd: &Joints, tau: &Joints) -> LawOutput {
        let s = &self.s;
        let pose = s.exo.pose(q);
        let j = pose.hand_jacobian();
        let hand_force = self.hand_wrench(&pose, &j, tau);
        let average_force = self.average.push(hand_force);
        let kin = s.inertia_chain.kinematics(q);
        let accel = match Cholesky::new(s.inertia_chain.mass_matrix(&kin)) {
            // Eq. 5: Ẍ_d = Λ⁻¹F_avg with Λ⁻¹ = J M_q⁻¹ Jᵀ.
            Some(m) => j * m.solve(&(j.transpose() * average_force)),
            None => Vector6::zeros(),
        };
        let hand = pose.hand();
        let twist = j * qd;
        let r: Matrix3<f64> = *hand.rotation.matrix();
        let e = self
            .reference
            .update(s.dt, &accel, &hand.translation.vector, &r, &twist);
        let scales = s.fuzzy.scales(q);
        let scale = Vector6::new(
            scales[0], scales[0], scales[0], scales[1], scales[1], scales[1],
        );
        // Eq. 6 with M Ẍ_d = Λ Λ⁻¹ F_avg = F_avg.
        let force = average_force
            + s.damping.component_mul(&scale).component_mul(&e.twist)
            + s.stiffness.component_mul(&scale).component_mul(&e.pose);
        // Eq. 7, plus the gravity of what the motors carry.
        let mut motor = j.transpose() * force * s.assist_rate;
        // Eq. 8 in joint torques (`intention.rs`): κ(I₇ − J⁺J)η beside κJᵀF.
        let null_space = self
            .intention
            .as_mut()
            .map(|term| term.step(&pose, &j, (q, qd, s.dt), tau));
        if let Some(n) = &null_space {
            motor += n.torque * s.assist_rate;
        }
        if let Some(g) = &s.gravity_chain {
            motor += g.gravity_torques(&g.kinematics(q));
        }
        LawOutput {
            motor,
            hand_force,
            average_force,
            desired_acceleration: accel,
            pose_error: e.pose,
            scales,
            null_space,
        }
    }
}
