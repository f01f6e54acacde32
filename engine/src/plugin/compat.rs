//! Whether a plugin's declaration matches this engine.

use std::ffi::{c_char, CStr};
use std::path::Path;

use super::declaration::{
    PluginDeclaration, ABI_VERSION, ENGINE_SOURCE_HASH, ENGINE_VERSION, LAYOUT_FINGERPRINT,
    RUSTC_VERSION,
};
use super::error::PluginError;

/// The header of a declaration, as text.
pub(super) struct Header {
    pub abi_version: u32,
    pub package: String,
    pub engine_version: String,
    pub rustc_version: String,
}

impl Header {
    /// SAFETY: `d` must be a declaration whose header pointers are valid NUL-terminated strings.
    pub(super) unsafe fn read(d: &PluginDeclaration) -> Header {
        Header {
            abi_version: d.abi_version,
            package: text(d.package),
            engine_version: text(d.engine_version),
            rustc_version: text(d.rustc_version),
        }
    }
}

/// SAFETY: `p` is null or points to a NUL-terminated string.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        return "(none)".into();
    }
    CStr::from_ptr(p).to_string_lossy().into_owned()
}

/// One way a declaration differs from this engine: what, the plugin's value and this engine's.
#[derive(Debug, PartialEq, Eq)]
pub(super) struct Mismatch {
    pub what: &'static str,
    pub plugin: String,
    pub host: String,
}

impl Mismatch {
    fn new(what: &'static str, plugin: impl Into<String>, host: impl Into<String>) -> Mismatch {
        Mismatch {
            what,
            plugin: plugin.into(),
            host: host.into(),
        }
    }

    /// The error for the plugin at `path` built from cargo package `package`.
    pub fn into_error(self, path: &Path, package: &str) -> PluginError {
        PluginError::Incompatible {
            path: path.to_path_buf(),
            what: self.what,
            plugin: self.plugin,
            host: self.host,
            rebuild: rebuild_command(package, path),
        }
    }
}

/// Compares a declaration's header with this engine, in the order a reader would fix them.
pub(super) fn check_header(header: &Header) -> Result<(), Mismatch> {
    if header.abi_version != ABI_VERSION {
        return Err(Mismatch::new(
            "plugin ABI version",
            header.abi_version.to_string(),
            ABI_VERSION.to_string(),
        ));
    }
    if header.rustc_version != RUSTC_VERSION {
        return Err(Mismatch::new("rustc", &header.rustc_version, RUSTC_VERSION));
    }
    if header.engine_version != ENGINE_VERSION {
        return Err(Mismatch::new(
            "myoflow-engine",
            &header.engine_version,
            ENGINE_VERSION,
        ));
    }
    Ok(())
}

/// Compares the rest of a declaration whose header matched: the engine sources and type layouts.
///
/// SAFETY: `d`'s ABI version must be [`ABI_VERSION`] (so its fields are the ones this engine knows)
/// and its strings NUL-terminated.
pub(super) unsafe fn check_body(d: &PluginDeclaration) -> Result<(), Mismatch> {
    let source_hash = text(d.engine_source_hash);
    if source_hash != ENGINE_SOURCE_HASH {
        return Err(Mismatch::new(
            "myoflow-engine sources (hash)",
            source_hash,
            ENGINE_SOURCE_HASH,
        ));
    }
    if d.layout_fingerprint != LAYOUT_FINGERPRINT {
        return Err(Mismatch::new(
            "engine type layouts (dependency features differ)",
            format!("{:016x}", d.layout_fingerprint),
            format!("{LAYOUT_FINGERPRINT:016x}"),
        ));
    }
    Ok(())
}

