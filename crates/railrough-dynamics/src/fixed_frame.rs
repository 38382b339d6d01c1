//! The fixed-frame vehicle-track simulator for every track model: the rail on discrete
//! supports (pad, sleeper, ballast every sleeper spacing), on the same layers smeared per
//! metre (two-layer), or on a Winkler foundation, Euler-Bernoulli or Timoshenko.
//!
//! # Design
//! The moving-element method ([`crate::mem`]) needs a track that looks the same from every
//! wheel position; discrete supports do not, so here the mesh is fixed to the track and the
//! contact moves through it:
//!
//! - **Window.** A finite window of rail around the wheel, uniform elements of length L_e
//!   (a whole number per sleeper bay, so that every support is a node), both ends clamped
//!   and a graded absorbing damper c_a(r) = c_max (depth / L_a)^2 on the rail in front of
//!   each end, as in the moving-element mesh. The wheel stays in the middle bay (the
//!   *contact bay*).
//! - **Periodic shift.** When the wheel leaves the contact bay, the whole state (u, v) is
//!   moved back by one bay's DOFs: the track is periodic, so the matrices after the shift
//!   are the same and K^ is factorised **once per run** whatever the speed profile. The rail
//!   entering at the front is at rest, the rail leaving at the rear is dropped; both are
//!   behind the absorbers. (A moving frame with periodic supports would need matrices that
//!   change with the wheel's position in the bay, or a refactorisation per step.)
//! - **Elements with exact static interpolation** ([`element`]): the Timoshenko element
//!   whose shape functions solve the unloaded static Timoshenko beam (Hermite cubics for an
//!   Euler-Bernoulli rail), mass matrices integrated by Gauss quadrature. The nodal
//!   response to a point load anywhere is then statically exact.
//! - **Moving contact.** The contact force acts on the rail through the shape functions at
//!   the contact point, N(x_c)^T F; the wheel sees w_c = N(x_c) u. The end-of-step force
//!   only ever loads the rail DOFs of the contact bay, which the two-lane solve keeps in
//!   its separator, so its increment is exact without a pass of its own (see
//!   [`crate::mem::lanes`]).
//! - **No mesh-passing artefact.** A static load crossing elements makes w_c(x_c) a
//!   piecewise curve with kinks (the interpolation misses the deflection inside the loaded
//!   element) and excites the line v / L_e that no real track has. Its cause is removed:
//!   the element's clamped-clamped static flexibility at the load point,
//!   [`element::RailElement::clamped_flexibility`], is added in series with the contact
//!   spring. With exact-interpolation elements that makes the contact point's static
//!   deflection exact for every wheel position, so the static load only excites what the
//!   real track has: the sleeper-passing lines at v / d and its harmonics
//!   ([`TrackSimSettings::element_flexibility`] turns it off to show the artefact).
//! - **Supports.** Discrete: at every bay node a pad spring-damper to a lumped sleeper mass
//!   on a ballast spring-damper. Two-layer: a second nodal field z for the sleeper layer,
//!   interpolated with the rail's own shape functions, coupled per metre by the pad and
//!   grounded by the ballast; because every layer matrix is a multiple of the same
//!   int N^T N, condensing z gives exactly the two-layer foundation stiffness of
//!   [`crate::seat_dynamic_stiffness`] / d, so the FE model is the continuous two-layer
//!   model. Euler-Winkler: k'_f and c'_f per metre on the rail.
//!
//! The 2-DoF vehicle, the contact laws, the Newmark scheme (average acceleration) and the
//! output sampling are those of [`crate::mem`]; see its docs for the sampling and time-step
//! error (with 2 substeps at 25.6 kHz the bilinear warping is +3.2 % at 5 kHz).
//!
//! # Static wheel load
//! All displacements are measured from the undeflected track, and the vehicle's from its
//! equilibrium on a rigid rail, so the contact force on the rail is P0 + F with P0 the
//! static wheel load and F the dynamic force (the output). The run starts in static
//! equilibrium under P0 at position 0 m (over a support). With P0 = 0 and linear contact,
//! zero roughness gives exactly zero response; with P0 > 0 on the discrete track the
//! varying support stiffness excites the sleeper-passing frequency v / d and its
//! harmonics.

pub(crate) mod element;

