use super::*;

fn teleop() -> (Protocol, ProtocolParams, ArmGeometry) {
    let (p, arm) = (ProtocolParams::default(), ArmGeometry::default());
    (Protocol::new(Session::Teleop, &p, &arm, 1).unwrap(), p, arm)
}

#[test]
fn teleop_runs_every_target_at_every_speed_after_the_mvc_block() {
    let (prot, p, _) = teleop();
    let mvc: Vec<_> = prot
        .segments
        .iter()
        .filter(|s| s.phase == Phase::Mvc)
        .collect();
    assert_eq!(mvc.len(), 4);
    let reaches: Vec<_> = prot
        .segments
        .iter()
        .filter(|s| s.phase == Phase::Reach)
        .collect();
    assert_eq!(reaches.len(), 15);
    for (i, r) in reaches.iter().enumerate() {
        assert_eq!(r.trial as usize, i + 1);
        assert_eq!(r.target as usize, i % 5 + 1);
        assert_eq!(r.speed as usize, i / 5 + 1);
        assert_eq!(r.duration_s, p.reach_durations_s[i / 5]);
    }
    let trial_time: f64 = p
        .reach_durations_s
        .iter()
        .map(|d| 5.0 * (2.0 * d + 1.0 + 1.6))
        .sum();
    let expected = 4.0 * 3.0 + 2.0 + trial_time + 1.0;
    assert!(
        (prot.end_s - expected).abs() < 1e-9,
        "{} vs {expected}",
        prot.end_s
    );
}

#[test]
fn a_reach_keeps_the_hand_on_the_straight_line_with_a_minimum_jerk_speed() {
    let (prot, p, arm) = teleop();
    let reach = prot
        .segments
        .iter()
        .find(|s| s.phase == Phase::Reach)
        .unwrap();
    let (from, to) = (p.rest_m, p.targets[0].position_m);
    for f in [0.0, 0.25, 0.5, 0.8, 1.0] {
        let t = reach.start_s + f * reach.duration_s;
        let st = reach.state(&arm, t);
        let hand = arm.wrist(st.q[0], st.q[1]);
        let (s, _, _) = min_jerk::profile(f * reach.duration_s, reach.duration_s);
        let expected = [
            from[0] + s * (to[0] - from[0]),
            from[1] + s * (to[1] - from[1]),
        ];
        assert!((hand[0] - expected[0]).abs() < 1e-12 && (hand[1] - expected[1]).abs() < 1e-12);
    }
}

#[test]
fn joint_rates_and_accelerations_of_a_reach_are_the_derivatives_of_its_angles() {
    let (prot, _, arm) = teleop();
    let reach = prot
        .segments
        .iter()
        .find(|s| s.phase == Phase::Reach)
        .unwrap();
    let (t, h) = (reach.start_s + 0.37 * reach.duration_s, 1e-6);
    let (st, sp, sm) = (
        reach.state(&arm, t),
        reach.state(&arm, t + h),
        reach.state(&arm, t - h),
    );
    for k in 0..3 {
        assert!(
            (st.qd[k] - (sp.q[k] - sm.q[k]) / (2.0 * h)).abs() < 1e-6,
            "qd[{k}]"
        );
        assert!(
            (st.qdd[k] - (sp.qd[k] - sm.qd[k]) / (2.0 * h)).abs() < 1e-4,
            "qdd[{k}]"
        );
    }
}

#[test]
fn the_identification_session_moves_one_joint_at_a_time_and_is_seeded() {
    let (p, arm) = (ProtocolParams::default(), ArmGeometry::default());
    let a = Protocol::new(Session::Identification, &p, &arm, 7).unwrap();
    let b = Protocol::new(Session::Identification, &p, &arm, 7).unwrap();
    let c = Protocol::new(Session::Identification, &p, &arm, 8).unwrap();
    assert_eq!(a.segments, b.segments);
    assert_ne!(a.segments, c.segments);
    let moves: Vec<_> = a
        .segments
        .iter()
        .filter_map(|s| match s.motion {
            Motion::Joints { from, to } if from == a.rest => Some(to),
            _ => None,
        })
        .collect();
    assert_eq!(moves.len(), 20);
    for (i, to) in moves.iter().enumerate() {
        let joint = if i < 10 { 1 } else { 2 };
        for k in 0..3 {
            if k == joint {
                assert_ne!(to[k], a.rest[k]);
            } else {
                assert_eq!(to[k], a.rest[k]);
            }
        }
    }
    assert!(a.end_s > 40.0 && a.end_s < 120.0, "{}", a.end_s);
}

