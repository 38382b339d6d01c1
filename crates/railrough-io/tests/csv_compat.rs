//! The recording reader's own CSV splitting reads what the `csv` crate reads, on files with
//! quoted text columns holding commas, padded and quoted numbers, and mixed line ends.

use proptest::prelude::*;
use railrough_io::{read_recording_from_reader, ReadOptions};

/// A text field: letters, spaces and commas; quoted when it holds a comma.
fn note() -> impl Strategy<Value = String> {
    "[a-z ,]{0,12}".prop_map(|s| {
        if s.contains(',') || s.starts_with(' ') || s.ends_with(' ') {
            format!("\"{s}\"")
        } else {
            s
        }
    })
}

/// A number, padded with spaces or quoted. (Not both: for the `csv` crate a quote opens a
/// quoted field only as the field's first character, while the recording reader also skips
/// spaces before it.)
fn number(value: f64) -> impl Strategy<Value = String> {
    (0usize..3, 0usize..3, any::<bool>(), any::<bool>()).prop_map(move |(l, r, quoted, exp)| {
        let text = if exp {
            format!("{value:e}")
        } else {
            format!("{value}")
        };
        if quoted {
            format!("\"{text}\"")
        } else {
            format!("{}{text}{}", " ".repeat(l), " ".repeat(r))
        }
    })
}

fn row(i: usize) -> impl Strategy<Value = String> {
    let t = i as f64 * 1e-3;
    (
        note(),
        number(t),
        number((i as f64 * 0.9).sin()),
        number(20.0 * t),
        note(),
    )
        .prop_map(|(a, t, acc, x, b)| format!("{a},{t},{acc},{x},{b}"))
}

fn file() -> impl Strategy<Value = String> {
    (2usize..400, prop::sample::select(&["\n", "\r\n"][..])).prop_flat_map(|(n, end)| {
        let rows: Vec<_> = (0..n).map(row).collect();
        rows.prop_map(move |rows| {
            let mut s = format!("note,time_s,accel_mps2,position_m,other{end}");
            for r in rows {
                s.push_str(&r);
                s.push_str(end);
            }
            s
        })
    })
}

fn by_csv_crate(text: &str) -> Vec<[f64; 3]> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            [1, 2, 3].map(|i| r[i].parse::<f64>().unwrap())
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn reads_what_the_csv_crate_reads(text in file()) {
        let want = by_csv_crate(&text);
        let rec = read_recording_from_reader(text.as_bytes(), &ReadOptions::default()).unwrap();
        prop_assert_eq!(rec.len(), want.len());
        for (i, w) in want.iter().enumerate() {
            let got = [rec.time_s[i], rec.accel_mps2[i], rec.position_m[i]];
            prop_assert_eq!(got.map(f64::to_bits), w.map(f64::to_bits), "row {}", i);
        }
    }
}
