//! The conditions of a certificate with the mode, and their check by eigenvalues,
//! independent of the solver (docs/dynamics.md, "A certificate with the mode").
//!
//! With `V = x' X^-1 x` on the loop's state `x = [p; q; w; z]` (eq. D5) and the plant's
//! rules weighed as the controller's (the premises at the tip: the assumption of
//! docs/dynamics.md), the double sum `sum_ij w_i w_j Xi_ij` over `r` rules is relaxed as
//! Tuan et al. do (IEEE TFS 9(2), 2001, Theorem 2.2; less conservative than Theorem 1's
//! pairwise sums, which imply it): `Xi_ii < 0` for every rule and
//! `2/(r - 1) Xi_ii + Xi_ij + Xi_ji < 0` for every ordered pair `i != j`. Scaled to the form
//! below, `S = 2 A_ii` for a rule and `S = 2 (c A_ii + A_ij + A_ji) / (c + 2)`, `c = 2/(r - 1)`,
//! for a pair (`A_ij` the loop of plant `B_i` and gains `j`), and `S = 2 A` at every robust
//! point (the manipulator's `J(eta) + D_k` with the gains blended there). At every corner of
//! the mode's range (continuous control), Theorem 1's condition with the decay rate, the
//! reference input entering the `p` and `q` rows:
//!
//! ```text
//! -[[S X + X S' + 2 I + 4 alpha X, 2 B_in], [2 B_in', -2 sigma2^2 I]] >= eps2 I   (eq. D7)
//! ```
//!
//! and at a sample rate, at every pair, point and sample of the range, the discrete
//! Lyapunov condition of the tick's exact model (`S = A_d,ij + A_d,ji`, eq. D6):
//!
//! ```text
//! [[2 X, S X], [X S', 2 X]] >= eps2 I                                             (eq. D8)
//! ```
//!
//! and `X >= eps1 I`. One `X` for all of them: one witness behind every claim.

use super::{Gain, ModeRange, continuous, discrete, input, order};
use crate::dense::{Dense, Square};
use crate::dynamics::Mode;
use crate::mat3::Mat3;
use crate::text::Num;

/// What a certificate with the mode is stated for: plain data, no spec.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalProblem {
    /// The fuzzy model's local models `B_i`, one per rule.
    pub rules: Vec<Mat3>,
    /// Robust points: a name, the plant `J(eta) + D_k` and the gains blended at `eta`.
    pub points: Vec<(String, Mat3, Gain)>,
    /// The controller's gains, one per rule.
    pub gains: Vec<Gain>,
    /// `B_r` (3 rows of `m`).
    pub b_r: [Vec<f64>; 3],
    /// The feedforward `L_j` (3 x m), one per rule; empty for none (docs/synthesis.md,
    /// "Feedforward"): the commanded pose's error is then driven by `B_r - B L`.
    pub feedforward: Vec<Dense>,
    /// The feedforward blended at each robust point (empty for none).
    pub point_feedforward: Vec<Dense>,
    /// `sigma2`.
    pub sigma2: f64,
    /// The decay rate `alpha` (1/s).
    pub decay: f64,
    /// `X >= eps1 I`.
    pub eps1: f64,
    /// The margin of every condition.
    pub eps2: f64,
    /// The control period `T` (s) of the sampled condition; `None`: continuous only.
    pub period: Option<f64>,
    /// The mode's range.
    pub range: ModeRange,
    /// Samples per axis of the range for the sampled condition.
    pub samples: usize,
}

/// Where one condition is imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Eq. (D7) at a loop and a corner of the range.
    Continuous {
        /// Which loop.
        at: Site,
        /// Index into [`ModeRange::vertices`].
        corner: usize,
    },
    /// Eq. (D8) at a loop and a sample of the range.
    Sampled {
        /// Which loop.
        at: Site,
        /// Index into [`ModalProblem::modes_sampled`].
        sample: usize,
    },
}

/// The loop a condition is stated for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Site {
    /// The fuzzy model's rule `i` (`i == j`) or ordered pair `(i, j)`, `i != j`, from 0: the
    /// condition on `Xi_ii`, or on `2/(r - 1) Xi_ii + Xi_ij + Xi_ji`.
    Pair(usize, usize),
    /// Index into [`ModalProblem::points`].
    Point(usize),
}

impl ModalProblem {
    /// Whether the controller has integral action.
    pub fn integral(&self) -> bool {
        self.gains.first().is_some_and(|g| g.k.is_some())
    }

    /// The loop's order: 9, or 12 with integral action.
    pub fn order(&self) -> usize {
        order(self.integral())
    }

