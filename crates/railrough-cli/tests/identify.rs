//! End-to-end tests of `railrough identify`: a recording simulated through the library
//! (Table 1 over ISO 3095 limit roughness, 20 m/s, 25.6 kHz), written to a temporary CSV,
//! and the binary run on it.

mod common;

use common::{railrough, run_on, stderr, temp_path, write_temp};
use railrough_dynamics::{simulate, Contact, Model, SimSettings, SpeedProfile};
use railrough_spectra::{iso3095_2013_limit_extended, synthesize, Band, SynthesisSpec};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

/// Roughness seed of the simulated recording.
const ROUGHNESS_SEED: u64 = 0x1D_2025;
const FS_HZ: f64 = 25_600.0;
const SPEED_MPS: f64 = 20.0;
/// 5 m of start-up, one 124 m section of 30 x 8 m, 3 m left over.
const LENGTH_M: f64 = 132.0;

/// The model file: Table 1 with the foundation 30 % stiffer and 24 % less damped than the
/// simulated track (77 MN/m^2, 32.8 kN s/m^2), as a starting point from elsewhere.
const START_MODEL: &str = r#"
[vehicle]
wheel_mass = 600.0
bogie_mass = 1000.0
suspension_stiffness = 1.40e6
suspension_damping = 30.0e3
wheel_diameter = 1.1

[track]
contact_stiffness = 1.35e9
rail_mass = 56.0
rail_bending_stiffness = 4.86e6
foundation_stiffness = 100.0e6
foundation_damping = 25.0e3
"#;

fn model_file() -> PathBuf {
    write_temp("model.toml", START_MODEL)
}

/// The simulated recording, written once.
fn recording() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        // The shortest synthesised band stays below the ABA's Nyquist wavenumber.
        let k_nyq = FS_HZ / (2.0 * SPEED_MPS);
        let mut shortest = Band::new(0);
        while Band::new(shortest.index + 1).upper_wavenumber() < k_nyq {
            shortest = Band::new(shortest.index + 1);
        }
        let spec = SynthesisSpec {
            target: iso3095_2013_limit_extended(),
            offset_db: 0.0,
            longest_band: Band::from_nominal_wavelength(2.0),
            shortest_band: Some(shortest),
            seed: ROUGHNESS_SEED,
            gaussian: true,
        };
        let rail = synthesize(&spec, LENGTH_M + 5.0, 0.25e-3).unwrap();
        let out = simulate(
            &Model::table1(),
            &SpeedProfile::Constant(SPEED_MPS),
            LENGTH_M,
            FS_HZ,
            &|x| rail.at(x),
            &|_| 0.0,
            Contact::Linear,
            &SimSettings::default(),
            &mut |_| {},
        )
        .unwrap();
        let mut text = String::from("time_s,position_m,accel_mps2\n");
        for i in 0..out.time_s.len() {
            writeln!(
                text,
                "{},{},{}",
                out.time_s[i], out.position_m[i], out.accel_mps2[i]
            )
            .unwrap();
        }
        write_temp("recording.csv", &text)
    })
}

fn identify(rec: &Path, model: &Path, extra: &[&str]) -> Output {
    run_on("identify", rec, model, extra)
}

fn identify_json(extra: &[&str]) -> Value {
    let mut args = vec!["--json", "--start", "5"];
    args.extend_from_slice(extra);
    let out = identify(recording(), &model_file(), &args);
    assert!(out.status.success(), "{}", stderr(&out));
    // Standard output holds exactly one JSON document.
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

fn f(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("expected a number, got {v}"))
}

/// Asserts a clean failure: the exit status, a one- or two-line message on standard error
/// that names every needle, no panic, nothing on standard output.
fn assert_failure(out: &Output, code: i32, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    if code == 1 {
        assert!(err.starts_with("error: "), "{err}");
        let lines = err.trim_end().lines().count();
        assert!((1..=2).contains(&lines), "one or two lines: {err}");
    }
    for n in needles {
        assert!(err.contains(n), "message should name '{n}': {err}");
    }
    assert!(out.stdout.is_empty(), "nothing on stdout for a failure");
}

