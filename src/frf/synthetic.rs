//! Synthetic drive-referenced data for tests, benchmarks and examples: the FRFs of a model's
//! channels per unit acceleration of its driven nodes (the base-driven model of
//! [`crate::frf`]; its poles are the fixed-base modes, see [`crate::modal::driven`]), and
//! proportional complex noise.
//!
//! # Conventions
//!
//! * Reference label: the first driven node's name (the armature, `A` in the default); channels
//!   at driven nodes (H ≡ 1) are left out. Response kind: acceleration.
//! * Noise at level p: H_k ← H_k (1 + p (g₁ + i g₂)/√2) with g₁, g₂ independent standard normal
//!   (Box–Muller on a seeded ChaCha20 stream): complex noise whose RMS is p·|H_k| at every line.

use faer::c64;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;

use super::error::FrfError;
use super::solve::FrfSolver;
use crate::math;
use crate::modal::ident::{FrfChannel, FrfData, ResponseKind};
use crate::model::Model;

/// Drive-referenced FRFs of every channel of `model` not at a driven node, at `freqs_hz`.
///
/// # Errors
/// As [`FrfSolver::new`] and [`FrfSolver::try_node_response_into`].
pub fn drive_referenced(model: &Model, freqs_hz: &[f64]) -> Result<FrfData, FrfError> {
    let solver = FrfSolver::new(model)?;
    let reference = model.nodes[model.driven[0]].name.clone();
    let chans: Vec<(String, usize)> = model
        .channels
        .iter()
        .filter(|c| !model.driven.contains(&c.node))
        .map(|c| (c.name.clone(), c.node))
        .collect();
    let mut h = vec![Vec::with_capacity(freqs_hz.len()); chans.len()];
    let mut x = vec![c64::new(0.0, 0.0); model.n()];
    for &f in freqs_hz {
        solver.try_node_response_into(f, &mut x)?;
        for (hc, (_, node)) in h.iter_mut().zip(&chans) {
            hc.push(x[*node]);
        }
    }
    Ok(FrfData {
        frequency_hz: freqs_hz.to_vec(),
        channels: chans
            .into_iter()
            .zip(h)
            .map(|((name, _), h)| FrfChannel {
                response: name,
                reference: reference.clone(),
                h,
            })
            .collect(),
        response: ResponseKind::Acceleration,
    })
}

/// Add proportional complex noise of level `p` (0.01 = 1 %) with seed `seed`.
pub fn add_noise(data: &mut FrfData, p: f64, seed: u64) {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut normal = move || {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * math::ln(u1)).sqrt() * math::cos(2.0 * std::f64::consts::PI * u2)
    };
    let k = p / std::f64::consts::SQRT_2;
    for c in &mut data.channels {
        for h in &mut c.h {
            let e = c64::new(normal() * k, normal() * k);
            *h += *h * e;
        }
    }
}
