//! issue #21 (item 6): the hybrid FE model in the time-domain pipeline — `slipsim simulate` and
//! `slipsim run` on `examples/kimball-fe.toml` (the reduced table linked to the lumped shaker),
//! on the physical drive path (volts). Checked against the hybrid's frequency response
//! ([`HybridFrf`], the direct solve of the reduced system per line).

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{slipsim, temp_dir};
use slipsim::fe::reduce::ReduceOptions;
use slipsim::frf::c64;
use slipsim::frf::hybrid::HybridFrf;
use slipsim::io::modalfrf::{self, ReadOptions};
use slipsim::model::DriveKind;
use slipsim::model::hybrid::{HybridSystem, load_hybrid_str};

const KIMBALL_FE: &str = include_str!("../examples/kimball-fe.toml");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/kimball-fe.toml");

/// The example's reduced system per unit drive of `kind` (a volt of controller drive, or a
/// m/s² of armature acceleration on the ideal shaker).
fn per_unit(kind: DriveKind) -> HybridSystem {
    let h = load_hybrid_str(KIMBALL_FE, "kimball-fe.toml").unwrap();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    h.system(kind, red)
}

/// Every channel's acceleration per volt at `freqs`, channel order.
fn closed_form(plan: &HybridFrf, freqs: &[f64]) -> Vec<Vec<c64>> {
    let mut out = vec![Vec::new(); plan.channels.len()];
    for &f in freqs {
        for (o, a) in out.iter_mut().zip(plan.channel_accels(f).unwrap()) {
            o.push(a);
        }
    }
    out
}

/// `[channel][line]` → `[line][channel]`.
fn transpose(x: &[Vec<c64>]) -> Vec<Vec<c64>> {
    (0..x[0].len())
        .map(|k| x.iter().map(|c| c[k]).collect())
        .collect()
}

/// The frequency response on a grid: `(f, H[f][channel])` every `step` Hz over `lo..=hi`.
struct Grid {
    f: Vec<f64>,
    h: Vec<Vec<c64>>,
}

impl Grid {
    fn new(lo: f64, hi: f64, step: f64, eval: impl Fn(f64) -> Vec<c64>) -> Grid {
        let n = ((hi - lo) / step).round() as usize;
        let f: Vec<f64> = (0..=n).map(|k| lo + step * k as f64).collect();
        let h = f.iter().map(|&x| eval(x)).collect();
        Grid { f, h }
    }
}

/// Lines where the frequency response is smooth enough for a Welch estimate to read it: over
/// ±`half` Hz around the line (on `grid`; the Hann window's main lobe spans ±2 lines) |H|
/// varies by less than 1 dB and its phase by less than 5°, and |H| at the line (`at[k][c]`) is
/// above 20 dB below the channel's median. The table's in-plane modes carry only the oil
/// film's shear damping (ζ ≈ 5e-4 near 1.5–2 kHz, half-power widths ≈ 1.5 Hz), far sharper
/// than the estimators' 1.25–2 Hz lines, so next to them an estimate is biased by several dB
/// (measured: −5.9 dB on channel 1 at 1,550 Hz) whatever the simulation's accuracy. Returns
/// per channel the usable line indices.
fn smooth_lines(freqs: &[f64], at: &[Vec<c64>], half: f64, grid: &Grid) -> Vec<Vec<usize>> {
    let channels = at[0].len();
    let mut out = vec![Vec::new(); channels];
    for (c, lines) in out.iter_mut().enumerate() {
        let mut m: Vec<f64> = at.iter().map(|h| h[c].norm()).collect();
        m.sort_by(f64::total_cmp);
        let floor = (m[m.len() / 2] * 0.1).max(1e-12);
        for (k, &f) in freqs.iter().enumerate() {
            let centre = at[k][c];
            if centre.norm() < floor {
                continue;
            }
            let (mut lo, mut hi, mut dph) = (f64::INFINITY, 0.0f64, 0.0f64);
            for (x, h) in grid.f.iter().zip(&grid.h) {
                if (x - f).abs() > half {
                    continue;
                }
                let a = h[c].norm();
                lo = lo.min(a);
                hi = hi.max(a);
                dph = dph.max((h[c] / centre).arg().to_degrees().abs());
            }
            if lo > 0.0 && 20.0 * (hi / lo).log10() < 1.0 && dph < 5.0 {
                lines.push(k);
            }
        }
    }
    out
}

