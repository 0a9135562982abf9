//! Issue 24, items 1–2: the advisor's objective on its full default candidate set. The
//! specimen's input (the mean of its attachment nodes) is recomputed here from the slow
//! closed-form twin ([`slipsim::frf::naive::node_response`]), not read from the advisor's fields:
//! the pick's rms dB deviation over the band is within the near-tie margin of the best feasible
//! candidate's, and within a near tie control on or next to the specimen ranks above control
//! farther away.

#![allow(clippy::disallowed_methods)] // test arithmetic: std is independent of crate::math

mod common;

use std::collections::HashMap;

use common::assert_close;
use slipsim::control::Strategy;
use slipsim::frf::{c64, naive::node_response};
use slipsim::model::Model;
use slipsim::model::file::TestDoc;
use slipsim::study::advise::{Advice, AdviseParams, ControlSet, NEAR_TIE_DB, advise};
use slipsim::units::LB;

const GRID: [[&str; 3]; 3] = [["1", "2", "3"], ["4", "5", "6"], ["7", "8", "9"]];

fn pos(label: &str) -> (i32, i32) {
    for (r, row) in GRID.iter().enumerate() {
        if let Some(c) = row.iter().position(|x| *x == label) {
            return (r as i32, c as i32);
        }
    }
    panic!("{label} is not on the grid")
}

/// Largest Manhattan distance of a control channel to the nearer attachment node.
fn separation(spec: &str, control: &[String]) -> i32 {
    let (a, b) = spec.split_once('-').unwrap();
    let (pa, pb) = (pos(a), pos(b));
    let d = |p: (i32, i32), q: (i32, i32)| (p.0 - q.0).abs() + (p.1 - q.1).abs();
    control
        .iter()
        .map(|c| d(pos(c), pa).min(d(pos(c), pb)))
        .max()
        .unwrap()
}

type Key = (String, Vec<String>, String);

/// rms over 10–2000 Hz (1 Hz) of 10·log10(|(Ẍ_a + Ẍ_b)/2|² / G), G the control combination,
/// for every location of `advice` and every control set, from the explicit-inverse response.
fn independent_rms(model: &Model, advice: &Advice, mass: f64) -> HashMap<Key, f64> {
    let lines: Vec<f64> = (10..=2000).map(f64::from).collect();
    let mut locs: Vec<String> = advice
        .candidates
        .iter()
        .map(|c| c.specimen.clone())
        .collect();
    locs.sort();
    locs.dedup();
    let mut out = HashMap::new();
    for loc in locs {
        let (a, b) = loc.split_once('-').unwrap();
        let mut m = model.clone();
        let (ia, ib) = (m.node_index(a).unwrap(), m.node_index(b).unwrap());
        let name = m.test_mass_name(a, b);
        m.add_test_mass(&name, mass, [ia, ib], None, None);
        let x: Vec<Vec<c64>> = lines
            .iter()
            .map(|&f| node_response(&m, f).unwrap())
            .collect();
        for c in advice.candidates.iter().filter(|c| c.specimen == loc) {
            let nodes: Vec<usize> = c
                .control
                .iter()
                .map(|ch| m.channels[m.channel_index(ch).unwrap()].node)
                .collect();
            let mut sum = 0.0;
            for xj in &x {
                let p: Vec<f64> = nodes.iter().map(|&n| xj[n].norm_sqr()).collect();
                let g = match c.strategy {
                    Strategy::Maximum => p.iter().copied().fold(0.0, f64::max),
                    _ => p.iter().sum::<f64>() / p.len() as f64,
                };
                let input = ((xj[ia] + xj[ib]) * 0.5).norm_sqr();
                sum += (10.0 * (input / g).log10()).powi(2);
            }
            out.insert(
                (
                    c.specimen.clone(),
                    c.control.clone(),
                    format!("{:?}", c.strategy),
                ),
                (sum / lines.len() as f64).sqrt(),
            );
        }
    }
    out
}

fn key(c: &slipsim::study::advise::Candidate) -> Key {
    (
        c.specimen.clone(),
        c.control.clone(),
        format!("{:?}", c.strategy),
    )
}

