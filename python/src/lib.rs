//! `arcsynth._arcsynth`: the Rust side of the Python package, a thin layer over the `synth`
//! library. Every operation is the command line's own code: [`run`] is `synth` in this
//! process, [`Spec::solve`] is `synth solve`'s work (`synth::cli::solve_spec`) and
//! [`Design::write`] its writing (`synth::cli::write_solved`); [`Controller`] evaluates the
//! law with `synth::controller`, as `synth simulate` does. The GIL is released while Rust
//! works. Errors cross as one exception, `NativeError(exit_code, message, details_json)`,
//! which the Python layer (`arcsynth/__init__.py`) turns into one class per exit code.
//! Nothing here panics across the boundary: PyO3 turns a panic into `PanicException`, and
//! the library reports bad input as values.

// PyO3 hands the functions their arguments as owned values (a `PathBuf`, a `Vec`).
#![allow(clippy::needless_pass_by_value)]

use std::path::PathBuf;

use pyo3::create_exception;
use pyo3::prelude::*;

use synth::cli::CliError;
use synth::controller::FuzzyController;
use synth::dynamics::{ArmDynamics, Mode};
use synth::gains::GainsFile;
use synth::mat3::Vec3;

create_exception!(
    _arcsynth,
    NativeError,
    pyo3::exceptions::PyException,
    "An arcsynth failure: (exit code, message, details as JSON or None)."
);

fn native(code: i32, message: String, details: Option<String>) -> PyErr {
    NativeError::new_err((code, message, details))
}

fn from_input(e: &synth::diag::InputError) -> PyErr {
    native(e.exit_code(), e.to_string(), Some(e.to_json().to_string()))
}

fn from_cli(e: &CliError) -> PyErr {
    match e {
        CliError::Input(i) => from_input(i),
        other => native(other.exit_code(), other.to_string(), None),
    }
}

/// `synth ARGS...` in this process: (exit code, stdout, stderr).
#[pyfunction]
fn run(py: Python<'_>, args: Vec<String>) -> (i32, String, String) {
    py.detach(|| {
        let (mut out, mut err) = (Vec::new(), Vec::new());
        let argv = std::iter::once("synth".to_string()).chain(args);
        let code = synth::cli::run(argv, &mut out, &mut err);
        (
            code,
            String::from_utf8_lossy(&out).into_owned(),
            String::from_utf8_lossy(&err).into_owned(),
        )
    })
}

/// A validated task spec.
#[pyclass(frozen, module = "arcsynth._arcsynth")]
struct Spec {
    spec: synth::spec::Spec,
}

