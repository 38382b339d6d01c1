//! Identification of the foundation stiffness and damping from one ABA spectrum.

use crate::cano::{cano_estimate, CanoEstimate};
use crate::error::FitError;
use crate::peak::{detect_peak, p2_frequency_hz, PeakDetection};
use crate::problem::LogSpectrumFit;
use crate::roughness::{BandTerm, RoughnessBasis, MAX_ROUGHNESS_ORDER};
use crate::spectrum::AbaSpectrum;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};
use railrough_dynamics::Model;
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::f64::consts::{LN_10, TAU};

/// nepers (natural-log units of a power ratio) to dB.
const NEPER_TO_DB: f64 = 10.0 / LN_10;

/// How the fit window is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum FitWindow {
    /// From `lower` to `upper` times the P2 frequency detected in the spectrum (or the model's
    /// P2 when no peak is found), clipped to the spectrum's lines.
    AroundPeak {
        /// Lower edge as a multiple of the peak frequency, in (0, 1).
        lower: f64,
        /// Upper edge as a multiple of the peak frequency, > 1.
        upper: f64,
    },
    /// Fixed edges, Hz.
    Fixed {
        /// Lower edge, Hz, > 0.
        low_hz: f64,
        /// Upper edge, Hz, > `low_hz`.
        high_hz: f64,
    },
}

impl Default for FitWindow {
    fn default() -> Self {
        FitWindow::AroundPeak {
            lower: 0.7,
            upper: 4.0,
        }
    }
}

/// Settings of [`identify`]. Factors are relative to the model file's foundation values
/// (stiffness k'_f in N/m^2, damping c'_f in N s/m^2), which are the starting point.
///
/// The defaults were chosen on simulated recordings (the moving-element simulator over
/// ISO 3095 limit roughness synthesised band by band, 30 x 8 m Welch spectra at 20 m/s;
/// railrough-derive's `tests/identify_e2e.rs`) and on analytic spectra with chi-square
/// noise (this crate's tests):
/// - window 0.7 to 4 times the detected peak. Below P2, |H| is close to w^2 times a constant
///   and says little about the foundation, so a short stretch there is enough to pin the
///   roughness trend; above P2 the rail's receptance (and its cut-on anti-resonance near
///   sqrt(k'_f/m'_r)) carries the information. A window reaching far below the peak forces
///   the roughness model to hold over more octaves: the extended ISO limit bends at 0.5 m
///   (flat band levels above, 2 dB per band below), and with the previous default of 1/3 to
///   3 times the peak that bend biased Table 1 by -4 % in stiffness and -40 % in damping
///   (means over 6 seeds).
///   With 0.7 to 4: Table 1 over 16 simulated seeds, stiffness within 3.8 % and damping
///   within 14 % (standard deviations 1.8 % and 6.3 %); the slab track within 1.9 % and 16 %.
///   An upper edge of 3 to 3.5 times the peak does better with a 20 % wrong wheel mass
///   (fitted P2 within 0.5 Hz instead of 1.5 Hz) but scatters up to 6-9 % in stiffness.
/// - roughness order 1 (a power law, as the ISO limit is between 0.4 m and 3 cm) with the
///   band-step term ([`BandTerm::Steps`]): a roughness specified or synthesised as band
///   levels is flat within each band, and the step term removes the bias this causes (a
///   0.7 dB rms residual and +5 % damping on Table 1 without it) at no measurable cost in
///   scatter. Order 2 handles curved spectra but doubles the stiffness scatter (Table 1
///   worst seed 13 % against 3.8 %); free band offsets ([`BandTerm::Offsets`]) are unbiased
///   but scatter by up to 10 % in stiffness and 90 % in damping.
/// - heavy damping flagged above a P2 damping ratio of 0.2: on the ISO-limit roughness, a
///   soft track whose P2 falls where the roughness spectrum bends is off by 29 % in
///   stiffness at a ratio of 0.21 (and 57 % at 0.39), while the resonance is still
///   well-defined in the fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IdentifySettings {
    /// Fit window rule.
    pub window: FitWindow,
    /// Order of the roughness polynomial in ln f, 0 to 3. Order 0 is the paper's plain scale
    /// factor, which is biased when the roughness spectrum slopes near P2.
    pub roughness_order: usize,
    /// How the one-third-octave band structure of the roughness enters (see
    /// [`crate::roughness`]).
    pub roughness_bands: BandTerm,
    /// Peak search range as multiples of the model's P2 frequency.
    pub peak_search: (f64, f64),
    /// Width of the Hann smoothing kernel for peak detection, octaves.
    pub smoothing_octaves: f64,
    /// Minimum prominence of a clear peak in the smoothed spectrum, dB.
    pub min_peak_prominence_db: f64,
    /// Allowed range of k'_f as multiples of the model's value.
    pub stiffness_bounds: (f64, f64),
    /// Allowed range of c'_f as multiples of the model's value.
    pub damping_bounds: (f64, f64),
    /// Coarse start grid for k'_f, multiples of the model's value (clipped to the bounds).
    pub stiffness_grid: Vec<f64>,
    /// Coarse start grid for c'_f, multiples of the model's value (clipped to the bounds).
    pub damping_grid: Vec<f64>,
    /// P2 damping ratio above which the result is flagged as heavily damped.
    pub heavy_damping_ratio: f64,
    /// Residual rms, as a multiple of the expected periodogram scatter, above which the fit
    /// is flagged as poor.
    pub misfit_factor: f64,
    /// Levenberg-Marquardt patience: at most patience x (free parameters + 1) evaluations.
    pub patience: usize,
}

