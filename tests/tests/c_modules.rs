//! The C modules under `generated/c/`, compiled on the host by this test with the flags the
//! header promises (`gcc -std=c99 -Wall -Wextra -Werror -pedantic`, and `-Wconversion
//! -Wdouble-promotion` for the f32 and integer flavours), against synth's own f64
//! evaluation of eq. (29) at 10,000 random `(eta, eta_r)` per module: f64 within 1e-12 and
//! f32 within `synth::prove::GAIN_ERROR_F32` (4e-6, what the proof allows) of the terms'
//! magnitude, the integer module within its `ERROR_BOUND`; and against the Rust module rendered from the same design, bit for bit (they perform the
//! same operations in the same order). Fault inputs give fault codes and zero speeds; the
//! integer module's extremes run under UBSan, which traps on any signed overflow.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use arcsynth_tests::{SplitMix, root, shipped_specs};
use synth::controller::FuzzyController;
use synth::gains::GainsFile;
use synth::spec::{FloatType, Spec};

const PAIRS: usize = 10_000;

/// `gcc`'s warnings: the header's promise, as errors.
const WARNINGS: &[&str] = &["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"];
/// The f32 and integer flavours also build with these.
const STRICT: &[&str] = &["-Wconversion", "-Wdouble-promotion", "-Wshadow"];

/// The shipped specs with `output.c = true`.
fn c_specs() -> Vec<Spec> {
    shipped_specs()
        .iter()
        .map(|p| Spec::load(p).unwrap())
        .filter(|s| s.output.c)
        .collect()
}

fn gcc(args: &[&str]) -> Result<(), String> {
    let out = Command::new("gcc")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run gcc: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "gcc {}:\n{}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

fn flags(spec: &Spec) -> Vec<&'static str> {
    let mut f = WARNINGS.to_vec();
    if spec.output.float != FloatType::F64 {
        f.extend(STRICT);
    }
    f
}

#[test]
fn c_modules_compile_freestanding_with_every_warning_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let specs = c_specs();
    assert!(
        specs.len() >= 2,
        "firmware_line and firmware_line_fixed ship C"
    );
    for spec in &specs {
        let src = root().join(format!("generated/c/{}.c", spec.name));
        let obj = dir.path().join(format!("{}.o", spec.name));
        let inc = format!("-I{}", root().join("generated/c").display());
        let mut args = flags(spec);
        args.extend(["-ffreestanding", "-ffp-contract=off", "-O2", "-c", &inc]);
        let (src, obj) = (src.to_str().unwrap(), obj.to_str().unwrap());
        args.extend([src, "-o", obj]);
        gcc(&args).unwrap();
        // Only the three freestanding headers.
        for file in [src.to_string(), src.replace(".c", ".h")] {
            let text = std::fs::read_to_string(&file).unwrap();
            for line in text.lines().filter(|l| l.starts_with("#include")) {
                let allowed = ["<stdbool.h>", "<stddef.h>", "<stdint.h>"]
                    .iter()
                    .any(|h| line.ends_with(h))
                    || line == format!("#include \"{}.h\"", spec.name);
                assert!(allowed, "{file}: {line}");
            }
        }
        // The header is C++-clean (extern "C").
        let cxx = Command::new("g++")
            .args(["-fsyntax-only", "-Wall", "-Wextra", "-Werror", "-x", "c++"])
            .arg(root().join(format!("generated/c/{}.h", spec.name)))
            .output()
            .unwrap();
        assert!(
            cxx.status.success(),
            "{}",
            String::from_utf8_lossy(&cxx.stderr)
        );
    }
}

