//! The paper's Table 2 case: the wheel mass in the model is 20 % too high. The fit moves the
//! model's P2 back to the measured one, so the roughness derived with the identified
//! foundation is closer to the truth at 0.2-1 m than with the true foundation values.

mod common;

use common::*;
use railrough_dynamics::Model;
use railrough_fit::{identify, IdentifySettings};
use std::f64::consts::TAU;

/// Error of a roughness spectrum derived with `model` (Eq. (1): S_delta = v S_aa/|H|^2) from
/// a spectrum made with `truth`, at frequency `f`, dB: 10 lg(|H_truth|^2/|H_model|^2).
fn derived_error_db(truth: &Model, model: &Model, f: f64) -> f64 {
    let w = TAU * f;
    10.0 * (truth.transfer_function(w).norm_sqr() / model.transfer_function(w).norm_sqr()).log10()
}

#[test]
fn identified_foundation_compensates_a_wrong_wheel_mass() {
    let truth = table1();
    let spectrum = analytic_spectrum(&truth, iso_like_roughness);
    let mut heavy = truth;
    heavy.vehicle.m_w *= 1.2;
    let id = identify(&heavy, &spectrum, &IdentifySettings::default()).unwrap();
    let shift = rel(id.foundation_stiffness, truth.track.k_f);
    // Measured (default window 0.7..4 x peak): stiffness +16.6 % (the paper: +25 %), damping
    // +7.1 % (the paper: +66 %), and the fitted P2 at 60.28 Hz against the true 61.85 Hz
    // (57.01 Hz with the true foundation and the heavy wheel). Require a shift of 10-40 %
    // and the fitted P2 to close at least half of the 4.8 Hz gap.
    assert!((0.10..0.40).contains(&shift), "stiffness shift {shift:+.3}");
    let p2_true = railrough_fit::p2_frequency_hz(&truth).unwrap();
    let p2_heavy = railrough_fit::p2_frequency_hz(&heavy).unwrap();
    assert!(
        (id.model_p2_hz.unwrap() - p2_true).abs() < 0.5 * (p2_true - p2_heavy),
        "{:?}",
        id.model_p2_hz
    );

    // Wavelengths 0.2-1 m at 20 m/s are 20-100 Hz; compare on the spectrum's lines.
    let fitted = id.fitted_model(&heavy);
    let (mut worst_fitted, mut worst_true): (f64, f64) = (0.0, 0.0);
    let (mut ss_fitted, mut ss_true, mut n) = (0.0, 0.0, 0.0);
    for &f in spectrum
        .freq_hz
        .iter()
        .filter(|&&f| (20.0..=100.0).contains(&f))
    {
        let ef = derived_error_db(&truth, &fitted, f);
        let et = derived_error_db(&truth, &heavy, f);
        worst_fitted = worst_fitted.max(ef.abs());
        worst_true = worst_true.max(et.abs());
        ss_fitted += ef * ef;
        ss_true += et * et;
        n += 1.0;
    }
    let (rms_fitted, rms_true) = ((ss_fitted / n).sqrt(), (ss_true / n).sqrt());
    // Measured (default window 0.7..4 x peak): worst 1.69 dB and rms 0.77 dB with the
    // identified foundation, against worst 3.54 dB and rms 2.21 dB with the true one (the
    // window of 1/3..3 x peak, which this crate used before, gave 0.79 and 0.45 dB here but is
    // biased by bends in real roughness spectra). Require the identified one to be 1.5 times
    // better in the worst line and twice as good in rms.
    assert!(
        1.5 * worst_fitted < worst_true && 2.0 * rms_fitted < rms_true,
        "identified: worst {worst_fitted:.2} dB rms {rms_fitted:.2} dB; true: worst \
         {worst_true:.2} dB rms {rms_true:.2} dB"
    );
}
