//! `sink.clik_scorer`'s sums and table on hand-made ticks with known answers.

use super::table::*;
use crate::shared::kinematics::pa10_arm5::pose;

#[test]
fn the_rms_distances_loops_and_pose_errors_are_the_ticks_known_values() {
    let human = [0.1, 0.7, 0.2, 1.1, 0.3];
    let mut bio = human;
    bio[2] += 2f64.to_radians();
    let mut classic = human;
    classic[0] -= 10f64.to_radians();
    let target = pose(&human);
    let mut s = Segment::new(1, [10.0, 9.0, 30.0], [10.0, 10.0, 20.0]);
    for _ in 0..4 {
        s.score(Method::Biomimetic, &human, &bio, &target);
        s.score(Method::Classic, &human, &classic, &target);
    }
    s.set_stats([20.0, 19.0, 80.0], [20.0, 20.0, 70.0]);
    let b = row(&[s], 0);
    let c = row(&[s], 1);
    assert!((b.joint_rms_deg[2] - 2.0).abs() < 1e-9 && b.joint_rms_deg[0] == 0.0);
    assert!((c.joint_rms_deg[0] - 10.0).abs() < 1e-9);
    assert_eq!(b.loops_per_pose, 5.0, "50 loops over 10 converged poses");
    assert_eq!(b.converged, 1.0);
    assert_eq!(c.loops_per_pose, 5.0);
    // Both robots miss the target (the wrong joints move the wrist).
    assert!(b.position_rms_mm > 1.0 && c.position_rms_mm > 10.0);
    let text = render(&[s]);
    assert!(
        text.contains("| 1 | biomimetic | 0.0 | 0.0 | 2.0 |"),
        "{text}"
    );
    assert!(text.contains("biomimetic / classic: 1.000"), "{text}");
}

#[test]
fn a_robot_on_the_human_joints_has_no_distance_and_no_pose_error() {
    let human = [-0.4, 0.5, -0.3, 1.4, -0.2];
    let mut s = Segment::new(2, [0.0; 3], [0.0; 3]);
    s.score(Method::Biomimetic, &human, &human, &pose(&human));
    let b = row(&[s], 0);
    assert!(b.joint_rms_deg.iter().all(|v| *v == 0.0));
    assert!(b.position_rms_mm < 1e-9 && b.roll_rms_deg < 1e-9 && b.within == 1.0);
}
