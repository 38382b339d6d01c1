//! `railrough compare`: an ABA-derived spectrum (`derive --json`) and a direct one
//! (`profile --json`, or a measurement CSV processed here) of the same stretch, band by band.

use crate::commands::profile::{plot_atomic, process_file, write_atomic};
use crate::commands::{finite_f64, print_json, print_stdout, Context};
use anyhow::Context as _;
use railrough::plot::{self, LineStyle, PlotSpec, Series};
use railrough_direct::{
    compare_spectra, Comparison, DirectSettings, SpectrumBand, SpectrumSection,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

fn read_result(path: &Path, what: &str) -> anyhow::Result<ResultFile> {
    let ctx = || format!("cannot use {what} {}", path.display());
    let text = std::fs::read_to_string(path).with_context(ctx)?;
    let r: ResultFile = serde_json::from_str(&text)
        .map_err(|e| {
            anyhow::anyhow!(
                "not a result with sections of start_m, end_m and bands of wavelength_m and \
                 level_db: {e}"
            )
        })
        .with_context(ctx)?;
    if r.sections.is_empty() {
        return Err(anyhow::anyhow!("it holds no section")).with_context(ctx);
    }
    Ok(r)
}

/// Reads the direct side: a JSON result, or a measurement CSV processed with `settings`
/// starting at `start_m`.
fn read_direct(
    path: &Path,
    aba: &ResultFile,
    offset_m: f64,
) -> anyhow::Result<Vec<SpectrumSection>> {
    let head = std::fs::read(path)
        .with_context(|| format!("cannot use direct result {}", path.display()))?;
    let first = head.iter().find(|b| !b.is_ascii_whitespace());
    if first == Some(&b'{') {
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
        .with_context(|| format!("cannot use measurement {}", path.display()))?
        .first_position_m;
    let (_, r) = process_file(path, &settings, Some(start.max(first_direct)))?;
    Ok(r.sections
        .iter()
        .map(|s| SpectrumSection {
            start_m: s.start_m,
            end_m: s.end_m,
            bands: s
                .bands
                .iter()
                .map(|b| SpectrumBand {
                    wavelength_m: b.wavelength_m,
                    level_db: b.level_db,
                })
                .collect(),
        })
        .collect())
}

#[derive(Debug, Serialize)]
struct Report<'a> {
    aba: String,
    direct: String,
    min_overlap: f64,
    #[serde(flatten)]
    comparison: &'a Comparison,
}

/// Runs `railrough compare`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let aba = read_result(&args.aba, "ABA result")?;
    let direct = read_direct(&args.direct, &aba, args.direct_offset)?;
    let c = compare_spectra(&aba.sections, &direct, args.direct_offset, args.min_overlap)
        .context("cannot compare")?;
    ctx.progress(format_args!(
        "compared {} section pair(s); {} ABA section(s) without a direct one",
        c.sections.len(),
        c.unpaired_aba.len()
    ));
    if let Some(path) = &args.csv {
        write_atomic(path, comparison_csv(&c).as_bytes())
            .with_context(|| format!("cannot write --csv {}", path.display()))?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        write_plots(dir, &c)?;
        ctx.progress(format_args!("wrote 4 figure(s) to {}", dir.display()));
    }
    if args.json {
        return print_json(&Report {
            aba: args.aba.display().to_string(),
            direct: args.direct.display().to_string(),
            min_overlap: args.min_overlap,
            comparison: &c,
        });
    }
    print_stdout(&text_report(&c)?)
}

fn comparison_csv(c: &Comparison) -> String {
    let mut s = String::from(
        "aba_start_m,aba_end_m,direct_start_m,direct_end_m,wavelength_m,aba_db,direct_db,difference_db\n",
    );
    for p in &c.sections {
        for b in &p.bands {
            s.push_str(&format!(
                "{},{},{},{},{},{:.3},{:.3},{:.3}\n",
                p.aba_start_m,
                p.aba_end_m,
                p.direct_start_m,
                p.direct_end_m,
                b.wavelength_m,
                b.aba_db,
                b.direct_db,
                b.difference_db
            ));
        }
    }
    s
}

fn text_report(c: &Comparison) -> anyhow::Result<String> {
    let mut s = String::new();
    writeln!(
        s,
        "{} section pair(s) (direct positions shifted by {} m); ABA - direct, dB:",
        c.sections.len(),
        c.direct_offset_m
    )?;
    writeln!(
        s,
        "  {:>7}  {:>15}  {:>6}  {:>7}  {:>7}  {:>7}  {:>10}",
        "range", "bands (m)", "values", "mean", "mean|.|", "max|.|", "max at (m)"
    )?;
    for r in &c.summary {
        writeln!(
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
        )?;
    }
    writeln!(s, "\nenergy average over the pairs:")?;
    writeln!(
        s,
        "  {:>10}  {:>8}  {:>8}  {:>8}",
        "band (m)", "ABA", "direct", "diff."
    )?;
    for b in &c.average {
        writeln!(
            s,
            "  {:>10}  {:>8.2}  {:>8.2}  {:>+8.2}",
            b.wavelength_m, b.aba_db, b.direct_db, b.difference_db
        )?;
    }
    Ok(s)
}

fn write_plots(dir: &Path, c: &Comparison) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create --plot folder {}", dir.display()))?;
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
    let mut diff_series = Vec::new();
    for (i, p) in c.sections.iter().enumerate() {
        diff_series.push(Series {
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
        });
    }
    let difference = PlotSpec {
        title: "ABA - direct per section".into(),
        x_label: "wavelength (m)".into(),
        y_label: "difference (dB)".into(),
        log_x: true,
        series: diff_series,
        markers: Vec::new(),
    };
    for (stem, spec) in [
        ("compare-spectra", &spectra),
        ("compare-difference", &difference),
    ] {
        for ext in ["svg", "png"] {
            plot_atomic(&dir.join(format!("{stem}.{ext}")), |p| {
                Ok(plot::wavelength_plot(p, spec)?)
            })?;
        }
    }
    Ok(())
}
