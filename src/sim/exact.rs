//! Exact discretization for first-order-hold input, in the complex modal (diagonal) form.
//!
//! The relative state is scaled for conditioning, z̃ = [s·M^½ y; M^½ ẏ] with s = √max K̃_ii, so
//! ż̃ = Ã z̃ + B̃ a with Ã = [[0, s I], [−K̃/s, −C̃]], K̃ = M^-½ K_ff M^-½, C̃ likewise, and
//! B̃ = [0; −M^½ 1]. [`crate::linalg`] diagonalizes Ã = V Λ V⁻¹ (the same bits on every CPU); in modal coordinates q = V⁻¹ z̃ each mode obeys
//! q̇ = λ q + b a(t), b = V⁻¹ B̃. Over one sample interval h with a linear between a_k and a_{k+1}:
//! q_{k+1} = e^{λh} q_k + b h [(φ₁ − φ₂) a_k + φ₂ a_{k+1}], φ₁(x) = (eˣ − 1)/x,
//! φ₂(x) = (eˣ − 1 − x)/x² at x = λh — exact, no truncation error. With p_k = q_k − b h φ₂ a_k the
//! update is p_{k+1} = e^{λh} p_k + γ a_k and every output is Re(cᵀp_k) + d·a_k. Only one of each
//! complex-conjugate pair of modes is kept (weight 2); the outputs are computed only for the
//! requested nodes, from structure-of-arrays buffers without per-sample allocation.

use faer::{Mat, c64};

use super::drive::Base;
use super::eom::{Eom, ObsRow, OutNode};
use super::plant::{Plant, SimError, SimOutput, StepStats};
use crate::math;
use crate::model::Dense;

/// What is added to an output row besides Re(cᵀp) + d·a.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Add {
    None,
    BaseVelocity,
    BaseDisplacement,
}

/// The modal arrays are padded with inert modes (φ = γ = c = 0) to a multiple of this, so that
/// the SIMD widths pulp dispatches to divide them and no loop has a tail.
const PAD: usize = super::eom::SIMD_PAD;

/// From this many output rows on, [`ExactPlant::advance`] computes all rows of a sample as one
/// matrix-vector product vectorized over the rows, for blocks of samples at once, instead of a
/// dot product per row (the per-row path is its slow twin in the tests). Measured on the
/// default model with the generic loops, both paths in one process, best of 15: 2 rows 17.3
/// (block) vs 20.5 M samples/s (per row), 3 rows 16.0 vs 14.7, 6 rows 11.9 vs 8.8, 18 rows 5.4
/// vs 3.3. With the sizes fixed at compile time the per-row path (1 or 2 rows) runs the
/// 2-row control plant at 45–72 M samples/s (`per_row_fixed`).
const MATVEC_MIN_ROWS: usize = 3;
/// Up to this many output rows the per-row path with its sizes fixed at compile time is used
/// (the physical drive path's control plant has 5: control, coil force, the armature's relative
/// velocity and displacement and its acceleration). Measured on the default's 5-row voltage
/// plant, the 5-minute default test: see `benches/run.rs` and the issue-20 note.
const PER_ROW_FIXED_MAX: usize = 5;
/// Samples per block of the matrix-vector path: the modal states of a block are kept and the
/// rows computed for several samples at once.
const ROW_BLOCK: usize = 64;

/// The exact-discretization plant.
#[derive(Debug, Clone)]
pub struct ExactPlant {
    /// e^{λh} per mode (padded to a multiple of [`PAD`]).
    phi_re: Vec<f64>,
    phi_im: Vec<f64>,
    gam_re: Vec<f64>,
    gam_im: Vec<f64>,
    /// b h φ₂ per mode (to start p from rest).
    g1_re: Vec<f64>,
    g1_im: Vec<f64>,
    p_re: Vec<f64>,
    p_im: Vec<f64>,
    /// Output rows, row-major: row r holds Re c at `[2r·mp, (2r+1)·mp)` and Im c after it.
    c: Vec<f64>,
    /// Feedthrough d per row.
    d: Vec<f64>,
    /// Base term per row.
    add: Vec<Add>,
    /// Padded mode count.
    mp: usize,
    /// [Re c; −Im c; d; v; x]ᵀ column-major (the matrix-vector path): column i holds coefficient
    /// i of every row, padded with zeros to `rows_pad` rows; the last three columns multiply the
    /// drive, the base velocity and the base displacement (d, and 1 where a row adds them).
    cmat_t: Vec<f64>,
    rows_pad: usize,
    /// Modes in the matrix-vector path's columns (the kept modes, rounded up to even).
    me: usize,
    /// Scratch of the matrix-vector path over a block of samples: [Re p; Im p; a; v; x] per
    /// sample (2·`me` + 3 values) and the rows per sample.
    scratch_p: Vec<f64>,
    scratch_y: Vec<f64>,
    /// Force the per-sample path (the slow twin of the matrix-vector path; tests only).
    pub per_sample_rows: bool,
    /// Output every `stride`-th sample of the stream only (1: every sample); see
    /// [`Plant::set_output_stride`].
    stride: usize,
    /// In the per-sample path, use the generic loop over runtime sizes instead of the one
    /// with sizes fixed at compile time (its slow twin; tests only).
    pub generic_rows: bool,
    n_out: usize,
    /// Observables after the force row.
    n_extra: usize,
    want_v: bool,
    want_x: bool,
    base: Base,
    fs: f64,
    /// Eigenvalues kept (one per conjugate pair), rad/s.
    pub eigenvalues: Vec<c64>,
}

/// φ₁(x) = (eˣ − 1)/x and φ₂(x) = (eˣ − 1 − x)/x², by series near 0.
pub fn phi12(x: c64) -> (c64, c64) {
    if math::norm(x) < 0.5 {
        // Σ xⁿ/(n+1)!, Σ xⁿ/(n+2)!: 25 terms reach f64 precision for |x| < 0.5.
        let mut p1 = c64::new(0.0, 0.0);
        let mut p2 = c64::new(0.0, 0.0);
        let mut term = c64::new(1.0, 0.0); // xⁿ/n!
        for n in 0..25 {
            p1 += term / (n as f64 + 1.0);
            p2 += term / ((n as f64 + 1.0) * (n as f64 + 2.0));
            term = term * x / (n as f64 + 1.0);
        }
        (p1, p2)
    } else {
        let e = math::cexp(x);
        let one = c64::new(1.0, 0.0);
        ((e - one) / x, (e - one - x) / (x * x))
    }
}

