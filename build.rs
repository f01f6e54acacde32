//! With the `python` feature: `myoflow` and the test binaries find the `libpython` that pyo3 linked
//! through a run path (the folder `myoflow-components-python`'s build script found), so they start
//! without `LD_LIBRARY_PATH`.

fn main() {
    println!("cargo:rerun-if-env-changed=DEP_MYOFLOW_PYTHON_LIBDIR");
    if let Ok(dir) = std::env::var("DEP_MYOFLOW_PYTHON_LIBDIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