/// A host program that reads one input per line (hex bit patterns, or decimal integers
/// for the integer module) and prints the module's outputs.
fn harness(spec: &Spec) -> String {
    let n = &spec.name;
    let upper = n.to_uppercase();
    let (real, bits, read, word) = match spec.output.float {
        FloatType::F32 => ("float", "uint32_t", "%llx", "unsigned long long"),
        FloatType::F64 => ("double", "uint64_t", "%llx", "unsigned long long"),
        FloatType::Fixed => ("int32_t", "int32_t", "%lld", "long long"),
    };
    let convert = if spec.output.float == FloatType::Fixed {
        "in[i] = (int32_t)b[i];".to_string()
    } else {
        format!("{bits} t = ({bits})b[i]; memcpy(&in[i], &t, sizeof t);")
    };
    let emit = if spec.output.float == FloatType::Fixed {
        "printf(\" %lld\", (long long)v);".to_string()
    } else {
        format!("{bits} t; memcpy(&t, &v, sizeof t); printf(\" %llx\", (unsigned long long)t);")
    };
    // A PI module keeps its integrator from line to line, and prints it after the weights.
    let (state, call, z) = if spec.synthesis.integral {
        (
            format!("static {n}_state st;"),
            format!("{n}_control(&st, in, in + 3, u)"),
            "for (i = 0; i < 3; i++) put(st.z[i]);".to_string(),
        )
    } else if spec.synthesis.feedforward {
        // A module with feedforward also takes r: the line's input, 1, in every entry.
        (
            format!("static {real} ff_r[{upper}_REFERENCE_INPUTS];"),
            format!("({n}_fill_r(), {n}_control(in, in + 3, ff_r, u))"),
            String::new(),
        )
    } else {
        (
            String::new(),
            format!("{n}_control(in, in + 3, u)"),
            String::new(),
        )
    };
    let state = if spec.synthesis.feedforward {
        format!(
            "{state}\nstatic void {n}_fill_r(void) {{ int k; for (k = 0; k < {upper}_REFERENCE_INPUTS; k++) ff_r[k] = 1; }}"
        )
    } else {
        state
    };
    format!(
        r#"#include <stdio.h>
#include <string.h>
#include "{n}.h"
static void put({real} v) {{ {emit} }}
{state}
int main(void) {{
    char line[512];
    while (fgets(line, sizeof line, stdin)) {{
        {word} b[6];
        {real} in[6], u[3], w[{upper}_RULES];
        int i, code;
        if (sscanf(line, "{read} {read} {read} {read} {read} {read}", &b[0], &b[1], &b[2], &b[3], &b[4], &b[5]) != 6) return 2;
        for (i = 0; i < 6; i++) {{ {convert} }}
        code = {call};
        printf("%d", code);
        for (i = 0; i < 3; i++) put(u[i]);
        {n}_memberships(in, w);
        for (i = 0; i < {upper}_RULES; i++) put(w[i]);
        {z}
        printf(" %d\n", (int){n}_in_workspace(in));
    }}
    return 0;
}}
"#
    )
}

/// Builds the harness for `spec` into `dir` (with `extra` flags) and runs it on `input`.
fn run_harness(spec: &Spec, dir: &Path, extra: &[&str], input: &str) -> Vec<Vec<String>> {
    run_harness_in(&root().join("generated/c"), spec, dir, extra, input)
}

