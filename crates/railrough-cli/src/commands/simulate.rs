//! `railrough simulate`: an axle-box acceleration recording from the moving-element
//! vehicle-track simulator, with synthesised, measured or zero rail and wheel roughness.
//!
//! [`config`] reads the simulation file, [`roughness`] builds the profiles (band-limited to
//! what the recording resolves), and [`run`] simulates and writes the recording, the
//! profiles used and the summary.

mod config;
mod roughness;

use crate::commands::{print_json, Context};
use crate::output::OutputFile;
use anyhow::{bail, Context as _};
use railrough_dynamics::{simulate, simulate_track, Contact, SpeedProfile};
use railrough_io::{write_profile_to, write_recording};
use roughness::{Built, Limit, ProfileReport};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most samples one run may simulate: the simulator holds about
/// [`BYTES_PER_SIMULATED_SAMPLE`] bytes per sample (output columns, the roughness profiles
/// at sub-sample spacing and their synthesis), so 2e7 samples (13 minutes at 25.6 kHz)
/// stay below 2 GB.
pub const MAX_SIMULATED_SAMPLES: usize = 20_000_000;

/// Peak memory per simulated sample, bytes (measured: 177 MB for 1.92 M samples of the
/// Table 1 example at 25.6 kHz, rounded up).
const BYTES_PER_SIMULATED_SAMPLE: usize = 100;

/// The simulation file's schema, shown after `railrough simulate --help`.
const SCHEMA_HELP: &str = "\
SIMULATION FILE (TOML, SI units)
  [vehicle], [track]   as in a model file (every key, unit and range: `railrough keys`)
  [run]                (required)
    speed = 20.0             m/s, constant speed (omit when speed_table is given)
    length = 67.0            m of track travelled
    sample_rate = 25600.0    Hz of the written recording
    speed_table = [[0.0, 15.0], [3.0, 25.0]]
                             optional rows [time s | position m, speed m/s], replacing
                             speed; linear between rows, held beyond the ends
    speed_table_axis = \"time\" | \"position\"   required with speed_table
  [roughness]          (optional; all keys optional)
    rail_profile = \"rail.csv\"   columns position_m, roughness_m (m), uniformly spaced,
                             path relative to this file; the run starts at its first position
    rail_spectrum = \"iso3095-2013\" (default: the ISO 3095:2013 limit with the CNOSSOS-EU
                             extension, 2 m to 0.8 mm) | \"cnossos-e\" | \"cnossos-m\" | \"none\"
    rail_offset_db = 0.0     dB added to the rail spectrum
    seed = <integer>         random draw of the rail profile (default 815079443)
    gaussian = true          Gaussian amplitudes (realistic scatter); false: every band level
                             exact over the profile
    corrugation = [{ wavelength = 0.04, level_db = 5.0 }, { wavelength = 0.2, amplitude = 1e-5 }]
                             sinusoids added to the rail: wavelength m, band level dB re 1 um
                             or amplitude m, optional phase rad
    wheel_profile = \"wheel.csv\" one circumference pi x wheel_diameter (position_m, roughness_m)
    wheel_spectrum = \"none\" (default) | \"cast-iron\" | \"composite\" | \"disc\"  (CNOSSOS-EU)
    wheel_offset_db = 0.0, wheel_seed = <integer> (default seed + 1), wheel_gaussian = true
    wheel_corrugation = [...] as corrugation; wavelengths snap to whole cycles per revolution
  [contact]
    model = \"linear\" (default) | \"hertz\"
    static_load = 50000.0    N, static wheel load, required for hertz (unless
                             static_wheel_load is given in [vehicle])
  [vehicle] static_wheel_load = 70.0e3
                             N, optional (default 0): the static load the rail carries; on the
                             discrete track it makes the sleeper-passing lines at v/d, 2v/d, ...
  [simulator]          (optional overrides of the mesh and time step)
    euler-winkler track (moving-element simulator):
    contact_element = 0.05 m, element_growth = 1.05, max_element = 0.2 m, half_length = 12 m,
    absorber_length = 8 m, absorber_damping = 2e6 N s/m^2, substeps = 2 (Newmark steps per
    output sample), speed_tolerance = 1e-3 (relative speed change that refactorises)
    discrete and two-layer tracks (fixed-frame simulator):
    element = 0.05 m, half_length = 12 m, absorber_length = 8 m, absorber_damping = 2e6
    N s/m^2, substeps = 2, element_flexibility = true (the loaded element's static
    flexibility in series with the contact; false shows the mesh-passing line v/element)

