//! Writers round-trip through the readers, and the profile reader's checks.

use std::path::PathBuf;

use railrough_io::{
    read_profile_csv, read_profile_from_reader, read_recording, write_profile_csv, write_recording,
    write_recording_csv, IoError, PositionSource, ReadOptions,
};

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("railrough-io-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn recording_round_trips_bit_for_bit() {
    let dir = TempDir::new("rec");
    let path = dir.0.join("rec.csv");
    let fs = 25_600.0;
    let n = 4000;
    let time: Vec<f64> = (0..n).map(|i| 12.5 + i as f64 / fs).collect();
    let position: Vec<f64> = time.iter().map(|t| 1e3 + 0.1 + 19.7 * t).collect();
    let mut accel: Vec<f64> = (0..n)
        .map(|i| (i as f64 * 0.01).sin() * 10f64.powi((i % 40) as i32 - 20))
        .collect();
    accel[7] = f64::NAN;
    accel[8] = -0.0;
    accel[9] = 1e-310; // subnormal
    accel[10] = f64::MAX;
    write_recording_csv(&path, &time, &position, &accel).unwrap();
    let rec = read_recording(&path, &ReadOptions::default()).unwrap();
    assert_eq!(rec.position_source, PositionSource::Column);
    assert_eq!(bits(&rec.time_s), bits(&time));
    assert_eq!(bits(&rec.position_m), bits(&position));
    assert!(rec.accel_mps2[7].is_nan());
    for i in (0..n).filter(|&i| i != 7) {
        assert_eq!(rec.accel_mps2[i].to_bits(), accel[i].to_bits(), "row {i}");
    }
    let header = std::fs::read_to_string(&path).unwrap();
    assert!(header.starts_with("time_s,position_m,accel_mps2\n"));
}

#[test]
fn writer_rejects_columns_of_different_lengths() {
    let dir = TempDir::new("len");
    let e =
        write_recording_csv(&dir.0.join("x.csv"), &[0.0, 1.0], &[0.0], &[0.0, 1.0]).unwrap_err();
    assert!(
        matches!(&e, IoError::LengthMismatch { lengths, .. } if lengths == &[2, 1, 2]),
        "{e:?}"
    );
    let mut sink = Vec::new();
    assert!(write_recording(&mut sink, &[0.0], &[], &[0.0]).is_err());
    let e = write_profile_csv(&dir.0.join("p.csv"), &[0.0], &[0.0, 1.0]).unwrap_err();
    assert!(matches!(e, IoError::LengthMismatch { .. }), "{e:?}");
}

#[test]
fn unwritable_path_is_named() {
    let e = write_recording_csv(
        std::path::Path::new("/nonexistent/dir/out.csv"),
        &[0.0],
        &[0.0],
        &[0.0],
    )
    .unwrap_err();
    assert!(matches!(e, IoError::Write { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent/dir/out.csv"), "{e}");
}

#[test]
fn profile_round_trips_bit_for_bit() {
    let dir = TempDir::new("prof");
    let path = dir.0.join("rail.csv");
    let x: Vec<f64> = (0..1000).map(|i| i as f64 * 0.001 - 0.3).collect();
    let r: Vec<f64> = x.iter().map(|x| 1e-6 * (x * 40.0).sin()).collect();
    write_profile_csv(&path, &x, &r).unwrap();
    let (xb, rb) = read_profile_csv(&path).unwrap();
    assert_eq!(bits(&xb), bits(&x));
    assert_eq!(bits(&rb), bits(&r));
}

#[test]
fn profile_reader_finds_columns_by_name() {
    let text = "roughness_m, comment ,position_m\n1e-6,a,0.0\n-2e-6,b,0.5\n3e-6,c,1.0\n";
    let (x, r) = read_profile_from_reader(text.as_bytes()).unwrap();
    assert_eq!(bits(&x), bits(&[0.0, 0.5, 1.0]));
    assert_eq!(bits(&r), bits(&[1e-6, -2e-6, 3e-6]));
}

#[test]
fn profile_errors_name_line_and_column() {
    let read = |t: &str| read_profile_from_reader(t.as_bytes()).unwrap_err();

    let e = read("position_m,roughness_m\n0,0\n1,0\n1,0\n");
    assert!(
        matches!(e, IoError::PositionNotIncreasing { line: 4, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("line 4"), "{e}");

    let e = read("position_m,roughness_m\n0,0\n1,nan\n");
    assert!(
        matches!(
            e,
            IoError::NonFinite {
                line: 3,
                ref column,
                ..
            } if column == "roughness_m"
        ),
        "{e:?}"
    );

    let e = read("position_m,roughness_m\n0,0\nx,0\n");
    assert!(
        matches!(
            e,
            IoError::InvalidNumber {
                line: 3,
                ref column,
                ..
            } if column == "position_m"
        ),
        "{e:?}"
    );

    let e = read("position_m,roughness_m\n0,0\n");
    assert!(matches!(e, IoError::TooFewRows { rows: 1, .. }), "{e:?}");

    let e = read("position_m,height_m\n0,0\n1,0\n");
    assert!(
        matches!(
            e,
            IoError::MissingColumn {
                ref column,
                ..
            } if column == "roughness_m"
        ),
        "{e:?}"
    );

    let e = read_profile_csv(std::path::Path::new("/nonexistent/rail.csv")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/rail.csv"), "{e}");
}
