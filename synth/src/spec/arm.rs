//! A spec of any arm: `[[section]]` tables instead of `[manipulator]`, `[workspace]` and
//! the variables of `[fuzzy]` (specs/README.md, "Any arm"). Each section has its tendons,
//! the box of its end in the frame of its base, and its memberships there; the reference,
//! the model error and the tendon limits take the arm's sizes (`3 S` task variables, one
//! entry per tendon). [`ArmSpec::load`] validates everything `synth check` reports: the
//! arm (`arcmath::arm`), its fuzzy model and each rule's local model, positive tendon
//! lengths over the sections' boxes, the reference and the synthesis levels; problems come
//! back located, as for a spec of one section ([`super::Spec`]).

use std::path::{Path, PathBuf};

use super::raw::{RawArmSpec, RawSection};
use super::validate::{self, Problems};
use super::{FuzzySettings, Output, Synthesis, Workspace};
use crate::arm::fuzzy::{ArmModel, MAX_RULES as MAX_ARM_RULES, ModelError, product_point};
use crate::arm::{self as geometry, Arm, ArmError, MAX_SECTIONS, MAX_TENDONS, MIN_TENDONS};
use crate::dense::Matrix;
use crate::diag::{self, InputError, Num};
use crate::mat3::Vec3;
use crate::membership::{Partition, RuleBase, VARIABLES};

pub mod simulation;
pub use simulation::ArmSimulation;

/// Fidelity grid of an arm of several sections unless the spec says (points per axis of
/// each section's box: `7^(3 S)` points, 117,649 for two sections).
pub const ARM_FIDELITY_GRID: usize = 7;
/// Points at most of the grid on which tendon lengths are checked (the product of the
/// sections' boxes, with the same count per axis).
const TENDON_POINTS: f64 = 1e6;
/// Points per axis of that grid at most (a one-section spec's own).
const TENDON_GRID: usize = 21;
/// Points at most of an arm's fidelity grid: each costs the arm's `J` and the blend of
/// every rule's `B_i`, 7 us for two sections of 36 rules (release build), so this bounds
/// the fidelity to about 15 s (11^6 points for two sections, 5^9 for three).
pub const MAX_ARM_FIDELITY_POINTS: f64 = 2e6;

/// The reference model of an arm: `eta_r' = A_r eta_r + B_r r(t)` in `3 S` variables.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmReference {
    /// `A_r` (`3 S x 3 S`).
    pub a_r: Matrix,
    /// `B_r` (`3 S x m`).
    pub b_r: Matrix,
    /// `eta_r(0)` (`3 S`).
    pub initial: Vec<f64>,
    /// Piecewise-constant `r(t)`: `(from, r)` segments.
    pub schedule: Vec<(f64, Vec<f64>)>,
}

/// A validated spec of any arm (see the module docs).
#[derive(Debug, Clone)]
pub struct ArmSpec {
    /// The file it was read from.
    pub file: PathBuf,
    /// Module name (a snake_case identifier).
    pub name: String,
    /// Free-form description.
    pub description: String,
    /// The arm, its rule bases and local models.
    pub model: ArmModel,
    /// Each section end's box in the frame of its base.
    pub workspaces: Vec<Workspace>,
    /// Fuzzy-model settings (`[fuzzy]`).
    pub fuzzy: FuzzySettings,
    /// The condition number of each rule's `B_i`.
    pub conditions: Vec<f64>,
    /// Points per axis of the grid on which every tendon length was checked positive.
    pub tendon_grid: usize,
    /// The reference model.
    pub reference: ArmReference,
    /// Synthesis parameters; vertices `3 S x 3 S`, one speed limit per tendon.
    pub synthesis: Synthesis<Matrix, Vec<f64>>,
    /// `[simulation]`, or its defaults.
    pub simulation: ArmSimulation,
    /// Output options.
    pub output: Output,
    /// SHA-256 of what the design depends on (`super::digest`), as a gains file records it.
    pub design_sha256: String,
}

/// Whether spec text describes an arm by `[[section]]` (then [`ArmSpec`] reads it, not
/// [`super::Spec`]).
pub fn has_sections(source: &str) -> bool {
    toml::from_str::<toml::Table>(source).is_ok_and(|t| t.contains_key("section"))
}

impl ArmSpec {
    /// Reads and validates the spec at `path`.
    pub fn load(path: &Path) -> Result<ArmSpec, InputError> {
        let source = diag::read_input(path, "spec")?;
        ArmSpec::parse(path, source)
    }

