//! Theorem 1 for any arm (an [`ArmSpec`]): the glue from the spec of `S` sections to the
//! solver's plain data, in the law's coordinates (docs/kinematics.md, "Commands in the
//! range of C").
//!
//! The law commands `t = 3 S` rates `v` and the tendons move at `u = R v`: `R = I` when the
//! arm has as many tendons as task coordinates (three per section, `C` square), otherwise
//! `R` is [`Arm::consistent_basis`], orthonormal columns spanning the range of the routing
//! matrix, so that every command is a consistent set of tendon speeds. The local models are
//! `B_i = J(eta_i) R` (`t x t`), a model-error vertex `D_k` (`t x t`) perturbs `J(eta) R`, and
//! the gains in tendon space are `R F_j` and `R G_j` (tendons x `t`).

use serde::{Deserialize, Serialize};

use crate::arm::Arm;
use crate::dense::{Dense, Matrix};
use crate::lmi::{self, Problem, RobustPoint, SolveSettings};
use crate::mat3::Vec3;
use crate::spec::ArmSpec;
use crate::verify::{self, Certificate};

use super::{Design, SynthesisError, synthesize_as};
use crate::spec::FloatType;

pub mod proof;

/// A certified design of an arm: gains `t x t` in the law's rates, operating points in the
/// arm's `3 S` coordinates.
pub type ArmDesign = Design<Dense, Vec<f64>>;

/// `R`: `None` when the arm has as many tendons as task coordinates (`u = v`), otherwise
/// the orthonormal basis of the range of its routing matrix (tendons x `3 S`).
pub fn tendon_map(arm: &Arm) -> Option<Dense> {
    (arm.tendons() != arm.state_dim()).then(|| dense_of(arm.consistent_basis()))
}

/// A [`Matrix`] as a [`Dense`].
fn dense_of(m: &Matrix) -> Dense {
    Dense::from_fn(m.rows(), m.cols(), |r, c| m.at(r, c))
}

/// The plant in the law's rates: `J R` (`J` of `3 S` rows and one column per tendon).
fn plant(j: &Matrix, r: Option<&Dense>) -> Dense {
    let j = dense_of(j);
    match r {
        Some(r) => j.mul(r),
        None => j,
    }
}

/// The tip of an arm's `eta` (its last three entries), the label a robust point reports.
fn tip(eta: &[f64]) -> Vec3 {
    let start = eta.len().saturating_sub(3);
    [0, 1, 2].map(|k| eta.get(start + k).copied().unwrap_or(f64::NAN))
}

/// The problem `spec` poses, with its robust points (`robust = "grid"`).
pub fn problem_of(spec: &ArmSpec) -> Problem {
    Problem {
        robust: robust_points(spec, Coordinates::Law),
        ..base_problem(spec)
    }
}

