//! End-to-end tests of `railrough derive`: the documented JSON, the roughness
//! map and figures, the track and wheel options, and clean handling of faulty recordings.
//!
//! The recordings are written by the tests: white-noise acceleration (a seeded xorshift)
//! along a position law. The roughness values are not the point here (the derive crate's
//! end-to-end tests compare them with simulated roughness); these check that the binary
//! reports what the library computes, and that every input problem ends in a clear message
//! or a reported exclusion.

mod common;

use common::{
    assert_every_figure_has_its_table, assert_input_error, derive, model_file, railrough, stderr,
    table_of, temp_path, TABLE1,
};
use railrough_derive::{derive_recording, DeriveSettings, Samples, TrackSource};
use railrough_io::{read_recording, ReadOptions};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Seed of the noise generator.
const NOISE_SEED: u64 = 0x0D_E21E_0005;

/// Uniform noise in [-0.5, 0.5) from a xorshift64* generator.
struct Noise(u64);

impl Noise {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// One row of a recording to write; `None` acceleration is written as NaN.
struct Row {
    t: f64,
    a: Option<f64>,
    x: f64,
}

/// `n` rows at `fs` Hz and constant `speed` m/s, noise acceleration.
fn rows(n: usize, fs: f64, speed: f64) -> Vec<Row> {
    let mut noise = Noise(NOISE_SEED);
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            Row {
                t,
                a: Some(noise.next()),
                x: speed * t,
            }
        })
        .collect()
}

fn write_csv(rows: &[Row], with_position: bool) -> PathBuf {
    let p = temp_path("rec.csv");
    let mut s = String::new();
    if with_position {
        s.push_str("time_s,accel_mps2,position_m\n");
    } else {
        s.push_str("time_s,accel_mps2\n");
    }
    for r in rows {
        let a = r.a.map_or("NaN".to_string(), |a| format!("{a:e}"));
        if with_position {
            writeln!(s, "{:e},{a},{:e}", r.t, r.x).unwrap();
        } else {
            writeln!(s, "{:e},{a}", r.t).unwrap();
        }
    }
    std::fs::write(&p, s).unwrap();
    p
}

/// Runs `derive --json` and parses stdout, which must be exactly one JSON document.
fn derive_json(rec: &Path, model: &Path, extra: &[&str]) -> Value {
    let mut e = vec!["--json"];
    e.extend_from_slice(extra);
    let out = derive(rec, model, &e);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!stderr(&out).contains("panicked"));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

/// Small sections for the fault tests: 5 segments of 1 m at 50 % (3 m) at 10 m/s, 2560 Hz.
const SMALL: [&str; 4] = ["--segment-length", "1", "--segments", "5"];
const SMALL_FS: f64 = 2560.0;
const SMALL_V: f64 = 10.0;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Every excluded-segment and skipped reason of a report.
fn reasons(doc: &Value) -> Vec<String> {
    let mut r: Vec<String> = doc["sections"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["segments_excluded"].as_array().unwrap().clone())
        .map(|e| e["reason"].as_str().unwrap().to_string())
        .collect();
    r.extend(
        doc["skipped"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["reason"].as_str().unwrap().to_string()),
    );
    r
}

