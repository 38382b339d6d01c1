//! Identification of the foundation stiffness and damping from one ABA spectrum.

use crate::cano::{cano_estimate, CanoEstimate};
use crate::error::FitError;
use crate::peak::{detect_peak, p2_frequency_hz, PeakDetection};
use crate::problem::LogSpectrumFit;
use crate::roughness::{BandTerm, RoughnessBasis, RoughnessShape, MAX_ROUGHNESS_ORDER};
use crate::spectrum::AbaSpectrum;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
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
/// (the pair of [`railrough_dynamics::Track::foundation`]: k'_f in N/m^2 and c'_f in
/// N s/m^2 for Euler-Winkler, ballast stiffness N/m and damping N s/m per rail seat for the
/// layered tracks), which are the starting point.
///
/// The fit is repeated over a family of plausible roughness models and windows (see
/// [`identify`]). The defaults were chosen on a development set of 200 randomised sections
/// (moving-element simulations over tilted ISO 3095 limit roughness, one in three with a
/// corrugation line; `examples/identify_validation_fixtures.rs`) and checked on the two
/// committed sets of reference/identify-validation/ (`tests/identify_validation.rs`):
/// - windows 0.7 to 4 times the detected peak, and the variants in `window_variants`. Below
///   P2, |H| is close to w^2 times a constant and says little about the foundation; above P2
///   the rail's receptance carries the information. Where the roughness spectrum bends
///   near P2 (the extended ISO limit is flat in band level above 0.5 m and falls 2 dB per
///   band below), estimates from different windows disagree: their spread is part of the
///   reported uncertainty.
/// - roughness models: polynomials of order 1 to 3 with the band-step term
///   ([`BandTerm::Steps`]), broken power laws (a knot every sixth of an octave), and the
///   ISO 3095 limit shape with a free level and tilt, banded and smooth
///   ([`RoughnessShape`]); weighted per window by an information criterion with
///   `information_penalty` per parameter.
/// - a section is trusted only when its total relative standard error in stiffness is at
///   most `max_relative_std_error`, besides the usual flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct IdentifySettings {
    /// Fit window rule. With [`FitWindow::AroundPeak`] it is the reference window, whose fit
    /// gives the reported roughness, residual and termination; `window_variants` add the
    /// others. With [`FitWindow::Fixed`] only that window is fitted.
    pub window: FitWindow,
    /// Further windows, (lower, upper) multiples of the detected peak, fitted beside the
    /// reference window when it is [`FitWindow::AroundPeak`]; empty for the reference
    /// window alone.
    pub window_variants: Vec<(f64, f64)>,
    /// Candidate orders of the roughness polynomial in ln f, each 0 to 3, weighted by the
    /// information criterion in every window with the other roughness models. Order 0 is the paper's
    /// plain scale factor, which is biased when the roughness spectrum slopes near P2.
    pub roughness_orders: Vec<usize>,
    /// How the one-third-octave band structure of the roughness enters (see
    /// [`crate::roughness`]).
    pub roughness_bands: BandTerm,
    /// Knots per octave of the broken-power-law roughness candidates (order 1 with one slope
    /// change, [`RoughnessBasis::with_hinge`]) in every window, placed from a third of an
    /// octave inside its lower edge to a third of an octave inside its upper edge; 0 for
    /// none.
    pub hinge_knots_per_octave: f64,
    /// Fixed roughness shapes fitted with a free level and tilt (order 1 on top, no band
    /// term) beside the polynomials in every window.
    pub roughness_shapes: Vec<RoughnessShape>,
    /// A line standing this far (dB) above the median of its neighbours 4 to 12 lines away is
    /// a narrow line (corrugation, a tonal source) rather than broadband roughness: it and
    /// its 3 neighbours on each side (the Hann main lobe and leakage) are left out of every
    /// fit. Lines within 0.75 to 1.33 times the detected peak are never left out, as P2
    /// itself can be that sharp. 0 disables the test.
    pub narrow_line_db: f64,
    /// Peak search range as multiples of the model's P2 frequency.
    pub peak_search: (f64, f64),
    /// Width of the Hann smoothing kernel for peak detection, octaves.
    pub smoothing_octaves: f64,
    /// Minimum prominence of a clear peak in the smoothed spectrum, dB.
    pub min_peak_prominence_db: f64,
    /// Allowed range of the stiffness as multiples of the model's value.
    pub stiffness_bounds: (f64, f64),
    /// Allowed range of the damping as multiples of the model's value.
    pub damping_bounds: (f64, f64),
    /// Coarse start grid for the stiffness, multiples of the model's value (clipped to the
    /// bounds).
    pub stiffness_grid: Vec<f64>,
    /// Coarse start grid for the damping, multiples of the model's value (clipped to the
    /// bounds).
    pub damping_grid: Vec<f64>,
    /// P2 damping ratio above which the result is flagged as heavily damped.
    pub heavy_damping_ratio: f64,
    /// Residual rms, as a multiple of the expected periodogram scatter, above which the fit
    /// is flagged as poor.
    pub misfit_factor: f64,
    /// Largest total relative standard error of the stiffness (statistical and model parts
    /// combined) of a trusted result. 6 %: a calibrated error bar of 6 % keeps 90 % of the
    /// results within 10 %.
    pub max_relative_std_error: f64,
    /// Penalty per fitted parameter of the information criterion that weights the roughness
    /// models of a window ([`akaike_weights`]): 2 is Akaike's, ln(lines) about 4 here is
    /// Schwarz's. 8: simulated spectra carry small systematic misfits (leakage of the band
    /// steps, the moving load) that a weaker penalty keeps paying for with flexible models,
    /// whose scatter then hides good results. On the development set the share trusted was
    /// 59, 70, 81 and 85 % for penalties 2, 4, 6 and 8, with every trusted section within
    /// 12 % and the 2-sigma coverage at 98-99 % throughout.
    pub information_penalty: f64,
    /// Levenberg-Marquardt patience: at most patience x (free parameters + 1) evaluations.
    pub patience: usize,
}

