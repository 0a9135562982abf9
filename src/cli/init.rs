//! `slipsim init`: write the embedded default test description to a file (or stdout).

use std::path::PathBuf;

use super::{CliResult, bad_msg, failed_msg};

/// Arguments of `slipsim init`.
#[derive(Debug, Clone, clap::Args)]
pub struct InitArgs {
    /// Where to write the file; stdout if not given.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// Run `slipsim init`.
pub fn run(args: &InitArgs) -> CliResult {
    let text = crate::model::DEFAULT_TOML;
    match &args.out {
        None => {
            crate::out!("{text}");
            Ok(())
        }
        Some(p) => {
            if p.exists() && !args.force {
                return Err(bad_msg(format!(
                    "{} exists; pass --force to overwrite",
                    p.display()
                )));
            }
            crate::io::write_atomic(p, text.as_bytes())
                .map_err(|e| failed_msg(format!("writing {}: {e}", p.display())))?;
            crate::errln!("wrote {}", p.display());
            Ok(())
        }
    }
}
