//! issue #21 (item 6): `slipsim study thesis` on the hybrid FE model
//! (`examples/kimball-fe.toml`). The scenarios the hybrid takes (all but the slide-and-bang
//! joint) are built on it as stated (masses between table points, the pin joint scaled in the
//! lumped part); the study's closed form is checked against the library's own hybrid transfer
//! path (`frf::hybrid::transfer`/`notches`, what `slipsim frf` uses) and its driven modes
//! against the direct solve; the command runs end to end and says what it did not run.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use common::{slipsim, temp_dir};
use slipsim::control::TestSpec;
use slipsim::fe::reduce::ReduceOptions;
use slipsim::frf::c64;
use slipsim::frf::hybrid::{HybridFrf, notches, transfer};
use slipsim::frf::{Band, NotchParams};
use slipsim::modal::driven::driven_modes_of;
use slipsim::model::hybrid::{Hybrid, load_hybrid_str};
use slipsim::model::{Assembly, DriveKind};
use slipsim::study::StudyParams;
use slipsim::study::thesis::{ScenarioStructure, run_scenario_on, scenarios_for};
use slipsim::units::LB;

const KIMBALL_FE: &str = include_str!("../examples/kimball-fe.toml");
const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/kimball-fe.toml");

fn hybrid() -> Hybrid {
    load_hybrid_str(KIMBALL_FE, "kimball-fe.toml").expect("the example loads")
}

#[test]
fn hybrid_scenarios_are_built_as_stated() {
    let h = hybrid();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let base = Assembly::from_hybrid_reduced(h.clone(), red);
    let (list, omitted) = scenarios_for(&base);
    let names: Vec<&str> = list.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names.len(), 11, "{names:?}");
    assert!(!names.contains(&"slide-bang"), "{names:?}");
    assert_eq!(omitted.len(), 1);
    assert_eq!(omitted[0].scenario, "slide-bang");
    // The reason is the assembly's one refusal of the joint.
    assert_eq!(
        omitted[0].reason,
        base.supports_joint(true).unwrap_err().0,
        "{omitted:?}"
    );
    assert!(omitted[0].reason.contains("slide-and-bang"), "{omitted:?}");
    // The lumped model runs every scenario.
    let m = slipsim::model::Model::los_alamos();
    let (all, none) = scenarios_for(&Assembly::from_model(m));
    assert_eq!(all.len(), 12);
    assert!(none.is_empty());

    let m0 = h.lumped.total_mass();
    let pin_k = |hh: &Hybrid| -> Vec<f64> {
        hh.lumped
            .pin_joint
            .iter()
            .map(|&i| hh.lumped.connections[i].k)
            .collect()
    };
    let k0 = pin_k(&h);
    assert!(!k0.is_empty());
    for sc in &list {
        let ScenarioStructure { asm, mass_node } = sc.structure(&base).unwrap();
        let hs = asm
            .as_hybrid()
            .unwrap_or_else(|| panic!("{}: a hybrid scenario is a hybrid", sc.name));
        // The mass: one new lumped node of exactly the scenario's mass, linked to the two
        // table points by one spring each; nothing else added.
        let added: f64 = sc.masses.iter().map(|p| p.mass_kg).sum();
        let dm = hs.lumped.total_mass() - m0;
        assert!(
            (dm - added).abs() <= 1e-9 * m0,
            "{}: mass added {dm} kg, scenario {added} kg",
            sc.name
        );
        assert_eq!(
            hs.links.len() - h.links.len(),
            2 * sc.masses.len(),
            "{}",
            sc.name
        );
        assert_eq!(mass_node.is_some(), !sc.masses.is_empty(), "{}", sc.name);
        if let Some(n) = mass_node {
            assert!((hs.lumped.nodes[n].mass - added).abs() < 1e-12 * added);
            assert!(
                sc.name.contains(&format!("{:.0}lb", added / LB)),
                "{}",
                sc.name
            );
        }
        // The pin joint: springs scaled by the scenario's factor, in the lumped part.
        for (k, k_0) in pin_k(hs).iter().zip(&k0) {
            assert!(
                (k - sc.pin_scale * k_0).abs() <= 1e-12 * k_0.abs(),
                "{}: pin spring {k} vs {} x {k_0}",
                sc.name,
                sc.pin_scale
            );
        }
        // The table is untouched.
        assert_eq!(hs.asm.k.n, h.asm.k.n);
    }
}

