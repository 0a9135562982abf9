//! The fast path: modal superposition with the damped complex modes of the free DOFs.
//!
//! With Q(s) = s²M + sC + K on the free DOFs (symmetric M, C, K) and the 2n eigenpairs
//! (λ_r, φ_r) of Q(λ)φ = 0, the Duncan state-space form gives, for distinct eigenvalues,
//! Q(s)⁻¹ = Σ_r φ_r φ_rᵀ / (a_r (s − λ_r)) with a_r = φ_rᵀ(2λ_r M + C)φ_r (plain transpose, no
//! conjugate). So Ẍ_f(ω) = −Σ_r φ_r (φ_rᵀk₁ + iω φ_rᵀc₁) / (a_r (iω − λ_r)) with k₁ = K_fd·1 and
//! c₁ = C_fd·1: one complex division per mode and one multiply-add per mode and node per line.
//!
//! The eigenproblem is solved once ([`crate::linalg::eigen`], the same bits on every CPU) on the
//! balanced first-order form: mass-scaled
//! coordinates u = M^{1/2}x, and velocities divided by a reference frequency Ω, so that the
//! 2n × 2n matrix [[0, ΩI], [−K̃/Ω, −C̃]] has entries of comparable size. Modes that the symmetric
//! base drive cannot excite (φᵀk₁ = φᵀc₁ = 0 to rounding, e.g. the left–right antisymmetric modes)
//! are dropped. The system is real, so the modes come in conjugate pairs (λ, φ), (λ̄, φ̄); a pair
//! is evaluated as one term, φc₁ + φ̄c₂ = Re φ·(c₁ + c₂) + Im φ·i(c₁ − c₂), which halves the
//! multiply-adds per node (a real mode, if any, is a term of its own with c₂ = 0 in the same
//! form). The plan is accepted only if it matches the direct solve to [`ModalSum::TOLERANCE`] at
//! test lines spanning all modes.

use std::f64::consts::PI;

use super::solve::FrfSolver;
use crate::math;
use faer::c64;

/// One term of the modal sum: a mode with Im λ > 0 and its conjugate partner, or a real mode.
#[derive(Debug, Clone, Copy)]
struct Term {
    /// λ_r, rad/s.
    lambda: c64,
    /// φ_rᵀk₁ / a_r.
    alpha: c64,
    /// φ_rᵀc₁ / a_r.
    beta: c64,
    /// Whether the conjugate partner is included.
    paired: bool,
    /// For a pair, with u = −αλ̄ and v = α − βλ̄: [2 Re u, 2 Im u, 2 Re β, 2 Im β, 2 Re v,
    /// 2 Im v]. Then c₁ + c₂ = S/D and c₁ − c₂ = N/D with S = (2Re u − ω²·2Re β) + iω·2Re v,
    /// N = −ω·2Im v + i(2Im u − ω²·2Im β), D = (iω − λ)(iω − λ̄).
    pair: [f64; 6],
}

/// Precomputed complex modes for fast evaluation.
#[derive(Debug, Clone)]
pub struct ModalSum {
    /// Poles λ_r, rad/s (all modes, including the dropped ones; for reporting).
    all_poles: Vec<c64>,
    terms: Vec<Term>,
    /// Re(−φ_r) in full node layout (zeros at driven nodes), term-major, `n_nodes` per term.
    re: Vec<f64>,
    /// Im(−φ_r), same layout.
    im: Vec<f64>,
    /// 1 at driven nodes, 0 elsewhere.
    base: Vec<c64>,
    n_nodes: usize,
}

impl ModalSum {
    /// Largest accepted error of the modal sum against the direct solve, relative to the largest
    /// node response at the line.
    pub const TOLERANCE: f64 = 1e-9;

