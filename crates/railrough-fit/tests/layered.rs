//! Identification of the ballast stiffness and damping of layered tracks (two-layer and
//! discrete: rail on pads, sleepers and ballast), with the pad and sleeper from the model,
//! on spectra made from the model's own |H|^2 (`Model::transfer_power`, bay-averaged for the
//! discrete track) times a power-law roughness, noise-free and with the chi-square scatter
//! of a 30-average Welch spectrum.

mod common;

use common::*;
use railrough_dynamics::{Model, RailModel, RailShear, Supports, Track};
use railrough_fit::{identify, AbaSpectrum, IdentifySettings};
use std::f64::consts::TAU;

/// The track of the model-file example (UIC60 Timoshenko rail, 0.6 m sleepers, 300 MN/m
/// pads, 140 kg half-sleepers, 60 MN/m ballast) under the paper's vehicle.
fn layered(model: RailModel) -> Model {
    Model {
        vehicle: Model::table1().vehicle,
        track: Track::layered(
            model,
            1.35e9,
            60.2,
            6.42e6,
            Some(RailShear {
                kappa_ga: 2.5e8,
                rho_i: 0.24,
            }),
            Supports {
                spacing: 0.6,
                pad_stiffness: 300.0e6,
                pad_damping: 30.0e3,
                sleeper_mass: 140.0,
                ballast_stiffness: 60.0e6,
                ballast_damping: 50.0e3,
            },
        ),
    }
}

fn spectrum(model: &Model) -> AbaSpectrum {
    let freq_hz = lines();
    let psd = freq_hz
        .iter()
        .map(|&f| model.transfer_power(TAU * f) * iso_like_roughness(f / SPEED_MPS) / SPEED_MPS)
        .collect();
    AbaSpectrum {
        freq_hz,
        psd,
        speed_mps: SPEED_MPS,
        n_averages: N_AVERAGES,
        line_correlation: vec![],
    }
}

#[test]
fn ballast_is_recovered_from_noise_free_spectra() {
    for kind in [RailModel::TwoLayer, RailModel::Discrete] {
        let truth = layered(kind);
        let (k, c) = truth.track.foundation();
        assert_eq!(truth.track.foundation_keys().0, "ballast_stiffness");
        let start = truth.with_foundation(1.4 * k, 0.7 * c);
        // The spectrum lies in the single model's class (|H|^2 times a power law): only
        // convergence limits the error (the central-difference sensitivities are good to
        // ~1e-8), so 0.1 %.
        let id = identify(
            &start,
            &spectrum(&truth),
            &IdentifySettings::single_model(1),
        )
        .unwrap();
        let ek = id.foundation_stiffness / k - 1.0;
        let ec = id.foundation_damping / c - 1.0;
        assert!(
            ek.abs() < 1e-3 && ec.abs() < 1e-3,
            "{kind:?}: {ek:e} {ec:e}"
        );
        // The start is the model file's ballast (relative 1e-12: the same product).
        assert!((id.start_foundation_stiffness / (1.4 * k) - 1.0).abs() < 1e-12);
        // The default family: close, trusted.
        let id = identify(&start, &spectrum(&truth), &IdentifySettings::default()).unwrap();
        let ek = id.foundation_stiffness / k - 1.0;
        assert!(
            ek.abs() < 0.02,
            "{kind:?}: default {ek:+.4} {:?}",
            id.warnings
        );
    }
}

#[test]
fn ballast_within_ten_percent_under_welch_scatter_and_the_error_bar_holds() {
    for kind in [RailModel::TwoLayer, RailModel::Discrete] {
        let truth = layered(kind);
        let (k, c) = truth.track.foundation();
        let start = truth.with_foundation(1.4 * k, 0.7 * c);
        let clean = spectrum(&truth);
        let mut covered = 0;
        let seeds = 8u64;
        for i in 0..seeds {
            let noisy = with_chi_square_noise(&clean, 20_261_217 + i);
            let id = identify(&start, &noisy, &IdentifySettings::default()).unwrap();
            let e = id.foundation_stiffness / k - 1.0;
            // The acceptance criterion for the ballast: within 10 %.
            assert!(
                e.abs() < 0.10,
                "{kind:?} seed {i}: {e:+.4} {:?}",
                id.warnings
            );
            let z = (id.foundation_stiffness / k).ln()
                / (id.stiffness_std_error / id.foundation_stiffness);
            if z.abs() <= 2.0 {
                covered += 1;
            }
        }
        // 2-sigma coverage: 95 % expected; with 8 seeds allow one miss.
        assert!(
            covered >= seeds - 1,
            "{kind:?}: {covered} of {seeds} covered"
        );
    }
}

#[test]
fn p2_of_a_layered_track_is_the_peak_the_wheel_sees() {
    // The one P2 finder: on the discrete track the peak of the root of the bay-averaged
    // squared displacement transfer (the magnitude the fit's bay-averaged |H|^2 implies),
    // checked against a direct search over a 1 mHz grid from 40 to 80 Hz; 2 mHz covers the
    // grid step. The two-layer track has no bays: the plain displacement transfer.
    for kind in [RailModel::TwoLayer, RailModel::Discrete] {
        let model = layered(kind);
        let p2 = railrough_fit::p2_frequency_hz(&model).unwrap();
        let wheel_sees = |f: f64| model.displacement_power(TAU * f).sqrt();
        let grid_max = (0..=40_000)
            .map(|i| 40.0 + 1e-3 * i as f64)
            .max_by(|a, b| wheel_sees(*a).total_cmp(&wheel_sees(*b)))
            .unwrap();
        assert!((p2 - grid_max).abs() < 2e-3, "{kind:?}: {p2} vs {grid_max}");
        let p = railrough_dynamics::p2(&model).unwrap();
        assert_eq!(p.displacement_peak_hz.to_bits(), p2.to_bits(), "{kind:?}");
    }
    // Bay-averaging matters here: the plain transfer with the bay-averaged receptance
    // peaks elsewhere by more than the tolerance above.
    let model = layered(RailModel::Discrete);
    let plain = |f: f64| model.displacement_transfer(TAU * f).norm();
    let plain_max = (0..=40_000)
        .map(|i| 40.0 + 1e-3 * i as f64)
        .max_by(|a, b| plain(*a).total_cmp(&plain(*b)))
        .unwrap();
    let p2 = railrough_fit::p2_frequency_hz(&model).unwrap();
    assert!((p2 - plain_max).abs() > 2e-3, "{p2} vs {plain_max}");
}
