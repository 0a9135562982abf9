//! The lowest modes of K φ = λ M φ: shift-invert block Lanczos on faer's sparse Cholesky, and
//! its slow dense twin.
//!
//! **Method.** With a shift σ below the lowest eigenvalue, A = K − σM is positive definite
//! (also for a free structure, whose K is singular: the shift is negative), and faer factors
//! it once (sparse LLᵀ, AMD ordering). The operator OP = A⁻¹M is self-adjoint in the M inner
//! product, its eigenvalues θ = 1/(λ − σ) are largest for the lowest λ. A block Krylov basis
//! (block size [`EigenOptions::block`], so eigenvalues of multiplicity up to the block size are
//! found: a free plate has six rigid-body modes at λ = 0, a square plate pairs of equal
//! frequency) is M-orthonormalized with full reorthogonalization (classical Gram–Schmidt
//! twice, as dense matrix products), the projected matrix T = Qᵀ M OP Q is diagonalized, and
//! Ritz pairs are accepted when ‖residual of OP‖_M ≤ tol · θ. The basis grows until the lowest
//! [`EigenOptions::count`] pairs converge (no restarts).
//!
//! **Default shift.** σ = −10⁻⁶ · max_i(K_ii / M_ii): a negative number far below the first
//! elastic eigenvalue of a table and large enough that A is well conditioned.
//!
//! **Slow twin.** [`dense_modes`] solves the same problem with dense matrices (Cholesky of M,
//! symmetric eigensolver of L⁻¹ K L⁻ᵀ): for small meshes and tests.
//!
//! Eigenvalues λ = ω² in rad²/s², ascending; vectors mass-normalized (φᵀMφ = 1) with the
//! largest-magnitude entry positive.

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::{Accum, Conj, Mat, Par, Side};

use super::assemble::Csc;

/// Options of the sparse eigensolver. Defaults as documented per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenOptions {
    /// How many of the lowest modes. Default 20.
    pub count: usize,
    /// Shift σ, rad²/s²; must lie below the lowest eigenvalue. Default `None`: see the module doc.
    pub shift: Option<f64>,
    /// Block size of the Krylov basis (the largest multiplicity found reliably). Default 8.
    pub block: usize,
    /// Convergence tolerance on the relative residual of the shift-inverted operator. Default 1e-10.
    pub tol: f64,
    /// Seed of the starting block. Default 21.
    pub seed: u64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            count: 20,
            shift: None,
            block: 8,
            tol: 1e-10,
            seed: 21,
        }
    }
}

/// The modes found.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Eigenvalues λ = ω², rad²/s², ascending.
    pub lambda: Vec<f64>,
    /// Mass-normalized vectors, one column per mode (n × count).
    pub vectors: Mat<f64>,
    /// The shift used, rad²/s².
    pub shift: f64,
    /// Size of the Krylov basis when the modes converged.
    pub basis: usize,
}

impl Modes {
    /// Natural frequency of mode `i`, Hz (negative round-off below zero is reported as 0).
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.lambda[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }
}

/// Why the eigensolver failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EigenError {
    /// K − σM is not positive definite: the shift is above an eigenvalue, or K has a
    /// negative direction.
    #[error(
        "K - σM (σ = {shift:e}) is not positive definite: the shift must lie below the lowest eigenvalue"
    )]
    NotPositive {
        /// The shift.
        shift: f64,
    },
    /// More modes asked than DOFs.
    #[error("{count} modes asked of a model with {n} degrees of freedom")]
    TooMany {
        /// Asked.
        count: usize,
        /// DOFs.
        n: usize,
    },
    /// The dense twin's M is not positive definite, or its eigensolver failed.
    #[error("dense eigensolver: {0}")]
    Dense(String),
    /// The basis filled the space and still some pairs did not converge (should not happen).
    #[error("{converged} of {count} modes converged with a full basis")]
    NotConverged {
        /// Converged.
        converged: usize,
        /// Asked.
        count: usize,
    },
}

