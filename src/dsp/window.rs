//! Data windows for spectral analysis and the density correction `1/(fs·Σw²)`.
//!
//! Windows are evaluated like `scipy.signal.get_window`: a sum of cosines
//! `w_i = Σ_k a_k cos(k·θ_i)` with `θ_i = −π + 2π·i/(M−1)` over `M` points; the *periodic*
//! (DFT-even) form used for spectra takes `M = n + 1` points and drops the last one.

use std::f64::consts::PI;

use crate::math;

/// Flat-top window coefficients `a_0..a_4` (the values scipy uses for `'flattop'`).
const FLATTOP: [f64; 5] = [
    0.215_578_95,
    0.416_631_58,
    0.277_263_158,
    0.083_578_947,
    0.006_947_368,
];

/// A data window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Window {
    /// Periodic Hann (one lobe per segment, §2.2.6), `0.5 − 0.5 cos(2πi/n)`: scipy's `'hann'`.
    #[default]
    Hann,
    /// Symmetric Hann, `0.5 − 0.5 cos(2πi/(n−1))`: `scipy.signal.windows.hann(n, sym=True)`.
    HannSymmetric,
    /// Rectangular (no window): scipy's `'boxcar'`.
    Boxcar,
    /// Periodic flat top (amplitude-accurate, wide main lobe): scipy's `'flattop'`.
    FlatTop,
}

impl Window {
    /// The `n` window coefficients.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        match self {
            Window::Hann => general_cosine(n, &[0.5, 0.5], false),
            Window::HannSymmetric => general_cosine(n, &[0.5, 0.5], true),
            Window::Boxcar => vec![1.0; n],
            Window::FlatTop => general_cosine(n, &FLATTOP, false),
        }
    }

    /// The name scipy gives this window (`get_window` argument), for messages and goldens.
    pub fn name(self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::HannSymmetric => "hann (symmetric)",
            Window::Boxcar => "boxcar",
            Window::FlatTop => "flattop",
        }
    }
}

/// `Σ_k a_k cos(k·θ_i)`, `θ_i = −π + i·2π/(M−1)`; periodic form: `M = n + 1`, last point dropped.
fn general_cosine(n: usize, a: &[f64], symmetric: bool) -> Vec<f64> {
    if n <= 1 {
        return vec![1.0; n];
    }
    let m = if symmetric { n } else { n + 1 };
    let step = 2.0 * PI / (m - 1) as f64;
    (0..n)
        .map(|i| {
            let theta = i as f64 * step - PI;
            a.iter()
                .enumerate()
                .map(|(k, &ak)| ak * math::cos(k as f64 * theta))
                .sum()
        })
        .collect()
}

/// Density correction `1/(fs·Σ w²)` that turns `|X_k|²` of a windowed segment into a two-sided
/// density (the one-sided PSD then doubles all lines but DC and Nyquist).
pub fn density_scale(window: &[f64], fs: f64) -> f64 {
    1.0 / (fs * window.iter().map(|w| w * w).sum::<f64>())
}

/// The √(periodic Hann) window used to overlap-add synthesis frames: its square sums to 1 at
/// 50 % overlap, so independent frames give a stream of constant variance.
pub(crate) fn sqrt_hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (0.5 - 0.5 * math::cos(2.0 * PI * i as f64 / n as f64)).sqrt())
        .collect()
}
