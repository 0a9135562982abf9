//! The subcommands' error, classified for the exit code (see [`super`]), and its constructors.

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
