//! Complex modes of the base-driven assembly in pole–residue form: the closed form that modal
//! identification of drive-referenced FRFs should recover, and the model side of updating from
//! identified modes.
//!
//! # Conventions
//!
//! * e^{+iωt}; s = iω on the frequency axis; poles λ_r in rad/s with Im λ_r > 0 listed (their
//!   conjugates are implied). Natural frequency f_r = |λ_r| / 2π in Hz, damping ratio
//!   ζ_r = −Re λ_r / |λ_r|.
//! * The FRF is the acceleration of every node per unit acceleration of the driven nodes (all
//!   driven nodes move together, as in [`crate::frf`]), dimensionless:
//!   H_p(s) = D_p + Σ_r [R_pr / (s − λ_r) + R̄_pr / (s − λ̄_r)].
//!   With Q(s) = s²M + sC + K on the free DOFs, k₁ = K_fd·1, c₁ = C_fd·1 and the eigenpairs
//!   (λ_r, φ_r) of Q(λ)φ = 0 normalized by a_r = φ_rᵀ(2λ_r M + C)φ_r (plain transpose):
//!   H_f(s) = −Q(s)⁻¹(k₁ + s c₁) gives R_r = −φ_r (φ_rᵀk₁ + λ_r φ_rᵀc₁) / a_r and the
//!   feedthrough D = −Σ_{all 2n modes} φ_r φ_rᵀc₁ / a_r (real). Driven nodes have H ≡ 1 (D = 1,
//!   no residues).
//! * The poles are the fixed-base (driven nodes held) modes of the damped model. A mode whose
//!   residues vanish at every node (φᵀk₁ = φᵀc₁ = 0, e.g. the left–right antisymmetric modes
//!   under the symmetric drive) is kept in the list with [`DrivenMode::excited`] `false`: it is
//!   not identifiable from drive-referenced data.
//!
//! The eigenproblem is solved with [`crate::linalg::eigen`] on the balanced first-order form in mass-scaled
//! coordinates (as [`crate::frf::modal_sum`] does, written independently here so that the two
//! can check each other through [`DrivenModes::response`] vs [`crate::frf::FrfSolver`]).

use std::f64::consts::PI;

use faer::c64;

use crate::math;
use crate::model::Model;

/// One complex mode (Im λ > 0) of the base-driven system.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenMode {
    /// Pole λ, rad/s.
    pub lambda: c64,
    /// Natural frequency |λ|/2π, Hz.
    pub frequency_hz: f64,
    /// Damping ratio −Re λ / |λ|.
    pub damping_ratio: f64,
    /// Residue of H_p at λ for every node (model order), 1/s.
    pub residues: Vec<c64>,
    /// Complex mode shape φ_r at every node (zero at driven nodes), scaled so that its largest
    /// component is 1.
    pub shape: Vec<c64>,
    /// Whether the drive excites the mode (some residue above 1e-9 of the largest residue of
    /// any mode, relative to the pole's size).
    pub excited: bool,
}

/// All complex modes of the base-driven system of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenModes {
    /// Node labels (model order): the index of [`DrivenMode::residues`].
    pub nodes: Vec<String>,
    /// Modes with Im λ > 0, ascending frequency.
    pub modes: Vec<DrivenMode>,
    /// Feedthrough D_p of every node (dimensionless).
    pub feedthrough: Vec<f64>,
}

/// One signal's pole–residue form ([`DrivenModes::signal`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalModes {
    /// Poles λ_r (Im λ > 0), rad/s.
    pub poles: Vec<c64>,
    /// The signal's residue at each pole, 1/s.
    pub residues: Vec<c64>,
    /// Its feedthrough.
    pub feedthrough: f64,
}

impl SignalModes {
    /// The signal at `f_hz`: D + Σ_r [R_r/(s − λ_r) + R̄_r/(s − λ̄_r)].
    pub fn at(&self, f_hz: f64) -> c64 {
        let s = c64::new(0.0, 2.0 * PI * f_hz);
        let mut out = c64::new(self.feedthrough, 0.0);
        for (l, r) in self.poles.iter().zip(&self.residues) {
            out += r * (s - l).inv() + r.conj() * (s - l.conj()).inv();
        }
        out
    }
}

