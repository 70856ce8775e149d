//! The module's contract (docs/controller.md, "The contract") and the hash it carries:
//!
//! - every shipped C module, built as a shared library, is loaded by the tiny C loader
//!   `firmware-c/loader/loader.c`, which checks the contract (version, number type's size,
//!   tendons and states, period, spec hash) before it calls the module; a wrong assumption
//!   (f64 for an f32 module, another period, another spec) is detected and nothing is called;
//! - the Rust modules state the same, as constants;
//! - the hash covers the design only: a spec changed in `[simulation]` or
//!   `[manipulator.dynamics]` keeps its gains file valid for `simulate`, `compare` and
//!   `certify`, and a change to anything the certificate depends on invalidates it;
//! - `--model-error` sets the simulated plant's `dJ`.

use std::path::{Path, PathBuf};
use std::process::Command;

use arcsynth_tests::{root, synth, temp_spec};
use synth::exit;
use synth::gains::GainsFile;
use synth::spec::{FloatType, Spec};

/// The shipped specs with a C module.
fn c_specs() -> Vec<Spec> {
    arcsynth_tests::shipped_specs()
        .iter()
        .map(|p| Spec::load(p).unwrap())
        .filter(|s| s.output.c)
        .collect()
}

fn gains_of(spec: &Spec) -> GainsFile {
    let path = root().join(format!("generated/gains/{}.gains.toml", spec.name));
    GainsFile::load_for(&path, spec).unwrap()
}

