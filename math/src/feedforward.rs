//! The feedforward of the reference input, `L_j` (docs/synthesis.md, "Feedforward").
//!
//! The law `u' = sum_j w_j(eta) (F_j e + G_j eta_r + L_j r)` drives the error through
//! `e' = J(eta) F(eta) e - (B_r - J(eta) L(eta)) r` (eq. FF1, `L(eta) = sum_j w_j L_j`): the
//! ramp's lag is the feedback's answer to `B_r - J L`, which the feedforward makes small
//! where the task goes. `L_j` enters Theorem 1's conditions linearly (the `r` column of
//! every pair, eq. FF2); arcsynth fixes it before the solve, by least squares along the
//! spec's own reference (eq. FF3):
//!
//! ```text
//! min_L  (1/K) sum_k |J(eta_r(t_k)) L(eta_r(t_k)) r(t_k) - B_r r(t_k)|^2
//!          + (rho/p) sum_j |B_j L_j - B_r|_F^2
//! ```
//!
//! over samples `t_k` of the reference inside the workspace. The second term, small
//! (`rho = 1e-3`), ties every rule the path does not weight to its own local model's exact
//! feedforward `B_j^-1 B_r` and makes the normal equations positive definite. Then every
//! condition (Theorem 1, the robust points, the invariance, the tendon rows) is imposed and
//! checked with this `L`.

use crate::dense::{Dense, cholesky_n};
use crate::kinematics::{Manipulator, Workspace};
use crate::lmi::N;
use crate::mat3::{self, Mat3, Vec3};
use crate::membership::RuleBase;

/// The regularisation weight `rho` of eq. FF3.
pub const RHO: f64 = 1e-3;

/// Samples of the reference eq. FF3 sums over, at most (the step grows to keep within it).
pub const MAX_SAMPLES: usize = 2000;

/// The sampling step (s) of the reference, when the task is short enough.
pub const STEP: f64 = 0.05;

/// How long a reference whose last segment still moves is followed after that segment
/// starts (s).
pub const TAIL: f64 = 100.0;

/// The most unknowns (`3 m p` entries of the `L_j`) a fit may have: the normal equations
/// are dense in them.
pub const MAX_UNKNOWNS: usize = 216;

/// The task the feedforward is fitted to: the reference model and its schedule.
#[derive(Debug, Clone, Copy)]
pub struct Task<'a> {
    /// `A_r`.
    pub a_r: &'a Mat3,
    /// `B_r` (3 rows of `m`).
    pub b_r: &'a [Vec<f64>; 3],
    /// `eta_r(0)`.
    pub initial: Vec3,
    /// `(from, r)` segments.
    pub schedule: &'a [(f64, Vec<f64>)],
}