impl Default for IdentifySettings {
    fn default() -> Self {
        IdentifySettings {
            window: FitWindow::default(),
            roughness_order: 1,
            roughness_bands: BandTerm::Steps,
            peak_search: (0.4, 2.5),
            smoothing_octaves: 1.0 / 6.0,
            min_peak_prominence_db: 1.0,
            stiffness_bounds: (0.2, 5.0),
            damping_bounds: (0.1, 10.0),
            stiffness_grid: vec![0.5, 0.63, 0.79, 1.0, 1.26, 1.59, 2.0],
            damping_grid: vec![0.5, 1.0, 2.0],
            heavy_damping_ratio: 0.2,
            misfit_factor: 2.0,
            patience: 100,
        }
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), FitError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FitError::InvalidSetting {
            name,
            value,
            allowed: "finite and > 0",
        })
    }
}

fn range(name: &'static str, (lo, hi): (f64, f64), allowed: &'static str) -> Result<(), FitError> {
    positive(name, lo)?;
    positive(name, hi)?;
    if lo < hi {
        Ok(())
    } else {
        Err(FitError::InvalidSetting {
            name,
            value: hi,
            allowed,
        })
    }
}

impl IdentifySettings {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), FitError> {
        match self.window {
            FitWindow::AroundPeak { lower, upper } => {
                positive("window.lower", lower)?;
                if lower >= 1.0 {
                    return Err(FitError::InvalidSetting {
                        name: "window.lower",
                        value: lower,
                        allowed: "in (0, 1)",
                    });
                }
                if !(upper.is_finite() && upper > 1.0) {
                    return Err(FitError::InvalidSetting {
                        name: "window.upper",
                        value: upper,
                        allowed: "finite and > 1",
                    });
                }
            }
            FitWindow::Fixed { low_hz, high_hz } => range(
                "window.high_hz",
                (low_hz, high_hz),
                "both edges > 0 with low_hz < high_hz",
            )?,
        }
        if self.roughness_order > MAX_ROUGHNESS_ORDER {
            return Err(FitError::RoughnessOrderTooHigh {
                order: self.roughness_order,
                max: MAX_ROUGHNESS_ORDER,
            });
        }
        range(
            "peak_search",
            self.peak_search,
            "two factors > 0, the first below the second",
        )?;
        positive("smoothing_octaves", self.smoothing_octaves)?;
        if !(self.min_peak_prominence_db.is_finite() && self.min_peak_prominence_db >= 0.0) {
            return Err(FitError::InvalidSetting {
                name: "min_peak_prominence_db",
                value: self.min_peak_prominence_db,
                allowed: "finite and >= 0",
            });
        }
        let bound = "two factors > 0, the first below the second";
        range("stiffness_bounds", self.stiffness_bounds, bound)?;
        range("damping_bounds", self.damping_bounds, bound)?;
        for (name, grid) in [
            ("stiffness_grid", &self.stiffness_grid),
            ("damping_grid", &self.damping_grid),
        ] {
            if grid.is_empty() {
                return Err(FitError::InvalidSetting {
                    name,
                    value: 0.0,
                    allowed: "at least one factor",
                });
            }
            for &g in grid {
                positive(name, g)?;
            }
        }
        positive("heavy_damping_ratio", self.heavy_damping_ratio)?;
        if !(self.misfit_factor.is_finite() && self.misfit_factor >= 1.0) {
            return Err(FitError::InvalidSetting {
                name: "misfit_factor",
                value: self.misfit_factor,
                allowed: "finite and >= 1",
            });
        }
        if self.patience == 0 {
            return Err(FitError::InvalidSetting {
                name: "patience",
                value: 0.0,
                allowed: ">= 1",
            });
        }
        Ok(())
    }
}

