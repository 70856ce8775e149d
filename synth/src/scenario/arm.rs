//! An arm's runs from its spec (`synth simulate` and `synth compare` of a `[[section]]`
//! spec): the task of `synth::sim::arm` built from the spec's reference, limits, control
//! rate and `[simulation]`, for the fuzzy law of a gains file and the paper's two Jacobian
//! baselines.

use crate::dense::{Dense, Matrix};
use crate::gains::arm::ArmGainsFile;
use crate::sim::arm::{ArmRun, Law, Recorded, Task, run, run_recorded};
use crate::spec::{ArmSimulation, ArmSpec};

/// What a task borrows that the spec does not hold: the start's error and the model error
/// in tendon space.
#[derive(Debug, Clone)]
pub struct Plan {
    period: f64,
    initial_error: Vec<f64>,
    model_error: Option<Matrix>,
}

/// `D` (`3 S x 3 S`, the law's rates) in tendon space, as the synthesis perturbs the plant:
/// `D R'`, `R` the law's tendon map (`D` itself with three tendons a section).
pub fn in_tendon_space(spec: &ArmSpec, d: &Matrix) -> Matrix {
    let d = Dense::from_fn(d.rows(), d.cols(), |r, c| d.at(r, c));
    let t = match crate::synthesis::arm::tendon_map(&spec.model.arm) {
        Some(r) => d.mul(&r.transpose()),
        None => d,
    };
    Matrix::from_fn(t.rows(), t.cols(), |r, c| t.at(r, c))
}

impl Plan {
    /// The plan of `sim` for `spec`; `None` without a control rate (an arm's runs are
    /// sampled at it).
    pub fn new(spec: &ArmSpec, sim: &ArmSimulation) -> Option<Plan> {
        let hz = spec.synthesis.sample_rate_hz?;
        Some(Plan {
            period: 1.0 / hz,
            initial_error: (sim.initial.iter().zip(&spec.reference.initial))
                .map(|(a, b)| a - b)
                .collect(),
            model_error: sim.model_error.as_ref().map(|d| in_tendon_space(spec, d)),
        })
    }

    /// The task of `sim` on `spec`.
    pub fn task<'a>(&'a self, spec: &'a ArmSpec, sim: &'a ArmSimulation) -> Task<'a> {
        Task {
            model: &spec.model,
            a_r: &spec.reference.a_r,
            b_r: &spec.reference.b_r,
            eta_r0: &spec.reference.initial,
            schedule: &spec.reference.schedule,
            period: self.period,
            duration: sim.duration,
            limit: spec.synthesis.max_tendon_speed.as_deref(),
            model_error: self.model_error.as_ref(),
            initial_error: &self.initial_error,
            imperfections: &sim.imperfections,
            boxes: &spec.workspaces,
            dynamics: sim.dynamics,
        }
    }
}

/// The laws of one comparison, by name: the fuzzy law of `file` and both baselines.
pub fn runs(
    spec: &ArmSpec,
    sim: &ArmSimulation,
    file: &ArmGainsFile,
) -> Option<[(&'static str, ArmRun); 3]> {
    let all = one_design(spec, sim, file, false)?;
    Some(all.map(|(name, (run, _))| (name, run)))
}

/// The same runs with their ticks, evenly thinned (for a plot).
pub fn recorded(
    spec: &ArmSpec,
    sim: &ArmSimulation,
    file: &ArmGainsFile,
) -> Option<[(&'static str, Recorded); 3]> {
    one_design(spec, sim, file, true)
}

/// The fuzzy law of `file` and both baselines on the task of `sim`, by name; `None`
/// without a control rate.
fn one_design(
    spec: &ArmSpec,
    sim: &ArmSimulation,
    file: &ArmGainsFile,
    record: bool,
) -> Option<[(&'static str, Recorded); 3]> {
    let plan = Plan::new(spec, sim)?;
    let task = plan.task(spec, sim);
    let [(closed, c), (open, o)] = baselines(&task, sim, record);
    Some([
        ("fuzzy", fuzzy(&task, file, record)),
        (closed, c),
        (open, o),
    ])
}

/// The paper's two Jacobian controllers on `task` (with `sim`'s gains), by name.
pub fn baselines(task: &Task, sim: &ArmSimulation, record: bool) -> [(&'static str, Recorded); 2] {
    let gain = &sim.jacobian_gain;
    [
        (
            "jacobian-closed",
            go(task, &Law::ClosedLoopJacobian { gain }, record),
        ),
        ("jacobian-open", go(task, &Law::OpenLoopJacobian, record)),
    ]
}

/// The fuzzy law of `file` on `task`, recorded or not.
pub fn fuzzy(task: &Task, file: &ArmGainsFile, record: bool) -> Recorded {
    let [f, k, g] = file.gains();
    go(
        task,
        &Law::Fuzzy {
            f: &f,
            g: &g,
            k: &k,
        },
        record,
    )
}

/// `law` on `task`, with its ticks when `record`.
fn go(task: &Task, law: &Law, record: bool) -> Recorded {
    if record {
        run_recorded(task, law)
    } else {
        (run(task, law), Vec::new())
    }
}
