//! Filtering with second-order sections: [`sosfilt`] (causal, with state carried between
//! calls through [`SosFilter`]) and [`sosfiltfilt`] (zero phase, forward then backward, with
//! scipy's default odd-extension padding and steady-state initial conditions).
//!
//! Each section is the transposed direct form II
//! `y = b0·x + z0;  z0 ← b1·x − a1·y + z1;  z1 ← b2·x − a2·y`, with `a0 = 1`, evaluated with
//! fused multiply-adds as `y = fma(b0, x, z0)`, `z0 ← fma(−a1, y, fma(b1, x, z1))`,
//! `z1 ← fma(−a2, y, b2·x)` (each correctly rounded, so the same bits on every CPU).

use super::error::DspError;

/// A cascade of second-order sections with its state, for streaming use: feed blocks one
/// after another and the output is the same as filtering the concatenation.
#[derive(Debug, Clone, PartialEq)]
pub struct SosFilter {
    sos: Vec<[f64; 6]>,
    state: Vec<[f64; 2]>,
}

impl SosFilter {
    /// A filter at rest (zero state).
    ///
    /// # Panics
    /// If a section's `a0` is not 1 (designs from [`super::butter`] always have `a0 = 1`).
    pub fn new(sos: &[[f64; 6]]) -> Self {
        let state = vec![[0.0; 2]; sos.len()];
        Self::with_state(sos, state)
    }

    /// A filter with initial state `zi` (one `[z0, z1]` per section, as scipy's `zi`).
    ///
    /// # Panics
    /// If `zi.len() != sos.len()` or a section's `a0` is not 1.
    pub fn with_state(sos: &[[f64; 6]], zi: Vec<[f64; 2]>) -> Self {
        assert_eq!(zi.len(), sos.len(), "one state pair per section");
        assert!(
            sos.iter().all(|s| s[3] == 1.0),
            "second-order sections must have a0 = 1"
        );
        SosFilter {
            sos: sos.to_vec(),
            state: zi,
        }
    }

    /// The current state (scipy's `zf`).
    pub fn state(&self) -> &[[f64; 2]] {
        &self.state
    }

    /// Filter `x` in place, continuing from the current state.
    ///
    /// Sample-major (every section for one sample, then the next), in groups of four sections
    /// held in registers: each section does exactly the arithmetic of the section-by-section
    /// form, so the output is the same to the bit, but the CPU overlaps the sections'
    /// recursions instead of waiting on one at a time.
    pub fn process_in_place(&mut self, x: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.sos.len() == GROUP
            && let Some(v3) = pulp::x86::V3::try_new()
        {
            pulp::Simd::vectorize(
                v3,
                Wavefront {
                    v3,
                    sos: &self.sos,
                    state: &mut self.state,
                    x,
                },
            );
            return;
        }
        crate::simd::dispatch(FilterRun {
            sos: &self.sos,
            state: &mut self.state,
            x,
        });
    }

    /// Filter `x` into a new vector, continuing from the current state.
    pub fn process(&mut self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        self.process_in_place(&mut y);
        y
    }
}

/// One cascade of second-order sections applied to many channels at once, each with its own
/// state: the channels are interleaved so that every section's update runs across channels in
/// SIMD lanes (AVX2 or AVX-512 where the CPU has it). Channel c's output equals
/// `SosFilter::new(sos).process(x_c)` fed the same blocks, to the bit (the same fused
/// operations per channel).
///
/// The series are interleaved in blocks of [`BANK_BLOCK`] samples (a block stays in the L1
/// cache), and each vector of channels runs through up to four sections with their state in
/// registers, sample-major, as [`SosFilter::process_in_place`] does for one channel.
///
/// A bank of one channel is a [`SosFilter`] (no lanes to fill, so no interleaving and no
/// padding channels).
#[derive(Debug, Clone, PartialEq)]
pub struct SosBank {
    sos: Vec<[f64; 6]>,
    /// The filter itself when there is one channel.
    single: Option<SosFilter>,
    channels: usize,
    /// Channels padded to a multiple of [`BANK_LANES`] (the padding channels filter zeros).
    cp: usize,
    /// State per section: z0 of every (padded) channel, then z1 of every channel.
    state: Vec<Vec<f64>>,
    scratch: Vec<f64>,
}

