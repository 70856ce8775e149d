//! The arm's own dynamics in the simulation (docs/dynamics.md): a bending mode between the
//! commanded pose and the measured tip, and an actuator lag. The shipped firmware designs,
//! proved on the whole workspace for the kinematic plant, lose stability on an arm with a
//! 7-Hz mode at a damping ratio of 0.27, as they did on a physics model of the arm; slower
//! designs and the Jacobian baseline do not.

use arcsynth_tests::{root, spec, synth, temp_spec};
use serde_json::Value;
use synth::exit;

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// `synth simulate SPEC --json EXTRA...` (the shipped gains).
fn simulate(name: &str, extra: &[&str]) -> Value {
    arcsynth_tests::simulate_shipped(name.trim_end_matches(".toml"), extra)
}

fn diverged(v: &Value) -> bool {
    !v["left_workspace_at"].is_null() || !v["stopped"].is_null()
}

const MODE_7HZ: &[&str] = &["--mode-frequency", "7", "--mode-damping", "0.27"];

#[test]
fn firmware_designs_lose_stability_on_an_arm_with_a_7_hz_mode() {
    for name in ["firmware_line.toml", "firmware_line_pi.toml"] {
        // At the firmware's 40 Hz, with the spec's model error.
        let plain = simulate(name, &["--rate", "40"]);
        assert!(!diverged(&plain), "{name}: {plain}");
        assert!(
            plain["final_error"].as_f64().unwrap() < 1e-3,
            "{name}: {plain}"
        );
        let mut args = vec!["--rate", "40"];
        args.extend_from_slice(MODE_7HZ);
        let mode = simulate(name, &args);
        assert!(diverged(&mode), "{name} survived the mode: {mode}");
        assert_eq!(mode["dynamics"]["mode"]["frequency_hz"], 7.0);
        // The P design's command leaves the bound its header certifies on the Lyapunov
        // ellipsoid (so the state has left it) and reaches the clamp at the limit.
        if name == "firmware_line.toml" {
            let bound = generated::firmware_line::TENDON_BOUND.unwrap();
            let limit = f64::from(generated::firmware_line::MAX_TENDON_SPEED[0]);
            let top = mode["max_tendon_speed"].as_f64().unwrap();
            assert!(top > bound.iter().copied().fold(0.0, f64::max), "{mode}");
            assert!(top <= limit, "{mode}");
        }
    }
}

#[test]
fn slower_loops_and_the_jacobian_baseline_survive() {
    // prototype_line's local loops (poles near -7.5 1/s) on a 12-Hz mode at 0.39.
    let v = simulate(
        "prototype_line.toml",
        &["--mode-frequency", "12", "--mode-damping", "0.39"],
    );
    assert!(!diverged(&v), "{v}");
    assert!(v["final_error"].as_f64().unwrap() < 1e-4, "{v}");
    // The Jacobian closed loop (gain 0.1 1/s) on firmware_line's task with the 7-Hz mode.
    let path = spec("firmware_line.toml");
    let design = root().join("generated/gains/firmware_line.gains.toml");
    let mut args = vec![
        "compare",
        s(&path),
        "--design",
        s(&design),
        "--json",
        "--rate",
        "40",
    ];
    args.extend_from_slice(MODE_7HZ);
    let run = synth(&args);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).unwrap();
    let rows = v["controllers"].as_array().unwrap();
    let jacobian = rows
        .iter()
        .find(|r| r["controller"] == "Jacobian closed loop")
        .unwrap();
    assert!(!diverged(jacobian), "{jacobian}");
    assert!(
        jacobian["final_error"].as_f64().unwrap() < 1e-3,
        "{jacobian}"
    );
    assert!(diverged(&rows[0]), "{}", rows[0]);
}

#[test]
fn the_routh_bound_separates_stable_from_unstable_modes() {
    // docs/dynamics.md: a local loop pole -lambda with a mode (omega, zeta) is stable iff
    // lambda < 2 zeta omega. firmware_line's poles along its path are 35 to 41 1/s; at
    // zeta = 0.27 the bound 2 zeta omega is 23.8 1/s at 7 Hz, 33.9 at 10 Hz (below every
    // pole: the mode grows wherever the run goes), 40.7 at 12 Hz and 47.5 at 14 Hz (above
    // them). Continuous control, so that no sampling delay blurs the bound.
    let kinematic = simulate("firmware_line.toml", &[]);
    let largest = kinematic["max_error"].as_f64().unwrap();
    for (f, stable) in [
        ("7", false),
        ("10", false),
        ("12", true),
        ("14", true),
        ("20", true),
    ] {
        let v = simulate(
            "firmware_line.toml",
            &["--mode-frequency", f, "--mode-damping", "0.27"],
        );
        let e = v["max_error"].as_f64().unwrap();
        if stable {
            assert!(!diverged(&v) && e < 1.01 * largest, "{f} Hz: {v}");
        } else {
            assert!(diverged(&v) || e > 0.01, "{f} Hz: {v}");
        }
    }
}

