//! Pipeline tests: section planning, and the fast derivation against a slow direct one.

use railrough_derive::{
    derive_recording, plan_sections, BadRange, Conversion, DeriveSettings, Deriver, Samples,
    SectionSpan, TrackSource,
};
use railrough_dynamics::Model;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const RNG_SEED: u64 = 0x5EED_0005;

fn small_settings() -> DeriveSettings {
    DeriveSettings {
        segment_length_m: 1.0,
        segments: 5,
        // The paper's Eq. (1) per line; the window-averaged variant has its own reference.
        window_averaged_h: false,
        ..DeriveSettings::default()
    }
}

/// Slow window-averaged |H|^2 at line k: the Hann power kernel by direct cos/sin sums at
/// quarter-bin offsets over +-8 bins, trapezoid weights, normalised, times |H|^2 there.
fn slow_averaged_h2(model: &Model, n: usize, df: f64, k: usize) -> f64 {
    let w: Vec<f64> = (0..n)
        .map(|m| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * m as f64 / n as f64).cos())
        .collect();
    let mut num = 0.0;
    let mut den = 0.0;
    for i in -32i64..=32 {
        let u = i as f64 / 4.0;
        let (mut re, mut im) = (0.0, 0.0);
        for (m, wm) in w.iter().enumerate() {
            let ph = -2.0 * std::f64::consts::PI * u * m as f64 / n as f64;
            re += wm * ph.cos();
            im += wm * ph.sin();
        }
        let trap = if i.abs() == 32 { 0.5 } else { 1.0 };
        let kern = trap * (re * re + im * im);
        let f = (k as f64 + u) * df;
        let h2 = if f == 0.0 {
            0.0
        } else {
            model
                .transfer_function(2.0 * std::f64::consts::PI * f.abs())
                .norm_sqr()
        };
        num += kern * h2;
        den += kern;
    }
    num / den
}

#[test]
fn window_averaged_transfer_function_equals_direct_quadrature() {
    let model = Model::table1();
    // 4 m segments at 20 m/s and 25.6 kHz: n = 5120, lines 5 Hz apart; P2 sits on ~3 lines.
    let n = 5120;
    let df = 25600.0 / n as f64;
    let kernel = railrough_derive::section::hann_power_kernel(n);
    let fast = railrough_derive::section::inverse_h2(&model, n, df, Some(&kernel));
    for k in [1usize, 2, 5, 12, 13, 36, 200, 267, 1000, 2560] {
        let slow = 1.0 / slow_averaged_h2(&model, n, df, k);
        // Same quadrature, different summation order (phasor recurrence vs direct cos/sin
        // over 5120 terms): 1e-9 relative is far above rounding, far below any real error.
        assert!(
            (fast[k] / slow - 1.0).abs() < 1e-9,
            "line {k}: {} vs {slow}",
            fast[k]
        );
    }
    // Where |H|^2 is smooth on the scale of a line the average is the point value: at 1 kHz
    // |H|^2 changes by ~1e-3 per line, so the kernel's second moment gives < 1e-4.
    let point = railrough_derive::section::inverse_h2(&model, n, df, None);
    assert!((fast[200] / point[200] - 1.0).abs() < 1e-4);
    // At the P2 peak (63.7 Hz, line 12.7) the point value overstates the peak that the
    // window sees; the average is lower, so 1/|H|^2 is larger.
    assert!(fast[13] > point[13] * 1.02, "{} vs {}", fast[13], point[13]);
}

/// A recording with positions from a speed law v(t), white-noise acceleration.
fn recording(
    fs: f64,
    duration_s: f64,
    speed: impl Fn(f64) -> f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = (duration_s * fs).round() as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let mut x = vec![0.0; n];
    for i in 1..n {
        // Trapezoidal integration of the speed law.
        x[i] = x[i - 1] + 0.5 * (speed(t[i - 1]) + speed(t[i])) / fs;
    }
    let a: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
    (t, x, a)
}

