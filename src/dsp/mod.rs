//! Signal processing: windows, Welch spectral densities, transfer functions and coherence,
//! Butterworth filters as second-order sections, zero-phase filtering, and random synthesis
//! from a one-sided PSD. Numbers here match `scipy.signal` (checked against committed goldens in
//! `tests/data/dsp_goldens.json`). This module imports no plotting, I/O or CLI code.
//!
//! # Conventions
//!
//! - **Forward DFT** `X_k = Σ_n x_n e^{-2πikn/N}` (numpy's sign), so a signal `y` that lags `x`
//!   by `τ` seconds has `arg(Y/X) = −2πfτ`: **negative phase is a lag** of the output behind the
//!   input (equivalently, time dependence `e^{+iωt}`).
//! - **Density units, one-sided.** A PSD is in (signal unit)²/Hz on the lines `f_k = k·fs/nperseg`,
//!   `k = 0..=nperseg/2`. Every line is doubled **except DC and, for even `nperseg`, the Nyquist
//!   line**, so `Σ_k S_k·Δf` equals the (detrended) mean square: Parseval.
//! - **Window correction** `1/(fs·Σ w²)` per segment (density scaling, as `scaling='density'`).
//! - **Cross spectrum** `S_xy = conj(X)·Y` times the same scale and doubling — the convention of
//!   `scipy.signal.csd(x, y)`. Then `S_yx = conj(S_xy)`.
//! - **Transfer functions**: `H1 = S_xy / S_xx` (thesis Eq. 2.119, input `x`, output `y`),
//!   `H2 = S_yy / S_yx`, coherence `γ² = |S_xy|² / (S_xx·S_yy)` (Eq. 2.126), `0 ≤ γ² ≤ 1`.
//! - **Averaging**: linear (mean) over segments of `nperseg` samples advancing by
//!   `nperseg − noverlap`; trailing samples that do not fill a segment are ignored (as scipy).
//! - **Filters** are designed for a sample rate `fs` with corner frequencies in Hz and returned as
//!   second-order sections `[b0, b1, b2, 1, a1, a2]`, the gain in the first section
//!   (`scipy.signal.butter(..., output='sos')`, including its pole/zero pairing and order).
//! - Frequencies are in Hz at every boundary.
//!
//! ```
//! use slipsim::dsp::{PsdSynth, Welch, WelchParams, DEFAULT_SEED};
//! let fs = 8192.0;
//! // A flat 0.001 g²/Hz drive on 513 lines (8 Hz apart), then its Welch PSD.
//! let mut drive = PsdSynth::new(fs, &vec![0.001; 513], DEFAULT_SEED).unwrap();
//! let x = drive.next_samples(1 << 16);
//! let params = WelchParams { nperseg: 1024, ..Default::default() };
//! let psd = Welch::new(fs, &params).unwrap().psd(&x).unwrap();
//! assert!((psd[200] / 0.001 - 1.0).abs() < 0.5);
//! ```

pub mod butter;
pub mod reduce;
pub mod sosfilt;
pub mod synth;
pub mod tf;
pub mod welch;
pub mod window;

pub use butter::{BandType, Sos, butter};
pub use sosfilt::{SosBank, SosFilter, sosfilt, sosfilt_zi, sosfiltfilt};
pub use synth::{DEFAULT_SEED, PsdSynth, from_psd_periodic, psd_on_fft_grid};
pub use tf::{TransferEstimate, coherence, h1, h2};
pub use welch::{CrossSpectra, Detrend, Welch, WelchParams, csd, welch};
pub use window::{Window, density_scale};

/// Complex number type used for spectra (re-exported from `rustfft`).
pub use rustfft::num_complex::Complex64;

/// What went wrong in a signal-processing call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DspError {
    /// A segment or frame length that cannot be used (zero, or too short).
    #[error("segment length {nperseg} is invalid: {reason}")]
    BadSegment {
        /// The segment length asked for.
        nperseg: usize,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// Overlap not smaller than the segment length.
    #[error("overlap of {noverlap} samples must be smaller than the segment length {nperseg}")]
    BadOverlap {
        /// Overlap in samples.
        noverlap: usize,
        /// Segment length in samples.
        nperseg: usize,
    },
    /// Fewer samples than one segment.
    #[error("{len} samples are fewer than one segment of {nperseg}")]
    TooShort {
        /// Number of samples given.
        len: usize,
        /// Samples needed for one segment.
        nperseg: usize,
    },
    /// Two signals that must have the same length do not.
    #[error("signals differ in length: {a} and {b} samples")]
    LengthMismatch {
        /// Length of the first signal.
        a: usize,
        /// Length of the second signal.
        b: usize,
    },
    /// A sample rate that is not finite and positive.
    #[error("sample rate {fs} Hz must be finite and positive")]
    BadSampleRate {
        /// The rate given, Hz.
        fs: f64,
    },
    /// Filter corner frequencies outside (0, fs/2) or not increasing.
    #[error("filter corner {corner_hz} Hz must lie strictly between 0 and fs/2 = {nyquist_hz} Hz")]
    BadCorner {
        /// The offending corner, Hz.
        corner_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
    },
    /// Band-pass corners not increasing.
    #[error("band-pass corners must increase: {low_hz} Hz, {high_hz} Hz")]
    BadBand {
        /// Lower corner, Hz.
        low_hz: f64,
        /// Upper corner, Hz.
        high_hz: f64,
    },
    /// Filter order zero.
    #[error("filter order must be at least 1")]
    BadOrder,
    /// Signal not longer than the padding that zero-phase filtering needs.
    #[error("signal of {len} samples must be longer than the padding of {padlen} samples")]
    TooShortForPadding {
        /// Number of samples given.
        len: usize,
        /// Padding length needed.
        padlen: usize,
    },
    /// A PSD with a negative or non-finite value.
    #[error("PSD value {value} at line {index} must be finite and non-negative")]
    BadPsd {
        /// Line index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A band-limited synthesizer given power above its last line.
    #[error("PSD value {value} at line {index} is above the synthesizer's last line {last_line}")]
    OutsideBand {
        /// Line index.
        index: usize,
        /// The value.
        value: f64,
        /// The last line that gets a phase.
        last_line: usize,
    },
}