/// Machine-readable reasons why a result may not be trustworthy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FitFlags {
    /// No local maximum in the peak search range, or one below the prominence threshold.
    pub no_clear_peak: bool,
    /// The fitted P2 damping ratio exceeds `heavy_damping_ratio`.
    pub heavily_damped: bool,
    /// A parameter ended at one of its bounds.
    pub at_bound: bool,
    /// Levenberg-Marquardt did not terminate successfully, or produced non-finite values.
    pub fit_failed: bool,
    /// The residual rms exceeds `misfit_factor` times the expected periodogram scatter.
    pub poor_fit: bool,
}

impl FitFlags {
    /// True when any flag is raised.
    pub fn any(&self) -> bool {
        self.no_clear_peak
            || self.heavily_damped
            || self.at_bound
            || self.fit_failed
            || self.poor_fit
    }
}

/// Result of [`identify`] for one spectrum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    /// Identified foundation stiffness per length k'_f, N/m^2.
    pub foundation_stiffness: f64,
    /// Identified foundation damping per length c'_f, N s/m^2.
    pub foundation_damping: f64,
    /// Standard error of k'_f, N/m^2: the Jacobian sandwich sigma^2 (J^T J)^-1 J^T R J
    /// (J^T J)^-1 in log parameters (first-order delta method), with R the lines'
    /// correlation from [`AbaSpectrum::line_correlation`] (Hann-windowed lines share power
    /// with their neighbours; ignoring it understates the error by about 1.4x) and sigma^2
    /// from the residuals. It covers the scatter of the spectrum, not a roughness spectrum
    /// that the roughness model cannot follow.
    pub stiffness_std_error: f64,
    /// Standard error of c'_f, N s/m^2 (as for the stiffness).
    pub damping_std_error: f64,
    /// Correlation between the ln k'_f and ln c'_f estimates.
    pub stiffness_damping_correlation: f64,
    /// Roughness polynomial p_0..p_n: ln S_delta,f(f) = sum_j p_j [ln(f/f_ref)]^j, where
    /// S_delta,f(f) = S_delta(kappa = f/v)/v is the roughness PSD per Hz, m^2/Hz. p_0 is
    /// corrected for the mean of the log periodogram average (psi(n) - ln n). With band
    /// offsets, one coefficient per band of [`Identification::roughness`] follows.
    pub roughness_coefficients: Vec<f64>,
    /// The roughness model the coefficients belong to.
    pub roughness: RoughnessBasis,
    /// Reference frequency f_ref of the roughness polynomial, Hz (geometric centre of the
    /// fit window).
    pub roughness_reference_hz: f64,
    /// Vehicle speed of the spectrum, m/s.
    pub speed_mps: f64,
    /// Root-mean-square residual of ln S_aa over the fit window, dB.
    pub residual_rms_db: f64,
    /// Expected rms scatter of one line of the log spectrum, dB: sqrt(psi'(n_averages)).
    pub expected_residual_rms_db: f64,
    /// Levenberg-Marquardt iterations (Jacobian evaluations), summed over all stages.
    pub iterations: usize,
    /// Residual evaluations, summed over all stages (the grid not included).
    pub evaluations: usize,
    /// Termination reason of the last Levenberg-Marquardt stage.
    pub termination: String,
    /// True when Levenberg-Marquardt terminated successfully.
    pub converged: bool,
    /// Fit window actually used, Hz.
    pub fit_window_hz: (f64, f64),
    /// Number of spectral lines in the fit window.
    pub lines_used: usize,
    /// P2 peak detected in the measured spectrum, Hz; `None` without a local maximum.
    pub detected_peak_hz: Option<f64>,
    /// Prominence of that peak in the smoothed log spectrum, dB.
    pub peak_prominence_db: f64,
    /// Prominence needed for a clear peak, dB.
    pub peak_threshold_db: f64,
    /// Peak search range, Hz.
    pub peak_search_hz: (f64, f64),
    /// P2 frequency (displacement-transfer peak) of the fitted model, Hz.
    pub model_p2_hz: Option<f64>,
    /// P2 frequency of the starting (model file) model, Hz.
    pub start_p2_hz: f64,
    /// Starting k'_f (the model file's), N/m^2.
    pub start_foundation_stiffness: f64,
    /// Starting c'_f (the model file's), N s/m^2.
    pub start_foundation_damping: f64,
    /// Damping ratio of P2 of the fitted model: Im K_c(w_P2) / (2 K_c(0)) with K_c = 1/(H_r +
    /// 1/k_H) the dynamic stiffness under the wheel, the single-mass ratio c w_n/(2K).
    pub p2_damping_ratio: f64,
    /// True when no flag is raised.
    pub trustworthy: bool,
    /// The individual flags.
    pub flags: FitFlags,
    /// Human-readable explanations of the raised flags, with the numbers behind them.
    pub warnings: Vec<String>,
    /// The Cano et al. single-mass baseline at the detected peak; `None` without a peak.
    pub cano: Option<CanoEstimate>,
}