/// Check the pick and the near-tie order of `advice` against the independent numbers.
fn check(case: &str, advice: &Advice, rms: &HashMap<Key, f64>) {
    let best = advice
        .candidates
        .iter()
        .filter(|c| c.feasible)
        .map(|c| rms[&key(c)])
        .fold(f64::INFINITY, f64::min);
    let rec = advice
        .recommendation
        .as_ref()
        .expect("a feasible candidate");
    let pick = rms[&(
        rec.specimen.clone(),
        rec.control.clone(),
        format!("{:?}", rec.strategy),
    )];
    eprintln!(
        "{case}: pick {} / {:?} {:?}: {pick:.3} dB; best feasible {best:.3} dB",
        rec.specimen, rec.control, rec.strategy
    );
    assert!(
        pick <= best + NEAR_TIE_DB,
        "{case}: the pick's input rms {pick:.3} dB is more than {NEAR_TIE_DB} dB above the best feasible {best:.3} dB"
    );
    // The advisor's own field agrees with the slow twin (the fast path's check).
    for c in &advice.candidates {
        assert_close(
            &format!("{case}: input rms of {:?}", key(c)),
            c.input.rms_db,
            rms[&key(c)],
            1e-9,
            1e-6,
        );
    }
    // Near tie: every candidate with control on or next to the specimen ranks above every one
    // with control farther away.
    let tie: Vec<(usize, i32)> = advice
        .candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.feasible && rms[&key(c)] <= best + NEAR_TIE_DB)
        .map(|(i, c)| (i, separation(&c.specimen, &c.control)))
        .collect();
    let last_near = tie.iter().filter(|(_, d)| *d <= 1).map(|(i, _)| *i).max();
    let first_far = tie.iter().filter(|(_, d)| *d > 1).map(|(i, _)| *i).min();
    if let (Some(n), Some(f)) = (last_near, first_far) {
        assert!(
            n < f,
            "{case}: in the near tie, rank {} has control next to the specimen but ranks below rank {} with control farther away",
            n + 1,
            f + 1
        );
    }
    // Feasible before infeasible.
    let first_bad = advice.candidates.iter().position(|c| !c.feasible);
    if let Some(b) = first_bad {
        assert!(advice.candidates[b..].iter().all(|c| !c.feasible), "{case}");
    }
}

#[test]
fn the_pick_is_within_the_near_tie_of_the_best_on_the_full_candidate_set() {
    let model = Model::los_alamos();
    for lb in [56.0, 112.0] {
        let params = AdviseParams {
            specimen_mass: lb * LB,
            ..AdviseParams::default()
        };
        let advice = advise(&model, &TestDoc::default(), &params).unwrap();
        assert_eq!(advice.candidates.len(), 12 * 81);
        let rms = independent_rms(&model, &advice, lb * LB);
        check(&format!("{lb} lb, full set"), &advice, &rms);
    }
}

/// A near tie with control far from the specimen the better by its input: specimen at 1–2,
/// control 5,6 averaged (2 grid steps away, 9.11 dB) and 1,2 as a maximum set (on the specimen,
/// 9.44 dB). Control on the specimen ranks first.
#[test]
fn within_a_near_tie_control_next_to_the_specimen_ranks_first() {
    let model = Model::los_alamos();
    let set = |a: &str, b: &str, strategy| ControlSet {
        channels: vec![a.into(), b.into()],
        strategy,
    };
    let params = AdviseParams {
        locations: vec![["1".into(), "2".into()]],
        controls: vec![
            set("5", "6", Strategy::Average),
            set("1", "2", Strategy::Maximum),
        ],
        ..AdviseParams::default()
    };
    let advice = advise(&model, &TestDoc::default(), &params).unwrap();
    let rms = independent_rms(&model, &advice, 56.0 * LB);
    let far = rms[&("1-2".into(), vec!["5".into(), "6".into()], "Average".into())];
    let near = rms[&("1-2".into(), vec!["1".into(), "2".into()], "Maximum".into())];
    assert!(
        far < near && near <= far + NEAR_TIE_DB,
        "not a near tie with the far control better: far {far:.3} dB, near {near:.3} dB"
    );
    assert!(advice.candidates.iter().all(|c| c.feasible));
    check("1-2, two sets", &advice, &rms);
    let rec = advice.recommendation.unwrap();
    assert_eq!(rec.control, ["1", "2"]);
    assert!(advice.candidates[0].near_tie && advice.candidates[1].near_tie);
}

/// The mount resonance is √(2k/m)/2π (≈ 1.8 kHz for 56 lb on 2 × k_85), and every feasible
/// placement's input is notched there.
#[test]
fn mount_resonance_is_reported_and_notches_every_input() {
    let model = Model::los_alamos();
    let advice = advise(&model, &TestDoc::default(), &AdviseParams::default()).unwrap();
    let f = (2.0 * model.test_mass_default.0 / (56.0 * LB)).sqrt() / (2.0 * std::f64::consts::PI);
    assert_close("mount resonance", advice.mount_resonance_hz, f, 0.0, 1e-12);
    assert!((1700.0..1900.0).contains(&f), "{f}");
    for c in advice.candidates.iter().filter(|c| c.feasible) {
        assert!(
            c.input_at_mount_db < -3.0,
            "{} / {:?}: input at the mount resonance {:+.1} dB",
            c.specimen,
            c.control,
            c.input_at_mount_db
        );
    }
}
