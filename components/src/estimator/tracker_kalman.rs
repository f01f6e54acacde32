//! `estimator.tracker_kalman`: a constant-velocity Kalman filter on the position tracker's samples — an
//! extension beyond the paper (issue 19), which feeds the tracker's raw 30 Hz samples to eq. 6.

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input, Output,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Smooths the tracker's position (x, y, z) with one constant-velocity Kalman filter per axis, and
/// publishes the filtered position `lead_s` ahead.
///
/// **Model** (per axis, state x = (p, v), period T = the component's tick): p moves with a velocity
/// that changes by a piecewise-constant white acceleration of σ_a = `acceleration_noise_m_s2`
/// (the "discrete white-noise acceleration" model): x ← F x, P ← F P Fᵀ + Q with
/// F = [[1, T], [0, 1]], Q = σ_a² [[T⁴/4, T³/2], [T³/2, T²]]. A tick whose input brought a new sample z
/// updates: S = P₀₀ + R, K = (P₀₀, P₀₁)/S, x ← x + K (z − p), P ← (I − K H) P with H = (1, 0) and
/// R = σ_z², σ_z = `measurement_noise_m` — by default the tracker's stated accuracy (the paper's Isotrak
/// II, ±2.4 mm static, read as ±2σ as `source.simulated_arm_subject` does: 1.2 mm).
/// The first sample starts the filter at p = z, v = 0 with P = diag(σ_z², `initial_speed_m_s`²).
///
/// **Output and rate.** Run the component at the tracker's rate (30 Hz) and link the tracker with
/// `resample = "hold"`: every tick then sees one new sample (a tick without one only predicts). The
/// published position is p + `lead_s`·v, the filter's prediction `lead_s` ahead. Downstream, the engine's
/// causal `linear` resampler brings the 30 Hz output to 1 kHz one producer period late (it interpolates
/// at t − T); a lead of one tracker period (the default) cancels that delay up to the prediction's error,
/// where the raw tracker linked the same way is 33 ms late. Running the filter at 1 kHz instead would
/// make its output jump at every measurement update (a step of K₀·innovation at 30 Hz, content the
/// smoothing is meant to remove); at the tracker's rate the resampler's interpolation joins the smoothed
/// samples with straight segments.
///
/// **The trade-off and the default.** σ_a and the lead set it: small σ_a trusts the model (less noise,
/// more lag in a reach's accelerations), large σ_a trusts the samples; a lead removes the resampler's
/// lag but extrapolates with the noisier velocity. The test `trade_off_on_a_minimum_jerk_reach`
/// measures both on the simulated subject's own session (its protocol's reaches to T1–T5 at three
/// speeds, the tracker point on the upper arm, 1.2 mm noise at 30 Hz, noise seeds 1–4, brought to
/// 1 kHz as the engine would): the RMS error against the true point while the hand moves (and, on the
/// noise-free tracker, how much of it is the filter's lag), and the content above 5 Hz (4th-order
/// Butterworth high-pass) over the session. Measured with
/// `cargo test -p myoflow-components --lib trade_off -- --ignored --nocapture` (myoflow at issue 19;
/// deterministic, the same in a debug or a release build):
///
/// | filter | σ_a (m/s²) | lead (ms) | RMS error moving (mm) | of it lag (noise-free, mm) | content > 5 Hz (mm) |
/// |---|---|---|---|---|---|
/// | raw, held (the paper's graph) | – | 0 | 3.83 | 3.44 | 1.821 |
/// | raw, 30 Hz linear | – | 0 | 6.14 | 5.99 | 1.009 |
/// | Kalman CV | 0.125 | 0.0 | 9.18 | 9.14 | 0.311 |
/// | Kalman CV | 0.25 | 0.0 | 7.32 | 7.25 | 0.419 |
/// | Kalman CV | 0.35 | 0.0 | 6.83 | 6.75 | 0.482 |
/// | Kalman CV | 0.5 | 0.0 | 6.51 | 6.42 | 0.555 |
/// | Kalman CV | 0.7 | 0.0 | 6.34 | 6.23 | 0.628 |
/// | Kalman CV | 1 | 0.0 | 6.24 | 6.12 | 0.705 |
/// | Kalman CV | 2 | 0.0 | 6.16 | 6.03 | 0.840 |
/// | Kalman CV | 4 | 0.0 | 6.15 | 6.00 | 0.933 |
/// | Kalman CV | 0.125 | 16.7 | 7.69 | 7.63 | 0.352 |
/// | Kalman CV | 0.25 | 16.7 | 5.34 | 5.21 | 0.499 |
/// | Kalman CV | 0.35 | 16.7 | 4.62 | 4.45 | 0.591 |
/// | Kalman CV | 0.5 | 16.7 | 4.11 | 3.90 | 0.705 |
/// | Kalman CV | 0.7 | 16.7 | 3.82 | 3.56 | 0.829 |
/// | Kalman CV | 1 | 16.7 | 3.65 | 3.33 | 0.975 |
/// | Kalman CV | 2 | 16.7 | 3.56 | 3.12 | 1.288 |
/// | Kalman CV | 4 | 16.7 | 3.62 | 3.05 | 1.623 |
/// | Kalman CV | 0.125 | 33.3 | 7.13 | 7.04 | 0.393 |
/// | Kalman CV | 0.25 | 33.3 | 4.59 | 4.40 | 0.579 |
/// | **Kalman CV (default)** | **0.35** | **33.3** | **3.72** | **3.45** | **0.701** |
/// | Kalman CV | 0.5 | 33.3 | 3.07 | 2.66 | 0.858 |
/// | Kalman CV | 0.7 | 33.3 | 2.67 | 2.09 | 1.036 |
/// | Kalman CV | 1 | 33.3 | 2.45 | 1.63 | 1.256 |
/// | Kalman CV | 2 | 33.3 | 2.45 | 1.04 | 1.772 |
/// | Kalman CV | 4 | 33.3 | 2.82 | 0.72 | 2.403 |
///
/// The raw tracker as the paper's graph links it (held) is 3.83 mm off while moving, with 1.82 mm
/// above 5 Hz. The default is the setting with the least content above 5 Hz among those no less
/// accurate than that: σ_a = 0.35 m/s² with a lead of one period (3.72 mm, 0.70 mm: 62 % less content
/// at 3 % less error). Without the lead no setting is as accurate as the raw tracker (the resampler's
/// 33 ms); a larger σ_a buys accuracy with content (1 m/s²: 2.45 mm, 1.26 mm), a smaller one the
/// reverse (0.25 m/s²: 4.59 mm, 0.58 mm).
///
/// Ports: input `tracker` (f64 × 3, m); outputs `position` (f64 × 3, m: the filtered tracker point
/// `lead_s` ahead) and `velocity` (f64 × 3, m/s). Nothing is published before the first sample, nor
/// while the input is stale (`max_age` on the link); after a stale spell the filter restarts at the
/// next sample.
///
/// Choices: z is filtered like x and y (eq. 6 ignores it); a sample is taken as measured at the tick
/// that sees it (the simulated tracker publishes at most 1 ms before its instant).
pub struct TrackerKalman {
    ports: TrackerKalmanPorts,
    r: f64,
    sigma_a2: f64,
    p0_speed2: f64,
    lead_s: f64,
    axes: Option<[AxisFilter; 3]>,
}

