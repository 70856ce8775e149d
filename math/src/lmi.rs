//! The LMI conditions of Theorem 1 (`docs/lmi.md`) as a Clarabel SDP.
//!
//! With `M_j = F_j X`, `N_j = G_j X`, `e~ = X^-1 e`, `zeta = [e~; eta_r~; r]`:
//!
//! ```text
//! Xi_ij = [ He(B_i M_j) + I      B_i N_j - A_r X     -B_r          ]
//!         [ (B_i N_j - A_r X)^T  -sigma1^2 I_n        0             ]
//!         [ -B_r^T               0                   -sigma2^2 I_m  ]
//!
//! X - eps1 I >= 0,   -(Xi_ij + Xi_ji + eps2 I) >= 0   for all i <= j.
//! ```
//!
//! Every constraint is an affine symmetric matrix `S(x) = S0 + sum_k x_k S_k >= 0`. Each is
//! assembled as a small dense matrix of affine expressions and emitted straight into the
//! triplets of Clarabel's `A x + s = b`, `s = svec(S(x))` (upper triangle by columns,
//! off-diagonal entries scaled by sqrt 2); the whole problem is never dense.
//!
//! Two modes share the builder:
//! - [`Mode::Design`]: decide `X`, `M_j`, `N_j` (Theorem 1 in feasibility form). Where
//!   `A_r = 0`, `N_j = 0` is optimal (the `(e, eta_r)` block then vanishes and the rest is
//!   a principal submatrix), so `N_j` and the `eta_r` block are dropped: each cone has size
//!   `n + m` instead of `2n + m`, and `2 sigma1^2 >= eps2` is all that block asked.
//! - [`Mode::Certify`]: `F_j`, `G_j` fixed, so `M_j = F_j X` and `N_j = G_j X` are linear in
//!   `X`; maximise the margin `t` in `-(Xi_ij + Xi_ji) >= t I` over
//!   `eps1 I <= X <= x_max I`.
//!
//! With integral action (`Problem::integral`) the state is `xi = [e; z]`, `z' = e`, and the
//! same conditions are imposed for the augmented loop `A_ij = [[B_i F_j, B_i K_j], [I, 0]]`
//! with a 6 x 6 `X` and `M_j = [F_j K_j] X` (3 x 6); the `eta_r` channel is scaled by `X`'s
//! error block `X_e` (`N_j = G_j X_e`). docs/synthesis.md derives it; with no integrator
//! every formula reduces to the one above.

mod affine;
mod builder;
pub mod family;

pub use builder::build;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

use crate::dense::Dense;
use crate::mat3::Vec3;

/// Number of task-space states (and tendons) of one section of three tendons.
pub const N: usize = 3;

/// The state dimension `n` of a loop of one section: 3 for `e`, 6 for `[e; z]` with
/// integral action ([`Problem::state_dim`] for any arm).
pub fn state_dim(integral: bool) -> usize {
    if integral { 2 * N } else { N }
}

