//! Wheel/rail separation by synchronous averaging over whole wheel revolutions
//! (paper Section 5; domain.md section 6).
//!
//! The ABA of a section is resampled onto a distance grid with an integer number M of
//! samples per wheel revolution (circumference C), and N whole revolutions are averaged into
//! the wheel-periodic component. That component is repeat-extended and subtracted from the
//! recording in the time domain to leave the rail component. Each component then goes
//! through Eq. (1) and the usual derivation (distance-aligned Hann segments, 30 x 4 m by
//! default). The energy (PSD) subtraction of the paper's alternative is given beside it.
//!
//! # The comb filter and its bias
//!
//! In the distance domain the average is a comb filter with gain
//! `|A(k)| = |sin(N pi k C) / (N sin(pi k C))|` at wavenumber k (cycles/m): 1 at the wheel
//! harmonics `j / C`, and on average `1/N` in power for content that is not periodic with
//! the wheel ([`comb_gain`], [`comb_band_rejection_db`]). Random rail roughness therefore
//! leaks into the wheel estimate with `1/N` of its energy (-12.55 dB for N = 18), and the
//! time-domain subtraction takes that share out of the rail:
//!
//! - E[rail estimate] = R (1 - 1/N), E[wheel estimate] = W + R / N,
//!   E[combined - wheel estimate] = R (1 - 1/N).
//!
//! With [`SeparateSettings::correct_leak`] (the default) the band levels are corrected: the
//! leak, estimated per band from the continuum of the rail estimate (a median, so that a
//! rail corrugation, which the comb rejects far better than 1/N, does not count), is moved
//! from the wheel back to the rail and added to the PSD-subtraction rail. Rail plus wheel
//! energy is unchanged. Where the correction would leave less than half of the wheel
//! estimate, the wheel is not measurable in that band; it is floored at half (an upper
//! bound) and flagged. The narrowband PSDs are always as derived, uncorrected.
//!
//! The energy (PSD) subtraction is done line by line on the narrowband PSDs, clamped at
//! zero (domain.md 6), and then banded. Where the wheel exceeds the rail by 20 dB or more its
//! variance grows (the paper's Section 5.1), and the clamping raises it slightly.
//!
//! A rail corrugation whose wavelength is close to C / j is not rejected: it passes the comb
//! almost fully and is taken for wheel roughness. The per-band [`CombRejection`] diagnostic
//! compares the averages over the first and the second half of the revolutions, which agree
//! for a periodic wheel and differ for a drifting near-harmonic corrugation, and flags such
//! bands ([`CombRejection::leak_warning`]).
//!
//! # The circumference
//!
//! A worn wheel is millimetres off its nominal pi D, and the recorded positions carry the
//! odometry's scale error; an 18-revolution average with C off by 0.05 mm already leaves the
//! shortest wheel wavelengths' residue in the rail. [`estimate_circumference`] maximises the
//! energy of the synchronous average of the spectrally whitened ABA over C (within +-0.5 % of
//! nominal by default), using the identity
//!
//! `mean square of the average = (1/N^2) [N R(0) + 2 sum_{d=1}^{N-1} (N - d) R(d C)]`,
//!
//! with R the autocorrelation of the distance-resampled ABA. The correlations near the N - 1
//! lags d C are computed once; each trial C then costs N - 1 band-limited interpolations, so
//! the search scans the whole range at a step of h / (2 N) (h the sample spacing; about 0.02
//! mm) and refines the best point by golden section. Whitening makes every wavenumber count
//! by its width rather than its power, so that a strong rail corrugation (periodic with every
//! multiple of its wavelength) cannot pass for a wheel. The estimate is used only when the
//! periodicity is clear (3 dB above the median over the range) and it gains something over
//! the nominal value.
//!
//! # Reference
//!
//! Paper Section 5; domain.md section 6; S. Braun, "The extraction of periodic waveforms by
//! time domain averaging", Acustica 32 (1975) 69-77; P. D. McFadden, "A revised model for
//! the extraction of periodic waveforms by time domain averaging", MSSP 1 (1987) 83-95.

use crate::error::DeriveError;
use crate::plan::{consecutive_spans, DeriveSettings, SectionPlan, SectionSpan, SkippedSection};
use crate::reason::SkipReason;
use crate::section::{
    check_recording, run_sections, section_bands, BadRange, BandLevel, Conversion, Deriver,
    Samples, SectionAverage,
};
use crate::wheel::{WheelBand, WheelSpectrum, WHEEL_SPECTRUM_KIND};
use railrough_dynamics::Model;
use railrough_signal::{interpolate_at, resample_to_grid, KERNEL_HALF_WIDTH};
use railrough_spectra::{band_mean_square, iso3095_2013_limit, mean_square_to_db, Band};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// How the separation is done.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeparateSettings {
    /// Whole wheel revolutions averaged, N (default 18, paper Section 5.1; at least 2).
    pub revolutions: usize,
    /// Nominal wheel circumference pi D, m.
    pub nominal_circumference_m: f64,
    /// Whether to estimate the circumference from the recording.
    pub estimate_circumference: bool,
    /// Search the circumference within +- this fraction of the nominal one (default 0.005,
    /// about +- 17 mm for a 1.1 m wheel; a worn wheel or an odometry scale error is a few
    /// millimetres off). At most 0.05.
    pub circumference_search: f64,
    /// Use the estimate only if it raises the energy of the average at least this factor
    /// over the nominal circumference (default 1.001, i.e. 0.1 %). A circumference error
    /// that costs 0.1 % of the periodic energy leaves wheel residue about 30 dB below the
    /// wheel in the rail component, so smaller gains are not worth a change.
    pub min_energy_gain: f64,
    /// Use the estimate only if the energy at it is at least this factor above the median
    /// over the search range (default 2, i.e. 3 dB): otherwise there is no clear wheel
    /// periodicity in the data (a smooth wheel) and the maximum is chance.
    pub min_peak_to_median: f64,
    /// Correct the band levels for the comb filter's 1/N leak of random rail roughness
    /// (see the module documentation; default true).
    pub correct_leak: bool,
}

