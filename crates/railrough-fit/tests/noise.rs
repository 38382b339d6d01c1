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
    /// The statistical (Jacobian) part alone.
    statistical_std_errors: Vec<f64>,
}

/// `strict`: every seed must also stay inside the bounds with a good fit (not asked of the
/// heavily damped track, whose broad P2 lets a flexible roughness model run the stiffness to
/// a bound).
fn run(truth: &railrough_dynamics::Model, seeds: u64, strict: bool) -> Errors {
    let clean = analytic_spectrum(truth, iso_like_roughness);
    // Start 30 % off, as a model file from another section would be.
    let start = truth.with_foundation(1.3 * truth.track.k_f, 0.7 * truth.track.c_f);
    let mut e = Errors {
        stiffness: vec![],
        damping: vec![],
        relative_std_errors: vec![],
        statistical_std_errors: vec![],
    };
    for i in 0..seeds {
        let noisy = with_chi_square_noise(&clean, NOISE_SEED + i);
        let id = identify(&start, &noisy, &IdentifySettings::default()).unwrap();
        assert!(id.was_successful(), "seed {i}: {}", id.termination);
        assert!(
            !strict || (!id.flags.poor_fit && !id.flags.at_bound),
            "seed {i}: {:?}",
            id.warnings
        );
        e.stiffness
            .push(rel(id.foundation_stiffness, truth.track.k_f));
        e.damping.push(rel(id.foundation_damping, truth.track.c_f));
        e.relative_std_errors
            .push(id.stiffness_std_error / id.foundation_stiffness);
        e.statistical_std_errors
            .push(id.stiffness_statistical_std_error / id.foundation_stiffness);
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
    // 5.6 % (worst 16 %). The acceptance criteria are 5 % in stiffness and 25 % in damping per
    // seed.
    for (name, truth) in [("table1", table1()), ("stiff_slab", stiff_slab())] {
        let e = run(&truth, SEEDS, true);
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
    // model: a broad peak is as well described by a bent roughness spectrum. With one
    // power-law roughness model (single_model(1)) and the window 0.7 to 4 times the peak,
    // 50 seeds gave stiffness rms 17 % (worst 51 %); the default family of roughness
    // models lets the flexible ones take the peak (measured: -32 to -73 %). Either way the
    // result must not be trusted, and the default's error bar must say how little is
    // known: every seed flagged heavily damped and untrusted, with the truth inside the
    // 2-sigma interval of ln k'_f.
    let truth = soft_ballast();
    let e = run(&truth, SEEDS, false);
    assert!(rms(&e.damping) < 1.0, "damping errors {:?}", e.damping);
    let clean = analytic_spectrum(&truth, iso_like_roughness);
    for i in 0..SEEDS {
        let noisy = with_chi_square_noise(&clean, NOISE_SEED + i);
        let id = identify(&truth, &noisy, &IdentifySettings::default()).unwrap();
        assert!(
            id.flags.heavily_damped && !id.trustworthy,
            "seed {i}: {:?}",
            id.flags
        );
        let z = (id.foundation_stiffness / truth.track.k_f).ln()
            / (id.stiffness_std_error / id.foundation_stiffness);
        assert!(z.abs() <= 2.0, "seed {i}: z = {z:.2}");
        let single = identify(&truth, &noisy, &IdentifySettings::single_model(1)).unwrap();
        assert!(!single.trustworthy, "seed {i}: single fit trusted");
    }
}

#[test]
fn standard_errors_match_the_scatter_over_seeds() {
    // With independent lines (as generated here) sigma^2 (J^T J)^-1 of the chosen fit (the
    // statistical part) should predict the spread of ln k'_f over realisations. 40 seeds
    // estimate a standard deviation to about +-11 % (1 sigma), so accept a ratio of 0.7 to
    // 1.4. The total standard error adds the spread over roughness models and windows, so
    // it may only be larger (measured: scatter 1.2 %, total 1.8 %).
    let e = run(&table1(), 40, true);
    for (t, s) in e.relative_std_errors.iter().zip(&e.statistical_std_errors) {
        assert!(t >= s, "total {t} below statistical {s}");
    }
    let ln: Vec<f64> = e.stiffness.iter().map(|x| (1.0 + x).ln()).collect();
    let mean = ln.iter().sum::<f64>() / ln.len() as f64;
    let sd = (ln.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (ln.len() - 1) as f64).sqrt();
    let se = e.statistical_std_errors.iter().sum::<f64>() / e.statistical_std_errors.len() as f64;
    let ratio = sd / se;
    let total = e.relative_std_errors.iter().sum::<f64>() / e.relative_std_errors.len() as f64;
    assert!(
        sd / total > 0.5,
        "total std error {total:.4} vs scatter {sd:.4}"
    );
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
