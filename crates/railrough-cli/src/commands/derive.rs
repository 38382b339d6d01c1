//! `railrough derive`: rail roughness spectra for consecutive sections of track, by the
//! paper's Section 2.1 procedure (distance-aligned Hann segments, Eq. (1) per periodogram at
//! the segment's own speed, averaged, one-third-octave bands against the ISO 3095:2013
//! limit).

use crate::commands::common_args::RecordingArgs;
use crate::commands::recording::FaultReport;
use crate::commands::report::{position_source, write_summary, RecordingJson};
use crate::commands::stream;
use crate::commands::{
    model::load_model, overlap_fraction, positive_f64, print_json, print_stdout, Context,
};
use crate::plot::{self, HeatmapSpec, LineStyle, PlotSpec, Series};
use anyhow::{bail, Context as _};
use railrough_derive::{
    subtract_wheel, BandLevel, Derivation, DeriveSettings, ExcludedSegment, Narrowband,
    SectionResult, SkippedSection, SleeperPassing, TrackParams, TrackSource, WheelSpectrum,
    WHEEL_SPECTRUM_KIND,
};
use railrough_dynamics::Model;
use railrough_spectra::iso3095_2013_limit;
use serde::Serialize;
use std::fmt::Write as _;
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

    /// Write the roughness map as CSV: one row per section (start_m and end_m in m,
    /// speed_mps in m/s), one column per band named L_<wavelength>m, in dB re 1 um.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,

    /// Write figures to this directory (created if missing): each section's band spectrum
    /// against the ISO 3095:2013 limit (dB re 1 um over wavelength in m), and with several
    /// sections a heat map of band level along the track (position in m); SVG and PNG.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,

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

/// The JSON document of `railrough derive --json`.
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
    /// The `--track` file and how many of its stretches were trustworthy.
    track: Option<TrackFileJson>,
    /// The `--wheel-spectrum` file.
    wheel_spectrum: Option<WheelJson>,
}

#[derive(Debug, Serialize)]
struct SectionJson<'a> {
    index: usize,
    /// Start and end position, m.
    start_m: f64,
    end_m: f64,
    /// Mean speed over the used segments, m/s.
    speed_mps: f64,
    /// Lowest and highest segment-mean speed, m/s.
    speed_min_mps: f64,
    speed_max_mps: f64,
    segments_used: usize,
    /// Segments left out, each with its position and reason.
    segments_excluded: &'a [ExcludedSegment],
    /// Track left out, m (overlaps counted once).
    excluded_length_m: f64,
    /// Foundation used in the transfer function: k'_f N/m^2, c'_f N s/m^2.
    foundation_stiffness: f64,
    foundation_damping: f64,
    /// Where the foundation came from: "model file" or "identified <start>-<end> m".
    track_source: &'a str,
    /// Whether a stored wheel spectrum was subtracted from `bands`.
    wheel_subtracted: bool,
    /// Number of bands above the ISO 3095:2013 limit.
    bands_above_limit: usize,
    /// Largest exceedance of the limit, dB (None: no band has a limit).
    max_exceedance_db: Option<f64>,
    bands: Vec<BandJson>,
    /// Discrete-track models: the sleeper spacing, the lines at its harmonics found and
    /// subtracted, and the per-band changes (absent for continuous models).
    #[serde(skip_serializing_if = "Option::is_none")]
    sleeper_passing: Option<&'a SleeperPassing>,
    #[serde(skip_serializing_if = "Option::is_none")]
    narrowband: Option<&'a Narrowband>,
}

