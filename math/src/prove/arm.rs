//! The prover for an arm of two or three sections: every condition a design claims, on the
//! whole product of the sections' boxes (each section's end in the frame of its base, `3 S`
//! coordinates), by the branch and bound of [`super::search`] (docs/certification.md, "An
//! arm's proof").
//!
//! On a box, [`Chain`] encloses `d eta / d m` as second-order Taylor models in the `3 S`
//! coordinates ([`Quadratic`]), and the rule weights are taken at every vertex of their
//! sigmoids' ranges over the box (`premises`, see [`ArmProver::proved_on`]); the plant
//! in the law's rates is `J = (d eta / d m) T^-1` with `T = R' C` (`R` the law's tendon map,
//! `C` the routing matrix; `T = C` with three tendons a section), perturbed by each
//! model-error vertex `D_k`. The conditions are reduced exactly as for one section
//! ([`super::reduced`], here `N x N`): after the congruence by `L`, the inverse of a
//! Cholesky factor of `X`, the closed loop is `A~ = L (J + D_k) P` with `P = sum_j w_j F_j X
//! L'`, and
//!
//! - Theorem 1: `-(2 He(A~) + L ((2 + eps2) I + 4 alpha X + 4 B_r B_r' / (2 sigma2^2 - eps2))
//!   L' + (L C)(L C)' / (2 sigma1^2 - eps2)) > 0`, `L C = 2 L ((J + D_k) G - A_r) X`;
//! - sampled data at period `T`: `W~ - 4 X~ W~^-1 X~ - 4 T He(A~' W~^-1 X~) - 4 T^2 A~' W~^-1
//!   A~ > 0`, `X~ = L X L'`, `W~ = L (2 X - eps2 I) L'` (itself proved positive definite once).
//!
//! A condition is proved on a box when every matrix of its enclosure is positive definite
//! at each of the box's `2^(3 S)` corners ([`decided_on`]: the affine part at a corner, the
//! quadratic parts and remainders as a constant interval matrix; a convex combination of
//! positive definite matrices is one). A box with conditions left is checked at its centre by
//! [`crate::verify::point_margins`], with the arm's own `J` ([`crate::arm::Arm::jacobian`]):
//! where one fails there, the centre is a counterexample. The volume proved is a share of
//! the product of the sections' boxes in those coordinates.

use super::chain::Chain;
use super::nmat::{self, IMatN, MatN};
use super::num::Num;
use super::quadratic::Quadratic;
use super::search::{BoxProver, branch_and_bound};
use super::{Counterexample, Proof, ProofError, ProofSettings};

mod premises;

use crate::arm::fuzzy::ArmModel;
use crate::dense::{self, Dense};
use crate::interval::Interval;
use crate::lmi::Problem;
use crate::mat3::Vec3;
pub use premises::MAX_SIGMOIDS;
use premises::Premises;

/// What is proved for an arm: plain data, no spec.
#[derive(Debug, Clone, Copy)]
pub struct ArmTarget<'a> {
    /// The levels, decay rate and sample period, in the law's rates (no tendon map).
    pub problem: &'a Problem,
    /// The arm and its memberships (the rules' terms per section).
    pub model: &'a ArmModel,
    /// `R`, the law's tendon map (tendons x `3 S`); `None` with three tendons a section.
    pub tendon_map: Option<&'a Dense>,
    /// Each section's box, its end in the frame of its base, `[lo, hi]` per axis.
    pub boxes: &'a [[[f64; 2]; 3]],
    /// Model-error vertices `D_k` in the law's rates; empty for none.
    pub vertices: &'a [Dense],
    /// The Lyapunov matrix, `3 S x 3 S`.
    pub x: &'a Dense,
    /// `F_j` in the law's rates, as the module computes them.
    pub f: &'a [Dense],
    /// `G_j` in the law's rates, as the module computes them.
    pub g: &'a [Dense],
    /// The module's blended-gain error, relative (see [`super::Target::gain_error`]).
    pub gain_error: f64,
    /// The module's blended-gain errors, absolute, entry by entry, for `F` and `G`.
    pub gain_error_abs: [&'a Dense; 2],
    /// The module's float type, for the report.
    pub precision: &'a str,
}

