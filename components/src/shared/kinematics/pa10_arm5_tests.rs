//! The task model against the reference forward kinematics and Jacobians (`pa10.md`,
//! roboticstoolbox-python 1.5.0, copied in `pa10_reference.rs`), against finite differences, and
//! against the human arm's chain (the q_R = q identity of the module doc).

use super::*;
use crate::shared::kinematics::human_arm5::{self, ArmLengths};
use crate::shared::kinematics::pa10::reference::CONFIGS;

fn five(q: &[f64; 7]) -> Joints5 {
    [q[0], q[1], q[2], q[3], q[4]]
}

#[test]
fn the_wrist_is_the_reference_flange_less_the_hand_link() {
    for (n, c) in CONFIGS.iter().enumerate() {
        let p = pose(&five(&c.q));
        for (k, pk) in p.iter().take(3).enumerate() {
            // The flange is 0.07 m along z₇ (the third column of T) beyond the wrist centre.
            let wrist = c.t[k][3] - 0.07 * c.t[k][2] - if k == 2 { SHOULDER_Z_M } else { 0.0 };
            assert!(
                (pk - wrist).abs() < 1e-12,
                "config {n} axis {k}: {pk} vs {wrist}"
            );
        }
    }
}

#[test]
fn the_position_rows_are_the_reference_jacobian_moved_to_the_wrist() {
    for (n, c) in CONFIGS.iter().enumerate() {
        let (_, j) = pose_and_jacobian(&five(&c.q));
        let arm = Vector3::new(0.07 * c.t[0][2], 0.07 * c.t[1][2], 0.07 * c.t[2][2]);
        for i in 0..5 {
            let v = Vector3::new(c.j[0][i], c.j[1][i], c.j[2][i]);
            let w = Vector3::new(c.j[3][i], c.j[4][i], c.j[5][i]);
            let at_wrist = v - w.cross(&arm);
            for r in 0..3 {
                assert!(
                    (j[(r, i)] - at_wrist[r]).abs() < 1e-12,
                    "config {n} ({r}, {i})"
                );
            }
        }
    }
}

#[test]
fn the_jacobian_matches_central_differences() {
    let configs = [
        [0.3, 0.8, -0.4, 1.2, 0.5],
        [-1.1, 0.4, 0.9, 0.6, -1.3],
        [2.0, 1.3, 0.2, 1.9, 0.1],
    ];
    for q in configs {
        let (_, j) = pose_and_jacobian(&q);
        let h = 1e-6;
        for i in 0..5 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (pp, pm) = (pose(&qp), pose(&qm));
            for r in 0..4 {
                let fd = (pp[r] - pm[r]) / (2.0 * h);
                assert!(
                    (j[(r, i)] - fd).abs() < 1e-8,
                    "{q:?} ({r}, {i}): {} vs {fd}",
                    j[(r, i)]
                );
            }
        }
    }
}

#[test]
fn robot_and_human_arms_agree_at_equal_joint_angles() {
    let l = ArmLengths {
        upper_arm_m: UPPER_ARM_M,
        forearm_m: FOREARM_M,
    };
    for q in [
        [0.3, 0.8, -0.4, 1.2, 0.5],
        [-1.1, 0.4, 0.9, 0.6, -1.3],
        [0.0, 0.0, 0.0, 0.0, 0.0],
    ] {
        let human = human_arm5::forward(&q, &l);
        let p = pose(&q);
        for (k, pk) in p.iter().take(3).enumerate() {
            assert!((pk - human.wrist[k]).abs() < 1e-12, "{q:?} axis {k}");
        }
        let phi = human_arm5::roll(&human.forearm);
        assert!((p[3] - phi).abs() < 1e-12, "{q:?}: roll {} vs {phi}", p[3]);
    }
}

#[test]
fn straight_up_the_wrist_is_the_two_links_above_the_shoulder() {
    let p = pose(&[0.0; 5]);
    assert!(p[0].abs() < 1e-15 && p[1].abs() < 1e-15);
    assert!((p[2] - (UPPER_ARM_M + FOREARM_M)).abs() < 1e-15);
    // Stretched straight, the arm is singular: no manipulability.
    assert!(manipulability(&[0.0; 5]) < 1e-9);
    assert!(manipulability(&[0.2, 0.7, 0.1, 1.2, 0.3]) > 1e-3);
}
