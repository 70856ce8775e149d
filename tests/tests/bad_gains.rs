//! Bad gains files given to `synth certify`: each names the file, the line, the field and
//! what was expected, with exit code 3.

use arcsynth_tests::{root, spec, synth, temp_spec};

fn certify_text(text: &str) -> (i32, String) {
    certify_for("paper_line.toml", text)
}

fn own_gains() -> String {
    std::fs::read_to_string(root().join("generated/gains/paper_line.gains.toml")).unwrap()
}

#[test]
fn gains_for_another_spec_version_are_rejected() {
    let text = own_gains();
    let hash = text.lines().find(|l| l.starts_with("spec_sha256")).unwrap();
    let (code, err) = certify_text(&text.replacen(hash, "spec_sha256 = \"00ff\"", 1));
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(
        err.contains("field `design.spec_sha256`") && err.contains("expected the SHA-256"),
        "{err}"
    );
    assert!(err.contains("gains.toml:7:"), "points at the line: {err}");
}

#[test]
fn gains_for_another_spec_are_rejected() {
    let (code, err) = certify_text(&own_gains().replacen(
        "spec_name = \"paper_line\"",
        "spec_name = \"other\"",
        1,
    ));
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(
        err.contains("field `design.spec_name`")
            && err.contains("expected gains for spec `paper_line`"),
        "{err}"
    );
}

#[test]
fn a_different_rule_count_is_rejected() {
    let printed =
        std::fs::read_to_string(root().join("specs/gains/paper_printed_line.gains.toml")).unwrap();
    let cut = printed.rfind("[[rule]]").unwrap();
    let (code, err) = certify_text(&printed[..cut]);
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(
        err.contains("field `rule`") && err.contains("expected 6 rules"),
        "{err}"
    );
}

#[test]
fn a_wrong_operating_point_is_rejected() {
    let printed =
        std::fs::read_to_string(root().join("specs/gains/paper_printed_line.gains.toml")).unwrap();
    let (code, err) = certify_text(&printed.replacen(
        "point = [0.015, 0.0, 0.075]",
        "point = [0.02, 0.0, 0.075]",
        1,
    ));
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(
        err.contains("field `rule[1].point`") && err.contains("expected rule 2's operating point"),
        "{err}"
    );
}

#[test]
fn malformed_gains_are_rejected() {
    let printed =
        std::fs::read_to_string(root().join("specs/gains/paper_printed_line.gains.toml")).unwrap();
    let (code, err) = certify_text(&printed.replacen("F = [[-1.14", "F = [[nan", 1));
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(
        err.contains("rule[0].F[0][0]") && err.contains("expected a finite number"),
        "{err}"
    );
    let (code, err) = certify_text(&printed.replacen("rules = 6", "rules = 6\ncolour = 1", 1));
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(err.contains("unknown field `colour`"), "{err}");
    let (code, err) =
        certify_text(&printed.replacen("F = [[-1.14, -0.22, -0.39]", "F = [[-1.14, -0.22]", 1));
    assert_eq!(code, synth::exit::INVALID_SPEC);
    assert!(err.contains("rule[0].F"), "{err}");
}

/// `synth certify` of `spec_file` with the gains `text`: exit code and stderr.
fn certify_for(spec_file: &str, text: &str) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "gains.toml", text);
    let s = spec(spec_file);
    let run = synth(&[
        "certify",
        s.to_str().unwrap(),
        "--gains",
        path.to_str().unwrap(),
    ]);
    (run.code, run.stderr)
}

#[test]
fn gains_of_the_wrong_shape_for_integral_action_are_rejected() {
    let pi = std::fs::read_to_string(root().join("generated/gains/firmware_line_pi.gains.toml"))
        .unwrap();
    // A rule without its K.
    let k_line = pi.lines().find(|l| l.starts_with("K = ")).unwrap();
    let (code, err) = certify_for(
        "firmware_line_pi.toml",
        &pi.replacen(&format!("{k_line}\n"), "", 1),
    );
    assert_eq!(code, synth::exit::INVALID_SPEC, "{err}");
    assert!(
        err.contains("field `rule[0].K`") && err.contains("expected rule 1's K"),
        "{err}"
    );
    // X of a P design's size.
    let x_line = pi.lines().find(|l| l.starts_with("X = ")).unwrap();
    let (code, err) = certify_for(
        "firmware_line_pi.toml",
        &pi.replacen(
            x_line,
            "X = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
            1,
        ),
    );
    assert_eq!(code, synth::exit::INVALID_SPEC, "{err}");
    assert!(
        err.contains("field `certificate.X`") && err.contains("expected a 6 x 6 Lyapunov matrix"),
        "{err}"
    );
    // A K in a P design's gains.
    let p = own_gains();
    let f_line = p.lines().find(|l| l.starts_with("F = ")).unwrap();
    let with_k = p.replacen(
        f_line,
        &format!("{f_line}\nK = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]"),
        1,
    );
    let (code, err) = certify_for("paper_line.toml", &with_k);
    assert_eq!(code, synth::exit::INVALID_SPEC, "{err}");
    assert!(
        err.contains("field `rule[0].K`") && err.contains("no integral action"),
        "{err}"
    );
}
