//! `railrough identify`: track foundation stiffness k'_f and damping c'_f per section, from
//! the P2 resonance in the axle-box acceleration spectrum (paper Section 4).

use crate::commands::common_args::RecordingArgs;
use crate::commands::recording::FaultReport;
use crate::commands::report::{position_source, RecordingJson};
use crate::commands::stream;
use crate::commands::{
    model::load_model, overlap_fraction, positive_f64, print_json, print_stdout, Context,
};
use crate::plot::{self, LineStyle, Marker, PlotSpec, Series};
use anyhow::{bail, Context as _};
use railrough_derive::identify::identify_stream;
use railrough_derive::{
    DeriveSettings, ExcludedSegment, Identified, IdentifiedSection, SkippedSection,
};
use railrough_dynamics::Model;
use railrough_fit::{
    BandTerm, CanoEstimate, FitFlags, FitWindow, IdentifySettings, MAX_ROUGHNESS_ORDER,
};
use serde::Serialize;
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

fn band_term_name(t: BandTerm) -> &'static str {
    match t {
        BandTerm::None => "none",
        BandTerm::Offsets => "offsets",
        _ => "steps",
    }
}

/// The JSON document of `railrough identify --json`.
#[derive(Debug, Serialize)]
struct Report<'a> {
    sections: Vec<SectionJson<'a>>,
    /// Every stretch of the recording that is not in `sections`, with the reason (the
    /// remainder at the end included).
    skipped: &'a [SkippedSection],
    /// Faults found in the recording (their segments are excluded).
    faults: Vec<FaultReport>,
    settings: SettingsJson,
    recording: RecordingJson,
    model: ModelJson,
}

#[derive(Debug, Serialize)]
struct SectionJson<'a> {
    index: usize,
    /// Start and end position, m.
    start_m: f64,
    end_m: f64,
    /// Mean speed over the used segments, m/s.
    speed_mps: f64,
    segments_used: usize,
    /// Segments left out, each with its position and reason.
    segments_excluded: &'a [ExcludedSegment],
    /// The identified pair with their standard errors, under the model's keys:
    /// `foundation_stiffness` (k'_f, N/m^2) and `foundation_damping` (c'_f, N s/m^2) for
    /// Euler-Winkler; `ballast_stiffness` (N/m) and `ballast_damping` (N s/m) per rail seat,
    /// with `ballast_stiffness_std_error` and `ballast_damping_std_error`, for the layered
    /// tracks.
    #[serde(flatten)]
    values: serde_json::Map<String, serde_json::Value>,
    /// Total standard errors (statistical and model parts), units of the values.
    stiffness_std_error: f64,
    damping_std_error: f64,
    /// 95 % intervals [low, high], units of the values.
    stiffness_interval_95: [f64; 2],
    damping_interval_95: [f64; 2],
    /// The statistical (Jacobian) part and the model part (spread over roughness models and
    /// windows) of the standard errors.
    stiffness_statistical_std_error: f64,
    stiffness_model_std_error: f64,
    damping_statistical_std_error: f64,
    damping_model_std_error: f64,
    /// Correlation of the two estimates (in log parameters, statistical part).
    stiffness_damping_correlation: f64,
    /// Number of fits (roughness models x windows) averaged.
    candidate_fits: usize,
    /// Narrow lines (corrugation) left out of the fits, Hz.
    narrow_lines_hz: &'a [f64],
    /// False when any flag is raised; `railrough derive --track` uses trustworthy sections
    /// only.
    trustworthy: bool,
    flags: &'a FitFlags,
    /// Explanations of the raised flags.
    warnings: &'a [String],
    /// Root-mean-square residual of the log spectrum over the window, dB, and the scatter
    /// expected from the number of averages, dB.
    residual_rms_db: f64,
    expected_residual_rms_db: f64,
    /// Levenberg-Marquardt iterations (Jacobian evaluations) and residual evaluations.
    iterations: usize,
    evaluations: usize,
    /// Termination reason of Levenberg-Marquardt, and whether it counts as success.
    termination: &'a str,
    converged: bool,
    window: WindowJson,
    /// P2 peak found in the smoothed spectrum, Hz (null: no local maximum).
    detected_peak_hz: Option<f64>,
    /// Its prominence, and the prominence needed for a clear peak, dB.
    peak_prominence_db: f64,
    peak_threshold_db: f64,
    /// Range searched for the peak, Hz.
    peak_search_hz: [f64; 2],
    /// P2 (displacement-transfer peak) of the fitted model and of the starting model, Hz.
    fitted_p2_hz: Option<f64>,
    start_p2_hz: f64,
    /// The model file's foundation: k'_f N/m^2, c'_f N s/m^2.
    start_foundation_stiffness: f64,
    start_foundation_damping: f64,
    /// Single-mass damping ratio of the fitted P2.
    p2_damping_ratio: f64,
    /// The Cano et al. single-mass baseline at the detected peak (null without a peak).
    cano: Option<&'a CanoEstimate>,
    roughness: RoughnessJson<'a>,
}

