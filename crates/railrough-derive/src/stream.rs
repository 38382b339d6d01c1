//! Streaming: sections are processed as the recording arrives, so memory stays bounded by a
//! few sections whatever the recording's length.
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
use crate::plan::{
    check_section_count, plan_sections, DeriveSettings, SectionPlan, SectionSpan, SkippedSection,
};
use crate::reason::SkipReason;
use crate::section::{
    relative_bad, BadRange, Derivation, Deriver, Samples, SectionResult, TrackSource,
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

/// Most skipped stretches listed one by one; the others are counted and summarised in one
/// last entry, so that a flood of skips (a recording full of faults) neither grows the
/// memory nor the report without bound.
pub const MAX_LISTED_SKIPS: usize = 1000;

/// Fewest samples a derivation segment must hold: a 16-point periodogram resolves a few
/// wavelengths, and fewer means the segment length is a mistake.
pub const MIN_SEGMENT_SAMPLES: usize = 16;

/// What [`SectionStream`] processes next.
enum Ready {
    /// A section whose samples are complete.
    Section(SectionSpan),
    /// Sections `first..end` that hold no sample at all (the positions jump over them),
    /// reported as one skipped stretch from `start_m` to `end_m`.
    Empty {
        end: usize,
        start_m: f64,
        end_m: f64,
        next_sample_m: f64,
    },
}

/// Skipped stretches beyond [`MAX_LISTED_SKIPS`]: counted and summed.
#[derive(Debug, Clone, Copy)]
struct Unlisted {
    count: usize,
    start_m: f64,
    end_m: f64,
    length_m: f64,
}

/// Derivers kept from one chunk's sections to the next: each holds FFT plans, windows and
/// 1/|H|^2 tables that cost more to build than a section costs to derive, and a chunk
/// completes about one section.
#[derive(Default)]
struct DeriverPool(std::sync::Mutex<Vec<Deriver>>);

/// A deriver taken from the pool (or a new one), given back when dropped.
struct Pooled<'p> {
    deriver: Deriver,
    pool: &'p DeriverPool,
}

