//! Tests of the moving-element simulator: its frequency-domain response and its time-domain output.
//!
//! References used here are independent of the simulator: a dense Gaussian elimination for
//! the banded LU, the closed-form Euler-Winkler receptance for the frequency-domain beam,
//! the closed-form transfer function H(w) of the paper's Eq. (2) for the steady state, and
//! closed-form kinematics for variable speed.

use num_complex::Complex64;
use railrough_dynamics::mem::banded::{BandScalar, BandedMatrix};
use railrough_dynamics::{
    euler_winkler_receptance, simulate, wheel_receptance, Contact, DynamicsError, MemBeam, Model,
    RailModel, SimOutput, SimSettings, SpeedProfile, Track,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Seed for the random matrices and phases.
const RNG_SEED: u64 = 0x4d45_4d04;
/// Output sample rate of the paper's simulations, Hz.
const FS: f64 = 25_600.0;
/// Transient allowance before a steady-state fit, s. The slowest free mode (bogie bounce,
/// 6 Hz with about 40 % damping) has decayed by more than 1e-4 by then; fits over later
/// windows agree to 1e-4 dB.
const SETTLE_S: f64 = 0.4;
/// Length of the steady-state fit window, s (six periods at 20 Hz).
const FIT_S: f64 = 0.3;
/// Frequencies of the steady-state checks, Hz: the band edges, P2, the antiresonance at
/// 177 Hz, a mid frequency and the contact resonance (domain.md 4(c)).
const FREQS_HZ: [f64; 6] = [20.0, 63.0, 177.0, 500.0, 1335.0, 5000.0];

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// A soft ballasted track (our choice for the second track): lower foundation stiffness,
/// more damping, a heavier and stiffer rail than Table 1.
fn soft_track() -> Track {
    Track {
        model: RailModel::EulerWinkler,
        k_h: 1.35e9,
        m_r: 60.0,
        ei: 6.4e6,
        k_f: 40.0e6,
        c_f: 80.0e3,
        shear: None,
        supports: None,
    }
}

fn soft_model() -> Model {
    Model {
        vehicle: Model::table1().vehicle,
        track: soft_track(),
    }
}

// ---------------------------------------------------------------------------------------
// Dense reference
// ---------------------------------------------------------------------------------------

/// Dense Gaussian elimination with partial pivoting (first largest |.|_1 wins, as LAPACK).
/// Returns the solution and the pivot rows.
fn dense_solve<T: BandScalar>(a: &[Vec<T>], b: &[T]) -> (Vec<T>, Vec<usize>) {
    let n = b.len();
    let mut a: Vec<Vec<T>> = a.to_vec();
    let mut b = b.to_vec();
    let mut piv = vec![0; n];
    for j in 0..n {
        let mut p = j;
        for i in j + 1..n {
            if a[i][j].abs1() > a[p][j].abs1() {
                p = i;
            }
        }
        piv[j] = p;
        a.swap(j, p);
        b.swap(j, p);
        for i in j + 1..n {
            let l = a[i][j] / a[j][j];
            for k in j..n {
                let t = a[j][k];
                a[i][k] = a[i][k] - l * t;
            }
            let t = b[j];
            b[i] = b[i] - l * t;
        }
    }
    let mut x = vec![T::zero(); n];
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s = s - a[i][k] * x[k];
        }
        x[i] = s / a[i][i];
    }
    (x, piv)
}

fn max_norm<T: BandScalar>(v: &[T]) -> f64 {
    v.iter().map(|x| x.abs1()).fold(0.0, f64::max)
}

