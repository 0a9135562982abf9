//! Why a first notch of the model sits where it does (issue 24, item 6): the thesis sized the pin
//! joint from the measured C/D notch re 8 (≈ 380 Hz, §5.2.2) with a single-degree-of-freedom
//! estimate, k = ω²m (Eq. 5.9), m the table and the driver bar. This module puts numbers on that
//! estimate for a model, on the springs that set the notch in the full model, and on the
//! pin-joint scale that would put the notch at a target, found by [`calibrate`]'s Eq. 5.12
//! iteration ([`joint_scale_for_notch`]).
//!
//! # Conventions
//!
//! * Notches are first notches of |H| re the control channel ([`crate::frf::channel_notches`],
//!   [`NotchParams::default`]) on 1 Hz lines.
//! * The **log-sensitivity** of a notch to a connection's spring is ∂ln f/∂ln k, by central
//!   differences at k·(1 ± 1 %). A single-degree-of-freedom joint has 0.5 (Eq. 5.12's exponent).
//! * The **SDOF estimate** is √(Σk_pj / m_out)/2π with Σk_pj the pin-joint springs' sum and m_out
//!   the mass outboard of the joint: the driver bar (E, F) and the table (1–9), as §5.2.2 takes
//!   it. The **effective mass** is the mass that resonates on Σk_pj at the model's notch,
//!   Σk_pj/(2πf)².

use serde::Serialize;

use super::calibrate::{CalibrateError, JointParams, joint_scale_for_notch};
use crate::frf::{FrfSolver, NotchParams, channel_notches};
use crate::math;
use crate::model::Model;

/// The thesis's single-degree-of-freedom pin joint, Σ of its four springs, N/m (§5.2.2: k = ω²m
/// = 1.0541e9 N/m for 2405 rad/s on 182.24 kg), before its Eq. 5.12 refinement to Table 5.10.
pub const THESIS_SDOF_PIN_K: f64 = 1.0541e9;

/// The mass §5.2.2 puts on that joint: the table (177 kg) and the driver bar (5.24 kg), kg.
pub const THESIS_SDOF_MASS_KG: f64 = 182.24;

/// Nodes outboard of the pin joint (driver bar and table), as §5.2.2 sums their mass.
pub const OUTBOARD: [&str; 11] = ["E", "F", "1", "2", "3", "4", "5", "6", "7", "8", "9"];

/// One connection's share in setting the notch.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The connection, `a–b` by node labels (`pin joint` for the whole group).
    pub connection: String,
    /// ∂ln f/∂ln k.
    pub dlnf_dlnk: f64,
}

/// The numbers behind a model's first notch of one channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NotchCause {
    /// Channel and control channel.
    pub channel: String,
    /// Control channel.
    pub control: String,
    /// The model's first notch, Hz.
    pub model_hz: f64,
    /// The target (the measured notch the thesis tuned the joint to), Hz.
    pub target_hz: f64,
    /// Σ of the pin-joint springs, N/m.
    pub pin_joint_k_n_per_m: f64,
    /// Mass outboard of the joint ([`OUTBOARD`]), kg.
    pub outboard_mass_kg: f64,
    /// √(Σk_pj / m_out)/2π, Hz.
    pub sdof_hz: f64,
    /// Σk_pj/(2π f_model)², kg.
    pub effective_mass_kg: f64,
    /// The model's first notch with the pin-joint springs scaled to sum to
    /// [`THESIS_SDOF_PIN_K`], Hz.
    pub sdof_springs_hz: Option<f64>,
    /// That scale (Σk of the SDOF estimate over the model's Σk).
    pub sdof_scale: f64,
    /// The pin-joint group's log-sensitivity.
    pub pin_joint: Sensitivity,
    /// The largest single-connection log-sensitivities, largest first (at most 4).
    pub top: Vec<Sensitivity>,
    /// The springs-only pin-joint scale that puts the notch at the target (Eq. 5.12 iterated).
    pub scale_for_target: f64,
    /// Iterations it took.
    pub iterations: usize,
    /// At that scale, the first notch of each listed channel, Hz (channel, Hz).
    pub notches_at_scale: Vec<(String, Option<f64>)>,
}

