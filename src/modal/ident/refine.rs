//! Nonlinear least-squares refinement of the selected poles (output error, variable
//! projection): the LSCF poles are linearized-equation-error estimates, biased by noise
//! (notably in damping), and only approximately rational in the z-domain basis near the band's
//! edges. Here the modal model of [`super::residues`] itself is fitted: for given poles the
//! residues and residuals follow linearly (LSFD), so the cost
//! Σ_o Σ_k w_ok² |H_ok − Ĥ_ok(λ)|² is a function of the poles alone, minimized by
//! Levenberg–Marquardt on finite-difference Jacobians in the scaled parameters
//! (Re λ_r, Im λ_r)/|λ_r⁰|. Steps that make a pole unstable, move it out of the upper half
//! plane or farther than [`RefineParams::max_shift`] from its start are rejected. The weights are the identification's ([`super::lscf::Weighting`]).

use faer::c64;

use super::data::IdentError;
use super::residues::{ModalFit, Problem};
use crate::math;

/// Settings of the refinement.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineParams {
    /// Most Levenberg–Marquardt iterations. Default 30.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction. Default 1e-9.
    pub rel_tol: f64,
    /// Largest move of a pole from its starting value, relative to its size: a bound that
    /// keeps the refinement from trading one mode for a missing neighbour. Default 0.02.
    pub max_shift: f64,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            max_iterations: 30,
            rel_tol: 1e-9,
            max_shift: 0.02,
        }
    }
}

/// Refined poles, the fit at them, the cost before and after and the iterations used.
pub(crate) struct Refined {
    pub fit: ModalFit,
    pub cost0: f64,
    pub cost: f64,
    pub iterations: usize,
}

fn poles_of(theta: &[f64], scale: &[f64]) -> Vec<c64> {
    scale
        .iter()
        .enumerate()
        .map(|(r, &s)| c64::new(theta[2 * r] * s, theta[2 * r + 1] * s))
        .collect()
}

/// Refine `poles` on `problem`.
pub(crate) fn refine(
    problem: &Problem<'_>,
    poles: &[c64],
    params: &RefineParams,
) -> Result<Refined, IdentError> {
    let np = 2 * poles.len();
    let scale: Vec<f64> = poles.iter().map(|p| math::norm(*p)).collect();
    let mut theta: Vec<f64> = poles
        .iter()
        .zip(&scale)
        .flat_map(|(p, s)| [p.re / s, p.im / s])
        .collect();
    let theta0 = theta.clone();
    let (mut fit, mut e) = problem.solve_residual(&poles_of(&theta, &scale))?;
    let mut cost: f64 = e.iter().map(|v| v * v).sum();
    let cost0 = cost;
    if np == 0 {
        return Ok(Refined {
            fit,
            cost0,
            cost,
            iterations: 0,
        });
    }
    let mut mu = -1.0;
    let mut iterations = 0;
    for _ in 0..params.max_iterations {
        iterations += 1;
        // Finite-difference Jacobian of e.
        let mut jac: Vec<Vec<f64>> = Vec::with_capacity(np);
        for j in 0..np {
            let h = 1e-7 * (theta[j].abs().max(1e-3));
            let mut t = theta.clone();
            t[j] += h;
            let (_, ej) = problem.solve_residual(&poles_of(&t, &scale))?;
            jac.push(ej.iter().zip(&e).map(|(a, b)| (a - b) / h).collect());
        }
        let mut jtj = vec![vec![0.0; np]; np];
        let mut jte = vec![0.0; np];
        for i in 0..np {
            for j in i..np {
                let v: f64 = jac[i].iter().zip(&jac[j]).map(|(a, b)| a * b).sum();
                jtj[i][j] = v;
                jtj[j][i] = v;
            }
            jte[i] = jac[i].iter().zip(&e).map(|(a, b)| a * b).sum();
        }
        if mu < 0.0 {
            mu = 1e-3 * (0..np).map(|i| jtj[i][i]).fold(0.0_f64, f64::max);
        }
        let mut accepted = false;
        for _ in 0..12 {
            let a = faer::Mat::<f64>::from_fn(np, np, |i, j| {
                jtj[i][j]
                    + if i == j {
                        mu * jtj[i][i].max(1e-300)
                    } else {
                        0.0
                    }
            });
            let b = faer::Mat::<f64>::from_fn(np, 1, |i, _| -jte[i]);
            use faer::linalg::solvers::Solve;
            let d = a.partial_piv_lu().solve(&b);
            let t: Vec<f64> = (0..np).map(|i| theta[i] + d[(i, 0)]).collect();
            let ok = (0..poles.len()).all(|r| {
                t[2 * r] < 0.0
                    && t[2 * r + 1] > 0.0
                    && math::hypot(t[2 * r] - theta0[2 * r], t[2 * r + 1] - theta0[2 * r + 1])
                        <= params.max_shift
            }) && t.iter().all(|v| v.is_finite());
            if ok && let Ok((f2, e2)) = problem.solve_residual(&poles_of(&t, &scale)) {
                let c2: f64 = e2.iter().map(|v| v * v).sum();
                if c2 < cost {
                    let gain = (cost - c2) / cost;
                    theta = t;
                    fit = f2;
                    e = e2;
                    cost = c2;
                    mu = (mu / 3.0).max(1e-12);
                    accepted = true;
                    if gain < params.rel_tol {
                        return Ok(Refined {
                            fit,
                            cost0,
                            cost,
                            iterations,
                        });
                    }
                    break;
                }
            }
            mu *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    Ok(Refined {
        fit,
        cost0,
        cost,
        iterations,
    })
}
