//! Piecewise-exact integration of the slide-and-bang joint: the `exact` integrator with a
//! nonlinear joint.
//!
//! With every spring's region frozen ([`super::joint`]) the assembly is linear. A slipping
//! spring has stiffness 0.1 k; a bearing one has its nominal k plus the constant force
//! 0.9 k g r along its deflection (r = ±1 its region). So within one combination of regions
//!
//! M ÿ + C ẏ + K_S y = −M 1 a(t) + Σ_bearing 0.9 k_s g r_s e_s,
//! K_S = K_ff − 0.9 Σ_slipping k_s e_s e_sᵀ,
//!
//! with e_s = e_a − e_b (free ends only). In the modal coordinates of (M, C, K_S)
//! ([`super::exact::ModalForm`], q = V⁻¹z̃) each mode obeys q̇ = λq + b a(t) + β, and over a
//! time t with a(τ + t) = a(τ) + ȧ t the solution is exact:
//! q(τ + t) = e^{λt} q(τ) + t φ₁(λt) (b a(τ) + β) + t² φ₂(λt) b ȧ.
//! The modal form depends only on which springs slip (2^springs sets). Each is built the first
//! time the joint enters it, and kept.
//!
//! **Events.** Each sample interval is cut into [`PiecewisePlant::substeps`] equal sub-steps
//! with precomputed propagators. At every sub-step end, each spring's deflection δ = Re(cᵀq)
//! and its rate δ̇ = Re((c⊙λ)ᵀq) are checked against its region. As in the adaptive
//! integrators, a spring has left its region when it is outside by more than ε = 1e-9 g. A
//! spring inside at both ends of a sub-step is also checked at the extremes of the cubic
//! Hermite interpolant of (δ, δ̇) over the sub-step, exactly where that cubic leaves the region
//! (a graze between the checks). The earliest exit is located on the exact solution by Newton's
//! method kept inside its bracket (bisection when a Newton step leaves it), to 1e-13 of a
//! sub-step. The state is propagated exactly to that instant, never less than 1e-6 of a
//! sub-step on (so a state that sits on a threshold still advances), and the spring's region
//! switches. The state then moves to the new set's modal coordinates through the physical
//! state z = [y; ẏ], which is continuous, as is the force. Between events the solution is
//! exact.

use faer::c64;

use super::adaptive::{EVENT_EPS, EVENT_MIN_FRACTION};
use super::drive::Base;
use super::eom::Eom;
use super::exact::ModalForm;
use super::plant::{Plant, SimError, SimOutput, StepStats};
use super::spring::SLIP_STIFFNESS_FRACTION;
use crate::math;

/// Default sub-steps per sample interval (see the module doc): checks about 30 µs apart at
/// fs 8192. The events are located on the exact solution, so the count changes only where the
/// checks fall (1 and 16 agree to rounding, grown by the chaos, in the tests); fewer checks
/// lean more on the Hermite graze check. Measured on the default model (0.5 s, 1 g white, the
/// same 1772 events each): 1, 2, 4, 8, 16 sub-steps ran 21.3, 19.9, 18.1, 13.1, 8.1× real time
/// in one session (before the sub-step and propagation loops were vectorized).
pub const DEFAULT_SUBSTEPS: usize = 4;
/// Most joint events in one sample interval before giving up (a chattering joint).
pub const MAX_EVENTS_PER_SAMPLE: u64 = 10_000;
/// Up to this many pin-joint springs every slip set's modal form is built with the plant
/// (2^springs forms); beyond, each is built when the joint first enters it.
const EAGER_SPRINGS: usize = 6;

/// Lanes of [`Cv`]'s padding and of its dot product's accumulators.
const LANES: usize = 8;

