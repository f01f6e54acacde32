//! `estimator.equivalent_points`: the human elbow and wrist points moved to where they would be if
//! the human's upper arm and forearm had the robot's lengths (Artemiadis, Katsiaris &
//! Kyriakopoulos, section 3.2.1, eqs. 18–21, Fig. 6).

use myoflow_engine::{
    BuildEnv, BuildError, Component, ComponentError, ComponentKind, DeclareContext, Input, Output,
    StepContext,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::shared::kinematics::pa10_arm5::{FOREARM_M, UPPER_ARM_M};

/// Eqs. 18–21: the elbow T₁ in spherical coordinates (r₁, φ₁, θ₁) about the shoulder, moved to the
/// robot's upper-arm length R₁ along the same direction (eq. 19); the wrist about the elbow
/// (r₂, φ₂, θ₂, eq. 20) moved to the robot's forearm length R₂ from the new elbow (eq. 21). The
/// roll is unchanged by the extension (the paper's last sentence of 3.2.1) and is passed through.
///
/// Written without the angles: eq. 19 is R₁ (sin θ₁ cos φ₁, sin θ₁ sin φ₁, cos θ₁) = R₁ T₁/‖T₁‖,
/// and eq. 21 is T₁′ + R₂ (T₂ − T₁)/‖T₂ − T₁‖ — the same points, without atan2/acos round trips.
///
/// Ports:
/// - in `elbow` (f64 × 3, m): T₁, the elbow point from the shoulder (human shoulder frame);
/// - in `wrist` (f64 × 3, m): T₂, the wrist point;
/// - in `roll` (f64 × 1, rad): φ, the wrist tracker's roll (eq. 36);
/// - out `elbow_eq` (f64 × 3, m): P₁′ of eq. 19;
/// - out `wrist_eq` (f64 × 3, m): P₂′ of eq. 21;
/// - out `target` (f64 × 4): [P₂′, φ], the pose `ik.biomimetic_clik` and `ik.classic_clik` take.
///
/// Choices: with the elbow at the shoulder or the wrist at the elbow (a zero-length segment, which
/// only bad tracking produces) the direction is undefined; the tick publishes nothing.
pub struct EquivalentPoints {
    ports: EquivalentPointsPorts,
    upper_arm_m: f64,
    forearm_m: f64,
}

#[derive(Clone, Copy, Debug)]
pub struct EquivalentPointsPorts {
    elbow: Input,
    wrist: Input,
    roll: Input,
    elbow_eq: Output,
    wrist_eq: Output,
    target: Output,
}

#[derive(Debug, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EquivalentPointsParams {
    /// R₁, the robot's upper arm, m (0.01 to 10). Default 0.45, the PA-10's (d₃ of Table I).
    #[serde(default = "upper_arm")]
    pub robot_upper_arm_m: f64,
    /// R₂, the robot's forearm, m (0.01 to 10). Default 0.48, the PA-10's (d₅).
    #[serde(default = "forearm")]
    pub robot_forearm_m: f64,
}

fn upper_arm() -> f64 {
    UPPER_ARM_M
}
fn forearm() -> f64 {
    FOREARM_M
}

/// A segment shorter than this is taken as having no direction, m.
const MIN_SEGMENT_M: f64 = 1e-6;

/// Eqs. 18–21 on T₁, T₂ for the robot's lengths; `None` for a zero-length segment.
pub fn equivalent_points(
    t1: [f64; 3],
    t2: [f64; 3],
    r1: f64,
    r2: f64,
) -> Option<([f64; 3], [f64; 3])> {
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let n1 = norm(t1);
    let fore = [t2[0] - t1[0], t2[1] - t1[1], t2[2] - t1[2]];
    let n2 = norm(fore);
    if !(n1 > MIN_SEGMENT_M && n2 > MIN_SEGMENT_M) {
        return None;
    }
    let e = t1.map(|v| r1 * v / n1);
    let w = [0, 1, 2].map(|k| e[k] + r2 * fore[k] / n2);
    Some((e, w))
}

impl ComponentKind for EquivalentPoints {
    type Params = EquivalentPointsParams;
    type Ports = EquivalentPointsPorts;
    const KIND: &'static str = "estimator.equivalent_points";
    const DOC: &'static str =
        "Human elbow and wrist points scaled to the robot's link lengths (eqs. 18–21): the CLIK's target.";

    fn declare(
        p: &EquivalentPointsParams,
        cx: &mut DeclareContext<'_>,
    ) -> Result<EquivalentPointsPorts, BuildError> {
        for (key, v) in [
            ("robot_upper_arm_m", p.robot_upper_arm_m),
            ("robot_forearm_m", p.robot_forearm_m),
        ] {
            if !(0.01..=10.0).contains(&v) {
                return Err(BuildError::param(
                    key,
                    format!("must be from 0.01 to 10 m, not {v:?}"),
                ));
            }
        }
        Ok(EquivalentPointsPorts {
            elbow: cx.input("elbow", 3, "T₁, the elbow from the shoulder, m"),
            wrist: cx.input("wrist", 3, "T₂, the wrist from the shoulder, m"),
            roll: cx.input("roll", 1, "φ, the wrist tracker's roll, rad"),
            elbow_eq: cx.output("elbow_eq", 3, "P₁′ of eq. 19, m"),
            wrist_eq: cx.output("wrist_eq", 3, "P₂′ of eq. 21, m"),
            target: cx.output("target", 4, "[P₂′ (m), φ (rad)], the CLIK's p_d"),
        })
    }

