//! Unit tests of `source.csv_replay` on files as real exports write them: missing values and their
//! policies, times that miss their tick by rounding, rows sharing a tick, CRLF files, several ports,
//! files without a header or a time column, and hostile files.

use super::*;
use crate::shared::scratch::ScratchDir;
use myoflow_engine::{Harness, Rate, Time};

/// A replay built from `params` (TOML) at `rate_hz`, reading files of `dir`.
fn replay(dir: &ScratchDir, params: &str, rate_hz: u64) -> Result<Harness, String> {
    let mut env = BuildEnv::standalone("replay", Rate::hz(rate_hz).unwrap(), 0);
    env.base_dir = dir.path().to_path_buf();
    Harness::from_toml_in::<CsvReplay>(params, env).map_err(|e| {
        e.to_string()
            .replace(&dir.path().display().to_string(), "DIR")
    })
}

/// What importing `params` at `rate_hz` did.
fn summary(dir: &ScratchDir, params: &str, rate_hz: u64) -> ImportSummary {
    let p: CsvReplayParams = toml::from_str(params).unwrap();
    let mut env = BuildEnv::standalone("replay", Rate::hz(rate_hz).unwrap(), 0);
    env.base_dir = dir.path().to_path_buf();
    CsvReplay::import(&p, &env).unwrap().1
}

/// The values of `port` over the first `ticks` ticks, one row per published sample.
fn played(h: &mut Harness, port: &str, ticks: u64) -> Vec<Vec<f64>> {
    h.run_ticks(ticks).unwrap();
    h.output(port)
        .unwrap()
        .into_iter()
        .map(|(_, v)| v)
        .collect()
}

/// A 10 Hz file with a gap in each column: `a` at 0.1–0.2 s (`NULL`, empty), `b` at 0.3 s (`NaN`).
const GAPS: &str = "time_s,a,b\n0,1,10\n0.1,NULL,20\n0.2,,30\n0.3,4,NaN\n0.4,5,50\n";

#[test]
fn missing_values_are_refused_by_default_naming_line_column_and_cell() {
    let dir = ScratchDir::new("import_error");
    dir.write("gaps.csv", GAPS);
    let err = replay(&dir, "path = \"gaps.csv\"\ncolumns = [\"a\", \"b\"]", 10)
        .err()
        .unwrap();
    assert_eq!(
        err,
        "`DIR/gaps.csv` line 3, column `a`: `NULL` is not a finite number"
    );
}

#[test]
fn hold_repeats_each_columns_previous_value() {
    let dir = ScratchDir::new("import_hold");
    dir.write("gaps.csv", GAPS);
    let params = "path = \"gaps.csv\"\ncolumns = [\"a\", \"b\"]\nmissing = \"hold\"";
    let mut h = replay(&dir, params, 10).unwrap();
    let want = [
        [1.0, 10.0],
        [1.0, 20.0],
        [1.0, 30.0],
        [4.0, 30.0],
        [5.0, 50.0],
    ];
    assert_eq!(played(&mut h, "out", 5), want);
    let s = summary(&dir, params, 10);
    assert_eq!(
        (
            s.filled(),
            s.load.filled[0].samples,
            s.load.filled[1].samples
        ),
        (3, 2, 1)
    );
    assert_eq!(s.load.filled[0].longest_gap_rows, 2);
}

#[test]
fn linear_interpolates_each_column_in_time() {
    let dir = ScratchDir::new("import_linear");
    // Rows 0.1 s apart except one 0.3 s step: `a` from 1 at 0 s to 4 at 0.4 s, missing at 0.1 s.
    dir.write("gaps.csv", "time_s,a\n0,1\n0.1,nan\n0.4,4\n");
    let params = "path = \"gaps.csv\"\ncolumns = [\"a\"]\nmissing = \"linear\"";
    let mut h = replay(&dir, params, 10).unwrap();
    // 1 + (4 − 1)·0.1/0.4 = 1.75, then held until the 0.4 s row.
    assert_eq!(
        played(&mut h, "out", 5),
        [[1.0], [1.75], [1.75], [1.75], [4.0]]
    );
    dir.write("gaps.csv", GAPS);
    let params = "path = \"gaps.csv\"\ncolumns = [\"a\", \"b\"]\nmissing = \"linear\"";
    let mut h = replay(&dir, params, 10).unwrap();
    let want = [
        [1.0, 10.0],
        [2.0, 20.0],
        [3.0, 30.0],
        [4.0, 40.0],
        [5.0, 50.0],
    ];
    assert_eq!(played(&mut h, "out", 5), want);
}