fn first_notch(
    m: &Model,
    control: &str,
    ch: &str,
    lines: &[f64],
) -> Result<Option<f64>, CalibrateError> {
    let solver = FrfSolver::new(m)?;
    let frf = solver.transfer_functions(control, lines)?;
    let Some(c) = frf.channel(ch) else {
        return Ok(None);
    };
    Ok(channel_notches(&solver, &frf, c, &NotchParams::default())?
        .first()
        .map(|n| n.frequency_hz))
}

/// The numbers behind `channel`'s first notch re `control` in `model`, against `target_hz`;
/// `others` are the channels whose first notches are reported at the scale for the target.
///
/// # Errors
/// The frequency response's; [`CalibrateError::NoNotch`] when the channel has no notch in
/// 10–2000 Hz; the calibration's.
pub fn notch_cause(
    model: &Model,
    control: &str,
    channel: &str,
    target_hz: f64,
    others: &[&str],
) -> Result<NotchCause, CalibrateError> {
    let band: Vec<f64> = (10..=2000).map(f64::from).collect();
    let no_notch = || CalibrateError::NoNotch {
        channel: channel.to_string(),
        which: "model",
        start_hz: 10.0,
        stop_hz: 2000.0,
    };
    let f0 = first_notch(model, control, channel, &band)?.ok_or_else(no_notch)?;
    // A window around the notch for the sensitivities (the first notch there is the same one).
    let lo = (0.6 * f0).floor().max(10.0) as u32;
    let hi = (1.4 * f0).ceil() as u32;
    let window: Vec<f64> = (lo..=hi).map(f64::from).collect();
    let h = 0.01;
    let dlnf = |idx: &[usize]| -> Result<f64, CalibrateError> {
        let at = |s: f64| -> Result<f64, CalibrateError> {
            let mut m = model.clone();
            for &i in idx {
                m.connections[i].k *= s;
            }
            first_notch(&m, control, channel, &window)?.ok_or_else(no_notch)
        };
        Ok((math::ln(at(1.0 + h)?) - math::ln(at(1.0 - h)?))
            / (math::ln(1.0 + h) - math::ln(1.0 - h)))
    };
    let label = |i: usize| {
        let c = &model.connections[i];
        format!("{}–{}", model.nodes[c.a].name, model.nodes[c.b].name)
    };
    let mut top = vec![];
    for i in 0..model.connections.len() {
        if model.connections[i].k != 0.0 {
            top.push(Sensitivity {
                connection: label(i),
                dlnf_dlnk: dlnf(&[i])?,
            });
        }
    }
    top.sort_by(|a, b| b.dlnf_dlnk.abs().total_cmp(&a.dlnf_dlnk.abs()));
    top.truncate(4);
    let pin_joint = Sensitivity {
        connection: "pin joint".into(),
        dlnf_dlnk: dlnf(&model.pin_joint)?,
    };
    let k_pj: f64 = model
        .pin_joint
        .iter()
        .map(|&i| model.connections[i].k)
        .sum();
    let m_out: f64 = OUTBOARD
        .iter()
        .filter_map(|n| model.node_index(n))
        .map(|i| model.nodes[i].mass)
        .sum();
    let w = |f: f64| 2.0 * std::f64::consts::PI * f;
    let sdof_scale = THESIS_SDOF_PIN_K / k_pj;
    let mut sdof = model.clone();
    sdof.scale_pin_joint(sdof_scale);
    let sdof_springs_hz = first_notch(&sdof, control, channel, &band)?;
    let (calibrated, cal) = joint_scale_for_notch(
        model,
        control,
        channel,
        &window,
        target_hz,
        &JointParams::default(),
    )?;
    let notches_at_scale = others
        .iter()
        .map(|ch| {
            Ok((
                ch.to_string(),
                first_notch(&calibrated, control, ch, &band)?,
            ))
        })
        .collect::<Result<_, CalibrateError>>()?;
    Ok(NotchCause {
        channel: channel.into(),
        control: control.into(),
        model_hz: f0,
        target_hz,
        pin_joint_k_n_per_m: k_pj,
        outboard_mass_kg: m_out,
        sdof_hz: (k_pj / m_out).sqrt() / w(1.0),
        effective_mass_kg: k_pj / w(f0).powi(2),
        sdof_springs_hz,
        sdof_scale,
        pin_joint,
        top,
        scale_for_target: cal.scale,
        iterations: cal.iterations.len() - 1,
        notches_at_scale,
    })
}
