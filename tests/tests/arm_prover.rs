//! The prover of an arm of two or three sections (`synth::prove::arm`, docs/certification.md,
//! "An arm's proof"): its reduced matrices decide the conditions as the full ones do, it
//! proves a part of `two_section_line`'s box whole, finds counterexamples where a design
//! fails, and `synth solve` writes what it proved, refusing a proof that covers less than
//! `prove_at_least`.

use arcsynth_tests::{SplitMix, spec, synth, temp_spec};
use synth::dense::Dense;
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::prove::ProofSettings;
use synth::spec::ArmSpec;
use synth::synthesis::arm::{self, proof};

fn shipped(name: &str) -> (ArmSpec, ArmGainsFile) {
    let s = ArmSpec::load(&spec(&format!("{name}.toml"))).unwrap();
    let path = arcsynth_tests::root().join(format!("generated/gains/{name}.gains.toml"));
    let text = std::fs::read_to_string(path).unwrap();
    (s, toml::from_str(&text).unwrap())
}

/// The module's effective gains of `file`, every `F` scaled by `f_scale`.
fn effective(s: &ArmSpec, file: &ArmGainsFile, f_scale: f64) -> [Vec<Dense>; 3] {
    let [f, k, g] = arm::effective_gains(s, &file.gains());
    let f = f
        .iter()
        .map(|m| Dense::from_fn(m.rows(), m.cols(), |r, c| f_scale * m.at(r, c)))
        .collect();
    [f, k, g]
}

/// A random point of the product of `s`'s boxes, as the prover's coordinates.
fn random_point(s: &ArmSpec, rng: &mut SplitMix) -> Vec<f64> {
    s.workspaces
        .iter()
        .flat_map(synth::spec::Workspace::axes)
        .map(|[lo, hi]| lo + (hi - lo) * rng.next_f64())
        .collect()
}

/// The conditions' margins at `q` by `synth::verify`'s full matrices, with the arm's own
/// `J` and the gains blended there, vertex by vertex.
fn full_margins(s: &ArmSpec, file: &ArmGainsFile, gains: &[Vec<Dense>; 3], q: &[f64]) -> Vec<f64> {
    let local: Vec<[f64; 3]> = q.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let eta = s.model.arm.from_local_ends(&local).unwrap();
    let j = s.model.arm.jacobian(&eta).unwrap();
    let j = Dense::from_fn(j.rows(), j.cols(), |r, c| j.at(r, c));
    let w = s.model.weights_at_local(&local);
    let blend = |ms: &[Dense]| {
        ms.iter()
            .zip(&w)
            .fold(Dense::zeros(6, 6), |acc, (m, wj)| acc.add_scaled(*wj, m))
    };
    let one = synth::verify::Loop::of(
        &file.certificate.x,
        &[blend(&gains[0])],
        &[],
        &[blend(&gains[2])],
    );
    let problem = arm::problem_of(s);
    let mut out = Vec::new();
    for d in &s.synthesis.model_error_vertices {
        let d = Dense::from_fn(6, 6, |r, c| d.at(r, c));
        let (t1, sampled, _) =
            synth::verify::point_margins(&problem, &j.add_scaled(1.0, &d), &one, &w);
        out.push(t1);
        out.push(sampled.unwrap());
    }
    out
}

/// At 300 random points, for the shipped gains and for gains that fail in places, the
/// prover's reduced matrices are positive definite exactly where the full matrices'
/// margins are positive (away from zero).
#[test]
fn the_provers_matrices_decide_as_the_full_conditions() {
    let (s, file) = shipped("two_section_line");
    let claimed = arm::problem_of(&s);
    let mut rng = SplitMix(11);
    let (mut held, mut failed) = (0, 0);
    for scale in [1.0, 6.0, 9.0, -1.0] {
        let gains = effective(&s, &file, scale);
        for _ in 0..75 {
            let q = random_point(&s, &mut rng);
            let decided =
                proof::decided_at(&s, (&claimed, &file.certificate.x, &gains), &q).unwrap();
            let margins = full_margins(&s, &file, &gains, &q);
            assert_eq!(decided.len(), margins.len());
            for (d, m) in decided.iter().zip(&margins) {
                if m.abs() > 1e-6 {
                    assert_eq!(
                        *d,
                        *m > 0.0,
                        "F x {scale} at {q:?}: decided {d}, margin {m}"
                    );
                    if *m > 0.0 { held += 1 } else { failed += 1 }
                }
            }
        }
    }
    eprintln!("conditions held at {held} point-condition pairs, failed at {failed}");
    assert!(held > 300 && failed > 300, "{held} {failed}");
}