    /// The samples of the range the sampled condition is imposed at.
    pub fn modes_sampled(&self) -> Vec<Mode> {
        if self.period.is_some() {
            self.range.samples(self.samples)
        } else {
            Vec::new()
        }
    }

    /// The loops: every rule pair, then every robust point.
    pub fn sites(&self) -> Vec<Site> {
        let p = self.rules.len();
        let pairs = (0..p).flat_map(|i| (0..p).map(move |j| Site::Pair(i, j)));
        pairs
            .chain((0..self.points.len()).map(Site::Point))
            .collect()
    }

    /// How many conditions of each kind: `(continuous, sampled)`.
    pub fn counts(&self) -> (usize, usize) {
        let loops = self.sites().len();
        (4 * loops, self.modes_sampled().len() * loops)
    }

    /// Tuan's weights of a site's loops `(own, ij, ji)`: `S = own A_ii + ij A_ij + ji A_ji`
    /// (`(1, 0, 0)` doubled for a rule), summing to 2 (see the module docs).
    fn weights(&self, site: Site) -> (f64, f64, f64) {
        match site {
            Site::Pair(i, j) if i != j => {
                let c = 2.0 / (self.rules.len() as f64 - 1.0);
                (2.0 * c / (c + 2.0), 2.0 / (c + 2.0), 2.0 / (c + 2.0))
            }
            _ => (2.0, 0.0, 0.0),
        }
    }

    /// `S` of a site (see [`ModalProblem::weights`]); `2 A` for a point, by `make` (the
    /// continuous loop or one tick's).
    fn sum(&self, site: Site, make: impl Fn(&Mat3, &Gain) -> Square) -> Square {
        let terms: Vec<(f64, Square)> = match site {
            Site::Pair(i, j) => {
                let (own, ij, ji) = self.weights(site);
                let mut t = vec![(own, make(&self.rules[i], &self.gains[i]))];
                if i != j {
                    t.push((ij, make(&self.rules[i], &self.gains[j])));
                    t.push((ji, make(&self.rules[j], &self.gains[i])));
                }
                t
            }
            Site::Point(k) => {
                let (_, b, g) = &self.points[k];
                vec![(2.0, make(b, g))]
            }
        };
        let mut s = Square::zeros(terms[0].1.n);
        for (w, a) in &terms {
            s.v.iter_mut().zip(&a.v).for_each(|(x, y)| *x += w * y);
        }
        s
    }

    /// Every condition with its matrix `S` (continuous, or one tick's).
    pub fn loops(&self) -> Vec<(Condition, Square)> {
        let corners = self.range.vertices();
        let samples = self.modes_sampled();
        let mut out = Vec::new();
        for at in self.sites() {
            for (corner, mode) in corners.iter().enumerate() {
                let c = Condition::Continuous { at, corner };
                out.push((c, self.sum(at, |b, g| continuous(b, g, mode))));
            }
            let Some(t) = self.period else { continue };
            for (sample, mode) in samples.iter().enumerate() {
                let c = Condition::Sampled { at, sample };
                out.push((c, self.sum(at, |b, g| discrete(b, g, mode, t))));
            }
        }
        out
    }

    /// The reference input's matrix `B_in` (`order x m`) without feedforward.
    pub fn input(&self) -> Vec<f64> {
        input(&self.b_r, self.integral())
    }

    /// The reference input's matrix at a site: `-B_r` in the `q` rows, and in the `p` rows
    /// `-D` with the feedforward's channel `D = B_r - sum (w / 2) B L` over the site's loops
    /// with Tuan's weights `w` ([`ModalProblem::weights`]: `B_i L_i` for a rule) and
    /// `B_r - B L(eta)` at a point (eq. FF2), `-B_r` without feedforward.
    pub fn input_at(&self, site: Site) -> Vec<f64> {
        let mut out = self.input();
        let m = self.b_r[0].len();
        let fed: Vec<(&Mat3, &Dense, f64)> = match site {
            _ if self.feedforward.is_empty() => Vec::new(),
            Site::Pair(i, j) => {
                let (own, ij, ji) = self.weights(site);
                let mut t = vec![(&self.rules[i], &self.feedforward[i], own / 2.0)];
                if i != j {
                    t.push((&self.rules[i], &self.feedforward[j], ij / 2.0));
                    t.push((&self.rules[j], &self.feedforward[i], ji / 2.0));
                }
                t
            }
            Site::Point(k) => vec![(&self.points[k].1, &self.point_feedforward[k], 1.0)],
        };
        for (b, l, w) in fed {
            for (r, row) in b.iter().enumerate() {
                for c in 0..m {
                    let bl: f64 = (0..3).map(|q| row[q] * l.at(q, c)).sum();
                    out[r * m + c] += w * bl;
                }
            }
        }
        out
    }

