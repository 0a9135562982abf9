//! The circle fit (Kennedy–Pancu), one mode at a time, as the thesis suggests for its measured
//! FRFs: near a lightly damped, well-separated mode the mobility traces a circle in the Nyquist
//! plane (exactly, for one viscously damped mode plus a constant).
//!
//! # Method (Ewins, *Modal Testing*, §4.3)
//!
//! 1. The FRF is turned into a mobility-like function Y: acceleration responses divided by s,
//!    displacement responses multiplied by s, velocity kept (s = iω).
//! 2. The lines within f₀(1 ± 2ζ₀) of a starting estimate (the LSCF pole) are used, at least 5
//!    (the nearest 5 lines otherwise).
//! 3. Circle: the algebraic (Kåsa) least-squares fit x² + y² + Dx + Ey + F = 0.
//! 4. Natural frequency: where the angle θ about the centre sweeps fastest with ω²
//!    (the segment of largest |Δθ/Δω²|, refined by a parabola through the neighbouring rates).
//! 5. Damping: from every pair of lines a below and b above ω_r,
//!    ζ = (ω_b² − ω_a²) / (2ω_r (ω_a tan(θ_a/2) + ω_b tan(θ_b/2))), θ the angle between the
//!    line and the resonance point seen from the centre; the mean over pairs.
//! 6. Modal constant: A = 4ζω_r (p_r − c), p_r the resonance point and c the centre (the
//!    diameter is |A|/(2ζω_r)); a mode's shape is A over the channels.

use std::f64::consts::PI;

use faer::c64;

use super::data::{FrfData, ResponseKind};
use crate::math;

/// The circle fit of one mode in one FRF.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleFit {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Complex modal constant of the mobility-like function (see the module doc).
    pub modal_constant: c64,
    /// Circle radius, mobility units.
    pub radius: f64,
    /// Lines used.
    pub lines: usize,
    /// RMS distance of the points from the circle relative to the radius.
    pub misfit: f64,
}

/// The circle fit of one mode over all FRFs.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleMode {
    /// The starting frequency (the LSCF estimate), Hz.
    pub start_hz: f64,
    /// Natural frequency from the FRF with the largest circle, Hz.
    pub frequency_hz: f64,
    /// Damping ratio from the same FRF.
    pub damping_ratio: f64,
    /// Per FRF (data order): the fit, or `None` where it failed (too few lines, no sweep).
    pub fits: Vec<Option<CircleFit>>,
    /// Modal constants over the FRFs (zero where the fit failed), largest entry scaled to 1.
    pub shape: Vec<c64>,
}

/// Circle-fit the mode near `f0_hz` (damping estimate `zeta0`) in every FRF of `data`.
pub fn circle_fit(data: &FrfData, f0_hz: f64, zeta0: f64) -> CircleMode {
    let fits: Vec<Option<CircleFit>> = (0..data.channels.len())
        .map(|o| fit_one(data, o, f0_hz, zeta0))
        .collect();
    let best = fits
        .iter()
        .flatten()
        .max_by(|a, b| a.radius.total_cmp(&b.radius));
    let (frequency_hz, damping_ratio) =
        best.map_or((f64::NAN, f64::NAN), |b| (b.frequency_hz, b.damping_ratio));
    let mut shape: Vec<c64> = fits
        .iter()
        .map(|f| f.as_ref().map_or(c64::new(0.0, 0.0), |f| f.modal_constant))
        .collect();
    crate::modal::driven::normalize_shape(&mut shape);
    CircleMode {
        start_hz: f0_hz,
        frequency_hz,
        damping_ratio,
        fits,
        shape,
    }
}