impl Identification {
    /// True when Levenberg-Marquardt terminated successfully (whether or not the result is
    /// trustworthy; see [`Identification::trustworthy`]).
    pub fn was_successful(&self) -> bool {
        self.converged
    }

    /// `model` with the identified foundation.
    pub fn fitted_model(&self, model: &Model) -> Model {
        model.with_foundation(self.foundation_stiffness, self.foundation_damping)
    }

    /// The fitted smooth roughness PSD per Hz at frequency `f_hz` (Hz), m^2/Hz. Meaningful
    /// inside the fit window only.
    pub fn roughness_psd_per_hz(&self, f_hz: f64) -> f64 {
        self.roughness
            .evaluate(&self.roughness_coefficients, f_hz)
            .exp()
    }

    /// The fitted smooth roughness PSD in wavenumber, m^2/(cycle/m), at `wavenumber`
    /// (cycles/m, 1/wavelength): v S_delta,f(v kappa).
    pub fn roughness_psd_per_wavenumber(&self, wavenumber: f64) -> f64 {
        self.speed_mps * self.roughness_psd_per_hz(self.speed_mps * wavenumber)
    }
}

fn validate_model(model: &Model) -> Result<(), FitError> {
    let v = &model.vehicle;
    let t = &model.track;
    let checks: [(&'static str, f64, bool); 9] = [
        ("m_w", v.m_w, true),
        ("m_b", v.m_b, true),
        ("k1", v.k1, true),
        ("c1", v.c1, false),
        ("k_h", t.k_h, true),
        ("m_r", t.m_r, true),
        ("ei", t.ei, true),
        ("k_f", t.k_f, true),
        ("c_f", t.c_f, true),
    ];
    for (field, value, strict) in checks {
        let ok = value.is_finite() && if strict { value > 0.0 } else { value >= 0.0 };
        if !ok {
            return Err(FitError::InvalidModel {
                field,
                value,
                allowed: if strict { "> 0" } else { ">= 0" },
            });
        }
    }
    Ok(())
}

/// One Levenberg-Marquardt stage over the free subset of (ln k'_f, ln c'_f).
struct Stage<'a> {
    fit: &'a LogSpectrumFit,
    theta: [f64; 2],
    free: [bool; 2],
    residuals: DVector<f64>,
    jacobian: DMatrix<f64>,
    jacobian_calls: Cell<usize>,
}

impl Stage<'_> {
    fn n_free(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Stage<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        let mut k = 0;
        for p in 0..2 {
            if self.free[p] {
                self.theta[p] = x[k];
                k += 1;
            }
        }
        let (r, j) = self.fit.residuals_and_jacobian(self.theta);
        self.residuals = r;
        self.jacobian = j;
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.n_free(),
            (0..2).filter(|&p| self.free[p]).map(|p| self.theta[p]),
        )
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.residuals.clone())
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.jacobian_calls.set(self.jacobian_calls.get() + 1);
        let cols: Vec<usize> = (0..2).filter(|&p| self.free[p]).collect();
        Some(self.jacobian.select_columns(cols.iter()))
    }
}

