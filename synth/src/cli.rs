//! The `synth` command line.

use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, Subcommand};

use crate::emit;

mod arm;
mod arm_certify;
mod arm_run;
mod json;
mod mode;
mod outcome;
mod simulate;

pub use simulate::outcome_json;

use crate::gains::{self, GainsFile};
use crate::lmi::SolveSettings;
use crate::mat3::{self, Vec3};
use crate::report::CheckReport;
use crate::spec::Spec;
use crate::{exit, synthesis};
pub use outcome::{CliError, Verdict};

const ABOUT: &str =
    "Design fuzzy-model-based kinematic controllers for tendon-driven continuum robots";

const LONG_ABOUT: &str = "\
Design fuzzy-model-based kinematic controllers for tendon-driven continuum robots
(Qi et al., IEEE TIE 63(8), 2016), offline, from a TOML task spec.

Workflow:
  1. Write a task spec (see specs/README.md; specs/paper_line.toml is a complete one).
  2. synth check SPEC    validate it and inspect the fuzzy model: local models
                         B_i = J(eta_i), memberships, fidelity to the Jacobian (eq. 27).
  3. synth solve SPEC    solve the LMIs of Theorem 1 with Clarabel, check the result
                         independently, write the certified gains F_j, G_j to
                         generated/gains/<name>.gains.toml and render the no_std controller
                         generated/src/<name>.rs that firmware includes.
  4. synth certify SPEC --gains FILE
                         decide whether gains designed elsewhere carry the certificate.
  5. synth simulate SPEC run a controller on the nonlinear plant with model error;
     synth compare SPEC  set the design beside the paper's Jacobian baselines.

Exit codes: 0 success, 1 I/O or internal failure (a missing input, a failed write), 2 bad
usage (also a call that would write over its input), 3 invalid spec or gains file (also
work too large for the machine), 4 infeasible LMIs, 5 solver trouble, 6 not certified,
7 simulation stopped early.";

/// The `synth` command line.
#[derive(Debug, Parser)]
#[command(name = "synth", version, about = ABOUT, long_about = LONG_ABOUT)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a task spec and summarise its fuzzy model.
    #[command(long_about = "\
Validate a task spec and summarise its fuzzy model.

Reads SPEC, checks every field (errors name the file, line, column and field), builds the
local models B_i = J(eta_i) at the rules' operating points (eq. 19), lints the
memberships (each rule must weigh most at its own operating point; each variable's terms
must sum to 1), and evaluates the fuzzy model's fidelity beta_mn (eq. 27) on the spec's
workspace grid. Writes nothing.")]
    Check {
        /// The task spec (TOML).
        spec: PathBuf,
        /// Print the summary as JSON (local_models, fidelity_mae, ...).
        #[arg(long)]
        json: bool,
    },
    /// Synthesise certified gains from a task spec (Theorem 1) and write a gains file.
    #[command(long_about = "\
Synthesise certified gains from a task spec and write a gains file.

Builds the LMIs of Theorem 1 (docs/lmi.md) for the spec's local models,
reference model, sigma1, sigma2, eps1 and eps2, solves them with Clarabel, forms
F_j = M_j X^-1 and G_j = N_j X^-1, and checks every Xi_ij + Xi_ji and X again with a dense
eigensolver, independently of Clarabel. Only a certified design is written, to
OUT/<name>.gains.toml (atomically); its file records X, the certificate, the solver's name,
version, settings and status, the spec's design hash (all but [simulation] and
[manipulator.dynamics]) and arcsynth's version. Where A_r = 0
the N_j are dropped (N_j = 0 is optimal there) and every G_j is exactly 0.

