use super::*;
use crate::shared::dsp::sos::{butterworth, PassBand, SosFilter};
use crate::shared::kinematics::planar_arm::ArmGeometry;
use crate::source::simulated_arm_subject::protocol::{Phase, Protocol, ProtocolParams, Session};
use myoflow_engine::{Harness, InputLink, Rate, Resample, Span, Time};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const TRACKER_HZ: u64 = 30;

fn params(sigma_a: f64, lead_s: f64) -> TrackerKalmanParams {
    TrackerKalmanParams {
        acceleration_noise_m_s2: sigma_a,
        lead_s,
        ..TrackerKalmanParams::default()
    }
}

/// The filter at 30 Hz fed `samples` (one per tick, x, y, z), its `position` output back.
fn filtered(p: TrackerKalmanParams, samples: &[[f64; 3]]) -> Vec<(Time, Vec<f64>)> {
    let rate = Rate::hz(TRACKER_HZ).unwrap();
    let mut h = Harness::new::<TrackerKalman>(p, rate).unwrap();
    h.link(
        "tracker",
        InputLink {
            producer_rate: rate,
            policy: Some(Resample::Hold),
            max_age: Some(Span::from_millis(100)),
        },
    )
    .unwrap();
    for (k, s) in samples.iter().enumerate() {
        h.feed("tracker", rate.tick_time(k as u64), s).unwrap();
    }
    h.run_ticks(samples.len() as u64).unwrap();
    h.output("position").unwrap()
}

/// The steady-state variance of the error of p when the tracked point is still, m²: the filter's
/// steady-state gains K = (k₀, k₁) from the Riccati recursion of the type's doc, then the error
/// e ← A e + K w (A = (I − K H) F, w the measurement noise of variance `r`) to its stationary
/// covariance Σ = A Σ Aᵀ + K Kᵀ r. This is below the Riccati P₀₀, which also counts the model's
/// acceleration noise that a still point does not have. Also returns P₀₀.
fn steady_still_variance(sigma_a: f64, r: f64, t: f64) -> (f64, f64) {
    let mut a = AxisFilter::start(0.0, r, 1.0);
    let (mut k0, mut k1) = (0.0, 0.0);
    for _ in 0..10_000 {
        a.predict(t, sigma_a * sigma_a);
        (k0, k1) = (a.c00 / (a.c00 + r), a.c01 / (a.c00 + r));
        a.update(0.0, r);
    }
    let m = [[1.0 - k0, (1.0 - k0) * t], [-k1, 1.0 - k1 * t]];
    let (mut s00, mut s01, mut s11) = (0.0, 0.0, 0.0);
    for _ in 0..100_000 {
        (s00, s01, s11) = (
            m[0][0] * m[0][0] * s00
                + 2.0 * m[0][0] * m[0][1] * s01
                + m[0][1] * m[0][1] * s11
                + k0 * k0 * r,
            m[0][0] * m[1][0] * s00
                + (m[0][0] * m[1][1] + m[0][1] * m[1][0]) * s01
                + m[0][1] * m[1][1] * s11
                + k0 * k1 * r,
            m[1][0] * m[1][0] * s00
                + 2.0 * m[1][0] * m[1][1] * s01
                + m[1][1] * m[1][1] * s11
                + k1 * k1 * r,
        );
    }
    (s00, a.c00)
}

