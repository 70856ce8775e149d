//! Firmware proof: the example firmware (`firmware/`, the paper's line controller in f32)
//! runs on QEMU's Cortex-M4F board, and every tick it prints matches the same task run
//! here on the host with the same generated module, within the f32 tolerance.
//!
//! Needs the `thumbv7em-none-eabihf` target and `qemu-system-arm`, which `scripts/setup`
//! installs. Where they cannot be had, `scripts/test` says so and sets
//! `ARCSYNTH_NO_FIRMWARE=1`, and this test says on stderr that it did not run; without that
//! variable a missing tool is a failure, and so is the variable where both tools are
//! installed (a skip that CI would not notice).

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use arcsynth_tests::root;

#[path = "../../firmware/src/task.rs"]
#[allow(dead_code)]
mod task;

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

fn run_on_qemu() -> Result<String, String> {
    let dir = root().join("firmware");
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["run", "--release", "--locked", "--quiet"])
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        .env_remove("CARGO_BUILD_TARGET")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = cmd.spawn().map_err(|e| format!("cannot run cargo: {e}"))?;
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().map_err(|e| e.to_string())? {
            break s;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            return Err(format!("the firmware did not finish in {TIMEOUT:?}"));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut out = String::new();
    let mut err = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    if !status.success() {
        return Err(format!(
            "`cargo run --release` in firmware/ failed ({status}):\n{err}\n{out}"
        ));
    }
    Ok(out)
}

/// Whether rustup lists the firmware target as installed.
fn target_installed() -> bool {
    Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output()
        .is_ok_and(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .any(|l| l.trim() == "thumbv7em-none-eabihf")
        })
}

/// Whether `qemu-system-arm` runs.
fn qemu_installed() -> bool {
    Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn qemu_run_matches_the_host() {
    if std::env::var_os("ARCSYNTH_NO_FIRMWARE").is_some() {
        // The skip is for machines without the tools; where they are there it is a failure.
        assert!(
            !(target_installed() && qemu_installed()),
            "ARCSYNTH_NO_FIRMWARE is set, but the thumbv7em-none-eabihf target and qemu-system-arm are installed: the firmware test must run"
        );
        eprintln!(
            "SKIPPED: the QEMU firmware test did not run: ARCSYNTH_NO_FIRMWARE is set (no thumbv7em-none-eabihf target or no qemu-system-arm on this machine)"
        );
        return;
    }
    let stdout = run_on_qemu().unwrap();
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
