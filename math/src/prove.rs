//! The prover: every condition a design claims, proved on the whole workspace box by
//! branch and bound over sub-boxes, not sampled on a grid (docs/certification.md, "The
//! prover").
//!
//! On a box, [`enclose`] computes `J(eta)` and the rule weights, hence the blended gains
//! (widened by the module's stated arithmetic error, [`Target::gain_error`]), and
//! [`reduced`] the 3 x 3 matrix of each condition after its exact Schur reduction, all as
//! third-order Taylor models in the offset from the box's centre ([`model::Model`]:
//! polynomial coefficients carried exactly, so that the near-cancellation in the closed
//! loop `J F` survives, and every rounding and truncation in a remainder). A condition is
//! proved on the box when [`imat::positive_definite`] says every matrix of the resulting
//! enclosure is, at each of the box's corners (`Prover::proved_on`: Weyl's inequality and
//! Sylvester's criterion, rigorous). A box with conditions left is checked at its centre:
//! where one fails there, the centre is a counterexample and the box is not split further;
//! otherwise the box is halved across its longest side in metres (the memberships' widths
//! and the arc's curvature are lengths) until every side is at most
//! [`ProofSettings::min_width`] of the workspace's, below which it counts as unproved.
//! Larger boxes go first. Conditions proved on a box hold on its halves, so only the rest
//! are carried down. Nothing here uses the solver or a grid.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-safe tests, see `crate::interval`
#![allow(clippy::needless_range_loop)] // 3 x 3 matrix loops read as the math does

pub mod arm;
pub mod augmented;
pub mod chain;
pub mod enclose;
pub mod imat;
pub mod mode;
pub mod model;
pub mod nmat;
pub mod num;
pub mod quadratic;
pub mod reduced;
pub mod search;

use serde::{Deserialize, Serialize};

use crate::dense::Dense;
use crate::interval::Interval;
use crate::lmi::Problem;
use crate::mat3::{self, Mat3};
use crate::membership::RuleBase;
use enclose::{Box3, Kinematics};
use imat::{IMat3, M3};
use model::Model;
use num::Num;
use reduced::Reduced;
pub use search::PARTS;
use search::{BoxProver, branch_and_bound};

/// The blended-gain error a proof covers for an f32 module: every entry of the gains the
/// module applies is within `GAIN_ERROR_F32 * sum_j w_j |F_j|` of the exact blend of its
/// own gains (and the same for `G`). `tests/tests/equivalence.rs` measures the module
/// against it at 10,000 points per shipped spec (sampled evidence, not a proof: the f32
/// module's own `exp` and rounding are not modelled here).
pub const GAIN_ERROR_F32: f64 = 4e-6;

/// The same for an f64 module.
pub const GAIN_ERROR_F64: f64 = 1e-14;

/// What is proved: plain data, no spec.
#[derive(Debug, Clone, Copy)]
pub struct Target<'a> {
    /// The levels, decay rate and sample period (its fuzzy local models are not used: the
    /// plant here is the manipulator's own `J(eta)`).
    pub problem: &'a Problem,
    /// The section's map to the commands' coordinates, whose `J(eta) = (d eta / d (l, a, b))
    /// T^-1` is the plant ([`crate::kinematics::Manipulator::command_map`] for the paper's
    /// section).
    pub plant: crate::kinematics::CommandMap,
    /// The memberships.
    pub rules: &'a RuleBase,
    /// The workspace box, `[lo, hi]` per axis.
    pub workspace: [[f64; 2]; 3],
    /// Model-error vertices `D_k` (the plant is `J(eta) + D_k`); empty for none.
    pub vertices: &'a [Mat3],
    /// The Lyapunov matrix: 3 x 3, or 6 x 6 with integral action.
    pub x: &'a Dense,
    /// `F_j`, as the module holds them.
    pub f: &'a [Mat3],
    /// `K_j`, as the module holds them, with integral action (empty without).
    pub k: &'a [Mat3],
    /// `G_j`, as the module holds them.
    pub g: &'a [Mat3],
    /// The module's blended-gain error, relative ([`GAIN_ERROR_F32`]).
    pub gain_error: f64,
    /// The module's blended-gain errors, absolute, entry by entry for `F` and `G` (a
    /// fixed-point module's weights and roundings; an integer module has no `K`).
    pub gain_error_abs: [Mat3; 2],
    /// The module's float type the gains were taken in (`"f32"`, `"f64"`), for the report.
    pub precision: &'a str,
}

