//! The physical drive path (issue #20): the electrodynamic shaker and its amplifier, the drive in
//! volts, and the rig's real limits.
//!
//! `ideal_shaker_is_bit_identical` compares a run on the thesis's prescribed armature
//! acceleration (`--shaker ideal`, today's acceleration limit set explicitly) with the records
//! written by the commit before the drive path existed (0f9589d): `tests/data/run_ideal_0f9589d.json`
//! was made by `make_ideal_golden` at that commit (run it with `--ignored` and
//! `SLIPSIM_WRITE_GOLDEN=1` to see how).

mod common;

use slipsim::control::{RunOptions, TestSpec, run_test};
use slipsim::model::Model;

/// The golden cases: (name, control channel, full-level test time, s).
const GOLDEN_CASES: [(&str, &str, f64); 2] = [("control8", "8", 6.0), ("control2", "2", 6.0)];

/// Path of the golden records.
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/run_ideal_0f9589d.json");

fn golden_run(control: &str, duration_s: f64) -> serde_json::Value {
    let model = Model::los_alamos();
    let mut spec = TestSpec::table_4_4(&model);
    spec.control = vec![control.to_string()];
    spec.duration_s = duration_s;
    let res = run_test(&model, &spec, &RunOptions::default(), |_| {}).unwrap();
    let mut v = serde_json::to_value(&res).unwrap();
    v.as_object_mut().unwrap().remove("wall_s");
    v
}

/// Writes the golden (at 0f9589d it wrote `tests/data/run_ideal_0f9589d.json`).
#[test]
#[ignore]
fn make_ideal_golden() {
    if std::env::var("SLIPSIM_WRITE_GOLDEN").is_err() {
        return;
    }
    let mut all = serde_json::Map::new();
    for (name, control, d) in GOLDEN_CASES {
        all.insert(name.to_string(), golden_run(control, d));
    }
    std::fs::write(GOLDEN, serde_json::to_string(&all).unwrap()).unwrap();
}
