//! Finding a plugin library from what a graph or command line says.

use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::error::PluginError;

/// A plugin as a graph or command line names it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PluginRef {
    /// A library file; relative paths are taken from a base directory (the graph file's).
    Path(PathBuf),
    /// A library name, `notch` for `libnotch.so` (`notch.dll` on Windows), found by [`PluginSearch`].
    Name(String),
}

impl PluginRef {
    /// Reads a command-line argument: a path if it has a directory separator or ends in the platform's
    /// library suffix (`.so`), else a name.
    pub fn from_arg(arg: &str) -> PluginRef {
        if arg.contains('/') || arg.contains(std::path::MAIN_SEPARATOR) || arg.ends_with(DLL_SUFFIX)
        {
            PluginRef::Path(PathBuf::from(arg))
        } else {
            PluginRef::Name(arg.to_string())
        }
    }
}

/// The file name cargo gives the cdylib of library `name` on this platform: `libnotch.so`,
/// `libnotch.dylib`, `notch.dll`. Dashes become underscores, as cargo does.
pub fn library_file_name(name: &str) -> String {
    format!("{DLL_PREFIX}{}{DLL_SUFFIX}", name.replace('-', "_"))
}

/// Where plugin names are looked up, in order:
///
/// 1. each directory of `MYOFLOW_PLUGIN_PATH` (`:`-separated, `;` on Windows), first match wins;
/// 2. the cargo workspace's `target/release` and `target/debug` (`$CARGO_TARGET_DIR` if set): when
///    both hold the library, the one built most recently. The workspace is the nearest ancestor of
///    `base_dir` (the graph file's directory; the current directory for `--plugin NAME`) whose
///    `Cargo.toml` has a `[workspace]`. A graph outside any workspace finds names only through
///    `MYOFLOW_PLUGIN_PATH`: the directory a command happens to run in never adds libraries.
#[derive(Clone, Debug, Default)]
pub struct PluginSearch {
    /// Searched in order; the first that holds the file wins.
    pub dirs: Vec<PathBuf>,
    /// Searched after `dirs`; the most recently modified match wins.
    pub build_dirs: Vec<PathBuf>,
}

