//! An arm's runs with its own dynamics (docs/dynamics.md, "An arm of several sections"): a
//! bending mode between the pose of the tendon lengths and the ends a tracker measures, a lag
//! of the tendon speeds. A stiff arm and a fast motor run as the kinematic plant does; a slow
//! mode breaks `two_section_line`'s fast kinematic design while the slow Jacobian baseline
//! holds (the certificate is the kinematic plant's, and says so). The flags are checked and
//! the work is bounded before any run (a spec's own `[simulation.dynamics]`:
//! `tests/tests/arm_bandwidth.rs`).
//!
//! `cargo test -p arcsynth-tests --test arm_dynamics -- --nocapture` prints the runs.

use arcsynth_tests::{root, spec, synth};
use synth::dynamics::{ArmDynamics, Mode};
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::scenario::arm::runs;
use synth::sim::arm::ArmRun;
use synth::spec::{ArmSimulation, ArmSpec};

/// `two_section_line`'s three laws over its first 10 s with `dynamics`.
fn laws(dynamics: ArmDynamics) -> [ArmRun; 3] {
    let spec = ArmSpec::load(&spec("two_section_line.toml")).unwrap();
    let path = root().join("generated/gains/two_section_line.gains.toml");
    let file: ArmGainsFile = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let sim = ArmSimulation {
        duration: 10.0,
        dynamics,
        ..spec.simulation.clone()
    };
    let rows = runs(&spec, &sim, &file).expect("a control rate");
    for (name, r) in &rows {
        eprintln!(
            "  {}: {name:<16} max |e| {:.4e} m, IAE {:.5e} m s, final |e| {:.4e} m",
            dynamics.describe(),
            r.max_error,
            r.iae,
            r.final_error
        );
    }
    rows.map(|(_, r)| r)
}

fn mode(frequency_hz: f64, damping_ratio: f64) -> ArmDynamics {
    ArmDynamics {
        mode: Some(Mode {
            frequency_hz,
            damping_ratio,
        }),
        actuator_lag: 0.0,
    }
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The largest relative difference of the IAE and the largest error of every law from the
/// kinematic runs.
fn gap(runs: &[ArmRun; 3], kinematic: &[ArmRun; 3]) -> f64 {
    runs.iter()
        .zip(kinematic)
        .map(|(r, k)| {
            assert_eq!(r.ticks, k.ticks);
            assert!(r.stopped.is_none(), "{r:?}");
            relative(r.iae, k.iae).max(relative(r.max_error, k.max_error))
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_stiff_arm_and_a_fast_motor_converge_to_the_kinematic_plant() {
    // The mode and the lag delay the ends by about 2 zeta / omega and tau: the runs
    // approach the kinematic ones as the delay shrinks, the gap falling by at least 40 % as
    // the time constant halves.
    let kinematic = laws(ArmDynamics::NONE);
    let lag = |actuator_lag| ArmDynamics {
        mode: None,
        actuator_lag,
    };
    for (slow, fast) in [(mode(150.0, 1.0), mode(300.0, 1.0)), (lag(2e-3), lag(1e-3))] {
        let (a, b) = (gap(&laws(slow), &kinematic), gap(&laws(fast), &kinematic));
        eprintln!("  gap {a:.3e} -> {b:.3e}");
        assert!(b < 0.02, "{b}");
        assert!(b < 0.6 * a, "{a} -> {b}: no convergence");
    }
}

#[test]
fn a_slow_mode_breaks_the_fast_design_and_not_the_slow_baseline() {
    let [fuzzy, closed, _] = laws(ArmDynamics::NONE);
    let [fuzzy_7, closed_7, _] = laws(mode(7.0, 0.27));
    // The certified design's loop is faster than the mode allows (docs/dynamics.md, the
    // Routh bound): its error grows tenfold and more.
    assert!(fuzzy_7.max_error > 10.0 * fuzzy.max_error, "{fuzzy_7:?}");
    // The closed-loop Jacobian baseline (gains 1/s, far below the mode) hardly notices.
    assert!(
        relative(closed_7.iae, closed.iae) < 1e-2,
        "{closed_7:?} {closed:?}"
    );
    assert!(relative(closed_7.max_error, closed.max_error) < 1e-2);
}

#[test]
fn the_flags_are_checked_and_the_work_bounded_before_the_run() {
    let spec = spec("two_section_line.toml");
    let gains = root().join("generated/gains/two_section_line.gains.toml");
    let (sp, gp) = (spec.to_str().unwrap(), gains.to_str().unwrap());
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", sp, "--gains", gp];
        args.extend_from_slice(extra);
        synth(&args)
    };
    let r = run(&["--mode-frequency", "10"]);
    assert_eq!(r.code, exit::USAGE, "{}", r.stderr);
    assert!(
        r.stderr
            .contains("give --mode-damping (the spec has no simulation.dynamics mode)"),
        "{}",
        r.stderr
    );
    let r = run(&["--mode-frequency", "7", "--mode-damping", "0"]);
    assert_eq!(r.code, exit::USAGE, "{}", r.stderr);
    let at = "--mode-damping (or simulation.dynamics.damping_ratio): ";
    assert!(r.stderr.contains(at), "{}", r.stderr);
    // A 10 kHz mode over 30 s at 40 Hz needs 75 million substeps: refused at once.
    let r = run(&["--mode-frequency", "10000", "--mode-damping", "10"]);
    assert_eq!(r.code, exit::USAGE, "{}", r.stderr);
    assert!(r.stderr.contains("integration substeps"), "{}", r.stderr);
    let r = run(&["--actuator-lag", "1e-6"]);
    assert_eq!(r.code, exit::USAGE, "{}", r.stderr);
    // --no-dynamics is the kinematic run.
    let plain = run(&["--json"]);
    let none = run(&["--json", "--no-dynamics"]);
    assert_eq!(plain.code, exit::OK, "{}", plain.stderr);
    assert_eq!(plain.stdout, none.stdout);
}
