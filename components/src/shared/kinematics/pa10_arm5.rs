//! The PA-10's first five joints as the task model of the biomimetic inverse kinematics (Artemiadis,
//! Katsiaris & Kyriakopoulos, section 2.3.2): the joint vector q_R of eq. 10, the pose vector
//! p = [x y z r] it controls, and the 4 × 5 Jacobian of eq. 11, ṗ = J(q_R) q̇_R.
//!
//! The pose (the paper names "the end-effector" and "the roll orientation angle"; choices made here):
//! - (x, y, z) is the wrist centre, the origin of DH frame 5 (joints 6 and 7 do not move it, so it is
//!   the point five joints place), relative to the shoulder, the origin of frame 1 (the base frame
//!   raised by d₁ = 0.317 m). The equivalent points of section 3.2.1 are wrist points relative to the
//!   human shoulder, so this is the point they are compared with.
//! - r is the roll φ = atan2(r₃₂, r₃₃) (eq. 36, the human side's roll) of the forearm frame, frame 5
//!   before its DH twist α₅ = −90°: R_f = R₀⁵ Rx(+90°).
//!
//! Why q_R = q (Fig. 1's equivalence of the human and robot joints) holds exactly: with a = 0 and the
//! twists of Table I, the PA-10's first five standard-DH transforms Rz(θᵢ) Tz(dᵢ) Rx(αᵢ) regroup as
//! Tz(d₁) · [Rz(θ₁)] [Rx(−90°) Rz(θ₂)] [Rx(90°) Rz(θ₃) Tz(d₃)] [Rx(−90°) Rz(θ₄)] [Rx(90°) Rz(θ₅) Tz(d₅)]
//! · Rx(−90°), and the bracketed product is Table 2's modified-DH chain of the human arm (eq. 22) with
//! L₁ = d₃ = 0.45 m and L₂ = d₅ = 0.48 m. So the robot's wrist and forearm frame, relative to its
//! shoulder, are the human's (in the human's shoulder frame: x forward, y right, z down) at equal joint
//! angles, coordinate for coordinate. Physically the robot's frame is the human's turned half a turn
//! about the forward axis (the robot's z is up): a floor-mounted PA-10 holds "up" the configurations
//! a seated human holds "down". The tests check this identity against
//! [`crate::shared::kinematics::human_arm5::forward`] and the reference forward kinematics.
//!
//! The roll's derivative: with the geometric Jacobian's angular rows, Ṙ = [ω]× R, so
//! ṙ₃ⱼ = −ω_y r₁ⱼ + ω_x r₂ⱼ and ṙ = (r₃₃ ṙ₃₂ − r₃₂ ṙ₃₃)/(r₃₂² + r₃₃²). The roll is undefined where
//! r₃₂ = r₃₃ = 0 (the forearm frame's x axis vertical); there the row is set to zero and the damped
//! pseudo-inverse of the inverse kinematics takes over.

use nalgebra::{Matrix3, Matrix4, SMatrix, Vector3};

use super::pa10::{dh_transform, DH};

/// The five joints of eq. 10, rad.
pub type Joints5 = [f64; 5];
/// The pose of eq. 11: wrist x, y, z (m, from the shoulder) and roll r (rad).
pub type Pose4 = [f64; 4];
/// The Jacobian of eq. 11.
pub type Jacobian4x5 = SMatrix<f64, 4, 5>;

/// The shoulder above the base, m (d₁ of Table I).
pub const SHOULDER_Z_M: f64 = 0.317;
/// The robot's upper arm R₁ and forearm R₂ (d₃, d₅ of Table I), m — eqs. 19 and 21's link lengths.
pub const UPPER_ARM_M: f64 = 0.45;
pub const FOREARM_M: f64 = 0.48;
/// Below this r₃₂² + r₃₃² the roll is taken as undefined (its Jacobian row is zero).
pub const ROLL_SINGULAR: f64 = 1e-12;

/// The frames the pose and Jacobian need: T₀⁰ … T₀⁵.
fn frames(q: &Joints5) -> [Matrix4<f64>; 6] {
    let mut t = [Matrix4::identity(); 6];
    for i in 0..5 {
        let (alpha, d) = DH[i];
        t[i + 1] = t[i] * dh_transform(q[i], alpha, d);
    }
    t
}

/// R_f = R₀⁵ Rx(+90°): frame 5 without its twist (the human's frame 5).
fn forearm_frame(t5: &Matrix4<f64>) -> Matrix3<f64> {
    let r = t5.fixed_view::<3, 3>(0, 0);
    // Rx(90°) = [[1, 0, 0], [0, 0, −1], [0, 1, 0]]: columns (x, y, z) → (x, z, −y).
    Matrix3::from_columns(&[
        r.column(0).into_owned(),
        r.column(2).into_owned(),
        -r.column(1).into_owned(),
    ])
}

fn roll_of(r: &Matrix3<f64>) -> f64 {
    r[(2, 1)].atan2(r[(2, 2)])
}

/// The wrist centre relative to the base (not the shoulder), m.
fn wrist_in_base(t5: &Matrix4<f64>) -> Vector3<f64> {
    Vector3::new(t5[(0, 3)], t5[(1, 3)], t5[(2, 3)])
}

/// p(q) = [x y z r] (eq. 11's task vector).
pub fn pose(q: &Joints5) -> Pose4 {
    let t = frames(q);
    let w = wrist_in_base(&t[5]);
    [w.x, w.y, w.z - SHOULDER_Z_M, roll_of(&forearm_frame(&t[5]))]
}

/// p(q) and J(q) = ∂p/∂q (eq. 11) together (one pass over the chain).
pub fn pose_and_jacobian(q: &Joints5) -> (Pose4, Jacobian4x5) {
    let t = frames(q);
    let w = wrist_in_base(&t[5]);
    let rf = forearm_frame(&t[5]);
    let (r32, r33) = (rf[(2, 1)], rf[(2, 2)]);
    let norm = r32 * r32 + r33 * r33;
    let mut j = Jacobian4x5::zeros();
    for i in 0..5 {
        let z = Vector3::new(t[i][(0, 2)], t[i][(1, 2)], t[i][(2, 2)]);
        let o = Vector3::new(t[i][(0, 3)], t[i][(1, 3)], t[i][(2, 3)]);
        let v = z.cross(&(w - o));
        j[(0, i)] = v.x;
        j[(1, i)] = v.y;
        j[(2, i)] = v.z;
        if norm > ROLL_SINGULAR {
            let d32 = -z.y * rf[(0, 1)] + z.x * rf[(1, 1)];
            let d33 = -z.y * rf[(0, 2)] + z.x * rf[(1, 2)];
            j[(3, i)] = (r33 * d32 - r32 * d33) / norm;
        }
    }
    let p = [w.x, w.y, w.z - SHOULDER_Z_M, r32.atan2(r33)];
    (p, j)
}

/// Manipulability w(q) = √det(J Jᵀ) (Yoshikawa; Sciavicco & Siciliano eq. 3.56).
pub fn manipulability(q: &Joints5) -> f64 {
    let (_, j) = pose_and_jacobian(q);
    (j * j.transpose()).determinant().max(0.0).sqrt()
}

#[cfg(test)]
#[path = "pa10_arm5_tests.rs"]
mod tests;
