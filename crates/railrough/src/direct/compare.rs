//! `compare`: an ABA-derived and a direct spectrum of the same stretch, band by band.

use super::{direct_error, spectrum_sections};
use crate::error::{Error, Message};
use railrough_direct::{compare_spectra, Comparison, DirectSettings, SpectrumSection};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// How two results are paired.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    /// m added to every direct position before pairing (the chainage of the direct
    /// record's origin in the ABA positions).
    pub direct_offset_m: f64,
    /// Smallest overlap that pairs two sections, as a fraction of the shorter, in (0, 1].
    pub min_overlap: f64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            direct_offset_m: 0.0,
            min_overlap: 0.5,
        }
    }
}

/// A comparison of two files: the JSON document of `railrough compare --json`.
#[derive(Debug, Clone, Serialize)]
pub struct CompareReport {
    /// The ABA-derived result file.
    pub aba: String,
    /// The direct result or measurement file.
    pub direct: String,
    /// Smallest overlap that paired two sections, fraction of the shorter.
    pub min_overlap: f64,
    /// The pairs, the summary per wavelength range and the energy average.
    #[serde(flatten)]
    pub comparison: Comparison,
}

/// The parts of a `derive --json` or `profile --json` document a comparison reads.
#[derive(Debug, serde::Deserialize)]
struct ResultFile {
    sections: Vec<SpectrumSection>,
    #[serde(default)]
    settings: Option<SegmentSettings>,
}

#[derive(Debug, serde::Deserialize)]
struct SegmentSettings {
    segment_length_m: f64,
    segments: usize,
    overlap: f64,
}

/// Reads a result file; `what` names it in messages ("ABA result").
fn read_result(path: &Path, what: &str) -> Result<ResultFile, Error> {
    let context = format!("cannot use {what} {}", path.display());
    let text = std::fs::read_to_string(path).map_err(|cause| Error::System {
        context: Message::text(context.clone()),
        cause,
    })?;
    let r: ResultFile = serde_json::from_str(&text).map_err(|e| {
        Error::invalid_text(format!(
            "{context}: not a result with sections of start_m, end_m and bands of \
             wavelength_m and level_db: {e}"
        ))
    })?;
    if r.sections.is_empty() {
        return Err(Error::invalid_text(format!(
            "{context}: it holds no section"
        )));
    }
    Ok(r)
}

/// Reads the direct side: a JSON result, or a measurement CSV processed with the defaults
/// of `profile` and the ABA result's segment settings, cut into the ABA sections.
fn read_direct(
    path: &Path,
    aba: &ResultFile,
    offset_m: f64,
) -> Result<Vec<SpectrumSection>, Error> {
    let head = std::fs::read(path).map_err(|cause| Error::System {
        context: Message::text(format!("cannot use direct result {}", path.display())),
        cause,
    })?;
    if head.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{') {
        return Ok(read_result(path, "direct result")?.sections);
    }
    let mut settings = DirectSettings::default();
    if let Some(s) = &aba.settings {
        settings.segment_length_m = s.segment_length_m;
        settings.segments = s.segments;
        settings.overlap = s.overlap;
    }
    // Cut the direct record into the ABA sections: its own positions are the ABA ones
    // minus the offset. If the record starts later, its own first position is used.
    let start = aba.sections[0].start_m - offset_m;
    let first_direct = railrough_io::read_measurement(path)
        .map_err(|e| {
            super::measurement_error(format!("cannot use measurement {}", path.display()), e)
        })?
        .first_position_m;
    let (_, r) = super::read_profile(path, &settings, Some(start.max(first_direct)))?;
    Ok(spectrum_sections(&r.sections, 0.0))
}

/// `railrough compare`: the ABA-derived result `aba` (the JSON of `derive --json`) and the
/// direct one `direct` (the JSON of `profile --json`, or a measurement CSV) band by band.
///
/// # Errors
/// An unreadable or invalid file, no section overlapping, or no common band.
pub fn compare_files(
    aba: &Path,
    direct: &Path,
    options: &CompareOptions,
) -> Result<CompareReport, Error> {
    let aba_result = read_result(aba, "ABA result")?;
    let direct_sections = read_direct(direct, &aba_result, options.direct_offset_m)?;
    let comparison = compare_spectra(
        &aba_result.sections,
        &direct_sections,
        options.direct_offset_m,
        options.min_overlap,
    )
    .map_err(|e| direct_error("cannot compare", &e))?;
    Ok(CompareReport {
        aba: aba.display().to_string(),
        direct: direct.display().to_string(),
        min_overlap: options.min_overlap,
        comparison,
    })
}

