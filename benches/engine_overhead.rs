//! The engine's overhead per component step, and what it keeps per component, against a hand-written
//! `Vec<Box<dyn Stage>>` doing the same work in the same process. Prints a table:
//!
//!     cargo bench --bench engine_overhead
//!
//! The graph: a 1 kHz `source.signal` sine feeding a chain of N `math.gain` components (N = 20, 200,
//! 2000, 20 000), run in `sim` clock as fast as possible for about 12 million component steps (so every
//! N costs the same), median of 3 runs; "myoflow" is the tick loop's wall time over its component steps
//! (run loop only, as the baseline is: the runtime's `loop_wall`, without loading, building, starting
//! and stopping the components or the run report), "whole run" the same over `Runtime::run`'s wall time
//! with all of those but loading and building. The baseline computes the
//! same sine and the same `gain · x + offset` per stage through a boxed trait object per stage. Then the
//! mixed-rate chain (1 kHz → 400 Hz → 30 Hz, each rate a third of the chain), the teleoperation graph's
//! simulated-time speed-up, and loading a 20 000-component graph (load, plan, build: time and peak heap).
//!
//! Memory is counted by this binary's allocator: "bytes/component" is the most heap a runtime holds
//! while it runs (its statistics, made at start, included), over its components; "peak" is the most
//! heap live at once while loading.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use myoflow_engine::{load_str, ClockMode, Plan, Registry, RunOptions, Runtime, Span};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(live, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let live = LIVE.fetch_add(new_size, Ordering::Relaxed) + new_size;
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        PEAK.fetch_max(live, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Component steps each chain runs for.
const STEPS: u64 = 12_000_000;
const AMPLITUDE: f64 = 1.0;
const FREQUENCY_HZ: f64 = 7.0;
const GAIN: f64 = 1.000_001;
const OFFSET: f64 = 0.5;

/// A sine source and `n` gains, the gains' rates cycling through `rates` in thirds of the chain.
fn chain(n: usize, rates: &[&str]) -> String {
    let mut s = format!(
        "[graph]\nname = \"chain\"\n[components.src]\nkind = \"source.signal\"\nrate = \"1 kHz\"\nparams = {{ waveform = \"sine\", amplitude = {AMPLITUDE:?}, frequency_hz = {FREQUENCY_HZ:?} }}\n"
    );
    for i in 0..n {
        let rate = rates[i * rates.len() / n];
        let from = if i == 0 {
            "src".to_string()
        } else {
            format!("g{}", i - 1)
        };
        s += &format!(
            "[components.g{i}]\nkind = \"math.gain\"\nrate = \"{rate}\"\nparams = {{ gain = {GAIN:?}, offset = {OFFSET:?} }}\ninputs = {{ in = \"{from}.out\" }}\n"
        );
    }
    s
}

/// Loads, plans and builds `graph`; the runtime and the heap it holds.
fn build(graph: &str, registry: &Registry) -> (Runtime, usize) {
    let before = LIVE.load(Ordering::Relaxed);
    let g = load_str(graph, Path::new("bench.toml"), registry).expect("a valid bench graph");
    let plan = Plan::from_graph(&g).expect("plannable");
    let rt = Runtime::build(&g, &plan, None).expect("buildable");
    drop((g, plan));
    let held = LIVE.load(Ordering::Relaxed).saturating_sub(before);
    (rt, held)
}

/// What one run of a chain measured.
#[derive(Clone, Copy)]
struct Measured {
    /// Wall seconds in the tick loop (`RunReport::loop_wall`).
    loop_s: f64,
    /// Wall seconds of `Runtime::run`, starting, stopping and the report included.
    run_s: f64,
    /// Component steps.
    steps: u64,
    /// Heap per component: the most the runtime held while running, statistics made at start
    /// included.
    bytes: usize,
}

impl Measured {
    fn loop_ns(&self) -> f64 {
        self.loop_s * 1e9 / self.steps as f64
    }
    fn run_ns(&self) -> f64 {
        self.run_s * 1e9 / self.steps as f64
    }
}

/// Runs `graph` (a chain of `n` gains) for `duration`.
fn measure(graph: &str, n: usize, duration: Span, registry: &Registry) -> Measured {
    let before = LIVE.load(Ordering::Relaxed);
    let (rt, _) = build(graph, registry);
    PEAK.store(LIVE.load(Ordering::Relaxed), Ordering::Relaxed);
    let t0 = Instant::now();
    let report = rt
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: Some(duration),
        })
        .expect("runs");
    let run_s = t0.elapsed().as_secs_f64();
    let held = PEAK.load(Ordering::Relaxed).saturating_sub(before);
    Measured {
        loop_s: report.loop_wall.as_secs_f64(),
        run_s,
        steps: report.components.iter().map(|c| c.steps).sum(),
        bytes: held / (n + 1),
    }
}

/// The same work by hand: one sine, then `gain · x + offset` through a boxed stage each.
trait Stage {
    fn step(&mut self, x: f64) -> f64;
}
struct GainStage {
    gain: f64,
    offset: f64,
}
impl Stage for GainStage {
    fn step(&mut self, x: f64) -> f64 {
        self.gain * x + self.offset
    }
}