impl EigenError {
    /// Whether this is a numerical failure (a factorization that is not positive definite, a
    /// dense solve that failed, pairs that did not converge) rather than a request that asks
    /// too much.
    pub fn is_numerical(&self) -> bool {
        !matches!(self, EigenError::TooMany { .. })
    }
}

/// The default shift of the module doc for K and M.
pub fn default_shift(k: &Csc, m: &Csc) -> f64 {
    let mut r: f64 = 0.0;
    for j in 0..k.n {
        let d = |a: &Csc| {
            (a.col_ptr[j]..a.col_ptr[j + 1])
                .find(|&p| a.row_idx[p] == j)
                .map_or(0.0, |p| a.val[p])
        };
        let (kj, mj) = (d(k), d(m));
        if mj > 0.0 {
            r = r.max(kj / mj);
        }
    }
    -1e-6 * r
}

struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A = K − σM on the shared pattern, factored.
struct Shifted {
    llt: Llt<usize, f64>,
}

impl Shifted {
    fn new(k: &Csc, m: &Csc, shift: f64) -> Result<Shifted, EigenError> {
        let mut a = k.clone();
        for (v, mv) in a.val.iter_mut().zip(&m.val) {
            *v -= shift * mv;
        }
        let view = a.as_faer();
        let sym = SymbolicLlt::try_new(view.symbolic(), Side::Lower)
            .map_err(|_| EigenError::NotPositive { shift })?;
        let llt = Llt::try_new_with_symbolic(sym, view, Side::Lower)
            .map_err(|_| EigenError::NotPositive { shift })?;
        Ok(Shifted { llt })
    }
}

/// Orthonormalize column `c` of `basis` (M-products) against the columns `0..c`, twice, and
/// return its M-norm before normalization (the caller checks for breakdown). `mb` receives
/// M times the column.
fn orth_against(
    basis: &mut Mat<f64>,
    mbasis: &mut Mat<f64>,
    m: &Csc,
    c: usize,
    h: &mut [f64],
) -> f64 {
    let n = basis.nrows();
    h[..c].fill(0.0);
    for _pass in 0..2 {
        if c > 0 {
            let w = basis.col_as_slice(c).to_vec();
            let mut coef = Mat::<f64>::zeros(c, 1);
            let wv = faer::MatRef::from_column_major_slice(&w, n, 1);
            matmul(
                coef.as_mut(),
                Accum::Replace,
                mbasis.as_ref().subcols(0, c).transpose(),
                wv,
                1.0,
                Par::Seq,
            );
            let (head, tail) = basis.as_mut().split_at_col_mut(c);
            matmul(
                tail.subcols_mut(0, 1),
                Accum::Add,
                head.as_ref(),
                coef.as_ref(),
                -1.0,
                Par::Seq,
            );
            for i in 0..c {
                h[i] += coef[(i, 0)];
            }
        }
    }
    let w = basis.col_as_slice(c).to_vec();
    let mut mw = vec![0.0; n];
    m.mul_vec(&w, &mut mw);
    let nrm = dot(&w, &mw).max(0.0).sqrt();
    if nrm > 0.0 {
        for v in basis.col_as_slice_mut(c) {
            *v /= nrm;
        }
        for (dst, v) in mbasis.col_as_slice_mut(c).iter_mut().zip(&mw) {
            *dst = v / nrm;
        }
    }
    nrm
}

