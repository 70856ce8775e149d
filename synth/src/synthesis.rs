//! Build, solve, check: turns Theorem 1's LMIs into gains that carry a certificate.
//!
//! [`synthesize`] builds the SDP ([`crate::lmi::build`]), solves it with Clarabel, forms
//! `F_j = M_j X^-1` and `G_j = N_j X^-1`, and checks the result independently of the
//! solver ([`crate::verify::verify`]). Only a certified design comes back as `Ok`; every
//! other outcome is a typed [`SynthesisError`] with its own message and exit code.
//! [`certify`] decides whether given gains carry the certificate.

pub mod arm;
pub mod modal;

use std::fmt;

use serde::{Deserialize, Serialize};

use clarabel::solver::SolverStatus;

use crate::dense::Dense;
use crate::exit;
use crate::lmi::{self, Mode, Objective, Problem, SolveSettings};
use crate::mat3::{Mat3, Vec3, ZERO};
use crate::spec::{ArmSpec, Spec};
use crate::verify::{self, Certificate};

/// Most solve-and-prove rounds of counterexample-guided synthesis (`crate::refine`).
pub const MAX_ROUNDS: usize = 8;

/// What the rounds of `crate::refine` did, recorded in the gains file (`[optimum.refinement]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refinement {
    /// Solve-and-prove rounds run.
    pub rounds: usize,
    /// Counterexample (or weakest unproved) points added to the synthesis, each once per
    /// vertex.
    pub points_added: usize,
    /// The decay rate the LMIs were solved for, over the one claimed (`1 + backoff`); 0
    /// without a decay rate.
    pub decay_backoff: f64,
    /// The sample period the LMIs were solved for, over the one claimed (`1 + backoff`); 0
    /// without a sample rate.
    #[serde(default)]
    pub sample_backoff: f64,
}

/// How the solver run went.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRun {
    /// Clarabel's status (`Solved`, `AlmostSolved`, ...; its `Display` is what gains files
    /// record).
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time (s); not deterministic, never written to gains files.
    pub solve_time: f64,
    /// Decision variables.
    pub variables: usize,
    /// PSD cones.
    pub cones: usize,
}

/// A gain matrix as a design holds it: [`Mat3`] for one section of three tendons, [`Dense`]
/// (`t x t`, in the law's rates) for any arm.
pub trait GainMatrix: Clone {
    /// From a `t x t` gain.
    fn from_dense(d: &Dense) -> Self;
    /// As a `t x t` gain.
    fn to_dense(&self) -> Dense;
}

impl GainMatrix for Mat3 {
    fn from_dense(d: &Dense) -> Self {
        d.block3(0, 0)
    }

    fn to_dense(&self) -> Dense {
        Dense::from_mat3(self)
    }
}

impl GainMatrix for Dense {
    fn from_dense(d: &Dense) -> Self {
        d.clone()
    }

    fn to_dense(&self) -> Dense {
        self.clone()
    }
}

/// A certified design: gains `G` ([`Mat3`] for one section, [`Dense`] for any arm) at
/// operating points `P` ([`Vec3`] for one section, the arm's `3 S` coordinates otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct Design<G = Mat3, P = Vec3> {
    /// Operating points, one per rule.
    pub points: Vec<P>,
    /// Lyapunov matrix `X` (`n x n`: `t x t`, or `2t x 2t` with integral action).
    pub x: Dense,
    /// `F_j`.
    pub f: Vec<G>,
    /// `K_j`, the integral gains (integral action; empty without).
    pub k: Vec<G>,
    /// `G_j` (exactly 0 when `N_j` was dropped).
    pub g: Vec<G>,
    /// `L_j`, the feedforward of `r` (3 x m; empty without, docs/synthesis.md).
    pub l: Vec<Dense>,
    /// Whether `N_j` and the `eta_r` block were dropped (`A_r = 0`).
    pub reduced: bool,
    /// The independent check.
    pub certificate: Certificate,
    /// The solver run.
    pub solver: SolverRun,
    /// The settings it ran with.
    pub settings: SolveSettings,
    /// What the objective reached.
    pub optimum: Optimum,
}

impl<G: GainMatrix, P> Design<G, P> {
    /// The loop the checks read.
    pub fn gains(&self) -> verify::Loop {
        let dense = |ms: &[G]| ms.iter().map(G::to_dense).collect::<Vec<_>>();
        verify::Loop::of(&self.x, &dense(&self.f), &dense(&self.k), &dense(&self.g))
    }
}

impl Design {
    /// `X` as a 3 x 3 matrix, for a P design (`None` with integral action).
    pub fn x3(&self) -> Option<Mat3> {
        (self.x.rows() == 3).then(|| self.x.block3(0, 0))
    }
}

