//! Models from model files, simulation files, TOML text or flat keys. Every path ends in
//! `railrough_io::parse_model_from_table`, whose checks end in [`Model::validate`]: one set
//! of rules whatever the model came from.

use crate::error::{Error, Message};
use crate::simulate::config::EXTRA_TABLES;
use railrough_dynamics::Model;
use railrough_io::{
    parse_model_from_table, parse_toml_table, read_toml_table, LAYERED_TRACK_KEYS,
    OPTIONAL_VEHICLE_KEYS, TRACK_KEYS, VEHICLE_KEYS,
};
use std::path::Path;

/// Reads a model file (`[vehicle]` and `[track]`, SI units), or the `[vehicle]` and
/// `[track]` tables of a simulation file (one that has a `[run]` table).
///
/// Errors name the file, the table and the key at fault: unknown tables and keys, missing
/// keys, wrong types, values out of their physical range.
pub fn load_model(path: &Path) -> Result<Model, Error> {
    let table = read_toml_table(path)?;
    // A model file may also hold the recording's `[columns]` table (read by
    // `ColumnsTable`); a simulation file its own tables.
    let mut extra = vec![COLUMNS_TABLE];
    if table.contains_key("run") {
        extra.extend_from_slice(EXTRA_TABLES);
    }
    parse_model_from_table(&table, &extra).map_err(|e| Error::from(e.with_path(path)))
}

/// The table of column names a model file may carry beside `[vehicle]` and `[track]`.
const COLUMNS_TABLE: &str = "columns";

/// Parses model-file text (`[vehicle]` and `[track]` tables, SI units) with the checks of
/// [`load_model`]; errors name no file.
pub fn model_from_toml_str(text: &str) -> Result<Model, Error> {
    let table = parse_toml_table(text)?;
    Ok(parse_model_from_table(&table, &[COLUMNS_TABLE])?)
}

/// Builds a model from flat keys, named as in the model file (`wheel_mass`,
/// `rail_bending_stiffness`, `model`, ...), each put in `[vehicle]` or `[track]` by the key
/// lists of `railrough_io`. Values are numbers (SI units), `model` a string.
///
/// A key of neither table is an error naming it and listing the allowed ones; the rest is
/// checked as a model file is.
pub fn model_from_keys(keys: &serde_json::Map<String, serde_json::Value>) -> Result<Model, Error> {
    let mut vehicle = toml::Table::new();
    let mut track = toml::Table::new();
    for (key, value) in keys {
        let value = toml_value(key, value)?;
        if VEHICLE_KEYS.contains(&key.as_str()) || OPTIONAL_VEHICLE_KEYS.contains(&key.as_str()) {
            vehicle.insert(key.clone(), value);
        } else if TRACK_KEYS.contains(&key.as_str()) || LAYERED_TRACK_KEYS.contains(&key.as_str()) {
            track.insert(key.clone(), value);
        } else {
            let mut allowed: Vec<&str> = Vec::new();
            for k in VEHICLE_KEYS
                .iter()
                .chain(OPTIONAL_VEHICLE_KEYS)
                .chain(TRACK_KEYS)
                .chain(LAYERED_TRACK_KEYS)
            {
                if !allowed.contains(k) {
                    allowed.push(k);
                }
            }
            return Err(Error::invalid_text(format!(
                "unknown model key `{}`; the model keys are {}",
                quote(key),
                allowed.join(", ")
            )));
        }
    }
    let mut table = toml::Table::new();
    table.insert("vehicle".into(), toml::Value::Table(vehicle));
    table.insert("track".into(), toml::Value::Table(track));
    Ok(parse_model_from_table(&table, &[])?)
}

