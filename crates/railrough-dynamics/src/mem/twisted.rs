//! Two-lane elimination of a banded matrix for the time-stepping kernels.
//!
//! A banded solve is two serial chains (each row of the forward sweep needs the row before
//! it, each row of the backward sweep the row after), so a time step of a simulator costs
//! about the latency of one multiply and one subtraction per DOF and per sweep, whatever
//! the processor's width. Here the rows are eliminated in an order that makes two
//! independent chains of half the length that run side by side:
//!
//! - the *top lane*, rows 0..h, from the top down;
//! - the *bottom lane*, rows n-1 down to n-h, from the bottom up;
//! - the *separator*, the s = n - 2h rows between them (s >= b, the band, so the lanes do
//!   not touch each other), last.
//!
//! Each lane is an ordinary banded block and is eliminated towards the separator, so
//! Gaussian elimination in that order makes no fill outside the band: row i of the top
//! lane and row n-1-i of the bottom lane have the same shape and are computed together,
//! two numbers per operation, stored side by side as a *lane pair* `[top, bottom]`. Only the
//! separator's rows see both lanes. The solve is the elimination of the same order applied
//! to the right-hand side; it is exact (the factors are those of a symmetric reordering of
//! the matrix) and agrees with a solve in the natural order to rounding.
//!
//! The separator can be made wider than the band so that it holds given rows (the contact
//! DOFs of a simulator): a load on separator rows only changes the separator's part of the
//! forward sweep, so the solution for such a load can be added to the separator before the
//! backward sweep ([`TwistedFactors::separator_inverse`]).
//!
//! There are no row interchanges, so this is for the matrices of the simulators, whose
//! symmetric parts are positive definite: elimination in any symmetric order then has
//! positive pivots and no growth to speak of. [`TwistedFactors::factor`] refuses a matrix
//! with a pivot that is not finite and positive, and the callers check the factors against
//! the pivoted [`super::banded::BandedLu`].

use super::banded::BandedMatrix;
use std::ops::Range;

/// The most separator rows: the reordered matrix is stored with a band of about s + 2 b
/// and the separator's solve costs about s (s + 2 b) per right-hand side, so a wider
/// separator (more than about 60 elements per sleeper bay on the discrete track of the
/// fixed-frame simulator, 30 on the two-layer track) is left to the callers' pivoted
/// solve.
pub(crate) const MAX_SEPARATOR_ROWS: usize = 128;

/// Where a DOF of the matrix sits in the two-lane order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Slot {
    /// Lane row i, lane 0 (top, DOF i) or 1 (bottom, DOF n-1-i).
    Lane(usize, usize),
    /// Separator row r (DOF h + r).
    Separator(usize),
}

/// The factors of a banded matrix eliminated in two lanes and a separator.
#[derive(Debug, Clone)]
pub(crate) struct TwistedFactors {
    n: usize,
    /// Half-bandwidth b of the matrix (kl = ku = b).
    b: usize,
    /// Rows per lane, h.
    h: usize,
    /// Separator rows, s.
    s: usize,
    /// Lane row i, k = 1..=b: `lower[i * b + k - 1]` = the multipliers L of the lane rows k
    /// before it (zero before the lane's start), both lanes.
    lower: Vec<[f64; 2]>,
    /// Lane row i, k = 1..=b: `upper[i * b + k - 1]` = U with the lane row k after it,
    /// divided by the row's pivot (zero where that row is in the separator; those entries
    /// are in `lane_to_separator`), both lanes.
    upper: Vec<[f64; 2]>,
    /// 1 / pivot of lane row i, both lanes.
    inv_pivot: Vec<[f64; 2]>,
    /// Separator row r: (index into the flattened lane pairs, L(r, q) x pivot(q)) for the
    /// lane rows q it was eliminated with; applied to the pivot-scaled forward values.
    separator_from_lanes: Vec<Vec<(usize, f64)>>,
    /// Separator row r: (earlier separator row q, L(r, q) x pivot(q)).
    separator_lower: Vec<Vec<(usize, f64)>>,
    /// Separator row r: (later separator row q, U(r, q) / pivot(r)).
    separator_upper: Vec<Vec<(usize, f64)>>,
    /// 1 / pivot of separator row r.
    separator_inv_pivot: Vec<f64>,
    /// (index into the flattened lane pairs, separator row r, U(q, r) / pivot(q)).
    lane_to_separator: Vec<(usize, usize, f64)>,
}

