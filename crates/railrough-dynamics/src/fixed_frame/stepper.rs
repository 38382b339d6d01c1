//! Newmark average-acceleration stepping of the fixed-frame track with a moving point load.
//!
//! The same increment form as [`crate::mem::newmark`]: with K^ = K + (2/dt) C + (4/dt^2) M,
//!
//! K^ du = f + f' - 2 K u + (4/dt) M v,  u' = u + du,  v' = (2/dt) du - v,
//!
//! where f = N_0 F_0 and f' = N_1 F_1 are the contact force spread over the DOFs of the
//! element under the wheel at the start and the end of the step. The matrices are constant
//! (the frame does not move and the track is periodic), so K^ is factorised once. The
//! end-of-step load N_1 F_1 only ever falls on the rail DOFs of the contact bay, whose
//! columns of K^-1 are computed once ([`TrackStepper::columns`]); the increment is then
//! the predictor K^-1 (f - 2 K u + (4/dt) M v) plus F_1 times a combination of four of
//! those columns, and F_1 follows from a scalar contact equation as in the moving-element
//! stepper.

use super::ldl::BandedLdl;
use crate::error::DynamicsError;
use crate::mem::banded::{BandedMatrix, RowSource};
use crate::mem::newmark::Coefficients;

/// Relative magnitude below which the entries of a column of K^-1 are left out of the
/// end-of-step update ([`TrackStepper::column_support`]).
const COLUMN_CUTOFF: f64 = 1e-30;

/// The track subsystem: the right-hand-side operator, the factorised K^ and the state.
///
/// # Kernel
/// A step is one banded matrix-vector product (the right-hand side) and one banded LDL^T
/// solve, both over every DOF; the solve's two sweeps are serial chains. For the bands of
/// the track models the product is computed row by row inside the forward sweep, as the
/// sweep reaches the row ([`BandedLdl::solve_rows`]), so its independent arithmetic fills
/// the time the chain leaves idle instead of being a separate pass over memory. The
/// operator and the state are stored as (K, M) and (u, v) pairs so that each product term
/// is one two-lane multiply.
pub(crate) struct TrackStepper {
    n: usize,
    band: usize,
    /// Row i, k = 0..=band: `op[i * (band + 1) + k]` = (-2 K(i, i - k), (4/dt) M(i, i - k)),
    /// zero where i - k < 0, followed by `band` zero rows so that row i + k exists for
    /// every row i. The matrices are symmetric, so each stored lower entry (i + k, i) also
    /// serves (i, i + k).
    op: Vec<[f64; 2]>,
    lu: BandedLdl,
    /// (displacement m or rad, velocity) per DOF, zero-padded by `band` on each side.
    state: Vec<[f64; 2]>,
    /// Predicted increment (without the end-of-step load).
    pub du: Vec<f64>,
    /// The start-of-step load per DOF, N; zero except at the loaded DOFs during `predict`.
    load: Vec<f64>,
    scratch: Vec<[f64; 2]>,
}

impl TrackStepper {
    /// A track at rest with the symmetric banded matrices M, C, K (band `band`).
    pub fn new(
        m: &BandedMatrix<f64>,
        c: &BandedMatrix<f64>,
        k: &BandedMatrix<f64>,
        coef: Coefficients,
    ) -> Result<Self, DynamicsError> {
        let n = m.n();
        let band = m.kl();
        let w = band + 1;
        let mut op = vec![[0.0; 2]; (n + band) * w];
        let mut khat = BandedMatrix::zeros(n, band, band);
        for i in 0..n {
            for j in i.saturating_sub(band)..(i + band + 1).min(n) {
                let (mij, cij, kij) = (m.get(i, j), c.get(i, j), k.get(i, j));
                khat.set(i, j, kij + coef.c_damp * cij + coef.c_mass * mij);
                if j <= i {
                    op[i * w + (i - j)] = [-2.0 * kij, coef.c_vel * mij];
                }
            }
        }
        let lu = BandedLdl::factor(&khat)?;
        Ok(TrackStepper {
            n,
            band,
            op,
            lu,
            state: vec![[0.0; 2]; n + 2 * band],
            du: vec![0.0; n],
            load: vec![0.0; n],
            scratch: vec![[0.0; 2]; n + 2 * band],
        })
    }

