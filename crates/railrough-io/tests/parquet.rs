//! Parquet recordings read exactly as the CSV of the same data: values, sample rate, faults
//! and errors (feature `parquet`).
#![cfg(feature = "parquet")]

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{ArrayRef, Float32Array, Float64Array, Int64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use railrough_io::{
    read_recording, read_recording_parquet, write_recording_parquet, FaultKind, IoError,
    PositionSource, ReadOptions, Recording, RecordingFormat, RecordingReader,
};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("railrough-io-parquet-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A column to write: name and values, float64 or float32, with optional nulls.
enum Col {
    F64(&'static str, Vec<Option<f64>>),
    F32(&'static str, Vec<Option<f32>>),
    I64(&'static str, Vec<i64>),
}

fn write_parquet(path: &Path, cols: Vec<Col>, compression: Compression, row_group: usize) {
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for c in cols {
        match c {
            Col::F64(name, v) => {
                fields.push(Field::new(name, DataType::Float64, true));
                arrays.push(Arc::new(Float64Array::from(v)));
            }
            Col::F32(name, v) => {
                fields.push(Field::new(name, DataType::Float32, true));
                arrays.push(Arc::new(Float32Array::from(v)));
            }
            Col::I64(name, v) => {
                fields.push(Field::new(name, DataType::Int64, false));
                arrays.push(Arc::new(Int64Array::from(v)));
            }
        }
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), arrays).unwrap();
    let props = WriterProperties::builder()
        .set_compression(compression)
        .set_max_row_group_row_count(Some(row_group))
        .build();
    let mut w = ArrowWriter::try_new(File::create(path).unwrap(), schema, Some(props)).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
}

fn some<T: Copy>(v: &[T]) -> Vec<Option<T>> {
    v.iter().copied().map(Some).collect()
}

/// A recording at 25.6 kHz and 20 m/s with every fault kind: a dropout, a NaN run, a clipped
/// run, a stop and a reversing position. Columns: time, accel, position.
fn faulty() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let fs = 25_600.0;
    let n = 20_000;
    let mut t = Vec::with_capacity(n);
    let mut a = Vec::with_capacity(n);
    let mut x = Vec::with_capacity(n);
    let mut pos = 0.0;
    let mut k = 0usize;
    for i in 0..n {
        // 30 samples missing after sample 3000.
        if i == 3000 {
            k += 30;
        }
        let time = k as f64 / fs;
        let speed = if (9000..14_000).contains(&i) {
            0.0
        } else {
            20.0
        };
        if i > 0 {
            pos += speed / fs;
        }
        // Reversing: 50 samples 0.1 m back.
        let xi = if (15_000..15_050).contains(&i) {
            pos - 0.1
        } else {
            pos
        };
        let ai = match i {
            5000..=5009 => f64::NAN,
            7000..=7039 => 9.81,
            _ => (i as f64 * 0.37).sin() + 0.2 * (i as f64 * 1.9).cos(),
        };
        t.push(time);
        a.push(ai);
        x.push(xi);
        k += 1;
    }
    (t, a, x)
}

fn csv_text(header: &str, cols: &[&[f64]]) -> String {
    let mut s = format!("{header}\n");
    for i in 0..cols[0].len() {
        let row: Vec<String> = cols.iter().map(|c| format!("{}", c[i])).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Bit-for-bit equality (NaN accelerations included, which `==` would not allow).
fn assert_same(p: &Recording, c: &Recording) {
    assert_eq!(bits(&p.time_s), bits(&c.time_s));
    assert_eq!(bits(&p.accel_mps2), bits(&c.accel_mps2));
    assert_eq!(bits(&p.position_m), bits(&c.position_m));
    assert_eq!(p.sample_rate_hz.to_bits(), c.sample_rate_hz.to_bits());
    assert_eq!(p.position_source, c.position_source);
    assert_eq!(
        p.speed_mps.as_deref().map(bits),
        c.speed_mps.as_deref().map(bits)
    );
    assert_eq!(p.faults, c.faults);
}

#[test]
fn parquet_reads_exactly_as_the_csv_of_the_same_data() {
    let (t, a, x) = faulty();
    let d = dir();
    let csv = d.join("faulty.csv");
    std::fs::write(
        &csv,
        csv_text("time_s,accel_mps2,position_m", &[&t, &a, &x]),
    )
    .unwrap();
    let from_csv = read_recording(&csv, &ReadOptions::default()).unwrap();
    let kinds: Vec<FaultKind> = from_csv.faults.iter().map(|f| f.kind).collect();
    for k in [
        FaultKind::Gap,
        FaultKind::NonFinite,
        FaultKind::Clipped,
        FaultKind::Stopped,
        FaultKind::Reversing,
    ] {
        assert!(kinds.contains(&k), "{k:?} missing from {kinds:?}");
    }
    for (name, compression, row_group) in [
        ("snappy.parquet", Compression::SNAPPY, 4096),
        ("zstd.pq", Compression::ZSTD(ZstdLevel::default()), 1 << 20),
        ("plain.PARQUET", Compression::UNCOMPRESSED, 777),
    ] {
        let path = d.join(name);
        // Column order differs from the CSV's and an extra column is ignored.
        write_parquet(
            &path,
            vec![
                Col::F64("position_m", some(&x)),
                Col::I64("counter", (0..t.len() as i64).collect()),
                Col::F64("accel_mps2", some(&a)),
                Col::F64("time_s", some(&t)),
            ],
            compression,
            row_group,
        );
        assert_eq!(RecordingFormat::from_path(&path), RecordingFormat::Parquet);
        let p = read_recording_parquet(&path, &ReadOptions::default()).unwrap();
        assert_same(&p, &from_csv);
        // read_recording picks the format by extension.
        assert_same(
            &read_recording(&path, &ReadOptions::default()).unwrap(),
            &from_csv,
        );

        // Streamed in chunks that do not line up with batches or row groups.
        let mut r = RecordingReader::open(&path, &ReadOptions::default()).unwrap();
        let (mut times, mut faults, mut next) = (Vec::new(), Vec::new(), 0);
        while let Some(c) = r.next_chunk(1234).unwrap() {
            assert_eq!(c.first_index, next);
            next = c.end_index();
            times.extend_from_slice(&c.time_s);
            faults.extend(c.faults);
        }
        assert_eq!(bits(&times), bits(&from_csv.time_s));
        faults.sort_by_key(|f| (f.start_index, f.end_index, f.kind));
        assert_eq!(faults, from_csv.faults);
    }
}

#[test]
fn float32_columns_and_speed_only_recordings_read_as_their_csv() {
    let (t, a, x) = faulty();
    let n = 4000;
    let a32: Vec<f32> = a[..n].iter().map(|&v| v as f32).collect();
    let v32: Vec<f32> = (0..n).map(|i| 20.0 + (i as f32 * 0.01).sin()).collect();
    let d = dir();
    let path = d.join("f32.parquet");
    write_parquet(
        &path,
        vec![
            Col::F64("time_s", some(&t[..n])),
            Col::F32("accel_mps2", some(&a32)),
            Col::F32("speed_mps", some(&v32)),
        ],
        Compression::SNAPPY,
        1000,
    );
    let p = read_recording_parquet(&path, &ReadOptions::default()).unwrap();
    assert_eq!(p.position_source, PositionSource::IntegratedSpeed);
    // The CSV holds the float32 values widened to f64, printed shortest round-trip.
    let a64: Vec<f64> = a32.iter().map(|&v| f64::from(v)).collect();
    let v64: Vec<f64> = v32.iter().map(|&v| f64::from(v)).collect();
    let csv = d.join("f32.csv");
    std::fs::write(
        &csv,
        csv_text("time_s,accel_mps2,speed_mps", &[&t[..n], &a64, &v64]),
    )
    .unwrap();
    assert_same(&p, &read_recording(&csv, &ReadOptions::default()).unwrap());
    let _ = x;

    // A float32 time column over the first 0.1 s: its spacing (1e-8 s) is far below the
    // 39 us interval, so it reads; positions from a constant speed.
    let m = 2560;
    let t32: Vec<f32> = (0..m).map(|i| i as f32 / 25_600.0).collect();
    let path = d.join("t32.parquet");
    write_parquet(
        &path,
        vec![
            Col::F32("time_s", some(&t32)),
            Col::F32("accel_mps2", some(&a32[..m])),
        ],
        Compression::SNAPPY,
        1 << 20,
    );
    let p = read_recording_parquet(&path, &ReadOptions::with_speed(20.0)).unwrap();
    assert_eq!(p.len(), m);
    assert_eq!(p.position_source, PositionSource::ConstantSpeed(20.0));
    // float32 times: the interval is known to float32 precision (1e-7 relative).
    assert!((p.sample_rate_hz / 25_600.0 - 1.0).abs() < 1e-5);
}

#[test]
fn times_rounded_to_microseconds_read_as_the_printed_csv_did() {
    // `%.6f` times at 25.6 kHz: intervals jitter by 1 us steps, accepted because the times
    // print with 1 us resolution, in the CSV and in a Parquet file made from it.
    let n = 3000;
    let mut text = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..n {
        let t = i as f64 / 25_600.0;
        text.push_str(&format!("{t:.6},{},{:.6}\n", (i as f64).sin(), 20.0 * t));
    }
    let d = dir();
    let csv = d.join("us.csv");
    std::fs::write(&csv, &text).unwrap();
    let c = read_recording(&csv, &ReadOptions::default()).unwrap();
    let path = d.join("us.parquet");
    write_parquet(
        &path,
        vec![
            Col::F64("time_s", some(&c.time_s)),
            Col::F64("accel_mps2", some(&c.accel_mps2)),
            Col::F64("position_m", some(&c.position_m)),
        ],
        Compression::SNAPPY,
        1 << 20,
    );
    assert_same(
        &read_recording_parquet(&path, &ReadOptions::default()).unwrap(),
        &c,
    );
}

fn err(path: &Path, opts: &ReadOptions) -> (IoError, String) {
    let e = read_recording(path, opts).expect_err("the file should be rejected");
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn bad_parquet_inputs_are_clear_errors_with_the_csv_line() {
    let d = dir();
    let n = 2000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 1000.0).collect();
    let a: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let x: Vec<f64> = t.iter().map(|t| 10.0 * t).collect();
    let opts = ReadOptions::default();

    // An integer time column: the column, its type and what is allowed.
    let path = d.join("int.parquet");
    write_parquet(
        &path,
        vec![
            Col::I64("time_s", (0..n as i64).collect()),
            Col::F64("accel_mps2", some(&a)),
            Col::F64("position_m", some(&x)),
        ],
        Compression::SNAPPY,
        1 << 20,
    );
    let (e, msg) = err(&path, &opts);
    assert!(
        matches!(
            e,
            IoError::ColumnType {
                ref column,
                ..
            } if column == "time_s"
        ),
        "{e:?}"
    );
    assert!(msg.contains("Int64") && msg.contains("float64"), "{msg}");
    assert!(msg.contains("int.parquet"), "{msg}");

    // A null acceleration is a missing sample, as an empty CSV field: NaN and a fault.
    let mut an = some(&a);
    an[1500] = None;
    let path = d.join("null.parquet");
    write_parquet(
        &path,
        vec![
            Col::F64("time_s", some(&t)),
            Col::F64("accel_mps2", an),
            Col::F64("position_m", some(&x)),
        ],
        Compression::SNAPPY,
        700,
    );
    let rec = read_recording_parquet(&path, &opts).unwrap();
    assert!(rec.accel_mps2[1500].is_nan());
    assert_eq!(rec.accel_mps2[1499].to_bits(), a[1499].to_bits());
    assert!(
        rec.faults
            .iter()
            .any(|f| f.kind == railrough_io::FaultKind::NonFinite && f.start_index == 1500),
        "{:?}",
        rec.faults
    );
    // A null time is an error on the line the CSV would have (row 1500 -> line 1502).
    let mut tn = some(&t);
    tn[1500] = None;
    let path = d.join("null-time.parquet");
    write_parquet(
        &path,
        vec![
            Col::F64("time_s", tn),
            Col::F64("accel_mps2", some(&a)),
            Col::F64("position_m", some(&x)),
        ],
        Compression::SNAPPY,
        700,
    );
    let (e, msg) = err(&path, &opts);
    assert!(
        matches!(
            e,
            IoError::InvalidNumber {
                line: 1502,
                ref column,
                ..
            } if column == "time_s"
        ),
        "{e:?}"
    );
    assert!(msg.contains("null"), "{msg}");

    // Time going backwards and a non-finite position: the same errors as the CSV.
    for (name, bad) in [("back", 0), ("inf", 1)] {
        let mut tb = t.clone();
        let mut xb = x.clone();
        if bad == 0 {
            tb[1700] = tb[1698];
        } else {
            xb[1200] = f64::INFINITY;
        }
        let path = d.join(format!("{name}.parquet"));
        write_parquet(
            &path,
            vec![
                Col::F64("time_s", some(&tb)),
                Col::F64("accel_mps2", some(&a)),
                Col::F64("position_m", some(&xb)),
            ],
            Compression::SNAPPY,
            1 << 20,
        );
        let csv = d.join(format!("{name}.csv"));
        std::fs::write(
            &csv,
            csv_text("time_s,accel_mps2,position_m", &[&tb, &a, &xb]),
        )
        .unwrap();
        let (pe, _) = err(&path, &opts);
        let (ce, _) = err(&csv, &opts);
        match (&pe, &ce) {
            (
                IoError::TimeNotIncreasing { line: p, .. },
                IoError::TimeNotIncreasing { line: c, .. },
            ) => assert_eq!((*p, *c), (1702, 1702)),
            (
                IoError::NonFinite {
                    line: p, column, ..
                },
                IoError::NonFinite { line: c, .. },
            ) if column == "position_m" => assert_eq!((*p, *c), (1202, 1202)),
            _ => panic!("{name}: parquet {pe:?}, csv {ce:?}"),
        }
    }

    // No acceleration column.
    let path = d.join("noaccel.parquet");
    write_parquet(
        &path,
        vec![
            Col::F64("time_s", some(&t)),
            Col::F64("position_m", some(&x)),
        ],
        Compression::SNAPPY,
        1 << 20,
    );
    let (e, _) = err(&path, &opts);
    assert!(
        matches!(
            e,
            IoError::MissingColumn {
                ref column,
                ..
            } if column == "accel_mps2"
        ),
        "{e:?}"
    );

    // A CSV file named .parquet, an empty file, a missing file.
    let path = d.join("text.parquet");
    std::fs::write(&path, "time_s,accel_mps2,position_m\n0,0,0\n").unwrap();
    let (e, msg) = err(&path, &opts);
    assert!(matches!(e, IoError::Parquet { .. }), "{e:?}");
    assert!(msg.starts_with(&format!("{}: cannot read the Parquet file", path.display())));
    let path = d.join("empty.parquet");
    std::fs::write(&path, "").unwrap();
    assert!(matches!(err(&path, &opts).0, IoError::Empty { .. }));
    let path = d.join("missing.parquet");
    assert!(matches!(err(&path, &opts).0, IoError::Read { .. }));

    // Fewer than 2 rows.
    let path = d.join("one.parquet");
    write_parquet(
        &path,
        vec![
            Col::F64("time_s", vec![Some(0.0)]),
            Col::F64("accel_mps2", vec![Some(0.0)]),
            Col::F64("position_m", vec![Some(0.0)]),
        ],
        Compression::SNAPPY,
        1 << 20,
    );
    assert!(matches!(
        err(&path, &opts).0,
        IoError::TooFewRows { rows: 1, .. }
    ));
}

#[test]
fn written_parquet_reads_back_the_same_bits() {
    let (t, a, x) = faulty();
    let d = dir();
    let path = d.join("written.parquet");
    write_recording_parquet(&path, &t, &x, &a).unwrap();
    let back = read_recording_parquet(&path, &ReadOptions::default()).unwrap();
    assert_eq!(bits(&back.time_s), bits(&t));
    assert_eq!(bits(&back.position_m), bits(&x));
    assert_eq!(bits(&back.accel_mps2), bits(&a));
    let e = write_recording_parquet(&path, &t, &x[1..], &a).unwrap_err();
    assert!(matches!(e, IoError::LengthMismatch { .. }), "{e:?}");
}
