use super::*;
use crate::shared::kinematics::min_jerk;
use myoflow_engine::{Harness, Rate, Span};

const START: P2 = [0.32, 0.24];
const TARGET: P2 = [0.56, 0.30];

fn params() -> MotionLawParams {
    MotionLawParams {
        arm: ArmGeometry::default(),
        start_m: START,
        gain: 0.5,
        armax_lag_s: 0.1,
        still_rate_rad_s: 0.1,
        still_s: 0.15,
        moving_rate_rad_s: 0.1,
        rest_tolerance_rad: 0.05,
        min_line_m: 0.03,
        max_correction_rad: 0.5,
        full_gain_after_m: 0.0,
        remove_rest_offset: false,
        known_line_gain: None,
    }
}

/// (q1, q̇1, q2) at 1 kHz: 0.5 s at rest, a 1 s minimum-jerk reach to TARGET, 0.5 s at the target.
fn reach() -> Vec<[f64; 3]> {
    let arm = ArmGeometry::default();
    let mut out = Vec::new();
    for k in 0..2000 {
        let t = k as f64 * 1e-3 - 0.5;
        let (s, _, _) = min_jerk::profile(t, 1.0);
        let p = [
            START[0] + s * (TARGET[0] - START[0]),
            START[1] + s * (TARGET[1] - START[1]),
        ];
        let [q1, q2] = arm.inverse(p).unwrap();
        out.push([q1, 0.0, q2]);
    }
    for k in 1..out.len() - 1 {
        out[k][1] = (out[k + 1][0] - out[k - 1][0]) / 2e-3;
    }
    out
}

fn run(p: MotionLawParams, samples: &[[f64; 3]], armax: impl Fn(usize) -> f64) -> Harness {
    run_with_line(p, samples, armax, None)
}

/// As `run`, with `known_line` fed the same (θ, flag) at every tick.
fn run_with_line(
    p: MotionLawParams,
    samples: &[[f64; 3]],
    armax: impl Fn(usize) -> f64,
    known_line: Option<[f64; 2]>,
) -> Harness {
    let mut h = Harness::new::<MotionLawCorrector>(p, Rate::hz(1000).unwrap()).unwrap();
    let r = Rate::hz(1000).unwrap();
    for (k, s) in samples.iter().enumerate() {
        let t = r.tick_time(k as u64);
        h.feed("shoulder", t, &[s[0]]).unwrap();
        h.feed("shoulder_rate", t, &[s[1]]).unwrap();
        h.feed("elbow", t, &[armax(k)]).unwrap();
        if let Some(line) = known_line {
            h.feed("known_line", t, &line).unwrap();
        }
    }
    h.run_for(Span::from_millis(samples.len() as u64)).unwrap();
    h
}

#[test]
fn at_rest_the_estimate_is_pulled_to_the_start_point_by_eqs_19_and_20() {
    let arm = ArmGeometry::default();
    let [q1, q2] = arm.inverse(START).unwrap();
    let samples = vec![[q1, 0.0, q2]; 400];
    let drifted = q2 + 0.2;
    let h = run(params(), &samples, |_| drifted);
    // Still for 150 ms at the rest posture: rest from the 150th tick on.
    let state = h.output_channel("state", 0).unwrap();
    assert_eq!((state[148], state[149]), (1.0, 0.0));
    let p_hat = arm.wrist(q1, drifted);
    let g = arm.elbow_towards_gradient(q1, p_hat);
    let expected = drifted + 0.5 * (g[0] * (START[0] - p_hat[0]) + g[1] * (START[1] - p_hat[1]));
    let elbow = h.output_channel("elbow", 0).unwrap();
    assert_eq!(elbow[200], expected);
    assert!(
        (elbow[200] - q2).abs() < 0.55 * 0.2,
        "halfway back: {}",
        elbow[200]
    );
    assert_eq!(h.last("law_hand").unwrap(), Some(START.to_vec()));
    // Before it has been still long enough the drifted points themselves define the line, which
    // passes through the estimate: no correction.
    assert!((elbow[100] - drifted).abs() < 1e-12, "{}", elbow[100]);
}

