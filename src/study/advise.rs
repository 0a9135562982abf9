//! The placement advisor (issue 8; thesis §6.5, §7.1–7.2): for a specimen of given mass, every
//! candidate specimen location and control set is evaluated in closed form from the base-driven
//! frequency response ([`crate::frf`]) as the equalized controller would run it, checked against
//! the rig's limits and ranked.
//!
//! # Objective
//!
//! What a test engineer wants from a placement, in this order (issue 24):
//!
//! 1. **The specimen's input fidelity.** The specimen's *input* is the x-acceleration at its
//!    attachment, the mean of its two attachment nodes' responses (where an accelerometer at the
//!    interface measures it). Its PSD is |Ẍ_in/a|² D on the fine grid of the band (default
//!    10–2000 Hz at 1 Hz), D the equalized drive, so its per-line deviation from the reference
//!    is dev = 10·log10(|Ẍ_in/a|² / G) dB (G the control transfer below). The **primary
//!    measure** is the rms over the band's lines of dev ([`Fidelity::rms_db`]); beside it the
//!    percentage of lines outside ±3 dB, the worst line with its frequency, and the largest
//!    over-test (dev > 0, a positive number) and under-test (dev < 0, a negative number),
//!    separately.
//! 2. **The control–specimen separation**, in steps of the table grid ([`TABLE_GRID`]): the
//!    largest, over the control channels, of the Manhattan distance to the nearer attachment node
//!    (0 on the specimen, 1 next to it). Candidates whose primary measure is within
//!    [`NEAR_TIE_DB`] of the best feasible candidate's are a **near tie**; within it, control on
//!    or next to the specimen (separation ≤ 1) ranks first (§7.1: "as close as possible"), each
//!    group by its primary measure.
//! 3. **The rig's limits are constraints**, not a score term: a candidate that exceeds one at
//!    full level is infeasible; for the feasible ones every limit is reported as a margin to its
//!    rating ([`Candidate::limits`], [`Candidate::closest_limit`]).
//!
//! Beside the input, the **mass's own response** (its node's PSD re the reference, the same
//! measures) and the **mount resonance** of the specimen on its two springs with the table held,
//! f = √(2k/m)/2π ([`Advice::mount_resonance_hz`]; 1.8 kHz for 56 lb on 2 × k_85) are reported:
//! that resonance lies in the band and notches the input at every placement, so a worst-line
//! measure alone cannot tell placements apart, and the rms over the band can.
//!
//! The ranking: feasible candidates first — the near tie (control next to the specimen first),
//! then the rest by the primary measure; then the infeasible ones by the primary measure. Ties
//! keep the enumeration order (locations, then control sets), so the result is deterministic.
//!
//! # Definitions
//!
//! * **Specimen**: a rigid mass on a new node joined to two table nodes by the file's default
//!   test-mass springs (k_85, c_85; Fig. 5-8), exactly as `--mass` attaches it.
//! * **Control transfer** G(f): the control signal's PSD per unit drive PSD, where the drive is
//!   the armature acceleration a. With Ẍ_i/a the base-driven response of channel i:
//!   `single` G = |Ẍ_c/a|²; `average` G = mean_i |Ẍ_i/a|²; `maximum` G = max_i |Ẍ_i/a|² — the
//!   same combination the controller applies to the measured PSDs ([`crate::control`]).
//! * **Equalized drive**: the controller drives D = R / G per line (R the reference PSD), so
//!   the control signal equals R. Drive figures are sums over the test's control lines
//!   ([`TestSpec::line_freqs`], 5 Hz for Table 4.4), the grid on which the controller shapes its
//!   drive: drive rms² = Σ D Δf; shaker force rms² = Σ |F/a|² D Δf with F = Σ m_i Ẍ_i
//!   ([`crate::frf`]); stroke = 6σ of the armature displacement, σ² = Σ D Δf / ω⁴ (as
//!   [`crate::control::run_test`] measures it); the sums are [`crate::control::demand`]'s,
//!   which `slipsim spec` checks a test with too. The **peak-line ratio** is max over the lines
//!   of D/R = 1/G, in dB (10·log10): how far the controller must lift its drive above the
//!   reference at the worst line.
//! * **First notch of the control signal**: the lowest-frequency local minimum of √G (the
//!   control acceleration per unit drive) inside the band whose depth is at least
//!   [`AdviseParams::min_notch_depth_db`]. It is where the controller must boost the drive. The
//!   depth is the prominence in dB (20·log10 of the smaller neighbouring maximum over the
//!   minimum), as in [`crate::frf::notch`]; the frequency is refined by golden-section search on
//!   the exact response. For a single channel this is an anti-resonance of Ẍ_c/a itself, not a
//!   notch of a transfer function relative to another control point as in the thesis's plots.
//!
//! # Feasibility
//!
//! A candidate is infeasible when the equalized drive at full level exceeds a limit of the test
//! ([`crate::control::spec::Limits`], for the model with the specimen, as `run --mass` derives
//! them; the supervisor's checks), or when the first notch of the control signal inside the band
//! is deeper than [`AdviseParams::max_notch_depth_db`].

use std::cmp::Ordering;

use rayon::prelude::*;
use serde::Serialize;

use crate::control::demand::{self, LineResponses, control_transfer};
use crate::control::supervisor::{LimitReading, Supervisor};
use crate::control::{Strategy, TestSpec};
use crate::frf::responder::{Responder, ResponderError};
use crate::frf::{Band, FrfError, c64};
use crate::math;
use crate::model::build::ModelError;
use crate::model::file::TestDoc;
use crate::model::{Assembly, DriveKind, Model, Probe, ProbeError};
use crate::units::{G, INCH, LB, LBF};

/// Candidates within this of the best feasible candidate's rms input deviation are a near tie,
/// dB.
pub const NEAR_TIE_DB: f64 = 0.5;

/// Lines outside this deviation from the reference count as out, dB (the alarm band of Table
/// 4.4).
pub const OUT_DB: f64 = 3.0;

/// The slip table's accelerometer grid as labels, inboard row first (1–3 next to the driver
/// bar, 7–9 outboard; 2, 5, 8 on the centre line). Default candidates come from it.
pub const TABLE_GRID: [[&str; 3]; 3] = [["1", "2", "3"], ["4", "5", "6"], ["7", "8", "9"]];