#[pymethods]
impl Spec {
    /// Reads and validates the spec at `path`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Spec> {
        let spec = py.detach(|| synth::spec::Spec::load(&path));
        spec.map(|spec| Spec { spec }).map_err(|e| from_input(&e))
    }

    /// Validates spec text; `name` stands for its file in errors.
    #[staticmethod]
    fn parse(py: Python<'_>, text: String, name: PathBuf) -> PyResult<Spec> {
        let spec = py.detach(|| synth::spec::Spec::parse(&name, text));
        spec.map(|spec| Spec { spec }).map_err(|e| from_input(&e))
    }

    /// The spec's name (its module's name).
    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone()
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.spec.file.clone()
    }

    /// Its text.
    #[getter]
    fn text(&self) -> String {
        self.spec.source.clone()
    }

    /// The design hash its gains files carry.
    #[getter]
    fn design_sha256(&self) -> String {
        self.spec.design_sha256.clone()
    }

    /// The operating points `eta_j` (m), one per rule.
    #[getter]
    fn points(&self) -> Vec<[f64; 3]> {
        self.spec.model.local.iter().map(|m| m.point).collect()
    }

    /// The local models `B_j = J(eta_j)`, one per rule.
    #[getter]
    fn local_models(&self) -> Vec<[[f64; 3]; 3]> {
        self.spec.model.local.iter().map(|m| m.b).collect()
    }

    /// `synth solve`'s work, nothing written. It runs on a worker thread while this one
    /// waits without the GIL and looks for signals every 50 ms, so that Ctrl-C raises
    /// `KeyboardInterrupt` at once (the abandoned solve ends on its own and writes nothing).
    /// `progress`, if given, is called here with a dict after each round of a `robust =
    /// "proved"` solve.
    #[pyo3(signature = (progress=None))]
    fn solve(&self, py: Python<'_>, progress: Option<Py<PyAny>>) -> PyResult<Design> {
        let spec = self.spec.clone();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let rounds = tx.clone();
            let mut observe = |r: &synth::refine::Round| {
                let _ = rounds.send(Message::Round(*r));
            };
            let solved = synth::cli::solve_spec_observed(&spec, &spec.file, &mut observe);
            // The receiver is gone after an interrupt: nothing to deliver.
            let _ = tx.send(Message::Done(
                solved
                    .map(|s| Box::new(s.file))
                    .map_err(|(e, _)| from_cli(&e)),
            ));
        });
        let mut rx = Some(rx);
        loop {
            let wait = std::time::Duration::from_millis(50);
            let waiting = rx.take();
            // The receiver moves into the GIL-free wait and back out of it.
            let (got, back) = py.detach(move || match waiting {
                Some(r) => (r.recv_timeout(wait), Some(r)),
                None => (Err(std::sync::mpsc::RecvTimeoutError::Disconnected), None),
            });
            rx = back;
            match got {
                Ok(Message::Done(file)) => {
                    return Ok(Design {
                        spec: self.spec.clone(),
                        file: *file?,
                        path: None,
                    });
                }
                Ok(Message::Round(r)) => {
                    if let Some(f) = &progress {
                        f.call1(py, (round_dict(py, &r)?,))?;
                    }
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => py.check_signals()?,
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                    return Err(native(
                        synth::exit::FAILURE,
                        "the solve ended without a result (an internal failure)".into(),
                        None,
                    ));
                }
            }
        }
    }
}

/// What the solve's worker thread reports.
enum Message {
    Round(synth::refine::Round),
    Done(PyResult<Box<GainsFile>>),
}

/// A refinement round as a dict.
fn round_dict<'py>(
    py: Python<'py>,
    r: &synth::refine::Round,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("stage", "round")?;
    d.set_item("round", r.round)?;
    d.set_item("proved_fraction", r.proved_fraction)?;
    d.set_item("certified", r.certified)?;
    d.set_item("points_added", r.points_added)?;
    d.set_item("proof_time_s", r.proof_time_s)?;
    Ok(d)
}

/// A design: the gains file of a spec.
#[pyclass(frozen, module = "arcsynth._arcsynth")]
struct Design {
    spec: synth::spec::Spec,
    file: GainsFile,
    path: Option<PathBuf>,
}

