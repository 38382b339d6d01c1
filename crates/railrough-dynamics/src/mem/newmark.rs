//! Newmark average-acceleration stepping of the moving-element beam and the 2-DoF vehicle,
//! coupled through the contact force.
//!
//! Both subsystems use the trapezoidal form of Newmark's method (beta = 1/4, gamma = 1/2):
//!
//! u' = u + dt/2 (v + v'),  v' = v + dt/2 (a + a'),  M a' + C v' + K u' = f'.
//!
//! Eliminating a with the equation of motion at the start of the step
//! (M a = f - C v - K u) leaves the increment equation
//!
//! K^ du = f' + f - 2 K u + (4/dt) M v,  K^ = K + (2/dt) C + (4/dt^2) M,  v' = (2/dt) du - v,
//!
//! so the state is (u, v) only and the acceleration, wherever it is needed, is the one that
//! satisfies the equation of motion at that instant. That is also what makes a change of
//! matrices between steps (variable speed) consistent: the next step starts from (u, v) and
//! the new matrices.
//!
//! The contact force F' at the end of the step is the only coupling. Each subsystem's
//! increment is an affine function of F' (a Schur complement on one unknown): with
//! z_b = K^_b^-1 e_c and z_v = K^_v^-1 e_w, the compression at the end of the step is
//! d' = d_p - s F' with the compliance `s = z_v[w] + z_b[c]`. The contact law then fixes F'
//! from a scalar equation, exactly as a monolithic Newmark step with the contact spring in
//! its matrix would, at the cost of one banded solve per step.

use super::banded::BandedMatrix;
use super::lanes::Stepper;
use crate::error::DynamicsError;

/// Number of band diagonals of the Hermite beam matrices (kl = ku = 3).
pub(crate) const BAND: usize = 3;

/// The Newmark coefficients for one time step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coefficients {
    /// 4/dt^2, 1/s^2.
    pub c_mass: f64,
    /// 2/dt, 1/s.
    pub c_damp: f64,
    /// 4/dt, 1/s.
    pub c_vel: f64,
}

impl Coefficients {
    pub fn new(dt_s: f64) -> Self {
        Coefficients {
            c_mass: 4.0 / (dt_s * dt_s),
            c_damp: 2.0 / dt_s,
            c_vel: 4.0 / dt_s,
        }
    }
}

/// The beam subsystem: the [`Stepper`] of the beam's matrices at one speed, with the
/// contact DOF as its only kept DOF (the separator of its two-lane solve holds it).
pub(crate) struct BeamStepper {
    contact_dof: usize,
    stepper: Stepper,
}

impl BeamStepper {
    /// A beam at rest with the matrices M, C, K (of kl = ku = BAND).
    pub fn new(
        m: &BandedMatrix<f64>,
        c: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        contact_dof: usize,
        coef: Coefficients,
    ) -> Result<Self, DynamicsError> {
        Ok(BeamStepper {
            contact_dof,
            stepper: Stepper::new(m, c, k, coef, contact_dof..contact_dof + 1)?,
        })
    }

    /// Replaces the matrices (a new speed), keeping the state.
    pub fn set_matrices(
        &mut self,
        m: &BandedMatrix<f64>,
        c: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        coef: Coefficients,
    ) -> Result<(), DynamicsError> {
        self.stepper.set_matrices(m, c, k, coef)
    }

    /// Compliance of the effective beam at the contact, K^-1 (c, c), m/N.
    pub fn contact_compliance(&self) -> f64 {
        self.stepper.compliance(self.contact_dof, self.contact_dof)
    }

    /// Displacement of the contact node, m (downward).
    pub fn contact_displacement(&self) -> f64 {
        self.stepper.displacement(self.contact_dof)
    }

    /// Solves for the increment without the end-of-step contact force; returns the predicted
    /// increment of the contact node. `force_n` is the contact force at the start of the step.
    pub fn predict(&mut self, force_n: f64) -> f64 {
        self.stepper.predict(&[(self.contact_dof, force_n)]);
        self.stepper.predicted(self.contact_dof)
    }

    /// Completes the step with the end-of-step contact force.
    pub fn finish(&mut self, force_n: f64) {
        self.stepper.finish(&[(self.contact_dof, force_n)]);
    }

    /// True if the whole beam state is finite.
    pub fn is_finite(&self) -> bool {
        self.stepper.is_finite()
    }
}

/// The 2-DoF vehicle (wheel, bogie), displacements downward, with its effective matrix.
pub(crate) struct VehicleStepper {
    m_w: f64,
    m_b: f64,
    k1: f64,
    c1: f64,
    /// Inverse of K^_v (2 x 2, row major).
    inv: [f64; 4],
    /// Displacements (wheel, bogie), m.
    pub y: [f64; 2],
    /// Velocities, m/s.
    pub ydot: [f64; 2],
    dy: [f64; 2],
}