Then renders the controller through the templates into CODE/<name>.rs, a self-contained
no_std module with the gains and memberships baked in, and rewrites CODE/lib.rs to
declare every generated module in CODE (CODE is the src/ of a crate such as generated/;
it defaults to the --out folder when --out is given). The files are written as one set:
exclusive temporaries renamed together once all are written, under a lock on the output
folders; no output may be the spec itself. A problem estimated too large for the machine
is refused before it is built (specs/README.md, \"Limits\").

A spec of any arm ([[section]]: several sections, four or more tendons) is solved in the
law's consistent rates and its gains file holds the law in tendon space, checked there as
written and again as the module holds it; its Rust and C modules take every section's end
and give one speed per tendon (docs/synthesis.md, \"Any arm\"; docs/controller.md, \"Any
arm's module\").

Outcomes: certified (exit 0), infeasible (4: says which sigma/eps were used and what to
relax), solver trouble (5), not certified (6), too large or invalid (3).")]
    Solve {
        /// The task spec (TOML).
        spec: PathBuf,
        /// Folder for the gains file `<name>.gains.toml` [default: generated/gains].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder for the generated controller module and lib.rs [default: the --out
        /// folder when --out is given, else generated/src].
        #[arg(long, conflicts_with = "no_code")]
        code: Option<PathBuf>,
        /// Write the gains file only; render no code.
        #[arg(long)]
        no_code: bool,
        /// Also write the C99 module <name>.h and <name>.c to this folder [default, when
        /// the spec sets output.c = true: the --out folder when --out is given, else
        /// generated/c].
        #[arg(long, value_name = "DIR", conflicts_with = "no_code")]
        c: Option<PathBuf>,
        /// Print the outcome as JSON (status, gains, X, margin, solve_time_ms, ...).
        #[arg(long)]
        json: bool,
    },
    /// Decide whether given gains carry Theorem 1's certificate for a spec.
    #[command(long_about = "\
Decide whether given gains F_j, G_j carry Theorem 1's certificate for a spec.

With the gains fixed, M_j = F_j X and N_j = G_j X are linear in X, so the LMIs in X
decide it: arcsynth maximises the margin t in -(Xi_ij + Xi_ji) >= t I over
eps1 I <= X <= x_max I, then checks the best X independently. Certified (exit 0) when
the check passes with t >= eps2; otherwise exit 6, with the best margin found and where it
fails. Also prints each local loop's spectral abscissa max Re eig(B_j F_j).")]
    Certify {
        /// The task spec (TOML).
        spec: PathBuf,
        /// The gains file (the format `synth solve` writes).
        #[arg(long)]
        gains: PathBuf,
        /// Upper bound on X while maximising the margin [default: 1000, or 1000 times
        /// ENVELOPE_SCALE = 100 when the spec sets synthesis.max_initial_error, whose
        /// ellipsoid asks for X >= 100 I].
        #[arg(long, allow_negative_numbers = true)]
        x_max: Option<f64>,
        /// Also check the gains with the manipulator's own J(eta) on an N^3 grid of the
        /// workspace (default: the spec's synthesis.certify_grid, if any).
        #[arg(long, value_name = "N")]
        grid: Option<usize>,
        /// Also prove every claimed condition with the true J(eta) and every model-error
        /// vertex on the whole workspace box, by branch and bound over sub-boxes with
        /// interval enclosures (docs/certification.md, "The prover"): reports the share of
        /// the box's volume proved and any counterexamples; exit 6 unless all of it is.
        #[arg(long)]
        prove: bool,
        /// The prover's box budget (boxes beyond it count as unproved) [default: 200000;
        /// at most 400000].
        #[arg(long, value_name = "N", requires = "prove")]
        prove_boxes: Option<usize>,
        /// Print the outcome as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Simulate one controller on the nonlinear plant with the spec's model error.
    #[command(long_about = "\
Simulate one controller on the nonlinear plant with the spec's model error.

The plant is eta' = (J(u) + dJ(t)) u' with the tendon lengths u integrated (Section IV);
the reference follows the spec's A_r, B_r and r(t). Integration: Bogacki-Shampine 3(2)
with MATLAB ode23's step control, at the spec's rtol and atol. Prints IAE, ITAE, IAV over
[0, duration], the final and largest tracking error, the largest tendon speed and the
shortest tendon length, and flags a tip that leaves the workspace. A run that cannot go on
(a tendon length reaching zero, a singular J) stops with the reason and exit code 7.")]
    Simulate {
        /// The task spec (TOML).
        spec: PathBuf,
        /// The gains file for the fuzzy controller (default generated/gains/<name>.gains.toml).
        #[arg(long)]
        gains: Option<PathBuf>,
        /// Which controller to run.
        #[arg(long, value_enum, default_value = "fuzzy")]
        controller: simulate::Which,
        /// The controller rate and the real loop's imperfections.
        #[command(flatten)]
        run: simulate::LoopArgs,
        /// Print the outcome as JSON (iae, itae, iav, final_error, ...).
        #[arg(long)]
        json: bool,
        /// Write the trajectory (t, eta, eta_r, u, u') to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Draw the run (xy and xz paths, error, tendon speeds) to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Render docs/reproduction.md: the paper's tables beside arcsynth's simulations.
    #[command(long_about = "\
Render docs/reproduction.md: the paper's Tables I and II beside what arcsynth's simulator
gives for every controller (its own designs, the paper's printed gains, the Jacobian
baselines), from the shipped specs and gains files. Run from the repository root;
scripts/regenerate runs it.")]
    Reproduce {
        /// Where to write it.
        #[arg(long, default_value = "docs/reproduction.md")]
        out: PathBuf,
    },
    /// Compare the designed controller with the paper's baselines on the plant.
    #[command(long_about = "\
Compare the designed controller with the paper's baselines on the plant.

Runs the fuzzy controller of generated/gains/<name>.gains.toml, every extra gains file given
with --gains, and the closed- and open-loop Jacobian controllers, each with the spec's
model error, and prints a table in the layout of the paper's Tables I and II: IAE, ITAE,
IAV, the final error, and the host's rate of each controller's tick.")]
    Compare {
        /// The task spec (TOML).
        spec: PathBuf,
        /// The designed gains file (default generated/gains/<name>.gains.toml).
        #[arg(long)]
        design: Option<PathBuf>,
        /// More gains files to compare (repeatable).
        #[arg(long)]
        gains: Vec<PathBuf>,
        /// Also run another spec's design whose simulation is the same (plant, reference,
        /// model error, imperfections: checked), such as the task's PI design beside its P
        /// design (repeatable).
        #[arg(long, value_name = "SPEC")]
        with: Vec<PathBuf>,
        /// The gains file of the n-th --with spec (default generated/gains/<name>.gains.toml).
        #[arg(long, value_name = "GAINS")]
        with_gains: Vec<PathBuf>,
        /// The rate and the imperfections, the same for every controller.
        #[command(flatten)]
        run: simulate::LoopArgs,
        /// Print the results as JSON.
        #[arg(long)]
        json: bool,
        /// Draw every run, each controller in its own colour, to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

/// Runs `synth` with `args` (the first is the program name), writing to `out` and `err`;
/// returns the exit code.
pub fn run<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() {
                exit::USAGE
            } else {
                exit::OK
            };
            let text = e.render().to_string();
            let _ = if e.use_stderr() {
                write!(err, "{text}")
            } else {
                write!(out, "{text}")
            };
            return code;
        }
    };
    let mut io = Io { out, err };
    let result = match cli.command {
        Command::Check { spec, json } => check(&spec, json, &mut io),
        Command::Solve {
            spec,
            out,
            code,
            no_code,
            c,
            json,
        } => {
            let dirs = SolveDirs::new(out, code, c, no_code);
            solve(&spec, &dirs, json, &mut io)
        }
        Command::Certify {
            spec,
            gains,
            x_max,
            grid,
            prove,
            prove_boxes,
            json,
        } => {
            let proof = prove.then(|| prove_boxes.unwrap_or(crate::budget::DEFAULT_PROOF_BOXES));
            certify(
                &spec,
                &gains,
                CertifyArgs {
                    x_max,
                    grid,
                    proof,
                    boxes_given: prove_boxes.is_some(),
                },
                json,
                &mut io,
            )
        }
        Command::Simulate {
            spec,
            gains,
            controller,
            run,
            json,
            csv,
            plot,
        } => simulate::simulate(
            &spec,
            gains.as_deref(),
            controller,
            &run,
            json,
            (csv.as_deref(), plot.as_deref()),
            &mut io,
        ),
        Command::Compare {
            spec,
            design,
            gains,
            with,
            with_gains,
            run,
            json,
            plot,
        } => simulate::compare(
            &spec,
            &simulate::Designs {
                design: design.as_deref(),
                extra: &gains,
                with: &with,
                with_gains: &with_gains,
            },
            &run,
            json,
            plot.as_deref(),
            &mut io,
        ),
        Command::Reproduce { out } => reproduce(&out, &mut io),
    };
    match result {
        Ok(verdict) => verdict.exit_code(),
        Err(e) => {
            e.report(io.err);
            e.exit_code()
        }
    }
}

/// `synth reproduce`: renders the reproduction page from the repository in the current
/// folder, refusing to write over any file it reads.
fn reproduce(out: &Path, io: &mut Io<'_>) -> Result<Verdict, CliError> {
    let root = Path::new(".");
    if !root.join("specs/paper_line.toml").is_file() {
        return Err(CliError::Failure(
            "synth reproduce renders docs/reproduction.md from a checkout of arcsynth (its specs/, specs/gains/ and generated/gains/): run it from the repository root; there is no specs/paper_line.toml here".into(),
        ));
    }
    let text = crate::reproduction::render(root)
        .map_err(|e| CliError::Failure(e.trim_start_matches("error: ").trim_end().to_string()))?;
    let inputs: Vec<PathBuf> = ["specs", "specs/gains", "generated/gains"]
        .iter()
        .filter_map(|d| std::fs::read_dir(root.join(d)).ok())
        .flat_map(|entries| entries.flatten().map(|e| e.path()))
        .collect();
    let ins: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    crate::output::write_file(out, text, &ins)?;
    io.print(&format!("wrote {}\n", crate::diag::shown(out)))?;
    Ok(Verdict::Success)
}

struct Io<'a> {
    out: &'a mut dyn Write,
    err: &'a mut dyn Write,
}

impl Io<'_> {
    /// Prints `text` to stdout.
    fn print(&mut self, text: &str) -> Result<(), CliError> {
        self.out
            .write_all(text.as_bytes())
            .map_err(|e| CliError::Failure(format!("cannot write the output: {e}")))
    }

    /// Prints `value` as pretty JSON to stdout.
    fn json(&mut self, value: &impl serde::Serialize) -> Result<(), CliError> {
        let s = serde_json::to_string_pretty(value)
            .map_err(|e| CliError::Failure(format!("cannot encode JSON: {e}")))?;
        self.print(&(s + "\n"))
    }
}

