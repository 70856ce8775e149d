//! The integer-only controller (`generated::firmware_line_fixed`) against synth's exact f64
//! eq. (29): within its `ERROR_BOUND` at 10,000 random `(eta, eta_r)` in the workspace and
//! at its corners, its `ERROR_BOUND` at most 0.1 % of the largest command, its extremes
//! free of overflow (this test crate builds `generated` with overflow checks, so an
//! overflow would panic), and the generator's claims against its own rendering.

use arcsynth_tests::{SplitMix, root};
use generated::firmware_line_fixed as fx;
use synth::controller::FuzzyController;
use synth::gains::GainsFile;
use synth::spec::Spec;

const PAIRS: usize = 10_000;

fn load() -> (Spec, FuzzyController) {
    let spec = Spec::load(&root().join("specs/firmware_line_fixed.toml")).unwrap();
    let gains = GainsFile::load_for(
        &root().join("generated/gains/firmware_line_fixed.gains.toml"),
        &spec,
    )
    .unwrap();
    let ctl = FuzzyController::new(spec.model.rules.clone(), &gains);
    (spec, ctl)
}

fn units(v: f64) -> i32 {
    (v / fx::POSITION_LSB).round() as i32
}

/// The largest difference (m/s) between `control_fixed` and eq. (29) at the integer inputs,
/// clamped as the module clamps (to `MAX_TENDON_SPEED_LSB` speed units).
fn error_at(ctl: &FuzzyController, eta: [i32; 3], eta_r: [i32; 3]) -> f64 {
    let u = fx::control_fixed(&eta, &eta_r);
    let m = |v: [i32; 3]| v.map(|x| f64::from(x) * fx::POSITION_LSB);
    let limit = fx::MAX_TENDON_SPEED_LSB.map(|l| f64::from(l) * fx::SPEED_LSB);
    let exact = synth::controller::clamp(ctl.control(&m(eta), &m(eta_r), &[]), Some(&limit));
    (0..3)
        .map(|k| (f64::from(u[k]) * fx::SPEED_LSB - exact[k]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn fixed_point_stays_within_its_error_bound() {
    let (spec, ctl) = load();
    let axes = spec.workspace.axes();
    let mut rng = SplitMix(0xf1ed);
    let point = |rng: &mut SplitMix| {
        [0, 1, 2].map(|k| {
            let [lo, hi] = axes[k];
            units(lo + (hi - lo) * rng.next_f64())
        })
    };
    let mut worst: f64 = 0.0;
    for _ in 0..PAIRS {
        let (eta, eta_r) = (point(&mut rng), point(&mut rng));
        worst = worst.max(error_at(&ctl, eta, eta_r));
    }
    // The corners of the workspace, where the commands are largest.
    let corner = |c: usize| [0, 1, 2].map(|k| units(axes[k][(c >> k) & 1]));
    for (a, b) in (0..64).map(|i| (i / 8, i % 8)) {
        worst = worst.max(error_at(&ctl, corner(a), corner(b)));
    }
    println!(
        "firmware_line_fixed: worst |control_fixed - eq. (29)| = {worst:.3e} m/s at {PAIRS} random pairs and the corners; ERROR_BOUND = {:.3e} m/s ({:.0} % of it used)",
        fx::ERROR_BOUND,
        100.0 * worst / fx::ERROR_BOUND
    );
    assert!(worst <= fx::ERROR_BOUND, "{worst} > {}", fx::ERROR_BOUND);
    assert!(worst > 0.0, "the comparison must see the rounding");
}

#[test]
fn the_error_bound_is_a_tenth_of_a_percent_of_the_largest_command() {
    let (spec, ctl) = load();
    let axes = spec.workspace.axes();
    // The largest command at the corners (eta, eta_r each at one of the 8 corners): a
    // lower bound of the largest over the workspace.
    let corner = |c: usize| [0, 1, 2].map(|k| axes[k][(c >> k) & 1]);
    let largest = (0..64)
        .map(|i| ctl.control(&corner(i / 8), &corner(i % 8), &[]))
        .flat_map(|u| u.map(f64::abs))
        .fold(0.0, f64::max);
    let ratio = fx::ERROR_BOUND / largest;
    println!(
        "ERROR_BOUND {:.3e} m/s = {:.5} % of the largest command {largest:.3} m/s",
        fx::ERROR_BOUND,
        100.0 * ratio
    );
    assert!(ratio <= 1e-3, "{ratio}");
}

#[test]
fn extremes_neither_overflow_nor_wrap() {
    let lim = fx::INPUT_LIMIT as i32;
    let values = [-lim, -lim + 1, -1, 0, 1, lim - 1, lim];
    let mut largest = 0u32;
    for i in 0..values.len().pow(6) {
        let mut k = i;
        let mut pick = || {
            let v = values[k % values.len()];
            k /= values.len();
            v
        };
        let eta = [pick(), pick(), pick()];
        let eta_r = [pick(), pick(), pick()];
        let u = fx::try_control_fixed(&eta, &eta_r).unwrap();
        largest = largest.max(u.iter().map(|v| v.unsigned_abs()).max().unwrap());
    }
    // Saturation at i32::MAX would mean the proof that the output fits was wrong.
    assert!(largest < i32::MAX as u32, "{largest}");
    for bad in [i32::MIN, i32::MAX, lim + 1, -lim - 1] {
        assert_eq!(
            fx::try_control_fixed(&[bad, 0, 0], &[0; 3]),
            Err(fx::Fault::OutOfRange)
        );
        assert_eq!(fx::control_fixed(&[0; 3], &[0, 0, bad]), [0; 3]);
    }
}

#[test]
fn memberships_sum_to_one_within_their_rounding() {
    let mut rng = SplitMix(7);
    for _ in 0..1000 {
        let eta = [0, 1, 2].map(|_| (rng.next_u64() as i32) >> 3);
        let w = fx::memberships(&eta);
        let sum: i64 = w.iter().map(|v| i64::from(*v)).sum();
        assert!(
            (sum - i64::from(fx::ONE)).abs() <= fx::RULES as i64,
            "{eta:?}: {sum}"
        );
        assert!(w.iter().all(|v| (0..=fx::ONE).contains(v)), "{w:?}");
    }
}

#[test]
fn the_generator_design_matches_the_rendered_module() {
    let (spec, _) = load();
    let gains = GainsFile::load_for(
        &root().join("generated/gains/firmware_line_fixed.gains.toml"),
        &spec,
    )
    .unwrap();
    let d = synth::emit::fixed_design(&spec, &gains.f(), &gains.g()).unwrap();
    assert_eq!(d.f.as_slice(), fx::F.as_slice());
    assert_eq!(2f64.powi(-d.position_shift), fx::POSITION_LSB);
    assert_eq!(2f64.powi(-d.speed_shift), fx::SPEED_LSB);
    // The module prints the bound rounded up to 4 digits.
    assert!(d.error_bound <= fx::ERROR_BOUND && fx::ERROR_BOUND <= d.error_bound * 1.001);
    assert!(f64::from(fx::ERROR_BOUND_LSB) * fx::SPEED_LSB >= d.error_bound);
    let rendered = gains.certificate.unwrap().rendered.unwrap();
    assert_eq!(rendered.precision, "fixed");
    assert!(rendered.certified);
    assert_eq!(rendered.error_bound, Some(d.error_bound));
}

#[test]
fn an_inaccurate_integer_module_is_refused_not_written() {
    // A 1-nm sigmoid: the weights' table cannot follow it, and ERROR_BOUND is a large part
    // of the command. The design is certified; the module is not written (exit 3, at the
    // field), unless the spec accepts that accuracy.
    let base = arcsynth_tests::paper_line_with("widths = [0.0045]", "widths = [0.000000001]")
        .replace("float = \"f32\"", "float = \"fixed\"");
    let dir = tempfile::tempdir().unwrap();
    let spec = arcsynth_tests::temp_spec(&dir, "narrow.toml", &base);
    let out = dir.path().join("out");
    let args = [
        "solve",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let run = arcsynth_tests::synth(&args);
    assert_eq!(run.code, synth::exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("field `output.float`") && run.stderr.contains("ERROR_BOUND"),
        "{}",
        run.stderr
    );
    assert!(!out.exists(), "nothing written");
    // Accepting 100 % lets it through.
    let loose = base.replace(
        "float = \"fixed\"",
        "float = \"fixed\"\nmax_relative_error = 1.0",
    );
    arcsynth_tests::temp_spec(&dir, "narrow.toml", &loose); // the same path, rewritten
    let run = arcsynth_tests::synth(&args);
    assert_eq!(run.code, synth::exit::OK, "{}", run.stderr);
}
