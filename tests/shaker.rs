//! The physical drive path (issue #20): the electrodynamic shaker and its amplifier, the drive in
//! volts, and the rig's real limits.
//!
//! Runs on the thesis's prescribed armature acceleration (`--shaker ideal`, today's acceleration
//! limit set explicitly), with the absolute Grms levels and pre-test gain
//! ([`PretestGain::Legacy`]) of the commit before the drive path existed (0f9589d), are compared
//! twice: `ideal_shaker_is_bit_identical` with today's records, to the bit, through one SHA-256
//! per field in `tests/data/run_ideal_digests.json` (written by `make_ideal_golden` with
//! `--ignored` and `SLIPSIM_WRITE_GOLDEN=1`; the same on every CPU, see `tests/same_bits.rs`);
//! `ideal_shaker_matches_the_0f9589d_record` with that commit's records,
//! `tests/data/run_ideal_0f9589d.json`, at a tolerance: 0f9589d summed in an order that
//! depended on the SIMD width of the machine that wrote it.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::assert_close;
use slipsim::control::{GrmsLimit, PretestGain, RunOptions, RunResult, Status, TestSpec, run_test};
use slipsim::frf::{SystemFrf, c64};
use slipsim::model::shaker::{AmplifierMode, Shaker, ShakerInput};
use slipsim::model::system::{OBS_DISPLACEMENT, OBS_VELOCITY};
use slipsim::model::{DriveKind, Model};
use slipsim::sim::{IntegratorKind, JointKind, SimOptions, drive, plant, simulate};

/// Seed of the white drives.
const SEED: u64 = 20;

/// The default model with its shaker rebuilt from `inp` (Table 4.1 for what `inp` leaves out).
fn with_shaker(inp: ShakerInput) -> Model {
    let mut m = Model::los_alamos();
    m.shaker = Shaker::resolve(&inp);
    m
}

/// Least-squares amplitude of e^{iωt} in `x` sampled at `fs` from sample `from` on.
fn phasor(x: &[f64], fs: f64, f: f64, from: usize) -> c64 {
    // x ≈ a cos ωt + b sin ωt = Re((a − ib) e^{iωt}); over whole periods the normal equations
    // decouple.
    let w = 2.0 * std::f64::consts::PI * f;
    let (mut a, mut b, mut cc, mut ss) = (0.0, 0.0, 0.0, 0.0);
    for (k, &v) in x.iter().enumerate().skip(from) {
        let t = k as f64 / fs;
        let (sn, cs) = (w * t).sin_cos();
        a += v * cs;
        b += v * sn;
        cc += cs * cs;
        ss += sn * sn;
    }
    c64::new(a / cc, -b / ss)
}

/// The golden cases: (name, control channel, full-level test time, s).
const GOLDEN_CASES: [(&str, &str, f64); 2] = [("control8", "8", 6.0), ("control2", "2", 6.0)];

/// Path of 0f9589d's records.
const GOLDEN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/run_ideal_0f9589d.json"
);

/// Path of the digests of today's records.
const DIGESTS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/run_ideal_digests.json"
);

/// Tolerance against 0f9589d's records, relative to the largest magnitude of each number's own
/// array (or to the number itself outside arrays): rounding differences of 1e-16 in the plant
/// grow through the closed loop (the drive is re-equalized every loop from measured spectra)
/// to a measured 3.9e-10 (`control2.loops[27].stroke_pp_in`); a change of physics (a
/// coefficient, a loop, an event) moves the records by 1e-6 or more.
const TOL_0F9589D: f64 = 1e-9;

/// At 0f9589d this was Table 4.4 with the run's defaults; today the same test is the ideal
/// shaker with the acceleration limit set explicitly.
fn golden_run(control: &str, duration_s: f64) -> serde_json::Value {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.limits = spec.limits.with_acceleration_proxy(&model);
    spec.control = vec![control.to_string()];
    spec.duration_s = duration_s;
    // That commit's Grms levels (Table 4.4's absolute 3.0 and 4.0 g) and its pre-test gain of 1
    // on the ideal shaker (issue #22 item 7 made both relative to the reference).
    spec.grms_alarm = GrmsLimit::Absolute(3.0 * slipsim::units::G);
    spec.grms_abort = GrmsLimit::Absolute(4.0 * slipsim::units::G);
    let opts = RunOptions {
        drive: Some(DriveKind::Acceleration),
        pretest_gain: PretestGain::Legacy,
        ..RunOptions::default()
    };
    let res = run_test(&model, &spec, &opts, |_| {}).unwrap();
    let mut v = serde_json::to_value(&res).unwrap();
    v.as_object_mut().unwrap().remove("wall_s");
    v
}

