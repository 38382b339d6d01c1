//! Simulated axle-box acceleration recordings: the simulation file ([`config`]), the rail
//! and wheel roughness profiles ([`roughness`], band-limited to what the recording
//! resolves), and the run of the moving-element or fixed-frame simulator.

pub mod config;
pub mod roughness;
mod summary;

pub use summary::profile_paths;

use crate::error::{Error, Message};
use railrough_dynamics::{simulate, simulate_track, Contact, SpeedProfile};
use roughness::{Built, Limit, ProfileReport};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

pub(crate) use crate::error::{anyhow, bail, Context};

/// Most samples one run may simulate: the simulator holds about
/// [`BYTES_PER_SIMULATED_SAMPLE`] bytes per sample (output columns, the roughness profiles
/// at sub-sample spacing and their synthesis), so 2e7 samples (13 minutes at 25.6 kHz)
/// stay below 2 GB.
pub const MAX_SIMULATED_SAMPLES: usize = 20_000_000;

/// Peak memory per simulated sample, bytes (measured: 177 MB for 1.92 M samples of the
/// Table 1 example at 25.6 kHz, rounded up).
const BYTES_PER_SIMULATED_SAMPLE: usize = 100;

/// The summary of a simulation: `railrough simulate --json`.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationReport {
    /// The simulation file.
    pub config: String,
    /// False before the run (then `samples` is the planned count and no ABA figures).
    pub simulated: bool,
    /// Output samples.
    pub samples: usize,
    /// Time of the last sample, s.
    pub duration_s: f64,
    /// Track length travelled, m.
    pub length_m: f64,
    /// Track position of the first sample, m.
    pub start_m: f64,
    /// Hz
    pub sample_rate_hz: f64,
    /// Lowest and highest speed over the run, m/s.
    pub speed_min_mps: f64,
    pub speed_max_mps: f64,
    /// "constant", "time-table" or "position-table".
    pub speed_profile: &'static str,
    /// Shortest wavelength the recording resolves, 2 v_max / f_s, m.
    pub nyquist_wavelength_m: f64,
    /// P2 of the model (the displacement-transfer peak), Hz; null if it cannot be located.
    pub p2_hz: Option<f64>,
    /// Peak of |H|, Hz.
    pub p2_accel_peak_hz: Option<f64>,
    pub contact: ContactReport,
    /// RMS of the upward axle-box acceleration over the recording, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rms_accel_mps2: Option<f64>,
    /// Largest |acceleration|, m/s^2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_accel_mps2: Option<f64>,
    /// Samples at which the wheel was out of contact (Hertz contact only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_of_contact_samples: Option<usize>,
    pub rail: ProfileReport,
    pub wheel: ProfileReport,
    /// Files written (by the command line).
    pub files: FilesReport,
    /// Notes for the user.
    pub warnings: Vec<String>,
    /// Wall time of the simulation step, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation_time_s: Option<f64>,
}

/// The wheel-rail contact of a simulation.
#[derive(Debug, Clone, Serialize)]
pub struct ContactReport {
    /// "linear" or "hertz".
    pub model: &'static str,
    /// Static wheel load, N (Hertz only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_load_n: Option<f64>,
}

/// Files a simulation wrote.
#[derive(Debug, Clone, Serialize, Default)]
pub struct FilesReport {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recording: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_profile: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_profile: Option<String>,
}

/// A checked simulation file with its roughness built, ready to run.
#[derive(Debug, Clone)]
pub struct SimulationPlan {
    /// The simulation file as read.
    pub config: config::SimConfig,
    /// The rail profile (along the track) and the wheel profile (one circumference).
    pub rail: Built,
    pub wheel: Built,
    /// The summary before the run (`simulated` false, `samples` the planned count).
    pub report: SimulationReport,
}