/// How far the prover goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProofSettings {
    /// Boxes whose every side is at most this fraction of the workspace's are not split.
    pub min_width: f64,
    /// At most this many boxes are examined; the rest count as unproved.
    pub max_boxes: usize,
    /// The newest box first (depth first) rather than the largest: within a budget too
    /// small for all of the box, the proved share then grows with the boxes examined (in
    /// 6 dimensions breadth first proves almost nothing until the budget reaches the depth
    /// boxes are proved at), where the largest first finds counterexamples anywhere before
    /// the budget runs out. The same result either way when the budget suffices.
    pub depth_first: bool,
}

impl Default for ProofSettings {
    /// `min_width = 1/2048`, `max_boxes = 2,000,000`, largest boxes first.
    fn default() -> Self {
        ProofSettings {
            min_width: 1.0 / 2048.0,
            max_boxes: 2_000_000,
            depth_first: false,
        }
    }
}

/// A point where a condition fails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Counterexample {
    /// The tip position.
    #[serde(deserialize_with = "crate::exact::de")]
    pub point: [f64; 3],
    /// For an arm of several sections, every section's end in the frame of its base (`3 S`
    /// values, the prover's coordinates); `point` is then the tip in the base frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ends: Vec<f64>,
    /// The model-error vertex, numbered from 1 (0 without vertices).
    pub vertex: usize,
    /// The condition that fails there.
    pub condition: String,
    /// Its margin there, in the grid reports' units (negative): `-eps2 - lambda_max(2 Xi)`,
    /// or `lambda_min(Phi) - eps2` for the sampled-data condition.
    pub margin: f64,
}

/// The prover's report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Proof {
    /// Share of the workspace's volume on which every condition is proved (1.0 exactly
    /// when nothing is left).
    pub proved_fraction: f64,
    /// Boxes examined.
    pub boxes: usize,
    /// The conditions proved, each for every model-error vertex.
    pub conditions: Vec<String>,
    /// Boxes whose centre fails a condition.
    pub counterexample_boxes: usize,
    /// Boxes at the smallest width, or beyond the box budget, neither proved nor failing
    /// at their centre.
    pub unproved_boxes: usize,
    /// The worst counterexamples: the [`MAX_COUNTEREXAMPLES`] centres with the smallest
    /// eigenvalue relative to the matrix's scale, each failing condition listed, smallest
    /// margin first.
    pub counterexamples: Vec<Counterexample>,
    /// The centres of the unproved boxes (at the smallest width) where the smallest
    /// eigenvalue relative to the matrix's scale is least: up to [`MAX_COUNTEREXAMPLES`],
    /// least first. Every condition holds there, with the least margin: where a design is
    /// weakest among the places not proved.
    #[serde(default)]
    pub unproved_points: Vec<[f64; 3]>,
    /// The relative blended-gain error covered.
    pub gain_error: f64,
    /// The largest absolute blended-gain error covered (fixed point; the proof covers
    /// each entry's own).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub gain_error_abs: f64,
    /// The precision of the module whose gains were proved (`"f32"`: rounded to f32).
    pub precision: String,
    /// Whether the box budget ran out.
    pub budget_exhausted: bool,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Proof {
    /// The share proved as a percentage for reports, with two decimals (`100.00` when all
    /// of it is, at most `99.99` otherwise), or three significant digits below 1 % (a partial
    /// proof never reads as a complete one, nor a small one as none).
    pub fn percent(&self) -> String {
        let p = 100.0 * self.proved_fraction;
        if self.proved_fraction >= 1.0 {
            "100.00".to_string()
        } else if p >= 1.0 || p == 0.0 {
            format!("{:.2}", p.min(99.99))
        } else {
            let decimals = (2.0 - p.log10().floor()).clamp(2.0, 12.0) as usize;
            format!("{p:.decimals$}")
        }
    }
}

/// Counterexamples a report keeps.
pub const MAX_COUNTEREXAMPLES: usize = 16;