use crate::error::DynamicsError;
use crate::mem::banded::BandedMatrix;
use crate::mem::lanes::Stepper;
use crate::mem::newmark::{Coefficients, ContactLaw, VehicleStepper};
use crate::mem::{
    validate_vehicle, Contact, Kinematics, Sample, SimOutput, SpeedProfile, MAX_SAMPLES,
};
use crate::model::{Model, RailModel, Track};
use element::RailElement;
use num_complex::Complex64;

/// The most elements per sleeper bay (the contact bay's rows of the effective matrix are
/// solved densely, or its columns of K^-1 stored).
pub const MAX_ELEMENTS_PER_BAY: usize = 240;

/// The most nodes a window may have.
pub const MAX_WINDOW_NODES: usize = 200_000;

/// Length of the shift period of the Euler-Winkler track (which has no bays), m: the
/// whole number of elements closest to this.
const EULER_WINKLER_PERIOD_M: f64 = 0.6;

/// Mesh, window, absorber and time-step settings of the fixed-frame simulator.
///
/// The defaults reproduce the bay-averaged transfer function of the window within 0.1 dB
/// from 20 Hz to 5 kHz on the tracks of `tests/track_simulator.rs`, away from the
/// pinned-pinned resonances (see the convergence study there). The 0.05 m element is for
/// the Timoshenko rail: with 0.1 m its bay-averaged |H| is 1.1 dB off near 3 kHz and 0.4 dB
/// at 5 kHz (0.1 m is enough for an Euler rail, 0.04 dB at 5 kHz). Within a few hertz of a
/// pinned-pinned resonance the response of the (undamped) rail between sleepers depends on
/// the window length by up to 2 dB.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackSimSettings {
    /// Target element length, m. Layered tracks use d / round(d / element_m) so that every
    /// sleeper is a node.
    pub element_m: f64,
    /// Rail length on each side of the contact bay, m, rounded up to whole bays.
    pub half_length_m: f64,
    /// Length of the absorbing zone in front of each end, m.
    pub absorber_length_m: f64,
    /// Extra rail damping per length at the ends, N s/m^2, rising quadratically from zero
    /// across the absorbing zone.
    pub absorber_damping: f64,
    /// Newmark steps per output sample (>= 1).
    pub substeps: usize,
    /// Add the loaded element's clamped-clamped static flexibility in series with the
    /// contact (true by default). False shows the mesh-passing artefact at v / L_e.
    pub element_flexibility: bool,
}

impl Default for TrackSimSettings {
    fn default() -> Self {
        TrackSimSettings {
            element_m: 0.05,
            half_length_m: 12.0,
            absorber_length_m: 8.0,
            absorber_damping: 2.0e6,
            substeps: 2,
            element_flexibility: true,
        }
    }
}

impl TrackSimSettings {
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
        if !(self.element_m.is_finite() && self.element_m > 0.0) {
            return bad("element_m", self.element_m, "must be finite and > 0 m");
        }
        if !(self.half_length_m.is_finite() && self.half_length_m > 0.0) {
            return bad(
                "half_length_m",
                self.half_length_m,
                "must be finite and > 0 m",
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
        if self.substeps == 0 {
            return bad("substeps", 0.0, "must be >= 1");
        }
        if 2.0 * self.half_length_m / self.element_m > MAX_WINDOW_NODES as f64 {
            return bad(
                "element_m",
                self.element_m,
                "gives more than MAX_WINDOW_NODES nodes; make it larger or half_length_m smaller",
            );
        }
        Ok(())
    }
}

/// Per-node DOF indices: rail deflection, rail rotation, then the support layer (the
/// sleeper of a discrete support; the sleeper-layer deflection and its second shape
/// parameter for two-layer). `None`: not a DOF (clamped end, or no such field).
type NodeDofs = [Option<usize>; 4];

/// The fixed-frame track window: mesh, DOF numbering and the banded M, C, K.
#[derive(Debug, Clone)]
pub struct FixedFrameTrack {
    element: RailElement,
    elements_per_bay: usize,
    bay_m: f64,
    /// Bays on each side of the contact bay.
    side_bays: usize,
    dofs: Vec<NodeDofs>,
    n: usize,
    element_flexibility: bool,
    m: BandedMatrix<f64>,
    c: BandedMatrix<f64>,
    k: BandedMatrix<f64>,
}

fn validate_track(track: &Track) -> Result<(), DynamicsError> {
    let check = |name: &'static str, value: f64, zero_ok: bool| {
        let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
        if ok {
            Ok(())
        } else {
            Err(DynamicsError::InvalidModel {
                name,
                value,
                allowed: if zero_ok {
                    "must be finite and >= 0"
                } else {
                    "must be finite and > 0"
                },
            })
        }
    };
    check("track.k_h", track.k_h, false)?;
    check("track.m_r", track.m_r, false)?;
    check("track.ei", track.ei, false)?;
    if let Some(s) = track.shear {
        check("track.shear.kappa_ga", s.kappa_ga, false)?;
        check("track.shear.rho_i", s.rho_i, true)?;
    }
    if track.model.is_layered() {
        let Some(s) = track.supports else {
            return Err(DynamicsError::InvalidModel {
                name: "track.supports",
                value: f64::NAN,
                allowed: "the two-layer and discrete tracks need pad, sleeper and ballast",
            });
        };
        check("track.supports.spacing", s.spacing, false)?;
        check("track.supports.pad_stiffness", s.pad_stiffness, false)?;
        check("track.supports.pad_damping", s.pad_damping, true)?;
        check("track.supports.sleeper_mass", s.sleeper_mass, false)?;
        check(
            "track.supports.ballast_stiffness",
            s.ballast_stiffness,
            false,
        )?;
        check("track.supports.ballast_damping", s.ballast_damping, true)?;
    } else {
        check("track.k_f", track.k_f, false)?;
        check("track.c_f", track.c_f, true)?;
    }
    Ok(())
}

