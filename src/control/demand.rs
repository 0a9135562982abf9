//! The equalized drive in closed form: the drive the controller settles on when the control
//! follows the reference on the linear model, line by line, and the drive and shaker figures
//! it gives at full level. The placement advisor ranks its candidates with it
//! ([`crate::study::advise`]); `slipsim spec` checks it against the rig's ratings before a run
//! ([`feasibility`]).
//!
//! # Conventions
//!
//! - **Control transfer** G_k on control line k ([`TestSpec::line_freqs`]): the control
//!   channels' |Ẍ_c/a|², each the channel's base-driven response per unit armature acceleration
//!   a ([`Responder`]), combined as the analyzer combines their PSDs ([`control_transfer`]:
//!   single and average the mean, maximum the largest).
//! - **Equalized drive**: D_k = R_k / G_k, (m/s²)²/Hz of armature acceleration, so the control
//!   PSD equals the reference R on every line (what Eqs 4.1–4.3 converge to on a linear plant,
//!   [`super::equalize`]). Its largest D/R = 1/G over the lines is the **peak-line ratio**: the
//!   drive lift the worst line needs.
//! - **Ideal shaker** (prescribed armature acceleration): the drive is D itself; force² =
//!   Σ |F/a|² D Δf with F = Σ m ẍ (the structure's net x force); the armature's velocity and
//!   displacement σ² = Σ D Δf / ω² and Σ D Δf / ω⁴ (the analyzer's formulas on the drive's
//!   spectrum, [`super::analyzer`]). No controller volts and no amplifier are in the loop.
//! - **Physical drive path**: per drive volt the plant gives the armature's acceleration a/V,
//!   the coil current, the armature's velocity and displacement relative to the shaker body and
//!   the amplifier's output voltage ([`electrical_lines`]); the drive in volts is
//!   D_V = D / |a/V|² per line, every figure's variance Σ |q/V|² D_V Δf, and the force the coil's
//!   Bl · i_rms ([`crate::model::Shaker::coil_force`]).
//! - Sums run over the control lines in line order; figures are SI in [`LoopFigures`], whose
//!   sample-peak fields stay 0 (a closed form has no sample peaks: peak ratings are compared
//!   with k·σ, as the supervisor does every loop).

use std::f64::consts::PI;

use serde::Serialize;

use super::analyzer::LoopFigures;
use super::spec::{Strategy, TestSpec};
use super::supervisor::{LimitReading, Supervisor};
use crate::frf::responder::{Responder, ResponderError};
use crate::frf::{FrfError, SystemFrf, c64};
use crate::math;
use crate::model::system::{LinearSystem, OBS_DISPLACEMENT, OBS_VELOCITY};
use crate::model::{Assembly, DriveKind, ProbeError, Shaker};

/// The responses the closed form needs on the control lines (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct LineResponses {
    /// Control lines, Hz.
    pub freqs_hz: Vec<f64>,
    /// The reference on them at full level, (m/s²)²/Hz.
    pub reference: Vec<f64>,
    /// Per line, every signal of the [`Responder`] per unit armature acceleration.
    pub signals: Vec<Vec<c64>>,
    /// Per line, the net force Σ m ẍ per unit armature acceleration, kg.
    pub force: Vec<c64>,
    /// Physical drive path only: per line, per drive volt, [armature acceleration, coil
    /// current, armature velocity and displacement relative to the body, amplifier output
    /// voltage] ([`electrical_lines`]).
    pub electrical: Option<Vec<[c64; 5]>>,
}