/// The digests of today's records of every golden case.
fn record_digests() -> std::collections::BTreeMap<String, String> {
    GOLDEN_CASES
        .iter()
        .flat_map(|(name, control, d)| common::field_digests(name, &golden_run(control, *d)))
        .collect()
}

/// Writes `tests/data/run_ideal_digests.json` (at 0f9589d this wrote the whole records to
/// `tests/data/run_ideal_0f9589d.json`, which is kept as it was).
#[test]
#[ignore]
fn make_ideal_golden() {
    if std::env::var("SLIPSIM_WRITE_GOLDEN").is_err() {
        return;
    }
    let mut s = serde_json::to_string_pretty(&record_digests()).unwrap();
    s.push('\n');
    std::fs::write(DIGESTS, s).unwrap();
}

/// Every field of `want` (recursively) is in `got` (which may have more): numbers within
/// [`TOL_0F9589D`] of the largest magnitude in their array (`scale`; the number itself outside
/// arrays), everything else equal. `worst` keeps the largest relative difference and where.
fn close_fields(
    want: &serde_json::Value,
    got: &serde_json::Value,
    path: &str,
    scale: Option<f64>,
    worst: &mut (f64, String),
) {
    use serde_json::Value;
    match (want, got) {
        (Value::Object(w), Value::Object(g)) => {
            for (k, wv) in w {
                let gv = g
                    .get(k)
                    .unwrap_or_else(|| panic!("{path}.{k}: missing in the new record"));
                close_fields(wv, gv, &format!("{path}.{k}"), None, worst);
            }
        }
        (Value::Array(w), Value::Array(g)) => {
            assert_eq!(w.len(), g.len(), "{path}: length");
            let s = w
                .iter()
                .filter_map(Value::as_f64)
                .fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (wv, gv)) in w.iter().zip(g).enumerate() {
                close_fields(wv, gv, &format!("{path}[{i}]"), Some(s), worst);
            }
        }
        (Value::Number(w), Value::Number(g)) => {
            let (w, g) = (w.as_f64().unwrap(), g.as_f64().unwrap());
            let s = scale.unwrap_or(w.abs()).max(w.abs());
            let rel = if s > 0.0 {
                (g - w).abs() / s
            } else {
                (g - w).abs()
            };
            if rel > worst.0 {
                *worst = (rel, path.to_string());
            }
            assert!(
                rel <= TOL_0F9589D,
                "{path}: expected {w:e}, found {g:e} ({rel:.2e} of {s:e}, tolerance {TOL_0F9589D:e})"
            );
        }
        (w, g) => assert_eq!(w, g, "{path}"),
    }
}

#[test]
fn ideal_shaker_is_bit_identical() {
    let want: std::collections::BTreeMap<String, String> =
        serde_json::from_str(&std::fs::read_to_string(DIGESTS).unwrap()).unwrap();
    let got = record_digests();
    let differ = common::differing_digests(&want, &got);
    assert!(
        differ.is_empty(),
        "fields that differ from today's records: {differ:?}"
    );
    assert_eq!(want.len(), got.len(), "the digest file lists every field");
}

#[test]
fn ideal_shaker_matches_the_0f9589d_record() {
    let golden: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(GOLDEN).unwrap()).unwrap();
    let mut worst = (0.0f64, String::new());
    for (name, control, d) in GOLDEN_CASES {
        let got = golden_run(control, d);
        close_fields(&golden[name], &got, name, None, &mut worst);
    }
    eprintln!(
        "largest difference from 0f9589d: {:.3e} at {}",
        worst.0, worst.1
    );
}