#[test]
fn help_gives_units() {
    let out = railrough(&["identify", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "m/s",
        "Hz",
        "in m",
        "count",
        "--segment-length",
        "--segments",
        "--overlap",
        "--start",
        "--roughness-order",
        "--fmin",
        "--fmax",
        "--json",
        "--plot",
        "dB re 1 (m/s^2)^2/Hz",
        "Exit status",
    ] {
        assert!(text.contains(needle), "help lacks '{needle}': {text}");
    }
}

#[test]
fn json_has_the_interface_shape() {
    let doc = identify_json(&[]);
    let sections = doc["sections"].as_array().expect("sections array");
    assert_eq!(sections.len(), 1);
    let s = &sections[0];
    // One 124 m section (30 x 8 m at 50 %) from --start 5.
    assert!((f(&s["start_m"]) - 5.0).abs() < 1e-9);
    assert!((f(&s["end_m"]) - 129.0).abs() < 1e-9);
    assert!((f(&s["speed_mps"]) - SPEED_MPS).abs() < 1e-6);
    assert_eq!(s["segments_used"], 30);
    // The fit moves the model file's foundation (100 MN/m^2, 25 kN s/m^2) to the simulated
    // one (77 MN/m^2, 32.8 kN s/m^2). identify_e2e tests the accuracy over five seeds (5 %
    // and 25 %); this seed gives -0.7 % and -2.3 %, so 5 % and 25 % hold here too.
    let k = f(&s["foundation_stiffness"]);
    let c = f(&s["foundation_damping"]);
    assert!((k / 77.0e6 - 1.0).abs() < 0.05, "k'_f {k}");
    assert!((c / 32.8e3 - 1.0).abs() < 0.25, "c'_f {c}");
    assert_eq!(s["trustworthy"], true, "{}", s["warnings"]);
    assert!(s["warnings"].as_array().unwrap().is_empty());
    for flag in [
        "no_clear_peak",
        "heavily_damped",
        "at_bound",
        "fit_failed",
        "poor_fit",
    ] {
        assert_eq!(s["flags"][flag], false, "{flag}");
    }
    // Standard errors in the parameters' units: a few per cent of the values.
    let sk = f(&s["stiffness_std_error"]);
    let sc = f(&s["damping_std_error"]);
    assert!(
        sk > 0.0 && sk < 0.05 * k && sc > 0.0 && sc < 0.25 * c,
        "{sk} {sc}"
    );
    assert!(f(&s["stiffness_damping_correlation"]).abs() <= 1.0);
    // The residual is near the 0.80 dB scatter of a 30-average spectrum.
    assert!((0.5..1.2).contains(&f(&s["residual_rms_db"])));
    assert!((f(&s["expected_residual_rms_db"]) - 0.80).abs() < 0.01);
    assert!(s["iterations"].as_u64().unwrap() >= 1);
    assert!(s["termination"].as_str().unwrap().starts_with("converged"));
    assert_eq!(s["converged"], true);
    // The window: 0.7 to 4 times the detected peak (near the 63.7 Hz |H| peak).
    let peak = f(&s["detected_peak_hz"]);
    assert!((58.0..70.0).contains(&peak), "peak {peak}");
    let w = &s["window"];
    assert_eq!(w["rule"], "around-peak");
    assert!((f(&w["low_hz"]) / peak - 0.7).abs() < 0.05);
    assert!((f(&w["high_hz"]) / peak - 4.0).abs() < 0.05);
    assert!(w["lines"].as_u64().unwrap() > 50);
    assert!(f(&s["peak_prominence_db"]) > f(&s["peak_threshold_db"]));
    assert!((f(&s["start_foundation_stiffness"]) - 100.0e6).abs() < 1.0);
    assert!((f(&s["start_foundation_damping"]) - 25.0e3).abs() < 1e-6);
    assert!(f(&s["fitted_p2_hz"]) < f(&s["start_p2_hz"]));
    // The Cano et al. baseline at the detected peak.
    let cano = &s["cano"];
    assert!((f(&cano["peak_frequency_hz"]) - peak).abs() < 1e-9);
    assert!(f(&cano["foundation_stiffness"]) > 0.0 && f(&cano["mass_kg"]) > 600.0);
    // The reference fit's roughness: order 1, with the band-step term or on the ISO shape.
    assert_eq!(s["roughness"]["order"], 1);
    assert!(["steps", "none"].contains(&s["roughness"]["band_term"].as_str().unwrap()));
    // The uncertainty: a 95 % interval around the value, the total standard error at least
    // its statistical part, from a family of fits.
    let lo = f(&s["stiffness_interval_95"][0]);
    let hi = f(&s["stiffness_interval_95"][1]);
    assert!(lo < k && k < hi, "{lo} {k} {hi}");
    // exp(+-1.96 sigma) in ln k: the interval spans about 2 x 1.96 standard errors.
    assert!(((hi - lo) / (2.0 * 1.96 * sk) - 1.0).abs() < 0.05);
    assert!(f(&s["stiffness_statistical_std_error"]) <= sk);
    assert!(f(&s["stiffness_model_std_error"]) <= sk);
    assert!(f(&s["damping_interval_95"][0]) < c && c < f(&s["damping_interval_95"][1]));
    assert!(s["candidate_fits"].as_u64().unwrap() > 1);
    assert!(s["narrow_lines_hz"].as_array().unwrap().is_empty());
    assert_eq!(s["flags"]["uncertain"], false);

    // The 3 m after the section is skipped as the remainder, with the reason.
    let skipped = doc["skipped"].as_array().unwrap();
    assert_eq!(skipped.len(), 1);
    assert!((f(&skipped[0]["start_m"]) - 129.0).abs() < 1e-9);
    assert!(skipped[0]["reason"].as_str().unwrap().contains("remainder"));
    assert!(doc["faults"].as_array().unwrap().is_empty());
    assert_eq!(doc["settings"]["segment_length_m"], 8.0);
    assert_eq!(doc["settings"]["segments"], 30);
    assert!((f(&doc["recording"]["sample_rate_hz"]) - FS_HZ).abs() < 1e-6);
    assert!((f(&doc["model"]["foundation_stiffness"]) - 100.0e6).abs() < 1.0);
}

#[test]
fn derive_accepts_the_json_as_its_track_file() {
    let doc = identify_json(&[]);
    let track = write_temp("identified.json", &doc.to_string());
    let model = model_file();
    let out = railrough(&[
        "derive",
        recording().to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--track",
        track.to_str().unwrap(),
        "--start",
        "5",
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let derived: Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &derived["sections"][0];
    // The first 62 m section lies inside the identified stretch and takes its foundation.
    assert!(
        s["track_source"]
            .as_str()
            .unwrap()
            .starts_with("identified"),
        "{}",
        s["track_source"]
    );
    let k = f(&doc["sections"][0]["foundation_stiffness"]);
    assert!((f(&s["foundation_stiffness"]) / k - 1.0).abs() < 1e-12);
}

#[test]
fn text_report_fixed_window_and_options() {
    let out = identify(
        recording(),
        &model_file(),
        &["--start", "5", "--fmin", "40", "--fmax", "200"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "k'_f MN/m^2",
        "c'_f kNs/m^2",
        "window Hz",
        "5.0-129.0",
        "yes",
        "skipped:",
    ] {
        assert!(text.contains(needle), "report lacks '{needle}': {text}");
    }
    // --fmin/--fmax fix the window to the lines inside 40-200 Hz.
    let doc = identify_json(&["--fmin", "40", "--fmax", "200", "--roughness-order", "2"]);
    let s = &doc["sections"][0];
    assert_eq!(s["window"]["rule"], "fixed");
    assert!(f(&s["window"]["low_hz"]) >= 40.0 && f(&s["window"]["high_hz"]) <= 200.0);
    assert_eq!(s["roughness"]["order"], 2);
    // Shorter segments: 4 m lines are 5 Hz apart, and a section of 30 x 4 m is 62 m.
    let doc = identify_json(&["--segment-length", "4", "--roughness-bands", "none"]);
    let s = &doc["sections"][0];
    assert!((f(&s["end_m"]) - 67.0).abs() < 1e-9);
    assert_eq!(s["roughness"]["band_term"], "none");
    assert_eq!(doc["sections"].as_array().unwrap().len(), 2);
}

#[test]
fn plot_writes_svg_and_png_per_section() {
    let dir = temp_path("figures");
    let out = identify(
        recording(),
        &model_file(),
        &["--start", "5", "--plot", dir.to_str().unwrap(), "--json"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(dir.join("identify-section-000.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("fitted") && svg.contains("start"));
    let png = std::fs::read(dir.join("identify-section-000.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // The JSON still goes to stdout alone; the note about the figures to stderr.
    serde_json::from_slice::<Value>(&out.stdout).unwrap();
    assert!(stderr(&out).contains("figure"));
}

#[test]
fn bad_input_gives_one_clear_message() {
    let model = model_file();
    let rec = recording();
    // A missing model file is named.
    let missing = temp_path("missing.toml");
    let out = identify(rec, &missing, &[]);
    assert_failure(&out, 1, &["missing.toml"]);
    // A recording shorter than one section: say what is needed.
    let short = write_temp(
        "short.csv",
        &(0..2000).fold(
            String::from("time_s,position_m,accel_mps2\n"),
            |mut s, i| {
                let t = i as f64 / 1000.0;
                writeln!(s, "{t},{},{}", 20.0 * t, (37.0 * t).sin()).unwrap();
                s
            },
        ),
    );
    let out = identify(&short, &model, &[]);
    assert_failure(&out, 1, &["124.00 m", "40.00 m"]);
    // Not a recording.
    let junk = write_temp("junk.csv", "time_s,accel_mps2\n0,abc\n");
    let out = identify(&junk, &model, &[]);
    assert_failure(&out, 1, &["junk.csv"]);
    // A window the wrong way round.
    let out = identify(rec, &model, &["--fmin", "200", "--fmax", "40"]);
    assert_failure(&out, 1, &["--fmin", "--fmax"]);
    // --start before the recording.
    let out = identify(rec, &model, &["--start", "-10"]);
    assert_failure(&out, 1, &["--start"]);
    // Usage errors (clap, status 2): --fmin alone, an order out of range, a bad term.
    let out = identify(rec, &model, &["--fmin", "40"]);
    assert_failure(&out, 2, &["--fmax"]);
    let out = identify(rec, &model, &["--roughness-order", "4"]);
    assert_failure(&out, 2, &["--roughness-order"]);
    let out = identify(rec, &model, &["--roughness-bands", "wiggly"]);
    assert_failure(&out, 2, &["steps, none or offsets"]);
    let out = identify(rec, &model, &["--segment-length", "0"]);
    assert_failure(&out, 2, &["greater than 0"]);
}
