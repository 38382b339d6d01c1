//! `railrough model`: the P2 resonance, the static track stiffness and |H(f)| of a model;
//! for the layered tracks also the pinned-pinned and rail-seat resonances and the peaks of
//! the rail receptance.
//!
//! On the discrete track every magnitude is the one a moving wheel sees: |H| is the root
//! of the bay-averaged |H|^2 ([`Model::transfer_power`]), and the P2 peaks are those of the
//! bay-averaged transfers. The phase is that of H with the bay-averaged rail receptance.

use crate::commands::{positive_f64, print_json, print_stdout, Context};
use anyhow::{bail, Context as _};
use railrough::plot::{self, LineStyle, Marker, PlotSpec, Series};
use railrough_dynamics::{
    p2, pinned_pinned_hz, rail_receptance_peaks, seat_resonances, static_track_stiffness,
    transfer_peaks, transfer_table, ExtremumKind, Model, RailModel,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `railrough model`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Every model-file key with its unit and allowed range: `railrough keys`. \
                        A simulation file serves as a model file (its [vehicle] and [track])."
)]
pub struct Args {
    /// Model file (TOML) with [vehicle] and [track] tables, SI units (or a simulation file).
    #[arg(long, value_name = "PATH")]
    pub model: PathBuf,

    /// Train speed in m/s, for the roughness wavelengths that excite P2.
    #[arg(long, value_name = "M/S", default_value = "20", value_parser = positive_f64,
          allow_negative_numbers = true)]
    pub speed: f64,

    /// Print one JSON document on standard output instead of the text report.
    #[arg(long)]
    pub json: bool,

    /// Plot |H| in dB re 1 (m/s^2)/m against frequency in Hz (log axis), with P2 marked
    /// (on the discrete track the bay average with its minimum and maximum over the
    /// wheel's position in the bay). A folder (no extension), as for the other commands:
    /// transfer-function.svg, .png and the .csv behind them; or one file, SVG, or PNG if
    /// the path ends in .png.
    #[arg(long, value_name = "DIR|PATH")]
    pub plot: Option<PathBuf>,

    /// Lowest frequency of the |H| table and plot, Hz (--fmin elsewhere is a fit window,
    /// so the table's range has its own name; --fmin is still read here).
    #[arg(long = "from-hz", alias = "fmin", value_name = "HZ", default_value = "5",
          value_parser = positive_f64, allow_negative_numbers = true)]
    pub fmin: f64,

    /// Highest frequency of the |H| table and plot, Hz (old spelling --fmax still read).
    #[arg(long = "to-hz", alias = "fmax", value_name = "HZ", default_value = "5000",
          value_parser = positive_f64, allow_negative_numbers = true)]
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
    /// Resonances of a layered track ("two-layer" or "discrete"); absent for
    /// "euler-winkler".
    #[serde(skip_serializing_if = "Option::is_none")]
    track: Option<TrackJson>,
}

/// Resonances of a layered track.
#[derive(Debug, Serialize)]
struct TrackJson {
    /// The track model name.
    model: &'static str,
    /// "timoshenko" or "euler-bernoulli".
    rail: &'static str,
    /// Pinned-pinned frequencies (modes 1, 2, 3) of the discrete track, Hz: natural
    /// frequencies of one span simply supported at both ends, the standing waves with
    /// nodes on every support. Absent for the two-layer track.
    #[serde(skip_serializing_if = "Option::is_none")]
    pinned_pinned_hz: Option<Vec<f64>>,
    /// Undamped natural frequencies of one rail seat (rail mass of one bay on the pad,
    /// sleeper on the ballast), Hz: rail and sleeper in phase on the ballast, and the rail
    /// on the pad against the sleeper. Absent without a sleeper mass.
    #[serde(skip_serializing_if = "Option::is_none")]
    seat_resonances_hz: Option<SeatJson>,
    /// Local maxima of the (bay-averaged) rail receptance |H_r| between fmin and fmax.
    rail_receptance_peaks: Vec<ReceptancePeakJson>,
}

#[derive(Debug, Serialize)]
struct SeatJson {
    in_phase: f64,
    anti_phase: f64,
}

#[derive(Debug, Serialize)]
struct ReceptancePeakJson {
    f_hz: f64,
    /// |H_r|, m/N.
    receptance_m_per_n: f64,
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
    /// Discrete track: the smallest |H| over the wheel's position in the bay, (m/s^2)/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    bay_min_magnitude: Option<Vec<f64>>,
    /// Discrete track: the largest |H| over the wheel's position in the bay, (m/s^2)/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    bay_max_magnitude: Option<Vec<f64>>,
}

