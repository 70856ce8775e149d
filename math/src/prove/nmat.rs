//! `N x N` matrices of any [`Num`] (an arm's `3 S`), the test that decides a symmetric
//! interval matrix is positive definite, and the enclosure of an inverse.
//!
//! Every product and sum is taken entry by entry in the number type's arithmetic, so the
//! result holds the exact matrix for any members of the operands.

#![allow(clippy::needless_range_loop)] // matrix loops read as the math does

use super::num::Num;
use crate::dense::Dense;
use crate::interval::{Interval, down, up};

/// An `N x N` matrix, row-major.
pub type MatN<T, const N: usize> = [[T; N]; N];

/// An interval matrix.
pub type IMatN<const N: usize> = MatN<Interval, N>;

/// A [`Dense`] of `N x N` as a point interval matrix (exact); NaN outside its size.
pub fn point<const N: usize>(m: &Dense) -> IMatN<N> {
    std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            if r < m.rows() && c < m.cols() {
                Interval::point(m.at(r, c))
            } else {
                Interval::new(f64::NAN, f64::NAN)
            }
        })
    })
}

/// `s I`.
pub fn eye<const N: usize>(s: Interval) -> IMatN<N> {
    std::array::from_fn(|r| std::array::from_fn(|c| if r == c { s } else { Interval::ZERO }))
}

/// An interval matrix as constants of `T`.
pub fn constant<T: Num, const N: usize>(m: &IMatN<N>) -> MatN<T, N> {
    m.map(|row| row.map(T::constant))
}

/// `a * b`.
pub fn mul<T: Num, const N: usize>(a: &MatN<T, N>, b: &MatN<T, N>) -> MatN<T, N> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| (1..N).fold(a[i][0] * b[0][j], |acc, k| acc + a[i][k] * b[k][j]))
    })
}

/// `c * a` for a constant `c`.
pub fn mul_const_left<T: Num, const N: usize>(c: &IMatN<N>, a: &MatN<T, N>) -> MatN<T, N> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let col: [T; N] = std::array::from_fn(|k| a[k][j]);
            T::lincomb(&col, &c[i])
        })
    })
}

/// `a * c` for a constant `c`.
pub fn mul_const_right<T: Num, const N: usize>(a: &MatN<T, N>, c: &IMatN<N>) -> MatN<T, N> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let col: [Interval; N] = std::array::from_fn(|k| c[k][j]);
            T::lincomb(&a[i], &col)
        })
    })
}

/// `a + b`.
pub fn add<T: Num, const N: usize>(a: &MatN<T, N>, b: &MatN<T, N>) -> MatN<T, N> {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] + b[i][j]))
}

/// `a - b`.
pub fn sub<T: Num, const N: usize>(a: &MatN<T, N>, b: &MatN<T, N>) -> MatN<T, N> {
    std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] - b[i][j]))
}

/// `a * c` for a constant `c`.
pub fn times<T: Num, const N: usize>(a: &MatN<T, N>, c: Interval) -> MatN<T, N> {
    a.map(|row| row.map(|v| v.mul_const(c)))
}

/// `a'`.
pub fn transpose<T: Num, const N: usize>(a: &MatN<T, N>) -> MatN<T, N> {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

/// `He(a) = a + a'`.
pub fn he<T: Num, const N: usize>(a: &MatN<T, N>) -> MatN<T, N> {
    add(a, &transpose(a))
}

/// Whether every symmetric matrix within `p` (its upper triangle read for both triangles)
/// is positive definite. With `A` the float midpoints and `rho` an upper bound on the
/// spectral norm of the radii (the smaller of their Frobenius and infinity norms, both
/// bounds for a non-negative symmetric matrix, which bounds every `|E| <= rad`), Weyl's
/// inequality gives `lambda_min(A + E) >= lambda_min(A - rho I)`; the latter is proved
/// positive by a Cholesky factorisation of the point matrix `A - rho I` in interval
/// arithmetic, every pivot's enclosure positive (each pivot of the exact factorisation lies
/// in it). NaN anywhere: false.
pub fn positive_definite<const N: usize>(p: &IMatN<N>) -> bool {
    let entry = |r: usize, c: usize| if r <= c { p[r][c] } else { p[c][r] };
    let mid: [[f64; N]; N] = std::array::from_fn(|r| std::array::from_fn(|c| entry(r, c).mid()));
    let rad: [[f64; N]; N] = std::array::from_fn(|r| std::array::from_fn(|c| entry(r, c).rad()));
    let frob = rad
        .iter()
        .flatten()
        .fold(Interval::ZERO, |acc, v| acc + Interval::point(*v).sqr())
        .sqrt()
        .hi;
    let inf = rad
        .iter()
        .map(|row| {
            row.iter()
                .fold(Interval::ZERO, |a, v| a + Interval::point(*v))
                .hi
        })
        .fold(0.0f64, f64::max);
    let rho = frob.min(inf);
    if !(rho >= 0.0) {
        return false;
    }
    let mut a: IMatN<N> = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let v = Interval::point(mid[r][c]);
            if r == c { v - Interval::point(rho) } else { v }
        })
    });
    // Cholesky in place (lower triangle): a = L L'.
    for k in 0..N {
        let mut d = a[k][k];
        for j in 0..k {
            d = d - a[k][j].sqr();
        }
        if !(d.lo > 0.0) {
            return false;
        }
        let l = d.sqrt();
        a[k][k] = l;
        for i in k + 1..N {
            let mut s = a[i][k];
            for j in 0..k {
                s = s - a[i][j] * a[k][j];
            }
            a[i][k] = s * l.recip();
        }
    }
    true
}

