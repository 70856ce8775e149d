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
    let all = compared(spec, sim, &[("fuzzy", file)], false)?;
    let [a, b, c]: [_; 3] = all.try_into().ok()?;
    let named = |n: usize, (_, (run, _)): (String, Recorded)| (LAWS[n], run);
    Some([named(0, a), named(1, b), named(2, c)])
}

/// The same runs with their ticks, evenly thinned (for a plot).
pub fn recorded(
    spec: &ArmSpec,
    sim: &ArmSimulation,
    file: &ArmGainsFile,
) -> Option<[(&'static str, Recorded); 3]> {
    let all = compared(spec, sim, &[("fuzzy", file)], true)?;
    let [a, b, c]: [_; 3] = all.try_into().ok()?;
    Some([(LAWS[0], a.1), (LAWS[1], b.1), (LAWS[2], c.1)])
}

/// The names of one design's comparison, in order.
const LAWS: [&str; 3] = ["fuzzy", "jacobian-closed", "jacobian-open"];

/// The fuzzy law of every named gains file of `designs`, then both baselines, by name; each
/// with its ticks (evenly thinned) when `record`, none otherwise. `None` without a control
/// rate.
pub fn compared(
    spec: &ArmSpec,
    sim: &ArmSimulation,
    designs: &[(&str, &ArmGainsFile)],
    record: bool,
) -> Option<Vec<(String, Recorded)>> {
    let plan = Plan::new(spec, sim)?;
    let task = plan.task(spec, sim);
    let mut out: Vec<(String, Recorded)> = designs
        .iter()
        .map(|(name, file)| (name.to_string(), fuzzy(&task, file, record)))
        .collect();
    let gain = &sim.jacobian_gain;
    out.push((
        LAWS[1].into(),
        go(&task, &Law::ClosedLoopJacobian { gain }, record),
    ));
    out.push((LAWS[2].into(), go(&task, &Law::OpenLoopJacobian, record)));
    Some(out)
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
