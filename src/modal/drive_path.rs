//! Damped modes of the assembly on its physical drive path (the armature on its suspension and
//! coil, [`crate::model::shaker`]): the eigenvalues of the state matrix
//! [[0, I], [−M⁻¹K, −M⁻¹C]] of the free DOFs of [`Model::system`] in voltage drive, with each
//! mode's share of kinetic energy in the armature (the driven nodes) and in the coil's charge.
//!
//! Conventions: one mode per conjugate pair (Im λ > 0) and every real eigenvalue (overdamped
//! modes: |λ|/2π is then their corner frequency); frequency |λ|/2π in Hz, damping ratio
//! −Re λ/|λ|; shares Σ m_i|λ x_i|² over a group / over all free DOFs (the charge's "mass" is L,
//! so its share is the magnetic energy's ½Li² against ½Σmv²).

use faer::Mat;

use crate::math;
use crate::model::{DriveKind, Model};

/// One damped mode of the drive path.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DrivePathMode {
    /// |λ|/2π, Hz.
    pub frequency_hz: f64,
    /// −Re λ/|λ| (1 for a real, overdamped pole).
    pub damping_ratio: f64,
    /// Whether λ is real.
    pub real: bool,
    /// Kinetic-energy share of the armature (the driven nodes).
    pub armature_share: f64,
    /// Energy share of the coil's charge (0 without inductance).
    pub coil_share: f64,
}

/// The drive path's damped modes of `model`, ascending in frequency; the λ = 0 mode of the
/// coil's charge is left out.
pub fn drive_path_modes(model: &Model) -> Result<Vec<DrivePathMode>, String> {
    let sys = model.system(DriveKind::Voltage);
    let free = sys.free();
    let n = free.len();
    let m: Vec<f64> = free.iter().map(|&i| sys.masses[i]).collect();
    let a = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -sys.k[free[i - n]][free[j]] / m[i - n],
        (false, false) => -sys.c[free[i - n]][free[j - n]] / m[i - n],
    });
    let evd = crate::linalg::eigen(&a).map_err(|e| e.to_string())?;
    let scale = (0..2 * n)
        .flat_map(|i| (0..2 * n).map(move |j| (i, j)))
        .fold(0.0f64, |s, (i, j)| s.max(a[(i, j)].abs()));
    let armature: Vec<usize> = free
        .iter()
        .enumerate()
        .filter(|(_, i)| model.driven.contains(i))
        .map(|(d, _)| d)
        .collect();
    let coil = sys.names.iter().position(|s| s == "coil charge");
    let mut out = Vec::new();
    for j in 0..2 * n {
        let l = evd.values[j];
        if math::norm(l) <= 1e-12 * scale || l.im < -1e-9 * math::norm(l) {
            continue;
        }
        let e: Vec<f64> = (0..n)
            .map(|d| m[d] * (evd.vectors[(d, j)] * l).norm_sqr())
            .collect();
        let total: f64 = e.iter().sum();
        let share = |ds: &[usize]| ds.iter().map(|&d| e[d]).sum::<f64>() / total;
        let coil_dof = coil.and_then(|c| free.iter().position(|&i| i == c));
        out.push(DrivePathMode {
            frequency_hz: math::norm(l) / (2.0 * std::f64::consts::PI),
            damping_ratio: -l.re / math::norm(l),
            real: l.im.abs() <= 1e-9 * math::norm(l),
            armature_share: share(&armature),
            coil_share: coil_dof.map_or(0.0, |c| share(&[c])),
        });
    }
    out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(out)
}
