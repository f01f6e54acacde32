//! Plugins end to end: the plugin crates are built with cargo (once per run of this file, into the same
//! target directory), loaded into the real registry, and used by graphs; each way a library can be
//! refused is checked by its message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use myoflow_engine::plugin::{ABI_VERSION, ENGINE_VERSION};
use myoflow_engine::{
    load_file_with_plugins, load_plugin, load_str_with_plugins, BuildEnv, BuildError, ClockMode,
    Component, ComponentError, ComponentKind, DeclareContext, GraphError, Plan, PluginError,
    RunError, RunOptions, Runtime, Span, StepContext,
};

const PLUGINS: [&str; 6] = [
    "myoflow-plugin-notch",
    "myoflow-plugin-tkeo",
    "myoflow-plugin-faulty",
    "myoflow-plugin-wrong-version",
    "myoflow-plugin-old-abi",
    "myoflow-plugin-undeclared",
];
/// A cold build of the plugins on a 2-core machine takes a few minutes at most.
const BUILD_TIMEOUT: Duration = Duration::from_secs(900);

/// The directory holding this build profile's artifacts (`target/debug`), where the plugins land.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary has a path");
    // target/<profile>/deps/plugins-<hash>
    exe.parent()
        .and_then(Path::parent)
        .expect("test binaries live in target/<profile>/deps")
        .to_path_buf()
}

/// Builds every plugin crate once, with the cargo and target directory of this test run.
fn plugin_dir() -> &'static Path {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let profile = profile_dir();
        let target = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .parent()
            .expect("CARGO_TARGET_TMPDIR is <target>/tmp");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["build", "--quiet", "--target-dir"])
            .arg(target);
        if profile.file_name() == Some("release".as_ref()) {
            cmd.arg("--release");
        }
        for p in PLUGINS {
            cmd.args(["-p", p]);
        }
        let mut child = cmd.spawn().expect("cargo starts");
        let started = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().expect("cargo runs") {
                break status;
            }
            if started.elapsed() > BUILD_TIMEOUT {
                let _ = child.kill();
                panic!("building the plugins took over {BUILD_TIMEOUT:?}: {cmd:?}");
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        assert!(status.success(), "{cmd:?} failed: {status}");
        profile
    })
}

fn library(name: &str) -> PathBuf {
    plugin_dir().join(myoflow_engine::plugin::library_file_name(name))
}