/// Why nothing could be proved.
#[derive(Debug, Clone, PartialEq)]
pub enum ProofError {
    /// A condition the prover does not cover.
    Unsupported(String),
    /// The generated module's gains could not be made (a fixed-point design the
    /// generator refused).
    Module(String),
    /// The design's constant part fails (`X` not positive definite, `T^-1` not enclosed).
    Invalid(String),
}

impl std::fmt::Display for ProofError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProofError::Unsupported(s) => write!(f, "the prover does not cover {s}"),
            ProofError::Invalid(s) => write!(f, "nothing can be proved: {s}"),
            ProofError::Module(s) => write!(f, "the module's gains cannot be made: {s}"),
        }
    }
}

impl std::error::Error for ProofError {}

/// One condition at one vertex: bit `k * kinds + kind` of a box's pending mask.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Theorem1,
    Sampled,
    /// The ellipsoid's invariance with feedforward (eq. FF4).
    Invariance,
}

impl Kind {
    /// The condition's name, as the reports give it.
    fn name(self, problem: &Problem) -> String {
        let grid = crate::verify::grid_conditions(problem);
        match self {
            Kind::Theorem1 => grid[0].clone(),
            Kind::Sampled => grid.get(1).cloned().unwrap_or_default(),
            Kind::Invariance => INVARIANCE.to_string(),
        }
    }
}

/// The name of eq. FF4's condition in reports.
pub const INVARIANCE: &str = "the ellipsoid's invariance under the reference input (eq. FF4)";

/// The names of the conditions a proof covers for `problem`, as the grid reports name them.
pub fn condition_names(problem: &Problem) -> Vec<String> {
    let mut names = crate::verify::grid_conditions(problem);
    if problem.ff_invariance() {
        names.push(INVARIANCE.to_string());
    }
    names.push(floor_name(problem));
    if let Some(delta) = problem.model_error_bound.filter(|d| *d > 0.0) {
        names.push(format!(
            "the above for every model error ||dJ||_2 <= {delta} added to J(eta) + D_k"
        ));
    }
    names
}

/// The floor condition's name: `X >= x I`, or `X >= diag(x I, eps1 I)` with integral
/// action ([`Problem::x_floor_diag`]).
fn floor_name(problem: &Problem) -> String {
    match problem.x_floor_diag(1.0).get(problem.task()) {
        Some(z) => format!("X >= diag({} I, {z} I)", problem.x_floor()),
        None => format!("X >= {} I", problem.x_floor()),
    }
}

/// What every box shares.
struct Shared<'a> {
    target: Target<'a>,
    /// Whether `A_r != 0` or some `G_j != 0` (else `C = 0` exactly).
    coupled: bool,
    /// Whether the weights sum to 1 exactly ([`RuleBase::is_partition_of_unity`]).
    unity: bool,
    kin: Kinematics,
    red: Reduced,
    kinds: Vec<Kind>,
    /// The model-error vertices `D_k` (one zero offset without any).
    offsets: Vec<Mat3>,
    /// `L`, `X` (`X11` with integral action), `L'` ([`Reduced::congruence`]).
    congruence: (Mat3, Mat3, Mat3),
    /// Whether the design has integral action (gains `K_j`).
    integral: bool,
    /// The feedforward `L_j` as 3 x 3 matrices (columns past `m` zero); empty for none.
    l3: Vec<Mat3>,
}

/// Scratch space of one number type, allocated once per proof.
struct Scratch<T> {
    grades: [Vec<T>; 3],
    w: Vec<T>,
    /// One blend coefficient per rule.
    coef: Vec<Interval>,
    /// One reduced matrix per condition (`None`: not pending, or not reducible).
    out: Vec<Option<M3<T>>>,
}

impl<T: Num> Scratch<T> {
    fn new(rules: &RuleBase, conditions: usize) -> Self {
        Scratch {
            grades: enclose::grade_space(rules),
            w: vec![T::constant(Interval::ZERO); rules.len()],
            coef: vec![Interval::ZERO; rules.len()],
            out: vec![None; conditions],
        }
    }
}

