//! Sleeper passing: the lines at wavenumbers n / d that a static wheel load on a rail on
//! discrete supports (spacing d) puts into the axle-box acceleration.
//!
//! The rail is stiffer over a sleeper than between two, so under a static load the wheel
//! rides a periodic dip of period d: the acceleration carries lines at the sleeper-passing
//! frequency v / d and its harmonics. Eq. (1) turns them into roughness at d, d/2, d/3, ...
//! that is not on the rail. The lines are locked to position: whatever the speed of a
//! segment, line n sits at wavenumber n / d, and its phase is that of the sleepers.
//!
//! Per section, each harmonic's complex amplitude is estimated by projecting the
//! acceleration, Hann-weighted over the whole section, onto exp(-2 pi i n x / d) (with a
//! linear drift of the amplitude along the section, for a slowly changing speed). The
//! section is some 100 bays long, so the projection's bandwidth is 1.5 / (section length),
//! a fifteenth of a 4 m segment's Hann bandwidth (1.5 / 4 m): the line stands out against
//! the roughness response far better than in the averaged narrowband spectrum, where it
//! shares its +-2 Hann bins with the roughness. The background for harmonic n is the same
//! projection 4, 6 and 8 section resolution bins either side of the line. A harmonic whose power exceeds that background by
//! [`DETECTION_RATIO`] is a line; detected lines are subtracted from the acceleration
//! before the section is derived again, and every band whose level the subtraction changes
//! by at least [`FLAG_THRESHOLD_DB`] is flagged with the change.
//!
//! The projection assumes positions accurate to a small fraction of d / n over the section
//! (exact in simulated recordings; odometry drift of 0.1 % moves the phase by 6 cm over a
//! 62 m section, a tenth of a bay).

use crate::section::{BadRange, Samples};
use num_complex::Complex64;
use serde::Serialize;

/// A harmonic is a line when its projected power exceeds the local background by this
/// ratio (6 dB). The background is the mean of 6 projections beside the line
/// ([`BACKGROUND_OFFSETS`]), each exponentially distributed without a line, so the
/// false-alarm probability per harmonic is (1 + 4/6)^-6 = 4.6 %. A false alarm subtracts
/// only the roughness response in the projection's bandwidth (1.5 / section length): at
/// most a few tenths of a dB in the longest bands, where it is flagged, and below the flag
/// threshold from the 0.2 m band down. The threshold is low because a missed line costs
/// more: in the 0.63 m band of a 62 m section a line at this ratio carries a quarter of the
/// band's power (+1 dB).
pub const DETECTION_RATIO: f64 = 4.0;

/// A band is flagged when subtracting the detected lines changes its level by at least
/// this much, dB (2.3 % of the band's power). Below it the lines are negligible.
pub const FLAG_THRESHOLD_DB: f64 = 0.1;

/// Offsets of the background projections from a line, in resolution bins of the section
/// (1 / section length): outside the Hann main lobe (+-2 bins) and beyond its first
/// sidelobes (a line 40 dB above the background leaks < 10 % of the background into the
/// nearest), close enough to see the background where the line is (+-8 bins of a 62 m
/// section are +-0.13 cycle/m, 8 % of the first harmonic's wavenumber). Two bins apart, the
/// six are nearly independent.
const BACKGROUND_OFFSETS: [f64; 6] = [-8.0, -6.0, -4.0, 4.0, 6.0, 8.0];

/// One harmonic's fitted amplitude: a(x) = 2 Re[(c0 + c1 s) exp(2 pi i n x / d)] with
/// s in [-1, 1] across the section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Harmonic number n (wavenumber n / d).
    pub harmonic: usize,
    /// Amplitude at the section's centre, m/s^2 (half the peak of the sinusoid).
    pub c0: Complex64,
    /// Change of the amplitude from the centre to the section's end, m/s^2.
    pub c1: Complex64,
    /// Power of the harmonic over its local background (the mean power of the projections
    /// just beside it), dimensionless.
    pub background_ratio: f64,
}

impl LineFit {
    /// RMS acceleration of the line at the section's centre, m/s^2.
    pub fn rms_mps2(&self) -> f64 {
        std::f64::consts::SQRT_2 * self.c0.norm()
    }

    /// Whether the harmonic stands above its background by [`DETECTION_RATIO`].
    pub fn detected(&self) -> bool {
        self.background_ratio >= DETECTION_RATIO
    }
}

/// A line found in a section and subtracted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SleeperLine {
    /// Harmonic number n.
    pub harmonic: usize,
    /// Wavelength d / n, m.
    pub wavelength_m: f64,
    /// Frequency n v / d at the section's mean speed, Hz.
    pub frequency_hz: f64,
    /// RMS acceleration of the line, m/s^2.
    pub rms_mps2: f64,
    /// Power of the line over the local background of the projection, dB.
    pub above_background_db: f64,
}

