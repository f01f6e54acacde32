//! Why a plugin library could not be found, opened or registered.

use std::path::PathBuf;

use thiserror::Error;

use crate::registry::RegistryError;

fn dirs(list: &[PathBuf]) -> String {
    if list.is_empty() {
        "no directory (set MYOFLOW_PLUGIN_PATH or build the plugin in this workspace)".into()
    } else {
        list.iter()
            .map(|d| format!("`{}`", d.display()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[derive(Debug, Error)]
pub enum PluginError {
    #[error("plugin library `{}` does not exist", .path.display())]
    Missing { path: PathBuf },
    #[error("no plugin library `{file}` for plugin `{name}` in {}; build it with `cargo build -p <its package>` or add its directory to MYOFLOW_PLUGIN_PATH", dirs(.searched))]
    NotFound {
        name: String,
        file: String,
        searched: Vec<PathBuf>,
    },
    #[error(
        "plugin name `{0}` may only hold letters, digits, `_` and `-`; give a file by path instead"
    )]
    BadName(String),
    #[error("cannot read plugin library `{}`: {source}", .path.display())]
    Unreadable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("`{}` is not a shared library ({reason}); a plugin is the .so/.dylib/.dll file `cargo build` makes from a cdylib crate", .path.display())]
    NotALibrary { path: PathBuf, reason: String },
    #[error("cannot open plugin library `{}`: {reason}", .path.display())]
    CannotOpen { path: PathBuf, reason: String },
    #[error("`{}` is a shared library but not a myoflow plugin: it exports no `{symbol}`; add `myoflow_engine::export_plugin!(register);` to its lib.rs", .path.display())]
    NoDeclaration { path: PathBuf, symbol: &'static str },
    #[error("plugin `{}` was built with {what} `{plugin}` but this myoflow was built with `{host}`; plugins must be built with the same toolchain and engine as the program loading them: rebuild it with `{rebuild}`", .path.display())]
    Incompatible {
        path: PathBuf,
        /// What differs: "plugin ABI version", "rustc", "myoflow-engine", …
        what: &'static str,
        plugin: String,
        host: String,
        rebuild: String,
    },
    #[error("plugin `{}` could not register its kinds: {source}", .path.display())]
    Register {
        path: PathBuf,
        #[source]
        source: RegistryError,
    },
    #[error("plugin `{}` panicked while registering its kinds: {message}", .path.display())]
    RegisterPanicked { path: PathBuf, message: String },
}
