//! Wheel/rail separation end to end (paper Section 5): a simulated rail (ISO
//! 3095:2013 limit roughness plus 40 mm and 200 mm sinusoidal corrugation, each 6 dB above
//! the limit in its band) under a wheel (CNOSSOS-EU cast-iron shape + 8 dB, a labelled proxy
//! for the paper's X2 wheel, domain.md 3.2; it exceeds this rail by up to 23 dB, in the
//! 31.5 mm band), Table 1, 20 m/s, 25.6 kHz, D = 1.1 m, separated over 18 revolutions from
//! 5 m. The actual spectra come from `profile_spectrum` on the rail profile, on the wheel
//! profile repeat-extended over the same track, and on their sum.

mod common;

use common::*;
use railrough_derive::separate::{comb_gain, separation_length_m, SeparatedSection};
use railrough_derive::{
    max_band_error_db, profile_spectrum, separate_section, BandLevel, Deriver, SectionSpan,
    SeparateSettings,
};
use railrough_dynamics::{simulate, Contact, Model, SimOutput, SimSettings, SpeedProfile};
use railrough_spectra::{
    add_corrugation, amplitude_from_band_level, cnossos_wheel, iso3095_2013_limit,
    synthesize_wheel, Band, Profile, SynthesisSpec, WheelClass,
};
use std::f64::consts::PI;
use std::sync::OnceLock;

const FS: f64 = 25600.0;
const SPEED: f64 = 20.0;
const D_NOMINAL: f64 = 1.1;
const RAIL_SEED: u64 = 7;
const WHEEL_SEED: u64 = 1007;
/// Corrugation band level above the ISO limit in its band, dB.
const CORRUGATION_EXCESS_DB: f64 = 6.0;
/// Offset on the CNOSSOS cast-iron wheel spectrum, dB (domain.md 3.2: +6 to +8 dB).
const WHEEL_OFFSET_DB: f64 = 8.0;

fn settings() -> SeparateSettings {
    SeparateSettings::for_wheel_diameter(D_NOMINAL)
}

/// 5 m of start-up, then 18 revolutions at the longest searched circumference (62.51 m),
/// and 1 m so that the interpolation kernel has samples beyond the end.
fn length_m() -> f64 {
    START_M + separation_length_m(&settings(), &paper_settings()) + 1.0
}

/// The rail: ISO limit roughness with the 200 mm corrugation, and either the 40 mm
/// corrugation (q = C / 0.04 = 86.394 cycles per revolution, rejected by |A| = 0.016) or a
/// corrugation at `near_q` cycles per revolution of the nominal wheel at the same level.
fn rail_profile(near_q: Option<f64>) -> Profile {
    let mut rail = iso_rail(length_m() + 5.0, SPEED, FS, RAIL_SEED);
    let limit = iso3095_2013_limit();
    let level = |nominal: f64| {
        limit
            .level_at(Band::from_nominal_wavelength(nominal).unwrap())
            .unwrap()
            + CORRUGATION_EXCESS_DB
    };
    add_corrugation(&mut rail, 0.2, amplitude_from_band_level(level(0.2)), 0.3).unwrap();
    match near_q {
        None => {
            add_corrugation(&mut rail, 0.04, amplitude_from_band_level(level(0.04)), 1.1).unwrap();
        }
        Some(q) => {
            // Written out rather than through add_corrugation, which would snap the
            // wavelength to the profile's period and move q by up to 0.02.
            let lambda = PI * D_NOMINAL / q;
            let a = amplitude_from_band_level(level(0.04));
            for (i, v) in rail.values_m.iter_mut().enumerate() {
                *v += a * (2.0 * PI * i as f64 * rail.dx_m / lambda + 1.1).cos();
            }
            rail.periodic = false;
        }
    }
    rail
}

/// The wheel: periodic over pi d_true, CNOSSOS cast iron + 8 dB, down to the shortest band
/// that does not alias at 20 m/s and 25.6 kHz.
fn wheel_profile(d_true: f64) -> Profile {
    let spec = SynthesisSpec {
        target: cnossos_wheel(WheelClass::CastIron),
        offset_db: WHEEL_OFFSET_DB,
        longest_band: None,
        shortest_band: Some(shortest_synth_band(SPEED, FS)),
        seed: WHEEL_SEED,
        gaussian: true,
    };
    synthesize_wheel(&spec, d_true, PROFILE_DX_M).unwrap()
}

