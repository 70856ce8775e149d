//! The feedforward of the reference input (docs/synthesis.md, "Feedforward"): `L_j` fitted
//! along the spec's reference, every condition imposed and checked with it, and the ramp's
//! lag it removes. The design under test is `firmware_line_mode`'s (40 Hz, the model-error
//! polytope, the 0.3 m/s tendon limit on the ellipsoid, poles within 12 1/s) on its 5^3 grid,
//! with and without `feedforward = true`.

use arcsynth_tests::{spec, synth, temp_spec};
use synth::exit;

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// `firmware_line_mode.toml` certified on its grid (one solve, no proof) and with its mode
/// range on the fuzzy model (no grid, no proof of the mode), named `name`, with `extra` added
/// to `[synthesis]`.
fn line_spec(name: &str, extra: &str) -> String {
    let src = std::fs::read_to_string(spec("firmware_line_mode.toml")).unwrap();
    src.replace(
        "name = \"firmware_line_mode\"",
        &format!("name = \"{name}\""),
    )
    .replace("robust = \"proved\"", "robust = \"grid\"")
    .replace("grid = 2\nprove = true\n", "")
    .replace(
        "max_bandwidth = 12.0",
        &format!("max_bandwidth = 12.0\n{extra}"),
    )
}

/// `text` without its `[synthesis.mode]` table.
fn without_mode(text: &str) -> String {
    let (start, end) = (
        text.find("[synthesis.mode]").unwrap(),
        text.find("[simulation]").unwrap(),
    );
    format!("{}{}", &text[..start], &text[end..])
}

