//! The paper-length run on the discrete track: 67 m at 20 m/s, 25.6 kHz output, the UIC60
//! Timoshenko rail of examples/discrete-uic60.toml on pads, half sleepers and ballast every
//! 0.6 m, the paper's vehicle, a 70 kN static wheel load (the sleeper-passing excitation)
//! and a random rail profile (`common`).
//!
//! Run with `cargo bench -p railrough-dynamics --bench simulate_track`. The profile is
//! tabulated outside the timed region, so the figure is the simulator's own cost. The
//! default settings and the finer 0.05 m mesh (the one the Timoshenko rail needs for 5 kHz,
//! see tests/track_simulator.rs; the default is that too) are timed, and the continuous
//! two-layer track for comparison. Divan times wall clock; on a shared machine
//! `cargo run --release -p railrough-dynamics --example sim_speed` gives CPU seconds.

mod common;

use common::{uic60, Profile, LENGTH_M, SAMPLE_RATE_HZ, SPEED_MPS, STATIC_LOAD_N};
use railrough_dynamics::{
    simulate_track, Contact, Model, RailModel, SpeedProfile, TrackSimSettings,
};

fn main() {
    divan::main();
}

fn run(bencher: divan::Bencher, model: Model, settings: TrackSimSettings) {
    let profile = Profile::paper_length();
    let rail = |x: f64| profile.at(x);
    let wheel = |_: f64| 0.0;
    bencher.bench_local(|| {
        simulate_track(
            &model,
            &SpeedProfile::Constant(SPEED_MPS),
            LENGTH_M,
            SAMPLE_RATE_HZ,
            &rail,
            &wheel,
            Contact::Linear,
            STATIC_LOAD_N,
            &settings,
            &mut |_| {},
        )
        .expect("the paper-length case runs")
    });
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn discrete_67m_20mps_default(bencher: divan::Bencher) {
    run(
        bencher,
        uic60(RailModel::Discrete),
        TrackSimSettings::default(),
    );
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn discrete_67m_20mps_element_5cm(bencher: divan::Bencher) {
    let settings = TrackSimSettings {
        element_m: 0.05,
        ..TrackSimSettings::default()
    };
    run(bencher, uic60(RailModel::Discrete), settings);
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn two_layer_67m_20mps_default(bencher: divan::Bencher) {
    run(
        bencher,
        uic60(RailModel::TwoLayer),
        TrackSimSettings::default(),
    );
}
