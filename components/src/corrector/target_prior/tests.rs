use super::*;
use myoflow_engine::{Harness, Rate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const HZ: u64 = 100;
const START: P2 = [0.32, 0.24];
/// The paper's targets T1–T5 as `source.simulated_arm_subject` places them.
const TARGETS: [P2; 5] = [
    [0.56, 0.24],
    [0.50, 0.06],
    [0.43, 0.40],
    [0.60, 0.16],
    [0.40, -0.02],
];

fn params() -> TargetPriorParams {
    TargetPriorParams {
        start_m: START,
        targets_m: TARGETS.to_vec(),
        hand_error_m: hand_error(),
        none_prior: none_prior(),
        confidence: confidence(),
        release: release(),
        min_distance_m: min_distance(),
    }
}

/// One movement as the prior sees it at 100 Hz: `rest` ticks at the start (state 0) with the hand
/// estimate at `start + offset`, then the hand going in a straight line to `start + s_end·(to − start)`
/// over `ticks` ticks (state 1), plus the offset and white noise of `noise_m` per axis.
struct Reach {
    to: P2,
    s_end: f64,
    offset: P2,
    noise_m: f64,
}

const REST: usize = 20;
const TICKS: usize = 100;

fn run(reach: &Reach, seed: u64) -> Harness {
    let rate = Rate::hz(HZ).unwrap();
    let mut h = Harness::new::<TargetPrior>(params(), rate).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut noise = || {
        reach.noise_m * {
            let z: f64 = StandardNormal.sample(&mut rng);
            z
        }
    };
    let mut hands = Vec::new();
    let mut states = Vec::new();
    for k in 0..REST + TICKS {
        let s = reach.s_end * (k.saturating_sub(REST) as f64 / TICKS as f64);
        let p = [
            START[0] + s * (reach.to[0] - START[0]) + reach.offset[0],
            START[1] + s * (reach.to[1] - START[1]) + reach.offset[1],
        ];
        // Noise only while moving: at rest the offset is what the prior measures.
        let n = if k < REST {
            [0.0; 2]
        } else {
            [noise(), noise()]
        };
        hands.push([p[0] + n[0], p[1] + n[1]]);
        states.push(if k < REST { 0.0 } else { 1.0 });
    }
    h.feed_rows("hand", rate, &hands).unwrap();
    h.feed_series("state", rate, &states).unwrap();
    h.run_ticks((REST + TICKS) as u64).unwrap();
    h
}

fn theta(to: P2) -> f64 {
    (to[1] - START[1]).atan2(to[0] - START[0])
}

#[test]
fn a_partial_reach_to_each_target_chooses_that_target_and_never_another() {
    // 85 % of the way, the estimate 5 mm noisy and 3 cm off at rest: every target is chosen, its line
    // published, and no other target's line is ever published on the way.
    for (i, &to) in TARGETS.iter().enumerate() {
        for seed in 1..=3 {
            let h = run(
                &Reach {
                    to,
                    s_end: 0.85,
                    offset: [0.03, -0.02],
                    noise_m: 0.005,
                },
                seed,
            );
            let chosen = h.output_channel("target", 0).unwrap();
            assert_eq!(
                *chosen.last().unwrap(),
                i as f64 + 1.0,
                "T{} seed {seed}",
                i + 1
            );
            assert!(
                chosen.iter().all(|&c| c == 0.0 || c == i as f64 + 1.0),
                "T{} seed {seed}: {chosen:?}",
                i + 1
            );
            let line = h.last("line").unwrap().unwrap();
            assert_eq!(line, vec![theta(to), 1.0]);
        }
    }
}

#[test]
fn a_target_far_from_the_others_is_chosen_within_the_first_half_of_its_reach() {
    // T3 (55° from the start) and T5 (−73°) have no neighbour within 28°.
    for (i, to) in [(3, TARGETS[2]), (5, TARGETS[4])] {
        let h = run(
            &Reach {
                to,
                s_end: 0.5,
                offset: [0.0; 2],
                noise_m: 0.005,
            },
            1,
        );
        assert_eq!(h.last("target").unwrap().unwrap(), vec![i as f64]);
    }
}

#[test]
fn nothing_is_inferred_before_the_hand_is_min_distance_from_the_start() {
    // 4 cm towards T3: below the 5 cm the posterior stays the prior, so no line.
    let h = run(
        &Reach {
            to: TARGETS[2],
            s_end: 0.04 / 0.194,
            offset: [0.0; 2],
            noise_m: 0.0,
        },
        1,
    );
    let post = h.last("posterior").unwrap().unwrap();
    for p in &post[..5] {
        assert!((p - 0.16).abs() < 1e-12);
    }
    assert!((post[5] - 0.2).abs() < 1e-12);
    assert_eq!(h.last("line").unwrap().unwrap(), vec![0.0, 0.0]);
}

#[test]
fn a_reach_to_a_target_outside_the_set_publishes_no_line() {
    // A target 28° from T1 and from T3 (the widest gap of the set), reached all the way: "none of
    // these" wins, so the motion law keeps its own line estimate (the paper's behaviour).
    let unknown = [
        0.32 + 0.25 * 28f64.to_radians().cos(),
        0.24 + 0.25 * 28f64.to_radians().sin(),
    ];
    for seed in 1..=3 {
        let h = run(
            &Reach {
                to: unknown,
                s_end: 1.0,
                offset: [0.0; 2],
                noise_m: 0.005,
            },
            seed,
        );
        assert!(h
            .output_channel("line", 1)
            .unwrap()
            .iter()
            .all(|&f| f == 0.0));
        let post = h.last("posterior").unwrap().unwrap();
        assert!(post[5] > 0.9, "seed {seed}: {post:?}");
    }
}

#[test]
fn a_reach_between_two_neighbouring_targets_publishes_no_line() {
    // Halfway in angle between T1 (0°) and T4 (−16°), as far as T4: the posterior splits between
    // them and neither reaches the confidence.
    let half = 0.5 * (theta(TARGETS[0]) + theta(TARGETS[3]));
    let between = [0.32 + 0.29 * half.cos(), 0.24 + 0.29 * half.sin()];
    for seed in 1..=3 {
        let h = run(
            &Reach {
                to: between,
                s_end: 1.0,
                offset: [0.0; 2],
                noise_m: 0.005,
            },
            seed,
        );
        assert!(
            h.output_channel("line", 1)
                .unwrap()
                .iter()
                .all(|&f| f == 0.0),
            "seed {seed}"
        );
        let post = h.last("posterior").unwrap().unwrap();
        assert!(
            post[0] + post[3] > 0.5 && post[0].max(post[3]) < 0.9,
            "seed {seed}: {post:?}"
        );
    }
}

#[test]
fn the_posterior_is_normalised_and_returns_to_the_prior_at_rest() {
    let rate = Rate::hz(HZ).unwrap();
    let mut h = Harness::new::<TargetPrior>(params(), rate).unwrap();
    let p = |s: f64| [START[0] + s * 0.11, START[1] + s * 0.16];
    let hands: Vec<P2> = (0..30)
        .map(|k| p(if k < 20 { k as f64 / 20.0 } else { 0.0 }))
        .collect();
    let states: Vec<f64> = (0..30).map(|k| if k < 20 { 1.0 } else { 0.0 }).collect();
    h.feed_rows("hand", rate, &hands).unwrap();
    h.feed_series("state", rate, &states).unwrap();
    h.run_ticks(30).unwrap();
    let all = h.output("posterior").unwrap();
    for (_, post) in &all {
        assert!((post.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
    assert_eq!(all[19].1.iter().cloned().fold(0.0, f64::max), all[19].1[2]);
    let prior = [0.16, 0.16, 0.16, 0.16, 0.16, 0.2];
    assert!(
        all[29]
            .1
            .iter()
            .zip(prior)
            .all(|(p, q)| (p - q).abs() < 1e-15),
        "{:?}",
        all[29].1
    );
    assert_eq!(h.last("target").unwrap().unwrap(), vec![0.0]);
}

#[test]
fn params_that_cannot_make_a_posterior_are_refused_at_their_key() {
    let refused = |extra: &str| {
        let toml = format!("start_m = [0.32, 0.24]\ntargets_m = [[0.56, 0.24]]\n{extra}");
        Harness::from_toml::<TargetPrior>(&toml, Rate::hz(HZ).unwrap())
            .err()
            .map(|e| e.to_string())
    };
    assert!(refused("").is_none());
    assert_eq!(
        refused("none_prior = 1.0").as_deref(),
        Some("param `none_prior` must be strictly between 0 and 1")
    );
    assert_eq!(
        refused("hand_error_m = 0.0").as_deref(),
        Some("param `hand_error_m` must be positive and finite")
    );
    assert_eq!(
        refused("release = 0.95").as_deref(),
        Some("param `release` must be between 0 and `confidence` (a line is withdrawn below it)")
    );
    let at_start = Harness::from_toml::<TargetPrior>(
        "start_m = [0.32, 0.24]\ntargets_m = [[0.56, 0.24], [0.33, 0.24]]",
        Rate::hz(HZ).unwrap(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        at_start.starts_with("param `targets_m[1]` must be finite and at least"),
        "{at_start}"
    );
    let none = Harness::from_toml::<TargetPrior>(
        "start_m = [0.32, 0.24]\ntargets_m = []",
        Rate::hz(HZ).unwrap(),
    )
    .err()
    .unwrap()
    .to_string();
    assert_eq!(none, "param `targets_m` must list 1 to 256 targets");
}
