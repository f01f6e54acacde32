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

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::body::JointState;
pub use super::protocol_params::{
    GraspParams, IdentificationParams, ProtocolParams, Session, Target,
};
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
