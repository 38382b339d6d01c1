//! `railrough derive`: rail roughness spectra for consecutive sections of track, by the
//! paper's Section 2.1 procedure (distance-aligned Hann segments, Eq. (1) per periodogram at
//! the segment's own speed, averaged, one-third-octave bands against the ISO 3095:2013
//! limit).

use crate::commands::common_args::RecordingArgs;
use crate::commands::report::print_read_summary;
use crate::commands::{
    events, lib, model::load_model, overlap_fraction, positive_f64, print_channels, Context,
};
use anyhow::Context as _;
use railrough::figures;
use railrough::DeriveOptions;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Sections of --segments x --segment-length m at --overlap follow each other from --start
(30 x 4 m at 50 % = 62 m by default). Each section reports the one-third-octave bands from
the band centred at a quarter of the segment length (1 m for 4 m segments) down to the
shortest whose short-wavelength edge spans 4 samples at the section's mean speed, with the
ISO 3095:2013 limit and the exceedance. Segments hit by a recording fault (time gap, NaN,
clipping, stop, reversing) are left out and listed; a section with fewer than half of its
segments usable, and the remainder shorter than a section at the end, are listed as skipped.

Exit status:
  0  success (also when some sections are skipped; they are reported)
  1  input error: unreadable or invalid recording, model, --track or --wheel-spectrum file,
     a recording too short for one section, a train that never moves, time going backwards,
     no section usable, or an output file that cannot be written
  2  usage error (unknown option, missing or malformed value)";

/// derive reads any file format and length, so its recording help says more than the shared one.
const RECORDING_HELP: &str = "Recording (CSV; Parquet when named .parquet or .pq, in builds \
with the `parquet` feature) with columns time_s (s), accel_mps2 (m/s^2) and position_m (m) or \
speed_mps (m/s); extra columns are ignored. Read in chunks, so its length is not limited by \
memory";

/// Options of `railrough derive`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
#[command(mut_arg("recording", |a| a.help(RECORDING_HELP)))]
pub struct Args {
    #[command(flatten)]
    pub input: RecordingArgs,

    /// Segment length in m; wavelengths up to a quarter of it are reported (EN 15610).
    #[arg(long, value_name = "M", default_value = "4", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub segment_length: f64,

    /// Segments per section (a count, at least 1).
    #[arg(long, value_name = "N", default_value_t = 30,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub segments: u32,

    /// Overlap of consecutive segments as a fraction of the segment length, in [0, 0.95)
    /// (0.5 = 50 %).
    #[arg(long, value_name = "FRACTION", default_value = "0.5", value_parser = overlap_fraction,
          allow_negative_numbers = true)]
    pub overlap: f64,

    /// Track foundation per section from `railrough identify --json` output (JSON with
    /// sections of start_m and end_m in m, foundation_stiffness in N/m^2,
    /// foundation_damping in N s/m^2, trustworthy): each section uses the trustworthy
    /// identified stretch overlapping it most, and the model file's foundation where there
    /// is none.
    #[arg(long, value_name = "IDENTIFIED.JSON")]
    pub track: Option<PathBuf>,

    /// Wheel roughness spectrum (JSON written by `railrough separate`, band levels in dB re
    /// 1 um) to energy-subtract from every section's band levels.
    #[arg(long, value_name = "WHEEL.JSON")]
    pub wheel_spectrum: Option<PathBuf>,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Write the long band table as CSV: one row per channel x section x band with channel,
    /// section, start_m and end_m (m), speed_mps (m/s), wavelength_m (m), level_db,
    /// limit_db (dB re 1 um), exceedance_db (dB), resolved and trustworthy (true/false).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,

    /// Write figures to this directory (created if missing): with several sections a heat
    /// map of band level along the track (position in m) and one of the exceedance of the
    /// ISO 3095:2013 limit, and each section's band spectrum against the limit (dB re 1 um
    /// over wavelength in m; by default only up to 12 sections, see --plot-sections); SVG
    /// and PNG, file names starting with the channel label when there are several. Beside
    /// each figure its numbers as CSV of the same name: a map's cells (section, start_m,
    /// end_m, wavelength_m, level_db or exceedance_db, and why a cell is missing), a
    /// spectrum's curves (series, wavelength_m, level_db).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,

    /// With --plot, draw every section's spectrum however many sections there are.
    #[arg(long, requires = "plot")]
    pub plot_sections: bool,

    /// Include each section's narrowband roughness PSD (wavelength in m, density in m^2 per
    /// cycle/m, before any wheel subtraction) in the output; it is large.
    #[arg(long)]
    pub narrowband: bool,

    /// Divide each periodogram line by |H|^2 at the line itself (the paper's Eq. (1)
    /// literally) instead of by |H|^2 averaged under the Hann window's spectral kernel (the
    /// default, which removes a bias of up to about 1 dB where P2 falls in a band of only one
    /// or two lines).
    #[arg(long)]
    pub point_h: bool,
}

