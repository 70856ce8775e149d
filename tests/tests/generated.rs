//! The generated crate is fresh and rustfmt-clean.
//!
//! Freshness follows rust-analyzer's sourcegen pattern: every shipped spec is rendered again
//! from its checked-in gains file, and the test fails when `generated/src/` differs, printing
//! the command that regenerates it. The code is a pure function of the spec and the gains
//! file, so this comparison is byte for byte; the gains themselves are compared with a fresh
//! solve, within tolerance, by `golden.rs` (a solver's last bits may differ between CPUs).

use std::path::Path;
use std::process::Command;

use arcsynth_tests::{root, shipped_arm_specs, shipped_specs, synth};
use codegen::{Controller, Float, Sigmoid, Term, Variable};
use proptest::prelude::*;
use synth::emit;
use synth::gains::GainsFile;
use synth::spec::Spec;

const REGENERATE: &str = "scripts/regenerate";

/// The renderer's input for a shipped spec, from the checked-in gains, as `synth solve
/// specs/<file>` makes it.
fn controller_shipped(file: &Path) -> (Spec, Controller) {
    let rel = format!("specs/{}", file.file_name().unwrap().to_str().unwrap());
    let spec = Spec::load(file).unwrap();
    let gains_rel = format!("generated/gains/{}.gains.toml", spec.name);
    let gains = GainsFile::load_for(&root().join(&gains_rel), &spec)
        .unwrap_or_else(|e| panic!("{e}\nregenerate with `{REGENERATE}`"));
    assert_eq!(
        gains.certificate.as_ref().map(|c| c.status.as_str()),
        Some("certified"),
        "{gains_rel} must hold a certified design"
    );
    let c = emit::controller(
        &spec,
        &rel,
        &gains,
        &gains_rel,
        &format!("synth solve {rel}"),
    );
    (spec, c)
}

/// The renderer's input for a shipped arm spec, from its checked-in gains file (made for
/// this spec: its design hash), as `synth solve specs/<file>` makes it.
fn arm_shipped(file: &Path) -> (synth::spec::ArmSpec, codegen::arm::ArmController) {
    let rel = format!("specs/{}", file.file_name().unwrap().to_str().unwrap());
    let spec = synth::spec::ArmSpec::load(file).unwrap();
    let gains_rel = format!("generated/gains/{}.gains.toml", spec.name);
    let text = std::fs::read_to_string(root().join(&gains_rel))
        .unwrap_or_else(|e| panic!("{gains_rel}: {e}\nregenerate with `{REGENERATE}`"));
    let gains: synth::gains::arm::ArmGainsFile = toml::from_str(&text).unwrap();
    assert_eq!(
        gains.design.spec_sha256.as_deref(),
        Some(spec.design_sha256.as_str()),
        "{gains_rel} was made for another spec: regenerate with `{REGENERATE}`"
    );
    let check = emit::arm::rendered_check(&spec, &gains);
    assert!(check.certified, "{gains_rel}: {check:?}");
    let command = format!("synth solve {rel}");
    let c = emit::arm::controller(&spec, (&rel, &gains_rel, &command), &gains, &check);
    (spec, c)
}

/// What `synth solve specs/<file>` renders for a shipped spec, from the checked-in gains.
fn render_shipped(file: &Path) -> (String, String) {
    let (spec, c) = controller_shipped(file);
    (spec.name, codegen::render_module(&c).unwrap())
}

#[test]
fn generated_c_is_fresh() {
    let dir = root().join("generated/c");
    let mut stale = Vec::new();
    let mut expected = Vec::new();
    let mut modules = Vec::new();
    for file in shipped_specs() {
        let (spec, c) = controller_shipped(&file);
        if !spec.output.c {
            continue;
        }
        let m = codegen::render_c(&c).unwrap();
        modules.push((spec.name, m));
    }
    for file in shipped_arm_specs() {
        let (spec, c) = arm_shipped(&file);
        if spec.output.c {
            modules.push((spec.name, codegen::arm::render_arm_c(&c).unwrap()));
        }
    }
    for (name, m) in modules {
        for (ext, text) in [("h", m.header), ("c", m.source)] {
            let name = format!("{name}.{ext}");
            let path = dir.join(&name);
            if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
                stale.push(path.display().to_string());
            }
            expected.push(name);
        }
    }
    assert!(
        !expected.is_empty(),
        "some shipped spec sets output.c = true"
    );
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if !expected.contains(&name) && !name.starts_with('.') {
            stale.push(format!(
                "{}/{name} (no shipped spec renders it)",
                dir.display()
            ));
        }
    }
    assert!(
        stale.is_empty(),
        "generated/c is stale:\n  {}\nregenerate with `{REGENERATE}` and review the diff",
        stale.join("\n  ")
    );
}

