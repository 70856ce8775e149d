//! `synthesis.max_bandwidth` on an arm of two sections (docs/dynamics.md, "An arm of several
//! sections"): the bound on the loop's poles is imposed in the solve, checked independently
//! of the solver for the gains as the module holds them (against the spec's level), recorded
//! in the gains file and stated in the headers; the shipped fast design fails it; and the
//! bounded design holds on an arm with a 7-Hz bending mode where the fast one does not.

use arcsynth_tests::{root, spec, synth, temp_spec};
use synth::dynamics::{ArmDynamics, Mode};
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::scenario::arm::runs;
use synth::spec::{ArmSimulation, ArmSpec};

/// `two_section_line` as `two_section_bw` with its poles within 15 1/s: no prover, a 3^6
/// report grid (the model-error vertices need one), everything else the shipped spec's.
fn bounded_text() -> String {
    let text = std::fs::read_to_string(spec("two_section_line.toml")).unwrap();
    let lines: Vec<String> = text
        .lines()
        .filter(|l| !l.starts_with("prove"))
        .map(|l| match l {
            l if l.starts_with("name = ") => "name = \"two_section_bw\"".to_string(),
            "certify_grid = 7" => "certify_grid = 3".to_string(),
            "decay_rate = 0.1" => "decay_rate = 0.1\nmax_bandwidth = 15.0".to_string(),
            l => l.to_string(),
        })
        .collect();
    let out = lines.join("\n") + "\n";
    assert!(out.contains("max_bandwidth = 15.0") && out.contains("certify_grid = 3"));
    out
}

fn load_gains(path: &std::path::Path) -> ArmGainsFile {
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The 10 s fuzzy run of `file` on `spec` with a 7-Hz mode at damping 0.27: its largest error.
fn on_a_7_hz_arm(spec: &ArmSpec, file: &ArmGainsFile) -> f64 {
    let sim = ArmSimulation {
        duration: 10.0,
        dynamics: ArmDynamics {
            mode: Some(Mode {
                frequency_hz: 7.0,
                damping_ratio: 0.27,
            }),
            actuator_lag: 0.0,
        },
        ..spec.simulation.clone()
    };
    let [(_, fuzzy), ..] = runs(spec, &sim, file).expect("a control rate");
    assert!(fuzzy.stopped.is_none(), "{fuzzy:?}");
    fuzzy.max_error
}

#[test]
fn the_bound_is_imposed_checked_recorded_and_holds_on_a_slow_mode() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "two_section_bw.toml", &bounded_text());
    let out = dir.path().join("out");
    let (p, o) = (path.to_str().unwrap(), out.to_str().unwrap());
    let run = synth(&["solve", p, "--out", o]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let gains = out.join("two_section_bw.gains.toml");
    let file = load_gains(&gains);
    assert_eq!(file.certificate.max_bandwidth, Some(15.0));
    let said = "every pole of the loop on the fuzzy model (its rule pairs) at a real part of at least -15 1/s";
    for module in ["two_section_bw.rs", "two_section_bw.h"] {
        let text = std::fs::read_to_string(out.join(module)).unwrap();
        assert!(text.contains(said), "{module}");
    }
    let run = synth(&["certify", p, "--gains", gains.to_str().unwrap()]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);

    // The shipped design, judged at the bounded spec's levels: its X no longer certifies it,
    // and the bound is what fails.
    let bounded = ArmSpec::load(&path).unwrap();
    let fast = load_gains(&root().join("generated/gains/two_section_line.gains.toml"));
    let verdict =
        synth::synthesis::arm::check_in_tendons(&bounded, &fast.certificate.x, &fast.gains());
    assert!(!verdict.certified, "{verdict:?}");
    assert!(
        verdict.worst.to_string().contains("bandwidth"),
        "{}",
        verdict.worst
    );

    // On the arm with a 7-Hz mode the bounded design stays within its start's error; the
    // fast one is thrown centimetres off (docs/dynamics.md).
    let start = 4.25e-3;
    let held = on_a_7_hz_arm(&bounded, &file);
    let shipped = ArmSpec::load(&spec("two_section_line.toml")).unwrap();
    let thrown = on_a_7_hz_arm(&shipped, &fast);
    eprintln!("7-Hz arm, max |e|: bounded {held:.4e} m, shipped {thrown:.4e} m");
    assert!(held <= start, "{held}");
    assert!(thrown > 10.0 * start, "{thrown}");
}
