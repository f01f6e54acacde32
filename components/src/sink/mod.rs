//! Sinks: components with no outputs that take signals out of a graph (files, displays).

pub mod clik_scorer;
pub mod csv_recorder;
pub mod emg_report;
pub mod exo_comparison;
pub mod exo_plots;
pub mod exo_scorer;
pub mod joint_profiles;
pub mod path_content;
pub mod reach_plots;
pub mod reach_scorer;
pub mod record;
pub mod robot_scorer;
