//! `synth solve`: its JSON has the design's shape, outcomes are typed, output is
//! deterministic, and nothing is written for an uncertified design. (That every shipped spec
//! solves, certifies and gives its checked-in gains is `golden.rs`.)

use arcsynth_tests::{paper_line_with, spec, synth, temp_spec};
use serde_json::Value;
use synth::exit;

fn solve_json(spec_path: &std::path::Path, out: &std::path::Path) -> (i32, Value, String) {
    let run = synth(&[
        "solve",
        spec_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-code",
        "--json",
    ]);
    let v: Value = serde_json::from_str(&run.stdout).unwrap_or(Value::Null);
    (run.code, v, run.stderr)
}

#[test]
fn line_specs_have_g_at_round_off_and_say_why() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "paper_line.toml",
        "paper_line_sigma100.toml",
        "prototype_line.toml",
    ] {
        let (code, v, err) = solve_json(&spec(name), dir.path());
        assert_eq!(code, 0, "{err}");
        assert_eq!(v["n_j_dropped"], true, "{name}: A_r = 0 must drop N_j");
        let max_g = v["gains"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|g| {
                g["G"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .flat_map(|r| r.as_array().unwrap().clone())
            })
            .map(|x| x.as_f64().unwrap().abs())
            .fold(0.0, f64::max);
        assert!(max_g < 1e-14, "{name}: |G| = {max_g}");
    }
    // The text output states it.
    let run = synth(&[
        "solve",
        spec("paper_line.toml").to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
        "--no-code",
    ]);
    assert!(
        run.stdout
            .contains("N_j was dropped and every G_j is exactly 0"),
        "{}",
        run.stdout
    );
    // The ellipse (A_r != 0) keeps N_j, and its G_j are not zero.
    let (_, v, _) = solve_json(&spec("paper_ellipse.toml"), dir.path());
    assert_eq!(v["n_j_dropped"], false);
    assert!(v["gains"][0]["G"][0][0].as_f64().unwrap().abs() > 1e-3);
}

/// Specs whose solves are quick and cover the shapes of a design: P without and with
/// `N_j`, PI (`K_j`, a 6 x 6 `X`), and the counterexample-guided rounds with their proof.
/// (Every shipped spec is solved once, and matched to its checked-in gains byte for byte,
/// by `golden.rs`.)
const SHAPES: [&str; 4] = [
    "paper_line.toml",
    "paper_ellipse.toml",
    "prototype_realistic_pi.toml",
    "firmware_line.toml",
];

#[test]
fn solve_json_has_the_designs_shape() {
    let dir = tempfile::tempdir().unwrap();
    for name in SHAPES {
        let file = spec(name);
        let (code, v, err) = solve_json(&file, dir.path());
        assert_eq!(code, 0, "{}: {err}", file.display());
        assert_eq!(v["status"], "certified");
        assert!(v["margin"].as_f64().unwrap() >= 0.0);
        assert!(v["solve_time_ms"].as_f64().unwrap() > 0.0);
        let rules = v["rules"].as_u64().unwrap() as usize;
        let gains = v["gains"].as_array().unwrap();
        assert_eq!(gains.len(), rules);
        let integral = synth::spec::Spec::load(&file).unwrap().synthesis.integral;
        for g in gains {
            assert_eq!(g["point"].as_array().unwrap().len(), 3);
            assert_eq!(g["F"].as_array().unwrap().len(), 3);
            assert_eq!(g["G"].as_array().unwrap().len(), 3);
            assert_eq!(g.get("K").is_some(), integral, "{}", file.display());
        }
        // X is n x n: 3 x 3, or 6 x 6 with integral action.
        let n = if integral { 6 } else { 3 };
        let x = v["X"].as_array().unwrap();
        assert_eq!(x.len(), n);
        assert!(x.iter().all(|r| r.as_array().unwrap().len() == n));
        let name = v["spec"].as_str().unwrap();
        assert!(dir.path().join(format!("{name}.gains.toml")).is_file());
    }
}