/// [`run_harness`] for the module in `c_dir`.
fn run_harness_in(
    c_dir: &Path,
    spec: &Spec,
    dir: &Path,
    extra: &[&str],
    input: &str,
) -> Vec<Vec<String>> {
    let h = dir.join(format!("{}_harness.c", spec.name));
    std::fs::write(&h, harness(spec)).unwrap();
    let exe: PathBuf = dir.join(format!("{}_harness", spec.name));
    let src = c_dir.join(format!("{}.c", spec.name));
    let inc = format!("-I{}", c_dir.display());
    let mut args = vec!["-std=c99", "-O2", "-ffp-contract=off", &inc];
    args.extend(extra);
    let (h, src, exe_s) = (
        h.to_str().unwrap(),
        src.to_str().unwrap(),
        exe.to_str().unwrap(),
    );
    args.extend([h, src, "-o", exe_s]);
    gcc(&args).unwrap();
    // The input from a file: a pipe written while the output is unread could fill both.
    let input_file = dir.join(format!("{}_input.txt", spec.name));
    std::fs::write(&input_file, input).unwrap();
    let out = Command::new(&exe)
        .stdin(Stdio::from(std::fs::File::open(&input_file).unwrap()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{} harness failed: {}",
        spec.name,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(str::to_string).collect())
        .collect()
}

fn controller(spec: &Spec) -> FuzzyController {
    let gains = GainsFile::load_for(
        &root().join(format!("generated/gains/{}.gains.toml", spec.name)),
        spec,
    )
    .unwrap();
    FuzzyController::new(spec.model.rules.clone(), &gains)
}

/// Synth's law `u` clamped as the module clamps it: to the spec's tendon-speed limit as
/// the module holds it (`held`: rounded to its number type).
fn clamped(spec: &Spec, u: [f64; 3], held: impl Fn(f64) -> f64) -> [f64; 3] {
    let limit = spec.synthesis.max_tendon_speed.map(|l| l.map(held));
    synth::controller::clamp(u, limit.as_ref())
}

/// `sum_j w_j (|F_j| |e| + |G_j| |eta_r|)_k`: the magnitude of what eq. (29) adds up.
fn term_scale(ctl: &FuzzyController, eta: &[f64; 3], eta_r: &[f64; 3]) -> [f64; 3] {
    let w = ctl.rules.weights(eta);
    let mut s = [0.0; 3];
    for ((wj, f), g) in w.iter().zip(&ctl.f).zip(&ctl.g) {
        for (k, sk) in s.iter_mut().enumerate() {
            for c in 0..3 {
                *sk += wj.abs()
                    * (f[k][c].abs() * (eta[c] - eta_r[c]).abs() + g[k][c].abs() * eta_r[c].abs());
            }
        }
    }
    s
}

/// Random `(eta, eta_r)` pairs in the workspace.
fn pairs(spec: &Spec, seed: u64) -> Vec<[f64; 6]> {
    let axes = spec.workspace.axes();
    let mut rng = SplitMix(seed);
    (0..PAIRS)
        .map(|_| {
            std::array::from_fn(|i| {
                let [lo, hi] = axes[i % 3];
                lo + (hi - lo) * rng.next_f64()
            })
        })
        .collect()
}

/// The Rust module of the same name: `(code, u, w, in_workspace)` for one input line.
type Outputs = (i32, Vec<String>, bool);

/// The Rust f32 module `$m` on one input: `(code, u and w as bits, in_workspace)`.
/// `try_control` of module `m`, with `r = 1` in every entry for a module with feedforward.
macro_rules! try_control {
    ($m:ident, , $eta:expr, $eta_r:expr) => {
        $m::try_control($eta, $eta_r)
    };
    ($m:ident, ff, $eta:expr, $eta_r:expr) => {
        $m::try_control($eta, $eta_r, &[1.0; $m::REFERENCE_INPUTS])
    };
}

macro_rules! rust_f32_module {
    ($m:ident, $v:expr $(, $ff:ident)?) => {{
        use generated::$m as m;
        let v: &[f32; 6] = $v;
        let (eta, eta_r) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
        let (code, u) = match try_control!(m, $($ff)?, &eta, &eta_r) {
            Ok(u) => (0, u),
            Err(m::Fault::NonFiniteInput) => (1, [0.0; 3]),
            Err(m::Fault::Overflow) => (2, [0.0; 3]),
        };
        let mut words: Vec<String> = u.iter().map(|x| format!("{:x}", x.to_bits())).collect();
        words.extend(
            m::memberships(&eta)
                .iter()
                .map(|x| format!("{:x}", x.to_bits())),
        );
        (code, words, m::in_workspace(&eta))
    }};
}

fn rust_f32(name: &str, v: &[f32; 6]) -> Outputs {
    match name {
        "firmware_line" => rust_f32_module!(firmware_line, v),
        "firmware_line_mode" => rust_f32_module!(firmware_line_mode, v),
        "firmware_line_ff" => rust_f32_module!(firmware_line_ff, v, ff),
        "paper_line" => rust_f32_module!(paper_line, v),
        _ => panic!("a new f32 spec with C output, `{name}`: add its Rust module here"),
    }
}

/// The Rust PI module `prototype_realistic_pi` on a sequence of inputs, its `State` carried
/// from one to the next as the harness carries the C one: per input `(code, u, w and z as
/// bits, in_workspace)`.
fn rust_f32_pi(name: &str, inputs: &[[f32; 6]]) -> Vec<Outputs> {
    assert_eq!(
        name, "prototype_realistic_pi",
        "a new f32 PI spec with C output: add it here"
    );
    rust_pi!(prototype_realistic_pi, inputs)
}

/// The outputs of the generated PI module `$m` on `$inputs` (`[Real; 6]` each), its
/// `State` carried from one input to the next, as the C harness prints them.
macro_rules! rust_pi {
    ($m:ident, $inputs:expr) => {{
        use generated::$m as m;
        let mut state = m::State::new();
        let bits = |x: &m::Real| format!("{:x}", x.to_bits());
        $inputs
            .iter()
            .map(|v| {
                let (eta, eta_r) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
                let (code, u) = match state.try_control(&eta, &eta_r) {
                    Ok(u) => (0, u),
                    Err(m::Fault::NonFiniteInput) => (1, [0.0; 3]),
                    Err(m::Fault::Overflow) => (2, [0.0; 3]),
                    Err(m::Fault::OutsideWorkspace) => (4, [0.0; 3]),
                };
                let mut words: Vec<String> = u.iter().map(bits).collect();
                words.extend(m::memberships(&eta).iter().map(bits));
                words.extend(state.integral().iter().map(bits));
                (code, words, m::in_workspace(&eta))
            })
            .collect::<Vec<Outputs>>()
    }};
}
use rust_pi;

fn rust_fixed(name: &str, v: &[i32; 6]) -> Outputs {
    assert_eq!(
        name, "firmware_line_fixed",
        "a new fixed C spec: add its Rust module here"
    );
    use generated::firmware_line_fixed as m;
    let (eta, eta_r) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
    let (code, u) = match m::try_control_fixed(&eta, &eta_r) {
        Ok(u) => (0, u),
        Err(m::Fault::OutOfRange) => (3, [0; 3]),
    };
    let mut words: Vec<String> = u.iter().map(i32::to_string).collect();
    words.extend(m::memberships(&eta).iter().map(i32::to_string));
    (code, words, m::in_workspace(&eta))
}

fn same_as_rust(line: &[String], rust: &Outputs, input: &str) {
    let (code, words, inside) = rust;
    assert_eq!(line[0], code.to_string(), "{input}");
    assert_eq!(&line[1..line.len() - 1], words.as_slice(), "{input}");
    assert_eq!(
        line[line.len() - 1],
        u8::from(*inside).to_string(),
        "{input}"
    );
}

#[test]
fn c_f32_matches_synth_and_the_rust_module() {
    let dir = tempfile::tempdir().unwrap();
    for spec in c_specs()
        .iter()
        .filter(|s| s.output.float == FloatType::F32)
    {
        let ctl = controller(spec);
        let inputs: Vec<[f32; 6]> = pairs(spec, 0xc0de)
            .iter()
            .map(|p| p.map(|v| v as f32))
            .collect();
        let text: String = inputs
            .iter()
            .map(|v| {
                let w: Vec<String> = v.iter().map(|x| format!("{:x}", x.to_bits())).collect();
                w.join(" ") + "\n"
            })
            .collect();
        let lines = run_harness(spec, dir.path(), &[], &text);
        assert_eq!(lines.len(), PAIRS);
        if spec.synthesis.integral {
            // Bit for bit the Rust module, integrator included; the Rust module against the
            // simulator's f64 law: tests/tests/integral.rs.
            let rust = rust_f32_pi(&spec.name, &inputs);
            for ((line, r), input) in lines.iter().zip(&rust).zip(text.lines()) {
                same_as_rust(line, r, input);
            }
            println!(
                "{} (C, f32, PI): {PAIRS} ticks, bit for bit the Rust module and its State",
                spec.name
            );
            continue;
        }
        let mut worst: f64 = 0.0;
        for ((v, line), input) in inputs.iter().zip(&lines).zip(text.lines()) {
            same_as_rust(line, &rust_f32(&spec.name, v), input);
            let (eta, eta_r) = (
                [0, 1, 2].map(|k| f64::from(v[k])),
                [3, 4, 5].map(|k| f64::from(v[k])),
            );
            // A module with feedforward ran with r = 1 in every entry (the harness).
            let r = vec![
                1.0;
                if spec.synthesis.feedforward {
                    spec.reference.inputs()
                } else {
                    0
                }
            ];
            let exact = clamped(spec, ctl.control(&eta, &eta_r, &r), |v| f64::from(v as f32));
            let ff = ctl.feedforward(&eta, &r);
            let scale =
                term_scale(&ctl, &eta, &eta_r).map(|s| s + ff.iter().map(|v| v.abs()).sum::<f64>());
            for k in 0..3 {
                let u = f64::from(f32::from_bits(
                    u32::from_str_radix(&line[1 + k], 16).unwrap(),
                ));
                let rel = (u - exact[k]).abs() / scale[k].max(f64::MIN_POSITIVE);
                worst = worst.max(rel);
            }
        }
        println!(
            "{} (C, f32): {PAIRS} pairs, bit for bit the Rust module; worst error {worst:.2e} of the terms' magnitude",
            spec.name
        );
        // The relative error the whole-workspace proof allows an f32 module's blended gains
        // (synth::prove::GAIN_ERROR_F32), here on the command they make.
        assert!(
            worst <= synth::prove::GAIN_ERROR_F32,
            "{}: {worst}",
            spec.name
        );
    }
}

#[test]
fn c_fixed_point_matches_the_rust_module_and_its_error_bound() {
    let dir = tempfile::tempdir().unwrap();
    for spec in c_specs()
        .iter()
        .filter(|s| s.output.float == FloatType::Fixed)
    {
        let ctl = controller(spec);
        let lsb = generated::firmware_line_fixed::POSITION_LSB;
        let speed = generated::firmware_line_fixed::SPEED_LSB;
        let bound = generated::firmware_line_fixed::ERROR_BOUND;
        let inputs: Vec<[i32; 6]> = pairs(spec, 0xf1c5)
            .iter()
            .map(|p| p.map(|v| (v / lsb).round() as i32))
            .collect();
        let text: String = inputs
            .iter()
            .map(|v| v.map(|x| x.to_string()).join(" ") + "\n")
            .collect();
        let lines = run_harness(spec, dir.path(), &[], &text);
        assert_eq!(lines.len(), PAIRS);
        let mut worst: f64 = 0.0;
        for ((v, line), input) in inputs.iter().zip(&lines).zip(text.lines()) {
            same_as_rust(line, &rust_fixed(&spec.name, v), input);
            let m = |k: usize| f64::from(v[k]) * lsb;
            let exact = ctl.control(&[m(0), m(1), m(2)], &[m(3), m(4), m(5)], &[]);
            let exact = clamped(spec, exact, |v| (v / speed).floor() * speed);
            for k in 0..3 {
                let u = line[1 + k].parse::<f64>().unwrap() * speed;
                worst = worst.max((u - exact[k]).abs());
            }
        }
        println!(
            "{} (C, integers): {PAIRS} pairs, bit for bit the Rust module; worst error {worst:.3e} m/s, ERROR_BOUND {bound:.3e} m/s",
            spec.name
        );
        assert!(worst <= bound, "{}: {worst} > {bound}", spec.name);
    }
}

/// The f64 PI modules `firmware_line_pi` and `firmware_line_pi_mode` in C: bit for bit the
/// Rust modules, their `State` carried from input to input in both (the Rust modules against
/// the simulator's f64 law: tests/tests/integral.rs).
#[test]
fn c_f64_pi_matches_the_rust_module() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["firmware_line_pi", "firmware_line_pi_mode"] {
        let spec = Spec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
        assert!(spec.output.c && spec.output.float == FloatType::F64 && spec.synthesis.integral);
        let mut inputs = pairs(&spec, 0xf64);
        // One tick in ten outside the workspace (a tracker glitch): the fault, bit for bit.
        for v in inputs.iter_mut().step_by(10) {
            v[2] += 10.0;
        }
        let text: String = inputs
            .iter()
            .map(|v| v.map(|x| format!("{:x}", x.to_bits())).join(" ") + "\n")
            .collect();
        let lines = run_harness(&spec, dir.path(), &[], &text);
        assert_eq!(lines.len(), PAIRS);
        let rust = match name {
            "firmware_line_pi" => rust_pi!(firmware_line_pi, inputs),
            _ => rust_pi!(firmware_line_pi_mode, inputs),
        };
        for ((line, r), input) in lines.iter().zip(&rust).zip(text.lines()) {
            same_as_rust(line, r, input);
        }
        println!("{name} (C, f64, PI): {PAIRS} ticks, bit for bit the Rust module and its State");
    }
}

