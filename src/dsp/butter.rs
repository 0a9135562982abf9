//! Butterworth filter design as second-order sections (SOS), equal to
//! `scipy.signal.butter(order, Wn, btype, fs=fs, output='sos')`.
//!
//! Steps, re-derived from the equations:
//! 1. Analog low-pass prototype: poles `p_m = −exp(iπm/(2N))`, `m = −N+1, −N+3, …, N−1`, no
//!    zeros, gain 1 (the middle pole of an odd order is exactly −1).
//! 2. Pre-warping: a corner `f` (Hz) becomes the normalized `W = 2f/fs` and the analog
//!    frequency `ω_a = 4·tan(πW/2)` (bilinear transform at a notional rate of 2).
//! 3. Frequency transformation: low-pass `s → s/ω`, high-pass `s → ω/s`, band-pass
//!    `s → (s² + ω₀²)/(s·B)` with `ω₀ = √(ω₁ω₂)`, `B = ω₂ − ω₁`.
//! 4. Bilinear transform `z = (4 + s)/(4 − s)`; zeros at infinity go to `z = −1`.
//! 5. Pairing into sections (scipy's `zpk2sos`, `pairing='nearest'`): the pole closest to the
//!    unit circle goes into the *last* section with its nearest zero, and so on inwards; the
//!    overall gain is put into the first section.

use std::f64::consts::PI;

use super::error::DspError;
use crate::math;
use rustfft::num_complex::Complex64;

/// Second-order sections: each row `[b0, b1, b2, a0 = 1, a1, a2]`, applied in order.
pub type Sos = Vec<[f64; 6]>;

/// Which band a Butterworth filter passes, with corner (−3 dB) frequencies in Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandType {
    /// Pass below the corner.
    Lowpass(f64),
    /// Pass above the corner.
    Highpass(f64),
    /// Pass between the two corners (low, high); the order doubles in the sections.
    Bandpass(f64, f64),
}

type C = Complex64;

/// Design a digital Butterworth filter of `order` for sample rate `fs` (Hz).
///
/// A band-pass of order `N` has `2N` poles (`N` sections), as in scipy.
///
/// ```
/// use slipsim::dsp::{butter, BandType};
/// // The thesis drive filter: butter(4, [0.005, 0.5]) in Nyquist units, here at fs = 2.
/// let sos = butter(4, BandType::Bandpass(0.005, 0.5), 2.0).unwrap();
/// assert_eq!(sos.len(), 4);
/// ```
pub fn butter(order: usize, band: BandType, fs: f64) -> Result<Sos, DspError> {
    if order == 0 {
        return Err(DspError::BadOrder);
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(DspError::BadSampleRate { fs });
    }
    let nyquist_hz = fs / 2.0;
    let warp = |f: f64| -> Result<f64, DspError> {
        if !(f > 0.0 && f < nyquist_hz) {
            return Err(DspError::BadCorner {
                corner_hz: f,
                nyquist_hz,
            });
        }
        let wn = 2.0 * f / fs;
        Ok(2.0 * 2.0 * math::tan(PI * wn / 2.0))
    };
    let n = order;
    let proto: Vec<C> = (0..n)
        .map(|i| {
            let m = -(n as f64) + 1.0 + 2.0 * i as f64;
            -math::cexp(C::new(0.0, PI * m / (2.0 * n as f64)))
        })
        .collect();
    // Analog zeros, poles, gain after the band transformation.
    let (z, p, k): (Vec<C>, Vec<C>, f64) = match band {
        BandType::Lowpass(f) => {
            let wo = warp(f)?;
            let p = proto.iter().map(|&p| p * wo).collect();
            (Vec::new(), p, wo.powi(n as i32))
        }
        BandType::Highpass(f) => {
            let wo = warp(f)?;
            let p: Vec<C> = proto.iter().map(|&p| C::new(wo, 0.0) / p).collect();
            let prod_neg_p = proto.iter().fold(C::new(1.0, 0.0), |acc, &p| acc * -p);
            let k = (C::new(1.0, 0.0) / prod_neg_p).re;
            (vec![C::new(0.0, 0.0); n], p, k)
        }
        BandType::Bandpass(lo, hi) => {
            if lo >= hi || lo.is_nan() || hi.is_nan() {
                return Err(DspError::BadBand {
                    low_hz: lo,
                    high_hz: hi,
                });
            }
            let (w1, w2) = (warp(lo)?, warp(hi)?);
            let bw = w2 - w1;
            let wo = (w1 * w2).sqrt();
            let p_lp: Vec<C> = proto.iter().map(|&p| p * bw / 2.0).collect();
            let root = |p: C| math::csqrt(p * p - wo * wo);
            let mut p: Vec<C> = p_lp.iter().map(|&p| p + root(p)).collect();
            p.extend(p_lp.iter().map(|&p| p - root(p)));
            (vec![C::new(0.0, 0.0); n], p, bw.powi(n as i32))
        }
    };
    // Bilinear transform at fs = 2 (fs2 = 4).
    let fs2 = C::new(4.0, 0.0);
    let degree = p.len() - z.len();
    let mut zz: Vec<C> = z.iter().map(|&z| (fs2 + z) / (fs2 - z)).collect();
    zz.extend(std::iter::repeat_n(C::new(-1.0, 0.0), degree));
    let pz: Vec<C> = p.iter().map(|&p| (fs2 + p) / (fs2 - p)).collect();
    let num = z.iter().fold(C::new(1.0, 0.0), |acc, &z| acc * (fs2 - z));
    let den = p.iter().fold(C::new(1.0, 0.0), |acc, &p| acc * (fs2 - p));
    let kz = k * (num / den).re;
    Ok(zpk2sos(zz, pz, kz))
}