impl LineResponses {
    /// The responses of `asm` (with the test's amplifier applied, [`TestSpec::rig`]) through
    /// `resp` (planned on `asm`) on the control lines of `spec`, for the drive `kind`.
    ///
    /// # Errors
    /// A singular line; on the physical drive path the table's reduction.
    pub fn of(
        asm: &Assembly,
        resp: &Responder,
        spec: &TestSpec,
        kind: DriveKind,
    ) -> Result<LineResponses, ResponderError> {
        let freqs_hz = spec.line_freqs();
        let (signals, force) = responses(resp, &freqs_hz)?;
        let electrical = match kind {
            DriveKind::Acceleration => None,
            DriveKind::Voltage => Some(electrical_lines_of(asm, &freqs_hz)?),
        };
        Ok(LineResponses {
            reference: spec.reference_lines(),
            freqs_hz,
            signals,
            force,
            electrical,
        })
    }
}

/// Every signal of `resp` and the net force, per unit armature acceleration, at each of
/// `freqs` Hz.
///
/// # Errors
/// A singular line.
pub fn responses(resp: &Responder, freqs: &[f64]) -> Result<(Vec<Vec<c64>>, Vec<c64>), FrfError> {
    let n = resp.len();
    let mut xs = Vec::with_capacity(freqs.len());
    let mut fs = Vec::with_capacity(freqs.len());
    for &f in freqs {
        let mut x = vec![c64::new(0.0, 0.0); n];
        fs.push(resp.response_into(f, &mut x)?);
        xs.push(x);
    }
    Ok((xs, fs))
}

/// Per line of `freqs`, per drive volt: [armature acceleration, coil current, relative
/// velocity, relative displacement, amplifier voltage] of the system `sys` on its physical
/// drive path (`sys` for [`DriveKind::Voltage`], with the shaker `sh` whose armature nodes are
/// `armature`).
///
/// # Errors
/// A singular line.
pub fn electrical_lines(
    sys: LinearSystem,
    sh: &Shaker,
    armature: &[usize],
    freqs: &[f64],
) -> Result<Vec<[c64; 5]>, FrfError> {
    let frf = SystemFrf::new(sys);
    let nd = armature.len() as f64;
    freqs
        .iter()
        .map(|&f| {
            let x = frf.response(f)?;
            let arm = armature
                .iter()
                .fold(c64::new(0.0, 0.0), |a, &d| a + frf.accel(&x, d, f))
                * (1.0 / nd);
            let i = sh.coil_current(frf.force(&x, f));
            let v = frf.observable(&frf.sys.observables[OBS_VELOCITY], &x, f);
            let xr = frf.observable(&frf.sys.observables[OBS_DISPLACEMENT], &x, f);
            let u = sh.amplifier_voltage(i, v, f);
            Ok([arm, i, v, xr, u])
        })
        .collect()
}

/// [`electrical_lines`] of the assembly `asm` (its system on the physical drive path, its
/// shaker and armature nodes).
///
/// # Errors
/// The table's reduction, a singular line.
pub fn electrical_lines_of(asm: &Assembly, freqs: &[f64]) -> Result<Vec<[c64; 5]>, ResponderError> {
    let (sys, _) = asm
        .channel_system(DriveKind::Voltage)
        .map_err(ProbeError::from)?;
    Ok(electrical_lines(
        sys,
        asm.shaker(),
        &asm.lumped().driven,
        freqs,
    )?)
}

/// The control transfer G of one line: the signals `x` at `control` combined under
/// `strategy` (module doc).
pub fn control_transfer(x: &[c64], control: &[usize], strategy: Strategy) -> f64 {
    match strategy {
        Strategy::Maximum => control.iter().map(|&i| x[i].norm_sqr()).fold(0.0, f64::max),
        Strategy::Single | Strategy::Average => {
            control.iter().map(|&i| x[i].norm_sqr()).sum::<f64>() / control.len() as f64
        }
    }
}

/// The equalized drive's figures at full level ([`equalized`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Demand {
    /// The figures as the analyzer would measure them (SI; k·σ from the limits' crest factor).
    pub figures: LoopFigures,
    /// Largest D/R = 1/G over the lines (a power ratio).
    pub peak_line: f64,
    /// Its line, Hz.
    pub peak_line_hz: f64,
}