/// [`problem_of`] without the robust points (cheap: nothing is evaluated on the grid).
pub(crate) fn base_problem(spec: &ArmSpec) -> Problem {
    let (s, reference) = (&spec.synthesis, &spec.reference);
    let r = tendon_map(&spec.model.arm);
    let reach = corners(spec)
        .map(|eta| eta.iter().map(|a| a * a).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    Problem {
        b: spec
            .model
            .local
            .iter()
            .map(|l| plant(&l.b, r.as_ref()))
            .collect(),
        a_r: dense_of(&reference.a_r),
        b_r: dense_of(&reference.b_r),
        sigma1: s.sigma1,
        sigma2: s.sigma2,
        eps1: s.eps1,
        eps2: s.eps2,
        sample_period: s.sample_rate_hz.map(|f| 1.0 / f),
        robust: Vec::new(),
        decay: s.decay_rate,
        envelope: s.max_initial_error.map(|r0| lmi::Envelope {
            initial_error: r0,
            reference_input: reference
                .schedule
                .iter()
                .map(|(_, r)| r.iter().map(|v| v * v).sum::<f64>().sqrt())
                .fold(0.0, f64::max),
            reference_reach: reach,
        }),
        max_tendon_speed: s.max_tendon_speed.clone(),
        tendon_map: r,
        model_error_bound: s.model_error_bound,
        objective: s.objective,
        integral: s.integral,
        max_bandwidth: s.max_bandwidth,
        feedforward: Vec::new(),
    }
}

/// The arm's `eta` at every point of the product of the sections' `n`-point grids (their
/// boxes in the frames of their bases), skipping ends no arc reaches.
fn product_grid(spec: &ArmSpec, n: usize) -> impl Iterator<Item = (Vec<Vec3>, Vec<f64>)> + '_ {
    let grids: Vec<Vec<Vec3>> = spec
        .workspaces
        .iter()
        .map(|w| w.grid(n).collect())
        .collect();
    let count = grids.iter().map(Vec::len).product::<usize>();
    (0..count).filter_map(move |k| {
        let local = crate::arm::fuzzy::product_point(&grids, k);
        let eta = spec.model.arm.from_local_ends(&local)?;
        Some((local, eta))
    })
}

/// The corners of the product of the sections' boxes, as `eta`: `eta_r` stays within the
/// ball about the origin through the farthest (the envelope's reach).
fn corners(spec: &ArmSpec) -> impl Iterator<Item = Vec<f64>> + '_ {
    product_grid(spec, 2).map(|(_, eta)| eta)
}

/// The coordinates of a problem's plants and gains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coordinates {
    /// The law's `t` rates: plants `J R` (`t x t`), what the solver takes.
    Law,
    /// The tendons' speeds: plants `J` (one column per tendon), gains `R F_j` as written;
    /// a model-error vertex `D_k` enters as `D_k R'` (so that `(J + D_k R') R F = (J R +
    /// D_k) F`, `R' R = I`). What the written gains are checked in.
    Tendons,
}

/// The robust points of `spec`: every point of the product of the sections'
/// `certify_grid` grids, once per model-error vertex (once with `dJ = 0` when there is
/// none), with the arm's own `J(eta)` in `coordinates`; none unless `robust = "grid"`.
pub fn robust_points(spec: &ArmSpec, coordinates: Coordinates) -> Vec<RobustPoint> {
    let s = &spec.synthesis;
    let Some(n) = s.certify_grid.filter(|_| s.robust_grid) else {
        return Vec::new();
    };
    let r = tendon_map(&spec.model.arm);
    let vertices = vertices_in(spec, coordinates);
    let mut out = Vec::new();
    for (local, eta) in product_grid(spec, n) {
        let Some(j) = spec.model.arm.jacobian(&eta) else {
            continue;
        };
        let b = plant_in(&j, r.as_ref(), coordinates);
        let w = spec.model.weights_at_local(&local);
        for d in &vertices {
            out.push(RobustPoint {
                eta: tip(&eta),
                w: w.clone(),
                b: b.add_scaled(1.0, d),
            });
        }
    }
    out
}

/// `J` in `coordinates`: `J R`, or `J` itself.
fn plant_in(j: &Matrix, r: Option<&Dense>, coordinates: Coordinates) -> Dense {
    match coordinates {
        Coordinates::Law => plant(j, r),
        Coordinates::Tendons => dense_of(j),
    }
}

/// The spec's model-error vertices `D_k` (`t x t`, in the law's rates) in `coordinates`:
/// `D_k`, or `D_k R'`; the one vertex `0` when there are none.
fn vertices_in(spec: &ArmSpec, coordinates: Coordinates) -> Vec<Dense> {
    let r = tendon_map(&spec.model.arm);
    let of = |d: Dense| match (coordinates, &r) {
        (Coordinates::Tendons, Some(r)) => d.mul(&r.transpose()),
        _ => d,
    };
    let t = spec.task();
    let given = &spec.synthesis.model_error_vertices;
    if given.is_empty() {
        vec![of(Dense::zeros(t, t))]
    } else {
        given.iter().map(|d| of(dense_of(d))).collect()
    }
}

