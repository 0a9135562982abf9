//! Same bits on every CPU: the dense decompositions (`slipsim::linalg`) that replace faer's on
//! the lumped path. Each is checked against an independent twin (faer's `eigen` and LU, the
//! cyclic Jacobi of `modal::jacobi`) and against its defining equations, on the default model's
//! matrices and on seeded random ones; a stored digest of the default model's decomposition
//! pins the bits themselves, so that a run on another CPU (AVX-512, aarch64) that gave other
//! bits fails here.
//!
//! Tolerances. ε = 2⁻⁵². A backward-stable eigensolver returns the exact eigenpairs of A + E
//! with ‖E‖_F ≤ c·n·ε·‖A‖_F (Householder and Givens steps, GVL §7.5.6), so the residual
//! ‖AV − VΛ‖_F is bounded by the same times ‖V‖_F, and an eigenvalue moves by at most
//! κ(λ)·‖E‖ to first order, κ(λ) = ‖x‖‖y‖/|yᴴx| its condition number (x, y its right and left
//! vectors; y the row of V⁻¹). Two such solvers (ours and faer) then differ by at most twice
//! that: |λ − μ| ≤ 2·c·n·ε·‖A‖_F·κ(λ). c = 8 here; the tests print the largest ratio of the
//! actual error to n·ε·(the scale) that they saw. A symmetric eigenvalue has κ = 1.

mod common;

use faer::{Mat, c64};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;
use sha2::{Digest, Sha256};
use slipsim::linalg::{self, ComplexLu, LinalgError};
use slipsim::model::Model;

const EPS: f64 = f64::EPSILON;
/// The constant c of the bounds in the opening comment.
const C: f64 = 8.0;
/// Seeds of the random cases.
const SEED_GENERAL: u64 = 20_240_601;
const SEED_SYMMETRIC: u64 = 20_240_602;
const SEED_LU: u64 = 20_240_603;

fn frob(a: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)] * a[(i, j)];
        }
    }
    s.sqrt()
}

fn cabs(z: c64) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

fn random_matrix(rng: &mut ChaCha20Rng, n: usize) -> Mat<f64> {
    Mat::<f64>::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
}

/// ‖AV − VΛ‖_F and ‖V‖_F.
fn residual(a: &Mat<f64>, e: &linalg::Eigen) -> (f64, f64) {
    let n = a.nrows();
    let (mut r, mut v) = (0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            let mut av = c64::new(0.0, 0.0);
            for k in 0..n {
                av += e.vectors[(k, j)] * a[(i, k)];
            }
            let d = av - e.vectors[(i, j)] * e.values[j];
            r += d.re * d.re + d.im * d.im;
            let x = e.vectors[(i, j)];
            v += x.re * x.re + x.im * x.im;
        }
    }
    (r.sqrt(), v.sqrt())
}

/// κ(λ_j) = ‖v_j‖·‖row j of V⁻¹‖ (|y_jᴴ v_j| = 1 for the rows of V⁻¹); ∞ if V is singular.
fn conditions(e: &linalg::Eigen) -> Vec<f64> {
    let n = e.values.len();
    let Ok(lu) = ComplexLu::factor(&e.vectors) else {
        return vec![f64::INFINITY; n];
    };
    let inv = lu.inverse();
    (0..n)
        .map(|j| {
            let y: f64 = (0..n).map(|k| inv[(j, k)].norm_sqr()).sum::<f64>().sqrt();
            let x: f64 = (0..n)
                .map(|k| e.vectors[(k, j)].norm_sqr())
                .sum::<f64>()
                .sqrt();
            x * y
        })
        .collect()
}