/// The complex modal form of the fixed-base system (see the module doc): Ã = V Λ V⁻¹ for the
/// scaled state z̃ = [s·M^½ y; M^½ ẏ], with one representative kept per conjugate pair. Shared by
/// [`ExactPlant`] and dp54's modal coordinates ([`Eom::use_modal`]).
pub(crate) struct ModalForm {
    /// √m of each free DOF, √kg.
    pub r: Vec<f64>,
    /// √m · g per free DOF: the scaled input B̃'s velocity rows (then σβ, the base velocity's,
    /// when the state carries it).
    rg: Vec<f64>,
    /// The displacement scale s = √max K̃_ii, 1/s.
    pub s: f64,
    /// Eigenvectors V (columns) of Ã.
    pub v: Mat<c64>,
    /// V⁻¹.
    pub vinv: Mat<c64>,
    /// Eigenvalues λ, 1/s.
    pub lam: Vec<c64>,
    /// The modes kept, with their weights: 2 for one of a conjugate pair, 1 for a real mode.
    pub keep: Vec<(usize, f64)>,
}

impl ModalForm {
    /// Diagonalize `eom`'s fixed-base system, checking the decomposition.
    pub(crate) fn new(eom: &Eom) -> Result<ModalForm, SimError> {
        ModalForm::from_matrices(
            &eom.m,
            &eom.k_ff,
            &eom.c_ff,
            &eom.g_real,
            (&eom.base_velocity_in, eom.beta),
        )
    }

    /// Diagonalize the fixed-base system of free-node masses `mass` (kg), stiffness `k_ff`
    /// (N/m) and damping `c_ff` (kg/s), checking the decomposition; `g` is the input's term in
    /// ÿ per free DOF (−1 for the prescribed acceleration). `base` = (ÿ's term per unit base
    /// velocity per free DOF, 1/s; β): when the first is not empty the state gains the base
    /// velocity as a last component, w̃ = σ v_b with σ = √Σm (the scale of M^½ ẏ) and
    /// ẇ̃ = σ β u, entering ÿ through column 2n. Its eigenvalue is 0 and its mode integrates the
    /// held drive exactly (φ₁(0) = 1, φ₂(0) = ½: the trapezoid, exact for a linear drive).
    pub(crate) fn from_matrices(
        mass: &[f64],
        k_ff: &Dense,
        c_ff: &Dense,
        g: &[f64],
        base: (&[f64], f64),
    ) -> Result<ModalForm, SimError> {
        let n = mass.len();
        let (vb, beta) = base;
        let nn = 2 * n + usize::from(!vb.is_empty());
        let r: Vec<f64> = mass.iter().map(|m| m.sqrt()).collect();
        let kd = |i: usize, j: usize| k_ff[i][j] / (r[i] * r[j]);
        let cd = |i: usize, j: usize| c_ff[i][j] / (r[i] * r[j]);
        let s = (0..n).map(|i| kd(i, i)).fold(0.0, f64::max).sqrt();
        if !(s.is_finite() && s > 0.0) {
            return Err(SimError::BadModel(
                "the free nodes have no stiffness to the driven ones".into(),
            ));
        }
        let mut a = crate::modal::scaled_state_matrix(n, s, kd, cd);
        let mut rg: Vec<f64> = r.iter().zip(g).map(|(r, g)| r * g).collect();
        if !vb.is_empty() {
            let sigma = mass.iter().sum::<f64>().sqrt();
            let mut aa = faer::Mat::<f64>::zeros(nn, nn);
            aa.as_mut().submatrix_mut(0, 0, 2 * n, 2 * n).copy_from(&a);
            for i in 0..n {
                aa[(n + i, 2 * n)] = r[i] * vb[i] / sigma;
            }
            a = aa;
            rg.push(sigma * beta);
        }
        let evd = crate::linalg::eigen(&a).map_err(|e| SimError::Decomposition(e.to_string()))?;
        // A (nearly) defective system has (nearly) parallel eigenvectors: V⁻¹ would amplify
        // rounding by κ(V) ≥ 1/σ_min(V), which the checks of V⁻¹V = I below do not see for a
        // triangular V. Past 1e8 the modal form would lose more than its 1e-8.
        if evd.sigma_min_bound < 1e-8 {
            return Err(SimError::Decomposition(format!(
                "the fixed-base system is (nearly) defective: its eigenvectors are dependent (σ_min(V) ≤ {:.2e})",
                std::f64::consts::SQRT_2 * evd.sigma_min_bound
            )));
        }
        let v = evd.vectors;
        let amax0 = (0..nn)
            .flat_map(|i| (0..nn).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)].abs())
            .fold(0.0, f64::max);
        // An eigenvalue at rounding level of |A| is a zero one (the coil charge's, which has no
        // stiffness): taken as exactly 0 so that it is neither growing nor half of a pair.
        let lam: Vec<c64> = (0..nn)
            .map(|j| evd.values[j])
            .map(|l| {
                if math::norm(l) <= 1e-12 * amax0 {
                    c64::new(0.0, 0.0)
                } else {
                    l
                }
            })
            .collect();
        let vinv = crate::linalg::ComplexLu::factor(&v)
            .map_err(|e| SimError::Decomposition(format!("eigenvectors: {e}")))?
            .inverse();
        // Check the decomposition: A V = V Λ and V⁻¹ V = I.
        let amax = amax0;
        let mut res = 0.0f64;
        let mut inv_res = 0.0f64;
        for i in 0..nn {
            for j in 0..nn {
                let mut av = c64::new(0.0, 0.0);
                let mut vv = c64::new(0.0, 0.0);
                for k in 0..nn {
                    av += v[(k, j)] * a[(i, k)];
                    vv += vinv[(i, k)] * v[(k, j)];
                }
                res = res.max(math::norm(av - v[(i, j)] * lam[j]));
                let id = if i == j { 1.0 } else { 0.0 };
                inv_res = inv_res.max(math::norm(vv - c64::new(id, 0.0)));
            }
        }
        if !(res <= 1e-10 * amax && inv_res <= 1e-8) {
            return Err(SimError::Decomposition(format!(
                "residual |AV − VΛ| = {res:.2e} (|A| = {amax:.2e}), |V⁻¹V − I| = {inv_res:.2e}"
            )));
        }
        // One representative per conjugate pair (weight 2), real eigenvalues weight 1.
        let tol = |l: c64| 1e-9 * math::norm(l).max(1e-300);
        let pos = lam.iter().filter(|l| l.im > tol(**l)).count();
        let neg = lam.iter().filter(|l| l.im < -tol(**l)).count();
        let keep: Vec<(usize, f64)> = if pos == neg {
            (0..nn)
                .filter_map(|j| {
                    let l = lam[j];
                    if l.im > tol(l) {
                        Some((j, 2.0))
                    } else if l.im < -tol(l) {
                        None
                    } else {
                        Some((j, 1.0))
                    }
                })
                .collect()
        } else {
            (0..nn).map(|j| (j, 1.0)).collect()
        };
        // Undamped modes (Re λ = 0) are fine; growing ones mean a non-physical model.
        if let Some(l) = lam.iter().find(|l| l.re > 1e-6 * math::norm(**l)) {
            return Err(SimError::BadModel(format!(
                "the fixed-base system is unstable (eigenvalue {l} 1/s)"
            )));
        }
        Ok(ModalForm {
            rg,
            r,
            s,
            v,
            vinv,
            lam,
            keep,
        })
    }

    /// b_j = (V⁻¹ B̃)_j, B̃ = [0; M^½ g] (g = −1: [0; −M^½ 1]), with σβ for the base velocity
    /// when the state carries it: mode j's input per unit input.
    pub(crate) fn input(&self, j: usize) -> c64 {
        let n = self.r.len();
        let mut b = c64::new(0.0, 0.0);
        for (i, &rg) in self.rg.iter().enumerate() {
            b += self.vinv[(j, n + i)] * rg;
        }
        b
    }
}

