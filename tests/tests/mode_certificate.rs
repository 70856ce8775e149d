//! The certificate with the arm's bending mode (docs/dynamics.md, eqs. D5 to D8) and the
//! bandwidth bound (docs/synthesis.md, "Bandwidth"): `firmware_line_mode`, `firmware_line`
//! redesigned for a first mode anywhere in 6 to 12 Hz at a damping ratio of 0.2 to 1,
//! tracks on the arm `firmware_line` loses; its recorded certificate holds when checked
//! here with this file's own matrices and integrator, without the solver; and `synth
//! certify` judges it against the spec.

use arcsynth_tests::{Run, root, spec, synth, temp_spec};
use serde_json::Value;
use synth::exit;

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

const NAME: &str = "firmware_line_mode";

type M3 = [[f64; 3]; 3];
/// One loop of a site's combination: its weight, `B F` and `B K` (integral action).
type Term = (f64, M3, Option<M3>);
/// A loop's matrix from `B F` and `B K`.
type Make<'a> = &'a dyn Fn(&M3, Option<&M3>) -> Vec<f64>;

fn gains_path() -> std::path::PathBuf {
    root().join(format!("generated/gains/{NAME}.gains.toml"))
}

fn load() -> (synth::spec::Spec, synth::gains::GainsFile) {
    load_named(NAME)
}

fn load_named(name: &str) -> (synth::spec::Spec, synth::gains::GainsFile) {
    let sp = synth::spec::Spec::load(&spec(&format!("{name}.toml"))).unwrap();
    let path = root().join(format!("generated/gains/{name}.gains.toml"));
    let g = synth::gains::GainsFile::load_for(&path, &sp).unwrap();
    (sp, g)
}

fn simulate(name: &str, extra: &[&str]) -> Value {
    arcsynth_tests::simulate_shipped(name, extra)
}

#[test]
fn the_redesigns_track_on_the_arm_the_old_designs_lose() {
    for (new, old) in [
        (NAME, "firmware_line"),
        ("firmware_line_pi_mode", "firmware_line_pi"),
    ] {
        redesign_tracks(new, old);
    }
}

fn redesign_tracks(name: &str, old_name: &str) {
    let (_, g) = load_named(name);
    let bound = g.certificate.as_ref().unwrap().tendon_bound.unwrap();
    let limit = bound.iter().copied().fold(f64::INFINITY, f64::min);
    // The spec's arm (7 Hz at 0.27) and the corners of the certified range, at the
    // firmware's 40 Hz with the spec's model error (dJ = 0.2 ones).
    for mode in [
        &[][..],
        &["--mode-frequency", "6", "--mode-damping", "0.2"],
        &["--mode-frequency", "12", "--mode-damping", "0.2"],
        &["--mode-frequency", "12", "--mode-damping", "1"],
    ] {
        let mut args = vec!["--rate", "40"];
        args.extend_from_slice(mode);
        let v = simulate(name, &args);
        let label = format!("{name} {mode:?}: {v}");
        assert!(
            v["left_workspace_at"].is_null() && v["stopped"].is_null(),
            "{label}"
        );
        assert!(v["final_error"].as_f64().unwrap() < 1e-3, "{label}");
        assert!(v["max_tendon_speed"].as_f64().unwrap() <= limit, "{label}");
        if mode.is_empty() {
            assert!(v["dynamics"].to_string().contains("7.0"), "{label}");
            println!(
                "{name} at 40 Hz on the 7-Hz arm: IAE {:.4}, largest error {:.4} mm, final {:.2e} m, fastest tendon {:.4} mm/s",
                v["iae"].as_f64().unwrap(),
                1e3 * v["max_error"].as_f64().unwrap(),
                v["final_error"].as_f64().unwrap(),
                1e3 * v["max_tendon_speed"].as_f64().unwrap()
            );
        }
    }
    // The old design on the same arm leaves the workspace or stops.
    let old = simulate(
        old_name,
        &[
            "--rate",
            "40",
            "--mode-frequency",
            "7",
            "--mode-damping",
            "0.27",
        ],
    );
    assert!(
        !old["left_workspace_at"].is_null() || !old["stopped"].is_null(),
        "{old_name}: {old}"
    );
}

