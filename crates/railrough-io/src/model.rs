//! The model file: `[vehicle]` and `[track]` tables in TOML (README, "File formats").

use std::path::Path;

use railrough_dynamics::{Model, RailModel, RailShear, Supports, Track, Vehicle};

use crate::error::{IoError, Origin};

/// Keys of the `[vehicle]` table, in file order.
pub const VEHICLE_KEYS: &[&str] = &[
    "wheel_mass",
    "bogie_mass",
    "suspension_stiffness",
    "suspension_damping",
    "wheel_diameter",
];

/// Optional `[vehicle]` keys that the model does not use: `static_wheel_load` (N, >= 0) is
/// read by the simulator (the sleeper-passing excitation); analysis commands accept and
/// ignore it, so that one file serves both.
pub const OPTIONAL_VEHICLE_KEYS: &[&str] = &["static_wheel_load"];

/// Keys of the `[track]` table for `model = "euler-winkler"` (the default), in file order.
pub const TRACK_KEYS: &[&str] = &[
    "model",
    "contact_stiffness",
    "rail_mass",
    "rail_bending_stiffness",
    "foundation_stiffness",
    "foundation_damping",
];

/// Keys of the `[track]` table for the layered models (`"discrete"`, `"two-layer"`), in
/// file order. The two shear keys are optional (both or neither: Timoshenko or
/// Euler-Bernoulli rail); all others are required.
pub const LAYERED_TRACK_KEYS: &[&str] = &[
    "model",
    "contact_stiffness",
    "rail_mass",
    "rail_bending_stiffness",
    "rail_shear_stiffness",
    "rail_rotary_inertia",
    "sleeper_spacing",
    "pad_stiffness",
    "pad_damping",
    "sleeper_mass",
    "ballast_stiffness",
    "ballast_damping",
];

/// The `[track]` keys that `model` takes.
pub fn track_keys(model: RailModel) -> &'static [&'static str] {
    if model.is_layered() {
        LAYERED_TRACK_KEYS
    } else {
        TRACK_KEYS
    }
}

/// The tables of a model file.
pub const MODEL_TABLES: &[&str] = &["vehicle", "track"];

/// One key of a model file, for the key list (`railrough keys`). Numeric keys take their
/// unit and range from the model's range table ([`railrough_dynamics::validate::LIMITS`]),
/// the one the reader checks against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelKey {
    /// `vehicle` or `track`.
    pub table: &'static str,
    /// The key.
    pub key: &'static str,
    /// The track models that take it: `all`, `euler-winkler`, `discrete, two-layer`.
    pub models: &'static str,
    /// Whether a file for those models must have it (`required`), or what happens without
    /// it.
    pub presence: &'static str,
    /// What it is.
    pub meaning: &'static str,
    /// Unit and allowed values of a key that is not a model parameter (`model`,
    /// `static_wheel_load`); `None` for the parameters, whose range is in the range table.
    pub other: Option<(&'static str, &'static str)>,
}

impl ModelKey {
    /// The key's unit and allowed values (`> 1e-3 and <= 1e6`, or a list of names).
    pub fn unit_and_range(&self) -> (&'static str, String) {
        if let Some((unit, range)) = self.other {
            return (unit, range.to_string());
        }
        let name = format!("{}.{}", self.table, self.key);
        match railrough_dynamics::validate::limit(&name) {
            Some(l) => (l.unit, l.range_text()),
            None => ("", String::new()),
        }
    }
}

