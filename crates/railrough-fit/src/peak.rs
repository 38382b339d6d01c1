//! The P2 resonance: of a model (the one finder, in `railrough-dynamics`) and in a measured
//! spectrum (smoothed log spectrum, most prominent local maximum).

use railrough_dynamics::Model;
use serde::{Deserialize, Serialize};
use std::f64::consts::LN_10;

/// P2 resonance frequency of `model`, Hz: the peak of the displacement transfer
/// |H_w/(H_w + H_r + 1/k_H)| as the wheel sees it (bay-averaged on the discrete track),
/// found by the one P2 finder, [`railrough_dynamics::p2::displacement_peak`].
///
/// This is the P2 of domain.md 8 (61.85 Hz for Table 1). Unlike the peak of the acceleration
/// transfer |H| (63.66 Hz for Table 1, [`acceleration_peak_hz`]) it exists for heavily damped
/// tracks too, where the w^2 factor turns the |H| peak into a shoulder. `None` if there is no
/// local maximum in the search range.
pub fn p2_frequency_hz(model: &Model) -> Option<f64> {
    railrough_dynamics::p2::displacement_peak(model)
        .ok()
        .map(|(hz, _)| hz)
}

/// Frequency of the P2 peak of the acceleration transfer |H|, Hz (63.66 Hz for Table 1,
/// domain.md 4(c)): [`railrough_dynamics::p2()`]'s. `None` when heavy damping leaves only a
/// shoulder.
pub fn acceleration_peak_hz(model: &Model) -> Option<f64> {
    railrough_dynamics::p2(model).ok().map(|p| p.accel_peak_hz)
}

/// The P2 peak found in a measured spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeakDetection {
    /// Frequency of the most prominent local maximum of the smoothed log spectrum in the
    /// search range, Hz, refined by a parabola through three lines in ln f; `None` if the
    /// smoothed spectrum has no interior local maximum there.
    pub frequency_hz: Option<f64>,
    /// Its topographic prominence within the search range, dB (0 when there is no peak).
    pub prominence_db: f64,
    /// Prominence needed to call the peak clear, dB: the larger of the configured minimum
    /// and three standard deviations of the smoothed log spectrum.
    pub threshold_db: f64,
    /// Search range, Hz.
    pub search_hz: (f64, f64),
}

impl PeakDetection {
    /// True when a peak was found and its prominence reaches the threshold.
    pub fn is_clear(&self) -> bool {
        self.frequency_hz.is_some() && self.prominence_db >= self.threshold_db
    }
}

/// Finds the P2 peak in a one-sided PSD.
///
/// `freq_hz`/`psd` are the spectrum's lines (validated: increasing, psd >= 0; lines with
/// f <= 0 or psd <= 0 are skipped). The log spectrum is smoothed with a Hann kernel
/// `smoothing_octaves` wide in log frequency (at least the two neighbouring lines), so a
/// single noisy line cannot make a peak. `log_std` is the per-line standard deviation of
/// ln(psd), nepers, used for the threshold; `min_prominence_db` is the configured floor.
pub fn detect_peak(
    freq_hz: &[f64],
    psd: &[f64],
    search_hz: (f64, f64),
    smoothing_octaves: f64,
    log_std: f64,
    min_prominence_db: f64,
) -> PeakDetection {
    let (f, y): (Vec<f64>, Vec<f64>) = freq_hz
        .iter()
        .zip(psd)
        .filter(|(&f, &p)| f > 0.0 && p > 0.0)
        .map(|(&f, &p)| (f, p.ln()))
        .unzip();
    let idx: Vec<usize> = (0..f.len())
        .filter(|&i| f[i] >= search_hz.0 && f[i] <= search_hz.1)
        .collect();
    let half_width = 0.5 * smoothing_octaves * std::f64::consts::LN_2;
    let mut smooth = vec![f64::NAN; f.len()];
    let mut noise_factor: f64 = 0.0;
    for &i in &idx {
        let (mut sw, mut sw2, mut swy) = (0.0, 0.0, 0.0);
        let mut add = |j: usize, w: f64| {
            sw += w;
            sw2 += w * w;
            swy += w * y[j];
        };
        add(i, 1.0);
        // Each side: Hann weights out to the half width, but always at least the adjacent
        // line (weight 1/2), so that a single noisy line cannot make a peak where the kernel
        // is narrower than the line spacing.
        for side in [-1isize, 1] {
            let mut j = i as isize + side;
            while j >= 0 && (j as usize) < f.len() {
                let u = (f[j as usize] / f[i]).ln().abs();
                let adjacent = j == i as isize + side;
                if u >= half_width && !adjacent {
                    break;
                }
                let w = if u < half_width {
                    0.5 * (1.0 + (std::f64::consts::PI * u / half_width).cos())
                } else {
                    0.5
                };
                add(j as usize, w);
                j += side;
            }
        }
        smooth[i] = swy / sw;
        noise_factor = noise_factor.max(sw2.sqrt() / sw);
    }
    let db = 10.0 / LN_10;
    let threshold_db = min_prominence_db.max(3.0 * log_std * noise_factor * db);
    let mut best: Option<(usize, f64)> = None;
    for k in 1..idx.len().saturating_sub(1) {
        let i = idx[k];
        if !(smooth[i] > smooth[idx[k - 1]] && smooth[i] >= smooth[idx[k + 1]]) {
            continue;
        }
        // Topographic prominence: descend each side until a higher point or the range edge.
        let mut left_min = smooth[i];
        for &j in idx[..k].iter().rev() {
            if smooth[j] > smooth[i] {
                break;
            }
            left_min = left_min.min(smooth[j]);
        }
        let mut right_min = smooth[i];
        for &j in &idx[k + 1..] {
            if smooth[j] > smooth[i] {
                break;
            }
            right_min = right_min.min(smooth[j]);
        }
        let prominence = smooth[i] - left_min.max(right_min);
        if best.is_none_or(|(_, p)| prominence > p) {
            best = Some((k, prominence));
        }
    }
    let (frequency_hz, prominence_db) = match best {
        None => (None, 0.0),
        Some((k, prominence)) => {
            let (i0, i1, i2) = (idx[k - 1], idx[k], idx[k + 1]);
            (
                Some(
                    parabola_peak(
                        [f[i0].ln(), f[i1].ln(), f[i2].ln()],
                        [smooth[i0], smooth[i1], smooth[i2]],
                    )
                    .exp(),
                ),
                prominence * db,
            )
        }
    };
    PeakDetection {
        frequency_hz,
        prominence_db,
        threshold_db,
        search_hz,
    }
}

/// Abscissa of the vertex of the parabola through three points, clamped to [x0, x2].
fn parabola_peak(x: [f64; 3], y: [f64; 3]) -> f64 {
    let d1 = (y[1] - y[0]) / (x[1] - x[0]);
    let d2 = (y[2] - y[1]) / (x[2] - x[1]);
    let curvature = (d2 - d1) / (x[2] - x[0]);
    if curvature >= 0.0 {
        return x[1];
    }
    // Vertex of y = y0 + d1 (x - x0) + curvature (x - x0)(x - x1).
    let vertex = 0.5 * (x[0] + x[1]) - d1 / (2.0 * curvature);
    vertex.clamp(x[0], x[2])
}