impl Shared<'_> {
    fn conditions(&self) -> usize {
        self.kinds.len() * self.offsets.len()
    }

    /// The radii of the module's gain error over the box: `gain_error sum_j w_j |F_j|`
    /// entrywise (and for `G`, `K`), with the weights enclosed over the box.
    fn gain_radius(&self, s: &mut Scratch<Interval>, b: &Box3) -> [IMat3; 4] {
        enclose::weights(self.target.rules, b, &mut s.grades, &mut s.w);
        let radius =
            |gains: &[Mat3], abs: &Mat3| gain_radius(&s.w, gains, self.target.gain_error, abs);
        let [abs_f, abs_g] = &self.target.gain_error_abs;
        [
            radius(self.target.f, abs_f),
            radius(self.target.g, abs_g),
            radius(self.target.k, &mat3::ZERO),
            radius(&self.l3, &mat3::ZERO),
        ]
    }

    /// The reduced matrix of every pending condition over `b` into `s.out`, with the
    /// gains `sum_j w_j F_j + D` for every `|D| <= radius` (a constant set: each of its
    /// members is within the models' remainders).
    ///
    /// When the weights sum to 1 exactly ([`RuleBase::is_partition_of_unity`]) the blend
    /// is written `F~ + sum_j w_j (F_j - F~)`, `F~` the float blend at the box's centre:
    /// the same function, but the weights' remainders (whose sum's is not that of the
    /// constant 1) multiply the gains' differences, not the gains.
    ///
    /// With `ball`, and a norm-bound model error stated, each matrix is lowered by the most
    /// any such error can take from it ([`Reduced::ball_losses`]); without, it is the one at
    /// `dJ = 0`, a member of the ball (the centre checks: a failure there is real).
    fn evaluate<T: Num>(
        &self,
        s: &mut Scratch<T>,
        b: &[T; 3],
        radius: &[IMat3; 4],
        pending: u64,
        ball: bool,
    ) {
        enclose::weights(self.target.rules, b, &mut s.grades, &mut s.w);
        let unity = self.unity;
        let (w, coef) = (&s.w, &mut s.coef);
        let mut blend = |gains: &[Mat3], rad: &IMat3| blend(w, coef, gains, rad, unity);
        let f = blend(self.target.f, &radius[0]);
        let k = if self.integral {
            blend(self.target.k, &radius[2])
        } else {
            [[T::constant(Interval::ZERO); 3]; 3]
        };
        // A_r = 0 designs have G = 0 exactly: no blend (and no coupling term) to enclose.
        let g = if self.coupled {
            blend(self.target.g, &radius[1])
        } else {
            [[T::constant(Interval::ZERO); 3]; 3]
        };
        // With feedforward, L(eta) = sum_j w_j L_j (as 3 x 3, columns past m zero).
        let lff = if self.l3.is_empty() {
            [[T::constant(Interval::ZERO); 3]; 3]
        } else {
            blend(&self.l3, &radius[3])
        };
        let j = self.kin.jacobian(b);
        // A~ = L (J + D_k) F X L' = L J (F X L') + (L D_k) (F X L'): one product of two
        // varying matrices for all vertices; the same for each right factor P_i.
        let l = &self.congruence.0;
        let p = self.red.factors(&f, &k);
        let mut lj = p;
        for (out, pi) in lj.m.iter_mut().zip(p.as_slice()) {
            *out = imat::mul_point_left(l, &imat::mul(&j, pi));
        }
        let kinds = self.kinds.len();
        for (k, d) in self.offsets.iter().enumerate() {
            let first = k * kinds;
            if pending >> first & ((1u64 << kinds) - 1) == 0 {
                s.out[first..first + kinds].fill(None);
                continue;
            }
            let mut lb = lj;
            if !mat3::is_zero(d) {
                for (out, pi) in lb.m.iter_mut().zip(p.as_slice()) {
                    let dp = imat::mul_point_left(l, &imat::mul_point_left(d, pi));
                    *out = imat::add(out, &dp);
                }
            }
            let lb = lb.as_slice();
            let bg = if self.coupled {
                imat::mul(&imat::add(&j, &imat::constant(&imat::point(d))), &g)
            } else {
                g
            };
            let bl = if self.l3.is_empty() {
                lff
            } else {
                imat::mul(&imat::add(&j, &imat::constant(&imat::point(d))), &lff)
            };
            let losses = match self.target.problem.model_error_bound {
                Some(delta) if ball && delta > 0.0 => {
                    let (g_norm, c0_norm) = if self.coupled {
                        let a_r =
                            imat::constant(&imat::point(&self.target.problem.a_r.block3(0, 0)));
                        (
                            reduced::norm_bound(&g),
                            reduced::norm_bound(&imat::sub(&bg, &a_r)),
                        )
                    } else {
                        (0.0, 0.0)
                    };
                    let (s1, s2) = self
                        .red
                        .ball_losses(delta, p.as_slice(), lb, g_norm, c0_norm);
                    [s1, s2]
                }
                _ => [0.0; 2],
            };
            for (q, kind) in self.kinds.iter().enumerate() {
                let c = first + q;
                s.out[c] = if pending & (1u64 << c) == 0 {
                    None
                } else {
                    let (m, loss) = match kind {
                        Kind::Theorem1 => (Some(self.red.theorem1(lb, &bg, &bl)), losses[0]),
                        Kind::Sampled => (self.red.sampled(lb), losses[1]),
                        Kind::Invariance => (self.red.invariance(lb, &bl), losses[0]),
                    };
                    m.map(|mut m| {
                        if loss > 0.0 {
                            for (k, row) in m.iter_mut().enumerate() {
                                row[k] = row[k] - T::constant(Interval::point(loss));
                            }
                        }
                        m
                    })
                };
            }
        }
    }
}