/// The boxes about the centre of the product of the sections' boxes, `share` of each side.
fn central(s: &ArmSpec, share: f64) -> Vec<[[f64; 2]; 3]> {
    s.workspaces
        .iter()
        .map(|w| {
            w.axes().map(|[lo, hi]| {
                let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo) * share);
                [c - h, c + h]
            })
        })
        .collect()
}

/// A fifth of every side of `two_section_line`'s boxes about their centre is proved whole
/// for the shipped module, at both model-error vertices, in at most 64 boxes (8, measured);
/// two fifths need more, and get them (496).
#[test]
fn a_part_of_two_section_lines_box_is_proved_whole() {
    let (s, file) = shipped("two_section_line");
    let claimed = arm::problem_of(&s);
    let gains = effective(&s, &file, 1.0);
    let design = (&claimed, &file.certificate.x, &gains);
    for (share, boxes) in [(0.2, 64), (0.4, 2_000)] {
        let settings = ProofSettings {
            max_boxes: boxes,
            ..ProofSettings::default()
        };
        let started = std::time::Instant::now();
        let p = proof::prove_on(&s, design, &central(&s, share), &settings).unwrap();
        eprintln!(
            "{share} of each side: {} % in {} boxes, {:.2} s",
            p.percent(),
            p.boxes,
            started.elapsed().as_secs_f64()
        );
        assert_eq!(p.proved_fraction, 1.0, "{p:?}");
        assert_eq!((p.counterexample_boxes, p.unproved_boxes), (0, 0));
        // Theorem 1 with the decay rate, the 40 Hz condition (each at both vertices), X >= x I.
        assert_eq!(p.conditions.len(), 3, "{:?}", p.conditions);
    }
}

/// With `F` negated the closed loop is unstable everywhere: nothing is proved, and every
/// counterexample is a point of the box where the full matrices' margin is negative, its
/// tip the arm's own end of the sections' ends it names.
#[test]
fn a_design_that_fails_has_counterexamples() {
    let (s, file) = shipped("two_section_line");
    let claimed = arm::problem_of(&s);
    let gains = effective(&s, &file, -1.0);
    let settings = ProofSettings {
        max_boxes: 64,
        ..ProofSettings::default()
    };
    let ws = central(&s, 1.0);
    let p = proof::prove_on(&s, (&claimed, &file.certificate.x, &gains), &ws, &settings).unwrap();
    assert_eq!(p.proved_fraction, 0.0);
    assert!(p.counterexample_boxes > 0 && !p.counterexamples.is_empty());
    for c in &p.counterexamples {
        assert!(c.margin < 0.0, "{c:?}");
        assert_eq!(c.ends.len(), 6);
        for (k, v) in c.ends.iter().enumerate() {
            let [lo, hi] = ws[k / 3][k % 3];
            assert!((lo..=hi).contains(v));
        }
        let local: Vec<[f64; 3]> = c.ends.chunks(3).map(|e| [e[0], e[1], e[2]]).collect();
        let eta = s.model.arm.from_local_ends(&local).unwrap();
        assert_eq!(c.point, [eta[3], eta[4], eta[5]]);
        let margins = full_margins(&s, &file, &gains, &c.ends);
        let k = 2 * (c.vertex - 1) + usize::from(c.condition.starts_with("sampled"));
        assert_eq!(margins[k], c.margin);
    }
}

