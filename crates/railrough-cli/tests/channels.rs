//! Several acceleration channels in one run (`--accel-column` repeated, or a `[columns]`
//! table): each channel's sections, table rows and figures must be exactly those of a
//! one-channel file holding that column, labelled with the channel.

mod common;

use common::{model_file, railrough, run_on, stderr, temp_path, write_temp};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// 70 m at 20 m/s and 12.8 kHz: time, position and two channels. The left channel is a
/// fixed pseudo-random sequence (a linear congruential generator), with `gap` missing 30
/// samples;
/// the right one is a second sequence plus a 400 Hz tone (a 50 mm corrugation at 20 m/s),
/// complete. Values printed with 6 decimals, as a logger would.
fn rows(gap: bool) -> Vec<[String; 4]> {
    let rate = 12_800.0;
    let n = (70.0 / 20.0 * rate) as usize;
    let (mut a, mut b): (u64, u64) = (0x2545_F491_4F6C_DD1D, 0x9E37_79B9_7F4A_7C15);
    let next = |s: &mut u64| {
        *s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 20.0
    };
    (0..n)
        .map(|i| {
            let t = i as f64 / rate;
            let left = next(&mut a);
            let right = next(&mut b) + 30.0 * (std::f64::consts::TAU * 400.0 * t).sin();
            let missing = gap && (20_000..20_030).contains(&i);
            [
                format!("{t:.9}"),
                format!("{:.6}", 20.0 * t),
                if missing {
                    String::new()
                } else {
                    format!("{left:.6}")
                },
                format!("{right:.6}"),
            ]
        })
        .collect()
}

/// The two-channel file (`t;x;acc_l;acc_r`, semicolons, as some loggers write) and the two
/// one-channel files in railrough's own format; `gap`: the left channel misses samples.
fn files_with(gap: bool) -> (PathBuf, PathBuf, PathBuf) {
    let r = rows(gap);
    let mut both = String::from("t;x;acc_l;acc_r\n");
    let mut left = String::from("time_s,position_m,accel_mps2\n");
    let mut right = left.clone();
    for [t, x, l, rr] in &r {
        both.push_str(&format!("{t};{x};{l};{rr}\n"));
        left.push_str(&format!(
            "{t},{x},{}\n",
            if l.is_empty() { "NaN" } else { l }
        ));
        right.push_str(&format!("{t},{x},{rr}\n"));
    }
    (
        write_temp("both.csv", &both),
        write_temp("left.csv", &left),
        write_temp("right.csv", &right),
    )
}

fn files() -> (PathBuf, PathBuf, PathBuf) {
    files_with(true)
}

const TWO: [&str; 6] = [
    "--time-column",
    "t",
    "--position-column",
    "x",
    "--accel-column",
    "left=acc_l",
];

fn json_of(command: &str, rec: &Path, model: &Path, extra: &[&str]) -> Value {
    let mut args = extra.to_vec();
    args.push("--json");
    let out = run_on(command, rec, model, &args);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The objects of `v[key]` labelled `label`, with the label taken out.
fn of_channel(v: &Value, key: &str, label: &str) -> Vec<Value> {
    v[key]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["channel"] == label)
        .map(|s| {
            let mut s = s.clone();
            s.as_object_mut().unwrap().remove("channel");
            s
        })
        .collect()
}

fn two_channel_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a: Vec<&str> = TWO.to_vec();
    a.extend(["--accel-column", "right=acc_r"]);
    a.extend_from_slice(extra);
    a
}

#[test]
fn each_channel_of_a_two_channel_file_derives_as_its_own_file() {
    let (both, left, right) = files();
    let model = model_file();
    let csv = temp_path("bands.csv");
    let figures = temp_path("figures");
    let extra = [
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        figures.to_str().unwrap(),
    ];
    let multi = json_of("derive", &both, &model, &two_channel_args(&extra));
    let labels: Vec<&str> = multi["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["left", "right"]);
    for (label, single) in [("left", &left), ("right", &right)] {
        let one = json_of("derive", single, &model, &[]);
        // Exact equality: the same samples through the same pipeline.
        assert_eq!(
            of_channel(&multi, "sections", label),
            *one["sections"].as_array().unwrap(),
            "{label}"
        );
        assert_eq!(
            of_channel(&multi, "skipped", label),
            *one["skipped"].as_array().unwrap(),
            "{label}"
        );
        assert_eq!(
            of_channel(&multi, "faults", label),
            *one["faults"].as_array().unwrap(),
            "{label}"
        );
    }
    // Only the left channel has the missing samples.
    assert!(!of_channel(&multi, "faults", "left").is_empty());
    assert!(of_channel(&multi, "faults", "right").is_empty());

    // The long table: one row per channel x section x band, levels as in the JSON.
    let table = std::fs::read_to_string(&csv).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "channel",
            "section",
            "start_m",
            "end_m",
            "speed_mps",
            "wavelength_m",
            "level_db",
            "limit_db",
            "exceedance_db",
            "resolved",
            "trustworthy"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let bands = |label: &str| {
        of_channel(&multi, "sections", label)[0]["bands"]
            .as_array()
            .unwrap()
            .clone()
    };
    assert_eq!(rows.len(), bands("left").len() + bands("right").len());
    for label in ["left", "right"] {
        let mine: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == label).collect();
        for (r, b) in mine.iter().zip(bands(label)) {
            let level: f64 = r[6].parse().unwrap();
            // The CSV prints the shortest text that reads back as the same number.
            assert_eq!(level.to_bits(), b["level_db"].as_f64().unwrap().to_bits());
        }
    }
    // The right channel's 50 mm tone stands out in its own rows only.
    let level_50mm = |label: &str| -> f64 {
        rows.iter()
            .find(|r| r[0] == label && r[5] == "0.05")
            .map(|r| r[6].parse().unwrap())
            .unwrap()
    };
    assert!(level_50mm("right") > level_50mm("left") + 10.0, "{table}");

    // Figures per channel: one section, so the per-section spectrum of each.
    for label in ["left", "right"] {
        let f = figures.join(format!("{label}-section-000.svg"));
        assert!(f.exists(), "{}", f.display());
    }
}