/// What the objective reached, recorded in the gains file (`[optimum]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Optimum {
    /// The objective.
    pub objective: Objective,
    /// The decay rate `alpha` (1/s) the design is certified with: for max-decay the largest
    /// found by the bisection.
    pub decay_rate: f64,
    /// max-decay: the smallest rate tried that gave no certified design (the optimum lies in
    /// `[decay_rate, decay_rate_upper]`); absent when none failed up to [`MAX_DECAY`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decay_rate_upper: Option<f64>,
    /// max-decay: the bisection's relative tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_tolerance: Option<f64>,
    /// min-gain: the solver's optimum `gamma` (`F_j X F_j' + G_j X G_j' <= gamma^2 I`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver_gamma: Option<f64>,
    /// With an envelope, `gamma` recomputed from the written gains by the independent check:
    /// the largest tendon-speed vector (2-norm, m/s) any rule asks for with the error in `E`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_bound: Option<f64>,
    /// LMI solves it took.
    pub solves: usize,
    /// `robust = "proved"`: the solve-and-prove rounds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinement: Option<Refinement>,
}

/// The problem a validated spec poses: the glue from the input format to the solver's
/// plain data ([`Problem`] knows nothing of specs).
pub fn problem_of(spec: &Spec) -> Problem {
    Problem {
        robust: robust_points(spec),
        ..base_problem(spec)
    }
}

/// [`problem_of`] without the robust points (cheap: nothing is evaluated on the grid).
fn base_problem(spec: &Spec) -> Problem {
    Problem {
        b: spec
            .model
            .local
            .iter()
            .map(|m| Dense::from_mat3(&m.b))
            .collect(),
        a_r: Dense::from_mat3(&spec.reference.a_r),
        b_r: Dense::from_fn(3, spec.reference.b_r[0].len(), |r, c| {
            spec.reference.b_r[r][c]
        }),
        sigma1: spec.synthesis.sigma1,
        sigma2: spec.synthesis.sigma2,
        eps1: spec.synthesis.eps1,
        eps2: spec.synthesis.eps2,
        sample_period: spec.synthesis.sample_rate_hz.map(|r| 1.0 / r),
        robust: Vec::new(),
        decay: spec.synthesis.decay_rate,
        envelope: spec.synthesis.max_initial_error.map(|r0| lmi::Envelope {
            initial_error: r0,
            reference_input: spec
                .reference
                .schedule
                .iter()
                .map(|(_, r)| r.iter().map(|v| v * v).sum::<f64>().sqrt())
                .fold(0.0, f64::max),
            reference_reach: spec
                .workspace
                .grid(2)
                .map(|v| v.iter().map(|a| a * a).sum::<f64>().sqrt())
                .fold(0.0, f64::max),
        }),
        max_tendon_speed: spec.synthesis.max_tendon_speed.map(|m| m.to_vec()),
        tendon_map: None,
        model_error_bound: spec.synthesis.model_error_bound,
        objective: spec.synthesis.objective,
        integral: spec.synthesis.integral,
        max_bandwidth: spec.synthesis.max_bandwidth,
        feedforward: spec.feedforward.clone(),
    }
}

/// The robust points of `spec`: every point of its `certify_grid` grid, once per
/// model-error vertex (once with `dJ = 0` when there is none); none unless `robust = "grid"`.
pub fn robust_points(spec: &Spec) -> Vec<lmi::RobustPoint> {
    let Some(n) = spec
        .synthesis
        .certify_grid
        .filter(|_| spec.synthesis.robust_grid)
    else {
        return Vec::new();
    };
    robust_points_at(spec, spec.workspace.grid(n))
}

/// Robust points at `points`: each once per model-error vertex (once with `dJ = 0` when
/// there is none), with the manipulator's own `J(eta)`; points no arc reaches are skipped.
pub fn robust_points_at(
    spec: &Spec,
    points: impl IntoIterator<Item = Vec3>,
) -> Vec<lmi::RobustPoint> {
    let zero = [ZERO];
    let vertices: &[Mat3] = if spec.synthesis.model_error_vertices.is_empty() {
        &zero
    } else {
        &spec.synthesis.model_error_vertices
    };
    let mut out = Vec::new();
    for eta in points {
        let Some(j) = spec.manipulator.jacobian(&eta) else {
            continue;
        };
        let w = spec.model.rules.weights(&eta);
        for d in vertices {
            out.push(lmi::RobustPoint {
                eta,
                w: w.clone(),
                b: Dense::from_mat3(&crate::mat3::add_scaled(&j, 1.0, d)),
            });
        }
    }
    out
}

/// [`grid_check`] with the manipulator's own `J(eta)` and the spec's model-error vertices,
/// on the spec's rule base and workspace.
pub fn true_jacobian(
    spec: &Spec,
    problem: &Problem,
    design: &verify::Loop,
    n: usize,
) -> verify::GridReport {
    verify::grid_check(
        problem,
        &|eta| spec.manipulator.jacobian(eta),
        &spec.synthesis.model_error_vertices,
        &spec.model.rules,
        &spec.workspace,
        design,
        n,
    )
}

/// The loop frozen at the points of a workspace grid with the arm's bending mode
/// ([`crate::dynamics::frozen_abscissa`], the manipulator's own `J(eta)`, continuous
/// control): where it is stable. Samples, not a proof, and not part of the certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeReport {
    /// The spec's mode.
    pub mode: crate::dynamics::Mode,
    /// Points per axis.
    pub n: usize,
    /// Grid points checked (`n^3`).
    pub points: usize,
    /// Points where the frozen loop is stable (abscissa `< 0`).
    pub stable: usize,
    /// The least stable point and its spectral abscissa (1/s).
    pub worst: (Vec3, f64),
}