fn gcc(args: &[&str], dir: &Path) {
    let out = Command::new("gcc")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("gcc runs");
    assert!(
        out.status.success(),
        "gcc {}:\n{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The C99 flags with every warning an error, as the modules promise them.
const STRICT: [&str; 5] = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"];

/// The loader, built strictly, in `dir`.
fn loader(dir: &Path) -> PathBuf {
    let src = root().join("firmware-c/loader/loader.c");
    let exe = dir.join("loader");
    let mut args = STRICT.to_vec();
    args.extend([
        "-D_POSIX_C_SOURCE=200809L",
        src.to_str().unwrap(),
        "-ldl",
        "-o",
        exe.to_str().unwrap(),
    ]);
    gcc(&args, dir);
    exe
}

/// `generated/c/<name>.c` as `lib<name>.so` in `dir`.
fn shared_library(name: &str, dir: &Path) -> PathBuf {
    let c = root().join(format!("generated/c/{name}.c"));
    let lib = dir.join(format!("lib{name}.so"));
    let include = format!("-I{}", root().join("generated/c").display());
    let mut args = STRICT.to_vec();
    args.extend([
        "-ffp-contract=off",
        "-O1",
        "-shared",
        "-fPIC",
        &include,
        c.to_str().unwrap(),
        "-o",
        lib.to_str().unwrap(),
    ]);
    gcc(&args, dir);
    lib
}

struct Loaded {
    code: i32,
    stdout: String,
    stderr: String,
}

fn load(exe: &Path, lib: &Path, name: &str, ty: &str, sha: &str, period_ns: u64) -> Loaded {
    let out = Command::new(exe)
        .args([lib.to_str().unwrap(), name, ty, sha, &period_ns.to_string()])
        .output()
        .expect("the loader runs");
    Loaded {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// The C type a correct caller of `spec`'s module passes, and a wrong one.
fn types(spec: &Spec) -> (&'static str, &'static str) {
    match spec.output.float {
        FloatType::F32 => ("float", "double"),
        FloatType::F64 => ("double", "float"),
        FloatType::Fixed => ("int32", "double"),
    }
}

#[test]
fn the_loader_checks_every_shipped_c_modules_contract_before_calling_it() {
    let dir = tempfile::tempdir().unwrap();
    let exe = loader(dir.path());
    let specs = c_specs();
    assert!(specs.len() >= 5, "{} C modules", specs.len());
    for spec in &specs {
        let lib = shared_library(&spec.name, dir.path());
        let sha = gains_of(spec).design.spec_sha256.unwrap();
        assert_eq!(sha, spec.design_sha256);
        let period = spec
            .synthesis
            .sample_rate_hz
            .map_or(0, |r| (1e9 / r).round() as u64);
        let (right, wrong) = types(spec);
        if spec.synthesis.feedforward {
            // Its control function also takes r: version 2, which this loader (built for
            // version 1) refuses before calling anything.
            let bad = load(&exe, &lib, &spec.name, right, &sha, period);
            assert_eq!(bad.code, 3, "{}: {}", spec.name, bad.stderr);
            assert!(
                bad.stderr.contains("version") && !bad.stdout.contains("u = "),
                "{}: {}",
                spec.name,
                bad.stderr
            );
            println!(
                "{}: ABI version 2 (takes r), refused by a version-1 loader",
                spec.name
            );
            continue;
        }
        let ok = load(&exe, &lib, &spec.name, right, &sha, period);
        assert_eq!(ok.code, 0, "{}: {}{}", spec.name, ok.stdout, ok.stderr);
        let u: Vec<f64> = ok
            .stdout
            .lines()
            .find_map(|l| l.strip_prefix("u = "))
            .unwrap()
            .split_whitespace()
            .take(3)
            .map(|v| v.parse().unwrap())
            .collect();
        // At the reference's start with no error the command is eq. (29)'s G_j eta_r term:
        // finite, and 0 for the A_r = 0 designs.
        assert!(u.iter().all(|v| v.is_finite()), "{}: {u:?}", spec.name);
        if spec.reference.a_r == [[0.0; 3]; 3] {
            assert!(u.iter().all(|v| *v == 0.0), "{}: {u:?}", spec.name);
        }
        // The f64-for-f32 mistake of the issue, and its mirror: detected, nothing called.
        let bad = load(&exe, &lib, &spec.name, wrong, &sha, period);
        assert_eq!(bad.code, 3, "{}: {}", spec.name, bad.stderr);
        assert!(
            bad.stderr.contains("number type's size") && !bad.stdout.contains("u = "),
            "{}: {}",
            spec.name,
            bad.stderr
        );
        // Another rate than the certificate's, another spec.
        let bad = load(&exe, &lib, &spec.name, right, &sha, period + 1);
        assert_eq!(bad.code, 3, "{}: {}", spec.name, bad.stderr);
        assert!(bad.stderr.contains("certified period"), "{}", bad.stderr);
        let bad = load(&exe, &lib, &spec.name, right, &"0".repeat(64), period);
        assert_eq!(bad.code, 3, "{}: {}", spec.name, bad.stderr);
        assert!(bad.stderr.contains("SHA-256"), "{}", bad.stderr);
        println!(
            "{}: the contract holds ({right}, period {period} ns); {wrong} refused",
            spec.name
        );
    }
    // Not an arcsynth module: a missing symbol, exit 2.
    let other = dir.path().join("other.c");
    std::fs::write(&other, "int other_control(void) { return 0; }\n").unwrap();
    let lib = dir.path().join("libother.so");
    gcc(
        &[
            "-shared",
            "-fPIC",
            other.to_str().unwrap(),
            "-o",
            lib.to_str().unwrap(),
        ],
        dir.path(),
    );
    let bad = load(&exe, &lib, "other", "float", &"0".repeat(64), 0);
    assert_eq!(bad.code, 2, "{}", bad.stderr);
    assert!(bad.stderr.contains("other_abi_version"), "{}", bad.stderr);
}

/// The Rust modules' constants for one shipped module, against its spec.
macro_rules! rust_contract {
    ($module:ident) => {{
        use generated::$module as m;
        let spec =
            Spec::load(&root().join(concat!("specs/", stringify!($module), ".toml"))).unwrap();
        // A module whose control function also takes r (feedforward) is version 2.
        let abi = if spec.synthesis.feedforward {
            codegen::ABI_VERSION_FEEDFORWARD
        } else {
            codegen::ABI_VERSION
        };
        assert_eq!(m::ABI_VERSION, abi, "{}", spec.name);
        let size = match spec.output.float {
            FloatType::F32 | FloatType::Fixed => 4,
            FloatType::F64 => 8,
        };
        assert_eq!(m::REAL_SIZE, size, "{}", spec.name);
        assert_eq!(m::TENDONS, 3);
        assert_eq!(m::STATES, if spec.synthesis.integral { 6 } else { 3 });
        assert_eq!(m::SPEC_SHA256, spec.design_sha256);
        let period = spec
            .synthesis
            .sample_rate_hz
            .map_or(0, |r| (1e9 / r).round() as u64);
        assert_eq!(m::PERIOD_NS, period);
        assert_eq!(m::TENDON_ANGLES_DEG, spec.manipulator.psi_deg());
        assert_eq!(m::TENDON_RADIUS, spec.manipulator.d());
        assert_eq!(m::REFERENCE_INITIAL, spec.reference.initial);
        assert_eq!(m::SCHEDULE.len(), spec.reference.schedule.len());
        for ((from, r), (want_from, want_r)) in m::SCHEDULE.iter().zip(&spec.reference.schedule) {
            assert_eq!((from, r.as_slice()), (want_from, want_r.as_slice()));
        }
        // The bound the module states is the one checked for its gains as it holds them,
        // below the spec's limit.
        let gains = gains_of(&spec);
        let rendered = gains.certificate.as_ref().and_then(|c| c.rendered.as_ref());
        assert_eq!(m::TENDON_BOUND, rendered.and_then(|r| r.tendon_bound));
        if let (Some(b), Some(mu)) = (m::TENDON_BOUND, spec.synthesis.max_tendon_speed) {
            assert!(
                b.iter().zip(mu).all(|(b, mu)| *b > 0.0 && *b <= mu),
                "{b:?} vs {mu:?}"
            );
        }
        stringify!($module)
    }};
}

#[test]
fn the_rust_modules_state_the_same_contract() {
    let checked = [
        rust_contract!(firmware_line),
        rust_contract!(firmware_line_ff),
        rust_contract!(firmware_line_fixed),
        rust_contract!(firmware_line_mode),
        rust_contract!(firmware_line_pi),
        rust_contract!(firmware_line_pi_mode),
        rust_contract!(paper_ellipse),
        rust_contract!(paper_line),
        rust_contract!(paper_line_sigma100),
        rust_contract!(paper_linear_ellipse),
        rust_contract!(prototype_line),
        rust_contract!(prototype_realistic),
        rust_contract!(prototype_realistic_pi),
    ];
    // Every shipped module is here.
    assert_eq!(checked.len(), arcsynth_tests::shipped_specs().len());
    println!("contract constants checked: {checked:?}");
    // Continuous-time designs say so: no period.
    assert_eq!(generated::paper_line::PERIOD_NS, 0);
    // A P module with a limit clamps: far from the reference the command is the limit.
    use generated::firmware_line as m;
    let u = m::control(&[0.075, 0.075, 0.15], &[0.015, -0.075, 0.015]);
    assert!(
        u.iter()
            .zip(m::MAX_TENDON_SPEED)
            .any(|(u, mu)| u.abs() == mu),
        "{u:?}"
    );
    assert!(
        u.iter()
            .zip(m::MAX_TENDON_SPEED)
            .all(|(u, mu)| u.abs() <= mu)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn the_hash_covers_what_the_certificate_depends_on() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("specs/firmware_line.toml")).unwrap();
    let gains = root().join("generated/gains/firmware_line.gains.toml");
    // Only [simulation] and [manipulator.dynamics] changed, and a comment: the shipped
    // gains stay valid for simulate, compare and certify.
    let sim_only = text
        .replace("duration = 100.0", "duration = 20.0")
        .replace("[manipulator]\n", "# arm of the lab\n[manipulator]\ndynamics = { frequency_hz = 12.0, damping_ratio = 0.5 }\n");
    assert_ne!(sim_only, text);
    let path = temp_spec(&dir, "firmware_line.toml", &sim_only);
    let run = synth(&["simulate", s(&path), "--gains", s(&gains), "--json"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let run = synth(&["compare", s(&path), "--design", s(&gains), "--json"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let run = synth(&["certify", s(&path), "--gains", s(&gains)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    // A design change (the decay rate the certificate claims) invalidates them.
    let design = text.replace("decay_rate = 0.1", "decay_rate = 0.05");
    assert_ne!(design, text);
    let path = temp_spec(&dir, "firmware_line.toml", &design);
    for (cmd, flag) in [
        ("simulate", "--gains"),
        ("compare", "--design"),
        ("certify", "--gains"),
    ] {
        let run = synth(&[cmd, s(&path), flag, s(&gains)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{cmd}: {}", run.stderr);
        assert!(
            run.stderr.contains("design.spec_sha256") && run.stderr.contains("regenerate"),
            "{cmd}: {}",
            run.stderr
        );
    }
}

#[test]
fn model_error_flag_sets_the_plant() {
    let index = |extra: &[&str]| {
        let v = arcsynth_tests::simulate_shipped("firmware_line", extra);
        v["iae"].as_f64().unwrap()
    };
    // The spec's own model error is dJ = 0.2 in every entry: the flag gives the same run.
    let spec = index(&[]);
    assert_eq!(index(&["--model-error", "0.2"]), spec);
    let nine = "0.2,0.2,0.2,0.2,0.2,0.2,0.2,0.2,0.2";
    assert_eq!(index(&["--model-error", nine]), spec);
    // The exact kinematics track differently.
    let exact = index(&["--model-error", "0"]);
    assert_ne!(exact, spec);
    println!("firmware_line IAE: dJ = 0.2 ones {spec:.5}, dJ = 0 {exact:.5}");
    let spec_path = root().join("specs/firmware_line.toml");
    for (bad, says) in [("0.1,0.2", "one value"), ("nan", "finite")] {
        let run = synth(&["simulate", s(&spec_path), "--model-error", bad]);
        assert_eq!(run.code, exit::USAGE, "{bad}: {}", run.stderr);
        assert!(
            run.stderr.contains("--model-error") && run.stderr.contains(says),
            "{}",
            run.stderr
        );
    }
}