impl ExactPlant {
    /// Discretize `eom` at its sample rate.
    pub fn new(eom: &Eom) -> Result<ExactPlant, SimError> {
        let n = eom.n;
        let mf = ModalForm::new(eom)?;
        let (r, s, v, lam, keep) = (&mf.r, mf.s, &mf.v, &mf.lam, &mf.keep);
        let h = 1.0 / eom.fs;
        let m = keep.len();
        let mp = m.div_ceil(PAD) * PAD;
        let mut g1s = Vec::with_capacity(m);
        let mut phi_re = Vec::with_capacity(mp);
        let mut phi_im = Vec::with_capacity(mp);
        let mut gam_re = Vec::with_capacity(mp);
        let mut gam_im = Vec::with_capacity(mp);
        let mut g1_re = Vec::with_capacity(mp);
        let mut g1_im = Vec::with_capacity(mp);
        for &(j, _) in keep {
            let b = mf.input(j);
            let x = lam[j] * h;
            let e = math::cexp(x);
            let (p1, p2) = phi12(x);
            let g0 = b * (p1 - p2) * h;
            let g1 = b * p2 * h;
            let gam = e * g1 + g0;
            phi_re.push(e.re);
            phi_im.push(e.im);
            gam_re.push(gam.re);
            gam_im.push(gam.im);
            g1_re.push(g1.re);
            g1_im.push(g1.im);
            g1s.push(g1);
        }
        let padded = |mut x: Vec<f64>| {
            x.resize(mp, 0.0);
            x
        };
        // Output rows: c over kept modes (weights folded in), feedthrough d = Re(cᵀg1) + const.
        let mut c = Vec::new();
        let mut d = Vec::new();
        let mut adds = Vec::new();
        let mut make = |coef: &dyn Fn(usize) -> c64, d0: f64, add: Add| {
            let cs: Vec<c64> = keep.iter().map(|&(j, w)| coef(j) * w).collect();
            d.push(d0 + cs.iter().zip(&g1s).map(|(c, g)| (c * g).re).sum::<f64>());
            let pad = std::iter::repeat_n(0.0, mp - m);
            c.extend(cs.iter().map(|c| c.re).chain(pad.clone()));
            c.extend(cs.iter().map(|c| c.im).chain(pad));
            adds.push(add);
        };
        let zero = |_: usize| c64::new(0.0, 0.0);
        // Σ_j c_j q_j over the modes gives ẍ_i − f_i/m_i·u for the acceleration coefficients
        // below (the input's direct term B̃ is left out of V Λ q): `direct` puts it back.
        let accel = |i: usize| move |j: usize| v[(n + i, j)] * lam[j] / r[i];
        let vel = |i: usize| move |j: usize| v[(n + i, j)] / r[i];
        let disp = |i: usize| move |j: usize| v[(i, j)] / (s * r[i]);
        let direct = |i: usize| if eom.force_input { eom.fm[i] } else { 0.0 };
        // The driven DOFs move with the base only under a prescribed acceleration (β ≠ 0).
        let moving = eom.beta != 0.0;
        let (base_v, base_x) = if moving {
            (Add::BaseVelocity, Add::BaseDisplacement)
        } else {
            (Add::None, Add::None)
        };
        for node in &eom.outputs {
            match *node {
                OutNode::Free(i) => make(&accel(i), direct(i), Add::None),
                OutNode::Driven => make(&zero, eom.beta, Add::None),
            }
        }
        if eom.want_velocity {
            for node in &eom.outputs {
                match *node {
                    OutNode::Free(i) => make(&vel(i), 0.0, base_v),
                    OutNode::Driven => make(&zero, 0.0, base_v),
                }
            }
        }
        if eom.want_displacement {
            for node in &eom.outputs {
                match *node {
                    OutNode::Free(i) => make(&disp(i), 0.0, base_x),
                    OutNode::Driven => make(&zero, 0.0, base_x),
                }
            }
        }
        let obs = |row: &ObsRow, j: usize| {
            let mut acc = c64::new(0.0, 0.0);
            for &(i, w) in &row.accel {
                acc += accel(i)(j) * w;
            }
            for &(i, w) in &row.vel {
                acc += vel(i)(j) * w;
            }
            for &(i, w) in &row.disp {
                acc += disp(i)(j) * w;
            }
            acc
        };
        match &eom.force_obs {
            None => {
                let force = |j: usize| {
                    let mut acc = c64::new(0.0, 0.0);
                    for i in 0..n {
                        acc += v[(n + i, j)] * r[i];
                    }
                    acc * lam[j]
                };
                make(&force, eom.m_driven, Add::None);
            }
            Some(row) => make(&|j| obs(row, j), row.input + row.direct, Add::None),
        }
        for row in &eom.observables {
            make(&|j| obs(row, j), row.input + row.direct, Add::None);
        }
        let rows_pad = adds.len().div_ceil(PAD) * PAD;
        // Columns: Re p of the first `me` modes, then Im p of the same; the inert padding
        // modes beyond `me` are left out (their p stays 0).
        let me = m.div_ceil(2) * 2;
        let zlen = 2 * me + 3;
        let mut cmat_t = vec![0.0; zlen * rows_pad];
        for r in 0..adds.len() {
            let row = &c[2 * r * mp..2 * (r + 1) * mp];
            for i in 0..me {
                cmat_t[i * rows_pad + r] = row[i];
                cmat_t[(me + i) * rows_pad + r] = -row[mp + i];
            }
            cmat_t[2 * me * rows_pad + r] = d[r];
            let at = match adds[r] {
                Add::None => None,
                Add::BaseVelocity => Some(2 * me + 1),
                Add::BaseDisplacement => Some(2 * me + 2),
            };
            if let Some(j) = at {
                cmat_t[j * rows_pad + r] = 1.0;
            }
        }
        Ok(ExactPlant {
            p_re: vec![0.0; mp],
            p_im: vec![0.0; mp],
            phi_re: padded(phi_re),
            phi_im: padded(phi_im),
            gam_re: padded(gam_re),
            gam_im: padded(gam_im),
            g1_re: padded(g1_re),
            g1_im: padded(g1_im),
            c,
            d,
            cmat_t,
            rows_pad,
            me,
            scratch_p: vec![0.0; zlen * ROW_BLOCK + PAD],
            scratch_y: vec![0.0; rows_pad * ROW_BLOCK],
            per_sample_rows: false,
            generic_rows: false,
            stride: 1,
            add: adds,
            mp,
            n_out: eom.outputs.len(),
            n_extra: eom.observables.len(),
            want_v: eom.want_velocity,
            want_x: eom.want_displacement,
            base: Base::new(eom.fs),
            fs: eom.fs,
            eigenvalues: keep.iter().map(|&(j, _)| lam[j]).collect(),
        })
    }
}