/// `B F` for the gains `[F K]` of rule `j` (f32 as the module holds them) and plant `b`.
fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = (0..3).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    out
}

fn held(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    m.map(|row| row.map(|v| f64::from(v as f32)))
}

/// The loop's order: `[p; q; eta'/omega]`, and `z` with integral action.
fn order(bk: Option<&[[f64; 3]; 3]>) -> usize {
    if bk.is_some() { 12 } else { 9 }
}

/// The continuous loop of eq. (D5), state `[p; q; eta'/omega; z]`, with `B F` and, with
/// integral action, `B K` (this file's own construction).
fn loop_matrix(bf: &[[f64; 3]; 3], bk: Option<&[[f64; 3]; 3]>, f_hz: f64, zeta: f64) -> Vec<f64> {
    let n = order(bk);
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let mut a = vec![0.0; n * n];
    for i in 0..3 {
        for j in 0..3 {
            a[i * n + 3 + j] = bf[i][j];
            if let Some(bk) = bk {
                a[i * n + 9 + j] = bk[i][j];
            }
        }
        a[(3 + i) * n + 6 + i] = w;
        a[(6 + i) * n + i] = w;
        a[(6 + i) * n + 3 + i] = -w;
        a[(6 + i) * n + 6 + i] = -2.0 * zeta * w;
        if bk.is_some() {
            a[(9 + i) * n + 3 + i] = 1.0; // z' = q
        }
    }
    a
}

/// One tick `T` of the loop with the command held (eq. D6), by a fine Runge-Kutta
/// integration, column by column; the integrator steps by `T q` after the command used it.
fn tick(bf: &[[f64; 3]; 3], bk: Option<&[[f64; 3]; 3]>, f_hz: f64, zeta: f64, t: f64) -> Vec<f64> {
    let n = order(bk);
    let a = loop_matrix(bf, bk, f_hz, zeta);
    let mut out = vec![0.0; n * n];
    for col in 0..n {
        let mut x = vec![0.0; n];
        x[col] = 1.0;
        // The p rows' rate B F q(0) + B K z(0) is held over the tick; z(0) and q(0) kept.
        let held: Vec<f64> = (0..3)
            .map(|i| (3..n).map(|k| a[i * n + k] * x[k]).sum())
            .collect();
        let (q0, z0): (Vec<f64>, Vec<f64>) = (x[3..6].to_vec(), x[9.min(n)..].to_vec());
        let rate = |x: &[f64]| {
            let mut d = vec![0.0; n];
            d[..3].copy_from_slice(&held);
            for r in 3..9 {
                d[r] = (0..9).map(|k| a[r * n + k] * x[k]).sum();
            }
            d
        };
        let steps = 400;
        let h = t / f64::from(steps);
        for _ in 0..steps {
            let k1 = rate(&x);
            let k2 = rate(&(0..n).map(|k| x[k] + 0.5 * h * k1[k]).collect::<Vec<_>>());
            let k3 = rate(&(0..n).map(|k| x[k] + 0.5 * h * k2[k]).collect::<Vec<_>>());
            let k4 = rate(&(0..n).map(|k| x[k] + h * k3[k]).collect::<Vec<_>>());
            for k in 0..9 {
                x[k] += h / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
            }
        }
        for (i, z) in z0.iter().enumerate() {
            x[9 + i] = z + t * q0[i];
        }
        for r in 0..n {
            out[r * n + col] = x[r];
        }
    }
    out
}

fn times(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for r in 0..n {
        for k in 0..n {
            for c in 0..n {
                out[r * n + c] += a[r * n + k] * b[k * n + c];
            }
        }
    }
    out
}

fn lambda_min(m: &[f64], n: usize) -> f64 {
    linalg::eigh::eigenvalues(m, n).unwrap()[0]
}

/// At every rule and ordered rule pair, every corner of every recorded cell: each rule's own
/// loop is Hurwitz (continuous) and Schur (one 40-Hz tick), and the cell's `X` is a common
/// Lyapunov matrix of every site's `S` (Tuan's relaxation) in both senses: `-(S X + X S') > 0` and `[[2X, S_d X],
/// [X S_d', 2X]] > 0`. No solver, no arcsynth matrix: this file builds the loops. For the
/// redesign and for its variant with the feedforward of `r`.
#[test]
fn the_recorded_mode_certificate_holds_without_the_solver() {
    for name in [NAME, "firmware_line_ff", "firmware_line_pi_mode"] {
        recorded_mode_certificate_holds(name);
    }
}

