use super::*;
use crate::shared::kinematics::exo7::{Exo7, SegmentLengths};
use myoflow_engine::{Harness, InputLink, Rate, Span, Time};
use nalgebra::Vector6;

fn rate() -> Rate {
    Rate::hz(1000).unwrap()
}

fn defaults() -> ImpedanceParams {
    toml::from_str("").unwrap()
}

fn law(p: &ImpedanceParams) -> ImpedanceLaw {
    ImpedanceLaw::new(settings(p, 1e-3).unwrap())
}

const Q: [f64; 7] = [0.5, -0.3, 0.2, 1.2, 0.3, -0.1, 0.05];
const TAU: [f64; 7] = [2.0, -1.0, 0.5, 1.5, 0.1, -0.2, 0.05];

#[test]
fn eq_3_is_the_pseudo_inverse_transpose() {
    let p = ImpedanceParams {
        pinv_damping_m: 0.0,
        ..defaults()
    };
    let l = law(&p);
    let exo = Exo7::new(SegmentLengths::de_leva(1.7));
    let pose = exo.pose(&Joints::from(Q));
    let exact = pose.hand_wrench_from_torques(&Joints::from(TAU)).unwrap();
    let f = l.hand_wrench(&pose, &pose.hand_jacobian(), &Joints::from(TAU));
    assert_eq!(f, exact);
    // The default λ = 1 mm changes it by a part in 10⁴ here.
    let damped = law(&defaults());
    let fd = damped.hand_wrench(&pose, &pose.hand_jacobian(), &Joints::from(TAU));
    assert!((fd - exact).norm() < 1e-4 * exact.norm(), "{fd} vs {exact}");
    // Jᵀ F_end is τ's part in the row space of J: J Jᵀ F_end = J τ.
    let j = pose.hand_jacobian();
    assert!((j * j.transpose() * f - j * Joints::from(TAU)).norm() < 1e-10);
}

#[test]
fn eq_4_averages_the_last_n_f_wrenches() {
    let mut avg = WrenchAverage::new(4);
    let w = |k: f64| Vector6::new(k, -k, 2.0 * k, 0.0, 1.0, k * k);
    let means: Vec<Vector6<f64>> = (1..=6).map(|k| avg.push(w(k as f64))).collect();
    assert_eq!(means[0], w(1.0));
    assert_eq!(means[1], (w(1.0) + w(2.0)) / 2.0);
    assert_eq!(means[5], (w(3.0) + w(4.0) + w(5.0) + w(6.0)) / 4.0);
}

/// A step in the wearer's torque (a stale input dropped at once by the switch, say) reaches F_avg
/// as a ramp over N_f ticks: the hand force never jumps by more than 1/N_f of the step.
#[test]
fn a_step_in_the_wearers_torque_ramps_the_hand_force_over_n_f_ticks() {
    let mut l = law(&defaults());
    let (q, qd) = (Joints::from(Q), Joints::zeros());
    let full = (0..10)
        .map(|_| l.step(&q, &qd, &Joints::from(TAU)))
        .last()
        .unwrap();
    let after: Vec<Vector6<f64>> = (0..11)
        .map(|_| l.step(&q, &qd, &Joints::zeros()).average_force)
        .collect();
    for (k, f) in after.iter().enumerate() {
        let expected = full.average_force * ((9 - k.min(9)) as f64 / 10.0);
        assert!(
            (f - expected).norm() < 1e-9 * full.average_force.norm(),
            "tick {k}: {f} vs {expected}"
        );
    }
}

/// Eq. 5: Ẍ_d = M⁻¹F_avg with M the task-space inertia of robot and arm, so M·Ẍ_d = F_avg.
#[test]
fn eq_5_accelerates_the_hand_as_the_task_space_inertia_does() {
    let p = defaults();
    let mut l = law(&p);
    let out = l.step(&Joints::from(Q), &Joints::zeros(), &Joints::from(TAU));
    let s = settings(&p, 1e-3).unwrap();
    let kin = s.inertia_chain.kinematics(&Joints::from(Q));
    let hand = s.exo.pose(&Joints::from(Q)).hand_point();
    let lambda = s.inertia_chain.task_space_inertia(&kin, 6, &hand).unwrap();
    let back = lambda * out.desired_acceleration;
    assert!(
        (back - out.average_force).norm() < 1e-8 * out.average_force.norm(),
        "{back} vs {}",
        out.average_force
    );
}

