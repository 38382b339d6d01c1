//! The least-squares problem in log magnitude, with the roughness polynomial projected out.
//!
//! Residual at line i (nepers):
//!
//! r_i = ln S_aa(f_i) - [2 ln|H(2 pi f_i; k'_f, c'_f)| + sum_j p_j x_i^j],  x_i = ln(f_i/f_ref).
//!
//! The roughness polynomial enters linearly through a basis A (x_i^j) that does not depend on
//! the foundation parameters theta = (ln k'_f, ln c'_f). Variable projection therefore is
//! exact and cheap: for given theta the best p is the linear least-squares solution, the
//! residual becomes r(theta) = P (y - g(theta)) with the fixed projector P = I - Q Q^T onto
//! the complement of A's columns (A = QR), and its Jacobian is exactly -P dg/dtheta (no
//! Kaufman approximation is needed because dA/dtheta = 0). The reduced problem has two
//! parameters whatever the roughness order, needs no starting values for p, and has the same
//! minimiser as the joint problem. Its Gauss-Newton covariance for theta equals the theta
//! block of the joint problem's covariance (the Schur complement of the joint normal
//! matrix is G^T P G), so the standard errors are those of the joint fit.

use crate::error::FitError;
use crate::sensitivity::log_magnitude_with_wheel;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use railrough_dynamics::{wheel_receptance, Model};
use std::f64::consts::TAU;

/// Highest supported order of the roughness polynomial in ln f.
pub const MAX_ROUGHNESS_ORDER: usize = 3;

/// The fit of 2 ln|H| plus a polynomial in ln f to a log spectrum over a set of lines.
#[derive(Debug, Clone)]
pub struct LogSpectrumFit {
    model: Model,
    omega: Vec<f64>,
    wheel: Vec<Complex64>,
    ln_psd: DVector<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    reference_hz: f64,
}

impl LogSpectrumFit {
    /// Sets up the fit over the lines `freq_hz` (Hz, > 0) with PSD values `psd` (> 0,
    /// (m/s^2)^2/Hz), a roughness polynomial of `roughness_order` in x = ln(f/`reference_hz`),
    /// and every model parameter except the foundation taken from `model`.
    pub fn new(
        model: &Model,
        freq_hz: &[f64],
        psd: &[f64],
        roughness_order: usize,
        reference_hz: f64,
    ) -> Result<Self, FitError> {
        if roughness_order > MAX_ROUGHNESS_ORDER {
            return Err(FitError::RoughnessOrderTooHigh {
                order: roughness_order,
                max: MAX_ROUGHNESS_ORDER,
            });
        }
        if freq_hz.len() != psd.len() {
            return Err(FitError::LengthMismatch {
                freq: freq_hz.len(),
                psd: psd.len(),
            });
        }
        for (&f, &p) in freq_hz.iter().zip(psd) {
            if !(p > 0.0 && p.is_finite() && f > 0.0 && f.is_finite()) {
                return Err(FitError::NonPositivePsdInWindow {
                    freq_hz: f,
                    value: p,
                });
            }
        }
        let n_linear = roughness_order + 1;
        let needed = n_linear + 3;
        if freq_hz.len() < needed {
            return Err(FitError::TooFewBins {
                low_hz: freq_hz.first().copied().unwrap_or(f64::NAN),
                high_hz: freq_hz.last().copied().unwrap_or(f64::NAN),
                bins: freq_hz.len(),
                needed,
            });
        }
        let m = freq_hz.len();
        let basis = DMatrix::from_fn(m, n_linear, |i, j| {
            (freq_hz[i] / reference_hz).ln().powi(j as i32)
        });
        let qr = basis.qr();
        let omega: Vec<f64> = freq_hz.iter().map(|&f| TAU * f).collect();
        Ok(LogSpectrumFit {
            model: *model,
            wheel: omega
                .iter()
                .map(|&w| wheel_receptance(&model.vehicle, w))
                .collect(),
            omega,
            ln_psd: DVector::from_iterator(m, psd.iter().map(|p| p.ln())),
            q: qr.q(),
            r: qr.r(),
            reference_hz,
        })
    }

    /// Number of spectral lines in the fit.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Always false: [`LogSpectrumFit::new`] refuses an empty set of lines.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Number of roughness coefficients (order + 1).
    pub fn n_roughness(&self) -> usize {
        self.q.ncols()
    }

    /// Reference frequency f_ref of the roughness polynomial, Hz.
    pub fn reference_hz(&self) -> f64 {
        self.reference_hz
    }

    /// ln S_aa - 2 ln|H| at each line, and d(2 ln|H|)/d theta (m x 2), at
    /// theta = (ln k'_f, ln c'_f).
    fn terms(&self, theta: [f64; 2]) -> (DVector<f64>, DMatrix<f64>) {
        let model = self.model.with_foundation(theta[0].exp(), theta[1].exp());
        let m = self.len();
        let mut y_minus_g = DVector::zeros(m);
        let mut dg = DMatrix::zeros(m, 2);
        for i in 0..m {
            let s = log_magnitude_with_wheel(&model, self.wheel[i], self.omega[i]);
            y_minus_g[i] = self.ln_psd[i] - 2.0 * s.ln_abs_h;
            dg[(i, 0)] = 2.0 * s.d_ln_stiffness;
            dg[(i, 1)] = 2.0 * s.d_ln_damping;
        }
        (y_minus_g, dg)
    }

    fn project(&self, v: &DVector<f64>) -> DVector<f64> {
        v - &self.q * (self.q.transpose() * v)
    }

    /// Projected residuals and their Jacobian with respect to (ln k'_f, ln c'_f), both in
    /// nepers, at theta = (ln k'_f, ln c'_f): r = P (y - g), J = -P dg/dtheta.
    pub fn residuals_and_jacobian(&self, theta: [f64; 2]) -> (DVector<f64>, DMatrix<f64>) {
        let (y_minus_g, dg) = self.terms(theta);
        let r = self.project(&y_minus_g);
        let j = -(&dg - &self.q * (self.q.transpose() * &dg));
        (r, j)
    }

    /// Projected residuals (nepers) at theta = (ln k'_f, ln c'_f).
    pub fn residuals(&self, theta: [f64; 2]) -> DVector<f64> {
        self.project(&self.terms(theta).0)
    }

    /// Half the residual sum of squares at theta (the LM objective).
    pub fn cost(&self, theta: [f64; 2]) -> f64 {
        0.5 * self.residuals(theta).norm_squared()
    }

    /// Best roughness coefficients p_0..p_n at theta (ln S_aa units, nepers, per power of
    /// ln(f/f_ref)), from R p = Q^T (y - g).
    pub fn roughness_coefficients(&self, theta: [f64; 2]) -> Vec<f64> {
        let rhs = self.q.transpose() * self.terms(theta).0;
        self.r
            .solve_upper_triangular(&rhs)
            .map(|p| p.iter().copied().collect())
            .unwrap_or_else(|| vec![f64::NAN; self.n_roughness()])
    }
}
