//! `profile`: EN 15610 processing of a direct roughness measurement file.

use super::{direct_error, measurement_error};
use crate::error::Error;
use railrough_derive::SkippedSection;
use railrough_direct::{
    process_measurement, DirectResult, DirectSection, DirectSettings, LineProcessing,
    MeasurementLine, Quality, SpikeSettings,
};
use railrough_io::{read_measurement, Measurement};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// A processed measurement file: the JSON document of `railrough profile --json`.
#[derive(Debug, Clone, Serialize)]
pub struct ProfileReport {
    /// Band spectra per section (dB re 1 um), with the ISO 3095:2013 limit.
    pub sections: Vec<DirectSection>,
    /// The remainder at the end that is shorter than a section.
    pub skipped: Vec<SkippedSection>,
    /// What spike removal and curvature processing did.
    pub processing: ProcessingReport,
    /// The EN 15610 data-quality indicators.
    pub quality: Quality,
    /// What was read.
    pub measurement: MeasurementReport,
    /// The sections and the spectral estimate.
    pub settings: ProfileSettingsReport,
}

/// Spike removal and curvature processing as run.
#[derive(Debug, Clone, Serialize)]
pub struct ProcessingReport {
    /// Whether spike removal (EN 15610 7.2) ran.
    pub spike_removal: bool,
    /// The criteria used (SI: 1/m, m/m, m), when on.
    pub spike_settings: Option<SpikeSettings>,
    /// Whether curvature processing (7.3) ran.
    pub curvature: bool,
    /// Wheel radius, m, when on.
    pub curvature_radius_m: Option<f64>,
    /// Per line: the spikes removed and the curvature processing's effect.
    pub lines: Vec<LineProcessing>,
}

/// The measurement file as read.
#[derive(Debug, Clone, Serialize)]
pub struct MeasurementReport {
    /// The file.
    pub path: String,
    /// Samples per line.
    pub samples: usize,
    /// The lines' column names.
    pub lines: Vec<String>,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Position of the first sample, m.
    pub first_position_m: f64,
    /// End of the covered track (last position + one spacing), m.
    pub covered_end_m: f64,
}

/// The section and spectrum settings of a profile.
#[derive(Debug, Clone, Serialize)]
pub struct ProfileSettingsReport {
    /// Segment length, m.
    pub segment_length_m: f64,
    /// Segments per section.
    pub segments: usize,
    /// Overlap of consecutive segments, fraction of the segment length.
    pub overlap: f64,
    /// Section length, m.
    pub section_length_m: f64,
    /// Start of the first section, m.
    pub start_m: f64,
    /// Detrending of each segment ("linear").
    pub detrend: &'static str,
    /// Window of each segment ("hann").
    pub window: &'static str,
    /// Samples across the short edge of the shortest band reported.
    pub samples_per_wavelength: f64,
}

/// Reads a measurement file (CSV with `position_m` and one or several roughness columns)
/// and runs the EN 15610 processing on it, with sections from `start_m` (default: the
/// first position): the measurement as read and the processing's result.
///
/// # Errors
/// An unreadable or invalid file, bad settings, or a record shorter than one section; the
/// message starts "cannot use measurement PATH".
pub fn read_profile(
    path: &Path,
    settings: &DirectSettings,
    start_m: Option<f64>,
) -> Result<(Measurement, DirectResult), Error> {
    let what = format!("cannot use measurement {}", path.display());
    let m = read_measurement(path).map_err(|e| measurement_error(what.clone(), e))?;
    let lines: Vec<MeasurementLine> = m
        .lines
        .iter()
        .map(|(name, v)| MeasurementLine {
            name: name.clone(),
            values_m: v.clone(),
        })
        .collect();
    let r = process_measurement(m.first_position_m, m.dx_m, &lines, start_m, settings)
        .map_err(|e| direct_error(&what, &e))?;
    Ok((m, r))
}

/// `railrough profile` on a measurement file: [`read_profile`] assembled into the report.
///
/// # Errors
/// As [`read_profile`].
pub fn profile_file(
    path: &Path,
    settings: &DirectSettings,
    start_m: Option<f64>,
) -> Result<ProfileReport, Error> {
    let (m, r) = read_profile(path, settings, start_m)?;
    Ok(ProfileReport {
        processing: ProcessingReport {
            spike_removal: settings.spike_removal.is_some(),
            spike_settings: settings.spike_removal,
            curvature: settings.curvature_radius_m.is_some(),
            curvature_radius_m: settings.curvature_radius_m,
            lines: r.processing,
        },
        measurement: MeasurementReport {
            path: path.display().to_string(),
            samples: m.len(),
            lines: m.lines.iter().map(|l| l.0.clone()).collect(),
            dx_m: m.dx_m,
            first_position_m: m.first_position_m,
            covered_end_m: m.first_position_m + m.len() as f64 * m.dx_m,
        },
        settings: ProfileSettingsReport {
            segment_length_m: settings.segment_length_m,
            segments: settings.segments,
            overlap: settings.overlap,
            section_length_m: settings.sections().section_length_m(),
            start_m: start_m.unwrap_or(m.first_position_m),
            detrend: "linear",
            window: "hann",
            samples_per_wavelength: settings.samples_per_wavelength,
        },
        sections: r.sections,
        skipped: r.skipped,
        quality: r.quality,
    })
}