impl SeparateSettings {
    /// Defaults for a wheel of diameter `d` metres.
    pub fn for_wheel_diameter(d: f64) -> Self {
        SeparateSettings {
            revolutions: 18,
            nominal_circumference_m: PI * d,
            estimate_circumference: true,
            circumference_search: 0.005,
            min_energy_gain: 1.001,
            min_peak_to_median: 2.0,
            correct_leak: true,
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), DeriveError> {
        let bad = |name, value, allowed| {
            Err(DeriveError::InvalidSetting {
                name,
                value,
                allowed,
            })
        };
        if self.revolutions < 2 {
            return bad(
                "revolutions",
                self.revolutions as f64,
                "must be at least 2 whole revolutions",
            );
        }
        if !(self.nominal_circumference_m.is_finite() && self.nominal_circumference_m > 0.0) {
            return bad(
                "nominal_circumference_m",
                self.nominal_circumference_m,
                "must be finite and > 0 m (pi x the wheel diameter)",
            );
        }
        if !(0.0..=0.05).contains(&self.circumference_search) {
            return bad(
                "circumference_search",
                self.circumference_search,
                "must be a fraction in [0, 0.05]",
            );
        }
        if !(self.min_energy_gain.is_finite() && self.min_energy_gain >= 1.0) {
            return bad(
                "min_energy_gain",
                self.min_energy_gain,
                "must be a finite factor >= 1",
            );
        }
        if !(self.min_peak_to_median.is_finite() && self.min_peak_to_median >= 1.0) {
            return bad(
                "min_peak_to_median",
                self.min_peak_to_median,
                "must be a finite factor >= 1",
            );
        }
        Ok(())
    }

    /// The longest circumference the section may need, m.
    fn max_circumference_m(&self) -> f64 {
        let search = if self.estimate_circumference {
            self.circumference_search
        } else {
            0.0
        };
        self.nominal_circumference_m * (1.0 + search)
    }
}

/// The circumference used, and how it was found.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct CircumferenceReport {
    /// pi D from the model file or the command line, m.
    pub nominal_m: f64,
    /// Estimated from the recording (maximum energy of the average), m; None if not
    /// estimated.
    pub estimated_m: Option<f64>,
    /// The circumference used for the average, m.
    pub used_m: f64,
    /// Whether `used_m` is the estimate.
    pub used_estimate: bool,
    /// Energy of the average at the estimate over that at the nominal value, dB.
    pub energy_gain_db: Option<f64>,
    /// Energy of the average at the estimate over its median in the search range, dB: how
    /// clearly the wheel's periodicity stands out.
    pub peak_to_median_db: Option<f64>,
    /// Why the estimate was or was not used.
    pub decision: String,
}

/// Comb-filter diagnostics of the synchronous average in one band.
///
/// `broadband_db` is theory. The `nonsync_*` fields come from the data: the scaled
/// difference of the averages over the first and the second half of the revolutions,
/// repeat-extended and derived like the wheel component. A periodic wheel cancels in it.
/// For random rail roughness its expected energy is exactly the rail's leak into the wheel
/// estimate (1/N of the rail), so `nonsync_minus_rail_db` sits near `broadband_db`. A rail
/// component that is periodic with a wavenumber `(j + e) / C` near a wheel harmonic j / C
/// drifts by `e` cycles per revolution and makes the halves differ: it shows with
/// `|A_{N/2}(e) sin(pi e N / 2)|^2` of its energy, while its leak into the average is
/// `|A_N(e)|^2`. So a warning marks a periodic rail component within about 1.5 / N cycles
/// per revolution of a harmonic (e = 0.02: 64 % of it leaked, the rail band is low; e =
/// 0.05: only 1.2 % leaked, the warning is cautious); one exactly on a harmonic (e = 0) is
/// invisible to any synchronous method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct CombRejection {
    /// Nominal centre wavelength, m.
    pub wavelength_m: f64,
    /// Band mean of |A(k)|^2, dB: the share of random roughness energy that passes into the
    /// wheel estimate; 10 lg(1/N) (-12.55 dB for N = 18) in all bands that span several
    /// harmonic spacings.
    pub broadband_db: f64,
    /// Wheel harmonics j / C inside the band. With none (the 1 m band of a 1.1 m wheel) the
    /// wheel has no roughness there, and its level is window leakage from the neighbours.
    pub harmonics: usize,
    /// Band level of the non-synchronous content (half-average difference), dB re 1 um.
    pub nonsync_db: f64,
    /// `nonsync_db` minus the rail band level, dB.
    pub nonsync_minus_rail_db: f64,
    /// `nonsync_db` minus the wheel band level, dB: how much of the wheel estimate may not
    /// be wheel.
    pub nonsync_minus_wheel_db: f64,
    /// `nonsync_minus_rail_db` above [`LEAK_WARNING_DB`]: a rail component close to a wheel
    /// harmonic may have been taken for wheel roughness, and the rail band may be low.
    pub leak_warning: bool,
}

/// A band is flagged when its non-synchronous content is within this many dB of the rail
/// band level. Random rail roughness gives 10 lg(1/N), -12.55 dB for N = 18, so a warning
/// needs a 6.5 dB excess, which chance gives a band with a single wheel harmonic (two
/// degrees of freedom) about 1 % of the time and wider bands practically never.
pub const LEAK_WARNING_DB: f64 = -6.0;

/// Band levels of one component.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ComponentBands {
    pub bands: Vec<BandLevel>,
    /// Bands whose level is a floor, by nominal wavelength, m: for the wheel, where the leak
    /// correction would leave less than [`WHEEL_FLOOR_SHARE`] of the raw estimate (an upper
    /// bound); for the PSD subtraction, where nothing was left ([`PSD_SUBTRACTION_FLOOR_DB`]
    /// below the combined).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub floored_m: Vec<f64>,
}

/// Narrowband roughness PSDs of a separated section, as derived (no leak correction), in
/// m^2/(cycle/m) on the wavenumber lines `j dk`, j = 1..
#[derive(Debug, Default, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SeparatedNarrowband {
    /// Line spacing, cycles/m (1 / segment length).
    pub dk_cpm: f64,
    /// Wavelength of each line, m (1 / (j dk)).
    pub wavelength_m: Vec<f64>,
    /// Rail (time-domain subtraction).
    pub rail: Vec<f64>,
    /// Wheel (repeat-extended synchronous average).
    pub wheel: Vec<f64>,
    /// Combined (no separation).
    pub combined: Vec<f64>,
    /// Combined minus wheel, clamped at 0.
    pub rail_psd_subtraction: Vec<f64>,
}

/// Separation result of one section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeparatedSection {
    pub index: usize,
    /// Start of the averaged revolutions and of the PSD section, m.
    pub start_m: f64,
    /// End of the averaged revolutions, start + N x C, m.
    pub end_m: f64,
    /// End of the PSD section (start + section length), m.
    pub psd_end_m: f64,
    /// Mean speed over the PSD section, m/s.
    pub speed_mps: f64,
    /// Revolutions averaged, N.
    pub revolutions: usize,
    /// Grid points per revolution, M.
    pub samples_per_revolution: usize,
    pub circumference: CircumferenceReport,
    /// Whether the band levels are corrected for the comb filter's 1/N leak.
    pub leak_corrected: bool,
    /// Rail roughness after time-domain subtraction of the wheel component.
    pub rail: ComponentBands,
    /// Wheel roughness from the repeat-extended synchronous average.
    pub wheel: ComponentBands,
    /// Combined roughness (no separation).
    pub combined: ComponentBands,
    /// Rail roughness by energy (PSD) subtraction of the wheel estimate from the combined.
    pub rail_psd_subtraction: ComponentBands,
    /// Comb-filter diagnostics, one per band.
    pub comb_rejection: Vec<CombRejection>,
    /// The narrowband PSDs behind the bands.
    pub narrowband: SeparatedNarrowband,
}

