//! Readers and writers for railrough's files: the model file (TOML), recordings (CSV, whole
//! or streamed in chunks), roughness profiles (CSV). No numerics beyond what validation
//! needs.
//!
//! The formats are those of the README's "File formats" section. Units are SI throughout: seconds,
//! metres, m/s, m/s^2, kg, N/m; sample rates are in Hz.
//!
//! ```
//! use railrough_io::{parse_model, read_recording_from_reader, ReadOptions, PositionSource};
//!
//! let model = parse_model(
//!     "[vehicle]\nwheel_mass = 600\nbogie_mass = 1000.0\nsuspension_stiffness = 1.4e6\n\
//!      suspension_damping = 30e3\nwheel_diameter = 1.1\n\
//!      [track]\ncontact_stiffness = 1.35e9\nrail_mass = 56.0\nrail_bending_stiffness = 4.86e6\n\
//!      foundation_stiffness = 77e6\nfoundation_damping = 32.8e3\n",
//! )?;
//! assert!((model.vehicle.m_w - 600.0).abs() < 1e-12);
//!
//! let csv = "time_s,speed_mps,accel_mps2\n0.0,20,0.1\n0.5,20,0.2\n1.0,20,-0.3\n";
//! let rec = read_recording_from_reader(csv.as_bytes(), &ReadOptions::default())?;
//! assert_eq!(rec.position_source, PositionSource::IntegratedSpeed);
//! assert!((rec.position_m[2] - 20.0).abs() < 1e-12);
//! assert!((rec.sample_rate_hz - 2.0).abs() < 1e-12);
//! # Ok::<(), railrough_io::IoError>(())
//! ```
//!
//! # Recordings: fatal errors and faults
//!
//! A recording either fails to read, with an [`IoError`] that names the file, line and
//! column, or reads with a list of [`Fault`]s: runs of samples that the pipeline must leave
//! out while the rest stays usable. The rule: a condition is fatal when it makes the
//! time or position axis itself untrustworthy (everything after it would be placed wrongly),
//! and a fault when it spoils only the samples it covers.
//!
//! | condition | outcome |
//! | --- | --- |
//! | unreadable or empty file, no header, missing `time_s` / `accel_mps2` | fatal |
//! | neither `position_m` nor `speed_mps`, and no `--speed` | fatal, says to pass `--speed` |
//! | a field that is not a number | fatal: line and column |
//! | a missing value (empty field, `NA`, `null`) or NaN or infinity in `time_s`, `position_m` or `speed_mps` | fatal: line and column |
//! | time not strictly increasing | fatal: line |
//! | an interval off the sample interval by more than the jitter tolerance, but not a gap | fatal: line |
//! | fewer than 2 data rows | fatal |
//! | the speed never reaches the stop threshold anywhere (the train never moves) | fatal |
//! | an interval above 1.5 sample intervals (dropout) | [`FaultKind::Gap`]; samples kept |
//! | a missing value (empty field, `NA`, `N/A`, `null`, `None`), NaN, infinity or a magnitude above 1e6 m/s^2 in an acceleration column | [`FaultKind::NonFinite`]; NaN or kept as read |
//! | acceleration stuck at one value for 8+ samples | [`FaultKind::Clipped`] |
//! | speed (mean over 0.1 s) below 0.5 m/s | [`FaultKind::Stopped`] |
//! | position below the largest position reached before | [`FaultKind::Reversing`] |
//! | position stepping forward faster than 200 m/s (and by more than 5 cm) | [`FaultKind::Jump`], with its size |
//!
//! Reversing is a fault rather than fatal because a shunting move or a jump in an odometer
//! signal spoils only the track covered twice: with the reversing runs left out, the
//! remaining positions are non-decreasing, which is all the pipeline needs. A speed column
//! is integrated across gaps (the trapezoid over the gap), and a gap is a fault, so no
//! segment spans it anyway.
//!
//! The sample interval is the mean over the first 1024 intervals of those within the jitter
//! tolerance of their median; the jitter tolerance is 1e-3 of the interval plus the decimal
//! resolution of the printed times.
//!
//! Positions, when the file has `position_m`, are that column (also when `speed_mps` is
//! present). With only `speed_mps`, positions are its trapezoidal integral over time from
//! [`ReadOptions::initial_position_m`] (default 0 m) at the first sample; with neither, a
//! constant speed v gives `x0 + v (t - t0)`.
//!
//! # Other files: column names, delimiters, channels
//!
//! [`ReadOptions::columns`] maps the roles onto the file's own column names (`t`, `x`,
//! `Beschl. links [m/s^2]`, ...) and lists several acceleration channels, read in one pass:
//! the first is `accel_mps2` of a chunk or recording, the others `extra_channels`, each with
//! its own NaN and clipping faults (`extra_faults`). The field delimiter is detected from
//! the header line (comma, semicolon, tab or `|`) unless [`ReadOptions::delimiter`] names
//! it; with a delimiter other than the comma, a decimal comma (`0,25`) reads as a point.
//!
//! # Streaming
//!
//! [`RecordingReader::next_chunk`] hands out rows in chunks with the same checks as a whole
//! read, carried across chunk boundaries, and the faults found so far; memory is bounded
//! by the chunk size plus 1 MiB of input parsed ahead. [`read_recording`] is built on it.
//! Parsing is this crate's own (see [`RecordingReader`] for what it accepts): on
//! three-column recordings it reads 7.5 M rows/s on one core, where the `csv` crate's
//! general parser managed 2.9 M rows/s; blocks of lines are parsed in parallel.
//!
//! # Parquet
//!
//! With the `parquet` feature, `read_recording_parquet` (and [`RecordingReader::open`],
//! [`read_recording`] for files named `.parquet` / `.pq`) read Apache Parquet recordings
//! with the same column names, float64 or float32, through the same checks and fault scan
//! as CSV, streamed by record batch; `write_recording_parquet` writes one. Without the
//! feature a Parquet file is [`IoError::ParquetUnsupported`]. What differs from CSV
//! (documented on `RecordingReader::open_parquet`): columns must be float64 or float32, a
//! null is an error like an empty field, line numbers in errors are those of the same data
//! as CSV (header line 1), and float32 times are only precise enough for short recordings.
//!
//! # Model file
//!
//! [`read_model`] / [`parse_model`] check every key: unknown tables and keys (with the
//! allowed ones listed), missing keys, wrong types and out-of-range values are errors naming
//! the table and key. [`parse_model_from_table`] reads the model part of a larger file
//! (the simulation file). [`model_to_toml`] writes a model that reads back bit for bit.

