//! The certificate with the arm's mode proved on the whole workspace box with the
//! manipulator's own `J(eta)` (docs/dynamics.md, "The certificate with the mode on the whole
//! workspace"): eqs. D7 and D8 of [`crate::modal`] for the loop whose plant is `J(eta) + D_k`
//! and whose gains are blended at `eta` (the premises at the tip, as the certificate on the
//! fuzzy model takes them), with one cell's Lyapunov matrix `X`, at every point of the box.
//!
//! Both conditions vary over the workspace only through `N = B M`, `M = F X_q + K X_z` (the
//! rows of `X` of `q` and `z`), and each is reduced exactly to a 3 x 3 matrix by a Schur
//! complement on a constant block, as [`super::augmented`] does for the integrator:
//!
//! - **Eq. D7** (continuous, `S = 2A`): with `beta = 2 sigma2^2 - eps2 > 0` the reference
//!   block goes first, `M = -2 He(A X) - (2 + eps2) I - 4 alpha X - (4 / beta) B_in B_in' >= 0`.
//!   Only the `p` rows of `A X` vary (`(A X)_p = N`), so with `r` the other `n - 3`
//!   coordinates `M_rr` is constant, and `M >= 0` when `M_rr > 0` and
//!   `M_pp - M_pr M_rr^-1 M_rp > 0`, `M_pp = M0_pp - 2 He(B (F X_qp + K X_zp))`,
//!   `M_pr = M0_pr - 2 B (F X_qr + K X_zr)`. With a feedforward of `r` the `p` rows of `B_in`
//!   add `B L` (eq. FF2), which adds `-(4 / beta) (He(B L B_in0,p') + (B L)(B L)')` to `M_pp`
//!   and `-(4 / beta) B L B_in0,r'` to `M_pr`: still only in the `p` rows and columns.
//! - **Eq. D8** (one tick, `S = 2 A_d`): `[[W, 2 A_d X], [2 X A_d', W]] >= 0`, `W = 2X - eps2
//!   I`, with `A_d X = C + G N`, `G = gamma (x) I_3` in the `p, q, w` rows (eq. D6). A
//!   congruence by `diag(U, I)`, `U = U~ (x) I_3 (+) I_z` with `U~ gamma = gamma_a e_1`
//!   exactly (`a` the largest entry of `gamma`; rows `e_a'` and `gamma_a e_b' - gamma_b e_a'`,
//!   which annihilate `gamma` in exact arithmetic), moves all the variation into the first
//!   three rows and columns: the rest is constant, and the condition is reduced the same way.
//!
//! In both, with `L` such that `L S L' = I + E` for the constant block `S`
//! ([`super::augmented::whitening`], which proves `S > 0`), the reduced matrix is bounded
//! below by `H0 + He(B (F Q_F + K Q_K + L Q_L)) - gamma sum_b Z_b Z_b' - (4 / beta) (B L)(B
//! L)'`, `Z_b = C1_b + B (F P_F,b + K P_K,b + L P_L,b)` over blocks of three columns of `(the
//! varying rows) L'` (the terms in `L` with a feedforward only); every constant is
//! enclosed in interval arithmetic once. The hold's `Phi` and `gamma` are taken as computed
//! ([`crate::modal::hold`]): eq. D8 is stated at samples of the mode's range.

use super::augmented::{Rows, rows_mul, rows_point, rows_transpose, whitening};
use super::enclose::{self, Box3, Kinematics};
use super::imat::{self, IMat3, M3};
use super::model::Model;
use super::num::Num;
use super::search::BoxProver;
use super::{Counterexample, Proof, ProofError, ProofSettings, Scratch};
use crate::dense::Square;
use crate::dynamics::Mode;
use crate::interval::Interval;
use crate::kinematics::CommandMap;
use crate::mat3::{self, Mat3};
use crate::membership::RuleBase;
use crate::modal::{self, Gain, ModalProblem};

