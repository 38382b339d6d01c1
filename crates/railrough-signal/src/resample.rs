//! Band-limited interpolation of uniformly sampled signals, and resampling onto a grid.

use std::f64::consts::PI;

use crate::error::{check_finite, check_non_decreasing};
use crate::SignalError;

/// Half-width of the interpolation kernel in samples: each output reads the
/// `2 * KERNEL_HALF_WIDTH` input samples nearest to it.
pub const KERNEL_HALF_WIDTH: usize = 16;

/// Shape parameter beta of the Kaiser window that tapers the sinc kernel.
///
/// With 32 taps, beta = 10 puts the kernel's transition band (Kaiser's estimate: stopband
/// about 100 dB down, transition width about 0.2 of the sample rate) just above 0.8 of
/// Nyquist. A design scan over beta = 4 ... 12 at this half-width gave the smallest worst-case
/// amplitude error below 0.8 Nyquist at beta = 10 (about 2e-4 dB); larger beta widens the
/// transition band into the passband, smaller beta raises the ripple.
pub const KAISER_BETA: f64 = 10.0;

/// Values of the uniformly sampled signal `x` at fractional sample indices.
///
/// Each output is `sum_j x[j] sinc(t - j) w((t - j) / M)` over the `2M` samples `j` nearest
/// to the index `t`, with `M` = [`KERNEL_HALF_WIDTH`] and `w` the Kaiser window with
/// [`KAISER_BETA`]; at an integer `t` the output is `x[t]` exactly. Away from the edges the
/// amplitude error for a sinusoid is below 0.001 dB up to 0.8 of Nyquist (the crate's tests
/// tabulate it); content above about 0.9 of Nyquist is attenuated and partly aliased, so a
/// signal should be low-pass filtered below 0.8 of Nyquist before it is resampled.
///
/// Edges: taps that fall before sample 0 or after sample `n - 1` read the nearest edge
/// sample (constant extension). This keeps constants and slow trends intact at the ends,
/// but within `M` samples of an end the accuracy above no longer holds.
///
/// # Errors
/// [`SignalError::EmptyInput`] or [`SignalError::NonFinite`] for `x` or `frac_index`;
/// [`SignalError::OutsideRange`] for an index outside `[0, n - 1]` (no extrapolation).
pub fn interpolate_at(x: &[f64], frac_index: &[f64]) -> Result<Vec<f64>, SignalError> {
    check_finite("signal", x)?;
    if frac_index.is_empty() {
        return Ok(Vec::new());
    }
    check_finite("frac_index", frac_index)?;
    let last = (x.len() - 1) as f64;
    if let Some(index) = frac_index.iter().position(|&t| !(0.0..=last).contains(&t)) {
        return Err(SignalError::OutsideRange {
            what: "frac_index",
            index,
            value: frac_index[index],
            first: 0.0,
            last,
        });
    }
    let kernel = Kernel::new();
    Ok(frac_index.iter().map(|&t| kernel.apply(x, t)).collect())
}

/// The Kaiser-windowed sinc kernel.
struct Kernel {
    table: &'static [f64],
}

/// Table resolution of the kernel: points per unit of sample offset. Linear interpolation
/// between table points errs by at most h''/8 * step^2 ~ 1e-7 of a tap (|h''| <= pi^2), far
/// below the kernel's own truncation error.
const TABLE_STEPS: usize = 2048;

fn kernel_table() -> &'static [f64] {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let inv_i0_beta = 1.0 / bessel_i0(KAISER_BETA);
        let m_f = KERNEL_HALF_WIDTH as f64;
        let n = KERNEL_HALF_WIDTH * TABLE_STEPS;
        // h(d) for d = i / TABLE_STEPS, i = 0..=n, plus one zero so lookups at d = m need no
        // branch; h is even.
        let mut t: Vec<f64> = (0..=n)
            .map(|i| {
                let d = i as f64 / TABLE_STEPS as f64;
                let sinc = if i == 0 {
                    1.0
                } else {
                    (PI * d).sin() / (PI * d)
                };
                let r = d / m_f;
                sinc * bessel_i0(KAISER_BETA * (1.0 - r * r).max(0.0).sqrt()) * inv_i0_beta
            })
            .collect();
        t.push(0.0);
        t
    })
}

impl Kernel {
    fn new() -> Self {
        Self {
            table: kernel_table(),
        }
    }

