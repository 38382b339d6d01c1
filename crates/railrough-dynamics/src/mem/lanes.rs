//! Newmark average-acceleration stepping of a banded structure (the moving-element beam,
//! the fixed-frame track window) under point loads, shared by both simulators.
//!
//! With K^ = K + (2/dt) C + (4/dt^2) M the increment of a step solves
//!
//! K^ du = f + f' - 2 K u + (4/dt) M v,  u' = u + du,  v' = (2/dt) du - v,
//!
//! where f and f' are the loads at the start and the end of the step (see
//! [`crate::mem::newmark`]). The end-of-step load F' N' is unknown until the contact
//! equation is solved, and it only ever falls on a few *kept* DOFs (the contact DOF of the
//! moving-element beam, the rail DOFs of the contact bay of the fixed-frame track). So a
//! step is split in two: [`Stepper::predict`] solves with f only and gives the predicted
//! increment and the compliance K^-1 at the kept DOFs, from which the caller solves the
//! contact equation for F'; [`Stepper::finish`] adds F' K^-1 N' and updates the state.
//!
//! # Kernel
//! K^ is eliminated in two lanes that meet in a separator holding the kept DOFs
//! ([`TwistedFactors`]). A step is then three passes over the lanes, each handling the top
//! and the bottom lane together, two numbers per operation: the right-hand side (the
//! operator and the state are stored in the lanes' order, so each product term is two
//! two-lane multiplies, for K u and M v), the forward sweep, and the backward sweep fused
//! with the state update. The end-of-step load changes only the separator's solution (a
//! load on separator rows does not enter the lanes' forward sweep), by F' times columns of
//! the separator block of K^-1, before the backward sweep: the increment of the end-of-step
//! load is exact everywhere without a pass of its own.
//!
//! Where the two-lane factors do not exist (a matrix too small for two lanes) or do not
//! reproduce the pivoted LU to 1e-10, a reference stepper with the pivoted LU and the
//! columns of K^-1 at the kept DOFs does the same step.

use crate::error::DynamicsError;
use crate::mem::banded::{BandedLu, BandedMatrix};
use crate::mem::newmark::Coefficients;
use crate::mem::twisted::{Slot, TwistedFactors};
use std::ops::Range;

/// The Newmark stepper of a banded structure with loads at kept DOFs.
pub(crate) enum Stepper {
    Lanes(Box<LaneStepper>),
    Reference(Box<ReferenceStepper>),
}

impl Stepper {
    /// A structure at rest with the banded matrices M, C, K (kl = ku = band) whose
    /// end-of-step loads fall on the DOFs `kept`.
    ///
    /// # Errors
    /// [`DynamicsError::SingularMatrix`] if K^ is singular.
    pub fn new(
        m: &BandedMatrix<f64>,
        c: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        coef: Coefficients,
        kept: Range<usize>,
    ) -> Result<Self, DynamicsError> {
        let khat = effective(m, c, k, coef);
        let lu = khat.lu()?;
        let columns: Vec<Vec<f64>> = kept
            .clone()
            .map(|j| {
                let mut e = vec![0.0; m.n()];
                e[j] = 1.0;
                lu.solve_in_place(&mut e);
                e
            })
            .collect();
        if let Some(f) = TwistedFactors::factor(&khat, kept.clone()) {
            // The unpivoted factors must reproduce the pivoted solve of the kept columns to
            // 1e-10 of their peaks (a solve of these well-conditioned matrices is good to
            // about 1e-15), else they are not used.
            let good = kept.clone().zip(&columns).all(|(j, z)| {
                let mut e = vec![0.0; m.n()];
                e[j] = 1.0;
                f.solve_in_place(&mut e);
                let peak = z.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
                let worst = z
                    .iter()
                    .zip(&e)
                    .fold(0.0_f64, |a, (p, q)| a.max((p - q).abs()));
                worst <= 1e-10 * peak
            });
            if good {
                return Ok(Stepper::Lanes(Box::new(LaneStepper::new(
                    m, k, coef, f, kept,
                ))));
            }
        }
        Ok(Stepper::reference(m, k, coef, lu, kept, columns))
    }

