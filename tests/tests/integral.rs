//! Integral action (docs/synthesis.md, "Integral action"): the shipped PI design's
//! certificate checked here without the solver or `synth::verify` (its local augmented loops
//! are Hurwitz, its `X` is a common Lyapunov matrix of every rule pair), its ramp tracking
//! against `firmware_line` on the plant, and the anti-windup rule against no anti-windup.

use arcsynth_tests::root;
use faer::Mat;
use synth::controller::AntiWindup;
use synth::dense::Dense;
use synth::gains::GainsFile;
use synth::mat3::{self, Mat3};
use synth::sim::{self, Fuzzy, Outcome, Setup, Timing};
use synth::spec::Spec;

fn load(name: &str) -> (Spec, GainsFile) {
    let spec = Spec::load(&root().join(format!("specs/{name}.toml"))).unwrap();
    let path = root().join(format!("generated/gains/{name}.gains.toml"));
    let gains = GainsFile::load_for(&path, &spec).unwrap();
    (spec, gains)
}

/// `[[B F, B K], [I, 0]]`, the augmented loop of plant `b` and gains `f`, `k`.
fn augmented(b: &Mat3, f: &Mat3, k: &Mat3) -> Mat<f64> {
    let (bf, bk) = (mat3::mul(b, f), mat3::mul(b, k));
    Mat::from_fn(6, 6, |r, c| match (r < 3, c < 3) {
        (true, true) => bf[r][c],
        (true, false) => bk[r][c - 3],
        (false, true) => f64::from(u8::from(r - 3 == c)),
        (false, false) => 0.0,
    })
}