#[derive(Debug, Serialize)]
struct BandJson {
    /// Nominal centre wavelength, m.
    wavelength_m: f64,
    /// Rail roughness level, dB re 1 um (after wheel subtraction when one was asked for).
    level_db: f64,
    /// ISO 3095:2013 limit, dB re 1 um (null outside 0.4 m - 3.15 mm).
    limit_db: Option<f64>,
    /// level_db - limit_db, dB.
    exceedance_db: Option<f64>,
    /// With --wheel-spectrum: the level before subtraction (wheel + rail), dB re 1 um.
    #[serde(skip_serializing_if = "Option::is_none")]
    combined_level_db: Option<f64>,
    /// With --wheel-spectrum: the wheel level subtracted (null: the stored spectrum has no
    /// such band), dB re 1 um.
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_level_db: Option<Option<f64>>,
    /// With --wheel-spectrum: the wheel dominated the band and level_db is a floor 40 dB
    /// below the combined level.
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_floored: Option<bool>,
    /// The sleeper-passing lines affected this band: they were subtracted and the level
    /// changed by `sleeper_passing_removed_db`.
    sleeper_passing: bool,
    /// Level with the lines minus level without them, dB (only where `sleeper_passing`).
    #[serde(skip_serializing_if = "Option::is_none")]
    sleeper_passing_removed_db: Option<f64>,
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
    remove_mean: bool,
    min_segment_fraction: f64,
    samples_per_wavelength: f64,
    /// Whether |H|^2 is averaged under the Hann window's kernel (false: the point value).
    window_averaged_h: bool,
}

/// The model as the model file names its keys (SI units).
#[derive(Debug, Serialize)]
struct ModelJson {
    path: String,
    vehicle: VehicleJson,
    track: TrackJson,
}

#[derive(Debug, Serialize)]
struct VehicleJson {
    wheel_mass: f64,
    bogie_mass: f64,
    suspension_stiffness: f64,
    suspension_damping: f64,
    wheel_diameter: f64,
}

#[derive(Debug, Serialize)]
struct TrackJson {
    model: &'static str,
    contact_stiffness: f64,
    rail_mass: f64,
    rail_bending_stiffness: f64,
    /// The model file's values; each section says which it used.
    foundation_stiffness: f64,
    foundation_damping: f64,
}

impl ModelJson {
    fn new(path: &Path, m: &Model) -> Self {
        ModelJson {
            path: path.display().to_string(),
            vehicle: VehicleJson {
                wheel_mass: m.vehicle.m_w,
                bogie_mass: m.vehicle.m_b,
                suspension_stiffness: m.vehicle.k1,
                suspension_damping: m.vehicle.c1,
                wheel_diameter: m.vehicle.wheel_diameter,
            },
            track: TrackJson {
                model: m.track.model.name(),
                contact_stiffness: m.track.k_h,
                rail_mass: m.track.m_r,
                rail_bending_stiffness: m.track.ei,
                foundation_stiffness: m.track.k_f,
                foundation_damping: m.track.c_f,
            },
        }
    }
}

#[derive(Debug, Serialize)]
struct TrackFileJson {
    path: String,
    stretches: usize,
    trustworthy: usize,
}

#[derive(Debug, Serialize)]
struct WheelJson {
    path: String,
    /// m
    circumference_m: f64,
    /// Where it was measured, m.
    start_m: f64,
    end_m: f64,
    bands: usize,
}

/// Per-section result of the wheel subtraction, band by band (same order as the bands).
struct WheelBands {
    combined_db: Vec<f64>,
    wheel_db: Vec<Option<f64>>,
    floored: Vec<bool>,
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
    crate::output::refuse_clashes(&inputs, &outputs)?;
    // Created now, so that an unwritable --csv fails before the derivation.
    let csv_out = match &args.csv {
        Some(p) => Some(crate::output::OutputFile::create(p, "--csv")?),
        None => None,
    };
    let model = load_model(&args.input.model)?;
    let (track, track_file) = match &args.track {
        Some(p) => {
            let stretches = read_track_file(p)?;
            for (i, s) in stretches.iter().enumerate() {
                // The model file's own ranges, shared with the simulator.
                model
                    .with_foundation(s.foundation_stiffness, s.foundation_damping)
                    .validate()
                    .with_context(|| format!("cannot use --track {}: section {i}", p.display()))?;
            }
            let trusted = stretches.iter().filter(|s| s.trustworthy).count();
            if trusted == 0 {
                ctx.progress(format_args!(
                    "warning: none of the {} identified stretches in {} is trustworthy; the \
                     model file's foundation is used everywhere",
                    stretches.len(),
                    p.display()
                ));
            }
            let info = TrackFileJson {
                path: p.display().to_string(),
                stretches: stretches.len(),
                trustworthy: trusted,
            };
            (
                TrackSource::Identified {
                    base: model,
                    stretches,
                },
                Some(info),
            )
        }
        None => (TrackSource::Fixed(model), None),
    };
    let wheel = match &args.wheel_spectrum {
        Some(p) => Some(read_wheel_spectrum(p, &model, ctx)?),
        None => None,
    };

