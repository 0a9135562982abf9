//! issue #21 (items 4, 6, 7): the FE table coupled to the lumped shaker, fixture and driver bar
//! (the hybrid model), its modal reduction (the table's modes to 6 kHz plus static residual
//! vectors at the attachment line), and `examples/kimball-fe.toml`.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{assert_close, slipsim};
use slipsim::fe::reduce::ReduceOptions;
use slipsim::frf::hybrid::{HybridFrf, coupled_channels, transfer};
use slipsim::frf::notch::notches_of;
use slipsim::frf::{NotchParams, c64};
use slipsim::model::hybrid::{Hybrid, load_hybrid_str};
use slipsim::model::{DriveKind, Model};

const KIMBALL_FE: &str = include_str!("../examples/kimball-fe.toml");

fn kimball() -> Hybrid {
    load_hybrid_str(KIMBALL_FE, "kimball-fe.toml").unwrap()
}

/// The example on a coarse mesh (8 in: 6 × 6 elements, 294 table DOF), small enough for the
/// dense full twin.
fn coarse() -> Hybrid {
    let text = KIMBALL_FE.replace("mesh = \"3 in\"", "mesh = \"8 in\"");
    load_hybrid_str(&text, "kimball-fe-coarse.toml").unwrap()
}

#[test]
fn the_fe_table_replaces_the_lumped_table_and_no_mass_is_counted_twice() {
    let h = kimball();
    let lumped_default = Model::los_alamos();
    let table_nodes = ["1", "2", "3", "4", "5", "6", "7", "8", "9"];
    for n in table_nodes {
        assert!(h.lumped.node_index(n).is_none(), "lumped node {n} kept");
    }
    // Kept: A–H, K, L with the masses of Table 5.2.
    let kept: f64 = h.lumped.nodes.iter().map(|n| n.mass).sum();
    let default_kept: f64 = lumped_default
        .nodes
        .iter()
        .filter(|n| !table_nodes.contains(&n.name.as_str()))
        .map(|n| n.mass)
        .sum();
    assert_close("kept lumped mass", kept, default_kept, 0.0, 1e-12);
    assert_close("kept lumped mass (Table 5.2)", kept, 66.0, 0.0, 1e-12);
    // The table: its mass from the geometry, once.
    let table = h.table_mass();
    let geometry = h.table.geometry.mass_from_geometry();
    assert_close("FE table mass vs geometry", table, geometry, 0.0, 1e-9);
    // No connection of the lumped part touches a table node (there are none), and the
    // driver-bar-to-table springs are only the links: their totals are the lumped springs'.
    let k_e = 1.5878e9 + 4.3688e9;
    for l in &h.links {
        assert_close(&format!("link {} k", l.name), l.k, k_e, 0.0, 1e-12);
    }
    // The reduced hybrid: x mass = lumped + table, and the reduced coordinates carry the
    // table's x translation exactly (the rigid x mode is kept).
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let hs = h.system(DriveKind::Acceleration, red);
    assert_close("hybrid x mass", hs.x_mass, kept + table, 0.0, 1e-9);
    let sum_lumped: f64 = hs.sys.masses[..hs.sys.n_nodes].iter().sum();
    assert_close("lumped DOF masses", sum_lumped, kept, 0.0, 1e-12);
    // Against the lumped default: 246.6 kg there, the FE table is 1.0 kg heavier (181.6 vs
    // 180.6 kg of Table 5.2).
    let default_total: f64 = lumped_default.nodes.iter().map(|n| n.mass).sum();
    assert!(
        (hs.x_mass - default_total - (table - 180.6)).abs() < 1e-6,
        "hybrid {} kg, default {default_total} kg, FE table {table} kg",
        hs.x_mass
    );
}

