//! `synth certify` of an arm's gains file (docs/certification.md, "Certifying given gains"):
//! the shipped arms' files are certified with their own `X` against their specs' levels,
//! `catheter4` is proved again on its whole workspace box, a tampered gain is caught (exit 6),
//! and what certify cannot judge for an arm is refused at the flag or located in the file.

use arcsynth_tests::{root, synth};
use synth::exit;
use synth::gains::arm::ArmGainsFile;

fn paths(name: &str) -> (String, String) {
    (
        root()
            .join(format!("specs/{name}.toml"))
            .to_string_lossy()
            .into_owned(),
        root()
            .join(format!("generated/gains/{name}.gains.toml"))
            .to_string_lossy()
            .into_owned(),
    )
}

#[test]
fn the_shipped_arms_are_certified_and_catheter4_proved() {
    let (spec, gains) = paths("catheter4");
    let run = synth(&["certify", &spec, "--gains", &gains, "--prove", "--json"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["status"], "certified");
    assert_eq!(v["proof"]["proved_fraction"], 1.0);
    assert_eq!(v["true_jacobian"]["holds"], v["true_jacobian"]["points"]);
    let (spec, gains) = paths("two_section_line");
    let run = synth(&["certify", &spec, "--gains", &gains, "--grid", "3"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stdout.contains("729 of 729 sampled points"),
        "{}",
        run.stdout
    );
}

/// `synth certify --prove` of the shipped two-section file proves again, with the spec's
/// budget, exactly the share its gains file records (the same on any machine), and judges
/// it against the spec's `prove_at_least`: a budget of 64 boxes proves less (exit 6).
#[test]
fn certify_proves_two_section_line_again_and_judges_the_share() {
    let (spec, gains) = paths("two_section_line");
    let file: ArmGainsFile = toml::from_str(&std::fs::read_to_string(&gains).unwrap()).unwrap();
    let recorded = file
        .certificate
        .proof
        .expect("the gains file records its proof");
    let args = |boxes: &'static str| {
        vec![
            "certify",
            spec.as_str(),
            "--gains",
            gains.as_str(),
            "--prove",
            "--prove-boxes",
            boxes,
            "--json",
        ]
    };
    let run = synth(&args("5000"));
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["proof"]["proved_fraction"], recorded.proved_fraction);
    assert_eq!(v["proof"]["boxes"], recorded.boxes);
    assert!(recorded.proved_fraction >= 0.03 && recorded.proved_fraction < 1.0);
    let run = synth(&args("64"));
    assert_eq!(run.code, exit::NOT_CERTIFIED, "{}", run.stderr);
}

/// One gain of the shipped two-section file changed: the check with the file's `X` and the
/// spec's levels fails, and certify says so (exit 6) rather than trusting the file's record.
#[test]
fn a_tampered_arm_gain_is_not_certified() {
    let (spec, gains) = paths("two_section_line");
    let mut file: ArmGainsFile = toml::from_str(&std::fs::read_to_string(&gains).unwrap()).unwrap();
    for r in &mut file.rule {
        let v = r.f.at(0, 0);
        r.f.set(0, 0, v + 50.0);
    }
    let dir = tempfile::tempdir().unwrap();
    let tampered = dir.path().join("tampered.gains.toml");
    std::fs::write(&tampered, toml::to_string(&file).unwrap()).unwrap();
    let run = synth(&["certify", &spec, "--gains", tampered.to_str().unwrap()]);
    assert_eq!(
        run.code,
        exit::NOT_CERTIFIED,
        "{}{}",
        run.stdout,
        run.stderr
    );
    assert!(run.stdout.contains("NOT certified"), "{}", run.stdout);
}

#[test]
fn what_certify_cannot_judge_for_an_arm_is_refused() {
    let (spec, gains) = paths("two_section_line");
    for (flags, words) in [
        (
            vec!["--prove", "--prove-boxes", "200000"],
            "--prove-boxes: expected at most 100000 boxes for an arm of 2 sections",
        ),
        (vec!["--x-max", "10"], "--x-max"),
        (vec!["--grid", "11"], "--grid"),
    ] {
        let mut args = vec!["certify", spec.as_str(), "--gains", gains.as_str()];
        args.extend(flags.iter().copied());
        let run = synth(&args);
        assert_eq!(run.code, exit::USAGE, "{flags:?}: {}", run.stderr);
        assert!(run.stderr.contains(words), "{flags:?}: {}", run.stderr);
    }
    let (_, other) = paths("catheter4");
    let run = synth(&["certify", &spec, "--gains", &other]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("design.spec_name") && run.stderr.contains("field `rule`"),
        "{}",
        run.stderr
    );
}
