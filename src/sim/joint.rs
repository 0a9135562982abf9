//! The slide-and-bang pin joint (§5.4.6, Fig. 5-9) and its event functions.
//!
//! Each pin-joint spring of nominal stiffness k and deflection δ = x_a − x_b carries
//! F(δ) = 0.1 k δ for |δ| ≤ g and sign(δ)(0.1 k g + k(|δ| − g)) beyond: continuous, reversible,
//! one tenth of nominal while the pin slides in its housing, nominal once it bears. The assembled
//! K already holds k δ, so the integrators add only the correction Δ = F(δ) − k δ =
//! −0.9 k · clamp(δ, −g, g). Within a step the spring's *region* (−1: δ < −g, 0: |δ| ≤ g,
//! +1: δ > g) is frozen, which keeps the right-hand side smooth (linear); the adaptive integrator
//! then finds where δ leaves the region on its dense output and switches the region there.

use super::eom::Eom;
use super::plant::{IntegratorKind, SimError, SimOptions};
use crate::model::Model;

pub use super::spring::{JointSpring, SLIP_STIFFNESS_FRACTION, inside, region_of};

/// Peak |x_a − x_b| over the pin-joint springs and over time that the linear model predicts for
/// `drive`, m (exact integrator).
pub fn peak_linear_deflection(
    model: &Model,
    kind: crate::model::DriveKind,
    fs: f64,
    drive: &[f64],
) -> Result<f64, SimError> {
    if model.pin_joint.is_empty() {
        return Err(SimError::BadModel(
            "the model defines no [pin_joint] to derive a gap from".into(),
        ));
    }
    let mut nodes: Vec<usize> = Vec::new();
    for &ci in &model.pin_joint {
        let c = &model.connections[ci];
        for n in [c.a, c.b] {
            if !nodes.contains(&n) {
                nodes.push(n);
            }
        }
    }
    let opts = SimOptions {
        fs,
        integrator: IntegratorKind::Exact,
        outputs: nodes.clone(),
        want_displacement: true,
        drive: kind,
        ..SimOptions::default()
    };
    super::plant::validate(model, &opts)?;
    let eom = Eom::new(model, &opts, None)?;
    let mut p = super::exact::ExactPlant::new(&eom)?;
    let mut out = super::plant::SimOutput::for_options(&opts);
    let mut peak = 0.0f64;
    use super::plant::Plant;
    for block in drive.chunks(8192) {
        out.clear();
        p.advance(block, &mut out)?;
        for &ci in &model.pin_joint {
            let c = &model.connections[ci];
            let ia = nodes.iter().position(|&n| n == c.a).expect("listed");
            let ib = nodes.iter().position(|&n| n == c.b).expect("listed");
            for (xa, xb) in out.displacement[ia].iter().zip(&out.displacement[ib]) {
                peak = peak.max((xa - xb).abs());
            }
        }
    }
    Ok(peak)
}