#[test]
fn the_reduced_basis_is_mass_orthonormal_and_diagonalizes_k() {
    let h = coarse();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let n = h.asm.k.n;
    let r = red.len();
    assert!(red.kept_modes >= 1 && red.residual_vectors >= 1 && r < n / 2);
    let mut mt = vec![0.0; n];
    let mut kt = vec![0.0; n];
    let kmax = red.lambda.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for j in 0..r {
        h.asm.m.mul_vec(red.basis.col_as_slice(j), &mut mt);
        h.asm.k.mul_vec(red.basis.col_as_slice(j), &mut kt);
        for i in 0..r {
            let bi = red.basis.col_as_slice(i);
            let m: f64 = bi.iter().zip(&mt).map(|(a, b)| a * b).sum();
            let k: f64 = bi.iter().zip(&kt).map(|(a, b)| a * b).sum();
            let (me, ke) = if i == j {
                (1.0, red.lambda[j])
            } else {
                (0.0, 0.0)
            };
            assert!((m - me).abs() < 1e-9, "TᵀMT[{i}][{j}] = {m}");
            assert!(
                (k - ke).abs() < 1e-9 * kmax,
                "TᵀKT[{i}][{j}] = {k}, λ = {ke}"
            );
        }
    }
}

/// Lines of the comparison band, Hz: 10 to 2000 Hz (the control band of Table 4.4) every 5 Hz.
fn lines() -> Vec<f64> {
    (0..=398).map(|k| 10.0 + 5.0 * k as f64).collect()
}

/// Reduced vs full (every table DOF, dense, full consistent M) on the coarse mesh:
/// |H| within 0.1 dB wherever |H| is above 20 dB below its median over the band, and every
/// notch of the full model found by the reduced one within 0.2 % (issue #21, item 6).
#[test]
fn reduced_frf_matches_the_full_solve_below_the_band_top() {
    let h = coarse();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let kept = red.kept_modes;
    let hs = h.system(DriveKind::Acceleration, red);
    let plan = HybridFrf::new(&hs);
    let full = h.full(DriveKind::Acceleration);
    let names: Vec<String> = plan.channels.iter().map(|(n, _)| n.clone()).collect();
    let control = plan.channel_index("8").unwrap();
    let lines = lines();
    let tr = transfer(&names, control, &lines, |f| plan.channel_accels(f)).unwrap();
    let tf = transfer(&names, control, &lines, |f| coupled_channels(&full, f)).unwrap();
    let mut worst = (0.0f64, String::new());
    for ((name, hr), (_, hf)) in tr.channels.iter().zip(&tf.channels) {
        let db: Vec<f64> = hf.iter().map(|v| 20.0 * v.norm().log10()).collect();
        // A channel the symmetric drive does not excite (5:y on the centre line) is round-off
        // everywhere (below -200 dB): nothing to compare.
        if db.iter().all(|&d| d < -200.0) {
            continue;
        }
        let mut sorted = db.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        for (k, (a, b)) in hr.iter().zip(hf).enumerate() {
            if db[k] < median - 20.0 {
                continue;
            }
            let e = (20.0 * (a.norm() / b.norm()).log10()).abs();
            assert!(
                e <= 0.1,
                "channel {name} at {} Hz: reduced {:.4} dB, full {:.4} dB",
                lines[k],
                20.0 * a.norm().log10(),
                db[k]
            );
            if e > worst.0 {
                worst = (e, format!("{name} at {} Hz", lines[k]));
            }
        }
    }
    let p = NotchParams::default();
    let mut count = 0;
    let mut worst_notch = 0.0f64;
    for (ch, ((name, hr), (_, hf))) in tr.channels.iter().zip(&tf.channels).enumerate() {
        if ch == control || hf.iter().all(|v| v.norm() < 1e-10) {
            continue;
        }
        let mag = |h: &[c64]| h.iter().map(|v| v.norm()).collect::<Vec<f64>>();
        let ratio = |a: Vec<c64>| (a[ch] / a[control]).norm();
        let a = notches_of(&lines, &mag(hr), |f| plan.channel_accels(f).map(ratio), &p).unwrap();
        let b = notches_of(
            &lines,
            &mag(hf),
            |f| coupled_channels(&full, f).map(ratio),
            &p,
        )
        .unwrap();
        for nb in &b {
            let hit = a
                .iter()
                .map(|na| (na.frequency_hz / nb.frequency_hz - 1.0).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                hit <= 2e-3,
                "channel {name}: full notch at {:.2} Hz, nearest reduced off by {:.3} %",
                nb.frequency_hz,
                100.0 * hit
            );
            worst_notch = worst_notch.max(hit);
            count += 1;
        }
    }
    assert!(count >= 5, "only {count} notches compared");
    eprintln!(
        "coarse mesh: {} table DOF, {} reduced ({kept} modes to 6 kHz + residuals); worst |H| error {:.2e} dB ({}); {count} notches, worst {:.2e} %",
        h.asm.k.n,
        hs.reduced.len(),
        worst.0,
        worst.1,
        100.0 * worst_notch
    );
}

