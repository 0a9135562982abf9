//! Experimental modal identification: from drive-referenced FRFs to modes (frequency, damping
//! ratio, complex shape per channel).
//!
//! The data flow is one file per verb: [`lscf`] (the least-squares complex-frequency estimator:
//! a common-denominator rational fit of all FRFs, poles at every model order) →
//! [`stabilization`](mod@stabilization) (the stabilization diagram over model orders and the automatic selection of
//! stable poles) → [`residues`] (least-squares frequency-domain residues, i.e. the mode shapes,
//! with lower and upper residuals; FRF synthesis) and, for comparison, [`circle`] (the
//! Kennedy–Pancu circle fit per mode and channel, as the thesis suggests); [`refine`] refines the
//! selected poles by output-error least squares. [`identify()`] runs the chain; [`mac`] compares
//! shapes; [`crate::frf::synthetic`] makes drive-referenced test data of a model.
//!
//! # Conventions
//!
//! * e^{+iωt}; s = iω. A mode is a pole λ_r (rad/s, Im λ_r > 0) and its conjugate; its natural
//!   frequency is f_r = |λ_r|/2π in Hz and its damping ratio ζ_r = −Re λ_r/|λ_r|.
//! * FRFs H = response / reference in SI per unit of the reference (per N, per m/s² of the
//!   drive, per V, per A); frequency in Hz at every public boundary. Every FRF of one data set
//!   shares one frequency axis (strictly increasing, positive).
//! * The modal model of FRF o is
//!   H_o(s) = Σ_r [R_or/(s − λ_r) + R̄_or/(s − λ̄_r)] + L_o·ℓ(s) + U_o·u(s),
//!   with real lower and upper residuals L_o, U_o whose basis depends on what the response is
//!   ([`ResponseKind::residual_basis`]): displacement ℓ = 1/s², u = 1; velocity ℓ = 1/s, u = s;
//!   acceleration ℓ = 1, u = s². (Out-of-band modes above the band look like a stiffness line,
//!   below it like a mass line, each carried to the response's derivative.)
//! * The complex shape of a mode is its residue vector over the FRFs, in data order; the
//!   reported [`IdentifiedMode::shape`] is that vector scaled so its largest entry is 1.
//! * Drive-referenced data only: the poles of an FRF are those of the system as driven. A
//!   transmissibility relative to a response channel has the reference's zeros as poles and
//!   must not be given here (the reader in [`crate::io::modalfrf`] refuses it).

pub mod circle;
pub mod data;
pub mod identify;
pub mod lscf;
pub mod refine;
pub mod residues;
pub mod stabilization;

pub use circle::{CircleFit, CircleMode, circle_fit};
pub use data::{FrfChannel, FrfData, IdentError, ResponseKind, label, mac, mac_matrix};
pub use identify::{IdentParams, Identification, IdentifiedMode, RefineReport, identify};
pub use lscf::{Lscf, LscfPole, Weighting};
pub use refine::RefineParams;
pub use residues::{ModalFit, fit_residues};
pub use stabilization::{
    PoleStatus, StabilityCriteria, Stabilization, StabilizationOrder, StabilizedPole, select_poles,
    stabilization,
};
