//! The SDP builder: one method per family of conditions, in the order they are emitted
//! (that order is the rows' order, which the golden gains depend on):
//!
//! 1. [`Builder::lyapunov_bounds`]: `X >= x_lo I`, `X <= x_max I` when certifying, and the
//!    ellipsoid's invariance `X >= k B_r B_r'`;
//! 2. [`Builder::pair_conditions`]: `-(Xi_ij + Xi_ji) - margin I >= 0` for `i <= j`
//!    (docs/lmi.md);
//! 3. [`Builder::robust_conditions`]: the same at each robust point with its own plant;
//! 4. [`Builder::sampled_data`]: the discrete Lyapunov condition at the sample rate, for the
//!    pairs and the robust points (docs/synthesis.md);
//! 5. [`Builder::bandwidth`]: `He(A_ij X + A_ji X) + 4 lambda X >= margin I`, the poles at
//!    real parts `>= -lambda`, for the pairs and the robust points (docs/synthesis.md);
//! 6. [`Builder::tendon_rows`]: the tendon-speed limit on the ellipsoid;
//! 7. [`Builder::gain_bound`]: min-gain's bound `gamma^2`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::affine::{AffMat, Affine};
use super::{Layout, Mode, Objective, Problem, Sdp, SolveSettings};
use crate::dense::Dense;

/// Emits rows for `S >= 0` (`S` dense symmetric of affine expressions).
#[derive(Default)]
pub(super) struct Emitter {
    pub(super) rows: usize,
    pub(super) ii: Vec<usize>,
    pub(super) jj: Vec<usize>,
    pub(super) vv: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) cones: Vec<SupportedConeT<f64>>,
}

impl Emitter {
    /// `svec(S)`: the upper triangle column by column, off-diagonal entries scaled by
    /// `sqrt 2` (Clarabel's `PSDTriangleConeT`).
    pub(super) fn psd(&mut self, s: &AffMat) {
        let d = s.rows();
        for c in 0..d {
            for r in 0..=c {
                let scale = if r == c {
                    1.0
                } else {
                    std::f64::consts::SQRT_2
                };
                let e = s.at(r, c);
                self.b.push(scale * e.c);
                for &(k, v) in &e.terms {
                    if v != 0.0 {
                        self.ii.push(self.rows);
                        self.jj.push(k);
                        self.vv.push(-scale * v);
                    }
                }
                self.rows += 1;
            }
        }
        self.cones.push(SupportedConeT::PSDTriangleConeT(d));
    }

    /// `S(dJ) = S - He(E' dJ Q) >= 0` for every `||dJ||_2 <= delta` (`E = [I_t 0]`, `Q`
    /// `t x d`): by Young's inequality with the multiplier `lambda` (variable `lam`),
    /// `[[S - lambda delta^2 E'E, Q'], [Q, lambda I_t]] >= 0` (docs/synthesis.md).
    fn psd_robust(&mut self, s: &AffMat, q: &AffMat, delta: f64, lam: usize) {
        let (d, t) = (s.rows(), q.rows());
        let mut big = AffMat::zeros(d + t, d + t);
        big.put(0, 0, s);
        for k in 0..t {
            big.at_mut(k, k)
                .add_scaled(-delta * delta, &Affine::var(lam));
            *big.at_mut(d + k, d + k) = Affine::var(lam);
            for c in 0..d {
                *big.at_mut(c, d + k) = q.at(k, c).clone();
                *big.at_mut(d + k, c) = q.at(k, c).clone();
            }
        }
        self.psd(&big);
    }
}

/// One condition `S >= 0` with the matrix `Q` through which a model error enters.
struct ModelCone {
    s: AffMat,
    q: AffMat,
}

/// The SDP under construction.
struct Builder<'a> {
    problem: &'a Problem,
    settings: &'a SolveSettings,
    mode: Mode<'a>,
    em: Emitter,
    /// Decision variables handed out so far.
    n_vars: usize,
    coupled: bool,
    certify: bool,
    layout: Layout,
    /// The task size `t` (3 for one section).
    t: usize,
    /// The state dimension `n` (`t`, or `2 t` with integral action).
    dim: usize,
    /// `X` (`n x n`), its error block `X_e` (`t x t`), `M_j` (`t x n`) and `N_j` (`t x t`)
    /// as affine expressions (in certify mode `M_j = [F_j K_j] X`, `N_j = G_j X_e`).
    x: AffMat,
    xe: AffMat,
    m: Vec<AffMat>,
    n: Vec<AffMat>,
}

