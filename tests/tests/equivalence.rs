//! The generated controllers (compiled in the `generated` crate) against synth's own f64
//! evaluation of eq. (29), and their behaviour on arbitrary input.
//!
//! Tolerances, per component `k` of `u'`: with `s_k = sum_j w_j (|F_j| |e| + |G_j| |eta_r|)_k`
//! the magnitude of what the sum adds up (rounding errors scale with it, not with `|u_k|`,
//! which may cancel to 0), the generated f64 code must agree within `1e-12 (|u_k| + s_k)`
//! and the f32 code within `1e-5 |u_k| + 1e-5 s_k` (the absolute floor `1e-5 s_k` is 80
//! f32 rounding units of the terms summed). Inputs are drawn in f64, rounded to the
//! controller's type, and the reference is evaluated at the rounded inputs.

use arcsynth_tests::{root, shipped_specs};
use proptest::prelude::*;
use synth::controller::FuzzyController;
use synth::gains::GainsFile;
use synth::mat3::Vec3;
use synth::spec::Spec;

const PAIRS: usize = 10_000;

use arcsynth_tests::SplitMix as Rng;

fn load(name: &str) -> (Spec, FuzzyController) {
    let spec = Spec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
    let gains = GainsFile::load_for(
        &root().join(format!("generated/gains/{name}.gains.toml")),
        &spec,
    )
    .unwrap();
    let ctl = FuzzyController::new(spec.model.rules.clone(), &gains);
    (spec, ctl)
}

/// The magnitude of the terms eq. (29) sums, per component.
fn term_scale(ctl: &FuzzyController, eta: &Vec3, eta_r: &Vec3) -> Vec3 {
    let e = [eta[0] - eta_r[0], eta[1] - eta_r[1], eta[2] - eta_r[2]];
    let mut s = [0.0; 3];
    let w = ctl.rules.weights(eta);
    for ((wj, f), g) in w.iter().zip(&ctl.f).zip(&ctl.g) {
        for k in 0..3 {
            for c in 0..3 {
                s[k] += wj.abs() * (f[k][c].abs() * e[c].abs() + g[k][c].abs() * eta_r[c].abs());
            }
        }
    }
    s
}

/// Runs `PAIRS` random `(eta, eta_r)` in the workspace through `generated` (after rounding to
/// its type with `round`) and through synth; returns the worst error relative to
/// `|u_k| + s_k` and to `|u_k|` alone (for the record).
fn compare(
    (name, r): (&str, &[f64]),
    generated: impl Fn(&Vec3, &Vec3) -> Vec3,
    round: impl Fn(f64) -> f64,
    rel: f64,
    floor: f64,
) {
    let (spec, ctl) = load(name);
    let mut rng = Rng(0x5eed ^ name.len() as u64);
    let axes = spec.workspace.axes();
    let mut draw = || axes.map(|[lo, hi]| round(lo + (hi - lo) * rng.next_f64()));
    let (mut worst, mut worst_rel_u) = (0.0f64, 0.0f64);
    // The module clamps to the spec's limit as it holds it.
    let limit = spec.synthesis.max_tendon_speed.map(|l| l.map(&round));
    for n in 0..PAIRS {
        let (eta, eta_r) = (draw(), draw());
        let want = synth::controller::clamp(ctl.control(&eta, &eta_r, r), limit.as_ref());
        let got = generated(&eta, &eta_r);
        let ff = ctl.feedforward(&eta, r);
        let s = term_scale(&ctl, &eta, &eta_r).map(|v| v + ff.iter().map(|x| x.abs()).sum::<f64>());
        for k in 0..3 {
            let err = (got[k] - want[k]).abs();
            let allowed = rel * want[k].abs() + floor * s[k];
            assert!(
                err <= allowed,
                "{name}: pair {n}, eta = {eta:?}, eta_r = {eta_r:?}: u[{k}] = {} generated, {} synth (error {err:e} > {allowed:e})",
                got[k],
                want[k]
            );
            worst = worst.max(err / (want[k].abs() + s[k]));
            if want[k].abs() > 1e-3 * s[k] {
                worst_rel_u = worst_rel_u.max(err / want[k].abs());
            }
        }
    }
    println!(
        "{name}: {PAIRS} pairs, worst error {worst:.2e} of |u| + s, {worst_rel_u:.2e} of |u| (where |u| > 1e-3 s)"
    );
}