/// Samples per interleaved block of [`SosBank`].
const BANK_BLOCK: usize = 128;
/// The widest SIMD vector pulp dispatches to, in f64 lanes (AVX-512); every narrower width
/// divides it.
const BANK_LANES: usize = 8;

impl SosBank {
    /// `channels` filters at rest.
    ///
    /// # Panics
    /// If a section's `a0` is not 1.
    pub fn new(sos: &[[f64; 6]], channels: usize) -> Self {
        assert!(
            sos.iter().all(|s| s[3] == 1.0),
            "second-order sections must have a0 = 1"
        );
        if channels == 1 {
            return SosBank {
                sos: sos.to_vec(),
                single: Some(SosFilter::new(sos)),
                channels,
                cp: 0,
                state: Vec::new(),
                scratch: Vec::new(),
            };
        }
        let cp = channels.div_ceil(BANK_LANES).max(1) * BANK_LANES;
        SosBank {
            sos: sos.to_vec(),
            single: None,
            channels,
            cp,
            state: vec![vec![0.0; 2 * cp]; sos.len()],
            scratch: vec![0.0; BANK_BLOCK * cp],
        }
    }

    /// Filter each of `xs` (one per channel, all the same length) in place.
    ///
    /// # Panics
    /// If the number or the lengths of the series do not match.
    pub fn process_in_place(&mut self, xs: &mut [&mut [f64]]) {
        let (c, cp) = (self.channels, self.cp);
        assert_eq!(xs.len(), c, "one series per channel");
        let len = xs.first().map_or(0, |x| x.len());
        assert!(xs.iter().all(|x| x.len() == len), "series of equal length");
        if let Some(f) = &mut self.single {
            f.process_in_place(xs[0]);
            return;
        }
        let mut buf = std::mem::take(&mut self.scratch);
        let mut k0 = 0;
        while k0 < len {
            let k1 = (k0 + BANK_BLOCK).min(len);
            let blk = &mut buf[..(k1 - k0) * cp];
            for (ch, x) in xs.iter().enumerate() {
                for (frame, v) in blk.chunks_exact_mut(cp).zip(&x[k0..k1]) {
                    frame[ch] = *v;
                }
            }
            crate::simd::dispatch(BankRun {
                sos: &self.sos,
                state: &mut self.state,
                buf: blk,
                cp,
            });
            for (ch, x) in xs.iter_mut().enumerate() {
                for (frame, v) in blk.chunks_exact(cp).zip(&mut x[k0..k1]) {
                    *v = frame[ch];
                }
            }
            k0 = k1;
        }
        self.scratch = buf;
    }
}

/// The sample-major loops of [`SosBank::process_in_place`] over one interleaved block.
struct BankRun<'a> {
    sos: &'a [[f64; 6]],
    state: &'a mut [Vec<f64>],
    buf: &'a mut [f64],
    cp: usize,
}

impl pulp::WithSimd for BankRun<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let lanes = std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>();
        let cp = self.cp;
        for g in (0..cp).step_by(lanes) {
            for (sos, state) in self.sos.chunks(GROUP).zip(self.state.chunks_mut(GROUP)) {
                match sos.len() {
                    1 => bank_group::<S, 1>(simd, sos, state, self.buf, cp, g),
                    2 => bank_group::<S, 2>(simd, sos, state, self.buf, cp, g),
                    3 => bank_group::<S, 3>(simd, sos, state, self.buf, cp, g),
                    _ => bank_group::<S, GROUP>(simd, sos, state, self.buf, cp, g),
                }
            }
        }
    }
}

