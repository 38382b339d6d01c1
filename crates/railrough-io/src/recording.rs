//! Recordings: CSV with `time_s`, `accel_mps2` and `position_m` or `speed_mps`
//! (INTERFACE.md, "Recording file"), read whole or in chunks.

use std::collections::VecDeque;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use csv::ByteRecord;

use crate::error::{IoError, Origin};
use crate::faults::{sort_faults, Fault, FaultOptions, FaultScanner};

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
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            constant_speed: None,
            initial_position_m: 0.0,
            jitter_tolerance: 1e-3,
            faults: FaultOptions::default(),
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
                    option: "--speed",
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
    /// Faults found while reading, ordered by start index.
    pub faults: Vec<Fault>,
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

/// Reads a whole recording file (see [`RecordingReader`] for the format and the checks).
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

#[derive(Debug, Clone, Copy)]
struct Columns {
    time: usize,
    accel: usize,
    position: Option<usize>,
    speed: Option<usize>,
}

#[derive(Debug, Clone, Copy)]
struct RawRow {
    line: u64,
    t: f64,
    /// Decimal resolution of the printed time, s.
    t_res: f64,
    a: f64,
    x: f64,
    v: f64,
}

#[derive(Debug, Clone, Copy)]
struct Previous {
    t: f64,
    x: f64,
    v: f64,
}

/// An incremental recording reader: rows come out in chunks, validated across chunk
/// boundaries exactly as a whole read validates them, with memory bounded by the chunk size
/// (plus 1025 rows read ahead at the start to find the sample rate).
///
/// Format: a header line naming the columns, then one row per sample, comma-separated.
/// Columns are found by name (`time_s`, `accel_mps2`, `position_m`, `speed_mps`); other
/// columns are ignored; whitespace around fields and names, blank lines, `#` comment lines
/// and a UTF-8 byte-order mark are tolerated. Field values are read with Rust's `f64`
/// parser (`1.5`, `-2e-3`, `NaN`, `inf`); an empty field is an error, not a missing value.
///
/// Which conditions are fatal and which are faults is listed in the crate docs. After an
/// error the reader yields nothing more.
pub struct RecordingReader<R: Read> {
    csv: csv::Reader<LineCounter<R>>,
    record: ByteRecord,
    origin: Origin,
    cols: Columns,
    header: Vec<String>,
    opts: ReadOptions,
    source: PositionSource,
    dt: f64,
    pending: VecDeque<RawRow>,
    raw_prev: Option<f64>,
    prev: Option<Previous>,
    t_res: f64,
    t0: f64,
    x0: f64,
    max_x: f64,
    index: usize,
    scanner: FaultScanner,
    eof: bool,
    finished: bool,
    deferred: Option<IoError>,
}

impl RecordingReader<File> {
    /// Opens a recording file; errors name the file.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<RecordingReader<File>, IoError> {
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
    /// Reads the header and the first 1025 rows (to find the sample rate), so header
    /// errors, a recording of fewer than 2 rows and errors in those rows surface here.
    pub fn new(reader: R, opts: &ReadOptions) -> Result<RecordingReader<R>, IoError> {
        RecordingReader::with_origin(reader, Origin::default(), opts)
    }

