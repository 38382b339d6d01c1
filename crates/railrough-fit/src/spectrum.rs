//! The measured input: a one-sided axle-box acceleration PSD, however it was estimated.

use crate::error::FitError;
use serde::{Deserialize, Serialize};

/// One-sided axle-box acceleration spectrum of one track section.
///
/// Typically a Welch average of 30 Hann-windowed segments of 8 m (paper Section 4.1); the
/// identification does not depend on how it was estimated, only on `n_averages` for the
/// expected scatter of its logarithm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AbaSpectrum {
    /// Frequencies of the spectral lines, Hz (not rad/s), >= 0 and strictly increasing.
    pub freq_hz: Vec<f64>,
    /// One-sided PSD of the axle-box acceleration at `freq_hz`, (m/s^2)^2/Hz, >= 0.
    pub psd: Vec<f64>,
    /// Vehicle speed over the section, m/s (converts frequency f to wavenumber f/v).
    pub speed_mps: f64,
    /// Number of periodograms averaged into `psd`; the variance of ln(psd) per line is about
    /// 1/n_averages (exactly the trigamma function psi'(n) for independent segments).
    pub n_averages: usize,
    /// Correlation of the scatter of ln(psd) between a line and its k-th neighbour, for
    /// k = 1, 2, ...; empty for independent lines. A windowed periodogram's neighbouring lines
    /// share power: for Hann segments on their own DFT lines it is [`HANN_LINE_CORRELATION`].
    /// The standard errors of [`crate::identify`] account for it.
    #[serde(default)]
    pub line_correlation: Vec<f64>,
}

/// Correlation of neighbouring lines of a Hann-windowed periodogram (and of a Welch average
/// of them), at lags 1 and 2; zero beyond.
///
/// A Hann-windowed DFT is X_k = Y_k/2 - (Y_(k-1) + Y_(k+1))/4 in terms of the rectangular
/// DFT Y, whose lines are independent for a smooth spectrum. So the coefficients at lags 1
/// and 2 correlate by -(1/4)/(3/8) = -2/3 and (1/16)/(3/8) = 1/6, and the periodogram
/// ordinates |X_k|^2 (complex Gaussian) by the squares: 4/9 and 1/36.
pub const HANN_LINE_CORRELATION: [f64; 2] = [4.0 / 9.0, 1.0 / 36.0];

impl AbaSpectrum {
    /// Checks lengths, finiteness, ordering, signs, speed and averages.
    pub fn validate(&self) -> Result<(), FitError> {
        if self.freq_hz.len() != self.psd.len() {
            return Err(FitError::LengthMismatch {
                freq: self.freq_hz.len(),
                psd: self.psd.len(),
            });
        }
        for (index, &value) in self.freq_hz.iter().enumerate() {
            if !value.is_finite() {
                return Err(FitError::NonFinite {
                    what: "frequency",
                    index,
                    value,
                });
            }
            let previous = if index == 0 {
                None
            } else {
                Some(self.freq_hz[index - 1])
            };
            if value < 0.0 || previous.is_some_and(|p| value <= p) {
                return Err(FitError::FrequenciesNotIncreasing {
                    index,
                    value,
                    previous: previous.unwrap_or(0.0),
                });
            }
        }
        for (index, &value) in self.psd.iter().enumerate() {
            if !value.is_finite() {
                return Err(FitError::NonFinite {
                    what: "PSD",
                    index,
                    value,
                });
            }
            if value < 0.0 {
                return Err(FitError::NegativePsd { index, value });
            }
        }
        if !(self.speed_mps.is_finite() && self.speed_mps > 0.0) {
            return Err(FitError::InvalidSpeed {
                speed_mps: self.speed_mps,
            });
        }
        if self.n_averages == 0 {
            return Err(FitError::NoAverages);
        }
        for (index, &value) in self.line_correlation.iter().enumerate() {
            if !(value.is_finite() && value.abs() < 1.0) {
                return Err(FitError::InvalidLineCorrelation {
                    lag: index + 1,
                    value,
                });
            }
        }
        Ok(())
    }

    /// Standard deviation of ln(psd) at one line, nepers: sqrt(psi'(n_averages)), the exact
    /// value for an average of independent exponential periodogram ordinates (chi-square with
    /// 2 n_averages degrees of freedom, divided by its mean).
    pub fn log_psd_std(&self) -> f64 {
        trigamma(self.n_averages as f64).sqrt()
    }

    /// Correlation of the log-PSD scatter of two lines `lag` apart (1 at lag 0).
    pub fn correlation_at(&self, lag: usize) -> f64 {
        if lag == 0 {
            1.0
        } else {
            self.line_correlation.get(lag - 1).copied().unwrap_or(0.0)
        }
    }

    /// Mean of ln(psd / true PSD) for the same chi-square model, nepers: psi(n) - ln n, about
    /// -1/(2n). The fit absorbs it in the roughness constant; [`crate::Identification`] removes it.
    pub fn log_psd_bias(&self) -> f64 {
        let n = self.n_averages as f64;
        digamma(n) - n.ln()
    }
}

/// Digamma function psi(x) for x > 0: the recurrence psi(x) = psi(x+1) - 1/x up to x >= 10,
/// then the asymptotic (Bernoulli) series to the x^-10 term, whose truncation error there is
/// about 2e-14.
pub(crate) fn digamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 10.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    let series = x2
        * (1.0 / 12.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 252.0 - x2 * (1.0 / 240.0 - x2 / 132.0))));
    acc + x.ln() - 0.5 / x - series
}

/// Trigamma function psi'(x) for x > 0 (same scheme as [`digamma`], series to x^-11).
pub(crate) fn trigamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 10.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    let series = x2 / x
        * (1.0 / 6.0 - x2 * (1.0 / 30.0 - x2 * (1.0 / 42.0 - x2 * (1.0 / 30.0 - 5.0 * x2 / 66.0))));
    acc + 1.0 / x + 0.5 * x2 + series
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygamma_matches_closed_forms() {
        // psi(1) = -Euler gamma, psi'(1) = pi^2/6, psi(1/2) = -gamma - 2 ln 2 and
        // psi'(1/2) = pi^2/2; the series is good to ~1e-13 after the recurrence, and the
        // recurrence adds rounding of the same order.
        let gamma = 0.577_215_664_901_532_9;
        let pi2 = std::f64::consts::PI.powi(2);
        assert!((digamma(1.0) + gamma).abs() < 1e-12);
        assert!((trigamma(1.0) - pi2 / 6.0).abs() < 1e-12);
        assert!((digamma(0.5) + gamma + 2.0 * 2f64.ln()).abs() < 1e-12);
        assert!((trigamma(0.5) - pi2 / 2.0).abs() < 1e-12);
        // The recurrence identity psi(x+1) = psi(x) + 1/x across the x = 10 switch.
        assert!((digamma(10.5) - digamma(9.5) - 1.0 / 9.5).abs() < 1e-12);
        assert!((trigamma(10.5) - trigamma(9.5) + 1.0 / (9.5 * 9.5)).abs() < 1e-12);
    }
}