impl<'a> Builder<'a> {
    fn new(problem: &'a Problem, mode: Mode<'a>, settings: &'a SolveSettings) -> Self {
        let (p, t) = (problem.rules(), problem.task());
        let dim = problem.state_dim();
        let a_r_zero = problem.a_r_is_zero();
        let (coupled, certify) = match mode {
            Mode::Design => (!a_r_zero, false),
            Mode::Certify { g, .. } => (!a_r_zero || g.iter().any(|gj| !gj.is_zero()), true),
        };
        let layout = Layout {
            rules: p,
            coupled,
            t,
            n: dim,
        };
        let x = AffMat::from_fn(dim, dim, |r, c| Affine::var(Layout::x(r, c)));
        let xe = x.block(0, 0, t, t);
        let (m, n): (Vec<AffMat>, Vec<AffMat>) = match mode {
            Mode::Design => (
                (0..p)
                    .map(|j| AffMat::from_fn(t, dim, |r, c| Affine::var(layout.m(j, r, c))))
                    .collect(),
                (0..p)
                    .map(|j| {
                        AffMat::from_fn(t, t, |r, c| {
                            if coupled {
                                Affine::var(layout.n(j, r, c))
                            } else {
                                Affine::default()
                            }
                        })
                    })
                    .collect(),
            ),
            // M_j = [F_j K_j] X and N_j = G_j X_e when the gains are fixed.
            Mode::Certify { f, k, g, .. } => (
                f.iter()
                    .enumerate()
                    .map(|(j, fj)| {
                        let fb = fj.hcat(k.get(j));
                        AffMat::from_fn(t, dim, |r, c| x.left_mul_at(&fb, r, c))
                    })
                    .collect(),
                g.iter()
                    .map(|gj| AffMat::from_fn(t, t, |r, c| xe.left_mul_at(gj, r, c)))
                    .collect(),
            ),
        };
        Builder {
            problem,
            settings,
            mode,
            em: Emitter::default(),
            n_vars: if certify {
                layout.x_vars() + 1
            } else {
                layout.design_vars()
            },
            coupled,
            certify,
            layout,
            t,
            dim,
            x,
            xe,
            m,
            n,
        }
    }

    /// `t`, the margin maximised in certify mode: the variable after `X`'s.
    fn t_var(&self) -> usize {
        self.layout.x_vars()
    }

    /// A new decision variable (multipliers, `gamma^2`).
    fn new_var(&mut self) -> usize {
        self.n_vars += 1;
        self.n_vars - 1
    }

    /// The margin of the strict inequalities: `eps2`, or the variable `t` when certifying.
    fn margin(&self) -> Affine {
        if self.certify {
            Affine::var(self.t_var())
        } else {
            Affine::constant(self.problem.eps2 * self.settings.margin_factor)
        }
    }

    /// `c0 + c1 X` (`c0` a constant `n x n` matrix).
    fn x_cone(&self, c0: &Dense, c1: f64) -> AffMat {
        AffMat::from_fn(self.dim, self.dim, |r, c| {
            let mut e = Affine::constant(c0.at(r, c));
            e.add_scaled(c1, self.x.at(r, c));
            e
        })
    }

    /// Emits a model condition, robust to the norm-bound model error when there is one.
    fn model_cone(&mut self, cone: &ModelCone) {
        match self.problem.model_error_bound.filter(|v| *v > 0.0) {
            Some(delta) => {
                let lam = self.new_var();
                self.em.psd_robust(&cone.s, &cone.q, delta, lam);
            }
            None => self.em.psd(&cone.s),
        }
    }

