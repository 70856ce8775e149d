//! `synth simulate` and `synth compare` of an arm given by `[[section]]`: the runs of
//! `synth::scenario::arm` (the arm's own kinematics sampled at the control rate, the real
//! loop's imperfections of `[simulation]` with the flags' overrides), printed or as JSON.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::simulate::{Designs, LoopArgs, Which};
use super::{CliError, Io, Verdict};
use crate::dense::Matrix;
use crate::gains::arm::ArmGainsFile;
use crate::imperfections::ArmImperfections;
use crate::plot::arm_figure as figure;
use crate::scenario::arm::{Plan, baselines, fuzzy};
use crate::sim::arm::{ArmRun, ArmSample, Law, Recorded, Task, run_observed};
use crate::sim::thinned::Thinned;
use crate::spec::{ArmSimulation, ArmSpec};

/// The flags an arm's run does not take, with why.
fn refused(args: &LoopArgs) -> Option<&'static str> {
    args.rate
        .is_some()
        .then_some("--rate: an arm's run is sampled at its spec's synthesis.sample_rate_hz")
}

/// Refuses a run whose integration would take too long, before it starts.
fn affordable(task: &Task<'_>) -> Result<(), CliError> {
    match crate::sim::arm::too_long(task) {
        Some(why) => Err(CliError::Usage(format!(
            "--mode-frequency, --mode-damping, --actuator-lag: {why}"
        ))),
        None => Ok(()),
    }
}

/// One value for every entry, or `n`.
fn per_entry(flag: &str, v: &[f64], n: usize, what: &str) -> Result<Vec<f64>, CliError> {
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        k if k == n => Ok(v.to_vec()),
        k => Err(CliError::Usage(format!(
            "{flag}: expected one value or {n} ({what}), comma-separated, found {k}"
        ))),
    }
}

/// `spec`'s `[simulation]` with the flags' overrides, checked.
fn simulation(spec: &ArmSpec, args: &LoopArgs) -> Result<ArmSimulation, CliError> {
    let (t, n) = (spec.task(), spec.model.arm.tendons());
    let mut sim = spec.simulation.clone();
    let i: &mut ArmImperfections = &mut sim.imperfections;
    if let Some(v) = &args.noise {
        i.noise = per_entry("--noise", v, t, "one per coordinate of eta")?;
    }
    if let Some(v) = &args.max_speed {
        i.max_speed = Some(per_entry("--max-speed", v, n, "one per tendon")?);
    }
    i.latency = args.latency.unwrap_or(i.latency);
    i.backlash = args.backlash.unwrap_or(i.backlash);
    i.start_delay = args.start_delay.unwrap_or(i.start_delay);
    i.seed = args.seed.unwrap_or(i.seed);
    sim.dynamics = super::simulate::dynamics_over(sim.dynamics, args, "simulation.dynamics")?;
    let problems = crate::spec::imperfection_problems(i, sim.duration);
    if let Some((field, message)) = problems.first() {
        let name = field.rsplit('.').next().unwrap_or(field);
        let flag = name.split('[').next().unwrap_or(name).replace('_', "-");
        return Err(CliError::Usage(format!(
            "--{flag} (or simulation.{field}): {message}"
        )));
    }
    if let Some(v) = &args.model_error {
        let d = per_entry("--model-error", v, t * t, "row by row")?;
        if let Some(x) = d.iter().find(|x| !x.is_finite()) {
            return Err(CliError::Usage(format!(
                "--model-error: expected finite entries, found {x}"
            )));
        }
        let zero = d.iter().all(|x| *x == 0.0);
        sim.model_error = (!zero).then(|| Matrix::from_fn(t, t, |r, c| d[r * t + c]));
    }
    Ok(sim)
}