fn check_banded_against_dense<T: BandScalar>(random: &mut dyn FnMut() -> T) {
    for &n in &[1usize, 2, 5, 17, 40] {
        for &(kl, ku) in &[
            (0usize, 0usize),
            (1, 1),
            (3, 3),
            (2, 5),
            (5, 1),
            (0, 3),
            (3, 0),
        ] {
            let mut band = BandedMatrix::<T>::zeros(n, kl, ku);
            let mut dense = vec![vec![T::zero(); n]; n];
            for i in 0..n {
                for j in 0..n {
                    if band.in_band(i, j) {
                        let v = random();
                        band.set(i, j, v);
                        dense[i][j] = v;
                    }
                }
            }
            let b: Vec<T> = (0..n).map(|_| random()).collect();
            let lu = band.lu().expect("random matrices are nonsingular");
            let x = lu.solve(&b);
            let (xd, pd) = dense_solve(&dense, &b);
            // Both are partial pivoting on the same matrix, so the pivot sequence is the
            // same (ties between random reals do not occur).
            assert_eq!(
                lu.pivots(),
                &pd[..],
                "pivots differ for n={n} kl={kl} ku={ku}"
            );
            // Same operations up to rounding order, so the solutions agree to rounding
            // amplified by the condition number: at most 2e-12 relative over these
            // matrices, so 1e-9 leaves room for an unlucky condition number but not for a
            // wrong pivot or a misplaced band entry (those give O(1) differences).
            let diff: Vec<T> = x.iter().zip(&xd).map(|(&a, &b)| a - b).collect();
            assert!(
                max_norm(&diff) <= 1e-9 * max_norm(&xd),
                "n={n} kl={kl} ku={ku}: banded and dense solutions differ by {}",
                max_norm(&diff) / max_norm(&xd)
            );
            // Backward stability, independent of conditioning: the residual is at rounding
            // level relative to |A| |x| (1e-12 allows growth factors up to ~1e3).
            let mut ax = vec![T::zero(); n];
            band.mul_vec(&x, &mut ax);
            let res: Vec<T> = ax.iter().zip(&b).map(|(&a, &b)| a - b).collect();
            let anorm = dense
                .iter()
                .map(|r| r.iter().map(|v| v.abs1()).sum::<f64>())
                .fold(0.0, f64::max);
            assert!(
                max_norm(&res) <= 1e-12 * anorm * max_norm(&x),
                "n={n} kl={kl} ku={ku}: residual {}",
                max_norm(&res)
            );
        }
    }
}

#[test]
fn banded_lu_matches_dense_lu_real() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED);
    check_banded_against_dense(&mut || rng.random_range(-1.0..1.0));
}

#[test]
fn banded_lu_matches_dense_lu_complex() {
    let mut rng = ChaCha8Rng::seed_from_u64(RNG_SEED + 1);
    check_banded_against_dense(&mut || {
        Complex64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
    });
}