/// paper_line with tight integrator tolerances and `extra` spec lines, solved afresh.
fn tight_paper_line(dir: &tempfile::TempDir, extra: &str) -> (std::path::PathBuf, String) {
    let text = std::fs::read_to_string(spec("paper_line.toml"))
        .unwrap()
        .replace("rtol = 1e-3", "rtol = 1e-7")
        .replace("atol = 1e-6", "atol = 1e-10")
        .replace("[manipulator]\n", &format!("[manipulator]\n{extra}"));
    let path = temp_spec(dir, "tight.toml", &text);
    let out = dir.path().join("out");
    let run = synth(&["solve", s(&path), "--out", s(&out), "--no-code"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let gains = out.join("paper_line.gains.toml");
    (path, gains.to_str().unwrap().to_string())
}

fn run_json(spec: &std::path::Path, gains: &str, extra: &[&str]) -> Value {
    let mut args = vec!["simulate", s(spec), "--gains", gains, "--json"];
    args.extend_from_slice(extra);
    let run = synth(&args);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    serde_json::from_str(&run.stdout).unwrap()
}

#[test]
fn a_stiff_mode_and_a_short_lag_converge_to_the_kinematic_plant() {
    // Singular perturbation: as omega grows and tau shrinks the run tends to the paper's.
    let dir = tempfile::tempdir().unwrap();
    let (path, gains) = tight_paper_line(&dir, "");
    let kinematic = run_json(&path, &gains, &[]);
    let close = |a: &Value, b: &Value, key: &str, rel: f64| {
        let (x, y) = (a[key].as_f64().unwrap(), b[key].as_f64().unwrap());
        assert!((x - y).abs() <= rel * y.abs(), "{key}: {x} against {y}");
    };
    for extra in [
        &["--mode-frequency", "500", "--mode-damping", "0.7"][..],
        &["--actuator-lag", "1e-4"][..],
    ] {
        let v = run_json(&path, &gains, extra);
        for key in ["iae", "itae", "iav"] {
            close(&v, &kinematic, key, 1e-4);
        }
        assert!(
            (v["final_error"].as_f64().unwrap() - kinematic["final_error"].as_f64().unwrap()).abs()
                < 1e-7,
            "{v}"
        );
    }
    // A slow lag or a soft mode does change the run.
    let lag = run_json(&path, &gains, &["--actuator-lag", "0.5"]);
    assert!(lag["iae"].as_f64().unwrap() > 1.01 * kinematic["iae"].as_f64().unwrap());
    // The spec's own [manipulator.dynamics] is what a run without flags simulates, and
    // --no-dynamics turns it off.
    let dir2 = tempfile::tempdir().unwrap();
    let (with, gains2) = tight_paper_line(
        &dir2,
        "dynamics = { frequency_hz = 500.0, damping_ratio = 0.7 }\n",
    );
    let v = run_json(&with, &gains2, &[]);
    assert_eq!(v["dynamics"]["mode"]["damping_ratio"], 0.7);
    close(&v, &kinematic, "iae", 1e-4);
    let off = run_json(&with, &gains2, &["--no-dynamics"]);
    assert!(off["dynamics"].is_null());
    assert_eq!(off["iae"], kinematic["iae"]);
}

#[test]
fn bad_dynamics_are_refused_with_the_field_or_flag() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("paper_line.toml")).unwrap();
    for (dynamics, field, expected) in [
        (
            "dynamics = { frequency_hz = 7.0 }",
            "manipulator.dynamics.damping_ratio",
            "needs both",
        ),
        (
            "dynamics = { frequency_hz = -7.0, damping_ratio = 0.27 }",
            "manipulator.dynamics.frequency_hz",
            "expected a natural frequency (Hz) from",
        ),
        (
            "dynamics = { frequency_hz = 7.0, damping_ratio = 0.0 }",
            "manipulator.dynamics.damping_ratio",
            "expected a damping ratio from",
        ),
        (
            "dynamics = { actuator_lag = 100.0 }",
            "manipulator.dynamics.actuator_lag",
            "expected a time constant (s) from 0 to 10",
        ),
        (
            "dynamics = { mass = 0.03 }",
            "manipulator.dynamics",
            "unknown field",
        ),
    ] {
        let bad = text.replace("[manipulator]\n", &format!("[manipulator]\n{dynamics}\n"));
        let path = temp_spec(&dir, "bad.toml", &bad);
        let run = synth(&["check", s(&path)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{dynamics}: {}", run.stderr);
        assert!(
            run.stderr.contains(field) && run.stderr.contains(expected),
            "{dynamics}: {}",
            run.stderr
        );
    }
    let line = spec("paper_line.toml");
    for (flags, expected) in [
        (
            &["--mode-frequency", "7"][..],
            "--mode-frequency: a bending mode needs its damping ratio",
        ),
        (
            &["--mode-damping", "0.3"][..],
            "--mode-damping: a bending mode needs its frequency",
        ),
        (
            &["--mode-frequency", "-1", "--mode-damping", "0.3"][..],
            "--mode-frequency (or manipulator.dynamics.frequency_hz): expected",
        ),
        (
            &["--actuator-lag", "-1"][..],
            "--actuator-lag (or manipulator.dynamics.actuator_lag)",
        ),
    ] {
        let mut args = vec!["simulate", s(&line)];
        args.extend_from_slice(flags);
        let run = synth(&args);
        assert_eq!(run.code, exit::USAGE, "{flags:?}: {}", run.stderr);
        assert!(run.stderr.contains(expected), "{flags:?}: {}", run.stderr);
    }
}

/// The local loop poles `eig(J(eta) F(eta))` of a P design with `A_r = 0` along its
/// reference's path: `u' = F(eta) e`, so `e' = J(eta) F(eta) e` there.
fn loop_poles_along_the_line(name: &str, t_end: f64) -> Vec<(f64, f64)> {
    let spec = synth::spec::Spec::load(&spec(name)).unwrap();
    let stem = name.trim_end_matches(".toml");
    let gains_path = root().join(format!("generated/gains/{stem}.gains.toml"));
    let gains = synth::gains::GainsFile::load_for(&gains_path, &spec).unwrap();
    let c = synth::controller::FuzzyController::new(spec.model.rules.clone(), &gains);
    let r = &spec.reference;
    let mut poles = Vec::new();
    for k in 0..=60 {
        let t = t_end * f64::from(k) / 60.0;
        let eta: [f64; 3] = [0, 1, 2].map(|i| r.initial[i] + r.b_r[i][0] * t);
        let j = spec.manipulator.jacobian(&eta).unwrap();
        // F(eta) column by column: the command for the error e_k (eta_r = eta - e_k).
        let mut f = [[0.0; 3]; 3];
        for col in 0..3 {
            let mut eta_r = eta;
            eta_r[col] -= 1.0;
            let u = c.control(&eta, &eta_r, &[]);
            for row in 0..3 {
                f[row][col] = u[row];
            }
        }
        let jf = synth::mat3::mul(&j, &f);
        let flat: Vec<f64> = jf.iter().flatten().copied().collect();
        poles.extend(linalg::hqr::eigenvalues(&flat, 3).unwrap());
    }
    poles
}

#[test]
fn firmware_line_s_loop_poles_lie_between_the_10_and_12_hz_bounds() {
    let poles = loop_poles_along_the_line("firmware_line.toml", 60.0);
    let fastest = poles.iter().map(|p| -p.0).fold(0.0, f64::max);
    let slowest = poles.iter().map(|p| -p.0).fold(f64::INFINITY, f64::min);
    let imag = poles.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    println!("firmware_line: -Re(lambda) from {slowest:.2} to {fastest:.2} 1/s, |Im| <= {imag:.3}");
    let bound = |f: f64| 2.0 * 0.27 * 2.0 * std::f64::consts::PI * f;
    assert!(slowest > 0.0);
    assert!(fastest > bound(10.0) && fastest < bound(12.0), "{fastest}");
}

#[test]
fn solve_says_the_certificate_does_not_cover_the_dynamics() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("paper_line.toml"))
        .unwrap()
        .replace(
            "[manipulator]\n",
            "[manipulator]\ndynamics = { frequency_hz = 7.0, damping_ratio = 0.27 }\n",
        );
    let path = temp_spec(&dir, "mode.toml", &text);
    let out = dir.path().join("out");
    let run = synth(&["solve", s(&path), "--out", s(&out), "--no-code"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("a 7 Hz bending mode (damping ratio 0.27)) are simulated, not certified"),
        "{}",
        run.stdout
    );
}

/// `synth certify` of a shipped design, its gains file as shipped, on a copy of its spec
/// with a bending mode (`[manipulator.dynamics]` is not in the design hash): the report's
/// bending-mode line.
fn mode_line(name: &str, mode: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec(&format!("{name}.toml")))
        .unwrap()
        .replace(
            "[manipulator]\n",
            &format!("[manipulator]\ndynamics = {mode}\n"),
        );
    let path = temp_spec(&dir, "mode.toml", &text);
    let g = root().join(format!("generated/gains/{name}.gains.toml"));
    let run = synth(&["certify", s(&path), "--gains", s(&g)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    run.stdout
        .lines()
        .find(|l| l.contains("bending mode"))
        .unwrap_or_else(|| panic!("no bending-mode line: {}", run.stdout))
        .to_string()
}

#[test]
fn certify_reports_where_the_frozen_loop_survives_the_mode() {
    let seven = "{ frequency_hz = 7.0, damping_ratio = 0.27 }";
    let line = mode_line("firmware_line", seven);
    assert!(
        line.contains("samples, not a proof, and not part of the certificate"),
        "{line}"
    );
    assert!(
        !line.contains("(100.0 %)") && line.contains("abscissa 1.0"),
        "{line}"
    );
    assert!(
        mode_line(
            "firmware_line",
            "{ frequency_hz = 40.0, damping_ratio = 0.27 }"
        )
        .contains("stable at 125 of 125 points (100.0 %)")
    );
    // The 12 x 12 loop of the PI design (its eigenvalues once failed to converge: an
    // infinite abscissa).
    let pi = mode_line("firmware_line_pi", seven);
    assert!(!pi.contains("inf") && !pi.contains("(100.0 %)"), "{pi}");
    assert!(
        mode_line(
            "prototype_line",
            "{ frequency_hz = 12.0, damping_ratio = 0.39 }"
        )
        .contains("(100.0 %)")
    );
}

#[test]
fn firmware_line_ff_s_loop_poles_stay_within_its_bandwidth_bound_and_it_tracks_with_the_mode() {
    // The redesign with the feedforward: every pole along the line within 12 1/s (the spec's
    // max_bandwidth, below the 6-Hz mode's 15.1 1/s at a damping ratio of 0.2), stable.
    let poles = loop_poles_along_the_line("firmware_line_ff.toml", 60.0);
    let fastest = poles.iter().map(|p| -p.0).fold(0.0, f64::max);
    let slowest = poles.iter().map(|p| -p.0).fold(f64::INFINITY, f64::min);
    let imag = poles.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    println!(
        "firmware_line_ff: -Re(lambda) from {slowest:.3} to {fastest:.3} 1/s, |Im| <= {imag:.3}"
    );
    assert!(slowest > 0.0 && fastest <= 12.0, "{slowest} {fastest}");
    // At 40 Hz with the spec's model error and its 7-Hz mode: tracks the line, ends within
    // 1 mm, tendons within the certified bound; today's firmware_line leaves the workspace.
    let v = simulate("firmware_line_ff.toml", &["--rate", "40"]);
    assert!(!diverged(&v), "{v}");
    assert!(v["final_error"].as_f64().unwrap() < 1e-3, "{v}");
    let bound = generated::firmware_line_ff::TENDON_BOUND.unwrap();
    let top = bound.iter().copied().fold(0.0, f64::max);
    assert!(v["max_tendon_speed"].as_f64().unwrap() <= top, "{v}");
}

/// The PI redesign's augmented loop `[[J F, J K], [I, 0]]` (`F`, `K` blended at the tip)
/// along the line: every pole stable and within its 8 1/s bandwidth bound (samples of the
/// line; the bound is imposed on the fuzzy model and the robust points).
#[test]
fn firmware_line_pi_mode_s_loop_poles_stay_within_its_bandwidth_bound() {
    let sp = synth::spec::Spec::load(&spec("firmware_line_pi_mode.toml")).unwrap();
    let path = root().join("generated/gains/firmware_line_pi_mode.gains.toml");
    let gains = synth::gains::GainsFile::load_for(&path, &sp).unwrap();
    let c = synth::controller::FuzzyController::new(sp.model.rules.clone(), &gains);
    let r = &sp.reference;
    let (mut fast, mut slow, mut imag) = (0.0f64, f64::INFINITY, 0.0f64);
    for k in 0..=60 {
        let eta: [f64; 3] = [0, 1, 2].map(|i| r.initial[i] + r.b_r[i][0] * f64::from(k));
        let w = c.rules.weights(&eta);
        let (f, kk) = (
            synth::mat3::weighted_sum(&w, &c.f),
            synth::mat3::weighted_sum(&w, &c.k),
        );
        let j = sp.manipulator.jacobian(&eta).unwrap();
        let (jf, jk) = (synth::mat3::mul(&j, &f), synth::mat3::mul(&j, &kk));
        let mut a = vec![0.0; 36];
        for row in 0..3 {
            for col in 0..3 {
                a[row * 6 + col] = jf[row][col];
                a[row * 6 + 3 + col] = jk[row][col];
            }
            a[(3 + row) * 6 + row] = 1.0;
        }
        for (re, im) in linalg::hqr::eigenvalues(&a, 6).unwrap() {
            (fast, slow, imag) = (fast.max(-re), slow.min(-re), imag.max(im.abs()));
        }
    }
    println!(
        "firmware_line_pi_mode along the line (61 points): -Re(lambda) from {slow:.4} to {fast:.3} 1/s, |Im| <= {imag:.3}"
    );
    assert!(slow > 0.0 && fast <= 8.0, "{slow} {fast}");
}
