//! Golden regression: for every shipped spec, the checked-in gains file under
//! `generated/gains/` is what `synth solve` produces now, entry by entry within 1e-6
//! relative plus 1e-9 absolute, and then byte for byte (the same spec gives the same bytes
//! on every x86-64 processor; the failure names the linear algebra each side used). This is the test users keep: it catches any change in the
//! gains. Regenerate deliberately with `scripts/regenerate`, never as a side effect.

use std::path::Path;

use arcsynth_tests::{root, shipped_specs};
use synth::gains::GainsFile;
use synth::lmi::SolveSettings;
use synth::spec::Spec;
use toml::Value;

const REGENERATE: &str = "scripts/regenerate";

/// Walks two TOML values; returns the first structural difference, or the largest numeric
/// deviation beyond tolerance as (entry, got, want, deviation).
fn compare(
    path: &str,
    got: &Value,
    want: &Value,
    worst: &mut Option<(String, f64, f64, f64)>,
) -> Result<(), String> {
    let num = |v: &Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    match (got, want) {
        (Value::Table(a), Value::Table(b)) => {
            let keys: std::collections::BTreeSet<_> = a.keys().chain(b.keys()).collect();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => compare(&p, x, y, worst)?,
                    (None, _) => return Err(format!("`{p}` is missing from the fresh solve")),
                    (_, None) => return Err(format!("`{p}` is new in the fresh solve")),
                }
            }
            Ok(())
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Err(format!(
                    "`{path}` has {} entries, the checked-in file {}",
                    a.len(),
                    b.len()
                ));
            }
            a.iter()
                .zip(b)
                .enumerate()
                .try_for_each(|(i, (x, y))| compare(&format!("{path}[{i}]"), x, y, worst))
        }
        _ => match (num(got), num(want)) {
            (Some(x), Some(y)) => {
                let dev = (x - y).abs();
                if dev > 1e-6 * y.abs() + 1e-9 && worst.as_ref().is_none_or(|w| dev > w.3) {
                    *worst = Some((path.to_string(), x, y, dev));
                }
                Ok(())
            }
            _ if got == want => Ok(()),
            _ => Err(format!("`{path}` is {got}, the checked-in file has {want}")),
        },
    }
}

/// The linear algebra a gains file records having been solved with (`solver.linear_algebra`):
/// the checked-in files name the processor path they came from.
fn linear_algebra(file: &Value) -> String {
    file.get("solver")
        .and_then(|s| s.get("linear_algebra"))
        .and_then(Value::as_str)
        .unwrap_or(
            "unrecorded (a build that linked OpenBLAS, whose kernels depend on the processor)",
        )
        .to_string()
}

/// The gains file `synth solve` writes for `spec`: one solve, or with `robust = "proved"`
/// the counterexample-guided rounds and their proof.
fn fresh_gains(spec: &Spec, source: &str) -> GainsFile {
    let settings = SolveSettings::default();
    if spec.synthesis.refine {
        let proof_settings = synth::prove::ProofSettings {
            max_boxes: spec.synthesis.prove.unwrap(),
            ..synth::prove::ProofSettings::default()
        };
        let (mut design, (proof, _), refinement) =
            synth::refine::synthesize_proved(spec, &settings, &proof_settings)
                .unwrap_or_else(|e| panic!("{source}: {e:?}"));
        design.optimum.refinement = Some(refinement);
        let mut file = GainsFile::from_design(spec, source, &design);
        file.certificate.as_mut().unwrap().attach_proof(proof);
        return with_mode(spec, file, &settings);
    }
    let points: Vec<_> = spec.model.local.iter().map(|m| m.point).collect();
    let design =
        synth::synthesis::synthesize(&synth::synthesis::problem_of(spec), &points, &settings)
            .unwrap_or_else(|e| panic!("{source}: {e}"));
    with_mode(
        spec,
        GainsFile::from_design(spec, source, &design),
        &settings,
    )
}

/// The certificate with the arm's mode, as `synth solve` adds it (`[synthesis.mode]`).
fn with_mode(spec: &Spec, mut file: GainsFile, settings: &synth::lmi::SolveSettings) -> GainsFile {
    file.attach_mode(spec, settings)
        .unwrap_or_else(|e| panic!("{}: the certificate with the mode: {e:?}", spec.name));
    file
}

#[test]
fn checked_in_gains_match_a_fresh_solve() {
    let mut failures = Vec::new();
    for file in shipped_specs() {
        let rel = Path::new("specs").join(file.file_name().unwrap());
        let spec = Spec::load(&file).unwrap();
        let fresh_file = fresh_gains(&spec, &rel.display().to_string());
        let fresh: Value = toml::from_str(&toml::to_string(&fresh_file).unwrap()).unwrap();
        let golden_path = root()
            .join("generated/gains")
            .join(format!("{}.gains.toml", spec.name));
        let Ok(text) = std::fs::read_to_string(&golden_path) else {
            failures.push(format!(
                "{}: missing; run `{REGENERATE}`",
                golden_path.display()
            ));
            continue;
        };
        let golden: Value = toml::from_str(&text).unwrap();
        let mut worst = None;
        let failure = match compare("", &fresh, &golden, &mut worst) {
            Err(e) => Some(e),
            Ok(()) => worst.map(|(entry, got, want, dev)| {
                format!(
                    "largest deviation {dev:.3e} at `{entry}`: fresh solve {got:e}, checked in {want:e}"
                )
            }),
        };
        // Within tolerance, the bytes must agree too: the files are the same on every
        // x86-64 processor (README, "Determinism"), so a difference is a change of the code
        // or of a dependency, never of the machine.
        let text_now = fresh_file.to_toml(&format!("synth solve {}", rel.display()));
        let failure = failure.or_else(|| match text_now {
            Ok(t) if t == text => None,
            Ok(_) => Some("within tolerance, but not byte-identical".into()),
            Err(e) => Some(e),
        });
        if let Some(e) = failure {
            failures.push(format!(
                "{}: {e}\n    checked in with: {}\n    this build:      {}",
                golden_path.display(),
                linear_algebra(&golden),
                linalg::DESCRIPTION
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "the gains changed:\n  {}\nIf the change is intended, regenerate with `{REGENERATE}` and review the diff.",
        failures.join("\n  ")
    );
}

#[test]
fn the_comparison_catches_a_change() {
    let a: Value = toml::from_str("x = [1.0, 2.0]\nname = \"a\"").unwrap();
    let b: Value = toml::from_str("x = [1.0, 2.00001]\nname = \"a\"").unwrap();
    let mut worst = None;
    compare("", &a, &b, &mut worst).unwrap();
    let (entry, _, _, dev) = worst.expect("a deviation of 5e-6 relative is caught");
    assert_eq!(entry, "x[1]");
    assert!((dev - 1e-5).abs() < 1e-12);
    let c: Value = toml::from_str("x = [1.0, 2.0]\nname = \"b\"").unwrap();
    assert!(compare("", &a, &c, &mut None).is_err());
}