    /// The reference stepper with the pivoted factors `lu` of K^ and its `columns` at the
    /// kept DOFs.
    fn reference(
        m: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        coef: Coefficients,
        lu: BandedLu<f64>,
        kept: Range<usize>,
        columns: Vec<Vec<f64>>,
    ) -> Self {
        Stepper::Reference(Box::new(ReferenceStepper {
            m: m.clone(),
            k: k.clone(),
            coef,
            lu,
            kept,
            columns,
            u: vec![0.0; m.n()],
            v: vec![0.0; m.n()],
            du: vec![0.0; m.n()],
        }))
    }

    /// Replaces the matrices (a new speed of the moving-element beam), keeping the state.
    ///
    /// # Errors
    /// As [`Stepper::new`].
    pub fn set_matrices(
        &mut self,
        m: &BandedMatrix<f64>,
        c: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        coef: Coefficients,
    ) -> Result<(), DynamicsError> {
        let (u, v) = self.state();
        let mut next = Stepper::new(m, c, k, coef, self.kept())?;
        next.set_state(&u, &v);
        *self = next;
        Ok(())
    }

    fn kept(&self) -> Range<usize> {
        match self {
            Stepper::Lanes(s) => s.kept.clone(),
            Stepper::Reference(s) => s.kept.clone(),
        }
    }

    /// Solves for the increment with the start-of-step loads `load` (DOF, N) only.
    pub fn predict(&mut self, load: &[(usize, f64)]) {
        match self {
            Stepper::Lanes(s) => s.predict(load),
            Stepper::Reference(s) => s.predict(load),
        }
    }

    /// The predicted increment of kept DOF `d` (m or rad).
    ///
    /// # Panics
    /// If `d` is not a kept DOF.
    pub fn predicted(&self, d: usize) -> f64 {
        match self {
            Stepper::Lanes(s) => s.sep_x[s.separator_row(d)],
            Stepper::Reference(s) => {
                assert!(s.kept.contains(&d), "not a kept DOF");
                s.du[d]
            }
        }
    }

    /// K^-1 (a, b) for kept DOFs a and b: the increment of a per unit end-of-step load on
    /// b, m/N.
    ///
    /// # Panics
    /// If a or b is not a kept DOF.
    pub fn compliance(&self, a: usize, b: usize) -> f64 {
        match self {
            Stepper::Lanes(s) => {
                s.g[s.separator_row(a) * s.f.separator_rows() + s.separator_row(b)]
            }
            Stepper::Reference(s) => {
                assert!(s.kept.contains(&a), "not a kept DOF");
                s.columns[b - s.kept.start][a]
            }
        }
    }

    /// Completes the step with the end-of-step loads `load` (kept DOF, N).
    ///
    /// # Panics
    /// If a load is not on a kept DOF.
    pub fn finish(&mut self, load: &[(usize, f64)]) {
        match self {
            Stepper::Lanes(s) => s.finish(load),
            Stepper::Reference(s) => s.finish(load),
        }
    }

    /// Displacement of DOF `d` (m or rad).
    pub fn displacement(&self, d: usize) -> f64 {
        match self {
            Stepper::Lanes(s) => s.get(d)[0],
            Stepper::Reference(s) => s.u[d],
        }
    }

    /// (u, v) in DOF order.
    fn state(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            Stepper::Lanes(s) => {
                let n = s.f.n();
                (
                    (0..n).map(|d| s.get(d)[0]).collect(),
                    (0..n).map(|d| s.get(d)[1]).collect(),
                )
            }
            Stepper::Reference(s) => (s.u.clone(), s.v.clone()),
        }
    }

    fn set_state(&mut self, u: &[f64], v: &[f64]) {
        match self {
            Stepper::Lanes(s) => {
                for (d, (&a, &b)) in u.iter().zip(v).enumerate() {
                    s.set(d, [a, b]);
                }
                s.refresh_padding();
            }
            Stepper::Reference(s) => {
                s.u.copy_from_slice(u);
                s.v.copy_from_slice(v);
            }
        }
    }

    /// Sets the displacement (the velocity is kept).
    pub fn set_displacement(&mut self, u: &[f64]) {
        let (_, v) = self.state();
        self.set_state(u, &v);
    }

    /// Moves the state by the map `src` (new DOF i takes old DOF src[i], or rest).
    pub fn shift(&mut self, src: &[Option<usize>]) {
        let (u, v) = self.state();
        let pick =
            |x: &[f64]| -> Vec<f64> { src.iter().map(|s| s.map_or(0.0, |j| x[j])).collect() };
        self.set_state(&pick(&u), &pick(&v));
    }

    /// True if the whole state is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Stepper::Lanes(s) => {
                s.state.iter().flatten().flatten().all(|x| x.is_finite())
                    && s.sep_state.iter().flatten().all(|x| x.is_finite())
            }
            Stepper::Reference(s) => s.u.iter().chain(&s.v).all(|x| x.is_finite()),
        }
    }
}

