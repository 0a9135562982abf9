//! Eigenvalues and right eigenvectors of a real general matrix A (n × n).
//!
//! Three stages, each O(n³):
//! 1. Householder reduction to upper Hessenberg form, H = Qᵀ A Q, with Q accumulated.
//! 2. Francis's implicit double-shift QR on H to the real Schur form T = Zᵀ A Z (Z = Q·(the
//!    QR's rotations)): the shifts are the eigenvalues of the trailing 2 × 2 of the active
//!    block, a subdiagonal deflates when |h_{k,k−1}| ≤ ε (|h_{k−1,k−1}| + |h_kk|) (ε‖H‖₁ where
//!    both are zero), a block stalled for 10 and 20 iterations gets an exceptional shift, and
//!    past 30·max(10, n) iterations in all the solver gives up with
//!    [`LinalgError::NoConvergence`]. Each 2 × 2 block left is rotated to standard form: upper
//!    triangular when its eigenvalues are real, equal diagonal entries p and off-diagonal
//!    entries of opposite signs when they are the pair p ± iq, q = √|t₁₂ t₂₁|.
//! 3. Eigenvectors by back-substitution on T − λI (a pivot below ε‖T‖₁ is replaced by it, as a
//!    repeated eigenvalue needs), complex for a 2 × 2 block, mapped back as v = Z x and scaled
//!    to unit 2-norm. The partner λ̄ of a pair gets the exact conjugate of λ's vector.
//!
//! A defective A (a Jordan block) still gives eigenvalues and AV ≈ VΛ to rounding, but the
//! vectors of the repeated eigenvalue come out (nearly) parallel: V is then singular to working
//! precision, which [`super::lu::ComplexLu`] or the callers' checks of V⁻¹V = I report.

use faer::{Mat, c64};

use super::kernels::{
    EPS, LinalgError, accumulate_reflectors, cdiv, householder, hypot, norm2, reflect_from_left,
    square_colmajor,
};

/// Eigenvalues and right eigenvectors of a real matrix: A·vectors[:, j] = values[j]·vectors[:, j].
#[derive(Debug, Clone)]
pub struct Eigen {
    /// The eigenvalues, in the order of the real Schur form's diagonal (a complex pair in two
    /// consecutive places, Im λ > 0 first, exact conjugates).
    pub values: Vec<c64>,
    /// The eigenvectors (columns, unit 2-norm), in the order of `values`.
    pub vectors: Mat<c64>,
    /// A cheap upper bound of the smallest singular value of `vectors` (up to a factor √2),
    /// so 1/this is a lower bound of κ₂(V): near ε for a defective A, whose vectors come out
    /// parallel; O(1) for well separated eigenvalues (∞ for n = 0). The Schur-basis vectors X
    /// (V = Z X) are block upper triangular with unit columns, and σ_min of a block-triangular
    /// matrix is at most that of each diagonal block: |x_kk| for a real eigenvalue, the smaller
    /// singular value of [Re y, Im y] (y the block's part of x) for a pair.
    pub sigma_min_bound: f64,
}

/// The eigendecomposition of the real square matrix `a` (see the module doc).
///
/// # Errors
/// [`LinalgError::NotSquare`], [`LinalgError::NotFinite`] for a NaN or infinite entry,
/// [`LinalgError::NoConvergence`] when the QR iteration reaches its cap.
pub fn eigen(a: &Mat<f64>) -> Result<Eigen, LinalgError> {
    let (n, mut h) = square_colmajor(a)?;
    let taus = hessenberg(n, &mut h);
    let mut z = accumulate_reflectors(n, &h, &taus);
    for j in 0..n {
        for i in j + 2..n {
            h[i + j * n] = 0.0;
        }
    }
    let (wr, wi) = schur(n, &mut h, &mut z)?;
    let (values, vectors, sigma_min_bound) = vectors(n, &h, &z, &wr, &wi);
    Ok(Eigen {
        values,
        vectors,
        sigma_min_bound,
    })
}

