//! Bounds (issue #22 item 4): work beyond the documented ceilings is refused before it starts
//! (exit 2, the estimate and `--allow-large` in the message, nothing written), and values in
//! the test file outside physical sense are errors naming the item and its line; unusual ones
//! are warnings. Each case failed before: `simulate --fs 1e12` aborted allocating 4.4 TB
//! (exit 134), `run --duration 1e300s` never returned, `frf --band 10:1e7` exited 1, and the
//! model values below gave 18 "rigid" modes (exit 0) or "singular at 10 Hz" without the value.

mod common;

use common::{file_count, slipsim, temp_dir};

/// stderr with miette's wrapping undone (box-drawing gutters dropped, whitespace collapsed).
fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr)
        .replace(['│', '×', '╭', '╰', '─', '┬', '·', '⚠'], " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The estimate in the message: "an estimated X GiB".
fn estimated_gib(err: &str) -> f64 {
    let tail = err.split("an estimated ").nth(1).expect("an estimate");
    tail.split_whitespace().next().unwrap().parse().unwrap()
}

/// 1e12 samples of the default's 17 channels: at least 17 × 8 bytes each, ≥ 1.27e6 GiB;
/// refused, nothing written.
#[test]
fn simulate_beyond_memory_ceiling_exits_2() {
    let dir = temp_dir("bounds_sim");
    let out = dir.join("sim");
    let o = slipsim(&[
        "simulate",
        "--fs",
        "1e12",
        "--duration",
        "1s",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--allow-large") && err.contains("--fs"),
        "{err}"
    );
    let gib = estimated_gib(&err);
    // Independent floor: the outputs alone (17 channels + force, f64).
    let floor = 1e12 * 18.0 * 8.0 / 1024f64.powi(3);
    assert!(
        gib >= floor && gib < 20.0 * floor,
        "{gib} GiB vs floor {floor}"
    );
    assert_eq!(file_count(&dir), 0);
}

/// Just inside the ceiling is accepted: 1 s at the default 8,192 Hz runs.
#[test]
fn simulate_inside_the_ceiling_runs() {
    let dir = temp_dir("bounds_sim_ok");
    let o = slipsim(&[
        "simulate",
        "--duration",
        "1s",
        "--out",
        dir.join("sim").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `--duration 1e300s` is beyond the 24 h test-time ceiling: exit 2 at once, the estimate of
/// loops in the message; `--duration 25h` too (just past it), `--allow-large` lifts it (not
/// run here: it would take hours).
#[test]
fn run_beyond_test_time_ceiling_exits_2() {
    let dir = temp_dir("bounds_run");
    let out = dir.join("run");
    for d in ["1e300s", "90000s"] {
        let t0 = std::time::Instant::now();
        let o = slipsim(&["run", "-q", "--duration", d, "--out", out.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{d}: {err}");
        assert!(
            err.contains("--duration") && err.contains("loops") && err.contains("--allow-large"),
            "{d}: {err}"
        );
        assert!(t0.elapsed().as_secs() < 60, "{d}: refused before any work");
        assert_eq!(file_count(&dir), 0, "{d}");
    }
}

/// `frf --band 10:1e7` reaches above the 100 kHz ceiling: exit 2 naming the band and the
/// limit; too many lines (1e6 ceiling) too; `--allow-large` lifts the line ceiling.
#[test]
fn frf_beyond_band_ceiling_exits_2() {
    let o = slipsim(&["frf", "--band", "10:1e7"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--band 10:1e7") && err.contains("1e5 Hz") && err.contains("--allow-large"),
        "{err}"
    );
    let o = slipsim(&["frf", "--band", "10:2000", "--df", "0.001"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("lines") && err.contains("1e6"), "{err}");
    let o = slipsim(&[
        "frf",
        "--band",
        "10:20",
        "--df",
        "0.00001",
        "--allow-large",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// The default file with one line changed.
fn variant(dir: &std::path::Path, name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let base = dir.join("base.toml");
    if !base.exists() {
        let o = slipsim(&["init", "--out", base.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let text = std::fs::read_to_string(&base).unwrap();
    assert!(text.contains(from), "the default file has `{from}`");
    let p = dir.join(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

/// The 1-based line of the first occurrence of `needle` in `path`.
fn line_of(path: &std::path::Path, needle: &str) -> usize {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .position(|l| l.contains(needle))
        .unwrap()
        + 1
}

/// Masses below 1 g or above 10⁶ kg, |k| above 1e14 N/m, dampers above 1e11 kg/s (and, in
/// `[shaker]`, an armature of 1 mg): exit 2 from `modes` (and from `frf`, which used to say
/// "singular"), the message naming the item and the file's line.
#[test]
fn values_outside_physical_sense_are_errors_with_their_line() {
    let dir = temp_dir("bounds_sense");
    let cases = [
        (
            "tiny.toml",
            "mass = \"11.7 kg\"",
            "mass = \"1e-30 kg\"",
            "mass of node `1`",
        ),
        (
            "huge.toml",
            "mass = \"11.7 kg\"",
            "mass = \"1e300 kg\"",
            "mass of node `1`",
        ),
        (
            "stiff.toml",
            r#"k = "8.1234e8 N/m", c = "2409.0 kg/s""#,
            r#"k = "1e308 N/m", c = "2409.0 kg/s""#,
            "stiffness of connection 4-1",
        ),
        (
            "damper.toml",
            r#"k = "8.1234e8 N/m", c = "2409.0 kg/s""#,
            r#"k = "8.1234e8 N/m", c = "1e12 kg/s""#,
            "damping of connection 4-1",
        ),
        (
            "armature.toml",
            "armature_mass = \"95 lb\"",
            "armature_mass = \"1e-6 kg\"",
            "shaker.armature_mass",
        ),
    ];
    for (name, from, to, item) in cases {
        let p = variant(&dir, name, from, to);
        let line = line_of(&p, to);
        for cmd in ["modes", "frf"] {
            let o = slipsim(&[cmd, p.to_str().unwrap()]);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{name} {cmd}: {err}");
            assert!(
                err.contains(item) && err.contains("physical sense"),
                "{name} {cmd}: {err}"
            );
            assert!(
                err.contains(&format!("{name}:{line}:")),
                "{name} {cmd}: the line {line}: {err}"
            );
        }
    }
}

/// Unusual but possible values are a warning with the line, and the command runs.
#[test]
fn unusual_values_are_warnings() {
    let dir = temp_dir("bounds_unusual");
    let p = variant(
        &dir,
        "stiff.toml",
        r#"k = "8.1234e8 N/m", c = "2409.0 kg/s""#,
        r#"k = "5e12 N/m", c = "2409.0 kg/s""#,
    );
    let line = line_of(&p, r#"k = "5e12 N/m""#);
    let o = slipsim(&["modes", p.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("unusual") && err.contains("stiffness of connection 4-1"),
        "{err}"
    );
    assert!(err.contains(&format!("stiff.toml:{line}:")), "{err}");
    // The default file warns about nothing.
    let o = slipsim(&["modes"]);
    assert!(!stderr(&o).contains("unusual"), "{}", stderr(&o));
}

/// A white drive level outside physical sense is refused before any work, naming the flag.
#[test]
fn absurd_white_levels_are_bad_input() {
    let dir = temp_dir("absurd-level");
    let out = dir.join("sim");
    for (level, shaker) in [("1e300V", "physical"), ("1e5g", "ideal")] {
        let args = [
            "simulate",
            "--level",
            level,
            "--shaker",
            shaker,
            "--out",
            out.to_str().unwrap(),
        ];
        let o = slipsim(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--level") && err.contains("physical sense"),
            "{err}"
        );
        assert_eq!(file_count(&dir), 0, "nothing written");
    }
}