#[test]
fn a_single_accel_column_keeps_the_one_channel_document() {
    let (both, left, _) = files();
    let model = model_file();
    let labelled = json_of("derive", &both, &model, &TWO);
    let plain = json_of("derive", &left, &model, &[]);
    assert!(labelled.get("channels").is_none());
    assert_eq!(labelled["sections"], plain["sections"]);
    assert!(labelled["sections"][0].get("channel").is_none());
}

#[test]
fn identify_and_separate_take_several_channels() {
    let (both, left, right) = files();
    let model = model_file();
    // 30 x 4 m sections fit in the 70 m; one roughness model keeps the fit short.
    let id = ["--segment-length", "4", "--roughness-order", "1"];
    let multi = json_of("identify", &both, &model, &two_channel_args(&id));
    for (label, single) in [("left", &left), ("right", &right)] {
        let one = json_of("identify", single, &model, &id);
        assert_eq!(
            of_channel(&multi, "sections", label),
            *one["sections"].as_array().unwrap(),
            "{label}"
        );
    }
    // Synchronous averaging needs uninterrupted data: both channels complete.
    let (both, left, right) = files_with(false);
    let multi = json_of("separate", &both, &model, &two_channel_args(&[]));
    for (label, single) in [("left", &left), ("right", &right)] {
        let one = json_of("separate", single, &model, &[]);
        assert_eq!(
            of_channel(&multi, "sections", label),
            *one["sections"].as_array().unwrap(),
            "{label}"
        );
    }
}

#[test]
fn a_columns_table_does_what_the_column_options_do() {
    let (both, _, _) = files();
    let model = model_file();
    let table = write_temp(
        "columns.toml",
        "[columns]\ntime = \"t\"\nposition = \"x\"\naccel = [\"left=acc_l\", \"right=acc_r\"]\n\
         delimiter = \"semicolon\"\n",
    );
    let by_table = json_of(
        "derive",
        &both,
        &model,
        &["--columns", table.to_str().unwrap()],
    );
    let by_flags = json_of("derive", &both, &model, &two_channel_args(&[]));
    assert_eq!(by_table["sections"], by_flags["sections"]);

    let bad = write_temp("bad.toml", "[columns]\nacel = \"a\"\n");
    let out = railrough(&[
        "derive",
        both.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--columns",
        bad.to_str().unwrap(),
    ]);
    common::assert_input_error(&out, &["--columns", "acel"]);
}

#[test]
fn two_channels_with_one_label_are_refused() {
    let (both, _, _) = files();
    let model = model_file();
    let out = run_on(
        "derive",
        &both,
        &model,
        &[
            "--time-column",
            "t",
            "--position-column",
            "x",
            "--accel-column",
            "a=acc_l",
            "--accel-column",
            "a=acc_r",
        ],
    );
    common::assert_input_error(&out, &["--accel-column", "'a'"]);
}

#[test]
fn separate_writes_one_wheel_file_per_channel() {
    let (both, left, right) = files_with(false);
    let model = model_file();
    let dir = temp_path("wheels");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("wheel.json");
    let multi = json_of(
        "separate",
        &both,
        &model,
        &two_channel_args(&["--wheel-out", out.to_str().unwrap()]),
    );
    assert!(
        !out.exists(),
        "with two channels the plain name is not written"
    );
    for (label, single) in [("left", &left), ("right", &right)] {
        let own = dir.join(format!("{label}-wheel.json"));
        let alone = dir.join(format!("alone-{label}.json"));
        json_of(
            "separate",
            single,
            &model,
            &["--wheel-out", alone.to_str().unwrap()],
        );
        let read = |p: &Path| -> Value {
            serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| {
                panic!("{}: {e}", p.display());
            }))
            .unwrap()
        };
        // Each channel's file is the wheel of a one-channel run on that column.
        assert_eq!(read(&own)["bands"], read(&alone)["bands"], "{label}");
        assert!(read(&own)["bands"]
            .as_array()
            .is_some_and(|b| !b.is_empty()));
        let listed: Vec<&Value> = multi["channels"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["label"] == label)
            .collect();
        assert_eq!(
            listed[0]["wheel_out"]["path"].as_str(),
            own.to_str(),
            "{multi}"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}
