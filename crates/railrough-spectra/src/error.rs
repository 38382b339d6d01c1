//! The crate's error type.

/// Everything that makes an input unusable for this crate's functions.
///
/// Each variant carries the offending values; each message states the allowed range or the
/// remedy. Wavenumbers are in cycles/m, wavelengths and lengths in metres.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpectraError {
    /// An input that must hold at least one value is empty.
    #[error("{what} is empty; pass at least one value")]
    Empty {
        /// Which input was empty.
        what: &'static str,
    },

    /// Two inputs that must have the same length do not.
    #[error("{what}: lengths differ ({left} vs {right}); pass inputs of equal length")]
    LengthMismatch {
        /// Which pair of inputs.
        what: &'static str,
        /// Length of the first input.
        left: usize,
        /// Length of the second input.
        right: usize,
    },

    /// A scalar parameter is outside its allowed range.
    #[error("{what} = {value} is invalid; it must be {allowed}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },

    /// A value in a slice is NaN, infinite or (where that is meaningless) negative.
    #[error("{what}[{index}] = {value} is invalid; it must be {allowed}")]
    InvalidValue {
        /// Which input holds the value.
        what: &'static str,
        /// Index of the first bad value.
        index: usize,
        /// The value itself.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },

    /// Wavenumbers (or positions) that must increase strictly do not.
    #[error("{what}[{index}] does not increase strictly; sort the values and remove duplicates")]
    NotIncreasing {
        /// Which input.
        what: &'static str,
        /// Index of the first value that is not larger than its predecessor.
        index: usize,
    },

    /// Sample positions are not uniformly spaced.
    #[error(
        "positions are not uniform: step {index} is {step_m} m, expected {dx_m} m; resample the \
         profile onto a uniform grid first"
    )]
    NonUniformSpacing {
        /// Index of the first step that differs from the first step.
        index: usize,
        /// The differing step in metres.
        step_m: f64,
        /// The first step in metres.
        dx_m: f64,
    },

    /// A band does not lie entirely inside the wavenumber range a narrowband grid covers.
    #[error(
        "the {nominal_wavelength_m} m band (wavenumbers {lower_cpm}..{upper_cpm} cycles/m) is not \
         inside the grid, which covers {grid_lower_cpm}..{grid_upper_cpm} cycles/m; drop the band \
         or use a longer grid (shorter sample spacing)"
    )]
    BandOutsideGrid {
        /// Nominal centre wavelength of the band, m.
        nominal_wavelength_m: f64,
        /// Lower band edge, cycles/m.
        lower_cpm: f64,
        /// Upper band edge, cycles/m.
        upper_cpm: f64,
        /// Lower end of the grid, cycles/m.
        grid_lower_cpm: f64,
        /// Upper end of the grid, cycles/m.
        grid_upper_cpm: f64,
    },

    /// Band lists that must be strictly ordered from long to short wavelength are not.
    #[error(
        "bands[{index}] (index {band_index}) does not follow its predecessor; order bands from long \
         to short wavelength without repeats"
    )]
    BandsNotOrdered {
        /// Position in the list.
        index: usize,
        /// The band's index k.
        band_index: i32,
    },

    /// A band spectrum or a list of spectra to combine do not share the same bands.
    #[error("spectrum {index} has different bands from spectrum 0; average only like spectra")]
    BandsDiffer {
        /// Index of the first spectrum that differs.
        index: usize,
    },

    /// A wavelength label matches no band within a quarter band.
    #[error(
        "{wavelength_m} m is not within 0.3 of a band index of any one-third-octave band centre; \
         use a nominal label such as 0.063 or 0.00315"
    )]
    UnknownBand {
        /// The rejected wavelength, m.
        wavelength_m: f64,
    },

    /// The sample spacing is too coarse for the shortest band to be synthesised.
    #[error(
        "sample spacing {dx_m} m cannot carry the {nominal_wavelength_m} m band (short edge \
         {short_edge_m} m); use dx_m <= {max_dx_m} m or a longer shortest band"
    )]
    SpacingTooCoarse {
        /// The sample spacing actually used, m.
        dx_m: f64,
        /// Nominal wavelength of the offending band, m.
        nominal_wavelength_m: f64,
        /// Short-wavelength edge of that band, m.
        short_edge_m: f64,
        /// Largest spacing that would work, m.
        max_dx_m: f64,
    },

    /// The profile is too short for the longest band to be synthesised.
    #[error(
        "profile length {length_m} m is too short for the {nominal_wavelength_m} m band (long \
         edge {long_edge_m} m); use length_m >= {min_length_m} m or a shorter longest band"
    )]
    ProfileTooShort {
        /// The requested length (period), m.
        length_m: f64,
        /// Nominal wavelength of the offending band, m.
        nominal_wavelength_m: f64,
        /// Long-wavelength edge of that band, m.
        long_edge_m: f64,
        /// Shortest length that would work, m.
        min_length_m: f64,
    },

    /// A profile would hold more samples than can be allocated sensibly.
    #[error("{samples} samples requested; the limit is {limit}; use a larger spacing or a shorter length")]
    TooManySamples {
        /// Requested samples.
        samples: f64,
        /// The limit.
        limit: usize,
    },

    /// A corrugation wavelength is not above twice the sample spacing.
    #[error(
        "corrugation wavelength {wavelength_m} m is not above twice the sample spacing {dx_m} m; use \
         a longer wavelength or a finer profile"
    )]
    CorrugationBeyondNyquist {
        /// Wavelength actually used (after snapping for periodic profiles), m.
        wavelength_m: f64,
        /// Profile sample spacing, m.
        dx_m: f64,
    },
}
