//! One witness per verdict, and `synth certify` agreeing with `synth solve`
//! (docs/certification.md, "Certifying given gains"): every claim of a certify verdict rests
//! on one `X`, the file's own when the independent check certifies the gains with it; a
//! gains file `synth solve` wrote is certified by `synth certify` with default flags; and
//! gains for which no `X` exists are not certified (exit 6), not "infeasible".

use arcsynth_tests::{paper_line_with, root, synth, temp_spec};
use synth::exit;
use toml::Value;

/// The shipped gains file of `name` with `edit` applied to its TOML, written to `dir`.
fn edited(dir: &tempfile::TempDir, name: &str, edit: impl FnOnce(&mut Value)) -> String {
    let path = root().join(format!("generated/gains/{name}.gains.toml"));
    let mut v: Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    edit(&mut v);
    let out = dir.path().join(format!("{name}.gains.toml"));
    std::fs::write(&out, toml::to_string(&v).unwrap()).unwrap();
    out.display().to_string()
}

/// `certify --json`'s answer for a gains file of spec `name`.
fn certify(name: &str, gains: &str, extra: &[&str]) -> (i32, serde_json::Value, String) {
    let spec = root().join(format!("specs/{name}.toml"));
    let mut args = vec![
        "certify",
        spec.to_str().unwrap(),
        "--gains",
        gains,
        "--json",
    ];
    args.extend(extra);
    let run = synth(&args);
    let v = serde_json::from_str(&run.stdout).unwrap_or(serde_json::Value::Null);
    (run.code, v, run.stderr)
}

fn x_of(v: &Value) -> Vec<f64> {
    v["certificate"]["X"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_float().unwrap()))
        .collect()
}

