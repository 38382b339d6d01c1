//! Imperfect recordings through `railrough derive`: every fault kind inside an
//! otherwise usable recording is reported (in `faults`, and as excluded segments or skipped
//! sections with the reason), never a panic; fatal inputs exit 1 with one or two lines on
//! standard error; usage errors exit 2. With the `parquet` feature, the same recording as
//! Parquet gives the same document as its CSV.

mod common;

use common::{assert_input_error, derive, model_file, railrough, stderr, temp_path};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Output;

/// 5.12 kHz and 20 m/s: 256 samples per metre, a 4 m segment 1024 samples, a 62 m section
/// 15 872 samples.
const FS: f64 = 5120.0;
const V: f64 = 20.0;

/// Columns of a recording.
struct Rec {
    t: Vec<f64>,
    a: Vec<f64>,
    x: Vec<f64>,
}

/// Seven sections of track (434 m) with one fault kind in each of sections 1 to 5:
/// a 20-sample dropout near 80 m, 30 NaN samples near 150 m, 100 samples stuck at 49 m/s^2
/// near 210 m, a 3 s stop at 270 m, and positions 0.3 m back for 200 samples near 330 m.
fn faulty() -> Rec {
    let mut r = Rec {
        t: Vec::new(),
        a: Vec::new(),
        x: Vec::new(),
    };
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut noise = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (mut k, mut x) = (0u64, 0.0f64);
    let (mut gap_done, mut stop_left) = (false, (3.0 * FS) as usize);
    let (mut nan_left, mut clip_left, mut back_left) = (30, 100, 200);
    while x < 434.5 {
        let mut a = noise();
        let mut pos = x;
        if !gap_done && x >= 80.0 {
            gap_done = true;
            k += 20;
            x += 20.0 * V / FS;
            pos = x;
        }
        if x >= 150.0 && nan_left > 0 {
            nan_left -= 1;
            a = f64::NAN;
        }
        if x >= 210.0 && clip_left > 0 {
            clip_left -= 1;
            a = 49.05;
        }
        if x >= 330.0 && back_left > 0 {
            back_left -= 1;
            pos = x - 0.3;
        }
        r.t.push(k as f64 / FS);
        r.a.push(a);
        r.x.push(pos);
        k += 1;
        if x >= 270.0 && stop_left > 0 {
            stop_left -= 1;
        } else {
            x += V / FS;
        }
    }
    r
}

fn write_csv(r: &Rec) -> PathBuf {
    let p = temp_path("faulty.csv");
    let mut s = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..r.t.len() {
        writeln!(s, "{},{},{}", r.t[i], r.a[i], r.x[i]).unwrap();
    }
    std::fs::write(&p, s).unwrap();
    p
}

