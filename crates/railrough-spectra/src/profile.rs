//! Uniformly sampled roughness profiles with band-limited interpolation.

use std::sync::OnceLock;

use serde::Serialize;

use crate::error::SpectraError;

/// Half the interpolation kernel length in samples (the kernel spans 32 samples).
const HALF_TAPS: usize = 16;
const TAPS: usize = 2 * HALF_TAPS;
/// Fractional positions tabulated between two samples; weights in between are linear in the
/// table, which adds less than 1e-6 relative error.
const PHASES: usize = 512;
/// Kaiser window shape. With 32 taps this keeps the interpolation error of a sinusoid below
/// 1.3e-5 of its amplitude from DC up to 2.5 samples per wavelength (0.8 of Nyquist); chosen
/// by scanning beta (and 16, 24 or 32 taps) for the smallest worst-case error over that
/// range. 16 taps reached only 4 samples per wavelength at that accuracy, too few for a
/// profile synthesised up to the 0.8 mm band at 0.25 mm spacing.
const KAISER_BETA: f64 = 10.0;

/// A roughness profile sampled at uniform spacing: sample i is at position `i dx_m` m.
///
/// Values are roughness heights in m. A periodic profile repeats with period
/// `values_m.len() * dx_m` (the sample at that position is the first sample again); a wheel
/// profile is periodic over its circumference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profile {
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Roughness height at each sample, m.
    pub values_m: Vec<f64>,
    /// True if the profile repeats with period `values_m.len() * dx_m`.
    pub periodic: bool,
}

