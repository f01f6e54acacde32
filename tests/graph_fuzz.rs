//! A seeded mutator over the shipped graphs: thousands of graph files a typo, a bad edit or an
//! attacker could produce — numbers replaced by zero, negative, huge, NaN or infinite values, strings
//! by empty, long, control-character or wrong ones, lines deleted, duplicated, swapped or cut — each
//! loaded, planned, built and run for a few simulated milliseconds. Every case must end in an error
//! or a clean run: never a panic, an abort or a hang (a watchdog aborts the suite, naming the case,
//! if one takes minutes).
//!
//! The shipped graphs are copied with their model files into a scratch directory first, so a mutated
//! graph reads its real inputs and writes its files there.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use myoflow_engine::{load_str, ClockMode, Plan, RunOptions, Runtime, Span};

/// Mutated graphs per shipped graph of up to [`FULL_CASES_UP_TO`] components; larger ones (the
/// four-loop exoskeleton rack experiment, the same kinds four times over) get proportionally fewer,
/// so each graph costs about the same.
const CASES_PER_GRAPH: usize = 300;
const FULL_CASES_UP_TO: usize = 24;

/// The cases for a graph of `text`.
fn cases_for(text: &str) -> usize {
    let components = text
        .lines()
        .filter_map(|l| l.strip_prefix("[components.")?.strip_suffix(']'))
        .filter(|id| !id.contains('.'))
        .count();
    CASES_PER_GRAPH * FULL_CASES_UP_TO / components.max(FULL_CASES_UP_TO)
}
/// Simulated time each graph that builds is run for.
const RUN_FOR: Span = Span(20_000_000);
/// A case still running after this long hangs.
const WATCHDOG: Duration = Duration::from_secs(600);

const NUMBERS: [&str; 12] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "1e9",
    "4294967296",
    "0.5",
    "1e-300",
    "9223372036854775807",
];
const STRINGS: [&str; 12] = [
    "",
    "x",
    "\\u0000",
    "\\u001b[2J",
    "1e-11 Hz",
    "0 s",
    "-5 ms",
    "1 MHz",
    "src.out",
    "nope.out",
    "sub/file.csv",
    "ääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääääää",
];
const LINES: [&str; 6] = [
    "[components.extra]",
    "inputs.in = \"extra.out\"",
    "rate = \"1e-11 Hz\"",
    "feedback = true",
    "[hosts.a]",
    "params = { }",
];

/// xorshift64*: a seeded, dependency-free source of case choices.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// A byte range of the text.
type Range = (usize, usize);

/// The byte ranges of the numbers and of the string contents in `text`.
fn tokens(text: &str) -> (Vec<Range>, Vec<Range>) {
    let (mut numbers, mut strings) = (Vec::new(), Vec::new());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                    i += 1;
                }
                strings.push((start, i));
                i += 1;
            }
            c if c.is_ascii_digit()
                || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) =>
            {
                let start = i;
                i += 1;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._-+".contains(&b[i])) {
                    i += 1;
                }
                numbers.push((start, i));
            }
            _ => i += 1,
        }
    }
    (numbers, strings)
}

/// One mutation of `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let (numbers, strings) = tokens(text);
    let replace =
        |(a, b): (usize, usize), with: &str| format!("{}{with}{}", &text[..a], &text[b..]);
    let mut lines: Vec<&str> = text.lines().collect();
    match rng.below(7) {
        0 if !numbers.is_empty() => replace(
            numbers[rng.below(numbers.len())],
            NUMBERS[rng.below(NUMBERS.len())],
        ),
        1 if !strings.is_empty() => replace(
            strings[rng.below(strings.len())],
            STRINGS[rng.below(STRINGS.len())],
        ),
        2 => {
            lines.remove(rng.below(lines.len()));
            lines.join("\n")
        }
        3 => {
            let k = rng.below(lines.len());
            lines.insert(k, lines[k]);
            lines.join("\n")
        }
        4 => {
            let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
            lines.swap(a, b);
            lines.join("\n")
        }
        5 => {
            let mut cut = rng.below(text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
        _ => {
            lines.insert(rng.below(lines.len()), LINES[rng.below(LINES.len())]);
            lines.join("\n")
        }
    }
}

/// How far a case got.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Reached {
    Refused,
    Loaded,
    Built,
    Ran,
}

