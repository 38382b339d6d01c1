//! Wheel/rail separation by synchronous averaging over whole wheel revolutions
//! (paper Section 5; domain.md section 6).
//!
//! The ABA of a section is resampled onto a distance grid with an integer number M of
//! samples per wheel revolution (circumference C), N whole revolutions are averaged into the
//! wheel-periodic component, which is repeat-extended and subtracted from the recording in
//! the time domain to leave the rail component. Each component then goes through Eq. (1)
//! and the usual derivation. The energy (PSD) subtraction of the paper's alternative is
//! given beside it.

use crate::plan::{DeriveSettings, SectionSpan, SkippedSection};
use crate::section::{
    band_levels_with_limit, section_bands, BadRange, BandLevel, Conversion, Deriver, Samples,
    SectionAverage,
};
use railrough_dynamics::Model;
use railrough_signal::{interpolate_at, resample_to_grid};
use railrough_spectra::Band;
use serde::Serialize;

/// How the separation is done.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeparateSettings {
    /// Whole wheel revolutions averaged (default 18, paper Section 5.1).
    pub revolutions: usize,
    /// Nominal wheel circumference pi D, m.
    pub nominal_circumference_m: f64,
    /// Search the circumference in +- this fraction of the nominal one (default 0.5 %, about
    /// +- 17 mm for a 1.1 m wheel; a worn wheel is a few millimetres off).
    pub circumference_search: f64,
    /// Use the estimated circumference only if it raises the periodic energy by at least
    /// this factor over the nominal one (default 1.05, i.e. 0.2 dB): otherwise the nominal
    /// value is as good and is kept.
    pub min_energy_gain: f64,
    /// Whether to estimate the circumference at all.
    pub estimate_circumference: bool,
}

impl SeparateSettings {
    /// Defaults for a wheel of diameter `d` metres.
    pub fn for_wheel_diameter(d: f64) -> Self {
        SeparateSettings {
            revolutions: 18,
            nominal_circumference_m: std::f64::consts::PI * d,
            circumference_search: 0.005,
            min_energy_gain: 1.05,
            estimate_circumference: true,
        }
    }
}

/// The circumference used, and how it was found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CircumferenceReport {
    /// pi D from the model file or the command line, m.
    pub nominal_m: f64,
    /// Estimated from the recording (maximum periodic energy), m; None if not estimated.
    pub estimated_m: Option<f64>,
    /// The circumference used for the average, m.
    pub used_m: f64,
    /// Periodic energy at the estimate over that at the nominal value, dB.
    pub energy_gain_db: Option<f64>,
}

/// Comb-filter rejection of the synchronous average in one band: the band-mean of
/// |A(k)|^2 = |sin(N pi k C) / (N sin(pi k C))|^2, dB. Broadband (rail) content leaks into
/// the wheel estimate at about this level (-12.6 dB for N = 18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CombRejection {
    pub wavelength_m: f64,
    pub rejection_db: f64,
}

/// Band levels of one component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentBands {
    pub bands: Vec<BandLevel>,
}

/// Separation result of one section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeparatedSection {
    pub index: usize,
    pub start_m: f64,
    /// End of the averaged revolutions, m.
    pub end_m: f64,
    /// End of the PSD section (start + section length), m.
    pub psd_end_m: f64,
    pub speed_mps: f64,
    pub circumference: CircumferenceReport,
    /// Rail roughness after time-domain subtraction of the wheel component.
    pub rail: ComponentBands,
    /// Wheel roughness from the repeat-extended synchronous average.
    pub wheel: ComponentBands,
    /// Combined roughness (no separation).
    pub combined: ComponentBands,
    /// Rail roughness by energy (PSD) subtraction of the wheel PSD from the combined PSD.
    pub rail_psd_subtraction: ComponentBands,
    pub comb_rejection: Vec<CombRejection>,
    /// Narrowband wheel roughness PSD, m^2/(cycle/m), on j * dk (j = 1..), for storing.
    pub wheel_psd: Vec<f64>,
    /// Narrowband rail roughness PSD (time-domain subtraction), same grid.
    pub rail_psd: Vec<f64>,
    /// Narrowband combined roughness PSD, same grid.
    pub combined_psd: Vec<f64>,
    /// Grid spacing of the narrowband PSDs, cycles/m.
    pub dk_cpm: f64,
}

