//! The frequency-response plan: reduced matrices of the free DOFs, built once, and the direct
//! complex LU solve at one line. The fast path ([`super::modal_sum`]) is attached when it passes
//! its check against this direct solve.

use std::f64::consts::PI;

use super::error::FrfError;
use super::modal_sum::ModalSum;
use crate::math;
use crate::model::Model;
use faer::c64;

/// Which method a [`FrfSolver`] uses at each line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Modal superposition with the damped complex modes (fast path).
    Modal,
    /// Complex LU with partial pivoting of the free-DOF dynamic stiffness at every line.
    Direct,
}

/// A base-driven frequency-response plan for one model: build once, evaluate at any frequency.
///
/// ```
/// use slipsim::{frf::FrfSolver, model::Model};
/// let model = Model::los_alamos();
/// let solver = FrfSolver::new(&model).unwrap();
/// let x = solver.node_response(1.0); // 1 Hz: the assembly moves as a rigid body
/// let i8 = model.node_index("8").unwrap();
/// assert!((x[i8].re - 1.0).abs() < 1e-4 && x[i8].im.abs() < 1e-3);
/// ```
#[derive(Debug, Clone)]
pub struct FrfSolver {
    pub(crate) names: Vec<String>,
    pub(crate) masses: Vec<f64>,
    /// Free node indices (model order).
    pub(crate) free: Vec<usize>,
    pub(crate) driven: Vec<usize>,
    /// K_ff, row major, nf × nf.
    pub(crate) kff: Vec<f64>,
    /// C_ff, row major.
    pub(crate) cff: Vec<f64>,
    /// Diagonal of M_ff.
    pub(crate) mff: Vec<f64>,
    /// K_fd · 1.
    pub(crate) k1: Vec<f64>,
    /// C_fd · 1.
    pub(crate) c1: Vec<f64>,
    /// Scale for pivot checks: max |K_ij|.
    pub(crate) kscale: f64,
    /// Channels: label and node index.
    pub(crate) channels: Vec<(String, usize)>,
    pub(crate) modal: Option<ModalSum>,
}

impl FrfSolver {
    /// Build the plan: reduced matrices, and the modal fast path if it passes its check against
    /// the direct solve (relative error ≤ [`ModalSum::TOLERANCE`] at test lines spanning the
    /// modes).
    ///
    /// # Errors
    /// [`FrfError::NoDrivenNodes`] without driven nodes; [`FrfError::Unconnected`] when a free
    /// node has no spring path to the driven nodes.
    pub fn new(model: &Model) -> Result<FrfSolver, FrfError> {
        let mut s = FrfSolver::direct(model)?;
        s.modal = ModalSum::build(&s);
        Ok(s)
    }

    /// The same plan without the modal fast path: every line is a direct solve. The slow twin
    /// of [`FrfSolver::new`] in tests, and the choice for models with defective modes.
    ///
    /// # Errors
    /// As [`FrfSolver::new`].
    pub fn direct(model: &Model) -> Result<FrfSolver, FrfError> {
        if model.driven.is_empty() {
            return Err(FrfError::NoDrivenNodes);
        }
        let k = model.stiffness();
        let c = model.damping();
        let m = model.masses();
        let free = model.free_nodes();
        let driven = model.driven.clone();
        let nf = free.len();
        let mut kff = vec![0.0; nf * nf];
        let mut cff = vec![0.0; nf * nf];
        for (a, &i) in free.iter().enumerate() {
            for (b, &j) in free.iter().enumerate() {
                kff[a * nf + b] = k[i][j];
                cff[a * nf + b] = c[i][j];
            }
        }
        let k1 = free
            .iter()
            .map(|&i| driven.iter().map(|&d| k[i][d]).sum())
            .collect();
        let c1 = free
            .iter()
            .map(|&i| driven.iter().map(|&d| c[i][d]).sum())
            .collect();
        let kscale = k.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
        let s = FrfSolver {
            names: model.nodes.iter().map(|n| n.name.clone()).collect(),
            masses: m.clone(),
            mff: free.iter().map(|&i| m[i]).collect(),
            free,
            driven,
            kff,
            cff,
            k1,
            c1,
            kscale,
            channels: model
                .channels
                .iter()
                .map(|c| (c.name.clone(), c.node))
                .collect(),
            modal: None,
        };
        s.check_connected()?;
        Ok(s)
    }

    /// Which method evaluates the lines.
    pub fn method(&self) -> Method {
        if self.modal.is_some() {
            Method::Modal
        } else {
            Method::Direct
        }
    }

    /// Number of nodes (the length of a response vector).
    pub fn n_nodes(&self) -> usize {
        self.names.len()
    }

    /// The damped complex eigenvalues (rad/s) of the free DOFs when the modal fast path is in use.
    pub fn poles(&self) -> Option<&[c64]> {
        self.modal.as_ref().map(|m| m.poles())
    }

