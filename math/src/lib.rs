//! arcsynth's mathematics, free of the task spec: every function here takes plain data
//! (matrices, boxes, levels) and reads no file, so the layers point one way and the
//! compiler keeps them so. `synth` (the spec, the synthesis, the files and the command
//! line) builds on it and re-exports its modules under the same names.
//!
//! - [`kinematics::Manipulator`]: the constant-curvature section, `h`, `h^-1`, `J(eta)`
//!   (docs/conventions.md); [`arm::Arm`]: any number of sections and tendons
//!   (docs/kinematics.md);
//! - [`membership`] and [`fuzzy::FuzzyModel`]: the sigmoid memberships and the local models
//!   `B_i = J(eta_i)` (eqs. 20-27);
//! - [`lmi`]: Theorem 1's LMIs as plain data, solved with Clarabel (docs/lmi.md);
//! - [`verify`]: the independent check of a design, by dense eigenvalues;
//! - [`prove`]: the whole-workspace prover (docs/certification.md);
//! - [`modal`], [`dynamics`]: the loop with the arm's first bending mode (docs/dynamics.md);
//! - [`feedforward`]: the fit of the reference input's feedforward (docs/synthesis.md);
//! - [`mat3`], [`dense`], [`interval`], [`exact`], [`ode`], [`text`]: the small tools they
//!   share.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod arm;
pub mod dense;
pub mod dynamics;
pub mod exact;
pub mod feedforward;
pub mod fuzzy;
pub mod interval;
pub mod kinematics;
pub mod lmi;
pub mod mat3;
pub mod membership;
pub mod modal;
pub mod ode;
pub mod prove;
pub mod text;
pub mod verify;
