//! Dormand–Prince 5(4) (Dormand & Prince 1980), FSAL, with the PI step-size control and the
//! 4th-order continuous extension of Hairer, Nørsett & Wanner's DOPRI5 (β = 0.04, safety 0.9,
//! step ratio within [0.2, 10]). Error norm: RMS over the components of
//! err_i / (atol_i + rtol · s_i), where s_i is the largest |relative displacement| (for a
//! displacement component) or |relative velocity| (for a velocity) of any node at either end of
//! the step: nodes bolted stiffly to the armature barely move relative to it, and scaling their
//! error by their own size would let the 20 kHz mode set the step at four times the stability
//! limit for no gain in the outputs. The norm is the larger of that RMS and the outputs'
//! acceleration error: the largest |row of −M⁻¹(K e_y + C e_v)| over the output nodes, over
//! atol_a + rtol · (the largest |output acceleration| at either end of the step), since the
//! reported accelerations are algebraic in the state and stiff nodes amplify its error (issue
//! 22 item 10).
//!
//! In modal coordinates ([`super::eom::Eom::use_modal`], the default for a linear joint) the
//! error estimate is taken back to the physical one by one matrix-vector product per try, so
//! the norm is the same RMS; but s_i is taken at the samples (the largest value of any node at
//! the sample interval's start and at the sample before, [`super::adaptive::Ctx::scale`]),
//! where the physical state is computed anyway for the outputs, because computing it at every
//! step's end would cost a second matrix-vector product per try, more than the six modal
//! right-hand sides together. There the modes are uncoupled, so a step runs each SIMD vector of
//! modes through all seven stages at once, in registers ([`modal_rhs_vector`]); the staged path
//! (one pass over the state per stage) is its slow twin and gives the same bits.

use super::adaptive::{Ctx, Stepper};
use super::eom::modal_rhs_vector;
use crate::math;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// max over i of max(|a_i|, |b_i|), in four lanes (vectorizes; no NaN can occur here since the
/// state is checked finite by the caller's step control).
#[inline(always)]
fn max_abs2(a: &[f64], b: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            let v = x[l].abs();
            let w = y[l].abs();
            let v = if w > v { w } else { v };
            m[l] = if v > m[l] { v } else { m[l] };
        }
    }
    for (x, y) in ra.iter().zip(rb) {
        let v = x.abs();
        let w = y.abs();
        let v = if w > v { w } else { v };
        m[0] = if v > m[0] { v } else { m[0] };
    }
    let (p, q) = (
        if m[1] > m[0] { m[1] } else { m[0] },
        if m[3] > m[2] { m[3] } else { m[2] },
    );
    if q > p { q } else { p }
}

/// [Σ over the displacement components, Σ over the velocity components] of eᵢ², in whole
/// SIMD vectors: `masks` holds a 0/1 lane mask of each kind, each `e.len()` long
/// ([`Dp54::masks`]), so no component is taken apart from its vector.
#[inline(always)]
fn split_sum_sq<T: pulp::Simd>(simd: T, e: &[f64], masks: &[f64]) -> [f64; 2] {
    let len = e.len();
    let (e, _) = T::as_simd_f64s(e);
    let (my, _) = T::as_simd_f64s(&masks[..len]);
    let (mv, _) = T::as_simd_f64s(&masks[len..2 * len]);
    // The logical lanes of `crate::simd`: vector r into accumulator r mod groups, then the
    // fixed tree, so the norm (and so every step size) is the same at every SIMD width.
    let g = crate::simd::groups::<T>();
    let zero = simd.splat_f64s(0.0);
    let (mut ay, mut av) = ([zero; 8], [zero; 8]);
    for r in 0..e.len() {
        let (y, v) = (simd.mul_f64s(my[r], e[r]), simd.mul_f64s(mv[r], e[r]));
        ay[r % g] = simd.mul_add_f64s(y, y, ay[r % g]);
        av[r % g] = simd.mul_add_f64s(v, v, av[r % g]);
    }
    [
        crate::simd::reduce8(simd, &ay),
        crate::simd::reduce8(simd, &av),
    ]
}

