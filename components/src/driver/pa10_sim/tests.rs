//! Tests of `driver.pa10_sim` through the harness.

use super::*;
use crate::shared::kinematics::pa10::planar_forward;
use myoflow_engine::{Harness, InputLink, Rate, Span, Time};

const RATE_HZ: u64 = 400;
const DT: f64 = 1.0 / RATE_HZ as f64;

fn rate() -> Rate {
    Rate::hz(RATE_HZ).unwrap()
}

fn sim(params: &str) -> Harness {
    Harness::from_toml::<Pa10Sim>(params, rate()).unwrap()
}

/// A simulator whose command link has a 20 ms `max_age`.
fn sim_with_max_age() -> Harness {
    let mut h = sim("");
    h.link(
        "command",
        InputLink {
            producer_rate: rate(),
            policy: None,
            max_age: Some(Span::from_millis(20)),
        },
    )
    .unwrap();
    h
}

fn at(k: u64) -> Time {
    rate().tick_time(k)
}

/// The default initial pose with joint `i` set to `v`.
fn initial_with(i: usize, v: f64) -> [f64; 7] {
    let mut q = default_initial();
    q[i] = v;
    q
}

#[test]
fn holds_its_initial_pose_before_any_command_and_reports_the_flange() {
    let mut h = sim("");
    h.run_ticks(3).unwrap();
    let q = default_initial();
    assert_eq!(h.output("measured").unwrap().len(), 3);
    assert_eq!(h.last("measured").unwrap().unwrap(), q.to_vec());
    assert_eq!(h.last("velocity").unwrap().unwrap(), vec![0.0; 7]);
    assert_eq!(h.output_channel("holding", 0).unwrap(), vec![1.0; 3]);
    let hand = h.last("hand").unwrap().unwrap();
    let p = planar_forward([q[0], q[3], q[5]]);
    for (got, want) in hand.iter().zip([p[0], p[1], 0.317]) {
        assert!((got - want).abs() < 1e-12, "{hand:?}");
    }
    assert!((hand[0] - 0.727609).abs() < 1e-6 && (hand[1] - 0.021213).abs() < 1e-6);
}

#[test]
fn a_small_step_follows_the_critically_damped_response_exactly() {
    // 0.01 rad on W2: the peak speed 0.01·ω/e = 0.185 rad/s stays far below the 2π rad/s limit.
    let (q0, r) = (0.0, 0.01);
    let mut h = sim("");
    h.feed("command", Time::ZERO, &initial_with(6, r)).unwrap();
    h.run_ticks(200).unwrap();
    let w = std::f64::consts::TAU * 8.0;
    for (k, q) in h.output_channel("measured", 6).unwrap().iter().enumerate() {
        let t = k as f64 * DT;
        let want = r + (q0 - r) * (1.0 + w * t) * (-w * t).exp();
        assert!((q - want).abs() < 1e-14, "tick {k}: {q} vs {want}");
    }
    for (k, v) in h.output_channel("velocity", 6).unwrap().iter().enumerate() {
        let t = k as f64 * DT;
        let want = (r - q0) * w * w * t * (-w * t).exp();
        assert!((v - want).abs() < 1e-12, "tick {k}: {v} vs {want}");
    }
    // The other joints did not move.
    assert_eq!(
        h.output_channel("measured", 0).unwrap(),
        vec![default_initial()[0]; 200]
    );
    assert_eq!(h.output_channel("holding", 0).unwrap(), vec![0.0; 200]);
}

#[test]
fn a_large_step_moves_at_exactly_the_speed_limit() {
    // S1 from −π/4 to 1 rad at its 1 rad/s limit: 1.785 rad takes 714 ticks of 2.5 mrad.
    let mut h = sim("");
    h.feed("command", Time::ZERO, &initial_with(0, 1.0))
        .unwrap();
    h.run_ticks(1000).unwrap();
    let q = h.output_channel("measured", 0).unwrap();
    let steps: Vec<f64> = q.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(
        steps.iter().all(|d| d.abs() <= DT * (1.0 + 1e-12)),
        "too fast"
    );
    let at_limit = steps.iter().filter(|d| (*d - DT).abs() < 1e-15).count();
    assert!(at_limit > 650, "only {at_limit} ticks at the limit");
    assert!(h
        .output_channel("velocity", 0)
        .unwrap()
        .iter()
        .all(|v| v.abs() <= 1.0));
    assert!((q[999] - 1.0).abs() < 1e-6, "{}", q[999]);
}