/// Length of track one separation section needs, m: N revolutions of the longest
/// circumference searched, and at least one PSD section.
pub fn separation_length_m(sep: &SeparateSettings, settings: &DeriveSettings) -> f64 {
    (sep.revolutions as f64 * sep.max_circumference_m()).max(settings.section_length_m())
}

/// Gain |A| of the N-revolution average for a component with `q` cycles per revolution
/// (q = k C for wavenumber k in cycles/m): `|sin(N pi q) / (N sin(pi q))|`, 1 at integer q.
pub fn comb_gain(q: f64, n: usize) -> f64 {
    let nf = n as f64;
    let s = (PI * q).sin();
    if s.abs() < 1e-12 {
        return 1.0;
    }
    ((nf * PI * q).sin() / (nf * s)).abs()
}

/// Band mean of |A(k)|^2 for circumference `c` m and `n` revolutions, dB, by numerical
/// integration over the band (the comb repeats every 1/C in k, and 64 points per period
/// resolve its N - 1 lobes for N up to about 30).
pub fn comb_band_rejection_db(band: Band, c: f64, n: usize) -> f64 {
    let (k0, k1) = (band.lower_wavenumber(), band.upper_wavenumber());
    let periods = ((k1 - k0) * c).max(1.0);
    let pts = (periods * 64.0 * (n as f64 / 18.0).max(1.0)).ceil() as usize + 1;
    let sum: f64 = (0..pts)
        .map(|i| {
            let k = k0 + (k1 - k0) * (i as f64 + 0.5) / pts as f64;
            comb_gain(k * c, n).powi(2)
        })
        .sum();
    10.0 * (sum / pts as f64).log10()
}

/// The synchronous average and the scaled difference of its two half-averages, both on M
/// points per revolution.
struct Average {
    mean: Vec<f64>,
    /// `(mean of the first n1 revolutions - mean of the last n2) sqrt(n1 n2) / N`: zero for
    /// a periodic signal, and for non-periodic random content of the same expected energy
    /// as its leak into `mean`.
    half_difference: Vec<f64>,
}

/// The synchronous average of `data` over `revolutions` revolutions of length `c` from
/// `start_m`, on `m` points per revolution.
fn synchronous_average(
    data: &Samples<'_>,
    start_m: f64,
    c: f64,
    revolutions: usize,
    m: usize,
) -> Result<Average, String> {
    let dx = c / m as f64;
    let grid: Vec<f64> = (0..revolutions * m)
        .map(|j| start_m + j as f64 * dx)
        .collect();
    let vals = resample_to_grid(data.position_m, data.accel_mps2, &grid)
        .map_err(|e| format!("cannot resample onto the revolution grid: {e}"))?;
    let n1 = revolutions / 2;
    let n2 = revolutions - n1;
    let mut first = vec![0.0; m];
    let mut second = vec![0.0; m];
    for (r, rev) in vals.chunks_exact(m).enumerate() {
        let acc = if r < n1 { &mut first } else { &mut second };
        for (a, v) in acc.iter_mut().zip(rev) {
            *a += v;
        }
    }
    let nf = revolutions as f64;
    let scale = (n1 as f64 * n2 as f64).sqrt() / nf;
    let mean = first
        .iter()
        .zip(&second)
        .map(|(a, b)| (a + b) / nf)
        .collect();
    let half_difference = first
        .iter()
        .zip(&second)
        .map(|(a, b)| (a / n1 as f64 - b / n2 as f64) * scale)
        .collect();
    Ok(Average {
        mean,
        half_difference,
    })
}

/// Mean sample spacing of the data, m.
fn mean_spacing(data: &Samples<'_>) -> f64 {
    let n = data.position_m.len();
    (data.position_m[n - 1] - data.position_m[0]) / (n - 1) as f64
}

/// Fewest samples per wheel revolution the circumference search and the synchronous
/// average work with (the whitening uses blocks of at least this many bins).
const MIN_SAMPLES_PER_REVOLUTION: usize = 16;

/// Grid points per revolution: the grid spacing matches the recording's mean sample spacing.
fn samples_per_revolution(data: &Samples<'_>, c: f64) -> usize {
    ((c / mean_spacing(data)).round() as usize).max(16)
}

/// The circumference search's result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CircumferenceEstimate {
    /// The circumference of maximum energy of the average, m.
    pub circumference_m: f64,
    /// Mean square of the average there, (m/s^2)^2.
    pub energy: f64,
    /// Mean square of the average at the nominal circumference, (m/s^2)^2.
    pub nominal_energy: f64,
    /// Median of the mean square over the scanned circumferences, (m/s^2)^2.
    pub median_energy: f64,
    /// Whether the maximum lies at the end of the search range (the true circumference may
    /// be outside it).
    pub at_range_end: bool,
}

/// Dot product with eight accumulators, so that the compiler can vectorise it.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// Whitened spectral magnitudes are clipped at this amplitude (9 times the continuum in
/// power): a wheel harmonic that stands above the continuum counts fully, but no single line
/// counts for more than a few bins' worth.
const WHITENING_CLIP: f64 = 3.0;

