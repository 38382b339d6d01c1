//! The shape-corrected 1/|H|^2 of [`crate::section::shape_corrected_inverse_h2`] without a
//! transcendental function per line and kernel point.
//!
//! Line k's correction is C_k = sum_i K_i r_i^a / sum_i K_i |H_i|^2 r_i^a with
//! r_i = max(|k + u_i|, k/2) / k and a the local log-slope at the line. Writing
//! r^a = exp(a L), L = ln r, and expanding in powers of a,
//!
//! sum_i K_i g_i r_i^a = sum_m a^m (sum_i K_i g_i L_i^m / m!),
//!
//! the moments in brackets depend on the segment length and line spacing (through |H|^2 on
//! the kernel's grid) but not on the slopes. They are tabulated once per such class and
//! kept across sections; a section's conversion is then two short polynomials in a per line.
//!
//! The series is used from line [`SERIES_FROM_LINE`] on: there |u_i| <= 8 bins gives
//! |L| <= ln(1 + 8/64) < 0.118 and, with the slope clamped to [-5, 1], |a L| < 0.59, so the
//! [`TERMS`] terms leave a remainder below 0.59^16 / 16! < 2e-17 of the sum (every term of
//! exp(a L) is bounded by its magnitude, so there is no cancellation to amplify rounding).
//! The lines below are few (63 per segment) and evaluated directly, as the reference does.

use crate::section::{KERNEL_HALF_BINS, KERNEL_STEPS};
use railrough_dynamics::Model;
use std::sync::{Arc, Mutex};

/// What the moments of a segment class depend on: the model, the power table |H|^2 is
/// looked up in (by its top frequency, Hz; `None`: evaluated directly), the segment length
/// in samples and the line spacing (Hz, as bits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MomentKey {
    pub(crate) model: Model,
    pub(crate) table_top_bits: Option<u64>,
    pub(crate) n: usize,
    pub(crate) df_bits: u64,
}

/// Segment classes whose moments are kept (about 0.6 MB each for 4 m segments at 25.6 kHz
/// and 20 m/s); the oldest goes first, so memory stays bounded whatever the speeds.
const MAX_CLASSES: usize = 16;

/// Moments shared by every [`crate::Deriver`] of the process: sections derived in parallel,
/// each with its own deriver, tabulate a segment class once.
static SHARED: Mutex<Vec<(MomentKey, Arc<KernelMoments>)>> = Mutex::new(Vec::new());

/// The moments of `key`, built with `build` when no deriver has built them yet.
pub(crate) fn shared_moments(
    key: MomentKey,
    build: impl FnOnce() -> KernelMoments,
) -> Arc<KernelMoments> {
    let found = SHARED.lock().ok().and_then(|c| {
        c.iter()
            .find(|(k, _)| *k == key)
            .map(|(_, m)| Arc::clone(m))
    });
    if let Some(m) = found {
        return m;
    }
    // Built outside the lock; two threads may build the same class once each (the same
    // values), and the second is not stored twice.
    let built = Arc::new(build());
    if let Ok(mut c) = SHARED.lock() {
        if !c.iter().any(|(k, _)| *k == key) {
            if c.len() >= MAX_CLASSES {
                c.remove(0);
            }
            c.push((key, Arc::clone(&built)));
        }
    }
    built
}

/// First line converted by the series; lower lines are evaluated directly.
pub(crate) const SERIES_FROM_LINE: usize = 64;

/// Terms of the series in the slope (powers 0..TERMS).
pub(crate) const TERMS: usize = 16;

/// |H|^2 on the kernel's quarter-bin grid and the moments of one segment length and line
/// spacing.
pub(crate) struct KernelMoments {
    /// |H|^2 ((m/s^2)/m)^2 at quarter-bin steps from -[`KERNEL_HALF_BINS`] bins to n/2 +
    /// [`KERNEL_HALF_BINS`] bins (0 at DC).
    pub(crate) grid: Vec<f64>,
    /// Per line k >= [`SERIES_FROM_LINE`]: sum_i K_i L_i^m / m!, m = 0..TERMS.
    num: Vec<[f64; TERMS]>,
    /// Per line k >= [`SERIES_FROM_LINE`]: sum_i K_i |H_i|^2 L_i^m / m!.
    den: Vec<[f64; TERMS]>,
}

/// |H|^2 on the kernel's quarter-bin grid for segments of `n` samples at line spacing `df`
/// Hz (`h2`: Hz -> ((m/s^2)/m)^2), from -8 bins to n/2 + 8 bins, 0 at DC.
pub(crate) fn kernel_grid(h2: &dyn Fn(f64) -> f64, n: usize, df: f64) -> Vec<f64> {
    let steps = KERNEL_STEPS as i64;
    let half = (KERNEL_HALF_BINS * KERNEL_STEPS) as i64;
    let lo = -half;
    let hi = (n / 2) as i64 * steps + half;
    (lo..=hi)
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                h2(i as f64 / steps as f64 * df)
            }
        })
        .collect()
}