impl FixedFrameTrack {
    /// Builds the window of `settings` for `track` and assembles its matrices.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] or [`DynamicsError::InvalidModel`].
    pub fn new(track: &Track, settings: &TrackSimSettings) -> Result<Self, DynamicsError> {
        settings.validate()?;
        validate_track(track)?;
        let (elements_per_bay, bay_m) = match (track.model, track.supports) {
            (RailModel::TwoLayer | RailModel::Discrete, Some(s)) => {
                let n = (s.spacing / settings.element_m).round().max(1.0);
                (n, s.spacing)
            }
            _ => {
                let n = (EULER_WINKLER_PERIOD_M / settings.element_m)
                    .round()
                    .max(1.0);
                (n, n * settings.element_m)
            }
        };
        if elements_per_bay > MAX_ELEMENTS_PER_BAY as f64 {
            return Err(DynamicsError::InvalidSetting {
                name: "element_m",
                value: settings.element_m,
                allowed: "gives more than MAX_ELEMENTS_PER_BAY elements per sleeper bay; \
                          make it larger",
            });
        }
        let elements_per_bay = elements_per_bay as usize;
        let side_bays = ((settings.half_length_m / bay_m) - 1e-9).ceil().max(1.0) as usize;
        let bays = 2 * side_bays + 1;
        let elements = bays * elements_per_bay;
        if elements + 1 > MAX_WINDOW_NODES {
            return Err(DynamicsError::InvalidSetting {
                name: "half_length_m",
                value: settings.half_length_m,
                allowed: "gives more than MAX_WINDOW_NODES nodes; make it smaller",
            });
        }
        let le = bay_m / elements_per_bay as f64;
        let element = RailElement::new(le, track.ei, track.m_r, track.shear);

        // DOF numbering, node by node (rail w, rail psi, then the support layer), which
        // keeps the band narrow.
        let nodes = elements + 1;
        let mut dofs: Vec<NodeDofs> = Vec::with_capacity(nodes);
        let mut n = 0usize;
        let mut next = || {
            n += 1;
            Some(n - 1)
        };
        for j in 0..nodes {
            let mut d: NodeDofs = [None; 4];
            if j != 0 && j != nodes - 1 {
                d[0] = next();
                d[1] = next();
                match track.model {
                    RailModel::Discrete if j % elements_per_bay == 0 => d[2] = next(),
                    RailModel::TwoLayer => {
                        d[2] = next();
                        d[3] = next();
                    }
                    _ => {}
                }
            }
            dofs.push(d);
        }

        // Element and support contributions (i, j, m, c, k).
        let mut entries: Vec<(usize, usize, f64, f64, f64)> = Vec::new();
        let window_m = elements as f64 * le;
        let absorber = |r: f64| {
            let depth = settings.absorber_length_m - r.min(window_m - r);
            if depth <= 0.0 || settings.absorber_length_m <= 0.0 {
                0.0
            } else {
                let x = (depth / settings.absorber_length_m).min(1.0);
                settings.absorber_damping * x * x
            }
        };
        let per_metre = track.supports.map(|s| {
            let d = s.spacing;
            (
                s.pad_stiffness / d,
                s.pad_damping / d,
                s.sleeper_mass / d,
                s.ballast_stiffness / d,
                s.ballast_damping / d,
            )
        });
        for e in 0..elements {
            let rail = [dofs[e][0], dofs[e][1], dofs[e + 1][0], dofs[e + 1][1]];
            let layer = [dofs[e][2], dofs[e][3], dofs[e + 1][2], dofs[e + 1][3]];
            let c_abs = absorber((e as f64 + 0.5) * le);
            let (k_found, c_found) = match track.model {
                RailModel::EulerWinkler => (track.k_f, track.c_f),
                _ => (0.0, 0.0),
            };
            for a in 0..4 {
                for b in 0..4 {
                    let nn = element.nn[a][b];
                    if let (Some(i), Some(j)) = (rail[a], rail[b]) {
                        entries.push((
                            i,
                            j,
                            element.mass[a][b],
                            (c_abs + c_found) * nn,
                            element.stiffness[a][b] + k_found * nn,
                        ));
                    }
                    if let (RailModel::TwoLayer, Some((kp, cp, ms, kb, cb))) =
                        (track.model, per_metre)
                    {
                        if let (Some(i), Some(j)) = (rail[a], rail[b]) {
                            entries.push((i, j, 0.0, cp * nn, kp * nn));
                        }
                        for (ri, li) in [(rail[a], layer[b]), (layer[a], rail[b])] {
                            if let (Some(i), Some(j)) = (ri, li) {
                                entries.push((i, j, 0.0, -cp * nn, -kp * nn));
                            }
                        }
                        if let (Some(i), Some(j)) = (layer[a], layer[b]) {
                            entries.push((i, j, ms * nn, (cp + cb) * nn, (kp + kb) * nn));
                        }
                    }
                }
            }
        }
        if let (RailModel::Discrete, Some(s)) = (track.model, track.supports) {
            for d in &dofs {
                if let (Some(w), Some(z)) = (d[0], d[2]) {
                    let (kp, cp) = (s.pad_stiffness, s.pad_damping);
                    entries.push((w, w, 0.0, cp, kp));
                    entries.push((w, z, 0.0, -cp, -kp));
                    entries.push((z, w, 0.0, -cp, -kp));
                    entries.push((
                        z,
                        z,
                        s.sleeper_mass,
                        cp + s.ballast_damping,
                        kp + s.ballast_stiffness,
                    ));
                }
            }
        }
        let band = entries.iter().map(|e| e.0.abs_diff(e.1)).max().unwrap_or(0);
        let mut m = BandedMatrix::zeros(n, band, band);
        let mut c = BandedMatrix::zeros(n, band, band);
        let mut k = BandedMatrix::zeros(n, band, band);
        for (i, j, me, ce, ke) in entries {
            m.add(i, j, me);
            c.add(i, j, ce);
            k.add(i, j, ke);
        }
        Ok(FixedFrameTrack {
            element,
            elements_per_bay,
            bay_m,
            side_bays,
            dofs,
            n,
            element_flexibility: settings.element_flexibility,
            m,
            c,
            k,
        })
    }

