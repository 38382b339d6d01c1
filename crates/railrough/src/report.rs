//! What the reports of derive, identify and separate share: the recording summary, and
//! their JSON form.

use crate::error::Error;
use crate::stream::{Input, StreamStats};
use railrough_io::{PositionSource, ReadOptions};
use serde::{Deserialize, Deserializer, Serialize};

/// The recording as a report summarises it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingSummary {
    /// The file (null for arrays in memory).
    pub path: Option<String>,
    /// Samples read.
    pub samples: usize,
    /// Hz
    pub sample_rate_hz: f64,
    /// s
    pub duration_s: f64,
    /// "position_m column", "integrated speed_mps", or "constant --speed <v> m/s".
    pub position_source: String,
    /// m
    pub first_position_m: f64,
    /// End of the covered track (last position plus one sample interval), m.
    pub covered_end_m: f64,
}

impl RecordingSummary {
    pub(crate) fn new(input: &Input<'_>, stats: &StreamStats) -> RecordingSummary {
        RecordingSummary {
            path: input.path(),
            samples: stats.rows,
            sample_rate_hz: stats.sample_rate_hz,
            duration_s: stats.duration_s,
            position_source: position_source(stats.position_source),
            first_position_m: stats.first_position_m,
            covered_end_m: stats.covered_end_m,
        }
    }
}

/// Where the positions came from, as the reports name it (speed in m/s). The constant
/// speed keeps the spelling of the command line's option, which the JSON documents have
/// always carried.
pub fn position_source(p: PositionSource) -> String {
    match p {
        PositionSource::Column => "position_m column".into(),
        PositionSource::IntegratedSpeed => "integrated speed_mps".into(),
        PositionSource::ConstantSpeed(v) => format!("constant --speed {v} m/s"),
    }
}

/// Reading options with an optional constant speed, m/s.
pub(crate) fn read_options(speed_mps: Option<f64>) -> ReadOptions {
    speed_mps.map_or_else(ReadOptions::default, ReadOptions::with_speed)
}

/// A report as pretty JSON (what the command line prints, without the final line break).
pub(crate) fn to_json<T: Serialize>(report: &T) -> String {
    // The reports hold only maps with string keys, numbers, strings and booleans, which
    // always serialise.
    serde_json::to_string_pretty(report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// A report read back from its JSON.
pub(crate) fn from_json<T: for<'de> Deserialize<'de>>(text: &str, what: &str) -> Result<T, Error> {
    serde_json::from_str(text).map_err(|e| {
        Error::invalid_text(format!("not a {what} report as railrough writes it: {e}"))
    })
}

/// Deserialises a field that is `Some(inner)` whenever present (also `Some(None)` for
/// null), for the `Option<Option<_>>` fields whose absence and null differ.
pub(crate) fn present_option<'de, D, T>(d: D) -> Result<Option<Option<T>>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<T>::deserialize(d).map(Some)
}
