//! Independent check of a design, not through the solver: rebuild every condition of the
//! synthesis (Theorem 1's `Xi_ij + Xi_ji` of docs/lmi.md, and whatever the spec adds) densely
//! from `X`, `F_j`, `G_j` (with `M_j = F_j X`, `N_j = G_j X`, the gains as they will be
//! written), and decide it with `linalg`'s eigenvalues (cyclic Jacobi, a fixed operation order). With integral action ([`Loop`]) the
//! same conditions for the augmented loop: `X` 6 x 6, `M_j = [F_j K_j] X`, `N_j = G_j X_e`
//! (docs/synthesis.md, "Integral action").
//!
//! Certified when every condition holds, each within [`TOLERANCE`] times the size of the
//! matrix's entries (the rounding of a dense eigensolver; the solver itself works with
//! margins a little tighter than the spec's, so that its residuals cannot take them away):
//!
//! - `lambda_min(X) >= eps1` (with an envelope, `>= ENVELOPE_SCALE`, so that its ellipsoid
//!   holds the ball of initial errors);
//! - `lambda_max(Xi_ij + Xi_ji) <= -eps2` for every `i <= j`, with the decay term `4 alpha X`;
//! - the sampled-data, robust-point, envelope and tendon-speed conditions of the spec;
//! - with a norm-bound model error `||dJ|| <= delta`, each model condition for every such
//!   `dJ`: by Petersen's lemma, exactly when `max_lambda lambda_min(C - lambda delta^2 E'E -
//!   Q'Q / lambda) >= 0`, found here by a golden-section search over `lambda` (the function
//!   is concave in `lambda`), not from the solver's multipliers.

use serde::Serialize;

use crate::dense::Dense;
use crate::lmi::Problem;
use crate::mat3::Mat3;

/// Relative tolerance of the eigenvalue checks.
pub const TOLERANCE: f64 = 1e-9;

/// Which condition is tightest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Worst {
    /// `X >= eps1 I` (with an envelope, `X >= ENVELOPE_SCALE I`).
    X,
    /// `Xi_ij + Xi_ji <= -eps2 I` for rules `i <= j` (numbered from 1).
    Pair(usize, usize),
    /// The sampled-data condition `Phi_ij + Phi_ji >= eps2 I` for rules `i <= j`.
    Sampled(usize, usize),
    /// The robust condition at robust point `k` (numbered from 1) at `eta`.
    Robust(usize, [f64; 3]),
    /// The sampled-data condition at robust point `k` (numbered from 1) at `eta`.
    RobustSampled(usize, [f64; 3]),
    /// The bandwidth bound for rules `i <= j`.
    Bandwidth(usize, usize),
    /// The bandwidth bound at robust point `k` (numbered from 1) at `eta`.
    RobustBandwidth(usize, [f64; 3]),
    /// The speed limit of tendon `k` under rule `j` (both numbered from 1).
    Tendon(usize, usize),
    /// The invariance of the ellipsoid `E` under the reference input.
    Invariance,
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
            Worst::RobustSampled(k, eta) => write!(
                f,
                "the sampled-data condition at robust point {k} at [{:.4}, {:.4}, {:.4}]",
                eta[0], eta[1], eta[2]
            ),
            Worst::Bandwidth(i, j) => write!(f, "the bandwidth bound of rules ({i}, {j})"),
            Worst::RobustBandwidth(k, eta) => write!(
                f,
                "the bandwidth bound at robust point {k} at [{:.4}, {:.4}, {:.4}]",
                eta[0], eta[1], eta[2]
            ),
            Worst::Tendon(j, k) => write!(f, "the speed limit of tendon {k} under rule {j}"),
            Worst::Invariance => write!(f, "the invariance of the ellipsoid"),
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
    /// The decay rate `alpha` the conditions were checked with.
    pub decay_rate: f64,
    /// With an envelope, `gamma = max_j (sqrt(s lambda_max(F_j X F_j')) + sqrt(s_r
    /// lambda_max(G_j X G_j')))`: the largest tendon-speed vector (2-norm) any rule asks for
    /// with the error in `E` (and `eta_r` in the workspace); `||F_j||_2 <= gamma / r0`.
    pub gain_bound: Option<f64>,
    /// With an envelope, per tendon `max_j (sqrt(s (F_j X F_j')_kk) + sqrt(s_r (G_j X
    /// G_j')_kk))` (with a tendon map `R`, of `R F_j` and `R G_j`): the largest speed
    /// `|u'_k|` asked for there.
    pub tendon_bound: Option<Vec<f64>>,
    /// With an envelope, whether the invariance of `E` is proved (`A_r = 0`, by the decay
    /// rate) or assumed (`A_r != 0`).
    pub envelope_invariant: Option<bool>,
}

/// The eigenvalues of the symmetric `d x d` matrix `m`, ascending (`linalg::eigh`); NaN
/// where the eigensolver fails.
fn eigenvalues(m: &[f64], d: usize) -> Vec<f64> {
    linalg::eigh::eigenvalues(m, d).unwrap_or_else(|| vec![f64::NAN; d])
}

fn lambda_min(m: &[f64], d: usize) -> f64 {
    eigenvalues(m, d).first().copied().unwrap_or(f64::NAN)
}

fn scale(m: &[f64]) -> f64 {
    m.iter().fold(1.0f64, |a, v| a.max(v.abs()))
}

