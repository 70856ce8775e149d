//! The fidelity table of eq. (27) for the paper's spec, checked against an independent
//! brute-force computation written here straight from the paper's formulas: `h^-1` and
//! `g^-1` of docs/conventions.md, `Jh` of eq. (9) (with the corrected row 3), `Jg` of eq. (10),
//! and the memberships of eqs. (20)-(25).

use arcsynth_tests::{spec, synth};
use serde_json::Value;

const D: f64 = 0.005;

fn jacobian_paper(eta: [f64; 3]) -> [[f64; 3]; 3] {
    let [x, y, z] = eta;
    // h^-1
    let phi = y.atan2(x);
    let r = x.hypot(y);
    let k = 2.0 * r / (r * r + z * z);
    let theta = (z * k).atan2(1.0 - r * k);
    let l = theta / k;
    // g^-1
    let psi = [90f64, 210.0, 330.0].map(f64::to_radians);
    let [t1, t2, t3] = psi.map(|p| l * (1.0 - k * D * (p - phi).cos()));
    // eq. (9)
    let kl = k * l;
    let (sp, cp) = phi.sin_cos();
    let a = (kl * kl.sin() + kl.cos() - 1.0) / (k * k);
    let jh = [
        [cp * a, -sp * (1.0 - kl.cos()) / k, cp * kl.sin()],
        [sp * a, cp * (1.0 - kl.cos()) / k, sp * kl.sin()],
        [(kl * kl.cos() - kl.sin()) / (k * k), 0.0, kl.cos()],
    ];
    // eq. (10)
    let sum = t1 + t2 + t3;
    let sq = (t1 * t1 + t2 * t2 + t3 * t3 - t1 * t2 - t1 * t3 - t2 * t3).sqrt();
    let den = D * sum * sum * sq;
    let s3 = 3f64.sqrt();
    let jg = [
        [
            3.0 * (t1 * t2 + t1 * t3 - t2 * t2 - t3 * t3) / den,
            -3.0 * (t1 * t1 - t1 * t2 - t2 * t3 + t3 * t3) / den,
            -3.0 * (t1 * t1 - t1 * t3 - t2 * t3 + t2 * t2) / den,
        ],
        [
            s3 * (t3 - t2) / (2.0 * sq * sq),
            s3 * (t1 - t3) / (2.0 * sq * sq),
            s3 * (t2 - t1) / (2.0 * sq * sq),
        ],
        [1.0 / 3.0; 3],
    ];
    let mut j = [[0.0; 3]; 3];
    for rr in 0..3 {
        for c in 0..3 {
            j[rr][c] = (0..3).map(|m| jh[rr][m] * jg[m][c]).sum();
        }
    }
    j
}

fn weights_paper(x: f64, y: f64) -> [f64; 6] {
    let s = |v: f64| 1.0 / (1.0 + (-v).exp());
    let mu1x = 1.0 - s((x - 0.045) / 0.0045); // (20)
    let mu4x = 1.0 - mu1x; // (21)
    let low = 1.0 - s((y + 0.03) / 0.0075); // (22)
    let high = s((y - 0.03) / 0.0075); // (23), high for y > 0.03
    let mid = 1.0 - low - high; // (24)
    [
        mu1x * low,
        mu1x * mid,
        mu1x * high,
        mu4x * low,
        mu4x * mid,
        mu4x * high,
    ] // (25)
}

#[test]
fn fidelity_table_matches_brute_force() {
    let path = spec("paper_line.toml");
    let run = synth(&["check", path.to_str().unwrap(), "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).unwrap();
    let n = v["fidelity_grid"].as_u64().unwrap() as usize;
    assert_eq!(n, 41);

    let points = [
        [0.015, -0.075],
        [0.015, 0.0],
        [0.015, 0.075],
        [0.075, -0.075],
        [0.075, 0.0],
        [0.075, 0.075],
    ];
    let b: Vec<_> = points
        .iter()
        .map(|[x, y]| jacobian_paper([*x, *y, 0.075]))
        .collect();
    let axis = |lo: f64, hi: f64, i: usize| lo + (hi - lo) * i as f64 / (n - 1) as f64;
    let mut sum = [[0.0; 3]; 3];
    for i in 0..n {
        for jy in 0..n {
            for kz in 0..n {
                let eta = [
                    axis(0.015, 0.075, i),
                    axis(-0.075, 0.075, jy),
                    axis(0.015, 0.15, kz),
                ];
                let j = jacobian_paper(eta);
                let w = weights_paper(eta[0], eta[1]);
                for r in 0..3 {
                    for c in 0..3 {
                        let bt: f64 = (0..6).map(|q| w[q] * b[q][r][c]).sum();
                        sum[r][c] += (j[r][c] - bt).abs();
                    }
                }
            }
        }
    }
    let count = (n * n * n) as f64;
    let reported = &v["fidelity_mae"];
    println!("fidelity beta_mn (arcsynth | brute force):");
    for r in 0..3 {
        for c in 0..3 {
            let want = sum[r][c] / count;
            let got = reported[r][c].as_f64().unwrap();
            println!("  beta_{}{} = {got:.6} | {want:.6}", r + 1, c + 1);
            assert!(
                (got - want).abs() < 1e-9 * want.max(1.0),
                "beta_{}{}: {got} vs {want}",
                r + 1,
                c + 1
            );
        }
    }
}
