//! The same spec gives the same bytes on every x86-64 processor (README, "Determinism").
//!
//! Nothing that decides a written number may run code chosen from the processor at run
//! time. The `linalg` crate defines the BLAS and LAPACK routines under Clarabel's PSD
//! cones and the C math functions, in a fixed order of IEEE 754 operations, so:
//!
//! - the `synth` binary takes no BLAS, LAPACK or math function from a shared library, and
//!   needs no BLAS, LAPACK or Fortran runtime;
//! - `synth solve` gives byte-identical files natively and under QEMU's user-mode emulator
//!   as other processors: the x86-64 baseline (`qemu64`: SSE2 only), `Nehalem` (SSE4.2, no
//!   AVX), `Haswell` (AVX2 and FMA, the path of today's Intel and AMD processors) and
//!   `Skylake-Server` (its other features: the emulator implements no AVX-512). Emulation is slow, so
//!   these runs cover the shipped specs that solve without the whole-workspace prover;
//!   `tests/tests/golden.rs` compares every shipped spec's fresh gains file byte for byte
//!   with the checked-in one, made on another machine.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `program args...` and returns its standard output; panics with its error output
/// when it fails.
fn output(program: &str, args: &[&str]) -> String {
    let out = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("`{program}` cannot run ({e}); scripts/setup installs it"));
    assert!(
        out.status.success(),
        "`{program} {}` failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// C math functions glibc's libm exports in processor-specific variants, or at all.
const MATH: [&str; 24] = [
    "sin", "cos", "tan", "sincos", "asin", "acos", "atan", "atan2", "exp", "exp2", "exp10",
    "expm1", "log", "log2", "log10", "log1p", "pow", "hypot", "cbrt", "sinh", "cosh", "tanh",
    "fma", "erf",
];

#[test]
fn the_binary_takes_no_linear_algebra_or_math_from_a_shared_library() {
    let exe = env!("CARGO_BIN_EXE_synth");
    let undefined = output("nm", &["-D", "--undefined-only", exe]);
    let names: Vec<&str> = undefined
        .lines()
        .filter_map(|l| l.split_whitespace().last())
        .map(|s| s.split('@').next().unwrap_or(s))
        .collect();
    assert!(
        names.contains(&"malloc"),
        "nm lists the binary's imports: {names:?}"
    );
    for name in &names {
        // BLAS and LAPACK symbols: Fortran names end with one underscore.
        let fortran = name.ends_with('_') && !name.starts_with('_');
        assert!(
            !MATH.contains(name) && !fortran,
            "`synth` imports `{name}` from a shared library; linalg must define it"
        );
    }
    let dynamic = output("readelf", &["-d", exe]);
    for lib in ["blas", "lapack", "gfortran", "quadmath"] {
        assert!(
            !dynamic
                .lines()
                .any(|l| l.contains("NEEDED") && l.contains(lib)),
            "`synth` needs a {lib} library:\n{dynamic}"
        );
    }
}

/// The files one `synth solve SPEC --out out` wrote, by path below `out`.
fn solve(spec: &Path, runner: &[&str], env: &[(&str, &str)]) -> BTreeMap<String, Vec<u8>> {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_synth");
    let (program, args) = match runner.split_first() {
        Some((p, rest)) => (*p, [rest, &[exe]].concat()),
        None => (exe, Vec::new()),
    };
    let out = Command::new(program)
        .args(&args)
        .args(["solve", spec.to_str().unwrap(), "--out", "out"])
        .envs(env.iter().copied())
        .current_dir(dir.path())
        .output()
        .unwrap_or_else(|e| {
            panic!("`{program}` cannot run ({e}); scripts/setup installs qemu-user")
        });
    assert!(
        out.status.success(),
        "{} under {runner:?} {env:?}: {}",
        spec.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.path().join("out")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if !p.ends_with(".synth.lock") {
                let rel = p.strip_prefix(dir.path()).unwrap().display().to_string();
                files.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    files
}

/// Asserts that every path gave the first path's files, naming the first that differs.
fn assert_identical(spec: &Path, runs: &[(String, BTreeMap<String, Vec<u8>>)]) {
    let (first, want) = &runs[0];
    assert!(!want.is_empty(), "{}: nothing written", spec.display());
    for (path, got) in &runs[1..] {
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{}: {path} wrote other files than {first}",
            spec.display()
        );
        for (name, bytes) in got {
            assert!(
                bytes == &want[name],
                "{}: `{name}` differs between {first} and {path}",
                spec.display()
            );
        }
    }
}

/// The emulated processors: the x86-64 baseline, then each vector extension in turn.
const CPUS: [&str; 4] = ["qemu64", "Nehalem", "Haswell", "Skylake-Server"];

/// Shipped specs that solve in about a second (the emulator is 10 to 40 times slower).
const EMULATED: [&str; 4] = [
    "paper_line.toml",
    "paper_ellipse.toml",
    "prototype_line.toml",
    "prototype_realistic_pi.toml",
];

#[test]
fn solves_are_byte_identical_on_every_processor_path() {
    for name in EMULATED {
        let spec = root().join("specs").join(name);
        let mut runs = vec![("this processor".to_string(), solve(&spec, &[], &[]))];
        for cpu in CPUS {
            let files = solve(&spec, &["qemu-x86_64", "-cpu", cpu], &[]);
            runs.push((format!("QEMU as {cpu}"), files));
        }
        assert_identical(&spec, &runs);
    }
}
