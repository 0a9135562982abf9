//! Controller conventions (issue #22, item 7): Grms alarm and abort relative to the reference
//! (Table 4.4's absolute levels still expressible), the reference outside its breakpoints, the
//! pre-test checked against its own expected level.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{slipsim, temp_dir};
use slipsim::control::{GrmsLimit, PretestGain, RunOptions, RunResult, Status, TestSpec, run_test};
use slipsim::model::{DEFAULT_TOML, DriveKind, Model, load_str};
use slipsim::units::G;

/// The default model with `test` as its `[test]` section, and the spec it gives.
fn with_test(test: &str) -> (Model, TestSpec) {
    let text = format!("{DEFAULT_TOML}\n[test]\n{test}\n");
    let (model, loaded) = load_str(&text, "test.toml").unwrap();
    let spec = TestSpec::from_doc(&loaded.test.unwrap(), &model).unwrap();
    (model, spec)
}

fn run(model: &Model, spec: &TestSpec, opts: &RunOptions) -> RunResult {
    run_test(model, spec, opts, |_| {}).unwrap()
}

/// A 6 Grms profile (0.018 g²/Hz over the 400 lines of 5 Hz: √(0.018 · 2000) = 6.0 Grms) runs
/// to completion with the default relative levels (+6.5/+9 dB), while Table 4.4's absolute
/// 4.0 g aborts it at the first level whose reference is above 4.0 Grms (−3 dB: 4.25 Grms) on
/// the Grms check, not on a rig limit.
#[test]
fn six_grms_profile_completes_with_relative_levels_and_aborts_on_absolute() {
    let profile = "reference = [[\"10 Hz\", \"0.018 g^2/Hz\"], [\"2000 Hz\", \"0.018 g^2/Hz\"]]\n\
                   initial_slope = \"0 dB/oct\"\nfinal_slope = \"-70 dB/oct\"\nduration = \"20 s\"\n";
    let (model, spec) = with_test(profile);
    assert!((spec.reference_grms() / G - 6.0).abs() < 1e-9);
    assert_eq!(spec.grms_abort, GrmsLimit::RelativeDb(9.0));
    let res = run(&model, &spec, &RunOptions::default());
    assert_eq!(res.status, Status::Complete, "{}", res.reason);
    let last = res.loops.last().unwrap();
    assert!(
        (last.control_grms_g / 6.0 - 1.0).abs() < 0.05,
        "control {} Grms at full level",
        last.control_grms_g
    );

    let (model, spec) = with_test(&format!(
        "{profile}grms_alarm = \"3.0 g\"\ngrms_abort = \"4.0 g\"\n"
    ));
    assert_eq!(spec.grms_abort, GrmsLimit::Absolute(4.0 * G));
    let res = run(&model, &spec, &RunOptions::default());
    assert_eq!(res.status, Status::Aborted);
    assert!(
        res.reason.contains("exceeds the 4.00 Grms abort level"),
        "{}",
        res.reason
    );
    let last = res.loops.last().unwrap();
    assert!(
        last.control_grms_g > 4.0,
        "aborted at {} Grms",
        last.control_grms_g
    );
    // The level it stopped at asks for more than 4.0 Grms; the level before it did not.
    let r_at = |db: f64| 6.0 * 10f64.powf(db / 20.0);
    assert!(r_at(last.level_db) > 4.0 && r_at(last.level_db - spec.level_step_db) < 4.0);
    // Every earlier loop stayed below the 3.0 g alarm? Not required; but none aborted early:
    assert!(
        res.loops
            .iter()
            .rev()
            .skip(1)
            .all(|l| l.control_grms_g <= 4.0)
    );
}

