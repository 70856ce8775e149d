//! Theorem 1 for any arm (`synth::synthesis::arm`, `synth solve` of a `[[section]]` spec):
//! designs of arms of several sections and of four tendons are solved and pass the
//! independent check, in the law's coordinates and again in tendon space as the gains file
//! holds them; their commands are consistent tendon speeds, their closed loops on the arm's
//! own kinematics converge, and one section of three tendons written as `[[section]]` gives
//! `[manipulator]`'s gains.

use std::path::Path;

use arcsynth_tests::{PAPER_LINE_SECTION, root, spec, synth, temp_spec};
use synth::dense::Dense;
use synth::exit;
use synth::gains::arm::ArmGainsFile;
use synth::lmi::SolveSettings;
use synth::spec::{ArmSpec, Spec};
use synth::synthesis::arm::{self, ArmDesign};

fn arm_spec(name: &str, source: &str) -> ArmSpec {
    ArmSpec::parse(Path::new(name), source.to_string()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn example(name: &str) -> String {
    std::fs::read_to_string(root().join("examples/arms").join(name)).unwrap()
}

/// The largest `|entry|` of a list of matrices.
fn largest(ms: &[Dense]) -> f64 {
    ms.iter().map(Dense::max_abs).fold(0.0, f64::max)
}

/// The size `synth check` counts for an arm's solve is the size the builder builds.
fn counted_is_built(spec: &ArmSpec) {
    let counted = synth::synthesis::arm_dims_of_round(spec, 0).size();
    let sdp = synth::lmi::build(
        &arm::problem_of(spec),
        synth::lmi::Mode::Design,
        &SolveSettings::default(),
    );
    assert_eq!(
        (counted.variables, counted.cones, counted.rows),
        (sdp.variables(), sdp.cones(), sdp.rows()),
        "{}",
        spec.name
    );
    assert!(counted.nonzeros >= sdp.nonzeros());
}

/// The closed loop on the arm's own kinematics at the control rate: `u = R sum_j w_j(eta)
/// (F_j e + G_j eta_r)` held for a period while `eta' = J(eta) u` (RK4, 8 substeps), from
/// `eta_r + e0`, with `eta_r` fixed. Returns `|e|` at the end and the largest
/// `|u1 + u3 - u2 - u4| / max |u|` when the arm has four tendons (0 otherwise).
fn closed_loop(spec: &ArmSpec, design: &ArmDesign, e0: &[f64], seconds: f64) -> (f64, f64) {
    let [f, _, g] = arm::tendon_gains(spec, design);
    let (model, eta_r) = (&spec.model, &spec.reference.initial);
    let period = 1.0 / spec.synthesis.sample_rate_hz.unwrap();
    let mut eta: Vec<f64> = eta_r.iter().zip(e0).map(|(r, e)| r + e).collect();
    let mut inconsistency = 0.0f64;
    for _ in 0..(seconds / period).round() as usize {
        let w = model
            .weights(&eta)
            .expect("the arm stays where its arcs reach");
        let e: Vec<f64> = eta.iter().zip(eta_r).map(|(a, b)| a - b).collect();
        let mut u = vec![0.0; model.arm.tendons()];
        for (j, wj) in w.iter().enumerate() {
            for (k, uk) in u.iter_mut().enumerate() {
                let fe: f64 = (0..e.len()).map(|c| f[j].at(k, c) * e[c]).sum();
                let ge: f64 = (0..e.len()).map(|c| g[j].at(k, c) * eta_r[c]).sum();
                *uk += wj * (fe + ge);
            }
        }
        if u.len() == 4 {
            let scale = u.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
            inconsistency = inconsistency.max((u[0] + u[2] - u[1] - u[3]).abs() / scale);
        }
        let rate = |eta: &[f64]| model.arm.jacobian(eta).expect("J").apply(&u);
        let h = period / 8.0;
        for _ in 0..8 {
            let step = |a: &[f64], k: &[f64], s: f64| -> Vec<f64> {
                a.iter().zip(k).map(|(x, d)| x + s * d).collect()
            };
            let k1 = rate(&eta);
            let k2 = rate(&step(&eta, &k1, h / 2.0));
            let k3 = rate(&step(&eta, &k2, h / 2.0));
            let k4 = rate(&step(&eta, &k3, h));
            for i in 0..eta.len() {
                eta[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    let e: f64 = eta
        .iter()
        .zip(eta_r)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    (e, inconsistency)
}

/// One section of four tendons at right angles: the law's three rates map to consistent
/// tendon speeds (`u1 + u3 = u2 + u4` to rounding, for every gain and every command), the
/// tendon limits hold on the ellipsoid, and the loop on the arm converges.
#[test]
fn four_tendons_command_consistent_speeds() {
    let spec = arm_spec("catheter4.toml", &example("catheter4.toml"));
    let design = arm::solve(&spec, &SolveSettings::default()).expect("certified");
    let c = &design.certificate;
    assert!(c.certified, "{c:?}");
    let problem = arm::problem_of(&spec);
    assert_eq!((problem.task(), problem.tendons()), (3, 4));
    counted_is_built(&spec);
    let bound = c.tendon_bound.as_ref().expect("an envelope");
    assert_eq!(bound.len(), 4);
    assert!(bound.iter().all(|b| *b <= 0.3 * (1.0 + 1e-9)), "{bound:?}");
    let [f, _, g] = arm::tendon_gains(&spec, &design);
    let scale = largest(&f).max(largest(&g));
    for m in f.iter().chain(&g) {
        assert_eq!((m.rows(), m.cols()), (4, 3));
        for col in 0..3 {
            let d = m.at(0, col) + m.at(2, col) - m.at(1, col) - m.at(3, col);
            assert!(d.abs() <= 1e-12 * scale, "column {col}: {d:e} of {scale:e}");
        }
    }
    // The gains as the tendons receive them, checked with the plants J(eta_i) of four
    // columns: the same conditions as the solver's in the law's three rates, so the same
    // margin to rounding.
    let written = arm::tendon_gains(&spec, &design);
    let t = arm::check_in_tendons(&spec, &design.x, &written);
    assert!(t.certified, "{t:?}");
    assert!(
        (t.margin - c.margin).abs() <= 1e-9 * c.margin.abs().max(1.0),
        "{} against {}",
        t.margin,
        c.margin
    );
    // Ten times the gains break the tendon limits: the check can fail.
    let loud = written
        .clone()
        .map(|ms| ms.iter().map(|m| m.add_scaled(9.0, m)).collect());
    assert!(!arm::check_in_tendons(&spec, &design.x, &loud).certified);
    let (end, inconsistency) = closed_loop(&spec, &design, &[0.003, -0.003, 0.002], 40.0);
    let start = (0.003f64 * 0.003 * 2.0 + 0.002 * 0.002).sqrt();
    eprintln!(
        "four tendons: |e| {start:.3e} m -> {end:.3e} m in 40 s, |u1 + u3 - u2 - u4| <= {inconsistency:.1e} of max |u|"
    );
    assert!(end < 0.05 * start, "|e| {start:e} -> {end:e}");
    assert!(inconsistency <= 1e-12, "{inconsistency:e}");
}

/// A two-section arm (four rules, the second section's tendons through the first), with a
/// sample rate, a decay rate, tendon limits and the robust grid of the product of the
/// sections' boxes with two model-error vertices: certified, and its loop converges on the
/// arm's own kinematics from an error in both section ends. (Its premises are at y = -0.02
/// and 0.02 in each section's frame: at -0.05 and 0.05 the bending directions of the rules
/// are so far apart that the pairwise relaxation has no solution, even without any added
/// condition.)
#[test]
fn a_two_section_design_is_certified_and_converges() {
    let source = example("two_section.toml")
        .replace(
            "fuzzy = { x = { values = [0.015, 0.06] }, y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] } }",
            "fuzzy = { x = { values = [0.0375] }, y = { values = [-0.02, 0.02] }, z = { values = [0.075] } }",
        )
        .replace(
            "max_tendon_speed = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]",
            "max_tendon_speed = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]\ncertify_grid = 2\nrobust = \"grid\"\nmodel_error_vertices = [\n  [[0.02, 0, 0, 0, 0, 0], [0, 0.02, 0, 0, 0, 0], [0, 0, 0.02, 0, 0, 0], [0, 0, 0, 0.02, 0, 0], [0, 0, 0, 0, 0.02, 0], [0, 0, 0, 0, 0, 0.02]],\n  [[-0.02, 0, 0, 0, 0, 0], [0, -0.02, 0, 0, 0, 0], [0, 0, -0.02, 0, 0, 0], [0, 0, 0, -0.02, 0, 0], [0, 0, 0, 0, -0.02, 0], [0, 0, 0, 0, 0, -0.02]],\n]",
        );
    let spec = arm_spec("two_section_small.toml", &source);
    assert_eq!(spec.model.len(), 4);
    let problem = arm::problem_of(&spec);
    assert_eq!((problem.task(), problem.tendons()), (6, 6));
    assert!(
        problem.tendon_map.is_none(),
        "six tendons for six coordinates: u = v"
    );
    // 2^6 grid points, each at both vertices.
    assert_eq!(problem.robust.len(), 64 * 2);
    counted_is_built(&spec);
    let design = arm::solve(&spec, &SolveSettings::default()).expect("certified");
    let c = &design.certificate;
    assert!(c.certified && c.margin >= 0.0, "{c:?}");
    assert_eq!((design.x.rows(), design.f[0].rows()), (6, 6));
    let bound = c.tendon_bound.as_ref().expect("an envelope");
    assert!(bound.iter().all(|b| *b <= 0.3 * (1.0 + 1e-9)), "{bound:?}");
    // The grid report of the gains in tendon space: at the imposed points everything holds
    // (checked there already); on the 3^6 grid between them it is a sample, reported as
    // found; ten times the gains fail at the imposed points.
    let gains = arm::tendon_gains(&spec, &design);
    let imposed = arm::grid_report(&spec, &design.x, &gains, 2);
    assert_eq!((imposed.points, imposed.holds), (64, 64), "{imposed:?}");
    assert_eq!(imposed.worst_point.len(), 6);
    assert_eq!(
        imposed.conditions.len(),
        2,
        "Theorem 1 and the 40 Hz condition"
    );
    let finer = arm::grid_report(&spec, &design.x, &gains, 3);
    assert_eq!(finer.points, 729);
    assert!(
        finer.holds <= finer.points && finer.worst_margin.is_finite(),
        "{finer:?}"
    );
    let loud = gains
        .clone()
        .map(|ms| ms.iter().map(|m| m.add_scaled(9.0, m)).collect());
    assert!(arm::grid_report(&spec, &design.x, &loud, 2).holds < 64);
    let e0 = [0.002, -0.002, 0.001, -0.002, 0.002, 0.001];
    let start = e0.iter().map(|v| v * v).sum::<f64>().sqrt();
    let (end, _) = closed_loop(&spec, &design, &e0, 40.0);
    eprintln!("two sections: |e| {start:.3e} m -> {end:.3e} m in 40 s");
    assert!(end < 0.05 * start, "|e| {start:e} -> {end:e}");
}

/// `paper_line`'s arm written as one `[[section]]` (three tendons, `R = I`) gives the gains
/// `[manipulator]` gives: the same problem up to the rounding of two constructions of `J`.
#[test]
fn one_section_as_an_arm_gives_the_manipulators_gains() {
    let a = arm::solve(
        &arm_spec("arm.toml", PAPER_LINE_SECTION),
        &SolveSettings::default(),
    )
    .unwrap();
    let s = Spec::load(&spec("paper_line.toml")).unwrap();
    let p = synth::synthesis::synthesize(
        &synth::synthesis::problem_of(&s),
        &s.model.local.iter().map(|m| m.point).collect::<Vec<_>>(),
        &SolveSettings::default(),
    )
    .unwrap();
    assert!(a.certificate.certified && p.certificate.certified);
    assert_eq!(a.f.len(), p.f.len());
    let scale = a.f.iter().map(Dense::max_abs).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (fa, fp) in a.f.iter().zip(&p.f) {
        for (r, row) in fp.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                worst = worst.max((fa.at(r, c) - v).abs() / scale);
            }
        }
    }
    eprintln!("one section as an arm: gains differ by {worst:.1e} of the largest");
    assert!(worst <= 1e-6, "gains differ by {worst:e} of the largest");
}

/// `synth solve` of an arm writes its gains file in tendon space (F_j of four rows for
/// four tendons), whose numbers, read back from the file, pass the check in tendon space
/// again and make consistent commands; a second solve writes the same bytes.
#[test]
fn synth_solve_writes_the_arms_gains_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_spec(&dir, "catheter4.toml", &example("catheter4.toml"));
    let out = dir.path().join("out");
    let args = [
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let run = synth(&args);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("certified (1 section, 3 task variables, 4 tendons, 6 rules)"),
        "{}",
        run.stdout
    );
    let file_path = out.join("catheter4.gains.toml");
    let text = std::fs::read_to_string(&file_path).unwrap();
    let file: ArmGainsFile = toml::from_str(&text).unwrap();
    assert_eq!((file.arm.tendons, file.rule.len()), (4, 6));
    assert_eq!(file.certificate.status, "certified");
    let spec = arm_spec("catheter4.toml", &example("catheter4.toml"));
    let gains = file.gains();
    let again = arm::check_in_tendons(&spec, &file.certificate.x, &gains);
    assert!(again.certified, "{again:?}");
    assert_eq!(again.margin, file.certificate.margin);
    assert_eq!(again.tendon_bound, file.certificate.tendon_bound);
    for rule in &file.rule {
        assert_eq!((rule.f.rows(), rule.f.cols()), (4, 3));
        for c in 0..3 {
            let d = rule.f.at(0, c) + rule.f.at(2, c) - rule.f.at(1, c) - rule.f.at(3, c);
            assert!(d.abs() <= 1e-12 * rule.f.max_abs(), "{d:e}");
        }
    }
    let run = synth(&args);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert_eq!(std::fs::read_to_string(&file_path).unwrap(), text);
    let run = synth(&[&args[..], &["--json"]].concat());
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["status"], "certified");
    assert_eq!(v["tendons"], 4);
    assert_eq!(v["tendon_bound"].as_array().unwrap().len(), 4);
}

/// A two-section arm whose premises are too far apart for the pairwise relaxation: exit 4
/// (infeasible) with the levels it was solved with, and no file.
#[test]
fn an_infeasible_arm_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let source = example("two_section.toml").replace(
        "fuzzy = { x = { values = [0.015, 0.06] }, y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] } }",
        "fuzzy = { x = { values = [0.0375] }, y = { values = [-0.05, 0.05] }, z = { values = [0.075] } }",
    );
    let path = temp_spec(&dir, "wide.toml", &source);
    let out = dir.path().join("out");
    let run = synth(&[
        "solve",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(run.code, exit::INFEASIBLE, "{}", run.stderr);
    assert!(run.stderr.contains("sigma1 = 1"), "{}", run.stderr);
    assert!(!out.exists());
}

/// Integral action for an arm: the state `[e; z]` of `2 t` entries, `K_j` of one row per
/// tendon in the file, every gain's columns consistent, and the check in tendon space
/// certifying the augmented loop.
#[test]
fn integral_action_for_four_tendons() {
    let source =
        example("catheter4.toml").replace("decay_rate = 0.1", "decay_rate = 0.1\nintegral = true");
    let spec = arm_spec("catheter4_pi.toml", &source);
    let design = arm::solve(&spec, &SolveSettings::default()).expect("certified");
    assert_eq!((design.x.rows(), design.k.len()), (6, 6));
    let gains = arm::tendon_gains(&spec, &design);
    let c = arm::check_in_tendons(&spec, &design.x, &gains);
    assert!(c.certified, "{c:?}");
    for m in gains.iter().flatten() {
        assert_eq!((m.rows(), m.cols()), (4, 3));
        for col in 0..3 {
            let d = m.at(0, col) + m.at(2, col) - m.at(1, col) - m.at(3, col);
            assert!(d.abs() <= 1e-12 * m.max_abs().max(1e-300), "{d:e}");
        }
    }
    // Without the integrator's gains the check refuses the shape.
    let [f, _, g] = gains;
    assert!(!arm::check_in_tendons(&spec, &design.x, &[f, Vec::new(), g]).certified);
}
