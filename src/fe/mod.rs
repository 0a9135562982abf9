//! The continuous slip table (issue #21): a finite-element model of the table as a flat,
//! layered shell in x, y and z, built from its geometry, and a sparse eigensolver for its
//! lowest modes.
//!
//! The data flow is one file per verb: [`section`] (layers → membrane, coupling and bending
//! stiffness about the neutral plane), [`mesh`] (structured quadrilateral mesh of the plan
//! form, named points), [`shell`] (the MITC4 element: stiffness and mass), [`assemble`] (sparse
//! global K and M over the free DOFs), [`support`] (oil film and hydrostatic bearings into K and
//! C), [`eigen`] (shift-invert block Lanczos with faer's sparse Cholesky, and its slow dense
//! twin), [`reduce`] (the table's modes plus static residual vectors at the attachment line, for
//! the hybrid model of [`crate::model::hybrid`]).
//!
//! # Conventions
//!
//! - **SI inside**: m, kg, Pa, N/m, kg/m³; eigenvalues λ = ω² in rad²/s², frequencies in Hz at
//!   the boundary.
//! - **Axes**: x along the excitation (from the driver bar, x = 0, to the outboard edge),
//!   y across the table, z up, right-handed. The table occupies 0 ≤ x ≤ length,
//!   0 ≤ y ≤ width; its layers are listed bottom first and stacked upward from z = 0.
//! - **DOF order per node**: u, v, w (translations along x, y, z), θx, θy, θz (rotations about
//!   x, y, z, right-hand rule). Global DOF `6·node + component` before constraints; constrained
//!   DOFs are removed and [`assemble::DofMap`] maps both ways.
//! - **Kinematics** (Mindlin–Reissner): about the reference (neutral) plane z₀,
//!   u(z) = u₀ + (z − z₀)·θy, v(z) = v₀ − (z − z₀)·θx, w(z) = w₀. Curvatures κxx = ∂θy/∂x,
//!   κyy = −∂θx/∂y, κxy = ∂θy/∂y − ∂θx/∂x; transverse shear γxz = ∂w/∂x + θy,
//!   γyz = ∂w/∂y − θx.
//! - **Mode shapes** are mass-normalized (φᵀ M φ = 1), sign fixed so that the largest entry is
//!   positive.

pub mod assemble;
pub mod dof;
pub mod eigen;
pub mod mesh;
pub mod reduce;
pub mod section;
pub mod shell;
pub mod support;

pub use dof::{COMPONENTS, DOF_PER_NODE};
