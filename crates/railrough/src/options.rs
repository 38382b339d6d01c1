//! The settings of each job: one field per analysis option of the command, named as its
//! long option in snake_case, with the same units, defaults and allowed ranges.
//!
//! They deserialise from plain values (JSON, TOML, Python keyword arguments): numbers,
//! booleans, paths as strings and enums in their command-line spelling
//! (`roughness_bands = "steps"`); an unknown field is an error naming it. Every job checks
//! its options first ([`DeriveOptions::validate`] and the others), so a value the command
//! line would refuse never reaches the computation.

use crate::error::{Error, Message};
use railrough_fit::{BandTerm, MAX_ROUGHNESS_ORDER};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Options of [`crate::derive`] and [`crate::derive_file`] (`railrough derive`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeriveOptions {
    /// Constant train speed, m/s, for a recording with neither positions nor speeds.
    pub speed: Option<f64>,
    /// Start of the first section, m of track position (default: the first sample's).
    pub start: Option<f64>,
    /// Segment length, m (default 4); wavelengths up to a quarter of it are reported.
    pub segment_length: f64,
    /// Segments per section (default 30, at least 1).
    pub segments: u32,
    /// Overlap of consecutive segments as a fraction of the segment length, in [0, 0.95)
    /// (default 0.5).
    pub overlap: f64,
    /// Track foundation per section from an identification report (the JSON of
    /// [`crate::IdentifyReport`], or a bare array of its sections): each section uses the
    /// trustworthy identified stretch overlapping it most, the model's foundation where
    /// there is none.
    pub track: Option<PathBuf>,
    /// Wheel roughness spectrum (the JSON `railrough separate --wheel-out` writes, band
    /// levels in dB re 1 um) to energy-subtract from every section's band levels.
    pub wheel_spectrum: Option<PathBuf>,
    /// Include each section's narrowband roughness PSD (before any wheel subtraction).
    pub narrowband: bool,
    /// Divide each periodogram line by |H|^2 at the line itself (the paper's Eq. (1)
    /// literally) instead of |H|^2 averaged under the Hann window's spectral kernel.
    pub point_h: bool,
    /// Name of the recording's time column (s) (default `time_s`).
    pub time_column: Option<String>,
    /// Name of the acceleration column (m/s^2), `NAME` or `LABEL=NAME` (default
    /// `accel_mps2`).
    pub accel_column: Option<String>,
    /// Name of the position column (m) (default `position_m`, used when present).
    pub position_column: Option<String>,
    /// Name of the speed column (m/s) (default `speed_mps`, used when present).
    pub speed_column: Option<String>,
    /// CSV field delimiter: `"comma"`, `"semicolon"`, `"tab"` or `"pipe"` (default: the
    /// one the header line uses).
    pub delimiter: Option<String>,
}

impl Default for DeriveOptions {
    fn default() -> Self {
        DeriveOptions {
            speed: None,
            start: None,
            segment_length: 4.0,
            segments: 30,
            overlap: 0.5,
            track: None,
            wheel_spectrum: None,
            narrowband: false,
            point_h: false,
            time_column: None,
            accel_column: None,
            position_column: None,
            speed_column: None,
            delimiter: None,
        }
    }
}

/// Options of [`crate::identify`] and [`crate::identify_file`] (`railrough identify`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdentifyOptions {
    /// Constant train speed, m/s, for a recording with neither positions nor speeds.
    pub speed: Option<f64>,
    /// Start of the first section, m (default: the first sample's position).
    pub start: Option<f64>,
    /// Segment length, m (default 8): the line spacing is the speed divided by it.
    pub segment_length: f64,
    /// Segments per section (default 30, at least 1).
    pub segments: u32,
    /// Overlap of consecutive segments, a fraction in [0, 0.95) (default 0.5).
    pub overlap: f64,
    /// Fit one roughness model only: a polynomial in ln f of this order (0 to 3). Without
    /// it, the family of roughness models and windows is fitted and weighted.
    pub roughness_order: Option<u8>,
    /// How the band structure of the roughness enters the fit: `"steps"` (default),
    /// `"none"` or `"offsets"`.
    pub roughness_bands: BandTerm,
    /// Lower edge of a fixed fit window, Hz (with `fmax`).
    pub fmin: Option<f64>,
    /// Upper edge of a fixed fit window, Hz (with `fmin`).
    pub fmax: Option<f64>,
    /// Name of the recording's time column (s) (default `time_s`).
    pub time_column: Option<String>,
    /// Name of the acceleration column (m/s^2), `NAME` or `LABEL=NAME` (default
    /// `accel_mps2`).
    pub accel_column: Option<String>,
    /// Name of the position column (m) (default `position_m`, used when present).
    pub position_column: Option<String>,
    /// Name of the speed column (m/s) (default `speed_mps`, used when present).
    pub speed_column: Option<String>,
    /// CSV field delimiter: `"comma"`, `"semicolon"`, `"tab"` or `"pipe"` (default: the
    /// one the header line uses).
    pub delimiter: Option<String>,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            speed: None,
            start: None,
            segment_length: 8.0,
            segments: 30,
            overlap: 0.5,
            roughness_order: None,
            roughness_bands: BandTerm::Steps,
            fmin: None,
            fmax: None,
            time_column: None,
            accel_column: None,
            position_column: None,
            speed_column: None,
            delimiter: None,
        }
    }
}