/// Loads, plans, builds and runs one graph text; whatever fails, fails with an error.
fn exercise(text: &str, path: &Path) -> Reached {
    let registry = myoflow_components::builtin_registry();
    let Ok(graph) = load_str(text, path, &registry) else {
        return Reached::Refused;
    };
    let Ok(plan) = Plan::from_graph(&graph) else {
        return Reached::Loaded;
    };
    if myoflow_engine::runtime::build_each_component(&graph).is_err() {
        return Reached::Loaded;
    }
    let Ok(runtime) = Runtime::build(&graph, &plan, None) else {
        return Reached::Loaded;
    };
    let duration = graph.duration.map_or(RUN_FOR, |d| d.min(RUN_FOR));
    let ran = runtime.run(RunOptions {
        clock: ClockMode::Sim,
        duration: Some(duration),
    });
    if ran.is_ok() {
        Reached::Ran
    } else {
        Reached::Built
    }
}

/// The shipped graphs (those without plugins: loading a plugin is not the loader's to fuzz) copied
/// into `dir`, with the model files they read.
fn shipped_graphs(dir: &Path) -> Vec<(PathBuf, String)> {
    let graphs = Path::new(env!("CARGO_MANIFEST_DIR")).join("graphs");
    std::fs::create_dir_all(dir.join("graphs/models")).expect("scratch directory");
    for model in std::fs::read_dir(graphs.join("models")).expect("graphs/models") {
        let model = model.expect("a model file").path();
        let name = model.file_name().expect("a file name");
        std::fs::copy(&model, dir.join("graphs/models").join(name)).expect("copy a model");
    }
    let mut shipped: Vec<(PathBuf, String)> = std::fs::read_dir(&graphs)
        .expect("graphs/")
        .map(|e| e.expect("a graph").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("a shipped graph");
            (
                dir.join("graphs").join(p.file_name().expect("a name")),
                text,
            )
        })
        .filter(|(_, text)| !text.contains("[plugins]"))
        .collect();
    shipped.sort();
    shipped
}

#[test]
fn mutated_shipped_graphs_end_in_an_error_or_a_clean_run_never_a_panic_or_a_hang() {
    // The shipped graphs write `{out}/…` and `../out/…` from their folder: here into the scratch
    // directory, wherever the target directory is, allowed as `--allow-any-output-path` would.
    myoflow_engine::component::outputs::allow_outputs_anywhere(true);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("graph-fuzz");
    myoflow_engine::component::outputs::set_output_dir(&dir.join("out"));
    let _ = std::fs::remove_dir_all(&dir);
    let graphs = shipped_graphs(&dir);
    assert!(graphs.len() >= 4, "{graphs:?}");

    let current = Arc::new(Mutex::new(String::new()));
    let done = Arc::new(AtomicBool::new(false));
    let watchdog = {
        let (current, done) = (current.clone(), done.clone());
        std::thread::spawn(move || {
            let until = std::time::Instant::now() + WATCHDOG;
            while !done.load(Ordering::Relaxed) {
                if std::time::Instant::now() > until {
                    let case = current.lock().map(|c| c.clone()).unwrap_or_default();
                    eprintln!("a mutated graph hangs; the case:\n{case}");
                    std::process::abort();
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        })
    };

    let mut rng = Rng(0x6d79_6f66_6c6f_7721);
    let mut panicked = Vec::new();
    let mut reached = [0usize; 4];
    for (path, text) in &graphs {
        for _ in 0..cases_for(text) {
            let mut case = mutate(text, &mut rng);
            for _ in 0..rng.below(3) {
                case = mutate(&case, &mut rng);
            }
            if let Ok(mut c) = current.lock() {
                c.clone_from(&case);
            }
            match catch_unwind(AssertUnwindSafe(|| exercise(&case, path))) {
                Ok(r) => reached[r as usize] += 1,
                Err(_) => panicked.push(case),
            }
        }
    }
    done.store(true, Ordering::Relaxed);
    watchdog.join().expect("the watchdog");
    let _ = std::fs::remove_dir_all(&dir);
    let cases: usize = graphs.iter().map(|(_, t)| cases_for(t)).sum();
    eprintln!(
        "{cases} mutated graphs: {} refused at load, {} loaded but not built, {} built and failed while running, {} ran cleanly",
        reached[0], reached[1], reached[2], reached[3]
    );
    // Not a vacuous fuzzer: mutations that leave a graph valid (a changed value within range, a
    // duplicated comment) run it.
    assert!(
        reached[3] * 20 >= cases,
        "only {} of {cases} ran",
        reached[3]
    );
    assert!(
        panicked.is_empty(),
        "{} of {cases} mutated graphs panicked; the first:\n{}",
        panicked.len(),
        panicked[0]
    );
}
