//! End-to-end tests of `railrough simulate`: the recording it writes, the roughness it uses,
//! the speed tables, the contact laws and the error messages.
//!
//! Runs are short (10 m at 20 m/s, 25.6 kHz: 12 801 samples) so the whole file stays fast.

mod common;

use common::{railrough, stderr, TABLE1 as MODEL};
use railrough_dynamics::{transfer_function, Model};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::atomic::{AtomicUsize, Ordering};

const RUN: &str = "[run]\nspeed = 20.0\nlength = 10.0\nsample_rate = 25600.0\n";

const FS: f64 = 25_600.0;

/// A fresh folder in the temporary directory, unique per process and call.
fn temp_dir(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!(
        "railrough-simulate-{}-{n}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `sim.toml` (the model plus `rest`) into `dir`.
fn write_sim(dir: &Path, rest: &str) -> PathBuf {
    let path = dir.join("sim.toml");
    std::fs::write(&path, format!("{MODEL}{rest}")).unwrap();
    path
}

fn write_profile(path: &Path, xs: &[f64], rs: &[f64]) {
    let mut s = String::from("position_m,roughness_m\n");
    for (x, r) in xs.iter().zip(rs) {
        s.push_str(&format!("{x},{r}\n"));
    }
    std::fs::write(path, s).unwrap();
}

/// Runs `simulate --config sim --out dir/aba.csv --json [extra]`, expects success and returns
/// the JSON summary.
fn simulate(sim: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "simulate",
        "--config",
        sim.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    let run = railrough(&args);
    assert!(run.status.success(), "{}", stderr(&run));
    // The whole of stdout is one JSON document.
    serde_json::from_slice(&run.stdout).expect("stdout is one JSON document")
}

struct Recording {
    header: String,
    t: Vec<f64>,
    x: Vec<f64>,
    a: Vec<f64>,
}

fn read_csv(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|f| f.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn read_recording(path: &Path) -> Recording {
    let (header, rows) = read_csv(path);
    Recording {
        header,
        t: rows.iter().map(|r: &Vec<f64>| r[0]).collect(),
        x: rows.iter().map(|r| r[1]).collect(),
        a: rows.iter().map(|r| r[2]).collect(),
    }
}

/// Least-squares amplitudes of sinusoids at the given wavenumbers (cycles/m) in `a(x)`,
/// fitted jointly with a constant over the samples with `x >= from_m`.
fn fitted_amplitudes(x: &[f64], a: &[f64], wavenumbers: &[f64], from_m: f64) -> Vec<f64> {
    // Basis: 1, cos, sin per wavenumber; normal equations solved by Gaussian elimination.
    let m = 1 + 2 * wavenumbers.len();
    let mut ata = vec![vec![0.0; m]; m];
    let mut atb = vec![0.0; m];
    for (&xi, &ai) in x.iter().zip(a) {
        if xi < from_m {
            continue;
        }
        let mut row = vec![1.0];
        for &k in wavenumbers {
            row.push((2.0 * PI * k * xi).cos());
            row.push((2.0 * PI * k * xi).sin());
        }
        for i in 0..m {
            atb[i] += row[i] * ai;
            for j in 0..m {
                ata[i][j] += row[i] * row[j];
            }
        }
    }
    for col in 0..m {
        let pivot = (col..m)
            .max_by(|&i, &j| ata[i][col].abs().total_cmp(&ata[j][col].abs()))
            .unwrap();
        ata.swap(col, pivot);
        atb.swap(col, pivot);
        for r in col + 1..m {
            let f = ata[r][col] / ata[col][col];
            for c in col..m {
                ata[r][c] -= f * ata[col][c];
            }
            atb[r] -= f * atb[col];
        }
    }
    let mut coef = vec![0.0; m];
    for r in (0..m).rev() {
        let s: f64 = (r + 1..m).map(|c| ata[r][c] * coef[c]).sum();
        coef[r] = (atb[r] - s) / ata[r][r];
    }
    (0..wavenumbers.len())
        .map(|i| coef[1 + 2 * i].hypot(coef[2 + 2 * i]))
        .collect()
}

/// Asserts a clean failure: exit status 1, one or two lines naming `needle`, no panic.
fn assert_clean_failure(out: &Output, needle: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines = err.trim_end().lines().count();
    assert!((1..=2).contains(&lines), "one or two lines: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        err.contains(needle),
        "message should name '{needle}': {err}"
    );
    assert!(out.stdout.is_empty(), "nothing on stdout for a failure");
}

#[test]
fn constant_speed_recording_has_the_expected_rows_and_positions() {
    let dir = temp_dir("constant");
    let sim = write_sim(&dir, RUN);
    let out = dir.join("aba.csv");
    let doc = simulate(&sim, &out, &[]);
    let rec = read_recording(&out);
    assert_eq!(rec.header, "time_s,position_m,accel_mps2");
    // length / v * fs = 12 800 intervals, so 12 801 samples including t = 0.
    assert_eq!(rec.t.len(), 12_801);
    assert_eq!(doc["samples"].as_u64(), Some(12_801));
    for (k, (&t, &x)) in rec.t.iter().zip(&rec.x).enumerate() {
        // t_k = k / fs and x = v t, up to the rounding of the printed numbers (1e-12 m).
        assert!((t - k as f64 / FS).abs() < 1e-12, "{k}: {t}");
        assert!((x - 20.0 * t).abs() < 1e-9, "{k}: {x}");
    }
    assert!((rec.x[rec.x.len() - 1] - 10.0).abs() < 1e-9);
    // The default roughness (ISO 3095:2013 limit, 2 m to 2 mm at 20 m/s and 25.6 kHz)
    // excites the vehicle.
    assert_eq!(doc["rail"]["source"], "iso3095-2013");
    assert_eq!(doc["rail"]["shortest_band_m"].as_f64(), Some(0.002));
    assert_eq!(doc["rail"]["longest_band_m"].as_f64(), Some(2.0));
    assert_eq!(doc["wheel"]["source"], "none");
    let rms = doc["rms_accel_mps2"].as_f64().unwrap();
    let direct = (rec.a.iter().map(|a| a * a).sum::<f64>() / rec.a.len() as f64).sqrt();
    // The same numbers, round-tripped through the CSV: rounding only.
    assert!((rms - direct).abs() < 1e-12 * rms, "{rms} vs {direct}");
    assert!(rms > 0.1, "{rms}");
    // P2 of Table 1, domain.md 8: 61.85 Hz.
    assert!((doc["p2_hz"].as_f64().unwrap() - 61.85).abs() < 0.01);
    assert_eq!(doc["speed_min_mps"].as_f64(), Some(20.0));
    assert_eq!(doc["speed_max_mps"].as_f64(), Some(20.0));
    assert_eq!(doc["loss_of_contact_samples"].as_u64(), Some(0));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn zero_rail_profile_gives_zero_aba_and_keeps_its_positions() {
    let dir = temp_dir("zero");
    // Zeros from 50 m to 60.5 m every 1 mm: the run starts at the profile's first position.
    let xs: Vec<f64> = (0..=10_500).map(|i| 50.0 + i as f64 * 1e-3).collect();
    write_profile(&dir.join("zero.csv"), &xs, &vec![0.0; xs.len()]);
    let sim = write_sim(
        &dir,
        &format!("{RUN}[roughness]\nrail_profile = \"zero.csv\"\n"),
    );
    let out = dir.join("aba.csv");
    let doc = simulate(&sim, &out, &[]);
    let rec = read_recording(&out);
    // With zero roughness and linear contact every term of the response is a multiple of
    // zero, so the output is exactly zero; the bound only satisfies clippy::float_cmp.
    assert!(rec.a.iter().all(|a| a.abs() < 1e-300), "nonzero ABA");
    assert!(doc["rms_accel_mps2"].as_f64().unwrap().abs() < 1e-300);
    assert!((rec.x[0] - 50.0).abs() < 1e-12);
    assert!((rec.x[rec.x.len() - 1] - 60.0).abs() < 1e-9);
    assert_eq!(doc["start_m"].as_f64(), Some(50.0));
    assert_eq!(doc["rail"]["source"], "file");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn sinusoidal_rail_profile_gives_h_times_amplitude() {
    let dir = temp_dir("sine");
    let v = 20.0;
    // 100 mm (200 Hz) and 16 mm (1250 Hz, near the contact resonance), 10 um and 1 um.
    let waves = [(0.1, 1e-5), (0.016, 1e-6)];
    let xs: Vec<f64> = (0..=10_200).map(|i| i as f64 * 1e-3).collect();
    let rs: Vec<f64> = xs
        .iter()
        .map(|x| {
            waves
                .iter()
                .map(|(l, a)| a * (2.0 * PI * x / l).sin())
                .sum()
        })
        .collect();
    write_profile(&dir.join("sine.csv"), &xs, &rs);
    let model = Model::table1();
    let k: Vec<f64> = waves.iter().map(|w| 1.0 / w.0).collect();
    let check = |rec: &Recording, route: &str| {
        // From 4 m (0.2 s) on the start transient has decayed: the slowest mode, the bogie
        // bounce near 6 Hz with 40 % damping, falls by e^-3 in 0.2 s.
        let amps = fitted_amplitudes(&rec.x, &rec.a, &k, 4.0);
        for ((lambda, a), got) in waves.iter().zip(amps) {
            let h = transfer_function(&model, 2.0 * PI * v / lambda).norm();
            let err_db = 20.0 * (got / (h * a)).log10();
            // The acceptance criterion here is 0.5 dB. The simulator itself reproduces |H| within
            // 0.03 dB (railrough-dynamics tests) and this run gives 0.016 dB at 100 mm and
            // 0.002 dB at 16 mm, so 0.1 dB still catches any unit, sign, phase or
            // interpolation mistake in the CLI's handling of the profile.
            assert!(err_db.abs() < 0.1, "{route} {lambda} m: {err_db} dB");
        }
    };
    let sim = write_sim(
        &dir,
        &format!("{RUN}[roughness]\nrail_profile = \"sine.csv\"\n"),
    );
    let out = dir.join("aba.csv");
    let doc = simulate(&sim, &out, &[]);
    check(&read_recording(&out), "rail_profile");
    // A 1 mm profile holds nothing shorter than 2 mm, which the recording resolves: no note.
    assert_eq!(doc["warnings"].as_array().unwrap().len(), 0);

    // The same sinusoids as corrugation on zero roughness (phase -pi/2 turns cos into sin).
    let sim = write_sim(
        &dir,
        &format!(
            "{RUN}[roughness]\nrail_spectrum = \"none\"\ncorrugation = [\
             {{ wavelength = 0.1, amplitude = 1e-5, phase = {p} }}, \
             {{ wavelength = 0.016, amplitude = 1e-6, phase = {p} }}]\n",
            p = -PI / 2.0
        ),
    );
    let doc = simulate(&sim, &out, &[]);
    check(&read_recording(&out), "corrugation");
    let c = doc["rail"]["corrugation"].as_array().unwrap();
    // The rail is not periodic, so the wavelengths are used as given.
    assert_eq!(c[0]["wavelength_m"].as_f64(), Some(0.1));
    assert_eq!(c[1]["wavelength_m"].as_f64(), Some(0.016));
    let _ = std::fs::remove_dir_all(dir);
}

/// Time (s) and speed (m/s) at the middle of sample interval k, from the positions.
fn midpoint_speed(rec: &Recording, k: usize) -> (f64, f64) {
    (
        0.5 * (rec.t[k] + rec.t[k + 1]),
        (rec.x[k + 1] - rec.x[k]) / (rec.t[k + 1] - rec.t[k]),
    )
}

#[test]
fn speed_tables_vary_the_speed() {
    let dir = temp_dir("tables");
    let out = dir.join("aba.csv");
    // Accelerating in time: 15 m/s to 25 m/s over 0.4 s (8 m), then 25 m/s for 2 m.
    let sim = write_sim(
        &dir,
        "[run]\nlength = 10.0\nsample_rate = 25600.0\nspeed_table = [[0.0, 15.0], [0.4, 25.0]]\n\
         speed_table_axis = \"time\"\n",
    );
    let doc = simulate(&sim, &out, &[]);
    let rec = read_recording(&out);
    assert!(rec.x.windows(2).all(|w| w[1] > w[0]), "positions increase");
    // Central differences over one sample of the piecewise-quadratic position are exact
    // at the interval's midpoint, up to rounding (1e-15 m in 0.8 mm, 1e-11 m/s).
    let (k0, mid, last) = (0, (0.2 * FS) as usize, rec.x.len() - 2);
    for k in [k0, mid, last] {
        let (t, v) = midpoint_speed(&rec, k);
        let expected = (15.0 + 25.0 * t).min(25.0);
        assert!((v - expected).abs() < 1e-6, "{t} s: {v} m/s");
    }
    // Time: 8 m in 0.4 s, then 2 m at 25 m/s: 0.48 s, 12 288 intervals.
    assert_eq!(rec.t.len(), 12_289);
    assert_eq!(doc["speed_min_mps"].as_f64(), Some(15.0));
    assert_eq!(doc["speed_max_mps"].as_f64(), Some(25.0));
    assert_eq!(doc["speed_profile"], "time-table");
    // At 25 m/s the Nyquist wavenumber is 512 cycles/m: the 2 mm band (upper edge 562) is
    // left out, the 2.5 mm band (447) kept.
    assert_eq!(doc["rail"]["shortest_band_m"].as_f64(), Some(0.0025));

    // Braking along the track: 25 m/s at 0 m to 15 m/s at 10 m.
    let sim = write_sim(
        &dir,
        "[run]\nlength = 10.0\nsample_rate = 25600.0\nspeed_table = [[0.0, 25.0], [10.0, 15.0]]\n\
         speed_table_axis = \"position\"\n",
    );
    let doc = simulate(&sim, &out, &[]);
    let rec = read_recording(&out);
    assert!(rec.x.windows(2).all(|w| w[1] > w[0]), "positions increase");
    let n = rec.x.len();
    // v(x) = 25 - x; the central difference approximates v at the midpoint to second
    // order, (v s^2 dt^2 / 24 with s = dv/dx = -1/s): 1e-9 m/s.
    let k5 = rec.x.partition_point(|&x| x < 5.0);
    for k in [0, k5, n - 2] {
        let (_, v) = midpoint_speed(&rec, k);
        let x_mid = 0.5 * (rec.x[k] + rec.x[k + 1]);
        assert!((v - (25.0 - x_mid)).abs() < 1e-6, "{x_mid} m: {v} m/s");
    }
    // dt = dx / v with v linear in x: T = ln(25/15) (10 m / 10 m/s) = 0.5108 s.
    let t_end = (25.0f64 / 15.0).ln();
    assert!((rec.t[n - 1] - t_end).abs() <= 1.0 / FS, "{}", rec.t[n - 1]);
    assert_eq!(doc["speed_profile"], "position-table");
    assert!((doc["speed_min_mps"].as_f64().unwrap() - 15.0).abs() < 1e-9);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn roughness_out_writes_the_profiles_actually_used() {
    let dir = temp_dir("roughness-out");
    let sim = write_sim(
        &dir,
        &format!(
            "{RUN}[roughness]\nrail_spectrum = \"none\"\nwheel_spectrum = \"cast-iron\"\n\
             wheel_seed = 5\nwheel_corrugation = [{{ wavelength = 0.2, level_db = 10.0 }}]\n"
        ),
    );
    let out = dir.join("aba.csv");
    let prefix = dir.join("used");
    let doc = simulate(&sim, &out, &["--roughness-out", prefix.to_str().unwrap()]);
    let rail = dir.join("used-rail.csv");
    let wheel = dir.join("used-wheel.csv");
    assert_eq!(doc["files"]["rail_profile"], rail.to_str().unwrap());
    assert_eq!(doc["files"]["wheel_profile"], wheel.to_str().unwrap());

    let (header, rows) = read_csv(&wheel);
    assert_eq!(header, "position_m,roughness_m");
    let n = rows.len();
    let dx = rows[1][0] - rows[0][0];
    // One circumference: n samples at pi D / n, the last one step before the first repeats
    // (1e-12 m allows the printed rounding of the positions).
    let c = PI * 1.1;
    assert!((rows[0][0]).abs() < 1e-300);
    assert!((rows[n - 1][0] + dx - c).abs() < 1e-9, "{}", rows[n - 1][0]);
    assert!((dx - c / n as f64).abs() < 1e-12);
    assert!(dx <= 0.25e-3);
    assert_eq!(doc["wheel"]["samples"].as_u64(), Some(n as u64));
    // 0.2 m on 3.456 m snaps to 17 cycles.
    let used = doc["wheel"]["corrugation"][0]["wavelength_m"]
        .as_f64()
        .unwrap();
    assert!((used - c / 17.0).abs() < 1e-12, "{used}");

    let (header, rows) = read_csv(&rail);
    assert_eq!(header, "position_m,roughness_m");
    // Zero rail over the run plus the 1 m margin.
    assert!(rows.iter().all(|r| r[1].abs() < 1e-300));
    assert!(rows[rows.len() - 1][0] > 10.0);

    // Reading the written wheel profile back reproduces the run exactly: the same samples
    // (shortest round-trip printing) at the same spacing pi D / n.
    let sim2 = write_sim(
        &dir,
        &format!(
            "{RUN}[roughness]\nrail_spectrum = \"none\"\nwheel_profile = \"used-wheel.csv\"\n"
        ),
    );
    let out2 = dir.join("aba2.csv");
    simulate(&sim2, &out2, &[]);
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&out2).unwrap()
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn written_rail_profile_reproduces_the_synthesised_run() {
    let dir = temp_dir("rail-back");
    let sim = write_sim(&dir, &format!("{RUN}[roughness]\nseed = 11\n"));
    let out = dir.join("aba.csv");
    let prefix = dir.join("used");
    simulate(&sim, &out, &["--roughness-out", prefix.to_str().unwrap()]);
    let sim2 = write_sim(
        &dir,
        &format!("{RUN}[roughness]\nrail_profile = \"used-rail.csv\"\n"),
    );
    let out2 = dir.join("aba2.csv");
    let doc = simulate(&sim2, &out2, &[]);
    // The same samples (shortest round-trip printing) at the same spacing, interpolated
    // the same way: the recordings are identical.
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        std::fs::read_to_string(&out2).unwrap()
    );
    // The written profile samples 0.25 mm and holds the 2 mm band: content it could hold
    // beyond the recording's Nyquist wavelength gets a note.
    assert_eq!(doc["warnings"].as_array().unwrap().len(), 1);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn hertz_contact_runs_and_matches_linear_for_small_roughness() {
    let dir = temp_dir("hertz");
    let out = dir.join("aba.csv");
    let rough = "[roughness]\nrail_offset_db = -20.0\nseed = 3\n";
    let linear = simulate(&write_sim(&dir, &format!("{RUN}{rough}")), &out, &[]);
    let linear_a = read_recording(&out).a;
    let hertz = simulate(
        &write_sim(
            &dir,
            &format!("{RUN}{rough}[contact]\nmodel = \"hertz\"\nstatic_load = 50000.0\n"),
        ),
        &out,
        &[],
    );
    let hertz_a = read_recording(&out).a;
    assert_eq!(hertz["contact"]["model"], "hertz");
    assert_eq!(hertz["contact"]["static_load_n"].as_f64(), Some(50_000.0));
    assert_eq!(hertz["loss_of_contact_samples"].as_u64(), Some(0));
    let rms_l = linear["rms_accel_mps2"].as_f64().unwrap();
    let diff = (linear_a
        .iter()
        .zip(&hertz_a)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        / linear_a.len() as f64)
        .sqrt();
    // Hertz contact linearised at the static load is the linear spring (k_H at P0); the
    // first nonlinear term is relative order delta / (4 d0) with d0 = 1.5 P0 / k_H = 56 um and
    // dynamic compressions of about 1 um here: below 0.5 % (this run: 0.14 %), so 1 % of the
    // rms ABA.
    assert!(diff < 0.01 * rms_l, "{diff} vs {rms_l}");
    // The difference is not zero: the contact law really is nonlinear.
    assert!(diff > 1e-6 * rms_l, "{diff}");

    // Rough enough (ISO limit + 30 dB) and lightly loaded: the wheel lifts off at times.
    let doc = simulate(
        &write_sim(
            &dir,
            &format!(
                "{RUN}[roughness]\nrail_offset_db = 30.0\n[contact]\nmodel = \"hertz\"\n\
                 static_load = 10000.0\n"
            ),
        ),
        &out,
        &["-q"],
    );
    assert!(doc["loss_of_contact_samples"].as_u64().unwrap() > 0);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn errors_name_the_key_and_exit_cleanly() {
    let dir = temp_dir("errors");
    let out = dir.join("aba.csv");
    // `rest` follows the model tables in the simulation file.
    let run_with = |rest: &str| {
        let sim = write_sim(&dir, rest);
        railrough(&[
            "simulate",
            "--config",
            sim.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ])
    };
    let cases: &[(String, &str)] = &[
        (
            "[run]\nspeed = 20.0\nlength = 10.0\nsamplerate = 25600.0\n".into(),
            "samplerate",
        ),
        ("[run]\nspeed = 20.0\nlength = 10.0\n".into(), "sample_rate"),
        (
            "[run]\nspeed = -20.0\nlength = 10.0\nsample_rate = 25600.0\n".into(),
            "speed",
        ),
        (
            "[run]\nspeed = 20.0\nlength = \"ten\"\nsample_rate = 25600.0\n".into(),
            "length",
        ),
        (
            format!("{RUN}[roughness]\nrail_spectrum = \"iso\"\n"),
            "rail_spectrum",
        ),
        (
            format!("{RUN}[roughness]\nrail_profile = \"missing.csv\"\n"),
            "missing.csv",
        ),
        (
            format!(
                "{RUN}[roughness]\ncorrugation = [{{ wavelength = 0.0015, level_db = 0.0 }}]\n"
            ),
            "corrugation",
        ),
        (
            format!("{RUN}[contact]\nmodel = \"hertz\"\n"),
            "static_load",
        ),
        (format!("{RUN}[simulator]\nsubsteps = 0\n"), "substeps"),
        (format!("{RUN}[roughnes]\nseed = 1\n"), "roughnes"),
    ];
    for (rest, needle) in cases {
        assert_clean_failure(&run_with(rest), needle);
    }
    // A model value out of range.
    let sim = dir.join("bad-model.toml");
    std::fs::write(
        &sim,
        format!(
            "{}{RUN}",
            MODEL.replace("rail_mass = 56.0", "rail_mass = 0.0")
        ),
    )
    .unwrap();
    let result = railrough(&[
        "simulate",
        "--config",
        sim.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_clean_failure(&result, "rail_mass");

    // Profiles: non-uniform spacing, too short for the run, a wheel of the wrong length.
    let xs: Vec<f64> = (0..=11_000)
        .map(|i| i as f64 * 1e-3 + if i == 500 { 0.0005 } else { 0.0 })
        .collect();
    write_profile(&dir.join("uneven.csv"), &xs, &vec![0.0; xs.len()]);
    let result = run_with(&format!(
        "{RUN}[roughness]\nrail_profile = \"uneven.csv\"\n"
    ));
    assert_clean_failure(&result, "not uniformly spaced");
    let xs: Vec<f64> = (0..=5_000).map(|i| i as f64 * 1e-3).collect();
    write_profile(&dir.join("short.csv"), &xs, &vec![0.0; xs.len()]);
    let result = run_with(&format!("{RUN}[roughness]\nrail_profile = \"short.csv\"\n"));
    assert_clean_failure(&result, "shorter than the run length");
    let result = run_with(&format!(
        "{RUN}[roughness]\nwheel_profile = \"short.csv\"\n"
    ));
    assert_clean_failure(&result, "circumference");
    assert!(!out.exists(), "no recording is written after an error");

    // A missing output folder is reported before simulating.
    let sim = write_sim(&dir, RUN);
    let result = railrough(&[
        "simulate",
        "--config",
        sim.to_str().unwrap(),
        "--out",
        dir.join("no-such-dir/aba.csv").to_str().unwrap(),
    ]);
    assert_clean_failure(&result, "no-such-dir");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn examples_pass_a_dry_run() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut count = 0;
    for entry in std::fs::read_dir(&examples).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.starts_with("sim-") && name.ends_with(".toml")) {
            continue;
        }
        let run = railrough(&[
            "simulate",
            "--config",
            path.to_str().unwrap(),
            "--dry-run",
            "--json",
        ]);
        assert!(run.status.success(), "{name}: {}", stderr(&run));
        let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        assert_eq!(doc["simulated"], false, "{name}");
        count += 1;
    }
    assert!(count >= 1, "no sim-*.toml in {}", examples.display());

    // The paper's case: 67 m at 20 m/s and 25.6 kHz is 85 761 samples, bands 2 m to 2 mm.
    let run = railrough(&[
        "simulate",
        "--config",
        examples.join("sim-table1.toml").to_str().unwrap(),
        "--dry-run",
        "--json",
    ]);
    let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(doc["samples"].as_u64(), Some(85_761));
    assert_eq!(doc["rail"]["shortest_band_m"].as_f64(), Some(0.002));
}

#[test]
fn help_documents_the_schema_and_the_band_limit() {
    let out = railrough(&["simulate", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "sample_rate",
        "speed_table_axis",
        "rail_profile",
        "wheel_spectrum",
        "static_load",
        "2 v_max / f_s",
        "alias",
        &railrough_spectra::DEFAULT_SEED.to_string(),
    ] {
        assert!(text.contains(needle), "missing {needle}");
    }
}