BAND LIMIT
  The simulator point-samples the ABA at sample_rate, so roughness shorter than the
  recording's Nyquist wavelength 2 v_max / f_s would alias. Synthesised profiles hold the
  bands from the spectrum's longest (2 m for rail, at most one circumference for a wheel)
  down to the shortest band whose short-wavelength edge is longer than 2 v_max / f_s
  (the 2 mm band at 20 m/s and 25.6 kHz), sampled every 0.25 mm (finer if needed).
  Corrugation wavelengths must be longer than 2 v_max / f_s. Profiles read from files are
  used as given.";

/// Options of `railrough simulate`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = SCHEMA_HELP)]
pub struct Args {
    /// Simulation file (TOML): [vehicle] and [track] as in a model file, plus [run],
    /// [roughness], [contact] and [simulator]; see --help for every key and its unit.
    #[arg(long, value_name = "PATH")]
    pub config: PathBuf,

    /// Recording to write (CSV with time_s in s, position_m in m, accel_mps2 in m/s^2,
    /// upward acceleration).
    #[arg(long, value_name = "PATH", required_unless_present = "dry_run")]
    pub out: Option<PathBuf>,

    /// Also write the profiles used, as PREFIX-rail.csv and PREFIX-wheel.csv (position_m
    /// and roughness_m in m; the wheel over one circumference).
    #[arg(long, value_name = "PREFIX")]
    pub roughness_out: Option<PathBuf>,

    /// Print one JSON summary on standard output.
    #[arg(long)]
    pub json: bool,

    /// Check the simulation file and build the roughness, but do not simulate or write
    /// anything.
    #[arg(long)]
    pub dry_run: bool,
}

/// The JSON document of `railrough simulate --json`.
#[derive(Debug, Serialize)]
struct Report {
    /// The simulation file.
    config: String,
    /// False for --dry-run (then `samples` is the planned count and no ABA figures).
    simulated: bool,
    /// Output samples.
    samples: usize,
    /// Time of the last sample, s.
    duration_s: f64,
    /// Track length travelled, m.
    length_m: f64,
    /// Track position of the first sample, m.
    start_m: f64,
    sample_rate_hz: f64,
    /// Lowest and highest speed over the run, m/s.
    speed_min_mps: f64,
    speed_max_mps: f64,
    /// "constant", "time-table" or "position-table".
    speed_profile: &'static str,
    /// Shortest wavelength the recording resolves, 2 v_max / f_s, m.
    nyquist_wavelength_m: f64,
    /// P2 of the model (the displacement-transfer peak), Hz; null if it cannot be located.
    p2_hz: Option<f64>,
    /// Peak of |H|, Hz.
    p2_accel_peak_hz: Option<f64>,
    contact: ContactReport,
    /// RMS of the upward axle-box acceleration over the recording, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none")]
    rms_accel_mps2: Option<f64>,
    /// Largest |acceleration|, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_abs_accel_mps2: Option<f64>,
    /// Samples at which the wheel was out of contact (Hertz contact only).
    #[serde(skip_serializing_if = "Option::is_none")]
    loss_of_contact_samples: Option<usize>,
    rail: ProfileReport,
    wheel: ProfileReport,
    /// Files written.
    files: Files,
    warnings: Vec<String>,
    /// Wall time of the simulation step, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    simulation_time_s: Option<f64>,
}

#[derive(Debug, Serialize)]
struct ContactReport {
    /// "linear" or "hertz".
    model: &'static str,
    /// Static wheel load, N (Hertz only).
    #[serde(skip_serializing_if = "Option::is_none")]
    static_load_n: Option<f64>,
}