/// Slopes keep Table 4.4's meaning: an initial slope of 0 dB/oct extends the first
/// breakpoint's level flat below it, a slope of s dB/oct falls or rises by s dB per octave; a
/// profile given without slopes is zero outside its breakpoints, its Grms is that of the lines
/// inside (closed form), and a run on it completes with finite errors (the zero lines carry
/// none).
#[test]
fn slopes_and_a_profile_without_slopes() {
    let g2 = G * G;
    // The default: 0 dB/oct below 10 Hz, −70 dB/oct above 2000 Hz.
    let d = TestSpec::table_4_4(&Model::los_alamos());
    assert_eq!(d.reference_at(5.0), 0.001 * g2);
    assert_eq!(d.reference_at(10.0), 0.001 * g2);
    // Given slopes: +6 dB/oct below (one octave below is 6 dB down), −12 above.
    let (_, s) = with_test(
        "reference = [[\"100 Hz\", \"0.002 g^2/Hz\"], [\"1000 Hz\", \"0.002 g^2/Hz\"]]\n\
         initial_slope = \"6 dB/oct\"\nfinal_slope = \"-12 dB/oct\"",
    );
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(s.reference_at(50.0), 0.002 * g2 * 10f64.powf(-0.6)) < 1e-12);
    assert!(rel(s.reference_at(2000.0), 0.002 * g2 * 10f64.powf(-1.2)) < 1e-12);
    // No slopes: zero outside, the breakpoints' level inside.
    let (model, s) = with_test(
        "reference = [[\"100 Hz\", \"0.002 g^2/Hz\"], [\"1000 Hz\", \"0.002 g^2/Hz\"]]\n\
         duration = \"10 s\"",
    );
    assert_eq!(s.initial_slope_db_oct, None);
    assert_eq!(s.final_slope_db_oct, None);
    assert_eq!(s.reference_at(95.0), 0.0);
    assert_eq!(s.reference_at(1005.0), 0.0);
    assert!(rel(s.reference_at(500.0), 0.002 * g2) < 1e-12);
    // Lines 100, 105, …, 1000 Hz: 181 lines of 5 Hz at 0.002 g²/Hz.
    let want = (181.0 * 5.0 * 0.002f64).sqrt();
    assert!(
        rel(s.reference_grms() / G, want) < 1e-12,
        "{} vs {want}",
        s.reference_grms() / G
    );
    let res = run(&model, &s, &RunOptions::default());
    assert_eq!(res.status, Status::Complete, "{}", res.reason);
    for l in res.loops.iter().filter(|l| !l.pretest) {
        assert!(
            l.error_rms_db.is_finite() && l.error_max_db.is_finite(),
            "loop {}: error {} / {}",
            l.index,
            l.error_rms_db,
            l.error_max_db
        );
    }
    let last = res.loops.last().unwrap();
    assert!(
        rel(last.control_grms_g, want) < 0.1,
        "control {} Grms, reference {want}",
        last.control_grms_g
    );
    // A profile that covers no control line is bad input: the message names the line
    // spacing and the nearest line (the spec's bandwidth check, which comes first).
    let text = format!(
        "{DEFAULT_TOML}\n[test]\nreference = [[\"101 Hz\", \"0.002 g^2/Hz\"], [\"104 Hz\", \"0.002 g^2/Hz\"]]\n"
    );
    let (model, loaded) = load_str(&text, "t.toml").unwrap();
    let err = TestSpec::from_doc(&loaded.test.unwrap(), &model).unwrap_err();
    assert!(
        err.to_string()
            .contains("none falls within the reference's 101 to 104 Hz (the nearest is at 105 Hz)"),
        "{err}"
    );
}

