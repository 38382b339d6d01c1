//! Streaming derivation: sections are derived as the recording arrives, so memory stays
//! bounded by a few sections whatever the recording's length (issue 9).
//!
//! Feed consecutive chunks with [`StreamDeriver::push`]; each call derives every section
//! whose samples (and whose faults) are complete and drops the samples before the next
//! section. [`StreamDeriver::finish`] derives what the end of the recording completes and
//! reports the remainder. The result is the same as [`crate::derive_recording`] on the whole
//! recording.

use crate::error::DeriveError;
use crate::plan::{plan_sections, DeriveSettings, SectionSpan, SkippedSection};
use crate::section::{
    relative_bad, BadRange, Derivation, Deriver, Samples, SectionOutcome, SectionResult,
    TrackSource,
};

/// Incremental derivation over a recording delivered in chunks.
pub struct StreamDeriver {
    settings: DeriveSettings,
    track: TrackSource,
    start_m: Option<f64>,
    sample_rate_hz: f64,
    /// Whole-recording index of `time[0]`.
    base: usize,
    time: Vec<f64>,
    accel: Vec<f64>,
    position: Vec<f64>,
    /// Unusable runs, whole-recording indices.
    bad: Vec<BadRange>,
    /// Faults are known for every sample before this whole-recording index.
    settled_end: usize,
    /// Start of section 0, m (known from the first sample on).
    origin_m: Option<f64>,
    next: usize,
    sections: Vec<SectionResult>,
    skipped: Vec<SkippedSection>,
    /// Most samples held at once (for memory reports).
    pub peak_buffered: usize,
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
        Ok(StreamDeriver {
            settings,
            track,
            start_m,
            sample_rate_hz,
            base: 0,
            time: Vec::new(),
            accel: Vec::new(),
            position: Vec::new(),
            bad: Vec::new(),
            settled_end: 0,
            origin_m: None,
            next: 0,
            sections: Vec::new(),
            skipped: Vec::new(),
            peak_buffered: 0,
        })
    }

    fn span(&self, k: usize) -> Option<SectionSpan> {
        let len = self.settings.section_length_m();
        self.origin_m.map(|o| SectionSpan {
            index: k,
            start_m: o + k as f64 * len,
            end_m: o + (k + 1) as f64 * len,
        })
    }

    /// Appends the next chunk: `faults` are its newly known unusable runs (whole-recording
    /// indices), `settled_end` the index before which all faults are known. Positions must
    /// be non-decreasing across chunks. Returns how many sections were derived or skipped.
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
                if !start.is_finite() || start < first - 1e-6 * self.settings.segment_length_m {
                    return Err(DeriveError::InvalidSetting {
                        name: "start",
                        value: start,
                        allowed: "must lie within the recording (at or after its first position)",
                    });
                }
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

    /// Sections whose samples are all buffered: a sample at or beyond the end (or, at the
    /// end of the recording, the covered track reaching it) and settled faults.
    fn ready_sections(&self, at_end: bool) -> Vec<SectionSpan> {
        let mut out = Vec::new();
        let Some(&last) = self.position.last() else {
            return out;
        };
        let covered = if at_end {
            self.samples().covered_end_m()
        } else {
            last
        };
        let slack = 1e-6 * self.settings.segment_length_m;
        let mut k = self.next;
        while let Some(span) = self.span(k) {
            let complete = if at_end {
                span.end_m <= covered + slack
            } else {
                // A sample beyond the end, inside the settled range, closes the section.
                let beyond = self.position.partition_point(|&x| x < span.end_m);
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
        let settings = self.settings;
        let track = &self.track;
        let outcomes: Vec<SectionOutcome> = spans
            .par_iter()
            .map_init(Deriver::new, |d, span| {
                let (offset, data) = samples.between(span.start_m, span.end_m);
                let bad = relative_bad(&local_bad, offset, data.position_m.len());
                let (model, source) = track.model_for(span.start_m, span.end_m);
                d.derive_section(span, &data, &bad, &model, source, &settings)
            })
            .collect();
        let n = outcomes.len();
        for o in outcomes {
            match o {
                SectionOutcome::Derived(mut s) => {
                    if !self.settings.keep_narrowband {
                        s.narrowband.wavelength_m = Vec::new();
                        s.narrowband.psd = Vec::new();
                    }
                    self.sections.push(*s)
                }
                SectionOutcome::Skipped(s) => self.skipped.push(s),
            }
        }
        self.next += n;
        self.trim();
        n
    }

    /// Drops samples before the next section's start (keeping one, see
    /// [`Samples::between`]) and faults that end before them.
    fn trim(&mut self) {
        let Some(span) = self.span(self.next) else {
            return;
        };
        let keep_from = self
            .position
            .partition_point(|&x| x < span.start_m)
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

    /// Ends the stream: derives the sections the end of the recording completes and
    /// reports the remainder. Errors as [`crate::derive_recording`] does when not even one
    /// section fits or none could be derived.
    pub fn finish(mut self) -> Result<Derivation, DeriveError> {
        let ready = self.ready_sections(true);
        self.process(ready);
        if self.next == 0 {
            let first = self.position.first().copied().unwrap_or(f64::NAN);
            // Not one section fits: the same error as planning the whole recording.
            plan_sections(
                first,
                self.samples().covered_end_m(),
                self.start_m,
                &self.settings,
            )?;
        }
        if let (Some(span), Some(_)) = (self.span(self.next), self.position.last()) {
            let covered = self.samples().covered_end_m();
            let tail = covered - span.start_m;
            if tail > 1e-6 * self.settings.segment_length_m {
                self.skipped.push(SkippedSection {
                    start_m: span.start_m,
                    end_m: covered,
                    length_m: tail,
                    reason: format!(
                        "remainder of {tail:.2} m is shorter than a section ({:.2} m = {} segments x {} m at {:.0} % overlap)",
                        self.settings.section_length_m(),
                        self.settings.segments,
                        self.settings.segment_length_m,
                        self.settings.overlap * 100.0
                    ),
                });
            }
        }
        if self.sections.is_empty() {
            let reasons: Vec<String> = self.skipped.iter().map(|s| s.reason.clone()).collect();
            return Err(DeriveError::NoUsableSection {
                reason: reasons.join("; "),
            });
        }
        Ok(Derivation {
            settings: self.settings,
            sections: self.sections,
            skipped: self.skipped,
        })
    }
}
