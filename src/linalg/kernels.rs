//! What the decompositions share, under the folder's contract (see [`super`]): their error,
//! the overflow-safe 2-norm and [`hypot`], Householder reflectors and their accumulation,
//! Smith's complex division, and the column-major copy of a square matrix.

/// Failures of the dense decompositions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// The matrix is not square.
    #[error("the matrix is {rows}×{cols}, not square")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("entry ({row}, {col}) is not finite")]
    NotFinite {
        /// Row of the first such entry (column-major order).
        row: usize,
        /// Its column.
        col: usize,
    },
    /// The QR iteration did not converge within its cap.
    #[error(
        "the QR iteration did not converge in {iterations} iterations ({remaining} eigenvalues left)"
    )]
    NoConvergence {
        /// Iterations spent.
        iterations: usize,
        /// Eigenvalues not yet deflated.
        remaining: usize,
    },
    /// LU met an exactly zero pivot.
    #[error("the matrix is singular (zero pivot in column {column})")]
    Singular {
        /// The column whose pivot is zero.
        column: usize,
    },
}

/// Unit roundoff's double, 2⁻⁵².
pub(crate) const EPS: f64 = f64::EPSILON;

/// √(a² + b²) without overflow or harmful underflow: the larger magnitude times √(1 + r²), r the
/// ratio of the smaller to it. Plain arithmetic and `sqrt` (not the platform's `hypot`).
pub fn hypot(a: f64, b: f64) -> f64 {
    let (x, y) = (a.abs(), b.abs());
    let (big, small) = if x >= y { (x, y) } else { (y, x) };
    if big == 0.0 || big.is_infinite() {
        return big;
    }
    let r = small / big;
    big * (1.0 + r * r).sqrt()
}

/// The 2-norm of `x`, scaled by its largest magnitude against overflow and underflow.
pub(crate) fn norm2(x: &[f64]) -> f64 {
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let mut sum = 0.0;
    for v in x {
        let t = v / scale;
        sum += t * t;
    }
    scale * sum.sqrt()
}

/// A Householder reflector I − τ v vᵀ with v₀ = 1 that maps `x` onto β e₁: returns (τ, β) and
/// overwrites x[1..] with v[1..]. τ = 0 (the identity) when x[1..] is already zero.
pub(crate) fn householder(x: &mut [f64]) -> (f64, f64) {
    let x0 = x[0];
    let tail = norm2(&x[1..]);
    if tail == 0.0 {
        return (0.0, x0);
    }
    let norm = hypot(x0, tail);
    let beta = if x0 >= 0.0 { -norm } else { norm };
    let tau = (beta - x0) / beta;
    let inv = 1.0 / (x0 - beta);
    for v in &mut x[1..] {
        *v *= inv;
    }
    (tau, beta)
}

/// Complex division (a_re + i a_im) / (b_re + i b_im) by Smith's method (no overflow of the
/// squared magnitude); plain arithmetic.
pub(crate) fn cdiv(ar: f64, ai: f64, br: f64, bi: f64) -> (f64, f64) {
    if br.abs() >= bi.abs() {
        let r = bi / br;
        let d = br + bi * r;
        ((ar + ai * r) / d, (ai - ar * r) / d)
    } else {
        let r = br / bi;
        let d = bi + br * r;
        ((ar * r + ai) / d, (ai * r - ar) / d)
    }
}

/// The orthogonal factor Q = P₀ P₁ ⋯ P_{n−3} of a Householder reduction stored as the
/// reductions of Hessenberg and tridiagonal form leave it: reflector k acts on rows k+1..n, its
/// vector's tail (after the implicit 1) in rows k+2..n of column k of `store` (column-major,
/// n × n), its τ in `taus[k]`. Accumulated backwards, so that each reflector meets the identity
/// outside its trailing block (4n³/3 flops). Column-major n × n.
pub(crate) fn accumulate_reflectors(n: usize, store: &[f64], taus: &[f64]) -> Vec<f64> {
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i + i * n] = 1.0;
    }
    let mut v = vec![0.0; n];
    for k in (0..taus.len()).rev() {
        let tau = taus[k];
        if tau == 0.0 {
            continue;
        }
        let m = n - k - 1;
        v[0] = 1.0;
        v[1..m].copy_from_slice(&store[k * n + k + 2..k * n + n]);
        reflect_from_left(&mut q, n, k, &v[..m], tau);
    }
    q
}

/// A ← (I − τvvᵀ) A on rows k+1..n of columns k+1..n of the column-major n × n `a`, `v` the
/// reflector's n − k − 1 components: per column, the dot product in row order, then the update.
pub(crate) fn reflect_from_left(a: &mut [f64], n: usize, k: usize, v: &[f64], tau: f64) {
    let m = n - k - 1;
    for j in k + 1..n {
        let col = &mut a[j * n + k + 1..j * n + n];
        let mut s = 0.0;
        for i in 0..m {
            s += v[i] * col[i];
        }
        let ts = tau * s;
        for i in 0..m {
            col[i] -= ts * v[i];
        }
    }
}

/// Copy a faer matrix into a column-major vector, checking that it is square and finite.
pub(crate) fn square_colmajor(a: &faer::Mat<f64>) -> Result<(usize, Vec<f64>), LinalgError> {
    let (rows, cols) = (a.nrows(), a.ncols());
    if rows != cols {
        return Err(LinalgError::NotSquare { rows, cols });
    }
    let mut out = Vec::with_capacity(rows * cols);
    for j in 0..cols {
        for i in 0..rows {
            let v = a[(i, j)];
            if !v.is_finite() {
                return Err(LinalgError::NotFinite { row: i, col: j });
            }
            out.push(v);
        }
    }
    Ok((rows, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hypot_avoids_overflow_and_is_exact_on_pythagorean_triples() {
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(hypot(-5.0, 12.0), 13.0);
        assert_eq!(hypot(0.0, 0.0), 0.0);
        let big = 1e300;
        assert!((hypot(big, big) / (big * 2f64.sqrt()) - 1.0).abs() < 4.0 * EPS);
        let tiny = 1e-300;
        assert!((hypot(tiny, tiny) / (tiny * 2f64.sqrt()) - 1.0).abs() < 4.0 * EPS);
    }

    #[test]
    fn householder_maps_onto_e1() {
        let x = [3.0, 1.0, -2.0, 0.5];
        let mut v = x;
        let (tau, beta) = householder(&mut v);
        v[0] = 1.0;
        let s: f64 = v.iter().zip(&x).map(|(a, b)| a * b).sum();
        let y: Vec<f64> = x.iter().zip(&v).map(|(xi, vi)| xi - tau * s * vi).collect();
        assert!((y[0] - beta).abs() < 8.0 * EPS * beta.abs());
        for (i, yi) in y.iter().enumerate().skip(1) {
            assert!(yi.abs() < 8.0 * EPS * beta.abs(), "entry {i}: {yi}");
        }
        assert!((beta.abs() - norm2(&x)).abs() < 4.0 * EPS * beta.abs());
    }

    #[test]
    fn smith_division() {
        let (re, im) = cdiv(1.0, 2.0, 3.0, -4.0); // (1 + 2i)/(3 − 4i) = (−5 + 10i)/25
        assert!((re + 0.2).abs() < 4.0 * EPS && (im - 0.4).abs() < 4.0 * EPS);
        let (re, im) = cdiv(1e300, 1e300, 1e300, 1e300);
        assert!((re - 1.0).abs() < 4.0 * EPS && im.abs() < 4.0 * EPS);
    }
}
