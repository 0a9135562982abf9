//! The adaptive-step driver shared by [`super::dp54`] and [`super::rk4`]: step-size control,
//! steps aligned to the drive samples, joint event location on dense output, the step floor.
//!
//! Each sample interval [t_k, t_{k+1}] is integrated with the drive linear across it; steps
//! never cross a sample (the drive's derivative jumps there), so the outputs are exact step
//! ends. With a slide-and-bang joint, after every accepted step the deflection of each joint
//! spring is checked on the step's dense output at θ = ¼, ½, ¾, 1; the first point where it has
//! left its region by more than ε = 1e-9·gap is bracketed and bisected to ~2⁻⁵⁰ of the step, the
//! step is redone to that instant (at least 1e-6 of the step, so that a state sitting on the
//! threshold to rounding still advances), and the spring's region switches there (any spring
//! outside its region by more than ε/2 at a step end switches). The right-hand side
//! is thus smooth within every step and the step size is not ground down at the kinks.

use super::drive::Base;
use super::eom::{Eom, Rhs};
use super::plant::{Plant, SimError, SimOptions, SimOutput, StepStats};
use super::spring::{inside, region_of};

/// Smallest step, as a fraction of the sample interval, before the integration gives up.
pub const MIN_STEP_FRACTION: f64 = 1e-9;
/// Most steps (accepted + rejected) in one sample interval before giving up.
pub const MAX_STEPS_PER_SAMPLE: u64 = 1_000_000;
/// Dense-output points (fractions of a step) at which the joint regions are checked.
const EVENT_CHECKS: [f64; 4] = [0.25, 0.5, 0.75, 1.0];
/// Region-exit tolerance, as a fraction of the gap.
pub(crate) const EVENT_EPS: f64 = 1e-9;
/// Shortest step to an event, as a fraction of the step it was found in.
pub(crate) const EVENT_MIN_FRACTION: f64 = 1e-6;

/// The drive across one sample interval: u(τ) = u0 + slope·τ, with the driven nodes' velocity
/// and displacement at its start.
#[derive(Debug, Clone, Copy)]
pub struct Interval {
    /// Drive at the start of the sample interval, m/s².
    pub u0: f64,
    /// Drive slope across the interval, m/s³.
    pub slope: f64,
    /// Driven-node velocity at the interval start, m/s.
    pub vd0: f64,
    /// Driven-node displacement at the interval start, m.
    pub xd0: f64,
}

/// Error tolerances: `atol_y` (m) on every relative displacement, `atol_v` (m/s) on every
/// relative velocity, `atol_a` (m/s²) on the output nodes' accelerations (dp54), and `rtol`.
#[derive(Debug, Clone, Copy)]
pub struct Tol {
    /// Absolute tolerance of the displacement components, m.
    pub atol_y: f64,
    /// Absolute tolerance of the velocity components, m/s.
    pub atol_v: f64,
    /// Absolute tolerance of the output nodes' accelerations, m/s² (dp54's error norm).
    pub atol_a: f64,
    /// Relative tolerance.
    pub rtol: f64,
}

impl Tol {
    /// Absolute tolerance of state component `i` for `n` DOFs.
    #[inline(always)]
    pub fn atol(&self, i: usize, n: usize) -> f64 {
        if i < n { self.atol_y } else { self.atol_v }
    }
}

/// Everything a step needs besides the stepper's own buffers. `simd` is the instruction set
/// that the whole sample loop was compiled for ([`pulp::Simd`]): the stepper's vector sums use
/// it, and the right-hand side is called compiled for it, without detecting the CPU again.
pub struct Ctx<'a, T> {
    /// The instruction set.
    pub simd: T,
    /// Equations of motion.
    pub eom: &'a Eom,
    /// Joint regions (frozen for the step).
    pub regions: &'a [i8],
    /// The error norm's scales, if taken at the samples (see [`AdaptivePlant::sample_scale`]):
    /// the largest |relative displacement| (m) and |relative velocity| (m/s) of any node, and
    /// the largest |acceleration| (m/s², [`super::eom::Eom::output_accel_max`]) of any output
    /// node, at the interval's start and at the sample before. `None`: the stepper takes them
    /// at the ends of each step.
    pub scale: Option<[f64; 3]>,
    /// The drive across the current sample interval.
    pub iv: Interval,
    /// Tolerances.
    pub tol: Tol,
}