#[test]
fn an_exact_elbow_estimate_is_left_where_it_is() {
    let samples = reach();
    let mut p = params();
    p.armax_lag_s = 0.0;
    let h = run(p, &samples, |k| samples[k][2]);
    let elbow = h.output_channel("elbow", 0).unwrap();
    let arm = ArmGeometry::default();
    for k in 0..2000 {
        if (500..700).contains(&k) {
            // Movement onset: until q̇1 passes `still_rate_rad_s` the corrector still sees rest and pulls
            // towards the start point, by k times the few millimetres the hand has moved.
            let (p, q) = (
                arm.wrist(samples[k][0], elbow[k]),
                arm.wrist(samples[k][0], samples[k][2]),
            );
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
            assert!(d < 0.004, "tick {k}: {d} m");
        } else {
            assert!(
                (elbow[k] - samples[k][2]).abs() < 1e-6,
                "tick {k}: {} vs {}",
                elbow[k],
                samples[k][2]
            );
        }
    }
}

#[test]
fn a_lagging_estimate_is_corrected_by_the_line_of_the_time_aligned_points() {
    // The ARMAX estimate is the true elbow 100 ms late; the corrector pairs it with q1 of 100 ms ago,
    // so its points lie on the true line, and the law's point at the current q1 is the true hand:
    // the correction removes the fraction k of the lag's error.
    let samples = reach();
    let lagged = |k: usize| samples[k.saturating_sub(100)][2];
    let h = run(params(), &samples, lagged);
    let arm = ArmGeometry::default();
    let elbow = h.output_channel("elbow", 0).unwrap();
    let line = h.output("line").unwrap();
    let theta = (TARGET[1] - START[1]).atan2(TARGET[0] - START[0]);
    let (mut raw, mut corrected) = (0.0, 0.0);
    for k in 950..1500 {
        assert_eq!(line[k].1[1], 1.0, "line trusted at tick {k}");
        assert!(
            (line[k].1[0] - theta).abs() < 1e-9,
            "tick {k}: θ {}",
            line[k].1[0]
        );
        let truth = arm.wrist(samples[k][0], samples[k][2]);
        let d = |q2: f64| {
            let p = arm.wrist(samples[k][0], q2);
            ((p[0] - truth[0]).powi(2) + (p[1] - truth[1]).powi(2)).sqrt()
        };
        raw += d(lagged(k));
        corrected += d(elbow[k]);
    }
    let ratio = corrected / raw;
    assert!((ratio - 0.5).abs() < 0.02, "corrected/raw = {ratio}");
}

#[test]
fn holding_at_the_target_is_still_but_not_rest() {
    let samples = reach();
    let h = run(params(), &samples, |k| samples[k][2]);
    let state = h.output_channel("state", 0).unwrap();
    assert_eq!(state[300], 0.0);
    assert_eq!(state[1000], 1.0);
    assert_eq!(state[1999], 2.0);
}

#[test]
fn a_gain_outside_zero_one_is_refused() {
    for k in [0.0, 1.0, 1.5] {
        let mut p = params();
        p.gain = k;
        assert_eq!(
            refusal(p).as_deref(),
            Some("param `gain` k must be in (0, 1) (eq. 19)")
        );
    }
}

#[test]
fn one_ticks_correction_is_bounded() {
    let arm = ArmGeometry::default();
    let [q1, q2] = arm.inverse(START).unwrap();
    let samples = vec![[q1, 0.0, q2]; 300];
    let mut p = params();
    p.max_correction_rad = 0.01;
    let h = run(p, &samples, |_| q2 + 0.4);
    let elbow = h.output_channel("elbow", 0).unwrap();
    assert!(
        (elbow[200] - (q2 + 0.4 - 0.01)).abs() < 1e-12,
        "{}",
        elbow[200]
    );
}

#[test]
fn the_gain_grows_with_the_stretch_the_line_was_fitted_on() {
    // The lagging estimate of the test above, with full gain only after 0.2 m: early in the reach the
    // correction is smaller than k times the error.
    let samples = reach();
    let lagged = |k: usize| samples[k.saturating_sub(100)][2];
    let (mut full, mut grown) = (params(), params());
    grown.full_gain_after_m = 0.2;
    full.full_gain_after_m = 0.0;
    let (hf, hg) = (run(full, &samples, lagged), run(grown, &samples, lagged));
    let (ef, eg) = (
        hf.output_channel("elbow", 0).unwrap(),
        hg.output_channel("elbow", 0).unwrap(),
    );
    let k = 1000;
    assert!(
        (eg[k] - lagged(k)).abs() < (ef[k] - lagged(k)).abs(),
        "tick {k}"
    );
    assert!((eg[k] - lagged(k)).abs() > 0.0);
}

