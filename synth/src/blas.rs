//! OpenBLAS, which Clarabel's PSD cones call, runs on one thread.
//!
//! Its pthread build otherwise starts one thread per core at load time, and how it splits
//! a product across threads changes the rounding: the same spec then gives other
//! iterates, iteration counts and gains on machines with other core counts (measured here:
//! 39 iterations on one thread, 41 on two, for `specs/firmware_line.toml`). One thread makes
//! the gains files byte-identical across machines, and is also faster for these small
//! matrices (`synth solve specs/firmware_line.toml`: 1.38 s on one thread, 1.81 s on two).

#![allow(unsafe_code)]

use std::sync::Once;

unsafe extern "C" {
    /// OpenBLAS's own API (`openblas_config.h`), exported by both the static archive and
    /// the shared library that `build.rs` links.
    fn openblas_set_num_threads(num_threads: std::ffi::c_int);
}

/// Sets OpenBLAS to one thread, once per process, before the first solve.
pub fn single_threaded() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // SAFETY: a plain C call with an int argument and no pointers; OpenBLAS allows it
        // at any time after its load-time initialisation, which has run before `main`.
        unsafe { openblas_set_num_threads(1) }
    });
}
