//! Gains files: what `synth solve` writes (`generated/gains/<name>.gains.toml`) and what
//! `synth certify`, the simulator and the code generator read.
//!
//! A gains file holds, per rule, the operating point and `F_j`, `G_j`; for a design made
//! by arcsynth also `X`, the certificate, the solver's name, version, settings and status,
//! the spec's SHA-256 and arcsynth's version. Hand-written gains files (the paper's printed
//! gains, say) need only `[design] spec_name` and the rules. Writing is atomic (a
//! temporary file renamed into place) and deterministic: the same design gives the same
//! bytes.

pub mod arm;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::dense::Dense;
use crate::diag::{self, InputError};
use crate::lmi::SolveSettings;
use crate::mat3::{Mat3, Vec3};
use crate::spec::Spec;
use crate::synthesis::Design;

pub use crate::ARCSYNTH_VERSION;
pub use crate::synthesis::modal::{ModeCellInfo, ModeCertificateInfo};
/// Clarabel's version, from `Cargo.lock` at build time.
pub const CLARABEL_VERSION: &str = env!("SYNTH_CLARABEL_VERSION");

/// A gains file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsFile {
    /// What the gains are for and where they came from.
    pub design: DesignInfo,
    /// The certificate (designs made by `synth solve`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<CertificateInfo>,
    /// What the objective reached (designs made by `synth solve`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimum: Option<crate::synthesis::Optimum>,
    /// The solver run (designs made by `synth solve`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverInfo>,
    /// Per rule: operating point, `F_j`, `G_j`.
    pub rule: Vec<RuleGains>,
}

/// `[design]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignInfo {
    /// Name of the spec the gains are for.
    pub spec_name: String,
    /// Path of that spec, as given to `synth solve`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec_file: Option<String>,
    /// SHA-256 of what the design depends on in the spec (`Spec::design_sha256`: all but
    /// `[simulation]` and `[manipulator.dynamics]`); when present, readers check it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec_sha256: Option<String>,
    /// Where the gains come from (`synth solve`, or a citation).
    pub source: String,
    /// arcsynth's version, for designs it made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arcsynth_version: Option<String>,
    /// The synthesis objective.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<crate::lmi::Objective>,
    /// Whether `N_j` was dropped because `A_r = 0` (then every `G_j` is exactly 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_j_dropped: Option<bool>,
    /// Number of rules.
    pub rules: usize,
}

/// `[certificate]`: the independent check (`verify`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CertificateInfo {
    /// `"certified"`.
    pub status: String,
    /// `sigma1`.
    pub sigma1: f64,
    /// `sigma2`.
    pub sigma2: f64,
    /// `eps1`.
    pub eps1: f64,
    /// `eps2`.
    pub eps2: f64,
    /// Smallest slack over every condition.
    pub margin: f64,
    /// Where it is.
    pub worst: String,
    /// `lambda_min(X)`.
    pub lambda_min_x: f64,
    /// Largest `lambda_max(Xi_ij + Xi_ji)`.
    pub lambda_max_xi: f64,
    /// Tolerance granted to the tightest condition.
    pub tolerance: f64,
    /// The Lyapunov matrix `X` (`V = e' X^-1 e`; with integral action 6 x 6, `V = xi'
    /// X^-1 xi` for `xi = [e; z]`).
    #[serde(rename = "X")]
    pub x: Dense,
    /// The control rate (Hz) the sampled-data condition was imposed for, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate_hz: Option<f64>,
    /// The same condition with the manipulator's own `J(eta)` on a grid of the workspace
    /// (when the spec asks for it with `synthesis.certify_grid`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_jacobian: Option<crate::verify::GridReport>,
    /// For `robust = "grid"` designs: the same check on a grid three times finer than the
    /// one imposed, which tells what holds between the imposed points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<crate::verify::GridReport>,
    /// The decay rate `alpha` (1/s) the conditions hold with (`V' <= -2 alpha V`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decay_rate: Option<f64>,
    /// The norm bound `delta` on the model error the conditions hold for, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_error_bound: Option<f64>,
    /// Radius `r0` (m) of the ball of initial errors inside the ellipsoid `E`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_initial_error: Option<f64>,
    /// The tendon-speed limit (m/s) imposed, if any.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::de"
    )]
    pub max_tendon_speed: Option<Vec3>,
    /// Per tendon, the largest speed (m/s) the controller asks for with the error in `E`
    /// (checked independently of the solver), when there is an ellipsoid.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::de"
    )]
    pub tendon_bound: Option<Vec3>,
    /// Whether the ellipsoid's invariance, on which the tendon bound rests, is `"proved"`
    /// (`A_r = 0`, by the decay rate), `"checked"` (with feedforward: eq. FF4 on the fuzzy
    /// model and at the robust points) or `"assumed"` (`A_r != 0`, docs/synthesis.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope_invariance: Option<String>,
    /// With `synthesis.prove = true`: the proof on the whole workspace (`synth::prove`),
    /// for the gains as the module holds them; readers re-prove with `synth certify
    /// --prove` rather than trust it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proof: Option<crate::prove::Proof>,
    /// The independent check again, for the gains as the generated module holds them
    /// (rounded to its precision).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rendered: Option<RenderedCheck>,
    /// The bandwidth bound (1/s) the conditions hold with (`synthesis.max_bandwidth`): the
    /// loop's poles at real parts `>= -max_bandwidth`, on the fuzzy model and at the robust
    /// points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_bandwidth: Option<f64>,
    /// With `[synthesis.mode]`: the certificate of the loop with the arm's first bending
    /// mode over a range (docs/dynamics.md), for the gains as the module holds them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<ModeCertificateInfo>,
}