    /// A condition in words: `continuous, rules (1, 3), 6 Hz at damping ratio 0.2`.
    pub fn describe(&self, c: &Condition) -> String {
        let (at, mode, kind) = match *c {
            Condition::Continuous { at, corner } => {
                (at, self.range.vertices()[corner], "continuous")
            }
            Condition::Sampled { at, sample } => (at, self.modes_sampled()[sample], "sampled"),
        };
        let site = match at {
            Site::Pair(i, j) => format!("rules ({}, {})", i + 1, j + 1),
            Site::Point(k) => self.points[k].0.clone(),
        };
        format!(
            "{kind}, {site}, {} Hz at damping ratio {}",
            Num(mode.frequency_hz),
            Num(mode.damping_ratio)
        )
    }
}

/// The symmetric matrix of eq. (D7) (without its margin) at `X` for a site's `S`:
/// `-[[S X + X S' + 2 I + 4 alpha X, 2 B_in], [2 B_in', -2 sigma2^2 I]]`, size `n + m`,
/// with the site's input ([`ModalProblem::input_at`]).
pub fn continuous_matrix(
    problem: &ModalProblem,
    site: Site,
    a: &Square,
    x: &Square,
) -> (Vec<f64>, usize) {
    let n = a.n;
    let b_in = problem.input_at(site);
    let m = b_in.len() / n.max(1);
    let d = n + m;
    let ax = a.mul(x);
    let mut s = vec![0.0; d * d];
    for r in 0..n {
        for c in 0..n {
            let eye = if r == c { 2.0 } else { 0.0 };
            s[r * d + c] = -(ax.at(r, c) + ax.at(c, r) + eye + 4.0 * problem.decay * x.at(r, c));
        }
        for k in 0..m {
            s[r * d + n + k] = -2.0 * b_in[r * m + k];
            s[(n + k) * d + r] = -2.0 * b_in[r * m + k];
        }
    }
    for k in 0..m {
        s[(n + k) * d + n + k] = 2.0 * problem.sigma2 * problem.sigma2;
    }
    (s, d)
}

/// The symmetric matrix of eq. (D8) at `X` for a pair's one-tick `S`:
/// `[[2 X, S X], [X S', 2 X]]`, size `2n`.
pub fn sampled_matrix(a: &Square, x: &Square) -> (Vec<f64>, usize) {
    let n = a.n;
    let d = 2 * n;
    let ax = a.mul(x);
    let mut s = vec![0.0; d * d];
    for r in 0..n {
        for c in 0..n {
            s[r * d + c] = 2.0 * x.at(r, c);
            s[(n + r) * d + n + c] = 2.0 * x.at(r, c);
            s[r * d + n + c] = ax.at(r, c);
            s[(n + c) * d + r] = ax.at(r, c);
        }
    }
    (s, d)
}

/// The outcome of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalCertificate {
    /// Every condition holds (within the tolerance).
    pub certified: bool,
    /// The smallest slack, `lambda_min` of a condition's matrix less its margin.
    pub margin: f64,
    /// Where it is smallest, in words.
    pub worst: String,
    /// `lambda_min(X)`.
    pub lambda_min_x: f64,
    /// Conditions checked: `(continuous, sampled)`.
    pub counts: (usize, usize),
}

/// Relative tolerance of every eigenvalue test (the scale of the matrix times this).
pub const TOLERANCE: f64 = 1e-9;

fn lambda_min(s: &[f64], d: usize) -> f64 {
    linalg::eigh::eigenvalues(s, d)
        .and_then(|e| e.first().copied())
        .unwrap_or(f64::NAN)
}

/// Every condition's slack `lambda_min - eps2` by dense eigenvalues, with its matrix's scale
/// (largest entry, at least 1).
fn slacks(problem: &ModalProblem, x: &Square) -> Vec<(Condition, f64, f64)> {
    problem
        .loops()
        .into_iter()
        .map(|(cond, a)| {
            let (s, d) = match cond {
                Condition::Continuous { at, .. } => continuous_matrix(problem, at, &a, x),
                Condition::Sampled { .. } => sampled_matrix(&a, x),
            };
            let scale = s.iter().fold(1.0f64, |acc, v| acc.max(v.abs()));
            (cond, lambda_min(&s, d) - problem.eps2, scale)
        })
        .collect()
}