#[test]
fn skip_leaves_the_row_out_and_its_tick_holds_the_row_before() {
    let dir = ScratchDir::new("import_skip");
    dir.write("gaps.csv", GAPS);
    let params = "path = \"gaps.csv\"\ncolumns = [\"a\", \"b\"]\nmissing = \"skip\"";
    let mut h = replay(&dir, params, 10).unwrap();
    let want = [
        [1.0, 10.0],
        [1.0, 10.0],
        [1.0, 10.0],
        [1.0, 10.0],
        [5.0, 50.0],
    ];
    assert_eq!(played(&mut h, "out", 5), want);
    let s = summary(&dir, params, 10);
    assert_eq!((s.load.rows_read, s.rows_published), (5, 2));
    assert_eq!(
        (s.load.skipped.rows, s.load.skipped.first_line),
        (3, Some(3))
    );
    assert_eq!(s.filled(), 0);
    dir.write("empty.csv", "time_s,a\n0,NULL\n0.1,NA\n");
    let err = replay(
        &dir,
        "path = \"empty.csv\"\ncolumns = [\"a\"]\nmissing = \"skip\"",
        10,
    );
    assert_eq!(
        err.err().unwrap(),
        "`DIR/empty.csv`: every row was skipped for a missing value (`missing = \"skip\"`); the \
         first was line 2"
    );
}

#[test]
fn policies_are_per_column_and_skipping_comes_before_filling() {
    let dir = ScratchDir::new("import_per_column");
    dir.write("gaps.csv", GAPS);
    // `b` skips its row at 0.3 s; `a` is then interpolated between 1 (0 s) and 5 (0.4 s).
    let params = "path = \"gaps.csv\"\ncolumns = [\"a\", \"b\"]\n\
                  missing_by_column = { a = \"linear\", b = \"skip\" }";
    let mut h = replay(&dir, params, 10).unwrap();
    let want = [
        [1.0, 10.0],
        [2.0, 20.0],
        [3.0, 30.0],
        [3.0, 30.0],
        [5.0, 50.0],
    ];
    assert_eq!(played(&mut h, "out", 5), want);
    assert_eq!(
        summary(&dir, params, 10).to_string(),
        format!(
            "`{}`: 5 rows read, 4 published; 2 samples filled (`a`: 2 by linear, longest gap 2 \
             rows); 1 rows skipped for a missing value (first at line 5); 0 rows dropped because \
             a later row has the same tick; 0 rows farther than 0.000001 s from every tick, \
             published at the next one",
            dir.path().join("gaps.csv").display()
        )
    );
    // A column without a single value cannot be filled; an exception for a column not played is
    // refused when the graph loads.
    dir.write("none.csv", "time_s,a,b\n0,,1\n0.1,NULL,2\n");
    let err = replay(
        &dir,
        "path = \"none.csv\"\ncolumns = [\"a\", \"b\"]\nmissing = \"hold\"",
        10,
    );
    assert_eq!(
        err.err().unwrap(),
        "`DIR/none.csv`: column `a` has no value in any row, so there is nothing to fill its \
         missing values (`hold`) with"
    );
    let err = replay(
        &dir,
        "path = \"none.csv\"\ncolumns = [\"a\"]\nmissing_by_column = { c = \"hold\" }",
        10,
    );
    assert_eq!(
        err.err().unwrap(),
        "param `missing_by_column.c` is not one of the columns the replay publishes"
    );
}