/// `max over lambda > 0 of lambda_min(C - lambda delta^2 E'E - Q'Q / lambda)` with
/// `E = [I_t 0]` (`C` `d x d`, `Q` of one row per output of the law and `d` columns,
/// row-major; `t` the error's rows): non-negative exactly when `C + He(E' dJ Q) >= 0` for
/// every `dJ` (`t` x outputs) with `||dJ||_2 <= delta` (Petersen's lemma). The function of
/// `lambda` is concave, so a golden-section search over `ln lambda` finds its maximum.
pub fn worst_case_slack(c: &[f64], d: usize, (q, task): (&[f64], usize), delta: f64) -> f64 {
    if delta == 0.0 {
        return lambda_min(c, d);
    }
    let rows = q.len() / d.max(1);
    let at = |t: f64| {
        let lam = t.exp();
        let mut s = c.to_vec();
        for r in 0..d {
            for col in 0..d {
                let qq: f64 = (0..rows).map(|k| q[k * d + r] * q[k * d + col]).sum();
                s[r * d + col] -= qq / lam;
            }
        }
        for k in 0..task.min(d) {
            s[k * d + k] -= lam * delta * delta;
        }
        lambda_min(&s, d)
    };
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (-60.0f64, 60.0f64);
    let (mut x1, mut x2) = (b - phi * (b - a), a + phi * (b - a));
    let (mut f1, mut f2) = (at(x1), at(x2));
    for _ in 0..100 {
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + phi * (b - a);
            f2 = at(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - phi * (b - a);
            f1 = at(x1);
        }
    }
    f1.max(f2)
}

/// A design as the checks read it: `X` (`n x n`), the state feedback `[F_j K_j]` (`t x n`,
/// `F_j` alone without integral action) and the feedforward `G_j` (`t x t`), one per rule,
/// in the law's `t` rates (a tendon map turns them into tendon speeds).
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// `X`.
    pub x: Dense,
    /// `[F_j K_j]`.
    pub fbar: Vec<Dense>,
    /// `G_j`.
    pub g: Vec<Dense>,
}

impl Loop {
    /// The loop of one section's gains `F_j`, `K_j` (empty for a P design) and `G_j` with
    /// `X`.
    pub fn new(x: &Dense, f: &[Mat3], k: &[Mat3], g: &[Mat3]) -> Self {
        Loop {
            x: x.clone(),
            fbar: f
                .iter()
                .enumerate()
                .map(|(j, fj)| Dense::feedback(fj, k.get(j)))
                .collect(),
            g: g.iter().map(Dense::from_mat3).collect(),
        }
    }

    /// The loop of gains of any size: `F_j`, `K_j` (empty for a P design), `G_j`.
    pub fn of(x: &Dense, f: &[Dense], k: &[Dense], g: &[Dense]) -> Self {
        Loop {
            x: x.clone(),
            fbar: f
                .iter()
                .enumerate()
                .map(|(j, fj)| fj.hcat(k.get(j)))
                .collect(),
            g: g.to_vec(),
        }
    }

    /// The task size `t`: the columns of `G_j` (which multiplies `eta_r`).
    pub fn task(&self) -> usize {
        self.g.first().map_or(self.x.rows(), Dense::cols)
    }

    /// The law's outputs: the rows of the gains (`t` in the law's rates, or one per tendon).
    pub fn outputs(&self) -> usize {
        self.fbar.first().map_or(self.task(), Dense::rows)
    }

    /// The loop of a P design: `X` 3 x 3, gains `F_j`, `G_j`.
    pub fn p(x: &Mat3, f: &[Mat3], g: &[Mat3]) -> Self {
        Loop::new(&Dense::from_mat3(x), f, &[], g)
    }

    /// The state dimension `n`.
    pub fn dim(&self) -> usize {
        self.x.rows()
    }

    /// `X_e`, the error block of `X` (all of it without integral action).
    pub fn xe(&self) -> Dense {
        let t = self.task();
        self.x.block(0, 0, t, t)
    }

    /// The one-rule loop of the gains blended by `w`: `sum_j w_j [F_j K_j]`, `sum_j w_j G_j`.
    pub fn blended(&self, w: &[f64]) -> Loop {
        let (n, t, rows) = (self.dim(), self.task(), self.outputs());
        let blend = |ys: &[Dense], cols: usize| {
            let mut acc = Dense::zeros(rows, cols);
            for (wj, yj) in w.iter().zip(ys) {
                acc.accumulate(*wj, yj);
            }
            acc
        };
        Loop {
            x: self.x.clone(),
            fbar: vec![blend(&self.fbar, n)],
            g: vec![blend(&self.g, t)],
        }
    }

    /// `M_j = [F_j K_j] X` (outputs x `n`).
    fn m(&self, j: usize) -> Dense {
        self.fbar[j].mul(&self.x)
    }

    /// `N_j = G_j X_e` (outputs x `t`).
    fn n(&self, j: usize) -> Dense {
        self.g[j].mul(&self.xe())
    }

    /// `A_ij X + A_ji X` (`n x n`) for plants `b_i`, `b_j`: `B_i M_j + B_j M_i` in the `e`
    /// rows, and with the integrator `2 [I 0] X` (from `z' = e`) below.
    fn closed_pair(&self, bi: &Dense, bj: &Dense, i: usize, j: usize) -> Dense {
        let t = self.task();
        let top = bi.mul(&self.m(j)).add_scaled(1.0, &bj.mul(&self.m(i)));
        Dense::from_fn(self.dim(), self.dim(), |r, c| {
            if r < t {
                top.at(r, c)
            } else {
                2.0 * self.x.at(r - t, c)
            }
        })
    }
}

