//! Recordings: CSV (or, with the `parquet` feature, Apache Parquet) with `time_s`,
//! `accel_mps2` and `position_m` or `speed_mps` (README, "File formats"), read
//! whole or in chunks. Both formats go through the same checks: a format only turns its
//! rows into columns ([`Block`]s).

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::error::{IoError, Origin};
use crate::faults::{sort_faults, Fault, FaultOptions, FaultScanner};
use crate::text::{
    is_missing, is_skipped, number_field, parse_decimal_comma, parse_number, skip_field,
    split_lines, with_delimiter, BlockLines, Delimiter, Fields, LineError, LineReader,
};
use rayon::prelude::*;

/// Column names of a recording.
pub mod columns {
    /// Sample time, s.
    pub const TIME: &str = "time_s";
    /// Vertical axle-box acceleration, m/s^2.
    pub const ACCEL: &str = "accel_mps2";
    /// Distance travelled along the track, m.
    pub const POSITION: &str = "position_m";
    /// Vehicle speed, m/s.
    pub const SPEED: &str = "speed_mps";
}

/// The most acceleration channels one reader returns (the first and up to 7 more).
pub const MAX_CHANNELS: usize = 8;

/// Extra channels a row carries beside the first.
pub(crate) const MAX_EXTRA: usize = MAX_CHANNELS - 1;

/// One acceleration channel to read: the file's column and the label it goes by in results
/// (`left`, `right`, `axle2`, ...).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Label in results; the column name when none is given.
    pub label: String,
    /// Column name in the file's header.
    pub column: String,
}

impl Channel {
    /// A channel from `label=column` or a bare `column` (then labelled by its column).
    pub fn parse(spec: &str) -> Channel {
        match spec.split_once('=') {
            Some((label, column)) if !label.trim().is_empty() && !column.trim().is_empty() => {
                Channel {
                    label: label.trim().to_string(),
                    column: column.trim().to_string(),
                }
            }
            _ => Channel {
                label: spec.trim().to_string(),
                column: spec.trim().to_string(),
            },
        }
    }
}

/// Which columns of the file hold what, for files that do not use railrough's names.
/// `None` (the default) is the standard name ([`columns`]); a name given here must be in
/// the file, while the standard `position_m` and `speed_mps` may be absent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ColumnNames {
    /// Sample time, s.
    pub time: Option<String>,
    /// Acceleration channels, m/s^2, in order; empty: the one column `accel_mps2`. The
    /// first is [`Chunk::accel_mps2`], the others [`Chunk::extra_channels`].
    pub accel: Vec<Channel>,
    /// Track position, m.
    pub position: Option<String>,
    /// Vehicle speed, m/s.
    pub speed: Option<String>,
}

impl ColumnNames {
    /// The time column's name.
    pub fn time_name(&self) -> &str {
        self.time.as_deref().unwrap_or(columns::TIME)
    }

    /// The position column's name.
    pub fn position_name(&self) -> &str {
        self.position.as_deref().unwrap_or(columns::POSITION)
    }

    /// The speed column's name.
    pub fn speed_name(&self) -> &str {
        self.speed.as_deref().unwrap_or(columns::SPEED)
    }

    /// The acceleration channels to read (the standard one when none was named).
    pub fn channels(&self) -> Vec<Channel> {
        if self.accel.is_empty() {
            vec![Channel {
                label: columns::ACCEL.to_string(),
                column: columns::ACCEL.to_string(),
            }]
        } else {
            self.accel.clone()
        }
    }

    /// The column name of each slot of a row: time, first channel, position, speed, the
    /// extra channels; empty past the channels read.
    pub(crate) fn slot_names(&self) -> Vec<String> {
        let channels = self.channels();
        let mut names = vec![String::new(); SLOTS];
        names[0] = self.time_name().to_string();
        names[1] = channels[0].column.clone();
        names[2] = self.position_name().to_string();
        names[3] = self.speed_name().to_string();
        for (k, c) in channels.iter().skip(1).take(MAX_EXTRA).enumerate() {
            names[4 + k] = c.column.clone();
        }
        names
    }

    /// Checks the names: none empty, at most [`MAX_CHANNELS`] channels, labels distinct.
    pub fn validate(&self) -> Result<(), IoError> {
        let bad = |what: &str, why: &str| {
            Err(IoError::InvalidColumns {
                origin: Origin::default(),
                message: format!("{what}: {why}"),
            })
        };
        for (what, name) in [
            ("time column", &self.time),
            ("position column", &self.position),
            ("speed column", &self.speed),
        ] {
            if name.as_deref().is_some_and(|n| n.trim().is_empty()) {
                return bad(what, "the name is empty");
            }
        }
        if self.accel.len() > MAX_CHANNELS {
            return bad(
                "acceleration columns",
                &format!("{} given, at most {MAX_CHANNELS}", self.accel.len()),
            );
        }
        for (k, c) in self.accel.iter().enumerate() {
            if c.column.trim().is_empty() || c.label.trim().is_empty() {
                return bad("acceleration column", "the name or label is empty");
            }
            if self.accel[..k].iter().any(|o| o.label == c.label) {
                return bad(
                    "acceleration columns",
                    &format!("the label `{}` is given twice", c.label),
                );
            }
        }
        Ok(())
    }
}

/// Where the positions of a recording come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PositionSource {
    /// The `position_m` column (used whenever present, even beside `speed_mps`).
    Column,
    /// The `speed_mps` column integrated over time by the trapezoidal rule, starting at
    /// [`ReadOptions::initial_position_m`].
    IntegratedSpeed,
    /// A constant speed (m/s) given by the caller (`--speed`), starting at
    /// [`ReadOptions::initial_position_m`] at the first sample.
    ConstantSpeed(f64),
}

/// How to read a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// Constant speed, m/s, for recordings with neither `position_m` nor `speed_mps`. A
    /// column, when present, takes precedence (see [`Recording::position_source`]).
    pub constant_speed: Option<f64>,
    /// Position of the first sample when positions are made from speed, m. Default 0.
    pub initial_position_m: f64,
    /// Largest accepted deviation of a sample interval from the recording's interval,
    /// relative to that interval. Default 1e-3. The decimal resolution of the printed
    /// times (the finest seen so far in the file) is added, so that timestamps printed
    /// with `%.6f` at 25.6 kHz are accepted.
    pub jitter_tolerance: f64,
    /// Fault thresholds (gaps, clipping, stops).
    pub faults: FaultOptions,
    /// Column names, for files that do not use the standard ones.
    pub columns: ColumnNames,
    /// The CSV field delimiter; `None`: detected from the header line (comma, semicolon,
    /// tab or `|`, whichever occurs most often there).
    pub delimiter: Option<Delimiter>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            constant_speed: None,
            initial_position_m: 0.0,
            jitter_tolerance: 1e-3,
            faults: FaultOptions::default(),
            columns: ColumnNames::default(),
            delimiter: None,
        }
    }
}