/// The equalized drive on `lines` with control on the signals `control` combined under
/// `strategy`, its figures with crest factor `k` on lines `df` Hz apart, the coil of `shaker`
/// (module doc).
pub fn equalized(
    lines: &LineResponses,
    control: &[usize],
    strategy: Strategy,
    k: f64,
    df: f64,
    shaker: &Shaker,
) -> Demand {
    let (mut dvar, mut fvar, mut xvar, mut vvar) = (0.0, 0.0, 0.0, 0.0);
    let mut sums = [0.0f64; 6];
    let (mut peak, mut peak_hz) = (f64::NEG_INFINITY, f64::NAN);
    for (j, &f) in lines.freqs_hz.iter().enumerate() {
        let g = control_transfer(&lines.signals[j], control, strategy);
        let d = lines.reference[j] / g;
        let w = 2.0 * PI * f;
        dvar += d * df;
        fvar += lines.force[j].norm_sqr() * d * df;
        xvar += d * df / w.powi(4);
        vvar += d * df / w.powi(2);
        if 1.0 / g > peak {
            peak = 1.0 / g;
            peak_hz = f;
        }
        if let Some(elec) = &lines.electrical {
            let e = &elec[j];
            let dv = d / e[0].norm_sqr();
            sums[0] += dv * df;
            for q in 1..5 {
                sums[q] += e[q].norm_sqr() * dv * df;
            }
            sums[5] += d * df;
        }
    }
    let figures = match lines.electrical {
        None => LoopFigures {
            drive_rms: dvar.sqrt(),
            armature_rms: dvar.sqrt(),
            force_rms: fvar.sqrt(),
            stroke_pp: 2.0 * k * xvar.sqrt(),
            velocity_rms: vvar.sqrt(),
            ..LoopFigures::default()
        },
        Some(_) => LoopFigures {
            drive_rms: sums[0].sqrt(),
            armature_rms: sums[5].sqrt(),
            force_rms: shaker.coil_force(sums[1].sqrt()),
            current_rms: sums[1].sqrt(),
            velocity_rms: sums[2].sqrt(),
            stroke_pp: 2.0 * k * sums[3].sqrt(),
            amp_voltage_rms: sums[4].sqrt(),
            ..LoopFigures::default()
        },
    };
    Demand {
        figures,
        peak_line: peak,
        peak_line_hz: peak_hz,
    }
}

/// One rating checked before the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// Key, as the run's limits name it (`stroke_pp`, `amplifier_current_rms`, …).
    pub name: &'static str,
    /// What it is, in words.
    pub what: String,
    /// What the test requires at full level (k·σ for a peak rating), in `unit`.
    pub required: f64,
    /// The rating, in `unit`.
    pub rating: f64,
    /// Unit of both (the run's display units: lbf, in, in/s, V, A, VA, g).
    pub unit: &'static str,
    /// (rating − required)/rating, %; negative when exceeded.
    pub margin_pct: f64,
    /// Whether the requirement exceeds the rating.
    pub exceeded: bool,
}

impl Check {
    fn of(r: &LimitReading) -> Check {
        Check {
            name: r.name,
            what: r.what.clone(),
            required: r.value,
            rating: r.rating,
            unit: r.unit,
            margin_pct: r.margin_pct(),
            exceeded: r.value > r.rating,
        }
    }

    /// By how much the requirement exceeds the rating, % of the rating (negative: within).
    pub fn excess_pct(&self) -> f64 {
        -self.margin_pct
    }
}

