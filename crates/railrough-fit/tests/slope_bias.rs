//! Sloping roughness biases a plain-scale (order 0) fit but not a fit with a roughness slope.

mod common;

use common::*;
use railrough_fit::{identify, BandTerm, IdentifySettings};

#[test]
fn plain_scale_is_biased_on_sloped_roughness_and_order_one_is_not() {
    for (name, truth) in all_sets() {
        let spectrum = analytic_spectrum(&truth, iso_like_roughness);
        let errors: Vec<(f64, f64)> = (0..=3)
            .map(|order| {
                let settings = IdentifySettings {
                    roughness_bands: BandTerm::None,
                    ..IdentifySettings::single_model(order)
                };
                let id = identify(&truth, &spectrum, &settings).unwrap();
                (
                    rel(id.foundation_stiffness, truth.track.k_f),
                    rel(id.foundation_damping, truth.track.c_f),
                )
            })
            .collect();
        // Measured (default window 0.7..4 x peak, no band term): order 0 gives stiffness
        // +12 % (Table 1), +43 % (soft ballast) and +2.8 % (slab), and damping -77 to -81 %.
        // Require a damping error of at least 50 %, so the test fails if the scale fit stops
        // being biased.
        assert!(
            errors[0].1.abs() > 0.50,
            "{name}: order-0 damping error only {:+.3}",
            errors[0].1
        );
        for (order, &(ek, ec)) in errors.iter().enumerate().skip(1) {
            // A power-law roughness is inside the model class from order 1 up: exact to the
            // acceptance criterion of 0.1 %.
            assert!(
                ek.abs() < 1e-3 && ec.abs() < 1e-3,
                "{name} order {order}: stiffness {ek:+e}, damping {ec:+e}"
            );
        }
    }
}

/// A roughness whose log spectrum is curved in ln kappa: ln S = ln S_iso + 0.18 (ln kappa/5)^2,
/// a slope going from about -3.6 to -2.8 across the Table 1 fit window (20-186 Hz, 1 m to
/// 11 cm). Much more curved than the ISO limit, which is straight from 40 cm to 3.15 cm.
fn curved_roughness(kappa: f64) -> f64 {
    let x = (kappa / 5.0).ln();
    iso_like_roughness(kappa) * (0.18 * x * x).exp()
}

#[test]
fn curved_roughness_biases_order_one_and_not_order_two() {
    // Measured with order 1 (default window 0.7..4 x peak): Table 1 stiffness -2.0 %, damping
    // -2.3 %; soft ballast stiffness -8.4 %, damping -9.2 % (a heavily damped peak trades its
    // position against the spectrum's curvature).
    let cases = [
        ("table1", table1(), 1usize, 0.01),
        ("soft_ballast", soft_ballast(), 0usize, 0.05),
    ];
    for (name, truth, biased, min_bias) in cases {
        let spectrum = analytic_spectrum(&truth, curved_roughness);
        let errors: Vec<[f64; 2]> = (1..=3)
            .map(|order| {
                let settings = IdentifySettings {
                    roughness_bands: BandTerm::None,
                    ..IdentifySettings::single_model(order)
                };
                let id = identify(&truth, &spectrum, &settings).unwrap();
                [
                    rel(id.foundation_stiffness, truth.track.k_f),
                    rel(id.foundation_damping, truth.track.c_f),
                ]
            })
            .collect();
        // The bias must be visible (1 % and 5 %, below the measured 2.3 % and 8.4 %) ...
        assert!(
            errors[0][biased].abs() > min_bias,
            "{name}: order 1 errors {:?}",
            errors[0]
        );
        // ... and orders 2 and 3 contain this log spectrum exactly (0.1 %).
        for (order, e) in errors.iter().enumerate().skip(1) {
            assert!(
                e[0].abs() < 1e-3 && e[1].abs() < 1e-3,
                "{name} order {}: errors {e:?}",
                order + 1
            );
        }
    }
}