impl ReadOptions {
    /// Options with a constant speed, m/s, and defaults otherwise.
    pub fn with_speed(speed_mps: f64) -> ReadOptions {
        ReadOptions {
            constant_speed: Some(speed_mps),
            ..ReadOptions::default()
        }
    }

    /// Checks every option against its allowed range.
    pub fn validate(&self) -> Result<(), IoError> {
        if let Some(v) = self.constant_speed {
            if !(v.is_finite() && v > 0.0) {
                return Err(IoError::InvalidOption {
                    option: "speed",
                    value: v,
                    allowed: "> 0 m/s and finite",
                });
            }
        }
        if !self.initial_position_m.is_finite() {
            return Err(IoError::InvalidOption {
                option: "initial_position_m",
                value: self.initial_position_m,
                allowed: "finite",
            });
        }
        if !(self.jitter_tolerance.is_finite() && self.jitter_tolerance >= 0.0) {
            return Err(IoError::InvalidOption {
                option: "jitter_tolerance",
                value: self.jitter_tolerance,
                allowed: ">= 0 and finite",
            });
        }
        self.columns.validate()?;
        self.faults.validate()
    }
}

/// A whole recording in memory: one entry per data row in every vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample times, s, strictly increasing.
    pub time_s: Vec<f64>,
    /// Vertical axle-box acceleration, m/s^2; NaN or infinite where the file says so (each
    /// such run is a [`crate::FaultKind::NonFinite`] fault).
    pub accel_mps2: Vec<f64>,
    /// Track position, m, finite; non-decreasing except inside
    /// [`crate::FaultKind::Reversing`] faults.
    pub position_m: Vec<f64>,
    /// Sample rate, Hz: the reciprocal of the mean interval over the first 1024 intervals,
    /// leaving out gaps and intervals off the median by more than the jitter tolerance.
    pub sample_rate_hz: f64,
    /// Where `position_m` came from.
    pub position_source: PositionSource,
    /// The `speed_mps` column, m/s, when the file has one (also when positions come from
    /// `position_m`); `None` otherwise, also for [`PositionSource::ConstantSpeed`].
    pub speed_mps: Option<Vec<f64>>,
    /// Faults found while reading, ordered by start index (with the first acceleration
    /// channel).
    pub faults: Vec<Fault>,
    /// Labels of the acceleration channels read, the first one's first.
    pub channel_labels: Vec<String>,
    /// The acceleration channels after the first, m/s^2, in the order of
    /// [`ColumnNames::accel`]; empty when one channel was read.
    pub extra_channels: Vec<Vec<f64>>,
    /// Faults of each extra channel (the time and position faults, which every channel
    /// shares, and the channel's own NaN and clipping runs), ordered by start index.
    pub extra_faults: Vec<Vec<Fault>>,
}

impl Recording {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether there are no samples (never true for a recording a reader returned).
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Time from the first to the last sample, s.
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
}

/// A run of consecutive rows from a [`RecordingReader`].
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk {
    /// Index of this chunk's first row in the whole recording (0-based data rows).
    pub first_index: usize,
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Acceleration, m/s^2 (may hold NaN; see [`Recording::accel_mps2`]).
    pub accel_mps2: Vec<f64>,
    /// Track position, m.
    pub position_m: Vec<f64>,
    /// The `speed_mps` column, when the file has one.
    pub speed_mps: Option<Vec<f64>>,
    /// Faults that ended by the end of this chunk and were not in an earlier chunk. They
    /// may start in an earlier chunk. The last chunk also holds the faults still open at
    /// the end of the file.
    pub faults: Vec<Fault>,
    /// Every fault touching a row before this index (whole-recording index) has been
    /// delivered, in this chunk or an earlier one; rows from here on may still turn out to
    /// be inside a fault. Equal to the number of rows read in the last chunk.
    pub settled_end: usize,
    /// The acceleration channels after the first, m/s^2 (see [`Recording::extra_channels`]).
    pub extra_channels: Vec<Vec<f64>>,
    /// Faults of each extra channel, delivered as [`Chunk::faults`] are; `settled_end`
    /// holds for them too.
    pub extra_faults: Vec<Vec<Fault>>,
}

impl Chunk {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether the chunk has no rows.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Index one past this chunk's last row in the whole recording.
    pub fn end_index(&self) -> usize {
        self.first_index + self.len()
    }
}

/// The file formats a recording is read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RecordingFormat {
    /// Comma-separated text with a header line (see [`RecordingReader`]).
    Csv,
    /// Apache Parquet with float64 or float32 columns of the same names (needs the
    /// `parquet` feature; see `read_recording_parquet`).
    Parquet,
}

impl RecordingFormat {
    /// The format a file name says: `.parquet` or `.pq` (any case) is Parquet, anything
    /// else CSV.
    pub fn from_path(path: &Path) -> RecordingFormat {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("parquet" | "pq") => RecordingFormat::Parquet,
            _ => RecordingFormat::Csv,
        }
    }

    /// Lowercase name for messages (`csv`, `parquet`).
    pub fn name(self) -> &'static str {
        match self {
            RecordingFormat::Csv => "csv",
            RecordingFormat::Parquet => "parquet",
        }
    }
}

/// Reads a whole recording file, CSV or Parquet by its extension (see
/// [`RecordingReader::open`]; [`RecordingReader`] for the format and the checks).
pub fn read_recording(path: &Path, opts: &ReadOptions) -> Result<Recording, IoError> {
    RecordingReader::open(path, opts)?.read_to_end()
}

/// Reads a whole recording from any byte source; errors name no file.
pub fn read_recording_from_reader<R: Read>(
    reader: R,
    opts: &ReadOptions,
) -> Result<Recording, IoError> {
    RecordingReader::new(reader, opts)?.read_to_end()
}

/// Intervals used to find the sample rate before any row is handed out.
const CALIBRATION_INTERVALS: usize = 1024;

/// Marks a column the reader does not use.
const NO_SLOT: u8 = u8::MAX;

/// Slots of a row's values: time, the first acceleration, position, speed, then the extra
/// acceleration channels.
pub(crate) const SLOTS: usize = 4 + MAX_EXTRA;

#[derive(Debug, Clone)]
pub(crate) struct Columns {
    pub(crate) position: Option<usize>,
    pub(crate) speed: Option<usize>,
    /// Columns of the extra acceleration channels.
    pub(crate) extra: Vec<usize>,
    /// The slot of every column up to the last one used (fields after it are not looked
    /// at), or [`NO_SLOT`].
    slots: Vec<u8>,
    /// The file's name of each slot's column (for messages).
    pub(crate) names: Vec<String>,
    /// Labels of the acceleration channels.
    labels: Vec<String>,
    delimiter: Delimiter,
}