impl Task<'_> {
    fn inputs(&self) -> usize {
        self.b_r[0].len()
    }

    fn r_at(&self, t: f64) -> &[f64] {
        let k = self
            .schedule
            .partition_point(|(from, _)| *from <= t)
            .saturating_sub(1);
        self.schedule.get(k).map_or(&[], |s| &s.1)
    }

    fn rate(&self, t: f64, eta: &Vec3) -> Vec3 {
        let a = mat3::mul_vec(self.a_r, eta);
        let r = self.r_at(t);
        [0, 1, 2].map(|i| a[i] + self.b_r[i].iter().zip(r).map(|(b, v)| b * v).sum::<f64>())
    }

    /// `(eta_r(t_k), r(t_k))` at the sample times (RK4 within each step; the schedule's
    /// switching times fall on steps only when they are multiples of the step, which the
    /// fit does not need).
    pub fn samples(&self) -> Vec<(Vec3, Vec<f64>)> {
        let Some((last_from, last_r)) = self.schedule.last() else {
            return Vec::new();
        };
        let at_rest = last_r.iter().all(|v| *v == 0.0);
        let end = if at_rest {
            *last_from
        } else {
            last_from + TAIL
        };
        let h = STEP.max(end / MAX_SAMPLES as f64);
        let steps = (end / h).ceil().clamp(0.0, MAX_SAMPLES as f64) as usize;
        let mut eta = self.initial;
        let mut out = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let t = k as f64 * h;
            out.push((eta, self.r_at(t).to_vec()));
            let k1 = self.rate(t, &eta);
            let k2 = self.rate(t + h / 2.0, &step(&eta, h / 2.0, &k1));
            let k3 = self.rate(t + h / 2.0, &step(&eta, h / 2.0, &k2));
            let k4 = self.rate(t + h, &step(&eta, h, &k3));
            eta = [0, 1, 2].map(|i| eta[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        out
    }
}

/// `a + s b`.
fn step(a: &Vec3, s: f64, b: &Vec3) -> Vec3 {
    [0, 1, 2].map(|i| a[i] + s * b[i])
}

/// Why no feedforward can be fitted.
#[derive(Debug, Clone, PartialEq)]
pub enum FitError {
    /// More unknowns than [`MAX_UNKNOWNS`].
    TooLarge(usize),
    /// The normal equations were not positive definite (a local model singular).
    Singular,
}

/// The `L_j` of eq. FF3 for the rules `rules` with local models `b` on `manipulator`,
/// fitted along `task` where it lies in `workspace`.
#[allow(clippy::needless_range_loop)] // the equations' indices, as eq. FF3 reads
pub fn fit(
    rules: &RuleBase,
    b: &[Mat3],
    manipulator: &Manipulator,
    workspace: &Workspace,
    task: &Task<'_>,
) -> Result<Vec<Dense>, FitError> {
    let (p, m) = (b.len(), task.inputs());
    let unknowns = N * m * p;
    if unknowns > MAX_UNKNOWNS || m == 0 {
        return Err(FitError::TooLarge(unknowns));
    }
    let idx = |j: usize, r: usize, c: usize| (j * N + r) * m + c;
    let mut h = vec![vec![0.0; unknowns]; unknowns];
    let mut g = vec![0.0; unknowns];
    let mut add_row = |row: &[(usize, f64)], target: f64, weight: f64| {
        for &(a, va) in row {
            g[a] += weight * va * target;
            for &(c, vc) in row {
                h[a][c] += weight * va * vc;
            }
        }
    };
    let samples: Vec<(Vec3, Vec<f64>, Mat3)> = task
        .samples()
        .into_iter()
        .filter(|(eta, r)| workspace.contains(eta) && r.iter().any(|v| *v != 0.0))
        .filter_map(|(eta, r)| manipulator.jacobian(&eta).map(|j| (eta, r, j)))
        .collect();
    let path_weight = 1.0 / samples.len().max(1) as f64;
    let mut w = vec![0.0; p];
    for (eta, r, jac) in &samples {
        rules.weights_into(eta, &mut w);
        for i in 0..N {
            // res_i = sum_{j,r,c} w_j J_ir r_c L_j[r][c] - (B_r r)_i
            let mut row = Vec::with_capacity(unknowns);
            for (j, wj) in w.iter().enumerate() {
                for (rr, jr) in jac[i].iter().enumerate() {
                    for (c, rc) in r.iter().enumerate() {
                        row.push((idx(j, rr, c), wj * jr * rc));
                    }
                }
            }
            let target: f64 = task.b_r[i].iter().zip(r).map(|(bv, rv)| bv * rv).sum();
            add_row(&row, target, path_weight);
        }
    }
    let reg = RHO / p.max(1) as f64;
    for (j, bj) in b.iter().enumerate() {
        for c in 0..m {
            for i in 0..N {
                let row: Vec<(usize, f64)> = (0..N).map(|rr| (idx(j, rr, c), bj[i][rr])).collect();
                add_row(&row, task.b_r[i][c], reg);
            }
        }
    }
    let x = solve_spd(&h, &g).ok_or(FitError::Singular)?;
    Ok((0..p)
        .map(|j| Dense::from_fn(N, m, |r, c| x[idx(j, r, c)]))
        .collect())
}

/// `H x = g` for a symmetric positive definite `H`, by Cholesky; `None` if it is not.
#[allow(clippy::needless_range_loop)] // forward and back substitution
fn solve_spd(h: &[Vec<f64>], g: &[f64]) -> Option<Vec<f64>> {
    let l = cholesky_n(h)?;
    let n = g.len();
    let mut y = vec![0.0; n];
    for i in 0..n {
        y[i] = (g[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (y[i] - (i + 1..n).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The relative mismatch `|J(eta) L(eta) r - B_r r| / |B_r r|` of a feedforward at `eta`
/// for the input `r` (0 where `B_r r = 0`): what the feedback is left to answer.
pub fn mismatch(
    rules: &RuleBase,
    l: &[Dense],
    jacobian: &Mat3,
    eta: &Vec3,
    b_r: &[Vec<f64>; 3],
    r: &[f64],
) -> f64 {
    let w = rules.weights(eta);
    let lr: Vec3 = [0, 1, 2].map(|k| {
        w.iter()
            .zip(l)
            .map(|(wj, lj)| wj * (0..lj.cols()).map(|c| lj.at(k, c) * r[c]).sum::<f64>())
            .sum()
    });
    let jl = mat3::mul_vec(jacobian, &lr);
    let br: Vec3 = [0, 1, 2].map(|i| b_r[i].iter().zip(r).map(|(b, v)| b * v).sum());
    let norm = |v: &Vec3| v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let d = [0, 1, 2].map(|i| jl[i] - br[i]);
    if norm(&br) == 0.0 {
        0.0
    } else {
        norm(&d) / norm(&br)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn an_unweighted_fit_is_each_rules_exact_feedforward() {
        // A reference at rest: only the regulariser speaks, and it is zero at B_j^-1 B_r.
        let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
        let one = |v: f64| crate::membership::Partition::from_breaks(vec![v], &[], &[]);
        let rules = RuleBase {
            vars: [one(0.04), one(0.0), one(0.09)],
        };
        let b = vec![m.jacobian(&[0.04, 0.0, 0.09]).unwrap()];
        let b_r = [vec![0.001], vec![-0.002], vec![0.0015]];
        let ws = Workspace {
            x: [0.015, 0.075],
            y: [-0.075, 0.075],
            z: [0.015, 0.15],
        };
        let task = Task {
            a_r: &mat3::ZERO,
            b_r: &b_r,
            initial: [0.04, 0.0, 0.09],
            schedule: &[(0.0, vec![0.0])],
        };
        let l = fit(&rules, &b, &m, &ws, &task).unwrap();
        let exact = mat3::mul_vec(&mat3::inverse(&b[0]).unwrap(), &[0.001, -0.002, 0.0015]);
        for k in 0..3 {
            assert!((l[0].at(k, 0) - exact[k]).abs() < 1e-12 * exact[k].abs().max(1e-3));
        }
    }
}
