//! The README's "session on a line", run as written: the commands are read from the
//! README's text (the first `sh` block after the words "A session on a line"), run one by
//! one in an empty directory holding a copy of `examples/`, and must all succeed. Then the
//! files they wrote are checked against what the example line was built with.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The session's commands: the block's lines with `\` continuations joined, comments and
/// blank lines left out.
fn session_commands(readme: &str) -> Vec<String> {
    let start = readme
        .find("A session on a line")
        .expect("the README has the session");
    let rest = &readme[start..];
    let open = rest.find("```sh\n").expect("a sh block follows") + "```sh\n".len();
    let close = rest[open..].find("```").expect("the block ends");
    rest[open..open + close]
        .replace("\\\n", " ")
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(str::to_string)
        .collect()
}

/// Runs one session line in `dir`: `railrough ARGS [> FILE]`.
fn run_line(line: &str, dir: &Path) {
    let mut words: Vec<&str> = line.split_whitespace().collect();
    let mut stdout_file = None;
    if let Some(k) = words.iter().position(|w| *w == ">") {
        stdout_file = Some(words[k + 1].to_string());
        words.truncate(k);
    }
    assert_eq!(
        words[0], "railrough",
        "a session line runs railrough: {line}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_railrough"))
        .args(&words[1..])
        .current_dir(dir)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "`{line}` failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    if let Some(f) = stdout_file {
        std::fs::write(dir.join(f), &out.stdout).unwrap();
    }
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn readme_session_runs_as_written_and_maps_the_corrugation() {
    let root = repo_root();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let commands = session_commands(&readme);
    assert!(commands.len() >= 6, "{commands:?}");

    let dir = common::temp_path("readme-session");
    std::fs::create_dir_all(dir.join("examples")).unwrap();
    for entry in std::fs::read_dir(root.join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            std::fs::copy(&path, dir.join("examples").join(path.file_name().unwrap())).unwrap();
        }
    }
    for line in &commands {
        run_line(line, &dir);
    }

    // identify: three 124 m sections on the 380 m line, foundation near the simulated one.
    let track = json(&dir.join("track.json"));
    let sections = track["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 3, "{track}");
    let trusted: Vec<f64> = sections
        .iter()
        .filter(|s| s["trustworthy"].as_bool() == Some(true))
        .map(|s| s["foundation_stiffness"].as_f64().unwrap())
        .collect();
    assert!(!trusted.is_empty(), "no trustworthy section: {track}");
    for k in trusted {
        // The README's identification accuracy on Table 1: within a few per cent; 10 %
        // leaves room for one seed's scatter.
        assert!((k / 77.0e6 - 1.0).abs() < 0.10, "k'f = {k:e}");
    }

    // derive: six 62 m sections. The 50 mm corrugation, 8 dB re 1 um where it is
    // (130-240 m), is on a fraction f of a section's 62 m, over the ISO limit background
    // (-1.1 dB in that band): the section's band level is 10 lg(f 10^0.8 + 10^-0.11),
    // 7.9 dB (f = 56/62) and 7.8 dB (54/62) in the third and fourth sections, the limit
    // elsewhere. 1.5 dB: the derivation's worst band error on exact parameters is 0.4 dB,
    // the identified foundation, the Hann taper at the stretch's ends and the background's
    // random draw add less than 1 dB.
    let (from_m, to_m) = (130.0, 240.0);
    let map = json(&dir.join("roughness.json"));
    let sections = map["sections"].as_array().unwrap();
    assert_eq!(sections.len(), 6, "{}", sections.len());
    let band_50mm = |s: &serde_json::Value| -> serde_json::Value {
        s["bands"]
            .as_array()
            .unwrap()
            .iter()
            .find(|b| (b["wavelength_m"].as_f64().unwrap() - 0.05).abs() < 1e-9)
            .expect("a 50 mm band")
            .clone()
    };
    let mut corrugated = Vec::new();
    for s in sections {
        let (start, end) = (s["start_m"].as_f64().unwrap(), s["end_m"].as_f64().unwrap());
        let f = ((end.min(to_m) - start.max(from_m)) / (end - start)).max(0.0);
        let band = band_50mm(s);
        let level = band["level_db"].as_f64().unwrap();
        let exceedance = band["exceedance_db"].as_f64().unwrap();
        if f > 0.0 {
            let want = 10.0 * (f * 10f64.powf(0.8) + 10f64.powf(-0.11)).log10();
            assert!(
                (level - want).abs() < 1.5,
                "50 mm band {level} dB, want {want}: {s}"
            );
            // Found: well above the limit.
            assert!(exceedance > 6.0, "{band}");
            corrugated.push(s["index"].as_u64().unwrap());
        } else {
            // Not found where there is none: the background is at the limit (0 dB), within
            // the 1.5 dB above.
            assert!(
                exceedance.abs() < 1.5,
                "exceedance {exceedance} dB away from the corrugation: {s}"
            );
        }
    }
    assert_eq!(corrugated, [2, 3], "the sections overlapping 130-240 m");
    // The map's figures and table are there.
    for f in [
        "figures/map.svg",
        "figures/map-exceedance.svg",
        "figures/map-exceedance.csv",
        "map.csv",
    ] {
        assert!(dir.join(f).is_file(), "{f} written");
    }
    // separate wrote the wheel spectrum the last derive used.
    assert!(json(&dir.join("wheel.json")).is_object());
}