fn check(path: &Path, json: bool, io: &mut Io<'_>) -> Result<Verdict, CliError> {
    let source = crate::diag::read_input(path, "spec");
    if let Ok(text) = &source
        && crate::spec::arm::has_sections(text)
    {
        return check_arm(path, text.clone(), json, io);
    }
    let spec = match source.and_then(|text| Spec::parse(path, text)) {
        Ok(s) => s,
        Err(e) => {
            // With --json the errors are also the output, for tools that read stdout.
            if json {
                io.json(&e.to_json())?;
            }
            return Err(CliError::Input(e));
        }
    };
    if let Err(e) = check_outputs(path, &spec, spec.output.c) {
        if let (true, CliError::Input(input)) = (json, &e) {
            io.json(&input.to_json())?;
        }
        return Err(e);
    }
    let report = CheckReport::new(&spec);
    let text = report.to_text();
    check_output(&report, text, "", synthesis::solve_plan(&spec), json, io)
}

/// What `synth check` prints: the report (as JSON, or its `text`), and the LMI problem a
/// solve would build with its estimate (`plan`), followed by `note`.
fn check_output(
    report: &impl serde::Serialize,
    text: String,
    note: &str,
    (size, solves, estimate): (crate::lmi::SdpSize, usize, crate::budget::SolveEstimate),
    json: bool,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let refused = crate::budget::check_planned(&size, solves, estimate).err();
    if json {
        let v = json::Check {
            report,
            lmi: json::Lmi::new(&size, solves, &estimate, refused),
        };
        io.json(&v)?;
    } else {
        io.print(&(text + &lmi_text(&size, &estimate, refused.is_some()) + note))?;
    }
    Ok(Verdict::Success)
}

/// The line of `synth check` on the LMI problem a solve would build.
fn lmi_text(
    size: &crate::lmi::SdpSize,
    estimate: &crate::budget::SolveEstimate,
    refused: bool,
) -> String {
    format!(
        "LMI problem of synth solve: {} variables, {} PSD cones, {} rows, at most {} nonzeros; estimated {:.3} s and {:.3} GB{}\n",
        size.variables,
        size.cones,
        size.rows,
        size.nonzeros,
        estimate.seconds,
        estimate.bytes / 1e9,
        if refused {
            " (too large: synth solve refuses it)"
        } else {
            ""
        }
    )
}

/// `synth check` of an arm given by `[[section]]`: the arm, its fuzzy model and fidelity,
/// and the LMI problem a solve of it would build, with its estimate.
fn check_arm(
    path: &Path,
    source: String,
    json: bool,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let spec = match crate::spec::ArmSpec::parse(path, source) {
        Ok(s) => s,
        Err(e) => {
            if json {
                io.json(&e.to_json())?;
            }
            return Err(CliError::Input(e));
        }
    };
    let report = crate::report::arm::ArmCheckReport::new(&spec);
    let note = "  (the estimate is the model fitted on one section of three tendons; docs/performance.md has measured solves of arms)\n";
    let text = report.to_text();
    check_output(
        &report,
        text,
        note,
        synthesis::arm_solve_plan(&spec),
        json,
        io,
    )
}

fn solve(path: &Path, dirs: &SolveDirs, json: bool, io: &mut Io<'_>) -> Result<Verdict, CliError> {
    let source = crate::diag::read_input(path, "spec")?;
    if crate::spec::arm::has_sections(&source) {
        return arm::solve(path, &source, dirs, json, io);
    }
    let spec = Spec::parse(path, source)?;
    let out_dir = dirs.out.as_path();
    let (code_dir, c_dir) = (dirs.code.as_deref(), dirs.c_for(spec.output.c));
    let c_dir = c_dir.as_deref();
    check_outputs(path, &spec, c_dir.is_some())?;
    check_solve_targets(path, &spec, out_dir, code_dir, c_dir)?;
    let Solved {
        design,
        file,
        proof,
        elapsed_ms,
    } = match solve_spec(&spec, path) {
        Ok(s) => s,
        Err((error, elapsed_ms)) => {
            if let (true, CliError::Synthesis { error, .. }) = (json, &error) {
                let v = json::Unsolved {
                    status: error.status(),
                    message: error.to_string(),
                    solve_time_ms: elapsed_ms,
                };
                io.json(&v)?;
            }
            return Err(error);
        }
    };
    let grid = file
        .certificate
        .as_ref()
        .and_then(|c| c.true_jacobian.clone());
    let validation = file.certificate.as_ref().and_then(|c| c.validation.clone());
    let target = out_dir.join(GainsFile::file_name(&spec.name));
    let module = code_dir.map(|d| d.join(format!("{}.rs", spec.name)));
    let c_files = c_dir.map(|d| c_files(d, &spec.name));
    write_design(path, &spec, &file, &target, code_dir, c_dir)?;
    let n = mode_grid(spec.synthesis.certify_grid);
    let frozen = crate::synthesis::mode_check(&spec, &design.gains(), n);
    if json {
        let shown = |p: &Path| p.to_string_lossy().into_owned();
        let written = json::Written {
            gains_file: shown(&target),
            module: module.as_deref().map(shown),
            c_module: c_files.as_ref().map(|[h, c]| [shown(h), shown(c)]),
            true_jacobian: grid.as_ref(),
            validation: validation.as_ref(),
            proof: proof.as_ref().map(|(proof, time)| json::ProofJson {
                proof,
                time_ms: time.as_secs_f64() * 1e3,
            }),
            mode_certificate: file.certificate.as_ref().and_then(|c| c.mode.as_ref()),
            frozen_mode: frozen,
        };
        let v = json::Solved::new(&spec.name, &design, &file.rule, elapsed_ms, written);
        io.json(&v)?;
        return Ok(Verdict::Success);
    }
    let written: Vec<String> = std::iter::once(target)
        .chain(module)
        .chain(c_files.into_iter().flatten())
        .map(|p| crate::diag::shown(&p).clone())
        .collect();
    let invariance = file
        .certificate
        .as_ref()
        .and_then(|c| c.envelope_invariance.as_deref());
    let text = solved_text(&spec, &design, &written.join(", "), elapsed_ms)
        + &optimum_text(&spec, &design, invariance);
    let text = match &grid {
        Some(r) => text + &grid_text(r, ""),
        None => text,
    };
    let text = match &validation {
        Some(r) => text + &grid_text(r, "validation, "),
        None => text,
    };
    let text = match &frozen {
        Some(r) => text + &mode_text(r),
        None => text,
    };
    let text = match &proof {
        Some((p, time)) => text + &proof_text(p, *time),
        None => text,
    };
    let text = match file.certificate.as_ref().and_then(|c| c.mode.as_ref()) {
        Some(m) => text + &mode::text(m, None),
        None => text,
    };
    let text = match file.certificate.as_ref().and_then(|c| c.rendered.as_ref()) {
        Some(r) => text + &format!("  {}\n", r.sentence()),
        None => text,
    };
    io.print(&text)?;
    Ok(Verdict::Success)
}

/// What `synth solve` computes before it writes anything: the certified design, its gains
/// file (with the proof, the rendered check and the mode certificate) and how long the
/// synthesis took. The Python package's `Spec.solve` calls this too.
pub struct Solved {
    /// The design.
    pub design: synthesis::Design,
    /// Its gains file, as `synth solve` writes it.
    pub file: GainsFile,
    /// The proof on the whole workspace and its time, where the spec asks for one.
    pub proof: Option<(crate::prove::Proof, std::time::Duration)>,
    /// The synthesis and proof time (ms).
    pub elapsed_ms: f64,
}

/// `synth solve`'s work for the arm `spec` (read from `path`), without writing: the design,
/// its check in tendon space as the gains file holds it, and the file's text (what
/// `synth solve` writes to `<out>/<name>.gains.toml`).
pub fn solve_arm_spec(
    spec: &crate::spec::ArmSpec,
    path: &Path,
) -> Result<(crate::gains::arm::ArmGainsFile, String), CliError> {
    arm::design_file(spec, path)
}