/// Options of [`crate::separate`] and [`crate::separate_file`] (`railrough separate`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SeparateOptions {
    /// Constant train speed, m/s, for a recording with neither positions nor speeds.
    pub speed: Option<f64>,
    /// Start of the first section, m (default: the first sample's position).
    pub start: Option<f64>,
    /// Whole wheel revolutions averaged per section (default 18, at least 2).
    pub revolutions: u32,
    /// Nominal wheel diameter, m (default: the model's `wheel_diameter`).
    pub wheel_diameter: Option<f64>,
    /// Use the nominal circumference as it is, without estimating it from the recording.
    pub no_estimate_circumference: bool,
    /// Half-width of the circumference search, percent of the nominal circumference, in
    /// (0, 5] (default 0.5).
    pub circumference_search: f64,
    /// Report the band levels without the correction for the comb filter's 1/N leak.
    pub no_leak_correction: bool,
    /// Segment length of the spectra, m (default 4).
    pub segment_length: f64,
    /// Segments per section for the spectra (default 30, at least 1).
    pub segments: u32,
    /// Include the narrowband roughness PSDs (rail, wheel, combined, PSD-subtraction rail).
    pub narrowband: bool,
    /// Name of the recording's time column (s) (default `time_s`).
    pub time_column: Option<String>,
    /// Name of the acceleration column (m/s^2), `NAME` or `LABEL=NAME` (default
    /// `accel_mps2`).
    pub accel_column: Option<String>,
    /// Name of the position column (m) (default `position_m`, used when present).
    pub position_column: Option<String>,
    /// Name of the speed column (m/s) (default `speed_mps`, used when present).
    pub speed_column: Option<String>,
    /// CSV field delimiter: `"comma"`, `"semicolon"`, `"tab"` or `"pipe"` (default: the
    /// one the header line uses).
    pub delimiter: Option<String>,
}

impl Default for SeparateOptions {
    fn default() -> Self {
        SeparateOptions {
            speed: None,
            start: None,
            revolutions: 18,
            wheel_diameter: None,
            no_estimate_circumference: false,
            circumference_search: 0.5,
            no_leak_correction: false,
            segment_length: 4.0,
            segments: 30,
            narrowband: false,
            time_column: None,
            accel_column: None,
            position_column: None,
            speed_column: None,
            delimiter: None,
        }
    }
}

/// An error naming `option` = `value` and what is allowed.
fn not_allowed(option: &'static str, value: impl std::fmt::Display, allowed: &str) -> Error {
    Error::invalid(
        Message::default()
            .option(option)
            .and(format!(" = {value} is not allowed: {allowed}")),
    )
}

