//! The simulation file: the `[vehicle]` and `[track]` tables of a model file plus `[run]`,
//! `[roughness]`, `[contact]` and `[simulator]`, read into a validated [`SimConfig`].
//!
//! Every key is checked: unknown tables and keys, missing required keys, wrong types,
//! out-of-range values and keys that contradict each other are errors that name the file,
//! the table and the key. The schema is documented in `SCHEMA_HELP` (shown by
//! `railrough simulate --help`) and in examples/README.md.

use crate::error::Error;
use crate::simulate::anyhow;
use railrough_dynamics::{Contact, Model, SimSettings, SpeedProfile, TrackSimSettings};
use railrough_io::{
    check_keys, optional_number, optional_string, parse_model_from_table, read_toml_table,
    required_positive, IoError,
};
use railrough_spectra::{
    cnossos_rail, cnossos_wheel, iso3095_2013_limit_extended, BandSpectrum, RailClass, WheelClass,
    DEFAULT_SEED,
};
use std::fmt::Display;
use std::path::{Path, PathBuf};

/// Tables of a simulation file besides `[vehicle]` and `[track]`.
pub const EXTRA_TABLES: &[&str] = &["run", "roughness", "contact", "simulator"];

const RUN_KEYS: &[&str] = &[
    "speed",
    "length",
    "sample_rate",
    "speed_table",
    "speed_table_axis",
];

const ROUGHNESS_KEYS: &[&str] = &[
    "rail_profile",
    "rail_spectrum",
    "rail_offset_db",
    "seed",
    "gaussian",
    "corrugation",
    "wheel_profile",
    "wheel_spectrum",
    "wheel_offset_db",
    "wheel_seed",
    "wheel_gaussian",
    "wheel_corrugation",
];

const CORRUGATION_KEYS: &[&str] = &["wavelength", "level_db", "amplitude", "phase", "from", "to"];

const CONTACT_KEYS: &[&str] = &["model", "static_load"];

/// `[simulator]` keys and the [`SimSettings`] field each one sets.
const SIMULATOR_KEYS: &[(&str, &str)] = &[
    ("contact_element", "contact_element_m"),
    ("element_growth", "element_growth"),
    ("max_element", "max_element_m"),
    ("half_length", "half_length_m"),
    ("absorber_length", "absorber_length_m"),
    ("absorber_damping", "absorber_damping"),
    ("substeps", "substeps"),
    ("speed_tolerance", "speed_tolerance"),
];

/// `[simulator]` keys of the fixed-frame simulator (the discrete and two-layer tracks) and
/// the [`TrackSimSettings`] field each one sets.
const TRACK_SIMULATOR_KEYS: &[(&str, &str)] = &[
    ("element", "element_m"),
    ("half_length", "half_length_m"),
    ("absorber_length", "absorber_length_m"),
    ("absorber_damping", "absorber_damping"),
    ("substeps", "substeps"),
    ("element_flexibility", "element_flexibility"),
];

/// Names accepted by `rail_spectrum`.
pub const RAIL_SPECTRA: &[&str] = &["iso3095-2013", "cnossos-e", "cnossos-m", "none"];

/// Names accepted by `wheel_spectrum`.
pub const WHEEL_SPECTRA: &[&str] = &["none", "cast-iron", "composite", "disc"];

/// A validated simulation file.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// The simulation file itself.
    pub path: PathBuf,
    pub model: Model,
    pub run: RunConfig,
    pub rail: RailConfig,
    pub wheel: WheelConfig,
    pub contact: Contact,
    /// `static_load` given with the linear contact, where it has no effect, N.
    pub unused_static_load_n: Option<f64>,
    /// `[vehicle] static_wheel_load`, N (0 when absent): the load the rail carries, which
    /// makes the sleeper-passing excitation on the discrete track.
    pub static_wheel_load_n: f64,
    /// Settings of the moving-element simulator (the Euler-Winkler track).
    pub settings: SimSettings,
    /// Settings of the fixed-frame simulator (the discrete and two-layer tracks).
    pub track_settings: TrackSimSettings,
}

impl SimConfig {
    /// Whether the track is simulated by the fixed-frame simulator
    /// ([`railrough_dynamics::simulate_track`]) rather than the moving-element one.
    pub fn uses_track_simulator(&self) -> bool {
        self.model.track.model.is_layered()
    }
}

/// `[run]`: how the train moves and how the recording is sampled.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub speed: SpeedProfile,
    /// Track length travelled, m.
    pub length_m: f64,
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
}

/// A named target spectrum for synthesis.
#[derive(Debug, Clone)]
pub struct NamedSpectrum {
    /// The name used in the file, e.g. `"iso3095-2013"`.
    pub name: &'static str,
    pub spectrum: BandSpectrum,
}

/// Where a rail or wheel profile comes from.
#[derive(Debug, Clone)]
pub enum Source {
    /// No roughness of this kind (corrugation components may still be added).
    None,
    /// Synthesised from a band spectrum.
    Synthesised {
        target: NamedSpectrum,
        /// Added to every target level, dB.
        offset_db: f64,
        seed: u64,
        /// Complex Gaussian coefficients (true) or deterministic amplitudes (false).
        gaussian: bool,
    },
    /// Read from a CSV file (`position_m`, `roughness_m`); the path is resolved against the
    /// simulation file's folder.
    File(PathBuf),
}

