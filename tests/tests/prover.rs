//! The prover (`synth::prove`): its enclosures hold the true values at random points of
//! random boxes, it finds a failure that a grid misses, and the counterexamples it reports
//! fail when checked independently with the true `J(eta)`.

#![allow(clippy::needless_range_loop)] // 3 x 3 matrix loops read as the math does

use arcsynth_tests::{root, synth};
use proptest::prelude::*;
use synth::interval::Interval;
use synth::kinematics::{Manipulator, Workspace};
use synth::lmi::Problem;
use synth::mat3::{self, Mat3};
use synth::membership::{Partition, RuleBase};
use synth::prove::enclose::{self, Kinematics};
use synth::prove::model::Model;
use synth::prove::{ProofSettings, Target};

fn paper() -> Manipulator {
    Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap()
}

fn paper_rules() -> RuleBase {
    RuleBase {
        vars: [
            Partition::from_breaks(vec![0.015, 0.075], &[0.045], &[0.0045]),
            Partition::from_breaks(vec![-0.075, 0.0, 0.075], &[-0.03, 0.03], &[0.0075, 0.0075]),
            Partition::from_breaks(vec![0.075], &[], &[]),
        ],
    }
}

/// A box `[c - h, c + h]` in the paper's workspace (x, z > 0) and points inside it.
fn boxed() -> impl Strategy<Value = ([f64; 3], [f64; 3], Vec<[f64; 3]>)> {
    (
        (0.015..0.075f64, -0.075..0.075f64, 0.015..0.15f64),
        (1e-6..0.004f64, 1e-6..0.004f64, 1e-6..0.004f64),
        proptest::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64), 6),
    )
        .prop_map(|((x, y, z), (hx, hy, hz), pts)| {
            let c = [x, y, z];
            let h = [hx, hy, hz];
            let inside = pts
                .into_iter()
                .map(|(a, b, d)| [0, 1, 2].map(|k| c[k] - h[k] + 2.0 * h[k] * [a, b, d][k]))
                .collect();
            (c, h, inside)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// `J(eta)` over a box holds `synth::kinematics`' `J` at every point inside, with
    /// plain intervals and with Taylor models (polynomial and remainder).
    #[test]
    fn jacobian_enclosure_holds_the_true_jacobian((c, h, inside) in boxed()) {
        let m = paper();
        let kin = Kinematics::new(&m.t(), &m.t_inv()).unwrap();
        let plain = kin.jacobian(&[0, 1, 2].map(|k| Interval::new(c[k] - h[k], c[k] + h[k])));
        let model = kin.jacobian(&Model::variables([0, 1, 2].map(|k| c[k] - h[k]), c, [0, 1, 2].map(|k| c[k] + h[k])));
        for p in &inside {
            let j = m.jacobian(p).unwrap();
            let t = [0, 1, 2].map(|k| p[k] - c[k]);
            for r in 0..3 {
                for col in 0..3 {
                    prop_assert!(plain[r][col].contains(j[r][col]), "J({p:?})[{r}][{col}] = {} not in {:?}", j[r][col], plain[r][col]);
                    // (t is rounded: allow for it at J's scale.)
                    let at = model[r][col].at(t).widen(1e-12 * (1.0 + j[r][col].abs()));
                    prop_assert!(at.contains(j[r][col]), "J({p:?})[{r}][{col}] = {} not in {at:?}", j[r][col]);
                }
            }
        }
    }

    /// The rule weights over a box hold `synth::membership`'s at every point inside, as
    /// intervals and as Taylor models.
    #[test]
    fn weight_enclosures_hold_the_weights((c, h, inside) in boxed()) {
        let rules = paper_rules();
        let b = [0, 1, 2].map(|k| Interval::new(c[k] - h[k], c[k] + h[k]));
        let mut grades = enclose::grade_space::<Interval>(&rules);
        let mut w = vec![Interval::ZERO; rules.len()];
        enclose::weights(&rules, &b, &mut grades, &mut w);
        let mb = Model::variables([0, 1, 2].map(|k| c[k] - h[k]), c, [0, 1, 2].map(|k| c[k] + h[k]));
        let mut mgrades = enclose::grade_space::<Model>(&rules);
        let mut mw = vec![mb[0]; rules.len()];
        enclose::weights(&rules, &mb, &mut mgrades, &mut mw);
        for p in &inside {
            let t = [0, 1, 2].map(|k| p[k] - c[k]);
            for (i, wi) in rules.weights(p).iter().enumerate() {
                prop_assert!(w[i].contains(*wi), "w_{i}({p:?}) = {wi} not in {:?}", w[i]);
                let at = mw[i].at(t).widen(1e-12);
                prop_assert!(at.contains(*wi), "w_{i}({p:?}) = {wi} not in {at:?}");
            }
        }
    }
}

/// A test design on a 6 mm cube about `[0.043, 0, 0.083]`: three x terms whose middle one is
/// a plateau of half-width `half` about `x0`, with sigmoid edges `width` wide; every rule's
/// gain is `F = -c J(centre)^-1`, except the middle rule's, which is `middle` times it.
struct Bump {
    rules: RuleBase,
    workspace: Workspace,
    f: Vec<Mat3>,
    problem: Problem,
    manipulator: Manipulator,
    /// `X = I`.
    x: synth::dense::Dense,
}

fn bump(x0: f64, half: f64, width: f64, middle: f64) -> Bump {
    let workspace = Workspace {
        x: [0.04, 0.046],
        y: [-0.003, 0.003],
        z: [0.08, 0.086],
    };
    let rules = RuleBase {
        vars: [
            Partition::from_breaks(
                vec![0.04, x0, 0.046],
                &[x0 - half, x0 + half],
                &[width, width],
            ),
            Partition::from_breaks(vec![0.0], &[], &[]),
            Partition::from_breaks(vec![0.083], &[], &[]),
        ],
    };
    let j = paper().jacobian(&[0.043, 0.0, 0.083]).unwrap();
    let inv = [0, 1, 2].map(|c| {
        let mut e = [0.0; 3];
        e[c] = 1.0;
        mat3::solve(&j, &e).unwrap()
    });
    let j_inv = mat3::transpose(&inv);
    let base = mat3::add_scaled(&mat3::ZERO, -5.0, &j_inv);
    let f = vec![base, mat3::add_scaled(&mat3::ZERO, middle, &base), base];
    let problem = Problem {
        sigma1: 10.0,
        sigma2: 10.0,
        b_r: synth::dense::Dense::from_rows(&[vec![1e-3], vec![1e-3], vec![1e-3]]),
        ..Problem::default()
    };
    Bump {
        rules,
        workspace,
        f,
        problem,
        manipulator: paper(),
        x: synth::dense::Dense::from_mat3(&mat3::IDENTITY),
    }
}

fn target<'a>(b: &'a Bump, g: &'a [Mat3]) -> Target<'a> {
    Target {
        problem: &b.problem,
        plant: b.manipulator.command_map(),
        rules: &b.rules,
        workspace: b.workspace.axes(),
        vertices: &[],
        x: &b.x,
        f: &b.f,
        k: &[],
        g,
        gain_error: 0.0,
        gain_error_abs: [[[0.0; 3]; 3]; 2],
        precision: "f64",
    }
}

#[test]
fn the_prover_proves_a_smooth_design_on_the_whole_box() {
    // Smooth memberships (1 mm edges) and one gain everywhere: the condition holds with a
    // wide margin, and the whole cube is proved.
    let b = bump(0.043, 0.001, 0.001, 1.0);
    let g = vec![mat3::ZERO; 3];
    let proof = synth::prove::prove(&target(&b, &g), &ProofSettings::default()).unwrap();
    assert_eq!(proof.proved_fraction, 1.0, "{proof:?}");
    assert!(proof.counterexamples.is_empty());
}

#[test]
fn the_prover_finds_a_failure_between_grid_points() {
    // The 15^3 grid's x planes are 6/14 mm apart; the middle rule, destabilising (its gain
    // flipped), is on only within 0.1 mm of x0, half-way between two planes, with 5 um
    // edges: at every grid point its weight is below 1e-9, so the grid holds everywhere.
    let spacing = 0.006 / 14.0;
    let x0 = 0.04 + 6.5 * spacing;
    let b = bump(x0, 1e-4, 5e-6, -1.0);
    let g = vec![mat3::ZERO; 3];
    let m = paper();
    let grid = synth::verify::grid_check(
        &b.problem,
        &|eta| m.jacobian(eta),
        &[],
        &b.rules,
        &b.workspace,
        &synth::verify::Loop::p(&mat3::IDENTITY, &b.f, &g),
        15,
    );
    assert_eq!(
        grid.holds, grid.points,
        "the grid misses the bump: {grid:?}"
    );
    let proof = synth::prove::prove(&target(&b, &g), &ProofSettings::default()).unwrap();
    assert!(proof.proved_fraction < 1.0);
    assert!(!proof.counterexamples.is_empty(), "{proof:?}");
    for c in &proof.counterexamples {
        assert!(
            (c.point[0] - x0).abs() < 1e-4,
            "the failure is in the bump: {c:?}"
        );
        // Checked independently: the full matrices' eigenvalues at that point.
        let w = b.rules.weights(&c.point);
        let fb = mat3::weighted_sum(&w, &b.f);
        let j = m.jacobian(&c.point).unwrap();
        let (margin, _, _) = synth::verify::point_margins(
            &b.problem,
            &synth::dense::Dense::from_mat3(&j),
            &synth::verify::Loop::p(&mat3::IDENTITY, &[fb], &[mat3::ZERO]),
            &[],
        );
        assert!(
            margin < 0.0 && (margin - c.margin).abs() <= 1e-9 * margin.abs(),
            "{c:?}: {margin}"
        );
    }
}

#[test]
fn paper_line_counterexamples_fail_with_the_true_jacobian() {
    let out = synth(&[
        "certify",
        root().join("specs/paper_line.toml").to_str().unwrap(),
        "--gains",
        root()
            .join("generated/gains/paper_line.gains.toml")
            .to_str()
            .unwrap(),
        "--prove",
        "--prove-boxes",
        "4000",
        "--json",
    ]);
    assert_eq!(out.code, 6, "not proved on the whole box: {}", out.stderr);
    let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    let proof = &v["proof"];
    let fraction = proof["proved_fraction"].as_f64().unwrap();
    assert!((0.0..1.0).contains(&fraction), "{proof}");
    // Within the budget (split in equal shares over the workspace's parts, some of which
    // may finish early).
    let boxes = proof["boxes"].as_u64().unwrap();
    assert!((1000..=4000).contains(&boxes), "{proof}");
    assert!(proof["time_ms"].as_f64().unwrap() > 0.0);
    assert_eq!(proof["conditions"][0], "Theorem 1");
    let examples = proof["counterexamples"].as_array().unwrap();
    assert!(!examples.is_empty(), "{proof}");
    // Each fails when checked with the true J at that point, with the X the proof used: the
    // one the gains file's certificate names.
    let spec = synth::spec::Spec::load(&root().join("specs/paper_line.toml")).unwrap();
    let file = synth::gains::GainsFile::load_for(
        &root().join("generated/gains/paper_line.gains.toml"),
        &spec,
    )
    .unwrap();
    let x: Mat3 = file.certificate.as_ref().unwrap().x.block3(0, 0);
    let f = synth::synthesis::module_gains(&spec, &file.f(), &[], &file.g())
        .unwrap()
        .f;
    let problem = synth::synthesis::judged_problem(&spec, None);
    for c in examples {
        let p: [f64; 3] = serde_json::from_value(c["point"].clone()).unwrap();
        let w = spec.model.rules.weights(&p);
        let fb = mat3::weighted_sum(&w, &f);
        let j = spec.manipulator.jacobian(&p).unwrap();
        let one = synth::verify::Loop::p(&x, &[fb], &[mat3::ZERO]);
        let (margin, _, _) =
            synth::verify::point_margins(&problem, &synth::dense::Dense::from_mat3(&j), &one, &[]);
        let reported = c["margin"].as_f64().unwrap();
        assert!(margin < 0.0, "{c}: margin {margin}");
        assert!(
            (margin - reported).abs() <= 1e-9 * margin.abs(),
            "{c}: {margin} vs {reported}"
        );
    }
}

/// `synth solve SPEC --out OUT --no-code EXTRA...`.
fn solve_into(
    spec: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> arcsynth_tests::Run {
    let mut args = vec![
        "solve",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-code",
    ];
    args.extend_from_slice(extra);
    synth(&args)
}

/// The tiny spec with `extra`, solved into `OUT` (`--no-code`) and asserted to succeed:
/// the directory (kept for the files' lifetime), the spec, `OUT` and the run.
fn solved_tiny(
    extra: &str,
) -> (
    tempfile::TempDir,
    std::path::PathBuf,
    std::path::PathBuf,
    arcsynth_tests::Run,
) {
    let dir = tempfile::tempdir().unwrap();
    let spec = arcsynth_tests::temp_spec(&dir, "tiny.toml", &tiny_spec(extra));
    let out = dir.path().join("out");
    let run = solve_into(&spec, &out, &[]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    (dir, spec, out, run)
}

/// A one-rule spec on a 4 mm cube, with `prove = true` (and `extra` appended to
/// `[synthesis]`).
fn tiny_spec(extra: &str) -> String {
    format!(
        r#"name = "tiny_proved"
description = "One rule on a 4 mm cube"

[manipulator]
d = 0.005
tendon_angles_deg = [90.0, 210.0, 330.0]

[workspace]
x = [0.043, 0.047]
y = [-0.002, 0.002]
z = [0.078, 0.082]

[fuzzy]
fidelity_grid = 5

[fuzzy.x]
values = [0.045]

[fuzzy.y]
values = [0.0]

[fuzzy.z]
values = [0.08]

[reference]
b_r = [[-0.0005], [-0.002], [0.00175]]
initial = [0.045, 0.0, 0.08]
schedule = [{{ from = 0.0, r = [1.0] }}]

[synthesis]
sigma1 = 0.1
sigma2 = 0.1
{extra}

[output]
float = "f32"
"#
    )
}

#[test]
fn solve_with_prove_records_the_proof_and_certify_agrees() {
    let (_dir, spec, out, run) = solved_tiny("prove = true\nprove_boxes = 1000");
    assert!(
        run.stdout.contains("100.00 % of the volume proved"),
        "{}",
        run.stdout
    );
    let gains = out.join("tiny_proved.gains.toml");
    let text = std::fs::read_to_string(&gains).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    let proof = &v["certificate"]["proof"];
    assert_eq!(proof["proved_fraction"].as_float(), Some(1.0));
    assert_eq!(proof["precision"].as_str(), Some("f32"));
    assert_eq!(proof["counterexamples"].as_array().map(Vec::len), Some(0));
    // Readers do not trust the record: certify proves again, from the spec's levels.
    let again = synth(&[
        "certify",
        spec.to_str().unwrap(),
        "--gains",
        gains.to_str().unwrap(),
        "--prove",
        "--json",
    ]);
    assert_eq!(again.code, 0, "{}", again.stderr);
    let j: serde_json::Value = serde_json::from_str(&again.stdout).unwrap();
    assert_eq!(j["proof"]["proved_fraction"].as_f64(), Some(1.0));
}

#[test]
fn solve_with_prove_writes_nothing_when_the_proof_falls_short() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("specs/paper_line.toml"))
        .unwrap()
        .replace(
            "certify_grid = 21",
            "certify_grid = 5\nprove = true\nprove_boxes = 100",
        );
    let spec = arcsynth_tests::temp_spec(&dir, "paper_line.toml", &text);
    let out = dir.path().join("out");
    let run = solve_into(&spec, &out, &[]);
    assert_eq!(run.code, 6, "{}", run.stderr);
    assert!(
        run.stderr.contains("not proved on the whole workspace"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("box budget reached"), "{}", run.stderr);
    assert!(!out.join("paper_line.gains.toml").exists());
}

#[test]
fn prove_fields_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    for (extra, field, says) in [
        (
            "prove_boxes = 10",
            "synthesis.prove_boxes",
            "needs prove = true",
        ),
        (
            "prove = true\nprove_boxes = 0",
            "synthesis.prove_boxes",
            "expected 1 to 400000 boxes",
        ),
        (
            "robust = \"proved\"\nobjective = \"max-decay\"\nsample_rate_hz = 40.0",
            "synthesis.robust",
            "with max-decay there is none yet",
        ),
    ] {
        let spec = arcsynth_tests::temp_spec(&dir, "tiny.toml", &tiny_spec(extra));
        let run = synth(&["check", spec.to_str().unwrap()]);
        assert_eq!(run.code, 3, "{extra}: {}", run.stderr);
        assert!(
            run.stderr.contains(field) && run.stderr.contains(says),
            "{extra}: {}",
            run.stderr
        );
    }
}

#[test]
fn counterexample_guided_synthesis_proves_what_one_solve_does_not() {
    // One rule on a 3 x 4 x 3 cm box: the fuzzy model (J at the one operating point) is
    // too far from J at the box's edges, so the first design fails there; with each
    // counterexample added to the synthesis, a few rounds give a design proved on all of it.
    let dir = tempfile::tempdir().unwrap();
    let wide = |extra: &str| {
        tiny_spec(extra)
            .replace("x = [0.043, 0.047]", "x = [0.03, 0.06]")
            .replace("y = [-0.002, 0.002]", "y = [-0.02, 0.02]")
            .replace("z = [0.078, 0.082]", "z = [0.06, 0.09]")
    };
    let once = arcsynth_tests::temp_spec(
        &dir,
        "once.toml",
        &wide("prove = true\nprove_boxes = 20000"),
    );
    let out = dir.path().join("out");
    let run = solve_into(&once, &out, &[]);
    assert_eq!(run.code, 6, "one solve is not proved: {}", run.stderr);
    assert!(
        run.stderr.contains("counterexample: Theorem 1 fails"),
        "{}",
        run.stderr
    );
    let refined = arcsynth_tests::temp_spec(
        &dir,
        "refined.toml",
        &wide("robust = \"proved\"\nprove_boxes = 20000"),
    );
    let run = solve_into(&refined, &out, &["--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["proof"]["proved_fraction"].as_f64(), Some(1.0));
    let text = std::fs::read_to_string(out.join("tiny_proved.gains.toml")).unwrap();
    let g: toml::Value = toml::from_str(&text).unwrap();
    let r = &g["optimum"]["refinement"];
    let rounds = r["rounds"].as_integer().unwrap();
    assert!(
        (2..=synth::refine::MAX_ROUNDS as i64).contains(&rounds),
        "{r}"
    );
    assert!(r["points_added"].as_integer().unwrap() > 0, "{r}");
    assert_eq!(
        g["certificate"]["proof"]["proved_fraction"].as_float(),
        Some(1.0)
    );
    // Checked again from the spec's levels, without the added points.
    let gains = out.join("tiny_proved.gains.toml");
    let again = synth(&[
        "certify",
        refined.to_str().unwrap(),
        "--gains",
        gains.to_str().unwrap(),
        "--prove",
    ]);
    assert_eq!(again.code, 0, "{}{}", again.stdout, again.stderr);
}

#[test]
fn a_stated_decay_rate_is_backed_off_and_claimed_as_stated() {
    let (_dir, spec, out, run) =
        solved_tiny("robust = \"proved\"\ndecay_rate = 0.1\nprove_boxes = 2000");
    assert!(
        run.stdout
            .contains("solved for a decay rate 1.1 times the claimed 0.1 1/s"),
        "{}",
        run.stdout
    );
    let gains = out.join("tiny_proved.gains.toml");
    let g: toml::Value = toml::from_str(&std::fs::read_to_string(&gains).unwrap()).unwrap();
    assert_eq!(
        g["optimum"]["refinement"]["decay_backoff"].as_float(),
        Some(0.1)
    );
    assert_eq!(g["certificate"]["decay_rate"].as_float(), Some(0.1));
    assert_eq!(g["optimum"]["decay_rate"].as_float(), Some(0.1));
    let again = synth(&[
        "certify",
        spec.to_str().unwrap(),
        "--gains",
        gains.to_str().unwrap(),
        "--prove",
    ]);
    assert_eq!(again.code, 0, "{}{}", again.stdout, again.stderr);
    assert!(
        again.stdout.contains("Theorem 1 with decay rate 0.1 1/s"),
        "{}",
        again.stdout
    );
}

#[test]
fn a_failing_constant_block_is_never_proved() {
    // 2 sigma1^2 = 2e-4 < eps2 = 1e-3: Theorem 1's eta_r block is positive, the condition
    // fails everywhere, whatever the e block does.
    let mut b = bump(0.043, 0.001, 0.001, 1.0);
    b.problem.sigma1 = 0.01;
    let g = vec![mat3::ZERO; 3];
    let r = synth::prove::prove(&target(&b, &g), &ProofSettings::default());
    assert!(
        matches!(&r, Err(synth::prove::ProofError::Invalid(m)) if m.contains("sigma1")),
        "{r:?}"
    );
}

/// The proof runs on several threads over fixed parts of the workspace: the same report
/// every time, whatever the threads' timing.
#[test]
fn proof_reports_are_deterministic() {
    let spec = synth::spec::Spec::load(&root().join("specs/paper_line.toml")).unwrap();
    let file = synth::gains::GainsFile::load_for(
        &root().join("generated/gains/paper_line.gains.toml"),
        &spec,
    )
    .unwrap();
    let problem = synth::synthesis::judged_problem(&spec, None);
    let x = file.certificate.as_ref().unwrap().x.clone();
    let settings = ProofSettings {
        max_boxes: 3000,
        ..ProofSettings::default()
    };
    let run = || {
        synth::synthesis::prove(&spec, &problem, &x, (&file.f(), &[], &file.g()), &settings)
            .unwrap()
            .0
    };
    let first = run();
    assert!(
        first.boxes <= 3000 && !first.counterexamples.is_empty(),
        "{first:?}"
    );
    for _ in 0..3 {
        assert_eq!(run(), first);
    }
}

/// A norm-bound model error `||dJ||_2 <= delta` is proved for: the solve proves the tiny
/// designs (P, and PI at 40 Hz) for their delta, the conditions then hold with random such
/// `dJ` at random points
/// of the box, and a delta far beyond the design's is not proved (while the centres, where
/// `dJ = 0` is checked, do not fail).
#[test]
fn a_norm_bound_model_error_is_proved_for() {
    // A P design, and one with integral action sampled at 40 Hz (the sampled-data
    // condition's loss too, whose bound is looser: 0.1 is not proved there, for P designs
    // either, docs/certification.md).
    for (extra, delta) in [
        ("", 0.1),
        ("\nintegral = true\nsample_rate_hz = 40.0", 0.01),
    ] {
        norm_bound_case(extra, delta);
    }
}

fn norm_bound_case(extra: &str, delta: f64) {
    let (_dir, spec_path, out, run) = solved_tiny(&format!(
        "prove = true\nprove_boxes = 4000\nmodel_error_bound = {delta}{extra}"
    ));
    assert!(
        run.stdout.contains(&format!("||dJ||_2 <= {delta}")),
        "{}",
        run.stdout
    );
    let spec = synth::spec::Spec::load(&spec_path).unwrap();
    let file =
        synth::gains::GainsFile::load_for(&out.join("tiny_proved.gains.toml"), &spec).unwrap();
    let problem = synth::synthesis::judged_problem(&spec, None);
    let x = file.certificate.as_ref().unwrap().x.clone();
    let (f, k, g) = (file.f(), file.k(), file.g());
    let gains = synth::verify::Loop::new(&x, &f, &k, &g);
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let ws = spec.workspace.axes();
    for _ in 0..200 {
        let p = ws.map(|[lo, hi]| lo + (hi - lo) * uniform());
        let mut d = [[0.0; 3]; 3];
        for row in &mut d {
            for v in row.iter_mut() {
                *v = 2.0 * uniform() - 1.0;
            }
        }
        // Scaled to the ball's surface (the Frobenius norm bounds the spectral one).
        let norm = d.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        let d = d.map(|row| row.map(|v| delta * v / norm));
        let one = gains.blended(&spec.model.rules.weights(&p));
        let plant = mat3::add_scaled(&spec.manipulator.jacobian(&p).unwrap(), 1.0, &d);
        let (margin, sampled, _) = synth::verify::point_margins(
            &problem,
            &synth::dense::Dense::from_mat3(&plant),
            &one,
            &[],
        );
        assert!(
            margin > 0.0 && sampled.is_none_or(|m| m > 0.0),
            "{extra}: at {p:?} with dJ {d:?}: {margin} {sampled:?}"
        );
    }
    let wide = Problem {
        model_error_bound: Some(50.0),
        ..problem.clone()
    };
    let settings = ProofSettings {
        max_boxes: 2000,
        ..ProofSettings::default()
    };
    let (p, _) = synth::synthesis::prove(&spec, &wide, &x, (&f, &k, &g), &settings).unwrap();
    assert!(
        p.proved_fraction < 1.0 && p.counterexample_boxes == 0,
        "{p:?}"
    );
}

/// The prover's exact reductions to 3 x 3 matrices in `e` (Schur complements on the
/// conditions' constant blocks: the reference channels, and with integral action the
/// integrator's rows too) decide every condition as `synth::verify`'s full matrices do: at
/// random points of the workspace, for both model-error vertices, the prover's centre check
/// fails exactly where the full matrix's margin is negative. Each design is judged at its
/// spec's levels and at harder ones (half the rate), under
/// which both outcomes occur often.
#[test]
fn the_reductions_decide_as_the_full_matrices_do() {
    for (name, harder) in [
        ("firmware_line_pi", false),
        ("firmware_line_pi", true),
        ("firmware_line", false),
        ("firmware_line", true),
    ] {
        let spec = synth::spec::Spec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
        let file = synth::gains::GainsFile::load_for(
            &root().join(format!("generated/gains/{name}.gains.toml")),
            &spec,
        )
        .unwrap();
        let mut problem = synth::synthesis::judged_problem(&spec, None);
        if harder {
            problem.sample_period = problem.sample_period.map(|t| 2.0 * t);
        }
        let x = file.certificate.as_ref().unwrap().x.clone();
        let held = synth::synthesis::module_gains(&spec, &file.f(), &file.k(), &file.g()).unwrap();
        let target = Target {
            problem: &problem,
            plant: spec.manipulator.command_map(),
            rules: &spec.model.rules,
            workspace: spec.workspace.axes(),
            vertices: &spec.synthesis.model_error_vertices,
            x: &x,
            f: &held.f,
            k: &held.k,
            g: &held.g,
            gain_error: 0.0,
            gain_error_abs: [[[0.0; 3]; 3]; 2],
            precision: "f32",
        };
        let gains = synth::verify::Loop::new(&x, &held.f, &held.k, &held.g);
        let mut rng = arcsynth_tests::SplitMix(20261216);
        let ws = spec.workspace.axes();
        let (mut compared, mut failing, mut skipped) = (0, 0, 0);
        for _ in 0..300 {
            let eta = ws.map(|[lo, hi]| lo + (hi - lo) * rng.next_f64());
            let reduced = synth::prove::failing_at(&target, &eta).unwrap();
            let one = gains.blended(&spec.model.rules.weights(&eta));
            let j = spec.manipulator.jacobian(&eta).unwrap();
            for (v, d) in spec.synthesis.model_error_vertices.iter().enumerate() {
                let (t1, sampled, _) = synth::verify::point_margins(
                    &problem,
                    &synth::dense::Dense::from_mat3(&mat3::add_scaled(&j, 1.0, d)),
                    &one,
                    &[],
                );
                for (q, margin) in [t1, sampled.unwrap()].into_iter().enumerate() {
                    // Too close to 0 for float eigenvalues to decide.
                    if margin.abs() < 1e-3 {
                        skipped += 1;
                        continue;
                    }
                    compared += 1;
                    failing += usize::from(margin < 0.0);
                    assert_eq!(
                        reduced[2 * v + q],
                        margin < 0.0,
                        "{name}: condition {q} at {eta:?}, vertex {v}: full-matrix margin {margin:e}"
                    );
                }
            }
        }
        println!(
            "{name} (harder: {harder}): {compared} decisions agree ({failing} failing), {skipped} too close to 0"
        );
        assert!(compared >= 1150, "{name}: {compared}");
        if harder {
            assert!(
                (100..compared - 100).contains(&failing),
                "{name}: {failing} failing"
            );
        }
    }
}

/// Integral action (`integral = true`, a 6 x 6 `X`): `synth solve` with `prove = true`
/// proves the design on the whole box at 40 Hz with a decay rate, `synth certify --prove`
/// proves it again from the spec's levels, the full matrices hold at random points of the
/// box, and the same gains judged at a rate slow enough to fail at the box's centre are not
/// proved: the prover reports counterexamples, each failing on `synth::verify`'s full
/// matrices.
#[test]
fn an_integral_design_is_proved_on_the_whole_box() {
    let (_dir, spec_path, out, run) = solved_tiny(
        "integral = true\nsample_rate_hz = 40.0\ndecay_rate = 0.05\nprove = true\nprove_boxes = 4000",
    );
    assert!(
        run.stdout.contains("100.00 % of the volume proved"),
        "{}",
        run.stdout
    );
    let gains = out.join("tiny_proved.gains.toml");
    let certify = |spec: &std::path::Path| {
        synth(&[
            "certify",
            spec.to_str().unwrap(),
            "--gains",
            gains.to_str().unwrap(),
            "--prove",
            "--json",
        ])
    };
    let again = certify(&spec_path);
    assert_eq!(again.code, 0, "{}{}", again.stdout, again.stderr);
    let j: serde_json::Value = serde_json::from_str(&again.stdout).unwrap();
    assert_eq!(j["proof"]["proved_fraction"].as_f64(), Some(1.0));
    let conditions = j["proof"]["conditions"].to_string();
    assert!(
        conditions.contains("X >= diag(") && conditions.contains("sampled data at 40 Hz"),
        "{conditions}"
    );
    // The full matrices at random points.
    let spec = synth::spec::Spec::load(&spec_path).unwrap();
    let file = synth::gains::GainsFile::load_for(&gains, &spec).unwrap();
    let problem = synth::synthesis::judged_problem(&spec, None);
    let x = file.certificate.as_ref().unwrap().x.clone();
    assert_eq!((x.rows(), x.cols()), (6, 6));
    let (f, k, g) = (file.f(), file.k(), file.g());
    let gains_loop = synth::verify::Loop::new(&x, &f, &k, &g);
    let mut rng = arcsynth_tests::SplitMix(14);
    let ws = spec.workspace.axes();
    for _ in 0..200 {
        let p = ws.map(|[lo, hi]| lo + (hi - lo) * rng.next_f64());
        let one = gains_loop.blended(&spec.model.rules.weights(&p));
        let j = spec.manipulator.jacobian(&p).unwrap();
        let (t1, sampled, _) =
            synth::verify::point_margins(&problem, &synth::dense::Dense::from_mat3(&j), &one, &[]);
        assert!(
            t1 > 0.0 && sampled.unwrap() > 0.0,
            "at {p:?}: {t1} {sampled:?}"
        );
    }
    // The same gains at the first of a few slower rates where the full matrix fails at the
    // box's centre (gains files are bound to their spec: through the library).
    let centre = ws.map(|[lo, hi]| 0.5 * (lo + hi));
    let one = gains_loop.blended(&spec.model.rules.weights(&centre));
    let j = spec.manipulator.jacobian(&centre).unwrap();
    let slow = [0.1, 0.3, 1.0, 3.0, 10.0]
        .into_iter()
        .map(|t| Problem {
            sample_period: Some(t),
            ..problem.clone()
        })
        .find(|p| {
            synth::verify::point_margins(p, &synth::dense::Dense::from_mat3(&j), &one, &[])
                .1
                .unwrap()
                < 0.0
        })
        .expect("a rate slow enough to fail");
    let (p, _) = synth::synthesis::prove(
        &spec,
        &slow,
        &x,
        (&f, &k, &g),
        &ProofSettings {
            max_boxes: 4000,
            ..ProofSettings::default()
        },
    )
    .unwrap();
    assert!(
        p.proved_fraction < 1.0 && !p.counterexamples.is_empty(),
        "{p:?}"
    );
    for c in &p.counterexamples {
        assert!(c.margin < 0.0, "{c:?}");
    }
}
