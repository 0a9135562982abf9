//! Welch's method: averaged, windowed, one-sided periodograms (PSD) and cross periodograms
//! (CSD), equal to `scipy.signal.welch` / `scipy.signal.csd` with `scaling='density'`,
//! `average='mean'`, `return_onesided=True`, `nfft = nperseg`.
//!
//! Plan once, run many: a [`Welch`] holds the window, the scale, the real-FFT plan and all
//! scratch buffers, and reuses them for every segment and every call.

use super::error::DspError;
use super::window::{Window, density_scale};
use crate::math::fft::RealFft;
use rustfft::num_complex::Complex64;

/// Removal of a trend from each segment before windowing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Detrend {
    /// Leave the segment as it is (scipy `detrend=False`).
    None,
    /// Subtract the segment mean (scipy's default, `detrend='constant'`).
    #[default]
    Constant,
}

/// Parameters of a Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchParams {
    /// Samples per segment (and FFT length). Default 256 (scipy's default). Resolution is
    /// `fs / nperseg` Hz.
    pub nperseg: usize,
    /// Samples shared by consecutive segments. Default `None`: `nperseg / 2` (50 %).
    pub noverlap: Option<usize>,
    /// Window applied to each segment. Default periodic Hann.
    pub window: Window,
    /// Detrending of each segment. Default [`Detrend::Constant`] (mean removed).
    pub detrend: Detrend,
}

impl Default for WelchParams {
    fn default() -> Self {
        WelchParams {
            nperseg: 256,
            noverlap: None,
            window: Window::Hann,
            detrend: Detrend::Constant,
        }
    }
}

/// Auto and cross spectral densities of an input `x` and an output `y`, on the same lines.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossSpectra {
    /// `S_xx`, one-sided, (unit of x)²/Hz.
    pub sxx: Vec<f64>,
    /// `S_yy`, one-sided, (unit of y)²/Hz.
    pub syy: Vec<f64>,
    /// `S_xy = conj(X)·Y` scaled, one-sided, (unit of x)(unit of y)/Hz.
    pub sxy: Vec<Complex64>,
    /// Number of segments averaged.
    pub n_segments: usize,
}

/// A planned Welch estimator for one sample rate and parameter set.
pub struct Welch {
    fs: f64,
    nperseg: usize,
    noverlap: usize,
    detrend: Detrend,
    window: Vec<f64>,
    scale: f64,
    fft: RealFft,
    seg_x: Vec<f64>,
    seg_y: Vec<f64>,
    spec_x: Vec<Complex64>,
    spec_y: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl std::fmt::Debug for Welch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Welch")
            .field("fs", &self.fs)
            .field("nperseg", &self.nperseg)
            .field("noverlap", &self.noverlap)
            .field("detrend", &self.detrend)
            .finish_non_exhaustive()
    }
}

