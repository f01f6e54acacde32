//! `corrector.target_prior`: the reach line from a prior over a known set of targets — an extension
//! beyond the paper (issue 19). The paper's targets are visible and placed at known positions (its
//! Fig. 4), but its method never uses that; shared-control work infers the goal from partial motion.

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input, Output,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::kinematics::{wrap_angle, P2};

/// The most candidate targets, a bound on what the params make the component allocate.
pub const MAX_TARGETS: usize = 256;

/// **Extension beyond the paper.** Bayesian goal inference on the direction of motion over a set of
/// candidate targets, publishing the line to the one target that has become likely, in the format of
/// `corrector.motion_law`'s optional `known_line` input; when no target is likely it publishes
/// "unknown" and the motion law estimates its own line, as in the paper.
///
/// **Hypotheses and prior.** H₁ … Hₙ: "the hand is reaching for target i" (the params' positions), and
/// H₀: "none of these" (a target not in the set, or no target). Prior P(H₀) = `none_prior`,
/// P(Hᵢ) = (1 − `none_prior`)/n.
///
/// **Observation.** d = ĥ − β − s, the hand estimate's displacement from the rest point s, β being the
/// estimate's offset from s at the last tick of rest (a free-running ARMAX estimate drifts between
/// reaches; the hand is known to leave from s). Its direction φ = atan2(d_y, d_x) is the evidence,
/// used once |d| ≥ `min_distance_m` (nearer the start the direction is noise).
///
/// **Likelihoods.** Under Hᵢ, with θᵢ the direction and rᵢ the distance from s to target i, and σ =
/// `hand_error_m` the hand estimate's error (isotropic), the direction is Gaussian about θᵢ with
/// σ_θ = atan(σ/|d|) (a position error σ seen at distance |d|):
/// ln p(φ | Hᵢ) = −δᵢ²/(2σ_θ²) − ln(√(2π) σ_θ), δᵢ = φ − θᵢ wrapped to (−π, π]; a hand that has gone
/// past the target's distance is discounted by −(|d| − rᵢ)²/(2σ²) when |d| > rᵢ (not a density: it only
/// lowers a target the hand overshoots). Under H₀ the direction is uniform: ln p(φ | H₀) = −ln 2π.
///
/// **Posterior** P(H | d) ∝ P(H) p(φ | H), normalised (log-sum-exp), from the *current* displacement
/// only: the ticks' observations are one slowly-moving estimate, far from independent, so multiplying
/// them would be overconfident. Below `min_distance_m` the posterior keeps its last value; at rest it
/// returns to the prior.
///
/// **Decision.** The line to target i is published (θᵢ, 1) once P(Hᵢ | d) ≥ `confidence`, and kept
/// until the next rest or until P(Hᵢ | d) falls below `release` (the hysteresis keeps the law on its
/// line through the hold and the return, where the direction stays but the evidence weakens); otherwise
/// (0, 0), "no line known". Between two targets the posterior splits between them and neither reaches
/// `confidence`; towards a target outside the set H₀ wins.
///
/// Ports: inputs `hand` (f64 × 2, m: the hand estimate, e.g. the ARMAX elbow with the tracker's
/// shoulder, eq. 18) and `state` (f64 × 1: the movement state of `corrector.motion_law`, 0 rest, 1
/// moving, 2 still away from rest; link it with `feedback = true` when this component feeds that motion
/// law); outputs `line` (f64 × 2: θ rad, 1 when a target is chosen, else 0 — for `known_line`),
/// `posterior` (f64 × (n + 1): P(H₁) … P(Hₙ), then P(H₀)) and `target` (f64 × 1: the chosen target
/// from 1, 0 for none). Nothing is published before both inputs have a sample.
///
/// Choices where the method is silent: the defaults σ = 20 mm (the RMS hand error of the ARMAX estimate
/// alone on `graphs/emg_teleop.toml`, 20.9 mm on seed 1), `none_prior` 0.2, `confidence` 0.9, `release`
/// 0.1 = 1 − `confidence` (a line is withdrawn once its target is as unlikely as it had to be likely:
/// with 0.5 the drifting ARMAX estimate withdrew correct lines during holds), `min_distance_m` 5 cm (a
/// fifth of the paper's shortest reach).
pub struct TargetPrior {
    ports: TargetPriorPorts,
    start: P2,
    targets: Vec<TargetLine>,
    ln_prior_target: f64,
    ln_prior_none: f64,
    sigma_m: f64,
    min_distance_m: f64,
    confidence: f64,
    release: f64,
    offset: P2,
    /// P(H₁) … P(Hₙ), P(H₀); allocated at build.
    posterior: Vec<f64>,
    /// Scratch for the log-posteriors; allocated at build.
    ln_post: Vec<f64>,
    chosen: Option<usize>,
}