/// The signal `g` (spacing `h` m) with its spectrum divided by a smooth envelope of its
/// power, and the magnitudes clipped at [`WHITENING_CLIP`].
///
/// Without this the energy of the average is dominated by the strongest lines of the
/// spectrum, and a strong rail corrugation of wavelength lambda, which is periodic with
/// every multiple of lambda, makes a false maximum at the multiple j lambda nearest to the
/// nominal circumference (one lies within lambda / 2 of it, so inside +-0.5 % of a 3.46 m
/// wheel for any corrugation shorter than 35 mm). Whitened, each wavenumber counts by its
/// width and not its power: the corrugation is one line among thousands, and the wheel
/// makes every harmonic it dominates coherent.
///
/// The envelope is the median of |G|^2 over blocks of about four harmonic spacings (1 / C)
/// (the harmonics of a periodic wheel fill a small fraction of the bins, so the median
/// follows the continuum), interpolated linearly in dB between the block centres. The zero
/// padding to at least 1.25 n keeps the circular wrap-around of the whitening filter out of
/// the signal; wavenumbers above 0.8 of the Nyquist wavenumber (where the resampling
/// kernel attenuates) and the mean are removed.
fn whiten(g: &[f64], h: f64, c: f64) -> Vec<f64> {
    let n = g.len();
    let nfft = (n + n / 4).next_power_of_two();
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(nfft);
    let inv = planner.plan_fft_inverse(nfft);
    let mut buf = fwd.make_input_vec();
    buf[..n].copy_from_slice(g);
    let mut spec = fwd.make_output_vec();
    // The buffers come from the plan, so the lengths are right and this cannot fail.
    fwd.process(&mut buf, &mut spec)
        .expect("buffers from the plan");
    let bins = spec.len();
    let spacing = nfft as f64 * h / c;
    let block = ((4.0 * spacing).round() as usize).clamp(16, bins);
    let medians: Vec<(f64, f64)> = spec
        .chunks(block)
        .enumerate()
        .map(|(i, ch)| {
            let mut p: Vec<f64> = ch.iter().map(|z| z.norm_sqr()).collect();
            let mid = p.len() / 2;
            let (_, m, _) = p.select_nth_unstable_by(mid, f64::total_cmp);
            let centre = (i * block) as f64 + 0.5 * (ch.len() as f64 - 1.0);
            (centre, m.max(f64::MIN_POSITIVE).ln())
        })
        .collect();
    let top = (0.8 * (bins - 1) as f64) as usize;
    let mut b = 0;
    for (k, z) in spec.iter_mut().enumerate() {
        if k == 0 || k > top {
            *z = realfft::num_complex::Complex::new(0.0, 0.0);
            continue;
        }
        let kf = k as f64;
        while b + 1 < medians.len() && medians[b + 1].0 < kf {
            b += 1;
        }
        let ln_env = if kf <= medians[0].0 || b + 1 >= medians.len() {
            medians[b].1
        } else {
            let (x0, y0) = medians[b];
            let (x1, y1) = medians[b + 1];
            y0 + (y1 - y0) * (kf - x0) / (x1 - x0)
        };
        let w = *z / (0.5 * ln_env).exp();
        let a = w.norm();
        *z = if a > WHITENING_CLIP {
            w * (WHITENING_CLIP / a)
        } else {
            w
        };
    }
    // DC and (for even nfft) Nyquist are zero and real, as the inverse transform requires.
    inv.process(&mut spec, &mut buf)
        .expect("buffers from the plan, real DC and Nyquist");
    buf.truncate(n);
    buf
}

/// Mean square of the synchronous average as a function of the circumference, from the
/// autocorrelation of the ABA resampled onto a uniform distance grid.
struct EnergyCurve {
    /// Grid spacing, m.
    h: f64,
    revolutions: usize,
    /// R(0).
    r0: f64,
    /// For lag multiple d = 1..N-1: the first lag (grid steps) tabulated and R at the
    /// consecutive lags from there.
    lags: Vec<(usize, Vec<f64>)>,
}

impl EnergyCurve {
    fn new(
        data: &Samples<'_>,
        start_m: f64,
        revolutions: usize,
        c_lo: f64,
        c_hi: f64,
    ) -> Result<EnergyCurve, String> {
        let h = mean_spacing(data);
        // The search correlates whole revolutions sampled at the recording's spacing; a
        // revolution of fewer than MIN_SAMPLES_PER_REVOLUTION samples (a tiny wheel, or a
        // spacing stretched by a jump in position) resolves no wheel roughness.
        if !(h.is_finite() && h > 0.0 && c_lo / h >= MIN_SAMPLES_PER_REVOLUTION as f64) {
            return Err(format!(
                "a {c_lo:.4} m circumference spans {:.3} samples at the mean sample spacing \
                 of {h:.3e} m; the circumference search needs at least \
                 {MIN_SAMPLES_PER_REVOLUTION}",
                c_lo / h
            ));
        }
        let span = revolutions as f64 * c_hi;
        let ng = (span / h).floor() as usize + 1;
        let grid: Vec<f64> = (0..ng).map(|i| start_m + i as f64 * h).collect();
        let mut g = resample_to_grid(data.position_m, data.accel_mps2, &grid)
            .map_err(|e| format!("cannot resample for the circumference search: {e}"))?;
        let mean = g.iter().sum::<f64>() / ng as f64;
        g.iter_mut().for_each(|v| *v -= mean);
        let g = whiten(&g, h, 0.5 * (c_lo + c_hi));
        // Interpolating R at d C / h reads KERNEL_HALF_WIDTH lags on each side.
        let k = KERNEL_HALF_WIDTH + 1;
        let ranges: Vec<(usize, usize)> = (1..revolutions)
            .map(|d| {
                let lo = (d as f64 * c_lo / h).floor() as usize;
                let hi = (d as f64 * c_hi / h).ceil() as usize;
                (lo.saturating_sub(k), (hi + k).min(ng - 1))
            })
            .collect();
        let corr = |l: usize| dot(&g[..ng - l], &g[l..]) / (ng - l) as f64;
        let lags: Vec<(usize, Vec<f64>)> = ranges
            .par_iter()
            .map(|&(lo, hi)| (lo, (lo..=hi).into_par_iter().map(corr).collect()))
            .collect();
        Ok(EnergyCurve {
            h,
            revolutions,
            r0: corr(0),
            lags,
        })
    }

    /// The mean square of the average for each circumference in `cs` (m).
    fn energies(&self, cs: &[f64]) -> Vec<f64> {
        let nf = self.revolutions as f64;
        let mut e = vec![nf * self.r0; cs.len()];
        for (i, (lo, r)) in self.lags.iter().enumerate() {
            let d = (i + 1) as f64;
            let last = (r.len() - 1) as f64;
            let idx: Vec<f64> = cs
                .iter()
                .map(|c| (d * c / self.h - *lo as f64).clamp(0.0, last))
                .collect();
            // The indices are finite and inside the table, which is all interpolate_at
            // checks.
            let vals = interpolate_at(r, &idx).unwrap_or_else(|_| vec![0.0; cs.len()]);
            let w = 2.0 * (nf - d);
            for (ei, v) in e.iter_mut().zip(vals) {
                *ei += w * v;
            }
        }
        e.iter_mut().for_each(|v| *v /= nf * nf);
        e
    }

    fn energy(&self, c: f64) -> f64 {
        self.energies(&[c])[0]
    }
}