/// What is proved: one cell's conditions, plain data.
#[derive(Debug, Clone, Copy)]
pub struct ModeTarget<'a> {
    /// The levels, the cell's range, the sample period and samples, `B_r` and the gains
    /// (as the module holds them); its rules and points are not used: the plant here is the
    /// manipulator's own `J(eta)`.
    pub problem: &'a ModalProblem,
    /// The section's map to the commands' coordinates (`J(eta)` as in
    /// [`super::Target::plant`]).
    pub plant: CommandMap,
    /// The memberships.
    pub rules: &'a RuleBase,
    /// The workspace box.
    pub workspace: [[f64; 2]; 3],
    /// Model-error vertices `D_k` added to `J(eta)`; empty for `J(eta)` alone.
    pub vertices: &'a [Mat3],
    /// The cell's Lyapunov matrix (9 x 9, or 12 x 12 with integral action).
    pub x: &'a Square,
    /// The module's blended-gain error, relative ([`super::GAIN_ERROR_F32`]).
    pub gain_error: f64,
    /// The module's float type, for the report.
    pub precision: &'a str,
}

/// One condition's reduction to a 3 x 3 lower bound (see the module docs).
#[derive(Debug, Clone)]
struct Reduction {
    h0: IMat3,
    /// `Q_F`, `Q_K`, `Q_L` of the `He` term (eq. D7 only).
    q: Option<[IMat3; 3]>,
    /// Per block of three columns: `C1_b`, `P_F,b`, `P_K,b`, `P_L,b`.
    blocks: Vec<[IMat3; 4]>,
    gamma: Interval,
    /// With a feedforward, eq. D7's `4 / beta` of the term `(B L)(B L)'` the reference
    /// block's complement subtracts.
    ll: Option<Interval>,
}

impl Reduction {
    /// The lower bound for plant `b` and blended gains `f`, `k` and feedforward `l` (3 x 3,
    /// columns past the inputs zero).
    fn at<T: Num>(&self, b: &M3<T>, [f, k, l]: [&M3<T>; 3]) -> M3<T> {
        let fkl = |pf: &IMat3, pk: &IMat3, pl: &IMat3| {
            let fk = imat::add(&imat::mul_const_right(f, pf), &imat::mul_const_right(k, pk));
            imat::add(&fk, &imat::mul_const_right(l, pl))
        };
        let mut out = imat::constant(&self.h0);
        if let Some([qf, qk, ql]) = &self.q {
            out = imat::add(&out, &imat::he(&imat::mul(b, &fkl(qf, qk, ql))));
        }
        let mut lower = |m: &M3<T>, g: Interval| {
            let mm = imat::mul(m, &imat::transpose(m));
            for r in 0..3 {
                for c in 0..3 {
                    out[r][c] = out[r][c] - mm[r][c].mul_const(g);
                }
            }
        };
        for [c1, pf, pk, pl] in &self.blocks {
            let z = imat::add(&imat::constant(c1), &imat::mul(b, &fkl(pf, pk, pl)));
            lower(&z, self.gamma);
        }
        if let Some(g) = self.ll {
            lower(&imat::mul(b, l), g);
        }
        out
    }
}

/// `a` (at most 3 rows) padded with zero rows to 3.
fn three_rows(a: &[Vec<Interval>]) -> Rows {
    let cols = a.first().map_or(0, Vec::len);
    (0..3)
        .map(|r| {
            a.get(r)
                .cloned()
                .unwrap_or_else(|| vec![Interval::ZERO; cols])
        })
        .collect()
}

/// `rows[r0..r1][c0..c1]`.
fn sub(a: &[Vec<Interval>], (r0, r1): (usize, usize), (c0, c1): (usize, usize)) -> Rows {
    a[r0..r1].iter().map(|row| row[c0..c1].to_vec()).collect()
}

