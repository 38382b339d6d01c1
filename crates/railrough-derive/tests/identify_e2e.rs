//! Track identification end to end: ISO 3095 limit roughness -> moving-element
//! simulation -> 30 x 8 m Welch ABA spectrum -> identified k'_f and c'_f, for three
//! vehicle/track sets, and the paper's Table 2 case of a 20 % too heavy wheel.
//!
//! Each recording is simulated once (about a second in release mode) and shared by the
//! tests that need it.

mod common;

use common::*;
use railrough_derive::{
    derive_recording, identify_recording, max_band_error_db, profile_spectrum, BandLevel,
    DeriveSettings, Identified, TrackSource,
};
use railrough_dynamics::{Model, RailModel, SimOutput, SpeedProfile, Track, Vehicle};
use railrough_fit::IdentifySettings;
use railrough_spectra::{Band, Profile};
use std::sync::OnceLock;

/// Roughness seeds of the simulated recordings: the first five, not a selection.
const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];
const FS_HZ: f64 = 25_600.0;
const SPEED_MPS: f64 = 20.0;

/// A soft ballasted main-line track with a heavily damped P2 (as in railrough-fit's tests):
/// UIC60 rail, k'_f = 30 MN/m^2, c'_f = 150 kN s/m^2, a 900 kg wheel; P2 at 35.6 Hz with a
/// damping ratio of about 0.4.
fn soft_ballast() -> Model {
    Model {
        vehicle: Vehicle {
            m_w: 900.0,
            m_b: 1500.0,
            k1: 1.2e6,
            c1: 20.0e3,
            wheel_diameter: 0.92,
        },
        track: Track {
            model: RailModel::EulerWinkler,
            k_h: 1.4e9,
            m_r: 60.2,
            ei: 6.42e6,
            k_f: 30.0e6,
            c_f: 150.0e3,
            shear: None,
            supports: None,
        },
    }
}

/// A stiff slab track (as in railrough-fit's tests): 54E1 rail, k'_f = 250 MN/m^2,
/// c'_f = 40 kN s/m^2, a 500 kg wheel; P2 at 101.7 Hz with a damping ratio of about 0.03.
fn stiff_slab() -> Model {
    Model {
        vehicle: Vehicle {
            m_w: 500.0,
            m_b: 800.0,
            k1: 1.0e6,
            c1: 15.0e3,
            wheel_diameter: 0.84,
        },
        track: Track {
            model: RailModel::EulerWinkler,
            k_h: 1.2e9,
            m_r: 54.8,
            ei: 4.93e6,
            k_f: 250.0e6,
            c_f: 40.0e3,
            shear: None,
            supports: None,
        },
    }
}

struct Run {
    rail: Profile,
    out: SimOutput,
}

/// 5 m of start-up, one 124 m identification section (30 x 8 m at 50 %) and 1 m of margin.
fn simulate_seed(model: &Model, seed: u64) -> Run {
    let length = START_M + DeriveSettings::identification().section_length_m() + 1.0;
    // Synthesised up to the band that stays below Nyquist at 30 % more than the speed, as in
    // the round-trip test.
    let rail = iso_rail(length + 5.0, SPEED_MPS * 1.3, FS_HZ, seed);
    let out = run(
        model,
        &SpeedProfile::Constant(SPEED_MPS),
        length,
        FS_HZ,
        &rail,
    );
    Run { rail, out }
}

fn runs(cell: &'static OnceLock<Vec<Run>>, model: &Model) -> &'static [Run] {
    cell.get_or_init(|| SEEDS.iter().map(|&s| simulate_seed(model, s)).collect())
}

fn table1_runs() -> &'static [Run] {
    static CELL: OnceLock<Vec<Run>> = OnceLock::new();
    runs(&CELL, &Model::table1())
}

/// Identifies the one section of a run with the model `start` (whose foundation is only the
/// starting point).
fn identify_run(r: &Run, start: &Model) -> Identified {
    identify_recording(
        &samples(&r.out, FS_HZ),
        &[],
        start,
        &DeriveSettings::identification(),
        &IdentifySettings::default(),
        Some(START_M),
        &|_, _| {},
    )
    .expect("identification")
}

