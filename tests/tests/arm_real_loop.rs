//! The real loop of an arm given by `[[section]]` (`synth::sim::arm`, `synth simulate` and
//! `synth compare` of an arm; docs/simulation.md, "An arm's runs"): the imperfections act as
//! stated (a start-up delay holds the arm, the motors' limits bound the speeds, the noise is
//! seeded), a tendon held by its play makes a catheter's tendon speeds inconsistent while
//! three tendons a section stay consistent, `synth compare` of the shipped two-section arm
//! ends the line at least 5 times closer than the closed-loop Jacobian controller under the
//! spec's model error, and bad `[simulation]` fields and flags are refused where they are.

use std::path::Path;

use arcsynth_tests::{root, synth, temp_spec};
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::scenario::arm::{Plan, runs};
use synth::sim::arm::{ArmRun, Law, run};
use synth::spec::{ArmSimulation, ArmSpec};

fn load(name: &str) -> (ArmSpec, ArmGainsFile) {
    let spec = ArmSpec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
    let path = root().join(format!("generated/gains/{name}.gains.toml"));
    let file = ArmGainsFile::load_for(&path, &spec).unwrap();
    (spec, file)
}

/// The fuzzy law's run of `spec` with `sim`.
fn fuzzy(spec: &ArmSpec, file: &ArmGainsFile, sim: &ArmSimulation) -> ArmRun {
    let plan = Plan::new(spec, sim).unwrap();
    let [f, k, g] = file.gains();
    run(
        &plan.task(spec, sim),
        &Law::Fuzzy {
            f: &f,
            g: &g,
            k: &k,
        },
    )
}

/// A start-up delay as long as the run holds the arm where it started: the final error is
/// the distance from the start to the reference's end, `eta_r(T) = eta_r(0) + B_r r T` on
/// the line.
#[test]
fn a_start_up_delay_holds_the_arm() {
    let (spec, file) = load("two_section_line");
    let mut sim = spec.simulation.clone();
    sim.duration = 10.0;
    sim.imperfections.start_delay = 10.0;
    let r = fuzzy(&spec, &file, &sim);
    assert_eq!(r.max_speed, 0.0);
    let b = &spec.reference.b_r;
    let end: Vec<f64> = (0..spec.task())
        .map(|i| spec.reference.initial[i] + b.at(i, 0) * 10.0 - sim.initial[i])
        .collect();
    let want = end.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(
        (r.final_error - want).abs() <= 1e-12,
        "{} vs {want}",
        r.final_error
    );
}

/// The motors' limits bound every speed applied; the noise is the seed's (the same seed,
/// the same run; another seed, another run); with no noise the seed changes nothing.
#[test]
fn motor_limits_bound_the_speeds_and_the_noise_is_seeded() {
    let (spec, file) = load("two_section_line");
    let mut sim = spec.simulation.clone();
    sim.duration = 5.0;
    let plain = fuzzy(&spec, &file, &sim);
    sim.imperfections.seed = 9;
    assert_eq!(fuzzy(&spec, &file, &sim), plain);
    sim.imperfections.max_speed = Some(vec![0.01; 6]);
    let limited = fuzzy(&spec, &file, &sim);
    assert!(limited.max_speed <= 0.01, "{limited:?}");
    assert!(plain.max_speed > 0.05, "{plain:?}");
    sim.imperfections.max_speed = None;
    sim.imperfections.noise = vec![1e-4; 6];
    let noisy = fuzzy(&spec, &file, &sim);
    assert_eq!(fuzzy(&spec, &file, &sim), noisy);
    sim.imperfections.seed = 10;
    assert_ne!(fuzzy(&spec, &file, &sim), noisy);
    assert!(
        noisy.stopped.is_none() && noisy.final_error < 1e-3,
        "{noisy:?}"
    );
}

