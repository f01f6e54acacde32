//! The simulated subject behind `source.simulated_arm_subject`: what a seated person does in the paper's
//! experiment (section III.B) and what their muscles and the sensors make of it.
//!
//! - [`protocol`]: the session as a timed list of segments — MVC calibration, the identification
//!   movements (≈10 elbow and 10 wrist flexion–extensions), and the teleoperation trials (rest, reach to a
//!   target along a straight line with a minimum-jerk profile, hold and grasp, return);
//! - [`body`]: planar 3-link rigid-body inverse dynamics: the joint torques a motion needs;
//! - [`muscles`]: torques → muscle drives (with co-contraction and the force–activation curvature),
//!   activation dynamics, the grasp burst of the forearm muscles, and EMG as activation-modulated noise.
//!
//! The motion itself is prescribed (it is the subject's plan, and the ground truth the camera markers
//! would record); the EMG is derived from it, never the other way round.

pub mod body;
pub mod muscles;
pub mod protocol;
