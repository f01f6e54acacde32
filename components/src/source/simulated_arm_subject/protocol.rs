//! The session a simulated subject performs, as a timed list of segments.
//!
//! Every session starts (unless `mvc_block = false`, for a session whose MVC values are already known)
//! with the MVC calibration: each muscle in channel order contracts maximally for
//! `mvc_contraction_s` after `mvc_rest_s` of rest, the arm still at the rest posture (the contractions are
//! isometric), then `settle_s` of rest. Then:
//! - `teleop`: for every reach duration (speed) in order, for every target in order, one trial: rest at
//!   the rest point for `rest_s`; reach (the hand point of eq. 7 moves on the straight line to the target
//!   with a minimum-jerk profile, the wrist turns to the target's angle on the same profile); hold at the
//!   target for `hold_s` while grasping (the burst of [`GraspParams`]); return to rest the same way.
//! - `identification`: `elbow_movements` elbow flexion–extensions (shoulder and wrist still), then
//!   `wrist_movements` wrist flexion–extensions (shoulder and elbow still), each from the rest posture to
//!   a seeded random angle and back, with seeded random durations and pauses.
//!
//! [`ProtocolParams::check`] refuses, when the graph is loaded, a layout the session cannot be built
//! from (a duration that is not positive, a posture out of reach, a range that is not finite) or that
//! would be too long to precompute: at most [`MAX_TRIALS`] trials, [`MAX_MOVEMENTS`] movements of
//! each joint, and [`MAX_SESSION_S`] (a day) of session. [`Protocol::new`] then only draws the
//! identification movements from the seed.

use myoflow_engine::BuildError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::body::JointState;
use super::check::{each, finite, fraction, seconds};
use crate::shared::kinematics::min_jerk;
use crate::shared::kinematics::planar_arm::{ArmGeometry, Unreachable};
use crate::shared::kinematics::P2;

/// The longest session, s (one day; the paper's sessions last minutes). Every duration is bounded by
/// it too.
pub const MAX_SESSION_S: f64 = 86_400.0;
/// The most teleoperation trials (targets × speeds) a session holds; the paper's has 15.
pub const MAX_TRIALS: usize = 10_000;
/// The most identification movements of one joint; the paper's has about 10.
pub const MAX_MOVEMENTS: usize = 10_000;

