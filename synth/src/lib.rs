//! arcsynth's synthesis library: task specs, constant-curvature kinematics, the fuzzy
//! model of Qi et al. (IEEE TIE 2016), and the `synth` command line.
//!
//! The pipeline: [`spec::Spec::load`] reads and validates a task spec;
//! [`kinematics::Manipulator`] gives `J(eta)`; [`fuzzy::FuzzyModel`] holds the local models
//! `B_i = J(eta_i)` and the sigmoid memberships of [`membership`], and measures its
//! fidelity (eq. 27); [`report`] summarises it for `synth check`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cli;
pub mod diag;
pub mod fuzzy;
pub mod kinematics;
pub mod mat3;
pub mod membership;
pub mod report;
pub mod spec;

/// Process exit codes of `synth`, one per outcome.
pub mod exit {
    /// Success.
    pub const OK: i32 = 0;
    /// An I/O or internal failure.
    pub const FAILURE: i32 = 1;
    /// Bad command-line usage (clap's own code).
    pub const USAGE: i32 = 2;
    /// The spec file is invalid: it names the file, line, column and field.
    pub const INVALID_SPEC: i32 = 3;
}