    /// Parses and validates spec text; `path` names it in errors.
    pub fn parse(path: &Path, source: String) -> Result<ArmSpec, InputError> {
        let raw: RawArmSpec = match diag::parse_toml(path, &source) {
            Ok(raw) => raw,
            Err(e) => return Err(e.with_source(source)),
        };
        let mut p = Problems::default();
        match validate_arm(path, raw, &mut p) {
            Some(spec) if p.is_empty() => Ok(ArmSpec {
                design_sha256: toml::from_str(&source)
                    .map(super::digest::design_sha256)
                    .unwrap_or_default(),
                ..spec
            }),
            _ => Err(InputError::at_fields(path, &source, p.0)),
        }
    }

    /// Sections `S`.
    pub fn sections(&self) -> usize {
        self.model.arm.sections().len()
    }

    /// Task variables `3 S`.
    pub fn task(&self) -> usize {
        self.model.arm.state_dim()
    }
}

/// The whole validation of an arm's spec.
fn validate_arm(path: &Path, raw: RawArmSpec, p: &mut Problems) -> Option<ArmSpec> {
    validate::check_name(&raw.name, p);
    let fidelity_grid = raw.fuzzy.fidelity_grid.unwrap_or(if raw.section.len() > 1 {
        ARM_FIDELITY_GRID
    } else {
        super::DEFAULT_FIDELITY_GRID
    });
    validate::check_fuzzy_settings(fidelity_grid, raw.fuzzy.max_condition, p);
    let fuzzy = FuzzySettings {
        fidelity_grid,
        max_condition: raw.fuzzy.max_condition,
        allow_label_mismatch: raw.fuzzy.allow_label_mismatch,
    };
    let parts = sections(&raw.section, p);
    if !(1..=MAX_SECTIONS).contains(&raw.section.len()) {
        // The arm's sizes are unknown: nothing else can be checked against them.
        return None;
    }
    let arm = arm_of(&raw.section, p);
    let task = 3 * raw.section.len();
    let reference = reference(&raw, task, p);
    let a_r_zero = reference.as_ref().is_none_or(|r| r.a_r.max_abs() == 0.0);
    let synthesis = validate::synthesis(&raw.synthesis, a_r_zero, p);
    let tendons = arm.as_ref().map(Arm::tendons);
    let synthesis = arm_synthesis(&raw, synthesis, task, tendons, p);
    let (arm, (workspaces, rules), reference) = (arm?, parts?, reference?);
    if !p.is_empty() {
        return None;
    }
    check_work(&rules, &fuzzy, &synthesis, p);
    // The memberships are checked on each axis alone: as finely as one section's are.
    let axis = FuzzySettings {
        fidelity_grid: fidelity_grid.max(super::DEFAULT_FIDELITY_GRID),
        ..fuzzy.clone()
    };
    for (s, (r, sec)) in rules.iter().zip(&raw.section).enumerate() {
        let vars = [&sec.fuzzy.x, &sec.fuzzy.y, &sec.fuzzy.z];
        let table = format!("section[{s}].fuzzy");
        validate::check_memberships(&table, r, &workspaces[s], &axis, vars, p);
    }
    if !p.is_empty() {
        return None;
    }
    let model = model_of(arm, rules, p)?;
    let conditions = conditions(&model, &fuzzy, p);
    let tendon_grid = check_tendons(&model.arm, &workspaces, p);
    check_initial(&model.arm, &workspaces, &reference.initial, p);
    let context = simulation::Context {
        arm: &model.arm,
        boxes: &workspaces,
        initial: &reference.initial,
        rate: synthesis.sample_rate_hz,
    };
    let simulation = simulation::simulation(raw.simulation.as_ref(), &context, p);
    p.is_empty().then(|| ArmSpec {
        file: path.to_path_buf(),
        name: raw.name,
        description: raw.description,
        model,
        workspaces,
        fuzzy,
        conditions,
        tendon_grid,
        reference,
        synthesis,
        simulation,
        output: raw.output,
        design_sha256: String::new(),
    })
}

