//! The paper's simulator case: 67 m at 20 m/s, 25.6 kHz output, Table 1 parameters, linear
//! contact, a random rail profile (`common`).
//!
//! Run with `cargo bench -p railrough-dynamics --bench simulate`. The profile is tabulated
//! outside the timed region, so the figure is the simulator's own cost. Divan times wall
//! clock; on a shared machine `cargo run --release -p railrough-dynamics --example
//! sim_speed` gives CPU seconds.

mod common;

use common::{Profile, LENGTH_M, SAMPLE_RATE_HZ, SPEED_MPS};
use railrough_dynamics::{simulate, Contact, Model, SimSettings, SpeedProfile};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn paper_case_67m_20mps(bencher: divan::Bencher) {
    let profile = Profile::paper_length();
    let rail = |x: f64| profile.at(x);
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
