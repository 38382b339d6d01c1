//! End-to-end tests of `railrough separate`: the documented JSON, the stored
//! wheel spectrum, the figures, and clean failures.
//!
//! The recording is simulated by the library in the test (Table 1 at 20 m/s and 25.6 kHz,
//! ISO 3095:2013 rail roughness, a CNOSSOS cast-iron wheel + 8 dB of diameter 1.104 m
//! against the model's 1.1 m) and kept short: 6 revolutions per section and spectra over
//! 10 x 2 m segments, so that one section needs 20.84 m and 45 m of track hold two.
//! Whether the levels are right is the derive crate's end-to-end concern
//! (`tests/separate_e2e.rs` there); here the binary must report what the library computes.

mod common;

use common::{model_file, railrough, run_on, stderr, temp_path};
use railrough_derive::separate::{separate_recording, wheel_spectrum, Separation};
use railrough_derive::{
    DeriveSettings, Samples, SeparateSettings, WheelSpectrum, WHEEL_SPECTRUM_KIND,
};
use railrough_dynamics::{simulate, Contact, Model, SimSettings, SpeedProfile};
use railrough_io::{read_recording, write_recording_csv, ReadOptions};
use railrough_spectra::{
    cnossos_wheel, iso3095_2013_limit_extended, synthesize, synthesize_wheel, Band, SynthesisSpec,
    WheelClass,
};
use serde_json::Value;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

const RAIL_SEED: u64 = 0x5E9A_0001;
const WHEEL_SEED: u64 = 0x5E9A_0002;
const FS: f64 = 25600.0;
const SPEED: f64 = 20.0;
/// The simulated wheel; the model file says 1.1 m.
const D_TRUE: f64 = 1.104;

/// The short-section options every run here uses.
const SHORT: [&str; 6] = [
    "--revolutions",
    "6",
    "--segments",
    "10",
    "--segment-length",
    "2",
];

fn spec(target: railrough_spectra::BandSpectrum, offset_db: f64, seed: u64) -> SynthesisSpec {
    SynthesisSpec {
        target,
        offset_db,
        longest_band: Band::from_nominal_wavelength(1.0),
        // The 2 mm band's short edge (561 cycles/m) stays below the Nyquist wavenumber of
        // 25.6 kHz at 20 m/s (640 cycles/m).
        shortest_band: Band::from_nominal_wavelength(0.002),
        seed,
        gaussian: true,
    }
}

/// A simulated recording of `length_m` of track, written as CSV.
fn recording(length_m: f64) -> PathBuf {
    let rail = synthesize(
        &spec(iso3095_2013_limit_extended(), 0.0, RAIL_SEED),
        length_m + 5.0,
        0.25e-3,
    )
    .unwrap();
    let wheel = synthesize_wheel(
        &spec(cnossos_wheel(WheelClass::CastIron), 8.0, WHEEL_SEED),
        D_TRUE,
        0.25e-3,
    )
    .unwrap();
    let out = simulate(
        &Model::table1(),
        &SpeedProfile::Constant(SPEED),
        length_m,
        FS,
        &|x| rail.at(x),
        &|s| wheel.at(s),
        Contact::Linear,
        &SimSettings::default(),
        &mut |_| {},
    )
    .unwrap();
    let p = temp_path("rec.csv");
    write_recording_csv(&p, &out.time_s, &out.position_m, &out.accel_mps2).unwrap();
    p
}

/// 45 m: two sections of 20.84 m and a remainder.
fn two_sections() -> &'static Path {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| recording(45.0))
}

fn separate(rec: &Path, model: &Path, extra: &[&str]) -> Output {
    let mut args = SHORT.to_vec();
    args.extend_from_slice(extra);
    run_on("separate", rec, model, &args)
}