/// Each section's box and rule base (`None` where one has problems).
fn sections(raw: &[RawSection], p: &mut Problems) -> Option<(Vec<Workspace>, Vec<RuleBase>)> {
    if raw.is_empty() || raw.len() > MAX_SECTIONS {
        p.add(
            "section",
            format!("expected 1 to {MAX_SECTIONS} sections, found {}", raw.len()),
        );
        return None;
    }
    let mut out = (Vec::new(), Vec::new());
    for (s, sec) in raw.iter().enumerate() {
        let before = p.0.len();
        let ws = validate::workspace(&format!("section[{s}].workspace"), &sec.workspace, p);
        let sound = p.0.len() == before;
        let vars = [&sec.fuzzy.x, &sec.fuzzy.y, &sec.fuzzy.z];
        let parts: Vec<Option<Partition>> = (0..3)
            .map(|k| {
                let var = format!("section[{s}].fuzzy.{}", VARIABLES[k]);
                let interval = sound.then(|| ws.axes()[k]);
                validate::partition(&var, vars[k], interval, p)
            })
            .collect();
        if let [Some(x), Some(y), Some(z)] = <[Option<Partition>; 3]>::try_from(parts).ok()? {
            out.0.push(ws);
            out.1.push(RuleBase { vars: [x, y, z] });
        }
    }
    (out.1.len() == raw.len()).then_some(out)
}

/// The arm of the sections' tendons, each problem at its section's field.
fn arm_of(raw: &[RawSection], p: &mut Problems) -> Option<Arm> {
    let mut sound = true;
    for (s, sec) in raw.iter().enumerate() {
        let field = format!("section[{s}].tendon_angles_deg");
        let n = sec.tendon_angles_deg.len();
        if !(MIN_TENDONS..=MAX_TENDONS).contains(&n) {
            p.add(
                &field,
                format!("expected {MIN_TENDONS} to {MAX_TENDONS} tendon angles, found {n}"),
            );
            sound = false;
        }
        for (k, a) in sec.tendon_angles_deg.iter().enumerate() {
            if a.is_nan() || a.abs() > validate::MAX_ANGLE_DEG {
                p.add(
                    format!("{field}[{k}]"),
                    format!(
                        "expected a tendon angle from -{0} to {0} degrees, found {1}",
                        validate::MAX_ANGLE_DEG,
                        Num(*a)
                    ),
                );
                sound = false;
            }
        }
    }
    if !sound {
        return None;
    }
    let sections = raw
        .iter()
        .map(|s| geometry::Section {
            d: s.d,
            tendon_angles_deg: s.tendon_angles_deg.clone(),
        })
        .collect();
    Arm::new(sections)
        .map_err(|e| {
            let field = match &e {
                ArmError::Radius { section, .. } => format!("section[{section}].d"),
                ArmError::Tendons { section, .. } | ArmError::Angles { section, .. } => {
                    format!("section[{section}].tendon_angles_deg")
                }
                ArmError::Sections(_) | ArmError::Routing => "section".to_string(),
            };
            p.add(field, format!("expected a valid tendon geometry: {e}"));
        })
        .ok()
}

/// Whether `m` is `n x n`.
fn is_square(m: &[Vec<f64>], n: usize) -> bool {
    m.len() == n && m.iter().all(|row| row.len() == n)
}

/// `[reference]` in `task` variables.
fn reference(raw: &RawArmSpec, task: usize, p: &mut Problems) -> Option<ArmReference> {
    let r = &raw.reference;
    let schedule = validate::reference_shape(r, task, p);
    if let Some(a) = &r.a_r
        && !is_square(a, task)
    {
        p.add(
            "reference.a_r",
            format!(
                "expected a {task} x {task} matrix (3 rows per section), found {} rows",
                a.len()
            ),
        );
        return None;
    }
    if r.initial.len() != task {
        p.add(
            "reference.initial",
            format!(
                "expected {task} values (each section end's x, y, z in the base frame), found {}",
                r.initial.len()
            ),
        );
        return None;
    }
    let m = r.b_r.first().map_or(0, Vec::len);
    if r.b_r.len() != task || m == 0 || r.b_r.iter().any(|row| row.len() != m) {
        return None;
    }
    Some(ArmReference {
        a_r: r.a_r.as_ref().map_or_else(
            || Matrix::from_fn(task, task, |_, _| 0.0),
            |a| Matrix::from_fn(task, task, |i, j| a[i][j]),
        ),
        b_r: Matrix::from_fn(task, m, |i, j| r.b_r[i][j]),
        initial: r.initial.clone(),
        schedule,
    })
}