/// A simulated recording: the columns of a recording file, and the summary.
#[derive(Debug, Clone)]
pub struct SimulatedRecording {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Track position of each sample, m (from the rail profile's first position).
    pub position_m: Vec<f64>,
    /// Upward axle-box acceleration, m/s^2.
    pub accel_mps2: Vec<f64>,
    /// The summary after the run.
    pub report: SimulationReport,
}

/// Reads a simulation file and builds its roughness: everything but the run.
///
/// Errors name the file, the table and the key at fault; a run of more than
/// [`MAX_SIMULATED_SAMPLES`] samples is refused before anything is allocated.
pub fn plan_simulation(path: &Path) -> Result<SimulationPlan, Error> {
    let cfg = config::load(path)?;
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
    let p2 = railrough_dynamics::p2(&cfg.model).ok();
    let (contact_name, static_load_n) = match cfg.contact {
        Contact::Hertz { static_load_n } => ("hertz", Some(static_load_n)),
        _ => ("linear", None),
    };
    let report = SimulationReport {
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
        files: FilesReport::default(),
        warnings,
        simulation_time_s: None,
    };
    Ok(SimulationPlan {
        config: cfg,
        rail,
        wheel,
        report,
    })
}

impl SimulationPlan {
    /// Runs the simulator (the fixed-frame one for the discrete and two-layer tracks, the
    /// moving-element one for Euler-Winkler); `progress` gets the fraction done, 0 to 1.
    pub fn run(&self, progress: &mut dyn FnMut(f64)) -> Result<SimulatedRecording, Error> {
        let cfg = &self.config;
        let run = &cfg.run;
        let started = Instant::now();
        let rail_at = |x: f64| self.rail.profile.at(x);
        let wheel_at = |s: f64| self.wheel.profile.at(s);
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
                progress,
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
                progress,
            )
        };
        let out = out.map_err(|cause| Error::Dynamics {
            context: Message::text("simulation failed"),
            cause,
        })?;
        let elapsed = started.elapsed().as_secs_f64();
        if let Some(i) = out.accel_mps2.iter().position(|a| !a.is_finite()) {
            return Err(Error::Computation {
                message: Message::text(format!(
                    "simulation failed: the acceleration is not finite at t = {} s; check the \
                     model and the roughness amplitude",
                    out.time_s[i]
                )),
            });
        }
        let position_m: Vec<f64> = out
            .position_m
            .iter()
            .map(|x| x + self.rail.start_m)
            .collect();
        let n = out.accel_mps2.len();
        let rms = (out.accel_mps2.iter().map(|a| a * a).sum::<f64>() / n as f64).sqrt();
        let max_abs = out.accel_mps2.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let mut report = self.report.clone();
        report.simulated = true;
        report.samples = n;
        report.duration_s = out.time_s.last().copied().unwrap_or(0.0);
        report.rms_accel_mps2 = Some(rms);
        report.max_abs_accel_mps2 = Some(max_abs);
        report.loss_of_contact_samples = Some(out.loss_of_contact_samples);
        report.simulation_time_s = Some(elapsed);
        Ok(SimulatedRecording {
            time_s: out.time_s,
            position_m,
            accel_mps2: out.accel_mps2,
            report,
        })
    }
}

/// Simulates the recording a simulation file describes (see [`plan_simulation`] and
/// [`SimulationPlan::run`]).
pub fn simulate_file(path: &Path) -> Result<SimulatedRecording, Error> {
    plan_simulation(path)?.run(&mut |_| {})
}

/// Lowest and highest speed (m/s) reached while travelling `length_m`, and the time taken
/// (s). Speeds are linear between table rows, so the extremes are at the ends of the run or
/// at rows inside it.
fn speed_range(speed: &SpeedProfile, length_m: f64) -> Result<(f64, f64, f64), Error> {
    let dynamics = |cause| Error::Dynamics {
        context: Message::default(),
        cause,
    };
    let duration = speed.time_at(length_m).map_err(dynamics)?;
    let mut speeds = vec![
        speed.state_at(0.0).map_err(dynamics)?.1,
        speed.state_at(duration).map_err(dynamics)?.1,
    ];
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

/// A speed or speed range for messages, m/s.
pub fn speed_text(min: f64, max: f64) -> String {
    if (max - min).abs() <= 1e-12 * max {
        format!("{max}")
    } else {
        format!("{min:.3}-{max:.3}")
    }
}
