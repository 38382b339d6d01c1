//! Direct roughness measurements (trolley, laser or CAT records) beside ABA: the file-level
//! jobs of `railrough profile`, `compare` and `calibrate`.
//!
//! - [`profile_file`]: EN 15610 processing of a measurement file into band spectra per
//!   section ([`ProfileReport`]);
//! - [`compare_files`]: an ABA-derived result and a direct one (a result file or a
//!   measurement) band by band ([`CompareReport`]);
//! - [`calibrate_file`]: the contact stiffness and/or wheel mass that make ABA match a
//!   direct measurement on a reference stretch ([`CalibrateReport`]).
//!
//! The numbers come from `railrough-direct`; this module reads the files, assembles the
//! reports (which serialise to exactly the command's JSON) and their text.

mod calibrate;
mod compare;
mod profile;

pub use calibrate::{calibrate_file, CalibrateOptions, CalibrateReport};
pub use compare::{compare_files, CompareOptions, CompareReport};
pub use profile::{
    profile_file, read_profile, MeasurementReport, ProcessingReport, ProfileReport,
    ProfileSettingsReport,
};

use crate::error::{Error, Message};
use railrough_direct::{DirectError, DirectSection, SpectrumBand, SpectrumSection};
use railrough_io::MeasurementError;

/// A band spectrum from its ends (m) and (wavelength m, level dB re 1 um) pairs, in the
/// form the comparison and the calibration take.
fn spectrum_section(
    start_m: f64,
    end_m: f64,
    bands: impl Iterator<Item = (f64, f64)>,
) -> SpectrumSection {
    SpectrumSection {
        start_m,
        end_m,
        bands: bands
            .map(|(wavelength_m, level_db)| SpectrumBand {
                wavelength_m,
                level_db,
            })
            .collect(),
    }
}

/// The band spectra of direct sections, positions shifted by `offset_m` (m).
fn spectrum_sections(sections: &[DirectSection], offset_m: f64) -> Vec<SpectrumSection> {
    sections
        .iter()
        .map(|s| {
            let bands = s.bands.iter().map(|b| (b.wavelength_m, b.level_db));
            spectrum_section(s.start_m + offset_m, s.end_m + offset_m, bands)
        })
        .collect()
}

/// A processing, comparison or calibration error in `context` (what was being done).
fn direct_error(context: &str, e: &DirectError) -> Error {
    Error::invalid(Message::text(format!(
        "{context}: {}",
        crate::error::chain(e)
    )))
}

/// A measurement file's read error in `context`.
fn measurement_error(context: String, e: MeasurementError) -> Error {
    match e {
        MeasurementError::Io(cause) => Error::Io {
            context: Message::text(context),
            cause,
        },
        other => Error::invalid(Message::text(format!(
            "{context}: {}",
            crate::error::chain(&other)
        ))),
    }
}

/// Creates the figure folder of the `plot` option (named so in the error).
#[cfg(feature = "plots")]
fn create_plot_dir(dir: &std::path::Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|cause| Error::System {
        context: Message::text("cannot create ")
            .option("plot")
            .and(format!(" folder {}", dir.display())),
        cause,
    })
}