    /// Complex acceleration of every node (model order) per unit acceleration of the driven
    /// nodes, at `f_hz`. Driven nodes are exactly 1.
    ///
    /// # Panics
    /// Only on a singular system with the direct method (an undamped model exactly at a
    /// resonance); use [`FrfSolver::try_node_response_into`] to get an error instead.
    pub fn node_response(&self, f_hz: f64) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); self.n_nodes()];
        self.try_node_response_into(f_hz, &mut out)
            .expect("singular dynamic stiffness");
        out
    }

    /// As [`FrfSolver::node_response`], into a caller-owned buffer of [`FrfSolver::n_nodes`]
    /// entries, with an error instead of a panic on a singular system.
    ///
    /// # Panics
    /// If `out.len() != self.n_nodes()` (a programmer error).
    pub fn try_node_response_into(&self, f_hz: f64, out: &mut [c64]) -> Result<(), FrfError> {
        assert_eq!(out.len(), self.n_nodes(), "response buffer length");
        match &self.modal {
            Some(m) => {
                m.response_into(f_hz, out);
                Ok(())
            }
            None => self.direct_response_into(f_hz, out),
        }
    }

    /// Shaker force per unit base acceleration at `f_hz`: F = Σ_i m_i Ẍ_i, N per m/s² (kg).
    ///
    /// # Panics
    /// As [`FrfSolver::node_response`].
    pub fn shaker_force(&self, f_hz: f64) -> c64 {
        let x = self.node_response(f_hz);
        self.force_of(&x)
    }

    /// F = Σ m_i Ẍ_i of a response vector.
    pub(crate) fn force_of(&self, x: &[c64]) -> c64 {
        x.iter()
            .zip(&self.masses)
            .fold(c64::new(0.0, 0.0), |a, (v, &m)| a + v * m)
    }

    /// The direct solve at one line: Gaussian elimination with partial pivoting of
    /// [Z | b], Z = K_ff − ω²M_ff + iωC_ff, b = −(K_fd + iωC_fd)·1.
    pub fn direct_response_into(&self, f_hz: f64, out: &mut [c64]) -> Result<(), FrfError> {
        assert_eq!(out.len(), self.n_nodes(), "response buffer length");
        let nf = self.free.len();
        let w = 2.0 * PI * f_hz;
        let w2 = w * w;
        let cols = nf + 1;
        let mut a = vec![c64::new(0.0, 0.0); nf * cols];
        for i in 0..nf {
            for j in 0..nf {
                a[i * cols + j] = c64::new(self.kff[i * nf + j], w * self.cff[i * nf + j]);
            }
            a[i * cols + i].re -= w2 * self.mff[i];
            a[i * cols + nf] = -c64::new(self.k1[i], w * self.c1[i]);
        }
        let mut scale = self.kscale;
        for i in 0..nf {
            scale = scale.max(w2 * self.mff[i]);
        }
        let tiny = 1e-14 * scale;
        let mut perm: Vec<usize> = (0..nf).collect();
        for col in 0..nf {
            let (p, pmax) = (col..nf)
                .map(|r| (r, math::norm(a[r * cols + col])))
                .fold((col, -1.0), |b, x| if x.1 > b.1 { x } else { b });
            if pmax.is_nan() || pmax <= tiny {
                return Err(FrfError::Singular {
                    frequency_hz: f_hz,
                    node: self.names[self.free[perm[col]]].clone(),
                    pivot: pmax,
                });
            }
            if p != col {
                for j in 0..cols {
                    a.swap(p * cols + j, col * cols + j);
                }
                perm.swap(p, col);
            }
            let inv = a[col * cols + col].inv();
            for r in col + 1..nf {
                let f = a[r * cols + col] * inv;
                if f == c64::new(0.0, 0.0) {
                    continue;
                }
                for j in col + 1..cols {
                    let v = a[col * cols + j];
                    a[r * cols + j] -= f * v;
                }
            }
        }
        // Back substitution into the last column.
        for i in (0..nf).rev() {
            let mut s = a[i * cols + nf];
            for j in i + 1..nf {
                s -= a[i * cols + j] * a[j * cols + nf];
            }
            a[i * cols + nf] = s / a[i * cols + i];
        }
        for &d in &self.driven {
            out[d] = c64::new(1.0, 0.0);
        }
        for (i, &node) in self.free.iter().enumerate() {
            out[node] = a[i * cols + nf];
        }
        Ok(())
    }

    /// K_ff must be nonsingular: every free node needs a spring path to a driven node.
    fn check_connected(&self) -> Result<(), FrfError> {
        let nf = self.free.len();
        let mut reached: Vec<bool> = vec![false; nf];
        let mut stack: Vec<usize> = (0..nf).filter(|&i| self.k1[i] != 0.0).collect();
        for &i in &stack {
            reached[i] = true;
        }
        while let Some(i) = stack.pop() {
            for j in 0..nf {
                if !reached[j] && self.kff[i * nf + j] != 0.0 {
                    reached[j] = true;
                    stack.push(j);
                }
            }
        }
        match reached.iter().position(|r| !r) {
            Some(i) => Err(FrfError::Unconnected {
                node: self.names[self.free[i]].clone(),
            }),
            None => Ok(()),
        }
    }
}
