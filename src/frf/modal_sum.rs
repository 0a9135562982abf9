//! The fast path: modal superposition with the damped complex modes of the free DOFs.
//!
//! With Q(s) = s²M + sC + K on the free DOFs (symmetric M, C, K) and the 2n eigenpairs
//! (λ_r, φ_r) of Q(λ)φ = 0, the Duncan state-space form gives, for distinct eigenvalues,
//! Q(s)⁻¹ = Σ_r φ_r φ_rᵀ / (a_r (s − λ_r)) with a_r = φ_rᵀ(2λ_r M + C)φ_r (plain transpose, no
//! conjugate). So Ẍ_f(ω) = −Σ_r φ_r (φ_rᵀk₁ + iω φ_rᵀc₁) / (a_r (iω − λ_r)) with k₁ = K_fd·1 and
//! c₁ = C_fd·1: one complex division per mode and one multiply-add per mode and node per line.
//!
//! The eigenproblem is solved once with faer on the balanced first-order form: mass-scaled
//! coordinates u = M^{1/2}x, and velocities divided by a reference frequency Ω, so that the
//! 2n × 2n matrix [[0, ΩI], [−K̃/Ω, −C̃]] has entries of comparable size. Modes that the symmetric
//! base drive cannot excite (φᵀk₁ = φᵀc₁ = 0 to rounding, e.g. the left–right antisymmetric modes)
//! are dropped. The plan is accepted only if it matches the direct solve to [`ModalSum::TOLERANCE`]
//! at test lines spanning all modes.

use std::f64::consts::PI;

use faer::Mat;

use super::c64;
use super::solve::FrfSolver;

/// Precomputed complex modes for fast evaluation.
#[derive(Debug, Clone)]
pub struct ModalSum {
    /// Poles λ_r, rad/s (all modes, including the dropped ones; for reporting).
    all_poles: Vec<c64>,
    /// Poles of the kept modes.
    poles: Vec<c64>,
    /// φ_rᵀk₁ / a_r.
    alpha: Vec<c64>,
    /// φ_rᵀc₁ / a_r.
    beta: Vec<c64>,
    /// −φ_r in full node layout (zeros at driven nodes), mode-major: `n_nodes` per mode.
    shapes: Vec<c64>,
    /// 1 at driven nodes, 0 elsewhere.
    base: Vec<c64>,
    n_nodes: usize,
}

impl ModalSum {
    /// Largest accepted error of the modal sum against the direct solve, relative to the largest
    /// node response at the line.
    pub const TOLERANCE: f64 = 1e-9;

