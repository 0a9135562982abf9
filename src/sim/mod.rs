//! Time-domain simulation of the base-driven assembly (thesis §5.4, Appendix A), streaming.
//!
//! # Conventions
//!
//! * **Drive.** The driven nodes (the shaker armature A, B) all follow one prescribed
//!   acceleration a(t), m/s², given as samples at rate `fs`: sample k is at t = k/fs and a(t) is
//!   linear between samples (first-order hold) — what the thesis's `input` routine intends
//!   (its Fortran misplaces a bracket, THESIS-NOTES.md). The driven nodes' velocity and
//!   displacement are the exact integrals of that piecewise-linear a(t).
//! * **Start.** Every node is at rest at t = 0 (zero displacement, zero velocity), and the first
//!   output sample is that state. A nonzero first drive sample a₀ is a step in base acceleration
//!   at t = 0⁺: at sample 0 the driven nodes read a₀, the free nodes read 0 and the shaker force is
//!   Σ_driven m · a₀; the step then excites the structure like any other input.
//! * **Coordinates.** The integrators work in *relative* coordinates y = x_f − 1·x_d of the free
//!   nodes (everything not driven). Because every connection adds a balanced pair, K·1 = 0 and
//!   C·1 = 0, so M_ff ÿ + C_ff ẏ + K_ff y = −M_ff 1 a(t) (+ the joint's nonlinear correction).
//!   Outputs are absolute: ẍ_f = ÿ + a, ẋ_f = ẏ + ẋ_d, x_f = y + x_d. A system whose DOFs are
//!   not all x translations (the hybrid's table coordinates) gives its rigid x translation ι
//!   ([`crate::model::LinearSystem::influence`], K·ι = 0) and y = x_f − ι_f x_d; where C·ι ≠ 0
//!   (the oil film damps the table to ground) the base velocity drags too,
//!   −(C·ι)_f v_b, and the exact plant carries v_b as one more state ([`exact`]).
//! * **Shaker force.** F = Σ_i m_i ẍ_i over all nodes, N: the net external force on the assembly,
//!   i.e. what the shaker coil applies (armature reaction plus armature mass × acceleration).
//! * **Outputs** are produced exactly at the sample times: the adaptive integrators never step
//!   across a drive sample (the drive's derivative jumps there, which would cost them their
//!   order), so every sample time is a step end. Their dense output serves event location
//!   inside the steps. [`exact`] is exact at the samples by construction.
//! * **Tolerances** (adaptive integrators): per component, `atol` (m) for the relative
//!   displacements and `atol · π · fs` (m/s) for the relative velocities — the velocity of an
//!   `atol` displacement at the Nyquist frequency — plus `rtol` times the component's size.
//!
//! # Integrators
//!
//! [`exact`]: exact discretization of the linear system for first-order-hold input in the complex
//! modal (diagonal) form — the fast default; with a slide-and-bang joint, [`piecewise`]. [`dp54`]: Dormand–Prince 5(4), PI step control,
//! 4th-order dense output; with a linear joint it integrates in the same modal coordinates
//! (a diagonal right-hand side; [`SimOptions::modal_coordinates`]), its error norm on the
//! physical state. [`rk4`]: the thesis's `rkqc` (RK4 with step doubling), for fidelity.
//! All three implement [`Plant`] and carry their state across calls, so a controller can feed
//! one block of drive at a time.
//!
//! # Pin joint
//!
//! [`JointKind::SlideBang`] makes the pin-joint springs bilinear ([`joint`]). Every integrator
//! runs it and locates the kinks as events rather than grinding the step down: the adaptive
//! ones on their dense output, [`exact`] on the exact solution of each region's linear system
//! ([`piecewise`]: piecewise exact, no truncation error between the kinks).
//!
//! ```
//! use slipsim::model::Model;
//! use slipsim::sim::{simulate, SimOptions};
//! let model = Model::los_alamos();
//! let eight = model.channels[model.channel_index("8").unwrap()].node;
//! let opts = SimOptions { outputs: vec![eight], ..SimOptions::default() };
//! let drive: Vec<f64> = (0..256).map(|k| (k as f64 * 0.3).sin()).collect();
//! let out = simulate(&model, &opts, &drive).unwrap();
//! assert_eq!(out.accel[0].len(), 256);
//! assert_eq!(out.force.len(), 256);
//! ```
//!
//! # Files
//!
//! No file of this folder imports another that imports it, except [`eom`] and [`exact`], which
//! are one algorithm: the exact plant's complex modal form ([`exact`]) is built from the
//! equations of motion, and dp54 in modal coordinates ([`eom::Eom::is_modal`]) steps the same
//! form. The pin joint's law ([`spring`]) sits below both. What every plant shares (its
//! options, outputs, errors and the [`Plant`] trait) is in [`plant`], below them all, and
//! re-exported here; no file of the folder imports this one.

