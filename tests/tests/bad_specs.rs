//! One test per class of bad input: each gives a clear error naming the file, the line and
//! column, the field and what was expected, exit code 3, and writes nothing.

use arcsynth_tests::{paper_line_with, synth, temp_spec};

const INVALID_SPEC: i32 = synth::exit::INVALID_SPEC;

/// Runs `synth check` on `text`; asserts the failure and that it points at `field` on the
/// line starting with `needle`, with `expect` in the message. Returns stderr.
fn rejects(text: &str, needle: &str, field: &str, expect: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "bad.toml", text);
    let before: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    let run = synth(&["check", path.to_str().unwrap()]);
    assert_eq!(
        run.code, INVALID_SPEC,
        "stdout: {}\nstderr: {}",
        run.stdout, run.stderr
    );
    assert!(
        run.stdout.is_empty(),
        "nothing on stdout for an invalid spec: {}",
        run.stdout
    );
    let line = text
        .lines()
        .position(|l| l.trim_start().starts_with(needle))
        .map(|i| i + 1)
        .expect("needle in text");
    let location = format!("{}:{line}:", path.display());
    assert!(
        run.stderr.contains(&location),
        "expected location `{location}` in:\n{}",
        run.stderr
    );
    if !field.is_empty() {
        assert!(
            run.stderr.contains(&format!("field `{field}`")),
            "expected field `{field}` in:\n{}",
            run.stderr
        );
    }
    assert!(
        run.stderr.contains(expect),
        "expected `{expect}` in:\n{}",
        run.stderr
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        before.len(),
        "nothing written"
    );
    run.stderr
}

#[test]
fn syntax_error() {
    let t = paper_line_with("[manipulator]", "[manipulator");
    rejects(&t, "[manipulator", "", "unclosed table");
}

#[test]
fn unknown_field() {
    let t = paper_line_with("d = 0.005\n", "d = 0.005\nradius = 0.005\n");
    rejects(
        &t,
        "radius",
        "manipulator.radius",
        "unknown field `radius`, expected",
    );
}

#[test]
fn wrong_type() {
    let t = paper_line_with("sigma1 = 0.1", "sigma1 = \"small\"");
    rejects(&t, "sigma1", "synthesis.sigma1", "expected f64");
}

#[test]
fn missing_field() {
    let t = paper_line_with("sigma2 = 0.1\n", "\n");
    rejects(&t, "[synthesis]", "synthesis", "missing field `sigma2`");
}

#[test]
fn non_finite_number() {
    let t = paper_line_with("sigma2 = 0.1\n", "sigma2 = inf\n");
    rejects(&t, "sigma2", "synthesis.sigma2", "expected a finite number");
    let t = paper_line_with("widths = [0.0075, 0.0075]", "widths = [0.0075, nan]");
    rejects(
        &t,
        "widths = [0.0075, nan]",
        "fuzzy.y.widths[1]",
        "expected a finite number",
    );
}

#[test]
fn inverted_or_empty_workspace_interval() {
    let t = paper_line_with("x = [0.015, 0.075]", "x = [0.075, 0.015]");
    rejects(
        &t,
        "x = [0.075, 0.015]",
        "workspace.x",
        "expected an interval [lo, hi] with lo < hi",
    );
    let t = paper_line_with("y = [-0.075, 0.075]", "y = [0.0, 0.0]");
    rejects(&t, "y = [0.0, 0.0]", "workspace.y", "empty or inverted");
}

#[test]
fn operating_point_outside_workspace() {
    let t = paper_line_with("values = [0.015, 0.075]", "values = [0.015, 0.09]");
    rejects(
        &t,
        "values = [0.015, 0.09]",
        "fuzzy.x.values[1]",
        "inside the workspace interval [0.015, 0.075]",
    );
}

#[test]
fn ill_conditioned_operating_point() {
    let t = paper_line_with(
        "fidelity_grid = 41\n",
        "fidelity_grid = 41\nmax_condition = 15.0\n",
    );
    let err = rejects(&t, "[fuzzy]", "fuzzy", "ill-conditioned");
    assert!(
        err.contains("condition number 1.8"),
        "names the condition number: {err}"
    );
    assert!(err.contains("rule 1"), "names the rule: {err}");
}