/// `synth solve`'s work for `spec` (read from `path`), without writing: the work bound,
/// the synthesis (with counterexample-guided rounds for `robust = "proved"`), the proof,
/// and the checks of the gains as the module holds them. On failure, the error and the
/// time spent (ms).
pub fn solve_spec(spec: &Spec, path: &Path) -> Result<Solved, (CliError, f64)> {
    solve_spec_observed(spec, path, &mut |_| {})
}

/// [`solve_spec`], calling `observe` after each round of a `robust = "proved"` solve (its
/// proof's coverage; other solves have no rounds).
pub fn solve_spec_observed(
    spec: &Spec,
    path: &Path,
    observe: &mut dyn FnMut(&crate::refine::Round),
) -> Result<Solved, (CliError, f64)> {
    let (size, solves, estimate) = synthesis::solve_plan(spec);
    crate::budget::check_planned(&size, solves, estimate).map_err(|e| {
        let shown = crate::diag::shown(path);
        (CliError::TooLarge(format!("{shown}: {e}")), 0.0)
    })?;
    let started = Instant::now();
    let settings = SolveSettings::default();
    let outcome = if spec.synthesis.refine {
        refine_design(
            (spec, &spec.name, spec.synthesis.prove),
            path,
            &settings,
            observe,
        )
    } else {
        let problem = synthesis::problem_of(spec);
        let points: Vec<Vec3> = spec.model.local.iter().map(|m| m.point).collect();
        synthesis::synthesize(&problem, &points, &settings)
            .map_err(|error| CliError::Synthesis {
                context: format!("spec `{}` ({})", spec.name, crate::diag::shown(path)),
                error,
            })
            .and_then(|d| Ok((prove_design(spec, path, &d)?, d)))
            .map(|(p, d)| (d, p))
    };
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    let (design, proof) = outcome.map_err(|e| (e, elapsed_ms))?;
    let mut file = GainsFile::from_design(spec, &path.to_string_lossy(), &design);
    if let (Some(c), Some((p, _))) = (file.certificate.as_mut(), &proof) {
        c.attach_proof(p.clone());
    }
    let checked = rendered_certified(spec, path, &file)
        .and_then(|()| fixed_accurate(spec, path, &file))
        .and_then(|()| mode::certified(spec, path, &mut file));
    checked.map_err(|e| (e, elapsed_ms))?;
    Ok(Solved {
        design,
        file,
        proof,
        elapsed_ms,
    })
}

/// Writes a solved design as `synth solve` does: the gains file to `out_dir`, the module
/// and `lib.rs` to `code_dir`, the C module to `c_dir`, as one set, refusing to write over
/// `path` (the spec) or to write one file twice.
pub fn write_solved(
    path: &Path,
    spec: &Spec,
    file: &GainsFile,
    (out_dir, code_dir, c_dir): (&Path, Option<&Path>, Option<&Path>),
) -> Result<(), CliError> {
    check_outputs(path, spec, c_dir.is_some())?;
    check_solve_targets(path, spec, out_dir, code_dir, c_dir)?;
    let target = out_dir.join(GainsFile::file_name(&spec.name));
    write_design(path, spec, file, &target, code_dir, c_dir)
}

/// A design is written only if its gains, as the spec's module holds them (rounded to its
/// precision), pass the independent check too (`[certificate.rendered]`); otherwise exit 6
/// and nothing is written.
fn rendered_certified(spec: &Spec, path: &Path, file: &GainsFile) -> Result<(), CliError> {
    let rendered = file.certificate.as_ref().and_then(|c| c.rendered.as_ref());
    match rendered {
        Some(r) if r.certified => Ok(()),
        Some(r) => Err(CliError::NotCertified(format!(
            "spec `{}` ({}): certified, but not for the gains as the {} module holds them (worst margin {:.3e} at {}), so nothing was written: the design sits too close to its margins for that precision; choose another objective (feasibility lands inside the feasible set), larger margins, or output.float = \"f64\"",
            spec.name,
            crate::diag::shown(path),
            r.precision,
            r.margin,
            r.worst
        ))),
        None => Err(CliError::NotCertified(format!(
            "spec `{}` ({}): certified, but the gains as the {} module would hold them could not be checked, so nothing was written",
            spec.name,
            crate::diag::shown(path),
            spec.output.float.name()
        ))),
    }
}

/// An integer-only module is written only if its `ERROR_BOUND` is within the spec's
/// accuracy (`output.max_relative_error` of the largest command sampled over the
/// workspace); otherwise exit 3, pointing at the field, and nothing is written.
fn fixed_accurate(spec: &Spec, path: &Path, file: &GainsFile) -> Result<(), CliError> {
    if spec.output.float != crate::spec::FloatType::Fixed {
        return Ok(());
    }
    let d = emit::fixed_design(spec, &file.f(), &file.g())
        .map_err(|e| CliError::Failure(format!("{}: {e}", crate::diag::shown(path))))?;
    let allowed = spec.output.max_relative_error();
    let ratio = d.error_bound / d.largest_command;
    if ratio <= allowed {
        return Ok(());
    }
    let field = if spec.output.max_relative_error.is_some() {
        "output.max_relative_error"
    } else {
        "output.float"
    };
    Err(CliError::Input(crate::diag::InputError::at_fields(
        path,
        &spec.source,
        vec![(
            field.into(),
            format!(
                "expected an integer controller within {} % of its largest command, found ERROR_BOUND = {:.3e} m/s, {:.3} % of {:.4} m/s (the design is certified, but nothing was written): widen the narrowest sigmoid (fuzzy.*.widths), set output.max_relative_error, or choose float = \"f32\"",
                100.0 * allowed,
                d.error_bound,
                100.0 * ratio,
                d.largest_command
            ),
        )],
    )))
}

/// The first lines of `synth solve`'s report: the certificate, the solver, what was written.
fn solved_text(spec: &Spec, design: &synthesis::Design, written: &str, elapsed_ms: f64) -> String {
    let c = &design.certificate;
    let reduced = if design.reduced {
        "; A_r = 0, so N_j was dropped and every G_j is exactly 0"
    } else {
        ""
    };
    let dynamics = match (spec.dynamics.is_none(), &spec.synthesis.mode) {
        (true, _) => String::new(),
        (false, Some(m)) => format!(
            "  NOTE: the arm's dynamics ([manipulator.dynamics]: {}) are simulated; the certificate covers a bending mode in {} (below), not an actuator lag\n",
            spec.dynamics.describe(),
            m.range.describe()
        ),
        (false, None) => format!(
            "  NOTE: the arm's dynamics ([manipulator.dynamics]: {}) are simulated, not certified: this certificate is for the kinematic plant (docs/dynamics.md, eq. D3 bounds how fast a loop may be; [synthesis.mode] certifies a range)\n",
            spec.dynamics.describe()
        ),
    };
    format!(
        "spec `{}`: certified ({} rule{}{reduced})\n{dynamics}  margin {:.4e} at {}; lambda_min(X) = {:.4e}, largest lambda_max(Xi_ij + Xi_ji) = {:.4e}\n  Clarabel {}: {} after {} iterations ({} variables, {} PSD cones), {:.1} ms in all\n  wrote {written}\n",
        spec.name,
        design.points.len(),
        if design.points.len() == 1 { "" } else { "s" },
        c.margin,
        c.worst,
        c.lambda_min_x,
        c.lambda_max_xi,
        gains::CLARABEL_VERSION,
        design.solver.status,
        design.solver.iterations,
        design.solver.variables,
        design.solver.cones,
        elapsed_ms,
    )
}

