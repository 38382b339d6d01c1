//! Apache Parquet recordings (feature `parquet`): the columns of a CSV recording, read with
//! arrow-rs, through the same checks and fault scan as CSV.
//!
//! The reader turns record batches into the rows the CSV parser makes and hands them to the
//! shared [`RecordingReader`] core, so validation, sample-rate calibration, position
//! sources and faults cannot drift apart between the formats. What differs:
//!
//! - Columns must be float64 (double) or float32 (float); any other type is
//!   [`IoError::ColumnType`]. A null is an error like an empty CSV field
//!   ([`IoError::InvalidNumber`] with the text `null`).
//! - Line numbers in errors are those of the same data as CSV: the header is line 1, data
//!   row `i` (0-based) is line `i + 2`.
//! - The time resolution that widens the jitter tolerance is the decimal resolution the
//!   times have when printed shortest round-trip, as a CSV writer prints them: times that
//!   went through a `%.6f` CSV keep their 1 us steps and are accepted as the CSV was. For a
//!   float32 time column the relative tolerance is float32's spacing, so float32 times only
//!   work while that spacing (t * 1.2e-7 s) stays well below the sample interval: about the
//!   first minutes at 25.6 kHz. Store times as float64.
//!
//! Memory: record batches of 32 768 rows, read row group by row group, page by page, and
//! decoded on a thread of their own at most two batches ahead of the checks.
//!
//! arrow-rs panics on some damaged files (metadata that contradicts itself) instead of
//! returning an error. Those panics are caught and reported as [`IoError::Parquet`]; a
//! panic hook installed on first use keeps them off standard error while passing every
//! other panic to the hook that was there before.

use std::borrow::Cow;
use std::cell::Cell;
use std::fs::File;
use std::panic::AssertUnwindSafe;
use std::path::Path;
use std::sync::Once;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type};
use arrow_array::{Array, RecordBatch};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use parquet::arrow::ProjectionMask;

use crate::error::{IoError, Origin};
use crate::recording::{
    columns, find_column, non_finite, Block, ReadOptions, Recording, RecordingReader, RowSource,
    SLOTS,
};
use crate::resolution::note_resolution;
use crate::text::Delimiter;

/// Rows per record batch: about what one CSV block holds, so both formats need the same
/// memory.
const BATCH_ROWS: usize = 1 << 15;

/// Rows per row group written by [`write_recording_parquet`]: 1 Mi rows (24 MiB of three
/// float64 columns), pyarrow's default.
const WRITE_ROW_GROUP: usize = 1 << 20;

/// Writes a recording as Parquet: float64 columns `time_s`, `position_m`, `accel_mps2`
/// (s, m, m/s^2; the columns of [`crate::write_recording_csv`]), snappy-compressed, in row
/// groups of 1 Mi rows. [`read_recording_parquet`] reads back the same bits.
pub fn write_recording_parquet(
    path: &Path,
    time_s: &[f64],
    position_m: &[f64],
    accel_mps2: &[f64],
) -> Result<(), IoError> {
    use arrow_array::{ArrayRef, Float64Array};
    use arrow_schema::{Field, Schema};
    use parquet::arrow::ArrowWriter;
    use parquet::basic::Compression;
    use parquet::file::properties::WriterProperties;
    use std::sync::Arc;

    let lengths = [time_s.len(), position_m.len(), accel_mps2.len()];
    if lengths.iter().any(|&n| n != lengths[0]) {
        return Err(IoError::LengthMismatch {
            what: "a recording",
            lengths: lengths.to_vec(),
        });
    }
    let origin = Origin::file(path);
    let names = [columns::TIME, columns::POSITION, columns::ACCEL];
    let schema = Arc::new(Schema::new(
        names
            .iter()
            .map(|n| Field::new(*n, DataType::Float64, false))
            .collect::<Vec<_>>(),
    ));
    let file = File::create(path).map_err(|source| IoError::Write {
        origin: origin.clone(),
        source,
    })?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(WRITE_ROW_GROUP))
        .build();
    let write_error = |e: parquet::errors::ParquetError| IoError::Write {
        origin: origin.clone(),
        source: std::io::Error::other(e.to_string()),
    };
    let mut writer =
        ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(write_error)?;
    for start in (0..lengths[0]).step_by(WRITE_ROW_GROUP) {
        let end = (start + WRITE_ROW_GROUP).min(lengths[0]);
        let arrays: Vec<ArrayRef> = [time_s, position_m, accel_mps2]
            .iter()
            .map(|c| Arc::new(Float64Array::from(c[start..end].to_vec())) as ArrayRef)
            .collect();
        let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| IoError::Write {
            origin: origin.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        writer.write(&batch).map_err(write_error)?;
    }
    writer.close().map_err(write_error)?;
    Ok(())
}

