//! Modal identification from drive-referenced FRFs and model updating from modes (issue #25):
//! synthetic FRFs of the default model and of a variant, whose modes are known from the closed
//! form of the same system as driven ([`slipsim::modal::driven`]), with 1 % and 5 % complex
//! noise; goldens from an independent numpy implementation; bad input through the CLI.

mod common;

use slipsim::frf::{Band, FrfSolver};
use slipsim::modal::driven::{DrivenModes, driven_modes};
use slipsim::modal::ident::synthetic::{add_noise, drive_referenced};
use slipsim::modal::ident::{FrfData, IdentParams, Identification, identify, mac};
use slipsim::model::Model;

const SEED_1PCT: u64 = 2501;
const SEED_5PCT: u64 = 2505;

fn lines() -> Vec<f64> {
    Band {
        start_hz: 10.0,
        stop_hz: 2000.0,
        df_hz: 1.0,
    }
    .lines()
    .unwrap()
}

/// The exact modes at the data's channels: (frequency, ζ, shape over the FRFs) of the excited
/// modes inside the band.
fn truth(model: &Model, data: &FrfData) -> (DrivenModes, Vec<(f64, f64, Vec<faer::c64>)>) {
    let dm = driven_modes(model).unwrap();
    let (lo, hi) = (data.frequency_hz[0], *data.frequency_hz.last().unwrap());
    let t = dm
        .modes
        .iter()
        .filter(|m| m.excited && m.frequency_hz > lo && m.frequency_hz < hi)
        .map(|m| {
            let shape = data
                .channels
                .iter()
                .map(|c| m.residues[dm.node(&c.response).unwrap()])
                .collect();
            (m.frequency_hz, m.damping_ratio, shape)
        })
        .collect();
    (dm, t)
}

fn report(case: &str, id: &Identification, t: &[(f64, f64, Vec<faer::c64>)]) {
    for m in &id.modes {
        println!(
            "{case}: id {:.3} Hz zeta {:.5} stable {}",
            m.frequency_hz, m.damping_ratio, m.stable_orders
        );
    }
    for (f, z, s) in t {
        let best = id.modes.iter().min_by(|a, b| {
            (a.frequency_hz - f)
                .abs()
                .total_cmp(&(b.frequency_hz - f).abs())
        });
        match best {
            Some(m) => println!(
                "{case}: true {f:.3} Hz zeta {z:.5} -> df {:.4} %, dzeta {:.2} %, MAC {:.5}",
                100.0 * (m.frequency_hz - f) / f,
                100.0 * (m.damping_ratio - z) / z,
                mac(&m.residues, s)
            ),
            None => println!("{case}: true {f:.3} not found"),
        }
    }
}

#[test]
fn explore() {
    let model = Model::los_alamos();
    let mut data = drive_referenced(&model, &lines()).unwrap();
    let (_, t) = truth(&model, &data);
    let id = identify(&data, &IdentParams::default()).unwrap();
    report("clean", &id, &t);
    add_noise(&mut data, 0.05, SEED_5PCT);
    let id = identify(&data, &IdentParams::default()).unwrap();
    report("5%", &id, &t);
    let _ = (SEED_1PCT, FrfSolver::new(&model));
}

#[test]
fn explore_edge() {
    let model = Model::los_alamos();
    let mut data = drive_referenced(&model, &lines()).unwrap();
    add_noise(&mut data, 0.05, SEED_5PCT);
    let id = identify(
        &data,
        &IdentParams {
            max_order: 60,
            ..IdentParams::default()
        },
    )
    .unwrap();
    report("5%-60", &id, &truth(&model, &data).1);
    let l2: Vec<f64> = (10..=2400).map(|f| f as f64).collect();
    for (p, seed) in [(0.01, SEED_1PCT), (0.05, SEED_5PCT)] {
        let mut data = drive_referenced(&model, &l2).unwrap();
        add_noise(&mut data, p, seed);
        for order in [40, 60] {
            let t0 = std::time::Instant::now();
            let id = identify(
                &data,
                &IdentParams {
                    max_order: order,
                    ..IdentParams::default()
                },
            )
            .unwrap();
            println!("2400 {p} {order}: {:?} {:?}", t0.elapsed(), id.refinement);
            report(&format!("2400-{p}-{order}"), &id, &truth(&model, &data).1);
        }
    }
    for o in &id.stabilization.orders {
        let s: Vec<String> = o
            .poles
            .iter()
            .filter(|p| p.pole.frequency_hz > 1400.0)
            .map(|p| {
                format!(
                    "{:.1}/{:.4}{}",
                    p.pole.frequency_hz,
                    p.pole.damping_ratio,
                    p.status.symbol()
                )
            })
            .collect();
        println!("order {}: {}", o.order, s.join(" "));
    }
}
