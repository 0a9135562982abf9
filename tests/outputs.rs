//! Outputs are never clobbered (issue #22, item 2): every writer refuses an existing non-empty
//! target without `--force`, before any work starts (exit 2, nothing written), and `--force`
//! overwrites.

mod common;

use std::path::Path;

use common::{slipsim, temp_dir};

fn code(o: &std::process::Output) -> Option<i32> {
    o.status.code()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `args` refused with exit 2 naming `flag` and `--force`, and `target` left as it was.
#[track_caller]
fn refused(args: &[&str], flag: &str, target: &Path) {
    let before = snapshot(target);
    let o = slipsim(args);
    assert_eq!(code(&o), Some(2), "{args:?}: {}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(flag) && err.contains("--force"),
        "{args:?}: {err}"
    );
    assert_eq!(
        snapshot(target),
        before,
        "{args:?} changed {}",
        target.display()
    );
}

/// The names and contents of a file or of a directory's files.
fn snapshot(p: &Path) -> Vec<(String, Vec<u8>)> {
    if p.is_file() {
        return vec![(String::new(), std::fs::read(p).unwrap())];
    }
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(p)
        .map(|d| {
            d.flatten()
                .filter(|e| e.path().is_file())
                .map(|e| {
                    (
                        e.file_name().to_string_lossy().into_owned(),
                        std::fs::read(e.path()).unwrap(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn simulate_refuses_an_existing_out_dir_and_force_overwrites() {
    let dir = temp_dir("out-simulate");
    let out = dir.join("sim");
    let base = [
        "simulate",
        "--duration",
        "0.5s",
        "--out",
        out.to_str().unwrap(),
    ];
    let first = slipsim(&base);
    assert_eq!(code(&first), Some(0), "{}", stderr(&first));
    let before = std::fs::read(out.join("time.csv")).unwrap();

    let mut again = base.to_vec();
    again.extend(["--seed", "7"]);
    refused(&again, "--out", &out);

    again.push("--force");
    let forced = slipsim(&again);
    assert_eq!(code(&forced), Some(0), "{}", stderr(&forced));
    assert_ne!(std::fs::read(out.join("time.csv")).unwrap(), before);
}

/// An empty directory is not an output to protect.
#[test]
fn an_empty_out_dir_is_used() {
    let dir = temp_dir("out-empty");
    let o = slipsim(&[
        "simulate",
        "--duration",
        "0.5s",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(dir.join("time.csv").exists());
}

/// `run --out base.toml` (a file) is refused at once, with or without `--force`, instead of
/// after the whole run; an existing run folder is refused without `--force`.
#[test]
fn run_checks_its_targets_first() {
    let dir = temp_dir("out-run");
    let file = dir.join("base.toml");
    std::fs::write(&file, "title = \"mine\"\n").unwrap();
    for force in [false, true] {
        let mut args = vec!["run", "-q", "--out", file.to_str().unwrap()];
        if force {
            args.push("--force");
        }
        let o = slipsim(&args);
        assert_eq!(code(&o), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("is a file"), "{}", stderr(&o));
        assert_eq!(
            std::fs::read_to_string(&file).unwrap(),
            "title = \"mine\"\n"
        );
    }
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "keep").unwrap();
    refused(
        &["run", "-q", "--out", out.to_str().unwrap()],
        "--out",
        &out,
    );
    let uff = dir.join("h1.uff");
    std::fs::write(&uff, "old").unwrap();
    refused(
        &[
            "run",
            "-q",
            "--out",
            dir.join("fresh").to_str().unwrap(),
            "--uff",
            uff.to_str().unwrap(),
        ],
        "--uff",
        &uff,
    );
    assert!(!dir.join("fresh").exists());
}

#[test]
fn frf_csv_refused_then_forced() {
    let dir = temp_dir("out-frf");
    let csv = dir.join("frf.csv");
    std::fs::write(&csv, "old\n").unwrap();
    refused(&["frf", "--csv", csv.to_str().unwrap()], "--csv", &csv);
    let o = slipsim(&["frf", "--csv", csv.to_str().unwrap(), "--force"]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&csv)
            .unwrap()
            .starts_with("frequency_hz")
    );
}

#[test]
fn calibrate_refused_then_forced() {
    let dir = temp_dir("out-calibrate");
    let measured = dir.join("measured.uff");
    let o = slipsim(&["frf", "--uff", measured.to_str().unwrap()]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let cal = dir.join("cal.toml");
    std::fs::write(&cal, "# mine\n").unwrap();
    let args = [
        "calibrate",
        measured.to_str().unwrap(),
        "--joint-from",
        "C",
        "--out",
        cal.to_str().unwrap(),
    ];
    refused(&args, "--out", &cal);
    let mut forced = args.to_vec();
    forced.push("--force");
    let o = slipsim(&forced);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    assert_ne!(std::fs::read_to_string(&cal).unwrap(), "# mine\n");
}

/// The study is minutes of runs; its refusal comes first, so this test takes milliseconds.
#[test]
fn study_refuses_an_existing_out_dir() {
    let dir = temp_dir("out-study");
    std::fs::write(dir.join("report.md"), "# mine\n").unwrap();
    refused(
        &["study", "thesis", "--out", dir.to_str().unwrap()],
        "--out",
        &dir,
    );
}

#[test]
fn analyze_outputs_refused() {
    let dir = temp_dir("out-analyze");
    let sim = dir.join("sim");
    let o = slipsim(&[
        "simulate",
        "--duration",
        "0.5s",
        "--out",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let csv = dir.join("spectra.csv");
    std::fs::write(&csv, "old\n").unwrap();
    refused(
        &[
            "analyze",
            sim.join("time.csv").to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ],
        "--csv",
        &csv,
    );
}

/// The README's main command twice in a row (the own-test issue, item 9): without `--out`, `run`
/// writes to `slipsim-run`, then to `slipsim-run-2`, leaving the first untouched; the default
/// name given explicitly (`--out slipsim-run`) is refused as any existing directory is.
#[test]
fn run_twice_without_out_writes_a_fresh_directory() {
    let dir = temp_dir("run_twice_default_out");
    let bin = env!("CARGO_BIN_EXE_slipsim");
    let run = |args: &[&str]| {
        std::process::Command::new(bin)
            .args(["run", "-q", "--duration", "1s"])
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let first = run(&[]);
    assert_eq!(code(&first), Some(0), "{}", stderr(&first));
    let before = snapshot(&dir.join("slipsim-run"));
    assert!(before.iter().any(|(n, _)| n == "summary.json"));
    let second = run(&[]);
    assert_eq!(code(&second), Some(0), "{}", stderr(&second));
    assert!(dir.join("slipsim-run-2/summary.json").is_file());
    assert_eq!(
        snapshot(&dir.join("slipsim-run")),
        before,
        "the first run's files changed"
    );
    let explicit = run(&["--out", "slipsim-run"]);
    assert_eq!(code(&explicit), Some(2), "{}", stderr(&explicit));
    assert!(stderr(&explicit).contains("--force"));
    assert!(!dir.join("slipsim-run-3").exists());
}
