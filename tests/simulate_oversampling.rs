//! `simulate` oversamples like `run` (issue 22 item 10): the white drive is one continuous
//! signal whatever the sample rate (lines at k / T, phases from the seed), the plant runs at 2 ×
//! fs with an anti-alias filter on its outputs, so every channel's rms at the default 8,192 Hz
//! is within 1 % of the same drive's response at 4 × the rate (where the hold's droop and images
//! are 16 times smaller). Before this, C/D were 14 % low and G/H 6 % high at 8,192 Hz.

mod common;

use common::{slipsim, temp_dir};
use slipsim::sim::drive::white_lines;

const SEED: u64 = 7;

#[test]
fn white_drive_is_the_same_signal_at_every_rate() {
    // 0.5 s at 8192 Hz and at 4 × 8192 Hz: the coarse samples are every 4th fine sample.
    let (fs, n) = (8192.0, 4096);
    let coarse = white_lines(n, fs, 10.0, 2000.0, 1.0, SEED, 1, |_| 1.0).unwrap();
    let fine = white_lines(4 * n, 4.0 * fs, 10.0, 2000.0, 1.0, SEED, 1, |_| 1.0).unwrap();
    // Evaluated at 4 × fs from the coarse record: the same samples again.
    let over = white_lines(n, fs, 10.0, 2000.0, 1.0, SEED, 4, |_| 1.0).unwrap();
    let rms = (coarse.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
    assert!((rms - 1.0).abs() < 1e-12, "rms {rms}");
    // Tolerance: a few ulps of an FFT sum of ~2000 lines of size 1/√(2·1990).
    for (k, c) in coarse.iter().enumerate() {
        for (what, x) in [("fine", fine[4 * k]), ("oversampled", over[4 * k])] {
            assert!(
                (c - x).abs() < 1e-12,
                "{what}: sample {k}: expected {c:e}, found {x:e}"
            );
        }
    }
    // A different seed is a different drive.
    let other = white_lines(n, fs, 10.0, 2000.0, 1.0, SEED + 1, 1, |_| 1.0).unwrap();
    assert!(coarse.iter().zip(&other).any(|(a, b)| (a - b).abs() > 0.1));
}

fn rms_of(dir: &std::path::Path) -> serde_json::Map<String, serde_json::Value> {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    s["rms_g"].as_object().unwrap().clone()
}

#[test]
fn default_rate_matches_four_times_the_rate() {
    let d = temp_dir("oversampling");
    let (a, b) = (d.join("fs1"), d.join("fs4"));
    for (out, fs) in [(&a, "8192"), (&b, "32768")] {
        let o = slipsim(&[
            "simulate",
            "--duration",
            "2s",
            "--fs",
            fs,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "fs {fs}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let (r1, r4) = (rms_of(&a), rms_of(&b));
    assert_eq!(r1.len(), 17, "every channel of the default");
    let mut worst = (String::new(), 0.0_f64);
    for (name, v) in &r1 {
        let (x, y) = (v.as_f64().unwrap(), r4[name].as_f64().unwrap());
        let rel = (x - y).abs() / y;
        eprintln!("channel {name}: {x:.6e} g at 8192 Hz, {y:.6e} g at 32768 Hz, {rel:.2e}");
        if rel > worst.1 {
            worst = (name.clone(), rel);
        }
    }
    assert!(
        worst.1 <= 0.01,
        "channel {}: rms differs by {:.3} %",
        worst.0,
        100.0 * worst.1
    );
    let _ = std::fs::remove_dir_all(&d);
}
