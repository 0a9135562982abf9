//! Filtering with second-order sections: [`sosfilt`] (causal, with state carried between
//! calls through [`SosFilter`]) and [`sosfiltfilt`] (zero phase, forward then backward, with
//! scipy's default odd-extension padding and steady-state initial conditions).
//!
//! Each section is the transposed direct form II
//! `y = b0·x + z0;  z0 ← b1·x − a1·y + z1;  z1 ← b2·x − a2·y`, with `a0 = 1`.

use super::DspError;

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

    /// Zero the state.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|z| *z = [0.0; 2]);
    }

    /// Filter `x` in place, continuing from the current state.
    ///
    /// Sample-major (every section for one sample, then the next), in groups of four sections
    /// held in registers: each section does exactly the arithmetic of the section-by-section
    /// form, so the output is the same to the bit, but the CPU overlaps the sections'
    /// recursions instead of waiting on one at a time.
    pub fn process_in_place(&mut self, x: &mut [f64]) {
        const G: usize = 4;
        for (sos, state) in self.sos.chunks(G).zip(self.state.chunks_mut(G)) {
            let k = sos.len();
            let mut c = [[0.0f64; 5]; G];
            let mut z = [[0.0f64; 2]; G];
            for j in 0..k {
                let [b0, b1, b2, _, a1, a2] = sos[j];
                c[j] = [b0, b1, b2, a1, a2];
                z[j] = state[j];
            }
            if k == G {
                for v in x.iter_mut() {
                    let mut xin = *v;
                    for j in 0..G {
                        let [b0, b1, b2, a1, a2] = c[j];
                        let y = b0 * xin + z[j][0];
                        z[j][0] = b1 * xin - a1 * y + z[j][1];
                        z[j][1] = b2 * xin - a2 * y;
                        xin = y;
                    }
                    *v = xin;
                }
            } else {
                for v in x.iter_mut() {
                    let mut xin = *v;
                    for j in 0..k {
                        let [b0, b1, b2, a1, a2] = c[j];
                        let y = b0 * xin + z[j][0];
                        z[j][0] = b1 * xin - a1 * y + z[j][1];
                        z[j][1] = b2 * xin - a2 * y;
                        xin = y;
                    }
                    *v = xin;
                }
            }
            state.copy_from_slice(&z[..k]);
        }
    }

    /// Filter `x` into a new vector, continuing from the current state.
    pub fn process(&mut self, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        self.process_in_place(&mut y);
        y
    }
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
