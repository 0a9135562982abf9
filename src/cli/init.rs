//! `slipsim init`: write the embedded default test description to a file (or stdout), with every
//! section a user edits written out and commented (issue #22 item 6): the model of the embedded
//! default (nodes, connections, driven nodes, channels, pin joint, test-mass defaults), then a
//! commented test-mass example, `[shaker]` and `[shaker.amplifier]`, `[test]` with
//! `[test.drive_filter]` and `[test.limits]`, each key with its meaning, unit, default and source
//! in the thesis. The file parses back into exactly the embedded default's model and test.

use std::path::PathBuf;

use super::error::{CliResult, bad_msg, failed_msg};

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

/// The documented sections that follow the model (`assets/init-sections.toml`).
const INIT_SECTIONS: &str = include_str!("../../assets/init-sections.toml");

/// Where the embedded default's own `[shaker]` part begins; `init` writes its documented
/// version instead.
const SHAKER_MARKER: &str = "# The shaker: Table 4.1";

/// The text `init` writes: the embedded default up to its `[shaker]`, with the channels and the
/// pin joint explained key by key, then [`INIT_SECTIONS`].
///
/// # Panics
/// If the embedded default lost its shaker comment (a programmer error, caught by
/// `tests/init_file.rs`).
pub fn init_text() -> String {
    let base = slipsim::model::DEFAULT_TOML;
    let cut = base
        .find(SHAKER_MARKER)
        .expect("the embedded default has its [shaker] section");
    let model = base[..cut]
        .replacen(
            "# The 17 accelerometers of Figure 4-9: channel name -> node.",
            "# The 17 accelerometers of Figure 4-9. Each [[channel]]: name, the label results are keyed\n\
             # by (--control, [test] control, CSV columns); node, the node whose x acceleration it reads.",
            1,
        )
        .replacen(
            "# The fixture-driver bar pin joint (5.2.2): scaled by --pin-scale, made nonlinear by --joint.",
            "# The fixture-driver bar pin joint (5.2.2): connections, the listed connections (node pairs\n\
             # of `connection` above, Table 5.10's k_EC, k_FD, k_ED, k_FC) that --pin-scale scales\n\
             # (0.8 and 1.2 in 6.6) and --joint slide-bang makes nonlinear (Fig. 5-9).",
            1,
        )
        .replacen(
            "# The thesis does not give their damping; slipsim uses c_85.",
            "# The thesis does not give their damping; slipsim uses c_85. [defaults]: test_mass_k, N/m\n\
             # (k_85 of Table 5.10), and test_mass_c, kg/s (c_85 of Table 5.11), for a test mass\n\
             # without its own k or c.",
            1,
        );
    format!("{model}{INIT_SECTIONS}")
}

/// Run `slipsim init`.
pub fn run(args: &InitArgs) -> CliResult {
    let text = init_text();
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
            slipsim::io::write_atomic(p, text.as_bytes())
                .map_err(|e| failed_msg(format!("writing {}: {e}", p.display())))?;
            crate::errln!("wrote {}", p.display());
            Ok(())
        }
    }
}
