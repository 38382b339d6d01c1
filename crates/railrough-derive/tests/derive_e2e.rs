//! Roughness derived from simulated recordings for several vehicle/track sets, at
//! constant and at variable speed, against the actual roughness taken over the same
//! segments; and "nothing lost" on a recording of whole sections plus a remainder.
//!
//! Each case simulates the moving-element model over ISO 3095:2013-limit roughness (seeded),
//! derives with the exact parameters and compares every reported band with
//! [`profile_spectrum`] of the simulated profile over the same distance-aligned segments.

mod common;

use common::*;
use railrough_derive::{
    derive_recording, max_band_error_db, profile_spectrum, Derivation, DeriveSettings, TrackSource,
};
use railrough_dynamics::{Model, RailModel, SpeedProfile, Track, Vehicle};
use railrough_spectra::{Band, Profile};

/// Sample rate of every recording, Hz (the paper's 25.6 kHz).
const FS_HZ: f64 = 25600.0;

/// Seeds of the synthesised roughness, one per case, so the cases do not share a profile.
const SEED_TABLE1: u64 = 0x5E_0001;
const SEED_BALLAST: u64 = 0x5E_0002;
const SEED_SLAB: u64 = 0x5E_0003;
const SEED_RAMP: u64 = 0x5E_0004;
const SEED_SECTIONS: u64 = 0x5E_0005;
const SEED_BRAKE: u64 = 0x5E_0006;

/// The acceptance tolerance: every band within 1 dB of the actual roughness with the
/// exact parameters. Derived and actual spectra come from the same roughness over the same
/// segments, so what is left is mostly the procedure's own leakage error: Eq. (1) divides a
/// Hann periodogram line by |H|^2 at that line, while the line also holds its neighbours'
/// roughness weighted by their |H|^2. That matters where a band has one or two lines (1 m,
/// 0.8 m) and where |H| changes fast (|H|^2 ~ f^4 below P2, and at P2): about +0.3 dB in
/// expectation at 1 m for Table 1 at 20 m/s, with per-section scatter of the same size.
/// Over 16 sections per case (seeds 1 to 8) the largest band error had a median of 0.4 to
/// 0.7 dB and a maximum of 0.75 to 1.1 dB for the constant-speed cases here.
const TOLERANCE_DB: f64 = 1.0;

/// A soft ballasted main line with a heavy wheel: UIC60 rail (60.2 kg/m, EI = 6.42 MN m^2
/// for I = 3055 cm^4 and E = 210 GPa), a soft pad/sleeper/ballast support smeared to
/// k'_f = 30 MN/m^2 with heavy ballast damping c'_f = 60 kN s/m^2; a 1000 kg unsprung mass
/// per wheel (a locomotive's motored wheelset), 2000 kg of bogie above a 1.2 MN/m, 20 kN s/m
/// primary suspension, 1.0 m wheels and a 1.4 GN/m Hertz contact for the heavier load.
fn ballasted_heavy() -> Model {
    Model {
        vehicle: Vehicle {
            m_w: 1000.0,
            m_b: 2000.0,
            k1: 1.2e6,
            c1: 20.0e3,
            wheel_diameter: 1.0,
        },
        track: Track {
            model: RailModel::EulerWinkler,
            k_h: 1.4e9,
            m_r: 60.2,
            ei: 6.42e6,
            k_f: 30.0e6,
            c_f: 60.0e3,
            shear: None,
            supports: None,
        },
    }
}

/// A stiff slab track with a light wheel: 54E1 rail (54.8 kg/m, EI = 4.91 MN m^2 for
/// I = 2337 cm^4) on stiff direct fastenings, k'_f = 300 MN/m^2 with c'_f = 30 kN s/m^2; a
/// light-rail vehicle with 350 kg unsprung per wheel, 700 kg of bogie on a 0.8 MN/m,
/// 10 kN s/m primary suspension, 0.68 m wheels and a 1.0 GN/m contact (smaller wheel,
/// lighter load).
fn slab_light() -> Model {
    Model {
        vehicle: Vehicle {
            m_w: 350.0,
            m_b: 700.0,
            k1: 0.8e6,
            c1: 10.0e3,
            wheel_diameter: 0.68,
        },
        track: Track {
            model: RailModel::EulerWinkler,
            k_h: 1.0e9,
            m_r: 54.8,
            ei: 4.91e6,
            k_f: 300.0e6,
            c_f: 30.0e3,
            shear: None,
            supports: None,
        },
    }
}