/// Which output path [`Stream`] compiles.
trait Rows {
    const MANY: bool;
}
/// A dot product per row.
struct PerRow;
/// One matrix-vector product over all rows.
struct AllRows;
impl Rows for PerRow {
    const MANY: bool = false;
}
impl Rows for AllRows {
    const MANY: bool = true;
}

/// The streaming loop as a [`pulp::WithSimd`] operation, monomorphized per instruction set and
/// run inside pulp's `#[target_feature]` function. Per sample: the modal update
/// p ← e^{λh} p + γ a_prev (or the rest state p = −g1 a₀ at the first sample), then every output
/// row y = d·a + Re(cᵀp) + base term, written at `dest[row][k]`. The lanes are independent modes;
/// each row's dot product is summed in the logical lanes of [`crate::simd`], so every CPU gives
/// the same bits.
struct Stream<'a, 'b, M: Rows> {
    plant: &'a mut ExactPlant,
    drive: &'a [f64],
    dest: &'a mut [&'b mut [f64]],
    /// Every row of a sample by one matrix-vector product over the rows (see
    /// [`ExactPlant::advance`]) instead of a dot product per row. A type parameter so that each
    /// path is compiled on its own.
    _many: std::marker::PhantomData<M>,
}

impl<M: Rows> pulp::WithSimd for Stream<'_, '_, M> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let pl = self.plant;
        if !pl.generic_rows {
            let nv = pl.mp / (std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>());
            macro_rules! fixed {
                ($($nv:literal),*) => {
                    match (nv, self.dest.len(), M::MANY) {
                        $(
                            ($nv, 1, false) => return per_row_fixed::<S, $nv, 1>(simd, pl, self.drive, self.dest),
                            ($nv, 2, false) => return per_row_fixed::<S, $nv, 2>(simd, pl, self.drive, self.dest),
                            ($nv, 3, false) => return per_row_fixed::<S, $nv, 3>(simd, pl, self.drive, self.dest),
                            ($nv, 4, false) => return per_row_fixed::<S, $nv, 4>(simd, pl, self.drive, self.dest),
                            ($nv, 5, false) => return per_row_fixed::<S, $nv, 5>(simd, pl, self.drive, self.dest),
                            ($nv, _, true) => return all_rows_fixed::<S, $nv>(simd, pl, self.drive, self.dest),
                        )*
                        _ => {}
                    }
                };
            }
            fixed!(1, 2, 3, 4, 5, 6, 7, 8);
        }
        let mp = pl.mp;
        let (fr, _) = S::as_simd_f64s(&pl.phi_re);
        let (fi, _) = S::as_simd_f64s(&pl.phi_im);
        let (gr, _) = S::as_simd_f64s(&pl.gam_re);
        let (gi, _) = S::as_simd_f64s(&pl.gam_im);
        let (pr, _) = S::as_mut_simd_f64s(&mut pl.p_re);
        let (pi, _) = S::as_mut_simd_f64s(&mut pl.p_im);
        let nv = pr.len();
        let me = pl.me;
        // The matrix-vector path fills a block of modal states, then does the rows of the
        // whole block; `kb` is the sample index within the block.
        let (mut kb, mut j) = (0, 0);
        let mut emit = Emit::new(pl.base.k, pl.stride);
        let len = self.drive.len();
        for (k, &u) in self.drive.iter().enumerate() {
            if pl.base.started() {
                let u0 = simd.splat_f64s(pl.base.u_prev);
                for i in 0..nv {
                    let nfi = simd.neg_f64s(fi[i]);
                    (pr[i], pi[i]) =
                        mode_step(simd, [fr[i], nfi, fi[i], gr[i], gi[i]], pr[i], pi[i], u0);
                }
            } else {
                // At rest: q = 0, so p = −g1 a₀.
                let (g1r, _) = S::as_simd_f64s(&pl.g1_re);
                let (g1i, _) = S::as_simd_f64s(&pl.g1_im);
                let mu = simd.splat_f64s(-u);
                for i in 0..nv {
                    pr[i] = simd.mul_f64s(g1r[i], mu);
                    pi[i] = simd.mul_f64s(g1i[i], mu);
                }
            }
            pl.base.push(u);
            let (vd, xd) = (pl.base.vd, pl.base.xd);
            let out = emit.take(k);
            if M::MANY {
                let zl = 2 * me + 3;
                if out {
                    let zs = &mut pl.scratch_p[zl * kb..];
                    store_state::<S>(zs, me, pr, pi, [u, vd, xd]);
                    kb += 1;
                }
                if kb == ROW_BLOCK || (k + 1 == len && kb > 0) {
                    let (cm, rp) = (&pl.cmat_t, pl.rows_pad);
                    let (zs, ys) = (&pl.scratch_p[..zl * kb], &mut pl.scratch_y);
                    flush_rows(simd, cm, rp, zs, zl, ys, self.dest, j, kb);
                    j += kb;
                    kb = 0;
                }
                continue;
            }
            if !out {
                continue;
            }
            for (r, row) in self.dest.iter_mut().enumerate() {
                let (cr, _) = S::as_simd_f64s(&pl.c[2 * r * mp..(2 * r + 1) * mp]);
                let (ci, _) = S::as_simd_f64s(&pl.c[(2 * r + 1) * mp..(2 * r + 2) * mp]);
                let dot = row_dot(simd, cr, pr, pi, |i| simd.neg_f64s(ci[i]));
                row[j] = pl.d[r] * u
                    + dot
                    + match pl.add[r] {
                        Add::None => 0.0,
                        Add::BaseVelocity => vd,
                        Add::BaseDisplacement => xd,
                    };
            }
            j += 1;
        }
    }
}

