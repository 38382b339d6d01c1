//! Rail roughness spectra for consecutive sections of track, by the paper's Section 2.1
//! procedure (distance-aligned Hann segments, Eq. (1) per periodogram at the segment's own
//! speed, averaged, one-third-octave bands against the ISO 3095:2013 limit), and the report
//! `railrough derive --json` prints.

use crate::error::{Error, Message};
use crate::files::{read_track_file, read_wheel_spectrum};
use crate::options::DeriveOptions;
use crate::recording::FaultReport;
use crate::report::{read_options, RecordingSummary};
use crate::stream::{derive_streaming, fault_reports, Input};
use crate::Event;
use railrough_derive::{
    subtract_wheel, DeriveSettings, ExcludedSegment, Narrowband, SectionResult, SkippedSection,
    SleeperPassing, TrackSource,
};
use railrough_dynamics::Model;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The report of a derivation: `railrough derive --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeriveReport {
    /// The derived sections, in track order.
    pub sections: Vec<DeriveSection>,
    /// Every stretch of the recording that is not in `sections`, with the reason (the
    /// remainder at the end included).
    pub skipped: Vec<SkippedSection>,
    /// Faults found in the recording (their segments are excluded).
    pub faults: Vec<FaultReport>,
    /// The settings used.
    pub settings: DeriveSettingsReport,
    /// What was read.
    pub recording: RecordingSummary,
    /// The model (the model file's keys, SI units).
    pub model: DeriveModelReport,
    /// The track file (option `track`) and how many of its stretches were trustworthy.
    pub track: Option<TrackFileReport>,
    /// The wheel spectrum file (option `wheel_spectrum`).
    pub wheel_spectrum: Option<WheelSpectrumReport>,
}

/// One derived section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeriveSection {
    /// Section number, from 0 at the first section's start.
    pub index: usize,
    /// Start and end position, m.
    pub start_m: f64,
    pub end_m: f64,
    /// Mean speed over the used segments, m/s.
    pub speed_mps: f64,
    /// Lowest and highest segment-mean speed, m/s.
    pub speed_min_mps: f64,
    pub speed_max_mps: f64,
    /// Segments averaged.
    pub segments_used: usize,
    /// Segments left out, each with its position and reason.
    pub segments_excluded: Vec<ExcludedSegment>,
    /// Track left out, m (overlaps counted once).
    pub excluded_length_m: f64,
    /// Foundation used in the transfer function: k'_f N/m^2, c'_f N s/m^2.
    pub foundation_stiffness: f64,
    pub foundation_damping: f64,
    /// Where the foundation came from: "model file" or "identified <start>-<end> m".
    pub track_source: String,
    /// Whether a stored wheel spectrum was subtracted from `bands`.
    pub wheel_subtracted: bool,
    /// Number of bands above the ISO 3095:2013 limit.
    pub bands_above_limit: usize,
    /// Largest exceedance of the limit, dB (None: no band has a limit).
    pub max_exceedance_db: Option<f64>,
    /// One-third-octave bands, long to short wavelength.
    pub bands: Vec<DeriveBand>,
    /// Discrete-track models: the sleeper spacing, the lines at its harmonics found and
    /// subtracted, and the per-band changes (absent for continuous models).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sleeper_passing: Option<SleeperPassing>,
    /// The narrowband roughness PSD (option `narrowband`; before any wheel subtraction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub narrowband: Option<Narrowband>,
}

/// One band of a derived section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeriveBand {
    /// Nominal centre wavelength, m.
    pub wavelength_m: f64,
    /// Rail roughness level, dB re 1 um (after wheel subtraction when one was asked for).
    pub level_db: f64,
    /// ISO 3095:2013 limit, dB re 1 um (null outside 0.4 m - 3.15 mm).
    pub limit_db: Option<f64>,
    /// level_db - limit_db, dB.
    pub exceedance_db: Option<f64>,
    /// With a wheel spectrum: the level before subtraction (wheel + rail), dB re 1 um.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub combined_level_db: Option<f64>,
    /// With a wheel spectrum: the wheel level subtracted (inner `None`: the stored spectrum
    /// has no such band), dB re 1 um.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::report::present_option"
    )]
    pub wheel_level_db: Option<Option<f64>>,
    /// With a wheel spectrum: the wheel dominated the band and level_db is a floor 40 dB
    /// below the combined level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_floored: Option<bool>,
    /// The sleeper-passing lines affected this band: they were subtracted and the level
    /// changed by `sleeper_passing_removed_db`.
    pub sleeper_passing: bool,
    /// Level with the lines minus level without them, dB (only where `sleeper_passing`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sleeper_passing_removed_db: Option<f64>,
}

/// The settings of a derivation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeriveSettingsReport {
    /// m
    pub segment_length_m: f64,
    pub segments: usize,
    /// Fraction of the segment length.
    pub overlap: f64,
    /// m
    pub section_length_m: f64,
    /// Start of the first section, m.
    pub start_m: f64,
    pub remove_mean: bool,
    pub min_segment_fraction: f64,
    pub samples_per_wavelength: f64,
    /// Whether |H|^2 is averaged under the Hann window's kernel (false: the point value).
    pub window_averaged_h: bool,
}

/// The model as the model file names its keys (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeriveModelReport {
    /// The model file (set by [`DeriveReport::with_model_path`]; null otherwise).
    pub path: Option<String>,
    pub vehicle: VehicleReport,
    pub track: TrackReport,
}

/// The `[vehicle]` values: kg, kg, N/m, N s/m, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleReport {
    pub wheel_mass: f64,
    pub bogie_mass: f64,
    pub suspension_stiffness: f64,
    pub suspension_damping: f64,
    pub wheel_diameter: f64,
}

/// The `[track]` values: N/m, kg/m, N m^2, N/m^2, N s/m^2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackReport {
    pub model: String,
    pub contact_stiffness: f64,
    pub rail_mass: f64,
    pub rail_bending_stiffness: f64,
    /// The model's values; each section says which it used.
    pub foundation_stiffness: f64,
    pub foundation_damping: f64,
}

impl DeriveModelReport {
    fn new(m: &Model) -> Self {
        DeriveModelReport {
            path: None,
            vehicle: VehicleReport {
                wheel_mass: m.vehicle.m_w,
                bogie_mass: m.vehicle.m_b,
                suspension_stiffness: m.vehicle.k1,
                suspension_damping: m.vehicle.c1,
                wheel_diameter: m.vehicle.wheel_diameter,
            },
            track: TrackReport {
                model: m.track.model.name().to_string(),
                contact_stiffness: m.track.k_h,
                rail_mass: m.track.m_r,
                rail_bending_stiffness: m.track.ei,
                foundation_stiffness: m.track.k_f,
                foundation_damping: m.track.c_f,
            },
        }
    }
}

/// The track file used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackFileReport {
    pub path: String,
    /// Identified stretches in the file, and how many of them are trustworthy.
    pub stretches: usize,
    pub trustworthy: usize,
}

/// The wheel spectrum used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelSpectrumReport {
    pub path: String,
    /// m
    pub circumference_m: f64,
    /// Where it was measured, m.
    pub start_m: f64,
    pub end_m: f64,
    pub bands: usize,
}

impl DeriveReport {
    /// The report with the model file named (`model.path`), as the command line reports it.
    pub fn with_model_path(mut self, path: &Path) -> Self {
        self.model.path = Some(path.display().to_string());
        self
    }

    /// The JSON document, as `railrough derive --json` prints it (without the final line
    /// break).
    pub fn to_json(&self) -> String {
        crate::report::to_json(self)
    }

    /// Reads a report back from its JSON.
    pub fn from_json(text: &str) -> Result<DeriveReport, Error> {
        crate::report::from_json(text, "derive")
    }
}

/// Per-section result of the wheel subtraction, band by band (same order as the bands).
struct WheelBands {
    combined_db: Vec<f64>,
    wheel_db: Vec<Option<f64>>,
    floored: Vec<bool>,
}

/// Derives the roughness spectra of a recording (a file or arrays).
pub(crate) fn derive_input(
    input: Input<'_>,
    model: &Model,
    options: &DeriveOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<DeriveReport, Error> {
    options.validate()?;
    model
        .validate()
        .map_err(|cause| Error::Dynamics {
            context: Message::text("the model"),
            cause,
        })?;
    let (track, track_file) = match &options.track {
        Some(p) => {
            let stretches = read_track_file(p, model)?;
            let trusted = stretches.iter().filter(|s| s.trustworthy).count();
            if trusted == 0 {
                events(Event::Warning(&format!(
                    "none of the {} identified stretches in {} is trustworthy; the model \
                     file's foundation is used everywhere",
                    stretches.len(),
                    p.display()
                )));
            }
            let info = TrackFileReport {
                path: p.display().to_string(),
                stretches: stretches.len(),
                trustworthy: trusted,
            };
            (
                TrackSource::Identified {
                    base: *model,
                    stretches,
                },
                Some(info),
            )
        }
        None => (TrackSource::Fixed(*model), None),
    };
    let wheel = match &options.wheel_spectrum {
        Some(p) => Some(read_wheel_spectrum(p, model, events)?),
        None => None,
    };
    let settings = DeriveSettings {
        segment_length_m: options.segment_length,
        segments: options.segments as usize,
        overlap: options.overlap,
        window_averaged_h: !options.point_h,
        keep_narrowband: options.narrowband,
        ..DeriveSettings::default()
    };
    let opts = read_options(options.speed);
    let (mut d, faults, stats) = derive_streaming(
        input,
        &opts,
        settings,
        track,
        options.start,
        &mut |p| events(Event::Progress(p)),
    )?;
    events(Event::Read {
        stats: &stats,
        faults: faults.len(),
    });
    let wheel_bands: Vec<Option<WheelBands>> = d
        .sections
        .iter_mut()
        .map(|s| {
            wheel.as_ref().map(|w| {
                let combined_db = s.bands.iter().map(|b| b.level_db).collect();
                let r = subtract_wheel(&mut s.bands, w);
                WheelBands {
                    combined_db,
                    wheel_db: r.iter().map(|x| x.wheel_db).collect(),
                    floored: r.iter().map(|x| x.floored).collect(),
                }
            })
        })
        .collect();
    if let Some(w) = &wheel {
        let matched = wheel_bands
            .iter()
            .flatten()
            .any(|b| b.wheel_db.iter().any(Option::is_some));
        if !matched {
            return Err(Error::invalid(
                Message::text("cannot use ").option("wheel_spectrum").and(format!(
                    ": none of its {} band(s) matches a derived band (nominal wavelengths \
                     differ), so nothing would be subtracted",
                    w.bands.len()
                )),
            ));
        }
    }
    let start_m = options.start.unwrap_or(stats.first_position_m);
    Ok(DeriveReport {
        sections: d
            .sections
            .iter()
            .zip(&wheel_bands)
            .map(|(s, w)| section_report(s, w.as_ref(), options.narrowband))
            .collect(),
        skipped: d.skipped,
        faults: fault_reports(&faults),
        settings: DeriveSettingsReport {
            segment_length_m: settings.segment_length_m,
            segments: settings.segments,
            overlap: settings.overlap,
            section_length_m: settings.section_length_m(),
            start_m,
            remove_mean: settings.remove_mean,
            min_segment_fraction: settings.min_segment_fraction,
            samples_per_wavelength: settings.samples_per_wavelength,
            window_averaged_h: settings.window_averaged_h,
        },
        recording: RecordingSummary::new(&input, &stats),
        model: DeriveModelReport::new(model),
        track: track_file,
        wheel_spectrum: wheel.map(|w| WheelSpectrumReport {
            path: options
                .wheel_spectrum
                .as_deref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            circumference_m: w.circumference_m,
            start_m: w.start_m,
            end_m: w.end_m,
            bands: w.bands.len(),
        }),
    })
}

fn section_report(s: &SectionResult, wheel: Option<&WheelBands>, narrowband: bool) -> DeriveSection {
    let bands = s
        .bands
        .iter()
        .enumerate()
        .map(|(i, b)| DeriveBand {
            wavelength_m: b.wavelength_m,
            level_db: b.level_db,
            limit_db: b.limit_db,
            exceedance_db: b.exceedance_db,
            combined_level_db: wheel.map(|w| w.combined_db[i]),
            wheel_level_db: wheel.map(|w| w.wheel_db[i]),
            wheel_floored: wheel.map(|w| w.floored[i]),
            sleeper_passing: sleeper_flag(s, i).is_some(),
            sleeper_passing_removed_db: sleeper_flag(s, i),
        })
        .collect();
    let above = s
        .bands
        .iter()
        .filter(|b| b.exceedance_db.is_some_and(|e| e > 0.0))
        .count();
    let max_exceedance_db = s
        .bands
        .iter()
        .filter_map(|b| b.exceedance_db)
        .max_by(f64::total_cmp);
    DeriveSection {
        index: s.index,
        start_m: s.start_m,
        end_m: s.end_m,
        speed_mps: s.speed_mps,
        speed_min_mps: s.speed_min_mps,
        speed_max_mps: s.speed_max_mps,
        segments_used: s.segments_used,
        segments_excluded: s.segments_excluded.clone(),
        excluded_length_m: s.excluded_length_m,
        foundation_stiffness: s.foundation_stiffness,
        foundation_damping: s.foundation_damping,
        track_source: s.track_source.clone(),
        // True only when at least one band had a wheel level to subtract.
        wheel_subtracted: wheel.is_some_and(|w| w.wheel_db.iter().any(Option::is_some)),
        bands_above_limit: above,
        max_exceedance_db,
        bands,
        sleeper_passing: s.sleeper_passing.clone(),
        narrowband: narrowband.then(|| s.narrowband.clone()),
    }
}

/// The level change of band `i` when the sleeper-passing lines affected it, dB.
fn sleeper_flag(s: &SectionResult, i: usize) -> Option<f64> {
    let sp = s.sleeper_passing.as_ref()?;
    sp.band_flagged
        .get(i)
        .copied()
        .unwrap_or(false)
        .then(|| sp.band_removed_db[i])
}

impl DeriveSection {
    /// Number of bands above the limit, and the largest exceedance (dB) with its
    /// wavelength (m).
    pub fn exceedances(&self) -> (usize, Option<(f64, f64)>) {
        let max = self
            .bands
            .iter()
            .filter_map(|b| b.exceedance_db.map(|e| (b.wavelength_m, e)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        (self.bands_above_limit, max)
    }
}
