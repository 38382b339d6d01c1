//! Distance-aligned segmentation.

use proptest::prelude::*;
use railrough_signal::{distance_segments, SignalError, BOUNDARY_TOLERANCE, MIN_SEGMENT_SAMPLES};

/// Uniformly accelerating vehicle: x(t) = v0 t + a t^2 / 2.
struct Accelerating {
    v0_m_s: f64,
    a_m_s2: f64,
}

impl Accelerating {
    fn position(&self, t_s: f64) -> f64 {
        self.v0_m_s * t_s + 0.5 * self.a_m_s2 * t_s * t_s
    }
    /// Time at which position x is reached, in the cancellation-free form
    /// t = 2x / (v0 + sqrt(v0^2 + 2 a x)).
    fn time_at(&self, x_m: f64) -> f64 {
        2.0 * x_m / (self.v0_m_s + (self.v0_m_s.powi(2) + 2.0 * self.a_m_s2 * x_m).sqrt())
    }
}

#[test]
fn segment_sample_counts_follow_the_local_speed() {
    let fs = 5000.0;
    let track = Accelerating {
        v0_m_s: 10.0,
        a_m_s2: 20.0,
    };
    let positions: Vec<f64> = (0..3000).map(|j| track.position(j as f64 / fs)).collect();
    let (start_m, length_m, n_segments) = (0.5, 1.0, 10);
    let segments = distance_segments(&positions, start_m, length_m, n_segments, 0.5).unwrap();
    assert_eq!(segments.len(), n_segments);

    // The first sample at or after x is sample ceil(fs t(x)). The boundaries are chosen so
    // that fs t(x) is never within 1e-6 of an integer, so rounding in the positions cannot
    // move a sample across a boundary and the counts must match exactly.
    let first_index = |x_m: f64| {
        let j = fs * track.time_at(x_m);
        assert!(
            (j - j.round()).abs() > 1e-6,
            "boundary {x_m} m is a near tie"
        );
        j.ceil() as usize
    };
    let mut counts = Vec::new();
    for (i, s) in segments.iter().enumerate() {
        let a = start_m + i as f64 * length_m * 0.5;
        assert!((s.start_m - a).abs() < 1e-12 && (s.end_m - (a + length_m)).abs() < 1e-12);
        assert_eq!(
            s.range,
            first_index(a)..first_index(a + length_m),
            "segment {i}"
        );
        counts.push(s.range.len());
    }
    // Speed rises from about 12 to 18 m/s over the segments, so the counts fall as
    // fs L / v at the segment's middle: from about 420 to about 280 samples. Within a
    // segment 1/v is not constant, so the mid-point estimate is off by a second-order
    // amount (0.3 % here); 1 % plus one sample of quantisation bounds it.
    assert!(counts.windows(2).all(|w| w[1] < w[0]), "{counts:?}");
    for (s, &count) in segments.iter().zip(&counts) {
        let mid_m = 0.5 * (s.start_m + s.end_m);
        let v_mid = (track.v0_m_s.powi(2) + 2.0 * track.a_m_s2 * mid_m).sqrt();
        let estimate = fs * length_m / v_mid;
        assert!(
            (count as f64 - estimate).abs() <= 0.01 * estimate + 1.0,
            "{count} samples vs fs L / v = {estimate}"
        );
    }
    assert!(
        counts[0] > 400 && counts[n_segments - 1] < 290,
        "{counts:?}"
    );
}

#[test]
fn a_standstill_puts_all_its_samples_in_one_segment() {
    // 0.01 m spacing, but the vehicle stands at 0.30 m for 50 samples.
    let mut positions: Vec<f64> = (0..=30).map(|j| j as f64 * 0.01).collect();
    positions.extend(std::iter::repeat_n(0.30, 50));
    positions.extend((31..=100).map(|j| j as f64 * 0.01));
    let segments = distance_segments(&positions, 0.0, 0.2, 4, 0.0).unwrap();
    let counts: Vec<usize> = segments.iter().map(|s| s.range.len()).collect();
    // [0.2, 0.4) holds its 20 moving samples plus the 50 standing ones.
    assert_eq!(counts, vec![20, 70, 20, 20]);
}