#[test]
fn non_positive_tendon_length() {
    let t = paper_line_with("d = 0.005\n", "d = 0.05\n");
    rejects(
        &t,
        "[workspace]",
        "workspace",
        "expected positive tendon lengths over the workspace",
    );
}

#[test]
fn break_points_not_increasing() {
    let t = paper_line_with("breaks = [-0.03, 0.03]", "breaks = [-0.03, -0.04]");
    rejects(
        &t,
        "breaks = [-0.03, -0.04]",
        "fuzzy.y.breaks[1]",
        "expected increasing break points",
    );
}

#[test]
fn break_point_outside_operating_values() {
    let t = paper_line_with("breaks = [-0.03, 0.03]", "breaks = [-0.03, 0.09]");
    rejects(
        &t,
        "breaks = [-0.03, 0.09]",
        "fuzzy.y.breaks[1]",
        "strictly between operating values 0 and 0.075",
    );
}

#[test]
fn wrong_number_of_breaks() {
    let t = paper_line_with("breaks = [0.045]", "breaks = [0.03, 0.06]");
    rejects(
        &t,
        "breaks = [0.03, 0.06]",
        "fuzzy.x.breaks",
        "expected 1 breaks",
    );
}

#[test]
fn non_positive_width() {
    let t = paper_line_with("widths = [0.0045]", "widths = [-0.0045]");
    rejects(
        &t,
        "widths = [-0.0045]",
        "fuzzy.x.widths[0]",
        "expected a positive sigmoid width",
    );
}

#[test]
fn non_positive_sigma_and_eps() {
    let t = paper_line_with("sigma1 = 0.1", "sigma1 = 0.0");
    rejects(
        &t,
        "sigma1",
        "synthesis.sigma1",
        "expected a positive number",
    );
    let t = paper_line_with("eps2 = 0.001", "eps2 = -0.001");
    rejects(&t, "eps2", "synthesis.eps2", "expected a positive number");
}

#[test]
fn certify_grid_out_of_range() {
    let t = paper_line_with("certify_grid = 21", "certify_grid = 1");
    rejects(
        &t,
        "certify_grid",
        "synthesis.certify_grid",
        "expected 2 to 201 points per axis, found 1",
    );
    let t = paper_line_with("certify_grid = 21", "certify_grid = -3");
    rejects(&t, "certify_grid", "synthesis.certify_grid", "");
    let t = paper_line_with("certify_grid = 21", "sample_rate_hz = 0.0");
    rejects(
        &t,
        "sample_rate_hz",
        "synthesis.sample_rate_hz",
        "expected a control rate from 0.001 to 1000000 Hz, found 0",
    );
}

#[test]
fn name_not_an_identifier() {
    for bad in ["paper-line", "fn", "2line", "PaperLine", ""] {
        let t = paper_line_with("name = \"paper_line\"", &format!("name = \"{bad}\""));
        rejects(
            &t,
            "name = ",
            "name",
            "expected a snake_case Rust identifier",
        );
    }
}

#[test]
fn reference_shapes() {
    let t = paper_line_with(
        "b_r = [[-0.0005], [-0.002], [0.00175]]",
        "b_r = [[-0.0005], [-0.002, 1.0], [0.0018]]",
    );
    rejects(
        &t,
        "b_r",
        "reference.b_r[1]",
        "expected 1 entries like row 0",
    );
    let t = paper_line_with("{ from = 0.0, r = [1.0] }", "{ from = 1.0, r = [1.0] }");
    rejects(
        &t,
        "schedule",
        "reference.schedule[0].from",
        "expected the first segment to start at 0",
    );
    let t = paper_line_with(
        "initial = [0.06, 0.06, 0.03]",
        "initial = [0.06, 0.06, 0.3]",
    );
    rejects(
        &t,
        "initial",
        "reference.initial",
        "expected a point inside the workspace",
    );
}