/// The error bound the prover covers (`synth::prove::GAIN_ERROR_F32`, `GAIN_ERROR_F64`):
/// the module's command is within `bound * s_k` of the exact eq. (29) with the gains as the
/// module holds them (rounded to its type), at `PAIRS` random points: the module's
/// memberships, own `exp` and arithmetic act as a blended-gain error of at most `bound`
/// times `sum_j w_j |F_j|`.
fn gain_error_within(
    name: &str,
    generated: impl Fn(&Vec3, &Vec3) -> Vec3,
    round: impl Fn(f64) -> f64,
    bound: f64,
) {
    let (spec, mut ctl) = load(name);
    for m in ctl.f.iter_mut().chain(ctl.g.iter_mut()) {
        *m = m.map(|row| row.map(&round));
    }
    let mut rng = Rng(0xe77 ^ name.len() as u64);
    let axes = spec.workspace.axes();
    let mut draw = || axes.map(|[lo, hi]| round(lo + (hi - lo) * rng.next_f64()));
    let mut worst = 0.0f64;
    let limit = spec.synthesis.max_tendon_speed.map(|l| l.map(&round));
    for n in 0..PAIRS {
        let (eta, eta_r) = (draw(), draw());
        let want = synth::controller::clamp(ctl.control(&eta, &eta_r, &[]), limit.as_ref());
        let got = generated(&eta, &eta_r);
        let s = term_scale(&ctl, &eta, &eta_r);
        for k in 0..3 {
            let err = (got[k] - want[k]).abs();
            assert!(
                err <= bound * s[k],
                "{name}: pair {n}, eta = {eta:?}: u[{k}] error {err:e} > {bound:e} s = {:e}",
                bound * s[k]
            );
            if s[k] > 0.0 {
                worst = worst.max(err / s[k]);
            }
        }
    }
    println!("{name}: worst blended-gain error {worst:.2e} of the {bound:.0e} the prover covers");
}

#[test]
fn the_prover_covers_every_modules_arithmetic() {
    let to32 = |v: &Vec3| v.map(|x| x as f32);
    let r32 = |v: f64| f64::from(v as f32);
    let e32 = synth::prove::GAIN_ERROR_F32;
    let e64 = synth::prove::GAIN_ERROR_F64;
    gain_error_within(
        "firmware_line",
        |e, r| generated::firmware_line::control(&to32(e), &to32(r)).map(f64::from),
        r32,
        e32,
    );
    gain_error_within(
        "paper_line",
        |e, r| generated::paper_line::control(&to32(e), &to32(r)).map(f64::from),
        r32,
        e32,
    );
    gain_error_within(
        "prototype_line",
        |e, r| generated::prototype_line::control(&to32(e), &to32(r)).map(f64::from),
        r32,
        e32,
    );
    gain_error_within(
        "paper_line_sigma100",
        generated::paper_line_sigma100::control,
        |v| v,
        e64,
    );
    gain_error_within(
        "paper_ellipse",
        generated::paper_ellipse::control,
        |v| v,
        e64,
    );
    gain_error_within(
        "paper_linear_ellipse",
        generated::paper_linear_ellipse::control,
        |v| v,
        e64,
    );
}

macro_rules! f64_module {
    ($test:ident, $m:ident) => {
        #[test]
        fn $test() {
            assert_eq!(generated::$m::RULES, load(stringify!($m)).1.f.len());
            compare(
                (stringify!($m), &[]),
                |e, r| generated::$m::control(e, r),
                |v| v,
                1e-12,
                1e-12,
            );
        }
    };
}