    fn build(
        p: &EquivalentPointsParams,
        ports: EquivalentPointsPorts,
        _env: &BuildEnv,
    ) -> Result<Self, BuildError> {
        Ok(EquivalentPoints {
            ports,
            upper_arm_m: p.robot_upper_arm_m,
            forearm_m: p.robot_forearm_m,
        })
    }
}

impl Component for EquivalentPoints {
    fn step(&mut self, ctx: &mut StepContext<'_>) -> Result<(), ComponentError> {
        let p = self.ports;
        let three = |v: &[f64]| [v[0], v[1], v[2]];
        let (t1, t2) = (three(ctx.read(p.elbow)), three(ctx.read(p.wrist)));
        let roll = ctx.scalar(p.roll);
        match equivalent_points(t1, t2, self.upper_arm_m, self.forearm_m) {
            Some((e, w)) => {
                ctx.write(p.elbow_eq, &e);
                ctx.write(p.wrist_eq, &w);
                ctx.write(p.target, &[w[0], w[1], w[2], roll]);
            }
            None => {
                for o in [p.elbow_eq, p.wrist_eq, p.target] {
                    ctx.skip(o);
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::kinematics::human_arm5::{forward, ArmLengths};
    use crate::shared::kinematics::pa10_arm5::pose;
    use myoflow_engine::{Harness, Rate, Time};

    /// Eqs. 18–21 exactly as printed (spherical coordinates and back).
    fn printed(t1: [f64; 3], t2: [f64; 3], r1: f64, r2: f64) -> [f64; 3] {
        let sph = |v: [f64; 3]| {
            let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            (r, v[1].atan2(v[0]), (v[2] / r).acos())
        };
        let (_, phi1, th1) = sph(t1);
        let e = [
            r1 * phi1.cos() * th1.sin(),
            r1 * phi1.sin() * th1.sin(),
            r1 * th1.cos(),
        ];
        let (_, phi2, th2) = sph([t2[0] - t1[0], t2[1] - t1[1], t2[2] - t1[2]]);
        [
            r2 * phi2.cos() * th2.sin() + e[0],
            r2 * phi2.sin() * th2.sin() + e[1],
            r2 * th2.cos() + e[2],
        ]
    }

    #[test]
    fn the_points_are_eqs_18_to_21_as_printed() {
        let (t1, t2) = ([0.1, 0.15, 0.22], [0.35, 0.05, 0.3]);
        let (_, w) = equivalent_points(t1, t2, 0.45, 0.48).unwrap();
        let p = printed(t1, t2, 0.45, 0.48);
        for k in 0..3 {
            assert!((w[k] - p[k]).abs() < 1e-15, "{w:?} vs {p:?}");
        }
    }

    #[test]
    fn a_human_pose_maps_to_the_point_the_robot_reaches_with_the_same_joints() {
        // The hypothesis of 3.2.1: same configuration, the robot's lengths.
        let q = [0.4, 0.9, -0.3, 1.2, 0.5];
        let human = forward(
            &q,
            &ArmLengths {
                upper_arm_m: 0.31,
                forearm_m: 0.26,
            },
        );
        let t1 = [human.elbow.x, human.elbow.y, human.elbow.z];
        let t2 = [human.wrist.x, human.wrist.y, human.wrist.z];
        let (_, w) = equivalent_points(t1, t2, UPPER_ARM_M, FOREARM_M).unwrap();
        let robot = pose(&q);
        for k in 0..3 {
            assert!((w[k] - robot[k]).abs() < 1e-12, "{w:?} vs {robot:?}");
        }
    }

    #[test]
    fn the_target_carries_the_roll_and_a_degenerate_arm_publishes_nothing() {
        let mut h = Harness::from_toml::<EquivalentPoints>("", Rate::hz(60).unwrap()).unwrap();
        h.feed("elbow", Time::ZERO, &[0.0, 0.0, 0.3]).unwrap();
        h.feed("wrist", Time::ZERO, &[0.25, 0.0, 0.3]).unwrap();
        h.feed("roll", Time::ZERO, &[0.7]).unwrap();
        h.run_ticks(1).unwrap();
        let t = h.last("target").unwrap().unwrap();
        assert!((t[0] - 0.48).abs() < 1e-15 && t[1] == 0.0 && (t[2] - 0.45).abs() < 1e-15);
        assert_eq!(t[3], 0.7);
        let mut h = Harness::from_toml::<EquivalentPoints>("", Rate::hz(60).unwrap()).unwrap();
        h.feed("elbow", Time::ZERO, &[0.0, 0.0, 0.0]).unwrap();
        h.feed("wrist", Time::ZERO, &[0.25, 0.0, 0.3]).unwrap();
        h.feed("roll", Time::ZERO, &[0.0]).unwrap();
        h.run_ticks(1).unwrap();
        assert_eq!(h.last("target").unwrap(), None);
    }

    #[test]
    fn lengths_out_of_range_are_refused() {
        let err =
            Harness::from_toml::<EquivalentPoints>("robot_forearm_m = nan", Rate::hz(60).unwrap())
                .err()
                .unwrap()
                .to_string();
        assert!(err.contains("robot_forearm_m"), "{err}");
    }
}
