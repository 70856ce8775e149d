//! `synth simulate` and `synth compare`: closed-loop runs on the nonlinear plant.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{CliError, Io, Verdict};
use crate::dynamics::{ArmDynamics, Mode};
use crate::gains;
use crate::sim::{self, Controller, Fuzzy, Jacobian, Measurement, Outcome, Setup, Timing};
use crate::spec::Spec;

/// Which controller `synth simulate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// The fuzzy controller of eq. (29) with the gains file's F_j, G_j.
    Fuzzy,
    /// u' = J(u)^-1 (eta_r' + K (eta_r - eta)), K from the spec.
    JacobianClosed,
    /// u' = J(u)^-1 eta_r'.
    JacobianOpen,
}

/// The default gains file of a spec: `generated/gains/<name>.gains.toml`.
pub fn default_gains(spec: &Spec) -> PathBuf {
    Path::new("generated/gains").join(gains::GainsFile::file_name(&spec.name))
}

/// Loads the fuzzy controller of a gains file, and says on stderr when the gains do not
/// carry the certificate for this spec (checked with the file's `X` against the spec's
/// levels, independently of the solver): simulating uncertified gains is allowed, but
/// never silently.
fn load_fuzzy(spec: &Spec, path: &Path, io: &mut Io<'_>) -> Result<Fuzzy, CliError> {
    let f = Fuzzy::load(spec, path, format!("fuzzy ({})", crate::diag::shown(path)))?;
    if let Some(why) = crate::gains::not_certified_because(spec, &f.gains) {
        let _ = writeln!(
            io.err,
            "warning: the gains {} are not certified for spec `{}`: {why}; `synth certify` searches for a certificate",
            crate::diag::shown(path),
            spec.name
        );
    }
    Ok(f)
}

/// The run's flags, shared by `synth simulate` and `synth compare`: the controller rate and
/// the real loop's imperfections (docs/simulation.md, "The real loop"), each overriding the
/// spec's `[simulation.sensor]`, `[simulation.actuator]` or `seed`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LoopArgs {
    /// Run the controller at this rate (Hz) with zero-order hold, as firmware would;
    /// continuous when absent, unless an imperfection is set or the design has integral
    /// action: then the spec's synthesis.sample_rate_hz.
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Gaussian measurement noise on eta: its standard deviation (m), one for every axis or
    /// three, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "SIGMA",
        allow_negative_numbers = true
    )]
    pub noise: Option<Vec<f64>>,
    /// Measurement latency (s): the controller sees eta(t - L).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub latency: Option<f64>,
    /// Tendon backlash: the width of each tendon's play (m).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub backlash: Option<f64>,
    /// Tendon-speed saturation (m/s): one for every tendon or three, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "V",
        allow_negative_numbers = true
    )]
    pub max_speed: Option<Vec<f64>>,
    /// Zero commands before this time (s): a start-up delay.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub start_delay: Option<f64>,
    /// Seed of the noise generator (the same seed gives the same run).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The arm's first bending mode: its natural frequency (Hz); the tip follows the
    /// commanded pose through it (docs/dynamics.md). Needs --mode-damping unless the spec
    /// has a mode.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub mode_frequency: Option<f64>,
    /// The bending mode's damping ratio (1: critical).
    #[arg(long, value_name = "ZETA", allow_negative_numbers = true)]
    pub mode_damping: Option<f64>,
    /// The actuators' first-order lag: the time constant (s) of the tendon speed behind
    /// the command.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub actuator_lag: Option<f64>,
    /// The plant's model error dJ (eq. 31), constant: one value for every entry or nine,
    /// row by row, comma-separated; replaces the spec's simulation.model_error (its
    /// sinusoidal part too). `--model-error 0` runs the exact kinematics.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "DJ",
        allow_negative_numbers = true
    )]
    pub model_error: Option<Vec<f64>>,
    /// Run the paper's kinematic plant, without the spec's [manipulator.dynamics].
    #[arg(long, conflicts_with_all = ["mode_frequency", "mode_damping", "actuator_lag"])]
    pub no_dynamics: bool,
}

