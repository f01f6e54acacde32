//! `driver.gripper_sim`: a simulated gripper at the PA-10's flange, closed by the grasp command
//! (paper section II.E: "the appropriate command is sent to the gripper attached at the end-effector").

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, Ports, StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A gripper whose aperture runs at constant speed between open (1) and closed (0).
///
/// The paper names no gripper; this one closes from fully open in `close_time_s` and opens from fully
/// closed in `open_time_s`, linearly, and reports `closed` once the aperture is exactly 0. Each tick it
/// first reads the command, then publishes the state at the tick's time, then moves for one tick.
/// A stale command (never received, or older than the link's `max_age`) stops the jaws where they are:
/// a gripper holding an object keeps holding it rather than dropping it or closing further.
///
/// Ports:
/// - in `command` (bool × 1): true = close, false = open; give the link a `max_age`;
/// - out `aperture` (f64 × 1, fraction of fully open, 0…1);
/// - out `closed` (bool × 1): the aperture is 0.
pub struct GripperSim {
    close_per_tick: f64,
    open_per_tick: f64,
    aperture: f64,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GripperSimParams {
    /// Time from fully open to closed, s (the paper gives none).
    #[serde(default = "half_second")]
    pub close_time_s: f64,
    /// Time from closed to fully open, s.
    #[serde(default = "half_second")]
    pub open_time_s: f64,
    /// Start closed instead of open.
    #[serde(default)]
    pub start_closed: bool,
}

fn half_second() -> f64 {
    0.5
}

impl ComponentKind for GripperSim {
    type Params = GripperSimParams;
    const KIND: &'static str = "driver.gripper_sim";
    const DOC: &'static str =
        "Simulated gripper: aperture moves at constant speed to the bool close/open command.";

    fn ports(p: &GripperSimParams) -> Result<Ports, BuildError> {
        check(p)?;
        Ok(Ports::new()
            .bool_input("command", 1, "true = close, false = open")
            .output("aperture", 1, "fraction of fully open, 0…1")
            .bool_output("closed", 1, "the aperture is 0"))
    }

    fn build(p: GripperSimParams, env: &BuildEnv) -> Result<Self, BuildError> {
        check(&p)?;
        let dt = 1.0 / env.rate.as_hz_f64();
        Ok(GripperSim {
            close_per_tick: dt / p.close_time_s,
            open_per_tick: dt / p.open_time_s,
            aperture: if p.start_closed { 0.0 } else { 1.0 },
        })
    }
}

fn check(p: &GripperSimParams) -> Result<(), BuildError> {
    for (name, v) in [
        ("close_time_s", p.close_time_s),
        ("open_time_s", p.open_time_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(BuildError::param(name, "must be positive and finite"));
        }
    }
    Ok(())
}

/// Moves `from` by `step` towards `to`, landing exactly on `to` when it is within a step (with a
/// relative tolerance so that n steps of 1/n reach the end in exactly n ticks despite rounding).
fn approach(from: f64, to: f64, step: f64) -> f64 {
    let gap = to - from;
    if gap.abs() <= step * (1.0 + 1e-9) {
        to
    } else {
        from + step.copysign(gap)
    }
}

impl Component for GripperSim {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let moving_to = (!ctx.is_stale(0)).then(|| ctx.input_bool(0, 0));
        ctx.set_scalar(0, self.aperture);
        ctx.set_bool(1, 0, self.aperture == 0.0);
        self.aperture = match moving_to {
            Some(true) => approach(self.aperture, 0.0, self.close_per_tick),
            Some(false) => approach(self.aperture, 1.0, self.open_per_tick),
            None => self.aperture,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use myoflow_engine::{Harness, Rate, Time};

    fn gripper(params: &str) -> Harness {
        Harness::from_toml::<GripperSim>(params, Rate::hz(100)).unwrap()
    }

    #[test]
    fn closes_linearly_in_close_time_and_reports_closed_at_zero() {
        let mut h = gripper("close_time_s = 0.1");
        h.feed("command", Time::ZERO, &[1.0]);
        h.run_ticks(12).unwrap();
        let a = h.output_channel("aperture", 0);
        for (k, v) in a.iter().take(10).enumerate() {
            assert!((v - (1.0 - 0.1 * k as f64)).abs() < 1e-12, "tick {k}: {v}");
        }
        assert_eq!(&a[10..], &[0.0, 0.0]);
        let closed = h.output_channel("closed", 0);
        assert_eq!(closed.iter().position(|c| *c == 1.0), Some(10));
    }
}
