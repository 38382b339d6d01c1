//! The paper's simulator case: 67 m at 20 m/s, 25.6 kHz output, Table 1 parameters, linear
//! contact, a random rail profile (a sum of 300 sinusoids, 3.15 mm to 1 m, random phase,
//! amplitudes falling with wavelength roughly like the ISO 3095 limit).
//!
//! Run with `cargo bench -p railrough-dynamics --bench simulate`. The profile is tabulated
//! on a 0.25 mm grid outside the timed region, as a caller with a measured or synthesised
//! profile would, so the figure is the simulator's own cost.

use railrough_dynamics::{simulate, Contact, Model, SimSettings, SpeedProfile};
use rand::{Rng, SeedableRng};

/// Seed of the random phases.
const RNG_SEED: u64 = 20_030_601;
const LENGTH_M: f64 = 67.0;
const SPEED_MPS: f64 = 20.0;
const SAMPLE_RATE_HZ: f64 = 25_600.0;
const GRID_M: f64 = 0.25e-3;

fn main() {
    divan::main();
}

/// Rail roughness tabulated on the grid: sum of `count` sinusoids.
fn profile(count: usize) -> Vec<f64> {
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
    (0..n)
        .map(|j| {
            let x = j as f64 * GRID_M;
            comps.iter().map(|&(k, a, p)| a * (k * x + p).sin()).sum()
        })
        .collect()
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn paper_case_67m_20mps(bencher: divan::Bencher) {
    let table = profile(300);
    let rail = |x: f64| {
        let s = x / GRID_M;
        let j = (s.floor() as usize).min(table.len() - 2);
        let f = s - j as f64;
        table[j] + f * (table[j + 1] - table[j])
    };
    let wheel = |_: f64| 0.0;
    let model = Model::table1();
    let settings = SimSettings::default();
    bencher.bench_local(|| {
        simulate(
            &model,
            &SpeedProfile::Constant(SPEED_MPS),
            LENGTH_M,
            SAMPLE_RATE_HZ,
            &rail,
            &wheel,
            Contact::Linear,
            &settings,
            &mut |_| {},
        )
        .expect("the paper's case runs")
    });
}
