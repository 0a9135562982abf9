//! Helpers shared by the integration tests: the one tolerance helper, temporary directories and
//! running the binary.
#![allow(dead_code)] // each test file uses a different subset of these helpers

use std::path::PathBuf;
use std::process::{Command, Output};

/// |found − expected| ≤ abs + rel·|expected|.
pub fn close(found: f64, expected: f64, abs: f64, rel: f64) -> bool {
    (found - expected).abs() <= abs + rel * expected.abs()
}

/// Assert `close`, saying which case and what was expected and found.
#[track_caller]
pub fn assert_close(case: &str, found: f64, expected: f64, abs: f64, rel: f64) {
    assert!(
        close(found, expected, abs, rel),
        "{case}: expected {expected:.10e}, found {found:.10e} (abs {abs:e}, rel {rel:e})"
    );
}

/// A fresh, empty directory under the system temp dir, unique per test name.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slipsim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the slipsim binary.
pub fn slipsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slipsim"))
        .args(args)
        .output()
        .expect("run slipsim")
}

/// Files in a directory (recursively counted), for "nothing written" checks.
pub fn file_count(dir: &std::path::Path) -> usize {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return 0;
    };
    rd.flatten()
        .map(|e| {
            if e.path().is_dir() {
                file_count(&e.path())
            } else {
                1
            }
        })
        .sum()
}

/// A record's text as the golden files hold it: shortest round-trip numbers, so equal text is
/// equal bits.
pub fn record_text(v: &serde_json::Value) -> String {
    serde_json::to_string(v).unwrap()
}

/// One SHA-256 (hex) per top-level field of `v` (the whole value under `name` when it is not
/// an object), keyed `name.field`: the digests of the same-bits goldens.
pub fn field_digests(name: &str, v: &serde_json::Value) -> Vec<(String, String)> {
    use sha2::{Digest, Sha256};
    let hex = |v: &serde_json::Value| -> String {
        Sha256::digest(record_text(v).as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    };
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .map(|(k, f)| (format!("{name}.{k}"), hex(f)))
            .collect(),
        other => vec![(name.to_string(), hex(other))],
    }
}

/// The fields of `want` (a digest map) that `got` lacks or differs in.
pub fn differing_digests(
    want: &std::collections::BTreeMap<String, String>,
    got: &std::collections::BTreeMap<String, String>,
) -> Vec<String> {
    want.iter()
        .filter(|(k, v)| got.get(*k) != Some(v))
        .map(|(k, _)| k.clone())
        .collect()
}
