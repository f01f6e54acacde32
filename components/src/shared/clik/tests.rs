//! The loop of eq. 15 on the shipped model (`graphs/models/biomimetic.toml`): convergence to
//! footnote 5's tolerance on poses the model never saw, the null-space term's invisibility to the
//! task, the objectives' gradients against finite differences, the limits.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::objective::*;
use super::*;
use crate::shared::bayes::density::TreeDensity;
use crate::shared::bayes::model::BiomimeticModel;
use crate::shared::bayes::sample::sample_pose;
use crate::shared::kinematics::pa10::{JOINT_LIMITS_RAD, JOINT_SPEED_LIMITS_RAD_S};
use crate::shared::kinematics::pa10_arm5::pose;

const MODEL: &str = include_str!("../../../../graphs/models/biomimetic.toml");

fn model() -> BiomimeticModel {
    BiomimeticModel::from_toml_str(MODEL, Path::new("biomimetic.toml")).unwrap()
}

pub(crate) fn settings() -> ClikSettings {
    let mut limits = [0.0; 5];
    limits.copy_from_slice(&JOINT_LIMITS_RAD[..5]);
    let mut speeds = [0.0; 5];
    speeds.copy_from_slice(&JOINT_SPEED_LIMITS_RAD_S[..5]);
    ClikSettings {
        gains_per_s: [250.0; 4],
        null_space_gain: 0.5,
        dt_s: 0.002,
        max_step_m: 0.005,
        max_step_rad: 0.02,
        max_null_space_rad_s: 0.5,
        tolerance_m: 0.001,
        tolerance_rad: 1f64.to_radians(),
        singular_threshold: 0.02,
        max_damping: 0.05,
        joint_limits_rad: limits,
        speed_limits_rad_s: speeds,
        limit_margin_rad: 0.02,
    }
}

fn classic() -> ClassicObjective {
    let mut limits = [0.0; 5];
    limits.copy_from_slice(&JOINT_LIMITS_RAD[..5]);
    ClassicObjective {
        joint_limit_weight: 1.0,
        joint_limits_rad: limits,
    }
}

/// Human poses drawn from the model (ancestral sampling), rad, kept inside the PA-10's limits.
fn human_poses(n: usize, seed: u64) -> Vec<Joints5> {
    let m = model();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let mut q = [0.0; 5];
        sample_pose(&m, &mut rng, &mut q);
        let q = q.map(f64::to_radians);
        if q.iter()
            .zip(&JOINT_LIMITS_RAD)
            .all(|(v, l)| v.abs() < l - 0.05)
            && q[3] > 0.3
        {
            out.push(q);
        }
    }
    out
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn both_methods_reach_held_out_poses_within_a_millimetre_and_a_degree() {
    let clik = Clik::new(settings());
    let poses = human_poses(12, 7);
    let mut bio = BiomimeticObjective::new(&model(), BiomimeticScalar::LogDensity).unwrap();
    let mut cla = classic();
    let start = poses[0];
    for target_q in &poses[1..] {
        let target = pose(target_q);
        let a = clik.solve(&start, &target, &mut bio, 5000);
        let b = clik.solve(&start, &target, &mut cla, 5000);
        for s in [a, b] {
            assert!(s.converged, "{target_q:?}: {s:?}");
            let p = pose(&s.q);
            for k in 0..3 {
                assert!((p[k] - target[k]).abs() <= 0.001);
            }
            assert!(wrap_angle(p[3] - target[3]).abs() <= 1f64.to_radians());
            assert!(s.loops > 0);
        }
    }
}

#[test]
fn the_null_space_term_moves_no_task_coordinate() {
    let clik = Clik::new(settings());
    let mut bio = BiomimeticObjective::new(&model(), BiomimeticScalar::LogDensity).unwrap();
    for q in human_poses(20, 3) {
        let step = clik.velocity(&q, &pose(&q), &mut bio).unwrap();
        let (_, j) = pose_and_jacobian(&q);
        let n = Vector5::from(step.null_space);
        assert!(
            norm(&step.null_space) > 1e-6,
            "a null-space motion to test: {q:?}"
        );
        let task = j * n;
        assert!(
            task.norm() <= 1e-14 * n.norm().max(1.0),
            "{q:?}: J·(I − J⁺J)q̇_d = {task:?}"
        );
    }
}

#[test]
fn the_biomimetic_objectives_gradients_match_central_differences() {
    for scalar in [BiomimeticScalar::LogDensity, BiomimeticScalar::SumG] {
        let mut bio = BiomimeticObjective::new(&model(), scalar).unwrap();
        for q in human_poses(10, 11) {
            let mut grad = [0.0; 5];
            bio.evaluate(&q, &mut grad);
            let h = 1e-6;
            for i in 0..5 {
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let mut scratch = [0.0; 5];
                let fd =
                    (bio.evaluate(&qp, &mut scratch) - bio.evaluate(&qm, &mut scratch)) / (2.0 * h);
                assert!(
                    (grad[i] - fd).abs() <= 1e-5 * fd.abs().max(1e-3),
                    "{scalar:?} {q:?} joint {i}: {} vs {fd}",
                    grad[i]
                );
            }
        }
    }
}

