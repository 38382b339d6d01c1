//! `railrough profile`: EN 15610 processing of a direct roughness measurement (trolley,
//! laser or CAT record): spike removal, optional curvature processing, Method A spectra
//! for the same sections and bands as `derive`, against the ISO 3095:2013 limit.

use crate::commands::{
    finite_f64, overlap_fraction, positive_f64, print_json, print_stdout, Context,
};
use anyhow::Context as _;
use railrough::plot::{self, LineStyle, PlotSpec, Series};
use railrough_direct::{
    process_measurement, DirectResult, DirectSection, DirectSettings, MeasurementLine,
    SpikeSettings, CURVATURE_RADIUS_M,
};
use railrough_io::{read_measurement, Measurement};
use railrough_spectra::iso3095_2013_limit;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
The measurement is a CSV with position_m (m, uniformly spaced) and one roughness column per
measurement line across the railhead: roughness_m (m) or roughness_um (um), or several named
roughness_m_<line> / roughness_um_<line>. Each line goes through spike removal (EN 15610 7.2,
on unless --no-spike-removal) and curvature processing (7.3, only with --curvature), then
Method A (7.4.2: linear detrend, Hann window, Annex C band sharing) on the sections of
`derive`: --segments x --segment-length m at --overlap from --start. Each section reports the
bands from a quarter of the segment length down to the shortest whose short edge spans 4
samples, energy-averaged over the lines (7.6), with the ISO 3095:2013 limit.

Exit status:
  0  success
  1  input error: unreadable or invalid measurement, a record too short for one section, or
     an output file that cannot be written
  2  usage error";

/// Options of `railrough profile`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Measurement (CSV) with position_m (m) and roughness_m (m) or roughness_um (um)
    /// columns, or several roughness_m_<line> / roughness_um_<line> columns.
    #[arg(value_name = "MEASUREMENT.CSV")]
    pub measurement: PathBuf,

    /// Segment length in m; wavelengths up to a quarter of it are reported (EN 15610).
    #[arg(long, value_name = "M", default_value = "4", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub segment_length: f64,

    /// Segments per section (a count, at least 1).
    #[arg(long, value_name = "N", default_value_t = 30,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub segments: u32,

    /// Overlap of consecutive segments as a fraction of the segment length, in [0, 0.95).
    #[arg(long, value_name = "FRACTION", default_value = "0.5", value_parser = overlap_fraction,
          allow_negative_numbers = true)]
    pub overlap: f64,

    /// Start of the first section, m of position (default: the first sample's position).
    #[arg(long, value_name = "M", value_parser = finite_f64, allow_negative_numbers = true)]
    pub start: Option<f64>,

    /// Leave out spike removal (EN 15610 7.2).
    #[arg(long)]
    pub no_spike_removal: bool,

    /// Apply curvature processing (EN 15610 7.3): the record as a wheel of
    /// --curvature-radius would ride it. Off by default: it lowers short-wavelength bands
    /// that a wheel cannot follow, which a comparison with the rail itself or with ABA
    /// does not want.
    #[arg(long)]
    pub curvature: bool,

    /// Wheel radius of the curvature processing, m (implies --curvature).
    #[arg(long, value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub curvature_radius: Option<f64>,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Write the roughness map as CSV: one row per section (start_m, end_m in m), one
    /// column per band named L_<wavelength>m, in dB re 1 um.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,

    /// Write each section's band spectrum against the ISO 3095:2013 limit (dB re 1 um over
    /// wavelength in m) to this directory (created if missing), as SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

impl Args {
    /// The processing settings these options ask for.
    pub fn settings(&self) -> DirectSettings {
        DirectSettings {
            segment_length_m: self.segment_length,
            segments: self.segments as usize,
            overlap: self.overlap,
            spike_removal: (!self.no_spike_removal).then(SpikeSettings::default),
            curvature_radius_m: self
                .curvature_radius
                .or(self.curvature.then_some(CURVATURE_RADIUS_M)),
            ..DirectSettings::default()
        }
    }
}

