//! Base-driven responses of an assembly's signals: its channels, then any probes (a lumped node,
//! a site), per unit armature acceleration, with the shaker force — what the advisor evaluates
//! at every line for every placement, on either model.
//!
//! # Conventions
//!
//! - **Signals** are the assembly's channels in file order, then the probes in the order given
//!   ([`crate::model::Assembly::probe_system`]); each is an absolute x (or the channel's axis)
//!   acceleration per unit armature acceleration (m/s² per m/s², the thesis's base drive).
//! - **Force** is the net x force Σ m ẍ per unit armature acceleration, kg.
//! - **Two paths, one answer.** Where the assembly is the node model (every coordinate a
//!   lumped x translation), the signals are read from [`FrfSolver`]'s node responses (its
//!   modal fast path, the same bits the lumped commands give); otherwise from the direct
//!   solve of the system ([`SystemFrf`]). The second is the first's slow twin on the lumped
//!   model (`tests::both_paths_agree_on_the_default`).
//! - SI; frequencies in Hz.

use super::error::FrfError;
use super::solve::FrfSolver;
use super::system::{SystemFrf, observable_at};
use crate::model::system::Observable;
use crate::model::{Assembly, DriveKind, Probe, ProbeError};
use faer::c64;

/// The plan of an assembly's base-driven signals (module doc).
#[derive(Debug, Clone)]
pub struct Responder {
    signals: Vec<Observable>,
    names: Vec<String>,
    how: How,
}

#[derive(Debug, Clone)]
enum How {
    /// The node model's solver and a buffer of its node responses (one per responder, so that
    /// no line allocates).
    Nodes(Box<FrfSolver>, std::cell::RefCell<Vec<c64>>),
    System(Box<SystemFrf>),
}

/// Why a [`Responder`] could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum ResponderError {
    /// A probe or the reduction.
    #[error(transparent)]
    Probe(#[from] ProbeError),
    /// The frequency-response plan.
    #[error(transparent)]
    Frf(#[from] FrfError),
}

impl Responder {
    /// Plan the signals of `asm` (its channels, then `probes`) under the prescribed armature
    /// acceleration.
    ///
    /// # Errors
    /// An unknown probe, a failed reduction, a model [`FrfSolver::new`] refuses.
    pub fn new(asm: &Assembly, probes: &[Probe]) -> Result<Responder, ResponderError> {
        let (sys, obs) = asm.probe_system(DriveKind::Acceleration, probes)?;
        let (names, signals): (Vec<String>, Vec<Observable>) = obs.into_iter().unzip();
        let how = match asm.as_lumped() {
            Some(m) => {
                let solver = FrfSolver::new(m)?;
                let buf = vec![c64::new(0.0, 0.0); solver.n_nodes()];
                How::Nodes(Box::new(solver), std::cell::RefCell::new(buf))
            }
            None => How::System(Box::new(SystemFrf::new(sys))),
        };
        Ok(Responder {
            signals,
            names,
            how,
        })
    }

    /// The slow twin of [`Responder::new`]: the direct solve of the system on either model.
    ///
    /// # Errors
    /// As [`Responder::new`].
    pub fn direct(asm: &Assembly, probes: &[Probe]) -> Result<Responder, ResponderError> {
        let (sys, obs) = asm.probe_system(DriveKind::Acceleration, probes)?;
        let (names, signals): (Vec<String>, Vec<Observable>) = obs.into_iter().unzip();
        Ok(Responder {
            signals,
            names,
            how: How::System(Box::new(SystemFrf::new(sys))),
        })
    }

    /// Number of signals.
    pub fn len(&self) -> usize {
        self.signals.len()
    }

    /// Whether there are no signals.
    pub fn is_empty(&self) -> bool {
        self.signals.is_empty()
    }

    /// The signals' names (channels, then probes).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The signals at `f_hz` into `out` (length [`Responder::len`]); returns the shaker force
    /// per unit armature acceleration.
    ///
    /// # Errors
    /// A singular line.
    pub fn response_into(&self, f_hz: f64, out: &mut [c64]) -> Result<c64, FrfError> {
        assert_eq!(out.len(), self.len(), "response buffer length");
        match &self.how {
            How::Nodes(s, buf) => {
                let mut nodes = buf.borrow_mut();
                s.try_node_response_into(f_hz, &mut nodes)?;
                for (o, ob) in out.iter_mut().zip(&self.signals) {
                    // Node-model signals read accelerations only (`probe_system`): a weight
                    // 1 on one node gives that node's response to the bit.
                    *o = match ob.accel.split_first() {
                        Some((&(i, w), rest)) => rest
                            .iter()
                            .fold(nodes[i] * w, |a, &(j, wj)| a + nodes[j] * wj),
                        None => c64::new(0.0, 0.0),
                    };
                }
                Ok(s.force_of(&nodes))
            }
            How::System(frf) => {
                let x = frf.response(f_hz)?;
                for (o, ob) in out.iter_mut().zip(&self.signals) {
                    *o = observable_at(ob, &x, f_hz);
                }
                Ok(frf.force(&x, f_hz))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The node model's fast path against the direct solve of its system: the channels and
    /// two probes of the default at lines across the band agree to 1e-9 relative (the
    /// modal sum is validated against the direct solve to about that when planned).
    #[test]
    fn both_paths_agree_on_the_default() {
        let asm = Assembly::embedded_default();
        let probes = [Probe::Node(0), Probe::Site("5".into())];
        let fast = Responder::new(&asm, &probes).unwrap();
        let slow = Responder::direct(&asm, &probes).unwrap();
        assert_eq!(fast.len(), asm.channel_names().len() + 2);
        assert_eq!(fast.names(), slow.names());
        let n = fast.len();
        for f in [10.0, 97.3, 422.0, 801.5, 1999.0] {
            let (mut a, mut b) = (vec![c64::new(0.0, 0.0); n], vec![c64::new(0.0, 0.0); n]);
            let fa = fast.response_into(f, &mut a).unwrap();
            let fb = slow.response_into(f, &mut b).unwrap();
            let scale = b.iter().fold(0.0f64, |m, z| m.max(crate::math::norm(*z)));
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    crate::math::norm(x - y) <= 1e-9 * scale,
                    "{f} Hz, signal {}: {x} vs {y}",
                    fast.names()[k]
                );
            }
            assert!(
                crate::math::norm(fa - fb) <= 1e-9 * crate::math::norm(fb),
                "{f} Hz force {fa} vs {fb}"
            );
        }
    }

    #[test]
    fn an_unknown_probe_is_named() {
        let asm = Assembly::embedded_default();
        let e = Responder::new(&asm, &[Probe::Site("Q".into())]).unwrap_err();
        assert!(e.to_string().contains("site `Q`"), "{e}");
    }
}