impl PluginSearch {
    /// The search for a graph in `base_dir`, from the environment.
    pub fn from_env(base_dir: &Path) -> PluginSearch {
        let dirs = std::env::var_os("MYOFLOW_PLUGIN_PATH")
            .map(|v| {
                std::env::split_paths(&v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default();
        let build_dirs = match find_workspace(base_dir) {
            None => Vec::new(),
            Some(ws) => {
                let target = match std::env::var_os("CARGO_TARGET_DIR") {
                    Some(t) => ws.join(t),
                    None => ws.join("target"),
                };
                vec![target.join("release"), target.join("debug")]
            }
        };
        PluginSearch { dirs, build_dirs }
    }

    /// Every directory searched, in order, for messages.
    pub fn searched(&self) -> Vec<PathBuf> {
        self.dirs.iter().chain(&self.build_dirs).cloned().collect()
    }

    /// The library file `plugin` refers to; relative paths are joined to `base_dir`. A path is returned
    /// as given (a missing file is reported when it is loaded); a name must be found.
    pub fn resolve(&self, plugin: &PluginRef, base_dir: &Path) -> Result<PathBuf, PluginError> {
        match plugin {
            PluginRef::Path(p) if p.is_absolute() => Ok(p.clone()),
            PluginRef::Path(p) => Ok(base_dir.join(p)),
            PluginRef::Name(name) => {
                let ok = !name.is_empty()
                    && name
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
                if !ok {
                    return Err(PluginError::BadName(name.clone()));
                }
                let file = library_file_name(name);
                if let Some(found) = self
                    .dirs
                    .iter()
                    .map(|d| d.join(&file))
                    .find(|p| p.is_file())
                {
                    return Ok(found);
                }
                let newest = self
                    .build_dirs
                    .iter()
                    .map(|d| d.join(&file))
                    .filter_map(|p| Some((modified(&p)?, p)))
                    .max_by_key(|(t, _)| *t);
                match newest {
                    Some((_, p)) => Ok(p),
                    None => Err(PluginError::NotFound {
                        name: name.clone(),
                        file,
                        searched: self.searched(),
                    }),
                }
            }
        }
    }
}

fn modified(p: &Path) -> Option<SystemTime> {
    let meta = std::fs::metadata(p).ok().filter(|m| m.is_file())?;
    meta.modified().ok().or(Some(SystemTime::UNIX_EPOCH))
}

/// The nearest ancestor of `dir` whose `Cargo.toml` declares a `[workspace]`.
fn find_workspace(dir: &Path) -> Option<PathBuf> {
    let dir = std::fs::canonicalize(dir).ok()?;
    dir.ancestors()
        .find(|d| {
            std::fs::read_to_string(d.join("Cargo.toml"))
                .is_ok_and(|t| t.lines().any(|l| l.trim() == "[workspace]"))
        })
        .map(Path::to_path_buf)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs::File;
    use std::time::Duration;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("myoflow-resolve-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn arguments_with_a_separator_or_library_suffix_are_paths() {
        assert_eq!(
            PluginRef::from_arg("notch"),
            PluginRef::Name("notch".into())
        );
        assert_eq!(
            PluginRef::from_arg("./libnotch.so"),
            PluginRef::Path("./libnotch.so".into())
        );
        let bare = library_file_name("notch");
        assert_eq!(PluginRef::from_arg(&bare), PluginRef::Path(bare.into()));
    }

    #[test]
    fn names_map_to_the_platform_library_file_with_dashes_as_underscores() {
        if cfg!(target_os = "linux") {
            assert_eq!(library_file_name("tkeo"), "libtkeo.so");
            assert_eq!(library_file_name("emg-notch"), "libemg_notch.so");
        }
    }

    #[test]
    fn relative_paths_are_taken_from_the_graph_directory() {
        let s = PluginSearch::default();
        let p = s
            .resolve(&PluginRef::Path("plug/libx.so".into()), Path::new("/g"))
            .unwrap();
        assert_eq!(p, PathBuf::from("/g/plug/libx.so"));
    }

    #[test]
    fn plugin_path_directories_come_first_in_order() {
        let d = scratch("order");
        let (a, b, build) = (d.join("a"), d.join("b"), d.join("build"));
        for dir in [&a, &b, &build] {
            std::fs::create_dir_all(dir).unwrap();
        }
        let file = library_file_name("notch");
        File::create(b.join(&file)).unwrap();
        File::create(build.join(&file)).unwrap();
        let s = PluginSearch {
            dirs: vec![a.clone(), b.clone()],
            build_dirs: vec![build.clone()],
        };
        let found = s.resolve(&PluginRef::Name("notch".into()), &d).unwrap();
        assert_eq!(found, b.join(&file));
        File::create(a.join(&file)).unwrap();
        let found = s.resolve(&PluginRef::Name("notch".into()), &d).unwrap();
        assert_eq!(found, a.join(&file));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn between_release_and_debug_the_newest_build_wins() {
        let d = scratch("newest");
        let (release, debug) = (d.join("release"), d.join("debug"));
        std::fs::create_dir_all(&release).unwrap();
        std::fs::create_dir_all(&debug).unwrap();
        let file = library_file_name("tkeo");
        let now = SystemTime::now();
        let old = File::create(release.join(&file)).unwrap();
        old.set_modified(now - Duration::from_secs(60)).unwrap();
        let new = File::create(debug.join(&file)).unwrap();
        new.set_modified(now).unwrap();
        let s = PluginSearch {
            dirs: vec![],
            build_dirs: vec![release.clone(), debug.clone()],
        };
        let found = s.resolve(&PluginRef::Name("tkeo".into()), &d).unwrap();
        assert_eq!(found, debug.join(&file));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_name_found_nowhere_lists_every_directory_searched() {
        let s = PluginSearch {
            dirs: vec!["/p1".into()],
            build_dirs: vec!["/w/target/release".into(), "/w/target/debug".into()],
        };
        let err = s
            .resolve(&PluginRef::Name("nothere".into()), Path::new("/"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            format!(
                "no plugin library `{}` for plugin `nothere` in `/p1`, `/w/target/release`, `/w/target/debug`; build it with `cargo build -p <its package>` or add its directory to MYOFLOW_PLUGIN_PATH",
                library_file_name("nothere")
            )
        );
        let bad = s
            .resolve(&PluginRef::Name("../x".into()), Path::new("/"))
            .unwrap_err();
        assert!(matches!(bad, PluginError::BadName(_)));
    }

    #[test]
    fn a_graph_outside_any_workspace_searches_no_build_directory() {
        // Even when the command runs inside this workspace: the current directory adds nothing.
        let outside = scratch("outside");
        assert_eq!(find_workspace(&outside), None);
        assert!(PluginSearch::from_env(&outside).build_dirs.is_empty());
    }

    #[test]
    fn the_workspace_is_the_nearest_ancestor_declaring_one() {
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let ws = find_workspace(&here).unwrap();
        assert!(ws.join("engine").is_dir(), "{}", ws.display());
    }
}