#[pymethods]
impl Design {
    /// The gains file at `path`, checked against `spec` (name, hash, rules, points).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf, spec: &Spec) -> PyResult<Design> {
        let file = py.detach(|| GainsFile::load_for(&path, &spec.spec));
        file.map(|file| Design {
            spec: spec.spec.clone(),
            file,
            path: Some(path),
        })
        .map_err(|e| from_input(&e))
    }

    /// The file it was loaded from; `None` for a design solved and not written.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// `F_j`, one per rule.
    #[getter]
    #[allow(non_snake_case)]
    fn F(&self) -> Vec<[[f64; 3]; 3]> {
        self.file.f()
    }

    /// `G_j`, one per rule.
    #[getter]
    #[allow(non_snake_case)]
    fn G(&self) -> Vec<[[f64; 3]; 3]> {
        self.file.g()
    }

    /// `K_j`, one per rule (integral designs; empty otherwise).
    #[getter]
    #[allow(non_snake_case)]
    fn K(&self) -> Vec<[[f64; 3]; 3]> {
        self.file.k()
    }

    /// `L_j`, one per rule, 3 rows of `m` (designs with feedforward; empty otherwise).
    #[getter]
    #[allow(non_snake_case)]
    fn L(&self) -> Vec<Vec<Vec<f64>>> {
        self.file
            .l()
            .iter()
            .map(synth::dense::Dense::to_rows)
            .collect()
    }

    /// The operating points of the rules.
    #[getter]
    fn points(&self) -> Vec<[f64; 3]> {
        self.file.rule.iter().map(|r| r.point).collect()
    }

    /// `[certificate]` as JSON (`None` for a file without one).
    fn certificate_json(&self) -> PyResult<Option<String>> {
        self.file
            .certificate
            .as_ref()
            .map(serde_json::to_string)
            .transpose()
            .map_err(|e| native(synth::exit::FAILURE, e.to_string(), None))
    }

    /// The gains file's text, as `synth solve` writes it.
    fn to_toml(&self) -> PyResult<String> {
        let command = format!("synth solve {}", self.spec.file.to_string_lossy());
        self.file
            .to_toml(&command)
            .map_err(|e| native(synth::exit::FAILURE, e, None))
    }

    /// Writes the gains file to `out`, the module and `lib.rs` to `code`, the C module to
    /// `c` (each optional but `out`), as `synth solve` does: one set, never over the spec.
    #[pyo3(signature = (out, code=None, c=None))]
    fn write(
        &self,
        py: Python<'_>,
        out: PathBuf,
        code: Option<PathBuf>,
        c: Option<PathBuf>,
    ) -> PyResult<PathBuf> {
        let dirs = (out.as_path(), code.as_deref(), c.as_deref());
        py.detach(|| synth::cli::write_solved(&self.spec.file, &self.spec, &self.file, dirs))
            .map_err(|e| from_cli(&e))?;
        Ok(out.join(GainsFile::file_name(&self.spec.name)))
    }
}

/// The law of a design as the generated module evaluates it, in f64: eq. (29) (with the
/// integrator for a PI design), clamped to the spec's tendon-speed limit.
#[pyclass(module = "arcsynth._arcsynth")]
struct Controller {
    law: FuzzyController,
    limit: Option<Vec3>,
    period: Option<f64>,
    workspace: synth::spec::Workspace,
    z: Vec3,
}

fn finite(eta: &Vec3, eta_r: &Vec3) -> PyResult<()> {
    if eta.iter().chain(eta_r).all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(native(
            synth::exit::USAGE,
            "an input was NaN or infinite (the module's NonFiniteInput fault)".into(),
            Some("\"NonFiniteInput\"".into()),
        ))
    }
}

#[pymethods]
impl Controller {
    #[new]
    fn new(design: &Design) -> Controller {
        let spec = &design.spec;
        Controller {
            law: FuzzyController::new(spec.model.rules.clone(), &design.file),
            limit: spec.synthesis.max_tendon_speed,
            period: spec.synthesis.sample_rate_hz.map(|r| 1.0 / r),
            workspace: spec.workspace,
            z: [0.0; 3],
        }
    }

    /// Whether the law has integral action (a state).
    #[getter]
    fn integral(&self) -> bool {
        self.law.integral()
    }

    /// The integrator `z` (m s).
    #[getter]
    fn state(&self) -> Vec3 {
        self.z
    }

    /// The integrator back to zero.
    fn reset(&mut self) {
        self.z = [0.0; 3];
    }

