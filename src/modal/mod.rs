//! Undamped modal analysis (thesis §5.3): natural frequencies and mass-normalized mode shapes of
//! M ẍ + K x = 0.
//!
//! Conventions. Frequencies in Hz, ascending. Mode shapes are mass-normalized (Φᵀ M Φ = I, units
//! kg^-1/2) with the sign chosen so that the largest component is positive. `free` keeps every
//! node (the thesis's Matlab model: one rigid-body mode at 0 Hz); `fixed` removes the driven
//! nodes (shaker held still). The problem is solved as the symmetric standard problem
//! M^-1/2 K M^-1/2 y = λ y with [`crate::linalg::symmetric_eigen`] ([`solve`]); [`jacobi`] is the slow, obviously correct twin.
//!
//! Damped complex modes of the base-driven system in pole–residue form live in [`driven`];
//! identification of modes from measured drive-referenced FRFs (LSCF, stabilization, LSFD
//! residues, circle fit) in [`ident`].

pub mod drive_path;
pub mod driven;
pub mod ident;
pub mod jacobi;
pub mod solve;
pub mod state;
pub mod table;

pub use solve::{Boundary, ModalResult, Mode, modes};
pub use state::scaled_state_matrix;