/// The data of Theorem 1 for one fuzzy model and reference model, of any task size `t`
/// (3 for one section, `3 S` for an arm of `S` sections; docs/kinematics.md): the error
/// `e` has `t` entries and the law commands `t` consistent tendon rates `v`, the tendons'
/// speeds being `u = R v` ([`Problem::tendon_map`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Local models `B_i` (`t x t`), one per rule: `J(eta_i) R`.
    pub b: Vec<Dense>,
    /// `A_r` (`t x t`).
    pub a_r: Dense,
    /// `B_r` (`t x m`).
    pub b_r: Dense,
    /// H-infinity level `sigma1`.
    pub sigma1: f64,
    /// H-infinity level `sigma2`.
    pub sigma2: f64,
    /// `X >= eps1 I`.
    pub eps1: f64,
    /// `Xi_ij + Xi_ji <= -eps2 I`.
    pub eps2: f64,
    /// Control period `T` (s) when the design must also hold for the Euler-discretised
    /// loop at the firmware's rate (`synthesis.sample_rate_hz`); `None` for continuous time.
    pub sample_period: Option<f64>,
    /// Points where the condition must hold with a plant matrix of their own (the
    /// manipulator's `J(eta)` plus a model-error vertex): `robust = "grid"`.
    pub robust: Vec<RobustPoint>,
    /// Guaranteed decay rate `alpha` (1/s): `V' <= -2 alpha V` on top of Theorem 1's
    /// inequality (`+ 2 alpha X` in the `e` block of every `Xi`); 0 for Theorem 1's own.
    pub decay: f64,
    /// The Lyapunov ellipsoid `E = {e : e' X^-1 e <= s}` the tendon-speed limit and the gain
    /// bound are stated on (`synthesis.max_initial_error`); `None` for none.
    pub envelope: Option<Envelope>,
    /// Tendon-speed limit `mu_k` (m/s), one per tendon: `|u'_k| <= mu_k` for every error in
    /// the ellipsoid (`synthesis.max_tendon_speed`).
    pub max_tendon_speed: Option<Vec<f64>>,
    /// `R` (`tendons x t`): the tendons' speeds are `u = R v` for the law's `t` rates `v`, so
    /// that every command lies in the range of the routing matrix (docs/kinematics.md,
    /// "Commands in the range of C"); `None` for `R = I` (as many tendons as coordinates).
    pub tendon_map: Option<Dense>,
    /// Norm bound `delta` on an additive model error: the conditions hold for every `dJ`
    /// with `||dJ||_2 <= delta` added to the plant (`synthesis.model_error_bound`).
    pub model_error_bound: Option<f64>,
    /// What the synthesis optimises.
    pub objective: Objective,
    /// Integral action: the state is `[e; z]` with `z' = e` (`z[k+1] = z[k] + T e[k]` at a
    /// sample rate) and the law `u' = sum_j w_j (F_j e + K_j z + G_j eta_r)`
    /// (`synthesis.integral`, docs/synthesis.md).
    pub integral: bool,
    /// Bandwidth bound `lambda` (1/s): every pole of the loop (the fuzzy model's pairs and
    /// the robust points) at a real part `>= -lambda`, by `He(A X) + 2 lambda X >= 0`
    /// relaxed pairwise (`synthesis.max_bandwidth`, docs/synthesis.md); `None` for none.
    pub max_bandwidth: Option<f64>,
    /// The feedforward of the reference input, `L_j` (3 x m), one per rule, fixed before the
    /// solve: the law adds `sum_j w_j L_j r`, and the reference input drives the error
    /// through `B_r - B_i L_j` instead of `B_r` (`synthesis.feedforward`, docs/synthesis.md,
    /// "Feedforward"). Empty for none.
    pub feedforward: Vec<Dense>,
}

impl Default for Problem {
    /// No rules, `A_r = 0`, one zero reference input, levels 1, margins 1e-3, nothing added.
    fn default() -> Self {
        Problem {
            b: Vec::new(),
            a_r: Dense::zeros(N, N),
            b_r: Dense::zeros(N, 1),
            sigma1: 1.0,
            sigma2: 1.0,
            eps1: 1e-3,
            eps2: 1e-3,
            sample_period: None,
            robust: Vec::new(),
            decay: 0.0,
            envelope: None,
            max_tendon_speed: None,
            tendon_map: None,
            model_error_bound: None,
            objective: Objective::Feasibility,
            integral: false,
            max_bandwidth: None,
            feedforward: Vec::new(),
        }
    }
}

/// The synthesis objective (`synthesis.objective`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Theorem 1 as the paper states it: any point of the feasible set.
    #[default]
    Feasibility,
    /// The largest decay rate `alpha`, by bisection on LMI feasibility problems.
    MaxDecay,
    /// The smallest `gamma` bounding every rule's tendon-speed vector on the ellipsoid `E`
    /// (`s F_j X F_j' <= gamma^2 I` for `A_r = 0`).
    MinGain,
}

/// Scale of the Lyapunov matrix when an envelope is stated: `X >= ENVELOPE_SCALE I`.
///
/// In the ellipsoid's physical shape `Y = s X` the ball, the tendon rows and the invariance
/// do not involve this scale; only Theorem 1's constant terms (the `I` of `z1 = X^-1 e`, the
/// `B_r` block) do, and at this scale they are worth a decay rate of at most about
/// `1 / (2 ENVELOPE_SCALE)`, so the tendon-speed limit, not the H-infinity index's
/// normalisation, decides how fast the design can be (docs/synthesis.md).
pub const ENVELOPE_SCALE: f64 = 1e2;

/// The ellipsoid `E = {e : e' X^-1 e <= s}` the tendon-speed limit and the gain bound are
/// stated on (docs/synthesis.md): with `X >= ENVELOPE_SCALE I` and the level
/// `s = r0^2 / ENVELOPE_SCALE` it contains the ball of initial errors `|e| <= r0`. For
/// `A_r = 0`, a decay rate `alpha > 0` and `X >= (r_max / alpha)^2 / s B_r B_r'` make it
/// invariant under every reference input `|r| <= r_max`; for `A_r != 0` the feedforward
/// `G_j eta_r` is bounded over the workspace (`eta_r' X^-1 eta_r <= R^2 / ENVELOPE_SCALE`
/// for `|eta_r| <= R`) and the invariance of `E` is an assumption.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Largest initial error `r0` (m).
    pub initial_error: f64,
    /// Largest reference input `|r|` over the schedule.
    pub reference_input: f64,
    /// Radius `R` (m) of a ball about the origin holding the workspace, where `eta_r` stays.
    pub reference_reach: f64,
}

