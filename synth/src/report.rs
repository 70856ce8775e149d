//! The `synth check` summary: rules, local models, membership lint, fidelity table.

use std::fmt::Write as _;

pub mod arm;

use serde::Serialize;

use crate::fuzzy::Fidelity;
use crate::mat3::{Mat3, Vec3};
use crate::membership::VARIABLES;
use crate::spec::Spec;

/// One local model in the report.
#[derive(Debug, Clone, Serialize)]
pub struct LocalModelReport {
    /// Rule number, from 1.
    pub rule: usize,
    /// Term index per variable (x, y, z).
    pub terms: [usize; 3],
    /// Operating point `eta_i` (m).
    pub point: Vec3,
    /// `B_i = J(eta_i)`.
    #[serde(rename = "B")]
    pub b: Mat3,
    /// Condition number of `B_i`.
    pub condition: f64,
    /// Tendon lengths at the operating point (m).
    pub tendon_lengths: Vec3,
    /// `w_i(eta_i)`: the rule's own weight at its point.
    pub own_weight: f64,
    /// The largest weight of any other rule at this point.
    pub max_other_weight: f64,
}

/// The `synth check` report.
#[derive(Debug, Clone, Serialize)]
pub struct CheckReport {
    /// Spec name.
    pub name: String,
    /// Spec file.
    pub spec: String,
    /// Number of rules.
    pub rules: usize,
    /// Variables with more than one term.
    pub premise_variables: Vec<&'static str>,
    /// Operating values per variable.
    pub operating_values: [Vec<f64>; 3],
    /// Local models in rule order.
    pub local_models: Vec<LocalModelReport>,
    /// Whether every rule weighs most at its own point.
    pub labels_consistent: bool,
    /// Fidelity grid (points per axis).
    pub fidelity_grid: usize,
    /// Grid points evaluated.
    pub fidelity_points: usize,
    /// `beta_mn` of eq. (27).
    pub fidelity_mae: Mat3,
    /// Largest entry-wise error on the grid.
    pub fidelity_max: Mat3,
    /// Largest `|sum_i w_i - 1|` on the grid.
    pub partition_of_unity_defect: f64,
    /// Whether `A_r = 0` (the synthesis then drops `N_j`).
    pub a_r_zero: bool,
}

impl CheckReport {
    /// Builds the report (evaluates the fidelity grid).
    pub fn new(spec: &Spec) -> Self {
        let model = &spec.model;
        let fid: Fidelity =
            model.fidelity(&spec.manipulator, &spec.workspace, spec.fuzzy.fidelity_grid);
        let local_models: Vec<LocalModelReport> = model
            .local
            .iter()
            .enumerate()
            .map(|(i, lm)| {
                let w = model.rules.weights(&lm.point);
                let max_other = w
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, v)| *v)
                    .fold(0.0, f64::max);
                LocalModelReport {
                    rule: i + 1,
                    terms: lm.terms,
                    point: lm.point,
                    b: lm.b,
                    condition: lm.condition,
                    tendon_lengths: lm.tendons,
                    own_weight: w[i],
                    max_other_weight: max_other,
                }
            })
            .collect();
        CheckReport {
            name: spec.name.clone(),
            spec: spec.file.display().to_string(),
            rules: model.len(),
            premise_variables: (0..3)
                .filter(|&k| model.rules.vars[k].is_premise())
                .map(|k| VARIABLES[k])
                .collect(),
            operating_values: [0, 1, 2].map(|k| model.rules.vars[k].values.clone()),
            labels_consistent: local_models
                .iter()
                .all(|m| m.own_weight >= m.max_other_weight),
            local_models,
            fidelity_grid: fid.grid,
            fidelity_points: fid.points,
            fidelity_mae: fid.mae,
            fidelity_max: fid.max,
            partition_of_unity_defect: fid.unity_defect,
            a_r_zero: spec.reference.a_r_is_zero(),
        }
    }

    /// Human-readable summary.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let premises = if self.premise_variables.is_empty() {
            "none".to_string()
        } else {
            self.premise_variables.join(", ")
        };
        let _ = writeln!(
            s,
            "spec `{}` ({}): ok",
            self.name,
            codegen::escape_text(&self.spec)
        );
        let _ = writeln!(s, "rules: {} (premise variables: {premises})", self.rules);
        for (k, v) in self.operating_values.iter().enumerate() {
            let _ = writeln!(s, "  {} operating values: {}", VARIABLES[k], fmt_list(v, 4));
        }
        let _ = writeln!(s, "\nlocal models B_i = J(eta_i) (eq. 19):");
        for m in &self.local_models {
            let _ = writeln!(
                s,
                "  rule {:>2} at [{}]  cond {:>8.2}  w_i = {:.4} (max other {:.4})",
                m.rule,
                fmt_list(&m.point, 4),
                m.condition,
                m.own_weight,
                m.max_other_weight
            );
            for row in &m.b {
                let _ = writeln!(s, "      [{:>8.3} {:>8.3} {:>8.3}]", row[0], row[1], row[2]);
            }
        }
        let _ = writeln!(
            s,
            "\nmembership lint: {}; partition of unity within {:.1e} on the grid",
            if self.labels_consistent {
                "every rule weighs most at its own operating point"
            } else {
                "LABEL MISMATCH (allowed by the spec)"
            },
            self.partition_of_unity_defect
        );
        let _ = writeln!(
            s,
            "\nfidelity beta_mn = mean |J_mn - B~_mn| (eq. 27) over {}^3 = {} points:",
            self.fidelity_grid, self.fidelity_points
        );
        for row in &self.fidelity_mae {
            let _ = writeln!(s, "  [{:>8.4} {:>8.4} {:>8.4}]", row[0], row[1], row[2]);
        }
        if self.a_r_zero {
            let _ = writeln!(
                s,
                "\nA_r = 0: the synthesis will drop N_j (G_j = 0 is optimal)."
            );
        }
        s
    }
}

fn fmt_list(v: &[f64], digits: usize) -> String {
    v.iter()
        .map(|x| format!("{x:.digits$}"))
        .collect::<Vec<_>>()
        .join(", ")
}