    /// Length of one bay (the sleeper spacing; the shift period of the Euler-Winkler
    /// track), m.
    pub fn bay_length_m(&self) -> f64 {
        self.bay_m
    }

    /// Element length, m.
    pub fn element_length_m(&self) -> f64 {
        self.element.length_m
    }

    /// Elements per bay.
    pub fn elements_per_bay(&self) -> usize {
        self.elements_per_bay
    }

    /// Number of DOFs.
    pub fn dof_count(&self) -> usize {
        self.n
    }

    /// Half-bandwidth of the matrices.
    pub fn band(&self) -> usize {
        self.m.kl()
    }

    /// Window length, m.
    pub fn window_length_m(&self) -> f64 {
        (self.dofs.len() - 1) as f64 * self.element.length_m
    }

    /// Mass matrix M, kg (per DOF).
    pub fn mass(&self) -> &BandedMatrix<f64> {
        &self.m
    }

    /// Damping matrix C, N s/m (per DOF).
    pub fn damping(&self) -> &BandedMatrix<f64> {
        &self.c
    }

    /// Stiffness matrix K, N/m (per DOF).
    pub fn stiffness(&self) -> &BandedMatrix<f64> {
        &self.k
    }

    /// Window coordinate (m from the rear end) of the contact bay's first node.
    fn contact_bay_start_m(&self) -> f64 {
        (self.side_bays * self.elements_per_bay) as f64 * self.element.length_m
    }