/// The JSON document of `railrough profile --json`.
#[derive(Debug, Serialize)]
struct Report<'a> {
    sections: &'a [DirectSection],
    skipped: &'a [railrough_derive::SkippedSection],
    processing: ProcessingJson<'a>,
    quality: &'a railrough_direct::Quality,
    measurement: MeasurementJson,
    settings: SettingsJson,
}

#[derive(Debug, Serialize)]
struct ProcessingJson<'a> {
    spike_removal: bool,
    /// The criteria used (SI: 1/m, m/m, m), when on.
    spike_settings: Option<SpikeSettings>,
    curvature: bool,
    /// Wheel radius, m, when on.
    curvature_radius_m: Option<f64>,
    /// Per line: the spikes removed and the curvature processing's effect.
    lines: &'a [railrough_direct::LineProcessing],
}

#[derive(Debug, Serialize)]
struct MeasurementJson {
    path: String,
    samples: usize,
    lines: Vec<String>,
    /// Sample spacing, m.
    dx_m: f64,
    /// First position and end of the covered track (last position + one spacing), m.
    first_position_m: f64,
    covered_end_m: f64,
}

#[derive(Debug, Serialize)]
struct SettingsJson {
    /// m
    segment_length_m: f64,
    segments: usize,
    overlap: f64,
    /// m
    section_length_m: f64,
    /// Start of the first section, m.
    start_m: f64,
    detrend: &'static str,
    window: &'static str,
    samples_per_wavelength: f64,
}

/// Reads a measurement file and runs the EN 15610 processing on it.
pub fn process_file(
    path: &Path,
    settings: &DirectSettings,
    start_m: Option<f64>,
) -> anyhow::Result<(Measurement, DirectResult)> {
    let what = || format!("cannot use measurement {}", path.display());
    let m = read_measurement(path).with_context(what)?;
    let lines: Vec<MeasurementLine> = m
        .lines
        .iter()
        .map(|(name, v)| MeasurementLine {
            name: name.clone(),
            values_m: v.clone(),
        })
        .collect();
    let r = process_measurement(m.first_position_m, m.dx_m, &lines, start_m, settings)
        .with_context(what)?;
    Ok((m, r))
}

/// Runs `railrough profile`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let settings = args.settings();
    let (m, r) = process_file(&args.measurement, &settings, args.start)?;
    ctx.progress(format_args!(
        "read {}: {} line(s) of {} samples every {:.4} mm from {:.3} m; {} section(s)",
        args.measurement.display(),
        m.lines.len(),
        m.len(),
        m.dx_m * 1e3,
        m.first_position_m,
        r.sections.len()
    ));
    for p in &r.processing {
        if let Some(s) = &p.spikes {
            ctx.progress(format_args!(
                "line {}: {} spike(s) removed ({} samples)",
                p.name,
                s.spikes.len(),
                s.samples_changed
            ));
        }
    }
    for w in &r.quality.warnings {
        ctx.progress(format_args!("warning: {w}"));
    }
    if let Some(path) = &args.csv {
        write_atomic(path, map_csv(&r.sections).as_bytes())
            .with_context(|| format!("cannot write --csv {}", path.display()))?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        let n = write_plots(dir, &r.sections)?;
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }
    let covered_end_m = m.first_position_m + m.len() as f64 * m.dx_m;
    let start_m = args.start.unwrap_or(m.first_position_m);
    if args.json {
        let report = Report {
            sections: &r.sections,
            skipped: &r.skipped,
            processing: ProcessingJson {
                spike_removal: settings.spike_removal.is_some(),
                spike_settings: settings.spike_removal,
                curvature: settings.curvature_radius_m.is_some(),
                curvature_radius_m: settings.curvature_radius_m,
                lines: &r.processing,
            },
            quality: &r.quality,
            measurement: MeasurementJson {
                path: args.measurement.display().to_string(),
                samples: m.len(),
                lines: m.lines.iter().map(|l| l.0.clone()).collect(),
                dx_m: m.dx_m,
                first_position_m: m.first_position_m,
                covered_end_m,
            },
            settings: SettingsJson {
                segment_length_m: settings.segment_length_m,
                segments: settings.segments,
                overlap: settings.overlap,
                section_length_m: settings.sections().section_length_m(),
                start_m,
                detrend: "linear",
                window: "hann",
                samples_per_wavelength: settings.samples_per_wavelength,
            },
        };
        return print_json(&report);
    }
    print_stdout(&text_report(&args, &m, &r)?)
}

