//! Frequency response of the base-driven assembly, notches, the `frf` subcommand and
//! its plots.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use std::collections::BTreeMap;
use std::f64::consts::PI;

use common::{file_count, slipsim, temp_dir};
use slipsim::frf::{
    self, Band, Frf, FrfError, FrfSolver, Method, NotchParams, c64, first_notches, naive, notches,
};
use slipsim::modal::{Boundary, modes};
use slipsim::model::{Model, load_str};
use slipsim::report::frf_plot::{channels_plot, variants_plot};

/// The default model with the variants `--mass MASS@A-B` and `--pin-scale` make, through the
/// assembly's own methods.
fn variant(masses: &[&str], pin: Option<f64>) -> Model {
    let mut a = slipsim::model::Assembly::embedded_default();
    for spec in masses {
        let (m, pair) = spec.split_once('@').unwrap();
        let (na, nb) = pair.split_once('-').unwrap();
        let kg = slipsim::units::parse_quantity(m, slipsim::units::Dimension::Mass).unwrap();
        let name = a.lumped().test_mass_name(na, nb);
        a.add_test_mass(&name, kg, [na, nb]).unwrap();
    }
    if pin.is_some() {
        a.scale_pin_joint(pin, None).unwrap();
    }
    a.lumped().clone()
}

/// First notch frequency of every channel (control 8, 10–2000 Hz at 1 Hz).
fn first(m: &Model) -> BTreeMap<String, f64> {
    first_notches(m, "8", &Band::default())
        .unwrap()
        .into_iter()
        .filter_map(|(k, v)| v.map(|n| (k, n.frequency_hz)))
        .collect()
}

fn max_norm(x: &[c64]) -> f64 {
    x.iter().map(|v| v.norm()).fold(0.0, f64::max)
}

/// Test lines: a uniform sweep past the band plus every damped natural frequency.
fn twin_lines(solver: &FrfSolver) -> Vec<f64> {
    let mut lines: Vec<f64> = (0..900).map(|k| 0.5 + 3.7 * k as f64).collect();
    if let Some(p) = solver.poles() {
        lines.extend(p.iter().map(|l| l.im.abs() / (2.0 * PI)));
    }
    lines
}

/// The fast path (modal superposition) against the direct LU and the naive Gauss–Jordan
/// inverse: every node, every line, |fast − slow| ≤ 1e-9 · max|Ẍ| at that line (the response is
/// O(1)–O(100), so this is 1e-9 relative away from the exact zeros at notches).
#[test]
fn fast_path_matches_direct_and_naive_twins() {
    for (case, m) in [
        ("default", Model::los_alamos()),
        ("56lb@5-8", variant(&["56lb@5-8"], None)),
        ("112lb@5-8, pin 0.8", variant(&["112lb@5-8"], Some(0.8))),
    ] {
        let fast = FrfSolver::new(&m).unwrap();
        assert_eq!(fast.method(), Method::Modal, "{case}: fast path in use");
        let direct = FrfSolver::direct(&m).unwrap();
        assert_eq!(direct.method(), Method::Direct);
        let n = fast.n_nodes();
        let (mut xf, mut xd) = (vec![c64::new(0.0, 0.0); n], vec![c64::new(0.0, 0.0); n]);
        let mut worst = (0.0f64, 0.0f64);
        for f in twin_lines(&fast) {
            fast.try_node_response_into(f, &mut xf).unwrap();
            direct.try_node_response_into(f, &mut xd).unwrap();
            let xn = naive::node_response(&m, f).unwrap();
            let scale = max_norm(&xd);
            for i in 0..n {
                let e_fd = (xf[i] - xd[i]).norm() / scale;
                let e_dn = (xd[i] - xn[i]).norm() / scale;
                worst = (worst.0.max(e_fd), worst.1.max(e_dn));
                assert!(
                    e_fd <= 1e-9,
                    "{case}, {f} Hz, node {}: modal {} vs direct {} (rel {e_fd:e})",
                    m.nodes[i].name,
                    xf[i],
                    xd[i]
                );
                assert!(
                    e_dn <= 1e-11,
                    "{case}, {f} Hz, node {}: direct {} vs naive {} (rel {e_dn:e})",
                    m.nodes[i].name,
                    xd[i],
                    xn[i]
                );
            }
        }
        eprintln!(
            "{case}: worst modal−direct {:e}, direct−naive {:e}",
            worst.0, worst.1
        );
    }
}

