//! The stabilization diagram over model orders and the automatic selection of stable poles.
//!
//! # Criteria
//!
//! The orders are 2, 4, …, up to the highest (even orders: one more pole pair per step). At each
//! order only physical poles count: 0 < ζ ≤ [`StabilityCriteria::max_damping`] and the natural
//! frequency inside the band. Each is compared with the nearest-frequency physical pole of the
//! previous order:
//! * frequency stable when |Δf|/f ≤ [`StabilityCriteria::frequency_tol`] (default 1 %);
//! * damping stable when also |Δζ|/ζ ≤ [`StabilityCriteria::damping_tol`] (default 5 %);
//! * shape stable when also MAC(residues, previous residues) ≥ [`StabilityCriteria::mac_min`]
//!   (default 0.98);
//!
//! a pole stable in all three is [`PoleStatus::Stable`].
//!
//! # Selection
//!
//! The poles of all orders whose frequency and shape are stable ([`PoleStatus::Stable`] and
//! [`PoleStatus::Shape`]: the damping ratio is the least stable estimate, and a mode partly
//! outside the band keeps a wandering damping) are grouped by frequency: sorted, a pole joins the current
//! group when it lies within [`StabilityCriteria::frequency_tol`] of the group's first pole.
//! A group is a mode when it holds such poles from at least
//! [`StabilityCriteria::min_orders`] distinct orders (default: the larger of 3 and a quarter of
//! the orders computed). The mode's pole is the group member whose frequency is the group's
//! median (a pole one order actually estimated, not an average).

use super::data::{IdentError, mac};
use super::lscf::{Lscf, LscfPole};

/// Stability tolerances and the selection rule.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityCriteria {
    /// Relative frequency change for a stable frequency. Default 0.01.
    pub frequency_tol: f64,
    /// Relative damping-ratio change for a stable damping. Default 0.05.
    pub damping_tol: f64,
    /// Least MAC with the previous order's shape for a stable shape. Default 0.98.
    pub mac_min: f64,
    /// Largest damping ratio of a physical pole. Default 0.2.
    pub max_damping: f64,
    /// Distinct orders a group of stable poles needs to become a mode; `None`: the larger of 3
    /// and a quarter of the orders computed. Default `None`.
    pub min_orders: Option<usize>,
}

impl Default for StabilityCriteria {
    fn default() -> Self {
        StabilityCriteria {
            frequency_tol: 0.01,
            damping_tol: 0.05,
            mac_min: 0.98,
            max_damping: 0.2,
            min_orders: None,
        }
    }
}

/// How a pole compares with the previous order (the diagram's symbols).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoleStatus {
    /// No match at the previous order ("o").
    New,
    /// Frequency stable only ("f").
    Frequency,
    /// Frequency and damping stable ("d").
    Damping,
    /// Frequency and shape stable, damping not ("v").
    Shape,
    /// Frequency, damping and shape stable ("s").
    Stable,
}

impl PoleStatus {
    /// The one-letter symbol of the diagram.
    pub fn symbol(self) -> char {
        match self {
            PoleStatus::New => 'o',
            PoleStatus::Frequency => 'f',
            PoleStatus::Damping => 'd',
            PoleStatus::Shape => 'v',
            PoleStatus::Stable => 's',
        }
    }
}

/// A physical pole at one order with its status.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilizedPole {
    /// The pole and its approximate residues.
    pub pole: LscfPole,
    /// Its status against the previous order.
    pub status: PoleStatus,
}

/// The physical poles of one order.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilizationOrder {
    /// The model order (degree of the denominator).
    pub order: usize,
    /// Physical poles, ascending frequency.
    pub poles: Vec<StabilizedPole>,
}

/// The stabilization diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct Stabilization {
    /// Band used, Hz.
    pub band_hz: (f64, f64),
    /// One entry per order, ascending.
    pub orders: Vec<StabilizationOrder>,
    /// The criteria used.
    pub criteria: StabilityCriteria,
}

/// The stabilization diagram of a plan for even orders 2..=`lscf.max_order()`.
///
/// # Errors
/// As [`Lscf::poles`].
pub fn stabilization(
    lscf: &Lscf,
    criteria: &StabilityCriteria,
) -> Result<Stabilization, IdentError> {
    let (lo, hi) = lscf.band_hz;
    let mut orders: Vec<StabilizationOrder> = vec![];
    let mut order = 2;
    while order <= lscf.max_order() {
        let poles: Vec<LscfPole> = lscf
            .poles(order)?
            .into_iter()
            .filter(|p| {
                p.damping_ratio > 0.0
                    && p.damping_ratio <= criteria.max_damping
                    && p.frequency_hz >= lo
                    && p.frequency_hz <= hi
            })
            .collect();
        let prev = orders.last().map(|o| o.poles.as_slice()).unwrap_or(&[]);
        let poles = poles
            .into_iter()
            .map(|p| {
                let status = status(&p, prev, criteria);
                StabilizedPole { pole: p, status }
            })
            .collect();
        orders.push(StabilizationOrder { order, poles });
        order += 2;
    }
    Ok(Stabilization {
        band_hz: lscf.band_hz,
        orders,
        criteria: criteria.clone(),
    })
}

fn status(p: &LscfPole, prev: &[StabilizedPole], c: &StabilityCriteria) -> PoleStatus {
    let Some(q) = prev.iter().map(|q| &q.pole).min_by(|a, b| {
        (a.frequency_hz - p.frequency_hz)
            .abs()
            .total_cmp(&(b.frequency_hz - p.frequency_hz).abs())
    }) else {
        return PoleStatus::New;
    };
    if (q.frequency_hz - p.frequency_hz).abs() > c.frequency_tol * p.frequency_hz {
        return PoleStatus::New;
    }
    let damp = (q.damping_ratio - p.damping_ratio).abs() <= c.damping_tol * p.damping_ratio;
    let shape = mac(&p.residues, &q.residues) >= c.mac_min;
    match (damp, shape) {
        (true, true) => PoleStatus::Stable,
        (true, false) => PoleStatus::Damping,
        (false, true) => PoleStatus::Shape,
        (false, false) => PoleStatus::Frequency,
    }
}

/// Select the modes of a diagram (see the module doc): one pole per mode, ascending frequency,
/// with the number of orders at which its group was stable.
pub fn select_poles(diagram: &Stabilization) -> Vec<(LscfPole, usize)> {
    let c = &diagram.criteria;
    let need = c
        .min_orders
        .unwrap_or_else(|| 3.max(diagram.orders.len().div_ceil(4)));
    let mut stable: Vec<(usize, &LscfPole)> = diagram
        .orders
        .iter()
        .flat_map(|o| {
            o.poles
                .iter()
                .filter(|p| matches!(p.status, PoleStatus::Stable | PoleStatus::Shape))
                .map(move |p| (o.order, &p.pole))
        })
        .collect();
    stable.sort_by(|a, b| a.1.frequency_hz.total_cmp(&b.1.frequency_hz));
    let mut out = vec![];
    let mut i = 0;
    while i < stable.len() {
        let f0 = stable[i].1.frequency_hz;
        let mut j = i + 1;
        while j < stable.len() && stable[j].1.frequency_hz - f0 <= c.frequency_tol * f0 {
            j += 1;
        }
        let group = &stable[i..j];
        let mut ords: Vec<usize> = group.iter().map(|g| g.0).collect();
        ords.sort_unstable();
        ords.dedup();
        if ords.len() >= need {
            let pick = group[group.len() / 2].1.clone();
            out.push((pick, ords.len()));
        }
        i = j;
    }
    out
}
