//! The paper's experiments end to end on built-in defaults (`railrough reproduce`).
//!
//! Three seeded simulations on the paper's Table 1 (20 m/s, 25.6 kHz, ISO 3095:2013 limit
//! roughness):
//!
//! 1. Fig. 1(b): 5 m + 62 m; roughness derived with the exact parameters and with k'_f
//!    x 0.8 and x 1.2, against the actual roughness.
//! 2. Table 2 and Fig. 2: 5 m + 124 m; k'_f and c'_f identified from 30 x 8 m segments with
//!    the actual wheel mass and with it 20 % high; the roughness derived with them.
//! 3. Fig. 3: the rail with 40 mm and 200 mm corrugation and a wheel (CNOSSOS cast-iron
//!    shape + 8 dB, a proxy for the paper's X2 wheel); wheel and rail separated by
//!    synchronous averaging over 18 revolutions.
//!
//! Every "actual" spectrum is computed from the roughness profile itself with the same
//! distance-aligned segments, window, averaging and bands as the derivation.

use crate::error::{anyhow, bail, Context as _, Error};
use crate::plot::{line_plot, write_line_csv, LineStyle, Marker, PlotSpec, Series};
use railrough_derive::{
    derive_recording, identify_recording, max_band_error_db, profile_spectrum,
    separate::separation_length_m, separate_section, BandLevel, DeriveSettings, Deriver,
    IdentifiedSection, Samples, SectionResult, SectionSpan, SeparateSettings, SeparatedSection,
    TrackSource,
};
use railrough_dynamics::{p2, simulate, Contact, Model, SimOutput, SimSettings, SpeedProfile};
use railrough_fit::IdentifySettings;
use railrough_spectra::{
    add_corrugation, amplitude_from_band_level, cnossos_wheel, iso3095_2013_limit,
    iso3095_2013_limit_extended, synthesize, synthesize_wheel, Band, Profile, SynthesisSpec,
    WheelClass,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The built-in seed (any seed works; this one is what the README quotes).
pub const DEFAULT_SEED: u64 = 20_190_709;

/// Vehicle speed of every experiment, m/s (Table 1).
const SPEED_MPS: f64 = 20.0;
/// Sample rate of the simulated recordings, Hz.
const SAMPLE_RATE_HZ: f64 = 25_600.0;
/// Spectra start this far into each simulation to skip the start-up transient (paper 3.1).
const START_M: f64 = 5.0;
/// Roughness profile spacing, m: 8 samples per wavelength at the shortest synthesised band.
const PROFILE_DX_M: f64 = 0.25e-3;
/// Corrugation of the Fig. 3 rail: (wavelength m, band level dB re 1 um). The paper gives no
/// amplitudes; these sit about 6 dB above the ISO limit in their bands.
const CORRUGATION: [(f64, f64); 2] = [(0.040, 2.8), (0.200, 17.0)];
/// Offset of the wheel roughness over the CNOSSOS cast-iron spectrum, dB: brings the wheel
/// up to about 20 dB above the rail, as in the paper's Fig. 3.
const WHEEL_OFFSET_DB: f64 = 8.0;

/// The figures the README lists, plus context.
#[derive(Debug, Serialize)]
struct Summary {
    p2_hz: f64,
    p2_accel_peak_hz: f64,
    p2_wavelength_m: f64,
    fig1b: Fig1b,
    table2: Table2,
    fig2b: Fig2b,
    fig3: Fig3,
    seed: u64,
    runtime_s: f64,
}

#[derive(Debug, Serialize)]
struct Fig1b {
    max_error_db_exact: f64,
    max_error_db_kf_minus20: f64,
    max_error_db_kf_plus20: f64,
    shortest_band_m: f64,
}

#[derive(Debug, Serialize)]
struct Foundation {
    foundation_stiffness: f64,
    foundation_damping: f64,
    stiffness_deviation_pct: f64,
    damping_deviation_pct: f64,
    trustworthy: bool,
}

#[derive(Debug, Serialize)]
struct Table2 {
    actual_mw: Foundation,
    mw_plus20: Foundation,
}

#[derive(Debug, Serialize)]
struct Fig2b {
    max_error_db_identified: f64,
    long_wave_error_db_mw_plus20_true_foundation: f64,
    long_wave_error_db_mw_plus20_identified_foundation: f64,
}

#[derive(Debug, Serialize)]
struct Fig3 {
    rail_max_error_db: f64,
    wheel_max_error_db: f64,
    rail_psd_subtraction_max_error_db: f64,
    combined_max_error_db: f64,
    circumference_nominal_m: f64,
    circumference_used_m: f64,
}

/// What a reproduction reports while it runs.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum ReproduceEvent<'a> {
    /// A step begins (`[2/5] Fig. 1(b): simulating ...`).
    Step(&'a str),
    /// A simulation has done this fraction of its run, 0 to 1.
    Simulating(f64),
    /// A simulation is done.
    Simulated,
}

/// The result of a reproduction: the summary (also in `summary.json`) and a text table of
/// it.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// `summary.json` as written (pretty JSON, with the final line break).
    pub summary_json: String,
    /// The figures as a table for a terminal.
    pub table: String,
    /// Wall time, s.
    pub runtime_s: f64,
}