impl Envelope {
    /// The level `s` of `E = {e' X^-1 e <= s}`.
    pub fn level(&self) -> f64 {
        self.initial_error * self.initial_error / ENVELOPE_SCALE
    }

    /// `s_r = R^2 / ENVELOPE_SCALE >= eta_r' X^-1 eta_r` for every `eta_r` in the workspace.
    pub fn reach_level(&self) -> f64 {
        self.reference_reach * self.reference_reach / ENVELOPE_SCALE
    }

    /// The factor `c` in `|F_k e + G_k eta_r|^2 <= c (M_k X^-1 M_k' + N_k X^-1 N_k')`: `s`
    /// without `N_j`, `s + s_r` with it (Cauchy-Schwarz).
    pub fn bound_level(&self, coupled: bool) -> f64 {
        self.level() + if coupled { self.reach_level() } else { 0.0 }
    }
}

/// One robust condition: `Xi` with plant `b` and the gains blended by `w`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustPoint {
    /// Where, for reports: the point, or an arm's tip (`eta`'s last three entries); the
    /// point's index tells points with one tip apart.
    pub eta: Vec3,
    /// Rule weights there.
    pub w: Vec<f64>,
    /// The plant matrix, `(J(eta) + D_k) R` (`t x t`).
    pub b: Dense,
}

impl Problem {
    /// Number of rules `p`.
    pub fn rules(&self) -> usize {
        self.b.len()
    }

    /// Number of reference inputs `m`.
    pub fn inputs(&self) -> usize {
        self.b_r.cols()
    }

    /// The task size `t`: the error's entries and the law's rates (3 for one section).
    pub fn task(&self) -> usize {
        self.b_r.rows()
    }

    /// The law's outputs: the columns of the plants `B_i` (`t` for the square plants the
    /// builder takes; one per tendon when the check reads gains in tendon space).
    pub fn outputs(&self) -> usize {
        self.b.first().map_or(self.task(), Dense::cols)
    }

    /// Number of tendons: the rows of [`Problem::tendon_map`], the law's outputs without one.
    pub fn tendons(&self) -> usize {
        self.tendon_map.as_ref().map_or(self.outputs(), Dense::rows)
    }

    /// The tendons' rows of a `t`-row matrix `m` of the law's rates: `R m`, or `m` itself.
    pub fn to_tendons(&self, m: &Dense) -> Dense {
        self.tendon_map
            .as_ref()
            .map_or_else(|| m.clone(), |r| r.mul(m))
    }

    /// The state dimension `n`: `t`, or `2 t` with integral action.
    pub fn state_dim(&self) -> usize {
        if self.integral {
            2 * self.task()
        } else {
            self.task()
        }
    }

    /// `L_j`, or the zero outputs x `m` matrix without feedforward.
    pub fn feedforward_of(&self, j: usize) -> Dense {
        self.feedforward
            .get(j)
            .cloned()
            .unwrap_or_else(|| Dense::zeros(self.outputs(), self.inputs()))
    }

    /// `sum_j w_j L_j` (outputs x `m`): the feedforward the law applies where the weights are
    /// `w`.
    pub fn feedforward_blend(&self, w: &[f64]) -> Dense {
        w.iter().enumerate().fold(
            Dense::zeros(self.outputs(), self.inputs()),
            |acc, (j, wj)| acc.add_scaled(*wj, &self.feedforward_of(j)),
        )
    }

    /// The feedforward of a one-rule problem at weights `w`: `[sum_j w_j L_j]`, or none
    /// without feedforward.
    pub fn feedforward_at(&self, w: &[f64]) -> Vec<Dense> {
        if self.feedforward.is_empty() {
            Vec::new()
        } else {
            vec![self.feedforward_blend(w)]
        }
    }

    /// The matrix through which the reference input drives the error of the pair of plants
    /// `B_i`, `B_j` with the feedforwards `L_i`, `L_j` (docs/synthesis.md, eq. FF2):
    /// `D_ij = B_r - (B_i L_j + B_j L_i) / 2` (`t x m`); `B_r` without feedforward.
    pub fn drive(&self, b: [&Dense; 2], l: [&Dense; 2]) -> Dense {
        let ([bi, bj], [li, lj]) = (b, l);
        let blj = bi.mul(lj);
        let bli = bj.mul(li);
        self.b_r.add_scaled(-0.5, &blj).add_scaled(-0.5, &bli)
    }

    /// [`Problem::drive`] for the rules `i`, `j` of the fuzzy model.
    pub fn drive_pair(&self, i: usize, j: usize) -> Dense {
        self.drive(
            [&self.b[i], &self.b[j]],
            [&self.feedforward_of(i), &self.feedforward_of(j)],
        )
    }