    /// `X >= x_lo I` (eps1, or the envelope's scale, so that `E` holds the ball of initial
    /// errors); `X <= x_max I` when certifying; and, for `A_r = 0` with an envelope and a
    /// decay rate, the invariance of `E` under the reference input:
    /// `X >= (r_max / alpha)^2 / s B_r B_r'`.
    fn lyapunov_bounds(&mut self) {
        let f = self.settings.margin_factor;
        let envelope = self.problem.envelope.as_ref();
        let n = self.dim;
        let floor = self.problem.x_floor_diag(f);
        let lower = self.x_cone(
            &Dense::from_fn(n, n, |r, c| if r == c { -floor[r] } else { 0.0 }),
            1.0,
        );
        self.em.psd(&lower);
        if let Mode::Certify { x_max, .. } = self.mode {
            let upper = self.x_cone(&Dense::scaled_identity(n, x_max), -1.0);
            self.em.psd(&upper);
        }
        let decay = self.problem.decay;
        let plain = self.problem.feedforward.is_empty();
        if let Some(env) =
            envelope.filter(|e| plain && !self.coupled && e.reference_input > 0.0 && decay > 0.0)
        {
            let k = (env.reference_input / decay).powi(2) / env.level() * f;
            // X >= k E' B_r B_r' E: the reference input drives the e rows only. With
            // feedforward the drive varies with the plant: [`Builder::invariance`].
            let brr = self.problem.b_r_outer();
            let t = self.t;
            let c0 = Dense::from_fn(n, n, |r, c| {
                if r < t && c < t {
                    0.0 - k * brr.at(r, c)
                } else {
                    0.0
                }
            });
            let cone = self.x_cone(&c0, 1.0);
            self.em.psd(&cone);
        }
    }

    /// `A_ij X` (`n x n`) for plant `b` and `M_j` (`t x n`): `B_i M_j`, and with the
    /// integrator the rows `[I 0] X` of `z' = e` below it.
    fn closed(&self, b: &Dense, m: &AffMat) -> AffMat {
        let t = self.t;
        AffMat::from_fn(self.dim, self.dim, |r, c| {
            if r < t {
                m.left_mul_at(b, r, c)
            } else {
                self.x.at(r - t, c).clone()
            }
        })
    }

    /// `A_ij X + A_ji X` (`n x n`).
    fn closed_pair(&self, b: [&Dense; 2], m: [&AffMat; 2]) -> AffMat {
        let ([bi, bj], [mi, mj]) = (b, m);
        self.closed(bi, mj).sum_scaled(&self.closed(bj, mi), 1.0)
    }

    /// `-(Xi_ij + Xi_ji) - margin I` for plants `B_i`, `B_j` and gains `M_i`, `M_j`, `N_i`,
    /// `N_j` (rows and columns: the state `n`, `eta_r` (`t`, when coupled), `r`), and
    /// `Q = [M_i + M_j, N_i + N_j, 0]`, through which a model error enters as
    /// `-He(E' dJ Q)` (`E` picks the `e` rows, the first `t`).
    ///
    /// The reference input enters through `D = B_r - (B_i L_j + B_j L_i) / 2` (`drive`; `B_r`
    /// without feedforward) and, with a model error, through `Q`'s `r` columns `L_i + L_j`
    /// (`l_sum`).
    fn xi_cone(
        &self,
        b: [&Dense; 2],
        m: [&AffMat; 2],
        n: [&AffMat; 2],
        (drive, l_sum): (&Dense, &Dense),
    ) -> ModelCone {
        let p = self.problem;
        let (dim, inputs, t) = (self.dim, p.inputs(), self.t);
        // First index of the eta_r and r blocks.
        let (er, rr) = (dim, if self.coupled { dim + t } else { dim });
        let d = rr + inputs;
        let ([bi, bj], [mi, mj], [ni, nj]) = (b, m, n);
        let ax = self.closed_pair(b, m);
        let mut s = AffMat::zeros(d, d);
        // state block: -(He(A_ij X + A_ji X) + 2 I + 4 alpha X) - margin I
        for r in 0..dim {
            for c in r..dim {
                let mut e = Affine::default();
                e.add_scaled(-1.0, ax.at(r, c));
                e.add_scaled(-1.0, ax.at(c, r));
                e.add_scaled(-4.0 * p.decay, self.x.at(r, c));
                if r == c {
                    e.c -= 2.0;
                    e.add_scaled(-1.0, &self.margin());
                }
                s.set_sym(r, c, e);
            }
        }
        // (e, r) block: +2 D; r block: 2 sigma2^2 I - margin I
        for r in 0..t {
            for c in 0..inputs {
                s.set_sym(r, rr + c, Affine::constant(2.0 * drive.at(r, c)));
            }
        }
        for c in 0..inputs {
            let mut e = Affine::constant(2.0 * p.sigma2 * p.sigma2);
            e.add_scaled(-1.0, &self.margin());
            s.set_sym(rr + c, rr + c, e);
        }
        let mut q = AffMat::zeros(t, d);
        q.put(0, 0, &mi.sum_scaled(mj, 1.0));
        for r in 0..t {
            for c in 0..inputs {
                *q.at_mut(r, rr + c) = Affine::constant(l_sum.at(r, c));
            }
        }
        if self.coupled {
            // (e, eta_r) block: -(B_i N_j + B_j N_i - 2 A_r X_e); eta_r block: 2 sigma1^2 I - margin I
            for r in 0..t {
                for c in 0..t {
                    let mut e = Affine::default();
                    e.add_scaled(-1.0, &nj.left_mul_at(bi, r, c));
                    e.add_scaled(-1.0, &ni.left_mul_at(bj, r, c));
                    e.add_scaled(2.0, &self.xe.left_mul_at(&p.a_r, r, c));
                    s.set_sym(r, er + c, e);
                }
            }
            for c in 0..t {
                let mut e = Affine::constant(2.0 * p.sigma1 * p.sigma1);
                e.add_scaled(-1.0, &self.margin());
                s.set_sym(er + c, er + c, e);
            }
            q.put(0, er, &ni.sum_scaled(nj, 1.0));
        }
        ModelCone { s, q }
    }

