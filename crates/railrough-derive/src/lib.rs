//! The railrough pipeline: a recording of axle-box acceleration in, rail roughness spectra
//! for consecutive sections of track out (paper Section 2.1).
//!
//! Each section is cut into distance-aligned segments (default 30 x 4 m at 50 % overlap,
//! 62 m); each segment's Hann periodogram is turned into a roughness periodogram with the
//! paper's Eq. (1) at that segment's own mean speed,
//!
//! S_delta(k) = v S_a(f) / |H(2 pi f)|^2, f = v k,
//!
//! (k in cycles/m, S_delta in m^2/(cycle/m), S_a one-sided in (m/s^2)^2/Hz), the roughness
//! periodograms are averaged on the wavenumber grid j / L, and the average is integrated
//! into one-third-octave bands of wavelength (dB re 1 um) and compared with the ISO 3095:2013
//! limit.
//!
//! Nothing is lost silently: every section is either derived or listed as skipped with the
//! reason, and segments left out of a section (faults, standing vehicle) are listed in it.

pub mod error;
pub mod identify;
pub mod plan;
pub mod reason;
pub mod section;
pub mod separate;
pub mod sleeper;
pub mod stream;
pub mod wheel;
mod window_h2;

pub use error::DeriveError;
pub use identify::{identify_recording, identify_section, Identified, IdentifiedSection};
pub use plan::{plan_sections, DeriveSettings, SectionPlan, SectionSpan, SkippedSection};
pub use reason::{ExclusionReason, SkipReason};
pub use section::{
    derive_recording, max_band_error_db, profile_spectrum, BadRange, BandLevel, Conversion,
    Derivation, Deriver, ExcludedSegment, Narrowband, Samples, SectionAverage, SectionOutcome,
    SectionResult, TrackParams, TrackSource,
};
pub use separate::{separate_section, SeparateSettings, SeparatedSection};
pub use sleeper::{SleeperLine, SleeperPassing};
pub use stream::StreamDeriver;
pub use wheel::{subtract_wheel, WheelBand, WheelSpectrum, WHEEL_SPECTRUM_KIND};