/// ω → 0: the whole assembly moves with the base (K·1 = 0), and the shaker force is the total
/// mass times the acceleration.
#[test]
fn low_frequency_limit_is_rigid_body() {
    let m = Model::los_alamos();
    let s = FrfSolver::new(&m).unwrap();
    let x = s.node_response(1e-3);
    for (i, v) in x.iter().enumerate() {
        assert!(
            (v - c64::new(1.0, 0.0)).norm() < 1e-8,
            "node {}: {v}",
            m.nodes[i].name
        );
    }
    let f = s.shaker_force(1e-3);
    assert!((f.re - m.total_mass()).abs() < 1e-6 * m.total_mass() && f.im.abs() < 1e-4);
}

/// The shaker force F = Σ m_i Ẍ_i equals the force in the driven rows of the equations of
/// motion, Σ_d [(K + iωC − ω²M) X]_d with X = Ẍ/(−ω²) (momentum balance).
#[test]
fn shaker_force_is_the_driven_row_reaction() {
    let m = variant(&["56lb@5-8"], None);
    let s = FrfSolver::new(&m).unwrap();
    let (k, c, mass) = (m.stiffness(), m.damping(), m.masses());
    for f in [37.0, 422.3, 815.0, 1400.0, 1990.0] {
        let w = 2.0 * PI * f;
        let acc = s.node_response(f);
        let mut reaction = c64::new(0.0, 0.0);
        for &d in &m.driven {
            for j in 0..m.n() {
                let mm = if j == d { mass[d] } else { 0.0 };
                let z = c64::new(k[d][j] - w * w * mm, w * c[d][j]);
                reaction += z * (acc[j] / (-w * w));
            }
        }
        let force = s.shaker_force(f);
        assert!(
            (force - reaction).norm() <= 1e-9 * force.norm().max(m.total_mass()),
            "{f} Hz: Σ m Ẍ = {force}, driven-row reaction = {reaction}"
        );
    }
}

/// |H_c| ≡ 1 and the control channel has no notches; drive demand is 1/Ẍ_c and H_A equals it.
#[test]
fn control_channel_is_unity_and_drive_demand_is_channel_a() {
    let m = Model::los_alamos();
    let s = FrfSolver::new(&m).unwrap();
    let frf = s
        .transfer_functions("8", &Band::default().lines().unwrap())
        .unwrap();
    let h8 = frf.channel("8").unwrap();
    assert!(h8.h.iter().all(|v| (v - c64::new(1.0, 0.0)).norm() < 1e-12));
    let ha = frf.channel("A").unwrap();
    for (i, (a, d)) in ha.h.iter().zip(&frf.drive_demand).enumerate() {
        assert!((a - d).norm() <= 1e-12 * d.norm(), "line {i}");
    }
    let n = notches(&s, &frf, &NotchParams::default()).unwrap();
    assert!(
        n.iter()
            .find(|c| c.channel == "8")
            .unwrap()
            .notches
            .is_empty()
    );
}