/// Estimates the circumference as the one that maximises the energy (mean square) of the
/// synchronous average of `sep.revolutions` revolutions from `start_m`, within
/// `+- sep.circumference_search` of the nominal one: a wrong circumference smears the wheel
/// pattern over the revolutions.
///
/// The whole range is scanned at a step of h / (2 N) (h the mean sample spacing), below a
/// quarter of the fastest oscillation of the energy curve (the lag (N - 1) C moves by one
/// shortest wavelength, two samples, when C moves by 2 h / (N - 1)); the best point is
/// refined by golden section to well below a micrometre.
///
/// `data` must cover `[start_m, start_m + N C (1 + search)]`. Returns `Err(reason)` when it
/// does not.
pub fn estimate_circumference(
    data: &Samples<'_>,
    start_m: f64,
    sep: &SeparateSettings,
) -> Result<CircumferenceEstimate, String> {
    let c0 = sep.nominal_circumference_m;
    let n = sep.revolutions;
    let (c_lo, c_hi) = (
        c0 * (1.0 - sep.circumference_search),
        c0 * (1.0 + sep.circumference_search),
    );
    let curve = EnergyCurve::new(data, start_m, n, c_lo, c_hi)?;
    let step = curve.h / (2.0 * n as f64);
    let count = ((c_hi - c_lo) / step).ceil().max(1.0) as usize;
    let cs: Vec<f64> = (0..=count)
        .map(|i| c_lo + (c_hi - c_lo) * i as f64 / count as f64)
        .collect();
    let es = curve.energies(&cs);
    let (ib, _) = es
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or("empty circumference scan")?;
    let mut sorted = es.clone();
    sorted.sort_by(f64::total_cmp);
    let median_energy = sorted[sorted.len() / 2];
    let at_range_end = ib == 0 || ib == count;

    let (mut a, mut b) = (cs[ib.saturating_sub(1)], cs[(ib + 1).min(count)]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let mut f1 = curve.energy(x1);
    let mut f2 = curve.energy(x2);
    // 40 golden-section steps shrink the bracket of two scan steps (~0.04 mm) by 0.618^40,
    // to 1e-10 m.
    for _ in 0..40 {
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = curve.energy(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = curve.energy(x2);
        }
    }
    let mut best = (0.5 * (a + b), curve.energy(0.5 * (a + b)));
    if es[ib] > best.1 {
        best = (cs[ib], es[ib]);
    }
    Ok(CircumferenceEstimate {
        circumference_m: best.0,
        energy: best.1,
        nominal_energy: curve.energy(c0),
        median_energy,
        at_range_end,
    })
}

/// The periodic signal `rev` (one revolution of length `c` from `start_m` on `rev.len()`
/// points) at every sample position, by band-limited periodic interpolation.
fn repeat_extend(
    data: &Samples<'_>,
    start_m: f64,
    c: f64,
    rev: &[f64],
) -> Result<Vec<f64>, String> {
    let m = rev.len();
    // Three periods side by side let the interpolation kernel wrap around.
    let mut ext = Vec::with_capacity(3 * m);
    for _ in 0..3 {
        ext.extend_from_slice(rev);
    }
    let idx: Vec<f64> = data
        .position_m
        .iter()
        .map(|&x| {
            let phase = ((x - start_m) / c).rem_euclid(1.0);
            m as f64 + phase * m as f64
        })
        .collect();
    interpolate_at(&ext, &idx).map_err(|e| format!("cannot repeat-extend the average: {e}"))
}

/// Band levels with the ISO 3095:2013 limit, from band mean squares (m^2).
fn component(ms: &[f64], bands: &[Band], floored_m: Vec<f64>) -> ComponentBands {
    let limit = iso3095_2013_limit();
    ComponentBands {
        bands: bands
            .iter()
            .zip(ms)
            .map(|(b, &m)| {
                let level = mean_square_to_db(m);
                let lim = limit.level_at(*b);
                BandLevel {
                    wavelength_m: b.nominal_wavelength_m(),
                    level_db: level,
                    limit_db: lim,
                    exceedance_db: lim.map(|l| level - l),
                }
            })
            .collect(),
        floored_m,
    }
}

/// The leak of the rail's random (continuous) roughness into the wheel estimate, band by
/// band, m^2: its continuum over `n - 1`, the continuum being the band-integrated median of
/// the rail component's PSD over the band and its two neighbours (one octave), but at most
/// the band's own energy.
///
/// The median keeps a rail corrugation out: the comb rejects a corrugation away from the
/// wheel harmonics far better than 1/N (|A| = 0.004 for the paper's 200 mm one), so counting
/// its energy would take a leak that is not there from the wheel. Over one octave the median
/// of a PSD falling like the ISO limit reads about 1 dB below the band's mean, which moves
/// the -12.3 dB leak by that dB, a few hundredths of a dB on the rail.
fn continuum_leak(
    rail_psd: &[f64],
    dk: f64,
    bands: &[Band],
    rail_ms: &[f64],
    n: usize,
) -> Vec<f64> {
    let step = 10f64.powf(0.1);
    bands
        .iter()
        .zip(rail_ms)
        .map(|(b, &ms)| {
            let (lo, hi) = (b.lower_wavenumber() / step, b.upper_wavenumber() * step);
            let j0 = ((lo / dk).ceil() as usize).max(1);
            let j1 = ((hi / dk).floor() as usize).min(rail_psd.len() - 1);
            let mut w: Vec<f64> = rail_psd
                .get(j0..=j1)
                .map(<[f64]>::to_vec)
                .unwrap_or_default();
            let cont = if w.is_empty() {
                ms
            } else {
                let mid = w.len() / 2;
                let (_, m, _) = w.select_nth_unstable_by(mid, f64::total_cmp);
                (*m * b.bandwidth()).min(ms)
            };
            cont / (n as f64 - 1.0)
        })
        .collect()
}

/// A band whose clamped energy subtraction leaves nothing (every line of the combined PSD at
/// or below the wheel's) gets this many dB below the combined level instead of minus
/// infinity, and is flagged. Deep (as [`crate::wheel::SUBTRACTION_FLOOR_DB`]) because a wheel can
/// exceed the rail by more than 20 dB (23 dB in the 31.5 mm band for CNOSSOS cast iron + 8 dB on
/// the ISO limit) and such a band must not be floored.
pub const PSD_SUBTRACTION_FLOOR_DB: f64 = 40.0;

/// Where the leak correction leaves less than this share of the raw wheel band energy, the
/// wheel is not measurable in that band (its estimate is mostly rail leak): the level is
/// floored at this share (-3 dB) and flagged, an upper bound of the wheel.
pub const WHEEL_FLOOR_SHARE: f64 = 0.5;

/// Separates wheel and rail roughness in one section.
///
/// `data` must cover `[span.start_m, span.start_m + separation_length_m)`; for full accuracy
/// it should reach some 16 samples beyond each end (the interpolation kernel's half-width),
/// otherwise the first and last few samples of the averaged stretch are less accurate.
/// `bad` lists unusable sample runs (indices relative to `data`); one inside the section
/// skips it, since every revolution is needed.
pub fn separate_section(
    deriver: &mut Deriver,
    span: &SectionSpan,
    data: &Samples<'_>,
    bad: &[BadRange],
    model: &Model,
    settings: &DeriveSettings,
    sep: &SeparateSettings,
) -> Result<SeparatedSection, SkippedSection> {
    let skip = |reason: SkipReason| span.skipped(reason);
    let failed = |reason: String| span.skipped(SkipReason::StepFailed(reason));
    sep.validate().map_err(|e| failed(e.to_string()))?;
    settings.validate().map_err(|e| failed(e.to_string()))?;
    if data.position_m.len() < 64 {
        return Err(skip(SkipReason::InsufficientData(
            "too few samples for synchronous averaging".into(),
        )));
    }
    let n = sep.revolutions;
    let need_end = span.start_m + separation_length_m(sep, settings);
    let (first, last) = (
        data.position_m[0],
        data.position_m[data.position_m.len() - 1],
    );
    if first > span.start_m || last < need_end - 1e-6 * settings.segment_length_m {
        return Err(skip(SkipReason::InsufficientData(format!(
            "the data cover {first:.3}-{last:.3} m but the separation needs \
             {:.3}-{need_end:.3} m ({n} revolutions)",
            span.start_m
        ))));
    }
    let i0 = data.position_m.partition_point(|&x| x < span.start_m);
    let i1 = data.position_m.partition_point(|&x| x <= need_end);
    if let Some(b) = bad.iter().find(|b| b.range.start < i1 && i0 < b.range.end) {
        // A hole in one revolution would bias the average of all of them.
        return Err(skip(SkipReason::InsufficientData(format!(
            "synchronous averaging needs uninterrupted data: {}",
            b.reason
        ))));
    }
    if let Some(j) = data.accel_mps2.iter().position(|a| !a.is_finite()) {
        return Err(skip(SkipReason::NonFinite(format!(
            "non-finite acceleration at sample {j}"
        ))));
    }

    let c0 = sep.nominal_circumference_m;
    let mut report = CircumferenceReport {
        nominal_m: c0,
        estimated_m: None,
        used_m: c0,
        used_estimate: false,
        energy_gain_db: None,
        peak_to_median_db: None,
        decision: "nominal: estimation disabled".into(),
    };
    if sep.estimate_circumference {
        let est = estimate_circumference(data, span.start_m, sep).map_err(failed)?;
        let gain = est.energy / est.nominal_energy;
        let peak = est.energy / est.median_energy;
        report.estimated_m = Some(est.circumference_m);
        report.energy_gain_db = Some(10.0 * gain.log10());
        report.peak_to_median_db = Some(10.0 * peak.log10());
        report.decision = if est.at_range_end {
            "nominal: the maximum lies at the end of the search range".into()
        } else if peak < sep.min_peak_to_median {
            format!(
                "nominal: no clear wheel periodicity (peak {:.2} dB above the median, \
                 {:.2} dB needed)",
                10.0 * peak.log10(),
                10.0 * sep.min_peak_to_median.log10()
            )
        } else if gain < sep.min_energy_gain {
            format!(
                "nominal: the estimate raises the energy by only {:.3} % ({:.3} % needed)",
                100.0 * (gain - 1.0),
                100.0 * (sep.min_energy_gain - 1.0)
            )
        } else {
            report.used_m = est.circumference_m;
            report.used_estimate = true;
            format!(
                "estimate: raises the energy by {:.2} dB",
                10.0 * gain.log10()
            )
        };
    }
    let c = report.used_m;
    let m = samples_per_revolution(data, c);
    let avg = synchronous_average(data, span.start_m, c, n, m).map_err(failed)?;
    let wheel = repeat_extend(data, span.start_m, c, &avg.mean).map_err(failed)?;
    let nonsync = repeat_extend(data, span.start_m, c, &avg.half_difference).map_err(failed)?;
    let rail: Vec<f64> = data
        .accel_mps2
        .iter()
        .zip(&wheel)
        .map(|(a, w)| a - w)
        .collect();

    let psd_span = SectionSpan {
        index: span.index,
        start_m: span.start_m,
        end_m: span.start_m + settings.section_length_m(),
    };
    let mut run = |accel: &[f64]| -> Result<SectionAverage, SkippedSection> {
        deriver
            .average(
                &psd_span,
                &data.with_accel(accel),
                &[],
                Conversion::Roughness(model),
                settings,
            )
            .map_err(skip)
    };
    let combined_avg = run(data.accel_mps2)?;
    let rail_avg = run(&rail)?;
    let wheel_avg = run(&wheel)?;
    let nonsync_avg = run(&nonsync)?;
    let dk = combined_avg.dk_cpm;
    let len = combined_avg
        .psd
        .len()
        .min(rail_avg.psd.len())
        .min(wheel_avg.psd.len())
        .min(nonsync_avg.psd.len());
    let bands = section_bands(
        len,
        dk,
        combined_avg.speed_mps,
        data.sample_rate_hz,
        settings,
    );
    if bands.is_empty() {
        return Err(skip(SkipReason::NoBandResolved(
            "no band is resolved at this speed and sample rate".into(),
        )));
    }
    let ms = |p: &[f64]| {
        band_mean_square(&p[..len], dk, &bands)
            .map_err(|e| failed(format!("band levels failed: {e}")))
    };
    let comb_ms = ms(&combined_avg.psd)?;
    let rail_raw = ms(&rail_avg.psd)?;
    let wheel_raw = ms(&wheel_avg.psd)?;
    let nonsync_ms = ms(&nonsync_avg.psd)?;

    let nf = n as f64;
    let leak_est = if sep.correct_leak {
        continuum_leak(&rail_avg.psd[..len], dk, &bands, &rail_raw, n)
    } else {
        vec![0.0; bands.len()]
    };
    // Rail and wheel exchange the leak, so their sum keeps the energy of the separation.
    let rail_ms: Vec<f64> = rail_raw.iter().zip(&leak_est).map(|(r, l)| r + l).collect();
    let mut wheel_floored = Vec::new();
    let wheel_ms: Vec<f64> = wheel_raw
        .iter()
        .zip(&leak_est)
        .zip(&bands)
        .map(|((&w, &l), b)| {
            if w - l < WHEEL_FLOOR_SHARE * w {
                wheel_floored.push(b.nominal_wavelength_m());
                WHEEL_FLOOR_SHARE * w
            } else {
                w - l
            }
        })
        .collect();
    // Energy subtraction line by line, clamped at zero (domain.md 6), then banded; plus the
    // leak that the wheel estimate took from the rail.
    let sub_psd: Vec<f64> = combined_avg.psd[..len]
        .iter()
        .zip(&wheel_avg.psd[..len])
        .map(|(c, w)| (c - w).max(0.0))
        .collect();
    let sub_floor = 10f64.powf(-PSD_SUBTRACTION_FLOOR_DB / 10.0);
    let mut sub_floored = Vec::new();
    let sub_ms: Vec<f64> = ms(&sub_psd)?
        .iter()
        .zip(&leak_est)
        .zip(comb_ms.iter().zip(&bands))
        .map(|((&s, &l), (&c, b))| {
            let v = s + l;
            if v <= c * sub_floor {
                sub_floored.push(b.nominal_wavelength_m());
                c * sub_floor
            } else {
                v
            }
        })
        .collect();
    let rail_c = component(&rail_ms, &bands, Vec::new());
    let wheel_c = component(&wheel_ms, &bands, wheel_floored);

    let comb_rejection = bands
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let nonsync_db = mean_square_to_db(nonsync_ms[i]);
            let minus_rail = nonsync_db - rail_c.bands[i].level_db;
            let first = (b.lower_wavenumber() * c).ceil();
            let last = (b.upper_wavenumber() * c).floor();
            CombRejection {
                wavelength_m: b.nominal_wavelength_m(),
                broadband_db: comb_band_rejection_db(*b, c, n),
                harmonics: (last - first + 1.0).max(0.0) as usize,
                nonsync_db,
                nonsync_minus_rail_db: minus_rail,
                nonsync_minus_wheel_db: nonsync_db - wheel_c.bands[i].level_db,
                leak_warning: minus_rail > LEAK_WARNING_DB,
            }
        })
        .collect();

    let line = |p: &[f64]| p[1..len].to_vec();
    let narrowband = SeparatedNarrowband {
        dk_cpm: dk,
        wavelength_m: (1..len).map(|j| 1.0 / (j as f64 * dk)).collect(),
        rail: line(&rail_avg.psd),
        wheel: line(&wheel_avg.psd),
        combined: line(&combined_avg.psd),
        rail_psd_subtraction: line(&sub_psd),
    };
    Ok(SeparatedSection {
        index: span.index,
        start_m: span.start_m,
        end_m: span.start_m + nf * c,
        psd_end_m: psd_span.end_m,
        speed_mps: combined_avg.speed_mps,
        revolutions: n,
        samples_per_revolution: m,
        circumference: report,
        leak_corrected: sep.correct_leak,
        rail: rail_c,
        wheel: wheel_c,
        combined: component(&comb_ms, &bands, Vec::new()),
        rail_psd_subtraction: component(&sub_ms, &bands, sub_floored),
        comb_rejection,
        narrowband,
    })
}

