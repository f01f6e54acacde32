//! What a run wrote: the files under the output paths its components declared that are new or
//! changed since before the run, and the Markdown tables among them.

use std::collections::BTreeMap;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// How deep a declared output directory is searched for the files a run wrote into it.
const MAX_DEPTH: usize = 3;
/// The most files a run lists.
const MAX_FILES: usize = 10_000;

/// A file's identity and state: a rewrite (or an atomic replace, a new inode) changes it.
type Stamp = (i64, i64, u64, u64);

/// The files under some paths, each with its [`Stamp`].
pub struct Snapshot(BTreeMap<PathBuf, Stamp>);

impl Snapshot {
    /// The files under the output paths the loaded graph's components declared, and `extra`.
    pub fn of_outputs(extra: &[PathBuf]) -> Snapshot {
        let mut files = BTreeMap::new();
        let declared = myoflow_engine::component::outputs::declared_outputs();
        for path in declared.iter().chain(extra) {
            collect(path, MAX_DEPTH, &mut files);
        }
        Snapshot(files)
    }

    /// The files of `after` that are not in `self` or differ from it, sorted.
    pub fn changed_in(&self, after: &Snapshot) -> Vec<PathBuf> {
        after
            .0
            .iter()
            .filter(|(path, stamp)| self.0.get(*path) != Some(stamp))
            .map(|(path, _)| path.clone())
            .collect()
    }
}

fn collect(path: &Path, depth: usize, out: &mut BTreeMap<PathBuf, Stamp>) {
    let Ok(meta) = std::fs::metadata(path) else {
        return;
    };
    if meta.is_file() {
        if out.len() < MAX_FILES {
            let stamp = (meta.mtime(), meta.mtime_nsec(), meta.ino(), meta.len());
            out.insert(path.to_path_buf(), stamp);
        }
        return;
    }
    if !meta.is_dir() || depth == 0 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(path) else {
        return;
    };
    for entry in entries.flatten() {
        collect(&entry.path(), depth - 1, out);
    }
}

/// A Markdown table: its header cells and rows of cells, as written.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// The pipe tables of a Markdown text, in order (a header row, a `|---|` rule, then rows).
pub fn markdown_tables(text: &str) -> Vec<Table> {
    let mut tables = Vec::new();
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let mut k = 0;
    while k + 1 < lines.len() {
        if is_row(lines[k]) && is_rule(lines[k + 1]) {
            let header = cells(lines[k]);
            let mut rows = Vec::new();
            k += 2;
            while k < lines.len() && is_row(lines[k]) {
                rows.push(cells(lines[k]));
                k += 1;
            }
            tables.push(Table { header, rows });
        } else {
            k += 1;
        }
    }
    tables
}

fn is_row(line: &str) -> bool {
    line.starts_with('|') && line.ends_with('|') && line.len() > 1
}

fn is_rule(line: &str) -> bool {
    is_row(line) && line.chars().all(|c| matches!(c, '|' | '-' | ':' | ' ')) && line.contains('-')
}

fn cells(line: &str) -> Vec<String> {
    line.trim_matches('|')
        .split('|')
        .map(|c| c.trim().to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pipe_tables_are_read_with_their_header_and_rows_and_prose_is_skipped() {
        let text = "# Title\n\nsome prose | with a pipe\n\n| target | RMS (mm) |\n|---|---:|\n| T1 | 12.5 |\n| T2 | 9.0 |\n\nmore\n| a |\n| - |\n| 1 |\n";
        let tables = markdown_tables(text);
        assert_eq!(tables.len(), 2);
        assert_eq!(tables[0].header, ["target", "RMS (mm)"]);
        assert_eq!(tables[0].rows, [["T1", "12.5"], ["T2", "9.0"]]);
        assert_eq!(tables[1].rows, [["1"]]);
    }

    #[test]
    fn only_new_and_changed_files_are_listed() {
        let dir = std::env::temp_dir().join(format!("myoflow-written-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("figs")).unwrap();
        std::fs::write(dir.join("kept.md"), "kept").unwrap();
        std::fs::write(dir.join("replaced.md"), "old").unwrap();
        let mut before = BTreeMap::new();
        collect(&dir, MAX_DEPTH, &mut before);
        std::fs::write(dir.join("figs/a.svg"), "new").unwrap();
        std::fs::write(dir.join("next.tmp"), "replacement").unwrap();
        std::fs::rename(dir.join("next.tmp"), dir.join("replaced.md")).unwrap();
        let mut after = BTreeMap::new();
        collect(&dir, MAX_DEPTH, &mut after);
        let changed = Snapshot(before).changed_in(&Snapshot(after));
        assert_eq!(changed, [dir.join("figs/a.svg"), dir.join("replaced.md")]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
