//! Random time histories from a one-sided PSD (a drive signal from a drive spectrum).
//!
//! Each frame of `N` samples is a random-phase multisine on the lines `f_k = k·fs/N`:
//! `x_n = Σ_k A_k cos(2πkn/N + φ_k)` with `A_k = √(2·G_k·Δf)`, so its mean square is
//! `Σ_k G_k·Δf`, and phases `φ_k` uniform on [0, 2π) drawn from a `ChaCha20Rng` seeded with a
//! caller-chosen `u64` (the same seed gives bit-identical samples on every platform), one per
//! interior line in line order (or per line up to a declared last line, above which the PSD
//! must stay zero: [`PsdSynth::band_limited`]). The frame is made by an inverse real FFT. DC
//! and Nyquist lines are not synthesized (a random phase is not defined there); their PSD
//! values are ignored and the signal has zero mean.
//!
//! [`PsdSynth`] gives a **continuous, non-periodic** stream: frames are multiplied by a
//! √(periodic Hann) window and overlap-added at 50 % (hop `N/2`). Since `hann(n) + hann(n+N/2) = 1`,
//! two independent overlapping frames keep the variance constant. [`from_psd_periodic`] is the
//! thesis's scheme for comparison (one block repeated: exactly periodic, Appendix A).

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

use super::error::DspError;
use super::window::sqrt_hann;
use crate::math::fft::RealIfft;
use rustfft::num_complex::Complex64;

/// Seed of the phase generator when the caller has no preference.
pub const DEFAULT_SEED: u64 = 0x5EED_1994;

/// Check a one-sided PSD on an FFT grid and return the frame length `N = 2·(len − 1)`.
fn frame_len_for(psd: &[f64]) -> Result<usize, DspError> {
    if psd.len() < 3 {
        return Err(DspError::BadSegment {
            nperseg: 2 * psd.len().saturating_sub(1),
            reason: "a PSD needs at least 3 lines (DC, one line, Nyquist)",
        });
    }
    if let Some((index, &value)) = psd
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(DspError::BadPsd { index, value });
    }
    Ok(2 * (psd.len() - 1))
}

/// No power on the interior lines above `last_line` (Nyquist is ignored, as everywhere).
fn check_band(psd: &[f64], last_line: usize) -> Result<(), DspError> {
    let interior = &psd[..psd.len() - 1];
    match interior
        .iter()
        .enumerate()
        .skip(last_line + 1)
        .find(|(_, v)| **v != 0.0)
    {
        None => Ok(()),
        Some((index, &value)) => Err(DspError::OutsideBand {
            index,
            value,
            last_line,
        }),
    }
}

fn check_fs(fs: f64) -> Result<(), DspError> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(DspError::BadSampleRate { fs })
    }
}

/// Line amplitudes `A_k/2 = √(2·G_k·Δf)/2` as used by the unnormalized inverse FFT.
fn half_amplitudes(psd: &[f64], df: f64) -> Vec<f64> {
    let last = psd.len() - 1;
    psd.iter()
        .enumerate()
        .map(|(k, &g)| {
            if k == 0 || k == last {
                0.0
            } else {
                0.5 * (2.0 * g * df).sqrt()
            }
        })
        .collect()
}

/// One random-phase frame: inverse FFT of `half_amp·e^{iφ}`.
struct FrameMaker {
    ifft: RealIfft,
    spec: Vec<Complex64>,
    scratch: Vec<Complex64>,
    /// The frame's random bytes, its uniform draws and their sin and cos (interior lines,
    /// padded with zeros to a multiple of 8 for the SIMD lanes).
    raw: Vec<u8>,
    u: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}

impl FrameMaker {
    fn new(n: usize) -> Self {
        let ifft = RealIfft::new(n);
        FrameMaker {
            spec: ifft.make_input_vec(),
            scratch: ifft.make_scratch_vec(),
            ifft,
            raw: Vec::new(),
            u: Vec::new(),
            sin: Vec::new(),
            cos: Vec::new(),
        }
    }

