//! Notches: the anti-resonances (local minima of |H_p|) of each channel's transfer function.
//!
//! A notch is an interior local minimum of |H_p| on the grid, refined by golden-section search on
//! the exact |H_p(f)| (evaluated with the solver, not interpolated) within the two neighbouring
//! lines, to [`NotchParams::tol_hz`]. Its **depth** is its prominence in dB, as in
//! `scipy.signal.peak_prominences` applied to −|H|: walk left from the notch until |H| falls
//! below the notch's value (or the band ends) and take the highest |H| on the way, likewise to
//! the right; the depth is 20·log10 of the **smaller** of these two neighbouring maxima over the
//! notch's |H|. The maxima are refined like the minima when they lie inside the band. Notches
//! shallower than [`NotchParams::min_depth_db`] are dropped (wiggles, rounding). The control
//! channel (|H| ≡ 1) and any channel on the control node have no notches. A notch narrower than
//! the line spacing may be missed: choose df accordingly (1 Hz resolves the default model).

use std::collections::BTreeMap;

use super::error::FrfError;
use super::solve::FrfSolver;
use super::transfer::{Band, ChannelFrf, Frf};
use crate::math;
use crate::model::Model;
use faer::c64;

/// Options of the notch search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotchParams {
    /// Shallowest notch reported, dB. Default 3 dB.
    pub min_depth_db: f64,
    /// Frequency tolerance of the refined notch, Hz. Default 0.01 Hz.
    pub tol_hz: f64,
}

impl Default for NotchParams {
    fn default() -> Self {
        NotchParams {
            min_depth_db: 3.0,
            tol_hz: 0.01,
        }
    }
}

/// One anti-resonance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Notch {
    /// Refined frequency, Hz.
    pub frequency_hz: f64,
    /// |H| at the notch.
    pub magnitude: f64,
    /// Depth below the smaller of the two neighbouring maxima, dB.
    pub depth_db: f64,
}

/// The notches of one channel, ascending in frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelNotches {
    /// Channel label.
    pub channel: String,
    /// Notches, ascending.
    pub notches: Vec<Notch>,
}

impl ChannelNotches {
    /// The first (lowest-frequency) notch, if any.
    pub fn first(&self) -> Option<&Notch> {
        self.notches.first()
    }
}

const INV_PHI: f64 = 0.618_033_988_749_894_9;

/// Golden-section search for the minimum of `g` on [a, b] to `tol`; returns (x, g(x)).
fn golden_min(
    mut a: f64,
    mut b: f64,
    tol: f64,
    mut g: impl FnMut(f64) -> Result<f64, FrfError>,
) -> Result<(f64, f64), FrfError> {
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let (mut g1, mut g2) = (g(x1)?, g(x2)?);
    while b - a > tol {
        if g1 <= g2 {
            b = x2;
            x2 = x1;
            g2 = g1;
            x1 = b - INV_PHI * (b - a);
            g1 = g(x1)?;
        } else {
            a = x1;
            x1 = x2;
            g1 = g2;
            x2 = a + INV_PHI * (b - a);
            g2 = g(x2)?;
        }
    }
    Ok(if g1 <= g2 { (x1, g1) } else { (x2, g2) })
}

/// The notches of one transfer function of `frf` (computed with `solver`).
///
/// # Errors
/// As [`FrfSolver::try_node_response_into`] (direct method only).
pub fn channel_notches(
    solver: &FrfSolver,
    frf: &Frf,
    ch: &ChannelFrf,
    params: &NotchParams,
) -> Result<Vec<Notch>, FrfError> {
    let (p, c) = (ch.node, frf.control_node);
    if p == c {
        return Ok(vec![]);
    }
    let m: Vec<f64> = ch.h.iter().map(|v| math::norm(*v)).collect();
    let mut buf = vec![c64::new(0.0, 0.0); solver.n_nodes()];
    let mag = |x: f64| solver.ratio_at(x, p, c, &mut buf).map(math::norm);
    notches_of(&frf.frequency_hz, &m, mag, params)
}