pub mod adaptive;
pub mod dp54;
pub mod drive;
pub mod eom;
pub mod exact;
pub mod joint;
pub mod piecewise;
pub mod plant;
pub mod rk4;
pub mod spring;

use crate::math;
use crate::model::{Assembly, DriveKind, Model};
use plant::validate;
pub use plant::{IntegratorKind, JointKind, Plant, SimError, SimOptions, SimOutput, StepStats};

/// The gain at `f` Hz of the first-order hold through drive samples at `fs` that every plant
/// integrates (the drive is linear between samples): sinc²(f/fs), real (the hold is the
/// triangle centred on each sample, no delay). An H1 of a plant's outputs per drive sample is
/// the plant's frequency response times this.
pub fn foh_gain(f: f64, fs: f64) -> f64 {
    let x = std::f64::consts::PI * f / fs;
    if x == 0.0 {
        1.0
    } else {
        (math::sin(x) / x).powi(2)
    }
}

/// Build a streaming plant for `model`.
pub fn plant(model: &Model, opts: &SimOptions) -> Result<Box<dyn Plant>, SimError> {
    validate(model, opts)?;
    let gap = match opts.joint {
        JointKind::Linear => None,
        JointKind::SlideBang { gap_m: Some(g) } => Some(g),
        JointKind::SlideBang { gap_m: None } => return Err(SimError::GapRequired),
    };
    let mut eom = eom::Eom::new(model, opts, gap)?;
    Ok(match opts.integrator {
        IntegratorKind::Exact => {
            if gap.is_some() {
                Box::new(piecewise::PiecewisePlant::new(eom)?)
            } else {
                Box::new(exact::ExactPlant::new(&eom)?)
            }
        }
        IntegratorKind::Dp54 => {
            // Modal coordinates where they apply (a linear joint, a model the dense path
            // takes, a decomposition that passes its checks); else the physical ones.
            if gap.is_none()
                && opts.modal_coordinates
                && let Ok(mf) = exact::ModalForm::new(&eom)
            {
                eom.use_modal(&mf);
            }
            Box::new(adaptive::AdaptivePlant::new(eom, dp54::Dp54::new(), opts))
        }
        IntegratorKind::Rk4 => Box::new(adaptive::AdaptivePlant::new(eom, rk4::Rk4::new(), opts)),
    })
}