/// The float inverse of `a` by Gauss-Jordan elimination with partial pivoting, or `None`.
fn float_inverse<const N: usize>(a: &[[f64; N]; N]) -> Option<[[f64; N]; N]> {
    let mut m = *a;
    let mut inv: [[f64; N]; N] =
        std::array::from_fn(|r| std::array::from_fn(|c| f64::from(u8::from(r == c))));
    for k in 0..N {
        let p = (k..N).max_by(|&i, &j| m[i][k].abs().total_cmp(&m[j][k].abs()))?;
        if !(m[p][k].abs() > 0.0) {
            return None;
        }
        m.swap(k, p);
        inv.swap(k, p);
        let d = m[k][k];
        for c in 0..N {
            m[k][c] /= d;
            inv[k][c] /= d;
        }
        for i in 0..N {
            if i != k {
                let f = m[i][k];
                for c in 0..N {
                    m[i][c] -= f * m[k][c];
                    inv[i][c] -= f * inv[k][c];
                }
            }
        }
    }
    Some(inv)
}

/// An enclosure of the inverse of every matrix in `a`: `Y` a float inverse of its
/// midpoints, `E = I - a Y` enclosed, `e = ||E||_inf < 1/2`; then `a^-1 = Y (I - E)^-1` and
/// `||a^-1 - Y||_inf <= ||Y||_inf e / (1 - e)`, which bounds every entry. `None` when `e`
/// is not below 1/2 or the midpoints are singular.
pub fn inverse<const N: usize>(a: &IMatN<N>) -> Option<IMatN<N>> {
    let y = float_inverse(&a.map(|row| row.map(Interval::mid)))?;
    let yi: IMatN<N> = y.map(|row| row.map(Interval::point));
    let ay = mul(a, &yi);
    let norm_inf = |m: &IMatN<N>| {
        m.iter()
            .map(|row| {
                row.iter()
                    .fold(Interval::ZERO, |s, v| s + Interval::point(v.mag()))
                    .hi
            })
            .fold(0.0f64, f64::max)
    };
    let resid: IMatN<N> = std::array::from_fn(|r| {
        std::array::from_fn(|c| Interval::point(f64::from(u8::from(r == c))) - ay[r][c])
    });
    let e = norm_inf(&resid);
    if !(e < 0.5) {
        return None;
    }
    let bound = up(norm_inf(&yi) * up(e / down(1.0 - e)));
    Some(yi.map(|row| row.map(|v| v.widen(bound))))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m2(a: [[f64; 2]; 2]) -> IMatN<2> {
        a.map(|row| row.map(Interval::point))
    }

    #[test]
    fn definiteness_is_decided_with_the_radii() {
        assert!(positive_definite(&m2([[2.0, 1.0], [1.0, 2.0]])));
        assert!(!positive_definite(&m2([[1.0, 2.0], [2.0, 1.0]])));
        // Eigenvalues 1 and 3: radii of 0.4 keep it, radii of 1.2 do not.
        let widen = |r: f64| m2([[2.0, 1.0], [1.0, 2.0]]).map(|row| row.map(|v| v.widen(r)));
        assert!(positive_definite(&widen(0.4)));
        assert!(!positive_definite(&widen(1.2)));
        let mut nan = m2([[2.0, 0.0], [0.0, 2.0]]);
        nan[0][1] = Interval::new(f64::NAN, f64::NAN);
        assert!(!positive_definite(&nan));
    }

    #[test]
    fn the_inverse_encloses_the_exact_one() {
        let a = m2([[4.0, 1.0], [2.0, 3.0]]);
        let inv = inverse(&a).unwrap();
        // The exact inverse: [[3, -1], [-2, 4]] / 10.
        let exact = [[0.3, -0.1], [-0.2, 0.4]];
        for r in 0..2 {
            for c in 0..2 {
                assert!(inv[r][c].contains(exact[r][c]), "{:?}", inv[r][c]);
                assert!(inv[r][c].rad() < 1e-14);
            }
        }
        assert!(inverse(&m2([[1.0, 2.0], [2.0, 4.0]])).is_none());
    }
}
