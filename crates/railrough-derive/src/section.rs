//! Per-section derivation: distance-aligned segments, Eq. (1) per periodogram, averaging,
//! one-third-octave bands and the ISO 3095 limit.

use crate::error::DeriveError;
use crate::plan::{plan_sections, DeriveSettings, SectionPlan, SectionSpan, SkippedSection};
use crate::reason::{ExclusionReason, SkipReason};
use crate::sleeper::{
    band_changes, fit_sleeper_lines, subtract_sleeper_lines, SleeperLine, SleeperPassing,
};
use crate::window_h2::{direct_line, kernel_grid, shared_moments, KernelMoments, MomentKey};
use railrough_dynamics::{Model, RailModel, TransferPowerTable};
use railrough_signal::{distance_segments, Detrend, Periodogram, Segment};
use railrough_spectra::{band_levels, iso3095_2013_limit, resolved_bands, Band, BandSpectrum};
use serde::Serialize;
use std::collections::HashMap;
use std::ops::Range;

/// A recording, or a slice of one: uniformly sampled in time, with the position of every
/// sample.
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// Sample times, s, strictly increasing.
    pub time_s: &'a [f64],
    /// Vertical axle-box acceleration, m/s^2 (either sign).
    pub accel_mps2: &'a [f64],
    /// Distance travelled, m, non-decreasing.
    pub position_m: &'a [f64],
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl<'a> Samples<'a> {
    /// Checks that the arrays agree in length and the rate is usable.
    pub fn check(&self) -> Result<(), DeriveError> {
        let n = self.time_s.len();
        if self.accel_mps2.len() != n || self.position_m.len() != n {
            return Err(DeriveError::LengthMismatch {
                what: format!(
                    "{} times, {} accelerations, {} positions",
                    n,
                    self.accel_mps2.len(),
                    self.position_m.len()
                ),
            });
        }
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(DeriveError::InvalidSetting {
                name: "sample_rate_hz",
                value: self.sample_rate_hz,
                allowed: "must be finite and > 0",
            });
        }
        Ok(())
    }

    /// The samples whose positions lie in [start_m, end_m), widened by one sample on each
    /// side (so that rounding of accumulated positions cannot drop a boundary sample; the
    /// segmentation decides membership), and the index of the first one.
    pub fn between(&self, start_m: f64, end_m: f64) -> (usize, Samples<'a>) {
        let n = self.position_m.len();
        let a = self
            .position_m
            .partition_point(|&x| x < start_m)
            .saturating_sub(1);
        let b = (self.position_m.partition_point(|&x| x < end_m) + 1).min(n);
        (a, self.slice(a..b))
    }

    /// A sub-range of the samples.
    pub fn slice(&self, r: Range<usize>) -> Samples<'a> {
        Samples {
            time_s: &self.time_s[r.clone()],
            accel_mps2: &self.accel_mps2[r.clone()],
            position_m: &self.position_m[r],
            sample_rate_hz: self.sample_rate_hz,
        }
    }

    /// The same samples with another acceleration signal (a separated component).
    pub fn with_accel<'b>(&self, accel_mps2: &'b [f64]) -> Samples<'b>
    where
        'a: 'b,
    {
        Samples {
            accel_mps2,
            ..*self
        }
    }

    /// End of the covered track: the last position plus one sample interval of travel.
    pub fn covered_end_m(&self) -> f64 {
        let n = self.position_m.len();
        match n {
            0 => f64::NAN,
            1 => self.position_m[0],
            _ => self.position_m[n - 1] + (self.position_m[n - 1] - self.position_m[n - 2]),
        }
    }
}

/// A run of samples that must not be used, with the reason (a dropout, NaNs, clipping, a
/// stop). Indices refer to the [`Samples`] the range is given with.
#[derive(Debug, Clone, PartialEq)]
pub struct BadRange {
    pub range: Range<usize>,
    pub reason: String,
}

/// Foundation parameters identified for a stretch of track (from `railrough identify`).
///
/// Deserialises from one section of `railrough identify --json` (other fields are ignored);
/// a missing `trustworthy` reads as true, so a hand-written stretch needs only the four
/// numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct TrackParams {
    /// Start of the stretch, m.
    pub start_m: f64,
    /// End of the stretch, m.
    pub end_m: f64,
    /// Foundation stiffness per length k'_f, N/m^2; for a layered track (`two-layer`,
    /// `discrete`) the ballast stiffness per rail seat, N/m, read from `ballast_stiffness`
    /// (the pair of `Track::foundation`).
    #[serde(alias = "ballast_stiffness")]
    pub foundation_stiffness: f64,
    /// Foundation damping per length c'_f, N s/m^2; for a layered track the ballast damping
    /// per rail seat, N s/m, read from `ballast_damping`.
    #[serde(alias = "ballast_damping")]
    pub foundation_damping: f64,
    /// Whether the identification raised no flag; untrustworthy stretches are never used.
    #[serde(default = "yes")]
    pub trustworthy: bool,
}

fn yes() -> bool {
    true
}

/// Where each section's track parameters come from.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackSource {
    /// The same model everywhere.
    Fixed(Model),
    /// A base model whose foundation is replaced per section by the trustworthy identified
    /// stretch that overlaps the section most; sections that no trustworthy stretch overlaps
    /// keep the base model's foundation (the model file's).
    Identified {
        base: Model,
        stretches: Vec<TrackParams>,
    },
}

/// Overlap of [a0, a1) and [b0, b1), m (negative when they are apart).
fn overlap_m(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    a1.min(b1) - a0.max(b0)
}

impl TrackSource {
    /// The model for a section from `start_m` to `end_m` (m) and a description of where its
    /// foundation came from ("model file", "identified 0.0-124.0 m", or "model file (...)"
    /// saying why no identified stretch was used).
    pub fn model_for(&self, start_m: f64, end_m: f64) -> (Model, String) {
        match self {
            TrackSource::Fixed(m) => (*m, "model file".to_string()),
            TrackSource::Identified { base, stretches } => {
                let ov = |p: &TrackParams| overlap_m(p.start_m, p.end_m, start_m, end_m);
                let best = stretches
                    .iter()
                    .filter(|p| p.trustworthy && ov(p) > 0.0)
                    .max_by(|a, b| ov(a).total_cmp(&ov(b)));
                if let Some(p) = best {
                    return (
                        base.with_foundation(p.foundation_stiffness, p.foundation_damping),
                        format!("identified {:.1}-{:.1} m", p.start_m, p.end_m),
                    );
                }
                let untrusted: Vec<String> = stretches
                    .iter()
                    .filter(|p| !p.trustworthy && ov(p) > 0.0)
                    .map(|p| format!("{:.1}-{:.1} m", p.start_m, p.end_m))
                    .collect();
                let why = if untrusted.is_empty() {
                    "model file (no identified stretch covers the section)".to_string()
                } else {
                    format!(
                        "model file (identified {} not trustworthy)",
                        untrusted.join(", ")
                    )
                };
                (*base, why)
            }
        }
    }
}

/// A segment left out of a section's average.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ExcludedSegment {
    /// Segment number within the section.
    pub index: usize,
    pub start_m: f64,
    pub end_m: f64,
    pub reason: ExclusionReason,
}

