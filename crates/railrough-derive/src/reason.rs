//! Why a section was skipped or a segment left out of a section's average.
//!
//! Both reasons serialise to their message text (the JSON reports carry a plain string) and
//! read back from it: the kind is recovered from the text, so a report written and read
//! again has the same reasons.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

use crate::section::{MIN_SEGMENT_SAMPLES, MIN_SEGMENT_SPEED_MPS};

/// Why a section (or a stretch of the recording) is not in the output.
///
/// Each variant holds the full message, which names the values involved; [`fmt::Display`]
/// prints it unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum SkipReason {
    /// The end of the recording is shorter than one section.
    Remainder(String),
    /// Too few of the section's segments were usable (the excluded segments' reasons are
    /// quoted in the message).
    TooFewSegments(String),
    /// Positions jump forward over whole sections: no samples in them.
    NoSamples(String),
    /// More stretches were skipped than a report lists one by one; the message sums them up.
    Unlisted(String),
    /// The data do not cover what the section needs, or have a hole in it (separation needs
    /// uninterrupted revolutions).
    InsufficientData(String),
    /// A non-finite acceleration in the section, or a non-finite spectrum level.
    NonFinite(String),
    /// No one-third-octave band is resolved at the section's speed and the sample rate.
    NoBandResolved(String),
    /// The track-support fit (identify) could not be made.
    FitFailed(String),
    /// A processing step (cutting segments, a periodogram, resampling, the settings) failed;
    /// the message names the step.
    StepFailed(String),
}

impl SkipReason {
    /// The message text.
    pub fn as_str(&self) -> &str {
        match self {
            SkipReason::Remainder(s)
            | SkipReason::TooFewSegments(s)
            | SkipReason::NoSamples(s)
            | SkipReason::Unlisted(s)
            | SkipReason::InsufficientData(s)
            | SkipReason::NonFinite(s)
            | SkipReason::NoBandResolved(s)
            | SkipReason::FitFailed(s)
            | SkipReason::StepFailed(s) => s,
        }
    }

    /// The reason a message text stands for (how a report's JSON is read back). Texts the
    /// library writes map to the variant that wrote them; any other text is a failed step.
    pub fn from_text(text: String) -> SkipReason {
        let t = text.as_str();
        if t.starts_with("remainder of ") {
            SkipReason::Remainder(text)
        } else if t.starts_with("only ") && t.contains(" segments usable ") {
            SkipReason::TooFewSegments(text)
        } else if t.starts_with("no samples in ") {
            SkipReason::NoSamples(text)
        } else if t.contains("not listed one by one") {
            SkipReason::Unlisted(text)
        } else if t.starts_with("the data cover ")
            || t.starts_with("too few samples for ")
            || t.starts_with("synchronous averaging needs uninterrupted data")
        {
            SkipReason::InsufficientData(text)
        } else if t.starts_with("non-finite acceleration")
            || t.starts_with("the spectrum is not finite")
        {
            SkipReason::NonFinite(text)
        } else if t.starts_with("no band is resolved") {
            SkipReason::NoBandResolved(text)
        } else if t.starts_with("fit not possible") {
            SkipReason::FitFailed(text)
        } else {
            SkipReason::StepFailed(text)
        }
    }
}

impl fmt::Display for SkipReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for SkipReason {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for SkipReason {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(SkipReason::from_text)
    }
}

/// Why a segment was left out of a section's average.
#[derive(Debug, Clone, PartialEq)]
pub enum ExclusionReason {
    /// The segment overlaps a fault the reader found (dropout, non-finite samples,
    /// clipping, a time gap); the reader's description.
    Fault(String),
    /// The segment has fewer samples than a periodogram needs (16).
    TooFewSamples {
        /// Samples in the segment.
        samples: usize,
    },
    /// The vehicle stood or crept over the segment.
    TooSlow {
        /// Mean speed over the segment, m/s (NaN when it is not defined).
        mean_speed_mps: f64,
    },
    /// A non-finite acceleration the fault scan did not cover (arrays handed in directly).
    NonFiniteAcceleration {
        /// Index of the sample in the recording.
        sample: usize,
    },
}

