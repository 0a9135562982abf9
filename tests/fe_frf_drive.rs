//! issue #21 (item 6): `slipsim frf --input voltage|current`, `--uff` and `--plot` on a hybrid
//! file (`examples/kimball-fe.toml`). The voltage-referenced FRF is checked against the
//! acceleration-referenced one times the drive path's armature acceleration per volt, the
//! latter solved here from the library's reduced hybrid on its physical drive path.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{slipsim, temp_dir};
use slipsim::fe::reduce::ReduceOptions;
use slipsim::frf::{SystemFrf, c64};
use slipsim::model::DriveKind;
use slipsim::model::hybrid::load_hybrid_str;
use slipsim::units::G;

const KIMBALL_FE: &str = include_str!("../examples/kimball-fe.toml");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/kimball-fe.toml");

/// A CSV of `frequency_hz,<name>[_unit],<name>_phase_deg,…`: the lines and, per column base
/// name, the complex values.
fn read_csv(path: &std::path::Path) -> (Vec<f64>, Vec<(String, Vec<c64>)>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut rows = text.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    let data: Vec<Vec<f64>> = rows
        .map(|r| r.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let f = data.iter().map(|r| r[0]).collect();
    let mut cols = Vec::new();
    let mut i = 1;
    while i + 1 < head.len() {
        let name = head[i].split('_').next().unwrap().to_string();
        let v = data
            .iter()
            .map(|r| c64::from_polar(r[i], r[i + 1].to_radians()))
            .collect();
        cols.push((name, v));
        i += 2;
    }
    (f, cols)
}

fn col<'a>(cols: &'a [(String, Vec<c64>)], name: &str) -> &'a [c64] {
    &cols.iter().find(|(n, _)| n == name).unwrap().1
}

#[test]
fn voltage_frf_is_the_acceleration_frf_times_the_drive_path() {
    let dir = temp_dir("fe-frf-drive");
    let acc = dir.join("acc.csv");
    let volt = dir.join("volt.csv");
    let uff = dir.join("volt.uff");
    let plot = dir.join("plot");
    let band = ["--band", "10:2000", "--df", "10"];
    let a = slipsim(
        &[
            &[
                "frf",
                EXAMPLE,
                "--control",
                "8",
                "--csv",
                acc.to_str().unwrap(),
            ][..],
            &band[..],
        ]
        .concat(),
    );
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let v = slipsim(
        &[
            &[
                "frf",
                EXAMPLE,
                "--input",
                "voltage",
                "--csv",
                volt.to_str().unwrap(),
                "--uff",
                uff.to_str().unwrap(),
                "--plot",
                plot.to_str().unwrap(),
                "--plot-channels",
                "A,5,8",
            ][..],
            &band[..],
        ]
        .concat(),
    );
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
    let (fa, ha) = read_csv(&acc);
    let (fv, hv) = read_csv(&volt);
    assert_eq!(fa, fv);
    assert_eq!(fa.len(), 200);
    // The armature acceleration per volt, from the library: mean of the armature nodes A, B.
    let h = load_hybrid_str(KIMBALL_FE, "kimball-fe.toml").unwrap();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let hs = h.system(DriveKind::Voltage, red);
    let frf = SystemFrf::new(hs.sys.clone());
    let arm: Vec<c64> = fa
        .iter()
        .map(|&f| {
            let x = frf.response(f).unwrap();
            let d = &h.lumped.driven;
            d.iter()
                .fold(c64::new(0.0, 0.0), |s, &i| s + frf.accel(&x, i, f))
                * (1.0 / d.len() as f64)
        })
        .collect();
    // X_n/V = (X_n/X_8)·(X_8/a)·(a/V), with X_8/a = 1/(X_A/X_8) from the acceleration run.
    let ha_a = col(&ha, "A");
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for (name, hn) in &ha {
        if name.contains(':') {
            continue; // y and z channels: the same relation, x only checked
        }
        let hvn = col(&hv, name);
        for k in 0..fa.len() {
            let expected = hn[k] / ha_a[k] * arm[k] * (1.0 / G);
            let err = (hvn[k] - expected).norm() / expected.norm().max(1e-300);
            worst = worst.max(err);
            checked += 1;
        }
    }
    eprintln!("{checked} values, worst relative difference {worst:.3e}");
    // Both sides are direct solves of the same physics through different systems (the
    // armature prescribed, or driven by the coil); the CSV carries 6-decimal phases
    // (1e-8 rad) and the shortest round-trip magnitudes, so 1e-6 is round-off and rounding.
    assert!(worst < 1e-6, "worst relative difference {worst:e}");
    // The UFF58 records and the plot are written.
    let text = std::fs::read_to_string(&uff).unwrap();
    assert!(text.starts_with("    -1"), "a UFF58 file");
    assert_eq!(
        text.matches("    -1\n    58\n").count(),
        h.channels.len(),
        "one record per channel"
    );
    for ext in ["svg", "png"] {
        assert!(plot.join(format!("frf_channels.{ext}")).exists());
    }
}

#[test]
fn current_input_and_bad_plot_channel_on_a_hybrid_file() {
    let out = slipsim(&[
        "frf", EXAMPLE, "--input", "current", "--band", "100:200", "--df", "50", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["per"], "A");
    // Per amp of coil current the current is 1 A/A.
    for m in v["current"]["magnitude"].as_array().unwrap() {
        let m = m.as_f64().unwrap();
        assert!((m - 1.0).abs() < 1e-9, "current per amp {m}");
    }
    let dir = temp_dir("fe-frf-bad-plot");
    let bad = slipsim(&[
        "frf",
        EXAMPLE,
        "--plot",
        dir.join("p").to_str().unwrap(),
        "--plot-channels",
        "Q",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`Q`"));
    assert!(!dir.join("p").exists(), "nothing written");
}