/// Proves every condition of `target` on the product of its sections' boxes (see the
/// module docs), within `settings`; two or three sections.
///
/// The search is depth first ([`ProofSettings::depth_first`]): a box of `3 S` dimensions is
/// seldom proved whole within a budget, and depth first the proved share grows with the
/// boxes examined.
pub fn prove(target: &ArmTarget<'_>, settings: &ProofSettings) -> Result<Proof, ProofError> {
    let settings = &ProofSettings {
        depth_first: true,
        ..*settings
    };
    match target.model.arm.sections().len() {
        2 => prove_n::<6>(target, settings),
        3 => prove_n::<9>(target, settings),
        s => Err(ProofError::Unsupported(format!(
            "an arm of {s} sections here (two or three; one section has its own prover)"
        ))),
    }
}

fn prove_n<const N: usize>(
    target: &ArmTarget<'_>,
    settings: &ProofSettings,
) -> Result<Proof, ProofError> {
    // Checked first: the sizes (the boxes' among them) and the constant parts.
    let prover = setup::<N>(target)?;
    let workspace: [[f64; 2]; N] = std::array::from_fn(|k| target.boxes[k / 3][k % 3]);
    let all = branch_and_bound(|| setup::<N>(target), workspace, settings)?;
    let tip = |q: &[f64; N]| -> [f64; 3] {
        let eta = target.model.arm.from_local_ends(&ends(q));
        eta.map_or([f64::NAN; 3], |e| [e[N - 3], e[N - 2], e[N - 1]])
    };
    let mut counterexamples = Vec::new();
    for (_, q, bits) in &all.found {
        counterexamples.extend(prover.counterexamples(q, *bits, tip(q)));
    }
    counterexamples.sort_by(|a, b| a.margin.total_cmp(&b.margin));
    let abs = target
        .gain_error_abs
        .iter()
        .flat_map(|d| d.as_slice().iter())
        .fold(0.0, |m: f64, v| m.max(*v));
    Ok(Proof {
        proved_fraction: all.fraction(),
        boxes: all.boxes,
        conditions: super::condition_names(target.problem),
        counterexample_boxes: all.failing,
        unproved_boxes: all.unproved,
        counterexamples,
        unproved_points: all.weak.iter().map(|w| tip(&w.1)).collect(),
        gain_error: target.gain_error,
        gain_error_abs: abs,
        precision: target.precision.to_string(),
        budget_exhausted: all.exhausted,
    })
}

/// The sections' ends of a box point.
fn ends<const N: usize>(q: &[f64; N]) -> Vec<Vec3> {
    q.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The constant parts, enclosed once.
struct Constants<const N: usize> {
    /// `L`, and `L D_k` per vertex (one zero vertex without any).
    l: IMatN<N>,
    ld: Vec<IMatN<N>>,
    /// `T^-1`.
    t_inv: IMatN<N>,
    /// `X L'`, and per rule `F_j X L'` and (coupled) `G_j X`.
    xl: IMatN<N>,
    x: IMatN<N>,
    p: Vec<IMatN<N>>,
    q: Vec<IMatN<N>>,
    /// Theorem 1's constant block and, coupled, `1 / (2 sigma1^2 - eps2)` and `L A_r X`.
    k0: IMatN<N>,
    coupling: Option<(Interval, IMatN<N>)>,
    /// With a sample rate: `T`, `W~^-1`, `Z = W~^-1 X~`, `W~ - 4 X~ W~^-1 X~`.
    sampled: Option<(Interval, IMatN<N>, IMatN<N>, IMatN<N>)>,
}

/// The prover of one thread.
struct ArmProver<'a, const N: usize> {
    target: ArmTarget<'a>,
    chain: Chain,
    c: Constants<N>,
    premises: Premises,
    kinds: usize,
}

/// The float lower Cholesky factor's inverse of `x`, or why not.
fn congruence(x: &Dense) -> Result<Dense, ProofError> {
    let rows = x.to_rows();
    let not_pd = || ProofError::Invalid("X is not positive definite".into());
    let chol = dense::cholesky_n(&rows).ok_or_else(not_pd)?;
    let l = dense::lower_inverse_n(&chol).ok_or_else(not_pd)?;
    Ok(Dense::from_rows(&l))
}

/// `T = R' C`, or `C` with three tendons a section.
fn command_map(target: &ArmTarget<'_>) -> Dense {
    let c = target.model.arm.routing();
    let c = Dense::from_fn(c.rows(), c.cols(), |r, k| c.at(r, k));
    match target.tendon_map {
        Some(r) => r.transpose().mul(&c),
        None => c,
    }
}