/// The exact-conjugate structure: a value with Im > 0 is followed by its bit-exact conjugate,
/// with the bit-exact conjugate vector; real values have real vectors.
#[track_caller]
fn check_conjugates(case: &str, e: &linalg::Eigen) {
    let n = e.values.len();
    let mut j = 0;
    while j < n {
        let l = e.values[j];
        if l.im == 0.0 {
            for i in 0..n {
                assert_eq!(
                    e.vectors[(i, j)].im,
                    0.0,
                    "{case}: real λ_{j} has a complex vector"
                );
            }
            j += 1;
            continue;
        }
        assert!(l.im > 0.0, "{case}: λ_{j} = {l} comes before its partner");
        let m = e.values[j + 1];
        assert!(
            m.re.to_bits() == l.re.to_bits() && m.im.to_bits() == (-l.im).to_bits(),
            "{case}: λ_{} = {m} is not the exact conjugate of λ_{j} = {l}",
            j + 1
        );
        for i in 0..n {
            let (u, w) = (e.vectors[(i, j)], e.vectors[(i, j + 1)]);
            assert!(
                u.re.to_bits() == w.re.to_bits() && (-u.im).to_bits() == w.im.to_bits(),
                "{case}: vector entry ({i}, {}) = {w} is not the conjugate of {u}",
                j + 1
            );
        }
        j += 2;
    }
}

/// Match `ours` to `theirs` as multisets (greedy nearest, each used once) and return the worst
/// |λ − μ| / (n·ε·scale·κ(λ)); fails past `C`·2.
#[track_caller]
fn match_sets(case: &str, ours: &[c64], kappa: &[f64], theirs: &[c64], scale: f64) -> f64 {
    let n = ours.len();
    assert_eq!(theirs.len(), n, "{case}: different counts");
    let mut used = vec![false; n];
    let mut worst = 0.0f64;
    // The best-conditioned first, so that a cluster's members do not take each other's match.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| kappa[a].total_cmp(&kappa[b]));
    for &j in &order {
        let l = ours[j];
        let (k, d) = (0..n)
            .filter(|&k| !used[k])
            .map(|k| (k, cabs(theirs[k] - l)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        used[k] = true;
        let bound = n as f64 * EPS * scale * kappa[j];
        let ratio = d / bound;
        assert!(
            ratio <= 2.0 * C,
            "{case}: λ_{j} = {l} vs faer's {} differs by {d:.3e}, bound 2·{C}·{bound:.3e} (κ = {:.3e})",
            theirs[k],
            kappa[j]
        );
        worst = worst.max(ratio);
    }
    worst
}

/// Our eigen checked against faer's and its residual; returns (worst value ratio, residual
/// ratio ‖AV − VΛ‖_F / (n ε ‖A‖_F ‖V‖_F)).
#[track_caller]
fn check_general(case: &str, a: &Mat<f64>) -> (f64, f64) {
    let n = a.nrows();
    let e = linalg::eigen(a).unwrap_or_else(|err| panic!("{case}: {err}"));
    assert_eq!(e.values.len(), n);
    check_conjugates(case, &e);
    for j in 0..n {
        let nv: f64 = (0..n)
            .map(|i| e.vectors[(i, j)].norm_sqr())
            .sum::<f64>()
            .sqrt();
        assert!(
            (nv - 1.0).abs() <= 4.0 * n as f64 * EPS,
            "{case}: ‖v_{j}‖ = {nv}"
        );
    }
    let na = frob(a);
    let (r, nv) = residual(a, &e);
    let res_ratio = if na == 0.0 {
        assert_eq!(r, 0.0);
        0.0
    } else {
        r / (n as f64 * EPS * na * nv)
    };
    assert!(
        res_ratio <= C,
        "{case}: ‖AV − VΛ‖_F = {r:.3e} > {C}·n·ε·‖A‖_F·‖V‖_F = {:.3e}",
        C * n as f64 * EPS * na * nv
    );
    let f = a.eigen().expect("faer's eigen");
    let theirs: Vec<c64> = (0..n).map(|j| f.S().column_vector()[j]).collect();
    let worst = match_sets(
        case,
        &e.values,
        &conditions(&e),
        &theirs,
        na.max(f64::MIN_POSITIVE),
    );
    (worst, res_ratio)
}

#[test]
fn random_general_matrices_match_faer_and_their_residuals() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_GENERAL);
    let (mut worst_val, mut worst_res) = (0.0f64, 0.0f64);
    for n in 1..=60 {
        for rep in 0..3 {
            let a = random_matrix(&mut rng, n);
            let (v, r) = check_general(&format!("random n = {n} #{rep}"), &a);
            worst_val = worst_val.max(v);
            worst_res = worst_res.max(r);
        }
    }
    eprintln!(
        "random 1..=60: worst |λ − λ_faer| / (n ε ‖A‖_F κ) = {worst_val:.3}, worst residual / (n ε ‖A‖_F ‖V‖_F) = {worst_res:.3}"
    );
}