/// The command that rebuilds the plugin at `path` in the profile it sits in.
pub(super) fn rebuild_command(package: &str, path: &Path) -> String {
    let release = path.parent().and_then(Path::file_name) == Some("release".as_ref());
    format!(
        "cargo build{} -p {package}",
        if release { " --release" } else { "" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(abi: u32, rustc: &str, engine: &str) -> Header {
        Header {
            abi_version: abi,
            package: "myoflow-plugin-notch".into(),
            engine_version: engine.into(),
            rustc_version: rustc.into(),
        }
    }

    fn message(h: &Header) -> Option<String> {
        let path = Path::new("/w/target/release/libnotch.so");
        check_header(h)
            .err()
            .map(|m| m.into_error(path, &h.package).to_string())
    }

    #[test]
    fn a_matching_header_is_accepted() {
        assert_eq!(
            message(&header(ABI_VERSION, RUSTC_VERSION, ENGINE_VERSION)),
            None
        );
    }

    #[test]
    fn each_mismatch_names_both_sides_and_the_rebuild_command() {
        let abi = message(&header(ABI_VERSION + 1, "rustc 0.1", "0.0.1")).unwrap();
        assert_eq!(
            abi,
            format!(
                "plugin `/w/target/release/libnotch.so` was built with plugin ABI version `{}` but this myoflow was built with `{ABI_VERSION}`; plugins must be built with the same toolchain and engine as the program loading them: rebuild it with `cargo build --release -p myoflow-plugin-notch`",
                ABI_VERSION + 1
            )
        );
        let rustc = message(&header(ABI_VERSION, "rustc 1.0.0 (old)", ENGINE_VERSION)).unwrap();
        assert!(
            rustc.contains(&format!(
                "built with rustc `rustc 1.0.0 (old)` but this myoflow was built with `{RUSTC_VERSION}`"
            )),
            "{rustc}"
        );
        let engine = message(&header(ABI_VERSION, RUSTC_VERSION, "0.0.0-old")).unwrap();
        assert!(
            engine.contains(&format!(
                "built with myoflow-engine `0.0.0-old` but this myoflow was built with `{ENGINE_VERSION}`"
            )),
            "{engine}"
        );
    }

    #[test]
    fn the_rebuild_command_follows_the_profile_directory() {
        assert_eq!(
            rebuild_command("p", Path::new("/w/target/debug/libp.so")),
            "cargo build -p p"
        );
        assert_eq!(
            rebuild_command("p", Path::new("/w/target/release/libp.so")),
            "cargo build --release -p p"
        );
    }

    #[test]
    fn the_build_script_captured_a_rustc_version_and_a_source_hash() {
        assert!(RUSTC_VERSION.starts_with("rustc "), "{RUSTC_VERSION}");
        assert_eq!(ENGINE_SOURCE_HASH.len(), 16);
        assert!(ENGINE_SOURCE_HASH.chars().all(|c| c.is_ascii_hexdigit()));
    }

    #[test]
    fn a_declaration_from_other_sources_or_layouts_is_told_apart() {
        fn register(
            _: &mut crate::Registry,
            _: &super::super::HostHooks,
        ) -> Result<(), super::super::RegisterError> {
            Ok(())
        }
        let mine = PluginDeclaration::current(super::super::c_str("p\0"), register);
        assert_eq!(unsafe { check_body(&mine) }, Ok(()));
        let other_sources = PluginDeclaration {
            engine_source_hash: super::super::c_str("0123456789abcdef\0"),
            ..PluginDeclaration::current(super::super::c_str("p\0"), register)
        };
        let m = unsafe { check_body(&other_sources) }.unwrap_err();
        assert_eq!(
            (m.what, m.plugin.as_str(), m.host.as_str()),
            (
                "myoflow-engine sources (hash)",
                "0123456789abcdef",
                ENGINE_SOURCE_HASH
            )
        );
        let other_layouts = PluginDeclaration {
            layout_fingerprint: LAYOUT_FINGERPRINT ^ 1,
            ..PluginDeclaration::current(super::super::c_str("p\0"), register)
        };
        let m = unsafe { check_body(&other_layouts) }.unwrap_err();
        assert_eq!(m.what, "engine type layouts (dependency features differ)");
    }
}