/// Length of track one separation section needs: N revolutions, and at least one PSD
/// section.
pub fn separation_length_m(sep: &SeparateSettings, settings: &DeriveSettings) -> f64 {
    (sep.revolutions as f64 * sep.nominal_circumference_m * (1.0 + sep.circumference_search))
        .max(settings.section_length_m())
}

/// The synchronous average of `accel` over `revolutions` revolutions of length `c` from
/// `start_m`, on `m` points per revolution. Returns None when the data do not cover them.
fn synchronous_average(
    data: &Samples<'_>,
    start_m: f64,
    c: f64,
    revolutions: usize,
    m: usize,
) -> Option<Vec<f64>> {
    let dx = c / m as f64;
    let grid: Vec<f64> = (0..revolutions * m)
        .map(|j| start_m + j as f64 * dx)
        .collect();
    if *grid.last()? > *data.position_m.last()? {
        return None;
    }
    let vals = resample_to_grid(data.position_m, data.accel_mps2, &grid).ok()?;
    let mut avg = vec![0.0; m];
    for rev in vals.chunks_exact(m) {
        for (a, v) in avg.iter_mut().zip(rev) {
            *a += v;
        }
    }
    let inv = 1.0 / revolutions as f64;
    avg.iter_mut().for_each(|a| *a *= inv);
    Some(avg)
}

fn mean_square(x: &[f64]) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64
}

/// Samples per revolution: the grid spacing matches the recording's mean sample spacing.
fn samples_per_revolution(data: &Samples<'_>, c: f64) -> usize {
    let n = data.position_m.len();
    let dx = (data.position_m[n - 1] - data.position_m[0]) / (n - 1) as f64;
    ((c / dx).round() as usize).max(16)
}

/// Estimates the circumference as the one that maximises the energy of the synchronous
/// average: a wrong circumference smears the wheel pattern over the N revolutions.
///
/// A grid search with a step well below the width of the energy peak (about the shortest
/// dominant wavelength / N) is refined by golden-section search.
pub fn estimate_circumference(
    data: &Samples<'_>,
    start_m: f64,
    sep: &SeparateSettings,
) -> Option<(f64, f64, f64)> {
    let c0 = sep.nominal_circumference_m;
    let energy = |c: f64| {
        let m = samples_per_revolution(data, c);
        synchronous_average(data, start_m, c, sep.revolutions, m).map(|a| mean_square(&a))
    };
    let e0 = energy(c0)?;
    // Step: 0.05 mm would be safe for 1 mm peaks; 0.1 mm keeps the search under a few
    // hundred evaluations for +-0.5 % while the refinement recovers the last digits.
    let step = 1e-4;
    let half = sep.circumference_search * c0;
    let n = (2.0 * half / step).ceil() as usize;
    let mut best = (c0, e0);
    for i in 0..=n {
        let c = c0 - half + i as f64 * step;
        if let Some(e) = energy(c) {
            if e > best.1 {
                best = (c, e);
            }
        }
    }
    // Golden-section refinement in [best - step, best + step].
    let (mut a, mut b) = (best.0 - step, best.0 + step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let mut f1 = energy(x1).unwrap_or(0.0);
    let mut f2 = energy(x2).unwrap_or(0.0);
    for _ in 0..30 {
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = energy(x1).unwrap_or(0.0);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = energy(x2).unwrap_or(0.0);
        }
    }
    let c = 0.5 * (a + b);
    let e = energy(c).unwrap_or(best.1).max(best.1);
    Some((c, e, e0))
}

/// The wheel component at every sample: the average, repeat-extended with band-limited
/// periodic interpolation.
fn wheel_component(data: &Samples<'_>, start_m: f64, c: f64, avg: &[f64]) -> Option<Vec<f64>> {
    let m = avg.len();
    // Three periods side by side let the interpolation kernel wrap around.
    let mut ext = Vec::with_capacity(3 * m);
    for _ in 0..3 {
        ext.extend_from_slice(avg);
    }
    let idx: Vec<f64> = data
        .position_m
        .iter()
        .map(|&x| {
            let phase = ((x - start_m) / c).rem_euclid(1.0);
            m as f64 + phase * m as f64
        })
        .collect();
    interpolate_at(&ext, &idx).ok()
}

