//! One-sided power spectral densities: periodogram and Welch's method.

use std::collections::HashMap;
use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

use crate::error::{check_finite, check_fs};
use crate::window::{hann, Window};
use crate::SignalError;

/// Trend removed from each segment before windowing, as scipy's `detrend` argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Detrend {
    /// No detrending (`detrend=False`).
    None,
    /// Subtract the segment mean (`detrend='constant'`, scipy's default).
    #[default]
    Constant,
    /// Subtract the least-squares straight line through the segment (`detrend='linear'`).
    Linear,
}

/// A one-sided power spectral density on the DFT bins of one segment length.
///
/// Bin `k` lies at `freq_hz[k] = k * fs / n` for `k = 0 ..= n / 2`, where `n` is the
/// segment length in samples. For a signal in unit U, `density` is in U^2/Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies in Hz (cycles per second, not rad/s), ascending from 0.
    pub freq_hz: Vec<f64>,
    /// One-sided density in U^2/Hz, one value per entry of `freq_hz`.
    pub density: Vec<f64>,
}

/// The frequencies in Hz of the `n / 2 + 1` one-sided DFT bins of `n` samples at `fs_hz`.
///
/// Computed as numpy's `rfftfreq(n, 1 / fs)` computes them, so they match scipy's to the
/// last bit in practice.
pub fn one_sided_freqs(n: usize, fs_hz: f64) -> Vec<f64> {
    let df = 1.0 / (n as f64 * (1.0 / fs_hz));
    (0..=n / 2).map(|k| k as f64 * df).collect()
}

/// What one FFT length needs: the plan, its Hann window and the window's power sum.
struct Plan {
    fft: Arc<dyn RealToComplex<f64>>,
    window: Vec<f64>,
    window_sum_sq: f64,
}

/// The working buffers of one transform, reused between calls.
#[derive(Default)]
struct Scratch {
    input: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    fft: Vec<Complex<f64>>,
}

/// Hann-windowed one-sided periodograms, planned once per segment length and run many times.
///
/// Distance-aligned segments at varying speed have varying sample counts, so the FFT plan
/// and the Hann window are cached per length; the working buffers are shared. After the
/// first call for a length, [`Periodogram::psd_into`] does not allocate (provided `out`
/// has the capacity).
///
/// The density of a segment `x` of `n` samples with Hann window `w` is
/// `P_k = c_k |X_k|^2 / (fs sum_i w_i^2)` with `X_k = sum_i w_i d_i e^(-2 pi i j k / n)`,
/// `d` the detrended segment, and `c_k = 2` for `0 < k < n/2`, `c_k = 1` for `k = 0` and,
/// for even `n`, `k = n/2`. That is
/// `scipy.signal.periodogram(x, fs, window='hann', detrend=..., scaling='density')`.
pub struct Periodogram {
    planner: RealFftPlanner<f64>,
    plans: HashMap<usize, Plan>,
    scratch: Scratch,
}

impl Default for Periodogram {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for Periodogram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut lengths: Vec<_> = self.plans.keys().copied().collect();
        lengths.sort_unstable();
        f.debug_struct("Periodogram")
            .field("planned_lengths", &lengths)
            .finish()
    }
}

impl Periodogram {
    /// An empty planner; plans are made on first use of each length.
    pub fn new() -> Self {
        Self {
            planner: RealFftPlanner::new(),
            plans: HashMap::new(),
            scratch: Scratch::default(),
        }
    }

    /// The Hann-windowed one-sided density of `x` sampled at `fs_hz`, with its frequencies.
    ///
    /// # Errors
    /// [`SignalError::EmptyInput`], [`SignalError::NonFinite`],
    /// [`SignalError::InvalidSampleRate`].
    pub fn psd(&mut self, x: &[f64], fs_hz: f64, detrend: Detrend) -> Result<Psd, SignalError> {
        let mut density = Vec::with_capacity(x.len() / 2 + 1);
        self.psd_into(x, fs_hz, detrend, &mut density)?;
        Ok(Psd {
            freq_hz: one_sided_freqs(x.len(), fs_hz),
            density,
        })
    }