/// The study's closed form on the hybrid (its own loop over the lines) against the library's
/// hybrid transfer path, the mass scenario's driven modes against the direct solve.
#[test]
fn hybrid_closed_form_matches_the_transfer_path() {
    let h = hybrid();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let base = Assembly::from_hybrid_reduced(h.clone(), red.clone());
    let (list, _) = scenarios_for(&base);
    let band = Band {
        start_hz: 10.0,
        stop_hz: 2000.0,
        df_hz: 5.0,
    };
    let params = StudyParams {
        band,
        seeds: 1,
        ..StudyParams::default()
    };
    let mut spec = TestSpec::for_assembly(&h.test.clone().unwrap_or_default(), &base).unwrap();
    spec.duration_s = 0.5;
    for name in ["baseline", "mass-112lb-5-8"] {
        let sc = list.iter().find(|s| s.name == name).unwrap();
        let r = run_scenario_on(&base, &spec, sc, &params).unwrap();
        // Twin: the scenario's structure through frf::hybrid::transfer and notches.
        let st = sc.structure(&base).unwrap();
        let hs = st.asm.as_hybrid().expect("a hybrid scenario is a hybrid");
        let sys = hs.system(DriveKind::Acceleration, red.clone());
        let hf = HybridFrf::new(&sys);
        let names: Vec<String> = hf.channels.iter().map(|(n, _)| n.clone()).collect();
        let ci = hf.channel_index("8").unwrap();
        let lines = band.lines().unwrap();
        let t = transfer(&names, ci, &lines, |f| hf.channel_accels(f)).unwrap();
        let tn = notches(&t, &NotchParams::default(), |f| hf.channel_accels(f)).unwrap();
        assert_eq!(r.frf.frequency_hz, lines);
        assert_eq!(r.frf.channel_nodes.len(), names.len(), "{name}");
        let (mut worst, mut worst_hz) = (0.0f64, 0.0f64);
        for ((ch, h_twin), (_, n_twin)) in t.channels.iter().zip(&tn) {
            let h_study = &r.frf.channel(ch).unwrap().h;
            // The study's grid comes from the pole–residue form, the twin's from a dense
            // solve per line: within 1e-8 of the channel's largest |H| (measured 1.2e-10; the eigenvectors'
            // accuracy; relative to |H| itself it is looser at the deepest notches), and of 1
            // (g/g) for a channel the symmetric drive does not excite (5:y: round-off, 1e-14
            // direct, 1e-11 through the modes, both far below frf::hybrid::NOT_EXCITED = 1e-6).
            let scale = h_twin.iter().map(|v| v.norm()).fold(1.0f64, f64::max);
            for (k, (a, b)) in h_study.iter().zip(h_twin).enumerate() {
                worst = worst.max((a - b).norm() / scale.max(1e-300));
                assert!(
                    (a - b).norm() <= 1e-8 * scale,
                    "{name} {ch} at {} Hz: {a} vs {b}",
                    lines[k]
                );
            }
            // Every notch: the study refines through the channel's pole–residue form, the
            // twin by the direct solve; the same notches, at frequencies within 1e-3 Hz (the
            // golden-section search's own tolerance is NotchParams::tol_hz) and depths within
            // 0.01 dB.
            let ours = &r.notches[ch];
            assert_eq!(
                ours.len(),
                n_twin.len(),
                "{name} {ch}: {ours:?} vs {n_twin:?}"
            );
            for (a, b) in ours.iter().zip(n_twin) {
                worst_hz = worst_hz.max((a.frequency_hz - b.frequency_hz).abs());
                assert!(
                    (a.frequency_hz - b.frequency_hz).abs() <= 1e-3
                        && (a.depth_db - b.depth_db).abs() <= 0.01,
                    "{name} {ch}: {a:?} vs {b:?}"
                );
            }
            assert_eq!(
                r.first_notch_hz[ch],
                ours.first().map(|n| n.frequency_hz),
                "{name} {ch}"
            );
        }
        eprintln!(
            "{name}: pole-residue vs direct: largest |H| difference {worst:.2e} of the channel's peak, notch frequencies {worst_hz:.2e} Hz"
        );
        // The mass scenario's mass: a signal after the channels, with its own notches.
        match name {
            "baseline" => assert!(r.mass.is_none()),
            _ => {
                let m = r.mass.as_ref().expect("the mass's response");
                assert_eq!(m.name, "m@5-8");
                assert_eq!(m.magnitude.len(), lines.len());
                assert!(m.peak.magnitude > 1.0, "{m:?}");
            }
        }
        // The driven modes' pole–residue sum reproduces the direct solve at the lumped nodes
        // (the hybrid's first DOFs): 1e-6 relative (the state-space eigenvectors of a system
        // whose poles span 10 Hz to beyond 100 kHz).
        let s = &sys.sys;
        let dm = driven_modes_of(&s.names, &s.masses, &s.k, &s.c, &s.driven).unwrap();
        assert!(!r.modes.is_empty() && !r.unexcited_hz.is_empty(), "{name}");
        for f in [37.0, 250.0, 777.0, 1650.0] {
            let pr = dm.response(f);
            let x = hf.plan.response(f).unwrap();
            let w2 = -(2.0 * std::f64::consts::PI * f).powi(2);
            for node in ["C", "E", "G"] {
                let i = s.names.iter().position(|n| n == node).unwrap();
                let direct: c64 = x[i] * w2;
                assert!(
                    (pr[i] - direct).norm() <= 1e-6 * direct.norm(),
                    "{name} {node} at {f} Hz: modes {} vs direct {direct}",
                    pr[i]
                );
            }
        }
    }
}