/// Everything separated from a recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Separation {
    pub settings: DeriveSettings,
    pub separate: SeparateSettings,
    /// Length of each section, m ([`separation_length_m`]).
    pub section_length_m: f64,
    pub sections: Vec<SeparatedSection>,
    /// Sections that could not be separated and the remainder at the end, with reasons.
    pub skipped: Vec<SkippedSection>,
}

/// Relative slack on positions: a section whose end lies within this fraction of a segment
/// length beyond the covered track still fits (rounding of accumulated positions).
const POSITION_SLACK: f64 = 1e-6;

/// Plans consecutive separation sections, each [`separation_length_m`] long, from `start_m`
/// (default: the first position) to the end of the covered track.
///
/// # Errors
/// [`DeriveError::InvalidSetting`] for invalid settings or a start outside the recording,
/// [`DeriveError::NoUsableSection`] when the recording is too short for one section.
pub fn plan_separation(
    first_position_m: f64,
    covered_end_m: f64,
    start_m: Option<f64>,
    sep: &SeparateSettings,
    settings: &DeriveSettings,
) -> Result<SectionPlan, DeriveError> {
    settings.validate()?;
    sep.validate()?;
    let start = start_m.unwrap_or(first_position_m);
    let len = separation_length_m(sep, settings);
    let slack = POSITION_SLACK * settings.segment_length_m;
    if !start.is_finite() || start < first_position_m - slack || start >= covered_end_m {
        return Err(DeriveError::InvalidSetting {
            name: "start",
            value: start,
            allowed: "must lie within the recording (at or after its first position)",
        });
    }
    let available = covered_end_m - start;
    let (sections, tail) = consecutive_spans(start, covered_end_m, len, slack)?;
    if sections.is_empty() {
        let search = if sep.estimate_circumference {
            format!(
                ", +{:.1} % for the circumference search",
                100.0 * sep.circumference_search
            )
        } else {
            String::new()
        };
        return Err(DeriveError::NoUsableSection {
            reason: format!(
                "the recording covers {available:.2} m of track from {start:.2} m, but one \
                 separation section needs {len:.2} m ({} revolutions of {:.4} m{search}, and at \
                 least {:.2} m for the spectra); use a longer recording or fewer revolutions",
                sep.revolutions,
                sep.nominal_circumference_m,
                settings.section_length_m()
            ),
        });
    }
    let remainder = tail.map(|(tail_start, tail)| SkippedSection {
        start_m: tail_start,
        end_m: covered_end_m,
        length_m: tail,
        reason: SkipReason::Remainder(format!(
            "remainder of {tail:.2} m is shorter than a separation section ({len:.2} m)"
        )),
    });
    Ok(SectionPlan {
        sections,
        remainder,
    })
}

