//! The drive: driven-node kinematics under first-order hold, and band-limited white
//! noise generators (seeded): [`white_noise`] for tests and benches, [`white_lines`] for
//! `slipsim simulate --white` (defined independently of the sample rate).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rustfft::num_complex::Complex;

use super::plant::SimError;
use crate::math::{self, fft};

/// Seed of [`white_noise`] when none is given.
pub const DEFAULT_SEED: u64 = 0x5119_7AB1E;

/// Driven-node state: the acceleration stream and its exact integrals under first-order hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Base {
    /// Driven-node velocity, m/s, at the last sample.
    pub vd: f64,
    /// Driven-node displacement, m, at the last sample.
    pub xd: f64,
    /// Last drive sample, m/s².
    pub u_prev: f64,
    /// Samples consumed so far.
    pub k: u64,
    /// Sample rate, Hz.
    pub fs: f64,
    /// Sample interval 1/fs, s.
    pub h: f64,
}

impl Base {
    /// At rest, no samples yet.
    pub fn new(fs: f64) -> Base {
        Base {
            vd: 0.0,
            xd: 0.0,
            u_prev: 0.0,
            k: 0,
            fs,
            h: 1.0 / fs,
        }
    }

    /// True once the first sample is in.
    #[inline]
    pub fn started(&self) -> bool {
        self.k > 0
    }

    /// Reject non-finite samples (before anything is consumed).
    pub fn check(&self, drive: &[f64]) -> Result<(), SimError> {
        match drive.iter().position(|u| !u.is_finite()) {
            None => Ok(()),
            Some(i) => {
                let index = self.k + i as u64;
                Err(SimError::NonFiniteDrive {
                    index,
                    time: index as f64 / self.fs,
                    value: drive[i],
                })
            }
        }
    }

    /// Consume sample `u`: integrate the linear acceleration from the previous sample exactly.
    #[inline]
    pub fn push(&mut self, u: f64) {
        if self.started() {
            let h = self.h;
            let a0 = self.u_prev;
            self.xd += h * self.vd + h * h * (a0 / 3.0 + u / 6.0);
            self.vd += 0.5 * h * (a0 + u);
        }
        self.u_prev = u;
        self.k += 1;
    }

    /// Time of the last sample, s.
    pub fn time(&self) -> f64 {
        if self.k == 0 {
            0.0
        } else {
            (self.k - 1) as f64 / self.fs
        }
    }
}

/// Band-limited white noise: `n` samples at `fs`, flat spectrum between `f_lo` and `f_hi` Hz
/// (inclusive bins), random phases from ChaCha20 seeded with `seed`, built by one inverse FFT
/// over the whole record (so the record is periodic with period n/fs), scaled to rms `rms`.
///
/// # Panics
/// If `n` is 0 or no FFT bin falls in the band (callers validate the band first).
pub fn white_noise(n: usize, fs: f64, f_lo: f64, f_hi: f64, rms: f64, seed: u64) -> Vec<f64> {
    assert!(n > 0, "white_noise: empty record");
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let df = fs / n as f64;
    let mut spec = vec![Complex::new(0.0, 0.0); n];
    let mut any = false;
    for (b, s) in spec.iter_mut().enumerate().take(n / 2 + 1).skip(1) {
        let f = b as f64 * df;
        let ph: f64 = rng.random::<f64>() * std::f64::consts::TAU;
        if (f_lo..=f_hi).contains(&f) && !(n.is_multiple_of(2) && b == n / 2) {
            *s = math::from_polar(1.0, ph);
            any = true;
        }
    }
    assert!(any, "white_noise: no FFT bin in {f_lo}–{f_hi} Hz");
    for b in 1..n.div_ceil(2) {
        spec[n - b] = spec[b].conj();
    }
    fft::plan_inverse(n).process(&mut spec);
    let x: Vec<f64> = spec.iter().map(|c| c.re).collect();
    let r = (x.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    x.iter().map(|v| v * rms / r).collect()
}

/// Band-limited white noise defined independently of the sample rate, as `simulate --white`
/// uses it (issue 22 item 10): the record of `n` samples at `fs` has period T = n / fs, its
/// lines sit at b / T for every b ≥ 1 in `f_lo..=f_hi` below fs / 2, each of equal amplitude
/// with a phase that is the b-th draw of ChaCha20 seeded with `seed` (so lines and phases depend
/// on the band, the period and the seed only), and the lines are scaled so that the signal's
/// rms is `rms`. The signal is evaluated exactly at `r` × `fs` (`n · r` samples, one inverse
/// real FFT), each line's amplitude multiplied by `gain(f)` (e.g. the inverse of the
/// first-order hold's droop, [`super::foh_gain`]); the rms stays that of the unshaped lines.
/// With `r = 1` and `gain = 1` the samples are the drive at `fs`; at another `fs` with the same
/// T, the samples are the same continuous signal's.
///
/// Errors: `None` when no line falls in the band (or `n`, `r` is 0).
#[allow(clippy::too_many_arguments)] // the drive's definition: record, band, level, seed, then how to evaluate it
pub fn white_lines(
    n: usize,
    fs: f64,
    f_lo: f64,
    f_hi: f64,
    rms: f64,
    seed: u64,
    r: usize,
    gain: impl Fn(f64) -> f64,
) -> Option<Vec<f64>> {
    if n == 0 || r == 0 {
        return None;
    }
    let period = n as f64 / fs;
    let m = n * r;
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut spec = vec![Complex::new(0.0, 0.0); m / 2 + 1];
    let mut lines = 0usize;
    // Lines strictly below the record's own Nyquist frequency (the line at n/2 has no phase).
    for b in 1..n.div_ceil(2) {
        let f = b as f64 / period;
        if f > f_hi {
            break;
        }
        let ph: f64 = rng.random::<f64>() * std::f64::consts::TAU;
        if f >= f_lo {
            spec[b] = math::from_polar(gain(f), ph);
            lines += 1;
        }
    }
    if lines == 0 {
        return None;
    }
    let mut x = vec![0.0; m];
    let ifft = fft::RealIfft::new(m);
    ifft.process(&mut spec, &mut x, &mut ifft.make_scratch_vec());
    // x_j = Σ 2·g·cos(2π b j / m + φ): the unshaped lines' rms is √(2 · lines).
    let scale = rms / (2.0 * lines as f64).sqrt();
    x.iter_mut().for_each(|v| *v *= scale);
    Some(x)
}
