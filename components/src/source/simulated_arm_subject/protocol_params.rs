//! The params of a simulated subject's session ([`ProtocolParams`]: which session, the targets, the
//! speeds, the grasp, the identification movements) and the checks that refuse, when the graph is
//! loaded, a layout the session cannot be built from (see [`super::protocol`]).

use myoflow_engine::BuildError;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::check::{each, finite, fraction, seconds};
use super::protocol::{MAX_MOVEMENTS, MAX_SESSION_S, MAX_TRIALS};
use crate::shared::kinematics::planar_arm::ArmGeometry;
use crate::shared::kinematics::P2;

/// One target on the table: where the hand point goes and the wrist angle it arrives with.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Target {
    pub position_m: P2,
    pub wrist_rad: f64,
}

/// The grasp burst of both forearm muscles during the hold at a target (drive fractions of MVC).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct GraspParams {
    /// From arrival to the start of the burst, s.
    pub delay_s: f64,
    /// Ramp time of every rise and fall, s.
    pub rise_s: f64,
    /// The closing burst's level and length.
    pub peak: f64,
    pub peak_s: f64,
    /// The level that keeps the object held.
    pub hold: f64,
    /// The hand opens this long before the hold ends, s.
    pub release_before_end_s: f64,
}

impl Default for GraspParams {
    fn default() -> GraspParams {
        GraspParams {
            delay_s: 0.2,
            rise_s: 0.06,
            peak: 0.55,
            peak_s: 0.35,
            hold: 0.32,
            release_before_end_s: 0.25,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct IdentificationParams {
    /// Elbow flexion–extensions, at most [`MAX_MOVEMENTS`].
    pub elbow_movements: usize,
    /// Wrist flexion–extensions, at most [`MAX_MOVEMENTS`].
    pub wrist_movements: usize,
    /// The range the elbow moves to from rest, rad. The default spans the reaches' own elbow range
    /// (rest −2.33 rad; at the targets −0.92 (T4) to −1.69 rad (T5)) with a margin, as the paper
    /// identifies its model from catching movements. The earlier default, −1.8 to −0.6, never flexed
    /// past the rest posture: on `graphs/emg_teleop.toml` (seeds 1–3) the ARMAX hand error was then
    /// 24.9–25.4 mm RMS against 20.9–23.8 mm now.
    pub elbow_range_rad: [f64; 2],
    /// The range the wrist moves to from rest, rad.
    pub wrist_range_rad: [f64; 2],
    /// Range of each one-way movement's duration, s (both ends above 0).
    pub duration_range_s: [f64; 2],
    /// Range of the pauses between movements, s (both ends at least 0).
    pub pause_range_s: [f64; 2],
}

impl Default for IdentificationParams {
    fn default() -> IdentificationParams {
        IdentificationParams {
            elbow_movements: 10,
            wrist_movements: 10,
            elbow_range_rad: [-2.45, -0.7],
            wrist_range_rad: [-0.7, 0.5],
            duration_range_s: [0.6, 1.8],
            pause_range_s: [0.2, 0.8],
        }
    }
}

/// The session's layout (defaults: targets T1–T5 in front of a subject with the default arm).
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProtocolParams {
    /// The hand point at rest, m (tracker frame).
    #[serde(default = "rest")]
    pub rest_m: P2,
    #[serde(default)]
    pub rest_wrist_rad: f64,
    /// T1, T2, … in order.
    #[serde(default = "targets")]
    pub targets: Vec<Target>,
    /// Targets reached after all the trials to `targets`, each at every speed (slowest first), labelled
    /// after them (n + 1, n + 2, …); none by default. For a reach to a target a graph does not know —
    /// `graphs/emg_teleop_beyond.toml` adds one its target prior has not been given — without changing
    /// the listed targets' trials, which keep their times (and so, from the same seed, every sample).
    #[serde(default)]
    pub extra_targets: Vec<Target>,
    /// One reach (and return) duration per speed, slowest first, s.
    #[serde(default = "durations")]
    pub reach_durations_s: Vec<f64>,
    #[serde(default = "one")]
    pub rest_s: f64,
    #[serde(default = "hold")]
    pub hold_s: f64,
    #[serde(default = "two")]
    pub settle_s: f64,
    /// Whether the session starts with the MVC calibration block.
    #[serde(default = "yes")]
    pub mvc_block: bool,
    #[serde(default = "two")]
    pub mvc_contraction_s: f64,
    #[serde(default = "one")]
    pub mvc_rest_s: f64,
    /// The antagonist's drive during another muscle's MVC.
    #[serde(default = "antagonist")]
    pub mvc_antagonist: f64,
    #[serde(default)]
    pub grasp: GraspParams,
    #[serde(default)]
    pub identification: IdentificationParams,
}

fn rest() -> P2 {
    [0.32, 0.24]
}
fn targets() -> Vec<Target> {
    let t = |x, y, w| Target {
        position_m: [x, y],
        wrist_rad: w,
    };
    vec![
        t(0.56, 0.24, -0.20),
        t(0.50, 0.06, -0.35),
        t(0.43, 0.40, 0.10),
        t(0.60, 0.16, -0.10),
        t(0.40, -0.02, -0.45),
    ]
}
fn durations() -> Vec<f64> {
    vec![1.6, 1.1, 0.75]
}
fn yes() -> bool {
    true
}
fn one() -> f64 {
    1.0
}
fn two() -> f64 {
    2.0
}
fn hold() -> f64 {
    1.6
}
fn antagonist() -> f64 {
    0.1
}

impl Default for ProtocolParams {
    fn default() -> ProtocolParams {
        ProtocolParams {
            rest_m: rest(),
            rest_wrist_rad: 0.0,
            targets: targets(),
            extra_targets: Vec::new(),
            reach_durations_s: durations(),
            rest_s: one(),
            hold_s: hold(),
            settle_s: two(),
            mvc_block: true,
            mvc_contraction_s: two(),
            mvc_rest_s: one(),
            mvc_antagonist: antagonist(),
            grasp: GraspParams::default(),
            identification: IdentificationParams::default(),
        }
    }
}

impl ProtocolParams {
    /// The target labelled `label` (from 1: `targets`, then `extra_targets`).
    pub fn target(&self, label: u32) -> Option<&Target> {
        let k = (label as usize).checked_sub(1)?;
        self.targets
            .get(k)
            .or_else(|| self.extra_targets.get(k - self.targets.len()))
    }

    /// Refuses, at its dotted path under `protocol`, a param [`Protocol::new`] cannot build a
    /// `session` from for `arm`, or that makes the session too long to precompute.
    pub fn check(&self, session: Session, arm: &ArmGeometry) -> Result<(), BuildError> {
        for (name, v) in [
            ("rest_s", self.rest_s),
            ("hold_s", self.hold_s),
            ("settle_s", self.settle_s),
            ("mvc_contraction_s", self.mvc_contraction_s),
            ("mvc_rest_s", self.mvc_rest_s),
        ] {
            seconds(&format!("protocol.{name}"), v, false)?;
        }
        each(
            "protocol.reach_durations_s",
            &self.reach_durations_s,
            |at, v| seconds(at, v, false),
        )?;
        finite("protocol.rest_wrist_rad", self.rest_wrist_rad)?;
        fraction("protocol.mvc_antagonist", self.mvc_antagonist)?;
        reachable("protocol.rest_m", arm, self.rest_m)?;
        self.grasp.check()?;
        self.identification.check()?;
        if session == Session::Teleop {
            // Only a session that reaches the targets needs them.
            self.check_trials(arm)?;
        }
        let longest = self.longest_session_s(session);
        if longest.is_nan() || longest > MAX_SESSION_S {
            return Err(BuildError::param(
                "protocol",
                format!(
                    "makes a session of up to {longest:.0} s, longer than the {MAX_SESSION_S} s \
                     (one day) a subject is simulated for"
                ),
            ));
        }
        Ok(())
    }

    /// Refuses more than [`MAX_TRIALS`] trials, and a target out of `arm`'s reach or with a wrist
    /// angle that is not finite.
    fn check_trials(&self, arm: &ArmGeometry) -> Result<(), BuildError> {
        let trials = (self.targets.len() + self.extra_targets.len())
            .saturating_mul(self.reach_durations_s.len());
        if trials > MAX_TRIALS {
            return Err(BuildError::param(
                "protocol.targets",
                format!(
                    "and `reach_durations_s` make {trials} trials (one per target and speed), \
                     more than the {MAX_TRIALS} a session may hold"
                ),
            ));
        }
        for (list, targets) in [
            ("targets", &self.targets),
            ("extra_targets", &self.extra_targets),
        ] {
            for (k, target) in targets.iter().enumerate() {
                reachable(
                    &format!("protocol.{list}[{k}].position_m"),
                    arm,
                    target.position_m,
                )?;
                finite(&format!("protocol.{list}[{k}].wrist_rad"), target.wrist_rad)?;
            }
        }
        Ok(())
    }

    /// The longest `session` these params can make, s (identification movements at the top of their
    /// ranges).
    pub(super) fn longest_session_s(&self, session: Session) -> f64 {
        let mvc = if self.mvc_block {
            4.0 * (self.mvc_rest_s + self.mvc_contraction_s)
        } else {
            0.0
        };
        let body = match session {
            Session::Teleop => self
                .reach_durations_s
                .iter()
                .map(|d| {
                    (self.targets.len() + self.extra_targets.len()) as f64
                        * (self.rest_s + 2.0 * d + self.hold_s)
                })
                .sum::<f64>(),
            Session::Identification => {
                let id = &self.identification;
                let top = |r: [f64; 2]| r[0].max(r[1]);
                let movements = (id.elbow_movements + id.wrist_movements) as f64;
                movements * 2.0 * (top(id.duration_range_s) + top(id.pause_range_s))
            }
        };
        mvc + self.settle_s + body + self.rest_s
    }
}

impl GraspParams {
    /// Refuses times that are negative or longer than a day, and levels outside 0 to 1.
    fn check(&self) -> Result<(), BuildError> {
        for (name, v) in [
            ("delay_s", self.delay_s),
            ("rise_s", self.rise_s),
            ("peak_s", self.peak_s),
            ("release_before_end_s", self.release_before_end_s),
        ] {
            seconds(&format!("protocol.grasp.{name}"), v, true)?;
        }
        fraction("protocol.grasp.peak", self.peak)?;
        fraction("protocol.grasp.hold", self.hold)
    }
}

impl IdentificationParams {
    /// Refuses more than [`MAX_MOVEMENTS`] movements of a joint, an angle range whose ends or width
    /// are not finite, durations that are not above 0 and pauses that are negative (or either longer
    /// than a day).
    fn check(&self) -> Result<(), BuildError> {
        for (name, n) in [
            ("elbow_movements", self.elbow_movements),
            ("wrist_movements", self.wrist_movements),
        ] {
            if n > MAX_MOVEMENTS {
                return Err(BuildError::param(
                    &format!("protocol.identification.{name}"),
                    format!("must be at most {MAX_MOVEMENTS}"),
                ));
            }
        }
        for (name, r) in [
            ("elbow_range_rad", self.elbow_range_rad),
            ("wrist_range_rad", self.wrist_range_rad),
        ] {
            // The uniform draw between the two ends panics on an infinite width, NaN fails too.
            if !(r[1] - r[0]).is_finite() {
                return Err(BuildError::param(
                    &format!("protocol.identification.{name}"),
                    "must be two finite angles whose difference is finite",
                ));
            }
        }
        each(
            "protocol.identification.duration_range_s",
            &self.duration_range_s,
            |at, v| seconds(at, v, false),
        )?;
        each(
            "protocol.identification.pause_range_s",
            &self.pause_range_s,
            |at, v| seconds(at, v, true),
        )
    }
}

/// Refuses a hand point `p` the arm cannot reach.
fn reachable(path: &str, arm: &ArmGeometry, p: P2) -> Result<(), BuildError> {
    match arm.inverse(p) {
        Ok(_) => Ok(()),
        Err(e) => Err(BuildError::param(
            path,
            format!("must be within the arm's reach; {e}"),
        )),
    }
}

/// Which session to perform.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Session {
    #[default]
    Teleop,
    Identification,
}