/// The spectral abscissa (largest real part of an eigenvalue, `linalg::hqr`) of each
/// rule's local loop `A_jj` with the plant `B_j`: `B_j F_j` for a P design, `[[B_j F_j,
/// B_j K_j], [I, 0]]` with integral action. Negative exactly when the local loop is
/// Hurwitz; NaN where the eigensolver fails.
pub fn local_loop_abscissa(problem: &Problem, lp: &Loop) -> Vec<f64> {
    let (n, t) = (lp.dim(), problem.task());
    (0..problem.rules())
        .map(|j| {
            let bf = problem.b[j].mul(&lp.fbar[j]);
            let a = Dense::from_fn(n, n, |r, c| match (r < t, c < t) {
                (true, _) => bf.at(r, c),
                (false, true) => f64::from(u8::from(r - t == c)),
                (false, false) => 0.0,
            });
            a.spectral_abscissa()
        })
        .collect()
}

/// `Xi_ij + Xi_ji` in full (size `n + t + m`; docs/lmi.md, and docs/synthesis.md for the
/// augmented loop) with the decay term `4 alpha X` in the state block; with feedforward the
/// `r` column is `B_i L_j + B_j L_i - 2 B_r` (docs/synthesis.md, eq. FF2).
pub fn xi_pair(problem: &Problem, lp: &Loop, i: usize, j: usize) -> (Vec<f64>, usize) {
    let (n, m, t) = (lp.dim(), problem.inputs(), problem.task());
    let d = n + t + m;
    let mut s = vec![0.0; d * d];
    let (bi, bj) = (&problem.b[i], &problem.b[j]);
    let ax = lp.closed_pair(bi, bj, i, j);
    // The reference input's column, B_i L_j + B_j L_i - 2 B_r (eq. FF2).
    let drive = problem.drive_pair(i, j);
    let c = bi
        .mul(&lp.n(j))
        .add_scaled(1.0, &bj.mul(&lp.n(i)))
        .add_scaled(-2.0, &problem.a_r.mul(&lp.xe()));
    let mut put = |r: usize, col: usize, v: f64| {
        s[r * d + col] = v;
        s[col * d + r] = v;
    };
    for r in 0..n {
        for k in 0..n {
            let eye = if r == k { 2.0 } else { 0.0 };
            put(
                r,
                k,
                ax.at(r, k) + ax.at(k, r) + eye + 4.0 * problem.decay * lp.x.at(r, k),
            );
        }
    }
    for r in 0..t {
        for k in 0..t {
            put(r, n + k, c.at(r, k));
        }
        for k in 0..m {
            put(r, n + t + k, -2.0 * drive.at(r, k));
        }
    }
    for k in 0..t {
        put(n + k, n + k, -2.0 * problem.sigma1 * problem.sigma1);
    }
    for k in 0..m {
        put(n + t + k, n + t + k, -2.0 * problem.sigma2 * problem.sigma2);
    }
    (s, d)
}

/// The `t x (n + t + m)` matrix `Q = [M_i + M_j, N_i + N_j, L_i + L_j]` through which a
/// model error enters [`xi_pair`]: `Xi_ij + Xi_ji` becomes `... + He(E' dJ Q)`.
pub fn xi_pair_coupling(problem: &Problem, lp: &Loop, i: usize, j: usize) -> Vec<f64> {
    let (n, m, t) = (lp.dim(), problem.inputs(), problem.task());
    let d = n + t + m;
    let sm = lp.m(i).add_scaled(1.0, &lp.m(j));
    let sn = lp.n(i).add_scaled(1.0, &lp.n(j));
    let sl = problem
        .feedforward_of(i)
        .add_scaled(1.0, &problem.feedforward_of(j));
    let mut q = vec![0.0; t * d];
    for r in 0..t {
        for c in 0..n {
            q[r * d + c] = sm.at(r, c);
        }
        for c in 0..t {
            q[r * d + n + c] = sn.at(r, c);
        }
        for c in 0..m {
            q[r * d + n + t + c] = sl.at(r, c);
        }
    }
    q
}

/// `Phi_ij + Phi_ji = [[2X, 2X + T (A_ij X + A_ji X)], [*, 2X]]` (size `2n`), the
/// discrete Lyapunov condition of the Euler-discretised loop with period `T`.
pub fn phi_pair(
    problem: &Problem,
    lp: &Loop,
    period: f64,
    i: usize,
    j: usize,
) -> (Vec<f64>, usize) {
    let n = lp.dim();
    let d = 2 * n;
    let mut s = vec![0.0; d * d];
    let ax = lp.closed_pair(&problem.b[i], &problem.b[j], i, j);
    for r in 0..n {
        for c in 0..n {
            let x = lp.x.at(r, c);
            s[r * d + c] = 2.0 * x;
            s[(n + r) * d + n + c] = 2.0 * x;
            let off = 2.0 * x + period * ax.at(r, c);
            s[r * d + n + c] = off;
            s[(n + c) * d + r] = off;
        }
    }
    (s, d)
}

/// The `t x 2n` matrix `Q = [0, T (M_i + M_j)]` through which a model error enters
/// [`phi_pair`]: `Phi_ij + Phi_ji` becomes `... + He(E' dJ Q)`.
pub fn phi_pair_coupling(lp: &Loop, period: f64, i: usize, j: usize) -> Vec<f64> {
    let (n, t) = (lp.dim(), lp.task());
    let d = 2 * n;
    let sm = lp.m(i).add_scaled(1.0, &lp.m(j));
    let mut q = vec![0.0; t * d];
    for r in 0..t {
        for c in 0..n {
            q[r * d + n + c] = period * sm.at(r, c);
        }
    }
    q
}

