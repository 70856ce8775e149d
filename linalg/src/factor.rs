//! Cholesky and LU factorisations and their solves (LAPACK's `potrf`, `potrs`, `getrf`,
//! `getrs`), unblocked, in one fixed order.

use crate::blas::Uplo;
use crate::mat::MatMut;
use crate::real::Real;

/// Factors the symmetric `n x n` matrix whose `uplo` triangle `a` holds as `U' U` (upper)
/// or `L L'` (lower), in place in that triangle. `Err(j)` (1-based, as LAPACK's `info`)
/// when the leading minor of order `j` is not positive definite.
pub fn cholesky<T: Real>(uplo: Uplo, a: &mut MatMut<'_, T>) -> Result<(), usize> {
    let n = a.rows();
    // Entry (i, j), i >= j, of the lower factor L (U = L').
    let get = |a: &MatMut<'_, T>, i: usize, j: usize| match uplo {
        Uplo::Lower => a.at(i, j),
        Uplo::Upper => a.at(j, i),
    };
    let put = |a: &mut MatMut<'_, T>, i: usize, j: usize, v: T| match uplo {
        Uplo::Lower => a.set(i, j, v),
        Uplo::Upper => a.set(j, i, v),
    };
    for j in 0..n {
        // l_jj = sqrt(a_jj - sum_k l_jk^2); l_ij = (a_ij - sum_k l_ik l_jk) / l_jj.
        let mut d = get(a, j, j);
        for k in 0..j {
            let l = get(a, j, k);
            d -= l * l;
        }
        if !(d > T::ZERO && d.is_finite()) {
            return Err(j + 1);
        }
        let d = d.sqrt();
        put(a, j, j, d);
        for i in j + 1..n {
            let mut s = get(a, i, j);
            for k in 0..j {
                s -= get(a, i, k) * get(a, j, k);
            }
            put(a, i, j, s / d);
        }
    }
    Ok(())
}

/// Solves `A X = B` in place in `b` (n x nrhs) from the factor [`cholesky`] left in `a`.
pub fn cholesky_solve<T: Real>(uplo: Uplo, a: &MatMut<'_, T>, b: &mut MatMut<'_, T>) {
    let n = a.rows();
    let l = |i: usize, j: usize| match uplo {
        Uplo::Lower => a.at(i, j),
        Uplo::Upper => a.at(j, i),
    };
    for c in 0..b.cols() {
        // L y = b, then L' x = y.
        for i in 0..n {
            let mut s = b.at(i, c);
            for k in 0..i {
                s -= l(i, k) * b.at(k, c);
            }
            b.set(i, c, s / l(i, i));
        }
        for i in (0..n).rev() {
            let mut s = b.at(i, c);
            for k in i + 1..n {
                s -= l(k, i) * b.at(k, c);
            }
            b.set(i, c, s / l(i, i));
        }
    }
}

/// `P A = L U` in place (unit lower `L` below the diagonal, `U` on and above it) with
/// partial pivoting: `ipiv[j]` is the row (0-based) swapped with row `j`. `Err(j)` (1-based)
/// for the first exactly zero pivot, after completing the factorisation as LAPACK does.
pub fn lu<T: Real>(a: &mut MatMut<'_, T>, ipiv: &mut [usize]) -> Result<(), usize> {
    let (m, n) = (a.rows(), a.cols());
    let mut singular = None;
    for (j, pivot) in ipiv.iter_mut().enumerate().take(m.min(n)) {
        let mut p = j;
        for i in j + 1..m {
            if a.at(i, j).abs() > a.at(p, j).abs() {
                p = i;
            }
        }
        *pivot = p;
        if a.at(p, j) == T::ZERO {
            singular.get_or_insert(j + 1);
            continue;
        }
        if p != j {
            for c in 0..n {
                let (x, y) = (a.at(j, c), a.at(p, c));
                a.set(j, c, y);
                a.set(p, c, x);
            }
        }
        let d = a.at(j, j);
        for i in j + 1..m {
            let f = a.at(i, j) / d;
            a.set(i, j, f);
            for c in j + 1..n {
                let v = a.at(i, c) - f * a.at(j, c);
                a.set(i, c, v);
            }
        }
    }
    singular.map_or(Ok(()), Err)
}

/// Solves `A X = B` in place in `b` from the factors [`lu`] left in `a` and `ipiv`.
pub fn lu_solve<T: Real>(a: &MatMut<'_, T>, ipiv: &[usize], b: &mut MatMut<'_, T>) {
    let n = a.rows();
    for c in 0..b.cols() {
        for (j, &p) in ipiv.iter().enumerate().take(n) {
            if p != j {
                let (x, y) = (b.at(j, c), b.at(p, c));
                b.set(j, c, y);
                b.set(p, c, x);
            }
        }
        for i in 0..n {
            let mut s = b.at(i, c);
            for k in 0..i {
                s -= a.at(i, k) * b.at(k, c);
            }
            b.set(i, c, s);
        }
        for i in (0..n).rev() {
            let mut s = b.at(i, c);
            for k in i + 1..n {
                s -= a.at(i, k) * b.at(k, c);
            }
            b.set(i, c, s / a.at(i, i));
        }
    }
}