    /// K^-1 e_j for each DOF j of `dofs`.
    pub fn columns(&self, dofs: &[usize]) -> Vec<Vec<f64>> {
        dofs.iter()
            .map(|&j| {
                let mut z = vec![0.0; self.n];
                z[j] = 1.0;
                self.lu.solve_in_place(&mut z);
                z
            })
            .collect()
    }

    /// Displacement of DOF `i`.
    pub fn displacement(&self, i: usize) -> f64 {
        self.state[i + self.band][0]
    }

    /// Sets the displacement (velocity stays zero).
    pub fn set_displacement(&mut self, u: &[f64]) {
        let b = self.band;
        for (s, &x) in self.state[b..b + self.n].iter_mut().zip(u) {
            s[0] = x;
        }
    }

    /// Solves for the increment with the start-of-step load `load` (DOF, N) only.
    pub fn predict(&mut self, load: &[(usize, f64)]) {
        for &(i, f) in load {
            self.load[i] += f;
        }
        match self.band {
            3 => self.predict_fixed::<3>(),
            4 => self.predict_fixed::<4>(),
            5 => self.predict_fixed::<5>(),
            7 => self.predict_fixed::<7>(),
            8 => self.predict_fixed::<8>(),
            _ => {
                let rhs = TrackRhsAnyBand {
                    band: self.band,
                    op: &self.op,
                    state: &self.state,
                    load: &self.load,
                };
                for (i, r) in self.du.iter_mut().enumerate() {
                    *r = rhs.row(i);
                }
                self.lu.solve_in_place(&mut self.du);
            }
        }
        for &(i, _) in load {
            self.load[i] = 0.0;
        }
    }

    fn predict_fixed<const B: usize>(&mut self) {
        let rhs = TrackRhs::<B> {
            op: &self.op,
            state: &self.state,
            load: &self.load,
        };
        if self.n > 2 * B {
            self.lu.solve_rows::<B, _>(&rhs, &mut self.du);
        } else {
            for (i, r) in self.du.iter_mut().enumerate() {
                *r = rhs.row(i);
            }
            self.lu.solve_in_place(&mut self.du);
        }
    }

    /// The DOF range outside which every column of `columns` is below `COLUMN_CUTOFF` of
    /// its own peak magnitude.
    ///
    /// A column of K^-1 is the response within one time step to a unit load, and it decays
    /// by about e per element away from the load (the effective matrix is dominated by the
    /// rail's stiffness at the element scale and by its mass beyond). Outside this range
    /// the end-of-step load moves each DOF by less than 1e-30 of the peak increment, 14
    /// orders of magnitude below the rounding of the solve itself, so [`TrackStepper::finish`]
    /// leaves it out there.
    pub fn column_support(columns: &[Vec<f64>]) -> std::ops::Range<usize> {
        let n = columns.first().map_or(0, Vec::len);
        let mut lo = n;
        let mut hi = 0;
        for z in columns {
            let peak = z.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
            let keep = |x: &f64| x.abs() > COLUMN_CUTOFF * peak;
            if let (Some(a), Some(b)) = (z.iter().position(keep), z.iter().rposition(keep)) {
                lo = lo.min(a);
                hi = hi.max(b + 1);
            }
        }
        if lo >= hi {
            0..0
        } else {
            lo..hi
        }
    }

    /// Completes the step: du = predictor + sum_a w_a z_a with the four column weights
    /// `w` (shape function times end-of-step force, N) of the columns `z`, which hold DOFs
    /// `z_start..z_start + len` of the columns of K^-1 (the entries outside are negligible,
    /// [`TrackStepper::column_support`]).
    pub fn finish(&mut self, z: [&[f64]; 4], z_start: usize, w: [f64; 4], coef: Coefficients) {
        let n = self.n;
        let len = z[0].len();
        assert!(
            z.iter().all(|c| c.len() == len) && z_start + len <= n,
            "columns out of range"
        );
        let state = &mut self.state[self.band..self.band + n];
        let update = |s: &mut [f64; 2], du: f64| {
            s[0] += du;
            s[1] = coef.c_damp * du - s[1];
        };
        let (before, rest) = state.split_at_mut(z_start);
        let (within, after) = rest.split_at_mut(len);
        let (du_before, du_rest) = self.du.split_at(z_start);
        let (du_within, du_after) = du_rest.split_at(len);
        for (s, &du) in before.iter_mut().zip(du_before) {
            update(s, du);
        }
        let [z0, z1, z2, z3] = z;
        let [w0, w1, w2, w3] = w;
        for (i, (s, &dp)) in within.iter_mut().zip(du_within).enumerate() {
            update(s, dp + w0 * z0[i] + w1 * z1[i] + w2 * z2[i] + w3 * z3[i]);
        }
        for (s, &du) in after.iter_mut().zip(du_after) {
            update(s, du);
        }
    }