    /// Fill `out` (length N) with a fresh frame whose phases are drawn for the interior lines
    /// `1..=drawn`; every other line is zero. One phase is drawn for every one of those lines,
    /// zero or not, so the random sequence does not depend on the PSD's shape.
    ///
    /// The draws are `rng.random::<f64>()` one per line in line order, taken in bulk: the bytes
    /// of as many `next_u64` words, then u = (word >> 11)·2⁻⁵³ exactly as rand does it (the same
    /// values; tested against the one-at-a-time draws).
    fn make(&mut self, half_amp: &[f64], drawn: usize, rng: &mut ChaCha20Rng, out: &mut [f64]) {
        let last = half_amp.len() - 1;
        debug_assert!(drawn < last && half_amp[drawn + 1..last].iter().all(|&a| a == 0.0));
        let m = drawn;
        let mp = m.div_ceil(8) * 8;
        self.raw.resize(8 * m, 0);
        self.u.resize(mp, 0.0);
        self.sin.resize(mp, 0.0);
        self.cos.resize(mp, 0.0);
        rng.fill_bytes(&mut self.raw);
        crate::simd::dispatch(Phases {
            raw: &self.raw,
            u: &mut self.u,
            sin: &mut self.sin,
            cos: &mut self.cos,
        });
        self.spec.fill(Complex64::new(0.0, 0.0));
        for (((s, &a), &sn), &cs) in self.spec[1..=m]
            .iter_mut()
            .zip(&half_amp[1..=m])
            .zip(&self.sin)
            .zip(&self.cos)
        {
            // φ = 2π·u; lines outside the PSD's support are exactly zero (their draw is made).
            if a != 0.0 {
                *s = Complex64::new(a * cs, a * sn);
            }
        }
        self.ifft.process(&mut self.spec, out, &mut self.scratch);
    }
}

/// The uniform draws u = (word >> 11)·2⁻⁵³ of the little-endian words in `raw`, then
/// [`SinCosTurns`] of them, inside one SIMD dispatch (so that the integer conversion is the
/// CPU's vector instruction where it has one; the value is exact either way, below 2⁵³).
struct Phases<'a> {
    raw: &'a [u8],
    u: &'a mut [f64],
    sin: &'a mut [f64],
    cos: &'a mut [f64],
}

impl pulp::WithSimd for Phases<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        for (u, w) in self.u.iter_mut().zip(self.raw.chunks_exact(8)) {
            let word = u64::from_le_bytes(w.try_into().expect("8 bytes"));
            *u = (word >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        }
        SinCosTurns {
            u: self.u,
            sin: self.sin,
            cos: self.cos,
        }
        .with_simd(simd);
    }
}

/// sin r = r·Σ (−r²)ⁿ/(2n+1)! to r¹⁷ (Horner from the top term).
const SIN_TAYLOR: [f64; 9] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];
/// cos r = Σ (−r²)ⁿ/(2n)! to r¹⁸.
const COS_TAYLOR: [f64; 10] = [
    1.0,
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];
/// 1.5·2⁵²: adding and subtracting it rounds |x| < 2⁵¹ to the nearest integer (ties to even).
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// (sin 2πu, cos 2πu) for u in [0, 1), within 1e-15 of the standard library's sin and cos of
/// the rounded 2π·u (whose rounding alone is up to 7e-16; tested). The argument is reduced
/// exactly in turns: t = 4u, the nearest quarter q = k + 2 with k = round(t − 2) in −2..=2
/// (by `ROUND_MAGIC`, no libm call), f = t − q exact; r = f·π/2 in [−π/4, π/4] goes through
/// Taylor polynomials to r¹⁷ and r¹⁸ (truncation below 1e-19); then
/// sin(r + qπ/2) = sin r·A + cos r·B, cos(r + qπ/2) = cos r·A − sin r·B with A = cos(qπ/2) =
/// |k| − 1 and B = sin(qπ/2) = −k·(2 − |k|), both in {−1, 0, 1}, so the rotation is exact and
/// needs no branch. The same bits on every platform. The scalar form is the slow twin (tests
/// only) of [`SinCosTurns`], which the synthesis uses.
#[cfg(test)]
fn sincos_turns(u: f64) -> (f64, f64) {
    let t = 4.0 * u;
    let k = ((t - 2.0) + ROUND_MAGIC) - ROUND_MAGIC;
    let r = (t - (k + 2.0)) * (0.5 * PI);
    let r2 = r * r;
    let sr = r * SIN_TAYLOR.iter().rev().fold(0.0, |acc, &c| acc * r2 + c);
    let cr = COS_TAYLOR.iter().rev().fold(0.0, |acc, &c| acc * r2 + c);
    let a = k.abs() - 1.0;
    let b = -k * (2.0 - k.abs());
    (sr * a + cr * b, cr * a - sr * b)
}

