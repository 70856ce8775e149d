//! Firmware proof on emulated hardware, four firmwares against the host:
//!
//! - the Rust example firmware (`firmware/`, the paper's line controller in f32) on QEMU's
//!   Cortex-M4F board: every tick matches the same task run here on the host with the same
//!   generated module, within the f32 tolerance;
//! - the C example firmware (`firmware-c/`, the same controller rendered as C, the same
//!   task) on the same board: every tick matches the host bit for bit;
//! - the integer-only firmware (`firmware/src/fixed.rs`, `firmware_line_fixed`) on QEMU's
//!   Cortex-M3 board (no FPU): every tick matches the host bit for bit, every command is
//!   within `ERROR_BOUND` of eq. (29), and the binary holds no floating-point instruction
//!   and no soft-float call;
//! - the PI firmware (`firmware/src/pi.rs`, `firmware_line_pi` with its `State`) on the
//!   Cortex-M4F board: every tick, the integrator included, matches the host bit for bit;
//! - the arm firmware (`firmware/src/arm.rs`, `two_section_line`: two sections, six tendons)
//!   on the Cortex-M4F board, and its C counterpart (`firmware-c/arm.c`): every tick of each
//!   matches the host bit for bit.
//!
//! Needs the `thumbv7em-none-eabihf` and `thumbv7m-none-eabi` targets, llvm-tools,
//! `qemu-system-arm` and `arm-none-eabi-gcc`, which `scripts/setup` installs. Where they
//! cannot be had, `scripts/test` says so and sets `ARCSYNTH_NO_FIRMWARE=1`, and these tests
//! say on stderr that they did not run; without that variable a missing tool is a failure,
//! and so is the variable where every tool is installed (a skip that CI would not notice).

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use arcsynth_tests::root;

#[path = "../../firmware/src/task.rs"]
#[allow(dead_code)]
mod task;

#[path = "../../firmware/src/task_fixed.rs"]
#[allow(dead_code)]
mod task_fixed;

#[path = "../../firmware/src/task_pi.rs"]
#[allow(dead_code)]
mod task_pi;

#[path = "../../firmware/src/task_arm.rs"]
#[allow(dead_code)]
mod task_arm;

const TIMEOUT: Duration = Duration::from_secs(300);

/// One printed tick: `eta`, `eta_r`, `u'`.
type Tick = [[f32; 3]; 3];

fn host_ticks() -> Vec<Tick> {
    let mut v = Vec::new();
    task::run(generated::paper_line::control, |_, eta, eta_r, u| {
        v.push([*eta, *eta_r, *u]);
    });
    v
}

fn parse(stdout: &str) -> Result<Vec<Tick>, String> {
    let mut ticks = Vec::new();
    for line in stdout.lines().filter(|l| l.starts_with("tick ")) {
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.len() != 11 || words[1] != ticks.len().to_string() {
            return Err(format!("unexpected line `{line}`"));
        }
        let mut t = [[0.0f32; 3]; 3];
        for (i, w) in words[2..].iter().enumerate() {
            let bits = u32::from_str_radix(w, 16).map_err(|e| format!("`{line}`: {e}"))?;
            t[i / 3][i % 3] = f32::from_bits(bits);
        }
        ticks.push(t);
    }
    Ok(ticks)
}

/// `cargo run --release ARGS` in `firmware/` (its runner is QEMU).
fn run_on_qemu(args: &[&str]) -> Result<String, String> {
    let dir = root().join("firmware");
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["run", "--release", "--locked", "--quiet"])
        .args(args)
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET");
    run_with_timeout(cmd)
}

