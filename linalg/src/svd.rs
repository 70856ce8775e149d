//! The singular value decomposition by one-sided Jacobi rotations (Hestenes' method; Golub
//! and Van Loan, *Matrix Computations*, 4th ed., Section 8.6.3): the columns of `A V` are
//! made orthogonal, so that `A V = U S`.

use crate::eigh::{MAX_SWEEPS, NoConvergence};
use crate::mat::MatMut;
use crate::real::{Real, jacobi_rotation};

/// The thin SVD of the `m x n` matrix `u` (`m >= n`), in place: on return `u` holds the `n`
/// left singular vectors, `s` the singular values, descending, and `v` (`n x n`) the right
/// singular vectors, so that `A = U diag(s) V'`. A zero singular value's left vector is
/// completed to an orthonormal set.
pub fn svd_tall<T: Real>(
    u: &mut MatMut<'_, T>,
    s: &mut [T],
    v: &mut MatMut<'_, T>,
) -> Result<(), NoConvergence> {
    let (m, n) = (u.rows(), u.cols());
    for j in 0..n {
        for i in 0..n {
            v.set(i, j, if i == j { T::ONE } else { T::ZERO });
        }
    }
    // A column whose squared length is below (eps ||A||_F)^2 is rounding residue: it takes
    // part in no rotation and its singular value is zero (a backward error of eps ||A||).
    let mut frob = T::ZERO;
    for j in 0..n {
        for i in 0..m {
            frob += u.at(i, j) * u.at(i, j);
        }
    }
    let floor = T::EPSILON * T::EPSILON * frob;
    // Columns p and q count as orthogonal when |a_p' a_q| <= m eps |a_p| |a_q|: the rounding
    // of an m-term dot product, so that rounding alone cannot keep the sweeps going.
    let tol = T::EPSILON * T::of(m.max(1) as f64);
    let mut converged = n < 2;
    for _ in 0..MAX_SWEEPS {
        if converged {
            break;
        }
        converged = true;
        for p in 0..n.saturating_sub(1) {
            for q in p + 1..n {
                // The Gram matrix of columns p and q: [[alpha, gamma], [gamma, beta]].
                let (mut alpha, mut beta, mut gamma) = (T::ZERO, T::ZERO, T::ZERO);
                for i in 0..m {
                    let (x, y) = (u.at(i, p), u.at(i, q));
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                if !(alpha.is_finite() && beta.is_finite() && gamma.is_finite()) {
                    return Err(NoConvergence);
                }
                if alpha <= floor
                    || beta <= floor
                    || gamma.abs() <= tol * alpha.sqrt() * beta.sqrt()
                {
                    continue;
                }
                converged = false;
                let (c, sn) = jacobi_rotation(alpha, beta, gamma);
                u.rotate_cols(p, q, c, sn);
                v.rotate_cols(p, q, c, sn);
            }
        }
    }
    if !converged {
        return Err(NoConvergence);
    }
    for (j, sj) in s.iter_mut().enumerate().take(n) {
        let mut ss = T::ZERO;
        for i in 0..m {
            ss += u.at(i, j) * u.at(i, j);
        }
        *sj = if ss <= floor { T::ZERO } else { ss.sqrt() };
    }
    sort_descending(s, n, u, v);
    normalise(u, s);
    Ok(())
}

/// Sorts `s` descending, permuting the columns of `u` and `v` alike (stable).
fn sort_descending<T: Real>(s: &mut [T], n: usize, u: &mut MatMut<'_, T>, v: &mut MatMut<'_, T>) {
    for i in 0..n {
        let mut k = i;
        for j in i + 1..n {
            if s[j] > s[k] {
                k = j;
            }
        }
        for j in (i..k).rev() {
            s.swap(j, j + 1);
            u.swap_cols(j, j + 1);
            v.swap_cols(j, j + 1);
        }
    }
}

/// Divides each column of `u` by its singular value; a column whose value is zero becomes
/// the unit vector that keeps the most of its length when orthogonalised (twice, classical
/// Gram-Schmidt) against the columns before it, normalised.
fn normalise<T: Real>(u: &mut MatMut<'_, T>, s: &[T]) {
    let (m, n) = (u.rows(), u.cols());
    for (j, &sj) in s.iter().enumerate().take(n) {
        if sj > T::ZERO {
            for i in 0..m {
                let x = u.at(i, j) / sj;
                u.set(i, j, x);
            }
            continue;
        }
        let mut best = (0, T::ZERO);
        for e in 0..m {
            let norm = complement(u, j, e);
            if norm > best.1 {
                best = (e, norm);
            }
        }
        let norm = complement(u, j, best.0);
        for i in 0..m {
            let x = u.at(i, j) / norm;
            u.set(i, j, x);
        }
    }
}

/// Sets column `j` of `u` to the unit vector `e`, orthogonalised against columns `0..j`,
/// and returns its length.
fn complement<T: Real>(u: &mut MatMut<'_, T>, j: usize, e: usize) -> T {
    let m = u.rows();
    for i in 0..m {
        u.set(i, j, if i == e { T::ONE } else { T::ZERO });
    }
    for _ in 0..2 {
        for k in 0..j {
            let mut d = T::ZERO;
            for i in 0..m {
                d += u.at(i, k) * u.at(i, j);
            }
            for i in 0..m {
                let x = u.at(i, j) - d * u.at(i, k);
                u.set(i, j, x);
            }
        }
    }
    let mut norm = T::ZERO;
    for i in 0..m {
        norm += u.at(i, j) * u.at(i, j);
    }
    norm.sqrt()
}

/// The singular values of the `rows x cols` matrix stored row-major in `m`, descending;
/// `None` if the method does not converge.
pub fn singular_values(m: &[f64], rows: usize, cols: usize) -> Option<Vec<f64>> {
    // Work on the taller of A and A' (the same singular values); column-major A' is
    // row-major A.
    let (r, c, mut a) = if rows >= cols {
        let mut a = vec![0.0; rows * cols];
        for i in 0..rows {
            for j in 0..cols {
                a[i + j * rows] = m[i * cols + j];
            }
        }
        (rows, cols, a)
    } else {
        (cols, rows, m[..rows * cols].to_vec())
    };
    let mut v = vec![0.0; c * c];
    let mut s = vec![0.0; c];
    let mut um = MatMut::new(&mut a, r, c, r.max(1))?;
    let mut vm = MatMut::new(&mut v, c, c, c.max(1))?;
    svd_tall(&mut um, &mut s, &mut vm).ok()?;
    Some(s)
}
