//! The task spec: a TOML file describing the manipulator, its workspace, the fuzzy model,
//! the reference model, the synthesis levels, the simulation and the output. Field by
//! field documentation: `specs/README.md`.
//!
//! [`Spec::load`] parses (serde, unknown fields rejected), then validates everything that
//! later stages rely on, including what needs the kinematics (reachable, well-conditioned
//! operating points, positive tendon lengths over the workspace, memberships that are a
//! partition of unity and weigh each rule most at its own point). Problems come back as a
//! [`InputError`] naming the file, line, column, field and what was expected.

use std::path::{Path, PathBuf};

pub mod arm;
pub mod digest;
mod raw;
mod validate;

pub use arm::{ArmSimulation, ArmSpec};
pub use digest::SIMULATION_ONLY;

pub use validate::imperfection_problems;

use serde::Deserialize;

use crate::diag::{self, InputError};
use crate::fuzzy::FuzzyModel;
use crate::kinematics::Manipulator;
use crate::mat3::{self, Mat3, Vec3};
use raw::RawSpec;
use validate::{Problems, validate};

/// Default tendon angles (degrees), docs/conventions.md.
pub const DEFAULT_TENDON_ANGLES_DEG: [f64; 3] = [90.0, 210.0, 330.0];
/// Default sigmoid width as a fraction of the spacing of the two operating values.
pub const DEFAULT_WIDTH_FRACTION: f64 = 0.1;
/// Default fidelity grid: points per axis.
pub const DEFAULT_FIDELITY_GRID: usize = 41;
/// Largest fidelity grid accepted (points per axis).
pub const MAX_FIDELITY_GRID: usize = 201;
/// Default bound on the condition number of `J` at an operating point.
pub const DEFAULT_MAX_CONDITION: f64 = 1e3;
/// Tolerance of the partition-of-unity check.
pub const UNITY_TOLERANCE: f64 = 1e-12;

// ---------------------------------------------------------------------------------------
// The validated spec.

pub use crate::kinematics::Workspace;

/// Fuzzy-model settings besides the memberships.
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzySettings {
    /// Fidelity grid, points per axis (eq. 27).
    pub fidelity_grid: usize,
    /// Largest accepted condition number of `J` at an operating point.
    pub max_condition: f64,
    /// Accept rules whose own membership is not the largest at their own point.
    pub allow_label_mismatch: bool,
}

/// The reference model, eq. (13): `eta_r' = A_r eta_r + B_r r(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// `A_r` (3 x 3).
    pub a_r: Mat3,
    /// `B_r`, 3 rows of `m` entries each.
    pub b_r: [Vec<f64>; 3],
    /// `eta_r(0)`.
    pub initial: Vec3,
    /// Piecewise-constant `r(t)`: `(from, r)` segments, `from` strictly increasing from 0.
    pub schedule: Vec<(f64, Vec<f64>)>,
}

impl Reference {
    /// Number of reference inputs `m`.
    pub fn inputs(&self) -> usize {
        self.b_r[0].len()
    }

    /// `r(t)`: the segment in force at `t` (the last one whose `from <= t`).
    pub fn r_at(&self, t: f64) -> &[f64] {
        let k = self
            .schedule
            .partition_point(|(from, _)| *from <= t)
            .saturating_sub(1);
        &self.schedule[k].1
    }

    /// The schedule's switching times, sorted, once each (breakpoints of the integrator).
    pub fn switching_times(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.schedule.iter().map(|(from, _)| *from).collect();
        t.sort_by(f64::total_cmp);
        t.dedup();
        t
    }

    /// Whether `A_r = 0` (then the synthesis drops `N_j`).
    pub fn a_r_is_zero(&self) -> bool {
        mat3::is_zero(&self.a_r)
    }
}

