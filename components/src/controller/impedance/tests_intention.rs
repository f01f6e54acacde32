//! Section 4 (eqs. 8–17): the closed forms against the generic kinematics and dynamics, the
//! gradients against finite differences, the null-space term against the hand wrench.

use super::intention::*;
use super::*;
use crate::shared::dynamics::{RigidBody, SerialChain};
use crate::shared::kinematics::exo7::robot::robot_and_arm_chain;
use crate::shared::kinematics::exo7::{Exo7, SegmentLengths};
use myoflow_engine::{Harness, Rate};
use nalgebra::{Matrix3, Vector3};

fn rate() -> Rate {
    Rate::hz(1000).unwrap()
}

fn defaults() -> ImpedanceParams {
    toml::from_str("").unwrap()
}

fn law(p: &ImpedanceParams) -> ImpedanceLaw {
    ImpedanceLaw::new(settings(p, 1e-3).unwrap())
}

const POSTURES: [[f64; 7]; 3] = [
    [0.5, -0.3, 0.2, 1.2, 0.3, -0.1, 0.05],
    [1.1, 0.4, -0.5, 0.7, -0.6, 0.5, -0.2],
    [0.2, -0.9, 0.8, 1.9, 1.0, -0.8, 0.3],
];
const RATES: [f64; 7] = [0.4, -0.7, 0.3, 0.9, -1.1, 0.6, -0.8];
const ACCELERATIONS: [f64; 7] = [1.5, 0.8, -2.0, 0.5, 3.0, -1.2, 2.2];

fn exo() -> Exo7 {
    Exo7::new(SegmentLengths::de_leva(1.7))
}

fn proposed(extra: &str) -> ImpedanceParams {
    toml::from_str(&format!("redundancy = \"intention\"\n{extra}")).unwrap()
}

/// The robot-and-arm chain of the controller's defaults.
fn robot_and_arm() -> SerialChain<7> {
    let l = SegmentLengths::de_leva(1.7);
    robot_and_arm_chain(&l, 69.6, Vector3::new(0.0, -9.81, 0.0))
}

fn intention_of(p: &ImpedanceParams) -> IntentionSettings {
    settings(p, 1e-3).unwrap().intention.unwrap()
}

/// The chain with only link `keep`'s body (0-based) and no armature: that segment alone.
fn segment_chain(keep: usize) -> SerialChain<7> {
    let full = robot_and_arm();
    let bodies = std::array::from_fn(|j| match j == keep {
        true => full.links[j].body,
        false => RigidBody::MASSLESS,
    });
    exo().chain(&bodies, &[0.0; 7], full.gravity)
}

fn joints(v: [f64; 7]) -> Joints {
    Joints::from(v)
}

#[test]
fn j_e_in_closed_form_and_its_derivatives_match_exo7() {
    let exo = exo();
    for q in POSTURES {
        let q = joints(q);
        let lu = exo.lengths.upper_arm_m;
        let [je, d1, d2] = elbow_jacobian_and_derivatives(q[1], lu);
        assert!((je - exo.elbow_jacobian(&q)).norm() < 1e-14, "{je}");
        let h = 1e-5;
        let at = |dq: f64| {
            let mut p = q;
            p[1] += dq;
            elbow_jacobian_and_derivatives(p[1], lu)
        };
        let fd1 = (at(h)[0] - at(-h)[0]) / (2.0 * h);
        let fd2 = (at(h)[1] - at(-h)[1]) / (2.0 * h);
        assert!((fd1 - d1).norm() < 1e-9 && (fd2 - d2).norm() < 1e-9);
        // And J_e depends on nothing but q₂.
        for k in [0, 2, 3, 4, 5, 6] {
            let mut p = q;
            p[k] += 0.3;
            assert!((exo.elbow_jacobian(&p) - je).norm() < 1e-14, "joint {k}");
        }
    }
}