impl Columns {
    /// Finds the columns `names` asks for in `header`.
    pub(crate) fn find(
        header: &[String],
        names: &ColumnNames,
        delimiter: Delimiter,
        origin: &Origin,
    ) -> Result<Columns, IoError> {
        let required = |name: &str| {
            find_column(header, name, origin)?.ok_or_else(|| IoError::MissingColumn {
                origin: origin.clone(),
                column: name.to_string(),
                found: header.to_vec(),
                hint: "; a file with other names: --time-column, --accel-column, \
                       --position-column, --speed-column name its columns",
            })
        };
        let optional = |name: &str, named: bool| {
            if named {
                required(name).map(Some)
            } else {
                find_column(header, name, origin)
            }
        };
        let channels = names.channels();
        let time = required(names.time_name())?;
        let accel = required(&channels[0].column)?;
        let position = optional(names.position_name(), names.position.is_some())?;
        let speed = optional(names.speed_name(), names.speed.is_some())?;
        let extra = channels[1..]
            .iter()
            .map(|c| required(&c.column))
            .collect::<Result<Vec<_>, _>>()?;
        let slot_names = names.slot_names();
        let mut used: Vec<(usize, usize)> = vec![(0, time), (1, accel)];
        used.extend(position.map(|i| (2, i)));
        used.extend(speed.map(|i| (3, i)));
        used.extend(extra.iter().enumerate().map(|(k, &i)| (4 + k, i)));
        for (k, &(_, i)) in used.iter().enumerate() {
            if let Some(&(_, _)) = used[..k].iter().find(|&&(_, j)| j == i) {
                return Err(IoError::InvalidColumns {
                    origin: origin.clone(),
                    message: format!(
                        "column `{}` is asked for twice (as two of time, acceleration, position, speed)",
                        header[i]
                    ),
                });
            }
        }
        let mut slots = vec![NO_SLOT; 1 + used.iter().map(|&(_, i)| i).max().unwrap_or(0)];
        for &(slot, i) in &used {
            slots[i] = slot as u8;
        }
        Ok(Columns {
            position,
            speed,
            extra,
            slots,
            names: slot_names,
            labels: channels.into_iter().map(|c| c.label).collect(),
            delimiter,
        })
    }
}

/// Rows as a format reads them, before the checks that span rows, held as columns: one
/// entry per row in `t`, `t_res_exp`, `a` and every used column, the error that follows
/// the last row (if any), and where the rows are in the file.
#[derive(Debug, Default)]
pub(crate) struct Block {
    /// Sample times, s.
    pub(crate) t: Vec<f64>,
    /// Decimal exponent of the last printed digit of each time (the reader keeps the
    /// finest so far, so a format may also store that running minimum).
    pub(crate) t_res_exp: Vec<i32>,
    /// The first acceleration channel, m/s^2 (NaN for a missing value).
    pub(crate) a: Vec<f64>,
    /// Positions, m; empty without a position column.
    pub(crate) x: Vec<f64>,
    /// Speeds, m/s; empty without a speed column.
    pub(crate) v: Vec<f64>,
    /// The extra acceleration channels, one column each.
    pub(crate) extra: Vec<Vec<f64>>,
    /// Line numbers: `(row, line)` says that row `row` is on 1-based line `line` (for
    /// Parquet and arrays: of the equivalent CSV, header on line 1) and the rows after it
    /// on the lines after it, up to the next mark. Sorted by row; the first mark is row 0.
    pub(crate) marks: Vec<(usize, u64)>,
    /// The error that follows the rows: nothing is read after it.
    pub(crate) error: Option<IoError>,
}

impl Block {
    /// An empty block for `extra` extra channels.
    pub(crate) fn new(extra: usize) -> Block {
        Block {
            extra: vec![Vec::new(); extra],
            ..Block::default()
        }
    }

    /// Rows held.
    pub(crate) fn len(&self) -> usize {
        self.t.len()
    }

    /// The line of row `row` (see [`Block::marks`]).
    pub(crate) fn line_of(&self, row: usize) -> u64 {
        let k = self.marks.partition_point(|&(r, _)| r <= row);
        match k.checked_sub(1).map(|k| self.marks[k]) {
            Some((r, line)) => line + (row - r) as u64,
            None => row as u64 + 1,
        }
    }

    /// Notes that the row about to be added is on `line`, marking it when it does not
    /// follow the previous row's line.
    #[inline]
    pub(crate) fn note_line(&mut self, line: u64) {
        let row = self.len();
        if row == 0 || self.line_of_last(row) + 1 != line {
            self.marks.push((row, line));
        }
    }

    /// The line of the last row before `row` (the last row held when `row == len`).
    #[inline]
    fn line_of_last(&self, row: usize) -> u64 {
        match self.marks.last() {
            Some(&(r, line)) => line + (row - 1 - r) as u64,
            None => 0,
        }
    }

    /// Keeps the first `rows` rows.
    pub(crate) fn truncate(&mut self, rows: usize) {
        self.t.truncate(rows);
        self.t_res_exp.truncate(rows);
        self.a.truncate(rows);
        self.x.truncate(rows);
        self.v.truncate(rows);
        for c in &mut self.extra {
            c.truncate(rows);
        }
        let k = self.marks.partition_point(|&(r, _)| r < rows);
        self.marks.truncate(k);
    }

    /// Drops the first `rows` rows.
    fn drain_front(&mut self, rows: usize) {
        if rows == 0 {
            return;
        }
        if rows >= self.len() {
            let error = self.error.take();
            let extra = self.extra.len();
            *self = Block::new(extra);
            self.error = error;
            return;
        }
        let first_line = self.line_of(rows);
        self.t.drain(..rows);
        self.t_res_exp.drain(..rows);
        self.a.drain(..rows);
        if !self.x.is_empty() {
            self.x.drain(..rows);
        }
        if !self.v.is_empty() {
            self.v.drain(..rows);
        }
        for c in &mut self.extra {
            c.drain(..rows);
        }
        let keep = self.marks.partition_point(|&(r, _)| r <= rows);
        let mut marks = vec![(0, first_line)];
        marks.extend(self.marks[keep..].iter().map(|&(r, line)| (r - rows, line)));
        self.marks = marks;
    }

    /// Appends the rows of `other` (whose rows follow these) and takes its error.
    pub(crate) fn append(&mut self, mut other: Block) {
        let offset = self.len();
        if offset == 0 {
            let keep = self.error.take();
            *self = other;
            if self.error.is_none() {
                self.error = keep;
            }
            return;
        }
        self.t.append(&mut other.t);
        self.t_res_exp.append(&mut other.t_res_exp);
        self.a.append(&mut other.a);
        self.x.append(&mut other.x);
        self.v.append(&mut other.v);
        for (c, o) in self.extra.iter_mut().zip(&mut other.extra) {
            c.append(o);
        }
        for (r, line) in other.marks {
            // A mark that continues the line count adds nothing.
            if r > 0 || self.line_of_last(offset) + 1 != line {
                self.marks.push((offset + r, line));
            }
        }
        self.error = other.error;
    }
}

