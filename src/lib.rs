//! slipsim: virtual random-vibration testing of shaker–slip-table assemblies.
//!
//! The physics follows E. T. Smith, *Slip Table Dynamic Behavior* (MIT, 1994): a lumped-mass,
//! x-only model of the shaker + slip table built from plate elements, its modes, its frequency
//! response, an explicit time simulation and a closed-loop random-vibration controller.
//!
//! Modules follow the data flow: [`units`] → [`model`] → [`modal`] → … SI units everywhere inside.
//! [`math`] and [`linalg`] lie under all of them: the elementary functions and FFTs, and the
//! dense decompositions of the lumped path, written to give the same bits on every CPU (with
//! [`simd`], the one dispatch of the vector kernels).
//! [`fe`] is the continuous table of issue #21 (a layered MITC4 shell mesh of the slip table with
//! a sparse eigensolver), read from a file's `[table]`; the default model stays the thesis's.
//!
//! ```
//! use slipsim::model::Model;
//! use slipsim::modal::{modes, Boundary};
//!
//! let model = Model::los_alamos(); // the embedded default (thesis Tables 5.2, 5.10, 5.11)
//! let r = modes(&model, Boundary::Free).unwrap();
//! let first = r.modes.iter().find(|m| !m.rigid).unwrap();
//! assert!((first.frequency_hz - 835.0).abs() < 1.7); // thesis §6.3: 835 Hz
//! ```
#![warn(missing_docs)]

pub mod cli;
pub mod control;
pub mod dsp;
pub mod fe;
pub mod frf;
pub mod io;
pub mod linalg;
pub mod math;
pub mod modal;
pub mod model;
pub mod report;
pub mod sim;
pub mod simd;
pub mod study;
pub mod units;