#[test]
fn banded_lu_pivots_when_the_diagonal_is_small() {
    // [[0, 1], [1, 1]] cannot be factorised without an interchange.
    let mut a = BandedMatrix::<f64>::zeros(2, 1, 1);
    a.set(0, 1, 1.0);
    a.set(1, 0, 1.0);
    a.set(1, 1, 1.0);
    let lu = a.lu().expect("nonsingular");
    assert_eq!(lu.pivots(), &[1, 1]);
    let x = lu.solve(&[2.0, 5.0]);
    // x = (3, 2) exactly representable; the elimination is exact here.
    assert!(
        (x[0] - 3.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15,
        "{x:?}"
    );
}

#[test]
fn banded_lu_reports_a_singular_matrix() {
    let mut a = BandedMatrix::<f64>::zeros(3, 1, 1);
    a.set(0, 0, 1.0);
    a.set(2, 2, 1.0);
    assert!(matches!(
        a.lu(),
        Err(DynamicsError::SingularMatrix { column: 1 })
    ));
}

// ---------------------------------------------------------------------------------------
// Frequency domain: the MEM beam at rest against the closed form
// ---------------------------------------------------------------------------------------

/// A long graded beam: 0.05 m at the contact growing by 5 % to 0.2 m, 30 m each side of
/// which the last 20 m are absorbing; 329 nodes.
fn long_settings() -> SimSettings {
    SimSettings {
        half_length_m: 30.0,
        absorber_length_m: 20.0,
        ..SimSettings::default()
    }
}

#[test]
fn mem_receptance_at_rest_matches_euler_winkler() {
    let freqs = [
        1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 186.6, 255.0, 500.0, 1000.0, 2000.0,
    ];
    for track in [Model::table1().track, soft_track()] {
        let beam = MemBeam::new(&track, 0.0, &long_settings()).expect("valid beam");
        assert_eq!(beam.nodes_m().len(), 329);
        for &f in &freqs {
            let w = 2.0 * PI * f;
            let mem = beam
                .point_receptance(w)
                .expect("damped beam is nonsingular");
            let exact = euler_winkler_receptance(track.m_r, track.ei, track.k_f, track.c_f, w);
            let rel = (mem / exact - 1.0).norm();
            // The requirement is 0.1 %; the mesh gives about 3e-5 (discretisation near the
            // contact at 2 kHz, absorber reflection near 250 Hz).
            assert!(
                rel < 1e-3,
                "k_f={} f={f} Hz: relative error {rel:.2e}",
                track.k_f
            );
        }
    }
}

#[test]
fn default_mesh_is_graded_symmetric_and_close_to_the_closed_form() {
    let settings = SimSettings::default();
    let nodes = settings.mesh_nodes().expect("valid settings");
    assert_eq!(nodes.len(), 149);
    let c = (nodes.len() - 1) / 2;
    assert!(nodes[c].abs() < 1e-15);
    for i in 0..c {
        // Mirror symmetry to rounding of the scaled node sums.
        assert!((nodes[c + 1 + i] + nodes[c - 1 - i]).abs() < 1e-12);
    }
    let h: Vec<f64> = nodes.windows(2).map(|w| w[1] - w[0]).collect();
    let (hmin, hmax) = h
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &x| (a.min(x), b.max(x)));
    // The half-mesh is scaled down by less than one element's worth (0.2 m in 12 m).
    assert!(hmin <= settings.contact_element_m && hmin > 0.98 * settings.contact_element_m);
    assert!(hmax <= settings.max_element_m && hmax > 0.98 * settings.max_element_m);
    assert!((nodes[nodes.len() - 1] - settings.half_length_m).abs() < 1e-12);

    let track = Model::table1().track;
    let beam = MemBeam::new(&track, 0.0, &settings).expect("valid beam");
    assert_eq!(beam.dof_count(), 294);
    let mut worst: f64 = 0.0;
    for f in [1.0, 20.0, 63.0, 177.0, 255.0, 500.0, 1335.0, 2000.0, 5000.0] {
        let w = 2.0 * PI * f;
        let mem = beam.point_receptance(w).expect("nonsingular");
        let exact = euler_winkler_receptance(track.m_r, track.ei, track.k_f, track.c_f, w);
        worst = worst.max((mem / exact - 1.0).norm());
    }
    // The short default absorber reflects most near 255 Hz (0.16 %, which moves |H| by
    // 0.014 dB); 0.5 % bounds it with margin while still catching a poor absorber.
    assert!(worst < 5e-3, "default mesh receptance error {worst:.2e}");
}

// ---------------------------------------------------------------------------------------
// Time domain helpers
// ---------------------------------------------------------------------------------------

/// Least-squares fit of sum_k (A_k cos w_k t + B_k sin w_k t) + C; returns the amplitudes.
fn multisine_fit(t: &[f64], y: &[f64], freqs: &[f64]) -> Vec<f64> {
    let m = 2 * freqs.len() + 1;
    let mut ata = vec![vec![0.0; m]; m];
    let mut aty = vec![0.0; m];
    let mut row = vec![0.0; m];
    for (&t, &y) in t.iter().zip(y) {
        for (k, &f) in freqs.iter().enumerate() {
            let p = 2.0 * PI * f * t;
            row[2 * k] = p.cos();
            row[2 * k + 1] = p.sin();
        }
        row[m - 1] = 1.0;
        for i in 0..m {
            for j in 0..m {
                ata[i][j] += row[i] * row[j];
            }
            aty[i] += row[i] * y;
        }
    }
    let (x, _) = dense_solve(&ata, &aty);
    (0..freqs.len())
        .map(|k| x[2 * k].hypot(x[2 * k + 1]))
        .collect()
}

