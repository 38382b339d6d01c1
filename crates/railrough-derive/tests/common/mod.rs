//! Shared helpers of the end-to-end tests: simulate a recording over synthesised roughness,
//! derive, and compare with the actual roughness.
#![allow(dead_code)]

use railrough_derive::{DeriveSettings, Samples};
use railrough_dynamics::{simulate, Contact, Model, SimOutput, SimSettings, SpeedProfile};
use railrough_spectra::{iso3095_2013_limit_extended, synthesize, Band, Profile, SynthesisSpec};

/// Profile sample spacing, m: 0.25 mm resolves the shortest synthesised band (2 mm) with
/// 8 samples per wavelength.
pub const PROFILE_DX_M: f64 = 0.25e-3;

/// The shortest band to synthesise for a recording at `speed` and `fs`: its short edge
/// must stay below the ABA's Nyquist wavenumber fs / (2 v) so the recording does not alias.
pub fn shortest_synth_band(speed_mps: f64, fs_hz: f64) -> Band {
    let k_nyq = fs_hz / (2.0 * speed_mps);
    let mut b = Band::new(0);
    while Band::new(b.index + 1).upper_wavenumber() < k_nyq {
        b = Band::new(b.index + 1);
    }
    b
}

/// ISO 3095:2013 limit roughness (CNOSSOS E extension outside 0.4 m - 3.15 mm), from 2 m down
/// to the shortest band that does not alias, seeded.
pub fn iso_rail(length_m: f64, speed_mps: f64, fs_hz: f64, seed: u64) -> Profile {
    let spec = SynthesisSpec {
        target: iso3095_2013_limit_extended(),
        offset_db: 0.0,
        longest_band: Band::from_nominal_wavelength(2.0),
        shortest_band: Some(shortest_synth_band(speed_mps, fs_hz)),
        seed,
        gaussian: true,
    };
    synthesize(&spec, length_m, PROFILE_DX_M).expect("synthesis")
}

/// Runs the simulator with linear contact and no wheel roughness.
pub fn run(
    model: &Model,
    speed: &SpeedProfile,
    length_m: f64,
    fs: f64,
    rail: &Profile,
) -> SimOutput {
    simulate(
        model,
        speed,
        length_m,
        fs,
        &|x| rail.at(x),
        &|_| 0.0,
        Contact::Linear,
        &SimSettings::default(),
        &mut |_| {},
    )
    .expect("simulation")
}

pub fn samples(out: &SimOutput, fs: f64) -> Samples<'_> {
    Samples {
        time_s: &out.time_s,
        accel_mps2: &out.accel_mps2,
        position_m: &out.position_m,
        sample_rate_hz: fs,
    }
}

/// Paper settings starting 5 m in (skips the start-up transient, paper Section 3.1).
pub const START_M: f64 = 5.0;

pub fn paper_settings() -> DeriveSettings {
    DeriveSettings::default()
}
