//! The errors of the frequency-response analysis.

/// Errors of the frequency-response analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrfError {
    /// A channel name that the model does not have.
    #[error("unknown channel `{name}` (known: {known})")]
    UnknownChannel {
        /// The name asked for.
        name: String,
        /// The model's channels, comma separated.
        known: String,
    },
    /// The model has no driven nodes, so nothing is prescribed.
    #[error("the model has no driven nodes: a base-driven response needs at least one")]
    NoDrivenNodes,
    /// A free node has no stiffness path to the driven nodes (K_ff is singular).
    #[error("node `{node}` is not connected by springs to the driven nodes (K_ff is singular)")]
    Unconnected {
        /// A node of the floating part.
        node: String,
    },
    /// The dynamic stiffness K + iωC − ω²M of the free DOFs is singular at a frequency.
    #[error(
        "the dynamic stiffness of the free DOFs is singular at {frequency_hz} Hz (pivot {pivot:e} at node `{node}`)"
    )]
    Singular {
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Node at which elimination broke down.
        node: String,
        /// The size of the failed pivot.
        pivot: f64,
    },
    /// The control channel does not move at a frequency, so H = Ẍ_p/Ẍ_c is undefined.
    #[error(
        "the control channel `{channel}` does not move at {frequency_hz} Hz: transfer functions relative to it are undefined"
    )]
    ControlAtRest {
        /// Control channel.
        channel: String,
        /// Frequency, Hz.
        frequency_hz: f64,
    },
    /// A frequency band or line spacing that makes no sense.
    #[error("bad frequency band: {reason}")]
    BadBand {
        /// What is wrong.
        reason: String,
    },
}

impl FrfError {
    /// Whether this is a numerical failure (a singular dynamic stiffness at a line, a control
    /// channel whose response vanished) rather than a problem of the model or the request.
    pub fn is_numerical(&self) -> bool {
        matches!(
            self,
            FrfError::Singular { .. } | FrfError::ControlAtRest { .. }
        )
    }

    /// [`FrfError::UnknownChannel`] for `name` among the `(label, _)` pairs of `channels`.
    pub(crate) fn unknown_channel<T>(name: &str, channels: &[(String, T)]) -> FrfError {
        FrfError::UnknownChannel {
            name: name.to_string(),
            known: channels
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}