/// The pre-test reaches its own expected level, the reference's Grms at −18 dB (0.178 Grms on
/// the default), on the physical drive path and on the ideal shaker: the nominal gain weights
/// |H|² by the reference, from the model's response at the control point. The first loop
/// starts from rest (the response builds up over it); loops 2–4 are within ±1 dB on the
/// physical path, ±3 dB on the ideal shaker (before issue #22: +13 to +17 dB there). With the
/// thesis-era gain of 1 on the ideal shaker ([`PretestGain::Legacy`]) the pre-test overshoots
/// by more than the +9 dB abort and the run now stops there.
#[test]
fn pretest_reaches_and_is_checked_against_its_own_level() {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.duration_s = 5.0;
    let expected = spec.reference_grms() / G * 10f64.powf(-18.0 / 20.0);
    assert!((expected - 0.1780).abs() < 1e-4);
    for drive in [DriveKind::Voltage, DriveKind::Acceleration] {
        let opts = RunOptions {
            drive: Some(drive),
            ..RunOptions::default()
        };
        let res = run(&model, &spec, &opts);
        let pre: Vec<f64> = res
            .loops
            .iter()
            .filter(|l| l.pretest)
            .map(|l| l.control_grms_g)
            .collect();
        assert_eq!(pre.len(), 4, "{drive:?}");
        let db: Vec<f64> = pre.iter().map(|g| 20.0 * (g / expected).log10()).collect();
        // Loops 2–4; the first starts from rest. The ideal shaker's control point is dominated
        // by lightly damped table modes (no back-EMF damping): few degrees of freedom in a
        // 0.8 s loop, so its loop-to-loop scatter is ±2 dB where the physical path's is ±0.5.
        let tol = match drive {
            DriveKind::Voltage => 1.0,
            DriveKind::Acceleration => 3.0,
        };
        assert!(
            (-6.0..=tol).contains(&db[0]) && db[1..].iter().all(|d| d.abs() <= tol),
            "{drive:?}: pre-test {pre:?} Grms, {db:?} dB re {expected:.4}"
        );
        assert_eq!(res.status, Status::Complete, "{drive:?}: {}", res.reason);
    }
    let legacy = RunOptions {
        drive: Some(DriveKind::Acceleration),
        pretest_gain: PretestGain::Legacy,
        ..RunOptions::default()
    };
    let res = run(&model, &spec, &legacy);
    assert_eq!(res.status, Status::Aborted);
    assert!(
        res.loops.iter().all(|l| l.pretest),
        "stopped in the pre-test"
    );
    assert!(res.reason.contains("in the pre-test"), "{}", res.reason);
    let last = res.loops.last().unwrap();
    let (_, abort) = (
        GrmsLimit::DEFAULT_ALARM.at(expected),
        GrmsLimit::DEFAULT_ABORT.at(expected),
    );
    assert!(last.control_grms_g > abort, "{} Grms", last.control_grms_g);
    assert!(!last.alarms.is_empty(), "the alarm is raised too");
}

/// Through the CLI: a pre-test above an absolute Grms abort stops the run with exit 3, its
/// outputs written and `summary.json` saying why; the pre-test rows of loops.csv have blank
/// error columns.
#[test]
fn pretest_abort_exits_3() {
    let dir = temp_dir("pretest-abort");
    let file = dir.join("t.toml");
    std::fs::write(
        &file,
        format!("{DEFAULT_TOML}\n[test]\ngrms_alarm = \"0.1 g\"\ngrms_abort = \"0.12 g\"\n"),
    )
    .unwrap();
    let out = dir.join("out");
    let o = slipsim(&[
        "run",
        "-q",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "aborted");
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("pre-test") && reason.contains("0.12 Grms abort"),
        "{reason}"
    );
    assert_eq!(s["loops"], 0);
    let csv = std::fs::read_to_string(out.join("loops.csv")).unwrap();
    assert!(!csv.contains("NaN"), "{csv}");
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for row in csv.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[col("pretest")], "true");
        assert_eq!(f[col("error_max_db")], "", "{row}");
        assert_eq!(f[col("error_rms_db")], "", "{row}");
    }
}

/// Bad Grms levels are bad input (exit 2, nothing written), named with their line in the file:
/// a level that is not positive, a unit that is neither dB nor an acceleration, an abort at or
/// below the alarm.
#[test]
fn bad_grms_levels_exit_2() {
    for (name, section, expect) in [
        (
            "negative-db",
            r#"grms_abort = "-3 dB""#,
            "Grms abort must be positive",
        ),
        (
            "zero-g",
            r#"grms_alarm = "0 g""#,
            "Grms alarm must be positive",
        ),
        (
            "volts",
            r#"grms_alarm = "3 V""#,
            "Grms alarm (dB re the reference, or g)",
        ),
        (
            "abort-below-alarm",
            "grms_alarm = \"+9 dB\"\ngrms_abort = \"+6 dB\"",
            "the Grms abort level (+6.0 dB re the reference) must lie above",
        ),
    ] {
        let dir = temp_dir(&format!("bad-grms-{name}"));
        let path = dir.join("t.toml");
        std::fs::write(&path, format!("{DEFAULT_TOML}\n[test]\n{section}\n")).unwrap();
        let out = dir.join("out");
        let o = slipsim(&[
            "run",
            "-q",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(expect), "{name}: `{expect}` not in\n{err}");
        // The snippet points at the value's line (the abort's, after the alarm's, in the last case).
        let line = DEFAULT_TOML.lines().count() + 2 + section.lines().count();
        assert!(
            err.contains(&format!("t.toml:{line}:")),
            "{name}: no line {line} in\n{err}"
        );
        assert!(!out.exists() || std::fs::read_dir(&out).unwrap().next().is_none());
    }
}