impl Welch {
    /// Plan an estimator for sample rate `fs` (Hz).
    ///
    /// Errors: `fs` not finite and positive, `nperseg < 2`, `noverlap >= nperseg`.
    pub fn new(fs: f64, params: &WelchParams) -> Result<Self, DspError> {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(DspError::BadSampleRate { fs });
        }
        let nperseg = params.nperseg;
        if nperseg < 2 {
            return Err(DspError::BadSegment {
                nperseg,
                reason: "need at least 2 samples per segment",
            });
        }
        let noverlap = params.noverlap.unwrap_or(nperseg / 2);
        if noverlap >= nperseg {
            return Err(DspError::BadOverlap { noverlap, nperseg });
        }
        let window = params.window.coefficients(nperseg);
        let scale = density_scale(&window, fs);
        let fft = RealFft::new(nperseg);
        let scratch = fft.make_scratch_vec();
        Ok(Welch {
            fs,
            nperseg,
            noverlap,
            detrend: params.detrend,
            seg_x: fft.make_input_vec(),
            seg_y: fft.make_input_vec(),
            spec_x: fft.make_output_vec(),
            spec_y: fft.make_output_vec(),
            window,
            scale,
            fft,
            scratch,
        })
    }

    /// Sample rate, Hz.
    pub fn fs(&self) -> f64 {
        self.fs
    }
    /// Samples per segment.
    pub fn nperseg(&self) -> usize {
        self.nperseg
    }
    /// Samples shared by consecutive segments.
    pub fn noverlap(&self) -> usize {
        self.noverlap
    }
    /// Number of one-sided lines, `nperseg/2 + 1`.
    pub fn n_lines(&self) -> usize {
        self.nperseg / 2 + 1
    }
    /// Line spacing `fs / nperseg`, Hz.
    pub fn df(&self) -> f64 {
        self.fs / self.nperseg as f64
    }
    /// The line frequencies `k·fs/nperseg`, Hz (as `numpy.fft.rfftfreq(nperseg, 1/fs)`).
    pub fn frequencies(&self) -> Vec<f64> {
        let val = 1.0 / (self.nperseg as f64 * (1.0 / self.fs));
        (0..self.n_lines()).map(|k| k as f64 * val).collect()
    }
    /// Number of whole segments in `len` samples: `(len − noverlap) / (nperseg − noverlap)`,
    /// zero if `len < nperseg`.
    pub fn n_segments(&self, len: usize) -> usize {
        if len < self.nperseg {
            0
        } else {
            (len - self.noverlap) / (self.nperseg - self.noverlap)
        }
    }

    fn check_len(&self, len: usize) -> Result<usize, DspError> {
        match self.n_segments(len) {
            0 => Err(DspError::TooShort {
                len,
                nperseg: self.nperseg,
            }),
            n => Ok(n),
        }
    }

    /// One-sided PSD of `x` (unit²/Hz) on [`Welch::frequencies`].
    pub fn psd(&mut self, x: &[f64]) -> Result<Vec<f64>, DspError> {
        let mut out = vec![0.0; self.n_lines()];
        self.psd_into(x, &mut out)?;
        Ok(out)
    }

    /// [`Welch::psd`] into a caller-owned buffer of [`Welch::n_lines`] values; returns the
    /// number of segments averaged.
    ///
    /// # Panics
    /// If `out.len() != self.n_lines()`.
    pub fn psd_into(&mut self, x: &[f64], out: &mut [f64]) -> Result<usize, DspError> {
        assert_eq!(out.len(), self.n_lines(), "output buffer length");
        let nseg = self.check_len(x.len())?;
        let step = self.nperseg - self.noverlap;
        out.fill(0.0);
        for s in 0..nseg {
            let seg = &x[s * step..s * step + self.nperseg];
            prepare(seg, &self.window, self.detrend, &mut self.seg_x);
            self.fft
                .process(&self.seg_x, &mut self.spec_x, &mut self.scratch);
            for (o, c) in out.iter_mut().zip(&self.spec_x) {
                *o += c.re * c.re + c.im * c.im;
            }
        }
        let scale = self.scale / nseg as f64;
        let nyq = self.nyquist_line();
        for (k, o) in out.iter_mut().enumerate() {
            *o *= if k == 0 || Some(k) == nyq {
                scale
            } else {
                2.0 * scale
            };
        }
        Ok(nseg)
    }

    /// One-sided cross spectral density `S_xy = conj(X)·Y` (scipy `csd(x, y)`).
    pub fn csd(&mut self, x: &[f64], y: &[f64]) -> Result<Vec<Complex64>, DspError> {
        Ok(self.cross_spectra(x, y)?.sxy)
    }

    /// `S_xx`, `S_yy` and `S_xy` in one pass over the segments.
    pub fn cross_spectra(&mut self, x: &[f64], y: &[f64]) -> Result<CrossSpectra, DspError> {
        Ok(self.cross_spectra_many(x, &[y])?.pop().expect("one output"))
    }

    /// [`Welch::cross_spectra`] of one input `x` against each of `ys`, in one pass over the
    /// segments: each segment of `x` is transformed once for all outputs. Element `i` equals
    /// `cross_spectra(x, ys[i])` to the bit (the same sums in the same order).
    pub fn cross_spectra_many(
        &mut self,
        x: &[f64],
        ys: &[&[f64]],
    ) -> Result<Vec<CrossSpectra>, DspError> {
        if let Some(y) = ys.iter().find(|y| y.len() != x.len()) {
            return Err(DspError::LengthMismatch {
                a: x.len(),
                b: y.len(),
            });
        }
        let nseg = self.check_len(x.len())?;
        let step = self.nperseg - self.noverlap;
        let n = self.n_lines();
        let mut sxx = vec![0.0; n];
        let mut out: Vec<CrossSpectra> = ys
            .iter()
            .map(|_| CrossSpectra {
                sxx: Vec::new(),
                syy: vec![0.0; n],
                sxy: vec![Complex64::new(0.0, 0.0); n],
                n_segments: nseg,
            })
            .collect();
        for s in 0..nseg {
            let r = s * step..s * step + self.nperseg;
            prepare(&x[r.clone()], &self.window, self.detrend, &mut self.seg_x);
            self.fft
                .process(&self.seg_x, &mut self.spec_x, &mut self.scratch);
            for (a, v) in sxx.iter_mut().zip(&self.spec_x) {
                *a += v.norm_sqr();
            }
            for (o, y) in out.iter_mut().zip(ys) {
                prepare(&y[r.clone()], &self.window, self.detrend, &mut self.seg_y);
                self.fft
                    .process(&self.seg_y, &mut self.spec_y, &mut self.scratch);
                for (((syy, sxy), a), b) in o
                    .syy
                    .iter_mut()
                    .zip(o.sxy.iter_mut())
                    .zip(&self.spec_x)
                    .zip(&self.spec_y)
                {
                    *syy += b.norm_sqr();
                    *sxy += a.conj() * b;
                }
            }
        }
        let scale = self.scale / nseg as f64;
        let nyq = self.nyquist_line();
        let factor = |k: usize| {
            if k == 0 || Some(k) == nyq {
                scale
            } else {
                2.0 * scale
            }
        };
        for (k, v) in sxx.iter_mut().enumerate() {
            *v *= factor(k);
        }
        for o in &mut out {
            for k in 0..n {
                o.syy[k] *= factor(k);
                o.sxy[k] *= factor(k);
            }
            o.sxx = sxx.clone();
        }
        Ok(out)
    }

    /// The Nyquist line (not doubled) exists only for even `nperseg`.
    fn nyquist_line(&self) -> Option<usize> {
        self.nperseg.is_multiple_of(2).then_some(self.nperseg / 2)
    }
}