/// The peaks of the uncontrolled control-point response |Ẍ_8 / a| sit at the fixed-base natural
/// frequencies (shaker held still): every peak within 0.5 % of one, the first at mode 1.
#[test]
fn control_point_resonances_are_fixed_base_modes() {
    let m = Model::los_alamos();
    let fixed: Vec<f64> = modes(&m, Boundary::Fixed)
        .unwrap()
        .modes
        .iter()
        .map(|md| md.frequency_hz)
        .collect();
    let s = FrfSolver::new(&m).unwrap();
    let lines: Vec<f64> = (0..=39_900).map(|k| 10.0 + 0.05 * k as f64).collect();
    let frf = s.transfer_functions("8", &lines).unwrap();
    let mag: Vec<f64> = frf.control_response.iter().map(|v| v.norm()).collect();
    let peaks: Vec<(f64, f64)> = (1..mag.len() - 1)
        .filter(|&i| mag[i] > mag[i - 1] && mag[i] >= mag[i + 1] && mag[i] > 1.5)
        .map(|i| (lines[i], mag[i]))
        .collect();
    assert!(!peaks.is_empty());
    for &(f, a) in &peaks {
        let near = fixed
            .iter()
            .map(|&fm| (fm - f).abs() / fm)
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 5e-3,
            "peak {a:.2} at {f} Hz is {near:e} from every fixed-base mode {fixed:?}"
        );
    }
    assert!(
        (peaks[0].0 - fixed[0]).abs() < 5e-3 * fixed[0],
        "first peak {:?}",
        peaks[0]
    );
    eprintln!("peaks of |Ẍ8/a|: {peaks:?}; fixed-base modes {fixed:?}");
}

/// Refined notches are exact local minima to 0.1 Hz: compared with a dense 0.001 Hz scan of the
/// exact |H| within ±1 Hz, and no lower at ±0.05 Hz.
#[test]
fn notches_are_refined_on_the_exact_response() {
    let m = Model::los_alamos();
    let s = FrfSolver::new(&m).unwrap();
    let frf = s
        .transfer_functions("8", &Band::default().lines().unwrap())
        .unwrap();
    let all = notches(&s, &frf, &NotchParams::default()).unwrap();
    let c = frf.control_node;
    let mut buf = vec![c64::new(0.0, 0.0); s.n_nodes()];
    let mut checked = 0;
    for ch in &all {
        let p = frf.channel(&ch.channel).unwrap().node;
        for n in &ch.notches {
            let mut h = |f: f64| s.ratio_at(f, p, c, &mut buf).unwrap().norm();
            let (best, _) = (0..=2000)
                .map(|k| n.frequency_hz - 1.0 + 0.001 * k as f64)
                .map(|f| (f, h(f)))
                .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            assert!(
                (best - n.frequency_hz).abs() <= 0.1,
                "channel {} notch {:.3} Hz: dense scan finds {best:.3} Hz",
                ch.channel,
                n.frequency_hz
            );
            assert!(
                h(n.frequency_hz - 0.05) >= n.magnitude && h(n.frequency_hz + 0.05) >= n.magnitude
            );
            assert!(n.depth_db >= NotchParams::default().min_depth_db);
            checked += 1;
        }
    }
    assert!(checked > 20, "{checked} notches checked");
}

/// Must show: with control at 8 the first notch rises along the load path A < G < C < E < 2 < 5
/// (§6.2.2, §6.4.2).
#[test]
fn first_notch_rises_along_the_load_path() {
    let f = first(&Model::los_alamos());
    let path = ["A", "G", "C", "E", "2", "5"];
    eprintln!("first notches, control 8: {f:?}");
    for w in path.windows(2) {
        assert!(
            f[w[0]] < f[w[1]],
            "{} ({}) < {} ({})",
            w[0],
            f[w[0]],
            w[1],
            f[w[1]]
        );
    }
    // The shaker-side notch is the first fixed-base resonance (the control point's peak).
    let fixed1 = modes(&Model::los_alamos(), Boundary::Fixed).unwrap().modes[0].frequency_hz;
    assert!((f["A"] - fixed1).abs() < 0.005 * fixed1);
}