/// `2 sigma^2 - eps2` when positive, else NaN (nothing is proved).
fn level(sigma: f64, eps2: Interval) -> Interval {
    let v = Interval::point(sigma).sqr() * 2.0 - eps2;
    if v.lo > 0.0 {
        v
    } else {
        Interval::new(f64::NAN, f64::NAN)
    }
}

fn constants<const N: usize>(target: &ArmTarget<'_>) -> Result<Constants<N>, ProofError> {
    let problem = target.problem;
    let l = nmat::point::<N>(&congruence(target.x)?);
    let lt = nmat::transpose(&l);
    let x = nmat::point::<N>(target.x);
    let congruent = |m: &IMatN<N>| nmat::mul(&nmat::mul(&l, m), &lt);
    let t_inv = nmat::inverse(&nmat::point::<N>(&command_map(target)))
        .ok_or_else(|| ProofError::Invalid("T^-1 could not be enclosed".into()))?;
    let xl = nmat::mul(&x, &lt);
    let p = target
        .f
        .iter()
        .map(|f| nmat::mul(&nmat::point(f), &xl))
        .collect();
    let coupled = !problem.a_r_is_zero() || target.g.iter().any(|g| !g.is_zero());
    let q = if coupled {
        target
            .g
            .iter()
            .map(|g| nmat::mul(&nmat::point(g), &x))
            .collect()
    } else {
        Vec::new()
    };
    let eps2 = Interval::point(problem.eps2);
    let b_r = &problem.b_r;
    let br: IMatN<N> = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            (0..b_r.cols()).fold(Interval::ZERO, |acc, k| {
                acc + Interval::point(b_r.at(r, k)) * b_r.at(c, k)
            })
        })
    });
    let k0 = nmat::add(
        &nmat::add(
            &nmat::eye(eps2 + 2.0),
            &nmat::times(&x, Interval::point(4.0 * problem.decay)),
        ),
        &nmat::times(&br, level(problem.sigma2, eps2).recip() * 4.0),
    );
    // Without coupling the eta_r block stands alone and must not be positive.
    if !coupled && !((Interval::point(problem.sigma1).sqr() * 2.0 - eps2).lo >= 0.0) {
        return Err(ProofError::Invalid(
            "2 sigma1^2 < eps2: the eta_r block fails".into(),
        ));
    }
    let coupling = coupled.then(|| {
        let lax = nmat::mul(&nmat::mul(&l, &nmat::point(&problem.a_r)), &x);
        (level(problem.sigma1, eps2).recip(), lax)
    });
    let sampled = match problem.sample_period {
        Some(t) => {
            let x_s = congruent(&x);
            let w = congruent(&nmat::sub(
                &nmat::times(&x, Interval::point(2.0)),
                &nmat::eye(eps2),
            ));
            if !nmat::positive_definite(&w) {
                return Err(ProofError::Invalid(
                    "2X - eps2 I is not positive definite".into(),
                ));
            }
            let w_inv = nmat::inverse(&w)
                .ok_or_else(|| ProofError::Invalid("2X - eps2 I is singular".into()))?;
            let z = nmat::mul(&w_inv, &x_s);
            let r0 = nmat::sub(&w, &nmat::times(&nmat::mul(&x_s, &z), Interval::point(4.0)));
            Some((Interval::point(t), w_inv, z, r0))
        }
        None => None,
    };
    let zero = Dense::zeros(N, N);
    let vertices: Vec<&Dense> = if target.vertices.is_empty() {
        vec![&zero]
    } else {
        target.vertices.iter().collect()
    };
    Ok(Constants {
        ld: vertices
            .iter()
            .map(|d| nmat::mul(&l, &nmat::point(d)))
            .collect(),
        l,
        t_inv,
        xl,
        x,
        p,
        q,
        k0: congruent(&k0),
        coupling,
        sampled,
    })
}