#[test]
fn c_faults_give_codes_and_zero_speeds() {
    let dir = tempfile::tempdir().unwrap();
    for spec in c_specs() {
        let text = match spec.output.float {
            FloatType::Fixed => {
                let lim = i64::from(generated::firmware_line_fixed::INPUT_LIMIT);
                let mut t = String::new();
                // Out of range: a fault; the extremes within range: no overflow (UBSan).
                for bad in [i64::from(i32::MIN), i64::from(i32::MAX), lim + 1, -lim - 1] {
                    t += &format!("{bad} 0 0 0 0 0\n0 0 0 0 0 {bad}\n");
                }
                for i in 0..3usize.pow(6) {
                    let pick = |k: u32| [-lim, 0, lim][(i / 3usize.pow(k)) % 3];
                    let v: Vec<String> = (0..6).map(|k| pick(k).to_string()).collect();
                    t += &(v.join(" ") + "\n");
                }
                t
            }
            float => {
                let bits = |v: f64| match float {
                    FloatType::F32 => format!("{:x}", (v as f32).to_bits()),
                    _ => format!("{:x}", v.to_bits()),
                };
                let mut t = String::new();
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    t += &format!("{} 0 0 0 0 0\n", bits(bad));
                    t += &format!("0 0 0 0 0 {}\n", bits(bad));
                }
                // Finite but huge: the command overflows.
                t += &format!(
                    "{} 0 0 0 0 0\n",
                    bits(if float == FloatType::F32 {
                        3e38
                    } else {
                        1.7e308
                    })
                );
                t
            }
        };
        let ubsan = ["-fsanitize=undefined", "-fno-sanitize-recover=all"];
        let lines = run_harness(&spec, dir.path(), &ubsan, &text);
        let zero = |w: &str| w == "0";
        for (line, input) in lines.iter().zip(text.lines()) {
            match spec.output.float {
                FloatType::Fixed => {
                    let huge = input.split(' ').any(|w| {
                        w.parse::<i64>().unwrap().abs()
                            > i64::from(generated::firmware_line_fixed::INPUT_LIMIT)
                    });
                    if huge {
                        assert_eq!(line[0], "3", "{input}: {line:?}");
                        assert!(line[1..4].iter().all(|w| zero(w)), "{input}: {line:?}");
                    } else {
                        assert_eq!(line[0], "0", "{input}: {line:?}");
                        let u: Vec<i64> = line[1..4].iter().map(|w| w.parse().unwrap()).collect();
                        assert!(
                            u.iter().all(|v| v.abs() < i64::from(i32::MAX)),
                            "{input}: {u:?}"
                        );
                    }
                }
                _ => {
                    assert_ne!(line[0], "0", "{input}: {line:?}");
                    assert!(line[1..4].iter().all(|w| zero(w)), "{input}: {line:?}");
                }
            }
        }
    }
}

