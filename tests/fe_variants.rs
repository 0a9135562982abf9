//! issue #21 (item 6): the lumped model's variants on the hybrid FE model — a test mass hung
//! between two table points (`--mass 56lb@5-8`, [`Hybrid::add_test_mass`]) and the pin-joint
//! springs scaled (`--pin-scale`). The modes of the reduced hybrid (driven nodes held) are
//! re-solved with the variant and checked against a Rayleigh–Ritz estimate built by hand from
//! the unvaried modes, and against the pin springs' share of each mode's strain energy.

mod common;

use common::slipsim;
use slipsim::fe::reduce::{ReduceOptions, Reduced};
use slipsim::model::DriveKind;
use slipsim::model::hybrid::{Hybrid, HybridSystem, load_hybrid_str};
use slipsim::units::LB;

const KIMBALL_FE: &str = include_str!("../examples/kimball-fe.toml");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/kimball-fe.toml");

fn example() -> (Hybrid, Reduced) {
    let h = load_hybrid_str(KIMBALL_FE, "kimball-fe.toml").unwrap();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    (h, red)
}

/// Undamped modes of `hs` with the driven nodes held: eigenvalues (rad²/s², ascending) and
/// mass-normalized shapes over all DOFs (0 on the driven ones).
fn modes(hs: &HybridSystem) -> (Vec<f64>, Vec<Vec<f64>>) {
    let s = &hs.sys;
    let dofs = s.free();
    let nf = dofs.len();
    let sq: Vec<f64> = dofs.iter().map(|&i| s.masses[i].sqrt()).collect();
    let a = faer::Mat::<f64>::from_fn(nf, nf, |i, j| {
        0.5 * (s.k[dofs[i]][dofs[j]] + s.k[dofs[j]][dofs[i]]) / (sq[i] * sq[j])
    });
    let evd = a.self_adjoint_eigen(faer::Side::Lower).unwrap();
    let lam: Vec<f64> = (0..nf).map(|m| evd.S().column_vector()[m]).collect();
    let phi = (0..nf)
        .map(|m| {
            let mut v = vec![0.0; s.n()];
            for (i, &d) in dofs.iter().enumerate() {
                v[d] = evd.U()[(i, m)] / sq[i];
            }
            v
        })
        .collect();
    (lam, phi)
}

fn hz(lam: f64) -> f64 {
    lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// Displacement of channel `name` in shape `phi` (its observable's weights).
fn at(hs: &HybridSystem, name: &str, phi: &[f64]) -> f64 {
    let (_, o) = hs.channels.iter().find(|(n, _)| n == name).unwrap();
    o.accel.iter().map(|&(i, w)| w * phi[i]).sum()
}

/// Eigenvalues of the symmetric pencil (K, M), M positive definite, ascending.
fn pencil(k: &faer::Mat<f64>, m: &faer::Mat<f64>) -> Vec<f64> {
    let llt = m.llt(faer::Side::Lower).unwrap();
    let l = llt.L();
    let seq = faer::Par::Seq;
    // L⁻¹ K L⁻ᵀ by two triangular solves.
    let mut x = k.to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), seq);
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), seq);
    let n = a.nrows();
    let a = faer::Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let e = a.self_adjoint_eigen(faer::Side::Lower).unwrap();
    (0..n).map(|i| e.S().column_vector()[i]).collect()
}