/// Runs `cmd`, killing it after [`TIMEOUT`]; its standard output, or why it failed. The
/// pipes are drained while it runs (a firmware printing more than a pipe holds would
/// otherwise block on its output forever).
fn run_with_timeout(mut cmd: Command) -> Result<String, String> {
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let shown = format!("{cmd:?}");
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot run {shown}: {e}"))?;
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_string(&mut text);
            }
            text
        })
    };
    let out = drain(
        child
            .stdout
            .take()
            .map(|p| Box::new(p) as Box<dyn Read + Send>),
    );
    let err = drain(
        child
            .stderr
            .take()
            .map(|p| Box::new(p) as Box<dyn Read + Send>),
    );
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().map_err(|e| e.to_string())? {
            break s;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("the firmware did not finish in {TIMEOUT:?}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = out.join().unwrap_or_default();
    let err = err.join().unwrap_or_default();
    if !status.success() {
        return Err(format!("{shown} failed ({status}):\n{err}\n{out}"));
    }
    Ok(out)
}

/// Whether rustup lists both firmware targets as installed.
fn targets_installed() -> bool {
    Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .is_ok_and(|o| {
            let text = String::from_utf8_lossy(&o.stdout);
            ["thumbv7em-none-eabihf", "thumbv7m-none-eabi"]
                .iter()
                .all(|t| text.lines().any(|l| l.trim() == *t))
        })
}

/// Whether `program --version` runs.
fn runs(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The LLVM tools' folder (rustup's llvm-tools component).
fn llvm_bin() -> PathBuf {
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let host = Command::new("rustc")
        .arg("-vV")
        .output()
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
                .unwrap_or_default()
        })
        .unwrap_or_default();
    PathBuf::from(sysroot).join(format!("lib/rustlib/{host}/bin"))
}

/// Whether every tool the firmware tests need is installed.
fn tools_installed() -> bool {
    targets_installed()
        && runs("qemu-system-arm")
        && runs("arm-none-eabi-gcc")
        && llvm_bin().join("llvm-objdump").exists()
}

/// Whether the firmware tests should be skipped (see the module doc); panics on a skip
/// where every tool is installed.
fn skipped(what: &str) -> bool {
    if std::env::var_os("ARCSYNTH_NO_FIRMWARE").is_none() {
        return false;
    }
    assert!(
        !tools_installed(),
        "ARCSYNTH_NO_FIRMWARE is set, but the firmware targets, llvm-tools, qemu-system-arm and arm-none-eabi-gcc are installed: the firmware tests must run"
    );
    eprintln!(
        "SKIPPED: {what} did not run: ARCSYNTH_NO_FIRMWARE is set (a firmware target, llvm-tools, qemu-system-arm or arm-none-eabi-gcc is missing on this machine)"
    );
    true
}

#[test]
fn qemu_run_matches_the_host() {
    if skipped("the QEMU firmware test") {
        return;
    }
    let stdout = run_on_qemu(&[]).unwrap();
    assert!(
        stdout.contains(&format!("done {}", task::TICKS)),
        "the firmware did not finish:\n{stdout}"
    );
    let target = parse(&stdout).unwrap();
    let host = host_ticks();
    assert_eq!(target.len(), task::TICKS);
    assert_eq!(host.len(), task::TICKS);
    let mut identical = 0;
    for (k, (t, h)) in target.iter().zip(&host).enumerate() {
        for (a, b) in t.iter().flatten().zip(h.iter().flatten()) {
            let tol = 1e-5 * b.abs() + 1e-9;
            assert!(
                (a - b).abs() <= tol,
                "tick {k}: Cortex-M4F {t:?}, host {h:?}"
            );
        }
        identical += usize::from(t == h);
    }
    println!(
        "{} ticks on QEMU mps2-an386 (Cortex-M4F) match the host within 1e-5 relative; {identical} bit for bit",
        task::TICKS
    );
    // The task tracks: the plant ends closer to the reference than it started.
    let gap = |t: &Tick| {
        (0..3)
            .map(|i| (t[0][i] - t[1][i]).abs())
            .fold(0.0, f32::max)
    };
    assert!(gap(&host[task::TICKS - 1]) < 0.2 * gap(&host[0]));
}