/// H-infinity levels and LMI margins of Theorem 1, and the conditions added to them. `V` is
/// a model-error vertex and `S` the tendon-speed limit: 3 x 3 and 3 for a spec of one
/// section of three tendons, rows and entries of the arm's sizes in an [`ArmSpec`].
#[derive(Debug, Clone, PartialEq)]
pub struct Synthesis<V = Mat3, S = Vec3> {
    /// `sigma1` (> 0).
    pub sigma1: f64,
    /// `sigma2` (> 0).
    pub sigma2: f64,
    /// `eps1` (> 0): `X >= eps1 I`.
    pub eps1: f64,
    /// `eps2` (> 0): `Xi_ij + Xi_ji <= -eps2 I`.
    pub eps2: f64,
    /// Points per axis of the workspace grid on which a design is also checked with the
    /// manipulator's own `J(eta)` (`synth solve` reports it); `None` for no such check.
    pub certify_grid: Option<usize>,
    /// Control rate (Hz) at which the Euler-discretised loop must also be stable (the
    /// discrete Lyapunov LMIs with the same `X`); `None` for the paper's continuous time.
    pub sample_rate_hz: Option<f64>,
    /// `robust = "grid"`: impose the condition with the manipulator's own `J(eta)` (plus each
    /// model-error vertex) at every point of the `certify_grid` grid in the synthesis.
    pub robust_grid: bool,
    /// Vertices `D_k` of the additive model-error polytope `dJ in conv{D_k}` (the conditions
    /// are affine in `dJ`, so the vertices cover the polytope); empty for none.
    pub model_error_vertices: Vec<V>,
    /// What the synthesis optimises (`"feasibility"`, `"max-decay"`, `"min-gain"`).
    pub objective: crate::lmi::Objective,
    /// Imposed decay rate `alpha` (1/s), `V' <= -2 alpha V`; 0 for none.
    pub decay_rate: f64,
    /// Largest initial error `r0` (m) the tendon-speed limit and the gain bound hold for.
    pub max_initial_error: Option<f64>,
    /// Tendon-speed limit `mu_k` (m/s) per tendon.
    pub max_tendon_speed: Option<S>,
    /// Norm bound `delta` on an additive model error `dJ` (`||dJ||_2 <= delta`).
    pub model_error_bound: Option<f64>,
    /// `robust = "proved"`: counterexample-guided synthesis (`synth::synthesis::
    /// synthesize_proved`): every counterexample of the proof becomes a robust point, until
    /// the proof covers the whole workspace. Implies `prove` and starts from the
    /// `certify_grid` grid when there is one (`robust_grid`).
    pub refine: bool,
    /// `prove = true`: `synth solve` proves the design on the whole workspace
    /// (`synth::prove`) with this box budget (`prove_boxes`), and writes it only if the
    /// proof covers all of it; `None` for no proof.
    pub prove: Option<usize>,
    /// `prove_at_least`: the least share of the workspace the proof of `prove = true` must
    /// cover for `synth solve` to write the design (1 unless given); the gains file and the
    /// modules' headers state the share proved.
    pub prove_at_least: f64,
    /// `integral = true`: integral action, the state `[e; z]` with `z' = e` and a gain
    /// `K_j` per rule (docs/synthesis.md, "Integral action").
    pub integral: bool,
    /// `max_bandwidth` (1/s): every pole of the kinematic loop (the fuzzy model's pairs and
    /// the robust points) at a real part of at least `-max_bandwidth` (docs/synthesis.md,
    /// "Bandwidth"); `None` for no bound.
    pub max_bandwidth: Option<f64>,
    /// `[synthesis.mode]`: certify the loop with the arm's first bending mode over a range
    /// (docs/dynamics.md); `None` for none.
    pub mode: Option<ModeCertificate>,
    /// `feedforward = true`: the law adds `sum_j w_j L_j r`, the `L_j` fitted along the
    /// spec's reference and certified with every condition (docs/synthesis.md,
    /// "Feedforward").
    pub feedforward: bool,
}