/// Runs at constant speed over `duration_s` with a rail profile that is a sum of sines of
/// amplitude `amp` at the given time frequencies, and fits the steady-state ABA amplitudes.
fn steady_amplitudes(
    model: &Model,
    speed: f64,
    freqs: &[f64],
    amp: f64,
    settings: &SimSettings,
) -> Vec<f64> {
    let waves: Vec<f64> = freqs.iter().map(|f| 2.0 * PI * f / speed).collect();
    let rail = move |x: f64| waves.iter().map(|k| amp * (k * x).sin()).sum::<f64>();
    let out = run(
        model,
        speed,
        SETTLE_S + FIT_S,
        &rail,
        Contact::Linear,
        settings,
    );
    let i0 = (SETTLE_S * FS) as usize;
    multisine_fit(&out.time_s[i0..], &out.accel_mps2[i0..], freqs)
}

fn run(
    model: &Model,
    speed: f64,
    duration_s: f64,
    rail: &dyn Fn(f64) -> f64,
    contact: Contact,
    settings: &SimSettings,
) -> SimOutput {
    simulate(
        model,
        &SpeedProfile::Constant(speed),
        speed * duration_s,
        FS,
        rail,
        &|_| 0.0,
        contact,
        settings,
        &mut |_| {},
    )
    .expect("valid simulation")
}

// ---------------------------------------------------------------------------------------
// Steady state against H(w)
// ---------------------------------------------------------------------------------------

#[test]
fn sinusoid_steady_state_matches_transfer_function() {
    let settings = SimSettings::default();
    let amp = 1e-6;
    let mut worst: f64 = 0.0;
    let mut report = String::new();
    for (name, model) in [("table1", Model::table1()), ("soft", soft_model())] {
        for speed in [10.0, 30.0] {
            for &f in &FREQS_HZ {
                let got = steady_amplitudes(&model, speed, &[f], amp, &settings)[0];
                let want = model.transfer_function(2.0 * PI * f).norm() * amp;
                let err = db(got / want);
                worst = worst.max(err.abs());
                report += &format!("{name} v={speed} f={f}: {err:+.4} dB\n");
            }
        }
    }
    // The acceptance criterion. The error budget is the time step (bilinear warp, 0.03 dB at
    // 5 kHz), the mesh and absorber (0.015 dB) and the physical moving-load effect that the
    // stationary H leaves out (0.03 dB at 177 Hz and 30 m/s).
    assert!(worst < 0.3, "worst {worst:.4} dB\n{report}");
    println!("{report}worst {worst:.4} dB");
}