    /// `|L_jk| r_max`: the most rule `j`'s feedforward asks of tendon `k` (m/s) for a
    /// reference input within the envelope's `|r| <= r_max` (Cauchy-Schwarz); 0 without
    /// feedforward or envelope.
    pub fn feedforward_speed(&self, j: usize, k: usize) -> f64 {
        let (Some(env), Some(l)) = (&self.envelope, self.feedforward.get(j)) else {
            return 0.0;
        };
        let l = self.to_tendons(l);
        let row: f64 = (0..l.cols()).map(|c| l.at(k, c) * l.at(k, c)).sum();
        row.sqrt() * env.reference_input
    }

    /// Whether the ellipsoid's invariance is the feedforward's S-procedure condition (eq.
    /// FF4): feedforward, an envelope with a reference input, a decay rate, and `A_r = 0`.
    pub fn ff_invariance(&self) -> bool {
        !self.feedforward.is_empty()
            && self.a_r_is_zero()
            && self.decay > 0.0
            && self
                .envelope
                .as_ref()
                .is_some_and(|e| e.reference_input > 0.0)
    }

    /// `s / r_max^2`, the level of eq. FF4's input block (0 without an envelope).
    pub fn invariance_level(&self) -> f64 {
        self.envelope
            .as_ref()
            .map_or(0.0, |e| e.level() / (e.reference_input * e.reference_input))
    }

    /// `B_r B_r'` (`t x t`).
    pub fn b_r_outer(&self) -> Dense {
        let (t, m) = (self.task(), self.inputs());
        Dense::from_fn(t, t, |r, c| {
            (0..m).map(|k| self.b_r.at(r, k) * self.b_r.at(c, k)).sum()
        })
    }

    /// The floor `X` is held to: `eps1`, or `ENVELOPE_SCALE` (if larger) with an envelope,
    /// whose ellipsoid must hold the ball of initial errors.
    pub fn x_floor(&self) -> f64 {
        if self.envelope.is_some() {
            self.eps1.max(ENVELOPE_SCALE)
        } else {
            self.eps1
        }
    }

    /// The floor `D` of `X >= D`, diagonal: [`Problem::x_floor`] on the error block and
    /// `eps1` on the integrator's (the ball of initial errors has `z(0) = 0`, so only the
    /// error block must hold it: `E = {xi' X^-1 xi <= s}` contains every `[e; 0]` with
    /// `|e| <= r0` exactly when `X >= ENVELOPE_SCALE E'E`, docs/synthesis.md). Each entry is
    /// scaled by `factor` (the solver's margin factor; 1 for the check).
    pub fn x_floor_diag(&self, factor: f64) -> Vec<f64> {
        let (eps1, scale) = (self.eps1 * factor, ENVELOPE_SCALE * factor);
        let e = if self.envelope.is_some() {
            eps1.max(scale)
        } else {
            eps1
        };
        (0..self.state_dim())
            .map(|k| if k < self.task() { e } else { eps1 })
            .collect()
    }

    /// Whether `A_r = 0`.
    pub fn a_r_is_zero(&self) -> bool {
        self.a_r.is_zero()
    }
}

/// The shape of an SDP, enough to count its size before building it ([`Dims::size`]):
/// `synth solve` refuses a problem that would not fit the machine before allocating it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Task variables `3 S` (the error's size; 3 for one section).
    pub task: usize,
    /// Tendons: one tendon-speed row per tendon and rule.
    pub tendons: usize,
    /// Rules `p`.
    pub rules: usize,
    /// Reference inputs `m`.
    pub inputs: usize,
    /// Whether the `eta_r` block and `N_j` are present (`A_r != 0`).
    pub coupled: bool,
    /// Robust conditions (grid points times model-error vertices).
    pub robust: usize,
    /// Whether the sampled-data condition is imposed.
    pub sampled: bool,
    /// Whether a norm-bound model error is stated (each model cone grows by 3 and gains a
    /// multiplier).
    pub norm_bound: bool,
    /// Whether tendon-speed rows are imposed.
    pub tendon_rows: bool,
    /// Whether the min-gain rows are imposed.
    pub min_gain: bool,
    /// Whether the ellipsoid's invariance cone is imposed.
    pub invariance: bool,
    /// Whether the state carries the integrator (`n = 2 task`).
    pub integral: bool,
    /// Whether the bandwidth bound is imposed (one cone of size `n` per pair and point).
    pub bandwidth: bool,
    /// Whether the law feeds the reference input forward: the invariance cone is then one per
    /// reference channel (pair and robust point), not one.
    pub feedforward: bool,
}

