//! Model updating from identified modes: choose parameters (scale factors on the springs or the
//! dampers of connection groups) and minimize weighted frequency, damping and MAC residuals
//! between the identified modes and the model's, by Levenberg–Marquardt on finite-difference
//! sensitivities with bounds.
//!
//! # Conventions
//!
//! * **Targets** are modes identified from drive-referenced FRFs ([`crate::modal::ident`]):
//!   natural frequency (Hz), damping ratio and the residue vector over the FRFs' responses
//!   (labels of model channels or nodes). The model's modes are the complex modes of the
//!   base-driven system ([`crate::modal::driven`]): the poles of FRFs referenced to the drive
//!   acceleration, with residues at the same responses, so the two compare directly.
//! * **Parameters** multiply the stiffness `k` (or the damping `c`) of every connection of a
//!   group by one factor p, the value before updating being p = 1. Groups
//!   ([`parse_param`]): `pin` (the file's `[pin_joint]`), `all` (every listed connection),
//!   `within:N1,N2,…` (connections with both ends in the node set), or an explicit list
//!   `N1-N2+N3-N4…`. Bounds on p default to [0.2, 5].
//! * **Pairing.** Each target is paired, at every evaluation, with the excited model mode of
//!   largest MAC among those within 20 % in frequency (no pair: the target is reported unpaired
//!   and its residuals are 1).
//! * **Residuals** per pair: w_f (f_model − f)/f, w_ζ (ζ_model − ζ)/ζ and w_MAC (1 − MAC), with
//!   weights [`Weights`] (default 1, 0.1, 1: the damping ratio of a measured mode is known to a
//!   few per cent, its frequency to a few hundredths).
//! * **Solver.** The unknowns are ln p (so that scale factors are symmetric), projected onto the
//!   bounds after every step. Sensitivities are forward differences with a step of 1e-4 in ln p.
//!   Iterations stop when a step changes no ln p by more than 1e-7 or lowers the cost by less
//!   than 1e-12 (relative), or after [`UpdateSettings::max_iterations`].
//! * **Sensitivities reported** at the solution: the elasticity ∂ln f_r/∂ln p_j and
//!   ∂ln ζ_r/∂ln p_j of every paired mode (dimensionless: % change per % change).

use faer::c64;

use crate::math;
use crate::modal::driven::{DrivenError, DrivenModes, driven_modes};
use crate::modal::ident::mac;
use crate::model::{ConnectionKind, Model};

/// What a parameter scales.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamKind {
    /// The springs `k`.
    Stiffness,
    /// The dampers `c`.
    Damping,
}

/// One updating parameter: a scale factor on a group of connections.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct UpdateParam {
    /// The spec it came from, e.g. `k:pin`.
    pub label: String,
    /// What it scales.
    pub kind: ParamKind,
    /// Indices into the model's connections.
    pub connections: Vec<usize>,
    /// Bounds on the factor (lower, upper), 0 < lower ≤ 1 ≤ upper.
    pub bounds: (f64, f64),
}

/// A target mode (identified).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Residues (or any shape) over [`Targets::responses`].
    pub shape: Vec<c64>,
}

/// The identified modes to update to.
#[derive(Debug, Clone, PartialEq)]
pub struct Targets {
    /// Response labels of the shape entries (model channels or nodes).
    pub responses: Vec<String>,
    /// The modes.
    pub modes: Vec<TargetMode>,
}

/// Residual weights.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Weights {
    /// Relative frequency residual. Default 1.
    pub frequency: f64,
    /// Relative damping-ratio residual. Default 0.1.
    pub damping: f64,
    /// 1 − MAC. Default 1.
    pub mac: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            frequency: 1.0,
            damping: 0.1,
            mac: 1.0,
        }
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateSettings {
    /// Residual weights.
    pub weights: Weights,
    /// Most Levenberg–Marquardt iterations. Default 40.
    pub max_iterations: usize,
}

impl Default for UpdateSettings {
    fn default() -> Self {
        UpdateSettings {
            weights: Weights::default(),
            max_iterations: 40,
        }
    }
}

/// One row of the correlation table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Pair {
    /// Target index (1-based in reports; 0-based here).
    pub target: usize,
    /// Target frequency, Hz.
    pub frequency_hz: f64,
    /// Target damping ratio.
    pub damping_ratio: f64,
    /// The paired model mode's frequency, Hz (`None`: unpaired).
    pub model_frequency_hz: Option<f64>,
    /// The paired model mode's damping ratio.
    pub model_damping_ratio: Option<f64>,
    /// MAC of the pair (0 unpaired).
    pub mac: f64,
}