/// The trapezoidal rule maps the steady state at f onto the semi-discrete system at the
/// warped frequency tan(pi f dt) / (pi dt). With one substep the warp is large (15 % at
/// 5 kHz, 0.1 dB on |H|), so matching the warped frequency-domain solution of the same
/// mesh checks the Newmark stepping and the contact coupling far below the 0.3 dB
/// criterion.
#[test]
fn newmark_steady_state_is_the_warped_frequency_response() {
    let model = Model::table1();
    let settings = SimSettings {
        substeps: 1,
        ..SimSettings::default()
    };
    let speed = 20.0;
    let beam = MemBeam::new(&model.track, speed, &settings).expect("valid beam");
    let dt = 1.0 / FS;
    let amp = 1e-6;
    let freqs = [63.0, 1335.0, 5000.0];
    let got = steady_amplitudes(&model, speed, &freqs, amp, &settings);
    for (&f, &g) in freqs.iter().zip(&got) {
        let wa = 2.0 / dt * (PI * f * dt).tan();
        let hw = wheel_receptance(&model.vehicle, wa);
        let hr = beam.point_receptance(wa).expect("nonsingular");
        let h_warped = (-wa * wa * hw / (hw + hr + 1.0 / model.track.k_h)).norm() * amp;
        let h_exact = model.transfer_function(2.0 * PI * f).norm() * amp;
        let err = db(g / h_warped);
        println!(
            "f={f}: {err:+.6} dB from warped, {:+.4} dB from unwarped",
            db(g / h_exact)
        );
        // Agreement is at 1e-6 dB (transient left in the fit window and rounding), against
        // a warp effect of 0.1 dB at 5 kHz: 1e-4 dB would catch any inconsistency between
        // the time stepping, the contact coupling and the assembled matrices.
        assert!(
            err.abs() < 1e-4,
            "f={f}: {err:+.6} dB from the warped response (unwarped {:+.4} dB)",
            db(g / h_exact)
        );
    }
}

// ---------------------------------------------------------------------------------------
// Convergence study
// ---------------------------------------------------------------------------------------

#[test]
fn convergence_in_element_size_domain_length_and_time_step() {
    let model = Model::table1();
    let speed = 20.0;
    let amp = 1e-6;
    let base = SimSettings::default();
    let base_amp = steady_amplitudes(&model, speed, &FREQS_HZ, amp, &base);
    let variants = [
        (
            "elements halved",
            SimSettings {
                contact_element_m: base.contact_element_m / 2.0,
                max_element_m: base.max_element_m / 2.0,
                ..base.clone()
            },
            // The mesh error against the closed form is below 0.015 dB (frequency-domain
            // design study); halving the elements changes the response by 0.0002 dB.
            0.01,
        ),
        (
            "domain doubled",
            SimSettings {
                half_length_m: 2.0 * base.half_length_m,
                absorber_length_m: 2.0 * base.absorber_length_m,
                ..base.clone()
            },
            // Absorber reflection is at most 0.015 dB (near 250 Hz); doubling the domain
            // and the absorber changes these frequencies by 0.0025 dB.
            0.01,
        ),
        (
            "time step halved",
            SimSettings {
                substeps: 2 * base.substeps,
                ..base.clone()
            },
            // The bilinear warp at 5 kHz drops from 3.2 % to 0.8 %, which moves |H| by
            // 0.02 dB there (0.1 dB per 15 % of warp, measured with one substep).
            0.03,
        ),
    ];
    let mut report = String::new();
    for (name, settings, tol_db) in variants {
        let amps = steady_amplitudes(&model, speed, &FREQS_HZ, amp, &settings);
        let change = amps
            .iter()
            .zip(&base_amp)
            .map(|(a, b)| db(a / b).abs())
            .fold(0.0, f64::max);
        report += &format!("{name}: max change {change:.4} dB (tolerance {tol_db} dB)\n");
        assert!(change < tol_db, "{report}");
    }
    println!("{report}");
}

// ---------------------------------------------------------------------------------------
// Linearity
// ---------------------------------------------------------------------------------------

/// A random rail profile: 40 sinusoids from 5 mm to 2 m, amplitude `scale` each.
fn random_profile(scale: f64, seed: u64) -> impl Fn(f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let comps: Vec<(f64, f64)> = (0..40)
        .map(|i| {
            let lambda = 5e-3 * (400.0_f64).powf(i as f64 / 39.0);
            (2.0 * PI / lambda, rng.random_range(0.0..2.0 * PI))
        })
        .collect();
    move |x: f64| comps.iter().map(|&(k, p)| scale * (k * x + p).sin()).sum()
}

