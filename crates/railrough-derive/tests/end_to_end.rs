//! Round trip: roughness -> simulated ABA -> derived roughness.

mod common;

use common::*;
use railrough_derive::{
    derive_recording, max_band_error_db, profile_spectrum, SectionResult, TrackSource,
};
use railrough_dynamics::{Model, SpeedProfile};
use railrough_spectra::Band;

const SEED: u64 = 0x150_3095;

fn derive_one(model: &Model, speed: SpeedProfile, v_mean: f64, seed: u64) -> (SectionResult, f64) {
    let fs = 25600.0;
    let s = paper_settings();
    let length = START_M + s.section_length_m() + 1.0;
    let rail = iso_rail(length + 5.0, v_mean * 1.3, fs, seed);
    let out = run(model, &speed, length, fs, &rail);
    let d = derive_recording(
        &samples(&out, fs),
        &[],
        &TrackSource::Fixed(*model),
        &s,
        Some(START_M),
        &|_, _| {},
    )
    .expect("derive");
    let sec = d.sections[0].clone();
    let bands: Vec<Band> = sec
        .bands
        .iter()
        .filter_map(|b| Band::from_nominal_wavelength(b.wavelength_m))
        .collect();
    let (_, actual) = profile_spectrum(&rail.values_m, rail.dx_m, START_M, &s, &bands).unwrap();
    for (d, a) in sec.bands.iter().zip(&actual) {
        eprintln!(
            "{:>8.4} m  derived {:7.2} dB  actual {:7.2} dB  diff {:+.2}",
            d.wavelength_m,
            d.level_db,
            a.level_db,
            d.level_db - a.level_db
        );
    }
    let err = max_band_error_db(&sec.bands, &actual).expect("the lists share bands");
    (sec, err)
}

#[test]
fn iso_limit_roughness_at_20_mps_table1_is_recovered_within_1_db() {
    let (sec, err) = derive_one(&Model::table1(), SpeedProfile::Constant(20.0), 20.0, SEED);
    // 1 m down to 4 mm at 20 m/s and 25.6 kHz (the documented band range).
    assert!((sec.bands[0].wavelength_m - 1.0).abs() < 1e-9);
    assert!((sec.bands.last().unwrap().wavelength_m - 0.004).abs() < 1e-9);
    // The acceptance tolerance: every band within 1 dB with the exact parameters.
    assert!(err < 1.0, "max band error {err:.2} dB");
}

/// Pushes a simulated recording through a [`railrough_derive::stream::SectionStream`] in
/// chunks of `chunk` samples, faults none.
fn push_all<T: Send>(
    s: &mut railrough_derive::stream::SectionStream<'static, T>,
    out: &railrough_dynamics::SimOutput,
    chunk: usize,
) {
    let n = out.time_s.len();
    let mut i = 0;
    while i < n {
        let j = (i + chunk).min(n);
        s.push(
            &out.time_s[i..j],
            &out.accel_mps2[i..j],
            &out.position_m[i..j],
            vec![],
            j,
        )
        .unwrap();
        i = j;
    }
}

#[test]
fn streamed_identification_and_separation_equal_the_whole_recording() {
    use railrough_derive::{identify_recording, DeriveSettings};
    let fs = 25600.0;
    let model = Model::table1();
    let id_settings = DeriveSettings::identification();
    let rail = iso_rail(
        START_M + id_settings.section_length_m() + 8.0,
        26.0,
        fs,
        SEED + 9,
    );
    let out = run(
        &model,
        &SpeedProfile::Constant(20.0),
        START_M + id_settings.section_length_m() + 3.0,
        fs,
        &rail,
    );
    let fit = railrough_fit::IdentifySettings::default();
    let whole = identify_recording(
        &samples(&out, fs),
        &[],
        &model,
        &id_settings,
        &fit,
        Some(START_M),
        &|_, _| {},
    )
    .unwrap();
    let mut st =
        railrough_derive::identify::identify_stream(model, id_settings, fit, Some(START_M), fs)
            .unwrap();
    push_all(&mut st, &out, 30_000);
    let (streamed, skipped) = st.finish().unwrap();
    assert_eq!(streamed.len(), whole.sections.len());
    assert_eq!(skipped.len(), whole.skipped.len());
    for (a, b) in streamed.iter().zip(&whole.sections) {
        // The same samples go through the same arithmetic.
        assert!((a.fit.foundation_stiffness / b.fit.foundation_stiffness - 1.0).abs() < 1e-12);
        assert!((a.fit.foundation_damping / b.fit.foundation_damping - 1.0).abs() < 1e-12);
    }

    let settings = DeriveSettings::default();
    let sep = railrough_derive::SeparateSettings::for_wheel_diameter(model.vehicle.wheel_diameter);
    let whole = railrough_derive::separate::separate_recording(
        &samples(&out, fs),
        &[],
        &model,
        &settings,
        &sep,
        Some(START_M),
        &|_, _| {},
    )
    .unwrap();
    let mut st =
        railrough_derive::separate::separate_stream(model, settings, sep, Some(START_M), fs)
            .unwrap();
    push_all(&mut st, &out, 17_000);
    let (streamed, skipped) = st.finish().unwrap();
    assert_eq!(streamed.len(), whole.sections.len());
    assert_eq!(skipped.len(), whole.skipped.len());
    for (a, b) in streamed.iter().zip(&whole.sections) {
        for (x, y) in a.rail.bands.iter().zip(&b.rail.bands) {
            assert!((x.level_db - y.level_db).abs() < 1e-9);
        }
    }
}