/// Errors of updating.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UpdateError {
    /// A parameter spec that does not parse or names nothing.
    #[error("parameter `{spec}`: {reason}")]
    BadParam {
        /// The spec.
        spec: String,
        /// Why.
        reason: String,
    },
    /// A target response that is not a node of the model.
    #[error("response `{0}` of the identified modes is not a node of the model")]
    UnknownResponse(String),
    /// No targets or no parameters.
    #[error("nothing to update: {0}")]
    Nothing(String),
    /// The model's complex modes failed.
    #[error(transparent)]
    Driven(#[from] DrivenError),
}

/// Parse a parameter spec `k:GROUP[@LO..HI]` or `c:GROUP[@LO..HI]` against `model` (see the
/// module doc for the groups).
///
/// # Errors
/// [`UpdateError::BadParam`] naming the problem.
pub fn parse_param(spec: &str, model: &Model) -> Result<UpdateParam, UpdateError> {
    let bad = |reason: String| UpdateError::BadParam {
        spec: spec.to_string(),
        reason,
    };
    let (body, bounds) = match spec.split_once('@') {
        Some((b, r)) => {
            let (lo, hi) = r
                .split_once("..")
                .ok_or_else(|| bad(format!("bounds `{r}`: expected LO..HI, e.g. 0.5..2")))?;
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("bound `{s}` is not a number")))
            };
            let (lo, hi) = (num(lo)?, num(hi)?);
            if !(lo > 0.0 && lo <= 1.0 && hi >= 1.0) {
                return Err(bad(format!(
                    "bounds {lo}..{hi}: need 0 < LO ≤ 1 ≤ HI (factors on today's values)"
                )));
            }
            (b, (lo, hi))
        }
        None => (spec, (0.2, 5.0)),
    };
    let (kind, group) = match body.split_once(':') {
        Some(("k", g)) => (ParamKind::Stiffness, g),
        Some(("c", g)) => (ParamKind::Damping, g),
        _ => {
            return Err(bad(
                "expected k:GROUP or c:GROUP (GROUP: pin, all, within:N1,N2,…, or N1-N2+N3-N4)"
                    .into(),
            ));
        }
    };
    let listed: Vec<usize> = (0..model.connections.len())
        .filter(|&i| model.connections[i].kind == ConnectionKind::Listed)
        .collect();
    let node = |n: &str| {
        model
            .node_index(n.trim())
            .ok_or_else(|| bad(format!("unknown node `{}`", n.trim())))
    };
    let connections: Vec<usize> = if group == "pin" {
        if model.pin_joint.is_empty() {
            return Err(bad("the file defines no [pin_joint] group".into()));
        }
        model.pin_joint.clone()
    } else if group == "all" {
        listed
    } else if let Some(set) = group.strip_prefix("within:") {
        let nodes = set.split(',').map(node).collect::<Result<Vec<_>, _>>()?;
        listed
            .into_iter()
            .filter(|&i| {
                let c = &model.connections[i];
                nodes.contains(&c.a) && nodes.contains(&c.b)
            })
            .collect()
    } else {
        let mut out = vec![];
        for pair in group.split('+') {
            let (a, b) = pair
                .split_once('-')
                .ok_or_else(|| bad(format!("`{pair}`: expected N1-N2")))?;
            let (a, b) = (node(a)?, node(b)?);
            let i = (0..model.connections.len())
                .find(|&i| {
                    let c = &model.connections[i];
                    (c.a == a && c.b == b) || (c.a == b && c.b == a)
                })
                .ok_or_else(|| bad(format!("no connection between the nodes of `{pair}`")))?;
            out.push(i);
        }
        out
    };
    let has_value = |i: &usize| match kind {
        ParamKind::Stiffness => model.connections[*i].k != 0.0,
        ParamKind::Damping => model.connections[*i].c != 0.0,
    };
    if !connections.iter().any(has_value) {
        return Err(bad(format!(
            "the group has no connection with a nonzero {}",
            if kind == ParamKind::Stiffness {
                "k"
            } else {
                "c"
            }
        )));
    }
    Ok(UpdateParam {
        label: spec.to_string(),
        kind,
        connections,
        bounds,
    })
}

/// `base` with the factors applied.
pub fn apply(base: &Model, params: &[UpdateParam], factors: &[f64]) -> Model {
    let mut m = base.clone();
    for (p, &f) in params.iter().zip(factors) {
        for &i in &p.connections {
            match p.kind {
                ParamKind::Stiffness => m.connections[i].k = base.connections[i].k * f,
                ParamKind::Damping => m.connections[i].c = base.connections[i].c * f,
            }
        }
    }
    m
}