fn json(out: &Output) -> Value {
    assert!(out.status.success(), "{}", stderr(out));
    assert!(!stderr(out).contains("panicked"), "{}", stderr(out));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

/// The reasons given for section `i`: its excluded segments' and, when it was skipped,
/// the skip reason.
fn reasons_near(doc: &Value, start_m: f64) -> Vec<String> {
    let mut out = Vec::new();
    for s in doc["sections"].as_array().unwrap() {
        if (s["start_m"].as_f64().unwrap() - start_m).abs() < 1e-6 {
            for e in s["segments_excluded"].as_array().unwrap() {
                out.push(e["reason"].as_str().unwrap().to_string());
            }
        }
    }
    for s in doc["skipped"].as_array().unwrap() {
        if (s["start_m"].as_f64().unwrap() - start_m).abs() < 1e-6 {
            out.push(s["reason"].as_str().unwrap().to_string());
        }
    }
    out
}

#[test]
fn every_fault_kind_is_reported_and_excluded_never_a_panic() {
    let rec = faulty();
    let csv = write_csv(&rec);
    let model = model_file();
    let doc = json(&derive(&csv, &model, &["--json"]));

    let faults = doc["faults"].as_array().unwrap();
    let kinds: Vec<&str> = faults.iter().map(|f| f["kind"].as_str().unwrap()).collect();
    // Each fault sits in its own section (62 m each); the kind's reason must show there.
    for (kind, section_start) in [
        ("gap", 62.0),
        ("nonfinite", 124.0),
        ("clipped", 186.0),
        ("stopped", 248.0),
        ("reversing", 310.0),
    ] {
        assert!(kinds.contains(&kind), "{kind} missing from {kinds:?}");
        let reasons = reasons_near(&doc, section_start);
        assert!(
            reasons.iter().any(|r| r.contains(&format!("{kind}: "))),
            "section at {section_start} m: no {kind} reason in {reasons:?}"
        );
    }
    // The clean sections are complete; the faulty ones say how much track was left out.
    let sections = doc["sections"].as_array().unwrap();
    for s in sections {
        let start = s["start_m"].as_f64().unwrap();
        let excluded = s["excluded_length_m"].as_f64().unwrap();
        let clean = !(1.0..=371.0).contains(&start);
        assert_eq!(
            clean,
            excluded == 0.0,
            "section at {start} m: {excluded} m excluded"
        );
        assert_eq!(
            s["segments_excluded"].as_array().unwrap().is_empty(),
            clean,
            "{start}"
        );
    }
    assert!(sections.len() >= 6, "{} sections", sections.len());
    assert_eq!(
        doc["recording"]["samples"].as_u64().unwrap() as usize,
        rec.t.len()
    );

    // The text report runs on the same recording too.
    let out = derive(&csv, &model, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("faults"));

    #[cfg(feature = "parquet")]
    {
        // The same recording as Parquet: the same document but for the file name.
        let pq = temp_path("faulty.parquet");
        railrough_io::write_recording_parquet(&pq, &rec.t, &rec.x, &rec.a).unwrap();
        let mut from_pq = json(&derive(&pq, &model, &["--json"]));
        let mut from_csv = doc.clone();
        for d in [&mut from_pq, &mut from_csv] {
            d["recording"]["path"] = Value::Null;
        }
        assert_eq!(from_pq, from_csv);
    }
}

fn clean_rows(n: usize, mut edit: impl FnMut(usize, &mut (f64, f64, f64))) -> String {
    let mut s = String::from("time_s,accel_mps2,position_m\n");
    for i in 0..n {
        let t = i as f64 / FS;
        let mut row = (t, (i as f64 * 0.3).sin(), V * t);
        edit(i, &mut row);
        writeln!(s, "{},{},{}", row.0, row.1, row.2).unwrap();
    }
    s
}

#[test]
fn fatal_inputs_exit_1_with_one_or_two_lines() {
    let model = model_file();
    let n = 40_000;

    let back = temp_path("back.csv");
    std::fs::write(
        &back,
        clean_rows(n, |i, r| {
            if i == 20_000 {
                r.0 -= 2.0 / FS;
            }
        }),
    )
    .unwrap();
    // Row 20 000 is line 20 002 (header on line 1).
    assert_input_error(
        &derive(&back, &model, &["--json"]),
        &["line 20002", "does not increase"],
    );

    let missing = temp_path("missing.csv");
    assert_input_error(&derive(&missing, &model, &[]), &["cannot read"]);

    let empty = temp_path("empty.csv");
    std::fs::write(&empty, "").unwrap();
    assert_input_error(&derive(&empty, &model, &[]), &["empty"]);

    let dir = temp_path("a-directory.csv");
    std::fs::create_dir_all(&dir).unwrap();
    assert_input_error(&derive(&dir, &model, &[]), &["cannot read"]);

    let binary = temp_path("binary.csv");
    let bytes: Vec<u8> = (0..3_000_000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(&binary, bytes).unwrap();
    assert_input_error(&derive(&binary, &model, &[]), &["binary.csv"]);

    let standing = temp_path("standing.csv");
    std::fs::write(&standing, clean_rows(n, |_, r| r.2 = 5.0)).unwrap();
    assert_input_error(&derive(&standing, &model, &[]), &["never moves"]);

    let short = temp_path("short.csv");
    std::fs::write(&short, clean_rows(2000, |_, _| {})).unwrap();
    assert_input_error(&derive(&short, &model, &["--json"]), &["short.csv"]);

    let text_pq = temp_path("text.parquet");
    std::fs::write(&text_pq, clean_rows(100, |_, _| {})).unwrap();
    let expected = if cfg!(feature = "parquet") {
        "Parquet"
    } else {
        "--features parquet"
    };
    assert_input_error(&derive(&text_pq, &model, &[]), &[expected]);
}

#[test]
fn usage_errors_exit_2() {
    let out = railrough(&["derive", "rec.csv"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--model"));
    let out = railrough(&["derive", "rec.csv", "--model", "m.toml", "--segments", "0"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}
