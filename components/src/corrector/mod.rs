//! Correctors: components that improve an estimate with a model of how people move
//! (`corrector.motion_law`), and the line source beyond the paper that feeds it from a known target set
//! (`corrector.target_prior`).

pub mod motion_law;
pub mod target_prior;