#[test]
fn the_parser_rejects_garbage() {
    assert!(parse("tick 0 1 2 3").is_err());
    assert!(parse("tick 1 0 0 0 0 0 0 0 0 0").is_err());
    assert_eq!(
        parse("tick 0 3f800000 0 0 0 0 0 0 0 0").unwrap()[0][0][0],
        1.0
    );
}

#[test]
fn c_firmware_on_qemu_matches_the_host_bit_for_bit() {
    if skipped("the C firmware test") {
        return;
    }
    let mut make = Command::new("make");
    make.args(["-s", "-C"])
        .arg(root().join("firmware-c"))
        .arg("run");
    let stdout = run_with_timeout(make).unwrap();
    assert!(
        stdout.contains(&format!("done {}", task::TICKS)),
        "the C firmware did not finish:\n{stdout}"
    );
    let target = parse(&stdout).unwrap();
    let host = host_ticks();
    assert_eq!(target.len(), task::TICKS);
    for (k, (t, h)) in target.iter().zip(&host).enumerate() {
        let bits = |x: &Tick| x.map(|v| v.map(f32::to_bits));
        assert_eq!(
            bits(t),
            bits(h),
            "tick {k}: Cortex-M4F (C) {t:?}, host (Rust) {h:?}"
        );
    }
    println!(
        "{} ticks of the C firmware on QEMU mps2-an386 (Cortex-M4F) match the Rust module on the host bit for bit",
        task::TICKS
    );
}

/// One printed tick of the integer firmware: `eta`, `eta_r`, `u'`.
type FixedTick = [[i32; 3]; 3];

fn parse_fixed(stdout: &str) -> Result<Vec<FixedTick>, String> {
    let mut ticks = Vec::new();
    for line in stdout.lines().filter(|l| l.starts_with("tick ")) {
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.len() != 11 || words[1] != ticks.len().to_string() {
            return Err(format!("unexpected line `{line}`"));
        }
        let mut t = [[0i32; 3]; 3];
        for (i, w) in words[2..].iter().enumerate() {
            t[i / 3][i % 3] = w.parse().map_err(|e| format!("`{line}`: {e}"))?;
        }
        ticks.push(t);
    }
    Ok(ticks)
}

#[test]
fn fixed_point_firmware_on_a_cortex_m3_matches_the_host_and_eq_29() {
    if skipped("the fixed-point firmware test") {
        return;
    }
    use generated::firmware_line_fixed as fx;
    let args = [
        "--bin",
        "arcsynth-firmware-fixed",
        "--target",
        "thumbv7m-none-eabi",
    ];
    let stdout = run_on_qemu(&args).unwrap();
    assert!(
        stdout.contains(&format!("done {}", task_fixed::TICKS)),
        "{stdout}"
    );
    let target = parse_fixed(&stdout).unwrap();
    let mut host = Vec::new();
    task_fixed::run(fx::control_fixed, |_, e, r, u| host.push([*e, *r, *u]));
    assert_eq!(target, host, "the Cortex-M3 and the host differ");
    // Every command against eq. (29) in f64, with synth's own evaluation.
    let spec = synth::spec::Spec::load(&root().join("specs/firmware_line_fixed.toml")).unwrap();
    let gains = synth::gains::GainsFile::load_for(
        &root().join("generated/gains/firmware_line_fixed.gains.toml"),
        &spec,
    )
    .unwrap();
    let ctl = synth::controller::FuzzyController::new(spec.model.rules.clone(), &gains);
    let m = |v: [i32; 3]| v.map(|x| f64::from(x) * fx::POSITION_LSB);
    let mut worst: f64 = 0.0;
    for [e, r, u] in &target {
        let exact = ctl.control(&m(*e), &m(*r), &[]);
        for k in 0..3 {
            worst = worst.max((f64::from(u[k]) * fx::SPEED_LSB - exact[k]).abs());
        }
    }
    assert!(worst <= fx::ERROR_BOUND, "{worst} > {}", fx::ERROR_BOUND);
    // The plant's Jacobian is the manipulator's at its start, in units of 2^-16.
    let start = task_fixed::PLANT_START_NM.map(|v| v as f64 * 1e-9);
    let j = spec.manipulator.jacobian(&start).unwrap();
    for (row, q) in j.iter().zip(&task_fixed::PLANT_JACOBIAN_Q16) {
        for (v, q) in row.iter().zip(q) {
            assert!((v * 65536.0 - *q as f64).abs() <= 0.5, "{v} vs {q}");
        }
    }
    // The task tracks: the plant ends closer to the reference than it started.
    let gap = |t: &FixedTick| (0..3).map(|i| (t[0][i] - t[1][i]).abs()).max().unwrap();
    assert!(gap(&target[task_fixed::TICKS - 1]) < gap(&target[0]) / 5);
    let elf = root().join("firmware/target/thumbv7m-none-eabi/release/arcsynth-firmware-fixed");
    let floats = float_code(&elf);
    assert!(
        floats.is_empty(),
        "floating point in the integer firmware: {floats:?}"
    );
    // The check sees floating point where there is some: the C firmware's f32 controller.
    let mut make = Command::new("make");
    make.args(["-s", "-C"]).arg(root().join("firmware-c"));
    run_with_timeout(make).unwrap();
    assert!(!float_code(&root().join("firmware-c/build/firmware.elf")).is_empty());
    println!(
        "{} ticks of the integer firmware on QEMU mps2-an385 (Cortex-M3) match the host bit for bit; worst |u - eq. (29)| {worst:.3e} m/s (ERROR_BOUND {:.3e}); no floating-point instruction or soft-float call in the binary",
        task_fixed::TICKS,
        fx::ERROR_BOUND
    );
}