fn positive(option: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(not_allowed(
            option,
            v,
            "the value must be finite and greater than 0",
        ))
    }
}

fn finite(option: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(not_allowed(option, v, "the value must be finite"))
    }
}

/// The options every analysis shares: speed, start, segment length, segments, overlap.
fn check_common(
    speed: Option<f64>,
    start: Option<f64>,
    segment_length: f64,
    segments: u32,
    overlap: Option<f64>,
) -> Result<(), Error> {
    if let Some(v) = speed {
        positive("speed", v)?;
    }
    if let Some(a) = start {
        finite("start", a)?;
    }
    positive("segment_length", segment_length)?;
    if !(1..=1_000_000).contains(&segments) {
        return Err(not_allowed(
            "segments",
            segments,
            "the count must be at least 1 and at most 1000000",
        ));
    }
    if let Some(o) = overlap {
        if !(0.0..0.95).contains(&o) {
            return Err(not_allowed(
                "overlap",
                o,
                "the overlap is a fraction in [0, 0.95), e.g. 0.5 for 50 %",
            ));
        }
    }
    Ok(())
}

impl DeriveOptions {
    /// Checks every option against the range the command line allows.
    pub fn validate(&self) -> Result<(), Error> {
        check_common(
            self.speed,
            self.start,
            self.segment_length,
            self.segments,
            Some(self.overlap),
        )
    }
}

impl IdentifyOptions {
    /// Checks every option against the range the command line allows, and that `fmin` and
    /// `fmax` come together with `fmin < fmax`.
    pub fn validate(&self) -> Result<(), Error> {
        check_common(
            self.speed,
            self.start,
            self.segment_length,
            self.segments,
            Some(self.overlap),
        )?;
        if let Some(order) = self.roughness_order {
            if usize::from(order) > MAX_ROUGHNESS_ORDER {
                return Err(not_allowed(
                    "roughness_order",
                    order,
                    &format!("the order is a count from 0 to {MAX_ROUGHNESS_ORDER}"),
                ));
            }
        }
        for (name, v) in [("fmin", self.fmin), ("fmax", self.fmax)] {
            if let Some(v) = v {
                positive(name, v)?;
            }
        }
        match (self.fmin, self.fmax) {
            (Some(low), Some(high)) if low >= high => Err(Error::invalid(
                Message::default()
                    .option("fmin")
                    .and(format!(" {low} Hz must be below "))
                    .option("fmax")
                    .and(format!(" {high} Hz")),
            )),
            (Some(_), None) | (None, Some(_)) => Err(Error::invalid(
                Message::default()
                    .option("fmin")
                    .and(" and ")
                    .option("fmax")
                    .and(" fix the fit window together: give both or neither"),
            )),
            _ => Ok(()),
        }
    }
}