#[test]
fn the_classic_objectives_gradient_matches_central_differences() {
    let mut cla = classic();
    for q in human_poses(10, 5) {
        let mut grad = [0.0; 5];
        cla.evaluate(&q, &mut grad);
        let h = 1e-5;
        for i in 0..5 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let mut s = [0.0; 5];
            let fd = (cla.evaluate(&qp, &mut s) - cla.evaluate(&qm, &mut s)) / (2.0 * h);
            assert!(
                (grad[i] - fd).abs() <= 1e-6,
                "{q:?} joint {i}: {} vs {fd}",
                grad[i]
            );
        }
    }
}

#[test]
fn holding_a_pose_the_biomimetic_loop_climbs_the_log_density_and_keeps_the_pose() {
    let clik = Clik::new(settings());
    let mut bio = BiomimeticObjective::new(&model(), BiomimeticScalar::LogDensity).unwrap();
    // A reachable pose approached from an unhuman configuration (the upper arm turned far in).
    let q0 = [0.4, 0.9, -1.5, 1.2, 1.0];
    let target = pose(&q0);
    let mut q = q0;
    let mut scratch = [0.0; 5];
    let g0 = bio.evaluate(&q, &mut scratch);
    // 600 loops (1.2 s at 500 Hz): this self-motion reaches the roll's singular set (the forearm
    // frame's x axis vertical) after about 750, where the roll of eq. 36 is lost (see the module doc).
    for _ in 0..600 {
        let step = clik.velocity(&q, &target, &mut bio).unwrap();
        assert!(step.converged, "{:?}", step.error);
        for (qi, vi) in q.iter_mut().zip(step.velocity) {
            *qi += clik.settings.dt_s * vi;
        }
    }
    let g1 = bio.evaluate(&q, &mut scratch);
    assert!(g1 > g0 + 5.0, "ln p {g0} → {g1}");
    let step = clik.velocity(&q, &target, &mut bio).unwrap();
    assert!(step.converged, "{:?}", step.error);
    assert!(
        norm(&[q[2] - q0[2]]) > 0.1,
        "the configuration moved: {q:?}"
    );
}

#[test]
fn the_log_density_is_the_sum_of_the_log_g_and_sum_g_their_sum() {
    let m = model();
    let mut ld = BiomimeticObjective::new(&m, BiomimeticScalar::LogDensity).unwrap();
    let mut sg = BiomimeticObjective::new(&m, BiomimeticScalar::SumG).unwrap();
    let density = TreeDensity::new(&m);
    let mut e = density.evaluation();
    let q = human_poses(1, 2)[0];
    density.evaluate(&q.map(f64::to_degrees), &mut e).unwrap();
    let mut s = [0.0; 5];
    assert_eq!(ld.evaluate(&q, &mut s), e.log_g.iter().sum::<f64>());
    assert_eq!(sg.evaluate(&q, &mut s), e.g.iter().sum::<f64>());
}

#[test]
fn speed_and_angle_limits_hold() {
    let mut s = settings();
    s.speed_limits_rad_s = [0.1; 5];
    let clik = Clik::new(s);
    let q = [0.3, 0.8, 0.2, 1.0, 0.1];
    let far = [0.3, -0.5, 0.2, 0.0];
    let step = clik.velocity(&q, &far, &mut NoObjective).unwrap();
    assert!(step.speed_scale < 1.0);
    assert!(step.velocity.iter().all(|v| v.abs() <= 0.1 + 1e-15));
    // A joint at its limit (less the margin) is not driven past it.
    let mut at = q;
    at[1] = JOINT_LIMITS_RAD[1] - s.limit_margin_rad;
    let step = clik
        .velocity(&at, &[0.9, 0.0, 0.3, 0.0], &mut NoObjective)
        .unwrap();
    assert!(at[1] + s.dt_s * step.velocity[1] <= at[1] + 1e-15);
}

#[test]
fn non_finite_input_gives_no_loop() {
    let clik = Clik::new(settings());
    let q = [0.3, 0.8, 0.2, 1.0, 0.1];
    assert!(clik
        .velocity(&q, &[f64::NAN, 0.0, 0.0, 0.0], &mut NoObjective)
        .is_none());
    assert!(clik
        .velocity(&[f64::INFINITY; 5], &pose(&q), &mut NoObjective)
        .is_none());
}

#[test]
fn far_from_the_human_data_the_log_density_stays_finite_where_the_sum_of_g_does_not() {
    // The justification of G = ln p (objective.rs, point 3): far from the data Σ gᵢ is of no use to
    // the null space, while ln p and its gradient stay finite.
    let m = model();
    let mut ld = BiomimeticObjective::new(&m, BiomimeticScalar::LogDensity).unwrap();
    let mut sg = BiomimeticObjective::new(&m, BiomimeticScalar::SumG).unwrap();
    let far = [20.0; 5]; // rad, about 1146° on every joint
    let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
    let (l, g) = (ld.evaluate(&far, &mut a), sg.evaluate(&far, &mut b));
    // gᵢ is a ratio of two separately fitted mixtures (eq. 9): in the tails it is unbounded, and
    // Σ gᵢ and its gradient are not finite here (the loop would refuse the tick); ln p is finite.
    assert!(
        !(g.is_finite() && b.iter().all(|v| v.is_finite())),
        "{g} {b:?}"
    );
    assert!(
        l.is_finite() && a.iter().all(|v| v.is_finite()),
        "{l} {a:?}"
    );
}
