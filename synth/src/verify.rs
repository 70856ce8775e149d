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
    /// The sampled-data condition `Phi_ij + Phi_ji >= eps2 I` for rules `i <= j`.
    Sampled(usize, usize),
    /// The robust condition at robust point `k` (numbered from 1) at `eta`.
    Robust(usize, [f64; 3]),
}

impl std::fmt::Display for Worst {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Worst::X => write!(f, "X >= eps1 I"),
            Worst::Pair(i, j) => write!(f, "rules ({i}, {j})"),
            Worst::Sampled(i, j) => write!(f, "the sampled-data condition of rules ({i}, {j})"),
            Worst::Robust(k, eta) => write!(
                f,
                "robust point {k} at [{:.4}, {:.4}, {:.4}]",
                eta[0], eta[1], eta[2]
            ),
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

/// `Phi_ij + Phi_ji = [[2X, 2X + T (B_i M_j + B_j M_i)], [*, 2X]]` (size `2n`), the
/// discrete Lyapunov condition of the Euler-discretised loop with period `T`.
pub fn phi_pair(
    problem: &Problem,
    x: &Mat3,
    f: &[Mat3],
    period: f64,
    i: usize,
    j: usize,
) -> (Vec<f64>, usize) {
    let d = 2 * N;
    let mut s = vec![0.0; d * d];
    let (mi, mj) = (mat3::mul(&f[i], x), mat3::mul(&f[j], x));
    let bm = mat3::add_scaled(
        &mat3::mul(&problem.b[i], &mj),
        1.0,
        &mat3::mul(&problem.b[j], &mi),
    );
    for r in 0..N {
        for c in 0..N {
            s[r * d + c] = 2.0 * x[r][c];
            s[(N + r) * d + N + c] = 2.0 * x[r][c];
            let off = 2.0 * x[r][c] + period * bm[r][c];
            s[r * d + N + c] = off;
            s[(N + c) * d + r] = off;
        }
    }
    (s, d)
}

/// Checks `X`, `F_j`, `G_j` against Theorem 1 for `problem` (and, with a sample period,
/// the sampled-data condition).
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
    if let Some(period) = problem.sample_period {
        for j in 0..problem.rules() {
            for i in 0..=j {
                let (s, d) = phi_pair(problem, x, f, period, i, j);
                let lmin = eigenvalues(&s, d).first().copied().unwrap_or(f64::NAN);
                let tol = TOLERANCE * s.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                let slack = lmin - problem.eps2;
                ok &= slack >= -tol;
                if slack.is_nan() || slack < best.0 {
                    best = (slack, Worst::Sampled(i + 1, j + 1), tol);
                }
            }
        }
    }
    let mut one = Problem {
        b: vec![mat3::ZERO],
        robust: Vec::new(),
        ..problem.clone()
    };
    for (k, pt) in problem.robust.iter().enumerate() {
        one.b[0] = pt.b;
        let (fb, gb) = (mat3::weighted_sum(&pt.w, f), mat3::weighted_sum(&pt.w, g));
        let (s, d) = xi_pair(&one, x, &[fb], &[gb], 0, 0);
        let lmax = eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
        let tol = TOLERANCE * s.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let slack = -problem.eps2 - lmax;
        ok &= slack >= -tol;
        if slack.is_nan() || slack < best.0 {
            best = (slack, Worst::Robust(k + 1, pt.eta), tol);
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

/// The design checked on the manipulator's own kinematics instead of the fuzzy model.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridReport {
    /// Points per axis.
    pub n: usize,
    /// Grid points checked (`n^3`); with model-error vertices, a point holds when the
    /// condition holds at every vertex there.
    pub points: usize,
    /// Points where the condition holds.
    pub holds: usize,
    /// `holds / points`.
    pub fraction: f64,
    /// The point with the smallest margin.
    pub worst_point: [f64; 3],
    /// Its margin `-eps2 - lambda_max(2 Xi(eta))` (negative where the condition fails).
    pub worst_margin: f64,
}

/// Checks the Lyapunov and H-infinity condition of Theorem 1 at every point of an `n^3`
/// grid of the workspace with `plant(eta)` (the manipulator's own `J(eta)`, say) in place
/// of the fuzzy model.
///
/// At a point the memberships are numbers, so the blended gains `F(eta) = sum_j w_j F_j`,
/// `G(eta)` give one matrix `Xi(eta)`: `Xi_ij` of LMI.md with `B_i = J(eta)`,
/// `M_j = F(eta) X`, `N_j = G(eta) X`, bilinear in the plant and the gains, so that with the
/// fuzzy model `B~(eta)` it equals `sum_ij w_i w_j Xi_ij`, which the relaxation bounds by
/// `-eps2/2 I`. The same bound is asked with `plant(eta)`: `lambda_max(2 Xi(eta)) <= -eps2`,
/// within [`TOLERANCE`]. A point where the plant cannot be evaluated fails.
#[allow(clippy::too_many_arguments)]
pub fn grid_check(
    problem: &Problem,
    plant: &dyn Fn(&[f64; 3]) -> Option<Mat3>,
    vertices: &[Mat3],
    rules: &crate::membership::RuleBase,
    workspace: &crate::spec::Workspace,
    x: &Mat3,
    f: &[Mat3],
    g: &[Mat3],
    n: usize,
) -> GridReport {
    // Pass/fail at every point by a Cholesky factorisation of -(2 Xi) - eps2 I (cheap);
    // eigenvalues, for the margins, only where it fails, or everywhere if nothing fails.
    let mut one = Problem {
        b: vec![mat3::ZERO],
        ..problem.clone()
    };
    let mut matrices = Vec::new();
    for eta in workspace.grid(n) {
        let w = rules.weights(&eta);
        let (fb, gb) = (mat3::weighted_sum(&w, f), mat3::weighted_sum(&w, g));
        let zero = [mat3::ZERO];
        let offsets: &[Mat3] = if vertices.is_empty() { &zero } else { vertices };
        for dj in offsets {
            let entry = plant(&eta).map(|j| {
                one.b[0] = mat3::add_scaled(&j, 1.0, dj);
                let (s, d) = xi_pair(&one, x, &[fb], &[gb], 0, 0);
                let tol = TOLERANCE * s.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                let ok = definite(&s, d, problem.eps2 - tol);
                (s, d, tol, ok)
            });
            matrices.push((eta, entry));
        }
    }
    // A point holds when every vertex holds there.
    let per_point = vertices.len().max(1);
    let points = matrices.len() / per_point;
    let holds = matrices
        .chunks(per_point)
        .filter(|c| c.iter().all(|(_, e)| e.as_ref().is_some_and(|m| m.3)))
        .count();
    let all_hold = holds == points;
    let mut worst = ([f64::NAN; 3], f64::INFINITY);
    for (eta, entry) in &matrices {
        let margin = match entry {
            None => f64::NEG_INFINITY,
            Some((_, _, _, true)) if !all_hold => continue,
            Some((s, d, _, _)) => {
                -problem.eps2 - eigenvalues(s, *d).last().copied().unwrap_or(f64::NAN)
            }
        };
        if margin.is_nan() || margin < worst.1 {
            worst = (*eta, margin);
        }
    }
    GridReport {
        n,
        points,
        holds,
        fraction: holds as f64 / points.max(1) as f64,
        worst_point: worst.0,
        worst_margin: worst.1,
    }
}

/// Whether `-s - shift I` is positive definite (`s` symmetric, `d x d`, row-major), by a
/// Cholesky factorisation: `lambda_max(s) < -shift`.
fn definite(s: &[f64], d: usize, shift: f64) -> bool {
    let mut a: Vec<f64> = s.iter().map(|v| -v).collect();
    for k in 0..d {
        a[k * d + k] -= shift;
    }
    for c in 0..d {
        let mut diag = a[c * d + c];
        for k in 0..c {
            diag -= a[c * d + k] * a[c * d + k];
        }
        if diag.is_nan() || diag <= 0.0 {
            return false;
        }
        let l = diag.sqrt();
        a[c * d + c] = l;
        for r in c + 1..d {
            let mut v = a[r * d + c];
            for k in 0..c {
                v -= a[r * d + k] * a[c * d + k];
            }
            a[r * d + c] = v / l;
        }
    }
    true
}

/// [`grid_check`] with the manipulator's own `J(eta)` and the spec's model-error vertices,
/// on the spec's rule base and workspace.
pub fn true_jacobian(
    spec: &crate::spec::Spec,
    problem: &Problem,
    x: &Mat3,
    f: &[Mat3],
    g: &[Mat3],
    n: usize,
) -> GridReport {
    grid_check(
        problem,
        &|eta| spec.manipulator.jacobian(eta),
        &spec.synthesis.model_error_vertices,
        &spec.model.rules,
        &spec.workspace,
        x,
        f,
        g,
        n,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_test_agrees_with_the_eigenvalues() {
        // Symmetric matrices with known spread: s = Q diag Q^T built from a few rotations.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for d in [2, 4, 7] {
            for _ in 0..200 {
                let mut s = vec![0.0; d * d];
                for r in 0..d {
                    for c in 0..=r {
                        let v = next();
                        s[r * d + c] = v;
                        s[c * d + r] = v;
                    }
                }
                let lmax = *eigenvalues(&s, d).last().unwrap();
                for shift in [-1.0, -0.3, 0.0, 0.2, 0.7] {
                    if (lmax + shift).abs() > 1e-9 {
                        assert_eq!(
                            definite(&s, d, shift),
                            lmax < -shift,
                            "d {d}, lmax {lmax}, shift {shift}"
                        );
                    }
                }
            }
        }
    }
}
