//! The `synth` command line.

use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::exit;
use crate::report::CheckReport;
use crate::spec::Spec;

const ABOUT: &str =
    "Design fuzzy-model-based kinematic controllers for tendon-driven continuum robots";

const LONG_ABOUT: &str = "\
Design fuzzy-model-based kinematic controllers for tendon-driven continuum robots
(Qi et al., IEEE TIE 63(8), 2016), offline, from a TOML task spec.

Workflow:
  1. Write a task spec (see specs/README.md; specs/paper_line.toml is a complete one).
  2. synth check SPEC    validate it and inspect the fuzzy model: local models
                         B_i = J(eta_i), memberships, fidelity to the Jacobian (eq. 27).

Exit codes: 0 success, 1 I/O or internal failure, 2 bad usage, 3 invalid spec.";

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
    match cli.command {
        Command::Check { spec, json } => check(&spec, json, out, err),
    }
}

fn check(path: &std::path::Path, json: bool, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let spec = match Spec::load(path) {
        Ok(s) => s,
        Err(e) => {
            let _ = writeln!(err, "{e}");
            return exit::INVALID_SPEC;
        }
    };
    let report = CheckReport::new(&spec);
    let text = if json {
        match serde_json::to_string_pretty(&report) {
            Ok(s) => s + "\n",
            Err(e) => {
                let _ = writeln!(err, "error: cannot encode the report as JSON: {e}");
                return exit::FAILURE;
            }
        }
    } else {
        report.to_text()
    };
    match out.write_all(text.as_bytes()) {
        Ok(()) => exit::OK,
        Err(e) => {
            let _ = writeln!(err, "error: cannot write the report: {e}");
            exit::FAILURE
        }
    }
}