/// A 3-row interval matrix as blocks of three columns (zero-padded).
fn column_blocks(a: &[Vec<Interval>]) -> Vec<IMat3> {
    let cols = a.first().map_or(0, Vec::len);
    (0..cols.div_ceil(3))
        .map(|b| {
            [0, 1, 2]
                .map(|r| [0, 1, 2].map(|c| a[r].get(3 * b + c).copied().unwrap_or(Interval::ZERO)))
        })
        .collect()
}

fn first3(a: &[Vec<Interval>]) -> IMat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| a[r][c]))
}

fn square_rows(s: &Square) -> Rows {
    rows_point(
        &(0..s.n)
            .map(|r| (0..s.n).map(|c| s.at(r, c)).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    )
}

/// `s * a` entrywise.
fn scaled(a: &[Vec<Interval>], s: Interval) -> Rows {
    a.iter()
        .map(|row| row.iter().map(|v| *v * s).collect())
        .collect()
}

/// The rows of `X` of `q` (3..6) and, with integral action, of `z` (9..12; zero without).
fn q_and_z_rows(x: &[Vec<Interval>], integral: bool) -> (Rows, Rows) {
    let n = x.len();
    let xq = sub(x, (3, 6), (0, n));
    let xz = if integral {
        sub(x, (9, 12), (0, n))
    } else {
        vec![vec![Interval::ZERO; n]; 3]
    };
    (xq, xz)
}

/// The blocks `C1_b`, `P_F,b`, `P_K,b`, `P_L,b` from the varying rows' constant part `c1`
/// and the factors `pf`, `pk`, `pl` (3 rows each), all already multiplied by `L'`.
fn blocks_of(c1: &[Vec<Interval>], [pf, pk, pl]: [&[Vec<Interval>]; 3]) -> Vec<[IMat3; 4]> {
    let [c, f, k, l] = [c1, pf, pk, pl].map(column_blocks);
    (0..c.len()).map(|b| [c[b], f[b], k[b], l[b]]).collect()
}

/// Eq. D7's reduction at `mode` (see the module docs); `None` when `beta <= 0` or `M_rr` is
/// not proved positive definite.
fn continuous(p: &ModalProblem, x: &[Vec<Interval>], mode: &Mode) -> Option<Reduction> {
    let integral = p.integral();
    let n = x.len();
    let zero_gain = Gain {
        f: mat3::ZERO,
        k: integral.then_some(mat3::ZERO),
    };
    let a0 = square_rows(&modal::continuous(&mat3::ZERO, &zero_gain, mode));
    let ax = rows_mul(&a0, x);
    let m = p.b_r[0].len();
    let b_in: Vec<f64> = modal::input(&p.b_r, integral);
    let bin = rows_point(
        &(0..n)
            .map(|r| b_in[r * m..(r + 1) * m].to_vec())
            .collect::<Vec<_>>(),
    );
    let bb = rows_mul(&bin, &rows_transpose(&bin));
    let eps2 = Interval::point(p.eps2);
    let beta = Interval::point(2.0) * Interval::point(p.sigma2) * Interval::point(p.sigma2) - eps2;
    if !(beta.lo > 0.0) {
        return None;
    }
    let four_over_beta = Interval::point(4.0) * beta.recip();
    let alpha4 = Interval::point(4.0) * Interval::point(p.decay);
    let m0: Rows = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| {
                    let eye = if r == c {
                        Interval::point(2.0) + eps2
                    } else {
                        Interval::ZERO
                    };
                    -((ax[r][c] + ax[c][r]) * 2.0)
                        - eye
                        - alpha4 * x[r][c]
                        - four_over_beta * bb[r][c]
                })
                .collect()
        })
        .collect();
    let (l, gamma) = whitening(&sub(&m0, (3, n), (3, n)))?;
    let lt = rows_transpose(&rows_point(&l));
    let (xq, xz) = q_and_z_rows(x, integral);
    let minus2 = Interval::point(-2.0);
    let c1 = rows_mul(&sub(&m0, (0, 3), (3, n)), &lt);
    let pf = scaled(&rows_mul(&sub(&xq, (0, 3), (3, n)), &lt), minus2);
    let pk = scaled(&rows_mul(&sub(&xz, (0, 3), (3, n)), &lt), minus2);
    // With a feedforward the p rows of B_in add B L (eq. FF2): the terms in L.
    let ff = !p.feedforward.is_empty();
    let minus4b = -four_over_beta;
    let pl = if ff {
        let bin_r = rows_transpose(&sub(&bin, (3, n), (0, m)));
        three_rows(&scaled(&rows_mul(&bin_r, &lt), minus4b))
    } else {
        vec![vec![Interval::ZERO; n - 3]; 3]
    };
    let ql = if ff {
        first3(&three_rows(&scaled(
            &rows_transpose(&sub(&bin, (0, 3), (0, m))),
            minus4b,
        )))
    } else {
        imat::ZERO
    };
    let q = [
        first3(&scaled(&xq, minus2)),
        first3(&scaled(&xz, minus2)),
        ql,
    ];
    Some(Reduction {
        h0: first3(&m0),
        q: Some(q),
        blocks: blocks_of(&c1, [&pf, &pk, &pl]),
        gamma,
        ll: ff.then_some(four_over_beta),
    })
}