    /// `x` at index `t`, with `0 <= t <= x.len() - 1` checked by the caller.
    fn apply(&self, x: &[f64], t: f64) -> f64 {
        let base = t.floor();
        let frac = t - base;
        let i0 = base as usize;
        if frac == 0.0 {
            return x[i0];
        }
        let half = KERNEL_HALF_WIDTH as isize;
        let last = x.len() as isize - 1;
        let steps = TABLE_STEPS as f64;
        let mut acc = 0.0;
        for m in (1 - half)..=half {
            let d = (frac - m as f64).abs() * steps;
            let k = d as usize;
            let w = d - k as f64;
            let h = self.table[k] * (1.0 - w) + self.table[k + 1] * w;
            let j = (i0 as isize + m).clamp(0, last) as usize;
            acc += x[j] * h;
        }
        acc
    }
}

/// The modified Bessel function of the first kind of order zero, by its power series
/// `sum_k ((x/2)^2)^k / (k!)^2`, which converges quickly for the arguments used here
/// (0 <= x <= 10).
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > 1e-17 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// The fractional index at which the non-decreasing `xs` reaches `x`, by linear
/// interpolation between the bracketing entries; `xs[0] <= x <= xs[n - 1]` is checked by
/// the caller. Where `xs` repeats a value, the last of the repeats is used.
fn fractional_index(xs: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&p| p <= x).saturating_sub(1);
    if i + 1 >= xs.len() {
        return i as f64;
    }
    // The bracket satisfies xs[i] <= x < xs[i + 1], so the divisor is positive.
    i as f64 + (x - xs[i]) / (xs[i + 1] - xs[i])
}

fn check_inside(what: &'static str, xs: &[f64], points: &[f64]) -> Result<(), SignalError> {
    check_finite(what, points)?;
    let (first, last) = (xs[0], xs[xs.len() - 1]);
    match points.iter().position(|&g| !(first..=last).contains(&g)) {
        Some(index) => Err(SignalError::OutsideRange {
            what,
            index,
            value: points[index],
            first,
            last,
        }),
        None => Ok(()),
    }
}

fn check_lengths(what: &'static str, a: &[f64], b: &[f64]) -> Result<(), SignalError> {
    if a.len() == b.len() {
        Ok(())
    } else {
        Err(SignalError::LengthMismatch {
            what,
            left: a.len(),
            right: b.len(),
        })
    }
}

/// Resamples a signal that is uniformly sampled in time onto positions `grid`.
///
/// `values[j]` was sampled at position `position[j]` (any unit, typically m; finite and
/// non-decreasing). Each grid point is mapped to a fractional sample index by linear
/// interpolation of the position track, and the signal is evaluated there with the
/// band-limited [`interpolate_at`]. Band-limited interpolation is right here because the
/// signal is uniform in time; the position track is smooth, so linear interpolation of it
/// is accurate. Where the positions repeat (a standstill) the last sample at that position
/// is used.
///
/// # Errors
/// [`SignalError::LengthMismatch`] unless `position` and `values` have equal lengths;
/// [`SignalError::EmptyInput`], [`SignalError::NonFinite`],
/// [`SignalError::NotNonDecreasing`] for the inputs; [`SignalError::OutsideRange`] for a
/// grid point outside `[position[0], position[n - 1]]`.
pub fn resample_to_grid(
    position: &[f64],
    values: &[f64],
    grid: &[f64],
) -> Result<Vec<f64>, SignalError> {
    check_lengths("position and values", position, values)?;
    check_non_decreasing("position", position)?;
    check_finite("values", values)?;
    if grid.is_empty() {
        return Ok(Vec::new());
    }
    check_inside("grid", position, grid)?;
    let frac: Vec<f64> = grid
        .iter()
        .map(|&g| fractional_index(position, g))
        .collect();
    interpolate_at(values, &frac)
}

/// Piecewise-linear interpolation of `(xs, ys)` at `x_new`, for irregularly spaced `xs`.
///
/// `xs` must be finite and non-decreasing; where it repeats a value the last of the
/// repeats is used (a step). Unlike `numpy.interp`, points outside `[xs[0], xs[n - 1]]`
/// are an error rather than clamped.
///
/// # Errors
/// [`SignalError::LengthMismatch`], [`SignalError::EmptyInput`],
/// [`SignalError::NonFinite`], [`SignalError::NotNonDecreasing`],
/// [`SignalError::OutsideRange`].
pub fn linear_interpolate(xs: &[f64], ys: &[f64], x_new: &[f64]) -> Result<Vec<f64>, SignalError> {
    check_lengths("xs and ys", xs, ys)?;
    check_non_decreasing("xs", xs)?;
    check_finite("ys", ys)?;
    if x_new.is_empty() {
        return Ok(Vec::new());
    }
    check_inside("x_new", xs, x_new)?;
    Ok(x_new
        .iter()
        .map(|&x| {
            let t = fractional_index(xs, x);
            let i = t.floor() as usize;
            let w = t - i as f64;
            if w == 0.0 {
                ys[i]
            } else {
                ys[i] + w * (ys[i + 1] - ys[i])
            }
        })
        .collect())
}