/// The exact plant under a sine of drive volts reaches the steady state that the frequency
/// response of the same system gives: control and armature acceleration, coil force, the
/// armature's relative velocity and displacement. Independent paths: a time integration (complex
/// modal form, first-order hold) against a direct complex solve per line. The first-order hold
/// of a sampled cosine has the fundamental sinc²(ωh/2) (1.1e-3 low at 1,200 Hz and fs = 65,536
/// Hz), so the frequency response is scaled by it; the last 3/8 s are fitted after 5/8 s of
/// settling (the slowest pole, −27.6 1/s, has decayed by e⁻¹⁷). Tolerance 1e-5.
#[test]
fn voltage_time_response_matches_the_frequency_response() {
    let model = Model::los_alamos();
    let sys = model.system(DriveKind::Voltage);
    let frf = SystemFrf::new(sys.clone());
    let fs = 65536.0;
    let i8 = model.node_index("8").unwrap();
    let ia = model.node_index("A").unwrap();
    for f in [40.0, 300.0, 1200.0] {
        let n = fs as usize;
        let d: Vec<f64> = (0..n)
            .map(|k| 0.1 * (2.0 * std::f64::consts::PI * f * k as f64 / fs).cos())
            .collect();
        let opts = SimOptions {
            fs,
            outputs: vec![i8, ia],
            drive: DriveKind::Voltage,
            ..SimOptions::default()
        };
        let out = simulate(&model, &opts, &d).unwrap();
        let x = frf.response(f).unwrap();
        let half = std::f64::consts::PI * f / fs;
        let hold = (half.sin() / half).powi(2);
        let x: Vec<c64> = x.iter().map(|v| v * hold).collect();
        let from = 5 * n / 8;
        let cases = [
            ("control 8 accel", &out.accel[0], frf.accel(&x, i8, f)),
            ("armature A accel", &out.accel[1], frf.accel(&x, ia, f)),
            ("coil force", &out.force, frf.force(&x, f)),
            (
                "relative velocity",
                &out.extra[OBS_VELOCITY],
                frf.observable(&sys.observables[OBS_VELOCITY], &x, f),
            ),
            (
                "relative displacement",
                &out.extra[OBS_DISPLACEMENT],
                frf.observable(&sys.observables[OBS_DISPLACEMENT], &x, f),
            ),
        ];
        for (what, series, want) in cases {
            let got = phasor(series, fs, f, from) * (1.0 / 0.1);
            let err = (got - want).norm() / want.norm();
            assert!(
                err < 1e-5,
                "{what} at {f} Hz: time {got:?}, frequency {want:?}, rel err {err:.2e}"
            );
        }
    }
}

/// The three integrators (and the piecewise-exact joint) run the drive path alike: a white drive
/// of volts, every output's rms within the adaptive integrators' tolerance of the exact one's.
#[test]
fn every_integrator_runs_the_drive_path() {
    let model = Model::los_alamos();
    let fs = 8192.0;
    let d = drive::white_noise(2048, fs, 10.0, 2000.0, 0.05, SEED);
    let i8 = model.node_index("8").unwrap();
    let base = SimOptions {
        fs,
        outputs: vec![i8],
        drive: DriveKind::Voltage,
        ..SimOptions::default()
    };
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let exact = simulate(&model, &base, &d).unwrap();
    for (integrator, rtol, tol) in [
        (IntegratorKind::Dp54, 1e-9, 1e-5),
        (IntegratorKind::Rk4, 1e-9, 1e-5),
    ] {
        let o = SimOptions {
            integrator,
            rtol,
            ..base.clone()
        };
        let got = simulate(&model, &o, &d).unwrap();
        for (what, a, b) in [
            ("control 8", &got.accel[0], &exact.accel[0]),
            ("coil force", &got.force, &exact.force),
            (
                "velocity",
                &got.extra[OBS_VELOCITY],
                &exact.extra[OBS_VELOCITY],
            ),
        ] {
            assert_close(
                &format!("{integrator:?} {what} rms"),
                rms(a),
                rms(b),
                0.0,
                tol,
            );
        }
    }
    // Slide-and-bang: the piecewise-exact plant against dp54 on the same nonlinear system.
    let gap = slipsim::sim::default_gap_for(&model, DriveKind::Voltage, fs, &d).unwrap();
    assert!(gap > 0.0);
    let sb = SimOptions {
        joint: JointKind::SlideBang { gap_m: Some(gap) },
        ..base.clone()
    };
    let pw = simulate(&model, &sb, &d).unwrap();
    let dp = simulate(
        &model,
        &SimOptions {
            integrator: IntegratorKind::Dp54,
            rtol: 1e-9,
            ..sb.clone()
        },
        &d,
    )
    .unwrap();
    assert_close(
        "slide-bang control rms",
        rms(&pw.accel[0]),
        rms(&dp.accel[0]),
        0.0,
        1e-4,
    );
    assert_close(
        "slide-bang force rms",
        rms(&pw.force),
        rms(&dp.force),
        0.0,
        1e-4,
    );
    // The joint changes the response (it is not the linear plant under another name).
    let lin = rms(&exact.accel[0]);
    assert!((rms(&pw.accel[0]) - lin).abs() > 1e-3 * lin);
    // And a streaming plant gives what the whole-record call gives.
    let mut p = plant(&model, &base).unwrap();
    let mut out = slipsim::sim::SimOutput::for_options(&base);
    for block in d.chunks(300) {
        p.advance(block, &mut out).unwrap();
    }
    assert_eq!(out.force, exact.force);
}

