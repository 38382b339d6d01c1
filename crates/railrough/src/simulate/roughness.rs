//! The rail and wheel roughness profiles of a simulation: synthesised, read from CSV, or
//! zero, plus sinusoidal corrugation.
//!
//! # Band limit
//! The simulator point-samples the axle-box acceleration at the output rate f_s, so
//! roughness at wavenumbers above the recording's Nyquist wavenumber f_s / (2 v_max)
//! (cycles/m) would alias into the recording. Synthesis therefore keeps only the bands
//! whose short-wavelength edge wavenumber ([`Band::upper_wavenumber`]) lies below it: at
//! 20 m/s and 25.6 kHz the Nyquist wavenumber is 640 cycles/m (1.5625 mm), so the bands run
//! from 2 m down to the 2 mm band (upper edge 562 cycles/m). Corrugation components must
//! lie below it too. A profile read from a file is used as given; when its own spacing
//! could hold shorter wavelengths than the recording resolves, a note says so.
//!
//! # Spacing
//! Synthesised profiles are sampled every 0.25 mm, or finer when the shortest wavelength
//! in the profile (the shortest band's short edge, or a corrugation wavelength) would
//! otherwise have fewer than 2.5 samples: [`railrough_spectra::Profile::at`] interpolates a
//! sinusoid within 1.3e-5 of its amplitude down to 2.5 samples per wavelength.
//!
//! # Extent
//! The synthesised rail profile covers the run length plus 1 m, so the whole run and the
//! reach of the interpolation kernel beyond its end read real samples. It is synthesised
//! periodic but then used as a plain record, like a measured profile: corrugation keeps
//! its exact wavelength, and the profile written by `--roughness-out` and read back as
//! `rail_profile` reproduces the run exactly. Wheel profiles are periodic over one
//! circumference pi D.

use super::config::{Corrugation, CorrugationSize, NamedSpectrum, RailConfig, Source, WheelConfig};
use crate::error::Error;
use crate::simulate::{anyhow, bail, Context as _};
use railrough_io::read_profile_csv;
use railrough_spectra::{
    add_corrugation, amplitude_from_band_level, band_level_from_amplitude, synthesize,
    synthesize_wheel, Band, Profile, SynthesisSpec,
};
use serde::Serialize;
use std::path::Path;

/// Default spacing of synthesised profiles, m.
pub const DEFAULT_DX_M: f64 = 0.25e-3;

/// Length of synthesised rail beyond the run, m.
pub const RAIL_MARGIN_M: f64 = 1.0;

/// Fewest samples per wavelength at the shortest wavelength of a synthesised profile (the
/// accuracy limit of the interpolation kernel).
const SAMPLES_PER_SHORTEST_WAVELENGTH: f64 = 2.5;

/// Largest relative deviation of one step of a profile file from its mean step. A step off
/// by 1 % displaces a sample by 0.4 % of the shortest wavelength the kernel resolves
/// (2.5 samples), a phase error of 0.025 rad: negligible, while positions printed with a
/// few decimals (0.25 mm steps to 1 um) still pass.
const UNIFORM_TOLERANCE: f64 = 0.01;

/// A profile ready for the simulator.
#[derive(Debug, Clone)]
pub struct Built {
    /// Sample i is at `start_m + i dx` along the track (rail) or around the wheel.
    pub profile: Profile,
    /// Track position of the first sample, m (0 for synthesised profiles and wheels).
    pub start_m: f64,
    pub report: ProfileReport,
    /// Notes for the user (stderr and the JSON document).
    pub warnings: Vec<String>,
}

/// What was built, for the JSON summary.
#[derive(Debug, Clone, Serialize)]
pub struct ProfileReport {
    /// `"file"`, `"none"` or the spectrum name (`"iso3095-2013"`, `"cast-iron"`, ...).
    pub source: &'static str,
    /// The profile file, when read from one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset_db: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gaussian: Option<bool>,
    /// Nominal centre wavelength of the longest synthesised band, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub longest_band_m: Option<f64>,
    /// Nominal centre wavelength of the shortest synthesised band, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shortest_band_m: Option<f64>,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Samples in the profile.
    pub samples: usize,
    /// Span of the profile (the period, for a periodic one), m.
    pub length_m: f64,
    /// Track position of the first sample, m.
    pub start_m: f64,
    /// Whether the profile repeats over `length_m` (synthesised rail, every wheel).
    pub periodic: bool,
    /// RMS roughness of the samples, m.
    pub rms_m: f64,
    pub corrugation: Vec<CorrugationReport>,
}

