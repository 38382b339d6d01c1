//! The columnar reader (blocks parsed into columns, the fault scan run over column slices)
//! against a slow, simple reference: every line split and parsed with the standard
//! library's `f64` parser, positions made row by row and every sample pushed through
//! [`FaultScanner::push`] one at a time. Files vary in faults, missing cells, delimiters
//! and decimal commas, line ends, comments and channels; the samples must be the same bits
//! and the faults the same list. Parquet files of the same data must read as the CSV does.

use railrough_io::{
    read_recording_from_reader, Channel, ColumnNames, Fault, FaultOptions, FaultScanner,
    ReadOptions, Recording, RecordingReader,
};

const FS: f64 = 1000.0;
const ROWS: usize = 12_000;

/// What to put in a test file.
#[derive(Clone, Copy)]
struct Style {
    delimiter: u8,
    crlf: bool,
    /// A second acceleration channel (with its own NaN and clipped runs).
    two_channels: bool,
    /// Positions from `speed_mps` instead of `position_m`.
    speed_only: bool,
    /// Comment and blank lines between the rows, and a quoted text column.
    clutter: bool,
}

/// A pseudo-random but live acceleration (no two consecutive values equal).
fn live(i: usize, seed: u64) -> f64 {
    let mut z = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ seed;
    z ^= z >> 29;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 32;
    // Multiples of 1e-5 m/s^2 as loggers print them, within +-4 m/s^2.
    ((z % 800_000) as f64 - 400_000.0) * 1e-5
}

/// The text of a field holding `v`: shortest round-trip, with a decimal comma when the
/// delimiter is not the comma; missing values in several spellings.
fn field(v: f64, i: usize, delimiter: u8) -> String {
    if v.is_nan() {
        return ["", "NaN", "NA", "null", " n/a "][i % 5].to_string();
    }
    let s = format!("{v}");
    if delimiter == b',' {
        s
    } else {
        s.replace('.', ",")
    }
}

/// The CSV text of a recording with every fault kind.
fn recording(style: Style) -> String {
    let d = style.delimiter as char;
    let end = if style.crlf { "\r\n" } else { "\n" };
    let mut names = vec!["time_s", "accel_mps2"];
    names.push(if style.speed_only {
        "speed_mps"
    } else {
        "position_m"
    });
    if style.two_channels {
        names.push("right");
    }
    if style.clutter {
        names.insert(1, "note");
    }
    let mut s = format!(
        "# written for a test{end}{}{end}",
        names.join(&d.to_string())
    );
    let mut x = 0.0f64;
    let mut k = 0usize;
    for i in 0..ROWS {
        if i == 2500 {
            // A dropout of 6 samples.
            k += 6;
        }
        let speed = if (6000..6600).contains(&i) { 0.0 } else { 20.0 };
        if i > 0 {
            x += speed / FS;
        }
        let mut pos = x;
        if (7000..7040).contains(&i) {
            pos -= 0.5;
        }
        if i >= 9000 {
            pos += 12.0;
        }
        let a = match i {
            3000..=3011 => f64::NAN,
            4000..=4019 => 3.25,
            10_000 => 2e6,
            _ => live(i, 1),
        };
        let b = match i {
            3500..=3504 => f64::NAN,
            5000..=5015 => -1.5,
            _ => live(i, 2),
        };
        let t = k as f64 / FS;
        let mut row = vec![field(t, i, style.delimiter), field(a, i, style.delimiter)];
        row.push(if style.speed_only {
            field(speed, i, style.delimiter)
        } else {
            field(pos, i, style.delimiter)
        });
        if style.two_channels {
            row.push(field(b, i, style.delimiter));
        }
        if style.clutter {
            row.insert(1, format!("\"a{d}b\""));
            if i % 997 == 5 {
                s.push_str(&format!("# a comment{end}{end}"));
            }
        }
        s.push_str(&row.join(&d.to_string()));
        s.push_str(end);
        k += 1;
    }
    s
}

/// What the reference reader makes of a file: the columns and the faults of each channel.
struct Reference {
    time_s: Vec<f64>,
    position_m: Vec<f64>,
    channels: Vec<Vec<f64>>,
    faults: Vec<Vec<Fault>>,
}

fn is_missing(f: &str) -> bool {
    ["", "na", "n/a", "null", "none"].contains(&f.to_ascii_lowercase().as_str())
}