/// One one-third-octave band of a derived spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct BandLevel {
    /// Nominal centre wavelength, m.
    pub wavelength_m: f64,
    /// Roughness level, dB re 1 um.
    pub level_db: f64,
    /// ISO 3095:2013 limit, dB re 1 um, where the standard defines one (0.4 m to 3.15 mm).
    pub limit_db: Option<f64>,
    /// Level minus limit, dB (positive: the band exceeds the limit).
    pub exceedance_db: Option<f64>,
}

/// Narrowband one-sided PSD on the wavenumber grid j * dk, j = 1..
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Narrowband {
    /// Grid spacing, cycles/m (1 / segment length).
    pub dk_cpm: f64,
    /// Wavelength of each line, m (1 / (j dk)).
    pub wavelength_m: Vec<f64>,
    /// Density, m^2 per (cycle/m) for roughness, (m/s^2)^2 per (cycle/m) for acceleration.
    pub psd: Vec<f64>,
}

/// The derived roughness spectrum of one section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionResult {
    pub index: usize,
    pub start_m: f64,
    pub end_m: f64,
    /// Mean speed over the section (length / duration of the used segments), m/s.
    pub speed_mps: f64,
    /// Lowest segment-mean speed, m/s.
    pub speed_min_mps: f64,
    /// Highest segment-mean speed, m/s.
    pub speed_max_mps: f64,
    pub segments_used: usize,
    pub segments_excluded: Vec<ExcludedSegment>,
    /// Track (in metres of segment length, overlaps counted once) left out.
    pub excluded_length_m: f64,
    /// Foundation stiffness used in H, N/m^2.
    pub foundation_stiffness: f64,
    /// Foundation damping used in H, N s/m^2.
    pub foundation_damping: f64,
    /// Where the foundation values came from.
    pub track_source: String,
    pub bands: Vec<BandLevel>,
    pub narrowband: Narrowband,
    /// Discrete-track models: the sleeper-passing lines found and subtracted, and which
    /// bands they affected (`None` for continuous models).
    pub sleeper_passing: Option<SleeperPassing>,
}

impl SectionResult {
    /// Band levels as a [`BandSpectrum`].
    pub fn band_spectrum(&self) -> BandSpectrum {
        let bands: Vec<Band> = self
            .bands
            .iter()
            .filter_map(|b| Band::from_nominal_wavelength(b.wavelength_m))
            .collect();
        BandSpectrum {
            bands,
            levels_db: self.bands.iter().map(|b| b.level_db).collect(),
        }
    }
}

/// The outcome for one section.
#[derive(Debug, Clone, PartialEq)]
pub enum SectionOutcome {
    Derived(Box<SectionResult>),
    Skipped(SkippedSection),
}

/// Segments below this mean speed are treated as standing, m/s.
pub const MIN_SEGMENT_SPEED_MPS: f64 = 0.5;

/// Fewest samples a segment may have.
pub(crate) const MIN_SEGMENT_SAMPLES: usize = 16;

/// What a segment periodogram is turned into before averaging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Conversion<'m> {
    /// Roughness by Eq. (1): S_delta(k) = v S_a(f) / |H(2 pi f)|^2, on a wavenumber grid.
    Roughness(&'m Model),
    /// The acceleration PSD itself, per cycle/m: S_a(k) = v S_a(f), on a wavenumber grid.
    /// Used for the wheel/rail components' ABA and diagnostics.
    AccelerationPerWavenumber,
    /// The acceleration PSD per Hz, (m/s^2)^2/Hz, on a frequency grid of spacing
    /// v_mean / L (track identification: P2 is a fixed frequency, not a wavenumber).
    AccelerationPerFrequency,
}

/// Reusable state: the FFT plans and caches of 1/|H|^2.
///
/// A `Deriver` may be reused with any model and sample rate: the 1/|H|^2 cache is keyed
/// by the segment length and line spacing and belongs to one model; a call with another
/// model empties it first.
#[derive(Default)]
pub struct Deriver {
    periodogram: Periodogram,
    seg_psd: Vec<f64>,
    /// Point 1/|H|^2 per (segment samples, line spacing bits) for `inv_h2_model`.
    inv_h2: HashMap<(usize, u64), Vec<f64>>,
    inv_h2_model: Option<Model>,
    /// Layered track models: their |H|^2 tabulated (a direct evaluation of the discrete
    /// track costs some 13 us, a look-up 0.15 us), for this model up to this frequency (Hz).
    power_table: Option<(Model, TransferPowerTable, f64)>,
    /// Hann power kernels per segment length (independent of the model, kept across
    /// sections).
    kernels: HashMap<usize, Vec<(f64, f64)>>,
}

/// A class of segments that share one shape-corrected 1/|H|^2: the segment's samples and
/// the slope line of each of its periodogram lines.
type ShapeClass = (usize, Vec<usize>);

/// Segment classes whose point 1/|H|^2 a [`Deriver`] keeps across sections.
const MAX_POINT_CLASSES: usize = 16;

/// Averaged narrowband spectrum of a section before band integration.
#[derive(Debug, Clone)]
pub struct SectionAverage {
    /// Density on j * dk for j = 0..psd.len().
    pub psd: Vec<f64>,
    /// Grid spacing: cycles/m, or Hz for [`Conversion::AccelerationPerFrequency`].
    pub dk_cpm: f64,
    pub speed_mps: f64,
    pub speed_min_mps: f64,
    pub speed_max_mps: f64,
    pub segments_used: usize,
    pub excluded: Vec<ExcludedSegment>,
    pub excluded_length_m: f64,
}

impl Deriver {
    pub fn new() -> Self {
        Self::default()
    }

    /// Makes `power_table` hold |H|^2 of a layered `model` up to at least `f_top_hz`, or
    /// nothing for Euler-Winkler (whose closed form is as fast as a look-up).
    fn ensure_power_table(&mut self, model: &Model, f_top_hz: f64) {
        if !model.track.model.is_layered() {
            self.power_table = None;
            return;
        }
        if let Some((m, _, top)) = &self.power_table {
            if m == model && *top >= f_top_hz {
                return;
            }
        }
        // Below 1 Hz and above the top the table evaluates directly; an unusable range
        // (never for a finite sample rate) leaves every evaluation direct.
        // A quarter more than asked, so that a later section a little faster does not
        // rebuild it.
        let top = 1.25 * f_top_hz;
        // The cached conversions were computed from the old table.
        self.inv_h2.clear();
        self.power_table = TransferPowerTable::new(model, 1.0, top)
            .ok()
            .map(|t| (*model, t, top));
    }

