//! What a plant is, for every integrator of the folder: its options ([`SimOptions`], the
//! integrator, the pin joint's law), its outputs ([`SimOutput`], [`StepStats`]), its errors
//! ([`SimError`]) and the streaming interface they all implement ([`Plant`]).
//!
//! Conventions as in [`super`] (SI; the drive at `fs`, first-order hold).

use crate::model::{DriveKind, Model};

/// Which integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum IntegratorKind {
    /// Exact discretization for first-order-hold input. The default. With a slide-and-bang
    /// joint it is piecewise exact: exact within each combination of the springs' regions,
    /// with the kinks located on the exact solution ([`piecewise`]).
    #[default]
    Exact,
    /// Dormand–Prince 5(4) with PI step control and dense output.
    Dp54,
    /// The thesis's adaptive RK4 with step doubling (`rkqc`, Appendix A).
    Rk4,
}

/// The pin joint's law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum JointKind {
    /// Linear springs, as assembled.
    #[default]
    Linear,
    /// Slide-and-bang (§5.4.6, Fig. 5-9): each pin-joint spring has one tenth of its stiffness
    /// within ±gap and its nominal stiffness beyond, force continuous and reversible:
    /// F(δ) = 0.1 k δ for |δ| ≤ g, sign(δ)(0.1 k g + k(|δ| − g)) beyond. Dampers stay linear.
    SlideBang {
        /// Half-width of the slip region, m. `None`: half of the peak deflection across the joint
        /// that the linear model predicts for the same drive ([`default_gap`]); only
        /// [`simulate`] can derive it (it sees the whole drive), [`plant`] needs a value.
        gap_m: Option<f64>,
    },
}

/// Simulation parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Sample rate of drive and outputs, Hz. Default 8192.
    pub fs: f64,
    /// Integrator. Default [`IntegratorKind::Exact`].
    pub integrator: IntegratorKind,
    /// Relative tolerance of the adaptive integrators (the thesis's `eps` for rk4). Default 1e-6.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive integrators on relative displacement, m (velocities use
    /// `atol · π · fs`, m/s). Default 1e-15 m, so that `rtol` governs at test levels.
    pub atol: f64,
    /// Pin-joint law. Default linear.
    pub joint: JointKind,
    /// Node indices whose absolute acceleration is output, in this order. Empty: none (the
    /// shaker force is always output). Default empty.
    pub outputs: Vec<usize>,
    /// Also output absolute velocity, m/s, of the output nodes. Default false.
    pub want_velocity: bool,
    /// Also output absolute displacement, m, of the output nodes. Default false.
    pub want_displacement: bool,
    /// dp54 with a linear joint integrates in the modal coordinates of the fixed-base system
    /// (a diagonal right-hand side; the error norm, the steps and the outputs are the physical
    /// coordinates' to rounding). False: physical coordinates, its slow twin. Default true.
    pub modal_coordinates: bool,
    /// What the drive samples are: the thesis's prescribed armature acceleration (m/s², the
    /// default here) or volts into the model's amplifier (the physical drive path,
    /// [`crate::model::shaker`]; `simulate` and `run` default to the file's `[shaker] drive`).
    pub drive: DriveKind,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            fs: 8192.0,
            integrator: IntegratorKind::Exact,
            rtol: 1e-6,
            atol: 1e-15,
            joint: JointKind::Linear,
            outputs: Vec::new(),
            want_velocity: false,
            want_displacement: false,
            modal_coordinates: true,
            drive: DriveKind::Acceleration,
        }
    }
}

/// Simulated time histories; [`Plant::advance`] appends one sample per drive sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimOutput {
    /// The output nodes (model indices), in the order of `accel`, `velocity`, `displacement`.
    pub nodes: Vec<usize>,
    /// Absolute acceleration per output node, m/s².
    pub accel: Vec<Vec<f64>>,
    /// Shaker force, N: F = Σ m_i ẍ_i over all nodes under the prescribed acceleration; the coil
    /// force Bl·i on the physical drive path.
    pub force: Vec<f64>,
    /// The drive path's further outputs ([`crate::model::system::LinearSystem::observables`]),
    /// one series each, SI (empty under the prescribed acceleration).
    pub extra: Vec<Vec<f64>>,
    /// Absolute velocity per output node, m/s (empty unless requested).
    pub velocity: Vec<Vec<f64>>,
    /// Absolute displacement per output node, m (empty unless requested).
    pub displacement: Vec<Vec<f64>>,
}

