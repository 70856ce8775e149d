//! Semantic validation of a parsed spec, including the checks that need the kinematics.
//! Problems are collected as `(field path, message)`; [`super::Spec::parse`] locates them.

use std::path::Path;

use super::raw::{
    RawDynamics, RawFuzzy, RawManipulator, RawReference, RawSigmoid, RawSimulation, RawSpec,
    RawSynthesis, RawTerm, RawVariable, RawWorkspace, Robust,
};
use super::{DEFAULT_WIDTH_FRACTION, MAX_FIDELITY_GRID};
use crate::lmi::Objective;

use super::{
    FuzzySettings, ModeCertificate, Reference, Simulation, Spec, Synthesis, UNITY_TOLERANCE,
    Workspace,
};
use crate::diag::Num;
use crate::dynamics::{ArmDynamics, Mode};
use crate::fuzzy::FuzzyModel;
use crate::kinematics::Manipulator;
use crate::mat3::{self, Vec3};
use crate::membership::{MAX_TERMS, Partition, RuleBase, Sigmoid, Term, VARIABLES};

/// Slowest control rate accepted (Hz).
pub const MIN_SAMPLE_RATE_HZ: f64 = 1e-3;
/// Fastest control rate accepted (Hz): beyond it no run fits the tick budget.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;
/// Smallest integrator relative tolerance: `ode23`'s own floor, 100 machine epsilons.
pub const MIN_RTOL: f64 = 100.0 * f64::EPSILON;
/// Largest integrator relative tolerance (exclusive).
pub const MAX_RTOL: f64 = 1.0;
/// Largest tendon angle magnitude accepted (degrees).
pub const MAX_ANGLE_DEG: f64 = 360.0;

/// Most rules a spec may have: beyond this no LMI solve fits the machine, and a
/// simulation's every step blends them all.
pub const MAX_RULES: usize = 1024;

/// Collects `(field, message)` problems; spans are resolved at the end.
#[derive(Default)]
pub(super) struct Problems(pub(super) Vec<(String, String)>);

impl Problems {
    pub(super) fn add(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.0.push((field.into(), message.into()));
    }

