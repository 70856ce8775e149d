//! Links the extension so that its calls bind to its own definitions: the C math functions
//! and the BLAS and LAPACK routines come from the `linalg` crate (docs/determinism.md), and
//! in a shared library loaded into Python, an exported definition would otherwise be
//! interposed by the interpreter's libm, whose variants are chosen from the processor.
//! `-Bsymbolic` binds every reference inside the module to the module's own definition.

fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,-Bsymbolic");
}