impl<'p> Pooled<'p> {
    fn take(pool: &'p DeriverPool) -> Pooled<'p> {
        let deriver = pool
            .0
            .lock()
            .ok()
            .and_then(|mut v| v.pop())
            .unwrap_or_default();
        Pooled { deriver, pool }
    }
}

impl Drop for Pooled<'_> {
    fn drop(&mut self) {
        if let Ok(mut v) = self.pool.0.lock() {
            v.push(std::mem::take(&mut self.deriver));
        }
    }
}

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
    unlisted: Option<Unlisted>,
    peak_buffered: usize,
    /// (segment length m, fewest samples): checked on the first samples' spacing.
    min_segment: Option<(f64, usize)>,
    derivers: DeriverPool,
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
            unlisted: None,
            peak_buffered: 0,
            min_segment: None,
            derivers: DeriverPool::default(),
        }
    }

    /// Requires segments of `segment_length_m` to hold at least `samples` samples at the
    /// spacing of the recording's first chunk; [`SectionStream::push`] fails with
    /// [`DeriveError::SegmentTooShort`] otherwise.
    pub fn with_min_segment_samples(mut self, segment_length_m: f64, samples: usize) -> Self {
        self.min_segment = Some((segment_length_m, samples));
        self
    }

    fn skip(&mut self, s: SkippedSection) {
        if self.skipped.len() < MAX_LISTED_SKIPS {
            self.skipped.push(s);
            return;
        }
        let u = self.unlisted.get_or_insert(Unlisted {
            count: 0,
            start_m: s.start_m,
            end_m: s.end_m,
            length_m: 0.0,
        });
        u.count += 1;
        u.start_m = u.start_m.min(s.start_m);
        u.end_m = u.end_m.max(s.end_m);
        u.length_m += s.length_m;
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
        if let (Some(origin), Some(&last)) = (self.origin_m, position_m.last()) {
            // Before any buffer grows: a jump in position, or tiny sections, would
            // otherwise plan sections without bound.
            check_section_count(last - origin, self.section_len_m)?;
        }
        if let (Some((segment_m, min)), true) = (self.min_segment, self.base == 0) {
            if self.time.is_empty() && position_m.len() >= 2 {
                // The median step: a jump in position (a fault) must not stretch it.
                let mut steps: Vec<f64> = position_m.windows(2).map(|w| w[1] - w[0]).collect();
                let mid = steps.len() / 2;
                let spacing = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
                let samples = segment_m / spacing;
                // A recording that starts standing has no spacing yet: nothing to check.
                if spacing > 0.0 && samples < min as f64 {
                    return Err(DeriveError::SegmentTooShort {
                        segment_length_m: segment_m,
                        samples,
                        spacing_m: spacing,
                        min,
                    });
                }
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
    ///
    /// A run of sections with no sample at all, followed by a sample beyond them, is one
    /// [`Ready::Empty`] item, however long the run.
    fn ready_sections(&self, at_end: bool) -> Vec<Ready> {
        let mut out = Vec::new();
        if self.position.is_empty() {
            return out;
        }
        let covered = self.samples().covered_end_m();
        let mut k = self.next;
        while let Some(span) = self.span(k) {
            let first_in = self.position.partition_point(|&x| x < span.start_m);
            let after = self.position.partition_point(|&x| x < span.end_m);
            if first_in == after && after < self.position.len() && after > 0 {
                // No sample in this section, and one beyond it: every section up to that
                // sample is empty too. The count was bounded when the sample arrived.
                let next_sample_m = self.position[after];
                let origin = self.origin_m.unwrap_or(span.start_m);
                let end =
                    (((next_sample_m - origin) / self.section_len_m).floor() as usize).max(k + 1);
                if end > k + 1 {
                    out.push(Ready::Empty {
                        end,
                        start_m: span.start_m,
                        end_m: origin + end as f64 * self.section_len_m,
                        next_sample_m,
                    });
                    k = end;
                    continue;
                }
            }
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
            out.push(Ready::Section(span));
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

    fn process(&mut self, ready: Vec<Ready>) -> usize {
        use rayon::prelude::*;
        if ready.is_empty() {
            return 0;
        }
        let spans: Vec<SectionSpan> = ready
            .iter()
            .filter_map(|r| match r {
                Ready::Section(s) => Some(*s),
                Ready::Empty { .. } => None,
            })
            .collect();
        let samples = self.samples();
        let local_bad: Vec<BadRange> = relative_bad(&self.bad, self.base, self.time.len());
        let job = &self.job;
        let margin = self.margin_m;
        let pool = &self.derivers;
        let outcomes: Vec<Result<T, SkippedSection>> = spans
            .par_iter()
            .map_init(
                || Pooled::take(pool),
                |d, span| {
                    let (offset, data) =
                        samples.between(span.start_m - margin, span.end_m + margin);
                    let bad = relative_bad(&local_bad, offset, data.position_m.len());
                    job(&mut d.deriver, span, &data, &bad)
                },
            )
            .collect();
        let mut outcomes = outcomes.into_iter();
        let mut n = 0;
        for r in ready {
            match r {
                Ready::Section(_) => {
                    match outcomes.next() {
                        Some(Ok(s)) => self.results.push(s),
                        Some(Err(s)) => self.skip(s),
                        None => {}
                    }
                    self.next += 1;
                }
                Ready::Empty {
                    end,
                    start_m,
                    end_m,
                    next_sample_m,
                } => {
                    let sections = end - self.next;
                    self.skip(SkippedSection {
                        start_m,
                        end_m,
                        length_m: end_m - start_m,
                        reason: SkipReason::NoSamples(format!(
                            "no samples in {sections} section(s): the positions jump forward \
                             from before {start_m:.2} m to {next_sample_m:.2} m"
                        )),
                    });
                    self.next = end;
                }
            }
            n += 1;
        }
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
        if let Some(u) = self.unlisted.take() {
            self.skipped.push(SkippedSection {
                start_m: u.start_m,
                end_m: u.end_m,
                length_m: u.length_m,
                reason: SkipReason::Unlisted(format!(
                    "{} more skipped stretch(es), {:.2} m in all, between {:.2} m and {:.2} m \
                     (not listed one by one: more than {MAX_LISTED_SKIPS} were skipped)",
                    u.count, u.length_m, u.start_m, u.end_m
                )),
            });
        }
        self.skipped.extend(plan.remainder);
        if self.results.is_empty() {
            return Err(DeriveError::NoUsableSection {
                reason: summarise_reasons(&self.skipped),
            });
        }
        Ok((self.results, self.skipped))
    }
}

/// The first few skip reasons, and how many more there are: an error message stays a few
/// lines however many sections were skipped.
fn summarise_reasons(skipped: &[SkippedSection]) -> String {
    const SHOWN: usize = 3;
    let mut reasons: Vec<String> = skipped
        .iter()
        .take(SHOWN)
        .map(|s| shorten_reason(s.reason.as_str()))
        .collect();
    if skipped.len() > SHOWN {
        reasons.push(format!("and {} more", skipped.len() - SHOWN));
    }
    reasons.join("; ")
}

/// A reason cut to 200 characters: reasons quote values, never whole inputs, but a bound
/// keeps every message short.
fn shorten_reason(reason: &str) -> String {
    const MAX_CHARS: usize = 200;
    if reason.chars().count() <= MAX_CHARS {
        reason.to_string()
    } else {
        let head: String = reason.chars().take(MAX_CHARS).collect();
        format!("{head}...")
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
            d.derive_section(span, data, bad, &model, source, &settings)
                .into_result(span, &settings)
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
            )
            .with_min_segment_samples(settings.segment_length_m, MIN_SEGMENT_SAMPLES),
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