impl<V, S> Synthesis<V, S> {
    /// The same parameters with each model-error vertex mapped by `f` (dropped where it
    /// gives `None`).
    pub fn map_vertices<W>(self, f: impl FnMut(V) -> Option<W>) -> Synthesis<W, S> {
        Synthesis {
            model_error_vertices: self
                .model_error_vertices
                .into_iter()
                .filter_map(f)
                .collect(),
            sigma1: self.sigma1,
            sigma2: self.sigma2,
            eps1: self.eps1,
            eps2: self.eps2,
            certify_grid: self.certify_grid,
            sample_rate_hz: self.sample_rate_hz,
            robust_grid: self.robust_grid,
            objective: self.objective,
            decay_rate: self.decay_rate,
            max_initial_error: self.max_initial_error,
            max_tendon_speed: self.max_tendon_speed,
            model_error_bound: self.model_error_bound,
            refine: self.refine,
            prove: self.prove,
            prove_at_least: self.prove_at_least,
            integral: self.integral,
            max_bandwidth: self.max_bandwidth,
            mode: self.mode,
            feedforward: self.feedforward,
        }
    }
}

/// `[synthesis.mode]`: the range of the arm's first bending mode a design is certified for,
/// and where (docs/dynamics.md, "A certificate with the mode").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeCertificate {
    /// Frequencies and damping ratios.
    pub range: crate::modal::ModeRange,
    /// Points per axis of the workspace grid where the manipulator's own `J(eta)` is
    /// imposed (without the model error).
    pub grid: usize,
    /// Samples per axis of the range for the sampled condition.
    pub samples: usize,
    /// Whether each cell's conditions are proved on the whole workspace with the
    /// manipulator's own `J(eta)` (`crate::prove::mode`), each cell's `X` searched again with
    /// the proof's counterexamples added (docs/dynamics.md).
    pub prove: bool,
    /// The proof's box budget per cell (`synthesis.prove_boxes`, or the default).
    pub boxes: usize,
}

impl ModeCertificate {
    /// Samples per axis of a cell of the mode's range for the sampled condition (eq. D8),
    /// unless the spec says: its corners.
    pub const SAMPLES: usize = 2;

    /// Points per axis of the workspace grid where the loop with the mode is imposed with
    /// the manipulator's own `J(eta)`, unless the spec says: none (the fuzzy model only, as
    /// Theorem 1).
    pub const GRID: usize = 0;

    /// Rounds of the counterexample-guided search of a cell's `X` with `prove`: each adds the
    /// proof's counterexamples (at most `crate::prove::MAX_COUNTEREXAMPLES`) as points with
    /// the manipulator's own `J(eta)` and searches again.
    pub const PROOF_ROUNDS: usize = 3;
}

/// Additive model error of the simulated plant, `dJ(t) = D0 + D1 sin(omega t)`, eq. (31).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelError {
    /// Constant part `D0`.
    #[serde(deserialize_with = "crate::exact::de")]
    pub d0: Mat3,
    /// Amplitude `D1` of the sinusoidal part.
    #[serde(deserialize_with = "crate::exact::de")]
    pub d1: Mat3,
    /// Angular frequency `omega` (rad/s).
    pub omega: f64,
}

impl Default for ModelError {
    fn default() -> Self {
        ModelError {
            d0: mat3::ZERO,
            d1: mat3::ZERO,
            omega: 0.0,
        }
    }
}

impl ModelError {
    /// `dJ(t)`.
    pub fn at(&self, t: f64) -> Mat3 {
        mat3::add_scaled(&self.d0, (self.omega * t).sin(), &self.d1)
    }
}

/// Closed-loop simulation settings (Section IV).
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// Final time `t_f` (s).
    pub duration: f64,
    /// Plant initial tip position `eta(0)` (defaults to the reference's).
    pub initial: Vec3,
    /// Model error `dJ(t)`.
    pub model_error: ModelError,
    /// Integrator relative tolerance.
    pub rtol: f64,
    /// Integrator absolute tolerance.
    pub atol: f64,
    /// Diagonal of the Jacobian closed-loop controller's gain `K`.
    pub jacobian_gain: Vec3,
    /// The real loop's imperfections (`[simulation.sensor]`, `[simulation.actuator]`,
    /// `seed`; docs/simulation.md, "The real loop").
    pub imperfections: crate::imperfections::Imperfections,
}

/// Number type of the generated code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FloatType {
    /// `f32`.
    F32,
    /// `f64`.
    #[default]
    F64,
    /// Integers only, for MCUs without an FPU (docs/fixed-point.md).
    Fixed,
}

