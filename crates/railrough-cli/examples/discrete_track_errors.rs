//! How wrong the Euler-Winkler derivation is on a sleepered track.
//!
//! Simulates the paper's vehicle at 20 m/s (25.6 kHz, 67 m, ISO 3095:2013-limit rail
//! roughness, 70 kN static wheel load) on UIC60 Timoshenko rail on discrete supports every
//! 0.6 m with 140 kg half-sleepers, for a soft (120 MN/m) and a stiff (600 MN/m) pad on
//! ballast of 50 and 100 MN/m, and derives each recording twice: with the discrete model and
//! its true parameters, and with the 'equivalent' Euler-Winkler model a user would write
//! (Euler rail of the same mass and bending stiffness on k'_f = pad and ballast static
//! stiffness in series per metre, c'_f = their dampings in series per metre). Prints the
//! band errors against the actual roughness and writes, to the directory given (default
//! `discrete-track-errors`), `band_errors.csv` and one figure per track (derived vs actual;
//! SVG, or PNG with `FIGURE_FORMAT=png`).
//!
//! ```sh
//! cargo run --release -p railrough-cli --example discrete_track_errors -- OUT_DIR
//! ```

use railrough::plot;
use railrough_derive::{
    derive_recording, profile_spectrum, BandLevel, DeriveSettings, Samples, TrackSource,
};
use railrough_dynamics::{
    simulate_track, Contact, Model, RailModel, RailShear, SpeedProfile, Supports, Track,
    TrackSimSettings,
};
use railrough_spectra::{iso3095_2013_limit_extended, synthesize, Band, SynthesisSpec};
use std::fmt::Write as _;
use std::path::PathBuf;

const SPEED_MPS: f64 = 20.0;
const FS_HZ: f64 = 25_600.0;
const LENGTH_M: f64 = 67.0;
const START_M: f64 = 5.0;
const STATIC_LOAD_N: f64 = 70.0e3;
const PROFILE_DX_M: f64 = 0.25e-3;
const SEED: u64 = 0x5EED_D15C;

/// UIC60 Timoshenko rail on pad / half-sleeper / ballast supports every 0.6 m.
fn discrete(pad_n_per_m: f64, ballast_n_per_m: f64) -> Model {
    let supports = Supports {
        spacing: 0.6,
        pad_stiffness: pad_n_per_m,
        pad_damping: 30.0e3,
        sleeper_mass: 140.0,
        ballast_stiffness: ballast_n_per_m,
        ballast_damping: 50.0e3,
    };
    let shear = RailShear {
        kappa_ga: 2.5e8,
        rho_i: 0.24,
    };
    Model {
        track: Track::layered(
            RailModel::Discrete,
            1.35e9,
            60.2,
            6.42e6,
            Some(shear),
            supports,
        ),
        ..Model::table1()
    }
}

/// The Euler-Winkler model a user would write for `m`: same rail mass and bending
/// stiffness, no shear, k'_f and c'_f the series values per metre ([`Track::layered`]
/// stores them).
fn equivalent_euler_winkler(m: &Model) -> Model {
    let mut e = *m;
    e.track.model = RailModel::EulerWinkler;
    e.track.shear = None;
    e.track.supports = None;
    e
}

fn shortest_synth_band() -> Band {
    let k_nyq = FS_HZ / (2.0 * SPEED_MPS);
    let mut b = Band::new(0);
    while Band::new(b.index + 1).upper_wavenumber() < k_nyq {
        b = Band::new(b.index + 1);
    }
    b
}

struct Case {
    name: String,
    actual: Vec<BandLevel>,
    euler: Vec<BandLevel>,
    discrete: Vec<BandLevel>,
    flagged: Vec<bool>,
}

