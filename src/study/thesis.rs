//! The thesis study (§6.2–6.6, §7.1): every configuration the thesis ran by hand, in one call.
//!
//! Scenarios ([`thesis_scenarios`]): the baseline (control at 8, which is also the "control at 8"
//! case of §6.5.1); control at 5 and at 2; 56 lb and 112 lb masses between 2–5 and between 5–8
//! (§5.4.6: one node with the mass, joined to each table node by k_85 and c_85; the 112 lb case is
//! the two stacked 56 lb plates as one 112 lb node on the same springs); the pin joint at 80 % and
//! 120 % (§6.6); the slide-and-bang joint (Fig. 5-9, gap by the thesis's rule, integrated piecewise exactly).
//!
//! For each scenario: the closed-form transfer functions relative to its control channel on
//! [`StudyParams::band`], every channel's notches (and the test mass node's, if any), the drive
//! demand Ẍ_A/Ẍ_c, and the closed-loop run ([`crate::control::run_test`]) of the given test spec.
//! The baseline and the slide-and-bang scenarios also get a run under the thesis simulation's own
//! protocol ([`thesis_protocol_spec`]: full level from the first loop, no tolerance aborts, §5.4.3),
//! which is what §6.6's "jumps in and out of tolerance" describes. After the scenarios, the
//! channel-2 time response of the linear and the slide-and-bang model under one and the same
//! drive (the baseline's final drive, Figs 6-29/6-30).
//!
//! Every run uses the base seed (common random numbers): two scenarios see the same drive phases,
//! so their differences are the configuration's, not the random draw's, and a parallel study
//! (rayon) gives exactly the serial result. [`findings`] then checks each finding of §6 and §7.1
//! from these numbers; no verdict is written down in advance, and the thresholds are constants
//! of this module that the evidence states.
//!
//! Units: frequencies in Hz, |H| plain ratios (g/g), spectra in g²/Hz (as [`RunResult`]), time
//! responses and drive rms in g, shifts in Hz or % as labelled.

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::control::run::{LoopRecord, RunError, RunResult, Status};
use crate::control::{RunOptions, Strategy, TestSpec, run_test};
use crate::dsp::PsdSynth;
use crate::fe::reduce::Reduced;
use crate::frf::c64;
use crate::frf::{Band, ChannelFrf, Frf, FrfError, FrfSolver, Notch, NotchParams, channel_notches};
use crate::math;
use crate::model::hybrid::{ChannelAt, Hybrid, HybridChannel};
use crate::model::{DriveKind, Model};
use crate::sim::{IntegratorKind, JointKind, SimError, SimOptions, simulate};

use super::subject::Subject;
use crate::units::{G, LB};

/// The load path of Figs 6-3/6-12, shaker to table centre.
pub const LOAD_PATH: [&str; 6] = ["A", "G", "C", "E", "2", "5"];
/// The slip-table channels.
pub const TABLE: [&str; 9] = ["1", "2", "3", "4", "5", "6", "7", "8", "9"];
/// Shaker and fixture channels whose notches the pin joint moves (§6.6: A–H without E, F).
pub const SHAKER_SIDE: [&str; 6] = ["A", "B", "G", "H", "C", "D"];
/// A notch shift within this, %, counts as "unchanged"; beyond it as "moved".
pub const UNCHANGED_PCT: f64 = 0.5;
/// Model-vs-measured first notches within this, %, count as the "quite good" correlation of §7.1.
pub const CORRELATION_PCT: f64 = 10.0;
/// "Near" a frequency the thesis names: within this fraction of it.
pub const NEAR_FRACTION: f64 = 0.10;
/// Control at 5 is "slower" when it needs at least this factor more loops to tolerance.
pub const SLOWER_FACTOR: f64 = 1.10;
/// An |H| above this (6 dB) is a "very large input" or "significant resonance".
pub const LARGE_H: f64 = 2.0;
/// A drive demand at least this factor (6 dB) above the baseline's is an induced anti-resonance.
pub const DEMAND_FACTOR: f64 = 2.0;
/// "Larger amplitudes": an rms ratio nonlinear / linear above this.
pub const LARGER_RMS_RATIO: f64 = 1.10;
/// "Hardly changes the transfer functions": rms difference of the measured H1 at most this, dB.
pub const FRF_UNCHANGED_DB: f64 = 1.0;

/// A test mass as a scenario places it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassPlacement {
    /// Mass, kg.
    pub mass_kg: f64,
    /// The two table nodes it hangs between (Fig. 5-8).
    pub between: [String; 2],
}

/// One configuration of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Short name, used as key and in file names (`baseline`, `mass-56lb-5-8`, …).
    pub name: String,
    /// One line for the report.
    pub description: String,
    /// Control channel.
    pub control: String,
    /// Test masses attached.
    pub masses: Vec<MassPlacement>,
    /// Factor on the pin-joint springs (1 = nominal; §6.6 varies these).
    pub pin_scale: f64,
    /// Factor on the pin-joint dampers (1 = nominal).
    pub pin_damper_scale: f64,
    /// Slide-and-bang pin joint (else linear).
    pub slide_bang: bool,
    /// Also run the test under the thesis simulation's protocol ([`thesis_protocol_spec`]).
    pub thesis_protocol: bool,
}

impl Scenario {
    fn new(name: &str, description: &str, control: &str) -> Scenario {
        Scenario {
            name: name.into(),
            description: description.into(),
            control: control.into(),
            masses: vec![],
            pin_scale: 1.0,
            pin_damper_scale: 1.0,
            slide_bang: false,
            thesis_protocol: false,
        }
    }

    /// The scenario's model: `base` with its masses and pin-joint scale applied.
    ///
    /// # Errors
    /// [`StudyError::UnknownNode`] when the base model lacks a node or channel the scenario uses;
    /// [`StudyError::NoPinJoint`] when it needs a pin joint the model does not define.
    pub fn model(&self, base: &Model) -> Result<Model, StudyError> {
        let mut m = base.clone();
        let unknown = |node: &str| StudyError::UnknownNode {
            scenario: self.name.clone(),
            node: node.to_string(),
        };
        if m.channel_index(&self.control).is_none() {
            return Err(unknown(&self.control));
        }
        for p in &self.masses {
            let a = m
                .node_index(&p.between[0])
                .ok_or_else(|| unknown(&p.between[0]))?;
            let b = m
                .node_index(&p.between[1])
                .ok_or_else(|| unknown(&p.between[1]))?;
            let name = m.test_mass_name(&p.between[0], &p.between[1]);
            m.add_test_mass(&name, p.mass_kg, [a, b], None, None);
        }
        self.apply_pin(&mut m)?;
        Ok(m)
    }

    /// The scenario's pin-joint scales on `m` (the lumped model, or a hybrid's lumped part).
    fn apply_pin(&self, m: &mut Model) -> Result<(), StudyError> {
        let pin_changed = self.pin_scale != 1.0 || self.pin_damper_scale != 1.0;
        if (pin_changed || self.slide_bang) && m.pin_joint.is_empty() {
            return Err(StudyError::NoPinJoint {
                scenario: self.name.clone(),
            });
        }
        if self.pin_scale != 1.0 {
            m.scale_pin_joint(self.pin_scale);
        }
        if self.pin_damper_scale != 1.0 {
            m.scale_pin_joint_dampers(self.pin_damper_scale);
        }
        Ok(())
    }

    /// The scenario's structure on `base`: [`Scenario::model`] on the lumped model; on the
    /// hybrid FE model its masses hang between the table's named points
    /// ([`Hybrid::add_test_mass`], the file's test-mass springs) and the pin joint (in the
    /// lumped part) is scaled; the table's reduction is the base's, since neither changes the
    /// table.
    ///
    /// # Errors
    /// As [`Scenario::model`]; [`StudyError::NotOnHybrid`] for the slide-and-bang joint on the
    /// hybrid; [`StudyError::Placement`] when a mass cannot hang there.
    pub fn structure<'a>(&self, base: Subject<'a>) -> Result<ScenarioStructure<'a>, StudyError> {
        let (hybrid, reduced) = match base {
            Subject::Lumped(m) => return Ok(ScenarioStructure::Lumped(Box::new(self.model(m)?))),
            Subject::Hybrid { hybrid, reduced } => (hybrid, reduced),
        };
        let unknown = |node: &str| StudyError::UnknownNode {
            scenario: self.name.clone(),
            node: node.to_string(),
        };
        if !hybrid.channels.iter().any(|c| c.name == self.control) {
            return Err(unknown(&self.control));
        }
        if self.slide_bang {
            return Err(StudyError::NotOnHybrid {
                scenario: self.name.clone(),
                what: HYBRID_NO_SLIDE_BANG.into(),
            });
        }
        let mut h = hybrid.clone();
        let mut mass_node = None;
        for p in &self.masses {
            for q in &p.between {
                if !h.mesh.points.iter().any(|x| x.name == *q) {
                    return Err(unknown(q));
                }
            }
            let name = h.lumped.test_mass_name(&p.between[0], &p.between[1]);
            let node = h
                .add_test_mass(&name, p.mass_kg, [&p.between[0], &p.between[1]], None, None)
                .map_err(|message| StudyError::Placement {
                    scenario: self.name.clone(),
                    message,
                })?;
            mass_node.get_or_insert(node);
        }
        self.apply_pin(&mut h.lumped)?;
        Ok(ScenarioStructure::Hybrid {
            hybrid: Box::new(h),
            reduced,
            mass_node,
        })
    }
}

/// Why the hybrid FE model has no slide-and-bang scenario.
pub const HYBRID_NO_SLIDE_BANG: &str = "the slide-and-bang pin joint is not modelled on the hybrid FE model (its runs take the linear pin joint only)";

/// A scenario's structure ([`Scenario::structure`]).
#[derive(Debug, Clone)]
pub enum ScenarioStructure<'a> {
    /// The lumped model with the scenario's masses and pin-joint scales.
    Lumped(Box<Model>),
    /// The hybrid FE model with them.
    Hybrid {
        /// The model.
        hybrid: Box<Hybrid>,
        /// Its table's reduction (the base's).
        reduced: &'a Reduced,
        /// The first test mass's node in the lumped part, if any.
        mass_node: Option<usize>,
    },
}

impl ScenarioStructure<'_> {
    /// The lumped part: the whole model, or the hybrid's shaker, fixture, driver bar and masses.
    pub fn lumped(&self) -> &Model {
        match self {
            ScenarioStructure::Lumped(m) => m,
            ScenarioStructure::Hybrid { hybrid, .. } => &hybrid.lumped,
        }
    }
}

/// The thesis's scenarios, in report order.
pub fn thesis_scenarios() -> Vec<Scenario> {
    let mut v = vec![
        Scenario {
            thesis_protocol: true,
            ..Scenario::new(
                "baseline",
                "control at 8, no mass, nominal linear pin joint",
                "8",
            )
        },
        Scenario::new("control-5", "control at 5 (table centre)", "5"),
        Scenario::new("control-2", "control at 2 (inboard centre)", "2"),
    ];
    for (lb, pair) in [
        (56.0, ["2", "5"]),
        (112.0, ["2", "5"]),
        (56.0, ["5", "8"]),
        (112.0, ["5", "8"]),
    ] {
        v.push(Scenario {
            masses: vec![MassPlacement {
                mass_kg: lb * LB,
                between: [pair[0].into(), pair[1].into()],
            }],
            ..Scenario::new(
                &format!("mass-{lb}lb-{}-{}", pair[0], pair[1]),
                &format!(
                    "{lb} lb mass between {} and {}, control at 8",
                    pair[0], pair[1]
                ),
                "8",
            )
        });
    }
    // §6.6 scales the joint's springs; scaling its dampers with them is the sensitivity.
    for pct in [80u32, 120] {
        v.push(Scenario {
            pin_scale: pct as f64 / 100.0,
            ..Scenario::new(
                &format!("pin-{pct}"),
                &format!("pin-joint springs at {pct} % (dampers nominal, §6.6), control at 8"),
                "8",
            )
        });
    }
    for pct in [80u32, 120] {
        v.push(Scenario {
            pin_scale: pct as f64 / 100.0,
            pin_damper_scale: pct as f64 / 100.0,
            ..Scenario::new(
                &format!("pin-{pct}-kc"),
                &format!("pin-joint springs and dampers at {pct} % (sensitivity), control at 8"),
                "8",
            )
        });
    }
    v.push(Scenario {
        slide_bang: true,
        thesis_protocol: true,
        ..Scenario::new(
            "slide-bang",
            "slide-and-bang pin joint (gap: half the linear peak joint deflection), control at 8",
            "8",
        )
    });
    v
}

/// Parameters of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyParams {
    /// Seed of every run's drive phases (common random numbers). Default
    /// [`crate::control::run::DEFAULT_RUN_SEED`].
    pub seed: u64,
    /// Run the scenarios in parallel (rayon). Default true. The result does not depend on it.
    pub parallel: bool,
    /// Band of the closed-form transfer functions. Default 10–2000 Hz at 1 Hz.
    pub band: Band,
    /// Test time at full level of the thesis-protocol runs, s, at most the spec's. Default 32 s
    /// (40 loops of Table 4.4): the linear joint needs about 30 loops from a full-level start to
    /// bring the two lines at the 422 Hz control-point resonance into tolerance, and the
    /// slide-and-bang plant makes these runs the study's slowest part.
    pub thesis_protocol_s: f64,
    /// Length of the time-response simulations, s. Default 0.5 s.
    pub response_s: f64,
    /// Start of the record discarded before the time-response statistics, s. Default 0.1 s.
    pub settle_s: f64,
    /// Window of the time response kept for the figure (the end of the record), s. Default
    /// 0.03 s.
    pub window_s: f64,
    /// Time responses are sampled at this multiple of the analyzer's rate. Default 4
    /// (20 480 Hz for Table 4.4), so the traces show the waveform rather than its samples.
    pub response_oversample: usize,
    /// What the runs drive: `None` (default) the model's `[shaker] drive` (volts into the
    /// amplifier: the physical drive path), or the thesis's prescribed armature acceleration.
    pub drive: Option<DriveKind>,
    /// Number of drive seeds every closed-loop run is repeated with: the base seed (the
    /// primary, whose runs the findings and the report show) and the next ones (`seed + 1`, …),
    /// which give the seed-to-seed scatter. Default [`STUDY_SEEDS`].
    pub seeds: usize,
}

/// Default number of drive seeds of the study's runs ([`StudyParams::seeds`]).
pub const STUDY_SEEDS: usize = 5;

impl StudyParams {
    /// The seeds of the runs, the primary first.
    pub fn seed_list(&self) -> Vec<u64> {
        (0..self.seeds.max(1) as u64)
            .map(|k| self.seed.wrapping_add(k))
            .collect()
    }
}

impl Default for StudyParams {
    fn default() -> Self {
        StudyParams {
            seed: crate::control::run::DEFAULT_RUN_SEED,
            parallel: true,
            band: Band {
                start_hz: 10.0,
                stop_hz: 2000.0,
                df_hz: 1.0,
            },
            thesis_protocol_s: 32.0,
            response_s: 0.5,
            settle_s: 0.1,
            window_s: 0.03,
            response_oversample: 4,
            drive: None,
            seeds: STUDY_SEEDS,
        }
    }
}

