//! The whole-workspace proof of an arm of one section and any number of tendons
//! (`synth::synthesis::arm::proof`, docs/certification.md, "An arm's proof"): the reduction
//! to the paper's section in the law's rates is the arm's own loop, the shipped `catheter4`
//! is proved on its whole workspace box (and its gains file records that proof), a loop
//! that fails is not proved, and the shipped f32 module stays within the gain error the
//! proof covers.

use std::path::Path;

use arcsynth_tests::{SplitMix, root, spec, synth, temp_spec};
use synth::dense::Dense;
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::prove::ProofSettings;
use synth::spec::ArmSpec;
use synth::synthesis::arm::{self, proof};

fn arm_spec(name: &str, source: &str) -> ArmSpec {
    ArmSpec::parse(Path::new(name), source.to_string()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn shipped(name: &str) -> (ArmSpec, ArmGainsFile) {
    let path = spec(&format!("{name}.toml"));
    let s = ArmSpec::load(&path).unwrap();
    let text =
        std::fs::read_to_string(root().join(format!("generated/gains/{name}.gains.toml"))).unwrap();
    (s, toml::from_str(&text).unwrap())
}

/// `catheter4`'s section with `angles` for its tendons.
fn with_tendons(angles: &str) -> ArmSpec {
    let text = std::fs::read_to_string(spec("catheter4.toml"))
        .unwrap()
        .replace("[0.0, 90.0, 180.0, 270.0]", angles);
    let n = angles.split(',').count();
    let limits = vec!["0.3"; n].join(", ");
    arm_spec(
        "arm.toml",
        &text.replace("[0.3, 0.3, 0.3, 0.3]", &format!("[{limits}]")),
    )
}

/// A random `rows x 3` matrix with entries in `[-1, 1)`.
fn random(rng: &mut SplitMix, rows: usize) -> Dense {
    Dense::from_fn(rows, 3, |_, _| 2.0 * rng.next_f64() - 1.0)
}

/// The prover's plant, `J_b T^-1` with `T = R' C`, times the law's gains `R' M` is the arm's
/// own tendon-space loop `J(eta) M` for any `M` (`C^+ R R' = C^+`), for three, four and five
/// tendons; with three, `T` is the paper's section's `T`.
#[test]
fn the_reduction_to_the_law_is_the_arms_own_loop() {
    let mut rng = SplitMix(5);
    for angles in [
        "[90.0, 210.0, 330.0]",
        "[0.0, 90.0, 180.0, 270.0]",
        "[10.0, 80.0, 150.0, 220.0, 290.0]",
    ] {
        let s = with_tendons(angles);
        let map = proof::command_map(&s).unwrap();
        let r = arm::tendon_map(&s.model.arm);
        let n = s.model.arm.tendons();
        let b = s.workspaces[0].axes();
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let eta = b.map(|[lo, hi]| lo + (hi - lo) * rng.next_f64());
            let m = random(&mut rng, n);
            let j = s.model.arm.jacobian(&eta).unwrap();
            let arm_loop = Dense::from_fn(3, n, |i, k| j.at(i, k)).mul(&m);
            let law = r
                .as_ref()
                .map_or_else(|| m.clone(), |r| r.transpose().mul(&m));
            let plant = Dense::from_mat3(&map.jacobian(&eta).unwrap());
            let reduced = plant.mul(&law);
            let scale = arm_loop.max_abs().max(1.0);
            worst = worst.max(reduced.add_scaled(-1.0, &arm_loop).max_abs() / scale);
        }
        assert!(worst < 1e-12, "{angles}: {worst:e}");
        if n == 3 {
            let paper = synth::kinematics::Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
            let gap = Dense::from_mat3(&map.t())
                .add_scaled(-1.0, &Dense::from_mat3(&paper.t()))
                .max_abs();
            assert!(gap < 1e-15, "{gap:e}");
        }
    }
}

/// The shipped `catheter4`: the law its f32 module computes from the checked-in gains is
/// proved again here, with the spec's levels and the file's `X`, on all of its workspace
/// box, and the gains file records exactly that proof.
#[test]
fn catheter4_is_proved_on_its_whole_workspace() {
    let (s, file) = shipped("catheter4");
    let effective = arm::effective_gains(&s, &file.gains());
    let claimed = arm::problem_of(&s);
    let settings = ProofSettings {
        max_boxes: s
            .synthesis
            .prove
            .unwrap_or(synth::budget::DEFAULT_PROOF_BOXES),
        ..ProofSettings::default()
    };
    let (p, time) = proof::prove(&s, &claimed, &file.certificate.x, &effective, &settings).unwrap();
    eprintln!(
        "catheter4: proved fraction {}, {} boxes, {:.0} ms; gain error covered {:.2e} per entry",
        p.proved_fraction,
        p.boxes,
        time.as_secs_f64() * 1e3,
        p.gain_error_abs
    );
    assert_eq!(p.proved_fraction, 1.0);
    assert!(p.counterexamples.is_empty() && p.unproved_boxes == 0);
    assert!(
        p.gain_error_abs > 0.0,
        "four tendons: the error is covered absolute"
    );
    assert_eq!(file.certificate.proof.as_ref(), Some(&p));
    let header = std::fs::read_to_string(root().join("generated/src/catheter4.rs")).unwrap();
    assert!(header.contains("Proved on the whole workspace box, not sampled"));
}

/// A loop that fails is not proved: `catheter4`'s gains with `F` negated give
/// counterexamples, each a point where the arm's own loop fails.
#[test]
fn a_destabilised_catheter_is_not_proved() {
    let (s, file) = shipped("catheter4");
    let [f, k, g] = arm::effective_gains(&s, &file.gains());
    let negated = f
        .iter()
        .map(|m| Dense::zeros(m.rows(), m.cols()).add_scaled(-1.0, m))
        .collect();
    let settings = ProofSettings {
        max_boxes: 2_000,
        ..ProofSettings::default()
    };
    let claimed = arm::problem_of(&s);
    let gains = [negated, k, g];
    let (p, _) = proof::prove(&s, &claimed, &file.certificate.x, &gains, &settings).unwrap();
    assert!(p.proved_fraction < 0.5, "{}", p.proved_fraction);
    assert!(!p.counterexamples.is_empty());
    assert!(p.counterexamples.iter().all(|c| c.margin < 0.0));
}

/// The shipped f32 module against what the proof covers, at 10,000 points of the workspace
/// with errors up to 5 mm (inside the ellipsoid, below the limits): its command in the
/// law's rates, `R' u`, is within the proof's absolute gain error of the law it computes
/// (`R' M_eff`), entry by entry, `|R'(u - u_law)|_i <= sum_c E_ic (|e_c| + |eta_r,c|)`.
/// Sampled evidence for the module's f32 arithmetic, which the prover does not model.
#[test]
fn the_shipped_catheter4_module_is_within_the_covered_gain_error() {
    use generated::catheter4 as ctl;
    let (s, file) = shipped("catheter4");
    let effective = arm::effective_gains(&s, &file.gains());
    let law = proof::law_gains(&s, &effective);
    let [ef, eg] = law.absolute;
    let r = arm::tendon_map(&s.model.arm).unwrap();
    let mut rng = SplitMix(23);
    let b = s.workspaces[0].axes();
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let eta_r = b.map(|[lo, hi]| lo + (hi - lo) * rng.next_f64());
        let e = [0, 1, 2].map(|_| 0.005 / 3f64.sqrt() * (2.0 * rng.next_f64() - 1.0));
        let eta = [0, 1, 2].map(|i| eta_r[i] + e[i]);
        let (eta32, r32) = (eta.map(|v| v as f32), eta_r.map(|v| v as f32));
        let Ok(u) = ctl::try_control(&eta32, &r32) else {
            continue;
        };
        // The law at the module's own (f32) inputs.
        let (eta, eta_r) = (eta32.map(f64::from), r32.map(f64::from));
        let w = s.model.weights(&eta).unwrap();
        let blend = |ms: &[Dense], v: &[f64; 3]| -> Vec<f64> {
            (0..4)
                .map(|t| {
                    (0..ms.len())
                        .map(|j| w[j] * (0..3).map(|c| ms[j].at(t, c) * v[c]).sum::<f64>())
                        .sum()
                })
                .collect()
        };
        let e = [0, 1, 2].map(|i| eta[i] - eta_r[i]);
        let (fe, gr) = (blend(&effective[0], &e), blend(&effective[2], &eta_r));
        for i in 0..3 {
            let gap: f64 = (0..4)
                .map(|t| r.at(t, i) * (f64::from(u[t]) - fe[t] - gr[t]))
                .sum::<f64>()
                .abs();
            let allowed: f64 = (0..3)
                .map(|c| ef[i][c] * e[c].abs() + eg[i][c] * eta_r[c].abs())
                .sum();
            worst = worst.max(gap / allowed);
        }
    }
    eprintln!(
        "catheter4 f32 module: its error in the law's rates is at most {worst:.3} of the covered"
    );
    assert!(worst <= 1.0, "{worst}");
}