/// Every condition's margin `lambda_min - eps2` for `x` (dense eigenvalues, independent of
/// the solver and of the prover's reductions; NaN for a matrix that is not symmetric).
pub fn margins(problem: &ModalProblem, x: &Square) -> Vec<(Condition, f64)> {
    slacks(problem, x)
        .into_iter()
        .map(|(c, m, _)| (c, m))
        .collect()
}

/// Checks `X` against every condition of `problem` by dense eigenvalues (`linalg::eigh`),
/// rebuilding each matrix from the gains and the plant: no solver involved.
pub fn check(problem: &ModalProblem, x: &Square) -> ModalCertificate {
    let n = problem.order();
    let symmetric = x.n == n
        && (0..n).all(|r| (0..n).all(|c| x.at(r, c) == x.at(c, r)))
        && x.v.iter().all(|v| v.is_finite());
    let lambda_min_x = if symmetric {
        lambda_min(&x.v, n)
    } else {
        f64::NAN
    };
    let scale_x = x.v.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let mut ok = lambda_min_x - problem.eps1 >= -TOLERANCE * scale_x;
    let mut best = (lambda_min_x - problem.eps1, "X >= eps1 I".to_string());
    if symmetric {
        for (cond, slack, scale) in slacks(problem, x) {
            ok &= slack >= -TOLERANCE * scale;
            if slack.is_nan() || slack < best.0 {
                best = (slack, problem.describe(&cond));
            }
        }
    }
    ModalCertificate {
        certified: ok && best.0.is_finite(),
        margin: best.0,
        worst: best.1,
        lambda_min_x,
        counts: problem.counts(),
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // the double sum reads as the math does
mod tests {
    use super::lambda_min;

    fn lambda_max(m: &[f64], n: usize) -> f64 {
        -lambda_min(&m.iter().map(|v| -v).collect::<Vec<_>>(), n)
    }

    /// Tuan's relaxation (the module docs) on random symmetric 3 x 3 matrices made to meet
    /// it with almost no slack: the double sum `sum_ij h_i h_j Q_ij` is negative definite at
    /// 20,000 weight vectors of the simplex (vertices, edges and the interior), for 2, 3 and
    /// 6 rules. Evidence for the implementation's reading of the theorem, not its proof.
    #[test]
    fn tuans_conditions_make_the_double_sum_negative() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let sym = |next: &mut dyn FnMut() -> f64| {
            let mut m = [0.0; 9];
            for r in 0..3 {
                for c in r..3 {
                    let v = 2.0 * next() - 1.0;
                    (m[r * 3 + c], m[c * 3 + r]) = (v, v);
                }
            }
            m
        };
        for r in [2usize, 3, 6] {
            let c = 2.0 / (r as f64 - 1.0);
            let mut q: Vec<Vec<[f64; 9]>> = (0..r)
                .map(|_| (0..r).map(|_| sym(&mut next)).collect())
                .collect();
            // Q_ii = R_i - kappa_i I with the smallest kappa_i that meets every condition.
            for i in 0..r {
                let mut need = lambda_max(&q[i][i], 3);
                for j in (0..r).filter(|&j| j != i) {
                    let m: Vec<f64> = (0..9)
                        .map(|k| c * q[i][i][k] + q[i][j][k] + q[j][i][k])
                        .collect();
                    need = need.max(lambda_max(&m, 3) / c);
                }
                for d in [0, 4, 8] {
                    q[i][i][d] -= need + 1e-9;
                }
            }
            let mut worst = f64::NEG_INFINITY;
            for trial in 0..20_000 {
                let mut h: Vec<f64> = (0..r).map(|_| next()).collect();
                // Some on the vertices and edges of the simplex.
                match trial % 4 {
                    0 => h
                        .iter_mut()
                        .enumerate()
                        .for_each(|(k, v)| *v = f64::from(u8::from(k == trial % r))),
                    1 => h
                        .iter_mut()
                        .enumerate()
                        .for_each(|(k, v)| *v *= f64::from(u8::from(k < 2))),
                    _ => {}
                }
                let total: f64 = h.iter().sum();
                let mut s = [0.0; 9];
                for i in 0..r {
                    for j in 0..r {
                        for k in 0..9 {
                            s[k] += h[i] * h[j] / (total * total) * q[i][j][k];
                        }
                    }
                }
                worst = worst.max(lambda_max(&s, 3));
            }
            assert!(worst < 0.0, "{r} rules: lambda_max {worst}");
        }
    }
}
