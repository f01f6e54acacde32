//! Arithmetic on signals.

pub mod gain;
pub mod sum;