fn recorded_mode_certificate_holds(name: &str) {
    let (sp, g) = load_named(name);
    let mode = g.certificate.as_ref().unwrap().mode.clone().unwrap();
    assert_eq!(
        (mode.frequency_hz, mode.damping_ratio),
        ([6.0, 12.0], [0.2, 1.0])
    );
    let area: f64 = mode
        .cell
        .iter()
        .map(|c| {
            (c.frequency_hz[1] - c.frequency_hz[0]) * (c.damping_ratio[1] - c.damping_ratio[0])
        })
        .sum();
    assert!(
        (area - 6.0 * 0.8).abs() < 1e-12,
        "the cells cover the range: {area}"
    );
    let b: Vec<_> = sp.model.local.iter().map(|m| m.b).collect();
    // As the module holds them: f32 for an f32 module, f64 as written otherwise.
    let f32_module = sp.output.float == synth::spec::FloatType::F32;
    let as_held = |m: &[[f64; 3]; 3]| if f32_module { held(m) } else { *m };
    let f: Vec<_> = g.f().iter().map(as_held).collect();
    let k: Vec<_> = g.k().iter().map(as_held).collect();
    let n = if k.is_empty() { 9 } else { 12 };
    let bk = |i: usize, j: usize| k.get(j).map(|kj| mul(&b[i], kj));
    let period = 1.0 / sp.synthesis.sample_rate_hz.unwrap();
    let (mut worst_c, mut worst_d, mut slowest) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut radius = 0.0f64;
    for cell in &mode.cell {
        let x: Vec<f64> = cell.x.iter().flatten().copied().collect();
        assert_eq!(x.len(), n * n);
        for fz in cell.frequency_hz {
            for zeta in cell.damping_ratio {
                for j in 0..b.len() {
                    let bfj = mul(&b[j], &f[j]);
                    let own = loop_matrix(&bfj, bk(j, j).as_ref(), fz, zeta);
                    slowest = slowest.max(linalg::hqr::spectral_abscissa(&own, n).unwrap());
                    let d = tick(&bfj, bk(j, j).as_ref(), fz, zeta, period);
                    let e = linalg::hqr::eigenvalues(&d, n).unwrap();
                    radius = radius.max(e.iter().map(|(re, im)| re.hypot(*im)).fold(0.0, f64::max));
                    for i in 0..b.len() {
                        // Tuan's relaxation: Xi_jj for the rule, and for an ordered pair
                        // c Xi_ii + Xi_ij + Xi_ji (c = 2 / (r - 1)), scaled to S's form.
                        let c = 2.0 / (b.len() as f64 - 1.0);
                        let terms: Vec<Term> = if i == j {
                            vec![(2.0, bfj, bk(j, j))]
                        } else {
                            let w = 2.0 / (c + 2.0);
                            vec![
                                (c * w, mul(&b[i], &f[i]), bk(i, i)),
                                (w, mul(&b[i], &f[j]), bk(i, j)),
                                (w, mul(&b[j], &f[i]), bk(j, i)),
                            ]
                        };
                        let weigh = |make: Make<'_>| {
                            let mut s = vec![0.0; n * n];
                            for (w, bf, kk) in &terms {
                                for (x, y) in s.iter_mut().zip(make(bf, kk.as_ref())) {
                                    *x += w * y;
                                }
                            }
                            s
                        };
                        let sc = weigh(&|bf, kk| loop_matrix(bf, kk, fz, zeta));
                        let sx = times(&sc, &x, n);
                        let lyap: Vec<f64> = (0..n * n)
                            .map(|e| -(sx[e] + sx[(e % n) * n + e / n]))
                            .collect();
                        worst_c = worst_c.min(lambda_min(&lyap, n));
                        let sd = weigh(&|bf, kk| tick(bf, kk, fz, zeta, period));
                        let sdx = times(&sd, &x, n);
                        let w = 2 * n;
                        let mut big = vec![0.0; w * w];
                        for r in 0..n {
                            for c in 0..n {
                                big[r * w + c] = 2.0 * x[r * n + c];
                                big[(n + r) * w + n + c] = 2.0 * x[r * n + c];
                                big[r * w + n + c] = sdx[r * n + c];
                                big[(n + c) * w + r] = sdx[r * n + c];
                            }
                        }
                        worst_d = worst_d.min(lambda_min(&big, w));
                    }
                }
            }
        }
    }
    println!(
        "{name}: {} cell(s): local loops' abscissa at most {slowest:.4} 1/s, spectral radius of a tick at most {radius:.4}; lambda_min of -(S X + X S') at least {worst_c:.4e}, of the sampled pair at least {worst_d:.4e}",
        mode.cell.len()
    );
    assert!(slowest < 0.0 && radius < 1.0);
    assert!(worst_c > 0.0 && worst_d > 0.0);
}