fn simulate_with(rail: &Profile, wheel: Option<&Profile>) -> SimOutput {
    simulate(
        &Model::table1(),
        &SpeedProfile::Constant(SPEED),
        length_m(),
        FS,
        &|x| rail.at(x),
        &|s| wheel.map_or(0.0, |w| w.at(s)),
        Contact::Linear,
        &SimSettings::default(),
        &mut |_| {},
    )
    .expect("simulation")
}

struct Case {
    rail: Profile,
    wheel: Option<Profile>,
    out: SimOutput,
}

fn case(d_true: f64, near_q: Option<f64>, with_wheel: bool) -> Case {
    let rail = rail_profile(near_q);
    let wheel = with_wheel.then(|| wheel_profile(d_true));
    let out = simulate_with(&rail, wheel.as_ref());
    Case { rail, wheel, out }
}

fn base() -> &'static Case {
    static C: OnceLock<Case> = OnceLock::new();
    C.get_or_init(|| case(D_NOMINAL, None, true))
}

fn separate(c: &Case, sep: &SeparateSettings) -> SeparatedSection {
    let s = paper_settings();
    let span = SectionSpan {
        index: 0,
        start_m: START_M,
        end_m: START_M + separation_length_m(sep, &s),
    };
    let t0 = std::time::Instant::now();
    let r = separate_section(
        &mut Deriver::new(),
        &span,
        &samples(&c.out, FS),
        &[],
        &Model::table1(),
        &s,
        sep,
    )
    .expect("separation");
    eprintln!(
        "separation {:.0} ms; circumference {:?}",
        t0.elapsed().as_secs_f64() * 1e3,
        r.circumference
    );
    r
}

/// Actual rail, wheel (repeat-extended over the track) and combined band levels.
struct Actual {
    rail: Vec<BandLevel>,
    wheel: Vec<BandLevel>,
    combined: Vec<BandLevel>,
}

fn actual(c: &Case, bands_of: &[BandLevel]) -> Actual {
    let s = paper_settings();
    let bands: Vec<Band> = bands_of
        .iter()
        .filter_map(|b| Band::from_nominal_wavelength(b.wavelength_m))
        .collect();
    let dx = c.rail.dx_m;
    let spectrum = |v: &[f64]| profile_spectrum(v, dx, START_M, &s, &bands).unwrap().1;
    let wheel: Vec<f64> = (0..c.rail.values_m.len())
        .map(|i| c.wheel.as_ref().map_or(0.0, |w| w.at(i as f64 * dx)))
        .collect();
    let combined: Vec<f64> = c
        .rail
        .values_m
        .iter()
        .zip(&wheel)
        .map(|(r, w)| r + w)
        .collect();
    Actual {
        rail: spectrum(&c.rail.values_m),
        wheel: spectrum(&wheel),
        combined: spectrum(&combined),
    }
}

fn table(r: &SeparatedSection, a: &Actual) {
    eprintln!(
        "{:>8} {:>7} {:>6} {:>7} {:>6} {:>6} {:>7} {:>6} {:>6} {:>5}",
        "band m", "rail", "err", "wheel", "err", "psd", "comb", "err", "nonsync", "warn"
    );
    for i in 0..r.rail.bands.len() {
        eprintln!(
            "{:>8.4} {:>7.2} {:>+6.2} {:>7.2} {:>+6.2} {:>+6.2} {:>7.2} {:>+6.2} {:>6.1} {:>5}",
            r.rail.bands[i].wavelength_m,
            a.rail[i].level_db,
            r.rail.bands[i].level_db - a.rail[i].level_db,
            a.wheel[i].level_db,
            r.wheel.bands[i].level_db - a.wheel[i].level_db,
            r.rail_psd_subtraction.bands[i].level_db - a.rail[i].level_db,
            a.combined[i].level_db,
            r.combined.bands[i].level_db - a.combined[i].level_db,
            r.comb_rejection[i].nonsync_minus_rail_db,
            r.comb_rejection[i].leak_warning,
        );
    }
}

fn level_at(bands: &[BandLevel], nominal: f64) -> f64 {
    bands
        .iter()
        .find(|b| (b.wavelength_m / nominal - 1.0).abs() < 1e-6)
        .unwrap()
        .level_db
}

