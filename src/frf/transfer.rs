//! Transfer functions relative to the control channel on a frequency grid, with the drive demand
//! and the shaker force.

use super::error::FrfError;
use super::solve::FrfSolver;
use crate::math;
use crate::model::Model;
use faer::c64;

/// A frequency band with a uniform line spacing, Hz. The grid is `start_hz + k·df_hz` for every
/// k with the line ≤ `stop_hz` (so `10:2000` at 1 Hz has 1991 lines).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Lowest line, Hz. Default 10 Hz (Table 4.4).
    pub start_hz: f64,
    /// Highest line, Hz. Default 2000 Hz (Table 4.4).
    pub stop_hz: f64,
    /// Line spacing, Hz. Default 1 Hz.
    pub df_hz: f64,
}

impl Default for Band {
    fn default() -> Self {
        Band {
            start_hz: 10.0,
            stop_hz: 2000.0,
            df_hz: 1.0,
        }
    }
}

impl Band {
    /// Most lines a band may have (a guard against a mistyped df).
    pub const MAX_LINES: usize = 10_000_000;

    /// Check the band: 0 < start < stop < ∞, 0 < df < ∞, at most [`Band::MAX_LINES`] lines.
    ///
    /// # Errors
    /// [`FrfError::BadBand`] naming what is wrong.
    pub fn validate(&self) -> Result<(), FrfError> {
        let bad = |reason: String| Err(FrfError::BadBand { reason });
        let Band {
            start_hz: a,
            stop_hz: b,
            df_hz: df,
        } = *self;
        if !(a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0) {
            return bad(format!(
                "{a}:{b} Hz: both ends must be finite and above 0 Hz"
            ));
        }
        if b <= a {
            return bad(format!(
                "{a}:{b} Hz: the band is reversed or empty (start must be below stop)"
            ));
        }
        if !(df.is_finite() && df > 0.0) {
            return bad(format!("df {df} Hz: the line spacing must be above 0 Hz"));
        }
        if (b - a) / df >= Self::MAX_LINES as f64 {
            return bad(format!(
                "{a}:{b} Hz at {df} Hz is more than {} lines",
                Self::MAX_LINES
            ));
        }
        Ok(())
    }

    /// The frequency lines, Hz.
    ///
    /// # Errors
    /// As [`Band::validate`].
    pub fn lines(&self) -> Result<Vec<f64>, FrfError> {
        self.validate()?;
        let n = ((self.stop_hz - self.start_hz) / self.df_hz * (1.0 + 1e-12)).floor() as usize;
        Ok((0..=n)
            .map(|k| self.start_hz + k as f64 * self.df_hz)
            .collect())
    }
}

/// One transfer function H_p(f) = Ẍ_p / Ẍ_c.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChannelFrf {
    /// Channel (or node) label.
    pub name: String,
    /// Node index in the model.
    pub node: usize,
    /// Complex H at every line of [`Frf::frequency_hz`].
    pub h: Vec<c64>,
}

impl ChannelFrf {
    /// |H| at every line.
    pub fn magnitude(&self) -> Vec<f64> {
        self.h.iter().map(|v| math::norm(*v)).collect()
    }
    /// Phase of H in degrees, (−180, 180], at every line.
    pub fn phase_deg(&self) -> Vec<f64> {
        self.h.iter().map(|v| phase_deg(*v)).collect()
    }
}

/// Phase in degrees in (−180, 180].
pub fn phase_deg(v: c64) -> f64 {
    let p = math::arg(v).to_degrees();
    if p <= -180.0 { p + 360.0 } else { p }
}

/// Transfer functions of a model relative to its control channel on a grid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frf {
    /// Control channel label.
    pub control: String,
    /// Node index of the control channel.
    pub control_node: usize,
    /// The lines, Hz.
    pub frequency_hz: Vec<f64>,
    /// H of every node relative to the control channel (labels are node names), model order.
    pub nodes: Vec<ChannelFrf>,
    /// The channels, model order: label and node index into [`Frf::nodes`].
    pub channel_nodes: Vec<(String, usize)>,
    /// Ẍ_c per unit base acceleration at every line (the uncontrolled response of the control
    /// point; its peaks are the fixed-base resonances).
    pub control_response: Vec<c64>,
    /// Drive demand Ẍ_A / Ẍ_c = 1 / Ẍ_c at every line.
    pub drive_demand: Vec<c64>,
    /// Shaker force per unit control acceleration, N per m/s² (kg), at every line.
    pub shaker_force: Vec<c64>,
}

impl Frf {
    /// A channel's transfer function by channel label (the result is its node's entry of
    /// [`Frf::nodes`]).
    pub fn channel(&self, name: &str) -> Option<&ChannelFrf> {
        self.channel_nodes
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, i)| &self.nodes[i])
    }

    /// Every channel in model order: (channel label, its transfer function).
    pub fn channels(&self) -> impl Iterator<Item = (&str, &ChannelFrf)> {
        self.channel_nodes
            .iter()
            .map(|(n, i)| (n.as_str(), &self.nodes[*i]))
    }

    /// Channel labels in model order.
    pub fn channel_names(&self) -> Vec<String> {
        self.channel_nodes.iter().map(|(n, _)| n.clone()).collect()
    }
}

