//! Faults found in synthetic recordings, at indices worked out by hand.
//!
//! The recordings are at 100 Hz with positions in multiples of 0.125 m (exact in binary),
//! so every speed and threshold comparison below is exact.

use railrough_io::{
    read_recording_from_reader, scan_faults, scan_faults_with, Fault, FaultKind, FaultOptions,
    ReadOptions, Recording,
};

const FS: f64 = 100.0;

/// A live-looking acceleration: no two consecutive samples equal.
fn accel(i: usize) -> f64 {
    (i as f64 * 0.7).sin() + 0.01 * i as f64
}

fn csv_position(rows: &[(f64, f64, f64)]) -> String {
    let mut s = String::from("time_s,accel_mps2,position_m\n");
    for (t, a, x) in rows {
        s.push_str(&format!("{t},{a},{x}\n"));
    }
    s
}

fn read_with(text: &str, faults: FaultOptions) -> Recording {
    let opts = ReadOptions {
        faults,
        ..ReadOptions::default()
    };
    read_recording_from_reader(text.as_bytes(), &opts).unwrap()
}

fn read(text: &str) -> Recording {
    read_with(text, FaultOptions::default())
}

/// Forward at 12.5 m/s: 0.125 m per sample.
fn forward(n: usize) -> Vec<(f64, f64, f64)> {
    (0..n)
        .map(|i| (i as f64 / FS, accel(i), 0.125 * i as f64))
        .collect()
}

fn only(faults: &[Fault], kind: FaultKind) -> Vec<&Fault> {
    faults.iter().filter(|f| f.kind == kind).collect()
}

#[test]
fn clean_recording_has_no_faults() {
    let rec = read(&csv_position(&forward(500)));
    assert!(rec.faults.is_empty(), "{:?}", rec.faults);
}

#[test]
fn gap_is_reported_between_the_samples_around_it() {
    // Rows 50.. are 5 sample intervals late: 5 samples are missing before row 50.
    let rows: Vec<_> = (0..100)
        .map(|i| {
            let k = if i < 50 { i } else { i + 5 };
            (k as f64 / FS, accel(i), 0.125 * k as f64)
        })
        .collect();
    let rec = read(&csv_position(&rows));
    assert_eq!(rec.len(), 100, "samples around a gap are kept");
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    let f = &rec.faults[0];
    assert_eq!(f.kind, FaultKind::Gap);
    assert_eq!((f.start_index, f.end_index), (49, 51));
    assert_eq!(f.start_m.to_bits(), (0.125f64 * 49.0).to_bits());
    assert_eq!(f.end_m.to_bits(), (0.125f64 * 55.0).to_bits());
    assert!(f.detail.contains("5 missing"), "{}", f.detail);
}

#[test]
fn nan_run_is_kept_and_reported() {
    let mut rows = forward(100);
    for row in &mut rows[20..25] {
        row.1 = f64::NAN;
    }
    rows[70].1 = f64::INFINITY;
    let rec = read(&csv_position(&rows));
    assert!(rec.accel_mps2[20..25].iter().all(|a| a.is_nan()));
    let f = only(&rec.faults, FaultKind::NonFinite);
    assert_eq!(f.len(), 2, "{:?}", rec.faults);
    assert_eq!((f[0].start_index, f[0].end_index), (20, 25));
    assert_eq!(f[0].start_m.to_bits(), 2.5f64.to_bits());
    assert_eq!(f[0].end_m.to_bits(), 3.0f64.to_bits());
    assert_eq!((f[1].start_index, f[1].end_index), (70, 71));
    assert_eq!(rec.faults.len(), 2, "nothing else: {:?}", rec.faults);
}

#[test]
fn clipped_run_needs_the_minimum_length() {
    let mut rows = forward(120);
    for row in &mut rows[60..68] {
        row.1 = 49.05; // 8 samples: a clipped run
    }
    for row in &mut rows[90..97] {
        row.1 = -49.05; // 7 samples: below the default minimum of 8
    }
    let rec = read(&csv_position(&rows));
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    let f = &rec.faults[0];
    assert_eq!(f.kind, FaultKind::Clipped);
    assert_eq!((f.start_index, f.end_index), (60, 68));
    assert!(
        f.detail.contains("49.05") && f.detail.contains("8 sample"),
        "{}",
        f.detail
    );

    let short = FaultOptions {
        clip_min_run: 7,
        ..FaultOptions::default()
    };
    let rec = read_with(&csv_position(&rows), short);
    let f = only(&rec.faults, FaultKind::Clipped);
    assert_eq!(f.len(), 2, "{:?}", rec.faults);
    assert_eq!((f[1].start_index, f[1].end_index), (90, 97));
}