#[derive(Debug, Serialize, Default)]
struct Files {
    #[serde(skip_serializing_if = "Option::is_none")]
    recording: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rail_profile: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_profile: Option<String>,
}

/// Runs `railrough simulate`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let cfg = config::load(&args.config)?;
    let run = &cfg.run;
    let (speed_min, speed_max, duration_s) = speed_range(&run.speed, run.length_m)?;
    // The simulator's own count: samples while the position is at most the length. Checked
    // before any profile or output buffer is allocated.
    let planned_f = (duration_s * run.sample_rate_hz + 1e-9).floor() + 1.0;
    if !(planned_f.is_finite() && planned_f <= MAX_SIMULATED_SAMPLES as f64) {
        bail!(
            "{}: {} m at {} m/s and {} Hz is {planned_f:.3e} samples, more than the \
             {MAX_SIMULATED_SAMPLES} one run may write (about {} GB of memory); simulate \
             shorter runs",
            cfg.path.display(),
            run.length_m,
            speed_text(speed_min, speed_max),
            run.sample_rate_hz,
            MAX_SIMULATED_SAMPLES * BYTES_PER_SIMULATED_SAMPLE / 1_000_000_000
        );
    }
    let planned = planned_f as usize;
    let profile_paths = args.roughness_out.as_deref().map(|prefix| {
        (
            with_suffix(prefix, "-rail.csv"),
            with_suffix(prefix, "-wheel.csv"),
        )
    });
    // Outputs never replace an input, nor each other; they are created (as temporary
    // files) now, so that an unwritable path fails before the long simulation.
    let mut outputs = None;
    if !args.dry_run {
        let Some(out_path) = args.out.as_deref() else {
            bail!("--out <PATH> is required unless --dry-run is given");
        };
        let mut inputs = vec![("--config", args.config.as_path())];
        for (key, source) in [
            ("rail_profile", &cfg.rail.source),
            ("wheel_profile", &cfg.wheel.source),
        ] {
            if let config::Source::File(p) = source {
                inputs.push((key, p.as_path()));
            }
        }
        let mut outs = vec![("--out", out_path)];
        if let Some((r, w)) = &profile_paths {
            outs.push(("--roughness-out (rail)", r.as_path()));
            outs.push(("--roughness-out (wheel)", w.as_path()));
        }
        crate::output::refuse_clashes(&inputs, &outs)?;
        let recording = OutputFile::create(out_path, "--out")?;
        let profiles = match &profile_paths {
            Some((r, w)) => Some((
                OutputFile::create(r, "--roughness-out")?,
                OutputFile::create(w, "--roughness-out")?,
            )),
            None => None,
        };
        outputs = Some((recording, profiles));
    }
    let limit = Limit {
        nyquist_wavenumber: run.sample_rate_hz / (2.0 * speed_max),
        speed_max_mps: speed_max,
        sample_rate_hz: run.sample_rate_hz,
    };
    let rail = roughness::rail(&cfg.rail, run.length_m, limit, &cfg.path)?;
    let wheel = roughness::wheel(
        &cfg.wheel,
        cfg.model.vehicle.wheel_diameter,
        limit,
        &cfg.path,
    )?;
    let mut warnings: Vec<String> = rail
        .warnings
        .iter()
        .chain(&wheel.warnings)
        .cloned()
        .collect();
    if cfg.static_wheel_load_n > 0.0 && !cfg.uses_track_simulator() {
        warnings.push(format!(
            "note: static_wheel_load = {} N excites nothing on the continuous euler-winkler \
             track (there are no sleepers to pass)",
            cfg.static_wheel_load_n
        ));
    }
    if let Some(p0) = cfg.unused_static_load_n {
        warnings.push(format!(
            "note: static_load = {p0} N in [contact] is not used by the linear contact"
        ));
    }
    for w in &warnings {
        ctx.progress(w);
    }
    ctx.progress(format_args!(
        "{}: {} m at {} m/s, {} Hz, {planned} samples; rail: {}; wheel: {}",
        cfg.path.display(),
        run.length_m,
        speed_text(speed_min, speed_max),
        run.sample_rate_hz,
        describe(&rail.report),
        describe(&wheel.report),
    ));

    let p2 = railrough_dynamics::p2(&cfg.model).ok();
    let (contact_name, static_load_n) = match cfg.contact {
        Contact::Hertz { static_load_n } => ("hertz", Some(static_load_n)),
        _ => ("linear", None),
    };
    let mut report = Report {
        config: cfg.path.display().to_string(),
        simulated: false,
        samples: planned,
        duration_s: (planned - 1) as f64 / run.sample_rate_hz,
        length_m: run.length_m,
        start_m: rail.start_m,
        sample_rate_hz: run.sample_rate_hz,
        speed_min_mps: speed_min,
        speed_max_mps: speed_max,
        speed_profile: match run.speed {
            SpeedProfile::Constant(_) => "constant",
            SpeedProfile::TimeTable(_) => "time-table",
            _ => "position-table",
        },
        nyquist_wavelength_m: limit.nyquist_wavelength_m(),
        p2_hz: p2.map(|p| p.displacement_peak_hz),
        p2_accel_peak_hz: p2.map(|p| p.accel_peak_hz),
        contact: ContactReport {
            model: contact_name,
            static_load_n,
        },
        rms_accel_mps2: None,
        max_abs_accel_mps2: None,
        loss_of_contact_samples: None,
        rail: rail.report.clone(),
        wheel: wheel.report.clone(),
        files: Files::default(),
        warnings,
        simulation_time_s: None,
    };

    if args.dry_run {
        ctx.progress("dry run: nothing simulated or written");
        return if args.json {
            print_json(&report)
        } else {
            Ok(())
        };
    }
    let (Some(out_path), Some((mut recording, profile_files))) = (args.out.as_deref(), outputs)
    else {
        bail!("--out <PATH> is required unless --dry-run is given");
    };

    let started = Instant::now();
    let bar = ctx.progress_bar(1000, "simulating");
    let rail_at = |x: f64| rail.profile.at(x);
    let wheel_at = |s: f64| wheel.profile.at(s);
    let mut on_progress = |fraction: f64| bar.set_position((fraction * 1000.0).round() as u64);
    // The discrete and two-layer tracks run in the fixed-frame simulator, the
    // Euler-Winkler track in the moving-element one.
    let out = if cfg.uses_track_simulator() {
        simulate_track(
            &cfg.model,
            &run.speed,
            run.length_m,
            run.sample_rate_hz,
            &rail_at,
            &wheel_at,
            cfg.contact,
            cfg.static_wheel_load_n,
            &cfg.track_settings,
            &mut on_progress,
        )
    } else {
        simulate(
            &cfg.model,
            &run.speed,
            run.length_m,
            run.sample_rate_hz,
            &rail_at,
            &wheel_at,
            cfg.contact,
            &cfg.settings,
            &mut on_progress,
        )
    };
    bar.finish_and_clear();
    let out = out.context("simulation failed")?;
    let elapsed = started.elapsed().as_secs_f64();

    let positions: Vec<f64> = out.position_m.iter().map(|x| x + rail.start_m).collect();
    if let Some(i) = out.accel_mps2.iter().position(|a| !a.is_finite()) {
        bail!(
            "simulation failed: the acceleration is not finite at t = {} s; check the model \
             and the roughness amplitude",
            out.time_s[i]
        );
    }
    write_recording(
        &mut recording.writer(),
        &out.time_s,
        &positions,
        &out.accel_mps2,
    )
    .context("cannot write --out")?;
    recording.commit()?;
    report.files.recording = Some(out_path.display().to_string());
    if let (Some((r, w)), Some((rf, wf))) = (&profile_paths, profile_files) {
        write_profile(rf, &rail)?;
        write_profile(wf, &wheel)?;
        report.files.rail_profile = Some(r.display().to_string());
        report.files.wheel_profile = Some(w.display().to_string());
    }

    let n = out.accel_mps2.len();
    let rms = (out.accel_mps2.iter().map(|a| a * a).sum::<f64>() / n as f64).sqrt();
    let max_abs = out.accel_mps2.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    report.simulated = true;
    report.samples = n;
    report.duration_s = out.time_s.last().copied().unwrap_or(0.0);
    report.rms_accel_mps2 = Some(rms);
    report.max_abs_accel_mps2 = Some(max_abs);
    report.loss_of_contact_samples = Some(out.loss_of_contact_samples);
    report.simulation_time_s = Some(elapsed);

    ctx.progress(format_args!(
        "wrote {}: {n} samples over {:.3} s, rms ABA {rms:.4} m/s^2, simulated in {elapsed:.2} s",
        out_path.display(),
        report.duration_s
    ));
    if out.loss_of_contact_samples > 0 {
        ctx.progress(format_args!(
            "note: the wheel lost contact at {} samples",
            out.loss_of_contact_samples
        ));
    }
    if let Some((r, w)) = &profile_paths {
        ctx.progress(format_args!("wrote {} and {}", r.display(), w.display()));
    }
    if args.json {
        print_json(&report)?;
    }
    Ok(())
}