    /// Build the modal plan for a solver's reduced matrices; `None` when the eigensolver fails,
    /// a mode has a vanishing normalization, or the result does not match the direct solve.
    pub(crate) fn build(s: &FrfSolver) -> Option<ModalSum> {
        let nf = s.free.len();
        let n_nodes = s.n_nodes();
        let mut base = vec![c64::new(0.0, 0.0); n_nodes];
        for &d in &s.driven {
            base[d] = c64::new(1.0, 0.0);
        }
        if nf == 0 {
            return Some(ModalSum {
                all_poles: vec![],
                poles: vec![],
                alpha: vec![],
                beta: vec![],
                shapes: vec![],
                base,
                n_nodes,
            });
        }
        let sc: Vec<f64> = s.mff.iter().map(|m| 1.0 / m.sqrt()).collect();
        let kt = |i: usize, j: usize| sc[i] * s.kff[i * nf + j] * sc[j];
        let ct = |i: usize, j: usize| sc[i] * s.cff[i * nf + j] * sc[j];
        let omega = (0..nf).map(|i| kt(i, i)).fold(0.0_f64, f64::max).sqrt();
        if !(omega > 0.0 && omega.is_finite()) {
            return None;
        }
        let a = Mat::<f64>::from_fn(2 * nf, 2 * nf, |i, j| match (i < nf, j < nf) {
            (true, true) => 0.0,
            (true, false) => {
                if j - nf == i {
                    omega
                } else {
                    0.0
                }
            }
            (false, true) => -kt(i - nf, j) / omega,
            (false, false) => -ct(i - nf, j - nf),
        });
        let evd = a.eigen().ok()?;
        let lam = evd.S().column_vector();
        let vecs = evd.U();
        let k1n = s.k1.iter().map(|v| v * v).sum::<f64>().sqrt();
        let c1n = s.c1.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut out = ModalSum {
            all_poles: (0..2 * nf).map(|r| lam[r]).collect(),
            poles: vec![],
            alpha: vec![],
            beta: vec![],
            shapes: vec![],
            base,
            n_nodes,
        };
        for r in 0..2 * nf {
            let l = lam[r];
            let u: Vec<c64> = (0..nf).map(|i| vecs[(i, r)]).collect();
            // a_r = uᵀ(2λI + C̃)u in scaled coordinates.
            let mut ar = c64::new(0.0, 0.0);
            for i in 0..nf {
                let mut cu = c64::new(0.0, 0.0);
                for j in 0..nf {
                    cu += u[j] * ct(i, j);
                }
                ar += u[i] * (u[i] * (2.0 * l) + cu);
            }
            let un = u.iter().map(|v| v.norm_sqr()).sum::<f64>();
            if !(ar.norm() > 1e-12 * un * (l.norm() + omega)) {
                return None;
            }
            let phi: Vec<c64> = (0..nf).map(|i| u[i] * sc[i]).collect();
            let pn = phi.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
            let pk: c64 = phi.iter().zip(&s.k1).map(|(p, &k)| p * k).sum();
            let pc: c64 = phi.iter().zip(&s.c1).map(|(p, &c)| p * c).sum();
            if pk.norm() <= 1e-13 * pn * k1n && pc.norm() <= 1e-13 * pn * c1n {
                continue; // not excited by the base drive
            }
            out.poles.push(l);
            out.alpha.push(pk / ar);
            out.beta.push(pc / ar);
            let mut row = vec![c64::new(0.0, 0.0); n_nodes];
            for (i, &node) in s.free.iter().enumerate() {
                row[node] = -phi[i];
            }
            out.shapes.extend(row);
        }
        out.validate(s).then_some(out)
    }

    /// The damped complex eigenvalues of the free DOFs, rad/s.
    pub fn poles(&self) -> &[c64] {
        &self.all_poles
    }

    /// Node accelerations per unit base acceleration at `f_hz`, into `out` (model order).
    pub fn response_into(&self, f_hz: f64, out: &mut [c64]) {
        let iw = c64::new(0.0, 2.0 * PI * f_hz);
        out.copy_from_slice(&self.base);
        for (r, shape) in self.shapes.chunks_exact(self.n_nodes).enumerate() {
            let coef = (self.alpha[r] + iw * self.beta[r]) / (iw - self.poles[r]);
            for (o, &p) in out.iter_mut().zip(shape) {
                *o += p * coef;
            }
        }
    }

    /// Compare with the direct solve at log-spaced lines and at every damped natural frequency.
    fn validate(&self, s: &FrfSolver) -> bool {
        let fmax = self
            .all_poles
            .iter()
            .map(|p| p.norm())
            .fold(0.0_f64, f64::max)
            / (2.0 * PI);
        let mut lines: Vec<f64> = (0..=60)
            .map(|k| 0.1 * (40.0 * fmax / 0.1).powf(k as f64 / 60.0))
            .collect();
        lines.extend(self.all_poles.iter().map(|p| p.im.abs() / (2.0 * PI)));
        let n = self.n_nodes;
        let mut xm = vec![c64::new(0.0, 0.0); n];
        let mut xd = vec![c64::new(0.0, 0.0); n];
        lines.iter().all(|&f| {
            if s.direct_response_into(f, &mut xd).is_err() {
                return false;
            }
            self.response_into(f, &mut xm);
            let scale = xd.iter().map(|v| v.norm()).fold(0.0_f64, f64::max);
            let err = xm
                .iter()
                .zip(&xd)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0_f64, f64::max);
            err <= Self::TOLERANCE * scale
        })
    }
}
