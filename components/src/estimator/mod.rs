//! Estimators: components that turn measurements into estimates of the user's joint angles (`estimator.armax`,
//! `estimator.arm_angles_from_trackers`, `estimator.shoulder_angle`, `estimator.hand_position`), of where the tracker is (`estimator.tracker_kalman`), of the
//! joint torques the user's muscles produce (`estimator.muscle_torque`, `estimator.ft_torque`), or of
//! how human-like a pose is (`estimator.biomimetic_density`).

pub mod arm_angles_from_trackers;
pub mod armax;
pub mod biomimetic_density;
pub mod equivalent_points;
pub mod ft_torque;
pub mod hand_position;
pub mod muscle_torque;
pub mod shoulder_angle;
pub mod tracker_kalman;