/// Line by line, field by field, with the standard library's parser; positions from the
/// position column or the trapezoidal integral of speed; each channel's faults from a
/// scanner fed one sample at a time at the sample interval `dt` (s).
fn reference(text: &str, channels: &[&str], dt: f64) -> Reference {
    let mut lines = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let header = lines.next().unwrap();
    // The most frequent candidate in the header, the first on a tie.
    let mut delimiter = ',';
    for c in [';', '\t', '|'] {
        if header.matches(c).count() > header.matches(delimiter).count() {
            delimiter = c;
        }
    }
    let split = |l: &str| -> Vec<String> {
        // Quoted fields in these files never hold the delimiter except in `note`, which is
        // a single quoted field: rejoin it.
        let mut out: Vec<String> = Vec::new();
        let mut open = false;
        for part in l.split(delimiter) {
            if open {
                let last = out.last_mut().unwrap();
                last.push(delimiter);
                last.push_str(part);
                open = !part.trim_end().ends_with('"');
            } else {
                out.push(part.to_string());
                let p = part.trim_start();
                open = p.starts_with('"') && !(p.len() > 1 && p.trim_end().ends_with('"'));
            }
        }
        out.into_iter()
            .map(|f| f.trim().trim_matches('"').to_string())
            .collect()
    };
    let names = split(header);
    let col = |n: &str| names.iter().position(|h| h == n);
    let number = |f: &str| -> f64 {
        if is_missing(f) {
            return f64::NAN;
        }
        let f = if delimiter == ',' {
            f.to_string()
        } else {
            f.replace(',', ".")
        };
        f.parse::<f64>().unwrap()
    };
    let (ti, xi, vi) = (col("time_s").unwrap(), col("position_m"), col("speed_mps"));
    let ci: Vec<usize> = channels.iter().map(|c| col(c).unwrap()).collect();
    let mut r = Reference {
        time_s: Vec::new(),
        position_m: Vec::new(),
        channels: vec![Vec::new(); channels.len()],
        faults: Vec::new(),
    };
    let mut prev_v = f64::NAN;
    for l in lines {
        let f = split(l);
        let t = number(&f[ti]);
        let x = match (xi, vi) {
            (Some(xi), _) => number(&f[xi]),
            (None, Some(vi)) => {
                let v = number(&f[vi]);
                let x = match (r.time_s.last(), r.position_m.last()) {
                    (Some(&t0), Some(&x0)) => x0 + 0.5 * (prev_v + v) * (t - t0),
                    _ => 0.0,
                };
                prev_v = v;
                x
            }
            _ => unreachable!("the test files have a position or a speed"),
        };
        r.time_s.push(t);
        r.position_m.push(x);
        for (c, &k) in r.channels.iter_mut().zip(&ci) {
            c.push(number(&f[k]));
        }
    }
    for c in &r.channels {
        let mut s = FaultScanner::new(dt, FaultOptions::default()).unwrap();
        for i in 0..c.len() {
            s.push(r.time_s[i], c[i], r.position_m[i]);
        }
        r.faults.push(s.finish());
    }
    r
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn options(style: Style) -> ReadOptions {
    let mut opts = ReadOptions::default();
    if style.two_channels {
        opts.columns = ColumnNames {
            accel: vec![Channel::parse("left=accel_mps2"), Channel::parse("right")],
            ..ColumnNames::default()
        };
    }
    opts
}

fn check(style: Style) -> Recording {
    let text = recording(style);
    let opts = options(style);
    let rec = read_recording_from_reader(text.as_bytes(), &opts).unwrap();
    assert!(
        (rec.sample_rate_hz / FS - 1.0).abs() < 1e-9,
        "{}",
        rec.sample_rate_hz
    );
    let channels: Vec<&str> = if style.two_channels {
        vec!["accel_mps2", "right"]
    } else {
        vec!["accel_mps2"]
    };
    let want = reference(&text, &channels, 1.0 / rec.sample_rate_hz);
    assert_eq!(bits(&rec.time_s), bits(&want.time_s));
    assert_eq!(bits(&rec.position_m), bits(&want.position_m));
    assert_eq!(bits(&rec.accel_mps2), bits(&want.channels[0]));
    assert_eq!(rec.faults, want.faults[0]);
    for k in 1..channels.len() {
        assert_eq!(bits(&rec.extra_channels[k - 1]), bits(&want.channels[k]));
        assert_eq!(rec.extra_faults[k - 1], want.faults[k]);
    }
    // Every kind the file holds was found (positions from speed have no jump or reversing).
    let kinds: Vec<&str> = rec.faults.iter().map(|f| f.kind.name()).collect();
    let expected: &[&str] = if style.speed_only {
        &["gap", "nonfinite", "clipped", "stopped"]
    } else {
        &[
            "gap",
            "nonfinite",
            "clipped",
            "stopped",
            "reversing",
            "jump",
        ]
    };
    for k in expected {
        assert!(kinds.contains(k), "{k} missing from {kinds:?}");
    }
    // Chunk by chunk, in sizes that cut blocks, runs and the calibration rows anywhere:
    // the same samples and faults.
    for size in [1, 999, 4096, 50_000] {
        let mut r = RecordingReader::new(text.as_bytes(), &opts).unwrap();
        let (mut t, mut faults) = (Vec::new(), Vec::new());
        while let Some(c) = r.next_chunk(size).unwrap() {
            t.extend_from_slice(&c.time_s);
            faults.extend(c.faults);
        }
        faults.sort_by_key(|f| (f.start_index, f.end_index, f.kind));
        assert_eq!(bits(&t), bits(&want.time_s), "chunks of {size}");
        assert_eq!(faults, want.faults[0], "chunks of {size}");
    }
    rec
}

const PLAIN: Style = Style {
    delimiter: b',',
    crlf: false,
    two_channels: false,
    speed_only: false,
    clutter: false,
};

#[test]
fn comma_separated_with_every_fault_kind() {
    check(PLAIN);
}

#[test]
fn semicolons_decimal_commas_crlf_and_clutter() {
    check(Style {
        delimiter: b';',
        crlf: true,
        clutter: true,
        ..PLAIN
    });
}

#[test]
fn tabs_two_channels_and_comments() {
    check(Style {
        delimiter: b'\t',
        two_channels: true,
        clutter: true,
        ..PLAIN
    });
}

#[test]
fn positions_from_speed_with_pipes() {
    check(Style {
        delimiter: b'|',
        speed_only: true,
        crlf: true,
        ..PLAIN
    });
}

/// Errors name the line a line-by-line read stops at, with comment and blank lines before
/// it and the bad row near the end of the block (in the last of its parallel pieces).
#[test]
fn errors_name_the_line_of_a_line_by_line_read() {
    let text = recording(Style {
        clutter: true,
        ..PLAIN
    });
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    // The data line of row 11_000 (after the header, the comments and blank lines).
    let mut row = 0;
    let mut at = 0;
    for (k, l) in lines.iter().enumerate().skip(2) {
        if !l.trim().is_empty() && !l.starts_with('#') {
            if row == 11_000 {
                at = k;
                break;
            }
            row += 1;
        }
    }
    let line = at + 1;
    let fields: Vec<&str> = lines[at].trim_end().split(',').collect();
    let t: f64 = fields[0].parse().unwrap();
    for (bad_time, what) in [
        (format!("{}", t - 0.5), "does not increase"),
        (format!("{}", t + 0.0003), "sample interval"),
        ("12x".to_string(), "cannot read"),
    ] {
        let mut edited: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        let mut f: Vec<String> = fields.iter().map(|s| s.to_string()).collect();
        f[0] = bad_time;
        edited[at] = format!("{}\n", f.join(","));
        let text = edited.concat();
        let e = read_recording_from_reader(text.as_bytes(), &ReadOptions::default())
            .err()
            .unwrap();
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("line {line}")) && msg.contains(what),
            "{what}: {msg}"
        );
    }
}

/// The same data as Parquet (written by this crate) reads as its CSV: same bits, same
/// faults.
#[cfg(feature = "parquet")]
#[test]
fn parquet_of_the_same_data_reads_as_the_csv() {
    let rec = check(PLAIN);
    let dir = std::env::temp_dir().join(format!("railrough-columnar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("same.parquet");
    railrough_io::write_recording_parquet(&path, &rec.time_s, &rec.position_m, &rec.accel_mps2)
        .unwrap();
    let pq = railrough_io::read_recording_parquet(&path, &ReadOptions::default()).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(pq.sample_rate_hz.to_bits(), rec.sample_rate_hz.to_bits());
    assert_eq!(bits(&pq.time_s), bits(&rec.time_s));
    assert_eq!(bits(&pq.position_m), bits(&rec.position_m));
    assert_eq!(bits(&pq.accel_mps2), bits(&rec.accel_mps2));
    assert_eq!(pq.faults, rec.faults);
}