/// A tendon held by its play while the others move: the catheter's four tendon speeds are
/// then inconsistent (their share outside the range of `C` is reported, and the arm bends
/// at the least-squares `C^+ u`), while three tendons a section can move in any way and
/// stay consistent. Both loops still converge, with a residual error of the play's order.
#[test]
fn backlash_makes_four_tendons_inconsistent_and_leaves_three_consistent() {
    for (name, four) in [("catheter4", true), ("two_section_line", false)] {
        let (spec, file) = load(name);
        let mut sim = spec.simulation.clone();
        sim.model_error = None;
        let plain = fuzzy(&spec, &file, &sim);
        sim.imperfections.backlash = 2e-4;
        let played = fuzzy(&spec, &file, &sim);
        eprintln!(
            "{name}: backlash 0.2 mm: final |e| {:.3e} m (without {:.3e}), inconsistent share {:.3}",
            played.final_error, plain.final_error, played.max_inconsistent
        );
        assert!(played.stopped.is_none(), "{played:?}");
        assert!(plain.max_inconsistent < 1e-12, "{plain:?}");
        if four {
            assert!(played.max_inconsistent > 0.1, "{played:?}");
        } else {
            assert!(played.max_inconsistent < 1e-12, "{played:?}");
        }
        assert!(played.final_error < plain.final_error + 5e-3, "{played:?}");
    }
}

