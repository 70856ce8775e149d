//! Property tests of the conditions issue 6 adds to Theorem 1 (decay rate, norm-bound model
//! error, tendon-speed limit on the Lyapunov ellipsoid, min-gain and max-decay objectives),
//! checked here without the S-procedure or the solver: random model errors of the stated
//! norm, random errors on the ellipsoid's boundary, eigenvalues of the local loops.

use faer::{Mat, Side};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use synth::dense::Dense;
use synth::kinematics::Manipulator;
use synth::lmi::{Envelope, Objective, Problem, SolveSettings};
use synth::mat3::{self, Mat3, Vec3};
use synth::synthesis::{Design, SynthesisError, synthesize};
use synth::verify;

const B_R: [f64; 3] = [-0.0005, -0.002, 0.00175];

fn problem(b: &[Mat3]) -> Problem {
    Problem {
        b: b.iter().map(Dense::from_mat3).collect(),
        b_r: Dense::from_rows(&B_R.map(|v| vec![v])),
        sigma1: 0.1,
        sigma2: 0.1,
        ..Problem::default()
    }
}

fn point() -> impl Strategy<Value = Vec3> {
    (0.015..=0.075f64, -0.075..=0.075f64, 0.03..=0.15f64).prop_map(|(x, y, z)| [x, y, z])
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

/// `lambda_max(s) <= -shift` within a relative tolerance, by Cholesky of `-s - shift I`.
fn negative_definite(s: &[f64], d: usize, shift: f64) -> bool {
    let scale = s.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    Mat::from_fn(d, d, |r, c| {
        -s[r * d + c] - if r == c { shift - 1e-8 * scale } else { 0.0 }
    })
    .llt(Side::Lower)
    .is_ok()
}

/// A random 3 x 3 matrix of spectral norm exactly `delta`.
fn with_norm(entries: &[f64], delta: f64) -> Mat3 {
    let m = [0, 1, 2].map(|r| [0, 1, 2].map(|c| entries[3 * r + c]));
    let n = mat3::singular_values(&m)[0];
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[r][c] * delta / n))
}

/// Every pair condition with `B_i + dJ` for many `dJ` of norm `delta`, and each local loop
/// `(B_j + dJ) F_j` decaying at least at `alpha` (its spectral abscissa).
fn holds_for_sampled_model_errors(p: &Problem, d: &Design, delta: f64, draws: &[f64]) -> bool {
    for k in 0..draws.len() / 9 {
        let dj = with_norm(&draws[9 * k..9 * k + 9], delta);
        let perturbed = Problem {
            b: p.b
                .iter()
                .map(|b| Dense::from_mat3(&mat3::add_scaled(&b.block3(0, 0), 1.0, &dj)))
                .collect(),
            model_error_bound: None,
            ..p.clone()
        };
        for j in 0..p.rules() {
            for i in 0..=j {
                let (s, n) = verify::xi_pair(&perturbed, &d.gains(), i, j);
                if !negative_definite(&s, n, p.eps2) {
                    return false;
                }
            }
            let a = mat3::spectral_abscissa(&mat3::mul(&perturbed.b[j].block3(0, 0), &d.f[j]));
            if a > -p.decay * (1.0 - 1e-6) {
                return false;
            }
        }
    }
    true
}

/// Random fuzzy models with a random decay rate and norm bound: every design that
/// certifies keeps every pair condition for 40 random model errors of exactly that norm,
/// and every local loop decays at the stated rate with them.
#[test]
fn designs_with_a_decay_rate_and_a_norm_bound_hold_for_random_model_errors() {
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let certified = std::cell::Cell::new(0usize);
    let strategy = (
        prop::collection::vec(point(), 2..=5),
        0.0f64..0.5,
        0.0f64..0.12,
        prop::collection::vec(-1.0f64..1.0, 9 * 40),
    );
    runner(16)
        .run(&strategy, |(points, alpha, delta, draws)| {
            let b: Vec<Mat3> = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
            let p = Problem {
                decay: alpha,
                model_error_bound: Some(delta),
                ..problem(&b)
            };
            match synthesize(&p, &points, &SolveSettings::default()) {
                Ok(d) => {
                    prop_assert!(d.certificate.certified);
                    prop_assert!(
                        holds_for_sampled_model_errors(&p, &d, delta, &draws),
                        "alpha {alpha}, delta {delta}"
                    );
                    certified.set(certified.get() + 1);
                }
                Err(SynthesisError::Infeasible { .. }) => {}
                Err(e) => prop_assert!(false, "unexpected outcome: {e}"),
            }
            Ok(())
        })
        .unwrap();
    assert!(
        certified.get() >= 10,
        "only {} of 16 certified",
        certified.get()
    );
}

