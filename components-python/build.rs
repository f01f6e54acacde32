//! With the `python` feature: this crate's own test and bench binaries find the `libpython` that pyo3
//! links through a run path, so they start without `LD_LIBRARY_PATH` (the `myoflow` binary gets the
//! same from the root package's build script).

fn main() {
    #[cfg(feature = "python")]
    {
        let config = pyo3_build_config::get();
        if let Some(dir) = &config.lib_dir {
            println!("cargo:rustc-link-arg-tests=-Wl,-rpath,{dir}");
            println!("cargo:rustc-link-arg-benches=-Wl,-rpath,{dir}");
        }
    }
}