    /// One command: eq. (29) clamped (P), or one tick of the PI law with the integrator
    /// (outside the workspace: zero speeds and the integrator holds, as the module's fault).
    /// A design with feedforward needs the reference input `r` (one entry per column of
    /// `B_r`); one without ignores it.
    #[pyo3(signature = (eta, eta_r, r=None))]
    fn control(&mut self, eta: Vec3, eta_r: Vec3, r: Option<Vec<f64>>) -> PyResult<Vec3> {
        finite(&eta, &eta_r)?;
        let r = self.reference_input(r)?;
        if !self.law.integral() {
            let u = self.law.control(&eta, &eta_r, &r);
            return Ok(synth::controller::clamp(u, self.limit.as_ref()));
        }
        if !self.workspace.contains(&eta) {
            return Err(native(
                synth::exit::USAGE,
                format!(
                    "the tip {eta:?} is outside the workspace the design is certified on (the module's OutsideWorkspace fault)"
                ),
                Some("\"OutsideWorkspace\"".into()),
            ));
        }
        let period = self.period.unwrap_or(0.0);
        let anti = synth::controller::AntiWindup::Conditional;
        Ok(self.law.tick(
            (&eta, &eta_r, &r),
            &mut self.z,
            period,
            self.limit.as_ref(),
            anti,
        ))
    }
}

impl Controller {
    /// `r` as the law reads it: required (and of the right size) with feedforward.
    fn reference_input(&self, r: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
        let need = self.law.l.first().map(synth::dense::Dense::cols);
        match (need, r) {
            (None, r) => Ok(r.unwrap_or_default()),
            (Some(m), Some(r)) if r.len() == m && r.iter().all(|v| v.is_finite()) => Ok(r),
            (Some(m), r) => Err(native(
                synth::exit::USAGE,
                format!(
                    "the design feeds the reference input forward: expected r with {m} finite entries, found {}",
                    r.map_or("none".into(), |r| format!("{r:?}"))
                ),
                None,
            )),
        }
    }
}

/// A controller written in Python, `law(t, eta, eta_r) -> u`, called once per tick; an
/// exception it raises stops the run and is raised again to the caller.
struct PyLaw {
    law: Py<PyAny>,
    error: std::cell::RefCell<Option<PyErr>>,
}

impl synth::sim::Controller for PyLaw {
    fn name(&self) -> String {
        "python".into()
    }

    fn control(&self, m: &synth::sim::Measurement) -> Result<Vec3, synth::sim::ControlFault> {
        Python::attach(|py| {
            let u = self
                .law
                .call1(py, (m.t, m.eta, m.eta_r))
                .and_then(|v| v.extract::<Vec3>(py));
            u.map_err(|e| {
                self.error.replace(Some(e));
                synth::sim::ControlFault::External
            })
        })
    }
}

/// The spec's plant (its `[simulation]`: model error, duration, tolerances, imperfections,
/// arm) run at `rate` Hz with a controller written in Python: what `synth simulate --rate
/// RATE --json` prints for it, as JSON.
#[pyfunction]
fn simulate_law(spec: &Spec, law: Py<PyAny>, rate: f64) -> PyResult<String> {
    let mut setup = synth::sim::Setup::from_spec(&spec.spec);
    synth::sim::ticks(setup.duration, rate).map_err(|e| usage(format!("rate: {e}")))?;
    setup.timing = synth::sim::Timing::Sampled { rate };
    let controller = PyLaw {
        law,
        error: std::cell::RefCell::new(None),
    };
    let outcome = synth::sim::simulate(&setup, &controller).map_err(|e| usage(e.to_string()))?;
    if let Some(e) = controller.error.take() {
        return Err(e);
    }
    Ok(synth::cli::outcome_json(&outcome, Some(rate)).to_string())
}

/// An arm of several sections and any number of tendons (`synth::arm`,
/// docs/kinematics.md): its kinematics, for scripts; the pipeline does not take it yet.
#[pyclass(frozen, module = "arcsynth._arcsynth")]
struct Arm {
    arm: synth::arm::Arm,
}

fn usage(message: String) -> PyErr {
    native(synth::exit::USAGE, message, None)
}

impl Arm {
    fn sized(&self, v: &[f64], n: usize, what: &str) -> PyResult<()> {
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(usage(format!(
                "expected {what}: {n} finite values, found {v:?}"
            )));
        }
        Ok(())
    }

    /// `eta` checked for its size, then `f(eta)` of the library, `None` meaning that no arc
    /// reaches a section end.
    fn at<T>(&self, eta: &[f64], f: impl FnOnce(&[f64]) -> Option<T>) -> PyResult<T> {
        self.sized(eta, self.arm.state_dim(), "eta")?;
        f(eta).ok_or_else(|| {
            usage(format!(
                "no constant-curvature arc reaches a section end of eta = {eta:?}"
            ))
        })
    }
}

