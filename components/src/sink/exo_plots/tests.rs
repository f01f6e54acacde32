use super::*;
use crate::shared::scratch::ScratchDir;
use myoflow_engine::{Harness, Rate};

fn params(dir: &std::path::Path, every_s: f64, max_samples: usize) -> ExoPlotsParams {
    ExoPlotsParams {
        dir: dir.to_path_buf(),
        every_s,
        max_samples,
        axes: Axes::default(),
    }
}

/// Feeds `n` ticks at 100 Hz: the hand 1 cm ahead of the intended one along x, channel k's feature
/// k/100, motor j's torque j + tick/10.
/// A harness whose graph directory is `dir` (where a graph may write).
fn harness(p: ExoPlotsParams, dir: &std::path::Path) -> Result<Harness, BuildError> {
    let mut env = BuildEnv::standalone("plots", Rate::hz(100).unwrap(), 0);
    env.base_dir = dir.to_path_buf();
    Harness::with_env::<ExoPlots>(p, env)
}

fn run(p: ExoPlotsParams, n: u64) -> Harness {
    let r = Rate::hz(100).unwrap();
    let dir = p.dir.clone();
    let mut h = harness(p, &dir).unwrap();
    for k in 0..n {
        let t = r.tick_time(k);
        let mut hand = [0.0; 12];
        hand[0] = 0.31;
        let mut intended = hand;
        intended[0] = 0.30;
        let features: Vec<f64> = (1..=16).map(|c| c as f64 / 100.0).collect();
        let motor: Vec<f64> = (1..=7).map(|j| j as f64 + k as f64 / 10.0).collect();
        h.feed("hand", t, &hand).unwrap();
        h.feed("intended_hand", t, &intended).unwrap();
        h.feed("features", t, &features).unwrap();
        h.feed("motor_torque", t, &motor).unwrap();
    }
    h.run_ticks(n).unwrap();
    h.finish().unwrap();
    h
}

#[test]
fn the_three_figures_and_their_data_are_written_every_period() {
    let dir = ScratchDir::new("exo_plots_figures");
    run(params(dir.path(), 0.02, 100), 5);
    for name in FILES {
        let text = std::fs::read_to_string(dir.path().join(name)).unwrap();
        if name.ends_with(".svg") {
            assert!(
                text.starts_with("<svg") && text.contains("</svg>"),
                "{name}"
            );
        }
    }
    let read = |name: &str| std::fs::read_to_string(dir.path().join(name)).unwrap();
    // Every 2nd tick of 5: ticks 0, 2 and 4.
    assert_eq!(
        read("fig_a_hand.csv"),
        "time_s,x_m,y_m,z_m,intended_x_m,intended_y_m,intended_z_m\n\
         0,0.31,0,0,0.3,0,0\n0.02,0.31,0,0,0.3,0,0\n0.04,0.31,0,0,0.3,0,0\n"
    );
    let motor = read("fig_c_motor.csv");
    let lines: Vec<&str> = motor.lines().collect();
    assert_eq!(
        lines[0],
        "time_s,tau1_nm,tau2_nm,tau3_nm,tau4_nm,tau5_nm,tau6_nm,tau7_nm"
    );
    assert_eq!(lines[3], "0.04,1.4,2.4,3.4,4.4,5.4,6.4,7.4");
    let emg = read("fig_b_emg.csv");
    assert!(emg.starts_with("time_s,ch1_rms_mvc,ch2_rms_mvc"));
    assert!(emg.lines().nth(1).unwrap().ends_with(",0.15,0.16"));
    assert!(read("fig_b_emg.svg").contains("ch. 12 RMS"));
}