/// The size of a sinusoidal corrugation component.
#[derive(Debug, Clone, Copy)]
pub enum CorrugationSize {
    /// One-third-octave band level of the sinusoid, dB re 1 um.
    LevelDb(f64),
    /// Amplitude (half the peak-to-peak height), m.
    AmplitudeM(f64),
}

/// One sinusoidal component `a cos(2 pi x / wavelength + phase)`.
#[derive(Debug, Clone, Copy)]
pub struct Corrugation {
    /// Wavelength, m.
    pub wavelength_m: f64,
    pub size: CorrugationSize,
    /// Phase at position 0 of the profile, rad.
    pub phase_rad: f64,
    /// The stretch of the rail that carries it, m of track position (`from`, `to` in the
    /// file; either end open: from the profile's start or to its end); `None`: the whole
    /// profile. Only rail corrugation has one.
    pub stretch_m: Option<(Option<f64>, Option<f64>)>,
}

/// The rail roughness: a base profile plus corrugation.
#[derive(Debug, Clone)]
pub struct RailConfig {
    pub source: Source,
    pub corrugation: Vec<Corrugation>,
}

/// The wheel roughness over one circumference: a base profile plus corrugation
/// (polygonisation).
#[derive(Debug, Clone)]
pub struct WheelConfig {
    pub source: Source,
    pub corrugation: Vec<Corrugation>,
}

/// An error about one key of the simulation file, in the same shape as the model file's.
fn key_error(path: &Path, table: &str, key: &str, message: impl Display) -> Error {
    anyhow!("{}: key `{key}` in [{table}] {message}", path.display())
}

/// Attaches the simulation file's path to an [`IoError`].
fn at(path: &Path) -> impl Fn(IoError) -> Error + '_ {
    move |e| Error::from(e.with_path(path))
}

/// Reads and validates a simulation file.
pub fn load(path: &Path) -> Result<SimConfig, Error> {
    let table = read_toml_table(path)?;
    parse(&table, path)
}

/// Validates an already parsed simulation file; `path` names it in messages and anchors
/// relative profile paths.
pub fn parse(table: &toml::Table, path: &Path) -> Result<SimConfig, Error> {
    let model = parse_model_from_table(table, EXTRA_TABLES).map_err(at(path))?;
    let empty = toml::Table::new();
    // parse_model_from_table has checked that each of these, when present, is a table.
    let sub = |name: &str| table.get(name).and_then(|v| v.as_table());
    let run_table = sub("run").ok_or_else(|| {
        anyhow!(
            "{}: missing table [run] (with speed in m/s, length in m and sample_rate in Hz)",
            path.display()
        )
    })?;
    let run = parse_run(run_table, path)?;
    let roughness = sub("roughness").unwrap_or(&empty);
    let (rail, wheel) = parse_roughness(roughness, path)?;
    // parse_model_from_table has checked the value (a number >= 0) when present.
    let static_wheel_load_n = sub("vehicle")
        .map(|v| optional_number(v, "vehicle", "static_wheel_load"))
        .transpose()
        .map_err(at(path))?
        .flatten()
        .unwrap_or(0.0);
    let (contact, unused_static_load_n) =
        parse_contact(sub("contact").unwrap_or(&empty), static_wheel_load_n, path)?;
    let simulator = sub("simulator").unwrap_or(&empty);
    let (settings, track_settings) = if model.track.model.is_layered() {
        (
            SimSettings::default(),
            parse_track_simulator(simulator, model.track.model.name(), path)?,
        )
    } else {
        (
            parse_simulator(simulator, path)?,
            TrackSimSettings::default(),
        )
    };
    Ok(SimConfig {
        path: path.to_path_buf(),
        model,
        run,
        rail,
        wheel,
        contact,
        unused_static_load_n,
        static_wheel_load_n,
        settings,
        track_settings,
    })
}

fn parse_run(t: &toml::Table, path: &Path) -> Result<RunConfig, Error> {
    check_keys(t, "run", RUN_KEYS).map_err(at(path))?;
    let length_m = required_positive(t, "run", "length").map_err(at(path))?;
    let sample_rate_hz = required_positive(t, "run", "sample_rate").map_err(at(path))?;
    let has_speed = t.contains_key("speed");
    let speed = match (t.get("speed_table"), has_speed) {
        (None, _) => {
            if t.contains_key("speed_table_axis") {
                return Err(key_error(
                    path,
                    "run",
                    "speed_table_axis",
                    "is given without speed_table; remove it or add speed_table",
                ));
            }
            SpeedProfile::Constant(required_positive(t, "run", "speed").map_err(at(path))?)
        }
        (Some(_), true) => {
            return Err(key_error(
                path,
                "run",
                "speed",
                "cannot be combined with speed_table, which replaces it; give one of them",
            ))
        }
        (Some(value), false) => parse_speed_table(t, value, path)?,
    };
    Ok(RunConfig {
        speed,
        length_m,
        sample_rate_hz,
    })
}

