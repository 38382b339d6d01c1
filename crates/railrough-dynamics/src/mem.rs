//! The moving-element vehicle-track simulator (Koh et al. 2003; the paper's Section 3).
//!
//! The rail is an Euler-Bernoulli beam on a continuous viscoelastic foundation, discretised
//! with Hermite cubic elements in the frame that moves with the wheel, r = x - v t. The
//! wheel-rail contact is the fixed node r = 0, so the load never moves through the mesh and
//! the matrices are constant while the speed is (domain.md 5.1-5.3):
//!
//! - M_e = m' int N^T N,
//! - C_e = (c'_f + c_a) int N^T N - 2 m' v int N^T N_r,
//! - K_e = EI int N_rr^T N_rr + k'_f int N^T N - m' v^2 int N_r^T N_r - c'_f v int N^T N_r.
//!
//! The mesh is graded: elements of [`SimSettings::contact_element_m`] at the contact grow
//! geometrically to [`SimSettings::max_element_m`]. Both ends are fixed (w = theta = 0), and
//! an absorbing zone of extra damping c_a(r) = c_max ((|r| - r_a)/L_a)^2 in front of each end
//! (attached to the moving frame, so it does not touch the static deflection) absorbs the
//! waves before they reach the ends. The defaults were chosen with the frequency-domain solve
//! [`MemBeam::point_receptance`] against the closed-form moving-load receptance and are
//! checked by the convergence test in `tests/simulator.rs`.
//!
//! The 2-DoF vehicle of the paper's Fig. 1(a) sits on the contact node through the contact
//! spring (domain.md 5.4). The combined roughness is
//! delta(t) = rail(x(t)) + wheel(s(t)), with s = x (rolling without slip), positive where it
//! closes the gap. Time stepping is Newmark's average acceleration (beta = 1/4, gamma = 1/2)
//! with the effective matrix factorised once per speed, in two lanes that meet at the
//! contact DOF (`lanes`, checked against the pivoted banded LU of [`banded`]); see
//! [`newmark`] for the formulation.
//!
//! # Dynamic formulation
//! All displacements and forces are changes from the static equilibrium under the static
//! wheel load, so with linear contact the static load does not enter at all and zero
//! roughness gives exactly zero response. The static deflection's own dependence on speed,
//! of relative order (v / v_crit)^2, is neglected under variable speed.
//!
//! # Output sampling
//! The internal step is 1 / ([`SimSettings::substeps`] x the output rate); the output is the
//! state at the output instants, without averaging or filtering. Averaging over a sample
//! period would be a boxcar filter (-0.6 dB at 5 kHz for 25.6 kHz output), whereas point
//! sampling is exact for content below the Nyquist frequency. Content above it can only come
//! from roughness wavelengths shorter than 2 v / f_s (1.6 mm at 20 m/s and 25.6 kHz); the
//! caller should band-limit the roughness there, as a measured or synthesised
//! one-third-octave profile is.
//!
//! # Time-step error
//! For a linear system the trapezoidal rule is the bilinear transform, so the steady-state
//! response at f equals the semi-discrete response at the warped frequency
//! tan(pi f dt) / (pi dt): with 2 substeps at 25.6 kHz that is +3.2 % at 5 kHz, worth
//! 0.02 dB on the Table 1 transfer function.
//!
//! # Reference
//! Koh, Ong, Chua & Feng, "Moving element method for train-track dynamics", IJNME 56 (2003)
//! 1549-1567; Carrigan & Talbot, Section 3.

pub mod banded;
pub(crate) mod lanes;
pub mod newmark;
pub(crate) mod twisted;

use crate::error::DynamicsError;
use crate::model::{Model, RailModel, Track};
use banded::BandedMatrix;
use newmark::{BeamStepper, Coefficients, ContactLaw, VehicleStepper, BAND};
use num_complex::Complex64;

/// The most output samples one run may produce (10^8, 53 min at 25.6 kHz).
pub const MAX_SAMPLES: usize = 100_000_000;

/// The most beam elements a mesh may have.
pub const MAX_ELEMENTS: usize = 1_000_000;

/// Most Newmark steps per output sample: the default 2 already resolves the contact
/// resonance, and 1000 steps per sample bound the run time to 500 times the default's.
pub const MAX_SUBSTEPS: usize = 1000;

/// Train speed along the track.
///
/// Between rows the speed is interpolated linearly; before the first row and after the last
/// it is held at the end value. The simulation starts at time 0 s at position 0 m.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedProfile {
    /// A constant speed, m/s.
    Constant(f64),
    /// Rows of (time s, speed m/s), times strictly increasing.
    TimeTable(Vec<(f64, f64)>),
    /// Rows of (position m, speed m/s), positions strictly increasing.
    PositionTable(Vec<(f64, f64)>),
}