/// Solves `text` into `dir` (gains only) and returns the spec's and the gains' paths.
fn solve(
    dir: &tempfile::TempDir,
    name: &str,
    text: &str,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let path = temp_spec(dir, &format!("{name}.toml"), text);
    let run = synth(&["solve", s(&path), "--out", s(dir.path()), "--no-code"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    (path, dir.path().join(format!("{name}.gains.toml")))
}

/// The tracking error (m) at `t` of a `synth simulate --csv` run.
fn error_at(csv: &std::path::Path, t: f64) -> f64 {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ct, cx, cr) = (col("t"), col("x"), col("x_r"));
    let row: Vec<f64> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .min_by(|a, b| (a[ct] - t).abs().total_cmp(&(b[ct] - t).abs()))
        .unwrap();
    (0..3)
        .map(|k| (row[cx + k] - row[cr + k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// `synth simulate` at 40 Hz with `extra`: the JSON outcome and the error at t = 59 s.
fn run(
    dir: &tempfile::TempDir,
    (path, gains): (&std::path::Path, &std::path::Path),
    extra: &[&str],
) -> (serde_json::Value, f64) {
    let csv = dir.path().join("run.csv");
    let mut args = vec![
        "simulate",
        s(path),
        "--gains",
        s(gains),
        "--rate",
        "40",
        "--json",
        "--csv",
        s(&csv),
    ];
    args.extend_from_slice(extra);
    let r = synth(&args);
    assert_eq!(r.code, exit::OK, "{}", r.stderr);
    (
        serde_json::from_str(&r.stdout).unwrap(),
        error_at(&csv, 59.0),
    )
}

#[test]
fn the_feedforward_cuts_the_ramps_lag_tenfold_on_the_kinematic_plant_and_with_the_mode() {
    let dir = tempfile::tempdir().unwrap();
    let with = solve(&dir, "line_ff", &line_spec("line_ff", "feedforward = true"));
    let without = solve(&dir, "line_plain", &line_spec("line_plain", ""));
    let file = std::fs::read_to_string(&with.1).unwrap();
    assert!(file.contains("L = "), "the gains file records L_j:\n{file}");
    // Certified with the mode too: every mode in 6 to 12 Hz at 0.2 to 1, the reference's
    // channel B_r - B L in the commanded pose's rows.
    let gains: toml::Table = toml::from_str(&file).unwrap();
    let mode = &gains["certificate"]["mode"];
    assert!(mode["margin"].as_float().unwrap() > 0.0, "{mode}");
    assert_eq!(
        gains["certificate"]["envelope_invariance"].as_str(),
        Some("checked")
    );
    let mut report = Vec::new();
    // The exact kinematics (no model error), without and with the spec's 7-Hz mode.
    for plant in [
        &["--model-error", "0", "--no-dynamics"][..],
        &["--model-error", "0"][..],
    ] {
        let (a, lag_ff) = run(&dir, (&with.0, &with.1), plant);
        let (b, lag) = run(&dir, (&without.0, &without.1), plant);
        report.push(format!(
            "{plant:?}: {lag:.4e} m without, {lag_ff:.4e} m with ({:.1} x)",
            lag / lag_ff
        ));
        assert!(lag >= 10.0 * lag_ff, "{report:?}");
        for v in [&a, &b] {
            assert!(
                v["left_workspace_at"].is_null() && v["stopped"].is_null(),
                "{v}"
            );
            assert!(v["final_error"].as_f64().unwrap() < 1e-3, "{v}");
        }
    }
    // With the spec's model error (dJ = 0.2 in every entry) and its mode the design still
    // tracks the line, ends within 1 mm, and keeps the tendons within the certified bound.
    let (v, lag_ff) = run(&dir, (&with.0, &with.1), &[]);
    let (_, lag) = run(&dir, (&without.0, &without.1), &[]);
    assert!(lag_ff < lag, "{lag_ff} >= {lag}");
    assert!(v["final_error"].as_f64().unwrap() < 1e-3, "{v}");
    let bound = gains["certificate"]["rendered"]["tendon_bound"]
        .as_array()
        .unwrap();
    let top = bound
        .iter()
        .map(|b| b.as_float().unwrap())
        .fold(0.0, f64::max);
    assert!(
        v["max_tendon_speed"].as_f64().unwrap() <= top,
        "{v} above {top}"
    );
    eprintln!("{report:#?}; with the model error {lag:.4e} m without, {lag_ff:.4e} m with");
}

#[test]
fn certify_judges_the_files_feedforward_and_refuses_a_missing_one() {
    let dir = tempfile::tempdir().unwrap();
    let (path, gains) = solve(&dir, "line_ff", &line_spec("line_ff", "feedforward = true"));
    let ok = synth(&["certify", s(&path), "--gains", s(&gains)]);
    assert_eq!(ok.code, exit::OK, "{}", ok.stderr);
    let text = std::fs::read_to_string(&gains).unwrap();
    let mut file: toml::Table = toml::from_str(&text).unwrap();
    // L_j ten times larger: the same F_j and X no longer hold the tendon limit and the
    // invariance (the file's X is the witness), so the gains are not certified.
    for rule in file["rule"].as_array_mut().unwrap() {
        for row in rule["L"].as_array_mut().unwrap() {
            for v in row.as_array_mut().unwrap() {
                *v = toml::Value::Float(v.as_float().unwrap() * 10.0);
            }
        }
    }
    let bad = dir.path().join("tampered.gains.toml");
    std::fs::write(&bad, toml::to_string(&file).unwrap()).unwrap();
    let r = synth(&["certify", s(&path), "--gains", s(&bad)]);
    assert_eq!(r.code, exit::NOT_CERTIFIED, "{}", r.stderr);
    // A file without L for a spec that feeds r forward: refused, naming the field.
    let stripped: String = text
        .lines()
        .filter(|l| !l.starts_with("L = "))
        .collect::<Vec<_>>()
        .join("\n");
    let none = dir.path().join("stripped.gains.toml");
    std::fs::write(&none, stripped).unwrap();
    let r = synth(&["certify", s(&path), "--gains", s(&none)]);
    assert_eq!(r.code, exit::INVALID_SPEC, "{}", r.stderr);
    assert!(r.stderr.contains("rule[0].L"), "{}", r.stderr);
}

#[test]
fn what_the_feedforward_does_not_combine_with_yet_is_refused_at_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let base = line_spec("line_ff", "feedforward = true");
    let cases = [
        (
            without_mode(&base)
                .replace("robust = \"grid\"", "robust = \"proved\"")
                .replace(
                    "certify_grid = 5",
                    "certify_grid = 5\nmodel_error_bound = 0.01",
                ),
            "synthesis.feedforward",
            "prover",
        ),
        (
            base.replace("float = \"f32\"", "float = \"fixed\""),
            "output.float",
            "integer",
        ),
        (
            base.replace(
                "sample_rate_hz = 40.0",
                "sample_rate_hz = 40.0\nintegral = true",
            ),
            "synthesis.feedforward",
            "integral",
        ),
    ];
    for (k, (text, field, word)) in cases.iter().enumerate() {
        let path = temp_spec(&dir, &format!("bad{k}.toml"), text);
        let r = synth(&["check", s(&path)]);
        assert_eq!(r.code, exit::INVALID_SPEC, "case {k}: {}", r.stderr);
        assert!(
            r.stderr.contains(field) && r.stderr.contains(word),
            "case {k}: {}",
            r.stderr
        );
    }
}

/// Inputs for the module tests: tips and references about the line, and `r` of both signs.
fn inputs() -> Vec<([f64; 3], [f64; 3], f64)> {
    (0..64)
        .map(|k| {
            let t = f64::from(k) / 64.0;
            let eta = [0.06 - 0.03 * t, 0.06 - 0.12 * t, 0.03 + 0.1 * t];
            let eta_r = [
                eta[0] + 1e-3 * (7.0 * t).sin(),
                eta[1] - 2e-3 * t,
                eta[2] + 5e-4,
            ];
            (eta, eta_r, if k % 3 == 0 { -1.0 } else { 1.0 - t })
        })
        .collect()
}

fn lines(
    values: &[([f64; 3], [f64; 3], f64)],
    f: impl Fn(&([f64; 3], [f64; 3], f64)) -> String,
) -> String {
    values.iter().map(f).collect::<Vec<_>>().join(",\n")
}

/// Runs `cmd`, panicking with its output unless it succeeds; returns stdout.
fn checked(cmd: &mut std::process::Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?}\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn parse(text: &str) -> Vec<[f64; 3]> {
    text.lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

#[test]
fn the_generated_modules_feed_r_forward_as_the_law_does() {
    use std::process::Command;
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(
        &dir,
        "line_ff.toml",
        &line_spec("line_ff", "feedforward = true"),
    );
    let (code, c) = (dir.path().join("code"), dir.path().join("c"));
    let run = synth(&[
        "solve",
        s(&path),
        "--out",
        s(dir.path()),
        "--code",
        s(&code),
        "--c",
        s(&c),
    ]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let module = std::fs::read_to_string(code.join("line_ff.rs")).unwrap();
    assert!(
        module.contains("pub const ABI_VERSION: u32 = 2;"),
        "the signature with r is ABI 2"
    );
    assert!(module.contains("pub const L: [[[Real; REFERENCE_INPUTS]; 3]; RULES]"));
    // The module as a no_std library under the generated crate's lints.
    let lib = dir.path().join("lib.rs");
    std::fs::write(&lib, "//! The module alone.\n#![no_std]\n#![forbid(unsafe_code)]\n#![deny(missing_docs)]\n#[path = \"code/line_ff.rs\"]\npub mod line_ff;\n").unwrap();
    checked(
        Command::new("clippy-driver")
            .args([
                "--edition",
                "2024",
                "--crate-type",
                "lib",
                "-D",
                "warnings",
                "-D",
                "clippy::indexing_slicing",
                "-D",
                "clippy::panic",
                "-D",
                "clippy::unwrap_used",
                "-D",
                "clippy::expect_used",
                "--out-dir",
            ])
            .arg(dir.path())
            .arg(&lib),
    );
    let values = inputs();
    let rust = run_rust(dir.path(), &values);
    let cout = run_c(dir.path(), &c, &values);
    // Against the law in f64 (synth's controller, clamped as the module clamps).
    let spec = synth::spec::Spec::load(&path).unwrap();
    let gains =
        synth::gains::GainsFile::load_for(&dir.path().join("line_ff.gains.toml"), &spec).unwrap();
    let law = synth::controller::FuzzyController::new(spec.model.rules.clone(), &gains);
    let limit = spec.synthesis.max_tendon_speed;
    let (mut worst, mut largest_ff) = (0.0f64, 0.0f64);
    for (k, (eta, eta_r, r)) in values.iter().enumerate() {
        let f32s = |v: &[f64; 3]| v.map(|x| f64::from(x as f32));
        let want = synth::controller::clamp(
            law.control(&f32s(eta), &f32s(eta_r), &[f64::from(*r as f32)]),
            limit.as_ref(),
        );
        let ff = law.feedforward(&f32s(eta), &[f64::from(*r as f32)]);
        let scale = want.iter().chain(&ff).fold(1e-6f64, |m, v| m.max(v.abs()));
        for i in 0..3 {
            worst = worst.max((rust[k][i] - want[i]).abs() / scale);
            assert!(
                (rust[k][i] - want[i]).abs() <= 1e-5 * scale,
                "rust {k}: {:?} vs {want:?}",
                rust[k]
            );
            assert!(
                (cout[k][i] - want[i]).abs() <= 1e-5 * scale,
                "C {k}: {:?} vs {want:?}",
                cout[k]
            );
        }
        largest_ff = ff.iter().fold(largest_ff, |m, v| m.max(v.abs()));
    }
    // The feedforward acts (about 2.5 mm/s per unit of r on this line).
    assert!(largest_ff > 1e-3, "{largest_ff}");
    eprintln!("largest difference from the f64 law, relative: {worst:.2e}");
}

/// The generated Rust module under `dir/code`, run on `values` by a harness.
fn run_rust(dir: &std::path::Path, values: &[([f64; 3], [f64; 3], f64)]) -> Vec<[f64; 3]> {
    use std::process::Command;
    // The Rust module, run.
    let rust_main = format!(
        "#[path = \"code/line_ff.rs\"]\n#[allow(dead_code)]\nmod ctl;\nconst IN: &[([f32; 3], [f32; 3], f32)] = &[\n{}];\nfn main() {{\n    for (eta, eta_r, r) in IN {{\n        let u = ctl::control(eta, eta_r, &[*r]);\n        println!(\"{{:e}} {{:e}} {{:e}}\", u[0], u[1], u[2]);\n    }}\n}}\n",
        lines(values, |(e, er, r)| format!(
            "([{:?}, {:?}, {:?}], [{:?}, {:?}, {:?}], {:?})",
            e[0] as f32,
            e[1] as f32,
            e[2] as f32,
            er[0] as f32,
            er[1] as f32,
            er[2] as f32,
            *r as f32
        ))
    );
    let main = dir.join("main.rs");
    std::fs::write(&main, rust_main).unwrap();
    let bin = dir.join("rust_run");
    checked(
        Command::new("rustc")
            .args(["--edition", "2024", "-O", "-D", "warnings", "-o"])
            .arg(&bin)
            .arg(&main),
    );
    parse(&checked(&mut Command::new(&bin)))
}

/// The generated C module in `c`, compiled with the strict flags and run on `values`.
fn run_c(
    dir: &std::path::Path,
    c: &std::path::Path,
    values: &[([f64; 3], [f64; 3], f64)],
) -> Vec<[f64; 3]> {
    use std::process::Command;
    // The C module, with the strict flags, run.
    let c_main = format!(
        "#include <stdio.h>\n#include \"line_ff.h\"\nstatic const float IN[][7] = {{\n{}}};\nint main(void)\n{{\n    size_t k;\n    for (k = 0; k < sizeof IN / sizeof IN[0]; k++) {{\n        float u[3];\n        float r[1];\n        r[0] = IN[k][6];\n        if (line_ff_control(&IN[k][0], &IN[k][3], r, u) != LINE_FF_OK) {{\n            return 1;\n        }}\n        printf(\"%.9e %.9e %.9e\\n\", (double)u[0], (double)u[1], (double)u[2]);\n    }}\n    return 0;\n}}\n",
        lines(values, |(e, er, r)| format!(
            "{{{:e}f, {:e}f, {:e}f, {:e}f, {:e}f, {:e}f, {:e}f}}",
            e[0] as f32,
            e[1] as f32,
            e[2] as f32,
            er[0] as f32,
            er[1] as f32,
            er[2] as f32,
            *r as f32
        ))
    );
    std::fs::write(c.join("main.c"), c_main).unwrap();
    let cbin = dir.join("c_run");
    checked(
        Command::new("gcc")
            .args([
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-Wconversion",
                "-Wdouble-promotion",
                "-O2",
                "-I",
            ])
            .arg(c)
            .arg(c.join("line_ff.c"))
            .arg(c.join("main.c"))
            .arg("-lm")
            .arg("-o")
            .arg(&cbin),
    );
    parse(&checked(&mut Command::new(&cbin)))
}

#[test]
fn the_prover_covers_the_feedforward_and_finds_a_wrong_one() {
    let dir = tempfile::tempdir().unwrap();
    let text = line_spec("line_ff", "feedforward = true")
        .replace("robust = \"grid\"", "robust = \"proved\"");
    let (path, gains) = solve(&dir, "line_ff", &text);
    let file: toml::Table = toml::from_str(&std::fs::read_to_string(&gains).unwrap()).unwrap();
    let c = &file["certificate"];
    assert_eq!(c["proof"]["proved_fraction"].as_float(), Some(1.0), "{c}");
    let names: Vec<&str> = c["proof"]["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(names.contains(&synth::prove::INVARIANCE), "{names:?}");
    assert_eq!(c["envelope_invariance"].as_str(), Some("proved"));
    // L_j three times larger: the proof finds where the invariance fails.
    let text = std::fs::read_to_string(&gains).unwrap();
    let tampered: String = text
        .lines()
        .map(|l| match l.strip_prefix("L = ") {
            Some(rest) => {
                let v: Vec<Vec<f64>> = toml::from_str::<toml::Table>(&format!("v = {rest}"))
                    .unwrap()["v"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|row| {
                        row.as_array()
                            .unwrap()
                            .iter()
                            .map(|x| 3.0 * x.as_float().unwrap())
                            .collect()
                    })
                    .collect();
                format!("L = {v:?}")
            }
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let bad = dir.path().join("tampered.gains.toml");
    std::fs::write(&bad, tampered).unwrap();
    let r = synth(&["certify", s(&path), "--gains", s(&bad), "--prove"]);
    assert_eq!(r.code, exit::NOT_CERTIFIED, "{}", r.stderr);
    let out = format!("{}{}", r.stdout, r.stderr);
    assert!(
        out.contains("counterexample: the ellipsoid's invariance"),
        "{out}"
    );
}