fn parse_speed_table(
    t: &toml::Table,
    value: &toml::Value,
    path: &Path,
) -> Result<SpeedProfile, Error> {
    let err = |message: String| key_error(path, "run", "speed_table", message);
    let axis = optional_string(t, "run", "speed_table_axis")
        .map_err(at(path))?
        .ok_or_else(|| {
            key_error(
                path,
                "run",
                "speed_table_axis",
                "is missing: with speed_table, say whether its first column is \"time\" (s) \
                 or \"position\" (m)",
            )
        })?;
    let rows_value = value.as_array().ok_or_else(|| {
        err(format!(
            "must be an array of [time or position, speed] rows, found {}",
            value.type_str()
        ))
    })?;
    if rows_value.is_empty() {
        return Err(err(
            "is empty: give at least one [time or position, speed] row".into(),
        ));
    }
    let mut rows = Vec::with_capacity(rows_value.len());
    for (i, row) in rows_value.iter().enumerate() {
        let pair = row
            .as_array()
            .filter(|a| a.len() == 2)
            .ok_or_else(|| err(format!("row {}: must be a pair of numbers [x, v]", i + 1)))?;
        let number = |v: &toml::Value| match v {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(n) => Some(*n as f64),
            _ => None,
        };
        let (Some(a), Some(v)) = (number(&pair[0]), number(&pair[1])) else {
            return Err(err(format!(
                "row {}: must be a pair of numbers [x, v]",
                i + 1
            )));
        };
        if !(v.is_finite() && v > 0.0) {
            return Err(err(format!(
                "row {}: speed {v} m/s is out of range: speeds must be > 0 and finite (the \
                 train must keep moving)",
                i + 1
            )));
        }
        if !a.is_finite() {
            return Err(err(format!("row {}: {a} is not a finite number", i + 1)));
        }
        if let Some(&(previous, _)) = rows.last() {
            if a <= previous {
                return Err(err(format!(
                    "row {}: {a} does not follow {previous}; the first column must be strictly \
                     increasing",
                    i + 1
                )));
            }
        }
        rows.push((a, v));
    }
    let profile = match axis {
        "time" => SpeedProfile::TimeTable(rows),
        "position" => SpeedProfile::PositionTable(rows),
        other => {
            return Err(key_error(
                path,
                "run",
                "speed_table_axis",
                format!("= \"{other}\" is not allowed: use \"time\" (s) or \"position\" (m)"),
            ))
        }
    };
    // The checks above are the simulator's; this only guards against them drifting apart.
    profile.validate().map_err(|e| err(e.to_string()))?;
    Ok(profile)
}

/// A finite number, or `None` when absent.
fn optional_finite(
    t: &toml::Table,
    table: &str,
    key: &str,
    path: &Path,
) -> Result<Option<f64>, Error> {
    match optional_number(t, table, key).map_err(at(path))? {
        Some(x) if !x.is_finite() => Err(key_error(
            path,
            table,
            key,
            format!("= {x} is out of range: it must be finite"),
        )),
        other => Ok(other),
    }
}

fn optional_bool(
    t: &toml::Table,
    table: &str,
    key: &str,
    path: &Path,
) -> Result<Option<bool>, Error> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
        Some(other) => Err(key_error(
            path,
            table,
            key,
            format!("must be true or false, found {}", other.type_str()),
        )),
    }
}

fn optional_seed(t: &toml::Table, key: &str, path: &Path) -> Result<Option<u64>, Error> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Integer(n)) if *n >= 0 => Ok(Some(*n as u64)),
        Some(toml::Value::Integer(n)) => Err(key_error(
            path,
            "roughness",
            key,
            format!("= {n} is out of range: a seed must be an integer >= 0"),
        )),
        Some(other) => Err(key_error(
            path,
            "roughness",
            key,
            format!("must be an integer >= 0, found {}", other.type_str()),
        )),
    }
}