    /// Moves the state by the map `src` (new DOF i takes old DOF src[i], or zero).
    pub fn shift(&mut self, src: &[Option<usize>]) {
        let b = self.band;
        self.scratch.iter_mut().for_each(|x| *x = [0.0; 2]);
        for (i, s) in src.iter().enumerate() {
            if let Some(j) = *s {
                self.scratch[i + b] = self.state[j + b];
            }
        }
        std::mem::swap(&mut self.state, &mut self.scratch);
    }

    /// True if the whole state is finite.
    pub fn is_finite(&self) -> bool {
        self.state.iter().flatten().all(|x| x.is_finite())
    }
}

/// The right-hand side f - 2 K u + (4/dt) M v of the increment equation for band B.
struct TrackRhs<'a, const B: usize> {
    op: &'a [[f64; 2]],
    state: &'a [[f64; 2]],
    load: &'a [f64],
}

impl<const B: usize> RowSource for TrackRhs<'_, B> {
    #[inline(always)]
    fn row(&self, i: usize) -> f64 {
        let w = B + 1;
        // Rows i..=i + B of the operator and the padded state of DOFs i - B..=i + B.
        let o = &self.op[i * w..(i + B + 1) * w];
        let s = &self.state[i..i + 2 * B + 1];
        let mut lo = [o[0][0] * s[B][0], o[0][1] * s[B][1]];
        let mut hi = [0.0; 2];
        for k in 1..=B {
            let a = o[k];
            let b = o[k * w + k];
            lo = [lo[0] + a[0] * s[B - k][0], lo[1] + a[1] * s[B - k][1]];
            hi = [hi[0] + b[0] * s[B + k][0], hi[1] + b[1] * s[B + k][1]];
        }
        (lo[0] + hi[0]) + (lo[1] + hi[1]) + self.load[i]
    }
}

/// [`TrackRhs`] for a band without a dedicated kernel.
struct TrackRhsAnyBand<'a> {
    band: usize,
    op: &'a [[f64; 2]],
    state: &'a [[f64; 2]],
    load: &'a [f64],
}

impl RowSource for TrackRhsAnyBand<'_> {
    fn row(&self, i: usize) -> f64 {
        let b = self.band;
        let w = b + 1;
        let mut r = self.load[i];
        for k in 0..=b {
            let a = self.op[i * w + k];
            let below = self.state[i + b - k];
            r += a[0] * below[0] + a[1] * below[1];
            if k > 0 {
                let c = self.op[(i + k) * w + k];
                let above = self.state[i + b + k];
                r += c[0] * above[0] + c[1] * above[1];
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_support_keeps_every_entry_above_the_cutoff() {
        // Columns decaying geometrically (by 8 per DOF) from their peaks at DOFs 40 and 45:
        // kept are the DOFs within 33 of a peak, where the entries exceed 1e-30 of it
        // (8^-33 = 1.6e-30, 8^-34 = 2.0e-31).
        let n = 100;
        let column = |peak: usize, size: f64| -> Vec<f64> {
            (0..n)
                .map(|i: usize| size * 8f64.powi(-(i.abs_diff(peak) as i32)))
                .collect()
        };
        let columns = vec![column(40, 1e-9), column(45, -3.0)];
        assert_eq!(TrackStepper::column_support(&columns), 7..79);
        // Nothing below the cutoff: the whole range.
        assert_eq!(TrackStepper::column_support(&[vec![1.0; 7]]), 0..7);
    }
}