#[test]
fn study_thesis_runs_on_the_hybrid_and_says_what_it_skipped() {
    let out = temp_dir("fe-study");
    let dir = out.join("s");
    let o = slipsim(&[
        "study",
        "thesis",
        EXAMPLE,
        "--duration",
        "1s",
        "--seeds",
        "1",
        "-q",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    assert!(
        j["hybrid"]["table_dof"].as_u64().unwrap() > 1000,
        "{}",
        j["hybrid"]
    );
    assert_eq!(j["omitted"][0]["scenario"], "slide-bang");
    let sc = j["scenarios"].as_object().unwrap();
    assert_eq!(sc.len(), 11);
    assert!(!sc.contains_key("slide-bang"));
    // The hybrid's channels, table points and lumped nodes, all have their notches computed.
    let b = &j["scenarios"]["baseline"];
    for ch in ["A", "C", "E", "2", "5"] {
        assert!(
            b["first_notch_hz"][ch].as_f64().is_some(),
            "{ch}: {}",
            b["first_notch_hz"]
        );
    }
    let findings = j["findings"].as_array().unwrap();
    let by_id = |id: &str| findings.iter().find(|f| f["id"] == id).unwrap();
    for f in findings {
        let id = f["id"].as_str().unwrap();
        if id.starts_with("nonlinear-joint") {
            assert_eq!(f["verdict"], "inconclusive", "{id}");
            let ev = f["evidence"].as_str().unwrap();
            assert!(
                ev.contains("not run") && ev.contains("slide-and-bang"),
                "{id}: {ev}"
            );
        }
    }
    // Rocking and cross-axis: checked on the hybrid, with its numbers.
    let r = by_id("rocking-and-out-of-axis");
    assert_ne!(r["verdict"], "not checkable in an x-only model", "{r}");
    for key in [
        "antisymmetric_mode_hz.near_140",
        "antisymmetric_mode_hz.near_275",
        "cross_ratio_above.7:z",
        "cross_ratio_below.9:z",
    ] {
        assert!(r["numbers"][key].as_f64().is_some(), "{key}: {r}");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("hybrid FE model"), "report.md names the model");
    assert!(
        md.contains("`slide-bang` not run"),
        "report.md says what it skipped"
    );
    assert!(dir.join("report.html").is_file());

    // The ideal shaker runs on the hybrid too (its frame along the rigid x translation): every
    // run in study.json is on the prescribed acceleration.
    let dir2 = out.join("ideal");
    let o = slipsim(&[
        "study",
        "thesis",
        EXAMPLE,
        "--shaker",
        "ideal",
        "--seeds",
        "1",
        "--duration",
        "1s",
        "-q",
        "--out",
        dir2.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let study = std::fs::read_to_string(dir2.join("study.json")).unwrap();
    assert!(
        study.contains("\"drive\": \"acceleration\""),
        "runs on the ideal shaker"
    );
    assert!(!study.contains("\"drive\": \"voltage\""), "no run on volts");
    let o = slipsim(&[
        "study",
        "thesis",
        EXAMPLE,
        "--seeds",
        "0",
        "-q",
        "--out",
        out.join("seeds0").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--seeds 0"));
}

/// `model` and `spec` take a hybrid file: the lumped part, the FE table and its links (the
/// total x mass the same as the reduced system's: no mass counted twice), and the test.
#[test]
fn model_and_spec_take_the_hybrid() {
    let o = slipsim(&["model", EXAMPLE, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let h = hybrid();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let hs = h.system(DriveKind::Acceleration, red);
    let total = j["total_x_mass_kg"].as_f64().unwrap();
    // The reduced system's x mass projects the table's rigid x translation on the basis: the
    // same mass when the basis holds that translation (it is the table's λ = 0 mode).
    assert!(
        (total - hs.x_mass).abs() <= 1e-9 * total,
        "model {total} kg vs reduced system {} kg",
        hs.x_mass
    );
    let lumped = j["lumped"]["total_mass_kg"].as_f64().unwrap();
    let table = j["table"]["mass_kg"].as_f64().unwrap();
    assert!((lumped + table - total).abs() <= 1e-9 * total);
    // 16 × 16 elements of 3 in: 17² nodes, 6 DOF each; E and F on half the inboard edge each.
    assert_eq!(j["table"]["nodes"], 289);
    assert_eq!(j["table"]["dof"], 1734);
    let links = j["links"].as_array().unwrap();
    assert_eq!(links.len(), 2);
    for l in links {
        assert_eq!(l["table_nodes"], 9, "{l}");
        // k_1E + k_2E (Table 5.10), the springs the link replaces.
        assert!((l["k_n_per_m"].as_f64().unwrap() - (1.5878e9 + 4.3688e9)).abs() < 1e3);
    }
    assert!(j["lumped"].get("drive_path_modes").is_none());
    assert!(
        j["channels"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c[0] == "8" && c[1] == "8:x")
    );
    let o = slipsim(&["model", EXAMPLE]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("FE table: 289 nodes, 256 elements, 1734 DOF"),
        "{text}"
    );

    let o = slipsim(&["spec", EXAMPLE, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["spec"]["control"][0], "8");
    // Table 4.4: 0.001 g²/Hz flat over 10–2000 Hz is 1.41 Grms.
    let g = j["reference_grms"].as_f64().unwrap();
    assert!((g - (0.001f64 * 1990.0).sqrt()).abs() < 0.01, "{g}");
    // A z channel is a valid control override (not bad input), but controlling an x test on
    // it asks the shaker for orders of magnitude beyond its ratings: spec's check exits 3.
    let o = slipsim(&["spec", EXAMPLE, "--control", "9:z"]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("control: 9:z") && text.contains("verdict: exceeds"),
        "{text}"
    );
}