/// Errors of the study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The model lacks a node or channel a scenario needs (the thesis's layout: table 1–9, …).
    #[error("scenario `{scenario}`: the model has no node or channel `{node}`")]
    UnknownNode {
        /// Scenario.
        scenario: String,
        /// Missing label.
        node: String,
    },
    /// The scenario changes the pin joint, but the model defines none.
    #[error("scenario `{scenario}`: the model defines no [pin_joint] group")]
    NoPinJoint {
        /// Scenario.
        scenario: String,
    },
    /// The scenario needs what the hybrid FE model does not have.
    #[error("scenario `{scenario}`: not on the hybrid FE model: {what}")]
    NotOnHybrid {
        /// Scenario.
        scenario: String,
        /// What it lacks.
        what: String,
    },
    /// A test mass cannot hang where the scenario puts it.
    #[error("scenario `{scenario}`: {message}")]
    Placement {
        /// Scenario.
        scenario: String,
        /// Why.
        message: String,
    },
    /// The frequency response failed.
    #[error("scenario `{scenario}`: frequency response: {source}")]
    Frf {
        /// Scenario.
        scenario: String,
        /// Cause.
        source: FrfError,
    },
    /// The closed-loop run failed (not an abort, which is a result).
    #[error("scenario `{scenario}`: closed-loop run: {source}")]
    Run {
        /// Scenario.
        scenario: String,
        /// Cause.
        source: RunError,
    },
    /// The time-response simulation failed.
    #[error("scenario `{scenario}`: time response: {source}")]
    Sim {
        /// Scenario.
        scenario: String,
        /// Cause.
        source: SimError,
    },
}

impl StudyError {
    /// Whether this is a numerical failure of a scenario's frequency response, run or
    /// simulation.
    pub fn is_numerical(&self) -> bool {
        match self {
            StudyError::Frf { source, .. } => source.is_numerical(),
            StudyError::Run { source, .. } => source.is_numerical(),
            StudyError::Sim { source, .. } => source.is_numerical(),
            StudyError::UnknownNode { .. }
            | StudyError::NoPinJoint { .. }
            | StudyError::NotOnHybrid { .. }
            | StudyError::Placement { .. } => false,
        }
    }
}

/// Largest value of a curve over the band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// The largest value (|H|, g/g).
    pub magnitude: f64,
    /// Where, Hz.
    pub frequency_hz: f64,
}

impl Peak {
    fn of(f: &[f64], h: &[f64]) -> Peak {
        let mut p = Peak {
            magnitude: f64::NAN,
            frequency_hz: f64::NAN,
        };
        for (x, y) in f.iter().zip(h) {
            if p.magnitude.is_nan() || *y > p.magnitude {
                p = Peak {
                    magnitude: *y,
                    frequency_hz: *x,
                };
            }
        }
        p
    }
}

/// The transfer function of the test mass's node relative to the control channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassResponse {
    /// Node name ([`Model::test_mass_name`]).
    pub name: String,
    /// First notch, Hz.
    pub first_notch_hz: Option<f64>,
    /// Largest |H| over the band.
    pub peak: Peak,
    /// |H| on the band's lines.
    pub magnitude: Vec<f64>,
}

impl MassResponse {
    /// The mass's response from its notches and |H| on the band's lines `f`.
    fn of(name: &str, notches: &[Notch], f: &[f64], magnitude: Vec<f64>) -> MassResponse {
        MassResponse {
            name: name.to_string(),
            first_notch_hz: notches.first().map(|x| x.frequency_hz),
            peak: Peak::of(f, &magnitude),
            magnitude,
        }
    }
}

/// In/out of tolerance at full level: a loop is out when a line of its C^E lies outside the
/// alarm band (pre-test loops excluded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ToleranceStats {
    /// Loops at full level.
    pub full_level_loops: usize,
    /// Of these, loops with a line outside the alarm band.
    pub loops_out: usize,
    /// Changes between in and out of tolerance from one full-level loop to the next.
    pub switches: usize,
    /// Position (1 = first full-level loop) of the first full-level loop in tolerance.
    pub first_in: Option<usize>,
    /// Jumps out of tolerance after having been in it (in → out changes).
    pub jumps_out: usize,
}

impl ToleranceStats {
    /// The statistics of a run.
    pub fn of(run: &RunResult) -> ToleranceStats {
        let full: Vec<bool> = run
            .loops
            .iter()
            .filter(|l| !l.pretest && l.level_db >= 0.0)
            .map(|l| l.lines_out_alarm > 0)
            .collect();
        ToleranceStats {
            full_level_loops: full.len(),
            loops_out: full.iter().filter(|b| **b).count(),
            switches: full.windows(2).filter(|w| w[0] != w[1]).count(),
            first_in: full.iter().position(|out| !out).map(|i| i + 1),
            jumps_out: full.windows(2).filter(|w| !w[0] && w[1]).count(),
        }
    }
}

/// Everything computed for one scenario.
#[derive(Debug, Clone)]
pub struct ScenarioResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Seed of its runs (the base seed).
    pub seed: u64,
    /// Closed-form transfer functions relative to the scenario's control channel.
    pub frf: Frf,
    /// Notches per channel, ascending.
    pub notches: BTreeMap<String, Vec<Notch>>,
    /// First notch per channel, Hz (`None`: none in the band, or the control channel).
    pub first_notch_hz: BTreeMap<String, Option<f64>>,
    /// Largest |H| per channel.
    pub peak: BTreeMap<String, Peak>,
    /// |Ẍ_A / Ẍ_c| on the band's lines: the drive the controller needs per unit control
    /// acceleration; its peaks are the control point's anti-resonances.
    pub drive_demand: Vec<f64>,
    /// Largest drive demand over the band.
    pub drive_demand_peak: Peak,
    /// The test mass's node, if the scenario has one.
    pub mass: Option<MassResponse>,
    /// The excited modes of the base-driven model inside the band: (frequency Hz, damping
    /// ratio), ascending.
    pub modes: Vec<(f64, f64)>,
    /// The modes inside the band that the drive does not excite (residues below 1e-9 of the
    /// largest: under the symmetric drive at A and B, the left–right antisymmetric ones), Hz,
    /// ascending.
    pub unexcited_hz: Vec<f64>,
    /// The test spec of its runs, derived from the scenario's own model ([`scenario_spec`]).
    pub spec: TestSpec,
    /// The closed-loop run (the given test spec), primary seed.
    pub run: RunResult,
    /// The run under [`thesis_protocol_spec`], if the scenario asks for it, primary seed.
    pub thesis_run: Option<RunResult>,
    /// The same runs with the other seeds ([`StudyParams::seed_list`] after the first).
    pub runs: Vec<RunResult>,
    /// The thesis-protocol runs with the other seeds (empty when the scenario has none).
    pub thesis_runs: Vec<RunResult>,
}

impl ScenarioResult {
    /// |H| of a channel at the band line nearest `f_hz`.
    pub fn h_at(&self, ch: &str, f_hz: f64) -> Option<f64> {
        let i = line_index(&self.frf.frequency_hz, f_hz)?;
        self.frf.channel(ch).map(|c| math::norm(c.h[i]))
    }

    /// Drive demand at the band line nearest `f_hz`.
    pub fn demand_at(&self, f_hz: f64) -> Option<f64> {
        line_index(&self.frf.frequency_hz, f_hz).map(|i| self.drive_demand[i])
    }

    /// Depth of a channel's first notch, dB.
    pub fn first_notch_depth_db(&self, ch: &str) -> Option<f64> {
        self.notches.get(ch)?.first().map(|n| n.depth_db)
    }
}

fn line_index(f: &[f64], x: f64) -> Option<usize> {
    (0..f.len()).min_by(|&a, &b| (f[a] - x).abs().total_cmp(&(f[b] - x).abs()))
}

/// One acceleration history with its statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeTrace {
    /// Times of the figure window, s.
    pub time_s: Vec<f64>,
    /// Acceleration in the figure window, g.
    pub accel_g: Vec<f64>,
    /// rms after the settling time, g.
    pub rms_g: f64,
    /// Largest |a| after the settling time, g.
    pub peak_g: f64,
    /// Kurtosis E[(a − ā)⁴]/σ⁴ after the settling time (3 for a Gaussian signal).
    pub kurtosis: f64,
}

impl TimeTrace {
    fn of(fs: f64, accel_g: &[f64], settle: usize, window: usize) -> TimeTrace {
        let x = &accel_g[settle.min(accel_g.len())..];
        let n = x.len().max(1) as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let m4 = x.iter().map(|v| (v - mean).powi(4)).sum::<f64>() / n;
        let start = accel_g.len() - window.min(accel_g.len());
        TimeTrace {
            time_s: (start..accel_g.len()).map(|k| k as f64 / fs).collect(),
            accel_g: accel_g[start..].to_vec(),
            rms_g: (x.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
            peak_g: x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            kurtosis: m4 / (var * var),
        }
    }
}

/// Channel-2 responses of the linear and the slide-and-bang model under one drive (Figs
/// 6-29/6-30).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeResponses {
    /// Channel.
    pub channel: String,
    /// Sample rate, Hz.
    pub fs_hz: f64,
    /// Slide-and-bang gap, m (the slide-and-bang scenario's).
    pub gap_m: f64,
    /// Which drive: the baseline run's last drive spectrum, with its level.
    pub drive: String,
    /// Linear joint.
    pub linear: TimeTrace,
    /// Slide-and-bang joint.
    pub slide_bang: TimeTrace,
}

/// A finding's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// The model's numbers agree with the finding.
    #[serde(rename = "holds")]
    Holds,
    /// They do not.
    #[serde(rename = "does not hold")]
    DoesNotHold,
    /// An x-only model cannot say (rocking, out-of-axis motion).
    #[serde(rename = "not checkable in an x-only model")]
    NotCheckable,
    /// The study could not produce the numbers (e.g. a run did not hold full level).
    #[serde(rename = "inconclusive")]
    Inconclusive,
}

impl Verdict {
    /// The verdict as the report writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::DoesNotHold => "does not hold",
            Verdict::NotCheckable => "not checkable in an x-only model",
            Verdict::Inconclusive => "inconclusive",
        }
    }
    fn of(b: bool) -> Verdict {
        if b {
            Verdict::Holds
        } else {
            Verdict::DoesNotHold
        }
    }
}

/// One finding of the thesis, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finding {
    /// Stable id, e.g. `first-notch-rises-outboard`.
    pub id: String,
    /// Where the thesis says it.
    pub section: String,
    /// The finding, in the thesis's words (shortened), with the test applied.
    pub statement: String,
    /// Verdict.
    pub verdict: Verdict,
    /// The numbers that check it, in words.
    pub evidence: String,
    /// Why the model differs, when the finding does not hold (one sentence, from the numbers).
    pub explanation: Option<String>,
    /// The same numbers, keyed, for scripts.
    pub numbers: BTreeMap<String, f64>,
    /// What the thesis's rig had and the model does not, where the finding touches it: the
    /// thesis's context, not a reason computed by this study.
    pub thesis_note: Option<String>,
    /// The verdict with each seed of [`Study::seeds`] (empty before they are merged).
    pub seed_verdicts: Vec<Verdict>,
}

impl Finding {
    /// The finding with the thesis's context ([`Finding::thesis_note`]).
    fn with_note(mut self, note: &str) -> Finding {
        self.thesis_note = Some(note.to_string());
        self
    }
}

/// One experimental value the thesis states in words (THESIS-NOTES.md), against the model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentRow {
    /// Channel.
    pub channel: String,
    /// Stated first notch, Hz (lower and upper end of the stated range).
    pub experiment_hz: (f64, f64),
    /// The model's first notch (baseline), Hz.
    pub model_hz: Option<f64>,
    /// (model − stated)/stated × 100, against the middle of a range, %.
    pub error_pct: Option<f64>,
}

/// The FE table of a study on the hybrid model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HybridInfo {
    /// The table's free DOFs.
    pub table_dof: usize,
    /// Its reduced coordinates ([`crate::fe::reduce`]).
    pub coordinates: usize,
    /// Kept modes of the table.
    pub kept_modes: usize,
    /// The highest kept mode, Hz.
    pub highest_kept_hz: f64,
    /// Residual vectors at the attachment line.
    pub residual_vectors: usize,
    /// The table's mass, kg.
    pub table_mass_kg: f64,
}

impl HybridInfo {
    /// One line for summaries and reports.
    pub fn describe(&self) -> String {
        format!(
            "the hybrid FE model: the table as {} DOF of plate elements ({:.1} kg), reduced to {} coordinates ({} modes up to {:.0} Hz + {} residual vectors at the driver-bar attachment)",
            self.table_dof,
            self.table_mass_kg,
            self.coordinates,
            self.kept_modes,
            self.highest_kept_hz,
            self.residual_vectors
        )
    }
}

/// The whole study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Model title.
    pub model_title: String,
    /// The hybrid FE model's table and its reduction, when the study ran on one.
    pub hybrid: Option<HybridInfo>,
    /// Scenarios of [`thesis_scenarios`] not run on this model, with the reason.
    pub omitted: Vec<Omitted>,
    /// Seed of every primary run.
    pub seed: u64,
    /// Every seed of the runs, the primary first ([`StudyParams::seed_list`]).
    pub seeds: Vec<u64>,
    /// Test time at full level of every run, s.
    pub duration_s: f64,
    /// Test time at full level of the thesis-protocol runs, s.
    pub thesis_protocol_s: f64,
    /// Stiffness of each test-mass spring (k_85 in the default), N/m.
    pub test_mass_spring_n_per_m: f64,
    /// The runs' armature-acceleration rms limit, g, where the test sets one (none by default:
    /// the rig's physical limits decide).
    pub drive_limit_rms_g: Option<f64>,
    /// The amplifier of the runs without a test mass, and of those with one (the thesis ran the
    /// mass tests on the TA360, §4.5).
    pub amplifiers: (String, String),
    /// Scenarios, in [`thesis_scenarios`] order.
    pub scenarios: Vec<ScenarioResult>,
    /// Channel-2 time responses, linear vs slide-and-bang (if both scenarios ran).
    pub time_response: Option<TimeResponses>,
    /// The same with the other seeds.
    pub time_responses: Vec<Option<TimeResponses>>,
    /// Checked findings.
    pub findings: Vec<Finding>,
    /// Experimental comparison.
    pub experiment: Vec<ExperimentRow>,
    /// Why the baseline's C notch re 8 is where it is, against [`THESIS_PIN_NOTCH_HZ`].
    pub notch_cause: Option<super::notch_cause::NotchCause>,
    /// Wall time of the whole study, s.
    pub wall_s: f64,
}

impl Study {
    /// A scenario's result by name.
    pub fn get(&self, name: &str) -> Option<&ScenarioResult> {
        self.scenarios.iter().find(|s| s.scenario.name == name)
    }

    /// The study as its `k`-th other seed saw it (`k` from 0: the seed after the primary): every
    /// run and time response swapped for that seed's; the closed-form numbers are shared. `None`
    /// when there is no such seed.
    pub fn seed_view(&self, k: usize) -> Option<Study> {
        let seed = *self.seeds.get(k + 1)?;
        let mut v = self.clone();
        v.seed = seed;
        v.seeds = vec![seed];
        for s in &mut v.scenarios {
            s.seed = seed;
            s.run = s.runs.get(k)?.clone();
            s.thesis_run = s.thesis_runs.get(k).cloned();
            s.runs.clear();
            s.thesis_runs.clear();
        }
        v.time_response = self.time_responses.get(k).cloned().flatten();
        v.time_responses.clear();
        v.findings.clear();
        Some(v)
    }

    /// Several scenarios by name, or `None` if any is missing.
    pub fn get_all<const N: usize>(&self, names: [&str; N]) -> Option<[&ScenarioResult; N]> {
        let mut out = [None; N];
        for (o, n) in out.iter_mut().zip(names) {
            *o = Some(self.get(n)?);
        }
        Some(out.map(|o| o.expect("filled above")))
    }
}