fn run(name: &str, model: &Model, seed: u64) -> anyhow::Result<Case> {
    let spec = SynthesisSpec {
        target: iso3095_2013_limit_extended(),
        offset_db: 0.0,
        longest_band: Band::from_nominal_wavelength(2.0),
        shortest_band: Some(shortest_synth_band()),
        seed,
        gaussian: true,
    };
    let rail = synthesize(&spec, LENGTH_M, PROFILE_DX_M)?;
    let out = simulate_track(
        model,
        &SpeedProfile::Constant(SPEED_MPS),
        LENGTH_M,
        FS_HZ,
        &|x| rail.at(x),
        &|_| 0.0,
        Contact::Linear,
        STATIC_LOAD_N,
        &TrackSimSettings::default(),
        &mut |_| {},
    )?;
    let samples = Samples {
        time_s: &out.time_s,
        accel_mps2: &out.accel_mps2,
        position_m: &out.position_m,
        sample_rate_hz: FS_HZ,
    };
    let settings = DeriveSettings::default();
    let derive = |m: &Model| {
        derive_recording(
            &samples,
            &[],
            &TrackSource::Fixed(*m),
            &settings,
            Some(START_M),
            &|_, _| {},
        )
    };
    let d_disc = derive(model)?;
    let d_eu = derive(&equivalent_euler_winkler(model))?;
    let sec = &d_disc.sections[0];
    let bands = sec.band_spectrum().bands;
    let (_, actual) = profile_spectrum(&rail.values_m, PROFILE_DX_M, START_M, &settings, &bands)?;
    let flagged = sec
        .sleeper_passing
        .as_ref()
        .map(|s| s.band_flagged.clone())
        .unwrap_or_else(|| vec![false; bands.len()]);
    Ok(Case {
        name: name.to_string(),
        actual,
        euler: d_eu.sections[0].bands.clone(),
        discrete: sec.bands.clone(),
        flagged,
    })
}

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "discrete-track-errors".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let tracks = [
        ("soft pad 120 MN/m, ballast 50 MN/m", 120.0e6, 50.0e6),
        ("soft pad 120 MN/m, ballast 100 MN/m", 120.0e6, 100.0e6),
        ("stiff pad 600 MN/m, ballast 50 MN/m", 600.0e6, 50.0e6),
        ("stiff pad 600 MN/m, ballast 100 MN/m", 600.0e6, 100.0e6),
    ];
    let mut csv = String::from(
        "track,wavelength_m,actual_db,euler_winkler_error_db,discrete_error_db,sleeper_passing\n",
    );
    for (i, (name, pad, ballast)) in tracks.iter().enumerate() {
        let c = run(name, &discrete(*pad, *ballast), SEED + i as u64)?;
        let mut worst_eu = (0.0f64, 0.0);
        let mut worst_disc = (0.0f64, 0.0);
        let mut worst_disc_unflagged = (0.0f64, 0.0);
        for (j, a) in c.actual.iter().enumerate() {
            let e_eu = c.euler[j].level_db - a.level_db;
            let e_d = c.discrete[j].level_db - a.level_db;
            let w = a.wavelength_m;
            let _ = writeln!(
                csv,
                "\"{}\",{w},{:.3},{e_eu:.3},{e_d:.3},{}",
                c.name, a.level_db, c.flagged[j]
            );
            if e_eu.abs() > worst_eu.0.abs() {
                worst_eu = (e_eu, w);
            }
            if e_d.abs() > worst_disc.0.abs() {
                worst_disc = (e_d, w);
            }
            if !c.flagged[j] && e_d.abs() > worst_disc_unflagged.0.abs() {
                worst_disc_unflagged = (e_d, w);
            }
        }
        let flagged: Vec<String> = c
            .actual
            .iter()
            .zip(&c.flagged)
            .filter(|(_, f)| **f)
            .map(|(a, _)| format!("{}", a.wavelength_m))
            .collect();
        println!(
            "{}: Euler-Winkler worst {:+.2} dB ({} m); discrete worst {:+.2} dB ({} m), \
             unflagged worst {:+.2} dB ({} m); flagged bands [{}] m",
            c.name,
            worst_eu.0,
            worst_eu.1,
            worst_disc.0,
            worst_disc.1,
            worst_disc_unflagged.0,
            worst_disc_unflagged.1,
            flagged.join(", ")
        );
        let series = |name: &str, b: &[BandLevel], style, colour| plot::Series {
            name: name.to_string(),
            points: b.iter().map(|b| (b.wavelength_m, b.level_db)).collect(),
            style,
            colour,
        };
        let spec = plot::PlotSpec {
            title: format!("Derived vs actual roughness, {}, 20 m/s", c.name),
            x_label: "wavelength (m)".into(),
            y_label: "roughness level (dB re 1 um)".into(),
            log_x: true,
            series: vec![
                series("actual", &c.actual, plot::LineStyle::Solid, 6),
                series(
                    "derived, equivalent Euler-Winkler",
                    &c.euler,
                    plot::LineStyle::Dashed,
                    1,
                ),
                series(
                    "derived, discrete model",
                    &c.discrete,
                    plot::LineStyle::Markers,
                    0,
                ),
                plot::Series {
                    name: "  of which flagged: sleeper passing".into(),
                    points: c
                        .discrete
                        .iter()
                        .zip(&c.flagged)
                        .filter(|(_, f)| **f)
                        .map(|(b, _)| (b.wavelength_m, b.level_db))
                        .collect(),
                    style: plot::LineStyle::Markers,
                    colour: 4,
                },
            ],
            markers: Vec::new(),
        };
        let ext = std::env::var("FIGURE_FORMAT").unwrap_or_else(|_| "svg".into());
        let path = dir.join(format!("derived_vs_actual_{}.{ext}", i + 1));
        plot::wavelength_plot(&path, &spec)?;
    }
    std::fs::write(dir.join("band_errors.csv"), csv)?;
    println!("wrote {}", dir.display());
    Ok(())
}
