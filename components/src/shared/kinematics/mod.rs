//! Kinematics shared by the EMG-teleoperation components (Artemiadis & Kyriakopoulos, "Teleoperation of a
//! robot arm in 2D catching movements using EMG signals and a bio-inspired motion law"):
//!
//! - [`planar_arm`]: the seated subject's 3-link planar arm (eq. 7, eq. 18, the elbow-from-hand map of
//!   eq. 20) and its two-link inverse kinematics;
//! - [`straight_line`]: the bio-inspired motion law's line geometry, f1…f4 of eqs. 8–17;
//! - [`pa10`]: the PA-10's Denavit–Hartenberg chain (eqs. 27–29), its planar form (eq. 22), the
//!   human → robot transform (eqs. 23–24) and the planar inverse kinematics (eqs. 25–26);
//! - [`pa10_arm5`]: its first five joints as the biomimetic inverse kinematics' task model
//!   (p = [x y z r], the 4 × 5 Jacobian of eq. 11);
//! - [`min_jerk`]: the minimum-jerk point-to-point profile of Flash & Hogan;
//! - [`human_arm5`]: the 5-DoF human arm of the biomimetic inverse kinematics (Artemiadis, Katsiaris &
//!   Kyriakopoulos, appendix, eqs. 22–38), its forward kinematics and the angles from two trackers.
//!
//! And the 7-DoF power-assist exoskeleton of Hayashi, Kiguchi & Dubey ([`exo7`]): its DH model, the
//! paper's Fig. 5 frames, the Jacobians of eqs. 3, 9 and 13, the wearer's anthropometry. The frames
//! and signs below are the planar teleoperation's; [`exo7`] documents its own.
//!
//! Frames and signs (the paper's eqs. 6, 7, 23 and 24 do not agree on one convention; these do, and every
//! component uses them): the tracker frame has x forward over the table, y to the subject's right and z
//! down (the Polhemus habit). The subject uses the right arm; at q1 = 0 the upper arm points along +y
//! (laterally, the "y-axis parallel to the upper arm when the adduction–abduction angle is zero" of
//! section II.C). Angles are positive about +z as eq. 7 has them, so the forward swing of the shoulder
//! and the flexion of elbow and wrist are negative angles. With eq. 23 (X = x − x_ac, Y = −(y − y_ac))
//! this makes the paper's branch choice of eq. 25 (q_R4 > 0, q_R1 < 0) the one that mirrors the arm.

pub mod exo7;
pub mod human_arm5;
pub mod min_jerk;
pub mod pa10;
pub mod pa10_arm5;
pub mod planar_arm;
pub mod straight_line;

/// A point or vector in the plane of motion, metres.
pub type P2 = [f64; 2];

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::wrap_angle;
    use std::f64::consts::PI;

    #[test]
    fn wrap_angle_maps_into_minus_pi_to_pi() {
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-15);
        assert_eq!(wrap_angle(0.25), 0.25);
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
    }
}