/// out = z + h·Σ_k c_k·s_k (z = 0 for `None`) over whole SIMD vectors (every state length is a
/// multiple of every SIMD width, [`super::eom::Eom::state_len`]): fused multiply-adds in a
/// fixed order.
#[inline(always)]
fn combo<T: pulp::Simd, const K: usize>(
    simd: T,
    out: &mut [f64],
    z: Option<&[f64]>,
    h: f64,
    c: [f64; K],
    s: [&[f64]; K],
) {
    let (out, _) = T::as_mut_simd_f64s(out);
    let m = out.len();
    let s: [&[T::f64s]; K] = std::array::from_fn(|k| &T::as_simd_f64s(s[k]).0[..m]);
    let c: [T::f64s; K] = std::array::from_fn(|k| simd.splat_f64s(c[k]));
    let hs = simd.splat_f64s(h);
    let z = z.map(|z| &T::as_simd_f64s(z).0[..m]);
    for (r, o) in out.iter_mut().enumerate() {
        let mut acc = simd.mul_f64s(c[0], s[0][r]);
        for k in 1..K {
            acc = simd.mul_add_f64s(c[k], s[k][r], acc);
        }
        *o = match z {
            Some(z) => simd.mul_add_f64s(hs, acc, z[r]),
            None => simd.mul_f64s(hs, acc),
        };
    }
}

/// Σ_k c_k·s_k of one SIMD vector per stage: the first product, then fused multiply-adds in
/// order (as [`combo`] sums).
#[inline(always)]
fn lin<T: pulp::Simd, const K: usize>(simd: T, c: [f64; K], s: [T::f64s; K]) -> T::f64s {
    let mut acc = simd.mul_f64s(simd.splat_f64s(c[0]), s[0]);
    for k in 1..K {
        acc = simd.mul_add_f64s(simd.splat_f64s(c[k]), s[k], acc);
    }
    acc
}

/// z + h·Σ_k c_k·s_k of one SIMD vector (as [`combo`] computes it).
#[inline(always)]
fn stage<T: pulp::Simd, const K: usize>(
    simd: T,
    z: T::f64s,
    hs: T::f64s,
    c: [f64; K],
    s: [T::f64s; K],
) -> T::f64s {
    simd.mul_add_f64s(hs, lin(simd, c, s), z)
}

/// dp54's stages one after another over the whole state (any coordinates): k2 … k7 (k7 at the
/// step's end `y1`) from z and k1 = ż, then the error estimate into `e`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn staged<T: pulp::Simd>(
    ctx: &Ctx<T>,
    tau: f64,
    [z, k1]: [&[f64]; 2],
    [k2, k3, k4, k5, k6, k7]: [&mut Vec<f64>; 6],
    y1: &mut [f64],
    tmp: &mut [f64],
    h: f64,
) {
    let (simd, n) = (ctx.simd, z.len());
    combo(simd, tmp, Some(z), h, [A21], [k1]);
    ctx.f(tau + C2 * h, tmp, k2);
    let k2 = &k2[..n];
    combo(simd, tmp, Some(z), h, [A31, A32], [k1, k2]);
    ctx.f(tau + C3 * h, tmp, k3);
    let k3 = &k3[..n];
    combo(simd, tmp, Some(z), h, [A41, A42, A43], [k1, k2, k3]);
    ctx.f(tau + C4 * h, tmp, k4);
    let k4 = &k4[..n];
    combo(
        simd,
        tmp,
        Some(z),
        h,
        [A51, A52, A53, A54],
        [k1, k2, k3, k4],
    );
    ctx.f(tau + C5 * h, tmp, k5);
    let k5 = &k5[..n];
    let c6 = [A61, A62, A63, A64, A65];
    combo(simd, tmp, Some(z), h, c6, [k1, k2, k3, k4, k5]);
    ctx.f(tau + h, tmp, k6);
    let k6 = &k6[..n];
    let y1 = &mut y1[..n];
    let c7 = [A71, A73, A74, A75, A76];
    combo(simd, y1, Some(z), h, c7, [k1, k3, k4, k5, k6]);
    ctx.f(tau + h, y1, k7);
    let k7 = &k7[..n];
    let ce = [E1, E3, E4, E5, E6, E7];
    combo(simd, tmp, None, h, ce, [k1, k3, k4, k5, k6, k7]);
}

const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// Floor of the remembered error (and its initial value).
const FACOLD_MIN: f64 = 1e-4;

/// Dormand–Prince 5(4) stepper state.
#[derive(Debug, Clone, Default)]
pub struct Dp54 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    tmp: Vec<f64>,
    y1: Vec<f64>,
    /// In modal coordinates: the physical error estimate of the last try.
    ep: Vec<f64>,
    /// Lane masks of the error norm's displacement and velocity components (see
    /// [`split_sum_sq`]), for the length of the error vector.
    masks: Vec<f64>,
    /// (error vector length, DOFs) that `masks` was built for.
    masks_shape: (usize, usize),
    /// ln facold of Hairer's PI control (facold = the last accepted error, at least 1e-4).
    ln_facold: f64,
    last_rejected: bool,
    evals: u64,
    /// Take the stages one after another over the whole state even in modal coordinates (the
    /// fused path's slow twin, for tests).
    pub(crate) staged: bool,
}