/// The radii of a module's gain error over a box, the weights `w` enclosed there:
/// `rel sum_j w_j |G_j| + abs` entrywise, rounded up.
fn gain_radius(w: &[Interval], gains: &[Mat3], rel: f64, abs: &Mat3) -> IMat3 {
    let mut out = imat::ZERO;
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let mag = w.iter().zip(gains).fold(Interval::ZERO, |acc, (wj, gj)| {
                acc + Interval::point(wj.mag()) * gj[r][c].abs()
            });
            *v = Interval::symmetric((mag * rel + Interval::point(abs[r][c])).hi);
        }
    }
    out
}

/// The blend `sum_j w_j G_j + D`, `|D| <= rad`, of the weights `w` (`coef` scratch, one per
/// rule). When the weights sum to 1 exactly (`unity`) it is written `G~ + sum_j w_j (G_j -
/// G~)`, `G~` the float blend at the centre: the same function, but the weights' remainders
/// (whose sum's is not that of the constant 1) multiply the gains' differences.
fn blend<T: Num>(
    w: &[T],
    coef: &mut [Interval],
    gains: &[Mat3],
    rad: &IMat3,
    unity: bool,
) -> M3<T> {
    let centre = if unity {
        w.iter().zip(gains).fold(mat3::ZERO, |acc, (wj, gj)| {
            mat3::add_scaled(&acc, wj.centre().mid(), gj)
        })
    } else {
        mat3::ZERO
    };
    [0, 1, 2].map(|r| {
        [0, 1, 2].map(|c| {
            let bar = Interval::point(centre[r][c]);
            for (k, gk) in coef.iter_mut().zip(gains) {
                *k = Interval::point(gk[r][c]) - bar;
            }
            T::lincomb(w, coef) + T::constant(rad[r][c] + bar)
        })
    })
}

/// A feedforward `L_j` (3 x m, m <= 3) as a 3 x 3 matrix, the columns past `m` zero.
fn padded(l: &Dense) -> Mat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| if c < l.cols() { l.at(r, c) } else { 0.0 }))
}

/// Everything a box evaluation needs, allocated once per proof.
struct Prover<'a> {
    shared: Shared<'a>,
    /// Plain intervals: gain radii, and the centre checks.
    plain: Scratch<Interval>,
    /// Taylor models over a box.
    model: Scratch<Model>,
}

