//! Recordings the way loggers, spreadsheets and pandas write them, derived through the
//! column options: the same samples written in railrough's own format and in the other
//! formats must give the same spectra, bit for bit.

mod common;

use common::{model_file, railrough, stderr, temp_path};
use serde_json::Value;

/// Samples of 70 m at 20 m/s and 12.8 kHz: time, position and a pseudo-random acceleration
/// (a fixed linear congruential sequence), printed as decimal text. Sample `gap` onwards
/// for 30 samples is missing.
fn samples() -> Vec<(String, String, Option<String>)> {
    let rate = 12_800.0;
    let n = (70.0 / 20.0 * rate) as usize;
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    (0..n)
        .map(|i| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let a = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 20.0;
            let t = i as f64 / rate;
            let missing = (20_000..20_030).contains(&i);
            (
                format!("{t:.9}"),
                format!("{:.6}", 20.0 * t),
                (!missing).then(|| format!("{a:.6}")),
            )
        })
        .collect()
}

fn write(name: &str, header: &str, rows: impl Iterator<Item = String>) -> std::path::PathBuf {
    let mut text = String::from(header);
    for r in rows {
        text.push_str(&r);
    }
    let path = temp_path(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn derive(path: &std::path::Path, extra: &[&str]) -> Value {
    let model = model_file();
    let mut args = vec![
        "derive",
        path.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    let out = railrough(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn logger_pandas_and_standard_files_of_the_same_samples_derive_alike() {
    let s = samples();
    let standard = write(
        "standard.csv",
        "time_s,position_m,accel_mps2\n",
        s.iter()
            .map(|(t, x, a)| format!("{t},{x},{}\n", a.as_deref().unwrap_or("NaN"))),
    );
    let want = derive(&standard, &[]);
    let sections = want["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 1, "one 62 m section in 70 m");
    // The missing samples are a fault that excludes the segments they touch.
    assert!(want.to_string().contains("non_finite") || want.to_string().contains("NaN"));

    // pandas' to_csv: an unnamed index column, NaN as an empty cell.
    let pandas = write(
        "pandas.csv",
        ",time_s,position_m,accel_mps2\n",
        s.iter()
            .enumerate()
            .map(|(i, (t, x, a))| format!("{i},{t},{x},{}\n", a.as_deref().unwrap_or(""))),
    );
    // A spreadsheet in a decimal-comma locale: semicolons, commas in numbers, own names.
    let logger = write(
        "logger.csv",
        "Zeit [s];Weg [m];Beschl. [m/s2]\r\n",
        s.iter().map(|(t, x, a)| {
            format!(
                "{};{};{}\r\n",
                t.replace('.', ","),
                x.replace('.', ","),
                a.as_deref().unwrap_or("NA").replace('.', ",")
            )
        }),
    );
    // Tab-separated with short names.
    let tabs = write(
        "tabs.tsv",
        "t\tx\tacc\n",
        s.iter()
            .map(|(t, x, a)| format!("{t}\t{x}\t{}\n", a.as_deref().unwrap_or(""))),
    );
    let cases: [(&std::path::Path, &[&str]); 3] = [
        (&pandas, &[]),
        (
            &logger,
            &[
                "--time-column",
                "Zeit [s]",
                "--position-column",
                "Weg [m]",
                "--accel-column",
                "Beschl. [m/s2]",
            ],
        ),
        (
            &tabs,
            &[
                "--time-column",
                "t",
                "--position-column",
                "x",
                "--accel-column",
                "acc",
                "--delimiter",
                "tab",
            ],
        ),
    ];
    for (path, flags) in cases {
        let got = derive(path, flags);
        assert_eq!(
            got["sections"],
            want["sections"],
            "{} derives as the standard file",
            path.display()
        );
    }
}

#[test]
fn unmapped_columns_say_how_to_map_them() {
    let path = write(
        "unmapped.csv",
        "t,x,acc\n",
        (0..2000).map(|i| format!("{},{},{}\n", i as f64 * 1e-3, i as f64 * 0.02, 0.5)),
    );
    let model = model_file();
    let out = railrough(&[
        "derive",
        path.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let msg = stderr(&out);
    assert!(
        msg.contains("time_s") && msg.contains("--time-column"),
        "{msg}"
    );
}