/// [`ModeReport`] for `design` on an `n^3` grid, when the spec has a bending mode.
pub fn mode_check(spec: &Spec, design: &verify::Loop, n: usize) -> Option<ModeReport> {
    let mode = spec.dynamics.mode?;
    let (mut points, mut stable, mut worst) = (0, 0, ([f64::NAN; 3], f64::NEG_INFINITY));
    for eta in spec.workspace.grid(n) {
        points += 1;
        let blended = design.blended(&spec.model.rules.weights(&eta));
        // [F K] blended at eta: F its first 3 x 3 block, K the second (integral action).
        let fb = &blended.fbar[0];
        let abscissa = spec.manipulator.jacobian(&eta).and_then(|j| {
            let jk = (fb.cols() == 6).then(|| crate::mat3::mul(&j, &fb.block3(0, 3)));
            let jf = crate::mat3::mul(&j, &fb.block3(0, 0));
            crate::dynamics::frozen_abscissa(&jf, jk.as_ref(), &mode)
        });
        // A point where J or the eigenvalues cannot be computed counts as unstable.
        let a = abscissa.unwrap_or(f64::INFINITY);
        if a < 0.0 {
            stable += 1;
        }
        if a > worst.1 {
            worst = (eta, a);
        }
    }
    Some(ModeReport {
        mode,
        n,
        points,
        stable,
        worst,
    })
}

/// The problem gains for `spec` are judged against: every level from the spec. The one
/// exception is the decay rate of a max-decay spec, which the spec leaves to the design:
/// there the rate the gains file claims (`claimed_decay`) (already checked to be a number `>= 0` by
/// [`crate::gains::level_mismatches`]) is what is checked; a higher rate is a stricter
/// condition, so the claim is verified, never assumed.
pub fn judged_problem(spec: &Spec, claimed_decay: Option<f64>) -> Problem {
    let spec_problem = problem_of(spec);
    let claimed = claimed_decay.filter(|a| a.is_finite() && *a >= 0.0);
    match (spec.synthesis.objective, claimed) {
        (Objective::MaxDecay, Some(a)) => Problem {
            decay: a.max(spec_problem.decay),
            ..spec_problem
        },
        _ => spec_problem,
    }
}

/// The shape of the design SDP a spec poses, counted without building it (the robust
/// grid counted in full, an upper bound on its reachable points; with `robust = "proved"`
/// every point the rounds can add).
pub fn dims_of_spec(spec: &Spec) -> lmi::Dims {
    let rounds = if spec.synthesis.refine { MAX_ROUNDS } else { 1 };
    dims_of_round(spec, rounds - 1)
}

/// The SDP of round `round` (from 0) of a spec's solve: `robust = "proved"` adds up to
/// [`crate::prove::MAX_COUNTEREXAMPLES`] points a round, once per model-error vertex.
fn dims_of_round(spec: &Spec, round: usize) -> lmi::Dims {
    lmi::Dims {
        robust: robust_count(&spec.synthesis, 3, round),
        ..lmi::Dims::of(&base_problem(spec))
    }
}

/// The robust points of round `round` (from 0) on a workspace of `dims` dimensions: the
/// `certify_grid^dims` grid with `robust = "grid"`, plus up to
/// [`crate::prove::MAX_COUNTEREXAMPLES`] counterexamples a round with `robust = "proved"`,
/// each once per model-error vertex.
fn robust_count<V, S>(s: &crate::spec::Synthesis<V, S>, dims: u32, round: usize) -> usize {
    let vertices = s.model_error_vertices.len().max(1);
    let grid = match s.certify_grid.filter(|_| s.robust_grid) {
        Some(n) => n.saturating_pow(dims).saturating_mul(vertices),
        None => 0,
    };
    let refined = if s.refine {
        round * crate::prove::MAX_COUNTEREXAMPLES * vertices
    } else {
        0
    };
    grid.saturating_add(refined)
}

/// What `synth solve` will ask of the solver for `spec`: the largest SDP's size (the last
/// round's with `robust = "proved"`), the number of solves, and the estimate of them all
/// (each refinement round at its own size, at most [`MAX_ROUNDS`] rounds;
/// the peak memory is the largest one's). The proofs between rounds are bounded by the box
/// budget, not here.
pub fn solve_plan(spec: &Spec) -> (lmi::SdpSize, usize, crate::budget::SolveEstimate) {
    plan(spec.synthesis.objective, spec.synthesis.refine, |round| {
        dims_of_round(spec, round)
    })
}

/// [`solve_plan`] from the SDP of each round: one round, or [`MAX_ROUNDS`] with
/// `refine` (`robust = "proved"`), each of the objective's solves.
pub fn plan(
    objective: lmi::Objective,
    refine: bool,
    dims_of_round: impl Fn(usize) -> lmi::Dims,
) -> (lmi::SdpSize, usize, crate::budget::SolveEstimate) {
    let per_round = crate::budget::solves_for(objective);
    let rounds = if refine { MAX_ROUNDS } else { 1 };
    let mut total = crate::budget::SolveEstimate {
        seconds: 0.0,
        bytes: 0.0,
    };
    for round in 0..rounds {
        let e = crate::budget::solve_estimate(&dims_of_round(round).size(), per_round);
        total.seconds += e.seconds;
        total.bytes = total.bytes.max(e.bytes);
    }
    (dims_of_round(rounds - 1).size(), rounds * per_round, total)
}