/// `K` sections over the vector of channels starting at `g` in every frame of `buf` (frames of
/// `cp` channels), with the state in registers: the arithmetic of [`filter_group`], lane-wise.
#[inline(always)]
fn bank_group<S: pulp::Simd, const K: usize>(
    simd: S,
    sos: &[[f64; 6]],
    state: &mut [Vec<f64>],
    buf: &mut [f64],
    cp: usize,
    g: usize,
) {
    let lanes = std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>();
    // Coefficients with −a1 and −a2 in their places (the fused form of `filter_group`).
    let c: [[S::f64s; 6]; K] = std::array::from_fn(|j| {
        let [b0, b1, b2, a0, a1, a2] = sos[j];
        [b0, b1, b2, a0, -a1, -a2].map(|v| simd.splat_f64s(v))
    });
    let load = |x: &[f64]| S::as_simd_f64s(&x[..lanes]).0[0];
    let mut z: [[S::f64s; 2]; K] = std::array::from_fn(|j| {
        let (z0, z1) = state[j].split_at(cp);
        [load(&z0[g..]), load(&z1[g..])]
    });
    for frame in buf.chunks_exact_mut(cp) {
        let v = &mut S::as_mut_simd_f64s(&mut frame[g..g + lanes]).0[0];
        let mut xin = *v;
        for j in 0..K {
            let [b0, b1, b2, _, na1, na2] = c[j];
            let y = simd.mul_add_f64s(b0, xin, z[j][0]);
            z[j][0] = simd.mul_add_f64s(na1, y, simd.mul_add_f64s(b1, xin, z[j][1]));
            z[j][1] = simd.mul_add_f64s(na2, y, simd.mul_f64s(b2, xin));
            xin = y;
        }
        *v = xin;
    }
    for (j, zj) in z.iter().enumerate() {
        let (z0, z1) = state[j].split_at_mut(cp);
        S::as_mut_simd_f64s(&mut z0[g..g + lanes]).0[0] = zj[0];
        S::as_mut_simd_f64s(&mut z1[g..g + lanes]).0[0] = zj[1];
    }
}

/// [`SosFilter::process_in_place`] inside pulp's dispatch, so that `f64::mul_add` is the CPU's
/// fused multiply-add instruction (elsewhere, the same correctly rounded result from libm).
struct FilterRun<'a> {
    sos: &'a [[f64; 6]],
    state: &'a mut [[f64; 2]],
    x: &'a mut [f64],
}

impl pulp::WithSimd for FilterRun<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let x = self.x;
        for (sos, state) in self.sos.chunks(GROUP).zip(self.state.chunks_mut(GROUP)) {
            match sos.len() {
                1 => filter_group::<1>(sos, state, x),
                2 => filter_group::<2>(sos, state, x),
                3 => filter_group::<3>(sos, state, x),
                _ => filter_group::<GROUP>(sos, state, x),
            }
        }
    }
}

/// Sections filtered together by [`SosFilter::process_in_place`].
const GROUP: usize = 4;

/// Four sections as a wavefront in the four lanes of one AVX2 vector: at step t, lane j runs
/// section j on sample t − j, whose input is lane j − 1's output of the step before (a lane
/// shift) and, for lane 0, the new sample. Every section does exactly the fused operations of
/// [`filter_group`] on the same values, so the output is the same to the bit (tested); but one
/// step is one vector update whose loop-carried chain is two multiply-adds, instead of four
/// sections' worth of scalar work per sample. The three steps at each end, where some lanes
/// have no sample, keep those lanes' state unchanged.
#[cfg(target_arch = "x86_64")]
struct Wavefront<'a> {
    v3: pulp::x86::V3,
    sos: &'a [[f64; 6]],
    state: &'a mut [[f64; 2]],
    x: &'a mut [f64],
}

