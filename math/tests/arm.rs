//! Any arm's kinematics (`arcmath::arm`, docs/kinematics.md) against identities and an
//! independent construction: for 1 to 3 sections of 3 to 5 tendons, the tendon lengths
//! against each tendon's path as chords through spacer disks along the arcs (built here
//! with textbook trigonometry, not the module's shape functions), `J` against central
//! differences of the forward map, and the inverse round trip.

#![allow(clippy::needless_range_loop)] // matrix loops read as the math does

use arcmath::arm::{Arm, ArmError, MAX_SECTIONS, MAX_TENDONS, Section};
use arcmath::kinematics::Manipulator;
use arcmath::mat3::{self, Mat3, Vec3};
use proptest::prelude::*;

/// `n` tendons spread around the backbone, turned by `offset` degrees.
fn angles(n: usize, offset: f64) -> Vec<f64> {
    (0..n)
        .map(|k| offset + 360.0 * k as f64 / n as f64)
        .collect()
}

fn arm(tendons: &[usize]) -> Arm {
    let sections = tendons
        .iter()
        .enumerate()
        .map(|(s, &n)| Section {
            d: 0.005 - 0.001 * s as f64,
            tendon_angles_deg: angles(n, 90.0 + 17.0 * s as f64),
        })
        .collect();
    Arm::new(sections).unwrap()
}

/// A bent configuration per section: length about 0.1 m, bending angle up to 1.4 rad.
fn bends(sections: usize, seed: f64) -> Vec<Vec3> {
    (0..sections)
        .map(|s| {
            let t = seed + 1.3 * s as f64;
            let rho = 0.3 + 0.5 * (1.0 + t.sin());
            let phi = 2.1 * t + 0.4;
            [
                0.08 + 0.02 * (0.7 * t).cos(),
                rho * phi.cos(),
                rho * phi.sin(),
            ]
        })
        .collect()
}