const CPLX_TOL: f64 = 100.0 * f64::EPSILON;

/// Split into one member (positive imaginary part) of each conjugate pair, sorted by real part
/// then |imag|, followed by the real values sorted; reals come back with imag exactly 0.
fn cplxreal(mut v: Vec<C>) -> Vec<C> {
    v.sort_by(|a, b| {
        a.re.total_cmp(&b.re)
            .then(a.im.abs().total_cmp(&b.im.abs()))
    });
    let is_real = |c: &C| c.im.abs() <= CPLX_TOL * math::norm(*c);
    let reals: Vec<C> = v
        .iter()
        .filter(|c| is_real(c))
        .map(|c| C::new(c.re, 0.0))
        .collect();
    let cplx: Vec<C> = v.into_iter().filter(|c| !is_real(c)).collect();
    let mut zp: Vec<C> = cplx.iter().copied().filter(|c| c.im > 0.0).collect();
    let mut zn: Vec<C> = cplx.iter().copied().filter(|c| c.im < 0.0).collect();
    assert_eq!(zp.len(), zn.len(), "complex value without conjugate");
    // Runs of (nearly) equal real part are ordered by |imag|.
    let mut start = 0;
    while start < zp.len() {
        let mut stop = start + 1;
        while stop < zp.len()
            && zp[stop].re - zp[stop - 1].re <= CPLX_TOL * math::norm(zp[stop - 1])
        {
            stop += 1;
        }
        zp[start..stop].sort_by(|a, b| a.im.abs().total_cmp(&b.im.abs()));
        zn[start..stop].sort_by(|a, b| a.im.abs().total_cmp(&b.im.abs()));
        start = stop;
    }
    let mut out: Vec<C> = zp
        .iter()
        .zip(&zn)
        .map(|(&a, &b)| (a + b.conj()) / 2.0)
        .collect();
    out.extend(reals);
    out
}

fn is_real(c: C) -> bool {
    c.im == 0.0
}

/// Index in `v` of the value nearest `to`, among all, the real or the complex ones.
#[derive(Clone, Copy, PartialEq)]
enum Which {
    Any,
    Real,
    Complex,
}

fn nearest(v: &[C], to: C, which: Which) -> usize {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| math::norm(v[a] - to).total_cmp(&math::norm(v[b] - to)));
    order
        .into_iter()
        .find(|&i| match which {
            Which::Any => true,
            Which::Real => is_real(v[i]),
            Which::Complex => !is_real(v[i]),
        })
        .expect("a zero of the requested kind remains")
}