impl<T: pulp::Simd> Ctx<'_, T> {
    /// ż at local time `tau` in the interval: one call into the right-hand side compiled for
    /// `simd` (inlining it at every stage would multiply the code by its fixed-size variants).
    #[inline(always)]
    pub fn f(&self, tau: f64, z: &[f64], dz: &mut [f64]) {
        self.simd.vectorize(Rhs {
            eom: self.eom,
            z,
            u: self.iv.u0 + self.iv.slope * tau,
            regions: self.regions,
            dz,
        })
    }

    /// Driven-node (acceleration, velocity, displacement) at local time `tau`.
    #[inline]
    pub fn base(&self, tau: f64) -> (f64, f64, f64) {
        let Interval {
            u0,
            slope: s,
            vd0,
            xd0,
        } = self.iv;
        (
            u0 + s * tau,
            vd0 + tau * (u0 + 0.5 * s * tau),
            xd0 + tau * (vd0 + tau * (0.5 * u0 + s * tau / 6.0)),
        )
    }
}

/// One-step method with error estimate and dense output.
pub trait Stepper {
    /// Split what is left of a sample interval into equal steps no longer than the proposal
    /// (true), or take the proposal and clip the last step to the interval's end (false, the
    /// thesis's `odeint`).
    const EQUAL_STEPS: bool;
    /// Whether the stepper works in modal coordinates ([`Eom::is_modal`]).
    const MODAL: bool;
    /// Try a step of `h` from (`tau`, `z`) with ż(`tau`) = `f0`; keep the result internally and
    /// return the scaled error (≤ 1: acceptable). `first` is true for the first try of a step.
    fn attempt<T: pulp::Simd>(
        &mut self,
        ctx: &Ctx<T>,
        tau: f64,
        z: &[f64],
        f0: &[f64],
        h: f64,
        first: bool,
    ) -> f64;
    /// Next step size after a try of `h` with error `err`.
    fn propose(&mut self, h: f64, err: f64, accepted: bool) -> f64;
    /// Build the dense output of the last try (from `tau`, step `h`), if it needs more than
    /// the try's stages.
    fn prepare_dense<T: pulp::Simd>(&mut self, ctx: &Ctx<T>, tau: f64, h: f64);
    /// Component `i` of the dense output of the last try (start state `z`, `f0`, step `h`;
    /// after [`Stepper::prepare_dense`]) as a polynomial in the fraction θ of the step:
    /// coefficients of θ⁰ … θ⁴.
    fn dense_poly(&self, z: &[f64], f0: &[f64], h: f64, i: usize) -> [f64; 5];
    /// Move the last try's end state into `z` and its derivative into `f`.
    fn commit<T: pulp::Simd>(
        &mut self,
        ctx: &Ctx<T>,
        tau_end: f64,
        z: &mut Vec<f64>,
        f: &mut Vec<f64>,
    );
    /// Right-hand-side evaluations so far.
    fn rhs_evals(&self) -> u64;
}