/// What the sleeper-passing handling did to a section.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SleeperPassing {
    /// Sleeper spacing d from the model, m.
    pub spacing_m: f64,
    /// Harmonics examined (1 ..= this: those up to the shortest reported band).
    pub harmonics_examined: usize,
    /// The lines detected and subtracted.
    pub lines: Vec<SleeperLine>,
    /// Per band of the section (same order): level before minus level after the
    /// subtraction, dB (0 where nothing was subtracted).
    pub band_removed_db: Vec<f64>,
    /// Per band: whether the lines affected its level (|removed| >= [`FLAG_THRESHOLD_DB`]).
    pub band_flagged: Vec<bool>,
}

/// Hann weight and its position s in [-1, 1] across [start_m, end_m).
fn weight_and_s(x: f64, start_m: f64, end_m: f64) -> (f64, f64) {
    let u = (x - start_m) / (end_m - start_m);
    let w = (std::f64::consts::PI * u).sin().powi(2);
    (w, 2.0 * u - 1.0)
}

/// Solves the 2x2 weighted least-squares system of the amplitude and its drift.
fn solve(g: [f64; 3], b0: Complex64, b1: Complex64) -> (Complex64, Complex64) {
    let [g00, g01, g11] = g;
    let det = g00 * g11 - g01 * g01;
    if det.is_nan() || det.abs() <= 1e-300 {
        return (b0 / g00, Complex64::new(0.0, 0.0));
    }
    ((b0 * g11 - b1 * g01) / det, (b1 * g00 - b0 * g01) / det)
}

/// Fits the harmonics 1 ..= `max_harmonic` of the sleeper spacing `spacing_m` (m) to the
/// section [start_m, end_m) of `data`, leaving out samples in `bad` and non-finite ones.
///
/// Returns one [`LineFit`] per harmonic (empty when fewer than 16 samples are usable or
/// the arguments are not usable: spacing not positive, empty span).
pub fn fit_sleeper_lines(
    data: &Samples<'_>,
    bad: &[BadRange],
    start_m: f64,
    end_m: f64,
    spacing_m: f64,
    max_harmonic: usize,
) -> Vec<LineFit> {
    if !(spacing_m > 0.0 && spacing_m.is_finite() && end_m > start_m) || max_harmonic == 0 {
        return Vec::new();
    }
    let mut is_bad = vec![false; data.position_m.len()];
    for b in bad {
        let r = b.range.start.min(is_bad.len())..b.range.end.min(is_bad.len());
        is_bad[r].iter_mut().for_each(|x| *x = true);
    }
    // Per used sample: w a, w s a, the unit phasor of the fundamental exp(-i theta) and
    // those of the background offsets exp(-2 pi i q (x - start) / section length).
    let mut aw = Vec::new();
    let mut aws = Vec::new();
    let mut z1 = Vec::new();
    let mut eq: Vec<Vec<Complex64>> = vec![Vec::new(); BACKGROUND_OFFSETS.len()];
    let mut g = [0.0; 3];
    let k1 = 2.0 * std::f64::consts::PI / spacing_m;
    let len_m = end_m - start_m;
    for (i, (&x, &a)) in data.position_m.iter().zip(data.accel_mps2).enumerate() {
        if !(x >= start_m && x < end_m) || is_bad[i] || !a.is_finite() {
            continue;
        }
        let (w, s) = weight_and_s(x, start_m, end_m);
        g[0] += w;
        g[1] += w * s;
        g[2] += w * s * s;
        aw.push(w * a);
        aws.push(w * s * a);
        // The phase modulo a bay keeps the argument small (positions may be large).
        let theta = k1 * (x - spacing_m * (x / spacing_m).floor());
        z1.push(Complex64::from_polar(1.0, -theta));
        for (e, q) in eq.iter_mut().zip(BACKGROUND_OFFSETS) {
            let ph = 2.0 * std::f64::consts::PI * q * (x - start_m) / len_m;
            e.push(Complex64::from_polar(1.0, -ph));
        }
    }
    if aw.len() < 16 {
        return Vec::new();
    }
    let zero = Complex64::new(0.0, 0.0);
    let mut zn = vec![Complex64::new(1.0, 0.0); aw.len()];
    (1..=max_harmonic)
        .map(|n| {
            let (mut b0, mut b1) = (zero, zero);
            let mut bq = [zero; BACKGROUND_OFFSETS.len()];
            for i in 0..aw.len() {
                zn[i] *= z1[i];
                let za = zn[i] * aw[i];
                b0 += za;
                b1 += zn[i] * aws[i];
                for (acc, e) in bq.iter_mut().zip(&eq) {
                    *acc += za * e[i];
                }
            }
            let (c0, c1) = solve(g, b0, b1);
            // The background: the same projection (its constant term, b / sum w, which is
            // c0's estimator for a drift-free signal) a few resolution bins either side.
            let bg = bq.iter().map(|b| (b / g[0]).norm_sqr()).sum::<f64>() / bq.len() as f64;
            LineFit {
                harmonic: n,
                c0,
                c1,
                background_ratio: if bg > 0.0 {
                    c0.norm_sqr() / bg
                } else {
                    f64::INFINITY
                },
            }
        })
        .collect()
}

