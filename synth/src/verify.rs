//! Independent check of a design, not through the solver: rebuild every `Xi_ij + Xi_ji`
//! (LMI.md) and `X` densely from `X`, `F_j`, `G_j` (with `M_j = F_j X`, `N_j = G_j X`, the
//! gains as they will be written), and compute their eigenvalues with faer.
//!
//! Certified when `lambda_min(X) >= eps1` and `lambda_max(Xi_ij + Xi_ji) <= -eps2` for every
//! `i <= j`, each within [`TOLERANCE`] times the size of the matrix's entries (the rounding
//! of a dense eigensolver; the solver itself works with margins a little tighter than the
//! spec's, so that its residuals cannot take them away).

use faer::Mat;
use faer::Side;
use serde::Serialize;

use crate::lmi::{N, Problem};
use crate::mat3::{self, Mat3};

/// Relative tolerance of the eigenvalue checks.
pub const TOLERANCE: f64 = 1e-9;

/// Which condition is tightest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Worst {
    /// `X >= eps1 I`.
    X,
    /// `Xi_ij + Xi_ji <= -eps2 I` for rules `i <= j` (numbered from 1).
    Pair(usize, usize),
}

impl std::fmt::Display for Worst {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Worst::X => write!(f, "X >= eps1 I"),
            Worst::Pair(i, j) => write!(f, "rules ({i}, {j})"),
        }
    }
}

/// The outcome of the independent check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certificate {
    /// Whether every condition holds (within the tolerance).
    pub certified: bool,
    /// Smallest slack over all conditions: `min(lambda_min(X) - eps1, -eps2 - lambda_max)`.
    pub margin: f64,
    /// Where the smallest slack is.
    pub worst: Worst,
    /// `lambda_min(X)`.
    pub lambda_min_x: f64,
    /// Largest `lambda_max(Xi_ij + Xi_ji)` over all pairs.
    pub lambda_max_xi: f64,
    /// The pair with the largest `lambda_max`.
    pub worst_pair: (usize, usize),
    /// Absolute tolerance the tightest condition was granted.
    pub tolerance: f64,
}

fn eigenvalues(m: &[f64], d: usize) -> Vec<f64> {
    let a = Mat::from_fn(d, d, |r, c| m[r * d + c]);
    a.self_adjoint_eigenvalues(Side::Lower)
        .unwrap_or_else(|_| vec![f64::NAN; d])
}

/// `Xi_ij + Xi_ji` in full (size `2n + m`), for gains `F`, `G` and `X`.
pub fn xi_pair(
    problem: &Problem,
    x: &Mat3,
    f: &[Mat3],
    g: &[Mat3],
    i: usize,
    j: usize,
) -> (Vec<f64>, usize) {
    let m = problem.inputs();
    let d = 2 * N + m;
    let mut s = vec![0.0; d * d];
    let mi = mat3::mul(&f[i], x);
    let mj = mat3::mul(&f[j], x);
    let ni = mat3::mul(&g[i], x);
    let nj = mat3::mul(&g[j], x);
    let (bi, bj) = (&problem.b[i], &problem.b[j]);
    let e = mat3::add_scaled(&mat3::mul(bi, &mj), 1.0, &mat3::mul(bj, &mi));
    let arx = mat3::mul(&problem.a_r, x);
    let c = mat3::add_scaled(
        &mat3::add_scaled(&mat3::mul(bi, &nj), 1.0, &mat3::mul(bj, &ni)),
        -2.0,
        &arx,
    );
    let mut put = |r: usize, col: usize, v: f64| {
        s[r * d + col] = v;
        s[col * d + r] = v;
    };
    for r in 0..N {
        for k in 0..N {
            let he = e[r][k] + e[k][r] + if r == k { 2.0 } else { 0.0 };
            put(r, k, he);
            put(r, N + k, c[r][k]);
        }
        for k in 0..m {
            put(r, 2 * N + k, -2.0 * problem.b_r[r][k]);
        }
    }
    for k in 0..N {
        put(N + k, N + k, -2.0 * problem.sigma1 * problem.sigma1);
    }
    for k in 0..m {
        put(2 * N + k, 2 * N + k, -2.0 * problem.sigma2 * problem.sigma2);
    }
    (s, d)
}

/// Checks `X`, `F_j`, `G_j` against Theorem 1 for `problem`.
pub fn verify(problem: &Problem, x: &Mat3, f: &[Mat3], g: &[Mat3]) -> Certificate {
    let xs: Vec<f64> = x.iter().flatten().copied().collect();
    let lambda_min_x = eigenvalues(&xs, N).first().copied().unwrap_or(f64::NAN);
    let scale_x = mat3::max_abs(x).max(1.0);
    let x_slack = lambda_min_x - problem.eps1;
    let mut best = (x_slack, Worst::X, TOLERANCE * scale_x);
    let mut worst_pair = (1, 1);
    let mut lambda_max_xi = f64::NEG_INFINITY;
    let mut ok = x_slack >= -TOLERANCE * scale_x;
    for j in 0..problem.rules() {
        for i in 0..=j {
            let (s, d) = xi_pair(problem, x, f, g, i, j);
            let lmax = eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
            let tol = TOLERANCE * s.iter().fold(1.0f64, |a, v| a.max(v.abs()));
            let slack = -problem.eps2 - lmax;
            ok &= slack >= -tol; // false for NaN too
            if lmax.is_nan() || lmax > lambda_max_xi {
                lambda_max_xi = lmax;
                worst_pair = (i + 1, j + 1);
            }
            if slack.is_nan() || slack < best.0 {
                best = (slack, Worst::Pair(i + 1, j + 1), tol);
            }
        }
    }
    Certificate {
        certified: ok && best.0.is_finite(),
        margin: best.0,
        worst: best.1,
        lambda_min_x,
        lambda_max_xi,
        worst_pair,
        tolerance: best.2,
    }
}
