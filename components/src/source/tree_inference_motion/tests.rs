//! Generation on the shipped model: the root follows the ramp between its quantiles, the other
//! joints are conditional modes, and every generated pose lies inside the training distribution's
//! support (its log density above the 1st percentile of poses drawn from the model).

use std::path::Path;

use myoflow_engine::{BuildEnv, Harness, Rate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::inference::{conditional, quantile};
use super::*;
use crate::shared::bayes::sample::sample_pose;
use crate::shared::scratch::ScratchDir;

const MODEL: &str = include_str!("../../../../graphs/models/biomimetic.toml");

fn model() -> BiomimeticModel {
    BiomimeticModel::from_toml_str(MODEL, Path::new("biomimetic.toml")).unwrap()
}

fn run(seconds: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
    let dir = ScratchDir::new("tree-inference");
    std::fs::write(dir.path().join("arm.toml"), MODEL).unwrap();
    let rate = Rate::hz(60).unwrap();
    let mut env = BuildEnv::standalone("gen", rate, 0);
    env.base_dir = dir.path().to_path_buf();
    let mut h = Harness::from_toml_in::<TreeInferenceMotion>("model = \"arm.toml\"", env).unwrap();
    h.run_ticks(60 * seconds).unwrap();
    let q = h
        .output("joints")
        .unwrap()
        .into_iter()
        .map(|(_, v)| v)
        .collect();
    let ld = h
        .output("log_density")
        .unwrap()
        .into_iter()
        .map(|(_, v)| v[0])
        .collect();
    (q, ld)
}

#[test]
fn generated_poses_stay_inside_the_training_distributions_support() {
    let m = model();
    let density = TreeDensity::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut drawn: Vec<f64> = (0..4000)
        .map(|_| {
            let mut q = [0.0; 5];
            sample_pose(&m, &mut rng, &mut q);
            density.log_density(&q).unwrap()
        })
        .collect();
    drawn.sort_by(f64::total_cmp);
    let p1 = drawn[40];
    let (_, ld) = run(12);
    let lowest = ld.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(
        lowest > p1,
        "lowest generated ln p {lowest} vs the model's 1st percentile {p1}"
    );
}

#[test]
fn the_root_ramps_between_its_quantiles_and_the_others_are_conditional_modes() {
    let m = model();
    let root = m.tree().root();
    let marginal = m.marginal(root).unwrap();
    let (lo, hi) = (quantile(marginal, 0.05), quantile(marginal, 0.95));
    let (q, _) = run(7);
    let deg = |v: f64| v.to_degrees();
    assert!((deg(q[0][root]) - lo).abs() < 1e-9);
    assert!(
        (deg(q[6 * 60][root]) - hi).abs() < 1e-9,
        "after one 6 s ramp"
    );
    let last = &q[q.len() - 1];
    let tree = m.tree();
    for i in 0..5 {
        if let (Some(p), Some(pair)) = (tree.parent(i), m.pair(i)) {
            let c = conditional(pair, deg(last[p]));
            let x = deg(last[i]);
            let h = 1e-3;
            assert!(
                c.log_density(x) >= c.log_density(x + h)
                    && c.log_density(x) >= c.log_density(x - h),
                "joint {i} at a mode"
            );
        }
    }
}

#[test]
fn the_quantile_inverts_a_single_gaussians_cdf() {
    let g = crate::shared::bayes::gmm::Gmm::<1>::from_parameters(vec![1.0], &[[10.0]], &[[[4.0]]])
        .unwrap();
    // Φ⁻¹(0.975) = 1.959964: 10 + 2 × 1.959964.
    assert!((quantile(&g, 0.975) - 13.919928).abs() < 1e-3);
    assert!((quantile(&g, 0.5) - 10.0).abs() < 1e-3);
}