/// A complex vector as separate real and imaginary parts, zero-padded to a multiple of
/// [`LANES`] (so that the loops vectorize without tails).
#[derive(Debug, Clone, Default)]
struct Cv {
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Cv {
    fn zeros(m: usize) -> Cv {
        let mp = m.div_ceil(LANES) * LANES;
        Cv {
            re: vec![0.0; mp],
            im: vec![0.0; mp],
        }
    }

    fn of(v: impl IntoIterator<Item = c64>) -> Cv {
        let (mut re, mut im): (Vec<f64>, Vec<f64>) = v.into_iter().map(|c| (c.re, c.im)).unzip();
        let mp = re.len().div_ceil(LANES) * LANES;
        re.resize(mp, 0.0);
        im.resize(mp, 0.0);
        Cv { re, im }
    }

    #[inline(always)]
    fn at(&self, j: usize) -> c64 {
        c64::new(self.re[j], self.im[j])
    }

    #[inline(always)]
    fn set(&mut self, j: usize, v: c64) {
        self.re[j] = v.re;
        self.im[j] = v.im;
    }

    /// Re(Σ_j self_j q_j), with [`LANES`] independent accumulators (a single running sum is a
    /// chain of dependent additions that does not vectorize).
    #[inline(always)]
    fn re_dot(&self, q: &Cv) -> f64 {
        let mut acc = [0.0; LANES];
        let chunks = self
            .re
            .chunks_exact(LANES)
            .zip(self.im.chunks_exact(LANES))
            .zip(q.re.chunks_exact(LANES).zip(q.im.chunks_exact(LANES)));
        for ((cr, ci), (qr, qi)) in chunks {
            for l in 0..LANES {
                acc[l] += cr[l] * qr[l] - ci[l] * qi[l];
            }
        }
        acc.iter().sum()
    }
}

/// The modal form of one set of slipping springs, with its sub-step propagators.
#[derive(Debug, Clone)]
struct Form {
    /// Modes kept.
    m: usize,
    /// Kept eigenvalues λ, 1/s, and 1/λ, s.
    lamv: Cv,
    inv_lam: Vec<c64>,
    /// Input b per unit base acceleration.
    bv: Cv,
    /// e^{λh} over one sub-step h.
    e: Cv,
    /// h φ₁(λh).
    p1: Cv,
    /// h φ₁(λh) b.
    p1b: Cv,
    /// h² φ₂(λh) b.
    p2b: Cv,
    /// Per spring: β of its bearing force with r = +1 (zero for a spring that slips in this
    /// set, which has no bearing force).
    beta: Vec<Vec<c64>>,
    /// Per spring: c with δ = Re(Σ_j c_j q_j), m, and c⊙λ with δ̇ = Re(Σ_j c_j λ_j q_j), m/s
    /// (cᵀb = cᵀβ = 0: the input and the bearing forces act on the velocities only).
    defl: Vec<Cv>,
    rate: Vec<Cv>,
    /// Physical state from modal: z_i = Re(Σ_j t_ij q_j), rows [y (n); ẏ (n)], by columns
    /// (each padded to `rows` rows: Re t_j, then −Im t_j, per mode j).
    t_cols: Vec<f64>,
    rows: usize,
    /// Modal state from physical: q_j = Σ_i w_ji z_i.
    from_phys: Vec<Vec<c64>>,
}

/// The piecewise-exact slide-and-bang plant.
#[derive(Debug, Clone)]
pub struct PiecewisePlant {
    eom: Eom,
    gap: f64,
    eps: f64,
    /// Sub-steps per sample interval: the joint's regions are checked at each sub-step end.
    substeps: usize,
    /// Sub-step length, s.
    hsub: f64,
    /// Modal forms by slip set (bit s set: spring s slips).
    forms: Vec<Option<Form>>,
    /// The current slip set.
    set: usize,
    regions: Vec<i8>,
    /// Modal state in `forms[set]`'s coordinates.
    q: Cv,
    /// β of the current regions, and h φ₁(λh) β.
    beta: Cv,
    p1beta: Cv,
    /// Each spring's deflection and rate at the current state.
    d0: Vec<f64>,
    v0: Vec<f64>,
    /// Scratch: the state at the next check, each spring's deflection and rate there, the
    /// physical state.
    qt: Cv,
    /// Scratch of the graze checks and the event search.
    qs: Cv,
    d1: Vec<f64>,
    v1: Vec<f64>,
    zp: Vec<f64>,
    base: Base,
    stats: StepStats,
}

/// Taylor coefficients of φ₂: 1/(n+2)!, n = 0 … 23.
const PHI2_SERIES: [f64; 24] = {
    let mut c = [0.0; 24];
    let mut f = 2.0;
    let mut n = 0;
    while n < 24 {
        c[n] = 1.0 / f;
        f *= (n + 3) as f64;
        n += 1;
    }
    c
};

/// Terms N of the φ₂ series for |x|² below each bound: the first omitted term |x|ᴺ/(N+2)!
/// is below 3e-19 (φ₂ itself is about ½).
const PHI2_TERMS: [(f64, usize); 7] = [
    (1e-6, 5),
    (1e-4, 7),
    (1e-2, 10),
    (0.04, 12),
    (0.25, 16),
    (1.0, 19),
    (4.0, 24),
];

/// Largest |x|² that [`phi012`] takes by its series (beyond, eˣ and the recurrences).
const PHI_SERIES_MAX: f64 = 0.25;

/// (eˣ, φ₁(x), φ₂(x)) with 1/x given: for |x| < ½ one Horner series for φ₂ (as many terms as
/// |x| needs, [`PHI2_TERMS`]), then φ₁ = 1 + xφ₂ and eˣ = 1 + xφ₁; beyond, eˣ and the
/// recurrences φ₁ = (eˣ − 1)/x, φ₂ = (φ₁ − 1)/x (no division: 1/x is given). Checked against
/// [`super::exact::phi12`] in the tests.
#[inline]
fn phi012(x: c64, inv_x: c64) -> (c64, c64, c64) {
    let one = c64::new(1.0, 0.0);
    let x2 = x.re * x.re + x.im * x.im;
    if x2 < PHI_SERIES_MAX {
        let terms = series_terms(x2);
        let mut p2 = c64::new(PHI2_SERIES[terms - 1], 0.0);
        for &c in PHI2_SERIES[..terms - 1].iter().rev() {
            p2 = p2 * x + c;
        }
        let p1 = one + x * p2;
        (one + x * p1, p1, p2)
    } else {
        let e = math::cexp(x);
        let p1 = (e - one) * inv_x;
        (e, p1, (p1 - one) * inv_x)
    }
}

/// One precomputed sub-step from `q` (drive `u` at its start, slope `slope`; `pb` = h φ₁ β)
/// into `out`: q ← e^{λh} q + hφ₁ b u + hφ₁ β + h²φ₂ b ȧ, on whole padded slices.
#[inline(always)]
fn substep(fm: &Form, q: &Cv, pb: &Cv, u: f64, slope: f64, out: &mut Cv) {
    let mp = q.re.len();
    let (er, ei) = (&fm.e.re[..mp], &fm.e.im[..mp]);
    let (br, bi) = (&fm.p1b.re[..mp], &fm.p1b.im[..mp]);
    let (cr, ci) = (&fm.p2b.re[..mp], &fm.p2b.im[..mp]);
    let (pr, pi) = (&pb.re[..mp], &pb.im[..mp]);
    let (qr, qi) = (&q.re[..mp], &q.im[..mp]);
    let (or, oi) = (&mut out.re[..mp], &mut out.im[..mp]);
    for i in 0..mp {
        or[i] = er[i] * qr[i] - ei[i] * qi[i] + br[i] * u + pr[i] + cr[i] * slope;
        oi[i] = er[i] * qi[i] + ei[i] * qr[i] + bi[i] * u + pi[i] + ci[i] * slope;
    }
}

/// Terms of the φ₂ series for |x|² < `x2` ([`PHI2_TERMS`]; `x2` ≤ 4).
#[inline(always)]
fn series_terms(x2: f64) -> usize {
    PHI2_TERMS
        .iter()
        .find(|(b, _)| x2 < *b)
        .map_or(PHI2_SERIES.len(), |&(_, n)| n)
}

/// Largest |x|² that [`propagate_soa`] takes by the series in its vector loop: with |x| ≤ 2 the
/// series' terms stay below 2 (no cancellation to speak of); beyond, the mode takes [`phi012`].
const SOA_SERIES_MAX: f64 = 4.0;

/// The state a time `t` after `q` (modal coordinates of `fm`; β the bias, drive `u` at the
/// start, slope `slope`) into `out`: q(t) = e^{λt} q + t φ₁(λt)(b u + β) + t² φ₂(λt) b ȧ, for all
/// modes at once. The φ functions come from one Horner series in lanes of [`LANES`] modes, with
/// as many terms as the largest |λt| among them needs ([`PHI2_TERMS`]); a mode with
/// |λt|² > [`SOA_SERIES_MAX`] is redone with [`phi012`]. Checked against [`propagator`] in the
/// tests.
#[inline(always)]
fn propagate_soa(fm: &Form, q: &Cv, beta: &Cv, t: f64, u: f64, slope: f64, out: &mut Cv) {
    let mp = q.re.len();
    let (lr, li) = (&fm.lamv.re[..mp], &fm.lamv.im[..mp]);
    let (br, bi) = (&fm.bv.re[..mp], &fm.bv.im[..mp]);
    let (gr, gi) = (&beta.re[..mp], &beta.im[..mp]);
    let (qr, qi) = (&q.re[..mp], &q.im[..mp]);
    let t2 = t * t;
    let mut r2 = 0.0f64;
    let mut beyond = false;
    for i in 0..mp {
        let x2 = (lr[i] * lr[i] + li[i] * li[i]) * t2;
        if x2 <= SOA_SERIES_MAX {
            r2 = r2.max(x2);
        } else {
            beyond = true;
        }
    }
    let terms = series_terms(r2);
    for c in (0..mp).step_by(LANES) {
        let xr: [f64; LANES] = std::array::from_fn(|l| lr[c + l] * t);
        let xi: [f64; LANES] = std::array::from_fn(|l| li[c + l] * t);
        let mut pr = [PHI2_SERIES[terms - 1]; LANES];
        let mut pi = [0.0; LANES];
        for &k in PHI2_SERIES[..terms - 1].iter().rev() {
            for l in 0..LANES {
                let (a, b) = (
                    pr[l] * xr[l] - pi[l] * xi[l] + k,
                    pr[l] * xi[l] + pi[l] * xr[l],
                );
                (pr[l], pi[l]) = (a, b);
            }
        }
        for l in 0..LANES {
            let i = c + l;
            // φ₁ = 1 + xφ₂, eˣ = 1 + xφ₁.
            let (ar, ai) = (
                1.0 + xr[l] * pr[l] - xi[l] * pi[l],
                xr[l] * pi[l] + xi[l] * pr[l],
            );
            let (er, ei) = (1.0 + xr[l] * ar - xi[l] * ai, xr[l] * ai + xi[l] * ar);
            let (p1r, p1i, p2r, p2i) = (ar * t, ai * t, pr[l] * t2, pi[l] * t2);
            let (fr, fi) = (br[i] * u + gr[i], bi[i] * u + gi[i]);
            let (sr, si) = (p2r * br[i] - p2i * bi[i], p2r * bi[i] + p2i * br[i]);
            out.re[i] = er * qr[i] - ei * qi[i] + p1r * fr - p1i * fi + sr * slope;
            out.im[i] = er * qi[i] + ei * qr[i] + p1r * fi + p1i * fr + si * slope;
        }
    }
    if beyond {
        for j in 0..fm.m {
            if (lr[j] * lr[j] + li[j] * li[j]) * t2 > SOA_SERIES_MAX {
                let (e, p1, p2) = propagator(fm, j, t);
                let bj = fm.bv.at(j);
                out.set(
                    j,
                    e * q.at(j) + p1 * (bj * u + beta.at(j)) + p2 * bj * slope,
                );
            }
        }
    }
}

/// Mode j's propagator over a time t: (e^{λt}, t φ₁(λt), t² φ₂(λt)).
#[inline]
fn propagator(fm: &Form, j: usize, t: f64) -> (c64, c64, c64) {
    let (e, f1, f2) = phi012(fm.lamv.at(j) * t, fm.inv_lam[j] * (1.0 / t));
    (e, f1 * t, f2 * (t * t))
}

impl PiecewisePlant {
    /// At rest, every spring slipping. `eom` must have a slide-and-bang joint.
    pub fn new(eom: Eom) -> Result<PiecewisePlant, SimError> {
        PiecewisePlant::with_substeps(eom, DEFAULT_SUBSTEPS)
    }

