//! A common Lyapunov matrix for a family of fixed loops, as a Clarabel SDP: the search
//! behind the certificate with the arm's mode (docs/dynamics.md, eqs. D7 and D8). Plain
//! matrices in, `X` and the margin `t` out:
//!
//! ```text
//! maximise t  over X = X' (n x n), t
//!   X >= floor I,  X <= x_max I
//!   -[[S_k X + X S_k' + 2 I + 4 alpha X, 2 B_in], [*, -2 sigma2^2 I]] - t I >= 0  (continuous)
//!   [[2 X, S_k X], [X S_k', 2 X]] - t I >= 0                                       (one tick's)
//! ```
//!
//! Each `S_k` is the sum of two loops' matrices, `A_ij + A_ji` (a pair of Theorem 1's
//! relaxation; `2 A` for a single loop).
//!
//! `x_max` normalises `t`, which otherwise grows with `X`. The answer is checked again by
//! `crate::modal::check`, never taken on the solver's word.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus};

use super::affine::{AffMat, Affine};
use super::builder::Emitter;
use super::{Layout, SolveSettings, SolverRejected, svec};
use crate::dense::Square;

/// The family: every matrix `n x n`, `input` `n x inputs` row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// The order `n`.
    pub n: usize,
    /// Continuous pairs' `S_k` (eq. D7).
    pub continuous: Vec<Square>,
    /// Sampled pairs' one-tick `S_k` (eq. D8).
    pub discrete: Vec<Square>,
    /// `B_in`, row-major, one per continuous condition (with feedforward it varies with the
    /// loop).
    pub input: Vec<Vec<f64>>,
    /// Columns of `B_in`.
    pub inputs: usize,
    /// `sigma2`.
    pub sigma2: f64,
    /// `alpha` (1/s).
    pub decay: f64,
    /// `X >= floor I`.
    pub floor: f64,
    /// `X <= x_max I`.
    pub x_max: f64,
}

impl Family {
    /// Rows of Clarabel's `A x + s = b`, counted before building (the spec's validation
    /// bounds the work of a cell before any family is formed).
    pub fn rows(&self) -> usize {
        let n = self.n;
        2 * svec(n)
            + self.continuous.len() * svec(n + self.inputs)
            + self.discrete.len() * svec(2 * n)
    }
}

/// What Clarabel returned.
#[derive(Debug, Clone)]
pub struct FamilySolution {
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time (s).
    pub solve_time: f64,
    /// `X`, symmetrised from its upper triangle.
    pub x: Square,
    /// The margin `t`.
    pub t: f64,
}

/// `X` as affine expressions: the upper triangle by columns, `t` after it.
fn x_expr(n: usize) -> AffMat {
    AffMat::from_fn(n, n, |r, c| Affine::var(Layout::x(r, c)))
}

/// `A X` for a constant `A`.
fn times_x(a: &Square, x: &AffMat) -> AffMat {
    let n = a.n;
    AffMat::from_fn(n, n, |r, c| {
        let mut e = Affine::default();
        for k in 0..n {
            e.add_scaled(a.at(r, k), x.at(k, c));
        }
        e
    })
}

fn continuous_cone(f: &Family, (a, input): (&Square, &[f64]), x: &AffMat, t: &Affine) -> AffMat {
    let (n, m) = (f.n, f.inputs);
    let ax = times_x(a, x);
    let mut s = AffMat::zeros(n + m, n + m);
    for r in 0..n {
        for c in r..n {
            let mut e = Affine::default();
            e.add_scaled(-1.0, ax.at(r, c));
            e.add_scaled(-1.0, ax.at(c, r));
            e.add_scaled(-4.0 * f.decay, x.at(r, c));
            if r == c {
                e.c -= 2.0;
                e.add_scaled(-1.0, t);
            }
            s.set_sym(r, c, e);
        }
        for k in 0..m {
            s.set_sym(r, n + k, Affine::constant(-2.0 * input[r * m + k]));
        }
    }
    for k in 0..m {
        let mut e = Affine::constant(2.0 * f.sigma2 * f.sigma2);
        e.add_scaled(-1.0, t);
        s.set_sym(n + k, n + k, e);
    }
    s
}

