//! The `--json` outputs of `synth`, as plain `Serialize` structs: each field is named and
//! typed once here, not assembled by hand at every call.

use serde::Serialize;

use crate::budget::SolveEstimate;
use crate::gains::RuleGains;
use crate::lmi::SdpSize;
use crate::mat3::Vec3;
use crate::sim::Outcome;
use crate::synthesis::{Design, Optimum};
use crate::verify::GridReport;

/// `synth check --json`: the report, and the LMI problem `synth solve` would build.
#[derive(Serialize)]
pub(super) struct Check<'a, R: Serialize> {
    #[serde(flatten)]
    pub(super) report: &'a R,
    pub(super) lmi: Lmi,
}

/// The size and the estimate of an LMI problem.
#[derive(Serialize)]
pub(super) struct Lmi {
    variables: usize,
    cones: usize,
    rows: usize,
    nonzeros_bound: usize,
    solves: usize,
    estimated_seconds: f64,
    estimated_bytes: f64,
    refused: Option<String>,
}

impl Lmi {
    pub(super) fn new(
        size: &SdpSize,
        solves: usize,
        e: &SolveEstimate,
        refused: Option<String>,
    ) -> Self {
        Lmi {
            variables: size.variables,
            cones: size.cones,
            rows: size.rows,
            nonzeros_bound: size.nonzeros,
            solves,
            estimated_seconds: e.seconds,
            estimated_bytes: e.bytes,
            refused,
        }
    }
}

/// The solver run.
#[derive(Serialize)]
struct Solver {
    name: &'static str,
    version: &'static str,
    status: String,
    iterations: u32,
    variables: usize,
    cones: usize,
}

/// `synth solve --json` for a certified design.
#[derive(Serialize)]
pub(super) struct Solved<'a> {
    status: &'static str,
    spec: &'a str,
    rules: usize,
    n_j_dropped: bool,
    gains: &'a [RuleGains],
    #[serde(rename = "X")]
    x: crate::dense::Dense,
    margin: f64,
    worst: String,
    lambda_min_x: f64,
    lambda_max_xi: f64,
    solver: Solver,
    solve_time_ms: f64,
    gains_file: String,
    module: Option<String>,
    /// The C module's header and source, when written.
    #[serde(skip_serializing_if = "Option::is_none")]
    c_module: Option<[String; 2]>,
    true_jacobian: Option<&'a GridReport>,
    validation: Option<&'a GridReport>,
    optimum: &'a Optimum,
    tendon_bound: Option<Vec3>,
    #[serde(skip_serializing_if = "Option::is_none")]
    proof: Option<ProofJson<'a>>,
    /// With `[synthesis.mode]`: the certificate with the arm's bending mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    mode_certificate: Option<&'a crate::gains::ModeCertificateInfo>,
    /// With `[manipulator.dynamics]`: the loop frozen at grid points with the spec's mode
    /// (samples, not part of the certificate).
    #[serde(skip_serializing_if = "Option::is_none")]
    frozen_mode: Option<crate::synthesis::ModeReport>,
}

/// Where a design was written, and its grid reports.
pub(super) struct Written<'a> {
    pub(super) gains_file: String,
    pub(super) module: Option<String>,
    pub(super) c_module: Option<[String; 2]>,
    pub(super) true_jacobian: Option<&'a GridReport>,
    pub(super) validation: Option<&'a GridReport>,
    pub(super) proof: Option<ProofJson<'a>>,
    pub(super) mode_certificate: Option<&'a crate::gains::ModeCertificateInfo>,
    pub(super) frozen_mode: Option<crate::synthesis::ModeReport>,
}

impl<'a> Solved<'a> {
    pub(super) fn new(
        spec: &'a str,
        d: &'a Design,
        gains: &'a [RuleGains],
        solve_time_ms: f64,
        w: Written<'a>,
    ) -> Self {
        let c = &d.certificate;
        Solved {
            status: "certified",
            spec,
            rules: d.points.len(),
            n_j_dropped: d.reduced,
            gains,
            x: d.x.clone(),
            margin: c.margin,
            worst: c.worst.to_string(),
            lambda_min_x: c.lambda_min_x,
            lambda_max_xi: c.lambda_max_xi,
            solver: Solver {
                name: "clarabel",
                version: crate::gains::CLARABEL_VERSION,
                status: d.solver.status.to_string(),
                iterations: d.solver.iterations,
                variables: d.solver.variables,
                cones: d.solver.cones,
            },
            solve_time_ms,
            gains_file: w.gains_file,
            module: w.module,
            c_module: w.c_module,
            true_jacobian: w.true_jacobian,
            validation: w.validation,
            optimum: &d.optimum,
            tendon_bound: c.tendon_bound.as_deref().and_then(crate::mat3::vec3),
            proof: w.proof,
            mode_certificate: w.mode_certificate,
            frozen_mode: w.frozen_mode,
        }
    }
}