/// The SDP of round `round` of a solve of the arm of `spec` ([`robust_count`] on its
/// `3 S`-dimensional workspace).
pub fn arm_dims_of_round(spec: &ArmSpec, round: usize) -> lmi::Dims {
    lmi::Dims {
        robust: robust_count(&spec.synthesis, spec.task() as u32, round),
        ..lmi::Dims::of(&arm::base_problem(spec))
    }
}

/// The memory of an arm's solve over the model fitted on one section: measured 2.4 and 2.65
/// times the estimate for two sections of 36 and 64 rules (docs/performance.md), so the
/// estimate is scaled by this before the budget judges it.
pub const ARM_BYTES_FACTOR: f64 = 3.0;

/// What a solve of the arm of `spec` would ask of the solver: the largest SDP, the solves, and
/// the estimate of them all ([`plan`]; the memory scaled by [`ARM_BYTES_FACTOR`]).
pub fn arm_solve_plan(spec: &ArmSpec) -> (lmi::SdpSize, usize, crate::budget::SolveEstimate) {
    let (size, solves, estimate) = plan(spec.synthesis.objective, spec.synthesis.refine, |r| {
        arm_dims_of_round(spec, r)
    });
    let estimate = crate::budget::SolveEstimate {
        bytes: estimate.bytes * ARM_BYTES_FACTOR,
        ..estimate
    };
    (size, solves, estimate)
}

/// Largest decay rate (1/s) the max-decay bisection tries.
pub const MAX_DECAY: f64 = 1e6;
/// Smallest positive decay rate the max-decay bisection tries before settling for 0.
pub const MIN_DECAY: f64 = 1e-6;

/// Why no certified design came out.
#[derive(Debug, Clone, PartialEq)]
pub enum SynthesisError {
    /// The LMIs have no solution at these levels.
    Infeasible {
        /// The solver run.
        solver: SolverRun,
        /// The levels and margins used.
        problem: Levels,
    },
    /// The solver stopped without a solution or a certificate of infeasibility.
    SolverTrouble {
        /// The solver run.
        solver: SolverRun,
    },
    /// The solver reported a solution that the independent check rejects.
    NotCertified {
        /// The solver run.
        solver: SolverRun,
        /// What the check found.
        certificate: Box<Certificate>,
    },
    /// Clarabel refused the problem data (a bug of arcsynth's if it happens).
    Setup(String),
}

impl SynthesisError {
    /// What went wrong when the gains were fixed and only `X` was sought (`synth
    /// certify`): the same facts without the advice on relaxing a synthesis, which does
    /// not apply to given gains.
    pub fn for_given_gains(&self) -> String {
        match self {
            SynthesisError::Infeasible { solver, .. } => format!(
                "the LMIs in X have no solution for these gains (Clarabel: {} after {} iterations)",
                solver.status, solver.iterations
            ),
            other => other.to_string(),
        }
    }
}

/// `sigma1`, `sigma2`, `eps1`, `eps2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Levels {
    /// `sigma1`.
    pub sigma1: f64,
    /// `sigma2`.
    pub sigma2: f64,
    /// `eps1`.
    pub eps1: f64,
    /// `eps2`.
    pub eps2: f64,
    /// The conditions added to Theorem 1's (sampled data, robust points), described.
    pub added: Vec<String>,
}

impl Levels {
    /// The levels and added conditions of `p`.
    pub fn of(p: &Problem) -> Self {
        let mut added = Vec::new();
        if let Some(t) = p.sample_period {
            added.push(format!(
                "the sampled-data condition at {} Hz (synthesis.sample_rate_hz: a higher rate relaxes it)",
                1.0 / t
            ));
        }
        if p.decay > 0.0 {
            added.push(format!(
                "the decay rate {} 1/s (synthesis.decay_rate: a lower rate relaxes it)",
                p.decay
            ));
        }
        if let Some(delta) = p.model_error_bound.filter(|d| *d > 0.0) {
            added.push(format!(
                "the norm-bound model error ||dJ||_2 <= {delta} (synthesis.model_error_bound: a smaller bound relaxes it; no controller is robust to a dJ as large as the smallest singular value of J)"
            ));
        }
        if let (Some(mu), Some(e)) = (&p.max_tendon_speed, p.envelope.as_ref()) {
            added.push(format!(
                "the tendon-speed limit {:?} m/s for initial errors up to {} m (synthesis.max_tendon_speed, max_initial_error: a higher limit or a smaller initial error relaxes it)",
                mu, e.initial_error
            ));
        } else if let Some(e) = p.envelope.as_ref() {
            added.push(format!(
                "the ellipsoid of initial errors up to {} m (synthesis.max_initial_error)",
                e.initial_error
            ));
        }
        if !p.robust.is_empty() {
            added.push(format!(
                "the robust condition with the true J(eta) at {} grid points and model-error vertices (synthesis.robust, certify_grid, model_error_vertices: a smaller model-error polytope or workspace relaxes it)",
                p.robust.len()
            ));
        }
        Levels {
            sigma1: p.sigma1,
            sigma2: p.sigma2,
            eps1: p.eps1,
            eps2: p.eps2,
            added,
        }
    }
}

