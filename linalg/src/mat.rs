//! Column-major matrices with a leading dimension, as BLAS and LAPACK store them: entry
//! `(i, j)` of an `m x n` matrix with leading dimension `ld >= m` is `data[i + j * ld]`.

use crate::real::Real;

/// The entries a `rows x cols` column-major matrix with leading dimension `ld` occupies:
/// `ld (cols - 1) + rows`, or 0 when it is empty.
pub fn extent(rows: usize, cols: usize, ld: usize) -> usize {
    if rows == 0 || cols == 0 {
        0
    } else {
        ld * (cols - 1) + rows
    }
}

/// A read-only column-major matrix.
#[derive(Clone, Copy, Debug)]
pub struct MatRef<'a, T> {
    data: &'a [T],
    rows: usize,
    cols: usize,
    ld: usize,
}

/// A column-major matrix that can be written.
#[derive(Debug)]
pub struct MatMut<'a, T> {
    data: &'a mut [T],
    rows: usize,
    cols: usize,
    ld: usize,
}

impl<'a, T: Real> MatRef<'a, T> {
    /// `data` as a `rows x cols` matrix with leading dimension `ld`; `None` if `ld < rows`
    /// or `data` is shorter than [`extent`].
    pub fn new(data: &'a [T], rows: usize, cols: usize, ld: usize) -> Option<Self> {
        (ld >= rows.max(1) && data.len() >= extent(rows, cols, ld)).then_some(MatRef {
            data,
            rows,
            cols,
            ld,
        })
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(i, j)`.
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> T {
        self.data[i + j * self.ld]
    }
}

impl<'a, T: Real> MatMut<'a, T> {
    /// `data` as a `rows x cols` matrix with leading dimension `ld`; `None` if `ld < rows`
    /// or `data` is shorter than [`extent`].
    pub fn new(data: &'a mut [T], rows: usize, cols: usize, ld: usize) -> Option<Self> {
        (ld >= rows.max(1) && data.len() >= extent(rows, cols, ld)).then_some(MatMut {
            data,
            rows,
            cols,
            ld,
        })
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(i, j)`.
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> T {
        self.data[i + j * self.ld]
    }

    /// Sets entry `(i, j)`.
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: T) {
        self.data[i + j * self.ld] = v;
    }

    /// The same matrix, read-only.
    pub fn as_ref(&self) -> MatRef<'_, T> {
        MatRef {
            data: self.data,
            rows: self.rows,
            cols: self.cols,
            ld: self.ld,
        }
    }

    /// Swaps columns `p` and `q`.
    pub fn swap_cols(&mut self, p: usize, q: usize) {
        for i in 0..self.rows {
            self.data.swap(i + p * self.ld, i + q * self.ld);
        }
    }

    /// Replaces columns `p`, `q` by `c a_p - s a_q` and `s a_p + c a_q` (a plane rotation).
    pub fn rotate_cols(&mut self, p: usize, q: usize, c: T, s: T) {
        for i in 0..self.rows {
            let (x, y) = (self.at(i, p), self.at(i, q));
            self.set(i, p, c * x - s * y);
            self.set(i, q, s * x + c * y);
        }
    }
}

/// Strided vector access for the BLAS level-2 routines: element `k` of an `n`-vector with
/// increment `inc` (negative increments run backwards from the end, as BLAS specifies).
#[derive(Clone, Copy, Debug)]
pub struct Stride {
    start: usize,
    inc: isize,
}

impl Stride {
    /// The stride of an `n`-vector with increment `inc` (non-zero); `None` if `len` is too
    /// short for it.
    pub fn new(n: usize, inc: isize, len: usize) -> Option<Self> {
        if inc == 0 {
            return None;
        }
        let span = n.saturating_sub(1).checked_mul(inc.unsigned_abs())?;
        if n > 0 && span >= len {
            return None;
        }
        let start = if inc < 0 { span } else { 0 };
        Some(Stride { start, inc })
    }

    /// The index of element `k`.
    #[inline]
    pub fn index(&self, k: usize) -> usize {
        self.start
            .wrapping_add_signed(self.inc.wrapping_mul(k as isize))
    }
}
