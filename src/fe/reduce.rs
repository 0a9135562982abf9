//! Modal reduction of the supported table for the hybrid model (issue #21, item 6): the table's
//! own modes up to a cut-off, plus static residual vectors at the attachment DOFs, orthonormalized
//! into one modal basis.
//!
//! **Method** (mode superposition with residual-flexibility correction, cast as a Ritz basis):
//!
//! 1. The modes of the table on its supports (film and bearings in K; free in x, so the x
//!    translation is a mode at λ = 0) up to [`ReduceOptions::keep_hz`]: sparse shift-invert
//!    Lanczos ([`super::eigen::lowest_modes`]), or all modes densely below
//!    [`ReduceOptions::dense_below`] DOFs.
//! 2. One residual vector per attachment load pattern bᵢ: ψᵢ = (K − σM)⁻¹ bᵢ with the eigen
//!    shift σ < 0. Made M-orthogonal to the kept modes (step 3), ψᵢ keeps only the modes above
//!    the cut-off, each weighted 1/(λⱼ − σ) instead of the residual flexibility's 1/λⱼ: for
//!    λⱼ > (2π·keep_hz)² ≫ |σ| the two differ by |σ|/λⱼ: at most 1.7·10⁻⁵ for the Kimball table
//!    on its 3 in mesh (σ = −(2π·24.8 Hz)², the eigensolver's default shift; 5·10⁻⁵ at 1.5 in).
//!    The shift plays the part of inertia relief: K − σM is definite although K is singular in
//!    x, and the rigid-body load is removed by the orthogonalization, not by a pseudo-inverse.
//! 3. Rayleigh–Ritz: [Φ, Ψ] is M-orthonormalized (classical Gram–Schmidt twice; vectors whose
//!    M-norm falls below 10⁻⁸ of their start are dropped), the projected stiffness QᵀKQ is
//!    diagonalized, T = Q V.
//!
//! So the reduced table has **TᵀMT = I** (unit modal masses, so the hybrid's M stays diagonal),
//! **TᵀKT = diag(λ)** and **TᵀCT full**: the oil film's and bearings' damping is not proportional
//! and its reduced matrix is kept whole. The residual vectors come out as Ritz pairs above the
//! cut-off; they carry the static flexibility of the attachment line that the truncated modes
//! would otherwise miss.

use faer::{Mat, Par, Side};

use super::assemble::{Assembled, Csc};
use super::eigen::{self, EigenError, EigenOptions};

/// Options of the reduction. Defaults per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReduceOptions {
    /// Keep the table's modes up to this frequency, Hz. Default 6000 Hz: three times the top
    /// of the thesis's 2000 Hz control band (Table 4.4).
    pub keep_hz: f64,
    /// Models with fewer DOFs than this are solved densely (all modes). Default 1500.
    pub dense_below: usize,
    /// Most modes asked of the sparse solver. Default 600.
    pub max_modes: usize,
}

impl Default for ReduceOptions {
    fn default() -> Self {
        ReduceOptions {
            keep_hz: 6000.0,
            dense_below: 1500,
            max_modes: 600,
        }
    }
}

/// The reduced table (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// Basis T, one column per reduced coordinate (n_free × r), M-orthonormal.
    pub basis: Mat<f64>,
    /// TᵀKT = diag(λ), rad²/s², ascending.
    pub lambda: Vec<f64>,
    /// TᵀCT, full (r × r), kg/s per unit modal mass.
    pub damping: Vec<Vec<f64>>,
    /// How many of the table's modes were kept (those up to [`ReduceOptions::keep_hz`]).
    pub kept_modes: usize,
    /// How many residual vectors were added (after dropping dependent ones).
    pub residual_vectors: usize,
    /// The highest kept mode of the table, Hz.
    pub highest_kept_hz: f64,
}