/// Model shapes at the target responses and the pairing of every target.
fn pairs(dm: &DrivenModes, nodes: &[usize], targets: &Targets) -> Vec<(Pair, Option<usize>)> {
    targets
        .modes
        .iter()
        .enumerate()
        .map(|(t, tm)| {
            let best = dm
                .modes
                .iter()
                .enumerate()
                .filter(|(_, m)| {
                    m.excited && (m.frequency_hz - tm.frequency_hz).abs() <= 0.2 * tm.frequency_hz
                })
                .map(|(i, m)| {
                    let s: Vec<c64> = nodes.iter().map(|&n| m.residues[n]).collect();
                    (i, mac(&s, &tm.shape))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let pair = Pair {
                target: t,
                frequency_hz: tm.frequency_hz,
                damping_ratio: tm.damping_ratio,
                model_frequency_hz: best.map(|(i, _)| dm.modes[i].frequency_hz),
                model_damping_ratio: best.map(|(i, _)| dm.modes[i].damping_ratio),
                mac: best.map_or(0.0, |b| b.1),
            };
            (pair, best.map(|b| b.0))
        })
        .collect()
}

fn response_nodes(model: &Model, targets: &Targets) -> Result<Vec<usize>, UpdateError> {
    targets
        .responses
        .iter()
        .map(|r| {
            model
                .channels
                .iter()
                .find(|c| &c.name == r)
                .map(|c| c.node)
                .or_else(|| model.node_index(r))
                .ok_or_else(|| UpdateError::UnknownResponse(r.clone()))
        })
        .collect()
}

/// The correlation table of `model` against `targets`.
///
/// # Errors
/// [`UpdateError::UnknownResponse`]; [`UpdateError::Driven`].
pub fn correlate_modes(model: &Model, targets: &Targets) -> Result<Vec<Pair>, UpdateError> {
    let nodes = response_nodes(model, targets)?;
    let dm = driven_modes(model)?;
    Ok(pairs(&dm, &nodes, targets)
        .into_iter()
        .map(|p| p.0)
        .collect())
}

/// The result of [`update`].
#[derive(Debug, Clone, PartialEq)]
pub struct ModalUpdate {
    /// The parameters.
    pub params: Vec<UpdateParam>,
    /// The factors found (1 = unchanged).
    pub factors: Vec<f64>,
    /// Whether each factor ended on a bound.
    pub at_bound: Vec<bool>,
    /// Elasticities ∂ln f_r/∂ln p_j at the solution, `[target][param]` (0 for unpaired).
    pub frequency_sensitivity: Vec<Vec<f64>>,
    /// Elasticities ∂ln ζ_r/∂ln p_j at the solution.
    pub damping_sensitivity: Vec<Vec<f64>>,
    /// Correlation before updating.
    pub before: Vec<Pair>,
    /// Correlation after updating.
    pub after: Vec<Pair>,
    /// Weighted cost (sum of squared residuals) before and after.
    pub cost: (f64, f64),
    /// Iterations used.
    pub iterations: usize,
    /// The updated model.
    pub model: Model,
}

/// Residuals of a pairing.
fn residuals(p: &[(Pair, Option<usize>)], w: &Weights) -> Vec<f64> {
    let mut r = Vec::with_capacity(3 * p.len());
    for (pair, _) in p {
        match (pair.model_frequency_hz, pair.model_damping_ratio) {
            (Some(f), Some(z)) => {
                r.push(w.frequency * (f - pair.frequency_hz) / pair.frequency_hz);
                r.push(w.damping * (z - pair.damping_ratio) / pair.damping_ratio);
                r.push(w.mac * (1.0 - pair.mac));
            }
            _ => r.extend([w.frequency, w.damping, w.mac]),
        }
    }
    r
}

/// Update `base` to `targets` over `params` (see the module doc).
///
/// # Errors
/// [`UpdateError::Nothing`] without targets or parameters; as [`correlate_modes`].
pub fn update(
    base: &Model,
    params: &[UpdateParam],
    targets: &Targets,
    settings: &UpdateSettings,
) -> Result<ModalUpdate, UpdateError> {
    if params.is_empty() {
        return Err(UpdateError::Nothing("no parameters chosen".into()));
    }
    if targets.modes.is_empty() {
        return Err(UpdateError::Nothing("no identified modes".into()));
    }
    let nodes = response_nodes(base, targets)?;
    let np = params.len();
    let lo: Vec<f64> = params.iter().map(|p| math::ln(p.bounds.0)).collect();
    let hi: Vec<f64> = params.iter().map(|p| math::ln(p.bounds.1)).collect();
    let eval = |theta: &[f64]| -> Result<Vec<(Pair, Option<usize>)>, UpdateError> {
        let f: Vec<f64> = theta.iter().map(|t| math::exp(*t)).collect();
        let dm = driven_modes(&apply(base, params, &f))?;
        Ok(pairs(&dm, &nodes, targets))
    };
    let w = &settings.weights;
    let cost_of = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut theta = vec![0.0; np];
    let p0 = eval(&theta)?;
    let before: Vec<Pair> = p0.iter().map(|p| p.0.clone()).collect();
    let mut r = residuals(&p0, w);
    let mut cost = cost_of(&r);
    let cost0 = cost;
    const H: f64 = 1e-4;
    let jacobian = |theta: &[f64], r: &[f64]| -> Result<Vec<Vec<f64>>, UpdateError> {
        (0..np)
            .map(|j| {
                let mut t = theta.to_vec();
                t[j] += H;
                let rj = residuals(&eval(&t)?, w);
                Ok(rj.iter().zip(r).map(|(a, b)| (a - b) / H).collect())
            })
            .collect()
    };
    let mut mu = 1e-3;
    let mut iterations = 0;
    'outer: for _ in 0..settings.max_iterations {
        iterations += 1;
        let jac = jacobian(&theta, &r)?;
        let mut jtj = vec![vec![0.0; np]; np];
        let mut jtr = vec![0.0; np];
        for i in 0..np {
            for j in 0..np {
                jtj[i][j] = jac[i].iter().zip(&jac[j]).map(|(a, b)| a * b).sum();
            }
            jtr[i] = jac[i].iter().zip(&r).map(|(a, b)| a * b).sum();
        }
        for _ in 0..20 {
            let a = faer::Mat::<f64>::from_fn(np, np, |i, j| {
                jtj[i][j]
                    + if i == j {
                        mu * jtj[i][i].max(1e-12)
                    } else {
                        0.0
                    }
            });
            let b = faer::Mat::<f64>::from_fn(np, 1, |i, _| -jtr[i]);
            use faer::linalg::solvers::Solve;
            let d = a.partial_piv_lu().solve(&b);
            let t: Vec<f64> = (0..np)
                .map(|i| (theta[i] + d[(i, 0)]).clamp(lo[i], hi[i]))
                .collect();
            if t.iter().any(|v| !v.is_finite()) {
                mu *= 10.0;
                continue;
            }
            let rt = residuals(&eval(&t)?, w);
            let ct = cost_of(&rt);
            if ct < cost {
                let step = t
                    .iter()
                    .zip(&theta)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0_f64, f64::max);
                let gain = (cost - ct) / cost.max(1e-300);
                theta = t;
                r = rt;
                cost = ct;
                mu = (mu / 3.0).max(1e-9);
                if step < 1e-7 || gain < 1e-12 {
                    break 'outer;
                }
                continue 'outer;
            }
            mu *= 4.0;
        }
        break;
    }
    let factors: Vec<f64> = theta.iter().map(|t| math::exp(*t)).collect();
    let model = apply(base, params, &factors);
    let fin = eval(&theta)?;
    let after: Vec<Pair> = fin.iter().map(|p| p.0.clone()).collect();
    // Elasticities at the solution (central differences on the paired modes).
    let nt = targets.modes.len();
    let mut fs = vec![vec![0.0; np]; nt];
    let mut zs = vec![vec![0.0; np]; nt];
    for j in 0..np {
        let mut tp = theta.clone();
        let mut tm = theta.clone();
        tp[j] += H;
        tm[j] -= H;
        let (a, b) = (eval(&tp)?, eval(&tm)?);
        for t in 0..nt {
            if let (Some(fa), Some(fb), Some(za), Some(zb)) = (
                a[t].0.model_frequency_hz,
                b[t].0.model_frequency_hz,
                a[t].0.model_damping_ratio,
                b[t].0.model_damping_ratio,
            ) {
                fs[t][j] = (math::ln(fa) - math::ln(fb)) / (2.0 * H);
                zs[t][j] = (math::ln(za) - math::ln(zb)) / (2.0 * H);
            }
        }
    }
    Ok(ModalUpdate {
        params: params.to_vec(),
        at_bound: theta
            .iter()
            .zip(lo.iter().zip(&hi))
            .map(|(t, (l, h))| (t - l).abs() < 1e-12 || (t - h).abs() < 1e-12)
            .collect(),
        factors,
        frequency_sensitivity: fs,
        damping_sensitivity: zs,
        before,
        after,
        cost: (cost0, cost),
        iterations,
        model,
    })
}