/// A 56 lb mass on the k_85 springs between points 5 and 8 lowers the table's x modes. The
/// re-solved hybrid with the mass is bounded by the Rayleigh–Ritz estimate from the lowest
/// `RITZ` unvaried modes, each extended by the mass moving with the mean of its points
/// (mass matrix I + m·x xᵀ, stiffness diag λ + k Σ_p (x − φ_p)(x − φ_p)ᵀ, written here from
/// the channels' readings of the points, not from the model's links): by the min–max theorem
/// λ_j(with) ≤ λ_j(Ritz) for every j.
#[test]
fn test_mass_on_table_points_lowers_the_modes_near_it() {
    const RITZ: usize = 12;
    let (h, red) = example();
    let base = h.system(DriveKind::Acceleration, red.clone());
    let mass = 56.0 * LB;
    let mut hm = h.clone();
    hm.add_test_mass("m@5-8", mass, ["5", "8"], None, None)
        .unwrap();
    let with = hm.system(DriveKind::Acceleration, red);
    assert_eq!(with.sys.n(), base.sys.n() + 1, "one DOF more, the mass");
    let (l0, p0) = modes(&base);
    let (l1, _) = modes(&with);
    let (k85, _) = h.lumped.test_mass_default;
    // The Ritz basis: the lowest RITZ flexible modes (skip none: the driven nodes are held).
    let ph: Vec<[f64; 2]> = (0..RITZ)
        .map(|j| [at(&base, "5", &p0[j]), at(&base, "8", &p0[j])])
        .collect();
    let x: Vec<f64> = ph.iter().map(|p| 0.5 * (p[0] + p[1])).collect();
    let km = faer::Mat::<f64>::from_fn(RITZ, RITZ, |i, j| {
        let d = if i == j { l0[i] } else { 0.0 };
        d + k85
            * (0..2)
                .map(|p| (x[i] - ph[i][p]) * (x[j] - ph[j][p]))
                .sum::<f64>()
    });
    let mm = faer::Mat::<f64>::from_fn(RITZ, RITZ, |i, j| {
        f64::from(u8::from(i == j)) + mass * x[i] * x[j]
    });
    let ritz = pencil(&km, &mm);
    for j in 0..RITZ {
        eprintln!(
            "mode {}: {:8.1} Hz without, {:8.1} Hz with the mass, Ritz {:8.1} Hz; m·x² {:.3}",
            j + 1,
            hz(l0[j]),
            hz(l1[j]),
            hz(ritz[j]),
            mass * x[j] * x[j]
        );
        assert!(
            l1[j] <= ritz[j] * (1.0 + 1e-9),
            "mode {}: {} Hz with the mass is above its Ritz bound {} Hz",
            j + 1,
            hz(l1[j]),
            hz(ritz[j])
        );
    }
    // The mode whose x motion at the points is largest (the table on the driver bar in x)
    // drops, and the Ritz estimate, a first-order model of the same physics, is close to it.
    let j = (0..RITZ)
        .max_by(|&a, &b| (x[a] * x[a]).total_cmp(&(x[b] * x[b])))
        .unwrap();
    assert!(mass * x[j] * x[j] > 0.05, "mode {} moves at 5-8", j + 1);
    assert!(
        hz(l1[j]) < 0.99 * hz(l0[j]),
        "mode {}: {} Hz with the mass, {} Hz without",
        j + 1,
        hz(l1[j]),
        hz(l0[j])
    );
    assert!(
        (hz(ritz[j]) - hz(l1[j])).abs() <= 0.02 * hz(l1[j]),
        "mode {}: Ritz {} Hz, re-solved {} Hz",
        j + 1,
        hz(ritz[j]),
        hz(l1[j])
    );
}