impl Prover<'_> {
    fn conditions(&self) -> usize {
        self.shared.conditions()
    }

    /// Which of the `pending` conditions hold on the whole box (a bit mask): every reduced
    /// matrix as a Taylor model over the box ([`model::Model`]), decided by [`decided_on`].
    fn proved_on(&mut self, b: &Box3, centre: &[f64; 3], pending: u64) -> u64 {
        let radius = self.shared.gain_radius(&mut self.plain, b);
        let tb = Model::variables(b.map(|v| v.lo), *centre, b.map(|v| v.hi));
        self.shared
            .evaluate(&mut self.model, &tb, &radius, pending, true);
        decided_on(&self.model.out, b, centre)
    }

    /// The pending conditions that fail at the point `eta` with the module's nominal gains
    /// (float eigenvalues of the reduced matrix there: a finding, not a proof), and the
    /// smallest eigenvalue of a pending condition relative to its matrix's scale.
    fn check_at(&mut self, eta: &[f64; 3], pending: u64) -> (u64, f64) {
        let c = eta.map(Interval::point);
        self.shared
            .evaluate(&mut self.plain, &c, &[imat::ZERO; 4], pending, false);
        failing_among(&self.plain.out)
    }
}

/// Which of the reduced matrices `out` (Taylor models over the box `b` about `centre`; `None`:
/// not pending) are proved positive definite on the whole box, as a bit mask. Entrywise
/// `P(eta) = C0 + sum_k D_k t_k + Q(t) + E`, `t = eta - c`, with `Q` the terms of degree 2
/// and 3 and `|E| <= rem`: `Q(t) + E` lies in a constant interval matrix over the box, and
/// `C0 + sum_k D_k t_k` is affine in `t`, so over the box a convex combination of its values
/// at the 8 vertices. If at each vertex every symmetric matrix within the constant part is
/// positive definite ([`imat::positive_definite`]), so is every convex combination, hence
/// every `P(eta)` on the box. (The upper triangle's models are used for both triangles: the
/// true matrix is symmetric.)
fn decided_on(out: &[Option<M3<Model>>], b: &Box3, centre: &[f64; 3]) -> u64 {
    let off = [0, 1, 2]
        .map(|k| [b[k].lo, b[k].hi].map(|e| Interval::point(e) - Interval::point(centre[k])));
    let mut proved = 0u64;
    for (i, p) in out.iter().enumerate() {
        let Some(p) = p else { continue };
        // Per entry (the upper triangle's): the constant and linear coefficients, and
        // the range of the rest over the box.
        let mut parts = [[(0.0, [0.0; 3], Interval::ZERO); 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let e = if r <= c { &p[r][c] } else { &p[c][r] };
                parts[r][c] = (e.c[0], [e.c[1], e.c[2], e.c[3]], e.nonlinear());
            }
        }
        let vertex_holds = |v: usize| {
            let t = [0, 1, 2].map(|k| off[k][(v >> k) & 1]);
            let m = parts.map(|row| {
                row.map(|(c0, lin, rest)| {
                    (0..3).fold(Interval::point(c0), |acc, k| acc + t[k] * lin[k]) + rest
                })
            });
            imat::positive_definite(&m)
        };
        if (0..8).all(vertex_holds) {
            proved |= 1u64 << i;
        }
    }
    proved
}

/// The float verdict at a point from the reduced matrices `out` (point intervals; `None`:
/// not pending): the conditions whose matrix has a negative eigenvalue (relative to its
/// scale, beyond `-1e-9`), and the least relative eigenvalue.
fn failing_among<T: Num>(out: &[Option<M3<T>>]) -> (u64, f64) {
    let (mut failing, mut worst) = (0u64, f64::INFINITY);
    for (i, p) in out.iter().enumerate() {
        let Some(p) = p else { continue };
        let m = imat::mid_symmetric(&p.map(|row| row.map(T::value)));
        let lmin = imat::lambda_min_sym(&m) / mat3::max_abs(&m).max(1.0);
        if !(lmin > -1e-9) {
            failing |= 1u64 << i;
        }
        worst = if lmin.is_nan() { lmin } else { worst.min(lmin) };
    }
    (failing, worst)
}

impl BoxProver<3> for Prover<'_> {
    fn conditions(&self) -> usize {
        Prover::conditions(self)
    }
    fn proved_on(&mut self, b: &Box3, centre: &[f64; 3], pending: u64) -> u64 {
        Prover::proved_on(self, b, centre, pending)
    }
    fn check_at(&mut self, eta: &[f64; 3], pending: u64) -> (u64, f64) {
        Prover::check_at(self, eta, pending)
    }
}

