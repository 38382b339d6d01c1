//! Banded matrices and their LU factorisation with partial pivoting.
//!
//! The storage and the algorithm follow LAPACK's `?gbtrf`/`?gbtrs` (unblocked `?gbtf2`):
//! a matrix with `kl` sub- and `ku` superdiagonals is held column by column in a band of
//! `ldab = 2 kl + ku + 1` rows, with A(i, j) at band row `kl + ku + i - j` of column j. The
//! top `kl` rows are room for the fill-in that row interchanges create, so the factor U has
//! `kl + ku` superdiagonals and L keeps its multipliers below the diagonal of each column.
//! `ipiv[j]` is the row that was interchanged with row j (0-based).
//!
//! One difference from LAPACK: the solve multiplies by stored reciprocals of U's diagonal
//! instead of dividing, because the back substitution is a serial dependency chain and a
//! division there costs several times a multiplication. The results agree with a division to
//! rounding.

use crate::error::DynamicsError;
use num_complex::Complex64;
use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The scalars a banded matrix can hold: `f64` and `Complex64`.
pub trait BandScalar:
    Copy
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The additive identity.
    fn zero() -> Self;
    /// The multiplicative identity.
    fn one() -> Self;
    /// The magnitude used to choose pivots: |x| for reals, |re| + |im| for complex numbers
    /// (LAPACK's `cabs1`, as in `izamax`).
    fn abs1(self) -> f64;
}

impl BandScalar for f64 {
    fn zero() -> Self {
        0.0
    }
    fn one() -> Self {
        1.0
    }
    fn abs1(self) -> f64 {
        self.abs()
    }
}

impl BandScalar for Complex64 {
    fn zero() -> Self {
        Complex64::new(0.0, 0.0)
    }
    fn one() -> Self {
        Complex64::new(1.0, 0.0)
    }
    fn abs1(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
}

/// A square matrix of order `n` with `kl` subdiagonals and `ku` superdiagonals, stored in
/// LAPACK's factorisation-ready band layout (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct BandedMatrix<T> {
    n: usize,
    kl: usize,
    ku: usize,
    ldab: usize,
    ab: Vec<T>,
}

impl<T: BandScalar> BandedMatrix<T> {
    /// A zero matrix of order `n` with `kl` sub- and `ku` superdiagonals.
    pub fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        let ldab = 2 * kl + ku + 1;
        BandedMatrix {
            n,
            kl,
            ku,
            ldab,
            ab: vec![T::zero(); ldab * n],
        }
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of subdiagonals.
    pub fn kl(&self) -> usize {
        self.kl
    }

    /// Number of superdiagonals.
    pub fn ku(&self) -> usize {
        self.ku
    }

    /// Whether (i, j) lies inside the band (and the matrix).
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && i + self.ku >= j && j + self.kl >= i
    }

    fn index(&self, i: usize, j: usize) -> usize {
        assert!(
            self.in_band(i, j),
            "entry ({i}, {j}) is outside the band (n = {}, kl = {}, ku = {})",
            self.n,
            self.kl,
            self.ku
        );
        (self.kl + self.ku + i - j) + j * self.ldab
    }

    /// A(i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> T {
        if self.in_band(i, j) {
            self.ab[self.index(i, j)]
        } else {
            T::zero()
        }
    }

    /// Sets A(i, j).
    ///
    /// # Panics
    /// If (i, j) is outside the band.
    pub fn set(&mut self, i: usize, j: usize, value: T) {
        let k = self.index(i, j);
        self.ab[k] = value;
    }

    /// Adds `value` to A(i, j).
    ///
    /// # Panics
    /// If (i, j) is outside the band.
    pub fn add(&mut self, i: usize, j: usize, value: T) {
        let k = self.index(i, j);
        self.ab[k] = self.ab[k] + value;
    }

    /// y = A x.
    ///
    /// # Panics
    /// If `x` or `y` does not have length `n`.
    pub fn mul_vec(&self, x: &[T], y: &mut [T]) {
        assert_eq!(x.len(), self.n, "x has the wrong length");
        assert_eq!(y.len(), self.n, "y has the wrong length");
        y.iter_mut().for_each(|v| *v = T::zero());
        for j in 0..self.n {
            let i0 = j.saturating_sub(self.ku);
            let i1 = (j + self.kl).min(self.n - 1);
            let col = &self.ab[j * self.ldab..(j + 1) * self.ldab];
            for i in i0..=i1 {
                y[i] = y[i] + col[self.kl + self.ku + i - j] * x[j];
            }
        }
    }

    /// LU factorisation with partial pivoting (LAPACK `?gbtrf` semantics).
    ///
    /// # Errors
    /// [`DynamicsError::SingularMatrix`] with the first column whose pivot is exactly zero.
    pub fn lu(&self) -> Result<BandedLu<T>, DynamicsError> {
        BandedLu::factor(self.clone())
    }
}