/// The bandwidth bound the file claims, at the robust grid points with `J(eta) + D_k` and
/// the blended gains: every pole at a real part between `-max_bandwidth` and `-decay`
/// (samples of the workspace, as the claim says); the poles along the line are printed.
#[test]
fn the_poles_lie_within_the_bandwidth() {
    let (sp, g) = load();
    let bound = g.certificate.as_ref().unwrap().max_bandwidth.unwrap();
    assert_eq!(bound, 12.0);
    let f = g.f();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for eta in sp.workspace.grid(sp.synthesis.certify_grid.unwrap()) {
        let fb = synth::mat3::weighted_sum(&sp.model.rules.weights(&eta), &f);
        let j = sp.manipulator.jacobian(&eta).unwrap();
        for d in &sp.synthesis.model_error_vertices {
            let jf = mul(&synth::mat3::add_scaled(&j, 1.0, d), &fb);
            let flat: Vec<f64> = jf.iter().flatten().copied().collect();
            for (re, _) in linalg::hqr::eigenvalues(&flat, 3).unwrap() {
                lo = lo.min(re);
                hi = hi.max(re);
            }
        }
    }
    println!("poles at the grid points: real parts from {lo:.4} to {hi:.4} 1/s");
    assert!(lo >= -bound * (1.0 + 1e-9) && hi < 0.0, "{lo} {hi}");
    let r = &sp.reference;
    let (mut fast, mut slow, mut imag) = (0.0f64, f64::INFINITY, 0.0f64);
    for k in 0..=60 {
        let eta: [f64; 3] = [0, 1, 2].map(|i| r.initial[i] + r.b_r[i][0] * f64::from(k));
        let fb = synth::mat3::weighted_sum(&sp.model.rules.weights(&eta), &f);
        let jf = mul(&sp.manipulator.jacobian(&eta).unwrap(), &fb);
        let flat: Vec<f64> = jf.iter().flatten().copied().collect();
        for (re, im) in linalg::hqr::eigenvalues(&flat, 3).unwrap() {
            (fast, slow, imag) = (fast.max(-re), slow.min(-re), imag.max(im.abs()));
        }
    }
    println!(
        "along the line (61 points, t = 0 to 60 s): -Re from {slow:.3} to {fast:.3} 1/s, |Im| <= {imag:.3}"
    );
    assert!(fast <= bound && slow > 0.0);
}

/// `synth certify SPEC --gains GAINS EXTRA...`, which must exit with `code`.
fn certify(spec: &std::path::Path, gains: &std::path::Path, extra: &[&str], code: i32) -> Run {
    let args: Vec<&str> = ["certify", s(spec), "--gains", s(gains)]
        .into_iter()
        .chain(extra.iter().copied())
        .collect();
    let run = synth(&args);
    assert_eq!(run.code, code, "{args:?}:\n{}\n{}", run.stdout, run.stderr);
    run
}

