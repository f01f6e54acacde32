//! The scheduler and the resamplers through real graphs: exact values on a 30 Hz → 1 kHz → 400 Hz chain,
//! producers before consumers, feedback delivering the previous value, determinism, thread groups.

mod support;

use std::path::Path;

use myoflow_engine::Percentiles;
use myoflow_engine::{load_str, ClockMode, Plan, Resample, RunOptions, Runtime, Span, Time};

fn runtime(text: &str) -> Runtime {
    let reg = support::registry();
    let g = load_str(text, Path::new("test.toml"), &reg).unwrap();
    let plan = Plan::from_graph(&g).unwrap();
    Runtime::build(&g, &plan, None).unwrap()
}

fn run(rt: Runtime) {
    rt.run(RunOptions {
        clock: ClockMode::Sim,
        duration: None,
    })
    .unwrap();
}

const CHAIN: &str = r#"
[graph]
name = "chain"
duration = "200 ms"

[components.tracker]
kind = "test.ramp"
rate = "30 Hz"

[components.fast]
kind = "test.pass"
rate = "1 kHz"
inputs.in = { from = "tracker.out", resample = "linear" }

[components.robot]
kind = "test.pass"
rate = "400 Hz"
inputs = { in = "fast.out" }
"#;

/// The ramp value (time in seconds) `linear` gives at consumer time `t_ns`: the ramp one 30 Hz period
/// (33 333 333 ns, rounded down) earlier, never before 0.
fn linear_of_ramp(t_ns: u64) -> f64 {
    t_ns.saturating_sub(33_333_333) as f64 * 1e-9
}

#[test]
fn thirty_hz_to_one_khz_to_400_hz_chain_has_exact_values() {
    let mut rt = runtime(CHAIN);
    let fast = rt.tap("fast.out").unwrap();
    let robot = rt.tap("robot.out").unwrap();
    run(rt);

    let fast = fast.samples();
    assert_eq!(fast.len(), 200);
    for (j, (t, v)) in fast.iter().enumerate() {
        assert_eq!(*t, Time(j as u64 * 1_000_000));
        let want = linear_of_ramp(t.as_nanos());
        assert!(
            (v[0] - want).abs() < 1e-12,
            "1 kHz tick {j}: {} != {want}",
            v[0]
        );
    }

    // 400 Hz: the default policy downsampling f64 is `mean` over the 1 kHz samples in (t − 2.5 ms, t].
    let robot = robot.samples();
    assert_eq!(robot.len(), 80);
    for (i, (t, v)) in robot.iter().enumerate() {
        assert_eq!(*t, Time(i as u64 * 2_500_000));
        let lo = if i == 0 {
            0
        } else {
            (i as u64 - 1) * 2_500_000 + 1
        };
        let js: Vec<u64> = (0..200u64)
            .map(|j| j * 1_000_000)
            .filter(|&tj| tj >= lo && tj <= t.as_nanos())
            .collect();
        let want = js.iter().map(|&tj| linear_of_ramp(tj)).sum::<f64>() / js.len() as f64;
        assert!(
            (v[0] - want).abs() < 1e-12,
            "400 Hz tick {i}: {} != {want}",
            v[0]
        );
    }
}

#[test]
fn the_plan_names_the_resampler_of_every_link() {
    let reg = support::registry();
    let g = load_str(CHAIN, Path::new("test.toml"), &reg).unwrap();
    let plan = Plan::from_graph(&g).unwrap();
    let policies: Vec<(Resample, bool)> =
        plan.links.iter().map(|l| (l.policy, l.defaulted)).collect();
    assert_eq!(
        policies,
        vec![(Resample::Linear, false), (Resample::Mean, true)]
    );
    assert_eq!(g.order, vec![0, 1, 2]);
}

