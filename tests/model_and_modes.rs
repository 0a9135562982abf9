//! The assembly model, the embedded default, plate elements and modal analysis.

mod common;

use common::{assert_close, file_count, slipsim, temp_dir};
use slipsim::modal::{Boundary, jacobi, modes};
use slipsim::model::{ConnectionKind, DEFAULT_TOML, Model, load_str};

fn default_model() -> Model {
    Model::los_alamos()
}

/// §6.3: the free-free Matlab model has a rigid-body mode at 0 Hz and modes at 835, 1089 and
/// 1867 Hz (ω1, ω2, ω7). 0.2 % is the issue's tolerance; the thesis quotes integers.
#[test]
fn free_modes_match_thesis_section_6_3() {
    let r = modes(&default_model(), Boundary::Free).unwrap();
    assert!(r.modes[0].rigid && r.modes[0].frequency_hz == 0.0);
    assert_eq!(r.modes.iter().filter(|m| m.rigid).count(), 1);
    let elastic: Vec<f64> = r
        .modes
        .iter()
        .filter(|m| !m.rigid)
        .map(|m| m.frequency_hz)
        .collect();
    for (idx, want) in [(1usize, 835.0), (2, 1089.0), (7, 1867.0)] {
        assert_close(&format!("mode {idx}"), elastic[idx - 1], want, 0.0, 2e-3);
    }
}

/// K φ = λ M φ and Φᵀ M Φ = I, both boundaries; tolerances scale with max|K|.
#[test]
fn modes_satisfy_their_defining_equations() {
    let m = default_model();
    for b in [Boundary::Free, Boundary::Fixed] {
        let r = modes(&m, b).unwrap();
        let k = m.stiffness();
        let mass = m.masses();
        let kmax = k.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        let n = r.nodes.len();
        for (ri, mode) in r.modes.iter().enumerate() {
            for (a, &i) in r.nodes.iter().enumerate() {
                let kphi: f64 = (0..n).map(|c| k[i][r.nodes[c]] * mode.shape[c]).sum();
                let lmphi = mode.lambda * mass[i] * mode.shape[a];
                let scale = kmax * mode.shape.iter().fold(0.0f64, |x, v| x.max(v.abs()));
                assert!(
                    (kphi - lmphi).abs() <= 1e-10 * scale,
                    "{b:?} mode {ri} dof {a}: Kφ = {kphi:e}, λMφ = {lmphi:e}"
                );
            }
            for (si, other) in r.modes.iter().enumerate() {
                let g: f64 = (0..n)
                    .map(|c| other.shape[c] * mass[r.nodes[c]] * mode.shape[c])
                    .sum();
                let want = if si == ri { 1.0 } else { 0.0 };
                assert!((g - want).abs() < 1e-10, "{b:?} ΦᵀMΦ[{ri},{si}] = {g}");
            }
        }
    }
}

/// The fast solver (faer) against the slow twin (cyclic Jacobi on M^-1/2 K M^-1/2).
#[test]
fn faer_modes_equal_jacobi_twin() {
    let m = default_model();
    for b in [Boundary::Free, Boundary::Fixed] {
        let r = modes(&m, b).unwrap();
        let (keep, mass, k) = slipsim::modal::solve::reduced(&m, b);
        let s: Vec<f64> = mass.iter().map(|v| 1.0 / v.sqrt()).collect();
        let a: Vec<Vec<f64>> = (0..keep.len())
            .map(|i| (0..keep.len()).map(|j| s[i] * k[i][j] * s[j]).collect())
            .collect();
        let (vals, _) = jacobi::symmetric_eigen(&a);
        let lmax = vals.iter().fold(0.0f64, |x, v| x.max(v.abs()));
        for (i, (mode, jv)) in r.modes.iter().zip(&vals).enumerate() {
            let lam = if mode.rigid { 0.0 } else { mode.lambda };
            assert!(
                (lam - jv).abs() <= 1e-11 * lmax,
                "{b:?} λ{i}: faer {lam:e} vs Jacobi {jv:e}"
            );
        }
    }
}