/// The command that rebuilds `package` in this run's profile, as the loader's messages give it.
fn rebuild(package: &str) -> String {
    let release = profile_dir().file_name() == Some("release".as_ref());
    format!(
        "cargo build{} -p {package}",
        if release { " --release" } else { "" }
    )
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("plugins-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn myoflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("MYOFLOW_PLUGIN_PATH", plugin_dir())
        .args(args)
        .output()
        .expect("myoflow starts")
}

fn sim() -> RunOptions {
    RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    }
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn load_error(lib: &Path) -> String {
    let mut registry = myoflow_components::builtin_registry();
    load_plugin(lib, &mut registry).unwrap_err().to_string()
}

#[test]
fn the_emg_graph_runs_from_the_cli_with_both_plugins() {
    let out = myoflow(&["run", "graphs/emg_plugins.toml"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}\n{}", stdout, text(&out.stderr));
    for row in [["mains", "notch.powerline"], ["onset", "tkeo.onset"]] {
        let listed = stdout
            .lines()
            .any(|l| l.split_whitespace().take(2).eq(row.iter().copied()));
        assert!(listed, "no row {row:?} in:\n{stdout}");
    }
}

#[test]
fn check_and_graph_load_a_graphs_plugins_only_when_asked() {
    let _ = library("notch");
    let _ = library("tkeo");
    for tool in ["check", "graph"] {
        let refused = myoflow(&[tool, "graphs/emg_plugins.toml"]);
        assert!(!refused.status.success());
        let err = text(&refused.stderr);
        assert!(
            err.contains("graphs/emg_plugins.toml:") && err.contains("this graph loads plugins"),
            "{err}"
        );
        assert!(err.contains("pass --plugins"), "{err}");
        let loaded = myoflow(&[tool, "--plugins", "graphs/emg_plugins.toml"]);
        assert!(loaded.status.success(), "{}", text(&loaded.stderr));
    }
}

#[test]
fn list_and_describe_show_plugin_kinds_by_path_by_name_and_from_a_graph() {
    let notch = library("notch");
    let by_path = text(&myoflow(&["list", "--plugin", notch.to_str().unwrap()]).stdout);
    let line = by_path
        .lines()
        .find(|l| l.starts_with("notch.powerline "))
        .unwrap_or_else(|| panic!("{by_path}"));
    assert!(line.ends_with(&format!(
        "[plugin {}]",
        notch.canonicalize().unwrap().display()
    )));
    assert!(by_path.contains("math.gain "), "built-ins are listed too");
    let by_name = text(&myoflow(&["describe", "tkeo.onset", "--plugin", "tkeo"]).stdout);
    assert!(by_name.starts_with("tkeo.onset  (plugin "), "{by_name}");
    assert!(by_name.contains("refractory_ms"), "{by_name}");
    let from_graph = myoflow(&["list", "--graph", "graphs/emg_plugins.toml"]);
    let listed = text(&from_graph.stdout);
    assert!(
        listed.contains("notch.powerline ") && listed.contains("tkeo.onset "),
        "{listed}"
    );
    assert!(!text(&myoflow(&["list"]).stdout).contains("tkeo.onset"));
}

/// Each muscle's MVC (biceps 1–3 s, triceps 4–6 s, FCU 7–9 s, ECU 10–12 s) is found within 200 ms of
/// its start, and nothing is detected in the rest before the first one. The subject's drive rises over a
/// 300 ms ramp and then through activation dynamics, so the energy crosses the threshold partway up the
/// ramp (about 120 ms in), not at its first sample.
#[test]
fn the_emg_graph_detects_each_muscles_contraction() {
    plugin_dir();
    let dir = scratch("emg");
    std::fs::create_dir_all(dir.join("out")).unwrap();
    let graph_file = dir.join("emg_plugins.toml");
    std::fs::copy("graphs/emg_plugins.toml", &graph_file).unwrap();
    let mut registry = myoflow_components::builtin_registry();
    let (graph, plugins) = load_file_with_plugins(&graph_file, &mut registry).unwrap();
    assert_eq!(plugins.len(), 2);
    let plan = Plan::from_graph(&graph).unwrap();
    let mut runtime = Runtime::build(&graph, &plan, None).unwrap();
    let onsets = runtime.tap("onset.onset").unwrap();
    runtime.run(sim()).unwrap();
    let samples = onsets.samples();
    for (ch, mvc_start_s) in [1.0, 4.0, 7.0, 10.0].into_iter().enumerate() {
        let times: Vec<f64> = samples
            .iter()
            .filter(|(_, v)| v[ch] == 1.0)
            .map(|(t, _)| t.as_secs_f64())
            .collect();
        assert!(times.iter().all(|t| *t > 1.0), "channel {ch}: {times:?}");
        assert!(
            times
                .iter()
                .any(|t| (mvc_start_s..mvc_start_s + 0.2).contains(t)),
            "channel {ch}: onsets at {times:?}, none within 200 ms of {mvc_start_s} s"
        );
    }
}

#[test]
fn a_plugin_built_for_another_engine_is_refused_naming_both_versions() {
    let lib = library("wrong_version");
    let path = lib.canonicalize().unwrap();
    assert_eq!(
        load_error(&lib),
        format!(
            "plugin `{}` was built with myoflow-engine `0.0.0-doctored` but this myoflow was built with `{ENGINE_VERSION}`; plugins must be built with the same toolchain and engine as the program loading them: rebuild it with `{}`",
            path.display(),
            rebuild("myoflow-plugin-wrong-version")
        )
    );
}

/// A plugin built against the engine before the component API v2 carries ABI version 1; the loader
/// reads that from the declaration's header, which every ABI version keeps, and goes no further.
#[test]
fn a_plugin_built_for_the_previous_abi_is_refused_naming_both_abi_versions() {
    let lib = library("old_abi");
    let path = lib.canonicalize().unwrap();
    let rebuild = rebuild("myoflow-plugin-old-abi");
    assert_eq!(
        load_error(&lib),
        format!(
            "plugin `{}` was built with plugin ABI version `1` but this myoflow was built with `{ABI_VERSION}`; plugins must be built with the same toolchain and engine as the program loading them: rebuild it with `{rebuild}`",
            path.display()
        )
    );

    // Named by a graph: the error is at its line, and the plugin's error is kept as the source.
    let file = scratch("old-abi").join("old_abi.toml");
    std::fs::write(
        &file,
        format!(
            "[graph]\nname = \"old_abi\"\n\n[plugins]\npaths = [\"{}\"]\n",
            lib.display()
        ),
    )
    .unwrap();
    let mut registry = myoflow_components::builtin_registry();
    let errors = load_file_with_plugins(&file, &mut registry).unwrap_err();
    assert_eq!(errors.0.len(), 1, "{errors}");
    let GraphError::Plugin { at, source } = &errors.0[0] else {
        panic!("expected a plugin error, got {}", errors.0[0]);
    };
    assert_eq!(at.to_string(), format!("{}:5:10", file.display()));
    match source.downcast_ref::<PluginError>() {
        Some(PluginError::Incompatible {
            path: p,
            what,
            plugin,
            host,
            rebuild: command,
        }) => {
            assert_eq!(
                (p, *what, plugin.as_str(), host.as_str(), command),
                (
                    &path,
                    "plugin ABI version",
                    "1",
                    ABI_VERSION.to_string().as_str(),
                    &rebuild
                )
            );
        }
        other => panic!("expected PluginError::Incompatible, got {other:?}"),
    }
    assert!(
        !registry.kinds().any(|k| k.origin.contains("old_abi")),
        "nothing was registered from it"
    );
}

#[test]
fn a_library_without_the_declaration_is_refused() {
    let lib = library("undeclared");
    assert_eq!(
        load_error(&lib),
        format!(
            "`{}` is a shared library but not a myoflow plugin: it exports no `myoflow_plugin_declaration`; add `myoflow_engine::export_plugin!(register);` to its lib.rs",
            lib.canonicalize().unwrap().display()
        )
    );
}

#[test]
fn a_text_file_is_not_a_library() {
    let file = scratch("text").join(myoflow_engine::plugin::library_file_name("notes"));
    std::fs::write(&file, "These are notes, not machine code.\n").unwrap();
    assert_eq!(
        load_error(&file),
        format!(
            "`{}` is not a shared library (it is not an ELF, Mach-O or PE file); a plugin is the .so/.dylib/.dll file `cargo build` makes from a cdylib crate",
            file.canonicalize().unwrap().display()
        )
    );
}

#[test]
fn a_missing_file_and_an_unknown_name_are_reported_at_their_lines() {
    let text = "[graph]\nname = \"g\"\n\n[plugins]\nnames = [\"no_such_plugin\"]\npaths = [\"nowhere/libgone.so\"]\n";
    let graph = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs/missing.toml");
    let mut registry = myoflow_components::builtin_registry();
    let errors = load_str_with_plugins(text, &graph, &mut registry)
        .unwrap_err()
        .to_string();
    let lines: Vec<&str> = errors.lines().collect();
    assert_eq!(lines.len(), 2, "{errors}");
    let file = myoflow_engine::plugin::library_file_name("no_such_plugin");
    assert!(
        lines[0].starts_with(&format!(
            "error: {}:5:10: no plugin library `{file}` for plugin `no_such_plugin` in ",
            graph.display()
        )),
        "{errors}"
    );
    assert!(lines[0].contains("/target/debug`"), "{errors}");
    assert_eq!(
        lines[1],
        format!(
            "error: {}:6:10: plugin library `{}` does not exist",
            graph.display(),
            graph.parent().unwrap().join("nowhere/libgone.so").display()
        )
    );
}

/// A graph using `faulty.panic` with `params`, feeding `math.gain`.
fn faulty_graph(name: &str, params: &str) -> PathBuf {
    let dir = scratch(name);
    let file = dir.join("faulty.toml");
    let lib = library("faulty");
    std::fs::write(
        &file,
        format!(
            "[graph]\nname = \"{name}\"\nduration = \"1 s\"\n\n[plugins]\npaths = [\"{}\"]\n\n[components.boom]\nkind = \"faulty.panic\"\nrate = \"100 Hz\"\nparams = {{ {params} }}\n\n[components.after]\nkind = \"math.gain\"\nrate = \"100 Hz\"\ninputs = {{ in = \"boom.ticks\" }}\n",
            lib.display()
        ),
    )
    .unwrap();
    file
}

fn run_graph(file: &Path) -> Result<(), String> {
    let mut registry = myoflow_components::builtin_registry();
    let (graph, _plugins) =
        load_file_with_plugins(file, &mut registry).map_err(|e| e.to_string())?;
    let plan = Plan::from_graph(&graph).map_err(|e| e.to_string())?;
    let runtime = Runtime::build(&graph, &plan, None).map_err(|e| e.to_string())?;
    match runtime.run(sim()) {
        Ok(_) => Ok(()),
        Err(e @ RunError::Panicked { .. }) => Err(e.to_string()),
        Err(e) => panic!("expected a contained panic, got {e}"),
    }
}

#[test]
fn a_panic_in_a_plugin_component_stops_the_graph_naming_it() {
    let file = faulty_graph("step", "panic_after_ticks = 3");
    assert_eq!(
        run_graph(&file).unwrap_err(),
        "component `boom` (faulty.panic) panicked at 0.030000 s: faulty.panic was asked to panic at tick 3; the graph was stopped"
    );
    let file = faulty_graph("start", "panic_in = \"start\"");
    assert!(run_graph(&file).unwrap_err().ends_with(
        "panicked at 0.000000 s: faulty.panic was asked to panic in start; the graph was stopped"
    ));
    let file = faulty_graph("stop", "panic_in = \"stop\"");
    assert!(run_graph(&file)
        .unwrap_err()
        .contains("panicked at 1.000000 s: faulty.panic was asked to panic in stop"));
}

/// A panic in the plugin's `declare` or `build` is caught on the plugin's side and becomes a load
/// error naming the component, in the library and from the CLI alike.
#[test]
fn a_panic_while_checking_params_or_building_is_a_load_error() {
    let file = faulty_graph("declare", "panic_in = \"declare\"");
    let declare = format!(
        "error: {}:8:13: component `boom` (faulty.panic): the kind's code panicked while checking its params: faulty.panic was asked to panic in declare",
        file.display()
    );
    assert_eq!(run_graph(&file).unwrap_err(), declare);
    let out = myoflow(&["run", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains(&declare),
        "{}",
        text(&out.stderr)
    );

    let file = faulty_graph("build", "panic_in = \"build\"");
    let build = format!(
        "error: {}:8:13: component `boom` (faulty.panic) could not be built: the kind's code panicked while building the component: faulty.panic was asked to panic while building",
        file.display()
    );
    assert_eq!(run_graph(&file).unwrap_err(), build);
    let out = myoflow(&["run", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains(&build), "{}", text(&out.stderr));
}

#[test]
fn a_plugin_panic_ends_the_cli_with_an_error_not_an_abort() {
    let file = faulty_graph("cli", "panic_after_ticks = 5");
    let out = myoflow(&["run", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains(
        "component `boom` (faulty.panic) panicked at 0.050000 s: faulty.panic was asked to panic at tick 5"
    ));
}

#[test]
fn the_library_stays_loaded_until_the_last_component_is_dropped() {
    let file = faulty_graph("lifetime", "panic_in = \"never\"");
    let mut registry = myoflow_components::builtin_registry();
    let (graph, plugins) = load_file_with_plugins(&file, &mut registry).unwrap();
    let handle = plugins[0].handle();
    let plan = Plan::from_graph(&graph).unwrap();
    let runtime = Runtime::build(&graph, &plan, None).unwrap();
    drop((registry, plugins, plan, graph));
    assert!(
        handle.is_loaded(),
        "the runtime's components hold the library"
    );
    let report = runtime
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: Some(Span::from_millis(100)),
        })
        .unwrap();
    assert!(report.table().contains("faulty.panic"));
    assert!(
        !handle.is_loaded(),
        "unloaded once the last component is gone"
    );
}

/// A host-side kind named like the plugin's.
struct Impostor;
#[derive(myoflow_engine::serde::Deserialize, myoflow_engine::schemars::JsonSchema)]
#[serde(crate = "myoflow_engine::serde")]
#[schemars(crate = "myoflow_engine::schemars")]
struct NoParams {}
impl Component for Impostor {
    fn step(&mut self, _: &mut StepContext<'_>) -> Result<(), ComponentError> {
        Ok(())
    }
}
impl ComponentKind for Impostor {
    type Params = NoParams;
    /// No ports.
    type Ports = ();
    const KIND: &'static str = "faulty.panic";
    const DOC: &'static str = "Takes the name of the fixture plugin's kind.";
    fn declare(_: &NoParams, _: &mut DeclareContext<'_>) -> Result<(), BuildError> {
        Ok(())
    }
    fn build(_: &NoParams, _: (), _: &BuildEnv) -> Result<Self, BuildError> {
        Ok(Impostor)
    }
}

#[test]
fn kind_clashes_name_both_origins() {
    let lib = library("faulty");
    let path = lib.canonicalize().unwrap();
    let mut registry = myoflow_components::builtin_registry();
    registry.register::<Impostor>().unwrap();
    assert_eq!(
        load_plugin(&lib, &mut registry).unwrap_err().to_string(),
        format!(
            "plugin `{p}` could not register its kinds: kind `faulty.panic` from plugin {p} clashes with `faulty.panic` from built-in; rename one of them",
            p = path.display()
        )
    );

    let copy = scratch("clash").join(myoflow_engine::plugin::library_file_name("faulty_copy"));
    std::fs::copy(&lib, &copy).unwrap();
    let copy = copy.canonicalize().unwrap();
    let mut registry = myoflow_components::builtin_registry();
    let first = load_plugin(&lib, &mut registry).unwrap();
    assert_eq!(first.kinds, vec!["faulty.panic".to_string()]);
    let again = load_plugin(&lib, &mut registry).unwrap();
    assert_eq!(
        again.kinds, first.kinds,
        "the same file twice is one plugin"
    );
    assert_eq!(
        load_plugin(&copy, &mut registry).unwrap_err().to_string(),
        format!(
            "plugin `{c}` could not register its kinds: kind `faulty.panic` from plugin {c} clashes with `faulty.panic` from plugin {p}; rename one of them",
            c = copy.display(),
            p = path.display()
        )
    );
}