/// `synth compare specs/two_section_line.toml --json`: its `[simulation]` runs the line to
/// its end under the spec's first model-error vertex; the fuzzy law ends it at least 5
/// times closer than the closed-loop Jacobian controller, and the JSON is the library's.
#[test]
fn compare_of_the_shipped_two_section_arm_beats_the_jacobian_baseline() {
    let path = root().join("specs/two_section_line.toml");
    let gains = root().join("generated/gains/two_section_line.gains.toml");
    let run = synth(&[
        "compare",
        path.to_str().unwrap(),
        "--design",
        gains.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let final_of = |k: usize| v["runs"][k]["final_error"].as_f64().unwrap();
    assert_eq!(v["runs"][0]["controller"], "fuzzy");
    assert_eq!(v["model_error"], true);
    assert!(final_of(0) * 5.0 <= final_of(1), "{}", run.stdout);
    let (spec, file) = load("two_section_line");
    let rows = runs(&spec, &spec.simulation, &file).unwrap();
    assert_eq!(final_of(0), rows[0].1.final_error);
}

/// Every bad `[simulation]` field of an arm is refused at its place (exit 3), and the
/// flags an arm's run does not take at the flag (exit 2).
#[test]
fn bad_arm_simulations_are_refused_where_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("examples/arms/two_section.toml")).unwrap();
    let cases = [
        (
            "initial = [0.03, 0.0, 0.075]",
            "simulation.initial",
            "expected 6 values",
        ),
        (
            "initial = [0.03, 0.0, 0.075, 0.2, 0.0, 0.2]",
            "simulation.initial",
            "inside its box",
        ),
        (
            "model_error = [[0.1, 0.0], [0.0, 0.1]]",
            "simulation.model_error",
            "6 x 6",
        ),
        (
            "jacobian_gain = [0.1, -0.1, 0.1, 0.1, 0.1, 0.1]",
            "simulation.jacobian_gain[1]",
            "non-negative",
        ),
        ("duration = 1e6", "simulation.duration", "control ticks"),
        (
            "sensor = { noise = [0.001] }",
            "simulation.sensor.noise",
            "expected 6 values",
        ),
        (
            "sensor = { noise = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0] }",
            "simulation.sensor.noise[1]",
            "",
        ),
        (
            "actuator = { max_speed = [0.1, 0.1] }",
            "simulation.actuator.max_speed",
            "one per tendon",
        ),
        (
            "actuator = { backlash = -0.001 }",
            "simulation.actuator.backlash",
            "",
        ),
        ("rtol = 1e-3", "rtol", ""),
    ];
    for (k, (line, field, words)) in cases.iter().enumerate() {
        let text = format!("{base}\n[simulation]\n{line}\n");
        let path = temp_spec(&dir, &format!("bad{k}.toml"), &text);
        let run = synth(&[
            "simulate",
            path.to_str().unwrap(),
            "--controller",
            "jacobian-open",
        ]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{line}: {}", run.stderr);
        assert!(
            run.stderr.contains(field) && run.stderr.contains(words),
            "{line}: {}",
            run.stderr
        );
    }
    let no_rate = base.replace("sample_rate_hz = 40.0\n", "") + "\n[simulation]\nduration = 1.0\n";
    let path = temp_spec(&dir, "no_rate.toml", &no_rate);
    let run = synth(&["simulate", path.to_str().unwrap()]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(run.stderr.contains("sample_rate_hz"), "{}", run.stderr);
    let good = temp_spec(&dir, "good.toml", &base);
    let g = good.to_str().unwrap();
    for (flags, words) in [
        (vec!["--rate", "100"], "--rate"),
        (
            vec!["--noise", "0.1,0.1"],
            "--noise: expected one value or 6",
        ),
        (
            vec!["--max-speed", "0.1,0.1"],
            "--max-speed: expected one value or 6",
        ),
        (vec!["--latency", "-1"], "--latency"),
        (vec!["--mode-frequency", "8"], "--mode-frequency"),
    ] {
        let mut args = vec!["simulate", g, "--controller", "jacobian-open"];
        args.extend(flags.iter().copied());
        let run = synth(&args);
        assert_eq!(run.code, exit::USAGE, "{flags:?}: {}", run.stderr);
        assert!(run.stderr.contains(words), "{flags:?}: {}", run.stderr);
    }
    let run = synth(&["simulate", g, "--controller", "jacobian-open", "--json"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(Path::new(g).exists());
}

/// A PI design of the catheter (`integral = true`), solved here: its run integrates as the
/// module does, and the integrator removes the min-gain P design's lag on the ramp. Under
/// the spec's model error it ends the line more than 100 times closer than the shipped P
/// design; with the module's limit cut to 2 mm/s (saturated at the start) it still settles.
#[test]
fn a_pi_catheter_removes_the_ramps_lag() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("specs/catheter4.toml"))
        .unwrap()
        .replace("decay_rate = 0.1", "decay_rate = 0.1\nintegral = true")
        .replace("name = \"catheter4\"", "name = \"catheter4_pi\"")
        .replace("robust = \"proved\"", "robust = \"grid\"");
    let path = temp_spec(&dir, "catheter4_pi.toml", &text);
    let out = dir.path().join("out");
    let solved = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(solved.code, exit::OK, "{}", solved.stderr);
    let spec = ArmSpec::load(&path).unwrap();
    let file = ArmGainsFile::load_for(&out.join("catheter4_pi.gains.toml"), &spec).unwrap();
    let pi = fuzzy(&spec, &file, &spec.simulation);
    let (p_spec, p_file) = load("catheter4");
    let p = fuzzy(&p_spec, &p_file, &p_spec.simulation);
    eprintln!(
        "catheter4 under D = 0.2 ones: final |e| PI {:.3e} m, P {:.3e} m",
        pi.final_error, p.final_error
    );
    assert!(pi.stopped.is_none(), "{pi:?}");
    assert!(pi.final_error * 100.0 < p.final_error, "{pi:?} {p:?}");
    let plan = Plan::new(&spec, &spec.simulation).unwrap();
    let limit = vec![0.002; 4];
    let task = synth::sim::arm::Task {
        limit: Some(&limit),
        initial_error: &[0.008, -0.008, 0.004],
        ..plan.task(&spec, &spec.simulation)
    };
    let [f, k, g] = file.gains();
    let slow = run(
        &task,
        &Law::Fuzzy {
            f: &f,
            g: &g,
            k: &k,
        },
    );
    eprintln!(
        "PI, limited to 2 mm/s from 12 mm off: final |e| {:.3e} m",
        slow.final_error
    );
    assert!(
        slow.stopped.is_none() && slow.max_speed <= 0.002 * (1.0 + 1e-12),
        "{slow:?}"
    );
    assert!(slow.final_error < 1e-3, "{slow:?}");
}