/// `U` of eq. D8's congruence for the hold's `gamma` (see the module docs), and `gamma_a`;
/// `None` when `gamma = 0`.
fn annihilator(gamma: &[f64; 3], n: usize) -> Option<(Rows, f64)> {
    let a = (0..3).max_by(|&i, &j| gamma[i].abs().total_cmp(&gamma[j].abs()))?;
    if gamma[a] == 0.0 {
        return None;
    }
    let mut u = [[0.0; 3]; 3];
    u[0][a] = 1.0;
    for (row, b) in (0..3).filter(|&b| b != a).enumerate() {
        u[row + 1][b] = gamma[a];
        u[row + 1][a] = -gamma[b];
    }
    let mut full = vec![vec![0.0; n]; n];
    for (br, urow) in u.iter().enumerate() {
        for (bc, v) in urow.iter().enumerate() {
            for i in 0..3 {
                full[3 * br + i][3 * bc + i] = *v;
            }
        }
    }
    for i in 9..n {
        full[i][i] = 1.0;
    }
    Some((rows_point(&full), gamma[a]))
}

/// Eq. D8's reduction at `mode` with period `t` (see the module docs).
fn sampled(p: &ModalProblem, x: &[Vec<Interval>], mode: &Mode, t: f64) -> Option<Reduction> {
    let integral = p.integral();
    let n = x.len();
    let zero_gain = Gain {
        f: mat3::ZERO,
        k: integral.then_some(mat3::ZERO),
    };
    let ad0 = square_rows(&modal::discrete(&mat3::ZERO, &zero_gain, mode, t));
    let (_, g) = modal::hold(mode, t);
    let (u, ga) = annihilator(&g, n)?;
    let eps2 = Interval::point(p.eps2);
    let w: Rows = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| x[r][c] * 2.0 - if r == c { eps2 } else { Interval::ZERO })
                .collect()
        })
        .collect();
    let uw = rows_mul(&rows_mul(&u, &w), &rows_transpose(&u));
    let uc2 = scaled(&rows_mul(&u, &rows_mul(&ad0, x)), Interval::point(2.0));
    // The congruent matrix [[U W U', 2 U C], [2 C' U', W]] (2n x 2n).
    let full: Rows = (0..2 * n)
        .map(|r| {
            (0..2 * n)
                .map(|c| match (r < n, c < n) {
                    (true, true) => uw[r][c],
                    (true, false) => uc2[r][c - n],
                    (false, true) => uc2[c][r - n],
                    (false, false) => w[r - n][c - n],
                })
                .collect()
        })
        .collect();
    let (l, gamma) = whitening(&sub(&full, (3, 2 * n), (3, 2 * n)))?;
    let lt = rows_transpose(&rows_point(&l));
    // The rows of L' for the last n coordinates (r-indices n - 3 .. 2n - 3).
    let lt_b = sub(&lt, (n - 3, 2 * n - 3), (0, 2 * n - 3));
    let (xq, xz) = q_and_z_rows(x, integral);
    let two_c = Interval::point(2.0) * Interval::point(ga);
    let c1 = rows_mul(&sub(&full, (0, 3), (3, 2 * n)), &lt);
    let pf = scaled(&rows_mul(&xq, &lt_b), two_c);
    let pk = scaled(&rows_mul(&xz, &lt_b), two_c);
    let pl = vec![vec![Interval::ZERO; 2 * n - 3]; 3];
    Some(Reduction {
        h0: first3(&full),
        q: None,
        blocks: blocks_of(&c1, [&pf, &pk, &pl]),
        gamma,
        ll: None,
    })
}