    fn with_origin(
        reader: R,
        origin: Origin,
        opts: &ReadOptions,
    ) -> Result<RecordingReader<R>, IoError> {
        opts.validate()?;
        let mut csv = csv_reader(reader);
        let header = read_header(&mut csv, &origin)?;
        let find = |name: &'static str| find_column(&header, name, &origin);
        let cols = Columns {
            time: find(columns::TIME)?.ok_or_else(|| missing(columns::TIME, &header, &origin))?,
            accel: find(columns::ACCEL)?
                .ok_or_else(|| missing(columns::ACCEL, &header, &origin))?,
            position: find(columns::POSITION)?,
            speed: find(columns::SPEED)?,
        };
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
        let mut reader = RecordingReader {
            csv,
            record: ByteRecord::new(),
            origin,
            cols,
            header,
            opts: opts.clone(),
            source,
            dt: f64::NAN,
            pending: VecDeque::with_capacity(CALIBRATION_INTERVALS + 1),
            raw_prev: None,
            prev: None,
            t_res: f64::INFINITY,
            t0: f64::NAN,
            x0: f64::NAN,
            max_x: f64::NEG_INFINITY,
            index: 0,
            // Replaced once the sample interval is known; the interval here only has to be
            // valid.
            scanner: FaultScanner::new(1.0, opts.faults.clone())?,
            eof: false,
            finished: false,
            deferred: None,
        };
        while reader.pending.len() <= CALIBRATION_INTERVALS {
            match reader.read_raw()? {
                Some(row) => reader.pending.push_back(row),
                None => {
                    reader.eof = true;
                    break;
                }
            }
        }
        if reader.pending.len() < 2 {
            return Err(IoError::TooFewRows {
                origin: reader.origin.clone(),
                rows: reader.pending.len(),
                needed: 2,
            });
        }
        reader.dt = calibrate_interval(&reader.pending, opts.jitter_tolerance);
        reader.scanner = FaultScanner::new(reader.dt, opts.faults.clone())?;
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
        };
        while let Some(chunk) = self.next_chunk(1 << 16)? {
            rec.time_s.extend_from_slice(&chunk.time_s);
            rec.accel_mps2.extend_from_slice(&chunk.accel_mps2);
            rec.position_m.extend_from_slice(&chunk.position_m);
            if let (Some(all), Some(part)) = (&mut rec.speed_mps, &chunk.speed_mps) {
                all.extend_from_slice(part);
            }
            rec.faults.extend(chunk.faults);
        }
        sort_faults(&mut rec.faults);
        Ok(rec)
    }

    fn fill(&mut self, chunk: &mut Chunk, max_rows: usize) -> Result<(), IoError> {
        while chunk.len() < max_rows {
            let raw = match self.pending.pop_front() {
                Some(r) => r,
                None if self.eof => break,
                None => match self.read_raw()? {
                    Some(r) => r,
                    None => {
                        self.eof = true;
                        break;
                    }
                },
            };
            self.process(raw, chunk)?;
        }
        // Look one row ahead so that the chunk holding the last row knows it is the last
        // and carries the faults still open at the end of the file.
        if self.pending.is_empty() && !self.eof {
            match self.read_raw() {
                Ok(Some(r)) => self.pending.push_back(r),
                Ok(None) => self.eof = true,
                Err(e) => self.deferred = Some(e),
            }
        }
        chunk.faults = self.scanner.take_faults();
        if self.eof && self.pending.is_empty() {
            self.finished = true;
            chunk.faults.extend(self.scanner.finish());
            sort_faults(&mut chunk.faults);
            chunk.settled_end = self.index;
            if !self.scanner.has_moved() {
                let last_t = self.prev.map_or(self.t0, |p| p.t);
                return Err(IoError::NeverMoves {
                    origin: self.origin.clone(),
                    travel_m: self.max_x - self.x0,
                    duration_s: last_t - self.t0,
                    stop_speed_mps: self.opts.faults.stop_speed_mps,
                });
            }
        } else {
            chunk.settled_end = self.scanner.settled_end();
        }
        Ok(())
    }

    fn process(&mut self, raw: RawRow, chunk: &mut Chunk) -> Result<(), IoError> {
        self.t_res = self.t_res.min(raw.t_res);
        let x = match self.prev {
            None => {
                self.t0 = raw.t;
                match self.source {
                    PositionSource::Column => raw.x,
                    _ => self.opts.initial_position_m,
                }
            }
            Some(p) => {
                let interval = raw.t - p.t;
                if interval <= self.scanner.gap_threshold_s() {
                    // Rounding the printed times moves an interval by up to half a
                    // resolution step at each end; the f64 spacing at t covers the rest.
                    // The finest resolution seen so far is the column's: fixed-decimal
                    // files print every time with one resolution, while shortest
                    // round-trip output prints exact values, some of them short (`6`).
                    let tolerance = self.opts.jitter_tolerance * self.dt
                        + self.t_res
                        + 4.0 * f64::EPSILON * raw.t.abs();
                    if (interval - self.dt).abs() > tolerance {
                        return Err(IoError::NonUniformSampleRate {
                            origin: self.origin.clone(),
                            line: raw.line,
                            interval_s: interval,
                            expected_s: self.dt,
                            tolerance_s: tolerance,
                            gap_threshold_s: self.scanner.gap_threshold_s(),
                        });
                    }
                }
                match self.source {
                    PositionSource::Column => raw.x,
                    PositionSource::IntegratedSpeed => p.x + 0.5 * (p.v + raw.v) * interval,
                    PositionSource::ConstantSpeed(v) => {
                        self.opts.initial_position_m + v * (raw.t - self.t0)
                    }
                }
            }
        };
        if self.prev.is_none() {
            self.x0 = x;
        }
        self.max_x = self.max_x.max(x);
        self.scanner.push(raw.t, raw.a, x);
        chunk.time_s.push(raw.t);
        chunk.accel_mps2.push(raw.a);
        chunk.position_m.push(x);
        if let Some(v) = &mut chunk.speed_mps {
            v.push(raw.v);
        }
        self.prev = Some(Previous {
            t: raw.t,
            x,
            v: raw.v,
        });
        self.index += 1;
        Ok(())
    }

    fn read_raw(&mut self) -> Result<Option<RawRow>, IoError> {
        loop {
            match self.csv.read_byte_record(&mut self.record) {
                Ok(true) => {}
                Ok(false) => return Ok(None),
                Err(e) => return Err(csv_error(e, &self.origin)),
            }
            if is_blank(&self.record) {
                continue;
            }
            let line = record_line(&mut self.csv);
            let rec = &self.record;
            let origin = &self.origin;
            let (t, t_text) = field_number(rec, self.cols.time, columns::TIME, line, origin)?;
            if !t.is_finite() {
                return Err(non_finite(origin, line, columns::TIME, t));
            }
            if let Some(prev_t) = self.raw_prev {
                if t <= prev_t {
                    return Err(IoError::TimeNotIncreasing {
                        origin: origin.clone(),
                        line,
                        previous_s: prev_t,
                        time_s: t,
                    });
                }
            }
            let t_res = decimal_resolution(t_text);
            let (a, _) = field_number(rec, self.cols.accel, columns::ACCEL, line, origin)?;
            let x = match self.cols.position {
                Some(i) => {
                    let (x, _) = field_number(rec, i, columns::POSITION, line, origin)?;
                    if !x.is_finite() {
                        return Err(non_finite(origin, line, columns::POSITION, x));
                    }
                    x
                }
                None => f64::NAN,
            };
            let v = match self.cols.speed {
                Some(i) => {
                    let (v, _) = field_number(rec, i, columns::SPEED, line, origin)?;
                    if !v.is_finite() {
                        return Err(non_finite(origin, line, columns::SPEED, v));
                    }
                    v
                }
                None => f64::NAN,
            };
            self.raw_prev = Some(t);
            return Ok(Some(RawRow {
                line,
                t,
                t_res,
                a,
                x,
                v,
            }));
        }
    }
}

