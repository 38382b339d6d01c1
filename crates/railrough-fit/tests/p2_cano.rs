//! P2 frequencies against domain.md 8 and the Cano et al. baseline against domain.md 4(d).

mod common;

use common::*;
use railrough_fit::{
    acceleration_peak_hz, cano_estimate, cano_estimate_with_mass, detect_peak, p2_frequency_hz,
    participating_rail_mass,
};

#[test]
fn p2_of_table1_matches_domain_md_8() {
    let m = table1();
    // domain.md 8 (computed, HIGH) prints 61.85 Hz and 63.66 Hz; tolerances are half a unit
    // of the last printed digit. (domain.md 4(c) prints the |H| maximum as 63.664 Hz, one
    // unit high in the third decimal: the maximum is at 63.6630 Hz, here and in an
    // independent scipy bounded search; 4(c) presumably read it off a grid.)
    let p2 = p2_frequency_hz(&m).unwrap();
    assert!((p2 - 61.85).abs() < 0.005, "{p2}");
    let acc = acceleration_peak_hz(&m).unwrap();
    assert!((acc - 63.66).abs() < 0.005, "{acc}");
    // reference/peaks.py (scipy bounded search to 1e-10 Hz) prints 63.663 and 61.8525; both
    // searches converge far below the 1e-3 Hz tolerance, which covers the printed digits.
    assert!((acc - 63.663).abs() < 1e-3, "{acc}");
    assert!((p2 - 61.8525).abs() < 1e-3, "{p2}");
    // |H| peak with k'_f x 0.8 / x 1.2 and with m_w x 1.2 (domain.md 8).
    let soft = m.with_foundation(0.8 * 77.0e6, 32.8e3);
    let stiff = m.with_foundation(1.2 * 77.0e6, 32.8e3);
    let mut heavy = m;
    heavy.vehicle.m_w *= 1.2;
    for (model, want) in [(soft, 58.94), (stiff, 67.80), (heavy, 58.41)] {
        let got = acceleration_peak_hz(&model).unwrap();
        assert!((got - want).abs() < 0.005, "{got} vs {want}");
    }
}

#[test]
fn heavily_damped_track_has_p2_but_no_acceleration_peak() {
    // With a damping ratio of 0.39 the w^2 factor turns the |H| peak into a shoulder, while
    // the displacement transfer keeps its maximum (35.6389 Hz from reference/peaks.py, which
    // also finds no |H| maximum; 1e-3 Hz covers the printed digits).
    let m = soft_ballast();
    assert!(acceleration_peak_hz(&m).is_none());
    let p2 = p2_frequency_hz(&m).unwrap();
    assert!((p2 - 35.6389).abs() < 1e-3, "{p2}");
}

#[test]
fn detected_peak_is_the_maximum_of_the_analytic_spectrum() {
    // The smoothed-spectrum peak of a noise-free spectrum must sit within one line (2.5 Hz)
    // of the continuous maximum of |H|^2 S_delta(f/v)/v (62.3096, 41.059 and 101.9139 Hz for
    // the three sets, from reference/peaks.py).
    for ((name, model), want) in all_sets().into_iter().zip([62.3096, 41.059, 101.9139]) {
        let s = analytic_spectrum(&model, iso_like_roughness);
        let p2 = p2_frequency_hz(&model).unwrap();
        let d = detect_peak(
            &s.freq_hz,
            &s.psd,
            (0.4 * p2, 2.5 * p2),
            1.0 / 6.0,
            s.log_psd_std(),
            1.0,
        );
        let got = d.frequency_hz.unwrap();
        assert!((got - want).abs() < 2.5, "{name}: {got} vs {want}");
        assert!(d.is_clear(), "{name}: {d:?}");
    }
}

#[test]
fn cano_reproduces_domain_md_4d_table() {
    let m = table1();
    // The participating rail mass 3 m'/(2 beta_0) = 59.5 kg for Table 1 (domain.md 4(e)).
    assert!((participating_rail_mass(&m) - 59.54).abs() < 0.005);
    // domain.md 4(d): (f_P2, M, K in MN/m, implied k'_f in MN/m^2), printed to 0.1; the
    // tolerance is half of that.
    let rows = [
        (61.85, 600.0, 90.6, 60.1),
        (61.85, 659.5, 99.6, 68.1),
        (63.66, 600.0, 96.0, 64.9),
        (63.66, 659.5, 105.5, 73.6),
    ];
    for (f, mass, k, kf) in rows {
        let e = cano_estimate_with_mass(&m, f, mass - m.vehicle.m_w);
        assert!((e.mass_kg - mass).abs() < 1e-9);
        assert!(
            (e.track_stiffness_n_per_m / 1e6 - k).abs() < 0.05,
            "{f} {mass}: K {}",
            e.track_stiffness_n_per_m
        );
        assert!(
            (e.foundation_stiffness / 1e6 - kf).abs() < 0.05,
            "{f} {mass}: k_f {}",
            e.foundation_stiffness
        );
    }
    // The default estimate uses M = m_w + 3 m'/(2 beta_0).
    let e = cano_estimate(&m, 61.85);
    assert!((e.mass_kg - 659.54).abs() < 0.005);
    assert!(
        (e.track_stiffness_n_per_m
            - cano_estimate_with_mass(&m, 61.85, 59.543).track_stiffness_n_per_m)
            .abs()
            < 1e4
    );
}

#[test]
fn cano_inverts_the_static_track_stiffness_exactly() {
    // K0 = (64 EI k'_f^3)^(1/4) = 109.16 MN/m for Table 1 (domain.md 4(a)); a peak frequency
    // chosen so that (2 pi f)^2 M = K0 must return k'_f = 77 MN/m^2 to rounding (1e-12).
    let m = table1();
    let k0 = (64.0 * m.track.ei * m.track.k_f.powi(3)).powf(0.25);
    assert!((k0 / 1e6 - 109.16).abs() < 0.005);
    let mass = 659.5;
    let f = (k0 / mass).sqrt() / std::f64::consts::TAU;
    let e = cano_estimate_with_mass(&m, f, mass - m.vehicle.m_w);
    assert!(rel(e.foundation_stiffness, m.track.k_f).abs() < 1e-12);
}
