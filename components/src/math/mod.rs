//! Arithmetic on signals.

pub mod gain;
pub mod select;
pub mod sum;