#[test]
fn the_grasp_burst_peaks_then_holds_then_releases() {
    let (prot, p, _) = teleop();
    let hold = prot
        .segments
        .iter()
        .find(|s| s.phase == Phase::Hold)
        .unwrap();
    let at = |tau: f64| hold.effort(hold.start_s + tau, &p);
    assert_eq!(at(0.1), [0.0; 4]);
    assert_eq!(at(0.4), [0.0, 0.0, 0.55, 0.55]);
    assert_eq!(at(1.0), [0.0, 0.0, 0.32, 0.32]);
    assert_eq!(at(1.55), [0.0; 4]);
}

#[test]
fn find_walks_forward_and_back() {
    let (prot, _, _) = teleop();
    let mut cursor = 0;
    let late = prot.find(prot.end_s - 0.01, &mut cursor).start_s;
    assert!(late > 0.0);
    assert_eq!(prot.find(0.0, &mut cursor).start_s, 0.0);
    assert_eq!(
        prot.find(1e9, &mut cursor).start_s,
        prot.segments.last().unwrap().start_s
    );
}

#[test]
fn a_session_without_the_mvc_block_starts_with_the_settle() {
    let (mut p, arm) = (ProtocolParams::default(), ArmGeometry::default());
    p.mvc_block = false;
    let prot = Protocol::new(Session::Teleop, &p, &arm, 1).unwrap();
    assert!(prot.segments.iter().all(|s| s.phase != Phase::Mvc));
    assert_eq!(prot.segments[1].start_s, 2.0);
    assert_eq!(prot.segments[1].trial, 1);
}

#[test]
fn the_default_layout_passes_the_check_for_both_sessions() {
    let (p, arm) = (ProtocolParams::default(), ArmGeometry::default());
    p.check(Session::Teleop, &arm).unwrap();
    p.check(Session::Identification, &arm).unwrap();
}

#[test]
fn the_checked_session_length_is_the_teleop_session_and_bounds_the_identification_session() {
    let (p, arm) = (ProtocolParams::default(), ArmGeometry::default());
    let teleop = Protocol::new(Session::Teleop, &p, &arm, 1).unwrap();
    let bound = p.longest_session_s(Session::Teleop);
    assert!(
        (bound - teleop.end_s).abs() < 1e-9,
        "{bound} vs {}",
        teleop.end_s
    );
    let bound = p.longest_session_s(Session::Identification);
    for seed in 0..20 {
        let id = Protocol::new(Session::Identification, &p, &arm, seed).unwrap();
        assert!(id.end_s <= bound, "seed {seed}: {} > {bound}", id.end_s);
    }
}

#[test]
fn a_posture_out_of_reach_is_the_only_way_building_can_fail() {
    let arm = ArmGeometry::default();
    let p = ProtocolParams {
        rest_m: [2.0, 2.0],
        ..ProtocolParams::default()
    };
    assert!(p.check(Session::Teleop, &arm).is_err());
    assert_eq!(
        Protocol::new(Session::Teleop, &p, &arm, 1).unwrap_err(),
        Unreachable { x: 2.0, y: 2.0 }
    );
}

#[test]
fn extra_targets_come_after_every_listed_trial_which_keep_their_times() {
    let (plain, p, arm) = teleop();
    let extra = Target {
        position_m: [0.54, 0.36],
        wrist_rad: 0.0,
    };
    let with = ProtocolParams {
        extra_targets: vec![extra],
        ..p.clone()
    };
    let prot = Protocol::new(Session::Teleop, &with, &arm, 1).unwrap();
    // Every segment up to the last listed trial's return is the same; the final rest follows the
    // extra trials instead.
    let listed = plain.segments.len() - 1;
    assert_eq!(prot.segments[..listed], plain.segments[..listed]);
    let reaches: Vec<_> = prot.segments[listed..]
        .iter()
        .filter(|s| s.phase == Phase::Reach)
        .collect();
    assert_eq!(reaches.len(), 3);
    for (s, r) in reaches.iter().enumerate() {
        assert_eq!(
            (r.trial, r.target, r.speed),
            (16 + s as u32, 6, s as u32 + 1)
        );
        assert_eq!(
            r.motion,
            Motion::Line {
                from: p.rest_m,
                to: extra.position_m,
                wrist: [0.0, 0.0]
            }
        );
    }
    assert_eq!(with.target(6), Some(&extra));
    assert_eq!(with.target(5), Some(&p.targets[4]));
    assert_eq!(with.target(0), None);
    assert_eq!(with.target(7), None);
}