    /// The element under window coordinate `r_m`, the rail DOFs it loads, the shape
    /// functions N_w there and the in-element static flexibility (m/N).
    fn load_at(&self, r_m: f64) -> Load {
        self.load_within(r_m, 0, self.dofs.len() - 2)
    }

    /// As [`FixedFrameTrack::load_at`], on an element of the contact bay (rounding at the
    /// bay's ends cannot select a neighbour).
    fn load_in_contact_bay(&self, r_m: f64) -> Load {
        let first = self.side_bays * self.elements_per_bay;
        self.load_within(r_m, first, first + self.elements_per_bay - 1)
    }

    /// The load on the element under `r_m`, clamped to elements `first..=last`.
    fn load_within(&self, r_m: f64, first: usize, last: usize) -> Load {
        let le = self.element.length_m;
        let e = ((r_m / le).floor().max(0.0) as usize).clamp(first, last);
        let x = (r_m - e as f64 * le).clamp(0.0, le);
        Load {
            element: e,
            dofs: [
                self.dofs[e][0],
                self.dofs[e][1],
                self.dofs[e + 1][0],
                self.dofs[e + 1][1],
            ],
            shape: self.element.shape_w(x),
            flexibility: if self.element_flexibility {
                self.element.clamped_flexibility(x)
            } else {
                0.0
            },
        }
    }

    /// Map for a shift of one bay: new DOF i takes old DOF `map[i]` (None: at rest).
    pub(crate) fn shift_map(&self) -> Vec<Option<usize>> {
        let mut map = vec![None; self.n];
        let step = self.elements_per_bay;
        for (j, d) in self.dofs.iter().enumerate() {
            for q in 0..4 {
                if let Some(i) = d[q] {
                    map[i] = self.dofs.get(j + step).and_then(|s| s[q]);
                }
            }
        }
        map
    }

    /// Rail point receptance of the window (m/N) for a stationary harmonic force
    /// e^{+i omega t} on the rail `x_in_bay_m` metres past a support (for the
    /// Euler-Winkler track, past a bay boundary): N^T (K - omega^2 M + i omega C)^-1 N
    /// plus the in-element static flexibility when [`TrackSimSettings::element_flexibility`]
    /// is on. `omega` in rad/s (0 gives the static flexibility). This is the frequency
    /// domain of the very model the time stepping integrates.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] for a negative or non-finite `omega` or a
    /// non-finite position, [`DynamicsError::SingularMatrix`] if the dynamic stiffness is
    /// singular.
    pub fn rail_receptance(&self, omega: f64, x_in_bay_m: f64) -> Result<Complex64, DynamicsError> {
        if !(omega.is_finite() && omega >= 0.0) {
            return Err(DynamicsError::InvalidSetting {
                name: "omega",
                value: omega,
                allowed: "must be finite and >= 0 rad/s",
            });
        }
        if !x_in_bay_m.is_finite() {
            return Err(DynamicsError::InvalidSetting {
                name: "x_in_bay_m",
                value: x_in_bay_m,
                allowed: "must be finite",
            });
        }
        let n = self.n;
        let band = self.band();
        let mut a = BandedMatrix::<Complex64>::zeros(n, band, band);
        for i in 0..n {
            for j in i.saturating_sub(band)..(i + band + 1).min(n) {
                a.set(
                    i,
                    j,
                    Complex64::new(
                        self.k.get(i, j) - omega * omega * self.m.get(i, j),
                        omega * self.c.get(i, j),
                    ),
                );
            }
        }
        let lu = a.lu()?;
        let load = self
            .load_in_contact_bay(self.contact_bay_start_m() + x_in_bay_m.rem_euclid(self.bay_m));
        let mut b = vec![Complex64::new(0.0, 0.0); n];
        for (d, &s) in load.dofs.iter().zip(&load.shape) {
            if let Some(i) = *d {
                b[i] += s;
            }
        }
        lu.solve_in_place(&mut b);
        let mut h = Complex64::new(load.flexibility, 0.0);
        for (d, &s) in load.dofs.iter().zip(&load.shape) {
            if let Some(i) = *d {
                h += s * b[i];
            }
        }
        Ok(h)
    }
}