/// Table 5.13 gives the diagonal of K to 5 digits (1e-4). k_10-10 (A), k_11-11 (B) and k_18-18
/// (K) involve k_KA = k_KB, which Table 5.13 evidently summed with Table 5.14's misprint
/// 4.3685e10 instead of 4.3865e10 (THESIS-NOTES.md): 4.3652e10 printed vs 4.3832e10, and
/// 1.8026e11 vs 1.80622e11. Those three rows are checked against the misprint's own sums.
#[test]
fn stiffness_diagonal_matches_table_5_13() {
    let m = default_model();
    let k = m.stiffness();
    let table = [
        ("1", 1.9877e9),
        ("2", 9.5375e9),
        ("3", 1.9877e9),
        ("4", 2.5704e9),
        ("5", 5.1409e9),
        ("6", 2.5704e9),
        ("7", 1.2852e9),
        ("8", 2.5704e9),
        ("9", 1.2852e9),
        ("A", 4.3652e10),
        ("B", 4.3652e10),
        ("G", 5.2073e10),
        ("H", 5.2073e10),
        ("C", 8.5663e9),
        ("D", 8.5663e9),
        ("E", 6.4310e9),
        ("F", 6.4310e9),
        ("K", 1.8026e11),
        ("L", 2.6104e10),
    ];
    for (n, want) in table {
        let i = m.node_index(n).unwrap();
        // Rows A, B, K: the table used 4.3685e10 (per k_KA it touches) where we use 4.3865e10.
        let typo = match n {
            "A" | "B" => 4.3865e10 - 4.3685e10,
            "K" => 2.0 * (4.3865e10 - 4.3685e10),
            _ => 0.0,
        };
        assert_close(&format!("k_{n}-{n}"), k[i][i] - typo, want, 0.0, 1e-4);
    }
    // Rows sum to zero: rigid-body translation is in the null space.
    let kmax = k.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    for (i, row) in k.iter().enumerate() {
        assert!(row.iter().sum::<f64>().abs() <= 1e-12 * kmax, "row {i}");
    }
    assert_close("total mass", m.total_mass(), 246.6, 1e-9, 0.0);
}

/// `slipsim init --out` writes the default; loading it back gives bit-identical matrices.
#[test]
fn init_round_trips_bit_identically() {
    let dir = temp_dir("init");
    let path = dir.join("t1000.toml");
    let out = slipsim(&["init", "--out", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let (back, _) = load_str(&text, "t1000.toml").unwrap();
    let orig = default_model();
    assert_eq!(back.masses(), orig.masses());
    assert_eq!(back.stiffness(), orig.stiffness());
    assert_eq!(back.damping(), orig.damping());
    // Refuses to overwrite without --force, exit 2.
    let again = slipsim(&["init", "--out", path.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(2));
}

/// The geometry-derived table reproduces Table 5.3 within 1 %. The thesis's values sit 0.7 %
/// above what Eqs 5.1–5.3 give with (Et/12(1−ν²))_eff = 1.3750e6 lbf/in and the exact
/// 175.127 N/m per lbf/in: it evidently converted with a rounded factor (≈ 176.4), so a
/// geometry-derived model lands 0.7 % low, inside the 1 %.
#[test]
fn geometry_example_reproduces_table_5_3() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/table-from-geometry.toml"
    ))
    .unwrap();
    let (m, _) = load_str(&text, "table-from-geometry.toml").unwrap();
    let plate_k = |a: &str, b: &str| -> f64 {
        let (ia, ib) = (m.node_index(a).unwrap(), m.node_index(b).unwrap());
        m.connections
            .iter()
            .filter(|c| {
                c.kind == ConnectionKind::Plate
                    && ((c.a == ia && c.b == ib) || (c.a == ib && c.b == ia))
            })
            .map(|c| c.k)
            .sum()
    };
    let table = [
        (["2", "1"], -1.6974e8),
        (["3", "2"], -1.6974e8),
        (["8", "7"], -1.6974e8),
        (["9", "8"], -1.6974e8),
        (["5", "4"], -3.3948e8),
        (["6", "5"], -3.3948e8),
        (["4", "2"], 6.4261e8),
        (["5", "1"], 6.4261e8),
        (["5", "3"], 6.4261e8),
        (["6", "2"], 6.4261e8),
        (["7", "5"], 6.4261e8),
        (["8", "4"], 6.4261e8),
        (["8", "6"], 6.4261e8),
        (["9", "5"], 6.4261e8),
        (["4", "1"], 8.1234e8),
        (["6", "3"], 8.1234e8),
        (["7", "4"], 8.1234e8),
        (["9", "6"], 8.1234e8),
        (["5", "2"], 1.6247e9),
        (["8", "5"], 1.6247e9),
    ];
    for ([a, b], want) in table {
        let got = plate_k(a, b);
        assert_close(&format!("k_{a}{b}^st"), got, want, 0.0, 1e-2);
        // And the 0.7 % offset is the one explained above (not some other error).
        assert!(
            (want / got - 1.007).abs() < 1e-3,
            "k_{a}{b}: ratio {}",
            want / got
        );
    }
    // The plate mass (177.2 kg) is split equally to the corners.
    let m5 = m.nodes[m.node_index("5").unwrap()].mass;
    assert_close("m_5", m5, 44.3, 1e-12, 0.0);
}

