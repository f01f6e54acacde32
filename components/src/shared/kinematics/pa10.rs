//! The Mitsubishi PA-10: its Denavit–Hartenberg chain (paper appendix, eqs. 27–29, Table I), the planar
//! form used for teleoperation (eq. 22: q_R2 = q_R3 = π/2, q_R5 = q_R7 = 0), the human → robot transform
//! (eqs. 23–24) and the planar inverse kinematics with the paper's branch choice (eqs. 25–26).

use nalgebra::{Matrix4, Vector3};

use super::{wrap_angle, P2};

/// Table I: (α_i rad, d_i m) for joints 1…7; every a_i is 0.
pub const DH: [(f64, f64); 7] = [
    (-std::f64::consts::FRAC_PI_2, 0.317),
    (std::f64::consts::FRAC_PI_2, 0.0),
    (-std::f64::consts::FRAC_PI_2, 0.45),
    (std::f64::consts::FRAC_PI_2, 0.0),
    (-std::f64::consts::FRAC_PI_2, 0.48),
    (std::f64::consts::FRAC_PI_2, 0.0),
    (0.0, 0.07),
];

/// Upper arm (shoulder to elbow), forearm (elbow to wrist) and hand (wrist to flange), m.
pub const LINKS: [f64; 3] = [0.45, 0.48, 0.07];
/// The height of the plane of motion above the base, m (eq. 22).
pub const PLANE_Z: f64 = 0.317;
/// The constant joints of the planar form: q_R2 = q_R3 = π/2, q_R5 = q_R7 = 0.
pub const PLANAR_FIXED: [(usize, f64); 4] = [
    (1, std::f64::consts::FRAC_PI_2),
    (2, std::f64::consts::FRAC_PI_2),
    (4, 0.0),
    (6, 0.0),
];

/// Joint-angle limits ±θ_max of S1, S2, S3, E1, E2, W1, W2 (joints 1…7), rad: ±177°, ±94°, ±174°,
/// ±137°, ±255°, ±165°, ±255°. Neither the paper nor `pa10.md` gives them; these are the PA10-7C
/// figures of Mitsubishi Heavy Industries' specification sheet as quoted in the PA-10 literature.
pub const JOINT_LIMITS_RAD: [f64; 7] = [
    177.0 * DEG,
    94.0 * DEG,
    174.0 * DEG,
    137.0 * DEG,
    255.0 * DEG,
    165.0 * DEG,
    255.0 * DEG,
];
/// Joint speed limits of joints 1…7, rad/s: 57°/s (1 rad/s) for S1 and S2, 114°/s (2 rad/s) for S3
/// and E1, 360°/s (2π rad/s) for E2, W1 and W2 (same source as [`JOINT_LIMITS_RAD`]).
pub const JOINT_SPEED_LIMITS_RAD_S: [f64; 7] = [
    1.0,
    1.0,
    2.0,
    2.0,
    std::f64::consts::TAU,
    std::f64::consts::TAU,
    std::f64::consts::TAU,
];
const DEG: f64 = std::f64::consts::PI / 180.0;