    /// Theorem 1's pairs, `i <= j`.
    fn pair_conditions(&mut self) {
        let p = self.problem;
        for j in 0..p.rules() {
            for i in 0..=j {
                let l_sum = p.feedforward_of(i).add_scaled(1.0, &p.feedforward_of(j));
                let cone = self.xi_cone(
                    [&p.b[i], &p.b[j]],
                    [&self.m[i], &self.m[j]],
                    [&self.n[i], &self.n[j]],
                    (&p.drive_pair(i, j), &l_sum),
                );
                self.model_cone(&cone);
            }
        }
    }

    /// `robust = "grid"`: the condition with each robust point's plant and the gains
    /// blended by its weights.
    fn robust_conditions(&mut self) {
        let p = self.problem;
        for pt in &p.robust {
            let (mb, nb) = (AffMat::blend(&self.m, &pt.w), AffMat::blend(&self.n, &pt.w));
            let l = p.feedforward_blend(&pt.w);
            let drive = p.drive([&pt.b, &pt.b], [&l, &l]);
            let cone = self.xi_cone(
                [&pt.b, &pt.b],
                [&mb, &mb],
                [&nb, &nb],
                (&drive, &l.add_scaled(1.0, &l)),
            );
            self.model_cone(&cone);
        }
    }

    /// `[[2X, 2X + T (A_ij X + A_ji X)], [*, 2X]] - margin I` and `Q = [0, T (M_i + M_j)]`.
    fn phi_cone(&self, period: f64, b: [&Dense; 2], m: [&AffMat; 2]) -> ModelCone {
        let n = self.dim;
        let [mi, mj] = m;
        let ax = self.closed_pair(b, m);
        let mut s = AffMat::zeros(2 * n, 2 * n);
        for r in 0..n {
            for c in 0..n {
                let mut diag = Affine::default();
                diag.add_scaled(2.0, self.x.at(r, c));
                let mut off = diag.clone();
                off.add_scaled(period, ax.at(r, c));
                if r == c {
                    diag.add_scaled(-1.0, &self.margin());
                }
                if r <= c {
                    s.set_sym(r, c, diag.clone());
                    s.set_sym(n + r, n + c, diag);
                }
                s.set_sym(r, n + c, off);
            }
        }
        let mut q = AffMat::zeros(self.t, 2 * n);
        q.put(0, n, &mi.sum_scaled(mj, period));
        ModelCone { s, q }
    }