/// M_e⁻¹ = D Q I_u⁻¹ Qᵀ Dᵀ (eq. 10) is J_e M_ss⁻¹ J_eᵀ with M_ss the shoulder block of the upper arm's
/// own mass matrix; M_w⁻¹ = P I_h⁻¹ Pᵀ (eq. 14) is J_w M_ww⁻¹ J_wᵀ with the hand's wrist block.
#[test]
fn the_desired_accelerations_are_the_segments_task_space_inertias() {
    let s = intention_of(&proposed(""));
    let (upper, hand) = (segment_chain(2), segment_chain(6));
    let f = Vector3::new(0.7, -1.3, 0.4);
    for q in POSTURES {
        let q = joints(q);
        let pose = exo().pose(&q);
        let zero = Joints::zeros();
        let elbow = elbow_cost(&s, &pose, &q, &zero, &zero, &f);
        let m = upper.mass_matrix(&upper.kinematics(&q));
        let mss: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let je = pose.elbow_jacobian();
        let expected = je * mss.try_inverse().unwrap() * je.transpose() * f;
        assert!(
            (elbow.desired - expected).norm() < 1e-10 * expected.norm(),
            "{} vs {expected}",
            elbow.desired
        );
        let wrist = wrist_cost(&s, &pose, &zero, &zero, &f);
        let m = hand.mass_matrix(&hand.kinematics(&q));
        let mww: Matrix3<f64> = m.fixed_view::<3, 3>(4, 4).into_owned();
        let jw = pose.wrist_jacobian();
        let expected = jw * mww.try_inverse().unwrap() * jw.transpose() * f;
        assert!(
            (wrist.desired - expected).norm() < 1e-10 * expected.norm(),
            "{} vs {expected}",
            wrist.desired
        );
    }
}

/// The measured Ẍ is the time derivative of J q̇ along a motion: compare with a difference of
/// Ẋ = J(q(t)) q̇(t) over q(t) = q + q̇t + q̈t²/2.
#[test]
fn the_measured_accelerations_are_the_rates_of_j_e_and_j_w_coordinates() {
    let s = intention_of(&proposed(""));
    let exo = exo();
    let (qd, qdd) = (joints(RATES), joints(ACCELERATIONS));
    let zero3 = Vector3::zeros();
    for q in POSTURES {
        let q = joints(q);
        let pose = exo.pose(&q);
        let elbow = elbow_cost(&s, &pose, &q, &qd, &qdd, &zero3);
        let wrist = wrist_cost(&s, &pose, &qd, &qdd, &zero3);
        let rates = |t: f64| {
            let (qt, qdt) = (q + qd * t + qdd * (t * t / 2.0), qd + qdd * t);
            let e = exo.elbow_jacobian(&qt) * qdt.fixed_rows::<3>(0);
            let w = exo.wrist_jacobian(&qt) * qdt.fixed_rows::<3>(4);
            (e, w)
        };
        let h = 1e-5;
        let ((e1, w1), (e0, w0)) = (rates(h), rates(-h));
        assert!(((e1 - e0) / (2.0 * h) - elbow.measured).norm() < 1e-7);
        assert!(((w1 - w0) / (2.0 * h) - wrist.measured).norm() < 1e-7);
    }
}

/// E of eq. 11 or 15 computed the generic way: exo7's Jacobians, the dynamics' mass matrix, J̇ by a
/// difference along q̇.
fn reference_cost(elbow: bool, q: &Joints, f: &Vector3<f64>, c: f64) -> f64 {
    let exo = exo();
    let (qd, qdd) = (joints(RATES), joints(ACCELERATIONS));
    let (chain, at) = if elbow {
        (segment_chain(2), 0)
    } else {
        (segment_chain(6), 4)
    };
    let jac = |q: &Joints| match elbow {
        true => exo.elbow_jacobian(q),
        false => exo.wrist_jacobian(q),
    };
    let m = chain.mass_matrix(&chain.kinematics(q));
    let block: Matrix3<f64> = m.fixed_view::<3, 3>(at, at).into_owned();
    let j = jac(q);
    let desired = j * block.try_inverse().unwrap() * j.transpose() * f;
    let h = 1e-4;
    let jdot = (jac(&(q + qd * h)) - jac(&(q - qd * h))) / (2.0 * h);
    let measured = j * qdd.fixed_rows::<3>(at) + jdot * qd.fixed_rows::<3>(at);
    c / ((desired - measured).norm_squared() + 1.0)
}

