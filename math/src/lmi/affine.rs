//! Affine expressions in the SDP's unknowns, and dense matrices of them: the builder
//! writes every condition as such a matrix, and the emitter turns it into rows of
//! Clarabel's `A x + s = b`.

use crate::dense::Dense;

/// An affine expression `c + sum coeff_k x_k` (terms in the order they were added, which
/// fixes the order of `A`'s triplets and so the solver's arithmetic).
#[derive(Debug, Clone, Default)]
pub(super) struct Affine {
    pub(super) c: f64,
    pub(super) terms: Vec<(usize, f64)>,
}

impl Affine {
    /// The constant `c`.
    pub(super) fn constant(c: f64) -> Self {
        Affine {
            c,
            terms: Vec::new(),
        }
    }

    /// The unknown `x_k`.
    pub(super) fn var(k: usize) -> Self {
        Affine {
            c: 0.0,
            terms: vec![(k, 1.0)],
        }
    }

    /// `self += s * other` (nothing for `s = 0`).
    pub(super) fn add_scaled(&mut self, s: f64, other: &Affine) {
        if s == 0.0 {
            return;
        }
        self.c += s * other.c;
        self.terms
            .extend(other.terms.iter().map(|&(k, v)| (k, s * v)));
    }

    /// `s * self`.
    pub(super) fn scaled(&self, s: f64) -> Affine {
        let mut e = Affine::default();
        e.add_scaled(s, self);
        e
    }
}

/// A dense `rows x cols` matrix of affine expressions, row-major.
#[derive(Debug, Clone)]
pub(super) struct AffMat {
    rows: usize,
    cols: usize,
    e: Vec<Affine>,
}

impl AffMat {
    /// The zero matrix.
    pub(super) fn zeros(rows: usize, cols: usize) -> Self {
        AffMat {
            rows,
            cols,
            e: vec![Affine::default(); rows * cols],
        }
    }

    /// Entry `(r, c)` from `f(r, c)`, row by row.
    pub(super) fn from_fn(
        rows: usize,
        cols: usize,
        mut f: impl FnMut(usize, usize) -> Affine,
    ) -> Self {
        let mut e = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                e.push(f(r, c));
            }
        }
        AffMat { rows, cols, e }
    }

    /// Rows.
    pub(super) fn rows(&self) -> usize {
        self.rows
    }

    /// Entry `(r, c)`.
    pub(super) fn at(&self, r: usize, c: usize) -> &Affine {
        &self.e[r * self.cols + c]
    }

    /// Entry `(r, c)`, mutable.
    pub(super) fn at_mut(&mut self, r: usize, c: usize) -> &mut Affine {
        &mut self.e[r * self.cols + c]
    }

    /// Sets `(r, c)` and `(c, r)` to `e` (a symmetric matrix's entry).
    pub(super) fn set_sym(&mut self, r: usize, c: usize, e: Affine) {
        *self.at_mut(c, r) = e.clone();
        *self.at_mut(r, c) = e;
    }

    /// Writes `block` with its top-left corner at `(r0, c0)`.
    pub(super) fn put(&mut self, r0: usize, c0: usize, block: &AffMat) {
        for r in 0..block.rows {
            for c in 0..block.cols {
                *self.at_mut(r0 + r, c0 + c) = block.at(r, c).clone();
            }
        }
    }

    /// Row `k` as a `1 x cols` matrix.
    pub(super) fn row(&self, k: usize) -> AffMat {
        AffMat::from_fn(1, self.cols, |_, c| self.at(k, c).clone())
    }

    /// `s * self`, entry by entry.
    pub(super) fn scaled(&self, s: f64) -> AffMat {
        AffMat::from_fn(self.rows, self.cols, |r, c| self.at(r, c).scaled(s))
    }

    /// `s * self + s * other`, entry by entry.
    pub(super) fn sum_scaled(&self, other: &AffMat, s: f64) -> AffMat {
        AffMat::from_fn(self.rows, self.cols, |r, c| {
            let mut e = Affine::default();
            e.add_scaled(s, self.at(r, c));
            e.add_scaled(s, other.at(r, c));
            e
        })
    }

    /// Entry `(r, c)` of the constant matrix `b` (`rows x k`) times `self` (`k x cols`):
    /// `sum_k b[r][k] self[k][c]`, in index order.
    pub(super) fn left_mul_at(&self, b: &Dense, r: usize, c: usize) -> Affine {
        let mut e = Affine::default();
        for k in 0..b.cols() {
            e.add_scaled(b.at(r, k), self.at(k, c));
        }
        e
    }

    /// Columns.
    pub(super) fn cols(&self) -> usize {
        self.cols
    }

    /// The `rows x cols` block at `(r0, c0)`.
    pub(super) fn block(&self, r0: usize, c0: usize, rows: usize, cols: usize) -> AffMat {
        AffMat::from_fn(rows, cols, |r, c| self.at(r0 + r, c0 + c).clone())
    }

    /// `sum_j w_j ys[j]`, entry by entry.
    pub(super) fn blend(ys: &[AffMat], w: &[f64]) -> AffMat {
        let (rows, cols) = ys.first().map_or((0, 0), |y| (y.rows, y.cols));
        AffMat::from_fn(rows, cols, |r, c| {
            let mut e = Affine::default();
            for (wj, yj) in w.iter().zip(ys) {
                e.add_scaled(*wj, yj.at(r, c));
            }
            e
        })
    }
}
