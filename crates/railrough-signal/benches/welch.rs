//! Welch PSD of 62 m of 25.6 kHz data at 20 m/s: 30 Hann segments of 5120 samples (4 m)
//! at 50 % overlap, the paper's setting.

use railrough_signal::{welch, Detrend, Periodogram};

const FS_HZ: f64 = 25_600.0;
const NPERSEG: usize = 5120;
const N_SEGMENTS: usize = 30;

fn main() {
    divan::main();
}

/// A deterministic broadband test signal (an LCG's output), so no RNG crate is needed.
fn signal() -> Vec<f64> {
    let n = (N_SEGMENTS + 1) * NPERSEG / 2;
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

/// Including the FFT planning and the window, as a one-off call pays.
#[divan::bench]
fn welch_62m_fresh_plan(bencher: divan::Bencher) {
    let x = signal();
    bencher.bench(|| {
        welch(
            divan::black_box(&x),
            FS_HZ,
            NPERSEG,
            NPERSEG / 2,
            Detrend::Linear,
        )
    });
}

/// With the plan and window kept in a `Periodogram`, as the pipeline runs it.
#[divan::bench]
fn welch_62m_reused_plan(bencher: divan::Bencher) {
    let x = signal();
    let mut planner = Periodogram::new();
    bencher.bench_local(|| {
        planner.welch(
            divan::black_box(&x),
            FS_HZ,
            NPERSEG,
            NPERSEG / 2,
            Detrend::Linear,
        )
    });
}