#[test]
fn producers_run_before_consumers_even_when_written_after_them() {
    let mut rt = runtime(
        r#"
[graph]
name = "order"
duration = "5 ms"
[components.consumer]
kind = "test.pass"
rate = "1 kHz"
inputs = { in = "producer.out" }
[components.producer]
kind = "test.ramp"
rate = "1 kHz"
"#,
    );
    let out = rt.tap("consumer.out").unwrap();
    run(rt);
    // Same instant, no delay: the consumer sees the producer's sample of this very tick.
    assert_eq!(out.channel(0), vec![0.0, 0.001, 0.002, 0.003, 0.004]);
}

#[test]
fn a_feedback_link_delivers_the_previous_value() {
    // acc.out = ramp + previous acc.out: a running sum of the ramp, one tick behind through the loop.
    let mut rt = runtime(
        r#"
[graph]
name = "loop"
duration = "4 ms"
[components.ramp]
kind = "test.ramp"
rate = "1 kHz"
[components.acc]
kind = "test.pass"
rate = "1 kHz"
inputs.in = "ramp.out"
inputs.aux = { from = "acc.out", feedback = true }
"#,
    );
    let out = rt.tap("acc.out").unwrap();
    run(rt);
    let got = out.channel(0);
    let want = [0.0, 0.001, 0.003, 0.006];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-15, "{got:?}");
    }
}

#[test]
fn window_inputs_receive_every_sample_since_the_last_tick() {
    let mut rt = runtime(
        r#"
[graph]
name = "window"
duration = "100 ms"
[components.src]
kind = "test.ramp"
rate = "1 kHz"
[components.block]
kind = "test.block_sum"
rate = "30 Hz"
inputs = { in = "src.out" }
"#,
    );
    let out = rt.tap("block.out").unwrap();
    run(rt);
    let s = out.samples();
    // 30 Hz ticks at 0, 33.333333, 66.666666 ms: blocks of 1, 33 and 33 samples; every sample counted once.
    let counts: Vec<f64> = s.iter().map(|(_, v)| v[1]).collect();
    assert_eq!(counts, vec![1.0, 33.0, 33.0]);
    let sum_ms: f64 = s.iter().map(|(_, v)| v[0]).sum::<f64>() * 1000.0;
    assert!((sum_ms - (0..=66).sum::<u64>() as f64).abs() < 1e-9);
}

#[test]
fn non_finite_outputs_never_reach_consumers() {
    let mut rt = runtime(
        r#"
[graph]
name = "nan"
duration = "6 ms"
[components.bad]
kind = "test.nan"
rate = "1 kHz"
[components.next]
kind = "test.pass"
rate = "1 kHz"
inputs = { in = "bad.out" }
"#,
    );
    let out = rt.tap("next.out").unwrap();
    let report = rt
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: None,
        })
        .unwrap();
    // Ticks 2 and 5 produce NaN: dropped, the consumer holds the previous value.
    assert_eq!(out.channel(0), vec![0.0, 1.0, 1.0, 3.0, 4.0, 4.0]);
    assert_eq!(
        report
            .components
            .iter()
            .find(|c| c.id == "bad")
            .unwrap()
            .rejected,
        2
    );
}

const NOISY: &str = r#"
[graph]
name = "noisy"
duration = "300 ms"
seed = 7
[components.noise]
kind = "test.noise"
rate = "1 kHz"
GROUP_A
[components.lp]
kind = "test.pass"
rate = "400 Hz"
inputs = { in = "noise.out" }
GROUP_B
[components.slow]
kind = "test.pass"
rate = "30 Hz"
inputs.in = { from = "lp.out", resample = "linear" }
inputs.aux = { from = "slow.out", feedback = true }
"#;

fn noisy_outputs(text: &str, seed: Option<u64>) -> Vec<u64> {
    let reg = support::registry();
    let g = load_str(text, Path::new("noisy.toml"), &reg).unwrap();
    let plan = Plan::from_graph(&g).unwrap();
    let mut rt = Runtime::build(&g, &plan, seed).unwrap();
    let taps = [
        rt.tap("noise.out").unwrap(),
        rt.tap("lp.out").unwrap(),
        rt.tap("slow.out").unwrap(),
    ];
    run(rt);
    taps.iter()
        .flat_map(|t| t.samples())
        .map(|(_, v)| v[0].to_bits())
        .collect()
}