/// `--pin-scale 0.5` on the hybrid scales the lumped pin-joint springs: the mode with the
/// largest share s of its strain energy in the pin springs drops by about √(1 − 0.5·s) (the
/// first-order Rayleigh estimate), which is √0.5 for a mode all in the pin springs.
#[test]
fn pin_scale_lowers_the_pin_joint_mode() {
    let (h, red) = example();
    let base = h.system(DriveKind::Acceleration, red.clone());
    let mut hp = h.clone();
    hp.lumped.scale_pin_joint(0.5);
    let soft = hp.system(DriveKind::Acceleration, red);
    let (l0, p0) = modes(&base);
    let (l1, p1) = modes(&soft);
    let pins: Vec<(usize, usize, f64)> = h
        .lumped
        .pin_joint
        .iter()
        .map(|&c| {
            let c = &h.lumped.connections[c];
            (c.a, c.b, c.k)
        })
        .collect();
    assert_eq!(pins.len(), 4, "the four pin-joint springs of the example");
    let share = |j: usize| {
        let e: f64 = pins
            .iter()
            .map(|&(a, b, k)| k * (p0[j][a] - p0[j][b]).powi(2))
            .sum();
        e / l0[j]
    };
    let count = l0.iter().take_while(|&&l| hz(l) < 6000.0).count();
    // Where the share is at most 1: the antisymmetric yaw mode near 213 Hz holds more energy
    // in the pin springs than in the whole mode (s ≈ 2.9), the driver bar's negative F–E
    // spring taking the difference, and halving the pins makes it unstable (below).
    let j = (0..count)
        .filter(|&j| hz(l0[j]) > 1.0 && share(j) <= 1.0)
        .max_by(|&a, &b| share(a).total_cmp(&share(b)))
        .unwrap();
    let s = share(j);
    // Its counterpart with the soft pins: the largest mass-weighted correlation (MAC).
    let mw = &base.sys.masses;
    let mac = |a: &[f64], b: &[f64]| {
        let d: f64 = (0..a.len()).map(|i| mw[i] * a[i] * b[i]).sum();
        d * d
    };
    let jj = (0..count)
        .max_by(|&a, &b| mac(&p0[j], &p1[a]).total_cmp(&mac(&p0[j], &p1[b])))
        .unwrap();
    let ratio = hz(l1[jj]) / hz(l0[j]);
    let predicted = (1.0 - 0.5 * s).sqrt();
    // The pin springs halved by hand in the basis of all the unvaried modes (M = I,
    // K = diag λ − ½ Σ k Δφ_i Δφ_j, from the pin connection list, not from the model's
    // scaled matrices): the same eigenvalues as the re-solve, to round-off.
    let all = l0.len();
    let dphi = |i: usize, a: usize, b: usize| p0[i][a] - p0[i][b];
    let km = faer::Mat::<f64>::from_fn(all, all, |a, b| {
        let d = if a == b { l0[a] } else { 0.0 };
        d - 0.5
            * pins
                .iter()
                .map(|&(x, y, k)| k * dphi(a, x, y) * dphi(b, x, y))
                .sum::<f64>()
    });
    let eye = faer::Mat::<f64>::from_fn(all, all, |a, b| f64::from(u8::from(a == b)));
    let ritz = pencil(&km, &eye);
    let top = l0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (&t, &r)) in l1.iter().zip(&ritz).enumerate().take(count) {
        assert!(
            (t - r).abs() <= 1e-9 * top,
            "mode {}: {t} rad²/s² re-solved, {r} by hand",
            i + 1
        );
    }
    eprintln!(
        "pin-joint mode {} at {:.1} Hz (pin share {:.3}, MAC {:.3}): {:.1} Hz with --pin-scale 0.5, ratio {:.4}; first order {:.4}; √0.5 = {:.4}",
        j + 1,
        hz(l0[j]),
        s,
        mac(&p0[j], &p1[jj]),
        hz(l1[jj]),
        ratio,
        predicted,
        0.5f64.sqrt()
    );
    assert!(s > 0.5, "the mode is pin-dominated (share {s})");
    assert!(
        l1[0] < 0.0,
        "the yaw mode with --pin-scale 0.5 is unstable: lowest λ {} rad²/s²",
        l1[0]
    );
    assert!(ratio < 1.0, "softer pins lower it");
    // The first-order estimate √(1 − s/2) holds within 10 % (measured 0.7932 against 0.8405,
    // 5.6 %: halving is not a small change, and the mode's shape shifts into the joint).
    assert!(
        (ratio - predicted).abs() <= 0.10 * predicted,
        "ratio {ratio}, first-order {predicted}"
    );
    // Between √0.5 (all the mode's strain energy in the pins) and 1 (none).
    assert!(ratio > 0.5f64.sqrt() && ratio < 1.0);
}

#[test]
fn cli_variants_on_a_hybrid_file() {
    // A test mass on table points is taken; on an unknown point it is bad input, exit 2.
    let ok = slipsim(&[
        "modes",
        EXAMPLE,
        "--mass",
        "56lb@5-8",
        "--pin-scale",
        "0.9",
        "--count",
        "3",
        "--json",
    ]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let bad = slipsim(&["frf", EXAMPLE, "--mass", "56lb@5-99"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(bad.stdout.is_empty());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("`99`") && err.contains("--mass"), "{err}");
    let neg = slipsim(&["frf", EXAMPLE, "--pin-scale", "-1"]);
    assert_eq!(neg.status.code(), Some(2));
    // Pin springs too soft for the driver bar's negative F–E spring: refused, not run.
    let soft = slipsim(&["modes", EXAMPLE, "--pin-scale", "0.5"]);
    assert_eq!(soft.status.code(), Some(2));
    assert!(soft.stdout.is_empty());
    let err = String::from_utf8_lossy(&soft.stderr);
    assert!(
        err.contains("unstable") && err.contains("--pin-scale"),
        "{err}"
    );
}