/// Proves every condition `target.problem` claims with the true `J(eta) + D_k` on the whole
/// workspace box (see the module docs); `settings` bound the work. The workspace is cut
/// into [`PARTS`] parts (halving its longest side in metres), each with an equal share of
/// the box budget, proved on as many threads as the machine offers: the same result on any
/// machine.
pub fn prove(target: &Target<'_>, settings: &ProofSettings) -> Result<Proof, ProofError> {
    let prover = setup(target)?;
    let all = branch_and_bound(|| setup(target), target.workspace, settings)?;
    Ok(Proof {
        proved_fraction: all.fraction(),
        boxes: all.boxes,
        conditions: condition_names(target.problem),
        counterexample_boxes: all.failing,
        unproved_boxes: all.unproved,
        counterexamples: counterexamples(target, &prover, &all.found),
        unproved_points: all.weak.iter().map(|w| w.1).collect(),
        gain_error: target.gain_error,
        gain_error_abs: target
            .gain_error_abs
            .iter()
            .flatten()
            .flatten()
            .fold(0.0, |m: f64, v| m.max(*v)),
        precision: target.precision.to_string(),
        budget_exhausted: all.exhausted,
    })
}

/// Which conditions fail at the point `eta` by the prover's own reduced matrices, with the
/// module's nominal gains and `dJ = 0` (float eigenvalues, the check the prover makes at a
/// box's centre: a finding, not a proof). One entry per model-error vertex and condition of
/// [`crate::verify::grid_conditions`], vertex by vertex. For comparing the exact reduction
/// with `synth::verify`'s full matrices (`tests/tests/prover.rs`).
pub fn failing_at(target: &Target<'_>, eta: &[f64; 3]) -> Result<Vec<bool>, ProofError> {
    let mut prover = setup(target)?;
    let n = prover.conditions();
    let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    let (bits, _) = prover.check_at(eta, all);
    Ok((0..n).map(|c| bits >> c & 1 == 1).collect())
}

/// The prover for `target`: kinematics and constant blocks enclosed, `X` proved positive
/// definite (at the level the problem asks) and, with a sample rate, `W`.
fn setup<'a>(target: &Target<'a>) -> Result<Prover<'a>, ProofError> {
    let problem = target.problem;
    if problem.task() != crate::lmi::N || problem.tendon_map.is_some() {
        return Err(ProofError::Unsupported(format!(
            "an arm of {} task coordinates and {} tendons yet (one section of three tendons)",
            problem.task(),
            problem.tendons()
        )));
    }
    let kin = Kinematics::new(&target.plant.t(), &target.plant.t_inv())
        .ok_or_else(|| ProofError::Invalid("T^-1 could not be enclosed".into()))?;
    let coupled = !problem.a_r_is_zero() || target.g.iter().any(|g| !mat3::is_zero(g));
    let red = Reduced::new(problem, target.x, coupled)
        .map_err(|e| ProofError::Invalid(e.0.to_string()))?;
    let integral = target.x.rows() == 6;
    if integral == target.k.is_empty() || (integral && target.k.len() != target.f.len()) {
        return Err(ProofError::Invalid(
            "a 6 x 6 X needs a K per rule, a 3 x 3 X none".into(),
        ));
    }
    let floor = problem.x_floor_diag(1.0);
    if integral {
        if !augmented::at_least(target.x, &floor) {
            return Err(ProofError::Invalid(format!(
                "{} does not hold",
                floor_name(problem)
            )));
        }
    } else {
        let x_lo = problem.x_floor();
        let mut shifted = *red.x();
        for (k, row) in shifted.iter_mut().enumerate() {
            row[k] = row[k] - Interval::point(x_lo);
        }
        if !imat::positive_definite(&shifted) {
            return Err(ProofError::Invalid(format!("X >= {x_lo} I does not hold")));
        }
    }
    if red.w().is_some_and(|w| !imat::positive_definite(w)) {
        return Err(ProofError::Invalid(
            "2X - eps2 I is not positive definite".into(),
        ));
    }
    let mut kinds = vec![Kind::Theorem1];
    if problem.sample_period.is_some() {
        kinds.push(Kind::Sampled);
    }
    let offsets = if target.vertices.is_empty() {
        vec![mat3::ZERO]
    } else {
        target.vertices.to_vec()
    };
    if !problem.feedforward.is_empty()
        && (problem.model_error_bound.is_some_and(|d| d > 0.0) || problem.inputs() > 3)
    {
        return Err(ProofError::Unsupported(
            "a feedforward of r with a norm-bound model error or more than 3 reference inputs yet"
                .into(),
        ));
    }
    if problem.ff_invariance() {
        kinds.push(Kind::Invariance);
    }
    if kinds.len() * offsets.len() > 64 {
        return Err(ProofError::Unsupported(format!(
            "more than 32 model-error vertices (found {})",
            offsets.len()
        )));
    }
    let conditions = kinds.len() * offsets.len();
    let congruence = red.congruence();
    Ok(Prover {
        shared: Shared {
            target: *target,
            coupled,
            unity: target.rules.is_partition_of_unity(),
            kin,
            red,
            kinds,
            offsets,
            congruence,
            integral,
            l3: problem.feedforward.iter().map(padded).collect(),
        },
        plain: Scratch::new(target.rules, conditions),
        model: Scratch::new(target.rules, conditions),
    })
}

