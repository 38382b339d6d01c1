//! The library's jobs on arrays and on files: a simulated recording held in memory gives
//! the numbers of the same recording written as CSV, reports read back from their JSON
//! unchanged, and bad input is an input error.

use railrough::{
    derive, derive_file, identify, identify_file, load_model, model_from_keys, separate,
    separate_file, simulate_file, DeriveOptions, DeriveReport, Error, IdentifyOptions,
    IdentifyReport, Model, Samples, SeparateOptions, SeparateReport, SimulatedRecording,
};
use std::path::Path;

const TABLE1: &str = "[vehicle]\nwheel_mass = 600.0\nbogie_mass = 1000.0\n\
    suspension_stiffness = 1.40e6\nsuspension_damping = 30.0e3\nwheel_diameter = 1.1\n\
    [track]\ncontact_stiffness = 1.35e9\nrail_mass = 56.0\nrail_bending_stiffness = 4.86e6\n\
    foundation_stiffness = 77.0e6\nfoundation_damping = 32.8e3\n";

/// 70 m of the paper's Table 1 case at 20 m/s, 25.6 kHz, over ISO 3095 limit roughness,
/// with a 100-sample NaN run (a fault) written into the acceleration.
fn simulated(dir: &Path) -> SimulatedRecording {
    let sim = dir.join("sim.toml");
    std::fs::write(
        &sim,
        format!("{TABLE1}[run]\nspeed = 20.0\nlength = 70.0\nsample_rate = 25600.0\n"),
    )
    .unwrap();
    let mut rec = simulate_file(&sim).unwrap();
    assert!(
        rec.report.simulated && rec.time_s.len() > 89_000,
        "{}",
        rec.time_s.len()
    );
    for a in &mut rec.accel_mps2[40_000..40_100] {
        *a = f64::NAN;
    }
    rec
}

/// The report's JSON with the recording's path left out (a file names it, arrays do not).
fn without_path(json: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(json).unwrap();
    v["recording"]["path"] = serde_json::Value::Null;
    v
}

#[test]
fn arrays_give_the_numbers_of_the_same_recording_as_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let rec = simulated(dir.path());
    let csv = dir.path().join("rec.csv");
    railrough_io::write_recording_csv(&csv, &rec.time_s, &rec.position_m, &rec.accel_mps2).unwrap();
    let model = Model::table1();
    let samples = Samples::with_times(&rec.accel_mps2, &rec.time_s).position(&rec.position_m);

    let options = DeriveOptions {
        narrowband: true,
        ..DeriveOptions::default()
    };
    let from_file = derive_file(&csv, &model, &options).unwrap();
    let from_arrays = derive(&samples, &model, &options).unwrap();
    assert_eq!(from_file.sections.len(), 1);
    assert!(from_file.sections[0].narrowband.is_some());
    assert_eq!(from_file.faults.len(), 1);
    assert_eq!(from_file.faults[0].kind, "nonfinite");
    assert!(!from_file.sections[0].segments_excluded.is_empty());
    assert_eq!(from_arrays.recording.path, None);
    assert_eq!(
        from_file.recording.path.as_deref(),
        Some(csv.display().to_string().as_str())
    );
    // Same samples through the same reader checks and pipeline: the same bits.
    assert_eq!(
        without_path(&from_arrays.to_json()),
        without_path(&from_file.to_json())
    );

    let options = IdentifyOptions {
        segment_length: 4.0,
        segments: 15,
        ..IdentifyOptions::default()
    };
    let from_file = identify_file(&csv, &model, &options).unwrap();
    let from_arrays = identify(&samples, &model, &options).unwrap();
    assert!(!from_file.sections.is_empty());
    assert_eq!(
        without_path(&from_arrays.to_json()),
        without_path(&from_file.to_json())
    );

    let options = SeparateOptions {
        revolutions: 8,
        segments: 10,
        ..SeparateOptions::default()
    };
    let from_file = separate_file(&csv, &model, &options).unwrap();
    let from_arrays = separate(&samples, &model, &options).unwrap();
    assert!(!from_file.sections.is_empty() || !from_file.skipped.is_empty());
    assert_eq!(
        without_path(&from_arrays.to_json()),
        without_path(&from_file.to_json())
    );
}

#[test]
fn a_sample_rate_gives_the_same_report_as_its_times() {
    let dir = tempfile::tempdir().unwrap();
    let rec = simulated(dir.path());
    // The simulator's times are i / fs, which is what a rate makes.
    let fs = 25_600.0;
    for (i, t) in rec.time_s.iter().enumerate().step_by(9973) {
        assert_eq!(t.to_bits(), (i as f64 / fs).to_bits(), "sample {i}");
    }
    let model = Model::table1();
    let options = DeriveOptions::default();
    let by_times = derive(
        &Samples::with_times(&rec.accel_mps2, &rec.time_s).position(&rec.position_m),
        &model,
        &options,
    )
    .unwrap();
    let by_rate = derive(
        &Samples::with_rate(&rec.accel_mps2, fs).position(&rec.position_m),
        &model,
        &options,
    )
    .unwrap();
    assert_eq!(by_rate.to_json(), by_times.to_json());
}