#[test]
fn rail_within_1_db_wheel_within_5_db_psd_subtraction_within_1_5_db() {
    let c = base();
    let r = separate(c, &settings());
    let a = actual(c, &r.rail.bands);
    table(&r, &a);
    // 1 m down to 4 mm at 20 m/s and 25.6 kHz (the documented band range).
    assert!((r.rail.bands[0].wavelength_m - 1.0).abs() < 1e-9);
    assert!((r.rail.bands.last().unwrap().wavelength_m - 0.004).abs() < 1e-9);
    // The proxy wheel is what the paper describes: up to ~20 dB above the rail.
    let excess = a
        .wheel
        .iter()
        .zip(&a.rail)
        .map(|(w, r)| w.level_db - r.level_db)
        .fold(f64::MIN, f64::max);
    eprintln!("wheel exceeds rail by up to {excess:.1} dB");
    assert!((18.0..25.0).contains(&excess), "{excess}");

    let rail = max_band_error_db(&r.rail.bands, &a.rail).expect("the lists share bands");
    let wheel = max_band_error_db(&r.wheel.bands, &a.wheel).expect("the lists share bands");
    let psd =
        max_band_error_db(&r.rail_psd_subtraction.bands, &a.rail).expect("the lists share bands");
    eprintln!("max errors: rail {rail:.2} dB, wheel {wheel:.2} dB, PSD subtraction {psd:.2} dB");
    // The acceptance tolerances (after the paper's Section 5.1); measured here 0.32,
    // 3.25 and 1.33 dB. Over rail seeds 7-14 (wheel seed + 1000), with D = 1.1 and 1.102 m
    // (16 cases), the rail reached 0.31-1.00 dB, mostly in the 1 m band, where the plain
    // derivation of the rail alone (no wheel, no separation) already reads +0.28 to +0.77 dB
    // high; the separation's own share stayed within 0.44 dB (next test). The wheel reached
    // 1.7-7.8 dB, beyond 5 dB in 3 cases, at 0.63-1 m where the wheel is 6-9 dB below the
    // rail and the rail's random leak (1/N of it, in 0-4 harmonics) scatters by several dB;
    // the paper reports the same "up to 5 dB" there. The PSD subtraction reached 0.73-2.52
    // dB, beyond 1.5 dB in 6 cases, in bands where the wheel exceeds the rail by 15-23 dB
    // and the energy difference has a large variance.
    assert!(rail < 1.0, "rail max error {rail:.2} dB");
    assert!(wheel < 5.0, "wheel max error {wheel:.2} dB");
    assert!(psd < 1.5, "PSD subtraction max error {psd:.2} dB");

    // The nominal circumference is the true one: the estimate agrees (to 0.001 mm, far below
    // the 0.02 mm scan step, since the refinement finds the maximum of a smooth curve) and
    // is not needed.
    let est = r.circumference.estimated_m.unwrap();
    assert!((est - PI * D_NOMINAL).abs() < 1e-6, "{est}");
    assert!(!r.circumference.used_estimate);
    // Both corrugations are far from the wheel harmonics: no band is flagged.
    assert!(r.comb_rejection.iter().all(|b| !b.leak_warning));
    // The 1 m band is the only one without a wheel harmonic (0.891-1.122 cycles/m x 3.456 m
    // spans 3.08-3.88).
    assert_eq!(r.comb_rejection[0].harmonics, 0);
    assert!(r.comb_rejection[1..].iter().all(|b| b.harmonics >= 1));
}