/// Reduce `h` (column-major n × n) to upper Hessenberg form in place; the reflectors' vectors
/// are left below the subdiagonal, their τ returned.
fn hessenberg(n: usize, h: &mut [f64]) -> Vec<f64> {
    let mut taus = Vec::with_capacity(n.saturating_sub(2));
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        let m = n - k - 1;
        let (tau, beta) = householder(&mut h[k * n + k + 1..k * n + n]);
        taus.push(tau);
        if tau == 0.0 {
            continue;
        }
        v[0] = 1.0;
        v[1..m].copy_from_slice(&h[k * n + k + 2..k * n + n]);
        h[k * n + k + 1] = beta;
        // From the left on rows k+1..n of columns k+1..n: H ← (I − τvvᵀ) H.
        reflect_from_left(h, n, k, &v[..m], tau);
        // From the right on columns k+1..n, every row: H ← H (I − τvvᵀ).
        w.fill(0.0);
        for (jj, &vj) in v[..m].iter().enumerate() {
            let col = &h[(k + 1 + jj) * n..(k + 2 + jj) * n];
            for i in 0..n {
                w[i] += vj * col[i];
            }
        }
        for (jj, &vj) in v[..m].iter().enumerate() {
            let tv = tau * vj;
            let col = &mut h[(k + 1 + jj) * n..(k + 2 + jj) * n];
            for i in 0..n {
                col[i] -= tv * w[i];
            }
        }
    }
    taus
}

/// The sign of `x` as ±1 (+1 for ±0).
fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}

/// A 2 × 2 block [[a, b], [c, d]] in standard form and the rotation R = [[cs, −sn], [sn, cs]]
/// with Rᵀ [[a, b], [c, d]] R = the result: upper triangular (c = 0) for real eigenvalues; for a
/// complex pair a = d and b·c < 0.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Standard {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    cs: f64,
    sn: f64,
}

fn standardize(a: f64, b: f64, c: f64, d: f64) -> Standard {
    let done = |a, b, c, d, cs, sn| Standard { a, b, c, d, cs, sn };
    if c == 0.0 {
        return done(a, b, c, d, 1.0, 0.0);
    }
    if b == 0.0 {
        // A quarter turn swaps the diagonal.
        return done(d, -c, 0.0, a, 0.0, 1.0);
    }
    if a - d == 0.0 && sign(b) != sign(c) {
        return done(a, b, c, d, 1.0, 0.0);
    }
    let temp = a - d;
    let p = 0.5 * temp;
    let bcmax = b.abs().max(c.abs());
    let bcmis = b.abs().min(c.abs()) * sign(b) * sign(c);
    let scale = p.abs().max(bcmax);
    // (p² + bc)/scale, the discriminant without overflow.
    let disc = (p / scale) * p + (bcmax / scale) * bcmis;
    if disc >= 4.0 * EPS {
        // Real, well separated: R's first column is the eigenvector (z, c) of λ₁ = d + z.
        let z = p + sign(p) * (scale.sqrt() * disc.sqrt());
        let tau = hypot(c, z);
        return done(d + z, b - c, 0.0, d - (bcmax / z) * bcmis, z / tau, c / tau);
    }
    // A complex pair or nearly equal real eigenvalues: rotate to equal diagonal entries, the
    // angle θ with tan 2θ = −(a − d)/(b + c).
    let sigma = b + c;
    let tau = hypot(sigma, temp);
    let mut cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
    let mut sn = -(p / (tau * cs)) * sign(sigma);
    let (aa, bb) = (a * cs + b * sn, -a * sn + b * cs);
    let (cc, dd) = (c * cs + d * sn, -c * sn + d * cs);
    let (a, mut b) = (aa * cs + cc * sn, bb * cs + dd * sn);
    let (mut c, d) = (-aa * sn + cc * cs, -bb * sn + dd * cs);
    let mid = 0.5 * (a + d);
    let (mut a, mut d) = (mid, mid);
    if c != 0.0 {
        if b == 0.0 {
            b = -c;
            c = 0.0;
            (cs, sn) = (-sn, cs);
        } else if sign(b) == sign(c) {
            // Real after all: triangularize with the eigenvector (√|b|, √|c|) of mid + √(bc).
            let (sab, sac) = (b.abs().sqrt(), c.abs().sqrt());
            let p = sign(c) * (sab * sac);
            let t = 1.0 / (b + c).abs().sqrt();
            a = mid + p;
            d = mid - p;
            b -= c;
            c = 0.0;
            let (cs1, sn1) = (sab * t, sac * t);
            (cs, sn) = (cs * cs1 - sn * sn1, cs * sn1 + sn * cs1);
        }
    }
    done(a, b, c, d, cs, sn)
}

