//! Random roughness profiles synthesised from a band spectrum, and sinusoidal corrugation.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;
use serde::Serialize;

use crate::band::{Band, R0_M};
use crate::error::SpectraError;
use crate::levels::psd_on_grid_from_band_levels;
use crate::profile::{Profile, MAX_SAMPLES};
use crate::spectrum::BandSpectrum;
use crate::tables::{cnossos_wheel, iso3095_2013_limit_extended, WheelClass};

/// Seed of [`SynthesisSpec::default`].
pub const DEFAULT_SEED: u64 = 0x3095_2013;

/// What to synthesise: a target band spectrum, an offset, the band range and the random draw.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SynthesisSpec {
    /// Target band levels, dB re 1 um. Bands between or beyond its entries are filled by
    /// [`BandSpectrum::interpolated_to`] (linear in dB against log wavelength, flat beyond
    /// the ends).
    pub target: BandSpectrum,
    /// Added to every target level, dB.
    pub offset_db: f64,
    /// Longest band to synthesise; `None` for the target's longest. Nothing is synthesised at
    /// longer wavelengths.
    pub longest_band: Option<Band>,
    /// Shortest band to synthesise; `None` for the target's shortest. Nothing is synthesised
    /// at shorter wavelengths.
    pub shortest_band: Option<Band>,
    /// Seed of the ChaCha8 generator. The draw for narrowband line j depends only on the seed
    /// and j, so changing the band range leaves the other lines' phases unchanged.
    pub seed: u64,
    /// False: deterministic amplitudes with uniform random phases, so every band level is
    /// reproduced exactly over the profile's period. True: complex Gaussian coefficients with
    /// the same expected power (realistic periodogram scatter; levels reproduced in
    /// expectation).
    pub gaussian: bool,
}

impl Default for SynthesisSpec {
    /// The extended ISO 3095:2013 limit ([`iso3095_2013_limit_extended`], 2 m to 0.8 mm), no
    /// offset, its whole band range, [`DEFAULT_SEED`], deterministic amplitudes.
    fn default() -> Self {
        SynthesisSpec::new(iso3095_2013_limit_extended())
    }
}

impl SynthesisSpec {
    /// A spec for `target` with the defaults for everything else.
    pub fn new(target: BandSpectrum) -> SynthesisSpec {
        SynthesisSpec {
            target,
            offset_db: 0.0,
            longest_band: None,
            shortest_band: None,
            seed: DEFAULT_SEED,
            gaussian: false,
        }
    }

    /// A spec for a CNOSSOS-EU wheel class (1 m to 0.8 mm) with the defaults for the rest.
    pub fn wheel(class: WheelClass) -> SynthesisSpec {
        SynthesisSpec::new(cnossos_wheel(class))
    }

    /// The band levels actually synthesised: the target interpolated onto every band from the
    /// longest to the shortest, plus the offset.
    ///
    /// # Errors
    /// [`SpectraError::Empty`] for an empty target, [`SpectraError::InvalidParameter`] for a
    /// non-finite offset or a shortest band longer than the longest, and as
    /// [`BandSpectrum::interpolated_to`].
    pub fn effective_spectrum(&self) -> Result<BandSpectrum, SpectraError> {
        if !self.offset_db.is_finite() {
            return Err(SpectraError::InvalidParameter {
                what: "offset_db",
                value: self.offset_db,
                allowed: "finite dB",
            });
        }
        let (Some(longest), Some(shortest)) = (
            self.longest_band.or(self.target.longest_band()),
            self.shortest_band.or(self.target.shortest_band()),
        ) else {
            return Err(SpectraError::Empty {
                what: "synthesis target",
            });
        };
        if shortest.index < longest.index {
            return Err(SpectraError::InvalidParameter {
                what: "shortest_band index",
                value: f64::from(shortest.index),
                allowed: "at least the longest_band index (a shorter or equal wavelength)",
            });
        }
        Ok(self
            .target
            .over_range(longest, shortest)?
            .offset(self.offset_db))
    }
}