fn text_report(args: &Args, m: &Measurement, r: &DirectResult) -> anyhow::Result<String> {
    let mut s = String::new();
    writeln!(
        s,
        "{}: {} line(s), {} samples every {:.4} mm; spike removal {}, curvature processing {}",
        args.measurement.display(),
        m.lines.len(),
        m.len(),
        m.dx_m * 1e3,
        if r.settings.spike_removal.is_some() {
            "on"
        } else {
            "off"
        },
        match r.settings.curvature_radius_m {
            Some(radius) => format!("on (R = {radius} m)"),
            None => "off".to_string(),
        }
    )?;
    for sec in &r.sections {
        writeln!(
            s,
            "\nsection {}: {:.2}-{:.2} m, {} segments, {} band(s) above the ISO 3095:2013 limit",
            sec.index, sec.start_m, sec.end_m, sec.segments_used, sec.bands_above_limit
        )?;
        writeln!(
            s,
            "  {:>10}  {:>9}  {:>9}  {:>10}",
            "band (m)", "L (dB)", "limit", "exceed."
        )?;
        for b in &sec.bands {
            let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:+.1}"));
            writeln!(
                s,
                "  {:>10}  {:>9.2}  {:>9}  {:>10}",
                b.wavelength_m,
                b.level_db,
                opt(b.limit_db),
                opt(b.exceedance_db)
            )?;
        }
    }
    for sk in &r.skipped {
        writeln!(
            s,
            "\nskipped {:.2}-{:.2} m: {}",
            sk.start_m, sk.end_m, sk.reason
        )?;
    }
    for w in &r.quality.warnings {
        writeln!(s, "warning: {w}")?;
    }
    Ok(s)
}

fn map_csv(sections: &[DirectSection]) -> String {
    let mut s = String::from("start_m,end_m");
    let Some(first) = sections.first() else {
        s.push('\n');
        return s;
    };
    for b in &first.bands {
        s.push_str(&format!(",L_{}m", b.wavelength_m));
    }
    s.push('\n');
    for sec in sections {
        s.push_str(&format!("{},{}", sec.start_m, sec.end_m));
        for b in &sec.bands {
            s.push_str(&format!(",{:.3}", b.level_db));
        }
        s.push('\n');
    }
    s
}

fn write_plots(dir: &Path, sections: &[DirectSection]) -> anyhow::Result<usize> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create --plot folder {}", dir.display()))?;
    let limit: Vec<(f64, f64)> = iso3095_2013_limit()
        .iter()
        .map(|(b, l)| (b.nominal_wavelength_m(), l))
        .collect();
    let mut n = 0;
    for sec in sections {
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
            plot_atomic(&path, |p| Ok(plot::wavelength_plot(p, &spec)?))?;
            n += 1;
        }
    }
    Ok(n)
}

/// Writes `bytes` to `path` through the shared atomic output ([`railrough::output::write_file`]):
/// a temporary file in the same folder, renamed over `path` when complete, removed if the
/// run is interrupted.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(railrough::output::write_file(path, "the output", |w| {
        w.write_all(bytes)
    })?)
}

/// Draws a figure with `draw`; the plot module writes every figure atomically (temporary
/// file in the same folder, renamed when complete), so this only names the step.
pub fn plot_atomic(
    path: &Path,
    draw: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    draw(path)
}