/// Channels on the shaker side of a test mass between 5 and 8: everything up to and including
/// the middle row 4–6 except 5 itself (the node the mass hangs from; see the next test).
const INBOARD_OF_5_8: [&str; 13] = [
    "A", "B", "G", "H", "C", "D", "E", "F", "1", "2", "3", "4", "6",
];

/// Must show: a 56 lb and a 112 lb mass between 5 and 8 lower the first notch of every channel
/// inboard of the mass, the heavier more (§6.5.2–6.5.3).
#[test]
fn masses_lower_inboard_first_notches_heavier_more() {
    let base = first(&Model::los_alamos());
    let m56 = first(&variant(&["56lb@5-8"], None));
    let m112 = first(&variant(&["112lb@5-8"], None));
    for ch in INBOARD_OF_5_8 {
        let (b, a, c) = (base[ch], m56[ch], m112[ch]);
        eprintln!("{ch}: {b:.1} → 56 lb {a:.1} → 112 lb {c:.1}");
        assert!(a < b, "channel {ch}: 56 lb {a} not below baseline {b}");
        assert!(c < a, "channel {ch}: 112 lb {c} not below 56 lb {a}");
    }
}

/// Channel 5, the inboard attachment node of the mass: the 56 lb mass lowers its first notch
/// (1418 → 1224 Hz), but the 112 lb mass leaves it at the same frequency (1224 Hz, now a deep
/// notch rather than a 5 dB one). Recorded as found, not tuned: the must-show holds for 5 only
/// in its first half.
#[test]
fn channel_5_first_notch_under_masses_as_found() {
    let base = first(&Model::los_alamos())["5"];
    let a = first(&variant(&["56lb@5-8"], None))["5"];
    let b = first(&variant(&["112lb@5-8"], None))["5"];
    assert!(a < 0.9 * base, "56 lb lowers 5: {base} → {a}");
    assert!((b - a).abs() < 0.002 * a, "112 lb ≈ 56 lb at 5: {a} vs {b}");
}

/// Must show: the 56 lb mass at 5–8 gives table channels a transfer-function peak above 1 (the
/// overdriven system of §6.5.2), and larger than without the mass.
#[test]
fn mass_at_5_8_overdrives_the_table() {
    let lines = Band::default().lines().unwrap();
    let peak = |m: &Model| -> BTreeMap<String, f64> {
        let frf = frf::transfer_functions(m, "8", &lines).unwrap();
        frf.channels()
            .map(|(name, c)| {
                (
                    name.to_string(),
                    c.magnitude().into_iter().fold(0.0, f64::max),
                )
            })
            .collect()
    };
    let base = peak(&Model::los_alamos());
    let with = peak(&variant(&["56lb@5-8"], None));
    for ch in ["1", "2", "3", "4", "5", "6", "7", "9"] {
        eprintln!("max |H_{ch}|: {:.2} → {:.2}", base[ch], with[ch]);
        assert!(
            with[ch] > 1.0 && with[ch] > base[ch],
            "channel {ch}: {}",
            with[ch]
        );
    }
}

/// Must show: the pin joint at 80 % and 120 % moves the first notch of A, G and C but leaves
/// E, 2 and 5 within 0.5 % (§6.6).
#[test]
fn pin_joint_moves_shaker_side_notches_only() {
    let base = first(&Model::los_alamos());
    for scale in [0.8, 1.2] {
        let f = first(&variant(&[], Some(scale)));
        for ch in ["A", "G", "C"] {
            let rel = (f[ch] - base[ch]) / base[ch];
            eprintln!(
                "pin {scale}: {ch} {:.1} → {:.1} ({:+.2} %)",
                base[ch],
                f[ch],
                100.0 * rel
            );
            assert!(
                rel.abs() > 0.02 && rel.signum() == (scale - 1.0f64).signum(),
                "{ch} at {scale}"
            );
        }
        for ch in ["E", "2", "5"] {
            let rel = (f[ch] - base[ch]) / base[ch];
            assert!(
                rel.abs() < 0.005,
                "{ch} at {scale}: {} → {} ({rel:e})",
                base[ch],
                f[ch]
            );
        }
    }
}

