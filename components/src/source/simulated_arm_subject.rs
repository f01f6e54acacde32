//! `source.simulated_arm_subject`: a seated person reaching and grasping, with four surface EMG channels,
//! an upper-arm position tracker and camera markers — the stand-in for the paper's subject.
//!
//! What a seated person does in the paper's experiment (section III.B) and what their muscles and the
//! sensors make of it:
//!
//! - [`protocol`]: the session as a timed list of segments — MVC calibration, the identification
//!   movements (≈10 elbow and 10 wrist flexion–extensions), and the teleoperation trials (rest, reach to a
//!   target along a straight line with a minimum-jerk profile, hold and grasp, return);
//! - [`body`]: planar 3-link rigid-body inverse dynamics: the joint torques a motion needs;
//! - [`muscles`]: torques → muscle drives (with co-contraction and the force–activation curvature),
//!   activation dynamics, the grasp burst of the forearm muscles, and EMG as activation-modulated noise.
//!
//! The motion itself is prescribed (it is the subject's plan, and the ground truth the camera markers
//! would record); the EMG is derived from it, never the other way round.

pub mod body;
mod check;
pub mod muscles;
pub mod protocol;
mod protocol_params;

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Output, Rate,
    StepContext, Time,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::kinematics::planar_arm::ArmGeometry;
use body::BodyParams;
use check::{finite, non_negative, positive};
use muscles::{Activation, EmgParams, MuscleParams};
use protocol::{Protocol, ProtocolParams, Segment, Session};

/// A simulated subject performing a session of [`protocol`] with the right arm of
/// [`crate::shared::kinematics`]'s planar model; EMG from [`muscles`] driven by the torques of
/// [`body`]. Seeded from the component seed and deterministic.
///
/// Ports (all outputs; every one but `tracker` published at every tick):
/// - `emg` (f64 × 4, V): raw EMG of biceps, triceps, flexor and extensor carpi ulnaris, after the
///   ×1000 pre-amplifier (the paper's Bagnoli-16 at 1 kHz).
/// - `tracker` (f64 × 3, m): the upper-arm sensor at `tracker.distance_m` from the acromion, published
///   at `tracker.rate_hz` (30 Hz, the Isotrak II) on the component's last tick at or before each
///   tracker instant, with white Gaussian noise of `tracker.noise_m` per axis (the paper's ±2.4 mm
///   static accuracy read as ±2σ); z is the table-top height `tracker.height_m`.
/// - `joints` (f64 × 3, rad): the true q1, q2, q3 (the camera markers' angles, for identification and
///   scoring).
/// - `hand` (f64 × 2, m): the true hand point (x2, y2) of eq. 7.
/// - `protocol` (f64 × 4): trial number (from 1; 0 outside trials), target (1–5), speed (1 slowest),
///   phase (0 rest, 1 reach, 2 hold and grasp, 3 return, 4 MVC, 5 identification movement) — what the
///   experimenter's log would say.
/// - `markers` (f64 × 3, rad): q1, q2, q3 as the camera markers measure them: the true angles plus
///   white Gaussian noise of `marker_noise_rad` (marker digitisation; what identification fits to).
/// - `reach_line` (f64 × 2): the straight line the current trial's hand moves on, as the direction θ
///   (rad, x axis towards y) from the rest point to the trial's target, and 1 while a trial is on
///   (reach, hold, return), else `[0, 0]` — ground truth like `joints`, for diagnosing the motion law
///   (it lets a graph run the correction with the true line).
///
/// Choices: the motion is prescribed by the protocol and the EMG derived from it; the drive is computed
/// from the torques `muscles.electromechanical_delay_s` ahead; activation starts at its first drive (no
/// start-up transient). Run it at 1 kHz, the paper's EMG rate, and never slower than the tracker.
///
/// Every param is checked when the graph is loaded, refused at its dotted path: `tracker.rate_hz`
/// above 0 and not faster than the component's rate (so at most 1 MHz); noise levels, masses,
/// stiffnesses and the like finite and not negative; amplitudes, lengths and time constants finite
/// and above 0; durations at most a day, and a session at most [`protocol::MAX_SESSION_S`] long with
/// at most [`protocol::MAX_TRIALS`] trials and [`protocol::MAX_MOVEMENTS`] movements per joint (it is
/// precomputed when the component is built); the rest point (and for `teleop` every target) within
/// the arm's reach.
pub struct SimulatedArmSubject {
    ports: SimulatedArmSubjectPorts,
    arm: ArmGeometry,
    body: BodyParams,
    muscles: MuscleParams,
    emg: EmgParams,
    protocol_params: ProtocolParams,
    protocol: Protocol,
    tracker: TrackerParams,
    marker_noise: f64,
    tracker_rate: Rate,
    next_tracker: u64,
    activation: Option<Activation>,
    cursor: usize,
    lead_cursor: usize,
    rng: ChaCha8Rng,
}