#[test]
fn the_file_s_own_x_is_the_witness_when_it_carries_the_certificate() {
    let gains = root().join("generated/gains/firmware_line.gains.toml");
    let (code, v, err) = certify("firmware_line", gains.to_str().unwrap(), &[]);
    assert_eq!(code, exit::OK, "{err}");
    assert_eq!(v["witness"], "the gains file's X");
    let file: Value = toml::from_str(&std::fs::read_to_string(&gains).unwrap()).unwrap();
    let reported: Vec<f64> = v["X"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    assert_eq!(
        reported,
        x_of(&file),
        "the verdict's X is the file's, exactly"
    );
}

#[test]
fn a_scaled_x_is_not_the_witness_of_any_claim() {
    // X times 10 no longer bounds the tendon speeds by 0.3 m/s (0.94 with it): the file's X
    // fails, so the search's X is the witness of every claim. It carries the grid and the
    // rendered check, but the proof with it leaves a box at the workspace's corner
    // unproved: with one witness the verdict is "not certified" (the earlier two-witness
    // verdict proved with the file's X and bounded the speeds with the search's).
    let dir = tempfile::tempdir().unwrap();
    let gains = edited(&dir, "firmware_line", |v| {
        for row in v["certificate"]["X"].as_array_mut().unwrap() {
            for x in row.as_array_mut().unwrap() {
                *x = Value::Float(10.0 * x.as_float().unwrap());
            }
        }
    });
    let scaled = x_of(&toml::from_str(&std::fs::read_to_string(&gains).unwrap()).unwrap());
    let (code, v, err) = certify("firmware_line", &gains, &[]);
    assert_eq!(code, exit::OK, "{err}");
    assert_eq!(v["witness"], "the X of certify's search");
    let reported: Vec<f64> = v["X"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    assert_ne!(reported, scaled);
    assert_eq!(v["rendered"]["certified"], true);
    let (code, v, err) = certify("firmware_line", &gains, &["--prove"]);
    assert_eq!(code, exit::NOT_CERTIFIED, "{err}");
    assert_eq!(v["witness"], "the X of certify's search");
    let fraction = v["proof"]["proved_fraction"].as_f64().unwrap();
    assert!(fraction < 1.0, "{fraction}");
}

#[test]
fn gains_with_no_x_at_all_are_not_certified_rather_than_infeasible() {
    let dir = tempfile::tempdir().unwrap();
    // Rule 1's F times 1.1: no X exists (the file's fails, the search finds none).
    let bumped = edited(&dir, "firmware_line", |v| {
        for row in v["rule"][0]["F"].as_array_mut().unwrap() {
            for x in row.as_array_mut().unwrap() {
                *x = Value::Float(1.1 * x.as_float().unwrap());
            }
        }
    });
    let (code, v, err) = certify("firmware_line", &bumped, &[]);
    assert_eq!(code, exit::NOT_CERTIFIED, "{err}");
    assert_eq!(v["status"], "not-certified", "{v}");
    assert_eq!(v["witness"], "the gains file's X", "{v}");
    let why = v["search_error"].as_str().unwrap();
    assert!(
        why.contains("no solution for these gains") && !why.contains("raise sigma1"),
        "{why}"
    );
    // The same gains with no X recorded: exit 6, and the reason is the search's.
    let dir2 = tempfile::tempdir().unwrap();
    let bare = edited(&dir2, "firmware_line", |v| {
        let t = v.as_table_mut().unwrap();
        t.remove("certificate");
        for row in t["rule"][0]["F"].as_array_mut().unwrap() {
            for x in row.as_array_mut().unwrap() {
                *x = Value::Float(1.1 * x.as_float().unwrap());
            }
        }
    });
    let (code, _, err) = certify("firmware_line", &bare, &[]);
    assert_eq!(code, exit::NOT_CERTIFIED, "{err}");
    assert!(
        err.contains("found none") && !err.contains("raise sigma1"),
        "{err}"
    );
}

#[test]
fn certify_certifies_what_solve_wrote_for_a_fast_pi_design() {
    // Integral action at 40 Hz with decay rate 11.5 1/s: solve's X has an eigenvalue near
    // 3182, outside the search's default X <= 1000 I; the file's own X is the witness.
    let text = paper_line_with(
        "certify_grid = 21",
        "integral = true\nsample_rate_hz = 40.0\ndecay_rate = 11.5",
    );
    let dir = tempfile::tempdir().unwrap();
    let spec = temp_spec(&dir, "fast_pi.toml", &text);
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-code",
    ]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let gains = out.join("paper_line.gains.toml");
    let run = synth(&[
        "certify",
        spec.to_str().unwrap(),
        "--gains",
        gains.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["witness"], "the gains file's X");
    // At X <= 5000 I Clarabel stops at reduced accuracy with a margin below the one it
    // reaches at 2000 I: the report does not call that point's margin the best.
    let (s, g) = (spec.to_str().unwrap(), gains.to_str().unwrap());
    let run = synth(&["certify", s, "--gains", g, "--x-max", "5000"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("AlmostSolved, reduced accuracy: not the best margin")
            && !run.stdout.contains("best margin over"),
        "{}",
        run.stdout
    );
}

/// The `[synthesis]` additions of one combination of options, or `None` where the spec
/// would be refused (a field needs another).
fn combination(
    integral: bool,
    objective: &str,
    rate: bool,
    error: &str,
    limit: bool,
) -> Option<String> {
    if (integral && !rate) || (objective == "min-gain" && !limit) {
        return None;
    }
    if objective == "max-decay" && !(limit || rate) {
        return None;
    }
    let mut s = format!("objective = \"{objective}\"\n");
    if integral {
        s.push_str("integral = true\n");
    }
    if rate {
        s.push_str("sample_rate_hz = 40.0\n");
    }
    match error {
        "polytope" => s.push_str(
            "certify_grid = 3\nmodel_error_vertices = [[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [[0.05, 0.05, 0.05], [0.05, 0.05, 0.05], [0.05, 0.05, 0.05]]]\n",
        ),
        "norm" => s.push_str("model_error_bound = 0.01\n"),
        _ => {}
    }
    if limit {
        s.push_str("max_initial_error = 0.005\nmax_tendon_speed = [1.0, 1.0, 1.0]\n");
        if objective != "max-decay" {
            s.push_str("decay_rate = 0.1\n");
        }
    }
    Some(s)
}

#[test]
fn every_gains_file_solve_writes_is_certified_by_certify_with_its_own_x() {
    let mut certified = 0;
    let mut tried = Vec::new();
    for integral in [false, true] {
        for objective in ["feasibility", "min-gain", "max-decay"] {
            for rate in [false, true] {
                for error in ["none", "polytope", "norm"] {
                    for limit in [false, true] {
                        let Some(add) = combination(integral, objective, rate, error, limit) else {
                            continue;
                        };
                        let text = paper_line_with("certify_grid = 21", &add);
                        let dir = tempfile::tempdir().unwrap();
                        let spec = temp_spec(&dir, "combo.toml", &text);
                        let out = dir.path().join("out");
                        let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
                        let run = synth(&["solve", s, "--out", o, "--no-code"]);
                        tried.push((add.replace('\n', "; "), run.code));
                        if run.code != exit::OK {
                            // Infeasible levels write nothing: nothing to certify.
                            assert!(!out.exists(), "{add}: {}", run.stderr);
                            continue;
                        }
                        let g = out.join("paper_line.gains.toml");
                        let run = synth(&["certify", s, "--gains", g.to_str().unwrap(), "--json"]);
                        assert_eq!(run.code, exit::OK, "{add}: {}{}", run.stdout, run.stderr);
                        let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
                        assert_eq!(v["witness"], "the gains file's X", "{add}");
                        certified += 1;
                    }
                }
            }
        }
    }
    assert!(certified >= 20, "{certified} certified of {tried:#?}");
    println!(
        "{certified} of {} combinations solved, each certified by certify with its own X",
        tried.len()
    );
}

#[test]
fn huge_levels_solve_and_certify() {
    // sigma = 1e6 (no attenuation to speak of, but a valid level): the solve and the
    // certify of its file succeed, P and PI (it stopped with DualInfeasible after one
    // iteration on OpenBLAS).
    for add in ["", "integral = true\nsample_rate_hz = 40.0\n"] {
        let text = paper_line_with("certify_grid = 21", add)
            .replace("sigma1 = 0.1", "sigma1 = 1e6")
            .replace("sigma2 = 0.1", "sigma2 = 1e6");
        let dir = tempfile::tempdir().unwrap();
        let spec = temp_spec(&dir, "huge.toml", &text);
        let out = dir.path().join("out");
        let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
        let run = synth(&["solve", s, "--out", o, "--no-code"]);
        assert_eq!(run.code, exit::OK, "{add}: {}", run.stderr);
        let g = out.join("paper_line.gains.toml");
        let run = synth(&["certify", s, "--gains", g.to_str().unwrap()]);
        assert_eq!(run.code, exit::OK, "{add}: {}{}", run.stdout, run.stderr);
    }
}

#[test]
fn pi_at_the_highest_rate_certifies() {
    // Integral action at 1e6 Hz, the largest rate a spec accepts (its certify exited 6 the
    // way the fast PI design did): certify with default flags certifies solve's file, with
    // the file's X as its witness.
    let text = paper_line_with("certify_grid = 21", "integral = true\nsample_rate_hz = 1e6");
    let dir = tempfile::tempdir().unwrap();
    let spec = temp_spec(&dir, "pi_1mhz.toml", &text);
    let out = dir.path().join("out");
    let (s, o) = (spec.to_str().unwrap(), out.to_str().unwrap());
    let run = synth(&["solve", s, "--out", o, "--no-code"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let g = out.join("paper_line.gains.toml");
    let run = synth(&["certify", s, "--gains", g.to_str().unwrap(), "--json"]);
    assert_eq!(run.code, exit::OK, "{}{}", run.stdout, run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["witness"], "the gains file's X");
}
