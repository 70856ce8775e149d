//! `synth check specs/paper_line.toml --json` reproduces the paper's local models, eq. (19).

use arcsynth_tests::PRINTED_B;
use arcsynth_tests::{spec, synth};
use serde_json::Value;

fn local_models() -> Vec<(Vec<f64>, [[f64; 3]; 3])> {
    let path = spec("paper_line.toml");
    let run = synth(&["check", path.to_str().unwrap(), "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).expect("JSON report");
    v["local_models"]
        .as_array()
        .expect("local_models")
        .iter()
        .map(|m| {
            let point = m["point"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let b = m["B"].as_array().unwrap();
            let b = [0, 1, 2].map(|r| [0, 1, 2].map(|c| b[r][c].as_f64().unwrap()));
            (point, b)
        })
        .collect()
}

fn max_dev(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    (0..9)
        .map(|k| (a[k / 3][k % 3] - b[k / 3][k % 3]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn b1_b2_b4_b5_b6_match_the_printed_matrices() {
    let models = local_models();
    assert_eq!(models.len(), 6);
    let points = [
        [0.015, -0.075, 0.075],
        [0.015, 0.0, 0.075],
        [0.015, 0.075, 0.075],
        [0.075, -0.075, 0.075],
        [0.075, 0.0, 0.075],
        [0.075, 0.075, 0.075],
    ];
    for (i, (p, b)) in models.iter().enumerate() {
        assert_eq!(
            p.as_slice(),
            points[i].as_slice(),
            "operating point of rule {}",
            i + 1
        );
        if i != 2 {
            let d = max_dev(b, &PRINTED_B[i]);
            assert!(d <= 0.005, "B{} deviates from eq. (19) by {d}", i + 1);
        }
    }
}

#[test]
fn b3_differs_from_the_printed_one_as_conventions_explain() {
    let models = local_models();
    let b3 = models[2].1;
    // The printed B3 is not J(eta3) ...
    assert!(
        max_dev(&b3, &PRINTED_B[2]) > 1.0,
        "printed B3 should not be J(eta3)"
    );
    // ... it is B1 mirrored: row 2 negated, columns 2 and 3 swapped (docs/conventions.md erratum 1).
    let b1 = PRINTED_B[0];
    let mirrored = [0, 1, 2].map(|r| {
        let sign = if r == 1 { -1.0 } else { 1.0 };
        [sign * b1[r][0], sign * b1[r][2], sign * b1[r][1]]
    });
    assert!(max_dev(&mirrored, &PRINTED_B[2]) < 1e-12);
    // Mirroring y -> -y maps the tendon angles (90, 210, 330) to (270, 150, 30): not a
    // permutation of the tendons, so J(eta3) is not that mirror image of J(eta1).
    assert!(max_dev(&b3, &mirrored) > 1.0);
}
