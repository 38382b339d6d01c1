//! Streaming: sections are processed as the recording arrives, so memory stays bounded by a
//! few sections whatever the recording's length (issue 9).
//!
//! [`SectionStream`] is the general machine: feed consecutive chunks with
//! [`SectionStream::push`]; each call runs the section job on every section whose samples
//! (and whose faults) are complete and drops the samples behind the next section.
//! [`SectionStream::finish`] runs what the end of the recording completes and asks the
//! whole-recording planner for the remainder (and for the error when not one section fits),
//! so the result is the same as the whole-recording drivers ([`crate::derive_recording`],
//! [`crate::identify_recording`], [`crate::separate::separate_recording`]).
//! [`StreamDeriver`] is the derivation on top of it.

use crate::error::DeriveError;
use crate::plan::{plan_sections, DeriveSettings, SectionPlan, SectionSpan, SkippedSection};
use crate::section::{
    relative_bad, BadRange, Derivation, Deriver, Samples, SectionOutcome, SectionResult,
    TrackSource,
};

/// The work done on one section: its span, its samples (widened by the stream's margin),
/// and its unusable runs relative to those samples.
pub type SectionJob<'a, T> = Box<
    dyn Fn(&mut Deriver, &SectionSpan, &Samples<'_>, &[BadRange]) -> Result<T, SkippedSection>
        + Sync
        + 'a,
>;

/// The whole-recording planner: (first position, covered end) -> plan. Used at the end for
/// the remainder and the too-short error, so that both read as in the whole-recording path.
pub type SectionPlanner<'a> = Box<dyn Fn(f64, f64) -> Result<SectionPlan, DeriveError> + 'a>;

/// Incremental processing of consecutive sections of `section_len_m` over a recording
/// delivered in chunks.
pub struct SectionStream<'a, T> {
    section_len_m: f64,
    margin_m: f64,
    start_m: Option<f64>,
    slack_m: f64,
    sample_rate_hz: f64,
    job: SectionJob<'a, T>,
    planner: SectionPlanner<'a>,
    /// Whole-recording index of `time[0]`.
    base: usize,
    time: Vec<f64>,
    accel: Vec<f64>,
    position: Vec<f64>,
    /// Unusable runs, whole-recording indices.
    bad: Vec<BadRange>,
    /// Faults are known for every sample before this whole-recording index.
    settled_end: usize,
    /// First position of the recording, m.
    first_m: Option<f64>,
    /// Start of section 0, m (known from the first sample on).
    origin_m: Option<f64>,
    next: usize,
    results: Vec<T>,
    skipped: Vec<SkippedSection>,
    peak_buffered: usize,
}

impl<'a, T: Send> SectionStream<'a, T> {
    /// A stream of sections of `section_len_m` from `start_m` (default: the first position),
    /// each handed to `job` with `margin_m` of samples on both sides.
    pub fn new(
        section_len_m: f64,
        margin_m: f64,
        start_m: Option<f64>,
        slack_m: f64,
        sample_rate_hz: f64,
        job: SectionJob<'a, T>,
        planner: SectionPlanner<'a>,
    ) -> Self {
        SectionStream {
            section_len_m,
            margin_m,
            start_m,
            slack_m,
            sample_rate_hz,
            job,
            planner,
            base: 0,
            time: Vec::new(),
            accel: Vec::new(),
            position: Vec::new(),
            bad: Vec::new(),
            settled_end: 0,
            first_m: None,
            origin_m: None,
            next: 0,
            results: Vec::new(),
            skipped: Vec::new(),
            peak_buffered: 0,
        }
    }

    /// Most samples held at once.
    pub fn peak_buffered(&self) -> usize {
        self.peak_buffered
    }

    fn span(&self, k: usize) -> Option<SectionSpan> {
        let len = self.section_len_m;
        self.origin_m.map(|o| SectionSpan {
            index: k,
            start_m: o + k as f64 * len,
            end_m: o + (k + 1) as f64 * len,
        })
    }

    /// Appends the next chunk: `faults` are its newly known unusable runs (whole-recording
    /// indices), `settled_end` the index before which all faults are known. Positions must
    /// be non-decreasing across chunks. Returns how many sections were processed or skipped.
    pub fn push(
        &mut self,
        time_s: &[f64],
        accel_mps2: &[f64],
        position_m: &[f64],
        faults: Vec<BadRange>,
        settled_end: usize,
    ) -> Result<usize, DeriveError> {
        if time_s.len() != accel_mps2.len() || time_s.len() != position_m.len() {
            return Err(DeriveError::LengthMismatch {
                what: "chunk arrays".into(),
            });
        }
        if self.origin_m.is_none() {
            if let Some(&first) = position_m.first() {
                let start = self.start_m.unwrap_or(first);
                if !start.is_finite() || start < first - self.slack_m {
                    return Err(DeriveError::InvalidSetting {
                        name: "start",
                        value: start,
                        allowed: "must lie within the recording (at or after its first position)",
                    });
                }
                self.first_m = Some(first);
                self.origin_m = Some(start);
            }
        }
        self.time.extend_from_slice(time_s);
        self.accel.extend_from_slice(accel_mps2);
        self.position.extend_from_slice(position_m);
        self.bad.extend(faults);
        self.settled_end = self.settled_end.max(settled_end);
        self.peak_buffered = self.peak_buffered.max(self.time.len());
        let ready = self.ready_sections(false);
        Ok(self.process(ready))
    }