fn rows(m: &synth::dense::Matrix) -> Vec<Vec<f64>> {
    (0..m.rows())
        .map(|r| (0..m.cols()).map(|c| m.at(r, c)).collect())
        .collect()
}

#[pymethods]
impl Arm {
    /// Sections from the base outwards, each `(d, tendon_angles_deg)`.
    #[new]
    fn new(sections: Vec<(f64, Vec<f64>)>) -> PyResult<Arm> {
        let sections = sections
            .into_iter()
            .map(|(d, tendon_angles_deg)| synth::arm::Section {
                d,
                tendon_angles_deg,
            })
            .collect();
        let arm = synth::arm::Arm::new(sections).map_err(|e| usage(e.to_string()))?;
        Ok(Arm { arm })
    }

    #[getter]
    fn state_dim(&self) -> usize {
        self.arm.state_dim()
    }

    #[getter]
    fn tendons(&self) -> usize {
        self.arm.tendons()
    }

    #[getter]
    fn routing(&self) -> Vec<Vec<f64>> {
        rows(self.arm.routing())
    }

    #[getter]
    fn consistent_basis(&self) -> Vec<Vec<f64>> {
        rows(self.arm.consistent_basis())
    }

    #[getter]
    fn inconsistent_basis(&self) -> Vec<Vec<f64>> {
        self.arm.inconsistent_basis()
    }

    fn forward(&self, m: Vec<Vec3>) -> PyResult<Vec<f64>> {
        let flat: Vec<f64> = m.iter().flatten().copied().collect();
        self.sized(
            &flat,
            self.arm.state_dim(),
            "bending coordinates (l, a, b) per section",
        )?;
        Ok(self.arm.forward(&m))
    }

    fn inverse(&self, eta: Vec<f64>) -> PyResult<Vec<Vec3>> {
        self.at(&eta, |e| self.arm.inverse(e))
    }

    fn local_ends(&self, eta: Vec<f64>) -> PyResult<Vec<Vec3>> {
        self.at(&eta, |e| self.arm.local_ends(e))
    }

    fn jacobian(&self, eta: Vec<f64>) -> PyResult<Vec<Vec<f64>>> {
        self.at(&eta, |e| self.arm.jacobian(e)).map(|j| rows(&j))
    }

    fn tendon_lengths(&self, eta: Vec<f64>) -> PyResult<Vec<f64>> {
        self.at(&eta, |e| self.arm.tendon_lengths(e))
    }

    fn project(&self, u: Vec<f64>) -> PyResult<Vec<f64>> {
        self.sized(&u, self.arm.tendons(), "one tendon speed per tendon")?;
        Ok(self.arm.project(&u))
    }
}

/// A validated spec of any arm (`[[section]]`, specs/README.md "Any arm").
#[pyclass(frozen, module = "arcsynth._arcsynth")]
struct ArmSpec {
    spec: synth::spec::ArmSpec,
}