impl SynthesisError {
    /// The process exit code for this outcome.
    pub fn exit_code(&self) -> i32 {
        match self {
            SynthesisError::Infeasible { .. } => exit::INFEASIBLE,
            SynthesisError::SolverTrouble { .. } => exit::SOLVER_TROUBLE,
            SynthesisError::NotCertified { .. } => exit::NOT_CERTIFIED,
            SynthesisError::Setup(_) => exit::FAILURE,
        }
    }

    /// A short name of the outcome (`infeasible`, `solver-trouble`, ...).
    pub fn status(&self) -> &'static str {
        match self {
            SynthesisError::Infeasible { .. } => "infeasible",
            SynthesisError::SolverTrouble { .. } => "solver-trouble",
            SynthesisError::NotCertified { .. } => "not-certified",
            SynthesisError::Setup(_) => "setup-error",
        }
    }
}

impl fmt::Display for SynthesisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SynthesisError::Infeasible { solver, problem: l } => {
                write!(
                    f,
                    "infeasible: the LMIs of Theorem 1 have no solution with sigma1 = {}, sigma2 = {}, eps1 = {}, eps2 = {} \
                     (Clarabel: {} after {} iterations). To relax: raise sigma1 and sigma2, lower eps1 and eps2, add rules \
                     (a finer fuzzy model), or shrink the workspace.",
                    l.sigma1, l.sigma2, l.eps1, l.eps2, solver.status, solver.iterations
                )?;
                if !l.added.is_empty() {
                    write!(f, " The spec adds {}.", l.added.join(" and "))?;
                }
                for (name, s) in [("sigma1", l.sigma1), ("sigma2", l.sigma2)] {
                    if 2.0 * s * s < l.eps2 {
                        write!(
                            f,
                            " Note: 2 {name}^2 = {:e} < eps2 = {}, which no gains can satisfy (the {name} block of Xi_ij + Xi_ji is -2 {name}^2 I).",
                            2.0 * s * s,
                            l.eps2
                        )?;
                    }
                }
                Ok(())
            }
            SynthesisError::SolverTrouble { solver } => write!(
                f,
                "solver trouble: Clarabel stopped with status {} after {} iterations, without a solution or a proof of \
                 infeasibility; nothing was written. Try other sigma/eps values or a larger iteration limit.",
                solver.status, solver.iterations
            ),
            SynthesisError::NotCertified {
                solver,
                certificate: c,
            } => write!(
                f,
                "not certified: Clarabel reported {} after {} iterations, but the independent check fails at {} \
                 (margin {:.3e}, lambda_min(X) = {:.6e}, largest lambda_max(Xi_ij + Xi_ji) = {:.6e} at rules {:?}); nothing \
                 was written.",
                solver.status,
                solver.iterations,
                c.worst,
                c.margin,
                c.lambda_min_x,
                c.lambda_max_xi,
                c.worst_pair
            ),
            SynthesisError::Setup(e) => {
                write!(f, "internal error: {e}")
            }
        }
    }
}

impl std::error::Error for SynthesisError {}

/// `Y X^-1` for symmetric positive definite `X` (Cholesky, [`Dense::right_divide`]), `None`
/// if `X` is not.
pub fn right_divide(y: &Mat3, x: &Mat3) -> Option<Mat3> {
    Dense::from_mat3(y)
        .right_divide(&Dense::from_mat3(x))
        .map(|f| f.block3(0, 0))
}

fn run_of(sol: &lmi::Solution, sdp: &lmi::Sdp) -> SolverRun {
    SolverRun {
        status: sol.status,
        iterations: sol.iterations,
        solve_time: sol.solve_time,
        variables: sdp.variables(),
        cones: sdp.cones(),
    }
}

/// Solves `sdp`; a status other than solved becomes the matching [`SynthesisError`].
fn solved(
    problem: &Problem,
    sdp: &lmi::Sdp,
    settings: &SolveSettings,
) -> Result<(lmi::Solution, SolverRun), SynthesisError> {
    let sol = lmi::solve(sdp, settings).map_err(|e| SynthesisError::Setup(e.to_string()))?;
    let solver = run_of(&sol, sdp);
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok((sol, solver)),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(SynthesisError::Infeasible {
                solver,
                problem: Levels::of(problem),
            })
        }
        _ => Err(SynthesisError::SolverTrouble { solver }),
    }
}

/// Synthesises certified gains for `problem` (one section) with its objective: one solve
/// for feasibility and min-gain, a bisection on the decay rate for max-decay.
pub fn synthesize(
    problem: &Problem,
    points: &[Vec3],
    settings: &SolveSettings,
) -> Result<Design, SynthesisError> {
    synthesize_as(problem, points, settings)
}