/// Build a streaming plant for an assembled linear system with a linear joint: the hybrid FE
/// model's reduced system ([`crate::model::hybrid::HybridSystem::with_channel_observables`])
/// runs through the same equations of motion and integrators as a lumped model. `opts.outputs`
/// index the system's DOFs; its observables come out in [`SimOutput::extra`].
///
/// # Errors
/// [`SimError::BadModel`] for a slide-and-bang joint (a system carries no pin-joint springs)
/// or a system without driven DOFs; the integrators' own errors.
pub fn system_plant(
    sys: &crate::model::LinearSystem,
    opts: &SimOptions,
) -> Result<Box<dyn Plant>, SimError> {
    if !matches!(opts.joint, JointKind::Linear) {
        return Err(SimError::BadModel(
            "a linear system takes the linear joint only".into(),
        ));
    }
    if sys.driven.is_empty() {
        return Err(SimError::BadModel("no driven nodes".into()));
    }
    // Under a prescribed base motion (β ≠ 0) the equations of motion run in coordinates
    // relative to the rigid x translation ι of the whole assembly with the driven DOFs
    // ([`LinearSystem::influence`], 1 on every x translation), which needs K·ι = 0.
    if sys.base_gain != 0.0 {
        let iota = |j: usize| sys.influence.as_ref().map_or(1.0, |r| r[j]);
        let scale = sys.k.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        let worst = sys
            .k
            .iter()
            .map(|r| {
                r.iter()
                    .enumerate()
                    .map(|(j, k)| k * iota(j))
                    .sum::<f64>()
                    .abs()
            })
            .fold(0.0f64, f64::max);
        if worst > 1e-9 * scale * sys.n() as f64 {
            return Err(SimError::BadModel(format!(
                "a prescribed base acceleration needs K·ι = 0 (the rigid x translation free of strain), found |K·ι| up to {worst:.3e} N/m against entries up to {scale:.3e} N/m; drive this system through its shaker (volts) instead"
            )));
        }
    }
    let mut eom = eom::Eom::from_system(sys, &[], opts, None)?;
    if !eom.base_velocity_in.is_empty() && opts.integrator != IntegratorKind::Exact {
        return Err(SimError::Unsupported(
            "the adaptive integrators (dp54, rk4) do not take a base drive that drags through damping to ground (the hybrid table's oil film under the ideal shaker: their right-hand side has the base acceleration, not its velocity); use the exact integrator".into(),
        ));
    }
    Ok(match opts.integrator {
        IntegratorKind::Exact => Box::new(exact::ExactPlant::new(&eom)?),
        IntegratorKind::Dp54 => {
            if opts.modal_coordinates
                && let Ok(mf) = exact::ModalForm::new(&eom)
            {
                eom.use_modal(&mf);
            }
            Box::new(adaptive::AdaptivePlant::new(eom, dp54::Dp54::new(), opts))
        }
        IntegratorKind::Rk4 => Box::new(adaptive::AdaptivePlant::new(eom, rk4::Rk4::new(), opts)),
    })
}

/// Build a streaming plant for a linear system whose *channels* are observables rather than
/// DOFs (the hybrid model's table points, [`crate::model::hybrid::HybridSystem::channels`]):
/// as [`system_plant`], with each channel's value (its observable, an absolute acceleration)
/// appended to [`SimOutput::accel`] in `channels` order, where a lumped plant puts its output
/// nodes, and the system's own observables (the drive path's) in [`SimOutput::extra`] as
/// usual. Shape the output with [`SimOutput::for_channels`]. `opts.outputs` must be empty.
///
/// The channels run as further output rows of the same plant; [`Plant::advance`] moves them
/// from its own scratch into `accel` (one copy per sample and channel, nothing against the
/// plant's per-sample work).
///
/// # Errors
/// [`SimError::BadOption`] for output nodes or velocity/displacement outputs; those of
/// [`system_plant`].
pub fn channel_plant(
    sys: &crate::model::LinearSystem,
    channels: &[crate::model::system::Observable],
    opts: &SimOptions,
) -> Result<Box<dyn Plant>, SimError> {
    if !opts.outputs.is_empty() || opts.want_velocity || opts.want_displacement {
        return Err(SimError::BadOption(
            "a plant with observable channels takes no output nodes, velocities or displacements"
                .into(),
        ));
    }
    let mut full = sys.clone();
    full.observables.extend(channels.iter().cloned());
    let inner = system_plant(&full, opts)?;
    Ok(Box::new(ChannelPlant {
        inner,
        first: sys.observables.len(),
        scratch: SimOutput::for_system(opts, &full),
    }))
}

