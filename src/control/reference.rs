//! Transfer functions relative to a control *set*: the signal the controller equalizes when it
//! controls on several channels (issue 22 item 9), so that `frf` and `advise` on a file that
//! controls on 7 and 9 averaged show what that test would do.
//!
//! Conventions: `h_c` are the control channels' complex responses relative to one common pivot
//! (the first control channel) at a line. The analyzer combines their PSDs line by line
//! ([`Strategy`]): `Single` and `Average` → the mean of |h_c|², `Maximum` → the largest |h_c|².
//! The reference r has exactly that PSD, |r|² = the combined PSD, so |H_i| = |h_i / r| is
//! channel i's PSD relative to the controlled one, √(G_i / G_control), the quantity a test
//! engineer reads off a transfer function. A PSD has no phase: r takes the phase of the complex
//! mean of the control channels (`Average`) or of the largest one (`Maximum`), so one channel,
//! or channels moving together, give the usual phase.

use faer::c64;

use super::spec::Strategy;
use crate::frf::{ChannelNotches, Frf, FrfError, FrfSolver, NotchParams, notch::notches_of};
use crate::math;

/// The reference r of control responses `h` (relative to a common pivot) under `strategy`:
/// |r|² = mean |h_c|² (single, average) or max |h_c|² (maximum); see the module doc for the
/// phase.
pub fn combine(h: &[c64], strategy: Strategy) -> c64 {
    match h {
        [] => c64::new(f64::NAN, f64::NAN),
        [one] => *one,
        _ => match strategy {
            Strategy::Maximum => *h
                .iter()
                .max_by(|a, b| a.norm_sqr().total_cmp(&b.norm_sqr()))
                .expect("not empty"),
            Strategy::Single | Strategy::Average => {
                let n = h.len() as f64;
                let mag = (h.iter().map(|v| v.norm_sqr()).sum::<f64>() / n).sqrt();
                let mean = h.iter().fold(c64::new(0.0, 0.0), |a, v| a + v) / n;
                let unit = if math::norm(mean) > 0.0 {
                    mean / math::norm(mean)
                } else {
                    c64::new(1.0, 0.0)
                };
                unit * mag
            }
        },
    }
}

/// The label of a control set: `8`, `7+9 averaged`, `7+9 maximum`.
pub fn label(controls: &[String], strategy: Strategy) -> String {
    let joined = controls.join("+");
    match (controls.len(), strategy) {
        (0 | 1, _) => joined,
        (_, Strategy::Maximum) => format!("{joined} maximum"),
        (_, _) => format!("{joined} averaged"),
    }
}

/// The transfer functions of every node relative to the control set `controls` under
/// `strategy`: computed relative to the first control channel, then divided by the combined
/// reference line by line (drive demand and shaker force per unit of the reference likewise;
/// the control response is the reference's per unit base acceleration). `Frf::control` is the
/// set's [`label`]; `Frf::control_node` the first channel's node.
///
/// # Errors
/// Unknown channels and the solver's errors.
pub fn transfer_functions(
    solver: &FrfSolver,
    controls: &[String],
    strategy: Strategy,
    freqs_hz: &[f64],
) -> Result<Frf, FrfError> {
    let first = controls.first().ok_or_else(|| FrfError::UnknownChannel {
        name: String::new(),
        known: String::new(),
    })?;
    let mut frf = solver.transfer_functions(first, freqs_hz)?;
    if controls.len() == 1 {
        return Ok(frf);
    }
    let nodes: Vec<usize> = controls
        .iter()
        .map(|c| solver.channel_node(c))
        .collect::<Result<_, _>>()?;
    rereference(&mut frf, &nodes, controls, strategy);
    Ok(frf)
}

/// Divide `frf` (relative to its first control channel) by the combined reference of the
/// control set whose channels are the "nodes" `nodes` of `frf`, line by line: every node, the
/// drive demand and the shaker force per unit of the reference; the control response is the
/// reference's. Labels the set.
fn rereference(frf: &mut Frf, nodes: &[usize], controls: &[String], strategy: Strategy) {
    let mut h = vec![c64::new(0.0, 0.0); nodes.len()];
    for i in 0..frf.frequency_hz.len() {
        for (hc, &n) in h.iter_mut().zip(nodes) {
            *hc = frf.nodes[n].h[i];
        }
        let r = combine(&h, strategy);
        for nd in &mut frf.nodes {
            nd.h[i] /= r;
        }
        frf.drive_demand[i] /= r;
        frf.shaker_force[i] /= r;
        frf.control_response[i] *= r;
    }
    frf.control = label(controls, strategy);
}

/// The notches of every channel of `frf` (made by [`transfer_functions`] for the same set),
/// refined on the exact |h_p / r| as [`crate::frf::notches`] does on h_p / h_c; a channel that
/// is the only control channel has none.
///
/// # Errors
/// The solver's errors.
pub fn notches(
    solver: &FrfSolver,
    frf: &Frf,
    controls: &[String],
    strategy: Strategy,
    params: &NotchParams,
) -> Result<Vec<ChannelNotches>, FrfError> {
    let nodes: Vec<usize> = controls
        .iter()
        .map(|c| solver.channel_node(c))
        .collect::<Result<_, _>>()?;
    let mut buf = vec![c64::new(0.0, 0.0); solver.n_nodes()];
    let mut h = vec![c64::new(0.0, 0.0); nodes.len()];
    frf.channels()
        .map(|(name, ch)| {
            let p = ch.node;
            let notches = if nodes == [p] {
                vec![]
            } else {
                let m: Vec<f64> = ch.h.iter().map(|v| math::norm(*v)).collect();
                let mag = |x: f64| {
                    // One solve at x: buf holds every node's response, h_c = buf[n] / buf[c].
                    let c = nodes[0];
                    let hp = solver.ratio_at(x, p, c, &mut buf)?;
                    for (hc, &n) in h.iter_mut().zip(&nodes) {
                        *hc = buf[n] / buf[c];
                    }
                    Ok(math::norm(hp / combine(&h, strategy)))
                };
                notches_of(&frf.frequency_hz, &m, mag, params)?
            };
            Ok(ChannelNotches {
                channel: name.to_string(),
                notches,
            })
        })
        .collect()
}