/// A streaming plant driven by an adaptive one-step method.
pub struct AdaptivePlant<S: Stepper> {
    eom: Eom,
    stepper: S,
    z: Vec<f64>,
    f: Vec<f64>,
    /// In modal coordinates, the physical state of `z` at the last sample (else empty).
    zp: Vec<f64>,
    /// Largest |y|, |ẏ|, |output acceleration| at the sample before the last.
    g_prev: [f64; 3],
    /// Take the error norm's scales at the samples, not at the ends of each step: the default
    /// in modal coordinates, where the state at a step's end is not physical (and computing
    /// it would cost as much as the rest of the step); settable for tests.
    pub(crate) sample_scale: bool,
    regions: Vec<i8>,
    /// Scratch: each joint spring's deflection over the last step, as a polynomial in θ.
    deflections: Vec<[f64; 5]>,
    tol: Tol,
    h: f64,
    f_valid: bool,
    base: Base,
    stats: StepStats,
}

impl<S: Stepper> AdaptivePlant<S> {
    /// At rest, with an initial step of half the period of the stiffest node's own frequency.
    pub fn new(eom: Eom, stepper: S, opts: &SimOptions) -> Self {
        assert!(
            S::MODAL || !eom.is_modal(),
            "stepper without modal coordinates"
        );
        let (n, len) = (eom.n, eom.state_len());
        let wmax = (0..n)
            .map(|i| (eom.k_ff[i][i] / eom.m[i]).abs().sqrt())
            .fold(0.0, f64::max);
        let hs = 1.0 / opts.fs;
        let h = if wmax > 0.0 { (0.5 / wmax).min(hs) } else { hs };
        let tol = Tol {
            atol_y: opts.atol,
            atol_v: opts.atol * std::f64::consts::PI * opts.fs,
            atol_a: opts.atol * (std::f64::consts::PI * opts.fs).powi(2),
            rtol: opts.rtol,
        };
        let regions = vec![0; eom.springs.len()];
        let deflections = vec![[0.0; 5]; eom.springs.len()];
        AdaptivePlant {
            z: vec![0.0; len],
            f: vec![0.0; len],
            zp: vec![
                0.0;
                if eom.is_modal() {
                    eom.physical_len()
                } else {
                    0
                }
            ],
            g_prev: [0.0; 3],
            sample_scale: eom.is_modal(),
            regions,
            deflections,
            tol,
            h,
            f_valid: false,
            base: Base::new(opts.fs),
            stats: StepStats::default(),
            eom,
            stepper,
        }
    }

    /// The physical state.
    fn physical(&self) -> &[f64] {
        if self.eom.is_modal() {
            &self.zp
        } else {
            &self.z
        }
    }

    /// |z| of the physical state now (for error reports: in modal coordinates `zp` holds the
    /// last sample's, so the current one is computed).
    fn state_norm(&self) -> f64 {
        let norm = |p: &[f64]| p.iter().map(|v| v * v).sum::<f64>().sqrt();
        if self.eom.is_modal() {
            let mut p = vec![0.0; self.eom.physical_len()];
            self.eom.physical1(pulp::Scalar::new(), &self.z, &mut p);
            norm(&p)
        } else {
            norm(&self.z)
        }
    }

