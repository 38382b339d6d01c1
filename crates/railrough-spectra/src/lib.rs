//! One-third-octave band spectra of roughness: bands, band levels from narrowband PSDs, the
//! ISO 3095 and CNOSSOS-EU tables, and random roughness profiles synthesised from them.
//!
//! # Conventions
//!
//! - **Wavenumber** κ in cycles/m (not rad/m): `κ = 1/λ` with λ the wavelength in m. A PSD
//!   per rad/m is `S_κ / (2π)`.
//! - **PSD** one-sided, in m^2/(cycle/m): the integral over κ from 0 to the Nyquist
//!   wavenumber is the mean square (as `scipy.signal.welch(..., scaling='density')` with a
//!   spatial sample rate).
//! - **Band levels** in dB re r0 = 1 um ([`R0_M`]): `L = 10 lg(r_rms^2 / r0^2)` (EN 15610
//!   3.3).
//! - **Bands** base-10 (EN 61260-1, EN ISO 266): [`Band`] index k has centre wavenumber
//!   `10^(k/10)` cycles/m and edges `×10^(±1/20)`; nominal labels are R10 numbers
//!   (1, 0.8, 0.63, ... 0.00315 m). Lists of bands run from long to short wavelength.
//! - Band levels of a narrowband PSD weight the bins straddling an edge by the fraction of
//!   their width inside the band (EN 15610 Annex C, Formula C.1).
//!
//! # Example
//!
//! ```
//! use railrough_spectra::{band_levels, iso3095_2013_limit, psd_on_grid_from_band_levels, Band};
//!
//! let limit = iso3095_2013_limit();
//! assert_eq!(limit.bands[0].nominal_wavelength_m(), 0.4);
//! // The limit as a PSD on the grid of a 67 m record, and back to band levels.
//! let dk = 1.0 / 67.0;
//! let psd = psd_on_grid_from_band_levels(&limit, dk, 30_000).unwrap();
//! let back = band_levels(&psd, dk, &limit.bands).unwrap();
//! assert!((back[0] - 17.1).abs() < 1e-9);
//! assert_eq!(Band::from_nominal_wavelength(0.0063), Some(Band::new(22)));
//! ```
//!
//! Synthesis: [`synthesize`] builds a periodic random profile whose band levels equal a
//! target; [`synthesize_wheel`] makes it periodic over the wheel circumference `π D`;
//! [`add_corrugation`] adds a sinusoid; [`Profile::at`] interpolates between samples without
//! losing the short wavelengths.
//!
//! # Reference
//!
//! - EN 15610:2009, 3.3 (band level), 7.4.2 and Annex C Formula C.1 (bands from a DFT
//!   spectrum), 7.5 (a record of length L resolves wavelengths up to L/4), 7.6 (energy
//!   averaging).
//! - ISO 3095:2013, 6.2.5 and Figure 2 (rail roughness limit).
//! - Commission Directive (EU) 2015/996 Appendix G Table G-1, as amended by (EU) 2021/1226
//!   (CNOSSOS-EU rail and wheel roughness).
//! - Sum-of-sinusoids synthesis with random phase on the lines `j / L` (e.g. Shinozuka and
//!   Deodatis 1991), here with band-constant PSDs so that band levels are reproduced.

mod band;
mod error;
mod levels;
mod profile;
mod spectrum;
mod synthesis;
mod tables;

pub use band::{band_range, bands_from_to, resolved_bands, Band, R0_M};
pub use error::SpectraError;
pub use levels::{
    band_levels, band_levels_at, band_mean_square, band_mean_square_at, band_psd_from_level,
    db_to_mean_square, energy_average_db, mean_square_to_db, psd_on_grid_from_band_levels,
};
pub use profile::Profile;
pub use spectrum::BandSpectrum;
pub use synthesis::{
    add_corrugation, amplitude_from_band_level, band_level_from_amplitude, synthesize,
    synthesize_wheel, SynthesisSpec, DEFAULT_SEED,
};
pub use tables::{
    cnossos_rail, cnossos_wheel, iso3095_2013_limit, iso3095_2013_limit_extended, RailClass,
    WheelClass, CNOSSOS_RAIL_E_DB, CNOSSOS_RAIL_M_DB, CNOSSOS_RAIL_WAVELENGTHS_MM,
    CNOSSOS_WHEEL_CAST_IRON_DB, CNOSSOS_WHEEL_COMPOSITE_DB, CNOSSOS_WHEEL_DISC_DB,
    CNOSSOS_WHEEL_WAVELENGTHS_MM, ISO3095_2013_LIMIT_DB, ISO3095_2013_LIMIT_WAVELENGTHS_CM,
};