fn separate_json(rec: &Path, model: &Path, extra: &[&str]) -> Value {
    let mut e = vec!["--json"];
    e.extend_from_slice(extra);
    let out = separate(rec, model, &e);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

/// A clean failure: non-zero exit, one or two lines starting `error:` that name every
/// needle, nothing on stdout, no panic.
fn assert_clean_failure(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert!(!out.status.success(), "expected failure, stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines = err.trim_end().lines().count();
    assert!((1..=2).contains(&lines), "one or two lines: {err}");
    assert!(err.starts_with("error"), "{err}");
    for n in needles {
        assert!(err.contains(n), "message should name '{n}': {err}");
    }
    assert!(out.stdout.is_empty());
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn levels(component: &Value) -> Vec<(f64, f64)> {
    component["bands"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| (f(&b["wavelength_m"]), f(&b["level_db"])))
        .collect()
}

/// The library's separation of a recording file with the short-section settings.
fn library(rec: &Path) -> Separation {
    let r = read_recording(rec, &ReadOptions::default()).unwrap();
    let samples = Samples {
        time_s: &r.time_s,
        accel_mps2: &r.accel_mps2,
        position_m: &r.position_m,
        sample_rate_hz: r.sample_rate_hz,
    };
    let settings = DeriveSettings {
        segment_length_m: 2.0,
        segments: 10,
        ..DeriveSettings::default()
    };
    let sep = SeparateSettings {
        revolutions: 6,
        ..SeparateSettings::for_wheel_diameter(1.1)
    };
    separate_recording(
        &samples,
        &[],
        &Model::table1(),
        &settings,
        &sep,
        None,
        &|_, _| {},
    )
    .unwrap()
}

#[test]
fn json_follows_the_interface_and_matches_the_library() {
    let rec = two_sections();
    let model = model_file();
    let doc = separate_json(rec, &model, &[]);
    let sections = doc["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 2, "{doc}");
    let c_true = PI * D_TRUE;
    for (i, s) in sections.iter().enumerate() {
        let (start, end) = (f(&s["start_m"]), f(&s["end_m"]));
        let c = &s["circumference"];
        // The wheel is 4 mm larger than the model's: the estimate finds it (12.6 mm
        // longer) and is used. Six revolutions make the energy peak three times wider than
        // eighteen; 0.2 mm (the acceptance tolerance) is still 40 times the error measured at
        // eighteen (derive crate, separate_e2e).
        assert_eq!(c["used_estimate"], Value::Bool(true), "{c}");
        let used = f(&c["used_m"]);
        assert!(
            (used - c_true).abs() < 2e-4,
            "section {i}: {used} vs {c_true}"
        );
        assert!((f(&c["nominal_m"]) - PI * 1.1).abs() < 1e-12);
        // end = start + N C (1e-9 m is rounding).
        assert!((end - start - 6.0 * used).abs() < 1e-9, "{start} {end}");
        // Consecutive sections, each separation_length long: 6 x pi x 1.1 x 1.005.
        assert!((start - i as f64 * 6.0 * PI * 1.1 * 1.005).abs() < 1e-9);
        let rail = levels(&s["rail"]);
        let wheel = levels(&s["wheel"]);
        let combined = levels(&s["combined"]);
        let psd = levels(&s["rail_psd_subtraction"]);
        // Bands from a quarter of the 2 m segments down to 4 mm, the same in each component.
        assert!((rail[0].0 - 0.5).abs() < 1e-12, "{rail:?}");
        assert!((rail.last().unwrap().0 - 0.004).abs() < 1e-12);
        for other in [&wheel, &combined, &psd] {
            assert_eq!(other.len(), rail.len());
            // Nominal wavelengths are printed labels: equal to well below 1e-12 m.
            assert!(other
                .iter()
                .zip(&rail)
                .all(|(a, b)| (a.0 - b.0).abs() < 1e-12));
        }
        assert!(rail.iter().chain(&wheel).all(|b| b.1.is_finite()));
        // The comb diagnostic, one per band.
        let comb = s["comb_rejection"].as_array().unwrap();
        assert_eq!(comb.len(), rail.len());
        for k in ["broadband_db", "nonsync_db", "nonsync_minus_rail_db"] {
            assert!(comb.iter().all(|b| b[k].is_f64()), "{k}");
        }
        assert!(s["leak_warnings_m"].is_array());
        assert!(s.get("narrowband").is_none(), "only with --narrowband");
    }
    // The remainder (45 - 2 x 20.84 m) is listed with its reason.
    let skipped = doc["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 1, "{skipped:?}");
    assert!(skipped[0]["reason"]
        .as_str()
        .unwrap()
        .contains("shorter than a separation section"));
    assert_eq!(doc["faults"], Value::Array(vec![]));
    assert_eq!(doc["settings"]["revolutions"], 6);

    // The binary reports what the library computes on the same file.
    let lib = library(rec);
    for (s, l) in sections.iter().zip(&lib.sections) {
        for (name, bands) in [
            ("rail", &l.rail.bands),
            ("wheel", &l.wheel.bands),
            ("combined", &l.combined.bands),
        ] {
            for (j, b) in levels(&s[name]).iter().zip(bands.iter()) {
                // serde_json parses floats to within an ulp (without its float_roundtrip
                // feature), so 1e-12 dB.
                assert!(
                    (j.1 - b.level_db).abs() < 1e-12,
                    "{name} {} {}",
                    j.0,
                    b.level_db
                );
            }
        }
    }
}

#[test]
fn wheel_out_round_trips_into_a_wheel_spectrum_that_derive_accepts() {
    let rec = two_sections();
    let model = model_file();
    let out_path = temp_path("wheel.json");
    let doc = separate_json(rec, &model, &["--wheel-out", out_path.to_str().unwrap()]);
    let w: WheelSpectrum =
        serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(w.kind, WHEEL_SPECTRUM_KIND);
    assert_eq!(w.version, 1);
    assert_eq!(doc["wheel_out"]["sections_averaged"], 2);
    // The stored levels are the energy average of the two sections' wheel levels.
    let sections = doc["sections"].as_array().unwrap();
    let a = levels(&sections[0]["wheel"]);
    let b = levels(&sections[1]["wheel"]);
    assert_eq!(w.bands.len(), a.len());
    for ((stored, x), y) in w.bands.iter().zip(&a).zip(&b) {
        let mean = 10.0 * ((10f64.powf(x.1 / 10.0) + 10f64.powf(y.1 / 10.0)) / 2.0).log10();
        // Same arithmetic in another order: 1e-9 dB is rounding.
        assert!((stored.level_db - mean).abs() < 1e-9);
        assert!((stored.wavelength_m - x.0).abs() < 1e-12);
    }
    let used: Vec<f64> = sections
        .iter()
        .map(|s| f(&s["circumference"]["used_m"]))
        .collect();
    assert!((w.circumference_m - 0.5 * (used[0] + used[1])).abs() < 1e-12);
    // The library's wheel_spectrum over the same sections is the same document (to the ulp
    // that serde_json's float parsing may lose).
    let lib = wheel_spectrum(&library(rec).sections).unwrap();
    assert_eq!(lib.bands.len(), w.bands.len());
    assert!(lib
        .bands
        .iter()
        .zip(&w.bands)
        .all(|(a, b)| (a.wavelength_m - b.wavelength_m).abs() < 1e-12
            && (a.level_db - b.level_db).abs() < 1e-12));
    assert!((lib.circumference_m - w.circumference_m).abs() < 1e-12);
    assert!(wheel_spectrum(&[]).is_none());

    // `derive --wheel-spectrum` takes it (2 m segments: the stored bands cover it).
    let d = railrough(&[
        "derive",
        rec.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--segments",
        "10",
        "--segment-length",
        "2",
        "--wheel-spectrum",
        out_path.to_str().unwrap(),
        "--json",
    ]);
    assert!(d.status.success(), "{}", stderr(&d));
    let dj: Value = serde_json::from_slice(&d.stdout).unwrap();
    assert_eq!(dj["sections"][0]["wheel_subtracted"], Value::Bool(true));
}

#[test]
fn narrowband_plots_and_text() {
    let rec = two_sections();
    let model = model_file();
    let doc = separate_json(rec, &model, &["--narrowband"]);
    let nb = &doc["sections"][0]["narrowband"];
    let n = nb["wavelength_m"].as_array().unwrap().len();
    assert!(n > 100);
    for k in ["rail", "wheel", "combined", "rail_psd_subtraction"] {
        assert_eq!(nb[k].as_array().unwrap().len(), n, "{k}");
    }
    assert!((f(&nb["dk_cpm"]) - 0.5).abs() < 1e-12);

    let dir = temp_path("plots");
    let out = separate(rec, &model, &["--plot", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    for stem in ["separate-000", "separate-000-narrowband", "separate-001"] {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} is {len} bytes", p.display());
        }
    }
    // The text report names the circumference decision and every band.
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("circumference: nominal 3.45575 m"), "{text}");
    assert!(text.contains("estimate: raises the energy"), "{text}");
    assert!(text.contains("skipped"), "{text}");
}

#[test]
fn nominal_circumference_on_request() {
    let doc = separate_json(
        two_sections(),
        &model_file(),
        &["--no-estimate-circumference", "--wheel-diameter", "1.104"],
    );
    let c = &doc["sections"][0]["circumference"];
    assert_eq!(c["used_estimate"], Value::Bool(false));
    assert_eq!(c["estimated_m"], Value::Null);
    // --wheel-diameter replaces the model's (exact: pi x 1.104).
    assert!((f(&c["used_m"]) - PI * 1.104).abs() < 1e-12);
    assert_eq!(doc["settings"]["wheel_diameter_source"], "--wheel-diameter");
}

#[test]
fn bad_input_fails_cleanly() {
    let rec = two_sections();
    let model = model_file();
    // A recording too short for one section: 15 m against the 20.84 m needed.
    let short = recording(15.0);
    assert_clean_failure(
        &separate(&short, &model, &[]),
        &["separation section needs 20.84 m", "6 revolutions"],
    );
    // Default settings on the 45 m recording: 18 revolutions need 62.51 m.
    let out = railrough(&[
        "separate",
        rec.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
    ]);
    assert_clean_failure(&out, &["62.51 m", "18 revolutions"]);
    // Missing files.
    let missing = temp_path("nope.csv");
    assert_clean_failure(&separate(&missing, &model, &[]), &["nope.csv"]);
    assert_clean_failure(&separate(rec, &temp_path("nope.toml"), &[]), &["nope.toml"]);
    // A start beyond the recording.
    assert_clean_failure(
        &separate(rec, &model, &["--start", "1000"]),
        &["--start 1000 m lies outside the recording"],
    );
    assert_clean_failure(&separate(rec, &model, &["--start", "-5"]), &["--start"]);
    // Usage errors (clap, exit status 2): one revolution, a negative diameter, a search
    // beyond 5 %.
    for bad in [
        ["--revolutions", "1"],
        ["--wheel-diameter", "-1"],
        ["--circumference-search", "7"],
    ] {
        let mut args = vec![
            "separate",
            rec.to_str().unwrap(),
            "--model",
            model.to_str().unwrap(),
        ];
        args.extend_from_slice(&bad);
        let out = railrough(&args);
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"));
    }
}