impl SeparateOptions {
    /// Checks every option against the range the command line allows.
    pub fn validate(&self) -> Result<(), Error> {
        check_common(
            self.speed,
            self.start,
            self.segment_length,
            self.segments,
            None,
        )?;
        if !(2..=100_000).contains(&self.revolutions) {
            return Err(not_allowed(
                "revolutions",
                self.revolutions,
                "the count of whole revolutions must be at least 2 and at most 100000",
            ));
        }
        if let Some(d) = self.wheel_diameter {
            positive("wheel_diameter", d)?;
        }
        let c = self.circumference_search;
        if !(c > 0.0 && c <= 5.0) {
            return Err(not_allowed(
                "circumference_search",
                c,
                "the search half-width is a percentage in (0, 5], e.g. 0.5",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_command_lines() {
        let d = DeriveOptions::default();
        assert_eq!((d.segments, d.narrowband, d.point_h), (30, false, false));
        assert!((d.segment_length - 4.0).abs() < 1e-15 && (d.overlap - 0.5).abs() < 1e-15);
        let i = IdentifyOptions::default();
        assert!((i.segment_length - 8.0).abs() < 1e-15);
        assert_eq!(i.roughness_bands, BandTerm::Steps);
        let s = SeparateOptions::default();
        assert_eq!(s.revolutions, 18);
        assert!((s.circumference_search - 0.5).abs() < 1e-15);
        for e in [d.validate(), i.validate(), s.validate()] {
            assert!(e.is_ok());
        }
    }

    #[test]
    fn options_read_from_plain_values_and_refuse_unknown_ones() {
        let o: IdentifyOptions = serde_json::from_str(
            r#"{"segment_length": 4, "roughness_bands": "none", "fmin": 30, "fmax": 300}"#,
        )
        .unwrap();
        assert_eq!(o.roughness_bands, BandTerm::None);
        assert!(o.validate().is_ok());
        let e = serde_json::from_str::<DeriveOptions>(r#"{"segment_lenght": 4}"#).unwrap_err();
        assert!(e.to_string().contains("segment_lenght"), "{e}");
        let o: DeriveOptions = serde_json::from_str(r#"{"track": "id.json", "start": 5}"#).unwrap();
        assert_eq!(o.track.as_deref(), Some(std::path::Path::new("id.json")));
    }

    #[test]
    fn out_of_range_options_are_input_errors_naming_the_option() {
        let cases: Vec<(Error, &str)> = vec![
            (
                DeriveOptions {
                    segment_length: -1.0,
                    ..DeriveOptions::default()
                }
                .validate()
                .unwrap_err(),
                "segment_length = -1",
            ),
            (
                DeriveOptions {
                    segments: 0,
                    ..DeriveOptions::default()
                }
                .validate()
                .unwrap_err(),
                "segments = 0",
            ),
            (
                DeriveOptions {
                    overlap: 0.95,
                    ..DeriveOptions::default()
                }
                .validate()
                .unwrap_err(),
                "overlap = 0.95",
            ),
            (
                DeriveOptions {
                    speed: Some(f64::NAN),
                    ..DeriveOptions::default()
                }
                .validate()
                .unwrap_err(),
                "speed = NaN",
            ),
            (
                IdentifyOptions {
                    fmin: Some(50.0),
                    fmax: Some(40.0),
                    ..IdentifyOptions::default()
                }
                .validate()
                .unwrap_err(),
                "fmin 50 Hz must be below fmax 40 Hz",
            ),
            (
                IdentifyOptions {
                    fmin: Some(50.0),
                    ..IdentifyOptions::default()
                }
                .validate()
                .unwrap_err(),
                "give both or neither",
            ),
            (
                IdentifyOptions {
                    roughness_order: Some(4),
                    ..IdentifyOptions::default()
                }
                .validate()
                .unwrap_err(),
                "roughness_order = 4",
            ),
            (
                SeparateOptions {
                    revolutions: 1,
                    ..SeparateOptions::default()
                }
                .validate()
                .unwrap_err(),
                "revolutions = 1",
            ),
            (
                SeparateOptions {
                    circumference_search: 0.0,
                    ..SeparateOptions::default()
                }
                .validate()
                .unwrap_err(),
                "circumference_search = 0",
            ),
        ];
        for (e, expected) in cases {
            assert!(e.is_input(), "{e}");
            assert!(e.to_string().contains(expected), "{e} lacks {expected}");
        }
    }
}

/// The recording's column names and delimiter as the options name them.
pub(crate) struct ColumnOptions<'a> {
    pub(crate) time: &'a Option<String>,
    pub(crate) accel: &'a Option<String>,
    pub(crate) position: &'a Option<String>,
    pub(crate) speed: &'a Option<String>,
    pub(crate) delimiter: &'a Option<String>,
}

macro_rules! column_options {
    ($($t:ty),*) => {$(
        impl $t {
            pub(crate) fn columns(&self) -> ColumnOptions<'_> {
                ColumnOptions {
                    time: &self.time_column,
                    accel: &self.accel_column,
                    position: &self.position_column,
                    speed: &self.speed_column,
                    delimiter: &self.delimiter,
                }
            }
        }
    )*};
}
column_options!(DeriveOptions, IdentifyOptions, SeparateOptions);

/// A `[columns]` table: which columns of a recording hold what, and its delimiter, for a
/// logger's or pandas' files, kept beside the model file instead of repeated as options.
///
/// ```toml
/// [columns]
/// time = "t"                              # s
/// accel = ["left=acc_l", "right=acc_r"]   # m/s^2; one name, or a list of channels
/// position = "x"                          # m
/// # speed = "v"                           # m/s
/// delimiter = "semicolon"                 # comma, semicolon, tab or pipe
/// ```
///
/// Every key is optional; an option given on the command line wins over the table.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColumnsTable {
    /// The time column (s).
    pub time: Option<String>,
    /// The acceleration channels (m/s^2), each `COLUMN` or `LABEL=COLUMN`.
    #[serde(deserialize_with = "one_or_many")]
    pub accel: Vec<String>,
    /// The position column (m).
    pub position: Option<String>,
    /// The speed column (m/s).
    pub speed: Option<String>,
    /// The field delimiter: `comma`, `semicolon`, `tab` or `pipe`.
    pub delimiter: Option<String>,
}

/// A string or a list of strings.
fn one_or_many<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }
    Ok(match OneOrMany::deserialize(d)? {
        OneOrMany::One(s) => vec![s],
        OneOrMany::Many(v) => v,
    })
}

impl ColumnsTable {
    /// The `[columns]` table of the TOML text `text` (other tables are ignored, so a model
    /// or simulation file can hold it); no table: every column by its standard name.
    pub fn from_toml_str(text: &str) -> Result<ColumnsTable, Error> {
        #[derive(Deserialize)]
        struct File {
            #[serde(default)]
            columns: Option<toml::Value>,
        }
        let file: File = toml::from_str(text)
            .map_err(|e| Error::invalid_text(format!("not a TOML file: {}", e.message())))?;
        match file.columns {
            None => Ok(ColumnsTable::default()),
            Some(v) => v.try_into().map_err(|e: toml::de::Error| {
                Error::invalid_text(format!("[columns]: {}", e.message()))
            }),
        }
    }