#[pymethods]
impl ArmSpec {
    /// Reads and validates the arm spec at `path`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<ArmSpec> {
        let spec = py.detach(|| synth::spec::ArmSpec::load(&path));
        spec.map(|spec| ArmSpec { spec })
            .map_err(|e| from_input(&e))
    }

    /// Validates arm spec text; `name` stands for its file in errors.
    #[staticmethod]
    fn parse(py: Python<'_>, text: String, name: PathBuf) -> PyResult<ArmSpec> {
        let spec = py.detach(|| synth::spec::ArmSpec::parse(&name, text));
        spec.map(|spec| ArmSpec { spec })
            .map_err(|e| from_input(&e))
    }

    #[getter]
    fn name(&self) -> String {
        self.spec.name.clone()
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.spec.file.clone()
    }

    #[getter]
    fn design_sha256(&self) -> String {
        self.spec.design_sha256.clone()
    }

    #[getter]
    fn sections(&self) -> usize {
        self.spec.sections()
    }

    #[getter]
    fn tendons(&self) -> usize {
        self.spec.model.arm.tendons()
    }

    #[getter]
    fn points(&self) -> Vec<Vec<f64>> {
        self.spec
            .model
            .local
            .iter()
            .map(|l| l.point.clone())
            .collect()
    }

    /// `synth solve`'s work for the arm (`synth::cli::solve_arm_spec`), nothing written:
    /// the design certified in tendon space as its gains file holds it, and proved where the
    /// spec asks.
    fn solve(&self, py: Python<'_>) -> PyResult<ArmDesign> {
        let solved = py.detach(|| synth::cli::solve_arm_spec(&self.spec, &self.spec.file));
        let (file, _) = solved.map_err(|e| from_cli(&e))?;
        Ok(ArmDesign {
            spec: self.spec.clone(),
            file,
            path: None,
        })
    }

    /// `synth compare`'s runs of `design` with the spec's `[simulation]` (its model error
    /// replaced by `model_error`, `3 S x 3 S` row by row, when given; empty for none), its
    /// `[simulation.dynamics]` replaced by a bending mode `(frequency Hz, damping ratio)` and
    /// an actuator lag (s) where given, as JSON: one entry per law, each with its ticks (`trajectory`, rows in the
    /// order of `columns`, evenly thinned past 65,536) when `record`.
    #[pyo3(signature = (design, model_error=None, mode=None, actuator_lag=None, record=false))]
    fn compare(
        &self,
        design: &ArmDesign,
        model_error: Option<Vec<Vec<f64>>>,
        mode: Option<(f64, f64)>,
        actuator_lag: Option<f64>,
        record: bool,
    ) -> PyResult<String> {
        let mut sim = self.spec.simulation.clone();
        if let Some(d) = model_error {
            sim.model_error = self.model_error(&d)?;
        }
        sim.dynamics = dynamics(sim.dynamics, mode, actuator_lag)?;
        let no_rate = || {
            usage("an arm's run is sampled at the control rate: the spec has no synthesis.sample_rate_hz".into())
        };
        let plan = synth::scenario::arm::Plan::new(&self.spec, &sim).ok_or_else(no_rate)?;
        if let Some(why) = synth::sim::arm::too_long(&plan.task(&self.spec, &sim)) {
            return Err(usage(format!("mode, actuator_lag: {why}")));
        }
        let columns = synth::sim::arm::columns(self.spec.task(), self.spec.model.arm.tendons());
        let entry = |name: &str, run: &synth::sim::arm::ArmRun| {
            let mut v = serde_json::to_value(run).unwrap_or_default();
            v["controller"] = serde_json::Value::from(name);
            v
        };
        let rows: Vec<serde_json::Value> = if record {
            let runs = synth::scenario::arm::recorded(&self.spec, &sim, &design.file)
                .ok_or_else(no_rate)?;
            (runs.iter())
                .map(|(name, (run, ticks))| {
                    let mut v = entry(name, run);
                    let table: Vec<Vec<f64>> =
                        ticks.iter().map(synth::sim::arm::ArmSample::row).collect();
                    v["trajectory"] = serde_json::to_value(table).unwrap_or_default();
                    v["columns"] = serde_json::to_value(&columns).unwrap_or_default();
                    v
                })
                .collect()
        } else {
            let runs =
                synth::scenario::arm::runs(&self.spec, &sim, &design.file).ok_or_else(no_rate)?;
            runs.iter().map(|(name, run)| entry(name, run)).collect()
        };
        Ok(serde_json::Value::from(rows).to_string())
    }
}