    /// As [`PiecewisePlant::new`] with `substeps` checks per sample interval.
    ///
    /// # Panics
    /// If `substeps` is 0, or `eom` has no slide-and-bang joint.
    pub fn with_substeps(eom: Eom, substeps: usize) -> Result<PiecewisePlant, SimError> {
        let gap = eom
            .gap
            .expect("the piecewise-exact plant needs a slide-and-bang joint");
        assert!(substeps >= 1, "at least one sub-step per sample");
        let ns = eom.springs.len();
        if ns > 16 {
            return Err(SimError::BadModel(format!(
                "the exact integrator handles up to 16 pin-joint springs with a slide-and-bang joint ({ns} given); use dp54"
            )));
        }
        let (n, fs) = (eom.n, eom.fs);
        let all = (1 << ns) - 1;
        let mut p = PiecewisePlant {
            gap,
            eps: EVENT_EPS * gap,
            substeps,
            hsub: 1.0 / (fs * substeps as f64),
            forms: vec![None; 1 << ns],
            set: all,
            regions: vec![0; ns],
            q: Cv::default(),
            beta: Cv::default(),
            p1beta: Cv::default(),
            d0: vec![0.0; ns],
            v0: vec![0.0; ns],
            qt: Cv::default(),
            qs: Cv::default(),
            d1: vec![0.0; ns],
            v1: vec![0.0; ns],
            zp: vec![0.0; (2 * n).div_ceil(LANES) * LANES],
            base: Base::new(fs),
            stats: StepStats::default(),
            eom,
        };
        if ns <= EAGER_SPRINGS {
            for set in 0..=all {
                p.enter(set)?;
            }
        } else {
            p.enter(all)?;
        }
        let m = p.form().m;
        p.q = Cv::zeros(m);
        p.qt = Cv::zeros(m);
        p.qs = Cv::zeros(m);
        p.set_bias();
        Ok(p)
    }

