//! The `synth check` summary of an arm given by `[[section]]` ([`crate::spec::ArmSpec`]):
//! its size, each rule's local model, and the fidelity of the fuzzy model (eq. 27) on the
//! product of the sections' grids.

use std::fmt::Write as _;

use serde::Serialize;

use super::fmt_list;
use crate::spec::ArmSpec;

/// One section in the report.
#[derive(Debug, Clone, Serialize)]
pub struct SectionReport {
    /// Tendons of the section.
    pub tendons: usize,
    /// Rules of its own rule base.
    pub rules: usize,
    /// Operating values of its end's `x, y, z` (frame of its base).
    pub operating_values: [Vec<f64>; 3],
}

/// One rule's local model.
#[derive(Debug, Clone, Serialize)]
pub struct ArmLocalReport {
    /// Rule number, from 1.
    pub rule: usize,
    /// The term of each section's rule base.
    pub terms: Vec<usize>,
    /// Operating point `eta_i` (`3 S`, base frame, m).
    pub point: Vec<f64>,
    /// Condition number of `B_i`.
    pub condition: f64,
}

/// The `synth check` report of an arm.
#[derive(Debug, Clone, Serialize)]
pub struct ArmCheckReport {
    /// Spec name.
    pub name: String,
    /// Spec file.
    pub spec: String,
    /// The sections, from the base.
    pub sections: Vec<SectionReport>,
    /// Task variables `3 S`.
    pub task_variables: usize,
    /// Tendons in all.
    pub tendons: usize,
    /// Rules (the product of the sections').
    pub rules: usize,
    /// Local models in rule order.
    pub local_models: Vec<ArmLocalReport>,
    /// Points per axis of the tendon-length check (on each section's box).
    pub tendon_grid: usize,
    /// Points per axis of each section's box on the fidelity grid.
    pub fidelity_grid: usize,
    /// Grid points evaluated (`fidelity_grid^(3 S)` less the unreachable ones).
    pub fidelity_points: usize,
    /// Grid points no arc reaches.
    pub fidelity_skipped: usize,
    /// `beta_mn` of eq. (27), `3 S` rows of one entry per tendon.
    pub fidelity_mae: Vec<Vec<f64>>,
    /// Largest entry-wise error on the grid.
    pub fidelity_max: Vec<Vec<f64>>,
    /// Largest `|sum_i w_i - 1|` on the grid.
    pub partition_of_unity_defect: f64,
}

fn rows(m: &crate::dense::Matrix) -> Vec<Vec<f64>> {
    (0..m.rows())
        .map(|r| (0..m.cols()).map(|c| m.at(r, c)).collect())
        .collect()
}

impl ArmCheckReport {
    /// Builds the report (evaluates the fidelity grid, whose work the spec's validation
    /// bounded).
    pub fn new(spec: &ArmSpec) -> Self {
        let model = &spec.model;
        let sections = model
            .arm
            .sections()
            .iter()
            .zip(&model.rules)
            .map(|(s, r)| SectionReport {
                tendons: s.tendon_angles_deg.len(),
                rules: r.len(),
                operating_values: r.vars.clone().map(|v| v.values),
            })
            .collect();
        let local_models = model
            .local
            .iter()
            .zip(&spec.conditions)
            .enumerate()
            .map(|(i, (m, c))| ArmLocalReport {
                rule: i + 1,
                terms: m.terms.clone(),
                point: m.point.clone(),
                condition: *c,
            })
            .collect();
        let grid = spec.fuzzy.fidelity_grid;
        let f = model.fidelity(&spec.workspaces, grid, crate::budget::MAX_FIDELITY_WORK);
        let empty = || crate::dense::Matrix::from_fn(0, 0, |_, _| 0.0);
        ArmCheckReport {
            name: spec.name.clone(),
            spec: spec.file.display().to_string(),
            sections,
            task_variables: spec.task(),
            tendons: model.arm.tendons(),
            rules: model.len(),
            local_models,
            tendon_grid: spec.tendon_grid,
            fidelity_grid: grid,
            fidelity_points: f.as_ref().map_or(0, |f| f.points),
            fidelity_skipped: f.as_ref().map_or(0, |f| f.skipped),
            fidelity_mae: rows(&f.as_ref().map_or_else(empty, |f| f.mae.clone())),
            fidelity_max: rows(&f.as_ref().map_or_else(empty, |f| f.max.clone())),
            partition_of_unity_defect: f.as_ref().map_or(0.0, |f| f.unity_defect),
        }
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "spec `{}` ({}): ok",
            self.name,
            codegen::escape_text(&self.spec)
        );
        let _ = writeln!(
            s,
            "arm: {} section(s), {} tendons, {} task variables; rules: {} (the product of the sections')",
            self.sections.len(),
            self.tendons,
            self.task_variables,
            self.rules
        );
        for (k, sec) in self.sections.iter().enumerate() {
            let [x, y, z] = &sec.operating_values;
            let _ = writeln!(
                s,
                "  section {}: {} tendons, {} rules; operating values x: {}; y: {}; z: {}",
                k + 1,
                sec.tendons,
                sec.rules,
                fmt_list(x, 4),
                fmt_list(y, 4),
                fmt_list(z, 4)
            );
        }
        let worst = self
            .local_models
            .iter()
            .max_by(|a, b| a.condition.total_cmp(&b.condition));
        if let Some(w) = worst {
            let _ = writeln!(
                s,
                "local models B_i = J(eta_i): largest condition number {:.2} (rule {} at [{}])",
                w.condition,
                w.rule,
                fmt_list(&w.point, 4)
            );
        }
        let _ = writeln!(
            s,
            "tendon lengths positive on a {}-point-per-axis grid of every section's box",
            self.tendon_grid
        );
        let total: f64 = self.fidelity_mae.iter().flatten().sum();
        let max = self
            .fidelity_max
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(*v));
        let _ = writeln!(
            s,
            "fidelity (eq. 27) over {}^{} = {} points ({} unreachable): sum of beta_mn = mean |J_mn - B~_mn| {:.4}, largest |J_mn - B~_mn| {:.4}; partition of unity within {:.1e}",
            self.fidelity_grid,
            self.task_variables,
            self.fidelity_points,
            self.fidelity_skipped,
            total,
            max,
            self.partition_of_unity_defect
        );
        s
    }
}
