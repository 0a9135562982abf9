//! Frequency response of an assembled [`LinearSystem`]: every DOF per unit input (volts of drive
//! on the physical drive path, m/s² of armature acceleration on the ideal one), and its
//! observables (coil force, the armature's relative velocity and displacement).
//!
//! Conventions as in [`super`]: e^{+iωt}, f in Hz. The free DOFs solve
//! (K_ff + iωC_ff − ω²M_ff) X_f = f_f − (K_fd + iωC_fd) X_d with the driven DOFs at
//! X_d = −β/ω² (acceleration β per unit input). X is the absolute displacement per unit input;
//! accelerations are −ω²X, velocities iωX. A direct complex LU with partial pivoting at every
//! line: the systems are small (the default's 19 nodes + the drive path's 2–3 DOFs).

use std::f64::consts::PI;

use super::error::FrfError;
use crate::math;
use crate::model::system::{ForceDef, LinearSystem, Observable};
use faer::c64;

/// A frequency-response plan for a [`LinearSystem`].
#[derive(Debug, Clone)]
pub struct SystemFrf {
    /// The system.
    pub sys: LinearSystem,
    free: Vec<usize>,
}

impl SystemFrf {
    /// Plan for `sys`.
    pub fn new(sys: LinearSystem) -> SystemFrf {
        let free = sys.free();
        SystemFrf { sys, free }
    }

    /// Absolute displacement of every DOF per unit input at `f_hz` (> 0).
    ///
    /// # Errors
    /// [`FrfError::Singular`] when the dynamic stiffness is singular at that line.
    pub fn response(&self, f_hz: f64) -> Result<Vec<c64>, FrfError> {
        let s = &self.sys;
        let (nf, n) = (self.free.len(), s.n());
        let w = 2.0 * PI * f_hz;
        let w2 = w * w;
        let xd = c64::new(-s.base_gain / w2, 0.0);
        let cols = nf + 1;
        let mut a = vec![c64::new(0.0, 0.0); nf * cols];
        for (r, &i) in self.free.iter().enumerate() {
            let mut rhs = c64::new(s.force_in[i], 0.0);
            for &d in &s.driven {
                rhs -= c64::new(s.k[i][d], w * s.c[i][d]) * xd;
            }
            for (cc, &j) in self.free.iter().enumerate() {
                a[r * cols + cc] = c64::new(s.k[i][j], w * s.c[i][j]);
            }
            a[r * cols + r].re -= w2 * s.masses[i];
            a[r * cols + nf] = rhs;
        }
        // Rows are equilibrated to a largest entry of 1 before elimination.
        let x = solve_augmented(&mut a, nf, 1e-14).map_err(|(row, pivot)| FrfError::Singular {
            frequency_hz: f_hz,
            node: s.names[self.free[row]].clone(),
            pivot,
        })?;
        let mut out = vec![c64::new(0.0, 0.0); n];
        for &d in &s.driven {
            out[d] = xd;
        }
        for (r, &i) in self.free.iter().enumerate() {
            out[i] = x[r];
        }
        Ok(out)
    }

    /// An observable of the response `x` (from [`SystemFrf::response`] at `f_hz`), per unit input.
    pub fn observable(&self, o: &Observable, x: &[c64], f_hz: f64) -> c64 {
        observable_at(o, x, f_hz)
    }

    /// The force output per unit input (Σ m ẍ over the model's nodes, or the coil force).
    pub fn force(&self, x: &[c64], f_hz: f64) -> c64 {
        match &self.sys.force {
            ForceDef::Net => {
                let w2 = (2.0 * PI * f_hz).powi(2);
                (0..self.sys.n_nodes).fold(c64::new(0.0, 0.0), |a, i| {
                    a + x[i] * (-w2 * self.sys.masses[i])
                })
            }
            ForceDef::Observable(o) => self.observable(o, x, f_hz),
        }
    }

    /// Absolute acceleration of DOF `i` per unit input.
    pub fn accel(&self, x: &[c64], i: usize, f_hz: f64) -> c64 {
        x[i] * (-(2.0 * PI * f_hz).powi(2))
    }
}

/// Gaussian elimination with partial pivoting of the n × (n+1) augmented matrix `a` (row major)
/// after scaling each row to a largest coefficient of 1; returns the solution, or (unknown,
/// pivot) of the first pivot at or below `tiny` (relative to the scaled rows).
pub(crate) fn solve_augmented(
    a: &mut [c64],
    n: usize,
    tiny: f64,
) -> Result<Vec<c64>, (usize, f64)> {
    let cols = n + 1;
    // Row equilibration: the coil charge's row (ohms, henries) is ten orders of magnitude below
    // the structure's (N/m); scaled rows keep partial pivoting accurate for both.
    for r in 0..n {
        let m = (0..n).fold(0.0f64, |m, j| m.max(math::norm(a[r * cols + j])));
        if m > 0.0 && m.is_finite() {
            for j in 0..cols {
                a[r * cols + j] *= 1.0 / m;
            }
        }
    }
    for col in 0..n {
        let (p, pmax) = (col..n)
            .map(|r| (r, math::norm(a[r * cols + col])))
            .fold((col, -1.0), |b, x| if x.1 > b.1 { x } else { b });
        if pmax.is_nan() || pmax <= tiny {
            return Err((col, pmax));
        }
        if p != col {
            for j in 0..cols {
                a.swap(p * cols + j, col * cols + j);
            }
        }
        let inv = a[col * cols + col].inv();
        for r in col + 1..n {
            let f = a[r * cols + col] * inv;
            for j in col + 1..cols {
                let v = a[col * cols + j];
                a[r * cols + j] -= f * v;
            }
        }
    }
    let mut x = vec![c64::new(0.0, 0.0); n];
    for i in (0..n).rev() {
        let mut s = a[i * cols + n];
        for j in i + 1..n {
            s -= a[i * cols + j] * x[j];
        }
        x[i] = s / a[i * cols + i];
    }
    Ok(x)
}

/// An observable `o` of the response `x` (absolute displacements per unit input at `f_hz`).
pub fn observable_at(o: &Observable, x: &[c64], f_hz: f64) -> c64 {
    let w = 2.0 * PI * f_hz;
    let mut v = c64::new(o.input, 0.0);
    for &(i, wt) in &o.accel {
        v += x[i] * (-w * w * wt);
    }
    for &(i, wt) in &o.vel {
        v += x[i] * c64::new(0.0, w * wt);
    }
    for &(i, wt) in &o.disp {
        v += x[i] * wt;
    }
    v
}
