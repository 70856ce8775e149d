//! `specs/firmware_line.toml`: the paper's line task designed for firmware (issue 6): 40 Hz,
//! certified on the manipulator's own Jacobian with the paper's model error.

use arcsynth_tests::{root, spec};
use synth::controller::FuzzyController;
use synth::gains::GainsFile;
use synth::sim::{self, Fuzzy, Jacobian, Setup, Timing};
use synth::spec::Spec;

fn load() -> (Spec, GainsFile) {
    let s = Spec::load(&spec("firmware_line.toml")).unwrap();
    let g = GainsFile::load_for(&root().join("generated/gains/firmware_line.toml"), &s).unwrap();
    (s, g)
}

#[test]
fn certified_on_the_true_jacobian_grid_and_the_finer_validation_grid() {
    let (s, g) = load();
    let c = g.certificate.as_ref().expect("a certificate");
    assert_eq!(c.status, "certified");
    assert_eq!(c.sample_rate_hz, Some(40.0));
    let grid = c.true_jacobian.as_ref().expect("the grid report");
    assert_eq!(grid.n, s.synthesis.certify_grid.unwrap());
    assert_eq!(grid.holds, grid.points, "{grid:?}");
    let v = c.validation.as_ref().expect("the validation report");
    assert!(v.n >= 3 * grid.n);
    assert_eq!(v.holds, v.points, "{v:?}");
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
    };
    let o = sim::simulate(&setup, &fuzzy).unwrap();
    assert!(o.stopped.is_none(), "{:?}", o.stopped);
    assert_eq!(o.flags.left_workspace_at, None);
    assert!(o.indices.final_error < 1e-3, "{:?}", o.indices);
    let jac = sim::simulate(&setup, &Jacobian::closed(&s)).unwrap();
    assert!(
        o.indices.iae < jac.indices.iae,
        "fuzzy IAE {} vs Jacobian {}",
        o.indices.iae,
        jac.indices.iae
    );
}
