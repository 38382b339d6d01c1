//! Receptances, the transfer function H(w) and P2, checked against limits, the test values of
//! domain.md 4(c), an independent closed form, a finite-element beam and brute-force scans.

use num_complex::Complex64;
use proptest::prelude::*;
use railrough_dynamics::{
    euler_winkler_receptance, p2, static_track_stiffness, transfer_peaks, wheel_receptance,
    ExtremumKind, Model, P2Error,
};
use std::f64::consts::PI;

fn omega(f_hz: f64) -> f64 {
    2.0 * PI * f_hz
}

fn rel_err(got: Complex64, want: Complex64) -> f64 {
    (got - want).norm() / want.norm()
}

fn rail(model: &Model, omega: f64) -> Complex64 {
    model.track.rail_receptance(omega)
}

// ---------------------------------------------------------------------------------------
// Limits
// ---------------------------------------------------------------------------------------

#[test]
fn wheel_receptance_low_frequency_limit_is_the_whole_vehicle_mass() {
    let v = Model::table1().vehicle;
    let m = v.m_w + v.m_b;
    for f in [1e-3, 1e-2] {
        let w = omega(f);
        let want = Complex64::new(-1.0 / (m * w * w), 0.0);
        // Expanding H_w for small w gives a relative deviation m_b^2 w^2 / (M |s1|), which is
        // 1.8e-6 at 0.01 Hz for Table 1; 1e-5 leaves a factor 5 over it and still fails if a
        // mass were missing (that would be an O(1) error).
        assert!(rel_err(wheel_receptance(&v, w), want) < 1e-5, "f = {f} Hz");
    }
}

#[test]
fn wheel_receptance_high_frequency_limit_is_the_wheel_mass() {
    let v = Model::table1().vehicle;
    for f in [1e5, 1e6] {
        let w = omega(f);
        let want = Complex64::new(-1.0 / (v.m_w * w * w), 0.0);
        // The deviation is |k1 + i w c1| / (m_w w^2), dominated by the damper: 8e-5 at
        // 100 kHz and 8e-6 at 1 MHz. The bound 2 c1 / (m_w w) allows for that term only.
        let tol = 2.0 * v.c1 / (v.m_w * w);
        assert!(rel_err(wheel_receptance(&v, w), want) < tol, "f = {f} Hz");
    }
}

#[test]
fn rail_receptance_tends_to_the_static_compliance() {
    let t = Model::table1().track;
    let beta0 = (t.k_f / (4.0 * t.ei)).powf(0.25);
    let static_compliance = beta0 / (2.0 * t.k_f);
    let closed_form = (64.0 * t.ei * t.k_f.powi(3)).powf(-0.25);
    // Two algebraically equal expressions; only rounding separates them.
    assert!((static_compliance - closed_form).abs() / closed_form < 1e-14);

    let h0 = euler_winkler_receptance(t.m_r, t.ei, t.k_f, t.c_f, 0.0);
    // At w = 0 exactly the formula reduces to the static compliance up to rounding of the
    // fourth root and the cube.
    assert!(rel_err(h0, Complex64::new(closed_form, 0.0)) < 1e-14);

    let h = t.rail_receptance(omega(1e-3));
    // The leading correction is (3/4) w c'_f / k'_f = 2.0e-6 at 1 mHz; 1e-5 bounds it.
    assert!(rel_err(h, Complex64::new(closed_form, 0.0)) < 1e-5);

    // domain.md 4(a) prints beta_0 = 1.41075 1/m and K0 = 109.16 MN/m; compare within half a
    // unit of the last printed digit.
    assert!((beta0 - 1.41075).abs() < 0.5e-5);
    assert!((static_track_stiffness(&t) / 1e6 - 109.16).abs() < 0.005);
}

#[test]
fn transfer_function_tends_to_omega_squared() {
    let model = Model::table1();
    for f in [0.01, 0.1] {
        let w = omega(f);
        let h = model.transfer_function(w);
        // |H|/w^2 = |1 + (H_r + 1/k_H)/H_w|^{-1} ~ 1 + (H_r(0) + 1/k_H) M w^2 = 1 + 1.6e-5 w^2,
        // i.e. 6.3e-6 at 0.1 Hz; 2e-5 covers it with margin.
        assert!((h.norm() / (w * w) - 1.0).abs() < 2e-5, "f = {f} Hz");
        // The sign convention is upward acceleration per closing roughness: H -> -w^2.
        assert!(h.re < 0.0);
    }
}