/// The handles of the subject's outputs, in declaration order.
#[derive(Clone, Copy, Debug)]
pub struct SimulatedArmSubjectPorts {
    emg: Output,
    tracker: Output,
    joints: Output,
    hand: Output,
    protocol: Output,
    markers: Output,
    reach_line: Output,
}

/// The position tracker.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerParams {
    /// The sensor's distance from the acromion along the upper arm, m (before the elbow).
    pub distance_m: f64,
    /// How often the tracker reports, Hz: above 0 and not faster than the component.
    pub rate_hz: u64,
    /// Noise per axis (σ), m.
    pub noise_m: f64,
    /// The table-top height reported as z, m.
    pub height_m: f64,
}

impl Default for TrackerParams {
    fn default() -> TrackerParams {
        TrackerParams {
            distance_m: 0.22,
            rate_hz: 30,
            noise_m: 0.0012,
            height_m: 0.0,
        }
    }
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimulatedArmSubjectParams {
    /// `teleop` (MVC, then every target at every speed) or `identification` (MVC, then elbow and
    /// wrist flexion–extensions).
    #[serde(default)]
    pub session: Session,
    /// Segment lengths and acromion position (tracker frame), m.
    #[serde(default)]
    pub arm: ArmGeometry,
    /// The upper-arm position tracker.
    #[serde(default)]
    pub tracker: TrackerParams,
    /// Rest point, targets T1–T5, speeds, timings, grasp burst, identification movements.
    #[serde(default)]
    pub protocol: ProtocolParams,
    /// Segment inertia and passive joint stiffness and damping.
    #[serde(default)]
    pub body: BodyParams,
    /// Torque → drive (co-contraction, curvature), electromechanical delay, activation dynamics.
    #[serde(default)]
    pub muscles: MuscleParams,
    /// EMG amplitude at MVC and sensor noise.
    #[serde(default)]
    pub emg: EmgParams,
    /// σ of the camera markers' angle noise, rad.
    #[serde(default = "marker_noise")]
    pub marker_noise_rad: f64,
}

fn marker_noise() -> f64 {
    0.02
}

impl Default for SimulatedArmSubjectParams {
    fn default() -> SimulatedArmSubjectParams {
        SimulatedArmSubjectParams {
            session: Session::default(),
            arm: ArmGeometry::default(),
            tracker: TrackerParams::default(),
            protocol: ProtocolParams::default(),
            body: BodyParams::default(),
            muscles: MuscleParams::default(),
            emg: EmgParams::default(),
            marker_noise_rad: marker_noise(),
        }
    }
}

impl TrackerParams {
    /// The tracker's rate, refused at `tracker.rate_hz` when it is 0 or above [`Rate::MAX_HZ`].
    fn rate(&self) -> Result<Rate, BuildError> {
        Rate::hz(self.rate_hz).map_err(|_| {
            BuildError::param(
                "tracker.rate_hz",
                format!("must be above 0 and at most {} Hz", Rate::MAX_HZ),
            )
        })
    }