/// The thesis simulation's test protocol (§5.4.3): the control loop runs at full level from the
/// first loop (no −12 dB start and 3 dB steps) and is never stopped by the tolerance checks (the
/// ±6 dB abort band, the Grms abort); the shaker and drive limits still apply. Fast initial
/// equalization stays as in `spec` (Table 4.4: on). Test time at full level
/// `min(thesis_protocol_s, spec.duration_s)`; H1 over the last (at most 12) loops.
pub fn thesis_protocol_spec(spec: &TestSpec, thesis_protocol_s: f64) -> TestSpec {
    let mut s = spec.clone();
    s.start_level_db = 0.0;
    s.abort_lines = usize::MAX;
    s.grms_abort = crate::control::GrmsLimit::Absolute(f64::INFINITY);
    s.duration_s = thesis_protocol_s.min(spec.duration_s);
    s.measure_loops = s.measure_loops.min(12);
    s
}

/// The amplifier of the thesis's mass tests: "run using the large power amplifier (of Table 4.1)
/// instead of the smaller one" (§4.5).
pub const MASS_TEST_AMPLIFIER: crate::model::shaker::Preset = crate::model::shaker::TA360;

/// Compute one scenario on the lumped model `base` ([`run_scenario_on`]).
///
/// # Errors
/// As [`run_scenario_on`].
pub fn run_scenario(
    base: &Model,
    spec: &TestSpec,
    sc: &Scenario,
    params: &StudyParams,
) -> Result<ScenarioResult, StudyError> {
    run_scenario_on(Subject::Lumped(base), spec, sc, params)
}

/// The closed-form part of a scenario's result.
struct ClosedForm {
    frf: Frf,
    notches: BTreeMap<String, Vec<Notch>>,
    first: BTreeMap<String, Option<f64>>,
    peak: BTreeMap<String, Peak>,
    drive_demand: Vec<f64>,
    mass: Option<MassResponse>,
    modes: Vec<(f64, f64)>,
    unexcited_hz: Vec<f64>,
}

/// The excited and the not excited modes of a driven-modes solve inside the band.
fn band_modes(
    d: Result<crate::modal::driven::DrivenModes, crate::modal::driven::DrivenError>,
    band: &Band,
) -> (Vec<(f64, f64)>, Vec<f64>) {
    let in_band = |f: f64| (band.start_hz..=band.stop_hz).contains(&f);
    d.map(|d| {
        let excited = d
            .modes
            .iter()
            .filter(|m| m.excited && in_band(m.frequency_hz))
            .map(|m| (m.frequency_hz, m.damping_ratio))
            .collect();
        let others = d
            .modes
            .iter()
            .filter(|m| !m.excited && in_band(m.frequency_hz))
            .map(|m| m.frequency_hz)
            .collect();
        (excited, others)
    })
    .unwrap_or_default()
}

/// The closed form on the lumped model.
fn closed_form_lumped(
    model: &Model,
    sc: &Scenario,
    params: &StudyParams,
) -> Result<ClosedForm, FrfError> {
    let solver = FrfSolver::new(model)?;
    let lines = params.band.lines()?;
    let frf = solver.transfer_functions(&sc.control, &lines)?;
    let np = NotchParams::default();
    let mut notches = BTreeMap::new();
    let mut first = BTreeMap::new();
    let mut peak = BTreeMap::new();
    for (name, ch) in frf.channels() {
        let n = channel_notches(&solver, &frf, ch, &np)?;
        first.insert(name.to_string(), n.first().map(|x| x.frequency_hz));
        notches.insert(name.to_string(), n);
        peak.insert(name.to_string(), Peak::of(&lines, &ch.magnitude()));
    }
    let drive_demand: Vec<f64> = frf.drive_demand.iter().map(|v| math::norm(*v)).collect();
    let (modes, unexcited_hz) = band_modes(crate::modal::driven::driven_modes(model), &params.band);
    let mass = match model.test_masses.first() {
        None => None,
        Some(tm) => {
            let node: &ChannelFrf = &frf.nodes[tm.node];
            let n = channel_notches(&solver, &frf, node, &np)?;
            Some(MassResponse::of(
                &model.nodes[tm.node].name,
                &n,
                &lines,
                node.magnitude(),
            ))
        }
    };
    Ok(ClosedForm {
        frf,
        notches,
        first,
        peak,
        drive_demand,
        mass,
        modes,
        unexcited_hz,
    })
}

/// The closed form on the hybrid FE model: its reduced system under the prescribed armature
/// acceleration (the frequency response is per unit armature acceleration on either drive
/// path, as on the lumped model), every channel and the test mass's node relative to the
/// control channel, notches refined on the same system ([`crate::frf::hybrid::notches`]), the
/// driven modes of the reduced system ([`crate::modal::driven::driven_modes_of`]). In the
/// returned [`Frf`] the "nodes" are the channels in file order, then the test mass's node.
fn closed_form_hybrid(
    hybrid: &Hybrid,
    reduced: &Reduced,
    mass_node: Option<usize>,
    sc: &Scenario,
    params: &StudyParams,
) -> Result<ClosedForm, FrfError> {
    let lines = params.band.lines()?;
    let nch = hybrid.channels.len();
    let mut h = hybrid.clone();
    if let Some(n) = mass_node {
        h.channels.push(HybridChannel {
            name: h.lumped.nodes[n].name.clone(),
            at: ChannelAt::Node(n),
        });
    }
    let hs = h.system(DriveKind::Acceleration, reduced.clone());
    let hf = crate::frf::hybrid::HybridFrf::new(&hs);
    let names: Vec<String> = hs.channels.iter().map(|(n, _)| n.clone()).collect();
    let ci = hf.channel_index(&sc.control)?;
    // The grid through the driven modes' pole–residue form (one complex eigen-solve per
    // scenario, then O(modes × DOF) per line instead of a dense solve per line). Without the
    // modes (a defective system), the direct solve on every line.
    let s = &hs.sys;
    let dm = crate::modal::driven::driven_modes_of(&s.names, &s.masses, &s.k, &s.c, &s.driven);
    let mut h_all: Vec<Vec<c64>> = vec![Vec::with_capacity(lines.len()); names.len()];
    let (mut cr, mut force) = (Vec::new(), Vec::new());
    for &f in &lines {
        let x = match &dm {
            Ok(d) => {
                let w2 = -(2.0 * std::f64::consts::PI * f).powi(2);
                d.response(f).into_iter().map(|a| a / w2).collect()
            }
            Err(_) => hf.plan.response(f)?,
        };
        let a: Vec<c64> = hf
            .channels
            .iter()
            .map(|(_, o)| crate::frf::system::observable_at(o, &x, f))
            .collect();
        let c = a[ci];
        cr.push(c);
        force.push(hf.plan.force(&x, f) / c);
        for (dst, v) in h_all.iter_mut().zip(&a) {
            dst.push(v / c);
        }
    }
    let t = crate::frf::hybrid::HybridTransfer {
        control: sc.control.clone(),
        frequency_hz: lines.clone(),
        channels: names.iter().cloned().zip(h_all).collect(),
        control_response: cr.clone(),
    };
    let np = NotchParams::default();
    // The notches' refinement (a golden-section search per local minimum and its two maxima,
    // ~50 evaluations each) through each channel's own pole–residue form when every channel
    // reads accelerations only; else by the direct solve.
    let per_channel: Option<Vec<crate::modal::driven::SignalModes>> = match &dm {
        Ok(d) => hf
            .channels
            .iter()
            .map(|(_, o)| {
                (o.vel.is_empty() && o.disp.is_empty() && o.input == 0.0)
                    .then(|| d.signal(&o.accel))
            })
            .collect(),
        Err(_) => None,
    };
    let all_notches = match &per_channel {
        Some(sig) => {
            crate::frf::hybrid::notches(&t, &np, |f| Ok(sig.iter().map(|g| g.at(f)).collect()))?
        }
        None => crate::frf::hybrid::notches(&t, &np, |f| hf.channel_accels(f))?,
    };
    let nodes: Vec<ChannelFrf> = t
        .channels
        .into_iter()
        .enumerate()
        .map(|(i, (name, h))| ChannelFrf { name, node: i, h })
        .collect();
    let mut notches = BTreeMap::new();
    let mut first = BTreeMap::new();
    let mut peak = BTreeMap::new();
    for (i, (name, n)) in all_notches.iter().enumerate().take(nch) {
        first.insert(name.clone(), n.first().map(|x| x.frequency_hz));
        notches.insert(name.clone(), n.clone());
        peak.insert(name.clone(), Peak::of(&lines, &nodes[i].magnitude()));
    }
    let mass = all_notches
        .get(nch)
        .map(|(name, n)| MassResponse::of(name, n, &lines, nodes[nch].magnitude()));
    let (modes, unexcited_hz) = band_modes(dm, &params.band);
    let frf = Frf {
        control: sc.control.clone(),
        control_node: ci,
        frequency_hz: lines,
        channel_nodes: (0..nch).map(|i| (names[i].clone(), i)).collect(),
        nodes,
        drive_demand: cr.iter().map(|c| c.inv()).collect(),
        control_response: cr,
        shaker_force: force,
    };
    let drive_demand = frf.drive_demand.iter().map(|v| math::norm(*v)).collect();
    Ok(ClosedForm {
        frf,
        notches,
        first,
        peak,
        drive_demand,
        mass,
        modes,
        unexcited_hz,
    })
}

/// Compute one scenario on `base` (the lumped or the hybrid FE model).
///
/// # Errors
/// As [`Scenario::structure`]; [`StudyError::Frf`], [`StudyError::Run`].
pub fn run_scenario_on(
    base: Subject<'_>,
    spec: &TestSpec,
    sc: &Scenario,
    params: &StudyParams,
) -> Result<ScenarioResult, StudyError> {
    let st = sc.structure(base)?;
    let seed = params.seed;
    let frf_err = |source| StudyError::Frf {
        scenario: sc.name.clone(),
        source,
    };
    // Closed form.
    let cf = match &st {
        ScenarioStructure::Lumped(model) => closed_form_lumped(model, sc, params),
        ScenarioStructure::Hybrid {
            hybrid,
            reduced,
            mass_node,
        } => closed_form_hybrid(hybrid, reduced, *mass_node, sc, params),
    }
    .map_err(frf_err)?;
    let drive_demand_peak = Peak::of(&cf.frf.frequency_hz, &cf.drive_demand);
    // Closed loop, on the scenario's own model's limits; the mass tests on the large amplifier
    // (§4.5). Every seed, in parallel.
    let s = scenario_spec(spec, st.lumped(), sc);
    let run_err = |source| StudyError::Run {
        scenario: sc.name.clone(),
        source,
    };
    let run_on = |ts: &TestSpec, opts: &RunOptions| match &st {
        ScenarioStructure::Lumped(model) => run_test(model, ts, opts, |_| {}),
        ScenarioStructure::Hybrid {
            hybrid, reduced, ..
        } => crate::control::run_test_hybrid(hybrid, reduced, ts, opts, |_| {}),
    };
    let one = |&seed: &u64| -> Result<(RunResult, Option<RunResult>), StudyError> {
        let mut opts = RunOptions {
            seed,
            integrator: IntegratorKind::Exact,
            joint: if sc.slide_bang {
                JointKind::SlideBang { gap_m: None }
            } else {
                JointKind::Linear
            },
            drive: params.drive,
            ..RunOptions::default()
        };
        let run = run_on(&s, &opts).map_err(run_err)?;
        let thesis_run = if sc.thesis_protocol {
            if let Some(g) = run.joint_gap_m {
                // The same joint as the Table 4.4 run.
                opts.joint = JointKind::SlideBang { gap_m: Some(g) };
            }
            let ts = thesis_protocol_spec(&s, params.thesis_protocol_s);
            Some(run_on(&ts, &opts).map_err(run_err)?)
        } else {
            None
        };
        Ok((run, thesis_run))
    };
    let seeds = params.seed_list();
    let all: Vec<Result<(RunResult, Option<RunResult>), StudyError>> = if params.parallel {
        seeds.par_iter().map(one).collect()
    } else {
        seeds.iter().map(one).collect()
    };
    let mut all = all.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter();
    let (run, thesis_run) = all.next().expect("at least one seed");
    let (runs, thesis_runs): (Vec<RunResult>, Vec<Option<RunResult>>) = all.unzip();
    let thesis_runs = thesis_runs.into_iter().flatten().collect();
    Ok(ScenarioResult {
        scenario: sc.clone(),
        seed,
        frf: cf.frf,
        notches: cf.notches,
        first_notch_hz: cf.first,
        peak: cf.peak,
        drive_demand: cf.drive_demand,
        drive_demand_peak,
        mass: cf.mass,
        modes: cf.modes,
        unexcited_hz: cf.unexcited_hz,
        spec: s,
        run,
        thesis_run,
        runs,
        thesis_runs,
    })
}

/// The test of a scenario's runs, derived from the scenario's own model (its masses, pin-joint
/// scales) as `slipsim run` derives it from the model it loads ([`TestSpec::from_doc`]): the
/// rig's limits of that model's shaker, with [`MASS_TEST_AMPLIFIER`] when the scenario has a
/// mass (as `run` with `[test.limits] amplifier = "TA360"`), the controller's settings and any
/// armature-acceleration limits of `spec`; control at the scenario's channel alone.
pub fn scenario_spec(spec: &TestSpec, model: &Model, sc: &Scenario) -> TestSpec {
    let mut s = match (sc.masses.is_empty(), spec.amplifier) {
        (false, _) => spec.with_amplifier(model, MASS_TEST_AMPLIFIER),
        (true, Some(p)) => spec.with_amplifier(model, p),
        (true, None) => {
            let mut s = spec.clone();
            let l = spec.limits;
            s.limits = crate::control::spec::Limits {
                drive_rms: l.drive_rms,
                drive_peak: l.drive_peak,
                controller_output_peak: l.controller_output_peak,
                crest_factor: l.crest_factor,
                drive_clipping: l.drive_clipping,
                ..crate::control::spec::Limits::of_shaker(&model.shaker)
            };
            s
        }
    };
    s.control = vec![sc.control.clone()];
    s.strategy = Strategy::Single;
    s
}

/// Channel-2 acceleration of `model` under a drive with the PSD `drive_g2hz` on the test's
/// control lines (random phases from `seed`), at `params.response_oversample` × the analyzer's
/// rate, without the drive filter.
fn channel_response(
    model: &Model,
    spec: &TestSpec,
    drive_psd: (&[f64], DriveKind),
    joint: JointKind,
    params: &StudyParams,
    seed: u64,
    name: &str,
) -> Result<(f64, TimeTrace), StudyError> {
    let r = params.response_oversample.max(1);
    let fs = spec.fs() * r as f64;
    let n = spec.frame_len() * r;
    let mut grid = vec![0.0; n / 2 + 1];
    // The run's drive spectrum: g²/Hz on the ideal shaker, V²/Hz on the physical one.
    let to_si = match drive_psd.1 {
        DriveKind::Acceleration => G * G,
        DriveKind::Voltage => 1.0,
    };
    for (k, d) in drive_psd.0.iter().enumerate().take(spec.lines) {
        grid[k + 1] = d * to_si;
    }
    let samples = (params.response_s * fs).round().max(2.0) as usize;
    let drive = PsdSynth::new(fs, &grid, seed)
        .map(|mut s| s.next_samples(samples))
        .map_err(|e| StudyError::Run {
            scenario: name.into(),
            source: RunError::Dsp(e),
        })?;
    let ci = model
        .channel_index("2")
        .ok_or_else(|| StudyError::UnknownNode {
            scenario: name.into(),
            node: "2".into(),
        })?;
    let sim = SimOptions {
        fs,
        integrator: IntegratorKind::Exact,
        joint,
        outputs: vec![model.channels[ci].node],
        drive: drive_psd.1,
        ..SimOptions::default()
    };
    let out = simulate(model, &sim, &drive).map_err(|source| StudyError::Sim {
        scenario: name.into(),
        source,
    })?;
    let a: Vec<f64> = out.accel[0].iter().map(|v| v / G).collect();
    let settle = (params.settle_s * fs).round() as usize;
    let window = (params.window_s * fs).round() as usize;
    Ok((fs, TimeTrace::of(fs, &a, settle, window)))
}

