//! Several acceleration channels of one recording (a left and a right axle box, several
//! axles) analysed in one call, each channel exactly as a recording holding only that
//! column would be.
//!
//! A channel is named `COLUMN` or `LABEL=COLUMN` (as the `accel_column` option takes it);
//! results carry the label (the column name when no label is given). Each channel is a
//! full pass of the job over the recording, so the time, position and speed columns and
//! their faults are shared and every channel's own NaN runs and clipping exclude only its
//! own segments.

use crate::error::{Error, Message};
use crate::{
    DeriveOptions, DeriveReport, Event, IdentifiedSection, IdentifyOptions, IdentifyReport,
    SeparateOptions, SeparateReport,
};
use railrough_dynamics::Model;
use railrough_io::{Channel, MAX_CHANNELS};
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

/// The report of one channel.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelReport<R> {
    /// The channel's label in results (the column name when none was given).
    pub label: String,
    /// The acceleration column read, as named in the recording's header.
    pub column: String,
    /// The job's report for this channel alone.
    pub report: R,
}

/// The reports of every channel asked for, in the order asked.
///
/// With one channel [`Channels::to_json`] is that channel's report unchanged (the JSON of
/// a one-channel run). With several, it is one document: `channels` lists the channels
/// (`label`, `column`, and whatever differs between them, such as what was read), every
/// object of the lists `sections`, `skipped` and `faults` carries a `"channel"` label and
/// the lists follow each other channel by channel, and the other keys (settings, model)
/// are those every channel shares.
#[derive(Debug, Clone, PartialEq)]
pub struct Channels<R> {
    pub channels: Vec<ChannelReport<R>>,
}

/// Keys of a report whose lists are merged over the channels, each entry labelled.
const LISTS: [&str; 3] = ["sections", "skipped", "faults"];

impl<R: Serialize> Channels<R> {
    /// Whether more than one channel was analysed.
    pub fn is_multi(&self) -> bool {
        self.channels.len() > 1
    }

    /// The JSON value (see [`Channels`]); its objects' keys are sorted, as
    /// `serde_json::Value` keeps them ([`Channels::to_json`] keeps the reports' order).
    pub fn to_value(&self) -> Value {
        serde_json::to_value(self.to_ordered()).unwrap_or(Value::Null)
    }

    /// The document with every object's keys in the order the reports' structs give them
    /// (`channels` last).
    fn to_ordered(&self) -> Ordered {
        let values: Vec<Ordered> = self
            .channels
            .iter()
            .map(|c| Ordered::of(&c.report))
            .collect();
        if values.len() == 1 {
            return values.into_iter().next().unwrap_or(Ordered::Null);
        }
        let objects: Vec<Vec<(String, Ordered)>> = values
            .into_iter()
            .map(|v| match v {
                Ordered::Object(m) => m,
                _ => Vec::new(),
            })
            .collect();
        let get = |o: &'_ [(String, Ordered)], key: &str| -> Option<Ordered> {
            o.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
        };
        let mut out = Vec::new();
        let mut listed: Vec<Vec<(String, Ordered)>> = self
            .channels
            .iter()
            .map(|c| {
                vec![
                    ("label".to_string(), Ordered::String(c.label.clone())),
                    ("column".to_string(), Ordered::String(c.column.clone())),
                ]
            })
            .collect();
        // Keys in the first report's order.
        let keys: Vec<String> = objects
            .first()
            .map_or_else(Vec::new, |o| o.iter().map(|(k, _)| k.clone()).collect());
        for key in keys {
            if LISTS.contains(&key.as_str()) {
                let mut merged = Vec::new();
                for (c, o) in self.channels.iter().zip(&objects) {
                    if let Some(Ordered::Array(items)) = get(o, &key) {
                        merged.extend(items.into_iter().map(|item| item.labelled(&c.label)));
                    }
                }
                out.push((key, Ordered::Array(merged)));
            } else {
                let first = get(&objects[0], &key);
                if objects.iter().all(|o| get(o, &key) == first) {
                    out.push((key, first.unwrap_or(Ordered::Null)));
                } else {
                    for (m, o) in listed.iter_mut().zip(&objects) {
                        m.push((key.clone(), get(o, &key).unwrap_or(Ordered::Null)));
                    }
                }
            }
        }
        out.push((
            "channels".into(),
            Ordered::Array(listed.into_iter().map(Ordered::Object).collect()),
        ));
        Ordered::Object(out)
    }

    /// The JSON document the command line prints (without the final line break).
    pub fn to_json(&self) -> String {
        match self.channels.as_slice() {
            [one] => crate::report::to_json(&one.report),
            _ => crate::report::to_json(&self.to_ordered()),
        }
    }
}

