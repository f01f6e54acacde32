//! With the `python` feature: `myoflow` (and the test binaries) find the `libpython` that pyo3 linked
//! through a run path, so they start without `LD_LIBRARY_PATH`.

fn main() {
    #[cfg(feature = "python")]
    {
        let config = pyo3_build_config::get();
        if let Some(dir) = &config.lib_dir {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
        }
    }
}