#[test]
fn samples_beyond_max_samples_are_not_kept() {
    let dir = ScratchDir::new("exo_plots_cap");
    run(params(dir.path(), 0.01, 2), 6);
    let csv = std::fs::read_to_string(dir.path().join("fig_c_motor.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "the header and two samples");
}

#[test]
fn a_run_whose_inputs_never_arrive_still_writes_headed_files() {
    let dir = ScratchDir::new("exo_plots_empty");
    let mut h = harness(params(dir.path(), 0.01, 10), dir.path()).unwrap();
    h.run_ticks(3).unwrap();
    h.finish().unwrap();
    let csv = std::fs::read_to_string(dir.path().join("fig_b_emg.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1);
    assert!(csv.ends_with("ch16_rms_mvc\n"));
}

fn with_axes(dir: &std::path::Path, set: impl FnOnce(&mut Axes)) -> ExoPlotsParams {
    let mut p = params(dir, 0.01, 10);
    set(&mut p.axes);
    p
}

/// The y-axis labels of an SVG: the texts of its tick labels.
fn has_label(svg: &str, label: &str) -> bool {
    svg.contains(&format!(">\n{label}\n</text>"))
}

/// Two runs given the same axes draw the same axes whatever their data: the conventional and the
/// proposed controller's figures compare.
#[test]
fn fixed_axes_are_drawn_whatever_the_data() {
    let dir = ScratchDir::new("exo_plots_axes");
    let p = with_axes(dir.path(), |a| {
        a.motor_nm = Some([-40.0, 40.0]);
        a.features = Some([0.0, 0.5]);
    });
    run(p, 5);
    let motor = std::fs::read_to_string(dir.path().join("fig_c_motor.svg")).unwrap();
    assert!(
        has_label(&motor, "-40.0") && has_label(&motor, "40.0"),
        "{motor}"
    );
    let emg = std::fs::read_to_string(dir.path().join("fig_b_emg.svg")).unwrap();
    assert!(
        has_label(&emg, "0.5"),
        "the features' axis reaches 0.5: {emg}"
    );
}

#[test]
fn every_figure_has_its_caption_and_one_legend_below_its_panels() {
    let dir = ScratchDir::new("exo_plots_captions");
    run(params(dir.path(), 0.01, 10), 3);
    for (name, caption, legend) in [
        ("fig_a_hand.svg", "<title>(a) The hand position", "intended"),
        (
            "fig_b_emg.svg",
            "<title>(b) Eq. 1's RMS features",
            "ch. 12, extensor carpi ulnaris",
        ),
        (
            "fig_c_motor.svg",
            "<title>(c) The seven motor torque",
            "motor 7",
        ),
    ] {
        let svg = std::fs::read_to_string(dir.path().join(name)).unwrap();
        assert!(svg.contains(caption), "{name}");
        assert_eq!(svg.matches("<title>").count(), 1, "{name}");
        assert_eq!(
            svg.matches(&format!(">\n{legend}\n</text>")).count(),
            1,
            "{name}"
        );
    }
}

#[test]
fn bad_periods_sizes_and_directories_are_refused_at_their_key() {
    let dir = ScratchDir::new("exo_plots_refused");
    for (p, key) in [
        (params(dir.path(), 0.0, 10), "every_s"),
        (params(dir.path(), f64::NAN, 10), "every_s"),
        (params(dir.path(), 1e308, 10), "every_s"),
        (params(dir.path(), 0.01, MAX_SAMPLES + 1), "max_samples"),
        (params(&dir.write("file", "x"), 0.01, 10), "dir"),
        (
            with_axes(dir.path(), |a| a.motor_nm = Some([1.0, 1.0])),
            "axes.motor_nm",
        ),
        (
            with_axes(dir.path(), |a| a.features = Some([0.0, f64::NAN])),
            "axes.features",
        ),
        (
            with_axes(dir.path(), |a| {
                a.hand_m = Some([[0.0, 1.0], [2.0, -2.0], [0.0, 1.0]])
            }),
            "axes.hand_m[1]",
        ),
    ] {
        let err = harness(p, dir.path()).err().expect("refused").to_string();
        assert!(err.contains(&format!("`{key}`")), "{err}");
    }
}
