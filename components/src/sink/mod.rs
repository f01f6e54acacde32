//! Sinks: components with no outputs that take signals out of a graph (files, displays).

pub mod csv_recorder;

#[cfg(test)]
pub(crate) mod scratch;
