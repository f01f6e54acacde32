//! Inverse kinematics: from a desired human hand pose to robot joint commands.

pub mod biomimetic_clik;
pub mod classic_clik;
pub mod pa10_planar;