impl Reduced {
    /// Number of reduced coordinates.
    pub fn len(&self) -> usize {
        self.lambda.len()
    }
    /// True with no coordinate.
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }
    /// Tᵀ v for a vector over the table's free DOFs.
    pub fn project(&self, v: &[f64]) -> Vec<f64> {
        (0..self.len())
            .map(|j| dot(self.basis.col_as_slice(j), v))
            .collect()
    }
    /// Row combination Σ w · T[d, :] for sparse (DOF, weight) pairs: the reduced coordinates'
    /// weights of a physical displacement.
    pub fn row(&self, weights: &[(usize, f64)]) -> Vec<f64> {
        (0..self.len())
            .map(|j| {
                let c = self.basis.col_as_slice(j);
                weights.iter().map(|&(d, w)| w * c[d]).sum()
            })
            .collect()
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The table's modes up to `keep_hz` (at least the first).
fn kept_modes(asm: &Assembled, opt: &ReduceOptions) -> Result<eigen::Modes, EigenError> {
    let n = asm.k.n;
    let w2 = (2.0 * std::f64::consts::PI * opt.keep_hz).powi(2);
    if n < opt.dense_below {
        return eigen::dense_modes(&asm.k, &asm.m, None);
    }
    let mut count = 40.min(n);
    loop {
        let modes = eigen::lowest_modes(
            &asm.k,
            &asm.m,
            &EigenOptions {
                count,
                ..EigenOptions::default()
            },
        )?;
        if modes.lambda.last().is_some_and(|&l| l > w2) || count >= n.min(opt.max_modes) {
            return Ok(modes);
        }
        count = (2 * count).min(n).min(opt.max_modes);
    }
}

/// Reduce the supported table `asm` with residual vectors for the attachment load patterns
/// `loads` (each over the table's free DOFs).
///
/// # Errors
/// From the eigensolver or the shifted factorization.
pub fn reduce(
    asm: &Assembled,
    loads: &[Vec<f64>],
    opt: &ReduceOptions,
) -> Result<Reduced, EigenError> {
    let n = asm.k.n;
    let modes = kept_modes(asm, opt)?;
    let w2 = (2.0 * std::f64::consts::PI * opt.keep_hz).powi(2);
    let kept = modes.lambda.iter().take_while(|&&l| l <= w2).count().max(1);
    let mut psi = Mat::<f64>::from_fn(n, loads.len(), |i, j| loads[j][i]);
    eigen::shifted_solve(&asm.k, &asm.m, modes.shift, &mut psi)?;
    // Q = [Φ_kept, Ψ], M-orthonormal.
    let mut q: Vec<Vec<f64>> = (0..kept)
        .map(|j| modes.vectors.col_as_slice(j).to_vec())
        .collect();
    let mut mq: Vec<Vec<f64>> = q.iter().map(|v| mul(&asm.m, v)).collect();
    let mut residual = 0;
    for j in 0..loads.len() {
        let mut v = psi.col_as_slice(j).to_vec();
        let n0 = dot(&v, &mul(&asm.m, &v)).sqrt();
        for _pass in 0..2 {
            let coef: Vec<f64> = mq.iter().map(|mv| dot(mv, &v)).collect();
            for (qi, c) in q.iter().zip(&coef) {
                for (a, b) in v.iter_mut().zip(qi) {
                    *a -= c * b;
                }
            }
        }
        let mv = mul(&asm.m, &v);
        let nrm = dot(&v, &mv).sqrt();
        if nrm.is_nan() || nrm <= 1e-8 * n0 {
            continue;
        }
        q.push(v.iter().map(|x| x / nrm).collect());
        mq.push(mv.iter().map(|x| x / nrm).collect());
        residual += 1;
    }
    let r = q.len();
    let kq: Vec<Vec<f64>> = q.iter().map(|v| mul(&asm.k, v)).collect();
    let kr = Mat::<f64>::from_fn(r, r, |i, j| 0.5 * (dot(&q[i], &kq[j]) + dot(&q[j], &kq[i])));
    // QᵀMQ is I up to the Gram–Schmidt round-off; solving the projected pencil with it
    // (Cholesky L Lᵀ = QᵀMQ, eigen of L⁻¹ QᵀKQ L⁻ᵀ, V = L⁻ᵀ U) makes T M-orthonormal to the
    // working precision.
    let mr = Mat::<f64>::from_fn(r, r, |i, j| 0.5 * (dot(&q[i], &mq[j]) + dot(&q[j], &mq[i])));
    let llt = mr
        .llt(Side::Lower)
        .map_err(|e| EigenError::Dense(format!("{e:?}")))?;
    let l = llt.L();
    let mut x = kr;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut a = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), Par::Seq);
    let a = Mat::<f64>::from_fn(r, r, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::Dense(format!("{e:?}")))?;
    let lambda: Vec<f64> = (0..r).map(|i| evd.S().column_vector()[i]).collect();
    let mut u = evd.U().to_owned();
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        l.transpose(),
        u.as_mut(),
        Par::Seq,
    );
    let mut basis = Mat::<f64>::zeros(n, r);
    for c in 0..r {
        let col = basis.col_as_slice_mut(c);
        for (i, qi) in q.iter().enumerate() {
            let w = u[(i, c)];
            if w != 0.0 {
                for (a, b) in col.iter_mut().zip(qi) {
                    *a += w * b;
                }
            }
        }
    }
    let ct: Vec<Vec<f64>> = (0..r).map(|j| mul(&asm.c, basis.col_as_slice(j))).collect();
    let damping = (0..r)
        .map(|i| (0..r).map(|j| dot(basis.col_as_slice(i), &ct[j])).collect())
        .collect();
    Ok(Reduced {
        basis,
        lambda,
        damping,
        kept_modes: kept,
        residual_vectors: residual,
        highest_kept_hz: modes.frequency_hz(kept - 1),
    })
}

fn mul(a: &Csc, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    a.mul_vec(x, &mut y);
    y
}