/// A corrugation component as added.
#[derive(Debug, Clone, Serialize)]
pub struct CorrugationReport {
    /// Wavelength used, m (on a periodic profile snapped to a whole number of cycles).
    pub wavelength_m: f64,
    /// Amplitude, m.
    pub amplitude_m: f64,
    /// Its one-third-octave band level, dB re 1 um.
    pub level_db: f64,
    /// Phase at the first sample, rad.
    pub phase_rad: f64,
    /// Start of the stretch that carries it, m of track position (absent: the profile's
    /// start).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from_m: Option<f64>,
    /// End of that stretch, m (absent: the profile's end).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub to_m: Option<f64>,
}

/// The recording's resolution, which bounds the roughness wavelengths.
#[derive(Debug, Clone, Copy)]
pub struct Limit {
    /// f_s / (2 v_max), cycles/m.
    pub nyquist_wavenumber: f64,
    /// Highest speed of the run, m/s.
    pub speed_max_mps: f64,
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl Limit {
    /// 2 v_max / f_s, m: the shortest wavelength the recording resolves.
    pub fn nyquist_wavelength_m(&self) -> f64 {
        1.0 / self.nyquist_wavenumber
    }
}

/// Short numbers for messages.
fn mm(x_m: f64) -> String {
    format!("{:.4} mm", x_m * 1e3)
}

/// The rail profile of a run of `length_m` metres.
pub fn rail(
    cfg: &RailConfig,
    length_m: f64,
    limit: Limit,
    sim_path: &Path,
) -> Result<Built, Error> {
    let mut warnings = Vec::new();
    let (mut profile, start_m, mut report) = match &cfg.source {
        Source::File(file) => {
            let (start_m, dx, values) = read_uniform(file, "rail_profile", sim_path)?;
            let profile = Profile::new(dx, values, false)
                .with_context(|| format!("{}: rail_profile", file.display()))?;
            let span = profile.length_m();
            if span < length_m * (1.0 - 1e-9) {
                bail!(
                    "{}: the rail profile covers {span} m (from {start_m} m), shorter than the \
                     run length {length_m} m in [run] of {}; give a longer profile or a shorter \
                     length",
                    file.display(),
                    sim_path.display()
                );
            }
            warn_if_finer(&mut warnings, "rail_profile", dx, limit);
            let report = file_report(file, &profile, start_m);
            (profile, start_m, report)
        }
        Source::None => {
            let dx = spacing(None, &cfg.corrugation);
            let mut profile = zeros(length_m + RAIL_MARGIN_M, dx)?;
            profile.periodic = false;
            let report = plain_report("none", &profile);
            (profile, 0.0, report)
        }
        Source::Synthesised {
            target,
            offset_db,
            seed,
            gaussian,
        } => {
            let shortest = shortest_band(target, limit, "rail_spectrum", sim_path)?;
            let dx = spacing(Some(shortest), &cfg.corrugation);
            let spec = SynthesisSpec {
                target: target.spectrum.clone(),
                offset_db: *offset_db,
                longest_band: None,
                shortest_band: Some(shortest),
                seed: *seed,
                gaussian: *gaussian,
            };
            let mut profile = synthesize(&spec, length_m + RAIL_MARGIN_M, dx)
                .context("cannot synthesise the rail roughness")?;
            profile.periodic = false;
            let report = synthesis_report(target, &spec, shortest, &profile);
            (profile, 0.0, report)
        }
    };
    report.corrugation = add_components(
        &mut profile,
        start_m,
        &cfg.corrugation,
        limit,
        "corrugation",
        sim_path,
    )?;
    report.rms_m = profile.rms_m();
    Ok(Built {
        profile,
        start_m,
        report,
        warnings,
    })
}

/// The wheel profile, periodic over the circumference pi `diameter_m`.
pub fn wheel(
    cfg: &WheelConfig,
    diameter_m: f64,
    limit: Limit,
    sim_path: &Path,
) -> Result<Built, Error> {
    let circumference = std::f64::consts::PI * diameter_m;
    let mut warnings = Vec::new();
    let (mut profile, mut report) = match &cfg.source {
        Source::File(file) => {
            let (_, dx, mut values) = read_uniform(file, "wheel_profile", sim_path)?;
            let n = values.len() as f64;
            // Either n rows at spacing C / n (the period), or n rows with the last at C
            // repeating the first.
            let off_period = (n * dx - circumference).abs();
            let off_closed = ((n - 1.0) * dx - circumference).abs();
            if off_period <= 0.5 * dx {
                // Nothing to drop.
            } else if off_closed <= 0.5 * dx {
                let first = values[0];
                let last = values[values.len() - 1];
                let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if (last - first).abs() > 1e-6 * scale + 1e-15 {
                    bail!(
                        "{}: the last row of the wheel profile, at one circumference ({} m), must \
                         repeat the first row ({first} m), found {last} m",
                        file.display(),
                        circumference
                    );
                }
                values.pop();
            } else {
                bail!(
                    "{}: the wheel profile spans {} rows at {} m spacing = {} m, but one \
                     circumference pi x wheel_diameter is {circumference} m; give one revolution \
                     (n rows at spacing circumference / n)",
                    file.display(),
                    values.len(),
                    dx,
                    n * dx
                );
            }
            // Stretch the spacing (by at most half a step over the revolution) so that the
            // profile is exactly periodic over pi D.
            let dx = circumference / values.len() as f64;
            let profile = Profile::new(dx, values, true)
                .with_context(|| format!("{}: wheel_profile", file.display()))?;
            warn_if_finer(&mut warnings, "wheel_profile", dx, limit);
            let report = file_report(file, &profile, 0.0);
            (profile, report)
        }
        Source::None => {
            let dx = spacing(None, &cfg.corrugation);
            let profile = zeros(circumference, dx)?;
            let report = plain_report("none", &profile);
            (profile, report)
        }
        Source::Synthesised {
            target,
            offset_db,
            seed,
            gaussian,
        } => {
            let shortest = shortest_band(target, limit, "wheel_spectrum", sim_path)?;
            // A wheel holds no wavelength longer than its circumference.
            let longest = target
                .spectrum
                .bands
                .iter()
                .copied()
                .find(|b| b.long_edge_wavelength_m() <= circumference)
                .filter(|b| b.index <= shortest.index)
                .ok_or_else(|| {
                    anyhow!(
                        "{}: the wheel circumference {circumference} m is too short for any band \
                         of wheel_spectrum = \"{}\" that the recording resolves",
                        sim_path.display(),
                        target.name
                    )
                })?;
            let dx = spacing(Some(shortest), &cfg.corrugation);
            let spec = SynthesisSpec {
                target: target.spectrum.clone(),
                offset_db: *offset_db,
                longest_band: Some(longest),
                shortest_band: Some(shortest),
                seed: *seed,
                gaussian: *gaussian,
            };
            let profile = synthesize_wheel(&spec, diameter_m, dx)
                .context("cannot synthesise the wheel roughness")?;
            let report = synthesis_report(target, &spec, shortest, &profile);
            (profile, report)
        }
    };
    report.corrugation = add_components(
        &mut profile,
        0.0,
        &cfg.corrugation,
        limit,
        "wheel_corrugation",
        sim_path,
    )?;
    report.rms_m = profile.rms_m();
    Ok(Built {
        profile,
        start_m: 0.0,
        report,
        warnings,
    })
}

/// The shortest band of `target` whose short-wavelength edge the recording resolves.
fn shortest_band(
    target: &NamedSpectrum,
    limit: Limit,
    key: &str,
    sim_path: &Path,
) -> Result<Band, Error> {
    target
        .spectrum
        .bands
        .iter()
        .rev()
        .copied()
        .find(|b| b.upper_wavenumber() < limit.nyquist_wavenumber)
        .ok_or_else(|| {
            anyhow!(
                "{}: at {} m/s and sample_rate = {} Hz the recording resolves wavelengths only \
                 down to 2 v / f_s = {} m, longer than every band of {key} = \"{}\"; raise \
                 sample_rate",
                sim_path.display(),
                limit.speed_max_mps,
                limit.sample_rate_hz,
                limit.nyquist_wavelength_m(),
                target.name
            )
        })
}

/// Spacing for a profile whose shortest content is `shortest` band and the corrugation.
fn spacing(shortest: Option<Band>, corrugation: &[Corrugation]) -> f64 {
    let shortest_m = corrugation
        .iter()
        .map(|c| c.wavelength_m)
        .chain(shortest.map(|b| b.short_edge_wavelength_m()))
        .fold(f64::INFINITY, f64::min);
    DEFAULT_DX_M.min(shortest_m / SAMPLES_PER_SHORTEST_WAVELENGTH)
}

/// A zero periodic profile of period `length_m` at spacing at most `dx_m`.
fn zeros(length_m: f64, dx_m: f64) -> Result<Profile, Error> {
    let count = (length_m / dx_m - 1e-9).ceil().max(2.0);
    if count > 1e9 {
        bail!("a profile of {length_m} m at {dx_m} m spacing needs {count} samples, too many");
    }
    let n = count as usize;
    Ok(Profile::new(length_m / n as f64, vec![0.0; n], true)?)
}

/// Reads a profile file and checks that it is uniformly spaced: (first position, mean
/// step, values).
fn read_uniform(file: &Path, key: &str, sim_path: &Path) -> Result<(f64, f64, Vec<f64>), Error> {
    let (xs, values) = read_profile_csv(file).with_context(|| {
        format!(
            "cannot read {key} of {} (columns position_m, roughness_m)",
            sim_path.display()
        )
    })?;
    let n = xs.len();
    let dx = (xs[n - 1] - xs[0]) / (n - 1) as f64;
    if let Some(i) = xs
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dx).abs() > UNIFORM_TOLERANCE * dx)
    {
        bail!(
            "{}: {key} is not uniformly spaced: data rows {} and {} are {} m apart, but the mean \
             step is {dx} m; every step must be within 1 % of it (resample the profile onto a \
             uniform grid first)",
            file.display(),
            i + 1,
            i + 2,
            xs[i + 1] - xs[i]
        );
    }
    Ok((xs[0], dx, values))
}