#[test]
fn the_gradients_of_eqs_12_and_16_match_finite_differences() {
    let s = intention_of(&proposed(
        "elbow_cost_nm_rad = 2.0\nwrist_cost_nm_rad = 0.5",
    ));
    let exo = exo();
    let (qd, qdd) = (joints(RATES), joints(ACCELERATIONS));
    // Small forces so that Ẍ_d and Ẍ are alike and E is far from flat.
    let (fe, fw) = (
        Vector3::new(0.05, -0.08, 0.01),
        Vector3::new(0.002, -0.004, 0.003),
    );
    for q in POSTURES {
        let q = joints(q);
        let pose = exo.pose(&q);
        let elbow = elbow_cost(&s, &pose, &q, &qd, &qdd, &fe);
        let wrist = wrist_cost(&s, &pose, &qd, &qdd, &fw);
        assert!((elbow.value - reference_cost(true, &q, &fe, 2.0)).abs() < 1e-8);
        assert!((wrist.value - reference_cost(false, &q, &fw, 0.5)).abs() < 1e-8);
        let h = 1e-5;
        for i in 0..7 {
            let (mut up, mut down) = (q, q);
            up[i] += h;
            down[i] -= h;
            let fd_e = (reference_cost(true, &up, &fe, 2.0)
                - reference_cost(true, &down, &fe, 2.0))
                / (2.0 * h);
            let fd_w = (reference_cost(false, &up, &fw, 0.5)
                - reference_cost(false, &down, &fw, 0.5))
                / (2.0 * h);
            let (ge, gw) = (elbow.gradient[i], wrist.gradient[i]);
            assert!(
                (ge - fd_e).abs() < 1e-6 * (1.0 + fd_e.abs()),
                "E_e joint {i}: {ge} vs {fd_e}"
            );
            assert!(
                (gw - fd_w).abs() < 1e-6 * (1.0 + fd_w.abs()),
                "E_w joint {i}: {gw} vs {fd_w}"
            );
        }
        // Not a vacuous check: the gradients are of a size.
        assert!(elbow.gradient.norm() > 1e-3 && wrist.gradient.norm() > 1e-3);
    }
}

/// The eq. 8 fix: (I₇ − J⁺J)η makes no hand wrench (J^{+T} of it is zero) and moves no hand
/// (J of it is zero), at machine precision, and projects (applying it twice changes nothing).
#[test]
fn the_null_space_term_changes_no_hand_wrench() {
    let exo = exo();
    let eta = joints([0.3, -1.2, 0.8, 0.5, -0.4, 0.9, -0.7]);
    for q in POSTURES {
        let pose = exo.pose(&joints(q));
        let j = pose.hand_jacobian();
        let n = null_space_projection(&j, &eta);
        let wrench = pose.hand_wrench_from_torques(&n).unwrap();
        assert!(wrench.norm() < 1e-13 * eta.norm(), "J⁺ᵀ term = {wrench}");
        assert!((j * n).norm() < 1e-14 * eta.norm(), "J term = {}", j * n);
        assert!((null_space_projection(&j, &n) - n).norm() < 1e-14);
        // The term is not zero: the null space is one-dimensional and η has a part in it.
        assert!(n.norm() > 0.01 * eta.norm());
    }
}

