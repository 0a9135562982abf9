//! The `slipsim` binary's command-line runners (modules of the binary, not of the library):
//! one file per subcommand. Each runner takes its clap `Args` struct,
//! validates all input first, computes, and only then writes files (atomically, via
//! [`slipsim::io::write_atomic`]). Errors are split into bad input (exit code 2, rendered with
//! miette and the file snippet where there is one), failures (exit code 1), for `run` a test
//! that aborted (exit code 3, after its outputs are written) and for `spec` a test that exceeds
//! a rating of the rig (exit code 3, after it printed the check), numerical failures of the
//! library (exit code 4: classified by the library's error kinds, `is_numerical`, never by the
//! message) and an interrupt (Ctrl-C: exit code 130, after `run` wrote what it measured).
//!
//! Command files do not import each other. What several share lives in the shared modules:
//! [`common`] (the model file and its variants, the shaker, the test's flags, frequency ranges
//! with units, the output checks, the flag enums mirroring library types), [`bounds`] (work
//! limits), [`measured`] (measured transfer functions), [`page`] and [`out`]. `modes` on a
//! plate-only file is its child module ([`modes::plate`]).

pub mod advise;
pub mod analyze;
pub mod calibrate;
pub mod correlate;

use std::process::ExitCode;

/// An error from a subcommand, classified for the exit code.
#[derive(Debug)]
pub enum CliError {
    /// The user's input is wrong (file, flag, value): exit code 2, nothing written.
    BadInput(miette::Report),
    /// The computation failed (numerical trouble, I/O): exit code 1.
    Failed(miette::Report),
    /// `run`: the test ran and stopped short (aborted on a tolerance or a rig limit, the
    /// pre-test included), its outputs written; `spec`: the test exceeds a rating of the rig at
    /// full level, the check printed: exit code 3.
    Stopped(miette::Report),
    /// The computation failed numerically (step-size underflow, a singular system, divergence,
    /// non-finite results): exit code 4.
    Numerical(miette::Report),
    /// Interrupted (SIGINT, Ctrl-C); `run` has written what it measured so far: exit code 130.
    Interrupted(miette::Report),
}

impl CliError {
    /// Exit code for this error: 2 for bad input, 3 for a test that stopped short, 4 for a
    /// numerical failure, 130 for an interrupt, 1 otherwise.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            CliError::BadInput(_) => ExitCode::from(2),
            CliError::Failed(_) => ExitCode::from(1),
            CliError::Stopped(_) => ExitCode::from(3),
            CliError::Numerical(_) => ExitCode::from(4),
            CliError::Interrupted(_) => ExitCode::from(130),
        }
    }
    /// The report to print.
    pub fn report(&self) -> &miette::Report {
        match self {
            CliError::BadInput(r)
            | CliError::Failed(r)
            | CliError::Stopped(r)
            | CliError::Numerical(r)
            | CliError::Interrupted(r) => r,
        }
    }
}

/// Wrap anything diagnostic as bad input (exit 2).
pub fn bad<E: Into<miette::Report>>(e: E) -> CliError {
    CliError::BadInput(e.into())
}

/// Bad input from a plain message.
pub fn bad_msg(msg: impl std::fmt::Display) -> CliError {
    CliError::BadInput(miette::miette!("{msg}"))
}

/// Wrap anything diagnostic as a failure (exit 1).
pub fn failed<E: Into<miette::Report>>(e: E) -> CliError {
    CliError::Failed(e.into())
}

/// Failure from a plain message.
pub fn failed_msg(msg: impl std::fmt::Display) -> CliError {
    CliError::Failed(miette::miette!("{msg}"))
}

/// A failure of the computation: numerical (exit 4) when the library's error says so
/// (`is_numerical`), else a failure (exit 1).
pub fn computed(msg: impl std::fmt::Display, numerical: bool) -> CliError {
    let r = miette::miette!("{msg}");
    if numerical {
        CliError::Numerical(r.wrap_err("numerical failure (exit code 4)"))
    } else {
        CliError::Failed(r)
    }
}

/// Result of a subcommand runner.
pub type CliResult = Result<(), CliError>;

pub mod bounds;
pub mod common;
pub mod frf;
pub mod init;
pub mod measured;
pub mod mesh;
pub mod modalfit;
pub mod model;
pub mod modes;
pub mod out;
pub mod page;
pub mod run;
pub mod simulate;
pub mod spec;
pub mod study;