/// A set of control channels and how they combine.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ControlSet {
    /// Channel labels.
    pub channels: Vec<String>,
    /// Combination ([`Strategy::Single`] for one channel).
    pub strategy: Strategy,
}

impl ControlSet {
    /// One channel.
    pub fn single(ch: &str) -> ControlSet {
        ControlSet {
            channels: vec![ch.to_string()],
            strategy: Strategy::Single,
        }
    }
}

/// Options of the advisor.
#[derive(Debug, Clone, PartialEq)]
pub struct AdviseParams {
    /// Specimen mass, kg. Default 56 lb (one octagon plate, §4.5).
    pub specimen_mass: f64,
    /// Candidate specimen locations (pairs of node labels). Empty: [`default_locations`].
    pub locations: Vec<[String; 2]>,
    /// Candidate control sets. Empty: [`default_controls`].
    pub controls: Vec<ControlSet>,
    /// Band of the notch search and the over-test, with its line spacing. Default 10–2000 Hz at
    /// 1 Hz.
    pub band: Band,
    /// Shallowest dip counted as a notch, dB. Default 3 dB (as [`crate::frf::NotchParams`]).
    pub min_notch_depth_db: f64,
    /// Deepest first notch of the control signal inside the band that is still feasible, dB.
    /// Default 40 dB: a notch that deep asks the controller for a 100× drive amplitude in a few
    /// lines, which a drive synthesized on 5 Hz lines cannot place accurately.
    pub max_notch_depth_db: f64,
    /// What the controller drives: volts into the amplifier (the physical drive path, whose
    /// limits are the rig's: controller output, amplifier, force, stroke, velocity) or the
    /// thesis's prescribed armature acceleration. Default voltage.
    pub drive: DriveKind,
    /// Also apply the armature-acceleration limit of the versions before the physical drive path
    /// (rated random force / total moving mass with the specimen;
    /// [`crate::control::spec::Limits::with_acceleration_proxy`]). Default false.
    pub acceleration_limit: bool,
}

impl Default for AdviseParams {
    fn default() -> Self {
        AdviseParams {
            specimen_mass: 56.0 * LB,
            locations: vec![],
            controls: vec![],
            band: Band::default(),
            min_notch_depth_db: 3.0,
            max_notch_depth_db: 40.0,
            drive: DriveKind::Voltage,
            acceleration_limit: false,
        }
    }
}

/// What the advisor can refuse.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AdviseError {
    /// The specimen mass is zero, negative or not a number.
    #[error("the specimen mass must be positive, found {mass} kg")]
    BadMass {
        /// The mass, kg.
        mass: f64,
    },
    /// A location names a node the model does not have.
    #[error("specimen location {location}: unknown node `{name}` (known: {known})")]
    UnknownNode {
        /// The location as written, e.g. `5-10`.
        location: String,
        /// The unknown node.
        name: String,
        /// The model's nodes.
        known: String,
    },
    /// A location joins a node to itself.
    #[error("specimen location {location}: the two nodes must differ")]
    SameNode {
        /// The location.
        location: String,
    },
    /// A control set names a channel the model does not have, or is empty.
    #[error("control set `{set}`: {reason}")]
    BadControl {
        /// The set, comma separated.
        set: String,
        /// What is wrong.
        reason: String,
    },
    /// Nothing to evaluate (no table grid in the model and no candidates given).
    #[error("no candidates: {0}")]
    NoCandidates(String),
    /// The test part does not validate for the model with the specimen.
    #[error("test specification: {0}")]
    Spec(#[from] ModelError),
    /// The frequency response failed (bad band, singular model).
    #[error(transparent)]
    Frf(#[from] FrfError),
    /// A closed-loop verification candidate is malformed.
    #[error("closed-loop verification: {0}")]
    Verify(String),
    /// A closed-loop verification run failed (not an abort, which is a result).
    #[error("closed-loop verification of {specimen}: {source}")]
    VerifyRun {
        /// The candidate's specimen location.
        specimen: String,
        /// Cause.
        source: crate::control::RunError,
    },
    /// The file gives no default test-mass spring.
    #[error("the file gives no default test-mass spring (defaults.test_mass_k)")]
    NoTestMassSpring,
    /// A probe of the structure (the specimen's node or site) or its table's reduction.
    #[error(transparent)]
    Probe(#[from] ProbeError),
}

impl From<ResponderError> for AdviseError {
    fn from(e: ResponderError) -> AdviseError {
        match e {
            ResponderError::Probe(p) => AdviseError::Probe(p),
            ResponderError::Frf(f) => AdviseError::Frf(f),
        }
    }
}

/// How closely a PSD follows the reference over the band, from its per-line deviation in dB.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fidelity {
    /// rms over the band's lines of the deviation, dB (the primary measure for the input).
    pub rms_db: f64,
    /// Lines outside ±[`OUT_DB`], % of the band's lines.
    pub outside_pct: f64,
    /// The worst line's deviation (signed), dB.
    pub worst_db: f64,
    /// Its frequency, Hz.
    pub worst_hz: f64,
    /// Largest over-test, dB (≥ 0; 0 when no line is above the reference).
    pub over_db: f64,
    /// Where, Hz (`None` when 0).
    pub over_hz: Option<f64>,
    /// Largest under-test, dB (≤ 0; 0 when no line is below the reference).
    pub under_db: f64,
    /// Where, Hz (`None` when 0).
    pub under_hz: Option<f64>,
}

impl Fidelity {
    /// The measures of the deviations `dev_db` on the lines `f`.
    pub fn of(f: &[f64], dev_db: &[f64]) -> Fidelity {
        let n = dev_db.len().max(1) as f64;
        let mut out = Fidelity {
            rms_db: (dev_db.iter().map(|d| d * d).sum::<f64>() / n).sqrt(),
            outside_pct: 100.0 * dev_db.iter().filter(|d| d.abs() > OUT_DB).count() as f64 / n,
            worst_db: dev_db.first().copied().unwrap_or(0.0),
            worst_hz: f.first().copied().unwrap_or(0.0),
            over_db: 0.0,
            over_hz: None,
            under_db: 0.0,
            under_hz: None,
        };
        for (&fj, &d) in f.iter().zip(dev_db) {
            if d.abs() > out.worst_db.abs() {
                out.worst_db = d;
                out.worst_hz = fj;
            }
            if d > out.over_db {
                out.over_db = d;
                out.over_hz = Some(fj);
            }
            if d < out.under_db {
                out.under_db = d;
                out.under_hz = Some(fj);
            }
        }
        out
    }
}

/// One evaluated combination of specimen location and control set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// Specimen location, e.g. `5-8`.
    pub specimen: String,
    /// Control channels.
    pub control: Vec<String>,
    /// Combination of the channels.
    pub strategy: Strategy,
    /// First notch of the control signal in the band, Hz (`None`: no notch).
    pub first_notch_hz: Option<f64>,
    /// Its depth, dB.
    pub first_notch_depth_db: Option<f64>,
    /// Equalized armature acceleration at full level, g rms (the drive itself on the ideal
    /// shaker).
    pub drive_rms_g: f64,
    /// Armature-acceleration rms limit with the specimen on, g, where the test sets one.
    pub drive_limit_g: Option<f64>,
    /// Equalized drive at full level, V rms (physical drive path).
    pub drive_rms_v: Option<f64>,
    /// Every rig limit at full level (value, rating, unit), in the supervisor's check order.
    pub limits: Vec<LimitReading>,
    /// The limit with the smallest margin, and the margin, %.
    pub closest_limit: Option<(String, f64)>,
    /// Peak-line ratio max D/R, dB.
    pub peak_line_db: f64,
    /// Frequency of the peak line, Hz.
    pub peak_line_hz: f64,
    /// Shaker force at full level, lbf rms.
    pub force_rms_lbf: f64,
    /// Random force rating, lbf rms.
    pub force_limit_lbf: f64,
    /// Stroke, 6σ of the armature displacement, in pk-pk.
    pub stroke_pp_in: f64,
    /// The specimen's input (mean of its attachment nodes) re the reference over the band: the
    /// objective (module doc).
    pub input: Fidelity,
    /// The input's deviation at the band line nearest the mount resonance, dB.
    pub input_at_mount_db: f64,
    /// The mass's own response re the reference over the band.
    pub mass_response: Fidelity,
    /// Control–specimen separation in table-grid steps (`None`: a label off the grid).
    pub separation: Option<u32>,
    /// Control on or next to the specimen (separation ≤ 1).
    pub near_specimen: bool,
    /// Within [`NEAR_TIE_DB`] of the best feasible candidate's input rms (set by [`rank`]).
    pub near_tie: bool,
    /// Feasible at full level.
    pub feasible: bool,
    /// Why not (semicolon separated), or "feasible".
    pub reason: String,
    /// Every failed check.
    pub reasons: Vec<String>,
}