/// Simulates `length_m` of track at `speed` over ISO-limit roughness synthesised so that it
/// does not alias at `v_max` (with 30 % margin), and derives it with the exact model.
fn simulate_and_derive(
    model: &Model,
    speed: &SpeedProfile,
    v_max: f64,
    length_m: f64,
    seed: u64,
    settings: &DeriveSettings,
) -> (Derivation, Profile) {
    let rail = iso_rail(length_m + 5.0, v_max * 1.3, FS_HZ, seed);
    let out = run(model, speed, length_m, FS_HZ, &rail);
    let d = derive_recording(
        &samples(&out, FS_HZ),
        &[],
        &TrackSource::Fixed(*model),
        settings,
        Some(START_M),
        &|_, _| {},
    )
    .expect("derive");
    (d, rail)
}

/// Largest band error of section `i` against the actual roughness over its segments, dB,
/// with the per-band differences printed (`--nocapture`) for the record.
fn section_error_db(d: &Derivation, i: usize, rail: &Profile, name: &str) -> f64 {
    let sec = &d.sections[i];
    let bands: Vec<Band> = sec
        .bands
        .iter()
        .filter_map(|b| Band::from_nominal_wavelength(b.wavelength_m))
        .collect();
    assert_eq!(bands.len(), sec.bands.len(), "every band is a base-10 band");
    let (_, actual) =
        profile_spectrum(&rail.values_m, rail.dx_m, sec.start_m, &d.settings, &bands).unwrap();
    eprintln!(
        "{name}: section {:.1}-{:.1} m, {:.2} m/s ({:.2}-{:.2}), {} bands",
        sec.start_m,
        sec.end_m,
        sec.speed_mps,
        sec.speed_min_mps,
        sec.speed_max_mps,
        sec.bands.len()
    );
    for (b, a) in sec.bands.iter().zip(&actual) {
        eprintln!(
            "  {:>7.4} m  derived {:7.2} dB  actual {:7.2} dB  diff {:+.2}",
            b.wavelength_m,
            b.level_db,
            a.level_db,
            b.level_db - a.level_db
        );
    }
    let err = max_band_error_db(&sec.bands, &actual).expect("the lists share bands");
    eprintln!("{name}: max band error {err:.3} dB");
    err
}

/// The documented band range: from a quarter of the segment length down to the
/// shortest band whose short edge spans 4 samples at the mean speed.
fn assert_band_range(d: &Derivation, i: usize, shortest_m: f64) {
    let b = &d.sections[i].bands;
    // Nominal wavelengths are stored as printed; 1e-9 is representation slack.
    assert!(
        (b[0].wavelength_m - 1.0).abs() < 1e-9,
        "{}",
        b[0].wavelength_m
    );
    let last = b.last().unwrap().wavelength_m;
    assert!((last - shortest_m).abs() < 1e-9, "shortest band {last} m");
}

fn one_section_length() -> f64 {
    // The section from 5 m, plus 1 m so that the section's last segment lies inside the
    // recording with the partial sample interval at its end.
    START_M + paper_settings().section_length_m() + 1.0
}

#[test]
fn table1_at_20_mps_every_band_within_1_db() {
    let s = paper_settings();
    let (d, rail) = simulate_and_derive(
        &Model::table1(),
        &SpeedProfile::Constant(20.0),
        20.0,
        one_section_length(),
        SEED_TABLE1,
        &s,
    );
    assert_eq!(d.sections.len(), 1);
    // 4 samples at 20 m/s and 25.6 kHz are 3.125 mm: the 4 mm band's short edge (3.55 mm)
    // is the last one longer (the documented band range).
    assert_band_range(&d, 0, 0.004);
    let err = section_error_db(&d, 0, &rail, "table 1, 20 m/s");
    assert!(err < TOLERANCE_DB, "max band error {err:.2} dB");
}

