//! `corrector.motion_law`: the bio-inspired motion law of section II.D correcting the ARMAX elbow estimate.

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input, Output,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::kinematics::planar_arm::ArmGeometry;
use crate::shared::kinematics::straight_line::{f1, Line};
use crate::shared::kinematics::P2;
use line_estimate::LineEstimate;

/// Corrects the ARMAX elbow angle q̂2 with the straight-line law of human reaching, in Cartesian space
/// (eqs. 18–20): p̂ = (x̂2, ŷ2) from q1 and q̂2 (eq. 18); the law's point p′ = (x̂′2, ŷ′2) on the reach's
/// line y = a·x + b through the known start (x2(0), y2(0)) (eqs. 8, 11); ê = k (p′ − p̂) (eq. 19); and
/// q2 = q̂2 + ∂f1/∂x2 ê_x + ∂f1/∂y2 ê_y (eq. 20), f1(x2, y2, q1) being the elbow angle that points the
/// forearm at (x2, y2) ([`ArmGeometry::elbow_towards`], gradient (−dy, dx)/|d|²).
///
/// **Eqs. 8–17.** With θ the line's direction (a = tan θ, carried as θ so that reaches along y work):
/// f1(q1, a) = θ − q1 ± acos(K′/L2) with K′ = −L1 cos(q1 − θ) + (y2(0) − y_ac) cos θ − (x2(0) − x_ac) sin θ
/// (eqs. 9–10 times cos θ); f2 = (∂f1/∂q1) q̇1 with ∂f1/∂q1 = −1 ∓ L1 sin(q1 − θ)/(L2 √(1 − (K′/L2)²));
/// f3 = ẏ2/ẋ2 of eq. 7 differentiated; f4 = f3 with f1, f2 substituted (all in
/// [`crate::shared::kinematics::straight_line`], tested). f4(q1, q̇1, a) ≡ a for every a: a hand kept on any line
/// through the start by f1 moves along that line, so eq. 17 holds for every line and the shoulder angle
/// and rate alone cannot choose one (the tests of `straight_line` show it). The extra measurement that
/// picks the line has to be the elbow's, i.e. the ARMAX estimate itself.
///
/// **How the line is estimated (the choice this component makes).** The line is the total-least-squares
/// direction through the start of the hand points seen since the hand left rest (the private
/// `line_estimate` beside this file), each weighted by its squared distance from the start. The
/// points are FK(q1(t − `armax_lag_s`), q̂2(t) − β): the ARMAX elbow lags the movement (its inputs are 6 Hz
/// envelopes), so it is paired with the tracker's shoulder angle of the same moment of the movement;
/// with `remove_rest_offset`, β is the ARMAX estimate's offset from the rest posture at the last tick of
/// rest (a free-running model drifts between reaches, and the hand is known to leave from the start
/// point), else 0; the line is
/// trusted once these points have been `min_line_m` from the start. The point of the line used as the
/// law's estimate is where the forearm's circle about the elbow at the *current* q1 crosses it (eq. 12:
/// q2 = f1(q1, a)), taking of the two crossings the one nearer the ARMAX estimate (tracking the
/// previous corrected angle instead follows a wrong crossing once it has been taken: 28.1 mm against
/// 26.1 mm mean RMS on the shipped graph with the first elbow model) — the shoulder angle, which the
/// tracker measures well, then fixes the position along the line.
///
/// The gain grows with the stretch the line was fitted on (`full_gain_after_m`, see the params): on
/// the shipped graph (seed 1) a constant k = 0.5 lowers the mean RMS error by 4 %, the growing one lowers
/// it by 12 %.
///
/// Eq. 20 linearises f1 about p̂, so one tick's correction is bounded by `max_correction_rad`; with
/// the corrected elbow fed back into the ARMAX model, larger errors are removed over several ticks.
///
/// **Limits on the params** (checked when the graph loads, each reported at its own key): every
/// threshold is finite and not negative, `max_correction_rad` positive; `armax_lag_s` is at most
/// [`MAX_ARMAX_LAG_S`], since the component keeps q1 of the last `armax_lag_s` · rate + 1 ticks;
/// `still_s` at most [`MAX_STILL_S`].
///
/// **At rest and at the target** (q̇1 ≈ 0). The movement states come from the tracker: *still* is
/// |q̇1| < `still_rate_rad_s` for `still_s`, and lasts until |q̇1| reaches `moving_rate_rad_s` (the
/// tracker's rate is noisy: at rest on the shipped graph its RMS is 0.09 rad/s, so with one threshold
/// of 0.15 rad/s the state was rest only 36 % of the rest phases). Still with q1 within
/// `rest_tolerance_rad` of the rest posture's (the start point's inverse kinematics) is *rest*: the
/// law's point is the start point itself (every line through it passes there), and the line is
/// forgotten so that the next reach estimates its own. Still elsewhere (holding at a target) keeps the line and keeps refining it. Between leaving rest
/// and trusting the line the ARMAX estimate passes uncorrected. The return to rest runs on the same line.
///
/// **A known line.** When the optional input `known_line` is connected and its flag is 1, its θ is
/// the line (through the start) instead of the estimate, at the full gain k (or `known_line_gain`,
/// when given) from the first tick it is known. That separates the two halves of the method: how well eqs. 18–20 correct the elbow
/// once the line is right, and how well the line is found. `graphs/emg_teleop.toml` feeds it the
/// simulated subject's true line in a second corrector, whose column in the table is the ceiling of
/// the method on that subject.
///
/// Ports: inputs `shoulder` (q1, rad), `shoulder_rate` (q̇1, rad/s), `elbow` (q̂2 from the ARMAX
/// model, rad), `known_line` (optional, f64 × 2: θ rad, 1 when known); outputs `elbow` (corrected
/// q2, rad), `law_hand` (p′, m, published while the law has a point), `line` (θ rad, 1 when trusted else 0), `state` (0 rest, 1 moving, 2 still away from rest).
/// Feed `elbow` back into the ARMAX model's autoregression (`feedback = true`) for the paper's
/// corrected loop.
pub struct MotionLawCorrector {
    ports: MotionLawPorts,
    arm: ArmGeometry,
    start: P2,
    gain: f64,
    rest_q1: f64,
    still_rate: f64,
    moving_rate: f64,
    rest_tolerance: f64,
    still_ticks: u64,
    min_line_m: f64,
    max_correction: f64,
    full_gain_after: f64,
    known_line_gain: f64,
    remove_rest_offset: bool,
    history: Vec<f64>,
    head: usize,
    filled: usize,
    estimate: LineEstimate,
    still_count: u64,
    state: MovementState,
    /// The ARMAX estimate's offset from the rest posture when the hand last left rest.
    offset: f64,
}

