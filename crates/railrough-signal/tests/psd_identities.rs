//! Identities and slow references for the periodogram and Welch estimates.

use std::f64::consts::PI;

use railrough_signal::{hann, periodogram, welch, Detrend, Periodogram, SignalError, Window};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const RNG_SEED: u64 = 0x5EED_2024_0611;

/// Uniform white noise on [-a, a], whose variance is a^2 / 3.
fn uniform_noise(rng: &mut ChaCha8Rng, n: usize, a: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-a..a)).collect()
}

/// Detrending written independently of the library: the least-squares line in the raw
/// index j = 0..n-1 from the 2x2 normal equations.
fn detrend_slow(x: &[f64], d: Detrend) -> Vec<f64> {
    let n = x.len() as f64;
    match d {
        Detrend::None => x.to_vec(),
        Detrend::Constant => {
            let m = x.iter().sum::<f64>() / n;
            x.iter().map(|v| v - m).collect()
        }
        Detrend::Linear => {
            let (mut sj, mut sjj, mut sx, mut sjx) = (0.0, 0.0, 0.0, 0.0);
            for (j, &v) in x.iter().enumerate() {
                let j = j as f64;
                sj += j;
                sjj += j * j;
                sx += v;
                sjx += j * v;
            }
            let slope = (n * sjx - sj * sx) / (n * sjj - sj * sj);
            let icpt = (sx - slope * sj) / n;
            x.iter()
                .enumerate()
                .map(|(j, v)| v - icpt - slope * j as f64)
                .collect()
        }
    }
}

/// The one-sided density by direct summation of the DFT, O(n^2).
fn periodogram_slow(x: &[f64], fs: f64, w: &[f64], d: Detrend) -> Vec<f64> {
    let n = x.len();
    let y: Vec<f64> = detrend_slow(x, d)
        .iter()
        .zip(w)
        .map(|(a, b)| a * b)
        .collect();
    let sum_w2: f64 = w.iter().map(|v| v * v).sum();
    (0..=n / 2)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, &v) in y.iter().enumerate() {
                // Reduce j k mod n first so the phase argument stays small and accurate.
                let phase = -2.0 * PI * ((j * k) % n) as f64 / n as f64;
                re += v * phase.cos();
                im += v * phase.sin();
            }
            let one_sided = if k == 0 || 2 * k == n { 1.0 } else { 2.0 };
            one_sided * (re * re + im * im) / (fs * sum_w2)
        })
        .collect()
}

