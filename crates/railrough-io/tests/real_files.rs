//! Recordings written the way data loggers, spreadsheets and pandas write them: other
//! column names, an unnamed index column, empty cells and `NA` for missing samples,
//! semicolons with decimal commas, tabs, and several acceleration channels in one file.
//!
//! The expected values are the decimal literals written into each file, parsed by the
//! standard library's `f64` parser: the reader must give the same bits.

use railrough_io::{
    read_recording_from_reader, Channel, ColumnNames, Delimiter, FaultKind, IoError,
    PositionSource, ReadOptions, Recording,
};

/// `n` samples at 1 kHz moving at 10 m/s: time, position and two acceleration channels, as
/// the decimal text written to the files.
struct Samples {
    time: Vec<String>,
    position: Vec<String>,
    left: Vec<String>,
    right: Vec<String>,
}

fn samples(n: usize) -> Samples {
    let time = (0..n).map(|i| format!("{:.3}", i as f64 * 1e-3)).collect();
    let position = (0..n).map(|i| format!("{:.4}", i as f64 * 1e-2)).collect();
    let left = (0..n)
        .map(|i| format!("{:.6}", (0.37 * i as f64).sin()))
        .collect();
    let right = (0..n)
        .map(|i| format!("{:.6e}", -(0.11 * i as f64).cos()))
        .collect();
    Samples {
        time,
        position,
        left,
        right,
    }
}

