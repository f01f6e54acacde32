//! Section 4 of Hayashi, Kiguchi & Dubey (eqs. 8–17): the elbow and wrist intention estimated from
//! eq. 2's torques, the costs E_e and E_w that say how far the arm's elbow and wrist accelerations are
//! from it, their gradients in the seven joint angles, and the null-space torque built from them.
//!
//! # Elbow (eqs. 9–12)
//! F_elbow = J_e^{−T}τ_e, τ_e = (τ₁, τ₂, τ₃) (eq. 9, `exo7`'s J_e: (q̇₁, q̇₂, q̇₃) → (v_y, v_z, ω_x) of
//! the elbow and upper arm in Σ_s), averaged over the last N_f ticks (eq. 4's window, shared with the
//! hand's) into F̄_e, then Ẍ_{e,d} = M_e⁻¹F̄_e (eq. 10). **M_e** ("the weight matrix of the upper-limb
//! from the shoulder to elbow", paper silent on its form) is the task-space inertia, in J_e's
//! coordinates, of the upper-arm segment alone — the bodies link 3 carries (de Leva's upper arm and
//! the robot's upper-arm link, `exo7::robot`) — turning about the shoulder centre:
//! M_e⁻¹ = J_e M_ss⁻¹ J_eᵀ with M_ss its 3×3 joint-space inertia. Since the three shoulder axes meet
//! at the shoulder centre, M_ss = Sᵀ I₀ S with S = [z₀ z₁ z₂] and I₀ the segment's inertia about the
//! centre, and J_e = D R_sᵀ S with D = [[0, 0, L_u], [0, −L_u, 0], [1, 0, 0]] (the elbow at L_u x_s:
//! v_y = L_u ω_z, v_z = −L_u ω_y in Σ_s), so
//!
//!   M_e⁻¹ = D Q I_u⁻¹ Qᵀ Dᵀ,  Q = R_sᵀR₃ (link 3 in Σ_s axes, a turn about x_s by q₃),
//!
//! I_u the inertia about the shoulder centre in link 3's axes (`tests_intention.rs` checks it
//! against J_e M_ss⁻¹ J_eᵀ from the dynamics' mass matrix). **The measured Ẍ** of eq. 11 is the time
//! derivative of J_e's own coordinates, Ẋ_e = J_e q̇_s: Ẍ_e = J_e q̈_s + q̇₂ ∂J_e/∂q₂ q̇_s (J_e depends
//! on q₂ alone, `exo7::jacobians`), from the encoder rates and the joint accelerations estimated by a
//! filtered difference of them ([`AccelerationEstimate`]). E_e = C_e / (|Ẍ_{e,d} − Ẍ_e|² + 1)
//! (eq. 11; the inner product mixes m/s² and rad/s² as the paper writes it).
//!
//! # Wrist (eqs. 13–16)
//! F_wrist = J_w^{−T}τ_w, τ_w = (τ₅, τ₆, τ₇) (eq. 13, J_w: (q̇₅, q̇₆, q̇₇) → the hand's angular velocity
//! relative to the forearm, Σ_e), averaged into F̄_w, Ẍ_{w,d} = M_w⁻¹F̄_w (eq. 14). **M_w** (paper
//! silent): the hand's — de Leva's hand and the robot's palm holder, link 7's bodies — rotational
//! inertia about the wrist centre, in Σ_e. The three wrist-side axes meet at the wrist centre (z₄ is
//! the forearm's axis), so as for the elbow M_w⁻¹ = J_w M_ww⁻¹ J_wᵀ = P I_h⁻¹ Pᵀ with P = R_eᵀR₇ and
//! I_h about the wrist centre in link 7's axes. Measured: Ẍ_w = J_w q̈_w + Σ_k q̇_k ∂J_w/∂q_k q̇_w.
//! E_w = C_w / (|Ẍ_{w,d} − Ẍ_w|² + 1) (eq. 15).
//!
//! # Gradients (eqs. 12, 16)
//! ∂E/∂θ_i = −2C dᵀ(∂d/∂θ_i) / (|d|² + 1)², d = Ẍ_d − Ẍ, with F̄, q̇ and q̈ held (they are this tick's
//! data; the angles are what the gradient asks about). Analytic: E_e depends on q₂ (through J_e and
//! its rate) and q₃ (through Q: ∂Q/∂q₃ = [−e_x]×Q, joint 3 turning about −x_s); E_w on q₅, q₆, q₇
//! (∂P/∂q_k = [a_k]×P, a_k = J_w's column of joint k, and ∂a_j/∂q_k = a_k × a_j for k < j, each axis
//! turned by the joints before it). The other partial derivatives are zero. `tests_intention.rs`
//! checks both against central finite differences of the costs computed the generic way (exo7's
//! Jacobians, the dynamics' mass matrix, J̇ by differences).
//!
//! # The null-space term (eqs. 8, 17) and why not eq. 8 as printed
//! η_i = k_e ∂E_e/∂θ_i + k_w ∂E_w/∂θ_i (eq. 17), i = 1…7. Eq. 8 writes F_end = J^{+T}τ + (I₆ − J⁺J)η:
//! J⁺J is 7×7 and η a 7-vector, so neither I₆ − J⁺J nor its sum with the 6-D J^{+T}τ is defined. Nor
//! could any 6-D term added to F_end do what section 4 wants: eqs. 4–7 bring F_end to the joints as
//! κJᵀF, which lies in the range of Jᵀ — the null space of J⁺ᵀ (the joint torques that make no hand
//! wrench, J⁺ᵀτ = (JJᵀ)⁻¹Jτ = 0, i.e. Jτ = 0) is exactly what it can never reach. The consistent
//! reading splits the joint torque, not the wrench: τ = Jᵀ(J^{+T}τ) + (I₇ − JᵀJ^{+T})τ, eq. 3 keeping the
//! first part, and the proposed method filling the second with η:
//!
//!   τ_motor = κ (JᵀF + (I₇ − JᵀJ^{+T}) η) (+ the gravity compensation of part 1).
//!
//! For the Moore–Penrose inverse J⁺J is symmetric, so I₇ − JᵀJ^{+T} = (I₇ − J⁺J)ᵀ = I₇ − J⁺J: the
//! joint-torque projector *is* the velocity-level (I₇ − J⁺J) of Liégeois' gradient projection (the
//! paper's ref. \[15\]), the matrix eq. 8 prints, with I₇ for I₆. It changes no hand wrench:
//! J^{+T}(I₇ − J⁺J)η = (JJᵀ)⁻¹(J − JJ⁺J)η = 0 and J(I₇ − J⁺J) = 0 (tests, at machine precision).
//! κ multiplies the term as it multiplies everything eqs. 4–7 pass on (eq. 8 feeds them). It is the
//! static (unweighted) projector of the paper's J⁺, not Khatib's inertia-weighted one: no hand wrench,
//! but the hand is not kept from accelerating. J⁺ = Jᵀ(JJᵀ)⁻¹ exactly (not eq. 3's damped form, which
//! would leave a λ² residue); where JJᵀ has no Cholesky factor the term is zero.