impl FloatType {
    /// The name the spec and the reports use.
    pub fn name(self) -> &'static str {
        match self {
            FloatType::F32 => "f32",
            FloatType::F64 => "f64",
            FloatType::Fixed => "fixed",
        }
    }
}

/// Output options.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Number type of the generated controller.
    #[serde(default)]
    pub float: FloatType,
    /// Whether `synth solve` also writes the C module (`<name>.h`, `<name>.c`).
    #[serde(default)]
    pub c: bool,
    /// For `float = "fixed"`: the largest `ERROR_BOUND` accepted, as a fraction of the
    /// largest command sampled over the workspace ([`DEFAULT_MAX_RELATIVE_ERROR`] when
    /// absent).
    #[serde(default)]
    pub max_relative_error: Option<f64>,
}

/// The integer controller's default accuracy: `ERROR_BOUND` at most 0.1 % of the largest
/// command.
pub const DEFAULT_MAX_RELATIVE_ERROR: f64 = 1e-3;

impl Output {
    /// The accuracy a fixed-point module is held to.
    pub fn max_relative_error(&self) -> f64 {
        self.max_relative_error
            .unwrap_or(DEFAULT_MAX_RELATIVE_ERROR)
    }
}

/// A validated task spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The file it was read from.
    pub file: PathBuf,
    /// Its text.
    pub source: String,
    /// SHA-256 of what the design depends on: the spec without [`SIMULATION_ONLY`], in a
    /// canonical form (comments and layout do not count; specs/README.md). Gains files and
    /// generated modules carry it.
    pub design_sha256: String,
    /// Module name of the generated controller (a snake_case Rust identifier).
    pub name: String,
    /// Free-form description.
    pub description: String,
    /// The manipulator.
    pub manipulator: Manipulator,
    /// The arm's own dynamics (`[manipulator.dynamics]`): simulated, not yet part of the
    /// certificate (docs/dynamics.md).
    pub dynamics: crate::dynamics::ArmDynamics,
    /// The workspace box.
    pub workspace: Workspace,
    /// Fuzzy-model settings.
    pub fuzzy: FuzzySettings,
    /// The fuzzy model: memberships and local models `B_i`.
    pub model: FuzzyModel,
    /// The feedforward `L_j` (3 x m), one per rule, fitted along the reference with
    /// `synthesis.feedforward = true` (docs/synthesis.md, eq. FF3); empty without.
    pub feedforward: Vec<crate::dense::Dense>,
    /// The reference model.
    pub reference: Reference,
    /// Synthesis parameters.
    pub synthesis: Synthesis,
    /// Simulation settings.
    pub simulation: Simulation,
    /// Output options.
    pub output: Output,
}

impl Spec {
    /// Reads and validates the spec at `path`.
    pub fn load(path: &Path) -> Result<Spec, InputError> {
        let source = diag::read_input(path, "spec")?;
        Spec::parse(path, source)
    }

    /// Parses and validates spec text; `path` names it in errors.
    pub fn parse(path: &Path, source: String) -> Result<Spec, InputError> {
        let table: toml::Table = match diag::parse_toml(path, &source) {
            Ok(t) => t,
            Err(e) => return Err(e.with_source(source)),
        };
        if table.contains_key("section") {
            let problem = (
                "section".to_string(),
                "expected one section's spec ([manipulator], [workspace], [fuzzy]): an arm given by [[section]] is an arm spec (synth::spec::ArmSpec, arcsynth.ArmSpec in Python), which every synth command reads but `synth compare --with`".to_string(),
            );
            return Err(InputError::at_fields(path, &source, vec![problem]));
        }
        let raw: RawSpec = match diag::parse_toml(path, &source) {
            Ok(raw) => raw,
            Err(e) => return Err(e.with_source(source)),
        };
        let mut p = Problems::default();
        let spec = validate(path, &source, raw, &mut p);
        match spec {
            Some(spec) if p.is_empty() => Ok(Spec {
                design_sha256: digest::design_sha256(table),
                ..spec
            }),
            _ => Err(InputError::at_fields(path, &source, p.0)),
        }
    }
}
