//! Reading a CSV recording from memory: 200 000 rows (about 7 MB) of
//! `time_s,position_m,accel_mps2` at 25.6 kHz and 20 m/s, printed as the long-recording
//! generator prints them, parsed, checked and fault-scanned (everything `railrough derive`
//! does with the file before the spectra). Throughput is reported in bytes.
//!
//! `cargo bench -p railrough-io --bench read_csv`; with `RAYON_NUM_THREADS=1` the block
//! parser runs on one core.

use railrough_io::{read_recording_from_reader, ReadOptions};

const ROWS: usize = 200_000;

fn main() {
    divan::main();
}

/// The recording's text: times to 1 ns, positions to 1 um, accelerations to 1e-5 m/s^2 (an
/// LCG's output, so no RNG crate is needed).
fn csv_text() -> Vec<u8> {
    let mut out = String::with_capacity(ROWS * 36);
    out.push_str("time_s,position_m,accel_mps2\n");
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    for i in 0..ROWS {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let a = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 8.0;
        let t = i as f64 / 25_600.0;
        out.push_str(&format!("{t:.9},{:.6},{a:.5}\n", 20.0 * t));
    }
    out.into_bytes()
}

#[divan::bench]
fn read_csv_200k_rows(bencher: divan::Bencher) {
    let text = csv_text();
    bencher
        .counter(divan::counter::BytesCount::new(text.len()))
        .bench(|| {
            let rec =
                read_recording_from_reader(divan::black_box(&text[..]), &ReadOptions::default())
                    .expect("the benchmark recording reads");
            divan::black_box(rec.len())
        });
}