/// Errors of the driven complex-mode solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DrivenError {
    /// No driven nodes, or no free ones.
    #[error("the model needs driven nodes and free nodes for a base-driven response")]
    NoDrive,
    /// The eigensolver failed or a mode has no normalization (defective system).
    #[error("the complex eigenproblem of the free DOFs failed: {0}")]
    Eigen(String),
}

impl DrivenError {
    /// Whether this is a numerical failure (the complex eigenproblem failed).
    pub fn is_numerical(&self) -> bool {
        matches!(self, DrivenError::Eigen(_))
    }
}

impl DrivenModes {
    /// H of every node at `f_hz` from the pole–residue form (model order).
    pub fn response(&self, f_hz: f64) -> Vec<c64> {
        let s = c64::new(0.0, 2.0 * PI * f_hz);
        let mut out: Vec<c64> = self.feedthrough.iter().map(|&d| c64::new(d, 0.0)).collect();
        for m in &self.modes {
            let a = (s - m.lambda).inv();
            let b = (s - m.lambda.conj()).inv();
            for (o, r) in out.iter_mut().zip(&m.residues) {
                *o += r * a + r.conj() * b;
            }
        }
        out
    }

    /// The pole–residue form of a linear combination Σ w_p H_p of the DOFs' responses (a
    /// channel that reads several DOFs, e.g. a hybrid table point): one residue per mode, so
    /// that each evaluation costs O(modes) instead of O(modes × DOFs).
    pub fn signal(&self, weights: &[(usize, f64)]) -> SignalModes {
        SignalModes {
            poles: self.modes.iter().map(|m| m.lambda).collect(),
            residues: self
                .modes
                .iter()
                .map(|m| weights.iter().map(|&(p, w)| m.residues[p] * w).sum())
                .collect(),
            feedthrough: weights.iter().map(|&(p, w)| self.feedthrough[p] * w).sum(),
        }
    }

    /// Index of a node label.
    pub fn node(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n == name)
    }
}

/// The complex modes of `model`'s base-driven system.
///
/// # Errors
/// [`DrivenError::NoDrive`] without driven or free nodes; [`DrivenError::Eigen`] when the
/// eigensolver fails or a mode cannot be normalized.
pub fn driven_modes(model: &Model) -> Result<DrivenModes, DrivenError> {
    let names: Vec<String> = model.nodes.iter().map(|n| n.name.clone()).collect();
    driven_modes_of(
        &names,
        &model.masses(),
        &model.stiffness(),
        &model.damping(),
        &model.driven,
    )
}