/// A JSON value whose objects keep their keys in the order they were written
/// (`serde_json::Value` sorts them without the `preserve_order` feature, which would change
/// the order everywhere else in the build).
#[derive(Debug, Clone, PartialEq)]
enum Ordered {
    Null,
    Bool(bool),
    Number(serde_json::Number),
    String(String),
    Array(Vec<Ordered>),
    Object(Vec<(String, Ordered)>),
}

impl Ordered {
    /// `value` as its JSON document holds it: serialised (fields in struct order) and read
    /// back. The reports always serialise (maps with string keys, numbers, strings,
    /// booleans); were one not to, the value is null.
    fn of<T: Serialize>(value: &T) -> Ordered {
        serde_json::to_string(value)
            .ok()
            .and_then(|text| serde_json::from_str(&text).ok())
            .unwrap_or(Ordered::Null)
    }

    /// `self` with `"channel": label` in front (objects only; other values unchanged).
    fn labelled(self, label: &str) -> Ordered {
        match self {
            Ordered::Object(m) => {
                let mut out = Vec::with_capacity(m.len() + 1);
                out.push(("channel".to_string(), Ordered::String(label.to_string())));
                out.extend(m);
                Ordered::Object(out)
            }
            other => other,
        }
    }
}

impl Serialize for Ordered {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::{SerializeMap, SerializeSeq};
        match self {
            Ordered::Null => s.serialize_unit(),
            Ordered::Bool(b) => s.serialize_bool(*b),
            Ordered::Number(n) => n.serialize(s),
            Ordered::String(t) => s.serialize_str(t),
            Ordered::Array(items) => {
                let mut seq = s.serialize_seq(Some(items.len()))?;
                for item in items {
                    seq.serialize_element(item)?;
                }
                seq.end()
            }
            Ordered::Object(entries) => {
                let mut map = s.serialize_map(Some(entries.len()))?;
                for (k, v) in entries {
                    map.serialize_entry(k, v)?;
                }
                map.end()
            }
        }
    }
}