/// Every shipped spec's Rust module as `synth solve` renders it: one section's, then the
/// arms'.
fn every_module() -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> =
        shipped_specs().iter().map(|f| render_shipped(f)).collect();
    for file in shipped_arm_specs() {
        let (spec, c) = arm_shipped(&file);
        out.push((spec.name, codegen::arm::render_arm_module(&c).unwrap()));
    }
    out
}

#[test]
fn generated_crate_is_fresh() {
    let src = root().join("generated/src");
    let mut stale = Vec::new();
    let mut names = Vec::new();
    for (name, module) in every_module() {
        let path = src.join(format!("{name}.rs"));
        if std::fs::read_to_string(&path).ok().as_deref() != Some(module.as_str()) {
            stale.push(path.display().to_string());
        }
        names.push(name);
    }
    let lib = codegen::render_lib(&names, synth::gains::ARCSYNTH_VERSION).unwrap();
    let lib_path = src.join("lib.rs");
    if std::fs::read_to_string(&lib_path).ok().as_deref() != Some(lib.as_str()) {
        stale.push(lib_path.display().to_string());
    }
    names.sort();
    let present = emit::generated_modules(&src).unwrap();
    for extra in present.iter().filter(|m| !names.contains(m)) {
        stale.push(format!(
            "{}/{extra}.rs (no shipped spec renders it)",
            src.display()
        ));
    }
    assert!(
        stale.is_empty(),
        "generated/ is stale:\n  {}\nregenerate with `{REGENERATE}` and review the diff",
        stale.join("\n  ")
    );
}