    /// Sampled data, `xi[k+1] = (I + T sum w_i w_j A_ij) xi[k]` (`A_ij = B_i F_j`, or the
    /// augmented loop with the integrator `z[k+1] = z[k] + T e[k]`): with `P = X^-1` the
    /// discrete Lyapunov inequality relaxed pairwise, and at the robust points with the
    /// point's plant and the blended gains, so that the loop with the manipulator's own
    /// `J(eta) + D_k` is stable at that rate too (docs/synthesis.md).
    fn sampled_data(&mut self) {
        let Some(period) = self.problem.sample_period else {
            return;
        };
        let p = self.problem;
        for j in 0..p.rules() {
            for i in 0..=j {
                let cone = self.phi_cone(period, [&p.b[i], &p.b[j]], [&self.m[i], &self.m[j]]);
                self.model_cone(&cone);
            }
        }
        for pt in &p.robust {
            let mb = AffMat::blend(&self.m, &pt.w);
            let cone = self.phi_cone(period, [&pt.b, &pt.b], [&mb, &mb]);
            self.model_cone(&cone);
        }
    }

    /// `He(A_ij X + A_ji X) + 4 lambda X - margin I` and `Q = M_i + M_j` (a model error
    /// enters as `+He(E' dJ Q)`; the norm ball is symmetric, so the emitter's `-He` form
    /// covers it).
    fn bandwidth_cone(&self, lambda: f64, b: [&Dense; 2], m: [&AffMat; 2]) -> ModelCone {
        let n = self.dim;
        let [mi, mj] = m;
        let ax = self.closed_pair(b, m);
        let mut s = AffMat::zeros(n, n);
        for r in 0..n {
            for c in r..n {
                let mut e = Affine::default();
                e.add_scaled(1.0, ax.at(r, c));
                e.add_scaled(1.0, ax.at(c, r));
                e.add_scaled(4.0 * lambda, self.x.at(r, c));
                if r == c {
                    e.add_scaled(-1.0, &self.margin());
                }
                s.set_sym(r, c, e);
            }
        }
        ModelCone {
            s,
            q: mi.sum_scaled(mj, 1.0),
        }
    }

    /// The bandwidth bound (`Problem::max_bandwidth`): `sum_ij w_i w_j (He(A_ij X) + 2
    /// lambda X) >= 0` relaxed pairwise, and at each robust point with its plant, so that
    /// every eigenvalue `s` of the loop there has `Re s >= -lambda` (for a left eigenvector
    /// `v`, `v* (A X + X A' + 2 lambda X) v = 2 (Re s + lambda) v* X v`).
    fn bandwidth(&mut self) {
        let Some(lambda) = self.problem.max_bandwidth else {
            return;
        };
        let p = self.problem;
        for j in 0..p.rules() {
            for i in 0..=j {
                let cone =
                    self.bandwidth_cone(lambda, [&p.b[i], &p.b[j]], [&self.m[i], &self.m[j]]);
                self.model_cone(&cone);
            }
        }
        for pt in &p.robust {
            let mb = AffMat::blend(&self.m, &pt.w);
            let cone = self.bandwidth_cone(lambda, [&pt.b, &pt.b], [&mb, &mb]);
            self.model_cone(&cone);
        }
    }

