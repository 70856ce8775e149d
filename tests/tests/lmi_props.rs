//! Property tests of the synthesis: random fuzzy models that solve pass the independent
//! check (and a second, Cholesky-based one written here); constructed infeasible models
//! come back as `Infeasible` with their message.

use faer::{Mat, Side};
use proptest::prelude::*;
use synth::dense::Dense;
use synth::kinematics::Manipulator;
use synth::lmi::{Problem, SolveSettings};
use synth::mat3::{Mat3, Vec3};
use synth::synthesis::{SynthesisError, synthesize};
use synth::verify;

fn problem(b: &[Mat3], a_r: Mat3, sigma: f64) -> Problem {
    Problem {
        b: b.iter().map(Dense::from_mat3).collect(),
        a_r: Dense::from_mat3(&a_r),
        b_r: Dense::from_rows(&[vec![-0.0005], vec![-0.002], vec![0.0018]]),
        sigma1: sigma,
        sigma2: sigma,
        eps1: 1e-3,
        eps2: 1e-3,
        ..Problem::default()
    }
}

/// `-(Xi_ij + Xi_ji) - eps2 I` and `X - eps1 I` are positive semidefinite: Cholesky of each
/// shifted by a relative tolerance succeeds.
fn cholesky_check(p: &Problem, lp: &verify::Loop) -> bool {
    let pd = |m: &[f64], d: usize, shift: f64| {
        let scale = m.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        Mat::from_fn(d, d, |r, c| {
            m[r * d + c] + if r == c { shift + 1e-9 * scale } else { 0.0 }
        })
        .llt(Side::Lower)
        .is_ok()
    };
    if !pd(lp.x.as_slice(), lp.x.rows(), -p.eps1) {
        return false;
    }
    for j in 0..p.rules() {
        for i in 0..=j {
            let (s, d) = verify::xi_pair(p, lp, i, j);
            let neg: Vec<f64> = s.iter().map(|v| -v).collect();
            if !pd(&neg, d, -p.eps2) {
                return false;
            }
        }
    }
    true
}

/// The largest real part of an eigenvalue of the local loop `B F`, or with an integral gain
/// of `[[B F, B K], [I, 0]]` (built here, not by `synth`).
fn abscissa(b: &Mat3, f: &Mat3, k: Option<&Mat3>) -> f64 {
    let bf = synth::mat3::mul(b, f);
    let a = match k {
        None => Mat::from_fn(3, 3, |r, c| bf[r][c]),
        Some(k) => {
            let bk = synth::mat3::mul(b, k);
            Mat::from_fn(6, 6, |r, c| match (r < 3, c < 3) {
                (true, true) => bf[r][c],
                (true, false) => bk[r][c - 3],
                (false, true) => f64::from(u8::from(r - 3 == c)),
                (false, false) => 0.0,
            })
        }
    };
    a.eigenvalues()
        .map(|ev| ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
        .unwrap_or(f64::NAN)
}

fn point() -> impl Strategy<Value = Vec3> {
    (0.015..=0.075f64, -0.075..=0.075f64, 0.03..=0.15f64).prop_map(|(x, y, z)| [x, y, z])
}

#[test]
fn random_models_that_solve_pass_the_check() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let certified = std::cell::Cell::new(0usize);
    // A fixed seed: the count below is a property of these 48 models, not of a draw.
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 48,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategy = (
        prop::collection::vec(point(), 2..=12),
        any::<bool>(),
        any::<bool>(),
    );
    runner
        .run(&strategy, |(points, ellipse, integral)| {
            let b: Vec<Mat3> = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
            let a_r = if ellipse {
                [[0.0, -0.1, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, -0.1]]
            } else {
                [[0.0; 3]; 3]
            };
            let prob = Problem {
                integral,
                ..problem(&b, a_r, if ellipse { 1.0 } else { 0.1 })
            };
            match synthesize(&prob, &points, &SolveSettings::default()) {
                Ok(d) => {
                    // `synthesize` returns only what `verify` passed; check consequences
                    // by other means: a Cholesky factorisation of every condition, and
                    // the Lyapunov consequence that every local loop B_j F_j is Hurwitz
                    // (nonsymmetric eigenvalues, not the LMIs).
                    prop_assert!(cholesky_check(&prob, &d.gains()));
                    prop_assert_eq!(d.x.rows(), if integral { 6 } else { 3 });
                    prop_assert_eq!(d.k.len(), if integral { prob.rules() } else { 0 });
                    for (j, b) in prob.b.iter().enumerate() {
                        let a = abscissa(&b.block3(0, 0), &d.f[j], d.k.get(j));
                        prop_assert!(a < 0.0, "local loop with max Re eig {a}");
                    }
                    if !ellipse {
                        prop_assert!(
                            d.reduced && d.g.iter().flatten().flatten().all(|v| *v == 0.0)
                        );
                    }
                    certified.set(certified.get() + 1);
                }
                Err(e @ SynthesisError::Infeasible { .. }) => {
                    let m = e.to_string();
                    prop_assert!(
                        m.starts_with("infeasible") && m.contains("sigma1 = "),
                        "{m}"
                    );
                }
                Err(e @ SynthesisError::SolverTrouble { .. }) => {
                    let m = e.to_string();
                    prop_assert!(
                        m.starts_with("solver trouble") && m.contains("status"),
                        "{m}"
                    );
                }
                Err(e) => prop_assert!(false, "unexpected outcome: {e}"),
            }
            Ok(())
        })
        .unwrap();
    // The property must not hold vacuously: most random models are feasible.
    assert!(
        certified.get() >= 40,
        "only {} of 48 random models certified",
        certified.get()
    );
}