/// What makes the rows of a source other than CSV: the next block of rows (up to and with
/// the first bad row's error), `None` at the end.
pub(crate) type BlockFn<R> = fn(&mut R, &Origin) -> Result<Option<Block>, IoError>;

/// Where rows come from.
pub(crate) enum RowSource<R: Read> {
    Csv(LineReader<R>),
    #[cfg(feature = "parquet")]
    Parquet(Box<crate::parquet::BatchRows>),
    /// Columns in memory: the source and what makes its rows (see [`crate::arrays`]).
    Arrays(R, BlockFn<R>),
}

#[derive(Debug, Clone, Copy)]
struct Previous {
    t: f64,
    x: f64,
    v: f64,
}

/// An incremental recording reader: rows come out in chunks, validated across chunk
/// boundaries exactly as a whole read validates them, with memory bounded by the chunk size
/// plus what is parsed ahead: 1 MiB of input (about 20 000 rows), and at the start at
/// least 1025 rows to find the sample rate.
///
/// Format: a header line naming the columns, then one row per sample, comma-, semicolon-,
/// tab- or `|`-separated (see [`ReadOptions::delimiter`]). Columns are found by name
/// (`time_s`, `accel_mps2`, `position_m`, `speed_mps`, or the names of
/// [`ReadOptions::columns`]); other columns are ignored; whitespace around fields and names, blank lines, `#` comment lines,
/// `\n`, `\r\n` or `\r` line ends and a UTF-8 byte-order mark are tolerated. Fields may be
/// double-quoted (a text column may then hold commas) but may not span lines. Numbers are
/// what Rust's `f64` parser accepts (`1.5`, `-2e-3`, `NaN`, `inf`), read to the same bits;
/// an empty field, `NA`, `N/A`, `null` or `None` is a missing value: NaN (a missing sample)
/// in an acceleration column, an error elsewhere. Lines are parsed in parallel blocks on
/// the rayon thread pool straight into columns, then checked in order, column by column,
/// so errors are those of a line-by-line read.
///
/// Which conditions are fatal and which are faults is listed in the crate docs. After an
/// error the reader yields nothing more.
pub struct RecordingReader<R: Read> {
    rows: RowSource<R>,
    origin: Origin,
    cols: Columns,
    header: Vec<String>,
    opts: ReadOptions,
    source: PositionSource,
    dt: f64,
    /// Rows parsed ahead (time checked increasing), and the error that follows them.
    buf: Block,
    /// Rows of `buf` already handed out.
    pos: usize,
    /// The last time parsed, for the check that time increases across blocks.
    raw_prev: Option<f64>,
    prev: Option<Previous>,
    /// The finest printed time resolution so far, as a decimal exponent and as seconds.
    t_res_exp: i32,
    t_res: f64,
    /// Relative spacing of the stored times (f64, or f32 for a float32 Parquet column).
    time_eps: f64,
    t0: f64,
    x0: f64,
    max_x: f64,
    index: usize,
    scanner: FaultScanner,
    /// One scanner per extra channel, for its own NaN and clipping runs.
    extra_scanners: Vec<FaultScanner>,
    eof: bool,
    finished: bool,
    deferred: Option<IoError>,
}

impl RecordingReader<File> {
    /// Opens a recording file, CSV or Parquet by its extension
    /// ([`RecordingFormat::from_path`]); errors name the file. A Parquet file in a build
    /// without the `parquet` feature is [`IoError::ParquetUnsupported`].
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<RecordingReader<File>, IoError> {
        match RecordingFormat::from_path(path) {
            RecordingFormat::Csv => RecordingReader::open_csv(path, opts),
            #[cfg(feature = "parquet")]
            RecordingFormat::Parquet => RecordingReader::open_parquet(path, opts),
            #[cfg(not(feature = "parquet"))]
            RecordingFormat::Parquet => Err(IoError::ParquetUnsupported {
                origin: Origin::file(path),
            }),
        }
    }

    /// Opens a CSV recording file whatever its extension; errors name the file.
    pub fn open_csv(path: &Path, opts: &ReadOptions) -> Result<RecordingReader<File>, IoError> {
        let file = File::open(path).map_err(|source| IoError::Read {
            origin: Origin::file(path),
            source,
        })?;
        RecordingReader::with_origin(file, Origin::file(path), opts)
    }
}

impl<R: Read> RecordingReader<R> {
    /// A reader over any byte source; errors name no file.
    ///
    /// Reads the header and at least the first 1025 rows (to find the sample rate), so
    /// header errors, a recording of fewer than 2 rows and errors in those rows surface
    /// here.
    pub fn new(reader: R, opts: &ReadOptions) -> Result<RecordingReader<R>, IoError> {
        RecordingReader::with_origin(reader, Origin::default(), opts)
    }

    fn with_origin(
        reader: R,
        origin: Origin,
        opts: &ReadOptions,
    ) -> Result<RecordingReader<R>, IoError> {
        opts.validate()?;
        let mut lines = LineReader::new(reader);
        let (header, delimiter) = read_header_with(&mut lines, &origin, opts.delimiter)?;
        RecordingReader::from_source(
            RowSource::Csv(lines),
            header,
            delimiter,
            origin,
            opts,
            f64::EPSILON,
        )
    }

    /// The checks and state shared by every format: columns by name, where positions come
    /// from, and the sample interval from the first rows. `time_eps` is the relative
    /// spacing of the stored times.
    pub(crate) fn from_source(
        rows: RowSource<R>,
        header: Vec<String>,
        delimiter: Delimiter,
        origin: Origin,
        opts: &ReadOptions,
        time_eps: f64,
    ) -> Result<RecordingReader<R>, IoError> {
        let cols = Columns::find(&header, &opts.columns, delimiter, &origin)?;
        let source = if cols.position.is_some() {
            PositionSource::Column
        } else if cols.speed.is_some() {
            PositionSource::IntegratedSpeed
        } else if let Some(v) = opts.constant_speed {
            PositionSource::ConstantSpeed(v)
        } else {
            return Err(IoError::NoPositionOrSpeed {
                origin,
                found: header,
            });
        };
        let extra = cols.extra.len();
        let mut reader = RecordingReader {
            rows,
            origin,
            cols,
            header,
            opts: opts.clone(),
            source,
            dt: f64::NAN,
            buf: Block::new(extra),
            pos: 0,
            raw_prev: None,
            prev: None,
            t_res_exp: i32::MAX,
            t_res: f64::INFINITY,
            time_eps,
            t0: f64::NAN,
            x0: f64::NAN,
            max_x: f64::NEG_INFINITY,
            index: 0,
            // Replaced once the sample interval is known; the interval here only has to be
            // valid.
            scanner: FaultScanner::new(1.0, opts.faults.clone())?,
            extra_scanners: Vec::new(),
            eof: false,
            finished: false,
            deferred: None,
        };
        while reader.buf.len() <= CALIBRATION_INTERVALS {
            if let Some(e) = reader.buf.error.take() {
                return Err(e);
            }
            if !reader.refill()? {
                reader.eof = true;
                break;
            }
        }
        if reader.buf.len() < 2 {
            return Err(IoError::TooFewRows {
                origin: reader.origin.clone(),
                rows: reader.buf.len(),
                needed: 2,
            });
        }
        let m = reader.buf.len().min(CALIBRATION_INTERVALS + 1);
        reader.dt = calibrate_interval(
            &reader.buf.t[..m],
            &reader.buf.t_res_exp[..m],
            opts.jitter_tolerance,
        );
        reader.scanner = FaultScanner::new(reader.dt, opts.faults.clone())?;
        reader.extra_scanners = (0..reader.cols.extra.len())
            .map(|_| FaultScanner::new(reader.dt, opts.faults.clone()))
            .collect::<Result<_, _>>()?;
        Ok(reader)
    }

