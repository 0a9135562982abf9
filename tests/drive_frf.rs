//! Drive-referenced FRFs from the virtual test (issue #25, item 4): `run` (open loop or closed)
//! and `simulate` measure every channel's acceleration per unit drive (per volt on the physical
//! drive path) and write them as `drive_frf.csv`/`.uff`, which `slipsim modalfit` reads as they
//! are.
//!
//! The measured H1 is checked against the closed form of the same system as driven
//! ([`SystemFrf`], the direct frequency-domain solve of [`Model::system`]).

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{slipsim, temp_dir};
use slipsim::control::{RunOptions, RunResult, Status, TestSpec, run_test};
use slipsim::frf::{SystemFrf, c64};
use slipsim::io::modalfrf::{self, ReadOptions, ReferenceKind};
use slipsim::model::{DriveKind, Model};

/// Closed-form H of every channel per unit drive of `kind` at `f`.
fn closed_form(model: &Model, kind: DriveKind, freqs: &[f64]) -> Vec<Vec<c64>> {
    let frf = SystemFrf::new(model.system(kind));
    let mut out = vec![Vec::new(); model.channels.len()];
    for &f in freqs {
        let x = frf.response(f).unwrap();
        for (o, ch) in model.channels.iter().enumerate() {
            out[o].push(frf.accel(&x, ch.node, f));
        }
    }
    out
}

/// dB and degree differences of measured H (`mag`, `phase_deg`) from `want`, over the lines
/// where |want| is above 20 dB below its median (where an FRF is read; deep notches are
/// dominated by the estimator's variance): (largest |ΔdB|, largest |Δphase|°, its line).
fn worst(mag: &[f64], phase_deg: &[f64], want: &[c64]) -> (f64, f64, usize) {
    let mut sorted: Vec<f64> = want.iter().map(|h| h.norm()).collect();
    sorted.sort_by(f64::total_cmp);
    let floor = sorted[sorted.len() / 2] * 0.1;
    let (mut db, mut deg, mut at) = (0.0f64, 0.0f64, 0);
    for (k, w) in want.iter().enumerate() {
        if w.norm() < floor {
            continue;
        }
        let d = 20.0 * (mag[k] / w.norm()).log10();
        let mut p = phase_deg[k] - w.arg().to_degrees();
        p = (p + 180.0).rem_euclid(360.0) - 180.0;
        if d.abs() > db.abs() {
            db = d;
            at = k;
        }
        deg = deg.max(p.abs());
    }
    (db, deg, at)
}

fn run_open_loop(kind: DriveKind) -> (Model, slipsim::control::RunResult) {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.duration_s = 20.0;
    if kind == DriveKind::Acceleration {
        spec.limits = spec.limits.with_acceleration_proxy(&model);
    }
    let opts = RunOptions {
        open_loop: true,
        drive: Some(kind),
        ..RunOptions::default()
    };
    let res = run_test(&model, &spec, &opts, |_| {}).unwrap();
    assert_eq!(res.status, Status::Complete, "{}", res.reason);
    (model, res)
}

/// The largest |ΔdB| and |Δphase| of every channel of `res.drive_frf` against the closed
/// form, and the smallest coherence over the lines compared.
fn check_run(case: &str, model: &Model, res: &RunResult, kind: DriveKind, tol: (f64, f64)) {
    let (db_tol, deg_tol) = tol;
    let want = closed_form(model, kind, &res.frf_frequency_hz);
    assert_eq!(res.drive_frf.len(), model.channels.len(), "{case}");
    for ((name, h), w) in res.drive_frf.iter().zip(&want) {
        let (db, deg, at) = worst(&h.magnitude, &h.phase_deg, w);
        eprintln!(
            "{case} {name}: worst {db:+.3} dB at {} Hz, phase {deg:.2}°",
            res.frf_frequency_hz[at]
        );
        assert!(
            db.abs() <= db_tol && deg <= deg_tol,
            "{case} channel {name}: {db:+.3} dB at {} Hz, phase off by {deg:.2}° (allowed \
             {db_tol} dB, {deg_tol}°)",
            res.frf_frequency_hz[at]
        );
    }
}

/// The open-loop run's H1 per drive volt against the closed form: within 0.25 dB and 2° on
/// every line where |H| is within 20 dB of its median (measured: 0.16 dB at the 10 Hz band
/// edge, 1.1° near 1.8 kHz on G and H; the Hann window's leakage at the control lines' 5 Hz ×
/// 4 zoom and the plant's residual aliasing at 20 kHz set the size).
#[test]
fn open_loop_run_measures_the_frf_per_volt() {
    let (model, res) = run_open_loop(DriveKind::Voltage);
    check_run("per volt", &model, &res, DriveKind::Voltage, (0.25, 2.0));
}

