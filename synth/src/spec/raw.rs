//! The spec file as written: serde structs mirroring the TOML, unknown fields rejected.
//! [`super::validate`] turns them into a [`super::Spec`].

use serde::Deserialize;

use super::{
    DEFAULT_FIDELITY_GRID, DEFAULT_MAX_CONDITION, DEFAULT_TENDON_ANGLES_DEG, ModelError, Output,
};
use crate::exact::Exact;
use crate::mat3::{Mat3, Vec3};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpec {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) manipulator: RawManipulator,
    pub(super) workspace: RawWorkspace,
    pub(super) fuzzy: RawFuzzy,
    pub(super) reference: RawReference,
    pub(super) synthesis: RawSynthesis,
    #[serde(default)]
    pub(super) simulation: RawSimulation,
    #[serde(default)]
    pub(super) output: Output,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawManipulator {
    pub(super) d: f64,
    #[serde(default = "default_angles", deserialize_with = "crate::exact::de")]
    pub(super) tendon_angles_deg: [f64; 3],
    #[serde(default)]
    pub(super) dynamics: Option<RawDynamics>,
}

/// `[manipulator.dynamics]`: the first bending mode (both fields or neither) and the
/// actuator lag.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDynamics {
    pub(super) frequency_hz: Option<f64>,
    pub(super) damping_ratio: Option<f64>,
    #[serde(default)]
    pub(super) actuator_lag: f64,
}

fn default_angles() -> [f64; 3] {
    DEFAULT_TENDON_ANGLES_DEG
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorkspace {
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) x: [f64; 2],
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) y: [f64; 2],
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) z: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFuzzy {
    #[serde(default = "default_grid")]
    pub(super) fidelity_grid: usize,
    #[serde(default = "default_max_condition")]
    pub(super) max_condition: f64,
    #[serde(default)]
    pub(super) allow_label_mismatch: bool,
    pub(super) x: RawVariable,
    pub(super) y: RawVariable,
    pub(super) z: RawVariable,
}

fn default_grid() -> usize {
    DEFAULT_FIDELITY_GRID
}

fn default_max_condition() -> f64 {
    DEFAULT_MAX_CONDITION
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawVariable {
    pub(super) values: Vec<f64>,
    pub(super) breaks: Option<Vec<f64>>,
    pub(super) widths: Option<Vec<f64>>,
    pub(super) terms: Option<Vec<RawTerm>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTerm {
    pub(super) rise: Option<RawSigmoid>,
    pub(super) fall: Option<RawSigmoid>,
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSigmoid {
    pub(super) at: f64,
    pub(super) width: f64,
}

/// `[reference]`: `A` is the type of `A_r` and `V` of `eta_r(0)`, 3 x 3 and 3 for one
/// section of three tendons ([`RawSpec`]), any size for an arm ([`RawArmSpec`], checked
/// against its `3 S` task variables).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "A: Exact, V: Exact"))]
pub(super) struct RawReference<A = Mat3, V = Vec3> {
    #[serde(default, deserialize_with = "crate::exact::de")]
    pub(super) a_r: Option<A>,
    pub(super) b_r: Vec<Vec<f64>>,
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) initial: V,
    pub(super) schedule: Option<Vec<RawSegment>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSegment {
    pub(super) from: f64,
    pub(super) r: Vec<f64>,
}

/// `[synthesis]`: `V` is the type of a model-error vertex and `S` of the tendon-speed limit,
/// 3 x 3 and 3 for one section of three tendons, any size for an arm (checked against its
/// `3 S` task variables and its tendons).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, bound(deserialize = "V: Exact, S: Exact"))]
pub(super) struct RawSynthesis<V = [[f64; 3]; 3], S = [f64; 3]> {
    pub(super) sigma1: f64,
    pub(super) sigma2: f64,
    #[serde(default = "default_eps")]
    pub(super) eps1: f64,
    #[serde(default = "default_eps")]
    pub(super) eps2: f64,
    pub(super) certify_grid: Option<usize>,
    pub(super) sample_rate_hz: Option<f64>,
    pub(super) robust: Option<Robust>,
    #[serde(default, deserialize_with = "crate::exact::de")]
    pub(super) model_error_vertices: Vec<V>,
    pub(super) objective: Option<crate::lmi::Objective>,
    pub(super) decay_rate: Option<f64>,
    pub(super) max_initial_error: Option<f64>,
    #[serde(default, deserialize_with = "crate::exact::de")]
    pub(super) max_tendon_speed: Option<S>,
    pub(super) model_error_bound: Option<f64>,
    pub(super) prove: Option<bool>,
    pub(super) prove_boxes: Option<usize>,
    pub(super) prove_at_least: Option<f64>,
    pub(super) integral: Option<bool>,
    pub(super) max_bandwidth: Option<f64>,
    pub(super) mode: Option<RawModeCertificate>,
    pub(super) feedforward: Option<bool>,
}

/// `[synthesis.mode]`: the range of the arm's first bending mode the design is certified
/// for (docs/dynamics.md).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModeCertificate {
    pub(super) frequency_hz: [f64; 2],
    pub(super) damping_ratio: [f64; 2],
    pub(super) grid: Option<usize>,
    pub(super) samples: Option<usize>,
    #[serde(default)]
    pub(super) prove: bool,
}

/// `synthesis.robust`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum Robust {
    /// The conditions on the fuzzy model only.
    None,
    /// Also at every point of the `certify_grid` grid with the manipulator's own `J(eta)`.
    Grid,
    /// From that grid (if any), add every counterexample the prover finds and solve again,
    /// until the proof covers the whole workspace.
    Proved,
}

fn default_eps() -> f64 {
    1e-3
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawSimulation {
    pub(super) duration: f64,
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) initial: Option<Vec3>,
    pub(super) model_error: ModelError,
    pub(super) rtol: f64,
    pub(super) atol: f64,
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) jacobian_gain: Vec3,
    pub(super) sensor: RawSensor,
    pub(super) actuator: RawActuator,
    pub(super) seed: u64,
}

