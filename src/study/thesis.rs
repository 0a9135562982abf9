//! The thesis study (§6.2–6.6, §7.1): every configuration the thesis ran by hand, in one call.
//!
//! Scenarios ([`thesis_scenarios`]): the baseline (control at 8, which is also the "control at 8"
//! case of §6.5.1); control at 5 and at 2; 56 lb and 112 lb masses between 2–5 and between 5–8
//! (§5.4.6: one node with the mass, joined to each table node by k_85 and c_85; the 112 lb case is
//! the two stacked 56 lb plates as one 112 lb node on the same springs); the pin joint at 80 % and
//! 120 % (§6.6); the slide-and-bang joint (Fig. 5-9, gap by the thesis's rule, DP5(4)).
//!
//! For each scenario: the closed-form transfer functions relative to its control channel on
//! [`StudyParams::band`], every channel's notches (and the test mass node's, if any), and the
//! closed-loop run ([`crate::control::run_test`]) of the given test spec. Each scenario's seed is
//! [`scenario_seed`] of the base seed and its name, so a parallel study (rayon) gives exactly the
//! serial result. [`Study::findings`] then checks each finding of §6 and §7.1 from these numbers;
//! no verdict is written down in advance.
//!
//! Units: frequencies in Hz, |H| plain ratios, spectra in g²/Hz (as [`RunResult`]), time
//! responses in g.

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::control::run::{RunError, RunResult, Status};
use crate::control::{RunOptions, Strategy, TestSpec, run_test};
use crate::dsp::PsdSynth;
use crate::frf::{Band, ChannelFrf, Frf, FrfError, FrfSolver, Notch, NotchParams, channel_notches};
use crate::model::Model;
use crate::sim::{IntegratorKind, JointKind, SimError, SimOptions, simulate};
use crate::units::{G, LB};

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
    /// Factor on the pin-joint springs and dampers (1 = nominal).
    pub pin_scale: f64,
    /// Slide-and-bang pin joint (else linear).
    pub slide_bang: bool,
    /// Also simulate the time response at channel 2 under the run's final drive (Figs 6-29/6-30).
    pub time_response: bool,
}