/// Library errors: unknown channel, bad bands, a singular system, a floating node, no drive —
/// errors with context, never panics.
#[test]
fn library_errors_carry_context() {
    let m = Model::los_alamos();
    let lines = Band::default().lines().unwrap();
    match frf::transfer_functions(&m, "Z", &lines) {
        Err(FrfError::UnknownChannel { name, known }) => {
            assert_eq!(name, "Z");
            assert!(known.contains('8'));
        }
        other => panic!("{other:?}"),
    }
    for (a, b, df) in [
        (0.0, 2000.0, 1.0),
        (-10.0, 2000.0, 1.0),
        (2000.0, 10.0, 1.0),
        (10.0, f64::INFINITY, 1.0),
        (10.0, 2000.0, 0.0),
        (10.0, 2000.0, -1.0),
        (10.0, 2000.0, f64::NAN),
    ] {
        let band = Band {
            start_hz: a,
            stop_hz: b,
            df_hz: df,
        };
        assert!(
            matches!(band.lines(), Err(FrfError::BadBand { .. })),
            "{band:?}"
        );
    }
    assert_eq!(Band::default().lines().unwrap().len(), 1991);

    // An undamped single-DOF system exactly at its resonance.
    let toml = r#"
        title = "one spring"
        connection = [{ nodes = ["A", "1"], k = "4.0e6 N/m", c = "0.0 kg/s" }]
        [[node]]
        name = "A"
        mass = "1.0 kg"
        [[node]]
        name = "1"
        mass = "1.0 kg"
        [driven]
        nodes = ["A"]
        [[channel]]
        name = "1"
        node = "1"
    "#;
    let (sdof, _) = load_str(toml, "sdof.toml").unwrap_or_else(|e| panic!("{e:?}"));
    let fn_hz = 2000.0 / (2.0 * PI);
    let direct = FrfSolver::direct(&sdof).unwrap();
    let mut x = vec![c64::new(0.0, 0.0); 2];
    match direct.try_node_response_into(fn_hz, &mut x) {
        Err(FrfError::Singular { node, .. }) => assert_eq!(node, "1"),
        other => panic!("{other:?} {x:?}"),
    }
    assert!(matches!(
        direct.transfer_functions("1", &[fn_hz]),
        Err(FrfError::Singular { .. })
    ));

    let mut floating = Model::los_alamos();
    let l = floating.node_index("L").unwrap();
    floating.connections.retain(|c| c.a != l && c.b != l);
    match FrfSolver::new(&floating) {
        Err(FrfError::Unconnected { node }) => assert_eq!(node, "L"),
        other => panic!("{other:?}"),
    }
    let mut undriven = Model::los_alamos();
    undriven.driven.clear();
    assert!(matches!(
        FrfSolver::new(&undriven),
        Err(FrfError::NoDrivenNodes)
    ));
}

fn frf_for_plots() -> (Frf, Frf, Frf) {
    let lines = Band::default().lines().unwrap();
    let f = |m: &Model| frf::transfer_functions(m, "8", &lines).unwrap();
    (
        f(&Model::los_alamos()),
        f(&variant(&["56lb@5-8"], None)),
        f(&variant(&["112lb@5-8"], None)),
    )
}