/// The advisor's recommendation: the best feasible candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recommendation {
    /// Specimen location.
    pub specimen: String,
    /// Control channels.
    pub control: Vec<String>,
    /// Strategy.
    pub strategy: Strategy,
}

/// The advisor's answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Advice {
    /// Best feasible candidate, if any.
    pub recommendation: Option<Recommendation>,
    /// Every candidate, ranked (feasible first, then by score).
    pub candidates: Vec<Candidate>,
    /// Reference rms over the control lines, g.
    pub reference_grms: f64,
    /// Specimen mass, kg.
    pub specimen_mass_kg: f64,
    /// The specimen's mount resonance on its two springs with the table held, √(2k/m)/2π, Hz.
    pub mount_resonance_hz: f64,
    /// The band's lines of the fidelity measures.
    pub band_lines: usize,
    /// Best feasible input rms deviation, dB (`None`: nothing feasible).
    pub best_feasible_rms_db: Option<f64>,
}

/// Label of a location, `a-b`.
pub fn location_label(loc: &[String; 2]) -> String {
    format!("{}-{}", loc[0], loc[1])
}

/// The default specimen locations: every pair of adjacent table nodes of [`TABLE_GRID`] that
/// the model has — rows first (1-2, 2-3, 4-5, 5-6, 7-8, 8-9), then columns (1-4, 2-5, 3-6,
/// 4-7, 5-8, 6-9).
pub fn default_locations(model: &Model) -> Vec<[String; 2]> {
    default_locations_on(&Assembly::from_model(model.clone()))
}

/// [`default_locations`] on any structure: the pairs of its sites (lumped nodes, or the hybrid
/// table's named points) on the table grid.
pub fn default_locations_on(asm: &Assembly) -> Vec<[String; 2]> {
    let mut out = vec![];
    let sites = asm.sites();
    let has = |n: &str| sites.iter().any(|s| s == n);
    for r in 0..3 {
        for c in 0..2 {
            let (a, b) = (TABLE_GRID[r][c], TABLE_GRID[r][c + 1]);
            if has(a) && has(b) {
                out.push([a.to_string(), b.to_string()]);
            }
        }
    }
    for r in 0..2 {
        for c in 0..3 {
            let (a, b) = (TABLE_GRID[r][c], TABLE_GRID[r + 1][c]);
            if has(a) && has(b) {
                out.push([a.to_string(), b.to_string()]);
            }
        }
    }
    out
}

/// The default control sets: every table channel alone (1–9), then every pair of table
/// channels averaged, then every pair as an extremal (maximum) set. All 36 pairs are taken, not
/// only those next to the specimen: the evaluation of a set costs array arithmetic on responses
/// computed once per location, and pairs straddling the specimen or symmetric about the centre
/// line (7,9; 4,6) are the ones test engineers use.
pub fn default_controls(model: &Model) -> Vec<ControlSet> {
    default_controls_on(&Assembly::from_model(model.clone()))
}

/// [`default_controls`] on any structure: its channels at the table-grid sites 1–9, whatever the
/// channels are called.
pub fn default_controls_on(asm: &Assembly) -> Vec<ControlSet> {
    // The channels that read a table-grid site, whatever they are called, in grid order (the
    // first channel at a site).
    let names = asm.channel_names();
    let chans: Vec<&str> = TABLE_GRID
        .iter()
        .flatten()
        .filter_map(|site| {
            (0..names.len())
                .find(|&i| asm.channel_site(i) == *site)
                .map(|i| names[i].as_str())
        })
        .collect();
    let mut out: Vec<ControlSet> = chans.iter().map(|c| ControlSet::single(c)).collect();
    for strategy in [Strategy::Average, Strategy::Maximum] {
        for i in 0..chans.len() {
            for j in i + 1..chans.len() {
                out.push(ControlSet {
                    channels: vec![chans[i].to_string(), chans[j].to_string()],
                    strategy,
                });
            }
        }
    }
    out
}