    /// Averages the converted periodograms of a section's distance-aligned segments.
    ///
    /// `data` must hold the samples of the section (more is fine); `bad` lists unusable
    /// sample runs with indices relative to `data`. Returns `Err(reason)` when the section
    /// cannot be processed.
    pub fn average(
        &mut self,
        span: &SectionSpan,
        data: &Samples<'_>,
        bad: &[BadRange],
        conversion: Conversion<'_>,
        settings: &DeriveSettings,
    ) -> Result<SectionAverage, SkipReason> {
        let fs = data.sample_rate_hz;
        let segs: Vec<Segment> = distance_segments(
            data.position_m,
            span.start_m,
            settings.segment_length_m,
            settings.segments,
            settings.overlap,
        )
        .map_err(|e| SkipReason::StepFailed(format!("cannot cut segments: {e}")))?;

        let mut excluded = Vec::new();
        let mut usable: Vec<(usize, &Segment, f64)> = Vec::new();
        for (i, seg) in segs.iter().enumerate() {
            let r = seg.range.clone();
            let exclude = |reason: ExclusionReason| ExcludedSegment {
                index: i,
                start_m: seg.start_m,
                end_m: seg.end_m,
                reason,
            };
            if let Some(b) = bad
                .iter()
                .find(|b| b.range.start < r.end && r.start < b.range.end)
            {
                excluded.push(exclude(ExclusionReason::Fault(b.reason.clone())));
                continue;
            }
            if r.len() < MIN_SEGMENT_SAMPLES {
                excluded.push(exclude(ExclusionReason::TooFewSamples { samples: r.len() }));
                continue;
            }
            let x = &data.position_m[r.clone()];
            let t = &data.time_s[r.clone()];
            let v = (x[x.len() - 1] - x[0]) / (t[t.len() - 1] - t[0]);
            if !(v.is_finite() && v >= MIN_SEGMENT_SPEED_MPS) {
                excluded.push(exclude(ExclusionReason::TooSlow { mean_speed_mps: v }));
                continue;
            }
            if let Some(j) = data.accel_mps2[r.clone()]
                .iter()
                .position(|a| !a.is_finite())
            {
                excluded.push(exclude(ExclusionReason::NonFiniteAcceleration {
                    sample: r.start + j,
                }));
                continue;
            }
            usable.push((i, seg, v));
        }
        let needed = (settings.min_segment_fraction * settings.segments as f64).ceil() as usize;
        if usable.len() < needed.max(1) {
            let mut reasons: Vec<String> = excluded.iter().map(|e| e.reason.to_string()).collect();
            reasons.dedup();
            return Err(SkipReason::TooFewSegments(format!(
                "only {} of {} segments usable (at least {} needed): {}",
                usable.len(),
                settings.segments,
                needed.max(1),
                reasons.join("; ")
            )));
        }

        let v_max = usable.iter().map(|u| u.2).fold(0.0, f64::max);
        let v_min = usable.iter().map(|u| u.2).fold(f64::INFINITY, f64::min);
        let time_used: f64 = usable.iter().map(|u| u.1.range.len() as f64 / fs).sum();
        let used_len = usable.len() as f64 * settings.segment_length_m;
        let v_mean = used_len / time_used;
        let (dk, n_grid) = match conversion {
            Conversion::AccelerationPerFrequency => {
                // Frequency grid with the line spacing of a segment at the mean speed.
                let df = v_mean / settings.segment_length_m;
                (df, (0.5 * fs / df).floor() as usize + 1)
            }
            _ => {
                // The common wavenumber grid stops at the lowest per-segment Nyquist
                // wavenumber, fs / (2 v_max).
                let dk = 1.0 / settings.segment_length_m;
                (dk, (fs / (2.0 * v_max) / dk).floor() as usize + 1)
            }
        };
        let mut acc = vec![0.0; n_grid];
        let detrend = if settings.remove_mean {
            Detrend::Constant
        } else {
            Detrend::None
        };
        // Raw periodograms first: the shape-corrected conversion needs a first estimate of
        // the whole section before it converts any segment.
        let mut raw: Vec<(f64, usize, Vec<f64>)> = Vec::with_capacity(usable.len());
        for &(_, seg, v) in &usable {
            let x = &data.accel_mps2[seg.range.clone()];
            self.periodogram
                .psd_into(x, fs, detrend, &mut self.seg_psd)
                .map_err(|e| SkipReason::StepFailed(format!("periodogram failed: {e}")))?;
            raw.push((v, x.len(), self.seg_psd.clone()));
        }
        let m_inv = 1.0 / usable.len() as f64;
        // Density per Hz -> per cycle/m: S(k) = v S(f), since f = v k.
        match conversion {
            Conversion::Roughness(model) => {
                if self.inv_h2_model.as_ref() != Some(model) {
                    self.inv_h2.clear();
                    self.inv_h2_model = Some(*model);
                }
                // The highest frequency a conversion asks for: Nyquist plus the kernel's
                // half-width at the coarsest line spacing (the shortest segment).
                let n_min = raw.iter().map(|r| r.1).min().unwrap_or(1).max(1);
                let f_top = 0.5 * fs + (KERNEL_HALF_BINS + 1) as f64 * fs / n_min as f64;
                self.ensure_power_table(model, f_top);
                let table = self.power_table.as_ref().map(|t| &t.1);
                let table_top = self.power_table.as_ref().map(|t| t.2);
                let direct = direct_power(model);
                let tabulated = |f: f64| table.map_or_else(|| direct(f), |t| t.power_hz(f));
                let h2: &dyn Fn(f64) -> f64 = &tabulated;
                for (v, n, p) in &raw {
                    let df = fs / *n as f64;
                    let inv = self
                        .inv_h2
                        .entry((*n, df.to_bits()))
                        .or_insert_with(|| inverse_h2_of(h2, *n, df, None));
                    self.seg_psd.clear();
                    self.seg_psd
                        .extend(p.iter().zip(inv.iter()).map(|(s, g)| s * v * g));
                    accumulate_interpolated(&self.seg_psd, df / v, &mut acc, dk);
                }
                if settings.window_averaged_h {
                    // Second pass: the local log-slope of the first estimate sets the
                    // roughness shape under the window (see `shape_corrected_inverse_h2`).
                    let first: Vec<f64> = acc.iter().map(|a| a * m_inv).collect();
                    let alpha = local_log_slope(&first);
                    acc.iter_mut().for_each(|a| *a = 0.0);
                    // The conversion depends on a segment's speed only through the grid line
                    // each periodogram line takes its slope from, so segments whose lines
                    // map alike (all of them at constant speed) share one evaluation.
                    let last = alpha.len().saturating_sub(1).max(1);
                    // A section has one or a few such classes: a linear search comparing
                    // the line lists costs less than hashing them.
                    let mut cache: Vec<(ShapeClass, Vec<f64>)> = Vec::new();
                    for (v, n, p) in &raw {
                        let df = fs / *n as f64;
                        let kernel = self
                            .kernels
                            .entry(*n)
                            .or_insert_with(|| hann_power_kernel(*n));
                        let lines = slope_lines(*n, df, *v, dk, last);
                        let found = cache
                            .iter()
                            .position(|(key, _)| key.0 == *n && key.1 == lines);
                        let at = found.unwrap_or(cache.len());
                        if found.is_none() {
                            let inv = {
                                let moments = shared_moments(
                                    MomentKey {
                                        model: *model,
                                        table_top_bits: table_top.map(f64::to_bits),
                                        n: *n,
                                        df_bits: df.to_bits(),
                                    },
                                    || KernelMoments::new(*n, kernel, kernel_grid(h2, *n, df)),
                                );
                                shape_corrected_inverse_h2_tabulated(
                                    &moments, *n, df, *v, kernel, &alpha, dk,
                                )
                            };
                            cache.push(((*n, lines), inv));
                        }
                        let inv = &cache[at].1;
                        self.seg_psd.clear();
                        self.seg_psd
                            .extend(p.iter().zip(inv.iter()).map(|(s, g)| s * v * g));
                        accumulate_interpolated(&self.seg_psd, df / v, &mut acc, dk);
                    }
                }
            }
            Conversion::AccelerationPerWavenumber => {
                for (v, n, p) in &raw {
                    let df = fs / *n as f64;
                    self.seg_psd.clear();
                    self.seg_psd.extend(p.iter().map(|s| s * v));
                    accumulate_interpolated(&self.seg_psd, df / v, &mut acc, dk);
                }
            }
            Conversion::AccelerationPerFrequency => {
                for (_, n, p) in &raw {
                    accumulate_interpolated(p, fs / *n as f64, &mut acc, dk);
                }
            }
        }
        let m = usable.len() as f64;
        for a in acc.iter_mut() {
            *a /= m;
        }
        let excluded_length_m = excluded_length(&segs, &excluded);
        Ok(SectionAverage {
            psd: acc,
            dk_cpm: dk,
            speed_mps: v_mean,
            speed_min_mps: v_min,
            speed_max_mps: v_max,
            segments_used: usable.len(),
            excluded,
            excluded_length_m,
        })
    }

