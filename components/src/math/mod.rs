//! Arithmetic on signals.

pub mod concat;
pub mod gain;
pub mod select;
pub mod sum;
