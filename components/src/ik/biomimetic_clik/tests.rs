//! `ik.biomimetic_clik` and `ik.classic_clik` through the harness: a held target is reached and
//! counted, the velocity is the loop's, bad params are refused at their key.

use myoflow_engine::{BuildEnv, Harness, Rate, Time};

use super::*;
use crate::ik::classic_clik::ClassicClik;
use crate::shared::kinematics::pa10_arm5::pose;
use crate::shared::scratch::ScratchDir;

const MODEL: &str = include_str!("../../../../graphs/models/biomimetic.toml");

fn rate() -> Rate {
    Rate::hz(500).unwrap()
}

fn biomimetic(dir: &std::path::Path) -> Harness {
    std::fs::write(dir.join("arm.toml"), MODEL).unwrap();
    let mut env = BuildEnv::standalone("clik", rate(), 0);
    env.base_dir = dir.to_path_buf();
    Harness::from_toml_in::<BiomimeticClik>("model = \"arm.toml\"", env).unwrap()
}

fn reaches_a_held_target(h: &mut Harness) {
    let target = pose(&[0.2, 0.7, 0.1, 1.2, 0.2]);
    h.feed("target", Time::ZERO, &target).unwrap();
    h.run_ticks(400).unwrap();
    let stats = h.last("stats").unwrap().unwrap();
    assert_eq!(stats[0], 1.0, "one pose");
    assert_eq!(stats[1], 1.0, "it converged");
    assert!(stats[2] > 5.0 && stats[2] < 400.0, "{stats:?}");
    let e = h.last("error").unwrap().unwrap();
    assert!(e[..3].iter().all(|v| v.abs() <= 0.001) && e[3].abs() <= 1f64.to_radians());
    let v = h.last("velocity").unwrap().unwrap();
    assert_eq!((v[5], v[6]), (0.0, 0.0));
}

#[test]
fn the_biomimetic_loop_reaches_a_held_target_and_counts_its_loops() {
    let dir = ScratchDir::new("biomimetic-clik");
    let mut h = biomimetic(dir.path());
    reaches_a_held_target(&mut h);
}

#[test]
fn the_classic_loop_reaches_a_held_target_and_counts_its_loops() {
    let mut h = Harness::from_toml::<ClassicClik>("", rate()).unwrap();
    reaches_a_held_target(&mut h);
}

#[test]
fn before_any_target_it_sends_zero_velocity_from_its_initial_joints() {
    let mut h = Harness::from_toml::<ClassicClik>(
        "clik = { initial_rad = [0.1, 0.5, 0.0, 1.0, 0.0] }",
        rate(),
    )
    .unwrap();
    h.run_ticks(3).unwrap();
    assert_eq!(h.last("velocity").unwrap().unwrap(), vec![0.0; 7]);
    assert_eq!(
        h.last("joints").unwrap().unwrap(),
        vec![0.1, 0.5, 0.0, 1.0, 0.0]
    );
}

#[test]
fn params_that_cannot_work_are_refused_at_their_key() {
    for (params, key) in [
        (
            "clik = { gains_per_s = [250.0, 250.0, 600.0, 250.0] }",
            "clik.gains_per_s[2]",
        ),
        ("clik = { tolerance_mm = 0.0 }", "clik.tolerance_mm"),
        ("null_space_gain = -1.0", "null_space_gain"),
        (
            "clik = { initial_rad = [0.0, 2.0, 0.0, 0.0, 0.0] }",
            "clik.initial_rad[1]",
        ),
        (
            "clik = { speed_limits_rad_s = [1.0, 1.0, nan, 1.0, 1.0] }",
            "clik.speed_limits_rad_s[2]",
        ),
        ("joint_limit_weight = inf", "joint_limit_weight"),
    ] {
        let err = Harness::from_toml::<ClassicClik>(params, rate())
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains(key), "{params}: {err}");
    }
}

#[test]
fn a_model_without_five_joints_is_refused() {
    let dir = ScratchDir::new("biomimetic-clik-3");
    let three = include_str!("../../estimator/biomimetic_density_tests.rs");
    let start = three.find("format = ").unwrap();
    let end = three[start..].find("\"#;").unwrap();
    std::fs::write(dir.path().join("three.toml"), &three[start..start + end]).unwrap();
    let mut env = BuildEnv::standalone("clik", rate(), 0);
    env.base_dir = dir.path().to_path_buf();
    let err = Harness::from_toml_in::<BiomimeticClik>("model = \"three.toml\"", env)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("five"), "{err}");
}
