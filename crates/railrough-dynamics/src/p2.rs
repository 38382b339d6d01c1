//! The P2 resonance: the unsprung wheel mass bouncing on the track and contact stiffness.
//!
//! Two peaks are reported, because both appear in the literature under the name P2:
//!
//! - the peak of the **displacement** transfer |H_w/(H_w + H_r + 1/k_H)| (wheel displacement
//!   per unit roughness, dimensionless); this is the resonance frequency in the usual
//!   sense and the one the paper quotes ("near 62 Hz; 0.32 m" at 20 m/s);
//! - the peak of the **acceleration** transfer |H| = w^2 |displacement transfer|, in
//!   (m/s^2)/m, which is where an axle-box acceleration spectrum over white roughness
//!   peaks. It lies slightly above the displacement peak because of the w^2 factor.
//!
//! # Method
//! Both peaks are found on the real frequency axis, never on a fixed grid alone:
//!
//! 1. A single-degree-of-freedom estimate ([`p2_estimate_hz`]) says where P2 should be.
//! 2. A log-spaced scan brackets every local maximum of the displacement transfer above
//!    twice the bogie bounce frequency ([`search_range_hz`]); the one nearest the estimate
//!    (in log frequency) is P2 ([`displacement_peak`]). The bogie bounce (a decade below)
//!    is outside the range, and the wheel/rail contact resonance (about 1.3 kHz for the
//!    paper's Table 1, where the wheel hardly moves, so the displacement transfer is small
//!    there) is far from the estimate and never chosen.
//! 3. The |H| peak is the first local maximum of |H| above the displacement peak.
//! 4. Each bracket is refined by golden-section search to a width below 1e-8 of its
//!    frequency (6e-7 Hz at 60 Hz), with at most [`REFINE_MAX_ITERATIONS`] steps.
//!
//! All frequencies here are in Hz (cycles per second); the receptances take rad/s.
//!
//! On the discrete track both transfer functions are taken as a moving wheel sees them:
//! the root of the bay average of the squared magnitude ([`Model::displacement_power`],
//! [`Model::transfer_power`]).

use crate::model::{Model, Track};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Width, relative to the bracket's centre frequency, below which a bracket is considered
/// refined (dimensionless).
///
/// Near a peak |g(f)| changes by a relative amount of order (df/f)^2, so at df/f = 1e-8
/// the change is about 1e-16 times the curvature factor, which is the f64 rounding of the
/// receptances: a tighter bracket would not be more accurate. Being relative, the test
/// also ends at any frequency, where an absolute width could lie below the f64 spacing
/// (at 1e12 Hz that spacing is 1.2e-4 Hz).
const REFINE_REL_TOL: f64 = 1e-8;

/// Most golden-section steps for one bracket. Each step shrinks the bracket by 0.618, so
/// 200 steps shrink it by 1e-42: far past [`REFINE_REL_TOL`] from any bracket the scan
/// makes (a few scan steps, about 1 % of the frequency). The cap only guards against
/// brackets that cannot shrink (non-finite ends) so that the search always ends.
pub const REFINE_MAX_ITERATIONS: usize = 200;

/// Points per decade of the bracketing scan. A P2 peak has a half-power width of tens of
/// percent of its frequency, so 400 points per decade (0.58 % steps) resolve it many
/// times over.
const SCAN_POINTS_PER_DECADE: f64 = 400.0;

/// The P2 resonance of a vehicle on a track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct P2 {
    /// Frequency of the peak of the displacement transfer, Hz.
    pub displacement_peak_hz: f64,
    /// Peak value of |H_w/(H_w + H_r + 1/k_H)|, dimensionless (wheel displacement per unit
    /// roughness).
    pub displacement_peak_value: f64,
    /// Frequency of the peak of the acceleration transfer |H|, Hz.
    pub accel_peak_hz: f64,
    /// Peak value of |H|, (m/s^2)/m.
    pub accel_peak_value: f64,
}

impl P2 {
    /// Roughness wavelength (m) that excites the displacement peak at `speed_mps` (m/s):
    /// lambda = v / f. The speed should be positive; the result has the sign of the speed.
    pub fn wavelength_m(&self, speed_mps: f64) -> f64 {
        speed_mps / self.displacement_peak_hz
    }

    /// Roughness wavelength (m) that excites the |H| peak at `speed_mps` (m/s).
    pub fn accel_wavelength_m(&self, speed_mps: f64) -> f64 {
        speed_mps / self.accel_peak_hz
    }
}