/// The acceleration of `data` with the fitted `lines` subtracted over [start_m, end_m)
/// (samples outside are returned unchanged), m/s^2.
pub fn subtract_sleeper_lines(
    data: &Samples<'_>,
    start_m: f64,
    end_m: f64,
    spacing_m: f64,
    lines: &[LineFit],
) -> Vec<f64> {
    let mut out = data.accel_mps2.to_vec();
    let Some(top) = lines.iter().map(|l| l.harmonic).max() else {
        return out;
    };
    let mut by_harmonic = vec![None; top + 1];
    for l in lines {
        by_harmonic[l.harmonic] = Some(*l);
    }
    let k1 = 2.0 * std::f64::consts::PI / spacing_m;
    for (x, a) in data.position_m.iter().zip(out.iter_mut()) {
        if !(*x >= start_m && *x < end_m) {
            continue;
        }
        let (_, s) = weight_and_s(*x, start_m, end_m);
        let theta = k1 * (x - spacing_m * (x / spacing_m).floor());
        let z1 = Complex64::from_polar(1.0, theta);
        let mut zn = Complex64::new(1.0, 0.0);
        let mut sum = 0.0;
        for l in by_harmonic.iter().skip(1) {
            zn *= z1;
            if let Some(l) = l {
                sum += 2.0 * ((l.c0 + l.c1 * s) * zn).re;
            }
        }
        *a -= sum;
    }
    out
}

/// Per band: level before minus after, dB, and whether that reaches the flag threshold.
pub fn band_changes(before_db: &[f64], after_db: &[f64]) -> (Vec<f64>, Vec<bool>) {
    let removed: Vec<f64> = before_db
        .iter()
        .zip(after_db)
        .map(|(b, a)| {
            let d = b - a;
            if d.is_finite() {
                d
            } else {
                0.0
            }
        })
        .collect();
    let flagged = removed
        .iter()
        .map(|d| d.abs() >= FLAG_THRESHOLD_DB)
        .collect();
    (removed, flagged)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sinusoid at harmonic 3 with a known amplitude and phase, no noise, at a
    /// non-uniform speed: the fit returns it (the projection's cross terms with the
    /// negative-frequency image and the other harmonics vanish to the Hann window's
    /// leakage over 100 bays, < 1e-6 relative) and the subtraction leaves nothing.
    #[test]
    fn fit_recovers_a_pure_line_and_subtraction_removes_it() {
        let fs = 2000.0;
        let d = 0.6;
        let n = 40_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        // 3 m/s rising to 3.3 m/s: position-locked lines do not care.
        let x: Vec<f64> = t.iter().map(|&t| 100.0 + 3.0 * t + 0.015 * t * t).collect();
        let c = Complex64::from_polar(0.7, 0.4);
        let a: Vec<f64> = x
            .iter()
            .map(|&x| {
                2.0 * (c * Complex64::from_polar(1.0, 3.0 * 2.0 * std::f64::consts::PI * x / d)).re
            })
            .collect();
        let data = Samples {
            time_s: &t,
            accel_mps2: &a,
            position_m: &x,
            sample_rate_hz: fs,
        };
        let (s0, s1) = (x[0], x[n - 1]);
        let fits = fit_sleeper_lines(&data, &[], s0, s1, d, 6);
        assert_eq!(fits.len(), 6);
        assert!((fits[2].c0 - c).norm() < 1e-6 * c.norm(), "{:?}", fits[2]);
        assert!(fits[2].c1.norm() < 1e-6);
        assert!(fits[2].detected());
        assert!((fits[2].rms_mps2() - 0.7 * std::f64::consts::SQRT_2).abs() < 1e-6);
        let detected: Vec<LineFit> = fits.iter().copied().filter(|f| f.detected()).collect();
        assert_eq!(detected.len(), 1, "{fits:?}");
        let clean = subtract_sleeper_lines(&data, s0, s1, d, &detected);
        let rms = (clean[..n - 1].iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        assert!(rms < 1e-5, "residual rms {rms}");
    }

    #[test]
    fn unusable_arguments_give_no_fit() {
        let t = [0.0, 1.0];
        let data = Samples {
            time_s: &t,
            accel_mps2: &t,
            position_m: &t,
            sample_rate_hz: 1.0,
        };
        assert!(fit_sleeper_lines(&data, &[], 0.0, 2.0, 0.6, 4).is_empty());
        assert!(fit_sleeper_lines(&data, &[], 0.0, 2.0, 0.0, 4).is_empty());
        assert!(fit_sleeper_lines(&data, &[], 2.0, 0.0, 0.6, 4).is_empty());
    }
}