/// What the subject is doing; published as the 4th channel of the `protocol` output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Rest = 0,
    Reach = 1,
    Hold = 2,
    Return = 3,
    Mvc = 4,
    Identification = 5,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    Still([f64; 3]),
    /// The hand point on a straight line, the wrist angle from `wrist[0]` to `wrist[1]`.
    Line {
        from: P2,
        to: P2,
        wrist: [f64; 2],
    },
    Joints {
        from: [f64; 3],
        to: [f64; 3],
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Effort {
    None,
    Mvc(usize),
    Grasp,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub start_s: f64,
    pub duration_s: f64,
    pub motion: Motion,
    pub effort: Effort,
    pub phase: Phase,
    /// Trial number from 1 (0 outside teleoperation trials), target from 1, speed from 1.
    pub trial: u32,
    pub target: u32,
    pub speed: u32,
}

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
    fn longest_session_s(&self, session: Session) -> f64 {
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

/// The segments of one session, back to back from t = 0.
#[derive(Clone, Debug)]
pub struct Protocol {
    pub segments: Vec<Segment>,
    pub end_s: f64,
    /// The rest posture (q1, q2, q3).
    pub rest: [f64; 3],
}

struct Builder {
    segments: Vec<Segment>,
    t: f64,
}

impl Builder {
    fn push(
        &mut self,
        duration_s: f64,
        motion: Motion,
        effort: Effort,
        phase: Phase,
        label: [u32; 3],
    ) {
        self.segments.push(Segment {
            start_s: self.t,
            duration_s,
            motion,
            effort,
            phase,
            trial: label[0],
            target: label[1],
            speed: label[2],
        });
        self.t += duration_s;
    }
}

impl Builder {
    /// The teleoperation trials: every target at every speed, each rest, reach, hold, return; then
    /// the extra targets the same way.
    fn trials(
        &mut self,
        p: &ProtocolParams,
        arm: &ArmGeometry,
        still: Motion,
    ) -> Result<(), Unreachable> {
        let mut trial = 0;
        let lists = [(0, &p.targets), (p.targets.len(), &p.extra_targets)];
        for (first, targets) in lists {
            self.trials_to(p, arm, still, targets, first, &mut trial)?;
        }
        Ok(())
    }

    /// Every target of `targets` (labelled from `first` + 1) at every speed, trials numbered on from
    /// `trial`.
    fn trials_to(
        &mut self,
        p: &ProtocolParams,
        arm: &ArmGeometry,
        still: Motion,
        targets: &[Target],
        first: usize,
        trial: &mut u32,
    ) -> Result<(), Unreachable> {
        for (s, &dur) in p.reach_durations_s.iter().enumerate() {
            for (k, target) in targets.iter().enumerate() {
                let [t1, t2] = arm.inverse(target.position_m)?;
                *trial += 1;
                let label = [*trial, (first + k) as u32 + 1, s as u32 + 1];
                let to = Motion::Line {
                    from: p.rest_m,
                    to: target.position_m,
                    wrist: [p.rest_wrist_rad, target.wrist_rad],
                };
                let back = Motion::Line {
                    from: target.position_m,
                    to: p.rest_m,
                    wrist: [target.wrist_rad, p.rest_wrist_rad],
                };
                let at_target = Motion::Still([t1, t2, target.wrist_rad]);
                self.push(p.rest_s, still, Effort::None, Phase::Rest, label);
                self.push(dur, to, Effort::None, Phase::Reach, label);
                self.push(p.hold_s, at_target, Effort::Grasp, Phase::Hold, label);
                self.push(dur, back, Effort::None, Phase::Return, label);
            }
        }
        Ok(())
    }

    /// The identification movements from `rest`, elbow first, their angles, durations and pauses
    /// drawn from `seed` in that order.
    fn identification(&mut self, id: &IdentificationParams, rest: [f64; 3], seed: u64) {
        let still = Motion::Still(rest);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut draw = |r: [f64; 2]| {
            if r[1] > r[0] {
                rng.random_range(r[0]..r[1])
            } else {
                r[0]
            }
        };
        for joint in [1usize, 2] {
            let (n, range) = if joint == 1 {
                (id.elbow_movements, id.elbow_range_rad)
            } else {
                (id.wrist_movements, id.wrist_range_rad)
            };
            for _ in 0..n {
                let mut far = rest;
                far[joint] = draw(range);
                let (out, back) = (draw(id.duration_range_s), draw(id.duration_range_s));
                let (p1, p2) = (draw(id.pause_range_s), draw(id.pause_range_s));
                let go = Motion::Joints {
                    from: rest,
                    to: far,
                };
                let ret = Motion::Joints {
                    from: far,
                    to: rest,
                };
                self.push(out, go, Effort::None, Phase::Identification, [0; 3]);
                self.push(
                    p1,
                    Motion::Still(far),
                    Effort::None,
                    Phase::Identification,
                    [0; 3],
                );
                self.push(back, ret, Effort::None, Phase::Identification, [0; 3]);
                self.push(p2, still, Effort::None, Phase::Rest, [0; 3]);
            }
        }
    }
}

impl Protocol {
    /// The session of `p` (as [`ProtocolParams::check`] accepted it) for `arm`, the identification
    /// movements drawn from `seed`. Fails only on a posture out of reach, which the check refuses.
    pub fn new(
        session: Session,
        p: &ProtocolParams,
        arm: &ArmGeometry,
        seed: u64,
    ) -> Result<Protocol, Unreachable> {
        let [q1, q2] = arm.inverse(p.rest_m)?;
        let rest = [q1, q2, p.rest_wrist_rad];
        let still = Motion::Still(rest);
        let mut b = Builder {
            segments: Vec::new(),
            t: 0.0,
        };
        for m in (0..4).filter(|_| p.mvc_block) {
            b.push(p.mvc_rest_s, still, Effort::None, Phase::Rest, [0; 3]);
            b.push(
                p.mvc_contraction_s,
                still,
                Effort::Mvc(m),
                Phase::Mvc,
                [0; 3],
            );
        }
        b.push(p.settle_s, still, Effort::None, Phase::Rest, [0; 3]);
        match session {
            Session::Teleop => b.trials(p, arm, still)?,
            Session::Identification => b.identification(&p.identification, rest, seed),
        }
        b.push(p.rest_s, still, Effort::None, Phase::Rest, [0; 3]);
        Ok(Protocol {
            end_s: b.t,
            segments: b.segments,
            rest,
        })
    }

    /// The segment under way at `t` (the last one after the end); `cursor` remembers where the previous
    /// look-up ended so that a forward-moving `t` costs O(1).
    pub fn find(&self, t: f64, cursor: &mut usize) -> &Segment {
        let n = self.segments.len();
        let mut k = (*cursor).min(n - 1);
        while k > 0 && t < self.segments[k].start_s {
            k -= 1;
        }
        while k + 1 < n && t >= self.segments[k + 1].start_s {
            k += 1;
        }
        *cursor = k;
        &self.segments[k]
    }
}

impl Segment {
    /// Joint angles, rates and accelerations at absolute time `t`.
    pub fn state(&self, arm: &ArmGeometry, t: f64) -> JointState {
        let (s, sd, sdd) = min_jerk::profile(t - self.start_s, self.duration_s);
        match self.motion {
            Motion::Still(q) => JointState {
                q,
                ..JointState::default()
            },
            Motion::Joints { from, to } => {
                let mut st = JointState::default();
                for k in 0..3 {
                    let d = to[k] - from[k];
                    st.q[k] = from[k] + d * s;
                    st.qd[k] = d * sd;
                    st.qdd[k] = d * sdd;
                }
                st
            }
            Motion::Line { from, to, wrist } => {
                let d = [to[0] - from[0], to[1] - from[1]];
                let p = [from[0] + d[0] * s, from[1] + d[1] * s];
                // The segment was checked reachable at both ends and the reach set is convex enough
                // between rest and target; fall back to the start posture if not.
                let [q1, q2] = arm
                    .inverse(p)
                    .or_else(|_| arm.inverse(from))
                    .unwrap_or([0.0, 0.0]);
                let j = arm.wrist_jacobian(q1, q2);
                let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
                let solve = |v: [f64; 2]| {
                    [
                        (j[1][1] * v[0] - j[0][1] * v[1]) / det,
                        (-j[1][0] * v[0] + j[0][0] * v[1]) / det,
                    ]
                };
                let qd = solve([d[0] * sd, d[1] * sd]);
                let (l1, l2) = (arm.upper_arm_m, arm.forearm_m);
                let (w1, w12) = (qd[0], qd[0] + qd[1]);
                let q12 = q1 + q2;
                // p̈ = J q̈ + h with h the velocity-product terms of eq. 7 differentiated twice.
                let h = [
                    l1 * q1.sin() * w1 * w1 + l2 * q12.sin() * w12 * w12,
                    -l1 * q1.cos() * w1 * w1 - l2 * q12.cos() * w12 * w12,
                ];
                let qdd = solve([d[0] * sdd - h[0], d[1] * sdd - h[1]]);
                let dw = wrist[1] - wrist[0];
                JointState {
                    q: [q1, q2, wrist[0] + dw * s],
                    qd: [qd[0], qd[1], dw * sd],
                    qdd: [qdd[0], qdd[1], dw * sdd],
                }
            }
        }
    }

    /// Drives (per muscle) of the efforts that make no torque at absolute time `t`.
    pub fn effort(&self, t: f64, p: &ProtocolParams) -> [f64; 4] {
        let tau = t - self.start_s;
        let mut e = [0.0; 4];
        match self.effort {
            Effort::None => {}
            Effort::Mvc(m) => {
                let ramp = (self.duration_s / 4.0).min(0.3);
                let level = trapezoid(tau, ramp, self.duration_s - ramp, ramp);
                e[m] = level;
                e[m ^ 1] = p.mvc_antagonist * level;
            }
            Effort::Grasp => {
                let g = &p.grasp;
                let on = g.delay_s;
                let peak_end = on + g.rise_s + g.peak_s;
                let off = self.duration_s - g.release_before_end_s;
                let level = if tau < on || tau >= off + g.rise_s {
                    0.0
                } else if tau < on + g.rise_s {
                    g.peak * (tau - on) / g.rise_s
                } else if tau < peak_end {
                    g.peak
                } else if tau < peak_end + g.rise_s {
                    g.peak + (g.hold - g.peak) * (tau - peak_end) / g.rise_s
                } else if tau < off {
                    g.hold
                } else {
                    g.hold * (1.0 - (tau - off) / g.rise_s)
                };
                e[2] = level;
                e[3] = level;
            }
        }
        e
    }
}

/// 0 → 1 over [0, rise], 1 until `fall_at`, 1 → 0 over `fall`.
fn trapezoid(t: f64, rise: f64, fall_at: f64, fall: f64) -> f64 {
    if t < 0.0 {
        0.0
    } else if t < rise {
        t / rise
    } else if t < fall_at {
        1.0
    } else {
        (1.0 - (t - fall_at) / fall).max(0.0)
    }
}

#[cfg(test)]
#[path = "protocol_tests.rs"]
mod tests;