    /// Sub-steps per sample interval.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    fn form(&self) -> &Form {
        self.forms[self.set].as_ref().expect("current form built")
    }

    /// Build the modal form of slip set `set` if it is not built yet.
    fn enter(&mut self, set: usize) -> Result<(), SimError> {
        if self.forms[set].is_some() {
            return Ok(());
        }
        let eom = &self.eom;
        let n = eom.n;
        let f = 1.0 - SLIP_STIFFNESS_FRACTION;
        let mut k = eom.k_ff.clone();
        for (si, s) in eom.springs.iter().enumerate() {
            if set >> si & 1 == 1 {
                let ends = [(s.a, 1.0), (s.b, -1.0)];
                for (i, ei) in ends {
                    for (j, ej) in ends {
                        if let (Some(i), Some(j)) = (i, j) {
                            k[i][j] -= f * s.k * ei * ej;
                        }
                    }
                }
            }
        }
        let mf = ModalForm::from_matrices(&eom.m, &k, &eom.c_ff, &eom.g_real, (&[], eom.beta))
            .map_err(|e| {
                let slipping: Vec<String> = (0..eom.springs.len())
                    .filter(|si| set >> si & 1 == 1)
                    .map(|si| si.to_string())
                    .collect();
                match e {
                    SimError::Decomposition(m) => SimError::Decomposition(format!(
                        "{m} (pin-joint springs slipping: [{}])",
                        slipping.join(", ")
                    )),
                    other => other,
                }
            })?;
        let (r, s) = (&mf.r, mf.s);
        let lam: Vec<c64> = mf.keep.iter().map(|&(j, _)| mf.lam[j]).collect();
        let m = lam.len();
        let inv_lam: Vec<c64> = lam.iter().map(|l| c64::new(1.0, 0.0) / l).collect();
        let b: Vec<c64> = mf.keep.iter().map(|&(j, _)| mf.input(j)).collect();
        let (mut e, mut p1, mut p1b, mut p2b) =
            (Cv::zeros(m), Cv::zeros(m), Cv::zeros(m), Cv::zeros(m));
        // z̃ = [s r y; r ẏ]: physical row i from scaled row i.
        let scale = |i: usize| if i < n { s * r[i] } else { r[i - n] };
        let to_phys: Vec<Cv> = (0..2 * n)
            .map(|i| Cv::of(mf.keep.iter().map(|&(j, w)| mf.v[(i, j)] * (w / scale(i)))))
            .collect();
        let from_phys = mf
            .keep
            .iter()
            .map(|&(j, _)| (0..2 * n).map(|i| mf.vinv[(j, i)] * scale(i)).collect())
            .collect();
        let row = |i: Option<usize>, j: usize| i.map_or(c64::new(0.0, 0.0), |i| to_phys[i].at(j));
        let defl: Vec<Cv> = eom
            .springs
            .iter()
            .map(|sp| Cv::of((0..m).map(|j| row(sp.a, j) - row(sp.b, j))))
            .collect();
        let rate = defl
            .iter()
            .map(|c| Cv::of((0..m).map(|j| c.at(j) * lam[j])))
            .collect();
        // Bearing force 0.9 k g e_s (r = +1) as F̃ = [0; M^-½ F]: β_j = Σ_i V⁻¹_{j,n+i} F_i / r_i.
        let beta = eom
            .springs
            .iter()
            .enumerate()
            .map(|(si, sp)| {
                let force = f * sp.k * self.gap;
                mf.keep
                    .iter()
                    .map(|&(j, _)| {
                        let mut bj = c64::new(0.0, 0.0);
                        if set >> si & 1 == 0 {
                            for (i, sign) in [(sp.a, 1.0), (sp.b, -1.0)] {
                                if let Some(i) = i {
                                    bj += mf.vinv[(j, n + i)] * (sign * force / r[i]);
                                }
                            }
                        }
                        bj
                    })
                    .collect()
            })
            .collect();
        let rows = (2 * n).div_ceil(LANES) * LANES;
        let mut t_cols = vec![0.0; 2 * m * rows];
        for (i, t) in to_phys.iter().enumerate() {
            for j in 0..m {
                t_cols[2 * j * rows + i] = t.re[j];
                t_cols[(2 * j + 1) * rows + i] = -t.im[j];
            }
        }
        let mut fm = Form {
            m,
            lamv: Cv::of(lam.iter().copied()),
            bv: Cv::of(b.iter().copied()),
            t_cols,
            rows,
            inv_lam,
            e: Cv::default(),
            p1: Cv::default(),
            p1b: Cv::default(),
            p2b: Cv::default(),
            beta,
            defl,
            rate,
            from_phys,
        };
        for j in 0..m {
            let (ej, p1j, p2j) = propagator(&fm, j, self.hsub);
            e.set(j, ej);
            p1.set(j, p1j);
            p1b.set(j, p1j * fm.bv.at(j));
            p2b.set(j, p2j * fm.bv.at(j));
        }
        (fm.e, fm.p1, fm.p1b, fm.p2b) = (e, p1, p1b, p2b);
        self.forms[set] = Some(fm);
        Ok(())
    }

