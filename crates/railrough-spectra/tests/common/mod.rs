//! Slow, obvious references shared by the integration tests: direct DFT periodograms.

#![allow(dead_code)]

use std::f64::consts::TAU;

/// Twiddle tables cos(2π m / n), sin(2π m / n) for m = 0..n.
pub struct Twiddles {
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl Twiddles {
    pub fn new(n: usize) -> Twiddles {
        let cos = (0..n).map(|m| (TAU * m as f64 / n as f64).cos()).collect();
        let sin = (0..n).map(|m| (TAU * m as f64 / n as f64).sin()).collect();
        Twiddles { cos, sin }
    }

    /// |Σ_k x_k e^{-2πi j k / n}|^2 by direct summation.
    pub fn power(&self, x: &[f64], j: usize) -> f64 {
        let n = x.len();
        let (mut re, mut im) = (0.0, 0.0);
        let mut idx = 0usize;
        for &v in x {
            re += v * self.cos[idx];
            im -= v * self.sin[idx];
            idx += j;
            if idx >= n {
                idx %= n;
            }
        }
        re * re + im * im
    }

    /// The DFT coefficient itself, (re, im).
    pub fn coefficient(&self, x: &[f64], j: usize) -> (f64, f64) {
        let n = x.len();
        let (mut re, mut im) = (0.0, 0.0);
        let mut idx = 0usize;
        for &v in x {
            re += v * self.cos[idx];
            im -= v * self.sin[idx];
            idx = (idx + j) % n;
        }
        (re, im)
    }
}

/// One-sided PSD, m^2/(cycle/m), of a profile over its whole period (rectangular window) on
/// lines j = 0..=jmax, dk = 1/length: S_j = 2 |X_j|^2 / (n^2 dk) for 0 < j < n/2.
pub fn full_period_psd(values: &[f64], length_m: f64, jmax: usize) -> Vec<f64> {
    let n = values.len();
    let tw = Twiddles::new(n);
    let dk = 1.0 / length_m;
    (0..=jmax)
        .map(|j| {
            let scale = if j == 0 { 1.0 } else { 2.0 };
            scale * tw.power(values, j) / (n as f64 * n as f64 * dk)
        })
        .collect()
}