impl FrfSolver {
    /// Transfer functions relative to channel `control` at the lines `freqs_hz`.
    ///
    /// # Errors
    /// [`FrfError::UnknownChannel`]; [`FrfError::Singular`] (direct method only);
    /// [`FrfError::ControlAtRest`] when the control point does not move at a line.
    pub fn transfer_functions(&self, control: &str, freqs_hz: &[f64]) -> Result<Frf, FrfError> {
        let mut out = Frf::default();
        self.transfer_functions_into(control, freqs_hz, &mut out)?;
        Ok(out)
    }

    /// As [`FrfSolver::transfer_functions`], into a caller-owned [`Frf`] whose allocations are
    /// reused (the hot path for controllers and studies that sweep many times). On error `out`
    /// holds a partial result.
    ///
    /// # Errors
    /// As [`FrfSolver::transfer_functions`].
    pub fn transfer_functions_into(
        &self,
        control: &str,
        freqs_hz: &[f64],
        out: &mut Frf,
    ) -> Result<(), FrfError> {
        let cnode = self.channel_node(control)?;
        let n = self.n_nodes();
        let nl = freqs_hz.len();
        out.control.clear();
        out.control.push_str(control);
        out.control_node = cnode;
        out.frequency_hz.clear();
        out.frequency_hz.extend_from_slice(freqs_hz);
        out.nodes.truncate(n);
        for (i, name) in self.names.iter().enumerate() {
            if i == out.nodes.len() {
                out.nodes.push(ChannelFrf::default());
            }
            let nd = &mut out.nodes[i];
            nd.name.clear();
            nd.name.push_str(name);
            nd.node = i;
            nd.h.clear();
            nd.h.reserve(nl);
        }
        if out.channel_nodes != self.channels {
            out.channel_nodes.clone_from(&self.channels);
        }
        for v in [
            &mut out.control_response,
            &mut out.drive_demand,
            &mut out.shaker_force,
        ] {
            v.clear();
            v.reserve(nl);
        }
        let mut x = vec![c64::new(0.0, 0.0); n];
        for &f in freqs_hz {
            self.try_node_response_into(f, &mut x)?;
            let xc = x[cnode];
            let scale2 = x.iter().map(|v| v.norm_sqr()).fold(0.0_f64, f64::max);
            if !xc.is_finite() || xc.norm_sqr() <= 1e-28 * scale2 {
                return Err(FrfError::ControlAtRest {
                    channel: control.to_string(),
                    frequency_hz: f,
                });
            }
            let inv = xc.inv();
            for (nd, v) in out.nodes.iter_mut().zip(&x) {
                nd.h.push(v * inv);
            }
            out.control_response.push(xc);
            out.drive_demand.push(inv);
            out.shaker_force.push(self.force_of(&x) * inv);
        }
        Ok(())
    }

    /// Node index of a channel.
    ///
    /// # Errors
    /// [`FrfError::UnknownChannel`].
    pub fn channel_node(&self, name: &str) -> Result<usize, FrfError> {
        self.channels
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, i)| *i)
            .ok_or_else(|| FrfError::unknown_channel(name, &self.channels))
    }

    /// |H_p(f)| = |Ẍ_p / Ẍ_c| at one frequency, for node indices `p` and `c` (exact, used to
    /// refine notches).
    ///
    /// # Errors
    /// As [`FrfSolver::try_node_response_into`].
    pub fn ratio_at(
        &self,
        f_hz: f64,
        p: usize,
        c: usize,
        buf: &mut [c64],
    ) -> Result<c64, FrfError> {
        self.try_node_response_into(f_hz, buf)?;
        Ok(buf[p] / buf[c])
    }
}

/// Build a solver for `model` and compute the transfer functions relative to `control` at
/// `freqs_hz`. To evaluate many grids or variants of one model, keep a [`FrfSolver`].
///
/// ```
/// use slipsim::{frf::{transfer_functions, Band}, model::Model};
/// let model = Model::los_alamos();
/// let lines = Band::default().lines().unwrap();
/// let frf = transfer_functions(&model, "8", &lines).unwrap();
/// let h8 = frf.channel("8").unwrap();
/// assert!(h8.h.iter().all(|v| (v.norm() - 1.0).abs() < 1e-12));
/// ```
///
/// # Errors
/// As [`FrfSolver::new`] and [`FrfSolver::transfer_functions`].
pub fn transfer_functions(model: &Model, control: &str, freqs_hz: &[f64]) -> Result<Frf, FrfError> {
    FrfSolver::new(model)?.transfer_functions(control, freqs_hz)
}