#[rustfmt::skip]
/// Every key a model file may hold, in file order: the `[vehicle]` table, then `[track]`
/// for the Euler-Winkler track, then the keys of the layered tracks.
pub const MODEL_KEYS: &[ModelKey] = &[
    ModelKey { table: "vehicle", key: "wheel_mass", models: "all", presence: "required", meaning: "unsprung mass per wheel", other: None },
    ModelKey { table: "vehicle", key: "bogie_mass", models: "all", presence: "required", meaning: "sprung mass above the primary suspension, per wheel", other: None },
    ModelKey { table: "vehicle", key: "suspension_stiffness", models: "all", presence: "required", meaning: "primary suspension stiffness", other: None },
    ModelKey { table: "vehicle", key: "suspension_damping", models: "all", presence: "required", meaning: "primary suspension damping", other: None },
    ModelKey { table: "vehicle", key: "wheel_diameter", models: "all", presence: "required", meaning: "wheel diameter (the circumference pi d is the revolution of `separate`)", other: None },
    ModelKey { table: "vehicle", key: "static_wheel_load", models: "all", presence: "optional, default 0", meaning: "static wheel load; used by the simulator only (sleeper-passing excitation), ignored by analysis", other: Some(("N", ">= 0")) },
    ModelKey { table: "track", key: "model", models: "all", presence: "optional, default euler-winkler", meaning: "the rail model", other: Some(("", "euler-winkler, discrete, two-layer")) },
    ModelKey { table: "track", key: "contact_stiffness", models: "all", presence: "required", meaning: "linearised wheel-rail contact stiffness", other: None },
    ModelKey { table: "track", key: "rail_mass", models: "all", presence: "required", meaning: "rail mass per metre", other: None },
    ModelKey { table: "track", key: "rail_bending_stiffness", models: "all", presence: "required", meaning: "rail bending stiffness E I", other: None },
    ModelKey { table: "track", key: "foundation_stiffness", models: "euler-winkler", presence: "required", meaning: "foundation stiffness per metre of rail", other: None },
    ModelKey { table: "track", key: "foundation_damping", models: "euler-winkler", presence: "required", meaning: "foundation damping per metre of rail", other: None },
    ModelKey { table: "track", key: "rail_shear_stiffness", models: "discrete, two-layer", presence: "optional, with rail_rotary_inertia: Timoshenko rail", meaning: "rail shear stiffness kappa G A", other: None },
    ModelKey { table: "track", key: "rail_rotary_inertia", models: "discrete, two-layer", presence: "optional, with rail_shear_stiffness", meaning: "rail rotary inertia rho I per metre", other: None },
    ModelKey { table: "track", key: "sleeper_spacing", models: "discrete, two-layer", presence: "required", meaning: "sleeper spacing", other: None },
    ModelKey { table: "track", key: "pad_stiffness", models: "discrete, two-layer", presence: "required", meaning: "rail pad stiffness per rail seat", other: None },
    ModelKey { table: "track", key: "pad_damping", models: "discrete, two-layer", presence: "required", meaning: "rail pad damping per rail seat", other: None },
    ModelKey { table: "track", key: "sleeper_mass", models: "discrete, two-layer", presence: "required", meaning: "sleeper mass per rail seat (half a sleeper)", other: None },
    ModelKey { table: "track", key: "ballast_stiffness", models: "discrete, two-layer", presence: "required", meaning: "ballast stiffness per rail seat", other: None },
    ModelKey { table: "track", key: "ballast_damping", models: "discrete, two-layer", presence: "required", meaning: "ballast damping per rail seat", other: None },
];

/// Allowed range of a model number.
#[derive(Clone, Copy)]
enum Range {
    /// Strictly positive and finite.
    Positive,
    /// Zero or positive, finite.
    NonNegative,
}

/// Reads and validates a model file.
///
/// Errors name the file, and the table and key at fault (see [`parse_model`]).
pub fn read_model(path: &Path) -> Result<Model, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Read {
        origin: Origin::file(path),
        source,
    })?;
    parse_model(&text).map_err(|e| e.with_path(path))
}

