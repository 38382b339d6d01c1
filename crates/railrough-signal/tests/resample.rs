//! Band-limited interpolation and resampling onto a distance grid.

use std::f64::consts::PI;

use railrough_signal::{
    interpolate_at, linear_interpolate, resample_to_grid, SignalError, KERNEL_HALF_WIDTH,
};

/// Worst-case relative error |interpolated - exact| / amplitude of a sinusoid at
/// `cycles_per_sample`, over many fractional offsets and phases away from the edges.
fn worst_sinusoid_error(cycles_per_sample: f64) -> f64 {
    let n = 256;
    let mut worst = 0.0_f64;
    for phase in [0.0, 0.7, 1.9] {
        let x: Vec<f64> = (0..n)
            .map(|j| (2.0 * PI * cycles_per_sample * j as f64 + phase).cos())
            .collect();
        let t: Vec<f64> = (0..400)
            .map(|i| 2.0 * KERNEL_HALF_WIDTH as f64 + 0.5 + i as f64 * 0.4137)
            .filter(|&t| t < (n - 2 * KERNEL_HALF_WIDTH) as f64)
            .collect();
        let y = interpolate_at(&x, &t).unwrap();
        for (&ti, &yi) in t.iter().zip(&y) {
            let exact = (2.0 * PI * cycles_per_sample * ti + phase).cos();
            worst = worst.max((yi - exact).abs());
        }
    }
    worst
}

#[test]
fn interpolation_amplitude_error_below_a_hundredth_db_to_0p8_nyquist() {
    // Measured table (this test computes it; worst pointwise error as dB of amplitude):
    // the design gives about 2e-4 dB at 0.8 Nyquist. The requirement is 0.1 dB; the
    // assertion uses 0.01 dB, well above the design figure but tight enough to catch a
    // wrong window, width or sign.
    let mut table = Vec::new();
    for tenth in 0..=8 {
        let fraction_of_nyquist = (tenth as f64 / 10.0).max(0.01);
        let err = worst_sinusoid_error(0.5 * fraction_of_nyquist);
        let db = 20.0 * (1.0 + err).log10();
        table.push((fraction_of_nyquist, db));
        assert!(db < 0.01, "{fraction_of_nyquist} Nyquist: {db} dB");
    }
    println!("fraction of Nyquist, worst amplitude error (dB): {table:?}");
}