    /// Sample rate, Hz: the reciprocal of the mean interval over the first 1024 intervals,
    /// leaving out gaps and intervals off the median by more than the jitter tolerance.
    pub fn sample_rate_hz(&self) -> f64 {
        1.0 / self.dt
    }

    /// The nominal sample interval, s (the reciprocal of [`Self::sample_rate_hz`]).
    pub fn sample_interval_s(&self) -> f64 {
        self.dt
    }

    /// Where positions come from.
    pub fn position_source(&self) -> PositionSource {
        self.source
    }

    /// Whether the file has a `speed_mps` column (then every chunk carries it).
    pub fn has_speed_column(&self) -> bool {
        self.cols.speed.is_some()
    }

    /// The header's column names, trimmed.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Labels of the acceleration channels, the first ([`Chunk::accel_mps2`]) first.
    pub fn channel_labels(&self) -> &[String] {
        &self.cols.labels
    }

    /// The CSV field delimiter (detected or given; comma for Parquet).
    pub fn delimiter(&self) -> Delimiter {
        self.cols.delimiter
    }

    /// Rows handed out so far.
    pub fn rows_read(&self) -> usize {
        self.index
    }

    /// The file, when reading one.
    pub fn path(&self) -> Option<&Path> {
        self.origin.path()
    }

    /// The next at most `max_rows` rows (at least 1 row is always asked for), or `None`
    /// after the last row.
    ///
    /// Errors are fatal (see the crate docs); an error found while looking one row ahead is
    /// returned by the call after the chunk it follows. The "train never moves" check needs
    /// the whole recording, so it fails the call that would return the last chunk.
    pub fn next_chunk(&mut self, max_rows: usize) -> Result<Option<Chunk>, IoError> {
        if let Some(e) = self.deferred.take() {
            self.finished = true;
            return Err(e);
        }
        if self.finished {
            return Ok(None);
        }
        let max_rows = max_rows.max(1);
        let mut chunk = Chunk {
            first_index: self.index,
            time_s: Vec::with_capacity(max_rows.min(1 << 16)),
            accel_mps2: Vec::with_capacity(max_rows.min(1 << 16)),
            position_m: Vec::with_capacity(max_rows.min(1 << 16)),
            speed_mps: self
                .cols
                .speed
                .map(|_| Vec::with_capacity(max_rows.min(1 << 16))),
            faults: Vec::new(),
            settled_end: 0,
            extra_channels: vec![Vec::with_capacity(max_rows.min(1 << 16)); self.cols.extra.len()],
            extra_faults: vec![Vec::new(); self.cols.extra.len()],
        };
        match self.fill(&mut chunk, max_rows) {
            Ok(()) => Ok(Some(chunk)),
            Err(e) => {
                self.finished = true;
                Err(e)
            }
        }
    }

    /// Reads every remaining row into one recording.
    pub fn read_to_end(mut self) -> Result<Recording, IoError> {
        let mut rec = Recording {
            time_s: Vec::new(),
            accel_mps2: Vec::new(),
            position_m: Vec::new(),
            sample_rate_hz: self.sample_rate_hz(),
            position_source: self.source,
            speed_mps: self.cols.speed.map(|_| Vec::new()),
            faults: Vec::new(),
            channel_labels: self.cols.labels.clone(),
            extra_channels: vec![Vec::new(); self.cols.extra.len()],
            extra_faults: vec![Vec::new(); self.cols.extra.len()],
        };
        while let Some(chunk) = self.next_chunk(1 << 16)? {
            rec.time_s.extend_from_slice(&chunk.time_s);
            rec.accel_mps2.extend_from_slice(&chunk.accel_mps2);
            rec.position_m.extend_from_slice(&chunk.position_m);
            if let (Some(all), Some(part)) = (&mut rec.speed_mps, &chunk.speed_mps) {
                all.extend_from_slice(part);
            }
            rec.faults.extend(chunk.faults);
            for (all, part) in rec.extra_channels.iter_mut().zip(&chunk.extra_channels) {
                all.extend_from_slice(part);
            }
            for (all, part) in rec.extra_faults.iter_mut().zip(chunk.extra_faults) {
                all.extend(part);
            }
        }
        sort_faults(&mut rec.faults);
        for faults in &mut rec.extra_faults {
            sort_faults(faults);
        }
        Ok(rec)
    }

    /// Whether every parsed row has been handed out and no error waits behind them.
    fn drained(&self) -> bool {
        self.pos == self.buf.len() && self.buf.error.is_none()
    }

    fn fill(&mut self, chunk: &mut Chunk, max_rows: usize) -> Result<(), IoError> {
        while chunk.len() < max_rows {
            if self.pos == self.buf.len() {
                if let Some(e) = self.buf.error.take() {
                    return Err(e);
                }
                if self.eof {
                    break;
                }
                if !self.refill()? {
                    self.eof = true;
                    break;
                }
                continue;
            }
            let end = self.buf.len().min(self.pos + (max_rows - chunk.len()));
            self.process(self.pos, end, chunk)?;
            self.pos = end;
        }
        // Look one row ahead so that the chunk holding the last row knows it is the last
        // and carries the faults still open at the end of the file.
        while self.drained() && !self.eof {
            match self.refill() {
                Ok(true) => {}
                Ok(false) => self.eof = true,
                Err(e) => {
                    self.deferred = Some(e);
                    break;
                }
            }
        }
        if self.pos == self.buf.len() {
            if let Some(e) = self.buf.error.take() {
                self.deferred = Some(e);
            }
        }
        chunk.faults = self.scanner.take_faults();
        for (faults, scanner) in chunk.extra_faults.iter_mut().zip(&mut self.extra_scanners) {
            *faults = scanner.take_faults();
        }
        if self.eof && self.drained() {
            self.finished = true;
            chunk.faults.extend(self.scanner.finish());
            sort_faults(&mut chunk.faults);
            for (faults, scanner) in chunk.extra_faults.iter_mut().zip(&mut self.extra_scanners) {
                faults.extend(scanner.finish());
                sort_faults(faults);
            }
            chunk.settled_end = self.index;
            if !self.scanner.has_moved() {
                let last_t = self.prev.map_or(self.t0, |p| p.t);
                let last_x = self.prev.map_or(self.x0, |p| p.x);
                // Moving, but backwards all along: say so rather than "never moves".
                let duration_s = last_t - self.t0;
                if self.x0 - last_x > self.opts.faults.stop_speed_mps * duration_s {
                    return Err(IoError::PositionsDecrease {
                        origin: self.origin.clone(),
                        first_m: self.x0,
                        last_m: last_x,
                        duration_s,
                    });
                }
                return Err(IoError::NeverMoves {
                    origin: self.origin.clone(),
                    travel_m: self.max_x - self.x0,
                    duration_s: last_t - self.t0,
                    stop_speed_mps: self.opts.faults.stop_speed_mps,
                });
            }
        } else {
            chunk.settled_end = self
                .extra_scanners
                .iter()
                .map(FaultScanner::settled_end)
                .fold(self.scanner.settled_end(), usize::min);
        }
        Ok(())
    }

