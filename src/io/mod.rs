//! Input and output: files in and out of slipsim (CSV, JSON, UFF58), and atomic writes. Every
//! CSV file a command writes is an [`table::Table`], written by its one writer.
//! Numerics never import this module.

pub mod atomic;
pub mod timecsv;
pub mod uff55;

pub use atomic::write_atomic;

pub mod frfcsv;
pub mod frfuff;
pub mod modalfrf;
pub mod table;
pub mod uff58;
