//! Supports of the table (issue #21, priority B): the oil film it floats on and the
//! hydrostatic bearings that guide it.
//!
//! The thesis (§1.1) describes the film as giving "minimal shearing restraint but immense
//! stiffness normal to the surface, uniformly over the complete horizontal area", and the
//! bearings as three rings along the length of the plate riding on a rod in the granite,
//! restraining y and z. It gives no numbers, so the normal stiffness and damping of the film,
//! its thickness and the bearing stiffnesses are inputs without defaults. The one default is
//! the oil's viscosity, [`ISO_VG32_VISCOSITY`].
//!
//! - **Oil film**, per unit area of the table's underside: a normal (z) stiffness k_f (N/m³) and
//!   damping c_f (N·s/m³), added consistently (k_f ∫ Nₐ N_b dA on w), and the in-plane viscous
//!   shear of a Couette film, c_s = μ / h_f (N·s/m³) on u and v, so that a rigid in-plane
//!   translation of the whole table meets the damping μ·A/h_f. The film acts at the bottom face;
//!   the lever arm to the neutral plane (u at the bottom = u₀ − z₀ θy) is neglected in the
//!   damping (stated simplification: the shear damping is small by design).
//! - **Bearings**: point springs and dampers in y and z at (x, y), spread to the four nodes of
//!   the element holding the point by its bilinear weights (K += k w wᵀ).
//!
//! The film adds no in-plane stiffness: on its film and bearings the table keeps one rigid-body
//! mode, the x translation the shaker drives.

use super::assemble::{Assembled, Csc, FIXED};
use super::mesh::Mesh;
use super::shell;

/// Dynamic viscosity of an ISO VG 32 hydraulic oil at 40 °C, Pa·s: the grade's kinematic
/// viscosity, 32 mm²/s (ISO 3448), times a typical density of 860 kg/m³.
pub const ISO_VG32_VISCOSITY: f64 = 32e-6 * 860.0;

/// The oil film. SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OilFilm {
    /// Normal (z) stiffness per unit area, N/m³. No default (the thesis gives none).
    pub stiffness: f64,
    /// Normal (z) damping per unit area, N·s/m³. Default 0.
    pub damping: f64,
    /// Dynamic viscosity, Pa·s. Default [`ISO_VG32_VISCOSITY`].
    pub viscosity: f64,
    /// Film thickness, m. No default.
    pub thickness: f64,
}

impl OilFilm {
    /// In-plane viscous shear damping per unit area, μ / h_f, N·s/m³.
    pub fn shear_damping(&self) -> f64 {
        self.viscosity / self.thickness
    }
}

/// A hydrostatic bearing: springs and dampers in y and z at a point. SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Bearing {
    /// Label.
    pub name: String,
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Stiffness in y, N/m.
    pub ky: f64,
    /// Stiffness in z, N/m.
    pub kz: f64,
    /// Damping in y, kg/s. Default 0.
    pub cy: f64,
    /// Damping in z, kg/s. Default 0.
    pub cz: f64,
}

/// All supports of a table. The default is none: the free plate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Supports {
    /// The oil film, if modelled.
    pub oil_film: Option<OilFilm>,
    /// The bearings.
    pub bearings: Vec<Bearing>,
}

impl Supports {
    /// True when there is nothing to add.
    pub fn is_empty(&self) -> bool {
        self.oil_film.is_none() && self.bearings.is_empty()
    }
}

/// Why the supports cannot be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SupportError {
    /// A bearing in a cut-out (no element holds it).
    #[error("bearing `{0}` lies where there is no table")]
    BearingOffTable(String),
}

fn add_dof(a: &mut Csc, dofs: &Assembled, ni: usize, ci: usize, nj: usize, cj: usize, v: f64) {
    let (i, j) = (dofs.dofs.free[ni][ci], dofs.dofs.free[nj][cj]);
    if i == FIXED || j == FIXED {
        return;
    }
    a.add(i, j, v);
}

/// Add the supports to an assembled table: stiffness into K, damping into C.
pub fn apply(asm: &mut Assembled, mesh: &Mesh, s: &Supports) -> Result<(), SupportError> {
    let mut k = std::mem::replace(&mut asm.k, Csc::empty());
    let mut c = std::mem::replace(&mut asm.c, Csc::empty());
    if let Some(f) = &s.oil_film {
        let cs = f.shear_damping();
        for e in &mesh.elements {
            let xy: [[f64; 2]; 4] = std::array::from_fn(|a| mesh.nodes[e[a]]);
            let nn = shell::shape_products(&xy);
            for a in 0..4 {
                for b in 0..4 {
                    let (na, nb, w) = (e[a], e[b], nn[a][b]);
                    add_dof(&mut k, asm, na, 2, nb, 2, f.stiffness * w);
                    add_dof(&mut c, asm, na, 2, nb, 2, f.damping * w);
                    add_dof(&mut c, asm, na, 0, nb, 0, cs * w);
                    add_dof(&mut c, asm, na, 1, nb, 1, cs * w);
                }
            }
        }
    }
    for b in &s.bearings {
        let (_, wts) = mesh
            .locate(b.x, b.y)
            .ok_or_else(|| SupportError::BearingOffTable(b.name.clone()))?;
        for &(na, wa) in &wts {
            for &(nb, wb) in &wts {
                let w = wa * wb;
                add_dof(&mut k, asm, na, 1, nb, 1, b.ky * w);
                add_dof(&mut k, asm, na, 2, nb, 2, b.kz * w);
                add_dof(&mut c, asm, na, 1, nb, 1, b.cy * w);
                add_dof(&mut c, asm, na, 2, nb, 2, b.cz * w);
            }
        }
    }
    asm.k = k;
    asm.c = c;
    Ok(())
}