/// `synth certify` checks the file's Lyapunov matrices against the spec; with a broken one
/// it searches again; gains made without the mode in mind are not certified with it.
#[test]
fn certify_judges_the_mode_against_the_spec() {
    let path = spec(&format!("{NAME}.toml"));
    let run = certify(&path, &gains_path(), &[], exit::OK);
    assert!(
        run.stdout.contains("6 to 12 Hz, damping ratio 0.2 to 1")
            && run.stdout.contains("the file's Lyapunov matrices"),
        "{}",
        run.stdout
    );
    let json = certify(&path, &gains_path(), &["--json"], exit::OK);
    let v: Value = serde_json::from_str(&json.stdout).unwrap();
    assert_eq!(v["mode"]["certified"], true, "{v}");

    // A cell's X replaced by a small multiple of I: the file's witness fails, a new search
    // finds one.
    let dir = tempfile::tempdir().unwrap();
    let mut file: toml::Value =
        toml::from_str(&std::fs::read_to_string(gains_path()).unwrap()).unwrap();
    let eye: Vec<toml::Value> = (0..9)
        .map(|r| {
            toml::Value::Array(
                (0..9)
                    .map(|c| toml::Value::Float(if r == c { 1e-3 } else { 0.0 }))
                    .collect(),
            )
        })
        .collect();
    file["certificate"]["mode"]["cell"][0]["X"] = toml::Value::Array(eye);
    let broken = temp_spec(&dir, "broken.gains.toml", &toml::to_string(&file).unwrap());
    let run = certify(&path, &broken, &[], exit::OK);
    assert!(
        run.stdout.contains("found by a new search"),
        "{}",
        run.stdout
    );

    // firmware_line's gains on a copy of its spec that asks for the mode: not certified.
    let text = std::fs::read_to_string(spec("firmware_line.toml"))
        .unwrap()
        .replace(
            "[simulation]\n",
            "[synthesis.mode]\nfrequency_hz = [6.0, 12.0]\ndamping_ratio = [0.2, 1.0]\n\n[simulation]\n",
        );
    let copy = temp_spec(&dir, "with_mode.toml", &text);
    let old: String =
        std::fs::read_to_string(root().join("generated/gains/firmware_line.gains.toml"))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("spec_sha256"))
            .map(|l| format!("{l}\n"))
            .collect();
    let old = temp_spec(&dir, "old.gains.toml", &old);
    let run = certify(&copy, &old, &[], exit::NOT_CERTIFIED);
    assert!(
        run.stdout
            .contains("with the arm's bending mode: NOT certified"),
        "{}",
        run.stdout
    );
}

