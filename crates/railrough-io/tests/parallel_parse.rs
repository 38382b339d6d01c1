//! The CSV reader parses blocks of lines in parallel pieces. Whatever the number of
//! threads, the recording read (samples, faults, extra channels, errors) must be the one a
//! single thread reads, bit for bit: checked on files with faults, missing and NaN cells,
//! CRLF line ends, semicolons with decimal commas, several channels, and a bad row.

use railrough_io::{
    read_recording_from_reader, Channel, ColumnNames, Delimiter, ReadOptions, Recording,
};

/// Rows at 25.6 kHz and 20 m/s: enough bytes (about 1 MB) that blocks are split into
/// several pieces (pieces are cut from 64 KiB on).
const ROWS: usize = 30_000;

struct Style {
    delimiter: u8,
    decimal_comma: bool,
    crlf: bool,
    channels: usize,
}

/// A recording with every fault kind the reader finds and the odd cells files hold.
fn recording_text(style: &Style) -> String {
    let mut out = String::with_capacity(ROWS * 48);
    let d = style.delimiter as char;
    let end = if style.crlf { "\r\n" } else { "\n" };
    out.push_str("# a comment line");
    out.push_str(end);
    out.push_str(&format!("time_s{d}position_m"));
    for c in 0..style.channels {
        out.push_str(&format!("{d}accel{c}"));
    }
    out.push_str(end);
    let dt = 1.0 / 25_600.0;
    let mut x = 0.0;
    let mut row = 0usize;
    let mut i = 0usize;
    while row < ROWS {
        i += 1;
        // A dropout of 20 samples.
        if (10_000..10_020).contains(&i) {
            continue;
        }
        let t = i as f64 * dt;
        // A reversing run of 0.5 mm, then forward again.
        let v = if (15_000..15_100).contains(&i) {
            -0.5
        } else {
            20.0
        };
        x += v * dt;
        let fmt = |v: f64, digits: usize| {
            let s = format!("{v:.digits$}");
            if style.decimal_comma {
                s.replace('.', ",")
            } else {
                s
            }
        };
        out.push_str(&fmt(t, 9));
        out.push(d);
        out.push_str(&fmt(x, 6));
        for c in 0..style.channels {
            out.push(d);
            let a = ((i * (c + 3)) as f64 * 0.37).sin() * 3.0 + c as f64;
            match (i + c * 7) % 4001 {
                // Missing cells of the kinds loggers and pandas write.
                5 => {}
                6 => out.push_str("NaN"),
                7 => out.push_str("NA"),
                // A clipped run: the same value 12 times.
                100..=111 => out.push_str(&fmt(9.81, 5)),
                // Exponent notation, many digits, a quoted cell.
                200 => out.push_str(&format!("{a:e}")),
                201 => out.push_str(&format!("{:.19}", a)),
                202 => out.push_str(&format!("\"{}\"", fmt(a, 5))),
                _ => out.push_str(&fmt(a, 5)),
            }
        }
        out.push_str(end);
        // A blank line now and then.
        if i % 9_999 == 0 {
            out.push_str(end);
        }
        row += 1;
    }
    out
}

fn read_with_threads(text: &[u8], opts: &ReadOptions, threads: usize) -> String {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| match read_recording_from_reader(text, opts) {
        Ok(rec) => fingerprint(&rec),
        Err(e) => format!("error: {e}"),
    })
}

/// Every value of the recording as bits, and its faults.
fn fingerprint(rec: &Recording) -> String {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    format!(
        "{:?}\n{:?}\n{:?}\n{:?}\n{}\n{:?}\n{:?}\n{:?}",
        bits(&rec.time_s),
        bits(&rec.accel_mps2),
        bits(&rec.position_m),
        rec.extra_channels
            .iter()
            .map(|c| bits(c))
            .collect::<Vec<_>>(),
        rec.sample_rate_hz.to_bits(),
        rec.faults,
        rec.extra_faults,
        rec.channel_labels,
    )
}

fn options(style: &Style) -> ReadOptions {
    ReadOptions {
        columns: ColumnNames {
            accel: (0..style.channels)
                .map(|c| Channel::parse(&format!("accel{c}")))
                .collect(),
            ..ColumnNames::default()
        },
        delimiter: Some(match style.delimiter {
            b';' => Delimiter::Semicolon,
            b'\t' => Delimiter::Tab,
            _ => Delimiter::Comma,
        }),
        ..ReadOptions::default()
    }
}

fn check(style: Style) {
    let text = recording_text(&style);
    let opts = options(&style);
    let serial = read_with_threads(text.as_bytes(), &opts, 1);
    assert!(!serial.starts_with("error"), "{serial}");
    // The file has the faults it was written with, so the comparison covers them.
    let rec = read_recording_from_reader(text.as_bytes(), &opts).unwrap();
    let kinds: std::collections::BTreeSet<_> = rec.faults.iter().map(|f| f.kind).collect();
    assert!(kinds.len() >= 4, "fault kinds found: {kinds:?}");
    assert_eq!(rec.len(), ROWS);
    for threads in [2, 3, 4] {
        let parallel = read_with_threads(text.as_bytes(), &opts, threads);
        assert!(serial == parallel, "{threads} threads read differently");
    }
}

#[test]
fn parallel_parse_is_serial_parse_comma_one_channel() {
    check(Style {
        delimiter: b',',
        decimal_comma: false,
        crlf: false,
        channels: 1,
    });
}

#[test]
fn parallel_parse_is_serial_parse_crlf_three_channels() {
    check(Style {
        delimiter: b',',
        decimal_comma: false,
        crlf: true,
        channels: 3,
    });
}

#[test]
fn parallel_parse_is_serial_parse_semicolon_decimal_comma() {
    check(Style {
        delimiter: b';',
        decimal_comma: true,
        crlf: true,
        channels: 2,
    });
}

#[test]
fn parallel_parse_is_serial_parse_tab() {
    check(Style {
        delimiter: b'\t',
        decimal_comma: false,
        crlf: false,
        channels: 1,
    });
}

#[test]
fn parallel_parse_reports_the_serial_error() {
    // A bad cell in the middle of the file: the same error (line and column) whatever the
    // threads, and not an earlier one from a later piece.
    let style = Style {
        delimiter: b',',
        decimal_comma: false,
        crlf: false,
        channels: 2,
    };
    let mut text = recording_text(&style);
    let at = text.len() / 2;
    let line_start = text[at..].find('\n').unwrap() + at + 1;
    text.insert_str(line_start, "0.5,1.0,oops,2\n");
    // And a second, later one that must not be the one reported.
    let late = text.len() * 9 / 10;
    let late_start = text[late..].find('\n').unwrap() + late + 1;
    text.insert_str(late_start, "x,1.0,2,2\n");
    let opts = options(&style);
    let serial = read_with_threads(text.as_bytes(), &opts, 1);
    assert!(serial.contains("oops"), "{serial}");
    for threads in [2, 4] {
        assert_eq!(read_with_threads(text.as_bytes(), &opts, threads), serial);
    }
}