/// The size of an SDP: what Clarabel is handed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SdpSize {
    /// Decision variables.
    pub variables: usize,
    /// PSD cones.
    pub cones: usize,
    /// Rows of `A x + s = b` (the cones' svec sizes, summed).
    pub rows: usize,
    /// Upper bound on the nonzeros of `A`.
    pub nonzeros: usize,
    /// Work of one KKT factorisation's cone blocks: per cone `s v (s + v)` for its svec
    /// size `s` and the `v` variables it names (a robust cone names every rule's gains).
    pub cone_work: f64,
}

fn svec(d: usize) -> usize {
    d * (d + 1) / 2
}

/// Nonzeros of a family with one cone per pair (terms of two rules' gains) and one per
/// robust point (every rule's): the sampled-data and the bandwidth conditions.
fn sampled_terms_of(pairs: usize, robust: usize, p: usize, sq: usize) -> usize {
    pairs
        .saturating_mul(100 * sq)
        .saturating_add(robust.saturating_mul((54 * p.max(1) + 20) * sq))
}

impl Dims {
    /// The dimensions of `problem` in design mode.
    pub fn of(problem: &Problem) -> Self {
        Dims {
            task: problem.task(),
            tendons: problem.tendons(),
            rules: problem.rules(),
            inputs: problem.inputs(),
            coupled: !problem.a_r_is_zero(),
            robust: problem.robust.len(),
            sampled: problem.sample_period.is_some(),
            norm_bound: problem.model_error_bound.is_some_and(|d| d > 0.0),
            tendon_rows: problem.max_tendon_speed.is_some() && problem.envelope.is_some(),
            min_gain: problem.objective == Objective::MinGain,
            // A max-decay problem is solved at positive decay rates, so with the cone.
            invariance: problem.envelope.as_ref().is_some_and(|e| {
                problem.a_r_is_zero()
                    && e.reference_input > 0.0
                    && (problem.decay > 0.0 || problem.objective == Objective::MaxDecay)
            }),
            integral: problem.integral,
            bandwidth: problem.max_bandwidth.is_some(),
            feedforward: !problem.feedforward.is_empty(),
        }
    }

    /// The design-mode SDP's size, counted cone family by cone family as [`build`] emits
    /// them (saturating, so that absurd dimensions give a huge count, not an overflow). The
    /// counts of terms were fitted for one section (`task = 3`, `n = 3` or 6); for an arm
    /// of `S` sections they are extrapolated with the state's size (`n = 3 S` or `6 S`), an
    /// estimate no solve has calibrated yet (docs/performance.md).
    pub fn size(&self) -> SdpSize {
        let (p, c, t) = (self.rules, usize::from(self.coupled), self.task);
        let n = if self.integral {
            2usize.saturating_mul(t)
        } else {
            t
        };
        // Entries per gain block grow with n: every count below is for n = 3 times this.
        let wide = (n / N).max(1);
        let pairs = p.saturating_mul(p.saturating_add(1)) / 2;
        let extra = if self.norm_bound { t } else { 0 };
        let d = n + c * t + self.inputs + extra;
        let model = pairs.saturating_add(self.robust);
        let sampled_cones = if self.sampled { model } else { 0 };
        let bandwidth_cones = if self.bandwidth { model } else { 0 };
        let tendon = if self.tendon_rows {
            self.tendons.saturating_mul(p)
        } else {
            0
        };
        let gain = if self.min_gain { p } else { 0 };
        let bound_d = n + c * t;
        // Without feedforward one cone X >= k B_r B_r'; with it eq. FF4's, one per pair and
        // robust point, of size n + m (counted with the bandwidth-like families below).
        let invariance = usize::from(self.invariance && !self.feedforward);
        let ff_cones = if self.invariance && self.feedforward {
            model
        } else {
            0
        };
        let rows = [
            svec(n).saturating_mul(invariance.saturating_add(1)),
            pairs.saturating_mul(svec(d)),
            self.robust.saturating_mul(svec(d)),
            sampled_cones.saturating_mul(svec(2 * n + extra)),
            bandwidth_cones.saturating_mul(svec(n + extra)),
            ff_cones.saturating_mul(svec(n + self.inputs + extra)),
            tendon.saturating_mul(svec(bound_d + 1)),
            gain.saturating_mul(svec(bound_d + t)),
        ]
        .iter()
        .fold(0usize, |a, b| a.saturating_add(*b));
        // Terms per cone: a pair cone's entries name two rules' gains; a robust cone's name
        // every rule's (the blended gains), so its count grows with p.
        let sq = wide * wide;
        let per_pair = (100 + 100 * c + 50 * usize::from(self.norm_bound)) * sq;
        let per_robust = ((72 + 54 * c + 18 * usize::from(self.norm_bound)) * p.max(1) + 100) * sq;
        let sampled_terms = if self.sampled {
            sampled_terms_of(pairs, self.robust, p, sq)
        } else {
            0
        };
        let nonzeros = [
            pairs.saturating_mul(per_pair),
            self.robust.saturating_mul(per_robust),
            sampled_terms,
            if self.bandwidth {
                sampled_terms_of(pairs, self.robust, p, sq)
            } else {
                0
            },
            if ff_cones > 0 {
                sampled_terms_of(pairs, self.robust, p, sq)
            } else {
                0
            },
            tendon.saturating_mul(30 * sq),
            gain.saturating_mul(60 * sq),
            12 * sq,
        ]
        .iter()
        .fold(0usize, |a, b| a.saturating_add(*b));
        let multipliers = if self.norm_bound {
            model
                .saturating_add(sampled_cones)
                .saturating_add(bandwidth_cones)
                .saturating_add(ff_cones)
        } else {
            0
        };
        // M_j (t x n) and N_j (t x t) per rule.
        let per_rule = t * n + t * t * c;
        let variables = svec(n)
            .saturating_add(p.saturating_mul(per_rule))
            .saturating_add(multipliers)
            .saturating_add(usize::from(self.min_gain));
        let block =
            |count: usize, s: usize, v: usize| count as f64 * s as f64 * v as f64 * (s + v) as f64;
        let (v_pair, v_all) = (
            svec(n) + 2 * per_rule,
            svec(n).saturating_add(p.saturating_mul(per_rule)),
        );
        let cone_work = block(pairs, svec(d), v_pair)
            + block(self.robust, svec(d), v_all)
            + if self.sampled {
                block(pairs, svec(2 * n + extra), v_pair)
                    + block(self.robust, svec(2 * n + extra), v_all)
            } else {
                0.0
            }
            + if self.bandwidth {
                block(pairs, svec(n + extra), v_pair) + block(self.robust, svec(n + extra), v_all)
            } else {
                0.0
            }
            + if ff_cones > 0 {
                let s = svec(n + self.inputs + extra);
                block(pairs, s, v_pair) + block(self.robust, s, v_all)
            } else {
                0.0
            };
        SdpSize {
            variables,
            cone_work,
            cones: (1 + invariance)
                .saturating_add(model)
                .saturating_add(sampled_cones)
                .saturating_add(bandwidth_cones)
                .saturating_add(ff_cones)
                .saturating_add(tendon)
                .saturating_add(gain),
            rows,
            nonzeros,
        }
    }
}