impl CompareReport {
    /// The band-by-band comparison as CSV: one row per section pair and band (positions
    /// in m, wavelength in m, levels and difference in dB).
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "aba_start_m,aba_end_m,direct_start_m,direct_end_m,wavelength_m,aba_db,direct_db,difference_db\n",
        );
        for p in &self.comparison.sections {
            for b in &p.bands {
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{:.3},{:.3},{:.3}",
                    p.aba_start_m,
                    p.aba_end_m,
                    p.direct_start_m,
                    p.direct_end_m,
                    b.wavelength_m,
                    b.aba_db,
                    b.direct_db,
                    b.difference_db
                );
            }
        }
        s
    }

    /// The text report of `railrough compare`: the summary per wavelength range and the
    /// energy average over the pairs.
    pub fn summary_text(&self) -> String {
        let c = &self.comparison;
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = writeln!(
            s,
            "{} section pair(s) (direct positions shifted by {} m); ABA - direct, dB:",
            c.sections.len(),
            c.direct_offset_m
        );
        let _ = writeln!(
            s,
            "  {:>7}  {:>15}  {:>6}  {:>7}  {:>7}  {:>7}  {:>10}",
            "range", "bands (m)", "values", "mean", "mean|.|", "max|.|", "max at (m)"
        );
        for r in &c.summary {
            let _ = writeln!(
                s,
                "  {:>7}  {:>7}-{:<7}  {:>6}  {:>+7.2}  {:>7.2}  {:>7.2}  {:>10}",
                r.range,
                r.longest_m,
                r.shortest_m,
                r.values,
                r.mean_difference_db,
                r.mean_abs_difference_db,
                r.max_abs_difference_db,
                r.max_at_wavelength_m
            );
        }
        let _ = writeln!(s, "\nenergy average over the pairs:");
        let _ = writeln!(
            s,
            "  {:>10}  {:>8}  {:>8}  {:>8}",
            "band (m)", "ABA", "direct", "diff."
        );
        for b in &c.average {
            let _ = writeln!(
                s,
                "  {:>10}  {:>8.2}  {:>8.2}  {:>+8.2}",
                b.wavelength_m, b.aba_db, b.direct_db, b.difference_db
            );
        }
        s
    }

    /// Writes the energy-averaged ABA and direct spectra (dB re 1 um over wavelength in m)
    /// and their difference per section to `dir` (created if missing), as
    /// `compare-spectra` and `compare-difference`, SVG and PNG; returns the number of files.
    ///
    /// # Errors
    /// A folder or figure that cannot be written.
    #[cfg(feature = "plots")]
    pub fn write_figures(&self, dir: &Path) -> Result<usize, Error> {
        use crate::plot::{wavelength_plot, LineStyle, PlotSpec, Series};
        super::create_plot_dir(dir)?;
        let c = &self.comparison;
        let pts = |f: fn(&railrough_direct::ComparedBand) -> f64| -> Vec<(f64, f64)> {
            c.average.iter().map(|b| (b.wavelength_m, f(b))).collect()
        };
        let spectra = PlotSpec {
            title: format!(
                "ABA-derived and direct roughness, energy average of {} section(s)",
                c.sections.len()
            ),
            x_label: "wavelength (m)".into(),
            y_label: "roughness level (dB re 1 um)".into(),
            log_x: true,
            series: vec![
                Series {
                    name: "direct measurement".into(),
                    points: pts(|b| b.direct_db),
                    style: LineStyle::Dashed,
                    colour: 1,
                },
                Series {
                    name: "ABA-derived".into(),
                    points: pts(|b| b.aba_db),
                    style: LineStyle::Solid,
                    colour: 0,
                },
            ],
            markers: Vec::new(),
        };
        let difference = PlotSpec {
            title: "ABA - direct per section".into(),
            x_label: "wavelength (m)".into(),
            y_label: "difference (dB)".into(),
            log_x: true,
            series: c
                .sections
                .iter()
                .enumerate()
                .map(|(i, p)| Series {
                    // Beyond six pairs the legend would hide the curves.
                    name: if c.sections.len() <= 6 {
                        format!("{:.0}-{:.0} m", p.aba_start_m, p.aba_end_m)
                    } else {
                        String::new()
                    },
                    points: p
                        .bands
                        .iter()
                        .map(|b| (b.wavelength_m, b.difference_db))
                        .collect(),
                    style: LineStyle::Solid,
                    colour: i,
                })
                .collect(),
            markers: Vec::new(),
        };
        let mut n = 0;
        for (stem, spec) in [
            ("compare-spectra", &spectra),
            ("compare-difference", &difference),
        ] {
            for ext in ["svg", "png"] {
                wavelength_plot(&dir.join(format!("{stem}.{ext}")), spec)?;
                n += 1;
            }
        }
        Ok(n)
    }
}