#[test]
fn zero_roughness_gives_zero_response() {
    let settings = SimSettings::default();
    for contact in [
        Contact::Linear,
        Contact::Hertz {
            static_load_n: 60e3,
        },
    ] {
        let out = run(&Model::table1(), 20.0, 0.2, &|_| 0.0, contact, &settings);
        // The dynamic formulation starts from exact zeros and every update is linear in
        // them (the Hertz residual is exactly 0 at zero compression change), so the
        // response is exactly zero; 1e-15 is the required bound.
        let a = out.accel_mps2.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let f = out
            .contact_force_n
            .iter()
            .map(|x| x.abs())
            .fold(0.0, f64::max);
        assert!(
            a <= 1e-15 && f <= 1e-15,
            "{contact:?}: accel {a}, force {f}"
        );
        assert_eq!(out.loss_of_contact_samples, 0);
    }
}

#[test]
fn linear_contact_doubling_roughness_doubles_aba() {
    let settings = SimSettings::default();
    let model = Model::table1();
    let one = run(
        &model,
        20.0,
        0.3,
        &random_profile(1e-6, RNG_SEED),
        Contact::Linear,
        &settings,
    );
    let two = run(
        &model,
        20.0,
        0.3,
        &random_profile(2e-6, RNG_SEED),
        Contact::Linear,
        &settings,
    );
    let peak = one.accel_mps2.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(peak > 1.0, "the profile excites the system ({peak} m/s^2)");
    for (a, b) in one.accel_mps2.iter().zip(&two.accel_mps2) {
        // Scaling by 2 is exact in binary floating point and the linear step commutes with
        // it, so the ratio is 2 to rounding; 1e-12 relative to the peak is the required bound.
        assert!((b - 2.0 * a).abs() <= 1e-12 * 2.0 * peak, "{a} vs {b}");
    }
}

// ---------------------------------------------------------------------------------------
// Hertzian contact
// ---------------------------------------------------------------------------------------

#[test]
fn hertz_contact_with_small_roughness_matches_linear() {
    let settings = SimSettings::default();
    let model = Model::table1();
    // 40 components of 0.02 um (rms about 0.13 um): compressions stay below 1 % of the
    // static compression d0 = 1.5 P0 / k_H = 67 um, where the Hertz law is linear to 0.4 %.
    let rail = random_profile(2e-8, RNG_SEED);
    let lin = run(&model, 20.0, 0.5, &rail, Contact::Linear, &settings);
    let hz = run(
        &model,
        20.0,
        0.5,
        &rail,
        Contact::Hertz {
            static_load_n: 60e3,
        },
        &settings,
    );
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let diff: Vec<f64> = lin
        .accel_mps2
        .iter()
        .zip(&hz.accel_mps2)
        .map(|(a, b)| a - b)
        .collect();
    let rel = rms(&diff) / rms(&lin.accel_mps2);
    // The acceptance criterion: the same ABA within 1 %.
    println!("relative rms difference {rel:.3e}");
    assert!(rel < 0.01, "relative rms difference {rel:.3e}");
    assert_eq!(hz.loss_of_contact_samples, 0);
}

#[test]
fn hertz_contact_with_huge_roughness_loses_contact_without_nan() {
    let settings = SimSettings::default();
    let model = Model::table1();
    let p0 = 60e3;
    // 0.5 mm at 0.2 m wavelength (100 Hz at 20 m/s) is far beyond the 67 um static
    // compression: the wheel must lift off.
    let rail = |x: f64| 0.5e-3 * (2.0 * PI * x / 0.2).sin();
    let out = run(
        &model,
        20.0,
        0.5,
        &rail,
        Contact::Hertz { static_load_n: p0 },
        &settings,
    );
    assert!(out.loss_of_contact_samples > 0);
    assert!(out
        .accel_mps2
        .iter()
        .chain(&out.contact_force_n)
        .all(|x| x.is_finite()));
    // The total force C_H d^1.5 is never tensile: the dynamic force is >= -P0 (to
    // rounding of P0).
    let min_force = out
        .contact_force_n
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(min_force >= -p0 * (1.0 + 1e-12), "{min_force}");
    let lost = out.contact_force_n.iter().filter(|&&f| f <= -p0).count();
    assert_eq!(lost, out.loss_of_contact_samples);
}