/// Runs `railrough derive`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let mut inputs = vec![
        ("the recording", args.input.recording.as_path()),
        ("--model", args.input.model.as_path()),
    ];
    inputs.extend(args.track.as_deref().map(|p| ("--track", p)));
    inputs.extend(
        args.wheel_spectrum
            .as_deref()
            .map(|p| ("--wheel-spectrum", p)),
    );
    let outputs: Vec<(&str, &Path)> = args
        .csv
        .as_deref()
        .map(|p| ("--csv", p))
        .into_iter()
        .collect();
    railrough::output::refuse_clashes(&inputs, &outputs)?;
    // Created now, so that an unwritable --csv fails before the derivation.
    let csv_out = match &args.csv {
        Some(p) => Some(railrough::output::OutputFile::create(p, "--csv")?),
        None => None,
    };
    let model = load_model(&args.input.model)?;
    let columns = args.input.columns()?;
    let options = DeriveOptions {
        segment_length: args.segment_length,
        segments: args.segments,
        overlap: args.overlap,
        track: args.track.clone(),
        wheel_spectrum: args.wheel_spectrum.clone(),
        narrowband: args.narrowband,
        point_h: args.point_h,
        ..columns.derive_options(&args.input, None)
    };
    let mut read = None;
    let mut d = railrough::derive_channels_file(
        &args.input.recording,
        &model,
        &options,
        &columns.accel_column,
        &mut events(ctx, &mut read),
    )
    .map_err(lib)?;
    for c in &mut d.channels {
        c.report = c.report.clone().with_model_path(&args.input.model);
    }
    print_read_summary(ctx, &args.input.recording, read, "");
    for c in &d.channels {
        ctx.progress(format_args!(
            "derived {} section(s), {} skipped{}",
            c.report.sections.len(),
            c.report.skipped.len(),
            channel_suffix(&d, &c.label)
        ));
    }

    if let (Some(path), Some(mut out)) = (&args.csv, csv_out) {
        out.writer()
            .write_all(d.band_table_csv().as_bytes())
            .context("cannot write --csv")?;
        out.commit()?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        let wheel = match &args.wheel_spectrum {
            Some(p) => Some(railrough::read_wheel_spectrum(p, &model, &mut |_| {}).map_err(lib)?),
            None => None,
        };
        let mut n = 0;
        for c in &d.channels {
            let per_section = args.plot_sections
                || c.report.sections.len() <= figures::DEFAULT_MAX_SECTION_FIGURES;
            let prefix = if d.is_multi() { c.label.as_str() } else { "" };
            n += figures::derive_figures(dir, &c.report, wheel.as_ref(), prefix, per_section)
                .map_err(lib)?;
        }
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }
    print_channels(&d, args.json, |_, report| Ok(report.summary_text()))
}

/// " (channel LABEL)" when several channels were derived, else nothing.
pub fn channel_suffix<R>(d: &railrough::Channels<R>, label: &str) -> String {
    if d.channels.len() > 1 {
        format!(" (channel {label})")
    } else {
        String::new()
    }
}