impl SpeedProfile {
    /// Checks that every speed is finite and positive and that a table is non-empty and
    /// strictly increasing in its abscissa.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSpeed`], [`DynamicsError::EmptySpeedTable`] or
    /// [`DynamicsError::UnsortedSpeedTable`].
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let check_speed = |v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DynamicsError::InvalidSpeed { speed_mps: v })
            }
        };
        match self {
            SpeedProfile::Constant(v) => check_speed(*v),
            SpeedProfile::TimeTable(rows) | SpeedProfile::PositionTable(rows) => {
                if rows.is_empty() {
                    return Err(DynamicsError::EmptySpeedTable);
                }
                for (i, &(a, v)) in rows.iter().enumerate() {
                    check_speed(v)?;
                    let previous = if i == 0 {
                        f64::NEG_INFINITY
                    } else {
                        rows[i - 1].0
                    };
                    if !a.is_finite() || a <= previous {
                        return Err(DynamicsError::UnsortedSpeedTable {
                            index: i,
                            previous,
                            value: a,
                        });
                    }
                }
                Ok(())
            }
        }
    }

    /// Position (m) and speed (m/s) at time `t_s` (s) after the start.
    ///
    /// # Errors
    /// As [`SpeedProfile::validate`].
    pub fn state_at(&self, t_s: f64) -> Result<(f64, f64), DynamicsError> {
        Ok(Kinematics::new(self)?.state(t_s))
    }

    /// Time (s) at which the train reaches position `x_m` (m, >= 0).
    ///
    /// # Errors
    /// As [`SpeedProfile::validate`].
    pub fn time_at(&self, x_m: f64) -> Result<f64, DynamicsError> {
        Ok(Kinematics::new(self)?.time_at(x_m))
    }
}

/// Exact kinematics of a validated [`SpeedProfile`].
///
/// A time table gives a piecewise-quadratic position; a position table gives dx/dt linear in
/// x on each segment, whose solution is exponential in time.
pub(crate) enum Kinematics {
    Constant(f64),
    /// Knots (t, v) and F(t_i) = int_{t_0}^{t_i} v; `offset` = F(0).
    Time {
        t: Vec<f64>,
        v: Vec<f64>,
        cum: Vec<f64>,
        offset: f64,
    },
    /// Knots (x, v) and G(x_i) = int_{x_0}^{x_i} dx / v; `offset` = G(0).
    Position {
        x: Vec<f64>,
        v: Vec<f64>,
        cum: Vec<f64>,
        offset: f64,
    },
}

/// Index of the knot segment containing `a` (the last i with knots[i] <= a), or None if `a`
/// is before the first knot.
fn segment(knots: &[f64], a: f64) -> Option<usize> {
    let p = knots.partition_point(|&k| k <= a);
    if p == 0 {
        None
    } else {
        Some(p - 1)
    }
}

impl Kinematics {
    pub(crate) fn new(profile: &SpeedProfile) -> Result<Self, DynamicsError> {
        profile.validate()?;
        Ok(match profile {
            SpeedProfile::Constant(v) => Kinematics::Constant(*v),
            SpeedProfile::TimeTable(rows) => {
                let t: Vec<f64> = rows.iter().map(|r| r.0).collect();
                let v: Vec<f64> = rows.iter().map(|r| r.1).collect();
                let mut cum = vec![0.0; t.len()];
                for i in 1..t.len() {
                    cum[i] = cum[i - 1] + 0.5 * (v[i - 1] + v[i]) * (t[i] - t[i - 1]);
                }
                let mut k = Kinematics::Time {
                    t,
                    v,
                    cum,
                    offset: 0.0,
                };
                let f0 = k.antiderivative(0.0);
                if let Kinematics::Time { offset, .. } = &mut k {
                    *offset = f0;
                }
                k
            }
            SpeedProfile::PositionTable(rows) => {
                let x: Vec<f64> = rows.iter().map(|r| r.0).collect();
                let v: Vec<f64> = rows.iter().map(|r| r.1).collect();
                let mut cum = vec![0.0; x.len()];
                for i in 1..x.len() {
                    cum[i] =
                        cum[i - 1] + segment_time(v[i - 1], v[i], x[i] - x[i - 1], x[i] - x[i - 1]);
                }
                let mut k = Kinematics::Position {
                    x,
                    v,
                    cum,
                    offset: 0.0,
                };
                let g0 = k.antiderivative(0.0);
                if let Kinematics::Position { offset, .. } = &mut k {
                    *offset = g0;
                }
                k
            }
        })
    }