#[test]
fn gains_and_code_are_byte_identical_across_runs() {
    // Two runs into the same folder (the header names the paths it was given).
    let d = tempfile::tempdir().unwrap();
    for file in SHAPES.map(spec) {
        let name = file.file_stem().unwrap().to_str().unwrap();
        let mut runs = Vec::new();
        for _ in 0..2 {
            let run = synth(&[
                "solve",
                file.to_str().unwrap(),
                "--out",
                d.path().to_str().unwrap(),
                "--code",
                d.path().join("src").to_str().unwrap(),
            ]);
            assert_eq!(run.code, 0, "{}", run.stderr);
            let read = |p: std::path::PathBuf| std::fs::read_to_string(p).unwrap();
            runs.push((
                read(d.path().join(format!("{name}.gains.toml"))),
                read(d.path().join("src").join(format!("{name}.rs"))),
            ));
        }
        assert!(runs[0].0 == runs[1].0, "{name}: two gains files differ");
        assert!(runs[0].1 == runs[1].1, "{name}: two renders differ");
    }
}

#[test]
fn infeasible_levels_are_reported_and_nothing_is_written() {
    // 2 sigma2^2 = 2e-4 < eps2 = 1e-3: the r block alone rules every design out.
    let text = paper_line_with("sigma2 = 0.1\n", "sigma2 = 0.01\n");
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "tight.toml", &text);
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-code",
    ]);
    assert_eq!(run.code, exit::INFEASIBLE, "{}", run.stderr);
    for needle in [
        "infeasible",
        "sigma1 = 0.1",
        "sigma2 = 0.01",
        "eps1 = 0.001",
        "eps2 = 0.001",
        "To relax",
        "2 sigma2^2",
    ] {
        assert!(
            run.stderr.contains(needle),
            "`{needle}` missing from: {}",
            run.stderr
        );
    }
    assert!(
        !out.exists(),
        "nothing may be written for an uncertified design"
    );
    let (code, v, _) = solve_json(&path, &out);
    assert_eq!(code, exit::INFEASIBLE);
    assert_eq!(v["status"], "infeasible");
    assert!(!out.exists());
}

#[test]
fn solve_rejects_an_invalid_spec_without_writing() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(
        &dir,
        "bad.toml",
        &paper_line_with("sigma1 = 0.1", "sigma1 = -0.1"),
    );
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-code",
    ]);
    assert_eq!(run.code, exit::INVALID_SPEC);
    assert!(run.stderr.contains("synthesis.sigma1"));
    assert!(!out.exists());
}

#[test]
fn grid_check_holds_everywhere_on_the_fuzzy_model_and_is_reported_on_the_true_jacobian() {
    use synth::lmi::SolveSettings;
    use synth::spec::Spec;
    use synth::verify::grid_check;
    let line = spec("paper_line.toml");
    let spec = Spec::load(&line).unwrap();
    let problem = synth::synthesis::problem_of(&spec);
    let points: Vec<_> = spec.model.local.iter().map(|m| m.point).collect();
    let d = synth::synthesis::synthesize(&problem, &points, &SolveSettings::default()).unwrap();
    // With the fuzzy model B~(eta) as the plant, Xi(eta) = sum w_i w_j Xi_ij: it must hold
    // at every point for a certified design.
    let fuzzy = |eta: &[f64; 3]| Some(spec.model.blend(eta));
    let r = grid_check(
        &problem,
        &fuzzy,
        &[],
        &spec.model.rules,
        &spec.workspace,
        &d.gains(),
        11,
    );
    assert_eq!(r.holds, r.points, "{r:?}");
    // With the true J(eta) it is a measurement; the paper's design fails somewhere.
    let truth = |eta: &[f64; 3]| spec.manipulator.jacobian(eta);
    let r = grid_check(
        &problem,
        &truth,
        &[],
        &spec.model.rules,
        &spec.workspace,
        &d.gains(),
        11,
    );
    assert_eq!(r.points, 1331);
    assert!(r.fraction > 0.0 && r.fraction < 1.0, "{r:?}");
    assert!(r.worst_margin < 0.0);
    // `synth solve` records it for a spec that asks (paper_line: certify_grid = 21).
    let dir = tempfile::tempdir().unwrap();
    let (code, v, err) = solve_json(&line, dir.path());
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["true_jacobian"]["points"], 9261);
    let text = std::fs::read_to_string(dir.path().join("paper_line.gains.toml")).unwrap();
    assert!(text.contains("[certificate.true_jacobian]"), "{text}");
}

