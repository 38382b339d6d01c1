//! End-to-end tests of the `railrough` binary: help, `model` output and error handling.

mod common;

use common::{railrough, stderr, temp_path, write_temp};
use std::path::PathBuf;
use std::process::Output;

const TABLE1: &str = r#"
[vehicle]
wheel_mass = 600.0              # kg
bogie_mass = 1000.0             # kg
suspension_stiffness = 1.40e6   # N/m
suspension_damping = 30.0e3     # N s/m
wheel_diameter = 1.1            # m

[track]
# model = "euler-winkler"
contact_stiffness = 1.35e9        # N/m
rail_mass = 56.0                  # kg/m
rail_bending_stiffness = 4.86e6   # N m^2
foundation_stiffness = 77.0e6     # N/m^2
foundation_damping = 32.8e3       # N s/m^2
"#;

fn write_model(text: &str) -> PathBuf {
    write_temp("model.toml", text)
}

/// Asserts a clean failure: non-zero exit, a short message naming `needle`, no panic.
fn assert_clean_failure(out: &Output, needle: &str) {
    let err = stderr(out);
    assert!(!out.status.success(), "expected failure, stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!err.contains("RUST_BACKTRACE"), "{err}");
    let lines = err.trim_end().lines().count();
    assert!(
        (1..=2).contains(&lines),
        "message should be one or two lines: {err}"
    );
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        err.contains(needle),
        "message should name '{needle}': {err}"
    );
    assert!(out.stdout.is_empty(), "nothing on stdout for a failure");
}

#[test]
fn help_lists_the_commands() {
    let out = railrough(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("model"), "{text}");
    assert!(text.contains("--quiet"), "{text}");

    let out = railrough(&["model", "--help"]);
    let text = String::from_utf8(out.stdout).unwrap();
    // Every numeric option says its unit.
    for unit in ["m/s", "Hz", "dB re 1 (m/s^2)/m", "count"] {
        assert!(text.contains(unit), "missing unit {unit}: {text}");
    }
}

#[test]
fn model_json_gives_p2_of_table1() {
    let model = write_model(TABLE1);
    let out = railrough(&[
        "model",
        "--model",
        model.to_str().unwrap(),
        "--json",
        "--points",
        "25",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The whole of stdout must be one JSON document.
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p2 = &doc["p2"];
    let f_acc = p2["accel_peak_hz"].as_f64().unwrap();
    let f_disp = p2["displacement_peak_hz"].as_f64().unwrap();
    // domain.md 8: 63.66 Hz and 61.85 Hz; the acceptance criterion is 0.05 Hz.
    assert!((f_acc - 63.66).abs() < 0.05, "{f_acc}");
    assert!((f_disp - 61.85).abs() < 0.05, "{f_disp}");
    // lambda = v / f at the default 20 m/s; 1e-12 relative is rounding only.
    let lambda = doc["wavelength_m"]["displacement_peak"].as_f64().unwrap();
    assert!((lambda - 20.0 / f_disp).abs() < 1e-12 * lambda);
    // K0 = 109.16 MN/m (domain.md 4(a)), printed to 0.01 MN/m.
    let k0 = doc["static_track_stiffness_n_per_m"].as_f64().unwrap();
    assert!((k0 / 1e6 - 109.16).abs() < 0.005, "{k0}");

    let t = &doc["transfer"];
    for key in ["f_hz", "magnitude", "level_db", "phase_deg"] {
        assert_eq!(t[key].as_array().unwrap().len(), 25, "{key}");
    }
    let f = t["f_hz"].as_array().unwrap();
    // Ends of the default range, 5 Hz and 5 kHz, up to the rounding of the log spacing.
    assert!((f[0].as_f64().unwrap() - 5.0).abs() < 1e-9);
    assert!((f[24].as_f64().unwrap() - 5000.0).abs() < 1e-6);
    let _ = std::fs::remove_file(model);
}

#[test]
fn model_text_report_and_plots() {
    let model = write_model(TABLE1);
    let svg = temp_path("h.svg");
    let png = temp_path("h.png");
    for plot in [&svg, &png] {
        let out = railrough(&[
            "model",
            "--model",
            model.to_str().unwrap(),
            "--speed",
            "30",
            "--plot",
            plot.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(text.contains("63.663 Hz"), "{text}");
        assert!(text.contains("at 30 m/s"), "{text}");
        assert!(stderr(&out).contains("wrote"));
    }
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg") && svg_text.contains("P2"));
    let png_bytes = std::fs::read(&png).unwrap();
    assert_eq!(&png_bytes[..8], b"\x89PNG\r\n\x1a\n");

    // --quiet hides the progress message.
    let out = railrough(&[
        "-q",
        "model",
        "--model",
        model.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
    for p in [model, svg, png] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn unknown_key_is_a_clean_error_naming_it() {
    let model = write_model(&TABLE1.replace("wheel_diameter", "wheel_diametre"));
    let out = railrough(&["model", "--model", model.to_str().unwrap()]);
    assert_clean_failure(&out, "wheel_diametre");
    let _ = std::fs::remove_file(model);
}

#[test]
fn missing_key_is_a_clean_error_naming_it() {
    let model = write_model(&TABLE1.replace("foundation_damping = 32.8e3", ""));
    let out = railrough(&["model", "--model", model.to_str().unwrap(), "--json"]);
    assert_clean_failure(&out, "foundation_damping");
    let _ = std::fs::remove_file(model);
}

#[test]
fn negative_mass_is_a_clean_error_naming_it() {
    let model = write_model(&TABLE1.replace("wheel_mass = 600.0", "wheel_mass = -600.0"));
    let out = railrough(&["model", "--model", model.to_str().unwrap()]);
    assert_clean_failure(&out, "wheel_mass");
    let _ = std::fs::remove_file(model);
}

#[test]
fn bad_arguments_fail_without_panicking() {
    let missing = temp_path("does-not-exist.toml");
    let out = railrough(&["model", "--model", missing.to_str().unwrap()]);
    assert_clean_failure(&out, "does-not-exist.toml");

    let model = write_model(TABLE1);
    let m = model.to_str().unwrap();
    let out = railrough(&["model", "--model", m, "--fmin", "100", "--fmax", "10"]);
    assert_clean_failure(&out, "--from-hz");
    let out = railrough(&["model", "--model", m, "--plot", "out.jpg"]);
    assert_clean_failure(&out, ".svg or .png");

    // clap rejects these itself (exit code 2, its own usage message).
    for args in [
        ["model", "--model", m, "--speed", "-5"],
        ["model", "--model", m, "--points", "1"],
        ["model", "--model", m, "--fmax", "abc"],
    ] {
        let out = railrough(&args);
        assert!(!out.status.success(), "{args:?}");
        assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
    }
    let _ = std::fs::remove_file(model);
}
