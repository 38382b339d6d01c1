//! Writes a long synthetic recording for the memory and throughput checks (see
//! reference/bench/README.md): `time_s,position_m,accel_mps2` at a constant speed, the
//! acceleration a seeded, low-pass filtered Gaussian noise plus a 60 Hz tone (a P2-like
//! resonance), with optional faults of every kind.
//!
//! ```text
//! cargo run --release -p railrough-cli --example gen_long_recording -- OUT.csv \
//!     [--minutes 10] [--rate 25600] [--speed 20] [--seed 1] [--faults]
//! ```
//!
//! 10 minutes at 25.6 kHz are 15.4 M rows (about 0.6 GB), an hour 92 M rows (about 3.6 GB).
//! Numbers are written in fixed point with integer arithmetic (time to 1 ns, position to
//! 1 um, acceleration to 1e-5 m/s^2) so that an hour takes under a minute to write.
//!
//! With `--faults`, every simulated minute holds a 25-sample dropout, 40 NaN samples and a
//! 200-sample clipped run; 5 min 15 s in (or the middle of a shorter recording) a 0.5 s stop
//! and a 0.2 s reversing run of 5 cm.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::process::ExitCode;

struct Options {
    out: String,
    minutes: f64,
    rate: f64,
    speed: f64,
    seed: u64,
    faults: bool,
}

fn parse() -> Result<Options, String> {
    let mut args = std::env::args().skip(1);
    let mut o = Options {
        out: String::new(),
        minutes: 10.0,
        rate: 25_600.0,
        speed: 20.0,
        seed: 1,
        faults: false,
    };
    while let Some(a) = args.next() {
        let mut value = |name: &str| -> Result<f64, String> {
            args.next()
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| format!("{name} needs a number > 0"))
        };
        match a.as_str() {
            "--minutes" => o.minutes = value("--minutes")?,
            "--rate" => o.rate = value("--rate")?,
            "--speed" => o.speed = value("--speed")?,
            "--seed" => o.seed = value("--seed")? as u64,
            "--faults" => o.faults = true,
            _ if o.out.is_empty() && !a.starts_with("--") => o.out = a,
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    if o.out.is_empty() {
        return Err("usage: gen_long_recording OUT.csv [--minutes M] [--rate HZ] [--speed M/S] [--seed N] [--faults]".into());
    }
    Ok(o)
}

/// xorshift64*: fast, seeded, good enough for test noise.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Approximately standard normal: the sum of four uniforms, rescaled (variance 4/12).
    fn gauss(&mut self) -> f64 {
        let s: f64 = (0..4).map(|_| self.next_f64()).sum();
        (s - 2.0) * 3f64.sqrt()
    }
}

/// Appends `v` with `decimals` digits after the point, rounded, by integer arithmetic.
fn push_fixed(buf: &mut Vec<u8>, v: f64, decimals: u32) {
    let scale = 10i64.pow(decimals);
    let q = (v * scale as f64).round() as i64;
    if q < 0 {
        buf.push(b'-');
    }
    let q = q.unsigned_abs();
    let scale = scale as u64;
    push_uint(buf, q / scale);
    buf.push(b'.');
    let frac = q % scale;
    let mut digits = [b'0'; 20];
    let mut f = frac;
    for i in (0..decimals as usize).rev() {
        digits[i] = b'0' + (f % 10) as u8;
        f /= 10;
    }
    buf.extend_from_slice(&digits[..decimals as usize]);
}

fn push_uint(buf: &mut Vec<u8>, mut v: u64) {
    let mut digits = [0u8; 20];
    let mut n = 0;
    loop {
        digits[n] = b'0' + (v % 10) as u8;
        v /= 10;
        n += 1;
        if v == 0 {
            break;
        }
    }
    buf.extend(digits[..n].iter().rev());
}

fn run(o: &Options) -> std::io::Result<u64> {
    let n = (o.minutes * 60.0 * o.rate).round() as u64;
    let mut w = BufWriter::with_capacity(1 << 20, File::create(&o.out)?);
    w.write_all(b"time_s,position_m,accel_mps2\n")?;
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ o.seed.wrapping_mul(0xD1B5_4A32_D192_ED03));
    let dt = 1.0 / o.rate;
    let per_minute = (60.0 * o.rate) as u64;
    let special = if n > 6 * per_minute {
        5 * per_minute + per_minute / 4
    } else {
        n / 2
    };
    let stop_len = (0.5 * o.rate) as u64;
    let rev_len = (0.2 * o.rate) as u64;
    // One-pole low-pass at about 2 kHz on white noise: broadband ABA-like noise.
    let alpha = (-2.0 * std::f64::consts::PI * 2000.0 * dt).exp();
    let mut filtered = 0.0;
    let mut x = 0.0f64;
    let mut skipped = 0u64;
    let mut buf = Vec::with_capacity(1 << 16);
    for i in 0..n {
        let in_minute = i % per_minute;
        let mut speed = o.speed;
        if o.faults && (special..special + stop_len).contains(&i) {
            speed = 0.0;
        }
        if i > 0 {
            x += speed * dt;
        }
        if o.faults && in_minute == per_minute / 3 && i > 0 {
            // A dropout: 25 samples never recorded.
            skipped += 25;
            x += 25.0 * speed * dt;
        }
        let t = (i + skipped) as f64 * dt;
        filtered = alpha * filtered + (1.0 - alpha) * rng.gauss();
        let mut a = 40.0 * filtered + 2.0 * (2.0 * std::f64::consts::PI * 60.0 * t).sin();
        let mut pos = x;
        if o.faults {
            let r = special + stop_len + per_minute / 10;
            if (r..r + rev_len).contains(&i) {
                pos = x - 0.05;
            }
        }
        buf.clear();
        push_fixed(&mut buf, t, 9);
        buf.push(b',');
        push_fixed(&mut buf, pos, 6);
        buf.push(b',');
        if o.faults && (per_minute / 2..per_minute / 2 + 40).contains(&in_minute) {
            buf.extend_from_slice(b"NaN");
        } else {
            if o.faults && (2 * per_minute / 3..2 * per_minute / 3 + 200).contains(&in_minute) {
                a = 49.05;
            }
            push_fixed(&mut buf, a, 5);
        }
        buf.push(b'\n');
        w.write_all(&buf)?;
    }
    w.flush()?;
    Ok(n)
}

fn main() -> ExitCode {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&o) {
        Ok(n) => {
            eprintln!("wrote {n} rows to {}", o.out);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", o.out);
            ExitCode::FAILURE
        }
    }
}