    /// β and h φ₁ β of the current regions.
    fn set_bias(&mut self) {
        let fm = self.forms[self.set].as_ref().expect("current form built");
        let m = fm.m;
        if self.beta.re.len() != fm.p1.re.len() {
            (self.beta, self.p1beta) = (Cv::zeros(m), Cv::zeros(m));
        }
        for j in 0..m {
            let mut b = c64::new(0.0, 0.0);
            for (si, &r) in self.regions.iter().enumerate() {
                if r != 0 {
                    b += fm.beta[si][j] * r as f64;
                }
            }
            self.beta.set(j, b);
            self.p1beta.set(j, fm.p1.at(j) * b);
        }
    }

    /// The physical state of `q` (current form) into `zp` (`rows` long; the padding stays 0):
    /// column by column, so that the sums are whole vectors.
    #[inline(always)]
    fn physical(&mut self) {
        let fm = self.forms[self.set].as_ref().expect("current form built");
        let rows = fm.rows;
        let z = &mut self.zp[..rows];
        z.fill(0.0);
        let m = fm.m;
        for (j, col) in fm.t_cols.chunks_exact(2 * rows).enumerate().take(m) {
            let (cr, ci) = col.split_at(rows);
            let (qr, qi) = (self.q.re[j], self.q.im[j]);
            for i in 0..rows {
                z[i] += cr[i] * qr + ci[i] * qi;
            }
        }
    }

    /// The state a time `t` after the current one (drive `u` now, slope `slope`), into `out`.
    #[inline(always)]
    fn propagate(&self, t: f64, u: f64, slope: f64, out: &mut Cv) {
        propagate_soa(self.form(), &self.q, &self.beta, t, u, slope, out);
    }

    /// ψ = σ δ + κ for spring `si` leaving its region on `side` (±1): the signed distance into
    /// the region plus ε, so ψ ≤ 0 once it is out by ε. Returns (σ, κ).
    #[inline(always)]
    fn exit_fn(&self, si: usize, side: f64) -> (f64, f64) {
        let r = self.regions[si];
        if r == 0 {
            // g − side·δ
            (-side, self.gap + self.eps)
        } else {
            // δ − g above, −g − δ below
            (r as f64, -self.gap + self.eps)
        }
    }