/// What the SDP decides.
#[derive(Debug, Clone, Copy)]
pub enum Mode<'a> {
    /// Decide `X`, `M_j` and (unless `A_r = 0`) `N_j`.
    Design,
    /// Gains fixed: decide `X` and the margin `t`, maximising `t`.
    Certify {
        /// `F_j` (`t x t`), one per rule.
        f: &'a [Dense],
        /// `K_j` (`t x t`), one per rule with integral action; empty without.
        k: &'a [Dense],
        /// `G_j` (`t x t`), one per rule.
        g: &'a [Dense],
        /// Upper bound on `X` (normalises the margin, which otherwise grows with `X`).
        x_max: f64,
    },
}

/// Settings of the solve, recorded in every gains file. Built like Clarabel's own:
/// `SolveSettings::default().max_iter(100)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolveSettings {
    /// Clarabel iteration limit.
    pub max_iter: u32,
    /// Clarabel absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Clarabel relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Clarabel feasibility tolerance.
    pub tol_feas: f64,
    /// Clarabel absolute infeasibility tolerance.
    pub tol_infeas_abs: f64,
    /// Clarabel relative infeasibility tolerance.
    pub tol_infeas_rel: f64,
    /// The design is solved with margins `eps * margin_factor`, so that the solver's
    /// residuals cannot eat the margins the independent check demands.
    pub margin_factor: f64,
    /// `objective = "max-decay"`: the bisection stops when the bracket `[lo, hi]` of the
    /// largest decay rate has `hi - lo <= decay_rel_tol * lo`.
    #[serde(default = "default_decay_rel_tol")]
    pub decay_rel_tol: f64,
}

fn default_decay_rel_tol() -> f64 {
    1e-2
}

impl Default for SolveSettings {
    fn default() -> Self {
        SolveSettings {
            max_iter: 200,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            tol_infeas_abs: 1e-8,
            tol_infeas_rel: 1e-8,
            margin_factor: 1.001,
            decay_rel_tol: default_decay_rel_tol(),
        }
    }
}

impl SolveSettings {
    /// Sets the iteration limit.
    pub fn max_iter(mut self, v: u32) -> Self {
        self.max_iter = v;
        self
    }

    /// Sets the relative tolerance of the max-decay bisection.
    pub fn decay_rel_tol(mut self, v: f64) -> Self {
        self.decay_rel_tol = v;
        self
    }

