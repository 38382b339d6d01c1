//! The paper-length run shared by the simulator benchmarks and the `sim_speed` example:
//! 67 m at 20 m/s, 25.6 kHz output, and a random rail profile (a sum of 300 sinusoids,
//! 3.15 mm to 1 m, random phase, amplitudes falling with wavelength roughly like the
//! ISO 3095 limit) tabulated on a 0.25 mm grid, as a caller with a measured or synthesised
//! profile would, so that a timing is the simulator's own cost.

// Each benchmark uses only the part for its simulator.
#![allow(dead_code)]

use railrough_dynamics::{Model, RailModel, RailShear, Supports, Track};
use rand::{Rng, SeedableRng};

/// Seed of the random phases.
const RNG_SEED: u64 = 20_030_601;
/// Track length travelled, m.
pub const LENGTH_M: f64 = 67.0;
/// Train speed, m/s.
pub const SPEED_MPS: f64 = 20.0;
/// Output sample rate, Hz.
pub const SAMPLE_RATE_HZ: f64 = 25_600.0;
/// Static wheel load of the discrete-track run, N (the sleeper-passing excitation).
pub const STATIC_LOAD_N: f64 = 70.0e3;
/// Grid of the tabulated profile, m.
const GRID_M: f64 = 0.25e-3;

/// The rail profile tabulated on the grid, m.
pub struct Profile(Vec<f64>);

impl Profile {
    /// The sum of 300 sinusoids on the grid over the run's length and 1 m beyond.
    pub fn paper_length() -> Self {
        let count = 300;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(RNG_SEED);
        let (lmin, lmax) = (3.15e-3_f64, 1.0_f64);
        let comps: Vec<(f64, f64, f64)> = (0..count)
            .map(|i| {
                let lambda = lmin * (lmax / lmin).powf(i as f64 / (count - 1) as f64);
                // About 1 um at 10 mm, growing with wavelength like the limit spectrum.
                let amp = 1e-6 * (lambda / 0.01).powf(0.8) / (count as f64 / 30.0).sqrt();
                let phase = rng.random::<f64>() * std::f64::consts::TAU;
                (std::f64::consts::TAU / lambda, amp, phase)
            })
            .collect();
        let n = ((LENGTH_M + 1.0) / GRID_M) as usize + 2;
        Profile(
            (0..n)
                .map(|j| {
                    let x = j as f64 * GRID_M;
                    comps.iter().map(|&(k, a, p)| a * (k * x + p).sin()).sum()
                })
                .collect(),
        )
    }

    /// The profile at position `x` m (linear interpolation), m.
    pub fn at(&self, x: f64) -> f64 {
        let table = &self.0;
        let s = x / GRID_M;
        let j = (s.floor() as usize).min(table.len() - 2);
        let f = s - j as f64;
        table[j] + f * (table[j + 1] - table[j])
    }
}

/// The track of examples/discrete-uic60.toml (UIC60 Timoshenko rail on pads, half sleepers
/// and ballast every 0.6 m) under the paper's vehicle, with the rail model `model`.
pub fn uic60(model: RailModel) -> Model {
    Model {
        vehicle: Model::table1().vehicle,
        track: Track::layered(
            model,
            1.35e9,
            60.2,
            6.42e6,
            Some(RailShear {
                kappa_ga: 2.5e8,
                rho_i: 0.24,
            }),
            Supports {
                spacing: 0.6,
                pad_stiffness: 300.0e6,
                pad_damping: 30.0e3,
                sleeper_mass: 140.0,
                ballast_stiffness: 60.0e6,
                ballast_damping: 50.0e3,
            },
        ),
    }
}