/// The largest |ΔdB| and |Δphase|° of measured `h` from `want` over `lines`, and the line of
/// the largest |ΔdB|.
fn worst(h: &[c64], want: &[c64], lines: &[usize]) -> (f64, f64, usize) {
    let (mut db, mut deg, mut at) = (0.0f64, 0.0f64, 0);
    for &k in lines {
        let d = 20.0 * (h[k].norm() / want[k].norm()).log10();
        let p = (h[k] / want[k]).arg().to_degrees();
        if d.abs() > db.abs() {
            db = d;
            at = k;
        }
        deg = deg.max(p.abs());
    }
    (db, deg, at)
}

/// `simulate` on the hybrid (white noise 10–2000 Hz, 0.1 V rms, 5 s at the hybrid's default
/// 65,536 Hz) writes time.csv, summary.json and the drive-referenced FRFs. Its H1 per volt
/// (`drive_frf.csv`, anti-alias filtered 4× run, 2 Hz lines) is the frequency response's within
/// 0.25 dB and 2° (the tolerance of the lumped case in `tests/drive_frf.rs`) on every channel's
/// lines where the response is smooth enough to be read ([`smooth_lines`], ±6 Hz; at least a
/// quarter of the lines; measured: 0.051 dB, 0.38° over 618–779 of 992 lines), and every
/// channel's rms in `summary.json` is the one the frequency response predicts for the drive's flat spectrum (σ² = ∫ |H|²·sinc⁴(f/fs)·S_u df) within 5 %
/// (a random 5 s record: the estimate's scatter; measured: 2.8 % at most, on channel 2).
#[test]
fn simulate_runs_the_hybrid_and_agrees_with_its_frequency_response() {
    simulate_agrees_with_the_frequency_response(DriveKind::Voltage, &[], 0.1);
}

/// The same on the ideal shaker (`--shaker ideal`, 1 g rms of armature acceleration): the
/// frame moves along the rigid x translation, the table's in its reduced coordinates, and the
/// oil film, damped to ground, drags on the absolute velocity (the exact plant's base-velocity
/// state). Its H1 per m/s² of armature acceleration (`drive_frf.csv`, referenced to `A`) and
/// its rms are the frequency response's of the prescribed-acceleration system (absolute
/// coordinates, driven nodes held at −1/ω², an independent solve) within the same 0.25 dB, 2°
/// and 5 %. Measured: 0.061 dB, 0.45° at most (G, H at 1,550 Hz, over 504–956 of 992 lines);
/// rms within 0.4 %.
#[test]
fn simulate_runs_the_hybrid_on_the_ideal_shaker_and_agrees_with_its_frequency_response() {
    simulate_agrees_with_the_frequency_response(
        DriveKind::Acceleration,
        &["--shaker", "ideal"],
        slipsim::units::G,
    );
}

