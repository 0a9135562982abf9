//! The least-squares complex-frequency (LSCF) estimator: one common-denominator rational model
//! of every FRF in the band, H_o(ω) ≈ B_o(z)/A(z) with real polynomial coefficients in the
//! z-domain basis z = e^{iωΔt}, Δt = 1/(2 f_hi) (f_hi the band's top line), so that the basis is
//! a Fourier basis on [0, π] and the normal equations are well conditioned.
//!
//! # Method
//!
//! Linearized equation error per line k and FRF o: w_ok (B_o(z_k) − H_ok A(z_k)), with the
//! weights of [`Weighting`] (default: w_ok = 1/|H_ok|, a relative error, so that every line and
//! channel counts alike and small modes are not drowned by the largest peak). With real
//! unknowns the normal equations have blocks R_o = Re(X_oᴴX_o), S_o = Re(X_oᴴY_o),
//! T_o = Re(Y_oᴴY_o); all three are Toeplitz (entry (j, l) depends on l − j only), so they come
//! from 3 sums per lag, r_o(m) = Re Σ_k w_ok² z_k^m, s_o(m) = −Re Σ_k w_ok² H_ok z_k^m,
//! t_o(m) = Re Σ_k w_ok² |H_ok|² z_k^m, computed once for the highest order ("plan once, run
//! many"). For an order n the numerators are eliminated, M = Σ_o (T_o − S_oᵀ R_o⁻¹ S_o), and the
//! denominator is the least-squares solution of
//! M a = 0 with a_n = 1. The poles are the roots of A (eigenvalues of its companion matrix),
//! mapped back with λ = ln(z)/Δt; numerators b_o = −R⁻¹ S_o a give each pole's approximate
//! residue B_o(z_r) / (A'(z_r) z_r Δt), used for the mode-shape stability criterion.
//!
//! # Orders
//!
//! The order n is the degree of A (n/2 complex-conjugate pole pairs at most). An order is
//! supported when 2(n + 1) ≤ lines (each FRF's real least-squares problem has 2·lines
//! equations for 2(n + 1) unknowns, with margin for the elimination).

use std::f64::consts::PI;

use faer::linalg::solvers::Solve;
use faer::{Mat, Side, c64};

use super::data::{FrfData, IdentError};
use crate::math;

/// Weights of the LSCF equation errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// w_ok = 1/|H_ok| (floored at 1e-9 of the FRF's RMS): relative errors; right for noise
    /// proportional to |H|. The default.
    #[default]
    InverseMagnitude,
    /// w_ok = 1/rms(H_o): every channel counts alike, the lines within it by |H|; right for
    /// additive noise of one level per channel.
    Uniform,
}

/// A pole estimated at one model order.
#[derive(Debug, Clone, PartialEq)]
pub struct LscfPole {
    /// λ, rad/s (Im λ > 0).
    pub lambda: c64,
    /// |λ|/2π, Hz.
    pub frequency_hz: f64,
    /// −Re λ/|λ|.
    pub damping_ratio: f64,
    /// Approximate residue per FRF (data order), in the FRF's units × rad/s.
    pub residues: Vec<c64>,
}

/// The LSCF plan for one data set and band: the lag sums up to the highest order.
#[derive(Debug, Clone)]
pub struct Lscf {
    /// Δt of the z-domain basis, s.
    pub dt: f64,
    /// Band edges actually used (first and last line), Hz.
    pub band_hz: (f64, f64),
    /// Lines in the band.
    pub lines: usize,
    max_order: usize,
    /// r_o(m), m = 0..=max_order, per FRF.
    r: Vec<Vec<f64>>,
    /// s_o(m), m = −max..=max, stored at m + max, per FRF.
    s: Vec<Vec<f64>>,
    /// t_o(m), m = 0..=max_order, per FRF.
    t: Vec<Vec<f64>>,
}