fn discrete_cone(n: usize, a: &Square, x: &AffMat, t: &Affine) -> AffMat {
    let ax = times_x(a, x);
    let mut s = AffMat::zeros(2 * n, 2 * n);
    for r in 0..n {
        for c in 0..n {
            let mut e = x.at(r, c).scaled(2.0);
            if r == c {
                e.add_scaled(-1.0, t);
            }
            *s.at_mut(r, c) = e.clone();
            *s.at_mut(n + r, n + c) = e;
            *s.at_mut(r, n + c) = ax.at(r, c).clone();
            *s.at_mut(n + c, r) = ax.at(r, c).clone();
        }
    }
    s
}

/// Builds and solves the family's SDP.
pub fn solve(f: &Family, settings: &SolveSettings) -> Result<FamilySolution, SolverRejected> {
    linalg::link();
    let n = f.n;
    let x = x_expr(n);
    let t_var = svec(n);
    let t = Affine::var(t_var);
    let mut em = Emitter::default();
    let bound = |c0: f64, sign: f64| {
        AffMat::from_fn(n, n, |r, c| {
            let mut e = x.at(r, c).scaled(sign);
            if r == c {
                e.c += c0;
            }
            e
        })
    };
    em.psd(&bound(-f.floor, 1.0));
    em.psd(&bound(f.x_max, -1.0));
    for (a, input) in f.continuous.iter().zip(&f.input) {
        em.psd(&continuous_cone(f, (a, input), &x, &t));
    }
    for a in &f.discrete {
        em.psd(&discrete_cone(n, a, &x, &t));
    }
    let vars = t_var + 1;
    let mut q = vec![0.0; vars];
    q[t_var] = -1.0; // maximise t
    let a = CscMatrix::new_from_triplets(em.rows, vars, em.ii, em.jj, em.vv);
    let p = CscMatrix::zeros((vars, vars));
    let mut solver = DefaultSolver::new(&p, &q, &a, &em.b, &em.cones, settings.clarabel()?)
        .map_err(|e| SolverRejected(e.to_string()))?;
    solver.solve();
    let sol = &solver.solution;
    let mut xs = Square::zeros(n);
    for r in 0..n {
        for c in 0..n {
            xs.set(r, c, sol.x[Layout::x(r, c)]);
        }
    }
    Ok(FamilySolution {
        status: sol.status,
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        x: xs,
        t: sol.x[t_var],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scalar-like family: `S = -a I` is stable with `X = x I` when `2 a x > 2 + 4 alpha x`
    /// (no input); a Schur pair `S = 2 * 0.5 I` needs `2 x - x >= t`, so at `x_max = 10` the
    /// margin is 10 (the input block allows up to `2 sigma2^2 = 200`).
    #[test]
    fn a_stable_family_has_a_positive_margin() {
        let n = 2;
        let f = Family {
            n,
            continuous: vec![Square::identity(n, -4.0)],
            discrete: vec![Square::identity(n, 1.0)],
            input: vec![vec![0.0; n]],
            inputs: 1,
            sigma2: 10.0,
            decay: 0.0,
            floor: 1e-3,
            x_max: 10.0,
        };
        let sol = solve(&f, &SolveSettings::default()).unwrap();
        assert_eq!(sol.status, SolverStatus::Solved);
        // Continuous: 8 x - 2 - t at x = 10 gives 78; discrete: 2 x - x - t: 10.
        assert!((sol.t - 10.0).abs() < 1e-5, "{}", sol.t);
        assert_eq!(f.rows(), 2 * 3 + 6 + 10);
    }
}