/// `[certificate.rendered]`: Theorem 1's conditions checked again (`verify`, independent of
/// the solver) for the gains as the module holds them, with the same `X` and levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderedCheck {
    /// `"f32"`, `"f64"` or `"fixed"`.
    pub precision: String,
    /// Whether every condition holds.
    pub certified: bool,
    /// Smallest slack.
    pub margin: f64,
    /// Where it is.
    pub worst: String,
    /// Per tendon, the largest speed (m/s) the gains as held ask for with the state in the
    /// ellipsoid `E` (the bound the module's header states), when there is one.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::de"
    )]
    pub tendon_bound: Option<Vec3>,
    /// Fixed point: the generator's proven bound (m/s) on `|control_fixed - eq. (29)|`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<f64>,
    /// Fixed point: the largest bound on a blended gain's error (absolute), which the proof
    /// covers entry by entry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_error: Option<f64>,
}

impl CertificateInfo {
    /// Records the whole-workspace proof. With feedforward the ellipsoid's invariance (eq.
    /// FF4) is then `"proved"` when the proof covers it on the whole workspace.
    pub fn attach_proof(&mut self, proof: crate::prove::Proof) {
        let covers = proof.proved_fraction >= 1.0
            && proof
                .conditions
                .iter()
                .any(|n| n == crate::prove::INVARIANCE);
        if covers && self.envelope_invariance.as_deref() == Some("checked") {
            self.envelope_invariance = Some("proved".into());
        }
        self.proof = Some(proof);
    }
}

impl RenderedCheck {
    /// Checks the gains `spec`'s module holds for the design `(x, f, g)` against
    /// `problem` (the spec's levels).
    pub fn of(
        spec: &Spec,
        problem: &crate::lmi::Problem,
        x: &Dense,
        (f, k, g): (&[Mat3], &[Mat3], &[Mat3]),
    ) -> Result<RenderedCheck, String> {
        let held = crate::synthesis::module_gains(spec, f, k, g)?;
        let problem = &crate::synthesis::held_problem(spec, problem);
        let c = crate::verify::verify(problem, x, &held.f, &held.k, &held.g);
        let fixed = spec.output.float == crate::spec::FloatType::Fixed;
        Ok(RenderedCheck {
            precision: spec.output.float.name().into(),
            certified: c.certified,
            margin: c.margin,
            worst: c.worst.to_string(),
            tendon_bound: c.tendon_bound.as_deref().and_then(crate::mat3::vec3),
            error_bound: held.command_error,
            gain_error: fixed.then(|| {
                held.absolute
                    .iter()
                    .flatten()
                    .flatten()
                    .fold(0.0, |m: f64, v| m.max(*v))
            }),
        })
    }