/// A point load on the rail: the element, its rail DOFs and the shape functions there.
struct Load {
    element: usize,
    dofs: [Option<usize>; 4],
    shape: [f64; 4],
    /// Clamped-clamped flexibility of the element at the load point, m/N (0 when off).
    flexibility: f64,
}

/// Runs the fixed-frame simulation.
///
/// The arguments are those of [`crate::simulate`], plus `static_wheel_load_n`, the static
/// wheel load P0 (N, >= 0) that the rail carries; the contact force output is the change
/// from it. With [`Contact::Hertz`] the Hertz static load is the static wheel load: give
/// `static_wheel_load_n` = 0 or the same value. Any [`crate::RailModel`] is accepted; the
/// track must carry the supports its model needs. The wheel starts over a support.
///
/// # Errors
/// As [`crate::simulate`]; [`DynamicsError::InvalidStaticLoad`] for a negative or
/// non-finite static wheel load, [`DynamicsError::InvalidSetting`] if it contradicts the
/// Hertz static load.
#[allow(clippy::too_many_arguments)]
pub fn simulate_track(
    model: &Model,
    speed: &SpeedProfile,
    length_m: f64,
    sample_rate_hz: f64,
    rail: &dyn Fn(f64) -> f64,
    wheel: &dyn Fn(f64) -> f64,
    contact: Contact,
    static_wheel_load_n: f64,
    settings: &TrackSimSettings,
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
    if !(static_wheel_load_n.is_finite() && static_wheel_load_n >= 0.0) {
        return Err(DynamicsError::InvalidStaticLoad {
            static_load_n: static_wheel_load_n,
        });
    }
    let k_h = model.track.k_h;
    let (law, p0) = match contact {
        Contact::Linear => (ContactLaw::Linear { k_h }, static_wheel_load_n),
        Contact::Hertz { static_load_n } => {
            if !(static_load_n.is_finite() && static_load_n > 0.0) {
                return Err(DynamicsError::InvalidStaticLoad { static_load_n });
            }
            if static_wheel_load_n > 0.0
                && (static_wheel_load_n - static_load_n).abs() > 1e-9 * static_load_n
            {
                return Err(DynamicsError::InvalidSetting {
                    name: "static_wheel_load_n",
                    value: static_wheel_load_n,
                    allowed: "must be 0 or equal to the Hertz contact's static load",
                });
            }
            (
                ContactLaw::Hertz {
                    k_h,
                    p0: static_load_n,
                    d0: 1.5 * static_load_n / k_h,
                },
                static_load_n,
            )
        }
    };
    let duration_s = kin.time_at(length_m);
    // As in the moving-element simulator: keep the last sample when length / speed is a
    // whole number of sample periods but rounds just below it.
    let samples_f = (duration_s * sample_rate_hz + 1e-9).floor() + 1.0;
    if samples_f.is_nan() || samples_f > MAX_SAMPLES as f64 {
        return Err(DynamicsError::TooManySamples {
            samples: samples_f,
            max: MAX_SAMPLES,
        });
    }
    let samples = samples_f as usize;

    let track = FixedFrameTrack::new(&model.track, settings)?;
    let dt = 1.0 / (sample_rate_hz * settings.substeps as f64);
    let coef = Coefficients::new(dt);
    // The rail DOFs of the contact bay's nodes, node by node (w, psi), so element e_loc of
    // the bay loads contact_dofs[2 e_loc .. 2 e_loc + 4]: the end-of-step load only ever
    // falls on these, which the stepper keeps (with the sleeper DOF between them).
    let first_node = track.side_bays * track.elements_per_bay;
    let contact_dofs: Vec<usize> = (first_node..=first_node + track.elements_per_bay)
        .flat_map(|j| [track.dofs[j][0], track.dofs[j][1]])
        .map(|d| d.expect("contact-bay nodes are interior"))
        .collect();
    let kept = contact_dofs.iter().min().copied().unwrap_or(0)
        ..contact_dofs.iter().max().map_or(0, |d| d + 1);
    let mut beam = Stepper::new(&track.m, &track.c, &track.k, coef, kept)?;
    let veh = &model.vehicle;
    let mut vehicle = VehicleStepper::new(veh.m_w, veh.m_b, veh.k1, veh.c1, coef);
    let shift_map = track.shift_map();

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

    // Window coordinate of track position x: the contact bay starts at track position
    // `bay_origin`.
    let mut bay_origin = 0.0;
    let r_start = track.contact_bay_start_m();
    let bay_m = track.bay_m;

    // Static equilibrium under P0 at position 0.
    let load0 = track.load_in_contact_bay(r_start);
    let mut contact_static = 0.0;
    if p0 > 0.0 {
        let lu = track.k.lu()?;
        let mut u0 = vec![0.0; track.n];
        for (d, &s) in load0.dofs.iter().zip(&load0.shape) {
            if let Some(i) = *d {
                u0[i] += s * p0;
            }
        }
        lu.solve_in_place(&mut u0);
        beam.set_displacement(&u0);
        contact_static = load0
            .dofs
            .iter()
            .zip(&load0.shape)
            .filter_map(|(d, s)| d.map(|i| s * u0[i]))
            .sum::<f64>()
            + load0.flexibility * p0;
    }
    let delta0 = roughness(0.0)?;
    vehicle.y = [contact_static - delta0; 2];

    let mut out = SimOutput {
        time_s: Vec::with_capacity(samples),
        position_m: Vec::with_capacity(samples),
        accel_mps2: Vec::with_capacity(samples),
        contact_force_n: Vec::with_capacity(samples),
        loss_of_contact_samples: 0,
    };
    let mut force = 0.0;
    out.time_s.push(0.0);
    out.position_m.push(0.0);
    out.accel_mps2.push(-vehicle.wheel_acceleration(force));
    out.contact_force_n.push(force);

    let report_every = samples.div_ceil(100).max(1);
    progress(0.0);
    let mut step_index: u64 = 0;
    let mut x_prev = 0.0;
    let mut start_load: Vec<(usize, f64)> = Vec::with_capacity(4);
    for k in 1..samples {
        let mut lost = false;
        for _ in 0..settings.substeps {
            step_index += 1;
            let t = step_index as f64 * dt;
            let (x, _) = kin.state(t);
            while x - bay_origin >= bay_m {
                beam.shift(&shift_map);
                bay_origin += bay_m;
            }
            // Start-of-step load in the (possibly shifted) window.
            let l0 = track.load_at(x_prev - bay_origin + r_start);
            start_load.clear();
            let f0 = p0 + force;
            for (d, &s) in l0.dofs.iter().zip(&l0.shape) {
                if let Some(i) = *d {
                    start_load.push((i, s * f0));
                }
            }
            beam.predict(&start_load);
            let dy_w = vehicle.predict(force, coef);

            let l1 = track.load_in_contact_bay(x - bay_origin + r_start);
            let e_loc = l1.element - first_node;
            let c0 = 2 * e_loc;
            let mut s_b = 0.0;
            let mut u_c = 0.0;
            for a in 0..4 {
                let i = contact_dofs[c0 + a];
                u_c += l1.shape[a] * (beam.displacement(i) + beam.predicted(i));
                for b in 0..4 {
                    s_b += l1.shape[a] * l1.shape[b] * beam.compliance(i, contact_dofs[c0 + b]);
                }
            }
            let delta = roughness(x)?;
            let s_rail = s_b + l1.flexibility;
            let d_p = vehicle.y[0] + dy_w - u_c - p0 * s_rail + delta;
            let (f, l) = law.solve(d_p, vehicle.wheel_compliance() + s_rail);
            let f1 = p0 + f;
            beam.finish(&std::array::from_fn::<_, 4, _>(|a| {
                (contact_dofs[c0 + a], l1.shape[a] * f1)
            }));
            vehicle.finish(f, coef);
            force = f;
            lost = l;
            x_prev = x;
        }
        out.push_sample(
            Sample {
                time_s: k as f64 / sample_rate_hz,
                position_m: x_prev,
                accel_mps2: -vehicle.wheel_acceleration(force),
                contact_force_n: force,
                lost_contact: lost,
            },
            step_index as f64 * dt,
        )?;
        if k % report_every == 0 {
            if !beam.is_finite() {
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
