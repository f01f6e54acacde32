//! A myoflow plugin detecting muscle-activity onsets in EMG: kind `tkeo.onset`.
//!
//! Built as `libtkeo.so`; a graph loads it with `[plugins] names = ["tkeo"]`. It must be built with
//! the same toolchain and engine as the `myoflow` that loads it (`cargo build -p myoflow-plugin-tkeo`).

pub mod onset;

use myoflow_engine::{Registry, RegistryError};

/// Registers the plugin's kinds.
fn register(reg: &mut Registry) -> Result<(), RegistryError> {
    reg.register::<onset::TkeoOnset>()
}

myoflow_engine::export_plugin!(register);
