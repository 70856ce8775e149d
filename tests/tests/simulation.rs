//! Closed-loop simulation: the paper's Table I rows that depend on the model only, the
//! sampled-data mode, and bad set-ups.

use arcsynth_tests::{root, spec};
use synth::sim::{self, Controller, Fuzzy, Jacobian, Setup, Timing};
use synth::spec::Spec;

fn load(file: &str) -> Spec {
    Spec::load(&spec(file)).unwrap()
}

fn fuzzy(spec: &Spec, gains: &str) -> Fuzzy {
    Fuzzy::load(spec, &root().join(gains), gains.into()).unwrap()
}

fn within(name: &str, got: f64, paper: f64, rel: f64) {
    let dev = (got - paper).abs() / paper;
    assert!(
        dev <= rel,
        "{name}: arcsynth {got:.4}, paper {paper:.4} ({:.2} % off)",
        100.0 * dev
    );
}

/// Table I, rows I-C and I-D: the Jacobian baselines on the line task with the paper's
/// dJ and ode23's default tolerances. They depend on the model only.
/// Table II, rows II-C and II-D: the Jacobian baselines on the ellipse task, dJ = 0.1
/// sin(pi t / 30), over 60 s (one period of dJ; the specs say why). Model only.
#[test]
fn table_two_jacobian_rows_reproduce() {
    let spec = load("paper_ellipse.toml");
    let setup = Setup::from_spec(&spec);
    assert_eq!(setup.duration, 60.0);
    for (c, paper) in [
        (Jacobian::closed(&spec), [0.6271, 24.8722, 0.4170]),
        (Jacobian::open(&spec), [2.0268, 85.0483, 0.3893]),
    ] {
        let o = sim::simulate(&setup, &c).unwrap();
        assert_eq!(o.stopped, None);
        let i = o.indices;
        within(&format!("{} IAE", o.controller), i.iae, paper[0], 0.05);
        within(&format!("{} ITAE", o.controller), i.itae, paper[1], 0.05);
        within(&format!("{} IAV", o.controller), i.iav, paper[2], 0.05);
    }
}

#[test]
fn table_one_jacobian_rows_reproduce() {
    let spec = load("paper_line.toml");
    let setup = Setup::from_spec(&spec);
    for (c, paper) in [
        (Jacobian::closed(&spec), [0.9997, 45.9150, 0.1981]),
        (Jacobian::open(&spec), [4.6803, 282.7586, 0.2741]),
    ] {
        let o = sim::simulate(&setup, &c).unwrap();
        assert_eq!(o.stopped, None);
        let i = o.indices;
        println!(
            "{}: IAE {:.4} ITAE {:.4} IAV {:.4} (paper {paper:?})",
            o.controller, i.iae, i.itae, i.iav
        );
        within(&format!("{} IAE", o.controller), i.iae, paper[0], 0.05);
        within(&format!("{} ITAE", o.controller), i.itae, paper[1], 0.05);
        within(&format!("{} IAV", o.controller), i.iav, paper[2], 0.05);
    }
}

#[test]
fn designed_controller_tracks_the_line() {
    let spec = load("paper_line.toml");
    let setup = Setup::from_spec(&spec);
    let o = sim::simulate(
        &setup,
        &fuzzy(&spec, "generated/gains/paper_line.gains.toml"),
    )
    .unwrap();
    assert_eq!(o.stopped, None);
    assert!(o.indices.iae < 0.2, "{:?}", o.indices);
    assert!(o.indices.final_error < 1e-3, "{:?}", o.indices);
    assert_eq!(o.flags.left_workspace_at, None);
    assert!(o.indices.min_tendon_length > 0.0);
    // The reference comes to rest at Fig. 5's termination point.
    let end = {
        let mut s = setup.clone();
        s.record = true;
        sim::simulate(&s, &Jacobian::closed(&spec))
            .unwrap()
            .trajectory
            .last()
            .unwrap()
            .eta_r
    };
    for (a, b) in end.iter().zip([0.03, -0.06, 0.135]) {
        assert!((a - b).abs() < 1e-6, "{end:?}");
    }
}

#[test]
fn sampled_data_mode_holds_the_command_between_ticks() {
    let spec = load("paper_line.toml");
    let mut setup = Setup::from_spec(&spec);
    setup.timing = Timing::Sampled { rate: 40.0 };
    setup.record = true;
    setup.duration = 2.0;
    let o = sim::simulate(&setup, &Jacobian::closed(&spec)).unwrap();
    assert_eq!(o.stopped, None);
    // Every tick is a recorded point, and the command is constant within a tick.
    let ticks = o
        .trajectory
        .iter()
        .filter(|s| ((s.t * 40.0).round() - s.t * 40.0).abs() < 1e-9)
        .count();
    assert!(ticks >= 80, "{ticks} ticks");
    for w in o.trajectory.windows(2) {
        let k0 = (w[0].t * 40.0 + 1e-9).floor();
        let k1 = (w[1].t * 40.0 - 1e-9).floor();
        if k0 == k1 {
            assert_eq!(w[0].u_dot, w[1].u_dot, "t = {} .. {}", w[0].t, w[1].t);
        }
    }
    // At a slow rate the loop degrades but is still computed, not NaN.
    setup.timing = Timing::Sampled { rate: 2.0 };
    setup.duration = 100.0;
    setup.record = false;
    let slow = sim::simulate(
        &setup,
        &fuzzy(&spec, "generated/gains/paper_line.gains.toml"),
    )
    .unwrap();
    assert!(slow.indices.iae.is_finite() || slow.stopped.is_some());
}