/// One condition: its name and reduction; `None` when its constant block (the same at every
/// point: it does not involve the plant) is not proved positive definite, so that it is
/// proved nowhere and counts as failing at every centre.
struct Condition {
    name: String,
    reduction: Option<Reduction>,
}

/// The conditions of a cell: eq. D7 at the range's four corners, eq. D8 at its samples.
fn conditions(p: &ModalProblem, x: &Square) -> Vec<Condition> {
    let xr = square_rows(x);
    let describe = |kind: &str, m: &Mode| {
        format!(
            "{kind} at {} Hz, damping ratio {}",
            crate::text::Num(m.frequency_hz),
            crate::text::Num(m.damping_ratio)
        )
    };
    let mut out: Vec<Condition> = p
        .range
        .vertices()
        .iter()
        .map(|m| Condition {
            name: describe("the loop with the mode (eq. D7)", m),
            reduction: continuous(p, &xr, m),
        })
        .collect();
    if let Some(t) = p.period {
        out.extend(p.modes_sampled().iter().map(|m| Condition {
            name: describe("the sampled loop with the mode (eq. D8)", m),
            reduction: sampled(p, &xr, m, t),
        }));
    }
    out
}

/// The prover of one cell.
struct ModeProver<'a> {
    target: ModeTarget<'a>,
    kin: Kinematics,
    conditions: Vec<Condition>,
    offsets: Vec<Mat3>,
    f: Vec<Mat3>,
    k: Vec<Mat3>,
    /// The feedforward `L_j` as 3 x 3 (columns past the inputs zero; zero without).
    l: Vec<Mat3>,
    unity: bool,
    plain: Scratch<Interval>,
    model: Scratch<Model>,
}

impl ModeProver<'_> {
    /// Every pending condition's lower bound over `b` into `s.out`, gains widened by
    /// `radius` (for `F`, `K`, `L`).
    fn evaluate<T: Num>(&self, s: &mut Scratch<T>, b: &[T; 3], radius: &[IMat3; 3], pending: u64) {
        enclose::weights(self.target.rules, b, &mut s.grades, &mut s.w);
        let f = super::blend(&s.w, &mut s.coef, &self.f, &radius[0], self.unity);
        let k = super::blend(&s.w, &mut s.coef, &self.k, &radius[1], self.unity);
        let l = super::blend(&s.w, &mut s.coef, &self.l, &radius[2], self.unity);
        let j = self.kin.jacobian(b);
        let kinds = self.conditions.len();
        for (v, d) in self.offsets.iter().enumerate() {
            let plant = imat::add(&j, &imat::constant(&imat::point(d)));
            for (q, cond) in self.conditions.iter().enumerate() {
                let c = v * kinds + q;
                s.out[c] = (pending >> c & 1 == 1).then(|| match &cond.reduction {
                    Some(r) => r.at(&plant, [&f, &k, &l]),
                    // Fails everywhere: a matrix no test calls positive definite.
                    None => imat::constant(&imat::point(&mat3::add_scaled(
                        &mat3::ZERO,
                        -1.0,
                        &mat3::IDENTITY,
                    ))),
                });
            }
        }
    }

    fn radius(&mut self, b: &Box3) -> [IMat3; 3] {
        enclose::weights(
            self.target.rules,
            b,
            &mut self.plain.grades,
            &mut self.plain.w,
        );
        let rel = self.target.gain_error;
        [&self.f, &self.k, &self.l].map(|g| super::gain_radius(&self.plain.w, g, rel, &mat3::ZERO))
    }
}