    let settings = DeriveSettings {
        segment_length_m: args.segment_length,
        segments: args.segments as usize,
        overlap: args.overlap,
        window_averaged_h: !args.point_h,
        keep_narrowband: args.narrowband,
        ..DeriveSettings::default()
    };
    // Sections are derived while the recording is read (bounded memory, issue 9).
    let opts = args.input.read_options()?;
    let (mut d, faults, stats) = stream::derive_streaming(
        &args.input.recording,
        &opts,
        settings,
        track,
        args.input.start,
        &mut stream::stderr_progress(ctx, std::time::Duration::from_secs(2)),
    )?;
    let (first_m, covered_end_m) = (stats.first_position_m, stats.covered_end_m);
    let start_m = args.input.start.unwrap_or(first_m);
    ctx.progress(format_args!(
        "read {}: {} samples at {} Hz, {:.2} m of track from {:.2} m, {} fault(s)",
        args.input.recording.display(),
        stats.rows,
        stats.sample_rate_hz,
        covered_end_m - first_m,
        first_m,
        faults.len()
    ));
    ctx.progress(format_args!(
        "derived {} section(s), {} skipped",
        d.sections.len(),
        d.skipped.len()
    ));

    let wheel_bands: Vec<Option<WheelBands>> = d
        .sections
        .iter_mut()
        .map(|s| {
            wheel.as_ref().map(|(w, _)| {
                let combined_db = s.bands.iter().map(|b| b.level_db).collect();
                let r = subtract_wheel(&mut s.bands, w);
                WheelBands {
                    combined_db,
                    wheel_db: r.iter().map(|x| x.wheel_db).collect(),
                    floored: r.iter().map(|x| x.floored).collect(),
                }
            })
        })
        .collect();
    if let Some((w, _)) = &wheel {
        let matched = wheel_bands
            .iter()
            .flatten()
            .any(|b| b.wheel_db.iter().any(Option::is_some));
        if !matched {
            bail!(
                "cannot use --wheel-spectrum: none of its {} band(s) matches a derived band \
                 (nominal wavelengths differ), so nothing would be subtracted",
                w.bands.len()
            );
        }
    }

    if let (Some(path), Some(out)) = (&args.csv, csv_out) {
        write_map_csv(out, &d)?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }
    if let Some(dir) = &args.plot {
        let n = write_plots(dir, &d, &wheel_bands, wheel.as_ref().map(|w| &w.0))?;
        ctx.progress(format_args!("wrote {n} figure(s) to {}", dir.display()));
    }