#[test]
fn separation_itself_adds_little_and_a_corrugated_rail_is_not_taken_for_a_wheel() {
    let c = base();
    let r = separate(c, &settings());
    // The same rail without the wheel, derived through the same procedure (the combined
    // spectrum of a wheel-less recording): what the rail estimate should be.
    let plain = case(D_NOMINAL, None, false);
    let r0 = separate(&plain, &settings());
    let own = max_band_error_db(&r.rail.bands, &r0.combined.bands).expect("the lists share bands");
    eprintln!("separated rail vs the plain derivation of the rail alone: {own:.2} dB");
    // Measured 0.44 dB (0.19-0.44 dB over the 16 cases of the first test). The leak that
    // the comb takes from the rail is a random share with expectation 1/N: the correction
    // adds the expectation, and in the long bands, with one to four harmonics (two to eight
    // degrees of freedom), the realised share is up to about 4 times or as little as a tenth
    // of it, which moves the rail by about -0.6 to +0.2 dB. Hence 0.75 dB.
    assert!(own < 0.75, "{own:.2} dB");

    // Without a wheel the average holds only rail content. The corrugations are periodic
    // with every multiple of their wavelengths, and 86 x 40 mm = 3.440 m lies inside the
    // +-0.5 % search; the estimate goes there (3.4403 m, measured). Before the whitening the
    // energy peaked there 4 dB above the nominal at rail seeds 8 and 9, the estimate was
    // used, and the 40 mm corrugation was removed as "wheel" (rail 7 dB low). Whitened, the
    // peak is not significant and the nominal value is kept.
    let pm = r0.circumference.peak_to_median_db.unwrap();
    assert!(!r0.circumference.used_estimate, "{:?}", r0.circumference);
    // Measured 0.28 dB; the estimate needs 3 dB.
    assert!(pm < 1.5, "{pm}");
    let a0 = actual(&plain, &r0.rail.bands);
    let err = max_band_error_db(&r0.rail.bands, &a0.rail).expect("the lists share bands");
    // The plain derivation's own error (see the first test).
    assert!(err < 1.0, "{err}");
}

#[test]
fn worn_wheel_2_mm_off_nominal_circumference_is_estimated() {
    // Simulated with D = 1.102 m, analysed with the model's 1.1 m: C is 6.28 mm longer.
    let d_true = 1.102;
    let c = case(d_true, None, true);
    let r = separate(&c, &settings());
    let a = actual(&c, &r.rail.bands);
    table(&r, &a);
    let err_mm = (r.circumference.used_m - PI * d_true) * 1e3;
    eprintln!("circumference error {err_mm:.5} mm");
    // The acceptance criterion is 0.2 mm; the rail needs far better (with C off by 0.05 mm the 4 mm
    // band's wheel residue is within a few dB of the rail), and the estimate gives it:
    // measured 0.00005 mm (at most 0.00017 mm over seeds 7-14). 0.005 mm is 30 times that.
    assert!(r.circumference.used_estimate);
    assert!(err_mm.abs() < 0.005, "{err_mm} mm");
    let rail = max_band_error_db(&r.rail.bands, &a.rail).expect("the lists share bands");
    eprintln!("rail max error {rail:.2} dB");
    // Judged tolerance; measured 0.34 dB (at 1 m, as for the exact wheel).
    assert!(rail < 1.0, "{rail:.2} dB");

    // With the nominal circumference the wheel smears over the 18 revolutions and its
    // residue swamps the rail in the short bands: measured 22.4 dB too high.
    let fixed = SeparateSettings {
        estimate_circumference: false,
        ..settings()
    };
    let r_nom = separate(&c, &fixed);
    let rail_nom = max_band_error_db(&r_nom.rail.bands, &a.rail).expect("the lists share bands");
    eprintln!("rail max error with the nominal circumference {rail_nom:.2} dB");
    assert!(rail_nom > 5.0, "{rail_nom:.2} dB");
}

#[test]
fn corrugation_near_a_wheel_harmonic_leaks_and_is_flagged() {
    // q = 86.02 cycles per revolution (lambda = 40.17 mm): e = 0.02 off the 86th harmonic,
    // so the 18-revolution comb passes it with |A| = 0.80 (64 % of its energy).
    let q = 86.02;
    let gain = comb_gain(q, 18);
    assert!((gain - 0.80).abs() < 0.005, "{gain}");
    let c = case(D_NOMINAL, Some(q), true);
    let r = separate(&c, &settings());
    let a = actual(&c, &r.rail.bands);
    table(&r, &a);
    let err40 = level_at(&r.rail.bands, 0.04) - level_at(&a.rail, 0.04);
    eprintln!("40 mm rail error {err40:+.2} dB");
    // The leak is real: the corrugation (6 dB above a limit-level random part) loses most of
    // its energy to the "wheel". Measured -3.02 dB.
    assert!(err40 < -1.5, "{err40}");
    // And it is reported in that band, and only there.
    let flagged: Vec<f64> = r
        .comb_rejection
        .iter()
        .filter(|b| b.leak_warning)
        .map(|b| b.wavelength_m)
        .collect();
    assert_eq!(flagged, vec![0.04], "{:?}", r.comb_rejection);
    // (In the base case the same band's non-synchronous content is 16.9 dB below the rail;
    // here 3.4 dB.)
}
