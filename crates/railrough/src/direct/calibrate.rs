//! `calibrate`: the model values ABA cannot know by itself (contact stiffness, wheel mass),
//! fitted on a reference stretch measured both by ABA and directly.

use super::{direct_error, spectrum_sections};
use crate::error::{Error, Message};
use crate::{DeriveOptions, DeriveReport, Model};
use railrough_direct::{
    calibrate, Calibration, CalibrationSettings, DirectSettings, SpectrumSection,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// What a calibration derives, processes and fits.
#[derive(Debug, Clone, Default)]
pub struct CalibrateOptions {
    /// How the recording is read and derived (as `derive`); the direct measurement is cut
    /// into the same sections.
    pub derive: DeriveOptions,
    /// How the direct measurement is processed (as `profile`); its segment settings are
    /// taken from `derive`.
    pub direct: DirectSettings,
    /// m added to every direct position to give the recording's position.
    pub direct_offset_m: f64,
    /// The values fitted and the search (a parameter given twice is fitted once).
    pub calibration: CalibrationSettings,
}

/// A calibration: the JSON document of `railrough calibrate --json`.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrateReport {
    /// The reference recording.
    pub recording: String,
    /// The model file calibrated.
    pub model: String,
    /// The direct measurement.
    pub direct: String,
    /// The calibrated model file, once written ([`CalibrateReport::model_file_text`] is
    /// its content); empty before.
    pub out: String,
    /// m added to every direct position.
    pub direct_offset_m: f64,
    /// The fitted values and the misfit before and after.
    #[serde(flatten)]
    pub calibration: Calibration,
}

/// The band spectra of a derivation, as the calibration compares them.
fn derived_sections(d: &DeriveReport) -> Vec<SpectrumSection> {
    d.sections
        .iter()
        .map(|s| {
            let bands = s.bands.iter().map(|b| (b.wavelength_m, b.level_db));
            super::spectrum_section(s.start_m, s.end_m, bands)
        })
        .collect()
}

/// `railrough calibrate`: derives `recording` with `model` (read from `model_path`) and
/// trial values of the fitted parameters, processes the direct measurement `direct` into
/// the same sections, and fits the parameters to the smallest RMS band difference.
/// `progress` receives one line before the (long) fit.
///
/// # Errors
/// An unreadable or invalid recording or measurement, no overlapping section, a search
/// factor not above 1, or a fit that fails.
pub fn calibrate_file(
    recording: &Path,
    model_path: &Path,
    model: &Model,
    direct: &Path,
    options: &CalibrateOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<CalibrateReport, Error> {
    let derive = |m: &Model| -> Result<Vec<SpectrumSection>, Error> {
        Ok(derived_sections(&crate::derive_file(
            recording,
            m,
            &options.derive,
        )?))
    };
    let first = derive(model)?;
    let mut direct_settings = options.direct;
    direct_settings.segment_length_m = options.derive.segment_length;
    direct_settings.segments = options.derive.segments as usize;
    direct_settings.overlap = options.derive.overlap;
    // The direct record cut into the ABA sections (in its own positions).
    let start = first[0].start_m - options.direct_offset_m;
    let (_, processed) = super::read_profile(direct, &direct_settings, Some(start))?;
    let direct_sections = spectrum_sections(&processed.sections, options.direct_offset_m);
    let mut settings = options.calibration.clone();
    settings.parameters = Vec::new();
    for p in &options.calibration.parameters {
        if !settings.parameters.contains(p) {
            settings.parameters.push(*p);
        }
    }
    // The parameters as asked for (a repeated one is named twice but fitted once).
    progress(&format!(
        "calibrating {} on {} ABA and {} direct section(s)",
        options
            .calibration
            .parameters
            .iter()
            .map(|p| p.key())
            .collect::<Vec<_>>()
            .join(", "),
        first.len(),
        direct_sections.len()
    ));
    if settings.max_factor <= 1.0 {
        return Err(Error::invalid(
            Message::text("")
                .option("max_factor")
                .and(format!(" {} must be greater than 1", settings.max_factor)),
        ));
    }
    let calibration = calibrate(model, &direct_sections, &settings, |m| {
        derive(m).map_err(|e| e.to_string())
    })
    .map_err(|e| direct_error("calibration failed", &e))?;
    Ok(CalibrateReport {
        recording: recording.display().to_string(),
        model: model_path.display().to_string(),
        direct: direct.display().to_string(),
        out: String::new(),
        direct_offset_m: options.direct_offset_m,
        calibration,
    })
}

impl CalibrateReport {
    /// The calibrated model file (TOML): the input model with the fitted values replaced,
    /// after comment lines saying what was fitted against what.
    pub fn model_file_text(&self) -> String {
        let c = &self.calibration;
        let mut toml = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(
            toml,
            "# Calibrated against a direct measurement ({}) on the recording {}:",
            self.direct, self.recording
        );
        for p in &c.parameters {
            let _ = writeln!(
                toml,
                "# {} {} -> {} (x{:.4}); RMS band difference {:.2} dB -> {:.2} dB",
                p.key, p.initial, p.fitted, p.ratio, c.before.rms_db, c.after.rms_db
            );
        }
        toml.push_str(&railrough_io::model_to_toml(&c.model));
        toml
    }

    /// The text report of `railrough calibrate`: each fitted value, the misfit before and
    /// after, and the calibrated model file.
    pub fn summary_text(&self) -> String {
        let c = &self.calibration;
        let mut s = String::new();
        for p in &c.parameters {
            let _ = writeln!(
                s,
                "{}: {} -> {} (x{:.4}){}",
                p.key,
                p.initial,
                p.fitted,
                p.ratio,
                if p.at_bound {
                    "  [at the search bound]"
                } else {
                    ""
                }
            );
        }
        let _ = writeln!(
            s,
            "RMS band difference ABA - direct: {:.3} dB -> {:.3} dB (max {:.2} -> {:.2} dB, {} values, {} derivations)",
            c.before.rms_db,
            c.after.rms_db,
            c.before.max_abs_db,
            c.after.max_abs_db,
            c.after.values,
            c.evaluations
        );
        let _ = writeln!(s, "calibrated model: {}", self.out);
        s
    }
}