#[test]
fn a_rank_deficient_local_model_is_infeasible() {
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let points = [[0.015, 0.0, 0.075], [0.075, 0.0, 0.075]];
    let mut b: Vec<Mat3> = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
    b[1][2] = [0.0; 3]; // B_2 loses rank: z cannot be driven under rule 2
    let prob = problem(&b, [[0.0; 3]; 3], 0.1);
    let e = synthesize(&prob, &points, &SolveSettings::default()).unwrap_err();
    assert!(matches!(e, SynthesisError::Infeasible { .. }), "{e}");
    assert_eq!(e.exit_code(), synth::exit::INFEASIBLE);
    assert!(
        e.to_string()
            .contains("sigma1 = 0.1, sigma2 = 0.1, eps1 = 0.001, eps2 = 0.001"),
        "{e}"
    );
}

#[test]
fn sigma_too_small_is_infeasible_and_says_why() {
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let points = [[0.04, 0.0, 0.075]];
    let prob = problem(&[m.jacobian(&points[0]).unwrap()], [[0.0; 3]; 3], 0.01);
    let e = synthesize(&prob, &points, &SolveSettings::default()).unwrap_err();
    assert!(matches!(e, SynthesisError::Infeasible { .. }), "{e}");
    assert!(
        e.to_string().contains("2 sigma2^2 = 2e-4 < eps2 = 0.001"),
        "{e}"
    );
}

#[test]
fn an_iteration_limit_is_solver_trouble() {
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let points = [[0.015, -0.075, 0.075], [0.075, 0.075, 0.075]];
    let b: Vec<Mat3> = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
    let prob = problem(
        &b,
        [[0.0, -0.1, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, -0.1]],
        1.0,
    );
    let e = synthesize(&prob, &points, &SolveSettings::default().max_iter(1)).unwrap_err();
    assert!(matches!(e, SynthesisError::SolverTrouble { .. }), "{e}");
    assert_eq!(e.exit_code(), synth::exit::SOLVER_TROUBLE);
    assert!(
        e.to_string().contains("MaxIterations after 1 iterations"),
        "{e}"
    );
}

/// Spectral radius of a 3 x 3 matrix.
fn spectral_radius(a: &Mat3) -> f64 {
    let m = Mat::from_fn(3, 3, |i, j| a[i][j]);
    m.eigenvalues()
        .map(|ev| ev.iter().map(|z| z.norm()).fold(0.0, f64::max))
        .unwrap_or(f64::NAN)
}

/// Random fuzzy models with a random control period: every design that certifies has each
/// local Euler-discretised loop `I + T B_j F_j` Schur stable, a consequence of the
/// sampled-data LMIs (`Phi_jj >= eps2 I`) checked here by eigenvalues, not through them.
#[test]
fn sampled_designs_have_schur_stable_local_loops() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let certified = std::cell::Cell::new(0usize);
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 16,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let strategy = (prop::collection::vec(point(), 2..=6), 0.02f64..1.0);
    runner
        .run(&strategy, |(points, period)| {
            let b: Vec<Mat3> = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
            let mut prob = problem(&b, [[0.0; 3]; 3], 0.1);
            prob.sample_period = Some(period);
            if let Ok(d) = synthesize(&prob, &points, &SolveSettings::default()) {
                for (bj, fj) in b.iter().zip(&d.f) {
                    let bf = synth::mat3::mul(bj, fj);
                    let a = [0, 1, 2].map(|r| {
                        [0, 1, 2].map(|c| f64::from(u8::from(r == c)) + period * bf[r][c])
                    });
                    let rho = spectral_radius(&a);
                    prop_assert!(rho < 1.0, "T = {period}: spectral radius {rho}");
                }
                certified.set(certified.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    assert!(
        certified.get() >= 12,
        "only {} of 16 certified",
        certified.get()
    );
}