/// `spec` (a shipped one) with its output type replaced, its gains file, and its C module
/// rendered into `dir`.
fn rendered_as(name: &str, float: FloatType, dir: &Path) -> (Spec, GainsFile) {
    let mut spec = Spec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
    let gains = GainsFile::load_for(
        &root().join(format!("generated/gains/{name}.gains.toml")),
        &spec,
    )
    .unwrap();
    spec.output.float = float;
    let c = synth::emit::controller(&spec, "specs/x.toml", &gains, "x.gains.toml", "synth solve");
    let m = codegen::render_c(&c).unwrap();
    std::fs::write(dir.join(format!("{name}.h")), m.header).unwrap();
    std::fs::write(dir.join(format!("{name}.c")), m.source).unwrap();
    (spec, gains)
}

#[test]
fn c_f64_with_feedforward_matches_synth_and_the_rust_module() {
    // paper_ellipse: f64, with G_j != 0 (the feedforward path of the template).
    let dir = tempfile::tempdir().unwrap();
    let (spec, _) = rendered_as("paper_ellipse", FloatType::F64, dir.path());
    let mut args = WARNINGS.to_vec();
    let inc = format!("-I{}", dir.path().display());
    let src = dir.path().join("paper_ellipse.c");
    let obj = dir.path().join("paper_ellipse.o");
    args.extend([
        "-ffreestanding",
        "-c",
        &inc,
        src.to_str().unwrap(),
        "-o",
        obj.to_str().unwrap(),
    ]);
    gcc(&args).unwrap();
    let ctl = controller(&spec);
    let inputs = pairs(&spec, 0xe111);
    let text: String = inputs
        .iter()
        .map(|v| v.map(|x| format!("{:x}", x.to_bits())).join(" ") + "\n")
        .collect();
    let lines = run_harness_in(dir.path(), &spec, dir.path(), &[], &text);
    let mut worst: f64 = 0.0;
    for (v, line) in inputs.iter().zip(&lines) {
        use generated::paper_ellipse as m;
        let (eta, eta_r) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
        let rust = m::try_control(&eta, &eta_r).unwrap();
        let exact = ctl.control(&eta, &eta_r, &[]);
        let scale = term_scale(&ctl, &eta, &eta_r);
        for k in 0..3 {
            let u = f64::from_bits(u64::from_str_radix(&line[1 + k], 16).unwrap());
            assert_eq!(u.to_bits(), rust[k].to_bits(), "{v:?}");
            worst = worst.max((u - exact[k]).abs() / (exact[k].abs() + scale[k]));
        }
    }
    println!(
        "paper_ellipse (C, f64): {PAIRS} pairs, bit for bit the Rust module; worst error {worst:.2e}"
    );
    assert!(worst <= 1e-12, "{worst}");
}