/// Direct-summation reference for one section: Hann window (periodic), mean removed,
/// one-sided density, Eq. (1) at the segment speed, linear interpolation onto j / L.
fn slow_section(
    t: &[f64],
    x: &[f64],
    a: &[f64],
    fs: f64,
    start: f64,
    s: &DeriveSettings,
    model: &Model,
) -> Vec<f64> {
    let dk = 1.0 / s.segment_length_m;
    let mut specs: Vec<(f64, usize, Vec<f64>)> = Vec::new();
    for i in 0..s.segments {
        let a0 = start + i as f64 * s.segment_step_m();
        let b0 = a0 + s.segment_length_m;
        let idx: Vec<usize> = (0..x.len())
            .filter(|&j| x[j] >= a0 - 1e-9 && x[j] < b0 - 1e-9)
            .collect();
        let n = idx.len();
        let seg: Vec<f64> = idx.iter().map(|&j| a[j]).collect();
        let mean = seg.iter().sum::<f64>() / n as f64;
        let w: Vec<f64> = (0..n)
            .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
            .collect();
        let s2: f64 = w.iter().map(|v| v * v).sum();
        let v = (x[idx[n - 1]] - x[idx[0]]) / (t[idx[n - 1]] - t[idx[0]]);
        let mut p = vec![0.0; n / 2 + 1];
        for (k, pk) in p.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for m in 0..n {
                let ph = -2.0 * std::f64::consts::PI * (k * m) as f64 / n as f64;
                re += (seg[m] - mean) * w[m] * ph.cos();
                im += (seg[m] - mean) * w[m] * ph.sin();
            }
            let dbl = if k == 0 || (n % 2 == 0 && k == n / 2) {
                1.0
            } else {
                2.0
            };
            let sa = dbl * (re * re + im * im) / (fs * s2);
            let f = k as f64 * fs / n as f64;
            *pk = if k == 0 {
                0.0
            } else {
                v * sa
                    / model
                        .transfer_function(2.0 * std::f64::consts::PI * f)
                        .norm_sqr()
            };
        }
        let src_dk = fs / (n as f64 * v);
        specs.push((src_dk, n, p));
    }
    // Common grid: up to the lowest per-segment Nyquist wavenumber fs / (2 v).
    let k_nyq = specs
        .iter()
        .map(|(sdk, n, _)| sdk * *n as f64 / 2.0)
        .fold(f64::INFINITY, f64::min);
    let n_grid = (k_nyq / dk).floor() as usize + 1;
    let mut out = vec![0.0; n_grid];
    for (sdk, _, p) in &specs {
        for (j, o) in out.iter_mut().enumerate() {
            let pos = j as f64 * dk / sdk;
            let k = pos.floor() as usize;
            let fr = pos - k as f64;
            *o += if k + 1 >= p.len() {
                p[p.len() - 1]
            } else {
                p[k] * (1.0 - fr) + p[k + 1] * fr
            };
        }
    }
    out.iter().map(|v| v / specs.len() as f64).collect()
}

#[test]
fn n_whole_sections_give_n_sections_and_a_reported_remainder() {
    let s = DeriveSettings::default();
    // 3 whole sections of 62 m and a 20 m tail.
    let plan = plan_sections(0.0, 3.0 * 62.0 + 20.0, None, &s).unwrap();
    assert_eq!(plan.sections.len(), 3);
    let r = plan.remainder.expect("the 20 m tail is reported");
    // Positions are sums of exact multiples of 62 m: 1e-9 m covers rounding.
    assert!((r.length_m - 20.0).abs() < 1e-9, "{r:?}");
    assert!(
        matches!(&r.reason, railrough_derive::SkipReason::Remainder(t) if t.contains("shorter than a section")),
        "{r:?}"
    );
    // Exactly 2 sections: no remainder.
    let plan = plan_sections(0.0, 124.0, None, &s).unwrap();
    assert_eq!(plan.sections.len(), 2);
    assert!(plan.remainder.is_none());
}

#[test]
fn too_short_recording_is_an_error_naming_the_lengths() {
    let s = DeriveSettings::default();
    let e = plan_sections(0.0, 40.0, None, &s).unwrap_err().to_string();
    assert!(e.contains("40.00 m") && e.contains("62.00 m"), "{e}");
}