fn largest_real_part(a: &Mat<f64>) -> f64 {
    a.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn symmetric_eigenvalues(a: &Mat<f64>) -> Vec<f64> {
    a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap()
}

#[test]
fn the_pi_design_has_hurwitz_local_loops_and_a_common_lyapunov_matrix() {
    let (spec, gains) = load("firmware_line_pi");
    let c = gains.certificate.as_ref().unwrap();
    assert_eq!((c.x.rows(), c.x.cols()), (6, 6), "X is 6 x 6");
    let (f, k) = (gains.f(), gains.k());
    assert_eq!(k.len(), spec.model.len(), "a K per rule");
    let x = Mat::from_fn(6, 6, |r, col| c.x.at(r, col));
    let x_eigs = symmetric_eigenvalues(&x);
    assert!(x_eigs[0] > 0.0, "X > 0: {x_eigs:?}");
    let b: Vec<Mat3> = spec.model.local.iter().map(|m| m.b).collect();
    for j in 0..b.len() {
        let a = largest_real_part(&augmented(&b[j], &f[j], &k[j]));
        assert!(
            a < 0.0,
            "rule {}: local augmented loop has Re eig {a}",
            j + 1
        );
    }
    // V = xi' X^-1 xi decreases along every pair's blended loop: with P = X^-1,
    // (A_ij + A_ji)' P + P (A_ij + A_ji) < 0, i.e. (A_ij + A_ji) X + X (A_ij + A_ji)' < 0.
    let mut worst = f64::NEG_INFINITY;
    for j in 0..b.len() {
        for i in 0..=j {
            let a = &augmented(&b[i], &f[j], &k[j]) + &augmented(&b[j], &f[i], &k[i]);
            let ax = &a * &x;
            let lyap = &ax + ax.transpose();
            worst = worst.max(*symmetric_eigenvalues(&lyap).last().unwrap());
        }
    }
    assert!(
        worst < 0.0,
        "largest eigenvalue of a pair's Lyapunov derivative: {worst}"
    );
    // The decay rate it claims, alpha = 0.1 1/s: (A_ij + A_ji) X + X (...)' + 4 alpha X < 0.
    let alpha = c.decay_rate.unwrap();
    for j in 0..b.len() {
        for i in 0..=j {
            let a = &augmented(&b[i], &f[j], &k[j]) + &augmented(&b[j], &f[i], &k[i]);
            let ax = &a * &x;
            let lyap = &(&ax + ax.transpose()) + &(&x * faer::Scale(4.0 * alpha));
            let top = *symmetric_eigenvalues(&lyap).last().unwrap();
            assert!(top < 0.0, "pair ({}, {}): {top}", i + 1, j + 1);
        }
    }
}

/// A sampled run of `fuzzy` on `spec`'s plant (the spec's `dJ`) at 40 Hz for `duration` s.
fn run(spec: &Spec, fuzzy: &Fuzzy, duration: f64, record: bool) -> Outcome {
    let mut setup = Setup::from_spec(spec);
    setup.timing = Timing::Sampled { rate: 40.0 };
    setup.duration = duration;
    setup.record = record;
    let o = sim::simulate(&setup, fuzzy).unwrap();
    assert!(o.stopped.is_none(), "{:?}", o.stopped);
    o
}

#[test]
fn integral_action_removes_the_ramp_lag_within_the_tendon_limit() {
    let (p_spec, p_gains) = load("firmware_line");
    let (pi_spec, pi_gains) = load("firmware_line_pi");
    assert_eq!(
        p_spec.simulation.model_error,
        pi_spec.simulation.model_error
    );
    assert_eq!(
        pi_spec.simulation.model_error.d0, [[0.2; 3]; 3],
        "the paper's dJ"
    );
    // The error at t = 59 s, just before the line's reference stops.
    let p = run(
        &p_spec,
        &Fuzzy::new(&p_spec, p_gains, "P".into()),
        59.0,
        false,
    );
    let pi_ctl = Fuzzy::new(&pi_spec, pi_gains, "PI".into());
    let pi = run(&pi_spec, &pi_ctl, 59.0, false);
    let (ep, epi) = (p.indices.final_error, pi.indices.final_error);
    eprintln!(
        "error at t = 59 s: P {ep:.4e} m, PI {epi:.4e} m (ratio {:.1})",
        ep / epi
    );
    assert!(
        epi * 10.0 <= ep,
        "PI {epi:e} m is not 10 times below P {ep:e} m"
    );
    let limit = pi_spec.synthesis.max_tendon_speed.unwrap();
    let whole = run(&pi_spec, &pi_ctl, pi_spec.simulation.duration, false);
    assert!(
        whole.indices.max_tendon_speed <= limit.iter().copied().fold(f64::INFINITY, f64::min),
        "largest tendon speed {} m/s",
        whole.indices.max_tendon_speed
    );
}

/// A run of `fuzzy` at 40 Hz for 30 s, started 1 cm off the reference in x, recorded.
fn saturated_start(spec: &Spec, fuzzy: &Fuzzy) -> Outcome {
    let mut setup = Setup::from_spec(spec);
    setup.timing = Timing::Sampled { rate: 40.0 };
    setup.duration = 30.0;
    setup.record = true;
    let offset = [0.01, 0.0, 0.0];
    setup.initial = [0, 1, 2].map(|i| spec.reference.initial[i] + offset[i]);
    let o = sim::simulate(&setup, fuzzy).unwrap();
    assert!(o.stopped.is_none(), "{:?}", o.stopped);
    o
}

/// The largest excursion past the reference against the initial error's direction (+x).
fn overshoot(o: &Outcome) -> f64 {
    o.trajectory
        .iter()
        .map(|s| -(s.eta[0] - s.eta_r[0]))
        .fold(0.0, f64::max)
}

#[test]
fn anti_windup_lowers_the_overshoot_and_the_iae_of_a_saturated_start() {
    let (spec, gains) = load("firmware_line_pi");
    // A 1-cm initial error with the command clamped at 2 mm/s: the tendons saturate for
    // seconds (checked below), long enough for an unchecked integrator to wind up.
    let mut with = Fuzzy::new(&spec, gains, "PI with anti-windup".into());
    with.limit = Some([0.002; 3]);
    let without = Fuzzy {
        name: "PI without anti-windup".into(),
        anti_windup: AntiWindup::Off,
        limit: with.limit,
        ..Fuzzy::new(&spec, with.gains.clone(), String::new())
    };
    let (o_with, o_without) = (
        saturated_start(&spec, &with),
        saturated_start(&spec, &without),
    );
    let saturated = o_with
        .trajectory
        .iter()
        .filter(|s| s.u_dot.iter().any(|v| v.abs() >= 0.002 * (1.0 - 1e-12)))
        .map(|s| s.t)
        .fold(0.0, f64::max);
    assert!(saturated >= 2.0, "saturated only until t = {saturated} s");
    let (os_with, iae_with) = (overshoot(&o_with), o_with.indices.iae);
    let (os_without, iae_without) = (overshoot(&o_without), o_without.indices.iae);
    eprintln!(
        "saturated until {saturated:.2} s; overshoot {os_with:.3e} m with anti-windup, \
         {os_without:.3e} m without; IAE {iae_with:.4e} with, {iae_without:.4e} without"
    );
    assert!(os_with < os_without, "{os_with} vs {os_without}");
    assert!(iae_with < iae_without, "{iae_with} vs {iae_without}");
}

/// Runs a generated PI module (`tick`: one `State::control` call, returning the command and
/// the integrator after it) against the simulator's f64 law on a 2000-tick walk through the
/// workspace with errors of up to `error` m, so that some commands pass the limit and the
/// anti-windup rule acts.
fn follows_the_law(
    name: &str,
    error: f64,
    mut tick: impl FnMut(&[f64; 3], &[f64; 3]) -> ([f64; 3], [f64; 3]),
) {
    let (spec, gains) = load(name);
    let law = synth::controller::FuzzyController::new(spec.model.rules.clone(), &gains);
    let limit = spec.synthesis.max_tendon_speed.unwrap();
    let period = 1.0 / spec.synthesis.sample_rate_hz.unwrap();
    let mut z = [0.0; 3];
    let mut rng = arcsynth_tests::SplitMix(11);
    let mut next = || rng.next_f64();
    let axes = spec.workspace.axes();
    let (mut held, mut worst, mut worst_z) = (0, 0.0f64, 0.0f64);
    for _ in 0..2000 {
        let eta = axes.map(|[lo, hi]| lo + (hi - lo) * next());
        let eta_r = eta.map(|v| v + error * (next() - 0.5));
        let before = z;
        let want = law.tick(
            (&eta, &eta_r, &[]),
            &mut z,
            period,
            Some(&limit),
            AntiWindup::Conditional,
        );
        held += usize::from(z == before);
        let (got, got_z) = tick(&eta, &eta_r);
        for i in 0..3 {
            worst = worst.max((got[i] - want[i]).abs() / limit[i]);
            worst_z = worst_z.max((got_z[i] - z[i]).abs());
        }
    }
    eprintln!(
        "{name}: {held} of 2000 ticks held; worst command difference {worst:.2e} of the limit, worst integrator difference {worst_z:.2e} m s"
    );
    assert!(held > 0, "{name}: the anti-windup rule never acted");
    assert!(
        worst < 1e-4,
        "{name}: worst difference {worst} of the limit"
    );
    assert!(
        worst_z < 1e-6,
        "{name}: worst integrator difference {worst_z} m s"
    );
}

#[test]
fn the_generated_pi_modules_follow_the_simulators_law() {
    use generated::{firmware_line_pi, firmware_line_pi_mode, prototype_realistic_pi};
    // firmware_line_pi and firmware_line_pi_mode are f64 modules, prototype_realistic_pi an
    // f32 one (its inputs rounded to f32).
    let mut a = firmware_line_pi::State::new();
    follows_the_law("firmware_line_pi", 0.05, |e, r| {
        (a.control(e, r), a.integral())
    });
    // The redesign's loop is slower (poles within 8 1/s): errors of up to 0.4 m make some of
    // its commands pass the limit.
    let mut m = firmware_line_pi_mode::State::new();
    follows_the_law("firmware_line_pi_mode", 0.4, |e, r| {
        (m.control(e, r), m.integral())
    });
    let mut b = prototype_realistic_pi::State::new();
    let to32 = |v: &[f64; 3]| v.map(|x| x as f32);
    follows_the_law("prototype_realistic_pi", 0.01, |e, r| {
        let u = b.control(&to32(e), &to32(r));
        (u.map(f64::from), b.integral().map(f64::from))
    });
    assert_eq!(firmware_line_pi::PERIOD, 0.025);
    assert_eq!(firmware_line_pi::MAX_TENDON_SPEED, [1.0; 3]);
}

#[test]
fn synth_simulate_runs_a_pi_design_at_the_spec_rate() {
    let spec = root().join("specs/firmware_line_pi.toml");
    let gains = root().join("generated/gains/firmware_line_pi.gains.toml");
    let (spec, gains) = (spec.to_str().unwrap(), gains.to_str().unwrap());
    let run = arcsynth_tests::synth(&["simulate", spec, "--gains", gains, "--json"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(
        v["timing"], "sampled at 40 Hz",
        "the spec's rate, without --rate"
    );
    assert!(v["final_error"].as_f64().unwrap() < 1e-5, "{v}");
    // The same seed twice under noise: byte-identical, the integrator included.
    let noisy = [
        "simulate", spec, "--gains", gains, "--json", "--noise", "0.0005", "--seed", "4",
    ];
    let (a, b) = (arcsynth_tests::synth(&noisy), arcsynth_tests::synth(&noisy));
    assert_eq!(a.code, 0, "{}", a.stderr);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn an_integral_design_with_a_norm_bound_holds_for_every_sampled_model_error() {
    use synth::lmi::{Problem, SolveSettings};
    let m = synth::kinematics::Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let point = [0.045, 0.0, 0.075];
    let b = m.jacobian(&point).unwrap();
    let problem = Problem {
        b: vec![Dense::from_mat3(&b)],
        b_r: Dense::from_rows(&[vec![-0.0005], vec![-0.002], vec![0.00175]]),
        sigma1: 0.1,
        sigma2: 0.1,
        sample_period: Some(0.025),
        decay: 0.1,
        model_error_bound: Some(0.1),
        integral: true,
        ..Problem::default()
    };
    let d = synth::synthesis::synthesize(&problem, &[point], &SolveSettings::default()).unwrap();
    assert_eq!((d.x.rows(), d.k.len()), (6, 1));
    let nominal = Problem {
        model_error_bound: None,
        ..problem.clone()
    };
    let mut rng = arcsynth_tests::SplitMix(5);
    let mut uniform = || rng.next_f64();
    let mut worst = f64::INFINITY;
    for _ in 0..200 {
        let raw: Mat3 = [[0.0; 3]; 3].map(|r| r.map(|_: f64| 2.0 * uniform() - 1.0));
        // On the ball's surface (the Frobenius norm bounds the spectral one).
        let norm = raw.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        let dj = raw.map(|row| row.map(|v| 0.1 * v / norm));
        let plant = mat3::add_scaled(&b, 1.0, &dj);
        let (theorem1, sampled, _) =
            synth::verify::point_margins(&nominal, &Dense::from_mat3(&plant), &d.gains(), &[]);
        worst = worst.min(theorem1).min(sampled.unwrap());
        let a = largest_real_part(&augmented(&plant, &d.f[0], &d.k[0]));
        assert!(a < -0.1, "with dJ {dj:?} the augmented loop has Re eig {a}");
    }
    eprintln!("norm bound 0.1: smallest margin over 200 model errors {worst:.3e}");
    assert!(worst > 0.0, "{worst}");
}

#[test]
fn max_decay_and_min_gain_work_on_the_augmented_loop() {
    use synth::lmi::{Envelope, Objective, Problem, SolveSettings};
    let m = synth::kinematics::Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    let points = [[0.03, -0.03, 0.075], [0.06, 0.03, 0.075]];
    let base = Problem {
        b: points
            .iter()
            .map(|p| Dense::from_mat3(&m.jacobian(p).unwrap()))
            .collect(),
        b_r: Dense::from_rows(&[vec![-0.0005], vec![-0.002], vec![0.00175]]),
        sigma1: 0.1,
        sigma2: 0.1,
        sample_period: Some(0.025),
        integral: true,
        ..Problem::default()
    };
    let fastest = Problem {
        objective: Objective::MaxDecay,
        ..base.clone()
    };
    let d = synth::synthesis::synthesize(&fastest, &points, &SolveSettings::default()).unwrap();
    let rate = d.optimum.decay_rate;
    assert!(rate > 0.1, "{:?}", d.optimum);
    assert!(d.certificate.certified && d.certificate.decay_rate == rate);
    let smallest = Problem {
        objective: Objective::MinGain,
        decay: 0.1,
        envelope: Some(Envelope {
            initial_error: 0.005,
            reference_input: 1.0,
            reference_reach: 0.2,
        }),
        max_tendon_speed: Some(vec![1.0; 3]),
        ..base
    };
    let d = synth::synthesis::synthesize(&smallest, &points, &SolveSettings::default()).unwrap();
    let bound = d.certificate.tendon_bound.unwrap();
    assert!(bound.iter().all(|v| *v <= 1.0), "{bound:?}");
    eprintln!(
        "max-decay: {rate:.3} 1/s; min-gain: gamma {:.3} m/s, tendons within {bound:.3?} m/s",
        d.optimum.gain_bound.unwrap()
    );
}

#[test]
fn synth_compare_runs_the_p_and_the_pi_design_under_the_same_imperfections() {
    let path = |rel: &str| root().join(rel).to_str().unwrap().to_string();
    let (p_spec, p_gains) = (
        path("specs/firmware_line.toml"),
        path("generated/gains/firmware_line.gains.toml"),
    );
    let (pi_spec, pi_gains) = (
        path("specs/firmware_line_pi.toml"),
        path("generated/gains/firmware_line_pi.gains.toml"),
    );
    let run = arcsynth_tests::synth(&[
        "compare",
        &p_spec,
        "--design",
        &p_gains,
        "--with",
        &pi_spec,
        "--with-gains",
        &pi_gains,
        "--rate",
        "40",
        "--noise",
        "0.0005",
        "--seed",
        "2",
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let runs = v["controllers"].as_array().unwrap();
    assert_eq!(runs.len(), 4, "P, PI and both Jacobian controllers");
    assert!(
        runs[1]["controller"]
            .as_str()
            .unwrap()
            .contains("firmware_line_pi")
    );
    for r in runs {
        assert_eq!(
            r["imperfections"], runs[0]["imperfections"],
            "the same imperfections"
        );
        assert_eq!(r["timing"], "sampled at 40 Hz");
    }
    // A spec whose simulation differs is refused, naming the flag.
    let other = path("specs/paper_ellipse.toml");
    let bad = arcsynth_tests::synth(&[
        "compare", &p_spec, "--design", &p_gains, "--with", &other, "--rate", "40",
    ]);
    assert_eq!(bad.code, synth::exit::USAGE, "{}", bad.stderr);
    assert!(
        bad.stderr.contains("--with") && bad.stderr.contains("its simulation differs"),
        "{}",
        bad.stderr
    );
}

#[test]
fn a_measurement_outside_the_workspace_is_a_fault_that_does_not_wind_up() {
    // One tick of a tracker glitch 100 m away: the PI module reports it, commands nothing
    // and keeps its integrator; the next good measurement continues as if it had not been.
    use generated::firmware_line_pi as pi;
    let eta = [0.05, 0.01, 0.1];
    let eta_r = [0.051, 0.012, 0.098];
    let (mut glitched, mut clean) = (pi::State::new(), pi::State::new());
    for _ in 0..40 {
        glitched.control(&eta, &eta_r);
        clean.control(&eta, &eta_r);
    }
    let before = glitched.integral();
    let far = [eta[0], eta[1], 100.0];
    assert_eq!(
        glitched.try_control(&far, &eta_r),
        Err(pi::Fault::OutsideWorkspace)
    );
    assert_eq!(glitched.control(&far, &eta_r), [0.0; 3]);
    assert_eq!(glitched.integral(), before, "the integrator holds");
    assert_eq!(glitched.control(&eta, &eta_r), clean.control(&eta, &eta_r));
    assert_eq!(glitched.integral(), clean.integral());
}