#[test]
fn sim_runs_are_bit_identical_for_the_same_seed_and_differ_for_another() {
    let one_thread = NOISY.replace("GROUP_A", "").replace("GROUP_B", "");
    let a = noisy_outputs(&one_thread, None);
    let b = noisy_outputs(&one_thread, None);
    assert_eq!(a.len(), 300 + 120 + 9);
    assert_eq!(a, b);
    assert_ne!(a, noisy_outputs(&one_thread, Some(8)));
}

#[test]
fn thread_groups_give_the_same_bits_as_one_thread_in_sim_time() {
    let one_thread = NOISY.replace("GROUP_A", "").replace("GROUP_B", "");
    let threaded = NOISY
        .replace("GROUP_A", "group = \"acquisition\"")
        .replace("GROUP_B", "group = \"robot\"");
    let reg = support::registry();
    let plan = Plan::from_graph(&load_str(&threaded, Path::new("t.toml"), &reg).unwrap()).unwrap();
    assert_eq!(plan.groups.len(), 3, "main, acquisition and robot threads");
    assert_eq!(
        noisy_outputs(&one_thread, None),
        noisy_outputs(&threaded, None)
    );
}

/// `hold` links at every rate ratio, from a producer that sometimes publishes nothing valid, and
/// `hold` feedback links (one into the producer itself, one into a faster consumer that steps before
/// it): on one thread the producer writes its consumers' inputs directly; on separate threads the
/// samples go through channels and rings.
const HOLDS: &str = r#"
[graph]
name = "holds"
duration = "100 ms"
[components.ramp]
kind = "test.ramp"
rate = "1 kHz"
GROUP_A
[components.nan]
kind = "test.nan"
rate = "1 kHz"
GROUP_A
[components.down]
kind = "test.probe"
rate = "300 Hz"
inputs.in = { from = "ramp.out", resample = "hold" }
[components.same]
kind = "test.probe"
rate = "1 kHz"
inputs.in = "nan.out"
[components.up]
kind = "test.probe"
rate = "2.5 kHz"
inputs.in = "ramp.out"
[components.back]
kind = "test.probe"
rate = "1 kHz"
inputs.in = { from = "loop.out", feedback = true }
GROUP_B
[components.loop]
kind = "test.pass"
rate = "400 Hz"
inputs.in = "ramp.out"
inputs.aux = { from = "loop.out", feedback = true }
"#;

/// Every sample of the probes and of the feedback loop, with its stamp.
fn hold_outputs(text: &str) -> Vec<(Time, Vec<f64>)> {
    let mut rt = runtime(text);
    let taps =
        ["down.out", "same.out", "up.out", "loop.out", "back.out"].map(|p| rt.tap(p).unwrap());
    run(rt);
    taps.iter().flat_map(|t| t.samples()).collect()
}