/// The handles of the ports, in the order of the type's doc. The input and the output named
/// `elbow` are `elbow_in` and `elbow_out`.
#[derive(Clone, Copy, Debug)]
pub struct MotionLawPorts {
    shoulder: Input,
    shoulder_rate: Input,
    elbow_in: Input,
    known_line: Input,
    elbow_out: Output,
    law_hand: Output,
    line: Output,
    state: Output,
}

/// The longest `armax_lag_s`, s. The component holds q1 of the last lag · rate + 1 ticks: 10 001
/// values (80 kB) at 1 kHz, at most 10⁷ (80 MB) at the engine's highest rate.
pub const MAX_ARMAX_LAG_S: f64 = 10.0;

/// The longest `still_s`, s: one day.
pub const MAX_STILL_S: f64 = 86_400.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MovementState {
    Rest = 0,
    Moving = 1,
    Still = 2,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MotionLawParams {
    /// L1, L2 and the acromion, as measured before the session.
    #[serde(default)]
    pub arm: ArmGeometry,
    /// (x2(0), y2(0)): the rest point every reach starts from, m.
    pub start_m: P2,
    /// k of eq. 19, in (0, 1).
    #[serde(default = "gain")]
    pub gain: f64,
    /// How far the ARMAX estimate lags the movement, s (0 to [`MAX_ARMAX_LAG_S`]).
    #[serde(default = "lag")]
    pub armax_lag_s: f64,
    /// |q̇1| below this is "not moving", rad/s.
    #[serde(default = "still_rate")]
    pub still_rate_rad_s: f64,
    /// How long "not moving" must last to be still, s (0 to [`MAX_STILL_S`]).
    #[serde(default = "still")]
    pub still_s: f64,
    /// Once still, |q̇1| must reach this to be moving again, rad/s (at least `still_rate_rad_s`): the
    /// hysteresis that keeps the tracker's rate noise from flickering the state at rest.
    #[serde(default = "moving_rate")]
    pub moving_rate_rad_s: f64,
    /// How close q1 must be to the rest posture's for "still" to be rest, rad.
    #[serde(default = "rest_tolerance")]
    pub rest_tolerance_rad: f64,
    /// How far from the start the points must have been before the line is trusted, m.
    #[serde(default = "min_line")]
    pub min_line_m: f64,
    /// Subtract from the ARMAX estimate, for the line's points, its offset from the rest posture at the
    /// last tick of rest (β below).
    #[serde(default)]
    pub remove_rest_offset: bool,
    /// While moving, k is scaled by min(1, d/`full_gain_after_m`)², d the farthest the line's points have
    /// been from the start: a line fitted to a short stretch is a poor guess (0 disables the scaling).
    #[serde(default = "full_gain_after")]
    pub full_gain_after_m: f64,
    /// The largest correction q̃2 applied in one tick, rad (a bound on eq. 20's linearisation),
    /// positive.
    #[serde(default = "max_correction")]
    pub max_correction_rad: f64,
    /// k of eq. 19 while the line comes from `known_line`, in (0, 1); `gain` when not given. With
    /// the ARMAX model running free, one tick's correction leaves (1 − k) of the distance to the line.
    #[serde(default)]
    pub known_line_gain: Option<f64>,
}

fn gain() -> f64 {
    0.5
}
fn lag() -> f64 {
    0.0
}
fn still_rate() -> f64 {
    0.1
}
fn moving_rate() -> f64 {
    0.3
}
fn still() -> f64 {
    0.15
}
fn rest_tolerance() -> f64 {
    0.05
}
fn min_line() -> f64 {
    0.03
}
fn full_gain_after() -> f64 {
    0.2
}
fn max_correction() -> f64 {
    0.01
}

impl ComponentKind for MotionLawCorrector {
    type Params = MotionLawParams;
    type Ports = MotionLawPorts;
    const KIND: &'static str = "corrector.motion_law";
    const DOC: &'static str =
        "Corrects the ARMAX elbow estimate towards the straight reaching line (eqs. 8–20).";

    fn declare(
        p: &MotionLawParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<MotionLawPorts, BuildError> {
        check(p)?;
        Ok(MotionLawPorts {
            shoulder: cx.input("shoulder", 1, "q1, rad"),
            shoulder_rate: cx.input("shoulder_rate", 1, "q̇1, rad/s"),
            elbow_in: cx.input("elbow", 1, "ARMAX q̂2, rad"),
            known_line: cx.optional_input(
                "known_line",
                2,
                "θ of a line known from elsewhere, rad; 1 when known (replaces the estimate)",
            ),
            elbow_out: cx.output("elbow", 1, "corrected q2, rad"),
            law_hand: cx.output("law_hand", 2, "the motion law's hand point p′, m"),
            line: cx.output("line", 2, "θ of the reach line, rad; 1 when trusted"),
            state: cx.output("state", 1, "0 rest, 1 moving, 2 still away from rest"),
        })
    }

    fn build(
        p: &MotionLawParams,
        ports: MotionLawPorts,
        env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let hz = env.rate.as_hz_f64();
        // The start's reachability was checked by `declare`; this is its rest posture.
        let [rest_q1, _] = p
            .arm
            .inverse(p.start_m)
            .map_err(|e| BuildError::param("start_m", e))?;
        let lag_ticks = (p.armax_lag_s * hz).round() as usize;
        Ok(MotionLawCorrector {
            ports,
            arm: p.arm,
            start: p.start_m,
            gain: p.gain,
            rest_q1,
            still_rate: p.still_rate_rad_s,
            moving_rate: p.moving_rate_rad_s,
            rest_tolerance: p.rest_tolerance_rad,
            still_ticks: (p.still_s * hz).round() as u64,
            min_line_m: p.min_line_m,
            max_correction: p.max_correction_rad,
            full_gain_after: p.full_gain_after_m,
            known_line_gain: p.known_line_gain.unwrap_or(p.gain),
            remove_rest_offset: p.remove_rest_offset,
            history: vec![0.0; lag_ticks + 1],
            head: 0,
            filled: 0,
            estimate: LineEstimate::default(),
            still_count: 0,
            state: MovementState::Rest,
            offset: 0.0,
        })
    }
}

/// Why `p` cannot work, reported at the key of the first param that cannot (see the type's doc).
fn check(p: &MotionLawParams) -> Result<(), BuildError> {
    p.arm.check().map_err(|e| BuildError::param("arm", e))?;
    if !(p.gain > 0.0 && p.gain < 1.0) {
        return Err(BuildError::param("gain", "k must be in (0, 1) (eq. 19)"));
    }
    if let Some(k) = p.known_line_gain {
        if !(k > 0.0 && k < 1.0) {
            return Err(BuildError::param(
                "known_line_gain",
                "k must be in (0, 1) (eq. 19)",
            ));
        }
    }
    if !(0.0..=MAX_ARMAX_LAG_S).contains(&p.armax_lag_s) {
        return Err(BuildError::param(
            "armax_lag_s",
            format!(
                "must be finite, not negative and at most {MAX_ARMAX_LAG_S} s (the component \
                 keeps q1 of that long)"
            ),
        ));
    }
    finite_not_negative("still_rate_rad_s", p.still_rate_rad_s)?;
    if !(0.0..=MAX_STILL_S).contains(&p.still_s) {
        return Err(BuildError::param(
            "still_s",
            format!("must be finite, not negative and at most {MAX_STILL_S} s (one day)"),
        ));
    }
    if !p.moving_rate_rad_s.is_finite() {
        return Err(BuildError::param("moving_rate_rad_s", "must be finite"));
    }
    if p.moving_rate_rad_s < p.still_rate_rad_s {
        return Err(BuildError::param(
            "moving_rate_rad_s",
            "must be at least `still_rate_rad_s` (it ends a still state that rate began)",
        ));
    }
    finite_not_negative("rest_tolerance_rad", p.rest_tolerance_rad)?;
    finite_not_negative("min_line_m", p.min_line_m)?;
    finite_not_negative("full_gain_after_m", p.full_gain_after_m)?;
    if !(p.max_correction_rad > 0.0 && p.max_correction_rad.is_finite()) {
        return Err(BuildError::param(
            "max_correction_rad",
            "must be positive and finite (it bounds one tick's correction)",
        ));
    }
    p.arm
        .inverse(p.start_m)
        .map_err(|e| BuildError::param("start_m", e))?;
    Ok(())
}

fn finite_not_negative(param: &str, v: f64) -> Result<(), BuildError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(BuildError::param(param, "must be finite and not negative"))
    }
}