/// Random models with a random tendon-speed limit and initial-error size: in every design
/// that certifies, the feedback of every rule keeps each tendon within its limit for
/// random errors on the boundary of the ellipsoid `E = {e' X^-1 e <= s}`, which holds the
/// ball of initial errors (checked at random points of its sphere).
#[test]
fn designs_with_a_tendon_limit_keep_it_on_the_ellipsoid() {
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let certified = std::cell::Cell::new(0usize);
    let strategy = (
        prop::collection::vec(point(), 2..=5),
        0.05f64..0.5,
        0.002f64..0.01,
        0.05f64..1.0,
        prop::collection::vec(-1.0f64..1.0, 3 * 60),
    );
    runner(16)
        .run(&strategy, |(points, alpha, r0, mu, draws)| {
            let b: Vec<Mat3> = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
            let env = Envelope {
                initial_error: r0,
                reference_input: 1.0,
                reference_reach: 0.2,
            };
            let s = env.level();
            let p = Problem {
                decay: alpha,
                envelope: Some(env),
                max_tendon_speed: Some(vec![mu, mu, 0.5 * mu]),
                ..problem(&b)
            };
            match synthesize(&p, &points, &SolveSettings::default()) {
                Ok(d) => {
                    let xm = Mat::from_fn(3, 3, |r, c| d.x.at(r, c));
                    let l = xm.llt(Side::Lower).unwrap();
                    let lf = l.L();
                    for k in 0..draws.len() / 3 {
                        let v = &draws[3 * k..3 * k + 3];
                        let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
                        // e = sqrt(s) L v / |v| lies on the boundary of E.
                        let e: Vec3 = [0, 1, 2].map(|r| {
                            (0..=r).map(|c| lf[(r, c)] * v[c]).sum::<f64>() * s.sqrt() / n
                        });
                        for fj in &d.f {
                            let u = mat3::mul_vec(fj, &e);
                            for (uk, lim) in u.iter().zip([mu, mu, 0.5 * mu]) {
                                prop_assert!(uk.abs() <= lim * (1.0 + 1e-6), "{u:?} vs {mu}");
                            }
                        }
                        // The ball of initial errors lies inside E: e' X^-1 e <= s at |e| = r0.
                        let ball: Vec3 = [0, 1, 2].map(|c| v[c] * r0 / n);
                        let xe = mat3::solve(&d.x3().unwrap(), &ball).unwrap();
                        let q: f64 = ball.iter().zip(&xe).map(|(a, b)| a * b).sum();
                        prop_assert!(q <= s * (1.0 + 1e-6), "{q} > {s}");
                    }
                    certified.set(certified.get() + 1);
                }
                Err(SynthesisError::Infeasible { .. }) => {}
                Err(e) => prop_assert!(false, "unexpected outcome: {e}"),
            }
            Ok(())
        })
        .unwrap();
    assert!(
        certified.get() >= 8,
        "only {} of 16 certified",
        certified.get()
    );
}

fn two_rule_line() -> (Vec<Vec3>, Vec<Mat3>) {
    let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let points = vec![[0.03, -0.03, 0.09], [0.06, 0.03, 0.09]];
    let b = points.iter().map(|p| m.jacobian(p).unwrap()).collect();
    (points, b)
}

#[test]
fn a_too_tight_tendon_limit_is_infeasible_and_named() {
    let (points, b) = two_rule_line();
    let p = Problem {
        decay: 0.2,
        envelope: Some(Envelope {
            initial_error: 0.005,
            reference_input: 1.0,
            reference_reach: 0.2,
        }),
        max_tendon_speed: Some(vec![1e-4; 3]),
        ..problem(&b)
    };
    infeasible_naming(
        &p,
        &points,
        &["tendon-speed limit", "synthesis.max_tendon_speed"],
    );
}

/// `p` is infeasible, and the message names each of `needles`.
fn infeasible_naming(p: &Problem, points: &[Vec3], needles: &[&str]) {
    let e = synthesize(p, points, &SolveSettings::default()).unwrap_err();
    assert!(matches!(e, SynthesisError::Infeasible { .. }), "{e}");
    let msg = e.to_string();
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
}

/// The true J's smallest singular value over the workspace is about 0.35: no controller is
/// robust to every dJ of norm 0.6.
#[test]
fn a_too_large_norm_bound_is_infeasible_and_named() {
    let (points, b) = two_rule_line();
    let p = Problem {
        model_error_bound: Some(0.6),
        ..problem(&b)
    };
    infeasible_naming(
        &p,
        &points,
        &["||dJ||_2 <= 0.6", "synthesis.model_error_bound"],
    );
}