/// Plots like Figs 6-3/6-12 and 6-21/6-22, kept in the target directory for looking at.
#[test]
fn plots_render_svg_and_png() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue_3_plots");
    let (base, m56, m112) = frf_for_plots();
    channels_plot(
        &base,
        &["A", "G", "C", "E", "2", "5", "8"],
        "Transfer functions re control 8 (cf. Fig 6-3)",
    )
    .write_both(&dir, "frf_channels")
    .unwrap();
    let v = [
        ("no mass", &base),
        ("56 lb at 5-8", &m56),
        ("112 lb at 5-8", &m112),
    ];
    for ch in ["2", "5"] {
        variants_plot(
            &v,
            ch,
            &format!("Channel {ch} re control 8, masses between 5 and 8"),
        )
        .write_both(&dir, &format!("frf_masses_{ch}"))
        .unwrap();
    }
    for stem in ["frf_channels", "frf_masses_2", "frf_masses_5"] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("Frequency (Hz)"),
            "{stem}.svg"
        );
    }
}

/// `slipsim frf` writes the CSV layout, JSON keys and plots it promises.
#[test]
fn cli_frf_outputs() {
    let dir = temp_dir("frf-ok");
    let csv = dir.join("h.csv");
    let plots = dir.join("plots");
    let out = slipsim(&[
        "frf",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
        "--mass",
        "56lb@5-8",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["control"], "8");
    assert_eq!(j["frequency_hz"].as_array().unwrap().len(), 1991);
    assert_eq!(
        j["channels"]["A"]["magnitude"].as_array().unwrap().len(),
        1991
    );
    assert_eq!(
        j["channels"]["A"]["phase_deg"].as_array().unwrap().len(),
        1991
    );
    assert!(j["notches"]["A"][0]["frequency_hz"].as_f64().unwrap() > 300.0);
    assert!(j["notches"]["A"][0]["depth_db"].as_f64().unwrap() > 10.0);
    assert!(j["notches"]["8"].as_array().unwrap().is_empty());
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("frequency_hz,A,A_phase_deg,B,B_phase_deg,G,G_phase_deg,H,"),
        "{header}"
    );
    assert!(header.ends_with(",9,9_phase_deg"), "{header}");
    assert_eq!(text.lines().count(), 1992);
    for stem in ["frf_channels", "frf_variant_2", "frf_variant_5"] {
        for ext in ["svg", "png"] {
            assert!(
                plots.join(format!("{stem}.{ext}")).is_file(),
                "{stem}.{ext}"
            );
        }
    }
    // Text table in load-path order.
    let out = slipsim(&["frf"]);
    let t = String::from_utf8_lossy(&out.stdout);
    let pos = |ch: &str| {
        t.find(&format!("\n{ch:>7} "))
            .unwrap_or_else(|| panic!("{ch} in\n{t}"))
    };
    assert!(
        pos("A") < pos("G") && pos("G") < pos("C") && pos("C") < pos("E") && pos("E") < pos("1")
    );
    assert!(t.contains("422.3"), "{t}");
}

/// Bad input: exit 2, a message, and nothing written.
#[test]
fn cli_frf_bad_input_exits_2_and_writes_nothing() {
    let cases: [(&str, &[&str], &str); 9] = [
        ("unknown-channel", &["--control", "Z"], "unknown channel"),
        ("band-zero", &["--band", "0:2000"], "above 0"),
        ("band-negative", &["--band", "-10:2000"], "above 0"),
        ("band-reversed", &["--band", "2000:10"], "reversed"),
        ("band-inf", &["--band", "10:inf"], "finite"),
        ("band-form", &["--band", "10-2000"], "START:STOP"),
        ("df-zero", &["--df", "0"], "line spacing"),
        ("df-negative", &["--df", "-1"], "line spacing"),
        ("mass-unknown-node", &["--mass", "56lb@5-Q"], "unknown node"),
    ];
    for (name, extra, msg) in cases {
        let dir = temp_dir(&format!("frf-bad-{name}"));
        let csv = dir.join("h.csv");
        let plots = dir.join("plots");
        let mut args = vec![
            "frf",
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            plots.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = slipsim(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(msg), "{name}: message {err}");
        assert!(out.stdout.is_empty(), "{name}: stdout");
        assert_eq!(file_count(&dir), 0, "{name}: files written");
    }
}
