//! Fuzzing the Parquet reader with proptest (feature `parquet`): nearly valid recordings
//! read exactly as their CSV does (same rows, faults and errors), and damaged files never
//! panic.
//!
//! Each property runs `RAILROUGH_FUZZ_CASES` cases (default 256, a few seconds in all).
//! A longer run:
//!
//! ```text
//! RAILROUGH_FUZZ_CASES=20000 cargo test --release -p railrough-io --features parquet --test fuzz_parquet
//! ```
#![cfg(feature = "parquet")]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::properties::WriterProperties;
use proptest::prelude::*;
use railrough_io::{read_recording, IoError, ReadOptions, Recording};

fn cases() -> u32 {
    std::env::var("RAILROUGH_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A fresh file name per case (cases of one process run one after another per property,
/// but the properties run in parallel).
fn scratch(ext: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!("railrough-io-fuzzpq-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(format!("{}.{ext}", N.fetch_add(1, Ordering::Relaxed)))
}

#[derive(Debug, Clone, Copy)]
enum Step {
    Normal,
    Gap(u8),
    Jitter(f64),
    Back,
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        3000 => Just(Step::Normal),
        10 => (2u8..20).prop_map(Step::Gap),
        2 => (-0.5f64..0.5).prop_map(Step::Jitter),
        1 => Just(Step::Back),
    ]
}

/// A value that is usually ordinary, sometimes NaN or infinite.
fn special(v: f64, pick: u8) -> f64 {
    match pick {
        1 => f64::NAN,
        2 => f64::INFINITY,
        3 => f64::NEG_INFINITY,
        _ => v,
    }
}

#[derive(Debug, Clone)]
struct Row {
    step: Step,
    accel: f64,
    hold: bool,
    speed: f64,
    /// Which column (0 time, 1 accel, 2 position, 3 speed) gets a special value, and which.
    special: Option<(usize, u8)>,
}

fn row() -> impl Strategy<Value = Row> {
    (
        step(),
        prop_oneof![10 => -50.0f64..50.0, 1 => Just(f64::NAN)],
        prop::bool::weighted(0.2),
        prop_oneof![10 => 5.0f64..30.0, 1 => Just(0.0), 1 => -5.0f64..0.0],
        prop::option::weighted(0.002, (0usize..4, 1u8..4)),
    )
        .prop_map(|(step, accel, hold, speed, special)| Row {
            step,
            accel,
            hold,
            speed,
            special,
        })
}

const NAMES: [&str; 4] = ["time_s", "accel_mps2", "position_m", "speed_mps"];

/// Columns of the recording: time, accel, position, speed at 1 kHz.
fn columns(rows: &[Row]) -> [Vec<f64>; 4] {
    let mut cols: [Vec<f64>; 4] = Default::default();
    let (mut t, mut x, mut a) = (0.0f64, 0.0f64, 0.0f64);
    let dt = 1e-3;
    for r in rows {
        t += match r.step {
            Step::Normal => dt,
            Step::Gap(k) => dt * f64::from(k),
            Step::Jitter(e) => dt * (1.0 + e),
            Step::Back => -dt,
        };
        x += r.speed * dt;
        if !r.hold {
            a = r.accel;
        }
        let mut v = [t, a, x, r.speed];
        if let Some((c, pick)) = r.special {
            v[c] = special(v[c], pick);
        }
        for (col, v) in cols.iter_mut().zip(v) {
            col.push(v);
        }
    }
    cols
}

fn write_csv(path: &Path, used: &[usize], cols: &[Vec<f64>; 4]) {
    let names: Vec<&str> = used.iter().map(|&c| NAMES[c]).collect();
    let mut s = names.join(",");
    s.push('\n');
    for i in 0..cols[0].len() {
        let fields: Vec<String> = used.iter().map(|&c| format!("{}", cols[c][i])).collect();
        s.push_str(&fields.join(","));
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

fn write_parquet(path: &Path, used: &[usize], cols: &[Vec<f64>; 4], row_group: usize) {
    let fields: Vec<Field> = used
        .iter()
        .map(|&c| Field::new(NAMES[c], DataType::Float64, false))
        .collect();
    let arrays: Vec<ArrayRef> = used
        .iter()
        .map(|&c| Arc::new(Float64Array::from(cols[c].clone())) as ArrayRef)
        .collect();
    let schema = Arc::new(Schema::new(fields));
    let props = WriterProperties::builder()
        .set_max_row_group_row_count(Some(row_group.max(1)))
        .build();
    let file = std::fs::File::create(path).unwrap();
    let mut w = ArrowWriter::try_new(file, schema.clone(), Some(props)).unwrap();
    if !cols[0].is_empty() {
        w.write(&RecordBatch::try_new(schema, arrays).unwrap())
            .unwrap();
    }
    w.close().unwrap();
}

/// The outcome without the file name, for comparing two files' results.
fn outcome(r: Result<Recording, IoError>, path: &Path) -> Result<Vec<Vec<u64>>, String> {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    match r {
        Ok(rec) => {
            let mut out = vec![
                bits(&rec.time_s),
                bits(&rec.accel_mps2),
                bits(&rec.position_m),
                vec![rec.sample_rate_hz.to_bits()],
            ];
            for f in &rec.faults {
                out.push(vec![
                    f.kind as u64,
                    f.start_index as u64,
                    f.end_index as u64,
                    f.start_m.to_bits(),
                    f.end_m.to_bits(),
                ]);
            }
            Ok(out)
        }
        Err(e) => Err(e.to_string().replace(&path.display().to_string(), "FILE")),
    }
}

/// Column sets: time and acceleration with some of position and speed, in any order.
fn used() -> impl Strategy<Value = Vec<usize>> {
    prop::sample::subsequence(vec![2usize, 3], 0..=2)
        .prop_map(|mut rest| {
            rest.extend([0, 1]);
            rest
        })
        .prop_shuffle()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn parquet_reads_as_the_csv_of_the_same_values(
        rows in prop::collection::vec(row(), 0..1500),
        used in used(),
        row_group in 1usize..2000,
        speed in prop::option::of(0.5f64..30.0),
    ) {
        let cols = columns(&rows);
        let csv = scratch("csv");
        let pq = scratch("parquet");
        write_csv(&csv, &used, &cols);
        write_parquet(&pq, &used, &cols, row_group);
        let opts = ReadOptions { constant_speed: speed, ..ReadOptions::default() };
        let c = outcome(read_recording(&csv, &opts), &csv);
        let p = outcome(read_recording(&pq, &opts), &pq);
        std::fs::remove_file(&csv).ok();
        std::fs::remove_file(&pq).ok();
        prop_assert_eq!(p, c);
    }

    #[test]
    fn damaged_parquet_files_never_panic(
        rows in prop::collection::vec(row(), 2..600),
        damage in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in prop::option::weighted(0.3, any::<prop::sample::Index>()),
    ) {
        let cols = columns(&rows);
        let path = scratch("parquet");
        write_parquet(&path, &[0, 1, 2], &cols, 256);
        let mut bytes = std::fs::read(&path).unwrap();
        for (at, value) in damage {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if let Some(at) = cut {
            let len = at.index(bytes.len());
            bytes.truncate(len);
        }
        std::fs::write(&path, &bytes).unwrap();
        if let Ok(rec) = read_recording(&path, &ReadOptions::default()) {
            prop_assert!(rec.len() >= 2);
            prop_assert!(rec.time_s.windows(2).all(|w| w[1] > w[0]));
            prop_assert!(rec.position_m.iter().all(|x| x.is_finite()));
        }
        std::fs::remove_file(&path).ok();
    }
}
