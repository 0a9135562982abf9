//! Round trips (issue #22, item 3): what `simulate`, `run` and `analyze` write, `analyze`,
//! `simulate --drive`, `correlate` and `calibrate` read back.
//!
//! `simulate` writes its times in shortest round-trip form (they were 10 significant digits,
//! and at 8,192 Hz the steps then differed by more than 1e-6 relative after ~1 s); `analyze`
//! leaves out the columns that are not accelerations (`force_lbf`, `current_a`, and with `--fs`
//! a leading `t_s`) and keys channels by the model's labels (`8_g` is channel 8).

mod common;

use std::path::Path;

use common::{assert_close, slipsim, temp_dir};
use serde_json::Value;

fn ok(o: &std::process::Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn json_file(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// `simulate` on `shaker`, 4 s of the default white drive, into `dir/name`.
fn simulate(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = dir.join(name);
    let mut args = vec![
        "simulate",
        "--duration",
        "4s",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(&slipsim(&args), "simulate");
    out
}

/// simulate → analyze, with and without `--fs`: every channel of the model analysed under its
/// label, nothing else, and the Grms agreeing with simulate's rms.
#[test]
fn simulate_then_analyze() {
    let dir = temp_dir("rt-sim-analyze");
    let sim = simulate(&dir, "sim", &[]);
    let time = sim.join("time.csv");
    let summary = json_file(&sim.join("summary.json"));
    let rms = summary["rms_g"].as_object().unwrap();

    let a = slipsim(&["analyze", time.to_str().unwrap(), "--json"]);
    ok(&a, "analyze");
    let v: Value = serde_json::from_slice(&a.stdout).unwrap();
    let grms = v["grms"].as_object().unwrap();
    let names: Vec<&String> = grms.keys().collect();
    let expected: Vec<&String> = rms.keys().collect();
    assert_eq!(names.len(), expected.len(), "{names:?} vs {expected:?}");
    assert!(!grms.contains_key("force_lbf") && !grms.contains_key("current_a"));
    assert_close("fs", v["fs"].as_f64().unwrap(), 8192.0, 0.0, 1e-12);
    for (ch, r) in rms {
        let g = grms
            .get(ch)
            .unwrap_or_else(|| panic!("channel {ch} missing from {names:?}"))
            .as_f64()
            .unwrap();
        // Welch's Grms is the mean-removed rms over whole segments; simulate's is the plain rms.
        assert_close(&format!("Grms of {ch}"), g, r.as_f64().unwrap(), 0.0, 0.03);
    }

    let b = slipsim(&["analyze", time.to_str().unwrap(), "--fs", "8192", "--json"]);
    ok(&b, "analyze --fs");
    let w: Value = serde_json::from_slice(&b.stdout).unwrap();
    assert_eq!(
        w["grms"], v["grms"],
        "--fs 8192 must analyse the same channels alike"
    );
    let err = String::from_utf8_lossy(&b.stderr);
    assert!(err.contains("t_s") && err.contains("force_lbf"), "{err}");
}

/// simulate → simulate --drive: the first run's armature acceleration replayed on the ideal
/// shaker (`--drive-column A_g`) gives the same armature rms (6 significant digits written),
/// at the same sample rate.
#[test]
fn simulate_then_simulate_drive() {
    let dir = temp_dir("rt-sim-drive");
    let first = simulate(&dir, "first", &["--shaker", "ideal"]);
    let s1 = json_file(&first.join("summary.json"));
    let time = first.join("time.csv");
    let second = simulate(
        &dir,
        "second",
        &[
            "--shaker",
            "ideal",
            "--drive",
            time.to_str().unwrap(),
            "--drive-column",
            "A_g",
        ],
    );
    let s2 = json_file(&second.join("summary.json"));
    assert_close("fs", s2["fs_hz"].as_f64().unwrap(), 8192.0, 0.0, 1e-12);
    assert_eq!(s2["samples"], s1["samples"]);
    let a1 = s1["rms_g"]["A"].as_f64().unwrap();
    let a2 = s2["rms_g"]["A"].as_f64().unwrap();
    assert_close("armature rms", a2, a1, 0.0, 1e-5);

    // A column the file does not have is bad input.
    let o = slipsim(&[
        "simulate",
        "--shaker",
        "ideal",
        "--drive",
        time.to_str().unwrap(),
        "--drive-column",
        "Q_g",
        "--out",
        dir.join("third").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("Q_g"));
}

/// simulate → analyze --uff → correlate and calibrate: the H1 re channel 8 of a simulated
/// record is read back against the model it came from.
#[test]
fn simulate_then_analyze_uff_then_correlate_and_calibrate() {
    let dir = temp_dir("rt-sim-uff");
    let sim = simulate(&dir, "sim", &[]);
    let uff = dir.join("h1.uff");
    let a = slipsim(&[
        "analyze",
        sim.join("time.csv").to_str().unwrap(),
        "--reference",
        "8",
        "--uff",
        uff.to_str().unwrap(),
    ]);
    ok(&a, "analyze --uff");
    let c = slipsim(&["correlate", uff.to_str().unwrap(), "--json"]);
    ok(&c, "correlate");
    let v: Value = serde_json::from_slice(&c.stdout).unwrap();
    assert_eq!(v["control"], "8");
    assert!(v["channels"].as_array().unwrap().len() >= 10, "{v}");
    let cal = dir.join("calibrated.toml");
    let k = slipsim(&[
        "calibrate",
        uff.to_str().unwrap(),
        "--joint-from",
        "C",
        "--out",
        cal.to_str().unwrap(),
    ]);
    ok(&k, "calibrate");
    assert!(cal.exists());
    // The model's own data: the pin joint comes back at ×0.998 (notch 450.82 Hz measured on
    // 8 Hz lines against the model's 451.16 Hz).
    let text = String::from_utf8_lossy(&k.stdout);
    let scale: f64 = text
        .split("result: pin-joint springs x")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.trim_end_matches(',').parse().ok())
        .unwrap_or_else(|| panic!("no result line in {text}"));
    assert_close("pin-joint scale", scale, 1.0, 0.0, 0.01);
}