    let faults = stream::fault_reports(&faults);
    if args.json {
        let report = Report {
            sections: d
                .sections
                .iter()
                .zip(&wheel_bands)
                .map(|(s, w)| section_json(s, w.as_ref(), args.narrowband))
                .collect(),
            skipped: &d.skipped,
            faults,
            settings: SettingsJson {
                segment_length_m: settings.segment_length_m,
                segments: settings.segments,
                overlap: settings.overlap,
                section_length_m: settings.section_length_m(),
                start_m,
                remove_mean: settings.remove_mean,
                min_segment_fraction: settings.min_segment_fraction,
                samples_per_wavelength: settings.samples_per_wavelength,
                window_averaged_h: settings.window_averaged_h,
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
            model: ModelJson::new(&args.input.model, &model),
            track: track_file,
            wheel_spectrum: wheel.map(|(w, path)| WheelJson {
                path,
                circumference_m: w.circumference_m,
                start_m: w.start_m,
                end_m: w.end_m,
                bands: w.bands.len(),
            }),
        };
        return print_json(&report);
    }
    let text = text_report(&args, &d, &wheel_bands, &faults, start_m)?;
    print_stdout(&text)
}

/// Reads the stretches of a `railrough identify --json` document (or a bare array of them).
fn read_track_file(path: &Path) -> anyhow::Result<Vec<TrackParams>> {
    let what = || format!("cannot use --track {}", path.display());
    let text = std::fs::read_to_string(path).with_context(what)?;
    let doc: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("invalid JSON: {e}"))
        .with_context(what)?;
    let list = match &doc {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("sections") {
            Some(serde_json::Value::Array(a)) => a,
            _ => {
                return Err(anyhow::anyhow!(
                    "expected an object with a \"sections\" array, as `railrough identify --json` prints"
                ))
                .with_context(what)
            }
        },
        _ => {
            return Err(anyhow::anyhow!(
                "expected an object with a \"sections\" array"
            ))
            .with_context(what)
        }
    };
    let mut out = Vec::with_capacity(list.len());
    for (i, v) in list.iter().enumerate() {
        if v.get("bands").is_some() || v.get("track_source").is_some() {
            return Err(anyhow::anyhow!(
                "section {i} holds band levels: this is a `railrough derive --json` document, \
                 not the identified track of `railrough identify --json`"
            ))
            .with_context(what);
        }
        let p: TrackParams = serde_json::from_value(v.clone())
            .map_err(|e| {
                anyhow::anyhow!(
                    "section {i}: {e} (each needs start_m, end_m, foundation_stiffness, \
                     foundation_damping; trustworthy is optional)"
                )
            })
            .with_context(what)?;
        let ok = p.start_m.is_finite()
            && p.end_m > p.start_m
            && p.end_m.is_finite()
            && p.foundation_stiffness.is_finite()
            && p.foundation_stiffness > 0.0
            && p.foundation_damping.is_finite()
            && p.foundation_damping >= 0.0;
        if !ok {
            return Err(anyhow::anyhow!(
                "section {i}: start_m {} < end_m {} m, foundation_stiffness {} > 0 N/m^2 and \
                 foundation_damping {} >= 0 N s/m^2 are required",
                p.start_m,
                p.end_m,
                p.foundation_stiffness,
                p.foundation_damping
            ))
            .with_context(what);
        }
        out.push(p);
    }
    if out.is_empty() {
        return Err(anyhow::anyhow!("it holds no identified section")).with_context(what);
    }
    Ok(out)
}

/// Reads a stored wheel spectrum; warns when its circumference is not the model's wheel.
fn read_wheel_spectrum(
    path: &Path,
    model: &Model,
    ctx: &Context,
) -> anyhow::Result<(WheelSpectrum, String)> {
    let what = || format!("cannot use --wheel-spectrum {}", path.display());
    let text = std::fs::read_to_string(path).with_context(what)?;
    let w: WheelSpectrum = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("not a wheel spectrum as `railrough separate` writes it: {e}"))
        .with_context(what)?;
    if w.kind != WHEEL_SPECTRUM_KIND || w.version != 1 {
        return Err(anyhow::anyhow!(
            "kind \"{}\" version {}; expected kind \"{WHEEL_SPECTRUM_KIND}\" version 1",
            w.kind,
            w.version
        ))
        .with_context(what);
    }
    if w.bands
        .iter()
        .any(|b| !(b.wavelength_m > 0.0 && b.level_db.is_finite()))
    {
        bail!(
            "{}: every band needs a positive wavelength_m (m) and a finite level_db (dB re 1 um)",
            what()
        );
    }
    let c = model.wheel_circumference();
    if (w.circumference_m / c - 1.0).abs() > 0.01 {
        ctx.progress(format_args!(
            "warning: the wheel spectrum was averaged over a {:.4} m circumference, the model's \
             wheel has {:.4} m; is it the same wheel?",
            w.circumference_m, c
        ));
    }
    Ok((w, path.display().to_string()))
}