/// The sample interval from the calibration rows: the mean of the intervals that pass the
/// jitter check against the median interval. The median alone would not do: with times
/// rounded to a few digits it is one of two rounded values, while the mean of those
/// converges on the true interval. Gaps and jittery intervals are left out, so that they
/// are reported against the true interval.
fn calibrate_interval(rows: &VecDeque<RawRow>, jitter_tolerance: f64) -> f64 {
    let intervals: Vec<f64> = rows
        .iter()
        .zip(rows.iter().skip(1))
        .map(|(a, b)| b.t - a.t)
        .collect();
    let mut sorted = intervals.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let resolution = rows.iter().map(|r| r.t_res).fold(f64::INFINITY, f64::min);
    let band = jitter_tolerance * median + resolution;
    // The median itself is in the band, so the mean is over at least one interval.
    let kept: Vec<f64> = intervals
        .into_iter()
        .filter(|&d| (d - median).abs() <= band)
        .collect();
    kept.iter().sum::<f64>() / kept.len() as f64
}

/// Counts line breaks in the bytes the CSV parser reads, because the parser's own line
/// numbers skip comment lines and miscount `\r\n`. A line break is `\n`, or `\r` not
/// followed by `\n`. Only the breaks ahead of the last record are kept, so memory stays
/// bounded by the parser's buffer.
pub(crate) struct LineCounter<R> {
    inner: R,
    offset: u64,
    breaks: VecDeque<u64>,
    pending_cr: Option<u64>,
    lines_before: u64,
}

impl<R: Read> Read for LineCounter<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        for (i, &b) in buf[..n].iter().enumerate() {
            let pos = self.offset + i as u64;
            if let Some(cr) = self.pending_cr.take() {
                if b != b'\n' {
                    self.breaks.push_back(cr);
                }
            }
            if b == b'\n' {
                self.breaks.push_back(pos);
            } else if b == b'\r' {
                self.pending_cr = Some(pos);
            }
        }
        self.offset += n as u64;
        Ok(n)
    }
}

impl<R> LineCounter<R> {
    /// The 1-based line of the byte at `offset`. Offsets must not decrease between calls.
    fn line_of(&mut self, offset: u64) -> u64 {
        while self.breaks.front().is_some_and(|&b| b < offset) {
            self.breaks.pop_front();
            self.lines_before += 1;
        }
        1 + self.lines_before
    }
}