#[test]
fn c_fixed_point_with_feedforward_stays_within_its_error_bound() {
    // paper_ellipse in integers: the feedforward path of the integer template.
    let dir = tempfile::tempdir().unwrap();
    let (spec, gains) = rendered_as("paper_ellipse", FloatType::Fixed, dir.path());
    let d = synth::emit::fixed_design(&spec, &gains.f(), &gains.g()).unwrap();
    let ctl = controller(&spec);
    let lsb = 2f64.powi(-d.position_shift);
    let inputs: Vec<[i32; 6]> = pairs(&spec, 0xe112)
        .iter()
        .map(|p| p.map(|v| (v / lsb).round() as i32))
        .collect();
    let text: String = inputs
        .iter()
        .map(|v| v.map(|x| x.to_string()).join(" ") + "\n")
        .collect();
    let ubsan = ["-fsanitize=undefined", "-fno-sanitize-recover=all"];
    let lines = run_harness_in(dir.path(), &spec, dir.path(), &ubsan, &text);
    let mut worst: f64 = 0.0;
    for (v, line) in inputs.iter().zip(&lines) {
        let m = |k: usize| f64::from(v[k]) * lsb;
        let exact = ctl.control(&[m(0), m(1), m(2)], &[m(3), m(4), m(5)], &[]);
        for k in 0..3 {
            let u = line[1 + k].parse::<f64>().unwrap() * 2f64.powi(-d.speed_shift);
            worst = worst.max((u - exact[k]).abs());
        }
    }
    println!(
        "paper_ellipse (C, integers): worst error {worst:.3e} m/s, ERROR_BOUND {:.3e} m/s",
        d.error_bound
    );
    assert!(worst <= d.error_bound, "{worst} > {}", d.error_bound);
    assert!(worst > 0.0);
}