/// A candidate target seen from the rest point.
#[derive(Clone, Copy, Debug, PartialEq)]
struct TargetLine {
    theta_rad: f64,
    distance_m: f64,
}

/// The handles of the ports, in the order of the type's doc.
#[derive(Clone, Copy, Debug)]
pub struct TargetPriorPorts {
    hand: Input,
    state: Input,
    line: Output,
    posterior: Output,
    target: Output,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetPriorParams {
    /// The rest point every reach starts from, m (the motion law's `start_m`).
    pub start_m: P2,
    /// The candidate targets' positions, m: 1 to 256, each at least `min_distance_m` from the start.
    pub targets_m: Vec<P2>,
    /// σ, the hand estimate's position error, m (positive).
    #[serde(default = "hand_error")]
    pub hand_error_m: f64,
    /// P(H₀), the prior of "none of these", in (0, 1).
    #[serde(default = "none_prior")]
    pub none_prior: f64,
    /// The posterior a target needs for its line to be published, in (0, 1).
    #[serde(default = "confidence")]
    pub confidence: f64,
    /// Below this posterior a published line is withdrawn, in [0, `confidence`].
    #[serde(default = "release")]
    pub release: f64,
    /// How far the hand estimate must have moved from the start before its direction counts, m
    /// (positive).
    #[serde(default = "min_distance")]
    pub min_distance_m: f64,
}

fn hand_error() -> f64 {
    0.02
}
fn none_prior() -> f64 {
    0.2
}
fn confidence() -> f64 {
    0.9
}
fn release() -> f64 {
    0.1
}
fn min_distance() -> f64 {
    0.05
}

impl ComponentKind for TargetPrior {
    type Params = TargetPriorParams;
    type Ports = TargetPriorPorts;
    const KIND: &'static str = "corrector.target_prior";
    const DOC: &'static str =
        "Reach line from goal inference over known targets (beyond the paper): feeds the motion law's known_line.";

    fn declare(
        p: &TargetPriorParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<TargetPriorPorts, BuildError> {
        check(p)?;
        Ok(TargetPriorPorts {
            hand: cx.input("hand", 2, "hand estimate (x2, y2), m"),
            state: cx.input(
                "state",
                1,
                "movement state of corrector.motion_law: 0 rest, 1 moving, 2 still",
            ),
            line: cx.output(
                "line",
                2,
                "θ of the line to the chosen target, rad; 1 when chosen (motion law's known_line)",
            ),
            posterior: cx.output(
                "posterior",
                p.targets_m.len() + 1,
                "P(target 1) … P(target n), P(none of these)",
            ),
            target: cx.output("target", 1, "the chosen target from 1, 0 for none"),
        })
    }

    fn build(
        p: &TargetPriorParams,
        ports: TargetPriorPorts,
        _env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        let n = p.targets_m.len();
        let targets = p
            .targets_m
            .iter()
            .map(|t| {
                let (dx, dy) = (t[0] - p.start_m[0], t[1] - p.start_m[1]);
                TargetLine {
                    theta_rad: dy.atan2(dx),
                    distance_m: dx.hypot(dy),
                }
            })
            .collect();
        let mut prior = TargetPrior {
            ports,
            start: p.start_m,
            targets,
            ln_prior_target: ((1.0 - p.none_prior) / n as f64).ln(),
            ln_prior_none: p.none_prior.ln(),
            sigma_m: p.hand_error_m,
            min_distance_m: p.min_distance_m,
            confidence: p.confidence,
            release: p.release,
            offset: [0.0; 2],
            posterior: vec![0.0; n + 1],
            ln_post: vec![0.0; n + 1],
            chosen: None,
        };
        prior.reset_to_prior();
        Ok(prior)
    }
}

/// Refuses, at its key, what cannot make a posterior (see the params' docs).
fn check(p: &TargetPriorParams) -> Result<(), BuildError> {
    if !p.start_m.iter().all(|v| v.is_finite()) {
        return Err(BuildError::param("start_m", "must be finite"));
    }
    for (name, v) in [
        ("hand_error_m", p.hand_error_m),
        ("min_distance_m", p.min_distance_m),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(BuildError::param(name, "must be positive and finite"));
        }
    }
    for (name, v) in [("none_prior", p.none_prior), ("confidence", p.confidence)] {
        if !(v > 0.0 && v < 1.0) {
            return Err(BuildError::param(name, "must be strictly between 0 and 1"));
        }
    }
    if !(0.0..=p.confidence).contains(&p.release) {
        return Err(BuildError::param(
            "release",
            "must be between 0 and `confidence` (a line is withdrawn below it)",
        ));
    }
    if p.targets_m.is_empty() || p.targets_m.len() > MAX_TARGETS {
        return Err(BuildError::param(
            "targets_m",
            format!("must list 1 to {MAX_TARGETS} targets"),
        ));
    }
    for (k, t) in p.targets_m.iter().enumerate() {
        let d = (t[0] - p.start_m[0]).hypot(t[1] - p.start_m[1]);
        if !(d.is_finite() && d >= p.min_distance_m) {
            return Err(BuildError::param(
                &format!("targets_m[{k}]"),
                "must be finite and at least `min_distance_m` from `start_m` (a target at the start \
                 has no direction)",
            ));
        }
    }
    Ok(())
}

impl TargetPrior {
    /// The posterior back to the prior; no target chosen.
    fn reset_to_prior(&mut self) {
        let n = self.targets.len();
        let each = self.ln_prior_target.exp();
        self.posterior[..n].fill(each);
        self.posterior[n] = self.ln_prior_none.exp();
        self.chosen = None;
    }