/// The spec and its run settings, or why the arm cannot run.
fn set_up(
    (path, source): (&Path, String),
    args: &LoopArgs,
) -> Result<(ArmSpec, ArmSimulation), CliError> {
    if let Some(why) = refused(args) {
        return Err(CliError::Usage(why.to_string()));
    }
    let spec = ArmSpec::parse(path, source.clone())?;
    if spec.synthesis.sample_rate_hz.is_none() {
        let problem = (
            "synthesis.sample_rate_hz".to_string(),
            "an arm's run is sampled at the control rate: expected a rate (Hz)".to_string(),
        );
        return Err(crate::diag::InputError::at_fields(path, &source, vec![problem]).into());
    }
    let sim = simulation(&spec, args)?;
    Ok((spec, sim))
}

/// The gains file `given`, or the spec's default, checked against the spec.
fn gains(spec: &ArmSpec, given: Option<&Path>) -> Result<(ArmGainsFile, PathBuf), CliError> {
    let path = given.map_or_else(
        || Path::new("generated/gains").join(crate::gains::GainsFile::file_name(&spec.name)),
        Path::to_path_buf,
    );
    Ok((ArmGainsFile::load_for(&path, spec)?, path))
}

/// What `synth simulate` of an arm is asked for: the law, the flags, `--json`, and the
/// paths of `--csv` and `--plot`.
pub(super) type SimulateArgs<'a> = (
    Which,
    &'a LoopArgs,
    bool,
    (Option<&'a Path>, Option<&'a Path>),
);

/// `synth simulate --json` of an arm.
#[derive(Serialize)]
struct Simulated<'a> {
    spec: &'a str,
    rate_hz: f64,
    duration: f64,
    model_error: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    imperfections: Option<&'a ArmImperfections>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dynamics: Option<&'a crate::dynamics::ArmDynamics>,
    runs: Vec<Named<'a>>,
}

/// One law's run.
#[derive(Serialize)]
struct Named<'a> {
    controller: &'a str,
    #[serde(flatten)]
    run: &'a ArmRun,
}

/// Whether `i` has any imperfection (the seed aside).
fn imperfect(i: &ArmImperfections) -> bool {
    *i != ArmImperfections {
        noise: vec![0.0; i.noise.len()],
        seed: i.seed,
        ..ArmImperfections::default()
    }
}

/// The runs, printed or as JSON; exit 7 when one stopped early.
fn report(
    spec: &ArmSpec,
    sim: &ArmSimulation,
    rows: &[(&str, ArmRun)],
    json: bool,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let rate = spec.synthesis.sample_rate_hz.unwrap_or(f64::NAN);
    let verdict = if rows.iter().any(|(_, r)| r.stopped.is_some()) {
        Verdict::Stopped
    } else {
        Verdict::Success
    };
    let imperfections = imperfect(&sim.imperfections).then_some(&sim.imperfections);
    if json {
        io.json(&Simulated {
            spec: &spec.name,
            rate_hz: rate,
            duration: sim.duration,
            model_error: sim.model_error.is_some(),
            imperfections,
            dynamics: (!sim.dynamics.is_none()).then_some(&sim.dynamics),
            runs: rows
                .iter()
                .map(|(c, run)| Named { controller: c, run })
                .collect(),
        })?;
        return Ok(verdict);
    }
    let mut text = format!(
        "arm spec `{}`, {} s, control sampled at {rate} Hz, {}{}{}\n",
        spec.name,
        sim.duration,
        if sim.model_error.is_some() {
            "with simulation.model_error"
        } else {
            "the arm's own kinematics"
        },
        if imperfections.is_some() {
            ", with the real loop's imperfections"
        } else {
            ""
        },
        if sim.dynamics.is_none() {
            String::new()
        } else {
            format!(", on an arm with {}", sim.dynamics.describe())
        }
    );
    for (c, r) in rows {
        let _ = writeln!(
            text,
            "  {c:<16} final |e| {:.4e} m, max |e| {:.4e} m, IAE {:.4e} m s, max tendon speed {:.4} m/s, inconsistent share {:.2e} ({} ticks)",
            r.final_error, r.max_error, r.iae, r.max_speed, r.max_inconsistent, r.ticks
        );
        if let Some(why) = &r.stopped {
            let _ = writeln!(text, "    stopped {why}");
        }
    }
    io.print(&text)?;
    Ok(verdict)
}

