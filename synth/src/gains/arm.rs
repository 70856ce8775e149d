//! The gains file of an arm given by `[[section]]` (`synth solve` writes
//! `generated/gains/<name>.gains.toml`): the law in tendon space, `u = sum_j w_j (F_j e +
//! G_j eta_r (+ K_j z))` with `F_j`, `G_j`, `K_j` of one row per tendon and `3 S` columns,
//! and the certificate of exactly those numbers.
//!
//! The certificate is the independent check of the gains as the file holds them (read back
//! from its text) against the plants `J(eta_i)` of one column per tendon
//! ([`crate::synthesis::arm::check_in_tendons`]): not in the law's coordinates the solver
//! used, and never with levels read from the file (they are the spec's).

use serde::{Deserialize, Serialize};

use super::{ARCSYNTH_VERSION, CLARABEL_VERSION, DesignInfo, SolverInfo};
use std::path::Path;

use crate::dense::Dense;
use crate::diag::{self, InputError};
use crate::spec::ArmSpec;
use crate::synthesis::Optimum;
use crate::synthesis::arm::{ArmDesign, ArmGridReport};
use crate::verify::Certificate;

/// An arm's gains file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmGainsFile {
    /// Where the gains come from.
    pub design: DesignInfo,
    /// The arm's sizes and the coordinates of the law.
    pub arm: ArmInfo,
    /// The independent check of the gains below, in tendon space.
    pub certificate: ArmCertificateInfo,
    /// What the objective reached.
    pub optimum: Optimum,
    /// The solver run.
    pub solver: SolverInfo,
    /// Per rule, its operating point and gains.
    pub rule: Vec<ArmRuleGains>,
}

/// The arm a gains file is for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmInfo {
    /// Sections `S`.
    pub sections: usize,
    /// Task variables `3 S`: the section ends' positions, base frame.
    pub task_variables: usize,
    /// Tendons, sections in order.
    pub tendons: usize,
    /// `R` (tendons x `3 S`, orthonormal columns spanning the range of the routing matrix)
    /// when there are more tendons than task variables: every command `u = R v` is then a
    /// consistent set of tendon speeds, and the gains below are `R` times the law's. Absent
    /// when `R = I`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tendon_map: Option<Dense>,
}

/// The certificate of an arm's gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmCertificateInfo {
    /// `"certified"`.
    pub status: String,
    /// What was checked: the gains as written, in tendon space.
    pub checked: String,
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
    /// The Lyapunov matrix `X` (`3 S x 3 S`, or `6 S x 6 S` with integral action).
    #[serde(rename = "X")]
    pub x: Dense,
    /// The control rate (Hz) of the sampled-data condition, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_rate_hz: Option<f64>,
    /// The decay rate (1/s) the conditions hold with, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decay_rate: Option<f64>,
    /// The norm bound on the model error, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_error_bound: Option<f64>,
    /// The bandwidth bound (1/s) the conditions hold with (`synthesis.max_bandwidth`): the
    /// loop's poles at real parts `>= -max_bandwidth` on the fuzzy model's rule pairs
    /// (docs/synthesis.md, "Bandwidth"); not at the grid points, not proved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_bandwidth: Option<f64>,
    /// `robust = "grid"`: the conditions imposed and checked with the arm's own `J(eta)` at
    /// this many points (the product of the sections' `certify_grid` grids, each at every
    /// model-error vertex). A claim on these samples, not on the whole workspace.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_points: Option<usize>,
    /// With `certify_grid`: the conditions with the arm's own `J(eta)` on the product of the
    /// sections' grids, for the gains below (a sampled check, not a proof).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_jacobian: Option<ArmGridReport>,
    /// Radius (m) of the ball of initial errors in the ellipsoid, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_initial_error: Option<f64>,
    /// The tendon-speed limit (m/s) imposed, one per tendon, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_tendon_speed: Option<Vec<f64>>,
    /// Per tendon, the largest speed (m/s) the gains ask for with the error in the
    /// ellipsoid, when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tendon_bound: Option<Vec<f64>>,
    /// Whether the ellipsoid's invariance is `"proved"` (`A_r = 0`) or `"assumed"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope_invariance: Option<String>,
    /// With `robust = "proved"` or `prove = true` (one section): the proof on the whole
    /// workspace box (`synth::prove`, in the law's rates), for the law the module computes
    /// from the gains below (rounded to its precision, its inconsistent part removed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proof: Option<crate::prove::Proof>,
}

