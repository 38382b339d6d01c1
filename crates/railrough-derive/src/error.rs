//! Errors of the derivation pipeline.

/// Why a derivation could not produce a result at all.
///
/// Per-section problems are not errors: they are reported as skipped sections or excluded
/// segments inside an otherwise usable result.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DeriveError {
    /// The settings are inconsistent or out of range.
    #[error("invalid setting {name} = {value}: {allowed}")]
    InvalidSetting {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// The input arrays have different lengths.
    #[error("input arrays differ in length: {what}")]
    LengthMismatch { what: String },
    /// The recording covers less track than one section needs.
    #[error(
        "the recording covers {available_m:.2} m of track from {start_m:.2} m, \
         but one section needs {needed_m:.2} m ({segments} segments x {segment_length_m} m at \
         {overlap_pct:.0} % overlap); use a longer recording or fewer/shorter segments"
    )]
    TooShort {
        start_m: f64,
        available_m: f64,
        needed_m: f64,
        segments: usize,
        segment_length_m: f64,
        overlap_pct: f64,
    },
    /// The start lies at or beyond the end of the covered track.
    #[error(
        "the start of the first section, {start_m} m, lies beyond the recording, which covers \
         {first_m:.2}-{end_m:.2} m of track"
    )]
    StartBeyondEnd {
        start_m: f64,
        first_m: f64,
        end_m: f64,
    },
    /// The recording would be cut into more sections than one run may list.
    #[error(
        "the recording would be cut into {sections:.3e} sections of {section_length_m:.3e} m \
         (it covers {covered_m:.3e} m of track), more than the {max} allowed; check the \
         positions for a jump, or use longer segments"
    )]
    TooManySections {
        sections: f64,
        max: usize,
        covered_m: f64,
        section_length_m: f64,
    },
    /// A segment holds too few samples for a spectrum.
    #[error(
        "a {segment_length_m:.3e} m segment holds {samples:.3} samples at the recording's \
         spacing of {spacing_m:.3e} m; at least {min} are needed: use longer segments"
    )]
    SegmentTooShort {
        segment_length_m: f64,
        samples: f64,
        spacing_m: f64,
        min: usize,
    },
    /// No section could be processed.
    #[error("no section could be processed: {reason}")]
    NoUsableSection { reason: String },
    /// A signal-processing step failed on valid-looking input.
    #[error(transparent)]
    Signal(#[from] railrough_signal::SignalError),
}