/// `synthesis.sample_rate_hz`: the discrete Lyapunov condition of the Euler-discretised
/// loop, imposed in the synthesis and checked independently, holds on the plant too.
#[test]
fn sample_rate_condition_is_imposed_checked_and_holds_in_sampled_simulation() {
    use synth::lmi::SolveSettings;
    use synth::sim::{self, Fuzzy, Setup, Timing};
    use synth::spec::Spec;
    use synth::verify::{self, Worst};

    let dir = tempfile::tempdir().unwrap();
    let text = paper_line_with("certify_grid = 21\n", "sample_rate_hz = 2.0\n");
    let path = temp_spec(&dir, "paper_line.toml", &text);
    let sampled = Spec::load(&path).unwrap();
    let continuous = Spec::load(&spec("paper_line.toml")).unwrap();
    let points: Vec<_> = sampled.model.local.iter().map(|m| m.point).collect();
    let problem = synth::synthesis::problem_of(&sampled);
    assert_eq!(problem.sample_period, Some(0.5));
    let design =
        synth::synthesis::synthesize(&problem, &points, &SolveSettings::default()).unwrap();
    assert!(design.certificate.certified);
    // The continuous-time design fails the 2 Hz condition, and the check names it.
    let paper = synth::synthesis::synthesize(
        &synth::synthesis::problem_of(&continuous),
        &points,
        &SolveSettings::default(),
    )
    .unwrap();
    let c = verify::verify(&problem, &paper.x, &paper.f, &paper.k, &paper.g);
    assert!(!c.certified);
    assert!(matches!(c.worst, Worst::Sampled(..)), "{:?}", c.worst);
    // On the plant at 2 Hz with the paper's dJ: the rate-aware design tracks, the
    // continuous one does not.
    let run = |f: &[synth::mat3::Mat3], s: &Spec| {
        let mut setup = Setup::from_spec(s);
        setup.timing = Timing::Sampled { rate: 2.0 };
        let gains = synth::gains::GainsFile::from_design(
            s,
            "x",
            &synth::synthesis::Design {
                f: f.to_vec(),
                ..design.clone()
            },
        );
        let c = Fuzzy::new(s, gains, "fuzzy".into());
        sim::simulate(&setup, &c).unwrap()
    };
    let good = run(&design.f, &sampled);
    assert!(
        good.stopped.is_none() && good.indices.final_error < 1e-3,
        "{:?}",
        good.indices
    );
    let bad = run(&paper.f, &continuous);
    assert!(
        bad.stopped.is_some() || bad.indices.final_error > 1e-2,
        "{:?}",
        bad.indices
    );
    assert!(good.indices.iae < bad.indices.iae);
}

#[test]
fn a_too_large_model_error_polytope_is_infeasible_and_named() {
    let src = std::fs::read_to_string(spec("firmware_line.toml")).unwrap();
    let text = src.replace(
        "[[0.2, 0.2, 0.2], [0.2, 0.2, 0.2], [0.2, 0.2, 0.2]],",
        "[[2.0, 2.0, 2.0], [2.0, 2.0, 2.0], [2.0, 2.0, 2.0]],",
    );
    assert_ne!(src, text);
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "firmware_line.toml", &text);
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-code",
    ]);
    assert_eq!(run.code, exit::INFEASIBLE, "{}", run.stderr);
    for needle in [
        "model_error_vertices",
        "250 grid points",
        "sampled-data condition at 40 Hz",
    ] {
        assert!(run.stderr.contains(needle), "`{needle}` in: {}", run.stderr);
    }
    assert!(!out.exists(), "nothing is written for an infeasible design");
}