/// K^ = K + (2/dt) C + (4/dt^2) M.
fn effective(
    m: &BandedMatrix<f64>,
    c: &BandedMatrix<f64>,
    k: &BandedMatrix<f64>,
    coef: Coefficients,
) -> BandedMatrix<f64> {
    let (n, b) = (m.n(), m.kl());
    let mut khat = BandedMatrix::zeros(n, b, b);
    for i in 0..n {
        for j in i.saturating_sub(b)..(i + b + 1).min(n) {
            khat.set(
                i,
                j,
                k.get(i, j) + coef.c_damp * c.get(i, j) + coef.c_mass * m.get(i, j),
            );
        }
    }
    khat
}

/// The two-lane stepper.
pub(crate) struct LaneStepper {
    f: TwistedFactors,
    kept: Range<usize>,
    /// Lane row i, e = 0..=2 b: `op[i * (2 b + 1) + e]` = [-2 K, (4/dt) M] between the lane
    /// row and the lane row i + e - b of the same lane, each as a lane pair (zero outside
    /// the matrix).
    op: Vec<[[f64; 2]; 2]>,
    /// Separator row r: (slot of DOF j, -2 K(r, j), (4/dt) M(r, j)).
    sep_op: Vec<Vec<(Slot, f64, f64)>>,
    /// Lane row i at `state[i + b]` as [u, v], each a lane pair; b rows of rest before the
    /// lanes' first rows and b rows after their last, which hold the separator's DOFs next
    /// to each lane.
    state: Vec<[[f64; 2]; 2]>,
    /// Separator row r: (u, v).
    sep_state: Vec<[f64; 2]>,
    /// The lanes' right-hand side, then forward values.
    x: Vec<[f64; 2]>,
    /// The separator's right-hand side, then its increment.
    sep_x: Vec<f64>,
    /// Separator block of K^-1, row major.
    g: Vec<f64>,
    c_damp: f64,
}

impl LaneStepper {
    fn new(
        m: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        coef: Coefficients,
        f: TwistedFactors,
        kept: Range<usize>,
    ) -> Self {
        let (n, b, h, s) = (f.n(), f.band(), f.lane_rows(), f.separator_rows());
        let w = 2 * b + 1;
        let pair = |d: usize, j: usize| [-2.0 * k.get(d, j), coef.c_vel * m.get(d, j)];
        let mut op = vec![[[0.0; 2]; 2]; h * w];
        for i in 0..h {
            for e in 0..w {
                for lane in 0..2 {
                    // Lane row i + e - b of this lane; the bottom lane runs down the DOFs.
                    let (d, j) = if lane == 0 {
                        (i, (i + e).checked_sub(b))
                    } else {
                        (n - 1 - i, (n - 1 - i + b).checked_sub(e))
                    };
                    if let Some(j) = j.filter(|&j| j < n) {
                        let p = pair(d, j);
                        op[i * w + e][0][lane] = p[0];
                        op[i * w + e][1][lane] = p[1];
                    }
                }
            }
        }
        let sep_op = (0..s)
            .map(|r| {
                let d = h + r;
                (d - b..=d + b)
                    .map(|j| {
                        let p = pair(d, j);
                        (f.slot(j), p[0], p[1])
                    })
                    .collect()
            })
            .collect();
        let g = f.separator_inverse();
        LaneStepper {
            kept,
            op,
            sep_op,
            state: vec![[[0.0; 2]; 2]; h + 2 * b],
            sep_state: vec![[0.0; 2]; s],
            x: vec![[0.0; 2]; h],
            sep_x: vec![0.0; s],
            g,
            c_damp: coef.c_damp,
            f,
        }
    }

    /// Separator row of kept DOF `d`.
    fn separator_row(&self, d: usize) -> usize {
        assert!(self.kept.contains(&d), "not a kept DOF");
        match self.f.slot(d) {
            Slot::Separator(r) => r,
            Slot::Lane(..) => unreachable!("the separator holds the kept DOFs"),
        }
    }

