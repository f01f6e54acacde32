//! `python.component`: a component written as a Python class, run by an interpreter embedded in
//! myoflow (built with the `python` feature; see [`python::component`]).
//!
//! Without the feature the crate compiles no Python and registers a stand-in for the kind that
//! refuses every graph using it, saying how to build a myoflow that has it — so a default build still
//! reads such a graph and names the fix instead of calling the kind unknown.

pub mod python;

use myoflow_engine::{Registry, RegistryError};

/// Registers `python.component` (the real one with the `python` feature, else the stand-in).
pub fn register(reg: &mut Registry) -> Result<(), RegistryError> {
    #[cfg(feature = "python")]
    return reg.register::<python::component::PythonComponent>();
    #[cfg(not(feature = "python"))]
    return reg.register::<python::unavailable::Unavailable>();
}