    /// One sentence for a module's header.
    pub fn sentence(&self) -> String {
        let held = match self.precision.as_str() {
            "f32" => "rounded to f32",
            "fixed" => "rounded to integers",
            _ => "as computed, in f64",
        };
        let verdict = if self.certified {
            format!("certified, worst margin {:.3e}", self.margin)
        } else {
            format!(
                "NOT certified, worst margin {:.3e} at {}",
                self.margin, self.worst
            )
        };
        format!(
            "The gains as the generated module holds them ({held}) were checked again, independently of the solver: {verdict}."
        )
    }
}

/// `[solver]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverInfo {
    /// `"clarabel"`.
    pub name: String,
    /// Its version.
    pub version: String,
    /// Its final status.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Decision variables.
    pub variables: usize,
    /// PSD cones.
    pub cones: usize,
    /// The BLAS and LAPACK under its PSD cones ([`linalg::DESCRIPTION`]; files written
    /// before it was recorded linked OpenBLAS, whose kernels depend on the processor).
    #[serde(default = "unrecorded")]
    pub linear_algebra: String,
    /// Settings it ran with.
    pub settings: SolveSettings,
}

fn unrecorded() -> String {
    "unrecorded (OpenBLAS, kernels chosen by the processor)".into()
}

/// `[[rule]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleGains {
    /// Operating point `eta_j`.
    #[serde(deserialize_with = "crate::exact::de")]
    pub point: Vec3,
    /// `F_j`.
    #[serde(rename = "F", deserialize_with = "crate::exact::de")]
    pub f: Mat3,
    /// `K_j`, the integral gain (integral designs only).
    #[serde(
        rename = "K",
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::de"
    )]
    pub k: Option<Mat3>,
    /// `G_j`.
    #[serde(rename = "G", deserialize_with = "crate::exact::de")]
    pub g: Mat3,
    /// `L_j`, the feedforward of the reference input (3 x m; designs with
    /// `synthesis.feedforward = true` only, docs/synthesis.md).
    #[serde(rename = "L", default, skip_serializing_if = "Option::is_none")]
    pub l: Option<Dense>,
}

impl GainsFile {
    /// With `[synthesis.mode]`, searches the certificate with the mode for the file's gains
    /// (as the module holds them) and records it in the file's certificate; without, does
    /// nothing. `synth solve` writes nothing when this fails.
    pub fn attach_mode(
        &mut self,
        spec: &Spec,
        settings: &SolveSettings,
    ) -> Result<(), crate::synthesis::modal::Failure> {
        let (f, k, g, l) = (self.f(), self.k(), self.g(), self.l());
        match crate::synthesis::modal::certificate(spec, (&f, &k, &g, &l), settings) {
            None => Ok(()),
            Some(Ok(info)) => {
                if let Some(c) = self.certificate.as_mut() {
                    c.mode = Some(info);
                }
                Ok(())
            }
            Some(Err(e)) => Err(e),
        }
    }

