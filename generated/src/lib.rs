//! Controllers rendered by arcsynth 0.1.0, one module per task spec.
//!
//! Do not edit: `synth solve SPEC` renders `src/<name>.rs` and this file; regenerate all of
//! them with `scripts/regenerate`.
//!
//! `#![no_std]`, no allocation, no `unsafe`: firmware depends on this crate and calls a
//! controller's `control(&eta, &eta_r)` every control tick. Each module is self-contained
//! (it needs only `core`: its `exp` is its own) and documents its gains, its memberships
//! and its fault policy.

#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
// No panicking paths: no indexing, no unwrap, no panic, checked at every build.
#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::unreachable,
    clippy::todo
)]

pub mod catheter4;
pub mod firmware_line;
pub mod firmware_line_ff;
pub mod firmware_line_fixed;
pub mod firmware_line_mode;
pub mod firmware_line_pi;
pub mod firmware_line_pi_mode;
pub mod paper_ellipse;
pub mod paper_line;
pub mod paper_line_sigma100;
pub mod paper_linear_ellipse;
pub mod prototype_line;
pub mod prototype_realistic;
pub mod prototype_realistic_pi;
pub mod two_section_line;
pub mod two_section_line_slow;
