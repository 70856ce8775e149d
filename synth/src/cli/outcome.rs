//! What a subcommand ends with: a [`Verdict`] (its output printed) or a [`CliError`], each
//! with its exit code (`synth::exit`). `run` turns either into the process's exit code.

use std::fmt;
use std::io::Write;

use crate::diag::InputError;
use crate::exit;
use crate::output::WriteError;
use crate::synthesis::SynthesisError;

/// How a subcommand that ran to its end judged its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Success: certified, simulated, written.
    Success,
    /// Gains that do not carry the certificate (`synth certify`).
    NotCertified,
    /// A simulation that stopped before its final time.
    Stopped,
}

impl Verdict {
    /// The process exit code.
    pub fn exit_code(self) -> i32 {
        match self {
            Verdict::Success => exit::OK,
            Verdict::NotCertified => exit::NOT_CERTIFIED,
            Verdict::Stopped => exit::SIM_STOPPED,
        }
    }
}

/// Why a subcommand failed.
#[derive(Debug)]
pub enum CliError {
    /// An input file is unreadable (exit 1) or invalid (exit 3).
    Input(InputError),
    /// A flag's value or the call itself is wrong (exit 2).
    Usage(String),
    /// The input asks for more work than the machine can do in minutes (exit 3).
    TooLarge(String),
    /// Writing the outputs failed (exit 1) or would replace an input (exit 2).
    Write(WriteError),
    /// No certified design came out of the synthesis (exit 4, 5, 6 or 1).
    Synthesis {
        /// Which spec, for the message.
        context: String,
        /// What happened.
        error: SynthesisError,
    },
    /// The prover cannot judge the design (it does not cover a condition, or the design's
    /// constant part fails): exit 6.
    NotCertified(String),
    /// An I/O or internal failure (exit 1).
    Failure(String),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(e) => e.exit_code(),
            CliError::Usage(_) => exit::USAGE,
            CliError::TooLarge(_) => exit::INVALID_SPEC,
            CliError::Write(WriteError::Io { .. }) | CliError::Failure(_) => exit::FAILURE,
            CliError::Write(_) => exit::USAGE,
            CliError::Synthesis { error, .. } => error.exit_code(),
            CliError::NotCertified(_) => exit::NOT_CERTIFIED,
        }
    }

    /// Writes the message to stderr: an input's located diagnostics as they are, anything
    /// else after `error: `.
    pub fn report(&self, err: &mut dyn Write) {
        let _ = match self {
            CliError::Input(e) => writeln!(err, "{e}"),
            other => writeln!(err, "error: {other}"),
        };
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(e) => e.fmt(f),
            CliError::Usage(m)
            | CliError::TooLarge(m)
            | CliError::Failure(m)
            | CliError::NotCertified(m) => f.write_str(m),
            CliError::Write(e) => e.fmt(f),
            CliError::Synthesis { context, error } => write!(f, "{context}: {error}"),
        }
    }
}

impl std::error::Error for CliError {}

impl From<InputError> for CliError {
    fn from(e: InputError) -> Self {
        CliError::Input(e)
    }
}

impl From<WriteError> for CliError {
    fn from(e: WriteError) -> Self {
        CliError::Write(e)
    }
}
