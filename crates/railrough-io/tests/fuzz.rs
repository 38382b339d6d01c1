//! Fuzzing the readers with proptest: random bytes and structured, nearly valid text never
//! panic, and whatever is accepted satisfies the readers' guarantees.
//!
//! Each property runs `RAILROUGH_FUZZ_CASES` cases (default 256, a few seconds in all).
//! A longer run:
//!
//! ```text
//! RAILROUGH_FUZZ_CASES=100000 cargo test --release -p railrough-io --test fuzz
//! ```

use proptest::prelude::*;
use railrough_io::{
    parse_model, read_profile_from_reader, read_recording_from_reader, FaultKind, IoError,
    ReadOptions, Recording, RecordingReader,
};

fn cases() -> u32 {
    std::env::var("RAILROUGH_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        // Failure persistence files would land in the source tree; shrinking output in the
        // test log is enough to reproduce.
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// What every accepted recording guarantees.
fn check_recording(rec: &Recording) {
    let n = rec.len();
    assert!(n >= 2);
    assert_eq!(rec.accel_mps2.len(), n);
    assert_eq!(rec.position_m.len(), n);
    if let Some(v) = &rec.speed_mps {
        assert_eq!(v.len(), n);
        assert!(v.iter().all(|v| v.is_finite()));
    }
    assert!(rec.sample_rate_hz.is_finite() && rec.sample_rate_hz > 0.0);
    assert!(rec.time_s.iter().all(|t| t.is_finite()));
    assert!(rec.time_s.windows(2).all(|w| w[1] > w[0]));
    assert!(rec.position_m.iter().all(|x| x.is_finite()));
    let mut prev = (0, 0);
    for f in &rec.faults {
        assert!(f.start_index < f.end_index && f.end_index <= n, "{f:?}");
        assert!(f.start_m <= f.end_m, "{f:?}");
        assert!((f.start_index, f.end_index) >= prev, "sorted");
        prev = (f.start_index, f.end_index);
    }
    // The NonFinite faults cover exactly the non-finite accelerations.
    let mut covered = vec![false; n];
    for f in rec.faults.iter().filter(|f| f.kind == FaultKind::NonFinite) {
        covered[f.start_index..f.end_index].fill(true);
    }
    for (i, a) in rec.accel_mps2.iter().enumerate() {
        assert_eq!(covered[i], !a.is_finite(), "row {i}");
    }
    // Outside the reversing runs, positions do not decrease.
    let mut reversing = vec![false; n];
    for f in rec.faults.iter().filter(|f| f.kind == FaultKind::Reversing) {
        reversing[f.start_index..f.end_index].fill(true);
    }
    let kept: Vec<f64> = (0..n)
        .filter(|&i| !reversing[i])
        .map(|i| rec.position_m[i])
        .collect();
    assert!(kept.windows(2).all(|w| w[1] >= w[0]));
}

/// Reads in chunks of `size` rows; the result must be the whole read's.
fn read_streamed(text: &[u8], opts: &ReadOptions, size: usize) -> Result<Recording, IoError> {
    let mut reader = RecordingReader::new(text, opts)?;
    let mut rec = Recording {
        time_s: vec![],
        accel_mps2: vec![],
        position_m: vec![],
        sample_rate_hz: reader.sample_rate_hz(),
        position_source: reader.position_source(),
        speed_mps: reader.has_speed_column().then(Vec::new),
        faults: vec![],
        channel_labels: reader.channel_labels().to_vec(),
        extra_channels: vec![],
        extra_faults: vec![],
    };
    while let Some(c) = reader.next_chunk(size)? {
        rec.time_s.extend_from_slice(&c.time_s);
        rec.accel_mps2.extend_from_slice(&c.accel_mps2);
        rec.position_m.extend_from_slice(&c.position_m);
        if let (Some(all), Some(part)) = (&mut rec.speed_mps, &c.speed_mps) {
            all.extend_from_slice(part);
        }
        rec.faults.extend(c.faults);
    }
    rec.faults
        .sort_by_key(|f| (f.start_index, f.end_index, f.kind));
    Ok(rec)
}

fn same_outcome(a: &Result<Recording, IoError>, b: &Result<Recording, IoError>) -> bool {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    match (a, b) {
        (Ok(a), Ok(b)) => {
            bits(&a.time_s) == bits(&b.time_s)
                && bits(&a.accel_mps2) == bits(&b.accel_mps2)
                && bits(&a.position_m) == bits(&b.position_m)
                && a.faults == b.faults
        }
        (Err(a), Err(b)) => a.to_string() == b.to_string(),
        _ => false,
    }
}

/// One data row of a nearly valid recording.
#[derive(Debug, Clone)]
enum Step {
    Normal,
    Gap(u8),
    Jitter(f64),
    Repeat,
    Back,
}

#[derive(Debug, Clone)]
struct Row {
    step: Step,
    accel: Option<f64>,
    hold_accel: bool,
    speed: f64,
    special: Option<(usize, &'static str)>,
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        // Rare fatal steps, so that most recordings get far and some get to the end.
        3000 => Just(Step::Normal),
        10 => (2u8..20).prop_map(Step::Gap),
        2 => (-0.5f64..0.5).prop_map(Step::Jitter),
        1 => Just(Step::Repeat),
        1 => Just(Step::Back),
    ]
}

const SPECIALS: &[&str] = &[
    "", "nan", "NaN", "inf", "-inf", "abc", "1e400", "-0", " 7 ", "\"3\"", "0x10", "1,5", "\u{e9}",
];

fn row() -> impl Strategy<Value = Row> {
    (
        step(),
        prop_oneof![10 => (-50.0f64..50.0).prop_map(Some), 1 => Just(None)],
        prop::bool::weighted(0.2),
        prop_oneof![10 => 5.0f64..30.0, 1 => Just(0.0), 1 => -5.0f64..0.0],
        prop::option::weighted(0.002, (0usize..5, prop::sample::select(SPECIALS))),
    )
        .prop_map(|(step, accel, hold_accel, speed, special)| Row {
            step,
            accel,
            hold_accel,
            speed,
            special,
        })
}

const COLUMNS: &[&str] = &["time_s", "accel_mps2", "position_m", "speed_mps", "extra"];

/// Usually time and acceleration with some of the other columns; sometimes any subset.
fn header() -> impl Strategy<Value = Vec<&'static str>> {
    prop_oneof![
        9 => prop::sample::subsequence(&COLUMNS[2..], 0..=3).prop_map(|mut rest| {
            rest.extend_from_slice(&COLUMNS[..2]);
            rest
        }),
        1 => prop::sample::subsequence(COLUMNS, 0..=COLUMNS.len()),
    ]
    .prop_shuffle()
}

/// Renders rows under a header, with the given line end, at 1 kHz.
fn render(header: &[&str], rows: &[Row], line_end: &str, comments: bool) -> String {
    let mut s = header.join(",");
    s.push_str(line_end);
    let (mut t, mut x, mut a) = (0.0f64, 0.0f64, 0.0f64);
    for (i, r) in rows.iter().enumerate() {
        let dt = 1e-3;
        t += match r.step {
            Step::Normal => dt,
            Step::Gap(k) => dt * k as f64,
            Step::Jitter(e) => dt * (1.0 + e),
            Step::Repeat => 0.0,
            Step::Back => -dt,
        };
        x += r.speed * dt;
        if !r.hold_accel {
            a = r.accel.unwrap_or(f64::NAN);
        }
        let fields: Vec<String> = header
            .iter()
            .enumerate()
            .map(|(k, name)| match r.special {
                Some((col, text)) if col == k => text.to_string(),
                _ => match *name {
                    "time_s" => format!("{t}"),
                    "accel_mps2" => format!("{a}"),
                    "position_m" => format!("{x}"),
                    "speed_mps" => format!("{}", r.speed),
                    _ => format!("row{i}"),
                },
            })
            .collect();
        s.push_str(&fields.join(","));
        s.push_str(line_end);
        if comments && i % 97 == 5 {
            s.push_str("# note");
            s.push_str(line_end);
            s.push_str(line_end);
        }
    }
    s
}

fn recording_text() -> impl Strategy<Value = String> {
    (
        header(),
        prop::collection::vec(row(), 0..1500),
        prop::sample::select(&["\n", "\r\n", "\r"][..]),
        any::<bool>(),
    )
        .prop_map(|(h, rows, end, comments)| render(&h, &rows, end, comments))
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_bytes_never_panic_the_recording_reader(bytes in prop::collection::vec(any::<u8>(), 0..2000)) {
        for opts in [ReadOptions::default(), ReadOptions::with_speed(10.0)] {
            if let Ok(rec) = read_recording_from_reader(&bytes[..], &opts) {
                check_recording(&rec);
            }
        }
        let _ = read_profile_from_reader(&bytes[..]);
    }

    #[test]
    fn nearly_valid_recordings_never_panic_and_stream_the_same(
        text in recording_text(),
        size in 1usize..300,
        speed in prop::option::of(0.5f64..30.0),
    ) {
        let opts = ReadOptions { constant_speed: speed, ..ReadOptions::default() };
        let whole = read_recording_from_reader(text.as_bytes(), &opts);
        if let Ok(rec) = &whole {
            check_recording(rec);
        }
        let streamed = read_streamed(text.as_bytes(), &opts, size);
        prop_assert!(same_outcome(&whole, &streamed), "whole {:?}\nstreamed {:?}", whole.as_ref().err(), streamed.as_ref().err());
    }

    #[test]
    fn random_text_never_panics_the_model_parser(text in "\\PC{0,400}") {
        let _ = parse_model(&text);
    }
}

const MODEL_KEYS: &[&str] = &[
    "wheel_mass",
    "bogie_mass",
    "suspension_stiffness",
    "suspension_damping",
    "wheel_diameter",
    "model",
    "contact_stiffness",
    "rail_mass",
    "rail_bending_stiffness",
    "foundation_stiffness",
    "foundation_damping",
    "other",
];

fn toml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (1e-3f64..1e10).prop_map(|x| format!("{x:e}")),
        2 => any::<i64>().prop_map(|i| i.to_string()),
        1 => any::<f64>().prop_map(|x| format!("{x:?}").replace("NaN", "nan")),
        1 => prop::sample::select(&["nan", "inf", "-inf", "0", "-1.0", "true", "\"euler-winkler\"", "\"x\"", "[1, 2]", "{ a = 1 }", "1979-05-27"][..]).prop_map(str::to_string),
    ]
}

fn model_text() -> impl Strategy<Value = String> {
    let table = (
        prop::sample::select(&["vehicle", "track", "run", "vehicle.sub"][..]),
        prop::collection::vec((prop::sample::select(MODEL_KEYS), toml_value()), 0..10),
    );
    prop::collection::vec(table, 0..4).prop_map(|tables| {
        let mut s = String::new();
        for (name, keys) in tables {
            s.push_str(&format!("[{name}]\n"));
            for (k, v) in keys {
                s.push_str(&format!("{k} = {v}\n"));
            }
        }
        s
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn nearly_valid_models_never_panic_and_accepted_ones_are_in_range(text in model_text()) {
        if let Ok(m) = parse_model(&text) {
            let v = m.vehicle;
            let t = m.track;
            for x in [v.m_w, v.m_b, v.k1, v.wheel_diameter, t.k_h, t.m_r, t.ei, t.k_f, t.c_f] {
                prop_assert!(x.is_finite() && x > 0.0);
            }
            prop_assert!(v.c1.is_finite() && v.c1 >= 0.0);
        }
    }
}