/// [`synthesize`] for a problem of any size, its gains held as `G` (`Dense` for an arm) and
/// its operating points as `P`.
pub fn synthesize_as<G: GainMatrix, P: Clone>(
    problem: &Problem,
    points: &[P],
    settings: &SolveSettings,
) -> Result<Design<G, P>, SynthesisError> {
    match problem.objective {
        Objective::Feasibility | Objective::MinGain => {
            let (mut design, gamma2) = synthesize_once(problem, points, settings)?;
            design.optimum.solver_gamma = gamma2.map(|g| g.max(0.0).sqrt());
            Ok(design)
        }
        Objective::MaxDecay => max_decay(problem, points, settings),
    }
}

/// The largest decay rate `alpha` with a certified design, by bisection: each step solves
/// the LMIs with `+ 2 alpha X` as a feasibility problem (the generalized eigenvalue problem
/// of docs/synthesis.md). Brackets from `alpha = 1` by factors of 4, then halves the
/// bracket until `hi - lo <= decay_rel_tol * lo`. A step that gives no certified design
/// (infeasible, solver trouble, or not certified) counts as above the optimum.
fn max_decay<G: GainMatrix, P: Clone>(
    problem: &Problem,
    points: &[P],
    settings: &SolveSettings,
) -> Result<Design<G, P>, SynthesisError> {
    let solves = std::cell::Cell::new(0usize);
    // One feasibility solve at a fixed rate.
    let at = |alpha: f64| {
        solves.set(solves.get() + 1);
        let p = Problem {
            decay: alpha,
            objective: Objective::Feasibility,
            ..problem.clone()
        };
        synthesize_once(&p, points, settings).map(|(d, _)| d)
    };
    let attempt = |alpha: f64| -> Result<Option<Design<G, P>>, SynthesisError> {
        match at(alpha) {
            Ok(d) => Ok(Some(d)),
            Err(SynthesisError::Setup(e)) => Err(SynthesisError::Setup(e)),
            Err(_) => Ok(None),
        }
    };
    let (mut lo, mut best, mut hi) = match attempt(1.0)? {
        Some(d) => {
            let (mut lo, mut best, mut hi) = (1.0, d, None);
            while hi.is_none() && lo * 4.0 <= MAX_DECAY {
                match attempt(lo * 4.0)? {
                    Some(d) => (lo, best) = (lo * 4.0, d),
                    None => hi = Some(lo * 4.0),
                }
            }
            (lo, best, hi)
        }
        None => {
            let mut hi = 1.0;
            loop {
                let a = hi / 4.0;
                if a < MIN_DECAY {
                    // Theorem 1 without a decay term: its error names the conditions.
                    break (0.0, at(0.0)?, Some(hi));
                }
                if let Some(d) = attempt(a)? {
                    break (a, d, Some(hi));
                }
                hi = a;
            }
        }
    };
    while let Some(h) = hi {
        if lo == 0.0 || h - lo <= settings.decay_rel_tol * lo {
            break;
        }
        let mid = 0.5 * (lo + h);
        match attempt(mid)? {
            Some(d) => (lo, best) = (mid, d),
            None => hi = Some(mid),
        }
    }
    best.optimum = Optimum {
        objective: Objective::MaxDecay,
        decay_rate: lo,
        decay_rate_upper: hi,
        relative_tolerance: Some(settings.decay_rel_tol),
        solver_gamma: None,
        gain_bound: best.certificate.gain_bound,
        solves: solves.get(),
        refinement: None,
    };
    Ok(best)
}

/// One solve of `problem`'s LMIs (its decay rate fixed; min-gain minimises `gamma^2`) and
/// the independent check; with the solver's `gamma^2` for min-gain.
fn synthesize_once<G: GainMatrix, P: Clone>(
    problem: &Problem,
    points: &[P],
    settings: &SolveSettings,
) -> Result<(Design<G, P>, Option<f64>), SynthesisError> {
    let sdp = lmi::build(problem, Mode::Design, settings);
    let (sol, solver) = solved(problem, &sdp, settings)?;
    let Some((f, k, g)) = dense_gains_of(problem, &sol, sdp.coupled()) else {
        // X is not positive definite: the check below would say so too.
        let t = problem.task();
        let zeros = vec![Dense::zeros(t, t); problem.rules()];
        let k = if problem.integral {
            zeros.clone()
        } else {
            Vec::new()
        };
        let certificate =
            verify::verify_loop(problem, &verify::Loop::of(&sol.x, &zeros, &k, &zeros));
        return Err(SynthesisError::NotCertified {
            solver,
            certificate: Box::new(certificate),
        });
    };
    // The gains as the design holds them, and the check of exactly those.
    let held = |ms: Vec<Dense>| ms.iter().map(G::from_dense).collect::<Vec<G>>();
    let (f, k, g) = (held(f), held(k), held(g));
    let dense = |ms: &[G]| ms.iter().map(G::to_dense).collect::<Vec<_>>();
    let lp = verify::Loop::of(&sol.x, &dense(&f), &dense(&k), &dense(&g));
    let certificate = verify::verify_loop(problem, &lp);
    if !certificate.certified {
        return Err(SynthesisError::NotCertified {
            solver,
            certificate: Box::new(certificate),
        });
    }
    let optimum = Optimum {
        objective: problem.objective,
        decay_rate: problem.decay,
        decay_rate_upper: None,
        relative_tolerance: None,
        solver_gamma: None,
        gain_bound: certificate.gain_bound,
        solves: 1,
        refinement: None,
    };
    Ok((
        Design {
            points: points.to_vec(),
            x: sol.x,
            f,
            k,
            g,
            l: problem.feedforward.clone(),
            reduced: !sdp.coupled(),
            certificate,
            solver,
            settings: *settings,
            optimum,
        },
        sol.gamma2,
    ))
}