    /// Integrate across one sample interval, drive u0 → u1.
    #[inline(always)]
    fn interval<T: pulp::Simd>(&mut self, simd: T, u0: f64, u1: f64) -> Result<(), SimError> {
        let fs = self.base.fs;
        let hs = 1.0 / fs;
        let floor = MIN_STEP_FRACTION * hs;
        let t0 = self.base.time();
        let iv = Interval {
            u0,
            slope: (u1 - u0) * fs,
            vd0: self.base.vd,
            xd0: self.base.xd,
        };
        let gap = self.eom.gap;
        let eps = gap.map_or(0.0, |g| EVENT_EPS * g);
        let scale = self.sample_scale.then(|| {
            let (p, n) = (self.physical(), self.eom.n);
            let mx = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let g = [mx(&p[..n]), mx(&p[n..2 * n]), self.eom.output_accel_max(p)];
            let prev = std::mem::replace(&mut self.g_prev, g);
            [g[0].max(prev[0]), g[1].max(prev[1]), g[2].max(prev[2])]
        });
        let mut tau = 0.0;
        let mut steps = 0u64;
        // ż at the start: the drive is continuous, so the previous interval's end value holds;
        // only the very first interval needs it computed.
        if !self.f_valid {
            let ctx = Ctx {
                simd,
                eom: &self.eom,
                regions: &self.regions,
                scale,
                iv,
                tol: self.tol,
            };
            ctx.f(0.0, &self.z, &mut self.f);
            self.stats.rhs_evals += 1;
            self.f_valid = true;
        }
        while hs - tau > 1e-12 * hs {
            let rem = hs - tau;
            let h_before = self.h;
            let mut h = if tau + 1.01 * self.h >= hs {
                rem
            } else if S::EQUAL_STEPS {
                // Equal steps to the end of the interval, none longer than the proposal: no
                // short last step to waste.
                rem / (rem / self.h).ceil()
            } else {
                self.h
            };
            let clipped = h < h_before;
            let mut first = true;
            let err = loop {
                if h < floor {
                    return Err(SimError::StepTooSmall {
                        time: t0 + tau,
                        step: h,
                        floor,
                        state_norm: self.state_norm(),
                    });
                }
                steps += 1;
                if steps > MAX_STEPS_PER_SAMPLE {
                    return Err(SimError::StepTooSmall {
                        time: t0 + tau,
                        step: h,
                        floor: hs / MAX_STEPS_PER_SAMPLE as f64,
                        state_norm: self.state_norm(),
                    });
                }
                let ctx = Ctx {
                    simd,
                    eom: &self.eom,
                    regions: &self.regions,
                    scale,
                    iv,
                    tol: self.tol,
                };
                let err = self.stepper.attempt(&ctx, tau, &self.z, &self.f, h, first);
                first = false;
                if err <= 1.0 {
                    break err;
                }
                self.stats.rejected += 1;
                h = if err.is_finite() {
                    self.stepper.propose(h, err, false)
                } else {
                    0.25 * h
                };
            };
            let hn = self.stepper.propose(h, err, true);
            self.h = if clipped && hn >= h {
                hn.max(h_before)
            } else {
                hn
            };
            self.stats.accepted += 1;
            let ctx = Ctx {
                simd,
                eom: &self.eom,
                regions: &self.regions,
                scale,
                iv,
                tol: self.tol,
            };
            let mut h_used = h;
            if let Some(g) = gap {
                self.stepper.prepare_dense(&ctx, tau, h);
                for (p, s) in self.deflections.iter_mut().zip(&self.eom.springs) {
                    let at = |i: Option<usize>| {
                        i.map_or([0.0; 5], |i| {
                            self.stepper.dense_poly(&self.z, &self.f, h, i)
                        })
                    };
                    let (a, b) = (at(s.a), at(s.b));
                    *p = std::array::from_fn(|k| a[k] - b[k]);
                }
                if let Some(theta) = first_exit(&self.deflections, &self.regions, g, eps) {
                    // Redo the step up to the exit so the region switches on the solution.
                    // A floor on the fraction guarantees progress when the state sits on the
                    // threshold to rounding; it overshoots the kink by a negligible δ̇·1e-6·h.
                    h_used = theta.max(EVENT_MIN_FRACTION) * h;
                    self.stepper
                        .attempt(&ctx, tau, &self.z, &self.f, h_used, true);
                }
            }
            self.stepper
                .commit(&ctx, tau + h_used, &mut self.z, &mut self.f);
            tau += h_used;
            if let Some(g) = gap {
                let y = &self.z[..self.eom.n];
                let mut switched = false;
                for (s, r) in self.eom.springs.iter().zip(self.regions.iter_mut()) {
                    let d = s.deflection(y);
                    // Half the detection threshold: a step ended by an event always switches.
                    if inside(*r, d, g) < -0.5 * eps {
                        *r = region_of(d, g);
                        switched = true;
                        self.stats.events += 1;
                    }
                }
                if switched {
                    self.eom.set_regions(&self.regions);
                    let ctx = Ctx {
                        simd,
                        eom: &self.eom,
                        regions: &self.regions,
                        scale,
                        iv,
                        tol: self.tol,
                    };
                    ctx.f(tau, &self.z, &mut self.f);
                    self.stats.rhs_evals += 1;
                }
            }
            if !all_finite(&self.z) {
                return Err(SimError::NonFinite {
                    time: t0 + tau,
                    step: h_used,
                });
            }
        }
        if self.eom.is_modal() {
            self.eom.physical1(simd, &self.z, &mut self.zp);
        }
        Ok(())
    }
}