impl Profile {
    /// A checked profile.
    ///
    /// # Errors
    /// [`SpectraError::InvalidParameter`] if `dx_m` is not finite and > 0,
    /// [`SpectraError::Empty`] for no samples (or fewer than 2 for a non-periodic profile),
    /// [`SpectraError::InvalidValue`] for a value that is not finite.
    pub fn new(dx_m: f64, values_m: Vec<f64>, periodic: bool) -> Result<Profile, SpectraError> {
        if !(dx_m.is_finite() && dx_m > 0.0) {
            return Err(SpectraError::InvalidParameter {
                what: "dx_m",
                value: dx_m,
                allowed: "finite and > 0 m",
            });
        }
        let min_len = if periodic { 1 } else { 2 };
        if values_m.len() < min_len {
            return Err(SpectraError::Empty {
                what: "profile values (a non-periodic profile needs 2)",
            });
        }
        if let Some((index, &value)) = values_m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SpectraError::InvalidValue {
                what: "values_m",
                index,
                value,
                allowed: "finite",
            });
        }
        Ok(Profile {
            dx_m,
            values_m,
            periodic,
        })
    }

    /// A profile from `(position_m, roughness_m)` samples, e.g. a CSV file, that must be
    /// uniformly spaced (each step within 1e-6 of the mean step). Positions are shifted so
    /// that the first sample is at 0. For a periodic profile the period is `n` times the step:
    /// the last sample is one step before the first repeats.
    ///
    /// # Errors
    /// [`SpectraError::LengthMismatch`], [`SpectraError::NotIncreasing`],
    /// [`SpectraError::NonUniformSpacing`] (resample the data first), and as [`Profile::new`].
    pub fn from_positions(
        positions_m: &[f64],
        values_m: &[f64],
        periodic: bool,
    ) -> Result<Profile, SpectraError> {
        if positions_m.len() != values_m.len() {
            return Err(SpectraError::LengthMismatch {
                what: "positions_m and values_m",
                left: positions_m.len(),
                right: values_m.len(),
            });
        }
        if positions_m.len() < 2 {
            return Err(SpectraError::Empty {
                what: "profile samples (two are needed to fix the spacing)",
            });
        }
        if let Some((index, &value)) = positions_m.iter().enumerate().find(|(_, v)| !v.is_finite())
        {
            return Err(SpectraError::InvalidValue {
                what: "positions_m",
                index,
                value,
                allowed: "finite",
            });
        }
        if let Some(i) = positions_m.windows(2).position(|w| w[1] <= w[0]) {
            return Err(SpectraError::NotIncreasing {
                what: "positions_m",
                index: i + 1,
            });
        }
        let n = positions_m.len();
        let dx = (positions_m[n - 1] - positions_m[0]) / (n - 1) as f64;
        if let Some(i) = positions_m
            .windows(2)
            .position(|w| ((w[1] - w[0]) - dx).abs() > 1e-6 * dx)
        {
            return Err(SpectraError::NonUniformSpacing {
                index: i + 1,
                step_m: positions_m[i + 1] - positions_m[i],
                dx_m: dx,
            });
        }
        Profile::new(dx, values_m.to_vec(), periodic)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.values_m.len()
    }

    /// True if the profile has no samples.
    pub fn is_empty(&self) -> bool {
        self.values_m.is_empty()
    }

    /// Length in m: the period `n dx` for a periodic profile, the span `(n - 1) dx` from the
    /// first to the last sample otherwise.
    pub fn length_m(&self) -> f64 {
        let n = self.values_m.len() as f64;
        if self.periodic {
            n * self.dx_m
        } else {
            (n - 1.0).max(0.0) * self.dx_m
        }
    }

    /// Position of sample i, m.
    pub fn position_m(&self, i: usize) -> f64 {
        i as f64 * self.dx_m
    }

    /// Mean of the samples, m.
    pub fn mean_m(&self) -> f64 {
        self.values_m.iter().sum::<f64>() / self.values_m.len() as f64
    }

    /// Root mean square of the samples, m.
    pub fn rms_m(&self) -> f64 {
        (self.values_m.iter().map(|v| v * v).sum::<f64>() / self.values_m.len() as f64).sqrt()
    }

    /// Roughness at position `x_m` (m), by band-limited interpolation.
    ///
    /// The kernel is a Kaiser-windowed sinc over 32 samples (`beta` = 10), tabulated at 512
    /// fractional positions. It returns the samples themselves at sample positions (positions
    /// within rounding of a sample snap to it) and interpolates a sinusoid with an error below
    /// 1.3e-5 of its amplitude down to 2.5 samples per wavelength (3 mm at 0.5 mm spacing has
    /// 6; the 0.8 mm band's short edge at 0.25 mm spacing has 2.8), so the shortest bands
    /// survive.
    ///
    /// - Periodic profiles wrap: `at(x) == at(x + length_m())` for any x, negative included.
    /// - Non-periodic profiles clamp: positions before 0 or after [`Profile::length_m`] return
    ///   the end samples (use [`Profile::checked_at`] to detect that). Within 16 samples of an
    ///   end the kernel reads a mirror image of the profile, which is less accurate there.
    ///
    /// Returns NaN for a NaN position or an empty profile.
    pub fn at(&self, x_m: f64) -> f64 {
        let n = self.values_m.len();
        if n == 0 || x_m.is_nan() {
            return f64::NAN;
        }
        let mut s = x_m / self.dx_m;
        if self.periodic {
            s = s.rem_euclid(n as f64);
        } else {
            s = s.clamp(0.0, (n - 1) as f64);
        }
        // Positions within rounding of a sample (i dx / dx can miss i by an ulp) snap to it,
        // so the samples come back exactly; the snap is no larger than that rounding.
        let nearest = s.round();
        if (s - nearest).abs() <= 4.0 * f64::EPSILON * nearest.abs() {
            s = nearest;
        }
        let floor = s.floor();
        // s - floor(s) is exact, so frac < 1; rem_euclid can round up to the period itself,
        // which the modulo below maps back to sample 0.
        let frac = s - floor;
        let mut i0 = floor as usize;
        if self.periodic {
            i0 %= n;
        }
        if frac == 0.0 {
            return self.values_m[i0.min(n - 1)];
        }
        let weights = interpolation_weights(frac);
        let v = &self.values_m;
        let start = i0 as isize - (HALF_TAPS as isize - 1);
        if start >= 0 && (start as usize) + TAPS <= n {
            let s0 = start as usize;
            return weights
                .iter()
                .zip(&v[s0..s0 + TAPS])
                .map(|(w, x)| w * x)
                .sum();
        }
        weights
            .iter()
            .enumerate()
            .map(|(m, w)| w * v[self.wrap_index(start + m as isize)])
            .sum()
    }

    /// Like [`Profile::at`], but `None` for a non-periodic profile outside `[0, length_m()]`
    /// or for a NaN position.
    pub fn checked_at(&self, x_m: f64) -> Option<f64> {
        if x_m.is_nan() || self.values_m.is_empty() {
            return None;
        }
        if !self.periodic && !(0.0..=self.length_m()).contains(&x_m) {
            return None;
        }
        Some(self.at(x_m))
    }

    fn wrap_index(&self, i: isize) -> usize {
        let n = self.values_m.len() as isize;
        if self.periodic {
            return i.rem_euclid(n) as usize;
        }
        // Mirror about the end samples; repeat for profiles shorter than the kernel.
        let period = 2 * (n - 1);
        if period == 0 {
            return 0;
        }
        let r = i.rem_euclid(period);
        (if r < n { r } else { period - r }) as usize
    }

    /// The profile resampled by [`Profile::at`] at spacing close to `dx_m`.
    ///
    /// A periodic profile keeps its period: it gets `ceil(length / dx_m)` samples at spacing
    /// `length / n`. A non-periodic one gets `floor(length / dx_m) + 1` samples at exactly
    /// `dx_m` (the last may fall short of the end by less than one step). Upsampling keeps all
    /// wavelengths down to about 4 old samples; there is no anti-alias filter, so
    /// downsampling is only safe when the profile holds nothing shorter than 2 new samples.
    ///
    /// # Errors
    /// [`SpectraError::InvalidParameter`] for `dx_m` not finite and > 0,
    /// [`SpectraError::TooManySamples`] beyond 2^31 samples.
    pub fn resampled(&self, dx_m: f64) -> Result<Profile, SpectraError> {
        if !(dx_m.is_finite() && dx_m > 0.0) {
            return Err(SpectraError::InvalidParameter {
                what: "dx_m",
                value: dx_m,
                allowed: "finite and > 0 m",
            });
        }
        let length = self.length_m();
        let count = if self.periodic {
            (length / dx_m - 1e-9).ceil().max(1.0)
        } else {
            (length / dx_m + 1e-9).floor() + 1.0
        };
        if count > MAX_SAMPLES as f64 {
            return Err(SpectraError::TooManySamples {
                samples: count,
                limit: MAX_SAMPLES,
            });
        }
        let n = count as usize;
        let step = if self.periodic {
            length / n as f64
        } else {
            dx_m
        };
        let values = (0..n).map(|i| self.at(i as f64 * step)).collect();
        Profile::new(step, values, self.periodic)
    }
}