/// A JSON value as the TOML value the model file would hold.
fn toml_value(key: &str, value: &serde_json::Value) -> Result<toml::Value, Error> {
    use serde_json::Value;
    let bad = |what: &str| {
        Error::invalid(Message::text(format!(
            "model key `{}` is {what}; expected a number (SI units), or a string for `model`",
            quote(key)
        )))
    };
    match value {
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                Ok(toml::Value::Integer(i))
            } else {
                n.as_f64()
                    .map(toml::Value::Float)
                    .ok_or_else(|| bad("not a number"))
            }
        }
        Value::String(s) => Ok(toml::Value::String(s.clone())),
        Value::Bool(_) => Err(bad("a boolean")),
        Value::Null => Err(bad("null")),
        Value::Array(_) => Err(bad("an array")),
        Value::Object(_) => Err(bad("an object")),
    }
}

/// A key as quoted in a message: at most 40 characters of it.
fn quote(key: &str) -> String {
    if key.chars().count() <= 40 {
        key.to_string()
    } else {
        let head: String = key.chars().take(40).collect();
        format!("{head}...")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE1: &str = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = 1000.0\n\
        suspension_stiffness = 1.40e6\nsuspension_damping = 30.0e3\nwheel_diameter = 1.1\n\
        [track]\ncontact_stiffness = 1.35e9\nrail_mass = 56.0\nrail_bending_stiffness = 4.86e6\n\
        foundation_stiffness = 77.0e6\nfoundation_damping = 32.8e3\n";

    #[test]
    fn text_and_keys_give_the_same_model() {
        let from_text = model_from_toml_str(TABLE1).unwrap();
        assert_eq!(from_text, Model::table1());
        let keys: serde_json::Map<String, serde_json::Value> = serde_json::from_str(
            r#"{"wheel_mass": 600, "bogie_mass": 1000.0, "suspension_stiffness": 1.4e6,
                "suspension_damping": 30e3, "wheel_diameter": 1.1, "contact_stiffness": 1.35e9,
                "rail_mass": 56.0, "rail_bending_stiffness": 4.86e6,
                "foundation_stiffness": 77e6, "foundation_damping": 32.8e3}"#,
        )
        .unwrap();
        assert_eq!(model_from_keys(&keys).unwrap(), from_text);
    }

    #[test]
    fn bad_keys_are_input_errors_naming_the_key() {
        let mut keys = serde_json::Map::new();
        keys.insert("wheel_mas".into(), serde_json::json!(600.0));
        let e = model_from_keys(&keys).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("`wheel_mas`"), "{e}");
        keys.clear();
        keys.insert("wheel_mass".into(), serde_json::json!(600.0));
        let e = model_from_keys(&keys).unwrap_err();
        // The model file's own message for a missing key.
        assert!(e.is_input() && e.to_string().contains("bogie_mass"), "{e}");
        let e = model_from_toml_str("[vehicle]\nwheel_mass = -1\n").unwrap_err();
        assert!(e.is_input(), "{e}");
        let mut keys = serde_json::Map::new();
        keys.insert("wheel_mass".into(), serde_json::json!(true));
        assert!(model_from_keys(&keys).unwrap_err().is_input());
    }

    #[test]
    fn a_simulation_file_gives_its_model() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sim.toml");
        std::fs::write(
            &path,
            format!("{TABLE1}[run]\nspeed = 20.0\nlength = 10.0\nsample_rate = 25600.0\n"),
        )
        .unwrap();
        assert_eq!(load_model(&path).unwrap(), Model::table1());
        let e = load_model(&dir.path().join("absent.toml")).unwrap_err();
        assert!(!e.is_input(), "{e}");
    }

    #[test]
    fn a_model_file_may_hold_a_columns_table() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        let text = format!("{TABLE1}[columns]\ntime = \"t\"\naccel = \"acc\"\n");
        std::fs::write(&path, &text).unwrap();
        assert_eq!(load_model(&path).unwrap(), Model::table1());
        assert_eq!(model_from_toml_str(&text).unwrap(), Model::table1());
        let columns = crate::options::ColumnsTable::from_file(&path).unwrap();
        assert_eq!(columns.time.as_deref(), Some("t"));
        // Any other extra table is still refused, naming it.
        let e = model_from_toml_str(&format!("{TABLE1}[colums]\n")).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("colums"), "{e}");
    }
}