/// Transfer functions of an assembly relative to a control set, with their notches and the
/// method that computed them ([`assembly_transfer`]).
#[derive(Debug, Clone)]
pub struct AssemblyTransfer {
    /// Every channel relative to the set (on the lumped model every node; on the hybrid the
    /// "nodes" are the channels, node index = channel index).
    pub frf: Frf,
    /// The channels' notches.
    pub notches: Vec<ChannelNotches>,
    /// How: `modal` or `direct` (the node model's [`FrfSolver`]), or the reduced system's
    /// direct solve per line.
    pub method: &'static str,
}

/// The transfer functions of every channel of `asm` relative to the control set `controls`
/// under `strategy` on `lines`, and their notches: on the node model by [`FrfSolver`] (its
/// fast path), on any other assembly by a direct solve per line of its channel system
/// ([`crate::frf::hybrid::channel_transfer`]), the set combined as [`transfer_functions`] and
/// [`notches`] do.
///
/// # Errors
/// Unknown channels, an empty set, the solvers' errors.
pub fn assembly_transfer(
    asm: &crate::model::Assembly,
    controls: &[String],
    strategy: Strategy,
    lines: &[f64],
    params: &NotchParams,
) -> Result<AssemblyTransfer, FrfError> {
    let first = controls.first().ok_or_else(|| FrfError::UnknownChannel {
        name: String::new(),
        known: asm.channel_names().join(", "),
    })?;
    if let Some(model) = asm.as_lumped() {
        let solver = FrfSolver::new(model)?;
        let (frf, notches) = if controls.len() == 1 {
            let frf = solver.transfer_functions(first, lines)?;
            let n = crate::frf::notches(&solver, &frf, params)?;
            (frf, n)
        } else {
            let frf = transfer_functions(&solver, controls, strategy, lines)?;
            let n = notches(&solver, &frf, controls, strategy, params)?;
            (frf, n)
        };
        let method = match solver.method() {
            crate::frf::Method::Modal => "modal",
            crate::frf::Method::Direct => "direct",
        };
        return Ok(AssemblyTransfer {
            frf,
            notches,
            method,
        });
    }
    let method = "hybrid, reduced table (direct solve per line)";
    let (mut frf, notches1) = crate::frf::hybrid::channel_transfer(asm, first, lines, params)?;
    if controls.len() == 1 {
        return Ok(AssemblyTransfer {
            frf,
            notches: notches1,
            method,
        });
    }
    // Several control channels: relative to the first, then divided by the combined
    // reference line by line; the notches refined on |h_p / r| by the direct solve.
    let idx: Vec<usize> = controls
        .iter()
        .map(|c| {
            asm.channel_index(c)
                .ok_or_else(|| FrfError::UnknownChannel {
                    name: c.clone(),
                    known: asm.channel_names().join(", "),
                })
        })
        .collect::<Result<_, _>>()?;
    rereference(&mut frf, &idx, controls, strategy);
    let (sys, channels) = asm
        .channel_system(crate::model::DriveKind::Acceleration)
        .map_err(|e| FrfError::Singular {
            frequency_hz: 0.0,
            node: format!("the table (reduction: {e})"),
            pivot: 0.0,
        })?;
    let plan = crate::frf::hybrid::HybridFrf::for_channels(sys, channels);
    let notches = frf
        .channels()
        .map(|(name, ch)| {
            let p = ch.node;
            let notches = if idx == [p] {
                vec![]
            } else {
                let m: Vec<f64> = ch.h.iter().map(|v| math::norm(*v)).collect();
                let mag = |x: f64| {
                    let a = plan.channel_accels(x)?;
                    let c = a[idx[0]];
                    let hc: Vec<c64> = idx.iter().map(|&n| a[n] / c).collect();
                    Ok(math::norm(a[p] / c / combine(&hc, strategy)))
                };
                notches_of(&frf.frequency_hz, &m, mag, params)?
            };
            Ok(ChannelNotches {
                channel: name.to_string(),
                notches,
            })
        })
        .collect::<Result<_, FrfError>>()?;
    Ok(AssemblyTransfer {
        frf,
        notches,
        method,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combine_has_the_analyzers_psd() {
        let h = [c64::new(1.0, 0.0), c64::new(0.0, 2.0), c64::new(-0.5, 0.5)];
        let avg = combine(&h, Strategy::Average);
        let mean_psd = h.iter().map(|v| v.norm_sqr()).sum::<f64>() / 3.0;
        assert!((avg.norm_sqr() - mean_psd).abs() < 1e-15);
        let mean = (h[0] + h[1] + h[2]) / 3.0;
        assert!((math::arg(avg) - math::arg(mean)).abs() < 1e-15);
        let max = combine(&h, Strategy::Maximum);
        assert_eq!(max, h[1]);
        assert_eq!(combine(&h[..1], Strategy::Average), h[0]);
    }
}