impl fmt::Display for ExclusionReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExclusionReason::Fault(s) => f.write_str(s),
            ExclusionReason::TooFewSamples { samples } => write!(
                f,
                "only {samples} samples (at least {MIN_SEGMENT_SAMPLES} needed)"
            ),
            ExclusionReason::TooSlow { mean_speed_mps } => write!(
                f,
                "vehicle standing or too slow (mean speed {mean_speed_mps:.3} m/s < \
                 {MIN_SEGMENT_SPEED_MPS} m/s)"
            ),
            ExclusionReason::NonFiniteAcceleration { sample } => {
                write!(f, "non-finite acceleration at sample {sample}")
            }
        }
    }
}

impl ExclusionReason {
    /// The reason a message text stands for (how a report's JSON is read back). The speed
    /// comes back rounded as printed (to 1 mm/s), so it prints the same text again.
    pub fn from_text(text: String) -> ExclusionReason {
        let between = |pre: &str, post: &str| -> Option<&str> {
            text.strip_prefix(pre)
                .and_then(|r| r.find(post).map(|i| &r[..i]))
        };
        if let Some(n) = between("only ", " samples (at least ") {
            if let Ok(samples) = n.parse() {
                return ExclusionReason::TooFewSamples { samples };
            }
        }
        if let Some(v) = between("vehicle standing or too slow (mean speed ", " m/s <") {
            if let Ok(mean_speed_mps) = v.parse() {
                return ExclusionReason::TooSlow { mean_speed_mps };
            }
        }
        if let Some(j) = text.strip_prefix("non-finite acceleration at sample ") {
            if let Ok(sample) = j.parse() {
                return ExclusionReason::NonFiniteAcceleration { sample };
            }
        }
        ExclusionReason::Fault(text)
    }
}

impl Serialize for ExclusionReason {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for ExclusionReason {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(ExclusionReason::from_text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind of reason reads back from its own JSON as the same kind and text.
    #[test]
    fn reasons_read_back_from_their_json_text() {
        let skips = [
            SkipReason::Remainder("remainder of 3.20 m is shorter than a section".into()),
            SkipReason::TooFewSegments(
                "only 1 of 8 segments usable (at least 4 needed): time gap".into(),
            ),
            SkipReason::NoSamples("no samples in 2 section(s): the positions jump".into()),
            SkipReason::Unlisted("3 more skipped stretch(es) (not listed one by one)".into()),
            SkipReason::InsufficientData("the data cover 0.000-3.000 m but".into()),
            SkipReason::InsufficientData("too few samples for synchronous averaging".into()),
            SkipReason::NonFinite("non-finite acceleration at sample 7".into()),
            SkipReason::NonFinite("the spectrum is not finite (NaN dB)".into()),
            SkipReason::NoBandResolved("no band is resolved at this speed".into()),
            SkipReason::FitFailed("fit not possible: flat spectrum".into()),
            SkipReason::StepFailed("periodogram failed: empty".into()),
        ];
        for r in skips {
            let json = serde_json::to_string(&r).unwrap();
            assert_eq!(json, serde_json::to_string(r.as_str()).unwrap());
            let back: SkipReason = serde_json::from_str(&json).unwrap();
            assert_eq!(back, r);
        }
        let exclusions = [
            ExclusionReason::Fault("time gap of 0.5 s".into()),
            ExclusionReason::TooFewSamples { samples: 9 },
            ExclusionReason::TooSlow {
                mean_speed_mps: 0.125,
            },
            ExclusionReason::NonFiniteAcceleration { sample: 42 },
        ];
        for r in exclusions {
            let json = serde_json::to_string(&r).unwrap();
            let back: ExclusionReason = serde_json::from_str(&json).unwrap();
            assert_eq!(back, r, "{json}");
        }
    }

    /// The texts are the ones the reports have always carried.
    #[test]
    fn exclusion_texts_are_unchanged() {
        assert_eq!(
            ExclusionReason::TooSlow {
                mean_speed_mps: 0.1234
            }
            .to_string(),
            "vehicle standing or too slow (mean speed 0.123 m/s < 0.5 m/s)"
        );
        assert_eq!(
            ExclusionReason::TooFewSamples { samples: 3 }.to_string(),
            "only 3 samples (at least 16 needed)"
        );
        assert_eq!(
            ExclusionReason::NonFiniteAcceleration { sample: 5 }.to_string(),
            "non-finite acceleration at sample 5"
        );
    }
}