/// The grid conditions' margins at one point with plant matrix `b` and the one-rule loop
/// of the gains blended there (`Loop::blended`): Theorem 1's `-eps2 - lambda_max(2 Xi)`
/// and, with a sample rate, the sampled-data condition's `lambda_min(Phi) - eps2`
/// (negative where they fail).
pub fn point_margins(
    problem: &Problem,
    b: &Dense,
    one_rule: &Loop,
    w: &[f64],
) -> (f64, Option<f64>, Option<f64>) {
    let one = Problem {
        b: vec![b.clone()],
        robust: Vec::new(),
        feedforward: problem.feedforward_at(w),
        ..problem.clone()
    };
    let (s, d) = xi_pair(&one, one_rule, 0, 0);
    let theorem1 = -problem.eps2 - eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
    let sampled = problem.sample_period.map(|t| {
        let (s, d) = phi_pair(&one, one_rule, t, 0, 0);
        lambda_min(&s, d) - problem.eps2
    });
    let invariance = problem.ff_invariance().then(|| {
        let (s, d, _) = invariance_pair(&one, one_rule, 0, 0);
        lambda_min(&s, d) - problem.eps2
    });
    (theorem1, sampled, invariance)
}

/// The tightest condition so far, and whether all hold.
struct Tally {
    ok: bool,
    best: (f64, Worst, f64),
}

impl Tally {
    /// Records a condition `slack >= 0` granted tolerance `tol` (NaN fails).
    fn add(&mut self, slack: f64, worst: Worst, tol: f64) {
        self.ok &= slack >= -tol;
        if slack.is_nan() || slack < self.best.0 {
            self.best = (slack, worst, tol);
        }
    }

    /// A model condition `C >= 0` (with `C` holding its margin), for every `||dJ|| <=
    /// delta` when the problem has a norm bound.
    fn matrix(&mut self, problem: &Problem, c: &[f64], d: usize, q: &[f64], worst: Worst) {
        let tol = TOLERANCE * scale(c).max(scale(q));
        let delta = problem.model_error_bound.unwrap_or(0.0);
        let slack = worst_case_slack(c, d, (q, problem.task()), delta);
        self.add(slack, worst, tol);
    }
}

/// `sign s - shift I` for a symmetric `d x d` `s`.
fn shifted(s: &[f64], d: usize, sign: f64, shift: f64) -> Vec<f64> {
    let mut c: Vec<f64> = s.iter().map(|v| sign * v).collect();
    for k in 0..d {
        c[k * d + k] -= shift;
    }
    c
}

/// Checks `X`, `F_j`, `K_j` (empty for a P design), `G_j` against Theorem 1 for `problem`
/// and every condition the problem adds (sampled data, robust points, decay rate,
/// model-error bound, tendon-speed envelope).
pub fn verify(problem: &Problem, x: &Dense, f: &[Mat3], k: &[Mat3], g: &[Mat3]) -> Certificate {
    let integral_ok = (k.is_empty() != problem.integral) && (k.is_empty() || k.len() == f.len());
    let c = verify_loop(problem, &Loop::new(x, f, k, g));
    if integral_ok {
        c
    } else {
        Certificate {
            certified: false,
            margin: f64::NAN,
            lambda_min_x: f64::NAN,
            ..c
        }
    }
}

/// [`verify`] for a loop of any size: one rule per gain, `X` of the problem's state size,
/// the gains with one row per column of the plants `B_i` (`t x t` in the law's rates, `R`
/// mapping them to the tendons as the problem states; or, with `B_i = J(eta_i)` of one
/// column per tendon, the gains in tendon space themselves).
pub fn verify_loop(problem: &Problem, lp: &Loop) -> Certificate {
    let x = &lp.x;
    let (n, t) = (problem.state_dim(), problem.task());
    let shape_ok = x.rows() == n
        && x.cols() == n
        && lp.fbar.len() == problem.rules()
        && lp.g.len() == problem.rules()
        && lp
            .fbar
            .iter()
            .all(|f| f.rows() == problem.outputs() && f.cols() == n)
        && lp
            .g
            .iter()
            .all(|g| g.rows() == problem.outputs() && g.cols() == t);
    let lambda_min_x = if shape_ok {
        eigenvalues(x.as_slice(), x.rows())
            .first()
            .copied()
            .unwrap_or(f64::NAN)
    } else {
        f64::NAN // a design of another shape than the problem's proves nothing
    };
    let scale_x = x.max_abs().max(1.0);
    let env = problem.envelope.as_ref();
    let mut tally = Tally {
        ok: true,
        best: (f64::INFINITY, Worst::X, 0.0),
    };
    tally.add(
        floor_slack(problem, x, lambda_min_x),
        Worst::X,
        TOLERANCE * scale_x,
    );
    let (lambda_max_xi, worst_pair) = if shape_ok {
        check_pairs(problem, lp, &mut tally)
    } else {
        (f64::NAN, (1, 1))
    };
    let bounds = if shape_ok {
        check_sampled_pairs(problem, lp, &mut tally);
        check_robust_points(problem, lp, &mut tally);
        check_bandwidth(problem, lp, &mut tally);
        check_ff_invariance(problem, lp, &mut tally);
        check_envelope(problem, lp, &mut tally)
    } else {
        EnvelopeBounds {
            gain_bound: None,
            tendon_bound: None,
            coupled: true,
        }
    };
    let Tally { ok, best } = tally;
    Certificate {
        certified: shape_ok && ok && best.0.is_finite(),
        margin: best.0,
        worst: best.1,
        lambda_min_x,
        lambda_max_xi,
        worst_pair,
        tolerance: best.2,
        decay_rate: problem.decay,
        gain_bound: bounds.gain_bound,
        tendon_bound: bounds.tendon_bound,
        envelope_invariant: env.map(|_| !bounds.coupled),
    }
}

