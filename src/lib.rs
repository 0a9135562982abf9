//! slipsim: virtual random-vibration testing of shaker–slip-table assemblies.
//!
//! The physics follows E. T. Smith, *Slip Table Dynamic Behavior* (MIT, 1994): a lumped-mass,
//! x-only model of the shaker + slip table built from plate elements, its modes, its frequency
//! response, an explicit time simulation and a closed-loop random-vibration controller.
//!
//! Modules follow the data flow: [`units`] → [`model`] → [`modal`] → … SI units everywhere inside.
#![warn(missing_docs)]

pub mod cli;
pub mod io;
pub mod units;
