//! The analytic derivatives of ln|H| and of the projected residuals against central finite
//! differences, and the identities behind the variable projection.

mod common;

use common::*;
use railrough_fit::{log_magnitude_sensitivity, LogSpectrumFit};
use std::f64::consts::TAU;

/// Step in ln k'_f and ln c'_f for the central differences: the truncation error is
/// O(h^2) ~ 1e-8 relative and the rounding error ~1e-16/h ~ 1e-12, both well below the
/// 1e-5 tolerance.
const H: f64 = 1e-4;

fn frequencies() -> Vec<f64> {
    // 5 Hz to 2 kHz, covering the bogie bounce, P2, the anti-resonance and the contact
    // resonance, on a log grid.
    (0..=60)
        .map(|i| 5.0 * 400f64.powf(i as f64 / 60.0))
        .collect()
}

#[test]
fn ln_abs_h_matches_the_dynamics_transfer_function() {
    for (name, model) in all_sets() {
        for f in frequencies() {
            let omega = TAU * f;
            let got = log_magnitude_sensitivity(&model, omega).ln_abs_h;
            let want = model.transfer_function(omega).norm().ln();
            // Same receptances combined in a different order: rounding only (1e-12 nepers).
            assert!((got - want).abs() < 1e-12, "{name} {f} Hz: {got} vs {want}");
        }
    }
}

#[test]
fn sensitivities_match_central_differences() {
    for (name, model) in all_sets() {
        let (k, c) = (model.track.k_f, model.track.c_f);
        let ln_h = |lk: f64, lc: f64, omega: f64| {
            model
                .with_foundation(lk.exp(), lc.exp())
                .transfer_function(omega)
                .norm()
                .ln()
        };
        for f in frequencies() {
            let omega = TAU * f;
            let s = log_magnitude_sensitivity(&model, omega);
            let fd_k =
                (ln_h(k.ln() + H, c.ln(), omega) - ln_h(k.ln() - H, c.ln(), omega)) / (2.0 * H);
            let fd_c =
                (ln_h(k.ln(), c.ln() + H, omega) - ln_h(k.ln(), c.ln() - H, omega)) / (2.0 * H);
            // Relative 1e-5, with a floor of 1e-5 x the largest sensitivity magnitude (O(1)
            // near P2) for frequencies where a derivative passes through zero.
            let scale_k = s.d_ln_stiffness.abs().max(1e-2);
            let scale_c = s.d_ln_damping.abs().max(1e-2);
            assert!(
                (s.d_ln_stiffness - fd_k).abs() < 1e-5 * scale_k,
                "{name} {f:.1} Hz stiffness: analytic {} fd {fd_k}",
                s.d_ln_stiffness
            );
            assert!(
                (s.d_ln_damping - fd_c).abs() < 1e-5 * scale_c,
                "{name} {f:.1} Hz damping: analytic {} fd {fd_c}",
                s.d_ln_damping
            );
        }
    }
}

fn window_fit(order: usize) -> (LogSpectrumFit, railrough_dynamics::Model) {
    let truth = table1();
    let spectrum = analytic_spectrum(&truth, iso_like_roughness);
    let (f, p): (Vec<f64>, Vec<f64>) = spectrum
        .freq_hz
        .iter()
        .zip(&spectrum.psd)
        .filter(|(&f, _)| (20.0..=190.0).contains(&f))
        .map(|(&f, &p)| (f, p))
        .unzip();
    (
        LogSpectrumFit::new(&truth, &f, &p, order, 62.0).unwrap(),
        truth,
    )
}

#[test]
fn projected_jacobian_matches_central_differences() {
    for order in 0..=3 {
        let (fit, truth) = window_fit(order);
        // Away from the optimum, so that the residuals are not zero.
        let theta = [(1.2 * truth.track.k_f).ln(), (0.8 * truth.track.c_f).ln()];
        let (_, j) = fit.residuals_and_jacobian(theta);
        for p in 0..2 {
            let mut up = theta;
            let mut down = theta;
            up[p] += H;
            down[p] -= H;
            let fd = (fit.residuals(up) - fit.residuals(down)) / (2.0 * H);
            let col = j.column(p);
            // Relative 1e-5 of the column's largest entry (entries themselves pass through
            // zero, so a per-entry relative test would be meaningless there).
            let tol = 1e-5 * col.amax();
            let err = (&fd - col).amax();
            assert!(
                err < tol,
                "order {order} parameter {p}: max error {err:e} > {tol:e}"
            );
        }
    }
}

