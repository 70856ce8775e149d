//! `synthesis.max_bandwidth` on an arm of two sections (docs/dynamics.md, "An arm of several
//! sections"), on the shipped `two_section_line_slow`: the bound on the loop's poles is
//! checked independently of the solver for the gains as the module holds them (against the
//! spec's level), recorded in the gains file and stated in the headers; the shipped fast
//! design fails it; and the bounded design holds on an arm with a 4-Hz bending mode and with
//! a tick of latency, where the fast one does not.

use arcsynth_tests::{root, spec, synth};
use synth::dynamics::{ArmDynamics, Mode};
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::imperfections::ArmImperfections;
use synth::scenario::arm::runs;
use synth::spec::{ArmSimulation, ArmSpec};

fn shipped(name: &str) -> (ArmSpec, ArmGainsFile) {
    let s = ArmSpec::load(&spec(&format!("{name}.toml"))).unwrap();
    let path = root().join(format!("generated/gains/{name}.gains.toml"));
    let file = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    (s, file)
}

/// The largest error of the fuzzy run of `file` on `spec` over 10 s, with a 4-Hz mode at
/// damping 0.27 (`mode`) or one tick of latency.
fn largest_error(spec: &ArmSpec, file: &ArmGainsFile, mode: bool) -> f64 {
    let mut sim = ArmSimulation {
        duration: 10.0,
        dynamics: ArmDynamics::NONE,
        ..spec.simulation.clone()
    };
    if mode {
        sim.dynamics = ArmDynamics {
            mode: Some(Mode {
                frequency_hz: 4.0,
                damping_ratio: 0.27,
            }),
            actuator_lag: 0.0,
        };
    } else {
        sim.imperfections = ArmImperfections {
            latency: 0.025,
            ..sim.imperfections.clone()
        };
    }
    let [(_, fuzzy), ..] = runs(spec, &sim, file).expect("a control rate");
    assert!(fuzzy.stopped.is_none(), "{fuzzy:?}");
    fuzzy.max_error
}

#[test]
fn the_bound_is_checked_recorded_and_stated() {
    let (slow, file) = shipped("two_section_line_slow");
    assert_eq!(file.certificate.max_bandwidth, Some(15.0));
    let said = "every pole of the loop on the fuzzy model (its rule pairs) at a real part of at least -15 1/s";
    for module in ["src/two_section_line_slow.rs", "c/two_section_line_slow.h"] {
        let text = std::fs::read_to_string(root().join("generated").join(module)).unwrap();
        assert!(text.contains(said), "{module}");
    }
    let (p, g) = (
        spec("two_section_line_slow.toml"),
        root().join("generated/gains/two_section_line_slow.gains.toml"),
    );
    // A 3^6 report grid keeps the unoptimised test short (the solve checked 7^6).
    let (p, g) = (p.to_str().unwrap(), g.to_str().unwrap());
    let run = synth(&["certify", p, "--gains", g, "--grid", "3"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    // The fast design, judged at the bounded spec's levels: its X no longer certifies it,
    // and the bound is what fails.
    let (_, fast) = shipped("two_section_line");
    let verdict =
        synth::synthesis::arm::check_in_tendons(&slow, &fast.certificate.x, &fast.gains());
    assert!(!verdict.certified, "{verdict:?}");
    assert!(
        verdict.worst.to_string().contains("bandwidth"),
        "{}",
        verdict.worst
    );
}

#[test]
fn its_simulation_has_the_mode_and_the_flags_override_it() {
    let (slow, _) = shipped("two_section_line_slow");
    let mode = slow
        .simulation
        .dynamics
        .mode
        .expect("[simulation.dynamics]");
    assert_eq!((mode.frequency_hz, mode.damping_ratio), (7.0, 0.27));
    let p = spec("two_section_line_slow.toml");
    let json = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            p.to_str().unwrap(),
            "--json",
            "--controller",
            "jacobian-closed",
        ];
        args.extend_from_slice(extra);
        let run = synth(&args);
        assert_eq!(run.code, exit::OK, "{}", run.stderr);
        run.stdout
    };
    let spec_mode = json(&[]);
    assert_eq!(
        spec_mode,
        json(&["--mode-frequency", "7", "--mode-damping", "0.27"])
    );
    assert_ne!(spec_mode, json(&["--no-dynamics"]));
    assert_ne!(spec_mode, json(&["--mode-frequency", "9"]));
}

/// A bad `[simulation.dynamics]` is refused at its field.
#[test]
fn a_bad_dynamics_table_is_located() {
    let text = std::fs::read_to_string(spec("two_section_line_slow.toml")).unwrap();
    for (from, to, field) in [
        (
            "damping_ratio = 0.27 }",
            "damping_ratio = 0.0 }",
            "simulation.dynamics.damping_ratio",
        ),
        (
            ", damping_ratio = 0.27 }",
            " }",
            "simulation.dynamics.damping_ratio",
        ),
        (
            "frequency_hz = 7.0",
            "frequency_hz = 1e9",
            "simulation.dynamics.frequency_hz",
        ),
        (
            "frequency_hz = 7.0,",
            "frequency_hz = 7.0, actuator_lag = -1.0,",
            "simulation.dynamics.actuator_lag",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let err = ArmSpec::parse(std::path::Path::new("bad.toml"), bad).unwrap_err();
        let shown = err.to_string();
        assert!(shown.contains(&format!("field `{field}`")), "{to}: {shown}");
    }
}

#[test]
fn the_bounded_design_holds_on_a_slow_mode_and_a_late_tracker() {
    let (slow, file) = shipped("two_section_line_slow");
    let (line, fast) = shipped("two_section_line");
    let start = 4.25e-3;
    for mode in [true, false] {
        let held = largest_error(&slow, &file, mode);
        let thrown = largest_error(&line, &fast, mode);
        eprintln!("mode {mode}: max |e| bounded {held:.4e} m, two_section_line {thrown:.4e} m");
        assert!(held <= start, "{held}");
        assert!(thrown > 3.0 * start, "{thrown}");
    }
}
