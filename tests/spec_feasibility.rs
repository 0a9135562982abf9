//! `slipsim spec` as a shaker performance check (issue 32, item 4): the equalized drive's
//! requirements at full level against every rating, a verdict line, exit 3 when a rating is
//! exceeded, what a slope beyond the breakpoints adds, and nonsense bandwidths refused (exit 2,
//! naming `bandwidth`, nothing written). The physics is checked against closed forms computed
//! here from the reference alone: the armature's stroke and velocity on the ideal shaker, and the
//! rigid-body force M·a where the assembly moves as one body.

mod common;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use common::{assert_close, file_count, slipsim, temp_dir};
use serde_json::Value;
use slipsim::model::Model;
use slipsim::units::{G, INCH, LBF};

/// The default's reference line as `init` writes it.
const DEFAULT_REFERENCE: &str =
    r#"reference = [["10 Hz", "0.001 g^2/Hz"], ["2000 Hz", "0.001 g^2/Hz"]]"#;

/// `init`'s file in `dir` with `from` replaced by `to` (each must occur), as `name`.
fn init_file_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let o = slipsim(&["init"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut text = String::from_utf8(o.stdout).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "init's file lacks {from:?}");
        text = text.replacen(from, to, 1);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `init`'s file with a flat 10 g²/Hz over 10–2000 Hz (its slopes, 0 and −70 dB/oct, kept).
fn ten_g2(dir: &Path) -> PathBuf {
    init_file_with(
        dir,
        "ten.toml",
        &[(
            DEFAULT_REFERENCE,
            r#"reference = [["10 Hz", "10 g^2/Hz"], ["2000 Hz", "10 g^2/Hz"]]"#,
        )],
    )
}

/// `spec --json` with `args`, its exit code and the parsed output.
fn spec_json(args: &[&str]) -> (Option<i32>, Value) {
    let mut a = vec!["spec", "--json"];
    a.extend_from_slice(args);
    let o = slipsim(&a);
    let v = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "spec {args:?}: no JSON ({e}); stderr {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    (o.status.code(), v)
}

/// The check `name` of a `spec --json` output: (required, rating, exceeded).
fn check(v: &Value, name: &str) -> (f64, f64, bool) {
    let c = v["feasibility"]["checks"]
        .as_array()
        .expect("feasibility.checks")
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no check {name} in {}", v["feasibility"]));
    (
        c["required"].as_f64().unwrap(),
        c["rating"].as_f64().unwrap(),
        c["exceeded"].as_bool().unwrap(),
    )
}

/// The reference motion of a flat `s` ((m/s²)²/Hz) on the lines k·Δf, k in `lines`: (velocity
/// σ, displacement σ) = √(Σ S·Δf/(2πf)²), √(Σ S·Δf/(2πf)⁴), SI. On the ideal shaker the
/// armature's motion is the equalized drive's, and the drive follows the reference where the
/// displacement lives (the lowest lines, far below the table's first mode, where control 8
/// moves with the armature): the tool's figures must agree with these.
fn reference_motion(s: f64, df: f64, lines: std::ops::RangeInclusive<usize>) -> (f64, f64) {
    let (mut v, mut d) = (0.0, 0.0);
    for k in lines {
        let w = 2.0 * PI * k as f64 * df;
        v += s * df / (w * w);
        d += s * df / w.powi(4);
    }
    (v.sqrt(), d.sqrt())
}

/// The closed form's tolerance against the tool's stroke and velocity: 0.5 % (the equalized
/// drive is R/G, and at 5–50 Hz G differs from 1 by less than 0.1 % on the default; found
/// −0.02 % on the stroke, −0.04 % on the velocity, −0.12 % within the breakpoints).
const MOTION_REL: f64 = 5e-3;

/// The percentage after `exceeds <what> by ` in the verdict line.
fn excess_pct(verdict: &str, what: &str) -> f64 {
    let key = format!("exceeds {what} by ");
    let at = verdict
        .find(&key)
        .unwrap_or_else(|| panic!("verdict lacks {key:?}: {verdict}"));
    let rest = &verdict[at + key.len()..];
    rest[..rest.find(" %").expect("a percentage")]
        .parse()
        .unwrap()
}

/// A flat 10 g²/Hz over 10–2000 Hz in `init`'s file: 17.3 in pk-pk of stroke against 1.75 in
/// and 334 in/s against 70 in/s. Today's spec printed these and exited 0; the check exits 3 and
/// its verdict names stroke and velocity with the percentages, which agree with the closed form
/// of the reference's motion. On the old code: exit 0, no verdict line.
#[test]
fn ten_g2_exceeds_stroke_and_velocity_exit_3() {
    let dir = temp_dir("feas-ten");
    let file = ten_g2(&dir);
    let f = file.to_str().unwrap();
    let o = slipsim(&["spec", f]);
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "stdout {out}\nstderr {err}");
    let verdict = out
        .lines()
        .find(|l| l.starts_with("verdict: "))
        .unwrap_or_else(|| panic!("no verdict line in {out}"));
    eprintln!("{verdict}");
    let (k, rated_stroke, rated_vel) = (3.0, 1.75 * INCH, 70.0 * INCH);
    let (v, d) = reference_motion(10.0 * G * G, 5.0, 1..=400);
    for (what, closed, rating) in [
        ("stroke", 2.0 * k * d, rated_stroke),
        ("armature velocity 3σ", k * v, rated_vel),
    ] {
        let pct = excess_pct(verdict, what);
        let found = rating * (1.0 + pct / 100.0);
        eprintln!(
            "{what}: exceeds by {pct} % ⇒ {:.4} in (closed form {:.4} in)",
            found / INCH,
            closed / INCH
        );
        // The printed percentage has one decimal: 0.05 % of the rating besides the tolerance.
        assert_close(what, found, closed, 5e-4 * rating, MOTION_REL);
        assert!(err.contains(what), "stderr lacks {what}: {err}");
    }
    assert!(out.contains("EXCEEDED"), "{out}");
    // The JSON says the same, with the fields of the check.
    let (code, j) = spec_json(&[f]);
    assert_eq!(code, Some(3));
    assert_eq!(j["feasibility"]["feasible"], false);
    let (stroke, rating, over) = check(&j, "stroke_pp");
    assert!(over && rating == 1.75, "stroke {stroke} of {rating}");
    assert_close("stroke (JSON)", stroke * INCH, 2.0 * k * d, 0.0, MOTION_REL);
    let (vel, _, over) = check(&j, "velocity_peak");
    assert!(over);
    assert_close("velocity (JSON)", vel * INCH, k * v, 0.0, MOTION_REL);
    assert!(
        j["feasibility"]["verdict"]
            .as_str()
            .unwrap()
            .contains("exceeds stroke by"),
        "{}",
        j["feasibility"]["verdict"]
    );
    assert_eq!(file_count(&dir), 1, "spec writes nothing");
}