/// The gains of a solution of any task size `t`: `[F_j K_j] = M_j X^-1` (split after the
/// `t`-th column with integral action, `K_j` empty without) and `G_j = N_j X_e^-1` (0 when
/// `N_j` was dropped), each `t x t`; `None` unless `X` is positive definite.
pub fn dense_gains_of(
    problem: &Problem,
    sol: &lmi::Solution,
    coupled: bool,
) -> Option<(Vec<Dense>, Vec<Dense>, Vec<Dense>)> {
    let t = problem.task();
    let mut f = Vec::with_capacity(problem.rules());
    let mut k = Vec::new();
    for m in &sol.m {
        let fbar = m.right_divide(&sol.x)?;
        f.push(fbar.block(0, 0, t, t));
        if problem.integral {
            k.push(fbar.block(0, t, t, t));
        }
    }
    let g = if coupled {
        let xe = sol.x.block(0, 0, t, t);
        sol.n
            .iter()
            .map(|n| n.right_divide(&xe))
            .collect::<Option<Vec<Dense>>>()?
    } else {
        vec![Dense::zeros(t, t); problem.rules()]
    };
    Some((f, k, g))
}

/// What [`certify`] found for given gains.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyReport {
    /// The independent check of the gains with the best `X` found.
    pub certificate: Certificate,
    /// The best `X` found.
    pub x: Dense,
    /// The solver's best margin `t` in `-(Xi_ij + Xi_ji) >= t I` (certified needs `t >= eps2`).
    pub t: f64,
    /// The bound `X <= x_max I` the margin was maximised under.
    pub x_max: f64,
    /// The solver run.
    pub solver: SolverRun,
}

/// Default bound on `X` when certifying given gains.
pub const DEFAULT_X_MAX: f64 = 1e3;

/// Decides whether gains `F_j`, `K_j` (empty for a P design), `G_j` carry Theorem 1's
/// certificate: with `M_j = [F_j K_j] X`, `N_j = G_j X_e` the LMIs are linear in `X`;
/// maximise the margin over `eps1 I <= X <= x_max I` and check the best `X` independently.
pub fn certify(
    problem: &Problem,
    (f, k, g): (&[Mat3], &[Mat3], &[Mat3]),
    x_max: f64,
    settings: &SolveSettings,
) -> Result<CertifyReport, SynthesisError> {
    let dense = |ms: &[Mat3]| ms.iter().map(Dense::from_mat3).collect::<Vec<_>>();
    let (fd, kd, gd) = (dense(f), dense(k), dense(g));
    let mode = Mode::Certify {
        f: &fd,
        k: &kd,
        g: &gd,
        x_max,
    };
    let sdp = lmi::build(problem, mode, settings);
    let (sol, solver) = solved(problem, &sdp, settings)?;
    let certificate = verify::verify(problem, &sol.x, f, k, g);
    Ok(CertifyReport {
        certificate,
        x: sol.x,
        t: sol.t.unwrap_or(f64::NAN),
        x_max,
        solver,
    })
}

/// Where the `X` behind a `synth certify` verdict comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Witness {
    /// The gains file's own `X` (the one `synth solve` certified).
    File,
    /// The `X` of certify's margin search ([`certify`]).
    Search,
}

/// A verdict on given gains with one witness `X` behind all its claims: every condition,
/// the tendon bound, the ellipsoid's invariance, the rendered check and the proof use `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Judgement {
    /// The witness.
    pub x: Dense,
    /// Where it comes from.
    pub witness: Witness,
    /// The independent check of the gains with `x`.
    pub certificate: Certificate,
    /// The margin search (reported beside the verdict; its failure does not decide it when
    /// the file's `X` is certified).
    pub search: Result<CertifyReport, SynthesisError>,
}

/// Judges gains with one witness: the file's `X` when the independent check certifies the
/// gains with it, else the best `X` of the margin search. `None` when neither exists: no
/// `X` in the file and the search failed (the error is returned).
pub fn judge(
    problem: &Problem,
    gains: (&[Mat3], &[Mat3], &[Mat3]),
    file_x: Option<&Dense>,
    x_max: f64,
    settings: &SolveSettings,
) -> Result<Judgement, SynthesisError> {
    let (f, k, g) = gains;
    let own = file_x
        .filter(|x| x.rows() == problem.state_dim() && x.cols() == x.rows() && x.is_finite())
        .map(|x| (x.clone(), verify::verify(problem, x, f, k, g)));
    let search = certify(problem, gains, x_max, settings);
    let (x, witness, certificate) = match (own, &search) {
        (Some((x, c)), _) if c.certified => (x, Witness::File, c),
        (_, Ok(r)) if r.certificate.certified => {
            (r.x.clone(), Witness::Search, r.certificate.clone())
        }
        // Nothing certified: the file's X, whose failures are the file's own claims.
        (Some((x, c)), _) => (x, Witness::File, c),
        (None, Ok(r)) => (r.x.clone(), Witness::Search, r.certificate.clone()),
        (None, Err(e)) => return Err(e.clone()),
    };
    Ok(Judgement {
        x,
        witness,
        certificate,
        search,
    })
}