    /// Build the modal plan for a solver's reduced matrices; `None` when the eigensolver fails,
    /// a mode has a vanishing normalization, the modes do not pair up, or the result does not
    /// match the direct solve.
    pub(crate) fn build(s: &FrfSolver) -> Option<ModalSum> {
        let nf = s.free.len();
        let n_nodes = s.n_nodes();
        let mut base = vec![c64::new(0.0, 0.0); n_nodes];
        for &d in &s.driven {
            base[d] = c64::new(1.0, 0.0);
        }
        let mut out = ModalSum {
            all_poles: vec![],
            terms: vec![],
            re: vec![],
            im: vec![],
            base,
            n_nodes,
        };
        if nf == 0 {
            return Some(out);
        }
        let sc: Vec<f64> = s.mff.iter().map(|m| 1.0 / m.sqrt()).collect();
        let kt = |i: usize, j: usize| sc[i] * s.kff[i * nf + j] * sc[j];
        let ct = |i: usize, j: usize| sc[i] * s.cff[i * nf + j] * sc[j];
        let omega = (0..nf).map(|i| kt(i, i)).fold(0.0_f64, f64::max).sqrt();
        if !(omega.is_finite() && omega > 0.0) {
            return None;
        }
        let a = crate::modal::scaled_state_matrix(nf, omega, kt, ct);
        let evd = crate::linalg::eigen(&a).ok()?;
        let (lam, vecs) = (&evd.values, &evd.vectors);
        out.all_poles = (0..2 * nf).map(|r| lam[r]).collect();
        // A real matrix: every complex pole needs its conjugate among the poles.
        let is_real = |l: c64| l.im.abs() <= 1e-12 * math::norm(l);
        let partnered = out.all_poles.iter().all(|&l| {
            is_real(l)
                || out
                    .all_poles
                    .iter()
                    .any(|&m| math::norm(m - l.conj()) <= 1e-9 * math::norm(l))
        });
        let n_up = out
            .all_poles
            .iter()
            .filter(|l| !is_real(**l) && l.im > 0.0)
            .count();
        let n_down = out
            .all_poles
            .iter()
            .filter(|l| !is_real(**l) && l.im < 0.0)
            .count();
        if !partnered || n_up != n_down {
            return None;
        }
        let k1n = s.k1.iter().map(|v| v * v).sum::<f64>().sqrt();
        let c1n = s.c1.iter().map(|v| v * v).sum::<f64>().sqrt();
        for r in 0..2 * nf {
            let l = lam[r];
            let paired = !is_real(l);
            if paired && l.im < 0.0 {
                continue; // evaluated with its partner
            }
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
            let thr = 1e-12 * un * (math::norm(l) + omega);
            if math::norm(ar).is_nan() || math::norm(ar) <= thr {
                return None;
            }
            let phi: Vec<c64> = (0..nf).map(|i| u[i] * sc[i]).collect();
            let pn = phi.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
            let pk: c64 = phi.iter().zip(&s.k1).map(|(p, &k)| p * k).sum();
            let pc: c64 = phi.iter().zip(&s.c1).map(|(p, &c)| p * c).sum();
            if math::norm(pk) <= 1e-13 * pn * k1n && math::norm(pc) <= 1e-13 * pn * c1n {
                continue; // not excited by the base drive
            }
            let (alpha, beta) = (pk / ar, pc / ar);
            let u = -alpha * l.conj();
            let v = alpha - beta * l.conj();
            out.terms.push(Term {
                lambda: l,
                alpha,
                beta,
                paired,
                pair: [
                    2.0 * u.re,
                    2.0 * u.im,
                    2.0 * beta.re,
                    2.0 * beta.im,
                    2.0 * v.re,
                    2.0 * v.im,
                ],
            });
            let mut re = vec![0.0; n_nodes];
            let mut im = vec![0.0; n_nodes];
            for (i, &node) in s.free.iter().enumerate() {
                re[node] = -phi[i].re;
                im[node] = -phi[i].im;
            }
            out.re.extend(re);
            out.im.extend(im);
        }
        out.validate(s).then_some(out)
    }