impl VehicleStepper {
    pub fn new(m_w: f64, m_b: f64, k1: f64, c1: f64, coef: Coefficients) -> Self {
        let s1 = k1 + coef.c_damp * c1;
        let a = s1 + coef.c_mass * m_w;
        let d = s1 + coef.c_mass * m_b;
        let det = a * d - s1 * s1;
        VehicleStepper {
            m_w,
            m_b,
            k1,
            c1,
            inv: [d / det, s1 / det, s1 / det, a / det],
            y: [0.0; 2],
            ydot: [0.0; 2],
            dy: [0.0; 2],
        }
    }

    /// Compliance of the effective vehicle at the wheel, m/N.
    pub fn wheel_compliance(&self) -> f64 {
        self.inv[0]
    }

    /// Predicted wheel increment without the end-of-step contact force; `force_n` is the
    /// contact force (upward on the wheel) at the start of the step.
    pub fn predict(&mut self, force_n: f64, coef: Coefficients) -> f64 {
        let rel = self.y[0] - self.y[1];
        let r0 = -force_n - 2.0 * self.k1 * rel + coef.c_vel * self.m_w * self.ydot[0];
        let r1 = 2.0 * self.k1 * rel + coef.c_vel * self.m_b * self.ydot[1];
        self.dy = [
            self.inv[0] * r0 + self.inv[1] * r1,
            self.inv[2] * r0 + self.inv[3] * r1,
        ];
        self.dy[0]
    }

    /// Completes the step with the end-of-step contact force.
    pub fn finish(&mut self, force_n: f64, coef: Coefficients) {
        for i in 0..2 {
            let dy = self.dy[i] - force_n * self.inv[2 * i];
            self.y[i] += dy;
            self.ydot[i] = coef.c_damp * dy - self.ydot[i];
        }
    }

    /// Wheel acceleration (downward, m/s^2) from the equation of motion with contact force
    /// `force_n` (upward on the wheel).
    pub fn wheel_acceleration(&self, force_n: f64) -> f64 {
        let spring = self.k1 * (self.y[0] - self.y[1]) + self.c1 * (self.ydot[0] - self.ydot[1]);
        (-force_n - spring) / self.m_w
    }
}

/// The contact law in dynamic form: the force change from the static load, N, as a function
/// of the compression change from the static compression, m.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ContactLaw {
    Linear {
        k_h: f64,
    },
    /// F_total = C_H d^1.5 with d = d0 + compression; the dynamic force is
    /// P0 [(1 + x)^1.5 - 1] with x = compression / d0, and -P0 once x <= -1 (loss of contact).
    Hertz {
        k_h: f64,
        p0: f64,
        d0: f64,
    },
}

impl ContactLaw {
    fn force(&self, d: f64) -> f64 {
        match *self {
            ContactLaw::Linear { k_h } => k_h * d,
            ContactLaw::Hertz { p0, d0, .. } => {
                let x = d / d0;
                if x <= -1.0 {
                    -p0
                } else {
                    // expm1/ln_1p keep the small-compression force accurate to rounding
                    // instead of losing digits in (1 + x)^1.5 - 1.
                    p0 * (1.5 * x.ln_1p()).exp_m1()
                }
            }
        }
    }

    fn stiffness(&self, d: f64) -> f64 {
        match *self {
            ContactLaw::Linear { k_h } => k_h,
            ContactLaw::Hertz { k_h, d0, .. } => {
                let x = d / d0;
                if x <= -1.0 {
                    0.0
                } else {
                    k_h * (1.0 + x).sqrt()
                }
            }
        }
    }

    /// Solves F = force(d_p - s F) for the contact force; returns (F, lost contact).
    ///
    /// The residual psi(d) = d + s force(d) - d_p is increasing (s > 0, force non-decreasing)
    /// and convex where in contact, so a Newton iteration safeguarded by bisection on the
    /// bracket [-d0, d_p + s P0] converges to the unique root.
    pub fn solve(&self, d_p: f64, s: f64) -> (f64, bool) {
        match *self {
            ContactLaw::Linear { k_h } => (k_h * d_p / (1.0 + k_h * s), false),
            ContactLaw::Hertz { k_h, p0, d0 } => {
                let d_free = d_p + s * p0;
                if d_free <= -d0 {
                    return (-p0, true);
                }
                let mut lo = -d0;
                let mut hi = d_free;
                let mut d = (d_p / (1.0 + k_h * s)).clamp(lo, hi);
                for _ in 0..100 {
                    let psi = d + s * self.force(d) - d_p;
                    if psi > 0.0 {
                        hi = d;
                    } else if psi < 0.0 {
                        lo = d;
                    } else {
                        break;
                    }
                    let mut next = d - psi / (1.0 + s * self.stiffness(d));
                    if !(next > lo && next < hi) {
                        next = 0.5 * (lo + hi);
                    }
                    let step = (next - d).abs();
                    d = next;
                    if step <= 1e-15 * (d0 + d.abs()) {
                        break;
                    }
                }
                let f = self.force(d);
                (f, f <= -p0)
            }
        }
    }
}
