//! Dense matrices of explicit dimensions, for what is not 3 x 3: the Lyapunov matrix `X` of
//! a design (`t x t` for a P design of an arm of `t = 3 S` task coordinates, `2t x 2t` with
//! integral action, docs/synthesis.md), the state-feedback row `[F_j K_j]` (`t x n`) and an
//! arm's local models. Stored row-major on the heap; factorisations go through `linalg`. A
//! gains file writes one as an array of rows, the same TOML a `[[f64; 3]; 3]` gives; an
//! array larger than [`MAX_READ_SIDE`] is an error there. [`Square`] holds a square matrix
//! of any order: the loop with the arm's mode (9 x 9, 12 x 12, `crate::modal`).

use linalg::blas::Uplo;
use linalg::factor;
use linalg::mat::MatMut;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::mat3::Mat3;

/// Most reference inputs, and longest side of a one-section design's matrices.
pub const MAX_SIDE: usize = 6;

/// Longest side a [`Dense`] read from a file may have: `X` of three sections with integral
/// action.
pub const MAX_READ_SIDE: usize = 18;

/// A `rows x cols` matrix, row-major, on the heap (one allocation of `rows * cols`
/// entries: a fixed capacity large enough for three sections would cost every small
/// matrix of a grid check that many entries' traffic).
#[derive(Debug, Clone)]
pub struct Dense {
    rows: usize,
    cols: usize,
    v: Vec<f64>,
}

impl PartialEq for Dense {
    fn eq(&self, other: &Self) -> bool {
        (self.rows, self.cols) == (other.rows, other.cols) && self.as_slice() == other.as_slice()
    }
}

impl Dense {
    /// The zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Dense::from_fn(rows, cols, |_, _| 0.0)
    }

    /// Entry `(r, c)` from `f(r, c)`, row by row. The sizes are the callers' (a spec's and a
    /// gains file's are bounded on reading: [`MAX_READ_SIDE`]).
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut v = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                v.push(f(r, c));
            }
        }
        Dense { rows, cols, v }
    }

    /// `s I_n`.
    pub fn scaled_identity(n: usize, s: f64) -> Self {
        Dense::from_fn(n, n, |r, c| if r == c { s } else { 0.0 })
    }

    /// Sets entry `(r, c)` (inside the shape).
    pub fn set(&mut self, r: usize, c: usize, v: f64) {
        if r < self.rows && c < self.cols {
            self.v[r * self.cols + c] = v;
        }
    }

    /// The matrix of these rows (each as long as the first; missing entries are zero).
    pub fn from_rows(rows: &[Vec<f64>]) -> Self {
        let cols = rows.first().map_or(0, Vec::len);
        Dense::from_fn(rows.len(), cols, |r, c| {
            rows[r].get(c).copied().unwrap_or(0.0)
        })
    }

    /// A 3 x 3 matrix.
    pub fn from_mat3(m: &Mat3) -> Self {
        Dense::from_fn(3, 3, |r, c| m[r][c])
    }

    /// The leading 3 x 3 block (entries outside the shape are zero).
    pub fn to_mat3(&self) -> Mat3 {
        [0, 1, 2].map(|r| {
            [0, 1, 2].map(|c| {
                if r < self.rows && c < self.cols {
                    self.at(r, c)
                } else {
                    0.0
                }
            })
        })
    }

    /// `[F K]` (3 x 6), or `F` (3 x 3) when there is no `K`.
    pub fn feedback(f: &Mat3, k: Option<&Mat3>) -> Self {
        match k {
            Some(k) => Dense::from_fn(3, 6, |r, c| if c < 3 { f[r][c] } else { k[r][c - 3] }),
            None => Dense::from_mat3(f),
        }
    }

    /// `[self other]`, or `self` when there is no `other` (the rows `[F_j K_j]` of a law
    /// with integral action). `other` must have `self`'s rows.
    pub fn hcat(&self, other: Option<&Dense>) -> Self {
        match other {
            Some(k) => Dense::from_fn(self.rows, self.cols + k.cols, |r, c| {
                if c < self.cols {
                    self.at(r, c)
                } else {
                    k.at(r, c - self.cols)
                }
            }),
            None => self.clone(),
        }
    }

    /// The `rows x cols` block at `(r0, c0)`.
    pub fn block(&self, r0: usize, c0: usize, rows: usize, cols: usize) -> Self {
        Dense::from_fn(rows, cols, |r, c| self.at(r0 + r, c0 + c))
    }

    /// Whether every entry is zero.
    pub fn is_zero(&self) -> bool {
        self.as_slice().iter().all(|v| *v == 0.0)
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(r, c)`.
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.v[r * self.cols + c]
    }

    /// The entries, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.v[..self.rows * self.cols]
    }

    /// The 3 x 3 block at `(r0, c0)`.
    pub fn block3(&self, r0: usize, c0: usize) -> Mat3 {
        [0, 1, 2].map(|r| [0, 1, 2].map(|c| self.at(r0 + r, c0 + c)))
    }

    /// `self * other`.
    pub fn mul(&self, other: &Dense) -> Dense {
        Dense::from_fn(self.rows, other.cols, |r, c| {
            (0..self.cols).map(|k| self.at(r, k) * other.at(k, c)).sum()
        })
    }

    /// `self'`.
    pub fn transpose(&self) -> Dense {
        Dense::from_fn(self.cols, self.rows, |r, c| self.at(c, r))
    }

    /// `self + s other`.
    pub fn add_scaled(&self, s: f64, other: &Dense) -> Dense {
        Dense::from_fn(self.rows, self.cols, |r, c| {
            self.at(r, c) + s * other.at(r, c)
        })
    }

    /// `self <- self + s other` in place (entry by entry, the arithmetic of
    /// [`Dense::add_scaled`]).
    pub fn accumulate(&mut self, s: f64, other: &Dense) {
        for (a, b) in self.v.iter_mut().zip(&other.v) {
            *a += s * b;
        }
    }

    /// Largest `|entry|`.
    pub fn max_abs(&self) -> f64 {
        self.as_slice().iter().fold(0.0, |a, v| a.max(v.abs()))
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.as_slice().iter().all(|v| v.is_finite())
    }

    /// The largest real part of an eigenvalue of this square matrix (`linalg::hqr`); NaN
    /// where the eigensolver fails.
    pub fn spectral_abscissa(&self) -> f64 {
        linalg::hqr::spectral_abscissa(self.as_slice(), self.rows).unwrap_or(f64::NAN)
    }

    /// `Y X^-1` for `Y = self` and a symmetric positive definite `X` (Cholesky,
    /// `linalg::factor`), `None` if `X` is not positive definite or the result is not
    /// finite.
    pub fn right_divide(&self, x: &Dense) -> Option<Dense> {
        let n = x.rows;
        if x.cols != n || self.cols != n {
            return None;
        }
        // F = Y X^-1  <=>  X F' = Y' (X symmetric). Column-major X is row-major X; the
        // columns of F' are the rows of Y.
        let mut xl = x.v.clone();
        let mut ft = self.v.clone();
        let mut xm = MatMut::new(&mut xl[..n * n], n, n, n)?;
        factor::cholesky(Uplo::Lower, &mut xm).ok()?;
        let mut fm = MatMut::new(&mut ft[..n * self.rows], n, self.rows, n)?;
        factor::cholesky_solve(Uplo::Lower, &xm, &mut fm);
        let f = Dense::from_fn(self.rows, n, |r, c| ft[r * n + c]);
        f.is_finite().then_some(f)
    }

    /// The rows as vectors (for serialisation).
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        (0..self.rows)
            .map(|r| (0..self.cols).map(|c| self.at(r, c)).collect())
            .collect()
    }
}