impl Lscf {
    /// The highest order lines in a band support: 2(n + 1) ≤ lines.
    pub fn max_supported_order(lines: usize) -> usize {
        (lines / 2).saturating_sub(1)
    }

    /// Build the plan for FRFs `data` in the band [lo, hi] Hz up to order `max_order`, with
    /// weights `weighting`.
    ///
    /// # Errors
    /// As [`FrfData::validate`]; [`IdentError::Band`] for a reversed band or one with fewer
    /// than 4 lines; [`IdentError::Order`] for an order below 2 or above what the band supports.
    pub fn new(
        data: &FrfData,
        lo: f64,
        hi: f64,
        max_order: usize,
        weighting: Weighting,
    ) -> Result<Lscf, IdentError> {
        data.validate()?;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(IdentError::Band {
                lo_hz: lo,
                hi_hz: hi,
                reason: "the band must be finite with its start below its stop".into(),
            });
        }
        let range = data.band_lines(lo, hi);
        let lines = range.len();
        if lines < 4 {
            return Err(IdentError::Band {
                lo_hz: lo,
                hi_hz: hi,
                reason: format!("{lines} lines of the data lie in it (at least 4 needed)"),
            });
        }
        let max = Self::max_supported_order(lines);
        if max_order < 2 || max_order > max {
            return Err(IdentError::Order {
                order: max_order,
                max,
                lines,
                reason: if max_order < 2 {
                    "at least 2 (one pole pair) is needed".into()
                } else {
                    "too high for the lines in the band".into()
                },
            });
        }
        let f = &data.frequency_hz[range.clone()];
        let f_hi = f[lines - 1];
        let dt = 1.0 / (2.0 * f_hi);
        let n = max_order;
        // z_k^m for m = 0..=n by recurrence, per line.
        let mut r = vec![vec![0.0; n + 1]; data.channels.len()];
        let mut s = vec![vec![0.0; 2 * n + 1]; data.channels.len()];
        let mut t = vec![vec![0.0; n + 1]; data.channels.len()];
        let mut zp = vec![c64::new(0.0, 0.0); n + 1];
        let ms: Vec<f64> = data
            .channels
            .iter()
            .map(|c| c.h[range.clone()].iter().map(|v| v.norm_sqr()).sum::<f64>() / lines as f64)
            .collect();
        if let Some(o) = ms.iter().position(|&v| v.is_nan() || v <= 0.0) {
            return Err(IdentError::Numerical(format!(
                "FRF {} is zero over the band",
                super::data::label(&data.channels[o])
            )));
        }
        for (k, &fk) in f.iter().enumerate() {
            let z = math::from_polar(1.0, 2.0 * PI * fk * dt);
            zp[0] = c64::new(1.0, 0.0);
            for m in 1..=n {
                zp[m] = zp[m - 1] * z;
            }
            for (o, c) in data.channels.iter().enumerate() {
                let h = c.h[range.start + k];
                let w2 = match weighting {
                    Weighting::InverseMagnitude => 1.0 / h.norm_sqr().max(1e-18 * ms[o]),
                    Weighting::Uniform => 1.0 / ms[o],
                };
                let hw = h * w2;
                let h2 = h.norm_sqr() * w2;
                let (ro, so, to) = (&mut r[o], &mut s[o], &mut t[o]);
                for m in 0..=n {
                    let hz = hw * zp[m];
                    // s(m) = −Re w²H z^m, s(−m) = −Re w²H z̄^m.
                    so[n + m] -= hz.re;
                    if m > 0 {
                        so[n - m] -= (hw * zp[m].conj()).re;
                    }
                    ro[m] += w2 * zp[m].re;
                    to[m] += h2 * zp[m].re;
                }
            }
        }
        Ok(Lscf {
            dt,
            band_hz: (f[0], f_hi),
            lines,
            max_order: n,
            r,
            s,
            t,
        })
    }

    /// The highest order of the plan.
    pub fn max_order(&self) -> usize {
        self.max_order
    }

    /// The poles (Im λ > 0, ascending frequency) of the order-`order` model, with their
    /// approximate residues. Poles of any damping are returned; the caller filters.
    ///
    /// # Errors
    /// [`IdentError::Order`] for an order outside 2..=max; [`IdentError::Numerical`] when the
    /// normal equations are singular or the eigensolver fails.
    pub fn poles(&self, order: usize) -> Result<Vec<LscfPole>, IdentError> {
        let n = order;
        if !(2..=self.max_order).contains(&n) {
            return Err(IdentError::Order {
                order,
                max: self.max_order,
                lines: self.lines,
                reason: "outside the plan's orders".into(),
            });
        }
        let p = n + 1;
        let nmax = self.max_order;
        let mut m = Mat::<f64>::zeros(p, p);
        let mut xs = Vec::with_capacity(self.s.len());
        for ((ro, so), to) in self.r.iter().zip(&self.s).zip(&self.t) {
            let rm = Mat::<f64>::from_fn(p, p, |j, l| ro[j.abs_diff(l)]);
            let llt = rm
                .llt(Side::Lower)
                .map_err(|e| IdentError::Numerical(format!("R is not positive definite: {e:?}")))?;
            // S[j, l] = s(l − j).
            let sm = Mat::<f64>::from_fn(p, p, |j, l| so[nmax + l - j]);
            let x = llt.solve(&sm);
            let stx = sm.transpose() * &x;
            for j in 0..p {
                for l in 0..p {
                    m[(j, l)] += to[j.abs_diff(l)] - stx[(j, l)];
                }
            }
            xs.push(x);
        }
        // M a = 0 with a_n = 1: M[..n, ..n] a' = −M[..n, n].
        let mnn = Mat::<f64>::from_fn(n, n, |i, j| m[(i, j)]);
        let rhs = Mat::<f64>::from_fn(n, 1, |i, _| -m[(i, n)]);
        let lu = mnn.partial_piv_lu();
        let sol = lu.solve(&rhs);
        let mut a = vec![0.0; p];
        for i in 0..n {
            a[i] = sol[(i, 0)];
        }
        a[n] = 1.0;
        if a.iter().any(|v| !v.is_finite()) {
            return Err(IdentError::Numerical(format!(
                "the order-{n} denominator is not finite (singular normal equations)"
            )));
        }
        // Companion matrix of the monic polynomial.
        let comp = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == 0 {
                -a[n - 1 - j]
            } else if j + 1 == i {
                1.0
            } else {
                0.0
            }
        });
        let roots = comp
            .eigenvalues()
            .map_err(|e| IdentError::Numerical(format!("companion eigenvalues: {e:?}")))?;
        // Numerators b_o = −X_o a.
        let numer: Vec<Vec<f64>> = xs
            .iter()
            .map(|x| {
                (0..p)
                    .map(|j| -(0..p).map(|l| x[(j, l)] * a[l]).sum::<f64>())
                    .collect()
            })
            .collect();
        let mut out = vec![];
        for z in roots {
            if !(z.im > 0.0 && math::norm(z) > 0.0) {
                continue;
            }
            let lambda = c64::new(math::ln(math::norm(z)), math::arg(z)) / self.dt;
            let wn = math::norm(lambda);
            // A'(z) and B_o(z) by Horner.
            let mut da = c64::new(0.0, 0.0);
            for j in (1..=n).rev() {
                da = da * z + a[j] * j as f64;
            }
            let scale = (da * z * self.dt).inv();
            let residues = numer
                .iter()
                .map(|b| {
                    let mut v = c64::new(0.0, 0.0);
                    for j in (0..p).rev() {
                        v = v * z + b[j];
                    }
                    v * scale
                })
                .collect();
            out.push(LscfPole {
                lambda,
                frequency_hz: wn / (2.0 * PI),
                damping_ratio: -lambda.re / wn,
                residues,
            });
        }
        out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        Ok(out)
    }
}