/// The notches of a transfer function given by its magnitudes `m` on the grid `f` and the
/// exact magnitude `mag(f)` for the refinement (see the module doc): what [`channel_notches`]
/// runs on a solver's ratio, and the hybrid model ([`super::hybrid`]) on its own.
///
/// # Errors
/// Those of `mag`.
pub fn notches_of(
    f: &[f64],
    m: &[f64],
    mut mag: impl FnMut(f64) -> Result<f64, FrfError>,
    params: &NotchParams,
) -> Result<Vec<Notch>, FrfError> {
    let n = m.len();
    let mut out = vec![];
    let mut k = 1;
    while k + 1 < n {
        // Interior local minimum, allowing a flat bottom: m[k-1] > m[k] == … == m[j] < m[j+1].
        if m[k].is_nan() || m[k] >= m[k - 1] {
            k += 1;
            continue;
        }
        let mut j = k;
        while j + 1 < n && m[j + 1] == m[k] {
            j += 1;
        }
        if j + 1 >= n || m[j + 1].is_nan() || m[j + 1] <= m[j] {
            k = j + 1;
            continue;
        }
        let (fmin, hmin) = golden_min(f[k - 1], f[j + 1], params.tol_hz, &mut mag)?;
        let hmin = hmin.min(m[k]);
        // Neighbouring maxima (prominence bases), on the grid, then refined.
        let mut l = k - 1;
        let mut il = k - 1;
        while l > 0 && m[l - 1] >= m[k] {
            l -= 1;
            if m[l] > m[il] {
                il = l;
            }
        }
        let mut r = j + 1;
        let mut ir = j + 1;
        while r + 1 < n && m[r + 1] >= m[k] {
            r += 1;
            if m[r] > m[ir] {
                ir = r;
            }
        }
        // Refined maximum at grid index i (interior only; at a band edge the grid value).
        let mut refine_max = |i: usize| -> Result<f64, FrfError> {
            if i == 0 || i + 1 >= n {
                return Ok(m[i]);
            }
            let (_, neg) = golden_min(f[i - 1], f[i + 1], params.tol_hz, |x| Ok(-mag(x)?))?;
            Ok((-neg).max(m[i]))
        };
        let base = refine_max(il)?.min(refine_max(ir)?);
        let depth_db = 20.0 * math::log10(base / hmin);
        if depth_db >= params.min_depth_db {
            out.push(Notch {
                frequency_hz: fmin,
                magnitude: hmin,
                depth_db,
            });
        }
        k = j + 1;
    }
    Ok(out)
}

/// The notches of every channel of `frf`, in model channel order.
///
/// # Errors
/// As [`channel_notches`].
pub fn notches(
    solver: &FrfSolver,
    frf: &Frf,
    params: &NotchParams,
) -> Result<Vec<ChannelNotches>, FrfError> {
    frf.channels()
        .map(|(name, ch)| {
            Ok(ChannelNotches {
                channel: name.to_string(),
                notches: channel_notches(solver, frf, ch, params)?,
            })
        })
        .collect()
}

/// First notch of every channel of `model` with control at `control` over `band`, keyed by
/// channel label (`None`: no notch in the band; the control channel is always `None`).
///
/// # Errors
/// As [`FrfSolver::new`], [`Band::lines`] and [`FrfSolver::transfer_functions`].
pub fn first_notches(
    model: &Model,
    control: &str,
    band: &Band,
) -> Result<BTreeMap<String, Option<Notch>>, FrfError> {
    let solver = FrfSolver::new(model)?;
    let frf = solver.transfer_functions(control, &band.lines()?)?;
    Ok(notches(&solver, &frf, &NotchParams::default())?
        .into_iter()
        .map(|c| {
            let first = c.first().copied();
            (c.channel, first)
        })
        .collect())
}