impl MotionLawCorrector {
    /// q1 `armax_lag_s` ago (the oldest one known until the history has filled).
    fn push_shoulder(&mut self, q1: f64) -> f64 {
        let n = self.history.len();
        self.history[self.head] = q1;
        self.head = (self.head + 1) % n;
        self.filled = (self.filled + 1).min(n);
        let oldest = (self.head + n - self.filled) % n;
        self.history[oldest]
    }

    /// The law's hand point for shoulder angle `q1`, if it has one; also the trusted line.
    fn law_point(
        &mut self,
        q1: f64,
        aligned: P2,
        q2_armax: f64,
        known: Option<f64>,
    ) -> (Option<P2>, Option<Line>) {
        if self.state == MovementState::Rest {
            return (Some(self.start), None);
        }
        let line = match known {
            Some(theta_rad) => Line {
                p0: self.start,
                theta_rad,
            },
            None => {
                self.estimate.add(self.start, aligned);
                if self.estimate.reach_m() < self.min_line_m {
                    return (None, None);
                }
                let Some(line) = self.estimate.line(self.start, aligned) else {
                    return (None, None);
                };
                line
            }
        };
        let point = f1(&self.arm, &line, q1, q2_armax).map(|(q2, _)| self.arm.wrist(q1, q2));
        (point, Some(line))
    }