/// The lowest `opt.count` modes of K φ = λ M φ (K, M symmetric, M positive definite on the
/// free DOFs, K positive semi-definite).
pub fn lowest_modes(k: &Csc, m: &Csc, opt: &EigenOptions) -> Result<Modes, EigenError> {
    let n = k.n;
    let count = opt.count;
    if count > n {
        return Err(EigenError::TooMany { count, n });
    }
    let shift = opt.shift.unwrap_or_else(|| default_shift(k, m));
    let a = Shifted::new(k, m, shift)?;
    let p = opt.block.clamp(1, n.max(1));
    let mut cap = n.min((3 * count + 4 * p).max(2 * p));
    let mut q = Mat::<f64>::zeros(n, cap);
    let mut mq = Mat::<f64>::zeros(n, cap);
    // h[i][j] = (M q_i)ᵀ OP q_j, filled column by column.
    let mut hmat: Vec<Vec<f64>> = Vec::new();
    let mut rng = SplitMix(opt.seed);
    let mut scratch = vec![0.0; n + 1];
    // Starting block.
    let mut s = 0; // accepted basis vectors
    let add_random =
        |q: &mut Mat<f64>, mq: &mut Mat<f64>, s: usize, rng: &mut SplitMix, sc: &mut [f64]| {
            for _attempt in 0..5 {
                for v in q.col_as_slice_mut(s) {
                    *v = rng.next();
                }
                let nrm0 = {
                    let w = q.col_as_slice(s).to_vec();
                    let mut mw = vec![0.0; n];
                    m.mul_vec(&w, &mut mw);
                    dot(&w, &mw).sqrt()
                };
                if orth_against(q, mq, m, s, sc) > 1e-8 * nrm0 {
                    return true;
                }
            }
            false
        };
    while s < p.min(n) {
        if !add_random(&mut q, &mut mq, s, &mut rng, &mut scratch) {
            break;
        }
        s += 1;
    }
    let mut done = 0; // basis vectors whose OP image is in H
    loop {
        // Apply OP to the block done..s.
        let blk = s - done;
        let mut w = Mat::<f64>::zeros(n, blk);
        for c in 0..blk {
            w.col_as_slice_mut(c)
                .copy_from_slice(mq.col_as_slice(done + c));
        }
        a.llt.solve_in_place_with_conj(Conj::No, w.as_mut());
        for c in 0..blk {
            let col = done + c;
            if s >= cap {
                let new_cap = n.min(cap + cap / 2 + p);
                q.resize_with(n, new_cap, |_, _| 0.0);
                mq.resize_with(n, new_cap, |_, _| 0.0);
                cap = new_cap;
            }
            let mut hcol = vec![0.0; n.min(cap) + 1];
            if s < n {
                q.col_as_slice_mut(s).copy_from_slice(w.col_as_slice(c));
                let nrm = orth_against(&mut q, &mut mq, m, s, &mut scratch);
                hcol[..s].copy_from_slice(&scratch[..s]);
                // Breakdown: the image lies in the basis; continue with a fresh direction.
                let scale = hcol[..s].iter().map(|v| v * v).sum::<f64>().sqrt();
                if nrm <= 1e-10 * scale {
                    if add_random(&mut q, &mut mq, s, &mut rng, &mut scratch) {
                        s += 1;
                    }
                } else {
                    hcol[s] = nrm;
                    s += 1;
                }
            } else {
                // Full basis: just project.
                let wv = w.col_as_slice(c);
                for i in 0..n {
                    hcol[i] = dot(mq.col_as_slice(i), wv);
                }
            }
            hcol.truncate(s.max(col + 1));
            hmat.push(hcol);
        }
        done += blk;
        let full = done >= n || s == done;
        if done >= count + p || full {
            // Ritz pairs of the symmetric part of the leading done × done block.
            let t = Mat::<f64>::from_fn(done, done, |i, j| {
                let hij = hmat[j].get(i).copied().unwrap_or(0.0);
                let hji = hmat[i].get(j).copied().unwrap_or(0.0);
                0.5 * (hij + hji)
            });
            let evd = t
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| EigenError::Dense(format!("{e:?}")))?;
            let theta = evd.S().column_vector();
            let z = evd.U();
            // faer sorts ascending: the largest θ are last.
            let order: Vec<usize> = (0..done).rev().collect();
            let mut converged = 0;
            for &r in order.iter().take(count) {
                // Residual: rows done..s of H times z.
                let mut res2 = 0.0;
                for i in done..s {
                    let mut acc = 0.0;
                    for j in 0..done {
                        acc += hmat[j].get(i).copied().unwrap_or(0.0) * z[(j, r)];
                    }
                    res2 += acc * acc;
                }
                if res2.sqrt() <= opt.tol * theta[r].abs() {
                    converged += 1;
                } else {
                    break;
                }
            }
            if converged >= count || full {
                if converged < count {
                    return Err(EigenError::NotConverged { converged, count });
                }
                let mut vectors = Mat::<f64>::zeros(n, count);
                let zsel = Mat::<f64>::from_fn(done, count, |i, c| z[(i, order[c])]);
                matmul(
                    vectors.as_mut(),
                    Accum::Replace,
                    q.as_ref().subcols(0, done),
                    zsel.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let lambda: Vec<f64> = (0..count).map(|c| shift + 1.0 / theta[order[c]]).collect();
                for c in 0..count {
                    orient(vectors.col_as_slice_mut(c));
                }
                return Ok(Modes {
                    lambda,
                    vectors,
                    shift,
                    basis: done,
                });
            }
        }
    }
}