mod arrays;
mod error;
mod faults;
mod measurement;
mod model;
#[cfg(feature = "parquet")]
mod parquet;
mod recording;
mod resolution;
mod text;
mod write;

pub use arrays::{ArraySource, Arrays, SampleTimes};
pub use error::{IoError, Origin};
pub use faults::{
    scan_faults, scan_faults_with, Fault, FaultKind, FaultOptions, FaultScanner, JUMP_MIN_M,
    JUMP_SPEED_MPS, MAX_ACCEL_MPS2,
};
pub use measurement::{
    read_measurement, read_measurement_from_reader, Measurement, MeasurementError,
    MEASUREMENT_STEP_TOLERANCE,
};
pub use model::{
    check_keys, model_to_toml, optional_number, optional_string, parse_model,
    parse_model_from_table, parse_toml_table, read_model, read_toml_table, required_number,
    required_positive, track_keys, ModelKey, LAYERED_TRACK_KEYS, MODEL_KEYS, MODEL_TABLES,
    OPTIONAL_VEHICLE_KEYS, SIMULATION_TABLES, TRACK_KEYS, VEHICLE_KEYS,
};
#[cfg(feature = "parquet")]
pub use parquet::{read_recording_parquet, write_recording_parquet};
pub use recording::{
    columns, read_recording, read_recording_from_reader, Channel, Chunk, ColumnNames,
    PositionSource, ReadOptions, Recording, RecordingFormat, RecordingReader, MAX_CHANNELS,
};
pub use text::Delimiter;
pub use write::{
    profile_columns, read_profile_csv, read_profile_from_reader, write_profile_csv,
    write_profile_to, write_recording, write_recording_csv,
};