impl Default for RawSimulation {
    fn default() -> Self {
        RawSimulation {
            duration: 100.0,
            initial: None,
            model_error: ModelError::default(),
            rtol: 1e-3,
            atol: 1e-6,
            jacobian_gain: [0.1; 3],
            sensor: RawSensor::default(),
            actuator: RawActuator::default(),
            seed: 0,
        }
    }
}

/// `[simulation.sensor]`: the measurement's imperfections.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawSensor {
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) noise: Vec3,
    pub(super) latency: f64,
}

/// `[simulation.actuator]`: the tendons' imperfections.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawActuator {
    pub(super) backlash: f64,
    #[serde(deserialize_with = "crate::exact::de")]
    pub(super) max_speed: Option<Vec3>,
    pub(super) start_delay: f64,
}

/// `[simulation]` of an arm: its sizes are the arm's (`3 S` coordinates, one entry per
/// tendon), and its runs are sampled at the control rate (no integrator tolerances).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawArmSimulation {
    pub(super) duration: f64,
    pub(super) initial: Option<Vec<f64>>,
    pub(super) model_error: Option<Vec<Vec<f64>>>,
    pub(super) jacobian_gain: Option<Vec<f64>>,
    pub(super) sensor: RawArmSensor,
    pub(super) actuator: RawArmActuator,
    pub(super) seed: u64,
    pub(super) dynamics: Option<RawDynamics>,
}

impl Default for RawArmSimulation {
    fn default() -> Self {
        RawArmSimulation {
            duration: 100.0,
            initial: None,
            model_error: None,
            jacobian_gain: None,
            sensor: RawArmSensor::default(),
            actuator: RawArmActuator::default(),
            seed: 0,
            dynamics: None,
        }
    }
}

/// `[simulation.sensor]` of an arm.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawArmSensor {
    pub(super) noise: Option<Vec<f64>>,
    pub(super) latency: f64,
}

/// `[simulation.actuator]` of an arm.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawArmActuator {
    pub(super) backlash: f64,
    pub(super) max_speed: Option<Vec<f64>>,
    pub(super) start_delay: f64,
}

/// A spec of any arm: `[[section]]` instead of `[manipulator]`, `[workspace]` and the
/// variables of `[fuzzy]` (specs/README.md, "Any arm"), `[simulation]` of the arm's sizes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawArmSpec {
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) section: Vec<RawSection>,
    #[serde(default)]
    pub(super) fuzzy: RawFuzzySettings,
    pub(super) reference: RawReference<Vec<Vec<f64>>, Vec<f64>>,
    pub(super) synthesis: RawSynthesis<Vec<Vec<f64>>, Vec<f64>>,
    pub(super) simulation: Option<RawArmSimulation>,
    #[serde(default)]
    pub(super) output: Output,
}

/// One `[[section]]`: its tendons, its end's box and memberships in the frame of its base.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSection {
    pub(super) d: f64,
    #[serde(default = "default_angle_list")]
    pub(super) tendon_angles_deg: Vec<f64>,
    pub(super) workspace: RawWorkspace,
    pub(super) fuzzy: RawSectionFuzzy,
}

fn default_angle_list() -> Vec<f64> {
    DEFAULT_TENDON_ANGLES_DEG.to_vec()
}

/// A section's memberships, on its end's `x, y, z` in the frame of its base.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSectionFuzzy {
    pub(super) x: RawVariable,
    pub(super) y: RawVariable,
    pub(super) z: RawVariable,
}

/// `[fuzzy]` of an arm: the settings only (the variables are each section's).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawFuzzySettings {
    pub(super) fidelity_grid: Option<usize>,
    pub(super) max_condition: f64,
    pub(super) allow_label_mismatch: bool,
}

impl Default for RawFuzzySettings {
    fn default() -> Self {
        RawFuzzySettings {
            fidelity_grid: None,
            max_condition: DEFAULT_MAX_CONDITION,
            allow_label_mismatch: false,
        }
    }
}
