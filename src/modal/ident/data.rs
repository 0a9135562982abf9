//! The FRF data that identification reads ([`FrfData`]: one frequency axis, channels of complex
//! FRFs, what their response is), its errors, and the modal assurance criterion. Conventions as
//! in [`super`].

use faer::c64;

/// What the response of the FRFs is (the reference may be a force, the drive acceleration, a
/// voltage or a current: the modal model is the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseKind {
    /// Displacement (receptance, or displacement per V / per A).
    Displacement,
    /// Velocity (mobility, …).
    Velocity,
    /// Acceleration (accelerance, acceleration per drive acceleration, …).
    Acceleration,
}

impl ResponseKind {
    /// The lower and upper residual basis functions (ℓ(s), u(s)) at s = iω, ω in rad/s (see the
    /// module conventions).
    pub fn residual_basis(self, omega: f64) -> (c64, c64) {
        let s = c64::new(0.0, omega);
        match self {
            ResponseKind::Displacement => ((s * s).inv(), c64::new(1.0, 0.0)),
            ResponseKind::Velocity => (s.inv(), s),
            ResponseKind::Acceleration => (c64::new(1.0, 0.0), s * s),
        }
    }
}

/// One FRF: response and reference labels and H at every line of [`FrfData::frequency_hz`].
#[derive(Debug, Clone, PartialEq)]
pub struct FrfChannel {
    /// Response label (channel).
    pub response: String,
    /// Reference label (drive point, armature, voltage or current input).
    pub reference: String,
    /// Complex H at every line.
    pub h: Vec<c64>,
}

/// A set of FRFs on one frequency axis.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfData {
    /// Lines, Hz, positive and strictly increasing.
    pub frequency_hz: Vec<f64>,
    /// The FRFs (several references allowed).
    pub channels: Vec<FrfChannel>,
    /// What the responses are (sets the residual basis).
    pub response: ResponseKind,
}

impl FrfData {
    /// Check the data: at least one FRF, a positive strictly increasing axis, every FRF as long
    /// as the axis and finite.
    ///
    /// # Errors
    /// The matching [`IdentError`].
    pub fn validate(&self) -> Result<(), IdentError> {
        if self.channels.is_empty() {
            return Err(IdentError::NoData);
        }
        let f = &self.frequency_hz;
        if let Some(i) = f.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(IdentError::BadAxis {
                reason: format!("line {} is {} Hz (must be finite and above 0)", i + 1, f[i]),
            });
        }
        if let Some(i) = f.windows(2).position(|w| w[1] <= w[0]) {
            return Err(IdentError::BadAxis {
                reason: format!(
                    "lines {} and {} ({} and {} Hz) are not increasing",
                    i + 1,
                    i + 2,
                    f[i],
                    f[i + 1]
                ),
            });
        }
        for c in &self.channels {
            if c.h.len() != f.len() {
                return Err(IdentError::Mismatched {
                    channel: label(c),
                    found: c.h.len(),
                    expected: f.len(),
                });
            }
            if let Some(i) = c.h.iter().position(|v| !v.is_finite()) {
                return Err(IdentError::NotFinite {
                    channel: label(c),
                    frequency_hz: f[i],
                });
            }
        }
        Ok(())
    }

    /// Indices of the lines in [lo, hi] Hz.
    pub fn band_lines(&self, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let a = self.frequency_hz.partition_point(|&f| f < lo);
        let b = self.frequency_hz.partition_point(|&f| f <= hi);
        a..b.max(a)
    }
}

/// `response/reference` of an FRF.
pub fn label(c: &FrfChannel) -> String {
    format!("{}/{}", c.response, c.reference)
}

/// Errors of modal identification.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentError {
    /// No FRFs.
    #[error("no FRFs to identify from")]
    NoData,
    /// The frequency axis is not positive and strictly increasing.
    #[error("bad frequency axis: {reason}")]
    BadAxis {
        /// What is wrong.
        reason: String,
    },
    /// An FRF has a different number of lines than the axis.
    #[error("FRF {channel} has {found} lines, the frequency axis {expected}")]
    Mismatched {
        /// `response/reference`.
        channel: String,
        /// Its length.
        found: usize,
        /// The axis length.
        expected: usize,
    },
    /// A NaN or infinite value.
    #[error("FRF {channel} is not finite at {frequency_hz} Hz")]
    NotFinite {
        /// `response/reference`.
        channel: String,
        /// The line, Hz.
        frequency_hz: f64,
    },
    /// The band is reversed or holds too few lines.
    #[error("band {lo_hz}:{hi_hz} Hz: {reason}")]
    Band {
        /// Lower edge, Hz.
        lo_hz: f64,
        /// Upper edge, Hz.
        hi_hz: f64,
        /// What is wrong.
        reason: String,
    },
    /// A model order the data cannot support.
    #[error(
        "model order {order}: {reason} (the band has {lines} lines; the highest order it supports is {max})"
    )]
    Order {
        /// The order asked for.
        order: usize,
        /// The highest supported.
        max: usize,
        /// Lines in the band.
        lines: usize,
        /// Why.
        reason: String,
    },
    /// A linear-algebra step failed (singular normal equations, eigensolver).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Modal assurance criterion |aᴴb|² / ((aᴴa)(bᴴb)) of two complex shapes, in [0, 1] (0 when
/// either is zero).
///
/// # Panics
/// If the lengths differ (a programmer error).
pub fn mac(a: &[c64], b: &[c64]) -> f64 {
    assert_eq!(a.len(), b.len(), "MAC of shapes of different lengths");
    let ab: c64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa == 0.0 || bb == 0.0 {
        0.0
    } else {
        ab.norm_sqr() / (aa * bb)
    }
}

/// The MAC matrix of two sets of shapes: `out[i][j] = mac(a[i], b[j])`.
pub fn mac_matrix(a: &[Vec<c64>], b: &[Vec<c64>]) -> Vec<Vec<f64>> {
    a.iter()
        .map(|x| b.iter().map(|y| mac(x, y)).collect())
        .collect()
}