/// Through the whole law: the proposed method's motor torques differ from the conventional ones
/// only by κ(I₇ − J⁺J)η, so eq. 3 reads the same hand wrench from both.
#[test]
fn the_proposed_law_adds_only_a_null_space_torque() {
    let mut conventional = law(&defaults());
    let mut with_null = law(&proposed("elbow_weight = 0.4\nwrist_cost_nm_rad = 50.0"));
    let exo = exo();
    let tau = joints([2.0, -1.0, 0.5, 1.5, 0.1, -0.2, 0.05]);
    let mut moved = false;
    for k in 0..50 {
        let t = k as f64 * 1e-3;
        let q = joints(POSTURES[0]) + joints(RATES) * t;
        let qd = joints(RATES) * (1.0 + 3.0 * t);
        let (a, b) = (
            conventional.step(&q, &qd, &tau),
            with_null.step(&q, &qd, &tau),
        );
        let n = b.null_space.unwrap();
        assert!(a.null_space.is_none());
        assert!((b.motor - a.motor - n.torque * 1.4).norm() < 1e-12);
        let pose = exo.pose(&q);
        let diff = pose.hand_wrench_from_torques(&(b.motor - a.motor)).unwrap();
        assert!(diff.norm() < 1e-12, "tick {k}: {diff}");
        moved |= n.torque.norm() > 1e-6;
    }
    assert!(moved, "η was zero throughout");
}

/// With C_e = C_w = 0 the null-space term is exactly zero and the motor torques are bit for bit the
/// conventional method's.
#[test]
fn with_zero_costs_the_proposed_law_is_the_conventional_one() {
    let mut conventional = law(&defaults());
    let mut zero = law(&proposed(
        "elbow_cost_nm_rad = 0.0\nwrist_cost_nm_rad = 0.0",
    ));
    for k in 0..30 {
        let q = joints(POSTURES[1]) + joints(RATES) * (k as f64 * 1e-3);
        let (qd, tau) = (joints(RATES), joints([1.0, 2.0, -0.5, 0.7, 0.2, 0.1, -0.1]));
        assert_eq!(
            conventional.step(&q, &qd, &tau).motor,
            zero.step(&q, &qd, &tau).motor
        );
    }
}

#[test]
fn k_w_defaults_to_one_minus_k_e() {
    let s = intention_of(&proposed("elbow_weight = 0.8"));
    assert_eq!((s.elbow_weight, s.wrist_weight), (0.8, 1.0 - 0.8));
    let s = intention_of(&proposed("elbow_weight = 0.0\nwrist_weight = 1.0"));
    assert_eq!((s.elbow_weight, s.wrist_weight), (0.0, 1.0));
    assert!(settings(&defaults(), 1e-3).unwrap().intention.is_none());
}

#[test]
fn the_acceleration_estimate_follows_a_ramp_of_the_rates() {
    let mut est = AccelerationEstimate::new();
    let slope = joints(ACCELERATIONS);
    let mut qdd = Joints::zeros();
    for k in 0..400 {
        qdd = est.update(&(slope * (k as f64 * 1e-3)), 1e-3, 0.02);
    }
    // 400 ms = 20 time constants.
    assert!((qdd - slope).norm() < 1e-6 * slope.norm(), "{qdd}");
    est.reset();
    assert_eq!(est.update(&slope, 1e-3, 0.02), Joints::zeros());
}

#[test]
fn refused_section_4_params_are_named() {
    let rate = rate();
    for (text, key) in [
        ("elbow_weight = -0.1", "elbow_weight"),
        ("wrist_weight = nan", "wrist_weight"),
        ("elbow_cost_nm_rad = 1e9", "elbow_cost_nm_rad"),
        ("wrist_cost_nm_rad = inf", "wrist_cost_nm_rad"),
        (
            "acceleration_time_constant_s = 0.0",
            "acceleration_time_constant_s",
        ),
    ] {
        let e =
            Harness::from_toml::<Impedance>(&format!("redundancy = \"intention\"\n{text}"), rate)
                .err()
                .unwrap_or_else(|| panic!("{text} accepted"));
        assert!(e.to_string().contains(key), "{text}: {e}");
    }
}