/// Per-location data: the model with the specimen, its test limits, and the responses.
struct Plan {
    label: String,
    /// The responses of the structure with the specimen (its signals: the channels, then the
    /// specimen's node and its two attachments; [`Responder`]).
    resp: Responder,
    mass_node: usize,
    /// The attachment signals and their grid positions.
    attach: [usize; 2],
    attach_pos: [Option<(i32, i32)>; 2],
    spec: TestSpec,
    /// The control lines' reference and responses ([`demand::LineResponses`]: per unit drive,
    /// and per drive volt on the physical drive path).
    lines: LineResponses,
    /// The model with the specimen's shaker (for its constants).
    shaker: crate::model::Shaker,
    /// Fine band grid and responses.
    fine_f: Vec<f64>,
    fine_x: Vec<Vec<c64>>,
}

const INV_PHI: f64 = 0.618_033_988_749_894_9;

/// Golden-section search for the minimum of `g` on [a, b] to `tol`; returns (x, g(x)).
fn golden_min(mut a: f64, mut b: f64, tol: f64, mut g: impl FnMut(f64) -> f64) -> (f64, f64) {
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let (mut g1, mut g2) = (g(x1), g(x2));
    while b - a > tol {
        if g1 <= g2 {
            b = x2;
            x2 = x1;
            g2 = g1;
            x1 = b - INV_PHI * (b - a);
            g1 = g(x1);
        } else {
            a = x1;
            x1 = x2;
            g1 = g2;
            x2 = a + INV_PHI * (b - a);
            g2 = g(x2);
        }
    }
    if g1 <= g2 { (x1, g1) } else { (x2, g2) }
}

/// The first notch (frequency, depth dB) of `m` (a magnitude on grid `f`) with depth at least
/// `min_db`; `exact` evaluates the magnitude anywhere, for refinement.
pub(crate) fn first_notch(
    f: &[f64],
    m: &[f64],
    min_db: f64,
    tol_hz: f64,
    mut exact: impl FnMut(f64) -> f64,
) -> Option<(f64, f64)> {
    let n = m.len();
    let mut k = 1;
    while k + 1 < n {
        if m[k].partial_cmp(&m[k - 1]) != Some(Ordering::Less) {
            k += 1;
            continue;
        }
        let mut j = k;
        while j + 1 < n && m[j + 1] == m[k] {
            j += 1;
        }
        if j + 1 >= n || m[j + 1].partial_cmp(&m[j]) != Some(Ordering::Greater) {
            k = j + 1;
            continue;
        }
        let (fmin, hmin) = golden_min(f[k - 1], f[j + 1], tol_hz, &mut exact);
        let hmin = hmin.min(m[k]);
        let (mut l, mut il) = (k - 1, k - 1);
        while l > 0 && m[l - 1] >= m[k] {
            l -= 1;
            if m[l] > m[il] {
                il = l;
            }
        }
        let (mut r, mut ir) = (j + 1, j + 1);
        while r + 1 < n && m[r + 1] >= m[k] {
            r += 1;
            if m[r] > m[ir] {
                ir = r;
            }
        }
        let mut refine_max = |i: usize| {
            if i == 0 || i + 1 >= n {
                return m[i];
            }
            let (_, neg) = golden_min(f[i - 1], f[i + 1], tol_hz, |x| -exact(x));
            (-neg).max(m[i])
        };
        let base = refine_max(il).min(refine_max(ir));
        let depth = 20.0 * math::log10(base / hmin);
        if depth >= min_db {
            return Some((fmin, depth));
        }
        k = j + 1;
    }
    None
}

fn check_location(asm: &Assembly, loc: &[String; 2]) -> Result<(), AdviseError> {
    let label = location_label(loc);
    let sites = asm.sites();
    for n in loc {
        if !sites.contains(n) {
            return Err(AdviseError::UnknownNode {
                location: label.clone(),
                name: n.to_string(),
                known: sites.join(", "),
            });
        }
    }
    if loc[0] == loc[1] {
        return Err(AdviseError::SameNode { location: label });
    }
    Ok(())
}

/// The control set's signal indices (its channels', [`Responder`]).
fn check_control(asm: &Assembly, set: &ControlSet) -> Result<Vec<usize>, AdviseError> {
    let name = set.channels.join(",");
    if set.channels.is_empty() {
        return Err(AdviseError::BadControl {
            set: name,
            reason: "no channels".into(),
        });
    }
    set.channels
        .iter()
        .map(|c| {
            asm.channel_index(c).ok_or_else(|| AdviseError::BadControl {
                set: name.clone(),
                reason: format!(
                    "unknown channel `{c}` (known: {})",
                    asm.channel_names().join(", ")
                ),
            })
        })
        .collect()
}

impl Plan {
    fn new(
        asm: &Assembly,
        test: &TestDoc,
        loc: &[String; 2],
        params: &AdviseParams,
    ) -> Result<Plan, AdviseError> {
        check_location(asm, loc)?;
        let mut placed = place_specimen(asm, loc, params.specimen_mass)?;
        let mut spec = TestSpec::for_assembly(test, &placed.asm)?;
        if params.acceleration_limit {
            spec.limits = spec
                .limits
                .with_acceleration_proxy_for(placed.asm.total_mass());
        }
        // The test's amplifier, if it names one, on the specimen's model.
        placed.rig(&spec);
        let (solver, mass, attach) = placed.responder()?;
        let lines = LineResponses::of(&placed.asm, &solver, &spec, params.drive)?;
        let fine_f = params.band.lines()?;
        let (fine_x, _) = demand::responses(&solver, &fine_f)?;
        Ok(Plan {
            label: location_label(loc),
            mass_node: mass,
            attach,
            resp: solver,
            attach_pos: [grid_pos(&loc[0]), grid_pos(&loc[1])],
            spec,
            lines,
            shaker: placed.asm.shaker().clone(),
            fine_f,
            fine_x,
        })
    }

