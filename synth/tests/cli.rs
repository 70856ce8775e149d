//! The `synth` binary as a process: exit codes, help, and where output goes.

use std::process::Command;

fn synth(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_synth"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run synth")
}

#[test]
fn help_explains_the_workflow() {
    let out = synth(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Workflow:")
            && text.contains("synth check SPEC")
            && text.contains("Exit codes"),
        "{text}"
    );
    let out = synth(&["check", "--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("eq. 27"));
}

#[test]
fn check_succeeds_on_a_shipped_spec() {
    let out = synth(&["check", "specs/paper_line.toml"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("rules: 6"));
    assert!(out.stderr.is_empty());
}

#[test]
fn missing_spec_exits_1_and_usage_errors_exit_2() {
    let out = synth(&["check", "specs/does_not_exist.toml"]);
    assert_eq!(out.status.code(), Some(synth::exit::FAILURE));
    assert!(String::from_utf8_lossy(&out.stderr).contains("specs/does_not_exist.toml"));
    assert!(out.stdout.is_empty());
    let out = synth(&["frobnicate"]);
    assert_eq!(out.status.code(), Some(synth::exit::USAGE));
}

#[test]
fn reproduce_outside_the_repository_says_what_it_needs() {
    let dir = std::env::temp_dir().join(format!("arcsynth-reproduce-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_synth"))
        .arg("reproduce")
        .current_dir(&dir)
        .output()
        .expect("run synth");
    let _ = std::fs::remove_dir_all(&dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("run it from the repository root"), "{err}");
    assert!(!err.contains("error: error:"), "{err}");
}