/// max-decay brackets the largest decay rate within its tolerance: the design at the lower
/// end certifies with it, a solve at the upper end gives no certified design, and with the
/// 40 Hz condition the rate is finite.
#[test]
fn max_decay_brackets_the_optimum() {
    let (points, b) = two_rule_line();
    let p = Problem {
        objective: Objective::MaxDecay,
        sample_period: Some(1.0 / 40.0),
        ..problem(&b)
    };
    let settings = SolveSettings::default();
    let d = synthesize(&p, &points, &settings).unwrap();
    let o = &d.optimum;
    assert_eq!(o.objective, synth::lmi::Objective::MaxDecay);
    let (lo, hi) = (o.decay_rate, o.decay_rate_upper.expect("a bracket"));
    assert!(
        lo > 1.0 && hi > lo && hi - lo <= settings.decay_rel_tol * lo,
        "{o:?}"
    );
    assert_eq!(d.certificate.decay_rate, lo);
    let again = verify::verify(
        &Problem {
            decay: lo,
            ..p.clone()
        },
        &d.x,
        &d.f,
        &d.k,
        &d.g,
    );
    assert!(again.certified, "{again:?}");
    let above = Problem {
        decay: hi,
        objective: Objective::Feasibility,
        ..p.clone()
    };
    assert!(synthesize(&above, &points, &settings).is_err());
    // Each local loop decays at least at lo.
    for (bj, fj) in p.b.iter().zip(&d.f) {
        assert!(mat3::spectral_abscissa(&mat3::mul(&bj.block3(0, 0), fj)) <= -lo * (1.0 - 1e-6));
    }
}

/// min-gain gives gains no larger than a feasibility design's under the same constraints
/// (gamma measured by the independent check), and gamma is within the solver's optimum.
#[test]
fn min_gain_is_no_larger_than_feasibility() {
    let (points, b) = two_rule_line();
    let env = Envelope {
        initial_error: 0.005,
        reference_input: 1.0,
        reference_reach: 0.2,
    };
    let base = Problem {
        decay: 0.3,
        envelope: Some(env),
        ..problem(&b)
    };
    let settings = SolveSettings::default();
    let feas = synthesize(&base, &points, &settings).unwrap();
    let min = synthesize(
        &Problem {
            objective: Objective::MinGain,
            ..base.clone()
        },
        &points,
        &settings,
    )
    .unwrap();
    let (gf, gm) = (
        feas.certificate.gain_bound.unwrap(),
        min.certificate.gain_bound.unwrap(),
    );
    assert!(gm <= gf * (1.0 + 1e-6), "min-gain {gm} vs feasibility {gf}");
    // The solver's gamma bounds the measured one, within its duality gap.
    let solver = min.optimum.solver_gamma.unwrap();
    assert!(
        gm <= solver * (1.0 + 1e-9) && solver <= gm * 1.01,
        "{solver} vs {gm}"
    );
}

/// With `A_r != 0` the feedforward `G_j eta_r` counts too: a design with a tendon limit keeps
/// `|F_j e + G_j eta_r|` within it for random errors on the boundary of `E` and `eta_r` at
/// the corners of the box `|eta_r|_inf <= R / sqrt(3)` (inside the ball of radius `R`).
#[test]
fn with_a_reference_state_the_feedforward_counts_in_the_tendon_limit() {
    let (points, b) = two_rule_line();
    let reach = 0.2;
    let env = Envelope {
        initial_error: 0.005,
        reference_input: 1.0,
        reference_reach: reach,
    };
    let s = env.level();
    let mu = 2.0;
    let p = Problem {
        a_r: Dense::from_mat3(&[[0.0, -0.1, 0.0], [0.1, 0.0, 0.0], [0.0, 0.0, -0.1]]),
        sigma1: 1.0,
        sigma2: 1.0,
        envelope: Some(env),
        max_tendon_speed: Some(vec![mu; 3]),
        ..problem(&b)
    };
    let d = synthesize(&p, &points, &SolveSettings::default()).unwrap();
    assert_eq!(d.certificate.envelope_invariant, Some(false));
    assert!(!d.reduced && d.g.iter().any(|g| mat3::max_abs(g) > 0.0));
    let xm = Mat::from_fn(3, 3, |r, c| d.x.at(r, c));
    let l = xm.llt(Side::Lower).unwrap();
    let lf = l.L();
    let c = reach / 3f64.sqrt();
    let mut worst = 0.0f64;
    for k in 0..64 {
        let v = [
            f64::from(k % 4) - 1.5,
            f64::from((k / 4) % 4) - 1.5,
            f64::from(k / 16) - 1.5,
        ];
        let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let e: Vec3 =
            [0, 1, 2].map(|r| (0..=r).map(|q| lf[(r, q)] * v[q]).sum::<f64>() * s.sqrt() / n);
        for corner in 0..8 {
            let eta_r: Vec3 = [0, 1, 2].map(|a| if corner >> a & 1 == 1 { c } else { -c });
            for (fj, gj) in d.f.iter().zip(&d.g) {
                let fe = mat3::mul_vec(fj, &e);
                let ge = mat3::mul_vec(gj, &eta_r);
                for t in 0..3 {
                    worst = worst.max((fe[t] + ge[t]).abs());
                }
            }
        }
    }
    assert!(worst <= mu * (1.0 + 1e-6), "{worst} > {mu}");
    let bound = d.certificate.tendon_bound.unwrap();
    assert!(bound.iter().all(|b| *b <= mu * (1.0 + 1e-9)), "{bound:?}");
    assert!(worst <= bound.iter().copied().fold(0.0, f64::max) * (1.0 + 1e-6));
}
