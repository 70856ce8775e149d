//! Symmetric eigenvalues and eigenvectors by the cyclic Jacobi method (Golub and Van Loan,
//! *Matrix Computations*, 4th ed., Algorithm 8.5.3), which is simple, backward stable and,
//! for the small matrices of an LMI's blocks, fast.

use crate::mat::MatMut;
use crate::real::{Real, jacobi_rotation};

/// Sweeps before the method gives up (it converges quadratically: small matrices need 5
/// to 10).
pub const MAX_SWEEPS: usize = 60;

/// The eigen-decomposition did not converge in [`MAX_SWEEPS`] sweeps (a NaN or infinite
/// entry, in practice).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoConvergence;

/// Diagonalises the full symmetric `n x n` matrix `a` in place (`a` ends diagonal, its
/// diagonal the eigenvalues) and, if `v` is given, accumulates the rotations into it (`v`
/// starts as the identity here, so its columns end as the eigenvectors). Then sorts the
/// eigenvalues ascending into `w` (length `n`), permuting `v`'s columns alike.
pub fn eigh<T: Real>(
    a: &mut MatMut<'_, T>,
    w: &mut [T],
    mut v: Option<&mut MatMut<'_, T>>,
) -> Result<(), NoConvergence> {
    let n = a.rows();
    if let Some(v) = v.as_deref_mut() {
        for j in 0..n {
            for i in 0..n {
                v.set(i, j, if i == j { T::ONE } else { T::ZERO });
            }
        }
    }
    // An off-diagonal entry is negligible below eps sqrt(|a_pp a_qq|) (relative) or below
    // eps^2 ||A||_F (absolute, so that zero eigenvalues do not stall the sweeps).
    let mut frob = T::ZERO;
    for j in 0..n {
        for i in 0..n {
            frob += a.at(i, j) * a.at(i, j);
        }
    }
    if !frob.is_finite() {
        return Err(NoConvergence);
    }
    let floor = T::EPSILON * T::EPSILON * frob.sqrt();
    let mut converged = n < 2;
    for _ in 0..MAX_SWEEPS {
        if converged {
            break;
        }
        converged = true;
        for p in 0..n.saturating_sub(1) {
            for q in p + 1..n {
                let apq = a.at(p, q);
                let (app, aqq) = (a.at(p, p), a.at(q, q));
                if apq.abs() <= T::EPSILON * app.abs().sqrt() * aqq.abs().sqrt()
                    || apq.abs() <= floor
                {
                    a.set(p, q, T::ZERO);
                    a.set(q, p, T::ZERO);
                    continue;
                }
                converged = false;
                rotate(a, p, q, v.as_deref_mut());
            }
        }
    }
    if !converged {
        return Err(NoConvergence);
    }
    for (i, wi) in w.iter_mut().enumerate().take(n) {
        *wi = a.at(i, i);
    }
    sort_ascending(w, n, v);
    Ok(())
}

/// One rotation `A <- J' A J`, `V <- V J` zeroing `a_pq` (Golub and Van Loan, eq. 8.5.2).
fn rotate<T: Real>(a: &mut MatMut<'_, T>, p: usize, q: usize, v: Option<&mut MatMut<'_, T>>) {
    let n = a.rows();
    let (app, aqq, apq) = (a.at(p, p), a.at(q, q), a.at(p, q));
    let (c, s) = jacobi_rotation(app, aqq, apq);
    let t = s / c;
    for k in 0..n {
        if k == p || k == q {
            continue;
        }
        let (akp, akq) = (a.at(k, p), a.at(k, q));
        let (np, nq) = (c * akp - s * akq, s * akp + c * akq);
        a.set(k, p, np);
        a.set(p, k, np);
        a.set(k, q, nq);
        a.set(q, k, nq);
    }
    a.set(p, p, app - t * apq);
    a.set(q, q, aqq + t * apq);
    a.set(p, q, T::ZERO);
    a.set(q, p, T::ZERO);
    if let Some(v) = v {
        v.rotate_cols(p, q, c, s);
    }
}

/// Selection sort of `w[..n]` ascending (stable among equal values), the columns of `v`
/// following.
fn sort_ascending<T: Real>(w: &mut [T], n: usize, mut v: Option<&mut MatMut<'_, T>>) {
    for i in 0..n {
        let mut k = i;
        for j in i + 1..n {
            if w[j] < w[k] {
                k = j;
            }
        }
        if k != i {
            // Shift rather than swap, so that equal values keep their order.
            let wk = w[k];
            for j in (i..k).rev() {
                w[j + 1] = w[j];
                if let Some(v) = v.as_deref_mut() {
                    v.swap_cols(j, j + 1);
                }
            }
            w[i] = wk;
        }
    }
}

/// The eigenvalues of the symmetric `n x n` matrix stored row-major (or column-major: it
/// is symmetric) in `m`, ascending; `None` if the method does not converge.
pub fn eigenvalues(m: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut a = m[..n * n].to_vec();
    let mut w = vec![0.0; n];
    let mut am = MatMut::new(&mut a, n, n, n.max(1))?;
    eigh(&mut am, &mut w, None).ok()?;
    Some(w)
}