/// A string key restricted to `allowed`.
fn optional_choice(
    t: &toml::Table,
    table: &str,
    key: &str,
    allowed: &'static [&'static str],
    path: &Path,
) -> Result<Option<&'static str>, Error> {
    match optional_string(t, table, key).map_err(at(path))? {
        None => Ok(None),
        Some(s) => allowed
            .iter()
            .copied()
            .find(|&a| a == s)
            .map(Some)
            .ok_or_else(|| {
                key_error(
                    path,
                    table,
                    key,
                    format!("= \"{s}\" is not allowed: use one of {}", quoted(allowed)),
                )
            }),
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A profile path relative to the simulation file's folder.
fn resolve(path: &Path, file: &str) -> PathBuf {
    let file = Path::new(file);
    if file.is_absolute() {
        file.to_path_buf()
    } else {
        path.parent().unwrap_or(Path::new("")).join(file)
    }
}

/// Fails if any of `keys` is present, because `reason` makes it meaningless.
fn forbid(t: &toml::Table, keys: &[&str], reason: &str, path: &Path) -> Result<(), Error> {
    match keys.iter().find(|k| t.contains_key(**k)) {
        Some(key) => Err(key_error(
            path,
            "roughness",
            key,
            format!("has no effect {reason}; remove it"),
        )),
        None => Ok(()),
    }
}

fn rail_target(name: &'static str) -> Option<NamedSpectrum> {
    let spectrum = match name {
        "iso3095-2013" => iso3095_2013_limit_extended(),
        "cnossos-e" => cnossos_rail(RailClass::E),
        "cnossos-m" => cnossos_rail(RailClass::M),
        _ => return None,
    };
    Some(NamedSpectrum { name, spectrum })
}

fn wheel_target(name: &'static str) -> Option<NamedSpectrum> {
    let class = match name {
        "cast-iron" => WheelClass::CastIron,
        "composite" => WheelClass::Composite,
        "disc" => WheelClass::Disc,
        _ => return None,
    };
    Some(NamedSpectrum {
        name,
        spectrum: cnossos_wheel(class),
    })
}

fn parse_roughness(t: &toml::Table, path: &Path) -> Result<(RailConfig, WheelConfig), Error> {
    check_keys(t, "roughness", ROUGHNESS_KEYS).map_err(at(path))?;

    // `seed` is checked at the end: it also sets the wheel's default seed.
    let rail_synthesis_keys = ["rail_spectrum", "rail_offset_db", "gaussian"];
    let rail_source = match optional_string(t, "roughness", "rail_profile").map_err(at(path))? {
        Some(file) => {
            forbid(
                t,
                &rail_synthesis_keys,
                "with rail_profile (the profile is read, not synthesised)",
                path,
            )?;
            Source::File(resolve(path, file))
        }
        None => {
            let name = optional_choice(t, "roughness", "rail_spectrum", RAIL_SPECTRA, path)?
                .unwrap_or("iso3095-2013");
            match rail_target(name) {
                None => {
                    forbid(
                        t,
                        &rail_synthesis_keys[1..],
                        "with rail_spectrum = \"none\"",
                        path,
                    )?;
                    Source::None
                }
                Some(target) => Source::Synthesised {
                    target,
                    offset_db: optional_finite(t, "roughness", "rail_offset_db", path)?
                        .unwrap_or(0.0),
                    seed: optional_seed(t, "seed", path)?.unwrap_or(DEFAULT_SEED),
                    gaussian: optional_bool(t, "roughness", "gaussian", path)?.unwrap_or(true),
                },
            }
        }
    };
    let rail_seed = optional_seed(t, "seed", path)?.unwrap_or(DEFAULT_SEED);

    let wheel_synthesis_keys = [
        "wheel_spectrum",
        "wheel_offset_db",
        "wheel_seed",
        "wheel_gaussian",
    ];
    let wheel_source = match optional_string(t, "roughness", "wheel_profile").map_err(at(path))? {
        Some(file) => {
            forbid(
                t,
                &wheel_synthesis_keys,
                "with wheel_profile (the profile is read, not synthesised)",
                path,
            )?;
            Source::File(resolve(path, file))
        }
        None => {
            let name = optional_choice(t, "roughness", "wheel_spectrum", WHEEL_SPECTRA, path)?
                .unwrap_or("none");
            match wheel_target(name) {
                None => {
                    forbid(
                        t,
                        &wheel_synthesis_keys[1..],
                        "with wheel_spectrum = \"none\" (the default)",
                        path,
                    )?;
                    Source::None
                }
                Some(target) => Source::Synthesised {
                    target,
                    offset_db: optional_finite(t, "roughness", "wheel_offset_db", path)?
                        .unwrap_or(0.0),
                    // Rail and wheel draws must differ: equal seeds would give equal phases on
                    // lines the two grids share.
                    seed: optional_seed(t, "wheel_seed", path)?
                        .unwrap_or_else(|| rail_seed.wrapping_add(1)),
                    gaussian: optional_bool(t, "roughness", "wheel_gaussian", path)?
                        .unwrap_or(true),
                },
            }
        }
    };

    let seed_used = matches!(rail_source, Source::Synthesised { .. })
        || (matches!(wheel_source, Source::Synthesised { .. }) && !t.contains_key("wheel_seed"));
    if t.contains_key("seed") && !seed_used {
        return Err(key_error(
            path,
            "roughness",
            "seed",
            "has no effect: neither the rail nor the wheel (without wheel_seed) is synthesised; \
             remove it",
        ));
    }

    Ok((
        RailConfig {
            source: rail_source,
            corrugation: parse_corrugation(t, "corrugation", path)?,
        },
        WheelConfig {
            source: wheel_source,
            corrugation: parse_corrugation(t, "wheel_corrugation", path)?,
        },
    ))
}

fn parse_corrugation(t: &toml::Table, key: &str, path: &Path) -> Result<Vec<Corrugation>, Error> {
    let Some(value) = t.get(key) else {
        return Ok(Vec::new());
    };
    let items = value.as_array().ok_or_else(|| {
        key_error(
            path,
            "roughness",
            key,
            format!(
                "must be an array of tables such as [{{ wavelength = 0.04, level_db = 5.0 }}], \
                 found {}",
                value.type_str()
            ),
        )
    })?;
    let mut out = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        // Messages name the entry as `corrugation[1]` (1-based) inside [roughness].
        let entry = format!("roughness.{key}[{}]", i + 1);
        let c = item.as_table().ok_or_else(|| {
            key_error(
                path,
                "roughness",
                key,
                format!(
                    "entry {}: must be a table {{ wavelength = m, level_db = dB }} or \
                     {{ wavelength = m, amplitude = m }}, found {}",
                    i + 1,
                    item.type_str()
                ),
            )
        })?;
        check_keys(c, &entry, CORRUGATION_KEYS).map_err(at(path))?;
        let wavelength_m = required_positive(c, &entry, "wavelength").map_err(at(path))?;
        let level = optional_finite(c, &entry, "level_db", path)?;
        let amplitude = optional_finite(c, &entry, "amplitude", path)?;
        let size = match (level, amplitude) {
            (Some(l), None) => CorrugationSize::LevelDb(l),
            (None, Some(a)) if a >= 0.0 => CorrugationSize::AmplitudeM(a),
            (None, Some(a)) => {
                return Err(key_error(
                    path,
                    &entry,
                    "amplitude",
                    format!("= {a} is out of range: it must be >= 0 m (use phase to invert it)"),
                ))
            }
            (Some(_), Some(_)) => {
                return Err(key_error(
                    path,
                    &entry,
                    "amplitude",
                    "cannot be combined with level_db; give one of them",
                ))
            }
            (None, None) => {
                return Err(key_error(
                    path,
                    &entry,
                    "level_db",
                    "is missing: give level_db (dB re 1 um, one-third-octave band level) or \
                     amplitude (m)",
                ))
            }
        };
        let phase_rad = optional_finite(c, &entry, "phase", path)?.unwrap_or(0.0);
        let from = optional_finite(c, &entry, "from", path)?;
        let to = optional_finite(c, &entry, "to", path)?;
        let stretch_m = match (from, to) {
            (None, None) => None,
            _ if key != "corrugation" => {
                let which = if from.is_some() { "from" } else { "to" };
                return Err(key_error(
                    path,
                    &entry,
                    which,
                    "has no meaning on the wheel, whose corrugation goes all round it;                      remove it (from and to bound rail corrugation to a stretch of track)",
                ));
            }
            (Some(a), Some(b)) if b <= a => {
                return Err(key_error(
                    path,
                    &entry,
                    "to",
                    format!("= {b} m is not beyond from = {a} m: the stretch must run forward"),
                ))
            }
            _ => Some((from, to)),
        };
        out.push(Corrugation {
            wavelength_m,
            size,
            phase_rad,
            stretch_m,
        });
    }
    Ok(out)
}