/// Whether every component is finite: Σ 0·xᵢ in eight lanes is NaN exactly when some xᵢ is
/// infinite or NaN (a branch-free pass that vectorizes, unlike a short-circuiting `all`).
#[inline(always)]
pub(crate) fn all_finite(x: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let c = x.chunks_exact(8);
    for (l, v) in c.remainder().iter().enumerate() {
        acc[l] += 0.0 * v;
    }
    for v in c {
        for l in 0..8 {
            acc[l] += 0.0 * v[l];
        }
    }
    acc.iter().sum::<f64>() == 0.0
}

/// Earliest fraction θ ∈ (0, 1] of the last step at which a joint spring has left its region by
/// more than `eps`, or `None`; `deflections` are the springs' deflections over the step as
/// polynomials in θ (coefficients of θ⁰ … θ⁴).
fn first_exit(deflections: &[[f64; 5]], regions: &[i8], g: f64, eps: f64) -> Option<f64> {
    let out = |theta: f64| -> bool {
        deflections.iter().zip(regions).any(|(c, &r)| {
            let d = (((c[4] * theta + c[3]) * theta + c[2]) * theta + c[1]) * theta + c[0];
            inside(r, d, g) < -eps
        })
    };
    let mut lo = 0.0;
    let hi = EVENT_CHECKS.iter().copied().find(|&th| {
        let o = out(th);
        if !o {
            lo = th;
        }
        o
    })?;
    let mut hi = hi;
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if out(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The sample loop of [`AdaptivePlant::advance`] as a [`pulp::WithSimd`] operation: the stepper
/// is inlined into pulp's `#[target_feature]` function, so its vector loops compile for AVX2
/// where the CPU has it.
struct Advance<'a, S: Stepper> {
    plant: &'a mut AdaptivePlant<S>,
    drive: &'a [f64],
    out: &'a mut SimOutput,
}

impl<S: Stepper> pulp::WithSimd for Advance<'_, S> {
    type Output = Result<(), SimError>;
    #[inline(always)]
    fn with_simd<T: pulp::Simd>(self, simd: T) -> Self::Output {
        let p = self.plant;
        for &u in self.drive {
            if p.base.started() {
                let u0 = p.base.u_prev;
                p.interval(simd, u0, u)?;
            }
            p.base.push(u);
            p.eom
                .write_outputs(p.physical(), u, p.base.vd, p.base.xd, self.out);
        }
        Ok(())
    }
}

impl<S: Stepper> Plant for AdaptivePlant<S> {
    fn advance(&mut self, drive: &[f64], out: &mut SimOutput) -> Result<(), SimError> {
        self.base.check(drive)?;
        crate::simd::dispatch(Advance {
            plant: self,
            drive,
            out,
        })
    }

    fn time(&self) -> f64 {
        self.base.time()
    }

    fn stats(&self) -> StepStats {
        StepStats {
            rhs_evals: self.stats.rhs_evals + self.stepper.rhs_evals(),
            ..self.stats
        }
    }