/// Errors of the P2 and transfer-feature searches.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum P2Error {
    /// A model parameter is outside its allowed range.
    #[error("model parameter {name} = {value} is invalid: it must be finite and {allowed}")]
    InvalidParameter {
        /// Name of the parameter (the struct field name).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A frequency range is empty, non-positive or not finite.
    #[error(
        "invalid frequency range {f_min_hz} Hz to {f_max_hz} Hz: need finite 0 < f_min < f_max \
         spanning at most {MAX_SCAN_DECADES} decades"
    )]
    InvalidRange {
        /// Lower end, Hz.
        f_min_hz: f64,
        /// Upper end, Hz.
        f_max_hz: f64,
    },
    /// No peak of the named transfer function was found where P2 should be.
    #[error(
        "no {what} peak found between {f_min_hz:.3} Hz and {f_max_hz:.3} Hz; the track or \
         suspension may be so heavily damped that P2 is not a resonance"
    )]
    NoPeak {
        /// Which transfer function ("displacement transfer" or "|H|").
        what: &'static str,
        /// Lower end of the search, Hz.
        f_min_hz: f64,
        /// Upper end of the search, Hz.
        f_max_hz: f64,
    },
}

/// Whether a feature of |H| is a maximum or a minimum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtremumKind {
    /// A local maximum (a resonance, such as P2 or the contact resonance).
    Maximum,
    /// A local minimum (an antiresonance).
    Minimum,
}

/// A local extremum of |H(f)|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// Maximum or minimum.
    pub kind: ExtremumKind,
    /// Frequency, Hz.
    pub f_hz: f64,
    /// |H| there, (m/s^2)/m.
    pub value: f64,
}

/// Static track stiffness K0 = 1 / H_r(0), N/m, seen by the wheel through the rail (the
/// contact spring is not included).
///
/// For the Euler-Winkler rail this is (64 EI k'_f^3)^{1/4} (109.16 MN/m for Table 1); for
/// the discrete track H_r(0) is the bay-averaged static receptance.
pub fn static_track_stiffness(track: &Track) -> f64 {
    1.0 / track.rail_receptance(0.0).re
}

/// Single-degree-of-freedom estimate of P2, Hz (domain.md 4(e)).
///
/// f = sqrt(K_eff / (m_w + m_t)) / (2 pi), with K_eff the static track stiffness in series
/// with the contact spring, plus the primary suspension in parallel (the bogie stands still
/// at P2), and m_t the participating rail mass taken from the low-frequency fall of the
/// rail dynamic stiffness, Re(1/H_r(w)) = K0 - m_t w^2 + ... (3 m'/(2 beta_0) = 59.5 kg
/// for Table 1). For Table 1 it gives 62.80 Hz, 1.5 % above the displacement peak; it is only
/// used to choose among candidate peaks.
pub fn p2_estimate_hz(model: &Model) -> f64 {
    let track = &model.track;
    let k0 = static_track_stiffness(track);
    let k_eff = 1.0 / (1.0 / k0 + 1.0 / track.k_h) + model.vehicle.k1;
    // A 1 Hz probe is far below any P2, so the quadratic term dominates the fall.
    let omega1 = 2.0 * PI;
    let k1_dyn = (1.0 / track.rail_receptance(omega1)).re;
    let m_t = ((k0 - k1_dyn) / (omega1 * omega1)).max(0.0);
    (k_eff / (model.vehicle.m_w + m_t)).sqrt() / (2.0 * PI)
}

/// The range a P2 peak is accepted in, Hz: from twice the bogie bounce frequency
/// sqrt(k1/m_b)/2pi (at least 1 Hz), so that the bounce resonance (about 6 Hz for the
/// paper's Table 1, a decade below P2) is never taken for P2, up to 4 times
/// [`p2_estimate_hz`] (at least 500 Hz).
pub fn search_range_hz(model: &Model) -> (f64, f64) {
    let v = &model.vehicle;
    let bounce_hz = (v.k1 / v.m_b).sqrt() / (2.0 * PI);
    (
        (2.0 * bounce_hz).max(1.0),
        (4.0 * p2_estimate_hz(model)).max(500.0),
    )
}