    /// (u, v) of DOF d.
    fn get(&self, d: usize) -> [f64; 2] {
        let b = self.f.band();
        match self.f.slot(d) {
            Slot::Lane(i, lane) => {
                let st = self.state[i + b];
                [st[0][lane], st[1][lane]]
            }
            Slot::Separator(r) => self.sep_state[r],
        }
    }

    /// Sets (u, v) of DOF d (the padding rows are refreshed by the caller).
    fn set(&mut self, d: usize, uv: [f64; 2]) {
        let b = self.f.band();
        match self.f.slot(d) {
            Slot::Lane(i, lane) => {
                self.state[i + b][0][lane] = uv[0];
                self.state[i + b][1][lane] = uv[1];
            }
            Slot::Separator(r) => self.sep_state[r] = uv,
        }
    }

    /// Copies the separator's DOFs next to each lane into the padding rows after the
    /// lanes: lane row h + q is DOF h + q (top) and DOF h + s - 1 - q (bottom).
    fn refresh_padding(&mut self) {
        let (b, h, s) = (self.f.band(), self.f.lane_rows(), self.f.separator_rows());
        for q in 0..b {
            let (t, bt) = (self.sep_state[q], self.sep_state[s - 1 - q]);
            self.state[h + b + q] = [[t[0], bt[0]], [t[1], bt[1]]];
        }
    }

    fn predict(&mut self, load: &[(usize, f64)]) {
        let b = self.f.band();
        match b {
            3 => rhs_lanes::<7>(&self.op, &self.state, &mut self.x),
            4 => rhs_lanes::<9>(&self.op, &self.state, &mut self.x),
            7 => rhs_lanes::<15>(&self.op, &self.state, &mut self.x),
            _ => rhs_lanes_any(2 * b + 1, &self.op, &self.state, &mut self.x),
        }
        for (xr, row) in self.sep_x.iter_mut().zip(&self.sep_op) {
            *xr = row
                .iter()
                .map(|&(slot, k2, mv)| {
                    let uv = match slot {
                        Slot::Lane(i, lane) => {
                            let st = self.state[i + b];
                            [st[0][lane], st[1][lane]]
                        }
                        Slot::Separator(r) => self.sep_state[r],
                    };
                    k2 * uv[0] + mv * uv[1]
                })
                .sum();
        }
        for &(d, f) in load {
            match self.f.slot(d) {
                Slot::Lane(i, lane) => self.x[i][lane] += f,
                Slot::Separator(r) => self.sep_x[r] += f,
            }
        }
        match b {
            3 => self.f.forward_lanes_fixed::<3>(&mut self.x),
            4 => self.f.forward_lanes_fixed::<4>(&mut self.x),
            7 => self.f.forward_lanes_fixed::<7>(&mut self.x),
            _ => self.f.forward_lanes(&mut self.x),
        }
        self.f.solve_separator(&self.x, &mut self.sep_x);
    }

    fn finish(&mut self, load: &[(usize, f64)]) {
        let s = self.f.separator_rows();
        for &(d, f) in load {
            let q = self.separator_row(d);
            for (xr, g) in self.sep_x.iter_mut().zip(self.g[q..].iter().step_by(s)) {
                *xr += g * f;
            }
        }
        let c = self.c_damp;
        match self.f.band() {
            3 => self
                .f
                .backward_lanes_update::<3>(&mut self.x, &self.sep_x, &mut self.state, c),
            4 => self
                .f
                .backward_lanes_update::<4>(&mut self.x, &self.sep_x, &mut self.state, c),
            7 => self
                .f
                .backward_lanes_update::<7>(&mut self.x, &self.sep_x, &mut self.state, c),
            b => {
                self.f.backward_lanes(&mut self.x, &self.sep_x);
                for (xi, st) in self.x.iter().zip(&mut self.state[b..]) {
                    let [pu, pv] = *st;
                    *st = [
                        [pu[0] + xi[0], pu[1] + xi[1]],
                        [c * xi[0] - pv[0], c * xi[1] - pv[1]],
                    ];
                }
            }
        }
        for (st, &du) in self.sep_state.iter_mut().zip(&self.sep_x) {
            *st = [st[0] + du, c * du - st[1]];
        }
        self.refresh_padding();
    }
}