#[test]
fn an_out_of_range_command_is_clamped_to_the_limit_and_counted_once() {
    let e1 = JOINT_LIMITS_RAD[3];
    let mut h = sim("");
    h.feed("command", Time::ZERO, &initial_with(3, 3.0))
        .unwrap();
    h.feed("command", at(10), &initial_with(3, 1e300)).unwrap();
    h.run_ticks(1200).unwrap();
    let q = h.output_channel("measured", 3).unwrap();
    assert!(q.iter().all(|v| *v <= e1));
    assert!((q[1199] - e1).abs() < 1e-9, "{}", q[1199]);
    let clamped = h.output_channel("clamped_commands", 0).unwrap();
    assert_eq!(
        (clamped[0], clamped[9], clamped[10], clamped[1199]),
        (1.0, 1.0, 2.0, 2.0)
    );
    assert_eq!(h.last("rejected_commands").unwrap(), Some(vec![0.0]));
    // A clamped command is still followed: not holding.
    assert!(h
        .output_channel("holding", 0)
        .unwrap()
        .iter()
        .all(|v| *v == 0.0));
}

#[test]
fn a_nan_command_is_refused_and_the_previous_one_held() {
    let mut h = sim("");
    let good = initial_with(6, 0.2);
    let mut bad = good;
    bad[2] = f64::NAN;
    h.feed("command", Time::ZERO, &good).unwrap();
    h.feed("command", at(40), &bad).unwrap();
    h.feed("command", at(80), &initial_with(6, -0.2)).unwrap();
    h.run_ticks(120).unwrap();
    let holding = h.output_channel("holding", 0).unwrap();
    assert!(holding[..40].iter().all(|v| *v == 0.0));
    assert!(holding[40..80].iter().all(|v| *v == 1.0));
    assert!(holding[80..].iter().all(|v| *v == 0.0));
    let rejected = h.output_channel("rejected_commands", 0).unwrap();
    assert_eq!((rejected[39], rejected[40], rejected[119]), (0.0, 1.0, 1.0));
    // While refusing, W2 keeps converging on 0.2 and S3 never leaves π/2; then it follows −0.2.
    let w2 = h.output_channel("measured", 6).unwrap();
    assert!(w2[40..80].windows(2).all(|w| w[1] >= w[0] && w[1] <= 0.2));
    assert!(h
        .output("measured")
        .unwrap()
        .iter()
        .all(|(_, q)| q.iter().all(|v| v.is_finite()) && q[2] == default_initial()[2]));
    assert!(w2[119] < w2[80]);
}

#[test]
fn a_stale_command_at_rest_holds_the_position_exactly() {
    let mut h = sim_with_max_age();
    let target = initial_with(6, 0.05);
    for k in 0..400 {
        h.feed("command", at(k), &target).unwrap();
    }
    h.run_ticks(800).unwrap();
    let holding = h.output_channel("holding", 0).unwrap();
    // The last sample (tick 399) is stale once older than 20 ms = 8 ticks: from tick 408 on.
    assert_eq!(holding[407], 0.0);
    assert!(holding[408..].iter().all(|v| *v == 1.0));
    let w2 = h.output_channel("measured", 6).unwrap();
    let held = w2[408];
    assert!((held - 0.05).abs() < 1e-9);
    assert!(w2[408..].iter().all(|v| (v - held).abs() < 1e-12));
}

#[test]
fn a_stale_command_while_moving_brings_the_arm_to_rest_where_it_went_stale_then_resumes() {
    let mut h = sim_with_max_age();
    // A ramp on W2 at 0.5 rad/s for 0.5 s, then silence, then a fresh command at 1.5 s.
    for k in 0..200 {
        h.feed("command", at(k), &initial_with(6, 0.5 * k as f64 * DT))
            .unwrap();
    }
    for k in 600..800 {
        h.feed("command", at(k), &initial_with(6, -0.1)).unwrap();
    }
    h.run_ticks(800).unwrap();
    let (w2, v) = (
        h.output_channel("measured", 6).unwrap(),
        h.output_channel("velocity", 6).unwrap(),
    );
    let holding = h.output_channel("holding", 0).unwrap();
    assert!(holding[..208].iter().all(|x| *x == 0.0));
    assert!(holding[208..600].iter().all(|x| *x == 1.0));
    assert!(v[207] > 0.3, "moving when it went stale: {}", v[207]);
    // The reference froze at the position of tick 208; the servo settles back onto it.
    let onset = w2[208];
    assert!((w2[599] - onset).abs() < 1e-9, "{} vs {onset}", w2[599]);
    assert!(v[599].abs() < 1e-9);
    // Fresh again: follows the new command.
    assert!(holding[600..].iter().all(|x| *x == 0.0));
    assert!((w2[799] + 0.1).abs() < 1e-6, "{}", w2[799]);
}

#[test]
fn params_that_cannot_work_are_refused() {
    for (params, words) in [
        (
            "natural_frequency_hz = 0.0",
            "`natural_frequency_hz` must be positive",
        ),
        (
            "initial_rad = [0.0, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0]",
            "param `initial_rad[3]` joint 4 is 2.5 rad, outside its limit",
        ),
        (
            "speed_limits_rad_s = [1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0]",
            "param `speed_limits_rad_s[3]` must be positive and at most 1000 rad/s, not -1.0",
        ),
    ] {
        let err = Harness::from_toml::<Pa10Sim>(params, rate()).err().unwrap();
        assert!(err.to_string().contains(words), "{params}: {err}");
    }
}

