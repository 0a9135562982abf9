//! The flags of `slipsim modes`, for the lumped or hybrid model and for a plate-only file.

use crate::cli::common::{BoundaryArg, ModelArgs};

/// Arguments of `slipsim modes`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModesArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    /// `free`: shaker unconstrained (thesis §5.3); `fixed`: driven nodes held still.
    #[arg(long, value_enum, default_value = "free")]
    pub boundary: BoundaryArg,
    /// JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// FE table model (a file with only a `[table]`): how many of the lowest modes. Default 20.
    #[arg(long, value_name = "N")]
    pub count: Option<usize>,
    /// FE table model, with `--json`: shapes at the named `points` only, or at `all` DOF.
    #[arg(long, value_enum, default_value = "points")]
    pub shapes: Shapes,
}

/// Which shapes `--json` carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Shapes {
    /// At the named points only.
    Points,
    /// At every DOF of the mesh.
    All,
}
