//! The thesis's adaptive RK4 (`rkqc` + `rk4`, Appendix A, after Numerical Recipes): each step is
//! taken as two half steps and one full step of classical RK4 (§2.2.2, Eqs 2.23–2.27); their
//! difference Δ is the error estimate, scaled per component by |x| + |h ẋ| + atol (the Fortran's
//! `xscal`, computed once per step with the first step size tried; its `tiny` is our per-component
//! atol). As in the Fortran, x is the *absolute* state (relative state plus the driven nodes'
//! motion), so the tolerance is relative to the whole motion, rigid-body travel included —
//! looser on the elastic response than dp54's rtol and by the tolerance `eps` = rtol. errmax = max_i |Δ_i / xscal_i| / eps. Rejected
//! (errmax > 1): h ← 0.9 h errmax^−0.25. Accepted: h_next = 0.9 h errmax^−0.2, or 4 h when
//! errmax ≤ 6e-4 (errcon). The accepted value is the two-half-step result plus Δ/15 (the
//! fifth-order correction). Dense output: the cubic Hermite interpolant through both ends.

use super::adaptive::{Ctx, Stepper};
use crate::math;

const SAFETY: f64 = 0.9;
const PGROW: f64 = -0.2;
const PSHRNK: f64 = -0.25;
const ERRCON: f64 = 6e-4;
const FCOR: f64 = 1.0 / 15.0;

/// The step-doubling RK4 stepper state.
#[derive(Debug, Clone, Default)]
pub struct Rk4 {
    xscal: Vec<f64>,
    xt: Vec<f64>,
    dxt: Vec<f64>,
    dxm: Vec<f64>,
    xmid: Vec<f64>,
    fmid: Vec<f64>,
    xbig: Vec<f64>,
    y1: Vec<f64>,
    f1: Vec<f64>,
    f1_valid: bool,
    evals: u64,
}

impl Rk4 {
    /// A fresh stepper (buffers sized on first use).
    pub fn new() -> Rk4 {
        Rk4::default()
    }

    fn size(&mut self, n: usize) {
        if self.y1.len() != n {
            for v in [
                &mut self.xscal,
                &mut self.xt,
                &mut self.dxt,
                &mut self.dxm,
                &mut self.xmid,
                &mut self.fmid,
                &mut self.xbig,
                &mut self.y1,
                &mut self.f1,
            ] {
                *v = vec![0.0; n];
            }
        }
    }
}

/// One classical RK4 step (the Fortran `rk4`): from x with derivative dxdt, over h, into xout.
#[allow(clippy::too_many_arguments)] // scratch buffers are passed explicitly to avoid allocation
#[inline(always)]
fn rk4_step<T: pulp::Simd>(
    ctx: &Ctx<T>,
    x: &[f64],
    dxdt: &[f64],
    t: f64,
    h: f64,
    xt: &mut [f64],
    dxt: &mut [f64],
    dxm: &mut [f64],
    xout: &mut [f64],
) {
    let n = x.len();
    let hh = 0.5 * h;
    let h6 = h / 6.0;
    for i in 0..n {
        xt[i] = x[i] + hh * dxdt[i];
    }
    ctx.f(t + hh, xt, dxt);
    for i in 0..n {
        xt[i] = x[i] + hh * dxt[i];
    }
    ctx.f(t + hh, xt, dxm);
    for i in 0..n {
        xt[i] = x[i] + h * dxm[i];
        dxm[i] += dxt[i];
    }
    ctx.f(t + h, xt, dxt);
    for i in 0..n {
        xout[i] = x[i] + h6 * (dxdt[i] + dxt[i] + 2.0 * dxm[i]);
    }
}

impl Stepper for Rk4 {
    const EQUAL_STEPS: bool = false;
    const MODAL: bool = false;

    #[inline(always)]
    fn attempt<T: pulp::Simd>(
        &mut self,
        ctx: &Ctx<T>,
        tau: f64,
        z: &[f64],
        f0: &[f64],
        h: f64,
        first: bool,
    ) -> f64 {
        let n = z.len();
        self.size(n);
        // The n DOFs' displacements, then their velocities (then zero padding).
        let (dofs, half) = (2 * ctx.eom.n, ctx.eom.n);
        if first {
            // The Fortran's state is absolute: add the driven-node motion back.
            let (u, vd, xd) = ctx.base(tau);
            for i in 0..dofs {
                let (x, dx) = if i < half {
                    (z[i] + xd, f0[i] + vd)
                } else {
                    (z[i] + vd, f0[i] + u)
                };
                self.xscal[i] = x.abs() + (h * dx).abs() + ctx.tol.atol(i, half);
            }
        }
        let hh = 0.5 * h;
        rk4_step(
            ctx,
            z,
            f0,
            tau,
            hh,
            &mut self.xt,
            &mut self.dxt,
            &mut self.dxm,
            &mut self.xmid,
        );
        ctx.f(tau + hh, &self.xmid, &mut self.fmid);
        rk4_step(
            ctx,
            &self.xmid,
            &self.fmid,
            tau + hh,
            hh,
            &mut self.xt,
            &mut self.dxt,
            &mut self.dxm,
            &mut self.y1,
        );
        rk4_step(
            ctx,
            z,
            f0,
            tau,
            h,
            &mut self.xt,
            &mut self.dxt,
            &mut self.dxm,
            &mut self.xbig,
        );
        self.evals += 10;
        let mut errmax = 0.0f64;
        for i in 0..dofs {
            let d = self.y1[i] - self.xbig[i];
            errmax = errmax.max((d / self.xscal[i]).abs());
            self.y1[i] += d * FCOR;
        }
        self.f1_valid = false;
        errmax / ctx.tol.rtol
    }

    #[inline(always)]
    fn propose(&mut self, h: f64, err: f64, accepted: bool) -> f64 {
        if !accepted {
            SAFETY * h * math::powf(err, PSHRNK)
        } else if err > ERRCON {
            SAFETY * h * math::powf(err, PGROW)
        } else {
            4.0 * h
        }
    }

    #[inline(always)]
    fn prepare_dense<T: pulp::Simd>(&mut self, ctx: &Ctx<T>, tau: f64, h: f64) {
        ctx.f(tau + h, &self.y1, &mut self.f1);
        self.evals += 1;
        self.f1_valid = true;
    }

    #[inline(always)]
    fn dense_poly(&self, z: &[f64], f0: &[f64], h: f64, i: usize) -> [f64; 5] {
        // The cubic Hermite on [0, 1] through both ends, derivatives scaled by h, in powers of θ:
        // (2θ³ − 3θ² + 1) z0 + (θ³ − 2θ² + θ) h f0 + (−2θ³ + 3θ²) y1 + (θ³ − θ²) h f1.
        let (z0, y1) = (z[i], self.y1[i]);
        let (d0, d1) = (h * f0[i], h * self.f1[i]);
        [
            z0,
            d0,
            3.0 * (y1 - z0) - 2.0 * d0 - d1,
            2.0 * (z0 - y1) + d0 + d1,
            0.0,
        ]
    }

    #[inline(always)]
    fn commit<T: pulp::Simd>(
        &mut self,
        ctx: &Ctx<T>,
        tau_end: f64,
        z: &mut Vec<f64>,
        f: &mut Vec<f64>,
    ) {
        if !self.f1_valid {
            ctx.f(tau_end, &self.y1, &mut self.f1);
            self.evals += 1;
        }
        std::mem::swap(z, &mut self.y1);
        std::mem::swap(f, &mut self.f1);
        self.f1_valid = false;
    }

    fn rhs_evals(&self) -> u64 {
        self.evals
    }
}