    /// Integrate across one sample interval, drive u0 → u1.
    #[inline(always)]
    fn interval(&mut self, u0: f64, u1: f64) -> Result<(), SimError> {
        let k = self.substeps;
        let hs = 1.0 / self.eom.fs;
        let slope = (u1 - u0) * self.eom.fs;
        let t0 = self.base.time();
        let ns = self.regions.len();
        let mut tau = 0.0;
        let mut j = 0;
        let mut events = 0u64;
        while j < k {
            let target = if j + 1 == k {
                hs
            } else {
                (j + 1) as f64 * self.hsub
            };
            let u = u0 + slope * tau;
            let dt = target - tau;
            let mut qt = std::mem::take(&mut self.qt);
            if tau == j as f64 * self.hsub {
                substep(self.form(), &self.q, &self.p1beta, u, slope, &mut qt);
            } else {
                self.propagate(dt, u, slope, &mut qt);
            }
            self.stats.accepted += 1;
            // The earliest exit in (tau, target], if any: (time from tau, spring, side).
            let mut first: Option<(f64, usize, f64)> = None;
            {
                let fm = self.forms[self.set].as_ref().expect("current form built");
                for si in 0..ns {
                    self.d1[si] = fm.defl[si].re_dot(&qt);
                    self.v1[si] = fm.rate[si].re_dot(&qt);
                }
            }
            let mut qs = std::mem::take(&mut self.qs);
            for si in 0..ns {
                let Some((side, hi, psi_hi)) = self.exit_in(si, dt, u, slope, &mut qs) else {
                    continue;
                };
                let t = self.locate(si, side, hi, psi_hi, dt, u, slope, &mut qs);
                if first.is_none_or(|(tf, _, _)| t < tf) {
                    first = Some((t, si, side));
                }
            }
            self.qs = qs;
            let Some((t, si, side)) = first else {
                self.qt = std::mem::replace(&mut self.q, qt);
                std::mem::swap(&mut self.d0, &mut self.d1);
                std::mem::swap(&mut self.v0, &mut self.v1);
                tau = target;
                j += 1;
                continue;
            };
            // Propagate to the event, switch the region there, change coordinates.
            self.propagate(t, u, slope, &mut qt);
            self.qt = std::mem::replace(&mut self.q, qt);
            tau += t;
            if tau >= target {
                tau = target;
                j += 1;
            }
            events += 1;
            self.stats.events += 1;
            self.physical();
            if events > MAX_EVENTS_PER_SAMPLE {
                return Err(SimError::TooManyEvents {
                    time: t0 + tau,
                    events,
                    state_norm: self.zp.iter().map(|v| v * v).sum::<f64>().sqrt(),
                });
            }
            self.regions[si] = if self.regions[si] == 0 { side as i8 } else { 0 };
            let set = self.set ^ (1 << si);
            self.enter(set)?;
            self.set = set;
            let fm = self.forms[set].as_ref().expect("form built");
            for (jm, w) in fm.from_phys.iter().enumerate() {
                let mut acc = c64::new(0.0, 0.0);
                for (w, z) in w.iter().zip(&self.zp) {
                    acc += w * *z;
                }
                self.q.set(jm, acc);
            }
            for si in 0..ns {
                self.d0[si] = fm.defl[si].re_dot(&self.q);
                self.v0[si] = fm.rate[si].re_dot(&self.q);
            }
            self.set_bias();
            if !self.zp.iter().all(|v| v.is_finite()) {
                return Err(SimError::NonFinite {
                    time: t0 + tau,
                    step: self.hsub,
                });
            }
        }
        self.physical();
        if !self.zp.iter().all(|v| v.is_finite()) {
            return Err(SimError::NonFinite {
                time: t0 + hs,
                step: self.hsub,
            });
        }
        Ok(())
    }