impl ProfileReport {
    /// The text report of `railrough profile`: what was read and processed, each section's
    /// bands against the limit, skipped stretches and quality warnings.
    pub fn summary_text(&self) -> String {
        let mut s = String::new();
        let m = &self.measurement;
        let p = &self.processing;
        // Writing to a String cannot fail.
        let _ = writeln!(
            s,
            "{}: {} line(s), {} samples every {:.4} mm; spike removal {}, curvature processing {}",
            m.path,
            m.lines.len(),
            m.samples,
            m.dx_m * 1e3,
            if p.spike_removal { "on" } else { "off" },
            match p.curvature_radius_m {
                Some(radius) => format!("on (R = {radius} m)"),
                None => "off".to_string(),
            }
        );
        for sec in &self.sections {
            let _ = writeln!(
                s,
                "\nsection {}: {:.2}-{:.2} m, {} segments, {} band(s) above the ISO 3095:2013 limit",
                sec.index, sec.start_m, sec.end_m, sec.segments_used, sec.bands_above_limit
            );
            let _ = writeln!(
                s,
                "  {:>10}  {:>9}  {:>9}  {:>10}",
                "band (m)", "L (dB)", "limit", "exceed."
            );
            for b in &sec.bands {
                let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:+.1}"));
                let _ = writeln!(
                    s,
                    "  {:>10}  {:>9.2}  {:>9}  {:>10}",
                    b.wavelength_m,
                    b.level_db,
                    opt(b.limit_db),
                    opt(b.exceedance_db)
                );
            }
        }
        for sk in &self.skipped {
            let _ = writeln!(
                s,
                "\nskipped {:.2}-{:.2} m: {}",
                sk.start_m, sk.end_m, sk.reason
            );
        }
        for w in &self.quality.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        s
    }

    /// The roughness map as CSV: one row per section (start_m, end_m in m), one column per
    /// band named `L_<wavelength>m`, in dB re 1 um.
    pub fn map_csv(&self) -> String {
        let mut s = String::from("start_m,end_m");
        let Some(first) = self.sections.first() else {
            s.push('\n');
            return s;
        };
        for b in &first.bands {
            let _ = write!(s, ",L_{}m", b.wavelength_m);
        }
        s.push('\n');
        for sec in &self.sections {
            let _ = write!(s, "{},{}", sec.start_m, sec.end_m);
            for b in &sec.bands {
                let _ = write!(s, ",{:.3}", b.level_db);
            }
            s.push('\n');
        }
        s
    }

    /// Writes each section's band spectrum (dB re 1 um over wavelength in m) against the
    /// ISO 3095:2013 limit, with the lines when there are several, to `dir` (created if
    /// missing) as `profile-section-NNN.svg` and `.png`; returns the number of files.
    ///
    /// # Errors
    /// A folder or figure that cannot be written.
    #[cfg(feature = "plots")]
    pub fn write_figures(&self, dir: &Path) -> Result<usize, Error> {
        use crate::plot::{wavelength_plot, LineStyle, PlotSpec, Series};
        super::create_plot_dir(dir)?;
        let limit: Vec<(f64, f64)> = railrough_spectra::iso3095_2013_limit()
            .iter()
            .map(|(b, l)| (b.nominal_wavelength_m(), l))
            .collect();
        let mut n = 0;
        for sec in &self.sections {
            let mut series = vec![Series {
                name: "ISO 3095:2013 limit".into(),
                points: limit.clone(),
                style: LineStyle::Dashed,
                colour: 6,
            }];
            if sec.lines.len() > 1 {
                for (i, l) in sec.lines.iter().enumerate() {
                    series.push(Series {
                        name: l.name.clone(),
                        points: l
                            .bands
                            .iter()
                            .map(|b| (b.wavelength_m, b.level_db))
                            .collect(),
                        style: LineStyle::Dashed,
                        colour: 1 + i,
                    });
                }
            }
            series.push(Series {
                name: "direct measurement".into(),
                points: sec
                    .bands
                    .iter()
                    .map(|b| (b.wavelength_m, b.level_db))
                    .collect(),
                style: LineStyle::Solid,
                colour: 0,
            });
            let spec = PlotSpec {
                title: format!(
                    "Direct roughness, section {} ({:.1}-{:.1} m)",
                    sec.index, sec.start_m, sec.end_m
                ),
                x_label: "wavelength (m)".into(),
                y_label: "roughness level (dB re 1 um)".into(),
                log_x: true,
                series,
                markers: Vec::new(),
            };
            for ext in ["svg", "png"] {
                let path = dir.join(format!("profile-section-{:03}.{ext}", sec.index));
                wavelength_plot(&path, &spec)?;
                n += 1;
            }
        }
        Ok(n)
    }
}
