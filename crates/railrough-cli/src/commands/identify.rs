//! `railrough identify`: track foundation stiffness k'_f and damping c'_f per section, from
//! the P2 resonance in the axle-box acceleration spectrum (paper Section 4).

use crate::commands::common_args::RecordingArgs;
use crate::commands::derive::channel_suffix;
use crate::commands::report::print_read_summary;
use crate::commands::{
    events, lib, model::load_model, overlap_fraction, positive_f64, print_channels, Context,
};
use anyhow::Context as _;
use railrough::figures;
use railrough::{BandTerm, IdentifyOptions};
use railrough_fit::MAX_ROUGHNESS_ORDER;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Sections of --segments x --segment-length m at --overlap follow each other from --start
(30 x 8 m at 50 % = 124 m by default, the paper's Section 4.1). For each, the Welch spectrum
of the axle-box acceleration is fitted in log magnitude by 2 ln|H(f)| of the model (paper
Eq. (2)) plus a roughness model (a polynomial in ln f of --roughness-order, and by default a
term for the 3 dB steps of a roughness given as one-third-octave band levels), over the
foundation stiffness and damping; every other parameter comes from the model file, whose
foundation values are only the starting point. The fit window runs from 0.7 to 4 times the
P2 peak detected in the spectrum, unless --fmin and --fmax fix it.

Each section reports the values with standard errors (from the Jacobian, allowing for the
correlation of neighbouring Hann lines), the residual, the iterations, the termination
reason, the window, the detected peak, the Cano et al. single-mass estimate as a baseline,
and trustworthy = false with warnings when there is no clear peak, P2 is heavily damped, a
parameter ends at a bound, the fit fails or the residual is too large. `railrough derive
--track` reads the JSON and uses the trustworthy sections.

Exit status:
  0  success (also when some sections are skipped or untrustworthy; they are reported)
  1  input error: unreadable or invalid recording or model, a recording too short for one
     section, a train that never moves, no section usable, or a figure that cannot be written
  2  usage error (unknown option, missing or malformed value)";

/// The model file's foundation only seeds the fit, which the shared model help does not say.
const MODEL_HELP: &str = "Model file (TOML) with [vehicle] and [track] tables, SI units; its \
foundation values are the starting point of the fit";

/// Options of `railrough identify`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
#[command(mut_arg("model", |a| a.help(MODEL_HELP)))]
pub struct Args {
    #[command(flatten)]
    pub input: RecordingArgs,

    /// Segment length in m; the spectrum's line spacing is the speed divided by it (2.5 Hz
    /// for 8 m at 20 m/s).
    #[arg(long, value_name = "M", default_value = "8", value_parser = positive_f64,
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

    /// Fit one roughness model only: a polynomial in ln f of this order (a count, 0 to 3; 0
    /// is the paper's plain scale factor, 1 a power law) in the reference window. Without
    /// it, polynomials of order 1 to 3, broken power laws and the ISO 3095 limit shape are
    /// fitted in five windows, weighted by an information criterion, and their spread
    /// counts in the standard error.
    #[arg(long, value_name = "N",
          value_parser = clap::value_parser!(u8).range(0..=MAX_ROUGHNESS_ORDER as i64))]
    pub roughness_order: Option<u8>,

    /// How the one-third-octave band structure of the roughness enters the fit: "steps"
    /// (one term for the 3 dB density steps of a spectrum given as band levels), "none"
    /// (a smooth polynomial only) or "offsets" (a free level per band).
    #[arg(long, value_name = "TERM", default_value = "steps", value_parser = band_term)]
    pub roughness_bands: BandTerm,

    /// Lower edge of the fit window in Hz; with --fmax it replaces the default window of
    /// 0.7 to 4 times the detected peak.
    #[arg(long, value_name = "HZ", value_parser = positive_f64, allow_negative_numbers = true,
          requires = "fmax")]
    pub fmin: Option<f64>,

    /// Upper edge of the fit window in Hz (with --fmin).
    #[arg(long, value_name = "HZ", value_parser = positive_f64, allow_negative_numbers = true,
          requires = "fmin")]
    pub fmax: Option<f64>,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Write the identification table as CSV: one row per channel x section with channel,
    /// section, start_m and end_m (m), speed_mps (m/s), the identified values (the model
    /// keys, SI units), their standard errors, fitted_p2_hz and detected_peak_hz (Hz),
    /// residual_rms_db (dB), converged and trustworthy (true/false).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,

    /// Write per section the ABA spectrum (dB re 1 (m/s^2)^2/Hz over frequency in Hz, log
    /// axis) with the fitted and the starting transfer function scaled by the fitted
    /// roughness, and the fit window marked (the paper's Fig. 2(a)), to this directory
    /// (created if missing); SVG and PNG, the first 12 sections unless --plot-sections;
    /// file names start with the channel label when there are several. Beside each figure
    /// its curves as CSV of the same name (series, frequency_hz, aba_psd_db; the fit
    /// window as marker rows).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,

    /// With --plot, draw every section's figure however many sections there are.
    #[arg(long, requires = "plot")]
    pub plot_sections: bool,
}