    fn evaluate(
        &self,
        set: &ControlSet,
        nodes: &[usize],
        control_pos: &[Option<(i32, i32)>],
        params: &AdviseParams,
        mount_hz: f64,
    ) -> Candidate {
        let st = set.strategy;
        let dem = demand::equalized(
            &self.lines,
            nodes,
            st,
            self.spec.limits.crest_factor,
            self.spec.df(),
            &self.shaker,
        );
        let fig = dem.figures;
        let drive_rms = fig.armature_rms;
        let (peak, peak_hz) = (dem.peak_line, dem.peak_line_hz);
        let force_rms = fig.force_rms;
        let stroke = fig.stroke_pp;
        // Fine grid: control magnitude, the input's and the mass's deviation from the reference.
        let gm: Vec<f64> = self
            .fine_x
            .iter()
            .map(|x| control_transfer(x, nodes, st).sqrt())
            .collect();
        let [a, b] = self.attach;
        let dev = |x: c64, j: usize| 20.0 * math::log10(math::norm(x) / gm[j]);
        let dev_in: Vec<f64> = (0..self.fine_f.len())
            .map(|j| dev((self.fine_x[j][a] + self.fine_x[j][b]) * 0.5, j))
            .collect();
        let dev_mass: Vec<f64> = (0..self.fine_f.len())
            .map(|j| dev(self.fine_x[j][self.mass_node], j))
            .collect();
        let input = Fidelity::of(&self.fine_f, &dev_in);
        let mass_response = Fidelity::of(&self.fine_f, &dev_mass);
        let input_at_mount_db = (0..self.fine_f.len())
            .min_by(|&i, &j| {
                (self.fine_f[i] - mount_hz)
                    .abs()
                    .total_cmp(&(self.fine_f[j] - mount_hz).abs())
            })
            .map_or(f64::NAN, |j| dev_in[j]);
        let separation = control_pos
            .iter()
            .map(|p| {
                let p = (*p)?;
                self.attach_pos
                    .iter()
                    .map(|q| q.map(|q| ((p.0 - q.0).abs() + (p.1 - q.1).abs()) as u32))
                    .min()
                    .flatten()
            })
            .collect::<Option<Vec<u32>>>()
            .and_then(|v| v.into_iter().max());
        let mut buf = vec![c64::new(0.0, 0.0); self.resp.len()];
        let notch = first_notch(
            &self.fine_f,
            &gm,
            params.min_notch_depth_db,
            0.01 * params.band.df_hz,
            |f| match self.resp.response_into(f, &mut buf) {
                Ok(_) => control_transfer(&buf, nodes, st).sqrt(),
                Err(_) => f64::NAN,
            },
        );
        let lim = &self.spec.limits;
        let sup = Supervisor::new(&self.spec, params.drive, false, 0.0, 1);
        let readings = sup.readings(&fig);
        let mut reasons = sup.all_exceeded(&readings, "at full level");
        if let Some((fh, depth)) = notch
            && depth > params.max_notch_depth_db
        {
            reasons.push(format!(
                "first notch of the control signal at {fh:.0} Hz is {depth:.0} dB deep (limit {:.0} dB)",
                params.max_notch_depth_db
            ));
        }
        Candidate {
            specimen: self.label.clone(),
            control: set.channels.clone(),
            strategy: st,
            first_notch_hz: notch.map(|n| n.0),
            first_notch_depth_db: notch.map(|n| n.1),
            drive_rms_g: drive_rms / G,
            drive_limit_g: lim.drive_rms.map(|v| v / G),
            drive_rms_v: (params.drive == DriveKind::Voltage).then_some(fig.drive_rms),
            closest_limit: readings
                .iter()
                .map(|r| (r.what.clone(), r.margin_pct()))
                .min_by(|a, b| a.1.total_cmp(&b.1)),
            limits: readings,
            peak_line_db: 10.0 * math::log10(peak),
            peak_line_hz: peak_hz,
            force_rms_lbf: force_rms / LBF,
            force_limit_lbf: lim.force_rms / LBF,
            stroke_pp_in: stroke / INCH,
            input,
            input_at_mount_db,
            mass_response,
            separation,
            near_specimen: separation.is_some_and(|d| d <= 1),
            near_tie: false,
            feasible: reasons.is_empty(),
            reason: if reasons.is_empty() {
                "feasible".into()
            } else {
                reasons.join("; ")
            },
            reasons,
        }
    }
}

/// Evaluate every candidate and rank them. `test` is the `[test]` part (reference, lines,
/// limits); Table 4.4 is `TestDoc::default()`.
///
/// ```
/// use slipsim::model::Model;
/// use slipsim::study::advise::{advise, AdviseParams, ControlSet};
/// let model = Model::los_alamos();
/// let params = AdviseParams {
///     locations: vec![["5".into(), "8".into()]],
///     controls: vec![ControlSet::single("8")],
///     ..AdviseParams::default()
/// };
/// let advice = advise(&model, &Default::default(), &params).unwrap();
/// assert_eq!(advice.candidates.len(), 1);
/// assert!(advice.candidates[0].feasible);
/// ```
///
/// # Errors
/// Bad mass, unknown nodes or channels, a bad band, a test part that does not validate, a
/// singular model.
pub fn advise(model: &Model, test: &TestDoc, params: &AdviseParams) -> Result<Advice, AdviseError> {
    advise_on(&Assembly::from_model(model.clone()), test, params)
}

