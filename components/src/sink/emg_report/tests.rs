use super::*;
use crate::shared::scratch::ScratchDir;
use myoflow_engine::{Harness, Rate};

fn harness(dir: &ScratchDir, params: &str) -> Result<Harness, String> {
    let mut env = BuildEnv::standalone("report", Rate::hz(200).unwrap(), 0);
    env.base_dir = dir.path().to_path_buf();
    Harness::from_toml_in::<EmgReport>(params, env).map_err(|e| e.to_string())
}

#[test]
fn the_table_has_each_channels_statistics_over_the_ticks_raw_was_new() {
    let dir = ScratchDir::new("emg_report_table");
    let mut h = harness(
        &dir,
        "dir = \"out\"\nunit = \"counts\"\nchannel_names = [\"a\", \"b\"]",
    )
    .unwrap();
    let rate = Rate::hz(200).unwrap();
    // Raw arrives on ticks 0–3 only; the other inputs on every tick (held by the engine after).
    let filtered = [[1.0, 0.5], [-2.0, 0.5], [2.0, -0.5], [0.0, 0.5]];
    for (k, x) in filtered.iter().enumerate() {
        let t = rate.tick_time(k as u64);
        h.feed("raw", t, &[10.0 + k as f64, 0.0 - k as f64])
            .unwrap();
        h.feed("filtered", t, x).unwrap();
        h.feed("envelope", t, &[x[0].abs(), x[1].abs()]).unwrap();
        h.feed("rms", t, &[k as f64, 1.0]).unwrap();
    }
    h.run_ticks(6).unwrap();
    h.finish().unwrap();
    let table = std::fs::read_to_string(dir.path().join("out/channel_stats.csv")).unwrap();
    assert_eq!(
        table,
        format!(
            "{}\na,4,11.5,10,13,1.5,1.25,9,2,1.25,2,1.5,3,0.015\n\
             b,4,-1.5,-3,0,0.5,0.5,2,2,0.5,0.5,1,1,0\n",
            stats::HEADER
        )
    );
    let svg = std::fs::read_to_string(dir.path().join("out/emg.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("</svg>"));
    assert!(svg.contains("<title>The filtered EMG (grey)"), "caption");
    for legend in ["filtered EMG", "linear envelope", "moving RMS"] {
        assert!(svg.contains(&format!(">\n{legend}\n</text>")), "{legend}");
    }
    // The figure's data: what its curves plot, a row per recorded tick (raw new on ticks 0–3).
    let data = crate::shared::figure::read_csv(
        &std::fs::read_to_string(dir.path().join("out/emg.csv")).unwrap(),
    );
    assert_eq!(
        data[0],
        [
            "time_s",
            "a_filtered_counts",
            "a_envelope_counts",
            "a_rms_counts",
            "b_filtered_counts",
            "b_envelope_counts",
            "b_rms_counts"
        ]
    );
    assert_eq!(data.len(), 1 + 4);
    for (k, row) in data[1..].iter().enumerate() {
        let v: Vec<f64> = row.iter().map(|c| c.parse().unwrap()).collect();
        let x = filtered[k];
        assert!((v[0] - rate.tick_time(k as u64).as_secs_f64()).abs() < 1e-12);
        assert_eq!(v[1..], [x[0], x[0].abs(), k as f64, x[1], x[1].abs(), 1.0]);
    }
}

#[test]
fn params_that_would_draw_nothing_or_allocate_without_bound_are_refused() {
    let dir = ScratchDir::new("emg_report_refused");
    let names: Vec<String> = (0..65).map(|k| format!("\"c{k}\"")).collect();
    let cases = [
        ("channel_names = []", "param `channel_names` must name 1 to 64 channels, not 0"),
        (
            &format!("channel_names = [{}]", names.join(",")) as &str,
            "param `channel_names` must name 1 to 64 channels, not 65",
        ),
        (
            "channel_names = [\"a\", \"a\"]",
            "param `channel_names[1]` is empty, longer than 64 bytes, or appears twice",
        ),
        (
            "channel_names = [\"a\", \"b\"]\nmax_samples = 2000001",
            "param `max_samples` must be 1 to 2000000 for 2 channels (4000000 samples in all), not 2000001",
        ),
        (
            "channel_names = [\"a\"]\nmax_samples = 0",
            "param `max_samples` must be 1 to 4000000 for 1 channels (4000000 samples in all), not 0",
        ),
    ];
    for (params, message) in cases {
        let err = harness(&dir, &format!("dir = \"out\"\n{params}"))
            .err()
            .unwrap();
        assert_eq!(&err, message);
    }
    let long_unit = format!(
        "dir = \"out\"\nchannel_names = [\"a\"]\nunit = \"{}\"",
        "u".repeat(33)
    );
    assert_eq!(
        harness(&dir, &long_unit).err().unwrap(),
        "param `unit` must be at most 32 bytes"
    );
    dir.write("file", "x");
    let err = harness(&dir, "dir = \"file\"\nchannel_names = [\"a\"]")
        .err()
        .unwrap();
    assert!(err.ends_with("is a file; name a directory"), "{err}");
}