impl BoxProver<3> for ModeProver<'_> {
    fn conditions(&self) -> usize {
        self.conditions.len() * self.offsets.len()
    }

    fn proved_on(&mut self, b: &Box3, centre: &[f64; 3], pending: u64) -> u64 {
        let radius = self.radius(b);
        let tb = Model::variables(b.map(|v| v.lo), *centre, b.map(|v| v.hi));
        let mut model = std::mem::replace(&mut self.model, Scratch::new(self.target.rules, 0));
        self.evaluate(&mut model, &tb, &radius, pending);
        let proved = super::decided_on(&model.out, b, centre);
        self.model = model;
        proved
    }

    fn check_at(&mut self, eta: &[f64; 3], pending: u64) -> (u64, f64) {
        let c = eta.map(Interval::point);
        let mut plain = std::mem::replace(&mut self.plain, Scratch::new(self.target.rules, 0));
        self.evaluate(&mut plain, &c, &[imat::ZERO; 3], pending);
        let found = super::failing_among(&plain.out);
        self.plain = plain;
        found
    }
}

fn setup<'a>(target: &ModeTarget<'a>) -> Result<ModeProver<'a>, ProofError> {
    let p = target.problem;
    let n = p.order();
    if target.x.n != n {
        return Err(ProofError::Invalid(format!(
            "the loop with the mode has order {n}, X is {} x {}",
            target.x.n, target.x.n
        )));
    }
    let inputs = p.b_r[0].len();
    if !p.feedforward.is_empty() && (inputs > 3 || p.feedforward.len() != p.gains.len()) {
        return Err(ProofError::Unsupported(format!(
            "the certificate with the mode on the whole workspace with a feedforward of {inputs} reference inputs (at most 3, one L_j per rule)"
        )));
    }
    if p.gains.len() != target.rules.len() {
        return Err(ProofError::Invalid("one gain per rule".into()));
    }
    let kin = Kinematics::new(&target.plant.t(), &target.plant.t_inv())
        .ok_or_else(|| ProofError::Invalid("T^-1 could not be enclosed".into()))?;
    // V = x' X^-1 x needs X > 0; the level X >= eps1 I is the independent check's
    // ([`crate::modal::check`], within its tolerance).
    if whitening(&square_rows(target.x)).is_none() {
        return Err(ProofError::Invalid("X > 0 is not proved".into()));
    }
    let conditions = conditions(p, target.x);
    let offsets = if target.vertices.is_empty() {
        vec![mat3::ZERO]
    } else {
        target.vertices.to_vec()
    };
    let count = conditions.len() * offsets.len();
    if count > 64 {
        return Err(ProofError::Unsupported(format!(
            "more than 64 conditions with the mode at once (found {count}: fewer samples or model-error vertices)"
        )));
    }
    Ok(ModeProver {
        target: *target,
        kin,
        conditions,
        offsets,
        f: p.gains.iter().map(|g| g.f).collect(),
        k: p.gains.iter().map(|g| g.k.unwrap_or(mat3::ZERO)).collect(),
        l: (0..p.gains.len())
            .map(|j| p.feedforward.get(j).map_or(mat3::ZERO, super::padded))
            .collect(),
        unity: target.rules.is_partition_of_unity(),
        plain: Scratch::new(target.rules, count),
        model: Scratch::new(target.rules, count),
    })
}

