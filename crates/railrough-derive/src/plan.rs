//! Section planning: which stretches of track become sections, and which are skipped.

use crate::error::DeriveError;
use crate::reason::SkipReason;
use serde::Serialize;

/// How a recording is cut into sections and segments (paper Section 2.1).
///
/// A section is `segments` Hann-windowed segments of `segment_length_m` overlapping by
/// `overlap`; it spans `segment_length_m * (1 + (segments - 1) * (1 - overlap))` metres
/// (62 m for the default 30 x 4 m at 50 %). Sections follow each other without overlap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DeriveSettings {
    /// Segment length, m (default 4 m: wavelengths up to 1 m, EN 15610 7.5).
    pub segment_length_m: f64,
    /// Number of segments per section (default 30).
    pub segments: usize,
    /// Fractional overlap of consecutive segments, in [0, 1) (default 0.5).
    pub overlap: f64,
    /// Remove each segment's mean before windowing (scipy's `detrend='constant'`).
    pub remove_mean: bool,
    /// Smallest fraction of a section's segments that must be usable for the section to be
    /// reported (default 0.5); the others are excluded and listed.
    pub min_segment_fraction: f64,
    /// The shortest reported band must have its short-wavelength edge at least this many
    /// samples long at the section's mean speed (default 4, the documented band range).
    pub samples_per_wavelength: f64,
    /// Divide each periodogram line by |H|^2 averaged under the Hann window's spectral
    /// kernel instead of its value at the line (default true; see
    /// [`crate::section::inverse_h2`]). False is the paper's Eq. (1) applied literally.
    pub window_averaged_h: bool,
    /// Keep each section's narrowband PSD in the result (default true). A long streamed
    /// recording that only needs band levels sets this false, so that memory does not grow
    /// with the number of sections (41 KB per 4 m-segment section at 25.6 kHz).
    pub keep_narrowband: bool,
}

impl Default for DeriveSettings {
    fn default() -> Self {
        DeriveSettings {
            segment_length_m: 4.0,
            segments: 30,
            overlap: 0.5,
            remove_mean: true,
            min_segment_fraction: 0.5,
            samples_per_wavelength: 4.0,
            window_averaged_h: true,
            keep_narrowband: true,
        }
    }
}

impl DeriveSettings {
    /// Settings for track identification: 8 m segments (paper Section 4.1).
    pub fn identification() -> Self {
        DeriveSettings {
            segment_length_m: 8.0,
            ..DeriveSettings::default()
        }
    }

    /// Length of track one section covers, m.
    pub fn section_length_m(&self) -> f64 {
        self.segment_length_m * (1.0 + (self.segments as f64 - 1.0) * (1.0 - self.overlap))
    }

    /// Distance between the starts of consecutive segments, m.
    pub fn segment_step_m(&self) -> f64 {
        self.segment_length_m * (1.0 - self.overlap)
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), DeriveError> {
        let bad = |name, value, allowed| {
            Err(DeriveError::InvalidSetting {
                name,
                value,
                allowed,
            })
        };
        if !(self.segment_length_m.is_finite() && self.segment_length_m > 0.0) {
            return bad(
                "segment_length_m",
                self.segment_length_m,
                "must be a finite length > 0 m",
            );
        }
        if self.segments == 0 {
            return bad("segments", 0.0, "must be at least 1");
        }
        if !(0.0..0.95).contains(&self.overlap) {
            return bad("overlap", self.overlap, "must be in [0, 0.95)");
        }
        if !(self.min_segment_fraction > 0.0 && self.min_segment_fraction <= 1.0) {
            return bad(
                "min_segment_fraction",
                self.min_segment_fraction,
                "must be in (0, 1]",
            );
        }
        if !(self.samples_per_wavelength >= 2.0 && self.samples_per_wavelength.is_finite()) {
            return bad(
                "samples_per_wavelength",
                self.samples_per_wavelength,
                "must be at least 2 (the Nyquist limit)",
            );
        }
        Ok(())
    }
}

/// One stretch of track to be turned into a spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionSpan {
    /// Zero-based section number along the recording.
    pub index: usize,
    /// Section start position, m.
    pub start_m: f64,
    /// Section end position, m.
    pub end_m: f64,
}

impl SectionSpan {
    /// This section, reported as skipped for `reason`.
    pub fn skipped(&self, reason: SkipReason) -> SkippedSection {
        SkippedSection {
            start_m: self.start_m,
            end_m: self.end_m,
            length_m: self.end_m - self.start_m,
            reason,
        }
    }
}

