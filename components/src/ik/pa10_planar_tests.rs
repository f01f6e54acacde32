//! Tests of `ik.pa10_planar` through the harness.

use super::*;
use crate::kinematics::pa10::planar_forward;
use myoflow_engine::{Harness, Rate, Time};

#[test]
fn a_planar_reference_pose_is_solved_back_to_its_joints() {
    // (q1, q4, q6) = (−0.7, 1.1, 0.4) → p = [0.835058, −0.052762, 0.317] (pa10.md, roboticstoolbox 1.5.0).
    let q = [-0.7, 1.1, 0.4];
    let p = planar_forward(q);
    let mut h = Harness::from_toml::<Pa10PlanarIk>(
        "acromion_m = [0.0, 0.0]\norientation_offset_rad = 0.8",
        Rate::hz(400),
    )
    .unwrap();
    // Tracker (x, y) = (X, −Y) with the acromion at the origin.
    h.feed("hand", Time::ZERO, &[p[0], -p[1]]);
    h.run_ticks(1).unwrap();
    let j = h.last("joints").unwrap();
    for (got, want) in [j[0], j[3], j[5]].iter().zip(q) {
        assert!((got - want).abs() < 1e-12, "{j:?}");
    }
    assert_eq!(h.last("reachable"), Some(vec![1.0]));
}
