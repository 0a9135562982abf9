//! `calibrate --damping half-power` (issue 22 item 9): the damping stage reads the model's
//! transfer functions as it reads the data and scales the dampers by one factor, so on data the
//! model made itself with only the pin joint changed it leaves every damper where it was (before
//! the fix: K–A from 325 to 842,270 kg/s, FRAC from 1.000 to 0.67), and on data made with every
//! damper doubled it doubles them.

mod common;

use common::{assert_close, slipsim, temp_dir};
use slipsim::frf::{Band, NotchParams, transfer_functions};
use slipsim::io::frfuff;
use slipsim::model::{ConnectionKind, Model, load_str};
use slipsim::study::calibrate::{
    DampingParams, JointParams, Measured, MeasuredChannel, calibrate_damping, calibrate_joint,
    correlate,
};

/// Pin-joint scale of the synthetic "measurement" (the case).
const PIN: f64 = 0.8;
/// Damper factor of the second "measurement".
const DAMPERS: f64 = 2.0;
/// Dampers recovered within 1 %: the joint is recovered to its 0.1 Hz notch tolerance and ζ to
/// the stage's 1e-3, and ζ is nearly proportional to c at these damping ratios (≈ 1 %).
const REL: f64 = 0.01;

fn measured_of(model: &Model) -> Measured {
    let f = Band::default().lines().unwrap();
    let frf = transfer_functions(model, "8", &f).unwrap();
    Measured {
        control: "8".into(),
        channels: frf
            .channels()
            .map(|(_, c)| MeasuredChannel {
                name: c.name.clone(),
                frequency_hz: f.clone(),
                h: c.h.clone(),
                has_phase: true,
            })
            .collect(),
    }
}

fn mean_frac(model: &Model, measured: &Measured) -> f64 {
    let c = correlate(model, measured, &NotchParams::default()).unwrap();
    let v: Vec<f64> = c
        .channels
        .iter()
        .filter(|c| c.channel != "8")
        .map(|c| c.frac)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

fn assert_dampers(case: &str, found: &Model, truth: &Model) {
    for (i, (a, b)) in found.connections.iter().zip(&truth.connections).enumerate() {
        assert_close(&format!("{case}: connection {i} c"), a.c, b.c, 0.0, REL);
    }
}

#[test]
fn only_the_pin_joint_changed_leaves_the_dampers() {
    let mut truth = Model::los_alamos();
    truth.scale_pin_joint(PIN);
    let measured = measured_of(&truth);
    let (joint, j) =
        calibrate_joint(&Model::los_alamos(), &measured, &JointParams::default()).unwrap();
    assert_close("pin scale", j.scale, PIN, 0.0, 0.01);
    let before = mean_frac(&joint, &measured);
    let (cal, d) = calibrate_damping(&joint, &measured, &DampingParams::default()).unwrap();
    let after = mean_frac(&cal, &measured);
    eprintln!(
        "pin x{PIN}: damper scale {:.6}, zeta measured {:.5}, model {:.5} -> {:.5}, {} peaks, FRAC {before:.6} -> {after:.6}",
        d.scale,
        d.measured_zeta,
        d.model_zeta_before,
        d.model_zeta_after,
        d.matched.len()
    );
    assert_close("damper scale", d.scale, 1.0, 0.0, REL);
    assert_dampers("pin x0.8", &cal, &truth);
    assert!(after >= before - 1e-4, "FRAC fell from {before} to {after}");
}

#[test]
fn doubled_dampers_are_doubled() {
    let mut truth = Model::los_alamos();
    for c in &mut truth.connections {
        if c.kind == ConnectionKind::Listed {
            c.c *= DAMPERS;
        }
    }
    let measured = measured_of(&truth);
    let base = Model::los_alamos();
    let before = mean_frac(&base, &measured);
    let (cal, d) = calibrate_damping(&base, &measured, &DampingParams::default()).unwrap();
    let after = mean_frac(&cal, &measured);
    eprintln!(
        "dampers x{DAMPERS}: scale {:.6}, zeta measured {:.5}, model {:.5} -> {:.5}, FRAC {before:.6} -> {after:.6}",
        d.scale, d.measured_zeta, d.model_zeta_before, d.model_zeta_after
    );
    assert!(d.model_zeta_before < d.measured_zeta, "{d:?}");
    assert_close("damper scale", d.scale, DAMPERS, 0.0, REL);
    assert_dampers("dampers x2", &cal, &truth);
    assert!(after > before, "FRAC {before} -> {after}");
}

#[test]
fn cli_joint_and_damping_on_the_models_own_data() {
    let dir = temp_dir("cal-damping");
    let mut truth = Model::los_alamos();
    truth.scale_pin_joint(PIN);
    let frf = transfer_functions(&truth, "8", &Band::default().lines().unwrap()).unwrap();
    let uff = dir.join("m.uff");
    frfuff::write_frf(&uff, &frf).unwrap();
    let out = dir.join("cal.toml");
    let o = slipsim(&[
        "calibrate",
        uff.to_str().unwrap(),
        "--joint-from",
        "C",
        "--damping",
        "half-power",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_close(
        "json damper scale",
        v["damping"]["scale"].as_f64().unwrap(),
        1.0,
        0.0,
        REL,
    );
    let (m, _) = load_str(&std::fs::read_to_string(&out).unwrap(), "cal").unwrap();
    assert_dampers("cli", &m, &truth);
    let _ = std::fs::remove_dir_all(&dir);
}
