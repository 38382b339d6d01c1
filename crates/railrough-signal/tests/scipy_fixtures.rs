//! Comparisons with fixtures generated from scipy by `reference/gen_signal_fixtures.py`.
//!
//! Tolerance for densities: `|rust - scipy| <= 1e-9 |scipy| + 1e-12 max(scipy)`, i.e. a
//! relative error of at most 1e-9 in every bin, with an absolute floor of 1e-12 of the peak
//! density for bins that are zero up to rounding (the DC bin after mean removal with the
//! boxcar window, where both sides hold rounding noise around 1e-30). Both implementations
//! are FFTs in f64 whose rounding errors are around 1e-15 relative, so 1e-9 leaves a wide
//! margin while still catching any scaling or indexing error.

use std::path::PathBuf;

use railrough_signal::{
    distance_segments, hann, periodogram, welch, Detrend, Periodogram, Psd, Window,
};
use serde_json::Value;

const REL_TOL: f64 = 1e-9;
const FLOOR_OF_PEAK: f64 = 1e-12;

fn fixtures(kind: &str) -> Vec<(String, Value)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("fixture directory exists") {
        let path = entry.expect("readable directory entry").path();
        if path.extension().is_some_and(|e| e == "json") {
            let text = std::fs::read_to_string(&path).expect("readable fixture");
            let v: Value = serde_json::from_str(&text).expect("valid JSON fixture");
            if v["kind"] == kind {
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                out.push((name, v));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn detrend(v: &Value) -> Detrend {
    match v.as_str().expect("detrend string") {
        "none" => Detrend::None,
        "constant" => Detrend::Constant,
        "linear" => Detrend::Linear,
        other => panic!("unknown detrend {other}"),
    }
}

fn assert_psd_matches(name: &str, psd: &Psd, case: &Value) {
    let freq = floats(&case["freq_hz"]);
    let density = floats(&case["density"]);
    assert_eq!(psd.density.len(), density.len(), "{name}: bin count");
    assert_eq!(psd.freq_hz.len(), freq.len(), "{name}: frequency count");
    let peak = density.iter().fold(0.0_f64, |m, &p| m.max(p.abs()));
    let mut worst_rel = 0.0_f64;
    for (k, (&got, &want)) in psd.density.iter().zip(&density).enumerate() {
        let tol = REL_TOL * want.abs() + FLOOR_OF_PEAK * peak;
        assert!(
            (got - want).abs() <= tol,
            "{name}: density[{k}] = {got:e}, scipy {want:e}"
        );
        if want.abs() > FLOOR_OF_PEAK * peak {
            worst_rel = worst_rel.max((got - want).abs() / want.abs());
        }
    }
    println!("{name}: worst relative density error {worst_rel:.2e}");
    for (k, (&got, &want)) in psd.freq_hz.iter().zip(&freq).enumerate() {
        // Frequencies are k * fs / n computed the same way as numpy; allow a few ulps.
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{name}: freq[{k}] = {got}, scipy {want}"
        );
    }
}

#[test]
fn welch_matches_scipy_for_all_fixture_cases() {
    let cases = fixtures("welch");
    // The script writes seven Welch cases; fewer means a fixture went missing.
    assert_eq!(cases.len(), 7, "welch fixtures found: {cases:?}");
    let mut shared = Periodogram::new();
    for (name, case) in &cases {
        let x = floats(&case["x"]);
        let fs = case["fs_hz"].as_f64().unwrap();
        let nperseg = case["nperseg"].as_u64().unwrap() as usize;
        let noverlap = case["noverlap"].as_u64().unwrap() as usize;
        let d = detrend(&case["detrend"]);
        let psd = welch(&x, fs, nperseg, noverlap, d).expect("valid welch input");
        assert_psd_matches(name, &psd, case);
        // The planner reused across lengths must give the same answer.
        let again = shared.welch(&x, fs, nperseg, noverlap, d).unwrap();
        assert_psd_matches(name, &again, case);
    }
}

#[test]
fn periodogram_matches_scipy_for_boxcar_and_hann() {
    let cases = fixtures("periodogram");
    assert_eq!(cases.len(), 5, "periodogram fixtures found: {cases:?}");
    let mut planned = Periodogram::new();
    let mut seen = [false; 2];
    for (name, case) in &cases {
        let x = floats(&case["x"]);
        let fs = case["fs_hz"].as_f64().unwrap();
        let d = detrend(&case["detrend"]);
        let window = match case["window"].as_str().unwrap() {
            "boxcar" => Window::Boxcar,
            "hann" => Window::Hann,
            other => panic!("unknown window {other}"),
        };
        seen[window as usize] = true;
        let psd = periodogram(&x, fs, window, d).expect("valid periodogram input");
        assert_psd_matches(name, &psd, case);
        if window == Window::Hann {
            assert_psd_matches(name, &planned.psd(&x, fs, d).unwrap(), case);
        }
    }
    assert!(seen.iter().all(|&s| s), "both windows are covered");
}

#[test]
fn single_segment_welch_equals_hann_periodogram() {
    // The fixture with nperseg = len and noverlap = 0 is one Hann periodogram; the planned
    // periodogram must reproduce scipy's welch output for it.
    let cases = fixtures("welch");
    let (name, case) = cases
        .iter()
        .find(|(_, c)| c["noverlap"] == 0)
        .expect("a single-segment welch fixture");
    let x = floats(&case["x"]);
    assert_eq!(case["nperseg"].as_u64().unwrap() as usize, x.len());
    let psd = Periodogram::new()
        .psd(
            &x,
            case["fs_hz"].as_f64().unwrap(),
            detrend(&case["detrend"]),
        )
        .unwrap();
    assert_psd_matches(name, &psd, case);
}

#[test]
fn hann_matches_scipy_get_window() {
    let cases = fixtures("hann");
    assert_eq!(cases.len(), 1);
    let windows = cases[0].1["windows"].as_object().unwrap();
    assert!(windows.len() >= 8);
    for (n, w) in windows {
        let n: usize = n.parse().unwrap();
        let want = floats(w);
        let got = hann(n);
        assert_eq!(got.len(), want.len());
        for (i, (&g, &e)) in got.iter().zip(&want).enumerate() {
            // scipy evaluates 0.5 + 0.5 cos(x) on a linspace, we evaluate sin^2: the two
            // agree to a few ulps of the peak value 1.
            assert!((g - e).abs() <= 1e-15, "hann({n})[{i}] = {g}, scipy {e}");
        }
    }
}

#[test]
fn distance_segments_at_constant_speed_are_scipy_welch_segments() {
    let cases = fixtures("distance");
    assert_eq!(cases.len(), 1);
    let (name, case) = &cases[0];
    let x = floats(&case["x"]);
    let fs = case["fs_hz"].as_f64().unwrap();
    let speed = case["speed_m_s"].as_f64().unwrap();
    let start_index = case["start_index"].as_u64().unwrap() as usize;
    let nperseg = case["nperseg"].as_u64().unwrap() as usize;
    let noverlap = case["noverlap"].as_u64().unwrap() as usize;
    let n_segments = case["n_segments"].as_u64().unwrap() as usize;
    let positions: Vec<f64> = (0..x.len()).map(|i| i as f64 * speed / fs).collect();

    let segments = distance_segments(
        &positions,
        case["start_m"].as_f64().unwrap(),
        case["segment_length_m"].as_f64().unwrap(),
        n_segments,
        case["overlap"].as_f64().unwrap(),
    )
    .expect("the record covers the segments");
    assert_eq!(segments.len(), n_segments);
    for (i, s) in segments.iter().enumerate() {
        let start = start_index + i * (nperseg - noverlap);
        assert_eq!(s.range, start..start + nperseg, "segment {i}");
    }

    let d = detrend(&case["detrend"]);
    let mut planner = Periodogram::new();
    let mut sum = vec![0.0; nperseg / 2 + 1];
    let mut one = Vec::new();
    for s in &segments {
        planner
            .psd_into(&x[s.range.clone()], fs, d, &mut one)
            .unwrap();
        sum.iter_mut().zip(&one).for_each(|(a, p)| *a += p);
    }
    let density: Vec<f64> = sum.iter().map(|p| p / n_segments as f64).collect();
    let psd = Psd {
        freq_hz: railrough_signal::one_sided_freqs(nperseg, fs),
        density,
    };
    assert_psd_matches(name, &psd, case);
}

#[test]
fn fixture_headers_name_script_versions_and_seed() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let mut total_bytes = 0;
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        total_bytes += std::fs::metadata(&path).unwrap().len();
        count += 1;
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let h = &v["header"];
        assert_eq!(
            h["generator"], "reference/gen_signal_fixtures.py",
            "{path:?}"
        );
        for key in ["numpy", "scipy", "case", "description"] {
            assert!(h[key].is_string(), "{path:?} header lacks {key}");
        }
        assert!(h["seed"].is_u64(), "{path:?} header lacks the seed");
    }
    assert_eq!(count, 14);
    // The fixtures are committed; keep them small.
    assert!(total_bytes < 2_000_000, "fixtures take {total_bytes} bytes");
}
