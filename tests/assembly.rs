//! One assembly behind every command: a file is read once into `model::Assembly` (the lumped
//! model or the hybrid FE model), what the two kinds take differently is answered by the
//! assembly, and the commands report it the same way; the table's reduction is computed once
//! and shared by every variant; the frequency-range flags share one grammar, units accepted.

use slipsim::control::{RunOptions, Status, TestSpec, run_assembly, run_test};
use slipsim::model::assembly::StabilityError;
use slipsim::model::{Assembly, DriveKind, Model};

mod common;
use common::slipsim;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/kimball-fe.toml");

fn hybrid() -> Assembly {
    Assembly::load(Some(std::path::Path::new(EXAMPLE))).expect("the example loads")
}

#[test]
fn the_hybrid_example_is_one_assembly_that_says_what_it_lacks() {
    let a = hybrid();
    assert_eq!(a.kind_name(), "hybrid FE model");
    assert!(a.as_hybrid().is_some() && a.as_lumped().is_none());
    assert_eq!(a.sha256().len(), 64);
    // Table channels read points along an axis; lumped channels their node.
    let i8 = a.channel_index("8").unwrap();
    assert_eq!(a.channel_where(i8), "8:x");
    assert!(a.channel_on_table(i8));
    let ia = a.channel_index("A").unwrap();
    assert_eq!(a.channel_where(ia), "A");
    assert!(!a.channel_on_table(ia));
    // Both drives; the slide-and-bang joint is refused with the reason.
    assert!(a.supports(DriveKind::Acceleration, false).is_ok());
    let e = a.supports(DriveKind::Acceleration, true).unwrap_err();
    assert!(e.0.contains("slide-and-bang"), "{e}");
    let e = a.supports(DriveKind::Voltage, true).unwrap_err();
    assert!(e.0.contains("slide-and-bang"), "{e}");
    assert!(a.supports(DriveKind::Voltage, false).is_ok());
    let e = a.lumped_only("correlate").unwrap_err();
    assert!(e.0.contains("correlate") && e.0.contains("lumped"), "{e}");
    // The lumped default takes everything.
    let d = Assembly::embedded_default();
    assert!(d.supports(DriveKind::Acceleration, true).is_ok());
    assert!(d.lumped_only("correlate").is_ok());
}

#[test]
fn one_reduction_serves_every_variant() {
    let a = hybrid();
    let mut b = a.clone();
    b.add_test_mass("spec", 25.0, ["5", "8"]).unwrap();
    b.scale_pin_joint(Some(0.9), None).unwrap();
    let ra = a.reduced().unwrap().expect("a hybrid has a reduction");
    let rb = b.reduced().unwrap().expect("a hybrid has a reduction");
    // Computed once (by `a`), the variant's is the same value in memory.
    assert!(std::ptr::eq(ra, rb), "the variant reduced the table again");
    // The variant's system has the new node; the base's does not.
    let na = a
        .hybrid_system(DriveKind::Voltage)
        .unwrap()
        .unwrap()
        .sys
        .n();
    let nb = b
        .hybrid_system(DriveKind::Voltage)
        .unwrap()
        .unwrap()
        .sys
        .n();
    assert_eq!(nb, na + 1);
}

#[test]
fn the_stability_check_refuses_soft_pins_on_the_hybrid_only() {
    // Kimball example: the yaw mode leans on the pin springs against the driver bar's negative
    // F–E spring and goes unstable at 0.70 (README); the lumped model has no yaw.
    let mut a = hybrid();
    a.scale_pin_joint(Some(0.5), None).unwrap();
    match a.check_stable() {
        Err(StabilityError::Unstable { kind, lowest }) => {
            assert_eq!(kind, "hybrid model");
            assert!(lowest < 0.0, "{lowest}");
        }
        other => panic!("expected unstable, got {other:?}"),
    }
    let mut a = hybrid();
    a.scale_pin_joint(Some(0.8), None).unwrap();
    a.check_stable().unwrap();
    let mut d = Assembly::embedded_default();
    d.scale_pin_joint(Some(0.5), None).unwrap();
    d.check_stable().unwrap();
}