#[test]
fn a_known_line_replaces_the_estimate_at_full_gain_from_the_first_moving_tick() {
    // The estimate is 0.15 rad off throughout, so its own points define a wrong line; given the true
    // line, each moving tick's law point is the true hand and eq. 20 removes about k of the error (the
    // linearisation of f1 about p̂ leaves a little more).
    let samples = reach();
    let off = |k: usize| samples[k][2] + 0.15;
    let theta = (TARGET[1] - START[1]).atan2(TARGET[0] - START[0]);
    let mut p = params();
    p.gain = 0.9;
    p.full_gain_after_m = 0.2;
    let h = run_with_line(p, &samples, off, Some([theta, 1.0]));
    let (elbow, state, line) = (
        h.output_channel("elbow", 0).unwrap(),
        h.output_channel("state", 0).unwrap(),
        h.output("line").unwrap(),
    );
    let first_moving = (300..2000).find(|&k| state[k] == 1.0).unwrap();
    for k in first_moving..1999 {
        assert_eq!(line[k].1, vec![theta, 1.0], "tick {k}");
        let left = (elbow[k] - samples[k][2]).abs() / 0.15;
        assert!(left < 0.16, "tick {k}: {left} of the error left");
    }
}

#[test]
fn on_a_known_line_known_line_gain_replaces_the_gain() {
    // As above with gain 0.5 and known_line_gain 0.9: away from rest the same correction as gain 0.9,
    // at rest gain 0.5 still (the pull to the start point is not on the line), and without a known
    // line the law keeps gain 0.5 throughout.
    let samples = reach();
    let off = |k: usize| samples[k][2] + 0.15;
    let theta = (TARGET[1] - START[1]).atan2(TARGET[0] - START[0]);
    let run = |gain: f64, known_gain: Option<f64>, line: Option<[f64; 2]>| {
        let mut p = params();
        p.gain = gain;
        p.known_line_gain = known_gain;
        let h = run_with_line(p, &samples, off, line);
        (
            h.output_channel("elbow", 0).unwrap(),
            h.output_channel("state", 0).unwrap(),
        )
    };
    // The elbow at the ticks at rest (state 0) and away from it, in order.
    let split = |(elbow, state): (Vec<f64>, Vec<f64>)| {
        assert_eq!(elbow.len(), state.len());
        let pick = |rest: bool| {
            elbow
                .iter()
                .zip(&state)
                .filter(|(_, s)| (**s == 0.0) == rest)
                .map(|(e, _)| *e)
                .collect::<Vec<f64>>()
        };
        (pick(true), pick(false), state.clone())
    };
    let known = Some([theta, 1.0]);
    let (rest, away, state) = split(run(0.5, Some(0.9), known));
    let (_, away_09, state_09) = split(run(0.9, None, known));
    let (rest_05, away_05, state_05) = split(run(0.5, None, known));
    assert_eq!(state, state_09);
    assert_eq!(state, state_05);
    assert!(
        rest.len() > 100 && away.len() > 1000,
        "{} ticks at rest, {} away",
        rest.len(),
        away.len()
    );
    assert_eq!(away, away_09);
    assert_eq!(rest, rest_05);
    assert_ne!(away, away_05);
    assert_eq!(run(0.5, Some(0.9), None), run(0.5, None, None));
    for k in ["0.0", "1.0", "nan"] {
        let err = Harness::from_toml::<MotionLawCorrector>(
            &format!("start_m = [0.32, 0.24]\nknown_line_gain = {k}"),
            Rate::hz(1000).unwrap(),
        )
        .err()
        .unwrap()
        .to_string();
        assert_eq!(
            err, "param `known_line_gain` k must be in (0, 1) (eq. 19)",
            "{k}"
        );
    }
}