/// Sign convention: the largest-magnitude entry is positive.
fn orient(v: &mut [f64]) {
    let imax = (0..v.len())
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .unwrap_or(0);
    if v.get(imax).copied().unwrap_or(0.0) < 0.0 {
        for x in v.iter_mut() {
            *x = -*x;
        }
    }
}

/// Slow twin: all modes by dense linear algebra, no Krylov basis and no sparse factor.
/// With the same shift σ as [`lowest_modes`] (`None`: [`default_shift`]), the dense Cholesky
/// K − σM = L Lᵀ and the dense symmetric eigensolver of C = L⁻¹ M L⁻ᵀ give θ = 1/(λ − σ) and
/// φ = L⁻ᵀ y. (Reducing through M instead, L_M⁻¹ K L_M⁻ᵀ, loses the small eigenvalues of a
/// thin plate to round-off: their absolute error is ε·λ_max, and λ_max/λ₁ reaches 10⁹.)
/// For small models only (O(n³)).
pub fn dense_modes(k: &Csc, m: &Csc, shift: Option<f64>) -> Result<Modes, EigenError> {
    let n = k.n;
    let shift = shift.unwrap_or_else(|| default_shift(k, m));
    let kd = k.to_dense();
    let md = m.to_dense();
    let a = Mat::<f64>::from_fn(n, n, |i, j| kd[i][j] - shift * md[i][j]);
    let llt = a
        .llt(Side::Lower)
        .map_err(|_| EigenError::NotPositive { shift })?;
    let l = llt.L();
    // C = L⁻¹ M L⁻ᵀ: solve L X = M, then L Cᵀ = Xᵀ.
    let mut x = Mat::<f64>::from_fn(n, n, |i, j| md[i][j]);
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let c = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::Dense(format!("{e:?}")))?;
    let theta = evd.S().column_vector();
    // Ascending θ is descending λ: take them from the top. M is positive definite, so θ > 0.
    let order: Vec<usize> = (0..n).rev().collect();
    let mut y = Mat::<f64>::from_fn(n, n, |i, c| evd.U()[(i, order[c])]);
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        l.transpose(),
        y.as_mut(),
        Par::Seq,
    );
    for cidx in 0..n {
        // φ = L⁻ᵀ y has φᵀ M φ = yᵀ C y = θ; rescale to φᵀ M φ = 1.
        let th = theta[order[cidx]];
        for v in y.col_as_slice_mut(cidx) {
            *v /= th.sqrt();
        }
        orient(y.col_as_slice_mut(cidx));
    }
    Ok(Modes {
        lambda: order.iter().map(|&r| shift + 1.0 / theta[r]).collect(),
        vectors: y,
        shift,
        basis: n,
    })
}

/// Solve (K − σM) X = B in place for the columns of `b`, with one sparse Cholesky factor of
/// K − σM (σ below the lowest eigenvalue; for a free structure a negative shift makes the
/// singular K definite). The static solves of [`super::reduce`] use it.
///
/// # Errors
/// [`EigenError::NotPositive`] when K − σM is not positive definite.
pub fn shifted_solve(k: &Csc, m: &Csc, shift: f64, b: &mut Mat<f64>) -> Result<(), EigenError> {
    let a = Shifted::new(k, m, shift)?;
    a.llt.solve_in_place_with_conj(Conj::No, b.as_mut());
    Ok(())
}