/// Parses and validates model-file text.
///
/// The `[vehicle]` and `[track]` tables and their keys (see [`VEHICLE_KEYS`],
/// [`TRACK_KEYS`]) are checked; other tables are errors, except those of a simulation file. Integers are accepted where numbers are expected.
///
/// Ranges: masses, stiffnesses and the wheel diameter must be positive and finite;
/// suspension damping must be zero or positive and finite (an undamped primary suspension
/// is physical); foundation damping must be positive and finite, because with none the rail
/// receptance of the Euler-Winkler beam is infinite at the cut-on frequency
/// sqrt(k_f / m_r).
///
/// A simulation file serves as a model file: its other tables ([`SIMULATION_TABLES`]) are
/// allowed and not read here (`railrough simulate` checks them).
pub fn parse_model(text: &str) -> Result<Model, IoError> {
    let table = parse_toml_table(text)?;
    parse_model_from_table(&table, SIMULATION_TABLES)
}

/// The tables a simulation file holds besides `[vehicle]` and `[track]`.
pub const SIMULATION_TABLES: &[&str] = &["run", "roughness", "contact", "simulator"];

/// Parses TOML text into a table, turning a syntax error into [`IoError::TomlSyntax`] with a
/// 1-based line and column.
pub fn parse_toml_table(text: &str) -> Result<toml::Table, IoError> {
    text.parse::<toml::Table>().map_err(|e| {
        let (line, column) = match e.span() {
            Some(span) => line_column(text, span.start),
            None => (1, 1),
        };
        IoError::TomlSyntax {
            origin: Origin::default(),
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })
}

/// Reads a TOML file into a table (for files such as the simulation file that hold a model
/// and more); errors name the file.
pub fn read_toml_table(path: &Path) -> Result<toml::Table, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Read {
        origin: Origin::file(path),
        source,
    })?;
    parse_toml_table(&text).map_err(|e| e.with_path(path))
}

fn line_column(text: &str, byte: usize) -> (usize, usize) {
    let byte = byte.min(text.len());
    let before = text.as_bytes().get(..byte).unwrap_or_default();
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    // Count characters, not bytes, so that the column matches what an editor shows.
    let column = 1 + String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count();
    (line, column)
}