impl TwistedFactors {
    /// Factorises `a` (kl = ku) in the two-lane order, with a separator that holds the rows
    /// `keep` (an empty range: the narrowest separator); None if a pivot is not finite and
    /// positive, the matrix is too small for two lanes of at least b rows, or the separator
    /// would need more than [`MAX_SEPARATOR_ROWS`] rows.
    pub fn factor(a: &BandedMatrix<f64>, keep: Range<usize>) -> Option<Self> {
        let n = a.n();
        let b = a.kl();
        if a.ku() != b || b == 0 || keep.end > n {
            return None;
        }
        // The narrowest separator of at least b rows that holds `keep` and leaves lanes of
        // the same length.
        let (lo, hi) = if keep.is_empty() {
            (n, 0)
        } else {
            (keep.start, keep.end)
        };
        let s = (b..=n).find(|&s| {
            let h = (n - s) / 2;
            (n - s) % 2 == 0 && h <= lo && h + s >= hi
        })?;
        let h = (n - s) / 2;
        if h < b || s > MAX_SEPARATOR_ROWS {
            return None;
        }
        let slot = |d: usize| -> Slot {
            if d < h {
                Slot::Lane(d, 0)
            } else if d >= h + s {
                Slot::Lane(n - 1 - d, 1)
            } else {
                Slot::Separator(d - h)
            }
        };
        // Position in the elimination order: lane row i at 2 i + lane, separator row r at
        // 2 h + r.
        let pos = |d: usize| -> usize {
            match slot(d) {
                Slot::Lane(i, lane) => 2 * i + lane,
                Slot::Separator(r) => 2 * h + r,
            }
        };
        let mut dof = vec![0usize; n];
        for d in 0..n {
            dof[pos(d)] = d;
        }
        // Half-bandwidth of the reordered matrix.
        let mut w = 0usize;
        for d in 0..n {
            for e in d..(d + b + 1).min(n) {
                w = w.max(pos(d).abs_diff(pos(e)));
            }
        }
        // The reordered matrix, row p: m[p * width + (q + w - p)] = A(dof p, dof q).
        let width = 2 * w + 1;
        let mut m = vec![0.0; n * width];
        for d in 0..n {
            for e in d.saturating_sub(b)..(d + b + 1).min(n) {
                let (p, q) = (pos(d), pos(e));
                m[p * width + (q + w - p)] = a.get(d, e);
            }
        }
        // Gaussian elimination without interchanges; L's multipliers replace the entries
        // they eliminate. The fill stays within the band.
        for p in 0..n {
            let pivot = m[p * width + w];
            if !(pivot.is_finite() && pivot > 0.0) {
                return None;
            }
            let last = (p + w).min(n - 1);
            for q in p + 1..=last {
                let lqp = m[q * width + (p + w - q)] / pivot;
                if lqp == 0.0 {
                    continue;
                }
                m[q * width + (p + w - q)] = lqp;
                for r in p + 1..=last {
                    let upr = m[p * width + (r + w - p)];
                    m[q * width + (r + w - q)] -= lqp * upr;
                }
            }
        }
        let entry = |p: usize, q: usize| -> f64 {
            if p.abs_diff(q) > w {
                0.0
            } else {
                m[p * width + (q + w - p)]
            }
        };
        let pivot = |p: usize| m[p * width + w];

        let mut lower = vec![[0.0; 2]; h * b];
        let mut upper = vec![[0.0; 2]; h * b];
        let mut inv_pivot = vec![[0.0; 2]; h];
        let mut lane_to_separator = Vec::new();
        for i in 0..h {
            for lane in 0..2 {
                let p = 2 * i + lane;
                inv_pivot[i][lane] = 1.0 / pivot(p);
                for q in p.saturating_sub(w)..p {
                    let l = entry(p, q);
                    // The lane's own rows are 2 (i - k) + lane; anything else must be zero.
                    let k = (p - q) / 2;
                    if (p - q) % 2 == 0 && (1..=b).contains(&k) {
                        lower[i * b + k - 1][lane] = l;
                    } else if l != 0.0 {
                        return None;
                    }
                }
                for q in p + 1..(p + w + 1).min(n) {
                    let u = entry(p, q) / pivot(p);
                    let k = (q - p) / 2;
                    if q >= 2 * h {
                        if u != 0.0 {
                            lane_to_separator.push((p, q - 2 * h, u));
                        }
                    } else if (q - p) % 2 == 0 && (1..=b).contains(&k) {
                        upper[i * b + k - 1][lane] = u;
                    } else if u != 0.0 {
                        return None;
                    }
                }
            }
        }
        let mut separator_from_lanes = Vec::with_capacity(s);
        let mut separator_lower = Vec::with_capacity(s);
        let mut separator_upper = Vec::with_capacity(s);
        let mut separator_inv_pivot = Vec::with_capacity(s);
        for r in 0..s {
            let p = 2 * h + r;
            separator_inv_pivot.push(1.0 / pivot(p));
            let before = (p.saturating_sub(w)..p).filter(|&q| entry(p, q) != 0.0);
            // Lane positions p = 2 i + lane are also the indices into the flattened pairs.
            separator_from_lanes.push(
                before
                    .clone()
                    .filter(|&q| q < 2 * h)
                    .map(|q| (q, entry(p, q) * pivot(q)))
                    .collect(),
            );
            separator_lower.push(
                before
                    .filter(|&q| q >= 2 * h)
                    .map(|q| (q - 2 * h, entry(p, q) * pivot(q)))
                    .collect(),
            );
            separator_upper.push(
                (p + 1..(p + w + 1).min(n))
                    .filter(|&q| entry(p, q) != 0.0)
                    .map(|q| (q - 2 * h, entry(p, q) / pivot(p)))
                    .collect(),
            );
        }
        debug_assert!(dof.iter().enumerate().all(|(p, &d)| pos(d) == p));
        Some(TwistedFactors {
            n,
            b,
            h,
            s,
            lower,
            upper,
            inv_pivot,
            separator_from_lanes,
            separator_lower,
            separator_upper,
            separator_inv_pivot,
            lane_to_separator,
        })
    }