/// Circle-fit FRF `o` near `f0_hz`; `None` when there are too few lines or no clear sweep.
pub fn fit_one(data: &FrfData, o: usize, f0_hz: f64, zeta0: f64) -> Option<CircleFit> {
    let f = &data.frequency_hz;
    let h = &data.channels.get(o)?.h;
    let z0 = zeta0.clamp(1e-4, 0.2);
    let mut range = data.band_lines(f0_hz * (1.0 - 2.0 * z0), f0_hz * (1.0 + 2.0 * z0));
    if range.len() < 5 {
        let c = f
            .partition_point(|&v| v < f0_hz)
            .min(f.len().saturating_sub(1));
        let a = c.saturating_sub(2);
        let b = (a + 5).min(f.len());
        range = b.saturating_sub(5)..b;
    }
    if range.len() < 5 {
        return None;
    }
    let pts: Vec<(f64, c64)> = range
        .map(|k| {
            let s = c64::new(0.0, 2.0 * PI * f[k]);
            let y = match data.response {
                ResponseKind::Acceleration => h[k] / s,
                ResponseKind::Velocity => h[k],
                ResponseKind::Displacement => h[k] * s,
            };
            (2.0 * PI * f[k], y)
        })
        .collect();
    // Kåsa fit, normal equations of [x y 1]·[D E F]ᵀ = −(x² + y²), centred and scaled.
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.1.re).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1.im).sum::<f64>() / n;
    let sc = pts
        .iter()
        .map(|p| math::norm(p.1 - c64::new(mx, my)))
        .fold(0.0_f64, f64::max);
    if !(sc > 0.0 && sc.is_finite()) {
        return None;
    }
    let q: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| ((p.1.re - mx) / sc, (p.1.im - my) / sc))
        .collect();
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for &(x, y) in &q {
        let row = [x, y, 1.0];
        let rhs = -(x * x + y * y);
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * rhs;
        }
    }
    let sol = solve3(ata, atb)?;
    let (cx, cy) = (-sol[0] / 2.0, -sol[1] / 2.0);
    let r2 = cx * cx + cy * cy - sol[2];
    if r2.is_nan() || r2 <= 0.0 {
        return None;
    }
    let rq = r2.sqrt();
    let misfit = (q
        .iter()
        .map(|&(x, y)| (math::hypot(x - cx, y - cy) - rq).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
        / rq;
    let centre = c64::new(mx + cx * sc, my + cy * sc);
    let radius = rq * sc;
    // Angles about the centre, unwrapped.
    let mut theta: Vec<f64> = pts.iter().map(|p| math::arg(p.1 - centre)).collect();
    for i in 1..theta.len() {
        while theta[i] - theta[i - 1] > PI {
            theta[i] -= 2.0 * PI;
        }
        while theta[i] - theta[i - 1] < -PI {
            theta[i] += 2.0 * PI;
        }
    }
    let w2: Vec<f64> = pts.iter().map(|p| p.0 * p.0).collect();
    let rates: Vec<f64> = (0..pts.len() - 1)
        .map(|i| ((theta[i + 1] - theta[i]) / (w2[i + 1] - w2[i])).abs())
        .collect();
    let imax = rates
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|x| x.0)?;
    // Segment midpoints in ω², refined by a parabola through the neighbouring rates.
    let mid = |i: usize| 0.5 * (w2[i] + w2[i + 1]);
    let mut wr2 = mid(imax);
    if imax > 0 && imax + 1 < rates.len() {
        let (x0, x1, x2) = (mid(imax - 1), mid(imax), mid(imax + 1));
        let (y0, y1, y2) = (rates[imax - 1], rates[imax], rates[imax + 1]);
        let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
        let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
        let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
        if a < 0.0 {
            let v = -b / (2.0 * a);
            if v > x0 && v < x2 {
                wr2 = v;
            }
        }
    }
    let wr = wr2.sqrt();
    // θ at ω_r by linear interpolation in ω².
    let k = w2.partition_point(|&v| v < wr2).clamp(1, pts.len() - 1);
    let t = (wr2 - w2[k - 1]) / (w2[k] - w2[k - 1]);
    let theta_r = theta[k - 1] + t * (theta[k] - theta[k - 1]);
    let mut zsum = 0.0;
    let mut zn = 0usize;
    for a in 0..pts.len() {
        if w2[a] >= wr2 {
            continue;
        }
        for b in 0..pts.len() {
            if w2[b] <= wr2 {
                continue;
            }
            let (ta, tb) = ((theta[a] - theta_r).abs(), (theta[b] - theta_r).abs());
            let (wa, wb) = (pts[a].0, pts[b].0);
            let den = 2.0 * wr * (wa * math::tan(ta / 2.0) + wb * math::tan(tb / 2.0));
            let z = (wb * wb - wa * wa) / den;
            if z.is_finite() && z > 0.0 && ta < 0.9 * PI && tb < 0.9 * PI {
                zsum += z;
                zn += 1;
            }
        }
    }
    if zn == 0 {
        return None;
    }
    let zeta = zsum / zn as f64;
    let pr = centre + math::from_polar(radius, theta_r);
    Some(CircleFit {
        frequency_hz: wr / (2.0 * PI),
        damping_ratio: zeta,
        modal_constant: (pr - centre) * (4.0 * zeta * wr),
        radius,
        lines: pts.len(),
        misfit,
    })
}

/// Solve a 3×3 system by Gaussian elimination with partial pivoting; `None` if singular.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for c in 0..3 {
        let p = (c..3).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].is_nan() || a[p][c].abs() <= 1e-300 {
            return None;
        }
        a.swap(p, c);
        b.swap(p, c);
        for r in c + 1..3 {
            let f = a[r][c] / a[c][c];
            for j in c..3 {
                a[r][j] -= f * a[c][j];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