/// Lowest and highest speed (m/s) reached while travelling `length_m`, and the time taken
/// (s). Speeds are linear between table rows, so the extremes are at the ends of the run or
/// at rows inside it.
fn speed_range(speed: &SpeedProfile, length_m: f64) -> anyhow::Result<(f64, f64, f64)> {
    let duration = speed.time_at(length_m)?;
    let mut speeds = vec![speed.state_at(0.0)?.1, speed.state_at(duration)?.1];
    match speed {
        SpeedProfile::Constant(_) => {}
        SpeedProfile::TimeTable(rows) => speeds.extend(
            rows.iter()
                .filter(|(t, _)| *t > 0.0 && *t < duration)
                .map(|r| r.1),
        ),
        SpeedProfile::PositionTable(rows) => speeds.extend(
            rows.iter()
                .filter(|(x, _)| *x > 0.0 && *x < length_m)
                .map(|r| r.1),
        ),
    }
    let min = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let max = speeds.iter().copied().fold(0.0, f64::max);
    Ok((min, max, duration))
}

fn speed_text(min: f64, max: f64) -> String {
    if (max - min).abs() <= 1e-12 * max {
        format!("{max}")
    } else {
        format!("{min:.3}-{max:.3}")
    }
}

fn describe(r: &ProfileReport) -> String {
    let mut s = match (r.source, r.shortest_band_m) {
        ("none", _) => "none".to_string(),
        ("file", _) => format!(
            "{} ({} samples at {:.4} mm)",
            r.file.as_deref().unwrap_or("file"),
            r.samples,
            r.dx_m * 1e3
        ),
        (name, Some(short)) => format!(
            "{name} {:+} dB, {} m to {} m bands at {:.4} mm",
            r.offset_db.unwrap_or(0.0),
            r.longest_band_m.unwrap_or(f64::NAN),
            short,
            r.dx_m * 1e3
        ),
        (name, None) => name.to_string(),
    };
    if !r.corrugation.is_empty() {
        s.push_str(&format!(
            " + {} corrugation component(s)",
            r.corrugation.len()
        ));
    }
    if r.rms_m > 0.0 {
        s.push_str(&format!(", rms {:.3} um", r.rms_m * 1e6));
    }
    s
}

/// `PREFIX` + `suffix`, keeping the prefix's folder.
fn with_suffix(prefix: &Path, suffix: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_os_string();
    s.push(suffix);
    PathBuf::from(s)
}

fn write_profile(mut file: OutputFile, built: &Built) -> anyhow::Result<()> {
    let p = &built.profile;
    let positions: Vec<f64> = (0..p.len())
        .map(|i| built.start_m + p.position_m(i))
        .collect();
    write_profile_to(&mut file.writer(), &positions, &p.values_m)
        .context("cannot write --roughness-out")?;
    file.commit()
}
