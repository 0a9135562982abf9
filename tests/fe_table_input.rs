//! issue #21: the `[table]` input (geometry, layers, points, cut-outs, added masses), its
//! errors (named, with spans, exit code 2), and the `mesh` and FE `modes` commands on a
//! table-only file.

mod common;

use common::{assert_close, file_count, slipsim, temp_dir};
use slipsim::fe::mesh::Mesh;
use slipsim::model::ModelError;
use slipsim::model::file::FileDoc;
use slipsim::model::load_str;
use slipsim::model::table::{build_table, load_table_str};
use slipsim::units::{INCH, LB};

const KIMBALL: &str = include_str!("../examples/kimball-table.toml");

fn example_path() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/examples/kimball-table.toml").to_string()
}

#[test]
fn the_kimball_example_loads_and_its_mass_is_the_geometry() {
    let tf = load_table_str(KIMBALL, "kimball-table.toml").unwrap();
    assert!(!tf.has_lumped_model);
    let t = tf.table.unwrap();
    let g = &t.geometry;
    assert_close("length", g.length, 48.0 * INCH, 0.0, 1e-15);
    assert_eq!(g.layers.len(), 2);
    assert_close(
        "Mg density",
        g.layers[0].density,
        0.065 * LB / INCH.powi(3),
        0.0,
        1e-14,
    );
    assert_eq!(g.points.len(), 9);
    // 48 × 48 × (2 × 0.065 + 0.625 × 0.07) lb.
    let want = 48.0 * 48.0 * (2.0 * 0.065 + 0.625 * 0.07) * LB;
    assert_close("table mass", g.mass_from_geometry(), want, 0.0, 1e-12);
    let mesh = Mesh::generate(g).unwrap();
    assert_eq!(mesh.grid, [32, 32]);
    let p8 = mesh.points.iter().find(|p| p.name == "8").unwrap();
    assert_close("point 8 x", mesh.nodes[p8.node][0], 45.0 * INCH, 1e-12, 0.0);
    assert_close("point 8 y", mesh.nodes[p8.node][1], 24.0 * INCH, 1e-12, 0.0);
}

#[test]
fn a_table_only_file_is_still_not_a_lumped_model_and_keeps_the_old_message() {
    let err = load_str(KIMBALL, "kimball-table.toml").unwrap_err();
    assert!(
        format!("{err}").contains("the file has no [driven] table naming the shaker nodes"),
        "{err}"
    );
}

#[test]
fn existing_files_stay_valid() {
    for (name, text) in [
        ("default", slipsim::model::DEFAULT_TOML),
        (
            "table-from-geometry",
            include_str!("../examples/table-from-geometry.toml"),
        ),
    ] {
        load_str(text, name).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let tf = load_table_str(text, name).unwrap();
        assert!(tf.table.is_none() && tf.has_lumped_model, "{name}");
    }
}

/// A point inside an element is read by that element's bilinear weights.
#[test]
fn points_between_nodes_are_interpolated() {
    let text = KIMBALL.replace(
        r#"{ name = "8", x = "45 in", y = "24 in" }"#,
        r#"{ name = "8", x = "45.375 in", y = "24.75 in" }"#,
    );
    let t = load_table_str(&text, "t").unwrap().table.unwrap();
    let mesh = Mesh::generate(&t.geometry).unwrap();
    let p = mesh.points.iter().find(|p| p.name == "8").unwrap();
    let sum: f64 = p.weights.iter().map(|w| w.1).sum();
    assert_close("weights sum", sum, 1.0, 1e-14, 0.0);
    // Reading x and y themselves reproduces the position (bilinear fields are exact).
    let x: f64 = p.weights.iter().map(|&(n, w)| w * mesh.nodes[n][0]).sum();
    let y: f64 = p.weights.iter().map(|&(n, w)| w * mesh.nodes[n][1]).sum();
    assert_close("x", x, 45.375 * INCH, 1e-12, 0.0);
    assert_close("y", y, 24.75 * INCH, 1e-12, 0.0);
}

