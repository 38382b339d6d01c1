//! `railrough model`: the P2 resonance, the static track stiffness and |H(f)| of a model
//! ([`railrough::model_report`]); for the layered tracks also the pinned-pinned and
//! rail-seat resonances and the peaks of the rail receptance.

use crate::commands::{lib, positive_f64, print_json, print_stdout, Context};
use anyhow::Context as _;
use railrough::{write_transfer_csv, write_transfer_figure, Model, ModelReportOptions};
use std::path::{Path, PathBuf};

/// Options of `railrough model`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Every model-file key with its unit and allowed range: `railrough keys`. \
                        A simulation file serves as a model file (its [vehicle] and [track])."
)]
pub struct Args {
    /// Model file (TOML) with [vehicle] and [track] tables, SI units (or a simulation file).
    #[arg(long, value_name = "PATH")]
    pub model: PathBuf,

    /// Train speed in m/s, for the roughness wavelengths that excite P2.
    #[arg(long, value_name = "M/S", default_value = "20", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub speed: f64,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Plot |H| in dB re 1 (m/s^2)/m against frequency in Hz (log axis), with P2 marked
    /// (on the discrete track the bay average with its minimum and maximum over the
    /// wheel's position in the bay). A folder (no extension), as for the other commands:
    /// transfer-function.svg, .png and the .csv behind them; or one file, SVG, or PNG if
    /// the path ends in .png.
    #[arg(long, value_name = "DIR|PATH")]
    pub plot: Option<PathBuf>,

    /// Lowest frequency of the |H| table and plot, Hz (--fmin elsewhere is a fit window,
    /// so the table's range has its own name; --fmin is still read here).
    #[arg(long = "from-hz", alias = "fmin", value_name = "HZ", default_value = "5",
          value_parser = positive_f64, allow_negative_numbers = true)]
    pub fmin: f64,

    /// Highest frequency of the |H| table and plot, Hz (old spelling --fmax still read).
    #[arg(long = "to-hz", alias = "fmax", value_name = "HZ", default_value = "5000",
          value_parser = positive_f64, allow_negative_numbers = true)]
    pub fmax: f64,

    /// Number of log-spaced frequencies in the |H| table (a count, at least 2).
    #[arg(long, value_name = "N", default_value_t = 31,
          value_parser = clap::value_parser!(u32).range(2..=1_000_000))]
    pub points: u32,
}

/// Runs `railrough model`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let options = ModelReportOptions {
        speed: args.speed,
        from_hz: args.fmin,
        to_hz: args.fmax,
        points: args.points as usize,
    };
    options.validate().map_err(lib)?;
    let model = load_model(&args.model)?;
    let report = railrough::model_report(&model, &options).map_err(lib)?;
    if let Some(path) = &args.plot {
        let (fmin, fmax) = (args.fmin, args.fmax);
        if path.extension().is_some() {
            write_transfer_figure(path, &model, fmin, fmax).map_err(lib)?;
            ctx.progress(format_args!("wrote {}", path.display()));
        } else {
            // A folder, as every other command's --plot: the figure and its CSV.
            std::fs::create_dir_all(path)
                .with_context(|| format!("cannot create --plot folder {}", path.display()))?;
            for ext in ["svg", "png"] {
                let file = path.join(format!("transfer-function.{ext}"));
                write_transfer_figure(&file, &model, fmin, fmax).map_err(lib)?;
            }
            let csv = path.join("transfer-function.csv");
            write_transfer_csv(&csv, &model, fmin, fmax).map_err(lib)?;
            ctx.progress(format_args!(
                "wrote transfer-function.svg, .png and .csv to {}",
                path.display()
            ));
        }
    }
    if args.json {
        return print_json(&report);
    }
    print_stdout(&report.summary_text(&args.model.display().to_string()))
}

/// Reads and validates a model file (README, "File formats"); the message names the
/// file, the table and the key at fault.
pub fn load_model(path: &Path) -> anyhow::Result<Model> {
    railrough::load_model(path).map_err(super::lib)
}
