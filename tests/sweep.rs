//! `myoflow sweep`: every variant × seed run, and their tables gathered with mean and spread.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn myoflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_myoflow"))
        .args(args)
        .output()
        .expect("myoflow runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("sweep-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The number in column `column` of row `T1` of a run's `table.md`.
fn cell(table_md: &Path, column: &str) -> f64 {
    let md = std::fs::read_to_string(table_md).unwrap();
    let lines: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    let header: Vec<&str> = lines[0]
        .trim_matches('|')
        .split('|')
        .map(str::trim)
        .collect();
    let row: Vec<&str> = lines[2]
        .trim_matches('|')
        .split('|')
        .map(str::trim)
        .collect();
    let k = header.iter().position(|h| *h == column).unwrap();
    row[k].trim_end_matches('%').trim().parse().unwrap()
}

#[test]
fn a_sweep_runs_every_variant_and_seed_and_gathers_mean_and_spread_per_column() {
    let dir = scratch("teleop");
    let o = myoflow(&[
        "sweep",
        "graphs/emg_teleop.toml",
        "--duration",
        "4 s",
        "--seeds",
        "1..2",
        "--vary",
        "envelope.cutoff_hz=[4.0, 6.0]",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let md = text(&o.stdout);
    assert!(
        md.contains("| envelope.cutoff_hz=4.0 | T1 speed 1 |"),
        "{md}"
    );
    assert!(
        md.contains("| envelope.cutoff_hz=6.0 | T1 speed 1 |"),
        "{md}"
    );

    let mut reader = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    for variant in 0..2 {
        let row = rows
            .iter()
            .find(|r| {
                r[0] == *variant.to_string() && &r[2] == "table.md" && &r[5] == "RMS ARMAX (mm)"
            })
            .unwrap();
        // The runs' own tables, each under its own output directory.
        let runs: Vec<f64> = [1, 2]
            .iter()
            .map(|seed| {
                let run = dir.join(format!("variant-{variant}/seed-{seed}/table.md"));
                cell(&run, "RMS ARMAX (mm)")
            })
            .collect();
        assert_eq!(&row[6], "2");
        let mean: f64 = row[7].parse().unwrap();
        let sd: f64 = row[8].parse().unwrap();
        assert!(
            (mean - (runs[0] + runs[1]) / 2.0).abs() < 1e-9,
            "{row:?} vs {runs:?}"
        );
        let expected_sd = (runs[0] - runs[1]).abs() / 2f64.sqrt();
        assert!((sd - expected_sd).abs() < 1e-9, "{row:?} vs {runs:?}");
        assert_eq!(&row[11], &format!("1:{} 2:{}", runs[0], runs[1]));
    }
    // Two seeds of one setting differ (the seed reaches the simulated subject).
    let a = cell(&dir.join("variant-0/seed-1/table.md"), "RMS ARMAX (mm)");
    let b = cell(&dir.join("variant-0/seed-2/table.md"), "RMS ARMAX (mm)");
    assert_ne!(a, b);
}

#[test]
fn a_sweep_refuses_a_vary_that_is_not_a_list_and_a_graph_that_does_not_load() {
    let o = myoflow(&[
        "sweep",
        "graphs/demo.toml",
        "--vary",
        "tracker_lp.cutoff_hz=4.0",
    ]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("TOML array"),
        "{}",
        text(&o.stderr)
    );
    let o = myoflow(&[
        "sweep",
        "graphs/demo.toml",
        "--set",
        "tracker_lp.cutof_hz=4.0",
    ]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("--set tracker_lp.cutof_hz") && err.contains("`cutoff_hz`"),
        "{err}"
    );
}
