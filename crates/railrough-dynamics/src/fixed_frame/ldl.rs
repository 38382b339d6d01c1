//! LDL^T factorisation of a symmetric positive-definite banded matrix, for the effective
//! Newmark matrix K^ = K + (2/dt) C + (4/dt^2) M of the fixed-frame track (symmetric because
//! the frame does not move, positive definite because M is).
//!
//! Without pivoting the factor keeps the band b of the matrix (an LU with partial pivoting
//! doubles the upper band), and both triangular sweeps are stored row by row so that each
//! row is a short dot product followed by one dependent multiply-add: the sweeps are the
//! serial part of every time step.

use crate::error::DynamicsError;
use crate::mem::banded::{BandedMatrix, RowSource};

/// A = L D L^T with L unit lower triangular of band b.
#[derive(Debug, Clone)]
pub(crate) struct BandedLdl {
    n: usize,
    b: usize,
    /// Row i: `lower[i * b + k - 1]` = L(i, i - k), k = 1..=b (zero beyond the matrix).
    lower: Vec<f64>,
    /// Row i: `upper[i * b + k - 1]` = L(i + k, i), k = 1..=b (zero beyond the matrix).
    upper: Vec<f64>,
    /// 1 / D(i).
    inv_d: Vec<f64>,
}

impl BandedLdl {
    /// Factorises the symmetric matrix `a` (its lower band is used).
    ///
    /// # Errors
    /// [`DynamicsError::SingularMatrix`] at the first pivot that is not finite and > 0
    /// (the matrix is not positive definite).
    pub fn factor(a: &BandedMatrix<f64>) -> Result<Self, DynamicsError> {
        let n = a.n();
        let b = a.kl();
        let mut lower = vec![0.0; n * b];
        let mut d = vec![0.0; n];
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            for j in j0..i {
                // L(i, j) = (A(i, j) - sum_{k < j} L(i, k) D(k) L(j, k)) / D(j)
                let mut s = a.get(i, j);
                for k in j0.max(j.saturating_sub(b))..j {
                    s -= lower[i * b + (i - k) - 1] * d[k] * lower[j * b + (j - k) - 1];
                }
                lower[i * b + (i - j) - 1] = s / d[j];
            }
            let mut s = a.get(i, i);
            for k in j0..i {
                let l = lower[i * b + (i - k) - 1];
                s -= l * l * d[k];
            }
            if !(s.is_finite() && s > 0.0) {
                return Err(DynamicsError::SingularMatrix { column: i });
            }
            d[i] = s;
        }
        let mut upper = vec![0.0; n * b];
        for i in 0..n {
            for k in 1..=b.min(n - 1 - i) {
                upper[i * b + k - 1] = lower[(i + k) * b + k - 1];
            }
        }
        Ok(BandedLdl {
            n,
            b,
            lower,
            upper,
            inv_d: d.iter().map(|x| 1.0 / x).collect(),
        })
    }

    /// Solves A x = r in place.
    ///
    /// # Panics
    /// If `r` does not have length n.
    pub fn solve_in_place(&self, r: &mut [f64]) {
        assert_eq!(r.len(), self.n, "right-hand side has the wrong length");
        // Kernels with the band known at compile time unroll the dot products; the bands
        // of the track models are 3 (Euler-Winkler), 4 (discrete) and 7 (two-layer).
        match self.b {
            3 => self.solve_fixed::<3>(r),
            4 => self.solve_fixed::<4>(r),
            5 => self.solve_fixed::<5>(r),
            7 => self.solve_fixed::<7>(r),
            8 => self.solve_fixed::<8>(r),
            _ => self.solve_general(r),
        }
    }

    fn solve_general(&self, r: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        if b == 0 {
            r.iter_mut().zip(&self.inv_d).for_each(|(x, d)| *x *= d);
            return;
        }
        // Forward: y_i = r_i - sum_k L(i, i - k) y_{i-k}; the term in y_{i-1}, the only one
        // on the dependency chain, is added last.
        let mut prev = 0.0;
        for i in 0..n {
            let row = &self.lower[i * b..(i + 1) * b];
            let mut s = r[i];
            for k in (2..=b.min(i)).rev() {
                s -= row[k - 1] * r[i - k];
            }
            if i > 0 {
                s -= row[0] * prev;
            }
            r[i] = s;
            prev = s;
        }
        for (x, d) in r.iter_mut().zip(&self.inv_d) {
            *x *= d;
        }
        // Backward: x_i = y_i / D_i - sum_k L(i + k, i) x_{i+k}.
        let mut next = 0.0;
        for i in (0..n).rev() {
            let row = &self.upper[i * b..(i + 1) * b];
            let kmax = b.min(n - 1 - i);
            let mut s = r[i];
            for k in (2..=kmax).rev() {
                s -= row[k - 1] * r[i + k];
            }
            if kmax >= 1 {
                s -= row[0] * next;
            }
            r[i] = s;
            next = s;
        }
    }

    /// `solve_in_place` for band B: the rows away from the ends use fixed-size windows.
    fn solve_fixed<const B: usize>(&self, r: &mut [f64]) {
        let n = self.n;
        if n <= 2 * B {
            return self.solve_general(r);
        }
        // Forward sweep; the first B rows have fewer terms.
        let mut prev = 0.0;
        for i in 0..B {
            let row = &self.lower[i * B..(i + 1) * B];
            let mut s = r[i];
            for k in (2..=i).rev() {
                s -= row[k - 1] * r[i - k];
            }
            if i > 0 {
                s -= row[0] * prev;
            }
            r[i] = s;
            prev = s;
        }
        for (i, row) in self.lower.chunks_exact(B).enumerate().skip(B) {
            let past = &r[i - B..i];
            let mut s = r[i];
            for k in (2..=B).rev() {
                s -= row[k - 1] * past[B - k];
            }
            s -= row[0] * prev;
            r[i] = s;
            prev = s;
        }
        for (x, d) in r.iter_mut().zip(&self.inv_d) {
            *x *= d;
        }
        self.backward_fixed::<B>(r);
    }

    /// Solves A x = r into `x` for band B (> 0, n > 2 B), with the right-hand side given row
    /// by row: `rows.row(i)` is called once for each i in increasing order, as the forward
    /// sweep reaches it, so that its independent arithmetic overlaps the sweep's serial
    /// chain (y_i needs y_{i-1}) instead of being a separate pass over memory.
    ///
    /// # Panics
    /// If the band is not B, n <= 2 B, or `x` does not have length n.
    #[inline(always)]
    pub fn solve_rows<const B: usize, R: RowSource>(&self, rows: &R, x: &mut [f64]) {
        let n = self.n;
        assert!(
            self.b == B && B > 0 && n > 2 * B,
            "band or order unfit for the kernel"
        );
        assert_eq!(x.len(), n, "solution has the wrong length");
        // hist[k - 1] = y_{i-k}; the rows before the first are zero, as are the entries of
        // L there.
        let mut hist = [0.0; B];
        for ((i, xi), (row, d)) in x
            .iter_mut()
            .enumerate()
            .zip(self.lower.chunks_exact(B).zip(&self.inv_d))
        {
            let mut s = rows.row(i);
            for k in (2..=B).rev() {
                s -= row[k - 1] * hist[k - 1];
            }
            s -= row[0] * hist[0];
            for k in (1..B).rev() {
                hist[k] = hist[k - 1];
            }
            hist[0] = s;
            *xi = s * d;
        }
        self.backward_fixed::<B>(x);
    }

    /// The backward sweep L^T x = D^-1 y of `solve_fixed` (r holds D^-1 y on entry). The
    /// last B solution values are kept in registers (`ahead`) rather than read back from
    /// `r` just after being stored, which would put a store-to-load forwarding on the chain.
    #[inline(always)]
    fn backward_fixed<const B: usize>(&self, r: &mut [f64]) {
        // ahead[k - 1] = x_{i+k}; zero past the last row, as are the entries of L there.
        let mut ahead = [0.0; B];
        for (ri, row) in r.iter_mut().zip(self.upper.chunks_exact(B)).rev() {
            let mut s = *ri;
            for k in (2..=B).rev() {
                s -= row[k - 1] * ahead[k - 1];
            }
            s -= row[0] * ahead[0];
            for k in (1..B).rev() {
                ahead[k] = ahead[k - 1];
            }
            ahead[0] = s;
            *ri = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldl_solves_like_the_banded_lu() {
        // A symmetric, diagonally dominant banded matrix (hence positive definite), solved
        // by LDL^T and by the independent pivoted banded LU.
        for (n, b) in [
            (1, 0),
            (5, 1),
            (40, 3),
            (40, 4),
            (6, 4),
            (57, 7),
            (30, 5),
            (40, 8),
            (9, 12),
        ] {
            let mut a = BandedMatrix::zeros(n, b, b);
            for i in 0..n {
                for j in i.saturating_sub(b)..i {
                    let v = ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5;
                    a.set(i, j, v);
                    a.set(j, i, v);
                }
                a.set(i, i, 2.0 * b as f64 + 1.0 + (i % 3) as f64);
            }
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut x = rhs.clone();
            BandedLdl::factor(&a).expect("SPD").solve_in_place(&mut x);
            let y = a.lu().expect("non-singular").solve(&rhs);
            for (p, q) in x.iter().zip(&y) {
                assert!(
                    (p - q).abs() <= 1e-12 * q.abs().max(1.0),
                    "n {n} b {b}: {p} {q}"
                );
            }
        }
    }

    #[test]
    fn row_by_row_solve_matches_the_in_place_solve() {
        // solve_rows (the right-hand side made inside the forward sweep) against
        // solve_in_place for every band with a dedicated kernel; the arithmetic is the
        // same, so they agree to a few roundings.
        struct Given(Vec<f64>);
        impl RowSource for Given {
            fn row(&self, i: usize) -> f64 {
                self.0[i]
            }
        }
        fn check<const B: usize>(n: usize) {
            let mut a = BandedMatrix::zeros(n, B, B);
            for i in 0..n {
                for j in i.saturating_sub(B)..i {
                    let v = ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5;
                    a.set(i, j, v);
                    a.set(j, i, v);
                }
                a.set(i, i, 2.0 * B as f64 + 1.0 + (i % 3) as f64);
            }
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let ldl = BandedLdl::factor(&a).expect("SPD");
            let mut x = rhs.clone();
            ldl.solve_in_place(&mut x);
            let mut y = vec![0.0; n];
            ldl.solve_rows::<B, _>(&Given(rhs), &mut y);
            for (p, q) in x.iter().zip(&y) {
                assert!(
                    (p - q).abs() <= 1e-14 * q.abs().max(1.0),
                    "n {n} b {B}: {p} {q}"
                );
            }
        }
        check::<3>(40);
        check::<4>(9);
        check::<4>(101);
        check::<5>(30);
        check::<7>(57);
        check::<8>(40);
    }

    #[test]
    fn ldl_rejects_an_indefinite_matrix() {
        let mut a = BandedMatrix::zeros(3, 1, 1);
        a.set(0, 0, 1.0);
        a.set(1, 1, -1.0);
        a.set(2, 2, 1.0);
        assert!(matches!(
            BandedLdl::factor(&a),
            Err(DynamicsError::SingularMatrix { column: 1 })
        ));
    }
}