#[cfg(target_arch = "x86_64")]
impl pulp::WithSimd for Wavefront<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        use core::arch::x86_64::__m256d;
        use pulp::bytemuck::cast;
        use pulp::f64x4;
        let v = self.v3;
        let lane = |f: &dyn Fn(usize) -> f64| f64x4(f(0), f(1), f(2), f(3));
        let b0 = lane(&|j| self.sos[j][0]);
        let b1 = lane(&|j| self.sos[j][1]);
        let b2 = lane(&|j| self.sos[j][2]);
        let na1 = lane(&|j| -self.sos[j][4]);
        let na2 = lane(&|j| -self.sos[j][5]);
        let mut z0 = lane(&|j| self.state[j][0]);
        let mut z1 = lane(&|j| self.state[j][1]);
        let x = self.x;
        let n = x.len();
        // Lane j's section number, for the masks of the end steps.
        let js = f64x4(0.0, 1.0, 2.0, 3.0);
        let mut y = v.splat_f64x4(0.0);
        // Step t: the input is [x[t], y₀, y₁, y₂] of the previous step.
        let input = |y: f64x4, xt: f64| -> f64x4 {
            let up: __m256d = v.avx2._mm256_permute4x64_pd::<0b10_01_00_00>(cast(y));
            cast(v.avx._mm256_blend_pd::<0b0001>(up, cast(v.splat_f64x4(xt))))
        };
        for t in 0..n + 3 {
            let xt = if t < n { x[t] } else { 0.0 };
            let xin = input(y, xt);
            let yn = v.mul_add_f64x4(b0, xin, z0);
            let z0n = v.mul_add_f64x4(na1, yn, v.mul_add_f64x4(b1, xin, z1));
            let z1n = v.mul_add_f64x4(na2, yn, v.mul_f64x4(b2, xin));
            if t >= 3 && t < n {
                (y, z0, z1) = (yn, z0n, z1n);
            } else {
                // Lanes with a sample: 0 ≤ t − j < n.
                let d = v.sub_f64x4(v.splat_f64x4(t as f64), js);
                let on = v.and_m64x4(
                    v.cmp_ge_f64x4(d, v.splat_f64x4(0.0)),
                    v.cmp_lt_f64x4(d, v.splat_f64x4(n as f64)),
                );
                y = v.select_f64x4(on, yn, y);
                z0 = v.select_f64x4(on, z0n, z0);
                z1 = v.select_f64x4(on, z1n, z1);
            }
            if t >= 3 {
                // Lane 3 holds the cascade's output for sample t − 3.
                x[t - 3] = y.3;
            }
        }
        let zs0: [f64; 4] = cast(z0);
        let zs1: [f64; 4] = cast(z1);
        for (j, st) in self.state.iter_mut().enumerate() {
            *st = [zs0[j], zs1[j]];
        }
    }
}

/// `K` sections (coefficients and state in registers) over `x`, sample-major.
#[inline(always)]
fn filter_group<const K: usize>(sos: &[[f64; 6]], state: &mut [[f64; 2]], x: &mut [f64]) {
    let c: [[f64; 6]; K] = std::array::from_fn(|j| sos[j]);
    let mut z: [[f64; 2]; K] = std::array::from_fn(|j| state[j]);
    for v in x.iter_mut() {
        let mut xin = *v;
        for j in 0..K {
            let [b0, b1, b2, _, a1, a2] = c[j];
            // Fused: the recursion z0 → y → z0 is two multiply-adds long.
            let y = b0.mul_add(xin, z[j][0]);
            z[j][0] = (-a1).mul_add(y, b1.mul_add(xin, z[j][1]));
            z[j][1] = (-a2).mul_add(y, b2 * xin);
            xin = y;
        }
        *v = xin;
    }
    state.copy_from_slice(&z);
}

/// Causal filtering from rest: `scipy.signal.sosfilt(sos, x)`.
pub fn sosfilt(sos: &[[f64; 6]], x: &[f64]) -> Vec<f64> {
    SosFilter::new(sos).process(x)
}

/// Initial state for a unit step's steady state: `scipy.signal.sosfilt_zi(sos)`. Section `s`
/// gets the steady state of its own step response (`lfilter_zi`) times the DC gain of the
/// sections before it.
pub fn sosfilt_zi(sos: &[[f64; 6]]) -> Vec<[f64; 2]> {
    let mut scale = 1.0;
    sos.iter()
        .map(|s| {
            let [b0, b1, b2, a0, a1, a2] = *s;
            let (b0, b1, b2, a1, a2) = (b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0);
            // Solve (I − Aᵀ) z = b[1:] − a[1:]·b0 for the 2-state companion form.
            let z0 = (b1 + b2 - (a1 + a2) * b0) / (1.0 + a1 + a2);
            let z1 = b2 - a2 * b0 - a2 * z0;
            let zi = [scale * z0, scale * z1];
            scale *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
            zi
        })
        .collect()
}