#[test]
fn reversing_covers_the_samples_below_the_previous_maximum() {
    // Forward to 3.625 m at row 29, back to 3.0 m at row 34, forward again; 3.625 m is
    // reached again at row 39, which is not below the maximum and ends the run.
    let rows: Vec<_> = (0..80)
        .map(|i| {
            let k = match i {
                0..=29 => i as f64,
                30..=34 => 58.0 - i as f64,
                _ => i as f64 - 10.0,
            };
            (i as f64 / FS, accel(i), 0.125 * k)
        })
        .collect();
    // A zero stop speed isolates reversing: the windowed speed around the turn is >= 0.
    let no_stops = FaultOptions {
        stop_speed_mps: 0.0,
        ..FaultOptions::default()
    };
    let rec = read_with(&csv_position(&rows), no_stops);
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    let f = &rec.faults[0];
    assert_eq!(f.kind, FaultKind::Reversing);
    assert_eq!((f.start_index, f.end_index), (30, 39));
    assert_eq!(f.start_m.to_bits(), 3.0f64.to_bits());
    assert_eq!(f.end_m.to_bits(), 3.625f64.to_bits());
    // Leaving the run out leaves non-decreasing positions.
    let kept: Vec<f64> = rec
        .position_m
        .iter()
        .enumerate()
        .filter(|(i, _)| !(f.start_index..f.end_index).contains(i))
        .map(|(_, &x)| x)
        .collect();
    assert!(kept.windows(2).all(|w| w[1] >= w[0]));

    // With the default stop speed the slow turn is also a stop: the 0.1 s (10-sample)
    // mean speed (x_i - x_{i-10}) / 0.1 s is 0 m/s for rows 34..=39 and 2.5 m/s at row 40;
    // the run starts a window (10 rows) before row 34.
    let rec = read(&csv_position(&rows));
    let s = only(&rec.faults, FaultKind::Stopped);
    assert_eq!(s.len(), 1, "{:?}", rec.faults);
    assert_eq!((s[0].start_index, s[0].end_index), (24, 40));
}

fn speed_csv(speeds: &[f64]) -> String {
    let mut s = String::from("time_s,accel_mps2,speed_mps\n");
    for (i, v) in speeds.iter().enumerate() {
        s.push_str(&format!("{},{},{v}\n", i as f64 / FS, accel(i)));
    }
    s
}

#[test]
fn stop_in_the_middle_from_a_speed_column() {
    // 10 m/s, standing for rows 20..=39, 10 m/s again. With a one-sample window the speed of
    // row i is the trapezoid mean (v_{i-1} + v_i) / 2: 5 m/s at rows 20 and 40, 0 between;
    // the run starts one window (one row) before row 21, so it is exactly the standing rows.
    let speeds: Vec<f64> = (0..80)
        .map(|i| if (20..40).contains(&i) { 0.0 } else { 10.0 })
        .collect();
    let one_sample = FaultOptions {
        stop_window_s: 0.0,
        ..FaultOptions::default()
    };
    let rec = read_with(&speed_csv(&speeds), one_sample);
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    let f = &rec.faults[0];
    assert_eq!(f.kind, FaultKind::Stopped);
    assert_eq!((f.start_index, f.end_index), (20, 40));
    // Position at rows 20..40: 19 samples at 0.1 m plus half of one: 1.95 m, as integrated
    // by the same additions, so compare with a tolerance of rounding (1e-12 m).
    assert!(
        (f.start_m - 1.95).abs() < 1e-12 && (f.end_m - 1.95).abs() < 1e-12,
        "{f:?}"
    );
}

#[test]
fn stop_at_the_start_includes_the_first_sample() {
    let speeds: Vec<f64> = (0..50).map(|i| if i < 10 { 0.0 } else { 10.0 }).collect();
    let one_sample = FaultOptions {
        stop_window_s: 0.0,
        ..FaultOptions::default()
    };
    let rec = read_with(&speed_csv(&speeds), one_sample);
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    assert_eq!(
        (rec.faults[0].start_index, rec.faults[0].end_index),
        (0, 10)
    );
}

#[test]
fn sudden_stop_is_covered_from_its_first_standing_row() {
    // 12.5 m/s then standing from row 300 to the end of a 500-row recording. Row 300 still
    // moves half a step (trapezoid), so the 10-row mean speed at row 309 is
    // (x_309 - x_299) / 0.1 s = 0.0625 m / 0.1 s = 0.625 m/s, not below 0.5 m/s; at row 310
    // it is 0. The run starts a window (10 rows) before row 310, at row 300.
    let speeds: Vec<f64> = (0..500).map(|i| if i < 300 { 12.5 } else { 0.0 }).collect();
    let rec = read(&speed_csv(&speeds));
    let s = only(&rec.faults, FaultKind::Stopped);
    assert_eq!(s.len(), 1, "{:?}", rec.faults);
    assert_eq!((s[0].start_index, s[0].end_index), (300, 500));
}

