//! Robustness to the scatter of a 30-average Welch spectrum: multiplicative chi-square noise
//! with 60 degrees of freedom, seeded.

mod common;

use common::*;
use railrough_fit::{identify, IdentifySettings};

/// First seed of the noise realisations; seed i is NOISE_SEED + i.
const NOISE_SEED: u64 = 20_250_601;
/// Realisations per track in the accuracy tests.
const SEEDS: u64 = 8;

struct Errors {
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    relative_std_errors: Vec<f64>,
}

fn run(truth: &railrough_dynamics::Model, seeds: u64) -> Errors {
    let clean = analytic_spectrum(truth, iso_like_roughness);
    // Start 30 % off, as a model file from another section would be.
    let start = truth.with_foundation(1.3 * truth.track.k_f, 0.7 * truth.track.c_f);
    let mut e = Errors {
        stiffness: vec![],
        damping: vec![],
        relative_std_errors: vec![],
    };
    for i in 0..seeds {
        let noisy = with_chi_square_noise(&clean, NOISE_SEED + i);
        let id = identify(&start, &noisy, &IdentifySettings::default()).unwrap();
        assert!(id.was_successful(), "seed {i}: {}", id.termination);
        assert!(
            !id.flags.poor_fit && !id.flags.at_bound,
            "seed {i}: {:?}",
            id.warnings
        );
        e.stiffness
            .push(rel(id.foundation_stiffness, truth.track.k_f));
        e.damping.push(rel(id.foundation_damping, truth.track.c_f));
        e.relative_std_errors
            .push(id.stiffness_std_error / id.foundation_stiffness);
    }
    e
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, &x| a.max(x.abs()))
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn table1_and_slab_stiffness_within_five_percent() {
    // Measured over 50 seeds (default settings): Table 1 stiffness rms 1.2 % (worst 3.8 %),
    // damping rms 6.9 % (worst 18 %); slab stiffness rms 0.7 % (worst 1.6 %), damping rms
    // 5.6 % (worst 16 %). The criteria are 5 % in stiffness and 25 % in damping per
    // seed.
    for (name, truth) in [("table1", table1()), ("stiff_slab", stiff_slab())] {
        let e = run(&truth, SEEDS);
        assert!(
            max_abs(&e.stiffness) < 0.05,
            "{name}: stiffness errors {:?}",
            e.stiffness
        );
        assert!(
            max_abs(&e.damping) < 0.25,
            "{name}: damping errors {:?}",
            e.damping
        );
    }
}

#[test]
fn heavily_damped_soft_track_is_less_accurate_and_says_so() {
    // A damping ratio of 0.39 flattens P2, so the stiffness trades off against the roughness
    // slope. Measured over 50 seeds with the default window (0.7 to 4 times the peak):
    // stiffness rms 17 % (worst 51 %), damping rms 8.2 % (worst 23 %); the old window of
    // 1/3 to 3 times the peak did better here (9 %, worst 22 %) because the lower flank of a
    // broad peak carries information, but it is biased by any bend in the roughness
    // spectrum below P2 (see railrough-derive's identify_e2e). Require rms errors below 30 %
    // and 15 %, and the heavily-damped flag on every seed: this result is not trustworthy
    // and says so.
    let truth = soft_ballast();
    let e = run(&truth, SEEDS);
    assert!(
        rms(&e.stiffness) < 0.30,
        "stiffness errors {:?}",
        e.stiffness
    );
    assert!(rms(&e.damping) < 0.15, "damping errors {:?}", e.damping);
    let clean = analytic_spectrum(&truth, iso_like_roughness);
    for i in 0..SEEDS {
        let noisy = with_chi_square_noise(&clean, NOISE_SEED + i);
        let id = identify(&truth, &noisy, &IdentifySettings::default()).unwrap();
        assert!(
            id.flags.heavily_damped && !id.trustworthy,
            "seed {i}: {:?}",
            id.flags
        );
    }
}

#[test]
fn standard_errors_match_the_scatter_over_seeds() {
    // With independent lines (as generated here) sigma^2 (J^T J)^-1 should predict the
    // spread of ln k'_f over realisations. 40 seeds estimate a standard deviation to about
    // +-11 % (1 sigma), so accept a ratio of 0.7 to 1.4.
    let e = run(&table1(), 40);
    let ln: Vec<f64> = e.stiffness.iter().map(|x| (1.0 + x).ln()).collect();
    let mean = ln.iter().sum::<f64>() / ln.len() as f64;
    let sd = (ln.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (ln.len() - 1) as f64).sqrt();
    let se = e.relative_std_errors.iter().sum::<f64>() / e.relative_std_errors.len() as f64;
    let ratio = sd / se;
    assert!(
        (0.7..1.4).contains(&ratio),
        "scatter {sd:.4} vs std error {se:.4}"
    );
    // And the estimator is unbiased to within 3 standard errors of the mean.
    assert!(
        mean.abs() < 3.0 * sd / (ln.len() as f64).sqrt(),
        "mean ln error {mean:.4}"
    );
}