/// The charge state (L > 0) tends to the stateless circuit (L = 0: a damper Bl²/R and a force
/// Bl·G·d/R): two assemblies of the gyrator, compared at L = 1e-12 H (electrical corner 3e10 Hz)
/// within 1e-6 relative.
#[test]
fn a_vanishing_inductance_is_the_stateless_circuit() {
    let with_l = |l: f64| {
        SystemFrf::new(
            with_shaker(ShakerInput {
                coil_inductance: Some(l),
                ..ShakerInput::default()
            })
            .system(DriveKind::Voltage),
        )
    };
    let (a, b) = (with_l(1e-12), with_l(0.0));
    assert!(
        a.sys.n() == b.sys.n() + 1,
        "the charge DOF is there only with L > 0"
    );
    let i8 = 7; // node "8" is the eighth node of the default
    for f in [10.0, 150.0, 820.0, 1900.0] {
        let (xa, xb) = (a.response(f).unwrap(), b.response(f).unwrap());
        for (what, va, vb) in [
            ("accel 8", a.accel(&xa, i8, f), b.accel(&xb, i8, f)),
            ("coil force", a.force(&xa, f), b.force(&xb, f)),
        ] {
            let err = (va - vb).norm() / vb.norm();
            assert!(err < 1e-6, "{what} at {f} Hz: {va:?} vs {vb:?}");
        }
    }
}

/// The electrical impedance a voltage amplifier sees is R + iωL + (Bl)²·Y, Y the armature's
/// mobility (relative velocity per coil force), which a current-mode amplifier measures with no
/// electrical coupling at all: two assemblies that share nothing but the structure. And the
/// motional part is passive: Re Z ≥ R.
#[test]
fn the_electrical_impedance_is_r_plus_iwl_plus_the_motional_impedance() {
    let vm = Model::los_alamos();
    let sh = vm.shaker.clone();
    // The same shaker with a current-mode amplifier of 1 A/V.
    let mut cm = vm.clone();
    cm.shaker.amplifier.mode = AmplifierMode::Current;
    cm.shaker.amplifier.gain = 1.0;
    let (v, c) = (
        SystemFrf::new(vm.system(DriveKind::Voltage)),
        SystemFrf::new(cm.system(DriveKind::Voltage)),
    );
    let (bl, r, l, g) = (
        sh.force_constant,
        sh.coil_resistance,
        sh.coil_inductance,
        sh.amplifier.gain,
    );
    for f in [5.0, 40.0, 300.0, 740.0, 2000.0] {
        let w = 2.0 * std::f64::consts::PI * f;
        let xv = v.response(f).unwrap();
        let i = v.force(&xv, f) * (1.0 / bl); // A per V of drive
        let z = c64::new(g, 0.0) / i; // u / i
        let xc = c.response(f).unwrap();
        let y = c.observable(&c.sys.observables[OBS_VELOCITY], &xc, f) / c.force(&xc, f);
        let want = c64::new(r, w * l) + y * (bl * bl);
        let err = (z - want).norm() / want.norm();
        assert!(err < 1e-9, "Z at {f} Hz: {z:?} vs {want:?}");
        assert!(z.re >= r * (1.0 - 1e-12), "Re Z {} < R {r} at {f} Hz", z.re);
    }
}

