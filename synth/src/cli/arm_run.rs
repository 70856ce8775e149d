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
use crate::scenario::arm::{Plan, runs};
use crate::sim::arm::{ArmRun, Law, run};
use crate::spec::{ArmSimulation, ArmSpec};

/// The flags an arm's run does not take (yet), with why.
fn refused(args: &LoopArgs, outputs: (bool, bool)) -> Option<&'static str> {
    let dynamics =
        args.mode_frequency.is_some() || args.mode_damping.is_some() || args.actuator_lag.is_some();
    if args.rate.is_some() {
        Some("--rate: an arm's run is sampled at its spec's synthesis.sample_rate_hz")
    } else if dynamics {
        Some(
            "--mode-frequency, --mode-damping, --actuator-lag: an arm given by [[section]] runs on its kinematics (no dynamics yet)",
        )
    } else if outputs.0 {
        Some("--csv: not written for an arm given by [[section]] yet")
    } else if outputs.1 {
        Some("--plot: not drawn for an arm given by [[section]] yet")
    } else {
        None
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
    outputs: (bool, bool),
) -> Result<(ArmSpec, ArmSimulation), CliError> {
    if let Some(why) = refused(args, outputs) {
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

/// `synth simulate --json` of an arm.
#[derive(Serialize)]
struct Simulated<'a> {
    spec: &'a str,
    rate_hz: f64,
    duration: f64,
    model_error: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    imperfections: Option<&'a ArmImperfections>,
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
            runs: rows
                .iter()
                .map(|(c, run)| Named { controller: c, run })
                .collect(),
        })?;
        return Ok(verdict);
    }
    let mut text = format!(
        "arm spec `{}`, {} s, control sampled at {rate} Hz, {}{}\n",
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

/// `synth simulate` of the arm spec at `path`: one law.
/// `spec` is the spec's path and text; `run` the law, the flags, `--json`, and whether
/// `--csv` and `--plot` were given.
pub(super) fn simulate(
    spec: (&Path, String),
    gains_path: Option<&Path>,
    (which, args, json, outputs): (Which, &LoopArgs, bool, (bool, bool)),
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let (spec, sim) = set_up(spec, args, outputs)?;
    let file = match which {
        Which::Fuzzy => Some(gains(&spec, gains_path)?.0),
        _ => None,
    };
    let plan = Plan::new(&spec, &sim).ok_or_else(|| CliError::Failure("no rate".into()))?;
    let task = plan.task(&spec, &sim);
    let held = file.as_ref().map(ArmGainsFile::gains);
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
    let row = (name, run(&task, &law));
    report(&spec, &sim, std::slice::from_ref(&row), json, io)
}

/// `synth compare` of the arm spec at `path`: the fuzzy law of its gains file and both
/// baselines.
/// `spec` is the spec's path and text; `run` the flags, `--json`, and whether `--plot` was
/// given.
pub(super) fn compare(
    spec: (&Path, String),
    designs: &Designs<'_>,
    (args, json, plot): (&LoopArgs, bool, bool),
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    if !designs.extra.is_empty() || !designs.with.is_empty() {
        return Err(CliError::Usage(
            "--gains, --with: an arm given by [[section]] compares its one design with the baselines (more designs not yet)".into(),
        ));
    }
    let (spec, sim) = set_up(spec, args, (false, plot))?;
    let (file, _) = gains(&spec, designs.design)?;
    let rows = runs(&spec, &sim, &file).ok_or_else(|| CliError::Failure("no rate".into()))?;
    report(&spec, &sim, &rows, json, io)
}