/// The demand of a test on its rig at full level, against every rating ([`feasibility`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Feasibility {
    /// The drive path checked.
    pub drive: DriveKind,
    /// The equalized drive's figures.
    pub demand: Demand,
    /// Every rating the supervisor checks on this drive path, in its check order, except the
    /// sample-peak ones (`unchecked`).
    pub checks: Vec<Check>,
    /// Ratings a closed form cannot check (a sample-peak limit), by key.
    pub unchecked: Vec<&'static str>,
    /// Total moving mass in x, kg ([`Assembly::total_mass`]).
    pub moving_mass_kg: f64,
    /// The reference's rms over the control lines, m/s².
    pub reference_rms: f64,
    /// The rigid-body force M · a_rms, N rms: what the shaker would push if the assembly moved
    /// as one body with the control.
    pub rigid_force_rms: f64,
    /// The same demand and checks with the reference zero outside its breakpoints (what the
    /// slopes add is the difference); `None` when no slope puts a level on a line outside them.
    pub within_breakpoints: Option<(Demand, Vec<Check>)>,
}

impl Feasibility {
    /// The checks whose requirement exceeds the rating, in check order.
    pub fn exceeded(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| c.exceeded)
    }

    /// Whether every rating holds.
    pub fn feasible(&self) -> bool {
        self.exceeded().next().is_none()
    }

    /// The check with the smallest margin.
    pub fn closest(&self) -> Option<&Check> {
        self.checks
            .iter()
            .min_by(|a, b| a.margin_pct.total_cmp(&b.margin_pct))
    }
}

/// The demand of `spec` on `asm` driven by `kind` at full level: the equalized drive of the
/// module doc on the rig (the test's amplifier applied), every rating the supervisor checks
/// compared with it ([`Supervisor::readings`]: k·σ against peak ratings, 2k·σ against the
/// stroke), beside the rigid-body force M·a.
///
/// # Errors
/// A control channel `asm` lacks; the frequency response's and the table reduction's errors.
pub fn feasibility(
    asm: &Assembly,
    spec: &TestSpec,
    kind: DriveKind,
) -> Result<Feasibility, ResponderError> {
    let mut rigged = asm.clone();
    *rigged.lumped_mut() = spec.rig(asm.lumped());
    let control: Vec<usize> = spec
        .control
        .iter()
        .map(|c| {
            rigged
                .channel_index(c)
                .ok_or_else(|| FrfError::UnknownChannel {
                    name: c.clone(),
                    known: rigged.channel_names().join(", "),
                })
        })
        .collect::<Result<_, _>>()?;
    let resp = Responder::new(&rigged, &[])?;
    let lines = LineResponses::of(&rigged, &resp, spec, kind)?;
    let (k, df) = (spec.limits.crest_factor, spec.df());
    let shaker = rigged.shaker();
    let demand = equalized(&lines, &control, spec.strategy, k, df, shaker);
    let sup = Supervisor::new(spec, kind, false, 0.0, 1);
    // A sample-peak limit has no closed form: left out of the checks, and said so.
    let is_sample_peak = |r: &LimitReading| r.name == "armature_acceleration_peak";
    let checks_of = |d: &Demand| -> Vec<Check> {
        sup.readings(&d.figures)
            .iter()
            .filter(|r| !is_sample_peak(r))
            .map(Check::of)
            .collect()
    };
    let within = spec.reference_lines_within();
    let within_breakpoints = (within != lines.reference).then(|| {
        let masked = LineResponses {
            reference: within,
            ..lines.clone()
        };
        let d = equalized(&masked, &control, spec.strategy, k, df, shaker);
        (d, checks_of(&d))
    });
    let unchecked = sup
        .readings(&demand.figures)
        .iter()
        .filter(|r| is_sample_peak(r))
        .map(|r| r.name)
        .collect();
    let reference_rms = spec.reference_grms();
    let moving_mass_kg = rigged.total_mass();
    Ok(Feasibility {
        drive: kind,
        demand,
        checks: checks_of(&demand),
        unchecked,
        moving_mass_kg,
        reference_rms,
        rigid_force_rms: moving_mass_kg * reference_rms,
        within_breakpoints,
    })
}

/// The peak-line ratio in dB (10·log10 of the power ratio).
pub fn peak_line_db(d: &Demand) -> f64 {
    10.0 * math::log10(d.peak_line)
}