/// Line `k`'s shape-corrected 1/|H|^2 evaluated directly (an exp and a log per kernel
/// point), for slope `a`: the reference definition.
#[inline]
pub(crate) fn direct_line(k: usize, a: f64, kernel: &[(f64, f64)], grid: &[f64]) -> f64 {
    let kf = k as f64;
    let base = k * KERNEL_STEPS;
    let (mut num, mut den) = (0.0, 0.0);
    for (i, (u, wt)) in kernel.iter().enumerate() {
        let r = ((kf + u).abs().max(0.5 * kf)) / kf;
        let sh = wt * (a * r.ln()).exp();
        num += sh;
        den += sh * grid[base + i];
    }
    num / den
}

impl KernelMoments {
    /// The moments for segments of `n` samples; `kernel` is [`crate::section::hann_power_kernel`]
    /// of `n`, `grid` from [`kernel_grid`].
    pub(crate) fn new(n: usize, kernel: &[(f64, f64)], grid: Vec<f64>) -> KernelMoments {
        let lines = (n / 2 + 1).saturating_sub(SERIES_FROM_LINE);
        let mut num = Vec::with_capacity(lines);
        let mut den = Vec::with_capacity(lines);
        for k in SERIES_FROM_LINE..=n / 2 {
            let kf = k as f64;
            let base = k * KERNEL_STEPS;
            let mut nm = [0.0; TERMS];
            let mut dm = [0.0; TERMS];
            for (i, (u, wt)) in kernel.iter().enumerate() {
                // k + u >= 56 > k / 2 here, so r = 1 + u / k.
                let l = (u / kf).ln_1p();
                let g = grid[base + i];
                let mut p = *wt;
                for m in 0..TERMS {
                    nm[m] += p;
                    dm[m] += p * g;
                    p *= l / (m + 1) as f64;
                }
            }
            num.push(nm);
            den.push(dm);
        }
        KernelMoments { grid, num, den }
    }

    /// Line `k`'s shape-corrected 1/|H|^2 for slope `a` (k >= 1).
    #[inline]
    pub(crate) fn line(&self, k: usize, a: f64, kernel: &[(f64, f64)]) -> f64 {
        if k < SERIES_FROM_LINE {
            return direct_line(k, a, kernel, &self.grid);
        }
        let j = k - SERIES_FROM_LINE;
        let (nm, dm) = (&self.num[j], &self.den[j]);
        let (mut num, mut den) = (0.0, 0.0);
        for m in (0..TERMS).rev() {
            num = num * a + nm[m];
            den = den * a + dm[m];
        }
        num / den
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::section::hann_power_kernel;

    #[test]
    fn series_matches_the_direct_evaluation() {
        // A steep, curved |H|^2 (a resonance near line 300) and every slope the clamp
        // allows: the series agrees with the exp/log evaluation to 1e-13 relative (the
        // truncation is < 2e-17; the rest is rounding of two sums of 65 terms).
        let n = 2048;
        let df = 2.5;
        let h2 = |f: f64| {
            let x = f / 750.0;
            x.powi(4) / ((1.0 - x * x).powi(2) + 0.01 * x * x) + 1e-3
        };
        let kernel = hann_power_kernel(n);
        let moments = KernelMoments::new(n, &kernel, kernel_grid(&h2, n, df));
        let mut worst: f64 = 0.0;
        for k in 1..=n / 2 {
            for a in [-5.0, -3.7, -2.0, -0.5, 0.0, 0.3, 1.0] {
                let want = direct_line(k, a, &kernel, &moments.grid);
                let got = moments.line(k, a, &kernel);
                worst = worst.max((got / want - 1.0).abs());
            }
        }
        assert!(worst < 1e-13, "worst relative difference {worst:e}");
        // Below the series the lines are the direct ones, bit for bit.
        for k in 1..SERIES_FROM_LINE {
            assert_eq!(
                moments.line(k, -2.5, &kernel).to_bits(),
                direct_line(k, -2.5, &kernel, &moments.grid).to_bits()
            );
        }
    }

    #[test]
    fn short_segments_have_no_series_lines() {
        let n = 100;
        let kernel = hann_power_kernel(n);
        let moments = KernelMoments::new(n, &kernel, kernel_grid(&|f| f * f + 1.0, n, 1.0));
        assert!(moments.num.is_empty() && moments.den.is_empty());
        let v = moments.line(50, -2.0, &kernel);
        assert!(v.is_finite() && v > 0.0);
    }
}