    /// The posterior given displacement `d` (|d| > 0), as the type's doc says.
    fn infer(&mut self, d: P2) {
        let n = self.targets.len();
        let dist = d[0].hypot(d[1]);
        let phi = d[1].atan2(d[0]);
        let sigma_theta = self.sigma_m.atan2(dist);
        let ln_norm = (std::f64::consts::TAU.sqrt() * sigma_theta).ln();
        for (lp, t) in self.ln_post.iter_mut().zip(&self.targets) {
            let delta = wrap_angle(phi - t.theta_rad);
            let overshoot = (dist - t.distance_m).max(0.0) / self.sigma_m;
            *lp = self.ln_prior_target
                - 0.5 * (delta / sigma_theta).powi(2)
                - ln_norm
                - 0.5 * overshoot * overshoot;
        }
        self.ln_post[n] = self.ln_prior_none - std::f64::consts::TAU.ln();
        let top = self
            .ln_post
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let mut sum = 0.0;
        for (p, lp) in self.posterior.iter_mut().zip(&self.ln_post) {
            *p = (lp - top).exp();
            sum += *p;
        }
        self.posterior.iter_mut().for_each(|p| *p /= sum);
    }

    /// Withdraws a chosen target whose posterior fell below `release`, then chooses one that reached
    /// `confidence`.
    fn decide(&mut self) {
        if let Some(i) = self.chosen {
            if self.posterior[i] < self.release {
                self.chosen = None;
            }
        }
        if self.chosen.is_none() {
            let n = self.targets.len();
            self.chosen = (0..n).find(|&i| self.posterior[i] >= self.confidence);
        }
    }
}

impl Component for TargetPrior {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let TargetPriorPorts {
            hand,
            state,
            line,
            posterior,
            target,
        } = self.ports;
        if ctx.stamp(hand).is_none() || ctx.stamp(state).is_none() {
            for output in [line, posterior, target] {
                ctx.skip(output);
            }
            return Ok(());
        }
        let h = ctx.read(hand);
        let h = [h[0], h[1]];
        if ctx.scalar(state).round() == 0.0 {
            self.offset = [h[0] - self.start[0], h[1] - self.start[1]];
            self.reset_to_prior();
        } else {
            let d = [
                h[0] - self.offset[0] - self.start[0],
                h[1] - self.offset[1] - self.start[1],
            ];
            if d[0].hypot(d[1]) >= self.min_distance_m {
                self.infer(d);
            }
            self.decide();
        }
        match self.chosen {
            Some(i) => ctx.write(line, &[self.targets[i].theta_rad, 1.0]),
            None => ctx.write(line, &[0.0, 0.0]),
        }
        ctx.write(posterior, &self.posterior);
        ctx.write_scalar(target, self.chosen.map_or(0.0, |i| i as f64 + 1.0));
        Ok(())
    }
}

#[cfg(test)]
mod tests;