/// Detrend and window one segment into the FFT input buffer.
fn prepare(seg: &[f64], window: &[f64], detrend: Detrend, out: &mut [f64]) {
    let mean = match detrend {
        Detrend::None => 0.0,
        Detrend::Constant => super::reduce::lane_sum(seg) / seg.len() as f64,
    };
    for ((o, &v), &w) in out.iter_mut().zip(seg).zip(window) {
        *o = (v - mean) * w;
    }
}

/// One-shot Welch PSD: `(frequencies_hz, psd)`, as `scipy.signal.welch(x, fs, ...)`.
pub fn welch(x: &[f64], fs: f64, params: &WelchParams) -> Result<(Vec<f64>, Vec<f64>), DspError> {
    let mut w = Welch::new(fs, params)?;
    let p = w.psd(x)?;
    Ok((w.frequencies(), p))
}

/// One-shot cross spectral density `S_xy = conj(X)·Y`: `(frequencies_hz, csd)`, as
/// `scipy.signal.csd(x, y, fs, ...)`.
pub fn csd(
    x: &[f64],
    y: &[f64],
    fs: f64,
    params: &WelchParams,
) -> Result<(Vec<f64>, Vec<Complex64>), DspError> {
    let mut w = Welch::new(fs, params)?;
    let p = w.csd(x, y)?;
    Ok((w.frequencies(), p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;

    /// One input against several outputs in one pass equals one call per output, to the bit
    /// (the input's segments are transformed once; the sums are the same).
    #[test]
    fn cross_spectra_many_equals_one_call_per_output() {
        let x: Vec<f64> = (0..5000)
            .map(|i| math::sin(0.37 * i as f64) + 0.1 * (i % 7) as f64)
            .collect();
        let y1: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v * 0.5 + math::cos(0.011 * i as f64))
            .collect();
        let y2: Vec<f64> = x.iter().rev().copied().collect();
        let params = WelchParams {
            nperseg: 512,
            noverlap: Some(256),
            ..WelchParams::default()
        };
        let mut w = Welch::new(1000.0, &params).unwrap();
        let many = w.cross_spectra_many(&x, &[&y1, &y2, &x]).unwrap();
        assert_eq!(many[0], w.cross_spectra(&x, &y1).unwrap());
        assert_eq!(many[1], w.cross_spectra(&x, &y2).unwrap());
        // Against the separate PSD path: S_yy of each output, and S_xx = S_xy(x, x).
        let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
        for (o, y) in many.iter().zip([&y1, &y2, &x]) {
            let p = w.psd(y).unwrap();
            let top = p.iter().fold(0.0f64, |m, v| m.max(*v));
            assert!(o.syy.iter().zip(&p).all(|(a, b)| close(*a, *b, top)));
        }
        let top = many[2].sxx.iter().fold(0.0f64, |m, v| m.max(*v));
        for (xy, xx) in many[2].sxy.iter().zip(&many[2].sxx) {
            assert!(close(xy.re, *xx, top) && xy.im.abs() <= 1e-12 * top);
        }
        assert!(w.cross_spectra_many(&x, &[&y1[..4000]]).is_err());
    }
}
