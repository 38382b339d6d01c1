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
        let n = self.a.n;
        assert_eq!(b.len(), n, "right-hand side has the wrong length");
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