/// [`sincos_turns`] over slices, in SIMD lanes (the same operations in the same order, so the
/// same bits): `sin[i], cos[i]` of `u[i]`. All three slices have one length, a multiple of 8.
pub(crate) struct SinCosTurns<'a> {
    pub u: &'a [f64],
    pub sin: &'a mut [f64],
    pub cos: &'a mut [f64],
}

impl pulp::WithSimd for SinCosTurns<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let (us, _) = S::as_simd_f64s(self.u);
        let (ss, _) = S::as_mut_simd_f64s(self.sin);
        let (cs, _) = S::as_mut_simd_f64s(self.cos);
        let c = |x: f64| simd.splat_f64s(x);
        for ((&u, s), co) in us.iter().zip(ss.iter_mut()).zip(cs.iter_mut()) {
            let t = simd.mul_f64s(c(4.0), u);
            let k = simd.sub_f64s(
                simd.add_f64s(simd.sub_f64s(t, c(2.0)), c(ROUND_MAGIC)),
                c(ROUND_MAGIC),
            );
            let r = simd.mul_f64s(simd.sub_f64s(t, simd.add_f64s(k, c(2.0))), c(0.5 * PI));
            let r2 = simd.mul_f64s(r, r);
            let mut ps = c(0.0);
            for &k in SIN_TAYLOR.iter().rev() {
                ps = simd.add_f64s(simd.mul_f64s(ps, r2), c(k));
            }
            let sr = simd.mul_f64s(r, ps);
            let mut cr = c(0.0);
            for &k in COS_TAYLOR.iter().rev() {
                cr = simd.add_f64s(simd.mul_f64s(cr, r2), c(k));
            }
            let ka = simd.abs_f64s(k);
            let a = simd.sub_f64s(ka, c(1.0));
            let b = simd.mul_f64s(simd.neg_f64s(k), simd.sub_f64s(c(2.0), ka));
            *s = simd.add_f64s(simd.mul_f64s(sr, a), simd.mul_f64s(cr, b));
            *co = simd.sub_f64s(simd.mul_f64s(cr, a), simd.mul_f64s(sr, b));
        }
    }
}

/// A continuous random stream with a given one-sided PSD, delivered in blocks of any size.
///
/// ```
/// use slipsim::dsp::{PsdSynth, DEFAULT_SEED};
/// // 0.001 g²/Hz flat on 513 lines at fs = 8192 Hz (frame of 1024 samples, 8 Hz lines).
/// let mut psd = vec![0.001; 513];
/// let mut s = PsdSynth::new(8192.0, &psd, DEFAULT_SEED).unwrap();
/// let block = s.next_samples(4096);
/// assert_eq!(block.len(), 4096);
/// psd[100] = 0.002; // a controller updates the drive spectrum between frames
/// s.set_psd(&psd).unwrap();
/// ```
pub struct PsdSynth {
    fs: f64,
    seed: u64,
    n: usize,
    half_amp: Vec<f64>,
    /// Lines `1..=drawn` get a phase (every interior line unless band-limited).
    drawn: usize,
    rng: ChaCha20Rng,
    window: Vec<f64>,
    maker: FrameMaker,
    frame: Vec<f64>,
    tail: Vec<f64>,
    ready: Vec<f64>,
    pos: usize,
}

impl std::fmt::Debug for PsdSynth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PsdSynth")
            .field("fs", &self.fs)
            .field("seed", &self.seed)
            .field("frame_len", &self.n)
            .finish_non_exhaustive()
    }
}

impl PsdSynth {
    /// A stream at sample rate `fs` (Hz) whose one-sided PSD (unit²/Hz) is `psd[k]` on the lines
    /// `k·fs/N`, `k = 0..=N/2`, with frame length `N = 2·(psd.len() − 1)`. Use
    /// [`psd_on_fft_grid`] to bring a PSD on another grid to this one.
    ///
    /// The stream is primed with one frame, so its variance is constant from the first sample.
    pub fn new(fs: f64, psd: &[f64], seed: u64) -> Result<Self, DspError> {
        let last_line = psd.len().saturating_sub(2);
        Self::band_limited(fs, psd, seed, last_line)
    }