/// Which samples of one `advance` call are output: those whose index in the whole stream is a
/// multiple of the output stride.
struct Emit {
    next: usize,
    stride: usize,
}

impl Emit {
    /// For a call whose first sample has stream index `k`.
    fn new(k: u64, stride: usize) -> Emit {
        let s = stride as u64;
        Emit {
            next: ((s - k % s) % s) as usize,
            stride,
        }
    }

    /// How many of `len` samples starting at stream index `k` are output.
    fn count(k: u64, len: usize, stride: usize) -> usize {
        let first = Emit::new(k, stride).next;
        if first >= len {
            0
        } else {
            (len - 1 - first) / stride + 1
        }
    }

    /// Whether local sample `i` (called in order) is output.
    #[inline(always)]
    fn take(&mut self, i: usize) -> bool {
        if i == self.next {
            self.next += self.stride;
            true
        } else {
            false
        }
    }
}

/// The modal state and its update coefficients for `NV` SIMD vectors of modes, held in
/// registers for a whole stream.
struct Modal<S: pulp::Simd, const NV: usize> {
    fr: [S::f64s; NV],
    /// −Im e^{λh}.
    nfi: [S::f64s; NV],
    fi: [S::f64s; NV],
    gr: [S::f64s; NV],
    gi: [S::f64s; NV],
    pr: [S::f64s; NV],
    pi: [S::f64s; NV],
}

/// `NV` SIMD vectors from the start of `x`.
#[inline(always)]
fn load<S: pulp::Simd, const NV: usize>(x: &[f64]) -> [S::f64s; NV] {
    let (v, _) = S::as_simd_f64s(x);
    std::array::from_fn(|i| v[i])
}

impl<S: pulp::Simd, const NV: usize> Modal<S, NV> {
    #[inline(always)]
    fn new(simd: S, pl: &ExactPlant) -> Self {
        let fi = load::<S, NV>(&pl.phi_im);
        Modal {
            fr: load::<S, NV>(&pl.phi_re),
            nfi: std::array::from_fn(|i| simd.neg_f64s(fi[i])),
            fi,
            gr: load::<S, NV>(&pl.gam_re),
            gi: load::<S, NV>(&pl.gam_im),
            pr: load::<S, NV>(&pl.p_re),
            pi: load::<S, NV>(&pl.p_im),
        }
    }

    /// The state at rest before the first sample `a0`: q = 0, so p = −g1 a₀.
    #[inline(always)]
    fn rest(&mut self, simd: S, pl: &ExactPlant, a0: f64) {
        let (g1r, g1i) = (load::<S, NV>(&pl.g1_re), load::<S, NV>(&pl.g1_im));
        let mu = simd.splat_f64s(-a0);
        for i in 0..NV {
            self.pr[i] = simd.mul_f64s(g1r[i], mu);
            self.pi[i] = simd.mul_f64s(g1i[i], mu);
        }
    }

    /// p ← e^{λh} p + γ a_prev, by fused multiply-adds (the state's dependency chain is two
    /// of them per sample).
    #[inline(always)]
    fn step(&mut self, simd: S, a_prev: f64) {
        let u0 = simd.splat_f64s(a_prev);
        for i in 0..NV {
            let c = [self.fr[i], self.nfi[i], self.fi[i], self.gr[i], self.gi[i]];
            (self.pr[i], self.pi[i]) = mode_step(simd, c, self.pr[i], self.pi[i], u0);
        }
    }