impl Dp54 {
    /// A fresh stepper (buffers sized on first use).
    pub fn new() -> Dp54 {
        Dp54 {
            ln_facold: math::ln(FACOLD_MIN),
            ..Dp54::default()
        }
    }

    #[inline(always)]
    fn size(&mut self, n: usize) {
        if self.y1.len() != n {
            for v in [
                &mut self.k2,
                &mut self.k3,
                &mut self.k4,
                &mut self.k5,
                &mut self.k6,
                &mut self.k7,
                &mut self.tmp,
                &mut self.y1,
            ] {
                *v = vec![0.0; n];
            }
        }
    }
}

impl Stepper for Dp54 {
    const EQUAL_STEPS: bool = true;
    const MODAL: bool = true;

    #[inline(always)]
    fn attempt<T: pulp::Simd>(
        &mut self,
        ctx: &Ctx<T>,
        tau: f64,
        z: &[f64],
        f0: &[f64],
        h: f64,
        _first: bool,
    ) -> f64 {
        let n = z.len();
        self.size(n);
        // Re-slice everything to n so the loops compile without bounds checks and vectorize.
        let (z, k1) = (&z[..n], &f0[..n]);
        let Dp54 {
            k2,
            k3,
            k4,
            k5,
            k6,
            k7,
            tmp,
            y1,
            ..
        } = self;
        let simd = ctx.simd;
        let tmp = &mut tmp[..n];
        let whole_pairs = std::mem::size_of::<T::f64s>() == std::mem::size_of::<T::c64s>();
        if let (Some(c), true, false) = (ctx.eom.modal_coefficients(), whole_pairs, self.staged) {
            // Modal coordinates: every mode's stages depend on that mode alone, so each SIMD
            // vector of modes runs through all seven stages in registers, the vectors
            // independent of each other (instead of seven passes over the state, each waiting
            // on the last and on a call into the right-hand side). The same operations in the
            // same order as the staged path below: the same bits.
            let u = |c: f64| ctx.iv.u0 + ctx.iv.slope * (tau + c * h);
            let us = [u(C2), u(C3), u(C4), u(C5), u(1.0)].map(|v| simd.splat_f64s(v));
            fn v<T: pulp::Simd>(x: &[f64], n: usize) -> &[T::f64s] {
                T::as_simd_f64s(&x[..n]).0
            }
            fn w<T: pulp::Simd>(x: &mut [f64], n: usize) -> &mut [T::f64s] {
                T::as_mut_simd_f64s(&mut x[..n]).0
            }
            let c = [v::<T>(c[0], n), v::<T>(c[1], n), v::<T>(c[2], n)];
            let (z, k1) = (v::<T>(z, n), v::<T>(k1, n));
            let (k2, k3, k4) = (w::<T>(k2, n), w::<T>(k3, n), w::<T>(k4, n));
            let (k5, k6, k7) = (w::<T>(k5, n), w::<T>(k6, n), w::<T>(k7, n));
            let (y1, e) = (w::<T>(y1, n), w::<T>(tmp, n));
            let hs = simd.splat_f64s(h);
            for r in 0..e.len() {
                let cr = [c[0][r], c[1][r], c[2][r]];
                let (zr, s1) = (z[r], k1[r]);
                let s2 = modal_rhs_vector(simd, cr, stage(simd, zr, hs, [A21], [s1]), us[0]);
                let t = stage(simd, zr, hs, [A31, A32], [s1, s2]);
                let s3 = modal_rhs_vector(simd, cr, t, us[1]);
                let t = stage(simd, zr, hs, [A41, A42, A43], [s1, s2, s3]);
                let s4 = modal_rhs_vector(simd, cr, t, us[2]);
                let t = stage(simd, zr, hs, [A51, A52, A53, A54], [s1, s2, s3, s4]);
                let s5 = modal_rhs_vector(simd, cr, t, us[3]);
                let c6 = [A61, A62, A63, A64, A65];
                let t = stage(simd, zr, hs, c6, [s1, s2, s3, s4, s5]);
                let s6 = modal_rhs_vector(simd, cr, t, us[4]);
                let c7 = [A71, A73, A74, A75, A76];
                let y = stage(simd, zr, hs, c7, [s1, s3, s4, s5, s6]);
                let s7 = modal_rhs_vector(simd, cr, y, us[4]);
                let ce = [E1, E3, E4, E5, E6, E7];
                e[r] = simd.mul_f64s(hs, lin(simd, ce, [s1, s3, s4, s5, s6, s7]));
                (k2[r], k3[r], k4[r], k5[r], k6[r], k7[r], y1[r]) = (s2, s3, s4, s5, s6, s7, y);
            }
        } else {
            staged(ctx, tau, [z, k1], [k2, k3, k4, k5, k6, k7], y1, tmp, h);
        }
        self.evals += 6;
        let (z, y1) = (&z[..n], &self.y1[..n]);
        // In modal coordinates the error is taken back to the physical one (one
        // matrix-vector product), so that the norm is the same.
        let tmp: &[f64] = if ctx.eom.is_modal() {
            let tmp = &self.tmp[..n];
            let np = ctx.eom.physical_len();
            if self.ep.len() != np {
                self.ep = vec![0.0; np];
            }
            ctx.eom.physical1(simd, tmp, &mut self.ep);
            &self.ep
        } else {
            &self.tmp[..n]
        };
        // Scale: atol_i + rtol × the largest |relative displacement| (or velocity) of any node
        // at either end of the step, so that rtol is relative to the response amplitude.
        // The n DOFs' displacements, then their velocities (then zero padding).
        let (dofs, half) = (2 * ctx.eom.n, ctx.eom.n);
        let [gy, gv, ga] = ctx.scale.unwrap_or_else(|| {
            [
                max_abs2(&z[..half], &y1[..half]),
                max_abs2(&z[half..dofs], &y1[half..dofs]),
                ctx.eom
                    .output_accel_max(z)
                    .max(ctx.eom.output_accel_max(y1)),
            ]
        });
        let sy = 1.0 / (ctx.tol.atol_y + ctx.tol.rtol * gy);
        let sv = 1.0 / (ctx.tol.atol_v + ctx.tol.rtol * gv);
        let len = tmp.len();
        if self.masks_shape != (len, half) {
            self.masks_shape = (len, half);
            self.masks = (0..2 * len)
                .map(|i| {
                    let (kind, i) = (i / len, i % len);
                    f64::from(u8::from(i / half == kind && i < dofs))
                })
                .collect();
        }
        let [ey, ev] = split_sum_sq(simd, tmp, &self.masks);
        let acc = sy * sy * ey + sv * sv * ev;
        // The outputs' accelerations are algebraic in the state: their error is the same rows
        // applied to the error estimate. Stiff nodes amplify a state error that the norm above
        // accepts (2.6 % rms on G/H at rtol 1e-6 without this part), so the largest of them,
        // relative to the largest output acceleration, is held to rtol as well.
        let ea = ctx.eom.output_accel_max(tmp) / (ctx.tol.atol_a + ctx.tol.rtol * ga);
        (acc / dofs as f64).sqrt().max(ea)
    }