    /// F(t) for a time table, G(x) for a position table (without the offset).
    fn antiderivative(&self, a: f64) -> f64 {
        match self {
            Kinematics::Constant(_) => unreachable!("constant speed has no table"),
            Kinematics::Time { t, v, cum, .. } => match segment(t, a) {
                None => v[0] * (a - t[0]),
                Some(i) if i + 1 == t.len() => cum[i] + v[i] * (a - t[i]),
                Some(i) => {
                    let tau = a - t[i];
                    let slope = (v[i + 1] - v[i]) / (t[i + 1] - t[i]);
                    cum[i] + v[i] * tau + 0.5 * slope * tau * tau
                }
            },
            Kinematics::Position { x, v, cum, .. } => match segment(x, a) {
                None => (a - x[0]) / v[0],
                Some(i) if i + 1 == x.len() => cum[i] + (a - x[i]) / v[i],
                Some(i) => cum[i] + segment_time(v[i], v[i + 1], x[i + 1] - x[i], a - x[i]),
            },
        }
    }

    /// Position (m) and speed (m/s) at time t (s).
    pub(crate) fn state(&self, time: f64) -> (f64, f64) {
        match self {
            Kinematics::Constant(v) => (v * time, *v),
            Kinematics::Time { t, v, cum, offset } => {
                let (f, speed) = match segment(t, time) {
                    None => (v[0] * (time - t[0]), v[0]),
                    Some(i) if i + 1 == t.len() => (cum[i] + v[i] * (time - t[i]), v[i]),
                    Some(i) => {
                        let tau = time - t[i];
                        let slope = (v[i + 1] - v[i]) / (t[i + 1] - t[i]);
                        (
                            cum[i] + v[i] * tau + 0.5 * slope * tau * tau,
                            v[i] + slope * tau,
                        )
                    }
                };
                (f - offset, speed)
            }
            Kinematics::Position { x, v, cum, offset } => {
                let g = time + offset;
                let i = segment(cum, g);
                match i {
                    None => (x[0] + g * v[0], v[0]),
                    Some(i) if i + 1 == x.len() => (x[i] + (g - cum[i]) * v[i], v[i]),
                    Some(i) => {
                        let tau = g - cum[i];
                        let s = (v[i + 1] - v[i]) / (x[i + 1] - x[i]);
                        let pos = if s == 0.0 {
                            x[i] + v[i] * tau
                        } else {
                            // x - x_i = v_i (e^{s tau} - 1) / s, written with expm1 so that a
                            // nearly constant segment keeps full precision.
                            x[i] + v[i] * (s * tau).exp_m1() / s
                        };
                        (pos.min(x[i + 1]), v[i] * (s * tau).exp())
                    }
                }
            }
        }
    }

    /// Time (s) at which position `pos` (m) is reached.
    pub(crate) fn time_at(&self, pos: f64) -> f64 {
        match self {
            Kinematics::Constant(v) => pos / v,
            Kinematics::Time { t, v, cum, offset } => {
                let f = pos + offset;
                match segment(cum, f) {
                    None => t[0] + f / v[0],
                    Some(i) if i + 1 == t.len() => t[i] + (f - cum[i]) / v[i],
                    Some(i) => {
                        let d = f - cum[i];
                        let slope = (v[i + 1] - v[i]) / (t[i + 1] - t[i]);
                        // Root of 0.5 slope tau^2 + v_i tau - d = 0 in the form that does
                        // not cancel when slope is small.
                        let disc = (v[i] * v[i] + 2.0 * slope * d).max(0.0);
                        t[i] + 2.0 * d / (v[i] + disc.sqrt())
                    }
                }
            }
            Kinematics::Position { .. } => self.antiderivative(pos) - self.offset(),
        }
    }

    fn offset(&self) -> f64 {
        match self {
            Kinematics::Constant(_) => 0.0,
            Kinematics::Time { offset, .. } | Kinematics::Position { offset, .. } => *offset,
        }
    }
}

/// Travel time over a distance `dx` into a segment of length `len` whose speed goes linearly
/// from `v0` to `v1`: int dx / v = ln(1 + s dx / v0) / s with s = (v1 - v0) / len.
fn segment_time(v0: f64, v1: f64, len: f64, dx: f64) -> f64 {
    let s = (v1 - v0) / len;
    if s == 0.0 {
        dx / v0
    } else {
        (s * dx / v0).ln_1p() / s
    }
}