/// Mean of |A(k)|^2 over a band by numerical integration (the comb oscillates with period
/// 1/C in k, so 64 points per period resolve it).
pub fn comb_rejection(band: Band, c: f64, n: usize) -> f64 {
    let (k0, k1) = (band.lower_wavenumber(), band.upper_wavenumber());
    let periods = ((k1 - k0) * c).max(1.0);
    let pts = (periods * 64.0).ceil() as usize + 1;
    let nf = n as f64;
    let mut sum = 0.0;
    for i in 0..pts {
        let k = k0 + (k1 - k0) * (i as f64 + 0.5) / pts as f64;
        let s = (std::f64::consts::PI * k * c).sin();
        let a2 = if s.abs() < 1e-12 {
            1.0
        } else {
            ((nf * std::f64::consts::PI * k * c).sin() / (nf * s)).powi(2)
        };
        sum += a2;
    }
    10.0 * (sum / pts as f64).log10()
}

/// Separates wheel and rail roughness in one section.
///
/// `data` must cover [span.start_m, span.start_m + separation_length_m).
pub fn separate_section(
    deriver: &mut Deriver,
    span: &SectionSpan,
    data: &Samples<'_>,
    bad: &[BadRange],
    model: &Model,
    settings: &DeriveSettings,
    sep: &SeparateSettings,
) -> Result<SeparatedSection, SkippedSection> {
    let skip = |reason: String| SkippedSection {
        start_m: span.start_m,
        end_m: span.end_m,
        length_m: span.end_m - span.start_m,
        reason,
    };
    if let Some(b) = bad.first() {
        // Synchronous averaging needs every revolution: a hole would bias the average.
        return Err(skip(format!(
            "synchronous averaging needs uninterrupted data: {}",
            b.reason
        )));
    }
    if data.position_m.len() < 64 {
        return Err(skip("too few samples for synchronous averaging".into()));
    }
    let c0 = sep.nominal_circumference_m;
    let mut report = CircumferenceReport {
        nominal_m: c0,
        estimated_m: None,
        used_m: c0,
        energy_gain_db: None,
    };
    if sep.estimate_circumference {
        if let Some((c, e, e0)) = estimate_circumference(data, span.start_m, sep) {
            report.estimated_m = Some(c);
            report.energy_gain_db = Some(10.0 * (e / e0).log10());
            if e >= sep.min_energy_gain * e0 {
                report.used_m = c;
            }
        }
    }
    let c = report.used_m;
    let m = samples_per_revolution(data, c);
    let avg = synchronous_average(data, span.start_m, c, sep.revolutions, m).ok_or_else(|| {
        skip(format!(
            "the data do not cover {} revolutions of {:.4} m",
            sep.revolutions, c
        ))
    })?;
    let wheel = wheel_component(data, span.start_m, c, &avg)
        .ok_or_else(|| skip("wheel component interpolation failed".into()))?;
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
    let comb = run(data.accel_mps2)?;
    let rail_avg = run(&rail)?;
    let wheel_avg = run(&wheel)?;
    let dk = comb.dk_cpm;
    let n = comb
        .psd
        .len()
        .min(rail_avg.psd.len())
        .min(wheel_avg.psd.len());
    let bands = section_bands(n, dk, comb.speed_mps, data.sample_rate_hz, settings);
    let sub: Vec<f64> = (0..n)
        .map(|j| (comb.psd[j] - wheel_avg.psd[j]).max(0.0))
        .collect();
    let lv = |p: &[f64]| ComponentBands {
        bands: band_levels_with_limit(&p[..n], dk, &bands),
    };
    Ok(SeparatedSection {
        index: span.index,
        start_m: span.start_m,
        end_m: span.start_m + sep.revolutions as f64 * c,
        psd_end_m: psd_span.end_m,
        speed_mps: comb.speed_mps,
        circumference: report,
        rail: lv(&rail_avg.psd),
        wheel: lv(&wheel_avg.psd),
        combined: lv(&comb.psd),
        rail_psd_subtraction: lv(&sub),
        comb_rejection: bands
            .iter()
            .map(|b| CombRejection {
                wavelength_m: b.nominal_wavelength_m(),
                rejection_db: comb_rejection(*b, c, sep.revolutions),
            })
            .collect(),
        wheel_psd: wheel_avg.psd[1..n].to_vec(),
        rail_psd: rail_avg.psd[1..n].to_vec(),
        combined_psd: comb.psd[1..n].to_vec(),
        dk_cpm: dk,
    })
}