impl Default for IdentifySettings {
    fn default() -> Self {
        IdentifySettings {
            window: FitWindow::default(),
            window_variants: DEFAULT_WINDOW_VARIANTS.to_vec(),
            roughness_orders: vec![1, 2, 3],
            roughness_bands: BandTerm::Steps,
            hinge_knots_per_octave: 6.0,
            roughness_shapes: vec![
                RoughnessShape::IsoLimitBands,
                RoughnessShape::IsoLimitSmooth,
            ],
            narrow_line_db: 6.0,
            peak_search: (0.4, 2.5),
            smoothing_octaves: 1.0 / 6.0,
            min_peak_prominence_db: 1.0,
            stiffness_bounds: (0.2, 5.0),
            damping_bounds: (0.1, 10.0),
            stiffness_grid: vec![0.5, 0.63, 0.79, 1.0, 1.26, 1.59, 2.0],
            damping_grid: vec![0.5, 1.0, 2.0],
            heavy_damping_ratio: 0.2,
            misfit_factor: 2.0,
            max_relative_std_error: 0.06,
            information_penalty: 8.0,
            patience: 100,
        }
    }
}

/// Default window variants beside 0.7 to 4 times the peak: the lower edge moved down and up,
/// the upper edge moved down and up.
pub const DEFAULT_WINDOW_VARIANTS: [(f64, f64); 4] =
    [(0.5, 4.0), (0.85, 4.0), (0.7, 3.0), (0.7, 5.0)];