/// The prover for `target`, its constant parts enclosed and `X >= x I` proved, or why not.
fn setup<'a, const N: usize>(target: &ArmTarget<'a>) -> Result<ArmProver<'a, N>, ProofError> {
    let problem = target.problem;
    let sizes_ok = target.x.rows() == N
        && target.x.cols() == N
        && problem.task() == N
        && target.f.len() == target.model.len()
        && target.g.len() == target.model.len()
        && target.boxes.len() * 3 == N
        && target
            .f
            .iter()
            .chain(target.g)
            .chain(target.vertices)
            .all(|m| m.rows() == N && m.cols() == N)
        && target
            .gain_error_abs
            .iter()
            .all(|m| m.rows() == N && m.cols() == N);
    if !sizes_ok {
        return Err(ProofError::Invalid(format!(
            "the design is not of {N} task coordinates"
        )));
    }
    if problem.integral
        || !problem.feedforward.is_empty()
        || problem.model_error_bound.is_some_and(|d| d > 0.0)
    {
        return Err(ProofError::Unsupported(
            "integral action, a feedforward or a norm-bound model error on an arm of several sections yet".into(),
        ));
    }
    let floor = nmat::sub(
        &nmat::point::<N>(target.x),
        &nmat::eye(Interval::point(problem.x_floor())),
    );
    if !nmat::positive_definite(&floor) {
        return Err(ProofError::Invalid(format!(
            "X >= {} I does not hold",
            problem.x_floor()
        )));
    }
    let kinds = 1 + usize::from(problem.sample_period.is_some());
    let vertices = target.vertices.len().max(1);
    if kinds * vertices > 64 {
        return Err(ProofError::Unsupported(format!(
            "more than 32 model-error vertices (found {vertices})"
        )));
    }
    let premises = Premises::new(target.model);
    if premises.sigmoids.len() > MAX_SIGMOIDS {
        return Err(ProofError::Unsupported(format!(
            "memberships of more than {MAX_SIGMOIDS} sigmoids in all (found {})",
            premises.sigmoids.len()
        )));
    }
    Ok(ArmProver {
        target: *target,
        chain: Chain::default(),
        c: constants(target)?,
        premises,
        kinds,
    })
}