impl SimOutput {
    /// Empty buffers shaped for `opts`.
    pub fn for_options(opts: &SimOptions) -> SimOutput {
        let n = opts.outputs.len();
        SimOutput {
            nodes: opts.outputs.clone(),
            accel: vec![Vec::new(); n],
            force: Vec::new(),
            extra: vec![Vec::new(); crate::model::system::observable_count(opts.drive)],
            velocity: vec![Vec::new(); if opts.want_velocity { n } else { 0 }],
            displacement: vec![Vec::new(); if opts.want_displacement { n } else { 0 }],
        }
    }

    /// Empty buffers shaped for `opts` and the observables of `sys` (for [`system_plant`]).
    pub fn for_system(opts: &SimOptions, sys: &crate::model::LinearSystem) -> SimOutput {
        let mut o = SimOutput::for_options(opts);
        o.extra = vec![Vec::new(); sys.observables.len()];
        o
    }

    /// Empty buffers for [`channel_plant`]: `channels` acceleration series (in place of the
    /// output nodes) and the observables of `sys`.
    pub fn for_channels(
        opts: &SimOptions,
        sys: &crate::model::LinearSystem,
        channels: usize,
    ) -> SimOutput {
        let mut o = SimOutput::for_system(opts, sys);
        o.nodes.clear();
        o.accel = vec![Vec::new(); channels];
        o
    }

    /// Empty every history, keeping the shape and the allocations.
    pub fn clear(&mut self) {
        self.force.clear();
        self.node_series_mut().for_each(Vec::clear);
    }

    /// Every series but the force: accelerations, velocities, displacements, observables.
    fn node_series_mut(&mut self) -> impl Iterator<Item = &mut Vec<f64>> {
        self.accel
            .iter_mut()
            .chain(self.velocity.iter_mut())
            .chain(self.displacement.iter_mut())
            .chain(self.extra.iter_mut())
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.force.len()
    }

    /// True when no samples are held.
    pub fn is_empty(&self) -> bool {
        self.force.is_empty()
    }

    pub(crate) fn reserve(&mut self, k: usize) {
        self.force.reserve(k);
        self.node_series_mut().for_each(|v| v.reserve(k));
    }
}

/// Work counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct StepStats {
    /// Steps accepted (for exact: one per sample interval).
    pub accepted: u64,
    /// Steps rejected by the error control (0 for exact).
    pub rejected: u64,
    /// Joint kinks located (slide-and-bang only).
    pub events: u64,
    /// Right-hand-side evaluations (0 for exact).
    pub rhs_evals: u64,
}

/// Errors of the simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// An option is out of range.
    #[error("invalid simulation option: {0}")]
    BadOption(String),
    /// The model cannot be simulated as it stands.
    #[error("cannot simulate this model: {0}")]
    BadModel(String),
    /// A combination of the options and the model that is not implemented (a refusal of the
    /// input, not a failure of the computation).
    #[error("not supported: {0}")]
    Unsupported(String),
    /// A drive sample is NaN or infinite.
    #[error("drive sample {index} (t = {time} s) is not finite ({value})")]
    NonFiniteDrive {
        /// Index in the whole stream.
        index: u64,
        /// Its time, s.
        time: f64,
        /// The value.
        value: f64,
    },
    /// A streaming plant with a slide-and-bang joint needs its gap.
    #[error(
        "a streaming plant needs the slide-and-bang gap; derive it with sim::default_gap from a representative drive"
    )]
    GapRequired,
    /// The modal decomposition of the state matrix failed or is inaccurate.
    #[error("modal decomposition of the state-space matrix failed: {0}")]
    Decomposition(String),
    /// The step size fell below the floor.
    #[error(
        "step size {step:.3e} s fell below the floor {floor:.3e} s at t = {time:.9} s (state norm {state_norm:.3e})"
    )]
    StepTooSmall {
        /// Time, s.
        time: f64,
        /// Last step tried, s.
        step: f64,
        /// The floor, s.
        floor: f64,
        /// Euclidean norm of the relative state (m and m/s mixed).
        state_norm: f64,
    },
    /// The slide-and-bang joint switched regions too often within one sample interval.
    #[error(
        "the pin joint chattered: {events} region changes within one sample interval at t = {time:.9} s (state norm {state_norm:.3e})"
    )]
    TooManyEvents {
        /// Time, s.
        time: f64,
        /// Region changes in the interval.
        events: u64,
        /// Euclidean norm of the relative state (m and m/s mixed).
        state_norm: f64,
    },
    /// The state became NaN or infinite.
    #[error("the solution became non-finite at t = {time:.9} s (step {step:.3e} s)")]
    NonFinite {
        /// Time, s.
        time: f64,
        /// Step size, s.
        step: f64,
    },
}