    /// Order n of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth b.
    pub fn band(&self) -> usize {
        self.b
    }

    /// Rows per lane, h.
    pub fn lane_rows(&self) -> usize {
        self.h
    }

    /// Separator rows, s (DOFs h..h + s).
    pub fn separator_rows(&self) -> usize {
        self.s
    }

    /// Where DOF `d` sits.
    pub fn slot(&self, d: usize) -> Slot {
        let (n, h, s) = (self.n, self.h, self.s);
        if d < h {
            Slot::Lane(d, 0)
        } else if d >= h + s {
            Slot::Lane(n - 1 - d, 1)
        } else {
            Slot::Separator(d - h)
        }
    }

    /// Forward sweep of the lanes for any band: `x` (h lane pairs) holds the right-hand
    /// side on entry and the pivot-scaled forward values on return.
    pub fn forward_lanes(&self, x: &mut [[f64; 2]]) {
        let b = self.b;
        assert_eq!(x.len(), self.h, "lanes have the wrong length");
        for i in 0..self.h {
            for k in (1..=b.min(i)).rev() {
                let l = self.lower[i * b + k - 1];
                let prev = x[i - k];
                x[i] = [x[i][0] - l[0] * prev[0], x[i][1] - l[1] * prev[1]];
            }
        }
        for (xi, d) in x.iter_mut().zip(&self.inv_pivot) {
            *xi = [xi[0] * d[0], xi[1] * d[1]];
        }
    }