/// The kept counterexamples, each condition that fails there with its margin recomputed
/// on the full matrices by `synth::verify` (in the grid reports' units).
fn counterexamples(
    target: &Target<'_>,
    prover: &Prover<'_>,
    found: &[(f64, [f64; 3], u64)],
) -> Vec<Counterexample> {
    let kinds = prover.shared.kinds.len();
    let mut out = Vec::new();
    for (_, eta, bits) in found {
        let w = target.rules.weights(eta);
        let (fb, gb) = (
            mat3::weighted_sum(&w, target.f),
            mat3::weighted_sum(&w, target.g),
        );
        let kb: Vec<Mat3> = if target.k.is_empty() {
            Vec::new()
        } else {
            vec![mat3::weighted_sum(&w, target.k)]
        };
        let Some(j) = target.plant.jacobian(eta) else {
            continue;
        };
        for c in 0..prover.conditions() {
            if bits & (1u64 << c) == 0 {
                continue;
            }
            let (k, q) = (c / kinds, c % kinds);
            let d = target.vertices.get(k).copied().unwrap_or(mat3::ZERO);
            let plant = mat3::add_scaled(&j, 1.0, &d);
            let one_rule = crate::verify::Loop::new(target.x, &[fb], &kb, &[gb]);
            let plant = crate::dense::Dense::from_mat3(&plant);
            let margins = crate::verify::point_margins(target.problem, &plant, &one_rule, &w);
            let kind = prover.shared.kinds[q];
            let margin = match kind {
                Kind::Theorem1 => margins.0,
                Kind::Sampled => margins.1.unwrap_or(f64::NAN),
                Kind::Invariance => margins.2.unwrap_or(f64::NAN),
            };
            out.push(Counterexample {
                point: *eta,
                ends: Vec::new(),
                vertex: if target.vertices.is_empty() { 0 } else { k + 1 },
                condition: kind.name(target.problem),
                margin,
            });
        }
    }
    out.sort_by(|a, b| a.margin.total_cmp(&b.margin));
    out
}

/// A deterministic stream of numbers in `[0, 1)` for the provers' tests.
#[cfg(test)]
pub(crate) fn stream(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod percent_tests {
    use super::Proof;

    fn share(f: f64) -> String {
        Proof {
            proved_fraction: f,
            boxes: 1,
            conditions: Vec::new(),
            counterexample_boxes: 0,
            unproved_boxes: 0,
            counterexamples: Vec::new(),
            unproved_points: Vec::new(),
            gain_error: 0.0,
            gain_error_abs: 0.0,
            precision: "f32".into(),
            budget_exhausted: false,
        }
        .percent()
    }

    #[test]
    fn a_share_never_reads_as_more_or_as_none() {
        assert_eq!(share(1.0), "100.00");
        assert_eq!(share(1.0 - f64::EPSILON), "99.99");
        assert_eq!(share(0.0355), "3.55");
        assert_eq!(share(0.0), "0.00");
        assert_eq!(share(6.1035e-5), "0.00610");
        assert_eq!(share(1.2e-9), "0.000000120");
    }
}