/// The scan grid of the P2 search, Hz: [`search_range_hz`], begun a factor 4 below the
/// estimate (at most 2 Hz) so that a maximum just above the range's low end is bracketed.
fn scan_grid(model: &Model) -> Vec<f64> {
    let f_lo = (p2_estimate_hz(model) / 4.0).min(2.0);
    log_grid(f_lo, search_range_hz(model).1)
}

/// The P2 peak of the displacement transfer |H_w/(H_w + H_r + 1/k_H)|: its frequency (Hz)
/// and value (dimensionless). The one P2 finder of the workspace: [`p2`] builds on it, and
/// the identification (`railrough-fit`) takes its frequency as a model's P2.
///
/// The magnitude is the one a moving wheel sees (on the discrete track the root of the
/// bay-averaged squared magnitude, [`Model::displacement_power`], as the identification
/// fits the bay-averaged |H|^2). Of the local maxima in [`search_range_hz`], the one
/// nearest [`p2_estimate_hz`] in log frequency is P2. Unlike the |H| peak it exists for
/// heavily damped tracks too, where the w^2 factor turns the |H| peak into a shoulder.
///
/// # Errors
/// [`P2Error::InvalidParameter`] as for [`p2`]; [`P2Error::NoPeak`] if the displacement
/// transfer has no local maximum in [`search_range_hz`].
pub fn displacement_peak(model: &Model) -> Result<(f64, f64), P2Error> {
    validate(model)?;
    let f_est = p2_estimate_hz(model);
    let (low_hz, high_hz) = search_range_hz(model);
    let grid = scan_grid(model);
    let disp = |f: f64| model.displacement_power(2.0 * PI * f).sqrt();
    let d: Vec<f64> = grid.iter().map(|&f| disp(f)).collect();
    let i_d = local_extrema(&d, ExtremumKind::Maximum)
        .into_iter()
        .filter(|&i| grid[i] > low_hz)
        .min_by(|&a, &b| {
            let da = (grid[a] / f_est).ln().abs();
            let db = (grid[b] / f_est).ln().abs();
            da.total_cmp(&db)
        })
        .ok_or(P2Error::NoPeak {
            what: "displacement transfer",
            f_min_hz: low_hz,
            f_max_hz: high_hz,
        })?;
    Ok(golden_max(disp, grid[i_d - 1], grid[i_d + 1]))
}

/// The P2 resonance of `model`: the displacement-transfer peak and the |H| peak (see the
/// module docs for the method).
///
/// # Errors
/// [`P2Error::InvalidParameter`] if a mass or stiffness is not finite and positive, or a
/// damping is negative or not finite; [`P2Error::NoPeak`] if the displacement transfer has
/// no local maximum near the estimate, or |H| has none between the displacement peak and
/// twice its frequency.
///
/// # Example
/// ```
/// use railrough_dynamics::{p2, Model};
///
/// let p = p2(&Model::table1())?;
/// assert!((p.displacement_peak_hz - 61.85).abs() < 0.005);
/// assert!((p.accel_peak_hz - 63.66).abs() < 0.005);
/// assert!((p.wavelength_m(20.0) - 0.323).abs() < 0.0005); // m, at 20 m/s
/// # Ok::<(), railrough_dynamics::P2Error>(())
/// ```
pub fn p2(model: &Model) -> Result<P2, P2Error> {
    let (fd, vd) = displacement_peak(model)?;
    let grid = scan_grid(model);
    // Magnitudes as a moving wheel sees them (bay-averaged on the discrete track).
    let accel = |f: f64| model.transfer_power(2.0 * PI * f).sqrt();
    let a: Vec<f64> = grid.iter().map(|&f| accel(f)).collect();
    let no_accel_peak = P2Error::NoPeak {
        what: "|H|",
        f_min_hz: fd,
        f_max_hz: 2.0 * fd,
    };
    // The |H| peak lies above the displacement peak: there |H| = w^2 |T| still rises.
    let i_a = local_extrema(&a, ExtremumKind::Maximum)
        .into_iter()
        .find(|&i| grid[i + 1] >= fd)
        .ok_or(no_accel_peak.clone())?;
    if grid[i_a - 1] > 2.0 * fd {
        return Err(no_accel_peak);
    }
    let (fa, va) = golden_max(accel, grid[i_a - 1].max(fd), grid[i_a + 1]);
    Ok(P2 {
        displacement_peak_hz: fd,
        displacement_peak_value: vd,
        accel_peak_hz: fa,
        accel_peak_value: va,
    })
}