// ---------------------------------------------------------------------------------------
// domain.md 4(c) test values
// ---------------------------------------------------------------------------------------

/// (f Hz, H_w, H_r, H, 20 lg |H|) as printed in domain.md 4(c) for Table 1.
#[allow(clippy::type_complexity)]
const TABLE_4C: [(f64, (f64, f64), (f64, f64), (f64, f64), f64); 13] = [
    (
        2.0,
        (-3.687863e-06, -7.591538e-08),
        (9.161301e-09, -3.678404e-11),
        (-1.583386e+02, 1.035442e-02),
        43.992,
    ),
    (
        5.0,
        (-4.268369e-07, -1.889006e-07),
        (9.164540e-09, -9.204610e-11),
        (-1.006330e+03, 8.997803e+00),
        60.055,
    ),
    (
        10.0,
        (-1.671420e-07, -2.068563e-07),
        (9.176122e-09, -1.847083e-10),
        (-4.036683e+03, 1.216285e+02),
        72.124,
    ),
    (
        20.0,
        (-9.054185e-08, -4.248939e-08),
        (9.222653e-09, -3.744046e-10),
        (-1.728286e+04, 8.667760e+02),
        84.763,
    ),
    (
        50.0,
        (-1.658375e-08, -2.713068e-09),
        (9.557181e-09, -1.030302e-09),
        (-2.109445e+05, 8.302388e+04),
        107.109,
    ),
    (
        62.0,
        (-1.085703e-08, -1.418740e-09),
        (9.778737e-09, -1.361154e-09),
        (-1.472468e+05, 5.748081e+05),
        115.466,
    ),
    (
        63.66,
        (-1.030456e-08, -1.310227e-09),
        (9.813587e-09, -1.411604e-09),
        (-2.125374e+04, 6.076556e+05),
        115.678,
    ),
    (
        100.0,
        (-4.203610e-09, -3.368335e-10),
        (1.083271e-08, -2.990686e-09),
        (1.802792e+05, 9.944028e+04),
        106.273,
    ),
    (
        200.0,
        (-1.054311e-09, -4.202234e-11),
        (2.685793e-09, -1.398122e-08),
        (1.492469e+04, 1.161996e+05),
        101.375,
    ),
    (
        500.0,
        (-1.688401e-10, -2.687918e-12),
        (-1.345249e-09, -1.862958e-09),
        (-3.280920e+05, 7.571940e+05),
        118.331,
    ),
    (
        1000.0,
        (-4.221538e-11, -3.359626e-13),
        (-4.944936e-10, -5.716150e-10),
        (9.015498e+05, 2.592270e+06),
        128.769,
    ),
    (
        2000.0,
        (-1.055418e-11, -4.199447e-14),
        (-1.790432e-10, -1.921281e-10),
        (2.692455e+06, 9.508249e+05),
        129.113,
    ),
    (
        5000.0,
        (-1.688684e-12, -2.687631e-15),
        (-4.609418e-11, -4.740330e-11),
        (2.393680e+06, 1.675821e+05),
        127.603,
    ),
];

