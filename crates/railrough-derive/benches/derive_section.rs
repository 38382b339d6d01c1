//! Deriving one section (30 x 4 m segments at 50 % overlap) of 25.6 kHz data at 20 m/s with
//! the Table 1 model: periodograms, the window-averaged (shape-corrected) 1/|H|^2 and the
//! interpolation onto the wavenumber grid. `warm` reuses the [`Deriver`] of earlier
//! sections, as `railrough derive` does (the |H|^2 kernel moments of the segment class are
//! then tabulated); `fresh` pays for the tabulation every time; `point_h` is the paper's
//! literal Eq. (1).
//!
//! `cargo bench -p railrough-derive --bench derive_section`

use railrough_derive::{plan_sections, DeriveSettings, Deriver, Samples};
use railrough_dynamics::Model;

const FS_HZ: f64 = 25_600.0;
const SPEED_MPS: f64 = 20.0;

fn main() {
    divan::main();
}

struct Data {
    t: Vec<f64>,
    x: Vec<f64>,
    a: Vec<f64>,
}

/// 64 m of broadband acceleration (an LCG's output) at constant speed.
fn data() -> Data {
    let n = (64.0 / SPEED_MPS * FS_HZ) as usize;
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / FS_HZ).collect();
    let x = t.iter().map(|t| SPEED_MPS * t).collect();
    let a = (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect();
    Data { t, x, a }
}

fn run(bencher: divan::Bencher, settings: DeriveSettings, fresh: bool) {
    let d = data();
    let samples = Samples {
        time_s: &d.t,
        accel_mps2: &d.a,
        position_m: &d.x,
        sample_rate_hz: FS_HZ,
    };
    let model = Model::table1();
    let plan = plan_sections(0.0, 63.9, None, &settings).expect("plan");
    let span = plan.sections[0];
    let mut deriver = Deriver::new();
    bencher.bench_local(|| {
        if fresh {
            deriver = Deriver::new();
        }
        divan::black_box(deriver.derive_section(
            &span,
            &samples,
            &[],
            &model,
            String::new(),
            &settings,
        ))
    });
}

#[divan::bench]
fn warm(bencher: divan::Bencher) {
    run(bencher, DeriveSettings::default(), false);
}

#[divan::bench]
fn fresh(bencher: divan::Bencher) {
    run(bencher, DeriveSettings::default(), true);
}

#[divan::bench]
fn point_h(bencher: divan::Bencher) {
    let settings = DeriveSettings {
        window_averaged_h: false,
        ..DeriveSettings::default()
    };
    run(bencher, settings, false);
}