/// Builds a model from an already parsed TOML table.
///
/// The top level may hold `[vehicle]`, `[track]` and the tables named in
/// `allowed_extra_tables` (whose contents are not checked here: the simulate command reuses
/// this with `&["run", "roughness"]` and checks those itself, for example with
/// [`check_keys`] and [`required_number`]). Errors carry no path; add it with
/// [`IoError::with_path`].
pub fn parse_model_from_table(
    table: &toml::Table,
    allowed_extra_tables: &[&str],
) -> Result<Model, IoError> {
    let mut allowed_tables: Vec<&str> = MODEL_TABLES.to_vec();
    allowed_tables.extend_from_slice(allowed_extra_tables);
    for (key, value) in table {
        if allowed_tables.contains(&key.as_str()) {
            if !value.is_table() {
                return Err(IoError::WrongType {
                    origin: Origin::default(),
                    table: String::new(),
                    key: key.clone(),
                    expected: "a table",
                    found: value.type_str(),
                });
            }
        } else if value.is_table() {
            return Err(IoError::UnknownTable {
                origin: Origin::default(),
                table: key.clone(),
                allowed: to_strings(&allowed_tables),
            });
        } else {
            return Err(IoError::UnknownKey {
                origin: Origin::default(),
                table: String::new(),
                key: key.clone(),
                allowed: to_strings(&allowed_tables),
            });
        }
    }

    let vehicle = sub_table(table, "vehicle")?;
    let vehicle_keys: Vec<&str> = VEHICLE_KEYS
        .iter()
        .chain(OPTIONAL_VEHICLE_KEYS)
        .copied()
        .collect();
    check_keys(vehicle, "vehicle", &vehicle_keys)?;
    if vehicle.contains_key("static_wheel_load") {
        // Checked here so that a bad value is an error everywhere; the value is the
        // simulator's.
        checked_number(vehicle, "vehicle", "static_wheel_load", Range::NonNegative)?;
    }
    let track = sub_table(table, "track")?;

    let v = |key: &str, range: Range| checked_number(vehicle, "vehicle", key, range);
    let t = |key: &str, range: Range| checked_number(track, "track", key, range);

    let vehicle = Vehicle {
        m_w: v("wheel_mass", Range::Positive)?,
        m_b: v("bogie_mass", Range::Positive)?,
        k1: v("suspension_stiffness", Range::Positive)?,
        c1: v("suspension_damping", Range::NonNegative)?,
        wheel_diameter: v("wheel_diameter", Range::Positive)?,
    };
    let model = match track.get("model") {
        None => RailModel::default(),
        Some(toml::Value::String(name)) => toml::Value::String(name.clone())
            .try_into::<RailModel>()
            .map_err(|_| IoError::UnknownRailModel {
                origin: Origin::default(),
                name: name.clone(),
                allowed: to_strings(RailModel::NAMES),
            })?,
        Some(other) => {
            return Err(IoError::WrongType {
                origin: Origin::default(),
                table: "track".into(),
                key: "model".into(),
                expected: "a string naming the rail model",
                found: other.type_str(),
            })
        }
    };
    check_keys(track, "track", track_keys(model))?;
    let damping_reason = |e: IoError, reason: &'static str| match e {
        IoError::OutOfRange {
            origin,
            table,
            key,
            value,
            allowed,
            ..
        } => IoError::OutOfRange {
            origin,
            table,
            key,
            value,
            allowed,
            reason,
        },
        other => other,
    };
    let k_h = t("contact_stiffness", Range::Positive)?;
    let m_r = t("rail_mass", Range::Positive)?;
    let ei = t("rail_bending_stiffness", Range::Positive)?;
    let track = if model.is_layered() {
        let shear = match (
            optional_number(track, "track", "rail_shear_stiffness")?,
            optional_number(track, "track", "rail_rotary_inertia")?,
        ) {
            (None, None) => None,
            (Some(_), Some(_)) => Some(RailShear {
                kappa_ga: t("rail_shear_stiffness", Range::Positive)?,
                rho_i: t("rail_rotary_inertia", Range::Positive)?,
            }),
            (Some(_), None) => {
                return Err(IoError::MissingKey {
                    origin: Origin::default(),
                    table: "track".into(),
                    key: "rail_rotary_inertia".into(),
                })
            }
            (None, Some(_)) => {
                return Err(IoError::MissingKey {
                    origin: Origin::default(),
                    table: "track".into(),
                    key: "rail_shear_stiffness".into(),
                })
            }
        };
        const SUPPORT_DAMPING: &str = "; without damping in the supports the rail receptance is \
                                       infinite at the edges of the track's pass bands";
        let supports = Supports {
            spacing: t("sleeper_spacing", Range::Positive)?,
            pad_stiffness: t("pad_stiffness", Range::Positive)?,
            pad_damping: t("pad_damping", Range::Positive)
                .map_err(|e| damping_reason(e, SUPPORT_DAMPING))?,
            sleeper_mass: t("sleeper_mass", Range::Positive)?,
            ballast_stiffness: t("ballast_stiffness", Range::Positive)?,
            ballast_damping: t("ballast_damping", Range::Positive)
                .map_err(|e| damping_reason(e, SUPPORT_DAMPING))?,
        };
        Track::layered(model, k_h, m_r, ei, shear, supports)
    } else {
        let c_f = t("foundation_damping", Range::Positive).map_err(|e| {
            damping_reason(
                e,
                "; without foundation damping the rail receptance is infinite at the \
                 cut-on frequency sqrt(foundation_stiffness / rail_mass)",
            )
        })?;
        Track {
            model,
            k_h,
            m_r,
            ei,
            k_f: t("foundation_stiffness", Range::Positive)?,
            c_f,
            shear: None,
            supports: None,
        }
    };
    let model = Model { vehicle, track };
    validate(&model)?;
    Ok(model)
}

