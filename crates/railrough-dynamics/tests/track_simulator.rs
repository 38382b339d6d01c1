//! Tests of the fixed-frame track simulator ([`simulate_track`]) on the discrete, two-layer
//! and Euler-Winkler tracks.
//!
//! References, each independent of the time stepping: the closed-form receptances of the
//! continuous tracks ([`euler_winkler_receptance`], [`Track::rail_receptance`]), the
//! bay-averaged transfer power [`Model::transfer_power`], a harmonic solve of the same
//! finite-element window at fixed wheel positions ([`FixedFrameTrack::rail_receptance`])
//! averaged over the bay, and the moving-element simulator [`simulate`].

use num_complex::Complex64;
use railrough_dynamics::{
    euler_winkler_receptance, simulate, simulate_track, wheel_receptance, Contact, DynamicsError,
    FixedFrameTrack, Model, RailModel, RailShear, SimOutput, SimSettings, SpeedProfile, Supports,
    Track, TrackSimSettings,
};
use std::f64::consts::PI;

/// Output sample rate of the paper's simulations, Hz.
const FS: f64 = 25_600.0;
const SPEED_MPS: f64 = 20.0;
const SPACING_M: f64 = 0.6;
/// Transient allowance before any steady-state measurement, s. The slowest free mode
/// (bogie bounce, 6 Hz at about 40 % damping) has decayed below 1e-4 by then.
const SETTLE_S: f64 = 0.4;
/// Averaging window, s: 10 whole bays at 20 m/s, and whole periods of every tone (the
/// tones are multiples of 1 / AVERAGE_S).
const AVERAGE_S: f64 = 0.3;
/// Wheel positions per bay of the harmonic reference average.
const POSITIONS_PER_BAY: usize = 24;

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// examples/discrete-uic60.toml: UIC60 on pads, half sleepers and ballast every 0.6 m.
fn uic60_supports() -> Supports {
    Supports {
        spacing: SPACING_M,
        pad_stiffness: 300.0e6,
        pad_damping: 30.0e3,
        sleeper_mass: 140.0,
        ballast_stiffness: 60.0e6,
        ballast_damping: 50.0e3,
    }
}

fn uic60_shear() -> RailShear {
    RailShear {
        kappa_ga: 2.5e8,
        rho_i: 0.24,
    }
}

fn layered(model: RailModel, shear: Option<RailShear>) -> Model {
    Model {
        vehicle: Model::table1().vehicle,
        track: Track::layered(model, 1.35e9, 60.2, 6.42e6, shear, uic60_supports()),
    }
}

fn coarse() -> TrackSimSettings {
    TrackSimSettings {
        element_m: 0.1,
        ..TrackSimSettings::default()
    }
}

/// H from a rail receptance, (m/s^2)/m (Eq. (2)).
fn transfer(model: &Model, omega: f64, h_r: Complex64) -> Complex64 {
    let hw = wheel_receptance(&model.vehicle, omega);
    -(omega * omega) * hw / (hw + h_r + 1.0 / model.track.k_h)
}

/// sqrt of the bay average of |H|^2 from the harmonic solve of the window, (m/s^2)/m.
fn own_transfer_rms(model: &Model, track: &FixedFrameTrack, omega: f64) -> f64 {
    let d = track.bay_length_m();
    let sum: f64 = (0..POSITIONS_PER_BAY)
        .map(|i| {
            let x = (i as f64 + 0.5) / POSITIONS_PER_BAY as f64 * d;
            let h_r = track.rail_receptance(omega, x).expect("non-singular");
            transfer(model, omega, h_r).norm_sqr()
        })
        .sum();
    (sum / POSITIONS_PER_BAY as f64).sqrt()
}

fn run_track(
    model: &Model,
    length_m: f64,
    rail: &dyn Fn(f64) -> f64,
    p0: f64,
    settings: &TrackSimSettings,
) -> SimOutput {
    simulate_track(
        model,
        &SpeedProfile::Constant(SPEED_MPS),
        length_m,
        FS,
        rail,
        &|_| 0.0,
        Contact::Linear,
        p0,
        settings,
        &mut |_| {},
    )
    .expect("valid simulation")
}