#[test]
fn a_steady_ramp_is_followed_without_lag_and_predicted_lead_s_ahead() {
    // The constant-velocity model has no steady-state error on a ramp: after the start-up transient the
    // output is the ramp itself, `lead_s` ahead.
    let dt = 1.0 / TRACKER_HZ as f64;
    let ramp = |t: f64| [0.1 + 0.2 * t, 0.3 - 0.05 * t, 0.02];
    let samples: Vec<[f64; 3]> = (0..300).map(|k| ramp(k as f64 * dt)).collect();
    for lead in [0.0, dt] {
        let out = filtered(params(2.0, lead), &samples);
        assert_eq!(out.len(), 300);
        let (t, v) = &out[299];
        let want = ramp(t.as_secs_f64() + lead);
        for axis in 0..3 {
            assert!(
                (v[axis] - want[axis]).abs() < 1e-9,
                "lead {lead}: {v:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn on_a_still_noisy_tracker_the_output_variance_is_the_filters_steady_state_variance() {
    // A known noisy signal: the tracker still at (0.1, 0.42, 0), white noise of the stated 1.2 mm per
    // axis. With lead 0 the output is the posterior mean; on a still point its error is the measurement
    // noise through the steady-state filter: 0.816 mm RMS for the default σ_a = 0.35 m/s², against
    // 1.2 mm raw (the Riccati P₀₀, 0.890 mm, also counts the model's acceleration noise).
    let sigma_z = 0.0012;
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut noise = || {
        sigma_z * {
            let z: f64 = StandardNormal.sample(&mut rng);
            z
        }
    };
    let truth = [0.1, 0.42, 0.0];
    let samples: Vec<[f64; 3]> = (0..20_000)
        .map(|_| [truth[0] + noise(), truth[1] + noise(), truth[2] + noise()])
        .collect();
    let out = filtered(params(0.35, 0.0), &samples);
    let (still, p00) = steady_still_variance(0.35, sigma_z * sigma_z, 1.0 / TRACKER_HZ as f64);
    assert!(
        (still.sqrt() - 0.816e-3).abs() < 0.001e-3,
        "{}",
        still.sqrt()
    );
    assert!((p00.sqrt() - 0.890e-3).abs() < 0.001e-3, "{}", p00.sqrt());
    for axis in 0..3 {
        let e2: Vec<f64> = out[100..]
            .iter()
            .map(|(_, v)| (v[axis] - truth[axis]).powi(2))
            .collect();
        let var = e2.iter().sum::<f64>() / e2.len() as f64;
        assert!(
            (var / still - 1.0).abs() < 0.05,
            "axis {axis}: {:.3} mm RMS vs {:.3} mm",
            1e3 * var.sqrt(),
            1e3 * still.sqrt()
        );
    }
}

#[test]
fn nothing_is_published_before_the_first_sample_nor_while_the_tracker_is_stale() {
    let rate = Rate::hz(TRACKER_HZ).unwrap();
    let mut h = Harness::new::<TrackerKalman>(params(2.0, 0.0), rate).unwrap();
    h.link(
        "tracker",
        InputLink {
            producer_rate: rate,
            policy: Some(Resample::Hold),
            max_age: Some(Span::from_millis(100)),
        },
    )
    .unwrap();
    // Samples at ticks 3…5, then silence; ticks 6–8 see a sample at most 100 ms old.
    for k in 3..6 {
        h.feed("tracker", rate.tick_time(k), &[0.1, 0.2, 0.0])
            .unwrap();
    }
    h.run_ticks(15).unwrap();
    let times: Vec<u64> = h
        .output("position")
        .unwrap()
        .iter()
        .map(|(t, _)| rate.ticks_before(*t))
        .collect();
    assert_eq!(times, vec![3, 4, 5, 6, 7, 8]);
}

#[test]
fn params_that_cannot_make_a_filter_are_refused_at_their_key() {
    let refused = |toml: &str| {
        Harness::from_toml::<TrackerKalman>(toml, Rate::hz(TRACKER_HZ).unwrap())
            .err()
            .map(|e| e.to_string())
    };
    assert_eq!(
        refused("measurement_noise_m = 0.0").as_deref(),
        Some("param `measurement_noise_m` must be positive and finite")
    );
    assert_eq!(
        refused("acceleration_noise_m_s2 = nan").as_deref(),
        Some("param `acceleration_noise_m_s2` must be positive and finite")
    );
    assert_eq!(
        refused("lead_s = 2.0").as_deref(),
        Some("param `lead_s` must be between 0 and 1 s (a prediction further ahead is a guess)")
    );
    assert_eq!(
        refused("initial_speed_m_s = -1.0").as_deref(),
        Some("param `initial_speed_m_s` must be finite and not negative")
    );
    assert!(refused("").is_none());
    assert!(refused("acceleration_noise_m_s2 = 1.0\nlaed_s = 0.0").is_some());
}

/// The engine's causal linear resampler (engine/src/signal/policy.rs): at t, the 30 Hz samples
/// interpolated at t − 1/30 s, holding before the second sample.
fn linear_1khz(samples: &[(Time, Vec<f64>)], axis: usize, t: f64) -> f64 {
    let tp = 1.0 / TRACKER_HZ as f64;
    let tau = t - tp;
    let k = samples.partition_point(|(s, _)| s.as_secs_f64() <= tau + 1e-12);
    if k == 0 {
        return samples[0].1[axis];
    }
    if k >= samples.len() {
        return samples[samples.len() - 1].1[axis];
    }
    let (t0, v0) = (samples[k - 1].0.as_secs_f64(), samples[k - 1].1[axis]);
    let (t1, v1) = (samples[k].0.as_secs_f64(), samples[k].1[axis]);
    v0 + (v1 - v0) * (tau - t0) / (t1 - t0)
}

/// What one setting does to the simulated subject's tracker point over a session: RMS error against
/// the true point while the hand moves (reach and return), and RMS content above 5 Hz (4th-order
/// Butterworth high-pass) over the whole session, both in mm, at 1 kHz after linear resampling.
struct Measured {
    error_mm: f64,
    above_5hz_mm: f64,
}

fn session_truth() -> (Protocol, ArmGeometry) {
    let arm = ArmGeometry::default();
    let p = ProtocolParams {
        mvc_block: false,
        ..ProtocolParams::default()
    };
    (Protocol::new(Session::Teleop, &p, &arm, 1).unwrap(), arm)
}

/// What reaches eq. 6 at 1 kHz.
enum Setting {
    /// The raw tracker as `graphs/emg_teleop.toml` links it: from the subject's 1 kHz output with
    /// `linear`, whose producer period is 1 ms, so each 30 Hz sample is held (a staircase).
    RawHeld,
    /// The raw tracker from a 30 Hz producer with `linear`: straight segments, 33 ms late.
    RawLinear,
    /// This filter at 30 Hz, its output linked with `linear`.
    Filter(TrackerKalmanParams),
}

/// The engine's `hold` of the 30 Hz samples at t.
fn hold_1khz(samples: &[(Time, Vec<f64>)], axis: usize, t: f64) -> f64 {
    let k = samples.partition_point(|(s, _)| s.as_secs_f64() <= t + 1e-12);
    samples[k.max(1) - 1].1[axis]
}

fn measure(setting: Setting, noise_m: f64, seed: u64) -> Measured {
    let (protocol, arm) = session_truth();
    let point = |t: f64, cursor: &mut usize| {
        let seg = protocol.find(t, cursor);
        (
            arm.upper_arm_point(seg.state(&arm, t).q[0], 0.22),
            seg.phase,
        )
    };
    let rate = Rate::hz(TRACKER_HZ).unwrap();
    let n = (protocol.end_s * TRACKER_HZ as f64) as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut cursor = 0;
    let samples: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            let (p, _) = point(rate.tick_time(k).as_secs_f64(), &mut cursor);
            let mut z = [p[0], p[1], 0.0];
            for v in &mut z {
                *v += noise_m * {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    z
                };
            }
            z
        })
        .collect();
    let held = matches!(setting, Setting::RawHeld);
    let out = match setting {
        Setting::Filter(p) => filtered(p, &samples),
        Setting::RawHeld | Setting::RawLinear => samples
            .iter()
            .enumerate()
            .map(|(k, s)| (rate.tick_time(k as u64), s.to_vec()))
            .collect(),
    };
    let resampled = |axis, t| {
        if held {
            hold_1khz(&out, axis, t)
        } else {
            linear_1khz(&out, axis, t)
        }
    };
    let hp = || SosFilter::new(butterworth(4, 5.0, 1000.0, PassBand::High).unwrap());
    let (mut hx, mut hy) = (hp(), hp());
    let (mut err, mut moving, mut content, mut ticks) = (0.0, 0u64, 0.0, 0u64);
    let mut cursor = 0;
    for k in 0..(protocol.end_s * 1000.0) as u64 {
        let t = k as f64 / 1000.0;
        let (truth, phase) = point(t, &mut cursor);
        let (x, y) = (resampled(0, t), resampled(1, t));
        if k == 0 {
            hx.settle_at(x);
            hy.settle_at(y);
        }
        let (ax, ay) = (hx.process(x), hy.process(y));
        content += ax * ax + ay * ay;
        ticks += 1;
        if matches!(phase, Phase::Reach | Phase::Return) {
            err += (x - truth[0]).powi(2) + (y - truth[1]).powi(2);
            moving += 1;
        }
    }
    Measured {
        error_mm: 1e3 * (err / moving as f64).sqrt(),
        above_5hz_mm: 1e3 * (content / ticks as f64).sqrt(),
    }
}

#[test]
fn the_default_smooths_the_tracker_and_removes_the_resamplers_lag() {
    // Over the subject's session (seed 1 noise), the default against the raw tracker as the paper's
    // graph links it: no more error while moving, under half the content above 5 Hz.
    let raw = measure(Setting::RawHeld, 0.0012, 1);
    let kf = measure(Setting::Filter(TrackerKalmanParams::default()), 0.0012, 1);
    assert!(
        kf.error_mm <= raw.error_mm,
        "{} vs {}",
        kf.error_mm,
        raw.error_mm
    );
    assert!(
        kf.above_5hz_mm < 0.5 * raw.above_5hz_mm,
        "{} vs {}",
        kf.above_5hz_mm,
        raw.above_5hz_mm
    );
}

/// The lag-vs-noise table behind the default, printed (`cargo test -p myoflow-components --lib
/// trade_off -- --ignored --nocapture`); as measured, it is in the doc of [`TrackerKalman`]. Noise
/// seeds 1–4; the lag column is the same setting on the noise-free tracker (what the filter's
/// dynamics alone cost).
#[test]
#[ignore = "a measurement that prints a table"]
fn trade_off_on_a_minimum_jerk_reach() {
    let dt = 1.0 / TRACKER_HZ as f64;
    println!("| filter | σ_a (m/s²) | lead (ms) | RMS error moving (mm) | of it lag (noise-free, mm) | content > 5 Hz (mm) |");
    println!("|---|---|---|---|---|---|");
    let mean = |f: &dyn Fn(u64) -> Measured| {
        let m: Vec<Measured> = (1..=4).map(f).collect();
        (
            m.iter().map(|m| m.error_mm).sum::<f64>() / 4.0,
            m.iter().map(|m| m.above_5hz_mm).sum::<f64>() / 4.0,
        )
    };
    for (name, held) in [
        ("raw, held (the paper's graph)", true),
        ("raw, 30 Hz linear", false),
    ] {
        let raw = || {
            if held {
                Setting::RawHeld
            } else {
                Setting::RawLinear
            }
        };
        let (e, c) = mean(&|s| measure(raw(), 0.0012, s));
        let lag = measure(raw(), 0.0, 1).error_mm;
        println!("| {name} | – | 0 | {e:.2} | {lag:.2} | {c:.3} |");
    }
    for lead in [0.0, 0.5 * dt, dt] {
        for sigma_a in [0.125, 0.25, 0.35, 0.5, 0.7, 1.0, 2.0, 4.0] {
            let p = || params(sigma_a, lead);
            let (e, c) = mean(&|s| measure(Setting::Filter(p()), 0.0012, s));
            let lag = measure(Setting::Filter(p()), 0.0, 1).error_mm;
            println!(
                "| Kalman CV | {sigma_a} | {:.1} | {e:.2} | {lag:.2} | {c:.3} |",
                1e3 * lead
            );
        }
    }
}
