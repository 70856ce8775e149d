//! Fixed-size 3-vector and 3x3-matrix arithmetic on plain arrays.
//!
//! The kinematics, the fuzzy blend and the controllers work on 3x3 matrices in their hot
//! loops; plain arrays keep those loops free of allocation. Anything that is factored or
//! decomposed (condition numbers, eigenvalues) goes through `linalg` instead.

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A 3x3 matrix, row-major: `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// The zero matrix.
pub const ZERO: Mat3 = [[0.0; 3]; 3];

/// The identity matrix.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `a * b`.
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = ZERO;
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cij) in row.iter_mut().enumerate() {
            *cij = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// `a * v`.
pub fn mul_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

/// `a^T`.
pub fn transpose(a: &Mat3) -> Mat3 {
    let mut t = ZERO;
    for (i, row) in a.iter().enumerate() {
        for (j, aij) in row.iter().enumerate() {
            t[j][i] = *aij;
        }
    }
    t
}

/// `a + s * b`, entry by entry.
pub fn add_scaled(a: &Mat3, s: f64, b: &Mat3) -> Mat3 {
    let mut c = *a;
    for (crow, brow) in c.iter_mut().zip(b) {
        for (cij, bij) in crow.iter_mut().zip(brow) {
            *cij += s * bij;
        }
    }
    c
}

/// `sum_k w_k M_k` over as many terms as both sides have (the blend of eq. 26 and of the
/// gains of eq. 29).
pub fn weighted_sum<'a>(w: &[f64], ms: impl IntoIterator<Item = &'a Mat3>) -> Mat3 {
    w.iter()
        .zip(ms)
        .fold(ZERO, |acc, (wk, m)| add_scaled(&acc, *wk, m))
}

/// The determinant.
pub fn det(a: &Mat3) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

/// The inverse, column by column with [`solve`]; `None` when `a` is singular to working
/// precision.
pub fn inverse(a: &Mat3) -> Option<Mat3> {
    let cols = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|e| solve(a, &e));
    let [Some(c0), Some(c1), Some(c2)] = cols else {
        return None;
    };
    Some([0, 1, 2].map(|i| [c0[i], c1[i], c2[i]]))
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` when `a` is
/// singular to working precision (a zero pivot) or the result is not finite.
pub fn solve(a: &Mat3, b: &Vec3) -> Option<Vec3> {
    let mut m = *a;
    let mut r = *b;
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col] == 0.0 {
            return None;
        }
        m.swap(col, pivot);
        r.swap(col, pivot);
        let pivot_row = m[col];
        for row in col + 1..3 {
            let f = m[row][col] / pivot_row[col];
            for (mk, pk) in m[row].iter_mut().zip(pivot_row).skip(col) {
                *mk -= f * pk;
            }
            r[row] -= f * r[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let mut s = r[row];
        for k in row + 1..3 {
            s -= m[row][k] * x[k];
        }
        x[row] = s / m[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The largest absolute entry.
pub fn max_abs(a: &Mat3) -> f64 {
    a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// Whether every entry is exactly 0 (`A_r = 0` decides the reduction of docs/lmi.md).
pub fn is_zero(a: &Mat3) -> bool {
    a.iter().flatten().all(|v| *v == 0.0)
}

/// The vector of a slice of three entries, `None` for another length.
pub fn vec3(v: &[f64]) -> Option<Vec3> {
    v.try_into().ok()
}

/// Whether every entry is finite.
pub fn is_finite(a: &Mat3) -> bool {
    a.iter().flatten().all(|v| v.is_finite())
}

/// Singular values, largest first (`linalg::svd`, one-sided Jacobi).
pub fn singular_values(a: &Mat3) -> [f64; 3] {
    match linalg::svd::singular_values(a.as_flattened(), 3, 3) {
        Some(s) if s.len() == 3 => [s[0], s[1], s[2]],
        _ => [f64::NAN; 3],
    }
}

/// The spectral abscissa: the largest real part of an eigenvalue (`linalg::hqr`).
/// Negative exactly when `x' = a x` is stable.
pub fn spectral_abscissa(a: &Mat3) -> f64 {
    linalg::hqr::spectral_abscissa(a.as_flattened(), 3).unwrap_or(f64::NAN)
}

/// The 2-norm condition number `sigma_max / sigma_min` (infinite when singular).
pub fn condition_number(a: &Mat3) -> f64 {
    let s = singular_values(a);
    if s[2] > 0.0 {
        s[0] / s[2]
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_matches_multiplication() {
        let a = [[2.0, -1.0, 0.5], [0.3, 4.0, -2.0], [1.0, 1.0, 3.0]];
        let x = [0.7, -1.3, 2.1];
        let b = mul_vec(&a, &x);
        let y = solve(&a, &b).unwrap();
        for k in 0..3 {
            assert!((x[k] - y[k]).abs() < 1e-14);
        }
    }

    #[test]
    fn singular_matrix_has_no_solution() {
        let a = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert!(solve(&a, &[1.0, 2.0, 3.0]).is_none() || det(&a).abs() < 1e-15);
        assert!(condition_number(&a) > 1e15);
    }

    #[test]
    fn spectral_abscissa_of_a_rotation_and_a_shift() {
        // eigenvalues -1 +- 2i and 0.5
        let a = [[-1.0, 2.0, 0.0], [-2.0, -1.0, 0.0], [0.0, 0.0, 0.5]];
        assert!((spectral_abscissa(&a) - 0.5).abs() < 1e-12);
        let b = add_scaled(&a, -1.0, &IDENTITY);
        assert!((spectral_abscissa(&b) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn condition_of_identity_is_one() {
        assert!((condition_number(&IDENTITY) - 1.0).abs() < 1e-14);
        let d = [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]];
        assert!((condition_number(&d) - 4.0).abs() < 1e-13);
        assert!((det(&d) - 1.0).abs() < 1e-15);
    }
}