#[test]
fn infinities_huge_numbers_and_missing_times_stay_errors_whatever_the_policy() {
    let dir = ScratchDir::new("import_not_missing");
    let cases = [
        (
            "time_s,a\n0,inf\n",
            "line 2, column `a`: `inf` is not a finite number",
        ),
        (
            "time_s,a\n0,1e309\n",
            "line 2, column `a`: `1e309` is not a finite number",
        ),
        (
            "time_s,a\nNULL,1\n",
            "line 2, column `time_s`: `NULL` is not a finite number",
        ),
        (
            "time_s,a\n1e308,1\n",
            "line 2: time 1e308 s is beyond the 1e9 s (about 31 years) a replay's timeline holds",
        ),
    ];
    for (text, message) in cases {
        dir.write("bad.csv", text);
        let err = replay(
            &dir,
            "path = \"bad.csv\"\ncolumns = [\"a\"]\nmissing = \"hold\"",
            10,
        );
        assert_eq!(
            err.err().unwrap(),
            format!("`DIR/bad.csv` {message}"),
            "{text:?}"
        );
    }
    // 1e308 is a finite value, replayed exactly.
    dir.write("big.csv", "time_s,a\n0,1e308\n0.1,-1e308\n");
    let mut h = replay(&dir, "path = \"big.csv\"\ncolumns = [\"a\"]", 10).unwrap();
    assert_eq!(played(&mut h, "out", 2), [[1e308], [-1e308]]);
}

/// `k/30` s for k = 0…1999, in the shortest form that reads back to the same `f64` (as Python's
/// `repr`, numpy's `savetxt` with `%r`, or pandas write it): 666 of these land 1 ns after their 30 Hz
/// tick once rounded to nanoseconds.
fn thirty_hz_file(rows: u64) -> String {
    let mut text = String::from("time_s,k\n");
    for k in 0..rows {
        text.push_str(&format!("{},{k}\n", k as f64 / 30.0));
    }
    text
}

#[test]
fn a_30_hz_file_timed_k_over_fs_publishes_every_row_once_on_its_own_tick() {
    let dir = ScratchDir::new("import_30hz");
    dir.write("take.csv", &thirty_hz_file(2000));
    let rate = Rate::hz(30).unwrap();
    let late = (0..2000u64)
        .filter(|&k| Time::from_secs_f64(k as f64 / 30.0) > rate.tick_time(k))
        .count();
    assert_eq!(late, 666, "the issue's case: rows after their tick");
    let mut h = replay(&dir, "path = \"take.csv\"\ncolumns = [\"k\"]", 30).unwrap();
    h.run_ticks(2000).unwrap();
    let out = h.output("out").unwrap();
    assert_eq!(out.len(), 2000);
    for (k, (t, v)) in out.iter().enumerate() {
        assert_eq!((*t, v[0]), (rate.tick_time(k as u64), k as f64));
    }
    let s = summary(&dir, "path = \"take.csv\"\ncolumns = [\"k\"]", 30);
    assert_eq!(
        (s.grid.dropped.rows, s.grid.late.rows, s.rows_published),
        (0, 0, 2000)
    );
}

#[test]
fn without_tolerance_rows_after_their_tick_are_counted_never_lost_silently() {
    let dir = ScratchDir::new("import_30hz_strict");
    dir.write("take.csv", &thirty_hz_file(2000));
    let params = "path = \"take.csv\"\ncolumns = [\"k\"]\ntick_tolerance_s = 0.0";
    let s = summary(&dir, params, 30);
    assert_eq!(s.grid.late.rows, 666);
    assert!(s.grid.dropped.rows > 0);
    assert_eq!(s.rows_published + s.grid.dropped.rows, 2000);
    assert_eq!(
        s.grid.dropped.first_line,
        Some(4),
        "k = 2 at 2/30 s is 1 ns after its tick"
    );
    let err = replay(&dir, &format!("{params}\nunplaced_rows = \"error\""), 30)
        .err()
        .unwrap();
    assert_eq!(
        err,
        "`DIR/take.csv` line 4: the row at 0.066666667 s falls in the same tick (at 0.1 s) as the \
         row on line 5, and only one row can be published per tick (`unplaced_rows = \
         \"error\"`); if the file's times are rounded, `tick_tolerance_s = 1e-9` (or more, below \
         half the period) places it on the tick before"
    );
}