/// `synth solve`'s output folders: `--out` (default `generated/gains`); unless `--no-code`,
/// `--code`, which defaults to the `--out` folder when that is given (so that a solve into
/// another folder never touches `generated/`), else to `generated/src`; and the C module's,
/// `--c`, or with `output.c = true` the `--out` folder or `generated/c` by the same rule.
#[derive(Debug, Clone)]
struct SolveDirs {
    out: PathBuf,
    code: Option<PathBuf>,
    c: Option<PathBuf>,
    out_given: bool,
    no_code: bool,
}

impl SolveDirs {
    fn new(out: Option<PathBuf>, code: Option<PathBuf>, c: Option<PathBuf>, no_code: bool) -> Self {
        let code = match (&out, code) {
            _ if no_code => None,
            (_, Some(c)) => Some(c),
            (Some(o), None) => Some(o.clone()),
            (None, None) => Some(PathBuf::from("generated/src")),
        };
        SolveDirs {
            out_given: out.is_some(),
            out: out.unwrap_or_else(|| PathBuf::from("generated/gains")),
            code,
            c,
            no_code,
        }
    }

    /// The C module's folder for a spec whose `output.c` is `wants_c`, if any.
    fn c_for(&self, wants_c: bool) -> Option<PathBuf> {
        match &self.c {
            Some(c) => Some(c.clone()),
            None if self.no_code || !wants_c => None,
            None if self.out_given => Some(self.out.clone()),
            None => Some(PathBuf::from("generated/c")),
        }
    }
}

/// Whether the spec's outputs can be rendered, before any solve (exit 3, pointing at the
/// field): for `output.float = "fixed"`, memberships the integer controller can evaluate (a
/// sigmoid too narrow or too wide for its units is refused; gains too large are refused
/// after the solve); for a C module, a name C does not reserve.
fn check_outputs(path: &Path, spec: &Spec, c: bool) -> Result<(), CliError> {
    let at = |field: &str, message: String| {
        CliError::Input(crate::diag::InputError::at_fields(
            path,
            &spec.source,
            vec![(field.into(), message)],
        ))
    };
    if c && spec.name.starts_with('_') {
        return Err(at(
            "name",
            format!(
                "expected a name for a C module, found `{}`: C reserves names beginning with `_`",
                spec.name
            ),
        ));
    }
    if spec.output.float != crate::spec::FloatType::Fixed {
        return Ok(());
    }
    let zero = vec![mat3::ZERO; spec.model.local.len()];
    emit::fixed_design(spec, &zero, &zero)
        .map(|_| ())
        .map_err(|e| {
            at(
                "output.float",
                format!("expected memberships an integer-only controller can evaluate: {e}"),
            )
        })
}

/// `<dir>/<name>.h` and `<dir>/<name>.c`.
pub(super) fn c_files(dir: &Path, name: &str) -> [PathBuf; 2] {
    [dir.join(format!("{name}.h")), dir.join(format!("{name}.c"))]
}

/// `robust = "proved"`: the counterexample-guided rounds of `synth::refine`, the design
/// with its proof, or an error (exit 6, nothing written) saying which limit stopped them.
/// A proof and the time it took.
pub(super) type TimedProof = (crate::prove::Proof, std::time::Duration);

/// A design of `S` and its proof, if any.
pub(super) type ProvedDesign<S> = (
    synthesis::Design<<S as crate::refine::Rounds>::Gains, <S as crate::refine::Rounds>::Point>,
    Option<TimedProof>,
);

/// `spec` is the spec named `name`, its `synthesis.prove` the box budget `prove`.
pub(super) fn refine_design<S: crate::refine::Rounds>(
    (spec, name, prove): (&S, &str, Option<usize>),
    path: &Path,
    settings: &SolveSettings,
    observe: &mut dyn FnMut(&crate::refine::Round),
) -> Result<ProvedDesign<S>, CliError> {
    let started = Instant::now();
    let proof_settings = crate::prove::ProofSettings {
        max_boxes: prove.unwrap_or(crate::budget::DEFAULT_PROOF_BOXES),
        ..crate::prove::ProofSettings::default()
    };
    let context = format!("spec `{name}` ({})", crate::diag::shown(path));
    match crate::refine::synthesize_proved_observed(spec, settings, &proof_settings, observe) {
        Ok((mut design, proof, refinement)) => {
            design.optimum.refinement = Some(refinement);
            Ok((design, Some(proof)))
        }
        Err(crate::refine::RefineError::Synthesis(error)) => {
            Err(CliError::Synthesis { context, error })
        }
        Err(crate::refine::RefineError::Prover(e)) => {
            Err(CliError::NotCertified(format!("{context}: {e}")))
        }
        Err(crate::refine::RefineError::NotProved {
            refinement,
            proof,
            why,
        }) => Err(CliError::NotCertified(format!(
            "{context}: not proved on the whole workspace after {} round{} in {:.1} s ({} counterexample point{} added; stopped by {why}), so nothing was written; the last proof:\n{}",
            refinement.rounds,
            if refinement.rounds == 1 { "" } else { "s" },
            started.elapsed().as_secs_f64(),
            refinement.points_added,
            if refinement.points_added == 1 {
                ""
            } else {
                "s"
            },
            proof_text(&proof.0, proof.1).trim_end()
        ))),
    }
}

/// With `synthesis.prove = true`: the design proved on the whole workspace, or an error
/// (exit 6, nothing written) when the proof does not cover all of it.
fn prove_design(
    spec: &Spec,
    path: &Path,
    design: &synthesis::Design,
) -> Result<Option<(crate::prove::Proof, std::time::Duration)>, CliError> {
    let Some(max_boxes) = spec.synthesis.prove else {
        return Ok(None);
    };
    let problem = synthesis::judged_problem(spec, Some(design.certificate.decay_rate));
    let (p, time) = run_proof(
        spec,
        &problem,
        &design.x,
        (&design.f, &design.k, &design.g),
        max_boxes,
        path,
    )?;
    if let Some(why) = short_of(&p, spec.synthesis.prove_at_least) {
        return Err(CliError::NotCertified(format!(
            "spec `{}` ({}): certified, but {why}, so nothing was written:\n{}",
            spec.name,
            crate::diag::shown(path),
            proof_text(&p, time).trim_end()
        )));
    }
    Ok(Some((p, time)))
}

/// Why the proof `p` falls short of the share `at_least` of the workspace that `prove =
/// true` asks (`synthesis.prove_at_least`), or `None`.
pub(super) fn short_of(p: &crate::prove::Proof, at_least: f64) -> Option<String> {
    if p.proved_fraction >= at_least {
        None
    } else if at_least >= 1.0 {
        Some("not proved on the whole workspace (synthesis.prove = true)".into())
    } else {
        Some(format!(
            "proved on {:.4} of the workspace, less than synthesis.prove_at_least = {at_least}",
            p.proved_fraction
        ))
    }
}

/// Fails early (before any solve) on a `synth solve` whose outputs would replace its spec
/// or each other.
fn check_solve_targets(
    path: &Path,
    spec: &Spec,
    out_dir: &Path,
    code_dir: Option<&Path>,
    c_dir: Option<&Path>,
) -> Result<(), crate::output::WriteError> {
    let targets = solve_targets(&spec.name, out_dir, code_dir, c_dir);
    crate::output::check_targets(targets.iter().map(PathBuf::as_path), &[path.to_path_buf()])
}