    /// Refuses a rate the component cannot publish at (faster than `component`), a distance that is
    /// not finite and above 0, noise that is not finite or negative, a height that is not finite.
    fn check(&self, component: Rate) -> Result<(), BuildError> {
        let rate = self.rate()?;
        if rate.as_hz_f64() > component.as_hz_f64() {
            return Err(BuildError::param(
                "tracker.rate_hz",
                format!(
                    "is {rate}, faster than the component's rate of {component}; lower it or run the \
                     component faster"
                ),
            ));
        }
        positive("tracker.distance_m", self.distance_m)?;
        non_negative("tracker.noise_m", self.noise_m)?;
        finite("tracker.height_m", self.height_m)
    }
}

impl SimulatedArmSubjectParams {
    /// Everything [`SimulatedArmSubject`]'s build and steps rely on, for a component ticking at `rate`.
    fn check(&self, rate: Rate) -> Result<(), BuildError> {
        self.arm.check().map_err(|e| BuildError::param("arm", e))?;
        self.muscles.check()?;
        self.tracker.check(rate)?;
        non_negative("marker_noise_rad", self.marker_noise_rad)?;
        self.emg.check()?;
        self.body.check()?;
        self.protocol.check(self.session, &self.arm)
    }
}

impl SimulatedArmSubject {
    /// When the session's last segment ends, s.
    pub fn session_end_s(&self) -> f64 {
        self.protocol.end_s
    }
}

impl ComponentKind for SimulatedArmSubject {
    type Params = SimulatedArmSubjectParams;
    type Ports = SimulatedArmSubjectPorts;
    const KIND: &'static str = "source.simulated_arm_subject";
    const DOC: &'static str =
        "Simulated seated subject: reaches, grasps, identification movements; raw EMG, tracker, true joints.";

    fn declare(
        p: &SimulatedArmSubjectParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<SimulatedArmSubjectPorts, BuildError> {
        p.check(cx.rate())?;
        let ports = SimulatedArmSubjectPorts {
            emg: cx.output("emg", 4, "raw EMG: biceps, triceps, FCU, ECU, V"),
            tracker: cx.output(
                "tracker",
                3,
                "upper-arm tracker position (x, y, z), m, at the tracker's rate",
            ),
            joints: cx.output("joints", 3, "true shoulder, elbow, wrist angles, rad"),
            hand: cx.output("hand", 2, "true hand point (x2, y2) of eq. 7, m"),
            protocol: cx.output("protocol", 4, "trial, target, speed, phase"),
            markers: cx.output(
                "markers",
                3,
                "camera-measured shoulder, elbow, wrist angles, rad",
            ),
            reach_line: cx.output(
                "reach_line",
                2,
                "θ of the trial's line from rest to target, rad; 1 during a trial",
            ),
        };
        cx.describe(ports.emg, &["biceps", "triceps", "fcu", "ecu"], "V");
        cx.describe(ports.tracker, &["x", "y", "z"], "m");
        cx.describe(ports.joints, &["shoulder", "elbow", "wrist"], "rad");
        cx.describe(ports.hand, &["x2", "y2"], "m");
        cx.describe(ports.protocol, &["trial", "target", "speed", "phase"], "");
        cx.describe(ports.markers, &["shoulder", "elbow", "wrist"], "rad");
        Ok(ports)
    }

    fn build(
        p: &SimulatedArmSubjectParams,
        ports: SimulatedArmSubjectPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        // `declare` checked the rate and every posture the protocol solves for, so these errors are
        // not expected; they are reported, not unwrapped.
        let tracker_rate = p.tracker.rate()?;
        let protocol = Protocol::new(p.session, &p.protocol, &p.arm, env.seed)
            .map_err(|e| BuildError::param("protocol", e))?;
        Ok(SimulatedArmSubject {
            ports,
            arm: p.arm,
            body: p.body,
            muscles: p.muscles,
            emg: p.emg,
            protocol_params: p.protocol.clone(),
            protocol,
            tracker: p.tracker,
            marker_noise: p.marker_noise_rad,
            tracker_rate,
            next_tracker: 0,
            activation: None,
            cursor: 0,
            lead_cursor: 0,
            // A stream of its own, so the protocol's draws and the noise never share numbers.
            rng: ChaCha8Rng::seed_from_u64(env.seed ^ 0x5eed_e3c9_0000_0001),
        })
    }
}

impl SimulatedArmSubject {
    /// The muscles' activations at time `t` after a step of `dt`: the drive the torques
    /// `electromechanical_delay_s` ahead need, plus the efforts that make no torque, through the
    /// activation dynamics.
    fn activation(&mut self, t: f64, dt: f64) -> [f64; 4] {
        let lead = t + self.muscles.electromechanical_delay_s;
        let ahead = *self.protocol.find(lead, &mut self.lead_cursor);
        let torque = self
            .body
            .muscle_torques(&self.arm, &ahead.state(&self.arm, lead));
        let mut drive = self.muscles.drives(torque);
        let effort = ahead.effort(lead, &self.protocol_params);
        for (d, e) in drive.iter_mut().zip(effort) {
            *d = (*d + e).min(1.0);
        }
        let times = self.muscles.activation_time_s;
        let act = self
            .activation
            .get_or_insert_with(|| Activation::new(drive, times));
        act.step(drive, dt);
        act.a
    }