/// Local maxima and minima of |H(f)| between `f_min_hz` and `f_max_hz` (Hz), in order of
/// frequency, each refined to 1e-8 of its frequency.
///
/// For Table 1 between 5 Hz and 8 kHz these are the P2 maximum (63.663 Hz), an
/// antiresonance (177.55 Hz) and the wheel/rail contact resonance (1335.4 Hz).
/// Extrema closer than about 0.6 % in frequency to each other or to the ends of the range
/// may be missed.
///
/// # Errors
/// [`P2Error::InvalidRange`] for an empty or non-positive range;
/// [`P2Error::InvalidParameter`] as for [`p2`].
pub fn transfer_peaks(
    model: &Model,
    f_min_hz: f64,
    f_max_hz: f64,
) -> Result<Vec<Extremum>, P2Error> {
    if !valid_scan_range(f_min_hz, f_max_hz) {
        return Err(P2Error::InvalidRange { f_min_hz, f_max_hz });
    }
    validate(model)?;
    let grid = log_grid(f_min_hz, f_max_hz);
    let accel = |f: f64| model.transfer_power(2.0 * PI * f).sqrt();
    let a: Vec<f64> = grid.iter().map(|&f| accel(f)).collect();
    let mut out = Vec::new();
    for kind in [ExtremumKind::Maximum, ExtremumKind::Minimum] {
        for i in local_extrema(&a, kind) {
            let (f_hz, value) = match kind {
                ExtremumKind::Maximum => golden_max(accel, grid[i - 1], grid[i + 1]),
                ExtremumKind::Minimum => {
                    let (f, v) = golden_max(|f| -accel(f), grid[i - 1], grid[i + 1]);
                    (f, -v)
                }
            };
            out.push(Extremum { kind, f_hz, value });
        }
    }
    out.sort_by(|a, b| a.f_hz.total_cmp(&b.f_hz));
    Ok(out)
}

/// Local maxima of the bay-averaged rail receptance magnitude |H_r| (m/N) between
/// `f_min_hz` and `f_max_hz` (Hz), in order of frequency, each refined to 1e-6 Hz: the
/// resonances of the track as the wheel loads it (for a layered track the in-phase
/// rail-and-sleeper and the rail-on-pad resonances, and on the discrete track the
/// pinned-pinned region). `value` is |H_r| in m/N.
///
/// # Errors
/// [`P2Error::InvalidRange`] for an empty or non-positive range.
pub fn rail_receptance_peaks(
    track: &Track,
    f_min_hz: f64,
    f_max_hz: f64,
) -> Result<Vec<Extremum>, P2Error> {
    if !valid_scan_range(f_min_hz, f_max_hz) {
        return Err(P2Error::InvalidRange { f_min_hz, f_max_hz });
    }
    let grid = log_grid(f_min_hz, f_max_hz);
    let mag = |f: f64| track.rail_receptance(2.0 * PI * f).norm();
    let a: Vec<f64> = grid.iter().map(|&f| mag(f)).collect();
    Ok(local_extrema(&a, ExtremumKind::Maximum)
        .into_iter()
        .map(|i| {
            let (f_hz, value) = golden_max(mag, grid[i - 1], grid[i + 1]);
            Extremum {
                kind: ExtremumKind::Maximum,
                f_hz,
                value,
            }
        })
        .collect())
}

fn validate(model: &Model) -> Result<(), P2Error> {
    let v = &model.vehicle;
    let t = &model.track;
    let positive = [
        ("m_w", v.m_w),
        ("m_b", v.m_b),
        ("k1", v.k1),
        ("k_h", t.k_h),
        ("m_r", t.m_r),
        ("ei", t.ei),
        ("k_f", t.k_f),
    ];
    for (name, value) in positive {
        if !(value.is_finite() && value > 0.0) {
            return Err(P2Error::InvalidParameter {
                name,
                value,
                allowed: "positive",
            });
        }
    }
    for (name, value) in [("c1", v.c1), ("c_f", t.c_f)] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(P2Error::InvalidParameter {
                name,
                value,
                allowed: "non-negative",
            });
        }
    }
    if let Some(sh) = t.shear {
        for (name, value) in [("kappa_ga", sh.kappa_ga), ("rho_i", sh.rho_i)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(P2Error::InvalidParameter {
                    name,
                    value,
                    allowed: "positive",
                });
            }
        }
    }
    if let (true, Some(sp)) = (t.model.is_layered(), t.supports) {
        for (name, value) in [
            ("spacing", sp.spacing),
            ("pad_stiffness", sp.pad_stiffness),
            ("ballast_stiffness", sp.ballast_stiffness),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(P2Error::InvalidParameter {
                    name,
                    value,
                    allowed: "positive",
                });
            }
        }
        for (name, value) in [
            ("sleeper_mass", sp.sleeper_mass),
            ("pad_damping", sp.pad_damping),
            ("ballast_damping", sp.ballast_damping),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(P2Error::InvalidParameter {
                    name,
                    value,
                    allowed: "non-negative",
                });
            }
        }
    }
    Ok(())
}