/// The default model's scaled state matrix, built as the modal sum builds it
/// (`frf::modal_sum`): the free nodes, mass-scaled, velocities over Ω = √max K̃_ii.
fn default_state_matrix() -> Mat<f64> {
    let m = Model::los_alamos();
    let free = m.free_nodes();
    let (mass, k, c) = (m.masses(), m.stiffness(), m.damping());
    let sq: Vec<f64> = free.iter().map(|&i| mass[i].sqrt()).collect();
    let kt = |a: usize, b: usize| k[free[a]][free[b]] / (sq[a] * sq[b]);
    let ct = |a: usize, b: usize| c[free[a]][free[b]] / (sq[a] * sq[b]);
    let nf = free.len();
    let omega = (0..nf).map(|i| kt(i, i)).fold(0.0f64, f64::max).sqrt();
    slipsim::modal::scaled_state_matrix(nf, omega, kt, ct)
}

#[test]
fn default_model_state_matrix_matches_faer() {
    let a = default_state_matrix();
    let (v, r) = check_general("default state matrix", &a);
    eprintln!(
        "default state matrix ({0}×{0}): worst value ratio {v:.3}, residual ratio {r:.3}",
        a.nrows()
    );
    // A lightly damped structure: every mode a conjugate pair, all stable.
    let e = linalg::eigen(&a).unwrap();
    assert!(e.values.iter().all(|l| l.im != 0.0 && l.re < 0.0));
}

/// The bits of the default model's decomposition. A CPU, compiler flag or library change that
/// alters one bit of one eigenvalue or vector entry changes this digest.
const DEFAULT_DIGEST: &str = "54d5cca7f719b3d757255dbf59e488201886eb741432685ba615c183197d192b";

#[test]
fn default_model_decomposition_has_the_stored_bits() {
    let a = default_state_matrix();
    let e = linalg::eigen(&a).unwrap();
    let mut h = Sha256::new();
    for l in &e.values {
        h.update(l.re.to_bits().to_le_bytes());
        h.update(l.im.to_bits().to_le_bytes());
    }
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let v = e.vectors[(i, j)];
            h.update(v.re.to_bits().to_le_bytes());
            h.update(v.im.to_bits().to_le_bytes());
        }
    }
    let digest: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(
        digest, DEFAULT_DIGEST,
        "the default model's eigendecomposition changed bits"
    );
}

#[test]
fn triangular_matrix_has_its_diagonal_as_eigenvalues_bit_for_bit() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_GENERAL + 1);
    for n in [1, 2, 5, 17, 40] {
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            if i <= j {
                rng.random_range(-1.0..1.0)
            } else {
                0.0
            }
        });
        let e = linalg::eigen(&a).unwrap();
        for j in 0..n {
            assert_eq!(e.values[j], c64::new(a[(j, j)], 0.0), "n = {n}, λ_{j}");
        }
        check_general(&format!("triangular n = {n}"), &a);
    }
}