/// Replace `from` by `to` in the example, load it, and return the error and the text its span
/// covers.
fn bad_table(from: &str, to: &str) -> (String, String) {
    assert!(
        KIMBALL.contains(from),
        "test setup: `{from}` not in the example"
    );
    let text = KIMBALL.replacen(from, to, 1);
    // The rendered report (what the user sees) …
    let report = load_table_str(&text, "bad.toml").expect_err("should be rejected");
    // … and the span, from the two stages directly.
    let span = match toml::from_str::<FileDoc>(&text) {
        Err(e) => e.span().expect("syntax span"),
        Ok(doc) => match build_table(doc.table.as_ref().unwrap()).expect_err("stage 2") {
            ModelError::OutOfRange { span, .. }
            | ModelError::Invalid { span, .. }
            | ModelError::Quantity { span, .. }
            | ModelError::Duplicate { span, .. } => span.offset()..span.offset() + span.len(),
            other => panic!("unexpected error {other:?}"),
        },
    };
    (format!("{report}"), text[span].to_string())
}

#[test]
fn bad_table_input_is_named_and_pointed_at() {
    let cases: [(&str, &str, &str, &str, &str); 9] = [
        (
            "mesh larger than the table",
            r#"mesh = "1.5 in""#,
            r#"mesh = "50 in""#,
            "larger than the table",
            "\"50 in\"",
        ),
        (
            "point outside",
            r#"x = "45 in", y = "24 in""#,
            r#"x = "49 in", y = "24 in""#,
            "point `8`",
            "\"49 in\"",
        ),
        (
            "zero thickness",
            r#"thickness = "2 in""#,
            r#"thickness = "0 in""#,
            "thickness of table layer 1",
            "\"0 in\"",
        ),
        (
            "negative thickness",
            r#"thickness = "0.625 in""#,
            r#"thickness = "-0.625 in""#,
            "thickness of table layer 2",
            "\"-0.625 in\"",
        ),
        (
            "bad Poisson ratio",
            "nu = 0.35",
            "nu = 0.7",
            "nu of table layer 1",
            "0.7",
        ),
        (
            "negative modulus",
            r#"E = "2.5 Msi""#,
            r#"E = "-2.5 Msi""#,
            "E of table layer 2",
            "\"-2.5 Msi\"",
        ),
        (
            "density in the wrong unit",
            r#"density = "0.065 lb/in^3""#,
            r#"density = "0.065 lb""#,
            "density of table layer 1",
            "\"0.065 lb\"",
        ),
        (
            "duplicate point",
            r#"name = "9""#,
            r#"name = "8""#,
            "duplicate table point",
            "\"8\"",
        ),
        (
            "unknown layer field",
            r#"nu = 0.27,"#,
            r#"nu = 0.27, colour = "green","#,
            "unknown field",
            "colour",
        ),
    ];
    for (case, from, to, says, covers) in cases {
        let (msg, covered) = bad_table(from, to);
        assert!(msg.contains(says), "{case}: message `{msg}` lacks `{says}`");
        assert_eq!(covered, covers, "{case}: span covers `{covered}`");
    }
}

