//! `railrough profile`: EN 15610 processing of a direct roughness measurement (trolley,
//! laser or CAT record): spike removal, optional curvature processing, Method A spectra
//! for the same sections and bands as `derive`, against the ISO 3095:2013 limit.

use crate::commands::{
    finite_f64, lib, overlap_fraction, positive_f64, print_json, print_stdout, Context,
};
use anyhow::Context as _;
use railrough_direct::{DirectSettings, SpikeSettings, CURVATURE_RADIUS_M};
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

/// Runs `railrough profile`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let r =
        railrough::profile_file(&args.measurement, &args.settings(), args.start).map_err(lib)?;
    let m = &r.measurement;
    ctx.progress(format_args!(
        "read {}: {} line(s) of {} samples every {:.4} mm from {:.3} m; {} section(s)",
        m.path,
        m.lines.len(),
        m.samples,
        m.dx_m * 1e3,
        m.first_position_m,
        r.sections.len()
    ));
    for p in &r.processing.lines {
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
        write_atomic(path, r.map_csv().as_bytes())
            .with_context(|| format!("cannot write --csv {}", path.display()))?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        let n = r.write_figures(dir).map_err(lib)?;
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }
    if args.json {
        return print_json(&r);
    }
    print_stdout(&r.summary_text())
}

/// Writes `bytes` to `path` through the shared atomic output ([`railrough::output::write_file`]):
/// a temporary file in the same folder, renamed over `path` when complete, removed if the
/// run is interrupted.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(railrough::output::write_file(path, "the output", |w| {
        w.write_all(bytes)
    })?)
}