/// `lambda_min(X - D)` for the floor `D` of `X >= D` (`Problem::x_floor_diag`): with a
/// scalar floor `d`, `lambda_min(X) - d`.
fn floor_slack(problem: &Problem, x: &Dense, lambda_min_x: f64) -> f64 {
    let floor = problem.x_floor_diag(1.0);
    match floor.first() {
        Some(d) if floor.iter().all(|v| v == d) => lambda_min_x - d,
        _ if x.rows() != floor.len() => f64::NAN,
        _ => {
            let n = floor.len();
            let shifted = Dense::from_fn(n, n, |r, c| {
                x.at(r, c) - if r == c { floor[r] } else { 0.0 }
            });
            lambda_min(shifted.as_slice(), n)
        }
    }
}

/// Theorem 1's pairs `-(Xi_ij + Xi_ji) >= eps2 I`; returns the largest
/// `lambda_max(Xi_ij + Xi_ji)` and its pair.
fn check_pairs(problem: &Problem, lp: &Loop, tally: &mut Tally) -> (f64, (usize, usize)) {
    let mut worst_pair = (1, 1);
    let mut lambda_max_xi = f64::NEG_INFINITY;
    for j in 0..problem.rules() {
        for i in 0..=j {
            let (s, d) = xi_pair(problem, lp, i, j);
            let lmax = eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
            if lmax.is_nan() || lmax > lambda_max_xi {
                lambda_max_xi = lmax;
                worst_pair = (i + 1, j + 1);
            }
            let q = xi_pair_coupling(problem, lp, i, j);
            tally.matrix(
                problem,
                &shifted(&s, d, -1.0, problem.eps2),
                d,
                &q,
                Worst::Pair(i + 1, j + 1),
            );
        }
    }
    (lambda_max_xi, worst_pair)
}

/// The sampled-data condition for every pair, at the problem's period.
fn check_sampled_pairs(problem: &Problem, lp: &Loop, tally: &mut Tally) {
    if let Some(period) = problem.sample_period {
        for j in 0..problem.rules() {
            for i in 0..=j {
                let (s, d) = phi_pair(problem, lp, period, i, j);
                let q = phi_pair_coupling(lp, period, i, j);
                let c = shifted(&s, d, 1.0, problem.eps2);
                tally.matrix(problem, &c, d, &q, Worst::Sampled(i + 1, j + 1));
            }
        }
    }
}