/// Rotate rows and columns p, p+1 of the n × n `h` (from the column `from` on for the rows, rows
/// 0..p for the columns) and the columns p, p+1 of `z` by R = [[cs, −sn], [sn, cs]].
fn rotate(n: usize, h: &mut [f64], z: &mut [f64], p: usize, cs: f64, sn: f64) {
    for j in p + 2..n {
        let (x, y) = (h[p + j * n], h[p + 1 + j * n]);
        h[p + j * n] = cs * x + sn * y;
        h[p + 1 + j * n] = -sn * x + cs * y;
    }
    let rotate_cols = |m: &mut [f64], rows: usize| {
        let (left, right) = m.split_at_mut((p + 1) * n);
        let cp = &mut left[p * n..p * n + rows];
        let cq = &mut right[..rows];
        for i in 0..rows {
            let (x, y) = (cp[i], cq[i]);
            cp[i] = cs * x + sn * y;
            cq[i] = -sn * x + cs * y;
        }
    };
    rotate_cols(h, p);
    rotate_cols(z, n);
}

/// Apply the reflector I − τ v vᵀ, v = (1, v1, v2) (v2 unused when `three` is false), to rows
/// k.. of columns `cols` of `m` from the left.
#[inline]
fn reflect_rows(m: &mut [f64], n: usize, k: usize, cols: std::ops::Range<usize>, r: Reflector) {
    for j in cols {
        let c = &mut m[j * n + k..j * n + k + r.len];
        if r.len == 3 {
            let s = c[0] + r.v1 * c[1] + r.v2 * c[2];
            let ts = r.tau * s;
            c[0] -= ts;
            c[1] -= ts * r.v1;
            c[2] -= ts * r.v2;
        } else {
            let s = c[0] + r.v1 * c[1];
            let ts = r.tau * s;
            c[0] -= ts;
            c[1] -= ts * r.v1;
        }
    }
}

/// Apply the reflector to columns k.. of rows 0..rows of `m` from the right.
#[inline]
fn reflect_cols(m: &mut [f64], n: usize, k: usize, rows: usize, r: Reflector) {
    let (c0, rest) = m[k * n..].split_at_mut(n);
    let (c1, rest) = rest.split_at_mut(n);
    let (c0, c1) = (&mut c0[..rows], &mut c1[..rows]);
    if r.len == 3 {
        let c2 = &mut rest[..rows];
        for i in 0..rows {
            let s = c0[i] + r.v1 * c1[i] + r.v2 * c2[i];
            let ts = r.tau * s;
            c0[i] -= ts;
            c1[i] -= ts * r.v1;
            c2[i] -= ts * r.v2;
        }
    } else {
        for i in 0..rows {
            let s = c0[i] + r.v1 * c1[i];
            let ts = r.tau * s;
            c0[i] -= ts;
            c1[i] -= ts * r.v1;
        }
    }
}

/// A reflector of length 2 or 3 with v₀ = 1.
#[derive(Debug, Clone, Copy)]
struct Reflector {
    tau: f64,
    v1: f64,
    v2: f64,
    len: usize,
}

/// The reflector that maps (x, y, z) (or (x, y) for `len` 2) onto β e₁, and β.
fn small_reflector(x: f64, y: f64, z: f64, len: usize) -> (Reflector, f64) {
    let mut u = [x, y, z];
    let (tau, beta) = householder(&mut u[..len]);
    let v2 = if len == 3 { u[2] } else { 0.0 };
    (
        Reflector {
            tau,
            v1: u[1],
            v2,
            len,
        },
        beta,
    )
}