/// The physical ranges shared with `--track` and the simulator ([`Model::validate`]), as an
/// [`IoError::OutOfRange`] naming the table and key.
fn validate(model: &Model) -> Result<(), IoError> {
    match model.validate() {
        Ok(()) => Ok(()),
        Err(railrough_dynamics::DynamicsError::InvalidModel {
            name,
            value,
            allowed,
        }) => {
            let (table, key) = name.split_once('.').unwrap_or(("", name));
            Err(IoError::OutOfRange {
                origin: Origin::default(),
                table: table.into(),
                key: key.into(),
                value,
                allowed: allowed.strip_prefix("must be ").unwrap_or(allowed),
                reason: "",
            })
        }
        Err(other) => Err(IoError::OutOfRange {
            origin: Origin::default(),
            table: "model".into(),
            key: "parameters".into(),
            value: f64::NAN,
            allowed: "a usable model",
            reason: if other.to_string().is_empty() {
                ""
            } else {
                "; the values do not combine into a usable model"
            },
        }),
    }
}

fn to_strings(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn sub_table<'a>(table: &'a toml::Table, name: &str) -> Result<&'a toml::Table, IoError> {
    match table.get(name) {
        Some(toml::Value::Table(t)) => Ok(t),
        Some(other) => Err(IoError::WrongType {
            origin: Origin::default(),
            table: String::new(),
            key: name.into(),
            expected: "a table",
            found: other.type_str(),
        }),
        None => Err(IoError::MissingTable {
            origin: Origin::default(),
            table: name.into(),
        }),
    }
}

/// Fails with [`IoError::UnknownKey`] on the first key of `table` (named `table_name` in the
/// message) that is not in `allowed`.
pub fn check_keys(table: &toml::Table, table_name: &str, allowed: &[&str]) -> Result<(), IoError> {
    match table.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(key) => Err(IoError::UnknownKey {
            origin: Origin::default(),
            table: table_name.into(),
            key: key.clone(),
            allowed: to_strings(allowed),
        }),
        None => Ok(()),
    }
}

/// The number under `key`, or `None` when the key is absent; integers are converted.
///
/// Fails with [`IoError::WrongType`] for a value that is not a number. No range check: the
/// caller knows the range.
pub fn optional_number(
    table: &toml::Table,
    table_name: &str,
    key: &str,
) -> Result<Option<f64>, IoError> {
    match table.get(key) {
        None => Ok(None),
        Some(toml::Value::Float(x)) => Ok(Some(*x)),
        // Integers up to 2^53 convert exactly; a larger one rounds to the nearest double,
        // which is what a user writing `1350000000000000000` for a stiffness means.
        Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
        Some(other) => Err(IoError::WrongType {
            origin: Origin::default(),
            table: table_name.into(),
            key: key.into(),
            expected: "a number",
            found: other.type_str(),
        }),
    }
}

/// The number under `key`; fails with [`IoError::MissingKey`] when it is absent.
pub fn required_number(table: &toml::Table, table_name: &str, key: &str) -> Result<f64, IoError> {
    optional_number(table, table_name, key)?.ok_or_else(|| IoError::MissingKey {
        origin: Origin::default(),
        table: table_name.into(),
        key: key.into(),
    })
}

/// The string under `key`, or `None` when the key is absent.
pub fn optional_string<'a>(
    table: &'a toml::Table,
    table_name: &str,
    key: &str,
) -> Result<Option<&'a str>, IoError> {
    match table.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(other) => Err(IoError::WrongType {
            origin: Origin::default(),
            table: table_name.into(),
            key: key.into(),
            expected: "a string",
            found: other.type_str(),
        }),
    }
}

/// A required number that must be > 0 and finite; fails with [`IoError::OutOfRange`].
pub fn required_positive(table: &toml::Table, table_name: &str, key: &str) -> Result<f64, IoError> {
    checked_number(table, table_name, key, Range::Positive)
}