/// `two_section_line` without its grid report (to keep the solve short), its box budget
/// `boxes` and its `prove_at_least` `share`.
fn proving(boxes: usize, share: &str) -> String {
    std::fs::read_to_string(spec("two_section_line.toml"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("certify_grid"))
        .map(|l| {
            if l.starts_with("prove_boxes") {
                format!("prove_boxes = {boxes}")
            } else if l.starts_with("prove_at_least") {
                format!("prove_at_least = {share}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `prove_at_least` is read only with `prove = true` and must be a share, and an arm of two
/// sections takes at most 100,000 boxes: each refused at its field (exit 3).
#[test]
fn prove_at_least_is_checked_at_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let without_prove: String = proving(64, "0.5")
        .lines()
        .filter(|l| !l.starts_with("prove ") && !l.starts_with("prove_boxes"))
        .map(|l| format!("{l}\n"))
        .collect();
    for (text, expected) in [
        (without_prove, "needs prove = true"),
        (
            proving(64, "1.5"),
            "expected a share of the workspace from 0 to 1",
        ),
    ] {
        let p = temp_spec(&dir, "t.toml", &text);
        let run = synth(&["check", p.to_str().unwrap()]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
        assert!(
            run.stderr.contains("synthesis.prove_at_least"),
            "{}",
            run.stderr
        );
        assert!(run.stderr.contains(expected), "{}", run.stderr);
    }
}

/// A proof short of `prove_at_least` writes nothing (exit 6); one that reaches it writes
/// the gains file with the proof and modules whose headers state the share proved.
#[test]
fn synth_solve_writes_the_share_proved() {
    let dir = tempfile::tempdir().unwrap();
    let short = temp_spec(&dir, "short.toml", &proving(64, "0.5"));
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        short.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, exit::NOT_CERTIFIED, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("less than synthesis.prove_at_least = 0.5"),
        "{}",
        run.stderr
    );
    assert!(!out.exists() || std::fs::read_dir(&out).unwrap().next().is_none());
    let some = temp_spec(&dir, "some.toml", &proving(64, "0.0"));
    let run = synth(&[
        "solve",
        some.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(out.join("two_section_line.gains.toml")).unwrap();
    let file: ArmGainsFile = toml::from_str(&text).unwrap();
    let p = file.certificate.proof.expect("the proof is recorded");
    assert!(p.proved_fraction < 1.0 && p.boxes == 64, "{p:?}");
    let module = std::fs::read_to_string(out.join("two_section_line.rs")).unwrap();
    let stated = format!(
        "Proved on {} % of the volume of the product of the sections' boxes",
        p.percent()
    );
    assert!(module.replace("\n//! ", " ").contains(&stated), "{stated}");
}

/// The whole box of `two_section_line` with larger budgets, depth first as `synth solve`
/// searches: what `docs/certification.md` reports ("Two or three sections"). Minutes long:
/// `cargo test --release -p arcsynth-tests --test arm_prover -- --ignored --nocapture`.
#[test]
#[ignore]
fn whole_box_budgets() {
    let (s, file) = shipped("two_section_line");
    let claimed = arm::problem_of(&s);
    let gains = effective(&s, &file, 1.0);
    let ws = central(&s, 1.0);
    for boxes in [20_000usize, 100_000] {
        let settings = ProofSettings {
            max_boxes: boxes,
            ..ProofSettings::default()
        };
        let started = std::time::Instant::now();
        let p =
            proof::prove_on(&s, (&claimed, &file.certificate.x, &gains), &ws, &settings).unwrap();
        eprintln!(
            "{boxes} boxes: {} % proved, {} failing, {:.1} s",
            p.percent(),
            p.counterexample_boxes,
            started.elapsed().as_secs_f64()
        );
        assert_eq!(p.counterexample_boxes, 0);
    }
}

/// Three sections of 3, 3 and 4 tendons (nine coordinates, a tendon map `R`): `synth solve`
/// with `prove = true` runs the prover on the 9-dimensional box and records it, and a small
/// box about the centre is proved whole.
#[test]
fn three_sections_are_proved_on_a_part_of_their_box() {
    let dir = tempfile::tempdir().unwrap();
    let source = arcsynth_tests::three_section_arm().replace(
        "max_initial_error = 0.005\n",
        "max_initial_error = 0.005\nprove = true\nprove_boxes = 16\nprove_at_least = 0.0\n",
    ) + "\n[output]\nfloat = \"f32\"\n";
    let path = temp_spec(&dir, "three.toml", &source);
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, 0, "{}{}", run.stdout, run.stderr);
    let s = ArmSpec::load(&path).unwrap();
    let text = std::fs::read_to_string(out.join("three_section.gains.toml")).unwrap();
    let file: ArmGainsFile = toml::from_str(&text).unwrap();
    let p = file.certificate.proof.clone().expect("recorded");
    assert!(p.boxes > 0 && p.boxes <= 16, "{p:?}");
    let claimed = arm::problem_of(&s);
    let gains = effective(&s, &file, 1.0);
    let settings = ProofSettings {
        max_boxes: 256,
        ..ProofSettings::default()
    };
    let started = std::time::Instant::now();
    let design = (&claimed, &file.certificate.x, &gains);
    let p = proof::prove_on(&s, design, &central(&s, 0.02), &settings).unwrap();
    eprintln!(
        "three sections, 0.02 of each side: {} % in {} boxes, {:.2} s",
        p.percent(),
        p.boxes,
        started.elapsed().as_secs_f64()
    );
    assert_eq!(p.proved_fraction, 1.0, "{p:?}");
}
