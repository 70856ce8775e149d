//! Property tests of the kinematics and memberships over the paper's workspace.

use proptest::prelude::*;
use synth::kinematics::{Manipulator, h, h_inv, jh};
use synth::mat3::{self, Vec3};
use synth::spec::Spec;

fn paper() -> Manipulator {
    Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap()
}

/// Points of the paper's workspace, eq. (18).
fn workspace_point() -> impl Strategy<Value = Vec3> {
    (0.015..=0.075f64, -0.075..=0.075f64, 0.015..=0.15f64).prop_map(|(x, y, z)| [x, y, z])
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn h_of_h_inv_is_identity(eta in workspace_point()) {
        let q = h_inv(&eta).unwrap();
        let back = h(&q);
        prop_assert!(rel_err(&back, &eta) < 1e-12, "{eta:?} -> {q:?} -> {back:?}");
    }

    #[test]
    fn g_of_g_inv_is_identity(eta in workspace_point()) {
        let m = paper();
        let q = h_inv(&eta).unwrap();
        let u = m.g_inv(&q);
        let back = m.g(&u);
        prop_assert!((back.k - q.k).abs() <= 1e-12 * q.k, "k: {} vs {}", back.k, q.k);
        prop_assert!((back.l - q.l).abs() <= 1e-12 * q.l, "l: {} vs {}", back.l, q.l);
        prop_assert!(angle_diff(back.phi, q.phi) <= 1e-12 * std::f64::consts::PI, "phi: {} vs {}", back.phi, q.phi);
        // and the tendon lengths round-trip too
        prop_assert!(rel_err(&m.g_inv(&back), &u) < 1e-12);
    }

    #[test]
    fn jacobian_matches_central_differences(eta in workspace_point()) {
        let m = paper();
        let u = m.tendon_lengths(&eta).unwrap();
        let j = m.jacobian(&eta).unwrap();
        prop_assert!(rel_err(&j.concat(), &m.jacobian_u(&u).concat()) < 1e-14);
        let step = 1e-6 * u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut fd = [[0.0; 3]; 3];
        for c in 0..3 {
            let (mut up, mut dn) = (u, u);
            up[c] += step;
            dn[c] -= step;
            let (fu, fdn) = (m.forward(&up), m.forward(&dn));
            for r in 0..3 {
                fd[r][c] = (fu[r] - fdn[r]) / (2.0 * step);
            }
        }
        prop_assert!(rel_err(&fd.concat(), &j.concat()) < 1e-6, "J = {j:?}, FD = {fd:?}");
    }

    #[test]
    fn jacobian_is_jh_times_jg(eta in workspace_point()) {
        let m = paper();
        let u = m.tendon_lengths(&eta).unwrap();
        let product = mat3::mul(&jh(&m.g(&u)), &m.jg(&u));
        prop_assert!(rel_err(&product.concat(), &m.jacobian_u(&u).concat()) < 1e-10);
    }

}

#[test]
fn memberships_are_a_partition_of_unity() {
    let specs: Vec<Spec> = arcsynth_tests::shipped_specs()
        .iter()
        .map(|f| Spec::load(f).unwrap())
        .collect();
    proptest!(ProptestConfig::with_cases(1000), |(eta in workspace_point())| {
        for spec in &specs {
            let w = spec.model.rules.weights(&eta);
            prop_assert!(w.iter().all(|v| (0.0..=1.0).contains(v)), "{}: {w:?}", spec.name);
            prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{}: {w:?}", spec.name);
        }
    });
}

#[test]
fn straight_arm_round_trips_without_nan() {
    let m = paper();
    for z in [0.015, 0.075, 0.15] {
        let eta = [0.0, 0.0, z];
        let u = m.tendon_lengths(&eta).unwrap();
        assert!(u.iter().all(|t| (t - z).abs() < 1e-15));
        assert!(rel_err(&m.forward(&u), &eta) < 1e-15);
        assert!(mat3::is_finite(&m.jacobian_u(&u)));
    }
}
