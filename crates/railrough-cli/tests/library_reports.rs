//! The JSON documents of `railrough derive|identify|separate --json` are the library's
//! reports byte for byte, and `simulate` writes the library's simulated recording.

mod common;

use common::{model_file, railrough, temp_path, write_temp, TABLE1};
use std::path::Path;

/// A simulated 75 m recording over ISO 3095 limit roughness (CSV written by the CLI).
fn recording() -> (std::path::PathBuf, std::path::PathBuf) {
    let sim = write_temp(
        "sim.toml",
        &format!("{TABLE1}\n[run]\nspeed = 20.0\nlength = 75.0\nsample_rate = 25600.0\n"),
    );
    let rec = temp_path("rec.csv");
    let out = railrough(&["-q", "simulate", "--config", s(&sim), "--out", s(&rec)]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    (sim, rec)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stdout_of(args: &[&str]) -> String {
    let out = railrough(args);
    assert!(out.status.success(), "{}", common::stderr(&out));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn command_line_json_is_the_library_report() {
    let (sim, rec) = recording();
    let model_path = model_file();
    let model = railrough::load_model(&model_path).unwrap();

    // The simulated recording is the library's, to the bit.
    let lib_rec = railrough::simulate_file(&sim).unwrap();
    let read = railrough_io::read_recording(&rec, &railrough_io::ReadOptions::default()).unwrap();
    assert_eq!(read.len(), lib_rec.accel_mps2.len());
    assert!(read
        .accel_mps2
        .iter()
        .zip(&lib_rec.accel_mps2)
        .all(|(a, b)| a.to_bits() == b.to_bits()));

    let cli = stdout_of(&[
        "derive",
        s(&rec),
        "--model",
        s(&model_path),
        "--json",
        "--narrowband",
        "--segments",
        "20",
    ]);
    let options = railrough::DeriveOptions {
        narrowband: true,
        segments: 20,
        ..railrough::DeriveOptions::default()
    };
    let lib = railrough::derive_file(&rec, &model, &options)
        .unwrap()
        .with_model_path(&model_path);
    assert!(!lib.sections.is_empty());
    assert_eq!(cli, lib.to_json() + "\n");

    let cli = stdout_of(&[
        "identify",
        s(&rec),
        "--model",
        s(&model_path),
        "--json",
        "--segment-length",
        "4",
        "--segments",
        "15",
        "--roughness-order",
        "1",
    ]);
    let options = railrough::IdentifyOptions {
        segment_length: 4.0,
        segments: 15,
        roughness_order: Some(1),
        ..railrough::IdentifyOptions::default()
    };
    let lib = railrough::identify_file(&rec, &model, &options)
        .unwrap()
        .with_model_path(&model_path);
    assert!(!lib.sections.is_empty());
    assert_eq!(cli, lib.to_json() + "\n");

    let cli = stdout_of(&[
        "separate",
        s(&rec),
        "--model",
        s(&model_path),
        "--json",
        "--revolutions",
        "8",
        "--segments",
        "10",
    ]);
    let options = railrough::SeparateOptions {
        revolutions: 8,
        segments: 10,
        ..railrough::SeparateOptions::default()
    };
    let lib = railrough::separate_file(&rec, &model, &options).unwrap();
    assert!(!lib.sections.is_empty());
    assert_eq!(cli, lib.to_json() + "\n");
}

#[test]
fn command_line_errors_spell_the_library_options_as_flags() {
    let (_, rec) = recording();
    let model_path = model_file();
    let out = railrough(&[
        "derive",
        s(&rec),
        "--model",
        s(&model_path),
        "--start",
        "500",
    ]);
    let err = common::stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--start 500 m lies beyond"), "{err}");
    let model = railrough::load_model(&model_path).unwrap();
    let e = railrough::derive_file(
        &rec,
        &model,
        &railrough::DeriveOptions {
            start: Some(500.0),
            ..railrough::DeriveOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.is_input());
    assert!(e.to_string().contains("start 500 m lies beyond"), "{e}");
    assert!(!e.to_string().contains("--start"), "{e}");
    assert_eq!(format!("error: {}", e.cli_message()), err.trim_end());
}