/// Complex amplitude of the component at `f` Hz of samples i0..i0 + n (a whole number of
/// its periods): the Fourier projection.
fn projection(t: &[f64], y: &[f64], f: f64) -> Complex64 {
    let mut acc = Complex64::new(0.0, 0.0);
    for (&t, &y) in t.iter().zip(y) {
        acc += y * Complex64::from_polar(1.0, -2.0 * PI * f * t);
    }
    2.0 * acc / t.len() as f64
}

/// Tone frequencies near `targets` on the 1 / AVERAGE_S grid, each in its own residue
/// class modulo the bay-passing frequency v / d (10 grid steps at 20 m/s), so that the
/// sidebands f + m v / d of different tones never coincide.
fn tones(targets: &[f64]) -> Vec<f64> {
    let per_bay = (SPEED_MPS / SPACING_M * AVERAGE_S).round() as i64;
    let mut used = Vec::new();
    targets
        .iter()
        .map(|&f| {
            let mut j = (f * AVERAGE_S).round() as i64;
            while used.contains(&j.rem_euclid(per_bay)) {
                j += 1;
            }
            used.push(j.rem_euclid(per_bay));
            j as f64 / AVERAGE_S
        })
        .collect()
}

/// Steady-state gains |ABA| / |roughness| ((m/s^2)/m) of a multi-tone run: for each tone
/// the root of the summed power of the tone and its sidebands f + m v / d, |m| <= 20, over
/// AVERAGE_S after SETTLE_S. For a discrete track that is the bay-averaged power of the
/// modulated tone; for a continuous one the sidebands are empty.
fn tone_gains(model: &Model, freqs: &[f64], settings: &TrackSimSettings) -> Vec<f64> {
    let amp = 1e-6;
    let waves: Vec<f64> = freqs.iter().map(|f| 2.0 * PI * f / SPEED_MPS).collect();
    let rail = move |x: f64| waves.iter().map(|k| amp * (k * x).sin()).sum::<f64>();
    let out = run_track(
        model,
        SPEED_MPS * (SETTLE_S + AVERAGE_S) + 1e-6,
        &rail,
        0.0,
        settings,
    );
    let i0 = (SETTLE_S * FS).round() as usize;
    let n = (AVERAGE_S * FS).round() as usize;
    let (t, y) = (&out.time_s[i0..i0 + n], &out.accel_mps2[i0..i0 + n]);
    let f_bay = SPEED_MPS / SPACING_M;
    freqs
        .iter()
        .map(|&f| {
            let power: f64 = (-20..=20)
                .map(|m| f + m as f64 * f_bay)
                .filter(|&g| g > 0.0 && g < 0.5 * FS)
                .map(|g| projection(t, y, g).norm_sqr())
                .sum();
            power.sqrt() / amp
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// The window in the frequency domain
// ---------------------------------------------------------------------------------------

/// The harmonic solve of the window against the closed-form receptances of the continuous
/// tracks, at several positions in the bay: this checks the elements, the assembly, the
/// two-layer sleeper field, the absorbers and the in-element flexibility together.
#[test]
fn window_receptance_matches_the_closed_forms_of_the_continuous_tracks() {
    let ew = Model::table1();
    let two_layer = layered(RailModel::TwoLayer, None);
    for settings in [coarse(), TrackSimSettings::default()] {
        let w_ew = FixedFrameTrack::new(&ew.track, &settings).expect("valid");
        let w_tl = FixedFrameTrack::new(&two_layer.track, &settings).expect("valid");
        let mut worst: f64 = 0.0;
        for f in [0.0, 20.0, 63.0, 100.0, 250.0, 630.0, 1000.0, 2000.0, 5000.0] {
            let omega = 2.0 * PI * f;
            let t = &ew.track;
            let exact_ew = euler_winkler_receptance(t.m_r, t.ei, t.k_f, t.c_f, omega);
            let exact_tl = two_layer.track.rail_receptance(omega);
            for x in [0.0, 0.013, 0.05, 0.21, 0.33] {
                let e1 = db((w_ew.rail_receptance(omega, x).expect("ok") / exact_ew).norm());
                let e2 = db((w_tl.rail_receptance(omega, x).expect("ok") / exact_tl).norm());
                worst = worst.max(e1.abs()).max(e2.abs());
            }
        }
        println!("element {} m: worst {worst:.4} dB", settings.element_m);
        // Measured 0.041 dB (0.1 m, at 5 kHz: seven elements per bending wavelength) and
        // below 0.01 dB with 0.05 m; 0.06 dB leaves room for rounding only.
        assert!(worst < 0.06, "worst {worst:.4} dB");
    }
}

// ---------------------------------------------------------------------------------------
// Steady state
// ---------------------------------------------------------------------------------------

/// Item (a) on the continuous tracks, whose transfer_power is exact: within 0.3 dB from
/// 20 Hz to 5 kHz at 20 m/s.
#[test]
fn continuous_steady_state_matches_transfer_power() {
    let freqs = tones(&[20.0, 63.0, 100.0, 250.0, 630.0, 1000.0, 2500.0, 5000.0]);
    let mut report = String::new();
    let mut worst: f64 = 0.0;
    for (name, model) in [
        ("euler-winkler", Model::table1()),
        ("two-layer", layered(RailModel::TwoLayer, None)),
    ] {
        let gains = tone_gains(&model, &freqs, &coarse());
        for (&f, &g) in freqs.iter().zip(&gains) {
            let err = db(g / model.transfer_power(2.0 * PI * f).sqrt());
            report += &format!("{name} {f:.1} Hz: {err:+.4} dB\n");
            worst = worst.max(err.abs());
        }
    }
    println!("{report}");
    // Measured at most 0.07 dB (two-layer near P2, where the moving load differs from the
    // stationary receptance); the acceptance criterion is 0.3 dB.
    assert!(worst < 0.3, "{report}");
}

/// Item (a) on the discrete Timoshenko track against the harmonic solve of the same
/// window, averaged over 24 wheel positions per bay: the time stepping, the moving contact
/// and the periodic shift against the frequency domain of the model they integrate.
///
/// The pinned-pinned resonances (about 1.07 kHz and 2.9 kHz for this rail) are left out:
/// there the response of a wheel moving at 20 m/s differs by up to 0.6 dB from the average
/// of stationary responses (a physical difference that shrinks with speed, 0.13 dB at
/// 5 m/s for the Euler rail's 1.42 kHz resonance), and the stationary response itself
/// depends on the window length by up to 2 dB within a few hertz of the peak.
#[test]
fn discrete_steady_state_matches_the_harmonic_solve_of_the_window() {
    let model = layered(RailModel::Discrete, Some(uic60_shear()));
    let settings = TrackSimSettings::default();
    let track = FixedFrameTrack::new(&model.track, &settings).expect("valid");
    let freqs = tones(&[20.0, 63.0, 250.0, 630.0, 2000.0, 4000.0, 5000.0]);
    let gains = tone_gains(&model, &freqs, &settings);
    let mut report = String::new();
    let mut worst: f64 = 0.0;
    for (&f, &g) in freqs.iter().zip(&gains) {
        let err = db(g / own_transfer_rms(&model, &track, 2.0 * PI * f));
        report += &format!("{f:.1} Hz: {err:+.4} dB\n");
        worst = worst.max(err.abs());
    }
    println!("{report}");
    // Measured at most 0.07 dB (near P2 and 250 Hz, as for the continuous tracks, and
    // 0.05 dB at 5 kHz from the time step's frequency warping).
    assert!(worst < 0.15, "{report}");
}

/// Item (a) for the discrete track against Model::transfer_power, which must be the exact
/// bay-averaged |H|^2 of the discrete track for this to pass.
#[test]
fn discrete_steady_state_matches_transfer_power() {
    let freqs = tones(&[20.0, 63.0, 100.0, 250.0, 630.0, 1000.0, 2500.0, 5000.0]);
    let mut report = String::new();
    let mut worst: f64 = 0.0;
    for shear in [None, Some(uic60_shear())] {
        let model = layered(RailModel::Discrete, shear);
        let gains = tone_gains(&model, &freqs, &TrackSimSettings::default());
        for (&f, &g) in freqs.iter().zip(&gains) {
            let err = db(g / model.transfer_power(2.0 * PI * f).sqrt());
            report += &format!("shear {}: {f:.1} Hz: {err:+.4} dB\n", shear.is_some());
            worst = worst.max(err.abs());
        }
    }
    println!("{report}");
    // The acceptance criterion.
    assert!(worst < 0.3, "{report}");
}

/// Item (b): the Euler-Winkler track in the fixed frame against the moving-element
/// simulator, the same tones at 20 m/s, within 0.1 dB.
#[test]
fn euler_winkler_matches_the_moving_element_simulator() {
    let model = Model::table1();
    let freqs = tones(&[20.0, 63.0, 177.0, 500.0, 1335.0, 5000.0]);
    let fixed = tone_gains(&model, &freqs, &TrackSimSettings::default());
    let amp = 1e-6;
    let waves: Vec<f64> = freqs.iter().map(|f| 2.0 * PI * f / SPEED_MPS).collect();
    let rail = move |x: f64| waves.iter().map(|k| amp * (k * x).sin()).sum::<f64>();
    let mem = simulate(
        &model,
        &SpeedProfile::Constant(SPEED_MPS),
        SPEED_MPS * (SETTLE_S + AVERAGE_S) + 1e-6,
        FS,
        &rail,
        &|_| 0.0,
        Contact::Linear,
        &SimSettings::default(),
        &mut |_| {},
    )
    .expect("valid");
    let i0 = (SETTLE_S * FS).round() as usize;
    let n = (AVERAGE_S * FS).round() as usize;
    let mut report = String::new();
    let mut worst: f64 = 0.0;
    for (&f, &g) in freqs.iter().zip(&fixed) {
        let m = projection(&mem.time_s[i0..i0 + n], &mem.accel_mps2[i0..i0 + n], f).norm() / amp;
        let err = db(g / m);
        report += &format!("{f:.1} Hz: {err:+.4} dB\n");
        worst = worst.max(err.abs());
    }
    println!("{report}");
    // Both reproduce H within 0.03 dB; measured difference at most 0.003 dB.
    assert!(worst < 0.1, "{report}");
}

// ---------------------------------------------------------------------------------------
// Static wheel load: sleeper passing, and no mesh passing
// ---------------------------------------------------------------------------------------

/// Equivalent roughness band level (dB re 1 um) of the ABA lines at k v / d, k in `orders`,
/// under a static load with zero roughness: line amplitude / bay-averaged |H|, as rms.
fn sleeper_passing_levels(
    model: &Model,
    p0: f64,
    settings: &TrackSimSettings,
    orders: &[usize],
) -> Vec<f64> {
    let bays = 30.0;
    let average_s = bays * SPACING_M / SPEED_MPS;
    let settle_s = 0.3;
    let out = run_track(
        model,
        SPEED_MPS * (settle_s + average_s) + 1e-6,
        &|_| 0.0,
        p0,
        settings,
    );
    let track = FixedFrameTrack::new(&model.track, settings).expect("valid");
    let i0 = (settle_s * FS).round() as usize;
    let n = (average_s * FS).round() as usize;
    orders
        .iter()
        .map(|&k| {
            let f = k as f64 * SPEED_MPS / SPACING_M;
            let a = projection(&out.time_s[i0..i0 + n], &out.accel_mps2[i0..i0 + n], f).norm();
            let h = own_transfer_rms(model, &track, 2.0 * PI * f);
            db(a / h / 2f64.sqrt() / 1e-6)
        })
        .collect()
}

/// Item (c): a 70 kN static load on the discrete track with zero roughness makes lines at
/// v / d and its harmonics; without the static load the response is exactly zero; on the
/// continuous two-layer track of the same layers the lines are absent.
#[test]
fn static_load_makes_sleeper_passing_lines_on_the_discrete_track_only() {
    let discrete = layered(RailModel::Discrete, Some(uic60_shear()));
    let settings = TrackSimSettings::default();
    let orders = [1, 2, 3];
    let levels = sleeper_passing_levels(&discrete, 70.0e3, &settings, &orders);
    println!(
        "sleeper passing, 70 kN, 20 m/s: 0.6 m {:.1} dB, 0.3 m {:.1} dB, 0.2 m {:.1} dB re 1 um",
        levels[0], levels[1], levels[2]
    );
    // Measured 17.8, 3.0 and -5.0 dB re 1 um: of the order of real roughness at these
    // wavelengths, and falling with the order. The bounds only check that the lines exist
    // and fall; their values are in the report.
    assert!(levels[0] > 10.0, "{levels:?}");
    assert!(levels[0] > levels[1] && levels[1] > levels[2], "{levels:?}");

    let unloaded = run_track(&discrete, 5.0, &|_| 0.0, 0.0, &settings);
    assert!(unloaded.accel_mps2.iter().all(|&a| a == 0.0));
    assert!(unloaded.contact_force_n.iter().all(|&f| f == 0.0));

    let two_layer = layered(RailModel::TwoLayer, Some(uic60_shear()));
    let smooth = sleeper_passing_levels(&two_layer, 70.0e3, &coarse(), &orders);
    println!("two-layer, same load: {smooth:?} dB re 1 um");
    // What a moving static load excites on a continuous track is its start transient
    // only: measured below -95 dB re 1 um.
    assert!(smooth.iter().all(|&l| l < levels[0] - 40.0), "{smooth:?}");
}

/// The mesh-passing artefact: with the in-element flexibility, the line at v / L_e (here
/// the 6th sleeper-passing harmonic, 0.1 m, with 0.1 m elements) is the track's own, the
/// same as with half the element length; without it, the static load crossing the
/// elements adds a spurious line 20 dB above.
#[test]
fn in_element_flexibility_removes_the_mesh_passing_line() {
    let model = layered(RailModel::Discrete, Some(uic60_shear()));
    let orders = [1, 6, 12];
    let fine = sleeper_passing_levels(&model, 70.0e3, &TrackSimSettings::default(), &orders);
    let with = sleeper_passing_levels(&model, 70.0e3, &coarse(), &orders);
    let without = sleeper_passing_levels(
        &model,
        70.0e3,
        &TrackSimSettings {
            element_flexibility: false,
            ..coarse()
        },
        &orders,
    );
    println!("0.6 / 0.1 / 0.05 m lines, dB re 1 um: 0.05 m mesh {fine:?}, 0.1 m mesh {with:?}, 0.1 m mesh without the flexibility {without:?}");
    // v / d is not a mesh effect: all three agree (measured within 0.05 dB).
    assert!((with[0] - fine[0]).abs() < 0.2 && (without[0] - fine[0]).abs() < 0.2);
    // At v / L_e = 200 Hz: measured -14.8 (0.1 m mesh) against -15.2 dB (0.05 m mesh)
    // with the flexibility, +5.4 dB without it.
    assert!((with[1] - fine[1]).abs() < 1.5, "{with:?} vs {fine:?}");
    assert!(without[1] > fine[1] + 15.0, "{without:?} vs {fine:?}");
    // The 0.05 m mesh's own v / L_e line (0.05 m) is far below every reported band.
    assert!(fine[2] < -15.0, "{fine:?}");
}

// ---------------------------------------------------------------------------------------
// Convergence, linearity, zero input
// ---------------------------------------------------------------------------------------

/// Item (d): the steady-state tones of the discrete Timoshenko track move little when the
/// elements are halved, the window is lengthened or the time step is halved.
#[test]
fn convergence_in_element_size_window_length_and_time_step() {
    let model = layered(RailModel::Discrete, Some(uic60_shear()));
    let freqs = tones(&[20.0, 63.0, 250.0, 630.0, 2000.0, 4000.0, 5000.0]);
    let base = TrackSimSettings::default();
    let base_gains = tone_gains(&model, &freqs, &base);
    let variants = [
        (
            "elements halved",
            TrackSimSettings {
                element_m: base.element_m / 2.0,
                ..base.clone()
            },
            // Measured 0.03 dB (at 4-5 kHz); the 0.1 m mesh is 0.4 dB off at 5 kHz.
            0.1,
        ),
        (
            "window x1.5",
            TrackSimSettings {
                half_length_m: 1.5 * base.half_length_m,
                absorber_length_m: 1.5 * base.absorber_length_m,
                ..base.clone()
            },
            // Measured 0.006 dB away from the pinned-pinned resonances.
            0.1,
        ),
        (
            "time step halved",
            TrackSimSettings {
                substeps: 2 * base.substeps,
                ..base.clone()
            },
            // The bilinear warp at 5 kHz falls from 3.2 % to 0.8 %: measured 0.04 dB.
            0.1,
        ),
    ];
    let mut report = String::new();
    for (name, settings, tol_db) in variants {
        let gains = tone_gains(&model, &freqs, &settings);
        let change = gains
            .iter()
            .zip(&base_gains)
            .map(|(a, b)| db(a / b).abs())
            .fold(0.0, f64::max);
        report += &format!("{name}: max change {change:.4} dB (tolerance {tol_db} dB)\n");
        assert!(change < tol_db, "{report}");
    }
    println!("{report}");
}

#[test]
fn zero_roughness_and_no_static_load_give_zero_response() {
    for model in [
        Model::table1(),
        layered(RailModel::TwoLayer, None),
        layered(RailModel::Discrete, Some(uic60_shear())),
    ] {
        let out = run_track(&model, 2.0, &|_| 0.0, 0.0, &coarse());
        assert!(out.accel_mps2.iter().all(|&a| a == 0.0));
        assert!(out.contact_force_n.iter().all(|&f| f == 0.0));
        assert_eq!(out.loss_of_contact_samples, 0);
    }
}

/// Linearity: doubling the roughness doubles the response, and the response to roughness
/// and static load together is the sum of the two alone.
#[test]
fn linear_contact_is_linear_in_roughness_and_static_load() {
    let model = layered(RailModel::Discrete, Some(uic60_shear()));
    let settings = coarse();
    let rail = |x: f64| 1e-6 * (2.0 * PI * x / 0.05).sin() + 3e-6 * (2.0 * PI * x / 0.37).cos();
    let rail2 = |x: f64| 2.0 * rail(x);
    let length = 4.0;
    let a = run_track(&model, length, &rail, 0.0, &settings);
    let b = run_track(&model, length, &rail2, 0.0, &settings);
    let p = run_track(&model, length, &|_| 0.0, 70.0e3, &settings);
    let ap = run_track(&model, length, &rail, 70.0e3, &settings);
    let scale = a.accel_mps2.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..a.accel_mps2.len() {
        // Rounding only: the same operations on scaled data, 1e-9 of the peak.
        assert!((b.accel_mps2[i] - 2.0 * a.accel_mps2[i]).abs() < 1e-9 * scale);
        let sum = a.accel_mps2[i] + p.accel_mps2[i];
        assert!((ap.accel_mps2[i] - sum).abs() < 1e-8 * scale, "sample {i}");
    }
}

/// Hertzian contact with a small roughness follows the linear contact under the same
/// static load (the linearisation at P0 is k_H).
#[test]
fn hertz_contact_with_small_roughness_matches_linear() {
    let model = layered(RailModel::Discrete, Some(uic60_shear()));
    let rail = |x: f64| 1e-7 * (2.0 * PI * x / 0.04).sin();
    let run = |contact| {
        simulate_track(
            &model,
            &SpeedProfile::Constant(SPEED_MPS),
            3.0,
            FS,
            &rail,
            &|_| 0.0,
            contact,
            70.0e3,
            &coarse(),
            &mut |_| {},
        )
        .expect("valid")
    };
    let lin = run(Contact::Linear);
    let hertz = run(Contact::Hertz {
        static_load_n: 70.0e3,
    });
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let diff: Vec<f64> = lin
        .accel_mps2
        .iter()
        .zip(&hertz.accel_mps2)
        .map(|(a, b)| a - b)
        .collect();
    // The dynamic force is a few kN on 70 kN, so the Hertz nonlinearity (relative
    // force change / 4 at second order) leaves about 1 %.
    assert!(
        rms(&diff) < 0.03 * rms(&lin.accel_mps2),
        "{} vs {}",
        rms(&diff),
        rms(&lin.accel_mps2)
    );
    assert_eq!(hertz.loss_of_contact_samples, 0);
}

/// Variable speed: the fixed frame needs no refactorisation; against the moving-element
/// simulator (which refactorises as the speed changes) on the Euler-Winkler track.
#[test]
fn variable_speed_euler_winkler_matches_the_moving_element_simulator() {
    let model = Model::table1();
    let profile = SpeedProfile::TimeTable(vec![(0.0, 15.0), (0.8, 25.0)]);
    let rail = |x: f64| 1e-6 * (2.0 * PI * x / 0.11).sin() + 2e-6 * (2.0 * PI * x / 0.9).sin();
    let length = 16.0;
    let fixed = simulate_track(
        &model,
        &profile,
        length,
        FS,
        &rail,
        &|_| 0.0,
        Contact::Linear,
        0.0,
        &TrackSimSettings::default(),
        &mut |_| {},
    )
    .expect("valid");
    let mem = simulate(
        &model,
        &profile,
        length,
        FS,
        &rail,
        &|_| 0.0,
        Contact::Linear,
        &SimSettings::default(),
        &mut |_| {},
    )
    .expect("valid");
    assert_eq!(fixed.position_m, mem.position_m);
    let i0 = (SETTLE_S * FS) as usize;
    let (mut num, mut den) = (0.0, 0.0);
    for (a, b) in fixed.accel_mps2[i0..].iter().zip(&mem.accel_mps2[i0..]) {
        num += (a - b) * (a - b);
        den += b * b;
    }
    let rel = (num / den).sqrt();
    println!("relative rms difference {rel:.2e}");
    // Each is within 0.03 dB (0.35 %) of H at constant speed: measured 0.06 %.
    assert!(rel < 0.01, "relative rms difference {rel:.2e}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let model = layered(RailModel::Discrete, None);
    let go = |model: &Model, p0: f64, contact: Contact, settings: &TrackSimSettings| {
        simulate_track(
            model,
            &SpeedProfile::Constant(SPEED_MPS),
            1.0,
            FS,
            &|_| 0.0,
            &|_| 0.0,
            contact,
            p0,
            settings,
            &mut |_| {},
        )
    };
    let s = coarse();
    assert!(matches!(
        go(&model, -1.0, Contact::Linear, &s),
        Err(DynamicsError::InvalidStaticLoad { .. })
    ));
    assert!(matches!(
        go(&model, f64::NAN, Contact::Linear, &s),
        Err(DynamicsError::InvalidStaticLoad { .. })
    ));
    assert!(matches!(
        go(
            &model,
            50.0e3,
            Contact::Hertz {
                static_load_n: 70.0e3
            },
            &s
        ),
        Err(DynamicsError::InvalidSetting { .. })
    ));
    for bad in [
        TrackSimSettings {
            element_m: 0.0,
            ..coarse()
        },
        TrackSimSettings {
            element_m: 1e-5,
            ..coarse()
        },
        TrackSimSettings {
            substeps: 0,
            ..coarse()
        },
        TrackSimSettings {
            absorber_length_m: 20.0,
            ..coarse()
        },
        TrackSimSettings {
            half_length_m: f64::INFINITY,
            ..coarse()
        },
    ] {
        assert!(
            matches!(
                go(&model, 0.0, Contact::Linear, &bad),
                Err(DynamicsError::InvalidSetting { .. })
            ),
            "{bad:?}"
        );
    }
    let mut no_supports = model;
    no_supports.track.supports = None;
    assert!(matches!(
        go(&no_supports, 0.0, Contact::Linear, &s),
        Err(DynamicsError::InvalidModel { .. })
    ));
    let mut soft = model;
    if let Some(sup) = soft.track.supports.as_mut() {
        sup.sleeper_mass = -1.0;
    }
    assert!(matches!(
        go(&soft, 0.0, Contact::Linear, &s),
        Err(DynamicsError::InvalidModel { .. })
    ));
    let nan_rail = simulate_track(
        &model,
        &SpeedProfile::Constant(SPEED_MPS),
        1.0,
        FS,
        &|x| if x > 0.5 { f64::NAN } else { 0.0 },
        &|_| 0.0,
        Contact::Linear,
        0.0,
        &s,
        &mut |_| {},
    );
    assert!(matches!(
        nan_rail,
        Err(DynamicsError::NonFiniteRoughness { .. })
    ));
    let t = FixedFrameTrack::new(&model.track, &s).expect("valid");
    assert!(t.rail_receptance(-1.0, 0.0).is_err());
    assert!(t.rail_receptance(1.0, f64::NAN).is_err());
}

/// The periodic shift: a wheel crossing many bays sees the same track; a run starting
/// over a support is, one bay later, identical to itself shifted (zero roughness, static
/// load: the response is periodic in the bay once the start transient has gone).
#[test]
fn response_to_a_static_load_is_periodic_in_the_bay() {
    let model = layered(RailModel::Discrete, Some(uic60_shear()));
    let out = run_track(&model, 24.0, &|_| 0.0, 70.0e3, &coarse());
    let per_bay = (SPACING_M / SPEED_MPS * FS).round() as usize; // 768 samples
    let i0 = (0.6 * FS) as usize;
    let peak = out.accel_mps2[i0..]
        .iter()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    let mut worst: f64 = 0.0;
    for i in i0..out.accel_mps2.len() - per_bay {
        worst = worst.max((out.accel_mps2[i + per_bay] - out.accel_mps2[i]).abs());
    }
    // Measured 1e-4 of the peak after 0.6 s (the transient decays as the bogie mode).
    assert!(worst < 1e-2 * peak, "{worst} vs peak {peak}");
}
