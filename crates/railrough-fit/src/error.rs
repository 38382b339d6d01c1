//! The crate's error type: unusable input only. A fit that runs but is doubtful is reported
//! through [`crate::Identification`]'s flags, not as an error.

/// Why an identification could not be attempted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The spectrum's frequency and PSD vectors differ in length.
    #[error(
        "spectrum has {freq} frequencies but {psd} PSD values; give one PSD value per frequency"
    )]
    LengthMismatch { freq: usize, psd: usize },

    /// A frequency or PSD value is NaN or infinite.
    #[error("spectrum {what} at index {index} is {value}; all values must be finite")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },

    /// Frequencies must be non-negative and strictly increasing.
    #[error(
        "spectrum frequency at index {index} is {value} Hz after {previous} Hz; frequencies must be \
         >= 0 and strictly increasing"
    )]
    FrequenciesNotIncreasing {
        index: usize,
        value: f64,
        previous: f64,
    },

    /// A PSD value is negative.
    #[error("spectrum PSD at index {index} is {value}; a power spectral density must be >= 0")]
    NegativePsd { index: usize, value: f64 },

    /// A PSD value inside the fit window is zero, so its logarithm is undefined.
    #[error(
        "spectrum PSD at {freq_hz} Hz (inside the fit window) is {value}; the log-magnitude fit \
         needs PSD > 0 in the window"
    )]
    NonPositivePsdInWindow { freq_hz: f64, value: f64 },

    /// The vehicle speed is not a positive finite number.
    #[error("vehicle speed is {speed_mps} m/s; it must be finite and > 0")]
    InvalidSpeed { speed_mps: f64 },

    /// A line correlation is not a number in (-1, 1).
    #[error(
        "line correlation at lag {lag} is {value}; correlations must be finite and strictly \
         between -1 and 1"
    )]
    InvalidLineCorrelation { lag: usize, value: f64 },

    /// The number of averaged periodograms is zero.
    #[error("n_averages is 0; a Welch spectrum averages at least one periodogram")]
    NoAverages,

    /// A model parameter is out of its physical range.
    #[error("model parameter {field} is {value}; it must be finite and {allowed}")]
    InvalidModel {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },

    /// A setting is out of its allowed range.
    #[error("setting {name} is {value}; allowed: {allowed}")]
    InvalidSetting {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },

    /// The requested roughness-polynomial order is not supported.
    #[error("roughness order {order} is not supported; use 0 to {max}")]
    RoughnessOrderTooHigh { order: usize, max: usize },

    /// The model has no P2 resonance peak to centre the peak search on.
    #[error(
        "the model's displacement transfer has no local maximum between {low_hz} and {high_hz} Hz; \
         check the model's masses and stiffnesses"
    )]
    NoModelResonance { low_hz: f64, high_hz: f64 },

    /// Too few spectral lines fall inside the fit window.
    #[error(
        "only {bins} spectral lines lie in the fit window {low_hz:.2}..{high_hz:.2} Hz but the fit \
         needs at least {needed}; use longer segments (finer resolution), a wider window or a \
         lower roughness order"
    )]
    TooFewBins {
        low_hz: f64,
        high_hz: f64,
        bins: usize,
        needed: usize,
    },
}