#[test]
fn interpolation_is_exact_at_integer_indices() {
    let x: Vec<f64> = (0..50)
        .map(|j| ((j * j) as f64).sin() * 3.0 + 1.0)
        .collect();
    let t: Vec<f64> = (0..50).map(|j| j as f64).collect();
    let y = interpolate_at(&x, &t).unwrap();
    for (a, b) in x.iter().zip(&y) {
        // Bitwise: at an integer index the kernel is a unit impulse.
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn constants_survive_interpolation_up_to_the_edges() {
    let x = vec![4.25; 40];
    let t: Vec<f64> = (0..=390).map(|i| i as f64 * 0.1).collect();
    let y = interpolate_at(&x, &t).unwrap();
    for (ti, yi) in t.iter().zip(&y) {
        // Edge samples are repeated outward, so a constant sees a constant everywhere; the
        // kernel's DC gain differs from 1 by about 6e-6 at half-sample offsets.
        assert!((yi - 4.25).abs() < 4.25 * 1e-5, "t={ti}: {yi}");
    }
}

#[test]
fn interpolation_rejects_indices_outside_the_record() {
    let x = vec![1.0; 10];
    assert!(matches!(
        interpolate_at(&x, &[0.0, 9.0000001]),
        Err(SignalError::OutsideRange { index: 1, .. })
    ));
    assert!(matches!(
        interpolate_at(&x, &[-1e-9]),
        Err(SignalError::OutsideRange { index: 0, .. })
    ));
    assert!(matches!(
        interpolate_at(&x, &[f64::NAN]),
        Err(SignalError::NonFinite { .. })
    ));
    assert!(matches!(
        interpolate_at(&[], &[0.0]),
        Err(SignalError::EmptyInput { .. })
    ));
}

#[test]
fn resampling_a_spatial_sinusoid_from_variable_speed_onto_a_distance_grid() {
    // A vehicle accelerating from 10 to about 14 m/s samples a roughness-like spatial
    // sinusoid of wavelength 0.05 m at 10 kHz; the temporal frequency reaches 280 Hz,
    // far below Nyquist. Resampled onto a uniform 1 mm grid it must be the sinusoid again.
    let fs = 10_000.0;
    let (v0, a) = (10.0, 12.0);
    let wavelength = 0.05;
    let n = 3000;
    let position: Vec<f64> = (0..n)
        .map(|j| {
            let t = j as f64 / fs;
            v0 * t + 0.5 * a * t * t
        })
        .collect();
    let values: Vec<f64> = position
        .iter()
        .map(|x| (2.0 * PI * x / wavelength).sin())
        .collect();
    // Keep the grid more than one kernel half-width (16 samples, under 0.03 m) from the ends.
    let grid: Vec<f64> = (50..3400).map(|i| i as f64 * 1e-3).collect();
    assert!(*grid.last().unwrap() < position[n - 40]);
    let resampled = resample_to_grid(&position, &values, &grid).unwrap();
    for (g, r) in grid.iter().zip(&resampled) {
        let exact = (2.0 * PI * g / wavelength).sin();
        // Kernel error at 0.056 of Nyquist is ~1e-5; linearising the position track
        // between samples displaces by at most a / (8 fs^2) = 1.5e-8 m, a phase error of
        // 2e-6 rad. 1e-4 bounds both with margin.
        assert!((r - exact).abs() < 1e-4, "x = {g} m: {r} vs {exact}");
    }
}

#[test]
fn resampling_at_the_sample_positions_returns_the_samples() {
    let position: Vec<f64> = (0..200).map(|j| (j as f64 * 0.013).powf(1.1)).collect();
    let values: Vec<f64> = (0..200).map(|j| (j as f64 * 0.37).cos()).collect();
    let grid: Vec<f64> = position.iter().step_by(7).copied().collect();
    let out = resample_to_grid(&position, &values, &grid).unwrap();
    for (o, v) in out.iter().zip(values.iter().step_by(7)) {
        // A grid point equal to a sample position maps to an integer index: exact.
        assert_eq!(o.to_bits(), v.to_bits());
    }
    assert!(matches!(
        resample_to_grid(&position, &values[1..], &grid),
        Err(SignalError::LengthMismatch {
            left: 200,
            right: 199,
            ..
        })
    ));
    assert!(matches!(
        resample_to_grid(&position, &values, &[position[199] + 1e-9]),
        Err(SignalError::OutsideRange { .. })
    ));
}

#[test]
fn linear_interpolation_is_exact_on_lines_and_keeps_steps() {
    let xs = [0.0, 0.5, 0.5, 2.0, 3.5];
    let ys = [1.0, 2.0, 7.0, 10.0, 13.0];
    let out = linear_interpolate(&xs, &ys, &[0.0, 0.25, 0.5, 1.25, 3.5]).unwrap();
    // Piecewise-linear data is reproduced to rounding; at the repeated abscissa 0.5 the
    // later value (the step's upper side) is used.
    let want = [1.0, 1.5, 7.0, 8.5, 13.0];
    for (o, w) in out.iter().zip(&want) {
        assert!((o - w).abs() < 1e-14, "{o} vs {w}");
    }
    assert!(matches!(
        linear_interpolate(&xs, &ys, &[3.6]),
        Err(SignalError::OutsideRange { value, .. }) if (value - 3.6).abs() < 1e-15
    ));
    assert!(matches!(
        linear_interpolate(&[0.0, 1.0, 0.5], &[0.0; 3], &[0.2]),
        Err(SignalError::NotNonDecreasing { index: 2, .. })
    ));
}