    pub(super) fn positive(&mut self, field: &str, v: f64) {
        if !(v > 0.0 && v.is_finite()) {
            self.add(
                field,
                format!("expected a positive number, found {}", Num(v)),
            );
        }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

pub(super) fn validate(path: &Path, source: &str, raw: RawSpec, p: &mut Problems) -> Option<Spec> {
    check_name(&raw.name, p);
    let manipulator = manipulator(&raw.manipulator, p);
    let workspace = workspace("workspace", &raw.workspace, p);
    // The intervals are sound: points can be tested against the box.
    let ws = p.is_empty().then_some(&workspace);
    let f = &raw.fuzzy;
    check_fuzzy_settings(f.fidelity_grid, f.max_condition, p);
    let vars = [&f.x, &f.y, &f.z];
    check_fidelity_work(vars, f.fidelity_grid, p);
    let partitions: Vec<Option<Partition>> = (0..3)
        .map(|k| {
            let var = format!("fuzzy.{}", VARIABLES[k]);
            partition(&var, vars[k], ws.map(|w| w.axes()[k]), p)
        })
        .collect();
    let r = &raw.reference;
    let schedule = reference_schedule(r, ws, p);
    let a_r_zero = r.a_r.as_ref().is_none_or(mat3::is_zero);
    let synthesis = synthesis(&raw.synthesis, a_r_zero, p);
    if synthesis.integral && raw.output.float == crate::spec::FloatType::Fixed {
        p.add(
            "output.float",
            "the integer controller has no integral action yet: with synthesis.integral = true choose float = \"f32\" or \"f64\"",
        );
    }
    if synthesis.feedforward {
        feedforward_fits(&synthesis, &raw, r.b_r.first().map_or(0, Vec::len), p);
    }
    if let Some(v) = raw.output.max_relative_error {
        if raw.output.float != crate::spec::FloatType::Fixed {
            p.add(
                "output.max_relative_error",
                "the accuracy of an integer-only controller: it needs float = \"fixed\"",
            );
        } else if !(v > 0.0 && v <= 1.0) {
            p.add(
                "output.max_relative_error",
                format!(
                    "expected a fraction above 0 and at most 1, found {}",
                    Num(v)
                ),
            );
        }
    }
    let simulation = simulation(&raw.simulation, r.initial, ws, p);
    let dynamics = dynamics(raw.manipulator.dynamics.as_ref(), "manipulator.dynamics", p);

    // Everything below needs the kinematics and the memberships.
    let manipulator = manipulator?;
    let [Some(px), Some(py), Some(pz)] = <[Option<Partition>; 3]>::try_from(partitions).ok()?
    else {
        return None;
    };
    if !p.is_empty() {
        return None;
    }
    let rules = RuleBase { vars: [px, py, pz] };
    let (fuzzy, model) = fuzzy_model(&manipulator, rules, &workspace, f, p)?;
    check_mode_work(&synthesis, model.local.len(), r.b_r[0].len(), p);
    if !p.is_empty() {
        return None;
    }
    check_tendons(
        &manipulator,
        &workspace,
        TENDON_GRID,
        &[("reference.initial", r.initial)],
        p,
    );
    let reference = Reference {
        a_r: r.a_r.unwrap_or(mat3::ZERO),
        b_r: [r.b_r[0].clone(), r.b_r[1].clone(), r.b_r[2].clone()],
        initial: r.initial,
        schedule,
    };
    let feedforward = feedforward_fit(
        &synthesis,
        &model,
        (&manipulator, &workspace),
        &reference,
        p,
    );
    if !p.is_empty() {
        return None;
    }
    Some(Spec {
        file: path.to_path_buf(),
        source: source.to_string(),
        design_sha256: String::new(),
        name: raw.name,
        description: raw.description,
        manipulator,
        dynamics,
        workspace,
        fuzzy,
        model,
        feedforward,
        reference,
        synthesis,
        simulation,
        output: raw.output,
    })
}

/// With `synthesis.feedforward`, the `L_j` of eq. FF3 fitted along the reference (none
/// without); a fit that cannot be made is an error at the field, never a design without it.
fn feedforward_fit(
    s: &Synthesis,
    model: &FuzzyModel,
    (manipulator, workspace): (&Manipulator, &Workspace),
    r: &Reference,
    p: &mut Problems,
) -> Vec<crate::dense::Dense> {
    if !s.feedforward {
        return Vec::new();
    }
    let task = crate::feedforward::Task {
        a_r: &r.a_r,
        b_r: &r.b_r,
        initial: r.initial,
        schedule: &r.schedule,
    };
    let b: Vec<_> = model.local.iter().map(|m| m.b).collect();
    match crate::feedforward::fit(&model.rules, &b, manipulator, workspace, &task) {
        Ok(l) => l,
        Err(e) => {
            let why = match e {
                crate::feedforward::FitError::TooLarge(n) => format!(
                    "at most {} feedforward entries (3 x inputs x rules) are fitted, this spec has {n}",
                    crate::feedforward::MAX_UNKNOWNS
                ),
                crate::feedforward::FitError::Singular => "the fit of L_j along the reference (docs/synthesis.md, eq. FF3) has no unique solution: a local model is singular".into(),
            };
            p.add("synthesis.feedforward", why);
            Vec::new()
        }
    }
}

/// The arm's dynamics at the table `at` (`[manipulator.dynamics]`, or an arm's
/// `[simulation.dynamics]`): a mode needs its frequency and its damping ratio.
pub(super) fn dynamics(raw: Option<&RawDynamics>, at: &str, p: &mut Problems) -> ArmDynamics {
    let Some(raw) = raw else {
        return ArmDynamics::NONE;
    };
    let mode = match (raw.frequency_hz, raw.damping_ratio) {
        (Some(frequency_hz), Some(damping_ratio)) => Some(Mode {
            frequency_hz,
            damping_ratio,
        }),
        (None, None) => None,
        (f, _) => {
            let (field, other) = if f.is_some() {
                ("damping_ratio", "frequency_hz")
            } else {
                ("frequency_hz", "damping_ratio")
            };
            p.add(
                format!("{at}.{field}"),
                format!("a bending mode needs both frequency_hz and damping_ratio: {other} is given, {field} is missing"),
            );
            None
        }
    };
    let d = ArmDynamics {
        mode,
        actuator_lag: raw.actuator_lag,
    };
    for (field, message) in d.problems() {
        p.add(format!("{at}.{field}"), message);
    }
    d
}

/// `name`: a module name ([`codegen::is_module_name`]).
pub(super) fn check_name(name: &str, p: &mut Problems) {
    if !codegen::is_module_name(name) {
        p.add(
            "name",
            format!(
                "expected a snake_case Rust identifier of at most {} bytes that is not a keyword, `lib`, `core`, `std` or `alloc` (it names the generated module and its files), found {}",
                codegen::MAX_NAME_LEN,
                crate::diag::quoted(name)
            ),
        );
    }
}

/// `[manipulator]`: the tendon geometry.
fn manipulator(raw: &RawManipulator, p: &mut Problems) -> Option<Manipulator> {
    let angles = raw.tendon_angles_deg;
    check_angles(&angles, p);
    match Manipulator::new(raw.d, angles) {
        Ok(m) => Some(m),
        Err(e) => {
            let field = match e {
                crate::kinematics::GeometryError::Distance(_) => "manipulator.d",
                crate::kinematics::GeometryError::Angles(_) => "manipulator.tendon_angles_deg",
            };
            p.add(field, format!("expected a valid tendon geometry: {e}"));
            None
        }
    }
}

/// The box `table` (`workspace`, or a section's): non-empty intervals, the tip above the
/// base plane.
pub(super) fn workspace(table: &str, raw: &RawWorkspace, p: &mut Problems) -> Workspace {
    let workspace = Workspace {
        x: raw.x,
        y: raw.y,
        z: raw.z,
    };
    for (v, [lo, hi]) in VARIABLES.iter().zip(workspace.axes()) {
        if lo >= hi {
            p.add(
                format!("{table}.{v}"),
                format!("expected an interval [lo, hi] with lo < hi, found [{}, {}] (empty or inverted)", Num(lo), Num(hi)),
            );
        }
    }
    if workspace.z[0] <= 0.0 {
        p.add(
            format!("{table}.z"),
            format!("expected z > 0 over the workspace (tip above the base plane), found lower bound {}", workspace.z[0]),
        );
    }
    workspace
}

/// `[fuzzy]` besides the variables.
pub(super) fn check_fuzzy_settings(fidelity_grid: usize, max_condition: f64, p: &mut Problems) {
    if !(2..=MAX_FIDELITY_GRID).contains(&fidelity_grid) {
        p.add(
            "fuzzy.fidelity_grid",
            format!(
                "expected 2 to {MAX_FIDELITY_GRID} points per axis, found {}",
                fidelity_grid
            ),
        );
    }
    if max_condition < 1.0 {
        p.add(
            "fuzzy.max_condition",
            format!(
                "expected a condition-number bound >= 1, found {}",
                Num(max_condition)
            ),
        );
    }
}

/// `[reference]`: the shape of `B_r`, the schedule of `r(t)` and the start; returns the
/// schedule.
fn reference_schedule(
    r: &RawReference,
    ws: Option<&Workspace>,
    p: &mut Problems,
) -> Vec<(f64, Vec<f64>)> {
    let schedule = reference_shape(r, 3, p);
    if ws.is_some_and(|w| !w.contains(&r.initial)) {
        p.add(
            "reference.initial",
            format!(
                "expected a point inside the workspace, found {:?}",
                r.initial
            ),
        );
    }
    schedule
}

/// `B_r` of `rows` rows (the task variables) and the schedule of `r(t)`, whose entries
/// match `B_r`'s columns; returns the schedule.
pub(super) fn reference_shape<A, V>(
    r: &RawReference<A, V>,
    rows: usize,
    p: &mut Problems,
) -> Vec<(f64, Vec<f64>)> {
    let m = r.b_r.first().map_or(0, Vec::len);
    if r.b_r.len() != rows {
        p.add(
            "reference.b_r",
            format!(
                "expected {rows} rows (one per task variable), found {}",
                r.b_r.len()
            ),
        );
    } else if m == 0 {
        p.add(
            "reference.b_r",
            "expected at least one column (reference input)",
        );
    }
    for (i, row) in r.b_r.iter().enumerate() {
        if row.len() != m {
            p.add(
                format!("reference.b_r[{i}]"),
                format!("expected {m} entries like row 0, found {}", row.len()),
            );
        }
    }
    let schedule: Vec<(f64, Vec<f64>)> = match &r.schedule {
        None => vec![(0.0, vec![1.0; m])],
        Some(segs) => segs.iter().map(|s| (s.from, s.r.clone())).collect(),
    };
    if schedule.is_empty() {
        p.add("reference.schedule", "expected at least one segment");
    }
    for (k, (from, rv)) in schedule.iter().enumerate() {
        if k == 0 && *from != 0.0 {
            p.add(
                "reference.schedule[0].from",
                format!(
                    "expected the first segment to start at 0, found {}",
                    Num(*from)
                ),
            );
        }
        if k > 0 && *from <= schedule[k - 1].0 {
            p.add(
                format!("reference.schedule[{k}].from"),
                format!(
                    "expected segment start times strictly increasing, found {} after {}",
                    Num(*from),
                    Num(schedule[k - 1].0)
                ),
            );
        }
        if rv.len() != m {
            p.add(
                format!("reference.schedule[{k}].r"),
                format!("expected {m} entries (columns of b_r), found {}", rv.len()),
            );
        }
    }
    schedule
}

/// `[synthesis]`: levels, margins and the conditions added to Theorem 1's.
pub(super) fn synthesis<V: Clone, S: Clone + AsRef<[f64]>>(
    s: &RawSynthesis<V, S>,
    a_r_zero: bool,
    p: &mut Problems,
) -> Synthesis<V, S> {
    p.positive("synthesis.sigma1", s.sigma1);
    p.positive("synthesis.sigma2", s.sigma2);
    p.positive("synthesis.eps1", s.eps1);
    p.positive("synthesis.eps2", s.eps2);
    if let Some(rate) = s.sample_rate_hz
        && !(MIN_SAMPLE_RATE_HZ..=MAX_SAMPLE_RATE_HZ).contains(&rate)
    {
        p.add(
            "synthesis.sample_rate_hz",
            format!(
                "expected a control rate from {} to {} Hz, found {}",
                Num(MIN_SAMPLE_RATE_HZ),
                Num(MAX_SAMPLE_RATE_HZ),
                Num(rate)
            ),
        );
    }
    let (refine, robust_grid) = robust_mode(s, p);
    let objective = s.objective.unwrap_or_default();
    if let Some(a) = s.decay_rate {
        if !(a >= 0.0 && a.is_finite()) {
            p.add(
                "synthesis.decay_rate",
                format!("expected a non-negative decay rate (1/s), found {}", Num(a)),
            );
        }
        if objective == Objective::MaxDecay {
            p.add(
                "synthesis.decay_rate",
                "objective = \"max-decay\" finds the largest decay rate itself: remove decay_rate, or choose another objective",
            );
        }
    }
    if let Some(r0) = s.max_initial_error {
        p.positive("synthesis.max_initial_error", r0);
    }
    tendon_limit(s, p);
    if s.max_initial_error.is_some()
        && a_r_zero
        && objective != Objective::MaxDecay
        && !s.decay_rate.is_some_and(|a| a > 0.0)
    {
        p.add(
            "synthesis.max_initial_error",
            "the ellipsoid of initial errors is kept invariant by a decay rate: set synthesis.decay_rate > 0 or objective = \"max-decay\"",
        );
    }
    if objective == Objective::MinGain && s.max_initial_error.is_none() {
        p.add(
            "synthesis.objective",
            "objective = \"min-gain\" bounds the tendon speeds for errors up to synthesis.max_initial_error (m): set it too",
        );
    }
    if objective == Objective::MaxDecay
        && s.max_tendon_speed.is_none()
        && s.sample_rate_hz.is_none()
    {
        p.add(
            "synthesis.objective",
            "objective = \"max-decay\" needs a bound on the gains, or the decay rate is unbounded: set synthesis.max_tendon_speed (with max_initial_error) or synthesis.sample_rate_hz",
        );
    }
    if let Some(delta) = s.model_error_bound
        && !(delta >= 0.0 && delta.is_finite())
    {
        p.add(
            "synthesis.model_error_bound",
            format!(
                "expected a non-negative bound on ||dJ||_2, found {}",
                Num(delta)
            ),
        );
    }
    if let Some(n) = s.certify_grid
        && !(2..=MAX_FIDELITY_GRID).contains(&n)
    {
        p.add(
            "synthesis.certify_grid",
            format!("expected 2 to {MAX_FIDELITY_GRID} points per axis, found {n}"),
        );
    }
    check_grid_work(s.certify_grid, s.model_error_vertices.len(), robust_grid, p);
    let prove = prove_budget(s, p);
    let prove_at_least = prove_share(s, p);
    vertices_are_read(s, prove.is_some(), p);
    let integral = integral_mode(s, p);
    let (max_bandwidth, mode) = (bandwidth(s, p), mode_certificate(s, p));
    Synthesis {
        sigma1: s.sigma1,
        sigma2: s.sigma2,
        eps1: s.eps1,
        eps2: s.eps2,
        certify_grid: s.certify_grid,
        sample_rate_hz: s.sample_rate_hz,
        robust_grid,
        model_error_vertices: s.model_error_vertices.clone(),
        objective,
        decay_rate: s.decay_rate.unwrap_or(0.0),
        max_initial_error: s.max_initial_error,
        max_tendon_speed: s.max_tendon_speed.clone(),
        model_error_bound: s.model_error_bound,
        refine,
        prove,
        prove_at_least,
        integral,
        max_bandwidth,
        mode,
        feedforward: s.feedforward.unwrap_or(false),
    }
}

/// `synthesis.max_tendon_speed`: positive speeds, on the ellipsoid of initial errors.
fn tendon_limit<V, S: AsRef<[f64]>>(s: &RawSynthesis<V, S>, p: &mut Problems) {
    if let Some(mu) = &s.max_tendon_speed {
        for (k, v) in mu.as_ref().iter().enumerate() {
            p.positive(&format!("synthesis.max_tendon_speed[{k}]"), *v);
        }
        if s.max_initial_error.is_none() {
            p.add(
                "synthesis.max_tendon_speed",
                "the tendon-speed limit holds for errors up to synthesis.max_initial_error (m): set it too",
            );
        }
    }
}

/// `synthesis.feedforward`: what it needs and what it does not combine with yet.
fn feedforward_fits(s: &Synthesis, raw: &RawSpec, inputs: usize, p: &mut Problems) {
    let not_yet = |what: &str| format!("the feedforward of r is not yet built for {what}");
    if s.integral {
        p.add(
            "synthesis.feedforward",
            not_yet("integral action (synthesis.integral = true)"),
        );
    }
    let proved = s.refine || s.prove.is_some();
    if proved && (s.model_error_bound.is_some() || inputs > 3) {
        p.add("synthesis.feedforward", not_yet("the whole-workspace prover (robust = \"proved\", prove = true) with a norm-bound model error or more than 3 reference inputs: choose robust = \"grid\""));
    }
    if inputs > crate::dense::MAX_SIDE {
        p.add(
            "synthesis.feedforward",
            not_yet(&format!(
                "more than {} reference inputs (b_r has {inputs} columns)",
                crate::dense::MAX_SIDE
            )),
        );
    }
    if raw.output.float == crate::spec::FloatType::Fixed {
        p.add(
            "output.float",
            not_yet("the integer controller: choose float = \"f32\" or \"f64\""),
        );
    }
}

/// Largest `max_bandwidth` accepted (1/s).
pub const MAX_BANDWIDTH: f64 = 1e6;

/// `synthesis.max_bandwidth`: a positive rate (1/s), above the decay rate it must coexist
/// with.
fn bandwidth<V, S>(s: &RawSynthesis<V, S>, p: &mut Problems) -> Option<f64> {
    let b = s.max_bandwidth?;
    if !(b > 0.0 && b <= MAX_BANDWIDTH) {
        p.add(
            "synthesis.max_bandwidth",
            format!(
                "expected a positive rate (1/s) up to {}, found {}",
                Num(MAX_BANDWIDTH),
                Num(b)
            ),
        );
    } else if s.decay_rate.is_some_and(|a| a >= b) {
        p.add(
            "synthesis.max_bandwidth",
            format!(
                "every pole lies between -max_bandwidth and -decay_rate: expected more than decay_rate = {}, found {}",
                Num(s.decay_rate.unwrap_or(0.0)),
                Num(b)
            ),
        );
    }
    Some(b)
}

/// The most work one cell of `[synthesis.mode]` may pose, in units of a sampled P
/// condition (a PSD cone of size 18, `svec` 171): each condition weighs `(svec(d) /
/// 171)^2`. Measured on this machine, 0.08 to 0.14 s a unit (92 units, `firmware_line_mode`
/// under Theorem 1's pairwise relaxation: about 7 s; 484 units, a PI design of 6 rules
/// under Tuan's relaxation, 36 loops of order 12: about 65 s with another solve beside it),
/// so a cell takes at most about 85 s, and a search has at most 5
/// (`synthesis::modal::MAX_DEPTH`).
pub const MAX_MODE_WORK: f64 = 600.0;

/// The certificate with the mode poses, per cell, every rule pair and grid point at the
/// four corners and at every sample: refused before any work when that is too much.
fn check_mode_work(s: &Synthesis, rules: usize, inputs: usize, p: &mut Problems) {
    let Some(m) = &s.mode else { return };
    let n = crate::modal::order(s.integral);
    let weight = |d: usize| {
        let v = (d * (d + 1) / 2) as f64 / 171.0;
        v * v
    };
    // Tuan's relaxation: every rule and every ordered pair (crate::modal).
    let pairs = rules * rules;
    // With prove, the counterexample-guided rounds add at most MAX_COUNTEREXAMPLES points
    // each (`synthesis::modal`'s counterexample-guided search).
    let added = if m.prove {
        crate::prove::MAX_COUNTEREXAMPLES * ModeCertificate::PROOF_ROUNDS
    } else {
        0
    };
    let grid = if m.grid >= 2 { m.grid.pow(3) } else { 0 };
    let points = grid + added;
    if m.prove {
        if s.feedforward && inputs > 3 {
            p.add(
                "synthesis.mode.prove",
                format!("the proof of the mode on the whole workspace covers a feedforward of at most 3 reference inputs, found {inputs}"),
            );
        }
        let conditions = 4 + samples_of(s, m);
        if conditions > 64 {
            p.add(
                "synthesis.mode.samples",
                format!("with prove, expected at most 7 samples per axis (4 corners + samples^2 conditions, at most 64), found {}", m.samples),
            );
        }
    }
    let samples = samples_of(s, m);
    let per_loop = 4.0 * weight(n + inputs) + samples as f64 * weight(2 * n);
    let work = (pairs + points) as f64 * per_loop;
    if work > MAX_MODE_WORK {
        p.add(
            "synthesis.mode",
            format!(
                "expected at most {} units of work a cell (conditions weighted by size, a sampled 9 x 9 one counting 1, about 0.14 s of solve each), found ({pairs} rules and ordered rule pairs + {grid} grid points + {added} counterexample points of prove) x {per_loop:.2} = {work:.0}: a smaller grid, fewer samples or no prove",
                Num(MAX_MODE_WORK)
            ),
        );
    }
}

/// The sampled condition's samples of a cell (none without a sample rate).
fn samples_of(s: &Synthesis, m: &ModeCertificate) -> usize {
    if s.sample_rate_hz.is_some() {
        m.samples * m.samples
    } else {
        0
    }
}

/// Largest grid and sample count of `[synthesis.mode]` (per axis).
pub const MAX_MODE_GRID: usize = 9;

/// `[synthesis.mode]`: ranges within what `[manipulator.dynamics]` accepts, low ends first;
/// the grid and the samples bounded (the SDP grows with their cubes and squares).
fn mode_certificate<V, S>(s: &RawSynthesis<V, S>, p: &mut Problems) -> Option<ModeCertificate> {
    let raw = s.mode.as_ref()?;
    let mut range_of = |field: &str, v: [f64; 2], bounds: (f64, f64), what: &str| {
        for (k, x) in v.iter().enumerate() {
            if let Some(m) = crate::diag::out_of_range(*x, bounds, what) {
                p.add(format!("synthesis.mode.{field}[{k}]"), m);
            }
        }
        if v[0] > v[1] {
            p.add(
                format!("synthesis.mode.{field}"),
                format!("expected [low, high], found [{}, {}]", Num(v[0]), Num(v[1])),
            );
        }
    };
    range_of(
        "frequency_hz",
        raw.frequency_hz,
        crate::dynamics::FREQUENCY_HZ,
        "a natural frequency (Hz)",
    );
    range_of(
        "damping_ratio",
        raw.damping_ratio,
        crate::dynamics::DAMPING_RATIO,
        "a damping ratio",
    );
    let mut count = |field: &str, v: Option<usize>, default: usize| {
        let n = v.unwrap_or(default);
        if v.is_some() && !(2..=MAX_MODE_GRID).contains(&n) {
            p.add(
                format!("synthesis.mode.{field}"),
                format!("expected 2 to {MAX_MODE_GRID} per axis, found {n}"),
            );
        }
        n
    };
    let grid = count("grid", raw.grid, crate::spec::ModeCertificate::GRID);
    let samples = count(
        "samples",
        raw.samples,
        crate::spec::ModeCertificate::SAMPLES,
    );
    if raw.samples.is_some() && s.sample_rate_hz.is_none() {
        p.add(
            "synthesis.mode.samples",
            "the samples are where the sampled loop is checked: set synthesis.sample_rate_hz too",
        );
    }
    if s.model_error_bound.is_some() {
        p.add(
            "synthesis.mode",
            "the certificate with the mode covers model-error vertices, not a norm bound: use synthesis.model_error_vertices",
        );
    }
    Some(ModeCertificate {
        range: crate::modal::ModeRange {
            frequency_hz: raw.frequency_hz,
            damping_ratio: raw.damping_ratio,
        },
        grid,
        samples,
        prove: raw.prove,
        boxes: s.prove_boxes.unwrap_or(crate::budget::DEFAULT_PROOF_BOXES),
    })
}

/// `synthesis.robust`: whether the synthesis is refined by the prover (`"proved"`) and
/// whether it imposes the `certify_grid` grid (`"grid"`, and `"proved"` with a grid).
fn robust_mode<V, S>(s: &RawSynthesis<V, S>, p: &mut Problems) -> (bool, bool) {
    let refine = s.robust == Some(Robust::Proved);
    let robust_grid = s.robust == Some(Robust::Grid) || (refine && s.certify_grid.is_some());
    if s.robust == Some(Robust::Grid) && s.certify_grid.is_none() {
        p.add(
            "synthesis.robust",
            "robust = \"grid\" imposes the conditions on the synthesis.certify_grid grid: set certify_grid too (5 to 9 points per axis keeps the solve short)",
        );
    }
    if refine && s.objective == Some(crate::lmi::Objective::MaxDecay) {
        p.add(
            "synthesis.robust",
            "robust = \"proved\" backs off a stated decay rate; with max-decay there is none yet: use min-gain or feasibility with decay_rate",
        );
    }
    (refine, robust_grid)
}

/// `synthesis.model_error_vertices` acts only where the true `J(eta)` is used (the grid,
/// the proof, the robust synthesis); without any of them nothing would read it, and the
/// design and every report would be the same without it: refused.
fn vertices_are_read<V, S>(s: &RawSynthesis<V, S>, proved: bool, p: &mut Problems) {
    if !s.model_error_vertices.is_empty() && s.certify_grid.is_none() && !proved {
        p.add(
            "synthesis.model_error_vertices",
            "the vertices act only where the true J(eta) is used: imposed with robust = \"grid\" (and certify_grid) or robust = \"proved\", checked with certify_grid or prove = true; set one of them, or remove the field",
        );
    }
}

/// `synthesis.integral`: integral action, which steps at the control rate.
fn integral_mode<V, S>(s: &RawSynthesis<V, S>, p: &mut Problems) -> bool {
    let integral = s.integral.unwrap_or(false);
    if integral && s.sample_rate_hz.is_none() {
        p.add(
            "synthesis.integral",
            "the integrator steps at the control rate (z[k+1] = z[k] + T e[k]): set synthesis.sample_rate_hz too",
        );
    }
    integral
}

/// `synthesis.prove` and `synthesis.prove_boxes`: the prover's box budget, when it runs.
fn prove_budget<V, S>(s: &RawSynthesis<V, S>, p: &mut Problems) -> Option<usize> {
    let on = s.prove == Some(true) || s.robust == Some(Robust::Proved);
    // The proof of the mode (synthesis.mode.prove) takes the same budget.
    let mode_on = s.mode.as_ref().is_some_and(|m| m.prove);
    if let Some(n) = s.prove_boxes {
        if !on && !mode_on {
            p.add(
                "synthesis.prove_boxes",
                "a box budget needs prove = true (or synthesis.mode.prove)".to_string(),
            );
        } else if !(1..=crate::budget::MAX_PROOF_BOXES).contains(&n) {
            p.add(
                "synthesis.prove_boxes",
                format!(
                    "expected 1 to {} boxes, found {n}",
                    crate::budget::MAX_PROOF_BOXES
                ),
            );
        }
    }
    on.then(|| s.prove_boxes.unwrap_or(crate::budget::DEFAULT_PROOF_BOXES))
}

/// `synthesis.prove_at_least`: the least share of the workspace `prove = true` must prove
/// (1 unless given), a number in `[0, 1]`.
fn prove_share<V, S>(s: &RawSynthesis<V, S>, p: &mut Problems) -> f64 {
    let Some(share) = s.prove_at_least else {
        return 1.0;
    };
    if s.prove != Some(true) {
        p.add(
            "synthesis.prove_at_least",
            "the share a proof must cover needs prove = true (robust = \"proved\" proves all of it)",
        );
    } else if !(0.0..=1.0).contains(&share) {
        p.add(
            "synthesis.prove_at_least",
            format!(
                "expected a share of the workspace from 0 to 1, found {}",
                Num(share)
            ),
        );
    }
    share
}

/// `[simulation]`: duration, tolerances, gains of the baseline, the start.
fn simulation(
    sim: &RawSimulation,
    reference_initial: Vec3,
    ws: Option<&Workspace>,
    p: &mut Problems,
) -> Simulation {
    p.positive("simulation.duration", sim.duration);
    check_tolerances(sim.rtol, sim.atol, p);
    for (i, k) in sim.jacobian_gain.iter().enumerate() {
        if *k < 0.0 {
            p.add(
                format!("simulation.jacobian_gain[{i}]"),
                format!("expected a non-negative gain, found {}", Num(*k)),
            );
        }
    }
    let sim_initial = sim.initial.unwrap_or(reference_initial);
    if sim.initial.is_some() && ws.is_some_and(|w| !w.contains(&sim_initial)) {
        p.add(
            "simulation.initial",
            format!("expected a point inside the workspace, found {sim_initial:?}"),
        );
    }

    Simulation {
        duration: sim.duration,
        initial: sim_initial,
        model_error: sim.model_error,
        rtol: sim.rtol,
        atol: sim.atol,
        jacobian_gain: sim.jacobian_gain,
        imperfections: imperfections(sim, p),
    }
}

/// `[simulation.sensor]`, `[simulation.actuator]` and `seed`, each within what a real loop
/// can mean (`imperfection_problem`).
fn imperfections(sim: &RawSimulation, p: &mut Problems) -> crate::imperfections::Imperfections {
    let (s, a) = (&sim.sensor, &sim.actuator);
    let i = crate::imperfections::Imperfections {
        noise: s.noise,
        latency: s.latency,
        backlash: a.backlash,
        max_speed: a.max_speed,
        start_delay: a.start_delay,
        seed: sim.seed,
    };
    for (field, message) in imperfection_problems(&(&i).into(), sim.duration) {
        p.add(format!("simulation.{field}"), message);
    }
    i
}

/// What is wrong with imperfections for a run of `duration` s, field by field (the names
/// under `simulation.`; the same checks serve the command-line flags).
pub fn imperfection_problems(
    i: &crate::imperfections::ArmImperfections,
    duration: f64,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut within = |field: String, v: f64, lo: f64, hi: f64, what: &str| {
        if let Some(message) = crate::diag::out_of_range(v, (lo, hi), what) {
            out.push((field, message));
        }
    };
    for (k, v) in i.noise.iter().enumerate() {
        within(
            format!("sensor.noise[{k}]"),
            *v,
            0.0,
            MAX_NOISE,
            "a standard deviation (m)",
        );
    }
    within(
        "sensor.latency".into(),
        i.latency,
        0.0,
        duration,
        "a latency (s)",
    );
    within(
        "actuator.backlash".into(),
        i.backlash,
        0.0,
        MAX_BACKLASH,
        "a play width (m)",
    );
    within(
        "actuator.start_delay".into(),
        i.start_delay,
        0.0,
        duration,
        "a delay (s)",
    );
    for (k, v) in i.max_speed.iter().flatten().enumerate() {
        within(
            format!("actuator.max_speed[{k}]"),
            *v,
            f64::MIN_POSITIVE,
            MAX_SPEED,
            "a tendon speed (m/s)",
        );
    }
    out
}

/// Largest measurement noise accepted (m): ten times a tracker's worst, far beyond any
/// workspace of these arms.
const MAX_NOISE: f64 = 0.1;
/// Largest backlash accepted (m).
const MAX_BACKLASH: f64 = 0.01;
/// Largest motor speed accepted (m/s).
const MAX_SPEED: f64 = 100.0;

/// The fuzzy model: memberships checked on the grid, local models `B_i = J(eta_i)` at
/// reachable, well-conditioned operating points.
fn fuzzy_model(
    manipulator: &Manipulator,
    rules: RuleBase,
    workspace: &Workspace,
    f: &RawFuzzy,
    p: &mut Problems,
) -> Option<(FuzzySettings, FuzzyModel)> {
    let vars = [&f.x, &f.y, &f.z];
    let fuzzy = FuzzySettings {
        fidelity_grid: f.fidelity_grid,
        max_condition: f.max_condition,
        allow_label_mismatch: f.allow_label_mismatch,
    };
    check_memberships("fuzzy", &rules, workspace, &fuzzy, vars, p);
    let model = match FuzzyModel::new(manipulator, rules) {
        Ok(m) => m,
        Err(u) => {
            p.add(
                "fuzzy",
                format!(
                    "expected reachable operating points: no arc reaches rule {} at {:?}",
                    u.rule + 1,
                    u.point
                ),
            );
            return None;
        }
    };
    check_local_models(&model, &fuzzy, p);
    Some((fuzzy, model))
}

/// Tendon angles within one turn either way (an angle of 1e300 degrees cannot be meant).
fn check_angles(angles: &[f64; 3], p: &mut Problems) {
    for (k, a) in angles.iter().enumerate() {
        if a.is_nan() || a.abs() > MAX_ANGLE_DEG {
            p.add(
                format!("manipulator.tendon_angles_deg[{k}]"),
                format!(
                    "expected a tendon angle from -{MAX_ANGLE_DEG} to {MAX_ANGLE_DEG} degrees, found {}",
                    Num(*a)
                ),
            );
        }
    }
}

/// At most [`MAX_RULES`] rules, and a fidelity grid whose rule-weight evaluations fit the
/// budget ([`crate::budget::MAX_FIDELITY_WORK`]).
fn check_fidelity_work(vars: [&RawVariable; 3], fidelity_grid: usize, p: &mut Problems) {
    let rule_count: usize = vars.iter().map(|v| v.values.len().max(1)).product();
    if rule_count > MAX_RULES {
        p.add(
            "fuzzy",
            format!(
                "expected at most {MAX_RULES} rules (the product of the operating values' counts per variable), found {rule_count}"
            ),
        );
    } else {
        let work = (fidelity_grid as f64).powi(3) * rule_count as f64;
        if work > crate::budget::MAX_FIDELITY_WORK {
            p.add(
                "fuzzy.fidelity_grid",
                format!(
                    "expected a fidelity grid of at most {} rule-weight evaluations, found {}^3 points times {rule_count} rules = {} (a smaller fidelity_grid)",
                    crate::diag::Num(crate::budget::MAX_FIDELITY_WORK),
                    fidelity_grid,
                    crate::diag::Num(work)
                ),
            );
        }
    }
}

/// Grid reports within [`crate::budget::MAX_GRID_POINTS`] points.
fn check_grid_work(
    certify_grid: Option<usize>,
    vertices: usize,
    robust_grid: bool,
    p: &mut Problems,
) {
    if let Some(n) = certify_grid {
        let points = crate::budget::grid_points(n, vertices, robust_grid);
        let vertices = vertices.max(1);
        if points > crate::budget::MAX_GRID_POINTS {
            p.add(
                "synthesis.certify_grid",
                format!(
                    "expected a grid whose reports check at most {} points, found {n}^3 points{} times {vertices} model-error vertex(es) = {} (a smaller certify_grid)",
                    crate::diag::Num(crate::budget::MAX_GRID_POINTS),
                    if robust_grid { " plus the (3n)^3 validation grid" } else { "" },
                    crate::diag::Num(points)
                ),
            );
        }
    }
}

/// Integrator tolerances ode23 can meet: `rtol` from [`MIN_RTOL`], `atol` in (0, 1].
fn check_tolerances(rtol: f64, atol: f64, p: &mut Problems) {
    if !(MIN_RTOL..MAX_RTOL).contains(&rtol) {
        p.add(
            "simulation.rtol",
            format!(
                "expected a relative tolerance from {} (100 machine epsilons, as ode23 requires) up to {}, found {}",
                Num(MIN_RTOL),
                Num(MAX_RTOL),
                Num(rtol)
            ),
        );
    }
    if !(atol > 0.0 && atol <= 1.0) {
        p.add(
            "simulation.atol",
            format!(
                "expected an absolute tolerance in (0, 1] m, found {}",
                Num(atol)
            ),
        );
    }
}

/// Builds one variable's partition, checking values, breaks, widths or explicit terms;
/// `var` is its table (`fuzzy.x`, or a section's `section[s].fuzzy.x`).
pub(super) fn partition(
    var: &str,
    raw: &RawVariable,
    interval: Option<[f64; 2]>,
    p: &mut Problems,
) -> Option<Partition> {
    let before = p.0.len();
    if !check_values(var, &raw.values, interval, p) {
        return None;
    }
    // A sigmoid wider than the workspace barely varies over it: a width that cannot be
    // meant (1e300, say) is refused.
    let span = interval.map_or(f64::INFINITY, |[lo, hi]| hi - lo);
    let result = match &raw.terms {
        Some(terms) => explicit_terms(var, raw, terms, span, p),
        None => break_terms(var, raw, span, before, p)?,
    };
    (p.0.len() == before).then_some(result)
}

/// `values`: 1 to [`MAX_TERMS`], strictly increasing, inside the workspace interval;
/// false when their count is wrong (nothing else can be checked then).
pub(super) fn check_values(
    var: &str,
    v: &[f64],
    interval: Option<[f64; 2]>,
    p: &mut Problems,
) -> bool {
    let field = format!("{var}.values");
    let n = v.len();
    if n == 0 || n > MAX_TERMS {
        p.add(
            field,
            format!("expected 1 to {MAX_TERMS} operating values, found {n}"),
        );
        return false;
    }
    for k in 1..n {
        if v[k] <= v[k - 1] {
            p.add(
                format!("{field}[{k}]"),
                format!(
                    "expected strictly increasing operating values, found {} after {}",
                    Num(v[k]),
                    Num(v[k - 1])
                ),
            );
        }
    }
    if let Some([lo, hi]) = interval {
        for (k, x) in v.iter().enumerate() {
            if *x < lo || *x > hi {
                p.add(
                    format!("{field}[{k}]"),
                    format!("expected an operating value inside the workspace interval [{}, {}], found {}", Num(lo), Num(hi), Num(*x)),
                );
            }
        }
    }
    true
}

/// A sigmoid width: positive, and at most the workspace interval's length `span`.
pub(super) fn check_width(var: &str, field: String, w: f64, span: f64, p: &mut Problems) {
    if w <= 0.0 {
        p.add(
            field,
            format!("expected a positive sigmoid width, found {}", Num(w)),
        );
    } else if w > span {
        p.add(
            field,
            format!(
                "expected a sigmoid width of at most the workspace's {} extent {} m, found {}",
                var.rsplit('.').next().unwrap_or(var),
                Num(span),
                Num(w)
            ),
        );
    }
}

/// `terms`: each written out as `{ rise, fall }`.
pub(super) fn explicit_terms(
    var: &str,
    raw: &RawVariable,
    terms: &[RawTerm],
    span: f64,
    p: &mut Problems,
) -> Partition {
    let at = format!("{var}.terms");
    let n = raw.values.len();
    if raw.breaks.is_some() || raw.widths.is_some() {
        p.add(
            at.clone(),
            "expected either `terms` or `breaks`/`widths`, not both",
        );
    }
    if terms.len() != n {
        p.add(
            at.clone(),
            format!(
                "expected one term per operating value ({n}), found {}",
                terms.len()
            ),
        );
    }
    let sig = |field: String, s: RawSigmoid, p: &mut Problems| {
        check_width(var, format!("{field}.width"), s.width, span, p);
        Sigmoid {
            at: s.at,
            width: s.width,
        }
    };
    let terms: Vec<Term> = terms
        .iter()
        .enumerate()
        .map(|(t, raw_t)| {
            let base = format!("{at}[{t}]");
            if n > 1 && raw_t.rise.is_none() && raw_t.fall.is_none() {
                p.add(
                    base.clone(),
                    "expected a `rise` or a `fall` sigmoid (a term without either is constant 1)",
                );
            }
            Term {
                rise: raw_t.rise.map(|s| sig(format!("{base}.rise"), s, p)),
                fall: raw_t.fall.map(|s| sig(format!("{base}.fall"), s, p)),
            }
        })
        .collect();
    Partition {
        values: raw.values.clone(),
        terms,
    }
}

/// `breaks` and `widths` (defaults: the midpoints, a tenth of the spacing); `None` when
/// their counts are wrong or the variable already has problems (more than `before`).
pub(super) fn break_terms(
    var: &str,
    raw: &RawVariable,
    span: f64,
    before: usize,
    p: &mut Problems,
) -> Option<Partition> {
    let at = |f: &str| format!("{var}.{f}");
    let v = &raw.values;
    let n = v.len();
    let breaks = raw
        .breaks
        .clone()
        .unwrap_or_else(|| v.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect());
    let widths = raw.widths.clone().unwrap_or_else(|| {
        v.windows(2)
            .map(|w| DEFAULT_WIDTH_FRACTION * (w[1] - w[0]))
            .collect()
    });
    for (field, list) in [("breaks", &breaks), ("widths", &widths)] {
        if list.len() != n - 1 {
            p.add(
                at(field),
                format!("expected {} {field} (one between each pair of adjacent operating values), found {}", n - 1, list.len()),
            );
        }
    }
    if p.0.len() > before {
        return None;
    }
    for (t, b) in breaks.iter().enumerate() {
        if !(v[t] < *b && *b < v[t + 1]) {
            p.add(
                format!("{}[{t}]", at("breaks")),
                format!(
                    "expected a break point strictly between operating values {} and {}, found {}",
                    Num(v[t]),
                    Num(v[t + 1]),
                    Num(*b)
                ),
            );
        }
        if t > 0 && *b <= breaks[t - 1] {
            p.add(
                format!("{}[{t}]", at("breaks")),
                format!(
                    "expected increasing break points, found {} after {}",
                    Num(*b),
                    Num(breaks[t - 1])
                ),
            );
        }
    }
    for (t, w) in widths.iter().enumerate() {
        check_width(var, format!("{}[{t}]", at("widths")), *w, span, p);
    }
    Some(Partition::from_breaks(v.clone(), &breaks, &widths))
}

/// Partition of unity and grades in [0, 1] on the grid, and the label lint: every term is
/// the largest at its own operating value (docs/conventions.md erratum 2, eqs. 23/24).
pub(super) fn check_memberships(
    table: &str,
    rules: &RuleBase,
    ws: &Workspace,
    fuzzy: &FuzzySettings,
    raw: [&RawVariable; 3],
    p: &mut Problems,
) {
    for (k, part) in rules.vars.iter().enumerate() {
        let var = VARIABLES[k];
        let field = if raw[k].terms.is_some() {
            format!("{table}.{var}.terms")
        } else {
            format!("{table}.{var}")
        };
        let points = ws
            .axis_grid(k, fuzzy.fidelity_grid)
            .chain(part.values.iter().copied());
        let mut worst: Option<(f64, f64)> = None;
        let mut out_of_range: Option<(usize, f64, f64)> = None;
        for v in points {
            let grades: Vec<f64> = part.eval(v).collect();
            let defect = (grades.iter().sum::<f64>() - 1.0).abs();
            if defect > UNITY_TOLERANCE && worst.is_none_or(|(d, _)| defect > d) {
                worst = Some((defect, v));
            }
            if let Some((t, g)) = grades
                .iter()
                .enumerate()
                .find(|(_, g)| !(-UNITY_TOLERANCE..=1.0 + UNITY_TOLERANCE).contains(*g))
            {
                out_of_range.get_or_insert((t, *g, v));
            }
        }
        if let Some((defect, v)) = worst {
            p.add(
                field.clone(),
                format!(
                    "expected memberships that sum to 1 within {UNITY_TOLERANCE:e} over the workspace, found a sum off by {defect:.3e} at {var} = {v}"
                ),
            );
        }
        if let Some((t, g, v)) = out_of_range {
            p.add(
                field.clone(),
                format!(
                    "expected grades of membership in [0, 1], found term {t} = {g} at {var} = {v}"
                ),
            );
        }
        if fuzzy.allow_label_mismatch {
            continue;
        }
        for (t, value) in part.values.iter().enumerate() {
            let grades: Vec<f64> = part.eval(*value).collect();
            let (best, g_best) =
                grades
                    .iter()
                    .copied()
                    .enumerate()
                    .fold(
                        (t, grades[t]),
                        |acc, (j, g)| if g > acc.1 { (j, g) } else { acc },
                    );
            if best != t {
                let affected: Vec<String> = (0..rules.len())
                    .filter(|&i| rules.terms_of(i)[k] == t)
                    .map(|i| (i + 1).to_string())
                    .collect();
                p.add(
                    field.clone(),
                    format!(
                        "expected term {t} to weigh most at its own operating value {var} = {value}, but term {best} does ({g_best:.4} against {:.4}); rule(s) {} would weigh most at another rule's point (the paper's eq. 23/24 label swap). Reorder the terms, or set fuzzy.allow_label_mismatch = true to accept it",
                        grades[t],
                        affected.join(", ")
                    ),
                );
            }
        }
    }
}

/// Every operating point is well conditioned and has positive tendon lengths.
fn check_local_models(model: &FuzzyModel, fuzzy: &FuzzySettings, p: &mut Problems) {
    for (i, lm) in model.local.iter().enumerate() {
        let at = format!("rule {} at operating point {:?}", i + 1, lm.point);
        if !(lm.condition.is_finite() && lm.condition <= fuzzy.max_condition) {
            p.add(
                "fuzzy",
                format!(
                    "expected J well conditioned at every operating point, but J is {} at {at}: condition number {:.4e} (bound fuzzy.max_condition = {})",
                    if lm.condition.is_finite() { "ill-conditioned" } else { "singular" },
                    lm.condition,
                    fuzzy.max_condition
                ),
            );
        }
        if let Some((k, tau)) = lm.tendons.iter().enumerate().find(|(_, t)| **t <= 0.0) {
            p.add(
                "fuzzy",
                format!(
                    "expected positive tendon lengths, but tendon {} would be {tau:.6} m at {at}",
                    k + 1
                ),
            );
        }
    }
}

/// Points per axis of the grid on which tendon lengths are checked. The lengths are smooth
/// in `eta`, so a 21^3 grid finds a workspace that reaches a non-positive length; the
/// simulator checks every step of a run as well.
const TENDON_GRID: usize = 21;

/// Every point of the workspace grid (and the named points) is reachable with positive
/// tendon lengths.
fn check_tendons(
    m: &Manipulator,
    ws: &Workspace,
    n: usize,
    points: &[(&str, Vec3)],
    p: &mut Problems,
) {
    let mut worst: Option<(f64, usize, Vec3)> = None;
    for eta in ws.grid(n) {
        match m.tendon_lengths(&eta) {
            None => {
                p.add("workspace", format!("expected every workspace point to be reachable by a constant-curvature arc, found {eta:?}"));
                return;
            }
            Some(u) => {
                for (k, tau) in u.iter().enumerate() {
                    if *tau <= 0.0 && worst.is_none_or(|(w, _, _)| *tau < w) {
                        worst = Some((*tau, k, eta));
                    }
                }
            }
        }
    }
    if let Some((tau, k, eta)) = worst {
        p.add(
            "workspace",
            format!(
                "expected positive tendon lengths over the workspace, but tendon {} would be {tau:.6} m at {eta:?} (curvature too high for d = {}: shrink the workspace or d)",
                k + 1,
                m.d()
            ),
        );
    }
    for (field, eta) in points {
        let u = m.tendon_lengths(eta).unwrap_or([f64::NAN; 3]);
        if let Some((k, tau)) = u.iter().enumerate().find(|(_, t)| t.is_nan() || **t <= 0.0) {
            p.add(
                *field,
                format!(
                    "expected positive tendon lengths, but tendon {} would be {tau:.6} m here",
                    k + 1
                ),
            );
        }
    }
}