/// The time responses of Figs 6-29/6-30: the baseline's last drive through the linear and the
/// slide-and-bang model (the slide-and-bang scenario's gap), same phases.
/// `other`: the `k`-th other seed's runs and seed instead of the primary's.
fn time_responses(
    base: &Model,
    spec: &TestSpec,
    params: &StudyParams,
    scenarios: &[ScenarioResult],
    other: Option<usize>,
) -> Result<Option<TimeResponses>, StudyError> {
    let get = |n: &str| scenarios.iter().find(|s| s.scenario.name == n);
    let (Some(b), Some(sb)) = (get("baseline"), get("slide-bang")) else {
        return Ok(None);
    };
    let pick = |s: &'_ ScenarioResult| -> Option<RunResult> {
        match other {
            None => Some(s.run.clone()),
            Some(k) => s.runs.get(k).cloned(),
        }
    };
    let (Some(b_run), Some(sb_run)) = (pick(b), pick(sb)) else {
        return Ok(None);
    };
    let seed = match other {
        None => params.seed,
        Some(k) => params.seed_list()[k + 1],
    };
    let (Some(gap), Some(last)) = (sb_run.joint_gap_m, b_run.loops.last()) else {
        return Ok(None);
    };
    let d = match b_run.drive {
        DriveKind::Acceleration => (&b_run.drive_g2hz[..], DriveKind::Acceleration),
        DriveKind::Voltage => (&b_run.drive_v2hz[..], DriveKind::Voltage),
    };
    if base.channel_index("2").is_none() || d.0.is_empty() {
        return Ok(None);
    }
    let model = b.scenario.model(base)?;
    let lin = || channel_response(&model, spec, d, JointKind::Linear, params, seed, "baseline");
    let nl = || {
        channel_response(
            &model,
            spec,
            d,
            JointKind::SlideBang { gap_m: Some(gap) },
            params,
            seed,
            "slide-bang",
        )
    };
    let (l, n) = if params.parallel {
        rayon::join(lin, nl)
    } else {
        (lin(), nl())
    };
    let ((fs, linear), (_, slide_bang)) = (l?, n?);
    Ok(Some(TimeResponses {
        channel: "2".into(),
        fs_hz: fs,
        gap_m: gap,
        drive: format!(
            "the baseline run's last drive spectrum (loop {}, {:+.0} dB)",
            last.index, last.level_db
        ),
        linear,
        slide_bang,
    }))
}

/// Run every scenario of [`thesis_scenarios`] on `base` with test `spec` and check the findings.
/// `progress` is called with each scenario's name as it finishes (from worker threads).
///
/// # Errors
/// The first scenario (in scenario order) that failed.
pub fn run_study(
    base: &Model,
    spec: &TestSpec,
    params: &StudyParams,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Study, StudyError> {
    run_study_on(Subject::Lumped(base), spec, params, progress)
}

/// The scenarios of [`thesis_scenarios`] that `base` can run, and those it cannot with the
/// reason (on the hybrid FE model: the slide-and-bang joint).
pub fn scenarios_for(base: &Subject<'_>) -> (Vec<Scenario>, Vec<Omitted>) {
    let (mut run, mut omitted) = (vec![], vec![]);
    for sc in thesis_scenarios() {
        match base {
            Subject::Hybrid { .. } if sc.slide_bang => omitted.push(Omitted {
                scenario: sc.name.clone(),
                reason: HYBRID_NO_SLIDE_BANG.into(),
            }),
            _ => run.push(sc),
        }
    }
    (run, omitted)
}

/// A scenario of [`thesis_scenarios`] the study did not run on its model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Omitted {
    /// Scenario name.
    pub scenario: String,
    /// Why.
    pub reason: String,
}

/// Run the thesis's scenarios on `base`, the lumped or the hybrid FE model (with its table
/// reduced once; [`scenarios_for`] says which scenarios it runs), as [`run_study`].
///
/// # Errors
/// The first scenario (in scenario order) that failed.
pub fn run_study_on(
    base: Subject<'_>,
    spec: &TestSpec,
    params: &StudyParams,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Study, StudyError> {
    let t0 = Instant::now();
    let (list, omitted) = scenarios_for(&base);
    // Validate every scenario's structure before computing anything.
    for sc in &list {
        sc.structure(base)?;
    }
    let one = |&i: &usize| {
        let r = run_scenario_on(base, spec, &list[i], params);
        progress(&list[i].name);
        (i, r)
    };
    // The slide-and-bang scenario (two runs with joint events) is the longest: start it first.
    let mut order: Vec<usize> = (0..list.len()).collect();
    order.sort_by_key(|&i| !list[i].slide_bang);
    let mut results: Vec<(usize, Result<ScenarioResult, StudyError>)> = if params.parallel {
        order.par_iter().map(one).collect()
    } else {
        order.iter().map(one).collect()
    };
    results.sort_by_key(|(i, _)| *i);
    let scenarios = results
        .into_iter()
        .map(|(_, r)| r)
        .collect::<Result<Vec<_>, _>>()?;
    // The time responses need the slide-and-bang scenario: the lumped model only.
    let (time_response, time_responses) = match base {
        Subject::Lumped(base) => {
            let time_response = time_responses(base, spec, params, &scenarios, None)?;
            let others: Vec<usize> = (0..params.seed_list().len() - 1).collect();
            let other_tr = |&k: &usize| time_responses(base, spec, params, &scenarios, Some(k));
            let trs: Vec<Option<TimeResponses>> = if params.parallel {
                others.par_iter().map(other_tr).collect::<Result<_, _>>()?
            } else {
                others.iter().map(other_tr).collect::<Result<_, _>>()?
            };
            (time_response, trs)
        }
        Subject::Hybrid { .. } => (None, vec![]),
    };
    let lumped = base.lumped();
    let (model_title, hybrid) = match base {
        Subject::Lumped(m) => (m.title.clone(), None),
        Subject::Hybrid { hybrid, reduced } => (
            hybrid.title.clone(),
            Some(HybridInfo {
                table_dof: hybrid.asm.k.n,
                coordinates: reduced.len(),
                kept_modes: reduced.kept_modes,
                highest_kept_hz: reduced.highest_kept_hz,
                residual_vectors: reduced.residual_vectors,
                table_mass_kg: hybrid.table_mass(),
            }),
        ),
    };
    let mut study = Study {
        model_title,
        hybrid,
        omitted,
        seed: params.seed,
        seeds: params.seed_list(),
        duration_s: spec.duration_s,
        thesis_protocol_s: params.thesis_protocol_s.min(spec.duration_s),
        test_mass_spring_n_per_m: lumped.test_mass_default.0,
        drive_limit_rms_g: spec.limits.drive_rms.map(|v| v / G),
        amplifiers: (
            spec.rig(lumped).shaker.amplifier.name,
            MASS_TEST_AMPLIFIER.name.to_string(),
        ),
        scenarios,
        time_response,
        time_responses,
        findings: vec![],
        experiment: vec![],
        notch_cause: None,
        wall_s: 0.0,
    };
    study.experiment = experiment(&study);
    let others: Vec<&str> = EXPERIMENT.iter().map(|e| e.0).collect();
    // The notch-cause analysis works on the lumped model's nodes.
    let lumped_base = match base {
        Subject::Lumped(m) => Some(m),
        Subject::Hybrid { .. } => None,
    };
    study.notch_cause = study.get("baseline").and_then(|b| {
        let m = b.scenario.model(lumped_base?).ok()?;
        super::notch_cause::notch_cause(&m, &b.scenario.control, "C", THESIS_PIN_NOTCH_HZ, &others)
            .ok()
    });
    study.findings = findings_over_seeds(&study);
    study.wall_s = t0.elapsed().as_secs_f64();
    Ok(study)
}

/// The C/D notch re 8 the thesis tuned the pin joint to, Hz (§5.2.2: "~ 380 Hz or 2405 rad/sec").
pub const THESIS_PIN_NOTCH_HZ: f64 = 380.0;

/// The experimental first notches the thesis states in words (control at 8, no mass), Hz.
pub const EXPERIMENT: [(&str, f64, f64); 6] = [
    ("A", 370.0, 380.0),
    ("G", 370.0, 380.0),
    ("C", 370.0, 380.0),
    ("E", 720.0, 720.0),
    ("2", 820.0, 820.0),
    ("5", 1350.0, 1350.0),
];

fn experiment(study: &Study) -> Vec<ExperimentRow> {
    let Some(b) = study.get("baseline") else {
        return vec![];
    };
    EXPERIMENT
        .iter()
        .map(|&(ch, lo, hi)| {
            let model_hz = b.first_notch_hz.get(ch).copied().flatten();
            let mid = 0.5 * (lo + hi);
            ExperimentRow {
                channel: ch.into(),
                experiment_hz: (lo, hi),
                model_hz,
                error_pct: model_hz.map(|m| 100.0 * (m - mid) / mid),
            }
        })
        .collect()
}

/// Format an optional frequency.
fn hz(v: Option<f64>) -> String {
    v.map_or("none".into(), |f| format!("{f:.1}"))
}

/// Channels inboard of a mass hung between `pair` (thesis layout): shaker, fixture and driver
/// bar, and the table rows strictly inboard of both attachment nodes (the attachment nodes' own
/// rows are at the attachment location, not inboard of it).
pub fn inboard_of(pair: &[String; 2]) -> Vec<&'static str> {
    let mut v = vec!["A", "B", "K", "G", "H", "L", "C", "D", "E", "F"];
    let row = |n: &str| match n {
        "1" | "2" | "3" => 0,
        "4" | "5" | "6" => 1,
        _ => 2,
    };
    let outer = row(&pair[0]).min(row(&pair[1]));
    let rows = [["1", "2", "3"], ["4", "5", "6"], ["7", "8", "9"]];
    for r in rows.iter().take(outer) {
        v.extend_from_slice(r);
    }
    v
}

fn fnotch(s: &ScenarioResult, ch: &str) -> Option<f64> {
    s.first_notch_hz.get(ch).copied().flatten()
}

fn last_main(r: &RunResult) -> Option<&LoopRecord> {
    r.loops.iter().rev().find(|l| !l.pretest)
}

/// Local maxima of `y` above `floor` on the lines `f`: (f, y).
fn local_maxima(f: &[f64], y: &[f64], floor: f64) -> Vec<(f64, f64)> {
    (1..y.len().saturating_sub(1))
        .filter(|&i| y[i] > y[i - 1] && y[i] >= y[i + 1] && y[i] > floor)
        .map(|i| (f[i], y[i]))
        .collect()
}

fn nums(v: &[(&str, f64)]) -> BTreeMap<String, f64> {
    v.iter().map(|(k, x)| (k.to_string(), *x)).collect()
}

/// A finding under construction.
struct Check {
    id: &'static str,
    section: &'static str,
    statement: String,
}

impl Check {
    fn new(id: &'static str, section: &'static str, statement: &str) -> Check {
        Check {
            id,
            section,
            statement: statement.into(),
        }
    }
    fn done(
        self,
        verdict: Verdict,
        evidence: String,
        explanation: Option<String>,
        numbers: BTreeMap<String, f64>,
    ) -> Finding {
        Finding {
            id: self.id.into(),
            section: self.section.into(),
            statement: self.statement,
            verdict,
            evidence,
            explanation: if verdict == Verdict::DoesNotHold {
                explanation
            } else {
                None
            },
            numbers,
            thesis_note: None,
            seed_verdicts: vec![],
        }
    }
    fn missing(self, what: &str) -> Finding {
        self.done(
            Verdict::Inconclusive,
            format!("not computed: {what}"),
            None,
            BTreeMap::new(),
        )
    }
    /// [`Check::missing`], saying why when the study did not run `scenario` on its model
    /// ([`Study::omitted`]).
    fn missing_for(self, study: &Study, scenario: &str, what: &str) -> Finding {
        match study.omitted.iter().find(|o| o.scenario == scenario) {
            Some(o) => self.missing(&format!(
                "the `{}` scenario was not run: {}",
                o.scenario, o.reason
            )),
            None => self.missing(what),
        }
    }
}

