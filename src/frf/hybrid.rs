//! Frequency response of the hybrid model ([`crate::model::hybrid`], issue #21): the channels
//! (lumped nodes, table points along x, y or z) per unit input, their transfer functions to a
//! control channel, and their notches.
//!
//! Conventions as in [`super`]: e^{+iωt}, f in Hz, H_p = Ẍ_p / Ẍ_c. The reduced model is an
//! ordinary [`crate::model::LinearSystem`] and runs through [`SystemFrf`]; its slow twin, the
//! coupled system with every DOF of the table ([`Coupled`], full M), is solved here by the same
//! row-equilibrated complex elimination with the full mass matrix.

use std::f64::consts::PI;

use super::error::FrfError;
use super::notch::{ChannelNotches, Notch, NotchParams, notches_of};
use super::system::{SystemFrf, observable_at, solve_augmented};
use super::transfer::{ChannelFrf, Frf};
use crate::math;
use crate::model::hybrid::{Coupled, HybridSystem};
use faer::c64;

/// Absolute displacement of every DOF of a [`Coupled`] system per unit input at `f_hz` (> 0):
/// the slow twin of [`SystemFrf::response`] with a full mass matrix.
///
/// # Errors
/// [`FrfError::Singular`] when the dynamic stiffness is singular at that line.
pub fn coupled_response(cp: &Coupled, f_hz: f64) -> Result<Vec<c64>, FrfError> {
    let n = cp.m.len();
    let free: Vec<usize> = (0..n).filter(|i| !cp.driven.contains(i)).collect();
    let nf = free.len();
    let w = 2.0 * PI * f_hz;
    let w2 = w * w;
    let xd = c64::new(-cp.base_gain / w2, 0.0);
    let cols = nf + 1;
    let mut a = vec![c64::new(0.0, 0.0); nf * cols];
    for (r, &i) in free.iter().enumerate() {
        let mut rhs = c64::new(cp.force_in[i], 0.0);
        for &d in &cp.driven {
            rhs -= c64::new(cp.k[i][d] - w2 * cp.m[i][d], w * cp.c[i][d]) * xd;
        }
        for (cc, &j) in free.iter().enumerate() {
            a[r * cols + cc] = c64::new(cp.k[i][j] - w2 * cp.m[i][j], w * cp.c[i][j]);
        }
        a[r * cols + nf] = rhs;
    }
    let x = solve_augmented(&mut a, nf, 1e-14).map_err(|(row, pivot)| FrfError::Singular {
        frequency_hz: f_hz,
        node: cp.names[free[row]].clone(),
        pivot,
    })?;
    let mut out = vec![c64::new(0.0, 0.0); n];
    for &d in &cp.driven {
        out[d] = xd;
    }
    for (r, &i) in free.iter().enumerate() {
        out[i] = x[r];
    }
    Ok(out)
}

/// Channel accelerations of the full coupled system per unit input at `f_hz`, channel order.
///
/// # Errors
/// As [`coupled_response`].
pub fn coupled_channels(cp: &Coupled, f_hz: f64) -> Result<Vec<c64>, FrfError> {
    let x = coupled_response(cp, f_hz)?;
    Ok(cp
        .channels
        .iter()
        .map(|(_, o)| observable_at(o, &x, f_hz))
        .collect())
}

/// The reduced hybrid's frequency-response plan.
#[derive(Debug, Clone)]
pub struct HybridFrf {
    /// The plan of the reduced system.
    pub plan: SystemFrf,
    /// Channels: label and observable.
    pub channels: Vec<(String, crate::model::system::Observable)>,
}

impl HybridFrf {
    /// Plan for any assembly's system `sys` with its channels as observables
    /// ([`crate::model::Assembly::channel_system`]): the lumped model's nodes or the hybrid's
    /// reduced system.
    pub fn for_channels(
        sys: crate::model::LinearSystem,
        channels: Vec<(String, crate::model::system::Observable)>,
    ) -> HybridFrf {
        HybridFrf {
            plan: SystemFrf::new(sys),
            channels,
        }
    }

    /// Plan for a reduced hybrid system.
    pub fn new(hs: &HybridSystem) -> HybridFrf {
        HybridFrf {
            plan: SystemFrf::new(hs.sys.clone()),
            channels: hs.channels.clone(),
        }
    }

    /// Channel accelerations per unit input at `f_hz`, channel order.
    ///
    /// # Errors
    /// As [`SystemFrf::response`].
    pub fn channel_accels(&self, f_hz: f64) -> Result<Vec<c64>, FrfError> {
        let x = self.plan.response(f_hz)?;
        Ok(self
            .channels
            .iter()
            .map(|(_, o)| observable_at(o, &x, f_hz))
            .collect())
    }

    /// Index of a channel.
    ///
    /// # Errors
    /// [`FrfError::UnknownChannel`].
    pub fn channel_index(&self, name: &str) -> Result<usize, FrfError> {
        self.channels
            .iter()
            .position(|(n, _)| n == name)
            .ok_or_else(|| FrfError::unknown_channel(name, &self.channels))
    }
}

/// Transfer functions of every channel to the control channel on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridTransfer {
    /// Control channel label.
    pub control: String,
    /// Lines, Hz.
    pub frequency_hz: Vec<f64>,
    /// (channel, H at every line), channel order.
    pub channels: Vec<(String, Vec<c64>)>,
    /// Ẍ_c per unit input at every line.
    pub control_response: Vec<c64>,
}