/// Runs the whole reproduction with roughness `seed` and writes figures, tables and
/// `summary.json` to the folder `out` (`what` names it in messages), built under a
/// temporary name beside it and renamed when complete, so an interrupted run leaves the
/// earlier folder (or none), never a mix of old and new.
pub fn reproduce(
    out: &Path,
    what: &str,
    seed: u64,
    events: &mut dyn FnMut(ReproduceEvent<'_>),
) -> Result<Reproduction, Error> {
    let t0 = Instant::now();
    let out_dir = crate::output::OutputDir::create(out, what, "summary.json")?;
    let staging = out_dir.staging().to_path_buf();
    let out = staging.as_path();
    let model = Model::table1();
    let settings = DeriveSettings::default();

    events(ReproduceEvent::Step("[1/5] model: P2 resonance of Table 1"));
    let p2 = p2(&model).context("P2 of Table 1")?;
    plot_transfer(out, &model, &p2)?;

    events(ReproduceEvent::Step(
        "[2/5] Fig. 1(b): simulating 5 m + 62 m of ISO 3095 limit roughness",
    ));
    let rail1 = iso_rail(START_M + settings.section_length_m() + 2.0, seed)?;
    let rec1 = simulate_case(events, &model, &rail1, None)?;
    let exact = derive_first(&rec1, &model, &settings)?;
    let kf_m20 = derive_first(
        &rec1,
        &model.with_foundation(0.8 * model.track.k_f, model.track.c_f),
        &settings,
    )?;
    let kf_p20 = derive_first(
        &rec1,
        &model.with_foundation(1.2 * model.track.k_f, model.track.c_f),
        &settings,
    )?;
    let actual1 = actual_bands(&rail1, &exact, &settings)?;
    let fig1b = Fig1b {
        max_error_db_exact: band_error(&exact.bands, &actual1, "max_error_db_exact")?,
        max_error_db_kf_minus20: band_error(&kf_m20.bands, &actual1, "max_error_db_kf_minus20")?,
        max_error_db_kf_plus20: band_error(&kf_p20.bands, &actual1, "max_error_db_kf_plus20")?,
        shortest_band_m: exact.bands.last().map_or(f64::NAN, |b| b.wavelength_m),
    };
    plot_relative_to_limit(
        out,
        "fig1b",
        "Fig. 1(b): roughness relative to the ISO 3095:2013 limit, exact and \u{b1}20 % k'f",
        &[
            ("actual", &actual1, LineStyle::Solid),
            (
                "derived, exact parameters",
                &exact.bands,
                LineStyle::Markers,
            ),
            (
                "derived, k'f \u{2212}20 %",
                &kf_m20.bands,
                LineStyle::Dashed,
            ),
            ("derived, k'f +20 %", &kf_p20.bands, LineStyle::Dashed),
        ],
    )?;

    events(ReproduceEvent::Step(
        "[3/5] Table 2: simulating 5 m + 124 m and identifying k'f, c'f from P2",
    ));
    let id_settings = DeriveSettings::identification();
    let rail2 = iso_rail(
        START_M + id_settings.section_length_m() + 2.0,
        seed.wrapping_add(1),
    )?;
    let rec2 = simulate_case(events, &model, &rail2, None)?;
    let model_mw = {
        let mut m = model;
        m.vehicle.m_w *= 1.2;
        m
    };
    let id_actual = identify_first(&rec2, &model, &id_settings)?;
    let id_mw = identify_first(&rec2, &model_mw, &id_settings)?;
    let foundation = |id: &IdentifiedSection| Foundation {
        foundation_stiffness: id.fit.foundation_stiffness,
        foundation_damping: id.fit.foundation_damping,
        stiffness_deviation_pct: 100.0 * (id.fit.foundation_stiffness / model.track.k_f - 1.0),
        damping_deviation_pct: 100.0 * (id.fit.foundation_damping / model.track.c_f - 1.0),
        trustworthy: id.fit.trustworthy,
    };
    let table2 = Table2 {
        actual_mw: foundation(&id_actual),
        mw_plus20: foundation(&id_mw),
    };
    plot_fig2a(out, &model, &id_actual)?;

    events(ReproduceEvent::Step(
        "[4/5] Fig. 2(b): roughness derived with the identified parameters",
    ));
    let ident = derive_first(&rec2, &id_actual.fit.fitted_model(&model), &settings)?;
    let mw_true = derive_first(&rec2, &model_mw, &settings)?;
    let mw_ident = derive_first(&rec2, &id_mw.fit.fitted_model(&model_mw), &settings)?;
    let actual2 = actual_bands(&rail2, &ident, &settings)?;
    let long = |b: &[BandLevel]| -> Vec<BandLevel> {
        b.iter()
            .filter(|x| x.wavelength_m >= 0.2 - 1e-9 && x.wavelength_m <= 1.0 + 1e-9)
            .copied()
            .collect()
    };
    let fig2b = Fig2b {
        max_error_db_identified: band_error(&ident.bands, &actual2, "max_error_db_identified")?,
        long_wave_error_db_mw_plus20_true_foundation: band_error(
            &long(&mw_true.bands),
            &actual2,
            "long_wave_error_db_mw_plus20_true_foundation",
        )?,
        long_wave_error_db_mw_plus20_identified_foundation: band_error(
            &long(&mw_ident.bands),
            &actual2,
            "long_wave_error_db_mw_plus20_identified_foundation",
        )?,
    };
    plot_relative_to_limit(
        out,
        "fig2b",
        "Fig. 2(b): roughness derived with identified k'f, c'f, relative to the ISO limit",
        &[
            ("actual", &actual2, LineStyle::Solid),
            ("derived, identified", &ident.bands, LineStyle::Markers),
            (
                "m_w +20 %, true foundation",
                &mw_true.bands,
                LineStyle::Dashed,
            ),
            (
                "m_w +20 %, identified foundation",
                &mw_ident.bands,
                LineStyle::Dashed,
            ),
        ],
    )?;

    events(ReproduceEvent::Step(
        "[5/5] Fig. 3: wheel and rail roughness, separated by synchronous averaging",
    ));
    let sep = SeparateSettings::for_wheel_diameter(model.vehicle.wheel_diameter);
    let len3 = START_M + separation_length_m(&sep, &settings) + 2.0;
    let mut rail3 = iso_rail(len3, seed.wrapping_add(2))?;
    for (i, (wavelength, level)) in CORRUGATION.iter().enumerate() {
        add_corrugation(
            &mut rail3,
            *wavelength,
            amplitude_from_band_level(*level),
            0.7 * i as f64,
        )
        .context("corrugation")?;
    }
    let wheel = wheel_profile(&model, seed.wrapping_add(3))?;
    let rec3 = simulate_case(events, &model, &rail3, Some(&wheel))?;
    let separated = separate_first(&rec3, &model, &settings, &sep)?;
    let wheel_on_track: Vec<f64> = (0..rail3.values_m.len())
        .map(|i| wheel.at(i as f64 * rail3.dx_m))
        .collect();
    let combined_on_track: Vec<f64> = rail3
        .values_m
        .iter()
        .zip(&wheel_on_track)
        .map(|(r, w)| r + w)
        .collect();
    let bands3 = bands_of(&separated.rail.bands);
    let spectrum = |values: &[f64]| -> Result<Vec<BandLevel>, Error> {
        Ok(profile_spectrum(values, rail3.dx_m, START_M, &settings, &bands3)?.1)
    };
    let actual_rail3 = spectrum(&rail3.values_m)?;
    let actual_wheel3 = spectrum(&wheel_on_track)?;
    let actual_comb3 = spectrum(&combined_on_track)?;
    let fig3 = Fig3 {
        rail_max_error_db: band_error(&separated.rail.bands, &actual_rail3, "rail_max_error_db")?,
        wheel_max_error_db: band_error(
            &separated.wheel.bands,
            &actual_wheel3,
            "wheel_max_error_db",
        )?,
        rail_psd_subtraction_max_error_db: band_error(
            &separated.rail_psd_subtraction.bands,
            &actual_rail3,
            "rail_psd_subtraction_max_error_db",
        )?,
        combined_max_error_db: band_error(
            &separated.combined.bands,
            &actual_comb3,
            "combined_max_error_db",
        )?,
        circumference_nominal_m: separated.circumference.nominal_m,
        circumference_used_m: separated.circumference.used_m,
    };
    plot_fig3(
        out,
        &[
            ("actual wheel", &actual_wheel3, LineStyle::Solid, 1),
            ("actual rail", &actual_rail3, LineStyle::Solid, 0),
            ("actual combined", &actual_comb3, LineStyle::Solid, 6),
            (
                "derived wheel",
                &separated.wheel.bands,
                LineStyle::Markers,
                1,
            ),
            (
                "derived rail (time domain sub.)",
                &separated.rail.bands,
                LineStyle::Markers,
                0,
            ),
            (
                "derived rail (PSD subtraction)",
                &separated.rail_psd_subtraction.bands,
                LineStyle::Dashed,
                2,
            ),
        ],
    )?;

    let summary = Summary {
        p2_hz: p2.displacement_peak_hz,
        p2_accel_peak_hz: p2.accel_peak_hz,
        p2_wavelength_m: p2.wavelength_m(SPEED_MPS),
        fig1b,
        table2,
        fig2b,
        fig3,
        seed,
        runtime_s: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&summary)?;
    std::fs::write(out.join("summary.json"), format!("{json}\n"))
        .with_context(|| format!("cannot write {}", out.join("summary.json").display()))?;
    write_band_table(
        &out.join("fig1b.csv"),
        &[
            ("actual", &actual1),
            ("exact", &exact.bands),
            ("kf_minus20", &kf_m20.bands),
            ("kf_plus20", &kf_p20.bands),
        ],
    )?;
    write_band_table(
        &out.join("fig2b.csv"),
        &[
            ("actual", &actual2),
            ("identified", &ident.bands),
            ("mw_plus20_true_foundation", &mw_true.bands),
            ("mw_plus20_identified_foundation", &mw_ident.bands),
        ],
    )?;
    write_band_table(
        &out.join("fig3.csv"),
        &[
            ("actual_wheel", &actual_wheel3),
            ("actual_rail", &actual_rail3),
            ("actual_combined", &actual_comb3),
            ("derived_wheel", &separated.wheel.bands),
            ("derived_rail", &separated.rail.bands),
            (
                "derived_rail_psd_subtraction",
                &separated.rail_psd_subtraction.bands,
            ),
            ("derived_combined", &separated.combined.bands),
        ],
    )?;
    std::fs::write(out.join("table2.csv"), table2_csv(&model, &summary.table2))?;

    out_dir.commit()?;
    Ok(Reproduction {
        summary_json: format!("{json}\n"),
        table: terminal_table(&summary, &model),
        runtime_s: summary.runtime_s,
    })
}

/// The largest band error (dB) of a figure; the lists always share bands here (the
/// actual spectra are taken on the derived bands), so none shared is an error.
fn band_error(derived: &[BandLevel], actual: &[BandLevel], what: &str) -> Result<f64, Error> {
    max_band_error_db(derived, actual).ok_or_else(|| Error::Computation {
        message: crate::error::Message::text(format!(
            "{what}: the derived and the actual spectrum share no band"
        )),
    })
}

/// The shortest band to synthesise: its short-wavelength edge must stay below the
/// recording's Nyquist wavenumber fs / (2 v), because the simulator samples the ABA at the
/// output instants and anything beyond would alias.
fn shortest_synth_band() -> Band {
    let k_nyq = SAMPLE_RATE_HZ / (2.0 * SPEED_MPS);
    let mut b = Band::new(0);
    while Band::new(b.index + 1).upper_wavenumber() < k_nyq {
        b = Band::new(b.index + 1);
    }
    b
}

fn iso_rail(length_m: f64, seed: u64) -> Result<Profile, Error> {
    let spec = SynthesisSpec {
        target: iso3095_2013_limit_extended(),
        offset_db: 0.0,
        longest_band: Band::from_nominal_wavelength(2.0),
        shortest_band: Some(shortest_synth_band()),
        seed,
        gaussian: true,
    };
    // A few metres beyond the run keep the interpolation kernel inside the profile.
    Ok(synthesize(&spec, length_m + 3.0, PROFILE_DX_M)?)
}

fn wheel_profile(model: &Model, seed: u64) -> Result<Profile, Error> {
    let spec = SynthesisSpec {
        target: cnossos_wheel(WheelClass::CastIron),
        offset_db: WHEEL_OFFSET_DB,
        longest_band: Band::from_nominal_wavelength(1.0),
        shortest_band: Some(shortest_synth_band()),
        seed,
        gaussian: true,
    };
    Ok(synthesize_wheel(
        &spec,
        model.vehicle.wheel_diameter,
        PROFILE_DX_M,
    )?)
}

fn simulate_case(
    events: &mut dyn FnMut(ReproduceEvent<'_>),
    model: &Model,
    rail: &Profile,
    wheel: Option<&Profile>,
) -> Result<SimOutput, Error> {
    let length = rail.length_m() - 3.0;
    let out = simulate(
        model,
        &SpeedProfile::Constant(SPEED_MPS),
        length,
        SAMPLE_RATE_HZ,
        &|x| rail.at(x),
        &|s| wheel.map_or(0.0, |w| w.at(s)),
        Contact::Linear,
        &SimSettings::default(),
        &mut |f| events(ReproduceEvent::Simulating(f)),
    )?;
    events(ReproduceEvent::Simulated);
    Ok(out)
}

fn samples(out: &SimOutput) -> Samples<'_> {
    Samples {
        time_s: &out.time_s,
        accel_mps2: &out.accel_mps2,
        position_m: &out.position_m,
        sample_rate_hz: SAMPLE_RATE_HZ,
    }
}

fn derive_first(
    rec: &SimOutput,
    model: &Model,
    settings: &DeriveSettings,
) -> Result<SectionResult, Error> {
    let d = derive_recording(
        &samples(rec),
        &[],
        &TrackSource::Fixed(*model),
        settings,
        Some(START_M),
        &|_, _| {},
    )?;
    match d.sections.into_iter().find(|s| s.index == 0) {
        Some(s) => Ok(s),
        None => bail!(
            "the first section could not be derived: {}",
            skipped_text(&d.skipped)
        ),
    }
}

/// Skipped stretches for a message: `0.00-62.00 m: reason; ...` (none: "nothing derived").
fn skipped_text(skipped: &[railrough_derive::SkippedSection]) -> String {
    if skipped.is_empty() {
        return "nothing derived".to_string();
    }
    skipped
        .iter()
        .map(|k| format!("{:.2}-{:.2} m: {}", k.start_m, k.end_m, k.reason))
        .collect::<Vec<_>>()
        .join("; ")
}

fn identify_first(
    rec: &SimOutput,
    model: &Model,
    settings: &DeriveSettings,
) -> Result<IdentifiedSection, Error> {
    let id = identify_recording(
        &samples(rec),
        &[],
        model,
        settings,
        &IdentifySettings::default(),
        Some(START_M),
        &|_, _| {},
    )?;
    match id.sections.into_iter().find(|s| s.index == 0) {
        Some(s) => Ok(s),
        None => bail!(
            "the first section could not be identified: {}",
            skipped_text(&id.skipped)
        ),
    }
}

fn separate_first(
    rec: &SimOutput,
    model: &Model,
    settings: &DeriveSettings,
    sep: &SeparateSettings,
) -> Result<SeparatedSection, Error> {
    let len = separation_length_m(sep, settings);
    let span = SectionSpan {
        index: 0,
        start_m: START_M,
        end_m: START_M + len,
    };
    let s = samples(rec);
    let (_, data) = s.between(span.start_m, span.end_m);
    let mut deriver = Deriver::new();
    separate_section(&mut deriver, &span, &data, &[], model, settings, sep)
        .map_err(|skip| anyhow!("separation failed: {}", skip.reason))
}

fn bands_of(levels: &[BandLevel]) -> Vec<Band> {
    levels
        .iter()
        .filter_map(|b| Band::from_nominal_wavelength(b.wavelength_m))
        .collect()
}

fn actual_bands(
    rail: &Profile,
    derived: &SectionResult,
    settings: &DeriveSettings,
) -> Result<Vec<BandLevel>, Error> {
    Ok(profile_spectrum(
        &rail.values_m,
        rail.dx_m,
        START_M,
        settings,
        &bands_of(&derived.bands),
    )?
    .1)
}

/// Band levels relative to the ISO 3095:2013 limit (CNOSSOS E extension outside
/// 0.4 m - 3.15 mm, so that the 1 m to 0.5 m bands have a reference too).
fn relative_points(levels: &[BandLevel]) -> Vec<(f64, f64)> {
    let limit = iso3095_2013_limit_extended();
    levels
        .iter()
        .filter_map(|b| {
            let band = Band::from_nominal_wavelength(b.wavelength_m)?;
            Some((b.wavelength_m, b.level_db - limit.level_at(band)?))
        })
        .collect()
}

/// Writes the figure `stem` as SVG and PNG (a wavelength axis is drawn long wavelengths
/// first, as [`line_plot`] does for every spectrum).
fn save_both(dir: &Path, stem: &str, spec: &PlotSpec) -> Result<(), Error> {
    line_plot(&dir.join(format!("{stem}.svg")), spec)?;
    line_plot(&dir.join(format!("{stem}.png")), spec)
}

/// [`save_both`] and the figure's numbers beside it as `stem.csv` (see
/// [`write_line_csv`]), for the figures that have no band table of their own.
fn save_with_table(
    dir: &Path,
    stem: &str,
    spec: &PlotSpec,
    x_column: &str,
    y_column: &str,
) -> Result<(), Error> {
    save_both(dir, stem, spec)?;
    write_line_csv(&dir.join(format!("{stem}.csv")), spec, x_column, y_column)
}

fn plot_relative_to_limit(
    dir: &Path,
    stem: &str,
    title: &str,
    curves: &[(&str, &[BandLevel], LineStyle)],
) -> Result<(), Error> {
    let series = curves
        .iter()
        .enumerate()
        .map(|(i, (name, levels, style))| Series {
            name: name.to_string(),
            points: relative_points(levels),
            style: *style,
            colour: i,
        })
        .collect();
    let spec = PlotSpec {
        title: title.to_string(),
        x_label: "Wavelength (m)".into(),
        y_label: "Level re ISO 3095:2013 limit (dB)".into(),
        log_x: true,
        series,
        markers: vec![Marker {
            x: SPEED_MPS / 61.85,
            label: "P2".into(),
        }],
    };
    save_both(dir, stem, &spec)
}

fn plot_transfer(dir: &Path, model: &Model, p2: &railrough_dynamics::P2) -> Result<(), Error> {
    let points: Vec<(f64, f64)> = (0..=400)
        .map(|i| {
            let f = 5.0 * 1000f64.powf(i as f64 / 400.0);
            let h = model
                .transfer_function(2.0 * std::f64::consts::PI * f)
                .norm();
            (f, 20.0 * h.log10())
        })
        .collect();
    let spec = PlotSpec {
        title: "Roughness-to-ABA transfer function |H(f)|, Table 1".into(),
        x_label: "Frequency (Hz)".into(),
        y_label: "|H| (dB re 1 (m/s\u{b2})/m)".into(),
        log_x: true,
        series: vec![Series {
            name: "|H|, Eq. (2)".into(),
            points,
            style: LineStyle::Solid,
            colour: 0,
        }],
        markers: vec![Marker {
            x: p2.accel_peak_hz,
            label: format!("P2 {:.2} Hz", p2.accel_peak_hz),
        }],
    };
    save_with_table(dir, "hf", &spec, "frequency_hz", "h_db_re_1_mps2_per_m")
}

fn plot_fig2a(dir: &Path, model: &Model, id: &IdentifiedSection) -> Result<(), Error> {
    let fit = &id.fit;
    let (lo, hi) = fit.fit_window_hz;
    let start = model.with_foundation(fit.start_foundation_stiffness, fit.start_foundation_damping);
    let fitted = fit.fitted_model(model);
    let shown = |f: f64| f >= 0.5 * lo && f <= 1.5 * hi;
    let aba: Vec<(f64, f64)> = id
        .aba
        .freq_hz
        .iter()
        .zip(&id.aba.psd)
        .filter(|(f, p)| shown(**f) && **p > 0.0)
        .map(|(f, p)| (*f, 10.0 * p.log10()))
        .collect();
    let curve = |m: &Model| -> Vec<(f64, f64)> {
        id.aba
            .freq_hz
            .iter()
            .filter(|f| shown(**f))
            .map(|&f| {
                let h2 = m
                    .transfer_function(2.0 * std::f64::consts::PI * f)
                    .norm_sqr();
                (f, 10.0 * (h2 * fit.roughness_psd_per_hz(f)).log10())
            })
            .collect()
    };
    let spec = PlotSpec {
        title: "Fig. 2(a): ABA spectrum with the fitted transfer function (30 x 8 m)".into(),
        x_label: "Frequency (Hz)".into(),
        y_label: "ABA PSD (dB re 1 (m/s\u{b2})\u{b2}/Hz)".into(),
        log_x: true,
        series: vec![
            Series {
                name: "ABA (simulated)".into(),
                points: aba,
                style: LineStyle::Solid,
                colour: 6,
            },
            Series {
                name: format!(
                    "fitted |H|: k'f {:.1} MN/m\u{b2}, c'f {:.1} kNs/m\u{b2}",
                    fit.foundation_stiffness / 1e6,
                    fit.foundation_damping / 1e3
                ),
                points: curve(&fitted),
                style: LineStyle::Solid,
                colour: 1,
            },
            Series {
                name: "starting |H| (model file)".into(),
                points: curve(&start),
                style: LineStyle::Dashed,
                colour: 0,
            },
        ],
        markers: vec![
            Marker {
                x: lo,
                label: "window".into(),
            },
            Marker {
                x: hi,
                label: "window".into(),
            },
        ],
    };
    save_with_table(dir, "fig2a", &spec, "frequency_hz", "aba_psd_db")
}

fn plot_fig3(dir: &Path, curves: &[(&str, &[BandLevel], LineStyle, usize)]) -> Result<(), Error> {
    let series = curves
        .iter()
        .map(|(name, levels, style, colour)| Series {
            name: name.to_string(),
            points: levels
                .iter()
                .map(|b| (b.wavelength_m, b.level_db))
                .collect(),
            style: *style,
            colour: *colour,
        })
        .collect();
    let spec = PlotSpec {
        title: "Fig. 3: wheel and rail roughness separated by synchronous averaging (18 rev.)"
            .into(),
        x_label: "Wavelength (m)".into(),
        y_label: "Roughness level (dB re 1 \u{b5}m)".into(),
        log_x: true,
        series,
        markers: vec![],
    };
    save_both(dir, "fig3", &spec)
}

fn write_band_table(path: &Path, columns: &[(&str, &[BandLevel])]) -> Result<(), Error> {
    let limit = iso3095_2013_limit();
    let mut text = String::from("wavelength_m,iso3095_2013_limit_db");
    for (name, _) in columns {
        write!(text, ",{name}_db")?;
    }
    text.push('\n');
    if let Some((_, first)) = columns.first() {
        for b in first.iter() {
            let lim = Band::from_nominal_wavelength(b.wavelength_m)
                .and_then(|band| limit.level_at(band))
                .map_or(String::new(), |l| format!("{l}"));
            write!(text, "{},{lim}", b.wavelength_m)?;
            for (_, col) in columns {
                let v = col
                    .iter()
                    .find(|x| (x.wavelength_m / b.wavelength_m - 1.0).abs() < 1e-6)
                    .map_or(String::new(), |x| format!("{:.3}", x.level_db));
                write!(text, ",{v}")?;
            }
            text.push('\n');
        }
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

fn table2_csv(model: &Model, t: &Table2) -> String {
    format!(
        "parameter,actual,identified_actual_mw,deviation_pct,identified_mw_plus20,deviation_pct\n\
         foundation_stiffness_n_per_m2,{},{:.5e},{:.2},{:.5e},{:.2}\n\
         foundation_damping_ns_per_m2,{},{:.5e},{:.2},{:.5e},{:.2}\n",
        model.track.k_f,
        t.actual_mw.foundation_stiffness,
        t.actual_mw.stiffness_deviation_pct,
        t.mw_plus20.foundation_stiffness,
        t.mw_plus20.stiffness_deviation_pct,
        model.track.c_f,
        t.actual_mw.foundation_damping,
        t.actual_mw.damping_deviation_pct,
        t.mw_plus20.foundation_damping,
        t.mw_plus20.damping_deviation_pct,
    )
}

fn terminal_table(s: &Summary, model: &Model) -> String {
    let rows: Vec<(String, String, String)> = vec![
        (
            "P2 frequency (Hz; displacement / |H| peak)".into(),
            "near 62".into(),
            format!("{:.2} / {:.2}", s.p2_hz, s.p2_accel_peak_hz),
        ),
        (
            "P2 wavelength at 20 m/s (m)".into(),
            "0.32".into(),
            format!("{:.3}", s.p2_wavelength_m),
        ),
        (
            "Fig. 1(b) max error, exact parameters (dB)".into(),
            "very close".into(),
            format!("{:.2}", s.fig1b.max_error_db_exact),
        ),
        (
            "Fig. 1(b) max error, k'f -20 % (dB)".into(),
            "up to 4".into(),
            format!("{:.2}", s.fig1b.max_error_db_kf_minus20),
        ),
        (
            "Fig. 1(b) max error, k'f +20 % (dB)".into(),
            "up to 4".into(),
            format!("{:.2}", s.fig1b.max_error_db_kf_plus20),
        ),
        (
            "Table 2 k'f, actual m_w (MN/m^2)".into(),
            "76.5 (-0.7 %)".into(),
            format!(
                "{:.1} ({:+.1} %)",
                s.table2.actual_mw.foundation_stiffness / 1e6,
                s.table2.actual_mw.stiffness_deviation_pct
            ),
        ),
        (
            "Table 2 c'f, actual m_w (kN s/m^2)".into(),
            "37.7 (+15 %)".into(),
            format!(
                "{:.1} ({:+.1} %)",
                s.table2.actual_mw.foundation_damping / 1e3,
                s.table2.actual_mw.damping_deviation_pct
            ),
        ),
        (
            "Table 2 k'f, m_w +20 % (MN/m^2)".into(),
            "96.6 (+25 %)".into(),
            format!(
                "{:.1} ({:+.1} %)",
                s.table2.mw_plus20.foundation_stiffness / 1e6,
                s.table2.mw_plus20.stiffness_deviation_pct
            ),
        ),
        (
            "Table 2 c'f, m_w +20 % (kN s/m^2)".into(),
            "54.5 (+66 %)".into(),
            format!(
                "{:.1} ({:+.1} %)",
                s.table2.mw_plus20.foundation_damping / 1e3,
                s.table2.mw_plus20.damping_deviation_pct
            ),
        ),
        (
            "Fig. 2(b) max error, identified parameters (dB)".into(),
            "within 1".into(),
            format!("{:.2}", s.fig2b.max_error_db_identified),
        ),
        (
            "Fig. 2(b) 0.2-1 m error, m_w +20 %, true foundation (dB)".into(),
            "larger".into(),
            format!(
                "{:.2}",
                s.fig2b.long_wave_error_db_mw_plus20_true_foundation
            ),
        ),
        (
            "Fig. 2(b) 0.2-1 m error, m_w +20 %, identified (dB)".into(),
            "smaller".into(),
            format!(
                "{:.2}",
                s.fig2b.long_wave_error_db_mw_plus20_identified_foundation
            ),
        ),
        (
            "Fig. 3 rail, time-domain subtraction, max error (dB)".into(),
            "close".into(),
            format!("{:.2}", s.fig3.rail_max_error_db),
        ),
        (
            "Fig. 3 wheel, max error (dB)".into(),
            "up to 5".into(),
            format!("{:.2}", s.fig3.wheel_max_error_db),
        ),
        (
            "Fig. 3 rail, PSD subtraction, max error (dB)".into(),
            "within 1.5".into(),
            format!("{:.2}", s.fig3.rail_psd_subtraction_max_error_db),
        ),
    ];
    let w0 = rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    let w1 = rows.iter().map(|r| r.1.len()).max().unwrap_or(0).max(5);
    let mut out = format!(
        "railrough reproduce: Carrigan & Talbot, Table 1 (k'f {:.1} MN/m^2, c'f {:.1} kN s/m^2), \
         20 m/s, seed {}\n\n{:<w0$}  {:<w1$}  ours\n",
        model.track.k_f / 1e6,
        model.track.c_f / 1e3,
        s.seed,
        "result",
        "paper"
    );
    for (a, b, c) in &rows {
        let _ = writeln!(out, "{a:<w0$}  {b:<w1$}  {c}");
    }
    out
}