/// The arm's sizes in `[synthesis]`: `3 S x 3 S` vertices, one speed per tendon, and what
/// an arm given by `[[section]]` does not take yet.
fn arm_synthesis(
    raw: &RawArmSpec,
    s: Synthesis<Vec<Vec<f64>>, Vec<f64>>,
    task: usize,
    tendons: Option<usize>,
    p: &mut Problems,
) -> Synthesis<Matrix, Vec<f64>> {
    for (k, v) in s.model_error_vertices.iter().enumerate() {
        if !is_square(v, task) {
            p.add(
                format!("synthesis.model_error_vertices[{k}]"),
                format!("expected a {task} x {task} matrix (an error of J in the arm's {task} task variables), found {} rows", v.len()),
            );
        }
    }
    if let (Some(mu), Some(n)) = (&s.max_tendon_speed, tendons)
        && mu.len() != n
    {
        p.add(
            "synthesis.max_tendon_speed",
            format!(
                "expected one speed per tendon ({n}, sections in order), found {}",
                mu.len()
            ),
        );
    }
    let s = prover_budget(raw, s, task, p);
    let not_yet = "is not built yet for an arm given by [[section]]";
    if raw.synthesis.mode.is_some() {
        p.add(
            "synthesis.mode",
            format!("the certificate with the bending mode {not_yet}: remove it"),
        );
    }
    if s.feedforward {
        p.add(
            "synthesis.feedforward",
            format!("the feedforward of r {not_yet}: remove it"),
        );
    }
    let s = s
        .map_vertices(|v| is_square(&v, task).then(|| Matrix::from_fn(task, task, |i, j| v[i][j])));
    Synthesis {
        mode: None,
        feedforward: false,
        ..s
    }
}

/// The prover's box budget of an arm of two or three sections: at most
/// [`crate::budget::max_arm_proof_boxes`], the default lowered to it, a larger
/// `prove_boxes` refused at the field.
fn prover_budget(
    raw: &RawArmSpec,
    mut s: Synthesis<Vec<Vec<f64>>, Vec<f64>>,
    task: usize,
    p: &mut Problems,
) -> Synthesis<Vec<Vec<f64>>, Vec<f64>> {
    let max = crate::budget::max_arm_proof_boxes(task / 3);
    match s.prove {
        Some(n) if task > 3 && n > max => {
            if raw.synthesis.prove_boxes.is_some() {
                p.add(
                    "synthesis.prove_boxes",
                    format!(
                        "expected at most {} boxes for an arm of {} sections (about 3.5 minutes), found {}",
                        Num(max as f64),
                        task / 3,
                        Num(n as f64)
                    ),
                );
            }
            s.prove = Some(max);
        }
        _ => {}
    }
    s
}

/// The rules (at most [`MAX_ARM_RULES`]), the fidelity grid's work (`n^(3 S)` points
/// times the rules) and the true-Jacobian grid's (`certify_grid^(3 S)`, at most
/// [`crate::budget::MAX_ARM_GRID_POINTS`] point checks), before any of it.
fn check_work(
    rules: &[RuleBase],
    fuzzy: &FuzzySettings,
    s: &Synthesis<Matrix, Vec<f64>>,
    p: &mut Problems,
) {
    let count = rules.iter().map(|r| r.len() as f64).product::<f64>();
    if count > MAX_ARM_RULES as f64 {
        p.add(
            "section",
            format!(
                "expected at most {MAX_ARM_RULES} rules (the product of every section's), found {}",
                Num(count)
            ),
        );
        return;
    }
    let sigmoids: usize = rules
        .iter()
        .flat_map(|r| r.vars.iter().map(|v| v.terms.len().saturating_sub(1)))
        .sum();
    let most = crate::prove::arm::MAX_SIGMOIDS;
    if s.prove.is_some() && rules.len() > 1 && sigmoids > most {
        p.add(
            "section",
            format!(
                "the prover of several sections checks each box at every vertex of the memberships' sigmoids: expected at most {most} sigmoids (one fewer than the operating values, each coordinate of each section), found {sigmoids}"
            ),
        );
    }
    let dims = 3 * rules.len() as i32;
    let points = (fuzzy.fidelity_grid as f64).powi(dims);
    let work = points * count;
    if points > MAX_ARM_FIDELITY_POINTS {
        p.add(
            "fuzzy.fidelity_grid",
            format!(
                "expected a fidelity grid of at most {} points, found {}^{dims} = {} (a smaller fidelity_grid)",
                Num(MAX_ARM_FIDELITY_POINTS),
                fuzzy.fidelity_grid,
                Num(points)
            ),
        );
    } else if work > crate::budget::MAX_FIDELITY_WORK {
        p.add(
            "fuzzy.fidelity_grid",
            format!(
                "expected a fidelity grid of at most {} rule-weight evaluations, found {}^{dims} points times {} rules = {} (a smaller fidelity_grid)",
                Num(crate::budget::MAX_FIDELITY_WORK),
                fuzzy.fidelity_grid,
                Num(count),
                Num(work)
            ),
        );
    }
    if let Some(n) = s.certify_grid {
        let vertices = s.model_error_vertices.len();
        let points = crate::budget::grid_points_in(dims as usize, n, vertices, s.robust_grid);
        if points > crate::budget::MAX_ARM_GRID_POINTS {
            p.add(
                "synthesis.certify_grid",
                format!(
                    "expected grid reports of at most {} point checks, found {} ({n}^{dims} points, times the model-error vertices{}): a smaller certify_grid",
                    Num(crate::budget::MAX_ARM_GRID_POINTS),
                    Num(points),
                    if s.robust_grid { ", and the validation grid" } else { "" }
                ),
            );
        }
    }
}