#[test]
fn zero_eigenvalue_is_found_with_its_vector() {
    // A random matrix with a zero last row is singular: one eigenvalue is 0, with left vector
    // e_n. (The drive path's state matrix has one too: the coil charge's.)
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_GENERAL + 2);
    for n in [2, 7, 30] {
        let mut a = random_matrix(&mut rng, n);
        for j in 0..n {
            a[(n - 1, j)] = 0.0;
        }
        let case = format!("zero last row n = {n}");
        check_general(&case, &a);
        let e = linalg::eigen(&a).unwrap();
        let kappa = conditions(&e);
        let (j, l) = e
            .values
            .iter()
            .enumerate()
            .min_by(|x, y| cabs(*x.1).total_cmp(&cabs(*y.1)))
            .unwrap();
        let bound = C * n as f64 * EPS * frob(&a) * kappa[j];
        assert!(
            cabs(*l) <= bound,
            "{case}: smallest |λ| = {:.3e} > {bound:.3e}",
            cabs(*l)
        );
    }
    // And the all-zero matrix.
    let z = Mat::<f64>::zeros(4, 4);
    let e = linalg::eigen(&z).unwrap();
    assert!(e.values.iter().all(|l| *l == c64::new(0.0, 0.0)));
}

#[test]
fn defective_matrix_gives_a_singular_vector_matrix_not_garbage() {
    // Jordan blocks: exact (already triangular), and hidden by a random orthogonal similarity.
    let jordan = |n: usize, l: f64| {
        Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                l
            } else if j == i + 1 {
                1.0
            } else {
                0.0
            }
        })
    };
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_GENERAL + 3);
    for n in [2, 3, 6] {
        let j = jordan(n, 2.0);
        let q = {
            // Q from the symmetric eigenvectors of a random symmetric matrix (orthonormal).
            let b = random_matrix(&mut rng, n);
            let s = Mat::<f64>::from_fn(n, n, |i, k| b[(i, k)] + b[(k, i)]);
            linalg::symmetric_eigen(&s).unwrap().vectors
        };
        let hidden = q.transpose() * &j * &q;
        for (what, a) in [("exact", j), ("hidden", hidden)] {
            let case = format!("Jordan block {what} n = {n}");
            let e = linalg::eigen(&a).unwrap_or_else(|err| panic!("{case}: {err}"));
            check_conjugates(&case, &e);
            // The eigenvalues are within the ε^(1/n) a Jordan block allows.
            for l in &e.values {
                let d = cabs(*l - c64::new(2.0, 0.0));
                assert!(
                    d <= 4.0 * slipsim::math::powf(n as f64 * EPS, 1.0 / n as f64),
                    "{case}: λ = {l}"
                );
            }
            // The residual is as small as for any matrix (backward stability does not need
            // distinct eigenvalues): each vector is an eigenvector of a nearby matrix...
            let (r, nv) = residual(&a, &e);
            let bound = C * n as f64 * EPS * frob(&a) * nv;
            assert!(r <= bound, "{case}: ‖AV − VΛ‖_F = {r:.3e} > {bound:.3e}");
            // ...but they are (nearly) parallel, and the result says so: σ_min(V) ≤ √2 times
            // `sigma_min_bound`. (V⁻¹V = I is no such test: for the exact Jordan block V is
            // triangular and its computed inverse satisfies it to rounding.)
            let kappa_v = conditions(&e).iter().fold(0.0f64, |m, k| m.max(*k));
            eprintln!(
                "{case}: sigma_min_bound = {:.3e}, max κ(λ) = {kappa_v:.3e}",
                e.sigma_min_bound
            );
            assert!(
                e.sigma_min_bound <= 1e-6,
                "{case}: sigma_min_bound = {:.3e} does not flag the dependent vectors",
                e.sigma_min_bound
            );
        }
    }
}