/// The wheel-rail contact law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// A linear spring of stiffness k_H ([`Track::k_h`]) that also carries tension; there is
    /// no static load and no loss of contact.
    Linear,
    /// Hertzian contact F = C_H d^1.5 under the static wheel load P0, N, with C_H chosen so
    /// that the stiffness at P0 is k_H (k_H = 1.5 C_H^(2/3) P0^(1/3)); F = 0 once the wheel
    /// lifts off (d <= 0). For small roughness it reduces to [`Contact::Linear`].
    Hertz {
        /// Static wheel load P0, N (> 0).
        static_load_n: f64,
    },
}

/// Mesh, absorber and time-step settings of the simulator.
///
/// The defaults give a 149-node mesh (294 beam DOFs) and reproduce |H| of the paper's Eq. (2)
/// within 0.03 dB from 20 Hz to 5 kHz at 10-30 m/s on the Table 1 track and on a soft
/// ballasted track; see `tests/simulator.rs` for the convergence study.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Element length at the contact node, m.
    pub contact_element_m: f64,
    /// Ratio of successive element lengths away from the contact (>= 1).
    pub element_growth: f64,
    /// Largest element length, m.
    pub max_element_m: f64,
    /// Beam length on each side of the contact, m (the ends are fixed).
    pub half_length_m: f64,
    /// Length of the absorbing zone in front of each end, m.
    pub absorber_length_m: f64,
    /// Extra foundation damping per length at the ends, N s/m^2; it rises quadratically from
    /// zero across the absorbing zone.
    pub absorber_damping: f64,
    /// Newmark steps per output sample (>= 1).
    pub substeps: usize,
    /// Relative speed change that triggers a refactorisation of the effective matrix. The
    /// speed enters the matrices only through terms of relative size v / v_crit (about 3 %
    /// at 25 m/s on Table 1), so 1e-3 changes the ABA by less than 1e-6 (rms, relative to
    /// refactorising every step) while refactorising only every 0.02 m/s of speed change.
    pub speed_tolerance: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            contact_element_m: 0.05,
            element_growth: 1.05,
            max_element_m: 0.2,
            half_length_m: 12.0,
            absorber_length_m: 8.0,
            absorber_damping: 2.0e6,
            substeps: 2,
            speed_tolerance: 1e-3,
        }
    }
}

impl SimSettings {
    /// Checks every setting against its allowed range.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] naming the first setting out of range.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        let bad = |name, value, allowed| {
            Err(DynamicsError::InvalidSetting {
                name,
                value,
                allowed,
            })
        };
        let finite_pos = |x: f64| x.is_finite() && x > 0.0;
        if !finite_pos(self.contact_element_m) {
            return bad(
                "contact_element_m",
                self.contact_element_m,
                "must be finite and > 0 m",
            );
        }
        if !(self.element_growth.is_finite() && self.element_growth >= 1.0) {
            return bad(
                "element_growth",
                self.element_growth,
                "must be finite and >= 1",
            );
        }
        if !(self.max_element_m.is_finite() && self.max_element_m >= self.contact_element_m) {
            return bad(
                "max_element_m",
                self.max_element_m,
                "must be finite and >= contact_element_m",
            );
        }
        if !(self.half_length_m.is_finite() && self.half_length_m >= 2.0 * self.max_element_m) {
            return bad(
                "half_length_m",
                self.half_length_m,
                "must be finite and >= 2 max_element_m",
            );
        }
        if !(self.absorber_length_m.is_finite()
            && self.absorber_length_m >= 0.0
            && self.absorber_length_m < self.half_length_m)
        {
            return bad(
                "absorber_length_m",
                self.absorber_length_m,
                "must be >= 0 m and < half_length_m",
            );
        }
        if !(self.absorber_damping.is_finite() && self.absorber_damping >= 0.0) {
            return bad(
                "absorber_damping",
                self.absorber_damping,
                "must be finite and >= 0 N s/m^2",
            );
        }
        if self.substeps == 0 || self.substeps > MAX_SUBSTEPS {
            return bad(
                "substeps",
                self.substeps as f64,
                "must be >= 1 and <= MAX_SUBSTEPS (1000)",
            );
        }
        if !(self.speed_tolerance.is_finite() && self.speed_tolerance >= 0.0) {
            return bad(
                "speed_tolerance",
                self.speed_tolerance,
                "must be finite and >= 0",
            );
        }
        if self.half_length_m / self.contact_element_m > MAX_ELEMENTS as f64 {
            return bad(
                "contact_element_m",
                self.contact_element_m,
                "gives more than MAX_ELEMENTS elements; make it larger",
            );
        }
        Ok(())
    }

    /// Node positions r (m) from -half_length_m to +half_length_m, symmetric about the
    /// contact node r = 0.
    ///
    /// Element lengths start at `contact_element_m` and grow by `element_growth` up to
    /// `max_element_m`; the whole half-mesh is then scaled down (never up) so that it ends
    /// exactly at `half_length_m`.
    ///
    /// # Errors
    /// As [`SimSettings::validate`].
    pub fn mesh_nodes(&self) -> Result<Vec<f64>, DynamicsError> {
        self.validate()?;
        let mut half = vec![0.0];
        let mut h = self.contact_element_m;
        while *half.last().unwrap_or(&0.0) < self.half_length_m {
            let last = *half.last().unwrap_or(&0.0);
            half.push(last + h);
            h = (h * self.element_growth).min(self.max_element_m);
        }
        let scale = self.half_length_m / half[half.len() - 1];
        half.iter_mut().for_each(|r| *r *= scale);
        let mut nodes: Vec<f64> = half.iter().rev().map(|r| -r).collect();
        nodes.extend_from_slice(&half[1..]);
        if let Some(r) = nodes.get_mut(half.len() - 1) {
            *r = 0.0;
        }
        Ok(nodes)
    }

    /// Extra damping per length (N s/m^2) of the absorbing zone at position r (m).
    pub fn absorber_damping_at(&self, r: f64) -> f64 {
        let start = self.half_length_m - self.absorber_length_m;
        let depth = r.abs() - start;
        if depth <= 0.0 || self.absorber_length_m <= 0.0 {
            0.0
        } else {
            let x = (depth / self.absorber_length_m).min(1.0);
            self.absorber_damping * x * x
        }
    }
}