    /// Whether spring `si` leaves its region within the coming `dt` (its deflection and rate
    /// now in `d0`, `v0`, at `dt` in `d1`, `v1`): `Some((side, t, ψ(t)))` with a time t ≤ `dt`
    /// at which it is out by more than ε (ψ ≤ 0, see [`PiecewisePlant::exit_fn`]), on `side`
    /// (±1). Out at `dt`; or else out where the
    /// cubic Hermite interpolant of (δ, δ̇) over the coming `dt` reaches its extremes, checked
    /// on the exact solution there (`qt`: scratch).
    #[inline(always)]
    fn exit_in(
        &self,
        si: usize,
        dt: f64,
        u: f64,
        slope: f64,
        qt: &mut Cv,
    ) -> Option<(f64, f64, f64)> {
        let (d0, d1) = (self.d0[si], self.d1[si]);
        let out = |d: f64| {
            let side = if d >= 0.0 { 1.0 } else { -1.0 };
            let (sg, kp) = self.exit_fn(si, side);
            let psi = sg * d + kp;
            (psi <= 0.0).then_some((side, psi))
        };
        if let Some((side, psi)) = out(d1) {
            return Some((side, dt, psi));
        }
        // Hermite cubic in θ ∈ [0, 1]: H = d0 + m0 θ + a θ² + b θ³.
        let (m0, m1) = (self.v0[si] * dt, self.v1[si] * dt);
        let a = 3.0 * (d1 - d0) - 2.0 * m0 - m1;
        let b = 2.0 * (d0 - d1) + m0 + m1;
        // H' = m0 + 2aθ + 3bθ² = 0.
        let (qa, qb, qc) = (3.0 * b, 2.0 * a, m0);
        let mut roots = [f64::NAN; 2];
        if qa.abs() > 1e-14 * (qb.abs() + qc.abs()) {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let sq = disc.sqrt();
                // The stable pair of quadratic roots.
                let qq = -0.5 * (qb + qb.signum() * sq);
                roots = [qq / qa, if qq != 0.0 { qc / qq } else { f64::NAN }];
            }
        } else if qb != 0.0 {
            roots[0] = -qc / qb;
        }
        let mut best: Option<(f64, f64, f64)> = None;
        for th in roots {
            if !(th > 0.0 && th < 1.0) {
                continue;
            }
            let h = d0 + th * (m0 + th * (a + th * b));
            // Only where the cubic nears the edge: within ε + 1e-3 g of it.
            let side = if h >= 0.0 { 1.0 } else { -1.0 };
            let (sg, kp) = self.exit_fn(si, side);
            if sg * h + kp > 1e-3 * self.gap {
                continue;
            }
            let t = th * dt;
            self.propagate(t, u, slope, qt);
            let d = self.form().defl[si].re_dot(qt);
            if let Some((side, psi)) = out(d)
                && best.is_none_or(|(_, tb, _)| t < tb)
            {
                best = Some((side, t, psi));
            }
        }
        best
    }

    /// When spring `si` leaves its region on `side`, as time from the current state, in
    /// (0, `hi`] (ψ(hi) = `psi_hi` ≤ 0, see [`PiecewisePlant::exit_fn`]; `dt` the coming
    /// sub-step, whose end values are in `d1`, `v1`). Newton's method on the exact solution,
    /// kept inside the bracket [lo, hi] (bisection where a step leaves it), started at the root
    /// of the sub-step's cubic Hermite interpolant; it stops once a step is below 1e-8 of a
    /// sub-step, which quadratic convergence takes to well below 1e-13 of one. No earlier than
    /// [`EVENT_MIN_FRACTION`] of a sub-step. `qt`: scratch.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn locate(
        &self,
        si: usize,
        side: f64,
        hi: f64,
        psi_hi: f64,
        dt: f64,
        u: f64,
        slope: f64,
        qt: &mut Cv,
    ) -> f64 {
        let min_t = (EVENT_MIN_FRACTION * self.hsub).min(hi);
        let (sg, kp) = self.exit_fn(si, side);
        let psi0 = sg * self.d0[si] + kp;
        if psi0 <= 0.0 {
            return min_t;
        }
        let (mut lo, mut hi) = (0.0, hi);
        let mut t = self.hermite_root(si, sg, kp, dt, hi / dt) * dt;
        if !(t > lo && t < hi) {
            t = (hi * psi0 / (psi0 - psi_hi)).clamp(lo, hi);
        }
        let tiny = 1e-8 * self.hsub;
        for _ in 0..60 {
            let (p, dp) = self.exit_fn_at(si, sg, kp, t, u, slope, qt);
            if p <= 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            if hi - lo <= 1e-13 * self.hsub {
                break;
            }
            let next = t - p / dp;
            if !(next > lo && next < hi) {
                t = 0.5 * (lo + hi);
                continue;
            }
            if (next - t).abs() <= tiny {
                return next.clamp(min_t, hi.max(min_t));
            }
            t = next;
        }
        hi.max(min_t)
    }

    /// ψ = σδ + κ of spring `si` and its rate ψ' at `t` into the sub-step, on the exact solution
    /// (`qt`: scratch). A method, not a closure: a closure is compiled apart from the vector
    /// instruction set that its caller was dispatched to, and this runs in the event search's
    /// loop.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn exit_fn_at(
        &self,
        si: usize,
        sg: f64,
        kp: f64,
        t: f64,
        u: f64,
        slope: f64,
        qt: &mut Cv,
    ) -> (f64, f64) {
        self.propagate(t, u, slope, qt);
        let fm = self.form();
        (
            sg * fm.defl[si].re_dot(qt) + kp,
            sg * fm.rate[si].re_dot(qt),
        )
    }

    /// The root in (0, `th_hi`) of σH(θ) + κ for the cubic Hermite interpolant H of spring
    /// `si`'s deflection over the coming sub-step of `dt` (a fraction of it; NaN if the cubic
    /// has no sign change there): safeguarded Newton steps on the cubic.
    #[inline(always)]
    fn hermite_root(&self, si: usize, sg: f64, kp: f64, dt: f64, th_hi: f64) -> f64 {
        let (d0, d1) = (self.d0[si], self.d1[si]);
        let (m0, m1) = (self.v0[si] * dt, self.v1[si] * dt);
        let a = 3.0 * (d1 - d0) - 2.0 * m0 - m1;
        let b = 2.0 * (d0 - d1) + m0 + m1;
        let g = |th: f64| sg * (d0 + th * (m0 + th * (a + th * b))) + kp;
        let dg = |th: f64| sg * (m0 + th * (2.0 * a + th * 3.0 * b));
        let (mut lo, mut hi) = (0.0, th_hi);
        if !(g(lo) > 0.0 && g(hi) <= 0.0) {
            return f64::NAN;
        }
        let mut th = 0.5 * (lo + hi);
        for _ in 0..40 {
            let v = g(th);
            if v <= 0.0 {
                hi = th;
            } else {
                lo = th;
            }
            let next = th - v / dg(th);
            let next = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
            if (next - th).abs() <= 1e-12 {
                return next;
            }
            th = next;
        }
        th
    }
}