/// Wherever A and B move together, the transfer functions between table channels do not depend
/// on how the armature is driven: the free nodes' equations are the same once x_A = x_B is
/// given. Default model and a symmetric test mass (5–8, on the centre line), 1e-9 relative.
#[test]
fn table_transfer_functions_agree_between_the_drive_kinds() {
    let mut massed = Model::los_alamos();
    let (i5, i8) = (
        massed.node_index("5").unwrap(),
        massed.node_index("8").unwrap(),
    );
    massed.add_test_mass("m", 56.0 * slipsim::units::LB, [i5, i8], None, None);
    for (name, model) in [("default", Model::los_alamos()), ("56 lb at 5-8", massed)] {
        let acc = SystemFrf::new(model.system(DriveKind::Acceleration));
        let volt = SystemFrf::new(model.system(DriveKind::Voltage));
        let (ia, ib) = (
            model.node_index("A").unwrap(),
            model.node_index("B").unwrap(),
        );
        for f in [20.0, 380.0, 835.0, 1350.0, 1995.0] {
            let (xa, xv) = (acc.response(f).unwrap(), volt.response(f).unwrap());
            let ab = (xv[ia] - xv[ib]).norm() / xv[ia].norm();
            assert!(ab < 1e-10, "{name}: A and B move together ({ab:e})");
            for ch in &model.channels {
                let j = ch.node;
                let ha = xa[j] / xa[i8];
                let hv = xv[j] / xv[i8];
                let err = (ha - hv).norm() / ha.norm().max(1e-6);
                assert!(
                    err < 1e-9,
                    "{name}: {} re 8 at {f} Hz: {ha:?} vs {hv:?}",
                    ch.name
                );
            }
        }
    }
}

/// The default test on the physical shaker, `duration_s` at full level.
fn physical_run(control: &str, duration_s: f64, edit: impl Fn(&mut TestSpec)) -> RunResult {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.control = vec![control.to_string()];
    spec.duration_s = duration_s;
    edit(&mut spec);
    run_test(&model, &spec, &RunOptions::default(), |_| {}).unwrap()
}