/// One rule's gains in tendon space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmRuleGains {
    /// Operating point `eta_j` (`3 S`).
    pub point: Vec<f64>,
    /// `F_j` (tendons x `3 S`).
    #[serde(rename = "F")]
    pub f: Dense,
    /// `K_j` (tendons x `3 S`; integral designs only).
    #[serde(rename = "K", default, skip_serializing_if = "Option::is_none")]
    pub k: Option<Dense>,
    /// `G_j` (tendons x `3 S`).
    #[serde(rename = "G")]
    pub g: Dense,
}

impl ArmGainsFile {
    /// The file of `design` for `spec`, its gains in tendon space (`gains`, as
    /// [`crate::synthesis::arm::tendon_gains`] gives them), `certificate` their check and
    /// `robust_points` the grid points it imposed.
    pub fn new(
        spec: &ArmSpec,
        spec_file: &str,
        design: &ArmDesign,
        gains: &[Vec<Dense>; 3],
        (certificate, robust_points): (&Certificate, usize),
    ) -> Self {
        let (s, c) = (&spec.synthesis, certificate);
        ArmGainsFile {
            design: DesignInfo {
                spec_name: spec.name.clone(),
                spec_file: Some(spec_file.to_string()),
                spec_sha256: Some(spec.design_sha256.clone()),
                source: "synth solve".into(),
                arcsynth_version: Some(ARCSYNTH_VERSION.into()),
                objective: Some(design.optimum.objective),
                n_j_dropped: Some(design.reduced),
                rules: design.points.len(),
            },
            arm: ArmInfo {
                sections: spec.sections(),
                task_variables: spec.task(),
                tendons: spec.model.arm.tendons(),
                tendon_map: crate::synthesis::arm::tendon_map(&spec.model.arm),
            },
            certificate: ArmCertificateInfo {
                status: "certified".into(),
                checked: format!(
                    "the gains below as written, in tendon space: the plants J(eta_i) of {} columns",
                    spec.model.arm.tendons()
                ),
                sigma1: s.sigma1,
                sigma2: s.sigma2,
                eps1: s.eps1,
                eps2: s.eps2,
                margin: c.margin,
                worst: c.worst.to_string(),
                lambda_min_x: c.lambda_min_x,
                lambda_max_xi: c.lambda_max_xi,
                tolerance: c.tolerance,
                x: design.x.clone(),
                sample_rate_hz: s.sample_rate_hz,
                decay_rate: (design.optimum.decay_rate > 0.0).then_some(design.optimum.decay_rate),
                model_error_bound: s.model_error_bound,
                max_bandwidth: s.max_bandwidth,
                robust_points: (robust_points > 0).then_some(robust_points),
                true_jacobian: None,
                max_initial_error: s.max_initial_error,
                max_tendon_speed: s.max_tendon_speed.clone(),
                tendon_bound: c.tendon_bound.clone(),
                envelope_invariance: c
                    .envelope_invariant
                    .map(|p| if p { "proved" } else { "assumed" }.to_string()),
                proof: None,
            },
            optimum: design.optimum.clone(),
            solver: SolverInfo {
                name: "clarabel".into(),
                version: CLARABEL_VERSION.into(),
                status: design.solver.status.to_string(),
                iterations: design.solver.iterations,
                variables: design.solver.variables,
                cones: design.solver.cones,
                linear_algebra: linalg::DESCRIPTION.into(),
                settings: design.settings,
            },
            rule: rules(design, gains),
        }
    }