    /// Sections whose samples are all buffered: a settled sample beyond the end plus the
    /// margin (or, at the end of the recording, the covered track reaching the end).
    fn ready_sections(&self, at_end: bool) -> Vec<SectionSpan> {
        let mut out = Vec::new();
        if self.position.is_empty() {
            return out;
        }
        let covered = self.samples().covered_end_m();
        let mut k = self.next;
        while let Some(span) = self.span(k) {
            let complete = if at_end {
                span.end_m <= covered + self.slack_m
            } else {
                let beyond = self
                    .position
                    .partition_point(|&x| x < span.end_m + self.margin_m);
                beyond < self.position.len() && self.base + beyond < self.settled_end
            };
            if !complete {
                break;
            }
            out.push(span);
            k += 1;
        }
        out
    }

    fn samples(&self) -> Samples<'_> {
        Samples {
            time_s: &self.time,
            accel_mps2: &self.accel,
            position_m: &self.position,
            sample_rate_hz: self.sample_rate_hz,
        }
    }

    fn process(&mut self, spans: Vec<SectionSpan>) -> usize {
        use rayon::prelude::*;
        if spans.is_empty() {
            return 0;
        }
        let samples = self.samples();
        let local_bad: Vec<BadRange> = relative_bad(&self.bad, self.base, self.time.len());
        let job = &self.job;
        let margin = self.margin_m;
        let outcomes: Vec<Result<T, SkippedSection>> = spans
            .par_iter()
            .map_init(Deriver::new, |d, span| {
                let (offset, data) = samples.between(span.start_m - margin, span.end_m + margin);
                let bad = relative_bad(&local_bad, offset, data.position_m.len());
                job(d, span, &data, &bad)
            })
            .collect();
        let n = outcomes.len();
        for o in outcomes {
            match o {
                Ok(s) => self.results.push(s),
                Err(s) => self.skipped.push(s),
            }
        }
        self.next += n;
        self.trim();
        n
    }

    /// Drops samples before the next section's start less the margin (keeping one, see
    /// [`Samples::between`]) and faults that end before them.
    fn trim(&mut self) {
        let Some(span) = self.span(self.next) else {
            return;
        };
        let keep_from = self
            .position
            .partition_point(|&x| x < span.start_m - self.margin_m)
            .saturating_sub(1);
        if keep_from == 0 {
            return;
        }
        self.time.drain(..keep_from);
        self.accel.drain(..keep_from);
        self.position.drain(..keep_from);
        self.base += keep_from;
        let base = self.base;
        self.bad.retain(|b| b.range.end > base);
    }

    /// Ends the stream: processes the sections the end of the recording completes and adds
    /// the planner's remainder. Errors as the whole-recording drivers do when not one
    /// section fits or none succeeded.
    pub fn finish(mut self) -> Result<(Vec<T>, Vec<SkippedSection>), DeriveError> {
        let ready = self.ready_sections(true);
        self.process(ready);
        let first = self.first_m.unwrap_or(f64::NAN);
        let covered = if self.position.is_empty() {
            f64::NAN
        } else {
            self.samples().covered_end_m()
        };
        let plan = (self.planner)(first, covered)?;
        self.skipped.extend(plan.remainder);
        if self.results.is_empty() {
            let reasons: Vec<String> = self.skipped.iter().map(|s| s.reason.clone()).collect();
            return Err(DeriveError::NoUsableSection {
                reason: reasons.join("; "),
            });
        }
        Ok((self.results, self.skipped))
    }
}

/// Incremental derivation over a recording delivered in chunks (the same result as
/// [`crate::derive_recording`]).
pub struct StreamDeriver {
    settings: DeriveSettings,
    inner: SectionStream<'static, SectionResult>,
}

impl StreamDeriver {
    /// A streaming derivation with fixed settings.
    pub fn new(
        settings: DeriveSettings,
        track: TrackSource,
        start_m: Option<f64>,
        sample_rate_hz: f64,
    ) -> Result<Self, DeriveError> {
        settings.validate()?;
        let job: SectionJob<'static, SectionResult> = Box::new(move |d, span, data, bad| {
            let (model, source) = track.model_for(span.start_m, span.end_m);
            match d.derive_section(span, data, bad, &model, source, &settings) {
                SectionOutcome::Derived(mut s) => {
                    if !settings.keep_narrowband {
                        s.narrowband.wavelength_m = Vec::new();
                        s.narrowband.psd = Vec::new();
                    }
                    Ok(*s)
                }
                SectionOutcome::Skipped(s) => Err(s),
            }
        });
        let planner: SectionPlanner<'static> =
            Box::new(move |first, covered| plan_sections(first, covered, start_m, &settings));
        Ok(StreamDeriver {
            settings,
            inner: SectionStream::new(
                settings.section_length_m(),
                0.0,
                start_m,
                1e-6 * settings.segment_length_m,
                sample_rate_hz,
                job,
                planner,
            ),
        })
    }

    /// Most samples held at once (for memory reports).
    pub fn peak_buffered(&self) -> usize {
        self.inner.peak_buffered()
    }

    /// See [`SectionStream::push`].
    pub fn push(
        &mut self,
        time_s: &[f64],
        accel_mps2: &[f64],
        position_m: &[f64],
        faults: Vec<BadRange>,
        settled_end: usize,
    ) -> Result<usize, DeriveError> {
        self.inner
            .push(time_s, accel_mps2, position_m, faults, settled_end)
    }

    /// Ends the stream; see [`SectionStream::finish`].
    pub fn finish(self) -> Result<Derivation, DeriveError> {
        let (sections, skipped) = self.inner.finish()?;
        Ok(Derivation {
            settings: self.settings,
            sections,
            skipped,
        })
    }
}