/// The lanes' right-hand side -2 K u + (4/dt) M v into `x`, for operator rows of width W
/// (2 b + 1) and the padded state.
#[inline(always)]
fn rhs_lanes<const W: usize>(op: &[[[f64; 2]; 2]], state: &[[[f64; 2]; 2]], x: &mut [[f64; 2]]) {
    for ((o, s), xi) in op.chunks_exact(W).zip(state.windows(W)).zip(x.iter_mut()) {
        // Two partial sums (K u and M v), each a chain of W additions: the rows are
        // independent, and a tree of the terms measured slower (it keeps more registers).
        let mut ku = [0.0; 2];
        let mut mv = [0.0; 2];
        for e in 0..W {
            ku = [
                ku[0] + o[e][0][0] * s[e][0][0],
                ku[1] + o[e][0][1] * s[e][0][1],
            ];
            mv = [
                mv[0] + o[e][1][0] * s[e][1][0],
                mv[1] + o[e][1][1] * s[e][1][1],
            ];
        }
        *xi = [ku[0] + mv[0], ku[1] + mv[1]];
    }
}

/// [`rhs_lanes`] for any width.
fn rhs_lanes_any(w: usize, op: &[[[f64; 2]; 2]], state: &[[[f64; 2]; 2]], x: &mut [[f64; 2]]) {
    for ((o, s), xi) in op.chunks_exact(w).zip(state.windows(w)).zip(x.iter_mut()) {
        let mut acc = [0.0; 2];
        for (oe, se) in o.iter().zip(s) {
            for lane in 0..2 {
                acc[lane] += oe[0][lane] * se[0][lane] + oe[1][lane] * se[1][lane];
            }
        }
        *xi = acc;
    }
}

/// The same step with the pivoted LU and the columns of K^-1 at the kept DOFs.
pub(crate) struct ReferenceStepper {
    m: BandedMatrix<f64>,
    k: BandedMatrix<f64>,
    coef: Coefficients,
    lu: BandedLu<f64>,
    kept: Range<usize>,
    /// K^-1 e_j for the kept DOFs j.
    columns: Vec<Vec<f64>>,
    u: Vec<f64>,
    v: Vec<f64>,
    du: Vec<f64>,
}

impl ReferenceStepper {
    fn predict(&mut self, load: &[(usize, f64)]) {
        let n = self.u.len();
        let mut ku = vec![0.0; n];
        let mut mv = vec![0.0; n];
        self.k.mul_vec(&self.u, &mut ku);
        self.m.mul_vec(&self.v, &mut mv);
        for ((r, a), b) in self.du.iter_mut().zip(&ku).zip(&mv) {
            *r = -2.0 * a + self.coef.c_vel * b;
        }
        for &(d, f) in load {
            self.du[d] += f;
        }
        self.lu.solve_in_place(&mut self.du);
    }