/// Padding length scipy's `sosfiltfilt` uses by default:
/// `3·(2·n_sections + 1 − min(#{b2 = 0}, #{a2 = 0}))`.
pub fn sosfiltfilt_padlen(sos: &[[f64; 6]]) -> usize {
    let nb = sos.iter().filter(|s| s[2] == 0.0).count();
    let na = sos.iter().filter(|s| s[5] == 0.0).count();
    3 * (2 * sos.len() + 1 - nb.min(na))
}

/// Zero-phase filtering (forward, then backward): `scipy.signal.sosfiltfilt(sos, x)` with its
/// defaults `padtype='odd'`, `padlen` = [`sosfiltfilt_padlen`]. The magnitude response is the
/// square of the filter's, the phase zero.
///
/// Errors: `x` not longer than the padding.
pub fn sosfiltfilt(sos: &[[f64; 6]], x: &[f64]) -> Result<Vec<f64>, DspError> {
    let edge = sosfiltfilt_padlen(sos);
    let n = x.len();
    if n <= edge {
        return Err(DspError::TooShortForPadding {
            len: n,
            padlen: edge,
        });
    }
    // Odd extension: 2·x[0] − x[edge..1], x, 2·x[n−1] − x[n−2..n−2−edge].
    let mut ext = Vec::with_capacity(n + 2 * edge);
    ext.extend((0..edge).map(|i| 2.0 * x[0] - x[edge - i]));
    ext.extend_from_slice(x);
    ext.extend((0..edge).map(|j| 2.0 * x[n - 1] - x[n - 2 - j]));
    let zi = sosfilt_zi(sos);
    let scaled = |v: f64| zi.iter().map(|z| [z[0] * v, z[1] * v]).collect::<Vec<_>>();
    SosFilter::with_state(sos, scaled(ext[0])).process_in_place(&mut ext);
    ext.reverse();
    SosFilter::with_state(sos, scaled(ext[0])).process_in_place(&mut ext);
    ext.reverse();
    Ok(ext[edge..edge + n].to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dsp::{BandType, butter};
    use crate::math;

    /// The four-section wavefront equals the sample-major scalar sections ([`FilterRun`], its
    /// slow twin) to the bit, with the state carried across blocks of every length around the
    /// wavefront's three-step ends (0 to 5 samples) and long ones; for a low-pass and a
    /// band-pass design and a nonzero initial state.
    #[test]
    fn wavefront_equals_scalar_sections() {
        let designs = [
            butter(8, BandType::Lowpass(2400.0), 10240.0).unwrap(),
            butter(4, BandType::Bandpass(10.0, 2000.0), 10240.0).unwrap(),
        ];
        for sos in designs {
            assert_eq!(sos.len(), GROUP);
            let x: Vec<f64> = (0..4000)
                .map(|k| math::sin((k * 13) as f64 * 0.21) + 0.3 * math::cos((k * 5) as f64 * 0.07))
                .collect();
            let zi: Vec<[f64; 2]> = (0..GROUP).map(|j| [0.1 * j as f64, -0.05]).collect();
            let mut fast = SosFilter::with_state(&sos, zi.clone());
            let mut slow_state = zi;
            let (mut got, mut want) = (x.clone(), x.clone());
            let mut a = 0;
            for len in [0, 1, 2, 3, 4, 5, 1000, 3, 2982] {
                let b = a + len;
                fast.process_in_place(&mut got[a..b]);
                crate::simd::dispatch(FilterRun {
                    sos: &sos,
                    state: &mut slow_state,
                    x: &mut want[a..b],
                });
                assert_eq!(fast.state(), &slow_state[..], "state after {b} samples");
                a = b;
            }
            assert_eq!(a, x.len());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want));
            assert_ne!(got, x, "the filter did something");
        }
    }
}