macro_rules! f32_module {
    ($test:ident, $m:ident) => {
        #[test]
        fn $test() {
            assert_eq!(generated::$m::RULES, load(stringify!($m)).1.f.len());
            let to32 = |v: &Vec3| v.map(|x| x as f32);
            compare(
                (stringify!($m), &[]),
                |e, r| generated::$m::control(&to32(e), &to32(r)).map(f64::from),
                |v| f64::from(v as f32),
                1e-5,
                1e-5,
            );
        }
    };
}

f32_module!(firmware_line_agrees, firmware_line);
f32_module!(firmware_line_mode_agrees, firmware_line_mode);

/// A module with feedforward: the same comparison with `r = 1`, the line's input.
#[test]
fn firmware_line_ff_agrees() {
    let to32 = |v: &Vec3| v.map(|x| x as f32);
    compare(
        ("firmware_line_ff", &[1.0]),
        |e, r| generated::firmware_line_ff::control(&to32(e), &to32(r), &[1.0]).map(f64::from),
        |v| f64::from(v as f32),
        1e-5,
        1e-5,
    );
}
f32_module!(paper_line_agrees, paper_line);
f64_module!(paper_line_sigma100_agrees, paper_line_sigma100);
f64_module!(paper_ellipse_agrees, paper_ellipse);
f64_module!(paper_linear_ellipse_agrees, paper_linear_ellipse);
f32_module!(prototype_line_agrees, prototype_line);
f32_module!(prototype_realistic_agrees, prototype_realistic);

#[test]
fn every_shipped_spec_is_compared() {
    // firmware_line_fixed, the integer-only module: tests/tests/fixed_point.rs;
    // firmware_line_pi, firmware_line_pi_mode and prototype_realistic_pi, the PI modules
    // with their State: tests/tests/integral.rs.
    let tested = [
        "firmware_line",
        "firmware_line_ff",
        "firmware_line_fixed",
        "firmware_line_mode",
        "firmware_line_pi",
        "firmware_line_pi_mode",
        "paper_ellipse",
        "paper_line",
        "paper_line_sigma100",
        "paper_linear_ellipse",
        "prototype_line",
        "prototype_realistic",
        "prototype_realistic_pi",
    ];
    let shipped: Vec<String> = shipped_specs()
        .iter()
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_string())
        .collect();
    assert_eq!(shipped, tested, "add the new spec's module to this test");
}

#[test]
fn the_comparison_can_fail() {
    // A controller off by one part in 1e9 fails the f64 tolerance.
    let r = std::panic::catch_unwind(|| {
        compare(
            ("paper_ellipse", &[]),
            |e, r| generated::paper_ellipse::control(e, r).map(|u| u * (1.0 + 1e-9)),
            |v| v,
            1e-12,
            1e-12,
        );
    });
    assert!(r.is_err());
}

/// Any f64, NaN, infinities, subnormals and huge values included.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::num::f64::ANY,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(f64::MIN_POSITIVE / 8.0),
        -0.2f64..0.2,
    ]
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        prop::num::f32::ANY,
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(f32::MAX),
        Just(-f32::MAX),
        Just(f32::MIN_POSITIVE / 8.0),
        -0.2f32..0.2,
    ]
}

macro_rules! fault_policy {
    ($m:ident, $real:ty, $any:expr, $unity:expr) => {{
        use generated::$m as ctl;
        proptest!(ProptestConfig::with_cases(2000), |(eta in prop::array::uniform3($any), eta_r in prop::array::uniform3($any))| {
            let finite = eta.iter().chain(&eta_r).all(|v: &$real| v.is_finite());
            let u = ctl::control(&eta, &eta_r);
            prop_assert!(u.iter().all(|v| v.is_finite()), "{:?}", u);
            match ctl::try_control(&eta, &eta_r) {
                Ok(v) => {
                    prop_assert!(finite);
                    prop_assert!(v.iter().all(|x| x.is_finite()));
                    prop_assert_eq!(v, u);
                }
                Err(ctl::Fault::NonFiniteInput) => {
                    prop_assert!(!finite);
                    prop_assert_eq!(u, [0.0; 3]);
                }
                Err(ctl::Fault::Overflow) => {
                    prop_assert!(finite);
                    prop_assert_eq!(u, [0.0; 3]);
                }
            }
            if eta.iter().all(|v| v.is_finite()) {
                // Partition of unity, eq. (25), wherever eta is finite.
                let w = ctl::memberships(&eta);
                prop_assert!(w.iter().all(|v| v.is_finite() && *v >= -$unity));
                let sum: $real = w.iter().sum();
                prop_assert!((sum - 1.0).abs() <= $unity, "sum of weights {}", sum);
                prop_assert!(ctl::fuzzy_jacobian(&eta).iter().flatten().all(|v| v.is_finite()));
            }
        });
    }};
}