/// The findings with every seed of the study ([`findings`] on the primary and on each
/// [`Study::seed_view`]): a finding whose verdict is the same with every seed keeps it, with the
/// seed-to-seed range of its numbers added to the evidence; one whose verdict changes with the
/// seed is inconclusive — its margin lies inside the seed-to-seed scatter — and says so, with
/// each seed's verdict and the range of the numbers that moved.
pub fn findings_over_seeds(study: &Study) -> Vec<Finding> {
    let primary = findings(study);
    let others: Vec<Vec<Finding>> = (0..study.seeds.len().saturating_sub(1))
        .filter_map(|k| study.seed_view(k).map(|v| findings(&v)))
        .collect();
    primary
        .into_iter()
        .enumerate()
        .map(|(i, mut f)| {
            let all: Vec<&Finding> = std::iter::once(&f)
                .chain(others.iter().map(|o| &o[i]))
                .collect();
            let verdicts: Vec<Verdict> = all.iter().map(|x| x.verdict).collect();
            // The numbers that move with the seed: key, min, max.
            let mut moved: Vec<(String, f64, f64)> = vec![];
            for (key, &v0) in &f.numbers {
                let vals: Vec<f64> = all
                    .iter()
                    .filter_map(|x| x.numbers.get(key).copied())
                    .collect();
                let (lo, hi) = vals
                    .iter()
                    .fold((v0, v0), |(lo, hi), &v| (lo.min(v), hi.max(v)));
                if hi - lo > 1e-9 * hi.abs().max(lo.abs()).max(1e-300) {
                    moved.push((key.clone(), lo, hi));
                }
            }
            let ranges = moved
                .iter()
                .map(|(k, lo, hi)| format!("{k} {} to {}", sig(*lo), sig(*hi)))
                .collect::<Vec<_>>()
                .join(", ");
            let seeds = study
                .seeds
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            if verdicts.iter().all(|v| *v == verdicts[0]) {
                if !moved.is_empty() {
                    f.evidence.push_str(&format!(
                        "; the same verdict with each of the seeds {seeds} (seed-to-seed range: {ranges})"
                    ));
                }
            } else {
                f.evidence = format!(
                    "{}; the verdict changes with the drive's seed ({}): the margin is inside the seed-to-seed scatter{}",
                    f.evidence,
                    study
                        .seeds
                        .iter()
                        .zip(&verdicts)
                        .map(|(s, v)| format!("seed {s} {}", v.as_str()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    if moved.is_empty() {
                        String::new()
                    } else {
                        format!(" ({ranges})")
                    }
                );
                f.verdict = Verdict::Inconclusive;
                f.explanation = None;
            }
            f.seed_verdicts = verdicts;
            f
        })
        .collect()
}

/// Four significant digits.
fn sig(v: f64) -> String {
    let d = if v == 0.0 || !v.is_finite() {
        0
    } else {
        (3 - math::log10(v.abs()).floor() as i32).max(0) as usize
    };
    format!("{v:.d$}")
}

/// Check every finding of §6 and §7.1 against the study's numbers (the primary seed's runs).
pub fn findings(study: &Study) -> Vec<Finding> {
    vec![
        f_rises_outboard(study),
        f_largest_steps(study),
        f_side_channels(study),
        f_side_only_notch(study),
        f_channel_2(study),
        f_uncontrolled(study),
        f_correlation(study),
        f_control_5_slower(study),
        f_control_5_overdriven(study),
        f_control_2_aborts(study),
        f_control_harder_inboard(study),
        f_mass_driven_peak(study),
        f_masses_lower(study),
        f_heavier(study),
        f_outboard_notch(study),
        f_outboard_resonance(study),
        f_pin_table(study),
        f_pin_moves(study),
        f_pin_depth(study),
        f_nl_response(study),
        f_nl_jumps(study),
        f_nl_frf(study),
        f_nl_shutdown(study),
        f_rocking(study),
    ]
}

/// The measured rocking modes (§6.2.3), Hz.
pub const ROCKING_HZ: [f64; 2] = [140.0, 275.0];
/// Where the thesis's cross-axis motion changes (§7.1: "approaches the x-axis responses above
/// 80 Hz"), Hz.
pub const CROSS_AXIS_HZ: f64 = 80.0;
/// Cross-axis motion is "insignificant" below [`CROSS_AXIS_HZ`] when its largest |H| ratio to
/// the same point's x there is at most this (−20 dB).
pub const CROSS_INSIGNIFICANT: f64 = 0.1;
/// It "approaches" the x motion above when its largest ratio there is at least this (−6 dB).
pub const CROSS_APPROACHES: f64 = 0.5;

fn f_rocking(study: &Study) -> Finding {
    let c = Check::new(
        "rocking-and-out-of-axis",
        "§6.2.3, §6.2.4, §6.5.4, §7.1",
        "Rocking modes near 140 and 275 Hz (left–right reversed notches on A/B and 7/9); y and z motion insignificant below 80 Hz and approaching the x motion above it.",
    );
    if study.hybrid.is_none() {
        return c.done(
            Verdict::NotCheckable,
            "the model has one (x) degree of freedom per node: no rocking, pitch or yaw modes and no y or z response".into(),
            None,
            BTreeMap::new(),
        );
    }
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let mut n = BTreeMap::new();
    let mut ev = vec![];
    // Rocking: the modes the symmetric drive leaves unexcited are the left–right
    // antisymmetric ones; each measured frequency needs one within NEAR_FRACTION.
    let mut rocking_ok = true;
    for target in ROCKING_HZ {
        let near = b
            .unexcited_hz
            .iter()
            .copied()
            .min_by(|x, y| (x - target).abs().total_cmp(&(y - target).abs()));
        match near {
            Some(f) => {
                let pct = 100.0 * (f - target) / target;
                rocking_ok &= pct.abs() <= 100.0 * NEAR_FRACTION;
                n.insert(format!("antisymmetric_mode_hz.near_{target:.0}"), f);
                ev.push(format!(
                    "the antisymmetric mode nearest {target:.0} Hz is at {f:.1} Hz ({pct:+.1} %)"
                ));
            }
            None => {
                rocking_ok = false;
                ev.push(format!(
                    "no antisymmetric mode in the band near {target:.0} Hz"
                ));
            }
        }
    }
    ev.push(format!(
        "{} modes in the band are left unexcited by the symmetric drive at A and B (so the model's response shows none of them)",
        b.unexcited_hz.len()
    ));
    // Cross-axis: channels `P:y` / `P:z` against `P` (x) of the same point, relative to control.
    let f = &b.frf.frequency_hz;
    let mut cross = vec![];
    for (name, _) in &b.frf.channel_nodes {
        let Some((point, axis)) = name.rsplit_once(':') else {
            continue;
        };
        if axis != "y" && axis != "z" {
            continue;
        }
        let (Some(cz), Some(cx)) = (b.frf.channel(name), b.frf.channel(point)) else {
            continue;
        };
        let ratio = |lo: f64, hi: f64| {
            f.iter()
                .zip(cz.h.iter().zip(&cx.h))
                .filter(|(fr, _)| (lo..hi).contains(*fr))
                .map(|(_, (a, x))| math::norm(*a) / math::norm(*x).max(1e-300))
                .fold(0.0f64, f64::max)
        };
        let below = ratio(f[0], CROSS_AXIS_HZ);
        let above = ratio(CROSS_AXIS_HZ, f64::INFINITY);
        n.insert(format!("cross_ratio_below.{name}"), below);
        n.insert(format!("cross_ratio_above.{name}"), above);
        cross.push((name.clone(), below, above));
    }
    if cross.is_empty() {
        ev.push("no y or z channel (`P:y`, `P:z`) to compare with x".into());
        return c.done(Verdict::Inconclusive, ev.join("; "), None, n);
    }
    let excited: Vec<_> = cross
        .iter()
        .filter(|(_, _, a)| *a > NOT_EXCITED_RATIO)
        .collect();
    let r = |v: f64| {
        if v < 1e-3 {
            format!("{v:.1e}")
        } else {
            format!("{v:.3}")
        }
    };
    for (name, below, above) in &cross {
        ev.push(format!(
            "largest |{name}|/|{}| {} below {CROSS_AXIS_HZ:.0} Hz, {} above",
            name.rsplit_once(':').map_or("x", |p| p.0),
            r(*below),
            r(*above)
        ));
    }
    let cross_ok = !excited.is_empty()
        && excited
            .iter()
            .all(|(_, b, a)| *b <= CROSS_INSIGNIFICANT && *a >= CROSS_APPROACHES);
    let ok = rocking_ok && cross_ok;
    let nearest: Vec<String> = ROCKING_HZ
        .iter()
        .map(
            |t| match n.get(&format!("antisymmetric_mode_hz.near_{t:.0}")) {
                Some(f) => format!("{f:.1} Hz for {t:.0} Hz"),
                None => format!("none for {t:.0} Hz"),
            },
        )
        .collect();
    let failing: Vec<String> = excited
        .iter()
        .filter(|(_, b, a)| !(*b <= CROSS_INSIGNIFICANT && *a >= CROSS_APPROACHES))
        .map(|(name, b, a)| format!("{name} {} below / {} above", r(*b), r(*a)))
        .collect();
    let why = match (rocking_ok, cross_ok) {
        (false, _) => format!(
            "the model's nearest antisymmetric modes ({}) are not within {:.0} % of the measured rocking",
            nearest.join(", "),
            100.0 * NEAR_FRACTION
        ),
        (true, false) if excited.is_empty() => format!(
            "no cross-axis channel responds to the symmetric drive (largest ratio to x at most {NOT_EXCITED_RATIO:e})"
        ),
        _ => format!(
            "cross-axis |H| ratio to x not at most {CROSS_INSIGNIFICANT} below {CROSS_AXIS_HZ:.0} Hz and at least {CROSS_APPROACHES} above: {}",
            failing.join(", ")
        ),
    };
    c.done(Verdict::of(ok), ev.join("; "), (!ok).then_some(why), n)
}

/// A cross-axis channel whose largest |H| ratio to x stays below this is not excited (y on the
/// centre line of the symmetric model, round-off).
pub const NOT_EXCITED_RATIO: f64 = 1e-6;

fn f_rises_outboard(study: &Study) -> Finding {
    let c = Check::new(
        "first-notch-rises-outboard",
        "§6.2.2, §6.4.2, §7.1",
        "The first notch (anti-resonance) frequency rises along the load path, A < G < C < E < 2 < 5 (re control 8): the point farthest from the shaker has the highest first notch.",
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let vals: Vec<Option<f64>> = LOAD_PATH.iter().map(|ch| fnotch(b, ch)).collect();
    let ok =
        vals.iter().all(Option::is_some) && vals.windows(2).all(|w| w[0].unwrap() < w[1].unwrap());
    let mut ev = String::from("first notch re control 8: ");
    let mut n = BTreeMap::new();
    for (i, (ch, v)) in LOAD_PATH.iter().zip(&vals).enumerate() {
        if i > 0 {
            ev.push_str(match (vals[i - 1], *v) {
                (Some(a), Some(b)) if a < b => " < ",
                _ => " ≥ ",
            });
        }
        ev.push_str(&format!("{ch} {} Hz", hz(*v)));
        if let Some(v) = v {
            n.insert(format!("first_notch_hz.{ch}"), *v);
        }
    }
    c.done(
        Verdict::of(ok),
        ev,
        Some("the load path's first notches are not in ascending order in the model".into()),
        n,
    )
}

fn f_largest_steps(study: &Study) -> Finding {
    let c = Check::new(
        "largest-steps-c-e-and-2-5",
        "§6.4.2",
        "Along the load path the largest changes of first-notch frequency occur from C to E and from 2 to 5.",
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let vals: Option<Vec<f64>> = LOAD_PATH.iter().map(|ch| fnotch(b, ch)).collect();
    let Some(vals) = vals else {
        return c.missing("a load-path channel has no first notch");
    };
    let mut steps: Vec<(String, f64)> = (1..vals.len())
        .map(|i| {
            (
                format!("{}→{}", LOAD_PATH[i - 1], LOAD_PATH[i]),
                vals[i] - vals[i - 1],
            )
        })
        .collect();
    let n = steps
        .iter()
        .map(|(k, v)| (format!("step_hz.{k}"), *v))
        .collect();
    let ev = steps
        .iter()
        .map(|(k, v)| format!("{k} {v:+.1} Hz"))
        .collect::<Vec<_>>()
        .join(", ");
    steps.sort_by(|a, b| b.1.total_cmp(&a.1));
    let top: Vec<&str> = steps.iter().take(2).map(|s| s.0.as_str()).collect();
    let ok = top.contains(&"C→E") && top.contains(&"2→5");
    c.done(
        Verdict::of(ok),
        format!(
            "first-notch steps re control 8: {ev}; the two largest: {}",
            top.join(" and ")
        ),
        Some(format!(
            "in the model the two largest steps are {}",
            top.join(" and ")
        )),
        n,
    )
}

fn f_side_channels(study: &Study) -> Finding {
    let c = Check::new(
        "side-channels-lack-first-notch",
        "§6.2.3",
        "The side channels 1, 3, 4 and 6 do not show the first notch of the centre channels 2 and 5 (no notch within 5 % of it).",
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let mut ok = true;
    let mut ev = vec![];
    let mut n = BTreeMap::new();
    for (centre, sides) in [("2", ["1", "3"]), ("5", ["4", "6"])] {
        let Some(fc) = fnotch(b, centre) else {
            return c.missing(&format!("channel {centre} has no first notch"));
        };
        for s in sides {
            let near = b.notches.get(s).and_then(|list| {
                list.iter()
                    .map(|n| n.frequency_hz)
                    .min_by(|a, b| (a - fc).abs().total_cmp(&(b - fc).abs()))
            });
            ok &= near.is_none_or(|f| (f - fc).abs() > 0.05 * fc);
            ev.push(format!(
                "{s}: nearest notch to {centre}'s first ({fc:.1} Hz) {}",
                near.map_or("none".into(), |f| format!("{f:.1} Hz"))
            ));
            if let Some(f) = near {
                n.insert(format!("{s}.nearest_notch_hz"), f);
            }
        }
    }
    c.done(
        Verdict::of(ok),
        ev.join("; "),
        Some("a side channel notches within 5 % of its centre channel's first notch".into()),
        n,
    )
}

fn f_side_only_notch(study: &Study) -> Finding {
    let lo = 1700.0 * (1.0 - NEAR_FRACTION);
    let hi = 1700.0 * (1.0 + NEAR_FRACTION);
    let c = Check::new(
        "side-only-notch-near-1700",
        "§6.2.3",
        &format!(
            "Near 1700 Hz there is a second, reversed mode: every side channel (1, 3, 4, 6) has a notch in {lo:.0}–{hi:.0} Hz that neither centre channel (2, 5) has within 2 %."
        ),
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let centre: Vec<f64> = ["2", "5"]
        .iter()
        .flat_map(|ch| b.notches.get(*ch).into_iter().flatten())
        .map(|n| n.frequency_hz)
        .collect();
    let mut ok = true;
    let mut ev = vec![];
    let mut off = vec![];
    let mut n = BTreeMap::new();
    for s in ["1", "3", "4", "6"] {
        let only: Vec<f64> = b
            .notches
            .get(s)
            .into_iter()
            .flatten()
            .map(|n| n.frequency_hz)
            .filter(|f| centre.iter().all(|c| (c - f).abs() > 0.02 * f))
            .collect();
        let hit = only.iter().find(|f| (lo..=hi).contains(*f));
        ok &= hit.is_some();
        if hit.is_none() {
            off.push(s);
        }
        ev.push(format!(
            "{s}: side-only notches {}",
            if only.is_empty() {
                "none".to_string()
            } else {
                only.iter()
                    .map(|f| format!("{f:.1} Hz"))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        ));
        if let Some(f) = hit {
            n.insert(format!("{s}.side_only_notch_hz"), *f);
        }
    }
    c.done(
        Verdict::of(ok),
        ev.join("; "),
        Some(format!(
            "the model does have notches the centre line lacks (the reversed mode), but for channel(s) {} none falls in {lo:.0}–{hi:.0} Hz",
            off.join(", ")
        )),
        n,
    )
    .with_note("the thesis calls mode matching above 1500 Hz approximate (§6.3)")
}

fn f_channel_2(study: &Study) -> Finding {
    let c = Check::new(
        "channel-2-two-notches-no-resonance",
        "§6.2.1",
        &format!(
            "Under control at 8, channel 2 shows two notches and no resonance of significant amplitude (|H| ≤ {LARGE_H}) except a minor one near 1600 Hz (1500–1700 Hz)."
        ),
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let Some(ch) = b.frf.channel("2") else {
        return c.missing("no channel 2");
    };
    let f = &b.frf.frequency_hz;
    let m = ch.magnitude();
    let (fo, mo): (Vec<f64>, Vec<f64>) = f
        .iter()
        .zip(&m)
        .filter(|(x, _)| !(1500.0..=1700.0).contains(*x))
        .map(|(x, y)| (*x, *y))
        .unzip();
    let p = Peak::of(&fo, &mo);
    let list: Vec<f64> = b
        .notches
        .get("2")
        .into_iter()
        .flatten()
        .map(|n| n.frequency_hz)
        .collect();
    let ok = list.len() == 2 && p.magnitude <= LARGE_H;
    let listed = list
        .iter()
        .map(|f| format!("{f:.1} Hz"))
        .collect::<Vec<_>>()
        .join(", ");
    c.done(
        Verdict::of(ok),
        format!(
            "|H| of 2 re 8: {} notches ({listed}), largest |H| outside 1500–1700 Hz {:.2} at {:.0} Hz",
            list.len(),
            p.magnitude,
            p.frequency_hz
        ),
        Some(format!(
            "the model's channel 2 has {} notches ({listed}) and a {:.2} peak at {:.0} Hz",
            list.len(),
            p.magnitude,
            p.frequency_hz
        )),
        nums(&[
            ("notches", list.len() as f64),
            ("peak_outside_1500_1700", p.magnitude),
            ("peak_hz", p.frequency_hz),
        ]),
    )
    .with_note("the model's damping is the thesis's rough estimate (Table 5.11), and §6.4.3 finds the magnitudes the model's weakest point")
}

fn f_uncontrolled(study: &Study) -> Finding {
    let c = Check::new(
        "uncontrolled-resonances-400-1800",
        "§6.4.1",
        &format!(
            "Uncontrolled (drive = reference), the control point 8 resonates near 400 and near 1800 Hz: |Ẍ_8/Ẍ_A| has a local maximum above 1 within {:.0} % of each.",
            100.0 * NEAR_FRACTION
        ),
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let t: Vec<f64> = b
        .frf
        .control_response
        .iter()
        .map(|v| math::norm(*v))
        .collect();
    let pk = local_maxima(&b.frf.frequency_hz, &t, 1.0);
    let mut ok = true;
    let mut n = BTreeMap::new();
    for target in [400.0, 1800.0] {
        let near = pk
            .iter()
            .filter(|(f, _)| (f - target).abs() <= NEAR_FRACTION * target)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        ok &= near.is_some();
        if let Some((f, m)) = near {
            n.insert(format!("near_{target:.0}.frequency_hz"), *f);
            n.insert(format!("near_{target:.0}.magnitude"), *m);
        }
    }
    c.done(
        Verdict::of(ok),
        format!(
            "local maxima of |Ẍ_8/Ẍ_A| above 1: {}",
            pk.iter()
                .map(|(f, m)| format!("{m:.2} at {f:.0} Hz"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Some("the model's fixed-base resonances seen at 8 lie elsewhere".into()),
        n,
    )
}

fn f_correlation(study: &Study) -> Finding {
    let c = Check::new(
        "notch-frequency-correlation",
        "§6.4.3, §7.1",
        &format!(
            "Notch-frequency correlation with the experiment is quite good: every first notch the thesis states (A, G, C, E, 2, 5) within ±{CORRELATION_PCT:.0} %."
        ),
    );
    if study.experiment.is_empty() || study.experiment.iter().any(|e| e.error_pct.is_none()) {
        return c.missing("a stated channel has no model notch");
    }
    let bad: Vec<&ExperimentRow> = study
        .experiment
        .iter()
        .filter(|e| e.error_pct.unwrap().abs() > CORRELATION_PCT)
        .collect();
    let ev = study
        .experiment
        .iter()
        .map(|e| format!("{} {:+.1} %", e.channel, e.error_pct.unwrap()))
        .collect::<Vec<_>>()
        .join(", ");
    let n = study
        .experiment
        .iter()
        .map(|e| (format!("{}.error_pct", e.channel), e.error_pct.unwrap()))
        .collect();
    let missed = bad
        .iter()
        .map(|e| format!("{} {:+.1} %", e.channel, e.error_pct.unwrap()))
        .collect::<Vec<_>>()
        .join(", ");
    let explanation = match &study.notch_cause {
        Some(nc) => format!(
            "{missed} miss the ±{CORRELATION_PCT:.0} %. {}",
            notch_cause_words(nc)
        ),
        None => format!("{missed} miss the ±{CORRELATION_PCT:.0} %"),
    };
    c.done(
        Verdict::of(bad.is_empty()),
        format!("model − stated, against the middle of a stated range: {ev}"),
        Some(explanation),
        n,
    )
}

/// The numbers of a [`NotchCause`](super::notch_cause::NotchCause) in words.
pub fn notch_cause_words(nc: &super::notch_cause::NotchCause) -> String {
    let at = nc
        .notches_at_scale
        .iter()
        .map(|(c, f)| {
            let err = EXPERIMENT
                .iter()
                .find(|e| e.0 == c)
                .zip(*f)
                .map_or(String::new(), |(e, f)| {
                    format!(" ({:+.1} %)", 100.0 * (f / (0.5 * (e.1 + e.2)) - 1.0))
                });
            format!("{c} {}{err}", hz(*f))
        })
        .collect::<Vec<_>>()
        .join(", ");
    use super::notch_cause::{THESIS_SDOF_MASS_KG, THESIS_SDOF_PIN_K};
    let w = 2.0 * std::f64::consts::PI;
    format!(
        "The thesis first sized the pin joint as one degree of freedom (§5.2.2, Eq. 5.9): Σk = ω²m = {:.4e} N/m, {:.1} Hz on the {:.2} kg of table and driver bar; it then raised the springs by Eq. 5.12 until its model's {} notch matched the measured one, to Table 5.10's Σk = {:.4e} N/m (×{:.3}), the springs of this model. With them this model puts {}'s notch re {} at {:.1} Hz ({:+.1} % over {:.0} Hz); the mass that resonates on Σk at that frequency is {:.1} kg, against {:.1} kg outboard of the joint (E, F, 1–9). The notch follows the pin-joint springs with ∂ln f/∂ln k = {:.3} (0.5 for one degree of freedom); the largest single springs: {}. With the one-degree-of-freedom springs (×{:.3}) this model puts {} at {} Hz; the springs alone at {:.3} × Table 5.10 (Eq. 5.12 iterated, {} steps) put it at {:.0} Hz, and then the first notches are {at}. So the same springs give {:.0} Hz in the thesis's model (by §5.2.2's account of its iteration) and {:.1} Hz in this one: Table 5.10's pin joint does not reproduce its own tuning target here",
        THESIS_SDOF_PIN_K,
        (THESIS_SDOF_PIN_K / THESIS_SDOF_MASS_KG).sqrt() / w,
        THESIS_SDOF_MASS_KG,
        nc.channel,
        nc.pin_joint_k_n_per_m,
        nc.pin_joint_k_n_per_m / THESIS_SDOF_PIN_K,
        nc.channel,
        nc.control,
        nc.model_hz,
        100.0 * (nc.model_hz / nc.target_hz - 1.0),
        nc.target_hz,
        nc.effective_mass_kg,
        nc.outboard_mass_kg,
        nc.pin_joint.dlnf_dlnk,
        nc.top
            .iter()
            .map(|s| format!("{} {:.3}", s.connection, s.dlnf_dlnk))
            .collect::<Vec<_>>()
            .join(", "),
        nc.sdof_scale,
        nc.channel,
        hz(nc.sdof_springs_hz),
        nc.scale_for_target,
        nc.iterations,
        nc.target_hz,
        nc.target_hz,
        nc.model_hz,
    )
}

fn f_control_5_slower(study: &Study) -> Finding {
    let c = Check::new(
        "control-at-5-slower",
        "§6.5.1",
        &format!(
            "With control at 5 the drive takes longer to equalize than with control at 8: at least {:.0} % more loops to tolerance at full level (or never, where 8 gets there).",
            100.0 * (SLOWER_FACTOR - 1.0)
        ),
    );
    let Some([b, c5]) = study.get_all(["baseline", "control-5"]) else {
        return c.missing("no baseline or control-5");
    };
    let lt = |s: &ScenarioResult| s.run.loops_to_tolerance;
    let show = |v: Option<usize>| v.map_or("never".to_string(), |v| v.to_string());
    let (l8, l5) = (lt(b), lt(c5));
    if l8.is_none() {
        return c.done(
            Verdict::Inconclusive,
            format!(
                "control at 8 never reached tolerance at full level ({}); control at 5: {}",
                b.run.reason,
                show(l5)
            ),
            None,
            BTreeMap::new(),
        );
    }
    let l8v = l8.unwrap() as f64;
    let slower = l5.is_none_or(|a| a as f64 >= SLOWER_FACTOR * l8v && a as f64 > l8v);
    let err = |s: &ScenarioResult| {
        let v: Vec<f64> = s
            .run
            .loops
            .iter()
            .filter(|l| !l.pretest)
            .take(l8.unwrap())
            .map(|l| l.error_rms_db)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let mut n = nums(&[
        ("baseline.loops_to_tolerance", l8v),
        ("baseline.mean_error_rms_db", err(b)),
        ("control-5.mean_error_rms_db", err(c5)),
    ]);
    if let Some(v) = l5 {
        n.insert("control-5.loops_to_tolerance".into(), v as f64);
    }
    c.done(
        Verdict::of(slower),
        format!(
            "loops to tolerance (from the −12 dB start): control 8 {}, control 5 {}; mean rms control error over those first {} loops: control 8 {:.2} dB, control 5 {:.2} dB",
            show(l8),
            show(l5),
            l8.unwrap(),
            err(b),
            err(c5)
        ),
        Some(format!(
            "control 8 reaches tolerance in {} loops and control 5 in {}, with mean rms control errors {:.2} and {:.2} dB over those loops: for a linear plant the update D_i = D^E_(i−1)·R/C^E_i (Eqs 4.1–4.3) converges at a rate set by the discount P alone, whatever |H| is at the control point, and these runs share P and the seed",
            show(l8),
            show(l5),
            err(b),
            err(c5)
        )),
        n,
    )
    .with_note("the thesis's rig had a 3.4 s update lag, measurement noise in 5's deeper anti-resonance and a nonlinear joint, which the model does not; they may explain the slower equalization the thesis saw, but this study does not compute them")
}

fn f_control_5_overdriven(study: &Study) -> Finding {
    let c = Check::new(
        "control-at-5-overdriven",
        "§6.5.1",
        &format!(
            "With control at 5 the system is overdriven at 5's anti-resonance: at the peak of the drive demand |Ẍ_A/Ẍ_5|, channels 2 and 8 see |H| > {LARGE_H} re 5."
        ),
    );
    let Some(c5) = study.get("control-5") else {
        return c.missing("no control-5");
    };
    let p = c5.drive_demand_peak;
    let (Some(h2), Some(h8)) = (c5.h_at("2", p.frequency_hz), c5.h_at("8", p.frequency_hz)) else {
        return c.missing("no channel 2 or 8");
    };
    let ok = h2 > LARGE_H && h8 > LARGE_H;
    c.done(
        Verdict::of(ok),
        format!(
            "drive demand peak {:.2} at {:.0} Hz; there |H| re 5: channel 2 {h2:.2}, channel 8 {h8:.2}",
            p.magnitude, p.frequency_hz
        ),
        Some("in the model 5's anti-resonance is too shallow to overdrive 2 and 8".into()),
        nums(&[
            ("control-5.drive_demand_peak", p.magnitude),
            ("control-5.drive_demand_peak_hz", p.frequency_hz),
            ("h2", h2),
            ("h8", h8),
        ]),
    )
}

/// The limit with the smallest margin over a run.
fn closest_limit(r: &crate::control::RunResult) -> Option<(&str, &crate::control::run::LimitMax)> {
    r.limits
        .iter()
        .min_by(|a, b| a.1.margin_pct.total_cmp(&b.1.margin_pct))
        .map(|(k, m)| (k.as_str(), m))
}

fn f_control_2_aborts(study: &Study) -> Finding {
    let c = Check::new(
        "control-at-2-aborts",
        "§6.5.1, §7.1",
        "With control at 2 too much energy is required, limits are exceeded and the test shuts down before full level.",
    );
    let Some(c2) = study.get("control-2") else {
        return c.missing("no control-2");
    };
    let r = &c2.run;
    let aborted = r.status == Status::Aborted;
    let loops = r.loops.iter().filter(|l| !l.pretest).count();
    c.done(
        Verdict::of(aborted && !r.full_level_reached),
        format!(
            "control at 2: {} after {loops} loops, full level {}; {}",
            if aborted { "aborted" } else { "completed" },
            if r.full_level_reached {
                "reached"
            } else {
                "not reached"
            },
            r.reason
        ),
        Some(match closest_limit(r) {
            Some((k, m)) => format!(
                "the model's shaker fed 2's anti-resonance (drive demand peak {:.1} at {:.0} Hz) within its limits: its closest limit over the run, {k}, reached {:.4} of {:.4} {} ({:.1} % margin)",
                c2.drive_demand_peak.magnitude,
                c2.drive_demand_peak.frequency_hz,
                m.max,
                m.rating,
                m.unit,
                m.margin_pct
            ),
            None => format!(
                "the model's shaker could feed 2's anti-resonance (drive demand peak {:.1} at {:.0} Hz) within its limits",
                c2.drive_demand_peak.magnitude, c2.drive_demand_peak.frequency_hz
            ),
        }),
        nums(&[
            ("control-2.aborted", aborted as u8 as f64),
            (
                "control-2.full_level_reached",
                r.full_level_reached as u8 as f64,
            ),
            ("control-2.loops", loops as f64),
        ]),
    )
}

fn f_control_harder_inboard(study: &Study) -> Finding {
    let c = Check::new(
        "control-harder-inboard",
        "§6.5.1, §7.1",
        "Control becomes more difficult as the control accelerometer moves inboard (8 → 5 → 2): the control point's anti-resonance needs ever more drive (peak drive demand |Ẍ_A/Ẍ_c| rises) and the run's drive, scaled to full level, rises.",
    );
    let list: Option<Vec<&ScenarioResult>> = ["baseline", "control-5", "control-2"]
        .iter()
        .map(|n| study.get(n))
        .collect();
    let Some(list) = list else {
        return c.missing("a control-location scenario is missing");
    };
    let demand: Vec<f64> = list.iter().map(|s| s.drive_demand_peak.magnitude).collect();
    let drive: Vec<f64> = list
        .iter()
        .map(|s| {
            last_main(&s.run).map_or(f64::NAN, |l| {
                l.drive_rms_g / math::powf(10.0, l.level_db / 20.0)
            })
        })
        .collect();
    let inc = |v: &[f64]| v.windows(2).all(|w| w[0] < w[1]);
    let ok = inc(&demand) && inc(&drive);
    let mut n = BTreeMap::new();
    let mut ev = vec![];
    for ((s, d), r) in list.iter().zip(&demand).zip(&drive) {
        let ch = &s.scenario.control;
        n.insert(format!("control-{ch}.drive_demand_peak"), *d);
        n.insert(format!("control-{ch}.drive_rms_full_level_g"), *r);
        ev.push(format!(
            "control {ch}: demand peak {d:.2} at {:.0} Hz, last drive {r:.2} g rms at full level",
            s.drive_demand_peak.frequency_hz
        ));
    }
    c.done(
        Verdict::of(ok),
        ev.join("; ")
            + " (the last drive of an aborted run is scaled from its level to full level)",
        Some("in the model the drive needed does not grow monotonically inboard".into()),
        n,
    )
}

const MASS_SCENARIOS: [&str; 4] = [
    "mass-56lb-2-5",
    "mass-112lb-2-5",
    "mass-56lb-5-8",
    "mass-112lb-5-8",
];

fn f_mass_driven_peak(study: &Study) -> Finding {
    let c = Check::new(
        "mass-driven-peak",
        "§6.5.2, §6.5.3, §7.1",
        &format!(
            "A mass induces an anti-resonance at the control point 8, which control compensates, overdriving the rest of the table: at the peak f* of the drive demand |Ẍ_A/Ẍ_8| the demand is at least {DEMAND_FACTOR}× the baseline's at f*, and a table channel has |H| > 1 and above the baseline's there."
        ),
    );
    let Some(b) = study.get("baseline") else {
        return c.missing("no baseline");
    };
    let mut ok = true;
    let mut any = false;
    let mut ev = vec![];
    let mut n = BTreeMap::new();
    let table_max = |s: &ScenarioResult, f: f64| {
        TABLE
            .iter()
            .filter(|ch| **ch != s.scenario.control)
            .filter_map(|ch| Some((s.h_at(ch, f)?, *ch)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    };
    for name in MASS_SCENARIOS {
        let Some(s) = study.get(name) else { continue };
        any = true;
        let f = s.drive_demand_peak.frequency_hz;
        let d = s.drive_demand_peak.magnitude;
        let d0 = b.demand_at(f).unwrap_or(f64::NAN);
        let (Some((h, ch)), Some((h0, _))) = (table_max(s, f), table_max(b, f)) else {
            ok = false;
            continue;
        };
        ok &= d >= DEMAND_FACTOR * d0 && h > 1.0 && h > h0;
        ev.push(format!(
            "{name}: demand {d:.2} at {f:.0} Hz (baseline {d0:.2}), table |H| there {h:.2} (channel {ch}; baseline {h0:.2})"
        ));
        n.insert(format!("{name}.demand_peak"), d);
        n.insert(format!("{name}.demand_peak_hz"), f);
        n.insert(format!("{name}.baseline_demand"), d0);
        n.insert(format!("{name}.table_h"), h);
        n.insert(format!("{name}.baseline_table_h"), h0);
    }
    if !any {
        return c.missing("no mass scenario");
    }
    c.done(
        Verdict::of(ok),
        ev.join("; "),
        Some("a mass's induced anti-resonance at 8 is not strong enough in the model to overdrive the table".into()),
        n,
    )
}

/// (pair label, inboard channels, per channel (baseline, 56 lb, 112 lb) first notches).
type MassShifts = (String, Vec<(String, f64, f64, f64)>);

fn mass_shifts(study: &Study) -> Vec<MassShifts> {
    let Some(b) = study.get("baseline") else {
        return vec![];
    };
    let mut out = vec![];
    for (light, heavy) in [
        ("mass-56lb-2-5", "mass-112lb-2-5"),
        ("mass-56lb-5-8", "mass-112lb-5-8"),
    ] {
        let (Some(l), Some(h)) = (study.get(light), study.get(heavy)) else {
            continue;
        };
        let pair = &l.scenario.masses[0].between;
        let rows = inboard_of(pair)
            .into_iter()
            .filter(|ch| *ch != b.scenario.control)
            .filter_map(|ch| {
                Some((
                    ch.to_string(),
                    fnotch(b, ch)?,
                    fnotch(l, ch)?,
                    fnotch(h, ch)?,
                ))
            })
            .collect();
        out.push((pair.join("–"), rows));
    }
    out
}

fn f_masses_lower(study: &Study) -> Finding {
    let c = Check::new(
        "masses-lower-inboard-notches",
        "§6.5.2, §6.5.3, §7.1",
        "Attaching a mass (56 or 112 lb) lowers the first notch of every channel inboard of it (shaker, fixture, driver bar, and the table rows inboard of the attachment row).",
    );
    let sh = mass_shifts(study);
    if sh.is_empty() || sh.iter().any(|(_, r)| r.is_empty()) {
        return c.missing("no mass scenarios with inboard notches");
    }
    let mut ok = true;
    let mut ev = vec![];
    let mut raised = vec![];
    let mut n = BTreeMap::new();
    for (pair, rows) in &sh {
        let mut parts = vec![];
        for (ch, f0, f1, f2) in rows {
            ok &= f1 < f0 && f2 < f0;
            if f1 >= f0 {
                raised.push(format!(
                    "{ch} by {:+.1} Hz with 56 lb between {pair}",
                    f1 - f0
                ));
            }
            if f2 >= f0 {
                raised.push(format!(
                    "{ch} by {:+.1} Hz with 112 lb between {pair}",
                    f2 - f0
                ));
            }
            parts.push(format!("{ch} {:+.1}/{:+.1}", f1 - f0, f2 - f0));
            n.insert(format!("{pair}.{ch}.shift_56lb_hz"), f1 - f0);
            n.insert(format!("{pair}.{ch}.shift_112lb_hz"), f2 - f0);
        }
        ev.push(format!(
            "mass between {pair}, first-notch shift 56 lb/112 lb (Hz): {}",
            parts.join(", ")
        ));
    }
    c.done(
        Verdict::of(ok),
        ev.join("; "),
        Some(format!(
            "the plate hangs on two {:.4e} N/m springs, which also join its two table nodes through a stiff path (two springs in series) in parallel with the table; where that stiffening outweighs the added mass the notch rises — here {}",
            study.test_mass_spring_n_per_m,
            raised.join(", ")
        )),
        n,
    )
}

fn f_heavier(study: &Study) -> Finding {
    let c = Check::new(
        "heavier-mass-lowers-more",
        "§6.5.2, §7.1",
        "A heavier mass (112 lb) lowers the first notches of the inboard channels more than a lighter one (56 lb).",
    );
    let sh = mass_shifts(study);
    if sh.is_empty() || sh.iter().any(|(_, r)| r.is_empty()) {
        return c.missing("no mass scenarios with inboard notches");
    }
    let mut ok = true;
    let mut ev = vec![];
    let mut n = BTreeMap::new();
    let mut not = vec![];
    for (pair, rows) in &sh {
        let worst = rows
            .iter()
            .map(|(ch, _, f1, f2)| (f2 - f1, ch.as_str()))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .expect("non-empty");
        ok &= worst.0 < 0.0;
        if worst.0 >= 0.0 {
            not.push(format!("{} between {pair}", worst.1));
        }
        ev.push(format!(
            "mass between {pair}: 112 lb minus 56 lb first notch is at most {:+.1} Hz (channel {}) over {} inboard channels",
            worst.0,
            worst.1,
            rows.len()
        ));
        n.insert(format!("{pair}.max_heavy_minus_light_hz"), worst.0);
    }
    c.done(
        Verdict::of(ok),
        ev.join("; "),
        Some(format!(
            "the heavier plate does not lower every inboard notch further ({}), the attachment springs' stiffening being the same for both",
            not.join(", ")
        )),
        n,
    )
}

fn mass_pairs(study: &Study) -> Vec<(&'static str, &ScenarioResult, &ScenarioResult)> {
    ["56lb", "112lb"]
        .into_iter()
        .filter_map(|lb| {
            let i = study.get(&format!("mass-{lb}-2-5"))?;
            let o = study.get(&format!("mass-{lb}-5-8"))?;
            (i.mass.is_some() && o.mass.is_some()).then_some((lb, i, o))
        })
        .collect()
}

fn f_outboard_notch(study: &Study) -> Finding {
    let c = Check::new(
        "outboard-mass-higher-notch",
        "§7.1",
        "Outboard attachment (between 5 and 8) gives the mass a higher first notch than inboard attachment (between 2 and 5).",
    );
    let pairs = mass_pairs(study);
    if pairs.is_empty() {
        return c.missing("no mass scenarios");
    }
    let mut ok = true;
    let mut ev = vec![];
    let mut n = BTreeMap::new();
    for (lb, i, o) in &pairs {
        let (mi, mo) = (i.mass.as_ref().unwrap(), o.mass.as_ref().unwrap());
        ok &= matches!((mi.first_notch_hz, mo.first_notch_hz), (Some(a), Some(b)) if b > a);
        ev.push(format!(
            "{lb}: mass node {} first notch {} Hz, {} {} Hz",
            mi.name,
            hz(mi.first_notch_hz),
            mo.name,
            hz(mo.first_notch_hz)
        ));
        if let Some(v) = mi.first_notch_hz {
            n.insert(format!("mass-{lb}-2-5.mass_first_notch_hz"), v);
        }
        if let Some(v) = mo.first_notch_hz {
            n.insert(format!("mass-{lb}-5-8.mass_first_notch_hz"), v);
        }
    }
    c.done(
        Verdict::of(ok),
        ev.join("; "),
        Some("in the model the outboard mass's first notch is not the higher one".into()),
        n,
    )
}

fn f_outboard_resonance(study: &Study) -> Finding {
    let c = Check::new(
        "outboard-mass-smaller-resonance",
        "§7.1",
        "Outboard attachment gives a smaller resonance in the mass's transfer function (largest |H| of the mass node re 8 over 10–2000 Hz) than inboard attachment.",
    );
    let pairs = mass_pairs(study);
    if pairs.is_empty() {
        return c.missing("no mass scenarios");
    }
    let mut ok = true;
    let mut ev = vec![];
    let mut n = BTreeMap::new();
    let mut why = vec![];
    let edge = |s: &ScenarioResult, p: &Peak| {
        if s.frf.frequency_hz.last() == Some(&p.frequency_hz) {
            " (band edge: the resonance lies above the band)"
        } else {
            ""
        }
    };
    for (lb, i, o) in &pairs {
        let (mi, mo) = (i.mass.as_ref().unwrap(), o.mass.as_ref().unwrap());
        let smaller = mo.peak.magnitude < mi.peak.magnitude;
        ok &= smaller;
        ev.push(format!(
            "{lb}: mass-node peak |H| {:.2} at {:.0} Hz{} between 2–5, {:.2} at {:.0} Hz{} between 5–8",
            mi.peak.magnitude,
            mi.peak.frequency_hz,
            edge(i, &mi.peak),
            mo.peak.magnitude,
            mo.peak.frequency_hz,
            edge(o, &mo.peak),
        ));
        n.insert(format!("mass-{lb}-2-5.mass_peak"), mi.peak.magnitude);
        n.insert(format!("mass-{lb}-5-8.mass_peak"), mo.peak.magnitude);
        let coincide = (o.drive_demand_peak.frequency_hz - mo.peak.frequency_hz).abs()
            <= 0.02 * mo.peak.frequency_hz;
        if !smaller && !coincide {
            why.push(format!(
                "with {lb} between 5 and 8 the mass's resonance ({:.0} Hz) is larger in the model",
                mo.peak.frequency_hz
            ));
        } else if !smaller {
            why.push(format!(
                "with {lb} between 5 and 8 the mass's mode ({:.0} Hz) pins the adjacent control point 8 into an anti-resonance (drive demand {:.1} at {:.0} Hz, against {:.1} for the inboard mass), and the controller overdrives the mass to fill it",
                mo.peak.frequency_hz,
                o.drive_demand_peak.magnitude,
                o.drive_demand_peak.frequency_hz,
                i.drive_demand_peak.magnitude
            ));
        }
    }
    c.done(Verdict::of(ok), ev.join("; "), Some(why.join("; ")), n)
}

/// First-notch shift of `ch`, scenario vs baseline, %.
fn shift_pct(b: &ScenarioResult, s: &ScenarioResult, ch: &str) -> Option<f64> {
    Some(100.0 * (fnotch(s, ch)? - fnotch(b, ch)?) / fnotch(b, ch)?)
}

fn f_pin_table(study: &Study) -> Finding {
    let c = Check::new(
        "pin-joint-table-unchanged",
        "§6.6, §7.1",
        &format!(
            "Pin-joint springs at 80 % and 120 % make little difference to channels 1–9, E and F: their first notches move by at most {UNCHANGED_PCT} %."
        ),
    );
    let Some([b, p8, p12]) = study.get_all(["baseline", "pin-80", "pin-120"]) else {
        return c.missing("no baseline or pin scenarios");
    };
    let chs: Vec<&str> = TABLE
        .iter()
        .chain(["E", "F"].iter())
        .copied()
        .filter(|ch| *ch != b.scenario.control)
        .collect();
    let mut worst = (0.0f64, String::new());
    let mut count = 0;
    for ch in &chs {
        for s in [p8, p12] {
            if let Some(r) = shift_pct(b, s, ch) {
                count += 1;
                if r.abs() >= worst.0.abs() {
                    worst = (r, format!("{ch} at {:.0} %", s.scenario.pin_scale * 100.0));
                }
            }
        }
    }
    if count == 0 {
        return c.missing("no table notches");
    }
    c.done(
        Verdict::of(worst.0.abs() <= UNCHANGED_PCT),
        format!(
            "largest first-notch shift over {} at 80 % and 120 %: {} ({})",
            chs.join(", "),
            if worst.0.abs() < 5e-4 {
                "below 0.001 %".to_string()
            } else {
                format!("{:+.3} %", worst.0)
            },
            worst.1
        ),
        Some(format!(
            "in the model the table's first notches follow the joint's springs: {} moves {:+.3} %, over the {UNCHANGED_PCT} % threshold",
            worst.1, worst.0
        )),
        nums(&[("table.max_abs_shift_pct", worst.0.abs())]),
    )
}

fn f_pin_moves(study: &Study) -> Finding {
    let c = Check::new(
        "pin-joint-moves-shaker-fixture",
        "§6.6",
        &format!(
            "In the shaker and fixture (A, B, G, H, C, D) the weaker joint (80 %) lowers and the stiffer joint (120 %) raises the first notch, each by more than {UNCHANGED_PCT} %."
        ),
    );
    let Some([b, p8, p12]) = study.get_all(["baseline", "pin-80", "pin-120"]) else {
        return c.missing("no baseline or pin scenarios");
    };
    let moved: Vec<(&str, f64, f64)> = SHAKER_SIDE
        .iter()
        .filter_map(|&ch| Some((ch, shift_pct(b, p8, ch)?, shift_pct(b, p12, ch)?)))
        .collect();
    if moved.is_empty() {
        return c.missing("no shaker-side notches");
    }
    let ok = moved
        .iter()
        .all(|(_, a, b)| *a < -UNCHANGED_PCT && *b > UNCHANGED_PCT);
    let mut n = BTreeMap::new();
    for (ch, a, b) in &moved {
        n.insert(format!("{ch}.shift_pct_80"), *a);
        n.insert(format!("{ch}.shift_pct_120"), *b);
    }
    c.done(
        Verdict::of(ok),
        format!(
            "first-notch shift at 80 % / 120 %: {}",
            moved
                .iter()
                .map(|(c, a, b)| format!("{c} {a:+.2} % / {b:+.2} %"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Some(format!(
            "these channels do not move by more than {UNCHANGED_PCT} % in the joint's direction at both scales: {}",
            moved
                .iter()
                .filter(|(_, a, b)| !(*a < -UNCHANGED_PCT && *b > UNCHANGED_PCT))
                .map(|(c, a, b)| format!("{c} {a:+.2} % / {b:+.2} %"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
        n,
    )
}

/// The damped mode of a scenario's base-driven model nearest `f_hz`: (frequency Hz, ζ).
fn mode_near(s: &ScenarioResult, f_hz: f64) -> Option<(f64, f64)> {
    s.modes
        .iter()
        .copied()
        .min_by(|a, b| (a.0 - f_hz).abs().total_cmp(&(b.0 - f_hz).abs()))
}

fn f_pin_depth(study: &Study) -> Finding {
    let c = Check::new(
        "pin-joint-softer-deeper-notch",
        "§6.6",
        "The magnitude (depth) of the notch at A increases as the joint stiffness is reduced: first-notch depth at 80 % > 100 % > 120 % (springs scaled, dampers nominal, as §6.6 varies them).",
    );
    let Some(sc) = study.get_all(["pin-80", "baseline", "pin-120"]) else {
        return c.missing("no pin scenarios");
    };
    let list: Option<Vec<(f64, f64)>> = sc
        .iter()
        .map(|s| {
            let f = fnotch(s, "A")?;
            Some((f, s.first_notch_depth_db("A")?))
        })
        .collect();
    let Some(fd) = list else {
        return c.missing("no notch at A");
    };
    let d: Vec<f64> = fd.iter().map(|x| x.1).collect();
    let ok = d[0] > d[1] && d[1] > d[2];
    let mut n = nums(&[
        ("depth_db_80", d[0]),
        ("depth_db_100", d[1]),
        ("depth_db_120", d[2]),
    ]);
    let mut ev = format!(
        "depth of A's first notch re 8 (springs scaled, dampers nominal): {:.2} dB at 80 %, {:.2} dB at 100 %, {:.2} dB at 120 %",
        d[0], d[1], d[2]
    );
    // Sensitivity: the springs and the dampers scaled together.
    let kc: Option<Vec<f64>> = ["pin-80-kc", "pin-120-kc"]
        .iter()
        .map(|n| study.get(n)?.first_notch_depth_db("A"))
        .collect();
    if let Some(kc) = &kc {
        n.insert("kc.depth_db_80".into(), kc[0]);
        n.insert("kc.depth_db_120".into(), kc[1]);
        ev.push_str(&format!(
            "; sensitivity, springs and dampers scaled together: {:.2} dB at 80 %, {:.2} dB at 120 % (the order {} there)",
            kc[0],
            kc[1],
            if kc[0] > d[1] && d[1] > kc[1] {
                "holds"
            } else {
                "does not hold"
            }
        ));
    }
    // The mode whose resonance at the control point is A's notch, and its damping ratio.
    let modes: Option<Vec<(f64, f64)>> = sc
        .iter()
        .zip(&fd)
        .map(|(s, (f, _))| mode_near(s, *f))
        .collect();
    let why = modes.map(|m| {
        for (pct, (f, z)) in ["80", "100", "120"].iter().zip(&m) {
            n.insert(format!("mode_hz_{pct}"), *f);
            n.insert(format!("mode_zeta_pct_{pct}"), 100.0 * z);
        }
        let z_falls = m[0].1 > m[1].1 && m[1].1 > m[2].1;
        let z_rises = m[0].1 < m[1].1 && m[1].1 < m[2].1;
        let d_rises = d[0] < d[1] && d[1] < d[2];
        format!(
            "A's first notch is the control point's resonance (|H_A8| = 1/|Ẍ_8/Ẍ_A|), the base-driven mode at {:.1} / {:.1} / {:.1} Hz (80 / 100 / 120 %) with damping ratio {:.3} / {:.3} / {:.3} %: with the dampers nominal, {} and the depth {}",
            m[0].0,
            m[1].0,
            m[2].0,
            100.0 * m[0].1,
            100.0 * m[1].1,
            100.0 * m[2].1,
            if z_falls {
                "the softer joint damps that mode more"
            } else if z_rises {
                "the stiffer joint damps that mode more"
            } else {
                "the damping ratio does not change monotonically"
            },
            if d_rises {
                format!("rises with the stiffness ({:+.2} dB from 80 % to 120 %)", d[2] - d[0])
            } else {
                format!("changes by {:+.2} dB from 80 % to 120 %", d[2] - d[0])
            }
        )
    });
    c.done(Verdict::of(ok), ev, why, n)
}

fn f_nl_response(study: &Study) -> Finding {
    let c = Check::new(
        "nonlinear-joint-larger-response",
        "§6.6",
        &format!(
            "Under the same drive, the slide-and-bang joint gives channel 2 much larger and more erratic motion than the linear joint: rms ratio > {LARGER_RMS_RATIO} and a larger kurtosis (more, and larger, spikes)."
        ),
    );
    let Some(t) = &study.time_response else {
        return c.missing_for(study, "slide-bang", "no time responses");
    };
    let ratio = t.slide_bang.rms_g / t.linear.rms_g;
    let ok = ratio > LARGER_RMS_RATIO && t.slide_bang.kurtosis > t.linear.kurtosis;
    c.done(
        Verdict::of(ok),
        format!(
            "channel 2 under {}, gap {:.3e} m: linear {:.3} g rms, {:.2} g peak, kurtosis {:.2}; slide-and-bang {:.3} g rms, {:.2} g peak, kurtosis {:.2} (rms ratio {ratio:.2})",
            t.drive,
            t.gap_m,
            t.linear.rms_g,
            t.linear.peak_g,
            t.linear.kurtosis,
            t.slide_bang.rms_g,
            t.slide_bang.peak_g,
            t.slide_bang.kurtosis
        ),
        Some(
            "in the model the banging joint does not enlarge channel 2's motion under this drive".into(),
        ),
        nums(&[
            ("linear.rms_g", t.linear.rms_g),
            ("linear.kurtosis", t.linear.kurtosis),
            ("slide-bang.rms_g", t.slide_bang.rms_g),
            ("slide-bang.kurtosis", t.slide_bang.kurtosis),
            ("rms_ratio", ratio),
        ]),
    )
}

fn f_nl_jumps(study: &Study) -> Finding {
    let c = Check::new(
        "nonlinear-joint-tolerance-jumps",
        "§6.6, §7.1",
        "With the slide-and-bang joint the controller cannot hold a flat control spectrum: run as the thesis's simulation ran (full level from the first loop, no tolerance aborts), it converges to the reference, jumps out, converges and jumps out again — at least 2 jumps out of tolerance, more than the linear joint under the same protocol.",
    );
    let (Some(lr), Some(nr)) = (
        study.get("baseline").and_then(|s| s.thesis_run.as_ref()),
        study.get("slide-bang").and_then(|s| s.thesis_run.as_ref()),
    ) else {
        return c.missing_for(study, "slide-bang", "no thesis-protocol runs");
    };
    let (l, s) = (ToleranceStats::of(lr), ToleranceStats::of(nr));
    if s.full_level_loops == 0 {
        return c.done(
            Verdict::Inconclusive,
            format!(
                "the slide-and-bang thesis-protocol run held no loop at full level: {}",
                nr.reason
            ),
            None,
            BTreeMap::new(),
        );
    }
    let ok = s.first_in.is_some() && s.jumps_out >= 2 && s.jumps_out > l.jumps_out;
    let (above, below) = match (nr.history.last(), nr.loops.last()) {
        (Some(h), Some(last)) => {
            let g = math::powf(10.0, last.level_db / 10.0);
            let a3 = math::powf(10.0, 0.3);
            let above = h
                .control_avg
                .iter()
                .zip(&nr.reference_g2hz)
                .filter(|(c, r)| **c > **r * g * a3)
                .count();
            let below = h
                .control_avg
                .iter()
                .zip(&nr.reference_g2hz)
                .filter(|(c, r)| **c < **r * g / a3)
                .count();
            (above, below)
        }
        _ => (0, 0),
    };
    let grms = nr.loops.last().map_or(f64::NAN, |l| l.control_grms_g);
    let ref_grms = (nr.reference_g2hz.iter().sum::<f64>()
        * nr.frequency_hz.first().copied().unwrap_or(f64::NAN))
    .sqrt();
    let show = |t: &ToleranceStats| {
        format!(
            "{} of {} full-level loops out of tolerance, first in tolerance {}, {} jumps out",
            t.loops_out,
            t.full_level_loops,
            t.first_in
                .map_or("never".into(), |v| format!("at loop {v}")),
            t.jumps_out
        )
    };
    let explanation = if s.first_in.is_none() {
        let side = if below == 0 && above > 0 {
            format!(
                "every line outside the band at the end lies above the reference ({above} lines; C^E {grms:.2} Grms against {ref_grms:.2} Grms), consistent with the pin's impacts putting energy on lines the drive does not command, which the per-line update D·R/C cannot take out"
            )
        } else {
            format!("at the end {above} lines lie above +3 dB and {below} below −3 dB")
        };
        format!(
            "in the model the controller never converges at all — worse than in the thesis, where it reached the reference between excursions; {side}"
        )
    } else {
        "once converged the slide-and-bang run stays in tolerance about as well as the linear one"
            .into()
    };
    c.done(
        Verdict::of(ok),
        format!(
            "thesis protocol, {:.0} s at full level: slide-and-bang {}; linear {}; slide-and-bang last loop {grms:.2} Grms (reference {ref_grms:.2} Grms), {above} lines above +3 dB, {below} below −3 dB",
            study.thesis_protocol_s,
            show(&s),
            show(&l)
        ),
        Some(explanation),
        nums(&[
            ("slide-bang.full_level_loops", s.full_level_loops as f64),
            ("slide-bang.loops_out", s.loops_out as f64),
            ("slide-bang.jumps_out", s.jumps_out as f64),
            ("slide-bang.first_in", s.first_in.map_or(f64::NAN, |v| v as f64)),
            ("linear.full_level_loops", l.full_level_loops as f64),
            ("linear.loops_out", l.loops_out as f64),
            ("linear.jumps_out", l.jumps_out as f64),
        ]),
    )
}

fn f_nl_frf(study: &Study) -> Finding {
    let c = Check::new(
        "nonlinear-joint-frf-unchanged",
        "§6.6",
        &format!(
            "Despite the erratic control, the nonlinear joint has little effect on the measured transfer functions: H1 re 8 of slide-and-bang vs linear (thesis protocol, lines more than 25 Hz from a notch with coherence ≥ 0.9 in both) differ by at most {FRF_UNCHANGED_DB} dB rms."
        ),
    );
    let Some([lin, nl]) = study.get_all(["baseline", "slide-bang"]) else {
        return c.missing_for(study, "slide-bang", "no baseline or slide-bang");
    };
    let (Some(lr), Some(nr)) = (&lin.thesis_run, &nl.thesis_run) else {
        return c.missing("no thesis-protocol runs");
    };
    if lr.frf.is_empty() || nr.frf.is_empty() {
        return c.done(
            Verdict::Inconclusive,
            "a thesis-protocol run measured no H1 (it did not hold full level long enough)".into(),
            None,
            BTreeMap::new(),
        );
    }
    let f = &lr.frf_frequency_hz;
    let mut diffs = vec![];
    let mut worst = (0.0f64, String::new(), 0.0);
    for ((ch, a), (_, b)) in lr.frf.iter().zip(&nr.frf) {
        if *ch == lin.scenario.control {
            continue;
        }
        let notches: Vec<f64> = lin
            .notches
            .get(ch)
            .map(|v| v.iter().map(|n| n.frequency_hz).collect())
            .unwrap_or_default();
        for k in 0..f.len() {
            let away = notches.iter().all(|n| (f[k] - n).abs() > 25.0);
            if !away || a.coherence[k] < 0.9 || b.coherence[k] < 0.9 {
                continue;
            }
            let d = 20.0 * math::log10(b.magnitude[k] / a.magnitude[k]);
            if d.is_finite() {
                if d.abs() > worst.0.abs() {
                    worst = (d, ch.clone(), f[k]);
                }
                diffs.push(d);
            }
        }
    }
    let n = diffs.len();
    let total = f.len() * lr.frf.len().saturating_sub(1);
    if n == 0 {
        return c.done(
            Verdict::Inconclusive,
            format!("no channel-line has coherence ≥ 0.9 in both runs (of {total})"),
            None,
            BTreeMap::new(),
        );
    }
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / n as f64).sqrt();
    let mut abs: Vec<f64> = diffs.iter().map(|d| d.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let p95 = abs[((0.95 * n as f64) as usize).min(n - 1)];
    c.done(
        Verdict::of(rms <= FRF_UNCHANGED_DB),
        format!(
            "{n} of {total} channel-lines compared: rms difference {rms:.2} dB, 95th percentile {p95:.2} dB, largest {:+.2} dB (channel {} at {:.0} Hz)",
            worst.0, worst.1, worst.2
        ),
        Some(
            "in the model the slipping joint changes the measured transfer functions re 8 by more than that".into(),
        ),
        nums(&[
            ("lines_compared", n as f64),
            ("rms_db", rms),
            ("p95_abs_db", p95),
            ("max_abs_db", worst.0.abs()),
        ]),
    )
}

fn f_nl_shutdown(study: &Study) -> Finding {
    let c = Check::new(
        "nonlinear-joint-shuts-down",
        "§6.6, §7.1",
        "A real controller (update lag, tolerance aborts) would probably be unable to cope with the slide-and-bang joint and the test would shut down: the Table 4.4 run of the slide-and-bang scenario aborts while the linear baseline completes.",
    );
    let Some([b, sb]) = study.get_all(["baseline", "slide-bang"]) else {
        return c.missing_for(study, "slide-bang", "no baseline or slide-bang");
    };
    let ok = sb.run.status == Status::Aborted && b.run.status == Status::Complete;
    c.done(
        Verdict::of(ok),
        format!(
            "slide-and-bang (gap {}): {}; linear baseline: {}",
            sb.run
                .joint_gap_m
                .map_or("-".into(), |g| format!("{g:.3e} m")),
            sb.run.reason,
            b.run.reason
        ),
        Some("the model's controller copes with the joint under the Table 4.4 protocol".into()),
        nums(&[
            (
                "slide-bang.aborted",
                (sb.run.status == Status::Aborted) as u8 as f64,
            ),
            (
                "baseline.aborted",
                (b.run.status == Status::Aborted) as u8 as f64,
            ),
        ]),
    )
}

fn run_json(r: &RunResult, with_wall_times: bool) -> serde_json::Value {
    use serde_json::json;
    let last = last_main(r);
    let t = ToleranceStats::of(r);
    let mut run = json!({
        "status": r.status,
        "reason": r.reason,
        "loops": r.loops.iter().filter(|l| !l.pretest).count(),
        "full_level_reached": r.full_level_reached,
        "loops_to_tolerance": r.loops_to_tolerance,
        "final_level_db": last.map(|l| l.level_db),
        "final_drive_rms_g": last.map(|l| l.drive_rms_g),
        "final_control_grms_g": last.map(|l| l.control_grms_g),
        "final_error_rms_db": last.map(|l| l.error_rms_db),
        "final_error_max_db": last.map(|l| l.error_max_db),
        "full_level_loops": t.full_level_loops,
        "full_level_loops_out_of_tolerance": t.loops_out,
        "tolerance_switches": t.switches,
        "first_in_tolerance": t.first_in,
        "jumps_out_of_tolerance": t.jumps_out,
        "joint_gap_m": r.joint_gap_m,
        "simulated_s": r.simulated_s,
        "drive": r.drive,
        "limits": r.limits.iter().cloned().collect::<BTreeMap<_, _>>(),
        "closest_limit": closest_limit(r).map(|(k, _)| k),
    });
    if with_wall_times {
        run["wall_s"] = json!(r.wall_s);
    }
    run
}

/// The numbers of a study as JSON (`study.json`): per scenario the first notches, peaks, drive
/// demand, the mass node's response and the runs' figures; the time-response statistics; the
/// findings; the experimental comparison. With `with_wall_times` false the wall times are left
/// out, so two runs compare equal.
pub fn to_json(study: &Study, with_wall_times: bool) -> serde_json::Value {
    use serde_json::json;
    let mut sc = serde_json::Map::new();
    for s in &study.scenarios {
        let mut v = json!({
            "description": s.scenario.description,
            "control": s.scenario.control,
            "seed": s.seed,
            "first_notch_hz": s.first_notch_hz,
            "first_notch_depth_db": s.notches.iter().map(|(k, v)| (k.clone(), v.first().map(|n| n.depth_db))).collect::<BTreeMap<_, _>>(),
            "notches_hz": s.notches.iter().map(|(k, v)| (k.clone(), v.iter().map(|n| n.frequency_hz).collect::<Vec<_>>())).collect::<BTreeMap<_, _>>(),
            "peak": s.peak,
            "drive_demand_peak": s.drive_demand_peak,
            "modes_hz": s.modes.iter().map(|m| m.0).collect::<Vec<_>>(),
            "unexcited_modes_hz": s.unexcited_hz,
            "mass": s.mass.as_ref().map(|m| json!({
                "name": m.name, "first_notch_hz": m.first_notch_hz, "peak": m.peak
            })),
            "limits": s.spec.limits,
            "amplifier": s.spec.amplifier.map(|p| p.name),
            "run": run_json(&s.run, with_wall_times),
            "runs": s.runs.iter().map(|r| run_json(r, with_wall_times)).collect::<Vec<_>>(),
        });
        if let Some(t) = &s.thesis_run {
            v["run_thesis_protocol"] = run_json(t, with_wall_times);
            v["runs_thesis_protocol"] = s
                .thesis_runs
                .iter()
                .map(|r| run_json(r, with_wall_times))
                .collect::<Vec<_>>()
                .into();
        }
        sc.insert(s.scenario.name.clone(), v);
    }
    let tr_json = |t: &TimeResponses| {
        let st =
            |x: &TimeTrace| json!({"rms_g": x.rms_g, "peak_g": x.peak_g, "kurtosis": x.kurtosis});
        json!({
            "channel": t.channel, "fs_hz": t.fs_hz, "gap_m": t.gap_m, "drive": t.drive,
            "linear": st(&t.linear), "slide_bang": st(&t.slide_bang),
        })
    };
    let tr = study.time_response.as_ref().map(tr_json);
    let trs: Vec<Option<serde_json::Value>> = study
        .time_responses
        .iter()
        .map(|t| t.as_ref().map(tr_json))
        .collect();
    let mut v = json!({
        "model": study.model_title,
        "hybrid": study.hybrid,
        "omitted": study.omitted,
        "seed": study.seed,
        "seeds": study.seeds,
        "duration_s": study.duration_s,
        "thesis_protocol_s": study.thesis_protocol_s,
        "amplifiers": { "without_mass": study.amplifiers.0, "with_mass": study.amplifiers.1 },
        "scenarios": sc,
        "time_response": tr,
        "time_responses": trs,
        "findings": study.findings,
        "experiment": study.experiment,
        "notch_cause": study.notch_cause,
    });
    if with_wall_times {
        v["wall_s"] = json!(study.wall_s);
    }
    v
}