impl SimError {
    /// Whether this is a numerical failure of the integration (the step fell below its floor,
    /// the joint chattered, the state became non-finite, the modal decomposition failed) rather
    /// than a problem of the options, the model or the drive as given.
    pub fn is_numerical(&self) -> bool {
        match self {
            SimError::Decomposition(_)
            | SimError::StepTooSmall { .. }
            | SimError::TooManyEvents { .. }
            | SimError::NonFinite { .. } => true,
            SimError::BadOption(_)
            | SimError::BadModel(_)
            | SimError::Unsupported(_)
            | SimError::NonFiniteDrive { .. }
            | SimError::GapRequired => false,
        }
    }
}

/// A simulated assembly that advances in time one block of drive at a time.
pub trait Plant {
    /// Feed `drive` (driven-node acceleration, m/s², one sample per 1/fs, continuing the stream)
    /// and append one output sample per drive sample to `out` (shaped by
    /// [`SimOutput::for_options`]). On error the state is left at the last good sample and `out`
    /// holds the samples produced before the error.
    fn advance(&mut self, drive: &[f64], out: &mut SimOutput) -> Result<(), SimError>;
    /// Time of the last sample produced, s (0 before any).
    fn time(&self) -> f64;
    /// Work so far.
    fn stats(&self) -> StepStats;
    /// Number of samples produced so far.
    fn samples(&self) -> u64;
    /// From now on append only the samples whose index in the whole stream (from 0) is a
    /// multiple of `stride` (decimation without filtering; the state still advances every
    /// sample). Returns false, and changes nothing, if the plant cannot do this; then it keeps
    /// appending every sample.
    fn set_output_stride(&mut self, _stride: usize) -> bool {
        false
    }
}

/// Check options against the model.
pub(crate) fn validate(model: &Model, opts: &SimOptions) -> Result<(), SimError> {
    let bad = |s: String| Err(SimError::BadOption(s));
    if !(opts.fs.is_finite() && opts.fs > 0.0) {
        return bad(format!("fs = {} Hz must be positive", opts.fs));
    }
    if opts.integrator != IntegratorKind::Exact {
        if !(opts.rtol.is_finite() && opts.rtol > 0.0 && opts.rtol < 1.0) {
            return bad(format!("rtol = {} must be in (0, 1)", opts.rtol));
        }
        if !(opts.atol.is_finite() && opts.atol >= 0.0) {
            return bad(format!("atol = {} m must be ≥ 0", opts.atol));
        }
    }
    if let Some(&i) = opts.outputs.iter().find(|&&i| i >= model.n()) {
        return bad(format!(
            "output node index {i} out of range (model has {} nodes)",
            model.n()
        ));
    }
    if let JointKind::SlideBang { gap_m: Some(g) } = opts.joint
        && !(g.is_finite() && g >= 0.0)
    {
        return bad(format!("slide-and-bang gap {g} m must be ≥ 0"));
    }
    if let JointKind::SlideBang { .. } = opts.joint
        && model.pin_joint.is_empty()
    {
        return Err(SimError::BadModel(
            "slide-and-bang joint asked for, but the model defines no [pin_joint]".into(),
        ));
    }
    if model.driven.is_empty() {
        return Err(SimError::BadModel("no driven nodes".into()));
    }
    if model.free_nodes().is_empty() {
        return Err(SimError::BadModel("every node is driven".into()));
    }
    Ok(())
}
