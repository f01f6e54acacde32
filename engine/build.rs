//! Records what a plugin and the program loading it must agree on (see `src/plugin/mod.rs`):
//!
//! - `MYOFLOW_RUSTC_VERSION`: the output of `$RUSTC --version` for this build. Rust has no stable
//!   ABI, so a plugin and its host must come from the same compiler.
//! - `MYOFLOW_ENGINE_SOURCE_HASH`: a 64-bit FNV-1a hash of the engine's own sources (`build.rs` and
//!   `src/**/*.rs`), so two builds that both say engine 0.1.0 but were compiled from different code are
//!   told apart.
//!
//! A plugin compiles this same crate as its dependency, so both sides compute these values the same way
//! and the loader compares them with the ones the plugin's declaration carries.

use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-env-changed=RUSTC");

    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let version = Command::new(&rustc)
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "rustc (unknown version)".to_string());
    println!("cargo:rustc-env=MYOFLOW_RUSTC_VERSION={version}");

    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| ".".into()));
    let mut files = vec![root.join("build.rs")];
    collect(&root.join("src"), &mut files);
    files.sort();
    let mut hash = Fnv1a::new();
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        hash.write(rel.to_string_lossy().replace('\\', "/").as_bytes());
        hash.write(&[0]);
        hash.write(&std::fs::read(f).unwrap_or_default());
        hash.write(&[0]);
    }
    println!("cargo:rustc-env=MYOFLOW_ENGINE_SOURCE_HASH={:016x}", hash.0);
}

/// Every `.rs` file under `dir`, recursively.
fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// 64-bit FNV-1a: simple, stable across toolchains (unlike `DefaultHasher`).
struct Fnv1a(u64);

impl Fnv1a {
    fn new() -> Fnv1a {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}
