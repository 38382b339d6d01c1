//! Reading recordings: columns, positions from speed, and every fatal error.

use std::path::Path;

use railrough_io::{
    read_recording, read_recording_from_reader, IoError, PositionSource, ReadOptions, Recording,
};

fn read(text: &str) -> Result<Recording, IoError> {
    read_recording_from_reader(text.as_bytes(), &ReadOptions::default())
}

fn read_err(text: &str) -> (IoError, String) {
    let e = read(text).expect_err("the recording should be rejected");
    let msg = e.to_string();
    (e, msg)
}

/// Rows `t, a, x` at 1 kHz moving at 10 m/s.
fn uniform_rows(n: usize) -> String {
    let mut s = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..n {
        let t = i as f64 * 1e-3;
        s.push_str(&format!("{t},{},{}\n", (i as f64).sin(), 10.0 * t));
    }
    s
}

#[test]
fn columns_are_found_by_name_with_extras_and_whitespace() {
    let text = "  extra , position_m,time_s ,note,  accel_mps2\n\
                1, 0.0 , 0.00, a, 1.5\n\
                2,  0.5, 0.05,b,-2.5e-1\n\
                3,1.0,0.10,c,NaN\n";
    let rec = read(text).unwrap();
    assert_eq!(rec.len(), 3);
    assert_eq!(rec.position_source, PositionSource::Column);
    // The values are decimal literals parsed by the same f64 parser; bits must match.
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&rec.time_s), bits(&[0.0, 0.05, 0.10]));
    assert_eq!(bits(&rec.position_m), bits(&[0.0, 0.5, 1.0]));
    assert_eq!(rec.accel_mps2[0].to_bits(), 1.5f64.to_bits());
    assert_eq!(rec.accel_mps2[1].to_bits(), (-0.25f64).to_bits());
    assert!(rec.accel_mps2[2].is_nan());
    assert!(rec.speed_mps.is_none());
    // 0.05 s intervals to within the rounding of the decimal times.
    assert!((rec.sample_rate_hz - 20.0).abs() < 1e-9);
}

#[test]
fn position_column_wins_over_speed_and_speed_is_kept() {
    let text = "time_s,accel_mps2,position_m,speed_mps\n0,0,5,10\n1,0,15,10\n2,0,25,10\n";
    let rec = read(text).unwrap();
    assert_eq!(rec.position_source, PositionSource::Column);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&rec.position_m), bits(&[5.0, 15.0, 25.0]));
    assert_eq!(
        bits(rec.speed_mps.as_ref().unwrap()),
        bits(&[10.0, 10.0, 10.0])
    );
}

#[test]
fn constant_speed_integrates_to_v_t() {
    let fs = 25_600.0;
    let v = 20.0;
    let n = 5000;
    let mut text = String::from("time_s,speed_mps,accel_mps2\n");
    for i in 0..n {
        text.push_str(&format!("{},{v},0.5\n", i as f64 / fs));
    }
    let rec = read(&text).unwrap();
    assert_eq!(rec.position_source, PositionSource::IntegratedSpeed);
    for (i, &x) in rec.position_m.iter().enumerate() {
        let exact = v * i as f64 / fs;
        // Trapezoids of a constant are exact; what remains is the rounding of n additions,
        // each below 1 ulp of x (~1e-15 relative), so 1e-12 m is generous and still far
        // below a sample spacing of 0.8 mm.
        assert!((x - exact).abs() < 1e-12, "row {i}: {x} vs {exact}");
    }
}

