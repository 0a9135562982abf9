//! What a run says when it ends and while it runs: `summary.json`'s figures from the run's
//! records ([`summarize`]) and how far a run is ([`RunProgress`]).
//!
//! Units as in [`super::run::LoopRecord`]: g, lbf, in, V, A; dB; s.

use serde::Serialize;

use super::options::RunOptions;
use super::run::Status;
use super::run::{LoopRecord, RunResult};
use super::spec::{Strategy, TestSpec};
use crate::sim::IntegratorKind;
use crate::units::G;

/// `summary.json`.
#[derive(Debug, Serialize)]
pub struct Summary {
    /// "complete", "aborted" or "interrupted" (Ctrl-C: what was measured until then).
    pub status: Status,
    /// Why it stopped.
    pub reason: String,
    /// Loops run (pre-test excluded).
    pub loops: usize,
    /// Pre-test loops of fast initial equalization.
    pub pretest_loops: usize,
    /// Full level reached.
    pub full_level_reached: bool,
    /// First loop at full level with every line inside the alarm band.
    pub loops_to_tolerance: Option<usize>,
    /// Level of the last loop, dB.
    pub final_level_db: f64,
    /// Control error of the last loop's C^E, dB.
    pub control_error_db: ErrorDb,
    /// Grms of the reference at full level and of the last C^E, g.
    pub grms: Grms,
    /// Drive of the last loop.
    pub drive: DriveFig,
    /// Shaker figures of the last loop.
    pub shaker: ShakerFig,
    /// Largest figures over the run.
    pub max_over_run: MaxFig,
    /// What drove the test: `voltage` (the physical drive path) or `acceleration` (the ideal
    /// shaker).
    pub drive_kind: crate::model::DriveKind,
    /// The shaker and its amplifier.
    pub shaker_name: String,
    /// Every rig limit over the whole run: its maximum (pre-test included), rating, unit and
    /// margin; `sample_peak_max` beside the k·σ values.
    pub limits: std::collections::BTreeMap<String, crate::control::run::LimitMax>,
    /// k of the k·σ peak checks.
    pub crest_factor: f64,
    /// Control channels and strategy.
    pub control: Vec<String>,
    /// Strategy.
    pub strategy: Strategy,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Slide-and-bang gap, m.
    pub joint_gap_m: Option<f64>,
    /// Seed.
    pub seed: u64,
    /// Simulated seconds (pre-test included).
    pub simulated_s: f64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// Control error.
#[derive(Debug, Serialize)]
pub struct ErrorDb {
    /// Largest |error|, dB.
    pub max: f64,
    /// rms error, dB.
    pub rms: f64,
}
/// Grms.
#[derive(Debug, Serialize)]
pub struct Grms {
    /// Reference at full level, g.
    pub reference: f64,
    /// Control (C^E of the last loop), g.
    pub control: f64,
}
/// Drive.
#[derive(Debug, Serialize)]
pub struct DriveFig {
    /// Armature acceleration rms, g.
    pub rms_g: f64,
    /// Armature acceleration sample peak, g.
    pub peak_g: f64,
    /// Controller drive rms, V (physical drive path).
    pub rms_v: Option<f64>,
}
/// Shaker.
#[derive(Debug, Serialize)]
pub struct ShakerFig {
    /// Force rms, lbf.
    pub force_rms_lbf: f64,
    /// Force k·σ, lbf.
    pub force_peak_lbf: f64,
    /// Stroke, in pk-pk.
    pub stroke_pp_in: f64,
    /// Amplifier output voltage rms, V (physical drive path).
    pub amplifier_voltage_rms_v: Option<f64>,
    /// Coil current rms, A.
    pub amplifier_current_rms_a: Option<f64>,
    /// Apparent power, VA.
    pub amplifier_power_va: Option<f64>,
}
/// Maxima over the run.
#[derive(Debug, Serialize)]
pub struct MaxFig {
    /// Drive rms, g.
    pub drive_rms_g: f64,
    /// Drive peak, g.
    pub drive_peak_g: f64,
    /// Force rms, lbf.
    pub force_rms_lbf: f64,
    /// Stroke, in pk-pk.
    pub stroke_pp_in: f64,
    /// Control Grms (C^E), g.
    pub control_grms_g: f64,
}

/// The summary of a result.
pub fn summarize(
    res: &RunResult,
    spec: &TestSpec,
    opts: &RunOptions,
    shaker_name: &str,
) -> Summary {
    let main: Vec<&LoopRecord> = res.loops.iter().filter(|l| !l.pretest).collect();
    let last = main.last().copied();
    let fmax = |f: fn(&LoopRecord) -> f64| main.iter().map(|l| f(l)).fold(0.0f64, f64::max);
    Summary {
        status: res.status,
        reason: res.reason.clone(),
        loops: main.len(),
        pretest_loops: res.loops.len() - main.len(),
        full_level_reached: res.full_level_reached,
        loops_to_tolerance: res.loops_to_tolerance,
        final_level_db: last.map_or(f64::NAN, |l| l.level_db),
        control_error_db: ErrorDb {
            max: last.map_or(f64::NAN, |l| l.error_max_db),
            rms: last.map_or(f64::NAN, |l| l.error_rms_db),
        },
        grms: Grms {
            reference: spec.reference_grms() / G,
            control: last.map_or(f64::NAN, |l| l.control_grms_g),
        },
        drive: DriveFig {
            rms_g: last.map_or(f64::NAN, |l| l.drive_rms_g),
            peak_g: last.map_or(f64::NAN, |l| l.drive_peak_g),
            rms_v: last.and_then(|l| l.drive_rms_v),
        },
        shaker: ShakerFig {
            force_rms_lbf: last.map_or(f64::NAN, |l| l.force_rms_lbf),
            force_peak_lbf: last.map_or(f64::NAN, |l| l.force_peak_lbf),
            stroke_pp_in: last.map_or(f64::NAN, |l| l.stroke_pp_in),
            amplifier_voltage_rms_v: last.and_then(|l| l.amplifier_voltage_rms_v),
            amplifier_current_rms_a: last.and_then(|l| l.amplifier_current_rms_a),
            amplifier_power_va: last.and_then(|l| l.amplifier_power_va),
        },
        max_over_run: MaxFig {
            drive_rms_g: fmax(|l| l.drive_rms_g),
            drive_peak_g: fmax(|l| l.drive_peak_g),
            force_rms_lbf: fmax(|l| l.force_rms_lbf),
            stroke_pp_in: fmax(|l| l.stroke_pp_in),
            control_grms_g: fmax(|l| l.control_grms_g),
        },
        drive_kind: res.drive,
        shaker_name: shaker_name.to_string(),
        limits: res.limits.iter().cloned().collect(),
        crest_factor: spec.limits.crest_factor,
        control: spec.control.clone(),
        strategy: spec.strategy,
        integrator: opts.integrator,
        joint_gap_m: res.joint_gap_m,
        seed: opts.seed,
        simulated_s: res.simulated_s,
        wall_s: res.wall_s,
    }
}

/// How far the run is: loops held at full level out of the loops the test time needs, and the
/// test time. Fed every loop record; the position never exceeds the total (the loops before
/// full level, whose number nobody knows in advance, do not count).
#[derive(Debug, Clone, PartialEq)]
pub struct RunProgress {
    loop_s: f64,
    /// Loops at full level the test time needs (as the supervisor counts them).
    pub total: u64,
    full_loops: u64,
    /// Test time at the end of the last loop, s.
    pub elapsed_s: f64,
}

impl RunProgress {
    /// For `spec` (its test time and loop length).
    pub fn new(spec: &TestSpec) -> RunProgress {
        RunProgress {
            loop_s: spec.loop_seconds(),
            total: (spec.duration_s / spec.loop_seconds()).ceil() as u64,
            full_loops: 0,
            elapsed_s: 0.0,
        }
    }

    /// Count one loop.
    pub fn observe(&mut self, l: &LoopRecord) {
        if !l.pretest && l.level_db >= 0.0 {
            self.full_loops += 1;
        }
        self.elapsed_s = l.elapsed_s;
    }

    /// Loops held at full level, at most [`RunProgress::total`].
    pub fn position(&self) -> u64 {
        self.full_loops.min(self.total)
    }

    /// Test time still to hold at full level, s (never negative).
    pub fn remaining_s(&self) -> f64 {
        (self.total - self.position()) as f64 * self.loop_s
    }
}
