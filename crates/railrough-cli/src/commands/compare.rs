//! `railrough compare`: an ABA-derived spectrum (`derive --json`) and a direct one
//! (`profile --json`, or a measurement CSV processed here) of the same stretch, band by band.

use crate::commands::profile::write_atomic;
use crate::commands::{finite_f64, lib, print_json, print_stdout, Context};
use anyhow::Context as _;
use railrough::CompareOptions;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Each ABA section is paired with the direct section that overlaps it most (at least
--min-overlap of the shorter one), after adding --direct-offset to the direct positions, and
the bands both have are compared: difference = ABA - direct, dB. The summary gives, per
wavelength range (long 1-0.2 m, medium 0.16 m-20 mm, short 16 mm and below, and all), the
mean difference (bias), the mean and the largest absolute difference.

DIRECT may be the JSON of `railrough profile --json` or a measurement CSV, which is then
processed with the defaults of `railrough profile` and the ABA result's segment settings.

Exit status:
  0  success
  1  input error: unreadable or invalid file, no section overlapping, no common band, or an
     output file that cannot be written
  2  usage error";

/// Options of `railrough compare`.
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// ABA-derived result: the JSON of `railrough derive --json`.
    #[arg(value_name = "ABA.JSON")]
    pub aba: PathBuf,

    /// Direct result: the JSON of `railrough profile --json`, or a measurement CSV.
    #[arg(value_name = "DIRECT")]
    pub direct: PathBuf,

    /// m added to every direct position before pairing (the chainage of the direct
    /// record's origin in the ABA positions).
    #[arg(long, value_name = "M", default_value = "0", value_parser = finite_f64,
          allow_negative_numbers = true)]
    pub direct_offset: f64,

    /// Smallest overlap that pairs two sections, as a fraction of the shorter, in (0, 1].
    #[arg(long, value_name = "FRACTION", default_value = "0.5", value_parser = fraction)]
    pub min_overlap: f64,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Write the band-by-band comparison as CSV: one row per section pair and band.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,

    /// Write figures to this directory (created if missing): the energy-averaged ABA and
    /// direct spectra (dB re 1 um over wavelength in m) and their difference; SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

fn fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("{v} is not allowed: a fraction in (0, 1]"))
    }
}

/// Runs `railrough compare`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let options = CompareOptions {
        direct_offset_m: args.direct_offset,
        min_overlap: args.min_overlap,
    };
    let r = railrough::compare_files(&args.aba, &args.direct, &options).map_err(lib)?;
    ctx.progress(format_args!(
        "compared {} section pair(s); {} ABA section(s) without a direct one",
        r.comparison.sections.len(),
        r.comparison.unpaired_aba.len()
    ));
    if let Some(path) = &args.csv {
        write_atomic(path, r.to_csv().as_bytes())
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