/// |H| as the wheel sees it (root of the bay-averaged |H|^2), with its minimum and maximum
/// over the bay, (m/s^2)/m, at `f_hz`.
fn magnitudes(model: &Model, f_hz: f64) -> (f64, f64, f64) {
    let (mean, lo, hi) = model.transfer_power_across_bay(2.0 * std::f64::consts::PI * f_hz);
    (mean.sqrt(), lo.sqrt(), hi.sqrt())
}

/// The layered-track section of the report (None for euler-winkler).
fn track_report(model: &Model, fmin: f64, fmax: f64) -> anyhow::Result<Option<TrackJson>> {
    let t = &model.track;
    if !t.model.is_layered() || t.supports.is_none() {
        return Ok(None);
    }
    let pinned_pinned_hz = (t.model == RailModel::Discrete)
        .then(|| (1..=3).filter_map(|n| pinned_pinned_hz(t, n)).collect());
    let seat_resonances_hz = seat_resonances(t).map(|r| SeatJson {
        in_phase: r.in_phase_hz,
        anti_phase: r.anti_phase_hz,
    });
    let rail_receptance_peaks = rail_receptance_peaks(t, fmin, fmax)?
        .into_iter()
        .map(|e| ReceptancePeakJson {
            f_hz: e.f_hz,
            receptance_m_per_n: e.value,
        })
        .collect();
    Ok(Some(TrackJson {
        model: t.model.name(),
        rail: if t.shear.is_some() {
            "timoshenko"
        } else {
            "euler-bernoulli"
        },
        pinned_pinned_hz,
        seat_resonances_hz,
        rail_receptance_peaks,
    }))
}