#[test]
fn start_before_the_recording_is_rejected() {
    let s = DeriveSettings::default();
    assert!(plan_sections(10.0, 200.0, Some(0.0), &s).is_err());
    let p = plan_sections(10.0, 200.0, Some(20.0), &s).unwrap();
    // 180 m from 20 m: two whole sections.
    assert_eq!(p.sections.len(), 2);
    assert!((p.sections[0].start_m - 20.0).abs() < 1e-12);
}

fn compare_with_slow(speed: impl Fn(f64) -> f64, fs: f64, duration: f64) -> f64 {
    let (t, x, a) = recording(fs, duration, speed);
    let s = small_settings();
    let model = Model::table1();
    let span = SectionSpan {
        index: 0,
        start_m: 0.0,
        end_m: s.section_length_m(),
    };
    let data = Samples {
        time_s: &t,
        accel_mps2: &a,
        position_m: &x,
        sample_rate_hz: fs,
    };
    let mut d = Deriver::new();
    let fast = d
        .average(&span, &data, &[], Conversion::Roughness(&model), &s)
        .unwrap();
    let slow = slow_section(&t, &x, &a, fs, 0.0, &s, &model);
    assert_eq!(fast.psd.len(), slow.len());
    let peak = slow.iter().cloned().fold(0.0, f64::max);
    fast.psd
        .iter()
        .zip(&slow)
        .map(|(f, r)| (f - r).abs() / peak)
        .fold(0.0, f64::max)
}

#[test]
fn fast_derivation_equals_direct_summation_at_constant_speed() {
    // 10 m/s at 2 kHz: 200 samples per 1 m segment, so the grids coincide exactly.
    let err = compare_with_slow(|_| 10.0, 2000.0, 0.4);
    // Both are sums of the same O(1e3) terms in f64; 1e-9 of the peak is far above
    // rounding and far below any real discrepancy (a wrong bin or scaling is O(1)).
    assert!(err < 1e-9, "max relative difference {err:e}");
}

#[test]
fn fast_derivation_equals_direct_summation_at_variable_speed() {
    // 8 -> 12 m/s over the record: segment lengths in samples vary from 250 to 170.
    let err = compare_with_slow(|t| 8.0 + 10.0 * t, 2000.0, 0.5);
    assert!(err < 1e-9, "max relative difference {err:e}");
}

#[test]
fn every_section_is_derived_or_skipped() {
    let fs = 2000.0;
    // 10 m/s for 1.9 s = 19 m: 6 sections of 3 m and a 1 m tail.
    let (t, x, mut a) = recording(fs, 1.9, |_| 10.0);
    // A NaN run at 4.0-4.25 m (section 1) and a dropout reported at 6.5 m (section 2).
    for v in a.iter_mut().take(850).skip(800) {
        *v = f64::NAN;
    }
    let bad = vec![BadRange {
        range: 1300..1320,
        reason: "time gap of 0.01 s".into(),
    }];
    let data = Samples {
        time_s: &t,
        accel_mps2: &a,
        position_m: &x,
        sample_rate_hz: fs,
    };
    let s = small_settings();
    let out = derive_recording(
        &data,
        &bad,
        &TrackSource::Fixed(Model::table1()),
        &s,
        None,
        &|_, _| {},
    )
    .unwrap();
    let derived = out.sections.len();
    let skipped = out.skipped.len();
    // 6 whole sections plus the tail: each is somewhere.
    assert_eq!(derived + skipped, 7, "{:?}", out.skipped);
    let excluded: usize = out.sections.iter().map(|s| s.segments_excluded.len()).sum();
    assert!(
        excluded >= 2,
        "NaN and gap segments are excluded and listed: {:#?} {:#?}",
        out.sections
            .iter()
            .map(|s| &s.segments_excluded)
            .collect::<Vec<_>>(),
        out.skipped
    );
    assert!(out
        .sections
        .iter()
        .flat_map(|s| &s.segments_excluded)
        .any(|e| e.reason.to_string().contains("non-finite")));
    assert!(out
        .sections
        .iter()
        .flat_map(|s| &s.segments_excluded)
        .any(|e| matches!(&e.reason, railrough_derive::ExclusionReason::Fault(t) if t.contains("time gap"))));
}

