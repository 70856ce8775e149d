//! 3 x 3 interval matrices, and the test that decides a symmetric one is positive definite.
//!
//! Every product and sum is taken entry by entry in [`Interval`] arithmetic, so the result
//! holds the exact matrix for any members of the operands.

use super::num::Num;
use crate::interval::Interval;
use crate::mat3::Mat3;

/// A 3 x 3 matrix of any [`Num`], row-major.
pub type M3<T> = [[T; 3]; 3];

/// A 3 x 3 interval matrix, row-major.
pub type IMat3 = M3<Interval>;

/// The zero matrix.
pub const ZERO: IMat3 = [[Interval::ZERO; 3]; 3];

/// The float matrix `m` as a point interval matrix (exact).
pub fn point(m: &Mat3) -> IMat3 {
    m.map(|row| row.map(Interval::point))
}

/// An interval matrix as constants of `T`.
pub fn constant<T: Num>(m: &IMat3) -> M3<T> {
    m.map(|row| row.map(T::constant))
}

/// Column `j` of `a`.
fn col<T: Num>(a: &M3<T>, j: usize) -> [T; 3] {
    [a[0][j], a[1][j], a[2][j]]
}

/// `a * b`.
pub fn mul<T: Num>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| T::dot(a[i], col(b, j))))
}

/// `c * a` for a constant `c`.
pub fn mul_const_left<T: Num>(c: &IMat3, a: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| T::lincomb(&col(a, j), &c[i])))
}

/// `a * c` for a constant `c`.
pub fn mul_const_right<T: Num>(a: &M3<T>, c: &IMat3) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| T::lincomb(&a[i], &col(c, j))))
}

/// `c * a` for a float matrix `c`.
pub fn mul_point_left<T: Num>(c: &Mat3, a: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| T::lincomb(&col(a, j), &c[i].map(Interval::point))))
}

/// `a * c` for a float matrix `c`.
pub fn mul_point_right<T: Num>(a: &M3<T>, c: &Mat3) -> M3<T> {
    let p = |j: usize| [c[0][j], c[1][j], c[2][j]].map(Interval::point);
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| T::lincomb(&a[i], &p(j))))
}

/// `a + b`.
pub fn add<T: Num>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][j] + b[i][j]))
}

/// `a - b`.
pub fn sub<T: Num>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][j] - b[i][j]))
}

/// `s a`.
pub fn scale<T: Num>(a: &M3<T>, s: f64) -> M3<T> {
    a.map(|row| row.map(|v| v.scale(s)))
}

/// `a'`.
pub fn transpose<T: Num>(a: &M3<T>) -> M3<T> {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[j][i]))
}

/// `He(a) = a + a'`.
pub fn he<T: Num>(a: &M3<T>) -> M3<T> {
    add(a, &transpose(a))
}

/// The inverse of `a`, by its adjugate over its determinant: holds `inverse(A)` for every
/// member `A`; `None` when the determinant's enclosure holds 0.
pub fn inverse(a: &IMat3) -> Option<IMat3> {
    let m = |r: usize, c: usize| a[r][c];
    // Cofactors C_rc; the inverse is C' / det.
    let cof = |r: usize, c: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
        m(r1, c1) * m(r2, c2) - m(r1, c2) * m(r2, c1)
    };
    let det = m(0, 0) * cof(0, 0) + m(0, 1) * cof(0, 1) + m(0, 2) * cof(0, 2);
    if !(det.lo > 0.0 || det.hi < 0.0) {
        return None;
    }
    let inv = det.recip();
    let mut out = ZERO;
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = cof(c, r) * inv;
        }
    }
    Some(out)
}