/// The handles of the ports, in the order of the type's doc.
#[derive(Clone, Copy, Debug)]
pub struct TrackerKalmanPorts {
    tracker: Input,
    position: Output,
    velocity: Output,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackerKalmanParams {
    /// σ_z, the tracker's noise per axis, m (positive): by default its stated ±2.4 mm read as ±2σ.
    #[serde(default = "measurement_noise")]
    pub measurement_noise_m: f64,
    /// σ_a of the white-acceleration model, m/s² (positive): the lag-vs-noise trade-off.
    #[serde(default = "acceleration_noise")]
    pub acceleration_noise_m_s2: f64,
    /// How far ahead the published position is predicted, s (0 to 1): by default one period of the
    /// 30 Hz tracker, the delay of the engine's linear resampler downstream.
    #[serde(default = "lead")]
    pub lead_s: f64,
    /// σ of the velocity when the filter starts, m/s (not negative).
    #[serde(default = "initial_speed")]
    pub initial_speed_m_s: f64,
}

fn measurement_noise() -> f64 {
    0.0012
}
fn acceleration_noise() -> f64 {
    0.35
}
fn lead() -> f64 {
    1.0 / 30.0
}
fn initial_speed() -> f64 {
    0.1
}

impl Default for TrackerKalmanParams {
    fn default() -> TrackerKalmanParams {
        TrackerKalmanParams {
            measurement_noise_m: measurement_noise(),
            acceleration_noise_m_s2: acceleration_noise(),
            lead_s: lead(),
            initial_speed_m_s: initial_speed(),
        }
    }
}

/// One axis: state (p, v) and its covariance (P₀₀, P₀₁, P₁₁).
#[derive(Clone, Copy, Debug, PartialEq)]
struct AxisFilter {
    p: f64,
    v: f64,
    c00: f64,
    c01: f64,
    c11: f64,
}

impl AxisFilter {
    fn start(z: f64, r: f64, speed2: f64) -> AxisFilter {
        AxisFilter {
            p: z,
            v: 0.0,
            c00: r,
            c01: 0.0,
            c11: speed2,
        }
    }