#[test]
fn soft_ballast_heavy_wheel_at_30_mps_every_band_within_1_db_with_window_averaged_h() {
    // This model's P2 (38.5 Hz) lies at 0.78 m at 30 m/s, in the 0.8 m band, which 4 m
    // segments resolve with one line. Dividing each line by the point |H|^2 (the paper's
    // Eq. (1) literally) is biased by about -0.9 dB there, because the Hann window mixes
    // neighbouring lines weighted by their own |H|^2; the window-averaged |H|^2 (the
    // default) removes that bias. Several seeds, since one seed can pass by luck.
    let s = paper_settings();
    let literal = DeriveSettings {
        window_averaged_h: false,
        ..s
    };
    let mut worst_avg = 0.0f64;
    let mut worst_lit = 0.0f64;
    for k in 0..3 {
        let (d, rail) = simulate_and_derive(
            &ballasted_heavy(),
            &SpeedProfile::Constant(30.0),
            30.0,
            one_section_length(),
            SEED_BALLAST + 17 * k,
            &s,
        );
        worst_avg = worst_avg.max(section_error_db(&d, 0, &rail, "ballast 30 m/s, averaged H"));
        let (d, rail) = simulate_and_derive(
            &ballasted_heavy(),
            &SpeedProfile::Constant(30.0),
            30.0,
            one_section_length(),
            SEED_BALLAST + 17 * k,
            &literal,
        );
        worst_lit = worst_lit.max(section_error_db(&d, 0, &rail, "ballast 30 m/s, point H"));
    }
    eprintln!("ballast 30 m/s: worst {worst_avg:.2} dB averaged H, {worst_lit:.2} dB point H");
    assert!(worst_avg < TOLERANCE_DB, "max band error {worst_avg:.2} dB");
}

#[test]
fn soft_ballast_heavy_wheel_at_15_mps_every_band_within_1_db() {
    // 15 m/s rather than 30 m/s: this model's P2 (38.5 Hz) lies at 0.78 m at 30 m/s, on the
    // 0.8 m band, which 4 m segments resolve with one spectral line; there the Hann window's
    // leakage weighted by the steep |H|^2 biases Eq. (1) by about -0.9 dB (and +0.5 dB on
    // the 1 m band), a property of the paper's procedure rather than of this code. At
    // 15 m/s P2 lies at 0.39 m, in a band of three lines.
    let s = paper_settings();
    let (d, rail) = simulate_and_derive(
        &ballasted_heavy(),
        &SpeedProfile::Constant(15.0),
        15.0,
        one_section_length(),
        SEED_BALLAST,
        &s,
    );
    assert_eq!(d.sections.len(), 1);
    // 4 samples at 15 m/s are 2.34 mm: the 3.15 mm band (short edge 2.81 mm) is the last
    // whose edge is longer; the 2.5 mm band's edge is 2.23 mm.
    assert_band_range(&d, 0, 0.00315);
    let err = section_error_db(&d, 0, &rail, "ballast, heavy wheel, 15 m/s");
    assert!(err < TOLERANCE_DB, "max band error {err:.2} dB");
}

#[test]
fn stiff_slab_light_wheel_at_12_mps_every_band_within_1_db() {
    let s = paper_settings();
    let (d, rail) = simulate_and_derive(
        &slab_light(),
        &SpeedProfile::Constant(12.0),
        12.0,
        one_section_length(),
        SEED_SLAB,
        &s,
    );
    assert_eq!(d.sections.len(), 1);
    // 4 samples at 12 m/s are 1.875 mm: the 2.5 mm band (short edge 2.24 mm) is the last;
    // the 2 mm band's edge is 1.78 mm.
    assert_band_range(&d, 0, 0.0025);
    let err = section_error_db(&d, 0, &rail, "slab, light wheel, 12 m/s");
    assert!(err < TOLERANCE_DB, "max band error {err:.2} dB");
}

