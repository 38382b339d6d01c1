//! The crate's error type.

/// Everything that makes an input unusable for this crate's functions.
///
/// Each variant carries the offending values; each message states the allowed range or the
/// remedy.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SignalError {
    /// An input slice that must hold samples is empty.
    #[error("{what} is empty; pass at least one sample")]
    EmptyInput {
        /// Which input was empty (e.g. "signal", "positions").
        what: &'static str,
    },

    /// A value is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite; remove or fill NaN/inf values first")]
    NonFinite {
        /// Which input holds the value.
        what: &'static str,
        /// Index of the first non-finite value.
        index: usize,
        /// The value itself.
        value: f64,
    },

    /// The sample rate is zero, negative or not finite.
    #[error("sample rate {fs_hz} Hz is invalid; it must be finite and > 0")]
    InvalidSampleRate {
        /// The rejected sample rate in Hz.
        fs_hz: f64,
    },

    /// A Welch segment length of zero samples.
    #[error("nperseg = 0; a Welch segment needs at least 1 sample")]
    ZeroSegmentSamples,

    /// The Welch segment is longer than the signal.
    #[error("nperseg = {nperseg} exceeds the signal length {len}; use nperseg <= {len}")]
    SegmentLongerThanSignal {
        /// Requested samples per segment.
        nperseg: usize,
        /// Samples in the signal.
        len: usize,
    },

    /// The Welch overlap is not smaller than the segment.
    #[error("noverlap = {noverlap} must be smaller than nperseg = {nperseg}")]
    OverlapTooLarge {
        /// Requested overlap in samples.
        noverlap: usize,
        /// Samples per segment.
        nperseg: usize,
    },

    /// Two inputs that must have the same length do not.
    #[error("{what}: lengths differ ({left} vs {right}); pass slices of equal length")]
    LengthMismatch {
        /// Which pair of inputs.
        what: &'static str,
        /// Length of the first input.
        left: usize,
        /// Length of the second input.
        right: usize,
    },

    /// A sequence that must be non-decreasing (positions, abscissae) decreases.
    #[error(
        "{what}[{index}] = {value} is smaller than the previous value {previous}; \
         the values must be non-decreasing"
    )]
    NotNonDecreasing {
        /// Which input.
        what: &'static str,
        /// Index of the first value that is smaller than its predecessor.
        index: usize,
        /// The value at `index`.
        value: f64,
        /// The value at `index - 1`.
        previous: f64,
    },

    /// A segment length in metres is zero, negative or not finite.
    #[error("segment length {segment_length_m} m is invalid; it must be finite and > 0")]
    InvalidSegmentLength {
        /// The rejected length in m.
        segment_length_m: f64,
    },

    /// The fractional overlap of distance segments is outside [0, 1).
    #[error("overlap fraction {overlap} is invalid; it must lie in [0, 1) (0.5 for 50 %)")]
    InvalidOverlap {
        /// The rejected fraction (dimensionless).
        overlap: f64,
    },

    /// Zero distance segments were requested.
    #[error("n_segments = 0; request at least one segment")]
    NoSegments,

    /// The first segment starts before the first position.
    #[error(
        "the first segment starts at {start_m} m but the positions begin at {first_m} m; \
         start at or after {first_m} m"
    )]
    StartBeforePositions {
        /// Requested start of the first segment in m.
        start_m: f64,
        /// First position in m.
        first_m: f64,
    },

    /// The positions end before the last segment does.
    #[error(
        "the last segment ends at {needed_m} m but the positions only reach {available_m} m; \
         use fewer or shorter segments, start earlier, or pass a longer record"
    )]
    PositionsTooShort {
        /// End of the last segment in m.
        needed_m: f64,
        /// End of the covered track in m: the last position plus one sample interval.
        available_m: f64,
    },

    /// A distance segment holds too few samples for a meaningful periodogram.
    #[error(
        "segment {index} ({start_m} m to {end_m} m) holds {samples} samples but at least \
         {min} are needed; use longer segments or a higher sample rate"
    )]
    SegmentTooFewSamples {
        /// Index of the segment.
        index: usize,
        /// Segment start in m.
        start_m: f64,
        /// Segment end in m.
        end_m: f64,
        /// Samples found in the segment.
        samples: usize,
        /// The minimum, [`crate::MIN_SEGMENT_SAMPLES`].
        min: usize,
    },

    /// A point to interpolate at lies outside the sampled range.
    #[error(
        "{what}[{index}] = {value} lies outside the sampled range [{first}, {last}]; \
         interpolation does not extrapolate"
    )]
    OutsideRange {
        /// Which input holds the point.
        what: &'static str,
        /// Index of the first offending point.
        index: usize,
        /// The point.
        value: f64,
        /// Lower end of the allowed range.
        first: f64,
        /// Upper end of the allowed range.
        last: f64,
    },
}

/// Fails with [`SignalError::EmptyInput`] or [`SignalError::NonFinite`].
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), SignalError> {
    if v.is_empty() {
        return Err(SignalError::EmptyInput { what });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SignalError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// [`check_finite`] plus [`SignalError::NotNonDecreasing`].
pub(crate) fn check_non_decreasing(what: &'static str, v: &[f64]) -> Result<(), SignalError> {
    check_finite(what, v)?;
    match v.windows(2).position(|w| w[1] < w[0]) {
        Some(i) => Err(SignalError::NotNonDecreasing {
            what,
            index: i + 1,
            value: v[i + 1],
            previous: v[i],
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_fs(fs_hz: f64) -> Result<(), SignalError> {
    if fs_hz.is_finite() && fs_hz > 0.0 {
        Ok(())
    } else {
        Err(SignalError::InvalidSampleRate { fs_hz })
    }
}