/// One Hermite element: its length and the integrals of domain.md 5.2.
struct Element {
    /// int N^T N dr.
    nn: [[f64; 4]; 4],
    /// int N^T N_r dr (row = test function).
    nnr: [[f64; 4]; 4],
    /// int N_r^T N_r dr.
    nrnr: [[f64; 4]; 4],
    /// int N_rr^T N_rr dr.
    nrrnrr: [[f64; 4]; 4],
    /// Absorber damping at the element midpoint, N s/m^2.
    c_abs: f64,
}

impl Element {
    fn new(l: f64, c_abs: f64) -> Self {
        let l2 = l * l;
        let a = l / 420.0;
        let nn = [
            [156.0 * a, 22.0 * l * a, 54.0 * a, -13.0 * l * a],
            [22.0 * l * a, 4.0 * l2 * a, 13.0 * l * a, -3.0 * l2 * a],
            [54.0 * a, 13.0 * l * a, 156.0 * a, -22.0 * l * a],
            [-13.0 * l * a, -3.0 * l2 * a, -22.0 * l * a, 4.0 * l2 * a],
        ];
        let nnr = [
            [-0.5, l / 10.0, 0.5, -l / 10.0],
            [-l / 10.0, 0.0, l / 10.0, -l2 / 60.0],
            [-0.5, -l / 10.0, 0.5, l / 10.0],
            [l / 10.0, l2 / 60.0, -l / 10.0, 0.0],
        ];
        let b = 1.0 / (30.0 * l);
        let nrnr = [
            [36.0 * b, 3.0 * l * b, -36.0 * b, 3.0 * l * b],
            [3.0 * l * b, 4.0 * l2 * b, -3.0 * l * b, -l2 * b],
            [-36.0 * b, -3.0 * l * b, 36.0 * b, -3.0 * l * b],
            [3.0 * l * b, -l2 * b, -3.0 * l * b, 4.0 * l2 * b],
        ];
        let c = 1.0 / (l2 * l);
        let nrrnrr = [
            [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
            [6.0 * l * c, 4.0 * l2 * c, -6.0 * l * c, 2.0 * l2 * c],
            [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
            [6.0 * l * c, 2.0 * l2 * c, -6.0 * l * c, 4.0 * l2 * c],
        ];
        Element {
            nn,
            nnr,
            nrnr,
            nrrnrr,
            c_abs,
        }
    }
}

/// The moving-element rail model at one speed: mesh, and the assembled banded mass, damping
/// and stiffness matrices with both ends fixed.
///
/// DOFs are (w, theta) per interior node, w downward in m and theta = dw/dr in rad, ordered
/// by node from the rear end (r < 0) to the front end.
pub struct MemBeam {
    nodes: Vec<f64>,
    elements: Vec<Element>,
    contact_node: usize,
    track: Track,
    speed_mps: f64,
    m: BandedMatrix<f64>,
    c: BandedMatrix<f64>,
    k: BandedMatrix<f64>,
}

impl MemBeam {
    /// Builds the mesh of `settings` and assembles the matrices at `speed_mps` (m/s, >= 0;
    /// 0 gives the stationary beam).
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`], [`DynamicsError::InvalidModel`] for non-physical
    /// track parameters, or [`DynamicsError::InvalidSpeed`] for a negative or non-finite
    /// speed.
    pub fn new(
        track: &Track,
        speed_mps: f64,
        settings: &SimSettings,
    ) -> Result<Self, DynamicsError> {
        validate_track(track)?;
        if track.model != RailModel::EulerWinkler {
            return Err(DynamicsError::UnsupportedTrackModel {
                model: track.model.name(),
            });
        }
        if !(speed_mps.is_finite() && speed_mps >= 0.0) {
            return Err(DynamicsError::InvalidSpeed { speed_mps });
        }
        let nodes = settings.mesh_nodes()?;
        let contact_node = (nodes.len() - 1) / 2;
        let elements = nodes
            .windows(2)
            .map(|w| {
                Element::new(
                    w[1] - w[0],
                    settings.absorber_damping_at(0.5 * (w[0] + w[1])),
                )
            })
            .collect();
        let n = 2 * (nodes.len() - 2);
        let mut beam = MemBeam {
            nodes,
            elements,
            contact_node,
            track: *track,
            speed_mps,
            m: BandedMatrix::zeros(n, BAND, BAND),
            c: BandedMatrix::zeros(n, BAND, BAND),
            k: BandedMatrix::zeros(n, BAND, BAND),
        };
        beam.assemble(speed_mps);
        Ok(beam)
    }

    /// Reassembles C and K at another speed (m/s); M does not depend on it.
    fn assemble(&mut self, v: f64) {
        let n = self.dof_count();
        let Track {
            model,
            m_r,
            ei,
            k_f,
            c_f,
            ..
        } = self.track;
        debug_assert_eq!(model, RailModel::EulerWinkler, "checked in MemBeam::new");
        self.speed_mps = v;
        self.m = BandedMatrix::zeros(n, BAND, BAND);
        self.c = BandedMatrix::zeros(n, BAND, BAND);
        self.k = BandedMatrix::zeros(n, BAND, BAND);
        for (e, el) in self.elements.iter().enumerate() {
            // Global DOF of local DOF a, or None at a fixed end node.
            let dof = |a: usize| {
                let node = e + a / 2;
                if node == 0 || node == self.nodes.len() - 1 {
                    None
                } else {
                    Some(2 * (node - 1) + a % 2)
                }
            };
            for a in 0..4 {
                let Some(i) = dof(a) else { continue };
                for b in 0..4 {
                    let Some(j) = dof(b) else { continue };
                    let me = m_r * el.nn[a][b];
                    let ce = (c_f + el.c_abs) * el.nn[a][b] - 2.0 * m_r * v * el.nnr[a][b];
                    let ke = ei * el.nrrnrr[a][b] + k_f * el.nn[a][b]
                        - m_r * v * v * el.nrnr[a][b]
                        - c_f * v * el.nnr[a][b];
                    self.m.add(i, j, me);
                    self.c.add(i, j, ce);
                    self.k.add(i, j, ke);
                }
            }
        }
    }

    /// Node positions r, m, from the rear end to the front end; the contact is at r = 0.
    pub fn nodes_m(&self) -> &[f64] {
        &self.nodes
    }

    /// Number of beam DOFs (two per interior node).
    pub fn dof_count(&self) -> usize {
        2 * (self.nodes.len() - 2)
    }

    /// Index of the contact node's displacement DOF.
    pub fn contact_dof(&self) -> usize {
        2 * (self.contact_node - 1)
    }

    /// Speed the matrices were assembled for, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.speed_mps
    }

    /// Mass matrix M, kg (per DOF).
    pub fn mass(&self) -> &BandedMatrix<f64> {
        &self.m
    }

    /// Damping matrix C, N s/m (per DOF), with the gyroscopic term.
    pub fn damping(&self) -> &BandedMatrix<f64> {
        &self.c
    }

    /// Stiffness matrix K, N/m (per DOF), with the convective terms.
    pub fn stiffness(&self) -> &BandedMatrix<f64> {
        &self.k
    }

    /// Point receptance at the contact node for a harmonic force e^{+i omega t} fixed to the
    /// moving frame, m/N: the solution of (K - omega^2 M + i omega C) u = e_c at the contact.
    /// `omega` is angular frequency, rad/s. At speed 0 it approximates
    /// [`crate::euler_winkler_receptance`]; at speed v, the steady moving-load receptance that
    /// the time-domain simulator reproduces.
    ///
    /// # Errors
    /// [`DynamicsError::SingularMatrix`] if the dynamic stiffness is singular (only possible
    /// without damping at a resonance of the truncated beam).
    pub fn point_receptance(&self, omega: f64) -> Result<Complex64, DynamicsError> {
        let n = self.dof_count();
        let mut a = BandedMatrix::<Complex64>::zeros(n, BAND, BAND);
        for i in 0..n {
            for j in i.saturating_sub(BAND)..(i + BAND + 1).min(n) {
                let v = Complex64::new(
                    self.k.get(i, j) - omega * omega * self.m.get(i, j),
                    omega * self.c.get(i, j),
                );
                a.set(i, j, v);
            }
        }
        let lu = a.lu()?;
        let mut b = vec![Complex64::new(0.0, 0.0); n];
        b[self.contact_dof()] = Complex64::new(1.0, 0.0);
        lu.solve_in_place(&mut b);
        Ok(b[self.contact_dof()])
    }
}

/// The physical ranges shared with the model file and `--track` ([`Track::validate`]).
fn validate_track(track: &Track) -> Result<(), DynamicsError> {
    track.validate()
}

/// The physical ranges shared with the model file and `--track` ([`Model::validate`]).
pub(crate) fn validate_vehicle(model: &Model) -> Result<(), DynamicsError> {
    model.validate()
}

/// The simulated recording.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimOutput {
    /// Sample times, s, k / sample rate from 0.
    pub time_s: Vec<f64>,
    /// Wheel position along the track at each sample, m, from 0 to at most the length.
    pub position_m: Vec<f64>,
    /// Axle-box (wheel) acceleration, **upward**, m/s^2: the same sign as
    /// [`crate::transfer_function`], so a steady sinusoidal roughness of amplitude a at
    /// frequency f gives an amplitude |H(2 pi f)| a.
    pub accel_mps2: Vec<f64>,
    /// Dynamic contact force, N: the change from the static wheel load, positive when the
    /// contact is compressed more. Under [`Contact::Hertz`] a loss of contact shows as
    /// minus the static load.
    pub contact_force_n: Vec<f64>,
    /// Number of output samples at which the wheel was out of contact (always 0 for
    /// [`Contact::Linear`]).
    pub loss_of_contact_samples: usize,
}

/// One output sample of a simulator, as both time steppers record it.
pub(crate) struct Sample {
    pub time_s: f64,
    pub position_m: f64,
    pub accel_mps2: f64,
    pub contact_force_n: f64,
    pub lost_contact: bool,
}

impl SimOutput {
    /// Appends `sample`, or fails with [`DynamicsError::NonFiniteResponse`] (at the
    /// integration time `step_time_s`) when its acceleration or force is not finite.
    pub(crate) fn push_sample(
        &mut self,
        sample: Sample,
        step_time_s: f64,
    ) -> Result<(), DynamicsError> {
        if !sample.accel_mps2.is_finite() || !sample.contact_force_n.is_finite() {
            return Err(DynamicsError::NonFiniteResponse {
                time_s: step_time_s,
            });
        }
        if sample.lost_contact {
            self.loss_of_contact_samples += 1;
        }
        self.time_s.push(sample.time_s);
        self.position_m.push(sample.position_m);
        self.accel_mps2.push(sample.accel_mps2);
        self.contact_force_n.push(sample.contact_force_n);
        Ok(())
    }
}

/// Runs the moving-element simulation.
///
/// - `model`: vehicle and track; the track must be [`RailModel::EulerWinkler`].
/// - `speed`: the speed profile; the wheel starts at position 0 m at time 0 s.
/// - `length_m`: track length travelled, m; samples are written while the position is at
///   most this.
/// - `sample_rate_hz`: output sample rate, Hz.
/// - `rail(x)`: rail roughness at position x (m), m; `wheel(s)`: wheel roughness at arc
///   length s (m) travelled, m (the caller wraps it over the circumference). Both are
///   positive where they close the wheel-rail gap.
/// - `progress(fraction)`: called with the fraction done (0 to 1) about a hundred times.
///
/// The system starts at rest in static equilibrium: the beam undeflected, the vehicle
/// lifted by the initial roughness so the contact carries only the static load.
///
/// # Errors
/// Invalid inputs ([`DynamicsError::InvalidSpeed`], [`DynamicsError::InvalidLength`],
/// [`DynamicsError::InvalidSampleRate`], [`DynamicsError::InvalidStaticLoad`],
/// [`DynamicsError::InvalidModel`], [`DynamicsError::InvalidSetting`], ...), a roughness
/// function returning a non-finite value ([`DynamicsError::NonFiniteRoughness`]), or a
/// non-finite response ([`DynamicsError::NonFiniteResponse`]).
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    model: &Model,
    speed: &SpeedProfile,
    length_m: f64,
    sample_rate_hz: f64,
    rail: &dyn Fn(f64) -> f64,
    wheel: &dyn Fn(f64) -> f64,
    contact: Contact,
    settings: &SimSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<SimOutput, DynamicsError> {
    validate_vehicle(model)?;
    let kin = Kinematics::new(speed)?;
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(DynamicsError::InvalidLength { length_m });
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(DynamicsError::InvalidSampleRate { sample_rate_hz });
    }
    let law = match contact {
        Contact::Linear => ContactLaw::Linear {
            k_h: model.track.k_h,
        },
        Contact::Hertz { static_load_n } => {
            if !(static_load_n.is_finite() && static_load_n > 0.0) {
                return Err(DynamicsError::InvalidStaticLoad { static_load_n });
            }
            ContactLaw::Hertz {
                k_h: model.track.k_h,
                p0: static_load_n,
                d0: 1.5 * static_load_n / model.track.k_h,
            }
        }
    };
    let duration_s = kin.time_at(length_m);
    // The small allowance keeps the last sample when length / speed is a whole number of
    // sample periods but rounds just below it.
    let samples_f = (duration_s * sample_rate_hz + 1e-9).floor() + 1.0;
    if samples_f.is_nan() || samples_f > MAX_SAMPLES as f64 {
        return Err(DynamicsError::TooManySamples {
            samples: samples_f,
            max: MAX_SAMPLES,
        });
    }
    let samples = samples_f as usize;

    let (_, v0) = kin.state(0.0);
    let mut beam = MemBeam::new(&model.track, v0, settings)?;
    let dt = 1.0 / (sample_rate_hz * settings.substeps as f64);
    let coef = Coefficients::new(dt);
    let mut beam_step = BeamStepper::new(&beam.m, &beam.c, &beam.k, beam.contact_dof(), coef)?;
    let veh = &model.vehicle;
    let mut vehicle = VehicleStepper::new(veh.m_w, veh.m_b, veh.k1, veh.c1, coef);
    let mut compliance = beam_step.contact_compliance() + vehicle.wheel_compliance();

    let roughness = |x: f64| -> Result<f64, DynamicsError> {
        let r = rail(x);
        if !r.is_finite() {
            return Err(DynamicsError::NonFiniteRoughness {
                which: "rail",
                position_m: x,
                value: r,
            });
        }
        let w = wheel(x);
        if !w.is_finite() {
            return Err(DynamicsError::NonFiniteRoughness {
                which: "wheel",
                position_m: x,
                value: w,
            });
        }
        Ok(r + w)
    };

    let mut out = SimOutput {
        time_s: Vec::with_capacity(samples),
        position_m: Vec::with_capacity(samples),
        accel_mps2: Vec::with_capacity(samples),
        contact_force_n: Vec::with_capacity(samples),
        loss_of_contact_samples: 0,
    };
    let delta0 = roughness(0.0)?;
    // Static equilibrium with the initial roughness: the vehicle rides up on it rigidly.
    vehicle.y = [-delta0, -delta0];
    let mut force = 0.0;
    out.time_s.push(0.0);
    out.position_m.push(0.0);
    out.accel_mps2.push(-vehicle.wheel_acceleration(force));
    out.contact_force_n.push(force);

    let report_every = samples.div_ceil(100).max(1);
    progress(0.0);
    let mut v_factored = v0;
    let mut step_index: u64 = 0;
    for k in 1..samples {
        let mut lost = false;
        let mut x = 0.0;
        for _ in 0..settings.substeps {
            step_index += 1;
            let t = step_index as f64 * dt;
            let (pos, v) = kin.state(t);
            x = pos;
            if (v - v_factored).abs() > settings.speed_tolerance * v_factored {
                beam.assemble(v);
                beam_step.set_matrices(&beam.m, &beam.c, &beam.k, coef)?;
                compliance = beam_step.contact_compliance() + vehicle.wheel_compliance();
                v_factored = v;
            }
            let delta = roughness(x)?;
            let du_c = beam_step.predict(force);
            let dy_w = vehicle.predict(force, coef);
            let d_p = vehicle.y[0] + dy_w - (beam_step.contact_displacement() + du_c) + delta;
            let (f, l) = law.solve(d_p, compliance);
            beam_step.finish(f);
            vehicle.finish(f, coef);
            force = f;
            lost = l;
        }
        out.push_sample(
            Sample {
                time_s: k as f64 / sample_rate_hz,
                position_m: x,
                accel_mps2: -vehicle.wheel_acceleration(force),
                contact_force_n: force,
                lost_contact: lost,
            },
            step_index as f64 * dt,
        )?;
        if k % report_every == 0 {
            if !beam_step.is_finite() {
                return Err(DynamicsError::NonFiniteResponse {
                    time_s: step_index as f64 * dt,
                });
            }
            progress(k as f64 / samples as f64);
        }
    }
    progress(1.0);
    Ok(out)
}
