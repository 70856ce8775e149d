//! `specs/firmware_line.toml`: the paper's line task designed for firmware (issue 6): 40 Hz,
//! proved on the whole workspace with the manipulator's own Jacobian and the paper's model
//! error (issue 12).

use arcsynth_tests::{root, spec};
use synth::controller::FuzzyController;
use synth::gains::GainsFile;
use synth::sim::{self, Fuzzy, Jacobian, Setup, Timing};
use synth::spec::Spec;

fn load() -> (Spec, GainsFile) {
    let s = Spec::load(&spec("firmware_line.toml")).unwrap();
    let g =
        GainsFile::load_for(&root().join("generated/gains/firmware_line.gains.toml"), &s).unwrap();
    (s, g)
}

#[test]
fn proved_on_the_whole_workspace_and_certified_on_both_grids() {
    let (s, g) = load();
    let c = g.certificate.as_ref().expect("a certificate");
    assert_eq!(c.status, "certified");
    assert_eq!(c.sample_rate_hz, Some(40.0));
    let grid = c.true_jacobian.as_ref().expect("the grid report");
    assert_eq!(grid.n, s.synthesis.certify_grid.unwrap());
    // The reports check every condition the design claims, not Theorem 1's alone.
    let claimed = ["Theorem 1 with decay rate 0.1 1/s", "sampled data at 40 Hz"];
    assert_eq!(grid.conditions, claimed, "{grid:?}");
    // Imposed at these points, so they hold there.
    assert_eq!(grid.holds, grid.points, "{grid:?}");
    let v = c.validation.as_ref().expect("the validation report");
    assert!(v.n >= 3 * grid.n);
    assert_eq!(v.conditions, claimed, "{v:?}");
    // Proved on the whole box (robust = "proved"), so the validation holds everywhere too.
    assert_eq!(v.holds, v.points, "{v:?}");
    let proof = c.proof.as_ref().expect("the proof");
    assert_eq!(proof.proved_fraction, 1.0, "{proof:?}");
    assert_eq!(proof.conditions[..2], claimed, "{proof:?}");
    assert_eq!(proof.precision, "f32");
    // Both vertices of the model-error polytope were imposed (0 and the paper's dJ).
    assert_eq!(s.synthesis.model_error_vertices.len(), 2);
    assert_eq!(s.synthesis.model_error_vertices[1], [[0.2; 3]; 3]);
}

#[test]
fn stable_at_40_hz_with_the_papers_model_error_and_better_than_the_jacobian_controller() {
    let (s, g) = load();
    let mut setup = Setup::from_spec(&s);
    setup.timing = Timing::Sampled { rate: 40.0 };
    assert_eq!(setup.model_error.d0, [[0.2; 3]; 3]);
    let fuzzy = Fuzzy {
        name: "firmware_line".into(),
        controller: FuzzyController::new(s.model.rules.clone(), &g),
        gains: g.clone(),
        limit: None,
        anti_windup: synth::controller::AntiWindup::Conditional,
        workspace: s.workspace,
        reference: s.reference.clone(),
    };
    let o = sim::simulate(&setup, &fuzzy).unwrap();
    assert!(o.stopped.is_none(), "{:?}", o.stopped);
    assert_eq!(o.flags.left_workspace_at, None);
    assert!(o.indices.final_error < 1e-3, "{:?}", o.indices);
    // The largest tendon speed of the run is within the spec's limit.
    let limit = s.synthesis.max_tendon_speed.expect("a tendon-speed limit");
    assert!(
        o.indices.max_tendon_speed <= limit.iter().copied().fold(f64::INFINITY, f64::min),
        "largest tendon speed {} m/s vs the limit {limit:?}",
        o.indices.max_tendon_speed
    );
    let jac = sim::simulate(&setup, &Jacobian::closed(&s)).unwrap();
    assert!(
        o.indices.iae < jac.indices.iae,
        "fuzzy IAE {} vs Jacobian {}",
        o.indices.iae,
        jac.indices.iae
    );
}

#[test]
fn the_tendon_speed_limit_is_certified_and_recorded() {
    let (s, g) = load();
    let c = g.certificate.as_ref().expect("a certificate");
    let limit = s.synthesis.max_tendon_speed.expect("a tendon-speed limit");
    assert_eq!(c.max_tendon_speed, Some(limit));
    assert_eq!(c.max_initial_error, s.synthesis.max_initial_error);
    // A_r = 0: the ellipsoid's invariance is proved by the decay rate, not assumed.
    assert_eq!(c.envelope_invariance.as_deref(), Some("proved"));
    let bound = c.tendon_bound.expect("the certified tendon bound");
    for (b, mu) in bound.iter().zip(&limit) {
        assert!(*b > 0.0 && b <= mu, "bound {bound:?} vs limit {limit:?}");
    }
    // The objective and its optimum are in the file.
    let o = g.optimum.as_ref().expect("an [optimum] section");
    assert_eq!(o.objective, synth::lmi::Objective::MinGain);
    assert_eq!(g.design.objective, Some(synth::lmi::Objective::MinGain));
    assert_eq!(o.decay_rate, s.synthesis.decay_rate);
    let gamma = o.gain_bound.expect("gamma");
    let solver = o.solver_gamma.unwrap();
    assert!(
        gamma <= solver * (1.0 + 1e-9) && solver <= gamma * 1.01,
        "{o:?}"
    );
}

/// The bound is a statement about every initial error up to `max_initial_error`: start the
/// 40 Hz run with an error of exactly that size in each axis direction, both signs, and the
/// tendons stay within the limit (the tip starts away from the reference).
#[test]
fn initial_errors_up_to_the_stated_size_keep_the_tendons_within_the_limit() {
    let (s, g) = load();
    let r0 = s.synthesis.max_initial_error.unwrap();
    let limit = s.synthesis.max_tendon_speed.unwrap();
    let fuzzy = Fuzzy {
        name: "firmware_line".into(),
        controller: FuzzyController::new(s.model.rules.clone(), &g),
        gains: g.clone(),
        limit: None,
        anti_windup: synth::controller::AntiWindup::Conditional,
        workspace: s.workspace,
        reference: s.reference.clone(),
    };
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut setup = Setup::from_spec(&s);
            setup.timing = Timing::Sampled { rate: 40.0 };
            setup.duration = 20.0;
            setup.initial[axis] += sign * r0;
            let o = sim::simulate(&setup, &fuzzy).unwrap();
            assert!(o.stopped.is_none(), "{:?}", o.stopped);
            assert!(
                o.indices.max_tendon_speed <= limit[0],
                "axis {axis}, sign {sign}: {} m/s vs {limit:?}",
                o.indices.max_tendon_speed
            );
            assert!(o.indices.final_error < 1e-3, "{:?}", o.indices);
        }
    }
}