/// `prove = true` on a one-section arm: one solve, proved after it. A feasibility design
/// (inside the feasible set) is proved and the proof lands in the gains file; the min-gain
/// design, on the set's boundary, leaves boxes unproved and nothing is written (exit 6:
/// `robust = "proved"` backs the claims off instead). On two sections `prove` with integral
/// action is refused at its field before any work (`tests/tests/arm_prover.rs` proves two
/// sections without).
#[test]
fn prove_true_proves_one_section_and_refuses_integral_action_on_two() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("catheter4.toml"))
        .unwrap()
        .replace("robust = \"proved\"", "robust = \"grid\"\nprove = true");
    let solve = |name: &str, text: &str| {
        let path = temp_spec(&dir, &format!("{name}.toml"), text);
        let out = dir.path().join(name);
        let run = synth(&[
            "solve",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        (run, out)
    };
    let feasible = text.replace("objective = \"min-gain\"", "objective = \"feasibility\"");
    let (run, out) = solve("feasible", &feasible);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stdout.contains("Proved on the whole workspace box"),
        "{}",
        run.stdout
    );
    let written = std::fs::read_to_string(out.join("catheter4.gains.toml")).unwrap();
    let file: ArmGainsFile = toml::from_str(&written).unwrap();
    assert_eq!(file.certificate.proof.map(|p| p.proved_fraction), Some(1.0));
    let (run, out) = solve("boundary", &text);
    assert_eq!(run.code, exit::NOT_CERTIFIED, "{}", run.stderr);
    assert!(
        run.stderr.contains("not proved on the whole workspace"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
    let two = std::fs::read_to_string(root().join("examples/arms/two_section.toml")).unwrap()
        + "prove = true\nintegral = true\n";
    let (run, out) = solve("two", &two);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("synthesis.prove")
            && run
                .stderr
                .contains("integral action on an arm of 2 sections"),
        "{}",
        run.stderr
    );
    assert!(!out.exists());
}