/// A stretch of the recording that is not in the output, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SkippedSection {
    /// Start position, m.
    pub start_m: f64,
    /// End position, m.
    pub end_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Why it was skipped.
    pub reason: SkipReason,
}

/// The sections of a recording, plus the remainder at its end that is too short for one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionPlan {
    pub sections: Vec<SectionSpan>,
    pub remainder: Option<SkippedSection>,
}

/// Relative slack on positions: a section whose end lies within this fraction of a sample
/// spacing beyond the covered track still fits (rounding of accumulated positions).
const POSITION_SLACK: f64 = 1e-6;

/// Plans consecutive sections from `start_m` (default: the first position) up to the end of
/// the covered track.
///
/// `covered_end_m` is the end of the track the recording covers: the last sample's position
/// plus the travel of one sample interval, because sample i stands for [x_i, x_{i+1}).
pub fn plan_sections(
    first_position_m: f64,
    covered_end_m: f64,
    start_m: Option<f64>,
    settings: &DeriveSettings,
) -> Result<SectionPlan, DeriveError> {
    settings.validate()?;
    let start = start_m.unwrap_or(first_position_m);
    let len = settings.section_length_m();
    let slack = POSITION_SLACK * settings.segment_length_m;
    if !start.is_finite() || start < first_position_m - slack {
        return Err(DeriveError::InvalidSetting {
            name: "start",
            value: start,
            allowed: "must lie within the recording (at or after its first position)",
        });
    }
    if start >= covered_end_m {
        return Err(DeriveError::StartBeyondEnd {
            start_m: start,
            first_m: first_position_m,
            end_m: covered_end_m,
        });
    }
    let available = covered_end_m - start;
    let (sections, tail) = consecutive_spans(start, covered_end_m, len, slack)?;
    if sections.is_empty() {
        return Err(DeriveError::TooShort {
            start_m: start,
            available_m: available.max(0.0),
            needed_m: len,
            segments: settings.segments,
            segment_length_m: settings.segment_length_m,
            overlap_pct: settings.overlap * 100.0,
        });
    }
    let remainder = tail.map(|(tail_start, tail)| SkippedSection {
        start_m: tail_start,
        end_m: covered_end_m,
        length_m: tail,
        reason: SkipReason::Remainder(format!(
            "remainder of {tail:.2} m is shorter than a section ({len:.2} m = {} segments x {} m at {:.0} % overlap)",
            settings.segments,
            settings.segment_length_m,
            settings.overlap * 100.0
        )),
    });
    Ok(SectionPlan {
        sections,
        remainder,
    })
}

/// Most sections one run plans: 6 200 km of track in the default 62 m sections, more than
/// any recording covers, and few enough that their results (a few kB each) stay in memory. The count is checked before anything is allocated, so a
/// position jump or a tiny segment length is an error, not an exhausted memory.
pub const MAX_SECTIONS: usize = 100_000;

/// Fails with [`DeriveError::TooManySections`] when `covered_m` of track in sections of
/// `len` m is more than [`MAX_SECTIONS`] sections (also for non-finite values).
pub fn check_section_count(covered_m: f64, len: f64) -> Result<(), DeriveError> {
    let sections = (covered_m / len).floor().max(0.0);
    // NaN fails the comparison and is refused with the rest.
    if sections <= MAX_SECTIONS as f64 {
        Ok(())
    } else {
        Err(DeriveError::TooManySections {
            sections,
            max: MAX_SECTIONS,
            covered_m,
            section_length_m: len,
        })
    }
}

/// Consecutive spans and the remainder after them as (start m, length m).
pub(crate) type SpansAndTail = (Vec<SectionSpan>, Option<(f64, f64)>);

/// As many consecutive spans of `len` metres from `start` as fit before `covered_end` (with
/// `slack` for rounding), and the remainder after them as (start, length) when it is longer
/// than the slack.
///
/// # Errors
/// [`DeriveError::TooManySections`] for more than [`MAX_SECTIONS`] spans.
pub(crate) fn consecutive_spans(
    start: f64,
    covered_end: f64,
    len: f64,
    slack: f64,
) -> Result<SpansAndTail, DeriveError> {
    check_section_count(covered_end - start + slack, len)?;
    let count = ((covered_end - start + slack) / len).floor().max(0.0) as usize;
    let spans = (0..count)
        .map(|i| SectionSpan {
            index: i,
            start_m: start + i as f64 * len,
            end_m: start + (i + 1) as f64 * len,
        })
        .collect();
    let tail_start = start + count as f64 * len;
    let tail = covered_end - tail_start;
    Ok((spans, (tail > slack).then_some((tail_start, tail))))
}