use nalgebra::{Cholesky, Matrix3, Matrix6, Vector3, Vector6};

use super::law::WrenchAverage;
use crate::shared::dynamics::{RigidBody, SerialChain};
use crate::shared::kinematics::exo7::jacobians::Jacobian;
use crate::shared::kinematics::exo7::{ArmPose, Exo7, Joints};

/// The constants of eqs. 9–17 (checked params).
#[derive(Clone, Debug)]
pub struct IntentionSettings {
    /// k_e of eqs. 12, 17.
    pub elbow_weight: f64,
    /// k_w of eqs. 16, 17.
    pub wrist_weight: f64,
    /// C_e of eq. 11, N·m·rad.
    pub elbow_cost: f64,
    /// C_w of eq. 15, N·m·rad.
    pub wrist_cost: f64,
    /// The upper arm's inertia about the shoulder centre, link 3's axes, kg·m² (M_e).
    pub upper_arm_inertia: Matrix3<f64>,
    /// The hand's inertia about the wrist centre, link 7's axes, kg·m² (M_w).
    pub hand_inertia: Matrix3<f64>,
    /// L_u, m (D of M_e).
    pub upper_arm_m: f64,
    /// The time constant of the joint-acceleration estimate, s.
    pub acceleration_time_constant_s: f64,
    /// The arm's own weight (no robot, no payload) taken from τ before eqs. 9 and 13, when given —
    /// not in the paper (see [`IntentionTerm::step`]).
    pub less_gravity: Option<SerialChain<7>>,
}

