//! Tests of `driver.pa10_sim` through the harness.

use super::*;
use myoflow_engine::{Harness, Rate, Time};

#[test]
fn holds_its_initial_pose_before_any_command() {
    let mut h = Harness::from_toml::<Pa10Sim>("", Rate::hz(400)).unwrap();
    h.run_ticks(3).unwrap();
    assert_eq!(h.last("measured").unwrap(), default_initial().to_vec());
    assert_eq!(h.last("holding"), Some(vec![1.0]));
    let _ = h.feed("command", Time::ZERO, &[0.0; 7]);
}
