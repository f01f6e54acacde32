//! With the `python` feature: the binaries linking this crate find the `libpython` pyo3 linked through
//! a run path, so they start without `LD_LIBRARY_PATH` — this crate's own test binaries directly, the
//! `myoflow` binary through the folder handed to its build script (`links` metadata `LIBDIR`).

fn main() {
    #[cfg(feature = "python")]
    {
        let config = pyo3_build_config::get();
        if let Some(dir) = config.lib_dir() {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
            println!("cargo:LIBDIR={dir}");
        }
    }
}