#[test]
fn help_gives_units_and_exit_codes() {
    let out = railrough(&["derive", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "--segment-length <M>",
        "Segment length in m",
        "M/S",
        "FRACTION",
        "N/m^2",
        "dB re 1 um",
        "Exit status",
        "usage error",
        "--track",
        "--wheel-spectrum",
        "--narrowband",
    ] {
        assert!(text.contains(want), "missing '{want}': {text}");
    }
    // clap usage errors exit with 2.
    let model = model_file();
    let out = railrough(&[
        "derive",
        "x.csv",
        "--model",
        model.to_str().unwrap(),
        "--overlap",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("[0, 0.95)"));
    let out = railrough(&["derive", "x.csv"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn json_has_the_interface_shape_and_the_library_numbers() {
    // 130 m at 20 m/s and 25.6 kHz: two 62 m sections and a 6 m remainder.
    let fs = 25600.0;
    let n = (130.0 / 20.0 * fs) as usize;
    let rec = write_csv(&rows(n, fs, 20.0), true);
    let model = model_file();
    let doc = derive_json(&rec, &model, &[]);

    let sections = doc["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 2);
    for (i, s) in sections.iter().enumerate() {
        // Sections are 62 m long from the first position; 1e-9 m is rounding of sums.
        assert!((f(&s["start_m"]) - 62.0 * i as f64).abs() < 1e-9);
        assert!((f(&s["end_m"]) - 62.0 * (i + 1) as f64).abs() < 1e-9);
        // Positions are i * 20 / fs exactly as printed: the speed is 20 m/s to rounding.
        assert!((f(&s["speed_mps"]) - 20.0).abs() < 1e-9);
        let bands = s["bands"].as_array().unwrap();
        // the documented range: 1 m down to 4 mm at 20 m/s and 25.6 kHz (25 bands).
        assert_eq!(bands.len(), 25);
        assert!((f(&bands[0]["wavelength_m"]) - 1.0).abs() < 1e-12);
        assert!((f(&bands[24]["wavelength_m"]) - 0.004).abs() < 1e-12);
        for b in bands {
            assert!(f(&b["level_db"]).is_finite());
            // The limit is defined from 0.4 m to 3.15 mm (ISO 3095:2013).
            let w = f(&b["wavelength_m"]);
            assert_eq!(b["limit_db"].is_number(), w <= 0.4 + 1e-12, "{b}");
            if let (Some(l), Some(lim), Some(e)) = (
                b["level_db"].as_f64(),
                b["limit_db"].as_f64(),
                b["exceedance_db"].as_f64(),
            ) {
                // Exceedance is level minus limit; 1e-9 dB is rounding.
                assert!((l - lim - e).abs() < 1e-9);
            }
        }
        for key in [
            "speed_min_mps",
            "speed_max_mps",
            "segments_used",
            "segments_excluded",
            "foundation_stiffness",
            "foundation_damping",
            "track_source",
        ] {
            assert!(!s[key].is_null(), "missing {key}");
        }
        assert_eq!(s["segments_used"], 30);
        assert_eq!(s["track_source"], "model file");
        assert!(s.get("narrowband").is_none(), "narrowband only on request");
    }
    let skipped = doc["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 1);
    // The covered track ends one sample interval after the last sample: 130 m to 1e-9.
    assert!(
        (f(&skipped[0]["length_m"]) - 6.0).abs() < 1e-9,
        "{skipped:?}"
    );
    assert!(skipped[0]["reason"]
        .as_str()
        .unwrap()
        .contains("shorter than a section"));
    assert_eq!(doc["faults"].as_array().unwrap().len(), 0);
    assert!((f(&doc["settings"]["section_length_m"]) - 62.0).abs() < 1e-12);

    // The numbers are the library's: serde_json writes f64 so that they read back exactly.
    let r = read_recording(&rec, &ReadOptions::default()).unwrap();
    let samples = Samples {
        time_s: &r.time_s,
        accel_mps2: &r.accel_mps2,
        position_m: &r.position_m,
        sample_rate_hz: r.sample_rate_hz,
    };
    let lib = derive_recording(
        &samples,
        &[],
        &TrackSource::Fixed(railrough_io::read_model(&model).unwrap()),
        &DeriveSettings::default(),
        None,
        &|_, _| {},
    )
    .unwrap();
    for (s, l) in sections.iter().zip(&lib.sections) {
        for (b, lb) in s["bands"].as_array().unwrap().iter().zip(&l.bands) {
            assert!((f(&b["level_db"]) - lb.level_db).abs() < 1e-12);
        }
    }

    // --narrowband adds the PSD on the j / L wavenumber grid (dk = 0.25 cycles/m).
    let doc = derive_json(&rec, &model, &["--narrowband"]);
    let nb = &doc["sections"][0]["narrowband"];
    assert!((f(&nb["dk_cpm"]) - 0.25).abs() < 1e-12);
    let w = nb["wavelength_m"].as_array().unwrap();
    assert_eq!(w.len(), nb["psd"].as_array().unwrap().len());
    assert!((f(&w[0]) - 4.0).abs() < 1e-12);
}

#[test]
fn text_report_csv_map_and_plots() {
    let fs = SMALL_FS;
    // 3 sections of 3 m and a 1 m tail.
    let rec = write_csv(&rows((10.0 / SMALL_V * fs) as usize, fs, SMALL_V), true);
    let model = model_file();
    let csv = temp_path("map.csv");
    let dir = temp_path("figs");
    let mut args = SMALL.to_vec();
    args.extend([
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        dir.to_str().unwrap(),
    ]);
    let out = derive(&rec, &model, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("wavelength (m)") && text.contains("exceedance (dB)"),
        "{text}"
    );
    assert!(
        text.contains("summary:") && text.contains("skipped"),
        "{text}"
    );
    assert_eq!(
        text.matches("bands (").count(),
        3,
        "one summary line per section, once"
    );

    // The long table: one row per section x band of the sections' band union.
    let table = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        lines[0],
        "channel,section,start_m,end_m,speed_mps,wavelength_m,level_db,limit_db,\
         exceedance_db,resolved,trustworthy"
    );
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == 11), "{table}");
    let sections: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[1]).collect();
    assert_eq!(sections.len(), 3, "{table}");
    assert_eq!(
        rows.len() % 3,
        0,
        "every section has a row per band: {table}"
    );
    // Segments of 1 m report from the 0.25 m band.
    assert_eq!(rows[0][5], "0.25");
    assert!(rows.iter().all(|r| r[0] == "accel_mps2" && r[9] == "true"));

    for i in 0..3 {
        let svg = std::fs::read_to_string(dir.join(format!("section-{i:03}.svg"))).unwrap();
        assert!(svg.contains("Wavelength (m)"), "axis label");
        assert!(
            svg.contains("Roughness level (dB re 1 \u{b5}m)"),
            "axis label"
        );
        assert!(svg.contains("ISO 3095:2013 limit"));
        let png = std::fs::read(dir.join(format!("section-{i:03}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
    let heat = std::fs::read_to_string(dir.join("map.svg")).unwrap();
    assert!(heat.contains("Position (m)"));
    assert!(dir.join("map.png").exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn every_figure_has_its_table_with_the_reports_numbers() {
    let fs = SMALL_FS;
    // 3 sections of 3 m and a 1 m tail (skipped: a missing column of the maps).
    let rec = write_csv(&rows((10.0 / SMALL_V * fs) as usize, fs, SMALL_V), true);
    let model = model_file();
    let dir = temp_path("figs-tables");
    let mut args = SMALL.to_vec();
    args.extend(["--plot", dir.to_str().unwrap()]);
    let doc = derive_json(&rec, &model, &args);
    let sections = doc["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 3);

    // Every figure file has a table of the same name.
    let figures = assert_every_figure_has_its_table(&dir);
    // Three section spectra and two maps, SVG and PNG each.
    assert_eq!(figures, 2 * (3 + 2));

    let num = |c: &str| -> f64 { c.parse().unwrap_or_else(|_| panic!("'{c}' is a number")) };
    for s in sections {
        let i = s["index"].as_u64().unwrap();
        let (header, rows) = table_of(&dir.join(format!("section-{i:03}.csv")));
        assert_eq!(header, ["series", "wavelength_m", "level_db"]);
        let derived: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r[0] == "derived rail roughness")
            .map(|r| (num(&r[1]), num(&r[2])))
            .collect();
        let bands = s["bands"].as_array().unwrap();
        assert_eq!(derived.len(), bands.len());
        for ((w, l), b) in derived.iter().zip(bands) {
            // The same f64, written in its shortest round-trip form by both.
            assert_eq!(w.to_bits(), b["wavelength_m"].as_f64().unwrap().to_bits());
            assert_eq!(l.to_bits(), b["level_db"].as_f64().unwrap().to_bits());
        }
    }

    // The maps: one row per column (section or skipped stretch) x band, the section's band
    // level or exceedance where it has one, and why not where it has none.
    for (stem, key) in [("map", "level_db"), ("map-exceedance", "exceedance_db")] {
        let (header, rows) = table_of(&dir.join(format!("{stem}.csv")));
        assert_eq!(
            header,
            [
                "section",
                "start_m",
                "end_m",
                "wavelength_m",
                key,
                "missing"
            ]
        );
        let mut cells = 0;
        for s in sections {
            let i = s["index"].as_u64().unwrap().to_string();
            let mine: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == i).collect();
            assert!(!mine.is_empty(), "section {i} in {stem}.csv");
            for r in &mine {
                let bits = |k: &str| s[k].as_f64().unwrap().to_bits();
                assert_eq!(num(&r[1]).to_bits(), bits("start_m"));
                assert_eq!(num(&r[2]).to_bits(), bits("end_m"));
                let band = s["bands"].as_array().unwrap().iter().find(|b| {
                    b["wavelength_m"].as_f64().map(f64::to_bits) == Some(num(&r[3]).to_bits())
                });
                match band.and_then(|b| b[key].as_f64()) {
                    Some(v) => {
                        assert_eq!(num(&r[4]).to_bits(), v.to_bits(), "{stem} {r:?}");
                        assert_eq!(r[5], "");
                        cells += 1;
                    }
                    None => assert!(r[4].is_empty() && !r[5].is_empty(), "{stem} {r:?}"),
                }
            }
        }
        assert!(cells > 0, "{stem}.csv holds values");
        // The skipped tail is a column of missing cells.
        assert!(
            rows.iter()
                .any(|r| r[0].is_empty() && r[5] == "skipped section"),
            "{stem}.csv"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn faults_are_excluded_and_reported_not_fatal() {
    let model = model_file();
    let fs = SMALL_FS;
    let n = (13.0 / SMALL_V * fs) as usize;

    // NaNs in 4.0-4.2 m (samples 1024..1075).
    let mut r = rows(n, fs, SMALL_V);
    for row in &mut r[1024..1075] {
        row.a = None;
    }
    let doc = derive_json(&write_csv(&r, true), &model, &SMALL);
    assert_eq!(doc["faults"][0]["kind"], "nonfinite");
    assert!(
        reasons(&doc).iter().any(|x| x.contains("nonfinite")),
        "{doc}"
    );

    // A dropout: 100 rows missing around 6 m.
    let mut r = rows(n, fs, SMALL_V);
    r.drain(1536..1636);
    let doc = derive_json(&write_csv(&r, true), &model, &SMALL);
    assert_eq!(doc["faults"][0]["kind"], "gap");
    assert!(reasons(&doc).iter().any(|x| x.contains("gap")), "{doc}");

    // A clipped run: the acceleration stuck at 0.5 for 200 samples around 8 m.
    let mut r = rows(n, fs, SMALL_V);
    for row in &mut r[2048..2248] {
        row.a = Some(0.5);
    }
    let doc = derive_json(&write_csv(&r, true), &model, &SMALL);
    assert_eq!(doc["faults"][0]["kind"], "clipped");
    assert!(reasons(&doc).iter().any(|x| x.contains("clipped")), "{doc}");

    // A 1 s stop at 5 m: the position holds while time runs on; 13 m travelled in all.
    let mut r = rows(n + fs as usize, fs, SMALL_V);
    let stop = (0.5 * fs) as usize;
    for (i, row) in r.iter_mut().enumerate() {
        row.x = SMALL_V * (i.min(stop) as f64 + i.saturating_sub(stop + fs as usize) as f64) / fs;
    }
    let doc = derive_json(&write_csv(&r, true), &model, &SMALL);
    assert!(
        doc["faults"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["kind"] == "stopped"),
        "{doc}"
    );
    assert!(reasons(&doc).iter().any(|x| x.contains("stopped")), "{doc}");
    // Nothing lost: every section of the 13 m travelled is derived or skipped.
    let derived = doc["sections"].as_array().unwrap().len();
    let skipped = doc["skipped"].as_array().unwrap().len();
    assert_eq!(
        derived + skipped,
        5,
        "4 sections of 3 m and the tail: {doc}"
    );
}

#[test]
fn fatal_inputs_give_one_clear_message() {
    let model = model_file();
    let fs = SMALL_FS;

    // Time going backwards.
    let mut r = rows(4000, fs, SMALL_V);
    r[2000].t = r[1000].t;
    let out = derive(&write_csv(&r, true), &model, &SMALL);
    assert_input_error(&out, &["time", "increas"]);

    // Too short for one section: 39 m of the 62 m a default section needs.
    let fs20 = 25600.0;
    let r = rows((39.0 / 20.0 * fs20) as usize, fs20, 20.0);
    let out = derive(&write_csv(&r, true), &model, &[]);
    assert_input_error(&out, &["39.00 m", "62.00 m"]);

    // A train that never moves.
    let mut r = rows(4000, fs, SMALL_V);
    for row in &mut r {
        row.x = 3.0;
    }
    let out = derive(&write_csv(&r, true), &model, &SMALL);
    assert_input_error(&out, &["never moves"]);

    // Missing file, invalid model.
    let out = derive(Path::new("/nonexistent/rec.csv"), &model, &[]);
    assert_input_error(&out, &["/nonexistent/rec.csv"]);
    let bad_model = temp_path("bad.toml");
    std::fs::write(&bad_model, TABLE1.replace("rail_mass", "rail_mas")).unwrap();
    let rec = write_csv(&rows(4000, fs, SMALL_V), true);
    let out = derive(&rec, &bad_model, &SMALL);
    assert_input_error(&out, &["rail_mas"]);

    // A start before the recording.
    let mut a = SMALL.to_vec();
    a.extend(["--start", "-5"]);
    let out = derive(&rec, &model, &a);
    assert_input_error(&out, &["--start", "before"]);
}

#[test]
fn speed_option_gives_positions_to_a_time_and_acceleration_recording() {
    let model = model_file();
    let fs = SMALL_FS;
    let rec = write_csv(&rows((7.0 / SMALL_V * fs) as usize, fs, SMALL_V), false);
    let out = derive(&rec, &model, &SMALL);
    assert_input_error(&out, &["--speed"]);
    let mut a = SMALL.to_vec();
    a.extend(["--speed", "10"]);
    let doc = derive_json(&rec, &model, &a);
    assert_eq!(doc["sections"].as_array().unwrap().len(), 2);
    // Positions are 10 m/s times the printed times: the speed is 10 m/s to rounding.
    assert!((f(&doc["sections"][0]["speed_mps"]) - 10.0).abs() < 1e-9);
    assert!(doc["recording"]["position_source"]
        .as_str()
        .unwrap()
        .contains("--speed"));
}

#[test]
fn track_file_sets_the_foundation_per_section() {
    let model = model_file();
    let fs = SMALL_FS;
    // 3 sections of 3 m.
    let rec = write_csv(&rows((9.5 / SMALL_V * fs) as usize, fs, SMALL_V), true);
    let base = derive_json(&rec, &model, &SMALL);
    // As `railrough identify --json` prints it (with more fields than are used).
    let ident = temp_path("identified.json");
    std::fs::write(
        &ident,
        r#"{"sections": [
            {"start_m": 0.0, "end_m": 3.0, "foundation_stiffness": 9.5e7,
             "foundation_damping": 4.1e4, "trustworthy": true, "residual_rms_db": 1.1},
            {"start_m": 3.0, "end_m": 6.0, "foundation_stiffness": 2.0e7,
             "foundation_damping": 9.0e4, "trustworthy": false}],
           "skipped": []}"#,
    )
    .unwrap();
    let mut a = SMALL.to_vec();
    a.extend(["--track", ident.to_str().unwrap()]);
    let doc = derive_json(&rec, &model, &a);
    let s = doc["sections"].as_array().unwrap();
    assert_eq!(s.len(), 3);
    // Section 0: the trustworthy identified values, exactly as given.
    assert!((f(&s[0]["foundation_stiffness"]) - 9.5e7).abs() < 1e-6);
    assert!((f(&s[0]["foundation_damping"]) - 4.1e4).abs() < 1e-9);
    assert!(s[0]["track_source"]
        .as_str()
        .unwrap()
        .starts_with("identified"));
    // Section 1: its stretch is not trustworthy, section 2 has none: the model file's.
    for (i, why) in [(1, "not trustworthy"), (2, "no identified stretch")] {
        assert!((f(&s[i]["foundation_stiffness"]) - 77.0e6).abs() < 1e-6);
        let src = s[i]["track_source"].as_str().unwrap();
        assert!(src.starts_with("model file") && src.contains(why), "{src}");
    }
    assert_eq!(doc["track"]["trustworthy"], 1);
    // The foundation changes the transfer function, hence the levels of section 0 only.
    let lvl = |d: &Value, i: usize| -> Vec<f64> {
        d["sections"][i]["bands"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| f(&b["level_db"]))
            .collect()
    };
    let changed = lvl(&doc, 0)
        .iter()
        .zip(lvl(&base, 0))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // 77 -> 95 MN/m^2 moves P2 and the long-wavelength levels by tenths of a dB or more.
    assert!(changed > 0.05, "{changed}");
    assert_eq!(lvl(&doc, 1), lvl(&base, 1));

    // A file without the needed fields is an input error naming the file.
    std::fs::write(&ident, r#"{"sections": [{"start_m": 0.0}]}"#).unwrap();
    let out = derive(&rec, &model, &a);
    assert_input_error(&out, &["--track", "end_m"]);
}

#[test]
fn wheel_spectrum_is_energy_subtracted_per_band() {
    let model = model_file();
    let fs = SMALL_FS;
    let rec = write_csv(&rows((6.5 / SMALL_V * fs) as usize, fs, SMALL_V), true);
    let base = derive_json(&rec, &model, &SMALL);
    let b0 = &base["sections"][0]["bands"][0];
    let (w0, l0) = (f(&b0["wavelength_m"]), f(&b0["level_db"]));
    // A wheel exactly 3.0103 dB (a factor of 2 in energy) below the first band: the rail is
    // then as rough as the wheel, 3.0103 dB below the combined level.
    let lw = l0 - 10.0 * 2f64.log10();
    let wheel = temp_path("wheel.json");
    std::fs::write(
        &wheel,
        format!(
            r#"{{"kind": "railrough-wheel-spectrum", "version": 1, "circumference_m": 3.4558,
                "start_m": 0.0, "end_m": 62.2, "speed_mps": 20.0,
                "bands": [{{"wavelength_m": {w0}, "level_db": {lw}}}]}}"#
        ),
    )
    .unwrap();
    let mut a = SMALL.to_vec();
    a.extend(["--wheel-spectrum", wheel.to_str().unwrap()]);
    let doc = derive_json(&rec, &model, &a);
    let s = &doc["sections"][0];
    assert_eq!(s["wheel_subtracted"], true);
    let b = &s["bands"][0];
    // 10 lg(2x - x) = 10 lg x: 1e-9 dB is rounding.
    assert!((f(&b["level_db"]) - lw).abs() < 1e-9, "{b}");
    assert!((f(&b["combined_level_db"]) - l0).abs() < 1e-12);
    assert!((f(&b["wheel_level_db"]) - lw).abs() < 1e-12);
    assert_eq!(b["wheel_floored"], false);
    // Bands the stored spectrum lacks are left as they were.
    let b1 = &s["bands"][1];
    assert!(b1["wheel_level_db"].is_null());
    assert!((f(&b1["level_db"]) - f(&base["sections"][0]["bands"][1]["level_db"])).abs() < 1e-12);

    // Not a wheel spectrum: an input error naming the option.
    std::fs::write(&wheel, r#"{"kind": "something else"}"#).unwrap();
    let out = derive(&rec, &model, &a);
    assert_input_error(&out, &["--wheel-spectrum"]);
}

#[test]
fn speed_column_is_integrated_and_start_shifts_the_sections() {
    let model = model_file();
    let fs = SMALL_FS;
    // time_s, accel_mps2, speed_mps: 0.5 s at 8 m/s then 0.5 s at 12 m/s, 10 m in all.
    let n = (0.5 * fs) as usize;
    let mut noise = Noise(NOISE_SEED);
    let mut s = String::from("time_s,accel_mps2,speed_mps\n");
    for i in 0..(2 * n) {
        let v = if i < n { 8.0 } else { 12.0 };
        writeln!(s, "{:e},{:e},{v}", i as f64 / fs, noise.next()).unwrap();
    }
    let rec = temp_path("speed.csv");
    std::fs::write(&rec, s).unwrap();
    let mut a = SMALL.to_vec();
    a.extend(["--start", "1.5"]);
    let doc = derive_json(&rec, &model, &a);
    assert!(doc["recording"]["position_source"]
        .as_str()
        .unwrap()
        .contains("speed_mps"));
    let secs = doc["sections"].as_array().unwrap();
    // From 1.5 m: 1.5-4.5 m and 4.5-7.5 m; the trapezoidal positions put 4 m at the speed
    // change, so the first section is at 8 m/s but for its last 0.5 m, the second at 12 m/s.
    assert_eq!(secs.len(), 2, "{doc}");
    assert!((f(&secs[0]["start_m"]) - 1.5).abs() < 1e-12);
    assert!((f(&secs[1]["end_m"]) - 7.5).abs() < 1e-12);
    // Segment-mean speeds lie between the two speeds (1e-9 m/s: rounding of positions).
    for sec in secs {
        assert!(f(&sec["speed_min_mps"]) >= 8.0 - 1e-9);
        assert!(f(&sec["speed_max_mps"]) <= 12.0 + 1e-9);
    }
    assert!((f(&secs[0]["speed_min_mps"]) - 8.0).abs() < 1e-9);
    assert!((f(&secs[1]["speed_max_mps"]) - 12.0).abs() < 1e-9);
}