fn checked_number(
    table: &toml::Table,
    table_name: &str,
    key: &str,
    range: Range,
) -> Result<f64, IoError> {
    let value = required_number(table, table_name, key)?;
    let (ok, allowed) = match range {
        Range::Positive => (value.is_finite() && value > 0.0, "> 0 and finite"),
        Range::NonNegative => (value.is_finite() && value >= 0.0, ">= 0 and finite"),
    };
    if ok {
        Ok(value)
    } else {
        Err(IoError::OutOfRange {
            origin: Origin::default(),
            table: table_name.into(),
            key: key.into(),
            value,
            allowed,
            reason: "",
        })
    }
}

/// Writes a model as model-file TOML that [`parse_model`] reads back to the same values,
/// bit for bit.
///
/// Numbers use Rust's shortest round-trip formatting, always with a `.` or an exponent so
/// that TOML reads them as floats; NaN and infinities (which no valid model holds) are
/// written as TOML's `nan` and `inf`, which [`parse_model`] then rejects by range.
pub fn model_to_toml(model: &Model) -> String {
    let v = &model.vehicle;
    let t = &model.track;
    let mut s = String::new();
    s.push_str("[vehicle]\n");
    line(&mut s, "wheel_mass", v.m_w, "kg, unsprung mass per wheel");
    line(
        &mut s,
        "bogie_mass",
        v.m_b,
        "kg, sprung mass above the primary suspension",
    );
    line(&mut s, "suspension_stiffness", v.k1, "N/m");
    line(&mut s, "suspension_damping", v.c1, "N s/m");
    line(&mut s, "wheel_diameter", v.wheel_diameter, "m");
    s.push_str("\n[track]\n");
    s.push_str(&format!("model = \"{}\"\n", t.model.name()));
    line(
        &mut s,
        "contact_stiffness",
        t.k_h,
        "N/m, linearised wheel-rail contact",
    );
    line(&mut s, "rail_mass", t.m_r, "kg/m");
    line(&mut s, "rail_bending_stiffness", t.ei, "N m^2");
    match (t.model.is_layered(), t.supports) {
        (true, Some(sup)) => {
            if let Some(sh) = t.shear {
                line(&mut s, "rail_shear_stiffness", sh.kappa_ga, "N, kappa G A");
                line(&mut s, "rail_rotary_inertia", sh.rho_i, "kg m, rho I");
            }
            line(&mut s, "sleeper_spacing", sup.spacing, "m");
            line(
                &mut s,
                "pad_stiffness",
                sup.pad_stiffness,
                "N/m, per rail seat",
            );
            line(
                &mut s,
                "pad_damping",
                sup.pad_damping,
                "N s/m, per rail seat",
            );
            line(
                &mut s,
                "sleeper_mass",
                sup.sleeper_mass,
                "kg, per rail seat",
            );
            line(
                &mut s,
                "ballast_stiffness",
                sup.ballast_stiffness,
                "N/m, per rail seat",
            );
            line(
                &mut s,
                "ballast_damping",
                sup.ballast_damping,
                "N s/m, per rail seat",
            );
        }
        _ => {
            line(
                &mut s,
                "foundation_stiffness",
                t.k_f,
                "N/m^2, per metre of rail",
            );
            line(
                &mut s,
                "foundation_damping",
                t.c_f,
                "N s/m^2, per metre of rail",
            );
        }
    }
    s
}

fn line(s: &mut String, key: &str, value: f64, unit: &str) {
    s.push_str(&format!("{key} = {} # {unit}\n", toml_float(value)));
}

/// A TOML float literal that reads back as exactly `x`.
pub(crate) fn toml_float(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // Debug formatting is the shortest round-trip representation and always contains a
        // `.` or an exponent (`600.0`, `1e-7`, `1e16`), which TOML requires of a float.
        format!("{x:?}")
    }
}