#[test]
fn reports_read_back_from_their_json_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let rec = simulated(dir.path());
    let samples = Samples::with_rate(&rec.accel_mps2, 25_600.0).position(&rec.position_m);
    let model = load_model(&{
        let p = dir.path().join("m.toml");
        std::fs::write(&p, TABLE1).unwrap();
        p
    })
    .unwrap();
    let d = derive(&samples, &model, &DeriveOptions::default()).unwrap();
    let back = DeriveReport::from_json(&d.to_json()).unwrap();
    // Every f64 comes back to the bit (serde_json's float_roundtrip).
    assert_eq!(back, d);
    assert_eq!(back.to_json(), d.to_json());
    let i = identify(
        &samples,
        &model,
        &IdentifyOptions {
            segment_length: 4.0,
            segments: 15,
            ..IdentifyOptions::default()
        },
    )
    .unwrap();
    assert_eq!(IdentifyReport::from_json(&i.to_json()).unwrap(), i);
    let s = separate(
        &samples,
        &model,
        &SeparateOptions {
            revolutions: 8,
            segments: 10,
            ..SeparateOptions::default()
        },
    )
    .unwrap();
    assert_eq!(SeparateReport::from_json(&s.to_json()).unwrap(), s);
    assert!(DeriveReport::from_json("{\"sections\": 3}")
        .unwrap_err()
        .is_input());

    // JSON writes a NaN as null; reading it back gives NaN again (a null in a number that
    // may be absent stays `None`), and the JSON is the same text.
    let mut with_nan = d.clone();
    with_nan.sections[0].speed_mps = f64::NAN;
    with_nan.recording.duration_s = f64::NAN;
    let json = with_nan.to_json();
    assert!(json.contains("\"speed_mps\": null"), "{json}");
    let back = DeriveReport::from_json(&json).unwrap();
    assert!(back.sections[0].speed_mps.is_nan());
    assert!(back.recording.duration_s.is_nan());
    assert_eq!(back.to_json(), json);
    assert_eq!(back.track, with_nan.track);
    assert_eq!(back.sections[1..], with_nan.sections[1..]);
}

/// `e` is an input error whose message names every needle.
fn assert_input(e: Result<impl std::fmt::Debug, Error>, needles: &[&str]) {
    let e = e.unwrap_err();
    assert!(e.is_input(), "not an input error: {e}");
    for n in needles {
        assert!(e.to_string().contains(n), "{e} lacks {n}");
    }
}

#[test]
fn bad_input_is_an_input_error_naming_the_problem() {
    let model = Model::table1();
    let o = DeriveOptions::default();
    let fs = 25_600.0;
    let n = 2 * 25_600;
    let accel: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let x: Vec<f64> = (0..n).map(|i| 20.0 * i as f64 / fs).collect();

    let short = &x[..n - 1];
    assert_input(
        derive(&Samples::with_rate(&accel, fs).position(short), &model, &o),
        &["accel_mps2: 51200", "position_m: 51199"],
    );
    let mut nan_x = x.clone();
    nan_x[1000] = f64::NAN;
    assert_input(
        derive(&Samples::with_rate(&accel, fs).position(&nan_x), &model, &o),
        &["position_m", "not a finite number"],
    );
    let no_axis = Samples {
        accel_mps2: &accel,
        position_m: Some(&x),
        ..Samples::default()
    };
    assert_input(derive(&no_axis, &model, &o), &["time_s", "sample_rate_hz"]);
    assert_input(
        derive(&Samples::with_rate(&accel, -1.0).position(&x), &model, &o),
        &["sample_rate_hz = -1"],
    );
    assert_input(
        derive(&Samples::with_rate(&accel, fs), &model, &o),
        &["neither a `position_m` nor a `speed_mps`"],
    );
    assert_input(
        derive(&Samples::with_rate(&[], fs).position(&[]), &model, &o),
        &["0"],
    );
    // 40 m of track: shorter than one 62 m section.
    assert_input(
        derive(&Samples::with_rate(&accel, fs).position(&x), &model, &o),
        &["one section needs 62.00 m"],
    );
    assert_input(
        derive(
            &Samples::with_rate(&accel, fs).position(&x),
            &model,
            &DeriveOptions {
                segment_length: 0.0,
                ..DeriveOptions::default()
            },
        ),
        &["segment_length = 0"],
    );
    let mut bad = serde_json::Map::new();
    bad.insert("wheel_mass".into(), serde_json::json!(-600.0));
    assert_input(model_from_keys(&bad), &["wheel_mass"]);
    let broken = Model {
        vehicle: railrough::Vehicle {
            m_w: f64::NAN,
            ..model.vehicle
        },
        ..model
    };
    assert_input(
        derive(&Samples::with_rate(&accel, fs).position(&x), &broken, &o),
        &["wheel_mass"],
    );
    // A file the system cannot read is not an input error.
    let e = derive_file(Path::new("/nonexistent/rec.csv"), &model, &o).unwrap_err();
    assert!(!e.is_input(), "{e}");
    assert!(
        e.to_string()
            .starts_with("cannot use recording /nonexistent/rec.csv: "),
        "{e}"
    );
}