/// At 1 Hz the assembly moves as a rigid body in x: every x channel follows the drive, the y
/// and z channels stay still (to the film's and bearings' quasi-static share).
#[test]
fn at_low_frequency_the_hybrid_moves_as_a_rigid_body_in_x() {
    let h = kimball();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let hs = h.system(DriveKind::Acceleration, red);
    let plan = HybridFrf::new(&hs);
    let a = plan.channel_accels(1.0).unwrap();
    for ((name, _), v) in plan.channels.iter().zip(&a) {
        if name.contains(":y") || name.contains(":z") {
            assert!(v.norm() < 1e-3, "{name}: {v}");
        } else {
            assert!(
                (v.re - 1.0).abs() < 1e-3 && v.im.abs() < 1e-2,
                "{name}: {v}"
            );
        }
    }
}

#[test]
fn bad_hybrid_input_is_named() {
    let cases = [
        (
            KIMBALL_FE.replace("node = \"E\"\nx = \"0 in\"", "node = \"Q\"\nx = \"0 in\""),
            "unknown node `Q`",
        ),
        (
            KIMBALL_FE.replace("node = \"7:z\"", "node = \"7:q\""),
            "unknown axis `q`",
        ),
        (
            KIMBALL_FE.replace("node = \"9:z\"", "node = \"12:z\""),
            "neither a lumped node nor a table point",
        ),
        (
            KIMBALL_FE.replace("y = [\"24 in\", \"48 in\"]", "y = [\"24 in\", \"60 in\"]"),
            "within the table",
        ),
        (
            KIMBALL_FE.replace(
                "k = \"5.9566e9 N/m\"\nc = \"6726 kg/s\"\n\n",
                "k = \"-1 N/m\"\nc = \"6726 kg/s\"\n\n",
            ),
            "must be positive",
        ),
    ];
    for (text, want) in &cases {
        assert_ne!(text, KIMBALL_FE, "case {want}: replacement did not apply");
        let e = load_hybrid_str(text, "bad.toml").unwrap_err();
        let msg = format!("{e:?}");
        assert!(msg.contains(want), "case {want}: got {msg}");
    }
    // The lumped reader refuses a hybrid file by name.
    let e = slipsim::model::load_str(KIMBALL_FE, "kimball-fe.toml").unwrap_err();
    assert!(format!("{e:?}").contains("hybrid"), "{e:?}");
}