    /// As [`PsdSynth::new`], for a PSD that is zero above line `last_line` now and after every
    /// [`PsdSynth::set_psd`]: phases are drawn for the lines `1..=last_line` only, which saves
    /// the draws (and their sines and cosines) of the lines that can never carry power. The
    /// stream then depends on `last_line` as well as on the seed; `last_line = N/2 − 1` (every
    /// interior line) is [`PsdSynth::new`].
    ///
    /// Errors: those of [`PsdSynth::new`]; `last_line` not in `1..N/2`; power above `last_line`.
    pub fn band_limited(
        fs: f64,
        psd: &[f64],
        seed: u64,
        last_line: usize,
    ) -> Result<Self, DspError> {
        check_fs(fs)?;
        let n = frame_len_for(psd)?;
        if last_line == 0 || last_line >= n / 2 {
            return Err(DspError::BadSegment {
                nperseg: n,
                reason: "the last synthesized line must be an interior line (1 ..= N/2 − 1)",
            });
        }
        check_band(psd, last_line)?;
        let mut s = PsdSynth {
            fs,
            seed,
            n,
            half_amp: half_amplitudes(psd, fs / n as f64),
            drawn: last_line,
            rng: ChaCha20Rng::seed_from_u64(seed),
            window: sqrt_hann(n),
            maker: FrameMaker::new(n),
            frame: vec![0.0; n],
            tail: vec![0.0; n / 2],
            ready: vec![0.0; n / 2],
            pos: n / 2,
        };
        s.next_frame();
        Ok(s)
    }

    /// The seed the phases were drawn from.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Frame length `N` (the hop is `N/2`).
    pub fn frame_len(&self) -> usize {
        self.n
    }
    /// Sample rate, Hz.
    pub fn fs(&self) -> f64 {
        self.fs
    }
    /// Target rms, `√(Σ G_k·Δf)` over the synthesized lines (DC and Nyquist excluded).
    pub fn target_rms(&self) -> f64 {
        // Σ (A_k/2)²·2 = Σ G_k Δf
        (2.0 * self.half_amp.iter().map(|a| a * a).sum::<f64>()).sqrt()
    }

    /// Replace the PSD (same number of lines). Frames made from now on use it; samples already
    /// made (at most one hop plus the overlap) keep the old one, so the stream stays continuous.
    pub fn set_psd(&mut self, psd: &[f64]) -> Result<(), DspError> {
        let n = frame_len_for(psd)?;
        if n != self.n {
            return Err(DspError::LengthMismatch {
                a: psd.len(),
                b: self.half_amp.len(),
            });
        }
        check_band(psd, self.drawn)?;
        self.half_amp = half_amplitudes(psd, self.fs / n as f64);
        Ok(())
    }

    /// Make the next frame and overlap-add it: `ready = tail + w·frame[..N/2]`,
    /// `tail = w·frame[N/2..]`.
    fn next_frame(&mut self) {
        let h = self.n / 2;
        self.maker
            .make(&self.half_amp, self.drawn, &mut self.rng, &mut self.frame);
        let (w0, w1) = self.window.split_at(h);
        let (f0, f1) = self.frame.split_at(h);
        for (((r, t), (&wa, &fa)), (&wb, &fb)) in self
            .ready
            .iter_mut()
            .zip(self.tail.iter_mut())
            .zip(w0.iter().zip(f0))
            .zip(w1.iter().zip(f1))
        {
            *r = *t + wa * fa;
            *t = wb * fb;
        }
        self.pos = 0;
    }

    /// Fill `out` with the next samples of the stream.
    pub fn fill(&mut self, out: &mut [f64]) {
        let mut done = 0;
        while done < out.len() {
            if self.pos == self.ready.len() {
                self.next_frame();
            }
            let take = (self.ready.len() - self.pos).min(out.len() - done);
            out[done..done + take].copy_from_slice(&self.ready[self.pos..self.pos + take]);
            self.pos += take;
            done += take;
        }
    }

    /// The next `n` samples of the stream.
    pub fn next_samples(&mut self, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        self.fill(&mut out);
        out
    }
}