/// A body's inertia about `point` (in its link's frame, m), in the link's axes.
pub fn inertia_about(body: &RigidBody, point: &Vector3<f64>) -> Matrix3<f64> {
    let d = body.com - point;
    body.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * body.mass
}

impl IntentionSettings {
    /// M_e's and M_w's segments from the robot-and-arm bodies `bodies` (link 3: upper arm, link 7:
    /// hand) of the geometry `exo`.
    pub fn segments(exo: &Exo7, bodies: &[RigidBody; 7]) -> (Matrix3<f64>, Matrix3<f64>) {
        let pose = exo.pose(&Joints::zeros());
        let local =
            |link: usize, p: Vector3<f64>| pose.frames[link].inverse_transform_point(&p.into());
        let shoulder = local(3, pose.origin(0)).coords;
        let wrist = local(7, pose.wrist()).coords;
        (
            inertia_about(&bodies[2], &shoulder),
            inertia_about(&bodies[6], &wrist),
        )
    }
}

/// q̈ from the encoder rates: the backward difference, low-passed (first order, time constant T).
#[derive(Clone, Debug)]
pub struct AccelerationEstimate {
    previous: Option<Joints>,
    pub qdd: Joints,
}

impl AccelerationEstimate {
    pub fn new() -> AccelerationEstimate {
        AccelerationEstimate {
            previous: None,
            qdd: Joints::zeros(),
        }
    }
    pub fn reset(&mut self) {
        (self.previous, self.qdd) = (None, Joints::zeros());
    }
    /// Takes this tick's rates (period `dt`, filter time constant `t`, s) and returns q̈.
    pub fn update(&mut self, qd: &Joints, dt: f64, t: f64) -> Joints {
        if let Some(prev) = self.previous {
            let raw = (qd - prev) / dt;
            self.qdd += (raw - self.qdd) * (dt / (t + dt));
        }
        self.previous = Some(*qd);
        self.qdd
    }
}

impl Default for AccelerationEstimate {
    fn default() -> Self {
        AccelerationEstimate::new()
    }
}

/// One cost (eq. 11 or 15) and what it compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    /// E, N·m·rad.
    pub value: f64,
    /// ∂E/∂θ_i, i = 1…7, N·m.
    pub gradient: Joints,
    /// Ẍ_d (eq. 10 or 14).
    pub desired: Vector3<f64>,
    /// The measured Ẍ.
    pub measured: Vector3<f64>,
}

/// E = C/(|d|² + 1) and its gradient from d and ∂d/∂θ_i (`dd[i]`, zero where absent).
fn cost(c: f64, desired: Vector3<f64>, measured: Vector3<f64>, dd: &[Vector3<f64>; 7]) -> Cost {
    let d = desired - measured;
    let s = d.norm_squared() + 1.0;
    Cost {
        value: c / s,
        gradient: Joints::from_fn(|i, _| -2.0 * c * d.dot(&dd[i]) / (s * s)),
        desired,
        measured,
    }
}

/// J_e in closed form (`exo7::jacobians`) and its first and second derivatives in q₂.
pub fn elbow_jacobian_and_derivatives(q2: f64, lu: f64) -> [Matrix3<f64>; 3] {
    let (s, c) = q2.sin_cos();
    let m = |a: f64, b: f64| Matrix3::new(a, 0.0, 0.0, 0.0, 0.0, 0.0, b, 0.0, 0.0);
    let mut j = m(lu * c, -s);
    j[(1, 1)] = -lu;
    j[(2, 2)] = -1.0;
    [j, m(-lu * s, -c), m(-lu * c, s)]
}

/// [a]×.
fn cross_matrix(a: &Vector3<f64>) -> Matrix3<f64> {
    a.cross_matrix()
}