    /// Hands out rows `lo..hi` of the parsed rows into `chunk`: the sample-interval check
    /// and positions row by row (a recurrence for integrated speed), then the fault scan
    /// over the chunk's new columns.
    fn process(&mut self, lo: usize, hi: usize, chunk: &mut Chunk) -> Result<(), IoError> {
        if lo >= hi {
            return Ok(());
        }
        let start = chunk.len();
        let b = &self.buf;
        let mut i = lo;
        let mut prev = match self.prev {
            Some(p) => p,
            None => {
                let t = b.t[lo];
                self.t0 = t;
                let x = match self.source {
                    PositionSource::Column => b.x[lo],
                    _ => self.opts.initial_position_m,
                };
                self.x0 = x;
                if b.t_res_exp[lo] < self.t_res_exp {
                    self.t_res_exp = b.t_res_exp[lo];
                    self.t_res = 10f64.powi(b.t_res_exp[lo]);
                }
                chunk.position_m.push(x);
                i += 1;
                Previous {
                    t,
                    x,
                    v: b.v.get(lo).copied().unwrap_or(f64::NAN),
                }
            }
        };
        // The sample-interval check, with the finest printed resolution so far.
        let gap_threshold = self.scanner.gap_threshold_s();
        let jitter = self.opts.jitter_tolerance * self.dt;
        let mut prev_t = prev.t;
        for k in i..hi {
            let t = b.t[k];
            let e = b.t_res_exp[k];
            if e < self.t_res_exp {
                self.t_res_exp = e;
                self.t_res = 10f64.powi(e);
            }
            let interval = t - prev_t;
            if interval <= gap_threshold {
                // Rounding the printed times moves an interval by up to half a resolution
                // step at each end; the f64 spacing at t covers the rest. The finest
                // resolution seen so far is the column's: fixed-decimal files print every
                // time with one resolution, while shortest round-trip output prints exact
                // values, some of them short (`6`).
                let tolerance = jitter + self.t_res + 4.0 * self.time_eps * t.abs();
                if (interval - self.dt).abs() > tolerance {
                    return Err(IoError::NonUniformSampleRate {
                        origin: self.origin.clone(),
                        line: b.line_of(k),
                        interval_s: interval,
                        expected_s: self.dt,
                        tolerance_s: tolerance,
                        gap_threshold_s: gap_threshold,
                    });
                }
            }
            prev_t = t;
        }
        match self.source {
            PositionSource::Column => chunk.position_m.extend_from_slice(&b.x[i..hi]),
            PositionSource::IntegratedSpeed => {
                let mut x = prev.x;
                let (mut t0, mut v0) = (prev.t, prev.v);
                for (&t, &v) in b.t[i..hi].iter().zip(&b.v[i..hi]) {
                    x += 0.5 * (v0 + v) * (t - t0);
                    chunk.position_m.push(x);
                    (t0, v0) = (t, v);
                }
            }
            PositionSource::ConstantSpeed(v) => {
                let (x0, t0) = (self.opts.initial_position_m, self.t0);
                chunk
                    .position_m
                    .extend(b.t[i..hi].iter().map(|&t| x0 + v * (t - t0)));
            }
        }
        self.max_x = chunk.position_m[start..]
            .iter()
            .fold(self.max_x, |m, &x| m.max(x));
        chunk.time_s.extend_from_slice(&b.t[lo..hi]);
        chunk.accel_mps2.extend_from_slice(&b.a[lo..hi]);
        if let Some(v) = &mut chunk.speed_mps {
            v.extend_from_slice(&b.v[lo..hi]);
        }
        let last = chunk.len() - 1;
        prev = Previous {
            t: chunk.time_s[last],
            x: chunk.position_m[last],
            v: b.v.get(hi - 1).copied().unwrap_or(f64::NAN),
        };
        self.prev = Some(prev);
        self.index += hi - lo;
        let (t, x) = (&chunk.time_s[start..], &chunk.position_m[start..]);
        self.scanner.push_slices(t, &chunk.accel_mps2[start..], x);
        for ((scanner, values), column) in self
            .extra_scanners
            .iter_mut()
            .zip(&mut chunk.extra_channels)
            .zip(&b.extra)
        {
            values.extend_from_slice(&column[lo..hi]);
            scanner.push_slices(t, &values[start..], x);
        }
        Ok(())
    }

    /// Parses the next block of rows onto the rows parsed ahead, after the rows already
    /// handed out are dropped; time is checked increasing here, so that the rows and the
    /// first error are those of a line-by-line read. Returns false at the end of the input.
    /// Not called while an error waits in the buffer.
    fn refill(&mut self) -> Result<bool, IoError> {
        let Some(mut block) = self.next_block()? else {
            return Ok(false);
        };
        self.buf.drain_front(self.pos);
        self.pos = 0;
        self.check_increasing(&mut block);
        self.buf.append(block);
        Ok(true)
    }

    /// Cuts `block` at the first time that does not increase, which becomes its error.
    fn check_increasing(&mut self, block: &mut Block) {
        let first_bad = match (self.raw_prev, block.t.first()) {
            (Some(p), Some(&t)) if t <= p => Some(0),
            _ => block.t.windows(2).position(|w| w[1] <= w[0]).map(|k| k + 1),
        };
        if let Some(r) = first_bad {
            let previous_s = if r == 0 {
                self.raw_prev.unwrap_or(f64::NAN)
            } else {
                block.t[r - 1]
            };
            let error = IoError::TimeNotIncreasing {
                origin: self.origin.clone(),
                line: block.line_of(r),
                previous_s,
                time_s: block.t[r],
            };
            block.truncate(r);
            block.error = Some(error);
        }
        if let Some(&t) = block.t.last() {
            self.raw_prev = Some(t);
        }
    }