    /// As [`Periodogram::psd`], but writes only the density into `out` (cleared first;
    /// `x.len() / 2 + 1` values, bin `k` at `k * fs_hz / x.len()` Hz).
    ///
    /// # Errors
    /// As [`Periodogram::psd`]; `out` is left empty on error.
    pub fn psd_into(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        detrend: Detrend,
        out: &mut Vec<f64>,
    ) -> Result<(), SignalError> {
        out.clear();
        check_finite("signal", x)?;
        check_fs(fs_hz)?;
        out.resize(x.len() / 2 + 1, 0.0);
        let plan = plan_for(&mut self.planner, &mut self.plans, x.len());
        accumulate_density(
            plan.fft.as_ref(),
            Some(&plan.window),
            plan.window_sum_sq,
            x,
            fs_hz,
            detrend,
            &mut self.scratch,
            out,
        );
        Ok(())
    }

    /// Welch's averaged Hann periodogram, reusing this planner's plans; see [`welch`].
    ///
    /// # Errors
    /// As [`welch`].
    pub fn welch(
        &mut self,
        x: &[f64],
        fs_hz: f64,
        nperseg: usize,
        noverlap: usize,
        detrend: Detrend,
    ) -> Result<Psd, SignalError> {
        check_finite("signal", x)?;
        check_fs(fs_hz)?;
        if nperseg == 0 {
            return Err(SignalError::ZeroSegmentSamples);
        }
        if nperseg > x.len() {
            return Err(SignalError::SegmentLongerThanSignal {
                nperseg,
                len: x.len(),
            });
        }
        if noverlap >= nperseg {
            return Err(SignalError::OverlapTooLarge { noverlap, nperseg });
        }
        let step = nperseg - noverlap;
        // scipy's segment count: trailing samples that do not fill a segment are dropped.
        let n_segments = (x.len() - noverlap) / step;
        let plan = plan_for(&mut self.planner, &mut self.plans, nperseg);
        let mut density = vec![0.0; nperseg / 2 + 1];
        for s in 0..n_segments {
            let start = s * step;
            accumulate_density(
                plan.fft.as_ref(),
                Some(&plan.window),
                plan.window_sum_sq,
                &x[start..start + nperseg],
                fs_hz,
                detrend,
                &mut self.scratch,
                &mut density,
            );
        }
        let inv = 1.0 / n_segments as f64;
        density.iter_mut().for_each(|p| *p *= inv);
        Ok(Psd {
            freq_hz: one_sided_freqs(nperseg, fs_hz),
            density,
        })
    }
}

fn plan_for<'a>(
    planner: &mut RealFftPlanner<f64>,
    plans: &'a mut HashMap<usize, Plan>,
    n: usize,
) -> &'a Plan {
    plans.entry(n).or_insert_with(|| {
        let window = hann(n);
        Plan {
            fft: planner.plan_fft_forward(n),
            window_sum_sq: window.iter().map(|w| w * w).sum(),
            window,
        }
    })
}

/// Adds the one-sided density of one segment to `out` (length `x.len() / 2 + 1`).
///
/// `window = None` is the boxcar, with power sum `x.len()`. Inputs are validated by the
/// callers.
fn accumulate_density(
    fft: &dyn RealToComplex<f64>,
    window: Option<&[f64]>,
    window_sum_sq: f64,
    x: &[f64],
    fs_hz: f64,
    detrend: Detrend,
    scratch: &mut Scratch,
    out: &mut [f64],
) {
    let n = x.len();
    debug_assert_eq!(out.len(), n / 2 + 1);
    let input = &mut scratch.input;
    input.clear();
    input.extend_from_slice(x);
    remove_trend(input, detrend);
    if let Some(w) = window {
        input.iter_mut().zip(w).for_each(|(v, w)| *v *= w);
    }
    scratch.spectrum.resize(n / 2 + 1, Complex::default());
    scratch
        .fft
        .resize(fft.get_scratch_len(), Complex::default());
    fft.process_with_scratch(input, &mut scratch.spectrum, &mut scratch.fft)
        .expect("buffer lengths are set from the plan's length");

    let scale = 1.0 / (fs_hz * window_sum_sq);
    // DC and, for even n, the Nyquist bin have no mirror image among the negative
    // frequencies, so only the bins between them carry twice their power.
    let nyquist = if n % 2 == 0 { n / 2 } else { usize::MAX };
    for (k, (p, c)) in out.iter_mut().zip(&scratch.spectrum).enumerate() {
        let sides = if k == 0 || k == nyquist { 1.0 } else { 2.0 };
        *p += sides * scale * c.norm_sqr();
    }
}

