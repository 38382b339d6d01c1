//! Data windows.

use std::f64::consts::PI;

/// The data window applied to each segment before its DFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Window {
    /// Rectangular window (all ones), scipy's `'boxcar'`; the default of
    /// `scipy.signal.periodogram`.
    #[default]
    Boxcar,
    /// Periodic Hann window, see [`hann`].
    Hann,
}

impl Window {
    /// The `n` window coefficients (dimensionless).
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        match self {
            Window::Boxcar => vec![1.0; n],
            Window::Hann => hann(n),
        }
    }
}

/// The periodic ("DFT-even") Hann window of `n` points:
/// `w[i] = 0.5 - 0.5 cos(2 pi i / n) = sin^2(pi i / n)`.
///
/// This is `scipy.signal.get_window('hann', n)` (`fftbins=True`), the window that
/// `scipy.signal.welch(..., window='hann')` applies: the first `n` points of the symmetric
/// window of `n + 1` points. As in scipy, `hann(1)` is `[1.0]` and `hann(0)` is empty.
///
/// The `sin^2` form is used because it keeps full relative precision near the window's
/// ends, where `0.5 - 0.5 cos` cancels; the two agree with scipy to a few ulps of 1.
pub fn hann(n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![1.0];
    }
    let step = PI / n as f64;
    (0..n)
        .map(|i| {
            let s = (step * i as f64).sin();
            s * s
        })
        .collect()
}