/// Runs `railrough model`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    if args.fmin >= args.fmax {
        bail!(
            "--from-hz {} Hz must be below --to-hz {} Hz",
            args.fmin,
            args.fmax
        );
    }
    if args.fmax.log10() - args.fmin.log10() > railrough_dynamics::p2::MAX_SCAN_DECADES {
        bail!(
            "--from-hz {} Hz to --to-hz {} Hz spans more than {} decades",
            args.fmin,
            args.fmax,
            railrough_dynamics::p2::MAX_SCAN_DECADES
        );
    }
    let model = load_model(&args.model)?;
    let p = p2(&model).context("cannot locate the P2 resonance")?;
    let k0 = static_track_stiffness(&model.track);
    let features = transfer_peaks(&model, args.fmin, args.fmax)?;
    let table = transfer_table(&model, args.fmin, args.fmax, args.points as usize);
    let mags: Vec<(f64, f64, f64)> = table.iter().map(|r| magnitudes(&model, r.0)).collect();
    let discrete = model.track.model == RailModel::Discrete && model.track.supports.is_some();
    let track = track_report(&model, args.fmin, args.fmax)?;

    if let Some(path) = &args.plot {
        if path.extension().is_some() {
            write_plot(path, &model, &p, args.fmin, args.fmax)?;
            ctx.progress(format_args!("wrote {}", path.display()));
        } else {
            // A folder, as every other command's --plot: the figure and its CSV.
            std::fs::create_dir_all(path)
                .with_context(|| format!("cannot create --plot folder {}", path.display()))?;
            for ext in ["svg", "png"] {
                write_plot(
                    &path.join(format!("transfer-function.{ext}")),
                    &model,
                    &p,
                    args.fmin,
                    args.fmax,
                )?;
            }
            write_plot_csv(
                &path.join("transfer-function.csv"),
                &model,
                args.fmin,
                args.fmax,
            )?;
            ctx.progress(format_args!(
                "wrote transfer-function.svg, .png and .csv to {}",
                path.display()
            ));
        }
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
                magnitude: mags.iter().map(|m| m.0).collect(),
                level_db: mags.iter().map(|m| db(m.0)).collect(),
                phase_deg: table.iter().map(|r| r.1.arg().to_degrees()).collect(),
                bay_min_magnitude: discrete.then(|| mags.iter().map(|m| m.1).collect()),
                bay_max_magnitude: discrete.then(|| mags.iter().map(|m| m.2).collect()),
            },
            track,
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
    if let Some(tr) = &track {
        writeln!(s, "track: {} on a {} rail", tr.model, tr.rail)?;
        if let Some(pp) = &tr.pinned_pinned_hz {
            let list: Vec<String> = pp.iter().map(|f| format!("{f:.1} Hz")).collect();
            writeln!(
                s,
                "  pinned-pinned (span eigenfrequencies, modes 1-3)  {}",
                list.join(", ")
            )?;
        }
        if let Some(r) = &tr.seat_resonances_hz {
            writeln!(
                s,
                "  rail-seat resonances (rail of one bay on pad, sleeper on ballast)  \
                 in phase {:.1} Hz, rail on pad {:.1} Hz",
                r.in_phase, r.anti_phase
            )?;
        }
        for p in &tr.rail_receptance_peaks {
            writeln!(
                s,
                "  rail receptance peak  {:10.3} Hz  |H_r| = {:.4e} m/N",
                p.f_hz, p.receptance_m_per_n
            )?;
        }
        if discrete {
            writeln!(
                s,
                "  |H| below: root of |H|^2 averaged over the wheel's position in the bay"
            )?;
        }
    }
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
    for ((f, h), m) in table.iter().zip(&mags) {
        writeln!(
            s,
            "{:>12.4}  {:>15.6e}  {:>12.3}  {:>11.2}",
            f,
            m.0,
            db(m.0),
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

/// Points of the |H| figure: 200 per decade draws the sharp contact resonance smoothly.
fn plot_points(fmin: f64, fmax: f64) -> usize {
    ((fmax / fmin).log10() * 200.0).ceil().max(2.0) as usize
}

/// The numbers behind the |H| figure: frequency (Hz), |H| (dB re 1 (m/s^2)/m) and, on the
/// discrete track, its minimum and maximum over the wheel's position in the bay.
fn write_plot_csv(path: &Path, model: &Model, fmin: f64, fmax: f64) -> anyhow::Result<()> {
    let discrete = model.track.model == RailModel::Discrete && model.track.supports.is_some();
    let rows: Vec<(f64, (f64, f64, f64))> =
        transfer_table(model, fmin, fmax, plot_points(fmin, fmax))
            .into_iter()
            .map(|(f, _)| (f, magnitudes(model, f)))
            .collect();
    railrough::output::write_file(path, "the --plot table", |w| {
        if discrete {
            writeln!(w, "f_hz,level_db,bay_min_level_db,bay_max_level_db")?;
        } else {
            writeln!(w, "f_hz,level_db")?;
        }
        for (f, m) in &rows {
            let db = |h: f64| 20.0 * h.log10();
            if discrete {
                writeln!(w, "{f},{},{},{}", db(m.0), db(m.1), db(m.2))?;
            } else {
                writeln!(w, "{f},{}", db(m.0))?;
            }
        }
        Ok(())
    })
    .map_err(crate::commands::lib)
}

fn write_plot(
    path: &Path,
    model: &Model,
    p: &railrough_dynamics::P2,
    fmin: f64,
    fmax: f64,
) -> anyhow::Result<()> {
    let points = plot_points(fmin, fmax);
    let discrete = model.track.model == RailModel::Discrete && model.track.supports.is_some();
    let mags: Vec<(f64, (f64, f64, f64))> = transfer_table(model, fmin, fmax, points)
        .into_iter()
        .map(|(f, _)| (f, magnitudes(model, f)))
        .collect();
    let level = |pick: fn(&(f64, f64, f64)) -> f64| -> Vec<(f64, f64)> {
        mags.iter()
            .map(|(f, m)| (*f, 20.0 * pick(m).log10()))
            .collect()
    };
    let mut series = vec![Series {
        name: if discrete {
            "|H(f)|, bay average".into()
        } else {
            "|H(f)|".into()
        },
        points: level(|m| m.0),
        style: LineStyle::Solid,
        colour: 0,
    }];
    if discrete {
        for (name, pick, colour) in [
            (
                "min over bay",
                (|m: &(f64, f64, f64)| m.1) as fn(&(f64, f64, f64)) -> f64,
                1,
            ),
            ("max over bay", |m: &(f64, f64, f64)| m.2, 2),
        ] {
            series.push(Series {
                name: name.into(),
                points: level(pick),
                style: LineStyle::Dashed,
                colour,
            });
        }
    }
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
        series,
        markers,
    };
    Ok(plot::line_plot(path, &spec)?)
}

/// Reads and validates a model file (README, "File formats"); the message names the
/// file, the table and the key at fault.
pub fn load_model(path: &Path) -> anyhow::Result<Model> {
    railrough::load_model(path).map_err(super::lib)
}
