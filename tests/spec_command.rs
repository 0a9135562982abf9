//! `slipsim spec [FILE]` (issue #22, item 6): the effective test, printed before a run.

mod common;

use common::{assert_close, slipsim};
use serde_json::Value;
use slipsim::control::TestSpec;
use slipsim::model::Model;
use slipsim::units::{G, INCH};

fn spec_json(args: &[&str]) -> Value {
    let mut a = vec!["spec", "--json"];
    a.extend_from_slice(args);
    let o = slipsim(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The default is Table 4.4: 1.41 Grms, the schedule −18 (pre-test), −12, −9, −6, −3, full, and
/// the reference's velocity and displacement on the control lines equal their closed form.
#[test]
fn default_spec_is_table_4_4() {
    let v = spec_json(&[]);
    let spec = TestSpec::table_4_4(&Model::los_alamos());
    assert_close(
        "reference Grms",
        v["reference_grms"].as_f64().unwrap(),
        spec.reference_grms() / G,
        0.0,
        1e-12,
    );
    assert_close(
        "Grms ≈ 1.41",
        v["reference_grms"].as_f64().unwrap(),
        1.41,
        0.01,
        0.0,
    );
    let levels: Vec<f64> = v["schedule"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["level_db"].as_f64().unwrap())
        .collect();
    assert_eq!(levels, [-18.0, -12.0, -9.0, -6.0, -3.0, 0.0]);

    // Closed form: the default is flat at S = 0.001 g²/Hz on every line k·Δf, k = 1..N
    // (N = 400, Δf = 5 Hz; the 0 dB/oct initial slope carries 10 Hz's level down to 5 Hz), so
    // v² = S·Δf·Σ 1/(2πkΔf)² and d² = S·Δf·Σ 1/(2πkΔf)⁴, with Σ_{k≤N} 1/k² = π²/6 − 1/N +
    // 1/(2N²) − 1/(6N³) + … and Σ_{k≤N} 1/k⁴ = π⁴/90 − 1/(3N³) + 1/(2N⁴) − … .
    let (n, df) = (spec.lines as f64, spec.df());
    assert_eq!((n, df), (400.0, 5.0));
    let pi = std::f64::consts::PI;
    let z2 = pi * pi / 6.0 - 1.0 / n + 1.0 / (2.0 * n * n) - 1.0 / (6.0 * n.powi(3));
    let z4 = pi.powi(4) / 90.0 - 1.0 / (3.0 * n.powi(3)) + 1.0 / (2.0 * n.powi(4));
    let s = 0.001 * G * G;
    let w = 2.0 * pi * df;
    let vel = (s * df * z2 / (w * w)).sqrt();
    let disp = (s * df * z4 / w.powi(4)).sqrt();
    let m = &v["reference_motion"];
    let (v_rms, d_rms) = (
        m["velocity_rms"].as_f64().unwrap(),
        m["displacement_rms"].as_f64().unwrap(),
    );
    eprintln!(
        "reference velocity {:.4} in/s rms (closed form {:.4}), displacement {:.6} in rms ({:.6})",
        v_rms / INCH,
        vel / INCH,
        d_rms / INCH,
        disp / INCH
    );
    assert_close("velocity rms", v_rms, vel, 0.0, 1e-9);
    assert_close("displacement rms", d_rms, disp, 0.0, 1e-9);
}

/// The text names every section a user checks, and `--control`/`--duration` are the run's.
#[test]
fn spec_text_and_overrides() {
    let o = slipsim(&["spec", "--control", "7,9", "--duration", "30s"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8_lossy(&o.stdout);
    for want in [
        "reference (g²/Hz",
        "slopes:",
        "band: 2000 Hz in 400 lines",
        "Grms",
        "in/s rms",
        "in pk-pk",
        "tolerances:",
        "limits",
        "schedule: pre-test -18 dB",
        "full level for 30 s",
        "control: 7,9 (Average)",
    ] {
        assert!(t.contains(want), "missing {want:?} in\n{t}");
    }
    let bad = slipsim(&["spec", "--control", "Z9"]);
    assert_eq!(bad.status.code(), Some(2));
}