    /// Write the state back to the plant.
    #[inline(always)]
    fn store(&self, pl: &mut ExactPlant) {
        S::as_mut_simd_f64s(&mut pl.p_re).0[..NV].copy_from_slice(&self.pr);
        S::as_mut_simd_f64s(&mut pl.p_im).0[..NV].copy_from_slice(&self.pi);
    }
}

/// One SIMD vector of modes advanced one step, p ← e^{λh} p + γ a_prev, by fused multiply-adds
/// (the state's dependency chain is two of them per sample): `c` = [Re e^{λh}, −Im e^{λh},
/// Im e^{λh}, Re γ, Im γ] of those modes, `u0` = a_prev in every lane. Every path of the stream
/// steps the modes through it, so they give the same bits at every SIMD width.
#[inline(always)]
fn mode_step<S: pulp::Simd>(
    simd: S,
    c: [S::f64s; 5],
    pr: S::f64s,
    pi: S::f64s,
    u0: S::f64s,
) -> (S::f64s, S::f64s) {
    let [fr, nfi, fi, gr, gi] = c;
    let re = simd.mul_add_f64s(nfi, pi, simd.mul_f64s(gr, u0));
    let im = simd.mul_add_f64s(fi, pr, simd.mul_f64s(gi, u0));
    (simd.mul_add_f64s(fr, pr, re), simd.mul_add_f64s(fr, pi, im))
}

/// Re(cᵀp) = Σ Re c·Re p + Σ (−Im c)·Im p of one output row over the padded modes, in the
/// logical lanes of [`crate::simd`] (mode m in lane m mod 8, the Re and Im chains apart and
/// added per lane, then the fixed tree), so equal at every SIMD width: `cr` the row's Re c,
/// `nci(i)` its −Im c of vector i.
#[inline(always)]
fn row_dot<S: pulp::Simd>(
    simd: S,
    cr: &[S::f64s],
    pr: &[S::f64s],
    pi: &[S::f64s],
    nci: impl Fn(usize) -> S::f64s,
) -> f64 {
    let g = crate::simd::groups::<S>();
    let zero = simd.splat_f64s(0.0);
    let mut acc = [zero; crate::simd::LOGICAL_LANES];
    let mut acc2 = [zero; crate::simd::LOGICAL_LANES];
    for i in 0..pr.len() {
        let q = i % g;
        if i < g {
            acc[q] = simd.mul_f64s(cr[i], pr[i]);
            acc2[q] = simd.mul_f64s(nci(i), pi[i]);
        } else {
            acc[q] = simd.mul_add_f64s(cr[i], pr[i], acc[q]);
            acc2[q] = simd.mul_add_f64s(nci(i), pi[i], acc2[q]);
        }
    }
    for q in 0..g {
        acc[q] = simd.add_f64s(acc[q], acc2[q]);
    }
    crate::simd::reduce8(simd, &acc)
}

/// The base term of an output row.
#[inline(always)]
fn base_term(add: Add, base: &Base) -> f64 {
    match add {
        Add::None => 0.0,
        Add::BaseVelocity => base.vd,
        Add::BaseDisplacement => base.xd,
    }
}

/// The per-row path with the mode vectors (`NV` SIMD vectors) and the `R` output rows fixed at
/// compile time, so that the modal state and every coefficient stay in registers for the whole
/// stream. The generic loop of [`Stream`] is its slow twin.
#[inline(always)]
fn per_row_fixed<S: pulp::Simd, const NV: usize, const R: usize>(
    simd: S,
    pl: &mut ExactPlant,
    drive: &[f64],
    dest: &mut [&mut [f64]],
) {
    let len = drive.len();
    if len == 0 {
        return;
    }
    let mp = pl.mp;
    let mut modal = Modal::<S, NV>::new(simd, pl);
    let cr: [[S::f64s; NV]; R] = std::array::from_fn(|r| load::<S, NV>(&pl.c[2 * r * mp..]));
    let nci: [[S::f64s; NV]; R] = std::array::from_fn(|r| {
        let ci = load::<S, NV>(&pl.c[(2 * r + 1) * mp..]);
        std::array::from_fn(|i| simd.neg_f64s(ci[i]))
    });
    let d: [f64; R] = std::array::from_fn(|r| pl.d[r]);
    let add: [Add; R] = std::array::from_fn(|r| pl.add[r]);
    let rows: [&mut [f64]; R] = {
        let n = Emit::count(pl.base.k, len, pl.stride);
        let mut it = dest.iter_mut();
        std::array::from_fn(|_| &mut it.next().expect("R rows")[..n])
    };
    if !pl.base.started() {
        modal.rest(simd, pl, drive[0]);
    }
    let mut base = pl.base.clone();
    let mut emit = Emit::new(base.k, pl.stride);
    let mut j = 0;
    for (k, &u) in drive.iter().enumerate() {
        if base.started() {
            modal.step(simd, base.u_prev);
        }
        base.push(u);
        if !emit.take(k) {
            continue;
        }
        for r in 0..R {
            let dot = row_dot(simd, &cr[r], &modal.pr, &modal.pi, |i| nci[r][i]);
            rows[r][j] = d[r] * u + dot + base_term(add[r], &base);
        }
        j += 1;
    }
    pl.base = base;
    modal.store(pl);
}

