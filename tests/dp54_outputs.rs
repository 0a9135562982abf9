//! dp54 controls the error of the outputs it reports (issue 22 item 10): at its default
//! tolerance (rtol 1e-6) every channel's acceleration, accelerations of the stiff nodes G/H
//! included, and the shaker force differ from the exact integrator's by at most 1e-4 of that
//! output's rms (rms of the difference). Before, its norm held only displacements and velocities
//! and G/H were 2.6 % rms off. Both drive paths (the ideal shaker's prescribed acceleration,
//! the physical shaker's volts), modal and physical coordinates.

use slipsim::model::{DriveKind, Model};
use slipsim::sim::{IntegratorKind, SimOptions, drive, simulate};
use slipsim::units::G;

const SEED: u64 = 11;
const FS: f64 = 8192.0;
/// The bound on each output's rms difference, relative to its rms.
const TOL: f64 = 1e-4;

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn check(kind: DriveKind, level: f64, modal: bool) {
    let m = Model::los_alamos();
    let u = drive::white_noise((0.5 * FS) as usize, FS, 10.0, 2000.0, level, SEED);
    let base = SimOptions {
        outputs: m.channels.iter().map(|c| c.node).collect(),
        drive: kind,
        modal_coordinates: modal,
        ..SimOptions::default()
    };
    let exact = simulate(&m, &base, &u).unwrap();
    let dp = simulate(
        &m,
        &SimOptions {
            integrator: IntegratorKind::Dp54,
            ..base.clone()
        },
        &u,
    )
    .unwrap();
    let series = m
        .channels
        .iter()
        .map(|c| c.name.as_str())
        .zip(dp.accel.iter().zip(&exact.accel))
        .chain([("force", (&dp.force, &exact.force))]);
    let mut worst = ("", 0.0_f64);
    for (name, (a, b)) in series {
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        let rel = rms(&d) / rms(b);
        eprintln!("{kind:?} modal {modal}: {name}: rms difference {rel:.2e} of rms");
        if rel > worst.1 {
            worst = (name, rel);
        }
    }
    assert!(
        worst.1 <= TOL,
        "{kind:?}, modal {modal}: channel {} differs by {:.3e} of its rms (bound {TOL:e})",
        worst.0,
        worst.1
    );
}

#[test]
fn dp54_outputs_within_1e_4_on_the_ideal_shaker() {
    check(DriveKind::Acceleration, G, true);
}

#[test]
fn dp54_outputs_within_1e_4_on_the_physical_shaker() {
    check(DriveKind::Voltage, 0.1, true);
}

#[test]
fn dp54_outputs_within_1e_4_in_physical_coordinates() {
    check(DriveKind::Acceleration, G, false);
}