/// The same on the ideal shaker (per unit armature acceleration); the driven nodes read 1.
/// Within 0.6 dB and 5°: the fixed-base mode at 422 Hz has ζ 0.54 %, a half-power width of
/// 4.6 Hz, under four of the measurement's 1.25 Hz zoom lines, and the Hann window's leakage
/// biases H1 next to it and on the flanks of the notches near it (measured: 4.2° and 0.16 dB
/// on channel 1 at 430 Hz, 0.26 dB and 3.9° on C at 450 Hz, 0.58 dB and 2.2° on G at 425 Hz;
/// elsewhere as per volt).
#[test]
fn open_loop_run_measures_the_frf_per_drive_acceleration() {
    let (model, res) = run_open_loop(DriveKind::Acceleration);
    check_run(
        "per drive acceleration",
        &model,
        &res,
        DriveKind::Acceleration,
        (0.6, 5.0),
    );
    let a = &res.drive_frf.iter().find(|(n, _)| n == "A").unwrap().1;
    for (k, m) in a.magnitude.iter().enumerate() {
        assert!(
            (m - 1.0).abs() < 0.003 && a.phase_deg[k].abs() < 0.2,
            "A per drive at {} Hz: {m}, {}°",
            res.frf_frequency_hz[k],
            a.phase_deg[k]
        );
    }
}

/// A complex mode of the voltage-driven system, computed here from the state matrix of the
/// free DOFs (independent of the library's modal code): frequency, damping ratio and the
/// largest peak |R|/|Re λ| of its acceleration residues over the channels.
struct Pole {
    frequency_hz: f64,
    damping_ratio: f64,
    peak: f64,
}

fn voltage_poles(model: &Model) -> Vec<Pole> {
    use faer::linalg::solvers::Solve;
    let sys = model.system(DriveKind::Voltage);
    let free = sys.free();
    let n = free.len();
    let a = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -sys.k[free[i - n]][free[j]] / sys.masses[free[i - n]],
        (false, false) => -sys.c[free[i - n]][free[j - n]] / sys.masses[free[i - n]],
    });
    let b = faer::Mat::<c64>::from_fn(2 * n, 1, |i, _| {
        if i < n {
            c64::new(0.0, 0.0)
        } else {
            c64::new(sys.force_in[free[i - n]] / sys.masses[free[i - n]], 0.0)
        }
    });
    let evd = a.eigen().unwrap();
    let u = evd.U().to_owned();
    let y = u.partial_piv_lu().solve(&b);
    let rows: Vec<usize> = model
        .channels
        .iter()
        .map(|c| free.iter().position(|&d| d == c.node).unwrap())
        .collect();
    let mut out = Vec::new();
    for r in 0..2 * n {
        let l = evd.S().column_vector()[r];
        if l.im <= 1e-6 * l.norm() {
            continue;
        }
        let peak = rows
            .iter()
            .map(|&i| (l * l * u[(i, r)] * y[(r, 0)]).norm())
            .fold(0.0, f64::max)
            / l.re.abs();
        out.push(Pole {
            frequency_hz: l.norm() / (2.0 * std::f64::consts::PI),
            damping_ratio: -l.re / l.norm(),
            peak,
        });
    }
    out
}

/// `slipsim modalfit FILE --json` finds every drive-path mode of the default in 20–1950 Hz
/// that the drive excites (peak above 1e-3 of the largest) within `freq_tol` (relative) in
/// frequency and `zeta_tol` (relative) in damping.
fn modalfit_finds_the_excited_modes(path: &std::path::Path, freq_tol: f64, zeta_tol: f64) {
    let case = path.display();
    let o = slipsim(&["modalfit", path.to_str().unwrap(), "--json"]);
    assert!(
        o.status.success(),
        "{case}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let modes: Vec<(f64, f64)> = v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["frequency_hz"].as_f64().unwrap(),
                m["damping_ratio"].as_f64().unwrap(),
            )
        })
        .collect();
    let poles = voltage_poles(&Model::los_alamos());
    let top = poles.iter().map(|p| p.peak).fold(0.0, f64::max);
    let excited: Vec<&Pole> = poles
        .iter()
        .filter(|p| p.frequency_hz > 20.0 && p.frequency_hz < 1950.0 && p.peak > 1e-3 * top)
        .collect();
    assert!(
        excited.len() >= 4,
        "{case}: {} excited modes",
        excited.len()
    );
    for p in excited {
        let (f, z) = *modes
            .iter()
            .min_by(|a, b| {
                (a.0 - p.frequency_hz)
                    .abs()
                    .total_cmp(&(b.0 - p.frequency_hz).abs())
            })
            .unwrap();
        let df = (f - p.frequency_hz) / p.frequency_hz;
        let dz = (z - p.damping_ratio) / p.damping_ratio;
        eprintln!(
            "{case}: {:.3} Hz ζ {:.5}: identified {f:.3} Hz ζ {z:.5} ({:+.4} %, {:+.2} %)",
            p.frequency_hz,
            p.damping_ratio,
            100.0 * df,
            100.0 * dz
        );
        assert!(
            df.abs() <= freq_tol && dz.abs() <= zeta_tol,
            "{case}: mode {:.3} Hz ζ {:.5} identified at {f:.3} Hz ζ {z:.5}",
            p.frequency_hz,
            p.damping_ratio
        );
    }
}

