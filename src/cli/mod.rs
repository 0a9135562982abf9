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
//! Command files do not import each other, nor this file. What several share lives in the
//! shared modules: [`error`] (the error and its exit codes), [`common`] (the model file and its variants, the shaker, the test's flags, frequency ranges
//! with units, the output checks, the flag enums mirroring library types), [`bounds`] (work
//! limits), [`measured`] (measured transfer functions), [`page`] and [`out`]. `modes` on a
//! plate-only file is its child module ([`modes::plate`]).

pub mod advise;
pub mod analyze;
pub mod calibrate;
pub mod correlate;
pub mod error;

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