impl ArmSpec {
    /// `d` (`3 S x 3 S`, finite; empty: none) as the run's model error.
    fn model_error(&self, d: &[Vec<f64>]) -> PyResult<Option<synth::dense::Matrix>> {
        let t = self.spec.task();
        let square = d.len() == t
            && d.iter()
                .all(|r| r.len() == t && r.iter().all(|v| v.is_finite()));
        if !d.is_empty() && !square {
            return Err(usage(format!(
                "model_error: expected a {t} x {t} matrix of finite entries"
            )));
        }
        Ok((!d.is_empty()).then(|| synth::dense::Matrix::from_fn(t, t, |r, c| d[r][c])))
    }
}

/// The spec's dynamics `base` with Python's arguments over it, checked as the flags are.
fn dynamics(
    base: ArmDynamics,
    mode: Option<(f64, f64)>,
    actuator_lag: Option<f64>,
) -> PyResult<ArmDynamics> {
    let d = ArmDynamics {
        mode: mode
            .map(|(frequency_hz, damping_ratio)| Mode {
                frequency_hz,
                damping_ratio,
            })
            .or(base.mode),
        actuator_lag: actuator_lag.unwrap_or(base.actuator_lag),
    };
    match d.problems().first() {
        Some((field, message)) => {
            let name = match *field {
                "frequency_hz" => "mode_frequency",
                "damping_ratio" => "mode_damping",
                _ => "actuator_lag",
            };
            Err(usage(format!("{name}: {message}")))
        }
        None => Ok(d),
    }
}

/// An arm's design: its gains file, the law in tendon space.
#[pyclass(frozen, module = "arcsynth._arcsynth")]
struct ArmDesign {
    spec: synth::spec::ArmSpec,
    file: synth::gains::arm::ArmGainsFile,
    path: Option<PathBuf>,
}

#[pymethods]
impl ArmDesign {
    /// The arm gains file at `path`, checked against `spec` (name, hash, rules, shapes).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf, spec: &ArmSpec) -> PyResult<ArmDesign> {
        let file = py.detach(|| synth::gains::arm::ArmGainsFile::load_for(&path, &spec.spec));
        file.map(|file| ArmDesign {
            spec: spec.spec.clone(),
            file,
            path: Some(path),
        })
        .map_err(|e| from_input(&e))
    }

    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// `[F_j]`, `[K_j]` (empty without integral action), `[G_j]`, each tendons x `3 S`.
    fn gains(&self) -> [Vec<Vec<Vec<f64>>>; 3] {
        self.file
            .gains()
            .map(|ms| ms.iter().map(synth::dense::Dense::to_rows).collect())
    }

    #[getter]
    fn points(&self) -> Vec<Vec<f64>> {
        self.file.rule.iter().map(|r| r.point.clone()).collect()
    }

    /// `[certificate]` as JSON.
    fn certificate_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.file.certificate)
            .map_err(|e| native(synth::exit::FAILURE, e.to_string(), None))
    }

    /// The independent check of the law the spec's module computes from these gains
    /// (rounded to its precision, inconsistent part removed), as JSON.
    fn rendered_check_json(&self, py: Python<'_>) -> PyResult<String> {
        let check = py.detach(|| synth::emit::arm::rendered_check(&self.spec, &self.file));
        serde_json::to_string(&check).map_err(|e| native(synth::exit::FAILURE, e.to_string(), None))
    }

    /// The gains file's text, as `synth solve` writes it.
    fn to_toml(&self) -> PyResult<String> {
        let command = format!("synth solve {}", self.spec.file.to_string_lossy());
        self.file
            .to_toml(&command)
            .map_err(|e| native(synth::exit::FAILURE, e, None))
    }
}

/// The Rust half of `arcsynth`.
#[pymodule]
fn _arcsynth(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NativeError", m.py().get_type::<NativeError>())?;
    m.add("__version__", synth::gains::ARCSYNTH_VERSION)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_law, m)?)?;
    m.add_class::<Spec>()?;
    m.add_class::<Design>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Arm>()?;
    m.add_class::<ArmSpec>()?;
    m.add_class::<ArmDesign>()?;
    Ok(())
}