/// Identifies k'_f and c'_f of `model`'s track from the ABA spectrum (paper Section 4).
///
/// Fits ln S_aa(f) = 2 ln|H(2 pi f; k'_f, c'_f)| + polynomial(ln f) by Levenberg-Marquardt
/// in (ln k'_f, ln c'_f), with the polynomial projected out (see [`LogSpectrumFit`]); all
/// other parameters come from `model`. The log parametrisation keeps both parameters
/// positive; the bounds are enforced by fixing a parameter that leaves them and refitting
/// the other.
///
/// Unweighted least squares is the right estimator here: for an average of n periodograms
/// the log spectrum has the same variance psi'(n) ~ 1/n at every line whatever the PSD
/// level, and its constant mean offset psi(n) - ln n is absorbed by p_0.
///
/// Steps: (1) the model's P2 (displacement-transfer peak); (2) the most prominent peak of the
/// smoothed measured log spectrum within `peak_search` times it; (3) the fit window around
/// that peak; (4) the reduced cost on the start grid, and Levenberg-Marquardt from its best
/// point; (5) bounds, standard errors, flags, and the Cano et al. baseline.
///
/// `Err` only for unusable input; a doubtful fit is reported through the flags.
pub fn identify(
    model: &Model,
    spectrum: &AbaSpectrum,
    settings: &IdentifySettings,
) -> Result<Identification, FitError> {
    settings.validate()?;
    validate_model(model)?;
    spectrum.validate()?;

    let start_p2_hz = p2_frequency_hz(model).ok_or(FitError::NoModelResonance {
        low_hz: crate::peak::model_search_low_hz(model),
        high_hz: 1000.0,
    })?;
    let log_std = spectrum.log_psd_std();
    let peak: PeakDetection = detect_peak(
        &spectrum.freq_hz,
        &spectrum.psd,
        (
            settings.peak_search.0 * start_p2_hz,
            settings.peak_search.1 * start_p2_hz,
        ),
        settings.smoothing_octaves,
        log_std,
        settings.min_peak_prominence_db,
    );
    let centre_hz = peak.frequency_hz.unwrap_or(start_p2_hz);
    let (low_hz, high_hz) = match settings.window {
        FitWindow::AroundPeak { lower, upper } => (lower * centre_hz, upper * centre_hz),
        FitWindow::Fixed { low_hz, high_hz } => (low_hz, high_hz),
    };
    let mut freq = Vec::new();
    let mut psd = Vec::new();
    for (&f, &p) in spectrum.freq_hz.iter().zip(&spectrum.psd) {
        if f >= low_hz && f <= high_hz && f > 0.0 {
            freq.push(f);
            psd.push(p);
        }
    }
    let needed = settings.roughness_order + 4;
    if freq.len() < needed {
        return Err(FitError::TooFewBins {
            low_hz,
            high_hz,
            bins: freq.len(),
            needed,
        });
    }
    let fit_window_hz = (freq[0], freq[freq.len() - 1]);
    let reference_hz = (fit_window_hz.0 * fit_window_hz.1).sqrt();
    let basis = RoughnessBasis::with_bands(
        settings.roughness_order,
        reference_hz,
        fit_window_hz,
        spectrum.speed_mps,
        line_spacing_hz(&freq),
        settings.roughness_bands,
    )?;
    let fit = LogSpectrumFit::with_basis(model, &freq, &psd, basis)?;

    let k0 = model.track.k_f;
    let c0 = model.track.c_f;
    let bounds = [
        (
            (settings.stiffness_bounds.0 * k0).ln(),
            (settings.stiffness_bounds.1 * k0).ln(),
        ),
        (
            (settings.damping_bounds.0 * c0).ln(),
            (settings.damping_bounds.1 * c0).ln(),
        ),
    ];
    let mut theta = [k0.ln(), c0.ln()];
    let mut best_cost = fit.cost(theta);
    for &a in &settings.stiffness_grid {
        for &b in &settings.damping_grid {
            let t = [
                (a * k0).ln().clamp(bounds[0].0, bounds[0].1),
                (b * c0).ln().clamp(bounds[1].0, bounds[1].1),
            ];
            let cost = fit.cost(t);
            if cost < best_cost {
                best_cost = cost;
                theta = t;
            }
        }
    }

    let lm = LevenbergMarquardt::new().with_patience(settings.patience);
    let mut free = [true, true];
    let mut iterations = 0;
    let mut evaluations = 0;
    let mut termination = String::from("not run: both parameters at bounds");
    let mut converged = false;
    while free.iter().any(|&f| f) {
        let (r, j) = fit.residuals_and_jacobian(theta);
        let stage = Stage {
            fit: &fit,
            theta,
            free,
            residuals: r,
            jacobian: j,
            jacobian_calls: Cell::new(0),
        };
        let (stage, report) = lm.minimize(stage);
        iterations += stage.jacobian_calls.get();
        evaluations += report.number_of_evaluations;
        converged = report.termination.was_successful();
        termination = format!("{:?}", report.termination);
        theta = stage.theta;
        let mut clamped = false;
        for p in 0..2 {
            if free[p] && !(theta[p] >= bounds[p].0 && theta[p] <= bounds[p].1) {
                theta[p] = if theta[p].is_nan() {
                    [k0.ln(), c0.ln()][p]
                } else {
                    theta[p].clamp(bounds[p].0, bounds[p].1)
                };
                free[p] = false;
                clamped = true;
            }
        }
        if !clamped {
            break;
        }
    }
    let at_bound_params: Vec<&str> = (0..2)
        .filter(|&p| !free[p])
        .map(|p| ["stiffness", "damping"][p])
        .collect();

    let (r, j) = fit.residuals_and_jacobian(theta);
    let m = fit.len();
    let ssr = r.norm_squared();
    let cov = covariance(&fit, &j, ssr, free, |lag| spectrum.correlation_at(lag));
    let k = theta[0].exp();
    let c = theta[1].exp();
    let mut roughness_coefficients = fit.roughness_coefficients(theta);
    roughness_coefficients[0] -= spectrum.log_psd_bias();

    let fitted = model.with_foundation(k, c);
    let model_p2_hz = p2_frequency_hz(&fitted);
    let p2_damping_ratio = damping_ratio(&fitted, model_p2_hz.unwrap_or(centre_hz));
    let residual_rms_db = NEPER_TO_DB * (ssr / m as f64).sqrt();
    let expected_residual_rms_db = NEPER_TO_DB * log_std;

    let finite = k.is_finite() && c.is_finite() && ssr.is_finite();
    let flags = FitFlags {
        no_clear_peak: !peak.is_clear(),
        heavily_damped: p2_damping_ratio > settings.heavy_damping_ratio,
        at_bound: !at_bound_params.is_empty(),
        fit_failed: !converged || !finite,
        poor_fit: residual_rms_db > settings.misfit_factor * expected_residual_rms_db,
    };
    let mut warnings = Vec::new();
    match peak.frequency_hz {
        None => warnings.push(format!(
            "no clear peak: the smoothed spectrum has no local maximum in {:.1}..{:.1} Hz; the \
             window was centred on the model's P2 at {start_p2_hz:.1} Hz",
            peak.search_hz.0, peak.search_hz.1
        )),
        Some(f) if flags.no_clear_peak => warnings.push(format!(
            "no clear peak: the peak at {f:.1} Hz stands {:.2} dB above its surroundings, below \
             the {:.2} dB needed",
            peak.prominence_db, peak.threshold_db
        )),
        Some(_) => {}
    }
    if flags.heavily_damped {
        warnings.push(format!(
            "heavily damped: the fitted P2 damping ratio {p2_damping_ratio:.3} exceeds {:.3}; \
             stiffness and damping trade off against the roughness slope",
            settings.heavy_damping_ratio
        ));
    }
    if flags.at_bound {
        warnings.push(format!(
            "at a bound: {} held at its bound (k'_f in {:.4e}..{:.4e} N/m^2, c'_f in \
             {:.4e}..{:.4e} N s/m^2)",
            at_bound_params.join(" and "),
            bounds[0].0.exp(),
            bounds[0].1.exp(),
            bounds[1].0.exp(),
            bounds[1].1.exp()
        ));
    }
    if flags.fit_failed {
        warnings.push(format!(
            "fit failed: Levenberg-Marquardt ended with {termination}"
        ));
    }
    if flags.poor_fit {
        warnings.push(format!(
            "poor fit: residual rms {residual_rms_db:.2} dB exceeds {:.1} x the expected \
             {expected_residual_rms_db:.2} dB; the model does not describe this spectrum",
            settings.misfit_factor
        ));
    }

    Ok(Identification {
        foundation_stiffness: k,
        foundation_damping: c,
        stiffness_std_error: k * cov[(0, 0)].sqrt(),
        damping_std_error: c * cov[(1, 1)].sqrt(),
        stiffness_damping_correlation: cov[(0, 1)] / (cov[(0, 0)] * cov[(1, 1)]).sqrt(),
        roughness_coefficients,
        roughness: fit.basis().clone(),
        roughness_reference_hz: reference_hz,
        speed_mps: spectrum.speed_mps,
        residual_rms_db,
        expected_residual_rms_db,
        iterations,
        evaluations,
        termination,
        converged,
        fit_window_hz,
        lines_used: m,
        detected_peak_hz: peak.frequency_hz,
        peak_prominence_db: peak.prominence_db,
        peak_threshold_db: peak.threshold_db,
        peak_search_hz: peak.search_hz,
        model_p2_hz,
        start_p2_hz,
        start_foundation_stiffness: k0,
        start_foundation_damping: c0,
        p2_damping_ratio,
        trustworthy: !flags.any(),
        flags,
        warnings,
        cano: peak.frequency_hz.map(|f| cano_estimate(model, f)),
    })
}