    /// The next block of rows from the source, `None` at its end.
    fn next_block(&mut self) -> Result<Option<Block>, IoError> {
        #[cfg(feature = "parquet")]
        if let RowSource::Parquet(batches) = &mut self.rows {
            return batches.next_block();
        }
        let lines = match &mut self.rows {
            RowSource::Csv(lines) => lines,
            RowSource::Arrays(source, next) => return next(source, &self.origin),
            #[cfg(feature = "parquet")]
            RowSource::Parquet(_) => return Ok(None),
        };
        let first_line = lines.lines_read() + 1;
        let block = match lines.next_block(BLOCK_BYTES) {
            Ok(Some(block)) => block,
            Ok(None) => return Ok(None),
            Err(e) => return Err(line_error(e, &self.origin)),
        };
        let cols = &self.cols;
        let parts = if block.len() >= PARALLEL_MIN_BYTES {
            rayon::current_num_threads().clamp(1, 8)
        } else {
            1
        };
        let pieces = split_lines(block, parts);
        let parsed: Vec<Piece> = if pieces.len() > 1 {
            pieces
                .par_iter()
                .map(|p| with_delimiter!(cols.delimiter, parse_piece(p, cols)))
                .collect()
        } else {
            pieces
                .iter()
                .map(|p| with_delimiter!(cols.delimiter, parse_piece(p, cols)))
                .collect()
        };
        let mut offset = first_line - 1;
        let mut out = Block::new(cols.extra.len());
        for piece in parsed {
            let mut rows = piece.rows;
            for mark in &mut rows.marks {
                mark.1 += offset;
            }
            out.append(rows);
            if let Some(e) = piece.error {
                out.error = Some(e.into_error(&self.origin, offset, cols));
                return Ok(Some(out));
            }
            offset += piece.lines;
        }
        lines.count_lines(offset + 1 - first_line);
        Ok(Some(out))
    }
}

/// Bytes of input parsed at a time: large enough to split over the cores (about 20 000
/// rows), small enough that reading ahead costs no memory to speak of.
const BLOCK_BYTES: usize = 1 << 20;

/// Below this a block is parsed on one thread: splitting would cost more than it saves.
const PARALLEL_MIN_BYTES: usize = 1 << 16;

/// Why a row could not be read, with its line number within its block.
enum RowError {
    Invalid {
        line: u64,
        slot: usize,
        text: String,
    },
    Short {
        line: u64,
        slot: usize,
        fields: usize,
    },
    NonFinite {
        line: u64,
        slot: usize,
        value: f64,
    },
    Missing {
        line: u64,
        slot: usize,
    },
}

impl RowError {
    fn into_error(self, origin: &Origin, line_offset: u64, cols: &Columns) -> IoError {
        let origin = origin.clone();
        match self {
            RowError::Invalid { line, slot, text } => IoError::InvalidNumber {
                origin,
                line: line + line_offset,
                column: cols.names[slot].clone(),
                text,
            },
            RowError::Short { line, slot, fields } => IoError::ShortRow {
                origin,
                line: line + line_offset,
                column: cols.names[slot].clone(),
                fields,
            },
            RowError::NonFinite { line, slot, value } => IoError::NonFinite {
                origin,
                line: line + line_offset,
                column: cols.names[slot].clone(),
                value,
            },
            RowError::Missing { line, slot } => IoError::MissingValue {
                origin,
                line: line + line_offset,
                column: cols.names[slot].clone(),
            },
        }
    }
}

/// The rows of a piece of whole lines, up to its first bad row (line numbers within the
/// piece, from 1).
struct Piece {
    rows: Block,
    /// Lines in the piece (all of them when there is no error).
    lines: u64,
    error: Option<RowError>,
}

fn parse_piece<const D: u8>(piece: &[u8], cols: &Columns) -> Piece {
    // About 36 bytes a row in three-column recordings; the vectors grow when rows are
    // shorter.
    let rows_guess = piece.len() / 32 + 1;
    let mut rows = Block::new(cols.extra.len());
    rows.t.reserve(rows_guess);
    rows.t_res_exp.reserve(rows_guess);
    rows.a.reserve(rows_guess);
    if cols.position.is_some() {
        rows.x.reserve(rows_guess);
    }
    if cols.speed.is_some() {
        rows.v.reserve(rows_guess);
    }
    for c in &mut rows.extra {
        c.reserve(rows_guess);
    }
    let mut lines = 0;
    for text in BlockLines::new(piece) {
        lines += 1;
        if is_skipped(text) {
            continue;
        }
        if let Err(error) = parse_row::<D>(text, lines, cols, &mut rows) {
            return Piece {
                rows,
                lines,
                error: Some(error),
            };
        }
    }
    Piece {
        rows,
        lines,
        error: None,
    }
}

/// A field that is not a plain number: a missing value (NaN in an acceleration column, an
/// error elsewhere), a number with a decimal comma (with another delimiter), or an error.
/// Out of line: the common path is only numbers.
#[cold]
#[inline(never)]
fn other_field<const D: u8>(field: &[u8], line: u64, slot: usize) -> Result<(f64, i32), RowError> {
    if is_missing(field) {
        return if slot == 1 || slot >= 4 {
            Ok((f64::NAN, 0))
        } else {
            Err(RowError::Missing { line, slot })
        };
    }
    if D != b',' {
        if let Some(value) = parse_decimal_comma(field) {
            return Ok(value);
        }
    }
    Err(RowError::Invalid {
        line,
        slot,
        text: shorten(&String::from_utf8_lossy(field)),
    })
}

