//! The BLAS routines Clarabel's PSD cones call (`gemm`, `gemv`, `symv`, `syrk`, `syr2k`),
//! each as the reference BLAS defines it, in one fixed order: every sum runs over its
//! index from the first term to the last.

use crate::mat::{MatMut, MatRef, Stride};
use crate::real::Real;

/// Whether an operand is used as stored or transposed (`'N'` or `'T'`/`'C'` in BLAS).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// As stored.
    N,
    /// Transposed.
    T,
}

/// Which triangle of a symmetric matrix is stored and updated (`'U'` or `'L'`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Uplo {
    /// The upper triangle, diagonal included.
    Upper,
    /// The lower triangle, diagonal included.
    Lower,
}

impl Uplo {
    /// The rows `i` of column `j` that the triangle holds.
    pub fn rows_of(self, j: usize, n: usize) -> core::ops::Range<usize> {
        match self {
            Uplo::Upper => 0..j + 1,
            Uplo::Lower => j..n,
        }
    }
}

/// Entry `(i, j)` of `op(a)`.
#[inline]
fn op_at<T: Real>(a: &MatRef<'_, T>, op: Op, i: usize, j: usize) -> T {
    match op {
        Op::N => a.at(i, j),
        Op::T => a.at(j, i),
    }
}

/// `beta c` with `beta = 0` giving zeros (whatever `c` held, NaN included), as BLAS does.
#[inline]
fn scaled<T: Real>(beta: T, c: T) -> T {
    if beta == T::ZERO { T::ZERO } else { beta * c }
}

/// `C = alpha op(A) op(B) + beta C`, `C` m x n, the inner dimension `k`.
pub fn gemm<T: Real>(
    (opa, opb): (Op, Op),
    k: usize,
    alpha: T,
    a: &MatRef<'_, T>,
    b: &MatRef<'_, T>,
    beta: T,
    c: &mut MatMut<'_, T>,
) {
    for j in 0..c.cols() {
        for i in 0..c.rows() {
            let mut sum = T::ZERO;
            if alpha != T::ZERO {
                for l in 0..k {
                    sum += op_at(a, opa, i, l) * op_at(b, opb, l, j);
                }
            }
            c.set(i, j, alpha * sum + scaled(beta, c.at(i, j)));
        }
    }
}

/// `y = alpha op(A) x + beta y`; `A` is m x n as stored.
pub fn gemv<T: Real>(
    op: Op,
    alpha: T,
    a: &MatRef<'_, T>,
    x: (&[T], Stride),
    beta: T,
    (y, ys): (&mut [T], Stride),
) {
    let (rows, inner) = match op {
        Op::N => (a.rows(), a.cols()),
        Op::T => (a.cols(), a.rows()),
    };
    for i in 0..rows {
        let mut sum = T::ZERO;
        for l in 0..inner {
            sum += op_at(a, op, i, l) * x.0[x.1.index(l)];
        }
        let yi = &mut y[ys.index(i)];
        *yi = alpha * sum + scaled(beta, *yi);
    }
}

/// Entry `(i, j)` of the symmetric matrix whose `uplo` triangle `a` stores.
#[inline]
pub fn sym_at<T: Real>(a: &MatRef<'_, T>, uplo: Uplo, i: usize, j: usize) -> T {
    let (lo, hi) = if i <= j { (i, j) } else { (j, i) };
    match uplo {
        Uplo::Upper => a.at(lo, hi),
        Uplo::Lower => a.at(hi, lo),
    }
}

/// `y = alpha A x + beta y` for the symmetric `n x n` matrix `A` whose `uplo` triangle is
/// stored.
pub fn symv<T: Real>(
    uplo: Uplo,
    alpha: T,
    a: &MatRef<'_, T>,
    x: (&[T], Stride),
    beta: T,
    (y, ys): (&mut [T], Stride),
) {
    let n = a.rows();
    for i in 0..n {
        let mut sum = T::ZERO;
        for l in 0..n {
            sum += sym_at(a, uplo, i, l) * x.0[x.1.index(l)];
        }
        let yi = &mut y[ys.index(i)];
        *yi = alpha * sum + scaled(beta, *yi);
    }
}

/// The `uplo` triangle of `C = alpha op(A) op(A)' + beta C` (`op(A)` n x k).
pub fn syrk<T: Real>(
    uplo: Uplo,
    op: Op,
    k: usize,
    alpha: T,
    a: &MatRef<'_, T>,
    beta: T,
    c: &mut MatMut<'_, T>,
) {
    let n = c.rows();
    for j in 0..n {
        for i in uplo.rows_of(j, n) {
            let mut sum = T::ZERO;
            if alpha != T::ZERO {
                for l in 0..k {
                    sum += op_at(a, op, i, l) * op_at(a, op, j, l);
                }
            }
            c.set(i, j, alpha * sum + scaled(beta, c.at(i, j)));
        }
    }
}

/// The `uplo` triangle of `C = alpha (op(A) op(B)' + op(B) op(A)') + beta C` (`op(A)`,
/// `op(B)` n x k).
#[allow(clippy::too_many_arguments)]
pub fn syr2k<T: Real>(
    uplo: Uplo,
    op: Op,
    k: usize,
    alpha: T,
    a: &MatRef<'_, T>,
    b: &MatRef<'_, T>,
    beta: T,
    c: &mut MatMut<'_, T>,
) {
    let n = c.rows();
    for j in 0..n {
        for i in uplo.rows_of(j, n) {
            let mut sum = T::ZERO;
            if alpha != T::ZERO {
                for l in 0..k {
                    sum += op_at(a, op, i, l) * op_at(b, op, j, l)
                        + op_at(b, op, i, l) * op_at(a, op, j, l);
                }
            }
            c.set(i, j, alpha * sum + scaled(beta, c.at(i, j)));
        }
    }
}
