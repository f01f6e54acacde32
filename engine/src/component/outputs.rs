//! Where a graph may write: under the graph file's directory, the directory `myoflow` runs in or
//! the run's output directory, unless the user allows any path. A graph from someone else cannot
//! overwrite `~/.bashrc` or another project's files with a `path = "../../../…"`.
//!
//! The output directory: a path in params that starts with `{out}` (`table_path = "{out}/table.md"`)
//! lies in the run's output directory — `myoflow run --out DIR`, by default `out/<graph file's
//! stem>` in the current directory (`out` for a component built outside the command line). Every
//! path a component declared it writes is remembered, so a run can list the files it wrote.

use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

static ANYWHERE: AtomicBool = AtomicBool::new(false);
static RESULTS_ON_STDOUT: AtomicBool = AtomicBool::new(true);
static OUT_DIR: Mutex<Option<PathBuf>> = Mutex::new(None);
static DECLARED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Whether components print their result tables on standard output (`print = true`); off when a
/// command prints JSON there (`myoflow run --json`), which carries the tables instead.
pub fn set_results_on_stdout(on: bool) {
    RESULTS_ON_STDOUT.store(on, Ordering::SeqCst);
}

/// Prints a component's result table on standard output, unless results go elsewhere
/// ([`set_results_on_stdout`]).
pub fn print_result(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    if RESULTS_ON_STDOUT.load(Ordering::SeqCst) {
        std::io::stdout().lock().write_all(text.as_bytes())?;
    }
    Ok(())
}

/// The placeholder for the run's output directory at the start of a path in params.
pub const OUT: &str = "{out}";

/// Sets the output directory `{out}` stands for in the graphs loaded from now on.
pub fn set_output_dir(dir: &Path) {
    *OUT_DIR.lock().unwrap_or_else(|e| e.into_inner()) = Some(dir.to_path_buf());
}

/// The directory `{out}` stands for.
pub fn output_dir() -> PathBuf {
    OUT_DIR
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clone()
        .unwrap_or_else(|| PathBuf::from("out"))
}

/// The rest of `path` after a leading `{out}`, when it has one.
pub(crate) fn strip_out(path: &Path) -> Option<&Path> {
    path.strip_prefix(OUT).ok()
}

/// Remembers that a component will write `path` (a file, or a directory it writes files into).
pub(crate) fn declare_output(path: &Path) {
    DECLARED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path.to_path_buf());
}

/// Every output path the components of the graphs loaded so far declared, in order, once each.
pub fn declared_outputs() -> Vec<PathBuf> {
    let mut all = DECLARED.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let mut seen = std::collections::HashSet::new();
    all.retain(|p| seen.insert(p.clone()));
    all
}

/// Lets every graph loaded from now on write anywhere (`myoflow run --allow-any-output-path`).
pub fn allow_outputs_anywhere(allow: bool) {
    ANYWHERE.store(allow, Ordering::SeqCst);
}

/// `path` made absolute against the current directory, with `.` and `..` resolved lexically.
fn normalized(path: &Path) -> PathBuf {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut out = PathBuf::new();
    for part in absolute.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Checks that output `path` (already resolved against `graph_dir`) lies under `graph_dir` or the
/// current directory; the message says how to allow it otherwise.
pub(crate) fn check_output(path: &Path, graph_dir: &Path) -> Result<(), String> {
    if ANYWHERE.load(Ordering::SeqCst) {
        return Ok(());
    }
    let target = normalized(path);
    let roots = [normalized(graph_dir), normalized(Path::new("."))];
    let out = OUT_DIR.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let chosen = out.map(|o| normalized(&o));
    if roots
        .iter()
        .chain(&chosen)
        .any(|root| target.starts_with(root))
    {
        return Ok(());
    }
    Err(format!(
        "writes to `{}`, outside the graph's directory `{}` and the current directory `{}`; \
         write under one of them (or under --out DIR, as `{{out}}/…`), or pass \
         --allow-any-output-path if you trust this graph",
        target.display(),
        roots[0].display(),
        roots[1].display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_under_the_graph_or_the_current_directory_pass_and_others_are_refused() {
        let here = std::env::current_dir().unwrap();
        let graph_dir = Path::new("/srv/lab/graphs");
        assert!(check_output(&graph_dir.join("out/run.csv"), graph_dir).is_ok());
        assert!(check_output(&here.join("out/run.csv"), graph_dir).is_ok());
        assert!(check_output(Path::new("out/run.csv"), graph_dir).is_ok());
        let escape = graph_dir.join("../../../etc/cron.d/x");
        let err = check_output(&escape, graph_dir).unwrap_err();
        assert!(err.contains("writes to `/etc/cron.d/x`, outside"), "{err}");
        assert!(check_output(Path::new("/tmp/x.csv"), graph_dir).is_err());
    }
}
