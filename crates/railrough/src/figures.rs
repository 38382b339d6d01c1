//! Figures of the analysis commands, built from their reports: SVG and PNG files whose
//! names carry the channel label when there are several channels.

use crate::error::{Error, Message};
use crate::plot::{self, HeatmapSpec, LineStyle, PlotSpec, Series};
use crate::table::{derive_band_union, same_band};
use crate::{
    ComponentBands, DeriveReport, DeriveSection, IdentifiedSection, Model, SeparateReport,
    SeparatedNarrowband, WheelSpectrum,
};
use plot::Marker;
use railrough_spectra::{iso3095_2013_limit, Band};
use std::f64::consts::TAU;
use std::path::Path;

/// Per-section figures are written by default up to this many sections (beyond it only
/// the maps, unless asked for): a long line would otherwise fill the folder.
pub const DEFAULT_MAX_SECTION_FIGURES: usize = 12;

/// Creates the figure folder `dir` (`what` names it in the error).
pub fn create_dir(dir: &Path, what: &'static str) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|cause| Error::System {
        context: Message::text("cannot create the ")
            .option(what)
            .and(format!(" directory {}", dir.display())),
        cause,
    })
}

/// The file name of a figure: `stem.ext`, or `label-stem.ext` with a channel label.
pub fn figure_name(prefix: &str, stem: &str, ext: &str) -> String {
    if prefix.is_empty() {
        format!("{stem}.{ext}")
    } else {
        format!("{prefix}-{stem}.{ext}")
    }
}

/// Writes each section's spectrum (SVG and PNG) and, with several sections, the heat maps,
/// each with its numbers beside it as CSV of the same name; returns the number of figure
/// files written (SVG and PNG, not counting the tables).
///
/// `prefix` (a channel label, or empty) starts every file name; `sections` says whether
/// the per-section spectra are drawn (the maps always are, with two sections or more).
pub fn derive_figures(
    dir: &Path,
    d: &DeriveReport,
    wheel: Option<&WheelSpectrum>,
    prefix: &str,
    sections: bool,
) -> Result<usize, Error> {
    create_dir(dir, "plot")?;
    let limit: Vec<(f64, f64)> = iso3095_2013_limit()
        .iter()
        .map(|(b, l)| (b.nominal_wavelength_m(), l))
        .collect();
    let mut written = 0;
    for sec in d.sections.iter().filter(|_| sections) {
        let subtracted = sec.bands.iter().any(|b| b.combined_level_db.is_some());
        let level: Vec<(f64, f64)> = sec
            .bands
            .iter()
            .map(|b| (b.wavelength_m, b.level_db))
            .collect();
        // The derived spectrum is drawn last, on top of the references.
        let mut series = vec![Series {
            name: "ISO 3095:2013 limit".into(),
            points: limit.clone(),
            style: LineStyle::Dashed,
            colour: 6,
        }];
        if let (true, Some(spec)) = (subtracted, wheel) {
            series.push(Series {
                name: "combined (before subtraction)".into(),
                points: sec
                    .bands
                    .iter()
                    .filter_map(|b| b.combined_level_db.map(|l| (b.wavelength_m, l)))
                    .collect(),
                style: LineStyle::Dashed,
                colour: 1,
            });
            series.push(Series {
                name: "stored wheel spectrum".into(),
                points: spec
                    .bands
                    .iter()
                    .map(|b| (b.wavelength_m, b.level_db))
                    .collect(),
                style: LineStyle::Dashed,
                colour: 2,
            });
        }
        series.push(Series {
            name: if subtracted {
                "rail roughness (wheel subtracted)".into()
            } else {
                "derived rail roughness".into()
            },
            points: level.clone(),
            style: LineStyle::Solid,
            colour: 0,
        });
        series.push(Series {
            name: String::new(),
            points: level,
            style: LineStyle::Markers,
            colour: 0,
        });
        let spec = PlotSpec {
            title: format!(
                "Section {}: {:.1}-{:.1} m, {:.1} m/s",
                sec.index, sec.start_m, sec.end_m, sec.speed_mps
            ),
            x_label: "Wavelength (m)".into(),
            y_label: "Roughness level (dB re 1 \u{b5}m)".into(),
            log_x: true,
            series,
            markers: Vec::new(),
        };
        let stem = format!("section-{:03}", sec.index);
        for ext in ["svg", "png"] {
            plot::wavelength_plot(&dir.join(figure_name(prefix, &stem, ext)), &spec)?;
            written += 1;
        }
        plot::write_line_csv(
            &dir.join(figure_name(prefix, &stem, "csv")),
            &spec,
            "wavelength_m",
            "level_db",
        )?;
    }
    if d.sections.len() >= 2 {
        let grid = MapGrid::of(d);
        for (stem, value_label, title, exceed) in [
            (
                "map",
                "Roughness level (dB re 1 \u{b5}m)",
                "Rail roughness along the track",
                false,
            ),
            (
                "map-exceedance",
                "Level - ISO 3095:2013 limit (dB, clipped at \u{b1}10)",
                "Exceedance of the ISO 3095:2013 limit along the track",
                true,
            ),
        ] {
            let spec = grid.heatmap_spec(value_label, title, exceed);
            if spec.values.iter().flatten().all(|v| !v.is_finite()) {
                continue;
            }
            for ext in ["svg", "png"] {
                plot::heatmap(&dir.join(figure_name(prefix, stem, ext)), &spec)?;
                written += 1;
            }
            grid.write_csv(&dir.join(figure_name(prefix, stem, "csv")), exceed)?;
        }
    }
    Ok(written)
}

