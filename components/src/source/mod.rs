//! Sources: components with no inputs that bring signals into a graph (test signals, recorded files).

pub mod csv_replay;
pub mod exo_wearer;
pub mod replay;
pub mod signal;
pub mod simulated_arm_motion;
pub mod simulated_arm_subject;