/// `[contact]`; `static_wheel_load_n` (N, 0 when absent) is the Hertz static load when
/// `static_load` is not given, and must equal it when both are.
fn parse_contact(
    t: &toml::Table,
    static_wheel_load_n: f64,
    path: &Path,
) -> Result<(Contact, Option<f64>), Error> {
    check_keys(t, "contact", CONTACT_KEYS).map_err(at(path))?;
    let model =
        optional_choice(t, "contact", "model", &["linear", "hertz"], path)?.unwrap_or("linear");
    if model == "hertz" {
        if !t.contains_key("static_load") && static_wheel_load_n > 0.0 {
            return Ok((
                Contact::Hertz {
                    static_load_n: static_wheel_load_n,
                },
                None,
            ));
        }
        if t.contains_key("static_load") && static_wheel_load_n > 0.0 {
            let p = required_positive(t, "contact", "static_load").map_err(at(path))?;
            if (p - static_wheel_load_n).abs() > 1e-9 * p {
                return Err(key_error(
                    path,
                    "contact",
                    "static_load",
                    format!(
                        "= {p} N differs from static_wheel_load = {static_wheel_load_n} N in \
                         [vehicle]; give one of them (or the same value)"
                    ),
                ));
            }
        }
        if !t.contains_key("static_load") {
            return Err(key_error(
                path,
                "contact",
                "static_load",
                "is missing: model = \"hertz\" needs the static wheel load in N (here or as \
                 static_wheel_load in [vehicle])",
            ));
        }
        let static_load_n = required_positive(t, "contact", "static_load").map_err(at(path))?;
        Ok((Contact::Hertz { static_load_n }, None))
    } else {
        let unused = if t.contains_key("static_load") {
            Some(required_positive(t, "contact", "static_load").map_err(at(path))?)
        } else {
            None
        };
        Ok((Contact::Linear, unused))
    }
}

fn parse_simulator(t: &toml::Table, path: &Path) -> Result<SimSettings, Error> {
    let keys: Vec<&str> = SIMULATOR_KEYS.iter().map(|(k, _)| *k).collect();
    check_keys(t, "simulator", &keys).map_err(at(path))?;
    let mut s = SimSettings::default();
    for &(key, _) in SIMULATOR_KEYS {
        if key == "substeps" {
            match t.get(key) {
                None => {}
                Some(toml::Value::Integer(n)) if *n >= 1 => {
                    s.substeps = usize::try_from(*n).unwrap_or(usize::MAX);
                }
                Some(toml::Value::Integer(n)) => {
                    return Err(key_error(
                        path,
                        "simulator",
                        key,
                        format!("= {n} is out of range: it must be an integer >= 1"),
                    ))
                }
                Some(other) => {
                    return Err(key_error(
                        path,
                        "simulator",
                        key,
                        format!("must be an integer >= 1, found {}", other.type_str()),
                    ))
                }
            }
            continue;
        }
        let Some(x) = optional_number(t, "simulator", key).map_err(at(path))? else {
            continue;
        };
        let field = match key {
            "contact_element" => &mut s.contact_element_m,
            "element_growth" => &mut s.element_growth,
            "max_element" => &mut s.max_element_m,
            "half_length" => &mut s.half_length_m,
            "absorber_length" => &mut s.absorber_length_m,
            "absorber_damping" => &mut s.absorber_damping,
            "speed_tolerance" => &mut s.speed_tolerance,
            _ => unreachable!("every [simulator] key of SIMULATOR_KEYS is handled"),
        };
        *field = x;
    }
    s.validate().map_err(|e| match e {
        railrough_dynamics::DynamicsError::InvalidSetting {
            name,
            value,
            allowed,
        } => {
            let key = file_key(name);
            let mut allowed = allowed.to_string();
            for &(k, f) in SIMULATOR_KEYS {
                allowed = allowed.replace(f, k);
            }
            key_error(
                path,
                "simulator",
                key,
                format!("= {value} is out of range: it {allowed}"),
            )
        }
        other => anyhow!("{}: [simulator]: {other}", path.display()),
    })?;
    Ok(s)
}