/// The CSV's first line ([`crate::sim::arm::columns`]).
fn csv_header(task: usize, tendons: usize) -> String {
    crate::sim::arm::columns(task, tendons).join(",") + "\n"
}

fn csv_row(s: &ArmSample) -> String {
    let row: Vec<String> = s.row().iter().map(|v| format!("{v:e}")).collect();
    row.join(",") + "\n"
}

/// Runs `law`, streaming its ticks to the CSV at `csv` and keeping them (thinned) for the
/// plot when `plot`; the CSV is committed only when the whole run is written.
fn observed(
    task: &Task<'_>,
    law: &Law<'_>,
    (csv, plot): (Option<&Path>, bool),
) -> Result<(ArmRun, Vec<ArmSample>), CliError> {
    let mut out = csv.map(crate::output::Pending::open).transpose()?;
    let header = csv_header(task.eta_r0.len(), task.model.arm.tendons());
    let failed = |e: std::io::Error| format!("cannot write the CSV: {e}");
    if let Some(c) = out.as_mut() {
        c.writer()
            .write_all(header.as_bytes())
            .map_err(|e| CliError::Failure(failed(e)))?;
    }
    let mut kept = Thinned::new(crate::sim::MAX_RECORDED);
    let mut sink = |s: &ArmSample| -> Result<(), String> {
        if let Some(c) = out.as_mut() {
            c.writer()
                .write_all(csv_row(s).as_bytes())
                .map_err(failed)?;
        }
        if plot {
            kept.offer(s.clone());
        }
        Ok(())
    };
    let run = run_observed(task, law, Some(&mut sink)).map_err(CliError::Failure)?;
    if let Some(c) = out {
        c.commit()?;
    }
    Ok((run, kept.into_vec()))
}

/// `synth simulate` of the arm spec at `path`: one law.
/// `spec` is the spec's path and text; `run` the law, the flags, `--json`, and the paths
/// of `--csv` and `--plot`.
pub(super) fn simulate(
    spec: (&Path, String),
    gains_path: Option<&Path>,
    (which, args, json, (csv, plot)): SimulateArgs<'_>,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let path = spec.0.to_path_buf();
    let (spec, sim) = set_up(spec, args)?;
    let file = match which {
        Which::Fuzzy => Some(gains(&spec, gains_path)?),
        _ => None,
    };
    let inputs: Vec<PathBuf> = std::iter::once(path.clone())
        .chain(file.as_ref().map(|(_, g)| g.clone()))
        .collect();
    crate::output::check_targets(csv.iter().chain(plot.iter()).copied(), &inputs)?;
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let plan = Plan::new(&spec, &sim).ok_or_else(|| CliError::Failure("no rate".into()))?;
    let task = plan.task(&spec, &sim);
    affordable(&task)?;
    let held = file.as_ref().map(|(f, _)| f.gains());
    let (name, law) = match (&held, which) {
        (Some([f, k, g]), _) => ("fuzzy", Law::Fuzzy { f, g, k }),
        (None, Which::JacobianClosed) => (
            "jacobian-closed",
            Law::ClosedLoopJacobian {
                gain: &sim.jacobian_gain,
            },
        ),
        _ => ("jacobian-open", Law::OpenLoopJacobian),
    };
    let (run, ticks) = observed(&task, &law, (csv, plot.is_some()))?;
    if let Some(p) = plot {
        let svg = figure(&format!("{}: {name}", spec.name), &[(name, &ticks)]);
        crate::output::write_file(p, svg, &inputs)?;
    }
    let row = (name, run);
    report(&spec, &sim, std::slice::from_ref(&row), json, io)
}

/// A `--with` spec's design: its name in the report, the spec, its run settings and its
/// gains file.
type Sibling = (String, ArmSpec, ArmSimulation, ArmGainsFile);