/// Log-spaced frequencies from `f_lo` to `f_hi` inclusive, Hz.
/// Widest frequency range a scan accepts, decades. The scan grid has
/// `SCAN_POINTS_PER_DECADE` points per decade, so the range bounds its memory; 12 decades
/// (1 mHz to 1 GHz) is wider than any track or vehicle resonance.
pub const MAX_SCAN_DECADES: f64 = 12.0;

/// A scan range: finite, positive, increasing, at most [`MAX_SCAN_DECADES`] wide. The width
/// is taken as a difference of logarithms so that a ratio overflowing f64 is caught.
fn valid_scan_range(f_min_hz: f64, f_max_hz: f64) -> bool {
    f_min_hz.is_finite()
        && f_max_hz.is_finite()
        && 0.0 < f_min_hz
        && f_min_hz < f_max_hz
        && f_max_hz.log10() - f_min_hz.log10() <= MAX_SCAN_DECADES
}

fn log_grid(f_lo: f64, f_hi: f64) -> Vec<f64> {
    let decades = (f_hi / f_lo).log10();
    let n = ((decades * SCAN_POINTS_PER_DECADE).ceil() as usize).max(3);
    (0..=n)
        .map(|i| f_lo * (f_hi / f_lo).powf(i as f64 / n as f64))
        .collect()
}

/// Indices of strict interior local maxima (or minima) of `y`. A flat step counts on its
/// rising side only, so a plateau of two equal points is reported once.
fn local_extrema(y: &[f64], kind: ExtremumKind) -> Vec<usize> {
    let sign = match kind {
        ExtremumKind::Maximum => 1.0,
        ExtremumKind::Minimum => -1.0,
    };
    (1..y.len().saturating_sub(1))
        .filter(|&i| {
            let (a, b, c) = (sign * y[i - 1], sign * y[i], sign * y[i + 1]);
            b > a && b >= c
        })
        .collect()
}

/// Golden-section search for the maximum of a unimodal `g` on [a, b]; returns the abscissa
/// and the value there, refined until the bracket is narrower than [`REFINE_REL_TOL`] times
/// its centre, or after [`REFINE_MAX_ITERATIONS`] steps, whichever comes first.
fn golden_max(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut x1 = b - r * (b - a);
    let mut x2 = a + r * (b - a);
    let mut g1 = g(x1);
    let mut g2 = g(x2);
    let mut steps = 0;
    // A NaN width compares false and also ends the search.
    while steps < REFINE_MAX_ITERATIONS && (b - a) > REFINE_REL_TOL * 0.5 * (a.abs() + b.abs()) {
        steps += 1;
        if g1 >= g2 {
            b = x2;
            x2 = x1;
            g2 = g1;
            x1 = b - r * (b - a);
            g1 = g(x1);
        } else {
            a = x1;
            x1 = x2;
            g1 = g2;
            x2 = a + r * (b - a);
            g2 = g(x2);
        }
    }
    let x = 0.5 * (a + b);
    (x, g(x))
}

/// The transfer function H on a log-spaced grid of `points` frequencies from `f_min_hz`
/// to `f_max_hz` (Hz, both included): pairs of (f in Hz, H in (m/s^2)/m). `points` below
/// 2 gives the two ends. On the discrete track H is [`Model::transfer_function`] (with the
/// bay-averaged receptance): take magnitudes from [`Model::transfer_power`].
pub fn transfer_table(
    model: &Model,
    f_min_hz: f64,
    f_max_hz: f64,
    points: usize,
) -> Vec<(f64, Complex64)> {
    let n = points.max(2) - 1;
    (0..=n)
        .map(|i| {
            let f = f_min_hz * (f_max_hz / f_min_hz).powf(i as f64 / n as f64);
            (f, model.transfer_function(2.0 * PI * f))
        })
        .collect()
}
