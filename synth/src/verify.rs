//! Independent check of a design, not through the solver: rebuild every condition of the
//! synthesis (Theorem 1's `Xi_ij + Xi_ji` of docs/lmi.md, and whatever the spec adds) densely
//! from `X`, `F_j`, `G_j` (with `M_j = F_j X`, `N_j = G_j X`, the gains as they will be
//! written), and decide it with faer's eigenvalues.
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

use faer::Mat;
use faer::Side;
use serde::Serialize;

use crate::lmi::{N, Problem};
use crate::mat3::{self, Mat3, Vec3};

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
    /// G_j')_kk))`: the largest speed `|u'_k|` asked for there.
    pub tendon_bound: Option<Vec3>,
    /// With an envelope, whether the invariance of `E` is proved (`A_r = 0`, by the decay
    /// rate) or assumed (`A_r != 0`).
    pub envelope_invariant: Option<bool>,
}

fn eigenvalues(m: &[f64], d: usize) -> Vec<f64> {
    let a = Mat::from_fn(d, d, |r, c| m[r * d + c]);
    a.self_adjoint_eigenvalues(Side::Lower)
        .unwrap_or_else(|_| vec![f64::NAN; d])
}

fn lambda_min(m: &[f64], d: usize) -> f64 {
    eigenvalues(m, d).first().copied().unwrap_or(f64::NAN)
}

fn scale(m: &[f64]) -> f64 {
    m.iter().fold(1.0f64, |a, v| a.max(v.abs()))
}