/// Every file `synth solve` of the design `name` writes: the gains file in `out_dir` first,
/// then the module and `lib.rs` in `code_dir`, then the C module in `c_dir`.
fn solve_targets(
    name: &str,
    out_dir: &Path,
    code_dir: Option<&Path>,
    c_dir: Option<&Path>,
) -> Vec<PathBuf> {
    let mut targets = vec![out_dir.join(GainsFile::file_name(name))];
    if let Some(d) = code_dir {
        targets.push(d.join(format!("{name}.rs")));
        targets.push(d.join("lib.rs"));
    }
    if let Some(d) = c_dir {
        targets.extend(c_files(d, name));
    }
    targets
}

/// Writes a certified design's files as one set: the gains file, and with `code_dir` the
/// module and the crate root, rendered under the output folders' locks (so that a
/// concurrent solve into the same folder cannot drop a module from `lib.rs`).
fn write_design(
    path: &Path,
    spec: &Spec,
    file: &GainsFile,
    target: &Path,
    code_dir: Option<&Path>,
    c_dir: Option<&Path>,
) -> Result<(), CliError> {
    let command = format!("synth solve {}", path.to_string_lossy());
    let text = file.to_toml(&command).map_err(CliError::Failure)?;
    let dirs = std::iter::once(crate::output::parent_dir(target))
        .chain(code_dir)
        .chain(c_dir);
    let _locks = crate::output::DirLock::acquire_all(dirs)?;
    let mut set = crate::output::OutputSet::new();
    set.protect(path).add(target, text);
    let c = emit::controller(
        spec,
        &path.to_string_lossy(),
        file,
        &target.to_string_lossy(),
        &command,
    );
    if let Some(dir) = code_dir {
        let r = emit::render(&c, dir).map_err(CliError::Failure)?;
        set.add(&dir.join(format!("{}.rs", spec.name)), r.module)
            .add(&dir.join("lib.rs"), r.lib);
    }
    if let Some(dir) = c_dir {
        let m = codegen::render_c(&c).map_err(|e| CliError::Failure(e.to_string()))?;
        let [h, src] = c_files(dir, &spec.name);
        set.add(&h, m.header).add(&src, m.source);
    }
    Ok(set.commit()?)
}

/// The objective's line of `synth solve`'s report, and the tendon bound when there is one.
fn optimum_text(spec: &Spec, design: &synthesis::Design, invariance: Option<&str>) -> String {
    let o = &design.optimum;
    let mut out = String::new();
    match o.objective {
        crate::lmi::Objective::MaxDecay => {
            let upper = o
                .decay_rate_upper
                .map_or("none failed".into(), |h| format!("none above {h:.6}"));
            out += &format!(
                "  objective max-decay: decay rate {:.6} 1/s ({upper}; relative tolerance {}, {} solves)\n",
                o.decay_rate,
                o.relative_tolerance.unwrap_or(f64::NAN),
                o.solves
            );
        }
        crate::lmi::Objective::MinGain => {
            out += &format!(
                "  objective min-gain: gamma = {:.6} m/s, the largest tendon-speed vector any rule asks for on E; decay rate {} 1/s\n",
                o.gain_bound.unwrap_or(f64::NAN),
                o.decay_rate
            );
        }
        _ if o.decay_rate > 0.0 => {
            out += &format!("  decay rate {} 1/s\n", o.decay_rate);
        }
        _ => {}
    }
    if let (Some(b), Some(r0)) = (
        design.certificate.tendon_bound.as_deref(),
        spec.synthesis.max_initial_error,
    ) {
        let limit = spec.synthesis.max_tendon_speed.map_or(String::new(), |mu| {
            format!(" (limit [{}, {}, {}])", mu[0], mu[1], mu[2])
        });
        let invariance = if design.certificate.envelope_invariant == Some(false) {
            " (A_r != 0: that the error stays in E is assumed, not proved; eta_r in the workspace)"
        } else if !design.l.is_empty() && invariance == Some("proved") {
            " (with the feedforward E's invariance is eq. FF4, proved on the whole workspace with the rest)"
        } else if !design.l.is_empty() {
            " (with the feedforward E's invariance is eq. FF4, checked on the fuzzy model and at the robust points)"
        } else {
            ""
        };
        out += &format!(
            "  tendon speeds within [{:.4}, {:.4}, {:.4}] m/s{limit} for every error in E, which holds every initial error up to {r0} m{invariance}\n",
            b[0], b[1], b[2]
        );
    }
    if let Some(r) = &o.refinement {
        out += &format!(
            "  robust = \"proved\": {} round{} of solve and prove, {} counterexample point{} added to the synthesis{}\n",
            r.rounds,
            if r.rounds == 1 { "" } else { "s" },
            r.points_added,
            if r.points_added == 1 { "" } else { "s" },
            backoffs(r, o.decay_rate)
        );
    }
    out
}

/// What a refined design was solved for beyond its claims: "; solved for a decay rate 1.1
/// times the claimed 0.1 1/s and a sample period 1.1 times the claimed", or nothing.
fn backoffs(r: &crate::refine::Refinement, decay: f64) -> String {
    let mut parts = Vec::new();
    if r.decay_backoff > 0.0 {
        parts.push(format!(
            "a decay rate {} times the claimed {decay} 1/s",
            1.0 + r.decay_backoff
        ));
    }
    if r.sample_backoff > 0.0 {
        parts.push(format!(
            "a sample period {} times the claimed",
            1.0 + r.sample_backoff
        ));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!("; solved for {}", parts.join(" and "))
    }
}

/// `synth certify`'s options.
#[derive(Debug, Clone, Copy)]
struct CertifyArgs {
    x_max: Option<f64>,
    grid: Option<usize>,
    /// With `--prove`: the box budget.
    proof: Option<usize>,
    /// Whether `--prove-boxes` gave it (an arm's file is otherwise proved with its spec's
    /// budget).
    boxes_given: bool,
}

/// `--x-max`, or its default for `spec` (scaled by the envelope's scale with a tendon-speed
/// envelope): a finite number above `eps1`.
fn certify_x_max(spec: &Spec, x_max: Option<f64>) -> Result<f64, CliError> {
    let x_max = x_max.unwrap_or(if spec.synthesis.max_initial_error.is_some() {
        crate::synthesis::DEFAULT_X_MAX * crate::lmi::ENVELOPE_SCALE
    } else {
        crate::synthesis::DEFAULT_X_MAX
    });
    if !(x_max.is_finite() && x_max > spec.synthesis.eps1) {
        return Err(CliError::Usage(format!(
            "--x-max must be a finite number above eps1 = {}, found {}",
            spec.synthesis.eps1,
            crate::diag::Num(x_max)
        )));
    }
    Ok(x_max)
}

