//! The real loop's imperfections (issue 14 item 2): each against a closed-form case, zero
//! imperfections exactly the plain sampled run, and seeded runs reproducible.

use std::cell::RefCell;

use arcsynth_tests::{root, spec, synth};
use synth::mat3::Vec3;
use synth::sim::{self, ControlFault, Controller, Imperfections, Measurement, Setup, Timing};
use synth::spec::Spec;

/// A controller that asks for constant tendon speeds, whatever it sees, and records what it
/// sees: the same plant trajectory with or without sensor imperfections.
struct Constant {
    speeds: Vec3,
    seen: RefCell<Vec<Measurement>>,
}

impl Constant {
    fn new(speeds: Vec3) -> Self {
        Constant {
            speeds,
            seen: RefCell::new(Vec::new()),
        }
    }
}

impl Controller for Constant {
    fn name(&self) -> String {
        "constant".into()
    }
    fn control(&self, m: &Measurement) -> Result<Vec3, ControlFault> {
        self.seen.borrow_mut().push(*m);
        Ok(self.speeds)
    }
}

const RATE: f64 = 40.0;

fn sampled(imperfections: Imperfections, duration: f64) -> Setup {
    let s = Spec::load(&spec("firmware_line.toml")).unwrap();
    let mut setup = Setup::from_spec(&s);
    setup.duration = duration;
    setup.timing = Timing::Sampled { rate: RATE };
    setup.record = true;
    setup.imperfections = imperfections;
    setup
}

#[test]
fn latency_shows_the_past_exactly() {
    // Two ticks of latency: at tick k the controller sees the tip of tick k - 2 (the start
    // before that), and the plant runs as without latency (the command ignores it).
    let c = Constant::new([1e-3, -5e-4, 2e-4]);
    let plain = sim::simulate(&sampled(Imperfections::NONE, 1.0), &c).unwrap();
    let truth: Vec<Vec3> = c.seen.borrow().iter().map(|m| m.eta).collect();
    let late = Constant::new(c.speeds);
    let delayed = Imperfections {
        latency: 2.0 / RATE,
        ..Imperfections::NONE
    };
    let o = sim::simulate(&sampled(delayed, 1.0), &late).unwrap();
    assert_eq!(o.indices, plain.indices);
    let seen = late.seen.borrow();
    assert_eq!(seen.len(), truth.len());
    for (k, m) in seen.iter().enumerate() {
        assert_eq!(m.eta, truth[k.saturating_sub(2)], "tick {k}");
    }
}

#[test]
fn backlash_holds_the_tendon_until_the_play_is_taken_up() {
    // Tendon 1 pulled at 1 mm/s with a 0.2 mm play that starts centred: it stands still for
    // b / 2 / c = 0.1 s, then follows the motor, 0.1 mm behind it; the others never move.
    let c = Constant::new([1e-3, 0.0, 0.0]);
    let play = Imperfections {
        backlash: 2e-4,
        ..Imperfections::NONE
    };
    let o = sim::simulate(&sampled(play, 0.5), &c).unwrap();
    let u0 = o.trajectory[0].u;
    for p in &o.trajectory {
        let expect = u0[0] + 1e-3 * (p.t - 0.1).max(0.0);
        assert!(
            (p.u[0] - expect).abs() <= 1e-12,
            "t = {}: {} vs {expect}",
            p.t,
            p.u[0]
        );
        // Exactly still in the integrator's state; the recorded points between steps are
        // its dense output (a cubic Hermite blend of two equal values), which may round the
        // last bit.
        for i in [1, 2] {
            assert!(
                (p.u[i] - u0[i]).abs() <= 2.0 * f64::EPSILON * u0[i],
                "t = {}: {:?}",
                p.t,
                p.u
            );
        }
    }
    // The controller reads the motor positions: the tendon's plus the gap.
    let seen = c.seen.borrow();
    let last = seen.last().unwrap();
    let motor = u0[0] + 1e-3 * last.t;
    assert!(
        (last.u[0] - motor).abs() <= 1e-12,
        "{} vs {motor}",
        last.u[0]
    );
}

#[test]
fn saturation_and_the_start_delay_bound_the_command() {
    let c = Constant::new([1.0, -1.0, 0.01]);
    let imp = Imperfections {
        max_speed: Some([0.3, 0.2, 0.3]),
        start_delay: 0.25,
        ..Imperfections::NONE
    };
    let o = sim::simulate(&sampled(imp, 0.5), &c).unwrap();
    // (At t = 0.25 itself the tick before ends with its zero command and the next starts.)
    for p in &o.trajectory {
        if p.t < 0.25 {
            assert_eq!(p.u_dot, [0.0; 3], "t = {}", p.t);
        } else if p.t > 0.25 {
            assert_eq!(p.u_dot, [0.3, -0.2, 0.01], "t = {}", p.t);
        }
    }
    // The effort integrates the command: 0.51 m/s for 0.25 s.
    assert!(
        (o.indices.iav - 0.51 * 0.25).abs() < 1e-12,
        "{}",
        o.indices.iav
    );
}

