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

/// Reading options with an optional constant speed, m/s, and the recording's column
/// names and delimiter.
pub(crate) fn read_options(
    speed_mps: Option<f64>,
    columns: crate::options::ColumnOptions<'_>,
) -> Result<ReadOptions, crate::Error> {
    let delimiter = match columns.delimiter {
        None => None,
        Some(text) => {
            Some(
                railrough_io::Delimiter::parse(text).ok_or_else(|| crate::Error::Io {
                    context: crate::error::Message::text(""),
                    cause: railrough_io::IoError::InvalidColumns {
                        origin: railrough_io::Origin::default(),
                        message: format!(
                            "delimiter `{text}` is not one of comma, semicolon, tab, pipe"
                        ),
                    },
                })?,
            )
        }
    };
    Ok(ReadOptions {
        constant_speed: speed_mps,
        columns: railrough_io::ColumnNames {
            time: columns.time.clone(),
            accel: columns
                .accel
                .iter()
                .map(|s| railrough_io::Channel::parse(s))
                .collect(),
            position: columns.position.clone(),
            speed: columns.speed.clone(),
        },
        delimiter,
        ..ReadOptions::default()
    })
}

/// A report as pretty JSON (what the command line prints, without the final line break).
pub(crate) fn to_json<T: Serialize>(report: &T) -> String {
    // The reports hold only maps with string keys, numbers, strings and booleans, which
    // always serialise.
    serde_json::to_string_pretty(report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// A report read back from its JSON. JSON has no NaN: a non-finite number is written as
/// null, so a null read into a number (not into an optional one) is NaN again.
pub(crate) fn from_json<T: for<'de> Deserialize<'de>>(text: &str, what: &str) -> Result<T, Error> {
    serde_json::from_str::<serde_json::Value>(text)
        .and_then(|v| T::deserialize(NullAsNan(v)))
        .map_err(|e| {
            Error::invalid_text(format!("not a {what} report as railrough writes it: {e}"))
        })
}

/// A JSON value that deserialises null as NaN where a number is expected (and as `None`
/// where an `Option` is); everything else as `serde_json::Value` does.
struct NullAsNan(serde_json::Value);

impl<'de> serde::de::IntoDeserializer<'de, serde_json::Error> for NullAsNan {
    type Deserializer = NullAsNan;
    fn into_deserializer(self) -> NullAsNan {
        self
    }
}

impl<'de> Deserializer<'de> for NullAsNan {
    type Error = serde_json::Error;

    fn deserialize_any<V: serde::de::Visitor<'de>>(self, v: V) -> Result<V::Value, Self::Error> {
        use serde::de::value::{MapDeserializer, SeqDeserializer};
        use serde_json::Value;
        match self.0 {
            Value::Array(items) => {
                let mut seq = SeqDeserializer::new(items.into_iter().map(NullAsNan));
                let out = v.visit_seq(&mut seq)?;
                seq.end()?;
                Ok(out)
            }
            Value::Object(map) => {
                let mut m = MapDeserializer::new(map.into_iter().map(|(k, x)| (k, NullAsNan(x))));
                let out = v.visit_map(&mut m)?;
                m.end()?;
                Ok(out)
            }
            other => other.deserialize_any(v),
        }
    }

    fn deserialize_f64<V: serde::de::Visitor<'de>>(self, v: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            serde_json::Value::Null => v.visit_f64(f64::NAN),
            other => other.deserialize_f64(v),
        }
    }

    fn deserialize_f32<V: serde::de::Visitor<'de>>(self, v: V) -> Result<V::Value, Self::Error> {
        self.deserialize_f64(v)
    }

    fn deserialize_option<V: serde::de::Visitor<'de>>(self, v: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            serde_json::Value::Null => v.visit_none(),
            other => v.visit_some(NullAsNan(other)),
        }
    }

    fn deserialize_newtype_struct<V: serde::de::Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, Self::Error> {
        v.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: serde::de::Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Self::Error> {
        use serde::de::value::{MapAccessDeserializer, MapDeserializer};
        match self.0 {
            serde_json::Value::Object(map) => v.visit_enum(MapAccessDeserializer::new(
                MapDeserializer::new(map.into_iter().map(|(k, x)| (k, NullAsNan(x)))),
            )),
            other => other.deserialize_enum(name, variants, v),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string bytes byte_buf unit
        unit_struct seq tuple tuple_struct map struct identifier ignored_any
    }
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