/// [`advise`] on any structure: the lumped model, or the hybrid FE model (the specimen hung
/// between two table points, [`crate::model::hybrid::Hybrid::add_test_mass`]; the candidates
/// its points on the table grid and its channels 1–9).
///
/// # Errors
/// As [`advise`].
pub fn advise_on(
    asm: &Assembly,
    test: &TestDoc,
    params: &AdviseParams,
) -> Result<Advice, AdviseError> {
    let model = asm.lumped();
    if !(params.specimen_mass.is_finite() && params.specimen_mass > 0.0) {
        return Err(AdviseError::BadMass {
            mass: params.specimen_mass,
        });
    }
    params.band.validate()?;
    if model.test_mass_default.0 <= 0.0 {
        return Err(AdviseError::NoTestMassSpring);
    }
    let locations = if params.locations.is_empty() {
        default_locations_on(asm)
    } else {
        params.locations.clone()
    };
    let controls = if params.controls.is_empty() {
        default_controls_on(asm)
    } else {
        params.controls.clone()
    };
    if locations.is_empty() || controls.is_empty() {
        return Err(AdviseError::NoCandidates(format!(
            "no {} on the table grid: its sites are the nodes or table points named 1-9 (rows 1-3 inboard to 7-9 outboard); give --at and --control-candidates",
            if locations.is_empty() {
                "site pairs"
            } else {
                "channels"
            }
        )));
    }
    for l in &locations {
        check_location(asm, l)?;
    }
    let control_nodes: Vec<Vec<usize>> = controls
        .iter()
        .map(|s| check_control(asm, s))
        .collect::<Result<_, _>>()?;
    // The reference is the same for every location (it does not depend on the mass).
    let spec0 = TestSpec::for_assembly(test, asm)?;
    let ref_rms = spec0.reference_grms();
    let mount_hz = (2.0 * model.test_mass_default.0 / params.specimen_mass).sqrt()
        / (2.0 * std::f64::consts::PI);
    let control_pos: Vec<Vec<Option<(i32, i32)>>> = controls
        .iter()
        .map(|set| {
            set.channels
                .iter()
                .map(|c| {
                    asm.channel_index(c)
                        .and_then(|i| grid_pos(&asm.channel_site(i)))
                })
                .collect()
        })
        .collect();
    let per_location: Vec<Vec<Candidate>> = locations
        .par_iter()
        .map(|loc| {
            let plan = Plan::new(asm, test, loc, params)?;
            Ok(controls
                .iter()
                .zip(&control_nodes)
                .zip(&control_pos)
                .map(|((set, nodes), pos)| plan.evaluate(set, nodes, pos, params, mount_hz))
                .collect())
        })
        .collect::<Result<_, AdviseError>>()?;
    let mut candidates: Vec<Candidate> = per_location.into_iter().flatten().collect();
    rank(&mut candidates);
    let recommendation = candidates
        .iter()
        .find(|c| c.feasible)
        .map(|c| Recommendation {
            specimen: c.specimen.clone(),
            control: c.control.clone(),
            strategy: c.strategy,
        });
    let best_feasible_rms_db = candidates
        .iter()
        .filter(|c| c.feasible)
        .map(|c| c.input.rms_db)
        .reduce(f64::min);
    Ok(Advice {
        recommendation,
        candidates,
        reference_grms: ref_rms / G,
        specimen_mass_kg: params.specimen_mass,
        mount_resonance_hz: mount_hz,
        band_lines: params.band.lines()?.len(),
        best_feasible_rms_db,
    })
}

/// Row and column of a table-grid label ([`TABLE_GRID`]).
pub fn grid_pos(label: &str) -> Option<(i32, i32)> {
    TABLE_GRID.iter().enumerate().find_map(|(r, row)| {
        row.iter()
            .position(|x| *x == label)
            .map(|c| (r as i32, c as i32))
    })
}

/// Rank (module doc): feasible first; among them the near tie (within [`NEAR_TIE_DB`] of the
/// best feasible input rms), control next to the specimen first, then the rest; the infeasible
/// last; each group by ascending input rms. A stable sort, so ties keep their order. Sets
/// [`Candidate::near_tie`].
pub fn rank(candidates: &mut [Candidate]) {
    let best = candidates
        .iter()
        .filter(|c| c.feasible)
        .map(|c| c.input.rms_db)
        .reduce(f64::min);
    for c in candidates.iter_mut() {
        c.near_tie = c.feasible && best.is_some_and(|b| c.input.rms_db <= b + NEAR_TIE_DB);
    }
    // Group: 0 near tie next to the specimen, 1 near tie farther, 2 other feasible, 3 infeasible.
    let group = |c: &Candidate| match (c.feasible, c.near_tie, c.near_specimen) {
        (true, true, true) => 0,
        (true, true, false) => 1,
        (true, false, _) => 2,
        (false, _, _) => 3,
    };
    candidates.sort_by(|a, b| {
        group(a)
            .cmp(&group(b))
            .then(a.input.rms_db.total_cmp(&b.input.rms_db))
    });
}

fn desc(c: &Candidate) -> String {
    format!(
        "specimen at {} with control {} ({})",
        c.specimen,
        c.control.join(","),
        strategy_word(c.strategy)
    )
}

fn fidelity_words(f: &Fidelity) -> String {
    let side = |d: f64, hz: Option<f64>, what: &str| match hz {
        None => format!("no {what}"),
        Some(hz) => format!("{what} {d:+.1} dB at {hz:.0} Hz"),
    };
    format!(
        "rms deviation {:.2} dB, {:.1} % of lines outside ±{OUT_DB:.0} dB, worst line {:+.1} dB at {:.0} Hz, {}, {}",
        f.rms_db,
        f.outside_pct,
        f.worst_db,
        f.worst_hz,
        side(f.over_db, f.over_hz, "largest over-test"),
        side(f.under_db, f.under_hz, "largest under-test"),
    )
}

fn separation_words(c: &Candidate) -> String {
    match c.separation {
        Some(0) => "Control on the specimen's attachment nodes (separation 0)".into(),
        Some(1) => "Control next to the specimen (separation 1 grid step)".into(),
        Some(d) => format!("Control {d} grid steps from the specimen"),
        None => "Control off the table grid".into(),
    }
}

