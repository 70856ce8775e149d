//! Records the version of Clarabel this build links (from the workspace's Cargo.lock), so
//! that gains files name the solver version that produced them; and links OpenBLAS
//! statically where its archive is installed.
//!
//! Why static: a process that loads the shared OpenBLAS pays about 1.4 ms before `main`
//! (relocations and its initialisation) on the CI machine, which is a third of a whole
//! `synth simulate` run. The archive's symbols come first, so the linker (with Rust's
//! default `--as-needed`) drops the shared library that `openblas-src` also names. Where
//! there is no archive, the shared library is used as before.

use std::path::Path;

/// Where Debian's libopenblas-dev puts the archive (pthread flavour first).
const ARCHIVE_DIRS: [&str; 3] = [
    "/usr/lib/x86_64-linux-gnu/openblas-pthread",
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu/openblas-pthread",
];

fn main() {
    let lock = concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.lock");
    println!("cargo:rerun-if-changed={lock}");
    let text = std::fs::read_to_string(lock).unwrap_or_default();
    let version = text
        .split("[[package]]")
        .find(|p| p.contains("name = \"clarabel\"\n"))
        .and_then(|p| p.lines().find_map(|l| l.strip_prefix("version = \"")))
        .map(|v| v.trim_end_matches('"').to_string())
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=SYNTH_CLARABEL_VERSION={version}");

    let on_linux = std::env::var("CARGO_CFG_TARGET_OS").is_ok_and(|os| os == "linux");
    if on_linux
        && std::env::var_os("ARCSYNTH_SHARED_OPENBLAS").is_none()
        && let Some(dir) = ARCHIVE_DIRS
            .iter()
            .find(|d| Path::new(d).join("libopenblas.a").is_file())
    {
        println!("cargo:rustc-link-search=native={dir}");
        println!("cargo:rustc-link-lib=static=openblas");
        println!("cargo:rustc-link-lib=dylib=gfortran");
        println!("cargo:rustc-link-lib=dylib=pthread");
    }
    println!("cargo:rerun-if-env-changed=ARCSYNTH_SHARED_OPENBLAS");
}