#[test]
fn streaming_gives_the_same_sections_as_a_whole_recording() {
    let fs = 2000.0;
    let (t, x, mut a) = recording(fs, 2.05, |t| 9.0 + 2.0 * t);
    for v in a.iter_mut().take(1250).skip(1200) {
        *v = f64::NAN;
    }
    let bad = vec![BadRange {
        range: 2500..2502,
        reason: "gap: 0.01 s".into(),
    }];
    let s = small_settings();
    let track = TrackSource::Fixed(Model::table1());
    let data = Samples {
        time_s: &t,
        accel_mps2: &a,
        position_m: &x,
        sample_rate_hz: fs,
    };
    let whole = derive_recording(&data, &bad, &track, &s, Some(0.5), &|_, _| {}).unwrap();
    for chunk in [1usize, 333, 1000, 100_000] {
        let mut st = railrough_derive::StreamDeriver::new(s, track.clone(), Some(0.5), fs).unwrap();
        let mut i = 0;
        while i < t.len() {
            let j = (i + chunk).min(t.len());
            // Faults are delivered with the chunk in which they end.
            let f: Vec<BadRange> = bad
                .iter()
                .filter(|b| b.range.end > i && b.range.end <= j)
                .cloned()
                .collect();
            st.push(&t[i..j], &a[i..j], &x[i..j], f, j).unwrap();
            i = j;
        }
        let peak = st.peak_buffered();
        let streamed = st.finish().unwrap();
        assert_eq!(
            streamed.sections.len(),
            whole.sections.len(),
            "chunk {chunk}"
        );
        assert_eq!(streamed.skipped.len(), whole.skipped.len(), "chunk {chunk}");
        for (p, q) in streamed.sections.iter().zip(&whole.sections) {
            // Same samples, same arithmetic: identical up to the order of float sums.
            assert_eq!(p.segments_used, q.segments_used);
            for (u, w) in p.bands.iter().zip(&q.bands) {
                assert!((u.level_db - w.level_db).abs() < 1e-9, "chunk {chunk}");
            }
        }
        if chunk <= 1000 {
            // Bounded memory: about a section (3 m, ~700 samples) plus a chunk.
            assert!(peak < 1200 + chunk, "chunk {chunk}: peak {peak} samples");
        }
    }
}

#[test]
fn shape_corrected_conversion_is_exact_for_a_power_law_roughness() {
    use railrough_derive::section::{hann_power_kernel, shape_corrected_inverse_h2};
    let model = Model::table1();
    let (n, fs, v) = (5120usize, 25600.0, 20.0);
    let df = fs / n as f64;
    let dk = df / v;
    let kernel = hann_power_kernel(n);
    for a in [-1.0, -3.0] {
        let alpha = vec![a; n / 2 + 1];
        let c = shape_corrected_inverse_h2(&model, n, df, v, &kernel, &alpha, dk);
        for k in [4usize, 5, 13, 40, 267] {
            // Expected periodograms under the kernel, written out independently: the
            // roughness is the power law (flattened below half the line, as the model is),
            // the ABA is the same weighted by |H|^2.
            let (mut rough, mut aba) = (0.0, 0.0);
            for (u, w) in &kernel {
                let f = (k as f64 + u) * df;
                let s = ((k as f64 + u).abs().max(0.5 * k as f64) / k as f64).powf(a);
                let h2 = if f == 0.0 {
                    0.0
                } else {
                    model
                        .transfer_function(2.0 * std::f64::consts::PI * f.abs())
                        .norm_sqr()
                };
                rough += w * s;
                aba += w * s * h2;
            }
            // Identity up to rounding of 65-term sums.
            assert!((c[k] * aba / rough - 1.0).abs() < 1e-12, "a {a}, line {k}");
        }
    }
}