#[derive(Debug, Serialize)]
struct WindowJson {
    /// Lowest and highest spectral line fitted, Hz.
    low_hz: f64,
    high_hz: f64,
    /// Number of lines fitted.
    lines: usize,
    /// "around-peak" (lower..upper times the detected peak) or "fixed" (--fmin/--fmax).
    rule: &'static str,
    /// The multiples of the peak, for "around-peak".
    #[serde(skip_serializing_if = "Option::is_none")]
    lower: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    upper: Option<f64>,
}

/// The fitted roughness: ln S(f) = sum_j p_j ln(f/f_ref)^j (+ band term), S the roughness
/// PSD per Hz (m^2/Hz) as the vehicle sees it at `speed_mps`.
#[derive(Debug, Serialize)]
struct RoughnessJson<'a> {
    order: usize,
    band_term: &'static str,
    /// f_ref, Hz.
    reference_hz: f64,
    /// p_0..p_n (nepers), then the band-term coefficients.
    coefficients: &'a [f64],
    /// Nominal centre wavelengths of the bands of the band term, m.
    band_wavelengths_m: &'a [f64],
}

#[derive(Debug, Serialize)]
struct SettingsJson {
    /// m
    segment_length_m: f64,
    segments: usize,
    /// Fraction of the segment length.
    overlap: f64,
    /// m
    section_length_m: f64,
    /// Start of the first section, m.
    start_m: f64,
    /// The candidate orders of the roughness polynomial.
    roughness_orders: Vec<usize>,
    roughness_bands: &'static str,
    /// The full fit settings (window rule, search range, bounds as multiples of the model
    /// file's values, thresholds).
    fit: IdentifySettings,
}

/// The model file (SI units, as it names its keys).
#[derive(Debug, Serialize)]
struct ModelJson {
    path: String,
    wheel_mass: f64,
    bogie_mass: f64,
    suspension_stiffness: f64,
    suspension_damping: f64,
    contact_stiffness: f64,
    rail_mass: f64,
    rail_bending_stiffness: f64,
    foundation_stiffness: f64,
    foundation_damping: f64,
}