/// The fuzzy model; an unreachable operating point is an error at `section`.
fn model_of(arm: Arm, rules: Vec<RuleBase>, p: &mut Problems) -> Option<ArmModel> {
    match ArmModel::new(arm, rules) {
        Ok(m) => Some(m),
        Err(e @ (ModelError::Unreachable { .. } | ModelError::TooManyRules(_))) => {
            p.add(
                "section",
                format!("expected reachable operating points: {e}"),
            );
            None
        }
        Err(e) => {
            p.add("section", e.to_string());
            None
        }
    }
}

/// Each rule's `cond(B_i) = sqrt(lambda_max / lambda_min)` of `B_i B_i'`, at most
/// `fuzzy.max_condition`.
fn conditions(model: &ArmModel, fuzzy: &FuzzySettings, p: &mut Problems) -> Vec<f64> {
    let rows = model.arm.state_dim();
    let mut out = Vec::with_capacity(model.len());
    for (i, lm) in model.local.iter().enumerate() {
        let bbt = lm.b.mul(&lm.b.transpose());
        let cond = match linalg::eigh::eigenvalues(bbt.as_slice(), rows) {
            Some(w) if w[0] > 0.0 => (w[rows - 1] / w[0]).sqrt(),
            _ => f64::INFINITY,
        };
        if cond.is_nan() || cond > fuzzy.max_condition {
            p.add(
                "section",
                format!(
                    "expected J well conditioned at every operating point, but rule {} at {:?} has condition number {:.4e} (bound fuzzy.max_condition = {})",
                    i + 1,
                    lm.point,
                    cond,
                    Num(fuzzy.max_condition)
                ),
            );
        }
        out.push(cond);
    }
    out
}

/// Every tendon length positive on a grid of the product of the sections' boxes (the same
/// count per axis, at most [`TENDON_POINTS`] points); returns the count per axis.
fn check_tendons(arm: &Arm, boxes: &[Workspace], p: &mut Problems) -> usize {
    let dims = (3 * boxes.len()) as f64;
    let n = (TENDON_POINTS.powf(1.0 / dims).floor() as usize).clamp(2, TENDON_GRID);
    let grids: Vec<Vec<Vec3>> = boxes.iter().map(|b| b.grid(n).collect()).collect();
    let total: usize = grids.iter().map(Vec::len).product();
    let mut worst: Option<(f64, usize, Vec<Vec3>)> = None;
    for k in 0..total {
        let local = product_point(&grids, k);
        let lengths = arm
            .from_local_ends(&local)
            .and_then(|eta| arm.tendon_lengths(&eta));
        let Some(lengths) = lengths else {
            p.add(
                "section",
                format!("expected every point of the sections' boxes to be reachable by constant-curvature arcs, found the ends {local:?}"),
            );
            return n;
        };
        for (t, len) in lengths.iter().enumerate() {
            if *len <= 0.0 && worst.as_ref().is_none_or(|w| *len < w.0) {
                worst = Some((*len, t, local.clone()));
            }
        }
    }
    if let Some((len, t, local)) = worst {
        // Tendons are numbered in section order: find the tendon's own section.
        let (mut s, mut k) = (0, t);
        while let Some(sec) = arm.sections().get(s)
            && k >= sec.tendon_angles_deg.len()
        {
            k -= sec.tendon_angles_deg.len();
            s += 1;
        }
        p.add(
            format!("section[{s}]"),
            format!(
                "expected positive tendon lengths over the sections' boxes, but tendon {} of section {} would be {len:.6} m with the ends at {local:?} (curvature too high for its d: shrink the boxes or d)",
                k + 1,
                s + 1
            ),
        );
    }
    n
}

/// `reference.initial`: every section end inside its box.
fn check_initial(arm: &Arm, boxes: &[Workspace], initial: &[f64], p: &mut Problems) {
    let inside = arm
        .local_ends(initial)
        .is_some_and(|ends| ends.iter().zip(boxes).all(|(e, b)| b.contains(e)));
    if !inside {
        p.add(
            "reference.initial",
            format!("expected every section's end inside its box (in the frame of its base), found {initial:?}"),
        );
    }
}