/// One value for every axis, or three.
fn per_axis(flag: &str, v: &[f64]) -> Result<[f64; 3], CliError> {
    match *v {
        [a] => Ok([a; 3]),
        [a, b, c] => Ok([a, b, c]),
        _ => Err(CliError::Usage(format!(
            "{flag}: expected one value or three, comma-separated, found {}",
            v.len()
        ))),
    }
}

/// `--model-error`: one value for every entry of `dJ` or nine, row by row, all finite.
fn model_error(v: &[f64]) -> Result<crate::spec::ModelError, CliError> {
    let d0 = match *v {
        [a] => [[a; 3]; 3],
        [a, b, c, d, e, f, g, h, i] => [[a, b, c], [d, e, f], [g, h, i]],
        _ => {
            return Err(CliError::Usage(format!(
                "--model-error: expected one value (every entry of dJ) or nine (row by row), comma-separated, found {}",
                v.len()
            )));
        }
    };
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(CliError::Usage(format!(
            "--model-error: expected finite entries, found {x}"
        )));
    }
    Ok(crate::spec::ModelError {
        d0,
        ..Default::default()
    })
}

/// The spec's imperfections with the flags' overrides, checked.
fn imperfections(spec: &Spec, args: &LoopArgs) -> Result<sim::Imperfections, CliError> {
    let mut i = spec.simulation.imperfections;
    if let Some(v) = &args.noise {
        i.noise = per_axis("--noise", v)?;
    }
    if let Some(v) = &args.max_speed {
        i.max_speed = Some(per_axis("--max-speed", v)?);
    }
    i.latency = args.latency.unwrap_or(i.latency);
    i.backlash = args.backlash.unwrap_or(i.backlash);
    i.start_delay = args.start_delay.unwrap_or(i.start_delay);
    i.seed = args.seed.unwrap_or(i.seed);
    let problems = crate::spec::imperfection_problems(&(&i).into(), spec.simulation.duration);
    if let Some((field, message)) = problems.first() {
        let name = field.rsplit('.').next().unwrap_or(field);
        let flag = name.split('[').next().unwrap_or(name).replace('_', "-");
        return Err(CliError::Usage(format!(
            "--{flag} (or simulation.{field}): {message}"
        )));
    }
    Ok(i)
}

/// The spec's arm dynamics with the flags' overrides, checked.
fn dynamics(spec: &Spec, args: &LoopArgs) -> Result<ArmDynamics, CliError> {
    dynamics_over(spec.dynamics, args, "manipulator.dynamics")
}

/// `base` (the spec's dynamics, its table at `at`) with the flags' overrides, checked.
pub(super) fn dynamics_over(
    base: ArmDynamics,
    args: &LoopArgs,
    at: &str,
) -> Result<ArmDynamics, CliError> {
    if args.no_dynamics {
        return Ok(ArmDynamics::NONE);
    }
    let none = format!(" (the spec has no {at} mode)");
    let mut d = base;
    let given = (args.mode_frequency, args.mode_damping);
    d.mode = match (d.mode, given) {
        (_, (Some(frequency_hz), Some(damping_ratio))) => Some(Mode {
            frequency_hz,
            damping_ratio,
        }),
        (Some(m), (f, z)) => Some(Mode {
            frequency_hz: f.unwrap_or(m.frequency_hz),
            damping_ratio: z.unwrap_or(m.damping_ratio),
        }),
        (None, (None, None)) => None,
        (None, (Some(_), None)) => {
            return Err(CliError::Usage(format!(
                "--mode-frequency: a bending mode needs its damping ratio too: give --mode-damping{none}"
            )));
        }
        (None, (None, Some(_))) => {
            return Err(CliError::Usage(format!(
                "--mode-damping: a bending mode needs its frequency too: give --mode-frequency{none}"
            )));
        }
    };
    d.actuator_lag = args.actuator_lag.unwrap_or(d.actuator_lag);
    if let Some((field, message)) = d.problems().first() {
        let flag = match *field {
            "frequency_hz" => "mode-frequency",
            "damping_ratio" => "mode-damping",
            _ => "actuator-lag",
        };
        return Err(CliError::Usage(format!(
            "--{flag} (or {at}.{field}): {message}"
        )));
    }
    Ok(d)
}