#[test]
fn cli_frf_and_modes_run_on_the_hybrid_example() {
    let out = slipsim(&["frf", "examples/kimball-fe.toml", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["control"], "8");
    assert!(v["first_notch"]["E"]["frequency_hz"].as_f64().is_some());
    let out = slipsim(&["modes", "examples/kimball-fe.toml", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["modes"].as_array().unwrap().len() >= 10);
    // `model` takes it since #21 item 6 (tests/fe_study.rs checks what it prints).
    let out = slipsim(&["model", "examples/kimball-fe.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Least-squares phasor (cos − i sin convention of e^{+iωt}) of `y` at `f` over samples
/// `from..` at `fs`.
fn phasor(y: &[f64], f: f64, fs: f64, from: usize) -> c64 {
    // y ≈ a cos ωt + b sin ωt = Re[(a − i b) e^{iωt}].
    let w = 2.0 * std::f64::consts::PI * f;
    let (mut cc, mut ss, mut cs, mut yc, mut ys) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, &v) in y.iter().enumerate().skip(from) {
        let t = k as f64 / fs;
        let (c, s) = ((w * t).cos(), (w * t).sin());
        cc += c * c;
        ss += s * s;
        cs += c * s;
        yc += v * c;
        ys += v * s;
    }
    let det = cc * ss - cs * cs;
    let a = (yc * ss - ys * cs) / det;
    let b = (ys * cc - yc * cs) / det;
    c64::new(a, -b)
}

/// The exact integrator runs the reduced hybrid unchanged on the physical drive path (volts
/// into the amplifier; β = 0, so the equations need no rigid-body vector of ones, which modal
/// coordinates do not have): under a sine of drive its steady-state channel ratios
/// H_p = Ẍ_p / Ẍ_8 are the frequency response's within 0.2 % and 0.2°. The sample rate is
/// 65,536 Hz: at 16,384 Hz the plant's linearly interpolated drive (its convention) puts the
/// ratio A/8 1.2 % off the continuous response on the lumped default too (measured; 4e-7 at
/// 65,536 Hz); the fit runs over the second of two seconds, after the transient.
#[test]
fn the_exact_integrator_runs_the_reduced_hybrid() {
    use slipsim::sim::{SimOptions, SimOutput, system_plant};
    let h = kimball();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let hs = h.system(DriveKind::Voltage, red.clone());
    let plan = HybridFrf::new(&hs);
    let sys = hs.with_channel_observables();
    let opts = SimOptions {
        fs: 65536.0,
        drive: DriveKind::Voltage,
        ..SimOptions::default()
    };
    let f = 600.0;
    let n = (2.0 * opts.fs) as usize;
    let drive: Vec<f64> = (0..n)
        .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 / opts.fs).sin())
        .collect();
    let mut plant = system_plant(&sys, &opts).unwrap();
    let mut out = SimOutput::for_system(&opts, &sys);
    plant.advance(&drive, &mut out).unwrap();
    let first = sys.observables.len() - hs.channels.len();
    let a = plan.channel_accels(f).unwrap();
    let c8 = plan.channel_index("8").unwrap();
    let from = n - (1.0 * opts.fs) as usize;
    let y8 = phasor(&out.extra[first + c8], f, opts.fs, from);
    let mut compared = 0;
    for (j, (name, _)) in hs.channels.iter().enumerate() {
        let want = a[j] / a[c8];
        if want.norm() < 1e-6 {
            continue;
        }
        let got = phasor(&out.extra[first + j], f, opts.fs, from) / y8;
        let dphase = (got / want).arg().to_degrees();
        assert!(
            (got.norm() / want.norm() - 1.0).abs() < 2e-3 && dphase.abs() < 0.2,
            "channel {name} at {f} Hz: simulated {got}, frequency response {want}"
        );
        compared += 1;
    }
    assert!(compared >= 15, "{compared} channels compared");
}

/// The example's reduced system under the prescribed armature acceleration, and that system
/// with its channels appended as observables (what a time simulation outputs).
fn ideal_system() -> (
    slipsim::model::hybrid::HybridSystem,
    slipsim::model::LinearSystem,
) {
    let h = kimball();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let hs = h.system(DriveKind::Acceleration, red);
    let sys = hs.with_channel_observables();
    (hs, sys)
}

/// The ideal shaker on the hybrid (#31 item 3): under a prescribed armature acceleration the
/// exact integrator runs the reduced hybrid in coordinates relative to the rigid x translation
/// ι (1 on the lumped DOFs, the table's rigid translation in its reduced coordinates; K·ι = 0),
/// with the oil film's drag on the absolute velocity, −(C ι) v_b, carried by the base velocity
/// as an extra state. Under a sine its steady-state absolute channel accelerations per unit
/// armature acceleration are the frequency response's (absolute coordinates with the driven
/// nodes at −1/ω², an independent solve) times the hold's sinc² (but for the driven nodes A
/// and B, which read the drive's samples), within 1e-4 and 0.01°, at
/// 300, 600 and 1,500 Hz (the fit over the second of two seconds, 65,536 Hz). Measured:
/// 1.4e-5 and 0.0019° at most over 57 channel-lines; without the film's v_b term channel 1 is
/// 2.1e-3 and 0.12° off at 300 Hz, which the test refuses.
#[test]
fn the_exact_integrator_runs_the_reduced_hybrid_on_the_ideal_shaker() {
    use slipsim::sim::{SimOptions, SimOutput, foh_gain, system_plant};
    let (hs, sys) = ideal_system();
    let plan = HybridFrf::new(&hs);
    let opts = SimOptions {
        fs: 65536.0,
        drive: DriveKind::Acceleration,
        ..SimOptions::default()
    };
    let mut compared = 0;
    let (mut worst_rel, mut worst_deg) = (0.0f64, 0.0f64);
    for f in [300.0, 600.0, 1500.0] {
        let n = (2.0 * opts.fs) as usize;
        let drive: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 / opts.fs).sin())
            .collect();
        let mut plant = system_plant(&sys, &opts).unwrap();
        let mut out = SimOutput::for_system(&opts, &sys);
        plant.advance(&drive, &mut out).unwrap();
        let first = sys.observables.len() - hs.channels.len();
        let a = plan.channel_accels(f).unwrap();
        let from = n - (1.0 * opts.fs) as usize;
        let u = phasor(&drive, f, opts.fs, from);
        for (j, (name, ob)) in hs.channels.iter().enumerate() {
            // A driven node reads the drive's samples; the rest respond to the held drive,
            // whose fundamental is the samples' times sinc².
            let driven = ob.accel.iter().all(|(d, _)| sys.driven.contains(d));
            let hold = if driven { 1.0 } else { foh_gain(f, opts.fs) };
            let want = a[j] * hold;
            if want.norm() < 1e-6 {
                continue;
            }
            let got = phasor(&out.extra[first + j], f, opts.fs, from) / u;
            let rel = got.norm() / want.norm() - 1.0;
            let dphase = (got / want).arg().to_degrees();
            worst_rel = worst_rel.max(rel.abs());
            worst_deg = worst_deg.max(dphase.abs());
            assert!(
                rel.abs() < 1e-4 && dphase.abs() < 0.01,
                "channel {name} at {f} Hz: simulated {got}, frequency response {want}"
            );
            compared += 1;
        }
    }
    eprintln!("worst |Δ| {worst_rel:.2e}, {worst_deg:.2e}° over {compared} channel-lines");
    assert!(compared >= 45, "{compared} channel-lines compared");
}

