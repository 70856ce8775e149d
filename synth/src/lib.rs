//! arcsynth's synthesis library: task specs, constant-curvature kinematics, the fuzzy
//! model of Qi et al. (IEEE TIE 2016), and the `synth` command line.
//!
//! The pipeline: [`spec::Spec::load`] reads and validates a task spec;
//! [`kinematics::Manipulator`] gives `J(eta)`; [`fuzzy::FuzzyModel`] holds the local models
//! `B_i = J(eta_i)` and the sigmoid memberships of [`membership`], and measures its
//! fidelity (eq. 27); [`report`] summarises it for `synth check`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

// The spec-free mathematics, under the names the rest of the crate and its users know.
pub use arcmath::{
    arm, dense, dynamics, exact, feedforward, fuzzy, interval, kinematics, lmi, mat3, membership,
    modal, ode, prove, verify,
};

pub mod blueprint;
pub mod budget;
pub mod cli;
pub mod controller;
pub mod diag;
pub mod emit;
pub mod gains;
pub mod imperfections;
pub mod output;
pub mod plot;
pub mod refine;
pub mod report;
pub mod reproduction;
pub mod scenario;
pub mod sim;
pub mod spec;
pub mod synthesis;

/// arcsynth's version, recorded in every gains file and generated module.
pub const ARCSYNTH_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Process exit codes of `synth`, one per outcome.
pub mod exit {
    /// Success.
    pub const OK: i32 = 0;
    /// An I/O or internal failure.
    pub const FAILURE: i32 = 1;
    /// Bad command-line usage (clap's own code).
    pub const USAGE: i32 = 2;
    /// An input file (spec or gains) is invalid: the message names the file, line, column
    /// and field.
    pub const INVALID_SPEC: i32 = 3;
    /// The LMIs are infeasible at the spec's levels: no design exists.
    pub const INFEASIBLE: i32 = 4;
    /// The solver stopped without a solution or a proof of infeasibility.
    pub const SOLVER_TROUBLE: i32 = 5;
    /// The solver's answer (or the given gains) fails the independent check.
    pub const NOT_CERTIFIED: i32 = 6;
    /// A simulation stopped before its final time (a tendon length reached zero, `J` was
    /// singular, the state blew up); the message says when and why.
    pub const SIM_STOPPED: i32 = 7;
}