/// What would overflow the servo's arithmetic (ω²Δt, e·ω²Δt) into NaN joints is refused, naming the
/// param and its index.
#[test]
fn non_finite_and_huge_params_are_refused_at_their_key() {
    for (params, message) in [
        (
            "natural_frequency_hz = nan",
            "param `natural_frequency_hz` must be positive and at most 1000000 Hz, not NaN",
        ),
        (
            "natural_frequency_hz = inf",
            "param `natural_frequency_hz` must be positive and at most 1000000 Hz, not inf",
        ),
        (
            "natural_frequency_hz = 1e308",
            "param `natural_frequency_hz` must be positive and at most 1000000 Hz, not 1e308",
        ),
        (
            "joint_limits_rad = [3.0, 1.6, 3.0, 2.3, 1e308, 2.8, 4.4]",
            "param `joint_limits_rad[4]` must be positive and at most 1000 rad (the joint moves within ±limit), not 1e308",
        ),
        (
            "joint_limits_rad = [nan, 1.6, 3.0, 2.3, 4.4, 2.8, 4.4]",
            "param `joint_limits_rad[0]` must be positive and at most 1000 rad (the joint moves within ±limit), not NaN",
        ),
        (
            "speed_limits_rad_s = [1.0, 1.0, 2.0, 2.0, 6.3, 6.3, inf]",
            "param `speed_limits_rad_s[6]` must be positive and at most 1000 rad/s, not inf",
        ),
        (
            "initial_rad = [0.0, 0.0, nan, 0.0, 0.0, 0.0, 0.0]",
            "param `initial_rad[2]` joint 3 is NaN rad, outside its limit ±3.0369 rad",
        ),
    ] {
        let err = Harness::from_toml::<Pa10Sim>(params, rate())
            .err()
            .unwrap();
        assert_eq!(err.to_string(), message, "{params}");
    }
}

/// At the caps the servo still runs: a 1 MHz servo reaches the command within the speed limit, with
/// finite joints throughout.
#[test]
fn the_largest_accepted_params_run_with_finite_joints() {
    let mut h = sim("natural_frequency_hz = 1e6\n\
         joint_limits_rad = [1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3]\n\
         speed_limits_rad_s = [1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3]");
    h.feed(
        "command",
        Time::ZERO,
        &[1e3, -1e3, 1e3, -1e3, 1e3, -1e3, 1e3],
    )
    .unwrap();
    h.feed("command", at(5), &[-1e300, 1e300, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap();
    h.run_ticks(20).unwrap();
    assert_eq!(h.rejected(), 0, "every output sample finite");
    let q = h.output("measured").unwrap();
    assert_eq!(q.len(), 20);
    assert!(q.iter().all(|(_, q)| q.iter().all(|v| v.abs() <= 1e3)));
    assert_eq!(h.last("clamped_commands").unwrap(), Some(vec![1.0]));
}

#[test]
fn in_velocity_mode_the_joints_integrate_the_command_within_the_speed_limits() {
    let mut h = sim("command_mode = \"velocity\"");
    let mut cmd = [0.0; 7];
    cmd[0] = 0.5;
    cmd[1] = -3.0; // beyond joint 2's 1 rad/s: clamped and counted
    for k in 0..10 {
        h.feed("command", at(k), &cmd).unwrap();
    }
    h.run_ticks(11).unwrap();
    let q = h.last("measured").unwrap().unwrap();
    let q0 = default_initial();
    assert!((q[0] - (q0[0] + 10.0 * 0.5 * DT)).abs() < 1e-15);
    assert!((q[1] - (q0[1] - 10.0 * 1.0 * DT)).abs() < 1e-15);
    assert_eq!(q[2], q0[2]);
    assert_eq!(h.last("clamped_commands").unwrap().unwrap()[0], 10.0);
}

#[test]
fn in_velocity_mode_a_joint_stops_at_its_limit() {
    let mut h = sim(&format!(
        "command_mode = \"velocity\"\ninitial_rad = {:?}",
        initial_with(3, JOINT_LIMITS_RAD[3] - 0.001)
    ));
    let mut cmd = [0.0; 7];
    cmd[3] = 2.0;
    for k in 0..5 {
        h.feed("command", at(k), &cmd).unwrap();
    }
    h.run_ticks(6).unwrap();
    assert_eq!(h.last("measured").unwrap().unwrap()[3], JOINT_LIMITS_RAD[3]);
    assert_eq!(h.last("velocity").unwrap().unwrap()[3], 0.0);
}