/// Thesis-style drive (Appendix A): one random-phase block of `N = 2·(psd.len() − 1)` samples,
/// repeated to `n_samples`. Exactly periodic with period `N`, so averaging cannot reduce the
/// scatter of its spectrum; kept for comparison with [`PsdSynth`].
pub fn from_psd_periodic(
    fs: f64,
    psd: &[f64],
    seed: u64,
    n_samples: usize,
) -> Result<Vec<f64>, DspError> {
    check_fs(fs)?;
    let n = frame_len_for(psd)?;
    let half_amp = half_amplitudes(psd, fs / n as f64);
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut block = vec![0.0; n];
    FrameMaker::new(n).make(&half_amp, n / 2 - 1, &mut rng, &mut block);
    Ok(block.iter().copied().cycle().take(n_samples).collect())
}

/// A PSD given at `freq_hz` (increasing) interpolated linearly onto the FFT lines `k·fs/n`,
/// `k = 0..=n/2`, and zero outside `[freq_hz[0], freq_hz[last]]`.
///
/// # Panics
/// If `freq_hz` and `psd` differ in length.
pub fn psd_on_fft_grid(freq_hz: &[f64], psd: &[f64], fs: f64, n: usize) -> Vec<f64> {
    assert_eq!(freq_hz.len(), psd.len(), "one PSD value per frequency");
    let df = fs / n as f64;
    (0..=n / 2)
        .map(|k| {
            let f = k as f64 * df;
            match freq_hz.iter().position(|&x| x >= f) {
                None => 0.0,
                Some(0) if f == freq_hz[0] => psd[0],
                Some(0) => 0.0,
                Some(i) => {
                    let t = (f - freq_hz[i - 1]) / (freq_hz[i] - freq_hz[i - 1]);
                    psd[i - 1] + t * (psd[i] - psd[i - 1])
                }
            }
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // std's sin/cos: the slow twin the SIMD polynomial is checked against
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The polynomial sin/cos against the standard library (its slow twin). Tolerance 1e-15:
    /// the reference rounds 2π·u first (up to 2π·2⁻⁵³ ≈ 7e-16 of argument error near u = 1),
    /// the polynomial's own error is a few 1e-17. Also |e^{iφ}| = 1 within 4e-16.
    #[test]
    fn sincos_turns_matches_std() {
        let mut rng = ChaCha20Rng::seed_from_u64(11);
        let special = [
            0.0,
            0.125,
            0.25,
            0.375,
            0.5,
            0.625,
            0.75,
            0.875,
            1.0 - f64::EPSILON,
        ];
        let randoms = (0..200_000).map(|_| rng.random::<f64>());
        let (mut worst, mut norm, mut norm_std) = (0.0f64, 0.0f64, 0.0f64);
        for u in special.into_iter().chain(randoms) {
            let (s, c) = sincos_turns(u);
            let (rs, rc) = (2.0 * PI * u).sin_cos();
            worst = worst.max((s - rs).abs()).max((c - rc).abs());
            norm = norm.max((s * s + c * c - 1.0).abs());
            norm_std = norm_std.max((rs * rs + rc * rc - 1.0).abs());
        }
        assert!(worst < 1e-15, "worst {worst:e}");
        // |e^{iφ}| − 1 no worse than the standard library's (both include the rounding of
        // s² + c² itself, up to ~3.3e-16).
        assert!(norm <= norm_std.max(4.5e-16), "{norm:e} vs {norm_std:e}");
        eprintln!("sincos_turns: worst {worst:.2e}, norm {norm:.2e} (std {norm_std:.2e})");
        assert_eq!(sincos_turns(0.25), (1.0, 0.0));
        assert_eq!(sincos_turns(0.5).1, -1.0);
    }

    /// The SIMD sin/cos equals the scalar one to the bit (quarter ties and edges included).
    #[test]
    fn simd_sincos_equals_scalar() {
        let mut rng = ChaCha20Rng::seed_from_u64(12);
        let mut u: Vec<f64> = [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1e-300]
            .into_iter()
            .chain((0..4087).map(|_| rng.random::<f64>()))
            .chain([1.0 - f64::EPSILON / 2.0, 1.0 - f64::EPSILON])
            .collect();
        u.resize(u.len().div_ceil(8) * 8, 0.3);
        let (mut sn, mut cs) = (vec![0.0; u.len()], vec![0.0; u.len()]);
        crate::simd::dispatch(SinCosTurns {
            u: &u,
            sin: &mut sn,
            cos: &mut cs,
        });
        for (i, &x) in u.iter().enumerate() {
            let (s, c) = sincos_turns(x);
            assert_eq!(
                (sn[i].to_bits(), cs[i].to_bits()),
                (s.to_bits(), c.to_bits()),
                "u = {x:e}"
            );
        }
    }

    /// A frame's bulk draws are rand's `random::<f64>()` draws, one per drawn line in order,
    /// and the generator ends in the same state (frame after frame, odd line counts too, every
    /// interior line or a band up to a last line).
    #[test]
    fn bulk_draws_equal_one_at_a_time_draws() {
        for (lines, drawn) in [(513, 511), (1025, 1023), (6, 4), (1025, 400), (513, 7)] {
            let n = 2 * (lines - 1);
            let mut fm = FrameMaker::new(n);
            let mut amp = vec![1.0; lines];
            amp[drawn + 1..lines - 1].fill(0.0);
            let mut out = vec![0.0; n];
            let mut bulk = ChaCha20Rng::seed_from_u64(3);
            let mut one = ChaCha20Rng::seed_from_u64(3);
            for _ in 0..3 {
                fm.make(&amp, drawn, &mut bulk, &mut out);
                let want: Vec<f64> = (0..drawn).map(|_| one.random::<f64>()).collect();
                assert_eq!(&fm.u[..drawn], &want[..], "{lines} lines, {drawn} drawn");
            }
            assert_eq!(bulk.random::<u64>(), one.random::<u64>());
        }
    }

    /// A band-limited stream: its frames are the inverse FFT of the band's lines only (checked
    /// against a direct sum of cosines with the same draws, within 1e-12 of the frame's peak;
    /// the FFT's rounding is ~1e-15 relative), its mean square is the target's (a frame of a
    /// multisine has exactly Σ A²/2 = Σ G·Δf: within 1e-12), and power above the last line is
    /// refused, at construction and on update.
    #[test]
    fn band_limited_stream() {
        let (fs, lines, last) = (1024.0, 129, 40);
        let n = 2 * (lines - 1);
        let mut psd = vec![0.0; lines];
        psd[3..=last].fill(0.01);
        let seed = 21;
        let mut s = PsdSynth::band_limited(fs, &psd, seed, last).unwrap();
        // The primed frame, rebuilt from the first `last` draws.
        let mut rng = ChaCha20Rng::seed_from_u64(seed);
        let u: Vec<f64> = (0..last).map(|_| rng.random::<f64>()).collect();
        let df = fs / n as f64;
        let direct: Vec<f64> = (0..n)
            .map(|t| {
                (1..=last)
                    .map(|k| {
                        let a = (2.0 * psd[k] * df).sqrt();
                        let ph = 2.0 * PI * (k * t) as f64 / n as f64 + 2.0 * PI * u[k - 1];
                        a * ph.cos()
                    })
                    .sum::<f64>()
            })
            .collect();
        let peak = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = s
            .frame
            .iter()
            .zip(&direct)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(err < 1e-12 * peak, "frame error {err:e} of peak {peak:e}");
        let ms = s.frame.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let want = s.target_rms().powi(2);
        assert!((ms / want - 1.0).abs() < 1e-12, "{ms} vs {want}");
        // The stream goes on; more power above the last line is refused.
        assert_eq!(s.next_samples(1000).len(), 1000);
        let mut above = psd.clone();
        above[last + 1] = 0.01;
        assert!(matches!(
            s.set_psd(&above),
            Err(DspError::OutsideBand { index, .. }) if index == last + 1
        ));
        assert!(matches!(
            PsdSynth::band_limited(fs, &above, seed, last),
            Err(DspError::OutsideBand { index, .. }) if index == last + 1
        ));
        assert!(PsdSynth::band_limited(fs, &psd, seed, lines - 1).is_err());
        assert!(PsdSynth::band_limited(fs, &psd, seed, 0).is_err());
        // Nyquist's value is ignored (not power above the band), by both constructors.
        let mut nyq = psd.clone();
        nyq[lines - 1] = 0.5;
        for last_line in [last, lines - 2] {
            let with = PsdSynth::band_limited(fs, &nyq, seed, last_line).unwrap();
            let without = PsdSynth::band_limited(fs, &psd, seed, last_line).unwrap();
            assert_eq!(with.frame, without.frame, "last line {last_line}");
        }
        let with = PsdSynth::new(fs, &nyq, seed).unwrap().next_samples(700);
        let without = PsdSynth::new(fs, &psd, seed).unwrap().next_samples(700);
        assert_eq!(with, without);
    }
}
