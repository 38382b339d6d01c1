//! Recordings held in memory as columns (the arrays a numpy or pandas caller has), read
//! through the same checks, position sources and fault scan as a file.
//!
//! The columns are turned into the rows a CSV parser makes and handed to the shared
//! [`RecordingReader`] core, so an in-memory recording and the same data written as CSV
//! (shortest round-trip numbers, as Rust and Python print them) give the same samples,
//! faults and errors. As for Parquet, line numbers in errors are those of that CSV: the
//! header is line 1, sample `i` (0-based) is line `i + 2`.

use std::io::Read;

use crate::error::{IoError, Origin};
use crate::recording::{
    columns, non_finite, Block, BlockFn, ReadOptions, RecordingReader, RowSource,
};
use crate::resolution::note_resolution;

/// Rows made per refill: about what one CSV block or Parquet batch holds.
const BLOCK_ROWS: usize = 1 << 15;

/// Sample times of an in-memory recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleTimes<'a> {
    /// One time per sample, s, strictly increasing.
    Times(&'a [f64]),
    /// A uniform rate, Hz: sample `i` is at `i / rate` s.
    Rate(f64),
}

/// A recording held in memory: equal-length columns, in the units of the file columns
/// (`time_s` s, `accel_mps2` m/s^2, `position_m` m, `speed_mps` m/s).
///
/// Positions come from `position_m` when given, else from integrating `speed_mps`, else
/// from [`ReadOptions::constant_speed`], exactly as for a file with those columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrays<'a> {
    /// Sample times.
    pub time: SampleTimes<'a>,
    /// Vertical axle-box acceleration, m/s^2 (NaN runs are faults, as in a file).
    pub accel_mps2: &'a [f64],
    /// Track position, m.
    pub position_m: Option<&'a [f64]>,
    /// Vehicle speed, m/s.
    pub speed_mps: Option<&'a [f64]>,
}

/// The byte-source type of a [`RecordingReader`] over [`Arrays`]: the rows come from the
/// arrays, so as a byte source it is empty.
#[derive(Debug)]
pub struct ArraySource<'a> {
    arrays: Arrays<'a>,
    /// The next sample to hand out.
    next: usize,
    /// The finest printed time resolution so far, as the decimal exponent of the last digit.
    t_res_exp: i32,
}

impl Read for ArraySource<'_> {
    fn read(&mut self, _buf: &mut [u8]) -> std::io::Result<usize> {
        Ok(0)
    }
}

/// The rows of the next block of samples, up to the first bad one, and its error; `None`
/// after the last sample.
fn next_rows(source: &mut ArraySource<'_>, origin: &Origin) -> Result<Option<Block>, IoError> {
    let a = source.arrays;
    let n = a.accel_mps2.len();
    if source.next >= n {
        return Ok(None);
    }
    let (lo, end) = (source.next, (source.next + BLOCK_ROWS).min(n));
    let mut block = Block::new(0);
    // Sample `i` is line `i + 2` of the same data as CSV.
    block.marks.push((0, lo as u64 + 2));
    match a.time {
        SampleTimes::Times(t) => block.t.extend_from_slice(&t[lo..end]),
        SampleTimes::Rate(fs) => block.t.extend((lo..end).map(|i| i as f64 / fs)),
    }
    block.a.extend_from_slice(&a.accel_mps2[lo..end]);
    if let Some(p) = a.position_m {
        block.x.extend_from_slice(&p[lo..end]);
    }
    if let Some(v) = a.speed_mps {
        block.v.extend_from_slice(&v[lo..end]);
    }
    // The CSV reader's order: time, then position and speed must be finite.
    let value_at = |column: &[f64], k: usize| column.get(k).copied().unwrap_or(0.0);
    let bad = (0..block.len()).find(|&k| {
        !(block.t[k].is_finite()
            && value_at(&block.x, k).is_finite()
            && value_at(&block.v, k).is_finite())
    });
    source.next = end;
    if let Some(k) = bad {
        let (column, value) = [
            (columns::TIME, block.t[k]),
            (columns::POSITION, value_at(&block.x, k)),
            (columns::SPEED, value_at(&block.v, k)),
        ]
        .into_iter()
        .find(|(_, value)| !value.is_finite())
        .unwrap_or((columns::TIME, block.t[k]));
        block.error = Some(non_finite(origin, (lo + k) as u64 + 2, column, value));
        block.truncate(k);
        source.next = n;
    }
    block.t_res_exp.reserve(block.len());
    for &t in &block.t {
        note_resolution(&mut source.t_res_exp, t, false);
        block.t_res_exp.push(source.t_res_exp);
    }
    Ok(Some(block))
}

