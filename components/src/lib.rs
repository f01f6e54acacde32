//! myoflow's built-in components, one folder per kind group as a graph writes it (the part before the
//! dot in `kind = "filter.butterworth"`), one component per file named after it; a kind's private
//! helpers in a folder of the same name beside it (`corrector/motion_law/line_estimate.rs`). What
//! several kinds share — the maths of signal processing, kinematics and system identification, and
//! the scoring sinks' reports — is in [`shared`].

pub mod classifier;
pub mod controller;
pub mod corrector;
pub mod driver;
pub mod estimator;
pub mod filter;
pub mod ik;
pub mod math;
pub mod shared;
pub mod sink;
pub mod source;

use myoflow_engine::{Registry, RegistryError};

/// Registers every built-in kind.
pub fn register_all(reg: &mut Registry) -> Result<(), RegistryError> {
    reg.register::<math::gain::Gain>()?;
    reg.register::<filter::butterworth::Butterworth>()?;
    reg.register::<filter::rectifier::Rectifier>()?;
    reg.register::<filter::moving_rms::MovingRms>()?;
    reg.register::<filter::moving_variance::MovingVariance>()?;
    reg.register::<math::sum::Sum>()?;
    reg.register::<source::signal::SignalGenerator>()?;
    reg.register::<source::simulated_arm_subject::SimulatedArmSubject>()?;
    reg.register::<filter::emg_normalize::EmgNormalize>()?;
    reg.register::<filter::inverse_log::InverseLog>()?;
    reg.register::<estimator::shoulder_angle::ShoulderAngleFromTracker>()?;
    reg.register::<estimator::tracker_kalman::TrackerKalman>()?;
    reg.register::<estimator::armax::ArmaxEstimator>()?;
    reg.register::<estimator::hand_position::HandPosition>()?;
    reg.register::<sink::csv_recorder::CsvRecorder>()?;
    reg.register::<sink::record::Record>()?;
    reg.register::<source::csv_replay::CsvReplay>()?;
    reg.register::<source::replay::Replay>()?;
    reg.register::<ik::pa10_planar::Pa10PlanarIk>()?;
    reg.register::<driver::pa10_sim::Pa10Sim>()?;
    reg.register::<driver::gripper_sim::GripperSim>()?;
    reg.register::<corrector::motion_law::MotionLawCorrector>()?;
    reg.register::<corrector::target_prior::TargetPrior>()?;
    reg.register::<classifier::grasp::GraspDiscriminator>()?;
    reg.register::<sink::reach_scorer::ReachScorer>()?;
    reg.register::<sink::robot_scorer::RobotScorer>()?;
    reg.register::<math::select::Select>()?;
    reg.register::<sink::reach_plots::ReachPlots>()?;
    reg.register::<sink::path_content::PathContent>()?;
    reg.register::<sink::exo_scorer::ExoScorer>()?;
    reg.register::<sink::exo_comparison::ExoComparison>()?;
    reg.register::<sink::exo_plots::ExoPlots>()?;
    reg.register::<sink::emg_report::EmgReport>()?;
    reg.register::<math::concat::Concat>()?;
    reg.register::<source::simulated_arm_motion::SimulatedArmMotion>()?;
    reg.register::<estimator::arm_angles_from_trackers::ArmAnglesFromTrackers>()?;
    reg.register::<driver::exo_sim::ExoSim>()?;
    reg.register::<source::exo_wearer::ExoWearer>()?;
    reg.register::<estimator::muscle_torque::MuscleTorque>()?;
    reg.register::<estimator::ft_torque::FtTorque>()?;
    reg.register::<controller::mode_switch::ModeSwitch>()?;
    reg.register::<controller::impedance::Impedance>()?;
    reg.register::<controller::safety_monitor::SafetyMonitor>()?;
    reg.register::<estimator::biomimetic_density::BiomimeticDensity>()?;
    reg.register::<ik::biomimetic_clik::BiomimeticClik>()?;
    reg.register::<ik::classic_clik::ClassicClik>()?;
    reg.register::<estimator::equivalent_points::EquivalentPoints>()?;
    reg.register::<sink::clik_scorer::ClikScorer>()?;
    reg.register::<sink::joint_profiles::JointProfiles>()?;
    reg.register::<source::tree_inference_motion::TreeInferenceMotion>()?;
    Ok(())
}

/// A registry holding every built-in kind.
pub fn builtin_registry() -> Registry {
    let mut reg = Registry::new();
    register_all(&mut reg).expect("built-in kind names are valid and unique");
    reg
}
