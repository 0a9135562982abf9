//! Least-squares frequency-domain (LSFD) residues: with the poles fixed, every FRF is a linear
//! model in its residues and residuals (see the module conventions of [`super`]),
//! H_o(ω) = Σ_r [R_or/(s − λ_r) + R̄_or/(s − λ̄_r)] + L_o ℓ(s) + U_o u(s), s = iω,
//! fitted in the least-squares sense over the band's lines with real unknowns
//! (Re R_or, Im R_or, L_o, U_o), columns scaled to unit norm. Unweighted, the basis is the same
//! for every FRF and one column-pivoted QR (faer) solves all FRFs at once; with line weights the
//! normal equations of every FRF come from one matrix product.

use std::f64::consts::PI;

use faer::linalg::solvers::{Solve, SolveLstsq};
use faer::{Mat, c64};

use super::data::{FrfData, IdentError, ResponseKind};
use super::lscf::Weighting;

/// A fitted modal model of a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalFit {
    /// Poles λ_r, rad/s (Im > 0).
    pub poles: Vec<c64>,
    /// Residues `residues[r][o]` of mode r in FRF o (data order), FRF units × rad/s.
    pub residues: Vec<Vec<c64>>,
    /// Lower residual L_o per FRF.
    pub lower: Vec<f64>,
    /// Upper residual U_o per FRF.
    pub upper: Vec<f64>,
    /// The residual basis.
    pub response: ResponseKind,
}

impl ModalFit {
    /// The synthesized FRF o at `f_hz`.
    pub fn synthesize(&self, o: usize, f_hz: f64) -> c64 {
        let w = 2.0 * PI * f_hz;
        let s = c64::new(0.0, w);
        let (l, u) = self.response.residual_basis(w);
        let mut h = l * self.lower[o] + u * self.upper[o];
        for (p, r) in self.poles.iter().zip(&self.residues) {
            h += r[o] / (s - p) + r[o].conj() / (s - p.conj());
        }
        h
    }
}

/// Fit residues and residuals of every FRF of `data` over the lines in [lo, hi] Hz for the
/// poles `poles` (rad/s, Im > 0), with the line weights of `weighting` (as in
/// [`super::lscf`]: [`Weighting::Uniform`] is the plain least-squares fit of each FRF, one QR
/// for all; [`Weighting::InverseMagnitude`] fits relative errors, per FRF normal equations).
///
/// # Errors
/// As [`FrfData::validate`]; [`IdentError::Band`] when the band has fewer lines than twice the
/// unknowns per FRF need (2·modes + 2 real unknowns from 2 real equations per line);
/// [`IdentError::Numerical`] on a non-finite solution.
pub fn fit_residues(
    data: &FrfData,
    lo: f64,
    hi: f64,
    poles: &[c64],
    weighting: Weighting,
) -> Result<ModalFit, IdentError> {
    data.validate()?;
    let problem = Problem::new(data, lo, hi, poles.len(), weighting)?;
    let (fit, _) = problem.solve(poles)?;
    Ok(fit)
}

/// One residue fit's data: the band's lines, the FRFs and their weights (for repeated solves
/// with moving poles, as the refinement does).
pub(crate) struct Problem<'a> {
    data: &'a FrfData,
    start: usize,
    f: &'a [f64],
    /// w_ok² per FRF and line (None: uniform).
    w2: Option<Vec<Vec<f64>>>,
}

