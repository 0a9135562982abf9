//! Transfer-function estimates from averaged spectra: `H1 = S_xy/S_xx` (thesis Eq. 2.119),
//! `H2 = S_yy/S_yx` and the ordinary coherence `γ² = |S_xy|²/(S_xx·S_yy)` (Eq. 2.126), for an
//! input `x` and an output `y`. Lines where a denominator is zero give NaN.

use super::error::DspError;
use super::welch::{CrossSpectra, Welch};
use crate::math;
use rustfft::num_complex::Complex64;

/// `H1 = S_xy / S_xx` line by line: unbiased by noise on the output.
pub fn h1(s: &CrossSpectra) -> Vec<Complex64> {
    s.sxy.iter().zip(&s.sxx).map(|(&xy, &xx)| xy / xx).collect()
}

/// `H2 = S_yy / S_yx` with `S_yx = conj(S_xy)`: unbiased by noise on the input.
pub fn h2(s: &CrossSpectra) -> Vec<Complex64> {
    s.sxy
        .iter()
        .zip(&s.syy)
        .map(|(&xy, &yy)| Complex64::new(yy, 0.0) / xy.conj())
        .collect()
}

/// Ordinary coherence `|S_xy|² / (S_xx·S_yy)`, between 0 and 1 (as `scipy.signal.coherence`).
pub fn coherence(s: &CrossSpectra) -> Vec<f64> {
    s.sxy
        .iter()
        .zip(s.sxx.iter().zip(&s.syy))
        .map(|(xy, (&xx, &yy))| xy.norm_sqr() / xx / yy)
        .collect()
}

/// H1, H2 and coherence of output `y` against input `x`, with the spectra they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferEstimate {
    /// Line frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// `H1 = S_xy / S_xx`, (unit of y)/(unit of x).
    pub h1: Vec<Complex64>,
    /// `H2 = S_yy / S_yx`.
    pub h2: Vec<Complex64>,
    /// `γ²`, dimensionless.
    pub coherence: Vec<f64>,
    /// The averaged spectra.
    pub spectra: CrossSpectra,
}

impl TransferEstimate {
    /// Estimate with a planned [`Welch`]: input `x`, output `y`.
    pub fn estimate(welch: &mut Welch, x: &[f64], y: &[f64]) -> Result<Self, DspError> {
        let spectra = welch.cross_spectra(x, y)?;
        Ok(Self::from_spectra(welch, spectra))
    }

    /// [`TransferEstimate::estimate`] of each output in `ys` against the one input `x`, each
    /// segment of `x` transformed once (the same results to the bit).
    pub fn estimate_many(
        welch: &mut Welch,
        x: &[f64],
        ys: &[&[f64]],
    ) -> Result<Vec<Self>, DspError> {
        let spectra = welch.cross_spectra_many(x, ys)?;
        Ok(spectra
            .into_iter()
            .map(|s| Self::from_spectra(welch, s))
            .collect())
    }

    fn from_spectra(welch: &Welch, spectra: CrossSpectra) -> Self {
        TransferEstimate {
            frequency_hz: welch.frequencies(),
            h1: h1(&spectra),
            h2: h2(&spectra),
            coherence: coherence(&spectra),
            spectra,
        }
    }

    /// `|H1|` per line.
    pub fn h1_magnitude(&self) -> Vec<f64> {
        self.h1.iter().map(|h| math::norm(*h)).collect()
    }

    /// Phase of H1 in degrees, in (−180, 180]; negative = output lags input.
    pub fn h1_phase_deg(&self) -> Vec<f64> {
        self.h1.iter().map(|h| math::arg(*h).to_degrees()).collect()
    }
}