/// The cells of a roughness map: columns along the track (derived sections; skipped
/// stretches and gaps as missing cells), rows of bands with the shortest wavelength first
/// (drawn at the bottom).
struct MapGrid<'a> {
    /// Column edges along the track, m, increasing.
    edges: Vec<f64>,
    /// The section of each column (`None`: skipped or a gap).
    cells: Vec<Option<&'a DeriveSection>>,
    /// Band wavelengths of the rows, m, shortest first.
    rows: Vec<f64>,
}

impl<'a> MapGrid<'a> {
    /// The grid of a report with at least one section.
    fn of(d: &'a DeriveReport) -> MapGrid<'a> {
        let mut cols: Vec<(f64, f64, Option<&DeriveSection>)> = d
            .sections
            .iter()
            .map(|s| (s.start_m, s.end_m, Some(s)))
            .chain(d.skipped.iter().map(|s| (s.start_m, s.end_m, None)))
            .filter(|c| c.1 > c.0)
            .collect();
        cols.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut edges = vec![cols.first().map_or(0.0, |c| c.0)];
        let mut cells: Vec<Option<&DeriveSection>> = Vec::new();
        for (a, b, s) in cols {
            let last = *edges.last().unwrap_or(&a);
            // Sections tile the track; a start beyond the last end (1 mm slack for
            // rounding) is a hole, drawn as a missing column.
            if a > last + 1e-3 {
                edges.push(a);
                cells.push(None);
            }
            if b > *edges.last().unwrap_or(&a) {
                edges.push(b);
                cells.push(s);
            }
        }
        let rows = derive_band_union(&d.sections).into_iter().rev().collect();
        MapGrid { edges, cells, rows }
    }

    /// A cell's value (the band level, or its exceedance of the limit), or why it has
    /// none (an index into the legend of missing cells).
    fn cell(&self, column: usize, wavelength_m: f64, exceedance: bool) -> Result<f64, usize> {
        let s = self.cells[column].ok_or(SKIPPED)?;
        let b = s
            .bands
            .iter()
            .find(|b| same_band(b.wavelength_m, wavelength_m))
            .ok_or(NOT_RESOLVED)?;
        if exceedance {
            b.exceedance_db.ok_or(NO_LIMIT)
        } else {
            Ok(b.level_db)
        }
    }

    fn heatmap_spec(&self, value_label: &str, title: &str, exceedance: bool) -> HeatmapSpec {
        let grid: Vec<Vec<Result<f64, usize>>> = self
            .rows
            .iter()
            .map(|w| {
                (0..self.cells.len())
                    .map(|c| self.cell(c, *w, exceedance))
                    .collect()
            })
            .collect();
        let values = grid
            .iter()
            .map(|r| r.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
            .collect();
        let missing_kind = grid
            .iter()
            .map(|r| r.iter().map(|v| v.err().unwrap_or(0)).collect())
            .collect();
        let mut kinds: Vec<(String, u8)> = MISSING
            .iter()
            .map(|(label, grey)| (label.to_string(), *grey))
            .collect();
        if !exceedance {
            kinds.truncate(NO_LIMIT);
        }
        HeatmapSpec {
            title: title.into(),
            x_label: "Position (m)".into(),
            y_label: "Band wavelength (m)".into(),
            value_label: value_label.into(),
            x_edges: self.edges.clone(),
            y_labels: self.rows.iter().map(|w| format!("{w}")).collect(),
            values,
            // The limit is the point of the exceedance map: 0 dB is white, +-10 dB the
            // ends.
            range: exceedance.then_some((-EXCEEDANCE_CLIP_DB, EXCEEDANCE_CLIP_DB)),
            diverging: exceedance,
            missing_kind,
            missing_kinds: kinds,
        }
    }

    /// The map's numbers as CSV: one row per column x band, `section` (empty for a skipped
    /// stretch or a gap), `start_m`, `end_m` (m), `wavelength_m` (m), `level_db` (dB re
    /// 1 um) or `exceedance_db` (dB over the ISO 3095:2013 limit, not clipped), and
    /// `missing` (why a cell has no value, as the figure's legend says; empty otherwise).
    fn write_csv(&self, path: &Path, exceedance: bool) -> Result<(), Error> {
        let value = if exceedance {
            "exceedance_db"
        } else {
            "level_db"
        };
        crate::output::write_file(path, "figure table", |w| {
            writeln!(w, "section,start_m,end_m,wavelength_m,{value},missing")?;
            for (c, sec) in self.cells.iter().enumerate() {
                let section = sec.map_or(String::new(), |s| s.index.to_string());
                for &wl in self.rows.iter().rev() {
                    let (v, why) = match self.cell(c, wl, exceedance) {
                        Ok(v) => (format!("{v}"), ""),
                        Err(k) => (String::new(), MISSING[k].0),
                    };
                    writeln!(
                        w,
                        "{section},{},{},{wl},{v},{why}",
                        self.edges[c],
                        self.edges[c + 1]
                    )?;
                }
            }
            Ok(())
        })
    }
}

/// Why a map cell has no value (indices into the legend of missing cells).
const NOT_RESOLVED: usize = 0;
const SKIPPED: usize = 1;
const NO_LIMIT: usize = 2;
/// The legend of missing cells: label and grey level (0-255), by the indices above.
const MISSING: [(&str, u8); 3] = [
    ("not resolved", 175),
    ("skipped section", 95),
    ("no limit", 135),
];

/// The exceedance map's colour scale runs from -10 to +10 dB; beyond, cells take the end
/// colours.
pub const EXCEEDANCE_CLIP_DB: f64 = 10.0;

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

/// Writes one spectrum figure per section (the first [`DEFAULT_MAX_SECTION_FIGURES`]
/// unless `all`), SVG and PNG, names starting with `prefix` (a channel label, or empty),
/// each with its curves as CSV of the same name; returns the number of figure files.
pub fn identify_figures(
    dir: &Path,
    sections: &[IdentifiedSection],
    model: &Model,
    prefix: &str,
    all: bool,
) -> Result<usize, Error> {
    create_dir(dir, "plot")?;
    let mut n = 0;
    let shown = if all {
        sections.len()
    } else {
        DEFAULT_MAX_SECTION_FIGURES
    };
    for sec in sections.iter().take(shown) {
        let spec = section_plot(sec, model);
        let stem = format!("identify-section-{:03}", sec.index);
        for ext in ["svg", "png"] {
            plot::line_plot(&dir.join(figure_name(prefix, &stem, ext)), &spec)?;
            n += 1;
        }
        plot::write_line_csv(
            &dir.join(figure_name(prefix, &stem, "csv")),
            &spec,
            "frequency_hz",
            "aba_psd_db",
        )?;
    }
    Ok(n)
}

/// The paper's Fig. 2(a) for one section: the measured ABA spectrum, and |H|^2 of the
/// fitted and of the starting model times the fitted roughness (so both overlay the data
/// where the roughness model holds), from half the window's lower edge to 1.5 times its
/// upper edge.
fn section_plot(sec: &IdentifiedSection, model: &Model) -> PlotSpec {
    let f = &sec.fit;
    let (lo, hi) = (0.5 * f.fit_window_hz.0, 1.5 * f.fit_window_hz.1);
    let data: Vec<(f64, f64)> = sec
        .aba
        .freq_hz
        .iter()
        .zip(&sec.aba.psd)
        .filter(|(&hz, &p)| hz >= lo && hz <= hi && p > 0.0)
        .map(|(&hz, &p)| (hz, db(p)))
        .collect();
    // 200 points per decade draw the resonance smoothly.
    let points = ((hi / lo).log10() * 200.0).ceil().max(2.0) as usize;
    let grid: Vec<f64> = (0..=points)
        .map(|i| lo * (hi / lo).powf(i as f64 / points as f64))
        .collect();
    let fitted = f.fitted_model(model);
    let curve = |m: &Model| -> Vec<(f64, f64)> {
        grid.iter()
            .map(|&hz| {
                let h2 = m.transfer_function(TAU * hz).norm_sqr();
                (hz, db(h2 * f.roughness_psd_per_hz(hz)))
            })
            .collect()
    };
    let mut series = vec![
        Series {
            name: format!(
                "measured ABA ({} x {:.0} m Welch, {:.1} m/s)",
                sec.segments_used,
                segment_length(sec),
                sec.speed_mps
            ),
            points: data,
            style: LineStyle::Solid,
            colour: 5,
        },
        Series {
            name: format!(
                "fitted: k'f = {:.1} MN/m², c'f = {:.1} kN s/m²",
                f.foundation_stiffness / 1e6,
                f.foundation_damping / 1e3
            ),
            points: curve(&fitted),
            style: LineStyle::Solid,
            colour: 1,
        },
        Series {
            name: format!(
                "start: k'f = {:.1} MN/m², c'f = {:.1} kN s/m²",
                f.start_foundation_stiffness / 1e6,
                f.start_foundation_damping / 1e3
            ),
            points: curve(model),
            style: LineStyle::Dashed,
            colour: 6,
        },
    ];
    if let Some(p) = f.detected_peak_hz {
        let near = sec
            .aba
            .freq_hz
            .iter()
            .zip(&sec.aba.psd)
            .min_by(|a, b| (a.0 - p).abs().total_cmp(&(b.0 - p).abs()))
            .map(|(_, &v)| db(v));
        if let Some(v) = near {
            series.push(Series {
                name: format!("detected peak {p:.1} Hz"),
                points: vec![(p, v)],
                style: LineStyle::Markers,
                colour: 2,
            });
        }
    }
    PlotSpec {
        title: format!(
            "Section {} ({:.1}-{:.1} m): ABA spectrum and fitted |H|²{}",
            sec.index,
            sec.start_m,
            sec.end_m,
            if f.trustworthy {
                ""
            } else {
                " (not trustworthy)"
            }
        ),
        x_label: "frequency (Hz)".into(),
        y_label: "ABA PSD (dB re 1 (m/s²)²/Hz)".into(),
        log_x: true,
        series,
        markers: vec![
            Marker {
                x: f.fit_window_hz.0,
                label: format!("fit window {:.1} Hz", f.fit_window_hz.0),
            },
            Marker {
                x: f.fit_window_hz.1,
                label: format!("{:.1} Hz", f.fit_window_hz.1),
            },
        ],
    }
}

/// Segment length of the section's spectrum, m: the speed over the line spacing.
fn segment_length(sec: &IdentifiedSection) -> f64 {
    match sec.aba.freq_hz.as_slice() {
        [a, b, ..] => sec.aba.speed_mps / (b - a),
        _ => f64::NAN,
    }
}

fn band_points(c: &ComponentBands) -> Vec<(f64, f64)> {
    c.bands
        .iter()
        .map(|b| (b.wavelength_m, b.level_db))
        .collect()
}

/// Narrowband PSD as a level, dB re 1 um^2/(cycle/m), over wavelength, within the
/// wavelength range `(shortest, longest)` m (zeros are left out).
fn psd_points(wavelength_m: &[f64], psd: &[f64], range: (f64, f64)) -> Vec<(f64, f64)> {
    wavelength_m
        .iter()
        .zip(psd)
        .filter(|(w, p)| **p > 0.0 && (range.0..=range.1).contains(*w))
        .map(|(w, p)| (*w, 10.0 * (p / 1e-12).log10()))
        .collect()
}

/// The wavelengths the reported bands cover, m: from the shortest band's short edge to the
/// longest band's long edge (beyond them the narrowband PSD holds nothing that is reported,
/// and above the shortest band only the roll-off of the data).
fn band_range(c: &ComponentBands) -> (f64, f64) {
    let edge = |b: Option<&crate::BandLevel>, long: bool| {
        b.and_then(|b| Band::from_nominal_wavelength(b.wavelength_m))
            .map(|b| {
                if long {
                    b.long_edge_wavelength_m()
                } else {
                    b.short_edge_wavelength_m()
                }
            })
    };
    (
        edge(c.bands.last(), false).unwrap_or(0.0),
        edge(c.bands.first(), true).unwrap_or(f64::INFINITY),
    )
}

/// Writes each section's band spectra (rail, wheel, combined, PSD subtraction) and its
/// narrowband PSDs against wavelength (the first [`DEFAULT_MAX_SECTION_FIGURES`] sections
/// unless `all`), SVG and PNG, names starting with `prefix` (a channel label, or empty),
/// each with its curves as CSV of the same name; returns the number of figure files.
pub fn separate_figures(
    dir: &Path,
    d: &SeparateReport,
    prefix: &str,
    all: bool,
) -> Result<usize, Error> {
    create_dir(dir, "plot")?;
    let limit: Vec<(f64, f64)> = iso3095_2013_limit()
        .iter()
        .map(|(b, l)| (b.nominal_wavelength_m(), l))
        .collect();
    let mut written = 0;
    let shown = if all {
        d.sections.len()
    } else {
        DEFAULT_MAX_SECTION_FIGURES
    };
    for sec in d.sections.iter().take(shown) {
        let title = format!(
            "Section {}: {:.1}-{:.1} m, {:.1} m/s, {} revolutions of {:.4} m",
            sec.index,
            sec.start_m,
            sec.end_m,
            sec.speed_mps,
            sec.revolutions,
            sec.circumference.used_m
        );
        let mut series = vec![Series {
            name: "ISO 3095:2013 limit".into(),
            points: limit.clone(),
            style: LineStyle::Dashed,
            colour: 6,
        }];
        for (name, c, colour) in [
            ("derived wheel", &sec.wheel, 1),
            ("derived combined", &sec.combined, 3),
            ("derived rail (time domain sub.)", &sec.rail, 0),
        ] {
            series.push(Series {
                name: name.into(),
                points: band_points(c),
                style: LineStyle::Solid,
                colour,
            });
            series.push(Series {
                name: String::new(),
                points: band_points(c),
                style: LineStyle::Markers,
                colour,
            });
        }
        series.push(Series {
            name: "derived rail (PSD subtraction)".into(),
            points: band_points(&sec.rail_psd_subtraction),
            style: LineStyle::Dashed,
            colour: 2,
        });
        let bands = PlotSpec {
            title: title.clone(),
            x_label: "Wavelength (m)".into(),
            y_label: "Roughness level (dB re 1 \u{b5}m)".into(),
            log_x: true,
            series,
            markers: Vec::new(),
        };
        let empty = SeparatedNarrowband::default();
        let nb = sec.narrowband.as_ref().unwrap_or(&empty);
        let range = band_range(&sec.rail);
        let narrow = PlotSpec {
            title,
            x_label: "Wavelength (m)".into(),
            y_label: "Roughness PSD (dB re 1 \u{b5}m\u{b2}/(cycle/m))".into(),
            log_x: true,
            series: vec![
                Series {
                    name: "derived combined".into(),
                    points: psd_points(&nb.wavelength_m, &nb.combined, range),
                    style: LineStyle::Solid,
                    colour: 3,
                },
                Series {
                    name: "derived wheel".into(),
                    points: psd_points(&nb.wavelength_m, &nb.wheel, range),
                    style: LineStyle::Solid,
                    colour: 1,
                },
                Series {
                    name: "derived rail (time domain sub.)".into(),
                    points: psd_points(&nb.wavelength_m, &nb.rail, range),
                    style: LineStyle::Solid,
                    colour: 0,
                },
                Series {
                    name: "derived rail (PSD subtraction)".into(),
                    points: psd_points(&nb.wavelength_m, &nb.rail_psd_subtraction, range),
                    style: LineStyle::Dashed,
                    colour: 2,
                },
            ],
            markers: Vec::new(),
        };
        let stem = format!("separate-{:03}", sec.index);
        let narrow_stem = format!("{stem}-narrowband");
        for ext in ["svg", "png"] {
            plot::wavelength_plot(&dir.join(figure_name(prefix, &stem, ext)), &bands)?;
            plot::wavelength_plot(&dir.join(figure_name(prefix, &narrow_stem, ext)), &narrow)?;
            written += 2;
        }
        plot::write_line_csv(
            &dir.join(figure_name(prefix, &stem, "csv")),
            &bands,
            "wavelength_m",
            "level_db",
        )?;
        plot::write_line_csv(
            &dir.join(figure_name(prefix, &narrow_stem, "csv")),
            &narrow,
            "wavelength_m",
            "psd_db_re_1um2_per_cycle_per_m",
        )?;
    }
    Ok(written)
}
