//! Track foundation stiffness k'_f and damping c'_f per section, from the P2 resonance in
//! the axle-box acceleration spectrum (paper Section 4), and the report
//! `railrough identify --json` prints.

use crate::error::{Error, Message};
use crate::options::IdentifyOptions;
use crate::recording::FaultReport;
use crate::report::{read_options, RecordingSummary};
use crate::stream::{fault_reports, stream_recording, Input};
use crate::Event;
use railrough_derive::identify::identify_stream;
use railrough_derive::{DeriveSettings, ExcludedSegment, IdentifiedSection, SkippedSection};
use railrough_dynamics::Model;
use railrough_fit::{BandTerm, CanoEstimate, FitFlags, FitWindow, IdentifySettings};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The report of an identification: `railrough identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyReport {
    /// The identified sections, in track order.
    pub sections: Vec<IdentifySection>,
    /// Every stretch of the recording that is not in `sections`, with the reason (the
    /// remainder at the end included).
    pub skipped: Vec<SkippedSection>,
    /// Faults found in the recording (their segments are excluded).
    pub faults: Vec<FaultReport>,
    /// The settings used.
    pub settings: IdentifySettingsReport,
    /// What was read.
    pub recording: RecordingSummary,
    /// The model whose foundation values were the starting point.
    pub model: IdentifyModelReport,
}

/// One identified section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifySection {
    pub index: usize,
    /// Start and end position, m.
    pub start_m: f64,
    pub end_m: f64,
    /// Mean speed over the used segments, m/s.
    pub speed_mps: f64,
    pub segments_used: usize,
    /// Segments left out, each with its position and reason.
    pub segments_excluded: Vec<ExcludedSegment>,
    /// The identified pair with their standard errors, under the model's keys:
    /// `foundation_stiffness` (k'_f, N/m^2) and `foundation_damping` (c'_f, N s/m^2) for
    /// Euler-Winkler; `ballast_stiffness` (N/m) and `ballast_damping` (N s/m) per rail seat,
    /// with `ballast_stiffness_std_error` and `ballast_damping_std_error`, for the layered
    /// tracks.
    #[serde(flatten)]
    pub values: serde_json::Map<String, serde_json::Value>,
    /// Total standard errors (statistical and model parts), units of the values.
    pub stiffness_std_error: f64,
    pub damping_std_error: f64,
    /// 95 % intervals [low, high], units of the values.
    pub stiffness_interval_95: [f64; 2],
    pub damping_interval_95: [f64; 2],
    /// The statistical (Jacobian) part and the model part (spread over roughness models and
    /// windows) of the standard errors.
    pub stiffness_statistical_std_error: f64,
    pub stiffness_model_std_error: f64,
    pub damping_statistical_std_error: f64,
    pub damping_model_std_error: f64,
    /// Correlation of the two estimates (in log parameters, statistical part).
    pub stiffness_damping_correlation: f64,
    /// Number of fits (roughness models x windows) averaged.
    pub candidate_fits: usize,
    /// Narrow lines (corrugation) left out of the fits, Hz.
    pub narrow_lines_hz: Vec<f64>,
    /// False when any flag is raised; a derivation's track file uses trustworthy sections
    /// only.
    pub trustworthy: bool,
    pub flags: FitFlags,
    /// Explanations of the raised flags.
    pub warnings: Vec<String>,
    /// Root-mean-square residual of the log spectrum over the window, dB, and the scatter
    /// expected from the number of averages, dB.
    pub residual_rms_db: f64,
    pub expected_residual_rms_db: f64,
    /// Levenberg-Marquardt iterations (Jacobian evaluations) and residual evaluations.
    pub iterations: usize,
    pub evaluations: usize,
    /// Termination reason of Levenberg-Marquardt, and whether it counts as success.
    pub termination: String,
    pub converged: bool,
    pub window: WindowReport,
    /// P2 peak found in the smoothed spectrum, Hz (null: no local maximum).
    pub detected_peak_hz: Option<f64>,
    /// Its prominence, and the prominence needed for a clear peak, dB.
    pub peak_prominence_db: f64,
    pub peak_threshold_db: f64,
    /// Range searched for the peak, Hz.
    pub peak_search_hz: [f64; 2],
    /// P2 (displacement-transfer peak) of the fitted model and of the starting model, Hz.
    pub fitted_p2_hz: Option<f64>,
    pub start_p2_hz: f64,
    /// The model's foundation: k'_f N/m^2, c'_f N s/m^2.
    pub start_foundation_stiffness: f64,
    pub start_foundation_damping: f64,
    /// Single-mass damping ratio of the fitted P2.
    pub p2_damping_ratio: f64,
    /// The Cano et al. single-mass baseline at the detected peak (null without a peak).
    pub cano: Option<CanoEstimate>,
    pub roughness: RoughnessReport,
}

/// The fit window of a section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowReport {
    /// Lowest and highest spectral line fitted, Hz.
    pub low_hz: f64,
    pub high_hz: f64,
    /// Number of lines fitted.
    pub lines: usize,
    /// "around-peak" (lower..upper times the detected peak) or "fixed" (`fmin`/`fmax`).
    pub rule: String,
    /// The multiples of the peak, for "around-peak".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<f64>,
}

/// The fitted roughness: ln S(f) = sum_j p_j ln(f/f_ref)^j (+ band term), S the roughness
/// PSD per Hz (m^2/Hz) as the vehicle sees it at the section's speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoughnessReport {
    pub order: usize,
    pub band_term: String,
    /// f_ref, Hz.
    pub reference_hz: f64,
    /// p_0..p_n (nepers), then the band-term coefficients.
    pub coefficients: Vec<f64>,
    /// Nominal centre wavelengths of the bands of the band term, m.
    pub band_wavelengths_m: Vec<f64>,
}

/// The settings of an identification.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifySettingsReport {
    /// m
    pub segment_length_m: f64,
    pub segments: usize,
    /// Fraction of the segment length.
    pub overlap: f64,
    /// m
    pub section_length_m: f64,
    /// Start of the first section, m.
    pub start_m: f64,
    /// The candidate orders of the roughness polynomial.
    pub roughness_orders: Vec<usize>,
    pub roughness_bands: String,
    /// The full fit settings (window rule, search range, bounds as multiples of the model's
    /// values, thresholds).
    pub fit: IdentifySettings,
}

/// The model (SI units, as the model file names its keys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifyModelReport {
    /// The model file (set by [`IdentifyReport::with_model_path`]; null otherwise).
    pub path: Option<String>,
    pub wheel_mass: f64,
    pub bogie_mass: f64,
    pub suspension_stiffness: f64,
    pub suspension_damping: f64,
    pub contact_stiffness: f64,
    pub rail_mass: f64,
    pub rail_bending_stiffness: f64,
    pub foundation_stiffness: f64,
    pub foundation_damping: f64,
}

impl IdentifyReport {
    /// The report with the model file named (`model.path`), as the command line reports it.
    pub fn with_model_path(mut self, path: &Path) -> Self {
        self.model.path = Some(path.display().to_string());
        self
    }

    /// The JSON document, as `railrough identify --json` prints it (without the final line
    /// break).
    pub fn to_json(&self) -> String {
        crate::report::to_json(self)
    }

    /// Reads a report back from its JSON.
    pub fn from_json(text: &str) -> Result<IdentifyReport, Error> {
        crate::report::from_json(text, "identify")
    }
}

/// The band term's name as the options and reports spell it.
pub fn band_term_name(t: BandTerm) -> &'static str {
    match t {
        BandTerm::None => "none",
        BandTerm::Offsets => "offsets",
        _ => "steps",
    }
}

/// Identifies the track under a recording (a file or arrays); also returns the sections
/// as identified (with the ABA spectrum and every candidate fit, for figures).
pub(crate) fn identify_input(
    input: Input<'_>,
    model: &Model,
    options: &IdentifyOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<(IdentifyReport, Vec<IdentifiedSection>), Error> {
    options.validate()?;
    model.validate().map_err(|cause| Error::Dynamics {
        context: Message::text("the model"),
        cause,
    })?;
    let window = match (options.fmin, options.fmax) {
        (Some(low_hz), Some(high_hz)) => FitWindow::Fixed { low_hz, high_hz },
        _ => FitWindow::default(),
    };
    let base = match options.roughness_order {
        Some(order) => IdentifySettings::single_model(usize::from(order)),
        None => IdentifySettings::default(),
    };
    let fit_settings = IdentifySettings {
        window,
        roughness_bands: options.roughness_bands,
        ..base
    };
    let settings = DeriveSettings {
        segment_length_m: options.segment_length,
        segments: options.segments as usize,
        overlap: options.overlap,
        ..DeriveSettings::identification()
    };
    let identify_error = |cause| {
        Error::derive(Message::text(format!("cannot identify the track in {}", input.name())), cause)
    };
    let opts = read_options(options.speed);
    let (st, fault_list, stats) = stream_recording(
        input,
        &opts,
        options.start,
        &mut |p| events(Event::Progress(p)),
        |fs| {
            identify_stream(*model, settings, fit_settings.clone(), options.start, fs)
                .map_err(identify_error)
        },
        |st, t, a, x, bad, settled| st.push(t, a, x, bad, settled).map_err(identify_error),
    )?;
    events(Event::Read {
        stats: &stats,
        faults: fault_list.len(),
    });
    let (sections, skipped) = st.finish().map_err(identify_error)?;
    let start_m = options.start.unwrap_or(stats.first_position_m);
    let report = IdentifyReport {
        sections: sections
            .iter()
            .map(|s| section_report(s, &fit_settings.window, model))
            .collect(),
        skipped,
        faults: fault_reports(&fault_list),
        settings: IdentifySettingsReport {
            segment_length_m: settings.segment_length_m,
            segments: settings.segments,
            overlap: settings.overlap,
            section_length_m: settings.section_length_m(),
            start_m,
            roughness_orders: fit_settings.roughness_orders.clone(),
            roughness_bands: band_term_name(fit_settings.roughness_bands).to_string(),
            fit: fit_settings,
        },
        recording: RecordingSummary::new(&input, &stats),
        model: IdentifyModelReport {
            path: None,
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
    Ok((report, sections))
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

fn section_report(s: &IdentifiedSection, window: &FitWindow, model: &Model) -> IdentifySection {
    let f = &s.fit;
    let (rule, lower, upper) = match *window {
        FitWindow::AroundPeak { lower, upper } => ("around-peak", Some(lower), Some(upper)),
        _ => ("fixed", None, None),
    };
    IdentifySection {
        index: s.index,
        start_m: s.start_m,
        end_m: s.end_m,
        speed_mps: s.speed_mps,
        segments_used: s.segments_used,
        segments_excluded: s.segments_excluded.clone(),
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
        narrow_lines_hz: f.narrow_lines_hz.clone(),
        trustworthy: f.trustworthy,
        flags: f.flags,
        warnings: f.warnings.clone(),
        residual_rms_db: f.residual_rms_db,
        expected_residual_rms_db: f.expected_residual_rms_db,
        iterations: f.iterations,
        evaluations: f.evaluations,
        termination: f.termination.clone(),
        converged: f.converged,
        window: WindowReport {
            low_hz: f.fit_window_hz.0,
            high_hz: f.fit_window_hz.1,
            lines: f.lines_used,
            rule: rule.to_string(),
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
        cano: f.cano,
        roughness: RoughnessReport {
            order: f.roughness.order,
            band_term: band_term_name(f.roughness.band_term).to_string(),
            reference_hz: f.roughness.reference_hz,
            coefficients: f.roughness_coefficients.clone(),
            band_wavelengths_m: f.roughness.band_wavelengths_m.clone(),
        },
    }
}