#[test]
fn fast_periodogram_equals_direct_dft_summation() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED);
    let mut planned = Periodogram::new();
    // Even, odd, power-of-two and prime lengths exercise different FFT algorithms.
    for (n, fs) in [(128, 1000.0), (127, 25_600.0), (300, 44_100.0), (97, 1.0)] {
        let x: Vec<f64> = uniform_noise(&mut rng, n, 1.0)
            .iter()
            .enumerate()
            .map(|(j, v)| v + 0.5 + 0.01 * j as f64)
            .collect();
        for d in [Detrend::None, Detrend::Constant, Detrend::Linear] {
            let slow_hann = periodogram_slow(&x, fs, &hann(n), d);
            let fast_hann = planned.psd(&x, fs, d).unwrap().density;
            let slow_box = periodogram_slow(&x, fs, &vec![1.0; n], d);
            let fast_box = periodogram(&x, fs, Window::Boxcar, d).unwrap().density;
            for (fast, slow) in [(&fast_hann, &slow_hann), (&fast_box, &slow_box)] {
                let peak = slow.iter().fold(0.0_f64, |m, &p| m.max(p));
                for (k, (&f, &s)) in fast.iter().zip(slow).enumerate() {
                    // Direct summation accumulates about n ulps of error; 1e-9 relative
                    // (with a 1e-12-of-peak floor for bins that are zero up to rounding,
                    // such as DC after detrending with the boxcar) is far above that.
                    assert!(
                        (f - s).abs() <= 1e-9 * s.abs() + 1e-12 * peak,
                        "n={n} {d:?} bin {k}: fast {f:e} slow {s:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn boxcar_periodogram_parseval_is_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED + 1);
    for n in [1000, 1001] {
        let fs = 25_600.0;
        let x: Vec<f64> = uniform_noise(&mut rng, n, 2.0)
            .iter()
            .map(|v| v + 3.0)
            .collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let variance = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let mean_square = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let df = fs / n as f64;
        // With the boxcar, Parseval's theorem makes sum(P) df the mean square of the
        // (detrended) signal exactly; only rounding (~1e-15) separates them, far inside
        // the 1 % required, so the test demands 1e-12.
        let p = periodogram(&x, fs, Window::Boxcar, Detrend::Constant).unwrap();
        let integral: f64 = p.density.iter().sum::<f64>() * df;
        assert!((integral - variance).abs() <= 1e-12 * variance, "n={n}");
        let p = periodogram(&x, fs, Window::Boxcar, Detrend::None).unwrap();
        let integral: f64 = p.density.iter().sum::<f64>() * df;
        assert!(
            (integral - mean_square).abs() <= 1e-12 * mean_square,
            "n={n}"
        );
    }
}

#[test]
fn hann_welch_parseval_on_white_noise_within_one_percent() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED + 2);
    let (nperseg, n_segments) = (4096, 200);
    let n = (n_segments + 1) * nperseg / 2;
    let fs = 1000.0;
    let x = uniform_noise(&mut rng, n, 1.5);
    let mean = x.iter().sum::<f64>() / n as f64;
    let variance = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
    let p = welch(&x, fs, nperseg, nperseg / 2, Detrend::Constant).unwrap();
    let integral: f64 = p.density.iter().sum::<f64>() * fs / nperseg as f64;
    // With the Hann window, sum(P) df is the Hann-weighted mean square of each segment,
    // averaged: equal to the variance only in expectation. Its relative standard deviation
    // per segment is sqrt(2 sum w^4 / (sum w^2)^2) = sqrt(3.9 / nperseg) = 3.1 %, and about
    // 0.25 % for 200 half-overlapping segments, so 1 % is a 4-sigma bound.
    let rel = (integral - variance).abs() / variance;
    assert!(rel < 0.01, "Welch-Hann integral off the variance by {rel}");
}

#[test]
fn white_noise_density_is_two_variance_over_fs() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED + 3);
    // The paper's setting: 30 Hann segments of 5120 samples at 25.6 kHz, 50 % overlap.
    let (fs, nperseg, n_segments) = (25_600.0, 5120, 30);
    let n = (n_segments + 1) * nperseg / 2;
    let a = 0.8;
    let variance = a * a / 3.0;
    let x = uniform_noise(&mut rng, n, a);
    let p = welch(&x, fs, nperseg, nperseg / 2, Detrend::Linear).unwrap();
    // DC and Nyquist hold one side only, and detrending depresses DC.
    let interior = &p.density[1..nperseg / 2];
    let mean_density = interior.iter().sum::<f64>() / interior.len() as f64;
    let expected = 2.0 * variance / fs;
    // Each bin scatters by about 19 % (1 sigma, 30 half-overlapping Hann segments); the
    // mean of 2559 bins, correlated in pairs by the window, scatters by about 0.5 %, so
    // 3 % is a 6-sigma bound.
    let rel = (mean_density - expected).abs() / expected;
    assert!(
        rel < 0.03,
        "mean density {mean_density:e}, expected {expected:e}"
    );
}