/// The matrix-vector path (see [`ExactPlant::advance`]) with the mode vectors fixed at compile
/// time: the modal state stays in registers, [Re p; Im p] of a block of samples is stored and
/// all rows of the block are computed by [`super::eom::dense_matvec_block`].
#[inline(always)]
fn all_rows_fixed<S: pulp::Simd, const NV: usize>(
    simd: S,
    pl: &mut ExactPlant,
    drive: &[f64],
    dest: &mut [&mut [f64]],
) {
    let len = drive.len();
    if len == 0 {
        return;
    }
    let me = pl.me;
    let zl = 2 * me + 3;
    let mut modal = Modal::<S, NV>::new(simd, pl);
    if !pl.base.started() {
        modal.rest(simd, pl, drive[0]);
    }
    let mut base = pl.base.clone();
    let mut emit = Emit::new(base.k, pl.stride);
    let (mut kb, mut j0) = (0, 0);
    for (k, &u) in drive.iter().enumerate() {
        if base.started() {
            modal.step(simd, base.u_prev);
        }
        base.push(u);
        if emit.take(k) {
            let zs = &mut pl.scratch_p[zl * kb..];
            store_state::<S>(zs, me, &modal.pr, &modal.pi, [u, base.vd, base.xd]);
            kb += 1;
        }
        if kb == ROW_BLOCK || (k + 1 == len && kb > 0) {
            let (cm, rp) = (&pl.cmat_t, pl.rows_pad);
            let (zs, ys) = (&pl.scratch_p[..zl * kb], &mut pl.scratch_y);
            flush_rows(simd, cm, rp, zs, zl, ys, dest, j0, kb);
            j0 += kb;
            kb = 0;
        }
    }
    pl.base = base;
    modal.store(pl);
}

/// One sample's column of the matrix-vector path, [Re p; Im p; a; v; x], into the start of `zs`:
/// the first `me` modes by whole-vector stores. The last vector of Re p spills inert zeros
/// into Im p's place (overwritten next) and Im p's into the next sample's (overwritten then;
/// the buffer has a vector of slack); `ext` is written last. A slice copy here was a memmove
/// call per sample.
#[inline(always)]
fn store_state<S: pulp::Simd>(
    zs: &mut [f64],
    me: usize,
    pr: &[S::f64s],
    pi: &[S::f64s],
    ext: [f64; 3],
) {
    let lanes = std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>();
    for (half, src) in [(0, pr), (me, pi)] {
        for (v, x) in src.iter().take(me.div_ceil(lanes)).enumerate() {
            let at = half + v * lanes;
            S::as_mut_simd_f64s(&mut zs[at..at + lanes]).0[0] = *x;
        }
    }
    zs[2 * me..2 * me + 3].copy_from_slice(&ext);
}

/// All rows of the `kn` stored columns `zs` (`zl` values each) by one block matrix-vector
/// product with `cmat_t`, written to `dest[..][j0..j0 + kn]`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn flush_rows<S: pulp::Simd>(
    simd: S,
    cmat_t: &[f64],
    rows_pad: usize,
    zs: &[f64],
    zl: usize,
    ys: &mut [f64],
    dest: &mut [&mut [f64]],
    j0: usize,
    kn: usize,
) {
    let (yv, _) = S::as_mut_simd_f64s(&mut ys[..rows_pad * kn]);
    super::eom::dense_matvec_block(simd, cmat_t, rows_pad, zs, zl, yv);
    write_rows(ys, rows_pad, dest, j0, kn);
}

/// Rows of a block of `kn` samples from the matrix-vector scratch (`ys`: `rows_pad` values per
/// sample, every term included) into `dest[..][k0..k0 + kn]`.
#[inline(always)]
fn write_rows(ys: &[f64], rows_pad: usize, dest: &mut [&mut [f64]], k0: usize, kn: usize) {
    for (r, row) in dest.iter_mut().enumerate() {
        for (o, y) in row[k0..k0 + kn].iter_mut().zip(ys.chunks_exact(rows_pad)) {
            *o = y[r];
        }
    }
}

impl Plant for ExactPlant {
    fn advance(&mut self, drive: &[f64], out: &mut SimOutput) -> Result<(), SimError> {
        self.base.check(drive)?;
        let len = Emit::count(self.base.k, drive.len(), self.stride);
        let grow = |v: &mut Vec<f64>| -> std::ops::Range<usize> {
            let start = v.len();
            v.resize(start + len, 0.0);
            start..start + len
        };
        // Destination slices in row order: accelerations, velocities, displacements, force.
        let mut dest: Vec<&mut [f64]> = Vec::with_capacity(self.d.len());
        let n = self.n_out;
        for v in out.accel.iter_mut().take(n) {
            let r = grow(v);
            dest.push(&mut v[r]);
        }
        if self.want_v {
            for v in out.velocity.iter_mut().take(n) {
                let r = grow(v);
                dest.push(&mut v[r]);
            }
        }
        if self.want_x {
            for v in out.displacement.iter_mut().take(n) {
                let r = grow(v);
                dest.push(&mut v[r]);
            }
        }
        let r = grow(&mut out.force);
        dest.push(&mut out.force[r]);
        for v in out.extra.iter_mut().take(self.n_extra) {
            let r = grow(v);
            dest.push(&mut v[r]);
        }
        debug_assert_eq!(dest.len(), self.d.len());
        let per_row = if self.generic_rows {
            dest.len() < MATVEC_MIN_ROWS
        } else {
            dest.len() <= PER_ROW_FIXED_MAX
        };
        if per_row || self.per_sample_rows {
            crate::simd::dispatch(Stream {
                plant: self,
                drive,
                dest: &mut dest,
                _many: std::marker::PhantomData::<PerRow>,
            });
            return Ok(());
        }
        // Many rows: all rows of a sample at once, as the matrix-vector product
        // [Re c; −Im c]ᵀ·[Re p; Im p] vectorized over the rows.
        crate::simd::dispatch(Stream {
            plant: self,
            drive,
            dest: &mut dest,
            _many: std::marker::PhantomData::<AllRows>,
        });
        Ok(())
    }
    fn time(&self) -> f64 {
        self.base.time()
    }
    fn set_output_stride(&mut self, stride: usize) -> bool {
        self.stride = stride.max(1);
        true
    }

    fn stats(&self) -> StepStats {
        StepStats {
            accepted: self.base.k.saturating_sub(1),
            ..StepStats::default()
        }
    }

    fn samples(&self) -> u64 {
        self.base.k
    }
}