#[test]
fn f64_controllers_never_return_non_finite() {
    fault_policy!(paper_ellipse, f64, any_f64(), 1e-12);
    fault_policy!(paper_line_sigma100, f64, any_f64(), 1e-12);
    fault_policy!(paper_linear_ellipse, f64, any_f64(), 1e-12);
}

#[test]
fn f32_controllers_never_return_non_finite() {
    fault_policy!(paper_line, f32, any_f32(), 1e-6);
    fault_policy!(prototype_line, f32, any_f32(), 1e-6);
}

#[test]
fn overflow_is_reported() {
    let big = [f64::MAX, f64::MAX, f64::MAX];
    let small = [-f64::MAX, -f64::MAX, -f64::MAX];
    assert_eq!(
        generated::paper_ellipse::try_control(&big, &small),
        Err(generated::paper_ellipse::Fault::Overflow)
    );
    assert_eq!(generated::paper_ellipse::control(&big, &small), [0.0; 3]);
}

#[test]
fn reference_model_matches_the_spec() {
    let (spec, _) = load("paper_ellipse");
    let eta_r = [0.05, 0.01, 0.12];
    let r = [0.7];
    let got = generated::paper_ellipse::reference_rate(&eta_r, &r);
    let a = &spec.reference.a_r;
    for k in 0..3 {
        let want: f64 = (0..3).map(|c| a[k][c] * eta_r[c]).sum::<f64>()
            + spec.reference.b_r[k]
                .iter()
                .zip(&r)
                .map(|(b, r)| b * r)
                .sum::<f64>();
        assert!(
            (got[k] - want).abs() <= 1e-15 * (1.0 + want.abs()),
            "{k}: {} vs {want}",
            got[k]
        );
    }
}

/// Relative error of a generated `exp` against libm's over `[-limit, limit]`, in ulps of
/// the type (`eps`): a dense sweep plus the end points and the neighbourhood of 0.
fn exp_error(exp: impl Fn(f64) -> f64, libm: impl Fn(f64) -> f64, limit: f64, eps: f64) -> f64 {
    let n = 200_000;
    let sweep = (0..=n).map(|i| -limit + 2.0 * limit * f64::from(i) / f64::from(n));
    let near0 = (-1000..=1000).map(|i| f64::from(i) * 1e-4);
    sweep
        .chain(near0)
        .map(|x| ((exp(x) - libm(x)) / libm(x)).abs() / eps)
        .fold(0.0, f64::max)
}

#[test]
fn generated_exp_matches_libm() {
    let e64 = exp_error(
        generated::paper_ellipse::exp,
        libm::exp,
        700.0,
        f64::EPSILON,
    );
    let e32 = exp_error(
        |x| f64::from(generated::paper_line::exp(x as f32)),
        |x| f64::from(libm::expf(x as f32)),
        87.0,
        f64::from(f32::EPSILON),
    );
    println!("exp: worst {e64:.2} ulp (f64), {e32:.2} ulp (f32) from libm");
    assert!(e64 <= 2.0, "f64 exp is {e64} ulp off");
    assert!(e32 <= 2.0, "f32 exp is {e32} ulp off");
    // Saturation, never overflow.
    assert_eq!(
        generated::paper_ellipse::exp(1e300),
        generated::paper_ellipse::exp(700.0)
    );
    assert!(generated::paper_ellipse::exp(-1e300) > 0.0);
    assert!(generated::paper_line::exp(f32::MAX).is_finite());
    assert!(generated::paper_line::exp(-f32::MAX) > 0.0);
}
