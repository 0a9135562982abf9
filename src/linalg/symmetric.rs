//! Eigenvalues and orthonormal eigenvectors of a real symmetric matrix (its lower triangle).
//!
//! Householder reduction to tridiagonal form T = Qᵀ A Q (Q accumulated backwards), then the
//! implicit symmetric QR iteration with Wilkinson's shift (the eigenvalue of T's trailing 2 × 2
//! nearer its last entry), chasing the bulge with plane rotations that are accumulated into Q;
//! an off-diagonal entry deflates when |e_k| ≤ ε (|d_k| + |d_{k+1}|) (ε‖T‖₁ where both are
//! zero). Past 30·max(10, n) iterations in all the solver gives up. O(n³): about 4n³/3 for the
//! reduction and its Q, 3n³ for the rotations.
//!
//! The slow twin is the cyclic Jacobi of [`crate::modal::jacobi`].

use faer::Mat;

use super::kernels::{EPS, LinalgError, accumulate_reflectors, householder, hypot};

/// Eigenvalues (ascending) and orthonormal eigenvectors (columns, same order) of a symmetric
/// matrix; each vector's largest-magnitude entry (the first of equals) is positive.
#[derive(Debug, Clone)]
pub struct SymmetricEigen {
    /// The eigenvalues, ascending.
    pub values: Vec<f64>,
    /// The eigenvectors, columns in the order of `values`.
    pub vectors: Mat<f64>,
}

/// The eigendecomposition of the symmetric matrix whose lower triangle is that of `a` (the
/// strict upper triangle is not read).
///
/// # Errors
/// [`LinalgError::NotSquare`], [`LinalgError::NotFinite`] for a NaN or infinite entry of the
/// lower triangle, [`LinalgError::NoConvergence`] at the iteration cap.
pub fn symmetric_eigen(a: &Mat<f64>) -> Result<SymmetricEigen, LinalgError> {
    let (rows, cols) = (a.nrows(), a.ncols());
    if rows != cols {
        return Err(LinalgError::NotSquare { rows, cols });
    }
    let n = rows;
    let mut w = vec![0.0; n * n];
    for j in 0..n {
        for i in j..n {
            let v = a[(i, j)];
            if !v.is_finite() {
                return Err(LinalgError::NotFinite { row: i, col: j });
            }
            w[i + j * n] = v;
            w[j + i * n] = v;
        }
    }
    let (mut d, mut e, taus) = tridiagonalize(n, &mut w);
    let mut q = accumulate_reflectors(n, &w, &taus);
    drop(w);
    implicit_qr(n, &mut d, &mut e, &mut q)?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| d[i].total_cmp(&d[j]));
    let values = order.iter().map(|&i| d[i]).collect();
    let mut vectors = Mat::<f64>::zeros(n, n);
    for (c, &src) in order.iter().enumerate() {
        let col = &q[src * n..(src + 1) * n];
        let mut imax = 0;
        for (i, v) in col.iter().enumerate() {
            if v.abs() > col[imax].abs() {
                imax = i;
            }
        }
        let s = if col.get(imax).is_some_and(|&v| v < 0.0) {
            -1.0
        } else {
            1.0
        };
        for (r, v) in col.iter().enumerate() {
            vectors[(r, c)] = s * v;
        }
    }
    Ok(SymmetricEigen { values, vectors })
}