/// The base velocity, the exact integral of the held drive, does not drift: over 300 s of a
/// drive whose mean velocity is not zero (a sum of sines started at rest), the relative
/// displacement of the lumped node C (its absolute displacement less the armature's, ι = 1
/// there) has the same peak over the last 30 s as over 30 s after the start, within 1e-6, and
/// so has channel 8's acceleration: the frame's extra state neither grows nor leaks. At the
/// lumped default's 8,192 Hz (2.5 million samples).
#[test]
fn the_hybrids_ideal_shaker_does_not_drift_over_300_seconds() {
    use slipsim::sim::{SimOptions, SimOutput, system_plant};
    let (hs, sys) = ideal_system();
    let (ia, ic) = (
        sys.names.iter().position(|n| n == "A").unwrap(),
        sys.names.iter().position(|n| n == "C").unwrap(),
    );
    let opts = SimOptions {
        fs: 8192.0,
        drive: DriveKind::Acceleration,
        outputs: vec![ia, ic],
        want_displacement: true,
        ..SimOptions::default()
    };
    let n = (300.0 * opts.fs) as usize;
    let drive: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / opts.fs;
            [(97.0, 1.0), (251.3, 0.7), (613.7, 0.5), (1409.1, 0.3)]
                .iter()
                .map(|(f, a)| a * (2.0 * std::f64::consts::PI * f * t).sin())
                .sum::<f64>()
        })
        .collect();
    let mut plant = system_plant(&sys, &opts).unwrap();
    let mut out = SimOutput::for_system(&opts, &sys);
    plant.advance(&drive, &mut out).unwrap();
    let first = sys.observables.len() - hs.channels.len();
    let c8 = hs.channels.iter().position(|(n, _)| n == "8").unwrap();
    let rel: Vec<f64> = out.displacement[1]
        .iter()
        .zip(&out.displacement[0])
        .map(|(c, a)| c - a)
        .collect();
    let w = (30.0 * opts.fs) as usize;
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (what, x) in [
        ("C − A", &rel[..]),
        ("channel 8", &out.extra[first + c8][..]),
    ] {
        let (early, late) = (peak(&x[w..2 * w]), peak(&x[n - w..]));
        eprintln!("{what}: peak {early:.6e} early, {late:.6e} late");
        assert!(
            (late / early - 1.0).abs() < 1e-6,
            "{what}: peak {early:e} over 30–60 s, {late:e} over the last 30 s"
        );
    }
    // The base itself moves on: its mean velocity is Σ a/ω, so its displacement grows.
    let xa = &out.displacement[0];
    assert!(xa[n - 1].abs() > 100.0 * peak(&rel), "the armature travels");
}