/// Eq. 27: T_{i−1,i} = Rz(q)·Tz(d)·Tx(a)·Rx(α) with a = 0.
pub(crate) fn dh_transform(q: f64, alpha: f64, d: f64) -> Matrix4<f64> {
    let (cq, sq, ca, sa) = (q.cos(), q.sin(), alpha.cos(), alpha.sin());
    Matrix4::new(
        cq,
        -ca * sq,
        sa * sq,
        0.0,
        sq,
        ca * cq,
        -sa * cq,
        0.0,
        0.0,
        sa,
        ca,
        d,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Eq. 28: the flange pose T_0^7 for joint angles `q`.
pub fn forward(q: &[f64; 7]) -> Matrix4<f64> {
    frames(q)[7]
}

/// T_0^i for i = 0…7 (T_0^0 = I).
fn frames(q: &[f64; 7]) -> [Matrix4<f64>; 8] {
    let mut t = [Matrix4::identity(); 8];
    for i in 0..7 {
        let (alpha, d) = DH[i];
        t[i + 1] = t[i] * dh_transform(q[i], alpha, d);
    }
    t
}

/// The geometric Jacobian of the flange in the base frame, rows [vx vy vz ωx ωy ωz].
pub fn jacobian(q: &[f64; 7]) -> [[f64; 7]; 6] {
    let t = frames(q);
    let p_end = Vector3::new(t[7][(0, 3)], t[7][(1, 3)], t[7][(2, 3)]);
    let mut j = [[0.0; 7]; 6];
    for i in 0..7 {
        let z = Vector3::new(t[i][(0, 2)], t[i][(1, 2)], t[i][(2, 2)]);
        let p = Vector3::new(t[i][(0, 3)], t[i][(1, 3)], t[i][(2, 3)]);
        let v = z.cross(&(p_end - p));
        for r in 0..3 {
            j[r][i] = v[r];
            j[r + 3][i] = z[r];
        }
    }
    j
}

/// The full joint vector of the planar form for (q_R1, q_R4, q_R6).
pub fn planar_joints(q: [f64; 3]) -> [f64; 7] {
    let mut full = [0.0; 7];
    for (i, v) in PLANAR_FIXED {
        full[i] = v;
    }
    full[0] = q[0];
    full[3] = q[1];
    full[5] = q[2];
    full
}

/// Eq. 22: (X, Y) of the flange for (q_R1, q_R4, q_R6); Z is [`PLANE_Z`].
pub fn planar_forward(q: [f64; 3]) -> P2 {
    let (a1, a14, a146) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
    let [l1, l2, l3] = LINKS;
    [
        l1 * a1.cos() + l2 * a14.cos() + l3 * a146.cos(),
        l1 * a1.sin() + l2 * a14.sin() + l3 * a146.sin(),
    ]
}

/// ∂(X, Y, Q)/∂(q_R1, q_R4, q_R6) of eq. 22 with Q = q_R1 + q_R4 + q_R6, row-major.
pub fn planar_jacobian(q: [f64; 3]) -> [[f64; 3]; 3] {
    let (a1, a14, a146) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
    let [l1, l2, l3] = LINKS;
    let (s3, c3) = (l3 * a146.sin(), l3 * a146.cos());
    let (s2, c2) = (l2 * a14.sin() + s3, l2 * a14.cos() + c3);
    let (s1, c1) = (l1 * a1.sin() + s2, l1 * a1.cos() + c2);
    [[-s1, -s2, -s3], [c1, c2, c3], [1.0, 1.0, 1.0]]
}

/// Eq. 23: a point of the tracker frame in the robot's frame, X = x − x_ac, Y = −(y − y_ac).
pub fn to_robot_frame(p: P2, acromion: P2) -> P2 {
    [p[0] - acromion[0], -(p[1] - acromion[1])]
}

/// Eq. 24: the flange orientation Q = −(q1 + q2 + q3) + `offset_rad` for human joint angles q1…q3.
pub fn robot_orientation(human: [f64; 3], offset_rad: f64) -> f64 {
    wrap_angle(-(human[0] + human[1] + human[2]) + offset_rad)
}

/// The outcome of the planar inverse kinematics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarIk {
    /// (q_R1, q_R4, q_R6), rad.
    pub joints: [f64; 3],
    /// K of eq. 26 was outside [−1, 1] (the wrist point out of reach) and was clamped: the arm is
    /// stretched or folded towards the point instead.
    pub clamped: bool,
}

/// Eqs. 25–26 for a flange target (X, Y) and orientation Q, with the paper's branch: the positive root
/// for q_R4 (elbow bent the way the human elbow bends) and, for q_R1, the root of eq. 25's ± that
/// reproduces Y′ as well as X′: the paper's "negative" one whenever Y′ ≥ 0 (the wrist on the medial side
/// of the shoulder, where the paper's targets are), the positive one for Y′ < 0 (where the printed
/// formula would put the wrist at (X′, −Y′)).
pub fn planar_inverse(target: P2, q_orient: f64) -> PlanarIk {
    let [l1, l2, l3] = LINKS;
    let xp = target[0] - l3 * q_orient.cos();
    let yp = target[1] - l3 * q_orient.sin();
    let k_raw = (xp * xp + yp * yp - (l1 * l1 + l2 * l2)) / (2.0 * l1 * l2);
    let clamped = !(-1.0..=1.0).contains(&k_raw);
    let k = k_raw.clamp(-1.0, 1.0);
    let q4 = (1.0 - k * k).sqrt().atan2(k);
    let (ar, br) = (l1 + l2 * q4.cos(), -l2 * q4.sin());
    // Eq. 25's second term is atan2(±√(1 − c²), c) with c = X′/√(A_R² + B_R²) = X′/|(X′, Y′)| (also for
    // a clamped K, where the arm is aimed at the point). Since √(1 − c²) = |Y′|/|(X′, Y′)| and atan2 is
    // scale-free, it is computed as atan2(±|Y′|, X′): the same angle without the cancellation in
    // 1 − c² that costs ~1e-8 rad as Y′ → 0. The root: −|Y′| for Y′ ≥ 0, +|Y′| for Y′ < 0.
    let sign = if yp >= 0.0 { -1.0 } else { 1.0 };
    let q1 = br.atan2(ar) - (sign * yp.abs()).atan2(xp);
    let q1 = wrap_angle(q1);
    let q6 = wrap_angle(-q1 - q4 + q_orient);
    PlanarIk {
        joints: [q1, q4, q6],
        clamped,
    }
}

#[cfg(test)]
#[path = "pa10_reference.rs"]
pub(crate) mod reference;