/// Reduce the full symmetric `w` (column-major) to tridiagonal form: returns the diagonal, the
/// subdiagonal and the reflectors' τ; their vectors are left below the subdiagonal of `w`.
fn tridiagonalize(n: usize, w: &mut [f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut e = vec![0.0; n.saturating_sub(1)];
    let mut taus = Vec::with_capacity(n.saturating_sub(2));
    let mut v = vec![0.0; n];
    let mut p = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        let m = n - k - 1;
        let (tau, beta) = householder(&mut w[k * n + k + 1..k * n + n]);
        taus.push(tau);
        e[k] = beta;
        if tau == 0.0 {
            continue;
        }
        v[0] = 1.0;
        v[1..m].copy_from_slice(&w[k * n + k + 2..k * n + n]);
        // B ← (I − τvvᵀ) B (I − τvvᵀ) = B − v qᵀ − q vᵀ on the trailing m × m block B, with
        // p = τ B v and q = p − (τ/2)(pᵀv) v.
        p[..m].fill(0.0);
        for jj in 0..m {
            let vj = v[jj];
            let col = &w[(k + 1 + jj) * n + k + 1..(k + 2 + jj) * n];
            for i in 0..m {
                p[i] += col[i] * vj;
            }
        }
        let mut pv = 0.0;
        for i in 0..m {
            p[i] *= tau;
            pv += p[i] * v[i];
        }
        let half = 0.5 * tau * pv;
        for i in 0..m {
            p[i] -= half * v[i];
        }
        for jj in 0..m {
            let (vj, qj) = (v[jj], p[jj]);
            let col = &mut w[(k + 1 + jj) * n + k + 1..(k + 2 + jj) * n];
            for i in 0..m {
                // v_i q_j + q_i v_j: the same two products in both triangles, so B stays
                // exactly symmetric.
                col[i] -= v[i] * qj + p[i] * vj;
            }
        }
    }
    if n >= 2 {
        e[n - 2] = w[n - 1 + (n - 2) * n];
    }
    let d = (0..n).map(|i| w[i + i * n]).collect();
    (d, e, taus)
}

/// The implicit QR iteration on the tridiagonal (d, e), rotations accumulated into the columns
/// of `q`; d ends as the eigenvalues (unsorted).
fn implicit_qr(n: usize, d: &mut [f64], e: &mut [f64], q: &mut [f64]) -> Result<(), LinalgError> {
    if n < 2 {
        return Ok(());
    }
    let norm: f64 =
        d.iter().map(|x| x.abs()).sum::<f64>() + 2.0 * e.iter().map(|x| x.abs()).sum::<f64>();
    let small = |d: &[f64], e: &[f64], k: usize| {
        let mut tst = d[k].abs() + d[k + 1].abs();
        if tst == 0.0 {
            tst = norm;
        }
        e[k].abs() <= EPS * tst || e[k].abs() < f64::MIN_POSITIVE
    };
    let cap = 30 * n.max(10);
    let mut total = 0;
    let mut hi = n - 1;
    while hi > 0 {
        if small(d, e, hi - 1) {
            e[hi - 1] = 0.0;
            hi -= 1;
            continue;
        }
        let mut l = hi - 1;
        while l > 0 {
            if small(d, e, l - 1) {
                e[l - 1] = 0.0;
                break;
            }
            l -= 1;
        }
        if total >= cap {
            return Err(LinalgError::NoConvergence {
                iterations: total,
                remaining: hi + 1,
            });
        }
        total += 1;
        // Wilkinson's shift: the eigenvalue of [[d_{hi−1}, b], [b, d_hi]] nearer d_hi.
        let b = e[hi - 1];
        let delta = 0.5 * (d[hi - 1] - d[hi]);
        let den = delta + if delta < 0.0 { -1.0 } else { 1.0 } * hypot(delta, b);
        let mu = d[hi] - b * (b / den);
        let mut x = d[l] - mu;
        let mut z = e[l];
        for k in l..hi {
            // R = [[c, s], [−s, c]] on rows k, k+1 with R (x, z)ᵀ = (r, 0)ᵀ; T ← R T Rᵀ.
            let r = hypot(x, z);
            let (c, s) = if r == 0.0 { (1.0, 0.0) } else { (x / r, z / r) };
            if k > l {
                e[k - 1] = r;
            }
            let (a, bk, dd) = (d[k], e[k], d[k + 1]);
            let (cc, ss, cs) = (c * c, s * s, c * s);
            d[k] = cc * a + 2.0 * cs * bk + ss * dd;
            d[k + 1] = ss * a - 2.0 * cs * bk + cc * dd;
            e[k] = cs * (dd - a) + (cc - ss) * bk;
            if k + 1 < hi {
                x = e[k];
                z = s * e[k + 1];
                e[k + 1] *= c;
            }
            // Q ← Q Rᵀ on columns k, k+1.
            let (left, right) = q.split_at_mut((k + 1) * n);
            let qk = &mut left[k * n..];
            let qk1 = &mut right[..n];
            for i in 0..n {
                let (u, w) = (qk[i], qk1[i]);
                qk[i] = c * u + s * w;
                qk1[i] = -s * u + c * w;
            }
        }
    }
    Ok(())
}
