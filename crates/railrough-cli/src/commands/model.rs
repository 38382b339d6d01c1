//! `railrough model`: the P2 resonance, the static track stiffness and |H(f)| of a model.

use crate::commands::{positive_f64, print_json, print_stdout, Context};
use crate::plot::{self, LineStyle, Marker, PlotSpec, Series};
use anyhow::{bail, Context as _};
use railrough_dynamics::{
    p2, static_track_stiffness, transfer_peaks, transfer_table, ExtremumKind, Model,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `railrough model`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model file (TOML) with [vehicle] and [track] tables, SI units.
    #[arg(long, value_name = "PATH")]
    pub model: PathBuf,

    /// Train speed in m/s, for the roughness wavelengths that excite P2.
    #[arg(long, value_name = "M/S", default_value = "20", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub speed: f64,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Write a plot of |H| in dB re 1 (m/s^2)/m against frequency in Hz (log axis), with
    /// P2 marked: SVG, or PNG if the path ends in .png.
    #[arg(long, value_name = "PATH")]
    pub plot: Option<PathBuf>,

    /// Lowest frequency of the |H| table and plot, Hz.
    #[arg(long, value_name = "HZ", default_value = "5", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub fmin: f64,

    /// Highest frequency of the |H| table and plot, Hz.
    #[arg(long, value_name = "HZ", default_value = "5000", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub fmax: f64,

    /// Number of log-spaced frequencies in the |H| table (a count, at least 2).
    #[arg(long, value_name = "N", default_value_t = 31,
          value_parser = clap::value_parser!(u32).range(2..=1_000_000))]
    pub points: u32,
}

/// The JSON document of `railrough model --json`.
#[derive(Debug, Serialize)]
struct Report {
    /// The P2 resonance.
    p2: P2Json,
    /// Train speed, m/s.
    speed_mps: f64,
    /// Roughness wavelengths exciting the two P2 peaks at `speed_mps`, m.
    wavelength_m: Wavelengths,
    /// Static track stiffness K0 = 1/H_r(0), N/m (rail on its foundation, no contact spring).
    static_track_stiffness_n_per_m: f64,
    /// Local maxima and minima of |H| between fmin and fmax.
    features: Vec<FeatureJson>,
    /// |H| on a log-spaced grid; the arrays have equal length.
    transfer: TransferJson,
}

#[derive(Debug, Serialize)]
struct P2Json {
    /// Peak of the displacement transfer |H_w/(H_w + H_r + 1/k_H)|, Hz.
    displacement_peak_hz: f64,
    /// Its value, dimensionless.
    displacement_peak_value: f64,
    /// Peak of |H|, Hz.
    accel_peak_hz: f64,
    /// Its value, (m/s^2)/m.
    accel_peak_value: f64,
    /// Its value, dB re 1 (m/s^2)/m.
    accel_peak_db: f64,
}

#[derive(Debug, Serialize)]
struct Wavelengths {
    displacement_peak: f64,
    accel_peak: f64,
}

#[derive(Debug, Serialize)]
struct FeatureJson {
    /// "maximum" or "minimum".
    kind: &'static str,
    f_hz: f64,
    /// |H|, (m/s^2)/m.
    value: f64,
}

#[derive(Debug, Serialize)]
struct TransferJson {
    f_hz: Vec<f64>,
    /// |H|, (m/s^2)/m.
    magnitude: Vec<f64>,
    /// 20 lg |H|, dB re 1 (m/s^2)/m.
    level_db: Vec<f64>,
    /// arg H, degrees in (-180, 180], for upward acceleration per closing roughness.
    phase_deg: Vec<f64>,
}