#[test]
fn linearly_varying_speed_integrates_exactly_by_trapezoids() {
    // v(t) = 15 + 10 t m/s over 1 s: x(t) = 15 t + 5 t^2. The trapezoidal rule is exact for
    // a speed linear in time, so the only error is rounding.
    let fs = 10_000.0;
    let n = 10_001;
    let mut text = String::from("time_s,accel_mps2,speed_mps\n");
    for i in 0..n {
        let t = i as f64 / fs;
        text.push_str(&format!("{t},0.1,{}\n", 15.0 + 10.0 * t));
    }
    let opts = ReadOptions {
        initial_position_m: 100.0,
        ..ReadOptions::default()
    };
    let rec = read_recording_from_reader(text.as_bytes(), &opts).unwrap();
    for (i, &x) in rec.position_m.iter().enumerate() {
        let t = i as f64 / fs;
        let exact = 100.0 + 15.0 * t + 5.0 * t * t;
        // 1e4 additions of ~1e-3 m onto ~100 m, each rounding by <= 1.4e-14 m: < 2e-10 m.
        assert!((x - exact).abs() < 2e-10, "row {i}: {x} vs {exact}");
    }
}

#[test]
fn constant_speed_option_when_no_position_or_speed() {
    let text = "time_s,accel_mps2\n0,1\n0.5,2\n1.0,3\n";
    let rec = read_recording_from_reader(text.as_bytes(), &ReadOptions::with_speed(12.0)).unwrap();
    assert_eq!(rec.position_source, PositionSource::ConstantSpeed(12.0));
    // 12 m/s times exactly representable times: exact products.
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&rec.position_m), bits(&[0.0, 6.0, 12.0]));

    let (e, msg) = read_err(text);
    assert!(matches!(e, IoError::NoPositionOrSpeed { .. }), "{e:?}");
    assert!(msg.contains("the `speed` option"), "{msg}");
}