/// The default (Table 4.4 on the T-1000 with the TA130) is feasible: exit 0, a `feasible`
/// verdict, every rating of the physical drive path checked and none exceeded; `init`'s file
/// gives the same. On the old code: no verdict, no `feasibility` in the JSON.
#[test]
fn default_is_feasible_exit_0() {
    let o = slipsim(&["spec"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let verdict = out
        .lines()
        .find(|l| l.starts_with("verdict: "))
        .unwrap_or_else(|| panic!("no verdict line in {out}"));
    eprintln!("{verdict}");
    assert!(verdict.starts_with("verdict: feasible"), "{verdict}");
    let (code, j) = spec_json(&[]);
    assert_eq!(code, Some(0));
    let f = &j["feasibility"];
    assert_eq!(f["feasible"], true);
    assert_eq!(f["drive"], "voltage");
    let names = check_names(f);
    assert_eq!(
        names,
        [
            "controller_output_peak",
            "amplifier_voltage_rms",
            "amplifier_voltage_peak",
            "amplifier_current_rms",
            "amplifier_current_peak",
            "amplifier_power",
            "force_rms",
            "force_peak",
            "stroke_pp",
            "velocity_peak"
        ]
    );
    for n in names {
        let (req, rating, over) = check(&j, n);
        assert!(!over && req > 0.0 && req < rating, "{n}: {req} of {rating}");
    }
    // The coil: i = F/Bl, and in voltage mode u = gain × drive (the file's 133.447 N/A and
    // 16.97 V/V; the controller's output is compared as 3σ).
    let (force, ..) = check(&j, "force_rms");
    let (current, ..) = check(&j, "amplifier_current_rms");
    assert_close("F = Bl·i", force * LBF, 133.447 * current, 0.0, 1e-9);
    let (drive3, ..) = check(&j, "controller_output_peak");
    let (volts, ..) = check(&j, "amplifier_voltage_rms");
    assert_close("u = gain·drive", volts, 16.97 * drive3 / 3.0, 0.0, 1e-9);

    let dir = temp_dir("feas-default");
    let file = init_file_with(&dir, "init.toml", &[]);
    let (code, ji) = spec_json(&[file.to_str().unwrap()]);
    assert_eq!(code, Some(0));
    assert_eq!(ji["feasibility"], j["feasibility"]);
}

/// The ideal shaker has no amplifier: the check says so and compares only the force, stroke
/// and velocity; the stroke and velocity equal the reference's closed form (the armature's
/// prescribed motion is the equalized drive), with and without the initial slope's line at
/// 5 Hz, whose own rms is √(S·Δf). On the old code: no `--shaker` flag, no check.
#[test]
fn ideal_shaker_stroke_is_the_reference_closed_form() {
    let o = slipsim(&["spec", "--shaker", "ideal"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("ideal shaker") && out.contains("no controller volts or amplifier"),
        "{out}"
    );
    assert!(
        out.contains(
            "slope: the 0 dB/oct initial slope extends the reference below 10 Hz onto 1 line (5 Hz)"
        ),
        "{out}"
    );
    let (code, j) = spec_json(&["--shaker", "ideal"]);
    assert_eq!(code, Some(0));
    let f = &j["feasibility"];
    assert_eq!(f["drive"], "acceleration");
    let names = check_names(f);
    assert_eq!(
        names,
        ["force_rms", "force_peak", "stroke_pp", "velocity_peak"]
    );
    let s = 0.001 * G * G;
    let k = 3.0;
    let (v, d) = reference_motion(s, 5.0, 1..=400);
    let (stroke, ..) = check(&j, "stroke_pp");
    let (vel, ..) = check(&j, "velocity_peak");
    eprintln!(
        "stroke {stroke:.6} in pk-pk (closed form {:.6}), velocity 3σ {vel:.5} in/s ({:.5})",
        2.0 * k * d / INCH,
        k * v / INCH
    );
    assert_close("stroke", stroke * INCH, 2.0 * k * d, 0.0, MOTION_REL);
    assert_close("velocity", vel * INCH, k * v, 0.0, MOTION_REL);
    // Without the slope's line at 5 Hz (k = 2..400): what the slope adds is the difference.
    let ext = &f["slope_extensions"][0];
    assert_eq!(ext["below"], true);
    assert_eq!(ext["lines"], 1);
    assert_close(
        "extension rms",
        ext["rms"].as_f64().unwrap(),
        (s * 5.0).sqrt(),
        0.0,
        1e-12,
    );
    let (_, dw) = reference_motion(s, 5.0, 2..=400);
    let within = f["within_breakpoints_checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "stroke_pp")
        .unwrap()["required"]
        .as_f64()
        .unwrap();
    assert_close(
        "stroke within the breakpoints",
        within * INCH,
        2.0 * k * dw,
        0.0,
        MOTION_REL,
    );
}

/// The rigid-body force M·a beside the force: M the total of the model's node masses, a the
/// reference's rms. Where the assembly moves as one body (a reference at 20–100 Hz, below the
/// table's first modes) the ideal shaker's force Σ m·ẍ is M·a within 2 % (found −0.8 %). Over
/// 10–2000 Hz it is not a bound (the apparent mass falls above the first modes) and the tool
/// prints the ratio instead of calling it one. On the old code: no force in `spec` at all.
#[test]
fn rigid_force_in_the_rigid_band() {
    let dir = temp_dir("feas-rigid");
    let file = init_file_with(
        &dir,
        "rigid.toml",
        &[
            (
                DEFAULT_REFERENCE,
                r#"reference = [["20 Hz", "0.01 g^2/Hz"], ["100 Hz", "0.01 g^2/Hz"]]"#,
            ),
            ("initial_slope = \"0 dB/oct\"\n", ""),
            ("final_slope = \"-70 dB/oct\"\n", ""),
        ],
    );
    let (code, j) = spec_json(&[file.to_str().unwrap(), "--shaker", "ideal"]);
    assert_eq!(code, Some(0), "{}", j["feasibility"]);
    let mass: f64 = Model::los_alamos().nodes.iter().map(|n| n.mass).sum();
    // Lines 20, 25, …, 100 Hz: 17 lines of 0.01 g²/Hz × 5 Hz.
    let a = (0.01 * G * G * 5.0 * 17.0).sqrt();
    let f = &j["feasibility"];
    assert_close(
        "moving mass",
        f["moving_mass_kg"].as_f64().unwrap(),
        mass,
        0.0,
        1e-12,
    );
    assert_close(
        "M·a",
        f["rigid_force_rms_lbf"].as_f64().unwrap() * LBF,
        mass * a,
        0.0,
        1e-9,
    );
    assert!(
        f["slope_extensions"].as_array().unwrap().is_empty(),
        "no slopes: {}",
        f["slope_extensions"]
    );
    let (force, ..) = check(&j, "force_rms");
    eprintln!(
        "force {force:.2} lbf rms, M·a {:.2} lbf rms",
        mass * a / LBF
    );
    assert_close("force in the rigid band", force * LBF, mass * a, 0.0, 0.02);
    let o = slipsim(&["spec"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("rigid body M·a") && out.contains("the model's is"),
        "{out}"
    );
}

/// Nonsense bandwidths are refused with exit 2 by a message naming `bandwidth`, for `spec`
/// and `run` alike, nothing written: 2e6 Hz (above the 50 kHz a random test can have here), and
/// 40 kHz over 2 lines (20 kHz apart: no control line within the reference's 10–2000 Hz). On
/// the old code `spec` accepted both and printed a 0.000 Grms reference (exit 0).
#[test]
fn nonsense_bandwidths_are_refused() {
    let dir = temp_dir("feas-bandwidth");
    let cases = [
        (
            "huge.toml",
            vec![(r#"bandwidth = "2000 Hz""#, r#"bandwidth = "2e6 Hz""#)],
            "above the 50000 Hz",
        ),
        (
            "coarse.toml",
            vec![
                (r#"bandwidth = "2000 Hz""#, r#"bandwidth = "40000 Hz""#),
                ("lines = 400", "lines = 2"),
            ],
            "no control line within the reference",
        ),
    ];
    for (name, edits, why) in cases {
        let file = init_file_with(&dir, name, &edits);
        let f = file.to_str().unwrap();
        let o = slipsim(&["spec", f]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(o.stdout.is_empty(), "{name}: nothing printed");
        assert!(err.contains("`bandwidth`"), "{name}: {err}");
        assert!(err.contains(why), "{name}: {err}");
        let out = dir.join(format!("run-{name}"));
        let o = slipsim(&["run", "-q", f, "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "run {name}: {err}");
        assert!(err.contains("`bandwidth`"), "run {name}: {err}");
        assert!(!out.exists(), "run {name}: nothing written");
    }
    // Two files written by the test itself, nothing else.
    assert_eq!(file_count(&dir), 2);
}

/// `spec --help` states its exit codes, 3 among them.
#[test]
fn spec_help_lists_exit_3() {
    let o = slipsim(&["spec", "--help"]);
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(h.contains("3 it exceeds a rating"), "{h}");
    let o = slipsim(&["--help"]);
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(h.contains("`spec`: the test exceeds a rating"), "{h}");
}

/// The names of the feasibility section's checks, in order.
fn check_names(f: &serde_json::Value) -> Vec<&str> {
    f["checks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect()
}