    /// Publishes the tracker's sample if one of its instants falls in this tick (`now` up to the next
    /// tick), else nothing; `q1` is the true shoulder angle.
    fn publish_tracker(&mut self, ctx: &mut StepContext<'_>, now: Time, q1: f64) {
        let tracker = self.ports.tracker;
        let mut tracker_at = self.tracker_rate.tick_time(self.next_tracker);
        if tracker_at < now {
            // Joined a run under way (a restarted host): the next instant at or after now.
            self.next_tracker = self.tracker_rate.ticks_before(now);
            tracker_at = self.tracker_rate.tick_time(self.next_tracker);
        }
        if tracker_at >= now && tracker_at < now + ctx.rate().period() {
            self.next_tracker += 1;
            let p = self.arm.upper_arm_point(q1, self.tracker.distance_m);
            let mut noise = [0.0; 3];
            for v in &mut noise {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *v = self.tracker.noise_m * z;
            }
            ctx.write(
                tracker,
                &[
                    p[0] + noise[0],
                    p[1] + noise[1],
                    self.tracker.height_m + noise[2],
                ],
            );
        } else {
            ctx.skip(tracker);
        }
    }

    /// The `reach_line` output during `seg`: θ from rest to the trial's target and 1, or `[0, 0]`
    /// outside trials.
    fn reach_line(&self, seg: &Segment) -> [f64; 2] {
        let target = self.protocol_params.target(seg.target);
        match target {
            Some(target) if seg.trial > 0 => {
                let (from, to) = (self.protocol_params.rest_m, target.position_m);
                [(to[1] - from[1]).atan2(to[0] - from[0]), 1.0]
            }
            _ => [0.0, 0.0],
        }
    }
}

impl Component for SimulatedArmSubject {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let ports = self.ports;
        let now = ctx.now();
        let t = now.as_secs_f64();
        let dt = ctx.dt();
        let seg = *self.protocol.find(t, &mut self.cursor);
        let state = seg.state(&self.arm, t);
        let a = self.activation(t, dt);

        // Random draws, in this order every tick: EMG (n, w per channel), the tracker's noise when it
        // reports, the markers' noise.
        let out = ctx.output(ports.emg);
        for i in 0..4 {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            let w: f64 = StandardNormal.sample(&mut self.rng);
            out[i] = self.emg.mvc_rms_v[i] * a[i] * n + self.emg.noise_rms_v * w;
        }
        self.publish_tracker(ctx, now, state.q[0]);
        ctx.write(ports.joints, &state.q);
        ctx.write(ports.hand, &self.arm.wrist(state.q[0], state.q[1]));
        let markers = ctx.output(ports.markers);
        for (m, q) in markers.iter_mut().zip(state.q) {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            *m = q + self.marker_noise * z;
        }
        ctx.write(
            ports.protocol,
            &[
                seg.trial as f64,
                seg.target as f64,
                seg.speed as f64,
                seg.phase as u8 as f64,
            ],
        );
        ctx.write(ports.reach_line, &self.reach_line(&seg));
        Ok(())
    }
}

#[cfg(test)]
mod tests;
