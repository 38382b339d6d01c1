//! `railrough reproduce` end to end: the figures of the paper's experiments, from the binary.

mod common;

use common::{assert_every_figure_has_its_table, table_of};
use std::process::Command;

fn number(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut cur = v;
    for p in path {
        cur = &cur[*p];
    }
    cur.as_f64()
        .unwrap_or_else(|| panic!("summary.json has no number at {path:?}"))
}

#[test]
fn reproduce_meets_the_papers_results_and_writes_its_figures() {
    let dir = std::env::temp_dir().join(format!("railrough-reproduce-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_railrough"))
        .args(["reproduce", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("run railrough");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "reproduce failed: {stderr}");
    assert!(!stderr.contains("panicked"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("paper") && stdout.contains("ours"),
        "{stdout}"
    );

    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let s: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");

    // The acceptance criteria, figure by figure.
    let p2 = number(&s, &["p2_hz"]);
    assert!((61.0..=63.0).contains(&p2), "P2 {p2} Hz");
    let exact = number(&s, &["fig1b", "max_error_db_exact"]);
    assert!(exact <= 1.0, "exact-parameter error {exact} dB");
    for key in ["max_error_db_kf_minus20", "max_error_db_kf_plus20"] {
        let e = number(&s, &["fig1b", key]);
        assert!((2.0..=6.0).contains(&e), "{key} = {e} dB");
    }
    let kf = number(&s, &["table2", "actual_mw", "foundation_stiffness"]);
    assert!((kf / 77.0e6 - 1.0).abs() <= 0.05, "identified k'f {kf}");
    let true_f = number(
        &s,
        &["fig2b", "long_wave_error_db_mw_plus20_true_foundation"],
    );
    let ident_f = number(
        &s,
        &[
            "fig2b",
            "long_wave_error_db_mw_plus20_identified_foundation",
        ],
    );
    assert!(
        ident_f < true_f,
        "identified {ident_f} dB vs true {true_f} dB"
    );
    let id_err = number(&s, &["fig2b", "max_error_db_identified"]);
    assert!(id_err <= 1.0, "identified-parameter error {id_err} dB");
    let rail = number(&s, &["fig3", "rail_max_error_db"]);
    assert!(rail <= 1.0, "rail after separation {rail} dB");
    let wheel = number(&s, &["fig3", "wheel_max_error_db"]);
    assert!(wheel <= 5.0, "wheel {wheel} dB");

    for stem in ["fig1b", "fig2a", "fig2b", "fig3", "hf"] {
        for ext in ["svg", "png"] {
            let f = dir.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
            // An empty or header-only file would be a broken figure.
            assert!(len > 2000, "{} is {len} bytes", f.display());
        }
    }
    for csv in ["fig1b.csv", "fig2b.csv", "fig3.csv", "table2.csv"] {
        assert!(dir.join(csv).exists(), "{csv}");
    }
    // Every figure has its numbers beside it, in a table of the same name.
    assert_every_figure_has_its_table(&dir);
    // The band tables hold the levels the summary's errors were taken from: the largest
    // difference of two columns is the error, to the tables' 3 decimals (two roundings of
    // 0.0005 dB each).
    for (table, derived, actual, path) in [
        (
            "fig1b.csv",
            "exact_db",
            "actual_db",
            ["fig1b", "max_error_db_exact"],
        ),
        (
            "fig1b.csv",
            "kf_plus20_db",
            "actual_db",
            ["fig1b", "max_error_db_kf_plus20"],
        ),
        (
            "fig2b.csv",
            "identified_db",
            "actual_db",
            ["fig2b", "max_error_db_identified"],
        ),
        (
            "fig3.csv",
            "derived_rail_db",
            "actual_rail_db",
            ["fig3", "rail_max_error_db"],
        ),
    ] {
        let (header, rows) = table_of(&dir.join(table));
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (d, a) = (col(derived), col(actual));
        let largest = rows
            .iter()
            .filter(|r| !r[d].is_empty() && !r[a].is_empty())
            .map(|r| (r[d].parse::<f64>().unwrap() - r[a].parse::<f64>().unwrap()).abs())
            .fold(0.0, f64::max);
        let want = number(&s, &path);
        assert!(
            (largest - want).abs() <= 1e-3 + 1e-9,
            "{table}: {largest} vs {want}"
        );
    }
    // The transfer function's table: |H| in dB over frequency, and the P2 marker at the
    // summary's |H| peak.
    let (header, rows) = table_of(&dir.join("hf.csv"));
    assert_eq!(header, ["series", "frequency_hz", "h_db_re_1_mps2_per_m"]);
    let p2_row = rows
        .iter()
        .find(|r| r[0].starts_with("marker: P2"))
        .unwrap();
    // The same f64, written in its shortest round-trip form by both.
    assert_eq!(
        p2_row[1].parse::<f64>().unwrap().to_bits(),
        number(&s, &["p2_accel_peak_hz"]).to_bits()
    );
    assert!(rows.len() > 400, "{} rows", rows.len());
    // Fig. 2(a): the ABA spectrum and both transfer functions, in dB over frequency.
    let (header, rows) = table_of(&dir.join("fig2a.csv"));
    assert_eq!(header, ["series", "frequency_hz", "aba_psd_db"]);
    assert!(rows.iter().any(|r| r[0] == "ABA (simulated)"));
    assert!(rows.iter().any(|r| r[0].starts_with("fitted |H|")));
    let _ = std::fs::remove_dir_all(&dir);
}
