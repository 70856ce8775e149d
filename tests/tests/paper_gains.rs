//! `synth certify` on the paper's printed straight-line gains, as printed and with the F6
//! sign typo corrected (docs/conventions.md erratum 3). This records what arcsynth finds.
//!
//! Findings: neither carries Theorem 1's certificate on the spec's fuzzy model. As
//! printed, the local loops B_3 F_3 and B_6 F_6 are unstable; correcting F6 makes B_6 F_6
//! stable, and B_3 F_3 stays unstable because the paper's B_3 is not J(eta_3) (erratum 1):
//! with the printed B_i in place of the J(eta_i), every local loop of the corrected gains
//! is stable, but the pairwise LMIs still fail (best margin about -2, set by the
//! constant 2 I of Xi_ij + Xi_ji at the smallest X). arcsynth's own design certifies.

use arcsynth_tests::{root, spec, synth};
use serde_json::Value;
use synth::exit;

fn certify(gains: &str) -> (i32, Value) {
    let s = spec("paper_line.toml");
    let g = root().join(gains);
    let run = synth(&[
        "certify",
        s.to_str().unwrap(),
        "--gains",
        g.to_str().unwrap(),
        "--json",
    ]);
    (
        run.code,
        serde_json::from_str(&run.stdout)
            .unwrap_or_else(|_| panic!("JSON: {} / {}", run.stdout, run.stderr)),
    )
}

fn unstable_loops(v: &Value) -> Vec<usize> {
    v["local_loop_abscissa"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, a)| a.as_f64().unwrap() >= 0.0)
        .map(|(j, _)| j + 1)
        .collect()
}

#[test]
fn printed_gains_are_not_certified() {
    let (code, v) = certify("specs/gains/paper_printed_line.gains.toml");
    assert_eq!(code, exit::NOT_CERTIFIED);
    assert_eq!(v["status"], "not-certified");
    assert_eq!(unstable_loops(&v), [3, 6], "{v}");
    let t = v["best_t"].as_f64().unwrap();
    assert!(t < -1.9 && t > -2.2, "best margin t = {t}");
}

#[test]
fn f6_corrected_gains_fix_loop_6_but_are_not_certified() {
    let (code, v) = certify("specs/gains/paper_printed_line_f6_fixed.gains.toml");
    assert_eq!(code, exit::NOT_CERTIFIED);
    assert_eq!(unstable_loops(&v), [3], "{v}");
    let a6 = v["local_loop_abscissa"][5].as_f64().unwrap();
    assert!(a6 < 0.0 && a6 > -0.2, "B6 F6 abscissa {a6}");
}

#[test]
fn with_the_printed_local_models_every_corrected_loop_is_stable_yet_uncertified() {
    use arcsynth_tests::PRINTED_B;
    use synth::lmi::SolveSettings;
    let s = synth::spec::Spec::load(&spec("paper_line.toml")).unwrap();
    let gains = synth::gains::GainsFile::load_for(
        &root().join("specs/gains/paper_printed_line_f6_fixed.gains.toml"),
        &s,
    )
    .unwrap();
    let mut prob = synth::synthesis::problem_of(&s);
    prob.b = PRINTED_B
        .iter()
        .map(synth::dense::Dense::from_mat3)
        .collect();
    let f = gains.f();
    for (j, (b, fj)) in prob.b.iter().zip(&f).enumerate() {
        let a = synth::mat3::spectral_abscissa(&synth::mat3::mul(&b.block3(0, 0), fj));
        assert!(a < 0.0, "printed B{} F{} abscissa {a}", j + 1, j + 1);
    }
    let r = synth::synthesis::certify(&prob, (&f, &[], &gains.g()), 1e3, &SolveSettings::default())
        .unwrap();
    assert!(!r.certificate.certified);
    assert!(r.t < -1.9, "best margin t = {}", r.t);
}

#[test]
fn arcsynths_own_design_certifies() {
    let (code, v) = certify("generated/gains/paper_line.gains.toml");
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["status"], "certified");
    assert!(v["best_t"].as_f64().unwrap() >= 1e-3);
    assert!(unstable_loops(&v).is_empty());
}
