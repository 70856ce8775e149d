//! The modules of any arm (`codegen::arm`, written by `synth solve` of a `[[section]]`
//! spec): the Rust and C modules of a four-tendon catheter and of a two-section arm, in f32
//! and f64, built with warnings denied, give bit-identical commands and faults for the same
//! inputs; their commands follow the law of the gains file, evaluated here in f64 with the
//! arm's own inverse kinematics; a four-tendon command is consistent in f32; and a command
//! past the limits is scaled down as a whole.

use std::path::{Path, PathBuf};
use std::process::Command;

use arcsynth_tests::{SplitMix, root, synth, temp_spec};
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::spec::ArmSpec;

/// `(eta, eta_r)`.
type Pair = (Vec<f64>, Vec<f64>);

fn example(name: &str) -> String {
    std::fs::read_to_string(root().join("examples/arms").join(name)).unwrap()
}

fn run(program: &str, args: &[&str], dir: &Path, input: Option<&str>) -> String {
    use std::io::Write;
    let mut child = Command::new(program)
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {program}: {e}"));
    // Written from a thread: the child's output fills its pipe while it reads.
    let mut stdin = child.stdin.take().unwrap();
    let text = input.unwrap_or("").to_string();
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{program} {}:\n{text}{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

/// A solved arm: its spec, gains file and the folder `synth solve` wrote its modules to.
struct Solved {
    spec: ArmSpec,
    file: ArmGainsFile,
    dir: PathBuf,
    f32: bool,
}

/// `synth solve` of `source` (with `[output]` set to `float` and the C module) into a fresh
/// folder of `dir`.
fn solve(dir: &tempfile::TempDir, name: &str, source: &str, float: &str) -> Solved {
    let text = format!("{source}\n[output]\nfloat = \"{float}\"\nc = true\n");
    let path = temp_spec(dir, &format!("{name}_{float}.toml"), &text);
    let out = dir.path().join(format!("{name}_{float}"));
    let run = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, exit::OK, "{}{}", run.stdout, run.stderr);
    for file in ["rs", "h", "c"] {
        assert!(
            run.stdout.contains(&format!("{name}.{file}")),
            "{}",
            run.stdout
        );
    }
    let file: ArmGainsFile =
        toml::from_str(&std::fs::read_to_string(out.join(format!("{name}.gains.toml"))).unwrap())
            .unwrap();
    Solved {
        spec: ArmSpec::parse(&path, text).unwrap(),
        file,
        dir: out,
        f32: float == "f32",
    }
}

/// The harness's main for the Rust module `name`: a line of `2 TASK` numbers' bits in, a
/// line `code u...` out (`code` as the C module's).
fn rust_main(name: &str, integral: bool, f32: bool) -> String {
    let (real, bits) = if f32 { ("f32", "u32") } else { ("f64", "u64") };
    let call = if integral {
        "state.try_control(&eta, &eta_r)"
    } else {
        "ctl::try_control(&eta, &eta_r)"
    };
    format!(
        r#"use generated::{name} as ctl;
use std::io::BufRead;

fn main() {{
    let mut state = {state};
    let _ = &mut state;
    for line in std::io::stdin().lock().lines() {{
        let v: Vec<{real}> = line
            .unwrap()
            .split_whitespace()
            .map(|t| {real}::from_bits({bits}::from_str_radix(t, 16).unwrap()))
            .collect();
        let eta: [{real}; ctl::TASK] = v[..ctl::TASK].try_into().unwrap();
        let eta_r: [{real}; ctl::TASK] = v[ctl::TASK..].try_into().unwrap();
        let (code, u) = match {call} {{
            Ok(u) => (0, u),
            Err(f) => (
                match f {{
                    ctl::Fault::NonFiniteInput => 1,
                    ctl::Fault::Overflow => 2,
                    ctl::Fault::OutsideModel => 5,
                    #[allow(unreachable_patterns)]
                    _ => 4,
                }},
                [0.0; ctl::TENDONS],
            ),
        }};
        let u: Vec<String> = u.iter().map(|x| format!("{{:x}}", x.to_bits())).collect();
        println!("{{code}} {{}}", u.join(" "));
    }}
}}
"#,
        state = if integral { "ctl::State::new()" } else { "()" }
    )
}

/// The same harness in C, around the C module.
fn c_main(name: &str, integral: bool, f32: bool) -> String {
    let upper = name.to_uppercase();
    let (bits, fmt) = if f32 {
        ("uint32_t", "%x")
    } else {
        ("uint64_t", "%llx")
    };
    let call = if integral {
        format!("{name}_control(&state, eta, eta_r, u)")
    } else {
        format!("{name}_control(eta, eta_r, u)")
    };
    let state = if integral {
        format!("{name}_state state; {name}_state_init(&state);")
    } else {
        String::new()
    };
    format!(
        r#"#include <stdio.h>
#include <string.h>
#include "{name}.h"

static {name}_real read_one(int *ok)
{{
    unsigned long long raw = 0;
    {bits} b;
    {name}_real v;
    *ok = scanf("%llx", &raw) == 1;
    b = ({bits})raw;
    memcpy(&v, &b, sizeof v);
    return v;
}}

int main(void)
{{
    {name}_real eta[{upper}_TASK], eta_r[{upper}_TASK], u[{upper}_TENDONS];
    int ok = 1;
    size_t i;
    {state}
    for (;;) {{
        int code;
        for (i = 0; i < {upper}_TASK; i++) eta[i] = read_one(&ok);
        for (i = 0; i < {upper}_TASK; i++) eta_r[i] = read_one(&ok);
        if (!ok) break;
        code = {call};
        printf("%d", code);
        for (i = 0; i < {upper}_TENDONS; i++) {{
            {bits} b;
            memcpy(&b, &u[i], sizeof b);
            printf(" {fmt}", ({cast})b);
        }}
        printf("\n");
    }}
    return 0;
}}
"#,
        cast = if f32 {
            "unsigned"
        } else {
            "unsigned long long"
        }
    )
}

/// Builds both harnesses of `s` (Rust with warnings denied, C freestanding with every
/// warning an error) and returns their outputs for `input`.
fn run_both(s: &Solved, input: &str) -> (String, String) {
    let name = &s.spec.name;
    let integral = s.spec.synthesis.integral;
    let d = &s.dir;
    std::fs::create_dir_all(d.join("crate/src/bin")).unwrap();
    std::fs::copy(
        d.join(format!("{name}.rs")),
        d.join(format!("crate/src/{name}.rs")),
    )
    .unwrap();
    std::fs::copy(d.join("lib.rs"), d.join("crate/src/lib.rs")).unwrap();
    std::fs::write(
        d.join("crate/src/bin/harness.rs"),
        rust_main(name, integral, s.f32),
    )
    .unwrap();
    std::fs::write(
        d.join("crate/Cargo.toml"),
        "[package]\nname = \"generated\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[workspace]\n\n[profile.release]\ndebug = false\n",
    )
    .unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let crate_dir = d.join("crate");
    // The module's doc example runs too.
    let doc = Command::new(&cargo)
        .args(["test", "--doc", "--offline", "--quiet"])
        .env("RUSTFLAGS", "-D warnings")
        .env("RUSTDOCFLAGS", "-D warnings")
        .current_dir(&crate_dir)
        .output()
        .unwrap();
    assert!(
        doc.status.success(),
        "{}",
        String::from_utf8_lossy(&doc.stderr)
    );
    let rust = run(
        &cargo,
        &[
            "run",
            "--release",
            "--offline",
            "--quiet",
            "--bin",
            "harness",
        ],
        &crate_dir,
        Some(input),
    );
    let mut flags = vec![
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-Wshadow",
    ];
    if s.f32 {
        flags.extend(["-Wconversion", "-Wdouble-promotion"]);
    }
    let src = format!("{name}.c");
    let mut module = flags.clone();
    module.extend([
        "-ffreestanding",
        "-ffp-contract=off",
        "-O2",
        "-I.",
        "-c",
        &src,
        "-o",
        "module.o",
    ]);
    run("gcc", &module, d, None);
    std::fs::write(d.join("main.c"), c_main(name, integral, s.f32)).unwrap();
    run(
        "gcc",
        &[
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            "-I.",
            "main.c",
            "module.o",
            "-o",
            "harness",
        ],
        d,
        None,
    );
    let c = run(
        &d.join("harness").display().to_string(),
        &[],
        d,
        Some(input),
    );
    (rust, c)
}

/// Input lines (hex bits of `eta`, `eta_r` in the module's precision) and the same in f64.
fn lines(s: &Solved, points: &[Pair]) -> String {
    let hex = |v: f64| {
        if s.f32 {
            format!("{:x}", (v as f32).to_bits())
        } else {
            format!("{:x}", v.to_bits())
        }
    };
    points
        .iter()
        .map(|(a, b)| {
            a.iter()
                .chain(b)
                .map(|v| hex(*v))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect()
}

/// Pairs `(eta, eta_r)` in the arm's workspace: every section's end of `eta_r` drawn in its
/// local box, `eta`'s within `spread` (m) of it in each local coordinate (and in the box);
/// both from their local ends by the arm's own forward map.
fn workspace_points(s: &Solved, n: usize, seed: u64, spread: f64) -> Vec<Pair> {
    let mut rng = SplitMix(seed);
    let boxes: Vec<[[f64; 2]; 3]> = s
        .spec
        .workspaces
        .iter()
        .map(synth::spec::Workspace::axes)
        .collect();
    let forward = |ends: &[[f64; 3]]| s.spec.model.arm.from_local_ends(ends).unwrap();
    (0..n)
        .map(|_| {
            let reference: Vec<[f64; 3]> = boxes
                .iter()
                .map(|b| b.map(|[lo, hi]| lo + (hi - lo) * rng.next_f64()))
                .collect();
            let measured: Vec<[f64; 3]> = reference
                .iter()
                .zip(&boxes)
                .map(|(r, b)| {
                    [0, 1, 2].map(|i| {
                        let v = r[i] + spread * (2.0 * rng.next_f64() - 1.0);
                        v.clamp(b[i][0], b[i][1])
                    })
                })
                .collect();
            (forward(&measured), forward(&reference))
        })
        .collect()
}

/// The law of the gains file in f64 at `eta` (unclamped): `sum_j w_j (F_j e + G_j eta_r)`,
/// the weights from the arm's own inverse kinematics.
fn host_law(s: &Solved, eta: &[f64], eta_r: &[f64]) -> Vec<f64> {
    let w = s.spec.model.weights(eta).unwrap();
    let [f, _, g] = s.file.gains();
    let t = s.spec.model.arm.tendons();
    let mut u = vec![0.0; t];
    for (j, wj) in w.iter().enumerate() {
        for (k, uk) in u.iter_mut().enumerate() {
            let row: f64 = (0..eta.len())
                .map(|c| f[j].at(k, c) * (eta[c] - eta_r[c]) + g[j].at(k, c) * eta_r[c])
                .sum();
            *uk += wj * row;
        }
    }
    u
}

/// Parses a harness line: the code and the command in f64.
fn parse(s: &Solved, line: &str) -> (i32, Vec<f64>) {
    let mut parts = line.split_whitespace();
    let code = parts.next().unwrap().parse().unwrap();
    let u = parts
        .map(|t| {
            let b = u64::from_str_radix(t, 16).unwrap();
            if s.f32 {
                f64::from(f32::from_bits(b as u32))
            } else {
                f64::from_bits(b)
            }
        })
        .collect();
    (code, u)
}

/// Agreement of the module's commands with the f64 law where no limit binds: the largest
/// `|u - u_host|` over the largest `|u_host|` of the run.
fn law_error(s: &Solved, points: &[Pair], out: &str) -> f64 {
    let limit = s
        .spec
        .synthesis
        .max_tendon_speed
        .clone()
        .unwrap_or_default();
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for ((eta, eta_r), line) in points.iter().zip(out.lines()) {
        let (code, u) = parse(s, line);
        assert_eq!(code, 0, "{eta:?} {eta_r:?}");
        let want = host_law(s, eta, eta_r);
        if want.iter().zip(&limit).any(|(w, mu)| w.abs() > 0.99 * mu) {
            continue;
        }
        for (a, b) in u.iter().zip(&want) {
            worst = worst.max((a - b).abs());
            scale = scale.max(b.abs());
        }
    }
    worst / scale
}

/// Faults: NaN and infinite inputs, an end at its base (for more than one section), a huge
/// finite input; the code each gives.
fn fault_points(s: &Solved) -> Vec<(Pair, i32)> {
    let (eta, _) = workspace_points(s, 1, 7, 0.0).remove(0);
    let n = eta.len();
    let with = |k: usize, v: f64| {
        let mut e = eta.clone();
        e[k] = v;
        e
    };
    let mut cases = vec![
        ((with(0, f64::NAN), eta.clone()), 1),
        ((eta.clone(), with(n - 1, f64::INFINITY)), 1),
        // Finite, but its square overflows: no frame for a section below another.
        (
            (with(1, if s.f32 { 1e30 } else { 1e200 }), eta.clone()),
            if n > 3 { 5 } else { 0 },
        ),
    ];
    if n > 3 {
        let mut at_base = eta.clone();
        at_base[..3].fill(0.0);
        cases.push(((at_base, eta.clone()), 5));
    }
    cases
}

fn check_faults(s: &Solved, rust: &str, c: &str, cases: &[(Pair, i32)]) {
    for ((line_r, line_c), (input, code)) in rust.lines().zip(c.lines()).zip(cases) {
        assert_eq!(line_r, line_c, "{input:?}");
        let (got, u) = parse(s, line_r);
        assert!(u.iter().all(|v| v.is_finite()), "{line_r}");
        if *code != 0 || got != 0 {
            assert_eq!(got, *code, "{input:?}: {line_r}");
        }
        if got != 0 {
            assert!(u.iter().all(|v| *v == 0.0), "{line_r}");
        }
    }
}

/// The four-tendon catheter in f32: Rust and C agree bit for bit on 2,000 workspace points,
/// on large errors that the limits scale down and on faults; every command is consistent
/// (`|u1 + u3 - u2 - u4| <= 1e-6` of the largest speed) and follows the f64 law.
#[test]
fn catheter4_modules_agree_and_command_consistent_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let s = solve(&dir, "catheter4", &example("catheter4.toml"), "f32");
    let mut points = workspace_points(&s, 2000, 1, 0.01);
    // Errors of several centimetres: commands far past the 0.3 m/s limits.
    let far = workspace_points(&s, 200, 2, 0.05);
    let faults = fault_points(&s);
    points.extend(far.iter().cloned());
    points.extend(faults.iter().map(|(p, _)| p.clone()));
    let (rust, c) = run_both(&s, &lines(&s, &points));
    assert_eq!(rust.lines().count(), points.len());
    assert_eq!(rust, c, "the Rust and C modules differ");
    let n = 2000;
    let outs: Vec<&str> = rust.lines().collect();
    let mut worst = 0.0f64;
    let mut scaled = 0;
    for (k, line) in outs[..n + far.len()].iter().enumerate() {
        let (code, u) = parse(&s, line);
        assert_eq!(code, 0);
        let largest = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let gap = (u[0] + u[2] - u[1] - u[3]).abs();
        worst = worst.max(gap / largest);
        assert!(u.iter().all(|v| v.abs() <= f64::from(0.3f32)), "{u:?}");
        if k >= n {
            scaled += usize::from(u.iter().any(|v| v.abs() >= 0.3 * (1.0 - 1e-6)));
        }
    }
    let law = law_error(
        &s,
        &points[..n],
        &rust.lines().take(n).collect::<Vec<_>>().join("\n"),
    );
    eprintln!(
        "catheter4 f32: |u1 + u3 - u2 - u4| <= {worst:.2e} of the largest speed; {scaled} of {} far commands at a limit; law error {law:.2e} of the largest speed",
        far.len()
    );
    assert!(worst <= 1e-6, "{worst:e}");
    assert!(scaled >= far.len() / 2, "{scaled}");
    assert!(law <= 1e-4, "{law:e}");
    let faulted = &outs[n + far.len()..].join("\n");
    check_faults(&s, faulted, faulted, &faults);
}

/// A two-section arm of three tendons each (four rules, premises in both sections' frames,
/// 40 Hz, tendon limits), in f32 and f64: Rust and C agree bit for bit, the commands follow
/// the f64 law with the arm's own inverse kinematics (so the modules' rational end frames
/// find the same local ends), and the faults are the documented ones.
#[test]
fn two_section_modules_agree_with_each_other_and_the_law() {
    let source = example("two_section.toml").replace(
        "fuzzy = { x = { values = [0.015, 0.06] }, y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] } }",
        "fuzzy = { x = { values = [0.0375] }, y = { values = [-0.02, 0.02] }, z = { values = [0.075] } }",
    );
    let dir = tempfile::tempdir().unwrap();
    for (float, tolerance) in [("f32", 1e-4), ("f64", 1e-9)] {
        let s = solve(&dir, "two_section", &source, float);
        assert_eq!(s.file.rule.len(), 4);
        let mut points = workspace_points(&s, 1000, 3, 0.01);
        let faults = fault_points(&s);
        let n = points.len();
        points.extend(faults.iter().map(|(p, _)| p.clone()));
        let (rust, c) = run_both(&s, &lines(&s, &points));
        assert_eq!(rust.lines().count(), points.len());
        assert_eq!(rust, c, "{float}: the Rust and C modules differ");
        let head = rust.lines().take(n).collect::<Vec<_>>().join("\n");
        let law = law_error(&s, &points[..n], &head);
        eprintln!("two sections {float}: law error {law:.2e} of the largest speed");
        assert!(law <= tolerance, "{float}: {law:e}");
        let tail = rust.lines().skip(n).collect::<Vec<_>>().join("\n");
        check_faults(&s, &tail, &tail, &faults);
    }
}

/// Three sections of 3, 3 and 4 tendons (ten tendons for nine task variables, eight rules),
/// in f32: the chain of end frames through two sections, the removal of the one
/// inconsistent direction, Rust and C alike, following the f64 law; the outer section's
/// four tendons command consistent speeds (`|u7 + u9 - u8 - u10| <= 1e-6` of the largest).
#[test]
fn three_section_modules_agree_with_each_other_and_the_law() {
    let source = arcsynth_tests::three_section_arm();
    let dir = tempfile::tempdir().unwrap();
    let s = solve(&dir, "three_section", &source, "f32");
    assert_eq!((s.file.rule.len(), s.file.arm.tendons), (8, 10));
    let mut points = workspace_points(&s, 1000, 4, 0.01);
    let faults = fault_points(&s);
    let n = points.len();
    points.extend(faults.iter().map(|(p, _)| p.clone()));
    let (rust, c) = run_both(&s, &lines(&s, &points));
    assert_eq!(rust.lines().count(), points.len());
    assert_eq!(rust, c, "the Rust and C modules differ");
    let head = rust.lines().take(n).collect::<Vec<_>>().join("\n");
    let law = law_error(&s, &points[..n], &head);
    let mut worst = 0.0f64;
    for line in head.lines() {
        let (_, u) = parse(&s, line);
        let largest = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        worst = worst.max((u[6] + u[8] - u[7] - u[9]).abs() / largest);
    }
    eprintln!(
        "three sections f32: law error {law:.2e}; |u7 + u9 - u8 - u10| <= {worst:.2e} of the largest speed"
    );
    assert!(law <= 1e-4, "{law:e}");
    assert!(worst <= 1e-6, "{worst:e}");
    let tail = rust.lines().skip(n).collect::<Vec<_>>().join("\n");
    check_faults(&s, &tail, &tail, &faults);
}

/// With integral action (four tendons, f32): the two modules step their integrators alike
/// over a run of ticks (bit-identical commands), and a fault holds the integrator.
#[test]
fn integral_arm_modules_agree_tick_by_tick() {
    let source = example("catheter4.toml").replace(
        "max_tendon_speed = [0.3, 0.3, 0.3, 0.3]",
        "max_tendon_speed = [0.3, 0.3, 0.3, 0.3]\nintegral = true",
    );
    let dir = tempfile::tempdir().unwrap();
    let s = solve(&dir, "catheter4", &source, "f32");
    assert!(s.file.rule.iter().all(|r| r.k.is_some()));
    // One slowly moving reference and a measured end that lags it, tick after tick, with a
    // NaN tick and a far one (past the limits: the anti-windup) in between.
    let (eta0, eta_r0) = workspace_points(&s, 1, 5, 0.01).remove(0);
    let mut points = Vec::new();
    for k in 0..400 {
        let t = f64::from(k) / 400.0;
        let eta: Vec<f64> = eta0
            .iter()
            .zip(&eta_r0)
            .map(|(a, b)| a + (b - a) * t)
            .collect();
        let mut eta_r = eta_r0.clone();
        if k == 100 {
            eta_r[0] = f64::NAN;
        }
        if (200..210).contains(&k) {
            eta_r[0] += 0.05;
        }
        points.push((eta, eta_r));
    }
    let (rust, c) = run_both(&s, &lines(&s, &points));
    assert_eq!(rust.lines().count(), points.len());
    assert_eq!(rust, c, "the Rust and C modules differ");
    let codes: Vec<i32> = rust.lines().map(|l| parse(&s, l).0).collect();
    assert_eq!(codes.iter().filter(|c| **c == 1).count(), 1);
    assert!(
        codes.iter().all(|c| *c == 0 || *c == 1 || *c == 4),
        "{codes:?}"
    );
}

/// The shipped `catheter4` module (`generated/src/catheter4.rs`, f32), called here as firmware
/// calls it: at 20,000 points of its workspace with references anywhere in it (commands
/// past the limits among them), every command is consistent to `1e-6` of its largest speed
/// and within the limits.
#[test]
fn the_shipped_catheter4_module_commands_consistent_speeds() {
    use generated::catheter4 as ctl;
    let mut rng = SplitMix(11);
    let mut draw = || {
        let [b] = ctl::WORKSPACE;
        b.map(|[lo, hi]| lo + (hi - lo) * rng.next_f64() as f32)
    };
    let (mut worst, mut limited) = (0.0f64, 0);
    for _ in 0..20_000 {
        let (eta, eta_r) = (draw(), draw());
        let u = ctl::try_control(&eta, &eta_r).expect("a command inside the workspace");
        let largest = u.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(
            u.iter()
                .zip(&ctl::MAX_TENDON_SPEED)
                .all(|(v, m)| v.abs() <= *m)
        );
        limited += usize::from(largest >= ctl::MAX_TENDON_SPEED[0] * (1.0 - 1e-6));
        if largest > 0.0 {
            let gap = (u[0] + u[2] - u[1] - u[3]).abs();
            worst = worst.max(f64::from(gap) / f64::from(largest));
        }
    }
    eprintln!(
        "shipped catheter4 (f32): |u1 + u3 - u2 - u4| <= {worst:.2e} of the largest speed at 20,000 points, {limited} of them at a limit"
    );
    assert!(worst <= 1e-6, "{worst:e}");
}

/// What the spec says lands in an arm module's comments and docs escaped: descriptions and
/// paths that close comments, open code fences, hold newlines or trigraphs render modules
/// that build (C freestanding with every warning an error, Rust with warnings denied and its
/// doc tests passing, no description running as code).
#[test]
fn hostile_text_renders_arm_modules_that_build() {
    let descriptions = [
        "closes a comment */ and opens one /* here",
        "four ????= and two ??( trigraphs ???/",
        "a fence\n```rust\nfn main() { compile_error!(\"ran\"); }\n```\nafter it",
        "*/ int injected(void) { return 1; } /*",
        "inline `code` and a [link] and <b>html</b> and a back\\slash \\",
    ];
    let spec_path = root().join("specs/two_section_line.toml");
    let spec = ArmSpec::load(&spec_path).unwrap();
    let text = std::fs::read_to_string(root().join("generated/gains/two_section_line.gains.toml"))
        .unwrap();
    let file: ArmGainsFile = toml::from_str(&text).unwrap();
    let check = synth::emit::arm::rendered_check(&spec, &file);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("src")).unwrap();
    let mut lib = String::from("//! The corpus.\n#![no_std]\n#![deny(warnings, missing_docs)]\n");
    for (k, description) in descriptions.iter().enumerate() {
        let mut c = synth::emit::arm::controller(
            &spec,
            (
                "specs/x\n*/ y /*.toml",
                "gains ??/ */.toml",
                "synth solve\n// x",
            ),
            &file,
            &check,
        );
        c.name = format!("arm_{k}");
        c.description = (*description).to_string();
        let m = codegen::arm::render_arm_c(&c).unwrap();
        std::fs::write(d.join(format!("{}.h", c.name)), m.header).unwrap();
        std::fs::write(d.join(format!("{}.c", c.name)), m.source).unwrap();
        let src = format!("{}.c", c.name);
        run(
            "gcc",
            &[
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-Wconversion",
                "-Wdouble-promotion",
                "-Wshadow",
                "-ffreestanding",
                "-ffp-contract=off",
                "-O1",
                "-I.",
                "-c",
                &src,
                "-o",
                "/dev/null",
            ],
            d,
            None,
        );
        let rust = codegen::arm::render_arm_module(&c).unwrap();
        std::fs::write(d.join(format!("src/{}.rs", c.name)), rust).unwrap();
        lib.push_str(&format!("pub mod {};\n", c.name));
    }
    std::fs::write(d.join("src/lib.rs"), lib).unwrap();
    std::fs::write(
        d.join("Cargo.toml"),
        "[package]\nname = \"generated\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[workspace]\n",
    )
    .unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = run(&cargo, &["test", "--doc", "--offline", "--quiet"], d, None);
    assert!(
        out.contains(&format!("{} passed", descriptions.len())),
        "{out}"
    );
}