#[test]
fn bad_setups_are_errors_or_flagged() {
    let spec = load("paper_line.toml");
    let mut setup = Setup::from_spec(&spec);
    setup.timing = Timing::Sampled { rate: 0.0 };
    let e = sim::simulate(&setup, &Jacobian::closed(&spec)).unwrap_err();
    assert!(e.to_string().contains("rate"), "{e}");
    // A controller that drives the tip out of the workspace is flagged, then a tendon
    // length that reaches zero stops the run with the reason.
    struct Runaway;
    impl Controller for Runaway {
        fn name(&self) -> String {
            "runaway".into()
        }
        fn control(&self, _: &sim::Measurement) -> Result<[f64; 3], sim::ControlFault> {
            Ok([-0.01, -0.01, -0.01])
        }
    }
    let setup = Setup::from_spec(&spec);
    let o = sim::simulate(&setup, &Runaway).unwrap();
    let stopped = o.stopped.expect("the tendons shorten to zero");
    assert!(stopped.contains("non-positive"), "{stopped}");
    assert!(o.flags.left_workspace_at.is_some());
    assert!(o.t_end < 100.0 && o.indices.iae.is_finite());
}

#[test]
fn the_linear_controller_is_a_one_rule_design() {
    let spec = load("paper_linear_ellipse.toml");
    let setup = Setup::from_spec(&spec);
    let o = sim::simulate(
        &setup,
        &fuzzy(&spec, "generated/gains/paper_linear_ellipse.gains.toml"),
    )
    .unwrap();
    assert_eq!(o.stopped, None);
    assert!(o.indices.iae.is_finite() && o.indices.iae > 0.0);
}

mod cli {
    use arcsynth_tests::{root, spec, synth};
    use serde_json::Value;

    #[test]
    fn simulate_json_and_csv() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("run.csv");
        let gains = root().join("generated/gains/paper_line.gains.toml");
        let run = synth(&[
            "simulate",
            spec("paper_line.toml").to_str().unwrap(),
            "--gains",
            gains.to_str().unwrap(),
            "--json",
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        let v: Value = serde_json::from_str(&run.stdout).unwrap();
        for k in ["iae", "itae", "iav", "final_error", "max_tendon_speed"] {
            assert!(v[k].as_f64().unwrap().is_finite(), "{k}: {}", v[k]);
        }
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text.starts_with("t,x,y,z,"));
        assert!(text.lines().count() > 50);
        let run = synth(&[
            "simulate",
            spec("paper_line.toml").to_str().unwrap(),
            "--controller",
            "jacobian-closed",
            "--rate",
            "40",
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        assert!(run.stdout.contains("sampled at 40 Hz"), "{}", run.stdout);
    }

    #[test]
    fn bad_simulate_inputs() {
        let line = spec("paper_line.toml");
        // A rate of zero.
        let run = synth(&[
            "simulate",
            line.to_str().unwrap(),
            "--controller",
            "jacobian-open",
            "--rate",
            "0",
        ]);
        assert_eq!(run.code, synth::exit::USAGE);
        assert!(run.stderr.contains("--rate"), "{}", run.stderr);
        // Gains made for another spec (another rule count and name).
        let other = root().join("generated/gains/paper_linear_ellipse.gains.toml");
        let run = synth(&[
            "simulate",
            line.to_str().unwrap(),
            "--gains",
            other.to_str().unwrap(),
        ]);
        assert_eq!(run.code, synth::exit::INVALID_SPEC);
        assert!(run.stderr.contains("spec_name"), "{}", run.stderr);
        // Gains for a spec whose design was edited: the hash no longer matches (an edit of
        // [simulation] alone keeps it: tests/tests/contract.rs).
        let dir = tempfile::tempdir().unwrap();
        let text = arcsynth_tests::paper_line_with("certify_grid = 21", "certify_grid = 11");
        let edited = arcsynth_tests::temp_spec(&dir, "paper_line.toml", &text);
        let gains = root().join("generated/gains/paper_line.gains.toml");
        let run = synth(&[
            "simulate",
            edited.to_str().unwrap(),
            "--gains",
            gains.to_str().unwrap(),
        ]);
        assert_eq!(run.code, synth::exit::INVALID_SPEC);
        assert!(run.stderr.contains("spec_sha256"), "{}", run.stderr);
        // A run that fails (the printed gains with the F6 typo drive a tendon to zero).
        let printed = root().join("specs/gains/paper_printed_line.gains.toml");
        let run = synth(&[
            "simulate",
            line.to_str().unwrap(),
            "--gains",
            printed.to_str().unwrap(),
        ]);
        assert_eq!(run.code, synth::exit::SIM_STOPPED, "{}", run.stdout);
        assert!(run.stdout.contains("STOPPED"), "{}", run.stdout);
    }

    #[test]
    fn compare_prints_every_controller() {
        let v: Value = arcsynth_tests::compare_line_json();
        let rows = v["controllers"].as_array().unwrap();
        assert_eq!(rows.len(), 4);
        let iae: Vec<f64> = rows.iter().map(|r| r["iae"].as_f64().unwrap()).collect();
        // The design beats the printed gains and both Jacobian baselines.
        assert!(
            iae[0] < iae[1] && iae[0] < iae[2] && iae[0] < iae[3],
            "{iae:?}"
        );
        assert!(rows.iter().all(|r| r["tick_ns"].as_f64().unwrap() > 0.0));
    }
}
