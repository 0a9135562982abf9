//! The test engineer's contract (issue #22): exit codes.
//!
//! `run` exits 0 when the test completed and 3 when it aborted (outputs written, the summary
//! saying why); bad input stays 2 with nothing written.

mod common;

use common::{file_count, slipsim, temp_dir};

/// An open-loop test on the ideal shaker holds the reference drive while the structure
/// amplifies it: the control reads 8.6 Grms against 1.41 and the shaker force's 3σ passes its
/// 11,000 lbf sine rating in loop 32 (25.6 s). Exit 3, every output written.
#[test]
fn aborted_run_exits_3_with_its_outputs() {
    let dir = temp_dir("contract_abort");
    let out = dir.join("run");
    let o = slipsim(&[
        "run",
        "--open-loop",
        "--shaker",
        "ideal",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("aborted") && err.contains("force"), "{err}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "aborted");
    assert!(out.join("loops.csv").exists() && out.join("spectra.csv").exists());
}

/// The default test completes: exit 0.
#[test]
fn completed_run_exits_0() {
    let dir = temp_dir("contract_complete");
    let out = dir.join("run");
    let o = slipsim(&[
        "run",
        "-q",
        "--duration",
        "40s",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "complete");
}

/// Bad input: exit 2, nothing written.
#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = temp_dir("contract_bad");
    let out = dir.join("run");
    let o = slipsim(&[
        "run",
        "--control",
        "Z9",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!out.exists() || file_count(&out) == 0);
}