struct Errors {
    stiffness: Vec<f64>,
    damping: Vec<f64>,
}

/// Identification errors per seed, starting 30 % off in both parameters; checks the shape
/// of each result on the way.
fn errors(name: &str, truth: &Model, runs: &[Run], heavy_wheel: f64) -> (Errors, Vec<Identified>) {
    let mut start = truth.with_foundation(1.3 * truth.track.k_f, 0.7 * truth.track.c_f);
    start.vehicle.m_w *= heavy_wheel;
    let mut e = Errors {
        stiffness: vec![],
        damping: vec![],
    };
    let mut all = vec![];
    for (r, seed) in runs.iter().zip(SEEDS) {
        let id = identify_run(r, &start);
        assert_eq!(id.sections.len(), 1, "{name} seed {seed}");
        let s = &id.sections[0];
        assert_eq!(s.segments_used, 30);
        // One section from 5 m, the 1 m of margin is the skipped remainder.
        assert!((s.start_m - START_M).abs() < 1e-9 && (s.end_m - s.start_m - 124.0).abs() < 1e-9);
        assert_eq!(id.skipped.len(), 1, "{:?}", id.skipped);
        let f = &s.fit;
        assert!(f.was_successful(), "{name} seed {seed}: {}", f.termination);
        assert!(f.cano.is_some() && f.detected_peak_hz.is_some());
        let ek = f.foundation_stiffness / truth.track.k_f - 1.0;
        let ec = f.foundation_damping / truth.track.c_f - 1.0;
        eprintln!(
            "{name} seed {seed} (m_w x {heavy_wheel}): k'_f {:+.1} % (se {:.1} %), c'_f {:+.1} % \
             (se {:.1} %), window {:.1}-{:.1} Hz, peak {:.1} Hz, residual {:.2} dB, {} \
             iterations, zeta {:.3}, Cano k'_f {:+.1} %, warnings {:?}",
            100.0 * ek,
            100.0 * f.stiffness_std_error / f.foundation_stiffness,
            100.0 * ec,
            100.0 * f.damping_std_error / f.foundation_damping,
            f.fit_window_hz.0,
            f.fit_window_hz.1,
            f.detected_peak_hz.unwrap_or(f64::NAN),
            f.residual_rms_db,
            f.iterations,
            f.p2_damping_ratio,
            100.0 * (f.cano.unwrap().foundation_stiffness / truth.track.k_f - 1.0),
            f.warnings
        );
        e.stiffness.push(ek);
        e.damping.push(ec);
        all.push(id);
    }
    (e, all)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, &x| a.max(x.abs()))
}