/// One Francis double-shift sweep on the active block l..=hi (hi − l ≥ 2) with shifts whose sum
/// is `tr` and product `det`, on the whole of `h` (the full Schur form) and on `z`.
fn francis_step(n: usize, h: &mut [f64], z: &mut [f64], l: usize, hi: usize, tr: f64, det: f64) {
    let at = |h: &[f64], i: usize, j: usize| h[i + j * n];
    // The first column of (H − σ₁)(H − σ₂), scaled by its 1-norm (the reflector does not care).
    let (h00, h01, h10) = (at(h, l, l), at(h, l, l + 1), at(h, l + 1, l));
    let (h11, h21) = (at(h, l + 1, l + 1), at(h, l + 2, l + 1));
    let mut x = h00 * h00 + h01 * h10 - tr * h00 + det;
    let mut y = h10 * (h00 + h11 - tr);
    let mut w = h10 * h21;
    for k in l..hi - 1 {
        if k > l {
            x = at(h, k, k - 1);
            y = at(h, k + 1, k - 1);
            w = at(h, k + 2, k - 1);
        }
        let (r, beta) = small_reflector(x, y, w, 3);
        if r.tau == 0.0 {
            continue;
        }
        if k > l {
            h[k + (k - 1) * n] = beta;
            h[k + 1 + (k - 1) * n] = 0.0;
            h[k + 2 + (k - 1) * n] = 0.0;
        }
        reflect_rows(h, n, k, k..n, r);
        reflect_cols(h, n, k, (k + 4).min(hi + 1), r);
        reflect_cols(z, n, k, n, r);
    }
    // The last, 2-long reflector chases the bulge out at the bottom.
    let k = hi - 1;
    let (r, beta) = small_reflector(at(h, k, k - 1), at(h, k + 1, k - 1), 0.0, 2);
    if r.tau != 0.0 {
        h[k + (k - 1) * n] = beta;
        h[k + 1 + (k - 1) * n] = 0.0;
        reflect_rows(h, n, k, k..n, r);
        reflect_cols(h, n, k, hi + 1, r);
        reflect_cols(z, n, k, n, r);
    }
}

/// Reduce the Hessenberg `h` to real Schur form in place, accumulating into `z`; returns the
/// eigenvalues (real and imaginary parts) in diagonal order.
fn schur(n: usize, h: &mut [f64], z: &mut [f64]) -> Result<(Vec<f64>, Vec<f64>), LinalgError> {
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    if n == 0 {
        return Ok((wr, wi));
    }
    let norm: f64 = (0..n)
        .map(|j| (0..(j + 2).min(n)).map(|i| h[i + j * n].abs()).sum::<f64>())
        .sum();
    let cap = 30 * n.max(10);
    let mut total = 0usize;
    let mut its = 0usize;
    let mut hi = n - 1;
    loop {
        // The active block l..=hi: the lowest negligible subdiagonal entry above hi.
        let mut l = hi;
        while l > 0 {
            let sub = h[l + (l - 1) * n].abs();
            let mut tst = h[l - 1 + (l - 1) * n].abs() + h[l + l * n].abs();
            if tst == 0.0 {
                tst = norm;
            }
            if sub <= EPS * tst || sub < f64::MIN_POSITIVE {
                h[l + (l - 1) * n] = 0.0;
                break;
            }
            l -= 1;
        }
        if l == hi {
            wr[hi] = h[hi + hi * n];
            wi[hi] = 0.0;
            its = 0;
            if hi == 0 {
                break;
            }
            hi -= 1;
            continue;
        }
        if l + 1 == hi {
            let p = hi - 1;
            let s = standardize(h[p + p * n], h[p + hi * n], h[hi + p * n], h[hi + hi * n]);
            h[p + p * n] = s.a;
            h[p + hi * n] = s.b;
            h[hi + p * n] = s.c;
            h[hi + hi * n] = s.d;
            rotate(n, h, z, p, s.cs, s.sn);
            wr[p] = s.a;
            wr[hi] = s.d;
            if s.c != 0.0 {
                // √(|b||c|), one rounding, unless the product leaves the normal range.
                let bc = s.b.abs() * s.c.abs();
                let q = if bc.is_normal() {
                    bc.sqrt()
                } else {
                    s.b.abs().sqrt() * s.c.abs().sqrt()
                };
                wi[p] = q;
                wi[hi] = -q;
            }
            its = 0;
            if hi < 2 {
                break;
            }
            hi -= 2;
            continue;
        }
        if total >= cap {
            return Err(LinalgError::NoConvergence {
                iterations: total,
                remaining: hi + 1,
            });
        }
        total += 1;
        its += 1;
        let (tr, det) = if its.is_multiple_of(10) {
            // Exceptional shift for a stalled block: ad hoc, from the last two subdiagonals.
            let s = h[hi + (hi - 1) * n].abs() + h[hi - 1 + (hi - 2) * n].abs();
            let x = h[hi + hi * n] + 0.75 * s;
            (2.0 * x, x * x + 0.4375 * s * s)
        } else {
            let (a, b) = (h[hi - 1 + (hi - 1) * n], h[hi - 1 + hi * n]);
            let (c, d) = (h[hi + (hi - 1) * n], h[hi + hi * n]);
            (a + d, a * d - b * c)
        };
        francis_step(n, h, z, l, hi, tr, det);
    }
    Ok((wr, wi))
}