    fn samples(&self) -> u64 {
        self.base.k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;
    use crate::model::Model;
    use crate::sim::{dp54::Dp54, rk4::Rk4};

    /// `all_finite` against the short-circuiting `all`: every length to 19 (tails included),
    /// a non-finite value (±∞, NaN) at every position, among the largest and smallest finite
    /// magnitudes.
    #[test]
    fn all_finite_is_the_naive_check() {
        for len in 0..20 {
            let base: Vec<f64> = (0..len)
                .map(|i| [f64::MAX, -f64::MAX, 1.0, f64::MIN_POSITIVE, -0.0][i % 5])
                .collect();
            assert!(all_finite(&base), "len {len}");
            for i in 0..len {
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                    let mut x = base.clone();
                    x[i] = bad;
                    assert_eq!(all_finite(&x), x.iter().all(|v| v.is_finite()));
                    assert!(!all_finite(&x), "len {len}, {bad} at {i}");
                }
            }
        }
    }

    /// The dp54 twin tests' setting: dp54 with every node out, 800 samples of 1 g white noise
    /// (10–2000 Hz, `seed`), and the default model's equations of motion in physical and in
    /// modal coordinates.
    fn dp54_twins(seed: u64) -> (SimOptions, Vec<f64>, Eom, Eom) {
        let m = Model::los_alamos();
        let opts = SimOptions {
            integrator: crate::sim::IntegratorKind::Dp54,
            outputs: (0..m.n()).collect(),
            ..SimOptions::default()
        };
        let u = crate::sim::drive::white_noise(800, opts.fs, 10.0, 2000.0, crate::units::G, seed);
        let phys = Eom::new(&m, &opts, None).unwrap();
        let mut modal = phys.clone();
        let mf = crate::sim::exact::ModalForm::new(&phys).unwrap();
        assert!(modal.use_modal(&mf));
        (opts, u, phys, modal)
    }

    /// dp54's fused modal stages (all seven stages per SIMD vector of modes) against its
    /// staged path (one pass over the state per stage, through the right-hand side): the same
    /// operations in the same order, so the same bits in every output and the same step counts.
    #[test]
    fn fused_modal_stages_equal_the_staged_ones() {
        use crate::sim::{Plant, SimOutput};
        let (opts, u, _, eom) = dp54_twins(4);
        let mut staged = Dp54::new();
        staged.staged = true;
        let mut a = AdaptivePlant::new(eom.clone(), Dp54::new(), &opts);
        let mut b = AdaptivePlant::new(eom, staged, &opts);
        let (mut oa, mut ob) = (SimOutput::for_options(&opts), SimOutput::for_options(&opts));
        a.advance(&u, &mut oa).unwrap();
        b.advance(&u, &mut ob).unwrap();
        assert_eq!(a.stats(), b.stats());
        assert!(a.stats().accepted > 800);
        for (x, y) in oa
            .accel
            .iter()
            .chain([&oa.force])
            .zip(ob.accel.iter().chain([&ob.force]))
        {
            for (p, q) in x.iter().zip(y) {
                assert_eq!(p.to_bits(), q.to_bits());
            }
        }
    }

    /// dp54 in modal coordinates against its slow twin in physical coordinates with the same
    /// error norm (scales taken at the samples): a Runge–Kutta method commutes with a linear
    /// change of coordinates, so both take the same steps (counts equal) and give the same
    /// outputs to rounding, within 1e-10 of each output's rms (measured: see the message).
    #[test]
    fn modal_dp54_takes_the_physical_steps() {
        use crate::sim::{Plant, SimOutput};
        let (opts, u, phys, modal) = dp54_twins(3);
        let mut a = AdaptivePlant::new(modal, Dp54::new(), &opts);
        let mut b = AdaptivePlant::new(phys, Dp54::new(), &opts);
        assert!(a.sample_scale && !b.sample_scale);
        b.sample_scale = true;
        let (mut oa, mut ob) = (SimOutput::for_options(&opts), SimOutput::for_options(&opts));
        a.advance(&u, &mut oa).unwrap();
        b.advance(&u, &mut ob).unwrap();
        let (sa, sb) = (a.stats(), b.stats());
        assert_eq!((sa.accepted, sa.rejected), (sb.accepted, sb.rejected));
        let mut worst = 0.0f64;
        for (x, y) in oa
            .accel
            .iter()
            .chain([&oa.force])
            .zip(ob.accel.iter().chain([&ob.force]))
        {
            let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
            for (p, q) in x.iter().zip(y) {
                worst = worst.max((p - q).abs() / rms);
            }
        }
        eprintln!("modal vs physical dp54: {sa:?}, worst {worst:e} of rms");
        assert!(worst <= 1e-10, "worst {worst:e} of rms");
    }