#[test]
fn domain_4c_test_values() {
    let model = Model::table1();
    for &(f, hw, hr, h, db) in &TABLE_4C {
        let w = omega(f);
        // Each component is printed with 7 significant digits, so it carries a rounding error
        // of at most 0.5e-6 of itself, hence at most 0.5e-6 |z| on the complex value; 1e-6
        // relative to the magnitude is the required bound and holds with that margin.
        let cases = [
            ("H_w", wheel_receptance(&model.vehicle, w), hw),
            ("H_r", rail(&model, w), hr),
            ("H", model.transfer_function(w), h),
        ];
        for (name, got, (re, im)) in cases {
            let want = Complex64::new(re, im);
            let e = rel_err(got, want);
            assert!(
                e < 1e-6,
                "{name} at {f} Hz: got {got:e}, table {want:e}, rel {e:e}"
            );
        }
        // Levels are printed to 0.001 dB: half a unit is 0.0005 dB.
        let level = 20.0 * model.transfer_function(w).norm().log10();
        assert!(
            (level - db).abs() < 0.0005 + 1e-9,
            "20lg|H| at {f} Hz: {level}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Hetenyi and Thompson forms (domain.md 4(a))
// ---------------------------------------------------------------------------------------

/// Thompson's form: H_r = -(1+i)/(4 EI k^3), k = [(m' w^2 - k'_f - i w c'_f)/EI]^{1/4},
/// principal root.
fn thompson_receptance(m_r: f64, ei: f64, k_f: f64, c_f: f64, w: f64) -> Complex64 {
    let k = (Complex64::new(m_r * w * w - k_f, -w * c_f) / ei).powf(0.25);
    -Complex64::new(1.0, 1.0) / (4.0 * ei * k * k * k)
}

#[test]
fn hetenyi_and_thompson_forms_agree() {
    let t = Model::table1().track;
    for i in 0..=80 {
        // 1 Hz to 10 kHz, 20 points per decade, across the cut-on at 186.6 Hz.
        let f = 10f64.powf(i as f64 / 20.0);
        let w = omega(f);
        let a = euler_winkler_receptance(t.m_r, t.ei, t.k_f, t.c_f, w);
        let b = thompson_receptance(t.m_r, t.ei, t.k_f, t.c_f, w);
        // The two forms differ only by the order of complex roots and products: a few ulps
        // of each; 1e-13 relative leaves room for the fourth root's conditioning.
        assert!(rel_err(a, b) < 1e-13, "f = {f} Hz: {a:e} vs {b:e}");
    }
}

// ---------------------------------------------------------------------------------------
// Finite-element rail: an independent numerical receptance
// ---------------------------------------------------------------------------------------

type M2 = [[Complex64; 2]; 2];

fn inv2(a: &M2) -> M2 {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ]
}

fn mul2(a: &M2, b: &M2) -> M2 {
    let mut c = [[Complex64::new(0.0, 0.0); 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}

/// Drive-point receptance (m/N) of a finite Euler-Bernoulli beam of length `2 * half_m` on
/// a viscoelastic Winkler foundation, free at both ends, driven by a unit harmonic force at
/// its centre, discretised by Hermite cubic elements of length about `h_m`.
///
/// Element dynamic stiffness: D = K_e + (k'_f + i w c'_f - w^2 m') M_e with the standard
/// bending stiffness K_e and consistent mass pattern M_e (the foundation and the damping
/// have the same distribution as the mass). The global matrix (K - w^2 M + i w C) is block
/// tridiagonal in 2x2 node blocks (w, theta); the solve eliminates it block by block from
/// the free end to the driven node (block Gaussian elimination of the banded system). Every
/// Schur complement is the dynamic stiffness of a damped beam segment, whose imaginary part
/// w C is positive definite, so no pivot block can be singular and no pivoting is needed.
/// The other half is the mirror image (theta changes sign).
fn fe_receptance(
    m_r: f64,
    ei: f64,
    k_f: f64,
    c_f: f64,
    w: f64,
    half_m: f64,
    h_m: f64,
) -> Complex64 {
    let n = (half_m / h_m).round() as usize;
    let l = half_m / n as f64;
    let k = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
    ];
    let m = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
    ];
    let s = Complex64::new(k_f - w * w * m_r, w * c_f);
    let d = |i: usize, j: usize| ei / l.powi(3) * k[i][j] + s * (l / 420.0) * m[i][j];
    let a: M2 = [[d(0, 0), d(0, 1)], [d(1, 0), d(1, 1)]];
    let b: M2 = [[d(0, 2), d(0, 3)], [d(1, 2), d(1, 3)]];
    let bt: M2 = [[b[0][0], b[1][0]], [b[0][1], b[1][1]]];
    let c: M2 = [[d(2, 2), d(2, 3)], [d(3, 2), d(3, 3)]];

    // z: condensed dynamic stiffness at the current node of the part of the beam to its
    // left (nothing to the left of the free end).
    let zero = Complex64::new(0.0, 0.0);
    let mut z: M2 = [[zero; 2]; 2];
    for _ in 0..n {
        let pivot = [
            [a[0][0] + z[0][0], a[0][1] + z[0][1]],
            [a[1][0] + z[1][0], a[1][1] + z[1][1]],
        ];
        let schur = mul2(&bt, &mul2(&inv2(&pivot), &b));
        for i in 0..2 {
            for j in 0..2 {
                z[i][j] = c[i][j] - schur[i][j];
            }
        }
    }
    // The right half mirrored: the same condensed stiffness with the w-theta coupling
    // negated, so at the driven node the couplings cancel and the two halves' direct terms
    // add. A unit force (no moment) then gives w = 1 / (2 z_ww).
    1.0 / (2.0 * z[0][0])
}

#[test]
fn rail_receptance_matches_a_finite_element_beam() {
    let t = Model::table1().track;
    // Length: the slowest-decaying free wave is the propagating bending wave at the highest
    // frequency. At 2 kHz its wavenumber is 6.5 rad/m with imaginary part 1.2 % of that, so
    // it decays by 1/e in about 13 m; a 120 m half-length makes the end reflection return
    // attenuated by e^{-240/13} ~ 1e-8, so the free ends do not matter and no absorbing
    // layer is needed (60 m would already give 1.4e-4 at 2 kHz). Below the 186.6 Hz cut-on
    // the waves are evanescent and decay within metres.
    //
    // Element size: at 2 kHz the bending wavelength is 0.96 m; 5 cm elements (19 per
    // wavelength) give a Hermite discretisation error of about 1.2e-5 there (it falls as
    // h^4: 7e-7 at 2.5 cm), far below the 0.1 % criterion.
    let half_m = 120.0;
    let h_m = 0.05;
    for f in [1.0, 10.0, 62.0, 186.6, 300.0, 1000.0, 2000.0] {
        let w = omega(f);
        let fe = fe_receptance(t.m_r, t.ei, t.k_f, t.c_f, w, half_m, h_m);
        let exact = euler_winkler_receptance(t.m_r, t.ei, t.k_f, t.c_f, w);
        let e = rel_err(exact, fe);
        // The acceptance criterion; the measured error is 1e-7 to 1.2e-5.
        assert!(
            e < 1e-3,
            "f = {f} Hz: closed form {exact:e}, FE {fe:e}, rel {e:e}"
        );
    }
}

#[test]
fn finite_element_beam_is_converged_in_element_size() {
    // Guards the FE reference itself: halving the element size must move the result by
    // much less than the 0.1 % used above (the h^4 convergence predicts 1.1e-5 at 2 kHz).
    let t = Model::table1().track;
    let w = omega(2000.0);
    let coarse = fe_receptance(t.m_r, t.ei, t.k_f, t.c_f, w, 120.0, 0.05);
    let fine = fe_receptance(t.m_r, t.ei, t.k_f, t.c_f, w, 120.0, 0.025);
    assert!(rel_err(coarse, fine) < 1e-4);
}

// ---------------------------------------------------------------------------------------
// P2 (domain.md section 8)
// ---------------------------------------------------------------------------------------

#[test]
fn p2_of_table1() {
    let p = p2(&Model::table1()).unwrap();
    // domain.md 8 prints 61.85 Hz and 63.66 Hz. The requirement is 0.05 Hz; the check is
    // half a unit of the last printed digit, 0.005 Hz, since the search is exact to 1e-6 Hz.
    assert!((p.displacement_peak_hz - 61.85).abs() < 0.005, "{p:?}");
    assert!((p.accel_peak_hz - 63.66).abs() < 0.005, "{p:?}");
    // Peak values printed as 3.911 and 6.080e5: half a unit of the last digit.
    assert!((p.displacement_peak_value - 3.911).abs() < 0.0005, "{p:?}");
    assert!((p.accel_peak_value - 6.080e5).abs() < 0.0005e5, "{p:?}");
    // "0.323 m at 20 m/s" (domain.md 8) and the paper's 0.32 m.
    assert!((p.wavelength_m(20.0) - 0.323).abs() < 0.0005);
}

#[test]
fn p2_shifts_with_foundation_stiffness_and_wheel_mass() {
    let base = Model::table1();
    let c_f = base.track.c_f;
    let mut heavy_wheel = base;
    heavy_wheel.vehicle.m_w *= 1.2;
    let cases = [
        (
            "k'_f x 0.8",
            base.with_foundation(0.8 * base.track.k_f, c_f),
            58.94,
        ),
        (
            "k'_f x 1.2",
            base.with_foundation(1.2 * base.track.k_f, c_f),
            67.80,
        ),
        ("m_w x 1.2", heavy_wheel, 58.41),
    ];
    for (name, model, want_hz) in cases {
        let p = p2(&model).unwrap();
        // Printed to 0.01 Hz in domain.md 8: half a unit is 0.005 Hz (the requirement is 0.05).
        assert!((p.accel_peak_hz - want_hz).abs() < 0.005, "{name}: {p:?}");
    }
}

/// Slow, obvious reference: the argmax of `g` on a uniform 1 mHz grid.
fn brute_argmax(g: impl Fn(f64) -> f64, f_lo: f64, f_hi: f64) -> f64 {
    let step = 1e-3;
    let n = ((f_hi - f_lo) / step) as usize;
    let mut best = (f_lo, g(f_lo));
    for i in 1..=n {
        let f = f_lo + i as f64 * step;
        let v = g(f);
        if v > best.1 {
            best = (f, v);
        }
    }
    best.0
}

#[test]
fn p2_matches_a_brute_force_scan_for_varied_tracks_and_vehicles() {
    let t1 = Model::table1();
    let mut light = t1.with_foundation(t1.track.k_f, 10e3);
    light.vehicle.c1 = 2e3;
    let mut heavy = t1;
    heavy.vehicle.m_w = 1500.0;
    let mut soft_contact = t1;
    soft_contact.track.k_h = 0.5e9;
    let models = [
        ("Table 1", t1),
        (
            "soft track",
            t1.with_foundation(0.3 * t1.track.k_f, t1.track.c_f),
        ),
        ("stiff track", t1.with_foundation(5.0 * t1.track.k_f, 100e3)),
        ("slab track", t1.with_foundation(20.0 * t1.track.k_f, 200e3)),
        ("lightly damped", light),
        ("heavy wheel", heavy),
        ("soft contact", soft_contact),
    ];

    for (name, model) in models {
        let p = p2(&model).unwrap();
        // 15 Hz to 400 Hz holds P2 (38 Hz to 157 Hz here) and, for these models, neither the
        // bogie modes (below 10 Hz) nor the weak displacement maximum near the rail cut-on
        // (above 400 Hz), so the global maximum of the displacement transfer there is P2.
        let disp = |f: f64| model.displacement_transfer(omega(f)).norm();
        let accel = |f: f64| model.transfer_function(omega(f)).norm();
        let fd = brute_argmax(disp, 15.0, 400.0);
        // |H| keeps rising towards the contact resonance (above 700 Hz) and can exceed its
        // P2 value below 400 Hz (it does for the soft track), so its P2 maximum is taken
        // between the displacement peak and twice its frequency; the antiresonance that
        // separates the two maxima lies above that for every model here.
        let fa = brute_argmax(accel, fd, 2.0 * fd);
        // The grid step is 1 mHz, so its argmax is within 0.5 mHz of the true peak; 1 mHz
        // allows for that and for the refined value's 1e-6 Hz.
        assert!(
            (p.displacement_peak_hz - fd).abs() < 1e-3,
            "{name}: {p:?} vs {fd}"
        );
        assert!((p.accel_peak_hz - fa).abs() < 1e-3, "{name}: {p:?} vs {fa}");
        assert!(p.accel_peak_hz > p.displacement_peak_hz, "{name}");
    }
}

#[test]
fn transfer_features_of_table1() {
    let peaks = transfer_peaks(&Model::table1(), 5.0, 8000.0).unwrap();
    let summary: Vec<_> = peaks.iter().map(|e| (e.kind, e.f_hz, e.value)).collect();
    assert_eq!(peaks.len(), 3, "{summary:?}");
    let [p2_max, anti, contact] = [peaks[0], peaks[1], peaks[2]];
    assert_eq!(p2_max.kind, ExtremumKind::Maximum);
    assert_eq!(anti.kind, ExtremumKind::Minimum);
    assert_eq!(contact.kind, ExtremumKind::Maximum);
    // domain.md 4(c) prints 63.664 Hz, but the maximum is at 63.66299 Hz (which rounds to
    // 63.663; scipy's Brent agrees), so the print is one unit off in its last digit: allow
    // 1.5 units (0.0015 Hz).
    assert!((p2_max.f_hz - 63.664).abs() < 0.0015, "{summary:?}");
    // 177.55 Hz printed to 0.01 Hz: half a unit.
    assert!((anti.f_hz - 177.55).abs() < 0.005, "{summary:?}");
    // 1335.3 Hz is printed truncated (the maximum is at 1335.36 Hz): allow one unit, 0.1 Hz.
    assert!((contact.f_hz - 1335.3).abs() < 0.1, "{summary:?}");
    // Values printed with 4 significant digits: half a unit of the last one.
    assert!((p2_max.value - 6.080e5).abs() < 0.0005e5, "{summary:?}");
    assert!((anti.value - 1.073e5).abs() < 0.0005e5, "{summary:?}");
    assert!((contact.value - 3.124e6).abs() < 0.0005e6, "{summary:?}");
}

#[test]
fn p2_rejects_invalid_parameters() {
    let mut m = Model::table1();
    m.vehicle.m_w = -600.0;
    assert!(matches!(
        p2(&m),
        Err(P2Error::InvalidParameter { name: "m_w", .. })
    ));
    let mut m = Model::table1();
    m.track.c_f = f64::NAN;
    assert!(matches!(
        p2(&m),
        Err(P2Error::InvalidParameter { name: "c_f", .. })
    ));
    assert!(matches!(
        transfer_peaks(&Model::table1(), 10.0, 5.0),
        Err(P2Error::InvalidRange { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Passivity
// ---------------------------------------------------------------------------------------

proptest! {
    /// With e^{+iwt}, the mean power a harmonic force puts into a passive body is
    /// -w |F|^2 Im(H) / 2, so a damped body must have Im(H) <= 0. Parameters are drawn
    /// log-uniformly over wide ranges around Table 1.
    #[test]
    fn receptances_are_finite_and_passive(
        lg_mw in 1.0f64..4.0, lg_mb in 1.5f64..5.0, lg_k1 in 4.0f64..8.0, lg_c1 in 1.0f64..6.0,
        lg_mr in 0.5f64..3.0, lg_ei in 4.0f64..9.0, lg_kf in 5.0f64..10.0, lg_cf in 2.0f64..6.0,
        lg_f in -1.0f64..4.5,
    ) {
        let mut model = Model::table1();
        model.vehicle.m_w = 10f64.powf(lg_mw);
        model.vehicle.m_b = 10f64.powf(lg_mb);
        model.vehicle.k1 = 10f64.powf(lg_k1);
        model.vehicle.c1 = 10f64.powf(lg_c1);
        model.track.m_r = 10f64.powf(lg_mr);
        model.track.ei = 10f64.powf(lg_ei);
        model.track.k_f = 10f64.powf(lg_kf);
        model.track.c_f = 10f64.powf(lg_cf);
        let w = omega(10f64.powf(lg_f));
        let hw = wheel_receptance(&model.vehicle, w);
        let hr = model.track.rail_receptance(w);
        prop_assert!(hw.re.is_finite() && hw.im.is_finite());
        prop_assert!(hr.re.is_finite() && hr.im.is_finite());
        prop_assert!(hr.im <= 0.0, "Im H_r = {}", hr.im);
        prop_assert!(hw.im <= 0.0, "Im H_w = {}", hw.im);
        let h = model.transfer_function(w);
        prop_assert!(h.re.is_finite() && h.im.is_finite());
    }
}
