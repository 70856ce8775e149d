//! Specs of any arm (`[[section]]`, specs/README.md "Any arm"): `synth check` reads them
//! (the arm, its fuzzy model and fidelity, the budget of a solve), one section of three
//! tendons written so means what `[manipulator]` means, every bad field is located, and
//! the commands that design refuse them.

use arcsynth_tests::{PAPER_LINE_SECTION, root, spec, synth, temp_spec};
use serde_json::Value;
use synth::exit;

fn example(name: &str) -> std::path::PathBuf {
    root().join("examples/arms").join(name)
}

fn text(name: &str) -> String {
    std::fs::read_to_string(example(name)).unwrap()
}

fn check_json(path: &std::path::Path) -> Value {
    let run = synth(&["check", path.to_str().unwrap(), "--json"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    serde_json::from_str(&run.stdout).unwrap()
}

#[test]
fn a_two_section_arm_is_checked_and_its_solve_estimated() {
    let v = check_json(&example("two_section.toml"));
    assert_eq!(v["rules"], 36, "{v}");
    assert_eq!(v["task_variables"], 6);
    assert_eq!(v["tendons"], 6);
    assert_eq!(v["sections"].as_array().unwrap().len(), 2);
    // 5^6 points, every one reachable; the weights a partition of unity there.
    assert_eq!(v["fidelity_points"], 15_625);
    assert!(v["partition_of_unity_defect"].as_f64().unwrap() < 1e-12);
    let mae = v["fidelity_mae"].as_array().unwrap();
    assert_eq!(mae.len(), 6);
    assert!(mae.iter().all(|r| r.as_array().unwrap().len() == 6));
    let models = v["local_models"].as_array().unwrap();
    assert_eq!(models.len(), 36);
    for m in models {
        assert_eq!(m["point"].as_array().unwrap().len(), 6);
        let c = m["condition"].as_f64().unwrap();
        assert!((1.0..1e3).contains(&c), "{m}");
    }
    let lmi = &v["lmi"];
    // The cones counted by hand for n = 6, A_r = 0 (no N_j), one reference input, 40 Hz and
    // the tendon limit: X >= eps1 I and the ellipsoid's invariance X >= k B_r B_r' (6 x 6
    // each: a decay rate, r = 1 by default); per pair i <= j (666 of them) Xi (6 + 1) and
    // the sampled-data condition (2 n = 12); per rule and tendon a row bound (6 + 1).
    let svec = |d: u64| d * (d + 1) / 2;
    let (pairs, rows_per_limit) = (36 * 37 / 2, 36 * 6);
    assert_eq!(lmi["cones"], 2 + 2 * pairs + rows_per_limit, "{lmi}");
    assert_eq!(
        lmi["rows"],
        2 * svec(6) + pairs * (svec(7) + svec(12)) + rows_per_limit * svec(7),
        "{lmi}"
    );
    assert!(lmi["estimated_seconds"].as_f64().unwrap() > 0.0, "{lmi}");
    assert!(lmi["refused"].is_null(), "{lmi}");
    // 64 rules (2 x 2 x 2 per section): a larger problem, still estimated before any work.
    let wider = text("two_section.toml").replace(
        "y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] }",
        "y = { values = [-0.05, 0.05] }, z = { values = [0.05, 0.1] }",
    );
    let dir = tempfile::tempdir().unwrap();
    let w = check_json(&temp_spec(&dir, "wide.toml", &wider));
    assert_eq!(w["rules"], 64, "{w}");
    let (s36, s64) = (
        lmi["estimated_seconds"].as_f64().unwrap(),
        w["lmi"]["estimated_seconds"].as_f64().unwrap(),
    );
    assert!(s64 > s36, "64 rules {s64} s, 36 rules {s36} s");
}

#[test]
fn four_tendons_at_right_angles_are_checked() {
    let v = check_json(&example("catheter4.toml"));
    assert_eq!(v["tendons"], 4, "{v}");
    assert_eq!(v["task_variables"], 3);
    assert_eq!(v["rules"], 6);
    // B_i = J(eta_i) maps four tendon speeds to three task rates.
    let mae = v["fidelity_mae"].as_array().unwrap();
    assert_eq!(mae.len(), 3);
    assert!(mae.iter().all(|r| r.as_array().unwrap().len() == 4));
}

/// `paper_line`'s arm written as one `[[section]]`: the same rules, operating points and
/// condition numbers as `synth check` of the spec itself.
#[test]
fn one_section_of_three_tendons_means_what_manipulator_means() {
    let dir = tempfile::tempdir().unwrap();
    // One section's fidelity grid is 41 per axis by default, as paper_line's.
    let a = check_json(&temp_spec(&dir, "arm.toml", PAPER_LINE_SECTION));
    let p = check_json(&spec("paper_line.toml"));
    assert_eq!(a["rules"], p["rules"]);
    let (am, pm) = (
        a["local_models"].as_array().unwrap(),
        p["local_models"].as_array().unwrap(),
    );
    assert_eq!(am.len(), pm.len());
    for (x, y) in am.iter().zip(pm) {
        for k in 0..3 {
            let d = x["point"][k].as_f64().unwrap() - y["point"][k].as_f64().unwrap();
            assert!(d.abs() < 1e-15, "{x} against {y}");
        }
        let (cx, cy) = (
            x["condition"].as_f64().unwrap(),
            y["condition"].as_f64().unwrap(),
        );
        assert!((cx - cy).abs() <= 1e-9 * cy, "{cx} against {cy}");
    }
    // The fidelity table on the same 41^3 grid agrees entry by entry.
    for r in 0..3 {
        for c in 0..3 {
            let x = a["fidelity_mae"][r][c].as_f64().unwrap();
            let y = p["fidelity_mae"][r][c].as_f64().unwrap();
            assert!(
                (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                "({r}, {c}): {x} against {y}"
            );
        }
    }
    // The LMI problem a solve would build is the same size.
    assert_eq!(a["lmi"]["variables"], p["lmi"]["variables"], "{}", a["lmi"]);
}

/// Bad fields of `examples/arms/two_section.toml`: (text in the example, its replacement,
/// the field the error names, what its message says).
const BAD_FIELDS: &[(&str, &str, &str, &str)] = &[
    (
        "tendon_angles_deg = [30.0, 150.0, 270.0]",
        "tendon_angles_deg = [30.0, 150.0]",
        "section[1].tendon_angles_deg",
        "expected 3 to 8 tendon angles, found 2",
    ),
    (
        "tendon_angles_deg = [90.0, 210.0, 330.0]",
        "tendon_angles_deg = [90.0, 90.0, 330.0]",
        "section[0].tendon_angles_deg",
        "do not determine the bending",
    ),
    (
        "d = 0.004",
        "d = -0.004",
        "section[1].d",
        "positive tendon radius",
    ),
    (
        "d = 0.004",
        "d = 0.1",
        "section[1]",
        "expected positive tendon lengths over the sections' boxes, but tendon 1 of section 2",
    ),
    (
        "b_r = [[0.0], [0.0], [0.0], [0.0], [0.0], [0.0]]",
        "b_r = [[0.0], [0.0], [0.0]]",
        "reference.b_r",
        "expected 6 rows",
    ),
    (
        "initial = [0.03, 0.0, 0.075, 0.10344827586206896, 0.0, 0.10862068965517241]",
        "initial = [0.03, 0.0, 0.075]",
        "reference.initial",
        "expected 6 values",
    ),
    (
        "initial = [0.03, 0.0, 0.075, 0.10344827586206896, 0.0, 0.10862068965517241]",
        "initial = [0.03, 0.0, 0.075, 0.2, 0.0, 0.1]",
        "reference.initial",
        "inside its box",
    ),
    (
        "max_tendon_speed = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]",
        "max_tendon_speed = [0.3, 0.3, 0.3]",
        "synthesis.max_tendon_speed",
        "expected one speed per tendon (6",
    ),
    (
        "max_tendon_speed = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]",
        "max_tendon_speed = [0.3, 0.3, 0.3, 0.3, -0.3, 0.3]",
        "synthesis.max_tendon_speed[4]",
        "positive",
    ),
    (
        "sample_rate_hz = 40.0",
        "sample_rate_hz = 40.0\ncertify_grid = 5\nmodel_error_vertices = [[[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]]",
        "synthesis.model_error_vertices[0]",
        "expected a 6 x 6 matrix",
    ),
    (
        "sample_rate_hz = 40.0",
        "sample_rate_hz = 40.0\ncertify_grid = 21",
        "synthesis.certify_grid",
        "21^6 points",
    ),
    // An arm's point costs ten times one section's: its bound is 2e6 point checks, so 11^6
    // (1,771,561 points, under one section's 2e7) is refused before any work.
    (
        "sample_rate_hz = 40.0",
        "sample_rate_hz = 40.0\ncertify_grid = 11\nmodel_error_vertices = [[[0.1, 0, 0, 0, 0, 0], [0, 0.1, 0, 0, 0, 0], [0, 0, 0.1, 0, 0, 0], [0, 0, 0, 0.1, 0, 0], [0, 0, 0, 0, 0.1, 0], [0, 0, 0, 0, 0, 0.1]], [[0.0, 0, 0, 0, 0, 0], [0, 0.0, 0, 0, 0, 0], [0, 0, 0.0, 0, 0, 0], [0, 0, 0, 0.0, 0, 0], [0, 0, 0, 0, 0.0, 0], [0, 0, 0, 0, 0, 0.0]]]",
        "synthesis.certify_grid",
        "at most 2000000 point checks, found 3543122 (11^6 points",
    ),
    (
        "sample_rate_hz = 40.0",
        "sample_rate_hz = 40.0\nmode = { frequency_hz = [6.0, 12.0], damping_ratio = [0.2, 1.0] }",
        "synthesis.mode",
        "not built yet for an arm",
    ),
    (
        "fidelity_grid = 5",
        "fidelity_grid = 41",
        "fuzzy.fidelity_grid",
        "at most 2000000 points, found 41^6",
    ),
    (
        "[[section]]\nd = 0.004\ntendon_angles_deg = [30.0, 150.0, 270.0]\nworkspace = { x = [0.015, 0.06]",
        "[[section]]\nd = 0.004\ntendon_angles_deg = [30.0, 150.0, 270.0]\nworkspace = { x = [0.06, 0.015]",
        "section[1].workspace.x",
        "lo < hi",
    ),
    (
        "fuzzy = { x = { values = [0.015, 0.06] }, y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] } }\n\n# The second",
        "fuzzy = { x = { values = [0.015, 0.08] }, y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] } }\n\n# The second",
        "section[0].fuzzy.x.values[1]",
        "inside the workspace interval",
    ),
    (
        "[reference]",
        "[simulation]\nduration = 0.0\n\n[reference]",
        "simulation.duration",
        "expected a positive number",
    ),
];

/// Each bad field of an arm's spec is an error at that field (exit 3).
#[test]
fn bad_arm_fields_are_located() {
    let base = text("two_section.toml");
    let cases = BAD_FIELDS;
    let dir = tempfile::tempdir().unwrap();
    for (from, to, field, message) in cases {
        assert!(base.contains(from), "the example has `{from}`");
        let path = temp_spec(&dir, "bad.toml", &base.replacen(from, to, 1));
        let run = synth(&["check", path.to_str().unwrap()]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{to}: {}", run.stdout);
        assert!(
            run.stderr.contains(&format!("field `{field}`")) && run.stderr.contains(message),
            "{to}: expected `{field}`: {message}, got\n{}",
            run.stderr
        );
    }
    // Four sections: more than the arm takes.
    let start = base.find("\n[[section]]\n").unwrap() + 1;
    let section = &base[start..base.find("# The second").unwrap()];
    let four = base.replacen(section, &format!("{section}{section}{section}"), 1);
    let path = temp_spec(&dir, "four.toml", &four);
    let run = synth(&["check", path.to_str().unwrap()]);
    assert_eq!(run.code, exit::INVALID_SPEC);
    assert!(
        run.stderr.contains("expected 1 to 3 sections, found 4"),
        "{}",
        run.stderr
    );
}

/// `synth solve` refuses what it does not build for arms yet (the prover of two sections,
/// the integer module) at its field, and writes nothing (`certify`, `simulate` and
/// `compare` run arms: `tests/tests/arm_certify.rs`, `tests/tests/arm_real_loop.rs`).
#[test]
fn what_is_not_built_for_arms_is_refused_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let proved = temp_spec(
        &dir,
        "proved.toml",
        &(text("two_section.toml") + "robust = \"proved\"\ncertify_grid = 2\n"),
    );
    let run = synth(&[
        "solve",
        proved.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("synthesis.robust") && run.stderr.contains("not built yet"),
        "{}",
        run.stderr
    );
    // The integer-only module takes one section of three tendons: refused before any solve.
    let fixed = temp_spec(
        &dir,
        "fixed.toml",
        &(text("two_section.toml") + "\n[output]\nfloat = \"fixed\"\nc = true\n"),
    );
    let run = synth(&[
        "solve",
        fixed.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("output.float") && run.stderr.contains("not built yet"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
}