    /// Derives one section's roughness spectrum (paper Section 2.1).
    ///
    /// With a discrete-track model the sleeper-passing lines are looked for, subtracted
    /// when found, and the bands they affected flagged ([`crate::sleeper`]).
    pub fn derive_section(
        &mut self,
        span: &SectionSpan,
        data: &Samples<'_>,
        bad: &[BadRange],
        model: &Model,
        track_source: String,
        settings: &DeriveSettings,
    ) -> SectionOutcome {
        // Bounds the cache (kept across sections: at constant speed every section has the
        // same segment classes).
        if self.inv_h2.len() > MAX_POINT_CLASSES {
            self.inv_h2.clear();
        }
        let avg = match self.average(span, data, bad, Conversion::Roughness(model), settings) {
            Ok(avg) => avg,
            Err(reason) => return SectionOutcome::Skipped(span.skipped(reason)),
        };
        let fs = data.sample_rate_hz;
        let mut result = section_result(span, avg, model, track_source, fs, settings);
        if let Some(spacing_m) = sleeper_spacing(model) {
            match self.remove_sleeper_passing(span, data, bad, model, settings, spacing_m, &result)
            {
                Ok(Some((clean, sp))) => {
                    let source = std::mem::take(&mut result.track_source);
                    result = section_result(span, clean, model, source, fs, settings);
                    result.sleeper_passing = Some(sp);
                }
                Ok(None) => {
                    result.sleeper_passing = Some(SleeperPassing {
                        spacing_m,
                        harmonics_examined: sleeper_harmonics(&result, spacing_m),
                        lines: Vec::new(),
                        band_removed_db: vec![0.0; result.bands.len()],
                        band_flagged: vec![false; result.bands.len()],
                    });
                }
                Err(reason) => return SectionOutcome::Skipped(span.skipped(reason)),
            }
        }
        SectionOutcome::Derived(Box::new(result))
    }

    /// Finds the sleeper-passing lines of a section, subtracts them and derives the section
    /// again; `None` when no line stands above its background.
    #[allow(clippy::too_many_arguments)]
    fn remove_sleeper_passing(
        &mut self,
        span: &SectionSpan,
        data: &Samples<'_>,
        bad: &[BadRange],
        model: &Model,
        settings: &DeriveSettings,
        spacing_m: f64,
        before: &SectionResult,
    ) -> Result<Option<(SectionAverage, SleeperPassing)>, SkipReason> {
        let harmonics = sleeper_harmonics(before, spacing_m);
        let all = fit_sleeper_lines(data, bad, span.start_m, span.end_m, spacing_m, harmonics);
        let detected: Vec<_> = all.into_iter().filter(|f| f.detected()).collect();
        if detected.is_empty() {
            return Ok(None);
        }
        let clean = subtract_sleeper_lines(data, span.start_m, span.end_m, spacing_m, &detected);
        let avg = self.average(
            span,
            &data.with_accel(&clean),
            bad,
            Conversion::Roughness(model),
            settings,
        )?;
        let bands = section_bands(
            avg.psd.len(),
            avg.dk_cpm,
            avg.speed_mps,
            data.sample_rate_hz,
            settings,
        );
        let after = band_levels_with_limit(&avg.psd, avg.dk_cpm, &bands);
        let before_db: Vec<f64> = before.bands.iter().map(|b| b.level_db).collect();
        let after_db: Vec<f64> = after.iter().map(|b| b.level_db).collect();
        let (band_removed_db, band_flagged) = band_changes(&before_db, &after_db);
        let lines = detected
            .iter()
            .map(|f| SleeperLine {
                harmonic: f.harmonic,
                wavelength_m: spacing_m / f.harmonic as f64,
                frequency_hz: f.harmonic as f64 * avg.speed_mps / spacing_m,
                rms_mps2: f.rms_mps2(),
                above_background_db: 10.0 * f.background_ratio.log10(),
            })
            .collect();
        let sp = SleeperPassing {
            spacing_m,
            harmonics_examined: harmonics,
            lines,
            band_removed_db,
            band_flagged,
        };
        Ok(Some((avg, sp)))
    }
}

/// The sleeper spacing of a discrete-track model, m (`None` for continuous models).
pub fn sleeper_spacing(model: &Model) -> Option<f64> {
    match (model.track.model, model.track.supports) {
        (RailModel::Discrete, Some(s)) if s.spacing > 0.0 && s.spacing.is_finite() => {
            Some(s.spacing)
        }
        _ => None,
    }
}

/// Harmonics of the sleeper spacing that can reach a reported band of `result`: up to the
/// short-wavelength edge of its shortest band plus the Hann line's +-2 bins.
fn sleeper_harmonics(result: &SectionResult, spacing_m: f64) -> usize {
    let k_top = result
        .band_spectrum()
        .bands
        .iter()
        .map(|b| b.upper_wavenumber())
        .fold(0.0, f64::max)
        + 2.0 * result.narrowband.dk_cpm;
    (k_top * spacing_m).floor() as usize
}

/// Quadrature of the Hann window's spectral power kernel, in bins: `(offset, weight)` over
/// +-[`KERNEL_HALF_BINS`] bins at [`KERNEL_STEPS`] points per bin, weights summing to 1.
///
/// For a stationary input with density S(f), the expected Hann periodogram at bin j is
/// sum_i weight_i S(f_j + u_i df): the window smears every line over its neighbours.
pub fn hann_power_kernel(n: usize) -> Vec<(f64, f64)> {
    let w = railrough_signal::hann(n);
    let half = (KERNEL_HALF_BINS * KERNEL_STEPS) as i64;
    let mut k: Vec<(f64, f64)> = (-half..=half)
        .map(|i| {
            let u = i as f64 / KERNEL_STEPS as f64;
            // |W(u)|^2 with W(u) = sum_m w_m exp(-2 pi i u m / n), by a rotating phasor.
            let step =
                num_complex::Complex64::from_polar(1.0, -2.0 * std::f64::consts::PI * u / n as f64);
            let mut ph = num_complex::Complex64::new(1.0, 0.0);
            let mut acc = num_complex::Complex64::new(0.0, 0.0);
            for &wm in &w {
                acc += ph * wm;
                ph *= step;
            }
            (u, acc.norm_sqr())
        })
        .collect();
    // Trapezoid ends, then normalise: the truncated tails (beyond 8 bins the Hann kernel
    // holds about 1e-5 of its energy) are spread over the rest.
    if let Some(first) = k.first_mut() {
        first.1 *= 0.5;
    }
    if let Some(last) = k.last_mut() {
        last.1 *= 0.5;
    }
    let total: f64 = k.iter().map(|x| x.1).sum();
    for x in k.iter_mut() {
        x.1 /= total;
    }
    k
}

