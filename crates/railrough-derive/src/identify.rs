//! Track identification along a recording: per section, the Welch ABA spectrum of
//! distance-aligned segments (default 30 x 8 m) is fitted by the model's |H| around P2
//! (paper Section 4; the fit itself is `railrough_fit::identify`).

use crate::error::DeriveError;
use crate::plan::{plan_sections, DeriveSettings, SectionSpan, SkippedSection};
use crate::reason::SkipReason;
use crate::section::{
    check_recording, run_sections, BadRange, Conversion, Deriver, ExcludedSegment, Samples,
};
use railrough_dynamics::Model;
use railrough_fit::{
    identify, AbaSpectrum, Identification, IdentifySettings, HANN_LINE_CORRELATION,
};
use serde::Serialize;

/// The identification of one section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifiedSection {
    /// Zero-based section number along the recording.
    pub index: usize,
    /// Section start position, m.
    pub start_m: f64,
    /// Section end position, m.
    pub end_m: f64,
    /// Mean speed over the used segments, m/s.
    pub speed_mps: f64,
    /// Segments averaged into the spectrum.
    pub segments_used: usize,
    /// Segments left out (faults, standing vehicle), with the reason.
    pub segments_excluded: Vec<ExcludedSegment>,
    /// The fit: foundation_stiffness (N/m^2), foundation_damping (N s/m^2), their standard
    /// errors, the window, the residual, the flags and the Cano et al. baseline.
    #[serde(flatten)]
    pub fit: Identification,
    /// The averaged ABA spectrum that was fitted (not written to JSON; used for plots).
    #[serde(skip)]
    pub aba: AbaSpectrum,
}

/// Identifies one section: the Welch average of its Hann periodograms per Hz on the grid
/// j v_mean / L (Hz), then [`railrough_fit::identify`] with `model` as the starting point.
/// `Err` carries the section as skipped, with the reason.
pub fn identify_section(
    deriver: &mut Deriver,
    span: &SectionSpan,
    data: &Samples<'_>,
    bad: &[BadRange],
    model: &Model,
    settings: &DeriveSettings,
    fit: &IdentifySettings,
) -> Result<IdentifiedSection, SkippedSection> {
    let skip = |reason: SkipReason| span.skipped(reason);
    let avg = deriver
        .average(
            span,
            data,
            bad,
            Conversion::AccelerationPerFrequency,
            settings,
        )
        .map_err(skip)?;
    // Line 0 (DC, removed with the mean) carries no information and a zero would break the
    // log fit.
    let freq_hz: Vec<f64> = (1..avg.psd.len()).map(|j| j as f64 * avg.dk_cpm).collect();
    let aba = AbaSpectrum {
        freq_hz,
        psd: avg.psd[1..].to_vec(),
        speed_mps: avg.speed_mps,
        n_averages: avg.segments_used,
        // The segments are Hann-windowed and the grid is their own line spacing (exactly at
        // constant speed), so neighbouring lines share power.
        line_correlation: HANN_LINE_CORRELATION.to_vec(),
    };
    let result = identify(model, &aba, fit)
        .map_err(|e| skip(SkipReason::FitFailed(format!("fit not possible: {e}"))))?;
    Ok(IdentifiedSection {
        index: span.index,
        start_m: span.start_m,
        end_m: span.end_m,
        speed_mps: avg.speed_mps,
        segments_used: avg.segments_used,
        segments_excluded: avg.excluded,
        fit: result,
        aba,
    })
}

/// All identified sections of a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Identified {
    /// The section and segment settings used.
    pub settings: DeriveSettings,
    /// The identified sections, in order along the track.
    pub sections: Vec<IdentifiedSection>,
    /// Stretches not identified, with the reason (the remainder at the end included).
    pub skipped: Vec<SkippedSection>,
}

/// Identifies the track of consecutive sections of a recording, in parallel (paper
/// Section 4; use [`DeriveSettings::identification`] for the paper's 30 x 8 m).
///
/// `bad` lists sample runs to leave out; `start_m` is the first section's start (default:
/// the first position); `progress(done, total)` is called after each section. `Err` when
/// the settings are invalid, the recording is too short for one section, or no section
/// could be identified.
pub fn identify_recording(
    samples: &Samples<'_>,
    bad: &[BadRange],
    model: &Model,
    settings: &DeriveSettings,
    fit: &IdentifySettings,
    start_m: Option<f64>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Identified, DeriveError> {
    check_recording(samples)?;
    let plan = plan_sections(
        samples.position_m[0],
        samples.covered_end_m(),
        start_m,
        settings,
    )?;
    let (sections, skipped) =
        run_sections(samples, bad, plan, 0.0, progress, |d, span, data, bad| {
            identify_section(d, span, data, bad, model, settings, fit)
        })?;
    Ok(Identified {
        settings: *settings,
        sections,
        skipped,
    })
}

/// A streaming identification (the same result as [`identify_recording`]): feed chunks with
/// [`crate::stream::SectionStream::push`], then `finish`.
pub fn identify_stream(
    model: Model,
    settings: DeriveSettings,
    fit: IdentifySettings,
    start_m: Option<f64>,
    sample_rate_hz: f64,
) -> Result<crate::stream::SectionStream<'static, IdentifiedSection>, DeriveError> {
    settings.validate()?;
    Ok(crate::stream::SectionStream::new(
        settings.section_length_m(),
        0.0,
        start_m,
        1e-6 * settings.segment_length_m,
        sample_rate_hz,
        Box::new(move |d, span, data, bad| {
            identify_section(d, span, data, bad, &model, &settings, &fit)
        }),
        Box::new(move |first, covered| plan_sections(first, covered, start_m, &settings)),
    ))
}