/// `[simulator]` of the discrete and two-layer tracks (the fixed-frame simulator).
fn parse_track_simulator(
    t: &toml::Table,
    model_name: &str,
    path: &Path,
) -> Result<TrackSimSettings, Error> {
    let keys: Vec<&str> = TRACK_SIMULATOR_KEYS.iter().map(|(k, _)| *k).collect();
    if let Some(&(key, _)) = SIMULATOR_KEYS
        .iter()
        .find(|(k, _)| t.contains_key(*k) && !keys.contains(k))
    {
        return Err(key_error(
            path,
            "simulator",
            key,
            format!(
                "applies to the moving-element simulator of the euler-winkler track; the \
                 {model_name} track takes {}",
                quoted(&keys)
            ),
        ));
    }
    check_keys(t, "simulator", &keys).map_err(at(path))?;
    let mut s = TrackSimSettings::default();
    match t.get("substeps") {
        None => {}
        Some(toml::Value::Integer(n)) if *n >= 1 => {
            s.substeps = usize::try_from(*n).unwrap_or(usize::MAX);
        }
        Some(other) => {
            return Err(key_error(
                path,
                "simulator",
                "substeps",
                format!("must be an integer >= 1, found {other}"),
            ))
        }
    }
    if let Some(b) = optional_bool(t, "simulator", "element_flexibility", path)? {
        s.element_flexibility = b;
    }
    for (key, field) in [
        ("element", &mut s.element_m),
        ("half_length", &mut s.half_length_m),
        ("absorber_length", &mut s.absorber_length_m),
        ("absorber_damping", &mut s.absorber_damping),
    ] {
        if let Some(x) = optional_number(t, "simulator", key).map_err(at(path))? {
            *field = x;
        }
    }
    s.validate().map_err(|e| match e {
        railrough_dynamics::DynamicsError::InvalidSetting {
            name,
            value,
            allowed,
        } => {
            let key = TRACK_SIMULATOR_KEYS
                .iter()
                .find(|(_, f)| *f == name)
                .map_or("(unknown)", |(k, _)| k);
            let mut allowed = allowed.to_string();
            for &(k, f) in TRACK_SIMULATOR_KEYS {
                allowed = allowed.replace(f, k);
            }
            key_error(
                path,
                "simulator",
                key,
                format!("= {value} is out of range: it {allowed}"),
            )
        }
        other => anyhow!("{}: [simulator]: {other}", path.display()),
    })?;
    Ok(s)
}

