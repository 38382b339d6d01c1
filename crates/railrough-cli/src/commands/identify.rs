//! `railrough identify`: track foundation stiffness k'_f and damping c'_f per section, from
//! the P2 resonance in the axle-box acceleration spectrum (paper Section 4).

use crate::commands::common_args::RecordingArgs;
use crate::commands::report::print_read_summary;
use crate::commands::{
    events, lib, model::load_model, overlap_fraction, positive_f64, print_json, print_stdout,
    Context,
};
use crate::plot::{self, LineStyle, Marker, PlotSpec, Series};
use anyhow::Context as _;
use railrough::{BandTerm, IdentifiedSection, IdentifyOptions, IdentifyReport, Model};
use railrough_fit::MAX_ROUGHNESS_ORDER;
use std::f64::consts::TAU;
use std::fmt::Write as _;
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

    /// Write per section the ABA spectrum (dB re 1 (m/s^2)^2/Hz over frequency in Hz, log
    /// axis) with the fitted and the starting transfer function scaled by the fitted
    /// roughness, and the fit window marked (the paper's Fig. 2(a)), to this directory
    /// (created if missing); SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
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
    let model = load_model(&args.input.model)?;
    let options = IdentifyOptions {
        speed: args.input.speed,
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
    let (report, sections) = railrough::identify_file_with_progress(
        &args.input.recording,
        &model,
        &options,
        &mut events(ctx, &mut read),
    )
    .map_err(lib)?;
    let report = report.with_model_path(&args.input.model);
    print_read_summary(ctx, &args.input.recording, read, "");
    let untrusted = report.sections.iter().filter(|s| !s.trustworthy).count();
    ctx.progress(format_args!(
        "identified {} section(s) ({untrusted} not trustworthy), {} skipped",
        report.sections.len(),
        report.skipped.len()
    ));

    if let Some(dir) = &args.plot {
        let n = write_plots(dir, &sections, &model)?;
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }
    if args.json {
        return print_json(&report);
    }
    let text = text_report(&args, &sections, &report)?;
    print_stdout(&text)
}

fn text_report(
    args: &Args,
    sections: &[IdentifiedSection],
    report: &IdentifyReport,
) -> anyhow::Result<String> {
    let mut s = String::new();
    let (skipped, faults, settings) = (&report.skipped, &report.faults, &report.settings);
    writeln!(
        s,
        "recording {}, model {}: {} x {} m segments at {:.0} % overlap ({:.1} m sections) from {:.2} m",
        args.input.recording.display(),
        args.input.model.display(),
        settings.segments,
        settings.segment_length_m,
        100.0 * settings.overlap,
        settings.section_length_m,
        settings.start_m
    )?;
    writeln!(s)?;
    writeln!(
        s,
        "{:>17}  {:>6}  {:>17}  {:>17}  {:>13}  {:>6}  {:>6}  {:>5}  {:>8}  {:>4}",
        "section (m)",
        "v m/s",
        "k'_f MN/m^2",
        "c'_f kNs/m^2",
        "window Hz",
        "peak",
        "res dB",
        "zeta",
        "Cano k'f",
        "ok"
    )?;
    for sec in sections {
        let f = &sec.fit;
        writeln!(
            s,
            "{:>17}  {:>6.2}  {:>17}  {:>17}  {:>13}  {:>6}  {:>6.2}  {:>5.3}  {:>8}  {:>4}",
            format!("{:.1}-{:.1}", sec.start_m, sec.end_m),
            sec.speed_mps,
            format!(
                "{:.2} ± {:.2}",
                f.foundation_stiffness / 1e6,
                f.stiffness_std_error / 1e6
            ),
            format!(
                "{:.2} ± {:.2}",
                f.foundation_damping / 1e3,
                f.damping_std_error / 1e3
            ),
            format!("{:.1}-{:.1}", f.fit_window_hz.0, f.fit_window_hz.1),
            f.detected_peak_hz
                .map_or_else(|| "none".to_string(), |p| format!("{p:.1}")),
            f.residual_rms_db,
            f.p2_damping_ratio,
            f.cano.map_or_else(
                || "-".to_string(),
                |c| format!("{:.1}", c.foundation_stiffness / 1e6)
            ),
            if f.trustworthy { "yes" } else { "NO" }
        )?;
    }
    let model_line = sections.first().map(|sec| {
        format!(
            "start (model file): k'_f = {:.2} MN/m^2, c'_f = {:.2} kN s/m^2, P2 {:.2} Hz",
            sec.fit.start_foundation_stiffness / 1e6,
            sec.fit.start_foundation_damping / 1e3,
            sec.fit.start_p2_hz
        )
    });
    if let Some(line) = model_line {
        writeln!(s)?;
        writeln!(s, "{line}")?;
    }
    for sec in sections {
        let f = &sec.fit;
        writeln!(
            s,
            "section {} ({:.1}-{:.1} m): {} after {} iterations; fitted P2 {}; {} lines{}",
            sec.index,
            sec.start_m,
            sec.end_m,
            f.termination,
            f.iterations,
            f.model_p2_hz
                .map_or_else(|| "none".to_string(), |p| format!("{p:.2} Hz")),
            f.lines_used,
            if sec.segments_excluded.is_empty() {
                String::new()
            } else {
                format!(", {} segment(s) excluded", sec.segments_excluded.len())
            }
        )?;
        for w in &f.warnings {
            writeln!(s, "  warning: {w}")?;
        }
    }
    if !skipped.is_empty() {
        writeln!(s)?;
        writeln!(s, "skipped:")?;
        for k in skipped {
            writeln!(s, "  {:.1}-{:.1} m: {}", k.start_m, k.end_m, k.reason)?;
        }
    }
    if !faults.is_empty() {
        writeln!(s)?;
        writeln!(s, "faults:")?;
        for f in faults {
            writeln!(
                s,
                "  {} at {:.2}-{:.2} m (samples {}-{}): {}",
                f.kind, f.start_m, f.end_m, f.start_index, f.end_index, f.detail
            )?;
        }
    }
    Ok(s)
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

/// Writes one spectrum figure per section, SVG and PNG; returns the number of files.
fn write_plots(dir: &Path, sections: &[IdentifiedSection], model: &Model) -> anyhow::Result<usize> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the figure directory {}", dir.display()))?;
    let mut n = 0;
    for sec in sections {
        let spec = section_plot(sec, model);
        for ext in ["svg", "png"] {
            let path = dir.join(format!("identify-section-{:03}.{ext}", sec.index));
            plot::line_plot(&path, &spec)?;
            n += 1;
        }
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