/// The problem the gains as written are checked against ([`Coordinates::Tendons`]): the
/// plants `J(eta_i)` with one column per tendon, the robust points' `J(eta) + D_k R'`, and no
/// tendon map, the gains being the tendon speeds' own. The same as [`problem_of`] when the
/// arm has as many tendons as coordinates.
pub fn tendon_problem(spec: &ArmSpec) -> Problem {
    Problem {
        robust: robust_points(spec, Coordinates::Tendons),
        ..tendon_base(spec)
    }
}

/// [`tendon_problem`] without the robust points.
fn tendon_base(spec: &ArmSpec) -> Problem {
    Problem {
        b: spec.model.local.iter().map(|l| dense_of(&l.b)).collect(),
        tendon_map: None,
        ..base_problem(spec)
    }
}

/// Why an arm's spec is not solved (yet): the field and what to do. The counterexample-guided
/// synthesis takes one section ([`proof::refine_unsupported`]); the prover takes two or
/// three sections without integral action or a norm bound ([`proof::unsupported`]).
pub fn unsupported(spec: &ArmSpec) -> Option<(&'static str, String)> {
    let s = &spec.synthesis;
    let prover = proof::unsupported(spec);
    if let (true, Some(why)) = (s.refine, proof::refine_unsupported(spec)) {
        Some((
            "synthesis.robust",
            format!(
                "robust = \"proved\" is not built yet for {why}: use robust = \"grid\", or prove = true with prove_at_least"
            ),
        ))
    } else if spec.output.float == crate::spec::FloatType::Fixed {
        Some((
            "output.float",
            "the integer-only module is not built yet for an arm given by [[section]] (it takes one section of three tendons): use \"f32\" or \"f64\"".into(),
        ))
    } else if let (Some(_), Some(why)) = (s.prove, &prover) {
        Some((
            "synthesis.prove",
            format!("the whole-workspace proof is not built yet for {why}: remove prove"),
        ))
    } else {
        None
    }
}

/// Solves and checks the design of `spec` (every condition of its `[synthesis]` that an arm
/// supports; [`unsupported`] names the rest, which the caller refuses first).
pub fn solve(spec: &ArmSpec, settings: &SolveSettings) -> Result<ArmDesign, SynthesisError> {
    let problem = problem_of(spec);
    let points: Vec<Vec<f64>> = spec.model.local.iter().map(|l| l.point.clone()).collect();
    synthesize_as(&problem, &points, settings)
}

/// A design's gains in tendon space: `R F_j` (and `R K_j`, `R G_j`), tendons x `t` each,
/// the law `u = sum_j w_j (F_j e + G_j eta_r (+ K_j z))` the firmware runs.
pub fn tendon_gains(spec: &ArmSpec, design: &ArmDesign) -> [Vec<Dense>; 3] {
    let r = tendon_map(&spec.model.arm);
    let map = |ms: &[Dense]| {
        ms.iter()
            .map(|m| r.as_ref().map_or(m.clone(), |r| r.mul(m)))
            .collect()
    };
    [map(&design.f), map(&design.k), map(&design.g)]
}

/// The independent check of a design's gains in tendon space, exactly as given (`[F_t,
/// K_t, G_t]`, tendons x `t` each, the numbers a gains file holds) with the design's `X`,
/// against [`tendon_problem`]: the plants with one column per tendon, in no coordinates the
/// solver used.
pub fn check_in_tendons(spec: &ArmSpec, x: &Dense, [f, k, g]: &[Vec<Dense>; 3]) -> Certificate {
    verify::verify_loop(&tendon_problem(spec), &verify::Loop::of(x, f, k, g))
}