impl Serialize for Dense {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_rows().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Dense {
    /// An array of rows of equal length (a ragged array is an error).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        let cols = rows.first().map_or(0, Vec::len);
        if let Some(bad) = rows.iter().position(|r| r.len() != cols) {
            return Err(serde::de::Error::custom(format!(
                "every row must have {cols} entries, as the first has; row {} has {}",
                bad + 1,
                rows[bad].len()
            )));
        }
        if rows.len() > MAX_READ_SIDE || cols > MAX_READ_SIDE {
            return Err(serde::de::Error::custom(format!(
                "expected at most {MAX_READ_SIDE} x {MAX_READ_SIDE} (a design's X is 3 x 3 for one section, 3 S x 3 S for S sections, twice that with integral action), found {} x {cols}",
                rows.len()
            )));
        }
        Ok(Dense::from_fn(rows.len(), cols, |r, c| rows[r][c]))
    }
}

/// A matrix of any shape on the heap, row-major: the arms of several sections and many
/// tendons (`crate::arm`), whose matrices outgrow [`Dense`]'s fixed capacity.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    v: Vec<f64>,
}

impl Matrix {
    /// Entry `(r, c)` from `f(r, c)`.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut v = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                v.push(f(r, c));
            }
        }
        Matrix { rows, cols, v }
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(r, c)`.
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.v[r * self.cols + c]
    }

    /// The entries, row-major.
    pub fn as_slice(&self) -> &[f64] {
        &self.v
    }

    /// `self * other` (sums in index order).
    pub fn mul(&self, other: &Matrix) -> Matrix {
        Matrix::from_fn(self.rows, other.cols, |r, c| {
            (0..self.cols.min(other.rows))
                .map(|k| self.at(r, k) * other.at(k, c))
                .sum()
        })
    }

    /// `self x` for `x` of the column count (a shorter `x` counts as padded with zeros).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        (0..self.rows)
            .map(|r| (0..self.cols).zip(x).map(|(c, v)| self.at(r, c) * v).sum())
            .collect()
    }

    /// `self'`.
    pub fn transpose(&self) -> Matrix {
        Matrix::from_fn(self.cols, self.rows, |r, c| self.at(c, r))
    }

    /// Largest `|entry|`.
    pub fn max_abs(&self) -> f64 {
        self.v.iter().fold(0.0, |a, v| a.max(v.abs()))
    }
}

