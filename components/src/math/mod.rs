//! Arithmetic on signals.

pub mod gain;