/// The run's set-up and the controller rate in force (none: continuous).
fn setup(spec: &Spec, args: &LoopArgs, record: bool) -> Result<(Setup, Option<f64>), CliError> {
    let mut s = Setup::from_spec(spec);
    s.record = record;
    s.imperfections = imperfections(spec, args)?;
    s.dynamics = dynamics(spec, args)?;
    if let Some(v) = &args.model_error {
        s.model_error = model_error(v)?;
    }
    // Imperfections and integral action need ticks: the spec's rate unless --rate.
    let rate = args.rate.or_else(|| {
        (!s.imperfections.is_none() || spec.synthesis.integral)
            .then_some(spec.synthesis.sample_rate_hz)
            .flatten()
    });
    if let Some(rate) = rate {
        sim::ticks(s.duration, rate).map_err(|e| CliError::Usage(format!("--rate: {e}")))?;
        s.timing = Timing::Sampled { rate };
    } else if !s.imperfections.is_none() {
        return Err(CliError::Usage(
            "sensor and actuator imperfections need a sampled-data run: give --rate HZ (the spec sets no synthesis.sample_rate_hz)".into(),
        ));
    } else if spec.synthesis.integral {
        return Err(CliError::Usage(
            "a controller with integral action runs sampled: give --rate HZ (the spec sets no synthesis.sample_rate_hz)".into(),
        ));
    }
    Ok((s, rate))
}

/// One run as `synth simulate --json` prints it (without the spec's name), for callers of
/// the library that run their own controller (the Python package).
pub fn outcome_json(o: &Outcome, rate: Option<f64>) -> serde_json::Value {
    serde_json::to_value(super::json::Run::new(o, rate)).unwrap_or(serde_json::Value::Null)
}

const CSV_HEADER: &str = "t,x,y,z,x_r,y_r,z_r,u1,u2,u3,du1,du2,du3\n";

fn csv_row(p: &sim::Sample) -> String {
    let row: Vec<String> = std::iter::once(p.t)
        .chain(p.eta)
        .chain(p.eta_r)
        .chain(p.u)
        .chain(p.u_dot)
        .map(|v| format!("{v:e}"))
        .collect();
    row.join(",") + "\n"
}

fn outcome_text(o: &Outcome) -> String {
    let i = &o.indices;
    let mut s = format!(
        "{}: IAE {:.4}, ITAE {:.4}, IAV {:.4}\n  final error {:.3e} m, largest error {:.3e} m, largest tendon speed {:.3e} m/s, shortest tendon {:.4} m\n  {} steps ({} rejected), {} evaluations\n",
        o.controller,
        i.iae,
        i.itae,
        i.iav,
        i.final_error,
        i.max_error,
        i.max_tendon_speed,
        i.min_tendon_length,
        o.stats.steps,
        o.stats.rejected,
        o.stats.evaluations
    );
    if let Some(t) = o.flags.left_workspace_at {
        let _ = writeln!(s, "  WARNING: the tip left the workspace at t = {t:.3} s");
    }
    if let Some(why) = &o.stopped {
        let _ = writeln!(s, "  STOPPED early (t = {:.3} s): {why}", o.t_end);
    }
    s
}