/// A plain-words explanation of the ranking, every sentence with the numbers it rests on: the
/// objective and the near tie, why the top candidate wins, the runner-up, the mass's own
/// response and the mount resonance, and why the infeasible ones fail (per failed check, with
/// the largest value against its rating).
pub fn explain(advice: &Advice) -> String {
    let mut s = String::new();
    let feas: Vec<&Candidate> = advice.candidates.iter().filter(|c| c.feasible).collect();
    let tie: Vec<&Candidate> = feas.iter().copied().filter(|c| c.near_tie).collect();
    if let Some(best) = advice.best_feasible_rms_db {
        s.push_str(&format!(
            "Ranked by the specimen's input (the mean x-acceleration of its two attachment nodes): the rms over {} lines of its PSD's deviation from the reference. The best feasible is {best:.2} dB; {} feasible candidates are within {NEAR_TIE_DB} dB of it (a near tie), {} of them with control on or next to the specimen, which rank first.\n",
            advice.band_lines,
            tie.len(),
            tie.iter().filter(|c| c.near_specimen).count(),
        ));
    }
    match feas.first() {
        None => s.push_str(&format!(
            "No candidate is feasible ({} evaluated).\n",
            advice.candidates.len()
        )),
        Some(top) => {
            s.push_str(&format!(
                "Recommended: {}. Input: {}. {}. ",
                desc(top),
                fidelity_words(&top.input),
                separation_words(top)
            ));
            match &top.closest_limit {
                Some((what, m)) => s.push_str(&format!(
                    "Closest rig limit: the {what}, at {:.0} % of its rating (margin {m:.0} %); ",
                    100.0 - m
                )),
                None => s.push_str("No rig limit is set; "),
            }
            s.push_str(&format!(
                "armature acceleration {:.2} g rms{}, shaker force {:.0} lbf rms of {:.0}, the worst control line needs {:.1} dB of drive lift at {:.0} Hz.\n",
                top.drive_rms_g,
                top.drive_rms_v
                    .map_or(String::new(), |v| format!(" ({v:.3} V rms drive)")),
                top.force_rms_lbf,
                top.force_limit_lbf,
                top.peak_line_db,
                top.peak_line_hz
            ));
            // The table is symmetric about its centre line: name the mirror image of the top.
            let same = |c: &Candidate| {
                (c.input.rms_db - top.input.rms_db).abs() <= 1e-9 * top.input.rms_db.max(1.0)
            };
            if let Some(m) = feas.iter().skip(1).find(|c| same(c)) {
                s.push_str(&format!(
                    "Equivalent by symmetry: {} (input rms {:.2} dB).\n",
                    desc(m),
                    m.input.rms_db
                ));
            }
            if let Some(second) = feas.iter().skip(1).find(|c| !same(c)) {
                let why = if second.near_tie && top.near_specimen && !second.near_specimen {
                    format!(
                        "it is in the near tie ({:+.2} dB) but its control is {} grid steps from the specimen",
                        second.input.rms_db - top.input.rms_db,
                        second
                            .separation
                            .map_or("off-grid".to_string(), |d| d.to_string())
                    )
                } else {
                    format!(
                        "its input rms is {:.2} dB ({:+.2} dB); {}",
                        second.input.rms_db,
                        second.input.rms_db - top.input.rms_db,
                        separation_words(second).to_lowercase()
                    )
                };
                s.push_str(&format!("Runner-up: {}; {why}.\n", desc(second)));
            }
            if let Some(far) = tie
                .iter()
                .filter(|c| !c.near_specimen)
                .min_by(|a, b| a.input.rms_db.total_cmp(&b.input.rms_db))
                && far.input.rms_db < top.input.rms_db
            {
                s.push_str(&format!(
                    "The lowest input rms of the near tie, {:.2} dB, is {} ({}); it ranks below control next to the specimen, which is {:.2} dB worse, inside the {NEAR_TIE_DB} dB of the near tie.\n",
                    far.input.rms_db,
                    desc(far),
                    separation_words(far).to_lowercase(),
                    top.input.rms_db - far.input.rms_db
                ));
            }
            s.push_str(&format!(
                "The mass's own response (its node re the reference): {}. Its mount resonance on the two test-mass springs with the table held, √(2k/m)/2π, is {:.0} Hz; there the input deviates by {:+.1} dB for the recommendation and by {:+.1} to {:+.1} dB over the {} feasible candidates.\n",
                fidelity_words(&top.mass_response),
                advice.mount_resonance_hz,
                top.input_at_mount_db,
                feas.iter().map(|c| c.input_at_mount_db).fold(f64::INFINITY, f64::min),
                feas.iter().map(|c| c.input_at_mount_db).fold(f64::NEG_INFINITY, f64::max),
                feas.len()
            ));
        }
    }
    let infeasible: Vec<&Candidate> = advice.candidates.iter().filter(|c| !c.feasible).collect();
    if !infeasible.is_empty() {
        let mut parts = vec![];
        let notched: Vec<f64> = infeasible
            .iter()
            .filter(|c| c.reasons.iter().any(|r| r.starts_with("first notch")))
            .filter_map(|c| c.first_notch_depth_db)
            .collect();
        if !notched.is_empty() {
            parts.push(format!(
                "{} on a first notch of the control signal deeper than the notch limit ({:.1} to {:.1} dB deep)",
                notched.len(),
                notched.iter().copied().fold(f64::INFINITY, f64::min),
                notched.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ));
        }
        // Per rig limit: how many candidates exceed it, and the largest value against the rating.
        let mut by_limit: Vec<(String, usize, f64, f64, &str)> = Vec::new();
        for c in &infeasible {
            for l in c.limits.iter().filter(|l| l.value > l.rating) {
                match by_limit.iter_mut().find(|e| e.0 == l.what) {
                    Some(e) => {
                        e.1 += 1;
                        e.2 = e.2.max(l.value);
                    }
                    None => by_limit.push((l.what.clone(), 1, l.value, l.rating, l.unit)),
                }
            }
        }
        for (w, n, v, r, u) in &by_limit {
            parts.push(format!(
                "{n} exceed the {w} rating (largest {} {u} of {} {u})",
                sig4(*v),
                sig4(*r)
            ));
        }
        if by_limit.is_empty() {
            parts.push("none exceeds a rig limit".into());
        }
        let fmax = infeasible
            .iter()
            .map(|c| c.force_rms_lbf)
            .fold(f64::NEG_INFINITY, f64::max);
        s.push_str(&format!(
            "{} of {} candidates are infeasible: {}; their shaker force is at most {:.0} lbf rms of the {:.0} lbf rating.\n",
            infeasible.len(),
            advice.candidates.len(),
            parts.join("; "),
            fmax,
            infeasible[0].force_limit_lbf,
        ));
    }
    s
}

/// Four significant digits.
fn sig4(v: f64) -> String {
    let d = if v == 0.0 || !v.is_finite() {
        0
    } else {
        (3 - math::log10(v.abs()).floor() as i32).max(0) as usize
    };
    format!("{v:.d$}")
}