impl<const N: usize> ArmProver<'_, N> {
    /// The radius of the module's gain error for weights within `w`: `rel sum_j |w_j| |M_j| +
    /// abs`, entrywise.
    fn gain_radius(&self, w: &[Interval], gains: &[Dense], abs: &Dense) -> IMatN<N> {
        std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                let mag = w.iter().zip(gains).fold(Interval::ZERO, |acc, (wj, gj)| {
                    acc + Interval::point(wj.mag()) * gj.at(r, c).abs()
                });
                Interval::symmetric(
                    (mag * self.target.gain_error + Interval::point(abs.at(r, c))).hi,
                )
            })
        })
    }

    /// Every pending condition's matrix at the box coordinates `q` (models or points) with
    /// the rule weights `w` (constants), the blended gains widened by `radius` (`D X L'` and
    /// `D X` for every `|D| <=` the gain error).
    fn evaluate<T: Num>(
        &self,
        q: &[T; N],
        w: &[Interval],
        radius: &[IMatN<N>; 2],
        pending: u64,
    ) -> Vec<Option<MatN<T, N>>> {
        let blend = |gains: &[IMatN<N>], rad: &IMatN<N>| -> IMatN<N> {
            std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    w.iter()
                        .zip(gains)
                        .fold(rad[r][c], |acc, (wj, gj)| acc + *wj * gj[r][c])
                })
            })
        };
        let p = blend(&self.c.p, &radius[0]);
        let j = nmat::mul_const_right(&self.chain.jacobian_of_bend(q), &self.c.t_inv);
        let lj = nmat::mul_const_left(&self.c.l, &j);
        let a0 = nmat::mul_const_right(&lj, &p);
        let coupled = self.c.coupling.as_ref().map(|(wc, lax)| {
            let g = blend(&self.c.q, &radius[1]);
            (wc, lax, nmat::mul_const_right(&lj, &g), g)
        });
        let mut out = Vec::with_capacity(self.c.ld.len() * self.kinds);
        for (k, ld) in self.c.ld.iter().enumerate() {
            let bits = pending >> (k * self.kinds) & ((1u64 << self.kinds) - 1);
            if bits == 0 {
                out.extend((0..self.kinds).map(|_| None));
                continue;
            }
            // A~ = L (J + D_k) P.
            let a = nmat::add(&a0, &nmat::constant(&nmat::mul(ld, &p)));
            // Theorem 1, negated.
            let mut r = nmat::add(
                &nmat::times(&nmat::he(&a), Interval::point(2.0)),
                &nmat::constant(&self.c.k0),
            );
            if let Some((wc, lax, ljg, g)) = &coupled {
                let ldg = nmat::sub(&nmat::mul(ld, g), lax);
                let lc = nmat::times(&nmat::add(ljg, &nmat::constant(&ldg)), Interval::point(2.0));
                r = nmat::add(
                    &r,
                    &nmat::times(&nmat::mul(&lc, &nmat::transpose(&lc)), **wc),
                );
            }
            out.push((bits & 1 != 0).then(|| nmat::times(&r, Interval::point(-1.0))));
            if let Some((t, w_inv, z, r0)) = &self.c.sampled {
                out.push((bits & 2 != 0).then(|| {
                    let at = nmat::transpose(&a);
                    let lin = nmat::he(&nmat::mul_const_right(&at, z));
                    let quad = nmat::mul(&at, &nmat::mul_const_left(w_inv, &a));
                    let varying = nmat::add(
                        &nmat::times(&lin, *t * 4.0),
                        &nmat::times(&quad, t.sqr() * 4.0),
                    );
                    nmat::sub(&nmat::constant(r0), &varying)
                }));
            }
        }
        out
    }

    /// The failing conditions at a box point `q` (the bits of `pending` whose margin by
    /// [`crate::verify::point_margins`], with the arm's own `J` and the module's gains
    /// blended there, is negative), and the least margin.
    fn margins_at(&self, q: &[f64; N], pending: u64) -> Vec<(usize, f64)> {
        let t = self.target;
        let local = ends(q);
        let Some(j) = t
            .model
            .arm
            .from_local_ends(&local)
            .and_then(|eta| t.model.arm.jacobian(&eta))
        else {
            return (0..self.conditions())
                .filter(|c| pending >> c & 1 == 1)
                .map(|c| (c, f64::NEG_INFINITY))
                .collect();
        };
        let j = Dense::from_fn(j.rows(), j.cols(), |r, c| j.at(r, c));
        let j = t.tendon_map.map_or_else(|| j.clone(), |r| j.mul(r));
        let w = t.model.weights_at_local(&local);
        let blend_at = |ms: &[Dense]| {
            ms.iter()
                .zip(&w)
                .fold(Dense::zeros(N, N), |acc, (m, wj)| acc.add_scaled(*wj, m))
        };
        let one_rule = crate::verify::Loop::of(t.x, &[blend_at(t.f)], &[], &[blend_at(t.g)]);
        let zero = Dense::zeros(N, N);
        let vertices: Vec<&Dense> = if t.vertices.is_empty() {
            vec![&zero]
        } else {
            t.vertices.iter().collect()
        };
        let mut out = Vec::new();
        for (k, d) in vertices.iter().enumerate() {
            if pending >> (k * self.kinds) & ((1u64 << self.kinds) - 1) == 0 {
                continue;
            }
            let (t1, sampled, _) =
                crate::verify::point_margins(t.problem, &j.add_scaled(1.0, d), &one_rule, &w);
            for (q, m) in [Some(t1), sampled].into_iter().flatten().enumerate() {
                let c = k * self.kinds + q;
                if pending >> c & 1 == 1 {
                    out.push((c, m));
                }
            }
        }
        out
    }

    /// The report's counterexamples at `q` for the failing conditions `bits`.
    fn counterexamples(&self, q: &[f64; N], bits: u64, tip: [f64; 3]) -> Vec<Counterexample> {
        let names = crate::verify::grid_conditions(self.target.problem);
        self.margins_at(q, bits)
            .into_iter()
            .map(|(c, margin)| Counterexample {
                point: tip,
                ends: q.to_vec(),
                vertex: if self.target.vertices.is_empty() {
                    0
                } else {
                    c / self.kinds + 1
                },
                condition: names[c % self.kinds].clone(),
                margin,
            })
            .collect()
    }
}

/// Which of the matrices `out` (models over the box `b` about `centre`; `None`: not
/// pending) are positive definite on the whole box, as a bit mask. Entrywise `P(t) = C0 +
/// sum_k D_k t_k + Q(t) + E` with `Q` the quadratic part and `|E| <= rem`: `Q(t) + E` lies
/// in a constant interval matrix over the box, and the affine part is, over the box, a
/// convex combination of its values at the corners; if at each corner every symmetric
/// matrix within the constant part is positive definite, so is every `P(t)`.
fn decided_on<const N: usize>(
    out: &[Option<MatN<Quadratic<N>, N>>],
    b: &[Interval; N],
    centre: &[f64; N],
) -> u64 {
    let off: [[Interval; 2]; N] = std::array::from_fn(|k| {
        [b[k].lo, b[k].hi].map(|e| Interval::point(e) - Interval::point(centre[k]))
    });
    let mut proved = 0u64;
    for (i, p) in out.iter().enumerate() {
        let Some(p) = p else { continue };
        // The quadratic parts and remainders, a constant interval matrix over the box.
        let rest: IMatN<N> = p.map(|row| row.map(|e| e.nonlinear()));
        // First with the linear parts bounded as constants too: one test, often enough.
        // The upper triangles only: the test reads no other.
        let upper = |f: &dyn Fn(usize, usize) -> Interval| -> IMatN<N> {
            std::array::from_fn(|r| {
                std::array::from_fn(|c| if r <= c { f(r, c) } else { Interval::ZERO })
            })
        };
        let holds = nmat::positive_definite(&upper(&|r, c| p[r][c].value()))
            || (0..1usize << N).all(|v| {
                let t: [Interval; N] = std::array::from_fn(|k| off[k][(v >> k) & 1]);
                nmat::positive_definite(&upper(&|r, c| p[r][c].affine_at(&t) + rest[r][c]))
            });
        if holds {
            proved |= 1u64 << i;
        }
    }
    proved
}

