//! The physical drive path (issue #20): the electrodynamic shaker and its amplifier, the drive in
//! volts, and the rig's real limits.
//!
//! `ideal_shaker_is_bit_identical` compares a run on the thesis's prescribed armature
//! acceleration (`--shaker ideal`, today's acceleration limit set explicitly) with the records
//! written by the commit before the drive path existed (0f9589d): `tests/data/run_ideal_0f9589d.json`
//! was made by `make_ideal_golden` at that commit (run it with `--ignored` and
//! `SLIPSIM_WRITE_GOLDEN=1` to see how).

mod common;

use common::assert_close;
use slipsim::control::{RunOptions, TestSpec, run_test};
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

/// Path of the golden records.
const GOLDEN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/run_ideal_0f9589d.json"
);

/// At 0f9589d this was Table 4.4 with the run's defaults; today the same test is the ideal
/// shaker with the acceleration limit set explicitly.
fn golden_run(control: &str, duration_s: f64) -> serde_json::Value {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.limits = spec.limits.with_acceleration_proxy(&model);
    spec.control = vec![control.to_string()];
    spec.duration_s = duration_s;
    let opts = RunOptions {
        drive: Some(DriveKind::Acceleration),
        ..RunOptions::default()
    };
    let res = run_test(&model, &spec, &opts, |_| {}).unwrap();
    let mut v = serde_json::to_value(&res).unwrap();
    v.as_object_mut().unwrap().remove("wall_s");
    v
}

/// Writes the golden (at 0f9589d it wrote `tests/data/run_ideal_0f9589d.json`).
#[test]
#[ignore]
fn make_ideal_golden() {
    if std::env::var("SLIPSIM_WRITE_GOLDEN").is_err() {
        return;
    }
    let mut all = serde_json::Map::new();
    for (name, control, d) in GOLDEN_CASES {
        all.insert(name.to_string(), golden_run(control, d));
    }
    std::fs::write(GOLDEN, serde_json::to_string(&all).unwrap()).unwrap();
}

/// Every field of `want` (recursively) equals the same field of `got`, to the bit (JSON numbers
/// are written shortest-round-trip, so equal text is equal f64); `got` may have more fields.
fn same_fields(want: &serde_json::Value, got: &serde_json::Value, path: &str) {
    use serde_json::Value;
    match (want, got) {
        (Value::Object(w), Value::Object(g)) => {
            for (k, wv) in w {
                let gv = g
                    .get(k)
                    .unwrap_or_else(|| panic!("{path}.{k}: missing in the new record"));
                same_fields(wv, gv, &format!("{path}.{k}"));
            }
        }
        (Value::Array(w), Value::Array(g)) => {
            assert_eq!(w.len(), g.len(), "{path}: length");
            for (i, (wv, gv)) in w.iter().zip(g).enumerate() {
                same_fields(wv, gv, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(w), Value::Number(g)) => {
            let (w, g) = (w.as_f64().unwrap(), g.as_f64().unwrap());
            assert!(
                w.to_bits() == g.to_bits(),
                "{path}: expected {w:e}, found {g:e}"
            );
        }
        (w, g) => assert_eq!(w, g, "{path}"),
    }
}

#[test]
fn ideal_shaker_is_bit_identical() {
    let golden: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(GOLDEN).unwrap()).unwrap();
    for (name, control, d) in GOLDEN_CASES {
        let got = golden_run(control, d);
        same_fields(&golden[name], &got, name);
    }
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
    let cm = with_shaker(ShakerInput {
        amplifier: slipsim::model::shaker::AmplifierInput {
            mode: Some(AmplifierMode::Current),
            ..Default::default()
        },
        ..ShakerInput::default()
    });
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
            assert!(ab < 1e-12, "{name}: A and B move together ({ab:e})");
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
