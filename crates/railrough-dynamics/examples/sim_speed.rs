//! CPU time of the simulators on the paper-length run (67 m at 20 m/s, 25.6 kHz output,
//! 3.35 s of travel) and how many times faster than real time they are, on one thread.
//!
//! ```sh
//! taskset -c 0 cargo run --release -p railrough-dynamics --example sim_speed -- [REPEATS]
//! ```
//!
//! Cases: the moving-element simulator on the paper's Table 1 track (the `simulate`
//! benchmark), and the fixed-frame simulator on the discrete UIC60 track of
//! examples/discrete-uic60.toml with a 70 kN static wheel load (`simulate_track`'s
//! `discrete_67m_20mps_default`). Each runs REPEATS times (default 5); the least and the
//! median CPU time are printed. CPU time is the thread's time on a processor
//! (/proc/thread-self/schedstat, Linux), so other work on a shared machine does not count;
//! elsewhere the wall clock is used and said so.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{uic60, Profile, LENGTH_M, SAMPLE_RATE_HZ, SPEED_MPS, STATIC_LOAD_N};
use railrough_dynamics::{
    simulate, simulate_track, Contact, Model, RailModel, SimOutput, SimSettings, SpeedProfile,
    TrackSimSettings,
};
use std::time::Instant;

/// Seconds on a processor of this thread, or None where the kernel does not say.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// Times `run` `repeats` times; returns the sorted times (s), whether they are CPU time,
/// and the last output.
fn time(repeats: usize, run: &dyn Fn() -> SimOutput) -> (Vec<f64>, bool, SimOutput) {
    let cpu = thread_cpu_s().is_some();
    let mut times = Vec::with_capacity(repeats);
    let mut out = SimOutput::default();
    for _ in 0..repeats {
        let (c0, w0) = (thread_cpu_s(), Instant::now());
        out = run();
        times.push(match (c0, thread_cpu_s()) {
            (Some(a), Some(b)) => b - a,
            _ => w0.elapsed().as_secs_f64(),
        });
    }
    times.sort_by(f64::total_cmp);
    (times, cpu, out)
}

fn main() {
    let repeats = match std::env::args().nth(1).map(|a| a.parse::<usize>()) {
        None => 5,
        Some(Ok(r)) if r > 0 => r,
        Some(_) => {
            eprintln!("usage: sim_speed [REPEATS >= 1]");
            std::process::exit(2);
        }
    };
    let profile = Profile::paper_length();
    let rail = |x: f64| profile.at(x);
    let wheel = |_: f64| 0.0;
    let speed = SpeedProfile::Constant(SPEED_MPS);
    let paper = || {
        simulate(
            &Model::table1(),
            &speed,
            LENGTH_M,
            SAMPLE_RATE_HZ,
            &rail,
            &wheel,
            Contact::Linear,
            &SimSettings::default(),
            &mut |_| {},
        )
        .expect("the paper's case runs")
    };
    let discrete_model = uic60(RailModel::Discrete);
    let discrete = || {
        simulate_track(
            &discrete_model,
            &speed,
            LENGTH_M,
            SAMPLE_RATE_HZ,
            &rail,
            &wheel,
            Contact::Linear,
            STATIC_LOAD_N,
            &TrackSimSettings::default(),
            &mut |_| {},
        )
        .expect("the discrete-track case runs")
    };
    let cases: [(&str, &dyn Fn() -> SimOutput); 2] = [
        ("moving-element, Table 1 track", &paper),
        ("fixed-frame, discrete UIC60 track, 70 kN", &discrete),
    ];
    let mut least = Vec::new();
    for (name, run) in cases {
        let (times, cpu, out) = time(repeats, run);
        let travel_s = (out.time_s.len() - 1) as f64 / SAMPLE_RATE_HZ;
        let (min, median) = (times[0], times[times.len() / 2]);
        println!(
            "{name}: {} s of travel, {} s {} least of {repeats} ({:.1}x real time), median {median:.3} s",
            travel_s,
            format_args!("{min:.3}"),
            if cpu { "CPU," } else { "wall clock," },
            travel_s / min,
        );
        least.push(min);
    }
    println!(
        "fixed-frame / moving-element time: {:.2}",
        least[1] / least[0]
    );
}