/// The conditions a design claims, checked with the arm's own `J(eta)` at the points of a
/// grid (a claim on those samples): Theorem 1's with the decay rate and, with a sample
/// rate, the sampled-data condition, at every model-error vertex.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmGridReport {
    /// Points per axis of each section's box: `n^(3 S)` points.
    pub n: usize,
    /// Points checked.
    pub points: usize,
    /// Points where every condition holds at every vertex.
    pub holds: usize,
    /// `holds / points`.
    pub fraction: f64,
    /// The point (`eta`, `3 S` entries) with the smallest margin.
    pub worst_point: Vec<f64>,
    /// Its margin (negative where a condition fails).
    pub worst_margin: f64,
    /// The conditions checked at every point.
    pub conditions: Vec<String>,
    /// The model-error vertices checked at every point (0: the plant alone).
    pub model_error_vertices: usize,
}

/// [`ArmGridReport`] of the gains in tendon space (`[F_t, K_t, G_t]`, as a gains file holds
/// them) with `X`, on the product of the sections' `n`-point grids: the plants `J(eta) + D_k
/// R'` of one column per tendon, the gains blended by the weights there. A point no arc
/// reaches is not on the grid; one whose `J` cannot be evaluated fails.
pub fn grid_report(spec: &ArmSpec, x: &Dense, gains: &[Vec<Dense>; 3], n: usize) -> ArmGridReport {
    let [f, k, g] = gains;
    let lp = verify::Loop::of(x, f, k, g);
    let problem = tendon_base(spec);
    let vertices = vertices_in(spec, Coordinates::Tendons);
    let points = product_grid(spec, n).map(|(local, eta)| {
        let j = spec.model.arm.jacobian(&eta).map(|j| dense_of(&j));
        verify::GridPoint {
            w: spec.model.weights_at_local(&local),
            plants: vertices
                .iter()
                .map(|d| j.clone().map(|j| j.add_scaled(1.0, d)))
                .collect(),
            eta,
        }
    });
    let tally = verify::check_points(&problem, &lp, points);
    ArmGridReport {
        n,
        points: tally.points,
        holds: tally.holds,
        fraction: tally.holds as f64 / tally.points.max(1) as f64,
        worst_point: tally.worst_point,
        worst_margin: tally.worst_margin,
        conditions: verify::grid_conditions(&problem),
        model_error_vertices: spec.synthesis.model_error_vertices.len(),
    }
}

/// `v` as a module of `float` holds it.
fn held_value(v: f64, float: FloatType) -> f64 {
    match float {
        FloatType::F32 => f64::from(v as f32),
        _ => v,
    }
}

/// The arm's inconsistent directions as the spec's module holds them (rounded to its
/// precision).
pub fn held_inconsistent(spec: &ArmSpec) -> Vec<Vec<f64>> {
    let float = spec.output.float;
    let basis = spec.model.arm.inconsistent_basis();
    basis
        .iter()
        .map(|n| n.iter().map(|v| held_value(*v, float)).collect())
        .collect()
}

/// The law the spec's module computes from the tendon gains `gains` (`[F, K, G]`): the gains
/// rounded to its precision, with every command's part along its held inconsistent
/// directions `N` removed, `(I - N N') M` (linear, so it commutes with the blend).
pub fn effective_gains(spec: &ArmSpec, gains: &[Vec<Dense>; 3]) -> [Vec<Dense>; 3] {
    let float = spec.output.float;
    let n = held_inconsistent(spec);
    gains.clone().map(|ms| {
        ms.into_iter()
            .map(|m| {
                let m = Dense::from_fn(m.rows(), m.cols(), |r, c| held_value(m.at(r, c), float));
                Dense::from_fn(m.rows(), m.cols(), |r, c| {
                    let along: f64 = n
                        .iter()
                        .map(|v| v[r] * (0..m.rows()).map(|k| v[k] * m.at(k, c)).sum::<f64>())
                        .sum();
                    m.at(r, c) - along
                })
            })
            .collect()
    })
}