/// A streaming plant of the assembly `asm` for `opts` whose `accel` outputs are the
/// assembly's channels `channels` (indices in its channel order), in that order: on the lumped
/// model [`plant`] with the channels' nodes as outputs, on the hybrid [`channel_plant`] on its
/// reduced system for `opts.drive`. Returns the plant, its empty output buffers and the options
/// it runs at.
///
/// # Errors
/// [`SimError::BadOption`] when `opts` names output nodes, velocities or displacements (the
/// channels are the outputs); [`SimError::BadModel`] for what the assembly does not take
/// ([`Assembly::supports`]) or a failed reduction; the plants' own errors.
pub fn assembly_plant(
    asm: &Assembly,
    opts: &SimOptions,
    channels: &[usize],
) -> Result<(Box<dyn Plant>, SimOutput, SimOptions), SimError> {
    if !opts.outputs.is_empty() || opts.want_velocity || opts.want_displacement {
        return Err(SimError::BadOption(
            "an assembly's plant outputs its channels; it takes no output nodes, velocities or displacements".into(),
        ));
    }
    asm.supports(opts.drive, !matches!(opts.joint, JointKind::Linear))
        .map_err(|e| SimError::BadModel(e.to_string()))?;
    if let Some(model) = asm.as_lumped() {
        let o = SimOptions {
            outputs: channels.iter().map(|&c| model.channels[c].node).collect(),
            ..opts.clone()
        };
        let (p, out) = (plant(model, &o)?, SimOutput::for_options(&o));
        return Ok((p, out, o));
    }
    let (sys, all) = asm
        .channel_system(opts.drive)
        .map_err(|e| SimError::BadModel(format!("reducing the table: {e}")))?;
    let observables: Vec<_> = channels.iter().map(|&c| all[c].1.clone()).collect();
    Ok((
        channel_plant(&sys, &observables, opts)?,
        SimOutput::for_channels(opts, &sys, observables.len()),
        opts.clone(),
    ))
}

/// [`channel_plant`]'s plant: the system with its channels as trailing observables.
struct ChannelPlant {
    inner: Box<dyn Plant>,
    /// Index of the first channel among the inner plant's observables.
    first: usize,
    scratch: SimOutput,
}

impl Plant for ChannelPlant {
    fn advance(&mut self, drive: &[f64], out: &mut SimOutput) -> Result<(), SimError> {
        self.scratch.clear();
        let r = self.inner.advance(drive, &mut self.scratch);
        // Whatever was produced, also before an error (the contract of `advance`).
        out.force.extend_from_slice(&self.scratch.force);
        let (own, channels) = self.scratch.extra.split_at(self.first);
        for (dst, src) in out.extra.iter_mut().zip(own) {
            dst.extend_from_slice(src);
        }
        for (dst, src) in out.accel.iter_mut().zip(channels) {
            dst.extend_from_slice(src);
        }
        r
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn stats(&self) -> StepStats {
        self.inner.stats()
    }
    fn samples(&self) -> u64 {
        self.inner.samples()
    }
    fn set_output_stride(&mut self, stride: usize) -> bool {
        self.inner.set_output_stride(stride)
    }
}

/// Simulate a whole drive record (see [`Plant::advance`] for the sample convention). A
/// slide-and-bang joint without a gap gets [`default_gap`] for this drive.
pub fn simulate(model: &Model, opts: &SimOptions, drive: &[f64]) -> Result<SimOutput, SimError> {
    let mut o = opts.clone();
    if let JointKind::SlideBang { gap_m: None } = o.joint {
        o.joint = JointKind::SlideBang {
            gap_m: Some(default_gap_for(model, opts.drive, opts.fs, drive)?),
        };
    }
    let mut p = plant(model, &o)?;
    let mut out = SimOutput::for_options(&o);
    out.reserve(drive.len());
    p.advance(drive, &mut out)?;
    Ok(out)
}

/// The thesis's rule for the slip region (§5.4.6): half of the peak deflection across the pin
/// joint (max over its springs and over time of |x_a − x_b|) that the *linear* model predicts for
/// `drive` (sampled at `fs`), m. Errors if the model has no pin joint.
pub fn default_gap(model: &Model, fs: f64, drive: &[f64]) -> Result<f64, SimError> {
    default_gap_for(model, DriveKind::Acceleration, fs, drive)
}

/// [`default_gap`] for a drive of `kind` (volts into the amplifier, or the prescribed
/// acceleration).
pub fn default_gap_for(
    model: &Model,
    kind: DriveKind,
    fs: f64,
    drive: &[f64],
) -> Result<f64, SimError> {
    Ok(0.5 * joint::peak_linear_deflection(model, kind, fs, drive)?)
}
