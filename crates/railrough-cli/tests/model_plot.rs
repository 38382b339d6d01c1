//! `railrough model --plot DIR`: a folder as every other command's --plot, with the CSV
//! behind the figure.

mod common;

use common::{model_file, railrough, stderr, temp_path};

#[test]
fn model_plot_folder_holds_the_figure_and_its_table() {
    let model = model_file();
    let dir = temp_path("model-plot");
    let out = railrough(&[
        "model",
        "--model",
        model.to_str().unwrap(),
        "--plot",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in ["transfer-function.svg", "transfer-function.png"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("transfer-function.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("f_hz,level_db"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let (f, l) = l.split_once(',').unwrap();
            (f.parse().unwrap(), l.parse().unwrap())
        })
        .collect();
    // 5 Hz to 5 kHz at 200 points per decade (the count rounds the decades up).
    assert!((600..=601).contains(&rows.len()), "{}", rows.len());
    let last = rows[rows.len() - 1].0;
    assert!((rows[0].0 - 5.0).abs() < 1e-9 && (last - 5000.0).abs() < 1e-6);
    // The first local maximum of |H| is the P2 peak that `model` reports (63.66 Hz on
    // Table 1, the text report's figure); the grid spacing at 200 points per decade is
    // 1.2 %.
    let peak = (1..rows.len() - 1)
        .find(|&i| rows[i].1 > rows[i - 1].1 && rows[i].1 > rows[i + 1].1)
        .map(|i| rows[i].0)
        .expect("a local maximum");
    assert!((peak / 63.66 - 1.0).abs() < 0.012, "{peak}");
}