/// clap value parser: the band term by name.
fn band_term(s: &str) -> Result<BandTerm, String> {
    match s.trim() {
        "steps" => Ok(BandTerm::Steps),
        "none" => Ok(BandTerm::None),
        "offsets" => Ok(BandTerm::Offsets),
        other => Err(format!(
            "'{other}' is not a band term: use steps, none or offsets"
        )),
    }
}

/// Runs `railrough identify`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let inputs = [
        ("the recording", args.input.recording.as_path()),
        ("--model", args.input.model.as_path()),
    ];
    let outputs: Vec<(&str, &Path)> = args
        .csv
        .as_deref()
        .map(|p| ("--csv", p))
        .into_iter()
        .collect();
    railrough::output::refuse_clashes(&inputs, &outputs)?;
    let csv_out = match &args.csv {
        Some(p) => Some(railrough::output::OutputFile::create(p, "--csv")?),
        None => None,
    };
    let model = load_model(&args.input.model)?;
    let columns = args.input.columns()?;
    let options = IdentifyOptions {
        speed: args.input.speed,
        time_column: columns.time_column.clone(),
        accel_column: None,
        position_column: columns.position_column.clone(),
        speed_column: columns.speed_column.clone(),
        delimiter: columns.delimiter.map(|d| d.name().to_string()),
        start: args.input.start,
        segment_length: args.segment_length,
        segments: args.segments,
        overlap: args.overlap,
        roughness_order: args.roughness_order,
        roughness_bands: args.roughness_bands,
        fmin: args.fmin,
        fmax: args.fmax,
    };
    let mut read = None;
    let (mut d, identified) = railrough::identify_channels_file(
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
        let untrusted = c.report.sections.iter().filter(|s| !s.trustworthy).count();
        ctx.progress(format_args!(
            "identified {} section(s) ({untrusted} not trustworthy), {} skipped{}",
            c.report.sections.len(),
            c.report.skipped.len(),
            channel_suffix(&d, &c.label)
        ));
    }
    if let (Some(path), Some(mut out)) = (&args.csv, csv_out) {
        out.writer()
            .write_all(d.section_table_csv().as_bytes())
            .context("cannot write --csv")?;
        out.commit()?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        let mut n = 0;
        for (c, sections) in d.channels.iter().zip(&identified) {
            let prefix = if d.is_multi() { c.label.as_str() } else { "" };
            n += figures::identify_figures(dir, sections, &model, prefix, args.plot_sections)
                .map_err(lib)?;
        }
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }
    print_channels(&d, args.json, |i, report| {
        Ok(report.summary_text(&identified[i]))
    })
}