/// Covariance of (ln k'_f, ln c'_f) from the projected Jacobian `j` (m x 2) and the residual
/// sum of squares `ssr`, for line-to-line correlation `rho(lag)` of the log-PSD scatter.
///
/// The sandwich sigma^2 (J^T J)^-1 (J^T R J) (J^T J)^-1, with R the lines' correlation
/// matrix, is the covariance of the least-squares estimate under correlated scatter; it is
/// sigma^2 (J^T J)^-1 for independent lines. sigma^2 is estimated without bias from the
/// residuals: E[ssr] = sigma^2 tr((I - H) R), with H the projection onto the roughness
/// directions Q and the free Jacobian columns (m - rank - free parameters when R = I).
fn covariance(
    fit: &LogSpectrumFit,
    j: &DMatrix<f64>,
    ssr: f64,
    free: [bool; 2],
    rho: impl Fn(usize) -> f64,
) -> DMatrix<f64> {
    let m = j.nrows();
    let max_lag = (1..m)
        .take_while(|&lag| rho(lag) != 0.0)
        .last()
        .unwrap_or(0);
    let r_times = |a: &DMatrix<f64>| {
        DMatrix::from_fn(m, a.ncols(), |i, c| {
            let lo = i.saturating_sub(max_lag);
            let hi = (i + max_lag).min(m - 1);
            (lo..=hi).map(|k| rho(i.abs_diff(k)) * a[(k, c)]).sum()
        })
    };
    let inf = || DMatrix::from_element(2, 2, f64::INFINITY);
    let trace_r = m as f64;
    let q = fit.roughness_directions();
    let trace_qrq = (q.transpose() * r_times(q)).trace();
    let cols: Vec<usize> = (0..2).filter(|&p| free[p]).collect();
    let trace_jrj = if cols.is_empty() {
        0.0
    } else {
        let jf = j.select_columns(cols.iter());
        match (jf.transpose() * &jf).try_inverse() {
            Some(inv) => (inv * (jf.transpose() * r_times(&jf))).trace(),
            None => return inf(),
        }
    };
    let dof = trace_r - trace_qrq - trace_jrj;
    if dof <= 0.0 {
        return inf();
    }
    let sigma2 = ssr / dof;
    match (j.transpose() * j).try_inverse() {
        Some(inv) => &inv * (j.transpose() * r_times(j)) * &inv * sigma2,
        None => inf(),
    }
}

/// Median spacing of consecutive lines, Hz (the spacing of a Welch spectrum; the median
/// ignores a missing line).
fn line_spacing_hz(freq: &[f64]) -> f64 {
    let mut d: Vec<f64> = freq.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// Single-mass damping ratio of P2: Im K_c(w) / (2 K_c(0)), K_c = 1/(H_r + 1/k_H), at
/// `p2_hz` (Hz).
pub fn damping_ratio(model: &Model, p2_hz: f64) -> f64 {
    let kc = |omega: f64| 1.0 / (model.track.rail_receptance(omega) + 1.0 / model.track.k_h);
    kc(TAU * p2_hz).im / (2.0 * kc(0.0).re)
}