fn certify(
    path: &Path,
    gains_path: &Path,
    args: CertifyArgs,
    json: bool,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    if let Some(n) = args
        .proof
        .filter(|n| !(1..=crate::budget::MAX_PROOF_BOXES).contains(n))
    {
        return Err(CliError::Usage(format!(
            "--prove-boxes: expected 1 to {} boxes, found {n}",
            crate::budget::MAX_PROOF_BOXES
        )));
    }
    let source = crate::diag::read_input(path, "spec")?;
    if crate::spec::arm::has_sections(&source) {
        return arm_certify::certify((path, source), gains_path, args, json, io);
    }
    let CertifyArgs {
        x_max, grid, proof, ..
    } = args;
    let spec = Spec::parse(path, source)?;
    let x_max = certify_x_max(&spec, x_max)?;
    let file = GainsFile::load_for(gains_path, &spec)?;
    // Every level from the spec (a max-decay design's claimed rate is checked, not trusted).
    let problem = file.judged_problem(&spec);
    let grid_n = grid.or(spec.synthesis.certify_grid);
    check_grid_arg(&spec, grid_n).map_err(CliError::Usage)?;
    crate::budget::check_solve(&synthesis::dims_of_spec(&spec).size(), 1)
        .map_err(|e| CliError::TooLarge(format!("{}: {e}", crate::diag::shown(path))))?;
    let (f, k, g) = (file.f(), file.k(), file.g());
    // One witness X behind every claim (the file's, when it carries the certificate).
    let file_x = file.certificate.as_ref().map(|c| c.x.clone());
    let judged = synthesis::judge(
        &problem,
        (&f, &k, &g),
        file_x.as_ref(),
        x_max,
        &SolveSettings::default(),
    );
    let j = match judged {
        Ok(j) => j,
        // No X in the file and none found: not certified (exit 6), with the search's reason.
        Err(error) => {
            return Err(CliError::NotCertified(format!(
                "gains {} are NOT certified for spec `{}`: the file records no X and certify's search over eps1 I <= X <= {x_max} I found none ({})",
                crate::diag::shown(gains_path),
                spec.name,
                error.for_given_gains()
            )));
        }
    };
    let gains = crate::verify::Loop::new(&j.x, &f, &k, &g);
    let loops = crate::verify::local_loop_abscissa(&problem, &gains);
    let c = &j.certificate;
    let grid = grid_n.map(|n| crate::synthesis::true_jacobian(&spec, &problem, &gains, n));
    let mode_n = mode_grid(grid_n.or(spec.synthesis.certify_grid));
    let mode = crate::synthesis::mode_check(&spec, &gains, mode_n);
    // The proof with the same witness: where the verdict fails, its counterexamples say
    // where the conditions fail on the workspace.
    let proved = match proof {
        Some(boxes) => Some(run_proof(
            &spec,
            &problem,
            &j.x,
            (&f, &k, &g),
            boxes,
            gains_path,
        )?),
        None => None,
    };
    // The gains as the spec's module would hold them (rounded to f32 or to integers).
    let rendered = crate::gains::RenderedCheck::of(&spec, &problem, &j.x, (&f, &k, &g))
        .map_err(|e| CliError::Failure(format!("{}: {e}", crate::diag::shown(path))))?;
    let modal = mode::verdict(&spec, &file, proof)?;
    let verdict = if c.certified
        && rendered.certified
        && proved
            .as_ref()
            .is_none_or(|(p, _)| p.proved_fraction == 1.0)
        && modal.as_ref().is_none_or(mode::Judged::holds)
    {
        Verdict::Success
    } else {
        Verdict::NotCertified
    };

    if json {
        let report = CertifyReport {
            judged: &j,
            x_max,
            loops: &loops,
            grid: grid.as_ref(),
            proved: proved.as_ref(),
            rendered: &rendered,
            mode: modal.clone(),
        };
        io.json(&certify_json(&spec, gains_path, verdict, &report))?;
        return Ok(verdict);
    }
    let mut text = certify_text(
        gains_path,
        &spec,
        verdict,
        (&j, x_max),
        &loops,
        (grid.as_ref(), mode.as_ref()),
    );
    text.push_str(&format!("  {}\n", rendered.sentence()));
    if let Some((p, time)) = &proved {
        text.push_str(&proof_text(p, *time));
    }
    if let Some(m) = &modal {
        text.push_str(&m.line());
    }
    io.print(&text)?;
    Ok(verdict)
}

/// Runs the prover for `synth certify --prove` with a budget of `max_boxes`.
fn run_proof(
    spec: &Spec,
    problem: &crate::lmi::Problem,
    x: &crate::dense::Dense,
    gains: (
        &[crate::mat3::Mat3],
        &[crate::mat3::Mat3],
        &[crate::mat3::Mat3],
    ),
    max_boxes: usize,
    gains_path: &Path,
) -> Result<(crate::prove::Proof, std::time::Duration), CliError> {
    let settings = crate::prove::ProofSettings {
        max_boxes,
        ..crate::prove::ProofSettings::default()
    };
    synthesis::prove(spec, problem, x, gains, &settings).map_err(|e| {
        CliError::NotCertified(format!("gains {}: {e}", crate::diag::shown(gains_path)))
    })
}

/// The prover's report, for `synth certify --prove`.
pub(super) fn proof_text(p: &crate::prove::Proof, time: std::time::Duration) -> String {
    let percent = p.percent();
    let mut text = format!(
        "  proof on the whole workspace with the true J(eta) ({}, for the {} module's gains with a blended-gain error of {} and the X above): {percent} % of the volume proved, {} box{}, {} failing at their centre, {} unproved{}, {:.0} ms\n",
        p.conditions.join(", "),
        p.precision,
        if p.gain_error_abs > 0.0 {
            format!("up to {:.2e} per entry (absolute)", p.gain_error_abs)
        } else {
            format!("{} (relative)", p.gain_error)
        },
        p.boxes,
        if p.boxes == 1 { "" } else { "es" },
        p.counterexample_boxes,
        p.unproved_boxes,
        if p.budget_exhausted {
            " (box budget reached: --prove-boxes)"
        } else {
            ""
        },
        time.as_secs_f64() * 1e3
    );
    for c in &p.counterexamples {
        text.push_str(&format!(
            "    counterexample: {} fails at [{:.5}, {:.5}, {:.5}]{}, margin {:.4e}\n",
            c.condition,
            c.point[0],
            c.point[1],
            c.point[2],
            if c.vertex > 0 {
                format!(" with model-error vertex {}", c.vertex)
            } else {
                String::new()
            },
            c.margin
        ));
    }
    if p.counterexamples.is_empty() {
        for u in &p.unproved_points {
            text.push_str(&format!(
                "    unproved (every condition holds at the box's centre, too narrowly for the enclosures): [{:.5}, {:.5}, {:.5}]\n",
                u[0], u[1], u[2]
            ));
        }
    }
    text
}

/// `--grid N`: 2 to 201 points per axis, within the grid budget.
fn check_grid_arg(spec: &Spec, grid: Option<usize>) -> Result<(), String> {
    let Some(n) = grid else {
        return Ok(());
    };
    let points = crate::budget::grid_points(n, spec.synthesis.model_error_vertices.len(), false);
    if (2..=crate::spec::MAX_FIDELITY_GRID).contains(&n) && points <= crate::budget::MAX_GRID_POINTS
    {
        return Ok(());
    }
    Err(format!(
        "--grid: expected 2 to {} points per axis and at most {} grid checks, found {n} ({} checks)",
        crate::spec::MAX_FIDELITY_GRID,
        crate::diag::Num(crate::budget::MAX_GRID_POINTS),
        crate::diag::Num(points)
    ))
}

/// What one `synth certify` verdict rests on, for its report.
struct CertifyReport<'a> {
    judged: &'a synthesis::Judgement,
    x_max: f64,
    loops: &'a [f64],
    grid: Option<&'a crate::verify::GridReport>,
    proved: Option<&'a (crate::prove::Proof, std::time::Duration)>,
    rendered: &'a crate::gains::RenderedCheck,
    mode: Option<mode::Judged>,
}