    /// The gains file for a certified design of `spec` (read from `spec_file`); with the
    /// true-Jacobian grid check when the spec asks for it (`synthesis.certify_grid`).
    pub fn from_design(spec: &Spec, spec_file: &str, d: &Design) -> Self {
        let c = &d.certificate;
        let s = &spec.synthesis;
        // The grid reports check every condition the design claims with the true J(eta):
        // Theorem 1's with the decay rate reached, and the sampled-data one at its rate.
        let problem = crate::lmi::Problem {
            decay: d.optimum.decay_rate,
            ..crate::synthesis::problem_of(spec)
        };
        GainsFile {
            design: DesignInfo {
                spec_name: spec.name.clone(),
                spec_file: Some(spec_file.to_string()),
                spec_sha256: Some(spec.design_sha256.clone()),
                source: "synth solve".into(),
                arcsynth_version: Some(ARCSYNTH_VERSION.into()),
                objective: Some(d.optimum.objective),
                n_j_dropped: Some(d.reduced),
                rules: d.points.len(),
            },
            certificate: Some(CertificateInfo {
                status: "certified".into(),
                sigma1: s.sigma1,
                sigma2: s.sigma2,
                eps1: s.eps1,
                eps2: s.eps2,
                margin: c.margin,
                worst: c.worst.to_string(),
                lambda_min_x: c.lambda_min_x,
                lambda_max_xi: c.lambda_max_xi,
                tolerance: c.tolerance,
                x: d.x.clone(),
                sample_rate_hz: s.sample_rate_hz,
                true_jacobian: s
                    .certify_grid
                    .map(|n| crate::synthesis::true_jacobian(spec, &problem, &d.gains(), n)),
                validation: s
                    .certify_grid
                    .filter(|_| s.robust_grid)
                    .map(|n| crate::synthesis::true_jacobian(spec, &problem, &d.gains(), 3 * n)),
                decay_rate: (d.optimum.decay_rate > 0.0).then_some(d.optimum.decay_rate),
                model_error_bound: s.model_error_bound,
                max_initial_error: s.max_initial_error,
                max_tendon_speed: s.max_tendon_speed,
                tendon_bound: c.tendon_bound.as_deref().and_then(crate::mat3::vec3),
                envelope_invariance: c.envelope_invariant.map(|p| {
                    match (p, problem.feedforward.is_empty()) {
                        (true, true) => "proved",
                        (true, false) => "checked",
                        (false, _) => "assumed",
                    }
                    .to_string()
                }),
                proof: None,
                rendered: RenderedCheck::of(spec, &problem, &d.x, (&d.f, &d.k, &d.g)).ok(),
                max_bandwidth: s.max_bandwidth,
                mode: None,
            }),
            optimum: Some(d.optimum.clone()),
            solver: Some(SolverInfo {
                name: "clarabel".into(),
                version: CLARABEL_VERSION.into(),
                status: d.solver.status.to_string(),
                iterations: d.solver.iterations,
                variables: d.solver.variables,
                cones: d.solver.cones,
                linear_algebra: linalg::DESCRIPTION.into(),
                settings: d.settings,
            }),
            rule: d
                .points
                .iter()
                .zip(d.f.iter().zip(&d.g))
                .enumerate()
                .map(|(j, (p, (f, g)))| RuleGains {
                    point: *p,
                    f: *f,
                    k: d.k.get(j).copied(),
                    g: *g,
                    l: d.l.get(j).cloned(),
                })
                .collect(),
        }
    }

    /// The file name of the gains of spec `name`: `<name>.gains.toml`, which no spec
    /// file of that name (`<name>.toml`) can be.
    pub fn file_name(name: &str) -> String {
        format!("{name}.gains.toml")
    }

    /// The file's text: a header (the command escaped, so that no path can end the comment
    /// line), then TOML. The text is parsed back and must give `self` again before it is
    /// returned: what is written is what was checked.
    pub fn to_toml(&self, command: &str) -> Result<String, String> {
        let body =
            toml::to_string(self).map_err(|e| format!("cannot encode the gains file: {e}"))?;
        let text = format!(
            "# Gains for spec `{}`, generated by `{}`.\n# Do not edit: regenerate with `scripts/regenerate`.\n\n{body}",
            self.design.spec_name,
            codegen::escape_text(command)
        );
        match toml::from_str::<GainsFile>(&text) {
            Ok(back) if back == *self => Ok(text),
            Ok(_) => Err("the rendered gains file does not read back as the design (a bug of arcsynth's); nothing was written".into()),
            Err(e) => Err(format!(
                "the rendered gains file does not parse ({}); nothing was written",
                e.message().trim_end()
            )),
        }
    }

    /// `F_j`, in rule order.
    pub fn f(&self) -> Vec<Mat3> {
        self.rule.iter().map(|r| r.f).collect()
    }

    /// `K_j`, in rule order; empty when no rule has one (a P design).
    pub fn k(&self) -> Vec<Mat3> {
        self.rule.iter().filter_map(|r| r.k).collect()
    }

    /// `G_j`, in rule order.
    pub fn g(&self) -> Vec<Mat3> {
        self.rule.iter().map(|r| r.g).collect()
    }

    /// `L_j`, in rule order; empty when no rule has one (no feedforward).
    pub fn l(&self) -> Vec<Dense> {
        self.rule.iter().filter_map(|r| r.l.clone()).collect()
    }

    /// The problem the file's gains are judged against: every level from the spec
    /// ([`crate::synthesis::judged_problem`]), the feedforward from the file (it is a gain,
    /// part of what is judged).
    pub fn judged_problem(&self, spec: &Spec) -> crate::lmi::Problem {
        let claimed = self.certificate.as_ref().and_then(|c| c.decay_rate);
        crate::lmi::Problem {
            feedforward: self.l(),
            ..crate::synthesis::judged_problem(spec, claimed)
        }
    }