/// The floating-point instructions (VFP/NEON mnemonics begin with `v`) and soft-float
/// routines (`__aeabi_f*`, `__aeabi_d*`, libgcc's `__*sf*`/`__*df*`) in an ELF.
fn float_code(elf: &std::path::Path) -> Vec<String> {
    let bin = llvm_bin();
    let nm = Command::new(bin.join("llvm-nm")).arg(elf).output().unwrap();
    let mut found: Vec<String> = String::from_utf8_lossy(&nm.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().last())
        .filter(|s| {
            s.starts_with("__aeabi_f")
                || s.starts_with("__aeabi_d")
                || ["sf2", "sf3", "df2", "df3", "sfsi", "dfsi", "sisf", "sidf"]
                    .iter()
                    .any(|p| s.starts_with("__") && s.contains(p))
        })
        .map(str::to_string)
        .collect();
    let dump = Command::new(bin.join("llvm-objdump"))
        .args(["-d", "--no-show-raw-insn"])
        .arg(elf)
        .output()
        .unwrap();
    assert!(dump.status.success());
    found.extend(
        String::from_utf8_lossy(&dump.stdout)
            .lines()
            .filter_map(|l| l.split('\t').nth(1))
            .filter(|m| m.starts_with('v'))
            .map(str::to_string),
    );
    found
}