/// Reads a whole Parquet recording (see [`RecordingReader::open_parquet`]).
pub fn read_recording_parquet(path: &Path, opts: &ReadOptions) -> Result<Recording, IoError> {
    RecordingReader::open_parquet(path, opts)?.read_to_end()
}

impl RecordingReader<File> {
    /// Opens a Parquet recording whatever its extension; errors name the file.
    ///
    /// Columns are found by name among the top-level fields (others are not read) and
    /// must be float64 or float32 ([`IoError::ColumnType`] otherwise); the checks and
    /// faults are those of CSV. Reads the schema and at least the first 1025 rows (to find
    /// the sample rate), so schema errors, a recording of fewer than 2 rows and errors in
    /// those rows surface here. An empty (0-byte) file is [`IoError::Empty`], as for CSV; a
    /// file arrow-rs cannot read (also a damaged one that makes arrow-rs panic) is
    /// [`IoError::Parquet`].
    ///
    /// A null is an error like an empty CSV field ([`IoError::InvalidNumber`] with the
    /// text `null`). Line numbers in errors are those of the same data as CSV: the header is
    /// line 1, data row `i` (0-based) line `i + 2`. The time resolution that widens the
    /// jitter tolerance is that of the times printed shortest round-trip, so times that
    /// went through a `%.6f` CSV read as that CSV did. A float32 time column is only precise
    /// enough while its spacing (t * 1.2e-7 s) stays well below the sample interval, about
    /// the first minutes at 25.6 kHz: store times as float64.
    pub fn open_parquet(path: &Path, opts: &ReadOptions) -> Result<RecordingReader<File>, IoError> {
        opts.validate()?;
        let origin = Origin::file(path);
        let read_error = |source| IoError::Read {
            origin: origin.clone(),
            source,
        };
        let file = File::open(path).map_err(read_error)?;
        if file.metadata().map_err(read_error)?.len() == 0 {
            return Err(IoError::Empty { origin });
        }
        let builder = catch_panic(|| ParquetRecordBatchReaderBuilder::try_new(file))
            .map_err(|message| IoError::Parquet {
                origin: origin.clone(),
                message,
            })?
            .map_err(|e| parquet_error(&origin, e))?;
        let schema = builder.schema().clone();
        let header: Vec<String> = schema
            .fields()
            .iter()
            .map(|f| f.name().trim().to_string())
            .collect();
        let mut roots = Vec::new();
        let mut single = [false; SLOTS];
        let names = opts.columns.slot_names();
        for (slot, name) in names.iter().enumerate() {
            if name.is_empty() {
                continue;
            }
            let Some(i) = find_column(&header, name, &origin)? else {
                continue;
            };
            single[slot] = match schema.field(i).data_type() {
                DataType::Float64 => false,
                DataType::Float32 => true,
                other => {
                    return Err(IoError::ColumnType {
                        origin,
                        column: name.clone(),
                        found: other.to_string(),
                    })
                }
            };
            if !roots.contains(&i) {
                roots.push(i);
            }
        }
        let mask = ProjectionMask::roots(builder.parquet_schema(), roots);
        let reader = catch_panic(|| {
            builder
                .with_projection(mask)
                .with_batch_size(BATCH_ROWS)
                .build()
        })
        .map_err(|message| IoError::Parquet {
            origin: origin.clone(),
            message,
        })?
        .map_err(|e| parquet_error(&origin, e))?;
        let time_eps = if single[0] {
            f64::from(f32::EPSILON)
        } else {
            f64::EPSILON
        };
        let decoder = Decoder {
            reader,
            rows: 0,
            time_single: single[0],
            t_res_exp: i32::MAX,
            done: false,
            names,
        };
        let batches = BatchRows::spawn(decoder, origin.clone());
        RecordingReader::from_source(
            RowSource::Parquet(Box::new(batches)),
            header,
            Delimiter::Comma,
            origin,
            opts,
            time_eps,
        )
    }
}