/// `run --open-loop --out` writes `drive_frf.csv` and `.uff`; `modalfit` reads both as they
/// are and finds the excited drive-path modes within 0.2 % in frequency and 10 % in damping
/// (the limits; measured: 0.008 % and 0.27 %).
#[test]
fn modalfit_reads_the_open_loop_run() {
    let dir = temp_dir("drive_frf_open_loop");
    let out = dir.join("run");
    let o = slipsim(&[
        "run",
        "--open-loop",
        "--duration",
        "20s",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in ["drive_frf.csv", "drive_frf.uff"] {
        let path = out.join(file);
        let back = modalfrf::read(&path, &ReadOptions::default()).unwrap();
        assert!(
            back.quantities
                .iter()
                .all(|q| q.reference == ReferenceKind::Voltage),
            "{file}"
        );
        assert_eq!(back.data.channels.len(), 17, "{file}");
        modalfit_finds_the_excited_modes(&path, 0.002, 0.10);
    }
}

/// `simulate --out` writes the same files, measured with anti-alias filtering on a 4× run of
/// the same drive: at the default 8,192 Hz and at 32,768 Hz within 0.25 dB and 2° of the closed
/// form (from the samples themselves, unfiltered, C/D read −10.6 dB at 1,978 Hz at 8,192 Hz).
#[test]
fn simulate_writes_drive_referenced_frfs() {
    let dir = temp_dir("drive_frf_simulate");
    let model = Model::los_alamos();
    for fs in ["8192", "32768"] {
        let out = dir.join(format!("sim{fs}"));
        let o = slipsim(&["simulate", "--fs", fs, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let back = modalfrf::read(&out.join("drive_frf.csv"), &ReadOptions::default()).unwrap();
        let f = &back.data.frequency_hz;
        assert!(
            f[0] >= 10.0 && *f.last().unwrap() <= 2000.0,
            "{fs}: lines {} to {} Hz",
            f[0],
            f.last().unwrap()
        );
        let want = closed_form(&model, DriveKind::Voltage, f);
        let mut worst_db = 0.0f64;
        for c in &back.data.channels {
            let o = model.channel_index(&c.response).unwrap();
            let mag: Vec<f64> = c.h.iter().map(|h| h.norm()).collect();
            let ph: Vec<f64> = c.h.iter().map(|h| h.arg().to_degrees()).collect();
            let (db, deg, at) = worst(&mag, &ph, &want[o]);
            eprintln!(
                "fs {fs} {}: {db:+.3} dB at {} Hz, {deg:.2}°",
                c.response, f[at]
            );
            worst_db = worst_db.max(db.abs());
            assert!(
                db.abs() <= 0.25 && deg <= 2.0,
                "fs {fs} {}: {db:+.3} dB, {deg:.2}° at {} Hz",
                c.response,
                f[at]
            );
        }
        eprintln!("fs {fs}: worst {worst_db:.3} dB");
    }
}

/// `frf --input voltage --uff` writes the closed-form FRFs per volt as records `modalfit`
/// reads; their LSCF poles are the voltage-driven assembly's (noise-free data: within 0.02 % in
/// frequency and 1 % in damping).
#[test]
fn frf_per_volt_uff_feeds_modalfit() {
    let dir = temp_dir("drive_frf_frf_uff");
    let path = dir.join("per_volt.uff");
    let o = slipsim(&[
        "frf",
        "--input",
        "voltage",
        "--band",
        "10:2000",
        "--df",
        "1.25",
        "--uff",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    modalfit_finds_the_excited_modes(&path, 2e-4, 0.01);
}