#[test]
fn table1_iso_limit_within_five_percent_stiffness_and_25_percent_damping() {
    let truth = Model::table1();
    let (e, all) = errors("table1", &truth, table1_runs(), 1.0);
    // Measured (seeds 1-5): stiffness -0.7, +0.3, +0.2, +0.5, +1.3 %; damping +6.1, -5.2,
    // -1.8, -1.4, +12.7 % (over seeds 1-16: stiffness within 3.8 %, sd 1.8 %; damping within
    // 14 %, sd 6.3 %). The paper: -0.7 % and +15 %. The acceptance criteria, per seed: 5 % and
    // 25 %.
    assert!(
        max_abs(&e.stiffness) < 0.05,
        "stiffness errors {:?}",
        e.stiffness
    );
    assert!(max_abs(&e.damping) < 0.25, "damping errors {:?}", e.damping);
    for (id, seed) in all.iter().zip(SEEDS) {
        let f = &id.sections[0].fit;
        assert!(f.trustworthy, "seed {seed}: {:?}", f.warnings);
        // The residual is the periodogram scatter and no more: 30 averages give 0.80 dB per
        // line; measured 0.66-0.87 dB. The misfit flag would fire at twice that.
        assert!(
            (0.5..1.1).contains(&f.residual_rms_db),
            "seed {seed}: {}",
            f.residual_rms_db
        );
        // The standard errors (with the Hann line correlation) are of the size of the
        // errors: measured 1.5-2.1 % in stiffness and 7.1-10.7 % in damping (the scatter
        // over 16 seeds is 1.8 % and 6.3 %). Every error lies within 3 standard errors.
        let ek = (f.foundation_stiffness / truth.track.k_f).ln();
        let ec = (f.foundation_damping / truth.track.c_f).ln();
        assert!(
            ek.abs() < 3.0 * f.stiffness_std_error / f.foundation_stiffness
                && ec.abs() < 3.0 * f.damping_std_error / f.foundation_damping,
            "seed {seed}: errors {ek:+.4} {ec:+.4}, std errors {} {}",
            f.stiffness_std_error,
            f.damping_std_error
        );
        // The window is 0.7-4 x the detected peak, which is within 8 % of the |H| peak
        // (63.7 Hz; measured 61.7-64.4 Hz with the roughness slope).
        let peak = f.detected_peak_hz.unwrap();
        assert!(
            (peak / 63.66 - 1.0).abs() < 0.08,
            "seed {seed}: peak {peak}"
        );
        assert!((f.fit_window_hz.0 / peak - 0.7).abs() < 0.05);
        assert!((f.fit_window_hz.1 / peak - 4.0).abs() < 0.05);
        // The Cano et al. baseline (single mass on the detected peak) is biased low by the
        // contact spring and the mass choice (domain.md 4(d): 4-22 %); measured -13 to -2 %
        // here (the detected ABA peak sits between the displacement P2 and the |H| peak).
        let cano = f.cano.unwrap().foundation_stiffness / truth.track.k_f - 1.0;
        assert!(cano.abs() < 0.25, "seed {seed}: Cano {cano:+.3}");
    }
}

/// Band levels of `d` and of the actual profile over the 1 m to 0.2 m bands: the largest
/// and the rms difference, dB.
fn long_wave_errors(derived: &[BandLevel], rail: &Profile) -> (f64, f64) {
    let settings = DeriveSettings::default();
    let long: Vec<BandLevel> = derived
        .iter()
        .filter(|b| (0.199..=1.001).contains(&b.wavelength_m))
        .copied()
        .collect();
    let bands: Vec<Band> = long
        .iter()
        .filter_map(|b| Band::from_nominal_wavelength(b.wavelength_m))
        .collect();
    assert_eq!(bands.len(), 8, "1 m to 0.2 m is eight bands");
    let (_, actual) =
        profile_spectrum(&rail.values_m, rail.dx_m, START_M, &settings, &bands).unwrap();
    let worst = max_band_error_db(&long, &actual).expect("the lists share bands");
    let ss: f64 = long
        .iter()
        .zip(&actual)
        .map(|(d, a)| (d.level_db - a.level_db).powi(2))
        .sum();
    (worst, (ss / long.len() as f64).sqrt())
}