/// (wall seconds, steps) of `ticks` ticks of the hand-written chain of `n` stages.
fn baseline(n: usize, ticks: u64) -> (f64, u64) {
    let mut stages: Vec<Box<dyn Stage>> = (0..n)
        .map(|_| {
            Box::new(GainStage {
                gain: GAIN,
                offset: OFFSET,
            }) as Box<dyn Stage>
        })
        .collect();
    let mut sink = 0.0;
    let t0 = Instant::now();
    for k in 0..ticks {
        let t = k as f64 * 1e-3;
        let mut x = AMPLITUDE * (std::f64::consts::TAU * FREQUENCY_HZ * t).sin();
        for s in stages.iter_mut() {
            x = std::hint::black_box(s.step(x));
        }
        sink += x;
    }
    std::hint::black_box(sink);
    (t0.elapsed().as_secs_f64(), ticks * (n as u64 + 1))
}

fn median<T: Copy>(mut runs: Vec<(f64, T)>) -> (f64, T) {
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    runs[runs.len() / 2]
}

fn same_rate_chains(registry: &Registry) {
    println!(
        "{:>7} {:>12} {:>11} {:>11} {:>11} {:>8} {:>16}",
        "N", "steps", "myoflow", "whole run", "dyn Vec", "ratio", "bytes/component"
    );
    for n in [20usize, 200, 2000, 20_000] {
        let ticks = STEPS / (n as u64 + 1);
        let graph = chain(n, &["1 kHz"]);
        let duration = Span::from_millis(ticks);
        let _ = measure(&graph, n, Span::from_millis(10), registry); // warm-up
        let runs = (0..3)
            .map(|_| {
                let m = measure(&graph, n, duration, registry);
                (m.loop_s, m)
            })
            .collect();
        let (_, m) = median(runs);
        let (base_wall, base_steps) = median((0..3).map(|_| baseline(n, ticks)).collect());
        let (ns, base_ns) = (m.loop_ns(), base_wall * 1e9 / base_steps as f64);
        println!(
            "{n:>7} {:>12} {:>8.1} ns {:>8.1} ns {:>8.1} ns {:>7.1}x {:>16}",
            m.steps,
            ns,
            m.run_ns(),
            base_ns,
            ns / base_ns,
            m.bytes
        );
    }
}

fn mixed_rate_chain(registry: &Registry) {
    let n = 20;
    let graph = chain(n, &["1 kHz", "400 Hz", "30 Hz"]);
    let runs = (0..3)
        .map(|_| {
            let m = measure(&graph, n, Span::from_secs(60), registry);
            (m.loop_s, m)
        })
        .collect();
    let (_, m) = median(runs);
    println!(
        "mixed-rate chain (20 gains, 1 kHz → 400 Hz → 30 Hz, 60 s): {:.1} ns/step ({:.1} over the whole run), {:.0}x real time",
        m.loop_ns(),
        m.run_ns(),
        60.0 / m.run_s
    );
}

fn teleoperation(registry: &Registry) {
    let path = Path::new("graphs/emg_teleop.toml");
    let text = std::fs::read_to_string(path).expect("the teleoperation graph");
    let text = text.replace("print = true", "print = false");
    let g = load_str(&text, path, registry).expect("the graph loads");
    let plan = Plan::from_graph(&g).expect("plannable");
    let rt = Runtime::build(&g, &plan, None).expect("buildable");
    let report = rt
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: None,
        })
        .expect("runs");
    println!(
        "graphs/emg_teleop.toml: {:.1} s simulated in {:.2} s ({:.0}x real time)",
        report.simulated.as_secs_f64(),
        report.wall.as_secs_f64(),
        report.speedup()
    );
}

fn loading(registry: &Registry) {
    let n = 20_000;
    let graph = chain(n, &["1 kHz"]);
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let t0 = Instant::now();
    let (rt, held) = build(&graph, registry);
    let wall = t0.elapsed().as_secs_f64();
    let peak = PEAK.load(Ordering::Relaxed) - base;
    drop(rt);
    println!(
        "loading {n} components ({:.1} MB of TOML): {:.2} s, peak heap {:.0} MB, runtime holds {:.0} MB",
        graph.len() as f64 / 1e6,
        wall,
        peak as f64 / 1e6,
        held as f64 / 1e6
    );
}

/// `MYOFLOW_BENCH_PROFILE=N`: one run of the N-gain chain for a tenth of the steps and nothing else,
/// for a profiler (`valgrind --tool=callgrind --toggle-collect='*Partition*ticks*'`);
/// `MYOFLOW_BENCH_TICKS=K` runs K ticks instead (a long run of a large chain, whose first cold ticks
/// would otherwise weigh).
fn profile_only(registry: &Registry) -> bool {
    let Some(n) = std::env::var("MYOFLOW_BENCH_PROFILE")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    else {
        return false;
    };
    let ticks = std::env::var("MYOFLOW_BENCH_TICKS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(STEPS / 10 / (n as u64 + 1));
    let m = measure(&chain(n, &["1 kHz"]), n, Span::from_millis(ticks), registry);
    println!(
        "N = {n}: {} steps, {:.1} ns/step in the tick loop ({:.1} over the whole run), {} bytes/component",
        m.steps,
        m.loop_ns(),
        m.run_ns(),
        m.bytes
    );
    true
}

fn main() {
    let registry = myoflow_components::builtin_registry();
    if profile_only(&registry) {
        return;
    }
    println!(
        "engine overhead per component step, sim clock, median of 3 (steps: component steps run)"
    );
    same_rate_chains(&registry);
    mixed_rate_chain(&registry);
    teleoperation(&registry);
    loading(&registry);
}
