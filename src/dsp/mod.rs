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
pub mod error;
pub mod reduce;
pub mod sosfilt;
pub mod synth;
pub mod tf;
pub mod welch;
pub mod window;

pub use error::DspError;

pub use butter::{BandType, Sos, butter};
pub use sosfilt::{SosBank, SosFilter, sosfilt, sosfilt_zi, sosfiltfilt};
pub use synth::{DEFAULT_SEED, PsdSynth, from_psd_periodic, psd_on_fft_grid};
pub use tf::{TransferEstimate, coherence, h1, h2};
pub use welch::{CrossSpectra, Detrend, Welch, WelchParams, csd, welch};
pub use window::{Window, density_scale};

/// Complex number type used for spectra (re-exported from `rustfft`).
pub use rustfft::num_complex::Complex64;