#[test]
fn invalid_constant_speed_is_rejected() {
    for v in [0.0, -3.0, f64::NAN, f64::INFINITY] {
        let e = read_recording_from_reader(
            "time_s,accel_mps2\n0,1\n1,2\n".as_bytes(),
            &ReadOptions::with_speed(v),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                IoError::InvalidOption {
                    option: "speed",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("> 0"), "{e}");
    }
}

#[test]
fn missing_required_columns_are_named() {
    let (e, msg) = read_err("t,accel_mps2,position_m\n0,1,0\n1,1,1\n");
    assert!(
        matches!(
            e,
            IoError::MissingColumn {
                ref column,
                ..
            } if column == "time_s"
        ),
        "{e:?}"
    );
    assert!(
        msg.contains("time_s") && msg.contains("found: t, accel_mps2"),
        "{msg}"
    );

    let (e, msg) = read_err("time_s,acc,position_m\n0,1,0\n1,1,1\n");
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
    assert!(msg.contains("accel_mps2"), "{msg}");
}

#[test]
fn duplicate_column_is_an_error() {
    let (e, msg) = read_err("time_s,accel_mps2,time_s,position_m\n0,1,0,0\n1,1,1,1\n");
    assert!(matches!(e, IoError::DuplicateColumn { .. }), "{e:?}");
    assert!(msg.contains("time_s"), "{msg}");
}

#[test]
fn unparsable_number_names_line_and_column() {
    let text = "time_s,accel_mps2,position_m\n0,1,0\n0.1,2,1\n0.2,abc,2\n";
    let (e, msg) = read_err(text);
    match &e {
        IoError::InvalidNumber {
            line, column, text, ..
        } => {
            assert_eq!(*line, 4);
            assert_eq!(*column, "accel_mps2");
            assert_eq!(text, "abc");
        }
        other => panic!("wrong variant {other:?}"),
    }
    assert!(
        msg.contains("line 4") && msg.contains("accel_mps2"),
        "{msg}"
    );

    // An empty acceleration is a missing sample (NaN, a fault); an empty position is an
    // error naming its line and column.
    let rec = read("time_s,accel_mps2,position_m\n0,1,0\n0.1,,1\n0.2,3,2\n").unwrap();
    assert!(rec.accel_mps2[1].is_nan());
    let (e, _) = read_err("time_s,accel_mps2,position_m\n0,1,0\n0.1,2,\n");
    assert!(
        matches!(
            e,
            IoError::MissingValue {
                line: 3,
                ref column,
                ..
            } if column == "position_m"
        ),
        "{e:?}"
    );
}

#[test]
fn line_numbers_count_comments_blank_lines_and_crlf() {
    let text = "# logger v2\r\ntime_s,accel_mps2,position_m\r\n# start\r\n\r\n0,1,0\r\n1,2,1\r\n\r\n# note\r\n2,x,2\r\n";
    let (e, _) = read_err(text);
    assert!(matches!(e, IoError::InvalidNumber { line: 9, .. }), "{e:?}");
    // Old Mac line ends (a lone CR) count as line breaks too.
    let (e, _) = read_err("time_s,accel_mps2,position_m\r0,1,0\r1,2,1\r2,3,y\r");
    assert!(matches!(e, IoError::InvalidNumber { line: 4, .. }), "{e:?}");
}

#[test]
fn byte_order_mark_is_ignored() {
    let rec = read("\u{feff}time_s,accel_mps2,position_m\n0,1,0\n1,2,1\n").unwrap();
    assert_eq!(rec.len(), 2);
}

#[test]
fn non_finite_time_position_speed_are_fatal() {
    let cases = [
        (
            "time_s,accel_mps2,position_m\n0,1,0\nNaN,1,1\n",
            "time_s",
            3,
        ),
        (
            "time_s,accel_mps2,position_m\n0,1,0\n1,1,inf\n",
            "position_m",
            3,
        ),
        (
            "time_s,accel_mps2,speed_mps\n0,1,1\n1,1,1\n2,1,-inf\n",
            "speed_mps",
            4,
        ),
        (
            "time_s,accel_mps2,position_m,speed_mps\n0,1,0,nan\n1,1,1,1\n",
            "speed_mps",
            2,
        ),
    ];
    for (text, col, want_line) in cases {
        let (e, msg) = read_err(text);
        match &e {
            IoError::NonFinite { line, column, .. } => {
                assert_eq!((*line, column.as_str()), (want_line, col), "{text}");
            }
            other => panic!("wrong variant {other:?} for {text}"),
        }
        assert!(msg.contains(col), "{msg}");
    }
}

#[test]
fn time_not_strictly_increasing_names_the_line() {
    let (e, msg) = read_err("time_s,accel_mps2,position_m\n0,1,0\n1,1,1\n1,1,2\n");
    assert!(
        matches!(e, IoError::TimeNotIncreasing { line: 4, .. }),
        "{e:?}"
    );
    assert!(msg.contains("line 4"), "{msg}");
    let (e, _) = read_err("time_s,accel_mps2,position_m\n0,1,0\n1,1,1\n2,1,2\n1.5,1,3\n");
    assert!(
        matches!(e, IoError::TimeNotIncreasing { line: 5, .. }),
        "{e:?}"
    );
}

#[test]
fn jitter_beyond_tolerance_is_fatal_but_a_gap_is_not() {
    // 1 kHz with one interval 1.2 ms: 20 % off, not a dropout (1.5 ms threshold).
    let mut text = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..100 {
        let t = if i < 50 { i as f64 } else { i as f64 + 0.2 } * 1e-3;
        text.push_str(&format!("{t},{i},{}\n", t * 10.0));
    }
    let (e, msg) = read_err(&text);
    assert!(
        matches!(e, IoError::NonUniformSampleRate { line: 52, .. }),
        "{e:?}"
    );
    assert!(msg.contains("line 52") && msg.contains("uniform"), "{msg}");

    // The same with 3.0 extra samples missing is a gap fault, and the samples are kept.
    let mut text = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..100 {
        let t = if i < 50 { i as f64 } else { i as f64 + 3.0 } * 1e-3;
        text.push_str(&format!("{t},{i},{}\n", t * 10.0));
    }
    let rec = read(&text).unwrap();
    assert_eq!(rec.len(), 100);
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
}

#[test]
fn timestamps_rounded_to_microseconds_are_uniform() {
    // A logger printing %.6f at 25.6 kHz: intervals alternate between 39 and 40 us around
    // the true 39.0625 us. That is rounding, not jitter.
    let fs = 25_600.0;
    let mut text = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..20_000 {
        let t = i as f64 / fs;
        text.push_str(&format!(
            "{t:.6},{},{:.6}\n",
            (i as f64 * 0.1).sin(),
            20.0 * t
        ));
    }
    let rec = read(&text).unwrap();
    assert!(rec.faults.is_empty(), "{:?}", rec.faults);
    // The mean of 1024 intervals, each rounded by <= 1 us (in sum, by <= 1 us at each end
    // of the span), is within 2 us / 0.04 s = 5e-5 of the true interval.
    assert!(
        (rec.sample_rate_hz / fs - 1.0).abs() < 5e-5,
        "{}",
        rec.sample_rate_hz
    );
}

#[test]
fn too_few_rows_and_empty_files() {
    let (e, _) = read_err("time_s,accel_mps2,position_m\n");
    assert!(
        matches!(
            e,
            IoError::TooFewRows {
                rows: 0,
                needed: 2,
                ..
            }
        ),
        "{e:?}"
    );
    let (e, msg) = read_err("time_s,accel_mps2,position_m\n0,1,0\n\n");
    assert!(matches!(e, IoError::TooFewRows { rows: 1, .. }), "{e:?}");
    assert!(msg.contains("at least 2"), "{msg}");
    for empty in ["", "\n\n", "   \n", "# only a comment\n"] {
        let (e, _) = read_err(empty);
        assert!(matches!(e, IoError::Empty { .. }), "{empty:?}: {e:?}");
    }
}

#[test]
fn short_row_names_line_and_column() {
    let (e, msg) = read_err("time_s,accel_mps2,position_m\n0,1,0\n1,2\n");
    assert!(
        matches!(
            e,
            IoError::ShortRow {
                line: 3,
                ref column,
                fields: 2,
                ..
            } if column == "position_m"
        ),
        "{e:?}"
    );
    assert!(msg.contains("line 3"), "{msg}");
}

#[test]
fn a_train_that_never_moves_is_fatal() {
    let (e, msg) = read_err("time_s,accel_mps2,speed_mps\n0,1,0\n1,1,0\n2,1,0\n3,1,0\n");
    assert!(matches!(e, IoError::NeverMoves { .. }), "{e:?}");
    assert!(msg.contains("never moves"), "{msg}");
    let (e, _) = read_err("time_s,accel_mps2,position_m\n0,1,7\n1,1,7\n2,1,7\n");
    assert!(matches!(e, IoError::NeverMoves { .. }), "{e:?}");
}

#[test]
fn unreadable_file_names_the_path() {
    let path = Path::new("/nonexistent/dir/recording.csv");
    let e = read_recording(path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, IoError::Read { .. }), "{e:?}");
    assert_eq!(e.path(), Some(path));
    assert!(
        e.to_string().contains("/nonexistent/dir/recording.csv"),
        "{e}"
    );
}

#[test]
fn errors_from_a_file_name_the_file() {
    let dir = std::env::temp_dir().join(format!("railrough-io-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.csv");
    std::fs::write(&path, "time_s,accel_mps2,position_m\n0,1,0\n1,oops,1\n").unwrap();
    let e = read_recording(&path, &ReadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: line 3", path.display())),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn quoted_fields_are_read() {
    let rec =
        read("\"time_s\",\"accel_mps2\",\"position_m\"\n\"0\",\"1\",\"0\"\n\"1\",\"2\",\"1\"\n")
            .unwrap();
    assert_eq!(rec.len(), 2);
}

#[test]
fn long_uniform_recording_has_no_faults() {
    let rec = read(&uniform_rows(3000)).unwrap();
    assert_eq!(rec.len(), 3000);
    assert!(rec.faults.is_empty(), "{:?}", rec.faults);
    // Times i * 1e-3 printed shortest round-trip: intervals within a few ulps of 1 ms.
    assert!((rec.sample_rate_hz - 1000.0).abs() < 1e-6);
}