    /// [`TwistedFactors::forward_lanes`] for band B, with the values still needed by the
    /// chains in registers.
    ///
    /// # Panics
    /// If the band is not B or `x` does not have length h.
    #[inline(always)]
    pub fn forward_lanes_fixed<const B: usize>(&self, x: &mut [[f64; 2]]) {
        assert!(self.b == B, "band unfit for the kernel");
        assert_eq!(x.len(), self.h, "lanes have the wrong length");
        // hist[k - 1] = the forward values k rows back (zero before the start).
        let mut hist = [[0.0; 2]; B];
        for ((xi, l), d) in x
            .iter_mut()
            .zip(self.lower.chunks_exact(B))
            .zip(&self.inv_pivot)
        {
            let y = chain_step(*xi, l, &mut hist);
            *xi = [y[0] * d[0], y[1] * d[1]];
        }
    }

    /// The separator's part of the solve: `sep` (s values) holds the separator's
    /// right-hand side on entry and its solution on return; `lanes` holds the lanes'
    /// pivot-scaled forward values.
    pub fn solve_separator(&self, lanes: &[[f64; 2]], sep: &mut [f64]) {
        assert_eq!(sep.len(), self.s, "separator has the wrong length");
        let flat = lanes.as_flattened();
        for r in 0..self.s {
            let mut y = sep[r];
            for &(q, c) in &self.separator_from_lanes[r] {
                y -= c * flat[q];
            }
            for &(q, c) in &self.separator_lower[r] {
                y -= c * sep[q];
            }
            sep[r] = y * self.separator_inv_pivot[r];
        }
        for r in (0..self.s).rev() {
            let mut x = sep[r];
            for &(q, c) in &self.separator_upper[r] {
                x -= c * sep[q];
            }
            sep[r] = x;
        }
    }

    /// Backward sweep of the lanes for any band, after the separator is solved: `x` holds
    /// the forward values on entry and the solution on return.
    pub fn backward_lanes(&self, x: &mut [[f64; 2]], sep: &[f64]) {
        let (b, h) = (self.b, self.h);
        self.subtract_separator(x, sep);
        for i in (0..h).rev() {
            for k in 1..=b.min(h - 1 - i) {
                let u = self.upper[i * b + k - 1];
                let next = x[i + k];
                x[i] = [x[i][0] - u[0] * next[0], x[i][1] - u[1] * next[1]];
            }
        }
    }

    /// The separator's solution in the lane rows next to it.
    fn subtract_separator(&self, x: &mut [[f64; 2]], sep: &[f64]) {
        let flat = x.as_flattened_mut();
        for &(q, r, c) in &self.lane_to_separator {
            flat[q] -= c * sep[r];
        }
    }

    /// [`TwistedFactors::backward_lanes`] for band B, fused with the Newmark update of the
    /// lane pairs of `state` (lane row i at `state[i + B]`, as [u, v] pairs of lane pairs):
    /// u += du, v = `c_damp` du - v, with du the solution (which is not stored).
    ///
    /// # Panics
    /// If the band is not B or the lengths are not h and h + 2 B.
    #[inline(always)]
    pub fn backward_lanes_update<const B: usize>(
        &self,
        x: &mut [[f64; 2]],
        sep: &[f64],
        state: &mut [[[f64; 2]; 2]],
        c_damp: f64,
    ) {
        assert!(self.b == B, "band unfit for the kernel");
        assert_eq!(x.len(), self.h, "lanes have the wrong length");
        assert_eq!(state.len(), self.h + 2 * B, "state has the wrong length");
        self.subtract_separator(x, sep);
        // ahead[k - 1] = the solution k rows further on (the separator's part is in x).
        let mut ahead = [[0.0; 2]; B];
        for ((xi, u), st) in x
            .iter()
            .zip(self.upper.chunks_exact(B))
            .zip(&mut state[B..B + self.h])
            .rev()
        {
            let s = chain_step(*xi, u, &mut ahead);
            let [pu, pv] = *st;
            *st = [
                [pu[0] + s[0], pu[1] + s[1]],
                [c_damp * s[0] - pv[0], c_damp * s[1] - pv[1]],
            ];
        }
    }