    /// Each stepper's dense output, as the polynomial `dense_poly` gives, against steps taken
    /// to the same fractions θ of the step from the same start (an independent evaluation of
    /// the same solution): at θ = 1 it is the step's end to rounding, and at θ = ¼, ½, ¾ it
    /// agrees with the shorter steps within a fraction of the motion over the step: 1e-4 for
    /// dp54's 4th-order continuous extension (measured 1.4e-5) and 1e-2 for rk4's Hermite cubic
    /// (measured 2.3e-3: its error is about (ωh)³ of the stiffest mode, with the step here
    /// 1/40 of that mode's period). A wrong coefficient gives a discrepancy of the order of the
    /// motion.
    #[test]
    fn dense_polynomials_follow_the_steps() {
        fn check<S: Stepper>(mut st: S, label: &str, tol: f64) {
            let m = Model::los_alamos();
            let opts = SimOptions::default();
            let eom = Eom::new(&m, &opts, None).unwrap();
            let n = eom.state_len();
            let mut z = vec![0.0; n];
            for i in 0..2 * eom.n {
                z[i] = math::sin((i as f64) * 0.7) * if i < eom.n { 1e-6 } else { 1e-2 };
            }
            let ctx = Ctx {
                simd: pulp::Scalar::new(),
                eom: &eom,
                regions: &[],
                scale: None,
                iv: Interval {
                    u0: 3.0,
                    slope: 2e4,
                    vd0: 0.0,
                    xd0: 0.0,
                },
                tol: Tol {
                    atol_y: 1e-15,
                    atol_v: 1e-11,
                    atol_a: 1e-7,
                    rtol: 1e-6,
                },
            };
            let mut f0 = vec![0.0; n];
            ctx.f(0.0, &z, &mut f0);
            let h = 0.025 / 20.04e3;
            let end = |st: &mut S, hh: f64| {
                st.attempt(&ctx, 0.0, &z, &f0, hh, true);
                let (mut ze, mut fe) = (z.clone(), f0.clone());
                st.commit(&ctx, hh, &mut ze, &mut fe);
                ze
            };
            let y1 = end(&mut st, h);
            st.attempt(&ctx, 0.0, &z, &f0, h, true);
            st.prepare_dense(&ctx, 0.0, h);
            let polys: Vec<[f64; 5]> = (0..n).map(|i| st.dense_poly(&z, &f0, h, i)).collect();
            let at = |p: &[f64; 5], t: f64| (((p[4] * t + p[3]) * t + p[2]) * t + p[1]) * t + p[0];
            for (i, p) in polys.iter().enumerate() {
                assert!(
                    (at(p, 1.0) - y1[i]).abs() <= 1e-13 * y1[i].abs().max(1e-20),
                    "{label} θ=1 [{i}]"
                );
            }
            for theta in [0.25, 0.5, 0.75] {
                let yt = end(&mut st, theta * h);
                for (i, p) in polys.iter().enumerate().take(2 * eom.n) {
                    let motion = (yt[i] - z[i]).abs();
                    let d = (at(p, theta) - yt[i]).abs();
                    assert!(
                        d <= tol * motion,
                        "{label} θ={theta} [{i}]: {d:e} of {motion:e}"
                    );
                }
            }
        }
        check(Dp54::new(), "dp54", 1e-4);
        check(Rk4::new(), "rk4", 1e-2);
    }
}