/// E_e of eq. 11 and ∂E_e/∂θ (eq. 12) at `pose` (angles `q`) with rates `qd`, accelerations `qdd`
/// and the averaged F̄_e (`force`: f_y, f_z N, n_x N·m in Σ_s).
pub fn elbow_cost(
    s: &IntentionSettings,
    pose: &ArmPose,
    q: &Joints,
    qd: &Joints,
    qdd: &Joints,
    force: &Vector3<f64>,
) -> Cost {
    let lu = s.upper_arm_m;
    let d_map = Matrix3::new(0.0, 0.0, lu, 0.0, -lu, 0.0, 1.0, 0.0, 0.0);
    let rs = pose.shoulder_frame().rotation.into_inner();
    let q_rel = rs.transpose() * pose.frames[3].rotation.matrix();
    let inv = s
        .upper_arm_inertia
        .try_inverse()
        .unwrap_or_else(Matrix3::zeros);
    let desired = d_map * q_rel * inv * q_rel.transpose() * d_map.transpose() * force;
    let [je, je1, je2] = elbow_jacobian_and_derivatives(q[1], lu);
    let (w, a) = (qd.fixed_rows::<3>(0), qdd.fixed_rows::<3>(0));
    let measured = je * a + je1 * w * qd[1];
    let mut dd = [Vector3::zeros(); 7];
    // q₂: the measured side only.
    dd[1] = -(je1 * a + je2 * w * qd[1]);
    // q₃: M_e⁻¹ through Q.
    let dq = cross_matrix(&-Vector3::x()) * q_rel;
    let d_inv = dq * inv * q_rel.transpose() + q_rel * inv * dq.transpose();
    dd[2] = d_map * d_inv * d_map.transpose() * force;
    cost(s.elbow_cost, desired, measured, &dd)
}

/// J_w's columns a₅, a₆, a₇ (Σ_e) and ∂a_j/∂q_k = a_k × a_j (k < j), as `[k][j]`.
fn wrist_axes(pose: &ArmPose) -> ([Vector3<f64>; 3], [[Vector3<f64>; 3]; 3]) {
    let jw = pose.wrist_jacobian();
    let a: [Vector3<f64>; 3] = std::array::from_fn(|k| jw.column(k).into_owned());
    let da = std::array::from_fn(|k| {
        std::array::from_fn(|j| match k < j {
            true => a[k].cross(&a[j]),
            false => Vector3::zeros(),
        })
    });
    (a, da)
}

/// ∂²a_j/∂q_i∂q_k from the axes and their first derivatives.
fn second_derivative(
    a: &[Vector3<f64>; 3],
    da: &[[Vector3<f64>; 3]; 3],
    i: usize,
    k: usize,
    j: usize,
) -> Vector3<f64> {
    if k >= j {
        return Vector3::zeros();
    }
    da[i][k].cross(&a[j]) + a[k].cross(&da[i][j])
}

/// E_w of eq. 15 and ∂E_w/∂θ (eq. 16) at `pose` with rates `qd`, accelerations `qdd` and the
/// averaged F̄_w (`moment`: n_x, n_y, n_z N·m in Σ_e).
pub fn wrist_cost(
    s: &IntentionSettings,
    pose: &ArmPose,
    qd: &Joints,
    qdd: &Joints,
    moment: &Vector3<f64>,
) -> Cost {
    let re = pose.elbow_frame().rotation.into_inner();
    let p = re.transpose() * pose.frames[7].rotation.matrix();
    let inv = s.hand_inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
    let desired = p * inv * p.transpose() * moment;
    let (a, da) = wrist_axes(pose);
    let (w, acc) = (qd.fixed_rows::<3>(4), qdd.fixed_rows::<3>(4));
    let combine = |col: &dyn Fn(usize) -> Vector3<f64>, x: &dyn Fn(usize) -> f64| {
        (0..3).fold(Vector3::zeros(), |sum, j| sum + col(j) * x(j))
    };
    // Ẍ_w = Σ_j a_j q̈_j + Σ_k q̇_k Σ_j ∂_k a_j q̇_j.
    let rate_term = |k: usize| combine(&|j| da[k][j], &|j| w[j]) * w[k];
    let measured = combine(&|j| a[j], &|j| acc[j]) + (0..3).map(rate_term).sum::<Vector3<f64>>();
    let mut dd = [Vector3::zeros(); 7];
    for i in 0..3 {
        let dp = cross_matrix(&a[i]) * p;
        let d_desired = (dp * inv * p.transpose() + p * inv * dp.transpose()) * moment;
        let d_accel = combine(&|j| da[i][j], &|j| acc[j]);
        let d_rates = (0..3)
            .map(|k| combine(&|j| second_derivative(&a, &da, i, k, j), &|j| w[j]) * w[k])
            .sum::<Vector3<f64>>();
        dd[4 + i] = d_desired - d_accel - d_rates;
    }
    cost(s.wrist_cost, desired, measured, &dd)
}