/// The file line of the record just read: that of its last byte (its terminator, or its
/// last character at the end of the file).
pub(crate) fn record_line<R: Read>(csv: &mut csv::Reader<LineCounter<R>>) -> u64 {
    let end = csv.position().byte().saturating_sub(1);
    csv.get_mut().line_of(end)
}

pub(crate) fn csv_reader<R: Read>(reader: R) -> csv::Reader<LineCounter<R>> {
    csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(LineCounter {
            inner: reader,
            offset: 0,
            breaks: VecDeque::new(),
            pending_cr: None,
            lines_before: 0,
        })
}

pub(crate) fn read_header<R: Read>(
    csv: &mut csv::Reader<LineCounter<R>>,
    origin: &Origin,
) -> Result<Vec<String>, IoError> {
    let headers = csv.byte_headers().map_err(|e| csv_error(e, origin))?;
    let mut names: Vec<String> = headers
        .iter()
        .map(|f| String::from_utf8_lossy(f).trim().to_string())
        .collect();
    if let Some(first) = names.first_mut() {
        if let Some(stripped) = first.strip_prefix('\u{feff}') {
            *first = stripped.trim().to_string();
        }
    }
    if names.iter().all(|n| n.is_empty()) {
        return Err(IoError::Empty {
            origin: origin.clone(),
        });
    }
    Ok(names)
}

pub(crate) fn find_column(
    header: &[String],
    name: &'static str,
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

pub(crate) fn missing(column: &'static str, header: &[String], origin: &Origin) -> IoError {
    IoError::MissingColumn {
        origin: origin.clone(),
        column,
        found: header.to_vec(),
    }
}

pub(crate) fn is_blank(record: &ByteRecord) -> bool {
    record.len() == 1 && record[0].is_empty()
}

pub(crate) fn csv_error(e: csv::Error, origin: &Origin) -> IoError {
    let line = e.position().map_or(0, |p| p.line());
    match e.into_kind() {
        csv::ErrorKind::Io(source) => IoError::Read {
            origin: origin.clone(),
            source,
        },
        other => IoError::Csv {
            origin: origin.clone(),
            line,
            message: format!("{other:?}"),
        },
    }
}

pub(crate) fn non_finite(origin: &Origin, line: u64, column: &'static str, value: f64) -> IoError {
    IoError::NonFinite {
        origin: origin.clone(),
        line,
        column,
        value,
    }
}

/// The number in field `index`, and its text.
pub(crate) fn field_number<'r>(
    record: &'r ByteRecord,
    index: usize,
    column: &'static str,
    line: u64,
    origin: &Origin,
) -> Result<(f64, &'r str), IoError> {
    let bytes = record.get(index).ok_or_else(|| IoError::ShortRow {
        origin: origin.clone(),
        line,
        column,
        fields: record.len(),
    })?;
    let invalid = || IoError::InvalidNumber {
        origin: origin.clone(),
        line,
        column,
        text: shorten(&String::from_utf8_lossy(bytes)),
    };
    let text = std::str::from_utf8(bytes).map_err(|_| invalid())?;
    let value = text.parse::<f64>().map_err(|_| invalid())?;
    Ok((value, text))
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

/// The step of the last printed digit of a decimal number: `0.000039` -> 1e-6,
/// `3.90625e-05` -> 1e-10, `12` -> 1.
fn decimal_resolution(text: &str) -> f64 {
    let (mantissa, exponent) = match text.find(['e', 'E']) {
        Some(i) => (&text[..i], text[i + 1..].parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let fraction_digits = match mantissa.find('.') {
        Some(i) => mantissa[i + 1..].len() as i32,
        None => 0,
    };
    10f64.powi(exponent.saturating_sub(fraction_digits))
}

#[cfg(test)]
mod tests {
    use super::decimal_resolution;

    #[test]
    fn resolution_of_printed_numbers() {
        // Powers of ten from powi are within an ulp or two; 1e-12 relative is far tighter
        // than any use (a tolerance) needs and far looser than the rounding.
        for (text, res) in [
            ("0.000039", 1e-6),
            ("3.90625e-05", 1e-10),
            ("12", 1.0),
            ("1.5E3", 100.0),
            ("-2.25", 0.01),
        ] {
            let got = decimal_resolution(text);
            assert!((got - res).abs() <= 1e-12 * res, "{text}: {got} vs {res}");
        }
    }
}