// ---------------------------------------------------------------------------------------
// Variable speed
// ---------------------------------------------------------------------------------------

fn run_profile(profile: &SpeedProfile, length_m: f64, settings: &SimSettings) -> SimOutput {
    simulate(
        &Model::table1(),
        profile,
        length_m,
        FS,
        &random_profile(1e-6, RNG_SEED),
        &|s| 0.3e-6 * (2.0 * PI * s / 0.05).sin(),
        Contact::Linear,
        settings,
        &mut |_| {},
    )
    .expect("valid simulation")
}

#[test]
fn time_table_speed_position_is_the_integral_of_speed() {
    // 15 -> 25 m/s over 2 s (5 m/s^2), then constant: x = 15 t + 2.5 t^2, then 40 + 25 (t - 2).
    let profile = SpeedProfile::TimeTable(vec![(0.0, 15.0), (2.0, 25.0)]);
    let out = run_profile(&profile, 50.0, &SimSettings::default());
    let exact = |t: f64| {
        if t <= 2.0 {
            15.0 * t + 2.5 * t * t
        } else {
            40.0 + 25.0 * (t - 2.0)
        }
    };
    for (&t, &x) in out.time_s.iter().zip(&out.position_m) {
        // Closed form against the simulator's exact piecewise-quadratic integral: only
        // rounding (1e-12 m on 50 m).
        assert!(
            (x - exact(t)).abs() < 1e-9,
            "t={t}: x={x}, exact {}",
            exact(t)
        );
    }
    let last = *out.position_m.last().expect("samples");
    assert!(last <= 50.0 && last > 50.0 - 25.0 / FS, "ends at {last}");
    assert!(out.accel_mps2.iter().all(|a| a.is_finite()));
}

#[test]
fn position_table_speed_position_is_the_integral_of_speed() {
    // v = 15 + 0.25 x for 0 <= x <= 40: dx/dt = v gives x = 60 (e^{t/4} - 1).
    let profile = SpeedProfile::PositionTable(vec![(0.0, 15.0), (40.0, 25.0)]);
    let out = run_profile(&profile, 40.0, &SimSettings::default());
    for (&t, &x) in out.time_s.iter().zip(&out.position_m) {
        let exact = 60.0 * ((t / 4.0).exp() - 1.0);
        // Closed form against expm1-based evaluation: rounding only.
        assert!((x - exact).abs() < 1e-9, "t={t}: x={x}, exact {exact}");
    }
    // Travel time ln(25/15) * 4 s.
    let t_end = 4.0 * (25.0_f64 / 15.0).ln();
    let t_last = *out.time_s.last().expect("samples");
    assert!(
        t_last <= t_end && t_last > t_end - 1.0 / FS,
        "{t_last} vs {t_end}"
    );
}

#[test]
fn refactorisation_tolerance_does_not_change_the_response() {
    // Accelerating 15 -> 25 m/s in 1 s: the default tolerance (1e-3) refactorises about
    // 500 times; tolerance 0 refactorises every step.
    let profile = SpeedProfile::TimeTable(vec![(0.0, 15.0), (1.0, 25.0)]);
    let coarse = run_profile(&profile, 20.0, &SimSettings::default());
    let exact = run_profile(
        &profile,
        20.0,
        &SimSettings {
            speed_tolerance: 0.0,
            ..SimSettings::default()
        },
    );
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let diff: Vec<f64> = coarse
        .accel_mps2
        .iter()
        .zip(&exact.accel_mps2)
        .map(|(a, b)| a - b)
        .collect();
    let rel = rms(&diff) / rms(&exact.accel_mps2);
    // The stale speed shifts the speed-dependent terms by at most 0.1 % of themselves, and
    // they are a few per cent of the rail dynamics; the measured change is 8e-7.
    println!("relative rms change {rel:.3e}");
    assert!(rel < 1e-5, "relative rms change {rel:.2e}");
}