    /// Number of terms evaluated per line (conjugate pairs count once; modes the base drive
    /// cannot excite are dropped).
    pub fn terms(&self) -> usize {
        self.terms.len()
    }

    /// The damped complex eigenvalues of the free DOFs, rad/s.
    pub fn poles(&self) -> &[c64] {
        &self.all_poles
    }

    /// Node accelerations per unit base acceleration at `f_hz`, into `out` (model order).
    pub fn response_into(&self, f_hz: f64, out: &mut [c64]) {
        const STACK: usize = 64;
        let n = self.n_nodes;
        if n > STACK {
            let mut ore = vec![0.0; n];
            let mut oim = vec![0.0; n];
            self.accumulate(f_hz, &mut ore, &mut oim);
            Self::finish(&self.base, &ore, &oim, out);
        } else {
            let mut ore = [0.0; STACK];
            let mut oim = [0.0; STACK];
            self.accumulate(f_hz, &mut ore[..n], &mut oim[..n]);
            Self::finish(&self.base, &ore[..n], &oim[..n], out);
        }
    }

    fn finish(base: &[c64], ore: &[f64], oim: &[f64], out: &mut [c64]) {
        for (((o, b), &r), &i) in out.iter_mut().zip(base).zip(ore).zip(oim) {
            *o = c64::new(b.re + r, b.im + i);
        }
    }

    /// Σ over terms of Re(−φ)·P + Im(−φ)·Q, split into real and imaginary parts.
    #[inline]
    fn accumulate(&self, f_hz: f64, ore: &mut [f64], oim: &mut [f64]) {
        let w = 2.0 * PI * f_hz;
        let iw = c64::new(0.0, w);
        let n = ore.len();
        for (r, t) in self.terms.iter().enumerate() {
            let (p, q) = if t.paired {
                // One reciprocal per pair: D = (iω − λ)(iω − λ̄) = (Re λ)² − (ω − Im λ)(ω + Im λ)
                // − 2iω Re λ, written without cancellation of large terms.
                let (lr, li) = (t.lambda.re, t.lambda.im);
                let d = c64::new(lr * lr - (w - li) * (w + li), -2.0 * w * lr);
                let dinv = d.conj() * (1.0 / d.norm_sqr());
                let [ur, ui, br, bi, vr, vi] = t.pair;
                let w2 = w * w;
                let sum = c64::new(ur - w2 * br, w * vr) * dinv;
                let dif = c64::new(-w * vi, ui - w2 * bi) * dinv;
                (sum, c64::new(-dif.im, dif.re))
            } else {
                let c1 = (t.alpha + iw * t.beta) / (iw - t.lambda);
                (c1, c64::new(-c1.im, c1.re))
            };
            let a = &self.re[r * n..(r + 1) * n];
            let b = &self.im[r * n..(r + 1) * n];
            for i in 0..n {
                ore[i] += a[i] * p.re + b[i] * q.re;
                oim[i] += a[i] * p.im + b[i] * q.im;
            }
        }
    }

    /// Compare with the direct solve at log-spaced lines and at every damped natural frequency.
    fn validate(&self, s: &FrfSolver) -> bool {
        let fmax = self
            .all_poles
            .iter()
            .map(|p| math::norm(*p))
            .fold(0.0_f64, f64::max)
            / (2.0 * PI);
        let mut lines: Vec<f64> = (0..=60)
            .map(|k| 0.1 * math::powf(40.0 * fmax / 0.1, k as f64 / 60.0))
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
            let scale = xd.iter().map(|v| math::norm(*v)).fold(0.0_f64, f64::max);
            let err = xm
                .iter()
                .zip(&xd)
                .map(|(a, b)| math::norm(a - b))
                .fold(0.0_f64, f64::max);
            err <= Self::TOLERANCE * scale
        })
    }
}