fn warn_if_finer(warnings: &mut Vec<String>, key: &str, dx: f64, limit: Limit) {
    if 2.0 * dx < limit.nyquist_wavelength_m() {
        warnings.push(format!(
            "note: {key} is sampled every {}, so it can hold wavelengths down to {}, shorter \
             than the {} the recording resolves at {} m/s and {} Hz; roughness there aliases \
             into the ABA (low-pass the profile if it holds any)",
            mm(dx),
            mm(2.0 * dx),
            mm(limit.nyquist_wavelength_m()),
            limit.speed_max_mps,
            limit.sample_rate_hz
        ));
    }
}

/// Adds the corrugation `components` to `profile`, whose first sample is at track position
/// `start_m`; a component with a stretch is added only to the samples at positions within
/// it (ends included), unchanged in phase there, and leaves the rest of the profile as it
/// was. The stretch starts and stops abruptly, as a corrugated stretch of rail does on the
/// scale of a 4 m segment.
fn add_components(
    profile: &mut Profile,
    start_m: f64,
    components: &[Corrugation],
    limit: Limit,
    key: &str,
    sim_path: &Path,
) -> Result<Vec<CorrugationReport>, Error> {
    let mut out = Vec::with_capacity(components.len());
    for (i, c) in components.iter().enumerate() {
        let amplitude_m = match c.size {
            CorrugationSize::LevelDb(l) => amplitude_from_band_level(l),
            CorrugationSize::AmplitudeM(a) => a,
        };
        let entry = || {
            format!(
                "{}: key `{key}` in [roughness], entry {}",
                sim_path.display(),
                i + 1
            )
        };
        let (from_m, to_m) = c.stretch_m.unwrap_or((None, None));
        // The sinusoid over the whole profile, then kept only within the stretch.
        let mut sinusoid = Profile {
            dx_m: profile.dx_m,
            values_m: vec![0.0; profile.values_m.len()],
            periodic: profile.periodic,
        };
        let used = add_corrugation(&mut sinusoid, c.wavelength_m, amplitude_m, c.phase_rad)
            .with_context(|| format!("{}: wavelength {} m", entry(), c.wavelength_m))?;
        let first = from_m.unwrap_or(f64::NEG_INFINITY);
        let last = to_m.unwrap_or(f64::INFINITY);
        let mut touched = 0usize;
        for (k, (v, s)) in profile
            .values_m
            .iter_mut()
            .zip(&sinusoid.values_m)
            .enumerate()
        {
            let x = start_m + k as f64 * profile.dx_m;
            if x >= first && x <= last {
                *v += s;
                touched += 1;
            }
        }
        if touched == 0 && c.stretch_m.is_some() {
            bail!(
                "{}: the stretch {} to {} m holds no sample of the rail profile, which covers                  {start_m} to {} m",
                entry(),
                from_m.map_or("the start".to_string(), |m| format!("{m}")),
                to_m.map_or("the end".to_string(), |m| format!("{m}")),
                start_m + profile.length_m()
            );
        }
        if 1.0 / used >= limit.nyquist_wavenumber {
            bail!(
                "{}: key `{key}` in [roughness], entry {}: wavelength {} is not longer than the \
                 {} the recording resolves (2 v / f_s at {} m/s and {} Hz); the simulator \
                 point-samples the ABA, so it would alias: raise sample_rate or drop it",
                sim_path.display(),
                i + 1,
                mm(used),
                mm(limit.nyquist_wavelength_m()),
                limit.speed_max_mps,
                limit.sample_rate_hz
            );
        }
        out.push(CorrugationReport {
            wavelength_m: used,
            amplitude_m,
            level_db: band_level_from_amplitude(amplitude_m),
            phase_rad: c.phase_rad,
            from_m,
            to_m,
        });
    }
    Ok(out)
}