impl<const N: usize> BoxProver<N> for ArmProver<'_, N> {
    fn conditions(&self) -> usize {
        self.c.ld.len() * self.kinds
    }

    /// The rule weights are multilinear in the sigmoids' values ([`Premises`]) and every
    /// condition's matrix is concave in each of those values (the closed loop and the
    /// coupling are affine in the weights; the conditions are affine or concave quadratic in
    /// them), so on a box it is proved with the sigmoids free in their ranges there, at every
    /// vertex of those ranges, `J` as a model over the box.
    fn proved_on(&mut self, b: &[Interval; N], centre: &[f64; N], pending: u64) -> u64 {
        let ranges = self.premises.ranges(b);
        let w_box = self.premises.weights(&ranges);
        let radius = [
            nmat::mul(
                &self.gain_radius(&w_box, self.target.f, self.target.gain_error_abs[0]),
                &self.c.xl,
            ),
            nmat::mul(
                &self.gain_radius(&w_box, self.target.g, self.target.gain_error_abs[1]),
                &self.c.x,
            ),
        ];
        let q = Quadratic::variables(b.map(|v| v.lo), *centre, b.map(|v| v.hi));
        let mut proved = pending;
        let mut theta = ranges.clone();
        for vertex in 0..1usize << ranges.len() {
            for (k, t) in theta.iter_mut().enumerate() {
                let end = if vertex >> k & 1 == 0 {
                    ranges[k].lo
                } else {
                    ranges[k].hi
                };
                *t = Interval::point(end);
            }
            let w = self.premises.weights(&theta);
            proved &= decided_on(&self.evaluate(&q, &w, &radius, proved), b, centre);
            if proved == 0 {
                break;
            }
        }
        proved
    }

    fn check_at(&mut self, q: &[f64; N], pending: u64) -> (u64, f64) {
        let margins = self.margins_at(q, pending);
        let failing = margins
            .iter()
            .filter(|(_, m)| !(*m >= 0.0))
            .fold(0u64, |acc, (c, _)| acc | 1u64 << c);
        let worst = margins
            .iter()
            .map(|(_, m)| *m)
            .fold(f64::INFINITY, f64::min);
        (failing, worst)
    }
}

/// The prover's own reduced matrices at the box point `q` with the module's nominal gains
/// (no gain error), for comparing them with [`crate::verify`]'s full ones: per condition,
/// vertex by vertex, whether it is proved positive definite there.
pub fn decided_at(target: &ArmTarget<'_>, q: &[f64]) -> Result<Vec<bool>, ProofError> {
    match q.len() {
        6 => decided_at_n::<6>(target, q),
        9 => decided_at_n::<9>(target, q),
        n => Err(ProofError::Invalid(format!("a point of {n} coordinates"))),
    }
}

fn decided_at_n<const N: usize>(
    target: &ArmTarget<'_>,
    q: &[f64],
) -> Result<Vec<bool>, ProofError> {
    let prover = setup::<N>(target)?;
    let q: [f64; N] = std::array::from_fn(|k| q[k]);
    let zero = [nmat::eye::<N>(Interval::ZERO); 2];
    let all = u64::MAX >> (64 - prover.conditions());
    let theta: Vec<Interval> = prover
        .premises
        .sigmoids
        .iter()
        .map(|(k, sig)| Interval::point(sig.eval(q[*k])))
        .collect();
    let w = prover.premises.weights(&theta);
    let out = prover.evaluate(&q.map(Interval::point), &w, &zero, all);
    Ok(out
        .iter()
        .map(|m| m.as_ref().is_some_and(nmat::positive_definite))
        .collect())
}
