//! The assembly model: test description → validated lumped-mass model → M, K, C.
//!
//! Conventions. One degree of freedom per node, the x displacement (the excitation axis), in
//! metres; nodes in file order, test masses appended. Connections follow the thesis's sign
//! convention (THESIS-NOTES.md): a listed spring k between i and j adds K_ii += k, K_jj += k,
//! K_ij −= k, K_ji −= k, and the same for dampers, so the "shear springs" of Tables 5.3–5.10 are
//! negative numbers. Plate elements contribute the x–x block of their plane-stress stiffness
//! ([`element`]) and split their mass equally to their corners. SI everywhere: kg, N/m, kg/s.
//!
//! A model is read in two stages ([`file`] mirrors the TOML with spans; [`build`] validates and
//! assembles), so every error can point at the item in the file. A `[table]` (the continuous
//! table of [`crate::fe`]) has its own stage 2 in [`table`]; a table linked to the lumped
//! shaker, fixture and driver bar is the hybrid model of [`hybrid`].

pub mod assembly;
pub mod build;
pub mod element;
pub mod file;
pub mod hybrid;
pub mod lumped;
pub mod read;
pub mod shaker;
pub mod system;
pub mod table;

pub use assembly::{Assembly, Probe, ProbeError};
pub use build::{ModelError, load_str};
pub use lumped::{
    Channel, Connection, ConnectionKind, DEFAULT_TOML, Dense, Model, Node, TestMass,
    load_path_order,
};
pub use shaker::{DriveKind, Shaker};
pub use system::LinearSystem;