/// `max over lambda > 0 of lambda_min(C - lambda delta^2 E'E - Q'Q / lambda)` with
/// `E = [I_3 0]` (`C` `d x d`, `Q` `3 x d`, row-major): non-negative exactly when
/// `C + He(E' dJ Q) >= 0` for every `||dJ||_2 <= delta` (Petersen's lemma). The function of
/// `lambda` is concave, so a golden-section search over `ln lambda` finds its maximum.
pub fn worst_case_slack(c: &[f64], d: usize, q: &[f64], delta: f64) -> f64 {
    if delta == 0.0 {
        return lambda_min(c, d);
    }
    let at = |t: f64| {
        let lam = t.exp();
        let mut s = c.to_vec();
        for r in 0..d {
            for col in 0..d {
                let qq: f64 = (0..N).map(|k| q[k * d + r] * q[k * d + col]).sum();
                s[r * d + col] -= qq / lam;
            }
        }
        for k in 0..N {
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

/// `Xi_ij + Xi_ji` in full (size `2n + m`), for gains `F`, `G` and `X`, with the decay term
/// `4 alpha X` in the `e` block.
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
            let he =
                e[r][k] + e[k][r] + if r == k { 2.0 } else { 0.0 } + 4.0 * problem.decay * x[r][k];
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

/// The `3 x (2n + m)` matrix `Q = [(F_i + F_j) X, (G_i + G_j) X, 0]` through which a model
/// error enters [`xi_pair`]: `Xi_ij + Xi_ji` becomes `... + He(E' dJ Q)`.
pub fn xi_pair_coupling(
    problem: &Problem,
    x: &Mat3,
    f: &[Mat3],
    g: &[Mat3],
    i: usize,
    j: usize,
) -> Vec<f64> {
    let d = 2 * N + problem.inputs();
    let sm = mat3::mul(&mat3::add_scaled(&f[i], 1.0, &f[j]), x);
    let sn = mat3::mul(&mat3::add_scaled(&g[i], 1.0, &g[j]), x);
    let mut q = vec![0.0; N * d];
    for r in 0..N {
        for c in 0..N {
            q[r * d + c] = sm[r][c];
            q[r * d + N + c] = sn[r][c];
        }
    }
    q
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

/// The `3 x 2n` matrix `Q = [0, T (F_i + F_j) X]` through which a model error enters
/// [`phi_pair`]: `Phi_ij + Phi_ji` becomes `... + He(E' dJ Q)`.
pub fn phi_pair_coupling(x: &Mat3, f: &[Mat3], period: f64, i: usize, j: usize) -> Vec<f64> {
    let d = 2 * N;
    let sm = mat3::mul(&mat3::add_scaled(&f[i], 1.0, &f[j]), x);
    let mut q = vec![0.0; N * d];
    for r in 0..N {
        for c in 0..N {
            q[r * d + N + c] = period * sm[r][c];
        }
    }
    q
}

/// The grid conditions' margins at one point with plant matrix `b` and the gains blended
/// there (`fb`, `gb`): Theorem 1's `-eps2 - lambda_max(2 Xi)` and, with a sample rate, the
/// sampled-data condition's `lambda_min(Phi) - eps2` (negative where they fail).
pub fn point_margins(
    problem: &Problem,
    b: &Mat3,
    x: &Mat3,
    fb: &Mat3,
    gb: &Mat3,
) -> (f64, Option<f64>) {
    let one = Problem {
        b: vec![*b],
        robust: Vec::new(),
        ..problem.clone()
    };
    let (s, d) = xi_pair(&one, x, &[*fb], &[*gb], 0, 0);
    let theorem1 = -problem.eps2 - eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
    let sampled = problem.sample_period.map(|t| {
        let (s, d) = phi_pair(&one, x, &[*fb], t, 0, 0);
        lambda_min(&s, d) - problem.eps2
    });
    (theorem1, sampled)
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
        let slack = worst_case_slack(c, d, q, problem.model_error_bound.unwrap_or(0.0));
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

/// Checks `X`, `F_j`, `G_j` against Theorem 1 for `problem` and every condition the
/// problem adds (sampled data, robust points, decay rate, model-error bound, tendon-speed
/// envelope).
pub fn verify(problem: &Problem, x: &Mat3, f: &[Mat3], g: &[Mat3]) -> Certificate {
    let xs: Vec<f64> = x.iter().flatten().copied().collect();
    let lambda_min_x = eigenvalues(&xs, N).first().copied().unwrap_or(f64::NAN);
    let scale_x = mat3::max_abs(x).max(1.0);
    let env = problem.envelope.as_ref();
    let x_lo = problem.x_floor();
    let mut tally = Tally {
        ok: true,
        best: (f64::INFINITY, Worst::X, 0.0),
    };
    tally.add(lambda_min_x - x_lo, Worst::X, TOLERANCE * scale_x);
    let (lambda_max_xi, worst_pair) = check_pairs(problem, x, f, g, &mut tally);
    check_sampled_pairs(problem, x, f, &mut tally);
    check_robust_points(problem, x, f, g, &mut tally);
    let bounds = check_envelope(problem, x, f, g, &mut tally);
    let Tally { ok, best } = tally;
    Certificate {
        certified: ok && best.0.is_finite(),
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

/// Theorem 1's pairs `-(Xi_ij + Xi_ji) >= eps2 I`; returns the largest
/// `lambda_max(Xi_ij + Xi_ji)` and its pair.
fn check_pairs(
    problem: &Problem,
    x: &Mat3,
    f: &[Mat3],
    g: &[Mat3],
    tally: &mut Tally,
) -> (f64, (usize, usize)) {
    let mut worst_pair = (1, 1);
    let mut lambda_max_xi = f64::NEG_INFINITY;
    for j in 0..problem.rules() {
        for i in 0..=j {
            let (s, d) = xi_pair(problem, x, f, g, i, j);
            let lmax = eigenvalues(&s, d).last().copied().unwrap_or(f64::NAN);
            if lmax.is_nan() || lmax > lambda_max_xi {
                lambda_max_xi = lmax;
                worst_pair = (i + 1, j + 1);
            }
            let q = xi_pair_coupling(problem, x, f, g, i, j);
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
fn check_sampled_pairs(problem: &Problem, x: &Mat3, f: &[Mat3], tally: &mut Tally) {
    if let Some(period) = problem.sample_period {
        for j in 0..problem.rules() {
            for i in 0..=j {
                let (s, d) = phi_pair(problem, x, f, period, i, j);
                let q = phi_pair_coupling(x, f, period, i, j);
                let c = shifted(&s, d, 1.0, problem.eps2);
                tally.matrix(problem, &c, d, &q, Worst::Sampled(i + 1, j + 1));
            }
        }
    }
}

/// The condition (and the sampled-data one) at each robust point, with its plant and the
/// gains blended by its weights.
fn check_robust_points(problem: &Problem, x: &Mat3, f: &[Mat3], g: &[Mat3], tally: &mut Tally) {
    let mut one = Problem {
        b: vec![mat3::ZERO],
        robust: Vec::new(),
        ..problem.clone()
    };
    for (k, pt) in problem.robust.iter().enumerate() {
        one.b[0] = pt.b;
        let (fb, gb) = (mat3::weighted_sum(&pt.w, f), mat3::weighted_sum(&pt.w, g));
        let (s, d) = xi_pair(&one, x, &[fb], &[gb], 0, 0);
        let q = xi_pair_coupling(&one, x, &[fb], &[gb], 0, 0);
        tally.matrix(
            problem,
            &shifted(&s, d, -1.0, problem.eps2),
            d,
            &q,
            Worst::Robust(k + 1, pt.eta),
        );
        if let Some(period) = problem.sample_period {
            let (s, d) = phi_pair(&one, x, &[fb], period, 0, 0);
            let q = phi_pair_coupling(x, &[fb], period, 0, 0);
            let c = shifted(&s, d, 1.0, problem.eps2);
            tally.matrix(problem, &c, d, &q, Worst::RobustSampled(k + 1, pt.eta));
        }
    }
}

/// What the ellipsoid of initial errors bounds.
struct EnvelopeBounds {
    gain_bound: Option<f64>,
    tendon_bound: Option<Vec3>,
    /// Whether the `eta_r` channel is present (`A_r != 0` or some `G_j != 0`).
    coupled: bool,
}

/// The ellipsoid's invariance and the tendon-speed rows, and the bounds on the gains.
fn check_envelope(
    problem: &Problem,
    x: &Mat3,
    f: &[Mat3],
    g: &[Mat3],
    tally: &mut Tally,
) -> EnvelopeBounds {
    let env = problem.envelope.as_ref();
    let scale_x = mat3::max_abs(x).max(1.0);
    // The ellipsoid E = {e' X^-1 e <= s} and what is bounded on it: |F_jk e| <=
    // sqrt(s (F_j X F_j')_kk) there, and |G_jk eta_r| <= sqrt(s_r (G_j X G_j')_kk) for
    // eta_r in the workspace (eta_r' X^-1 eta_r <= R^2 / lambda_min(X) <= s_r).
    let coupled = !problem.a_r_is_zero() || g.iter().any(|gj| mat3::max_abs(gj) != 0.0);
    let quad = |a: &Mat3| mat3::mul(&mat3::mul(a, x), &mat3::transpose(a)); // A X A'
    let largest = |m: &Mat3| {
        let v: Vec<f64> = m.iter().flatten().copied().collect();
        eigenvalues(&v, N)
            .last()
            .copied()
            .unwrap_or(f64::NAN)
            .max(0.0)
    };
    let max_nan = |a: f64, b: f64| {
        if a.is_nan() || b.is_nan() {
            f64::NAN
        } else {
            a.max(b)
        }
    };
    let levels = env.map(|e| (e.level(), if coupled { e.reach_level() } else { 0.0 }));
    let gain_bound = levels.map(|(s, sr)| {
        f.iter().zip(g).fold(0.0, |acc, (fj, gj)| {
            max_nan(
                acc,
                (s * largest(&quad(fj))).sqrt() + (sr * largest(&quad(gj))).sqrt(),
            )
        })
    });
    let speed = |fj: &Mat3, gj: &Mat3, k: usize, (s, sr): (f64, f64)| {
        (s * quad(fj)[k][k]).max(0.0).sqrt() + (sr * quad(gj)[k][k]).max(0.0).sqrt()
    };
    let tendon_bound = levels.map(|lv| {
        [0, 1, 2].map(|k| {
            f.iter()
                .zip(g)
                .fold(0.0, |acc, (fj, gj)| max_nan(acc, speed(fj, gj, k, lv)))
        })
    });
    if let (Some(e), Some(lv)) = (env, levels) {
        let s = lv.0;
        // eta_r in the workspace lies in {eta' X^-1 eta <= s_r}: lambda_min(X) >= S (above).
        // E invariant under |r| <= r_max (A_r = 0, G_j = 0): s X >= (r_max / alpha)^2 B_r
        // B_r'. With A_r != 0 the invariance is an assumption (docs/synthesis.md).
        if !coupled {
            let slack = if e.reference_input == 0.0 {
                0.0
            } else if problem.decay > 0.0 {
                let k = (e.reference_input / problem.decay).powi(2);
                let v = mat3::add_scaled(
                    &mat3::add_scaled(&mat3::ZERO, s, x),
                    -k,
                    &problem.b_r_outer(),
                );
                lambda_min(&v.iter().flatten().copied().collect::<Vec<_>>(), N) / s
            } else {
                f64::NEG_INFINITY // no decay rate: nothing keeps E invariant
            };
            tally.add(slack, Worst::Invariance, TOLERANCE * scale_x);
        }
        if let Some(mu) = problem.max_tendon_speed {
            for (j, (fj, gj)) in f.iter().zip(g).enumerate() {
                for (k, mu_k) in mu.iter().enumerate() {
                    let v = speed(fj, gj, k, lv);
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
#[allow(clippy::too_many_arguments)]
pub fn grid_check(
    problem: &Problem,
    plant: &dyn Fn(&[f64; 3]) -> Option<Mat3>,
    vertices: &[Mat3],
    rules: &crate::membership::RuleBase,
    workspace: &crate::kinematics::Workspace,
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
            let Some(j) = plant(&eta) else {
                matrices.push((eta, None));
                continue;
            };
            one.b[0] = mat3::add_scaled(&j, 1.0, dj);
            // Theorem 1's condition, with the decay rate the problem claims:
            // -(2 Xi) - eps2 I > 0.
            let (s, d) = xi_pair(&one, x, &[fb], &[gb], 0, 0);
            matrices.push((eta, Some(condition(s, d, problem.eps2))));
            // The sampled-data condition at the claimed rate: Phi - eps2 I > 0, written as
            // -(-Phi) - eps2 I > 0.
            if let Some(period) = problem.sample_period {
                let (s, d) = phi_pair(&one, x, &[fb], period, 0, 0);
                let neg: Vec<f64> = s.iter().map(|v| -v).collect();
                matrices.push((eta, Some(condition(neg, d, problem.eps2))));
            }
        }
    }
    // A point holds when every condition holds there at every vertex.
    let per_point = vertices.len().max(1)
        * if problem.sample_period.is_some() {
            2
        } else {
            1
        };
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
        conditions: grid_conditions(problem),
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