    /// Reads a gains file and checks it against `spec`: same name, same rule count, the
    /// same operating points, and (when recorded) the same spec hash.
    pub fn load_for(path: &Path, spec: &Spec) -> Result<GainsFile, InputError> {
        let source = diag::read_input(path, "gains")?;
        let file: GainsFile = diag::parse_toml(path, &source)?;
        let whose = (
            spec.name.as_str(),
            spec.design_sha256.as_str(),
            spec.file.as_path(),
        );
        let mut p = file
            .design
            .mismatches(whose, file.rule.len(), spec.model.len());
        p.extend(level_mismatches(&file, spec));
        p.extend(shape_mismatches(&file, spec));
        for (j, (r, lm)) in file.rule.iter().zip(&spec.model.local).enumerate() {
            if r.point
                .iter()
                .zip(&lm.point)
                .any(|(a, b)| (a - b).abs() > 1e-12 * b.abs().max(1e-3))
            {
                p.push((
                    format!("rule[{j}].point"),
                    format!(
                        "expected rule {}'s operating point {:?} (from the spec), found {:?}",
                        j + 1,
                        lm.point,
                        r.point
                    ),
                ));
            }
        }
        if p.is_empty() {
            Ok(file)
        } else {
            Err(InputError::at_fields(path, &source, p))
        }
    }
}

impl DesignInfo {
    /// Where a gains file's design is not for the spec `(name, design hash, file)` of
    /// `rules` rules (the file holding `in_file` of them), as `(field, message)`: another
    /// name, another recorded hash, another rule count.
    pub fn mismatches(
        &self,
        (name, sha256, spec_file): (&str, &str, &Path),
        in_file: usize,
        rules: usize,
    ) -> Vec<(String, String)> {
        let mut p = Vec::new();
        if self.spec_name != name {
            p.push((
                "design.spec_name".into(),
                format!(
                    "expected gains for spec `{name}`, found gains for `{}`",
                    self.spec_name
                ),
            ));
        }
        if let Some(h) = self.spec_sha256.as_ref().filter(|h| **h != sha256) {
            p.push((
                "design.spec_sha256".into(),
                format!(
                    "expected the SHA-256 of the design part of {} ({sha256}; everything but [simulation] and [manipulator.dynamics]), found {h}: the gains were made for another version of the spec's design; regenerate them with `synth solve`",
                    crate::diag::shown(spec_file)
                ),
            ));
        }
        if in_file != rules || self.rules != rules {
            p.push((
                "rule".into(),
                format!(
                    "expected {rules} rules (the spec's), found {in_file} [[rule]] entries and design.rules = {}",
                    self.rules
                ),
            ));
        }
        p
    }
}

/// Where the file's design has another shape than the spec's: a `K` per rule exactly when
/// the spec asks for integral action, and an `X` of the state's size (3 x 3, or 6 x 6 with
/// integral action), as `(field, message)`.
pub fn shape_mismatches(file: &GainsFile, spec: &Spec) -> Vec<(String, String)> {
    let integral = spec.synthesis.integral;
    let mut out = Vec::new();
    for (j, r) in file.rule.iter().enumerate() {
        if r.k.is_some() != integral {
            out.push((
                format!("rule[{j}].K"),
                if integral {
                    format!("the spec asks for integral action (synthesis.integral = true): expected rule {}'s K", j + 1)
                } else {
                    format!("the spec's design has no integral action: expected no K in rule {}", j + 1)
                },
            ));
        }
    }
    let inputs = spec.reference.inputs();
    for (j, r) in file.rule.iter().enumerate() {
        let field = format!("rule[{j}].L");
        match (&r.l, spec.synthesis.feedforward) {
            (None, true) => out.push((field, format!("the spec's design feeds r forward (synthesis.feedforward = true): expected rule {}'s L", j + 1))),
            (Some(_), false) => out.push((field, format!("the spec's design has no feedforward: expected no L in rule {}", j + 1))),
            (Some(l), true) if l.rows() != 3 || l.cols() != inputs || !l.is_finite() => out.push((
                field,
                format!("expected 3 rows of {inputs} finite numbers (the reference inputs), found {} x {}", l.rows(), l.cols()),
            )),
            _ => {}
        }
    }
    if let Some(c) = &file.certificate {
        let n = crate::lmi::state_dim(integral);
        if c.x.rows() != n || c.x.cols() != n {
            out.push((
                "certificate.X".into(),
                format!(
                    "expected a {n} x {n} Lyapunov matrix (the state's size), found {} x {}",
                    c.x.rows(),
                    c.x.cols()
                ),
            ));
        }
    }
    out
}

