//! Exact recovery of k'_f and c'_f from noise-free analytic spectra (within 0.1 %).

mod common;

use common::*;
use railrough_fit::{identify, IdentifySettings};

/// Starting points 30 % off the true foundation, in both directions and crossed.
const STARTS: [(f64, f64); 4] = [(1.3, 0.7), (0.7, 1.3), (1.3, 1.3), (0.7, 0.7)];

#[test]
fn recovers_foundation_from_noise_free_spectra_of_three_tracks() {
    for (name, truth) in all_sets() {
        let spectrum = analytic_spectrum(&truth, iso_like_roughness);
        for (a, b) in STARTS {
            let start = truth.with_foundation(a * truth.track.k_f, b * truth.track.c_f);
            // The default weighs other roughness models too (the ISO limit shape fits this
            // power law nearly as well with one parameter fewer), so its average is close
            // but not exact: measured within 0.3 % in stiffness and 2 % in damping. On the
            // heavily damped track the broad P2 cannot tell the shapes apart (the ISO shape
            // fits within 0.1 dB rms with k'_f at 0.4 x): there the default must not be
            // trusted.
            let avg = identify(&start, &spectrum, &IdentifySettings::default()).unwrap();
            if name == "soft_ballast" {
                assert!(!avg.trustworthy, "{name}: {:?}", avg.warnings);
            } else {
                assert!(
                    rel(avg.foundation_stiffness, truth.track.k_f).abs() < 0.01
                        && rel(avg.foundation_damping, truth.track.c_f).abs() < 0.05,
                    "{name} from ({a}, {b}): default {} {}",
                    avg.foundation_stiffness,
                    avg.foundation_damping
                );
            }
            let id = identify(&start, &spectrum, &IdentifySettings::single_model(1)).unwrap();
            let ek = rel(id.foundation_stiffness, truth.track.k_f);
            let ec = rel(id.foundation_damping, truth.track.c_f);
            // The spectrum lies exactly in the model class (|H|^2 times a power law, which
            // the order-1 roughness term represents), so only convergence limits the error;
            // 0.1 % is the acceptance criterion and the fit reaches 1e-14.
            assert!(
                ek.abs() < 1e-3 && ec.abs() < 1e-3,
                "{name} from ({a}, {b}): stiffness error {ek:e}, damping error {ec:e}"
            );
            assert!(id.was_successful(), "{name}: {}", id.termination);
            // Noise-free residuals are zero to rounding: far below a 1e-6 dB rms.
            assert!(
                id.residual_rms_db < 1e-6,
                "{name}: rms {}",
                id.residual_rms_db
            );
        }
    }
}

#[test]
fn recovered_roughness_polynomial_is_the_input_power_law() {
    let truth = table1();
    let spectrum = analytic_spectrum(&truth, iso_like_roughness);
    let id = identify(&truth, &spectrum, &IdentifySettings::single_model(1)).unwrap();
    // S_delta,f(f) = S_delta(f/v)/v ~ f^-3, so p_1 = -3 exactly; 1e-8 allows for rounding in
    // the converged fit.
    assert!((id.roughness_coefficients[1] + 3.0).abs() < 1e-8);
    // p_0 is corrected for the mean of a 30-average log periodogram, psi(30) - ln 30, which
    // a noise-free input does not have: undo it before comparing (1e-8 relative, rounding).
    let bias = spectrum.log_psd_bias();
    for lambda in [0.5, 0.3, 0.2] {
        let kappa = 1.0 / lambda;
        let got = id.roughness_psd_per_wavenumber(kappa) * bias.exp();
        let want = iso_like_roughness(kappa);
        assert!(
            rel(got, want).abs() < 1e-8,
            "lambda {lambda}: {got} vs {want}"
        );
    }
}
