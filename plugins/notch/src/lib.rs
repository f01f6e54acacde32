//! A myoflow plugin removing powerline interference from biosignals: kind `notch.powerline`.
//!
//! Built as `libnotch.so`; a graph loads it with `[plugins] names = ["notch"]`. It must be built with
//! the same toolchain and engine as the `myoflow` that loads it (`cargo build -p myoflow-plugin-notch`).

pub mod powerline;

use myoflow_engine::{Registry, RegistryError};

/// Registers the plugin's kinds.
fn register(reg: &mut Registry) -> Result<(), RegistryError> {
    reg.register::<powerline::PowerlineNotch>()
}

myoflow_engine::export_plugin!(register);