    /// Sets the margin factor.
    pub fn margin_factor(mut self, v: f64) -> Self {
        self.margin_factor = v;
        self
    }

    /// Clarabel's settings; a setting Clarabel rejects is an error, never a silent fall
    /// back to its defaults (which the gains file would then misrecord).
    fn clarabel(&self) -> Result<DefaultSettings<f64>, SolverRejected> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.tol_gap_abs)
            .tol_gap_rel(self.tol_gap_rel)
            .tol_feas(self.tol_feas)
            .tol_infeas_abs(self.tol_infeas_abs)
            .tol_infeas_rel(self.tol_infeas_rel)
            .max_threads(1)
            .build()
            .map_err(|e| SolverRejected(format!("settings: {e}")))
    }
}

/// Where each unknown lives in Clarabel's `x`: `X` (its upper triangle by columns), then
/// every `M_j` (`t x n`, row-major), then every `N_j` (`t x t`).
#[derive(Debug, Clone, Copy)]
struct Layout {
    rules: usize,
    /// Whether the `eta_r` block (and, in design mode, `N_j`) is present.
    coupled: bool,
    /// The task size `t`.
    t: usize,
    /// The state dimension `n`.
    n: usize,
}

impl Layout {
    /// `X` entry `(r, c)`.
    fn x(r: usize, c: usize) -> usize {
        let (r, c) = if r <= c { (r, c) } else { (c, r) };
        c * (c + 1) / 2 + r
    }

    /// `X`'s variables; the margin `t` of certify mode comes next.
    fn x_vars(&self) -> usize {
        svec(self.n)
    }

    fn m(&self, j: usize, r: usize, c: usize) -> usize {
        self.x_vars() + self.t * self.n * j + self.n * r + c
    }

    fn n(&self, j: usize, r: usize, c: usize) -> usize {
        let t = self.t;
        self.x_vars() + t * self.n * self.rules + t * t * j + t * r + c
    }

    fn design_vars(&self) -> usize {
        let t = self.t;
        self.x_vars() + self.rules * (t * self.n + if self.coupled { t * t } else { 0 })
    }
}

/// The assembled SDP, ready for Clarabel.
pub struct Sdp {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    layout: Layout,
    certify: bool,
    /// `g = gamma^2` (min-gain).
    gain_var: Option<usize>,
}

impl Sdp {
    /// Number of decision variables.
    pub fn variables(&self) -> usize {
        self.q.len()
    }

    /// Number of PSD cones.
    pub fn cones(&self) -> usize {
        self.cones.len()
    }

    /// Rows of `A x + s = b`.
    pub fn rows(&self) -> usize {
        self.b.len()
    }

    /// Nonzeros of `A`.
    pub fn nonzeros(&self) -> usize {
        self.a.nnz()
    }

    /// Whether the `eta_r` block is present (false when `A_r = 0` and `N_j = 0`).
    pub fn coupled(&self) -> bool {
        self.layout.coupled
    }
}

/// What Clarabel returned, decoded.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's own solve time (s).
    pub solve_time: f64,
    /// `X` (`n x n`).
    pub x: Dense,
    /// `M_j` (`t x n`; design mode; empty when certifying).
    pub m: Vec<Dense>,
    /// `N_j` (`t x t`; design mode; zero when dropped).
    pub n: Vec<Dense>,
    /// The margin `t` (certify mode).
    pub t: Option<f64>,
    /// `gamma^2`, the solver's optimum (min-gain).
    pub gamma2: Option<f64>,
}

/// Clarabel rejected the settings or the problem data before solving (a bug of arcsynth's
/// if it happens).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRejected(pub String);

impl std::fmt::Display for SolverRejected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Clarabel rejected the problem: {}", self.0)
    }
}

impl std::error::Error for SolverRejected {}

