//! Generated code always builds, whatever the spec names it and says about it.
//!
//! A corpus of module names (prefixes of one another, C keywords, libc names) and
//! descriptions (comment closers, runs of `?`, backticks and code fences, newlines,
//! Markdown and HTML), rendered in every flavour of module (P in f32, PI in f64 with a
//! tendon-speed limit, PI in f32 without one and with `A_r = 0`, f64 with `G_j`, integers
//! only): every C module compiles freestanding with `gcc -std=c99 -Wall -Wextra -Werror
//! -pedantic -Wconversion -Wdouble-promotion`, all of them link into one program whose
//! main includes every header, and every Rust module builds in one crate with warnings
//! denied and passes `cargo test --doc` (no description opens a code block).

use std::path::Path;
use std::process::Command;

use arcsynth_tests::root;
use codegen::Controller;
use synth::gains::GainsFile;
use synth::spec::{FloatType, Spec};

/// Module names: valid ones (refused ones are the spec validation's business, tested in
/// bad_specs.rs), several of them prefixes of the others and of the modules' own symbols.
const NAMES: [&str; 12] = [
    "arm",
    "arm_in",
    "arm_state",
    "arm_fault",
    "a",
    "a_r",
    "exp",
    "printf",
    "memcpy",
    "int",
    "double",
    "real",
];

/// Descriptions that a careless renderer turns into code.
const DESCRIPTIONS: [&str; 9] = [
    "closes a comment */ and opens one /* here",
    "trigraph at end ???/",
    "four ????= and two ??( trigraphs",
    "a fence\n```rust\nfn main() { compile_error!(\"ran\"); }\n```\nafter it",
    "```",
    "inline `code` and a [link] and <b>html</b> and a back\\slash",
    "line one\nline two\r\n\tthree",
    "*/ int injected(void) { return 1; } /*",
    "ends with a backslash \\",
];

/// A shipped design's controller, in `float`, with the spec file and gains named as a
/// solve would name them.
fn controller(name: &str, float: FloatType) -> Controller {
    let mut spec = Spec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
    let gains = GainsFile::load_for(
        &root().join(format!("generated/gains/{name}.gains.toml")),
        &spec,
    )
    .unwrap();
    spec.output.float = float;
    synth::emit::controller(&spec, "specs/x.toml", &gains, "x.gains.toml", "synth solve")
}

/// The flavours, each with the suffix its module names get (so that names stay unique in
/// one program) and whether the strict conversion warnings apply (f32 and integers).
fn flavours() -> Vec<(&'static str, Controller, bool)> {
    let mut pi_no_limit = controller("prototype_realistic_pi", FloatType::F32);
    pi_no_limit.contract.limit = None;
    assert!(
        pi_no_limit.g.iter().flatten().flatten().all(|v| *v == 0.0),
        "A_r = 0: no G_j"
    );
    vec![
        ("", controller("firmware_line", FloatType::F32), true),
        ("_pi", controller("firmware_line_pi", FloatType::F64), false),
        ("_pi_free", pi_no_limit, true),
        ("_ff", controller("paper_ellipse", FloatType::F64), false),
        (
            "_fixed",
            controller("firmware_line_fixed", FloatType::Fixed),
            true,
        ),
    ]
}

fn run(program: &str, args: &[&str], dir: &Path) -> String {
    let out = Command::new(program)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {program}: {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "{program} {}:\n{text}",
        args.join(" ")
    );
    text
}

/// Every module of the corpus: (name, controller with that name and a description).
fn corpus() -> Vec<(String, Controller, bool)> {
    let mut modules = Vec::new();
    for (k, name) in NAMES.iter().enumerate() {
        for (j, (suffix, base, strict)) in flavours().into_iter().enumerate() {
            let mut c = base;
            c.name = format!("{name}{suffix}");
            c.description = DESCRIPTIONS[(k + j) % DESCRIPTIONS.len()].to_string();
            c.spec_file = format!("specs/{}\n*/ x /*.toml", c.name);
            modules.push((c.name.clone(), c, strict));
        }
    }
    modules
}

#[test]
fn every_c_module_compiles_strictly_and_all_link_into_one_program() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let modules = corpus();
    let mut objects = Vec::new();
    let mut main = String::from("/* Every header of the corpus in one translation unit. */\n");
    for (name, c, strict) in &modules {
        assert!(codegen::is_module_name(name), "{name}");
        let m = codegen::render_c(c).unwrap_or_else(|e| panic!("{name}: {e}"));
        std::fs::write(d.join(format!("{name}.h")), m.header).unwrap();
        std::fs::write(d.join(format!("{name}.c")), m.source).unwrap();
        let mut args = vec!["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"];
        if *strict {
            args.extend(["-Wconversion", "-Wdouble-promotion", "-Wshadow"]);
        }
        let (src, obj) = (format!("{name}.c"), format!("{name}.o"));
        args.extend([
            "-ffreestanding",
            "-ffp-contract=off",
            "-O1",
            "-I.",
            "-c",
            &src,
            "-o",
            &obj,
        ]);
        run("gcc", &args, d);
        objects.push(obj);
        main.push_str(&format!("#include \"{name}.h\"\n"));
    }
    main.push_str("int main(void) { return 0; }\n");
    std::fs::write(d.join("main.c"), main).unwrap();
    let mut args = vec![
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-I.",
        "main.c",
    ];
    args.extend(objects.iter().map(String::as_str));
    args.extend(["-o", "all", "-lm"]);
    run("gcc", &args, d);
    run(&d.join("all").display().to_string(), &[], d);
}

/// Lines that open or close a fenced code block in a module's docs.
fn fences(text: &str) -> usize {
    text.lines()
        .filter(|l| {
            let t = l.trim_start();
            t.starts_with("//! ```") || t.starts_with("/// ```")
        })
        .count()
}

#[test]
fn every_rust_module_builds_and_passes_its_doctests() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("src")).unwrap();
    let mut lib = String::from(
        "//! The corpus.\n#![no_std]\n#![forbid(unsafe_code)]\n#![deny(warnings, missing_docs)]\n",
    );
    for (name, c, _) in corpus() {
        let text = codegen::render_module(&c).unwrap_or_else(|e| panic!("{name}: {e}"));
        // The description opens no code block: as many fences as with a plain one.
        let mut plain = c.clone();
        plain.description = "A plain description.".into();
        let want = fences(&codegen::render_module(&plain).unwrap());
        assert_eq!(
            fences(&text),
            want,
            "{name}: {:?} opened a code block",
            c.description
        );
        std::fs::write(d.join("src").join(format!("{name}.rs")), &text).unwrap();
        lib.push_str(&format!("pub mod {name};\n"));
    }
    std::fs::write(d.join("src/lib.rs"), lib).unwrap();
    // The crate is named as the real one, so that the modules' examples
    // (`use generated::<name>`) run against the corpus.
    std::fs::write(
        d.join("Cargo.toml"),
        "[package]\nname = \"generated\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[workspace]\n",
    )
    .unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = run(&cargo, &["test", "--doc", "--offline", "--quiet"], d);
    assert!(out.contains("test result: ok"), "{out}");
}
