//! Inverse kinematics: from a desired human hand pose to robot joint commands.

pub mod pa10_planar;