#[test]
fn bad_cutouts_and_masses_are_rejected() {
    let base = KIMBALL.replace("points = [", "cutouts = [CUT]\nmasses = [MASS]\npoints = [");
    let ok = base
        .replace(
            "CUT",
            r#"{ x = ["12 in", "18 in"], y = ["30 in", "36 in"] }"#,
        )
        .replace(
            "MASS",
            r#"{ name = "octagon", x = "30 in", y = "24 in", mass = "56 lb" }"#,
        );
    let t = load_table_str(&ok, "ok").unwrap().table.unwrap();
    let mesh = Mesh::generate(&t.geometry).unwrap();
    assert_eq!(
        mesh.elements.len(),
        32 * 32 - 16,
        "a 6 in × 6 in hole is 4 × 4 elements"
    );
    let area = 48.0 * 48.0 - 36.0;
    let want = area * (2.0 * 0.065 + 0.625 * 0.07) * LB + 56.0 * LB;
    assert_close(
        "mass with hole and octagon",
        t.geometry.mass_from_geometry(),
        want,
        0.0,
        1e-12,
    );
    for (case, cut, mass, says) in [
        (
            "reversed cut-out",
            r#"{ x = ["18 in", "12 in"], y = ["30 in", "36 in"] }"#,
            r#"{ name = "m", x = "30 in", y = "24 in", mass = "56 lb" }"#,
            "must be less than",
        ),
        (
            "cut-out outside",
            r#"{ x = ["40 in", "50 in"], y = ["30 in", "36 in"] }"#,
            r#"{ name = "m", x = "30 in", y = "24 in", mass = "56 lb" }"#,
            "outside the table",
        ),
        (
            "point in a hole",
            r#"{ x = ["20 in", "28 in"], y = ["20 in", "28 in"] }"#,
            r#"{ name = "m", x = "30 in", y = "24 in", mass = "56 lb" }"#,
            "point `5` lies in a cut-out",
        ),
        (
            "zero mass",
            r#"{ x = ["12 in", "18 in"], y = ["30 in", "36 in"] }"#,
            r#"{ name = "m", x = "30 in", y = "24 in", mass = "0 lb" }"#,
            "mass `m`",
        ),
    ] {
        let text = base.replace("CUT", cut).replace("MASS", mass);
        let err = load_table_str(&text, "bad").expect_err(case);
        assert!(
            format!("{err}").contains(says),
            "{case}: `{err}` lacks `{says}`"
        );
    }
}

#[test]
fn mesh_command_summarizes_and_plots() {
    let dir = temp_dir("fe-mesh");
    let svg = dir.join("mesh.svg");
    let out = slipsim(&[
        "mesh",
        &example_path(),
        "--plot",
        svg.to_str().unwrap(),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["nodes"], 33 * 33);
    assert_eq!(j["elements"], 32 * 32);
    assert_eq!(j["dof"], 6 * 33 * 33);
    let (mg, ma) = (
        j["mass_geometry_kg"].as_f64().unwrap(),
        j["mass_assembled_kg"].as_f64().unwrap(),
    );
    assert_close("assembled mass", ma, mg, 0.0, 1e-12);
    assert_eq!(j["points"].as_array().unwrap().len(), 9);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("\n8\n</text>"),
        "the plot names point 8"
    );
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = temp_dir("fe-bad");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        KIMBALL.replace(r#"mesh = "1.5 in""#, r#"mesh = "60 in""#),
    )
    .unwrap();
    let plot = dir.join("out").join("mesh.svg");
    for args in [
        vec![
            "mesh",
            bad.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ],
        vec!["modes", bad.to_str().unwrap()],
    ] {
        let out = slipsim(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("larger than the table"), "{args:?}: {err}");
    }
    assert_eq!(file_count(&dir.join("out")), 0);
}

#[test]
fn modes_command_lists_the_free_plate() {
    let out = slipsim(&["modes", &example_path(), "--count", "10", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let modes = j["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 10);
    assert_eq!(modes.iter().filter(|m| m["rigid"] == true).count(), 6);
    let f7 = modes[6]["frequency_hz"].as_f64().unwrap();
    assert!(f7 > 50.0 && f7 < 500.0, "first elastic mode {f7} Hz");
    let shape = modes[6]["shape"].as_object().unwrap();
    assert_eq!(shape.len(), 9, "shapes at the named points only");
    assert!(modes[6].get("dof").is_none());
    let all = slipsim(&[
        "modes",
        &example_path(),
        "--count",
        "7",
        "--json",
        "--shapes",
        "all",
    ]);
    assert!(all.status.success());
    let j: serde_json::Value = serde_json::from_slice(&all.stdout).unwrap();
    assert_eq!(j["modes"][6]["dof"].as_array().unwrap().len(), 33 * 33);
    let fixed = slipsim(&["modes", &example_path(), "--boundary", "fixed"]);
    assert_eq!(fixed.status.code(), Some(2));
}