impl IdentifySettings {
    /// The settings of one fit: the reference window, a polynomial of `order` with the band
    /// term, no other roughness model, no narrow-line test (the fit of earlier versions;
    /// the trust threshold on the standard error stays).
    pub fn single_model(order: usize) -> Self {
        IdentifySettings {
            window_variants: Vec::new(),
            roughness_orders: vec![order],
            hinge_knots_per_octave: 0.0,
            roughness_shapes: Vec::new(),
            narrow_line_db: 0.0,
            ..IdentifySettings::default()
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

fn around_peak(name: &'static str, lower: f64, upper: f64) -> Result<(), FitError> {
    positive(name, lower)?;
    if lower >= 1.0 {
        return Err(FitError::InvalidSetting {
            name,
            value: lower,
            allowed: "a lower edge in (0, 1)",
        });
    }
    if !(upper.is_finite() && upper > 1.0) {
        return Err(FitError::InvalidSetting {
            name,
            value: upper,
            allowed: "an upper edge finite and > 1",
        });
    }
    Ok(())
}

impl IdentifySettings {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), FitError> {
        match self.window {
            FitWindow::AroundPeak { lower, upper } => around_peak("window", lower, upper)?,
            FitWindow::Fixed { low_hz, high_hz } => range(
                "window.high_hz",
                (low_hz, high_hz),
                "both edges > 0 with low_hz < high_hz",
            )?,
        }
        for &(lower, upper) in &self.window_variants {
            around_peak("window_variants", lower, upper)?;
        }
        if self.roughness_orders.is_empty() {
            return Err(FitError::InvalidSetting {
                name: "roughness_orders",
                value: 0.0,
                allowed: "at least one order",
            });
        }
        for &order in &self.roughness_orders {
            if order > MAX_ROUGHNESS_ORDER {
                return Err(FitError::RoughnessOrderTooHigh {
                    order,
                    max: MAX_ROUGHNESS_ORDER,
                });
            }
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
        positive("max_relative_std_error", self.max_relative_std_error)?;
        for (name, value) in [
            ("hinge_knots_per_octave", self.hinge_knots_per_octave),
            ("narrow_line_db", self.narrow_line_db),
            ("information_penalty", self.information_penalty),
        ] {
            if !(value.is_finite() && (0.0..=100.0).contains(&value)) {
                return Err(FitError::InvalidSetting {
                    name,
                    value,
                    allowed: "finite, 0 to 100",
                });
            }
        }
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
#[serde(default)]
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
    /// The total relative standard error of the stiffness exceeds
    /// `max_relative_std_error`: the roughness models and windows disagree, or the
    /// spectrum holds too little information.
    pub uncertain: bool,
}

impl FitFlags {
    /// True when any flag is raised.
    pub fn any(&self) -> bool {
        self.no_clear_peak
            || self.heavily_damped
            || self.at_bound
            || self.fit_failed
            || self.poor_fit
            || self.uncertain
    }
}

/// One fit of the family that [`identify`] averages: one window, one roughness order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateFit {
    /// Fit window, Hz (lowest and highest line).
    pub window_hz: (f64, f64),
    /// Order of the roughness polynomial.
    pub roughness_order: usize,
    /// Knot of the broken power law, Hz, if this candidate has one.
    pub hinge_hz: Option<f64>,
    /// The fixed roughness shape under the polynomial, if any.
    pub shape: Option<RoughnessShape>,
    /// Stiffness and damping of this fit (units of [`Identification::foundation_stiffness`]
    /// and [`Identification::foundation_damping`]).
    pub stiffness: f64,
    pub damping: f64,
    /// Their statistical (Jacobian) standard errors, same units.
    pub stiffness_std_error: f64,
    pub damping_std_error: f64,
    /// Information-criterion weight of this roughness model among those fitted in the same
    /// window (they sum to 1 per window).
    pub weight: f64,
    /// Root-mean-square residual, dB.
    pub residual_rms_db: f64,
    /// True when Levenberg-Marquardt converged with both parameters inside their bounds.
    pub converged: bool,
}

/// Result of [`identify`] for one spectrum.
///
/// For an Euler-Winkler track the stiffness and damping are k'_f (N/m^2) and c'_f
/// (N s/m^2) per metre of rail; for the layered tracks (`two-layer`, `discrete`) the same
/// fields hold the ballast stiffness (N/m) and damping (N s/m) per rail seat
/// ([`railrough_dynamics::Track::foundation`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    /// Identified stiffness: k'_f, N/m^2 (or ballast stiffness, N/m). The model-averaged
    /// estimate: the geometric mean over the windows of each window's weighted mean over
    /// the roughness models.
    pub foundation_stiffness: f64,
    /// Identified damping: c'_f, N s/m^2 (or ballast damping, N s/m), averaged likewise.
    pub foundation_damping: f64,
    /// Total standard error of the stiffness, same units: the statistical part and the
    /// model part added in quadrature (in log parameters, then times the estimate).
    pub stiffness_std_error: f64,
    /// Total standard error of the damping, same units.
    pub damping_std_error: f64,
    /// 95 % interval of the stiffness, same units: exp(ln k +- 1.96 sigma_ln k).
    pub stiffness_interval_95: (f64, f64),
    /// 95 % interval of the damping, same units.
    pub damping_interval_95: (f64, f64),
    /// Statistical part of the stiffness standard error: the Jacobian sandwich
    /// sigma^2 (J^T J)^-1 J^T R J (J^T J)^-1 in log parameters (first-order delta method),
    /// with R the lines' correlation from [`AbaSpectrum::line_correlation`] and sigma^2 from
    /// the residuals, averaged over the candidate fits with their weights.
    pub stiffness_statistical_std_error: f64,
    /// Statistical part of the damping standard error.
    pub damping_statistical_std_error: f64,
    /// Model part of the stiffness standard error: the spread of the candidate fits (the
    /// weighted spread over the roughness orders within each window, and the spread of the
    /// window means).
    pub stiffness_model_std_error: f64,
    /// Model part of the damping standard error.
    pub damping_model_std_error: f64,
    /// Correlation between the ln stiffness and ln damping estimates (statistical part).
    pub stiffness_damping_correlation: f64,
    /// The candidate fits behind the estimate.
    pub candidates: Vec<CandidateFit>,
    /// Narrow lines (corrugation, tonal sources) found and left out of the fits, Hz.
    pub narrow_lines_hz: Vec<f64>,
    /// Roughness polynomial p_0..p_n of the reference fit (the reference window, its
    /// highest-weight order): ln S_delta,f(f) = sum_j p_j [ln(f/f_ref)]^j, where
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
    /// Root-mean-square residual of ln S_aa over the reference window, dB.
    pub residual_rms_db: f64,
    /// Expected rms scatter of one line of the log spectrum, dB: sqrt(psi'(n_averages)).
    pub expected_residual_rms_db: f64,
    /// Levenberg-Marquardt iterations (Jacobian evaluations), summed over all fits.
    pub iterations: usize,
    /// Residual evaluations, summed over all fits (the grids not included).
    pub evaluations: usize,
    /// Termination reason of the reference fit's last Levenberg-Marquardt stage.
    pub termination: String,
    /// True when the reference fit's Levenberg-Marquardt terminated successfully.
    pub converged: bool,
    /// Reference fit window, Hz.
    pub fit_window_hz: (f64, f64),
    /// Number of spectral lines in the reference window.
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
    /// Starting stiffness (the model file's), units of `foundation_stiffness`.
    pub start_foundation_stiffness: f64,
    /// Starting damping (the model file's), units of `foundation_damping`.
    pub start_foundation_damping: f64,
    /// Damping ratio of P2 of the fitted model: Im K_c(w_P2) / (2 K_c(0)) with K_c = 1/(H_r +
    /// 1/k_H) the dynamic stiffness under the wheel, the single-mass ratio c w_n/(2K).
    pub p2_damping_ratio: f64,
    /// True when no flag is raised: the stiffness can be believed within its interval.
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

/// One least-squares fit of the family: one window, one roughness basis.
struct SingleFit {
    fit: LogSpectrumFit,
    theta: [f64; 2],
    /// Covariance of theta (statistical part).
    cov: DMatrix<f64>,
    ssr: f64,
    free: [bool; 2],
    converged: bool,
    termination: String,
    iterations: usize,
    evaluations: usize,
    window_hz: (f64, f64),
    reference_hz: f64,
}

impl SingleFit {
    fn n_free(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }

    fn usable(&self) -> bool {
        self.converged
            && self.theta.iter().all(|t| t.is_finite())
            && self.ssr.is_finite()
            && (0..2).all(|p| self.cov[(p, p)].is_finite())
    }
}

/// The lines of `spectrum` in [low_hz, high_hz] (f > 0) that `keep` keeps.
fn window_lines(
    spectrum: &AbaSpectrum,
    keep: &[bool],
    low_hz: f64,
    high_hz: f64,
) -> (Vec<f64>, Vec<f64>) {
    spectrum
        .freq_hz
        .iter()
        .zip(&spectrum.psd)
        .zip(keep)
        .filter(|((&f, _), &k)| k && f >= low_hz && f <= high_hz && f > 0.0)
        .map(|((&f, &p), _)| (f, p))
        .unzip()
}

/// Lines of a Hann main lobe and its leakage on each side of a narrow line.
const NARROW_LINE_HALF_WIDTH: usize = 3;
/// Nearest and farthest neighbours (in lines) whose median is a line's background.
const NARROW_LINE_BACKGROUND: (usize, usize) = (4, 12);

/// Narrow lines of a spectrum: which lines to keep, and the frequencies (Hz) of the narrow
/// lines found. A line is narrow when its log PSD exceeds the median of its neighbours
/// [`NARROW_LINE_BACKGROUND`] lines away by `threshold_db`, outside `protect_hz`; it and
/// [`NARROW_LINE_HALF_WIDTH`] lines each side are dropped.
///
/// The median of both sides follows a straight or bending background without being pulled
/// by the line itself. With 30 averages one line of the log PSD scatters by 0.8 dB rms,
/// so 6 dB is over 7 standard deviations: pure scatter essentially never trips it, while a
/// sinusoid puts its band's power into about 1.5 lines, 10 dB or more above broadband
/// roughness of the same band level.
fn narrow_lines(
    freq_hz: &[f64],
    psd: &[f64],
    threshold_db: f64,
    protect_hz: (f64, f64),
) -> (Vec<bool>, Vec<f64>) {
    let n = freq_hz.len();
    let mut keep = vec![true; n];
    let mut found = Vec::new();
    if threshold_db <= 0.0 {
        return (keep, found);
    }
    let threshold = threshold_db / NEPER_TO_DB;
    let y: Vec<f64> = psd
        .iter()
        .map(|&p| if p > 0.0 { p.ln() } else { f64::NAN })
        .collect();
    let (near, far) = NARROW_LINE_BACKGROUND;
    for i in 0..n {
        if !y[i].is_finite() || (freq_hz[i] >= protect_hz.0 && freq_hz[i] <= protect_hz.1) {
            continue;
        }
        let mut around: Vec<f64> = (near..=far)
            .flat_map(|d| [i.checked_sub(d), Some(i + d).filter(|&j| j < n)])
            .flatten()
            .map(|j| y[j])
            .filter(|v| v.is_finite())
            .collect();
        if around.len() < far - near {
            continue;
        }
        around.sort_by(f64::total_cmp);
        let median = around[around.len() / 2];
        // NaN neighbours (zero PSD) do not stop a maximum.
        let local_max =
            (i.saturating_sub(1)..=(i + 1).min(n - 1)).all(|j| y[j] <= y[i] || y[j].is_nan());
        if y[i] - median > threshold && local_max {
            found.push(freq_hz[i]);
            // The main lobe and leakage, and beyond it every line still raised by a
            // third of the threshold (the skirt of a strong line), up to the background's
            // inner edge.
            let raised = |j: usize| y[j] - median > threshold / 3.0;
            let mut lo = i.saturating_sub(NARROW_LINE_HALF_WIDTH);
            while lo > 0 && i - lo < near && raised(lo - 1) {
                lo -= 1;
            }
            let mut hi = (i + NARROW_LINE_HALF_WIDTH).min(n - 1);
            while hi + 1 < n && hi - i < near && raised(hi + 1) {
                hi += 1;
            }
            keep[lo..=hi].iter_mut().for_each(|k| *k = false);
        }
    }
    (keep, found)
}

/// Fits the lines `freq`/`psd` with a roughness polynomial of `order` (and the band term of
/// `settings`): the reduced cost on the start grid, then Levenberg-Marquardt from its best
/// point, with the bounds enforced by fixing a parameter that leaves them and refitting the
/// other.
fn fit_single(
    model: &Model,
    spectrum: &AbaSpectrum,
    freq: &[f64],
    psd: &[f64],
    order: usize,
    hinge_hz: Option<f64>,
    shape: Option<RoughnessShape>,
    settings: &IdentifySettings,
    bounds: [(f64, f64); 2],
) -> Result<SingleFit, FitError> {
    let needed = order + 4 + usize::from(hinge_hz.is_some());
    if freq.len() < needed {
        return Err(FitError::TooFewBins {
            low_hz: freq.first().copied().unwrap_or(f64::NAN),
            high_hz: freq.last().copied().unwrap_or(f64::NAN),
            bins: freq.len(),
            needed,
        });
    }
    let window_hz = (freq[0], freq[freq.len() - 1]);
    let reference_hz = (window_hz.0 * window_hz.1).sqrt();
    let basis = RoughnessBasis::with_bands(
        order,
        reference_hz,
        window_hz,
        spectrum.speed_mps,
        line_spacing_hz(freq),
        if shape.is_some() {
            BandTerm::None
        } else {
            settings.roughness_bands
        },
    )?;
    let basis = match hinge_hz {
        Some(knot) => basis.with_hinge(knot),
        None => basis,
    };
    let basis = match shape {
        Some(shape) => basis.with_shape(shape, spectrum.speed_mps, line_spacing_hz(freq)),
        None => basis,
    };
    let fit = LogSpectrumFit::with_basis(model, freq, psd, basis)?;

    let (k0, c0) = model.track.foundation();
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
        termination = describe_termination(&report.termination);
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
    let (r, j) = fit.residuals_and_jacobian(theta);
    let ssr = r.norm_squared();
    let cov = covariance(&fit, &j, ssr, free, |lag| spectrum.correlation_at(lag));
    Ok(SingleFit {
        fit,
        theta,
        cov,
        ssr,
        free,
        converged,
        termination,
        iterations,
        evaluations,
        window_hz,
        reference_hz,
    })
}

/// The fits of one window, their Akaike weights, and the window's weighted mean and
/// variances of theta.
struct WindowFits {
    fits: Vec<SingleFit>,
    weights: Vec<f64>,
    mean: [f64; 2],
    statistical_var: [f64; 2],
    model_var: [f64; 2],
}

/// Information-criterion weights of the usable fits of one window (0 for the others):
/// w_i proportional to exp(-IC_i / 2).
///
/// IC_i = ssr_i / (g sigma^2) + penalty p_i (Akaike's criterion for penalty 2), with sigma^2 = psi'(n) the variance of one line of
/// the log spectrum, g = 1 + 2 sum_k rho_k the factor by which the lines' correlation
/// raises the variance of a smooth component (an extra smooth regressor removes g sigma^2
/// of pure scatter on average, not sigma^2), and p_i the roughness directions plus the free
/// foundation parameters (plus the knot of a broken power law, chosen from a grid).
fn akaike_weights(fits: &[SingleFit], spectrum: &AbaSpectrum, penalty: f64) -> Vec<f64> {
    let g = 1.0 + 2.0 * spectrum.line_correlation.iter().sum::<f64>();
    let sigma2 = spectrum.log_psd_std().powi(2);

    let aic: Vec<f64> = fits
        .iter()
        .map(|f| {
            if f.usable() {
                let knot = usize::from(f.fit.basis().hinge_hz.is_some());
                f.ssr / (g * sigma2) + penalty * (f.fit.n_roughness() + f.n_free() + knot) as f64
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let best = aic.iter().copied().fold(f64::INFINITY, f64::min);
    if !best.is_finite() {
        return vec![0.0; fits.len()];
    }
    let w: Vec<f64> = aic.iter().map(|a| (-(a - best) / 2.0).exp()).collect();
    let total: f64 = w.iter().sum();
    w.iter().map(|x| x / total).collect()
}

fn combine_window(
    fits: Vec<SingleFit>,
    spectrum: &AbaSpectrum,
    penalty: f64,
) -> Option<WindowFits> {
    let weights = akaike_weights(&fits, spectrum, penalty);
    if weights.iter().all(|&w| w == 0.0) {
        return None;
    }
    let mut mean = [0.0; 2];
    let mut statistical_var = [0.0; 2];
    for (f, &w) in fits.iter().zip(&weights) {
        if w > 0.0 {
            for p in 0..2 {
                mean[p] += w * f.theta[p];
                statistical_var[p] += w * f.cov[(p, p)];
            }
        }
    }
    // The statistical part is that of the highest-weight fit: the weighted mean of the
    // fits' variances would charge the scatter of flexible models that the criterion did
    // not choose twice (once here, once in the spread below).
    if let Some(best) = (0..fits.len()).max_by(|&a, &b| weights[a].total_cmp(&weights[b])) {
        for p in 0..2 {
            statistical_var[p] = fits[best].cov[(p, p)];
        }
    }
    let mut model_var = [0.0; 2];
    for (f, &w) in fits.iter().zip(&weights) {
        if w > 0.0 {
            for p in 0..2 {
                model_var[p] += w * (f.theta[p] - mean[p]).powi(2);
            }
        }
    }
    Some(WindowFits {
        fits,
        weights,
        mean,
        statistical_var,
        model_var,
    })
}

/// Identifies the support stiffness and damping of `model`'s track (k'_f and c'_f for an
/// Euler-Winkler track, the ballast's for the layered tracks; [`Model::with_foundation`])
/// from the ABA spectrum (paper Section 4).
///
/// Each fit is of ln S_aa(f) = 2 ln|H(2 pi f; k, c)| + roughness(ln f) by Levenberg-Marquardt
/// in (ln k, ln c), with the roughness model projected out (see [`LogSpectrumFit`]); all
/// other parameters come from `model`. The log parametrisation keeps both parameters
/// positive. Unweighted least squares is the right estimator: for an average of n
/// periodograms the log spectrum has the same variance psi'(n) ~ 1/n at every line
/// whatever the PSD level, and its constant mean offset psi(n) - ln n is absorbed by p_0.
///
/// Because the roughness spectrum is unknown, one fit with one roughness model would
/// carry that model's bias with a confidence that ignores it. So:
/// 1. the model's P2, the most prominent peak of the smoothed measured log spectrum within
///    `peak_search` times it, the narrow lines (corrugation) to leave out, and the windows
///    around that peak (the reference window and `window_variants`);
/// 2. in every window, one fit per roughness model (the orders of `roughness_orders`, the
///    broken power laws, the fixed shapes of `roughness_shapes`), weighted by an
///    information criterion ([`akaike_weights`]); the window's estimate is the weighted
///    mean of ln k and ln c, its statistical variance the Jacobian variance of the
///    highest-weight fit, and its model variance the weighted spread of the fits about the
///    mean (the between-model term of Buckland et al. 1997);
/// 3. the estimate is the mean over the windows; the statistical variance the mean of the
///    windows', the model variance the mean of theirs plus the spread of the window means;
/// 4. the total standard error sqrt(statistical + model) and the 95 % interval in log
///    parameters; flags, warnings, and the Cano et al. baseline.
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

    let start_p2_hz = p2_frequency_hz(model).ok_or_else(|| {
        let (low_hz, high_hz) = railrough_dynamics::p2::search_range_hz(model);
        FitError::NoModelResonance { low_hz, high_hz }
    })?;
    let log_std = spectrum.log_psd_std();
    let search_hz = (
        settings.peak_search.0 * start_p2_hz,
        settings.peak_search.1 * start_p2_hz,
    );
    let find_peak = |psd: &[f64]| {
        detect_peak(
            &spectrum.freq_hz,
            psd,
            search_hz,
            settings.smoothing_octaves,
            log_std,
            settings.min_peak_prominence_db,
        )
    };
    let peak: PeakDetection = find_peak(&spectrum.psd);
    let centre_hz = peak.frequency_hz.unwrap_or(start_p2_hz);
    let (keep, narrow_lines_hz) = narrow_lines(
        &spectrum.freq_hz,
        &spectrum.psd,
        settings.narrow_line_db,
        (0.75 * centre_hz, 1.33 * centre_hz),
    );
    let windows: Vec<(f64, f64)> = match settings.window {
        FitWindow::AroundPeak { lower, upper } => std::iter::once((lower, upper))
            .chain(settings.window_variants.iter().copied())
            .map(|(l, u)| (l * centre_hz, u * centre_hz))
            .collect(),
        FitWindow::Fixed { low_hz, high_hz } => vec![(low_hz, high_hz)],
    };

    let (k0, c0) = model.track.foundation();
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

    // Step 2: every window, every order. The reference window must give at least one fit;
    // a variant that cannot (too few lines) is left out.
    let mut window_fits: Vec<WindowFits> = Vec::new();
    let mut reference: Option<usize> = None;
    for (w, &(low_hz, high_hz)) in windows.iter().enumerate() {
        let (freq, psd) = window_lines(spectrum, &keep, low_hz, high_hz);
        let mut fits = Vec::new();
        let mut models: Vec<(usize, Option<f64>, Option<RoughnessShape>)> = settings
            .roughness_orders
            .iter()
            .map(|&o| (o, None, None))
            .chain(
                settings
                    .roughness_shapes
                    .iter()
                    .map(|&s| (1, None, Some(s))),
            )
            .collect();
        if settings.hinge_knots_per_octave > 0.0 {
            let (lo, hi) = (
                low_hz * 2f64.powf(1.0 / 3.0),
                high_hz * 2f64.powf(-1.0 / 3.0),
            );
            let steps = ((hi / lo).log2() * settings.hinge_knots_per_octave).floor();
            if steps >= 0.0 {
                for s in 0..=steps as usize {
                    let knot = lo * 2f64.powf(s as f64 / settings.hinge_knots_per_octave);
                    models.push((1, Some(knot), None));
                }
            }
        }
        for &(order, hinge, shape) in &models {
            match fit_single(
                model, spectrum, &freq, &psd, order, hinge, shape, settings, bounds,
            ) {
                Ok(f) => fits.push(f),
                // An order too high for the lines of this window; the others may fit.
                Err(FitError::TooFewBins { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        if fits.is_empty() {
            if w == 0 {
                let needed = settings.roughness_orders.iter().min().copied().unwrap_or(0) + 4;
                return Err(FitError::TooFewBins {
                    low_hz,
                    high_hz,
                    bins: freq.len(),
                    needed,
                });
            }
            continue;
        }
        // Without a usable fit in this window nothing is kept; for the reference window the
        // fallback below reports why.
        if let Some(c) = combine_window(fits, spectrum, settings.information_penalty) {
            if w == 0 {
                reference = Some(window_fits.len());
            }
            window_fits.push(c);
        }
    }
    // The reference fit for roughness, residual and termination: the reference window's
    // highest-weight fit, or (if no window had a usable fit) a plain fit of the reference
    // window with the lowest order, reported as failed.
    let reference_fit: SingleFit = match reference {
        Some(r) => {
            let wf = &window_fits[r];
            let best = (0..wf.fits.len())
                .max_by(|&a, &b| wf.weights[a].total_cmp(&wf.weights[b]))
                .unwrap_or(0);
            let f = &wf.fits[best];
            SingleFit {
                fit: f.fit.clone(),
                theta: f.theta,
                cov: f.cov.clone(),
                ssr: f.ssr,
                free: f.free,
                converged: f.converged,
                termination: f.termination.clone(),
                iterations: 0,
                evaluations: 0,
                window_hz: f.window_hz,
                reference_hz: f.reference_hz,
            }
        }
        None => {
            let (low_hz, high_hz) = windows[0];
            let (freq, psd) = window_lines(spectrum, &keep, low_hz, high_hz);
            let order = settings.roughness_orders.iter().min().copied().unwrap_or(1);
            fit_single(
                model, spectrum, &freq, &psd, order, None, None, settings, bounds,
            )?
        }
    };

    // Step 3: across windows.
    let usable: Vec<&WindowFits> = window_fits.iter().collect();
    let n_windows = usable.len();
    let (theta, statistical_var, model_var) = if n_windows == 0 {
        (
            reference_fit.theta,
            [reference_fit.cov[(0, 0)], reference_fit.cov[(1, 1)]],
            [0.0; 2],
        )
    } else {
        let nw = n_windows as f64;
        let mut theta = [0.0; 2];
        let mut stat = [0.0; 2];
        let mut model_v = [0.0; 2];
        for w in &usable {
            for p in 0..2 {
                theta[p] += w.mean[p] / nw;
                stat[p] += w.statistical_var[p] / nw;
                model_v[p] += w.model_var[p] / nw;
            }
        }
        if n_windows > 1 {
            for p in 0..2 {
                let spread: f64 = usable
                    .iter()
                    .map(|w| (w.mean[p] - theta[p]).powi(2))
                    .sum::<f64>()
                    / (nw - 1.0);
                model_v[p] += spread;
            }
        }
        (theta, stat, model_v)
    };
    let total_sd = [
        (statistical_var[0] + model_var[0]).sqrt(),
        (statistical_var[1] + model_var[1]).sqrt(),
    ];

    let iterations: usize = window_fits
        .iter()
        .flat_map(|w| w.fits.iter())
        .map(|f| f.iterations)
        .sum::<usize>()
        .max(reference_fit.iterations);
    let evaluations: usize = window_fits
        .iter()
        .flat_map(|w| w.fits.iter())
        .map(|f| f.evaluations)
        .sum::<usize>()
        .max(reference_fit.evaluations);
    let candidates: Vec<CandidateFit> = window_fits
        .iter()
        .flat_map(|w| w.fits.iter().zip(&w.weights))
        .map(|(f, &weight)| CandidateFit {
            window_hz: f.window_hz,
            roughness_order: f.fit.basis().order,
            hinge_hz: f.fit.basis().hinge_hz,
            shape: f.fit.basis().shape,
            stiffness: f.theta[0].exp(),
            damping: f.theta[1].exp(),
            stiffness_std_error: f.theta[0].exp() * f.cov[(0, 0)].sqrt(),
            damping_std_error: f.theta[1].exp() * f.cov[(1, 1)].sqrt(),
            weight,
            residual_rms_db: NEPER_TO_DB * (f.ssr / f.fit.len() as f64).sqrt(),
            converged: f.converged && f.free.iter().all(|&x| x),
        })
        .collect();

    let at_bound_params: Vec<&str> = (0..2)
        .filter(|&p| !reference_fit.free[p] || theta[p] <= bounds[p].0 || theta[p] >= bounds[p].1)
        .map(|p| ["stiffness", "damping"][p])
        .collect();
    let m = reference_fit.fit.len();
    let ssr = reference_fit.ssr;
    let cov = &reference_fit.cov;
    let k = theta[0].exp();
    let c = theta[1].exp();
    let mut roughness_coefficients = reference_fit
        .fit
        .roughness_coefficients(reference_fit.theta);
    roughness_coefficients[0] -= spectrum.log_psd_bias();

    let fitted = model.with_foundation(k, c);
    let model_p2_hz = p2_frequency_hz(&fitted);
    let p2_damping_ratio = damping_ratio(&fitted, model_p2_hz.unwrap_or(centre_hz));
    let residual_rms_db = NEPER_TO_DB * (ssr / m as f64).sqrt();
    let expected_residual_rms_db = NEPER_TO_DB * log_std;
    // The standard error of ln k is the relative standard error of k (delta method).
    let relative_sd = total_sd[0];

    let finite = k.is_finite() && c.is_finite() && ssr.is_finite();
    let flags = FitFlags {
        no_clear_peak: !peak.is_clear(),
        heavily_damped: p2_damping_ratio > settings.heavy_damping_ratio,
        at_bound: !at_bound_params.is_empty(),
        fit_failed: !reference_fit.converged || !finite || n_windows == 0,
        poor_fit: residual_rms_db > settings.misfit_factor * expected_residual_rms_db,
        // NaN (no usable fit) counts as uncertain.
        uncertain: relative_sd.is_nan() || relative_sd > settings.max_relative_std_error,
    };
    let (stiffness_key, damping_key) = model.track.foundation_keys();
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
            "at a bound: {} held at its bound ({stiffness_key} in {:.4e}..{:.4e}, \
             {damping_key} in {:.4e}..{:.4e})",
            at_bound_params.join(" and "),
            bounds[0].0.exp(),
            bounds[0].1.exp(),
            bounds[1].0.exp(),
            bounds[1].1.exp()
        ));
    }
    if flags.fit_failed {
        warnings.push(format!(
            "fit failed: Levenberg-Marquardt ended with {}",
            reference_fit.termination
        ));
    }
    if flags.poor_fit {
        warnings.push(format!(
            "poor fit: residual rms {residual_rms_db:.2} dB exceeds {:.1} x the expected \
             {expected_residual_rms_db:.2} dB; the model does not describe this spectrum",
            settings.misfit_factor
        ));
    }
    if flags.uncertain {
        warnings.push(format!(
            "uncertain: the stiffness standard error is {:.1} % ({:.1} % statistical, {:.1} % \
             from the spread over {} roughness model(s) and {n_windows} window(s)), above the \
             {:.1} % a trusted result may have",
            100.0 * relative_sd,
            100.0 * statistical_var[0].sqrt(),
            100.0 * model_var[0].sqrt(),
            settings.roughness_orders.len(),
            100.0 * settings.max_relative_std_error
        ));
    }
    let interval = |t: f64, sd: f64| ((t - Z_95 * sd).exp(), (t + Z_95 * sd).exp());

    Ok(Identification {
        foundation_stiffness: k,
        foundation_damping: c,
        stiffness_std_error: k * total_sd[0],
        damping_std_error: c * total_sd[1],
        stiffness_interval_95: interval(theta[0], total_sd[0]),
        damping_interval_95: interval(theta[1], total_sd[1]),
        stiffness_statistical_std_error: k * statistical_var[0].sqrt(),
        damping_statistical_std_error: c * statistical_var[1].sqrt(),
        stiffness_model_std_error: k * model_var[0].sqrt(),
        damping_model_std_error: c * model_var[1].sqrt(),
        stiffness_damping_correlation: cov[(0, 1)] / (cov[(0, 0)] * cov[(1, 1)]).sqrt(),
        candidates,
        narrow_lines_hz,
        roughness_coefficients,
        roughness: reference_fit.fit.basis().clone(),
        roughness_reference_hz: reference_fit.reference_hz,
        speed_mps: spectrum.speed_mps,
        residual_rms_db,
        expected_residual_rms_db,
        iterations,
        evaluations,
        termination: reference_fit.termination.clone(),
        converged: reference_fit.converged,
        fit_window_hz: reference_fit.window_hz,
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

/// Two-sided 95 % quantile of the standard normal distribution.
const Z_95: f64 = 1.959_963_984_540_054;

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

/// Why the Levenberg-Marquardt fit stopped, in words for reports (`converged: relative
/// change of the residual below ftol`, not the solver's debug form).
fn describe_termination(t: &TerminationReason) -> String {
    match t {
        TerminationReason::Converged { ftol, xtol } => match (ftol, xtol) {
            (true, true) => "converged (residual and parameters settled)".into(),
            (true, false) => "converged (residual settled)".into(),
            (false, true) => "converged (parameters settled)".into(),
            (false, false) => "converged".into(),
        },
        TerminationReason::ResidualsZero => "converged (residuals zero)".into(),
        TerminationReason::Orthogonal => "converged (residuals orthogonal to the Jacobian)".into(),
        TerminationReason::LostPatience => "stopped: iteration limit reached".into(),
        TerminationReason::NoImprovementPossible(why) => {
            format!("stopped: no further improvement possible ({why})")
        }
        TerminationReason::Numerical(why) => format!("stopped: numerical failure ({why})"),
        TerminationReason::User(why) => format!("stopped: {why}"),
        TerminationReason::NoParameters => "not run: no free parameters".into(),
        TerminationReason::NoResiduals => "not run: no residuals".into(),
        TerminationReason::WrongDimensions(why) => format!("not run: {why}"),
    }
}

#[cfg(test)]
mod termination_tests {
    use super::*;

    #[test]
    fn termination_reads_as_words_not_debug_output() {
        let t = describe_termination(&TerminationReason::Converged {
            ftol: true,
            xtol: false,
        });
        assert_eq!(t, "converged (residual settled)");
        assert!(!describe_termination(&TerminationReason::LostPatience).contains('{'));
    }
}
