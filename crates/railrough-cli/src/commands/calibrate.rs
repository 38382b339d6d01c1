//! `railrough calibrate`: on a reference stretch with both an ABA recording and a direct
//! measurement, fit the model values ABA cannot know by itself (contact stiffness, wheel
//! mass) and write a calibrated model file.

use crate::commands::common_args::RecordingArgs;
use crate::commands::model::load_model;
use crate::commands::profile::write_atomic;
use crate::commands::{finite_f64, overlap_fraction, positive_f64, print_json, print_stdout};
use crate::commands::{lib, Context};
use anyhow::Context as _;
use railrough::{CalibrateOptions, DeriveOptions};
use railrough_direct::{
    CalibrationParameter, CalibrationSettings, DirectSettings, SpikeSettings, CURVATURE_RADIUS_M,
};
use std::path::PathBuf;

const AFTER_HELP: &str = "\
The recording is derived as `railrough derive` does (same sections and bands) with trial
values of the --fit parameters, and the direct measurement is processed as `railrough
profile` does into the same sections; the fit minimises the RMS over sections and bands of
the level difference (dB). Each value is searched over a factor --max-factor either side of
the model file's (log-spaced scan, then golden-section refinement). The foundation is the
model file's: calibrate on a stretch whose track is known, or identified first.

The calibrated model file is the input model with the fitted values replaced.

Exit status:
  0  success
  1  input error: unreadable or invalid recording, model or measurement, no overlapping
     section, or an output file that cannot be written
  2  usage error";

/// A parameter of `--fit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FitParameter {
    /// `[track] contact_stiffness`, N/m.
    ContactStiffness,
    /// `[vehicle] wheel_mass`, kg.
    WheelMass,
}

impl From<FitParameter> for CalibrationParameter {
    fn from(p: FitParameter) -> Self {
        match p {
            FitParameter::ContactStiffness => CalibrationParameter::ContactStiffness,
            FitParameter::WheelMass => CalibrationParameter::WheelMass,
        }
    }
}

/// Options of `railrough calibrate`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: RecordingArgs,

    /// Direct measurement of the same stretch (CSV: position_m and roughness_m or
    /// roughness_um columns, as `railrough profile` reads).
    #[arg(long, value_name = "MEASUREMENT.CSV")]
    pub direct: PathBuf,

    /// m added to every direct position to give the recording's position.
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite_f64,
          allow_negative_numbers = true)]
    pub direct_offset: f64,

    /// Model values to fit, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "contact-stiffness"
    )]
    pub fit: Vec<FitParameter>,

    /// Calibrated model file to write (TOML).
    #[arg(long, value_name = "MODEL.TOML")]
    pub out: PathBuf,

    /// Search range: each value between the model file's divided and multiplied by this.
    #[arg(long, value_name = "FACTOR", default_value = "3", value_parser = positive_f64)]
    pub max_factor: f64,

    /// Segment length in m, as `derive`.
    #[arg(long, value_name = "M", default_value = "4", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub segment_length: f64,

    /// Segments per section, as `derive`.
    #[arg(long, value_name = "N", default_value_t = 30,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub segments: u32,

    /// Overlap of consecutive segments, fraction in [0, 0.95).
    #[arg(long, value_name = "FRACTION", default_value = "0.5", value_parser = overlap_fraction,
          allow_negative_numbers = true)]
    pub overlap: f64,

    /// Leave out spike removal on the direct measurement.
    #[arg(long)]
    pub no_spike_removal: bool,

    /// Apply curvature processing (EN 15610 7.3, R = 0.375 m) to the direct measurement.
    #[arg(long)]
    pub curvature: bool,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,
}

/// Runs `railrough calibrate`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let model = load_model(&args.input.model)?;
    let columns = args.input.columns()?;
    let options = CalibrateOptions {
        derive: DeriveOptions {
            segment_length: args.segment_length,
            segments: args.segments,
            overlap: args.overlap,
            ..columns.derive_options(&args.input, columns.single_accel_column()?)
        },
        direct: DirectSettings {
            spike_removal: (!args.no_spike_removal).then(SpikeSettings::default),
            curvature_radius_m: args.curvature.then_some(CURVATURE_RADIUS_M),
            ..DirectSettings::default()
        },
        direct_offset_m: args.direct_offset,
        calibration: CalibrationSettings {
            parameters: args.fit.iter().map(|&p| p.into()).collect(),
            max_factor: args.max_factor,
            ..CalibrationSettings::default()
        },
    };
    let mut r = railrough::calibrate_file(
        &args.input.recording,
        &args.input.model,
        &model,
        &args.direct,
        &options,
        &mut |line| ctx.progress(line),
    )
    .map_err(lib)?;
    write_atomic(&args.out, r.model_file_text().as_bytes())
        .with_context(|| format!("cannot write --out {}", args.out.display()))?;
    r.out = args.out.display().to_string();
    ctx.progress(format_args!("wrote {}", args.out.display()));
    for p in &r.calibration.parameters {
        if p.at_bound {
            ctx.progress(format_args!(
                "warning: {} ended at the edge of the search range (x{:.3}); the value may \
                 lie outside it (raise --max-factor)",
                p.key, p.ratio
            ));
        }
    }
    if args.json {
        return print_json(&r);
    }
    print_stdout(&r.summary_text())
}
