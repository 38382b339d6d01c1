//! `railrough separate`: wheel and rail roughness separated by synchronous averaging over
//! whole wheel revolutions (paper Section 5), for consecutive sections of track.

use crate::commands::common_args::RecordingArgs;
use crate::commands::derive::channel_suffix;
use crate::commands::report::print_read_summary;
use crate::commands::{events, lib, model::load_model, positive_f64, print_channels, Context};
use anyhow::Context as _;
use railrough::figures;
use railrough::{SeparateOptions, WheelOutReport};
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Each section averages --revolutions whole wheel revolutions of the circumference
pi x wheel diameter (the model's wheel_diameter, or --wheel-diameter), from --start onwards;
sections follow each other, each N x C x (1 + the circumference search) long (62.51 m for
18 revolutions of a 1.1 m wheel), and the roughness spectra of each are taken over the
usual --segments x --segment-length m from its start (62 m). Unless
--no-estimate-circumference is given, the circumference is estimated from the recording
(the maximum periodic energy within +-0.5 %) and used when the periodicity is clear and the
estimate gains over the nominal value; the report says which was used and why.

Per section: rail (time-domain subtraction of the repeat-extended wheel average), wheel
(the repeat-extended average), combined (no separation) and the rail by energy (PSD)
subtraction, in one-third-octave bands of wavelength (dB re 1 um), with the ISO 3095:2013
limit. Band levels are corrected for the comb filter's 1/N leak of random rail roughness
into the wheel estimate (--no-leak-correction: as the paper, uncorrected). The comb
diagnostic per band gives the theoretical broadband rejection 10 lg(1/N) and the
non-synchronous content found in the wheel estimate; a band is flagged (!) when that content
is within 6 dB of the rail level: a rail corrugation close to a multiple of the wheel's
rotation frequency was probably taken for wheel roughness, and the rail band is low.

--wheel-out writes the energy average of the wheel band levels over all separated sections
(JSON, kind \"railrough-wheel-spectrum\"), for `railrough derive --wheel-spectrum`. With
several --accel-column channels it writes one file per channel (each channel's axle box
sees its own wheel), named with the channel label in front: `--wheel-out out/wheel.json`
with channels left and right writes out/left-wheel.json and out/right-wheel.json.

A section with a recording fault anywhere in its revolutions is skipped, as is the
remainder at the end; both are listed with the reason.

Exit status:
  0  success (also when some sections are skipped; they are reported)
  1  input error: unreadable or invalid recording or model, a recording too short for one
     section, no section usable, or an output file that cannot be written
  2  usage error (unknown option, missing or malformed value)";

/// Options of `railrough separate`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: RecordingArgs,

    /// Whole wheel revolutions averaged per section (a count, at least 2).
    #[arg(long, value_name = "N", default_value_t = 18,
          value_parser = clap::value_parser!(u32).range(2..=100_000))]
    pub revolutions: u32,

    /// Nominal wheel diameter in m (default: the model file's wheel_diameter); the
    /// circumference is pi x this.
    #[arg(long, value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub wheel_diameter: Option<f64>,

    /// Use the nominal circumference as it is, without estimating it from the recording.
    #[arg(long)]
    pub no_estimate_circumference: bool,

    /// Half-width of the circumference search, in percent of the nominal circumference, in
    /// (0, 5].
    #[arg(long, value_name = "PERCENT", default_value = "0.5", value_parser = search_percent,
          allow_negative_numbers = true)]
    pub circumference_search: f64,

    /// Report the band levels as derived, without the correction for the comb filter's 1/N
    /// leak of rail roughness into the wheel estimate.
    #[arg(long)]
    pub no_leak_correction: bool,

    /// Segment length in m; wavelengths up to a quarter of it are reported (EN 15610).
    #[arg(long, value_name = "M", default_value = "4", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub segment_length: f64,

    /// Segments per section for the spectra (a count, at least 1).
    #[arg(long, value_name = "N", default_value_t = 30,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub segments: u32,

    /// Write the wheel roughness spectrum (energy average of the sections' wheel band
    /// levels, dB re 1 um) to this JSON file, for `railrough derive --wheel-spectrum`;
    /// with several channels one file per channel, the label in front of the file name
    /// (LABEL-WHEEL.JSON).
    #[arg(long, value_name = "WHEEL.JSON")]
    pub wheel_out: Option<PathBuf>,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Include the narrowband roughness PSDs (wavelength in m; rail, wheel, combined and
    /// PSD-subtraction rail in m^2 per cycle/m, as derived) in the output; they are large.
    #[arg(long)]
    pub narrowband: bool,

    /// Write figures to this directory (created if missing): per section the wheel, rail,
    /// combined and PSD-subtraction rail band spectra against the ISO 3095:2013 limit (dB re
    /// 1 um over wavelength in m), and their narrowband PSDs (dB re 1 um^2/(cycle/m) over
    /// wavelength in m, both axes logarithmic); SVG and PNG, the first 12 sections unless
    /// --plot-sections; file names start with the channel label when there are several.
    /// Beside each figure its curves as CSV of the same name (series, wavelength_m, and
    /// level_db or psd_db_re_1um2_per_cycle_per_m).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,

    /// With --plot, draw every section's figures however many sections there are.
    #[arg(long, requires = "plot")]
    pub plot_sections: bool,

    /// Write the long band table as CSV: one row per channel x section x component (rail,
    /// wheel, combined) x band with channel, section, start_m and end_m (m), speed_mps
    /// (m/s), component, wavelength_m (m), level_db, limit_db (dB re 1 um), exceedance_db
    /// (dB), resolved and trustworthy (false where the comb diagnostic flags the band or
    /// the level is a floor).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// clap value parser: a search half-width in percent, in (0, 5].
fn search_percent(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v > 0.0 && v <= 5.0 {
        Ok(v)
    } else {
        Err(format!(
            "{v} is not allowed: the search half-width is a percentage in (0, 5], e.g. 0.5"
        ))
    }
}

/// Runs `railrough separate`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let inputs = [
        ("the recording", args.input.recording.as_path()),
        ("--model", args.input.model.as_path()),
    ];
    let columns = args.input.columns()?;
    // One wheel file per channel (the label in front of the name when there are several).
    let wheel_paths: Vec<PathBuf> = match &args.wheel_out {
        Some(p) => wheel_out_paths(p, &columns.accel_column)?,
        None => Vec::new(),
    };
    let outputs: Vec<(&str, &Path)> = wheel_paths
        .iter()
        .map(|p| ("--wheel-out", p.as_path()))
        .chain(args.csv.as_deref().map(|p| ("--csv", p)))
        .collect();
    railrough::output::refuse_clashes(&inputs, &outputs)?;
    // Created now, so that an unwritable --wheel-out fails before the separation.
    let wheel_files = wheel_paths
        .iter()
        .map(|p| Ok(railrough::output::OutputFile::create(p, "--wheel-out")?))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let csv_out = match &args.csv {
        Some(p) => Some(railrough::output::OutputFile::create(p, "--csv")?),
        None => None,
    };
    let model = load_model(&args.input.model)?;
    let options = SeparateOptions {
        speed: args.input.speed,
        time_column: columns.time_column.clone(),
        accel_column: None,
        position_column: columns.position_column.clone(),
        speed_column: columns.speed_column.clone(),
        delimiter: columns.delimiter.map(|d| d.name().to_string()),
        start: args.input.start,
        revolutions: args.revolutions,
        wheel_diameter: args.wheel_diameter,
        no_estimate_circumference: args.no_estimate_circumference,
        circumference_search: args.circumference_search,
        no_leak_correction: args.no_leak_correction,
        segment_length: args.segment_length,
        segments: args.segments,
        // The narrowband PSDs are kept only when reported or plotted.
        narrowband: args.narrowband || args.plot.is_some(),
    };
    let mut read = None;
    let mut d = railrough::separate_channels_file(
        &args.input.recording,
        &model,
        &options,
        &columns.accel_column,
        &mut events(ctx, &mut read),
    )
    .map_err(lib)?;
    let st = &d.channels[0].report.settings;
    print_read_summary(
        ctx,
        &args.input.recording,
        read,
        &format!(
            "; {} revolutions of a {:.4} m wheel per section",
            st.revolutions, st.nominal_circumference_m
        ),
    );
    for c in &d.channels {
        ctx.progress(format_args!(
            "separated {} section(s), {} skipped{}",
            c.report.sections.len(),
            c.report.skipped.len(),
            channel_suffix(&d, &c.label)
        ));
    }

    let multi = d.is_multi();
    for ((c, path), mut file) in d.channels.iter_mut().zip(&wheel_paths).zip(wheel_files) {
        let r = &mut c.report;
        let w = r.wheel_spectrum().ok_or_else(|| {
            anyhow::anyhow!(
                "no separated section to store{}",
                if multi {
                    format!(" for channel {}", c.label)
                } else {
                    String::new()
                }
            )
        })?;
        let mut text = serde_json::to_string_pretty(&w)?;
        text.push('\n');
        file.writer()
            .write_all(text.as_bytes())
            .with_context(|| format!("cannot write --wheel-out {}", path.display()))?;
        file.commit()?;
        ctx.progress(format_args!(
            "wrote the wheel spectrum ({} bands, {} section(s)) to {}",
            w.bands.len(),
            r.sections.len(),
            path.display()
        ));
        r.wheel_out = Some(WheelOutReport {
            path: path.display().to_string(),
            sections_averaged: r.sections.len(),
            bands: w.bands.len(),
        });
    }
    if let (Some(path), Some(mut out)) = (&args.csv, csv_out) {
        out.writer()
            .write_all(d.band_table_csv().as_bytes())
            .context("cannot write --csv")?;
        out.commit()?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        let mut n = 0;
        for c in &d.channels {
            let prefix = if d.is_multi() { c.label.as_str() } else { "" };
            n += figures::separate_figures(dir, &c.report, prefix, args.plot_sections)
                .map_err(lib)?;
        }
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }
    if !args.narrowband {
        for c in &mut d.channels {
            for s in &mut c.report.sections {
                s.narrowband = None;
            }
        }
    }
    let model_name = args.input.model.display().to_string();
    print_channels(&d, args.json, |_, report| {
        Ok(report.summary_text(&model_name))
    })
}

/// The --wheel-out file of each channel named by `specs` (`COLUMN` or `LABEL=COLUMN`):
/// `path` itself for one channel, `LABEL-NAME` beside it for each of several.
fn wheel_out_paths(path: &Path, specs: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    let channels = railrough::parse_channels(specs).map_err(lib)?;
    if channels.len() <= 1 {
        return Ok(vec![path.to_path_buf()]);
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(channels
        .iter()
        .map(|c| path.with_file_name(format!("{}-{name}", c.label)))
        .collect())
}