/// Largest profile this crate builds: 2^31 samples (16 GiB of f64).
pub(crate) const MAX_SAMPLES: usize = 1 << 31;

fn bessel_i0(x: f64) -> f64 {
    // Power series; for |x| <= 9 the terms fall below 1e-17 of the sum well before 60 terms.
    let q = 0.25 * x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..60 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

fn kernel_table() -> &'static [[f64; TAPS]] {
    static TABLE: OnceLock<Vec<[f64; TAPS]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let norm = bessel_i0(KAISER_BETA);
        (0..=PHASES)
            .map(|p| {
                let frac = p as f64 / PHASES as f64;
                let mut row = [0.0; TAPS];
                for (m, w) in row.iter_mut().enumerate() {
                    // Distance from the interpolation point to tap m, in samples.
                    let u = (m as f64 - (HALF_TAPS as f64 - 1.0)) - frac;
                    let sinc = if u == 0.0 {
                        1.0
                    } else if u.fract() == 0.0 {
                        // Exactly zero at the other samples, so the kernel interpolates.
                        0.0
                    } else {
                        (std::f64::consts::PI * u).sin() / (std::f64::consts::PI * u)
                    };
                    let r = u / HALF_TAPS as f64;
                    let window = if r.abs() >= 1.0 {
                        0.0
                    } else {
                        bessel_i0(KAISER_BETA * (1.0 - r * r).sqrt()) / norm
                    };
                    *w = sinc * window;
                }
                // Unit DC gain: a constant profile interpolates to itself exactly.
                let sum: f64 = row.iter().sum();
                row.iter_mut().for_each(|w| *w /= sum);
                row
            })
            .collect()
    })
}