#[test]
fn wrong_wheel_mass_is_compensated_by_the_identified_foundation() {
    let truth = Model::table1();
    let (e, all) = errors("table1", &truth, table1_runs(), 1.2);
    // The paper's Table 2: +25 % in stiffness (and +66 % in damping). Measured (seeds 1-5):
    // +15.3, +16.4, +15.9, +16.9, +18.1 % and damping +0.5 to +17 %. Require 10-35 %.
    for (&ek, seed) in e.stiffness.iter().zip(SEEDS) {
        assert!((0.10..0.35).contains(&ek), "seed {seed}: {ek:+.3}");
    }
    let mut heavy = truth;
    heavy.vehicle.m_w *= 1.2;
    let settings = DeriveSettings::default();
    for ((id, r), seed) in all.iter().zip(table1_runs()).zip(SEEDS) {
        let fitted = id.sections[0].fit.fitted_model(&heavy);
        let derive = |m: Model| {
            let d = derive_recording(
                &samples(&r.out, FS_HZ),
                &[],
                &TrackSource::Fixed(m),
                &settings,
                Some(START_M),
                &|_, _| {},
            )
            .unwrap();
            long_wave_errors(&d.sections[0].bands, &r.rail)
        };
        let (worst_id, rms_id) = derive(fitted);
        let (worst_true, rms_true) = derive(heavy);
        eprintln!(
            "seed {seed}: 1-0.2 m band errors with the identified foundation: worst \
             {worst_id:.2} dB, rms {rms_id:.2} dB; with the true foundation: worst \
             {worst_true:.2} dB, rms {rms_true:.2} dB"
        );
        // Measured (Eq. (1) with |H|^2 averaged under the Hann kernel, derive's default):
        // identified worst 1.01-1.40 dB (rms 0.47-0.72 dB), true 3.01-3.23 dB (rms
        // 1.68-1.79 dB); with |H|^2 taken at each line it was 0.87-1.15 dB against
        // 3.21-3.44 dB. Closer is wanted; require the identified foundation to cut
        // both errors by 30 % at least.
        assert!(
            worst_id < 0.7 * worst_true && rms_id < 0.7 * rms_true,
            "seed {seed}: identified {worst_id:.2}/{rms_id:.2} dB, true \
             {worst_true:.2}/{rms_true:.2} dB"
        );
    }
}

#[test]
fn stiff_slab_track_is_as_accurate_as_table1() {
    static CELL: OnceLock<Vec<Run>> = OnceLock::new();
    let truth = stiff_slab();
    let (e, all) = errors("stiff_slab", &truth, runs(&CELL, &truth), 1.0);
    // Measured (seeds 1-5): stiffness +0.8, -0.0, -0.4, -1.0, -0.5 %; damping -4.1, +12.0,
    // +16.0, +4.3, -3.3 % (seeds 1-16: within 1.9 % and 16 %). The same criteria as Table 1.
    assert!(
        max_abs(&e.stiffness) < 0.05,
        "stiffness errors {:?}",
        e.stiffness
    );
    assert!(max_abs(&e.damping) < 0.25, "damping errors {:?}", e.damping);
    for id in &all {
        assert!(id.sections[0].fit.trustworthy);
    }
}

#[test]
fn heavily_damped_soft_track_is_flagged() {
    static CELL: OnceLock<Vec<Run>> = OnceLock::new();
    let truth = soft_ballast();
    let (e, all) = errors("soft_ballast", &truth, runs(&CELL, &truth), 1.0);
    // P2 (35.6 Hz, 0.56 m at 20 m/s) sits where the extended ISO limit bends (flat band
    // levels above 0.5 m, 2 dB per band below), and its damping ratio of 0.39 lets the
    // stiffness trade against that bend: measured stiffness +23, +88, +61, +95, -5 % and
    // damping +5 to +29 %, with fitted damping ratios 0.30-0.49. Noise-free, the same
    // roughness gives +57 %; no window or roughness order tried (1/3-3 to 0.7-4 x peak,
    // orders 1-3, band offsets) came within 25 %. What can be asserted honestly: the fit
    // runs, and every seed is flagged as heavily damped, so the result is not used as if it
    // were trustworthy.
    for (id, seed) in all.iter().zip(SEEDS) {
        let f = &id.sections[0].fit;
        assert!(
            f.flags.heavily_damped && !f.trustworthy,
            "seed {seed}: {:?}",
            f.flags
        );
        assert!(f.warnings.iter().any(|w| w.starts_with("heavily damped")));
        // The flexible roughness models of the default family may run a broad P2's
        // stiffness to a bound; the fit itself must not fail.
        assert!(!f.flags.fit_failed, "{:?}", f.flags);
    }
    // And the errors stay within the size measured, so a regression shows: stiffness below
    // +120 %, damping within 40 %.
    assert!(
        e.stiffness.iter().all(|&x| x.abs() < 1.2),
        "{:?}",
        e.stiffness
    );
    assert!(max_abs(&e.damping) < 0.40, "{:?}", e.damping);
}
