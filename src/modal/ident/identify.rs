//! The identification chain: LSCF plan → stabilization diagram → selected poles → LSFD residues
//! and residuals → output-error refinement of the poles ([`super::refine`]) → circle fit per mode
//! for comparison.

use faer::c64;

use super::circle::{CircleMode, circle_fit};
use super::data::{FrfData, IdentError, label};
use super::lscf::{Lscf, Weighting};
use super::refine::{RefineParams, refine};
use super::residues::{ModalFit, Problem};
use super::stabilization::{StabilityCriteria, Stabilization, select_poles, stabilization};
use crate::math;
use crate::modal::driven::normalize_shape;

/// Parameters of [`identify()`].
#[derive(Debug, Clone, PartialEq)]
pub struct IdentParams {
    /// Band, Hz; `None`: all lines of the data. Default `None`.
    pub band_hz: Option<(f64, f64)>,
    /// Highest model order of the diagram (denominator degree, even orders from 2). Default 60.
    pub max_order: usize,
    /// LSCF equation-error weights. Default [`Weighting::InverseMagnitude`].
    pub weighting: Weighting,
    /// Stability criteria and selection rule.
    pub criteria: StabilityCriteria,
    /// Refine the selected poles by output-error least squares; `None` keeps the LSCF poles.
    /// Default `Some(RefineParams::default())`.
    pub refine: Option<RefineParams>,
    /// Run the circle fit per mode. Default `true`.
    pub circle: bool,
}

impl Default for IdentParams {
    fn default() -> Self {
        IdentParams {
            band_hz: None,
            max_order: 60,
            weighting: Weighting::default(),
            criteria: StabilityCriteria::default(),
            refine: Some(RefineParams::default()),
            circle: true,
        }
    }
}

/// One identified mode.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiedMode {
    /// Pole λ, rad/s (Im > 0).
    pub lambda: c64,
    /// Natural frequency |λ|/2π, Hz.
    pub frequency_hz: f64,
    /// Damping ratio −Re λ/|λ|.
    pub damping_ratio: f64,
    /// LSFD residues per FRF (data order), FRF units × rad/s.
    pub residues: Vec<c64>,
    /// The residues scaled so the largest is 1.
    pub shape: Vec<c64>,
    /// Orders at which the mode's group of poles was stable.
    pub stable_orders: usize,
    /// The pole as LSCF selected it (before refinement), rad/s.
    pub lscf_lambda: c64,
}

/// What the refinement did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineReport {
    /// Weighted cost at the LSCF poles.
    pub cost_before: f64,
    /// Weighted cost at the refined poles.
    pub cost_after: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

/// The result of [`identify()`].
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// Band used (first and last line in it), Hz.
    pub band_hz: (f64, f64),
    /// `response/reference` of every FRF (data order).
    pub labels: Vec<String>,
    /// The stabilization diagram.
    pub stabilization: Stabilization,
    /// The selected modes, ascending frequency.
    pub modes: Vec<IdentifiedMode>,
    /// The LSFD fit (residues and residuals) for synthesis.
    pub fit: ModalFit,
    /// The refinement, when it ran.
    pub refinement: Option<RefineReport>,
    /// Circle fit per mode (same order as `modes`), when asked for.
    pub circle: Vec<CircleMode>,
}

/// Identify the modes of `data`.
///
/// # Errors
/// As [`Lscf::new`], [`stabilization()`](super::stabilization::stabilization) and
/// [`super::residues::fit_residues`].
pub fn identify(data: &FrfData, params: &IdentParams) -> Result<Identification, IdentError> {
    data.validate()?;
    let f = &data.frequency_hz;
    let (lo, hi) = params.band_hz.unwrap_or((f[0], f[f.len() - 1]));
    let plan = Lscf::new(data, lo, hi, params.max_order, params.weighting)?;
    let diagram = stabilization(&plan, &params.criteria)?;
    let picked = select_poles(&diagram);
    let poles: Vec<c64> = picked.iter().map(|p| p.0.lambda).collect();
    let problem = Problem::new(data, lo, hi, poles.len(), params.weighting)?;
    let (fit, refinement) = match &params.refine {
        Some(rp) => {
            let r = refine(&problem, &poles, rp)?;
            let report = RefineReport {
                cost_before: r.cost0,
                cost_after: r.cost,
                iterations: r.iterations,
            };
            (r.fit, Some(report))
        }
        None => (problem.solve(&poles)?.0, None),
    };
    let modes: Vec<IdentifiedMode> = picked
        .iter()
        .zip(fit.poles.iter().zip(&fit.residues))
        .map(|((p, n), (&lambda, r))| {
            let mut shape = r.clone();
            normalize_shape(&mut shape);
            IdentifiedMode {
                lambda,
                frequency_hz: math::norm(lambda) / (2.0 * std::f64::consts::PI),
                damping_ratio: -lambda.re / math::norm(lambda),
                residues: r.clone(),
                shape,
                stable_orders: *n,
                lscf_lambda: p.lambda,
            }
        })
        .collect();
    let circle = if params.circle {
        modes
            .iter()
            .map(|m| circle_fit(data, m.frequency_hz, m.damping_ratio))
            .collect()
    } else {
        vec![]
    };
    Ok(Identification {
        band_hz: plan.band_hz,
        labels: data.channels.iter().map(label).collect(),
        stabilization: diagram,
        modes,
        fit,
        refinement,
        circle,
    })
}