/// Each robust point `k` as a one-rule problem with the point's plant, and the gains
/// blended by its weights.
fn one_rule_points<'a>(
    problem: &'a Problem,
    lp: &'a Loop,
) -> impl Iterator<Item = (usize, &'a crate::lmi::RobustPoint, Problem, Loop)> + 'a {
    // The problem without its points, cloned once; each point's copy is then small.
    let base = Problem {
        b: Vec::new(),
        robust: Vec::new(),
        ..problem.clone()
    };
    problem.robust.iter().enumerate().map(move |(k, pt)| {
        let one = Problem {
            b: vec![pt.b.clone()],
            feedforward: problem.feedforward_at(&pt.w),
            ..base.clone()
        };
        (k, pt, one, lp.blended(&pt.w))
    })
}

/// The condition (and the sampled-data one) at each robust point, with its plant and the
/// gains blended by its weights.
fn check_robust_points(problem: &Problem, lp: &Loop, tally: &mut Tally) {
    for (k, pt, one, blended) in one_rule_points(problem, lp) {
        let (s, d) = xi_pair(&one, &blended, 0, 0);
        let q = xi_pair_coupling(&one, &blended, 0, 0);
        tally.matrix(
            problem,
            &shifted(&s, d, -1.0, problem.eps2),
            d,
            &q,
            Worst::Robust(k + 1, pt.eta),
        );
        if let Some(period) = problem.sample_period {
            let (s, d) = phi_pair(&one, &blended, period, 0, 0);
            let q = phi_pair_coupling(&blended, period, 0, 0);
            let c = shifted(&s, d, 1.0, problem.eps2);
            tally.matrix(problem, &c, d, &q, Worst::RobustSampled(k + 1, pt.eta));
        }
    }
}

/// `He(A_ij X + A_ji X) + 4 lambda X` (size `n`) and `Q = M_i + M_j` (`t x n`), the
/// bandwidth bound's pair (docs/synthesis.md, "Bandwidth").
pub fn bandwidth_pair(
    problem: &Problem,
    lp: &Loop,
    lambda: f64,
    i: usize,
    j: usize,
) -> (Vec<f64>, usize, Vec<f64>) {
    let n = lp.dim();
    let ax = lp.closed_pair(&problem.b[i], &problem.b[j], i, j);
    let s = (0..n * n)
        .map(|k| {
            let (r, c) = (k / n, k % n);
            ax.at(r, c) + ax.at(c, r) + 4.0 * lambda * lp.x.at(r, c)
        })
        .collect();
    let q = lp.m(i).add_scaled(1.0, &lp.m(j)).as_slice().to_vec();
    (s, n, q)
}

/// The bandwidth bound for every pair and robust point (the latter with its plant and the
/// blended gains).
fn check_bandwidth(problem: &Problem, lp: &Loop, tally: &mut Tally) {
    let Some(lambda) = problem.max_bandwidth else {
        return;
    };
    for j in 0..problem.rules() {
        for i in 0..=j {
            let (s, d, q) = bandwidth_pair(problem, lp, lambda, i, j);
            let c = shifted(&s, d, 1.0, problem.eps2);
            tally.matrix(problem, &c, d, &q, Worst::Bandwidth(i + 1, j + 1));
        }
    }
    for (k, pt, one, blended) in one_rule_points(problem, lp) {
        let (s, d, q) = bandwidth_pair(&one, &blended, lambda, 0, 0);
        let c = shifted(&s, d, 1.0, problem.eps2);
        tally.matrix(problem, &c, d, &q, Worst::RobustBandwidth(k + 1, pt.eta));
    }
}

/// Eq. FF4's matrix for the plants `b_i`, `b_j` and the gains of rules `i`, `j` of `lp`
/// (size `n + m`, as the builder emits it: the input rows scaled by `c = (2 beta s /
/// r_max^2)^-1/2`), which must be `>= eps2 I`, and its `Q = [M_i + M_j, c (L_i + L_j)]`.
pub fn invariance_pair(
    problem: &Problem,
    lp: &Loop,
    i: usize,
    j: usize,
) -> (Vec<f64>, usize, Vec<f64>) {
    let (n, m, t) = (lp.dim(), problem.inputs(), problem.task());
    let d = n + m;
    let beta = problem.decay;
    let c = (2.0 * beta * problem.invariance_level()).sqrt().recip();
    let ax = lp.closed_pair(&problem.b[i], &problem.b[j], i, j);
    let drive = problem.drive_pair(i, j);
    let l_sum = problem
        .feedforward_of(i)
        .add_scaled(1.0, &problem.feedforward_of(j));
    let sm = lp.m(i).add_scaled(1.0, &lp.m(j));
    let mut s = vec![0.0; d * d];
    let mut q = vec![0.0; t * d];
    for r in 0..n {
        for k in 0..n {
            s[r * d + k] = -(ax.at(r, k) + ax.at(k, r)) - 2.0 * beta * lp.x.at(r, k);
        }
    }
    for k in 0..m {
        for r in 0..t {
            let v = 2.0 * c * drive.at(r, k);
            s[r * d + n + k] = v;
            s[(n + k) * d + r] = v;
            q[r * d + n + k] = c * l_sum.at(r, k);
        }
        s[(n + k) * d + n + k] = 1.0;
    }
    for r in 0..t {
        for k in 0..n {
            q[r * d + k] = sm.at(r, k);
        }
    }
    (s, d, q)
}

/// With feedforward, the ellipsoid's invariance (eq. FF4) for every pair and robust point.
fn check_ff_invariance(problem: &Problem, lp: &Loop, tally: &mut Tally) {
    if !problem.ff_invariance() {
        return;
    }
    for j in 0..problem.rules() {
        for i in 0..=j {
            let (s, d, q) = invariance_pair(problem, lp, i, j);
            let c = shifted(&s, d, 1.0, problem.eps2);
            tally.matrix(problem, &c, d, &q, Worst::Invariance);
        }
    }
    for (_, _, one, blended) in one_rule_points(problem, lp) {
        let (s, d, q) = invariance_pair(&one, &blended, 0, 0);
        let c = shifted(&s, d, 1.0, problem.eps2);
        tally.matrix(problem, &c, d, &q, Worst::Invariance);
    }
}

/// What the ellipsoid of initial errors bounds.
struct EnvelopeBounds {
    gain_bound: Option<f64>,
    tendon_bound: Option<Vec<f64>>,
    /// Whether the `eta_r` channel is present (`A_r != 0` or some `G_j != 0`).
    coupled: bool,
}

/// `A X A'` for `A` (`rows x n`) and `X` (`n x n`).
fn quad(a: &Dense, x: &Dense) -> Dense {
    a.mul(x).mul(&a.transpose())
}

/// `max(a, b)`, NaN if either is.
fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The ellipsoid's invariance and the tendon-speed rows, and the bounds on the gains.
fn check_envelope(problem: &Problem, lp: &Loop, tally: &mut Tally) -> EnvelopeBounds {
    let env = problem.envelope.as_ref();
    let (x, xe) = (&lp.x, lp.xe());
    let scale_x = x.max_abs().max(1.0);
    // The ellipsoid E = {xi' X^-1 xi <= s} and what is bounded on it: |Fbar_jk xi| <=
    // sqrt(s (Fbar_j X Fbar_j')_kk) there, and |G_jk eta_r| <= sqrt(s_r (G_j X_e G_j')_kk)
    // for eta_r in the workspace (eta_r' X_e^-1 eta_r <= R^2 / lambda_min(X) <= s_r).
    let coupled = !problem.a_r_is_zero() || lp.g.iter().any(|gj| !gj.is_zero());
    let largest = |m: &Dense| {
        eigenvalues(m.as_slice(), m.rows())
            .last()
            .copied()
            .unwrap_or(f64::NAN)
            .max(0.0)
    };
    // In tendon speeds: R [F_j K_j] and R G_j with a tendon map.
    let quads: Vec<(Dense, Dense)> = lp
        .fbar
        .iter()
        .zip(&lp.g)
        .map(|(fj, gj)| {
            let (ft, gt) = (problem.to_tendons(fj), problem.to_tendons(gj));
            (quad(&ft, x), quad(&gt, &xe))
        })
        .collect();
    let levels = env.map(|e| (e.level(), if coupled { e.reach_level() } else { 0.0 }));
    let gain_bound = levels.map(|(s, sr)| {
        quads.iter().fold(0.0, |acc, (qf, qg)| {
            max_nan(acc, (s * largest(qf)).sqrt() + (sr * largest(qg)).sqrt())
        })
    });
    let speed = |(qf, qg): &(Dense, Dense), k: usize, (s, sr): (f64, f64)| {
        (s * qf.at(k, k)).max(0.0).sqrt() + (sr * qg.at(k, k)).max(0.0).sqrt()
    };
    // With feedforward rule j adds at most |L_jk| r_max to tendon k.
    let speed_of =
        |j: usize, k: usize, lv| speed(&quads[j], k, lv) + problem.feedforward_speed(j, k);
    let tendon_bound = levels.map(|lv| {
        (0..problem.tendons())
            .map(|k| (0..quads.len()).fold(0.0, |acc, j| max_nan(acc, speed_of(j, k, lv))))
            .collect::<Vec<f64>>()
    });
    if let (Some(e), Some(lv)) = (env, levels) {
        let s = lv.0;
        // eta_r in the workspace lies in {eta' X_e^-1 eta <= s_r}: lambda_min(X) >= S
        // (above). E invariant under |r| <= r_max (A_r = 0, G_j = 0): s X >= (r_max /
        // alpha)^2 E' B_r B_r' E. With A_r != 0 the invariance is an assumption
        // (docs/synthesis.md).
        if !coupled {
            let slack = if e.reference_input == 0.0 {
                0.0
            } else if problem.decay > 0.0 && !problem.feedforward.is_empty() {
                f64::INFINITY // eq. FF4, per pair and robust point: check_ff_invariance
            } else if problem.decay > 0.0 {
                let k = (e.reference_input / problem.decay).powi(2);
                let brr = problem.b_r_outer();
                let n = lp.dim();
                let t = problem.task();
                let v = Dense::from_fn(n, n, |r, c| {
                    let b = if r < t && c < t { brr.at(r, c) } else { 0.0 };
                    (0.0 + s * x.at(r, c)) + -k * b
                });
                lambda_min(v.as_slice(), n) / s
            } else {
                f64::NEG_INFINITY // no decay rate: nothing keeps E invariant
            };
            tally.add(slack, Worst::Invariance, TOLERANCE * scale_x);
        }
        if let Some(mu) = &problem.max_tendon_speed {
            for j in 0..quads.len() {
                for (k, mu_k) in mu.iter().enumerate() {
                    let v = speed_of(j, k, lv);
                    tally.add(mu_k - v, Worst::Tendon(j + 1, k + 1), TOLERANCE * mu_k);
                }
            }
        }
    }
    EnvelopeBounds {
        gain_bound,
        tendon_bound,
        coupled,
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
    #[serde(deserialize_with = "crate::exact::de")]
    pub worst_point: [f64; 3],
    /// Its margin (negative where a condition fails): `-eps2 - lambda_max(2 Xi(eta))`, or
    /// `lambda_min(Phi(eta)) - eps2` for the sampled-data condition.
    pub worst_margin: f64,
    /// The conditions checked at every point (Theorem 1's, with the decay rate claimed; the
    /// sampled-data condition at the rate claimed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<String>,
    /// The model-error vertices `D_k` the conditions were checked at, with `J(eta) + D_k`
    /// in place of `J(eta)` (0: the plant alone).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub model_error_vertices: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The names of the conditions [`grid_check`] checks for `problem`.
pub fn grid_conditions(problem: &Problem) -> Vec<String> {
    let mut c = vec![if problem.decay > 0.0 {
        format!("Theorem 1 with decay rate {} 1/s", problem.decay)
    } else {
        "Theorem 1".to_string()
    }];
    if let Some(t) = problem.sample_period {
        c.push(format!("sampled data at {} Hz", 1.0 / t));
    }
    c
}

/// Checks the Lyapunov and H-infinity condition of Theorem 1 at every point of an `n^3`
/// grid of the workspace with `plant(eta)` (the manipulator's own `J(eta)`, say) in place
/// of the fuzzy model.
///
/// At a point the memberships are numbers, so the blended gains `F(eta) = sum_j w_j F_j`,
/// `G(eta)` give one matrix `Xi(eta)`: `Xi_ij` of docs/lmi.md with `B_i = J(eta)`,
/// `M_j = F(eta) X`, `N_j = G(eta) X`, bilinear in the plant and the gains, so that with the
/// fuzzy model `B~(eta)` it equals `sum_ij w_i w_j Xi_ij`, which the relaxation bounds by
/// `-eps2/2 I`. The same bound is asked with `plant(eta)`: `lambda_max(2 Xi(eta)) <= -eps2`,
/// within [`TOLERANCE`]. A point where the plant cannot be evaluated fails.
pub fn grid_check(
    problem: &Problem,
    plant: &dyn Fn(&[f64; 3]) -> Option<Mat3>,
    vertices: &[Mat3],
    rules: &crate::membership::RuleBase,
    workspace: &crate::kinematics::Workspace,
    design: &Loop,
    n: usize,
) -> GridReport {
    let zero = [crate::mat3::ZERO];
    let offsets: &[Mat3] = if vertices.is_empty() { &zero } else { vertices };
    let points = workspace.grid(n).map(|eta| GridPoint {
        w: rules.weights(&eta),
        plants: offsets
            .iter()
            .map(|dj| plant(&eta).map(|j| Dense::from_mat3(&crate::mat3::add_scaled(&j, 1.0, dj))))
            .collect(),
        eta: eta.to_vec(),
    });
    let t = check_points(problem, design, points);
    let worst = |k: usize| t.worst_point.get(k).copied().unwrap_or(f64::NAN);
    GridReport {
        n,
        points: t.points,
        holds: t.holds,
        fraction: t.holds as f64 / t.points.max(1) as f64,
        worst_point: [worst(0), worst(1), worst(2)],
        worst_margin: t.worst_margin,
        conditions: grid_conditions(problem),
        model_error_vertices: vertices.len(),
    }
}

/// One point of a grid check: where it is (for the report), the rule weights there, and the
/// plant at each model-error vertex (`None` where it cannot be evaluated: the point fails).
#[derive(Debug, Clone)]
pub struct GridPoint {
    /// The point.
    pub eta: Vec<f64>,
    /// The rule weights there.
    pub w: Vec<f64>,
    /// The plant `J(eta) + D_k` at each vertex.
    pub plants: Vec<Option<Dense>>,
}

/// What [`check_points`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct GridTally {
    /// Points checked.
    pub points: usize,
    /// Points where every condition holds at every vertex.
    pub holds: usize,
    /// The point of the smallest margin (among the failing points when some fail).
    pub worst_point: Vec<f64>,
    /// Its margin (negative where a condition fails; `-inf` where the plant fails).
    pub worst_margin: f64,
}

/// Theorem 1's condition (with the decay rate claimed) and, with a sample rate, the
/// sampled-data condition at each of `points` with its plants and the gains blended by its
/// weights: `lambda_max(2 Xi(eta)) <= -eps2` and `lambda_min(Phi(eta)) >= eps2`, each decided
/// by a Cholesky factorisation within [`TOLERANCE`], its margin by the eigenvalues. One
/// point at a time: the memory does not grow with the grid.
pub fn check_points(
    problem: &Problem,
    design: &Loop,
    points: impl Iterator<Item = GridPoint>,
) -> GridTally {
    // The one-rule problem of a point: its plant, the feedforward blended there.
    let mut one = Problem {
        b: vec![Dense::zeros(problem.task(), problem.outputs())],
        robust: Vec::new(),
        ..problem.clone()
    };
    let (mut count, mut holds) = (0, 0);
    let mut worst_all = (Vec::new(), f64::INFINITY);
    let mut worst_failing = (Vec::new(), f64::INFINITY);
    for pt in points {
        let blended = design.blended(&pt.w);
        one.feedforward = problem.feedforward_at(&pt.w);
        let mut ok = true;
        for plant in &pt.plants {
            let Some(b) = plant else {
                ok = false;
                keep_least(&mut worst_failing, &pt.eta, f64::NEG_INFINITY);
                continue;
            };
            one.b[0] = b.clone();
            let (s, d) = xi_pair(&one, &blended, 0, 0);
            let mut matrices = vec![(s, d)];
            if let Some(period) = problem.sample_period {
                let (s, d) = phi_pair(&one, &blended, period, 0, 0);
                matrices.push((s.iter().map(|v| -v).collect(), d));
            }
            for (s, d) in matrices {
                let (s, d, _, holds_here) = condition(s, d, problem.eps2);
                let margin = -problem.eps2 - eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
                keep_least(&mut worst_all, &pt.eta, margin);
                if !holds_here {
                    ok = false;
                    keep_least(&mut worst_failing, &pt.eta, margin);
                }
            }
        }
        count += 1;
        holds += usize::from(ok);
    }
    let (worst_point, worst_margin) = if holds == count {
        worst_all
    } else {
        worst_failing
    };
    GridTally {
        points: count,
        holds,
        worst_point,
        worst_margin,
    }
}

/// Keeps `(eta, margin)` in `worst` when its margin is smaller (or NaN).
fn keep_least(worst: &mut (Vec<f64>, f64), eta: &[f64], margin: f64) {
    if margin.is_nan() || margin < worst.1 {
        *worst = (eta.to_vec(), margin);
    }
}

/// One grid condition `-s - eps2 I > 0`: the matrix, its size, the tolerance granted and
/// whether it holds (by a Cholesky factorisation).
fn condition(s: Vec<f64>, d: usize, eps2: f64) -> (Vec<f64>, usize, f64, bool) {
    let tol = TOLERANCE * s.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    let ok = definite(&s, d, eps2 - tol);
    (s, d, tol, ok)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A loop whose gains do not have the problem's shape proves nothing, whatever `X`
    /// satisfies (here an integral problem with an ellipsoid, whose floor on `X` is not one
    /// number, given no `K_j`).
    #[test]
    fn a_loop_of_another_shape_is_not_certified() {
        let problem = Problem {
            b: vec![Dense::from_mat3(&crate::mat3::IDENTITY)],
            integral: true,
            envelope: Some(crate::lmi::Envelope {
                initial_error: 0.005,
                reference_input: 0.0,
                reference_reach: 0.1,
            }),
            ..Problem::default()
        };
        let x = Dense::scaled_identity(6, 200.0);
        let f = Dense::scaled_identity(3, -1.0);
        let g = Dense::zeros(3, 3);
        let c = verify_loop(
            &problem,
            &Loop::of(&x, std::slice::from_ref(&f), &[], std::slice::from_ref(&g)),
        );
        assert!(!c.certified, "{c:?}");
        assert!(!verify(&problem, &x, &[f.block3(0, 0)], &[], &[g.block3(0, 0)]).certified);
    }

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
