//! The `python.*` kinds.

#[cfg(feature = "python")]
pub mod component;
#[cfg(not(feature = "python"))]
pub mod unavailable;

/// The kind name a graph writes.
pub const KIND: &str = "python.component";
