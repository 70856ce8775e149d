//! Controllers rendered by arcsynth (`synth solve`), one module per shipped spec.
//!
//! `#![no_std]`, no allocation, no `unsafe`: firmware depends on this crate and calls a
//! controller every control tick. The modules are generated; do not edit them by hand.
//! No controller has been rendered yet.

#![no_std]
#![forbid(unsafe_code)]