thread_local! {
    /// Set while this thread runs arrow-rs code whose panics are caught.
    static CATCHING: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`, turning a panic into its message (the file is damaged). Panics inside are
/// kept off standard error; see the module docs.
fn catch_panic<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CATCHING.with(Cell::get) {
                previous(info);
            }
        }));
    });
    let was = CATCHING.with(|c| c.replace(true));
    let result = std::panic::catch_unwind(AssertUnwindSafe(f));
    CATCHING.with(|c| c.set(was));
    result.map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown failure".to_string());
        format!("the file is damaged ({what})")
    })
}

fn parquet_error(origin: &Origin, e: parquet::errors::ParquetError) -> IoError {
    IoError::Parquet {
        origin: origin.clone(),
        message: e.to_string(),
    }
}

/// Blocks decoded to columns waiting for the reader: two, so that decoding one batch
/// overlaps the checks and the fault scan of the one before.
const DECODED_AHEAD: usize = 2;

/// A message from the decoding thread: a block, the end of the file, or an error.
type Decoded = Result<Option<Block>, IoError>;

/// Record batches turned into rows on a thread of their own (decompressing and decoding
/// the pages is most of a Parquet read), handed over in order.
pub(crate) struct BatchRows {
    blocks: std::sync::mpsc::Receiver<Decoded>,
    done: bool,
    origin: Origin,
}

impl BatchRows {
    /// Starts decoding. The thread stops after the end of the file or the first error, or
    /// when the receiving side is dropped.
    fn spawn(mut decoder: Decoder, origin: Origin) -> BatchRows {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Decoded>(DECODED_AHEAD);
        let thread_origin = origin.clone();
        std::thread::spawn(move || loop {
            let next = decoder.next_block(&thread_origin);
            let last = !matches!(&next, Ok(Some(b)) if b.error.is_none());
            if tx.send(next).is_err() || last {
                break;
            }
        });
        BatchRows {
            blocks: rx,
            done: false,
            origin,
        }
    }

    /// The rows of the next record batch as columns, up to its first bad row, with the
    /// error of that row; `None` at the end of the file.
    pub(crate) fn next_block(&mut self) -> Result<Option<Block>, IoError> {
        if self.done {
            return Ok(None);
        }
        let next = self.blocks.recv().unwrap_or_else(|_| {
            // The thread ends only after sending the end or an error.
            Err(IoError::Parquet {
                origin: self.origin.clone(),
                message: "the decoding thread stopped before the end of the file".to_string(),
            })
        });
        if !matches!(&next, Ok(Some(b)) if b.error.is_none()) {
            self.done = true;
        }
        next
    }
}

/// Record batches turned into rows.
struct Decoder {
    reader: ParquetRecordBatchReader,
    /// Data rows read so far.
    rows: u64,
    time_single: bool,
    /// The finest printed time resolution so far (see the module docs), as the decimal
    /// exponent of the last digit.
    t_res_exp: i32,
    done: bool,
    /// The column of each slot (time, first channel, position, speed, extra channels),
    /// empty for none.
    names: Vec<String>,
}

/// One column of a batch as f64 values, and the array when it has nulls.
struct Values<'a> {
    values: Cow<'a, [f64]>,
    nulls: Option<&'a dyn Array>,
}

impl<'a> Values<'a> {
    fn of(batch: &'a RecordBatch, name: &str) -> Option<Values<'a>> {
        let array = batch.column_by_name(name)?;
        let values = if let Some(a) = array.as_primitive_opt::<Float64Type>() {
            Cow::Borrowed(a.values().as_ref())
        } else {
            // The schema check admits only float64 and float32.
            let a = array.as_primitive_opt::<Float32Type>()?;
            Cow::Owned(a.values().iter().map(|&v| f64::from(v)).collect())
        };
        Some(Values {
            values,
            nulls: (array.null_count() > 0).then_some(array.as_ref()),
        })
    }

    fn get(&self, i: usize) -> Option<f64> {
        match self.nulls {
            Some(a) if a.is_null(i) => None,
            _ => Some(self.values[i]),
        }
    }

    /// The first row before `end` that is null or not finite.
    fn first_bad(&self, end: usize) -> Option<usize> {
        match self.nulls {
            None => self.values[..end].iter().position(|v| !v.is_finite()),
            Some(_) => (0..end).find(|&i| self.get(i).is_none_or(|v| !v.is_finite())),
        }
    }

    /// Rows `..end` appended to `out`, a null as NaN (a missing acceleration sample).
    fn extend_into(&self, out: &mut Vec<f64>, end: usize) {
        match self.nulls {
            None => out.extend_from_slice(&self.values[..end]),
            Some(_) => out.extend((0..end).map(|i| self.get(i).unwrap_or(f64::NAN))),
        }
    }
}

impl Decoder {
    /// The rows of the next record batch as columns, up to its first bad row, with the
    /// error of that row; `None` at the end of the file.
    fn next_block(&mut self, origin: &Origin) -> Result<Option<Block>, IoError> {
        if self.done {
            return Ok(None);
        }
        let next = catch_panic(|| self.reader.next())
            .unwrap_or_else(|message| Some(Err(arrow_schema::ArrowError::ParquetError(message))));
        let batch = match next {
            None => {
                self.done = true;
                return Ok(None);
            }
            Some(Err(e)) => {
                self.done = true;
                let message = match e {
                    arrow_schema::ArrowError::ParquetError(m) => m,
                    other => other.to_string(),
                };
                return Err(IoError::Parquet {
                    origin: origin.clone(),
                    message,
                });
            }
            Some(Ok(batch)) => batch,
        };
        let cols: Vec<Option<Values>> = self
            .names
            .iter()
            .map(|n| (!n.is_empty()).then(|| Values::of(&batch, n)).flatten())
            .collect();
        let n = batch.num_rows();
        let extra_channels = self.names[4..].iter().take_while(|n| !n.is_empty()).count();
        let mut block = Block::new(extra_channels);
        // Data row `i` (0-based) is line `i + 2` of the same data as CSV.
        block.marks.push((0, self.rows + 2));
        // The first row with a null or a value that is not finite in time, position or
        // speed: the rows before it are read, it is the error.
        let mut good = n;
        for slot in [0, 2, 3] {
            if let Some(bad) = cols[slot].as_ref().and_then(|c| c.first_bad(good)) {
                good = bad;
            }
        }
        if good < n {
            self.done = true;
            let line = self.rows + good as u64 + 2;
            // Checked in the CSV reader's order: each used column's field, then finiteness
            // of time, position and speed.
            let null = [0, 2, 3]
                .into_iter()
                .find(|&slot| cols[slot].as_ref().is_some_and(|c| c.get(good).is_none()));
            block.error = Some(match null {
                Some(slot) => IoError::InvalidNumber {
                    origin: origin.clone(),
                    line,
                    column: self.names[slot].clone(),
                    text: "null".to_string(),
                },
                None => {
                    let (slot, value) = [0, 2, 3]
                        .into_iter()
                        .filter_map(|slot| Some((slot, cols[slot].as_ref()?.get(good)?)))
                        .find(|(_, v)| !v.is_finite())
                        .unwrap_or((0, f64::NAN));
                    non_finite(origin, line, &self.names[slot], value)
                }
            });
        }
        let columns = [
            (0, &mut block.t),
            (1, &mut block.a),
            (2, &mut block.x),
            (3, &mut block.v),
        ];
        for (slot, out) in columns {
            if let Some(c) = &cols[slot] {
                c.extend_into(out, good);
            }
        }
        for (k, out) in block.extra.iter_mut().enumerate() {
            if let Some(c) = &cols[4 + k] {
                c.extend_into(out, good);
            } else {
                out.resize(good, f64::NAN);
            }
        }
        block.t_res_exp.reserve(good);
        for k in 0..good {
            let t = block.t[k];
            self.note_resolution(t);
            block.t_res_exp.push(self.t_res_exp);
        }
        self.rows += n as u64;
        Ok(Some(block))
    }

    /// Lowers the finest time resolution when `t` prints with a finer last digit. Cheap
    /// when it does not (one multiply, round and divide), which is nearly every row: the
    /// finest resolution settles within the first rows.
    fn note_resolution(&mut self, t: f64) {
        note_resolution(&mut self.t_res_exp, t, self.time_single);
    }
}