/// Transfer functions from any channel evaluator (`eval(f)` = channel accelerations per unit
/// input): the reduced model's [`HybridFrf::channel_accels`] or the full twin's
/// [`coupled_channels`].
///
/// # Errors
/// Those of `eval`.
pub fn transfer(
    names: &[String],
    control: usize,
    lines: &[f64],
    eval: impl Fn(f64) -> Result<Vec<c64>, FrfError>,
) -> Result<HybridTransfer, FrfError> {
    let mut ch: Vec<Vec<c64>> = vec![Vec::with_capacity(lines.len()); names.len()];
    let mut cr = Vec::with_capacity(lines.len());
    for &f in lines {
        let a = eval(f)?;
        let c = a[control];
        cr.push(c);
        for (dst, v) in ch.iter_mut().zip(&a) {
            dst.push(v / c);
        }
    }
    Ok(HybridTransfer {
        control: names[control].clone(),
        frequency_hz: lines.to_vec(),
        channels: names.iter().cloned().zip(ch).collect(),
        control_response: cr,
    })
}

/// Below this |H| everywhere a channel is not excited, and it has no notches: round-off, e.g.
/// y on the centre line of a symmetric model driven symmetrically (~10⁻¹⁴; up to ~10⁻⁹ with a
/// test mass hung on the centre line, whose "notches" there are noise). 10⁻⁶ g/g is far below
/// any cross-axis response an accelerometer would read.
pub const NOT_EXCITED: f64 = 1e-6;

/// The notches of every channel of `t` (refined with `eval`), channel order; the control
/// channel and channels not excited ([`NOT_EXCITED`]) have none.
///
/// # Errors
/// Those of `eval`.
pub fn notches(
    t: &HybridTransfer,
    params: &NotchParams,
    eval: impl Fn(f64) -> Result<Vec<c64>, FrfError>,
) -> Result<Vec<(String, Vec<Notch>)>, FrfError> {
    let control = t
        .channels
        .iter()
        .position(|(n, _)| *n == t.control)
        .expect("the control is a channel");
    t.channels
        .iter()
        .enumerate()
        .map(|(p, (name, h))| {
            if p == control || h.iter().all(|v| math::norm(*v) < NOT_EXCITED) {
                return Ok((name.clone(), vec![]));
            }
            let m: Vec<f64> = h.iter().map(|v| math::norm(*v)).collect();
            let mag = |f: f64| eval(f).map(|a| math::norm(a[p] / a[control]));
            Ok((name.clone(), notches_of(&t.frequency_hz, &m, mag, params)?))
        })
        .collect()
}

/// The transfer functions of every channel of `asm` relative to the one control channel
/// `control` on `lines`, by a direct solve per line of the assembly's channel system for the
/// prescribed armature acceleration ([`crate::model::Assembly::channel_system`]; any assembly,
/// though on the lumped model [`crate::frf::FrfSolver`] is the fast path), with their notches
/// ([`notches`]). Returned as an [`Frf`] whose "nodes" are the channels, node index = channel
/// index, so that every writer of transfer functions takes it.
///
/// # Errors
/// An unknown control channel, a singular line, a control channel at rest; a failed reduction
/// as [`FrfError::Singular`] at 0 Hz naming the table.
pub fn channel_transfer(
    asm: &crate::model::Assembly,
    control: &str,
    lines: &[f64],
    params: &NotchParams,
) -> Result<(Frf, Vec<ChannelNotches>), FrfError> {
    let (sys, channels) = asm
        .channel_system(crate::model::DriveKind::Acceleration)
        .map_err(|e| FrfError::Singular {
            frequency_hz: 0.0,
            node: format!("the table (reduction: {e})"),
            pivot: 0.0,
        })?;
    let plan = HybridFrf::for_channels(sys, channels);
    let c = plan.channel_index(control)?;
    let names: Vec<String> = plan.channels.iter().map(|(n, _)| n.clone()).collect();
    let mut h: Vec<Vec<c64>> = vec![Vec::with_capacity(lines.len()); names.len()];
    let (mut cr, mut force) = (
        Vec::with_capacity(lines.len()),
        Vec::with_capacity(lines.len()),
    );
    for &f in lines {
        let x = plan.plan.response(f)?;
        let a: Vec<c64> = plan
            .channels
            .iter()
            .map(|(_, o)| observable_at(o, &x, f))
            .collect();
        let ac = a[c];
        let size = math::norm(ac);
        if size.is_nan() || size == 0.0 {
            return Err(FrfError::ControlAtRest {
                channel: control.to_string(),
                frequency_hz: f,
            });
        }
        for (hk, ak) in h.iter_mut().zip(&a) {
            hk.push(*ak / ac);
        }
        cr.push(ac);
        force.push(plan.plan.force(&x, f) / ac);
    }
    let t = HybridTransfer {
        control: control.to_string(),
        frequency_hz: lines.to_vec(),
        channels: names.iter().cloned().zip(h.iter().cloned()).collect(),
        control_response: cr.clone(),
    };
    let nt = notches(&t, params, |f| plan.channel_accels(f))?;
    let frf = Frf {
        control: control.to_string(),
        control_node: c,
        frequency_hz: lines.to_vec(),
        nodes: names
            .iter()
            .zip(h)
            .enumerate()
            .map(|(i, (name, h))| ChannelFrf {
                name: name.clone(),
                node: i,
                h,
            })
            .collect(),
        channel_nodes: names
            .iter()
            .cloned()
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect(),
        drive_demand: cr.iter().map(|v| c64::new(1.0, 0.0) / v).collect(),
        control_response: cr,
        shaker_force: force,
    };
    let notches = nt
        .into_iter()
        .map(|(channel, notches)| ChannelNotches { channel, notches })
        .collect();
    Ok((frf, notches))
}