/// The complex modes of a base-driven system given by its matrices: DOF labels `names`, the
/// diagonal of M (`m`), full K and C, and the driven DOFs (all following one prescribed
/// acceleration). [`driven_modes`] for a lumped model; a reduced hybrid system
/// ([`crate::model::hybrid::Hybrid::system`] with the ideal drive: unit modal masses, so M
/// stays diagonal) passes its own. The residues are per DOF (a hybrid's modal coordinates
/// included).
///
/// # Errors
/// As [`driven_modes`].
pub fn driven_modes_of(
    names: &[String],
    m: &[f64],
    k: &crate::model::Dense,
    c: &crate::model::Dense,
    driven: &[usize],
) -> Result<DrivenModes, DrivenError> {
    let free: Vec<usize> = (0..m.len()).filter(|i| !driven.contains(i)).collect();
    let nf = free.len();
    if driven.is_empty() || nf == 0 {
        return Err(DrivenError::NoDrive);
    }
    let sq: Vec<f64> = free.iter().map(|&i| m[i].sqrt()).collect();
    let kt = |a: usize, b: usize| k[free[a]][free[b]] / (sq[a] * sq[b]);
    let ct = |a: usize, b: usize| c[free[a]][free[b]] / (sq[a] * sq[b]);
    let k1: Vec<f64> = free
        .iter()
        .map(|&i| driven.iter().map(|&d| k[i][d]).sum())
        .collect();
    let c1: Vec<f64> = free
        .iter()
        .map(|&i| driven.iter().map(|&d| c[i][d]).sum())
        .collect();
    let omega = (0..nf).map(|i| kt(i, i)).fold(0.0_f64, f64::max).sqrt();
    if !(omega.is_finite() && omega > 0.0) {
        return Err(DrivenError::Eigen("no stiffness on the free DOFs".into()));
    }
    let a = super::state::scaled_state_matrix(nf, omega, kt, ct);
    let evd = crate::linalg::eigen(&a).map_err(|e| DrivenError::Eigen(e.to_string()))?;
    let (lam, vecs) = (&evd.values, &evd.vectors);
    let n_nodes = m.len();
    let mut feed = vec![0.0; n_nodes];
    for &d in driven {
        feed[d] = 1.0;
    }
    let mut feed_c = vec![c64::new(0.0, 0.0); nf];
    let mut modes = vec![];
    for r in 0..2 * nf {
        let l = lam[r];
        let u: Vec<c64> = (0..nf).map(|i| vecs[(i, r)]).collect();
        let mut ar = c64::new(0.0, 0.0);
        for i in 0..nf {
            let mut cu = c64::new(0.0, 0.0);
            for j in 0..nf {
                cu += u[j] * ct(i, j);
            }
            ar += u[i] * (u[i] * (2.0 * l) + cu);
        }
        let un: f64 = u.iter().map(|v| v.norm_sqr()).sum();
        if math::norm(ar).is_nan() || math::norm(ar) <= 1e-12 * un * (math::norm(l) + omega) {
            return Err(DrivenError::Eigen(format!(
                "mode with eigenvalue {l} 1/s has a vanishing normalization (defective system)"
            )));
        }
        let phi: Vec<c64> = (0..nf).map(|i| u[i] / sq[i]).collect();
        let pk: c64 = phi.iter().zip(&k1).map(|(p, &v)| p * v).sum();
        let pc: c64 = phi.iter().zip(&c1).map(|(p, &v)| p * v).sum();
        for i in 0..nf {
            feed_c[i] -= phi[i] * pc / ar;
        }
        if l.im <= 0.0 {
            continue; // conjugate partners (and real modes, none for a lightly damped model)
        }
        let g = (pk + l * pc) / ar;
        let mut residues = vec![c64::new(0.0, 0.0); n_nodes];
        let mut shape = vec![c64::new(0.0, 0.0); n_nodes];
        for (i, &node) in free.iter().enumerate() {
            residues[node] = -phi[i] * g;
            shape[node] = phi[i];
        }
        normalize_shape(&mut shape);
        modes.push(DrivenMode {
            lambda: l,
            frequency_hz: math::norm(l) / (2.0 * PI),
            damping_ratio: -l.re / math::norm(l),
            residues,
            shape,
            excited: true,
        });
    }
    for (i, &node) in free.iter().enumerate() {
        feed[node] = feed_c[i].re;
    }
    // Excitation: the peak height of the mode's term, |R|/|Re λ|, against the largest.
    let peak = |m: &DrivenMode| {
        m.residues
            .iter()
            .map(|r| math::norm(*r))
            .fold(0.0_f64, f64::max)
            / m.lambda.re.abs().max(1e-300)
    };
    let pmax = modes.iter().map(peak).fold(0.0_f64, f64::max);
    for m in &mut modes {
        m.excited = peak(m) > 1e-9 * pmax;
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(DrivenModes {
        nodes: names.to_vec(),
        modes,
        feedthrough: feed,
    })
}

/// Scale a complex shape so that its largest component is exactly 1 (no-op for a zero vector).
pub fn normalize_shape(shape: &mut [c64]) {
    let big = shape
        .iter()
        .copied()
        .max_by(|a, b| math::norm(*a).total_cmp(&math::norm(*b)))
        .unwrap_or(c64::new(0.0, 0.0));
    if math::norm(big) > 0.0 {
        let inv = big.inv();
        for v in shape.iter_mut() {
            *v *= inv;
        }
    }
}
