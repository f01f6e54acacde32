//! The cost of the biomimetic and the classic inverse kinematics (Artemiadis, Katsiaris &
//! Kyriakopoulos, eq. 15) on the PA-10's five joints:
//!
//!     cargo bench -p myoflow-components --bench biomimetic_clik
//!
//! - `iteration/<method>`: one loop (pose and 4 × 5 Jacobian, the SVD, the damped pseudo-inverse,
//!   the null-space projector, the objective's gradient, the limits) at a human-like pose;
//! - `path_of_420_poses/<method>` (÷ 420 for one pose): each pose solved to 1 mm / 1° from the previous solution, along a smooth 60 Hz
//!   path through poses drawn from the shipped model (what `clik.mode = "per_pose"` does per
//!   tracker sample); the mean loops per pose are printed beside it.
//!
//! The objective is ln p of `graphs/models/biomimetic.toml` (biomimetic) and manipulability plus
//! joint-limit distance (classic, its manipulability gradient by central differences: ten extra
//! Jacobians per loop).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use myoflow_components::shared::bayes::model::BiomimeticModel;
use myoflow_components::shared::bayes::sample::sample_pose;
use myoflow_components::shared::clik::objective::{
    BiomimeticObjective, BiomimeticScalar, ClassicObjective, Objective,
};
use myoflow_components::shared::clik::{Clik, ClikSettings};
use myoflow_components::shared::kinematics::pa10::{JOINT_LIMITS_RAD, JOINT_SPEED_LIMITS_RAD_S};
use myoflow_components::shared::kinematics::pa10_arm5::{pose, Joints5, Pose4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn settings() -> ClikSettings {
    let mut limits = [0.0; 5];
    limits.copy_from_slice(&JOINT_LIMITS_RAD[..5]);
    let mut speeds = [0.0; 5];
    speeds.copy_from_slice(&JOINT_SPEED_LIMITS_RAD_S[..5]);
    ClikSettings {
        gains_per_s: [250.0; 4],
        null_space_gain: 0.5,
        dt_s: 0.002,
        tolerance_m: 0.001,
        tolerance_rad: 1f64.to_radians(),
        max_step_m: 0.005,
        max_step_rad: 0.02,
        max_null_space_rad_s: 0.5,
        singular_threshold: 0.02,
        max_damping: 0.05,
        joint_limits_rad: limits,
        speed_limits_rad_s: speeds,
        limit_margin_rad: 0.02,
    }
}

fn model() -> BiomimeticModel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../graphs/models/biomimetic.toml");
    BiomimeticModel::load(&path).expect("the shipped model")
}

/// A 60 Hz path (targets) through 8 poses drawn from the model, 1 s apart, and its first joints.
fn path(model: &BiomimeticModel) -> (Joints5, Vec<Pose4>) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut keys = Vec::new();
    while keys.len() < 8 {
        let mut q = [0.0; 5];
        sample_pose(model, &mut rng, &mut q);
        let q = q.map(f64::to_radians);
        if q.iter()
            .zip(&JOINT_LIMITS_RAD)
            .all(|(v, l)| v.abs() < l - 0.05)
            && q[3] > 0.3
        {
            keys.push(q);
        }
    }
    let mut targets = Vec::new();
    for w in keys.windows(2) {
        for k in 0..60 {
            let s = k as f64 / 60.0;
            let q: Joints5 = [0, 1, 2, 3, 4].map(|j| w[0][j] + s * (w[1][j] - w[0][j]));
            targets.push(pose(&q));
        }
    }
    (keys[0], targets)
}

fn solve_path<O: Objective>(
    clik: &Clik,
    start: Joints5,
    targets: &[Pose4],
    o: &mut O,
) -> (u64, u64) {
    let mut q = start;
    let (mut loops, mut converged) = (0, 0);
    for t in targets {
        let s = clik.solve(&q, t, o, 1000);
        q = s.q;
        if s.converged {
            loops += u64::from(s.loops);
            converged += 1;
        }
    }
    (loops, converged)
}

fn bench(c: &mut Criterion) {
    let m = model();
    let clik = Clik::new(settings());
    let (start, targets) = path(&m);
    let mut bio = BiomimeticObjective::new(&m, BiomimeticScalar::LogDensity).unwrap();
    let mut classic = ClassicObjective {
        joint_limit_weight: 1.0,
        joint_limits_rad: settings().joint_limits_rad,
    };
    let target = targets[30];
    c.bench_function("iteration/biomimetic", |b| {
        b.iter(|| clik.velocity(black_box(&start), black_box(&target), &mut bio))
    });
    c.bench_function("iteration/classic", |b| {
        b.iter(|| clik.velocity(black_box(&start), black_box(&target), &mut classic))
    });
    for (name, loops) in [
        ("biomimetic", solve_path(&clik, start, &targets, &mut bio)),
        ("classic", solve_path(&clik, start, &targets, &mut classic)),
    ] {
        println!(
            "{name}: {} of {} poses converged, {:.2} loops per converged pose",
            loops.1,
            targets.len(),
            loops.0 as f64 / loops.1.max(1) as f64
        );
    }
    let n = targets.len() as u32;
    c.bench_function("path_of_420_poses/biomimetic", |b| {
        b.iter(|| solve_path(&clik, start, black_box(&targets), &mut bio))
    });
    c.bench_function("path_of_420_poses/classic", |b| {
        b.iter(|| solve_path(&clik, start, black_box(&targets), &mut classic))
    });
    let _ = n;
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
