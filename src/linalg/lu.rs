//! Complex LU with partial pivoting, P A = L U: solves and the inverse.
//!
//! Column k's pivot is the entry of largest |Re| + |Im| on or below the diagonal (the first of
//! equals); the elimination is right-looking by columns (each update a contiguous complex
//! axpy), divisions by Smith's method. An exactly zero pivot is [`LinalgError::Singular`]; a
//! merely ill-conditioned matrix factors, and callers check their residuals.

use faer::{Mat, c64};

use super::kernels::{LinalgError, cdiv};

/// The factors of P A = L U (L unit lower, U upper, both in one column-major array).
#[derive(Debug, Clone)]
pub struct ComplexLu {
    n: usize,
    re: Vec<f64>,
    im: Vec<f64>,
    /// Row i of P A is row `perm[i]` of A.
    perm: Vec<usize>,
}

impl ComplexLu {
    /// Factor the square matrix `a`.
    ///
    /// # Errors
    /// [`LinalgError::NotSquare`], [`LinalgError::NotFinite`], [`LinalgError::Singular`] for an
    /// exactly zero pivot.
    pub fn factor(a: &Mat<c64>) -> Result<ComplexLu, LinalgError> {
        let (rows, cols) = (a.nrows(), a.ncols());
        if rows != cols {
            return Err(LinalgError::NotSquare { rows, cols });
        }
        let n = rows;
        let mut re = Vec::with_capacity(n * n);
        let mut im = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let v = a[(i, j)];
                if !(v.re.is_finite() && v.im.is_finite()) {
                    return Err(LinalgError::NotFinite { row: i, col: j });
                }
                re.push(v.re);
                im.push(v.im);
            }
        }
        let mut perm: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let mut p = k;
            let mut best = -1.0;
            for i in k..n {
                let m = re[i + k * n].abs() + im[i + k * n].abs();
                if m > best {
                    best = m;
                    p = i;
                }
            }
            if best == 0.0 {
                return Err(LinalgError::Singular { column: k });
            }
            if p != k {
                perm.swap(p, k);
                for j in 0..n {
                    re.swap(p + j * n, k + j * n);
                    im.swap(p + j * n, k + j * n);
                }
            }
            let (pr, pi) = (re[k + k * n], im[k + k * n]);
            for i in k + 1..n {
                (re[i + k * n], im[i + k * n]) = cdiv(re[i + k * n], im[i + k * n], pr, pi);
            }
            let (lre, rest_re) = re.split_at_mut((k + 1) * n);
            let (lim, rest_im) = im.split_at_mut((k + 1) * n);
            let (lcol_re, lcol_im) = (&lre[k * n + k + 1..], &lim[k * n + k + 1..]);
            for jj in 0..n - k - 1 {
                let cr = &mut rest_re[jj * n..(jj + 1) * n];
                let ci = &mut rest_im[jj * n..(jj + 1) * n];
                let (ur, ui) = (cr[k], ci[k]);
                if ur == 0.0 && ui == 0.0 {
                    continue;
                }
                for (t, (lr, li)) in lcol_re.iter().zip(lcol_im).enumerate() {
                    let i = k + 1 + t;
                    cr[i] -= lr * ur - li * ui;
                    ci[i] -= lr * ui + li * ur;
                }
            }
        }
        Ok(ComplexLu { n, re, im, perm })
    }

    /// The order of the factored matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Solve A x = b in place (`b` of length n).
    ///
    /// # Panics
    /// If `b.len()` is not n.
    pub fn solve_in_place(&self, b: &mut [c64]) {
        let n = self.n;
        assert_eq!(b.len(), n, "right-hand side of the wrong length");
        let mut xr: Vec<f64> = self.perm.iter().map(|&p| b[p].re).collect();
        let mut xi: Vec<f64> = self.perm.iter().map(|&p| b[p].im).collect();
        self.substitute(&mut xr, &mut xi, 0);
        for (bi, (r, i)) in b.iter_mut().zip(xr.iter().zip(&xi)) {
            *bi = c64::new(*r, *i);
        }
    }

    /// The solution x of A x = b.
    ///
    /// # Panics
    /// If `b.len()` is not n.
    pub fn solve(&self, b: &[c64]) -> Vec<c64> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x);
        x
    }

    /// A⁻¹, column by column (the forward substitution of e_j starting at its 1).
    pub fn inverse(&self) -> Mat<c64> {
        let n = self.n;
        let mut inv = Mat::<c64>::zeros(n, n);
        let mut xr = vec![0.0; n];
        let mut xi = vec![0.0; n];
        for j in 0..n {
            xr.fill(0.0);
            xi.fill(0.0);
            // (P e_j)_i = 1 where perm[i] = j.
            let start = self.perm.iter().position(|&p| p == j).unwrap_or(0);
            xr[start] = 1.0;
            self.substitute(&mut xr, &mut xi, start);
            for i in 0..n {
                inv[(i, j)] = c64::new(xr[i], xi[i]);
            }
        }
        inv
    }

    /// L y = P b (entries of P b before `start` zero), then U x = y, in place.
    fn substitute(&self, xr: &mut [f64], xi: &mut [f64], start: usize) {
        let n = self.n;
        let (re, im) = (&self.re, &self.im);
        for k in start..n {
            let (yr, yi) = (xr[k], xi[k]);
            if yr == 0.0 && yi == 0.0 {
                continue;
            }
            for i in k + 1..n {
                let (lr, li) = (re[i + k * n], im[i + k * n]);
                xr[i] -= lr * yr - li * yi;
                xi[i] -= lr * yi + li * yr;
            }
        }
        for k in (0..n).rev() {
            let (x_r, x_i) = cdiv(xr[k], xi[k], re[k + k * n], im[k + k * n]);
            xr[k] = x_r;
            xi[k] = x_i;
            for i in 0..k {
                let (ur, ui) = (re[i + k * n], im[i + k * n]);
                xr[i] -= ur * x_r - ui * x_i;
                xi[i] -= ur * x_i + ui * x_r;
            }
        }
    }
}