    /// Solves A x = r in place in the natural DOF order (r on entry, x on return).
    ///
    /// # Panics
    /// If `x` does not have length n.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        assert_eq!(x.len(), self.n, "right-hand side has the wrong length");
        let (n, h, s) = (self.n, self.h, self.s);
        let mut lanes: Vec<[f64; 2]> = (0..h).map(|i| [x[i], x[n - 1 - i]]).collect();
        let mut sep = x[h..h + s].to_vec();
        self.forward_lanes(&mut lanes);
        self.solve_separator(&lanes, &mut sep);
        self.backward_lanes(&mut lanes, &sep);
        for (i, p) in lanes.iter().enumerate() {
            x[i] = p[0];
            x[n - 1 - i] = p[1];
        }
        x[h..h + s].copy_from_slice(&sep);
    }

    /// The separator block of A^-1, row major (s x s): entry (r, q) is the solution at
    /// separator row r for a unit load at separator row q.
    pub fn separator_inverse(&self) -> Vec<f64> {
        let s = self.s;
        let mut g = vec![0.0; s * s];
        let lanes = vec![[0.0; 2]; self.h];
        let mut sep = vec![0.0; s];
        for q in 0..s {
            sep.iter_mut().for_each(|v| *v = 0.0);
            sep[q] = 1.0;
            self.solve_separator(&lanes, &mut sep);
            for r in 0..s {
                g[r * s + q] = sep[r];
            }
        }
        g
    }
}