/// Runs `railrough identify`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let model = load_model(&args.input.model)?;
    let window = match (args.fmin, args.fmax) {
        (Some(low_hz), Some(high_hz)) => {
            if low_hz >= high_hz {
                bail!("--fmin {low_hz} Hz must be below --fmax {high_hz} Hz");
            }
            FitWindow::Fixed { low_hz, high_hz }
        }
        _ => FitWindow::default(),
    };
    let base = match args.roughness_order {
        Some(order) => IdentifySettings::single_model(usize::from(order)),
        None => IdentifySettings::default(),
    };
    let fit_settings = IdentifySettings {
        window,
        roughness_bands: args.roughness_bands,
        ..base
    };
    let settings = DeriveSettings {
        segment_length_m: args.segment_length,
        segments: args.segments as usize,
        overlap: args.overlap,
        ..DeriveSettings::identification()
    };
    let what = || {
        format!(
            "cannot identify the track in {}",
            args.input.recording.display()
        )
    };
    // Sections are identified while the recording is read (bounded memory, issue 9).
    let opts = args.input.read_options()?;
    let fs = stream::sample_rate_hz(&args.input.recording, &opts)?;
    let mut st = identify_stream(model, settings, fit_settings.clone(), args.input.start, fs)
        .with_context(what)?;
    let (fault_list, stats) = stream::read_chunked(
        &args.input.recording,
        &opts,
        args.input.start,
        &mut stream::stderr_progress(ctx, std::time::Duration::from_secs(2)),
        stream::CHUNK_ROWS,
        &mut |t, a, x, bad, settled| st.push(t, a, x, bad, settled).with_context(what),
    )?;
    let (sections, skipped) = st.finish().with_context(what)?;
    let id = Identified {
        settings,
        sections,
        skipped,
    };
    let (first_m, covered_end_m) = (stats.first_position_m, stats.covered_end_m);
    let start_m = args.input.start.unwrap_or(first_m);
    ctx.progress(format_args!(
        "read {}: {} samples at {} Hz, {:.2} m of track from {:.2} m, {} fault(s)",
        args.input.recording.display(),
        stats.rows,
        stats.sample_rate_hz,
        covered_end_m - first_m,
        first_m,
        fault_list.len()
    ));
    let untrusted = id.sections.iter().filter(|s| !s.fit.trustworthy).count();
    ctx.progress(format_args!(
        "identified {} section(s) ({untrusted} not trustworthy), {} skipped",
        id.sections.len(),
        id.skipped.len()
    ));

    if let Some(dir) = &args.plot {
        let n = write_plots(dir, &id.sections, &model)?;
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }

    let faults = stream::fault_reports(&fault_list);
    if args.json {
        let report = Report {
            sections: id
                .sections
                .iter()
                .map(|s| section_json(s, &fit_settings.window, &model))
                .collect(),
            skipped: &id.skipped,
            faults,
            settings: SettingsJson {
                segment_length_m: settings.segment_length_m,
                segments: settings.segments,
                overlap: settings.overlap,
                section_length_m: settings.section_length_m(),
                start_m,
                roughness_orders: fit_settings.roughness_orders.clone(),
                roughness_bands: band_term_name(fit_settings.roughness_bands),
                fit: fit_settings,
            },
            recording: RecordingJson {
                path: args.input.recording.display().to_string(),
                samples: stats.rows,
                sample_rate_hz: stats.sample_rate_hz,
                duration_s: stats.duration_s,
                position_source: position_source(stats.position_source),
                first_position_m: first_m,
                covered_end_m,
            },
            model: ModelJson {
                path: args.input.model.display().to_string(),
                wheel_mass: model.vehicle.m_w,
                bogie_mass: model.vehicle.m_b,
                suspension_stiffness: model.vehicle.k1,
                suspension_damping: model.vehicle.c1,
                contact_stiffness: model.track.k_h,
                rail_mass: model.track.m_r,
                rail_bending_stiffness: model.track.ei,
                foundation_stiffness: model.track.k_f,
                foundation_damping: model.track.c_f,
            },
        };
        return print_json(&report);
    }
    let text = text_report(
        &args,
        &id.sections,
        &id.skipped,
        &faults,
        &settings,
        start_m,
    )?;
    print_stdout(&text)
}