/// One data line: the used columns parsed, time, position and speed checked finite, and
/// the row appended to the columns of `out` (nothing is appended when the row is bad). A
/// missing value (an empty field, `NA`, ...) in an acceleration column reads as NaN, a
/// missing sample; elsewhere it is an error. With a delimiter other than the comma, a
/// number with a decimal comma (`0,25`) is read as one with a point.
fn parse_row<const D: u8>(
    text: &[u8],
    line: u64,
    cols: &Columns,
    out: &mut Block,
) -> Result<(), RowError> {
    // Values by slot: time, acceleration, position, speed; then the extra channels, with
    // a bit per channel read.
    let mut values = [None::<(f64, i32)>; 4];
    let mut extra_values = [f64::NAN; MAX_EXTRA];
    let mut extra_read = 0u32;
    let mut at = Some(0);
    for &slot in &cols.slots {
        let Some(i) = at else { break };
        if slot == NO_SLOT {
            at = skip_field::<D>(text, i);
            continue;
        }
        let slot = usize::from(slot);
        let (value, next) = match number_field::<D>(text, i) {
            Ok(found) => found,
            Err(field) => (
                other_field::<D>(field, line, slot)?,
                skip_field::<D>(text, i),
            ),
        };
        if slot < 4 {
            values[slot] = Some(value);
        } else {
            extra_values[slot - 4] = value.0;
            extra_read |= 1 << (slot - 4);
        }
        at = next;
    }
    let short = |slot: usize| RowError::Short {
        line,
        slot,
        fields: Fields::with_delimiter(text, cols.delimiter).count(),
    };
    let get = |slot: usize, finite: bool| match values[slot] {
        Some((value, _)) if finite && !value.is_finite() => {
            Err(RowError::NonFinite { line, slot, value })
        }
        Some(v) => Ok(v),
        None => Err(short(slot)),
    };
    let (t, t_res_exp) = get(0, true)?;
    let (a, _) = get(1, false)?;
    let x = match cols.position {
        Some(_) => Some(get(2, true)?.0),
        None => None,
    };
    let v = match cols.speed {
        Some(_) => Some(get(3, true)?.0),
        None => None,
    };
    let n = cols.extra.len();
    if n > 0 {
        if let Some(k) = (0..n).find(|k| extra_read & (1 << k) == 0) {
            return Err(short(4 + k));
        }
        for (column, &value) in out.extra.iter_mut().zip(&extra_values[..n]) {
            column.push(value);
        }
    }
    out.note_line(line);
    out.t.push(t);
    out.t_res_exp.push(t_res_exp);
    out.a.push(a);
    if let Some(x) = x {
        out.x.push(x);
    }
    if let Some(v) = v {
        out.v.push(v);
    }
    Ok(())
}

/// The sample interval from the calibration rows (times `t`, s, and the decimal exponents
/// of their last printed digits): the mean of the intervals that pass the jitter check
/// against the median interval. The median alone would not do: with times rounded to a
/// few digits it is one of two rounded values, while the mean of those converges on the
/// true interval. Gaps and jittery intervals are left out, so that they are reported
/// against the true interval.
fn calibrate_interval(t: &[f64], t_res_exp: &[i32], jitter_tolerance: f64) -> f64 {
    let intervals: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mut sorted = intervals.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let resolution = t_res_exp
        .iter()
        .copied()
        .min()
        .map_or(0.0, |e| 10f64.powi(e));
    // Times stored as f64 far from zero (epoch seconds, 1.7e9 + t) are quantised to the f64
    // spacing there (2.4e-7 s at 1.7e9 s): every interval is then one of two values a
    // spacing apart, and keeping only the median's value would bias the rate (25 575 Hz
    // for 25 600 Hz). With both kept, the mean telescopes to (t_last - t_first) / n, whose
    // error is one spacing over the whole calibration span.
    let t_max = t.iter().map(|t| t.abs()).fold(0.0, f64::max);
    let band = jitter_tolerance * median + resolution + 4.0 * f64::EPSILON * t_max;
    // The median itself is in the band, so the mean is over at least one interval.
    let kept: Vec<f64> = intervals
        .into_iter()
        .filter(|&d| (d - median).abs() <= band)
        .collect();
    kept.iter().sum::<f64>() / kept.len() as f64
}

/// Reads the header: the first line that is neither blank nor a comment, split at
/// `delimiter` or, when that is `None`, at the delimiter it shows ([`Delimiter::detect`]).
pub(crate) fn read_header_with<R: Read>(
    lines: &mut LineReader<R>,
    origin: &Origin,
    delimiter: Option<Delimiter>,
) -> Result<(Vec<String>, Delimiter), IoError> {
    loop {
        let text = match lines.next_line() {
            Ok(Some((_, text))) => text,
            Ok(None) => {
                return Err(IoError::Empty {
                    origin: origin.clone(),
                })
            }
            Err(e) => return Err(line_error(e, origin)),
        };
        let text = text.strip_prefix(b"\xef\xbb\xbf").unwrap_or(text);
        if is_skipped(text) {
            continue;
        }
        let delimiter = delimiter.unwrap_or_else(|| Delimiter::detect(text));
        let names = Fields::with_delimiter(text, delimiter)
            .map(|f| String::from_utf8_lossy(f).into_owned())
            .collect();
        return Ok((names, delimiter));
    }
}

/// Reads the header: the first line that is neither blank nor a comment.
pub(crate) fn read_header<R: Read>(
    lines: &mut LineReader<R>,
    origin: &Origin,
) -> Result<Vec<String>, IoError> {
    loop {
        let text = match lines.next_line() {
            Ok(Some((_, text))) => text,
            Ok(None) => {
                return Err(IoError::Empty {
                    origin: origin.clone(),
                })
            }
            Err(e) => return Err(line_error(e, origin)),
        };
        let text = text.strip_prefix(b"\xef\xbb\xbf").unwrap_or(text);
        if is_skipped(text) {
            continue;
        }
        return Ok(Fields::new(text)
            .map(|f| String::from_utf8_lossy(f).into_owned())
            .collect());
    }
}

pub(crate) fn find_column(
    header: &[String],
    name: &str,
    origin: &Origin,
) -> Result<Option<usize>, IoError> {
    let mut found = header.iter().enumerate().filter(|(_, n)| *n == name);
    let first = found.next().map(|(i, _)| i);
    if found.next().is_some() {
        return Err(IoError::DuplicateColumn {
            origin: origin.clone(),
            column: name.to_string(),
        });
    }
    Ok(first)
}

pub(crate) fn missing(column: &str, header: &[String], origin: &Origin) -> IoError {
    IoError::MissingColumn {
        origin: origin.clone(),
        column: column.to_string(),
        hint: "",
        found: header.to_vec(),
    }
}

pub(crate) fn line_error(e: LineError, origin: &Origin) -> IoError {
    match e {
        LineError::Io(source) => IoError::Read {
            origin: origin.clone(),
            source,
        },
        LineError::TooLong { line } => IoError::LineTooLong {
            origin: origin.clone(),
            line,
            max_bytes: crate::text::MAX_LINE,
        },
    }
}

pub(crate) fn non_finite(origin: &Origin, line: u64, column: &str, value: f64) -> IoError {
    IoError::NonFinite {
        origin: origin.clone(),
        line,
        column: column.to_string(),
        value,
    }
}

/// The number in a field, and the decimal exponent of its last printed digit.
pub(crate) fn number(
    bytes: &[u8],
    column: &str,
    line: u64,
    origin: &Origin,
) -> Result<(f64, i32), IoError> {
    parse_number(bytes).ok_or_else(|| IoError::InvalidNumber {
        origin: origin.clone(),
        line,
        column: column.to_string(),
        text: shorten(&String::from_utf8_lossy(bytes)),
    })
}

/// Long garbage fields would make a message of many lines; 40 characters identify a field.
fn shorten(text: &str) -> String {
    const MAX: usize = 40;
    if text.chars().count() <= MAX {
        text.to_string()
    } else {
        let head: String = text.chars().take(MAX).collect();
        format!("{head}...")
    }
}