#[test]
fn repeated_but_not_defective_eigenvalues_keep_independent_vectors() {
    // diag(1, 1, 2, 2) hidden by an orthogonal similarity, and two identical oscillators.
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_GENERAL + 4);
    let n = 4;
    let b = random_matrix(&mut rng, n);
    let s = Mat::<f64>::from_fn(n, n, |i, k| b[(i, k)] + b[(k, i)]);
    let q = linalg::symmetric_eigen(&s).unwrap().vectors;
    let d = Mat::<f64>::from_fn(
        n,
        n,
        |i, k| if i == k { [1.0, 1.0, 2.0, 2.0][i] } else { 0.0 },
    );
    let osc = Mat::<f64>::from_fn(n, n, |i, k| match (i, k) {
        (0, 1) | (2, 3) => 1.0,
        (1, 0) | (3, 2) => -4.0,
        (1, 1) | (3, 3) => -0.1,
        _ => 0.0,
    });
    for (case, a) in [
        ("repeated real", q.transpose() * &d * &q),
        ("identical oscillators", q.transpose() * &osc * &q),
        ("identity", Mat::<f64>::identity(5, 5)),
    ] {
        check_general(case, &a);
        let e = linalg::eigen(&a).unwrap();
        let kappa = conditions(&e);
        let worst = kappa.iter().fold(0.0f64, |m, k| m.max(*k));
        eprintln!(
            "{case}: max κ(λ) = {worst:.3e}, sigma_min_bound = {:.3e}",
            e.sigma_min_bound
        );
        assert!(
            worst < 1e6,
            "{case}: κ up to {worst:.3e}: the vectors are not independent"
        );
        assert!(e.sigma_min_bound > 1e-6, "{case}: flagged as defective");
    }
}

#[test]
fn non_finite_and_non_square_input_are_errors() {
    let mut a = Mat::<f64>::identity(3, 3);
    a[(1, 2)] = f64::NAN;
    assert_eq!(
        linalg::eigen(&a).unwrap_err(),
        LinalgError::NotFinite { row: 1, col: 2 }
    );
    let r = Mat::<f64>::zeros(2, 3);
    assert!(matches!(
        linalg::eigen(&r),
        Err(LinalgError::NotSquare { rows: 2, cols: 3 })
    ));
    assert!(matches!(
        linalg::symmetric_eigen(&r),
        Err(LinalgError::NotSquare { .. })
    ));
    let e = linalg::eigen(&Mat::<f64>::zeros(0, 0)).unwrap();
    assert!(e.values.is_empty());
}

fn random_complex(rng: &mut ChaCha20Rng, n: usize) -> Mat<c64> {
    Mat::<c64>::from_fn(n, n, |_, _| {
        c64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
    })
}

fn cfrob(a: &Mat<c64>) -> f64 {
    let mut s = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s += a[(i, j)].norm_sqr();
        }
    }
    s.sqrt()
}

/// The slow twin: Gauss–Jordan elimination with complete pivoting, textbook form.
fn naive_solve(a: &Mat<c64>, b: &[c64]) -> Vec<c64> {
    let n = b.len();
    let mut m: Vec<Vec<c64>> = (0..n)
        .map(|i| (0..n).map(|j| a[(i, j)]).chain([b[i]]).collect())
        .collect();
    let mut col_of: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let (mut pi, mut pj, mut best) = (k, k, -1.0);
        for i in k..n {
            for j in k..n {
                if m[i][j].norm_sqr() > best {
                    (pi, pj, best) = (i, j, m[i][j].norm_sqr());
                }
            }
        }
        m.swap(k, pi);
        for row in m.iter_mut() {
            row.swap(k, pj);
        }
        col_of.swap(k, pj);
        let p = m[k][k];
        for v in m[k].iter_mut() {
            *v /= p;
        }
        for i in 0..n {
            if i != k {
                let f = m[i][k];
                for j in 0..=n {
                    let t = m[k][j];
                    m[i][j] -= f * t;
                }
            }
        }
    }
    let mut x = vec![c64::new(0.0, 0.0); n];
    for k in 0..n {
        x[col_of[k]] = m[k][n];
    }
    x
}