/// The paper's eqs. (22)-(24) exactly as printed: eq. (23) is attached to "around 0" and
/// eq. (24) to "around 0.075" (docs/conventions.md erratum 2).
const LITERAL_Y: &str = "[fuzzy.y]
values = [-0.075, 0.0, 0.075]
terms = [
  { fall = { at = -0.03, width = 0.0075 } },
  { rise = { at = 0.03, width = 0.0075 } },
  { rise = { at = -0.03, width = 0.0075 }, fall = { at = 0.03, width = 0.0075 } },
]";

const PARTITION_Y: &str = "[fuzzy.y]
values = [-0.075, 0.0, 0.075]
breaks = [-0.03, 0.03]
widths = [0.0075, 0.0075]";

#[test]
fn label_swap_is_an_error_unless_allowed() {
    let t = paper_line_with(PARTITION_Y, LITERAL_Y);
    let err = rejects(&t, "terms = [", "fuzzy.y.terms", "label swap");
    assert!(
        err.contains("rule(s) 2, 5"),
        "names the affected rules: {err}"
    );

    let allowed = t.replacen(
        "fidelity_grid = 41\n",
        "fidelity_grid = 41\nallow_label_mismatch = true\n",
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "allowed.toml", &allowed);
    let run = synth(&["check", path.to_str().unwrap(), "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["labels_consistent"], false);
}

#[test]
fn memberships_that_do_not_sum_to_one() {
    let bad = LITERAL_Y.replace(
        "{ rise = { at = 0.03, width = 0.0075 } }",
        "{ rise = { at = 0.05, width = 0.0075 } }",
    );
    let t = paper_line_with(PARTITION_Y, &bad).replacen(
        "fidelity_grid = 41\n",
        "fidelity_grid = 41\nallow_label_mismatch = true\n",
        1,
    );
    rejects(
        &t,
        "terms = [",
        "fuzzy.y.terms",
        "expected memberships that sum to 1 within 1e-12",
    );
}

#[test]
fn unreadable_file() {
    // A missing file is an I/O failure (exit 1), not an invalid spec.
    let run = synth(&["check", "/nonexistent/spec.toml"]);
    assert_eq!(run.code, synth::exit::FAILURE);
    assert!(
        run.stderr.contains("/nonexistent/spec.toml")
            && run.stderr.contains("cannot read the spec file")
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    let t = paper_line_with("sigma1 = 0.1", "sigma1 = -0.1").replacen(
        "widths = [0.0045]",
        "widths = [0.0]",
        1,
    );
    let run = {
        let dir = tempfile::tempdir().unwrap();
        let path = temp_spec(&dir, "two.toml", &t);
        synth(&["check", path.to_str().unwrap()])
    };
    assert_eq!(run.code, INVALID_SPEC);
    assert!(
        run.stderr.contains("synthesis.sigma1") && run.stderr.contains("fuzzy.x.widths[0]"),
        "{}",
        run.stderr
    );
}

#[test]
fn synthesis_options_of_issue_6() {
    let with =
        |extra: &str| paper_line_with("certify_grid = 21", &format!("certify_grid = 21\n{extra}"));
    rejects(
        &with("objective = \"fastest\""),
        "objective",
        "synthesis.objective",
        "unknown variant `fastest`, expected one of `feasibility`, `max-decay`, `min-gain`",
    );
    rejects(
        &with("objective = \"max-decay\""),
        "objective",
        "synthesis.objective",
        "the decay rate is unbounded",
    );
    rejects(
        &with("objective = \"max-decay\"\nsample_rate_hz = 40.0\ndecay_rate = 0.5"),
        "decay_rate",
        "synthesis.decay_rate",
        "remove decay_rate",
    );
    rejects(
        &with("max_tendon_speed = [0.1, 0.1, 0.1]"),
        "max_tendon_speed",
        "synthesis.max_tendon_speed",
        "set it too",
    );
    rejects(
        &with("decay_rate = 0.1\nmax_initial_error = 0.005\nmax_tendon_speed = [0.1, -0.1, 0.1]"),
        "max_tendon_speed",
        "synthesis.max_tendon_speed[1]",
        "expected a positive number, found -0.1",
    );
    rejects(
        &with("max_initial_error = 0.005"),
        "max_initial_error",
        "synthesis.max_initial_error",
        "set synthesis.decay_rate > 0",
    );
    rejects(
        &with("objective = \"min-gain\"\ndecay_rate = 0.1"),
        "objective",
        "synthesis.objective",
        "max_initial_error",
    );
    rejects(
        &with("model_error_bound = -0.1"),
        "model_error_bound",
        "synthesis.model_error_bound",
        "expected a non-negative bound",
    );
    rejects(
        &with("decay_rate = -1.0"),
        "decay_rate",
        "synthesis.decay_rate",
        "expected a non-negative decay rate",
    );
    // With A_r != 0 no decay rate is asked for (the invariance of E is an assumption there):
    // the ellipse spec with an initial-error size is accepted.
    let ellipse = std::fs::read_to_string(arcsynth_tests::spec("paper_ellipse.toml")).unwrap();
    let t = ellipse.replace("[synthesis]\n", "[synthesis]\nmax_initial_error = 0.005\n");
    assert_ne!(t, ellipse);
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "ellipse.toml", &t);
    let run = synth(&["check", path.to_str().unwrap()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn a_sigmoid_the_integer_controller_cannot_resolve() {
    // 1e-12 m is a valid width, but a fixed-point controller's position unit cannot
    // resolve it: refused before any solve, pointing at output.float.
    let t = paper_line_with("widths = [0.0045]", "widths = [1e-12]")
        .replace("float = \"f32\"", "float = \"fixed\"");
    rejects(
        &t,
        "float = \"fixed\"",
        "output.float",
        "cannot be evaluated at the fixed-point resolution",
    );
}

#[test]
fn imperfections_beyond_what_a_real_loop_can_mean() {
    let t = paper_line_with(
        "[simulation]\n",
        "[simulation.sensor]\nnoise = [0.5, 0.0, 0.0]\n\n[simulation]\n",
    );
    rejects(
        &t,
        "noise = [0.5",
        "simulation.sensor.noise[0]",
        "expected a standard deviation (m) from 0 to 0.1, found 0.5",
    );
    let t = paper_line_with(
        "[simulation]\n",
        "[simulation.actuator]\nbacklash = -1e-4\n\n[simulation]\n",
    );
    rejects(
        &t,
        "backlash",
        "simulation.actuator.backlash",
        "expected a play width (m)",
    );
}

#[test]
fn a_c_module_needs_a_name_c_does_not_reserve() {
    let t = paper_line_with("name = \"paper_line\"", "name = \"_line\"");
    assert!(t.contains("c = true"), "paper_line ships C");
    rejects(&t, "name = ", "name", "C reserves names beginning with `_`");
}

#[test]
fn integral_action_needs_a_rate_and_no_integers_yet() {
    let with =
        |extra: &str| paper_line_with("certify_grid = 21", &format!("certify_grid = 21\n{extra}"));
    rejects(
        &with("integral = true"),
        "integral",
        "synthesis.integral",
        "set synthesis.sample_rate_hz too",
    );
    let fixed = with("integral = true\nsample_rate_hz = 40.0").replacen(
        "float = \"f32\"",
        "float = \"fixed\"",
        1,
    );
    rejects(
        &fixed,
        "float",
        "output.float",
        "the integer controller has no integral action yet",
    );
}

#[test]
fn model_error_vertices_that_nothing_reads() {
    // Without certify_grid, robust or prove the vertices would change neither the design
    // nor any report: refused, not silently ignored.
    let text = paper_line_with(
        "certify_grid = 21",
        "model_error_vertices = [[[0.1, 0.1, 0.1], [0.1, 0.1, 0.1], [0.1, 0.1, 0.1]]]",
    );
    rejects(
        &text,
        "model_error_vertices",
        "synthesis.model_error_vertices",
        "the vertices act only where the true J(eta) is used",
    );
}