/// `simulate` on the example with `args` (the drive of `kind`, white 10–2000 Hz at the default
/// `drive_rms` in SI): see the two tests above.
fn simulate_agrees_with_the_frequency_response(kind: DriveKind, args: &[&str], drive_rms: f64) {
    let dir = temp_dir(&format!("fe_pipeline_simulate_{kind:?}"));
    let out = dir.join("sim");
    let mut a = vec!["simulate", EXAMPLE, "--out", out.to_str().unwrap()];
    a.extend_from_slice(args);
    let o = slipsim(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["time.csv", "summary.json", "drive_frf.csv", "drive_frf.uff"] {
        assert!(out.join(f).exists(), "{f} written");
    }
    let hs = per_unit(kind);
    let plan = HybridFrf::new(&hs);
    // H1 per unit drive.
    let back = modalfrf::read(&out.join("drive_frf.csv"), &ReadOptions::default()).unwrap();
    let f = &back.data.frequency_hz;
    let want = closed_form(&plan, f);
    // On the ideal shaker the driven nodes' channels (A, B) are the reference itself: not
    // written.
    let driven = hs
        .channels
        .iter()
        .filter(|(_, o)| o.accel.iter().all(|(d, _)| hs.sys.driven.contains(d)))
        .count();
    assert_eq!(driven, if args.is_empty() { 0 } else { 2 });
    assert_eq!(back.data.channels.len(), hs.channels.len() - driven);
    // One grid for the smoothness and the rms: 0.5 Hz, a third of the sharpest half-power
    // width.
    let grid = Grid::new(4.0, 2006.0, 0.5, |x| plan.channel_accels(x).unwrap());
    let usable = smooth_lines(f, &transpose(&want), 6.0, &grid);
    let mut compared = 0;
    for c in &back.data.channels {
        let i = plan.channel_index(&c.response).unwrap();
        if want[i].iter().all(|w| w.norm() < 1e-6) {
            continue; // not excited (5:y on the centre line of the symmetric model)
        }
        let (db, deg, at) = worst(&c.h, &want[i], &usable[i]);
        eprintln!(
            "{}: {db:+.3} dB at {} Hz, {deg:.2}° over {} of {} lines",
            c.response,
            f[at],
            usable[i].len(),
            f.len()
        );
        assert!(
            usable[i].len() >= f.len() / 4,
            "channel {}: only {} of {} lines smooth enough to compare",
            c.response,
            usable[i].len(),
            f.len()
        );
        assert!(
            db.abs() <= 0.25 && deg <= 2.0,
            "channel {}: {db:+.3} dB at {} Hz, phase off by {deg:.2}° (allowed 0.25 dB, 2°)",
            c.response,
            f[at]
        );
        compared += 1;
    }
    assert!(compared >= 17 - driven, "{compared} channels compared");
    // rms.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let fs = summary["fs_hz"].as_f64().unwrap();
    assert_eq!(fs, 65536.0, "the hybrid's default sample rate");
    // The drive: 1991 synthesis lines of 1 Hz (10..=2000 Hz) of equal power, smeared over
    // their neighbours by the frames' overlap-add: a density of drive_rms² / 1991 Hz,
    // integrated on the 0.5 Hz grid.
    let su = drive_rms.powi(2) / 1991.0 * 0.5; // (unit)² per grid step
    let g = slipsim::units::G;
    let mut worst_rel = 0.0f64;
    for (i, (name, _)) in hs.channels.iter().enumerate() {
        let var: f64 = grid
            .h
            .iter()
            .zip(&grid.f)
            .filter(|(_, fl)| (10.0..=2000.0).contains(*fl))
            .map(|(z, &fl)| z[i].norm_sqr() * slipsim::sim::foh_gain(fl, fs).powi(2) * su)
            .sum();
        let want = var.sqrt() / g;
        let got = summary["rms_g"][name].as_f64().unwrap();
        if want < 1e-6 {
            assert!(got < 1e-6, "{name}: not excited, found {got} g rms");
            continue;
        }
        let rel = got / want - 1.0;
        eprintln!("{name}: rms {got:.4} g, frequency response {want:.4} g ({rel:+.4})");
        worst_rel = worst_rel.max(rel.abs());
        assert!(
            rel.abs() < 0.05,
            "channel {name}: rms {got} g, the frequency response predicts {want} g"
        );
    }
    eprintln!("worst rms deviation {worst_rel:.4}");
}

/// What the hybrid does not take yet is refused with exit 2 and a message saying so: the
/// slide-and-bang joint, and the ideal shaker on the adaptive integrators (whose right-hand
/// side has no base velocity for the oil film to drag on).
#[test]
fn simulate_refuses_what_the_hybrid_does_not_take() {
    let dir = temp_dir("fe_pipeline_refuse");
    for (args, says) in [
        (vec!["--joint", "slide-bang"], "slide-bang"),
        (
            vec!["--shaker", "ideal", "--integrator", "dp54"],
            "use the exact integrator",
        ),
        (
            vec!["--shaker", "ideal", "--integrator", "rk4"],
            "use the exact integrator",
        ),
    ] {
        let out = dir.join("x");
        let mut a = vec!["simulate", EXAMPLE, "--out", out.to_str().unwrap()];
        a.extend(args.iter().copied());
        let o = slipsim(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: nothing written");
    }
}

/// `run` on the hybrid: a 20 s closed-loop test (Table 4.4, control 8, physical drive path)
/// completes, and its H1 relative to the control channel (`transfer_functions.csv`) agrees with
/// the frequency response's H_p = Ẍ_p / Ẍ_8 within 0.5 dB away from notches (measured: 0.086
/// dB, 0.58° over 5,483 lines; the lumped case allows 1 dB), with the criteria of
/// the lumped case (`tests/closed_loop_control.rs`): more than 5 lines (25 Hz) from any local
/// minimum of the closed-form |H|, where |H| changes by less than 2 dB over two lines, coherence
/// ≥ 0.99, 20–1950 Hz, and where the response is smooth ([`smooth_lines`], ±6 Hz: the run's
/// 4× zoom gives 1.25 Hz lines); and within 3° in phase there.
#[test]
fn run_controls_the_hybrid_and_measures_its_transfer_functions() {
    let dir = temp_dir("fe_pipeline_run");
    let out = dir.join("run");
    let o = slipsim(&[
        "run",
        EXAMPLE,
        "--duration",
        "20s",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    eprintln!(
        "run: {} ({}), {} loops, wall {} s, simulated {} s",
        summary["status"],
        summary["reason"],
        summary["loops"],
        summary["wall_s"],
        summary["simulated_s"]
    );
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert_eq!(summary["status"], "complete");
    let csv = std::fs::read_to_string(out.join("transfer_functions.csv")).unwrap();
    let mut rows = csv.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let data: Vec<Vec<f64>> = rows
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let freqs: Vec<f64> = data.iter().map(|r| r[0]).collect();
    let plan = HybridFrf::new(&per_unit(DriveKind::Voltage));
    let want = closed_form(&plan, &freqs);
    let c8 = plan.channel_index("8").unwrap();
    let ratio = |x: f64| {
        let a = plan.channel_accels(x).unwrap();
        a.iter().map(|v| v / a[c8]).collect::<Vec<c64>>()
    };
    let grid = Grid::new(
        (freqs[0] - 6.0).max(1.0),
        freqs[freqs.len() - 1] + 6.0,
        0.5,
        ratio,
    );
    let at: Vec<Vec<c64>> = freqs.iter().map(|&x| ratio(x)).collect();
    let usable = smooth_lines(&freqs, &at, 6.0, &grid);
    let (mut checked, mut worst_db, mut worst_deg) = (0, 0.0f64, 0.0f64);
    for (col, name) in header.iter().enumerate().skip(1).step_by(3) {
        let i = plan.channel_index(name).unwrap();
        let h: Vec<c64> = want[i].iter().zip(&want[c8]).map(|(a, c)| a / c).collect();
        let mag: Vec<f64> = h.iter().map(|z| z.norm()).collect();
        if mag.iter().all(|&m| m < 1e-6) {
            continue; // not excited
        }
        let n = mag.len();
        let minima: Vec<usize> = (1..n - 1)
            .filter(|&k| mag[k] < mag[k - 1] && mag[k] < mag[k + 1])
            .collect();
        for k in 1..n - 1 {
            let f = freqs[k];
            let near_notch = minima.iter().any(|&j| j.abs_diff(k) <= 5);
            let steep = (20.0 * (mag[k + 1] / mag[k - 1]).log10()).abs() > 2.0;
            let coherence = data[k][col + 2];
            let smooth = usable[i].contains(&k);
            if !(20.0..=1950.0).contains(&f) || near_notch || steep || !smooth || coherence < 0.99 {
                continue;
            }
            let d = 20.0 * (data[k][col] / mag[k]).log10();
            let p =
                ((data[k][col + 1] - h[k].arg().to_degrees()) + 180.0).rem_euclid(360.0) - 180.0;
            worst_db = worst_db.max(d.abs());
            worst_deg = worst_deg.max(p.abs());
            assert!(
                d.abs() < 0.5 && p.abs() < 3.0,
                "channel {name} at {f} Hz: H1 {} ∠{}° vs the frequency response {} ∠{}° ({d:.2} dB)",
                data[k][col],
                data[k][col + 1],
                mag[k],
                h[k].arg().to_degrees()
            );
            checked += 1;
        }
    }
    eprintln!(
        "run H1 vs frequency response: {checked} lines, worst {worst_db:.3} dB, {worst_deg:.2}°"
    );
    assert!(checked > 1000, "only {checked} lines checked");
}