#[test]
fn complex_lu_inverse_and_solve() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_LU);
    let (mut worst_inv, mut worst_solve) = (0.0f64, 0.0f64);
    for n in 1..=40 {
        let a = random_complex(&mut rng, n);
        let lu = ComplexLu::factor(&a).unwrap();
        let inv = lu.inverse();
        let prod = &a * &inv;
        let dev = cfrob(&(prod - Mat::<c64>::identity(n, n)));
        let bound = n as f64 * EPS * cfrob(&a) * cfrob(&inv);
        assert!(
            dev <= C * bound,
            "n = {n}: ‖A A⁻¹ − I‖_F = {dev:.3e} > {C}·{bound:.3e}"
        );
        worst_inv = worst_inv.max(dev / bound);
        let b: Vec<c64> = (0..n)
            .map(|_| c64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)))
            .collect();
        let x = lu.solve(&b);
        let y = naive_solve(&a, &b);
        let xn: f64 = x.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
        let diff: f64 = x
            .iter()
            .zip(&y)
            .map(|(p, q)| (p - q).norm_sqr())
            .sum::<f64>()
            .sqrt();
        // Both solve to backward error n ε ‖A‖: they differ by up to κ(A) times that.
        let kappa = cfrob(&a) * cfrob(&inv);
        let bound = n as f64 * EPS * kappa * xn;
        assert!(
            diff <= 2.0 * C * bound,
            "n = {n}: |x − x_naive| = {diff:.3e} > 2·{C}·{bound:.3e}"
        );
        worst_solve = worst_solve.max(diff / bound);
        let mut xi = b.clone();
        lu.solve_in_place(&mut xi);
        assert_eq!(xi, x, "n = {n}: solve_in_place differs from solve");
    }
    eprintln!(
        "LU 1..=40: worst ‖AA⁻¹ − I‖_F / (n ε ‖A‖‖A⁻¹‖) = {worst_inv:.3}, worst |x − x_naive| / (n ε κ ‖x‖) = {worst_solve:.3}"
    );
}

#[test]
fn complex_lu_reports_a_zero_pivot() {
    let mut a = Mat::<c64>::identity(3, 3);
    for j in 0..3 {
        a[(2, j)] = a[(0, j)] + a[(1, j)];
    }
    assert!(matches!(
        ComplexLu::factor(&a),
        Err(LinalgError::Singular { column: 2 })
    ));
}

fn random_symmetric(rng: &mut ChaCha20Rng, n: usize) -> Mat<f64> {
    let b = random_matrix(rng, n);
    Mat::<f64>::from_fn(n, n, |i, j| b[(i, j)] + b[(j, i)])
}