fn plain_report(source: &'static str, profile: &Profile) -> ProfileReport {
    ProfileReport {
        source,
        file: None,
        offset_db: None,
        seed: None,
        gaussian: None,
        longest_band_m: None,
        shortest_band_m: None,
        dx_m: profile.dx_m,
        samples: profile.len(),
        length_m: profile.length_m(),
        start_m: 0.0,
        periodic: profile.periodic,
        rms_m: profile.rms_m(),
        corrugation: Vec::new(),
    }
}

fn file_report(file: &Path, profile: &Profile, start_m: f64) -> ProfileReport {
    ProfileReport {
        file: Some(file.display().to_string()),
        start_m,
        ..plain_report("file", profile)
    }
}

fn synthesis_report(
    target: &NamedSpectrum,
    spec: &SynthesisSpec,
    shortest: Band,
    profile: &Profile,
) -> ProfileReport {
    let longest = spec
        .longest_band
        .or(target.spectrum.longest_band())
        .map(Band::nominal_wavelength_m);
    ProfileReport {
        offset_db: Some(spec.offset_db),
        seed: Some(spec.seed),
        gaussian: Some(spec.gaussian),
        longest_band_m: longest,
        shortest_band_m: Some(shortest.nominal_wavelength_m()),
        ..plain_report(target.name, profile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railrough_spectra::iso3095_2013_limit_extended;

    fn limit(v: f64, fs: f64) -> Limit {
        Limit {
            nyquist_wavenumber: fs / (2.0 * v),
            speed_max_mps: v,
            sample_rate_hz: fs,
        }
    }

    fn iso() -> NamedSpectrum {
        NamedSpectrum {
            name: "iso3095-2013",
            spectrum: iso3095_2013_limit_extended(),
        }
    }

    #[test]
    fn bands_stop_below_the_recording_nyquist_wavenumber() {
        let path = Path::new("sim.toml");
        // 20 m/s at 25.6 kHz: Nyquist 640 cycles/m; the 2 mm band's upper edge is
        // 10^2.75 = 562 cycles/m, the 1.6 mm band's 708 cycles/m.
        let b = shortest_band(&iso(), limit(20.0, 25_600.0), "rail_spectrum", path).unwrap();
        assert_eq!(b, Band::from_nominal_wavelength(0.002).unwrap());
        // Slow enough that the whole table fits: the table's own 0.8 mm band.
        let b = shortest_band(&iso(), limit(2.0, 25_600.0), "rail_spectrum", path).unwrap();
        assert_eq!(b, Band::from_nominal_wavelength(0.0008).unwrap());
        // 4 mm band upper edge 10^2.45 = 281.8 cycles/m: Nyquist just above and just below.
        let edge = Band::new(24).upper_wavenumber();
        let b = shortest_band(&iso(), limit(10.0, 20.0 * edge * 1.001), "x", path).unwrap();
        assert_eq!(b.index, 24);
        let b = shortest_band(&iso(), limit(10.0, 20.0 * edge * 0.999), "x", path).unwrap();
        assert_eq!(b.index, 23);
        assert!(shortest_band(&iso(), limit(20.0, 10.0), "rail_spectrum", path).is_err());
    }

    #[test]
    fn spacing_is_a_quarter_millimetre_unless_content_needs_finer() {
        let tol = 1e-18; // exact arithmetic on a constant
        assert!((spacing(Some(Band::new(31)), &[]) - DEFAULT_DX_M).abs() < tol);
        let c = Corrugation {
            wavelength_m: 0.5e-3,
            size: CorrugationSize::AmplitudeM(1e-6),
            phase_rad: 0.0,
            stretch_m: None,
        };
        assert!((spacing(Some(Band::new(27)), &[c]) - 0.2e-3).abs() < 1e-15);
    }

    #[test]
    fn stretched_corrugation_is_only_within_its_stretch() {
        let source = Source::Synthesised {
            target: iso(),
            offset_db: 0.0,
            seed: 7,
            gaussian: true,
        };
        let (wavelength_m, amplitude_m, phase_rad) = (0.05, 3e-6, 0.4);
        let (from_m, to_m) = (4.0, 7.5);
        let background = RailConfig {
            source: source.clone(),
            corrugation: vec![],
        };
        let corrugated = RailConfig {
            source,
            corrugation: vec![Corrugation {
                wavelength_m,
                size: CorrugationSize::AmplitudeM(amplitude_m),
                phase_rad,
                stretch_m: Some((Some(from_m), Some(to_m))),
            }],
        };
        let lim = limit(20.0, 25_600.0);
        let path = Path::new("s.toml");
        let a = rail(&background, 10.0, lim, path).unwrap();
        let b = rail(&corrugated, 10.0, lim, path).unwrap();
        assert_eq!(b.report.corrugation[0].from_m, Some(from_m));
        let dx = b.profile.dx_m;
        let (mut inside, mut outside) = (0, 0);
        for (k, (x, y)) in a
            .profile
            .values_m
            .iter()
            .zip(&b.profile.values_m)
            .enumerate()
        {
            let pos = k as f64 * dx;
            let added = y - x;
            if (from_m..=to_m).contains(&pos) {
                // The sinusoid itself, with its phase at position 0 of the profile. 1e-17 m
                // (3e-12 of the amplitude) is rounding: the phase, ~1e3 rad, is summed in
                // another order than the library sums it (~2e-13 rad).
                let want =
                    amplitude_m * (std::f64::consts::TAU * pos / wavelength_m + phase_rad).cos();
                assert!(
                    (added - want).abs() < 1e-17,
                    "at {pos} m: {added} vs {want}"
                );
                inside += 1;
            } else {
                // Outside the stretch the profile is the background, bit for bit: its 50 mm
                // content is the background's.
                assert_eq!(x.to_bits(), y.to_bits(), "at {pos} m");
                outside += 1;
            }
        }
        // 3.5 m of the 11 m profile at 0.25 mm: 14001 samples inside with both ends, one
        // fewer at either end where k dx rounds past the end in floating point.
        assert!(
            (13_999..=14_001).contains(&inside),
            "{inside} samples inside"
        );
        assert_eq!(inside + outside, b.profile.values_m.len());
        // A stretch beyond the profile is an error naming the entry.
        let mut beyond = corrugated.clone();
        beyond.corrugation[0].stretch_m = Some((Some(50.0), None));
        let e = format!("{:#}", rail(&beyond, 10.0, lim, path).unwrap_err());
        assert!(e.contains("entry 1") && e.contains("50"), "{e}");
    }

    #[test]
    fn synthesised_rail_covers_the_run_plus_margin() {
        let cfg = RailConfig {
            source: Source::Synthesised {
                target: iso(),
                offset_db: 0.0,
                seed: 7,
                gaussian: false,
            },
            corrugation: vec![],
        };
        let built = rail(&cfg, 10.0, limit(20.0, 25_600.0), Path::new("s.toml")).unwrap();
        // Run + margin less one step (the profile is used as a plain record), spacing at
        // most 0.25 mm.
        assert!(!built.profile.periodic);
        assert!((built.profile.length_m() + built.profile.dx_m - 11.0).abs() < 1e-9);
        assert!(built.profile.dx_m <= DEFAULT_DX_M);
        assert_eq!(built.report.shortest_band_m, Some(0.002));
        assert_eq!(built.report.longest_band_m, Some(2.0));
    }
}