#[test]
fn projected_residual_equals_the_full_residual_at_the_best_roughness() {
    // Variable projection identity: P (y - g) = y - g - A p* with p* the linear
    // least-squares roughness coefficients.
    let truth = table1();
    let spectrum = analytic_spectrum(&truth, iso_like_roughness);
    let (f, p): (Vec<f64>, Vec<f64>) = spectrum
        .freq_hz
        .iter()
        .zip(&spectrum.psd)
        .filter(|(&f, _)| (20.0..=190.0).contains(&f))
        .map(|(&f, &p)| (f, p))
        .unzip();
    let fit = LogSpectrumFit::new(&truth, &f, &p, 2, 62.0).unwrap();
    let theta = [(0.9 * truth.track.k_f).ln(), (1.4 * truth.track.c_f).ln()];
    let model = truth.with_foundation(theta[0].exp(), theta[1].exp());
    let coeffs = fit.roughness_coefficients(theta);
    let r = fit.residuals(theta);
    for i in 0..f.len() {
        let x = (f[i] / 62.0).ln();
        let poly: f64 = coeffs
            .iter()
            .enumerate()
            .map(|(j, c)| c * x.powi(j as i32))
            .sum();
        let full = p[i].ln() - 2.0 * model.transfer_function(TAU * f[i]).norm().ln() - poly;
        // Rounding in a QR solve of a well-conditioned (centred) 3-column basis: 1e-10 nepers.
        assert!((full - r[i]).abs() < 1e-10, "line {i}: {full} vs {}", r[i]);
    }
    // And the residual is orthogonal to the roughness basis (normal equations).
    for j in 0..3 {
        let dot: f64 = (0..f.len())
            .map(|i| r[i] * (f[i] / 62.0).ln().powi(j))
            .sum();
        assert!(dot.abs() < 1e-10, "basis {j}: r . a_j = {dot}");
    }
}

#[test]
fn projected_jacobian_with_band_terms_matches_central_differences() {
    use railrough_fit::{BandTerm, RoughnessBasis};
    let truth = table1();
    let spectrum = hann_spectrum(
        &truth,
        &expected_hann_periodograms(&band_step_roughness, lines().len()),
    );
    let (f, p): (Vec<f64>, Vec<f64>) = spectrum
        .freq_hz
        .iter()
        .zip(&spectrum.psd)
        .filter(|(&f, _)| (45.0..=255.0).contains(&f))
        .map(|(&f, &p)| (f, p))
        .unzip();
    for term in [BandTerm::Steps, BandTerm::Offsets] {
        let basis =
            RoughnessBasis::with_bands(1, 110.0, (45.0, 255.0), SPEED_MPS, 2.5, term).unwrap();
        let fit = LogSpectrumFit::with_basis(&truth, &f, &p, basis).unwrap();
        let theta = [(1.2 * truth.track.k_f).ln(), (0.8 * truth.track.c_f).ln()];
        let (r, j) = fit.residuals_and_jacobian(theta);
        for k in 0..2 {
            let mut up = theta;
            let mut down = theta;
            up[k] += H;
            down[k] -= H;
            let fd = (fit.residuals(up) - fit.residuals(down)) / (2.0 * H);
            let col = j.column(k);
            // As for the polynomial: 1e-5 of the column's largest entry.
            let err = (&fd - col).amax();
            assert!(
                err < 1e-5 * col.amax(),
                "{term:?} parameter {k}: max error {err:e}"
            );
        }
        // The residual is orthogonal to every roughness basis function (normal equations of
        // the projected-out coefficients): 1e-10 nepers, rounding in the SVD.
        let a = fit.basis().matrix(&f);
        for c in 0..a.ncols() {
            let dot = a.column(c).dot(&r);
            assert!(dot.abs() < 1e-10, "{term:?} basis {c}: r . a = {dot}");
        }
    }
}