/// `synth simulate`.
pub fn simulate(
    path: &Path,
    gains_path: Option<&Path>,
    which: Which,
    args: &LoopArgs,
    json: bool,
    (csv_path, plot_path): (Option<&Path>, Option<&Path>),
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let source = crate::diag::read_input(path, "spec")?;
    if crate::spec::arm::has_sections(&source) {
        let run = (which, args, json, (csv_path, plot_path));
        return super::arm_run::simulate((path, source), gains_path, run, io);
    }
    let spec = Spec::parse(path, source)?;
    let (s, rate) = setup(&spec, args, plot_path.is_some())?;
    let mut inputs = vec![path.to_path_buf()];
    let controller: Box<dyn Controller> = match which {
        Which::Fuzzy => {
            let g = gains_path.map_or_else(|| default_gains(&spec), Path::to_path_buf);
            inputs.push(g.clone());
            Box::new(load_fuzzy(&spec, &g, io)?)
        }
        Which::JacobianClosed => Box::new(Jacobian::closed(&spec)),
        Which::JacobianOpen => Box::new(Jacobian::open(&spec)),
    };
    let outputs = csv_path.iter().chain(plot_path.iter()).copied();
    crate::output::check_targets(outputs, &inputs)?;
    // The CSV is streamed to its temporary (or written in place to a FIFO) as the run goes.
    let mut csv = csv_path.map(crate::output::Pending::open).transpose()?;
    if let Some(c) = csv.as_mut() {
        c.writer()
            .write_all(CSV_HEADER.as_bytes())
            .map_err(|e| CliError::Failure(format!("cannot write the CSV: {e}")))?;
    }
    let started = Instant::now();
    let mut last_report = 0.0;
    let duration = s.duration;
    let err = &mut *io.err;
    let mut progress = |t: f64| {
        let elapsed = started.elapsed().as_secs_f64();
        if elapsed > 1.0 && elapsed - last_report > 0.5 {
            last_report = elapsed;
            let _ = writeln!(
                err,
                "simulating: t = {t:.1} s of {duration} s ({elapsed:.0} s so far)"
            );
        }
    };
    let mut csv_error = None;
    let mut write_row = |p: &sim::Sample| -> Result<(), String> {
        let Some(c) = csv.as_mut() else {
            return Ok(());
        };
        c.writer().write_all(csv_row(p).as_bytes()).map_err(|e| {
            let m = format!("cannot write the CSV: {e}");
            csv_error = Some(m.clone());
            m
        })
    };
    let observers = sim::Observers {
        progress: &mut progress,
        sink: csv_path
            .map(|_| &mut write_row as &mut dyn FnMut(&sim::Sample) -> Result<(), String>),
    };
    let result = sim::simulate_with(&s, controller.as_ref(), observers);
    let o = result.map_err(|e| CliError::Usage(format!("{}: {e}", crate::diag::shown(path))))?;
    if let Some(m) = csv_error {
        return Err(CliError::Failure(m));
    }
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    if let Some(c) = csv {
        c.commit()?;
    }
    if let Some(p) = plot_path {
        let title = format!("{}: {}", spec.name, o.controller);
        let svg = crate::plot::figure(&title, std::slice::from_ref(&o));
        let ins: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        crate::output::write_file(p, svg, &ins)?;
    }
    let verdict = if o.stopped.is_some() {
        Verdict::Stopped
    } else {
        Verdict::Success
    };
    if json {
        let mut v = super::json::Run::new(&o, rate);
        v.spec = Some(&spec.name);
        // No run time: the same run gives byte-identical JSON (timings are benchmarks').
        v.imperfections = (!s.imperfections.is_none()).then_some(s.imperfections);
        v.dynamics = (!s.dynamics.is_none()).then_some(s.dynamics);
        io.json(&v)?;
        return Ok(verdict);
    }
    let mut text = format!("spec `{}`, {} s, ", spec.name, spec.simulation.duration);
    text.push_str(&rate.map_or("continuous control".to_string(), |r| {
        format!("control sampled at {r} Hz")
    }));
    if !s.dynamics.is_none() {
        let _ = write!(text, ", the arm with {}", s.dynamics.describe());
    }
    text.push('\n');
    text.push_str(&outcome_text(&o));
    let _ = writeln!(text, "  ran in {elapsed_ms:.1} ms");
    io.print(&text)?;
    Ok(verdict)
}

