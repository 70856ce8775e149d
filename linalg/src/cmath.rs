//! The C math functions (`sin`, `exp`, `log`, ...) for the whole program, from the `libm`
//! crate (a Rust port of musl's, plain IEEE 754 operations) instead of glibc's.
//!
//! glibc's x86-64 `libm` chooses among several implementations of `exp`, `log`, `pow`,
//! `sin`, `cos`, `atan2` and others at load time from the processor's features (with and
//! without FMA, for example), and they may round differently. Rust's `f64::sin` and the rest
//! call these C symbols, and so does Clarabel (`ln` in its barrier, `atan2`, `sin`, `cos` in
//! its 3 x 3 eigensolver). A program that links this module resolves every such call to the
//! definitions below: a regular object's definition takes precedence over a shared
//! library's, so glibc's variants are never reached. `synth/tests/determinism.rs` checks
//! that the `synth` binary takes no math symbol from glibc.

#![allow(unsafe_code)]

/// `sin(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// `cos(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `tan(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// `sin(x)` and `cos(x)` together (LLVM merges a `sin` and a `cos` of one argument into it).
///
/// # Safety
/// `s` and `c` point at writable `f64`s.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn sincos(x: f64, s: *mut f64, c: *mut f64) {
    let (sv, cv) = libm::sincos(x);
    // SAFETY: the caller's contract (C's `sincos`).
    unsafe {
        *s = sv;
        *c = cv;
    }
}

/// `asin(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// `acos(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// `atan(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// `atan2(y, x)`.
#[unsafe(no_mangle)]
pub extern "C" fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `exp(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `exp2(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn exp2(x: f64) -> f64 {
    libm::exp2(x)
}

/// `expm1(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn expm1(x: f64) -> f64 {
    libm::expm1(x)
}

/// `log(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn log(x: f64) -> f64 {
    libm::log(x)
}

/// `log2(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// `log10(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// `log1p(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn log1p(x: f64) -> f64 {
    libm::log1p(x)
}

/// `pow(x, y)`.
#[unsafe(no_mangle)]
pub extern "C" fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// `hypot(x, y)`.
#[unsafe(no_mangle)]
pub extern "C" fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// `cbrt(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// `sinh(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn sinh(x: f64) -> f64 {
    libm::sinh(x)
}

/// `cosh(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}

/// `tanh(x)`.
#[unsafe(no_mangle)]
pub extern "C" fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// The addresses of the functions above, so that [`crate::link`] keeps them in the link.
pub(crate) fn table() -> [*const (); 21] {
    [
        sin as *const (),
        cos as *const (),
        tan as *const (),
        sincos as *const (),
        asin as *const (),
        acos as *const (),
        atan as *const (),
        atan2 as *const (),
        exp as *const (),
        exp2 as *const (),
        expm1 as *const (),
        log as *const (),
        log2 as *const (),
        log10 as *const (),
        log1p as *const (),
        pow as *const (),
        hypot as *const (),
        cbrt as *const (),
        sinh as *const (),
        cosh as *const (),
        tanh as *const (),
    ]
}