/// Half-width of the kernel quadrature, bins.
pub const KERNEL_HALF_BINS: usize = 8;
/// Quadrature points per bin: the integrand (kernel times |H|^2) is smooth on a quarter bin.
pub const KERNEL_STEPS: usize = 4;

/// 1/|H|^2 at the one-sided bins k df, k = 0..=n/2 (0 at DC, where H = 0).
///
/// With a `kernel` ([`hann_power_kernel`] of length n), |H|^2 is replaced by its average under the Hann power kernel,
/// sum_i weight_i |H(f_k + u_i df)|^2: the periodogram of the ABA at a line carries its
/// neighbours' roughness weighted by *their* |H|^2, so dividing by the kernel-averaged
/// |H|^2 is unbiased for roughness that is smooth over a few lines. Dividing by the point
/// value (the paper's literal Eq. (1) per line) is biased where |H|^2 is curved on the scale
/// of a line: at the P2 peak with few lines per band (long wavelengths), about -1 dB for a
/// soft track whose P2 falls in the 0.8 m band.
pub fn inverse_h2(
    model: &railrough_dynamics::Model,
    n: usize,
    df: f64,
    kernel: Option<&[(f64, f64)]>,
) -> Vec<f64> {
    inverse_h2_of(&direct_power(model), n, df, kernel)
}

/// |H|^2 of `model` at a frequency in Hz (sign ignored), evaluated directly.
fn direct_power(model: &Model) -> impl Fn(f64) -> f64 + '_ {
    move |f: f64| model.transfer_power(2.0 * std::f64::consts::PI * f.abs())
}

/// [`inverse_h2`] with |H|^2 from `h2` (Hz -> ((m/s^2)/m)^2).
fn inverse_h2_of(
    h2: &dyn Fn(f64) -> f64,
    n: usize,
    df: f64,
    kernel: Option<&[(f64, f64)]>,
) -> Vec<f64> {
    let Some(kernel) = kernel else {
        return (0..=n / 2)
            .map(|k| if k == 0 { 0.0 } else { 1.0 / h2(k as f64 * df) })
            .collect();
    };
    let steps = KERNEL_STEPS as i64;
    let half = (KERNEL_HALF_BINS * KERNEL_STEPS) as i64;
    // |H|^2 on the quarter-bin grid from -8 bins to n/2 + 8 bins, evaluated once.
    let lo = -half;
    let hi = (n / 2) as i64 * steps + half;
    let grid: Vec<f64> = (lo..=hi)
        .map(|i| {
            let f = i as f64 / steps as f64 * df;
            if i == 0 {
                0.0
            } else {
                h2(f)
            }
        })
        .collect();
    (0..=n / 2)
        .map(|k| {
            if k == 0 {
                return 0.0;
            }
            let centre = k as i64 * steps - lo;
            let avg: f64 = kernel
                .iter()
                .enumerate()
                .map(|(i, (_, wt))| wt * grid[(centre - half + i as i64) as usize])
                .sum();
            1.0 / avg
        })
        .collect()
}

/// Local log-log slope of a PSD on the line grid j = 1.., by least squares over the lines
/// from j/2 to 2j (an octave each side); -2 where fewer than three positive lines are in
/// reach, and clamped to [-5, 1] (roughness spectra fall with wavenumber; the clamp keeps a
/// corrugation peak from giving an absurd shape).
pub fn local_log_slope(psd: &[f64]) -> Vec<f64> {
    let n = psd.len();
    // Prefix sums over positive lines of 1, x = ln j, y = ln S, x^2, x y.
    let mut pre = vec![[0.0f64; 5]; n + 1];
    for j in 0..n {
        let mut row = pre[j];
        if j >= 1 && psd[j] > 0.0 && psd[j].is_finite() {
            let x = (j as f64).ln();
            let y = psd[j].ln();
            row[0] += 1.0;
            row[1] += x;
            row[2] += y;
            row[3] += x * x;
            row[4] += x * y;
        }
        pre[j + 1] = row;
    }
    (0..n)
        .map(|j| {
            let lo = j.div_ceil(2).max(1);
            let hi = (2 * j).min(n - 1);
            if j == 0 || hi < lo {
                return -2.0;
            }
            let s: Vec<f64> = (0..5).map(|c| pre[hi + 1][c] - pre[lo][c]).collect();
            let den = s[0] * s[3] - s[1] * s[1];
            if s[0] < 3.0 || den <= 1e-12 {
                return -2.0;
            }
            ((s[0] * s[4] - s[1] * s[2]) / den).clamp(-5.0, 1.0)
        })
        .collect()
}

/// 1/|H|^2 corrected for the Hann window's leakage under a local power-law roughness shape:
///
/// C_k = sum_i K_i s_i / sum_i K_i |H(f_k + u_i df)|^2 s_i,  s_i = (max(|k + u_i|, k/2) / k)^a_k,
///
/// where (u_i, K_i) is [`hann_power_kernel`] and a_k the local log-slope of the roughness PSD
/// at the line's wavenumber (`alpha` on the common grid j * dk). The expected periodogram
/// of the ABA at line k is sum_i K_i |H|^2 S(f_k + u_i df) while that of the roughness
/// itself (what a direct measurement over the same segment gives) is sum_i K_i S: for a
/// roughness that is a power law across the window, C_k times the first is exactly the
/// second, so the derived line is unbiased. Dividing by the point |H(f_k)|^2 (the paper's Eq. (1)
/// literally) is biased by up to about 1 dB where |H|^2 is steep or curved on the scale of
/// a line: the longest bands (few lines, |H|^2 ~ f^4) and the P2 peak. The power law is
/// flattened below half the line's frequency, since no roughness spectrum keeps rising to
/// zero wavenumber.
pub fn shape_corrected_inverse_h2(
    model: &railrough_dynamics::Model,
    n: usize,
    df: f64,
    v: f64,
    kernel: &[(f64, f64)],
    alpha: &[f64],
    dk: f64,
) -> Vec<f64> {
    shape_corrected_inverse_h2_of(&direct_power(model), n, df, v, kernel, alpha, dk)
}

/// [`shape_corrected_inverse_h2`] with |H|^2 from `h2` (Hz -> ((m/s^2)/m)^2).
fn shape_corrected_inverse_h2_of(
    h2: &dyn Fn(f64) -> f64,
    n: usize,
    df: f64,
    v: f64,
    kernel: &[(f64, f64)],
    alpha: &[f64],
    dk: f64,
) -> Vec<f64> {
    let grid = kernel_grid(h2, n, df);
    per_line(n, df, v, alpha, dk, |k, a| direct_line(k, a, kernel, &grid))
}

/// Lines 0..=n/2 of a shape-corrected 1/|H|^2: line 0 is 0, line k is `line(k, a)` with `a`
/// the local roughness slope at that line's wavenumber (-2 beyond the slope table).
fn per_line(
    n: usize,
    df: f64,
    v: f64,
    alpha: &[f64],
    dk: f64,
    line: impl Fn(usize, f64) -> f64,
) -> Vec<f64> {
    let last = alpha.len().saturating_sub(1).max(1);
    (0..=n / 2)
        .map(|k| {
            if k == 0 {
                return 0.0;
            }
            let a = alpha
                .get(slope_line(k, df, v, dk, last))
                .copied()
                .unwrap_or(-2.0);
            line(k, a)
        })
        .collect()
}

