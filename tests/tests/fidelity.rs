//! The fidelity table of eq. (27) for the paper's spec, checked against an independent
//! brute-force computation written here: `J(eta)` by finite differences of the forward
//! kinematics `h(g(u))` (not the closed forms of eqs. (9) and (10) that arcsynth uses),
//! at `u = g^-1(h^-1(eta))` (docs/conventions.md), and the memberships of eqs. (20)-(25).

use arcsynth_tests::{spec, synth};
use serde_json::Value;

const D: f64 = 0.005;

/// The tip position from the tendon lengths, `h(g(u))`: eq. (4) after the forward map
/// `g` of Webster and Jones (docs/conventions.md), written out here.
fn tip(u: [f64; 3]) -> [f64; 3] {
    let [t1, t2, t3] = u;
    let l = (t1 + t2 + t3) / 3.0;
    let phi = (3f64.sqrt() * (t2 + t3 - 2.0 * t1)).atan2(3.0 * (t2 - t3));
    let k = 2.0 * (t1 * t1 + t2 * t2 + t3 * t3 - t1 * t2 - t1 * t3 - t2 * t3).sqrt()
        / (D * (t1 + t2 + t3));
    let (s, c) = (k * l).sin_cos();
    [phi.cos() * (1.0 - c) / k, phi.sin() * (1.0 - c) / k, s / k]
}

/// `J(eta)`, the derivative of the tip position by the tendon lengths at
/// `u = g^-1(h^-1(eta))`, by central differences with one Richardson step (error of
/// order `delta^4`), independently of the closed forms of eqs. (9) and (10) that arcsynth
/// implements.
fn jacobian_paper(eta: [f64; 3]) -> [[f64; 3]; 3] {
    let [x, y, z] = eta;
    // h^-1
    let phi = y.atan2(x);
    let r = x.hypot(y);
    let k = 2.0 * r / (r * r + z * z);
    let l = (z * k).atan2(1.0 - r * k) / k;
    // g^-1
    let u = [90f64, 210.0, 330.0].map(|p| l * (1.0 - k * D * (p.to_radians() - phi).cos()));
    let central = |c: usize, h: f64| -> [f64; 3] {
        let (mut up, mut down) = (u, u);
        up[c] += h;
        down[c] -= h;
        let (a, b) = (tip(up), tip(down));
        [0, 1, 2].map(|r| (a[r] - b[r]) / (2.0 * h))
    };
    let delta = 1e-4 * l;
    // Column c is the derivative by tendon c.
    let columns = [0, 1, 2].map(|c| {
        let (coarse, fine) = (central(c, delta), central(c, 0.5 * delta));
        [0, 1, 2].map(|r| (4.0 * fine[r] - coarse[r]) / 3.0)
    });
    [0, 1, 2].map(|r| columns.map(|col| col[r]))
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