/// The `[simulator]` key that sets a [`SimSettings`] field.
fn file_key(field: &str) -> &'static str {
    SIMULATOR_KEYS
        .iter()
        .find(|(_, f)| *f == field)
        .map_or("(unknown)", |(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = 1000.0\n\
        suspension_stiffness = 1.4e6\nsuspension_damping = 30e3\nwheel_diameter = 1.1\n\
        [track]\ncontact_stiffness = 1.35e9\nrail_mass = 56.0\nrail_bending_stiffness = 4.86e6\n\
        foundation_stiffness = 77e6\nfoundation_damping = 32.8e3\n";

    fn parse_text(extra: &str) -> Result<SimConfig, Error> {
        let text = format!("{MODEL}{extra}");
        let table: toml::Table = text.parse().expect("valid TOML");
        parse(&table, Path::new("dir/sim.toml"))
    }

    fn message(extra: &str) -> String {
        format!("{:#}", parse_text(extra).expect_err("an error"))
    }

    #[test]
    fn minimal_file_takes_the_defaults() {
        let c = parse_text("[run]\nspeed = 20\nlength = 67.0\nsample_rate = 25600\n").unwrap();
        assert_eq!(c.run.speed, SpeedProfile::Constant(20.0));
        assert!(matches!(c.contact, Contact::Linear));
        assert_eq!(c.settings, SimSettings::default());
        match &c.rail.source {
            Source::Synthesised {
                target,
                offset_db,
                seed,
                gaussian,
            } => {
                assert_eq!(target.name, "iso3095-2013");
                assert_eq!(target.spectrum, iso3095_2013_limit_extended());
                assert!(offset_db.abs() < f64::MIN_POSITIVE);
                assert_eq!(*seed, DEFAULT_SEED);
                assert!(*gaussian);
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(c.wheel.source, Source::None));
        assert!(c.rail.corrugation.is_empty());
    }

    #[test]
    fn corrugation_stretch_is_read_with_either_end_open() {
        let c = parse_text(
            "[run]\nspeed = 20\nlength = 67.0\nsample_rate = 25600\n[roughness]\n\
             corrugation = [{ wavelength = 0.05, level_db = 8, from = 10, to = 30.5 }, \
             { wavelength = 0.04, level_db = 2, from = 12 }, { wavelength = 0.2, level_db = 2 }]\n",
        )
        .unwrap();
        let stretches: Vec<_> = c.rail.corrugation.iter().map(|c| c.stretch_m).collect();
        assert_eq!(
            stretches,
            [
                Some((Some(10.0), Some(30.5))),
                Some((Some(12.0), None)),
                None
            ]
        );
    }

    #[test]
    fn full_file_is_read() {
        let c = parse_text(
            "[run]\nlength = 10\nsample_rate = 25600\nspeed_table = [[0, 15.0], [2, 25]]\n\
             speed_table_axis = \"position\"\n\
             [roughness]\nrail_profile = \"rail.csv\"\n\
             corrugation = [{ wavelength = 0.04, level_db = 5.0 }, { wavelength = 0.2, amplitude = 1e-5, phase = 1.0 }]\n\
             wheel_spectrum = \"disc\"\nwheel_offset_db = 3\nwheel_gaussian = false\n\
             [contact]\nmodel = \"hertz\"\nstatic_load = 5e4\n\
             [simulator]\nsubsteps = 3\nhalf_length = 15.0\n",
        )
        .unwrap();
        assert_eq!(
            c.run.speed,
            SpeedProfile::PositionTable(vec![(0.0, 15.0), (2.0, 25.0)])
        );
        match &c.rail.source {
            Source::File(p) => assert_eq!(p, &Path::new("dir").join("rail.csv")),
            other => panic!("{other:?}"),
        }
        assert_eq!(c.rail.corrugation.len(), 2);
        assert!(matches!(
            c.rail.corrugation[1].size,
            CorrugationSize::AmplitudeM(a) if (a - 1e-5).abs() < 1e-20
        ));
        match &c.wheel.source {
            Source::Synthesised {
                target,
                seed,
                gaussian,
                ..
            } => {
                assert_eq!(target.name, "disc");
                assert_eq!(*seed, DEFAULT_SEED + 1);
                assert!(!gaussian);
            }
            other => panic!("{other:?}"),
        }
        assert!(
            matches!(c.contact, Contact::Hertz { static_load_n } if (static_load_n - 5e4).abs() < 1e-9)
        );
        assert_eq!(c.settings.substeps, 3);
        assert!((c.settings.half_length_m - 15.0).abs() < 1e-12);
    }

    #[test]
    fn seed_sets_the_wheel_default_even_without_rail_synthesis() {
        let c = parse_text(
            "[run]\nspeed = 20\nlength = 10\nsample_rate = 25600\n[roughness]\n\
             rail_spectrum = \"none\"\nseed = 41\nwheel_spectrum = \"composite\"\n",
        )
        .unwrap();
        assert!(matches!(
            c.wheel.source,
            Source::Synthesised { seed: 42, .. }
        ));
    }

    const DISCRETE: &str = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = 1000.0\n\
        suspension_stiffness = 1.4e6\nsuspension_damping = 30e3\nwheel_diameter = 1.1\n\
        static_wheel_load = 7e4\n\
        [track]\nmodel = \"discrete\"\ncontact_stiffness = 1.35e9\nrail_mass = 60.2\n\
        rail_bending_stiffness = 6.42e6\nsleeper_spacing = 0.6\npad_stiffness = 3e8\n\
        pad_damping = 3e4\nsleeper_mass = 140\nballast_stiffness = 6e7\n\
        ballast_damping = 5e4\n[run]\nspeed = 20\nlength = 10\nsample_rate = 25600\n";

    fn parse_discrete(extra: &str) -> Result<SimConfig, Error> {
        let table: toml::Table = format!("{DISCRETE}{extra}").parse().expect("valid TOML");
        parse(&table, Path::new("dir/sim.toml"))
    }

    #[test]
    fn discrete_track_takes_the_fixed_frame_simulator_and_the_static_wheel_load() {
        let c = parse_discrete("").unwrap();
        assert!(c.uses_track_simulator());
        assert!((c.static_wheel_load_n - 7e4).abs() < 1e-9);
        assert_eq!(c.track_settings, TrackSimSettings::default());
        assert!(matches!(c.contact, Contact::Linear));
        let c = parse_discrete(
            "[simulator]\nelement = 0.1\nhalf_length = 9\nsubsteps = 3\n\
             element_flexibility = false\n",
        )
        .unwrap();
        assert!((c.track_settings.element_m - 0.1).abs() < 1e-15);
        assert!((c.track_settings.half_length_m - 9.0).abs() < 1e-15);
        assert_eq!(c.track_settings.substeps, 3);
        assert!(!c.track_settings.element_flexibility);
        // Hertz takes the static wheel load when [contact] has none.
        let c = parse_discrete("[contact]\nmodel = \"hertz\"\n").unwrap();
        assert!(
            matches!(c.contact, Contact::Hertz { static_load_n } if (static_load_n - 7e4).abs() < 1e-9)
        );
        // The Euler-Winkler track keeps the moving-element simulator; the load is read.
        let c = parse_text("[run]\nspeed = 20\nlength = 10\nsample_rate = 25600\n").unwrap();
        assert!(!c.uses_track_simulator());
        assert!(c.static_wheel_load_n.abs() < f64::MIN_POSITIVE);
    }

    #[test]
    fn discrete_track_errors_name_the_key() {
        let cases: &[(&str, &str)] = &[
            ("[simulator]\ncontact_element = 0.05\n", "`contact_element`"),
            ("[simulator]\nspeed_tolerance = 0.1\n", "`speed_tolerance`"),
            ("[simulator]\nelement = -0.1\n", "`element`"),
            ("[simulator]\nsubsteps = 0\n", "`substeps`"),
            (
                "[simulator]\nelement_flexibility = 1\n",
                "`element_flexibility`",
            ),
            ("[simulator]\nabsorber_length = 50\n", "`absorber_length`"),
            ("[simulator]\nmesh = 1\n", "`mesh`"),
            (
                "[contact]\nmodel = \"hertz\"\nstatic_load = 5e4\n",
                "`static_load`",
            ),
        ];
        for (text, needle) in cases {
            let m = format!("{:#}", parse_discrete(text).expect_err("an error"));
            assert!(m.contains(needle), "{text}: {m}");
            assert!(m.starts_with("dir/sim.toml"), "{m}");
        }
        let bad = DISCRETE.replace("static_wheel_load = 7e4", "static_wheel_load = -7e4");
        let table: toml::Table = bad.parse().expect("valid TOML");
        let m = format!(
            "{:#}",
            parse(&table, Path::new("dir/sim.toml")).expect_err("error")
        );
        assert!(m.contains("static_wheel_load"), "{m}");
    }

    #[test]
    fn errors_name_the_key() {
        let run = "[run]\nspeed = 20\nlength = 10\nsample_rate = 25600\n";
        let cases: &[(&str, &str)] = &[
            ("[run]\nspeed = 20\nlength = 10\n", "`sample_rate`"),
            ("[run]\nspeed = 20\nlength = 10\nsample_rate = 25600\nspeeed = 3\n", "`speeed`"),
            ("[run]\nspeed = -20\nlength = 10\nsample_rate = 25600\n", "`speed`"),
            ("[run]\nspeed = 20\nlength = 10\nsample_rate = 25600\nspeed_table = [[0, 20]]\nspeed_table_axis = \"time\"\n", "`speed`"),
            ("[run]\nlength = 10\nsample_rate = 25600\nspeed_table = [[0, 20]]\n", "`speed_table_axis`"),
            ("[run]\nlength = 10\nsample_rate = 25600\nspeed_table = [[0, 20], [0, 30]]\nspeed_table_axis = \"time\"\n", "row 2"),
            ("[run]\nlength = 10\nsample_rate = 25600\nspeed_table = [[0, 20], [1, 0]]\nspeed_table_axis = \"time\"\n", "row 2: speed 0"),
            ("[run]\nlength = 10\nsample_rate = 25600\nspeed_table = [[0, 20]]\nspeed_table_axis = \"distance\"\n", "`speed_table_axis`"),
            ("", "[run]"),
        ];
        for (text, needle) in cases {
            let m = message(text);
            assert!(m.contains(needle), "{text}: {m}");
            assert!(m.starts_with("dir/sim.toml: "), "{m}");
        }
        let cases: &[(&str, &str)] = &[
            ("[roughness]\nrail_spectrum = \"iso\"\n", "`rail_spectrum`"),
            ("[roughness]\nrail_profile = \"r.csv\"\nseed = 3\n", "`seed`"),
            ("[roughness]\nrail_profile = \"r.csv\"\ngaussian = true\n", "`gaussian`"),
            ("[roughness]\nrail_spectrum = \"none\"\nseed = 3\nwheel_spectrum = \"disc\"\nwheel_seed = 1\n", "`seed`"),
            ("[roughness]\nrail_spectrum = \"none\"\nrail_offset_db = 3\n", "`rail_offset_db`"),
            ("[roughness]\nseed = -1\n", "`seed`"),
            ("[roughness]\nseed = 1.5\n", "`seed`"),
            ("[roughness]\ngaussian = 1\n", "`gaussian`"),
            ("[roughness]\nwheel_offset_db = 3\n", "`wheel_offset_db`"),
            ("[roughness]\nwheel_spectrum = \"steel\"\n", "`wheel_spectrum`"),
            ("[roughness]\ncorrugation = [{ wavelength = 0.04 }]\n", "`level_db`"),
            ("[roughness]\ncorrugation = [{ wavelength = 0.04, level_db = 1, amplitude = 1e-6 }]\n", "`amplitude`"),
            ("[roughness]\ncorrugation = [{ wavelength = -0.04, level_db = 1 }]\n", "`wavelength`"),
            ("[roughness]\ncorrugation = [{ wavelength = 0.04, level = 1 }]\n", "`level`"),
            ("[roughness]\ncorrugation = 3\n", "`corrugation`"),
            ("[roughness]\ncorrugation = [{ wavelength = 0.05, level_db = 1, from = 20, to = 10 }]\n", "`to`"),
            ("[roughness]\ncorrugation = [{ wavelength = 0.05, level_db = 1, from = 5, to = 5 }]\n", "`to`"),
            ("[roughness]\ncorrugation = [{ wavelength = 0.05, level_db = 1, from = \"a\" }]\n", "`from`"),
            ("[roughness]\nwheel_corrugation = [{ wavelength = 0.05, level_db = 1, from = 1 }]\n", "`from`"),
            ("[contact]\nmodel = \"hertz\"\n", "`static_load`"),
            ("[contact]\nmodel = \"hertz\"\nstatic_load = -1\n", "`static_load`"),
            ("[contact]\nmodel = \"spring\"\n", "`model`"),
            ("[simulator]\nsubsteps = 0\n", "`substeps`"),
            ("[simulator]\nsubsteps = 2.0\n", "`substeps`"),
            ("[simulator]\nmax_element = 0.01\n", "`max_element`"),
            ("[simulator]\nmesh = 1\n", "`mesh`"),
            ("[extra]\nx = 1\n", "[extra]"),
        ];
        for (text, needle) in cases {
            let m = message(&format!("{run}{text}"));
            assert!(m.contains(needle), "{text}: {m}");
        }
        // The message names the [simulator] key, not the library's field name.
        let m = message(&format!("{run}[simulator]\nmax_element = 0.01\n"));
        assert!(m.contains(">= contact_element") && !m.contains("_m"), "{m}");
    }
}