    /// Reads an arm's gains file and checks it against `spec`: the same name and (when
    /// recorded) design hash, one rule per rule of the spec at its operating point, `F_j` and
    /// `G_j` of one row per tendon and `3 S` columns, a `K_j` exactly when the spec asks for
    /// integral action, and `X` of the state's size.
    pub fn load_for(path: &Path, spec: &ArmSpec) -> Result<ArmGainsFile, InputError> {
        let source = diag::read_input(path, "gains")?;
        let file: ArmGainsFile = diag::parse_toml(path, &source)?;
        let whose = (
            spec.name.as_str(),
            spec.design_sha256.as_str(),
            spec.file.as_path(),
        );
        let rules = spec.model.local.len();
        let mut p = file.design.mismatches(whose, file.rule.len(), rules);
        if p.is_empty() {
            // Rule by rule only where the rules are the spec's in number and name.
            p.extend(file.shape_problems(spec));
        }
        if p.is_empty() {
            Ok(file)
        } else {
            Err(InputError::at_fields(path, &source, p))
        }
    }

    /// Where the file's gains, `X` or points have another shape than `spec`'s arm asks.
    fn shape_problems(&self, spec: &ArmSpec) -> Vec<(String, String)> {
        let (t, n, integral) = (
            spec.task(),
            spec.model.arm.tendons(),
            spec.synthesis.integral,
        );
        let mut out = Vec::new();
        let shaped = |m: &Dense| m.rows() == n && m.cols() == t;
        for (j, (r, lm)) in self.rule.iter().zip(&spec.model.local).enumerate() {
            let mut bad =
                |field: &str, what: String| out.push((format!("rule[{j}].{field}"), what));
            for (name, m) in [("F", Some(&r.f)), ("G", Some(&r.g)), ("K", r.k.as_ref())] {
                if let Some(m) = m.filter(|m| !shaped(m)) {
                    let found = format!("{} x {}", m.rows(), m.cols());
                    bad(
                        name,
                        format!("expected {n} rows (one per tendon) of {t} columns, found {found}"),
                    );
                }
            }
            if r.k.is_some() != integral {
                bad(
                    "K",
                    format!(
                        "expected a K exactly when the spec asks for integral action (synthesis.integral = {integral})"
                    ),
                );
            }
            let near = |a: &f64, b: &f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-3);
            if r.point.len() != t || !r.point.iter().zip(&lm.point).all(|(a, b)| near(a, b)) {
                bad(
                    "point",
                    format!(
                        "expected rule {}'s operating point {:?} (from the spec)",
                        j + 1,
                        lm.point
                    ),
                );
            }
        }
        let states = if integral { 2 * t } else { t };
        let x = &self.certificate.x;
        if x.rows() != states || x.cols() != states {
            out.push((
                "certificate.X".into(),
                format!(
                    "expected a {states} x {states} matrix, found {} x {}",
                    x.rows(),
                    x.cols()
                ),
            ));
        }
        out
    }

    /// The gains as the file holds them: `[F_j]`, `[K_j]` (empty without integral action),
    /// `[G_j]`.
    pub fn gains(&self) -> [Vec<Dense>; 3] {
        [
            self.rule.iter().map(|r| r.f.clone()).collect(),
            self.rule.iter().filter_map(|r| r.k.clone()).collect(),
            self.rule.iter().map(|r| r.g.clone()).collect(),
        ]
    }

    /// The file's text: a header, then TOML, parsed back and compared with `self` before it
    /// is returned (what is written is what was checked).
    pub fn to_toml(&self, command: &str) -> Result<String, String> {
        let body =
            toml::to_string(self).map_err(|e| format!("cannot encode the gains file: {e}"))?;
        let text = format!(
            "# Gains for arm spec `{}` in tendon space, generated by `{}`.\n# Do not edit: regenerate with `synth solve`.\n\n{body}",
            self.design.spec_name,
            codegen::escape_text(command)
        );
        match toml::from_str::<ArmGainsFile>(&text) {
            Ok(back) if back == *self => Ok(text),
            Ok(_) => Err("the rendered gains file does not read back as the design (a bug of arcsynth's); nothing was written".into()),
            Err(e) => Err(format!(
                "the rendered gains file does not parse ({e}); nothing was written"
            )),
        }
    }
}

/// The rules of a file: each operating point with its row of gains.
fn rules(design: &ArmDesign, [f, k, g]: &[Vec<Dense>; 3]) -> Vec<ArmRuleGains> {
    design
        .points
        .iter()
        .enumerate()
        .map(|(j, p)| ArmRuleGains {
            point: p.clone(),
            f: f[j].clone(),
            k: k.get(j).cloned(),
            g: g[j].clone(),
        })
        .collect()
}