/// Solves the SDP with Clarabel.
pub fn solve(sdp: &Sdp, settings: &SolveSettings) -> Result<Solution, SolverRejected> {
    // Clarabel's PSD cones call BLAS and LAPACK symbols that `linalg` defines.
    linalg::link();
    let mut solver = DefaultSolver::new(
        &sdp.p,
        &sdp.q,
        &sdp.a,
        &sdp.b,
        &sdp.cones,
        settings.clarabel()?,
    )
    .map_err(|e| SolverRejected(e.to_string()))?;
    solver.solve();
    let sol = &solver.solution;
    let v = &sol.x;
    let lay = sdp.layout;
    let x = Dense::from_fn(lay.n, lay.n, |r, c| v[Layout::x(r, c)]);
    let (m, n, t) = if sdp.certify {
        (Vec::new(), Vec::new(), Some(v[lay.x_vars()]))
    } else {
        let t = lay.t;
        let m = (0..lay.rules)
            .map(|j| Dense::from_fn(t, lay.n, |r, c| v[lay.m(j, r, c)]))
            .collect();
        let n = (0..lay.rules)
            .map(|j| {
                Dense::from_fn(
                    t,
                    t,
                    |r, c| {
                        if lay.coupled { v[lay.n(j, r, c)] } else { 0.0 }
                    },
                )
            })
            .collect();
        (m, n, None)
    };
    Ok(Solution {
        status: sol.status,
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        x,
        m,
        n,
        t,
        gamma2: sdp.gain_var.map(|g| v[g]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Problem {
        Problem {
            b: vec![Dense::from_mat3(&[
                [1.0, 0.0, 0.0],
                [0.0, 2.0, 0.0],
                [0.0, 0.0, 0.5],
            ])],
            b_r: Dense::from_rows(&[vec![0.001], vec![0.0], vec![-0.002]]),
            sigma1: 0.1,
            sigma2: 0.1,
            ..Problem::default()
        }
    }

    #[test]
    fn sizes_follow_the_reduction() {
        let mut prob = tiny();
        prob.b.push(prob.b[0].clone());
        let s = build(&prob, Mode::Design, &SolveSettings::default());
        assert_eq!(s.variables(), 6 + 9 * 2);
        assert_eq!(s.cones(), 1 + 3);
        assert!(!s.coupled());
        assert_eq!(s.b.len(), 6 + 3 * 10);
        prob.a_r.set(0, 1, 0.1);
        let s = build(&prob, Mode::Design, &SolveSettings::default());
        assert_eq!(s.variables(), 6 + 18 * 2);
        assert!(s.coupled());
        assert_eq!(s.b.len(), 6 + 3 * 28);
    }

    /// The size counted before building is the size built, for every family of conditions.
    #[test]
    fn counted_size_is_built_size() {
        let settings = SolveSettings::default();
        for mask in 0u32..512 {
            let mut prob = tiny();
            let rules = 1 + (mask % 3) as usize;
            for k in 1..rules {
                let mut b = prob.b[0].clone();
                b.set(0, 1, 0.1 * k as f64);
                prob.b.push(b);
            }
            let bit = |k: u32| mask & (1 << k) != 0;
            if bit(2) {
                prob.a_r.set(0, 0, -0.1);
            }
            if bit(3) {
                prob.sample_period = Some(0.025);
            }
            if bit(4) {
                prob.model_error_bound = Some(0.05);
            }
            if bit(5) {
                prob.robust = (0..3)
                    .map(|k| RobustPoint {
                        eta: [0.0, 0.0, 0.1 * f64::from(k)],
                        w: vec![1.0 / rules as f64; rules],
                        b: prob.b[0].clone(),
                    })
                    .collect();
            }
            if bit(6) {
                prob.decay = 0.1;
                prob.envelope = Some(Envelope {
                    initial_error: 0.005,
                    reference_input: 1.0,
                    reference_reach: 0.2,
                });
                prob.max_tendon_speed = Some(vec![0.3; 3]);
                prob.objective = Objective::MinGain;
            }
            prob.integral = bit(7);
            if bit(1) && bit(0) {
                prob.max_bandwidth = Some(20.0);
            }
            if bit(8) {
                prob.feedforward =
                    vec![Dense::from_fn(3, 1, |r, _| 1e-3 * (r as f64 + 1.0)); rules];
            }
            let sdp = build(&prob, Mode::Design, &settings);
            let size = Dims::of(&prob).size();
            assert_eq!(size.variables, sdp.variables(), "mask {mask}");
            assert_eq!(size.cones, sdp.cones(), "mask {mask}");
            assert_eq!(size.rows, sdp.rows(), "mask {mask}");
            assert!(
                size.nonzeros >= sdp.nonzeros(),
                "mask {mask}: {} < {}",
                size.nonzeros,
                sdp.nonzeros()
            );
        }
    }

    #[test]
    fn svec_layout_is_clarabels() {
        // X - eps1 I: b holds -eps1 on the diagonal, A = -I scaled by sqrt 2 off the diagonal.
        let s = build(
            &tiny(),
            Mode::Design,
            &SolveSettings::default().margin_factor(1.0),
        );
        assert_eq!(&s.b[..6], &[-1e-3, 0.0, -1e-3, 0.0, 0.0, -1e-3]);
        for (row, k) in (0..6).map(|k| (k, k)) {
            let diag = [0, 2, 5].contains(&row);
            let want = if diag {
                -1.0
            } else {
                -std::f64::consts::SQRT_2
            };
            let col = &s.a.rowval[s.a.colptr[k]..s.a.colptr[k + 1]];
            let pos = col.iter().position(|&r| r == row).unwrap();
            assert_eq!(s.a.nzval[s.a.colptr[k] + pos], want);
        }
    }
}