/// The identified pair and its standard errors under the model's JSON keys
/// ([`railrough_dynamics::Track::foundation_keys`]).
fn identified_values(
    f: &railrough_fit::Identification,
    model: &Model,
) -> serde_json::Map<String, serde_json::Value> {
    let (k_key, c_key) = model.track.foundation_keys();
    let mut m = serde_json::Map::new();
    let mut put = |key: String, v: f64| {
        m.insert(key, serde_json::json!(v));
    };
    put(k_key.to_string(), f.foundation_stiffness);
    put(c_key.to_string(), f.foundation_damping);
    if model.track.model.is_layered() {
        put(format!("{k_key}_std_error"), f.stiffness_std_error);
        put(format!("{c_key}_std_error"), f.damping_std_error);
    }
    m
}

fn section_json<'a>(
    s: &'a IdentifiedSection,
    window: &FitWindow,
    model: &Model,
) -> SectionJson<'a> {
    let f = &s.fit;
    let (rule, lower, upper) = match *window {
        FitWindow::AroundPeak { lower, upper } => ("around-peak", Some(lower), Some(upper)),
        _ => ("fixed", None, None),
    };
    SectionJson {
        index: s.index,
        start_m: s.start_m,
        end_m: s.end_m,
        speed_mps: s.speed_mps,
        segments_used: s.segments_used,
        segments_excluded: &s.segments_excluded,
        values: identified_values(f, model),
        stiffness_std_error: f.stiffness_std_error,
        damping_std_error: f.damping_std_error,
        stiffness_interval_95: [f.stiffness_interval_95.0, f.stiffness_interval_95.1],
        damping_interval_95: [f.damping_interval_95.0, f.damping_interval_95.1],
        stiffness_statistical_std_error: f.stiffness_statistical_std_error,
        stiffness_model_std_error: f.stiffness_model_std_error,
        damping_statistical_std_error: f.damping_statistical_std_error,
        damping_model_std_error: f.damping_model_std_error,
        stiffness_damping_correlation: f.stiffness_damping_correlation,
        candidate_fits: f.candidates.len(),
        narrow_lines_hz: &f.narrow_lines_hz,
        trustworthy: f.trustworthy,
        flags: &f.flags,
        warnings: &f.warnings,
        residual_rms_db: f.residual_rms_db,
        expected_residual_rms_db: f.expected_residual_rms_db,
        iterations: f.iterations,
        evaluations: f.evaluations,
        termination: &f.termination,
        converged: f.converged,
        window: WindowJson {
            low_hz: f.fit_window_hz.0,
            high_hz: f.fit_window_hz.1,
            lines: f.lines_used,
            rule,
            lower,
            upper,
        },
        detected_peak_hz: f.detected_peak_hz,
        peak_prominence_db: f.peak_prominence_db,
        peak_threshold_db: f.peak_threshold_db,
        peak_search_hz: [f.peak_search_hz.0, f.peak_search_hz.1],
        fitted_p2_hz: f.model_p2_hz,
        start_p2_hz: f.start_p2_hz,
        start_foundation_stiffness: f.start_foundation_stiffness,
        start_foundation_damping: f.start_foundation_damping,
        p2_damping_ratio: f.p2_damping_ratio,
        cano: f.cano.as_ref(),
        roughness: RoughnessJson {
            order: f.roughness.order,
            band_term: band_term_name(f.roughness.band_term),
            reference_hz: f.roughness.reference_hz,
            coefficients: &f.roughness_coefficients,
            band_wavelengths_m: &f.roughness.band_wavelengths_m,
        },
    }
}

fn text_report(
    args: &Args,
    sections: &[IdentifiedSection],
    skipped: &[SkippedSection],
    faults: &[FaultReport],
    settings: &DeriveSettings,
    start_m: f64,
) -> anyhow::Result<String> {
    let mut s = String::new();
    writeln!(
        s,
        "recording {}, model {}: {} x {} m segments at {:.0} % overlap ({:.1} m sections) from {:.2} m",
        args.input.recording.display(),
        args.input.model.display(),
        settings.segments,
        settings.segment_length_m,
        100.0 * settings.overlap,
        settings.section_length_m(),
        start_m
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