/// Removes the trend in place, as `scipy.signal.detrend` does.
fn remove_trend(v: &mut [f64], detrend: Detrend) {
    let n = v.len();
    match detrend {
        Detrend::None => {}
        Detrend::Constant => {
            let mean = v.iter().sum::<f64>() / n as f64;
            v.iter_mut().for_each(|x| *x -= mean);
        }
        Detrend::Linear => {
            // Least-squares line in centred time t_i = i - (n - 1)/2, where the intercept
            // is the mean and the slope decouples; sum t_i^2 = n (n^2 - 1) / 12.
            let mean = v.iter().sum::<f64>() / n as f64;
            let centre = (n as f64 - 1.0) / 2.0;
            let sum_tt = n as f64 * ((n as f64).powi(2) - 1.0) / 12.0;
            let slope = if n > 1 {
                v.iter()
                    .enumerate()
                    .map(|(i, x)| (i as f64 - centre) * (x - mean))
                    .sum::<f64>()
                    / sum_tt
            } else {
                0.0
            };
            v.iter_mut()
                .enumerate()
                .for_each(|(i, x)| *x -= mean + slope * (i as f64 - centre));
        }
    }
}

/// The one-sided density of the whole of `x` with the given window.
///
/// Matches `scipy.signal.periodogram(x, fs, window='boxcar' | 'hann', detrend=...,
/// scaling='density')` (`nfft = len(x)`, one-sided); see [`Periodogram`] for the formula.
/// The boxcar's power sum is `n`. For repeated Hann periodograms use [`Periodogram`],
/// which keeps its plans.
///
/// # Errors
/// [`SignalError::EmptyInput`], [`SignalError::NonFinite`],
/// [`SignalError::InvalidSampleRate`].
pub fn periodogram(
    x: &[f64],
    fs_hz: f64,
    window: Window,
    detrend: Detrend,
) -> Result<Psd, SignalError> {
    match window {
        Window::Hann => Periodogram::new().psd(x, fs_hz, detrend),
        Window::Boxcar => {
            check_finite("signal", x)?;
            check_fs(fs_hz)?;
            let n = x.len();
            let fft = RealFftPlanner::new().plan_fft_forward(n);
            let mut density = vec![0.0; n / 2 + 1];
            accumulate_density(
                fft.as_ref(),
                None,
                n as f64,
                x,
                fs_hz,
                detrend,
                &mut Scratch::default(),
                &mut density,
            );
            Ok(Psd {
                freq_hz: one_sided_freqs(n, fs_hz),
                density,
            })
        }
    }
}

/// Welch's PSD estimate: the mean of the Hann periodograms of segments of `nperseg`
/// samples that start every `nperseg - noverlap` samples.
///
/// Identical to `scipy.signal.welch(x, fs, window='hann', nperseg=nperseg,
/// noverlap=noverlap, detrend=..., scaling='density', average='mean')`: each segment is
/// detrended, windowed and transformed as in [`Periodogram`]; there are
/// `(len - noverlap) / (nperseg - noverlap)` segments (integer division) and trailing samples
/// that do not fill a segment are ignored. 50 % overlap is `noverlap = nperseg / 2`.
///
/// # Errors
/// [`SignalError::EmptyInput`], [`SignalError::NonFinite`],
/// [`SignalError::InvalidSampleRate`], [`SignalError::ZeroSegmentSamples`],
/// [`SignalError::SegmentLongerThanSignal`] (scipy would silently shorten the segment),
/// [`SignalError::OverlapTooLarge`].
pub fn welch(
    x: &[f64],
    fs_hz: f64,
    nperseg: usize,
    noverlap: usize,
    detrend: Detrend,
) -> Result<Psd, SignalError> {
    Periodogram::new().welch(x, fs_hz, nperseg, noverlap, detrend)
}