/// `run_test` on a model and `run_assembly` on the same model as an assembly are one path:
/// the same records to the bit.
#[test]
fn run_on_an_assembly_is_run_on_its_model() {
    let m = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&m);
    spec.duration_s = 1.0;
    let opts = RunOptions::default();
    let a = run_test(&m, &spec, &opts, |_| {}).unwrap();
    let b = run_assembly(&Assembly::from_model(m.clone()), &spec, &opts, |_| {}).unwrap();
    assert_eq!(a.status, Status::Complete);
    assert_eq!(a.loops.len(), b.loops.len());
    for (x, y) in a.loops.iter().zip(&b.loops) {
        for (u, v) in [
            (x.control_grms_g, y.control_grms_g),
            (x.drive_rms_g, y.drive_rms_g),
            (x.force_rms_lbf, y.force_rms_lbf),
            (x.error_rms_db, y.error_rms_db),
        ] {
            assert_eq!(u.to_bits(), v.to_bits(), "loop {}", x.index);
        }
    }
}

/// Every frequency-range flag takes units (`kHz`, `Hz`) or bare numbers in Hz, one grammar.
#[test]
fn band_flags_take_units() {
    let plain = slipsim(&["frf", "--band", "10:2000", "--df", "10", "--json"]);
    assert!(
        plain.status.success(),
        "{}",
        String::from_utf8_lossy(&plain.stderr)
    );
    for band in ["10Hz:2kHz", "0.01 kHz:2000 Hz", "10:2kHz"] {
        let o = slipsim(&["frf", "--band", band, "--df", "10", "--json"]);
        assert!(
            o.status.success(),
            "{band}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(o.stdout, plain.stdout, "--band {band}");
    }
    // A frequency in the wrong dimension is refused naming the flag.
    let o = slipsim(&["frf", "--band", "10:2000 V", "--json"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--band") && err.contains("2000 V"), "{err}");
    // `simulate --white` takes the same grammar (checked before any work: bad ends exit 2).
    let dir = common::temp_dir("assembly-white");
    let o = slipsim(&[
        "simulate",
        "--white",
        "2kHz:10Hz",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--white"));
    assert!(!dir.join("o").exists(), "nothing written");
}

/// A command that takes lumped models only says so on a hybrid file, exit 2.
#[test]
fn lumped_only_commands_refuse_the_hybrid_by_name() {
    let dir = common::temp_dir("assembly-correlate");
    let measured = dir.join("m.csv");
    std::fs::write(&measured, "frequency_hz,8,8_phase_deg\n10,1,0\n20,1,0\n").unwrap();
    let o = slipsim(&["correlate", measured.to_str().unwrap(), EXAMPLE]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("correlate") && err.contains("lumped model only"),
        "{err}"
    );
}

/// `frf` relative to a control set on either kind, one path: the set's combined reference r
/// has the mean PSD of its channels (the analyzer's average), so |H_7|² + |H_9|² = 2 at every
/// line, on the lumped model (FrfSolver) and on the hybrid (the reduced system's direct solve)
/// alike (1e-9: round-off of the division by r); one channel is the single-channel path (|H| = 1).
#[test]
fn a_control_set_on_the_hybrid_is_combined_as_on_the_lumped_model() {
    use slipsim::control::Strategy;
    use slipsim::control::reference::assembly_transfer;
    use slipsim::frf::NotchParams;
    let set = ["7".to_string(), "9".to_string()];
    let lines: Vec<f64> = (1..=40).map(|k| 50.0 * k as f64).collect();
    for asm in [hybrid(), Assembly::embedded_default()] {
        let t = assembly_transfer(
            &asm,
            &set,
            Strategy::Average,
            &lines,
            &NotchParams::default(),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", asm.kind_name()));
        assert_eq!(t.frf.control, "7+9 averaged");
        let h = |c: &str| &t.frf.channel(c).unwrap().h;
        for k in 0..lines.len() {
            let s = h("7")[k].norm_sqr() + h("9")[k].norm_sqr();
            assert!(
                (s - 2.0).abs() < 1e-9,
                "{} at {} Hz: |H7|²+|H9|² = {s}",
                asm.kind_name(),
                lines[k]
            );
        }
        // Every channel has its notch list; the set's channels are not a lone control.
        assert_eq!(t.notches.len(), asm.channel_names().len());
    }
    // One channel on the hybrid is the single-channel path.
    let one = assembly_transfer(
        &hybrid(),
        &set[..1],
        Strategy::Single,
        &lines,
        &NotchParams::default(),
    )
    .unwrap();
    assert!(
        one.frf
            .channel("7")
            .unwrap()
            .h
            .iter()
            .all(|v| (v.norm_sqr() - 1.0).abs() < 1e-12)
    );
}