fn strategy_word(s: Strategy) -> &'static str {
    match s {
        Strategy::Single => "single",
        Strategy::Average => "average",
        Strategy::Maximum => "maximum",
    }
}

/// The model with the specimen attached at `loc` (as the advisor evaluates it). Returns the
/// model and the specimen's node index.
///
/// # Errors
/// [`AdviseError::BadMass`], [`AdviseError::UnknownNode`], [`AdviseError::SameNode`],
/// [`AdviseError::NoTestMassSpring`].
pub fn with_specimen(
    model: &Model,
    loc: &[String; 2],
    mass: f64,
) -> Result<(Model, usize), AdviseError> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(AdviseError::BadMass { mass });
    }
    if model.test_mass_default.0 <= 0.0 {
        return Err(AdviseError::NoTestMassSpring);
    }
    let asm = Assembly::from_model(model.clone());
    check_location(&asm, loc)?;
    let placed = place_specimen(&asm, loc, mass)?;
    let model = placed.asm.lumped().clone();
    Ok((model, placed.mass_node))
}

/// An assembly with the specimen hung at a location ([`place_specimen`]).
struct Placed {
    asm: Assembly,
    /// The specimen's node in [`Assembly::lumped`].
    mass_node: usize,
    /// The two sites it hangs between.
    loc: [String; 2],
}

impl Placed {
    /// Apply the test's amplifier ([`TestSpec::rig`]).
    fn rig(&mut self, spec: &TestSpec) {
        let rigged = spec.rig(self.asm.lumped());
        *self.asm.lumped_mut() = rigged;
    }

    /// The base-driven signals (the channels, the specimen's node, its two attachments) and
    /// the signal indices of the node and the attachments.
    fn responder(&self) -> Result<(Responder, usize, [usize; 2]), AdviseError> {
        let n = self.asm.channel_names().len();
        let probes = [
            Probe::Node(self.mass_node),
            Probe::Site(self.loc[0].clone()),
            Probe::Site(self.loc[1].clone()),
        ];
        Ok((Responder::new(&self.asm, &probes)?, n, [n + 1, n + 2]))
    }
}

/// The structure with the specimen hung at `loc` (its name `m@a-b` as `--mass` names it).
fn place_specimen(asm: &Assembly, loc: &[String; 2], mass: f64) -> Result<Placed, AdviseError> {
    if !(mass.is_finite() && mass > 0.0) {
        return Err(AdviseError::BadMass { mass });
    }
    if asm.lumped().test_mass_default.0 <= 0.0 {
        return Err(AdviseError::NoTestMassSpring);
    }
    check_location(asm, loc)?;
    let name = asm.lumped().test_mass_name(&loc[0], &loc[1]);
    let mut placed = asm.clone();
    let mass_node = placed
        .add_test_mass(&name, mass, [&loc[0], &loc[1]])
        .map_err(AdviseError::NoCandidates)?;
    Ok(Placed {
        asm: placed,
        mass_node,
        loc: loc.clone(),
    })
}

/// Outcome of the closed-loop check of one candidate ([`verify`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Specimen location.
    pub specimen: String,
    /// Control channels.
    pub control: Vec<String>,
    /// Strategy.
    pub strategy: Strategy,
    /// Complete or aborted.
    pub status: crate::control::Status,
    /// Why it stopped.
    pub reason: String,
    /// First full-level loop inside the alarm band.
    pub loops_to_tolerance: Option<usize>,
    /// Drive rms of the last loop, g.
    pub drive_rms_g: f64,
    /// Level of the last loop, dB re full.
    pub final_level_db: f64,
    /// Test time at full level used, s.
    pub duration_s: f64,
}

/// Run the closed-loop test ([`crate::control::run_test`], default options, linear joint) for
/// each candidate with the specimen attached, `duration_s` seconds at full level, in parallel;
/// results in the order of `candidates`.
///
/// # Errors
/// As [`with_specimen`] and [`TestSpec::from_doc`]; a failed run is reported as
/// [`AdviseError::Verify`], [`AdviseError::VerifyRun`].
pub fn verify(
    model: &Model,
    test: &TestDoc,
    mass: f64,
    candidates: &[&Candidate],
    duration_s: f64,
    params: &AdviseParams,
) -> Result<Vec<Verification>, AdviseError> {
    verify_on(
        &Assembly::from_model(model.clone()),
        test,
        mass,
        candidates,
        duration_s,
        params,
    )
}

/// [`verify`] on any assembly ([`crate::control::run_assembly`]).
///
/// # Errors
/// As [`verify`].
pub fn verify_on(
    asm: &Assembly,
    test: &TestDoc,
    mass: f64,
    candidates: &[&Candidate],
    duration_s: f64,
    params: &AdviseParams,
) -> Result<Vec<Verification>, AdviseError> {
    candidates
        .par_iter()
        .map(|c| {
            let (a, b) = c
                .specimen
                .split_once('-')
                .ok_or_else(|| AdviseError::Verify(format!("bad location {}", c.specimen)))?;
            let placed = place_specimen(asm, &[a.to_string(), b.to_string()], mass)?;
            let mut spec = TestSpec::for_assembly(test, &placed.asm)?;
            if params.acceleration_limit {
                spec.limits = spec
                    .limits
                    .with_acceleration_proxy_for(placed.asm.total_mass());
            }
            spec.control = c.control.clone();
            spec.strategy = c.strategy;
            spec.duration_s = duration_s;
            let opts = crate::control::RunOptions {
                drive: Some(params.drive),
                ..crate::control::RunOptions::default()
            };
            let res = crate::control::run_assembly(&placed.asm, &spec, &opts, |_| {}).map_err(
                |source| AdviseError::VerifyRun {
                    specimen: c.specimen.clone(),
                    source,
                },
            )?;
            let last = res.loops.iter().rev().find(|l| !l.pretest);
            Ok(Verification {
                specimen: c.specimen.clone(),
                control: c.control.clone(),
                strategy: c.strategy,
                status: res.status,
                reason: res.reason.clone(),
                loops_to_tolerance: res.loops_to_tolerance,
                drive_rms_g: last.map_or(f64::NAN, |l| l.drive_rms_g),
                final_level_db: last.map_or(f64::NAN, |l| l.level_db),
                duration_s,
            })
        })
        .collect()
}
