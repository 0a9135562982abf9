//! Issue 22 item 9: `frf FILE` honours the file's control setup. With control on 7 and 9
//! averaged, the transfer functions are relative to the signal the controller equalizes: the
//! channels' PSDs averaged line by line, |H_i| = |h_i| / √(mean |h_c|²) with h relative to any
//! common channel, and the phase of the complex mean (src/control/reference.rs). The check is
//! independent of that module: it rebuilds the expected values from `frf --control 8`, the
//! single-reference path.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{slipsim, temp_dir};
use std::collections::HashMap;
use std::path::Path;

/// A default file whose `[test]` controls on 7 and 9 with `strategy`.
fn rig(dir: &Path, strategy: &str) -> String {
    let out = dir.join(format!("rig-{strategy}.toml"));
    let o = slipsim(&["init", "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("\ncontrol = [\"8\"]\n"),
        "init writes the control"
    );
    let text = text.replace(
        "\ncontrol = [\"8\"]\n",
        &format!("\ncontrol = [\"7\", \"9\"]\nstrategy = \"{strategy}\"\n"),
    );
    std::fs::write(&out, text).unwrap();
    out.to_str().unwrap().to_string()
}

/// Columns of a `frf --csv` file by name.
fn csv(path: &Path) -> HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: HashMap<String, Vec<f64>> =
        names.iter().map(|n| (n.clone(), Vec::new())).collect();
    for l in lines {
        for (n, v) in names.iter().zip(l.split(',')) {
            cols.get_mut(n).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

fn frf_csv(dir: &Path, name: &str, args: &[&str]) -> HashMap<String, Vec<f64>> {
    let path = dir.join(name);
    let mut a = vec!["frf"];
    a.extend_from_slice(args);
    a.extend_from_slice(&[
        "--band",
        "10:2000",
        "--df",
        "5",
        "--csv",
        path.to_str().unwrap(),
    ]);
    let o = slipsim(&a);
    assert!(
        o.status.success(),
        "{a:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    csv(&path)
}

fn wrap_deg(x: f64) -> f64 {
    (x + 180.0).rem_euclid(360.0) - 180.0
}

#[test]
fn averaged_control_is_the_reference_of_frf() {
    let dir = temp_dir("frf-control-set-avg");
    let file = rig(&dir, "average");
    let avg = frf_csv(&dir, "avg.csv", &[&file]);
    let re8 = frf_csv(&dir, "re8.csv", &[&file, "--control", "8"]);
    let channels = ["A", "G", "C", "E", "1", "2", "5", "7", "8", "9"];
    let n = re8["frequency_hz"].len();
    assert_eq!(avg["frequency_hz"], re8["frequency_hz"]);
    let mut worst_mag = 0.0_f64;
    let mut worst_phase = 0.0_f64;
    for i in 0..n {
        let h = |ch: &str| {
            let (m, p) = (re8[ch][i], re8[&format!("{ch}_phase_deg")][i].to_radians());
            (m * p.cos(), m * p.sin())
        };
        let (h7, h9) = (h("7"), h("9"));
        let psd = (h7.0 * h7.0 + h7.1 * h7.1 + h9.0 * h9.0 + h9.1 * h9.1) / 2.0;
        let mean_phase = ((h7.1 + h9.1) / 2.0)
            .atan2((h7.0 + h9.0) / 2.0)
            .to_degrees();
        for ch in channels {
            let want = re8[ch][i] / psd.sqrt();
            let got = avg[ch][i];
            worst_mag = worst_mag.max((got - want).abs() / want);
            let want_p = re8[&format!("{ch}_phase_deg")][i] - mean_phase;
            let got_p = avg[&format!("{ch}_phase_deg")][i];
            worst_phase = worst_phase.max(wrap_deg(got_p - want_p).abs());
        }
        // What the controller holds: the mean of the control channels' PSDs is the reference.
        let m = (avg["7"][i].powi(2) + avg["9"][i].powi(2)) / 2.0;
        assert!((m - 1.0).abs() < 1e-9, "line {i}: mean |H7|², |H9|² = {m}");
    }
    // Magnitudes are written with 17 significant digits; phases with 6 decimals (1e-6°,
    // several roundings added up stay below 1e-4°).
    assert!(worst_mag < 1e-9, "magnitude off by {worst_mag:e}");
    assert!(worst_phase < 1e-4, "phase off by {worst_phase}°");
    // The file's control is the label, and a flag still overrides it.
    let o = slipsim(&["frf", &file, "--band", "10:2000", "--df", "5"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("re control 7+9 averaged"), "{text}");
    let o = slipsim(&[
        "frf",
        &file,
        "--band",
        "10:2000",
        "--df",
        "5",
        "--control",
        "8",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("re control 8,"));
}

#[test]
fn maximum_control_is_the_larger_channel() {
    let dir = temp_dir("frf-control-set-max");
    let file = rig(&dir, "maximum");
    let max = frf_csv(&dir, "max.csv", &[&file]);
    let re8 = frf_csv(&dir, "re8.csv", &[&file, "--control", "8"]);
    let mut switched = 0;
    for i in 0..re8["frequency_hz"].len() {
        let big = re8["7"][i].max(re8["9"][i]);
        switched += usize::from(re8["7"][i] > re8["9"][i]);
        for ch in ["A", "C", "2", "5", "8"] {
            let want = re8[ch][i] / big;
            assert!(
                (max[ch][i] - want).abs() <= 1e-9 * want,
                "{ch} at line {i}: {} vs {want}",
                max[ch][i]
            );
        }
        assert!((max["7"][i].max(max["9"][i]) - 1.0).abs() < 1e-9);
    }
    // The check means something only if the larger channel changes over the band.
    let n = re8["frequency_hz"].len();
    assert!(
        switched > 0 && switched < n,
        "7 larger at {switched} of {n} lines"
    );
}

#[test]
fn an_unknown_control_in_the_flags_is_bad_input() {
    let o = slipsim(&["frf", "--control", "7,99"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("99"));
}

/// The default file with one `[[test_mass]]` of 30 lb between 2 and 5 and control on 5.
fn rig_with_mass(dir: &Path) -> String {
    let out = dir.join("tm.toml");
    let o = slipsim(&["init", "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&out)
        .unwrap()
        .replacen(
            "# [[test_mass]]\n# name = \"octagon\"",
            "[[test_mass]]\nname = \"octagon\"",
            1,
        )
        .replacen("# mass = \"56 lb\"", "mass = \"30 lb\"", 1)
        .replacen("# between = [\"5\", \"8\"]", "between = [\"2\", \"5\"]", 1)
        .replacen("\ncontrol = [\"8\"]\n", "\ncontrol = [\"5\"]\n", 1);
    assert!(text.contains("\n[[test_mass]]\n") && text.contains("\nmass = \"30 lb\""));
    std::fs::write(&out, text).unwrap();
    out.to_str().unwrap().to_string()
}

fn rms_db_of(args: &[&str]) -> f64 {
    let mut a = vec![
        "advise",
        "--json",
        "--at",
        "2-5",
        "--control-candidates",
        "5",
    ];
    a.extend_from_slice(args);
    let o = slipsim(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["candidates"][0]["input"]["rms_db"].as_f64().unwrap()
}

/// `advise FILE` takes the file's one test mass as the specimen and moves it: the model it
/// starts from no longer has it (so the mass is not counted twice), and the file's own setup
/// is placed in the ranking.
#[test]
fn advise_moves_the_files_test_mass() {
    let dir = temp_dir("advise-file-mass");
    let file = rig_with_mass(&dir);
    let from_file = rms_db_of(&[&file]);
    // Independent: the default model (no test mass) with a 30 lb specimen given on the line.
    let by_flag = rms_db_of(&["--specimen", "30lb"]);
    assert_eq!(
        from_file.to_bits(),
        by_flag.to_bits(),
        "{from_file} vs {by_flag}"
    );
    // With --specimen the file's mass stays where it is: another, heavier structure.
    let both = rms_db_of(&[&file, "--specimen", "30lb"]);
    assert!((both - from_file).abs() > 0.01, "{both} vs {from_file}");
    // The 56 lb default specimen gives a different answer, so the file's mass was used.
    let default = rms_db_of(&[]);
    assert!(
        (default - from_file).abs() > 0.01,
        "{default} vs {from_file}"
    );
    let o = slipsim(&["advise", &file, "--top", "1"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("13.6 kg (the file's [[test_mass]] at 2-5"),
        "{text}"
    );
    assert!(
        text.contains("the file's setup (specimen at 2-5, control 5) ranks "),
        "{text}"
    );
}