impl Scenario {
    fn new(name: &str, description: &str, control: &str) -> Scenario {
        Scenario {
            name: name.into(),
            description: description.into(),
            control: control.into(),
            masses: vec![],
            pin_scale: 1.0,
            slide_bang: false,
            time_response: false,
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
        if (self.pin_scale != 1.0 || self.slide_bang) && m.pin_joint.is_empty() {
            return Err(StudyError::NoPinJoint {
                scenario: self.name.clone(),
            });
        }
        if self.pin_scale != 1.0 {
            m.scale_pin_joint(self.pin_scale);
        }
        Ok(m)
    }
}

/// The thesis's scenarios, in report order.
pub fn thesis_scenarios() -> Vec<Scenario> {
    let mut v = vec![
        Scenario {
            time_response: true,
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
    for pct in [80u32, 120] {
        v.push(Scenario {
            pin_scale: pct as f64 / 100.0,
            ..Scenario::new(
                &format!("pin-{pct}"),
                &format!("pin-joint springs and dampers at {pct} %, control at 8"),
                "8",
            )
        });
    }
    v.push(Scenario {
        slide_bang: true,
        time_response: true,
        ..Scenario::new(
            "slide-bang",
            "slide-and-bang pin joint (gap: half the linear peak joint deflection), control at 8",
            "8",
        )
    });
    v
}

/// The seed of a scenario: a fixed mix (FNV-1a, then SplitMix64) of the base seed and the
/// scenario's name, independent of thread order.
pub fn scenario_seed(base: u64, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let mut z = base ^ h;
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Parameters of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyParams {
    /// Base seed; each scenario's is [`scenario_seed`]. Default
    /// [`crate::control::run::DEFAULT_RUN_SEED`].
    pub seed: u64,
    /// Run the scenarios in parallel (rayon). Default true. The result does not depend on it.
    pub parallel: bool,
    /// Band of the closed-form transfer functions. Default 10–2000 Hz at 1 Hz.
    pub band: Band,
    /// Length of the time-response simulations, s. Default 0.3 s.
    pub response_s: f64,
    /// Window of the time response kept for the figure (the last part of the record), s.
    /// Default 0.05 s.
    pub window_s: f64,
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
            response_s: 0.3,
            window_s: 0.05,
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

/// Largest |H| of a transfer function over the band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// max |H|.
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

/// Acceleration history of one channel (Figs 6-29/6-30).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeResponse {
    /// Channel.
    pub channel: String,
    /// Times, s.
    pub time_s: Vec<f64>,
    /// Acceleration, g.
    pub accel_g: Vec<f64>,
}

/// Everything computed for one scenario.
#[derive(Debug, Clone)]
pub struct ScenarioResult {
    /// The scenario.
    pub scenario: Scenario,
    /// Its seed ([`scenario_seed`]).
    pub seed: u64,
    /// Closed-form transfer functions relative to the scenario's control channel.
    pub frf: Frf,
    /// Notches per channel (model channel order), ascending.
    pub notches: BTreeMap<String, Vec<Notch>>,
    /// First notch per channel, Hz (`None`: none in the band, or the control channel).
    pub first_notch_hz: BTreeMap<String, Option<f64>>,
    /// Largest |H| per channel.
    pub peak: BTreeMap<String, Peak>,
    /// The test mass's node, if the scenario has one.
    pub mass: Option<MassResponse>,
    /// The closed-loop run.
    pub run: RunResult,
    /// Channel-2 time response under the run's final drive, if asked for and the model has 2.
    pub response: Option<TimeResponse>,
}

impl ScenarioResult {
    /// Loops at full level (pre-test excluded) whose C^E has a line outside the alarm band, and
    /// how often consecutive full-level loops switch between in and out of tolerance.
    pub fn out_of_tolerance_at_full_level(&self) -> (usize, usize, usize) {
        let full: Vec<bool> = self
            .run
            .loops
            .iter()
            .filter(|l| !l.pretest && l.level_db >= 0.0)
            .map(|l| l.lines_out_alarm > 0)
            .collect();
        let out = full.iter().filter(|b| **b).count();
        let switches = full.windows(2).filter(|w| w[0] != w[1]).count();
        (full.len(), out, switches)
    }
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
    /// The finding, in the thesis's words (shortened).
    pub statement: String,
    /// Verdict.
    pub verdict: Verdict,
    /// The numbers that check it, in words.
    pub evidence: String,
    /// The same numbers, keyed, for scripts.
    pub numbers: BTreeMap<String, f64>,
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

/// The whole study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Model title.
    pub model_title: String,
    /// Base seed.
    pub seed: u64,
    /// Test time at full level of every run, s.
    pub duration_s: f64,
    /// Scenarios, in [`thesis_scenarios`] order.
    pub scenarios: Vec<ScenarioResult>,
    /// Checked findings.
    pub findings: Vec<Finding>,
    /// Experimental comparison.
    pub experiment: Vec<ExperimentRow>,
    /// Wall time of the whole study, s.
    pub wall_s: f64,
}

impl Study {
    /// A scenario's result by name.
    pub fn get(&self, name: &str) -> Option<&ScenarioResult> {
        self.scenarios.iter().find(|s| s.scenario.name == name)
    }
}

/// Compute one scenario.
///
/// # Errors
/// As [`Scenario::model`]; [`StudyError::Frf`], [`StudyError::Run`], [`StudyError::Sim`].
pub fn run_scenario(
    base: &Model,
    spec: &TestSpec,
    sc: &Scenario,
    params: &StudyParams,
) -> Result<ScenarioResult, StudyError> {
    let model = sc.model(base)?;
    let seed = scenario_seed(params.seed, &sc.name);
    let frf_err = |source| StudyError::Frf {
        scenario: sc.name.clone(),
        source,
    };
    // Closed form.
    let solver = FrfSolver::new(&model).map_err(frf_err)?;
    let lines = params.band.lines().map_err(frf_err)?;
    let frf = solver
        .transfer_functions(&sc.control, &lines)
        .map_err(frf_err)?;
    let np = NotchParams::default();
    let mut notches = BTreeMap::new();
    let mut first = BTreeMap::new();
    let mut peak = BTreeMap::new();
    for (name, ch) in frf.channels() {
        let n = channel_notches(&solver, &frf, ch, &np).map_err(frf_err)?;
        first.insert(name.to_string(), n.first().map(|x| x.frequency_hz));
        notches.insert(name.to_string(), n);
        peak.insert(name.to_string(), Peak::of(&lines, &ch.magnitude()));
    }
    let mass = match model.test_masses.first() {
        None => None,
        Some(tm) => {
            let node: &ChannelFrf = &frf.nodes[tm.node];
            let n = channel_notches(&solver, &frf, node, &np).map_err(frf_err)?;
            let mag = node.magnitude();
            Some(MassResponse {
                name: model.nodes[tm.node].name.clone(),
                first_notch_hz: n.first().map(|x| x.frequency_hz),
                peak: Peak::of(&lines, &mag),
                magnitude: mag,
            })
        }
    };
    // Closed loop.
    let mut s = spec.clone();
    s.control = vec![sc.control.clone()];
    s.strategy = Strategy::Single;
    let opts = RunOptions {
        seed,
        integrator: if sc.slide_bang {
            IntegratorKind::Dp54
        } else {
            IntegratorKind::Exact
        },
        joint: if sc.slide_bang {
            JointKind::SlideBang { gap_m: None }
        } else {
            JointKind::Linear
        },
        ..RunOptions::default()
    };
    let run = run_test(&model, &s, &opts, |_| {}).map_err(|source| StudyError::Run {
        scenario: sc.name.clone(),
        source,
    })?;
    let response = match (sc.time_response, model.channel_index("2")) {
        (true, Some(ci)) => Some(time_response(
            &model, &s, &run, &opts, ci, seed, params, &sc.name,
        )?),
        _ => None,
    };
    Ok(ScenarioResult {
        scenario: sc.clone(),
        seed,
        frf,
        notches,
        first_notch_hz: first,
        peak,
        mass,
        run,
        response,
    })
}

/// Simulate `params.response_s` of a drive with the run's final drive spectrum (random phases
/// from `seed`) through the run's plant; keep the last `params.window_s` at channel `ci`.
#[allow(clippy::too_many_arguments)] // one private helper; the arguments are the scenario's parts
fn time_response(
    model: &Model,
    spec: &TestSpec,
    run: &RunResult,
    opts: &RunOptions,
    ci: usize,
    seed: u64,
    params: &StudyParams,
    name: &str,
) -> Result<TimeResponse, StudyError> {
    let fs = spec.fs();
    let n = spec.frame_len();
    let mut grid = vec![0.0; n / 2 + 1];
    for (k, d) in run.drive_g2hz.iter().enumerate().take(spec.lines) {
        grid[k + 1] = d * G * G;
    }
    let samples = (params.response_s * fs).round().max(2.0) as usize;
    let drive = PsdSynth::new(fs, &grid, seed ^ 0x7)
        .map(|mut s| s.next_samples(samples))
        .map_err(|e| StudyError::Run {
            scenario: name.into(),
            source: RunError::Dsp(e),
        })?;
    let sim = SimOptions {
        fs,
        integrator: opts.integrator,
        joint: match run.joint_gap_m {
            None => JointKind::Linear,
            Some(g) => JointKind::SlideBang { gap_m: Some(g) },
        },
        outputs: vec![model.channels[ci].node],
        ..SimOptions::default()
    };
    let out = simulate(model, &sim, &drive).map_err(|source| StudyError::Sim {
        scenario: name.into(),
        source,
    })?;
    let keep = ((params.window_s * fs).round() as usize).min(samples);
    let start = samples - keep;
    Ok(TimeResponse {
        channel: model.channels[ci].name.clone(),
        time_s: (start..samples).map(|k| k as f64 / fs).collect(),
        accel_g: out.accel[0][start..].iter().map(|a| a / G).collect(),
    })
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
    let t0 = Instant::now();
    let list = thesis_scenarios();
    // Validate every scenario's model before computing anything.
    for sc in &list {
        sc.model(base)?;
    }
    let one = |sc: &Scenario| {
        let r = run_scenario(base, spec, sc, params);
        progress(&sc.name);
        r
    };
    let results: Vec<Result<ScenarioResult, StudyError>> = if params.parallel {
        list.par_iter().map(one).collect()
    } else {
        list.iter().map(one).collect()
    };
    let scenarios = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let mut study = Study {
        model_title: base.title.clone(),
        seed: params.seed,
        duration_s: spec.duration_s,
        scenarios,
        findings: vec![],
        experiment: vec![],
        wall_s: 0.0,
    };
    study.experiment = experiment(&study);
    study.findings = findings(&study);
    study.wall_s = t0.elapsed().as_secs_f64();
    Ok(study)
}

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
fn inboard_of(pair: &[String; 2]) -> Vec<&'static str> {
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

/// Check every finding of §6 and §7.1 against the study's numbers.
pub fn findings(study: &Study) -> Vec<Finding> {
    let mut out = Vec::new();
    let mk = |id: &str,
              section: &str,
              statement: &str,
              verdict: Verdict,
              evidence: String,
              numbers: BTreeMap<String, f64>| Finding {
        id: id.into(),
        section: section.into(),
        statement: statement.into(),
        verdict,
        evidence,
        numbers,
    };
    let get = |n: &str| study.get(n);
    let fnotch = |s: &ScenarioResult, ch: &str| s.first_notch_hz.get(ch).copied().flatten();

    // 1. First notch rises outboard.
    if let Some(b) = get("baseline") {
        let order = ["A", "G", "C", "E", "2", "5"];
        let vals: Vec<Option<f64>> = order.iter().map(|c| fnotch(b, c)).collect();
        let ok = vals.iter().all(Option::is_some)
            && vals.windows(2).all(|w| w[0].unwrap() < w[1].unwrap());
        let mut ev = String::from("first notch re control 8: ");
        let mut nums = BTreeMap::new();
        for (i, (c, v)) in order.iter().zip(&vals).enumerate() {
            if i > 0 {
                let rel = match (vals[i - 1], *v) {
                    (Some(a), Some(b)) if a < b => " < ",
                    _ => " ≥ ",
                };
                ev.push_str(rel);
            }
            ev.push_str(&format!("{c} {} Hz", hz(*v)));
            if let Some(v) = v {
                nums.insert(format!("first_notch_hz.{c}"), *v);
            }
        }
        out.push(mk(
            "first-notch-rises-outboard",
            "§6.3, §7.1",
            "The first notch (anti-resonance) frequency rises along the load path, A < G < C < E < 2 < 5: the point farthest from the shaker has the highest first notch.",
            Verdict::of(ok),
            ev,
            nums,
        ));
    }

    // 2. Control at 2 aborts; 3. control at 5 equalizes more slowly.
    if let (Some(b), Some(c2), Some(c5)) = (get("baseline"), get("control-2"), get("control-5")) {
        let r = &c2.run;
        let aborted = r.status == Status::Aborted;
        let mut nums = BTreeMap::new();
        nums.insert("control-2.aborted".into(), aborted as u8 as f64);
        nums.insert(
            "control-2.full_level_reached".into(),
            r.full_level_reached as u8 as f64,
        );
        nums.insert(
            "control-2.loops".into(),
            r.loops.iter().filter(|l| !l.pretest).count() as f64,
        );
        out.push(mk(
            "control-at-2-aborts",
            "§6.5.1, §7.1",
            "With control at 2 the alarm limits are exceeded and the test shuts down before full level.",
            Verdict::of(aborted && !r.full_level_reached),
            format!(
                "control at 2: {} after {} loops, full level {}; reason: {}",
                if aborted { "aborted" } else { "completed" },
                r.loops.iter().filter(|l| !l.pretest).count(),
                if r.full_level_reached {
                    "reached"
                } else {
                    "not reached"
                },
                r.reason
            ),
            nums,
        ));
        let drms = |s: &ScenarioResult| {
            s.run
                .loops
                .iter()
                .rev()
                .find(|l| !l.pretest)
                .map_or(f64::NAN, |l| l.drive_rms_g)
        };
        let lt = |s: &ScenarioResult| s.run.loops_to_tolerance;
        let show = |v: Option<usize>| v.map_or("never".to_string(), |v| v.to_string());
        let slower = match (lt(c5), lt(b)) {
            (Some(a), Some(b)) => a > b,
            (None, Some(_)) => true,
            _ => false,
        };
        let mut nums = BTreeMap::new();
        if let Some(v) = lt(b) {
            nums.insert("baseline.loops_to_tolerance".into(), v as f64);
        }
        if let Some(v) = lt(c5) {
            nums.insert("control-5.loops_to_tolerance".into(), v as f64);
        }
        nums.insert("baseline.drive_rms_g".into(), drms(b));
        nums.insert("control-5.drive_rms_g".into(), drms(c5));
        out.push(mk(
            "control-at-5-slower",
            "§6.5.1",
            "With control at 5 the controller equalizes more slowly than with control at 8.",
            Verdict::of(slower),
            format!(
                "loops to tolerance: control 8 {}, control 5 {} ({}); final drive rms: control 8 {:.3} g, control 5 {:.3} g; control 5 {}",
                show(lt(b)),
                show(lt(c5)),
                if slower {
                    "5 is slower"
                } else {
                    "5 is not slower"
                },
                drms(b),
                drms(c5),
                c5.run.reason
            ),
            nums,
        ));
    }

    // 4–6. Masses.
    let masses = [
        ("mass-56lb-2-5", "mass-112lb-2-5"),
        ("mass-56lb-5-8", "mass-112lb-5-8"),
    ];
    if let Some(b) = get("baseline") {
        let mut lower_ok = true;
        let mut heavier_ok = true;
        let mut ev_lower = vec![];
        let mut ev_heavier = vec![];
        let mut n_lower = BTreeMap::new();
        let mut n_heavier = BTreeMap::new();
        let mut any = false;
        for (light, heavy) in masses {
            let (Some(l), Some(h)) = (get(light), get(heavy)) else {
                continue;
            };
            any = true;
            let inboard = inboard_of(&l.scenario.masses[0].between);
            let mut worst = (f64::NEG_INFINITY, String::new()); // largest shift (least lowering)
            let mut worst_h = (f64::NEG_INFINITY, String::new());
            let mut count = 0;
            let (mut sum_l, mut sum_h) = (0.0, 0.0);
            for &ch in &inboard {
                if ch == b.scenario.control {
                    continue;
                }
                let (Some(f0), Some(f1), Some(f2)) = (fnotch(b, ch), fnotch(l, ch), fnotch(h, ch))
                else {
                    continue;
                };
                count += 1;
                let (d1, d2) = (f1 - f0, f2 - f0);
                sum_l += d1;
                sum_h += d2;
                if d1.max(d2) > worst.0 {
                    worst = (d1.max(d2), ch.to_string());
                }
                if f2 - f1 > worst_h.0 {
                    worst_h = (f2 - f1, ch.to_string());
                }
            }
            if count == 0 {
                lower_ok = false;
                heavier_ok = false;
                continue;
            }
            let pair = l.scenario.masses[0].between.join("–");
            lower_ok &= worst.0 < 0.0;
            heavier_ok &= worst_h.0 < 0.0;
            let (ml, mh) = (sum_l / count as f64, sum_h / count as f64);
            ev_lower.push(format!(
                "mass between {pair}: over the {count} inboard channels the first notch moves by {ml:+.1} Hz on average with 56 lb and {mh:+.1} Hz with 112 lb; the smallest lowering is {:+.1} Hz (channel {})",
                worst.0, worst.1
            ));
            ev_heavier.push(format!(
                "mass between {pair}: 112 lb minus 56 lb first notch is at most {:+.1} Hz (channel {}); mean shift 56 lb {ml:+.1} Hz, 112 lb {mh:+.1} Hz",
                worst_h.0, worst_h.1
            ));
            n_lower.insert(format!("{light}.mean_shift_hz"), ml);
            n_lower.insert(format!("{heavy}.mean_shift_hz"), mh);
            n_lower.insert(format!("{pair}.smallest_lowering_hz"), worst.0);
            n_heavier.insert(format!("{pair}.max_heavy_minus_light_hz"), worst_h.0);
        }
        if any {
            out.push(mk(
                "masses-lower-inboard-notches",
                "§6.5.2, §7.1",
                "Attaching a mass lowers the first notch of every channel inboard of it.",
                Verdict::of(lower_ok),
                ev_lower.join("; "),
                n_lower,
            ));
            out.push(mk(
                "heavier-mass-lowers-more",
                "§6.5.2, §7.1",
                "A heavier mass changes the notches more than a lighter one.",
                Verdict::of(heavier_ok),
                ev_heavier.join("; "),
                n_heavier,
            ));
        }

        // Driven peak on the table channels.
        let table = ["1", "2", "3", "4", "5", "6", "7", "8", "9"];
        let table_peak = |s: &ScenarioResult| {
            let mut best = (
                Peak {
                    magnitude: f64::NAN,
                    frequency_hz: f64::NAN,
                },
                String::new(),
            );
            for ch in table {
                if ch == s.scenario.control {
                    continue;
                }
                if let Some(p) = s.peak.get(ch)
                    && (best.0.magnitude.is_nan() || p.magnitude > best.0.magnitude)
                {
                    best = (*p, ch.to_string());
                }
            }
            best
        };
        let (bp, bch) = table_peak(b);
        let mut ok = true;
        let mut ev = vec![format!(
            "baseline: largest table |H| {:.3} at {:.0} Hz (channel {bch})",
            bp.magnitude, bp.frequency_hz
        )];
        let mut nums = BTreeMap::new();
        nums.insert("baseline.table_peak".into(), bp.magnitude);
        for name in [
            "mass-56lb-2-5",
            "mass-112lb-2-5",
            "mass-56lb-5-8",
            "mass-112lb-5-8",
        ] {
            let Some(s) = get(name) else { continue };
            let (p, ch) = table_peak(s);
            ok &= p.magnitude > 1.0 && p.magnitude > bp.magnitude;
            ev.push(format!(
                "{name}: {:.3} at {:.0} Hz (channel {ch})",
                p.magnitude, p.frequency_hz
            ));
            nums.insert(format!("{name}.table_peak"), p.magnitude);
        }
        out.push(mk(
            "mass-driven-peak",
            "§6.5.2, §7.1",
            "A mass induces an anti-resonance at the control point, which control compensates, overdriving the table: a driven peak (|H| > 1) on table channels.",
            Verdict::of(ok),
            ev.join("; ") + " (holds if every mass scenario has a table |H| > 1 above the baseline's)",
            nums,
        ));

        // Outboard placement.
        let mut hi_ok = true;
        let mut small_ok = true;
        let mut ev_hi = vec![];
        let mut ev_small = vec![];
        let mut n_hi = BTreeMap::new();
        let mut n_small = BTreeMap::new();
        let mut any = false;
        for lb in ["56lb", "112lb"] {
            let (Some(i), Some(o)) = (
                get(&format!("mass-{lb}-2-5")),
                get(&format!("mass-{lb}-5-8")),
            ) else {
                continue;
            };
            let (Some(mi), Some(mo)) = (&i.mass, &o.mass) else {
                continue;
            };
            any = true;
            let ok = matches!((mi.first_notch_hz, mo.first_notch_hz), (Some(a), Some(b)) if b > a);
            hi_ok &= ok;
            small_ok &= mo.peak.magnitude < mi.peak.magnitude;
            ev_hi.push(format!(
                "{lb}: mass node {} first notch {} Hz, {} {} Hz",
                mi.name,
                hz(mi.first_notch_hz),
                mo.name,
                hz(mo.first_notch_hz)
            ));
            ev_small.push(format!(
                "{lb}: mass node peak |H| {:.3} at {:.0} Hz ({}), {:.3} at {:.0} Hz ({})",
                mi.peak.magnitude,
                mi.peak.frequency_hz,
                mi.name,
                mo.peak.magnitude,
                mo.peak.frequency_hz,
                mo.name
            ));
            if let Some(v) = mi.first_notch_hz {
                n_hi.insert(format!("mass-{lb}-2-5.mass_first_notch_hz"), v);
            }
            if let Some(v) = mo.first_notch_hz {
                n_hi.insert(format!("mass-{lb}-5-8.mass_first_notch_hz"), v);
            }
            n_small.insert(format!("mass-{lb}-2-5.mass_peak"), mi.peak.magnitude);
            n_small.insert(format!("mass-{lb}-5-8.mass_peak"), mo.peak.magnitude);
        }
        if any {
            out.push(mk(
                "outboard-mass-higher-notch",
                "§6.5.2, §7.1",
                "Outboard attachment (between 5 and 8) gives the mass a higher first notch than inboard attachment (between 2 and 5).",
                Verdict::of(hi_ok),
                ev_hi.join("; "),
                n_hi,
            ));
            out.push(mk(
                "outboard-mass-smaller-resonance",
                "§7.1",
                "Outboard attachment gives a smaller resonance in the mass's transfer function than inboard attachment.",
                Verdict::of(small_ok),
                ev_small.join("; "),
                n_small,
            ));
        }

        // Pin joint ±20 %.
        if let (Some(p8), Some(p12)) = (get("pin-80"), get("pin-120")) {
            let rel = |s: &ScenarioResult, ch: &str| match (fnotch(b, ch), fnotch(s, ch)) {
                (Some(f0), Some(f1)) => Some(100.0 * (f1 - f0) / f0),
                _ => None,
            };
            let max_rel = |chs: &[&str]| {
                let mut m = (0.0f64, String::new());
                for &ch in chs {
                    for s in [p8, p12] {
                        if let Some(r) = rel(s, ch)
                            && r.abs() >= m.0.abs()
                        {
                            m = (r, format!("{ch} at {:.0} %", s.scenario.pin_scale * 100.0));
                        }
                    }
                }
                m
            };
            let tchs: Vec<&str> = table
                .iter()
                .copied()
                .filter(|c| *c != b.scenario.control)
                .collect();
            let (tmax, twhere) = max_rel(&tchs);
            let shaker = ["A", "B", "G", "H", "C", "D"];
            let moved: Vec<(String, f64, f64)> = shaker
                .iter()
                .filter_map(|&c| Some((c.to_string(), rel(p8, c)?, rel(p12, c)?)))
                .collect();
            let ev_moves = moved
                .iter()
                .map(|(c, a, b)| format!("{c} {a:+.2} % / {b:+.2} %"))
                .collect::<Vec<_>>()
                .join(", ");
            let e_moves = match (rel(p8, "E"), rel(p12, "E")) {
                (Some(a), Some(b)) => format!("; E {a:+.2} % / {b:+.2} %"),
                _ => String::new(),
            };
            let mut nums = BTreeMap::new();
            nums.insert("table.max_abs_shift_pct".into(), tmax.abs());
            out.push(mk(
                "pin-joint-table-unchanged",
                "§6.6, §7.1",
                "Changing the pin-joint stiffness by ±20 % has little effect on the table: the first notches of channels 1–9 stay within 0.5 %.",
                Verdict::of(tmax.abs() <= 0.5 && !tchs.is_empty()),
                format!(
                    "largest first-notch shift over the table channels at 80 % and 120 %: {:+.3} % ({twhere})",
                    tmax
                ),
                nums,
            ));
            let min_moved = moved
                .iter()
                .map(|(_, a, b)| a.abs().max(b.abs()))
                .fold(f64::INFINITY, f64::min);
            let mut nums = BTreeMap::new();
            for (c, a, b) in &moved {
                nums.insert(format!("{c}.shift_pct_80"), *a);
                nums.insert(format!("{c}.shift_pct_120"), *b);
            }
            out.push(mk(
                "pin-joint-moves-shaker-fixture",
                "§6.6",
                "The ±20 % pin joint does move the notches of the shaker and fixture channels (A, B, G, H, C, D).",
                Verdict::of(!moved.is_empty() && min_moved > 0.5),
                format!(
                    "first-notch shift at 80 % / 120 %: {ev_moves}{e_moves} (holds if every one moves more than 0.5 %)"
                ),
                nums,
            ));
        }

        // Slide-and-bang.
        if let Some(sb) = get("slide-bang") {
            let (nl, ol, sl) = b.out_of_tolerance_at_full_level();
            let (ns, os, ss) = sb.out_of_tolerance_at_full_level();
            let mut nums = BTreeMap::new();
            nums.insert("linear.full_level_loops".into(), nl as f64);
            nums.insert("linear.loops_out_of_tolerance".into(), ol as f64);
            nums.insert("linear.switches".into(), sl as f64);
            nums.insert("slide-bang.full_level_loops".into(), ns as f64);
            nums.insert("slide-bang.loops_out_of_tolerance".into(), os as f64);
            nums.insert("slide-bang.switches".into(), ss as f64);
            let verdict = if ns == 0 {
                Verdict::DoesNotHold
            } else {
                Verdict::of(os > ol && ss >= 2)
            };
            out.push(mk(
                "nonlinear-joint-tolerance-jumps",
                "§6.6, §7.1",
                "The slide-and-bang joint makes the control jump in and out of tolerance (erratic behaviour).",
                verdict,
                format!(
                    "loops at full level with lines outside the alarm band: slide-and-bang {os} of {ns} ({ss} switches in/out), linear {ol} of {nl} ({sl} switches); slide-and-bang run {}, gap {}",
                    sb.run.reason,
                    sb.run
                        .joint_gap_m
                        .map_or("-".into(), |g| format!("{g:.3e} m"))
                ),
                nums,
            ));
            out.push(frf_change(b, sb));
        }
    }

    // Side channels.
    if let Some(b) = get("baseline") {
        let mut ok = true;
        let mut ev = vec![];
        let mut nums = BTreeMap::new();
        for (centre, sides) in [("2", ["1", "3"]), ("5", ["4", "6"])] {
            let Some(fc) = fnotch(b, centre) else {
                ok = false;
                continue;
            };
            for s in sides {
                let Some(list) = b.notches.get(s) else {
                    continue;
                };
                let near = list
                    .iter()
                    .map(|n| n.frequency_hz)
                    .min_by(|a, b| (a - fc).abs().total_cmp(&(b - fc).abs()));
                let far = near.is_none_or(|f| (f - fc).abs() > 0.05 * fc);
                ok &= far;
                ev.push(format!(
                    "{s}: nearest notch to {centre}'s first ({fc:.1} Hz) {}",
                    near.map_or("none".into(), |f| format!("{f:.1} Hz"))
                ));
                if let Some(f) = near {
                    nums.insert(format!("{s}.nearest_notch_hz"), f);
                }
            }
        }
        out.push(mk(
            "side-channels-lack-first-notch",
            "§6.3",
            "The side channels 1, 3, 4 and 6 lack the first notch of 2 and 5.",
            Verdict::of(ok),
            ev.join("; ") + " (holds if none lies within 5 %)",
            nums,
        ));
    }

    out.push(mk(
        "rocking-modes",
        "§6.3, §7.1",
        "Rocking modes near 140 and 275 Hz (y/z coupling, pitch and yaw) show in the x response; out-of-axis responses approach the x response above 80 Hz.",
        Verdict::NotCheckable,
        "the model has one (x) degree of freedom per node, so it has no rocking, pitch or yaw modes".into(),
        BTreeMap::new(),
    ));
    out
}

/// Measured H1 of the slide-and-bang run against the linear (baseline) run, away from notches.
fn frf_change(lin: &ScenarioResult, nl: &ScenarioResult) -> Finding {
    let statement = "The nonlinear joint hardly changes the transfer functions.";
    let mut nums = BTreeMap::new();
    if lin.run.frf.is_empty() || nl.run.frf.is_empty() {
        return Finding {
            id: "nonlinear-joint-frf-unchanged".into(),
            section: "§6.6".into(),
            statement: statement.into(),
            verdict: Verdict::Inconclusive,
            evidence: "a run did not hold full level long enough to measure H1".into(),
            numbers: nums,
        };
    }
    let f = &lin.run.frf_frequency_hz;
    let mut diffs = vec![];
    let mut worst = (0.0f64, String::new(), 0.0);
    for ((ch, a), (_, b)) in lin.run.frf.iter().zip(&nl.run.frf) {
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
            let d = 20.0 * (b.magnitude[k] / a.magnitude[k]).log10();
            if d.is_finite() {
                if d.abs() > worst.0.abs() {
                    worst = (d, ch.clone(), f[k]);
                }
                diffs.push(d);
            }
        }
    }
    let n = diffs.len();
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / n.max(1) as f64).sqrt();
    let mut abs: Vec<f64> = diffs.iter().map(|d| d.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let p95 = if n == 0 {
        f64::NAN
    } else {
        abs[((0.95 * n as f64) as usize).min(n - 1)]
    };
    nums.insert("lines_compared".into(), n as f64);
    nums.insert("rms_db".into(), rms);
    nums.insert("p95_abs_db".into(), p95);
    nums.insert("max_abs_db".into(), worst.0.abs());
    Finding {
        id: "nonlinear-joint-frf-unchanged".into(),
        section: "§6.6".into(),
        statement: statement.into(),
        verdict: if n == 0 {
            Verdict::Inconclusive
        } else {
            Verdict::of(rms <= 1.0)
        },
        evidence: format!(
            "measured H1 (re 8) slide-and-bang vs linear over {n} channel-lines more than 25 Hz from a notch with coherence ≥ 0.9 in both: rms difference {rms:.2} dB, 95th percentile {p95:.2} dB, largest {:+.2} dB (channel {} at {:.0} Hz) (holds if rms ≤ 1 dB)",
            worst.0, worst.1, worst.2
        ),
        numbers: nums,
    }
}

/// The numbers of a study as JSON (`study.json`): per scenario the first notches, peaks, the
/// mass node's response and the run's figures; the findings; the experimental comparison.
/// With `with_wall_times` false the wall times are left out, so two runs compare equal.
pub fn to_json(study: &Study, with_wall_times: bool) -> serde_json::Value {
    use serde_json::json;
    let mut sc = serde_json::Map::new();
    for s in &study.scenarios {
        let r = &s.run;
        let last = r.loops.iter().rev().find(|l| !l.pretest);
        let (nf, no, ns) = s.out_of_tolerance_at_full_level();
        let mut run = json!({
            "status": r.status,
            "reason": r.reason,
            "loops": r.loops.iter().filter(|l| !l.pretest).count(),
            "full_level_reached": r.full_level_reached,
            "loops_to_tolerance": r.loops_to_tolerance,
            "final_drive_rms_g": last.map(|l| l.drive_rms_g),
            "final_error_rms_db": last.map(|l| l.error_rms_db),
            "final_error_max_db": last.map(|l| l.error_max_db),
            "full_level_loops": nf,
            "full_level_loops_out_of_tolerance": no,
            "tolerance_switches": ns,
            "joint_gap_m": r.joint_gap_m,
            "simulated_s": r.simulated_s,
        });
        if with_wall_times {
            run["wall_s"] = json!(r.wall_s);
        }
        sc.insert(
            s.scenario.name.clone(),
            json!({
                "description": s.scenario.description,
                "control": s.scenario.control,
                "seed": s.seed,
                "first_notch_hz": s.first_notch_hz,
                "peak": s.peak,
                "mass": s.mass.as_ref().map(|m| json!({
                    "name": m.name, "first_notch_hz": m.first_notch_hz, "peak": m.peak
                })),
                "run": run,
            }),
        );
    }
    let mut v = json!({
        "model": study.model_title,
        "seed": study.seed,
        "duration_s": study.duration_s,
        "scenarios": sc,
        "findings": study.findings,
        "experiment": study.experiment,
    });
    if with_wall_times {
        v["wall_s"] = json!(study.wall_s);
    }
    v
}