/// A random roughness profile with the band spectrum of `spec`, periodic over `length_m`.
///
/// The profile is a sum of sinusoids on the lines `κ_j = j / L` cycles/m (L = `length_m`),
/// `r(x) = Σ_j A_j cos(2π κ_j x + φ_j)`, built by one inverse real FFT. The amplitudes come
/// from the one-sided PSD of [`psd_on_grid_from_band_levels`] on that grid:
/// `A_j = sqrt(2 S_j / L)`. The phases `φ_j` are uniform in [0, 2π) (or, with
/// `spec.gaussian`, the coefficients are complex Gaussian with `E A_j^2` the same).
///
/// - Samples: `n = ceil(length_m / dx_m)` at spacing `length_m / n` (at most `dx_m`), so the
///   period is exactly `length_m` and `periodic = true`: for a rail, ask for at least the
///   length to be simulated; for a wheel use [`synthesize_wheel`].
/// - Band levels: with deterministic amplitudes the full-period periodogram (rectangular
///   window) of the profile is exactly that PSD, so [`crate::band_levels`] over it returns
///   the target in every band that holds at least one whole line, i.e. bands wider than
///   about `2/L` (for L = 67 m everything from 2 m down; for a 3.46 m wheel circumference
///   the 0.5 m band and shorter). Longer bands are approximated by the few lines they hold.
/// - Outside the range: the line straddling each outer edge of the band range carries the
///   share of its width that lies inside, so a little energy (less than one line's worth)
///   appears in the band just beyond each end; nothing else lies outside the range.
/// - Zero mean: line 0 is empty and the sample mean is removed.
///
/// # Errors
/// - [`SpectraError::InvalidParameter`] for a length or spacing that is not finite and > 0,
///   or a spacing not below the length.
/// - [`SpectraError::SpacingTooCoarse`] if the shortest band reaches the Nyquist line, and
///   [`SpectraError::ProfileTooShort`] if the longest band reaches line 0 (its long edge
///   above twice the length).
/// - [`SpectraError::TooManySamples`] beyond 2^31 samples; and as
///   [`SynthesisSpec::effective_spectrum`].
pub fn synthesize(spec: &SynthesisSpec, length_m: f64, dx_m: f64) -> Result<Profile, SpectraError> {
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(SpectraError::InvalidParameter {
            what: "length_m",
            value: length_m,
            allowed: "finite and > 0 m",
        });
    }
    if !(dx_m.is_finite() && dx_m > 0.0 && dx_m < length_m) {
        return Err(SpectraError::InvalidParameter {
            what: "dx_m",
            value: dx_m,
            allowed: "finite, > 0 m and below the profile length",
        });
    }
    // The small slack keeps an exact multiple (67 m at 0.5 mm) from gaining a sample.
    let count = (length_m / dx_m - 1e-9).ceil();
    if count > MAX_SAMPLES as f64 {
        return Err(SpectraError::TooManySamples {
            samples: count,
            limit: MAX_SAMPLES,
        });
    }
    let n = (count as usize).max(2);
    let dx = length_m / n as f64;
    let dk = 1.0 / length_m;
    let target = spec.effective_spectrum()?;
    let (Some(longest), Some(shortest)) = (target.longest_band(), target.shortest_band()) else {
        return Err(SpectraError::Empty {
            what: "synthesis target",
        });
    };
    // Lines 0 ..= (n - 1) / 2 have no Nyquist partner; bin j covers [j - 1/2, j + 1/2] dk.
    let lines = n.div_ceil(2);
    let top = (lines as f64 - 0.5) * dk;
    if shortest.upper_wavenumber() > top {
        let max_dx = length_m / (2.0 * shortest.upper_wavenumber() * length_m + 2.0);
        return Err(SpectraError::SpacingTooCoarse {
            dx_m: dx,
            nominal_wavelength_m: shortest.nominal_wavelength_m(),
            short_edge_m: shortest.short_edge_wavelength_m(),
            max_dx_m: max_dx,
        });
    }
    if longest.lower_wavenumber() < 0.5 * dk {
        return Err(SpectraError::ProfileTooShort {
            length_m,
            nominal_wavelength_m: longest.nominal_wavelength_m(),
            long_edge_m: longest.long_edge_wavelength_m(),
            min_length_m: 0.5 * longest.long_edge_wavelength_m(),
        });
    }
    let psd = psd_on_grid_from_band_levels(&target, dk, lines)?;

    let mut planner = RealFftPlanner::<f64>::new();
    let inverse = planner.plan_fft_inverse(n);
    let mut spectrum = inverse.make_input_vec();
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    for j in 1..lines {
        // The unnormalised inverse FFT of a Hermitian spectrum with X_j = (A_j / 2) e^{iφ_j}
        // is Σ_j A_j cos(2π j k / n + φ_j).
        let half_amplitude = 0.5 * (2.0 * psd[j] * dk).sqrt();
        spectrum[j] = if spec.gaussian {
            let re: f64 = rng.sample(StandardNormal);
            let im: f64 = rng.sample(StandardNormal);
            Complex::new(re, im) * (half_amplitude * std::f64::consts::FRAC_1_SQRT_2)
        } else {
            let phase = std::f64::consts::TAU * rng.random::<f64>();
            Complex::from_polar(half_amplitude, phase)
        };
    }
    let mut values = inverse.make_output_vec();
    // Both buffers come from the plan and lines 0 and n/2 are zero (real), the two conditions
    // realfft checks, so this cannot fail.
    inverse
        .process(&mut spectrum, &mut values)
        .expect("buffers from the plan, real DC and Nyquist");
    let mean = values.iter().sum::<f64>() / n as f64;
    values.iter_mut().for_each(|v| *v -= mean);
    Ok(Profile {
        dx_m: dx,
        values_m: values,
        periodic: true,
    })
}