#[test]
fn runs_open_at_the_end_of_the_file_are_reported() {
    let mut rows = forward(60);
    for row in &mut rows[57..] {
        row.1 = f64::NAN;
    }
    let rec = read(&csv_position(&rows));
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    assert_eq!(
        (rec.faults[0].start_index, rec.faults[0].end_index),
        (57, 60)
    );

    let mut rows = forward(60);
    for row in &mut rows[50..] {
        row.1 = 3.0;
    }
    let rec = read(&csv_position(&rows));
    assert_eq!(rec.faults.len(), 1, "{:?}", rec.faults);
    assert_eq!(rec.faults[0].kind, FaultKind::Clipped);
    assert_eq!(
        (rec.faults[0].start_index, rec.faults[0].end_index),
        (50, 60)
    );
}

#[test]
fn scan_faults_on_a_recording_matches_the_reader() {
    let mut rows = forward(400);
    for row in &mut rows[100..110] {
        row.1 = f64::NAN;
    }
    for row in &mut rows[200..220] {
        row.1 = 1.0;
    }
    for (i, row) in rows.iter_mut().enumerate().skip(300) {
        row.0 = (i + 7) as f64 / FS;
        row.2 = 0.125 * (i + 7) as f64;
    }
    let rec = read(&csv_position(&rows));
    let kinds: Vec<FaultKind> = rec.faults.iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [FaultKind::NonFinite, FaultKind::Clipped, FaultKind::Gap]
    );
    assert_eq!(scan_faults(&rec).unwrap(), rec.faults);
    // Stricter clipping finds the same runs; a looser gap rule misses the 8-interval gap.
    let loose = FaultOptions {
        gap_factor: 10.0,
        ..FaultOptions::default()
    };
    let faults = scan_faults_with(&rec, &loose).unwrap();
    assert_eq!(faults.len(), 2, "{faults:?}");
}

#[test]
fn invalid_fault_options_are_rejected() {
    let rec = read(&csv_position(&forward(10)));
    for opts in [
        FaultOptions {
            gap_factor: 1.0,
            ..FaultOptions::default()
        },
        FaultOptions {
            clip_min_run: 1,
            ..FaultOptions::default()
        },
        FaultOptions {
            stop_speed_mps: f64::NAN,
            ..FaultOptions::default()
        },
        FaultOptions {
            stop_window_s: -1.0,
            ..FaultOptions::default()
        },
    ] {
        let e = scan_faults_with(&rec, &opts).unwrap_err();
        assert!(e.to_string().contains("must be"), "{e}");
    }
}

/// `push_slices` over slices of any length gives the faults, settled index and motion
/// verdict of pushing the same samples one at a time, after every slice and at the end.
#[test]
fn slices_scan_as_samples_one_at_a_time() {
    // Every fault kind, several times, some across slice boundaries: dropouts, NaN and
    // out-of-range runs, stuck values, stops, reversing, jumps.
    let n = 30_000;
    let mut t = Vec::with_capacity(n);
    let mut a = Vec::with_capacity(n);
    let mut x = Vec::with_capacity(n);
    let (mut k, mut pos) = (0usize, 0.0f64);
    for i in 0..n {
        if i % 4_111 == 7 {
            k += 1 + i % 5;
        }
        let stopped = (i % 6_007) < 40 + i % 300;
        if i > 0 && !stopped {
            pos += 0.125;
        }
        let mut p = pos;
        if i % 5_003 < 25 {
            p -= 1.0;
        }
        if i % 7_919 == 0 {
            pos += 30.0;
        }
        let v = match i % 3_001 {
            0..=4 => f64::NAN,
            100..=111 => 2.5,
            200 => f64::INFINITY,
            300 => 3e6,
            400..=406 => -1.0,
            _ => accel(i),
        };
        t.push(k as f64 / FS);
        a.push(v);
        x.push(p);
        k += 1;
    }
    let mut cuts = vec![1, 2, 3, 8, 13, 100, 1000, 4097, 9];
    cuts.extend((0..40).map(|j| 1 + (j * 7_919) % 2_000));
    let mut one = railrough_io::FaultScanner::new(1.0 / FS, FaultOptions::default()).unwrap();
    let mut many = one.clone();
    let (mut i, mut c) = (0, 0);
    let (mut got, mut want) = (Vec::new(), Vec::new());
    while i < n {
        let end = (i + cuts[c % cuts.len()]).min(n);
        c += 1;
        for j in i..end {
            one.push(t[j], a[j], x[j]);
        }
        many.push_slices(&t[i..end], &a[i..end], &x[i..end]);
        want.extend(one.take_faults());
        got.extend(many.take_faults());
        assert_eq!(got, want, "after sample {end}");
        assert_eq!(many.settled_end(), one.settled_end(), "after sample {end}");
        assert_eq!(many.has_moved(), one.has_moved());
        assert_eq!(many.samples(), one.samples());
        i = end;
    }
    want.extend(one.finish());
    got.extend(many.finish());
    assert_eq!(got, want);
    for kind in [
        FaultKind::Gap,
        FaultKind::NonFinite,
        FaultKind::Clipped,
        FaultKind::Stopped,
        FaultKind::Reversing,
        FaultKind::Jump,
    ] {
        assert!(want.iter().any(|f| f.kind == kind), "{kind:?} missing");
    }
}
