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
    /// No section could be processed.
    #[error("no section could be processed: {reason}")]
    NoUsableSection { reason: String },
    /// A signal-processing step failed on valid-looking input.
    #[error(transparent)]
    Signal(#[from] railrough_signal::SignalError),
}