#[test]
fn no_imperfection_is_the_plain_run_exactly() {
    let s = Spec::load(&spec("firmware_line.toml")).unwrap();
    let fuzzy = sim::Fuzzy::load(
        &s,
        &root().join("generated/gains/firmware_line.gains.toml"),
        "fuzzy".into(),
    )
    .unwrap();
    let plain = sim::simulate(&sampled(Imperfections::NONE, 20.0), &fuzzy).unwrap();
    let seeded = Imperfections {
        seed: 12345,
        ..Imperfections::NONE
    };
    let again = sim::simulate(&sampled(seeded, 20.0), &fuzzy).unwrap();
    assert_eq!(plain, again);
}

fn simulate_json(args: &[&str]) -> String {
    let spec_path = spec("firmware_line.toml");
    let gains = root().join("generated/gains/firmware_line.gains.toml");
    let mut all = vec![
        "simulate",
        spec_path.to_str().unwrap(),
        "--gains",
        gains.to_str().unwrap(),
        "--json",
    ];
    all.extend(args);
    let run = synth(&all);
    assert_eq!(run.code, 0, "{}", run.stderr);
    run.stdout
}

#[test]
fn seeded_runs_reproduce_and_seeds_differ() {
    let noisy = [
        "--noise",
        "0.0005",
        "--backlash",
        "0.0002",
        "--max-speed",
        "0.3",
    ];
    let with = |seed: &str| {
        let mut a = noisy.to_vec();
        a.extend(["--seed", seed]);
        simulate_json(&a)
    };
    let (a, b, c) = (with("1"), with("1"), with("2"));
    assert_eq!(a, b, "the same seed gives byte-identical JSON");
    let iae = |j: &str| -> f64 {
        let v: serde_json::Value = serde_json::from_str(j).unwrap();
        v["iae"].as_f64().unwrap()
    };
    assert_ne!(iae(&a), iae(&c), "another seed gives other numbers");
    // The imperfections take the spec's rate (40 Hz), and no flag is the plain run.
    let plain = simulate_json(&["--rate", "40"]);
    let zero = simulate_json(&[
        "--noise",
        "0",
        "--latency",
        "0",
        "--seed",
        "9",
        "--rate",
        "40",
    ]);
    assert_eq!(iae(&plain), iae(&zero));
}

#[test]
fn bad_imperfections_are_refused() {
    let spec_path = spec("firmware_line.toml");
    let s = spec_path.to_str().unwrap();
    let gains = root().join("generated/gains/firmware_line.gains.toml");
    for (args, needle) in [
        (
            vec!["--noise", "1,2"],
            "--noise: expected one value or three",
        ),
        (vec!["--latency", "1000"], "--latency"),
        (vec!["--backlash", "0.5"], "--backlash"),
        (vec!["--max-speed", "0"], "--max-speed"),
        (vec!["--start-delay=-0.5"], "--start-delay"),
        // A negative value after a space is the flag's value, not an unknown flag.
        (vec!["--noise", "-1"], "--noise (or simulation.sensor.noise"),
        (vec!["--start-delay", "-0.5"], "--start-delay"),
        (vec!["--rate", "-40"], "--rate"),
    ] {
        let mut all = vec!["simulate", s, "--gains", gains.to_str().unwrap()];
        all.extend(&args);
        let run = synth(&all);
        assert_eq!(run.code, synth::exit::USAGE, "{args:?}: {}", run.stderr);
        assert!(run.stderr.contains(needle), "{args:?}: {}", run.stderr);
    }
    // A continuous run cannot have imperfections: paper_line sets no sample rate.
    let paper = spec("paper_line.toml");
    let run = synth(&["simulate", paper.to_str().unwrap(), "--noise", "0.001"]);
    assert_eq!(run.code, synth::exit::USAGE);
    assert!(
        run.stderr.contains("need a sampled-data run"),
        "{}",
        run.stderr
    );
}

#[test]
fn compare_runs_every_controller_under_the_same_imperfections() {
    let spec_path = spec("prototype_realistic.toml");
    let design = root().join("generated/gains/prototype_realistic.gains.toml");
    let run = synth(&[
        "compare",
        spec_path.to_str().unwrap(),
        "--design",
        design.to_str().unwrap(),
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let rows = v["controllers"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        // The spec's imperfections, at its 40 Hz, the flag's seed.
        assert_eq!(r["timing"], "sampled at 40 Hz", "{r}");
        assert_eq!(r["imperfections"]["seed"], 3, "{r}");
        assert_eq!(r["imperfections"]["backlash"], 0.0002, "{r}");
        // The saturation holds for every controller.
        assert!(
            r["max_tendon_speed"].as_f64().unwrap() <= 0.02 + 1e-15,
            "{r}"
        );
    }
}

#[test]
fn a_sampled_run_spends_its_whole_step_budget_once() {
    // The budget counts the run's steps once: a sampled run stops when the whole run has
    // taken `max_steps` (accepted and rejected), not half of it (it was counted twice).
    let c = Constant::new([1e-3, -5e-4, 2e-4]);
    let mut setup = sampled(Imperfections::NONE, 100.0);
    setup.ode.max_steps = 1000;
    let o = sim::simulate(&setup, &c).unwrap();
    assert!(
        o.stopped.is_some(),
        "1000 steps do not reach 100 s at 40 Hz"
    );
    assert_eq!(o.stats.steps + o.stats.rejected, 1000, "{:?}", o.stats);
    assert!(
        o.stopped.as_deref().unwrap().contains("1000"),
        "{:?}",
        o.stopped
    );
}