/// Every level a gains file records that differs from the spec's, as `(field, message)`.
///
/// A gains file under judgment supplies gains only: the levels a design is checked against
/// (sigma, eps, decay rate, sample rate, model error, tendon limit) come from the spec, and
/// a recorded level that disagrees is an error naming both, never a level to check with.
/// The one level a spec leaves open is the decay rate of `objective = "max-decay"`: there
/// the file's rate is a claim, which must be a finite number `>= 0` and is then checked.
pub fn level_mismatches(file: &GainsFile, spec: &Spec) -> Vec<(String, String)> {
    let Some(c) = &file.certificate else {
        return Vec::new();
    };
    let s = &spec.synthesis;
    let mut out = Vec::new();
    let mut same = |field: &str,
                    spec_field: &str,
                    file_v: Option<String>,
                    spec_v: Option<String>| {
        if file_v != spec_v {
            let spec_says = spec_v.as_ref().map_or_else(
                || format!("does not set {spec_field}"),
                |v| format!("says {spec_field} = {v}"),
            );
            out.push((
                format!("certificate.{field}"),
                format!(
                    "expected the spec's level ({} {spec_says}), found {}: a gains file supplies gains only, and is judged against the spec's levels; regenerate it with `synth solve`",
                    crate::diag::shown(&spec.file),
                    file_v.as_deref().unwrap_or("no value")
                ),
            ));
        }
    };
    let num = |v: f64| Some(crate::diag::Num(v).to_string());
    let opt = |v: Option<f64>| v.map(|v| crate::diag::Num(v).to_string());
    let vec = |v: Option<Vec3>| v.map(|v| format!("{v:?}"));
    same("sigma1", "synthesis.sigma1", num(c.sigma1), num(s.sigma1));
    same("sigma2", "synthesis.sigma2", num(c.sigma2), num(s.sigma2));
    same("eps1", "synthesis.eps1", num(c.eps1), num(s.eps1));
    same("eps2", "synthesis.eps2", num(c.eps2), num(s.eps2));
    same(
        "sample_rate_hz",
        "synthesis.sample_rate_hz",
        opt(c.sample_rate_hz),
        opt(s.sample_rate_hz),
    );
    same(
        "model_error_bound",
        "synthesis.model_error_bound",
        opt(c.model_error_bound),
        opt(s.model_error_bound),
    );
    same(
        "max_initial_error",
        "synthesis.max_initial_error",
        opt(c.max_initial_error),
        opt(s.max_initial_error),
    );
    same(
        "max_tendon_speed",
        "synthesis.max_tendon_speed",
        vec(c.max_tendon_speed),
        vec(s.max_tendon_speed),
    );
    let spec_decay = (s.decay_rate > 0.0).then_some(s.decay_rate);
    if s.objective == crate::lmi::Objective::MaxDecay {
        if let Some(a) = c.decay_rate.filter(|a| !(a.is_finite() && *a >= 0.0)) {
            out.push((
                "certificate.decay_rate".into(),
                format!(
                    "expected a decay rate >= 0 (1/s) claimed by a max-decay design, found {}",
                    crate::diag::Num(a)
                ),
            ));
        }
    } else {
        same(
            "decay_rate",
            "synthesis.decay_rate",
            opt(c.decay_rate),
            opt(spec_decay),
        );
    }
    out
}

/// Why the gains of `file` do not carry the certificate for `spec`, checked with the
/// file's own `X` against the spec's levels by the independent check; `None` when they
/// do. A file without `X` (hand-written gains) is not certified.
pub fn not_certified_because(spec: &Spec, file: &GainsFile) -> Option<String> {
    let Some(c) = &file.certificate else {
        return Some("the gains file records no Lyapunov matrix X".into());
    };
    let problem = file.judged_problem(spec);
    let cert = crate::verify::verify(&problem, &c.x, &file.f(), &file.k(), &file.g());
    (!cert.certified).then(|| {
        format!(
            "with the file's X the independent check fails at {} (margin {:.3e})",
            cert.worst, cert.margin
        )
    })
}