impl<'a> RecordingReader<ArraySource<'a>> {
    /// A reader over a recording held in memory; errors name no file.
    ///
    /// Columns of different lengths are [`IoError::ColumnLengths`]; a rate that is not
    /// finite and positive is [`IoError::InvalidOption`]. Everything else is checked as for
    /// a file (see [`RecordingReader`]): the first 1025 samples here, to find the sample
    /// rate, the rest as chunks are read.
    pub fn from_arrays(
        arrays: Arrays<'a>,
        opts: &ReadOptions,
    ) -> Result<RecordingReader<ArraySource<'a>>, IoError> {
        opts.validate()?;
        let n = arrays.accel_mps2.len();
        let mut lengths = vec![(columns::ACCEL, n)];
        if let SampleTimes::Times(t) = arrays.time {
            lengths.push((columns::TIME, t.len()));
        }
        lengths.extend(arrays.position_m.map(|p| (columns::POSITION, p.len())));
        lengths.extend(arrays.speed_mps.map(|v| (columns::SPEED, v.len())));
        if lengths.iter().any(|&(_, l)| l != n) {
            return Err(IoError::ColumnLengths { lengths });
        }
        if let SampleTimes::Rate(fs) = arrays.time {
            if !(fs.is_finite() && fs > 0.0) {
                return Err(IoError::InvalidOption {
                    option: "sample rate",
                    value: fs,
                    allowed: "> 0 Hz and finite",
                });
            }
        }
        let mut header = vec![columns::TIME.to_string(), columns::ACCEL.to_string()];
        if arrays.position_m.is_some() {
            header.push(columns::POSITION.to_string());
        }
        if arrays.speed_mps.is_some() {
            header.push(columns::SPEED.to_string());
        }
        let source = ArraySource {
            arrays,
            next: 0,
            t_res_exp: i32::MAX,
        };
        let rows: BlockFn<ArraySource<'a>> = next_rows;
        RecordingReader::from_source(
            RowSource::Arrays(source, rows),
            header,
            crate::text::Delimiter::Comma,
            Origin::default(),
            opts,
            f64::EPSILON,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read_recording_from_reader;

    /// A short recording with a NaN run and a dropout, as columns and as the CSV a writer
    /// prints (shortest round-trip numbers).
    fn columns_and_csv() -> (Vec<f64>, Vec<f64>, Vec<f64>, String) {
        let fs = 2000.0;
        let mut t = Vec::new();
        let mut a = Vec::new();
        let mut x = Vec::new();
        for i in 0..3000usize {
            let k = if i >= 2000 { i + 25 } else { i };
            t.push(k as f64 / fs);
            x.push(20.0 * k as f64 / fs);
            a.push(if (500..510).contains(&i) {
                f64::NAN
            } else {
                (i as f64 * 0.3).sin()
            });
        }
        let mut csv = String::from("time_s,accel_mps2,position_m\n");
        for i in 0..t.len() {
            csv.push_str(&format!("{},{},{}\n", t[i], a[i], x[i]));
        }
        (t, a, x, csv)
    }

    #[test]
    fn arrays_read_as_the_csv_of_the_same_data() {
        let (t, a, x, csv) = columns_and_csv();
        let opts = ReadOptions::default();
        let from_csv = read_recording_from_reader(csv.as_bytes(), &opts).unwrap();
        let arrays = Arrays {
            time: SampleTimes::Times(&t),
            accel_mps2: &a,
            position_m: Some(&x),
            speed_mps: None,
        };
        let from_arrays = RecordingReader::from_arrays(arrays, &opts)
            .unwrap()
            .read_to_end()
            .unwrap();
        assert_eq!(
            from_arrays.sample_rate_hz.to_bits(),
            from_csv.sample_rate_hz.to_bits()
        );
        assert_eq!(from_arrays.faults, from_csv.faults);
        assert!(from_csv.faults.len() >= 2, "{:?}", from_csv.faults);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&from_arrays.time_s), bits(&from_csv.time_s));
        assert_eq!(bits(&from_arrays.position_m), bits(&from_csv.position_m));
        assert_eq!(bits(&from_arrays.accel_mps2), bits(&from_csv.accel_mps2));
    }

    #[test]
    fn a_rate_gives_the_times_of_sample_over_rate() {
        let a: Vec<f64> = (0..2000).map(|i| (i as f64 * 0.1).sin()).collect();
        let arrays = Arrays {
            time: SampleTimes::Rate(1000.0),
            accel_mps2: &a,
            position_m: None,
            speed_mps: None,
        };
        let rec = RecordingReader::from_arrays(arrays, &ReadOptions::with_speed(10.0))
            .unwrap()
            .read_to_end()
            .unwrap();
        assert_eq!(rec.time_s[1234].to_bits(), (1234.0f64 / 1000.0).to_bits());
        // Positions from the constant speed: 10 m/s x t, to rounding of one product.
        assert!((rec.position_m[1999] - 19.99).abs() < 1e-12);
    }

    #[test]
    fn bad_columns_are_errors_naming_the_problem() {
        let a = vec![0.0; 100];
        let short = vec![0.0; 99];
        let e = RecordingReader::from_arrays(
            Arrays {
                time: SampleTimes::Rate(100.0),
                accel_mps2: &a,
                position_m: Some(&short),
                speed_mps: None,
            },
            &ReadOptions::default(),
        )
        .err()
        .unwrap();
        assert!(
            e.to_string().contains("accel_mps2: 100, position_m: 99"),
            "{e}"
        );
        let mut x: Vec<f64> = (0..100).map(f64::from).collect();
        x[7] = f64::NAN;
        let e = RecordingReader::from_arrays(
            Arrays {
                time: SampleTimes::Rate(100.0),
                accel_mps2: &a,
                position_m: Some(&x),
                speed_mps: None,
            },
            &ReadOptions::default(),
        )
        .err()
        .unwrap();
        // Sample 7 is line 9 of the same data as CSV.
        assert!(
            e.to_string().contains("line 9") && e.to_string().contains("position_m"),
            "{e}"
        );
        let e = RecordingReader::from_arrays(
            Arrays {
                time: SampleTimes::Rate(f64::NAN),
                accel_mps2: &a,
                position_m: None,
                speed_mps: None,
            },
            &ReadOptions::with_speed(1.0),
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("sample rate"), "{e}");
    }
}