    /// `-[[He(A_ij X + A_ji X) + 2 beta X, 2 E' D_ij], [*, -2 beta s / r_max^2 I]]` after the
    /// congruence `diag(I, c I)`, `c = (2 beta s / r_max^2)^-1/2` (which makes the input block
    /// `I`: the level `s` is tiny), minus `margin I`, and `Q = [M_i + M_j, c (L_i + L_j)]`
    /// (a model error enters as `-He(E' dJ Q)`; the drive's sign does not matter, a
    /// congruence flips it).
    fn invariance_cone(
        &self,
        beta: f64,
        b: [&Dense; 2],
        m: [&AffMat; 2],
        (d, l_sum): (&Dense, &Dense),
    ) -> ModelCone {
        let (n, inputs, t) = (self.dim, self.problem.inputs(), self.t);
        let level = self.problem.invariance_level() / self.settings.margin_factor;
        let scale = (2.0 * beta * level).sqrt().recip();
        let [mi, mj] = m;
        let ax = self.closed_pair(b, m);
        let mut s = AffMat::zeros(n + inputs, n + inputs);
        for r in 0..n {
            for c in r..n {
                let mut e = Affine::default();
                e.add_scaled(-1.0, ax.at(r, c));
                e.add_scaled(-1.0, ax.at(c, r));
                e.add_scaled(-2.0 * beta, self.x.at(r, c));
                if r == c {
                    e.add_scaled(-1.0, &self.margin());
                }
                s.set_sym(r, c, e);
            }
        }
        for c in 0..inputs {
            for r in 0..t {
                s.set_sym(r, n + c, Affine::constant(2.0 * scale * d.at(r, c)));
            }
            let mut e = Affine::constant(1.0);
            e.add_scaled(-1.0, &self.margin());
            s.set_sym(n + c, n + c, e);
        }
        let mut q = AffMat::zeros(t, n + inputs);
        q.put(0, 0, &mi.sum_scaled(mj, 1.0));
        for r in 0..t {
            for c in 0..inputs {
                *q.at_mut(r, n + c) = Affine::constant(scale * l_sum.at(r, c));
            }
        }
        ModelCone { s, q }
    }

    /// With feedforward, the invariance of the ellipsoid `E` under the reference input by the
    /// S-procedure (docs/synthesis.md, eq. FF4): `V' <= -beta V + beta s |r|^2 / r_max^2`
    /// with `beta` the decay rate, relaxed pairwise like Theorem 1 and at every robust point
    /// with its plant, so that `V' <= 0` on `E`'s boundary for every `|r| <= r_max`. It uses
    /// the loop's own speed in the drive's direction, where `X >= k B_r B_r'` assumes only
    /// the guaranteed rate.
    fn invariance(&mut self) {
        let p = self.problem;
        let beta = p.decay;
        if !p.ff_invariance() {
            return;
        }
        for j in 0..p.rules() {
            for i in 0..=j {
                let l_sum = p.feedforward_of(i).add_scaled(1.0, &p.feedforward_of(j));
                let drive = p.drive_pair(i, j);
                let cone = self.invariance_cone(
                    beta,
                    [&p.b[i], &p.b[j]],
                    [&self.m[i], &self.m[j]],
                    (&drive, &l_sum),
                );
                self.model_cone(&cone);
            }
        }
        for pt in &p.robust {
            let mb = AffMat::blend(&self.m, &pt.w);
            let l = p.feedforward_blend(&pt.w);
            let drive = p.drive([&pt.b, &pt.b], [&l, &l]);
            let l2 = l.add_scaled(1.0, &l);
            let cone = self.invariance_cone(beta, [&pt.b, &pt.b], [&mb, &mb], (&drive, &l2));
            self.model_cone(&cone);
        }
    }

    /// `[[X, 0, A'], [0, X_e, B'], [A, B, R]] >= 0` (the `X_e` block only when coupled):
    /// `A X^-1 A' + B X_e^-1 B' <= R`, for `rows x n` `A` and `rows x t` `B`.
    fn bound_cone(&mut self, a: &AffMat, b: &AffMat, rhs: &AffMat) {
        let rows = a.rows();
        let blocks: Vec<(&AffMat, &AffMat)> = if self.coupled {
            vec![(&self.x, a), (&self.xe, b)]
        } else {
            vec![(&self.x, a)]
        };
        let top: usize = blocks.iter().map(|(x, _)| x.rows()).sum();
        let mut s = AffMat::zeros(top + rows, top + rows);
        let mut at = 0;
        for (x, y) in blocks {
            s.put(at, at, x);
            for r in 0..x.rows() {
                for k in 0..rows {
                    *s.at_mut(at + r, top + k) = y.at(k, r).clone();
                    *s.at_mut(top + k, at + r) = y.at(k, r).clone();
                }
            }
            at += x.rows();
        }
        s.put(top, top, rhs);
        self.em.psd(&s);
    }