/// Median time of one `control` call over the measurements of a recorded run, in ns.
fn tick_ns(c: &dyn Controller, o: &Outcome) -> f64 {
    let ms: Vec<Measurement> = o
        .trajectory
        .iter()
        .map(|p| Measurement {
            t: p.t,
            eta: p.eta,
            u: p.u,
            eta_r: p.eta_r,
            eta_r_dot: [0.0; 3],
        })
        .collect();
    if ms.is_empty() {
        return f64::NAN;
    }
    let mut times = Vec::new();
    for _ in 0..15 {
        let t = Instant::now();
        let mut sink = 0.0;
        // A whole tick, the integrator's step included for a PI controller.
        let mut z = [0.0; 3];
        for _ in 0..(2000 / ms.len()).max(1) {
            for m in &ms {
                sink += c.tick(m, &mut z, 0.025).map_or(0.0, |u| u[0]);
            }
        }
        std::hint::black_box(sink);
        let calls = ms.len() * (2000 / ms.len()).max(1);
        times.push(t.elapsed().as_secs_f64() * 1e9 / calls as f64);
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The fuzzy designs `synth compare` runs.
pub struct Designs<'a> {
    /// The spec's design (default `generated/gains/<name>.gains.toml`).
    pub design: Option<&'a Path>,
    /// More gains files for the spec.
    pub extra: &'a [PathBuf],
    /// Other specs whose designs run too (their simulation must be the spec's).
    pub with: &'a [PathBuf],
    /// Their gains files, by position (default each one's `generated/gains/<name>.gains.toml`).
    pub with_gains: &'a [PathBuf],
}

/// The `--with` specs' designs, each checked to simulate exactly as `s` (its set-up with
/// the same flags equal field by field), with the files they read.
fn sibling_designs(
    s: &Setup,
    d: &Designs<'_>,
    args: &LoopArgs,
    io: &mut Io<'_>,
) -> Result<(Vec<Fuzzy>, Vec<PathBuf>), CliError> {
    if d.with_gains.len() > d.with.len() {
        return Err(CliError::Usage(format!(
            "--with-gains: {} gains files for {} --with specs (the n-th belongs to the n-th spec)",
            d.with_gains.len(),
            d.with.len()
        )));
    }
    let (mut designs, mut inputs) = (Vec::new(), Vec::new());
    for (k, other) in d.with.iter().enumerate() {
        let o = Spec::load(other)?;
        let (os, _) = setup(&o, args, true)?;
        if os != *s {
            return Err(CliError::Usage(format!(
                "--with {}: its simulation differs from the compared spec's (manipulator, workspace, reference, model error, initial state, duration, tolerances, rate or imperfections), so its runs would not be comparable",
                crate::diag::shown(other)
            )));
        }
        let g = d
            .with_gains
            .get(k)
            .cloned()
            .unwrap_or_else(|| default_gains(&o));
        designs.push(load_fuzzy(&o, &g, io)?);
        inputs.extend([other.clone(), g]);
    }
    Ok((designs, inputs))
}

/// `synth compare`.
pub fn compare(
    path: &Path,
    designs: &Designs<'_>,
    args: &LoopArgs,
    json: bool,
    plot: Option<&Path>,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let source = crate::diag::read_input(path, "spec")?;
    if crate::spec::arm::has_sections(&source) {
        let run = (args, json, plot);
        return super::arm_run::compare((path, source), designs, run, io);
    }
    let spec = Spec::parse(path, source)?;
    let (s, rate) = setup(&spec, args, true)?;
    let mut controllers: Vec<Box<dyn Controller>> = Vec::new();
    let design = designs
        .design
        .map_or_else(|| default_gains(&spec), Path::to_path_buf);
    let extra = designs.extra;
    let (siblings, sibling_inputs) = sibling_designs(&s, designs, args, io)?;
    let mut inputs = vec![path.to_path_buf()];
    inputs.extend(std::iter::once(design.clone()).chain(extra.iter().cloned()));
    inputs.extend(sibling_inputs);
    if let Some(p) = plot {
        crate::output::check_targets([p], &inputs)?;
    }
    for g in std::iter::once(design).chain(extra.iter().cloned()) {
        controllers.push(Box::new(load_fuzzy(&spec, &g, io)?));
    }
    for f in siblings {
        controllers.push(Box::new(f));
    }
    controllers.push(Box::new(Jacobian::closed(&spec)));
    controllers.push(Box::new(Jacobian::open(&spec)));
    let started = Instant::now();
    let mut rows = Vec::new();
    let n = controllers.len();
    for (k, c) in controllers.iter().enumerate() {
        let o = sim::simulate(&s, c.as_ref())
            .map_err(|e| CliError::Usage(format!("{}: {e}", crate::diag::shown(path))))?;
        let ns = tick_ns(c.as_ref(), &o);
        if started.elapsed().as_secs_f64() > 1.0 {
            let _ = writeln!(io.err, "[{}/{n}] {} done", k + 1, o.controller);
        }
        rows.push((o, ns));
    }
    if let Some(p) = plot {
        let runs: Vec<Outcome> = rows.iter().map(|(o, _)| o.clone()).collect();
        let title = format!("{}: controllers compared", spec.name);
        let ins: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        crate::output::write_file(p, crate::plot::figure(&title, &runs), &ins)?;
    }
    if json {
        let controllers = rows
            .iter()
            .map(|(o, ns)| {
                let mut run = super::json::Run::new(o, rate);
                run.tick_ns = Some(*ns);
                run.imperfections = (!s.imperfections.is_none()).then_some(s.imperfections);
                run.dynamics = (!s.dynamics.is_none()).then_some(s.dynamics);
                run
            })
            .collect();
        let v = super::json::Compared {
            spec: &spec.name,
            controllers,
        };
        io.json(&v)?;
        return Ok(Verdict::Success);
    }
    let dynamics = if s.dynamics.is_none() {
        String::new()
    } else {
        format!(", the arm with {}", s.dynamics.describe())
    };
    let mut text = format!(
        "spec `{}`: {} s with the spec's dJ, {}{dynamics}\n\n",
        spec.name,
        spec.simulation.duration,
        rate.map_or("continuous control".to_string(), |r| format!(
            "control sampled at {r} Hz"
        ))
    );
    // The controller column is as wide as its longest name.
    let w = rows
        .iter()
        .map(|(o, _)| o.controller.len())
        .max()
        .unwrap_or(0)
        .max(10);
    let _ = writeln!(
        text,
        "{:<w$} {:>9} {:>10} {:>8} {:>11} {:>14}",
        "controller", "IAE", "ITAE", "IAV", "final (m)", "tick rate"
    );
    for (o, ns) in &rows {
        let i = &o.indices;
        let flag = match (&o.stopped, o.flags.left_workspace_at) {
            (Some(_), _) => "  (stopped early)",
            (None, Some(_)) => "  (left the workspace)",
            _ => "",
        };
        let _ = writeln!(
            text,
            "{:<w$} {:>9.4} {:>10.4} {:>8.4} {:>11.3e} {:>10.2} MHz{flag}",
            o.controller,
            i.iae,
            i.itae,
            i.iav,
            i.final_error,
            1e3 / ns
        );
    }
    io.print(&text)?;
    Ok(Verdict::Success)
}