/// The line task with three premise variables (z gets two terms too: 12 rules), solved into
/// `dir` with its C module, as `float`.
fn three_premises(dir: &Path, float: &str) -> Spec {
    let text = arcsynth_tests::paper_line_with(
        "[fuzzy.z]\nvalues = [0.075]\n",
        "[fuzzy.z]\nvalues = [0.05, 0.12]\nbreaks = [0.085]\nwidths = [0.01]\n",
    )
    .replace("float = \"f32\"", &format!("float = \"{float}\""))
    .replace("name = \"paper_line\"", "name = \"three_premises\"");
    let path = dir.join("three_premises.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.to_str().unwrap();
    let run = arcsynth_tests::synth(&["solve", path.to_str().unwrap(), "--out", out, "--c", out]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    Spec::load(&path).unwrap()
}

#[test]
fn three_premise_designs_match_synth_in_every_number_type() {
    for float in ["f32", "fixed"] {
        let dir = tempfile::tempdir().unwrap();
        let spec = three_premises(dir.path(), float);
        let gains =
            GainsFile::load_for(&dir.path().join("three_premises.gains.toml"), &spec).unwrap();
        assert_eq!(gains.rule.len(), 12);
        let ctl = FuzzyController::new(spec.model.rules.clone(), &gains);
        let inputs = pairs(&spec, 0x3333);
        let (text, bound, unit, speed) = if float == "fixed" {
            let d = synth::emit::fixed_design(&spec, &gains.f(), &gains.g()).unwrap();
            let lsb = 2f64.powi(-d.position_shift);
            let t: String = inputs
                .iter()
                .map(|v| v.map(|x| ((x / lsb).round() as i32).to_string()).join(" ") + "\n")
                .collect();
            (t, d.error_bound, lsb, 2f64.powi(-d.speed_shift))
        } else {
            let t: String = inputs
                .iter()
                .map(|v| v.map(|x| format!("{:x}", (x as f32).to_bits())).join(" ") + "\n")
                .collect();
            (t, 0.0, 0.0, 0.0)
        };
        let ubsan = ["-fsanitize=undefined", "-fno-sanitize-recover=all"];
        let lines = run_harness_in(dir.path(), &spec, dir.path(), &ubsan, &text);
        let mut worst: f64 = 0.0;
        for (v, line) in inputs.iter().zip(&lines) {
            let (eta, eta_r, u): ([f64; 3], [f64; 3], [f64; 3]) = if float == "fixed" {
                let m = |k: usize| (v[k] / unit).round() * unit;
                let u = [1, 2, 3].map(|k| line[k].parse::<f64>().unwrap() * speed);
                ([m(0), m(1), m(2)], [m(3), m(4), m(5)], u)
            } else {
                let m = |k: usize| f64::from(v[k] as f32);
                let u = [1, 2, 3]
                    .map(|k| f64::from(f32::from_bits(u32::from_str_radix(&line[k], 16).unwrap())));
                ([m(0), m(1), m(2)], [m(3), m(4), m(5)], u)
            };
            let exact = ctl.control(&eta, &eta_r, &[]);
            let scale = term_scale(&ctl, &eta, &eta_r);
            for k in 0..3 {
                let err = (u[k] - exact[k]).abs();
                worst = worst.max(if float == "fixed" {
                    err
                } else {
                    err / scale[k]
                });
            }
        }
        println!("three premises, {float}: worst {worst:.3e} (bound {bound:.3e})");
        if float == "fixed" {
            assert!(worst <= bound && worst > 0.0, "{worst} vs {bound}");
        } else {
            assert!(worst <= 1e-6, "{worst}");
        }
    }
}
