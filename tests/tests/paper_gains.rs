//! `synth certify` on the paper's printed straight-line gains, as printed and with the F6
//! sign typo corrected (CONVENTIONS.md erratum 3). This records what arcsynth finds.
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
    let (code, v) = certify("specs/gains/paper_printed_line.toml");
    assert_eq!(code, exit::NOT_CERTIFIED);
    assert_eq!(v["status"], "not-certified");
    assert_eq!(unstable_loops(&v), [3, 6], "{v}");
    let t = v["best_t"].as_f64().unwrap();
    assert!(t < -1.9 && t > -2.2, "best margin t = {t}");
}

#[test]
fn f6_corrected_gains_fix_loop_6_but_are_not_certified() {
    let (code, v) = certify("specs/gains/paper_printed_line_f6_fixed.toml");
    assert_eq!(code, exit::NOT_CERTIFIED);
    assert_eq!(unstable_loops(&v), [3], "{v}");
    let a6 = v["local_loop_abscissa"][5].as_f64().unwrap();
    assert!(a6 < 0.0 && a6 > -0.2, "B6 F6 abscissa {a6}");
}

#[test]
fn with_the_printed_local_models_every_corrected_loop_is_stable_yet_uncertified() {
    use synth::lmi::{Problem, SolveSettings};
    const PRINTED_B: [[[f64; 3]; 3]; 6] = [
        [
            [-0.50, 5.77, -5.15],
            [-3.91, 2.11, 1.17],
            [-6.15, 2.29, 4.49],
        ],
        [
            [0.06, 4.34, -4.21],
            [-5.07, 2.53, 2.53],
            [0.32, -0.83, 1.48],
        ],
        [
            [-0.50, -5.15, 5.77],
            [3.91, -1.17, -2.11],
            [-6.15, 4.49, 2.29],
        ],
        [
            [-2.24, 5.70, -2.96],
            [-5.16, 4.42, 0.26],
            [-6.04, -2.11, 8.64],
        ],
        [
            [0.21, 3.36, -2.93],
            [-6.37, 3.18, 3.18],
            [0.21, -5.30, 5.73],
        ],
        [
            [2.57, 3.29, -5.37],
            [-4.84, 0.58, 4.74],
            [6.37, -8.31, 2.43],
        ],
    ];
    let s = synth::spec::Spec::load(&spec("paper_line.toml")).unwrap();
    let gains = synth::gains::GainsFile::load_for(
        &root().join("specs/gains/paper_printed_line_f6_fixed.toml"),
        &s,
    )
    .unwrap();
    let mut prob = Problem::from_spec(&s);
    prob.b = PRINTED_B.to_vec();
    let f = gains.f();
    for (j, (b, fj)) in prob.b.iter().zip(&f).enumerate() {
        let a = synth::mat3::spectral_abscissa(&synth::mat3::mul(b, fj));
        assert!(a < 0.0, "printed B{} F{} abscissa {a}", j + 1, j + 1);
    }
    let r =
        synth::synthesis::certify(&prob, &f, &gains.g(), 1e3, &SolveSettings::default()).unwrap();
    assert!(!r.certificate.certified);
    assert!(r.t < -1.9, "best margin t = {}", r.t);
}

#[test]
fn arcsynths_own_design_certifies() {
    let (code, v) = certify("generated/gains/paper_line.toml");
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["status"], "certified");
    assert!(v["best_t"].as_f64().unwrap() >= 1e-3);
    assert!(unstable_loops(&v).is_empty());
}