/// With the hand at rest the first tick's reference error is one Euler step of Ẍ_d, so eq. 6 is
/// F_avg plus B and K times a known term, and eq. 7 scales everything but gravity by κ.
#[test]
fn eq_7_scales_the_hand_force_by_the_assist_rate_over_gravity_compensation() {
    let (q, qd, tau) = (Joints::from(Q), Joints::zeros(), Joints::from(TAU));
    let motor = |kappa: f64, g: GravityCompensation| {
        let p = ImpedanceParams {
            assist_rate: kappa,
            gravity_compensation: g,
            ..defaults()
        };
        law(&p).step(&q, &qd, &tau).motor
    };
    let s = settings(&defaults(), 1e-3).unwrap();
    let robot = s.gravity_chain.unwrap();
    let g = robot.gravity_torques(&robot.kinematics(&q));
    assert_eq!(motor(0.0, GravityCompensation::Robot), g);
    assert_eq!(motor(0.0, GravityCompensation::None), Joints::zeros());
    let one = motor(1.0, GravityCompensation::None);
    let assisted = motor(1.4, GravityCompensation::Robot);
    assert!(
        (assisted - g - one * 1.4).norm() < 1e-12,
        "{assisted} vs {}",
        g + one * 1.4
    );
    // F on the first tick, from the hand at rest: F_avg = F_end, Ẋ_d − Ẋ = Δt Ẍ_d and X_d − X =
    // Δt² Ẍ_d (semi-implicit Euler; the rotation vector of a turn by Δt² α is Δt² α).
    let mut l = law(&ImpedanceParams {
        assist_rate: 1.0,
        gravity_compensation: GravityCompensation::None,
        fuzzy_gains: false,
        ..defaults()
    });
    let out = l.step(&q, &qd, &tau);
    let (a, dt) = (out.desired_acceleration, 1e-3);
    let (kt, kr, bt, br) = (100.0, 2.0, 20.0, 0.2);
    let k = Vector6::new(kt, kt, kt, kr, kr, kr);
    let b = Vector6::new(bt, bt, bt, br, br, br);
    let v = a * dt;
    let e = v * dt;
    let force = out.average_force + b.component_mul(&v) + k.component_mul(&e);
    let j = s.exo.pose(&q).hand_jacobian();
    assert!(
        (out.motor - j.transpose() * force).norm() < 1e-6,
        "{} vs {}",
        out.motor,
        j.transpose() * force
    );
}

#[test]
fn the_fuzzy_gains_follow_the_hands_inertia() {
    let s = settings(&defaults(), 1e-3).unwrap();
    let table = s.fuzzy.table();
    eprintln!("fuzzy consequents (s_t, s_r), rows q4 extended/middle/flexed, columns q6 extended/neutral/flexed:");
    for row in table {
        eprintln!("  {row:.3?}");
    }
    assert_eq!(table[1][1], [1.0, 1.0], "the middle rule is the reference");
    for (extended, middle) in table[0].iter().zip(&table[1]) {
        assert!(
            extended[0] > middle[0],
            "an extended elbow is heavier at the hand"
        );
    }
    assert!(
        table[1][1][0] > table[1][0][0] && table[1][1][0] > table[1][2][0],
        "so is a straight wrist"
    );
    // Weighted averages stay within the table's range.
    let (lo, hi) = table
        .iter()
        .flatten()
        .fold((f64::MAX, 0.0f64), |(lo, hi), c| {
            (lo.min(c[0]), hi.max(c[0]))
        });
    for k in 0..50 {
        let mut q = Joints::from(Q);
        q[3] = 0.05 * k as f64;
        q[5] = -1.2 + 0.05 * k as f64;
        let s_t = s.fuzzy.scales(&q)[0];
        assert!(s_t >= lo - 1e-12 && s_t <= hi + 1e-12, "{s_t}");
    }
    assert_eq!(FuzzyGains::unity().scales(&Joints::from(Q)), [1.0, 1.0]);
}

#[test]
fn stale_encoders_hold_the_motors_at_zero() {
    let mut h = Harness::from_toml::<Impedance>("", rate()).unwrap();
    for input in ["angles", "velocity"] {
        h.link(
            input,
            InputLink {
                producer_rate: rate(),
                policy: None,
                max_age: Some(Span::from_millis(2)),
            },
        )
        .unwrap();
    }
    h.feed("angles", Time::ZERO, &Q).unwrap();
    h.feed("velocity", Time::ZERO, &[0.0; 7]).unwrap();
    h.feed("torque", Time::ZERO, &TAU).unwrap();
    h.run_ticks(5).unwrap();
    let holding = h.output_channel("holding", 0).unwrap();
    assert_eq!(holding, vec![0.0, 0.0, 0.0, 1.0, 1.0]);
    let motor = h.output("torque").unwrap();
    assert_eq!(motor[3].1, vec![0.0; 7]);
    assert!(motor[2].1.iter().any(|v| *v != 0.0));
}

#[test]
fn a_stale_wearer_torque_counts_as_none() {
    let mut h = Harness::from_toml::<Impedance>("gravity_compensation = \"none\"", rate()).unwrap();
    h.feed("angles", Time::ZERO, &Q).unwrap();
    h.feed("velocity", Time::ZERO, &[0.0; 7]).unwrap();
    h.run_ticks(3).unwrap();
    assert_eq!(h.last("torque").unwrap(), Some(vec![0.0; 7]));
    assert_eq!(h.last("hand_force").unwrap(), Some(vec![0.0; 6]));
}

#[test]
fn params_are_bounded() {
    let refusal = |p: &str| {
        Harness::from_toml::<Impedance>(p, rate())
            .err()
            .unwrap()
            .to_string()
    };
    assert_eq!(
        refusal("assist_rate = -1.0"),
        "param `assist_rate` must be from 0 to 10, not -1.0"
    );
    assert_eq!(
        refusal("average_samples = 0"),
        "param `average_samples` must be from 1 to 10000, not 0"
    );
    assert_eq!(
        refusal("reference_time_constant_s = 0.0"),
        "param `reference_time_constant_s` must be from 0.005 to 100, not 0.0"
    );
    assert_eq!(
        refusal("stiffness_n_m = nan"),
        "param `stiffness_n_m` must be from 0 to 100000, not NaN"
    );
    assert_eq!(
        refusal("body_mass_kg = 1e308"),
        "param `body_mass_kg` must be from 10 to 300, not 1e308"
    );
}