/// Runs `railrough model`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    if args.fmin >= args.fmax {
        bail!(
            "--fmin {} Hz must be below --fmax {} Hz",
            args.fmin,
            args.fmax
        );
    }
    let model = load_model(&args.model)?;
    let p = p2(&model).context("cannot locate the P2 resonance")?;
    let k0 = static_track_stiffness(&model.track);
    let features = transfer_peaks(&model, args.fmin, args.fmax)?;
    let table = transfer_table(&model, args.fmin, args.fmax, args.points as usize);

    if let Some(path) = &args.plot {
        write_plot(path, &model, &p, args.fmin, args.fmax)?;
        ctx.progress(format_args!("wrote {}", path.display()));
    }

    let db = |h: f64| 20.0 * h.log10();
    if args.json {
        let report = Report {
            p2: P2Json {
                displacement_peak_hz: p.displacement_peak_hz,
                displacement_peak_value: p.displacement_peak_value,
                accel_peak_hz: p.accel_peak_hz,
                accel_peak_value: p.accel_peak_value,
                accel_peak_db: db(p.accel_peak_value),
            },
            speed_mps: args.speed,
            wavelength_m: Wavelengths {
                displacement_peak: p.wavelength_m(args.speed),
                accel_peak: p.accel_wavelength_m(args.speed),
            },
            static_track_stiffness_n_per_m: k0,
            features: features
                .iter()
                .map(|e| FeatureJson {
                    kind: kind_name(e.kind),
                    f_hz: e.f_hz,
                    value: e.value,
                })
                .collect(),
            transfer: TransferJson {
                f_hz: table.iter().map(|r| r.0).collect(),
                magnitude: table.iter().map(|r| r.1.norm()).collect(),
                level_db: table.iter().map(|r| db(r.1.norm())).collect(),
                phase_deg: table.iter().map(|r| r.1.arg().to_degrees()).collect(),
            },
        };
        return print_json(&report);
    }

    let mut s = String::new();
    let v = args.speed;
    writeln!(s, "model: {}", args.model.display())?;
    writeln!(s, "P2 resonance:")?;
    writeln!(
        s,
        "  displacement-transfer peak  {:9.3} Hz  |H_w/(H_w+H_r+1/k_H)| = {:.4}        \
         wavelength {:.4} m at {v} m/s",
        p.displacement_peak_hz,
        p.displacement_peak_value,
        p.wavelength_m(v)
    )?;
    writeln!(
        s,
        "  |H| peak                    {:9.3} Hz  |H| = {:.4e} (m/s^2)/m ({:.2} dB)  \
         wavelength {:.4} m at {v} m/s",
        p.accel_peak_hz,
        p.accel_peak_value,
        db(p.accel_peak_value),
        p.accel_wavelength_m(v)
    )?;
    writeln!(
        s,
        "static track stiffness K0 = {:.2} MN/m (rail on foundation, contact spring excluded)",
        k0 / 1e6
    )?;
    writeln!(
        s,
        "features of |H| from {} Hz to {} Hz:",
        args.fmin, args.fmax
    )?;
    for e in &features {
        writeln!(
            s,
            "  local {:7}  {:10.3} Hz  |H| = {:.4e} (m/s^2)/m",
            kind_name(e.kind),
            e.f_hz,
            e.value
        )?;
    }
    writeln!(s)?;
    writeln!(
        s,
        "{:>12}  {:>15}  {:>12}  {:>11}",
        "f (Hz)", "|H| ((m/s^2)/m)", "20lg|H| (dB)", "phase (deg)"
    )?;
    for (f, h) in &table {
        writeln!(
            s,
            "{:>12.4}  {:>15.6e}  {:>12.3}  {:>11.2}",
            f,
            h.norm(),
            db(h.norm()),
            h.arg().to_degrees()
        )?;
    }
    print_stdout(&s)
}

fn kind_name(kind: ExtremumKind) -> &'static str {
    match kind {
        ExtremumKind::Maximum => "maximum",
        _ => "minimum",
    }
}

fn write_plot(
    path: &Path,
    model: &Model,
    p: &railrough_dynamics::P2,
    fmin: f64,
    fmax: f64,
) -> anyhow::Result<()> {
    // 200 points per decade draws the sharp contact resonance smoothly.
    let points = ((fmax / fmin).log10() * 200.0).ceil().max(2.0) as usize;
    let curve = transfer_table(model, fmin, fmax, points)
        .into_iter()
        .map(|(f, h)| (f, 20.0 * h.norm().log10()))
        .collect();
    let mut markers = Vec::new();
    if (fmin..=fmax).contains(&p.accel_peak_hz) {
        markers.push(Marker {
            x: p.accel_peak_hz,
            label: format!("P2 {:.2} Hz (|H| peak)", p.accel_peak_hz),
        });
    }
    let spec = PlotSpec {
        title: "Roughness-to-axle-box-acceleration transfer function".into(),
        x_label: "frequency (Hz)".into(),
        y_label: "|H| (dB re 1 (m/s²)/m)".into(),
        log_x: true,
        series: vec![Series {
            name: "|H(f)|".into(),
            points: curve,
            style: LineStyle::Solid,
            colour: 0,
        }],
        markers,
    };
    plot::line_plot(path, &spec)
}

/// Reads and validates a model file (INTERFACE.md "Model file"); the message names the
/// file, the table and the key at fault.
pub fn load_model(path: &Path) -> anyhow::Result<Model> {
    Ok(railrough_io::read_model(path)?)
}