#[test]
fn times_rounded_to_a_few_decimals_are_placed_with_a_wider_tolerance() {
    let dir = ScratchDir::new("import_rounded");
    // 30 Hz written to 4 decimals: 0.0667 is 33 µs after its tick.
    dir.write("take.csv", "time_s,k\n0,0\n0.0333,1\n0.0667,2\n0.1,3\n");
    let strict = replay(&dir, "path = \"take.csv\"\ncolumns = [\"k\"]", 30);
    assert_eq!(
        played(&mut strict.unwrap(), "out", 4),
        [[0.0], [1.0], [1.0], [3.0]]
    );
    let s = summary(&dir, "path = \"take.csv\"\ncolumns = [\"k\"]", 30);
    assert_eq!(
        (s.grid.dropped.rows, s.grid.dropped.first_line),
        (1, Some(4))
    );
    let params = "path = \"take.csv\"\ncolumns = [\"k\"]\ntick_tolerance_s = 5e-5";
    let mut h = replay(&dir, params, 30).unwrap();
    assert_eq!(played(&mut h, "out", 4), [[0.0], [1.0], [2.0], [3.0]]);
}

#[test]
fn a_file_faster_than_the_replay_keeps_the_latest_row_of_each_tick_and_counts_the_rest() {
    let dir = ScratchDir::new("import_faster");
    // 40 Hz rows replayed at 10 Hz: ticks at 0, 0.1, 0.2 s take rows 0, 4, 8.
    let mut text = String::from("time_s,k\n");
    for k in 0..9 {
        text.push_str(&format!("{},{k}\n", k as f64 * 0.025));
    }
    dir.write("fast.csv", &text);
    let params = "path = \"fast.csv\"\ncolumns = [\"k\"]";
    let mut h = replay(&dir, params, 10).unwrap();
    assert_eq!(played(&mut h, "out", 3), [[0.0], [4.0], [8.0]]);
    let s = summary(&dir, params, 10);
    assert_eq!(
        (s.grid.dropped.rows, s.grid.dropped.first_line),
        (6, Some(3))
    );
    assert_eq!((s.grid.late.rows, s.grid.max_late), (6, Span(75_000_000)));
    let err = replay(&dir, &format!("{params}\nunplaced_rows = \"error\""), 10)
        .err()
        .unwrap();
    assert!(
        err.ends_with(
            "the file has rows closer together than the replay's period (0.1 s): run \
                       the replay at the file's rate, or leave `unplaced_rows` at `drop`"
        ),
        "{err}"
    );
}

#[test]
fn tolerances_that_would_put_a_row_near_two_ticks_are_refused() {
    let dir = ScratchDir::new("import_tolerance");
    for bad in ["-1e-6", "0.05", "nan", "inf", "1e308"] {
        let err = replay(
            &dir,
            &format!("path = \"x.csv\"\ncolumns = [\"a\"]\ntick_tolerance_s = {bad}"),
            10,
        );
        let err = err.err().unwrap();
        assert!(
            err.starts_with("param `tick_tolerance_s` must be at least 0 and below half the tick period (0.05 s at 10 Hz)"),
            "{bad}: {err}"
        );
    }
    // At 1 MHz the default is a quarter period, 250 ns.
    let p: CsvReplayParams = toml::from_str("path = \"x.csv\"\ncolumns = [\"a\"]").unwrap();
    assert_eq!(p.tolerance_s(Rate::hz(1_000_000).unwrap()), 2.5e-7);
    assert_eq!(p.tolerance_s(Rate::hz(2000).unwrap()), 1e-6);
}

