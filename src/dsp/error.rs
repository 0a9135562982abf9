//! What went wrong in a signal-processing call.

/// What went wrong in a signal-processing call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DspError {
    /// A segment or frame length that cannot be used (zero, or too short).
    #[error("segment length {nperseg} is invalid: {reason}")]
    BadSegment {
        /// The segment length asked for.
        nperseg: usize,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// Overlap not smaller than the segment length.
    #[error("overlap of {noverlap} samples must be smaller than the segment length {nperseg}")]
    BadOverlap {
        /// Overlap in samples.
        noverlap: usize,
        /// Segment length in samples.
        nperseg: usize,
    },
    /// Fewer samples than one segment.
    #[error("{len} samples are fewer than one segment of {nperseg}")]
    TooShort {
        /// Number of samples given.
        len: usize,
        /// Samples needed for one segment.
        nperseg: usize,
    },
    /// Two signals that must have the same length do not.
    #[error("signals differ in length: {a} and {b} samples")]
    LengthMismatch {
        /// Length of the first signal.
        a: usize,
        /// Length of the second signal.
        b: usize,
    },
    /// A sample rate that is not finite and positive.
    #[error("sample rate {fs} Hz must be finite and positive")]
    BadSampleRate {
        /// The rate given, Hz.
        fs: f64,
    },
    /// Filter corner frequencies outside (0, fs/2) or not increasing.
    #[error("filter corner {corner_hz} Hz must lie strictly between 0 and fs/2 = {nyquist_hz} Hz")]
    BadCorner {
        /// The offending corner, Hz.
        corner_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
    },
    /// Band-pass corners not increasing.
    #[error("band-pass corners must increase: {low_hz} Hz, {high_hz} Hz")]
    BadBand {
        /// Lower corner, Hz.
        low_hz: f64,
        /// Upper corner, Hz.
        high_hz: f64,
    },
    /// Filter order zero.
    #[error("filter order must be at least 1")]
    BadOrder,
    /// Signal not longer than the padding that zero-phase filtering needs.
    #[error("signal of {len} samples must be longer than the padding of {padlen} samples")]
    TooShortForPadding {
        /// Number of samples given.
        len: usize,
        /// Padding length needed.
        padlen: usize,
    },
    /// A PSD with a negative or non-finite value.
    #[error("PSD value {value} at line {index} must be finite and non-negative")]
    BadPsd {
        /// Line index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A band-limited synthesizer given power above its last line.
    #[error("PSD value {value} at line {index} is above the synthesizer's last line {last_line}")]
    OutsideBand {
        /// Line index.
        index: usize,
        /// The value.
        value: f64,
        /// The last line that gets a phase.
        last_line: usize,
    },
}