/// The LU factors of a [`BandedMatrix`]: P A = L U.
#[derive(Debug, Clone)]
pub struct BandedLu<T> {
    a: BandedMatrix<T>,
    ipiv: Vec<usize>,
    inv_diag: Vec<T>,
}

impl<T: BandScalar> BandedLu<T> {
    fn factor(mut a: BandedMatrix<T>) -> Result<Self, DynamicsError> {
        let n = a.n;
        let kl = a.kl;
        let kv = a.kl + a.ku;
        let ldab = a.ldab;
        let mut ipiv = vec![0usize; n];
        // Fill-in rows must start as zero; a matrix built through `set`/`add` never writes
        // them, but clearing keeps the factorisation independent of how `a` was made.
        for j in 0..n {
            for r in 0..kl {
                a.ab[r + j * ldab] = T::zero();
            }
        }
        // ju: the last column touched by the rows of U computed so far.
        let mut ju = 0usize;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let col0 = j * ldab;
            let mut jp = 0usize;
            let mut best = a.ab[col0 + kv].abs1();
            for p in 1..=km {
                let m = a.ab[col0 + kv + p].abs1();
                if m > best {
                    best = m;
                    jp = p;
                }
            }
            ipiv[j] = j + jp;
            if a.ab[col0 + kv + jp] == T::zero() {
                return Err(DynamicsError::SingularMatrix { column: j });
            }
            ju = ju.max((j + a.ku + jp).min(n - 1));
            if jp != 0 {
                // Interchange rows j and j + jp over columns j..=ju; A(i, c) sits at band
                // row kv + i - c of column c.
                for c in j..=ju {
                    let r1 = kv + j - c + c * ldab;
                    let r2 = kv + j + jp - c + c * ldab;
                    a.ab.swap(r1, r2);
                }
            }
            if km > 0 {
                let rpiv = T::one() / a.ab[col0 + kv];
                for p in 1..=km {
                    a.ab[col0 + kv + p] = a.ab[col0 + kv + p] * rpiv;
                }
                for c in (j + 1)..=ju {
                    let ujc = a.ab[kv + j - c + c * ldab];
                    if ujc == T::zero() {
                        continue;
                    }
                    for p in 1..=km {
                        let l = a.ab[col0 + kv + p];
                        let k = kv + j + p - c + c * ldab;
                        a.ab[k] = a.ab[k] - l * ujc;
                    }
                }
            }
        }
        let inv_diag = (0..n).map(|j| T::one() / a.ab[kv + j * ldab]).collect();
        Ok(BandedLu { a, ipiv, inv_diag })
    }

    /// Order of the factorised matrix.
    pub fn n(&self) -> usize {
        self.a.n
    }

    /// The pivot rows: row j was interchanged with row `pivots()[j]` (0-based).
    pub fn pivots(&self) -> &[usize] {
        &self.ipiv
    }

    /// Solves A x = b in place (LAPACK `?gbtrs` with `trans = 'N'`).
    ///
    /// # Panics
    /// If `b` does not have length `n`.
    pub fn solve_in_place(&self, b: &mut [T]) {
        assert_eq!(b.len(), self.a.n, "right-hand side has the wrong length");
        // The moving-element beam (kl = ku = 3) solves once per time step: a kernel with
        // the band widths known at compile time unrolls the short inner loops.
        match (self.a.kl, self.a.ku) {
            (3, 3) => self.solve_kl3_ku3(b),
            _ => self.solve_general(b),
        }
    }

    /// `solve_in_place` for kl = ku = 3.
    ///
    /// Both sweeps are serial chains through b. The rows still being updated are kept in
    /// named locals (registers) instead of being re-read from b, which avoids the
    /// store-to-load stalls that dominate the general loop at this band width.
    fn solve_kl3_ku3(&self, b: &mut [T]) {
        const KV: usize = 6;
        let n = self.a.n;
        let ldab = self.a.ldab;
        let ab = &self.a.ab;
        if n < 8 {
            return self.solve_general(b);
        }
        // Forward sweep: (w0, w1, w2, w3) = b[j..=j + 3].
        let (mut w0, mut w1, mut w2, mut w3) = (b[0], b[1], b[2], b[3]);
        for j in 0..n - 3 {
            match self.ipiv[j] - j {
                0 => {}
                1 => std::mem::swap(&mut w0, &mut w1),
                2 => std::mem::swap(&mut w0, &mut w2),
                _ => std::mem::swap(&mut w0, &mut w3),
            }
            let c = j * ldab + KV + 1;
            w1 = w1 - ab[c] * w0;
            w2 = w2 - ab[c + 1] * w0;
            w3 = w3 - ab[c + 2] * w0;
            b[j] = w0;
            w0 = w1;
            w1 = w2;
            w2 = w3;
            w3 = if j + 4 < n { b[j + 4] } else { T::zero() };
        }
        // The last three columns have fewer than three multipliers.
        b[n - 3] = w0;
        b[n - 2] = w1;
        b[n - 1] = w2;
        for j in n - 3..n - 1 {
            let l = self.ipiv[j];
            if l != j {
                b.swap(l, j);
            }
            let bj = b[j];
            for p in 0..n - 1 - j {
                b[j + 1 + p] = b[j + 1 + p] - ab[j * ldab + KV + 1 + p] * bj;
            }
        }
        // Backward sweep: x = b[j], (h0..h5) = b[j - 6..j].
        let mut x = b[n - 1];
        let (mut h0, mut h1, mut h2, mut h3, mut h4, mut h5) =
            (b[n - 7], b[n - 6], b[n - 5], b[n - 4], b[n - 3], b[n - 2]);
        for j in (KV..n).rev() {
            x = x * self.inv_diag[j];
            b[j] = x;
            let c = j * ldab;
            h0 = h0 - ab[c] * x;
            h1 = h1 - ab[c + 1] * x;
            h2 = h2 - ab[c + 2] * x;
            h3 = h3 - ab[c + 3] * x;
            h4 = h4 - ab[c + 4] * x;
            h5 = h5 - ab[c + 5] * x;
            x = h5;
            h5 = h4;
            h4 = h3;
            h3 = h2;
            h2 = h1;
            h1 = h0;
            h0 = if j > KV { b[j - KV - 1] } else { T::zero() };
        }
        b[0] = h1;
        b[1] = h2;
        b[2] = h3;
        b[3] = h4;
        b[4] = h5;
        b[5] = x;
        for j in (0..KV).rev() {
            let xj = b[j] * self.inv_diag[j];
            b[j] = xj;
            for i in 0..j {
                b[i] = b[i] - ab[j * ldab + KV + i - j] * xj;
            }
        }
    }

    fn solve_general(&self, b: &mut [T]) {
        let n = self.a.n;
        let kl = self.a.kl;
        let kv = self.a.kl + self.a.ku;
        let ldab = self.a.ldab;
        let ab = &self.a.ab;
        if kl > 0 {
            for j in 0..n.saturating_sub(1) {
                let lm = kl.min(n - 1 - j);
                let l = self.ipiv[j];
                if l != j {
                    b.swap(l, j);
                }
                let bj = b[j];
                let col = &ab[j * ldab + kv + 1..j * ldab + kv + 1 + lm];
                for (bi, &lij) in b[j + 1..j + 1 + lm].iter_mut().zip(col) {
                    *bi = *bi - lij * bj;
                }
            }
        }
        for j in (0..n).rev() {
            let xj = b[j] * self.inv_diag[j];
            b[j] = xj;
            let i0 = j.saturating_sub(kv);
            let col = &ab[j * ldab + kv - (j - i0)..j * ldab + kv];
            for (bi, &uij) in b[i0..j].iter_mut().zip(col) {
                *bi = *bi - uij * xj;
            }
        }
    }

    /// Solves A x = b and returns x.
    ///
    /// # Panics
    /// If `b` does not have length `n`.
    pub fn solve(&self, b: &[T]) -> Vec<T> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x);
        x
    }
}