/// One row of a lane sweep, both lanes at once: `x` less the row's `coef[k]` times the
/// value `k + 1` rows back (`window[k]`), then the window shifted by one with the result in
/// front. The term of the row just before (k = 0), the only one on the elimination chain,
/// is subtracted last, so that rounding does not accumulate along the chain.
#[inline(always)]
fn chain_step<const B: usize>(
    x: [f64; 2],
    coef: &[[f64; 2]],
    window: &mut [[f64; 2]; B],
) -> [f64; 2] {
    let mut y = x;
    for k in (1..B).rev() {
        y = [
            y[0] - coef[k][0] * window[k][0],
            y[1] - coef[k][1] * window[k][1],
        ];
    }
    y = [
        y[0] - coef[0][0] * window[0][0],
        y[1] - coef[0][1] * window[0][1],
    ];
    for k in (1..B).rev() {
        window[k] = window[k - 1];
    }
    window[0] = y;
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A banded matrix with a positive-definite symmetric part (diagonally dominant) plus a
    /// skew-symmetric part of relative size `skew`, the structure of the moving-element
    /// beam's effective matrix; the rows alternate in scale by `row_scale` like its
    /// deflection and rotation rows (which makes a pivoted LU interchange rows).
    fn test_matrix(n: usize, b: usize, skew: f64, row_scale: f64) -> BandedMatrix<f64> {
        let mut a = BandedMatrix::zeros(n, b, b);
        let scale = |i: usize| if i % 2 == 0 { 1.0 } else { row_scale };
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                let v = ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5;
                let t = skew * (((i * 5 + j) % 7) as f64 / 7.0 - 0.5);
                a.set(i, j, (v + t) * scale(i) * scale(j));
                a.set(j, i, (v - t) * scale(i) * scale(j));
            }
            a.set(
                i,
                i,
                (2.0 * b as f64 + 1.0 + (i % 3) as f64) * scale(i) * scale(i),
            );
        }
        a
    }

    #[test]
    fn two_lane_solve_matches_the_pivoted_lu() {
        // Against the independent pivoted banded LU, for both parities of n - b, with the
        // narrowest separator and a wide one off the middle, symmetric and not, through the
        // generic and the fixed-band sweeps and the separator block of the inverse. The
        // matrices are well conditioned, so both solves are good to a few roundings: 1e-12
        // of the solution's size leaves a wide margin.
        fn check<const B: usize>(n: usize, keep: Range<usize>, skew: f64, row_scale: f64) {
            let a = test_matrix(n, B, skew, row_scale);
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let f = TwistedFactors::factor(&a, keep.clone()).expect("positive definite");
            let (h, s) = (f.lane_rows(), f.separator_rows());
            assert_eq!(2 * h + s, n);
            assert!(s >= B && (keep.is_empty() || (h <= keep.start && h + s >= keep.end)));
            let lu = a.lu().expect("non-singular");
            let reference = lu.solve(&rhs);
            let size = reference.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let close = |x: &[f64], what: &str| {
                for (p, q) in x.iter().zip(&reference) {
                    assert!(
                        (p - q).abs() <= 1e-12 * size,
                        "{what}: n {n} b {B} skew {skew} row scale {row_scale}: {p} {q}"
                    );
                }
            };
            let mut any = rhs.clone();
            f.solve_in_place(&mut any);
            close(&any, "generic");
            // The fixed-band sweeps, the separator and the fused update from zero state
            // (u + du = du).
            let mut lanes: Vec<[f64; 2]> = (0..h).map(|i| [rhs[i], rhs[n - 1 - i]]).collect();
            let mut sep = rhs[h..h + s].to_vec();
            f.forward_lanes_fixed::<B>(&mut lanes);
            f.solve_separator(&lanes, &mut sep);
            let mut state = vec![[[0.0; 2]; 2]; h + 2 * B];
            f.backward_lanes_update::<B>(&mut lanes, &sep, &mut state, 2.0);
            let mut fixed = vec![0.0; n];
            for i in 0..h {
                fixed[i] = state[i + B][0][0];
                fixed[n - 1 - i] = state[i + B][0][1];
                // v = 2 du - 0, exactly.
                let (u, v) = (state[i + B][0][0], state[i + B][1][0]);
                assert_eq!(v.to_bits(), (2.0 * u).to_bits());
            }
            fixed[h..h + s].copy_from_slice(&sep);
            close(&fixed, "fixed band");
            // The separator block of the inverse against the pivoted solve of unit loads.
            let g = f.separator_inverse();
            for q in 0..s {
                let mut e = vec![0.0; n];
                e[h + q] = 1.0;
                let col = lu.solve(&e);
                let peak = col.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                for r in 0..s {
                    assert!((g[r * s + q] - col[h + r]).abs() <= 1e-12 * peak);
                }
            }
        }
        for (skew, row_scale) in [(0.0, 1.0), (0.3, 1.0), (0.1, 0.05), (0.3, 1e-2)] {
            check::<1>(4, 0..0, skew, row_scale);
            check::<3>(10, 0..0, skew, row_scale);
            check::<3>(11, 0..0, skew, row_scale);
            check::<3>(301, 0..0, skew, row_scale);
            check::<3>(301, 140..141, skew, row_scale);
            check::<4>(13, 0..0, skew, row_scale);
            check::<4>(101, 0..0, skew, row_scale);
            check::<4>(1024, 480..520, skew, row_scale);
            check::<4>(1024, 460..480, skew, row_scale);
            check::<7>(57, 0..0, skew, row_scale);
            check::<8>(40, 0..0, skew, row_scale);
        }
    }

    #[test]
    fn two_lane_factor_declines_what_it_cannot_do() {
        // Too small for two lanes of b rows (n = 8, b = 3: a separator of 4, lanes of 2).
        assert!(TwistedFactors::factor(&test_matrix(8, 3, 0.0, 1.0), 0..0).is_none());
        assert!(TwistedFactors::factor(&test_matrix(9, 3, 0.0, 1.0), 0..0).is_some());
        // A separator too wide for two lanes of b rows, or wider than the most rows.
        assert!(TwistedFactors::factor(&test_matrix(30, 3, 0.0, 1.0), 1..29).is_none());
        let wide = MAX_SEPARATOR_ROWS + 1;
        let a = test_matrix(600, 3, 0.0, 1.0);
        assert!(TwistedFactors::factor(&a, 200..200 + wide).is_none());
        assert!(TwistedFactors::factor(&a, 236..364).is_some());
        // A negative pivot (not positive definite).
        let mut a = test_matrix(20, 2, 0.0, 1.0);
        a.set(19, 19, -40.0);
        assert!(TwistedFactors::factor(&a, 0..0).is_none());
        // Unequal bands.
        assert!(TwistedFactors::factor(&BandedMatrix::zeros(20, 2, 3), 0..0).is_none());
    }
}