impl<'a> Problem<'a> {
    pub(crate) fn new(
        data: &'a FrfData,
        lo: f64,
        hi: f64,
        n_modes: usize,
        weighting: Weighting,
    ) -> Result<Problem<'a>, IdentError> {
        let range = data.band_lines(lo, hi);
        let nl = range.len();
        let nu = 2 * n_modes + 2;
        if 2 * nl < nu + 1 {
            return Err(IdentError::Band {
                lo_hz: lo,
                hi_hz: hi,
                reason: format!(
                    "{nl} lines cannot determine {nu} residue and residual unknowns per FRF"
                ),
            });
        }
        let w2 = match weighting {
            Weighting::Uniform => None,
            Weighting::InverseMagnitude => Some(
                data.channels
                    .iter()
                    .map(|c| {
                        let h = &c.h[range.clone()];
                        let ms = h.iter().map(|v| v.norm_sqr()).sum::<f64>() / nl as f64;
                        h.iter()
                            .map(|v| 1.0 / v.norm_sqr().max(1e-18 * ms).max(1e-300))
                            .collect()
                    })
                    .collect(),
            ),
        };
        Ok(Problem {
            data,
            start: range.start,
            f: &data.frequency_hz[range],
            w2,
        })
    }

    /// Solve for the residues at `poles`; also the weighted cost Σ w²|H − Ĥ|² over all FRFs.
    pub(crate) fn solve(&self, poles: &[c64]) -> Result<(ModalFit, f64), IdentError> {
        let (fit, e) = self.solve_residual(poles)?;
        Ok((fit, e.iter().map(|v| v * v).sum()))
    }

    /// As [`Problem::solve`], with the weighted residual vector w(H − Ĥ) (real and imaginary
    /// parts, line-major within each FRF, FRFs in data order).
    pub(crate) fn solve_residual(&self, poles: &[c64]) -> Result<(ModalFit, Vec<f64>), IdentError> {
        let data = self.data;
        let nl = self.f.len();
        let nu = 2 * poles.len() + 2;
        let mut a = Mat::<f64>::zeros(2 * nl, nu);
        for (k, &fk) in self.f.iter().enumerate() {
            let w = 2.0 * PI * fk;
            let s = c64::new(0.0, w);
            for (r, p) in poles.iter().enumerate() {
                let g1 = (s - p).inv();
                let g2 = (s - p.conj()).inv();
                let gu = g1 + g2;
                let gv = (g1 - g2) * c64::new(0.0, 1.0);
                a[(2 * k, 2 * r)] = gu.re;
                a[(2 * k + 1, 2 * r)] = gu.im;
                a[(2 * k, 2 * r + 1)] = gv.re;
                a[(2 * k + 1, 2 * r + 1)] = gv.im;
            }
            let (l, u) = data.response.residual_basis(w);
            let c = 2 * poles.len();
            a[(2 * k, c)] = l.re;
            a[(2 * k + 1, c)] = l.im;
            a[(2 * k, c + 1)] = u.re;
            a[(2 * k + 1, c + 1)] = u.im;
        }
        let scale: Vec<f64> = (0..nu)
            .map(|j| {
                let n = (0..2 * nl)
                    .map(|i| a[(i, j)] * a[(i, j)])
                    .sum::<f64>()
                    .sqrt();
                if n > 0.0 { 1.0 / n } else { 1.0 }
            })
            .collect();
        for j in 0..nu {
            for i in 0..2 * nl {
                a[(i, j)] *= scale[j];
            }
        }
        let no = data.channels.len();
        let b = Mat::<f64>::from_fn(2 * nl, no, |i, o| {
            let h = data.channels[o].h[self.start + i / 2];
            if i % 2 == 0 { h.re } else { h.im }
        });
        let x = match &self.w2 {
            None => a.col_piv_qr().solve_lstsq(&b),
            Some(w2) => {
                // G_o = Aᵀ W_o² A for every FRF at once: the products of column pairs per line
                // times the weights.
                let pairs = Mat::<f64>::from_fn(nu * nu, nl, |ij, k| {
                    let (i, j) = (ij / nu, ij % nu);
                    a[(2 * k, i)] * a[(2 * k, j)] + a[(2 * k + 1, i)] * a[(2 * k + 1, j)]
                });
                let wm = Mat::<f64>::from_fn(nl, no, |k, o| w2[o][k]);
                let g_all = &pairs * &wm;
                let mut x = Mat::<f64>::zeros(nu, no);
                for o in 0..no {
                    let g = Mat::<f64>::from_fn(nu, nu, |i, j| g_all[(i * nu + j, o)]);
                    let rhs = Mat::<f64>::from_fn(nu, 1, |i, _| {
                        (0..nl)
                            .map(|k| {
                                w2[o][k]
                                    * (a[(2 * k, i)] * b[(2 * k, o)]
                                        + a[(2 * k + 1, i)] * b[(2 * k + 1, o)])
                            })
                            .sum()
                    });
                    let sol = g.partial_piv_lu().solve(&rhs);
                    for i in 0..nu {
                        x[(i, o)] = sol[(i, 0)];
                    }
                }
                x
            }
        };
        let get = |j: usize, o: usize| x[(j, o)] * scale[j];
        if (0..nu).any(|j| (0..no).any(|o| !get(j, o).is_finite())) {
            return Err(IdentError::Numerical(
                "the residue least-squares solution is not finite".into(),
            ));
        }
        let fitted = &a * &x;
        let mut e = Vec::with_capacity(2 * nl * no);
        for o in 0..no {
            for k in 0..nl {
                let w = self.w2.as_ref().map_or(1.0, |w| w[o][k].sqrt());
                e.push(w * (b[(2 * k, o)] - fitted[(2 * k, o)]));
                e.push(w * (b[(2 * k + 1, o)] - fitted[(2 * k + 1, o)]));
            }
        }
        let residues = (0..poles.len())
            .map(|r| {
                (0..no)
                    .map(|o| c64::new(get(2 * r, o), get(2 * r + 1, o)))
                    .collect()
            })
            .collect();
        let c = 2 * poles.len();
        Ok((
            ModalFit {
                poles: poles.to_vec(),
                residues,
                lower: (0..no).map(|o| get(c, o)).collect(),
                upper: (0..no).map(|o| get(c + 1, o)).collect(),
                response: data.response,
            },
            e,
        ))
    }
}