    /// Moves the movement state on by one tick of q1 and q̇1 (see the type's doc). At rest the line
    /// is forgotten and, with `remove_rest_offset`, β is taken from q̂2.
    fn update_state(&mut self, q1: f64, q1_rate: f64, q2_armax: f64) {
        let was_still = self.still_count >= self.still_ticks;
        let limit = if was_still {
            self.moving_rate
        } else {
            self.still_rate
        };
        if q1_rate.abs() < limit {
            self.still_count = self.still_count.saturating_add(1);
        } else {
            self.still_count = 0;
        }
        let still = self.still_count >= self.still_ticks;
        self.state = if still && (q1 - self.rest_q1).abs() < self.rest_tolerance {
            self.estimate.reset();
            if self.remove_rest_offset {
                self.offset = q2_armax - self.arm.elbow_towards(q1, self.start);
            }
            MovementState::Rest
        } else if still {
            MovementState::Still
        } else {
            MovementState::Moving
        };
    }

    /// k of eq. 19 this tick: `known_line_gain` on a known line (away from rest); the full gain at
    /// rest or with the scaling disabled; else scaled by the stretch the line was fitted on.
    fn gain_now(&self, known_line: bool) -> f64 {
        if known_line && self.state != MovementState::Rest {
            self.known_line_gain
        } else if self.state == MovementState::Rest || self.full_gain_after <= 0.0 {
            self.gain
        } else {
            self.gain
                * (self.estimate.reach_m() / self.full_gain_after)
                    .min(1.0)
                    .powi(2)
        }
    }