/// [`shape_corrected_inverse_h2_of`] from the tabulated moments of the segment class:
/// equal to it within 1e-13 relative (see [`crate::window_h2`]), with no transcendental
/// function per line.
fn shape_corrected_inverse_h2_tabulated(
    moments: &KernelMoments,
    n: usize,
    df: f64,
    v: f64,
    kernel: &[(f64, f64)],
    alpha: &[f64],
    dk: f64,
) -> Vec<f64> {
    per_line(n, df, v, alpha, dk, |k, a| moments.line(k, a, kernel))
}

/// The line of the common grid (spacing `dk`, lines 1..=`last`) whose log-slope shapes
/// periodogram line `k` of a segment with line spacing `df` Hz at speed `v` m/s.
fn slope_line(k: usize, df: f64, v: f64, dk: f64, last: usize) -> usize {
    let pos = k as f64 * df / v / dk;
    // `pos.round()` for 0 <= pos < 2^52 (k, df, v and dk are positive) without the library
    // call `round` compiles to on the baseline x86-64 target, which cost more than the rest
    // of this per-line function: truncation through an integer and the fraction are exact.
    if pos.is_nan() || pos >= 4.5e15 {
        return pos.round().clamp(1.0, last as f64) as usize;
    }
    let whole = pos as u64;
    let rounded = whole + u64::from(pos - whole as f64 >= 0.5);
    (rounded as usize).clamp(1, last)
}

/// [`slope_line`] for the lines k = 1..=n/2 of a segment, the same values: each from one
/// multiplication by `df / v / dk`, with [`slope_line`]'s chain of divisions only where
/// the product lies within 1e-9 of a rounding boundary (k + 1/2). The product and the chain
/// differ by at most six roundings, under 7e-16 relative, so below 1e6 the two round alike
/// everywhere else.
fn slope_lines(n: usize, df: f64, v: f64, dk: f64, last: usize) -> Vec<usize> {
    let scale = df / v / dk;
    (1..=n / 2)
        .map(|k| {
            let approx = k as f64 * scale;
            if (0.0..1e6).contains(&approx) {
                let whole = approx as u64;
                let fraction = approx - whole as f64;
                if (fraction - 0.5).abs() > 1e-9 {
                    let rounded = whole + u64::from(fraction > 0.5);
                    return (rounded as usize).clamp(1, last);
                }
            }
            slope_line(k, df, v, dk, last)
        })
        .collect()
}

/// Track length covered by the excluded segments, counting overlaps once.
fn excluded_length(segs: &[Segment], excluded: &[ExcludedSegment]) -> f64 {
    let mut spans: Vec<(f64, f64)> = excluded
        .iter()
        .map(|e| (segs[e.index].start_m, segs[e.index].end_m))
        .collect();
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut total = 0.0;
    let mut cur: Option<(f64, f64)> = None;
    for (a, b) in spans {
        cur = match cur {
            Some((s, e)) if a <= e => Some((s, e.max(b))),
            Some((s, e)) => {
                total += e - s;
                Some((a, b))
            }
            None => Some((a, b)),
        };
    }
    if let Some((s, e)) = cur {
        total += e - s;
    }
    total
}

/// Adds `src` (bins at k * src_dk) to `dst` (bins at j * dst_dk) by linear interpolation in
/// wavenumber. Where the grids coincide (constant speed, whole samples per segment) this is
/// an exact copy.
fn accumulate_interpolated(src: &[f64], src_dk: f64, dst: &mut [f64], dst_dk: f64) {
    let last = src.len() - 1;
    for (j, d) in dst.iter_mut().enumerate() {
        let pos = j as f64 * dst_dk / src_dk;
        // pos >= 0: truncation is the floor, without a call.
        let k = pos as usize;
        let frac = pos - k as f64;
        if k >= last {
            // At most a rounding step beyond the last source bin (the grid stops at the
            // lowest Nyquist wavenumber).
            *d += src[last];
        } else if frac < 1e-9 {
            *d += src[k];
        } else {
            *d += src[k] * (1.0 - frac) + src[k + 1] * frac;
        }
    }
}

/// The bands a section reports: from the band centred at a quarter of the segment length
/// down to the shortest whose short-wavelength edge spans `samples_per_wavelength` samples at
/// the mean speed, and only bands that lie inside the averaged grid.
pub fn section_bands(
    avg_len: usize,
    dk: f64,
    speed_mps: f64,
    fs: f64,
    settings: &DeriveSettings,
) -> Vec<Band> {
    let k_top = (avg_len as f64 - 0.5) * dk;
    resolved_bands(
        settings.segment_length_m,
        settings.samples_per_wavelength * speed_mps / fs,
    )
    .into_iter()
    .filter(|b| b.upper_wavenumber() <= k_top)
    .collect()
}

/// Band levels with the ISO 3095:2013 limit and the exceedance.
pub fn band_levels_with_limit(psd: &[f64], dk: f64, bands: &[Band]) -> Vec<BandLevel> {
    let limit = iso3095_2013_limit();
    // section_bands keeps only bands inside the grid, so this cannot fail there; a band
    // outside reads as -inf rather than a silently low level.
    let levels =
        band_levels(psd, dk, bands).unwrap_or_else(|_| vec![f64::NEG_INFINITY; bands.len()]);
    bands
        .iter()
        .zip(levels)
        .map(|(b, l)| {
            let lim = limit.level_at(*b);
            BandLevel {
                wavelength_m: b.nominal_wavelength_m(),
                level_db: l,
                limit_db: lim,
                exceedance_db: lim.map(|x| l - x),
            }
        })
        .collect()
}

fn narrowband(psd: &[f64], dk: f64) -> Narrowband {
    Narrowband {
        dk_cpm: dk,
        wavelength_m: (1..psd.len()).map(|j| 1.0 / (j as f64 * dk)).collect(),
        psd: psd[1..].to_vec(),
    }
}

fn section_result(
    span: &SectionSpan,
    avg: SectionAverage,
    model: &Model,
    track_source: String,
    fs: f64,
    settings: &DeriveSettings,
) -> SectionResult {
    let bands = section_bands(avg.psd.len(), avg.dk_cpm, avg.speed_mps, fs, settings);
    SectionResult {
        index: span.index,
        start_m: span.start_m,
        end_m: span.end_m,
        speed_mps: avg.speed_mps,
        speed_min_mps: avg.speed_min_mps,
        speed_max_mps: avg.speed_max_mps,
        segments_used: avg.segments_used,
        segments_excluded: avg.excluded,
        excluded_length_m: avg.excluded_length_m,
        foundation_stiffness: model.track.k_f,
        foundation_damping: model.track.c_f,
        track_source,
        bands: band_levels_with_limit(&avg.psd, avg.dk_cpm, &bands),
        narrowband: narrowband(&avg.psd, avg.dk_cpm),
        sleeper_passing: None,
    }
}

/// Everything derived from a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derivation {
    pub settings: DeriveSettings,
    pub sections: Vec<SectionResult>,
    pub skipped: Vec<SkippedSection>,
}

