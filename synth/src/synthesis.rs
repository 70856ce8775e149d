//! Build, solve, check: turns Theorem 1's LMIs into gains that carry a certificate.
//!
//! [`synthesize`] builds the SDP ([`crate::lmi::build`]), solves it with Clarabel, forms
//! `F_j = M_j X^-1` and `G_j = N_j X^-1`, and checks the result independently of the
//! solver ([`crate::verify::verify`]). Only a certified design comes back as `Ok`; every
//! other outcome is a typed [`SynthesisError`] with its own message and exit code.
//! [`certify`] decides whether given gains carry the certificate.

use std::fmt;

use clarabel::solver::SolverStatus;
use faer::Mat;
use faer::Side;
use faer::linalg::solvers::Solve;

use crate::exit;
use crate::lmi::{self, Mode, Problem, SolveSettings};
use crate::mat3::{Mat3, Vec3, ZERO};
use crate::verify::{self, Certificate};

/// How the solver run went.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRun {
    /// Clarabel's status, e.g. `Solved`.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's solve time (s); not deterministic, never written to gains files.
    pub solve_time: f64,
    /// Decision variables.
    pub variables: usize,
    /// PSD cones.
    pub cones: usize,
}

/// A certified design.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Operating points, one per rule.
    pub points: Vec<Vec3>,
    /// Lyapunov matrix `X`.
    pub x: Mat3,
    /// `F_j`.
    pub f: Vec<Mat3>,
    /// `G_j` (exactly 0 when `N_j` was dropped).
    pub g: Vec<Mat3>,
    /// Whether `N_j` and the `eta_r` block were dropped (`A_r = 0`).
    pub reduced: bool,
    /// The independent check.
    pub certificate: Certificate,
    /// The solver run.
    pub solver: SolverRun,
    /// The settings it ran with.
    pub settings: SolveSettings,
}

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
    fn of(p: &Problem) -> Self {
        let mut added = Vec::new();
        if let Some(t) = p.sample_period {
            added.push(format!(
                "the sampled-data condition at {} Hz (synthesis.sample_rate_hz: a higher rate relaxes it)",
                1.0 / t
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
                write!(f, "internal error: Clarabel rejected the problem data: {e}")
            }
        }
    }
}

impl std::error::Error for SynthesisError {}

/// `Y X^-1` for symmetric positive definite `X` (Cholesky via faer), `None` if `X` is not.
pub fn right_divide(y: &Mat3, x: &Mat3) -> Option<Mat3> {
    let xm = Mat::from_fn(3, 3, |r, c| x[r][c]);
    let llt = xm.llt(Side::Lower).ok()?;
    // F = Y X^-1  <=>  X F^T = Y^T (X symmetric).
    let rhs = Mat::from_fn(3, 3, |r, c| y[c][r]);
    let ft = llt.solve(&rhs);
    let f = [0, 1, 2].map(|r| [0, 1, 2].map(|c| ft[(c, r)]));
    f.iter().flatten().all(|v| v.is_finite()).then_some(f)
}

fn run_of(sol: &lmi::Solution, sdp: &lmi::Sdp) -> SolverRun {
    SolverRun {
        status: format!("{:?}", sol.status),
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
    let sol = lmi::solve(sdp, settings).map_err(|e| SynthesisError::Setup(e.0))?;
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

/// Synthesises certified gains for `problem` (Theorem 1, feasibility form).
pub fn synthesize(
    problem: &Problem,
    points: &[Vec3],
    settings: &SolveSettings,
) -> Result<Design, SynthesisError> {
    let sdp = lmi::build(problem, Mode::Design, settings);
    let (sol, solver) = solved(problem, &sdp, settings)?;
    let gains = |ys: &[Mat3]| {
        ys.iter()
            .map(|y| right_divide(y, &sol.x))
            .collect::<Option<Vec<Mat3>>>()
    };
    let (Some(f), Some(g)) = (
        gains(&sol.m),
        if sdp.coupled() {
            gains(&sol.n)
        } else {
            Some(vec![ZERO; problem.rules()])
        },
    ) else {
        // X is not positive definite: the check below would say so too.
        let certificate = verify::verify(
            problem,
            &sol.x,
            &vec![ZERO; problem.rules()],
            &vec![ZERO; problem.rules()],
        );
        return Err(SynthesisError::NotCertified {
            solver,
            certificate: Box::new(certificate),
        });
    };
    let certificate = verify::verify(problem, &sol.x, &f, &g);
    if !certificate.certified {
        return Err(SynthesisError::NotCertified {
            solver,
            certificate: Box::new(certificate),
        });
    }
    Ok(Design {
        points: points.to_vec(),
        x: sol.x,
        f,
        g,
        reduced: !sdp.coupled(),
        certificate,
        solver,
        settings: *settings,
    })
}

/// What [`certify`] found for given gains.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyReport {
    /// The independent check of the gains with the best `X` found.
    pub certificate: Certificate,
    /// The best `X` found.
    pub x: Mat3,
    /// The solver's best margin `t` in `-(Xi_ij + Xi_ji) >= t I` (certified needs `t >= eps2`).
    pub t: f64,
    /// The bound `X <= x_max I` the margin was maximised under.
    pub x_max: f64,
    /// The solver run.
    pub solver: SolverRun,
}

/// Default bound on `X` when certifying given gains.
pub const DEFAULT_X_MAX: f64 = 1e3;

/// Decides whether gains `F_j`, `G_j` carry Theorem 1's certificate: with `M_j = F_j X`,
/// `N_j = G_j X` the LMIs are linear in `X`; maximise the margin over `eps1 I <= X <=
/// x_max I` and check the best `X` independently.
pub fn certify(
    problem: &Problem,
    f: &[Mat3],
    g: &[Mat3],
    x_max: f64,
    settings: &SolveSettings,
) -> Result<CertifyReport, SynthesisError> {
    let sdp = lmi::build(problem, Mode::Certify { f, g, x_max }, settings);
    let (sol, solver) = solved(problem, &sdp, settings)?;
    let certificate = verify::verify(problem, &sol.x, f, g);
    Ok(CertifyReport {
        certificate,
        x: sol.x,
        t: sol.t.unwrap_or(f64::NAN),
        x_max,
        solver,
    })
}