#[test]
fn a_hold_link_on_one_thread_delivers_what_a_ring_between_threads_does() {
    let direct = hold_outputs(&HOLDS.replace("GROUP_A", "").replace("GROUP_B", ""));
    let rings = hold_outputs(
        &HOLDS
            .replace("GROUP_A", "group = \"acquisition\"")
            .replace("GROUP_B", "group = \"probe\""),
    );
    assert_eq!(direct.len(), 30 + 100 + 250 + 40 + 100);
    assert_eq!(direct, rings);
    // And what they deliver is `hold`'s: at 300 Hz the newest 1 kHz sample, always new.
    let ms = |x: f64| (x * 1e3).round() as u64;
    let (t, down) = &direct[5];
    assert_eq!(
        (ms(down[0]), ms(down[1]), down[2]),
        (t.as_nanos() / 1_000_000, t.as_nanos() / 1_000_000, 1.0)
    );
    // At 1 kHz from a producer whose every third sample is NaN: the previous value, not new.
    let same = |k: usize| direct[30 + k].1.clone();
    assert_eq!(same(1), vec![1.0, 0.001, 1.0]);
    assert_eq!(
        same(2),
        vec![1.0, 0.001, 0.0],
        "a refused sample leaves the last one"
    );
    assert_eq!(same(3), vec![3.0, 0.003, 1.0]);
    // At 2.5 kHz: new only at the first tick after each 1 kHz sample.
    let news: Vec<f64> = (0..5).map(|k| direct[130 + k].1[2]).collect();
    assert_eq!(news, [1.0, 0.0, 0.0, 1.0, 0.0]);
    // At 1 kHz, stepping before its 400 Hz producer: at 0 ms nothing yet, then the sample of each
    // 2.5 ms, new at the first tick after it (1 ms after the one at 0 ms, stepped after `back` at 0).
    let back: Vec<(u64, f64)> = (0..6)
        .map(|k| {
            let (_, v) = &direct[420 + k];
            (v[1].max(0.0).mul_add(1e4, 0.0).round() as u64, v[2])
        })
        .collect();
    assert_eq!(
        back,
        [
            (0, 0.0),
            (0, 1.0),
            (0, 0.0),
            (25, 1.0),
            (25, 0.0),
            (25, 0.0)
        ],
        "(stamp in 0.1 ms, has_new) at 0 … 5 ms"
    );
}

#[test]
fn a_kind_that_asks_for_its_own_thread_gets_one_unless_the_graph_names_a_group() {
    let text = |group: &str| {
        format!(
            "[graph]\nname = \"aloof\"\nduration = \"10 ms\"\n\n[components.a]\nkind = \"test.aloof\"\n\
             rate = \"1 kHz\"\n{group}\n\n[components.b]\nkind = \"test.aloof\"\nrate = \"1 kHz\"\n\n\
             [components.p]\nkind = \"test.pass\"\nrate = \"1 kHz\"\ninputs.in = \"a.out\"\n"
        )
    };
    let reg = support::registry();
    let groups = |text: &str| {
        let g = load_str(text, Path::new("t.toml"), &reg).unwrap();
        let plan = Plan::from_graph(&g).unwrap();
        let names: Vec<Option<String>> = plan.groups.iter().map(|g| g.name.clone()).collect();
        names
    };
    let own = |s: &str| Some(s.to_string());
    assert_eq!(groups(&text("")), [None, own("own:a"), own("own:b")]);
    assert_eq!(
        groups(&text("group = \"robot\"")),
        [None, own("robot"), own("own:b")]
    );
}

#[test]
fn wall_clock_runs_in_real_time_and_reports_lateness() {
    let rt = runtime(CHAIN);
    let report = rt
        .run(RunOptions {
            clock: ClockMode::Wall,
            duration: Some(Span::from_millis(50)),
        })
        .unwrap();
    assert!(
        report.wall >= std::time::Duration::from_millis(49),
        "{:?}",
        report.wall
    );
    // The tick loop is a part of the run: starting and stopping the components are not in it.
    assert!(
        !report.loop_wall.is_zero() && report.loop_wall <= report.wall,
        "{:?} of {:?}",
        report.loop_wall,
        report.wall
    );
    let fast = report.components.iter().find(|c| c.id == "fast").unwrap();
    assert_eq!(fast.steps, 50);
    // Lateness is recorded in wall clock only (a simulated run leaves it empty), and no tick of a 50 ms
    // run can start later than the run lasted.
    let l = fast.lateness_ns;
    assert!(l.p50 >= 1 && l.p99 >= l.p50 && l.max >= l.p99, "{l:?}");
    assert!(l.max < report.wall.as_nanos() as u64, "{l:?}");
    assert!(report.table().contains("late p99"));
    let sim = runtime(CHAIN)
        .run(RunOptions {
            clock: ClockMode::Sim,
            duration: Some(Span::from_millis(50)),
        })
        .unwrap();
    let sim_fast = sim.components.iter().find(|c| c.id == "fast").unwrap();
    assert_eq!(sim_fast.lateness_ns, Percentiles::default());
    assert!(!sim.table().contains("late p99"));
}
