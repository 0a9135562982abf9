//! Explicit units (issue 32 item 3), through the binary: a bare number where the test file
//! expects a unit is refused with the key and the unit named; the flags whose unit is not in
//! their documented name (`--mass`, `--specimen`, `--level`, `--duration`, `--verify-duration`)
//! need one, those whose unit is (`--fs HZ`, `--gap M`) keep bare numbers in it; `h`, `min`,
//! `ms`, `us` are times and `h`/`H` are told apart by the field; `lbs` is answered with `lb`;
//! a measured time column's unit comes from its name (`_s`, `_ms`, `_us`, or `t`/`time` in
//! seconds), any other name is refused. Every refusal: exit 2, a message naming the key, flag or
//! column, and nothing written.

mod common;

use std::path::Path;
use std::process::Output;

use common::{file_count, slipsim, temp_dir};

/// `init`'s file: the embedded default with every `[shaker]` and `[test]` key written out.
fn init_text() -> String {
    let o = slipsim(&["init"]);
    assert_eq!(o.status.code(), Some(0), "init");
    String::from_utf8(o.stdout).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `init`'s file with its first line starting `from` replaced by `to` (the line must exist).
fn with_line(from: &str, to: &str) -> String {
    let text = init_text();
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if !found && l.trim_start().starts_with(from) {
                found = true;
                to.to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(found, "init's file has a line starting {from:?}");
    out.join("\n") + "\n"
}

/// Exit 2, stderr containing every one of `needles`, and `dir` empty but for `keep` files.
#[track_caller]
fn refused(case: &str, o: &Output, needles: &[&str], dir: &Path, keep: usize) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{case}: exit code; stderr: {err}");
    for n in needles {
        assert!(err.contains(n), "{case}: stderr lacks {n:?}: {err}");
    }
    assert_eq!(file_count(dir), keep, "{case}: nothing written");
}

/// Each key of the file with a bare number (as a TOML number and as a string without a unit)
/// is refused by `frf --csv` (which reads the model and the `[test]`), with the key, the
/// expected unit and the file's line; the CSV is not written.
#[test]
fn bare_numbers_in_the_file_are_refused_with_the_key_and_the_unit() {
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "node mass, TOML number",
            "mass = \"11.7 kg\"",
            "mass = 11.7",
            &["mass of node `1`", "`11.7` has no unit", "kg, lb"],
        ),
        (
            "node mass, string without unit",
            "mass = \"11.7 kg\"",
            "mass = \"85\"",
            &["mass of node `1`", "`85` has no unit", "kg, lb"],
        ),
        (
            "connection stiffness",
            "{ nodes = [\"4\", \"1\"]",
            "  { nodes = [\"4\", \"1\"], k = 8.1234e8, c = \"2409 kg/s\" },",
            &["stiffness of connection 4-1", "has no unit", "N/m"],
        ),
        (
            "connection damping",
            "{ nodes = [\"4\", \"1\"]",
            "  { nodes = [\"4\", \"1\"], k = \"8.1234e8 N/m\", c = 2409.0 },",
            &["damping of connection 4-1", "has no unit", "kg/s"],
        ),
        (
            "coil inductance",
            "coil_inductance =",
            "coil_inductance = 22.5e-6",
            &["shaker.coil_inductance", "has no unit", "uH"],
        ),
        (
            "armature mass",
            "armature_mass =",
            "armature_mass = \"95\"",
            &["shaker.armature_mass", "`95` has no unit", "lb"],
        ),
        (
            "amplifier gain",
            "gain =",
            "gain = 16.97",
            &["shaker.amplifier.gain", "has no unit", "V/V"],
        ),
        (
            "test duration",
            "duration =",
            "duration = 300",
            &[
                "[test] duration",
                "`300` has no unit",
                "s, ms, us",
                "min, h",
            ],
        ),
        (
            "alarm band",
            "alarm =",
            "alarm = 3",
            &["alarm band", "`3` has no unit", "dB"],
        ),
        (
            "start level",
            "start_level =",
            "start_level = \"-12\"",
            &["[test] start_level", "`-12` has no unit", "dB"],
        ),
        (
            "final slope",
            "final_slope =",
            "final_slope = -70",
            &["[test] final_slope", "has no unit", "dB/oct"],
        ),
        (
            "bandwidth",
            "bandwidth =",
            "bandwidth = 2000",
            &["[test] bandwidth", "has no unit", "Hz"],
        ),
        (
            "reference level",
            "reference =",
            "reference = [[\"10 Hz\", 0.001], [\"2000 Hz\", \"0.001 g^2/Hz\"]]",
            &["reference breakpoint level", "has no unit", "g^2/Hz"],
        ),
        (
            "Grms abort (dB or g?)",
            "grms_abort =",
            "grms_abort = 4",
            &["Grms abort (dB re the reference, or g)", "has no unit", "g"],
        ),
        (
            "drive filter corner",
            "high =",
            "high = 2400",
            &["[test.drive_filter] high", "has no unit", "Hz"],
        ),
        (
            "controller output",
            "controller_output_peak =",
            "controller_output_peak = 10",
            &["controller output peak", "has no unit", "V"],
        ),
    ];
    for (case, from, to, needles) in cases {
        let dir = temp_dir(&format!(
            "units_file_{}",
            case.replace([' ', ',', '(', ')', '?'], "_")
        ));
        let file = dir.join("t.toml");
        std::fs::write(&file, with_line(from, to)).unwrap();
        let csv = dir.join("frf.csv");
        let o = slipsim(&[
            "frf",
            file.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        refused(case, &o, needles, &dir, 1);
        // The snippet shows the file's line.
        assert!(
            stderr(&o).contains(to.trim()),
            "{case}: the snippet shows {to:?}: {}",
            stderr(&o)
        );
    }
}

/// A test mass's mass without its unit (`mass = "56"`, a silent 56 kg before) is refused.
#[test]
fn a_test_mass_without_its_unit_is_refused() {
    let dir = temp_dir("units_test_mass");
    let file = dir.join("t.toml");
    let text = init_text()
        + "\n[[test_mass]]\nname = \"plate\"\nmass = \"56\"\nbetween = [\"5\", \"8\"]\n";
    // `[[test_mass]]` after `[test.limits]` is a new table of the document's root.
    std::fs::write(&file, text).unwrap();
    let csv = dir.join("frf.csv");
    let o = slipsim(&[
        "frf",
        file.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    refused(
        "test mass",
        &o,
        &["test mass", "`56` has no unit", "kg, lb"],
        &dir,
        1,
    );
}

/// Pure numbers stay bare: Poisson's ratio in the examples, the crest factor and the counts in
/// `init`'s file. (A guard: these read today too.)
#[test]
fn pure_numbers_and_counts_stay_bare() {
    let dir = temp_dir("units_pure");
    let file = dir.join("t.toml");
    let text = with_line("crest_factor =", "crest_factor = 3.5");
    assert!(text.contains("lines = 400") && text.contains("measure_loops = 32"));
    std::fs::write(&file, text).unwrap();
    let o = slipsim(&["spec", file.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["spec"]["limits"]["crest_factor"], 3.5, "{v}");
    let plate = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/table-from-geometry.toml");
    let o = slipsim(&["model", plate.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `h` is an hour in a time field (the file's `duration = "1 h"` and `--duration 4h` were
/// refused as "a inductance"), `H` a henry in an inductance field; `22.5 uH` stays 22.5e-6 H;
/// `min`, `ms`, `us` are times.
#[test]
fn hours_in_a_time_field_henries_in_an_inductance_field() {
    let dir = temp_dir("units_h");
    let file = dir.join("hour.toml");
    std::fs::write(&file, with_line("duration =", "duration = \"1 h\"")).unwrap();
    let o = slipsim(&["spec", file.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "1 h: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["spec"]["duration_s"], 3600.0, "1 h");
    // (A 1 H coil cannot drive the test: `model` reads it, `spec` would judge it.)
    let file = dir.join("henry.toml");
    std::fs::write(
        &file,
        with_line("coil_inductance =", "coil_inductance = \"1 H\""),
    )
    .unwrap();
    let o = slipsim(&["model", file.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "1 H: {}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["shaker"]["coil_inductance"], 1.0, "1 H");
    // The default's 22.5 uH, to the bit of 22.5 × 1e-6.
    let o = slipsim(&["model", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["shaker"]["coil_inductance"], 22.5 * 1e-6, "22.5 uH");
    for (flag, want) in [
        ("4h", 14400.0),
        ("2 min", 120.0),
        ("1500ms", 1.5),
        ("2500000us", 2.5),
    ] {
        let o = slipsim(&["spec", "--duration", flag, "--json"]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "--duration {flag}: {}",
            stderr(&o)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["spec"]["duration_s"], want, "--duration {flag}");
    }
}

/// `lbs` and `kgs` are answered with the unit meant.
#[test]
fn plural_units_are_answered_with_the_unit_meant() {
    for (mass, want) in [("56lbs", "lb"), ("25kgs", "kg")] {
        let dir = temp_dir(&format!("units_plural_{mass}"));
        let csv = dir.join("frf.csv");
        let spec = format!("{mass}@5-8");
        let o = slipsim(&["frf", "--mass", &spec, "--csv", csv.to_str().unwrap()]);
        let unit = mass.trim_start_matches(|c: char| c.is_ascii_digit());
        refused(
            mass,
            &o,
            &[
                "--mass",
                &format!("unknown unit `{unit}`: did you mean `{want}`?"),
            ],
            &dir,
            0,
        );
    }
    let dir = temp_dir("units_plural_file");
    let file = dir.join("t.toml");
    std::fs::write(
        &file,
        with_line("armature_mass =", "armature_mass = \"95 lbs\""),
    )
    .unwrap();
    let o = slipsim(&["spec", file.to_str().unwrap()]);
    refused(
        "armature_mass = \"95 lbs\"",
        &o,
        &["shaker.armature_mass", "did you mean `lb`?"],
        &dir,
        1,
    );
}

/// `--mass`, `--specimen`, `--level`, `--duration` and `--verify-duration` need a unit: a bare
/// number is refused naming the flag and the units it takes, before anything is written.
#[test]
fn flags_without_the_unit_in_their_name_need_one() {
    let dir = temp_dir("units_flags");
    let d = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let cases: Vec<(&str, Vec<String>, Vec<&str>)> = vec![
        (
            "frf --mass 56@5-8",
            ["frf", "--mass", "56@5-8", "--csv", &d("frf.csv")]
                .map(String::from)
                .to_vec(),
            vec!["--mass `56@5-8`", "`56` has no unit", "kg, lb"],
        ),
        (
            "run --mass 56@5-8",
            [
                "run",
                "-q",
                "--mass",
                "56@5-8",
                "--duration",
                "1s",
                "--out",
                &d("run"),
            ]
            .map(String::from)
            .to_vec(),
            vec!["--mass `56@5-8`", "has no unit", "kg, lb"],
        ),
        (
            "advise --specimen 56",
            ["advise", "--specimen", "56", "--report", &d("advise.html")]
                .map(String::from)
                .to_vec(),
            vec!["--specimen 56", "has no unit", "kg, lb"],
        ),
        (
            "advise --verify-duration 10",
            [
                "advise",
                "--verify",
                "1",
                "--verify-duration",
                "10",
                "--report",
                &d("advise.html"),
            ]
            .map(String::from)
            .to_vec(),
            vec!["--verify-duration 10", "has no unit", "s, ms"],
        ),
        (
            "simulate --level 0.1 (physical: volts)",
            [
                "simulate",
                "--level",
                "0.1",
                "--duration",
                "0.05s",
                "--out",
                &d("sim"),
            ]
            .map(String::from)
            .to_vec(),
            vec!["--level 0.1", "has no unit", "V, mV"],
        ),
        (
            "simulate --level 1 (ideal: an acceleration)",
            [
                "simulate",
                "--shaker",
                "ideal",
                "--level",
                "1",
                "--duration",
                "0.05s",
                "--out",
                &d("sim"),
            ]
            .map(String::from)
            .to_vec(),
            vec!["--level 1", "has no unit", "g, m/s^2"],
        ),
        (
            "simulate --duration 1",
            ["simulate", "--duration", "1", "--out", &d("sim")]
                .map(String::from)
                .to_vec(),
            vec!["--duration 1", "has no unit", "s, ms, us", "min, h"],
        ),
        (
            "run --duration 1",
            ["run", "-q", "--duration", "1", "--out", &d("run")]
                .map(String::from)
                .to_vec(),
            vec!["--duration 1", "has no unit", "s, ms"],
        ),
        (
            "spec --duration 300",
            ["spec", "--duration", "300"].map(String::from).to_vec(),
            vec!["--duration 300", "has no unit", "s, ms"],
        ),
    ];
    for (case, args, needles) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = slipsim(&args);
        refused(case, &o, needles, &dir, 0);
    }
}

/// The flags whose unit is in their documented name keep bare numbers in it: `--fs HZ`,
/// `--white LO:HI` (Hz), `--gap M`. (A guard: these read today too.)
#[test]
fn flags_with_the_unit_in_their_name_keep_bare_numbers() {
    let dir = temp_dir("units_bare_flags");
    let out = dir.join("sim");
    let o = slipsim(&[
        "simulate",
        "--shaker",
        "ideal",
        "--fs",
        "4096",
        "--white",
        "10:1000",
        "--joint",
        "slide-bang",
        "--gap",
        "1e-6",
        "--duration",
        "0.05s",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["fs_hz"], 4096.0, "{s}");
}

/// A time history's time column: `time_ms` is milliseconds (it was read as seconds: fs 1 Hz
/// for a 1 kHz record), `t` stays seconds, and a first column whose name gives no unit is
/// refused naming it, the CSV not written; with `--fs` a first `time_ms` column is left out as
/// a time column (it was analysed as an acceleration channel).
#[test]
fn time_columns_carry_their_unit_in_their_name() {
    let rows = |scale: f64| -> String {
        (0..64)
            .map(|i| {
                let a = slipsim::math::sin(2.0 * std::f64::consts::PI * 125.0 * i as f64 / 1000.0);
                format!("{},{a}\n", i as f64 * scale)
            })
            .collect()
    };
    let dir = temp_dir("units_time_columns");
    for (header, scale) in [("time_ms", 1.0), ("t", 1e-3), ("t_s", 1e-3), ("T_US", 1e3)] {
        let file = dir.join(format!("{header}.csv"));
        std::fs::write(&file, format!("{header},A\n{}", rows(scale))).unwrap();
        let o = slipsim(&["analyze", file.to_str().unwrap(), "--nperseg", "16"]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{header}: {}", stderr(&o));
        assert!(
            out.starts_with("fs 1000 Hz,"),
            "{header}: a 1 kHz record: {out}"
        );
    }
    // No unit in the name: refused, naming the column; nothing written.
    let bad = temp_dir("units_time_columns_bad");
    let file = bad.join("data.csv");
    std::fs::write(&file, format!("stamp,A\n{}", rows(1e-3))).unwrap();
    let csv = bad.join("psd.csv");
    let o = slipsim(&[
        "analyze",
        file.to_str().unwrap(),
        "--nperseg",
        "16",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    refused(
        "analyze stamp,A",
        &o,
        &["\"stamp\"", "_ms", "line 1, column 1"],
        &bad,
        1,
    );
    // With --fs, a first column time_ms is the time, not a channel.
    let file = dir.join("time_ms.csv");
    let o = slipsim(&[
        "analyze",
        file.to_str().unwrap(),
        "--fs",
        "1000",
        "--nperseg",
        "16",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !out.contains("time_ms") && stderr(&o).contains("time_ms"),
        "--fs: time_ms left out and said so: {out} / {}",
        stderr(&o)
    );
}

/// `simulate --drive`: the time column in milliseconds is read as such (fs 8192 Hz, not 8.192),
/// and a header whose first name gives no unit is refused naming it, nothing written.
#[test]
fn a_drive_file_time_column_carries_its_unit() {
    let dir = temp_dir("units_drive");
    let rows: String = (0..410)
        .map(|i| {
            let v =
                0.05 * slipsim::math::sin(2.0 * std::f64::consts::PI * 100.0 * i as f64 / 8192.0);
            format!("{},{v}\n", i as f64 * 1000.0 / 8192.0)
        })
        .collect();
    let drive = dir.join("drive_ms.csv");
    std::fs::write(&drive, format!("t_ms,drive_V\n{rows}")).unwrap();
    let out = dir.join("sim");
    let o = slipsim(&[
        "simulate",
        "--drive",
        drive.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let fs = s["fs_hz"].as_f64().unwrap();
    assert!((fs - 8192.0).abs() < 1e-6 * 8192.0, "fs {fs}");

    let bad = temp_dir("units_drive_bad");
    let drive = bad.join("drive.csv");
    std::fs::write(&drive, format!("clock,drive_V\n{rows}")).unwrap();
    let o = slipsim(&[
        "simulate",
        "--drive",
        drive.to_str().unwrap(),
        "--out",
        bad.join("sim").to_str().unwrap(),
    ]);
    refused(
        "--drive clock,drive_V",
        &o,
        &["--drive", "\"clock\"", "_ms"],
        &bad,
        1,
    );
}

/// `calibrate --out` writes the calibrated springs with their unit, so the file it writes reads
/// back under the rule it follows (the digits are the shortest that give the same bits).
#[test]
fn calibrate_writes_its_numbers_with_their_units() {
    let dir = temp_dir("units_calibrate");
    let measured = dir.join("measured.csv");
    let o = slipsim(&[
        "frf",
        "--pin-scale",
        "0.7",
        "--csv",
        measured.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = dir.join("calibrated.toml");
    let o = slipsim(&[
        "calibrate",
        measured.to_str().unwrap(),
        "--joint-from",
        "C",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let joint: Vec<&str> = text
        .lines()
        .filter(|l| {
            [
                "[\"E\", \"C\"]",
                "[\"F\", \"D\"]",
                "[\"E\", \"D\"]",
                "[\"F\", \"C\"]",
            ]
            .iter()
            .any(|p| l.trim_start().starts_with(&format!("{{ nodes = {p}")))
        })
        .collect();
    assert_eq!(joint.len(), 4, "the pin joint's connections: {joint:?}");
    for l in &joint {
        let k = l.split("k = ").nth(1).unwrap();
        assert!(
            k.starts_with('"') && k.contains(" N/m\""),
            "a calibrated k without its unit: {l}"
        );
        assert!(l.contains(" kg/s\""), "c without its unit: {l}");
    }
    // And it reads back: `model` on it.
    let o = slipsim(&["model", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}