    #[inline(always)]
    fn propose(&mut self, h: f64, err: f64, accepted: bool) -> f64 {
        // err^α = exp(α ln err), and the PI factor err^α / facold^β in one exponential: one
        // logarithm and one exponential per try (they are on the step's critical path).
        let ln_err = math::ln(err);
        if accepted {
            let ratio = math::exp(EXPO1 * ln_err - BETA * self.ln_facold);
            let fac = (ratio / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            self.ln_facold = ln_err.max(math::ln(FACOLD_MIN));
            let hn = h / fac;
            if std::mem::replace(&mut self.last_rejected, false) {
                hn.min(h)
            } else {
                hn
            }
        } else {
            self.last_rejected = true;
            let fac11 = math::exp(EXPO1 * ln_err);
            h / (fac11 / SAFE).min(1.0 / FAC_MIN)
        }
    }

    #[inline(always)]
    fn prepare_dense<T: pulp::Simd>(&mut self, _ctx: &Ctx<T>, _tau: f64, _h: f64) {
        // The continuous extension needs only the stages, per component (see dense_poly).
    }

    #[inline(always)]
    fn dense_poly(&self, z: &[f64], f0: &[f64], h: f64, i: usize) -> [f64; 5] {
        // Hairer's form r0 + θ(r1 + (1−θ)(r2 + θ(r3 + (1−θ) r4))), expanded in powers of θ.
        let d = self.y1[i] - z[i];
        let r2 = h * f0[i] - d;
        let r3 = d - h * self.k7[i] - r2;
        let r4 = h
            * (D1 * f0[i]
                + D3 * self.k3[i]
                + D4 * self.k4[i]
                + D5 * self.k5[i]
                + D6 * self.k6[i]
                + D7 * self.k7[i]);
        [z[i], d + r2, r3 + r4 - r2, -(r3 + 2.0 * r4), r4]
    }

    #[inline(always)]
    fn commit<T: pulp::Simd>(
        &mut self,
        _ctx: &Ctx<T>,
        _tau_end: f64,
        z: &mut Vec<f64>,
        f: &mut Vec<f64>,
    ) {
        std::mem::swap(z, &mut self.y1);
        std::mem::swap(f, &mut self.k7);
    }

    fn rhs_evals(&self) -> u64 {
        self.evals
    }
}