#[test]
fn segmentation_errors_carry_the_values() {
    // 99 samples at 0.01 m cover the track up to 0.99 m (the last sample stands for one
    // interval of travel), one centimetre short of the 1 m the segments need.
    let positions: Vec<f64> = (0..99).map(|j| j as f64 * 0.01).collect();
    assert_eq!(
        distance_segments(&positions, 0.0, 0.5, 3, 0.5),
        Err(SignalError::PositionsTooShort {
            needed_m: 1.0,
            available_m: 0.99
        })
    );
    let err = distance_segments(&positions, 0.0, 0.5, 3, 0.5).unwrap_err();
    assert!(err.to_string().contains("1 m") && err.to_string().contains("0.99 m"));

    let later: Vec<f64> = positions.iter().map(|p| p + 1.0).collect();
    assert_eq!(
        distance_segments(&later, 0.5, 0.2, 1, 0.5),
        Err(SignalError::StartBeforePositions {
            start_m: 0.5,
            first_m: 1.0
        })
    );
    match distance_segments(&positions, 0.0, 0.05, 2, 0.5) {
        Err(SignalError::SegmentTooFewSamples {
            index: 0,
            samples: 5,
            min,
            ..
        }) => assert_eq!(min, MIN_SEGMENT_SAMPLES),
        other => panic!("expected too few samples, got {other:?}"),
    }
    for overlap in [1.0, -0.1, f64::NAN] {
        assert!(matches!(
            distance_segments(&positions, 0.0, 0.2, 2, overlap),
            Err(SignalError::InvalidOverlap { .. })
        ));
    }
    for length in [0.0, -1.0, f64::INFINITY] {
        assert!(matches!(
            distance_segments(&positions, 0.0, length, 2, 0.5),
            Err(SignalError::InvalidSegmentLength { .. })
        ));
    }
    assert_eq!(
        distance_segments(&positions, 0.0, 0.2, 0, 0.5),
        Err(SignalError::NoSegments)
    );
    let mut backwards = positions.clone();
    backwards[40] = 0.1;
    assert!(matches!(
        distance_segments(&backwards, 0.0, 0.2, 2, 0.5),
        Err(SignalError::NotNonDecreasing { index: 40, .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// For any increasing position track, each segment holds exactly the samples inside
    /// its boundaries (up to the stated tolerance) and nothing else.
    #[test]
    fn segments_hold_exactly_the_samples_inside(
        steps in prop::collection::vec(0.001f64..0.01, 300..1500),
        start_frac in 0.0f64..0.2,
        length_m in 0.1f64..0.3,
        overlap in 0.0f64..0.9,
    ) {
        let mut positions = vec![0.0];
        for s in &steps {
            positions.push(positions.last().unwrap() + s);
        }
        let last = *positions.last().unwrap();
        let start_m = start_frac * last;
        let hop = length_m * (1.0 - overlap);
        let n_segments = ((last - start_m - length_m) / hop).floor() as usize + 1;
        prop_assume!(last - start_m > length_m);
        let segments = distance_segments(&positions, start_m, length_m, n_segments, overlap)
            .unwrap();
        let spacing = last / (positions.len() - 1) as f64;
        let tol = BOUNDARY_TOLERANCE * spacing;
        for s in &segments {
            prop_assert!(s.range.len() >= MIN_SEGMENT_SAMPLES);
            for &p in &positions[s.range.clone()] {
                prop_assert!(p >= s.start_m - tol && p < s.end_m - tol);
            }
            if s.range.start > 0 {
                prop_assert!(positions[s.range.start - 1] < s.start_m - tol);
            }
            prop_assert!(positions[s.range.end] >= s.end_m - tol);
        }
    }
}