/// Digital "worst" pole: closest to the unit circle (first on ties).
fn idx_worst(v: &[C], among: impl Iterator<Item = usize>) -> usize {
    let mut best: Option<(usize, f64)> = None;
    for i in among {
        let d = (1.0 - math::norm(v[i])).abs();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    best.expect("a pole remains").0
}

/// Polynomial coefficients (highest power first) of the monic polynomial with these roots,
/// right-aligned into three slots; real part kept (roots are real or conjugate pairs).
fn poly3(roots: &[C]) -> [f64; 3] {
    let c: Vec<C> = match roots {
        [] => vec![C::new(1.0, 0.0)],
        [a] => vec![C::new(1.0, 0.0), -a],
        [a, b] => vec![C::new(1.0, 0.0), -a - b, a * b],
        _ => unreachable!("at most two roots per section"),
    };
    let mut out = [0.0; 3];
    for (slot, v) in out[3 - c.len()..].iter_mut().zip(&c) {
        *slot = v.re;
    }
    out
}

fn section(z: &[C], p: &[C]) -> [f64; 6] {
    let b = poly3(z);
    let a = poly3(p);
    [b[0], b[1], b[2], a[0], a[1], a[2]]
}

/// Pair zeros and poles into sections like scipy's `zpk2sos(z, p, k, pairing='nearest')`.
fn zpk2sos(mut z: Vec<C>, mut p: Vec<C>, k: f64) -> Sos {
    if z.is_empty() && p.is_empty() {
        return vec![[k, 0.0, 0.0, 1.0, 0.0, 0.0]];
    }
    let zero = C::new(0.0, 0.0);
    while p.len() < z.len() {
        p.push(zero);
    }
    while z.len() < p.len() {
        z.push(zero);
    }
    let n_sections = p.len().div_ceil(2);
    if p.len() % 2 == 1 {
        p.push(zero);
        z.push(zero);
    }
    let mut z = cplxreal(z);
    let mut p = cplxreal(p);
    let mut sos = vec![[0.0; 6]; n_sections];
    for si in (0..n_sections).rev() {
        let p1 = p.remove(idx_worst(&p, 0..p.len()));
        let n_real_p = p.iter().filter(|&&c| is_real(c)).count();
        if is_real(p1) && n_real_p == 0 {
            // Last remaining real pole: pair with the nearest real zero, plus a pole-zero at 0.
            let z1 = z.remove(nearest(&z, p1, Which::Real));
            sos[si] = section(&[z1, zero], &[p1, zero]);
        } else if p.len() + 1 == z.len()
            && !is_real(p1)
            && n_real_p == 1
            && z.iter().filter(|&&c| is_real(c)).count() == 1
        {
            // One real pole and one real zero left: this complex pole takes a complex zero.
            let z1 = z.remove(nearest(&z, p1, Which::Complex));
            sos[si] = section(&[z1, z1.conj()], &[p1, p1.conj()]);
        } else {
            let p2 = if is_real(p1) {
                let i = idx_worst(&p, (0..p.len()).filter(|&i| is_real(p[i])));
                p.remove(i)
            } else {
                p1.conj()
            };
            if z.is_empty() {
                sos[si] = section(&[], &[p1, p2]);
            } else {
                let z1 = z.remove(nearest(&z, p1, Which::Any));
                if !is_real(z1) {
                    sos[si] = section(&[z1, z1.conj()], &[p1, p2]);
                } else if z.is_empty() {
                    sos[si] = section(&[z1], &[p1, p2]);
                } else {
                    let z2 = z.remove(nearest(&z, p1, Which::Real));
                    sos[si] = section(&[z1, z2], &[p1, p2]);
                }
            }
        }
    }
    debug_assert!(z.is_empty() && p.is_empty());
    for b in &mut sos[0][..3] {
        *b *= k;
    }
    sos
}

/// Complex frequency response of the cascade at `freqs_hz` for sample rate `fs`
/// (as `scipy.signal.sosfreqz(sos, worN=freqs_hz, fs=fs)`).
pub fn sos_response(sos: &[[f64; 6]], freqs_hz: &[f64], fs: f64) -> Vec<Complex64> {
    freqs_hz
        .iter()
        .map(|&f| {
            let zi = math::from_polar(1.0, -2.0 * PI * f / fs); // z^-1
            let zi2 = zi * zi;
            sos.iter().fold(C::new(1.0, 0.0), |acc, s| {
                let num = zi2 * s[2] + zi * s[1] + s[0];
                let den = zi2 * s[5] + zi * s[4] + s[3];
                acc * num / den
            })
        })
        .collect()
}