fn rot_z(phi: f64) -> Mat3 {
    let (s, c) = phi.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

fn rot_y(theta: f64) -> Mat3 {
    let (s, c) = theta.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// The point and frame at arc length `sigma` of a section with curvature `k` in the plane
/// at angle `phi`, in the frame of its base (Webster and Jones' arc, written out).
fn arc(k: f64, phi: f64, sigma: f64) -> (Vec3, Mat3) {
    let th = k * sigma;
    let r = (1.0 - th.cos()) / k;
    let p = [r * phi.cos(), r * phi.sin(), th.sin() / k];
    let f = mat3::mul(&mat3::mul(&rot_z(phi), &rot_y(th)), &rot_z(-phi));
    (p, f)
}

/// Every tendon's length as the sum of straight chords between the holes of `disks + 1`
/// spacer disks per section (both ends included), and every section's end, both in the
/// base frame.
fn chords(arm: &Arm, m: &[Vec3], disks: usize) -> (Vec<f64>, Vec<f64>) {
    let mut lengths = Vec::new();
    let mut ends = Vec::new();
    for (s, sec) in arm.sections().iter().enumerate() {
        for psi in sec.tendon_angles_deg.iter().map(|a| a.to_radians()) {
            let hole = [sec.d * psi.cos(), sec.d * psi.sin(), 0.0];
            let (mut base, mut frame) = ([0.0; 3], mat3::IDENTITY);
            let mut total = 0.0;
            for ms in &m[..=s] {
                let (l, k, phi) = (ms[0], ms[1].hypot(ms[2]) / ms[0], ms[2].atan2(ms[1]));
                let at = |j: usize| {
                    let (p, f) = arc(k, phi, l * j as f64 / disks as f64);
                    let (p, f) = (mat3::mul_vec(&frame, &p), mat3::mul(&frame, &f));
                    let h = mat3::mul_vec(&f, &hole);
                    [0, 1, 2].map(|i| base[i] + p[i] + h[i])
                };
                let mut prev = at(0);
                for j in 1..=disks {
                    let next = at(j);
                    total += (0..3)
                        .map(|i| (next[i] - prev[i]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    prev = next;
                }
                let (p, f) = arc(k, phi, l);
                let p = mat3::mul_vec(&frame, &p);
                base = [0, 1, 2].map(|i| base[i] + p[i]);
                frame = mat3::mul(&frame, &f);
            }
            lengths.push(total);
            if ends.len() < 3 * (s + 1) {
                ends.extend_from_slice(&base);
            }
        }
    }
    (lengths, ends)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn chords_through_spacer_disks_converge_to_the_closed_form() {
    for sections in 1..=3 {
        for n in 3..=5 {
            let a = arm(&vec![n; sections]);
            let m = bends(sections, 0.3 * n as f64);
            let exact = a.tendon_lengths_of(&m);
            let errors: Vec<f64> = [2_500, 5_000, 10_000]
                .iter()
                .map(|&disks| max_diff(&chords(&a, &m, disks).0, &exact))
                .collect();
            let (_, ends) = chords(&a, &m, 1);
            let end_error = max_diff(&ends, &a.forward(&m));
            println!(
                "S = {sections}, n = {n}: chord error {:.2e} / {:.2e} / {:.2e} m at 2,500 / 5,000 / 10,000 disks (ratios {:.2}, {:.2}); ends {end_error:.1e} m",
                errors[0],
                errors[1],
                errors[2],
                errors[0] / errors[1],
                errors[1] / errors[2]
            );
            assert!(errors[2] < 1e-9, "{errors:?}");
            // Second order: halving the spacing quarters the error.
            for w in errors.windows(2) {
                assert!((3.5..4.5).contains(&(w[0] / w[1])), "{errors:?}");
            }
            assert!(end_error < 1e-12, "{end_error}");
        }
    }
}

#[test]
fn one_section_of_three_tendons_is_the_paper_section() {
    let a = Arm::new(vec![Section {
        d: 0.005,
        tendon_angles_deg: vec![90.0, 210.0, 330.0],
    }])
    .unwrap();
    let old = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    for eta in [
        [0.03, -0.06, 0.135],
        [0.06, 0.06, 0.03],
        [0.015, 0.0, 0.1],
        [0.0, 0.0, 0.1],
    ] {
        let j = a.jacobian(&eta).unwrap();
        let jo = old.jacobian(&eta).unwrap();
        let scale = mat3::max_abs(&jo);
        for r in 0..3 {
            for c in 0..3 {
                assert!((j.at(r, c) - jo[r][c]).abs() <= 1e-12 * scale, "{eta:?}");
            }
        }
        let (l, lo) = (
            a.tendon_lengths(&eta).unwrap(),
            old.tendon_lengths(&eta).unwrap(),
        );
        assert!(max_diff(&l, &lo) < 1e-15, "{eta:?}");
    }
}

#[test]
fn four_tendons_at_90_degrees_command_in_the_range() {
    let a = Arm::new(vec![Section {
        d: 0.005,
        tendon_angles_deg: vec![0.0, 90.0, 180.0, 270.0],
    }])
    .unwrap();
    assert_eq!((a.tendons(), a.state_dim()), (4, 3));
    // Every configuration's lengths satisfy l1 + l3 = l2 + l4 (both are 2 l).
    let l = a.tendon_lengths_of(&bends(1, 0.7));
    assert!((l[0] + l[2] - l[1] - l[3]).abs() < 1e-15);
    // A command outside the range is projected onto it; one inside is kept.
    let u = a.project(&[0.01, -0.02, 0.005, 0.03]);
    assert!((u[0] + u[2] - u[1] - u[3]).abs() < 1e-17, "{u:?}");
    assert!(max_diff(&a.project(&u), &u) < 1e-17);
    // The consistent basis: each of its three columns satisfies the same relation.
    let r = a.consistent_basis();
    for c in 0..3 {
        let col = |k: usize| r.at(k, c);
        assert!(
            (col(0) + col(2) - col(1) - col(3)).abs() < 1e-15,
            "column {c}"
        );
    }
    // J C = d eta / d m: lengths' rates in the range map to the modal rates exactly.
    let m = bends(1, 0.7);
    let eta = a.forward(&m);
    let j = a.jacobian(&eta).unwrap().mul(a.routing());
    let jm = a.jacobian_of_bend(&m);
    for r in 0..3 {
        for c in 0..3 {
            assert!((j.at(r, c) - jm.at(r, c)).abs() < 1e-12 * jm.max_abs());
        }
    }
}

#[test]
fn bad_arms_are_refused() {
    let sec = |d: f64, a: Vec<f64>| Section {
        d,
        tendon_angles_deg: a,
    };
    assert_eq!(Arm::new(vec![]).unwrap_err(), ArmError::Sections(0));
    let four = vec![sec(0.005, angles(3, 0.0)); MAX_SECTIONS + 1];
    assert_eq!(Arm::new(four).unwrap_err(), ArmError::Sections(4));
    let e = Arm::new(vec![
        sec(0.005, angles(3, 0.0)),
        sec(0.004, vec![0.0, 90.0]),
    ])
    .unwrap_err();
    assert_eq!(
        e,
        ArmError::Tendons {
            section: 1,
            count: 2
        }
    );
    assert_eq!(e.to_string(), "section 2: expected 3 to 8 tendons, found 2");
    let many = Arm::new(vec![sec(0.005, angles(MAX_TENDONS + 1, 0.0))]).unwrap_err();
    assert!(matches!(many, ArmError::Tendons { count: 9, .. }));
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Arm::new(vec![sec(d, angles(3, 0.0))]),
            Err(ArmError::Radius { section: 0, .. })
        ));
    }
    for bad in [
        vec![0.0, 360.0, 90.0],
        vec![10.0, 10.0, 200.0, 300.0],
        vec![0.0, f64::NAN, 90.0],
    ] {
        let e = Arm::new(vec![sec(0.005, bad)]).unwrap_err();
        assert!(matches!(e, ArmError::Angles { section: 0, .. }), "{e:?}");
        assert!(e.to_string().contains("do not determine the bending"));
    }
    // Inputs of the wrong size give no answer or ignore the excess; none panics.
    let two = arm(&[3, 4]);
    assert!(two.inverse(&[0.0; 3]).is_none() && two.jacobian(&[0.1; 9]).is_none());
    assert!(two.from_local_ends(&[[0.01, 0.0, 0.08]]).is_none());
    let m = bends(3, 0.2);
    assert_eq!(two.jacobian_of_bend(&m), two.jacobian_of_bend(&m[..2]));
    assert_eq!(two.forward(&m), two.forward(&m[..2]));
    // Three distinct angles always determine the bending, even two opposite ones.
    assert!(Arm::new(vec![sec(0.005, vec![0.0, 180.0, 90.0])]).is_ok());
}

fn arm_strategy() -> impl Strategy<Value = (Vec<usize>, f64)> {
    (prop::collection::vec(3usize..=5, 1..=3), 0.0..10.0f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The inverse round trip, both ways, to 1e-12.
    #[test]
    fn the_inverse_round_trips((tendons, seed) in arm_strategy()) {
        let a = arm(&tendons);
        let m = bends(tendons.len(), seed);
        let eta = a.forward(&m);
        let back = a.inverse(&eta).unwrap();
        for (x, y) in back.iter().zip(&m) {
            for i in 0..3 {
                prop_assert!((x[i] - y[i]).abs() <= 1e-12 * (1.0 + y[i].abs()), "{back:?} {m:?}");
            }
        }
        prop_assert!(max_diff(&a.forward(&back), &eta) <= 1e-15);
        let lengths = a.tendon_lengths(&eta).unwrap();
        let again = a.bend_of_lengths(&lengths);
        prop_assert!(max_diff(&a.forward(&again), &eta) <= 1e-12);
    }

    /// The end frame from the tip alone (`rotation_of_tip`, no trigonometry) is the arc's
    /// own `Rot(m)` (to 1e-12) and a rotation, for bends up to 1.4 rad and the straight
    /// section.
    #[test]
    fn the_end_frame_from_the_tip_is_the_arcs((tendons, seed) in arm_strategy()) {
        use arcmath::kinematics::{rotation_of_bend, rotation_of_tip, tip_of_bend};
        let mut m = bends(tendons.len(), seed);
        m.push([0.1, 0.0, 0.0]);
        for ms in &m {
            let r = rotation_of_tip(&tip_of_bend(ms)).unwrap();
            let want = rotation_of_bend(ms);
            let rr = mat3::mul(&mat3::transpose(&r), &r);
            for i in 0..3 {
                for j in 0..3 {
                    prop_assert!((r[i][j] - want[i][j]).abs() <= 1e-12, "{r:?} vs {want:?}");
                    let id = if i == j { 1.0 } else { 0.0 };
                    prop_assert!((rr[i][j] - id).abs() <= 1e-12);
                }
            }
        }
        prop_assert!(rotation_of_tip(&[0.0; 3]).is_none());
        prop_assert!(rotation_of_tip(&[f64::NAN, 0.0, 0.1]).is_none());
    }

    /// `d eta / d m` against central differences of the forward map (1e-7 of the largest
    /// entry), and `J = (d eta / d m) C^+`.
    #[test]
    fn the_jacobian_matches_central_differences((tendons, seed) in arm_strategy()) {
        let a = arm(&tendons);
        let m = bends(tendons.len(), seed);
        let j = a.jacobian_of_bend(&m);
        let n = a.state_dim();
        let h = 1e-6;
        for c in 0..n {
            let shift = |s: f64| {
                let mut mm = m.clone();
                mm[c / 3][c % 3] += s;
                a.forward(&mm)
            };
            let (plus, minus) = (shift(h), shift(-h));
            for r in 0..n {
                let fd = (plus[r] - minus[r]) / (2.0 * h);
                prop_assert!((fd - j.at(r, c)).abs() <= 1e-7 * j.max_abs(), "({r}, {c}): {fd} vs {}", j.at(r, c));
            }
        }
        let ju = a.jacobian(&a.forward(&m)).unwrap();
        let again = ju.mul(a.routing());
        for r in 0..n {
            for c in 0..n {
                prop_assert!((again.at(r, c) - j.at(r, c)).abs() <= 1e-12 * j.max_abs());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// `R = consistent_basis()`: orthonormal columns (`R' R = I` to 1e-12), in the range of
    /// `C` (`C C^+ R = R`), as many as the range's dimension, and `J R R' = J` (the arm
    /// responds to a command's consistent part only), with `J R` square and invertible.
    #[test]
    fn the_consistent_basis_is_orthonormal_and_spans_the_range((tendons, seed) in arm_strategy()) {
        let a = arm(&tendons);
        let r = a.consistent_basis();
        let n = a.state_dim();
        prop_assert_eq!((r.rows(), r.cols()), (a.tendons(), n));
        let rtr = r.transpose().mul(r);
        for i in 0..n {
            for k in 0..n {
                let want = if i == k { 1.0 } else { 0.0 };
                prop_assert!((rtr.at(i, k) - want).abs() <= 1e-12, "R'R ({i}, {k}) = {}", rtr.at(i, k));
            }
        }
        let kept = a.routing().mul(&a.pseudo_inverse().mul(r));
        prop_assert!(max_diff(kept.as_slice(), r.as_slice()) <= 1e-12);
        let j = a.jacobian(&a.forward(&bends(tendons.len(), seed))).unwrap();
        let jr = j.mul(r);
        let back = jr.mul(&r.transpose());
        prop_assert!(max_diff(back.as_slice(), j.as_slice()) <= 1e-12 * j.max_abs());
        // J R is invertible: its Gram matrix is positive definite.
        let g = jr.transpose().mul(&jr);
        let rows: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|k| g.at(i, k)).collect()).collect();
        prop_assert!(arcmath::dense::cholesky_n(&rows).is_some());
        // The complement: orthonormal, orthogonal to R and to every column of C.
        let nb = a.inconsistent_basis();
        prop_assert_eq!(nb.len(), a.tendons() - n);
        let c = a.routing();
        for (i, v) in nb.iter().enumerate() {
            for (k, w) in nb.iter().enumerate() {
                let dot: f64 = v.iter().zip(w).map(|(x, y)| x * y).sum();
                let want = if i == k { 1.0 } else { 0.0 };
                prop_assert!((dot - want).abs() <= 1e-12);
            }
            for col in 0..n {
                let on_r: f64 = (0..a.tendons()).map(|t| v[t] * r.at(t, col)).sum();
                let on_c: f64 = (0..a.tendons()).map(|t| v[t] * c.at(t, col)).sum();
                prop_assert!(on_r.abs() <= 1e-12 && on_c.abs() <= 1e-12 * c.max_abs());
            }
        }
    }
}

mod fuzzy_model {
    use super::*;
    use arcmath::arm::fuzzy::{ArmModel, MAX_RULES, ModelError};
    use arcmath::fuzzy::FuzzyModel;
    use arcmath::kinematics::Workspace;
    use arcmath::membership::{Partition, RuleBase};

    /// The paper's memberships (eqs. 20-24, erratum 2 of docs/conventions.md).
    fn paper_rules() -> RuleBase {
        RuleBase {
            vars: [
                Partition::from_breaks(vec![0.015, 0.075], &[0.045], &[0.0045]),
                Partition::from_breaks(vec![-0.075, 0.0, 0.075], &[-0.03, 0.03], &[0.0075, 0.0075]),
                Partition::from_breaks(vec![0.075], &[], &[]),
            ],
        }
    }

    /// A section's rules on its local box `x [0.015, 0.06], y [-0.05, 0.05], z [0.05, 0.1]`
    /// (the example), with `ny` terms in y.
    fn section_rules(ny: usize) -> RuleBase {
        let y = match ny {
            1 => Partition::from_breaks(vec![0.0], &[], &[]),
            _ => Partition::from_breaks(vec![-0.05, 0.0, 0.05], &[-0.025, 0.025], &[0.005, 0.005]),
        };
        RuleBase {
            vars: [
                Partition::from_breaks(vec![0.015, 0.06], &[0.0375], &[0.0045]),
                y,
                Partition::from_breaks(vec![0.075], &[], &[]),
            ],
        }
    }

    fn local_box() -> Workspace {
        Workspace {
            x: [0.015, 0.06],
            y: [-0.05, 0.05],
            z: [0.05, 0.1],
        }
    }

    #[test]
    fn one_section_is_the_paper_model() {
        let a = Arm::new(vec![Section {
            d: 0.005,
            tendon_angles_deg: vec![90.0, 210.0, 330.0],
        }])
        .unwrap();
        let model = ArmModel::new(a, vec![paper_rules()]).unwrap();
        let old = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
        let reference = FuzzyModel::new(&old, paper_rules()).unwrap();
        assert_eq!(model.len(), 6);
        for (m, r) in model.local.iter().zip(&reference.local) {
            assert!(max_diff(&m.point, &r.point) < 1e-15);
            assert!(max_diff(m.b.as_slice(), r.b.as_flattened()) < 1e-12 * mat3::max_abs(&r.b));
        }
        let ws = Workspace {
            x: [0.015, 0.075],
            y: [-0.075, 0.075],
            z: [0.015, 0.15],
        };
        for eta in ws.grid(5) {
            let (b, r) = (model.blend(&eta).unwrap(), reference.blend(&eta));
            assert!(max_diff(b.as_slice(), r.as_flattened()) < 1e-12 * mat3::max_abs(&r));
        }
        let (f, fr) = (
            model.fidelity(&[ws], 11, 1e9).unwrap(),
            reference.fidelity(&old, &ws, 11),
        );
        assert_eq!((f.points, f.skipped), (fr.points, fr.skipped));
        assert!(max_diff(f.mae.as_slice(), fr.mae.as_flattened()) < 1e-12);
        assert!(max_diff(f.max.as_slice(), fr.max.as_flattened()) < 1e-12);
    }

    fn two_sections(ny: usize) -> ArmModel {
        ArmModel::new(arm(&[3, 3]), vec![section_rules(ny), section_rules(ny)]).unwrap()
    }

    #[test]
    fn two_sections_of_36_rules() {
        let model = two_sections(3);
        assert_eq!(model.len(), 36);
        for (i, m) in model.local.iter().enumerate() {
            // The operating point's local coordinates are the rule's values, and B_i = J.
            let ends = model.arm.local_ends(&m.point).unwrap();
            for (e, l) in ends.iter().zip(&m.local) {
                assert!(max_diff(e, l) < 1e-12, "rule {i}");
            }
            let j = model.arm.jacobian(&m.point).unwrap();
            assert_eq!(j.as_slice(), m.b.as_slice());
            assert_eq!((m.b.rows(), m.b.cols()), (6, 6));
        }
        let fine = model.fidelity(&[local_box(), local_box()], 3, 1e9).unwrap();
        let coarse = two_sections(1)
            .fidelity(&[local_box(), local_box()], 3, 1e9)
            .unwrap();
        let total = |m: &Matrix| m.as_slice().iter().sum::<f64>();
        println!(
            "two sections, 3^6 points: mean |J - B~| summed over entries {:.4e} with 36 rules, {:.4e} with 4; unity defect {:.1e}",
            total(&fine.mae),
            total(&coarse.mae),
            fine.unity_defect
        );
        assert_eq!((fine.points, fine.skipped), (729, 0));
        assert!(total(&fine.mae) < total(&coarse.mae));
        assert!(fine.unity_defect < 1e-12);
        // The work is bounded before it starts.
        assert!(
            model
                .fidelity(&[local_box(), local_box()], 9, 1e6)
                .is_none()
        );
    }

    use arcmath::dense::Matrix;

    #[test]
    fn oversized_models_are_refused_before_any_work() {
        let big = RuleBase {
            vars: [
                Partition::from_breaks(
                    vec![0.015, 0.03, 0.045, 0.06, 0.075],
                    &[0.02, 0.04, 0.05, 0.07],
                    &[0.002; 4],
                ),
                Partition::from_breaks(
                    vec![-0.05, -0.025, 0.0, 0.025, 0.05],
                    &[-0.04, -0.01, 0.01, 0.04],
                    &[0.002; 4],
                ),
                Partition::from_breaks(vec![0.075], &[], &[]),
            ],
        };
        let e = ArmModel::new(arm(&[3, 3, 3]), vec![big.clone(), big.clone(), big]).unwrap_err();
        assert_eq!(e, ModelError::TooManyRules(15_625));
        assert!(e.to_string().contains(&MAX_RULES.to_string()));
        let e = ArmModel::new(arm(&[3, 3]), vec![section_rules(1)]).unwrap_err();
        assert_eq!(e, ModelError::Sections { arm: 2, rules: 1 });
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The products of each section's weights sum to 1 (each section's do).
        #[test]
        fn the_weights_are_a_partition_of_unity(
            ends in prop::collection::vec((0.015..0.06f64, -0.05..0.05f64, 0.05..0.1f64), 2)
        ) {
            let model = two_sections(3);
            let local: Vec<Vec3> = ends.iter().map(|&(x, y, z)| [x, y, z]).collect();
            let w = model.weights_at_local(&local);
            prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let eta = model.arm.from_local_ends(&local).unwrap();
            let again = model.weights(&eta).unwrap();
            prop_assert!(max_diff(&w, &again) < 1e-9);
        }
    }
}