#[test]
fn bad_mode_and_bandwidth_fields_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("paper_line.toml")).unwrap();
    let mode = |body: &str| format!("[synthesis.mode]\n{body}\n\n[simulation]\n");
    for (insert, field, expected) in [
        (
            mode("frequency_hz = [12.0, 6.0]\ndamping_ratio = [0.2, 1.0]"),
            "synthesis.mode.frequency_hz",
            "expected [low, high]",
        ),
        (
            mode("frequency_hz = [6.0, 12.0]\ndamping_ratio = [0.0, 1.0]"),
            "synthesis.mode.damping_ratio[0]",
            "expected a damping ratio from",
        ),
        (
            mode("frequency_hz = [6.0, 12.0]\ndamping_ratio = [0.2, 1.0]\ngrid = 10"),
            "synthesis.mode.grid",
            "expected 2 to 9 per axis",
        ),
        (
            mode("frequency_hz = [6.0, 12.0]\ndamping_ratio = [0.2, 1.0]\nspeed = 1"),
            "synthesis.mode",
            "unknown field",
        ),
        (
            mode("frequency_hz = [6.0, 12.0]\ndamping_ratio = [0.2, 1.0]\nsamples = 3"),
            "synthesis.mode.samples",
            "set synthesis.sample_rate_hz too",
        ),
    ] {
        let bad = text.replace("[simulation]\n", &insert);
        let path = temp_spec(&dir, "bad.toml", &bad);
        let run = synth(&["check", s(&path)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{insert}: {}", run.stderr);
        assert!(
            run.stderr.contains(field) && run.stderr.contains(expected),
            "{insert}: {}",
            run.stderr
        );
    }
    for (line, expected) in [
        ("max_bandwidth = -1.0", "expected a positive rate"),
        (
            "max_bandwidth = 0.05\ndecay_rate = 0.1",
            "expected more than decay_rate",
        ),
    ] {
        let bad = text.replace("[synthesis]\n", &format!("[synthesis]\n{line}\n"));
        let path = temp_spec(&dir, "bad.toml", &bad);
        let run = synth(&["check", s(&path)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{line}: {}", run.stderr);
        assert!(
            run.stderr.contains("synthesis.max_bandwidth") && run.stderr.contains(expected),
            "{line}: {}",
            run.stderr
        );
    }
}

/// `synth solve --json` carries the certificate with the mode and the frozen-loop report;
/// the gains file records the cells; the module's header says what holds.
#[test]
fn solve_records_the_mode_certificate() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("paper_line.toml"))
        .unwrap()
        .replace(
            "[manipulator]\n",
            "[manipulator]\ndynamics = { frequency_hz = 35.0, damping_ratio = 0.7 }\n",
        )
        .replace(
            "[simulation]\n",
            "[synthesis.mode]\nfrequency_hz = [30.0, 40.0]\ndamping_ratio = [0.5, 1.0]\n\n[simulation]\n",
        );
    let path = temp_spec(&dir, "line.toml", &text);
    let out = dir.path().join("out");
    let run = synth(&["solve", s(&path), "--out", s(&out), "--json"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).unwrap();
    let m = &v["mode_certificate"];
    assert_eq!(m["frequency_hz"], serde_json::json!([30.0, 40.0]), "{v}");
    assert!(m["cell"].as_array().is_some_and(|c| !c.is_empty()), "{m}");
    assert!(m["margin"].as_f64().unwrap() > 0.0, "{m}");
    assert_eq!(v["frozen_mode"]["mode"]["frequency_hz"], 35.0, "{v}");
    let gains = std::fs::read_to_string(out.join("paper_line.gains.toml")).unwrap();
    assert!(gains.contains("[[certificate.mode.cell]]"), "{gains}");
    let module = std::fs::read_to_string(out.join("paper_line.rs")).unwrap();
    assert!(
        module.contains(
            "With the arm's first bending mode anywhere in 30 to 40 Hz, damping ratio 0.5 to 1"
        ),
        "{module}"
    );
    // The text report says the certificate covers the range, not the lag.
    let run = synth(&["solve", s(&path), "--out", s(&out)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("the certificate covers a bending mode in 30 to 40 Hz"),
        "{}",
        run.stdout
    );
}

/// The mode prover's exact reductions (`synth::prove::mode`: a Schur complement on a
/// constant block, and for eq. D8 a congruence that gathers the variation into three rows)
/// decide every condition as the full 18 x 18 and 9 x 9 matrices of `synth::modal::margins`
/// do, at random points of the workspace, for every recorded cell's `X` on every cell's
/// range (an `X` on another cell's range fails often), at the spec's rate and at half of it;
/// for `firmware_line_mode` and for `firmware_line_ff`, whose feedforward makes the
/// reference input vary over the workspace.
#[test]
fn the_mode_provers_reductions_decide_as_the_full_matrices_do() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut unit = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for (name, points) in [(NAME, 20), ("firmware_line_ff", 80)] {
        let (decisions, failures) = reductions_agree(name, points, &mut unit);
        println!("{name}: {decisions} decisions agree, {failures} of them failures");
        assert!(failures > decisions / 20 && failures < decisions);
    }
}

/// [`the_mode_provers_reductions_decide_as_the_full_matrices_do`] for one shipped design:
/// `(decisions, failures)`.
fn reductions_agree(name: &str, points: usize, unit: &mut impl FnMut() -> f64) -> (usize, usize) {
    use synth::modal::{Gain, ModeRange};
    let (sp, g) = load_named(name);
    let mode = g.certificate.as_ref().unwrap().mode.clone().unwrap();
    let (f, k, l) = (g.f(), g.k(), g.l());
    let fbar: Vec<synth::dense::Dense> = f
        .iter()
        .enumerate()
        .map(|(j, fj)| synth::dense::Dense::feedback(fj, k.get(j)))
        .collect();
    let ws = sp.workspace.axes();
    let ranges: Vec<ModeRange> = mode
        .cell
        .iter()
        .map(synth::gains::ModeCellInfo::range)
        .collect();
    let (mut decisions, mut failures) = (0usize, 0usize);
    for (cell, range) in mode
        .cell
        .iter()
        .flat_map(|c| ranges.iter().map(move |r| (c, *r)))
    {
        let x = cell.x_square().unwrap();
        for slow in [1.0, 2.0] {
            let mut p = synth::synthesis::modal::problem(&sp, (&fbar, &l), range, 0, 2);
            p.period = p.period.map(|t| t * slow);
            let target = synth::prove::mode::ModeTarget {
                problem: &p,
                plant: sp.manipulator.command_map(),
                rules: &sp.model.rules,
                workspace: ws,
                vertices: &[],
                x: &x,
                gain_error: 0.0,
                precision: "f64",
            };
            for _ in 0..points {
                let eta = ws.map(|[lo, hi]| lo + (hi - lo) * unit());
                let reduced = synth::prove::mode::failing_at(&target, &eta).unwrap();
                let w = sp.model.rules.weights(&eta);
                let mut one = p.clone();
                one.rules.clear();
                let gain = Gain {
                    f: synth::mat3::weighted_sum(&w, &f),
                    k: None,
                };
                one.points = vec![("eta".into(), sp.manipulator.jacobian(&eta).unwrap(), gain)];
                one.point_feedforward = synth::prove::mode::blended_feedforward(&l, &w)
                    .into_iter()
                    .collect();
                let full: Vec<bool> = synth::modal::margins(&one, &x)
                    .iter()
                    .map(|(_, m)| *m < 0.0)
                    .collect();
                assert_eq!(
                    reduced,
                    full,
                    "{name} at {eta:?}, cell {}",
                    range.describe()
                );
                decisions += full.len();
                failures += full.iter().filter(|b| **b).count();
            }
        }
    }
    (decisions, failures)
}

/// `[synthesis.mode] prove` is refused with more samples than the prover's 64 conditions
/// hold.
#[test]
fn bad_mode_proof_fields_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let many = std::fs::read_to_string(spec(&format!("{NAME}.toml")))
        .unwrap()
        .replace("prove = true\n", "prove = true\nsamples = 8\n");
    let path = temp_spec(&dir, "bad.toml", &many);
    let run = synth(&["check", s(&path)]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("synthesis.mode.samples")
            && run.stderr.contains("with prove, expected at most 7"),
        "{}",
        run.stderr
    );
}

/// `synth certify --prove` proves each recorded cell of `firmware_line_mode` again on the
/// whole workspace with the manipulator's own `J(eta)` and finds what the file records
/// (three cells on all of it, the slowest least damped one not); a record that claims more
/// than the proof covers is refused (exit 6).
#[test]
fn certify_proves_the_mode_again_and_holds_the_file_to_its_record() {
    let (_, g) = load();
    let cells = g.certificate.as_ref().unwrap().mode.clone().unwrap().cell;
    let recorded: Vec<f64> = cells
        .iter()
        .map(|c| c.proof.as_ref().unwrap().proved_fraction)
        .collect();
    assert_eq!(
        recorded.iter().filter(|f| **f == 1.0).count(),
        3,
        "{recorded:?}"
    );
    let spec_path = spec(&format!("{NAME}.toml"));
    let run = certify(&spec_path, &gains_path(), &["--prove", "--json"], exit::OK);
    let v: Value = serde_json::from_str(&run.stdout).unwrap();
    let proofs = v["mode"]["proofs"].as_array().unwrap();
    assert_eq!(proofs.len(), cells.len());
    for (p, r) in proofs.iter().zip(&recorded) {
        assert_eq!(p["proof"]["proved_fraction"].as_f64().unwrap(), *r, "{p}");
        assert_eq!(p["holds"], Value::Bool(true));
    }
    // The same file claiming all of the first cell: the proof covers less, so it fails.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(gains_path()).unwrap();
    let claimed = format!("proved_fraction = {:?}", recorded[0]);
    assert!(recorded[0] < 1.0 && text.contains(&claimed));
    let tampered = temp_spec(
        &dir,
        "tampered.gains.toml",
        &text.replacen(&claimed, "proved_fraction = 1.0", 1),
    );
    let extra = ["--prove", "--prove-boxes", "20000"];
    let run = certify(&spec_path, &tampered, &extra, exit::NOT_CERTIFIED);
    assert!(
        run.stdout.contains("NOT what the file records: 100.00 %"),
        "{}",
        run.stdout
    );
}