fn bad_case(name: &str, edit: impl Fn(&str) -> String, expect: &[&str]) {
    let dir = temp_dir(&format!("bad-{name}"));
    let path = dir.join("bad.toml");
    let text = edit(DEFAULT_TOML);
    assert_ne!(text, DEFAULT_TOML, "{name}: the edit changed nothing");
    std::fs::write(&path, &text).unwrap();
    let before = file_count(&dir);
    let out = slipsim(&["modes", path.to_str().unwrap(), "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{name}: exit code; stderr:\n{err}"
    );
    assert!(
        out.stdout.is_empty(),
        "{name}: something was printed to stdout"
    );
    assert_eq!(file_count(&dir), before, "{name}: a file was written");
    for e in expect {
        assert!(err.contains(e), "{name}: stderr lacks `{e}`:\n{err}");
    }
    // miette shows the file with line and column: `[.../bad.toml:LINE:COL]`.
    assert!(
        err.contains("bad.toml:"),
        "{name}: no file location in:\n{err}"
    );
}

#[test]
fn bad_input_unknown_node_in_connection() {
    bad_case(
        "unknown-node",
        |t| t.replacen(r#"{ nodes = ["4", "1"]"#, r#"{ nodes = ["4", "Q"]"#, 1),
        &["unknown node `Q`", "connection"],
    );
}

#[test]
fn bad_input_duplicate_name() {
    bad_case(
        "duplicate",
        |t| t.replacen("name = \"9\"\nmass", "name = \"8\"\nmass", 1),
        &["duplicate node name `8`", "first defined here"],
    );
}

#[test]
fn bad_input_non_positive_mass() {
    bad_case(
        "neg-mass",
        |t| t.replacen("mass = \"11.7 kg\"", "mass = \"-1 kg\"", 1),
        &["mass of node `1`", "positive"],
    );
    bad_case(
        "zero-mass",
        |t| t.replacen("mass = \"11.7 kg\"", "mass = \"0 kg\"", 1),
        &["mass of node `1`", "positive"],
    );
}

#[test]
fn bad_input_non_finite_mass_and_stiffness() {
    bad_case(
        "nan-mass",
        |t| t.replacen("mass = \"11.7 kg\"", "mass = nan", 1),
        &["mass of node `1`", "finite"],
    );
    bad_case(
        "inf-k",
        |t| t.replacen("k = \"8.1234e8 N/m\"", "k = inf", 1),
        &["stiffness of connection 4-1", "finite"],
    );
    bad_case(
        "inf-k-text",
        |t| t.replacen("k = \"8.1234e8 N/m\"", "k = \"inf N/m\"", 1),
        &["stiffness of connection 4-1", "finite"],
    );
}

#[test]
fn bad_input_disconnected_part() {
    bad_case(
        "disconnected",
        |t| {
            t.replacen(
                "[[node]]\nname = \"1\"",
                "[[node]]\nname = \"Z\"\nmass = \"1.0 kg\"\n\n[[node]]\nname = \"1\"",
                1,
            )
        },
        &["node `Z` is not connected", "singular"],
    );
}

#[test]
fn bad_input_unknown_unit_and_wrong_dimension() {
    bad_case(
        "unit",
        |t| t.replacen("mass = \"11.7 kg\"", "mass = \"11.7 stone\"", 1),
        &["unknown unit `stone`"],
    );
    bad_case(
        "dimension",
        |t| t.replacen("mass = \"11.7 kg\"", "mass = \"11.7 in\"", 1),
        &["`in` is a length", "mass"],
    );
}

#[test]
fn bad_input_unknown_field() {
    bad_case(
        "field",
        |t| {
            t.replacen(
                "mass = \"11.7 kg\"",
                "mass = \"11.7 kg\"\ncolour = \"red\"",
                1,
            )
        },
        &["unknown field `colour`"],
    );
}

#[test]
fn bad_input_channel_on_missing_node() {
    bad_case(
        "channel",
        |t| {
            t.replacen(
                "name = \"8\"\nnode = \"8\"",
                "name = \"8\"\nnode = \"Q\"",
                1,
            )
        },
        &["unknown node `Q`", "channel `8`"],
    );
}

#[test]
fn cli_modes_json_shape() {
    let out = slipsim(&["modes", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["boundary"], "free");
    assert_eq!(v["modes"][0]["index"], 0);
    assert_close(
        "json mode 1",
        v["modes"][1]["frequency_hz"].as_f64().unwrap(),
        835.0,
        0.0,
        2e-3,
    );
    assert!(v["modes"][1]["shape"]["A"].is_number());
    let fixed = slipsim(&["modes", "--json", "--boundary", "fixed"]);
    let v: serde_json::Value = serde_json::from_slice(&fixed.stdout).unwrap();
    assert_eq!(v["modes"][0]["index"], 1);
    assert!(v["modes"][0]["shape"].get("A").is_none());
}

#[test]
fn cli_model_json_lists_pin_joint_and_total_mass() {
    let out = slipsim(&["model", "--json", "--mass", "56lb@5-8"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pins = v["connections"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["pin_joint"] == true)
        .count();
    assert_eq!(pins, 4);
    assert_close(
        "total",
        v["total_mass_kg"].as_f64().unwrap(),
        246.6 + 56.0 * 0.45359237,
        1e-9,
        0.0,
    );
    assert_eq!(v["test_masses"][0], "m@5-8");
    let bad = slipsim(&["model", "--mass", "56lb@5-Q"]);
    assert_eq!(bad.status.code(), Some(2));
}