/// `synth solve --json` when no certified design came out.
#[derive(Serialize)]
pub(super) struct Unsolved {
    pub(super) status: &'static str,
    pub(super) message: String,
    pub(super) solve_time_ms: f64,
}

/// The solver run of `synth certify`.
#[derive(Serialize)]
pub(super) struct CertifySolver {
    pub(super) status: String,
    pub(super) iterations: u32,
}

/// `synth certify --json`.
#[derive(Serialize)]
pub(super) struct Certified<'a> {
    pub(super) status: &'static str,
    pub(super) spec: &'a str,
    pub(super) gains_file: String,
    /// Where the one `X` behind every claim comes from.
    pub(super) witness: &'static str,
    /// The margin search's best `t` (absent when the search failed: `search_error`).
    pub(super) best_t: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) search_error: Option<String>,
    pub(super) eps2: f64,
    pub(super) x_max: f64,
    #[serde(rename = "X")]
    pub(super) x: crate::dense::Dense,
    pub(super) margin: f64,
    pub(super) worst: String,
    pub(super) lambda_min_x: f64,
    pub(super) lambda_max_xi: f64,
    pub(super) local_loop_abscissa: &'a [f64],
    pub(super) solver: Option<CertifySolver>,
    pub(super) true_jacobian: Option<&'a GridReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) proof: Option<ProofJson<'a>>,
    /// The independent check of the gains as the spec's module holds them.
    pub(super) rendered: &'a crate::gains::RenderedCheck,
    /// With `[synthesis.mode]`: the certificate with the arm's bending mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) mode: Option<super::mode::Judged>,
}

/// `synth certify --prove --json`'s `proof`.
#[derive(Serialize)]
pub(super) struct ProofJson<'a> {
    #[serde(flatten)]
    pub(super) proof: &'a crate::prove::Proof,
    pub(super) time_ms: f64,
}

/// One run of `synth simulate --json` or a row of `synth compare --json`.
#[derive(Serialize)]
pub(super) struct Run<'a> {
    controller: &'a str,
    timing: String,
    iae: f64,
    itae: f64,
    iav: f64,
    final_error: f64,
    max_error: f64,
    max_tendon_speed: f64,
    min_tendon_length: f64,
    left_workspace_at: Option<f64>,
    stopped: Option<&'a str>,
    t_end: f64,
    steps: usize,
    rejected: usize,
    evaluations: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) spec: Option<&'a str>,
    /// The real loop's imperfections, when there are any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) imperfections: Option<crate::sim::Imperfections>,
    /// The arm's dynamics, when there are any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) dynamics: Option<crate::dynamics::ArmDynamics>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) tick_ns: Option<f64>,
}

impl<'a> Run<'a> {
    pub(super) fn new(o: &'a Outcome, rate: Option<f64>) -> Self {
        let i = &o.indices;
        Run {
            controller: &o.controller,
            timing: rate.map_or("continuous".to_string(), |r| format!("sampled at {r} Hz")),
            iae: i.iae,
            itae: i.itae,
            iav: i.iav,
            final_error: i.final_error,
            max_error: i.max_error,
            max_tendon_speed: i.max_tendon_speed,
            min_tendon_length: i.min_tendon_length,
            left_workspace_at: o.flags.left_workspace_at,
            stopped: o.stopped.as_deref(),
            t_end: o.t_end,
            steps: o.stats.steps,
            rejected: o.stats.rejected,
            evaluations: o.stats.evaluations,
            spec: None,
            imperfections: None,
            dynamics: None,
            tick_ns: None,
        }
    }
}

/// `synth compare --json`.
#[derive(Serialize)]
pub(super) struct Compared<'a> {
    pub(super) spec: &'a str,
    pub(super) controllers: Vec<Run<'a>>,
}
