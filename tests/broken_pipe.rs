//! Writing to a closed pipe (issue #22, item 5): `slipsim modes | head -1` ends quietly with
//! status 0; no command panics on I/O.
//!
//! Each case spawns the binary with its stdout a pipe whose read end is closed before the
//! command writes (it has a model to build first), as `head` does after its first line.

use std::process::{Command, Stdio};

/// Run `args` with stdout a pipe closed at once; return (exit code, stderr).
fn with_closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_slipsim"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn slipsim");
    drop(child.stdout.take()); // the reader goes away before the first line
    let o = child.wait_with_output().expect("wait for slipsim");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn listing_commands_end_quietly_on_a_closed_pipe() {
    for args in [
        &["modes"][..],
        &["modes", "--json"],
        &["model"],
        &["frf"],
        &["mesh", "examples/kimball-table.toml"],
        &["init"],
    ] {
        let (code, err) = with_closed_stdout(args);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: stderr {err}"
        );
        assert_eq!(code, Some(0), "{args:?}: stderr {err}");
    }
}

/// A command that writes files keeps its own result when stdout is closed: `simulate` still
/// writes its outputs and exits 0.
#[test]
fn a_closed_stdout_does_not_stop_a_writer() {
    let dir = std::env::temp_dir().join(format!("slipsim-test-{}-pipe-sim", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, err) = with_closed_stdout(&[
        "simulate",
        "--duration",
        "0.05s",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!err.contains("panicked"), "stderr {err}");
    assert_eq!(code, Some(0), "stderr {err}");
    assert!(dir.join("time.csv").exists());
}
