//! Helpers the CLI integration tests share: the Table 1 model file, temporary paths, and
//! running the binary.

// Each test binary compiles this module and uses only some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The paper's Table 1 vehicle and track as a model file (SI units).
pub const TABLE1: &str = r#"
[vehicle]
wheel_mass = 600.0
bogie_mass = 1000.0
suspension_stiffness = 1.40e6
suspension_damping = 30.0e3
wheel_diameter = 1.1

[track]
contact_stiffness = 1.35e9
rail_mass = 56.0
rail_bending_stiffness = 4.86e6
foundation_stiffness = 77.0e6
foundation_damping = 32.8e3
"#;

/// A fresh path in the temporary directory, unique per test binary, process and call.
pub fn temp_path(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!(
        "railrough-{}-{}-{n}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ))
}

/// Writes `text` to a fresh temporary file named after `name`.
pub fn write_temp(name: &str, text: &str) -> PathBuf {
    let path = temp_path(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A fresh model file holding [`TABLE1`].
pub fn model_file() -> PathBuf {
    write_temp("model.toml", TABLE1)
}

/// Runs the `railrough` binary with `args`.
pub fn railrough(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railrough"))
        .args(args)
        .output()
        .expect("the railrough binary runs")
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `railrough <command> <rec> --model <model> [extra]`.
pub fn run_on(command: &str, rec: &Path, model: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        command,
        rec.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    railrough(&args)
}

/// Runs `railrough derive <rec> --model <model> [extra]`.
pub fn derive(rec: &Path, model: &Path, extra: &[&str]) -> Output {
    run_on("derive", rec, model, extra)
}

/// An input error: exit 1, one or two lines starting `error: ` that name every needle,
/// nothing on stdout, no panic or backtrace hint.
pub fn assert_input_error(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    assert!(err.starts_with("error: "), "{err}");
    assert!((1..=2).contains(&err.trim_end().lines().count()), "{err}");
    for n in needles {
        assert!(err.contains(n), "message should name '{n}': {err}");
    }
    assert!(out.stdout.is_empty());
}

/// A CSV table's header and rows, cells split at commas outside quotes (a series name in a
/// figure's table may hold one).
pub fn table_of(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let split = |l: &str| {
        let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
        for ch in l.chars() {
            match ch {
                '"' => quoted = !quoted,
                ',' if !quoted => cells.push(std::mem::take(&mut cell)),
                _ => cell.push(ch),
            }
        }
        cells.push(cell);
        cells
    };
    let mut lines = text.lines();
    let header = split(lines.next().unwrap());
    (header, lines.map(split).collect())
}

/// Asserts that every figure (SVG or PNG) in `dir` has its table beside it (the same name,
/// `.csv`); returns the number of figures.
pub fn assert_every_figure_has_its_table(dir: &Path) -> usize {
    let mut figures = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "svg" || e == "png") {
            assert!(
                p.with_extension("csv").is_file(),
                "{} has no table",
                p.display()
            );
            figures += 1;
        }
    }
    figures
}
