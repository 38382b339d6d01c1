//! Roughness given as one-third-octave band levels is flat inside each band, with a 3 dB
//! step in density at every band edge along the ISO 3095 slope. The band-step term of the
//! roughness model follows those steps; a smooth polynomial alone cannot.

mod common;

use common::*;
use railrough_fit::{identify, BandTerm, IdentifySettings};

#[test]
fn band_step_term_removes_the_bias_of_band_level_roughness() {
    // The reference spectrum is |H|^2 times the expected Hann periodogram of a band-step
    // roughness (direct numerical convolution with the window's power response, not the
    // fit's tabulated one).
    let roughness = expected_hann_periodograms(&band_step_roughness, lines().len());
    for (name, truth) in all_sets() {
        let spectrum = hann_spectrum(&truth, &roughness);
        let fit = |term| {
            let settings = IdentifySettings {
                roughness_bands: term,
                ..IdentifySettings::single_model(1)
            };
            identify(&truth, &spectrum, &settings).unwrap()
        };
        let smooth = fit(BandTerm::None);
        let steps = fit(BandTerm::Steps);
        // Measured: the smooth polynomial leaves a 0.62-0.75 dB rms residual (the steps) and
        // errors of +0.6 to +1.9 % in stiffness and -0.6 to +4.7 % in damping; with the step
        // term the residual is 0.056-0.075 dB (what remains is the log of a smoothed step
        // against the smoothed log of a step, at the lines next to each band edge) and the
        // errors are within 0.2 % and 0.4 %. Require a residual 5 times smaller, and errors
        // within 0.5 % and 1 %.
        assert!(
            smooth.residual_rms_db > 0.5 && steps.residual_rms_db < 0.2 * smooth.residual_rms_db,
            "{name}: residual {:.3} dB without, {:.3} dB with the step term",
            smooth.residual_rms_db,
            steps.residual_rms_db
        );
        let ek = rel(steps.foundation_stiffness, truth.track.k_f);
        let ec = rel(steps.foundation_damping, truth.track.c_f);
        assert!(
            ek.abs() < 0.005 && ec.abs() < 0.01,
            "{name}: stiffness {ek:+.4}, damping {ec:+.4}"
        );
    }
}

#[test]
fn band_step_term_leaves_a_smooth_power_law_alone() {
    // A power law lies in the model with the step coefficient 0: the fit is exact (0.1 %, the
    // the acceptance criterion; measured 4e-14) and the step coefficient vanishes (1e-8 nepers,
    // rounding in a converged fit).
    for (name, truth) in all_sets() {
        let id = identify(
            &truth,
            &analytic_spectrum(&truth, iso_like_roughness),
            &IdentifySettings::single_model(1),
        )
        .unwrap();
        assert_eq!(id.roughness.band_term, BandTerm::Steps);
        assert!(
            rel(id.foundation_stiffness, truth.track.k_f).abs() < 1e-3
                && rel(id.foundation_damping, truth.track.c_f).abs() < 1e-3,
            "{name}"
        );
        let step = *id.roughness_coefficients.last().unwrap();
        assert!(step.abs() < 1e-8, "{name}: step coefficient {step}");
    }
}