/// Every limit is in the record, each loop and over the run, and the electrical figures hang
/// together: force = Bl·i, u = G·d, VA = u·i.
#[test]
fn a_physical_run_records_every_limit_and_they_hang_together() {
    let res = physical_run("8", 16.0, |_| {});
    assert_eq!(res.status, Status::Complete, "{}", res.reason);
    assert_eq!(res.drive, DriveKind::Voltage);
    assert!(res.drive_g2hz.is_empty() && res.drive_v2hz.len() == res.frequency_hz.len());
    let keys: Vec<&str> = res.limits.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(
        keys,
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
    let sh = Model::los_alamos().shaker;
    for l in &res.loops {
        let (i, u, d) = (
            l.amplifier_current_rms_a.unwrap(),
            l.amplifier_voltage_rms_v.unwrap(),
            l.drive_rms_v.unwrap(),
        );
        assert_close(
            "F = Bl i",
            l.force_rms_lbf * slipsim::units::LBF,
            sh.force_constant * i,
            0.0,
            1e-12,
        );
        assert_close("u = G d", u, sh.amplifier.gain * d, 0.0, 1e-12);
        assert_close("VA", l.amplifier_power_va.unwrap(), u * i, 0.0, 1e-12);
        for r in &l.limits {
            assert!(
                r.value >= 0.0 && r.value < r.rating,
                "{}: {} of {}",
                r.name,
                r.value,
                r.rating
            );
        }
    }
}

/// The loop figures against the frequency response: open loop (a flat drive, so the drive
/// synthesis's spreading over neighbouring lines changes nothing inside the band), the mean over
/// the loops of each quantity's mean square equals Σ |H|² |B|² sinc⁴(πf/fs) D Δf over the lines:
/// coil current, armature velocity and stroke σ relative to the body, armature acceleration; B
/// is the drive filter (Butterworth band-pass to 2.4 kHz: −0.9 dB at 2 kHz) and sinc² the
/// first-order hold of the drive at the plant rate (−1.1 dB at 2 kHz). Tolerance: a mean square
/// over a record of T seconds of a Gaussian signal whose power has the effective bandwidth
/// B = (ΣP)²/ΣP² (P the power per line) scatters by 1/√(B·T); four of those, plus 0.5 %. The
/// current and the acceleration spread over hundreds of hertz (about 2 %), the displacement sits
/// at the suspension's few hertz (about 15 %).
#[test]
fn open_loop_figures_are_the_frequency_response() {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.duration_s = 16.0;
    let opts = RunOptions {
        open_loop: true,
        ..RunOptions::default()
    };
    let res = run_test(&model, &spec, &opts, |_| {}).unwrap();
    assert_eq!(res.status, Status::Complete, "{}", res.reason);
    let sys = model.system(DriveKind::Voltage);
    let frf = SystemFrf::new(sys.clone());
    let sh = &model.shaker;
    let ia = model.node_index("A").unwrap();
    let df = spec.df();
    let mut want = [0.0f64; 4];
    let mut want2 = [0.0f64; 4];
    let d = &res.drive_v2hz;
    let fs_sim = spec.fs() * opts.oversample as f64;
    let filt = spec.drive_filter.unwrap();
    let sos = slipsim::dsp::butter(
        filt.order,
        slipsim::dsp::BandType::Bandpass(filt.low_hz, filt.high_hz),
        fs_sim,
    )
    .unwrap();
    let b = slipsim::dsp::butter::sos_response(&sos, &res.frequency_hz, fs_sim);
    for (k, &f) in res.frequency_hz.iter().enumerate() {
        let half = std::f64::consts::PI * f / fs_sim;
        let gain = b[k].norm_sqr() * (half.sin() / half).powi(4);
        let x = frf.response(f).unwrap();
        let h = [
            frf.force(&x, f) * (1.0 / sh.force_constant),
            frf.observable(&sys.observables[OBS_VELOCITY], &x, f),
            frf.observable(&sys.observables[OBS_DISPLACEMENT], &x, f),
            frf.accel(&x, ia, f),
        ];
        for q in 0..4 {
            let p = h[q].norm_sqr() * gain * d[k] * df;
            want[q] += p;
            want2[q] += p * p;
        }
    }
    let loops: Vec<_> = res.loops.iter().filter(|l| !l.pretest).collect();
    assert!(loops.len() >= 20);
    let mean = |f: &dyn Fn(&slipsim::control::run::LoopRecord) -> f64| {
        loops.iter().map(|l| f(l).powi(2)).sum::<f64>() / loops.len() as f64
    };
    let k = spec.limits.crest_factor;
    let reading = |l: &slipsim::control::run::LoopRecord, key: &str| {
        l.limits.iter().find(|r| r.name == key).unwrap().value
    };
    let inch = slipsim::units::INCH;
    let got = [
        mean(&|l| l.amplifier_current_rms_a.unwrap()),
        mean(&|l| reading(l, "velocity_peak") / k * inch),
        mean(&|l| reading(l, "stroke_pp") / (2.0 * k) * inch),
        mean(&|l| l.drive_rms_g * slipsim::units::G),
    ];
    let t = loops.len() as f64 * spec.loop_seconds();
    for (q, name) in [
        "current",
        "velocity",
        "displacement",
        "armature acceleration",
    ]
    .iter()
    .enumerate()
    {
        let b = want[q] * want[q] / want2[q] * df;
        let tol = 4.0 / (b * t).sqrt() + 0.005;
        assert_close(
            &format!("{name} mean square (B {b:.0} Hz)"),
            got[q],
            want[q],
            0.0,
            tol,
        );
    }
}

/// A limit the test exceeds stops it and says which, with its value, rating, loop and level.
#[test]
fn an_exceeded_limit_aborts_and_names_itself() {
    // The default needs about 19 A rms at full level; rate the amplifier for 10 A.
    let res = physical_run("8", 8.0, |s| s.limits.amplifier_current_rms = 10.0);
    assert_eq!(res.status, Status::Aborted);
    assert!(!res.full_level_reached);
    let why = &res.reason;
    for part in [
        "amplifier current",
        "A rms",
        "exceeds the 10.0000 A rms rating",
        "in loop",
        "dB",
    ] {
        assert!(why.contains(part), "`{part}` missing in: {why}");
    }
    let (_, m) = res
        .limits
        .iter()
        .find(|(k, _)| k == "amplifier_current_rms")
        .unwrap();
    assert!(m.max > 10.0 && m.margin_pct < 0.0, "{m:?}");
}

/// A rig that cannot reach even the pre-test stops there, with the volts it needed and had.
#[test]
fn a_rig_that_cannot_reach_the_pretest_stops_there() {
    let res = physical_run("8", 8.0, |s| s.limits.controller_output_peak = 0.01);
    assert_eq!(res.status, Status::Aborted);
    assert!(
        res.loops.iter().all(|l| l.pretest),
        "stopped after the pre-test"
    );
    assert_eq!(res.loops.len(), 1, "stopped in the first pre-test loop");
    let why = &res.reason;
    for part in [
        "controller output 3σ",
        "V exceeds the 0.0100 V rating",
        "pre-test",
        "cannot reach",
    ] {
        assert!(why.contains(part), "`{part}` missing in: {why}");
    }
}

/// Swapping in the TA360 keeps the shaker's constants and takes the amplifier's ratings.
#[test]
fn the_ta360_swaps_the_amplifier_and_the_force_ratings() {
    let model = Model::los_alamos();
    let spec = TestSpec::table_4_4(&model);
    let big = spec.with_amplifier(&model, slipsim::model::shaker::TA360);
    let lbf = slipsim::units::LBF;
    assert_close(
        "random rating",
        big.limits.force_rms / lbf,
        15500.0,
        0.0,
        1e-12,
    );
    assert_close(
        "sine rating",
        big.limits.force_peak / lbf,
        16000.0,
        0.0,
        1e-12,
    );
    let i = 15500.0 * lbf / model.shaker.force_constant;
    assert_close("current", big.limits.amplifier_current_rms, i, 0.0, 1e-12);
    assert_close("power", big.limits.amplifier_power, 196e3, 0.0, 1e-12);
    assert_eq!(
        big.rig(&model).shaker.coil_resistance,
        model.shaker.coil_resistance
    );
}

/// The advisor's closed-form limits are what the closed-loop run measures: specimen 56 lb at 5–8,
/// control 8, at full level. 10 %: the advisor drives D = R/G exactly on the lines, the
/// controller converges to within its residual error (0.4 dB rms over the lines, ≤ 1 dB on a few,
/// i.e. up to 26 % of a line's drive power) and its synthesized drive spreads over neighbouring
/// lines, which matters where G varies sharply: at the control point's anti-resonances, where
/// most of the drive power goes. The drive's rms is of its samples, before the first-order hold
/// (whose sinc² takes 12 % of the amplitude at 2 kHz into images at 2× oversampling), so it
/// reads high against the in-band closed form (measured +6 %).
#[test]
fn the_advisors_limits_are_the_runs() {
    use slipsim::study::advise::{AdviseParams, ControlSet, advise, with_specimen};
    let model = Model::los_alamos();
    let params = AdviseParams {
        locations: vec![["5".into(), "8".into()]],
        controls: vec![ControlSet::single("8")],
        ..AdviseParams::default()
    };
    let adv = advise(&model, &Default::default(), &params).unwrap();
    let c = &adv.candidates[0];
    let (m, _) =
        with_specimen(&model, &["5".into(), "8".into()], 56.0 * slipsim::units::LB).unwrap();
    let mut spec = TestSpec::table_4_4(&m);
    spec.duration_s = 16.0;
    let res = run_test(&m, &spec, &RunOptions::default(), |_| {}).unwrap();
    assert_eq!(res.status, Status::Complete, "{}", res.reason);
    let full: Vec<_> = res
        .loops
        .iter()
        .filter(|l| !l.pretest && l.level_db >= 0.0)
        .collect();
    let ms = |f: &dyn Fn(&slipsim::control::run::LoopRecord) -> f64| {
        (full.iter().map(|l| f(l).powi(2)).sum::<f64>() / full.len() as f64).sqrt()
    };
    let reading = |k: &str| c.limits.iter().find(|r| r.name == k).unwrap().value;
    assert_close(
        "current rms",
        ms(&|l| l.amplifier_current_rms_a.unwrap()),
        reading("amplifier_current_rms"),
        0.0,
        0.1,
    );
    assert_close(
        "force rms",
        ms(&|l| l.force_rms_lbf),
        reading("force_rms"),
        0.0,
        0.1,
    );
    assert_close(
        "drive V rms",
        ms(&|l| l.drive_rms_v.unwrap()),
        c.drive_rms_v.unwrap(),
        0.0,
        0.1,
    );
}

/// Non-physical shaker values are errors with the item and its place in the file: exit 2,
/// nothing written.
#[test]
fn non_physical_shaker_values_are_refused() {
    let base = slipsim::model::DEFAULT_TOML;
    let cases: [(&str, &str, &str, &str); 10] = [
        (
            "R0",
            "coil_resistance = \"0.225 ohm\"",
            "coil_resistance = \"0 ohm\"",
            "shaker.coil_resistance",
        ),
        (
            "Rneg",
            "coil_resistance = \"0.225 ohm\"",
            "coil_resistance = \"-1 ohm\"",
            "shaker.coil_resistance",
        ),
        (
            "Bl0",
            "force_constant = \"133.447 N/A\"",
            "force_constant = \"0 N/A\"",
            "shaker.force_constant",
        ),
        (
            "Lneg",
            "coil_inductance = \"22.5 uH\"",
            "coil_inductance = \"-1 uH\"",
            "shaker.coil_inductance",
        ),
        (
            "gain0",
            "gain = \"16.97 V/V\"",
            "gain = \"0 V/V\"",
            "shaker.amplifier.gain",
        ),
        (
            "ks0",
            "suspension_stiffness = \"2.2016e6 N/m\"",
            "suspension_stiffness = \"0 N/m\"",
            "shaker.suspension_stiffness",
        ),
        (
            "body",
            "velocity_peak = \"70 in/s\"",
            "velocity_peak = \"70 in/s\"\nbody_mass = \"2000 kg\"",
            "all three of body_mass",
        ),
        (
            "drive",
            "drive = \"voltage\"",
            "drive = \"volts\"",
            "unknown drive `volts`",
        ),
        (
            "amp",
            "mode = \"voltage\"",
            "mode = \"amps\"",
            "unknown amplifier mode `amps`",
        ),
        (
            "ohms-as-V",
            "voltage_rms = \"120 V\"",
            "voltage_rms = \"120 ohm\"",
            "shaker.amplifier.voltage_rms",
        ),
    ];
    for (name, from, to, expect) in cases {
        assert!(base.contains(from), "{name}: the default has `{from}`");
        let dir = common::temp_dir(&format!("shaker-bad-{name}"));
        let path = dir.join("t.toml");
        std::fs::write(&path, base.replacen(from, to, 1)).unwrap();
        let out = dir.join("out");
        let o = common::slipsim(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(expect), "{name}: `{expect}` not in: {err}");
        assert!(err.contains("t.toml"), "{name}: no file span in: {err}");
        assert_eq!(common::file_count(&out), 0, "{name}: something was written");
    }
    // A limit of zero in [test.limits].
    let dir = common::temp_dir("shaker-bad-limit");
    let path = dir.join("t.toml");
    std::fs::write(
        &path,
        format!("{base}\n[test.limits]\ncontroller_output_peak = \"0 V\"\n"),
    )
    .unwrap();
    let o = common::slipsim(&[
        "run",
        path.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("controller output peak must be positive"),
        "{err}"
    );
}

/// Drive clipping (off by default, Table 4.4) clips each loop's drive at ±k·σ of the loop's
/// drive: the sample peak is then k·σ, and over the clipped drive's own rms (which clipping at 2σ
/// lowers by 4 % for Gaussian noise, more for a drive dominated by a few lines) at most 2.2.
#[test]
fn drive_clipping_bounds_the_drive_at_k_sigma() {
    let free = physical_run("8", 4.0, |_| {});
    let clipped = physical_run("8", 4.0, |s| {
        s.limits.drive_clipping = true;
        s.limits.crest_factor = 2.0;
    });
    // sample peak / rms: above 3.5 without clipping, at most 2 (+ the rms's own drop) with it.
    let ratio = |r: &RunResult| {
        r.loops
            .iter()
            .map(|l| {
                let c = l
                    .limits
                    .iter()
                    .find(|x| x.name == "controller_output_peak")
                    .unwrap();
                c.sample_peak.unwrap() / l.drive_rms_v.unwrap()
            })
            .fold(0.0f64, f64::max)
    };
    assert!(ratio(&free) > 3.5, "unclipped crest {}", ratio(&free));
    assert!(ratio(&clipped) <= 2.2, "clipped crest {}", ratio(&clipped));
}

/// `frf --input voltage` gives the drive-referenced transfer functions; `simulate` on the
/// physical shaker takes its level in volts and says so when given an acceleration.
#[test]
fn the_cli_drives_in_volts() {
    let dir = common::temp_dir("shaker-cli");
    let csv = dir.join("v.csv");
    let o = common::slipsim(&["frf", "--input", "voltage", "--csv", csv.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let head = text.lines().next().unwrap();
    for col in [
        "8_g/V",
        "current_a_per_V",
        "impedance_ohm",
        "force_lbf_per_V",
    ] {
        assert!(head.contains(col), "`{col}` not in {head}");
    }
    // At 10 Hz the impedance is R plus the motional part; check it is above R.
    let cols: Vec<&str> = head.split(',').collect();
    let zi = cols.iter().position(|c| *c == "impedance_ohm").unwrap();
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(first[zi] > 0.225, "|Z| at 10 Hz {}", first[zi]);
    let out = dir.join("sim");
    let o = common::slipsim(&[
        "simulate",
        "--level",
        "1g",
        "--duration",
        "0.1s",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("driven in volts"), "{err}");
    let o = common::slipsim(&[
        "simulate",
        "--level",
        "0.2V",
        "--duration",
        "0.1s",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"rms_v\": 0.2") && summary.contains("coil_current_rms_a"),
        "{summary}"
    );
}