fn values(text: &[String]) -> Vec<u64> {
    text.iter()
        .map(|s| s.parse::<f64>().unwrap().to_bits())
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn read(text: &str, opts: &ReadOptions) -> Result<Recording, IoError> {
    read_recording_from_reader(text.as_bytes(), opts)
}

fn columns(time: &str, accel: &[&str], position: &str) -> ColumnNames {
    ColumnNames {
        time: Some(time.to_string()),
        accel: accel.iter().map(|s| Channel::parse(s)).collect(),
        position: Some(position.to_string()),
        speed: None,
    }
}

#[test]
fn pandas_to_csv_with_index_column_and_empty_cells_reads_missing_samples_as_a_fault() {
    // `df.to_csv("rec.csv")`: an unnamed index column first, NaN written as an empty cell.
    let s = samples(2000);
    let missing = 700..712;
    let mut text = String::from(",time_s,position_m,accel_mps2\n");
    for i in 0..2000 {
        let a = if missing.contains(&i) { "" } else { &s.left[i] };
        text.push_str(&format!("{i},{},{},{a}\n", s.time[i], s.position[i]));
    }
    let rec = read(&text, &ReadOptions::default()).unwrap();
    assert_eq!(rec.len(), 2000);
    assert_eq!(bits(&rec.time_s), values(&s.time));
    assert_eq!(bits(&rec.position_m), values(&s.position));
    for i in 0..2000 {
        if missing.contains(&i) {
            assert!(rec.accel_mps2[i].is_nan(), "row {i}");
        } else {
            assert_eq!(rec.accel_mps2[i].to_bits(), values(&s.left[i..=i])[0]);
        }
    }
    let nan: Vec<_> = rec
        .faults
        .iter()
        .filter(|f| f.kind == FaultKind::NonFinite)
        .collect();
    assert_eq!(nan.len(), 1, "{:?}", rec.faults);
    assert_eq!((nan[0].start_index, nan[0].end_index), (700, 712));
}

#[test]
fn na_null_and_nan_spellings_are_missing_samples() {
    // R writes NA, databases null, numpy nan; all are missing accelerations.
    let s = samples(1500);
    let words = ["NA", "null", "nan", "NaN", "N/A", "None", "  "];
    let mut text = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..1500 {
        let a = if (100..107).contains(&i) {
            words[i - 100].to_string()
        } else {
            s.left[i].clone()
        };
        text.push_str(&format!("{},{a},{}\n", s.time[i], s.position[i]));
    }
    let rec = read(&text, &ReadOptions::default()).unwrap();
    assert!(rec.accel_mps2[100..107].iter().all(|a| a.is_nan()));
    assert!(rec.accel_mps2[99].is_finite() && rec.accel_mps2[107].is_finite());
}

#[test]
fn logger_file_with_semicolons_decimal_commas_and_own_names_reads_as_written() {
    // A spreadsheet export in a decimal-comma locale: `;` between fields, `,` in numbers,
    // names with units in brackets, a BOM and CRLF line ends.
    let s = samples(1500);
    let comma = |v: &str| v.replace('.', ",");
    let mut text = String::from("\u{feff}Zeit [s];Weg [m];Beschl. links [m/s^2]\r\n");
    for i in 0..1500 {
        text.push_str(&format!(
            "{};{};{}\r\n",
            comma(&s.time[i]),
            comma(&s.position[i]),
            comma(&s.left[i])
        ));
    }
    let opts = ReadOptions {
        columns: columns("Zeit [s]", &["Beschl. links [m/s^2]"], "Weg [m]"),
        ..ReadOptions::default()
    };
    let rec = read(&text, &opts).unwrap();
    assert_eq!(bits(&rec.time_s), values(&s.time));
    assert_eq!(bits(&rec.position_m), values(&s.position));
    assert_eq!(bits(&rec.accel_mps2), values(&s.left));
    // Times printed to 1 ms: the rate is 1 kHz to the rounding of the printed times.
    assert!((rec.sample_rate_hz - 1000.0).abs() < 1e-6);
    assert_eq!(rec.channel_labels, ["Beschl. links [m/s^2]"]);
}

#[test]
fn semicolon_file_with_standard_names_needs_no_options() {
    let s = samples(1200);
    let mut text = String::from("time_s;position_m;accel_mps2\n");
    for i in 0..1200 {
        text.push_str(&format!("{};{};{}\n", s.time[i], s.position[i], s.left[i]));
    }
    let rec = read(&text, &ReadOptions::default()).unwrap();
    assert_eq!(bits(&rec.accel_mps2), values(&s.left));
    assert_eq!(rec.position_source, PositionSource::Column);
}

#[test]
fn tab_separated_file_with_short_names_and_empty_cells() {
    // A logger's tab-separated text: `t x acc`, an empty acceleration cell (two tabs).
    let s = samples(1200);
    let mut text = String::from("t\tx\tacc\n");
    for i in 0..1200 {
        let a = if i == 500 { "" } else { &s.left[i] };
        text.push_str(&format!("{}\t{}\t{a}\n", s.time[i], s.position[i]));
    }
    let opts = ReadOptions {
        columns: columns("t", &["acc"], "x"),
        ..ReadOptions::default()
    };
    let rec = read(&text, &opts).unwrap();
    assert_eq!(bits(&rec.time_s), values(&s.time));
    assert_eq!(bits(&rec.position_m), values(&s.position));
    assert!(rec.accel_mps2[500].is_nan());
    assert_eq!(rec.accel_mps2[501].to_bits(), values(&s.left[501..502])[0]);
    // Named explicitly, the same.
    let named = ReadOptions {
        delimiter: Some(Delimiter::Tab),
        ..opts
    };
    assert_eq!(bits(&read(&text, &named).unwrap().time_s), values(&s.time));
}

#[test]
fn two_channels_in_one_file_come_back_labelled_with_their_own_faults() {
    // Left and right axle boxes in one file; the right channel loses 20 samples.
    let s = samples(3000);
    let mut text = String::from("t,x,acc_left,acc_right\n");
    for i in 0..3000 {
        let r = if (2000..2020).contains(&i) {
            ""
        } else {
            &s.right[i]
        };
        text.push_str(&format!(
            "{},{},{},{r}\n",
            s.time[i], s.position[i], s.left[i]
        ));
    }
    let opts = ReadOptions {
        columns: columns("t", &["left=acc_left", "right=acc_right"], "x"),
        ..ReadOptions::default()
    };
    let rec = read(&text, &opts).unwrap();
    assert_eq!(rec.channel_labels, ["left", "right"]);
    assert_eq!(bits(&rec.accel_mps2), values(&s.left));
    assert_eq!(rec.extra_channels.len(), 1);
    let right = &rec.extra_channels[0];
    for i in 0..3000 {
        if (2000..2020).contains(&i) {
            assert!(right[i].is_nan());
        } else {
            assert_eq!(right[i].to_bits(), values(&s.right[i..=i])[0]);
        }
    }
    let nan = |faults: &[railrough_io::Fault]| {
        faults
            .iter()
            .filter(|f| f.kind == FaultKind::NonFinite)
            .map(|f| (f.start_index, f.end_index))
            .collect::<Vec<_>>()
    };
    assert_eq!(nan(&rec.faults), []);
    assert_eq!(nan(&rec.extra_faults[0]), [(2000, 2020)]);

    // Read in chunks, the channels stay aligned with the rows.
    let mut reader = railrough_io::RecordingReader::new(text.as_bytes(), &opts).unwrap();
    let mut got = Vec::new();
    while let Some(chunk) = reader.next_chunk(777).unwrap() {
        assert_eq!(chunk.extra_channels[0].len(), chunk.len());
        got.extend_from_slice(&chunk.extra_channels[0]);
    }
    assert_eq!(bits(&got), bits(right));
}

#[test]
fn mapping_errors_name_the_files_columns() {
    let s = samples(1100);
    let mut text = String::from("t,x,acc\n");
    for i in 0..1100 {
        let t = if i == 900 { "" } else { &s.time[i] };
        text.push_str(&format!("{t},{},{}\n", s.position[i], s.left[i]));
    }
    // Without a mapping: the standard name is missing, and the message lists the header.
    let e = read(&text, &ReadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("time_s") && msg.contains("acc"), "{msg}");

    // A missing time is fatal, on its line, in the file's own column name.
    let opts = ReadOptions {
        columns: columns("t", &["acc"], "x"),
        ..ReadOptions::default()
    };
    match read(&text, &opts).unwrap_err() {
        IoError::MissingValue { line, column, .. } => {
            assert_eq!((line, column.as_str()), (902, "t"));
        }
        other => panic!("{other}"),
    }

    // A named column that is not there.
    let opts = ReadOptions {
        columns: columns("t", &["acc"], "pos"),
        ..ReadOptions::default()
    };
    let msg = read(&text, &opts).unwrap_err().to_string();
    assert!(msg.contains("`pos`"), "{msg}");

    // One column for two roles, and two channels with one label.
    let opts = ReadOptions {
        columns: columns("t", &["x"], "x"),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read(&text, &opts).unwrap_err(),
        IoError::InvalidColumns { .. }
    ));
    let opts = ReadOptions {
        columns: columns("t", &["a=acc", "a=x"], "x"),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read(&text, &opts).unwrap_err(),
        IoError::InvalidColumns { .. }
    ));
}

#[test]
fn delimiters_parse_by_name_and_character() {
    for (text, want) in [
        ("comma", Delimiter::Comma),
        (",", Delimiter::Comma),
        ("Semicolon", Delimiter::Semicolon),
        (";", Delimiter::Semicolon),
        ("tab", Delimiter::Tab),
        ("\t", Delimiter::Tab),
        ("\\t", Delimiter::Tab),
        ("|", Delimiter::Pipe),
    ] {
        assert_eq!(Delimiter::parse(text), Some(want), "{text:?}");
    }
    assert_eq!(Delimiter::parse("colon"), None);
    assert_eq!(Delimiter::detect(b"a;b;c"), Delimiter::Semicolon);
    assert_eq!(Delimiter::detect(b"a\tb,c\td"), Delimiter::Tab);
    assert_eq!(Delimiter::detect(b"\"a;b\",c"), Delimiter::Comma);
    assert_eq!(Delimiter::detect(b"time_s"), Delimiter::Comma);
}