/// Derives roughness spectra for consecutive sections of an in-memory recording.
///
/// Sections are processed in parallel; `progress(done, total)` is called after each.
pub fn derive_recording(
    samples: &Samples<'_>,
    bad: &[BadRange],
    track: &TrackSource,
    settings: &DeriveSettings,
    start_m: Option<f64>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Derivation, DeriveError> {
    check_recording(samples)?;
    let plan = plan_sections(
        samples.position_m[0],
        samples.covered_end_m(),
        start_m,
        settings,
    )?;
    let (sections, skipped) =
        run_sections(samples, bad, plan, 0.0, progress, |d, span, data, bad| {
            let (model, source) = track.model_for(span.start_m, span.end_m);
            d.derive_section(span, data, bad, &model, source, settings)
                .into_result(span, settings)
        })?;
    Ok(Derivation {
        settings: *settings,
        sections,
        skipped,
    })
}

impl SectionOutcome {
    /// The section as every driver (whole recording or streamed) reports it: skipped when
    /// a level is not finite (never reported as a result), and without its narrowband PSD
    /// unless `settings.keep_narrowband`.
    pub fn into_result(
        self,
        span: &SectionSpan,
        settings: &DeriveSettings,
    ) -> Result<SectionResult, SkippedSection> {
        let mut s = match self {
            SectionOutcome::Derived(s) => s,
            SectionOutcome::Skipped(s) => return Err(s),
        };
        if let Some(b) = s.bands.iter().find(|b| !b.level_db.is_finite()) {
            return Err(span.skipped(SkipReason::NonFinite(format!(
                "the spectrum is not finite ({} dB in the {} m band): check the acceleration \
                 values and the model",
                b.level_db, b.wavelength_m
            ))));
        }
        if !settings.keep_narrowband {
            s.narrowband.wavelength_m = Vec::new();
            s.narrowband.psd = Vec::new();
        }
        Ok(*s)
    }
}

/// The checks every recording-level driver makes before planning.
pub(crate) fn check_recording(samples: &Samples<'_>) -> Result<(), DeriveError> {
    samples.check()?;
    if samples.position_m.len() < 2 {
        return Err(DeriveError::NoUsableSection {
            reason: "the recording has fewer than 2 samples".into(),
        });
    }
    Ok(())
}

/// Runs `f` on every planned section in parallel (one [`Deriver`] per worker), each with
/// its samples widened by `margin_m` on both sides and its bad runs made relative;
/// `progress(done, total)` after each. Returns the results and the skipped sections (the
/// plan's remainder last), or [`DeriveError::NoUsableSection`] with every reason when not
/// one section succeeded.
pub(crate) fn run_sections<T: Send>(
    samples: &Samples<'_>,
    bad: &[BadRange],
    plan: SectionPlan,
    margin_m: f64,
    progress: &(dyn Fn(usize, usize) + Sync),
    f: impl Fn(&mut Deriver, &SectionSpan, &Samples<'_>, &[BadRange]) -> Result<T, SkippedSection>
        + Sync,
) -> Result<(Vec<T>, Vec<SkippedSection>), DeriveError> {
    use rayon::prelude::*;
    let total = plan.sections.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let outcomes: Vec<Result<T, SkippedSection>> = plan
        .sections
        .par_iter()
        .map_init(Deriver::new, |d, span| {
            let (offset, data) = samples.between(span.start_m - margin_m, span.end_m + margin_m);
            let local_bad = relative_bad(bad, offset, data.position_m.len());
            let out = f(d, span, &data, &local_bad);
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, total);
            out
        })
        .collect();
    let mut results = Vec::new();
    let mut skipped = Vec::new();
    for o in outcomes {
        match o {
            Ok(s) => results.push(s),
            Err(s) => skipped.push(s),
        }
    }
    skipped.extend(plan.remainder);
    if results.is_empty() {
        let reasons: Vec<String> = skipped.iter().map(|s| s.reason.to_string()).collect();
        return Err(DeriveError::NoUsableSection {
            reason: reasons.join("; "),
        });
    }
    Ok((results, skipped))
}

/// Bad ranges shifted to a slice that starts at `offset` and has `len` samples.
pub fn relative_bad(bad: &[BadRange], offset: usize, len: usize) -> Vec<BadRange> {
    bad.iter()
        .filter(|b| b.range.end > offset && b.range.start < offset + len)
        .map(|b| BadRange {
            range: b.range.start.saturating_sub(offset)..(b.range.end - offset).min(len),
            reason: b.reason.clone(),
        })
        .collect()
}

/// The actual spectrum of a roughness profile sampled every `dx_m` metres from position 0,
/// by the same procedure as a derivation (the same distance-aligned Hann segments from
/// `start_m`, the same averaging and bands): what a derived spectrum is compared with.
///
/// Returns the narrowband average (density per cycle/m on j / L) and the band levels of
/// `bands`.
pub fn profile_spectrum(
    values_m: &[f64],
    dx_m: f64,
    start_m: f64,
    settings: &DeriveSettings,
    bands: &[Band],
) -> Result<(Vec<f64>, Vec<BandLevel>), DeriveError> {
    let position: Vec<f64> = (0..values_m.len()).map(|i| i as f64 * dx_m).collect();
    let segs = distance_segments(
        &position,
        start_m,
        settings.segment_length_m,
        settings.segments,
        settings.overlap,
    )?;
    let mut p = Periodogram::new();
    let mut buf = Vec::new();
    let dk = 1.0 / settings.segment_length_m;
    let n_grid = (0.5 / dx_m / dk).floor() as usize + 1;
    let mut acc = vec![0.0; n_grid];
    let detrend = if settings.remove_mean {
        Detrend::Constant
    } else {
        Detrend::None
    };
    for seg in &segs {
        let x = &values_m[seg.range.clone()];
        // Sampling in distance: "fs" is samples per metre, so the density is per cycle/m.
        p.psd_into(x, 1.0 / dx_m, detrend, &mut buf)?;
        let src_dk = 1.0 / (x.len() as f64 * dx_m);
        accumulate_interpolated(&buf, src_dk, &mut acc, dk);
    }
    for a in acc.iter_mut() {
        *a /= segs.len() as f64;
    }
    let levels = band_levels_with_limit(&acc, dk, bands);
    Ok((acc, levels))
}

/// Largest absolute difference between two band-level lists over the bands they share, dB;
/// `None` when they share no band (there is nothing to compare, which is not agreement).
pub fn max_band_error_db(a: &[BandLevel], b: &[BandLevel]) -> Option<f64> {
    a.iter()
        .filter_map(|x| {
            b.iter()
                .find(|y| (y.wavelength_m / x.wavelength_m - 1.0).abs() < 1e-6)
                .map(|y| (x.level_db - y.level_db).abs())
        })
        .reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_lines_are_slope_line_for_every_line() {
        // Speeds around 20 m/s in steps that move lines across rounding boundaries, and
        // ratios whose products land on k + 1/2 exactly (scale 1.5, 0.5, 2.5).
        let fs = 25_600.0;
        let mut cases = vec![
            (5120, fs / 5120.0, 20.0, 0.25),
            (5121, fs / 5121.0, 19.99, 0.25),
        ];
        cases.extend([
            (64, 1.5, 1.0, 1.0),
            (64, 0.5, 1.0, 1.0),
            (64, 2.5, 1.0, 1.0),
        ]);
        for j in 0..200 {
            let v = 15.0 + j as f64 * 0.0517;
            let n = 4000 + 7 * j;
            cases.push((n, fs / n as f64, v, 0.25));
        }
        for (n, df, v, dk) in cases {
            let last = (fs / (2.0 * v) / dk) as usize;
            let want: Vec<usize> = (1..=n / 2)
                .map(|k| slope_line(k, df, v, dk, last))
                .collect();
            assert_eq!(slope_lines(n, df, v, dk, last), want, "n {n}, v {v}");
        }
    }

    #[test]
    fn band_errors_need_a_shared_band() {
        let band = |wavelength_m: f64, level_db: f64| BandLevel {
            wavelength_m,
            level_db,
            limit_db: None,
            exceedance_db: None,
        };
        // No band in common: nothing was compared, which must not read as 0 dB.
        assert_eq!(
            max_band_error_db(&[band(0.04, 1.0)], &[band(0.05, 9.0)]),
            None
        );
        assert_eq!(max_band_error_db(&[], &[band(0.05, 9.0)]), None);
        let e = max_band_error_db(
            &[band(0.04, 1.0), band(0.05, 2.0)],
            &[band(0.05, 9.5), band(0.0315, 0.0)],
        );
        // Only the 50 mm band is shared: |2 - 9.5| = 7.5 dB (exact in binary).
        assert_eq!(e.map(f64::to_bits), Some(7.5f64.to_bits()));
    }

    fn stretch(start_m: f64, end_m: f64, k_f: f64, trustworthy: bool) -> TrackParams {
        TrackParams {
            start_m,
            end_m,
            foundation_stiffness: k_f,
            foundation_damping: 4.0e4,
            trustworthy,
        }
    }

    #[test]
    fn identified_track_uses_only_trustworthy_overlapping_stretches() {
        let base = Model::table1();
        let track = TrackSource::Identified {
            base,
            stretches: vec![
                stretch(0.0, 124.0, 9.0e7, true),
                stretch(124.0, 248.0, 5.0e7, false),
            ],
        };
        // Inside the trustworthy stretch: its values.
        let (m, how) = track.model_for(62.0, 124.0);
        assert!((m.track.k_f - 9.0e7).abs() < 1e-6, "{how}");
        assert!((m.track.c_f - 4.0e4).abs() < 1e-9);
        assert_eq!(how, "identified 0.0-124.0 m");
        // Inside the untrustworthy one: the model file, saying why.
        let (m, how) = track.model_for(124.0, 186.0);
        assert!((m.track.k_f - base.track.k_f).abs() < 1e-6);
        assert!(
            how.contains("not trustworthy") && how.contains("124.0-248.0"),
            "{how}"
        );
        // Beyond every stretch: the model file, not the nearest stretch.
        let (m, how) = track.model_for(300.0, 362.0);
        assert!((m.track.k_f - base.track.k_f).abs() < 1e-6);
        assert!(how.contains("no identified stretch"), "{how}");
        // Straddling both: the trustworthy one, although it overlaps less.
        let (m, _) = track.model_for(100.0, 162.0);
        assert!((m.track.k_f - 9.0e7).abs() < 1e-6);
    }

    #[test]
    fn track_params_read_from_identify_json_ignore_other_fields() {
        let p: TrackParams = serde_json_like();
        assert!(p.trustworthy);
        assert!((p.foundation_stiffness - 7.65e7).abs() < 1e-3);
    }

    /// A stretch as `railrough identify --json` prints it, without `trustworthy`.
    fn serde_json_like() -> TrackParams {
        use serde::de::value::{Error, MapDeserializer};
        use serde::Deserialize;
        let fields: Vec<(&str, f64)> = vec![
            ("start_m", 0.0),
            ("end_m", 124.0),
            ("foundation_stiffness", 7.65e7),
            ("foundation_damping", 3.77e4),
            ("residual_rms_db", 1.2),
        ];
        TrackParams::deserialize(MapDeserializer::<_, Error>::new(fields.into_iter())).unwrap()
    }

    #[test]
    fn a_reused_deriver_gives_each_model_and_rate_its_own_transfer_function() {
        // A Deriver reused across models and sample rates must give what a fresh one gives,
        // bit for bit (its 1/|H|^2 cache belongs to one model and is keyed by line spacing).
        let settings = DeriveSettings {
            segment_length_m: 1.0,
            segments: 5,
            ..DeriveSettings::default()
        };
        let span = SectionSpan {
            index: 0,
            start_m: 0.0,
            end_m: settings.section_length_m(),
        };
        let run = |d: &mut Deriver, model: &Model, fs: f64, point: bool| -> Vec<f64> {
            let n = (fs * 0.5) as usize;
            let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
            let x: Vec<f64> = t.iter().map(|t| 10.0 * t).collect();
            // Deterministic broadband signal.
            let a: Vec<f64> = (0..n)
                .map(|i| ((i * 7919 % 1013) as f64 / 1013.0 - 0.5) + (0.37 * i as f64).sin())
                .collect();
            let data = Samples {
                time_s: &t,
                accel_mps2: &a,
                position_m: &x,
                sample_rate_hz: fs,
            };
            let s = DeriveSettings {
                window_averaged_h: !point,
                ..settings
            };
            d.average(&span, &data, &[], Conversion::Roughness(model), &s)
                .expect("average")
                .psd
        };
        let soft = Model::table1();
        let stiff = Model::table1().with_foundation(4.0 * soft.track.k_f, soft.track.c_f);
        let bits = |x: Vec<f64>| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for point in [true, false] {
            let mut reused = Deriver::new();
            let first = run(&mut reused, &soft, 5120.0, point);
            let second = run(&mut reused, &stiff, 5120.0, point);
            let third = run(&mut reused, &stiff, 4096.0, point);
            assert_eq!(
                bits(first.clone()),
                bits(run(&mut Deriver::new(), &soft, 5120.0, point))
            );
            assert_eq!(
                bits(second.clone()),
                bits(run(&mut Deriver::new(), &stiff, 5120.0, point))
            );
            assert_eq!(
                bits(third),
                bits(run(&mut Deriver::new(), &stiff, 4096.0, point))
            );
            // The models differ where the foundation matters, so the check has teeth.
            assert!(first
                .iter()
                .zip(&second)
                .any(|(a, b)| (a / b - 1.0).abs() > 0.1));
        }
    }

    #[test]
    fn shape_correction_depends_on_speed_only_through_the_slope_lines() {
        // What the per-section cache in `average` relies on: segments whose periodogram
        // lines take their slopes from the same grid lines get the same conversion, bit for
        // bit, and different lines a different one.
        let model = Model::table1();
        let (n, fs, dk) = (1024usize, 5120.0, 0.25);
        let df = fs / n as f64;
        let kernel = hann_power_kernel(n);
        let alpha: Vec<f64> = (0..300).map(|j| -2.0 - (j as f64 * 0.01).sin()).collect();
        let last = alpha.len() - 1;
        let lines = |v: f64| -> Vec<usize> {
            (1..=n / 2)
                .map(|k| slope_line(k, df, v, dk, last))
                .collect()
        };
        let conv = |v: f64| shape_corrected_inverse_h2(&model, n, df, v, &kernel, &alpha, dk);
        let bits = |x: Vec<f64>| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let (v, v_near, v_far) = (20.0, 20.0 * (1.0 + 1e-9), 23.0);
        assert_eq!(lines(v), lines(v_near));
        assert_eq!(bits(conv(v)), bits(conv(v_near)));
        assert_ne!(lines(v), lines(v_far));
        assert_ne!(bits(conv(v)), bits(conv(v_far)));
    }
}
