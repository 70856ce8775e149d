//! Golden regression: for every shipped spec, the checked-in gains file under
//! `generated/gains/` is what `synth solve` produces now, entry by entry within 1e-6
//! relative plus 1e-9 absolute, and then byte for byte (the same spec gives the same bytes
//! on every x86-64 processor; the failure names the linear algebra each side used). This is the test users keep: it catches any change in the
//! gains. Regenerate deliberately with `scripts/regenerate`, never as a side effect.

use std::path::Path;

use arcsynth_tests::{root, shipped_specs};
use synth::gains::GainsFile;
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

/// The gains file `synth solve specs/<name>.toml` writes, from the command line's own
/// pipeline (`synth::cli::solve_spec`: the synthesis, the counterexample-guided rounds and
/// proofs a spec asks for, the rendered and mode certificates), so that this test cannot
/// drift from what users run.
fn fresh_gains(spec: &Spec, rel: &Path) -> GainsFile {
    synth::cli::solve_spec(spec, rel)
        .unwrap_or_else(|(e, _)| panic!("{}: {e}", rel.display()))
        .file
}

/// The failure for one shipped spec, if its fresh solve is not the checked-in file.
fn judge(file: &Path) -> Option<String> {
    let rel = Path::new("specs").join(file.file_name().unwrap());
    let spec = Spec::load(file).unwrap();
    let fresh_file = fresh_gains(&spec, &rel);
    let fresh: Value = toml::from_str(&toml::to_string(&fresh_file).unwrap()).unwrap();
    let golden_path = root()
        .join("generated/gains")
        .join(format!("{}.gains.toml", spec.name));
    let Ok(text) = std::fs::read_to_string(&golden_path) else {
        return Some(format!(
            "{}: missing; run `{REGENERATE}`",
            golden_path.display()
        ));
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
    // Within tolerance, the bytes must agree too: the files are the same on every x86-64
    // processor (README, "Determinism"), so a difference is a change of the code or of a
    // dependency, never of the machine.
    let text_now = fresh_file.to_toml(&format!("synth solve {}", rel.display()));
    let failure = failure.or_else(|| match text_now {
        Ok(t) if t == text => None,
        Ok(_) => Some("within tolerance, but not byte-identical".into()),
        Err(e) => Some(e),
    });
    failure.map(|e| {
        format!(
            "{}: {e}\n    checked in with: {}\n    this build:      {}",
            golden_path.display(),
            linear_algebra(&golden),
            linalg::DESCRIPTION
        )
    })
}

/// Every shipped spec solves and certifies, and its gains are the checked-in ones. This is
/// the suite's one solve of every shipped spec (the determinism across runs follows: the
/// checked-in files were written by an earlier run, on some machine); the specs are shared
/// among as many threads as the machine has processors, the slowest first.
#[test]
fn checked_in_gains_match_a_fresh_solve() {
    let mut specs = shipped_specs();
    // The slowest solves first (the ones with the mode, then the proved ones), so that two
    // workers end together.
    let cost = |p: &std::path::PathBuf| {
        let text = std::fs::read_to_string(p).unwrap();
        (
            text.contains("[synthesis.mode]"),
            text.contains("robust = \"proved\""),
        )
    };
    specs.sort_by_key(|p| std::cmp::Reverse(cost(p)));
    let queue = std::sync::Mutex::new(specs.into_iter());
    let failures = std::sync::Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let Some(file) = queue.lock().unwrap().next() else {
                        break;
                    };
                    if let Some(e) = judge(&file) {
                        failures.lock().unwrap().push(e);
                    }
                }
            });
        }
    });
    let mut failures = failures.into_inner().unwrap();
    failures.sort();
    assert!(
        failures.is_empty(),
        "the gains changed:\n  {}\nIf the change is intended, regenerate with `{REGENERATE}` and review the diff.",
        failures.join("\n  ")
    );
}

/// Every shipped arm spec (`[[section]]`) solves and certifies, and its fresh gains file is
/// the checked-in one byte for byte.
#[test]
fn checked_in_arm_gains_match_a_fresh_solve() {
    let arms = arcsynth_tests::shipped_arm_specs();
    assert!(arms.len() >= 2, "{arms:?}");
    for file in arms {
        let rel = Path::new("specs").join(file.file_name().unwrap());
        let spec = synth::spec::ArmSpec::load(&file).unwrap();
        let (_, text) = synth::cli::solve_arm_spec(&spec, &rel)
            .unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
        let golden_path = root()
            .join("generated/gains")
            .join(format!("{}.gains.toml", spec.name));
        let golden = std::fs::read_to_string(&golden_path)
            .unwrap_or_else(|e| panic!("{}: {e}; run `{REGENERATE}`", golden_path.display()));
        assert!(
            text == golden,
            "{}: a fresh solve is not the checked-in file; if the change is intended, regenerate with `{REGENERATE}` and review the diff",
            golden_path.display()
        );
    }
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
