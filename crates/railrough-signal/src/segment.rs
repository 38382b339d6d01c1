//! Segments whose boundaries are fixed in distance rather than in samples.

use std::ops::Range;

use crate::error::check_non_decreasing;
use crate::SignalError;

/// The fewest samples a distance segment may hold ([`SignalError::SegmentTooFewSamples`]).
pub const MIN_SEGMENT_SAMPLES: usize = 8;

/// Boundary tolerance of [`distance_segments`], as a fraction of the mean sample spacing.
///
/// Positions computed as `i * v / fs` miss the exact segment boundaries by rounding errors
/// of order 1e-16 m; without a tolerance a sample that lies on a boundary in exact
/// arithmetic could fall on either side of it.
pub const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// One distance-aligned segment: the half-open stretch `[start_m, end_m)` of track and the
/// samples whose positions fall in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Start of the segment in m (same origin as the positions).
    pub start_m: f64,
    /// End of the segment in m (exclusive).
    pub end_m: f64,
    /// Indices of the samples with position in `[start_m, end_m)`.
    pub range: Range<usize>,
}

/// Cuts a record into `n_segments` segments of `segment_length_m` metres each.
///
/// Segment `i` covers `[a_i, a_i + L)` with `a_i = start_m + i L (1 - overlap)` and holds
/// the samples whose position `p_j` satisfies `a_i - tol <= p_j < a_i + L - tol`, where
/// `tol` is [`BOUNDARY_TOLERANCE`] times the mean sample spacing (so that a sample lying on
/// a boundary up to rounding goes to the segment that starts there). At varying speed the
/// sample count of each segment follows the local speed. At constant speed `v` with
/// `L fs / v` an integer `nperseg` and `overlap = 0.5`, every segment holds exactly
/// `nperseg` samples and the segments are those of
/// `scipy.signal.welch(x[j0..], nperseg=nperseg, noverlap=nperseg / 2)`, `j0` being the
/// first sample at or after `start_m`.
///
/// `position_m` are the sample positions in m; they must be finite and non-decreasing
/// (a stationary vehicle repeats positions). The positions must reach the end of the last
/// segment (a sample at or beyond it shows that the segment is complete), and must not
/// start after `start_m`. The segments span `L (1 + (n_segments - 1)(1 - overlap))`, e.g.
/// 62 m for 30 segments of 4 m at 50 % overlap.
///
/// # Errors
/// [`SignalError::EmptyInput`], [`SignalError::NonFinite`],
/// [`SignalError::NotNonDecreasing`] for the positions; [`SignalError::InvalidSegmentLength`]
/// unless `segment_length_m` is finite and > 0; [`SignalError::InvalidOverlap`] unless
/// `0 <= overlap < 1`; [`SignalError::NoSegments`]; `start_m` not finite gives
/// [`SignalError::NonFinite`]; [`SignalError::StartBeforePositions`];
/// [`SignalError::PositionsTooShort`]; [`SignalError::SegmentTooFewSamples`] for a segment
/// with fewer than [`MIN_SEGMENT_SAMPLES`] samples.
pub fn distance_segments(
    position_m: &[f64],
    start_m: f64,
    segment_length_m: f64,
    n_segments: usize,
    overlap: f64,
) -> Result<Vec<Segment>, SignalError> {
    check_non_decreasing("positions", position_m)?;
    if !start_m.is_finite() {
        return Err(SignalError::NonFinite {
            what: "start_m",
            index: 0,
            value: start_m,
        });
    }
    if !(segment_length_m.is_finite() && segment_length_m > 0.0) {
        return Err(SignalError::InvalidSegmentLength { segment_length_m });
    }
    if !(0.0..1.0).contains(&overlap) {
        return Err(SignalError::InvalidOverlap { overlap });
    }
    if n_segments == 0 {
        return Err(SignalError::NoSegments);
    }

    let first_m = position_m[0];
    let last_m = position_m[position_m.len() - 1];
    let spacing = if position_m.len() > 1 {
        (last_m - first_m) / (position_m.len() - 1) as f64
    } else {
        0.0
    };
    let tol = BOUNDARY_TOLERANCE * spacing;
    let hop_m = segment_length_m * (1.0 - overlap);
    let bounds = |i: usize| {
        let a = start_m + i as f64 * hop_m;
        (a, a + segment_length_m)
    };

    if start_m < first_m - tol {
        return Err(SignalError::StartBeforePositions { start_m, first_m });
    }
    let (_, needed_m) = bounds(n_segments - 1);
    // The last sample stands for the track up to where the next one would be, so the data
    // cover one sample interval of travel beyond the last position.
    let last_step = if position_m.len() > 1 {
        last_m - position_m[position_m.len() - 2]
    } else {
        0.0
    };
    if last_m + last_step < needed_m - tol {
        return Err(SignalError::PositionsTooShort {
            needed_m,
            available_m: last_m + last_step,
        });
    }

    let first_at_or_after = |m: f64| position_m.partition_point(|&p| p < m - tol);
    (0..n_segments)
        .map(|index| {
            let (start_m, end_m) = bounds(index);
            let range = first_at_or_after(start_m)..first_at_or_after(end_m);
            if range.len() < MIN_SEGMENT_SAMPLES {
                return Err(SignalError::SegmentTooFewSamples {
                    index,
                    start_m,
                    end_m,
                    samples: range.len(),
                    min: MIN_SEGMENT_SAMPLES,
                });
            }
            Ok(Segment {
                start_m,
                end_m,
                range,
            })
        })
        .collect()
}