fn section_json<'a>(
    s: &'a SectionResult,
    wheel: Option<&WheelBands>,
    narrowband: bool,
) -> SectionJson<'a> {
    let bands = s
        .bands
        .iter()
        .enumerate()
        .map(|(i, b)| BandJson {
            wavelength_m: b.wavelength_m,
            level_db: b.level_db,
            limit_db: b.limit_db,
            exceedance_db: b.exceedance_db,
            combined_level_db: wheel.map(|w| w.combined_db[i]),
            wheel_level_db: wheel.map(|w| w.wheel_db[i]),
            wheel_floored: wheel.map(|w| w.floored[i]),
            sleeper_passing: sleeper_flag(s, i).is_some(),
            sleeper_passing_removed_db: sleeper_flag(s, i),
        })
        .collect();
    let (above, max_exc) = exceedances(&s.bands);
    SectionJson {
        index: s.index,
        start_m: s.start_m,
        end_m: s.end_m,
        speed_mps: s.speed_mps,
        speed_min_mps: s.speed_min_mps,
        speed_max_mps: s.speed_max_mps,
        segments_used: s.segments_used,
        segments_excluded: &s.segments_excluded,
        excluded_length_m: s.excluded_length_m,
        foundation_stiffness: s.foundation_stiffness,
        foundation_damping: s.foundation_damping,
        track_source: &s.track_source,
        // True only when at least one band had a wheel level to subtract.
        wheel_subtracted: wheel.is_some_and(|w| w.wheel_db.iter().any(Option::is_some)),
        bands_above_limit: above,
        max_exceedance_db: max_exc.map(|m| m.1),
        bands,
        sleeper_passing: s.sleeper_passing.as_ref(),
        narrowband: narrowband.then_some(&s.narrowband),
    }
}

/// The level change of band `i` when the sleeper-passing lines affected it, dB.
fn sleeper_flag(s: &SectionResult, i: usize) -> Option<f64> {
    let sp = s.sleeper_passing.as_ref()?;
    sp.band_flagged
        .get(i)
        .copied()
        .unwrap_or(false)
        .then(|| sp.band_removed_db[i])
}

