//! `railrough simulate`: an axle-box acceleration recording from the moving-element
//! vehicle-track simulator, with synthesised, measured or zero rail and wheel roughness.
//!
//! The library ([`railrough::simulate`]) reads the simulation file, builds the profiles and
//! runs the simulator; this command writes the recording, the profiles used and the
//! summary.

use crate::commands::{lib, print_json, Context};
use anyhow::{bail, Context as _};
use railrough::output::OutputFile;
use railrough::simulate::config::Source;
use railrough::simulate::roughness::Built;
use railrough::simulate::{profile_paths, speed_text};
use railrough_io::write_recording;
use std::path::PathBuf;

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
                             or amplitude m, optional phase rad, optional from/to m of track
                             position (the corrugated stretch; default the whole run)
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

/// Runs `railrough simulate`.
pub fn run(args: Args, ctx: &Context) -> anyhow::Result<()> {
    let plan = railrough::plan_simulation(&args.config).map_err(lib)?;
    let cfg = &plan.config;
    let profile_paths = args.roughness_out.as_deref().map(profile_paths);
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
            if let Source::File(p) = source {
                inputs.push((key, p.as_path()));
            }
        }
        let mut outs = vec![("--out", out_path)];
        if let Some((r, w)) = &profile_paths {
            outs.push(("--roughness-out (rail)", r.as_path()));
            outs.push(("--roughness-out (wheel)", w.as_path()));
        }
        railrough::output::refuse_clashes(&inputs, &outs)?;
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
    let report = &plan.report;
    for w in &report.warnings {
        ctx.progress(w);
    }
    ctx.progress(format_args!(
        "{}: {} m at {} m/s, {} Hz, {} samples; rail: {}; wheel: {}",
        cfg.path.display(),
        report.length_m,
        speed_text(report.speed_min_mps, report.speed_max_mps),
        report.sample_rate_hz,
        report.samples,
        plan.rail.report.describe(),
        plan.wheel.report.describe(),
    ));
    if args.dry_run {
        ctx.progress("dry run: nothing simulated or written");
        return if args.json {
            print_json(report)
        } else {
            Ok(())
        };
    }
    let (Some(out_path), Some((mut recording, profile_files))) = (args.out.as_deref(), outputs)
    else {
        bail!("--out <PATH> is required unless --dry-run is given");
    };

    let bar = ctx.progress_bar(1000, "simulating");
    let out = plan.run(&mut |fraction: f64| bar.set_position((fraction * 1000.0).round() as u64));
    bar.finish_and_clear();
    let out = out.map_err(lib)?;
    write_recording(
        &mut recording.writer(),
        &out.time_s,
        &out.position_m,
        &out.accel_mps2,
    )
    .context("cannot write --out")?;
    recording.commit()?;
    let mut report = out.report;
    report.files.recording = Some(out_path.display().to_string());
    if let (Some((r, w)), Some((rf, wf))) = (&profile_paths, profile_files) {
        write_profile(rf, &plan.rail)?;
        write_profile(wf, &plan.wheel)?;
        report.files.rail_profile = Some(r.display().to_string());
        report.files.wheel_profile = Some(w.display().to_string());
    }
    let (n, rms) = (report.samples, report.rms_accel_mps2.unwrap_or(f64::NAN));
    let elapsed = report.simulation_time_s.unwrap_or(f64::NAN);
    ctx.progress(format_args!(
        "wrote {}: {n} samples over {:.3} s, rms ABA {rms:.4} m/s^2, simulated in {elapsed:.2} s",
        out_path.display(),
        report.duration_s
    ));
    if let Some(lost) = report.loss_of_contact_samples.filter(|&l| l > 0) {
        ctx.progress(format_args!(
            "note: the wheel lost contact at {lost} samples"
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

fn write_profile(mut file: OutputFile, built: &Built) -> anyhow::Result<()> {
    built
        .write_csv(&mut file.writer())
        .map_err(lib)
        .context("cannot write --roughness-out")?;
    Ok(file.commit()?)
}