/// The `--with` specs' designs, each checked to run on the same plant as `spec` (the arm,
/// the reference, the control rate and `[simulation]` with the flags, equal field by
/// field); their files join `inputs`.
fn siblings(
    (spec, sim): (&ArmSpec, &ArmSimulation),
    designs: &Designs<'_>,
    args: &LoopArgs,
    inputs: &mut Vec<PathBuf>,
) -> Result<Vec<Sibling>, CliError> {
    let mut out = Vec::new();
    for (k, other) in designs.with.iter().enumerate() {
        let source = crate::diag::read_input(other, "spec")?;
        let shown = crate::diag::shown(other);
        if !crate::spec::arm::has_sections(&source) {
            return Err(CliError::Usage(format!(
                "--with {shown}: expected a spec of an arm given by [[section]], as the compared spec is"
            )));
        }
        let (o, o_sim) = set_up((other, source), args)?;
        let differs = [
            (
                o.model.arm != spec.model.arm,
                "arm ([[section]] d, tendon_angles_deg)",
            ),
            (o.reference != spec.reference, "[reference]"),
            (
                o.synthesis.sample_rate_hz != spec.synthesis.sample_rate_hz,
                "synthesis.sample_rate_hz",
            ),
            (
                o_sim != *sim,
                "[simulation] after the flags (its dynamics too: the flags can set both)",
            ),
        ];
        if let Some((_, what)) = differs.iter().find(|(d, _)| *d) {
            return Err(CliError::Usage(format!(
                "--with {shown}: expected a design for the same plant as `{}`, found a different {what}",
                spec.name
            )));
        }
        let (file, g) = gains(&o, designs.with_gains.get(k).map(PathBuf::as_path))?;
        inputs.extend([other.clone(), g.clone()]);
        out.push((
            format!("fuzzy ({})", crate::diag::shown(&g)),
            o,
            o_sim,
            file,
        ));
    }
    Ok(out)
}

/// `synth compare` of the arm spec at `path`: the fuzzy law of its gains file, of every
/// `--gains` file and of every `--with` spec's design (on the same plant), and both
/// baselines.
/// `spec` is the spec's path and text; `run` the flags, `--json`, and the path of `--plot`.
pub(super) fn compare(
    spec: (&Path, String),
    designs: &Designs<'_>,
    (args, json, plot): (&LoopArgs, bool, Option<&Path>),
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let path = spec.0.to_path_buf();
    let (spec, sim) = set_up(spec, args)?;
    let (file, gains_path) = gains(&spec, designs.design)?;
    let mut files = vec![("fuzzy".to_string(), file)];
    let mut inputs = vec![path, gains_path];
    for g in designs.extra {
        let name = format!("fuzzy ({})", crate::diag::shown(g));
        files.push((name, ArmGainsFile::load_for(g, &spec)?));
        inputs.push(g.clone());
    }
    let others = siblings((&spec, &sim), designs, args, &mut inputs)?;
    let plan = Plan::new(&spec, &sim).ok_or_else(|| CliError::Failure("no rate".into()))?;
    let task = plan.task(&spec, &sim);
    affordable(&task)?;
    crate::output::check_targets(plot, &inputs)?;
    let record = plot.is_some();
    // The spec's designs, the --with designs (each on its own task: its module's premises
    // and limits, the same plant), then the baselines.
    let mut rows: Vec<(String, Recorded)> = (files.iter())
        .map(|(name, f)| (name.clone(), fuzzy(&task, f, record)))
        .collect();
    for (name, o, o_sim, o_file) in &others {
        let o_plan = Plan::new(o, o_sim).ok_or_else(|| CliError::Failure("no rate".into()))?;
        rows.push((name.clone(), fuzzy(&o_plan.task(o, o_sim), o_file, record)));
    }
    rows.extend(
        baselines(&task, &sim, record)
            .into_iter()
            .map(|(name, run)| (name.to_string(), run)),
    );
    if let Some(p) = plot {
        let ticks: Vec<(&str, &[ArmSample])> = (rows.iter())
            .map(|(name, (_, t))| (name.as_str(), t.as_slice()))
            .collect();
        let title = format!("{}: controllers compared", spec.name);
        let ins: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        crate::output::write_file(p, figure(&title, &ticks), &ins)?;
    }
    let rows: Vec<(&str, ArmRun)> = (rows.iter())
        .map(|(name, (run, _))| (name.as_str(), run.clone()))
        .collect();
    report(&spec, &sim, &rows, json, io)
}