/// The gains as the generated module holds them, and the blended-gain error the module's
/// arithmetic adds (which the proof covers).
#[derive(Debug, Clone, PartialEq)]
pub struct ModuleGains {
    /// `F_j` as held: rounded to `f32` for an f32 module, to the gain unit for a
    /// fixed-point one, as written for f64.
    pub f: Vec<Mat3>,
    /// `K_j` as held (integral designs; empty without).
    pub k: Vec<Mat3>,
    /// `G_j` as held.
    pub g: Vec<Mat3>,
    /// Relative blended-gain error (of `sum_j w_j |F_j|`).
    pub relative: f64,
    /// Absolute blended-gain errors entry by entry, for `F` and `G` (fixed point: the
    /// weights' table error and the roundings).
    pub absolute: [Mat3; 2],
    /// Fixed point: the generator's proven bound (m/s) on the command's error,
    /// `ERROR_BOUND`.
    pub command_error: Option<f64>,
}

/// [`ModuleGains`] for the spec's `output.float`; a fixed-point design the generator
/// cannot build is an error (its message names what failed).
pub fn module_gains(
    spec: &Spec,
    f: &[Mat3],
    k: &[Mat3],
    g: &[Mat3],
) -> Result<ModuleGains, String> {
    let f32 = |ms: &[Mat3]| -> Vec<Mat3> {
        ms.iter()
            .map(|m| m.map(|row| row.map(|v| f64::from(v as f32))))
            .collect()
    };
    Ok(match spec.output.float {
        crate::spec::FloatType::F32 => ModuleGains {
            f: f32(f),
            k: f32(k),
            g: f32(g),
            relative: crate::prove::GAIN_ERROR_F32,
            absolute: [[[0.0; 3]; 3]; 2],
            command_error: None,
        },
        crate::spec::FloatType::F64 => ModuleGains {
            f: f.to_vec(),
            k: k.to_vec(),
            g: g.to_vec(),
            relative: crate::prove::GAIN_ERROR_F64,
            absolute: [[[0.0; 3]; 3]; 2],
            command_error: None,
        },
        crate::spec::FloatType::Fixed => {
            if !k.is_empty() {
                return Err("the integer controller has no integral action yet".into());
            }
            let d = crate::blueprint::fixed_design(spec, f, g)?;
            let (f, g) = d.real_gains();
            ModuleGains {
                f,
                k: Vec::new(),
                g,
                relative: 0.0,
                absolute: d.gain_error,
                command_error: Some(d.error_bound),
            }
        }
    })
}

/// `problem` with its feedforward `L_j` as the spec's module holds them (rounded to `f32`
/// for an f32 module; the integer module has no feedforward, which the spec's validation
/// refuses).
pub fn held_problem(spec: &Spec, problem: &Problem) -> Problem {
    Problem {
        feedforward: held_feedforward(spec, &problem.feedforward),
        ..problem.clone()
    }
}

/// The feedforward `L_j` as the spec's module holds them (rounded to `f32` for an f32
/// module).
pub fn held_feedforward(spec: &Spec, l: &[Dense]) -> Vec<Dense> {
    let round = |l: &Dense| match spec.output.float {
        crate::spec::FloatType::F32 => {
            Dense::from_fn(l.rows(), l.cols(), |r, c| f64::from(l.at(r, c) as f32))
        }
        _ => l.clone(),
    };
    l.iter().map(round).collect()
}

/// Proves the design `(x, (f, k, g))` (`k` empty for a P design) on the spec's whole workspace with the manipulator's own
/// `J(eta)` and every model-error vertex, for the gains as the spec's module holds them
/// ([`module_gains`]); `problem` carries the levels (from [`judged_problem`]). Returns the
/// report and the time it took.
pub fn prove(
    spec: &Spec,
    problem: &Problem,
    x: &Dense,
    (f, k, g): (&[Mat3], &[Mat3], &[Mat3]),
    settings: &crate::prove::ProofSettings,
) -> Result<(crate::prove::Proof, std::time::Duration), crate::prove::ProofError> {
    let started = std::time::Instant::now();
    let held = module_gains(spec, f, k, g).map_err(crate::prove::ProofError::Module)?;
    let problem = &held_problem(spec, problem);
    let target = crate::prove::Target {
        problem,
        plant: spec.manipulator.command_map(),
        rules: &spec.model.rules,
        workspace: spec.workspace.axes(),
        vertices: &spec.synthesis.model_error_vertices,
        x,
        f: &held.f,
        k: &held.k,
        g: &held.g,
        gain_error: held.relative,
        gain_error_abs: held.absolute,
        precision: spec.output.float.name(),
    };
    let proof = crate::prove::prove(&target, settings)?;
    Ok((proof, started.elapsed()))
}
