//! The operator's stop button: one process-wide flag that an interrupt (Ctrl-C, set by the
//! `slipsim` binary's SIGINT handler) raises and the long loops read between steps: the
//! controller's loop and pre-test ([`super::run_test`]: the run ends with
//! [`super::Status::Interrupted`] and keeps what it measured), and `simulate`'s blocks.
//!
//! Conventions: the flag only ever goes from lowered to raised within a process (nothing in
//! the library lowers it); reading it is a relaxed atomic load, cheap enough for once per loop
//! or block. The library never raises it itself.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Raise the flag: the running loops stop at their next check.
pub fn request() {
    STOP.store(true, Ordering::Relaxed);
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    STOP.load(Ordering::Relaxed)
}