    /// Tendon-speed limit: `|u'_k| = |F_jk e| <= sqrt(s F_jk X F_jk') <= mu_k` on `E` (with
    /// feedforward `mu_k - |L_jk| r_max` on the right, [`Problem::feedforward_speed`]; with
    /// the integrator `[F_jk K_jk]` and the augmented state), i.e.
    /// `s M_jk X^-1 M_jk' <= mu_k^2`, rows scaled by `sqrt(s) / mu_k`; with `N_j`,
    /// `(s + s_r) (M_jk X^-1 M_jk' + N_jk X^-1 N_jk') <= mu_k^2`.
    fn tendon_rows(&mut self) {
        let p = self.problem;
        let (Some(mu), Some(env)) = (p.max_tendon_speed.as_ref(), &p.envelope) else {
            return;
        };
        let root_s = env.bound_level(self.coupled).sqrt();
        let one = AffMat::from_fn(1, 1, |_, _| Affine::constant(1.0));
        // The tendons' rows R M_j, R N_j (the law's own rows without a tendon map).
        let tendon_rows = |y: &AffMat| match &p.tendon_map {
            Some(r) => AffMat::from_fn(r.rows(), y.cols(), |k, c| y.left_mul_at(r, k, c)),
            None => y.clone(),
        };
        for j in 0..p.rules() {
            let (mt, nt) = (tendon_rows(&self.m[j]), tendon_rows(&self.n[j]));
            for (k, mu_k) in mu.iter().enumerate() {
                // The feedback's share: the feedforward takes |L_jk r| <= |L_jk| r_max. Where it
                // takes all of it the row is (nearly) infeasible, kept finite: the check then
                // finds the limit broken.
                let mu_fb = (mu_k - p.feedforward_speed(j, k)).max(1e-9 * mu_k);
                let a = mt.row(k).scaled(root_s / mu_fb);
                let b = nt.row(k).scaled(root_s / mu_fb);
                self.bound_cone(&a, &b, &one);
            }
        }
    }

    /// min-gain: `c (M_j X^-1 M_j' + N_j X^-1 N_j') <= g I` (`c = s`, or `s + s_r` with
    /// `N_j`), minimising `g = gamma^2`: every rule asks for at most `gamma` (2-norm over
    /// the tendons) on `E`. Returns `g`'s variable.
    fn gain_bound(&mut self) -> Option<usize> {
        if self.certify || self.problem.objective != Objective::MinGain {
            return None;
        }
        let g = self.new_var();
        let coupled = self.coupled;
        let root_s = self
            .problem
            .envelope
            .as_ref()
            .map_or(1.0, |e| e.bound_level(coupled).sqrt());
        let t = self.t;
        let rhs = AffMat::from_fn(t, t, |r, c| {
            if r == c {
                Affine::var(g)
            } else {
                Affine::default()
            }
        });
        for j in 0..self.problem.rules() {
            let (a, b) = (self.m[j].scaled(root_s), self.n[j].scaled(root_s));
            self.bound_cone(&a, &b, &rhs);
        }
        Some(g)
    }

    /// The objective and Clarabel's data.
    fn finish(self, gain_var: Option<usize>) -> Sdp {
        let mut q = vec![0.0; self.n_vars];
        if self.certify {
            q[self.t_var()] = -1.0; // maximise t
        }
        if let Some(g) = gain_var {
            q[g] = 1.0; // minimise gamma^2
        }
        let em = self.em;
        let a = CscMatrix::new_from_triplets(em.rows, self.n_vars, em.ii, em.jj, em.vv);
        Sdp {
            p: CscMatrix::zeros((self.n_vars, self.n_vars)),
            q,
            a,
            b: em.b,
            cones: em.cones,
            layout: self.layout,
            certify: self.certify,
            gain_var,
        }
    }
}

/// Builds the SDP of `problem` in `mode`, one family of conditions after another.
pub fn build(problem: &Problem, mode: Mode<'_>, settings: &SolveSettings) -> Sdp {
    let mut b = Builder::new(problem, mode, settings);
    b.lyapunov_bounds();
    b.pair_conditions();
    b.robust_conditions();
    b.sampled_data();
    b.bandwidth();
    b.invariance();
    b.tendon_rows();
    let gain_var = b.gain_bound();
    b.finish(gain_var)
}