#[test]
fn solve_renders_what_its_gains_file_renders() {
    // `synth solve` renders from the design in memory; reading its gains file back must
    // give the same bytes (the numbers round-trip exactly through TOML).
    let dir = tempfile::tempdir().unwrap();
    let gains_dir = dir.path().join("gains");
    let code_dir = dir.path().join("src");
    let spec_path = root().join("specs/paper_ellipse.toml");
    let spec_arg = spec_path.to_str().unwrap();
    let run = synth(&[
        "solve",
        spec_arg,
        "--out",
        gains_dir.to_str().unwrap(),
        "--code",
        code_dir.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let spec = Spec::load(&spec_path).unwrap();
    let gains_path = gains_dir.join("paper_ellipse.gains.toml");
    let gains = GainsFile::load_for(&gains_path, &spec).unwrap();
    let c = emit::controller(
        &spec,
        spec_arg,
        &gains,
        gains_path.to_str().unwrap(),
        &format!("synth solve {spec_arg}"),
    );
    let again = codegen::render_module(&c).unwrap();
    let written = std::fs::read_to_string(code_dir.join("paper_ellipse.rs")).unwrap();
    assert_eq!(written, again);
    let lib = std::fs::read_to_string(code_dir.join("lib.rs")).unwrap();
    assert!(lib.contains("pub mod paper_ellipse;"), "{lib}");
    // A second solve of another spec into the same folder keeps the first module declared.
    let other = root().join("specs/paper_line.toml");
    let run = synth(&[
        "solve",
        other.to_str().unwrap(),
        "--out",
        gains_dir.to_str().unwrap(),
        "--code",
        code_dir.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let lib = std::fs::read_to_string(code_dir.join("lib.rs")).unwrap();
    assert!(
        lib.contains("pub mod paper_ellipse;\npub mod paper_line;\n"),
        "{lib}"
    );
}

#[test]
fn no_code_writes_only_the_gains() {
    let dir = tempfile::tempdir().unwrap();
    let code_dir = dir.path().join("src");
    let run = synth(&[
        "solve",
        root().join("specs/paper_line.toml").to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
        "--no-code",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(dir.path().join("paper_line.gains.toml").exists());
    assert!(!code_dir.exists());
}

fn rustfmt_clean(text: &str) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("module.rs");
    std::fs::write(&path, text).unwrap();
    let out = Command::new("rustfmt")
        .args(["--edition", "2024", "--check"])
        .arg(&path)
        .output()
        .map_err(|e| format!("cannot run rustfmt: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stdout).into_owned())
    }
}

#[test]
fn shipped_modules_are_rustfmt_clean_as_rendered() {
    for (name, module) in every_module() {
        rustfmt_clean(&module).unwrap_or_else(|d| panic!("{name}: rustfmt would change:\n{d}"));
    }
}

/// A partition-form variable with `n` terms on `[lo, hi]`.
fn variable(n: usize, lo: f64, hi: f64, width: f64) -> Variable {
    let values: Vec<f64> = (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n.max(2) - 1) as f64)
        .collect();
    let edge = |k: usize| Sigmoid {
        at: (values[k] + values[k + 1]) / 2.0,
        width,
    };
    let terms = (0..n)
        .map(|k| Term {
            rise: (k > 0).then(|| edge(k - 1)),
            fall: (k + 1 < n).then(|| edge(k)),
        })
        .collect();
    Variable { values, terms }
}

fn random_controller(terms: [usize; 3], scale: f64, float: Float, with_g: bool) -> Controller {
    random_controller_ff(terms, scale, float, with_g, false)
}

/// [`random_controller`], with a feedforward `L_j` when `ff` (the P law in f32 and f64).
fn random_controller_ff(
    terms: [usize; 3],
    scale: f64,
    float: Float,
    with_g: bool,
    ff: bool,
) -> Controller {
    let vars = [
        variable(terms[0], 0.015, 0.075, 0.0045),
        // Narrow sigmoids only for floats: the integer generator refuses widths its
        // position unit cannot resolve.
        variable(
            terms[1],
            -0.075,
            0.075,
            0.0075
                * if float == Float::Fixed {
                    1.0
                } else {
                    scale.min(1.0)
                },
        ),
        variable(terms[2], -1e-3, 0.15, 0.01),
    ];
    let rules = terms.iter().product::<usize>();
    let mut k = 0.0f64;
    let mut next = || {
        k += 1.0;
        scale
            * (k * 0.618_033_988_749_894_9).fract()
            * if (k as u64).is_multiple_of(3) {
                -1.0
            } else {
                1.0
            }
    };
    let mut mat = || {
        [
            [next(), next(), next()],
            [next(), next(), next()],
            [next(), next(), next()],
        ]
    };
    let f: Vec<_> = (0..rules).map(|_| mat()).collect();
    let g: Vec<_> = (0..rules)
        .map(|_| if with_g { mat() } else { [[0.0; 3]; 3] })
        .collect();
    let b: Vec<_> = (0..rules).map(|_| mat()).collect();
    Controller {
        name: "random_design".into(),
        description: "A random design\nover two lines".into(),
        spec_file: "specs/random_design.toml".into(),
        spec_sha256: "0".repeat(64),
        gains_file: "generated/gains/random_design.gains.toml".into(),
        command: "synth solve specs/random_design.toml".into(),
        arcsynth_version: "0.1.0".into(),
        float,
        workspace: [[0.015, 0.075], [-0.075, 0.075], [0.015, 0.15]],
        points: (0..rules).map(|j| [0.01 * j as f64, -0.02, 0.1]).collect(),
        variables: vars,
        f,
        g,
        l: if ff && float != Float::Fixed {
            (0..rules)
                .map(|_| {
                    [
                        vec![next() * 1e-3],
                        vec![next() * 1e-3],
                        vec![next() * 1e-3],
                    ]
                })
                .collect()
        } else {
            Vec::new()
        },
        local_models: b,
        a_r: if with_g {
            [[-0.1, 1.0, 0.0], [-1.0, -0.1, 0.0], [0.0, 0.0, -0.5]]
        } else {
            [[0.0; 3]; 3]
        },
        b_r: [vec![next()], vec![next()], vec![next()]],
        sigma: [0.1, 0.1],
        eps: [1e-3, 1e-3],
        margin: 0.0189,
        rendered_check: "The gains as rendered */ were checked.".into(),
        integral: None,
        // Both sides of every contract switch: a rate, a clamp and a bound with G, none
        // without.
        contract: codegen::Contract {
            period: with_g.then_some(1.0 / 30.0),
            limit: with_g.then_some([0.3, 0.25, 1e3 * scale]),
            bound: with_g.then(|| codegen::CommandBound {
                speed: [0.29, 0.2, 1e-9],
                x: vec![
                    vec![101.0, -1.0, 0.0],
                    vec![-1.0, 100.0, 0.0],
                    vec![0.0, 0.0, 1e4],
                ],
                level: 2.5e-7,
                initial_error: 0.005,
                invariance: "assumed".into(),
            }),
            tendon_angles_deg: [90.0, 210.5, -30.0],
            tendon_radius: 0.005,
            reference_initial: [0.06, 0.06, 0.03],
            schedule: vec![(0.0, vec![1.0]), (60.0, vec![-0.5]), (1e5, vec![0.0])],
        },
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any number of terms per variable (so short and long arrays), any magnitude of
    /// numbers, every number type, with and without feedforward: rustfmt leaves the output
    /// as it is.
    #[test]
    fn rendered_modules_are_rustfmt_clean(
        tx in 1usize..7, ty in 1usize..13, tz in 1usize..4,
        exp in -12i32..7, float in 0usize..3, with_g in any::<bool>(), ff in any::<bool>(),
    ) {
        let float = [Float::F32, Float::F64, Float::Fixed][float];
        let c = random_controller_ff([tx, ty, tz], 10f64.powi(exp), float, with_g, ff);
        let text = codegen::render_module(&c).unwrap();
        prop_assert!(rustfmt_clean(&text).is_ok(), "{:?}\n{}", rustfmt_clean(&text), text);
        prop_assert_eq!(codegen::render_module(&c).unwrap(), text, "deterministic");
    }
}

#[test]
fn the_renderer_refuses_inconsistent_data() {
    let mut c = random_controller([2, 3, 1], 1.0, Float::F64, false);
    c.f.pop();
    assert!(codegen::render_module(&c).is_err());
    let mut c = random_controller([2, 3, 1], 1.0, Float::F32, false);
    c.f[0][0][0] = 1e300; // not an f32
    assert!(codegen::render_module(&c).is_err());
    let mut c = random_controller([2, 3, 1], 1.0, Float::F64, false);
    c.f[0][0][0] = f64::NAN;
    assert!(codegen::render_module(&c).is_err());
    let mut c = random_controller([2, 3, 1], 1.0, Float::F64, false);
    c.name = "Not-A-Module".into();
    assert!(codegen::render_module(&c).is_err());
}

fn c_compiles(c: &Controller) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    let m = codegen::render_c(c).map_err(|e| e.to_string())?;
    std::fs::write(dir.path().join(format!("{}.h", c.name)), m.header).unwrap();
    let src = dir.path().join(format!("{}.c", c.name));
    std::fs::write(&src, m.source).unwrap();
    let mut cmd = Command::new("gcc");
    cmd.args([
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-ffreestanding",
        "-c",
    ]);
    if c.float != Float::F64 {
        cmd.args(["-Wconversion", "-Wdouble-promotion"]);
    }
    let out = cmd
        .arg(&src)
        .arg("-o")
        .arg(dir.path().join("m.o"))
        .output()
        .map_err(|e| e.to_string())?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The C rendering of any such design compiles with every warning an error; a
    /// description or path that tries to close the comment stays inside it.
    #[test]
    fn rendered_c_compiles_cleanly(
        tx in 1usize..5, ty in 1usize..6, tz in 1usize..4,
        exp in -6i32..3, float in 0usize..3, with_g in any::<bool>(), ff in any::<bool>(),
    ) {
        let float = [Float::F32, Float::F64, Float::Fixed][float];
        let mut c = random_controller_ff([tx, ty, tz], 10f64.powi(exp), float, with_g, ff);
        c.description = "ends a comment */ int evil; /* and a trigraph ??/".into();
        c.spec_file = "specs/a*/b.toml".into();
        prop_assert!(c_compiles(&c).is_ok(), "{:?}", c_compiles(&c));
    }
}

/// Each gains file's `[certificate.rendered]` (which the module headers repeat) is what the
/// independent check finds again for the gains as the module holds them, with the file's
/// `X` and the spec's levels: the record cannot claim more than is checked.
#[test]
fn the_rendered_checks_the_headers_state_are_true() {
    for file in shipped_specs() {
        let spec = Spec::load(&file).unwrap();
        let path = root().join(format!("generated/gains/{}.gains.toml", spec.name));
        let gains = GainsFile::load_for(&path, &spec).unwrap();
        let cert = gains.certificate.as_ref().unwrap();
        let problem = synth::synthesis::judged_problem(&spec, cert.decay_rate);
        let again = synth::gains::RenderedCheck::of(
            &spec,
            &problem,
            &cert.x,
            (&gains.f(), &gains.k(), &gains.g()),
        )
        .unwrap();
        let recorded = cert
            .rendered
            .as_ref()
            .expect("a [certificate.rendered] record");
        assert_eq!(
            recorded.precision,
            spec.output.float.name(),
            "{}",
            spec.name
        );
        assert_eq!(recorded.certified, again.certified, "{}", spec.name);
        assert!(
            (recorded.margin - again.margin).abs() <= 1e-12 * again.margin.abs().max(1.0),
            "{}: recorded {} vs {}",
            spec.name,
            recorded.margin,
            again.margin
        );
        assert_eq!(recorded.error_bound, again.error_bound, "{}", spec.name);
        assert!(
            recorded.certified,
            "{}: the module's gains must be certified",
            spec.name
        );
    }
}

#[test]
fn solve_writes_the_c_module_where_asked() {
    // paper_line sets output.c = true: with --out, the C module lands beside the gains.
    let spec = root().join("specs/paper_line.toml");
    let spec_arg = spec.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = synth(&["solve", spec_arg, "--out", out.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    for f in [
        "paper_line.gains.toml",
        "paper_line.rs",
        "paper_line.h",
        "paper_line.c",
    ] {
        assert!(out.join(f).exists(), "{f} in {}", run.stdout);
    }
    // What it wrote is what its gains file renders.
    let s = Spec::load(&spec).unwrap();
    let gains_path = out.join("paper_line.gains.toml");
    let gains = GainsFile::load_for(&gains_path, &s).unwrap();
    let c = emit::controller(
        &s,
        spec_arg,
        &gains,
        gains_path.to_str().unwrap(),
        &format!("synth solve {spec_arg}"),
    );
    let m = codegen::render_c(&c).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("paper_line.h")).unwrap(),
        m.header
    );
    assert_eq!(
        std::fs::read_to_string(out.join("paper_line.c")).unwrap(),
        m.source
    );
    // --c chooses the folder, for any spec; --no-code writes no code at all.
    let cdir = dir.path().join("c");
    let other = root().join("specs/paper_ellipse.toml");
    let run = synth(&[
        "solve",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--c",
        cdir.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(cdir.join("paper_ellipse.h").exists() && cdir.join("paper_ellipse.c").exists());
    let bare = dir.path().join("bare");
    let run = synth(&[
        "solve",
        spec_arg,
        "--out",
        bare.to_str().unwrap(),
        "--no-code",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(!bare.join("paper_line.h").exists() && !bare.join("paper_line.rs").exists());
    let both = synth(&[
        "solve",
        spec_arg,
        "--no-code",
        "--c",
        cdir.to_str().unwrap(),
    ]);
    assert_eq!(both.code, synth::exit::USAGE, "{}", both.stderr);
}
