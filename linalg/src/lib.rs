//! Dense linear algebra in one fixed order of floating-point operations, for every number
//! arcsynth writes.
//!
//! An optimised BLAS chooses its kernels from the processor at run time (OpenBLAS's
//! `DYNAMIC_ARCH`, faer's SIMD dispatch), and a kernel with another vector width sums in
//! another order: the same SDP then stops at other iterates and writes other gains. The
//! routines here are plain loops over IEEE 754 operations that are correctly rounded
//! (`+ - * /` and `sqrt`; Rust never fuses a multiply and an add), so they give the same
//! bits on every x86-64 processor, and on any other processor with IEEE 754 binary64
//! arithmetic (docs/determinism.md).
//!
//! - [`blas`]: `gemm`, `gemv`, `symv`, `syrk`, `syr2k` as the reference BLAS defines them;
//! - [`factor`]: Cholesky and LU factorisations and their solves;
//! - [`eigh`]: symmetric eigenvalues and eigenvectors (cyclic Jacobi);
//! - [`svd`]: the singular value decomposition (one-sided Jacobi);
//! - [`hqr`]: the eigenvalues of a general matrix (Hessenberg reduction, Francis QR);
//! - [`fortran`]: the BLAS and LAPACK symbols Clarabel's PSD cones link against
//!   (`dgemm_`, `dsyevr_`, ...), implemented by the routines above;
//! - [`cmath`]: the C math functions (`sin`, `exp`, `log`, ...) from the `libm` crate,
//!   which replace glibc's processor-dependent variants for the whole program.
//!
//! The matrices are small (an LMI block is at most 12 x 12 in arcsynth's problems), so the
//! unblocked algorithms are as fast as an optimised library's for them (measured in
//! docs/performance.md).

pub mod blas;
pub mod cmath;
pub mod eigh;
pub mod factor;
pub mod fortran;
pub mod hqr;
pub mod mat;
pub mod real;
pub mod svd;

pub use fortran::link;

/// What a gains file records as the linear algebra under the solver.
pub const DESCRIPTION: &str = concat!(
    "arcsynth linalg ",
    env!("CARGO_PKG_VERSION"),
    " (fixed operation order, no run-time kernel choice)"
);