/// Scale the first `len` entries of each of `xs` by 2⁻⁵⁰⁰ (exactly) while `big`, the magnitude
/// just computed, exceeds 2⁵⁰⁰: guards the back-substitution against overflow for a (nearly)
/// defective T.
fn guard(len: usize, big: f64, xs: &mut [&mut [f64]]) {
    const BIG: f64 = 3.273390607896142e150; // 2⁵⁰⁰
    const SMALL: f64 = 3.054936363499605e-151; // 2⁻⁵⁰⁰
    let mut big = big;
    while big > BIG {
        for x in xs.iter_mut() {
            for v in x[..len].iter_mut() {
                *v *= SMALL;
            }
        }
        big *= SMALL;
    }
}

/// A complex number as (re, im).
type Cx = (f64, f64);

fn cmul(a: Cx, b: Cx) -> Cx {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn csub(a: Cx, b: Cx) -> Cx {
    (a.0 - b.0, a.1 - b.1)
}

/// Solve the complex 2 × 2 system m x = r by elimination with complete pivoting; a pivot
/// below `smin` in |Re| + |Im| is replaced by `smin` (the solution of a matrix that near).
fn solve2(m: [[Cx; 2]; 2], r: [Cx; 2], smin: f64) -> [Cx; 2] {
    let mag = |z: Cx| z.0.abs() + z.1.abs();
    let (mut pi, mut pj) = (0, 0);
    for (i, row) in m.iter().enumerate() {
        for (j, &z) in row.iter().enumerate() {
            if mag(z) > mag(m[pi][pj]) {
                (pi, pj) = (i, j);
            }
        }
    }
    let (oi, oj) = (1 - pi, 1 - pj);
    let mut u00 = m[pi][pj];
    if mag(u00) < smin {
        u00 = (smin, 0.0);
    }
    let l = cdiv(m[oi][pj].0, m[oi][pj].1, u00.0, u00.1);
    let mut u11 = csub(m[oi][oj], cmul(l, m[pi][oj]));
    if mag(u11) < smin {
        u11 = (smin, 0.0);
    }
    let y1 = csub(r[oi], cmul(l, r[pi]));
    let x_oj = cdiv(y1.0, y1.1, u11.0, u11.1);
    let t = csub(r[pi], cmul(m[pi][oj], x_oj));
    let x_pj = cdiv(t.0, t.1, u00.0, u00.1);
    let mut x = [(0.0, 0.0); 2];
    x[pj] = x_pj;
    x[oj] = x_oj;
    x
}

/// Eigenvectors of the quasi-triangular `t` mapped back with `z`, unit 2-norm (module doc).
fn vectors(n: usize, t: &[f64], z: &[f64], wr: &[f64], wi: &[f64]) -> (Vec<c64>, Mat<c64>, f64) {
    let at = |i: usize, j: usize| t[i + j * n];
    let mut norm = 0.0;
    for j in 0..n {
        for i in 0..(j + 2).min(n) {
            norm += at(i, j).abs();
        }
    }
    let smin = (EPS * norm).max(f64::MIN_POSITIVE);
    // Whether row i is the second row of a 2 × 2 block.
    let lower = |i: usize| i > 0 && at(i, i - 1) != 0.0;
    let mut values = vec![c64::new(0.0, 0.0); n];
    let mut vecs = Mat::<c64>::zeros(n, n);
    let mut xr = vec![0.0; n];
    let mut xi = vec![0.0; n];
    let mut vr = vec![0.0; n];
    let mut vi = vec![0.0; n];
    let mut sigma = f64::INFINITY;
    let mut k = n;
    while k > 0 {
        k -= 1;
        if !lower(k) {
            // A real eigenvalue: x_k = 1, (T₀₀ − λ) x₀ = −T[0..k, k].
            let lam = wr[k];
            values[k] = c64::new(lam, 0.0);
            xr[..=k].fill(0.0);
            xr[k] = 1.0;
            for i in 0..k {
                xr[i] = -at(i, k);
            }
            let mut i = k;
            while i > 0 {
                i -= 1;
                if lower(i) {
                    // The 2 × 2 block on rows i−1, i (a complex pair, never λ's own).
                    let j = i - 1;
                    let m = [
                        [(at(j, j) - lam, 0.0), (at(j, i), 0.0)],
                        [(at(i, j), 0.0), (at(i, i) - lam, 0.0)],
                    ];
                    let [x1, x2] = solve2(m, [(xr[j], 0.0), (xr[i], 0.0)], smin);
                    (xr[j], xr[i]) = (x1.0, x2.0);
                    let big = xr[j].abs().max(xr[i].abs());
                    guard(k + 1, big, &mut [&mut xr]);
                    let (x1, x2) = (xr[j], xr[i]);
                    for r in 0..j {
                        xr[r] -= at(r, j) * x1 + at(r, i) * x2;
                    }
                    i = j;
                } else {
                    let mut piv = at(i, i) - lam;
                    if piv.abs() < smin {
                        piv = smin;
                    }
                    xr[i] /= piv;
                    guard(k + 1, xr[i].abs(), &mut [&mut xr]);
                    let x = xr[i];
                    let col = &t[i * n..i * n + i];
                    for r in 0..i {
                        xr[r] -= col[r] * x;
                    }
                }
            }
            vr.fill(0.0);
            for j in 0..=k {
                let x = xr[j];
                let col = &z[j * n..(j + 1) * n];
                for r in 0..n {
                    vr[r] += col[r] * x;
                }
            }
            let nrm = norm2(&vr);
            for r in 0..n {
                vecs[(r, k)] = c64::new(vr[r] / nrm, 0.0);
            }
            sigma = sigma.min(xr[k].abs() / nrm);
            continue;
        }
        // A complex pair on rows k−1, k: λ = p + iq for the standard block [[p, b], [c, p]].
        let kk = k - 1;
        let (p, b, c) = (at(kk, kk), at(kk, k), at(k, kk));
        let q = wi[kk];
        values[kk] = c64::new(p, q);
        values[k] = c64::new(p, -q);
        debug_assert!(wr[kk] == p && wr[k] == p && wi[k] == -q && q > 0.0);
        xr[..=k].fill(0.0);
        xi[..=k].fill(0.0);
        // (B − λI) y = 0: y = (1, iq/b) or (iq/c, 1), whichever divides by the larger entry.
        if b.abs() >= c.abs() {
            xr[kk] = 1.0;
            xi[k] = q / b;
        } else {
            xi[kk] = q / c;
            xr[k] = 1.0;
        }
        for r in 0..kk {
            xr[r] = -(at(r, kk) * xr[kk] + at(r, k) * xr[k]);
            xi[r] = -(at(r, kk) * xi[kk] + at(r, k) * xi[k]);
        }
        let mut i = kk;
        while i > 0 {
            i -= 1;
            if lower(i) {
                // A 2 × 2 block: B − λI by elimination with complete pivoting, its second
                // pivot kept above smin (it vanishes for a repeated pair).
                let j = i - 1;
                let m = [
                    [(at(j, j) - p, -q), (at(j, i), 0.0)],
                    [(at(i, j), 0.0), (at(i, i) - p, -q)],
                ];
                let [x1, x2] = solve2(m, [(xr[j], xi[j]), (xr[i], xi[i])], smin);
                (xr[j], xi[j]) = x1;
                (xr[i], xi[i]) = x2;
                let big = xr[j]
                    .abs()
                    .max(xi[j].abs())
                    .max(xr[i].abs())
                    .max(xi[i].abs());
                guard(k + 1, big, &mut [&mut xr, &mut xi]);
                let (x1r, x1i, x2r, x2i) = (xr[j], xi[j], xr[i], xi[i]);
                for r in 0..j {
                    xr[r] -= at(r, j) * x1r + at(r, i) * x2r;
                    xi[r] -= at(r, j) * x1i + at(r, i) * x2i;
                }
                i = j;
            } else {
                let (mut pr, mut pi) = (at(i, i) - p, -q);
                if pr.abs() + pi.abs() < smin {
                    (pr, pi) = (smin, 0.0);
                }
                (xr[i], xi[i]) = cdiv(xr[i], xi[i], pr, pi);
                guard(k + 1, xr[i].abs().max(xi[i].abs()), &mut [&mut xr, &mut xi]);
                let (x_r, x_i) = (xr[i], xi[i]);
                let col = &t[i * n..i * n + i];
                for r in 0..i {
                    xr[r] -= col[r] * x_r;
                    xi[r] -= col[r] * x_i;
                }
            }
        }
        vr.fill(0.0);
        vi.fill(0.0);
        for j in 0..=k {
            let (x_r, x_i) = (xr[j], xi[j]);
            let col = &z[j * n..(j + 1) * n];
            for r in 0..n {
                vr[r] += col[r] * x_r;
                vi[r] += col[r] * x_i;
            }
        }
        let nrm = hypot(norm2(&vr), norm2(&vi));
        sigma = sigma.min(sigma_min_2x2(xr[kk], xi[kk], xr[k], xi[k]) / nrm);
        for r in 0..n {
            let (re, im) = (vr[r] / nrm, vi[r] / nrm);
            vecs[(r, kk)] = c64::new(re, im);
            vecs[(r, k)] = c64::new(re, -im);
        }
        k = kk;
    }
    (values, vecs, sigma)
}

/// The smaller singular value of the real 2 × 2 [[a, b], [c, d]]: |det| / σ_max.
fn sigma_min_2x2(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let scale = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
    if scale == 0.0 {
        return 0.0;
    }
    let (a, b, c, d) = (a / scale, b / scale, c / scale, d / scale);
    let f2 = a * a + b * b + c * c + d * d;
    let det = a * d - b * c;
    let disc = (f2 * f2 - 4.0 * det * det).max(0.0);
    let smax = (0.5 * (f2 + disc.sqrt())).sqrt();
    scale * (det.abs() / smax)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_standard(a: f64, b: f64, c: f64, d: f64) {
        let s = standardize(a, b, c, d);
        let (cs, sn) = (s.cs, s.sn);
        assert!((cs * cs + sn * sn - 1.0).abs() < 8.0 * EPS, "{s:?}");
        // Rᵀ A R with R = [[cs, −sn], [sn, cs]].
        let (aa, bb) = (a * cs + b * sn, -a * sn + b * cs);
        let (cc, dd) = (c * cs + d * sn, -c * sn + d * cs);
        let r = [
            aa * cs + cc * sn,
            bb * cs + dd * sn,
            -aa * sn + cc * cs,
            -bb * sn + dd * cs,
        ];
        let scale = a.abs() + b.abs() + c.abs() + d.abs();
        for (got, want) in [s.a, s.b, s.c, s.d].iter().zip(r) {
            assert!((got - want).abs() <= 16.0 * EPS * scale, "{s:?} vs {r:?}");
        }
        assert!(s.c == 0.0 || (s.a == s.d && s.b * s.c < 0.0), "{s:?}");
        // The trace and determinant are kept.
        assert!((s.a + s.d - (a + d)).abs() <= 16.0 * EPS * scale);
        let det = a * d - b * c;
        assert!((s.a * s.d - s.b * s.c - det).abs() <= 32.0 * EPS * scale * scale);
    }

    #[test]
    fn standard_form_of_2x2_blocks() {
        for (a, b, c, d) in [
            (1.0, 2.0, 3.0, 4.0),
            (1.0, -2.0, 3.0, 4.0),
            (0.0, 1.0, -1.0, 0.0),
            (0.0, 1.0, -1.0, -2.0),
            (2.0, 0.0, 5.0, 1.0),
            (1.0, 1.0, 1e-20, 1.0),
            (1.0, 1e-20, 1.0, 1.0),
            (3.0, -1e-3, 2e3, -1.0),
            (0.0, 7.0, 7.0, 0.0),
        ] {
            check_standard(a, b, c, d);
        }
    }

    #[test]
    fn eigen_of_a_rotation_block() {
        let a = Mat::<f64>::from_fn(2, 2, |i, j| [[0.0, 2.0], [-2.0, 0.0]][i][j]);
        let e = eigen(&a).unwrap();
        assert_eq!(e.values, vec![c64::new(0.0, 2.0), c64::new(0.0, -2.0)]);
    }
}