#[test]
fn pi_firmware_on_qemu_matches_the_host_bit_for_bit() {
    if skipped("the PI firmware test") {
        return;
    }
    let stdout = run_on_qemu(&["--bin", "arcsynth-firmware-pi"]).unwrap();
    assert!(
        stdout.contains(&format!("done {}", task_pi::TICKS)),
        "the firmware did not finish:\n{stdout}"
    );
    // Each tick: eta, eta_r, u', z, as f64 bit patterns.
    let target: Vec<Vec<u64>> = stdout
        .lines()
        .filter(|l| l.starts_with("tick "))
        .map(|l| {
            l.split_whitespace()
                .skip(2)
                .map(|w| u64::from_str_radix(w, 16).unwrap())
                .collect()
        })
        .collect();
    let mut host: Vec<Vec<u64>> = Vec::new();
    task_pi::run(
        generated::firmware_line_pi::State::control,
        |_, eta, eta_r, u, z| {
            host.push(
                [eta, eta_r, u, z]
                    .iter()
                    .flat_map(|v| v.iter().map(|x| x.to_bits()))
                    .collect(),
            );
        },
    );
    assert_eq!(target.len(), task_pi::TICKS);
    assert_eq!(
        target, host,
        "the Cortex-M4F's ticks differ from the host's"
    );
    // The integrator takes the lag out: the last tick's error is far below the first's.
    let gap = |t: &[u64]| {
        (0..3)
            .map(|i| (f64::from_bits(t[i]) - f64::from_bits(t[3 + i])).abs())
            .fold(0.0, f64::max)
    };
    let (first, last) = (gap(&host[0]), gap(&host[task_pi::TICKS - 1]));
    println!(
        "{} PI ticks on QEMU mps2-an386 (Cortex-M4F) equal the host's bit for bit, integrator included; error {first:.3e} m at the start, {last:.3e} m after 30 s",
        task_pi::TICKS
    );
    assert!(last < first / 100.0, "{first} -> {last}");
}

/// The arm task's ticks on the host: `eta`, `eta_r`, `u` as f32 bit patterns.
fn host_arm_ticks() -> Vec<Vec<u32>> {
    let mut host: Vec<Vec<u32>> = Vec::new();
    task_arm::run(generated::two_section_line::control, |_, eta, eta_r, u| {
        host.push(
            eta.iter()
                .chain(eta_r)
                .chain(u)
                .map(|x| x.to_bits())
                .collect(),
        );
    });
    host
}

/// An arm firmware's printed ticks, each as its 18 bit patterns.
fn arm_ticks(stdout: &str) -> Vec<Vec<u32>> {
    assert!(
        stdout.contains(&format!("done {}", task_arm::TICKS)),
        "the firmware did not finish:\n{stdout}"
    );
    stdout
        .lines()
        .filter(|l| l.starts_with("tick "))
        .map(|l| {
            l.split_whitespace()
                .skip(2)
                .map(|w| u32::from_str_radix(w, 16).unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn arm_firmware_on_qemu_matches_the_host_bit_for_bit() {
    if skipped("the arm firmware test") {
        return;
    }
    let target = arm_ticks(&run_on_qemu(&["--bin", "arcsynth-firmware-arm"]).unwrap());
    let host = host_arm_ticks();
    assert_eq!(target.len(), task_arm::TICKS);
    assert!(target.iter().all(|t| t.len() == 18));
    assert_eq!(
        target, host,
        "the Cortex-M4F's ticks differ from the host's"
    );
    // The commands are real ones: non-zero, finite, within the limits.
    let speeds: Vec<f32> = host
        .iter()
        .flat_map(|t| t[12..].iter().map(|b| f32::from_bits(*b)))
        .collect();
    assert!(speeds.iter().all(|v| v.is_finite() && v.abs() <= 0.3));
    assert!(speeds.iter().any(|v| v.abs() > 1e-3), "{:?}", &speeds[..6]);
    println!(
        "{} two-section ticks on QEMU mps2-an386 (Cortex-M4F) equal the host's bit for bit (six tendons, 16 rules)",
        task_arm::TICKS
    );
}

#[test]
fn c_arm_firmware_on_qemu_matches_the_host_bit_for_bit() {
    if skipped("the C arm firmware test") {
        return;
    }
    let mut make = Command::new("make");
    make.args(["-s", "-C"])
        .arg(root().join("firmware-c"))
        .arg("run-arm");
    let target = arm_ticks(&run_with_timeout(make).unwrap());
    assert_eq!(target.len(), task_arm::TICKS);
    assert_eq!(
        target,
        host_arm_ticks(),
        "the C firmware's ticks differ from the Rust module's on the host"
    );
    println!(
        "{} two-section ticks of the C firmware on QEMU mps2-an386 (Cortex-M4F) equal the Rust module's on the host bit for bit",
        task_arm::TICKS
    );
}