#[test]
fn crlf_and_cr_files_report_the_lines_an_editor_shows() {
    let dir = ScratchDir::new("import_crlf");
    for (name, text) in [
        ("crlf.csv", "time_s,a\r\n0,1\r\n0.1,2\r\n0.2,one\r\n"),
        ("cr.csv", "time_s,a\r0,1\r0.1,2\r0.2,one\r"),
        ("lf.csv", "time_s,a\n0,1\n0.1,2\n0.2,one\n"),
    ] {
        dir.write(name, text);
        let err = replay(&dir, &format!("path = \"{name}\"\ncolumns = [\"a\"]"), 10);
        assert_eq!(
            err.err().unwrap(),
            format!("`DIR/{name}` line 4, column `a`: `one` is not a finite number")
        );
    }
    dir.write("ok.csv", "time_s,a\r\n0,1\r\n0.1,2\r\n");
    let mut h = replay(&dir, "path = \"ok.csv\"\ncolumns = [\"a\"]", 10).unwrap();
    assert_eq!(played(&mut h, "out", 2), [[1.0], [2.0]]);
}

#[test]
fn several_outputs_each_carry_their_columns_in_order() {
    let dir = ScratchDir::new("import_outputs");
    dir.write(
        "take.csv",
        "time_s,emg0,emg1,acc_x,acc_y\n0,1,2,3,4\n0.1,5,6,7,8\n",
    );
    let params = "path = \"take.csv\"\noutputs = [\n\
                  { name = \"emg\", columns = [\"emg1\", \"emg0\"] },\n\
                  { name = \"imu\", columns = [\"acc_y\"] },\n]";
    let mut h = replay(&dir, params, 10).unwrap();
    h.run_ticks(2).unwrap();
    let emg: Vec<_> = h
        .output("emg")
        .unwrap()
        .into_iter()
        .map(|(_, v)| v)
        .collect();
    let imu: Vec<_> = h
        .output("imu")
        .unwrap()
        .into_iter()
        .map(|(_, v)| v)
        .collect();
    assert_eq!(emg, [[2.0, 1.0], [6.0, 5.0]]);
    assert_eq!(imu, [[4.0], [8.0]]);
    assert!(h.output("out").is_err(), "no `out` port with `outputs`");
    let err = replay(
        &dir,
        "path = \"take.csv\"\noutputs = [{ name = \"emg\", columns = [\"emg9\"] }]",
        10,
    );
    assert_eq!(
        err.err().unwrap(),
        "`DIR/take.csv` has no column `emg9` (named in `outputs[0].columns[0]`); its columns are \
         `time_s`, `emg0`, `emg1`, `acc_x`, `acc_y`"
    );
}

#[test]
fn bad_output_lists_are_refused_at_their_key() {
    let dir = ScratchDir::new("import_bad_outputs");
    let cases = [
        (
            "columns = [\"a\"]\noutputs = [{ name = \"x\", columns = [\"a\"] }]",
            "param `outputs` cannot be given together with `columns`; use one of them",
        ),
        (
            "outputs = [{ name = \"x\", columns = [\"a\"] }, { name = \"x\", columns = [\"b\"] }]",
            "param `outputs[1].name` output name `x` must be unique and made of letters, digits and `_`",
        ),
        (
            "outputs = [{ name = \"a.b\", columns = [\"a\"] }]",
            "param `outputs[0].name` output name `a.b` must be unique and made of letters, digits and `_`",
        ),
        (
            "outputs = [{ name = \"x\", columns = [] }]",
            "param `outputs[0].columns` output `x` names no columns",
        ),
    ];
    for (params, message) in cases {
        let err = replay(&dir, &format!("path = \"x.csv\"\n{params}"), 10)
            .err()
            .unwrap();
        assert_eq!(err, message);
    }
    // 4096 channels in all, however they are split.
    let half: Vec<String> = (0..2049).map(|k| format!("\"c{k}\"")).collect();
    let params = format!(
        "path = \"x.csv\"\noutputs = [{{ name = \"a\", columns = [{0}] }}, {{ name = \"b\", columns = [{0}] }}]",
        half.join(",")
    );
    assert_eq!(
        replay(&dir, &params, 10).err().unwrap(),
        "param `outputs` names 4098 columns, more than the 4096 channels a port may have"
    );
}