    /// x ← F x, P ← F P Fᵀ + Q over `t` s.
    fn predict(&mut self, t: f64, sigma_a2: f64) {
        let (t2, t3, t4) = (t * t, t * t * t, t * t * t * t);
        self.p += t * self.v;
        self.c00 += 2.0 * t * self.c01 + t2 * self.c11 + sigma_a2 * t4 / 4.0;
        self.c01 += t * self.c11 + sigma_a2 * t3 / 2.0;
        self.c11 += sigma_a2 * t2;
    }

    /// The measurement update with sample `z` of variance `r`.
    fn update(&mut self, z: f64, r: f64) {
        let s = self.c00 + r;
        let (k0, k1) = (self.c00 / s, self.c01 / s);
        let innovation = z - self.p;
        self.p += k0 * innovation;
        self.v += k1 * innovation;
        let (c00, c01, c11) = (self.c00, self.c01, self.c11);
        self.c00 = (1.0 - k0) * c00;
        self.c01 = (1.0 - k0) * c01;
        self.c11 = c11 - k1 * c01;
    }
}

impl ComponentKind for TrackerKalman {
    type Params = TrackerKalmanParams;
    type Ports = TrackerKalmanPorts;
    const KIND: &'static str = "estimator.tracker_kalman";
    const DOC: &'static str =
        "Constant-velocity Kalman filter on the tracker position, published a lead ahead (beyond the paper).";

    fn declare(
        p: &TrackerKalmanParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<TrackerKalmanPorts, BuildError> {
        check(p)?;
        let ports = TrackerKalmanPorts {
            tracker: cx.input("tracker", 3, "tracker position (x, y, z), m"),
            position: cx.output(
                "position",
                3,
                "filtered tracker position lead_s ahead (x, y, z), m",
            ),
            velocity: cx.output("velocity", 3, "filtered tracker velocity, m/s"),
        };
        cx.describe(ports.position, &["x", "y", "z"], "m");
        cx.describe(ports.velocity, &["x", "y", "z"], "m/s");
        Ok(ports)
    }

    fn build(
        p: &TrackerKalmanParams,
        ports: TrackerKalmanPorts,
        _env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(TrackerKalman {
            ports,
            r: p.measurement_noise_m.powi(2),
            sigma_a2: p.acceleration_noise_m_s2.powi(2),
            p0_speed2: p.initial_speed_m_s.powi(2),
            lead_s: p.lead_s,
            axes: None,
        })
    }
}

/// Refuses, at its key, a noise that is not positive and finite, a lead outside 0 to 1 s, an initial
/// speed that is negative or not finite.
fn check(p: &TrackerKalmanParams) -> Result<(), BuildError> {
    for (name, v) in [
        ("measurement_noise_m", p.measurement_noise_m),
        ("acceleration_noise_m_s2", p.acceleration_noise_m_s2),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(BuildError::param(name, "must be positive and finite"));
        }
    }
    if !(0.0..=1.0).contains(&p.lead_s) {
        return Err(BuildError::param(
            "lead_s",
            "must be between 0 and 1 s (a prediction further ahead is a guess)",
        ));
    }
    if !(p.initial_speed_m_s >= 0.0 && p.initial_speed_m_s.is_finite()) {
        return Err(BuildError::param(
            "initial_speed_m_s",
            "must be finite and not negative",
        ));
    }
    Ok(())
}

impl Component for TrackerKalman {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let TrackerKalmanPorts {
            tracker,
            position,
            velocity,
        } = self.ports;
        if ctx.is_stale(tracker) {
            self.axes = None;
            ctx.skip(position);
            ctx.skip(velocity);
            return Ok(());
        }
        let fresh = ctx.has_new(tracker);
        let z = ctx.read(tracker);
        let z = [z[0], z[1], z[2]];
        let (r, sigma_a2, dt) = (self.r, self.sigma_a2, ctx.dt());
        match self.axes.as_mut() {
            None => {
                let speed2 = self.p0_speed2;
                self.axes = Some(z.map(|z| AxisFilter::start(z, r, speed2)));
            }
            Some(axes) => {
                for (axis, z) in axes.iter_mut().zip(z) {
                    axis.predict(dt, sigma_a2);
                    if fresh {
                        axis.update(z, r);
                    }
                }
            }
        }
        if let Some(axes) = &self.axes {
            let lead = self.lead_s;
            let out = ctx.output(position);
            for (o, a) in out.iter_mut().zip(axes) {
                *o = a.p + lead * a.v;
            }
            let out = ctx.output(velocity);
            for (o, a) in out.iter_mut().zip(axes) {
                *o = a.v;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