/// A random wheel roughness profile, exactly periodic over the circumference `π D`.
///
/// [`synthesize`] with `length_m = π diameter_m`; `periodic = true`, so
/// `profile.at(x) == profile.at(x + π D)`.
///
/// # Errors
/// [`SpectraError::InvalidParameter`] for a diameter that is not finite and > 0; otherwise as
/// [`synthesize`].
pub fn synthesize_wheel(
    spec: &SynthesisSpec,
    diameter_m: f64,
    dx_m: f64,
) -> Result<Profile, SpectraError> {
    if !(diameter_m.is_finite() && diameter_m > 0.0) {
        return Err(SpectraError::InvalidParameter {
            what: "diameter_m",
            value: diameter_m,
            allowed: "finite and > 0 m",
        });
    }
    synthesize(spec, std::f64::consts::PI * diameter_m, dx_m)
}

/// Amplitude in m of a sinusoid whose band level is `level_db` dB re 1 um (all its energy in
/// one band): `a = sqrt(2) r0 10^(L/20)` (domain.md 7).
pub fn amplitude_from_band_level(level_db: f64) -> f64 {
    std::f64::consts::SQRT_2 * R0_M * 10f64.powf(level_db / 20.0)
}

/// Band level in dB re 1 um of a sinusoid of amplitude `amplitude_m` m:
/// `L = 10 lg(a^2 / (2 r0^2))`.
pub fn band_level_from_amplitude(amplitude_m: f64) -> f64 {
    10.0 * (amplitude_m * amplitude_m / (2.0 * R0_M * R0_M)).log10()
}

/// Adds a sinusoidal corrugation `a cos(2π x / λ + φ)` to a profile (x in m, φ in rad) and
/// returns the wavelength λ used, m.
///
/// For a periodic profile the wavelength is snapped to `length / round(length / λ)` (at
/// least one cycle) so that a whole number of cycles fits the period and the profile stays
/// periodic and zero-mean; on a 3.456 m wheel, 40 mm becomes 40.18 mm (86 cycles). A
/// non-periodic profile uses λ as given.
///
/// # Errors
/// [`SpectraError::InvalidParameter`] for a wavelength that is not finite and > 0 or a
/// non-finite amplitude or phase; [`SpectraError::CorrugationBeyondNyquist`] if the
/// wavelength used is not above twice the sample spacing.
pub fn add_corrugation(
    profile: &mut Profile,
    wavelength_m: f64,
    amplitude_m: f64,
    phase_rad: f64,
) -> Result<f64, SpectraError> {
    if !(wavelength_m.is_finite() && wavelength_m > 0.0) {
        return Err(SpectraError::InvalidParameter {
            what: "wavelength_m",
            value: wavelength_m,
            allowed: "finite and > 0 m",
        });
    }
    if !amplitude_m.is_finite() {
        return Err(SpectraError::InvalidParameter {
            what: "amplitude_m",
            value: amplitude_m,
            allowed: "finite m",
        });
    }
    if !phase_rad.is_finite() {
        return Err(SpectraError::InvalidParameter {
            what: "phase_rad",
            value: phase_rad,
            allowed: "finite rad",
        });
    }
    let n = profile.values_m.len();
    if profile.periodic && n > 0 {
        let cycles = (profile.length_m() / wavelength_m).round().max(1.0);
        let used = profile.length_m() / cycles;
        if used <= 2.0 * profile.dx_m {
            return Err(SpectraError::CorrugationBeyondNyquist {
                wavelength_m: used,
                dx_m: profile.dx_m,
            });
        }
        // Integer phase steps keep the sum exactly periodic in the samples.
        let cycles = cycles as u128;
        for (i, v) in profile.values_m.iter_mut().enumerate() {
            let step = (i as u128 * cycles) % n as u128;
            *v += amplitude_m * (std::f64::consts::TAU * step as f64 / n as f64 + phase_rad).cos();
        }
        Ok(used)
    } else {
        if wavelength_m <= 2.0 * profile.dx_m {
            return Err(SpectraError::CorrugationBeyondNyquist {
                wavelength_m,
                dx_m: profile.dx_m,
            });
        }
        let dx = profile.dx_m;
        for (i, v) in profile.values_m.iter_mut().enumerate() {
            *v += amplitude_m
                * (std::f64::consts::TAU * i as f64 * dx / wavelength_m + phase_rad).cos();
        }
        Ok(wavelength_m)
    }
}