/// `synth certify --json`: the verdict (`status`) and every claim with its one witness.
fn certify_json<'a>(
    spec: &'a Spec,
    gains_path: &Path,
    verdict: Verdict,
    r: &CertifyReport<'a>,
) -> json::Certified<'a> {
    let (j, c) = (r.judged, &r.judged.certificate);
    json::Certified {
        status: if verdict == Verdict::Success {
            "certified"
        } else {
            "not-certified"
        },
        spec: &spec.name,
        gains_file: gains_path.to_string_lossy().into_owned(),
        witness: witness_name(j.witness),
        best_t: j.search.as_ref().ok().map(|s| s.t),
        search_error: j
            .search
            .as_ref()
            .err()
            .map(synthesis::SynthesisError::for_given_gains),
        eps2: spec.synthesis.eps2,
        x_max: r.x_max,
        x: j.x.clone(),
        margin: c.margin,
        worst: c.worst.to_string(),
        lambda_min_x: c.lambda_min_x,
        lambda_max_xi: c.lambda_max_xi,
        local_loop_abscissa: r.loops,
        solver: j.search.as_ref().ok().map(|s| json::CertifySolver {
            status: s.solver.status.to_string(),
            iterations: s.solver.iterations,
        }),
        true_jacobian: r.grid,
        proof: r.proved.map(|(proof, time)| json::ProofJson {
            proof,
            time_ms: time.as_secs_f64() * 1e3,
        }),
        rendered: r.rendered,
        mode: r.mode.clone(),
    }
}

/// What `--json` and the report call a witness.
fn witness_name(w: synthesis::Witness) -> &'static str {
    match w {
        synthesis::Witness::File => "the gains file's X",
        synthesis::Witness::Search => "the X of certify's search",
    }
}

/// `synth certify`'s report.
fn certify_text(
    gains_path: &Path,
    spec: &Spec,
    verdict: Verdict,
    (judged, x_max): (&synthesis::Judgement, f64),
    loops: &[f64],
    (grid, mode): (
        Option<&crate::verify::GridReport>,
        Option<&synthesis::ModeReport>,
    ),
) -> String {
    let c = &judged.certificate;
    let search = match &judged.search {
        // Clarabel's reduced-accuracy answer is a feasible point, not the optimum: its `t`
        // is a lower estimate (it even fell as the bound grew), and says so.
        Ok(r) if r.solver.status != clarabel::solver::SolverStatus::Solved => format!(
            "margin over eps1 I <= X <= {x_max} I: t = {:.6e} at the point Clarabel returned ({}, reduced accuracy: not the best margin; certified needs t >= eps2 = {})",
            r.t, r.solver.status, spec.synthesis.eps2
        ),
        Ok(r) => format!(
            "best margin over eps1 I <= X <= {x_max} I: t = {:.6e} (certified needs t >= eps2 = {})",
            r.t, spec.synthesis.eps2
        ),
        Err(e) => format!(
            "certify's search over eps1 I <= X <= {x_max} I found no X ({})",
            e.for_given_gains()
        ),
    };
    let mut text = format!(
        "gains {} for spec `{}`: {}\n  {search}\n  independent check with one witness, {}, behind every claim below: margin {:.4e} at {}, lambda_min(X) = {:.4e}, largest lambda_max(Xi_ij + Xi_ji) = {:.4e}\n  local loops, max Re eig({}):",
        crate::diag::shown(gains_path),
        spec.name,
        if verdict == Verdict::Success {
            "certified"
        } else {
            "NOT certified"
        },
        witness_name(judged.witness),
        c.margin,
        c.worst,
        c.lambda_min_x,
        c.lambda_max_xi,
        if spec.synthesis.integral {
            "[[B_j F_j, B_j K_j], [I, 0]]"
        } else {
            "B_j F_j"
        }
    );
    for (j, a) in loops.iter().enumerate() {
        text.push_str(&format!(
            " {}: {a:.4}{}",
            j + 1,
            if *a >= 0.0 { " (unstable)" } else { "" }
        ));
    }
    text.push('\n');
    if let Some(r) = grid {
        text.push_str(&grid_text(r, ""));
    }
    if let Some(r) = mode {
        text.push_str(&mode_text(r));
    }
    text
}

/// Points per axis of the bending-mode check when the spec sets no `certify_grid`.
const MODE_GRID: usize = 11;

/// Most points per axis of the bending-mode check (41^3 points, about 2 s at 26 us a point
/// with integral action): a finer certify grid is not followed, so the check adds bounded
/// work to any accepted grid report.
const MODE_GRID_MAX: usize = 41;

/// The bending-mode check's points per axis for a certify grid of `n` (if any).
fn mode_grid(n: Option<usize>) -> usize {
    n.unwrap_or(MODE_GRID).min(MODE_GRID_MAX)
}

/// The bending-mode check's line ([`crate::synthesis::mode_check`]).
fn mode_text(r: &crate::synthesis::ModeReport) -> String {
    let mut percent = 100.0 * r.stable as f64 / r.points.max(1) as f64;
    if r.stable < r.points {
        percent = percent.min(99.9);
    }
    let (p, a) = r.worst;
    format!(
        "  with the arm's {} Hz bending mode (damping ratio {}), the loop frozen at the points of a {n}^3 grid (true J(eta), continuous control; samples, not a proof, and not part of the certificate): stable at {} of {} points ({percent:.1} %); least stable at [{:.4}, {:.4}, {:.4}], spectral abscissa {:.4e} 1/s\n",
        crate::diag::Num(r.mode.frequency_hz),
        crate::diag::Num(r.mode.damping_ratio),
        r.stable,
        r.points,
        p[0],
        p[1],
        p[2],
        a,
        n = r.n
    )
}

/// One grid report's line, after `label` (`"validation, "` for a robust design's finer
/// grid).
fn grid_text(r: &crate::verify::GridReport, label: &str) -> String {
    // A grid with a failing point never reads "100.0 %".
    let mut percent = 100.0 * r.fraction;
    if r.holds < r.points {
        percent = percent.min(99.9);
    }
    let checked = if r.conditions.is_empty() {
        String::new()
    } else {
        format!(" ({})", r.conditions.join(", "))
    };
    let plant = match r.model_error_vertices {
        0 => "the true J(eta)".to_string(),
        1 => "the true J(eta) plus the model-error vertex".to_string(),
        k => format!("the true J(eta) plus each of {k} model-error vertices"),
    };
    format!(
        "  {label}with {plant} on a {n}^3 grid of the workspace{checked}: holds at {} of {} points ({percent:.1} %); worst margin {:.4e} at [{:.4}, {:.4}, {:.4}]\n",
        r.holds,
        r.points,
        r.worst_margin,
        r.worst_point[0],
        r.worst_point[1],
        r.worst_point[2],
        n = r.n
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_design_whose_rendered_gains_fail_is_not_written() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let spec = Spec::load(&root.join("specs/paper_line.toml")).unwrap();
        let gains = root.join("generated/gains/paper_line.gains.toml");
        let mut file = GainsFile::load_for(&gains, &spec).unwrap();
        assert!(rendered_certified(&spec, &gains, &file).is_ok());
        let rendered = file
            .certificate
            .as_mut()
            .unwrap()
            .rendered
            .as_mut()
            .unwrap();
        rendered.certified = false;
        rendered.margin = -3.5e-4;
        let err = rendered_certified(&spec, &gains, &file).unwrap_err();
        assert_eq!(err.exit_code(), crate::exit::NOT_CERTIFIED);
        let text = err.to_string();
        assert!(
            text.contains("not for the gains as the f32 module holds them")
                && text.contains("-3.500e-4")
                && text.contains("nothing was written"),
            "{text}"
        );
        file.certificate.as_mut().unwrap().rendered = None;
        assert!(rendered_certified(&spec, &gains, &file).is_err());
    }
}
