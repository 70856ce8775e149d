//! Tracking runs of the shipped arms (`synth::sim::arm`, docs/synthesis.md, "Any arm"): each arm's fuzzy law
//! from its checked-in gains file against the paper's two Jacobian baselines, on the arm's
//! own kinematics at the spec's 40 Hz with its tendon limits, with no model error and at
//! each vertex of the spec's model-error polytope. `two_section_line` ends its line with an
//! error at least 5 times smaller than the closed-loop Jacobian controller's at every
//! vertex; every fuzzy run stays within a centimetre and never passes the limits.
//!
//! `cargo test -p arcsynth-tests --test arm_simulation -- --nocapture` prints the table.

use arcsynth_tests::root;
use synth::gains::arm::ArmGainsFile;
use synth::scenario::arm::runs as compared;
use synth::sim::arm::ArmRun;
use synth::spec::ArmSpec;

fn load(name: &str) -> (ArmSpec, ArmGainsFile) {
    let spec = ArmSpec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
    let text =
        std::fs::read_to_string(root().join(format!("generated/gains/{name}.gains.toml"))).unwrap();
    (spec, toml::from_str(&text).unwrap())
}

/// The runs of one arm from its `[simulation]` (its start and duration), for no model error
/// and each vertex `D_k` of the spec's polytope (the plant `J(eta) + D_k R'`, as the
/// synthesis perturbs it): the fuzzy law and both baselines, `(label, [fuzzy, closed-loop
/// Jacobian, open-loop Jacobian])`, as `synth compare` runs them.
fn runs(name: &str) -> Vec<(String, [ArmRun; 3])> {
    let (spec, file) = load(name);
    let errors = std::iter::once(None).chain(
        spec.synthesis
            .model_error_vertices
            .iter()
            .cloned()
            .map(Some),
    );
    errors
        .enumerate()
        .map(|(k, d)| {
            let sim = synth::spec::ArmSimulation {
                model_error: d,
                ..spec.simulation.clone()
            };
            let label = if k == 0 {
                "no model error".to_string()
            } else {
                format!("vertex {k}")
            };
            let rows = compared(&spec, &sim, &file).expect("a control rate");
            (label, rows.map(|(_, r)| r))
        })
        .collect()
}

fn table(name: &str, rows: &[(String, [ArmRun; 3])]) {
    eprintln!("{name}: final |e| (m), fuzzy / closed-loop Jacobian / open-loop Jacobian");
    for (label, [fz, cl, ol]) in rows {
        eprintln!(
            "  {label:<15} {:.3e} / {:.3e} / {:.3e}   (ratio {:.3}; fuzzy max |e| {:.3e}, max speed {:.3} m/s)",
            fz.final_error,
            cl.final_error,
            ol.final_error,
            cl.final_error / fz.final_error,
            fz.max_error,
            fz.max_speed
        );
    }
}

#[test]
fn two_section_line_ends_its_line_five_times_closer_than_the_jacobian_baseline() {
    // The line ends at 30 s (the schedule's r = 0 from then on): [simulation] runs to it,
    // from every end 2 to 3 mm off.
    let rows = runs("two_section_line");
    let (spec, _) = load("two_section_line");
    let e0: Vec<f64> = (spec.simulation.initial.iter().zip(&spec.reference.initial))
        .map(|(a, b)| a - b)
        .collect();
    table("two_section_line", &rows);
    assert_eq!(rows.len(), 3);
    for (label, [fz, cl, ol]) in &rows {
        for r in [fz, cl, ol] {
            assert!(r.stopped.is_none(), "{label}: {r:?}");
            assert_eq!(r.ticks, 1200);
        }
        assert!(fz.max_speed <= 0.3 * (1.0 + 1e-12), "{label}: {fz:?}");
        assert!(
            fz.final_error * 5.0 <= cl.final_error,
            "{label}: fuzzy {} vs closed-loop Jacobian {}",
            fz.final_error,
            cl.final_error
        );
        let start = e0.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(fz.final_error < start / 5.0, "{label}: {fz:?}");
    }
}

/// `catheter4` is `firmware_line`'s min-gain design on four tendons, and like it has no
/// feedforward of the ramp (`A_r = 0`, so `G_j = 0`): it follows the 60-s line with a lag
/// that the closed-loop Jacobian controller, fed the reference's rate, does not have. The
/// runs stay within a centimetre, never stop and never pass the limits.
#[test]
fn catheter4_follows_firmware_lines_task_with_its_lag() {
    let rows = runs("catheter4");
    table("catheter4", &rows);
    for (label, [fz, cl, _]) in &rows {
        assert!(fz.stopped.is_none() && cl.stopped.is_none(), "{label}");
        assert_eq!(fz.ticks, 2400);
        assert!(fz.max_speed <= 0.3 * (1.0 + 1e-12), "{label}: {fz:?}");
        assert!(fz.max_error < 0.01, "{label}: {fz:?}");
    }
}