#[test]
fn sinusoid_on_a_bin_puts_its_mean_square_in_three_hann_bins() {
    let fs = 1000.0;
    let n = 200;
    let (k0, amp) = (23, 1.7);
    let x: Vec<f64> = (0..n)
        .map(|j| amp * (2.0 * PI * k0 as f64 * j as f64 / n as f64 + 0.4).cos())
        .collect();
    let p = Periodogram::new().psd(&x, fs, Detrend::None).unwrap();
    let df = fs / n as f64;
    // Hann's DFT has three non-zero lines (n/2 at 0, -n/4 at +-1), so a tone on bin k0
    // puts 2/3 of its mean square amp^2/2 in bin k0 and 1/6 in each neighbour; closed
    // form, so the tolerance is rounding only.
    let ms = amp * amp / 2.0;
    assert!((p.density[k0] * df - ms * 2.0 / 3.0).abs() < 1e-12);
    assert!((p.density[k0 - 1] * df - ms / 6.0).abs() < 1e-12);
    assert!((p.density[k0 + 1] * df - ms / 6.0).abs() < 1e-12);
    let rest: f64 = p
        .density
        .iter()
        .enumerate()
        .filter(|(k, _)| k.abs_diff(k0) > 1)
        .map(|(_, v)| v)
        .sum();
    assert!(rest * df < 1e-20, "leakage {rest:e}");
}

#[test]
fn psd_into_reuses_the_buffer_and_matches_psd() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED + 4);
    let mut planned = Periodogram::new();
    let mut out = Vec::new();
    // Alternating lengths, as distance segments at varying speed produce, must each
    // use their own window and plan.
    for n in [400, 401, 399, 400, 401] {
        let x = uniform_noise(&mut rng, n, 1.0);
        planned
            .psd_into(&x, 2000.0, Detrend::Linear, &mut out)
            .unwrap();
        let fresh = periodogram(&x, 2000.0, Window::Hann, Detrend::Linear).unwrap();
        assert_eq!(out.len(), n / 2 + 1);
        for (a, b) in out.iter().zip(&fresh.density) {
            // Same code path on the same data: identical to rounding of the summation.
            assert!((a - b).abs() <= 1e-14 * b.abs().max(1e-30));
        }
    }
    let dbg = format!("{planned:?}");
    assert!(
        dbg.contains("399") && dbg.contains("400") && dbg.contains("401"),
        "{dbg}"
    );
}

#[test]
fn welch_rejects_unusable_input_with_the_values() {
    let x = vec![1.0; 100];
    assert_eq!(
        welch(&x, 1000.0, 101, 50, Detrend::Constant),
        Err(SignalError::SegmentLongerThanSignal {
            nperseg: 101,
            len: 100
        })
    );
    assert_eq!(
        welch(&x, 1000.0, 50, 50, Detrend::Constant),
        Err(SignalError::OverlapTooLarge {
            noverlap: 50,
            nperseg: 50
        })
    );
    assert_eq!(
        welch(&x, 1000.0, 0, 0, Detrend::Constant),
        Err(SignalError::ZeroSegmentSamples)
    );
    assert!(matches!(
        welch(&x, 0.0, 50, 25, Detrend::Constant),
        Err(SignalError::InvalidSampleRate { .. })
    ));
    assert!(matches!(
        welch(&x, f64::NAN, 50, 25, Detrend::Constant),
        Err(SignalError::InvalidSampleRate { .. })
    ));
    assert!(matches!(
        welch(&[], 1000.0, 50, 25, Detrend::Constant),
        Err(SignalError::EmptyInput { .. })
    ));
    let mut bad = x.clone();
    bad[37] = f64::INFINITY;
    let err = welch(&bad, 1000.0, 50, 25, Detrend::Constant).unwrap_err();
    assert!(matches!(err, SignalError::NonFinite { index: 37, .. }));
    assert!(err.to_string().contains("[37]"), "{err}");
    let mut out = vec![1.0];
    assert!(Periodogram::new()
        .psd_into(&bad, 1000.0, Detrend::None, &mut out)
        .is_err());
    assert!(out.is_empty(), "out is cleared on error");
}