impl ExactPlant {
    /// Sample rate, Hz.
    pub fn fs(&self) -> f64 {
        self.fs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::sim::{SimOptions, drive};

    /// The matrix-vector path equals its slow twin, the per-sample dot products, for every
    /// row (accelerations, velocities, displacements, force) across block and call boundaries.
    /// Tolerance 1e-12 of each row's rms: the two sum the same products in different orders.
    #[test]
    fn matrix_vector_rows_equal_per_sample_rows() {
        // 18 rows (the samples-in-blocks kernel) and 52 rows (one sample at a time).
        for all in [false, true] {
            rows_agree(all, |p| p.per_sample_rows = true);
        }
    }

    /// The stream loops with their sizes fixed at compile time (registers) equal the generic
    /// loop over runtime sizes to the bit: the per-row path (2 rows: one channel and the force)
    /// and the matrix-vector path (18 and 52 rows). Which of the two runs depends on the SIMD
    /// width (the fixed sizes are counted in vectors), so they must not differ.
    #[test]
    fn fixed_size_streams_equal_the_generic_loop() {
        rows_agree_with(&[7], false, |p| p.generic_rows = true);
        for all in [false, true] {
            rows_agree(all, |p| p.generic_rows = true);
        }
    }

    /// Output stride k gives exactly every k-th sample of the full stream (from the stream's
    /// sample 0, across calls whose lengths are not multiples of k), on every path: per row
    /// (2 rows), matrix-vector (18 rows), and the generic loops of both.
    #[test]
    fn output_stride_equals_every_kth_sample() {
        let m = Model::los_alamos();
        let all: Vec<usize> = m.channels.iter().map(|c| c.node).collect();
        for (nodes, generic) in [
            (vec![7], false),
            (vec![7], true),
            (all.clone(), false),
            (all, true),
        ] {
            let opts = SimOptions {
                outputs: nodes,
                ..SimOptions::default()
            };
            let eom = Eom::new(&m, &opts, None).unwrap();
            let mut full = ExactPlant::new(&eom).unwrap();
            full.generic_rows = generic;
            let mut strided = full.clone();
            assert!(strided.set_output_stride(3));
            let u = drive::white_noise(2000, opts.fs, 10.0, 2000.0, crate::units::G, 4);
            let (mut a, mut b) = (SimOutput::for_options(&opts), SimOutput::for_options(&opts));
            for blk in u.chunks(700) {
                full.advance(blk, &mut a).unwrap();
                strided.advance(blk, &mut b).unwrap();
            }
            let every = |x: &[f64]| x.iter().step_by(3).copied().collect::<Vec<f64>>();
            assert_eq!(b.force.len(), 667);
            assert_eq!(b.force, every(&a.force));
            for (x, y) in a.accel.iter().zip(&b.accel) {
                assert_eq!(*y, every(x));
            }
        }
    }

    fn rows_agree(all: bool, twin: impl Fn(&mut ExactPlant)) {
        let m = Model::los_alamos();
        let nodes: Vec<usize> = m.channels.iter().map(|c| c.node).collect();
        rows_agree_with(&nodes, all, twin);
    }

    fn rows_agree_with(nodes: &[usize], all: bool, twin: impl Fn(&mut ExactPlant)) {
        rows_agree_drive(nodes, all, crate::model::DriveKind::Acceleration, twin)
    }

    /// The physical drive path's control plant: one channel, the coil force and the drive
    /// path's three observables, 5 rows on the per-row path fixed at compile time, against the
    /// generic matrix-vector path (where generic sizes put 5 rows) and the generic per-row loop
    /// (same tolerance as above).
    #[test]
    fn five_row_drive_path_plant_equals_its_twins() {
        let drive = crate::model::DriveKind::Voltage;
        rows_agree_drive(&[7], false, drive, |p| p.generic_rows = true);
        rows_agree_drive(&[7], false, drive, |p| {
            p.generic_rows = true;
            p.per_sample_rows = true;
        });
    }

    fn rows_agree_drive(
        nodes: &[usize],
        all: bool,
        drive: crate::model::DriveKind,
        twin: impl Fn(&mut ExactPlant),
    ) {
        let opts = SimOptions {
            outputs: nodes.to_vec(),
            want_velocity: all,
            want_displacement: all,
            drive,
            ..SimOptions::default()
        };
        let m = Model::los_alamos();
        let eom = Eom::new(&m, &opts, None).unwrap();
        let mut fast = ExactPlant::new(&eom).unwrap();
        let mut slow = fast.clone();
        twin(&mut slow);
        // The generic loop of the same path (per row, or matrix-vector) must give the same
        // bits; the other path sums in another order. (The test flag also moves the switch
        // between the paths; without it the path depends on the row count alone.)
        let rows = fast.d.len();
        let bits = slow.generic_rows
            && !slow.per_sample_rows
            && (rows <= PER_ROW_FIXED_MAX) == (rows < MATVEC_MIN_ROWS);
        let u = drive::white_noise(3000, opts.fs, 10.0, 2000.0, crate::units::G, 3);
        let (mut a, mut b) = (SimOutput::for_options(&opts), SimOutput::for_options(&opts));
        for blk in u.chunks(700) {
            fast.advance(blk, &mut a).unwrap();
            slow.advance(blk, &mut b).unwrap();
        }
        let series = |o: &SimOutput| -> Vec<Vec<f64>> {
            let mut v: Vec<Vec<f64>> = o.accel.clone();
            v.extend(o.velocity.iter().cloned());
            v.extend(o.displacement.iter().cloned());
            v.push(o.force.clone());
            v.extend(o.extra.iter().cloned());
            v
        };
        let (sa, sb) = (series(&a), series(&b));
        let per = if all { 3 } else { 1 };
        assert_eq!(
            sa.len(),
            per * nodes.len() + 1 + crate::model::system::observable_count(drive)
        );
        for (x, y) in sa.iter().zip(&sb) {
            assert_eq!(x.len(), u.len());
            let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
            let worst = x
                .iter()
                .zip(y)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(worst <= 1e-12 * rms, "worst {worst:.3e} vs rms {rms:.3e}");
            if bits {
                assert_eq!(x, y, "the twin differs in its bits");
            }
        }
    }
}