/// Number of bands above the limit, and the largest exceedance with its wavelength.
fn exceedances(bands: &[BandLevel]) -> (usize, Option<(f64, f64)>) {
    let above = bands
        .iter()
        .filter(|b| b.exceedance_db.is_some_and(|e| e > 0.0))
        .count();
    let max = bands
        .iter()
        .filter_map(|b| b.exceedance_db.map(|e| (b.wavelength_m, e)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    (above, max)
}

/// Bands present in any section, long to short wavelength.
fn band_union(sections: &[SectionResult]) -> Vec<f64> {
    let mut all: Vec<f64> = Vec::new();
    for b in sections.iter().flat_map(|s| &s.bands) {
        if !all.iter().any(|w| same_band(*w, b.wavelength_m)) {
            all.push(b.wavelength_m);
        }
    }
    all.sort_by(|a, b| b.total_cmp(a));
    all
}

/// Nominal wavelengths are stored as printed; two bands are the same within 1e-6 relative.
fn same_band(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-6
}

fn level_of(s: &SectionResult, w: f64) -> Option<f64> {
    s.bands
        .iter()
        .find(|b| same_band(b.wavelength_m, w))
        .map(|b| b.level_db)
}

/// The roughness map: one row per derived section, one column per band (dB re 1 um).
fn write_map_csv(mut out: crate::output::OutputFile, d: &Derivation) -> anyhow::Result<()> {
    let bands = band_union(&d.sections);
    let mut s = String::from("start_m,end_m,speed_mps");
    for w in &bands {
        write!(s, ",L_{w}m")?;
    }
    s.push('\n');
    for sec in &d.sections {
        write!(
            s,
            "{:.3},{:.3},{:.3}",
            sec.start_m, sec.end_m, sec.speed_mps
        )?;
        for w in &bands {
            s.push(',');
            if let Some(l) = level_of(sec, *w) {
                write!(s, "{l:.3}")?;
            }
        }
        s.push('\n');
    }
    out.writer()
        .write_all(s.as_bytes())
        .context("cannot write --csv")?;
    out.commit()
}

/// Writes each section's spectrum (SVG and PNG) and, with several sections, the heat maps;
/// returns the number of files written.
fn write_plots(
    dir: &Path,
    d: &Derivation,
    wheel_bands: &[Option<WheelBands>],
    wheel: Option<&WheelSpectrum>,
) -> anyhow::Result<usize> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the --plot directory {}", dir.display()))?;
    let limit: Vec<(f64, f64)> = iso3095_2013_limit()
        .iter()
        .map(|(b, l)| (b.nominal_wavelength_m(), l))
        .collect();
    let mut written = 0;
    for (sec, wb) in d.sections.iter().zip(wheel_bands) {
        let level: Vec<(f64, f64)> = sec
            .bands
            .iter()
            .map(|b| (b.wavelength_m, b.level_db))
            .collect();
        // The derived spectrum is drawn last, on top of the references.
        let mut series = vec![Series {
            name: "ISO 3095:2013 limit".into(),
            points: limit.clone(),
            style: LineStyle::Dashed,
            colour: 6,
        }];
        if let (Some(w), Some(spec)) = (wb, wheel) {
            series.push(Series {
                name: "combined (before subtraction)".into(),
                points: sec
                    .bands
                    .iter()
                    .zip(&w.combined_db)
                    .map(|(b, l)| (b.wavelength_m, *l))
                    .collect(),
                style: LineStyle::Dashed,
                colour: 1,
            });
            series.push(Series {
                name: "stored wheel spectrum".into(),
                points: spec
                    .bands
                    .iter()
                    .map(|b| (b.wavelength_m, b.level_db))
                    .collect(),
                style: LineStyle::Dashed,
                colour: 2,
            });
        }
        series.push(Series {
            name: if wb.is_some() {
                "rail roughness (wheel subtracted)".into()
            } else {
                "derived rail roughness".into()
            },
            points: level.clone(),
            style: LineStyle::Solid,
            colour: 0,
        });
        series.push(Series {
            name: String::new(),
            points: level,
            style: LineStyle::Markers,
            colour: 0,
        });
        let spec = PlotSpec {
            title: format!(
                "Section {}: {:.1}-{:.1} m, {:.1} m/s",
                sec.index, sec.start_m, sec.end_m, sec.speed_mps
            ),
            x_label: "Wavelength (m)".into(),
            y_label: "Roughness level (dB re 1 \u{b5}m)".into(),
            log_x: true,
            series,
            markers: Vec::new(),
        };
        for ext in ["svg", "png"] {
            let path = dir.join(format!("section-{:03}.{ext}", sec.index));
            plot::wavelength_plot(&path, &spec)?;
            written += 1;
        }
    }
    if d.sections.len() >= 2 {
        for (stem, value_label, title, exceed) in [
            (
                "map",
                "Roughness level (dB re 1 \u{b5}m)",
                "Rail roughness along the track",
                false,
            ),
            (
                "map-exceedance",
                "Level above ISO 3095:2013 limit (dB)",
                "Exceedance of the ISO 3095:2013 limit along the track",
                true,
            ),
        ] {
            let spec = heatmap_spec(d, value_label, title, exceed);
            if spec.values.iter().flatten().all(|v| !v.is_finite()) {
                continue;
            }
            for ext in ["svg", "png"] {
                plot::heatmap(&dir.join(format!("{stem}.{ext}")), &spec)?;
                written += 1;
            }
        }
    }
    Ok(written)
}

/// Columns along the track (derived sections; skipped stretches and gaps as missing cells),
/// rows of bands with the shortest wavelength at the bottom.
fn heatmap_spec(d: &Derivation, value_label: &str, title: &str, exceedance: bool) -> HeatmapSpec {
    let mut cols: Vec<(f64, f64, Option<&SectionResult>)> = d
        .sections
        .iter()
        .map(|s| (s.start_m, s.end_m, Some(s)))
        .chain(d.skipped.iter().map(|s| (s.start_m, s.end_m, None)))
        .filter(|c| c.1 > c.0)
        .collect();
    cols.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut edges = vec![cols[0].0];
    let mut cells: Vec<Option<&SectionResult>> = Vec::new();
    for (a, b, s) in cols {
        let last = *edges.last().unwrap_or(&a);
        // Sections tile the track; a start beyond the last end (1 mm slack for rounding) is
        // a hole, drawn as a missing column.
        if a > last + 1e-3 {
            edges.push(a);
            cells.push(None);
        }
        if b > *edges.last().unwrap_or(&a) {
            edges.push(b);
            cells.push(s);
        }
    }
    let bands = band_union(&d.sections);
    let rows: Vec<f64> = bands.iter().rev().copied().collect();
    let values = rows
        .iter()
        .map(|w| {
            cells
                .iter()
                .map(|c| {
                    c.and_then(|s| {
                        s.bands
                            .iter()
                            .find(|b| same_band(b.wavelength_m, *w))
                            .and_then(|b| {
                                if exceedance {
                                    b.exceedance_db
                                } else {
                                    Some(b.level_db)
                                }
                            })
                    })
                    .unwrap_or(f64::NAN)
                })
                .collect()
        })
        .collect();
    HeatmapSpec {
        title: title.into(),
        x_label: "Position (m)".into(),
        y_label: "Band wavelength (m)".into(),
        value_label: value_label.into(),
        x_edges: edges,
        y_labels: rows.iter().map(|w| format!("{w}")).collect(),
        values,
        range: None,
    }
}

fn fmt_opt(v: Option<f64>, width: usize, signed: bool) -> String {
    match v {
        Some(x) if signed => format!("{x:>+width$.2}"),
        Some(x) => format!("{x:>width$.2}"),
        None => format!("{:>width$}", "-"),
    }
}

fn text_report(
    args: &Args,
    d: &Derivation,
    wheel_bands: &[Option<WheelBands>],
    faults: &[FaultReport],
    start_m: f64,
) -> anyhow::Result<String> {
    let mut s = String::new();
    let st = &d.settings;
    writeln!(
        s,
        "recording: {}   model: {}",
        args.input.recording.display(),
        args.input.model.display()
    )?;
    writeln!(
        s,
        "sections of {} x {} m segments at {:.0} % overlap ({:.2} m) from {:.2} m; \
         levels in dB re 1 um, limit ISO 3095:2013",
        st.segments,
        st.segment_length_m,
        st.overlap * 100.0,
        st.section_length_m(),
        start_m
    )?;
    let mut summary = Vec::new();
    for (sec, wb) in d.sections.iter().zip(wheel_bands) {
        writeln!(s)?;
        writeln!(
            s,
            "section {}: {:.2}-{:.2} m, {:.2} m/s (segments {:.2}-{:.2} m/s), {}/{} segments, \
             track: {} (k'_f = {:.4e} N/m^2, c'_f = {:.4e} N s/m^2)",
            sec.index,
            sec.start_m,
            sec.end_m,
            sec.speed_mps,
            sec.speed_min_mps,
            sec.speed_max_mps,
            sec.segments_used,
            st.segments,
            sec.track_source,
            sec.foundation_stiffness,
            sec.foundation_damping
        )?;
        if wb.is_some() {
            writeln!(
                s,
                "  {:>14}  {:>10}  {:>10}  {:>15}  {:>13}  {:>10}",
                "wavelength (m)",
                "level (dB)",
                "limit (dB)",
                "exceedance (dB)",
                "combined (dB)",
                "wheel (dB)"
            )?;
        } else {
            writeln!(
                s,
                "  {:>14}  {:>10}  {:>10}  {:>15}",
                "wavelength (m)", "level (dB)", "limit (dB)", "exceedance (dB)"
            )?;
        }
        for (i, b) in sec.bands.iter().enumerate() {
            let mark = if b.exceedance_db.is_some_and(|e| e > 0.0) {
                " *"
            } else {
                "  "
            };
            write!(
                s,
                "  {:>14}  {:>10.2}  {}  {}{mark}",
                b.wavelength_m,
                b.level_db,
                fmt_opt(b.limit_db, 10, false),
                fmt_opt(b.exceedance_db, 15, true)
            )?;
            if let Some(w) = wb {
                write!(
                    s,
                    "  {:>13.2}  {}{}",
                    w.combined_db[i],
                    fmt_opt(w.wheel_db[i], 10, false),
                    if w.floored[i] {
                        " (wheel dominates: floor)"
                    } else {
                        ""
                    }
                )?;
            }
            if let Some(r) = sleeper_flag(sec, i) {
                write!(s, "  sleeper passing: {r:+.2} dB removed")?;
            }
            writeln!(s)?;
        }
        if let Some(sp) = sec
            .sleeper_passing
            .as_ref()
            .filter(|sp| !sp.lines.is_empty())
        {
            let lines: Vec<String> = sp
                .lines
                .iter()
                .map(|l| format!("{:.4} m", l.wavelength_m))
                .collect();
            writeln!(
                s,
                "  sleeper passing (spacing {} m): lines at {} subtracted",
                sp.spacing_m,
                lines.join(", ")
            )?;
        }
        for e in &sec.segments_excluded {
            writeln!(
                s,
                "  excluded segment {} ({:.2}-{:.2} m): {}",
                e.index, e.start_m, e.end_m, e.reason
            )?;
        }
        if args.narrowband {
            writeln!(
                s,
                "  narrowband roughness PSD (before any wheel subtraction), line spacing {} cycles/m:",
                sec.narrowband.dk_cpm
            )?;
            writeln!(
                s,
                "  {:>14}  {:>22}",
                "wavelength (m)", "PSD (m^2/(cycle/m))"
            )?;
            for (w, p) in sec.narrowband.wavelength_m.iter().zip(&sec.narrowband.psd) {
                writeln!(s, "  {w:>14.6}  {p:>22.6e}")?;
            }
        }
        let line = section_summary(sec, wb.is_some());
        writeln!(s, "  {line}")?;
        summary.push(line);
    }
    write_summary(
        &mut s,
        &summary,
        &d.skipped,
        "faults in the recording (their segments are excluded):",
        faults,
    )?;
    Ok(s)
}

fn section_summary(sec: &SectionResult, wheel: bool) -> String {
    let (above, max) = exceedances(&sec.bands);
    let range = match (sec.bands.first(), sec.bands.last()) {
        (Some(a), Some(b)) => format!("{} m to {} m", a.wavelength_m, b.wavelength_m),
        _ => "none".into(),
    };
    let limit = match max {
        Some((w, e)) if above > 0 => {
            format!("{above} above the limit, largest {e:+.2} dB at {w} m")
        }
        Some((w, e)) => format!("none above the limit (closest {e:+.2} dB at {w} m)"),
        None => "no band with a limit".into(),
    };
    format!(
        "section {} ({:.2}-{:.2} m, {:.2} m/s): {} bands ({range}){}, {limit}",
        sec.index,
        sec.start_m,
        sec.end_m,
        sec.speed_mps,
        sec.bands.len(),
        if wheel { ", wheel subtracted" } else { "" }
    )
}
