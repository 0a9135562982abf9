//! Undamped modes of an assembly with an FE table (the hybrid, [`crate::model::hybrid`]) on its
//! reduced coordinates, with what says where each mode lives: the share of its kinetic energy
//! in the lumped nodes, the shares of the table's translations in x, y, z, and its symmetry
//! about the table's centre line.
//!
//! # Conventions
//!
//! The reduced system's mass matrix is diagonal, so the modes are those of M^-½ K M^-½ (the
//! stiffness symmetrized), over every DOF (`free`) or with the driven nodes held (`fixed`);
//! shapes mass-normalized, kg^-½, in the eigensolver's sign. Shares are fractions (0–1). The
//! symmetry is Σ v·v̄ / Σ v·v over the mesh's translations, v̄ the mirror image about
//! y = width/2 (v_y negated): +1 symmetric, −1 antisymmetric. Frequencies in Hz; a negative
//! eigenvalue (an unstable assembly, refused by [`Assembly::check_stable`]) shows as 0 Hz.

use std::collections::BTreeMap;

use super::solve::Boundary;
use crate::fe::assemble::FIXED;
use crate::model::{Assembly, DriveKind};

/// One mode of the hybrid.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TableMode {
    /// 1-based index in ascending frequency.
    pub index: usize,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Share of the mode's kinetic energy in the lumped nodes.
    pub lumped_share: f64,
    /// Shares of Σ d² of the table's translations in x, y, z.
    pub table_uvw: [f64; 3],
    /// Symmetry about the table's centre line y = width/2: +1 symmetric, −1 antisymmetric.
    pub symmetry: f64,
    /// Displacement at every channel (mass-normalized mode).
    pub shape: BTreeMap<String, f64>,
}

/// Why the modes could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum TableModesError {
    /// The assembly has no FE table.
    #[error("the assembly has no FE table")]
    NoTable,
    /// The table's reduction failed.
    #[error("reducing the table: {0}")]
    Reduction(#[from] crate::fe::eigen::EigenError),
    /// The eigenvalue problem failed.
    #[error("eigen: {0}")]
    Eigen(String),
}

impl TableModesError {
    /// Whether it is a numerical failure.
    pub fn is_numerical(&self) -> bool {
        match self {
            TableModesError::NoTable => false,
            TableModesError::Reduction(e) => e.is_numerical(),
            TableModesError::Eigen(_) => true,
        }
    }
}

/// The lowest `count` modes of the hybrid `asm` (its reduced system for the prescribed armature
/// acceleration) at `boundary` (see the module doc).
///
/// # Errors
/// An assembly without a table, a failed reduction or eigenvalue problem.
pub fn table_modes(
    asm: &Assembly,
    boundary: Boundary,
    count: usize,
) -> Result<Vec<TableMode>, TableModesError> {
    let h = asm.as_hybrid().ok_or(TableModesError::NoTable)?;
    let hs = asm
        .hybrid_system(DriveKind::Acceleration)?
        .ok_or(TableModesError::NoTable)?;
    let s = &hs.sys;
    let dofs: Vec<usize> = match boundary {
        Boundary::Free => (0..s.n()).collect(),
        Boundary::Fixed => s.free(),
    };
    let nf = dofs.len();
    let (a, sq) = s.mass_scaled_stiffness(&dofs);
    let evd =
        crate::linalg::symmetric_eigen(&a).map_err(|e| TableModesError::Eigen(e.to_string()))?;
    let o = hs.table_offset;
    let r = hs.reduced.len();
    let w = h.table.geometry.width;
    // Mirror of every mesh node about y = width/2.
    let mirror: Vec<usize> = h
        .mesh
        .nodes
        .iter()
        .map(|p| h.mesh.nearest(p[0], w - p[1]).0)
        .collect();
    let mut out = Vec::new();
    for m in 0..count.min(nf) {
        let lam = evd.values[m];
        let mut phi = vec![0.0; s.n()];
        for (i, &d) in dofs.iter().enumerate() {
            phi[d] = evd.vectors[(i, m)] / sq[i];
        }
        let lumped: f64 = (0..o).map(|i| s.masses[i] * phi[i] * phi[i]).sum();
        let qt = &phi[o..o + r];
        let table_e: f64 = qt.iter().map(|v| v * v).sum();
        let mut d = vec![0.0; h.asm.k.n];
        for (j, &qj) in qt.iter().enumerate() {
            for (x, b) in d.iter_mut().zip(hs.reduced.basis.col_as_slice(j)) {
                *x += qj * b;
            }
        }
        let comp = |n: usize, c: usize| {
            let f = h.asm.dofs.free[n][c];
            if f == FIXED { 0.0 } else { d[f] }
        };
        let mut uvw = [0.0; 3];
        let (mut num, mut den) = (0.0, 0.0);
        for n in 0..h.mesh.nodes.len() {
            let v = [comp(n, 0), comp(n, 1), comp(n, 2)];
            let mv = [comp(mirror[n], 0), -comp(mirror[n], 1), comp(mirror[n], 2)];
            for c in 0..3 {
                uvw[c] += v[c] * v[c];
                num += v[c] * mv[c];
                den += v[c] * v[c];
            }
        }
        let tot: f64 = uvw.iter().sum();
        if tot > 0.0 {
            uvw.iter_mut().for_each(|x| *x /= tot);
        }
        let shape = hs
            .channels
            .iter()
            .map(|(n, ob)| (n.clone(), ob.accel.iter().map(|&(i, wt)| wt * phi[i]).sum()))
            .collect();
        out.push(TableMode {
            index: m + 1,
            frequency_hz: lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
            lumped_share: lumped / (lumped + table_e),
            table_uvw: uvw,
            symmetry: if den > 0.0 { num / den } else { 0.0 },
            shape,
        });
    }
    Ok(out)
}