// ---------------------------------------------------------------------------------------
// Input validation
// ---------------------------------------------------------------------------------------

fn try_run(
    profile: SpeedProfile,
    length_m: f64,
    fs: f64,
    contact: Contact,
) -> Result<SimOutput, DynamicsError> {
    simulate(
        &Model::table1(),
        &profile,
        length_m,
        fs,
        &|_| 0.0,
        &|_| 0.0,
        contact,
        &SimSettings::default(),
        &mut |_| {},
    )
}

#[test]
fn invalid_inputs_are_rejected() {
    use DynamicsError as E;
    let c = Contact::Linear;
    assert!(matches!(
        try_run(SpeedProfile::Constant(0.0), 1.0, FS, c),
        Err(E::InvalidSpeed { .. })
    ));
    assert!(matches!(
        try_run(SpeedProfile::Constant(f64::NAN), 1.0, FS, c),
        Err(E::InvalidSpeed { .. })
    ));
    assert!(matches!(
        try_run(
            SpeedProfile::TimeTable(vec![(0.0, 10.0), (1.0, -1.0)]),
            1.0,
            FS,
            c
        ),
        Err(E::InvalidSpeed { .. })
    ));
    assert!(matches!(
        try_run(SpeedProfile::TimeTable(vec![]), 1.0, FS, c),
        Err(E::EmptySpeedTable)
    ));
    assert!(matches!(
        try_run(
            SpeedProfile::PositionTable(vec![(0.0, 10.0), (0.0, 12.0)]),
            1.0,
            FS,
            c
        ),
        Err(E::UnsortedSpeedTable { index: 1, .. })
    ));
    assert!(matches!(
        try_run(SpeedProfile::Constant(20.0), -1.0, FS, c),
        Err(E::InvalidLength { .. })
    ));
    assert!(matches!(
        try_run(SpeedProfile::Constant(20.0), 1.0, 0.0, c),
        Err(E::InvalidSampleRate { .. })
    ));
    assert!(matches!(
        try_run(
            SpeedProfile::Constant(20.0),
            1.0,
            FS,
            Contact::Hertz { static_load_n: 0.0 }
        ),
        Err(E::InvalidStaticLoad { .. })
    ));
    assert!(matches!(
        try_run(SpeedProfile::Constant(1e-9), 1e3, FS, c),
        Err(E::TooManySamples { .. })
    ));
    let nan_rail = simulate(
        &Model::table1(),
        &SpeedProfile::Constant(20.0),
        1.0,
        FS,
        &|x| if x > 0.5 { f64::NAN } else { 0.0 },
        &|_| 0.0,
        c,
        &SimSettings::default(),
        &mut |_| {},
    );
    assert!(matches!(
        nan_rail,
        Err(E::NonFiniteRoughness { which: "rail", .. })
    ));
    let bad = SimSettings {
        substeps: 0,
        ..SimSettings::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(E::InvalidSetting {
            name: "substeps",
            ..
        })
    ));
}

#[test]
fn progress_runs_from_zero_to_one() {
    let mut seen = Vec::new();
    simulate(
        &Model::table1(),
        &SpeedProfile::Constant(20.0),
        1.0,
        FS,
        &|_| 0.0,
        &|_| 0.0,
        Contact::Linear,
        &SimSettings::default(),
        &mut |f| seen.push(f),
    )
    .expect("valid simulation");
    assert!(seen.len() > 10);
    assert!(seen.windows(2).all(|w| w[1] >= w[0]));
    assert!(seen[0].abs() < 1e-15 && (seen[seen.len() - 1] - 1.0).abs() < 1e-15);
}
