//! Frequency response of the base-driven assembly (thesis Eqs 2.116–2.119, §6.2–6.6): the steady
//! state of every node for a prescribed acceleration of the driven nodes, the transfer functions
//! of every channel relative to the control channel, their notches (anti-resonances), and the
//! drive demand and shaker force the controller and advisor need.
//!
//! # Conventions
//!
//! * Harmonic time dependence e^{+iωt}; ω = 2πf, frequency **in Hz** at every public boundary.
//! * Base drive: every driven node (A and B in the default) moves with one prescribed
//!   acceleration a (the thesis drives them equally, §5.4.1). With free DOFs f and driven DOFs d,
//!   the free accelerations per unit a are
//!   Ẍ_f / a = −(K_ff + iωC_ff − ω²M_ff)⁻¹ (K_fd + iωC_fd)·1,
//!   which tends to 1 as ω → 0 (rigid-body motion, since K·1 = 0). Driven nodes have Ẍ = 1.
//! * Transfer functions are acceleration ratios to the control channel c:
//!   H_p = Ẍ_p / Ẍ_c (dimensionless, complex); |H_c| = 1. The drive demand is Ẍ_A / Ẍ_c = 1 / Ẍ_c.
//! * Shaker force: the force the shaker puts into the driven nodes, which is the total rate of
//!   momentum, F = Σ_i m_i Ẍ_i over all nodes (the armature reaction plus the armature mass ×
//!   acceleration; the armature's 43.2 kg of Table 5.1 is already distributed over the model's
//!   shaker nodes). Per unit base acceleration it is in N/(m/s²) = kg; per unit control
//!   acceleration divide by Ẍ_c. In lbf per g the same number is kg / [`crate::units::LB`].
//! * Phases in degrees in (−180, 180]; magnitudes plain ratios; notch depths in dB (20·log10 of an
//!   amplitude ratio).
//!
//! # Methods
//!
//! [`FrfSolver`] is built once per model ("plan once, run many"). Its fast path is modal
//! superposition with the damped complex modes of the free DOFs ([`modal_sum`]), computed once
//! with faer and validated against the direct solve when the plan is built; if that check fails
//! (defective or badly conditioned modes) the solver falls back to the direct complex LU solve
//! ([`solve`]) at every line. [`naive`] is the slow, obviously correct twin used in tests: a
//! dense Gauss–Jordan inverse of the full dynamic stiffness. [`hybrid`] gives the channels of the
//! hybrid FE-table model (issue #21) and its slow twin with every DOF of the table.
//!
//! # Files
//!
//! No file of this folder imports another that imports it, except [`solve`] and [`modal_sum`],
//! which are one algorithm: the solver's fast path is the modal sum, which is built from the
//! solver's matrices and validated against its direct solve.

pub mod error;
pub mod hybrid;
pub mod modal_sum;
pub mod naive;
pub mod notch;
pub mod responder;
pub mod solve;
pub mod synthetic;
pub mod system;
pub mod transfer;

pub use error::FrfError;

pub use faer::c64;

pub use notch::{ChannelNotches, Notch, NotchParams, channel_notches, first_notches, notches};
pub use solve::{FrfSolver, Method};
pub use system::SystemFrf;
pub use transfer::{Band, ChannelFrf, Frf, transfer_functions};