    /// [`ColumnsTable::from_toml_str`] of a file.
    pub fn from_file(path: &std::path::Path) -> Result<ColumnsTable, Error> {
        let text = std::fs::read_to_string(path).map_err(|cause| Error::System {
            context: Message::text(format!("cannot read {}", path.display())),
            cause,
        })?;
        ColumnsTable::from_toml_str(&text).map_err(|e| e.in_context(&path.display().to_string()))
    }
}

#[cfg(test)]
mod columns_table_tests {
    use super::*;

    #[test]
    fn a_columns_table_reads_one_channel_or_several_and_refuses_unknown_keys() {
        let t = ColumnsTable::from_toml_str(
            "[vehicle]\nwheel_mass = 600.0\n[columns]\ntime = \"t\"\naccel = \"acc\"\n",
        )
        .unwrap();
        assert_eq!(t.time.as_deref(), Some("t"));
        assert_eq!(t.accel, vec!["acc".to_string()]);
        let t = ColumnsTable::from_toml_str(
            "[columns]\naccel = [\"left=acc_l\", \"right=acc_r\"]\ndelimiter = \"semicolon\"\n",
        )
        .unwrap();
        assert_eq!(t.accel.len(), 2);
        assert_eq!(t.delimiter.as_deref(), Some("semicolon"));
        assert_eq!(
            ColumnsTable::from_toml_str("").unwrap(),
            ColumnsTable::default()
        );
        let e = ColumnsTable::from_toml_str("[columns]\nacel = \"a\"\n").unwrap_err();
        assert!(e.is_input() && e.to_string().contains("acel"), "{e}");
    }
}