/// Whether every symmetric matrix whose entries lie in `p` is positive definite.
///
/// Proof: the `(i, j)` and `(j, i)` enclosures hold the same number, so their
/// intersection does. Write every member `S = C + D` with `C` the midpoints and `|D_ij| <=
/// R_ij` (the radii, rounded up). By Weyl's inequality `lambda_min(S) >= lambda_min(C) -
/// ||D||_2`, and `||D||_2 <= ||R||_2 <= min(max row sum of R, ||R||_F)` (`R >= 0`
/// entrywise, Perron-Frobenius). So `C - rho I` positive definite, `rho` that bound, gives
/// `lambda_min(S) > 0`. That is decided by Sylvester's criterion on `C - rho I`: its three
/// leading principal minors, enclosed in interval arithmetic, all have positive lower
/// ends. NaN anywhere decides "no".
pub fn positive_definite(p: &IMat3) -> bool {
    let mut c = [[0.0f64; 3]; 3];
    let mut r = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (a, b) = (p[i][j], p[j][i]);
            let both = Interval::new(a.lo.max(b.lo), a.hi.min(b.hi));
            if !(both.lo <= both.hi) {
                return false; // empty or NaN: no member
            }
            c[i][j] = both.mid();
            r[i][j] = both.rad();
            if !(c[i][j].is_finite() && r[i][j].is_finite()) {
                return false; // f64::max below would drop a NaN
            }
        }
    }
    let row_sum = (0..3)
        .map(|i| {
            r[i].iter()
                .fold(Interval::ZERO, |acc, v| acc + Interval::point(*v))
                .hi
        })
        .fold(0.0f64, f64::max);
    let frob = r
        .iter()
        .flatten()
        .fold(Interval::ZERO, |acc, v| acc + Interval::point(*v).sqr())
        .sqrt()
        .hi;
    let rho = row_sum.min(frob);
    if rho.is_nan() {
        return false;
    }
    let q = |i: usize, j: usize| {
        if i == j {
            Interval::point(c[i][i]) - Interval::point(rho)
        } else {
            Interval::point(c[i][j])
        }
    };
    let d1 = q(0, 0);
    let d2 = q(0, 0) * q(1, 1) - q(0, 1) * q(1, 0);
    let d3 = q(0, 0) * (q(1, 1) * q(2, 2) - q(1, 2) * q(2, 1))
        - q(0, 1) * (q(1, 0) * q(2, 2) - q(1, 2) * q(2, 0))
        + q(0, 2) * (q(1, 0) * q(2, 1) - q(1, 1) * q(2, 0));
    d1.lo > 0.0 && d2.lo > 0.0 && d3.lo > 0.0
}

/// The midpoint matrix, symmetrised: `(mid(p_ij) + mid(p_ji)) / 2`.
pub fn mid_symmetric(p: &IMat3) -> Mat3 {
    let mut c = [[0.0f64; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = 0.5 * (p[i][j].mid() + p[j][i].mid());
        }
    }
    c
}

/// The smallest eigenvalue of a symmetric 3 x 3 float matrix, in closed form (the
/// trigonometric solution of the characteristic cubic); an estimate for reports, not
/// part of any proof.
pub fn lambda_min_sym(a: &Mat3) -> f64 {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if p1 == 0.0 {
        return a[0][0].min(a[1][1]).min(a[2][2]);
    }
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = [0, 1, 2].map(|i| [0, 1, 2].map(|j| (a[i][j] - if i == j { q } else { 0.0 }) / p));
    let r = (crate::mat3::det(&b) / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definiteness_known_answers() {
        // I + D with |D_ij| <= r: the smallest eigenvalue over the members is exactly
        // 1 - 3r (at D = -r ones, eigenvector ones / sqrt 3), and Weyl's bound with the row
        // sum 3r is sharp here: positive definite for every member iff r < 1/3.
        let with = |d: f64, r: f64| {
            let mut p = ZERO;
            for i in 0..3 {
                for j in 0..3 {
                    let c = if i == j { d } else { 0.0 };
                    p[i][j] = Interval::new(c - r, c + r);
                }
            }
            p
        };
        assert!(positive_definite(&with(1.0, 0.0)));
        assert!(positive_definite(&with(1.0, 0.333)));
        assert!(
            !positive_definite(&with(1.0, 0.334)),
            "I - 0.334 ones is indefinite"
        );
        let m = [
            [1.0 - 0.334, -0.334, -0.334],
            [-0.334, 1.0 - 0.334, -0.334],
            [-0.334, -0.334, 1.0 - 0.334],
        ];
        assert!(lambda_min_sym(&m) < 0.0);
        assert!(!positive_definite(&with(f64::NAN, 0.0)));
        // A point matrix with lambda_min = 1e-12 / 2 is proved; negative is not.
        for (s, yes) in [(1e-12, true), (-1e-12, false)] {
            let m = [[1.0, 1.0, 0.0], [1.0, 1.0 + s, 0.0], [0.0, 0.0, 1.0]];
            assert_eq!(positive_definite(&point(&m)), yes, "shift {s}");
        }
    }

    #[test]
    fn inverse_holds_the_exact_inverse() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.25], [0.5, 0.25, 2.0]];
        let inv = inverse(&point(&a)).unwrap();
        // a * inv must hold the identity.
        let prod = mul(&point(&a), &inv);
        for (i, row) in prod.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!(v.contains(if i == j { 1.0 } else { 0.0 }), "{i} {j}: {v:?}");
            }
        }
        assert!(inverse(&point(&[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]])).is_none());
    }

    #[test]
    fn closed_form_lambda_min() {
        let a = [[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 2.0]];
        assert!((lambda_min_sym(&a) - (2.0 - 2f64.sqrt())).abs() < 1e-14);
        assert_eq!(
            lambda_min_sym(&[[3.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 2.0]]),
            -1.0
        );
    }
}