#[test]
fn table1_accelerating_15_to_25_mps_within_the_section_every_band_within_1_db() {
    let s = paper_settings();
    let end = START_M + s.section_length_m();
    // Speed linear in position from 15 m/s at the section start to 25 m/s at its end.
    let speed = SpeedProfile::PositionTable(vec![(START_M, 15.0), (end, 25.0)]);
    let (d, rail) = simulate_and_derive(
        &Model::table1(),
        &speed,
        25.0,
        one_section_length(),
        SEED_RAMP,
        &s,
    );
    assert_eq!(d.sections.len(), 1);
    let sec = &d.sections[0];
    // Segment-mean speeds: the first segment (5-9 m) averages about 15.3 m/s, the last
    // (63-67 m) about 24.7 m/s; 0.5 m/s allows for the averaging over 4 m.
    assert!(
        (sec.speed_min_mps - 15.0).abs() < 0.5,
        "{}",
        sec.speed_min_mps
    );
    assert!(
        (sec.speed_max_mps - 25.0).abs() < 0.5,
        "{}",
        sec.speed_max_mps
    );
    let err = section_error_db(&d, 0, &rail, "table 1, 15 -> 25 m/s");
    assert!(err < TOLERANCE_DB, "max band error {err:.2} dB");
}

#[test]
fn table1_braking_25_to_15_mps_within_the_section_every_band_within_1_db() {
    let s = paper_settings();
    // 25 m/s to the section start at 5 m (0.2 s), then braking linearly in time to 15 m/s
    // over the 3.1 s that 62 m take at the mean of 20 m/s (3.2 m/s^2), then 15 m/s.
    let speed = SpeedProfile::TimeTable(vec![(0.0, 25.0), (0.2, 25.0), (3.3, 15.0)]);
    let (d, rail) = simulate_and_derive(
        &Model::table1(),
        &speed,
        25.0,
        one_section_length(),
        SEED_BRAKE,
        &s,
    );
    assert_eq!(d.sections.len(), 1);
    let sec = &d.sections[0];
    // The first segment averages about 24.7 m/s, the last about 15.6 m/s (0.6 m/s is the
    // averaging over 4 m at 3.2 m/s^2 plus the ramp ending 0.04 s before the section does).
    assert!(
        (sec.speed_max_mps - 25.0).abs() < 0.6,
        "{}",
        sec.speed_max_mps
    );
    assert!(
        (sec.speed_min_mps - 15.0).abs() < 0.6,
        "{}",
        sec.speed_min_mps
    );
    let err = section_error_db(&d, 0, &rail, "table 1, 25 -> 15 m/s (time table)");
    assert!(err < TOLERANCE_DB, "max band error {err:.2} dB");
}

#[test]
fn two_whole_sections_and_a_10_m_remainder_give_two_sections_and_one_skip() {
    let s = paper_settings();
    let len = s.section_length_m();
    let length = START_M + 2.0 * len + 10.0;
    let (d, rail) = simulate_and_derive(
        &Model::table1(),
        &SpeedProfile::Constant(20.0),
        20.0,
        length,
        SEED_SECTIONS,
        &s,
    );
    assert_eq!(d.sections.len(), 2, "skipped: {:?}", d.skipped);
    // Consecutive sections from the start, no overlap; 1e-9 m is rounding of sums.
    for (i, sec) in d.sections.iter().enumerate() {
        let a = START_M + i as f64 * len;
        assert!((sec.start_m - a).abs() < 1e-9 && (sec.end_m - a - len).abs() < 1e-9);
        assert_eq!(sec.segments_used, s.segments);
    }
    assert_eq!(d.skipped.len(), 1, "{:?}", d.skipped);
    let r = &d.skipped[0];
    // The simulator writes samples up to the length travelled, and the covered track ends one
    // sample interval (20 m/s / 25.6 kHz = 0.8 mm) after the last sample: the remainder is
    // 10 m within one sample interval.
    let dx = 20.0 / FS_HZ;
    assert!((r.length_m - 10.0).abs() <= dx + 1e-9, "{r:?}");
    assert!((r.start_m - (START_M + 2.0 * len)).abs() < 1e-9, "{r:?}");
    assert!(
        matches!(&r.reason, railrough_derive::SkipReason::Remainder(t) if t.contains("shorter than a section")),
        "{}",
        r.reason
    );
    // The second section is derived as well as the first.
    for i in 0..2 {
        let err = section_error_db(&d, i, &rail, "two sections, 20 m/s");
        assert!(
            err < TOLERANCE_DB,
            "section {i}: max band error {err:.2} dB"
        );
    }
}