fn interpolation_weights(frac: f64) -> [f64; TAPS] {
    let table = kernel_table();
    let p = frac * PHASES as f64;
    let p0 = (p.floor() as usize).min(PHASES - 1);
    let t = p - p0 as f64;
    let (a, b) = (&table[p0], &table[p0 + 1]);
    let mut w = [0.0; TAPS];
    for m in 0..TAPS {
        w[m] = a[m] + t * (b[m] - a[m]);
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    const RNG_SEED: u64 = 0x5eed_0004;

    fn sinusoid(
        n: usize,
        dx: f64,
        wavelength: f64,
        amplitude: f64,
        phase: f64,
        periodic: bool,
    ) -> Profile {
        let values = (0..n)
            .map(|i| amplitude * (2.0 * PI * i as f64 * dx / wavelength + phase).cos())
            .collect();
        Profile::new(dx, values, periodic).unwrap()
    }

    #[test]
    fn exact_at_samples() {
        let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED);
        let values: Vec<f64> = (0..1000).map(|_| rng.random::<f64>() - 0.5).collect();
        for periodic in [true, false] {
            let p = Profile::new(0.37e-3, values.clone(), periodic).unwrap();
            for (i, v) in values.iter().enumerate() {
                // i dx / dx may miss i by an ulp; at() snaps such positions to the sample, so the
                // value comes back bit for bit.
                assert_eq!(p.at(p.position_m(i)).to_bits(), v.to_bits(), "{i}");
            }
        }
    }

    #[test]
    fn accurate_on_3mm_sinusoid_at_half_mm() {
        // 3 mm wavelength at 0.5 mm spacing: 6 samples per wavelength. The kernel's worst-case
        // error there is 4.5e-6 of the amplitude (scan in the KAISER_BETA comment); allow 2e-5
        // (0.0002 dB).
        let (dx, wl, a) = (0.5e-3, 3.0e-3, 2.0e-6);
        let n = 6000; // 3 m: 1000 whole wavelengths, so the periodic profile is seamless.
        let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED + 1);
        for periodic in [true, false] {
            let p = sinusoid(n, dx, wl, a, 0.3, periodic);
            for _ in 0..20000 {
                // Non-periodic: stay 16 samples (8 mm) from the ends, where the mirror image is
                // read.
                let x = if periodic {
                    rng.random::<f64>() * 2.0 * p.length_m() - 0.5 * p.length_m()
                } else {
                    0.008 + rng.random::<f64>() * (p.length_m() - 0.016)
                };
                let exact = a * (2.0 * PI * x / wl + 0.3).cos();
                assert!(
                    (p.at(x) - exact).abs() < 2e-5 * a,
                    "x = {x}: {} vs {exact}",
                    p.at(x)
                );
            }
        }
    }

    #[test]
    fn periodic_profiles_wrap_and_plain_ones_clamp() {
        let p = sinusoid(1000, 1e-3, 0.05, 1.0, 0.0, true);
        let l = p.length_m();
        for x in [0.0, 1e-4, 0.3337, 0.9995, -0.25] {
            // Wrapping subtracts whole periods; the position changes by ~1e-16 m.
            assert!((p.at(x) - p.at(x + l)).abs() < 1e-12);
            assert!((p.at(x) - p.at(x - 3.0 * l)).abs() < 1e-12);
        }
        // Across the seam the interpolation reads samples from both ends; 50 samples per
        // wavelength, kernel error < 1e-5.
        let exact = (2.0 * PI * (l - 2.5e-4) / 0.05).cos();
        assert!((p.at(l - 2.5e-4) - exact).abs() < 2e-5);
        let q = Profile::new(1e-3, vec![1.0, 2.0, 3.0], false).unwrap();
        assert_eq!(q.at(-1.0).to_bits(), 1f64.to_bits());
        assert_eq!(q.at(10.0).to_bits(), 3f64.to_bits());
        assert_eq!(q.checked_at(10.0), None);
        assert!(q.checked_at(1e-3).is_some());
        assert!(q.at(f64::NAN).is_nan());
        // A constant interpolates to itself (unit DC gain) even across the mirrored ends.
        let c = Profile::new(1e-3, vec![2.5; 50], false).unwrap();
        assert!((c.at(0.0123) - 2.5).abs() < 1e-14);
    }

    #[test]
    fn resampling_keeps_short_wavelengths() {
        // A 4 mm sinusoid at 1 mm (4 samples per wavelength) resampled to 0.25 mm.
        let p = sinusoid(2000, 1e-3, 4e-3, 1.0, 0.1, true);
        let r = p.resampled(0.25e-3).unwrap();
        assert_eq!(r.len(), 8000);
        // Kernel error at 4 samples per wavelength: 7e-6; allow 2e-5.
        for (i, v) in r.values_m.iter().enumerate() {
            let exact = (2.0 * PI * i as f64 * r.dx_m / 4e-3 + 0.1).cos();
            assert!((v - exact).abs() < 2e-5);
        }
        assert!((r.length_m() - p.length_m()).abs() < 1e-12);
        let q = Profile::new(1e-3, vec![0.0; 11], false).unwrap();
        assert_eq!(q.resampled(3e-3).unwrap().len(), 4);
    }

    #[test]
    fn construction_checks() {
        assert!(Profile::new(0.0, vec![1.0], true).is_err());
        assert!(Profile::new(1e-3, vec![1.0], false).is_err());
        assert!(Profile::new(1e-3, vec![1.0, f64::NAN], false).is_err());
        let p = Profile::from_positions(&[10.0, 10.001, 10.002], &[1.0, 2.0, 3.0], false).unwrap();
        assert!((p.dx_m - 1e-3).abs() < 1e-12);
        assert!(matches!(
            Profile::from_positions(&[0.0, 1.0, 2.5], &[1.0, 2.0, 3.0], false),
            Err(SpectraError::NonUniformSpacing { index: 1, .. })
        ));
        assert!(matches!(
            Profile::from_positions(&[0.0, 1.0, 1.0], &[1.0, 2.0, 3.0], false),
            Err(SpectraError::NotIncreasing { index: 2, .. })
        ));
    }
}