#[test]
fn a_file_without_header_or_time_column_is_named_and_timed_by_params() {
    let dir = ScratchDir::new("import_headerless");
    dir.write("myo.csv", "-3,1\r\n1,-4\r\n3,2");
    let params = "path = \"myo.csv\"\ncolumns = [\"ch1\"]\ncolumn_names = [\"ch0\", \"ch1\"]\nrow_rate_hz = 200";
    let mut h = replay(&dir, params, 200).unwrap();
    h.run_ticks(3).unwrap();
    let rate = Rate::hz(200).unwrap();
    let want: Vec<_> = [1.0, -4.0, 2.0]
        .iter()
        .enumerate()
        .map(|(k, &v)| (rate.tick_time(k as u64), vec![v]))
        .collect();
    assert_eq!(h.output("out").unwrap(), want);
    // At 1 kHz each 200 Hz row is held for five ticks.
    let mut fast = replay(&dir, params, 1000).unwrap();
    assert_eq!(
        played(&mut fast, "out", 6).concat(),
        [1.0, 1.0, 1.0, 1.0, 1.0, -4.0]
    );
    dir.write("ragged.csv", "1,2\n3\n");
    let err = replay(&dir, &params.replace("myo.csv", "ragged.csv"), 200)
        .err()
        .unwrap();
    assert_eq!(
        err,
        "`DIR/ragged.csv` line 2 has 1 fields, but `column_names` names 2 columns"
    );
    for (extra, message) in [
        ("row_rate_hz = 0", "param `row_rate_hz` "),
        ("row_rate_hz = 2000000", "param `row_rate_hz` "),
        (
            "row_rate_hz = 10\ntime_column = \"t\"",
            "param `row_rate_hz` cannot be given together with `time_column`",
        ),
        (
            "column_names = [\"a\", \"a\"]",
            "param `column_names[1]` is empty or appears twice",
        ),
    ] {
        let err = replay(
            &dir,
            &format!("path = \"x.csv\"\ncolumns = [\"a\"]\n{extra}"),
            10,
        );
        let err = err.err().unwrap();
        assert!(err.starts_with(message), "{extra}: {err}");
    }
}

#[test]
fn hostile_files_are_refused_cleanly() {
    let dir = ScratchDir::new("import_hostile");
    // A field longer than the line bound.
    let mut huge = String::from("time_s,a\n0,");
    huge.push_str(&"9".repeat(crate::shared::files::MAX_LINE_BYTES + 1));
    dir.write("huge.csv", &huge);
    let err = replay(&dir, "path = \"huge.csv\"\ncolumns = [\"a\"]", 10)
        .err()
        .unwrap();
    assert!(err.contains("line 2 is longer than 1024 KiB"), "{err}");
    // 100 000 columns in the file: the one asked for is found, and an absent one named among
    // a few of them.
    let names: Vec<String> = (0..100_000).map(|k| format!("c{k}")).collect();
    let values = vec!["1"; 100_000].join(",");
    dir.write(
        "wide.csv",
        &format!("time_s,{}\n0,{values}\n", names.join(",")),
    );
    let mut h = replay(&dir, "path = \"wide.csv\"\ncolumns = [\"c99999\"]", 10).unwrap();
    assert_eq!(played(&mut h, "out", 1), [[1.0]]);
    let err = replay(&dir, "path = \"wide.csv\"\ncolumns = [\"zz\"]", 10)
        .err()
        .unwrap();
    assert!(err.ends_with("`c38`, and 99961 more"), "{err}");
    // Too many header names in params.
    let many: Vec<String> = (0..65_537).map(|k| format!("\"c{k}\"")).collect();
    let params = format!(
        "path = \"x.csv\"\ncolumns = [\"c0\"]\ncolumn_names = [{}]",
        many.join(",")
    );
    assert_eq!(
        replay(&dir, &params, 10).err().unwrap(),
        "param `column_names` names 65537 columns, more than the 65536 accepted"
    );
    // A binary file.
    std::fs::write(dir.path().join("bin.csv"), [0u8, 159, 146, 150, 255, 0, 1]).unwrap();
    assert!(replay(&dir, "path = \"bin.csv\"\ncolumns = [\"a\"]", 10).is_err());
}