/// (I₇ − J⁺J)η with J⁺ = Jᵀ(JJᵀ)⁻¹: η less its part in the row space of J. Zero where JJᵀ has no
/// Cholesky factor.
pub fn null_space_projection(j: &Jacobian, eta: &Joints) -> Joints {
    let jjt: Matrix6<f64> = j * j.transpose();
    match Cholesky::new(jjt) {
        Some(c) => {
            let w: Vector6<f64> = c.solve(&(j * eta));
            eta - j.transpose() * w
        }
        None => Joints::zeros(),
    }
}

/// What the null-space term computed this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NullSpaceOutput {
    pub elbow: Cost,
    pub wrist: Cost,
    /// η of eq. 17, N·m.
    pub eta: Joints,
    /// (I₇ − J⁺J)η, N·m (before κ).
    pub torque: Joints,
}

/// Eqs. 9–17 across ticks: the F_elbow/F_wrist average and the acceleration estimate.
#[derive(Clone, Debug)]
pub struct IntentionTerm {
    s: IntentionSettings,
    average: WrenchAverage,
    acceleration: AccelerationEstimate,
}

impl IntentionTerm {
    pub fn new(settings: IntentionSettings, average_samples: usize) -> IntentionTerm {
        IntentionTerm {
            s: settings,
            average: WrenchAverage::new(average_samples),
            acceleration: AccelerationEstimate::new(),
        }
    }

    /// Forgets the average and the acceleration estimate.
    pub fn hold(&mut self) {
        self.average.clear();
        self.acceleration.reset();
    }

    /// One tick at `pose` (angles `q`, rates `qd`, period `dt`) with the hand Jacobian `j` and eq.
    /// 2's torques `tau`. As the paper writes it, τ_e and τ_w are eq. 2's torques whole — the share
    /// that holds the arm up included; with `less_gravity` the arm's gravity torques g(q) are taken
    /// off first (a variant for showing what the costs need, `intention_torque = "less_arm_gravity"`).
    pub fn step(
        &mut self,
        pose: &ArmPose,
        j: &Jacobian,
        (q, qd, dt): (&Joints, &Joints, f64),
        tau: &Joints,
    ) -> NullSpaceOutput {
        let qdd = self
            .acceleration
            .update(qd, dt, self.s.acceleration_time_constant_s);
        let tau = match &self.s.less_gravity {
            Some(arm) => tau - arm.gravity_torques(&arm.kinematics(q)),
            None => *tau,
        };
        let tau_e = tau.fixed_rows::<3>(0).into_owned();
        let tau_w = tau.fixed_rows::<3>(4).into_owned();
        let f_e = pose
            .elbow_force_from_torques(&tau_e)
            .unwrap_or_else(Vector3::zeros);
        let f_w = pose
            .wrist_moment_from_torques(&tau_w)
            .unwrap_or_else(Vector3::zeros);
        let mean = self
            .average
            .push(Vector6::new(f_e.x, f_e.y, f_e.z, f_w.x, f_w.y, f_w.z));
        let elbow = elbow_cost(&self.s, pose, q, qd, &qdd, &mean.fixed_rows::<3>(0).into());
        let wrist = wrist_cost(&self.s, pose, qd, &qdd, &mean.fixed_rows::<3>(3).into());
        let eta = elbow.gradient * self.s.elbow_weight + wrist.gradient * self.s.wrist_weight;
        NullSpaceOutput {
            elbow,
            wrist,
            eta,
            torque: null_space_projection(j, &eta),
        }
    }
}