/// Our symmetric eigen against the Jacobi twin; returns (worst value error / (n ε ‖A‖_F),
/// worst ‖QᵀQ − I‖_F / (n ε), worst residual ‖AQ − QΛ‖_F / (n ε ‖A‖_F)).
#[track_caller]
fn check_symmetric(case: &str, a: &Mat<f64>) -> (f64, f64, f64) {
    let n = a.nrows();
    let e = linalg::symmetric_eigen(a).unwrap_or_else(|err| panic!("{case}: {err}"));
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| a[(i, j)]).collect())
        .collect();
    let (jv, _) = slipsim::modal::jacobi::symmetric_eigen(&rows);
    let na = frob(a).max(f64::MIN_POSITIVE);
    let scale = n as f64 * EPS * na;
    let mut wv = 0.0f64;
    for j in 0..n {
        if j > 0 {
            assert!(
                e.values[j] >= e.values[j - 1],
                "{case}: not ascending at {j}"
            );
        }
        let d = (e.values[j] - jv[j]).abs();
        assert!(
            d <= 2.0 * C * scale,
            "{case}: λ_{j} = {} vs Jacobi {} ({d:.3e})",
            e.values[j],
            jv[j]
        );
        wv = wv.max(d / scale);
    }
    let q = &e.vectors;
    let qtq = q.transpose() * q;
    let orth = frob(&(qtq - Mat::<f64>::identity(n, n)));
    assert!(
        orth <= C * n as f64 * EPS,
        "{case}: ‖QᵀQ − I‖_F = {orth:.3e}"
    );
    let lam = Mat::<f64>::from_fn(n, n, |i, j| if i == j { e.values[i] } else { 0.0 });
    let res = frob(&(a * q - q * &lam));
    assert!(
        res <= C * scale,
        "{case}: ‖AQ − QΛ‖_F = {res:.3e} > {C}·{scale:.3e}"
    );
    for j in 0..n {
        let imax = (0..n)
            .max_by(|&x, &y| q[(x, j)].abs().total_cmp(&q[(y, j)].abs()).then(y.cmp(&x)))
            .unwrap();
        assert!(
            q[(imax, j)] > 0.0,
            "{case}: vector {j}'s largest entry is negative"
        );
    }
    (wv, orth / (n as f64 * EPS), res / scale)
}

#[test]
fn symmetric_eigen_matches_jacobi() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_SYMMETRIC);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for n in 1..=60 {
        let a = random_symmetric(&mut rng, n);
        let w = check_symmetric(&format!("random symmetric n = {n}"), &a);
        worst = (worst.0.max(w.0), worst.1.max(w.1), worst.2.max(w.2));
    }
    eprintln!(
        "symmetric 1..=60: worst |λ − λ_jacobi| / (n ε ‖A‖_F) = {:.3}, ‖QᵀQ − I‖_F / (n ε) = {:.3}, residual / (n ε ‖A‖_F) = {:.3}",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn symmetric_eigen_of_the_default_model_and_of_repeated_eigenvalues() {
    let m = Model::los_alamos();
    let (mass, k) = (m.masses(), m.stiffness());
    let n = mass.len();
    let a = Mat::<f64>::from_fn(n, n, |i, j| k[i][j] / (mass[i].sqrt() * mass[j].sqrt()));
    let w = check_symmetric("default M^-½ K M^-½", &a);
    eprintln!(
        "default model: value ratio {:.3}, orthogonality {:.3}, residual {:.3}",
        w.0, w.1, w.2
    );
    check_symmetric("identity", &Mat::<f64>::identity(6, 6));
    check_symmetric("zero", &Mat::<f64>::zeros(3, 3));
    // A double eigenvalue hidden by a similarity, and a tridiagonal with a zero diagonal.
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_SYMMETRIC + 1);
    let q = linalg::symmetric_eigen(&random_symmetric(&mut rng, 5))
        .unwrap()
        .vectors;
    let d = Mat::<f64>::from_fn(5, 5, |i, j| {
        if i == j {
            [3.0, 3.0, -1.0, 0.0, 3.0][i]
        } else {
            0.0
        }
    });
    check_symmetric("triple eigenvalue", &(q.transpose() * &d * &q));
    let t = Mat::<f64>::from_fn(8, 8, |i, j| if i.abs_diff(j) == 1 { 1.0 } else { 0.0 });
    check_symmetric("zero-diagonal tridiagonal", &t);
}

#[test]
fn symmetric_eigen_reads_only_the_lower_triangle() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED_SYMMETRIC + 2);
    let a = random_symmetric(&mut rng, 12);
    let mut b = a.clone();
    for j in 0..12 {
        for i in 0..j {
            b[(i, j)] = 99.0;
        }
    }
    let (ea, eb) = (
        linalg::symmetric_eigen(&a).unwrap(),
        linalg::symmetric_eigen(&b).unwrap(),
    );
    assert_eq!(ea.values, eb.values);
    assert_eq!(ea.vectors, eb.vectors);
}