    /// q2 of eq. 20: q̂2 moved towards the law's point `law` by ê = k (p′ − p̂) (eq. 19), the step
    /// bounded by `max_correction_rad`.
    fn corrected(&self, q1: f64, q2_armax: f64, law: P2, known_line: bool) -> f64 {
        let p_hat = self.arm.wrist(q1, q2_armax);
        let k = self.gain_now(known_line);
        let e = [k * (law[0] - p_hat[0]), k * (law[1] - p_hat[1])];
        let g = self.arm.elbow_towards_gradient(q1, p_hat);
        let step = (g[0] * e[0] + g[1] * e[1]).clamp(-self.max_correction, self.max_correction);
        q2_armax + step
    }
}

impl Component for MotionLawCorrector {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let MotionLawPorts {
            shoulder,
            shoulder_rate,
            elbow_in,
            known_line,
            elbow_out,
            law_hand,
            line,
            state,
        } = self.ports;
        if [shoulder, shoulder_rate, elbow_in]
            .into_iter()
            .any(|input| ctx.stamp(input).is_none())
        {
            for output in [elbow_out, law_hand, line, state] {
                ctx.skip(output);
            }
            return Ok(());
        }
        let (q1, q1_rate, q2_armax) = (
            ctx.scalar(shoulder),
            ctx.scalar(shoulder_rate),
            ctx.scalar(elbow_in),
        );
        let q1_aligned = self.push_shoulder(q1);
        self.update_state(q1, q1_rate, q2_armax);

        let known = ctx
            .read_if_any(known_line)
            .and_then(|l| (l[1] > 0.5).then_some(l[0]));
        let aligned = self.arm.wrist(q1_aligned, q2_armax - self.offset);
        let (law, fitted) = self.law_point(q1, aligned, q2_armax, known);
        let q2 = match law {
            Some(p) => self.corrected(q1, q2_armax, p, known.is_some()),
            None => q2_armax,
        };
        ctx.write_scalar(elbow_out, q2);
        match law {
            Some(p) => ctx.write(law_hand, &p),
            None => ctx.skip(law_hand),
        }
        match fitted {
            Some(l) => ctx.write(line, &[l.theta_rad, 1.0]),
            None => ctx.write(line, &[0.0, 0.0]),
        }
        ctx.write_scalar(state, self.state as u8 as f64);
        Ok(())
    }
}

#[cfg(test)]
mod tests;

mod line_estimate;