/// The section without its narrowband PSDs unless `settings.keep_narrowband`: memory that
/// does not grow with the recording, as a long run keeps only the band levels of each
/// section (about 100 kB of narrowband PSDs less). Both drivers (whole recording and
/// streamed) apply it.
fn trim_narrowband(mut s: SeparatedSection, settings: &DeriveSettings) -> SeparatedSection {
    if !settings.keep_narrowband {
        s.narrowband = SeparatedNarrowband {
            dk_cpm: s.narrowband.dk_cpm,
            ..SeparatedNarrowband::default()
        };
    }
    s
}

/// Separates consecutive sections of an in-memory recording (in parallel);
/// `progress(done, total)` is called after each section.
///
/// # Errors
/// Invalid inputs or settings, a recording too short for one section, or no section that
/// could be separated ([`DeriveError::NoUsableSection`] with the reasons).
pub fn separate_recording(
    samples: &Samples<'_>,
    bad: &[BadRange],
    model: &Model,
    settings: &DeriveSettings,
    sep: &SeparateSettings,
    start_m: Option<f64>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Separation, DeriveError> {
    check_recording(samples)?;
    let plan = plan_separation(
        samples.position_m[0],
        samples.covered_end_m(),
        start_m,
        sep,
        settings,
    )?;
    let (sections, skipped) = run_sections(
        samples,
        bad,
        plan,
        SEPARATION_MARGIN_M,
        progress,
        |d, span, data, bad| {
            separate_section(d, span, data, bad, model, settings, sep)
                .map(|s| trim_narrowband(s, settings))
        },
    )?;
    Ok(Separation {
        settings: *settings,
        separate: *sep,
        section_length_m: separation_length_m(sep, settings),
        sections,
        skipped,
    })
}

/// The wheel spectrum to store (for `derive --wheel-spectrum`): the energy average of the
/// (leak-corrected) wheel band levels over `sections`, on the bands all of them share.
/// The circumference is the mean of those used, the speed the mean speed, and the span runs
/// from the first section's start to the last one's end. None for no sections.
pub fn wheel_spectrum(sections: &[SeparatedSection]) -> Option<WheelSpectrum> {
    let first = sections.first()?;
    let k = sections.len() as f64;
    let same = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-6;
    let bands = first
        .wheel
        .bands
        .iter()
        .filter_map(|b| {
            let levels: Vec<f64> = sections
                .iter()
                .filter_map(|s| {
                    s.wheel
                        .bands
                        .iter()
                        .find(|x| same(x.wavelength_m, b.wavelength_m))
                        .map(|x| x.level_db)
                })
                .collect();
            (levels.len() == sections.len()).then(|| WheelBand {
                wavelength_m: b.wavelength_m,
                level_db: 10.0
                    * (levels.iter().map(|l| 10f64.powf(l / 10.0)).sum::<f64>() / k).log10(),
            })
        })
        .collect();
    Some(WheelSpectrum {
        kind: WHEEL_SPECTRUM_KIND.into(),
        version: 1,
        circumference_m: sections.iter().map(|s| s.circumference.used_m).sum::<f64>() / k,
        start_m: first.start_m,
        end_m: sections.iter().map(|s| s.end_m).fold(f64::MIN, f64::max),
        speed_mps: sections.iter().map(|s| s.speed_mps).sum::<f64>() / k,
        bands,
    })
}

/// Samples handed to a separation section beyond each end, m: at least two interpolation
/// kernels (2 x 16 samples) for sample spacings up to 62 mm (e.g. 1 kHz at 60 m/s), so the
/// resampling is accurate at the section ends. Fixed, so that the streamed and the
/// whole-recording paths hand a section the same samples.
pub const SEPARATION_MARGIN_M: f64 = 2.0;

/// A streaming separation (the same result as [`separate_recording`]): feed chunks with
/// [`crate::stream::SectionStream::push`], then `finish`.
pub fn separate_stream(
    model: Model,
    settings: DeriveSettings,
    sep: SeparateSettings,
    start_m: Option<f64>,
    sample_rate_hz: f64,
) -> Result<crate::stream::SectionStream<'static, SeparatedSection>, DeriveError> {
    settings.validate()?;
    sep.validate()?;
    Ok(crate::stream::SectionStream::new(
        separation_length_m(&sep, &settings),
        SEPARATION_MARGIN_M,
        start_m,
        POSITION_SLACK * settings.segment_length_m,
        sample_rate_hz,
        Box::new(move |d, span, data, bad| {
            separate_section(d, span, data, bad, &model, &settings, &sep)
                .map(|s| trim_narrowband(s, &settings))
        }),
        Box::new(move |first, covered| plan_separation(first, covered, start_m, &sep, &settings)),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comb_gain_matches_domain_md_6_for_the_papers_corrugations() {
        // domain.md 6: q = C / lambda for the 40 mm and 200 mm corrugations on a 1.1 m wheel,
        // N = 18: |A| = 0.0161 and 0.0040 (printed to 3 significant digits, hence 5e-5).
        let c = PI * 1.1;
        assert!((c / 0.04 - 86.394).abs() < 1e-3);
        assert!((c / 0.2 - 17.279).abs() < 1e-3);
        assert!((comb_gain(c / 0.04, 18) - 0.0161).abs() < 5e-5);
        assert!((comb_gain(c / 0.2, 18) - 0.0040).abs() < 5e-5);
        // (With q rounded to the printed 86.394, N q moves by 0.004 cycles and |A| by 4 %:
        // the comb is steep between its nulls, so the exact q is used.)
        // Unit gain at the harmonics, nulls at j + 1/N (exact to rounding).
        assert!((comb_gain(86.0, 18) - 1.0).abs() < 1e-12);
        assert!(comb_gain(86.0 + 1.0 / 18.0, 18) < 1e-12);
    }

    #[test]
    fn comb_gain_is_the_mean_of_n_unit_phasors() {
        // Direct sum (1/N) |sum_n e^{i 2 pi q n}| against the closed form; 1e-12 is rounding.
        for &q in &[0.013, 0.37, 2.5, 17.279, 86.02] {
            for n in [2usize, 5, 18] {
                let (re, im) = (0..n).fold((0.0, 0.0), |(r, i), k| {
                    let p = 2.0 * PI * q * k as f64;
                    (r + p.cos(), i + p.sin())
                });
                let direct = (re * re + im * im).sqrt() / n as f64;
                assert!((direct - comb_gain(q, n)).abs() < 1e-12, "q {q} n {n}");
            }
        }
    }

    #[test]
    fn broadband_rejection_is_one_over_n() {
        // The mean of |A|^2 over a period is 1/N (domain.md 6): 10 lg(1/18) = -12.553 dB.
        // Bands from 0.2 m down hold 4 or more comb periods, where the partial period at
        // the band edges moves the mean by at most 1/(2 x periods) of its ripple; 0.1 dB
        // covers that.
        let c = PI * 1.1;
        let expected = 10.0 * (1.0f64 / 18.0).log10();
        for nominal in [0.2, 0.04, 0.004] {
            let b = Band::from_nominal_wavelength(nominal).unwrap();
            let r = comb_band_rejection_db(b, c, 18);
            assert!((r - expected).abs() < 0.1, "{nominal} m: {r} dB");
        }
    }

    #[test]
    fn settings_are_validated() {
        let ok = SeparateSettings::for_wheel_diameter(1.1);
        assert!(ok.validate().is_ok());
        for bad in [
            SeparateSettings {
                revolutions: 1,
                ..ok
            },
            SeparateSettings {
                nominal_circumference_m: f64::NAN,
                ..ok
            },
            SeparateSettings {
                circumference_search: 0.2,
                ..ok
            },
            SeparateSettings {
                min_energy_gain: 0.5,
                ..ok
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn separation_length_covers_the_search() {
        let s = SeparateSettings::for_wheel_diameter(1.1);
        let d = DeriveSettings::default();
        // 18 x pi x 1.1 x 1.005 = 62.51 m (1e-9 m is rounding).
        assert!((separation_length_m(&s, &d) - 18.0 * PI * 1.1 * 1.005).abs() < 1e-9);
        let fixed = SeparateSettings {
            estimate_circumference: false,
            ..s
        };
        assert!((separation_length_m(&fixed, &d) - 18.0 * PI * 1.1).abs() < 1e-9);
        // Fewer revolutions than the PSD section: the PSD section (62 m) rules.
        let few = SeparateSettings {
            revolutions: 4,
            ..s
        };
        assert!((separation_length_m(&few, &d) - 62.0).abs() < 1e-9);
    }
}