    fn finish(&mut self, load: &[(usize, f64)]) {
        for &(d, f) in load {
            assert!(self.kept.contains(&d), "not a kept DOF");
            for (x, z) in self.du.iter_mut().zip(&self.columns[d - self.kept.start]) {
                *x += f * z;
            }
        }
        let c = self.coef.c_damp;
        for ((u, v), &du) in self.u.iter_mut().zip(&mut self.v).zip(&self.du) {
            *u += du;
            *v = c * du - *v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed_frame::{FixedFrameTrack, TrackSimSettings};
    use crate::mem::{MemBeam, SimSettings};
    use crate::model::{Model, RailModel, RailShear, Supports, Track};

    /// Steps `fast` and a reference stepper on the same matrices side by side for `steps`
    /// steps: a start-of-step load on a DOF of a lane and on a kept DOF, an end-of-step
    /// load on two kept DOFs from a contact-like spring on the predicted increment, and the
    /// shift `map` every 500 steps if given. The two solve the same equations in
    /// different orders; the stepper accepts two-lane factors whose kept columns agree with
    /// the pivoted ones to 1e-10 of their peaks, and the loads here (a moment on a rotation
    /// DOF, loads near a clamped end) make the increments cancel more than a simulation
    /// does, so the bound is 1e-9 of the peak (the simulators agree with the former
    /// natural-order solves to 1e-12 of the peak acceleration).
    fn compare(
        m: &BandedMatrix<f64>,
        c: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        kept: Range<usize>,
        lane_dof: usize,
        map: Option<Vec<Option<usize>>>,
        steps: usize,
    ) {
        let coef = Coefficients::new(1.0 / 51_200.0);
        let n = m.n();
        let mut fast = Stepper::new(m, c, k, coef, kept.clone()).expect("regular");
        assert!(
            matches!(fast, Stepper::Lanes(_)),
            "the two-lane stepper is used"
        );
        let khat = effective(m, c, k, coef);
        let lu = khat.lu().expect("regular");
        let columns = kept
            .clone()
            .map(|j| {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                lu.solve_in_place(&mut e);
                e
            })
            .collect();
        let mut slow = Stepper::reference(m, k, coef, lu, kept.clone(), columns);
        let (a, b) = (kept.start, kept.end - 1);
        let spring = 0.5 / fast.compliance(a, a);
        let (mut peak, mut dpeak) = (0.0_f64, 0.0_f64);
        for step in 0..steps {
            if let Some(map) = map.as_ref().filter(|_| step % 500 == 499) {
                fast.shift(map);
                slow.shift(map);
            }
            let t = step as f64 * 0.01;
            let start = [(lane_dof, 1e3 * t.sin()), (a, 2e3 * (1.3 * t).cos())];
            fast.predict(&start);
            slow.predict(&start);
            for d in kept.clone() {
                let p = slow.predicted(d);
                dpeak = dpeak.max(p.abs());
                assert!(
                    (fast.predicted(d) - p).abs() <= 1e-9 * dpeak,
                    "step {step} dof {d}: {} {p} peak {dpeak}",
                    fast.predicted(d)
                );
                for e in kept.clone() {
                    // |K^-1 (d, e)| <= sqrt(K^-1 (d, d) K^-1 (e, e)) (K^'s symmetric part is
                    // positive definite): the scale for DOFs of different units.
                    let g = slow.compliance(d, e);
                    let scale = (slow.compliance(d, d) * slow.compliance(e, e)).sqrt();
                    let err = (fast.compliance(d, e) - g).abs();
                    assert!(
                        err <= 1e-12 * scale,
                        "K^-1 ({d}, {e}): {err:e} of {scale:e}"
                    );
                }
            }
            let f = -spring * (slow.displacement(a) + slow.predicted(a));
            let end = [(a, f), (b, 0.5 * f)];
            fast.finish(&end);
            slow.finish(&end);
            peak = (0..n).fold(peak, |p, d| p.max(slow.displacement(d).abs()));
        }
        assert!(peak > 0.0);
        let (uf, vf) = fast.state();
        let (us, vs) = slow.state();
        let vpeak = vs.iter().fold(0.0_f64, |p, x| p.max(x.abs()));
        for d in 0..n {
            assert!((uf[d] - us[d]).abs() <= 1e-9 * peak, "u at DOF {d}");
            assert!((vf[d] - vs[d]).abs() <= 1e-9 * vpeak, "v at DOF {d}");
        }
        assert!(fast.is_finite() && slow.is_finite());
    }

    #[test]
    fn two_lane_stepper_matches_the_pivoted_reference() {
        // The moving-element beam (band 3, not symmetric) at 30 m/s, contact DOF kept.
        let track = Model::table1().track;
        let beam = MemBeam::new(&track, 30.0, &SimSettings::default()).expect("valid");
        let c = beam.contact_dof();
        compare(&beam.m, &beam.c, &beam.k, c..c + 1, 20, None, 3000);
        // The fixed-frame windows of a discrete (band 4) and a two-layer (band 7) track with
        // a Timoshenko rail, about a bay's DOFs kept in the middle, shifted by one bay.
        let supports = Supports {
            spacing: 0.6,
            pad_stiffness: 300.0e6,
            pad_damping: 30.0e3,
            sleeper_mass: 140.0,
            ballast_stiffness: 60.0e6,
            ballast_damping: 50.0e3,
        };
        let shear = Some(RailShear {
            kappa_ga: 2.5e8,
            rho_i: 0.24,
        });
        let settings = TrackSimSettings {
            half_length_m: 4.0,
            absorber_length_m: 2.0,
            ..TrackSimSettings::default()
        };
        for model in [RailModel::Discrete, RailModel::TwoLayer] {
            let t = Track::layered(model, 1.35e9, 60.2, 6.42e6, shear, supports);
            let w = FixedFrameTrack::new(&t, &settings).expect("valid");
            let n = w.dof_count();
            let kept = n / 2 - 13..n / 2 + 13;
            let map = Some(w.shift_map());
            compare(w.mass(), w.damping(), w.stiffness(), kept, 7, map, 2000);
        }
    }
}