impl<'de> serde::Deserialize<'de> for Ordered {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Ordered, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Ordered;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_unit<E>(self) -> Result<Ordered, E> {
                Ok(Ordered::Null)
            }
            fn visit_none<E>(self) -> Result<Ordered, E> {
                Ok(Ordered::Null)
            }
            fn visit_bool<E>(self, v: bool) -> Result<Ordered, E> {
                Ok(Ordered::Bool(v))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Ordered, E> {
                Ok(Ordered::Number(v.into()))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Ordered, E> {
                Ok(Ordered::Number(v.into()))
            }
            fn visit_f64<E>(self, v: f64) -> Result<Ordered, E> {
                // JSON text holds only finite numbers.
                Ok(serde_json::Number::from_f64(v).map_or(Ordered::Null, Ordered::Number))
            }
            fn visit_str<E>(self, v: &str) -> Result<Ordered, E> {
                Ok(Ordered::String(v.to_string()))
            }
            fn visit_string<E>(self, v: String) -> Result<Ordered, E> {
                Ok(Ordered::String(v))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Ordered, A::Error> {
                let mut items = Vec::new();
                while let Some(item) = a.next_element()? {
                    items.push(item);
                }
                Ok(Ordered::Array(items))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Ordered, A::Error> {
                let mut entries = Vec::new();
                while let Some((k, v)) = a.next_entry::<String, Ordered>()? {
                    entries.push((k, v));
                }
                Ok(Ordered::Object(entries))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// The channels named by `specs` (`COLUMN` or `LABEL=COLUMN`); `specs` empty: the one
/// standard column `accel_mps2`.
///
/// # Errors
/// More than [`MAX_CHANNELS`] channels, an empty name, or two channels with one label.
pub fn parse_channels(specs: &[String]) -> Result<Vec<Channel>, Error> {
    if specs.is_empty() {
        return Ok(vec![Channel::parse(railrough_io::columns::ACCEL)]);
    }
    if specs.len() > MAX_CHANNELS {
        return Err(Error::invalid(
            Message::default().option("accel_column").and(format!(
                ": {} channels asked for; at most {MAX_CHANNELS} are read in one run",
                specs.len()
            )),
        ));
    }
    let channels: Vec<Channel> = specs.iter().map(|s| Channel::parse(s)).collect();
    for (i, c) in channels.iter().enumerate() {
        if c.label.is_empty() || c.column.is_empty() {
            return Err(Error::invalid(
                Message::default()
                    .option("accel_column")
                    .and(format!(" '{}' names no column", specs[i])),
            ));
        }
        if channels[..i].iter().any(|d| d.label == c.label) {
            return Err(Error::invalid(
                Message::default().option("accel_column").and(format!(
                    ": two channels are labelled '{}'; give each its own label as LABEL=COLUMN",
                    c.label
                )),
            ));
        }
    }
    Ok(channels)
}

/// Runs `job` once per channel with `set` putting the channel's `LABEL=COLUMN` into a copy
/// of the options; an error names the channel when there are several.
fn per_channel<O: Clone, T>(
    options: &O,
    specs: &[String],
    set: impl Fn(&mut O, String),
    mut job: impl FnMut(&O, &Channel) -> Result<T, Error>,
) -> Result<Vec<(Channel, T)>, Error> {
    let channels = parse_channels(specs)?;
    let several = channels.len() > 1;
    let mut out = Vec::with_capacity(channels.len());
    for c in channels {
        let mut o = options.clone();
        if !specs.is_empty() {
            set(&mut o, format!("{}={}", c.label, c.column));
        }
        let result = job(&o, &c);
        let r = match result {
            Ok(r) => r,
            Err(e) if several => return Err(e.in_context(&format!("channel {}", c.label))),
            Err(e) => return Err(e),
        };
        out.push((c, r));
    }
    Ok(out)
}

fn collect<R>(runs: Vec<(Channel, R)>) -> Channels<R> {
    Channels {
        channels: runs
            .into_iter()
            .map(|(c, report)| ChannelReport {
                label: c.label,
                column: c.column,
                report,
            })
            .collect(),
    }
}

/// [`crate::derive_file`] for each acceleration channel in `channels` (`COLUMN` or
/// `LABEL=COLUMN`; empty: the options' `accel_column` or the standard column), with
/// progress and warnings reported to `events`. The options' own `accel_column` is
/// replaced by each channel in turn.
pub fn derive_channels_file(
    path: &Path,
    model: &Model,
    options: &DeriveOptions,
    channels: &[String],
    events: &mut dyn FnMut(Event<'_>),
) -> Result<Channels<DeriveReport>, Error> {
    let specs = specs_or(channels, &options.accel_column);
    let runs = per_channel(
        options,
        &specs,
        |o, c| o.accel_column = Some(c),
        |o, _| crate::derive_file_with_progress(path, model, o, events),
    )?;
    Ok(collect(runs))
}

/// [`crate::identify_file_with_progress`] for each channel (as [`derive_channels_file`]);
/// also returns each channel's sections as identified (for figures), in the same order.
pub fn identify_channels_file(
    path: &Path,
    model: &Model,
    options: &IdentifyOptions,
    channels: &[String],
    events: &mut dyn FnMut(Event<'_>),
) -> Result<(Channels<IdentifyReport>, Vec<Vec<IdentifiedSection>>), Error> {
    let specs = specs_or(channels, &options.accel_column);
    let runs = per_channel(
        options,
        &specs,
        |o, c| o.accel_column = Some(c),
        |o, _| crate::identify_file_with_progress(path, model, o, events),
    )?;
    let mut sections = Vec::with_capacity(runs.len());
    let runs: Vec<(Channel, IdentifyReport)> = runs
        .into_iter()
        .map(|(c, (r, s))| {
            sections.push(s);
            (c, r)
        })
        .collect();
    Ok((collect(runs), sections))
}

/// [`crate::separate_file`] for each channel (as [`derive_channels_file`]).
pub fn separate_channels_file(
    path: &Path,
    model: &Model,
    options: &SeparateOptions,
    channels: &[String],
    events: &mut dyn FnMut(Event<'_>),
) -> Result<Channels<SeparateReport>, Error> {
    let specs = specs_or(channels, &options.accel_column);
    let runs = per_channel(
        options,
        &specs,
        |o, c| o.accel_column = Some(c),
        |o, _| crate::separate_file_with_progress(path, model, o, events),
    )?;
    Ok(collect(runs))
}

fn specs_or(channels: &[String], single: &Option<String>) -> Vec<String> {
    if channels.is_empty() {
        single.iter().cloned().collect()
    } else {
        channels.to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[derive(Serialize)]
    struct Toy {
        sections: Vec<Value>,
        skipped: Vec<Value>,
        settings: Value,
        recording: Value,
    }

    fn toy(level: f64, rows: usize) -> Toy {
        Toy {
            sections: vec![json!({"start_m": 0.0, "level_db": level})],
            skipped: vec![],
            settings: json!({"segments": 30}),
            recording: json!({"rows": rows}),
        }
    }

    #[test]
    fn one_channel_is_the_report_unchanged() {
        let c = Channels {
            channels: vec![ChannelReport {
                label: "left".into(),
                column: "acc_l".into(),
                report: toy(1.0, 10),
            }],
        };
        assert_eq!(c.to_value(), serde_json::to_value(toy(1.0, 10)).unwrap());
    }

    #[test]
    fn several_channels_label_every_section_and_keep_shared_keys_once() {
        let c = Channels {
            channels: vec![
                ChannelReport {
                    label: "left".into(),
                    column: "acc_l".into(),
                    report: toy(1.0, 10),
                },
                ChannelReport {
                    label: "right".into(),
                    column: "acc_r".into(),
                    report: toy(2.0, 12),
                },
            ],
        };
        let v = c.to_value();
        assert_eq!(
            v["sections"],
            json!([
                {"channel": "left", "start_m": 0.0, "level_db": 1.0},
                {"channel": "right", "start_m": 0.0, "level_db": 2.0}
            ])
        );
        assert_eq!(v["settings"], json!({"segments": 30}));
        assert!(v.get("recording").is_none());
        assert_eq!(
            v["channels"],
            json!([
                {"label": "left", "column": "acc_l", "recording": {"rows": 10}},
                {"label": "right", "column": "acc_r", "recording": {"rows": 12}}
            ])
        );
    }

    #[derive(Serialize)]
    struct Item {
        zeta_m: f64,
        alpha_db: f64,
    }

    #[derive(Serialize)]
    struct Unsorted {
        settings: Item,
        sections: Vec<Item>,
        recording: Item,
    }

    #[test]
    fn several_channels_keep_the_struct_order_of_keys() {
        let report = |x: f64| Unsorted {
            settings: Item {
                zeta_m: 1.0,
                alpha_db: 2.0,
            },
            sections: vec![Item {
                zeta_m: x,
                alpha_db: 0.1,
            }],
            recording: Item {
                zeta_m: x,
                alpha_db: 3.0,
            },
        };
        let c = Channels {
            channels: ["left", "right"]
                .iter()
                .enumerate()
                .map(|(i, l)| ChannelReport {
                    label: l.to_string(),
                    column: format!("acc_{l}"),
                    report: report(i as f64),
                })
                .collect(),
        };
        let text = c.to_json();
        let at = |needle: &str| {
            text.find(needle)
                .unwrap_or_else(|| panic!("{needle} in {text}"))
        };
        // Top level: the struct's order, then the channels; inside every object too (the
        // label first in a section, then the struct's fields).
        assert!(at("\"settings\"") < at("\"sections\"") && at("\"sections\"") < at("\"channels\""));
        assert!(at("\"zeta_m\": 1.0") < at("\"alpha_db\": 2.0"), "{text}");
        assert!(
            at("\"channel\": \"left\"") < at("\"alpha_db\": 0.1"),
            "{text}"
        );
        let section = &text[at("\"channel\": \"left\"")..];
        assert!(section.find("zeta_m") < section.find("alpha_db"), "{text}");
        // The channel list: label, column, then what differs (the recording).
        let listed = &text[at("\"channels\"")..];
        assert!(listed.find("\"label\"") < listed.find("\"column\""));
        assert!(listed.find("\"column\"") < listed.find("\"recording\""));
        // The same content as the sorted value.
        assert_eq!(serde_json::from_str::<Value>(&text).unwrap(), c.to_value());
    }

    #[test]
    fn channel_specs_need_distinct_labels() {
        let specs = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        let ok = parse_channels(&specs(&["left=acc_l", "acc_r"])).unwrap();
        assert_eq!(
            (ok[0].label.as_str(), ok[0].column.as_str()),
            ("left", "acc_l")
        );
        assert_eq!(ok[1].label, "acc_r");
        let e = parse_channels(&specs(&["a=x", "a=y"])).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("labelled 'a'"),
            "{e}"
        );
        assert_eq!(parse_channels(&[]).unwrap()[0].column, "accel_mps2");
    }
}