#[test]
fn a_known_line_flagged_unknown_is_ignored() {
    let samples = reach();
    let off = |k: usize| samples[k][2] + 0.15;
    let with_flag = |flag: f64| {
        run_with_line(params(), &samples, off, Some([1.0, flag]))
            .output_channel("elbow", 0)
            .unwrap()
    };
    assert_eq!(
        with_flag(0.0),
        run(params(), &samples, off)
            .output_channel("elbow", 0)
            .unwrap()
    );
    assert_ne!(with_flag(1.0), with_flag(0.0));
}

#[test]
fn once_still_the_rate_must_reach_the_moving_threshold_to_leave() {
    // At the rest posture with a rate that wanders between the two thresholds after settling: rest
    // holds until the rate reaches `moving_rate_rad_s`.
    let arm = ArmGeometry::default();
    let [q1, q2] = arm.inverse(START).unwrap();
    let mut samples = vec![[q1, 0.0, q2]; 600];
    for (k, s) in samples.iter_mut().enumerate().skip(200) {
        s[1] = if k < 500 {
            0.12 + 0.1 * ((k % 7) as f64 / 7.0)
        } else {
            0.35
        };
    }
    let mut p = params();
    p.still_rate_rad_s = 0.1;
    p.moving_rate_rad_s = 0.3;
    let state = run(p, &samples, |_| q2).output_channel("state", 0).unwrap();
    assert!(state[150..500].iter().all(|&s| s == 0.0), "rest throughout");
    assert_eq!(state[500], 1.0, "moving once the rate reaches 0.3 rad/s");
}

#[test]
fn a_moving_threshold_below_the_still_one_is_refused() {
    let mut p = params();
    p.still_rate_rad_s = 0.2;
    p.moving_rate_rad_s = 0.1;
    let err = refusal(p).unwrap();
    assert!(
        err.starts_with("param `moving_rate_rad_s` must be at least `still_rate_rad_s`"),
        "{err}"
    );
}

/// The error `p` is refused with, if it is.
fn refusal(p: MotionLawParams) -> Option<String> {
    Harness::new::<MotionLawCorrector>(p, Rate::hz(1000).unwrap())
        .err()
        .map(|e| e.to_string())
}

/// `params()` with the numeric param at dotted path `key` set to `v`.
fn with(key: &str, v: f64) -> MotionLawParams {
    let mut p = params();
    match key {
        "arm.upper_arm_m" => p.arm.upper_arm_m = v,
        "arm.forearm_m" => p.arm.forearm_m = v,
        "arm.hand_m" => p.arm.hand_m = v,
        "arm.acromion_m[0]" => p.arm.acromion_m[0] = v,
        "arm.acromion_m[1]" => p.arm.acromion_m[1] = v,
        "start_m[0]" => p.start_m[0] = v,
        "start_m[1]" => p.start_m[1] = v,
        "gain" => p.gain = v,
        "armax_lag_s" => p.armax_lag_s = v,
        "still_rate_rad_s" => p.still_rate_rad_s = v,
        "still_s" => p.still_s = v,
        "moving_rate_rad_s" => p.moving_rate_rad_s = v,
        "rest_tolerance_rad" => p.rest_tolerance_rad = v,
        "min_line_m" => p.min_line_m = v,
        "full_gain_after_m" => p.full_gain_after_m = v,
        "max_correction_rad" => p.max_correction_rad = v,
        _ => panic!("no numeric param `{key}`"),
    }
    p
}

const NUMERIC_PARAMS: [&str; 16] = [
    "arm.upper_arm_m",
    "arm.forearm_m",
    "arm.hand_m",
    "arm.acromion_m[0]",
    "arm.acromion_m[1]",
    "start_m[0]",
    "start_m[1]",
    "gain",
    "armax_lag_s",
    "still_rate_rad_s",
    "still_s",
    "moving_rate_rad_s",
    "rest_tolerance_rad",
    "min_line_m",
    "full_gain_after_m",
    "max_correction_rad",
];