/// The sample loop of [`PiecewisePlant::advance`] as a [`pulp::WithSimd`] operation, so that
/// its loops compile for the CPU's vector instructions.
struct Advance<'a> {
    plant: &'a mut PiecewisePlant,
    drive: &'a [f64],
    out: &'a mut SimOutput,
}

impl pulp::WithSimd for Advance<'_> {
    type Output = Result<(), SimError>;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        let p = self.plant;
        for &u in self.drive {
            if p.base.started() {
                let u0 = p.base.u_prev;
                p.interval(u0, u)?;
            }
            p.base.push(u);
            let n = p.eom.n;
            p.eom
                .write_outputs(&p.zp[..2 * n], u, p.base.vd, p.base.xd, self.out);
        }
        Ok(())
    }
}

impl Plant for PiecewisePlant {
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
        self.stats
    }

    fn samples(&self) -> u64 {
        self.base.k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`phi012`] (short Horner series, recurrences with a given 1/x) against
    /// [`super::super::exact::phi12`] (full series, divisions) and `exp`, across every branch of
    /// [`PHI2_TERMS`] and the exponential one, for decaying oscillatory x: within 1e-13
    /// relative (measured 8.5e-16 … 1.2e-14 at the series' bounds: the recurrences lose about a
    /// digit to cancellation at |x| = ½).
    #[test]
    fn phi012_equals_the_reference_phi_functions() {
        let mut worst = 0.0f64;
        for r in [
            1e-9, 5e-4, 9e-4, 5e-3, 9e-3, 0.05, 0.09, 0.15, 0.19, 0.3, 0.49, 0.51, 1.0, 3.0,
        ] {
            for ang in [0.5f64, 1.0, 1.5, 1.56, 2.0, 3.0] {
                let x = c64::new(-r * math::cos(ang).abs() * 0.05, r * math::sin(ang));
                let (e, p1, p2) = phi012(x, c64::new(1.0, 0.0) / x);
                let (q1, q2) = super::super::exact::phi12(x);
                let rel = |a: c64, b: c64| math::norm(a - b) / math::norm(b);
                let w = rel(e, math::cexp(x)).max(rel(p1, q1)).max(rel(p2, q2));
                assert!(w <= 1e-13, "x = {x}: {w:e}");
                worst = worst.max(w);
            }
        }
        eprintln!("phi012 vs phi12: worst {worst:e}");
    }

    /// [`propagate_soa`] (all modes in vector lanes, one series length for all) against the
    /// per-mode [`propagator`] from a random state, bias and drive, for times from 1e-9 of a
    /// sub-step to 4 sub-steps (so every series length and the per-mode fallback are used), in
    /// every slip set of the default model: within 1e-13 of the state's norm (measured: see the
    /// message).
    #[test]
    fn vector_propagation_equals_the_per_mode_one() {
        use crate::model::Model;
        use crate::sim::{IntegratorKind, JointKind, SimOptions};
        let m = Model::los_alamos();
        let opts = SimOptions {
            integrator: IntegratorKind::Exact,
            joint: JointKind::SlideBang { gap_m: Some(1e-6) },
            ..SimOptions::default()
        };
        let p = PiecewisePlant::new(Eom::new(&m, &opts, Some(1e-6)).unwrap()).unwrap();
        let mut worst = 0.0f64;
        for fm in p.forms.iter().map(|f| f.as_ref().unwrap()) {
            let n = fm.m;
            let wave = |k: f64| {
                Cv::of(
                    (0..n)
                        .map(|j| c64::new(math::sin(j as f64 * k), math::cos(j as f64 * k * 1.3))),
                )
            };
            let (q, beta) = (wave(0.7), wave(1.9));
            let (u, slope) = (3.0, -2e4);
            let mut out = Cv::zeros(n);
            for frac in [1e-9, 1e-4, 0.01, 0.1, 0.3, 0.7, 1.0, 2.0, 4.0] {
                let t = frac * p.hsub;
                propagate_soa(fm, &q, &beta, t, u, slope, &mut out);
                let mut norm = 0.0f64;
                let mut diff = 0.0f64;
                for j in 0..n {
                    let (e, p1, p2) = propagator(fm, j, t);
                    let want = e * q.at(j)
                        + p1 * (fm.bv.at(j) * u + beta.at(j))
                        + p2 * fm.bv.at(j) * slope;
                    norm = norm.max(math::norm(want));
                    diff = diff.max(math::norm(out.at(j) - want));
                }
                assert!(
                    diff <= 1e-13 * norm,
                    "t = {frac} sub-steps: {diff:e} of {norm:e}"
                );
                worst = worst.max(diff / norm);
                assert!(out.re[n..].iter().chain(&out.im[n..]).all(|&v| v == 0.0));
            }
        }
        eprintln!("propagate_soa vs propagator: worst {worst:e} of the state norm");
    }
}