/// Proves one cell's certificate with the mode on the whole workspace box (see the module
/// docs), within `settings`; the same report as [`super::prove`]'s, its counterexamples'
/// margins recomputed on the full matrices by [`crate::modal::margins`].
pub fn prove(target: &ModeTarget<'_>, settings: &ProofSettings) -> Result<Proof, ProofError> {
    let prover = setup(target)?;
    let all = super::search::branch_and_bound(|| setup(target), target.workspace, settings)?;
    let names: Vec<String> = prover.conditions.iter().map(|c| c.name.clone()).collect();
    Ok(Proof {
        proved_fraction: all.fraction(),
        boxes: all.boxes,
        conditions: names,
        counterexample_boxes: all.failing,
        unproved_boxes: all.unproved,
        counterexamples: counterexamples(target, &prover, &all.found),
        unproved_points: all.weak.iter().map(|w| w.1).collect(),
        gain_error: target.gain_error,
        gain_error_abs: 0.0,
        precision: target.precision.to_string(),
        budget_exhausted: all.exhausted,
    })
}

/// The kept counterexamples: at each, the full matrices of eqs. D7 and D8 with `J(eta) +
/// D_k` and the gains blended there, each failing one with its margin.
fn counterexamples(
    target: &ModeTarget<'_>,
    prover: &ModeProver<'_>,
    found: &[(f64, [f64; 3], u64)],
) -> Vec<Counterexample> {
    let mut out = Vec::new();
    for (_, eta, _) in found {
        let Some(j) = target.plant.jacobian(eta) else {
            continue;
        };
        let w = target.rules.weights(eta);
        let gain = Gain {
            f: mat3::weighted_sum(&w, &prover.f),
            k: target
                .problem
                .integral()
                .then(|| mat3::weighted_sum(&w, &prover.k)),
        };
        for (v, d) in prover.offsets.iter().enumerate() {
            let mut at = target.problem.clone();
            // One site: the point (no rule pairs); the gains stay for the loop's order.
            at.rules.clear();
            at.point_feedforward = blended_feedforward(&target.problem.feedforward, &w)
                .into_iter()
                .collect();
            at.points = vec![(
                "the manipulator's J(eta)".to_string(),
                mat3::add_scaled(&j, 1.0, d),
                gain,
            )];
            for (cond, margin) in modal::margins(&at, target.x) {
                if margin < 0.0 {
                    out.push(Counterexample {
                        point: *eta,
                        ends: Vec::new(),
                        vertex: if target.vertices.is_empty() { 0 } else { v + 1 },
                        condition: at.describe(&cond),
                        margin,
                    });
                }
            }
        }
    }
    out.sort_by(|a, b| a.margin.total_cmp(&b.margin));
    out
}

/// Which conditions fail at `eta` by the prover's own reductions (float eigenvalues of the
/// reduced matrices with the nominal gains, the check at a box's centre: a finding, not a
/// proof): one entry per model-error vertex and condition, the corners' eq. D7 and then the
/// samples' eq. D8, in the order [`crate::modal::margins`] gives a one-point problem's. For
/// comparing the reductions with the full matrices (`tests/tests/mode_certificate.rs`).
pub fn failing_at(target: &ModeTarget<'_>, eta: &[f64; 3]) -> Result<Vec<bool>, ProofError> {
    let mut prover = setup(target)?;
    let n = prover.conditions();
    let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    let (bits, _) = prover.check_at(eta, all);
    Ok((0..n).map(|c| bits >> c & 1 == 1).collect())
}

/// `sum_j w_j L_j`; `None` without a feedforward.
pub fn blended_feedforward(l: &[crate::dense::Dense], w: &[f64]) -> Option<crate::dense::Dense> {
    let first = l.first()?;
    Some(l.iter().zip(w).fold(
        crate::dense::Dense::zeros(first.rows(), first.cols()),
        |acc, (lj, wj)| acc.add_scaled(*wj, lj),
    ))
}