/// A square matrix of any order, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Square {
    /// The order.
    pub n: usize,
    /// Entries, row-major.
    pub v: Vec<f64>,
}

impl Square {
    /// The zero matrix.
    pub fn zeros(n: usize) -> Self {
        Square {
            n,
            v: vec![0.0; n * n],
        }
    }

    /// `s I`.
    pub fn identity(n: usize, s: f64) -> Self {
        let mut m = Square::zeros(n);
        for k in 0..n {
            m.v[k * n + k] = s;
        }
        m
    }

    /// Entry `(r, c)`.
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.v[r * self.n + c]
    }

    /// Sets entry `(r, c)`.
    pub fn set(&mut self, r: usize, c: usize, x: f64) {
        self.v[r * self.n + c] = x;
    }

    /// `self * other`.
    pub fn mul(&self, other: &Square) -> Square {
        let n = self.n;
        let mut out = Square::zeros(n);
        for r in 0..n {
            for k in 0..n {
                let a = self.at(r, k);
                if a != 0.0 {
                    for c in 0..n {
                        out.v[r * n + c] += a * other.at(k, c);
                    }
                }
            }
        }
        out
    }

    /// The largest absolute row sum (the infinity norm).
    pub fn norm_inf(&self) -> f64 {
        (0..self.n)
            .map(|r| (0..self.n).map(|c| self.at(r, c).abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// The largest real part of an eigenvalue (`linalg::hqr`); NaN where it fails.
    pub fn spectral_abscissa(&self) -> f64 {
        linalg::hqr::spectral_abscissa(&self.v, self.n).unwrap_or(f64::NAN)
    }

    /// The largest modulus of an eigenvalue; NaN where it fails.
    pub fn spectral_radius(&self) -> f64 {
        linalg::hqr::eigenvalues(&self.v, self.n).map_or(f64::NAN, |e| {
            e.iter().fold(0.0, |a, &(re, im)| a.max(re.hypot(im)))
        })
    }
}

/// The lower Cholesky factor of a symmetric `n x n` matrix (as rows), or `None` if it is
/// not (numerically) positive definite.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)] // the textbook loops; NaN is not positive
pub fn cholesky_n(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// The inverse of a lower-triangular matrix with a nonzero diagonal (forward
/// substitution); any float result is a valid congruence as long as it is nonsingular,
/// which a nonzero diagonal guarantees.
#[allow(clippy::needless_range_loop)] // forward substitution, as written
pub fn lower_inverse_n(c: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = c.len();
    let mut inv = vec![vec![0.0; n]; n];
    for col in 0..n {
        for i in col..n {
            let rhs = if i == col { 1.0 } else { 0.0 };
            let s = rhs - (col..i).map(|k| c[i][k] * inv[k][col]).sum::<f64>();
            inv[i][col] = s / c[i][i];
        }
    }
    let ok = (0..n).all(|k| inv[k][k].is_finite() && inv[k][k] != 0.0)
        && inv.iter().flatten().all(|v| v.is_finite());
    ok.then_some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_divide_inverts() {
        let x = Dense::from_fn(6, 6, |r, c| if r == c { 2.0 + r as f64 } else { 0.1 });
        let y = Dense::from_fn(3, 6, |r, c| (r * 6 + c) as f64 - 7.0);
        let f = y.right_divide(&x).unwrap();
        let back = f.mul(&x);
        assert!(back.add_scaled(-1.0, &y).max_abs() < 1e-12);
        assert!(y.right_divide(&Dense::scaled_identity(6, -1.0)).is_none());
    }

    #[test]
    fn reads_back_and_refuses_ragged_rows() {
        let m = Dense::from_fn(2, 3, |r, c| (r + c) as f64);
        #[derive(Serialize, Deserialize)]
        struct W {
            m: Dense,
        }
        let text = toml::to_string(&W { m: m.clone() }).unwrap();
        assert_eq!(toml::from_str::<W>(&text).unwrap().m, m);
        assert!(toml::from_str::<W>("m = [[1.0, 2.0], [3.0]]").is_err());
        // An arm's X is read up to 18 x 18 (three sections with integral action).
        let rows = |n: usize| format!("m = [{}]", vec!["[0.0]"; n].join(", "));
        assert_eq!(toml::from_str::<W>(&rows(18)).unwrap().m.rows(), 18);
        assert!(toml::from_str::<W>(&rows(19)).is_err());
    }
}