#[test]
fn each_threshold_is_refused_at_its_own_key() {
    let not_negative = |key: &str| format!("param `{key}` must be finite and not negative");
    let lag = "param `armax_lag_s` must be finite, not negative and at most 10 s (the component \
               keeps q1 of that long)";
    let still = "param `still_s` must be finite, not negative and at most 86400 s (one day)";
    let correction =
        "param `max_correction_rad` must be positive and finite (it bounds one tick's correction)";
    for (key, v, want) in [
        ("max_correction_rad", -1.0, correction.to_string()),
        ("max_correction_rad", 0.0, correction.to_string()),
        ("max_correction_rad", f64::NAN, correction.to_string()),
        ("max_correction_rad", f64::INFINITY, correction.to_string()),
        ("armax_lag_s", 1e308, lag.to_string()),
        ("armax_lag_s", 10.001, lag.to_string()),
        ("armax_lag_s", -0.1, lag.to_string()),
        ("armax_lag_s", f64::NAN, lag.to_string()),
        ("still_s", 1e308, still.to_string()),
        ("still_s", -1.0, still.to_string()),
        ("still_rate_rad_s", -1.0, not_negative("still_rate_rad_s")),
        (
            "still_rate_rad_s",
            f64::NAN,
            not_negative("still_rate_rad_s"),
        ),
        (
            "rest_tolerance_rad",
            f64::NAN,
            not_negative("rest_tolerance_rad"),
        ),
        (
            "rest_tolerance_rad",
            -0.05,
            not_negative("rest_tolerance_rad"),
        ),
        ("min_line_m", f64::INFINITY, not_negative("min_line_m")),
        ("min_line_m", -0.03, not_negative("min_line_m")),
        ("full_gain_after_m", -0.2, not_negative("full_gain_after_m")),
        (
            "full_gain_after_m",
            f64::NAN,
            not_negative("full_gain_after_m"),
        ),
        (
            "moving_rate_rad_s",
            f64::INFINITY,
            "param `moving_rate_rad_s` must be finite".into(),
        ),
        (
            "gain",
            f64::NAN,
            "param `gain` k must be in (0, 1) (eq. 19)".into(),
        ),
    ] {
        assert_eq!(refusal(with(key, v)), Some(want), "{key} = {v}");
    }
}

#[test]
fn a_lag_of_ten_seconds_and_a_day_of_stillness_are_accepted() {
    let mut p = params();
    p.armax_lag_s = MAX_ARMAX_LAG_S;
    p.still_s = MAX_STILL_S;
    let samples = reach();
    let h = run(p, &samples[..300], |k| samples[k][2]);
    // Never still for a day: moving throughout, the line not yet trusted, the estimate passed on.
    let state = h.output_channel("state", 0).unwrap();
    assert!(state.iter().all(|&s| s == 1.0));
    let elbow = h.output_channel("elbow", 0).unwrap();
    assert!((0..300).all(|k| elbow[k] == samples[k][2]));
}

#[test]
fn hostile_numbers_in_every_numeric_param_are_refused_at_its_key_or_run() {
    let samples = reach();
    let hostile = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1.0,
        0.0,
        1e308,
        -1e308,
    ];
    for key in NUMERIC_PARAMS {
        // `arm.upper_arm_m` is reported at `arm`, `start_m[1]` at `start_m`. Two checks tie
        // params together: an arm that cannot reach the start is reported at `start_m`, a still
        // rate above the moving one at `moving_rate_rad_s`.
        let top = key.split(['.', '[']).next().unwrap();
        let keys: &[&str] = match top {
            "arm" => &["arm", "start_m"],
            "still_rate_rad_s" => &["still_rate_rad_s", "moving_rate_rad_s"],
            _ => &[top],
        };
        for v in hostile {
            match refusal(with(key, v)) {
                Some(err) => assert!(
                    keys.iter()
                        .any(|k| err.starts_with(&format!("param `{k}` "))),
                    "{key} = {v}: {err}"
                ),
                None => {
                    let mut h =
                        Harness::new::<MotionLawCorrector>(with(key, v), Rate::hz(1000).unwrap())
                            .unwrap();
                    let r = Rate::hz(1000).unwrap();
                    for (k, s) in samples.iter().enumerate().step_by(7).take(100) {
                        let t = r.tick_time(k as u64);
                        h.feed("shoulder", t, &[s[0]]).unwrap();
                        h.feed("shoulder_rate", t, &[s[1]]).unwrap();
                        h.feed("elbow", t, &[s[2]]).unwrap();
                    }
                    h.run_ticks(700)
                        .unwrap_or_else(|e| panic!("{key} = {v}: {e}"));
                }
            }
        }
    }
}
